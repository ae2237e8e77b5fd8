//! A failed update must not publish its plan (bug B: infeasible QPs published a plan with
//! dynamics defects of 1.6e6 and torques far outside their bounds, and the caller took it).
//! The update is rejected, the report says so, and `trajectory()` is the last accepted plan,
//! braked to rest at its end or before its first node that now collides.

mod common;

use common::{settings_at, start, target, team_mpc};
use global_mpc::{FlatGround, GlobalMpc, MpcStatus, Obstacle, PayloadState, PlanRejection};
use nalgebra::Vector3;

/// The team walks 2 s towards x = 3 m with nothing in the way (every update accepted), then a
/// wall appears 5 mm in front of the payload's clearance sphere: at 0.3 m/s it cannot stop
/// within the next node (30 N brakes 7 kg by 2 cm in 0.1 s, it travels 3 cm), so every QP of
/// the update is infeasible.
fn wall_appears_in_front() -> (GlobalMpc, f64, PayloadState, global_mpc::UpdateReport) {
    wall_appears_in_front_with(None, None)
}

/// [`wall_appears_in_front`] with the QP solver's iteration cap and the defect tolerance set.
fn wall_appears_in_front_with(
    max_iter: Option<usize>,
    reject_defect_max: Option<f64>,
) -> (GlobalMpc, f64, PayloadState, global_mpc::UpdateReport) {
    let mut settings = settings_at(0.35);
    settings.reject_defect_max = reject_defect_max.unwrap_or(settings.reject_defect_max);
    if let (Some(m), global_mpc::QpBackend::Ocp(qp)) = (max_iter, &mut settings.backend) {
        qp.max_iter = m;
    }
    settings.sqp_iterations = 2;
    settings.route.enabled = false;
    let mut mpc = team_mpc(settings, &[], target(3.0, 0.0));
    let dt = 0.1;
    let mut x = start(0.35);
    let mut t = 0.0;
    for i in 0..20 {
        t = i as f64 * dt;
        let r = mpc.update(t, &x, &FlatGround(0.0));
        assert!(r.plan_accepted, "update {i}: {r:?}");
        x = mpc.trajectory().sample(t + dt).unwrap();
    }
    t += dt;
    assert!(x.v.x > 0.25, "walking at {}", x.v.x);
    let face = x.p.x + 0.10 + 0.005;
    let wall = Obstacle::box_from_corners(
        Vector3::new(face, -3.0, 0.0),
        Vector3::new(face + 0.3, 3.0, 1.5),
    );
    mpc.set_obstacles(&[wall]).unwrap();
    let report = mpc.update(t, &x, &FlatGround(0.0));
    (mpc, t, x, report)
}

#[test]
fn infeasible_update_keeps_the_last_accepted_plan_within_bounds() {
    let (mpc, t, _x, report) = wall_appears_in_front();
    assert!(!report.plan_accepted, "{report:?}");
    let why = report.rejection.expect("a rejected update says why");
    eprintln!("status {:?}, rejection {why:?}", report.status);
    assert!(
        matches!(
            why,
            PlanRejection::QpFailed(_)
                | PlanRejection::DynamicsDefect { .. }
                | PlanRejection::InputBounds { .. }
                | PlanRejection::NonFinite
        ),
        "{why:?}"
    );
    assert_ne!(report.status, MpcStatus::Solved);
    let accepted = mpc
        .last_accepted_plan()
        .expect("20 accepted updates")
        .clone();
    let plan = mpc.trajectory();
    // The published plan is the last accepted one, on its node times, up to now; the accepted
    // plan runs into the wall from its next node on, so the team stops where it is now (the
    // last pose of the accepted plan that clears the wall) and stays there at rest.
    assert_eq!(plan.times_s, accepted.times_s);
    assert!(
        accepted.t0_s < t,
        "the accepted plan is the previous update's"
    );
    let tol = mpc.settings().violation_tolerance;
    let bodies = mpc.collision_spheres().len();
    let clears = |x: &PayloadState| {
        (0..bodies).all(|b| {
            mpc.obstacles()
                .iter()
                .all(|o| mpc.barrier_value(b, o, x) >= -tol)
        })
    };
    assert!(
        !accepted.states.iter().all(clears),
        "the accepted plan runs into the wall"
    );
    let now = accepted.sample(t).unwrap();
    for (k, (a, b)) in plan.states.iter().zip(&accepted.states).enumerate() {
        if plan.times_s[k] <= t {
            assert_eq!(a, b, "node {k}");
        } else {
            assert!(clears(a), "node {k} at {} is in the wall", a.p);
            assert!(
                (a.p - now.p).norm() < 1e-9,
                "node {k}: stopped at {}",
                now.p
            );
            assert_eq!(a.v, Vector3::zeros(), "node {k}");
        }
    }
    // Every input within bounds (braking from 0.3 m/s within one node takes 21 N of 30), every
    // state finite, the positions following the velocities.
    let s = mpc.settings();
    for (k, u) in plan.inputs.iter().enumerate() {
        for (i, &ui) in u.iter().enumerate() {
            assert!(
                ui >= s.u_min[i] - 1e-9 && ui <= s.u_max[i] + 1e-9,
                "input {i} at node {k}: {ui}"
            );
        }
    }
    assert!(plan.states.iter().all(PayloadState::is_finite));
    let worst = plan
        .states
        .windows(2)
        .map(|w| (w[1].p - w[0].p - 0.05 * (w[0].v + w[1].v)).amax())
        .fold(0.0, f64::max);
    assert!(worst < 2e-2, "positions follow the velocities: {worst}");
    let end = plan.sample(plan.end_time_s() + 10.0).unwrap();
    assert!(end.v.norm() < 1e-12 && (end.p - now.p).norm() < 1e-9);
    assert_eq!(plan.inputs.last().unwrap(), &[0.0; 6]);
    assert_eq!(plan.sample_input(plan.end_time_s() + 10.0), Some([0.0; 6]));
}

#[test]
fn rejected_updates_in_a_row_keep_the_same_fallback_and_the_next_good_update_is_taken() {
    let (mut mpc, t, x, first) = wall_appears_in_front();
    assert!(!first.plan_accepted);
    let fallback = mpc.trajectory().clone();
    // The wall stays: the team, following the fallback, keeps failing; the plan stays put.
    let next = fallback.sample(t + 0.1).unwrap();
    let again = mpc.update(t + 0.1, &next, &FlatGround(0.0));
    if !again.plan_accepted {
        assert_eq!(mpc.trajectory(), &fallback);
    }
    // The wall is removed: the next update is accepted and published.
    mpc.set_obstacles(&[]).unwrap();
    let ok = mpc.update(t + 0.2, &x, &FlatGround(0.0));
    assert!(ok.plan_accepted && ok.rejection.is_none(), "{ok:?}");
    assert_eq!(mpc.trajectory().t0_s, t + 0.2);
    assert_eq!(mpc.last_accepted_plan(), Some(mpc.trajectory()));
}

#[test]
fn a_failed_first_update_holds_the_measured_state_at_rest() {
    let mut settings = settings_at(0.35);
    settings.route.enabled = false;
    let sphere = Obstacle::Sphere {
        center: Vector3::new(0.05, 0.0, 0.35),
        radius_m: 0.2,
    };
    let mut mpc = team_mpc(settings, &[sphere], target(2.0, 0.0));
    let mut x0 = start(0.35);
    x0.v.x = 0.2;
    let report = mpc.update(1.0, &x0, &FlatGround(0.0));
    assert_eq!(report.status, MpcStatus::InfeasibleStart);
    assert_eq!(report.rejection, Some(PlanRejection::InfeasibleStart));
    assert!(!report.plan_accepted && mpc.last_accepted_plan().is_none());
    let plan = mpc.trajectory();
    assert_eq!(plan.t0_s, 1.0);
    for s in &plan.states {
        assert_eq!(s.p, x0.p);
        assert_eq!(s.v, Vector3::zeros());
    }
}

/// With the interior point capped at 3 iterations the infeasible QPs return their iterate as
/// `MaxIterations`, which the real-time iteration applies as a step (bug B published such
/// steps). Here the iterate's worst defect is about 4e-3; with the tolerance below that, the
/// check rejects the plan for its defect and the fallback is published.
#[test]
fn capped_qp_iterates_that_break_the_dynamics_are_rejected() {
    let (mpc, _t, _x, report) = wall_appears_in_front_with(Some(3), Some(1e-3));
    eprintln!(
        "{:?}, {:?}, capped QPs {}",
        report.status, report.rejection, report.qp_max_iterations
    );
    assert!(report.qp_max_iterations > 0);
    assert!(!report.plan_accepted);
    let Some(PlanRejection::DynamicsDefect { defect, .. }) = report.rejection else {
        panic!("{:?}", report.rejection);
    };
    assert!(defect > 1e-3);
    assert_eq!(
        mpc.trajectory().times_s,
        mpc.last_accepted_plan().unwrap().times_s
    );
}
