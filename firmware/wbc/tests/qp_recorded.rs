//! Our solver against Clarabel on real WBC problems: the QPs the controller builds and solves in
//! closed loop on the pinned-feet plant (10 kg payload, 7 kg assumed, ±15 N pushes, a front-right
//! swing), regenerated deterministically from a seed. Both the adaptive WBC's QP and the
//! reference WBC's QP of every tick are compared, with the in-loop (warm-started) solutions.
//! A second run with a hard CLF at an unattainable rate supplies real infeasible problems.
#![allow(clippy::field_reassign_with_default)]

mod common;

use common::scenario::Scenario;
use common::{Oracle, clarabel_solve};
use mra_wbc::formulation::{N_X, WbcQp};
use mra_wbc::qp::{QpInfo, QpStatus};
use mra_wbc::{ClfMode, ClfRate, WbcSettings};
use nalgebra::SVector;

#[derive(Default)]
struct Tally {
    solved: usize,
    infeasible: usize,
    worst_x: f64,
    worst_h: f64,
    worst_objective: f64,
}

fn compare(qp: &WbcQp, x: &SVector<f64, N_X>, info: &QpInfo, what: &str, tally: &mut Tally) {
    match clarabel_solve(qp) {
        Oracle::Solved { x: xc, objective } => {
            assert_eq!(
                info.status,
                QpStatus::Solved,
                "{what}: clarabel solved, we {info:?}"
            );
            let scale = 1.0 + xc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = x
                .iter()
                .zip(&xc)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / scale;
            let obj_err = (info.objective - objective).abs() / (1.0 + objective.abs());
            // W_F = 1e-3 makes the internal-force directions flat (curvature 2e-3 per N²), so an
            // interior-point tolerance of 1e-10 on the objective still leaves ~1e-3 N there. The
            // comparison is therefore made where it is well defined: the objective, and the
            // difference in the H-norm (for a strictly convex QP, ½‖x − x*‖²_H ≤ f(x) − f(x*)),
            // plus our point's feasibility; the plain difference is bounded loosely.
            let d = x - SVector::<f64, N_X>::from_column_slice(&xc);
            let h_norm = (d.dot(&(qp.h * d))).sqrt() / (1.0 + objective.abs()).sqrt();
            assert!(
                obj_err <= 1e-8,
                "{what}: objective {} vs clarabel {objective}",
                info.objective
            );
            assert!(h_norm <= 1e-4, "{what}: H-norm difference {h_norm}");
            assert!(
                qp.max_violation(x) <= 1e-7 * scale,
                "{what}: our point violates the constraints"
            );
            assert!(err <= 1e-3, "{what}: solution differs by {err} (relative)");
            tally.worst_h = tally.worst_h.max(h_norm);
            tally.worst_x = tally.worst_x.max(err);
            tally.worst_objective = tally.worst_objective.max(obj_err);
            tally.solved += 1;
        }
        Oracle::Infeasible => {
            assert_eq!(
                info.status,
                QpStatus::Infeasible,
                "{what}: clarabel infeasible, we {info:?}"
            );
            tally.infeasible += 1;
        }
        Oracle::Other(s) => panic!("{what}: clarabel inconclusive ({s:?})"),
    }
}

#[test]
fn goldfarb_idnani_matches_clarabel_on_recorded_wbc_problems() {
    let mut tally = Tally::default();
    let mut s = Scenario::new(true, WbcSettings::default(), 2026);
    s.disturbance_n = 15.0;
    s.plan_front_right_swing((0.6, 1.0));
    for _ in 0..1100 {
        s.step();
        let t = s.ticks;
        let (x, info) = s.wbc.last_qp_solution();
        compare(
            s.wbc.last_qp(),
            x,
            info,
            &format!("tick {t} WBC"),
            &mut tally,
        );
        if t.is_multiple_of(2) {
            let (x, info) = s.wbc.last_reference_qp_solution();
            compare(
                s.wbc.last_reference_qp(),
                x,
                info,
                &format!("tick {t} reference WBC"),
                &mut tally,
            );
        }
    }
    // Infeasible ones: a hard CLF demanding a decay no torque can produce, from a state 4 cm
    // below the plan. Each tick's problem is compared before the safe command takes over.
    let mut settings = WbcSettings::default();
    settings.clf_mode = ClfMode::Hard;
    settings.clf_rate = ClfRate::Absolute(2000.0);
    let mut s = Scenario::new(false, settings, 7);
    s.reference.q_opt[2] += 0.04;
    for _ in 0..100 {
        s.step();
        let (x, info) = s.wbc.last_qp_solution();
        compare(
            s.wbc.last_qp(),
            x,
            info,
            &format!("hard CLF tick {}", s.ticks),
            &mut tally,
        );
    }
    eprintln!(
        "recorded WBC problems: {} solved (worst relative error: solution {:.2e}, H-norm {:.2e}, objective {:.2e}), {} infeasible",
        tally.solved, tally.worst_x, tally.worst_h, tally.worst_objective, tally.infeasible
    );
    assert!(tally.solved + tally.infeasible >= 1600);
    assert!(tally.solved >= 1000);
    assert!(
        tally.infeasible >= 10,
        "the hard-CLF run must yield infeasible problems"
    );
}
