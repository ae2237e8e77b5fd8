//! Multiple-shooting consistency of the local MPC: the gaps it reports are those of the real-time
//! iteration's warm start, not of a mismatch between the simulated model and its linearization.
//!
//! Repeating `update` at a fixed time and state re-solves one and the same problem from the last
//! plan (the shift onto an identical grid is the identity), i.e. runs a full SQP. With the exact
//! gaps in the QP's dynamics rows and the full step, the gaps must then contract fast (about
//! quadratically, inexact only through the neglected variation of the leg Jacobian) to round-off.
//! A shooting integrator that differed from the map whose Jacobian the QP uses, a gap left out of
//! the QP or a damped step would stall them at a finite level instead.

mod common;

use common::*;
use local_mpc::*;
use nalgebra::Vector3;

/// Largest gap `Φ(x_k, u_k) − x_{k+1}` of the latest plan under the public prediction model.
fn plan_gap(h: &mut Harness) -> f64 {
    let plan = h.mpc.plan().expect("a plan").clone();
    let mut worst: f64 = 0.0;
    for k in 0..plan.modes.len() {
        let dt = plan.times_s[k + 1] - plan.times_s[k];
        let (x_next, _) = h
            .mpc
            .predict(&plan.states[k], &plan.inputs[k], plan.modes[k], dt);
        worst = worst.max((x_next - plan.states[k + 1]).amax());
    }
    worst
}

#[test]
fn sqp_iterations_at_fixed_time_close_the_shooting_gaps() {
    let mut h = flat_trot(Vector3::new(0.3, 0.0, 0.0), LocalMpcSettings::default());
    // Mid-trot, so swings, touchdowns and the coarse tail are all in the horizon.
    walk(&mut h, 8);
    let mut defects = Vec::new();
    for _ in 0..8 {
        let info = h.update();
        assert_eq!(info.status, UpdateStatus::Solved, "{info:?}");
        defects.push(info.defect_inf_norm);
    }
    let final_gap = plan_gap(&mut h);
    println!(
        "gaps over SQP iterations at fixed time: {defects:?}, after the last step {final_gap:.2e}"
    );
    // The warm start of a moving grid is far from consistent (this is what the bench reports)...
    assert!(defects[0] > 1e-2, "{defects:?}");
    // ...but each full step removes most of the remaining gap, down to round-off.
    for w in defects.windows(2) {
        if w[0] > 1e-7 {
            assert!(w[1] < 0.5 * w[0], "gaps do not contract: {defects:?}");
        }
    }
    assert!(defects[7] < 1e-6, "{defects:?}");
    // The plan handed out is consistent with the public prediction model, too.
    assert!(final_gap < 1e-6, "final plan gap {final_gap}");
}
