//! Our Goldfarb–Idnani solver against Clarabel on random strictly convex QPs, feasible and
//! infeasible ones, of the WBC QP's size (19 variables, up to 6 equalities, up to 50 inequalities).
#![allow(clippy::needless_range_loop, clippy::field_reassign_with_default)]

mod common;

use common::{Oracle, clarabel_solve};
use mra_wbc::qp::{QpProblem, QpSolver, QpStatus};
use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 19;
const ME: usize = 6;
const MI: usize = 50;

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Sum of uniforms: cheap, bounded, bell-shaped enough for test data.
    (0..4).map(|_| rng.random_range(-1.0..1.0)).sum::<f64>() * 0.9
}

/// A random QP; `infeasible` plants a Farkas certificate (3 inequalities whose normals sum to 0
/// with positive weights while the weighted bounds sum to 1) or an inequality contradicting an
/// equality.
fn random_qp(rng: &mut ChaCha8Rng, infeasible: bool) -> QpProblem<N, ME, MI> {
    let mut qp = QpProblem::<N, ME, MI>::new();
    let a = SMatrix::<f64, N, N>::from_fn(|_, _| normal(rng));
    let reg = 10f64.powf(rng.random_range(-3.0..0.0));
    qp.h = a.transpose() * a + SMatrix::identity() * reg;
    qp.g = SVector::from_fn(|_, _| 3.0 * normal(rng));
    let x_feas = SVector::<f64, N>::from_fn(|_, _| normal(rng));
    let me_used = rng.random_range(0..=ME);
    for e in 0..ME {
        if e < me_used {
            for r in 0..N {
                qp.a_eq[(r, e)] = normal(rng);
            }
        } else {
            // An unused equality row as a repeat of a used one (tests dependent equalities).
            if e > 0 {
                let col = qp.a_eq.column(e - 1).into_owned();
                qp.a_eq.set_column(e, &col);
            } else {
                qp.a_eq[(0, e)] = 1.0;
            }
        }
        qp.b_eq[e] = qp.a_eq.column(e).dot(&x_feas);
    }
    let mi_used = rng.random_range(MI / 2..=MI);
    for i in 0..mi_used {
        for r in 0..N {
            qp.c_in[(r, i)] = normal(rng);
        }
        let slack = if rng.random_bool(0.3) {
            0.0
        } else {
            rng.random_range(0.0..2.0)
        };
        qp.d_in[i] = qp.c_in.column(i).dot(&x_feas) - slack;
    }
    if infeasible {
        if me_used > 0 && rng.random_bool(0.3) {
            // c = a_0 with c·x ≥ b_0 + 1 and a_0·x = b_0.
            let col = qp.a_eq.column(0).into_owned();
            qp.c_in.set_column(0, &col);
            qp.d_in[0] = qp.b_eq[0] + 1.0;
        } else {
            let c1 = qp.c_in.column(0).into_owned();
            let c2 = qp.c_in.column(1).into_owned();
            let (w1, w2) = (rng.random_range(0.2..2.0), rng.random_range(0.2..2.0));
            let c3 = -(c1 * w1 + c2 * w2);
            qp.c_in.set_column(2, &c3);
            // w1 d1 + w2 d2 + d3 = 1 > 0 makes the three rows contradictory.
            qp.d_in[2] = 1.0 - w1 * qp.d_in[0] - w2 * qp.d_in[1];
        }
    }
    qp
}

#[test]
fn goldfarb_idnani_matches_clarabel_on_random_qps() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0042);
    let mut solver = QpSolver::<N, ME, MI>::default();
    let (mut solved, mut infeasible, mut compared) = (0, 0, 0);
    for case in 0..1200 {
        let want_infeasible = case % 4 == 3;
        let qp = random_qp(&mut rng, want_infeasible);
        let info = solver.solve(&qp);
        let oracle = clarabel_solve(&qp);
        match oracle {
            Oracle::Solved { x, objective } => {
                assert_eq!(
                    info.status,
                    QpStatus::Solved,
                    "case {case}: clarabel solved, we {:?}",
                    info
                );
                let ours = solver.solution();
                let scale = 1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let err = ours
                    .iter()
                    .zip(&x)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(
                    err <= 1e-5 * scale,
                    "case {case}: solution differs by {err}"
                );
                let obj_err = (info.objective - objective).abs();
                assert!(
                    obj_err <= 1e-6 * (1.0 + objective.abs()),
                    "case {case}: objective {} vs {objective}",
                    info.objective
                );
                assert!(
                    qp.max_violation(ours) <= 1e-7 * scale,
                    "case {case}: our point violates constraints"
                );
                solved += 1;
            }
            Oracle::Infeasible => {
                assert_eq!(
                    info.status,
                    QpStatus::Infeasible,
                    "case {case}: clarabel infeasible, we {:?}",
                    info
                );
                infeasible += 1;
            }
            Oracle::Other(s) => {
                panic!("case {case}: clarabel inconclusive ({s:?}); regenerate data")
            }
        }
        compared += 1;
    }
    assert_eq!(compared, 1200);
    assert!(
        solved >= 800 && infeasible >= 250,
        "solved {solved}, infeasible {infeasible}"
    );
}

#[test]
fn warm_start_gives_the_same_solution_on_perturbed_problems() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut warm = QpSolver::<N, ME, MI>::default();
    let mut cold = QpSolver::<N, ME, MI>::default();
    let base = random_qp(&mut rng, false);
    let (mut it_warm, mut it_cold) = (0, 0);
    for _ in 0..200 {
        let mut qp = base.clone();
        for v in qp.g.iter_mut() {
            *v += 0.05 * normal(&mut rng);
        }
        cold.reset_warm_start();
        let iw = warm.solve(&qp);
        let ic = cold.solve(&qp);
        assert_eq!(iw.status, QpStatus::Solved);
        assert_eq!(ic.status, QpStatus::Solved);
        assert!((warm.solution() - cold.solution()).amax() < 1e-8);
        it_warm += iw.iterations;
        it_cold += ic.iterations;
    }
    eprintln!("iterations over 200 perturbed solves: warm {it_warm}, cold {it_cold}");
    // Strictly fewer: a warm start that had no effect must fail this test.
    assert!(
        it_warm < it_cold,
        "warm start saved nothing ({it_warm} vs {it_cold} iterations)"
    );
}
