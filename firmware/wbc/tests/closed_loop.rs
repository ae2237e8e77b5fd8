//! Closed loop on the pinned-feet plant (Go1, 10 kg payload, controller assumes 7 kg):
//! adaptation lowers the settled tracking error; every solved QP respects the torque limits and
//! the friction pyramid; the CLF slack keeps the QP feasible and a hard CLF that cannot be met
//! yields the safe command.
#![allow(clippy::needless_range_loop, clippy::field_reassign_with_default)]

mod common;

use common::scenario::{DT, Scenario};
use mra_wbc::{ClfMode, ClfRate, MraWbc, WbcOutput, WbcSettings, WbcStatus};

/// Mean base position error over the last 2 s of an 8 s stand under a ±15 N random push.
fn settled_error(adaptation: bool) -> f64 {
    let mut s = Scenario::new(adaptation, WbcSettings::default(), 11);
    s.disturbance_n = 15.0;
    let (mut sum, mut n) = (0.0, 0);
    while s.time() < 8.0 {
        let out = s.step();
        assert!(
            matches!(
                out.diagnostics.status,
                WbcStatus::Ok | WbcStatus::ClfRelaxed
            ),
            "{:?}",
            out.diagnostics
        );
        if s.time() > 6.0 {
            sum += s.base_position_error();
            n += 1;
        }
    }
    sum / n as f64
}

#[test]
fn adaptation_lowers_the_settled_tracking_error() {
    let off = settled_error(false);
    let on = settled_error(true);
    eprintln!("mean base position error over 6..8 s: adaptation off {off:.5} m, on {on:.5} m");
    // Without adaptation the 3 kg the model misses leaves a sag of about 2 cm.
    assert!(
        off > 0.01,
        "the payload error should be visible without adaptation ({off})"
    );
    assert!(on < 0.5 * off, "adaptive {on} vs non-adaptive {off}");
}

/// Checks the physical limits on an output whose QP was solved.
fn assert_within_limits(wbc: &MraWbc, out: &WbcOutput, contact: &[bool; 4], tick: usize) {
    let s = wbc.settings();
    let bounds = wbc.torque_bounds();
    for j in 0..12 {
        assert!(
            out.tau[j].abs() <= bounds[j] + 1e-6,
            "tick {tick}: joint {j} torque {} > {}",
            out.tau[j],
            bounds[j]
        );
        assert!(
            (out.command.motors[j].tau as f64 - out.tau[j]).abs()
                <= 1e-4 * (1.0 + out.tau[j].abs())
        );
    }
    let mu_p = s.friction / 2f64.sqrt();
    for (i, f) in out.diagnostics.forces.iter().enumerate() {
        if contact[i] {
            let tol = 1e-6 * (1.0 + f.z.abs());
            assert!(
                f.x.abs() <= mu_p * f.z + tol && f.y.abs() <= mu_p * f.z + tol,
                "tick {tick}: leg {i} force {f:?} outside the pyramid"
            );
            // The pyramid is inscribed: the force is inside the true cone too.
            assert!((f.x * f.x + f.y * f.y).sqrt() <= s.friction * f.z + tol);
            assert!(
                f.z >= s.f_normal_min - tol && f.z <= s.f_normal_max + tol,
                "tick {tick}: leg {i} normal force {}",
                f.z
            );
        } else {
            assert!(f.norm() <= 1e-9, "tick {tick}: swing leg {i} force {f:?}");
        }
    }
}

#[test]
fn every_solved_qp_respects_torque_limits_and_friction() {
    // A push, a lifted leg (3 stance feet) and a tight friction coefficient, so limits bind.
    let mut settings = WbcSettings::default();
    settings.friction = 0.3;
    let mut s = Scenario::new(true, settings, 5);
    s.disturbance_n = 40.0;
    s.plan_front_right_swing((1.0, 1.6));
    let (mut solved, mut friction_active, mut swing_ticks, mut infeasible) = (0, 0, 0, 0);
    while s.time() < 3.0 {
        let contact = {
            // The plan for this tick is set inside step(); read it back afterwards.
            let out = s.step();
            (out, s.reference.contact)
        };
        let (out, contact) = contact;
        assert!(out.tau.iter().all(|t| t.is_finite()));
        match out.diagnostics.status {
            WbcStatus::Ok | WbcStatus::ClfRelaxed => {
                assert_within_limits(&s.wbc, &out, &contact, s.ticks);
                solved += 1;
                friction_active += (out.diagnostics.friction_active != 0) as usize;
                swing_ticks += (!contact[0]) as usize;
            }
            WbcStatus::QpFailed => {
                // A 40 N push on μ = 0.3 can leave no admissible force: then the problem must be
                // truly infeasible and the safe command must have been sent.
                let oracle = common::clarabel_solve(s.wbc.last_qp());
                assert!(
                    matches!(oracle, common::Oracle::Infeasible),
                    "tick {}: we failed, clarabel {oracle:?}",
                    s.ticks
                );
                assert_eq!(out.tau, [0.0; 12]);
                infeasible += 1;
            }
            other => panic!("tick {}: {other:?}", s.ticks),
        }
    }
    eprintln!(
        "solved {solved}, infeasible {infeasible}, friction rows active in {friction_active}, swing ticks {swing_ticks}"
    );
    assert!(
        infeasible * 20 < solved,
        "the scenario should mostly be feasible"
    );
    assert!(
        swing_ticks > 400,
        "the swing phase must have been exercised"
    );
}

#[test]
fn swing_foot_tracks_its_trajectory() {
    let mut s = Scenario::new(true, WbcSettings::default(), 3);
    s.plan_front_right_swing((1.0, 2.0));
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    while s.time() < 2.0 {
        s.step();
        if s.time() > 1.2 && s.time() < 1.9 {
            let p = s.plant.foot_positions()[0];
            worst = worst.max((p - s.reference.p_foot_d[0]).norm());
            peak = peak.max(p.z - s.reference.p_proj[0].z);
        }
    }
    eprintln!("swing foot: worst tracking error {worst:.4} m, peak lift {peak:.4} m");
    assert!(
        peak > 0.04,
        "the foot should lift close to the 6 cm apex ({peak})"
    );
    assert!(worst < 0.02, "swing tracking error {worst}");
}

/// A stand 4 cm below the plan's height, so the CLF has work to do.
fn offset_scenario(settings: WbcSettings) -> Scenario {
    let mut s = Scenario::new(false, settings, 2);
    s.reference.q_opt[2] += 0.04;
    s
}

#[test]
fn unattainable_clf_is_relaxed_by_the_slack() {
    let mut settings = WbcSettings::default();
    settings.clf_rate = ClfRate::Absolute(2000.0);
    let mut s = offset_scenario(settings);
    let mut relaxed = 0;
    for _ in 0..200 {
        let out = s.step();
        let d = &out.diagnostics;
        assert!(
            matches!(d.status, WbcStatus::Ok | WbcStatus::ClfRelaxed),
            "{d:?}"
        );
        if d.status == WbcStatus::ClfRelaxed {
            relaxed += 1;
            assert!(d.clf_slack > 0.0);
            assert!(
                d.torque_limits_active != 0 || d.friction_active != 0,
                "only limits can make the CLF unattainable"
            );
        }
        assert_within_limits(&s.wbc, &out, &s.reference.contact, s.ticks);
    }
    assert!(relaxed > 0, "the CLF at λ = 2000/s should need its slack");
}

#[test]
fn hard_clf_that_cannot_be_met_yields_the_safe_command() {
    let mut settings = WbcSettings::default();
    settings.clf_rate = ClfRate::Absolute(2000.0);
    settings.clf_mode = ClfMode::Hard;
    let mut s = offset_scenario(settings.clone());
    let out = s.step();
    assert_eq!(out.diagnostics.status, WbcStatus::QpFailed);
    assert_eq!(out.diagnostics.qp.status, mra_wbc::qp::QpStatus::Infeasible);
    assert_eq!(out.tau, [0.0; 12]);
    for (j, m) in out.command.motors.iter().enumerate() {
        assert!(m.is_finite());
        assert_eq!(m.tau, 0.0);
        assert_eq!(m.kp as f64, settings.safe_kp);
        assert!((m.q as f64 - s.reference.q_opt[7 + j]).abs() < 1e-6);
    }
}

#[test]
fn bad_input_yields_a_status_and_a_safe_command() {
    let mut s = Scenario::new(true, WbcSettings::default(), 9);
    for _ in 0..50 {
        s.step();
    }
    let (q, v, r) = (s.plant.q, s.plant.v, s.reference);
    let theta_before = s.wbc.adaptation_state().beta_hat;
    type Case = Box<dyn Fn(&mut MraWbc) -> WbcOutput>;
    let mut cases: Vec<(&str, Case)> = vec![];
    cases.push((
        "nan q",
        Box::new(move |w| {
            let mut q = q;
            q[8] = f64::NAN;
            *w.tick(&q, &v, &r, DT)
        }),
    ));
    cases.push((
        "inf v",
        Box::new(move |w| {
            let mut v = v;
            v[2] = f64::INFINITY;
            *w.tick(&q, &v, &r, DT)
        }),
    ));
    cases.push((
        "zero quaternion",
        Box::new(move |w| {
            let mut q = q;
            for k in 3..7 {
                q[k] = 0.0;
            }
            *w.tick(&q, &v, &r, DT)
        }),
    ));
    cases.push((
        "nan reference force",
        Box::new(move |w| {
            let mut r = r;
            r.f_opt[1].z = f64::NAN;
            *w.tick(&q, &v, &r, DT)
        }),
    ));
    cases.push((
        "huge finite v",
        Box::new(move |w| {
            let mut v = v;
            v[0] = 1e300;
            *w.tick(&q, &v, &r, DT)
        }),
    ));
    cases.push((
        "huge finite joint angle in the plan",
        Box::new(move |w| {
            let mut r = r;
            r.q_opt[7 + 4] = 1e300;
            *w.tick(&q, &v, &r, DT)
        }),
    ));
    cases.push(("zero dt", Box::new(move |w| *w.tick(&q, &v, &r, 0.0))));
    cases.push(("nan dt", Box::new(move |w| *w.tick(&q, &v, &r, f64::NAN))));
    for (name, case) in &cases {
        let out = case(&mut s.wbc);
        assert_eq!(out.diagnostics.status, WbcStatus::InvalidInput, "{name}");
        assert!(out.command.is_finite(), "{name}");
        assert_no_nan(&out, name);
        assert!(out.tau.iter().all(|t| *t == 0.0), "{name}");
        // Nothing of the last solved tick is reported as this one's.
        let d = &out.diagnostics;
        assert_eq!(d.mu, [0.0; 18], "{name}");
        assert!(d.forces.iter().all(|f| f.norm() == 0.0), "{name}");
        assert_eq!(d.qp.status, mra_wbc::qp::QpStatus::Unsolved, "{name}");
        assert_eq!(
            (d.torque_limits_active, d.friction_active, d.clf_active),
            (0, 0, false)
        );
        assert_eq!(
            s.wbc.adaptation_state().beta_hat,
            theta_before,
            "{name}: state must not change"
        );
    }
    // A slightly denormalized quaternion (integration drift) is normalized, not rejected.
    let mut q_drift = q;
    for k in 3..7 {
        q_drift[k] *= 1.004;
    }
    let out = *s.wbc.tick(&q_drift, &v, &r, DT);
    assert!(matches!(
        out.diagnostics.status,
        WbcStatus::Ok | WbcStatus::ClfRelaxed
    ));
    // Good input again: the controller carries on.
    let out = *s.wbc.tick(&q, &v, &r, DT);
    assert!(matches!(
        out.diagnostics.status,
        WbcStatus::Ok | WbcStatus::ClfRelaxed
    ));
    // A wildly wrong but finite state still never produces NaN.
    let mut q_far = q;
    q_far[0] = 1e6;
    q_far[9] = 40.0;
    let mut v_far = v;
    v_far[7] = 1e5;
    let out = *s.wbc.tick(&q_far, &v_far, &r, DT);
    assert!(
        out.tau.iter().all(|t| t.is_finite()) && out.command.is_finite(),
        "{:?}",
        out.diagnostics.status
    );
    let d = out.diagnostics;
    for x in [
        d.v_clf,
        d.psi_clf,
        d.clf_slack,
        d.eta_norm,
        d.eta_tilde_norm,
    ] {
        assert!(x.is_finite());
    }
    assert_no_nan(&out, "far state");
}

/// No NaN anywhere in an output, diagnostics included (they are logged and plotted).
fn assert_no_nan(out: &WbcOutput, what: &str) {
    let d = &out.diagnostics;
    let mut values: Vec<f64> = vec![
        d.v_clf,
        d.psi_clf,
        d.clf_slack,
        d.clf_rate,
        d.eta_norm,
        d.eta_tilde_norm,
        d.qp.objective,
        d.reference_qp.objective,
    ];
    values.extend(d.theta_hat);
    values.extend(d.alpha_hat);
    values.extend(d.beta_hat);
    values.extend(d.mu);
    values.extend(d.foothold_error);
    values.extend(d.forces.iter().flat_map(|f| f.iter().copied()));
    values.extend(out.tau);
    assert!(
        values.iter().all(|x| !x.is_nan()),
        "{what}: NaN in the output {d:?}"
    );
}

#[test]
fn exact_model_stands_still_on_every_robot() {
    // With the plant equal to the model, the planned forces and zero μ are consistent: the
    // robot must not move (a check of the formulation's signs and frames on every built-in model).
    for (name, model) in [
        ("a1", quad_model::Model::a1()),
        ("go1", quad_model::Model::go1()),
        ("aliengo", quad_model::Model::aliengo()),
    ] {
        let q0 = model.standing_configuration(0.3);
        let mut wbc = MraWbc::new(&model, WbcSettings::default()).unwrap();
        let mut plant = mra_wbc::testbed::Plant::new(model.clone(), q0);
        let mut reference = mra_wbc::WbcReference::standing(q0, model.total_mass() * 9.81);
        reference.p_proj = plant.foot_positions();
        for _ in 0..400 {
            let out = *wbc.tick(&plant.q, &plant.v, &reference, DT);
            assert_eq!(out.diagnostics.status, WbcStatus::Ok, "{name}");
            assert!(plant.step(&out.command, nalgebra::Vector3::zeros(), DT));
        }
        let eta = MraWbc::tracking_error(&plant.q, &plant.v, &reference);
        assert!(eta.norm() < 1e-6, "{name}: drifted by {}", eta.norm());
    }
}

#[test]
fn twenty_second_stand_stays_bounded_with_adaptation() {
    // The paper's stand length: estimates stay inside their bounds, no tick fails, and the error
    // stays settled after the estimates converge.
    let mut s = Scenario::new(true, WbcSettings::default(), 21);
    s.disturbance_n = 15.0;
    let (mut late_worst, mut theta_worst): (f64, f64) = (0.0, 0.0);
    while s.time() < 20.0 {
        let out = s.step();
        assert!(
            matches!(
                out.diagnostics.status,
                WbcStatus::Ok | WbcStatus::ClfRelaxed
            ),
            "{:?}",
            out.diagnostics.status
        );
        let a = s.wbc.adaptation_state();
        assert!(a.beta_bound.normalized_norm_squared(&a.beta_hat) <= 1.0 + 1e-12);
        assert!(a.alpha_bound.normalized_norm_squared(&a.alpha_hat) <= 1.0 + 1e-12);
        theta_worst = theta_worst.max(
            out.diagnostics
                .theta_hat
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs())),
        );
        if s.time() > 10.0 {
            late_worst = late_worst.max(s.base_position_error());
        }
    }
    eprintln!(
        "20 s stand: worst base error after 10 s {late_worst:.4} m, largest |θ̂| {theta_worst:.3}"
    );
    assert!(late_worst < 0.02, "base error {late_worst} after 10 s");
}

#[test]
fn straight_stance_leg_yields_a_status_and_the_safe_command() {
    // A stance leg with a straight knee has a singular 3 x 3 Jacobian: the stance condition
    // cannot be turned into its joint accelerations, and the controller must say so.
    let model = quad_model::Model::go1();
    let mut wbc = MraWbc::new(&model, WbcSettings::default()).unwrap();
    let q_opt = model.standing_configuration(0.3);
    let reference = mra_wbc::WbcReference::standing(q_opt, model.total_mass() * 9.81);
    let mut q = q_opt;
    q[7 + 1] = 0.0; // FR thigh
    q[7 + 2] = 0.0; // FR calf: straight leg
    let out = *wbc.tick(&q, &quad_model::TangentVector::zeros(), &reference, DT);
    assert_eq!(out.diagnostics.status, WbcStatus::SingularStanceLeg);
    assert!(out.command.is_finite());
    assert_eq!(out.tau, [0.0; 12]);
    // The same leg in swing is fine: its joints are then free variables of the QP.
    let mut swing = reference;
    swing.contact[0] = false;
    swing.f_opt[0] = nalgebra::Vector3::zeros();
    let out = *wbc.tick(&q, &quad_model::TangentVector::zeros(), &swing, DT);
    assert_ne!(out.diagnostics.status, WbcStatus::SingularStanceLeg);
    assert!(out.tau.iter().all(|t| t.is_finite()));
}

#[test]
fn iteration_bound_yields_a_status_and_torques_within_limits() {
    // An iteration budget too small for the QP (6 equalities plus a couple of inequalities):
    // the controller must report MaxIterations, keep the torques inside the limits and emit a
    // finite command, never panic or NaN.
    let mut settings = WbcSettings::default();
    settings.qp.max_iterations = 2;
    let mut s = Scenario::new(true, settings, 13);
    s.disturbance_n = 15.0;
    s.plan_front_right_swing((0.05, 0.2));
    let mut hit = 0;
    for _ in 0..200 {
        let out = s.step();
        let d = &out.diagnostics;
        assert!(out.command.is_finite());
        assert_no_nan(&out, "iteration bound");
        if d.status == WbcStatus::MaxIterations {
            hit += 1;
            assert_eq!(d.qp.status, mra_wbc::qp::QpStatus::MaxIterations);
            assert!(d.qp.iterations <= 2 + mra_wbc::formulation::N_EQ);
            for (t, m) in out.tau.iter().zip(s.wbc.torque_bounds()) {
                assert!(t.abs() <= *m, "torque {t} beyond {m}");
            }
        }
    }
    assert!(hit > 0, "the iteration bound was never reached");
}

#[test]
fn hybrid_command_and_switching_adaptation_at_run_time() {
    // The per-motor command carries q_opt's joints, v_opt's joint rates, the QP torque and the
    // stance or swing gains by the leg's contact state; set_adaptation(false) zeroes θ̂ and
    // skips the reference WBC, and switching back on re-seeds the reference model.
    let mut settings = WbcSettings::default();
    settings.stance_motor_kd = 0.5;
    settings.swing_motor_kp = 3.0;
    settings.swing_motor_kd = 0.25;
    let mut s = Scenario::new(true, settings, 17);
    s.plan_front_right_swing((0.5, 1.5));
    s.reference.v_opt[6 + 4] = 0.1;
    let mut q_tick = s.plant.q;
    let mut out = s.step();
    while s.time() < 1.0 {
        q_tick = s.plant.q;
        out = s.step();
    }
    let r = s.reference;
    assert!(!r.contact[0] && r.contact[1]);
    // Stance joints get the rates that keep their feet still under the planned base twist
    // (`mra_wbc::stance`), not the plan's own (the 0.1 rad/s set above): at the state the tick
    // was computed at.
    let (nominal, _) = mra_wbc::testbed::payload_models();
    let mut data = quad_model::Data::new(&nominal);
    quad_model::compute_foot_jacobians(&nominal, &mut data, &q_tick);
    let v_set = mra_wbc::stance::stance_consistent_velocity(&data, &r.contact, &r.v_opt);
    assert_ne!(v_set[6 + 4], 0.1);
    for (j, m) in out.command.motors.iter().enumerate() {
        assert_eq!(m.q, r.q_opt[7 + j] as f32);
        let expected = if r.contact[j / 3] {
            v_set[6 + j]
        } else {
            r.v_opt[6 + j]
        };
        assert_eq!(m.dq, expected as f32, "motor {j}");
        assert_eq!(m.tau, out.tau[j] as f32);
        let (kp, kd) = if j < 3 { (3.0, 0.25) } else { (0.0, 0.5) };
        assert_eq!((m.kp, m.kd), (kp, kd), "motor {j}");
    }
    let theta = out.diagnostics.theta_hat;
    assert!(theta.iter().any(|t| *t != 0.0), "θ̂ should have adapted");
    assert_eq!(
        out.diagnostics.reference_qp.status,
        mra_wbc::qp::QpStatus::Solved
    );

    s.wbc.set_adaptation(false);
    let out = s.step();
    assert!(!s.wbc.adaptation());
    assert_eq!(out.diagnostics.theta_hat, [0.0; 6]);
    assert_eq!(
        out.diagnostics.reference_qp.status,
        mra_wbc::qp::QpStatus::Unsolved
    );
    s.wbc.set_adaptation(true);
    let out = s.step();
    assert!(out.diagnostics.reference_reset);
    assert_eq!(
        out.diagnostics.reference_qp.status,
        mra_wbc::qp::QpStatus::Solved
    );
}
