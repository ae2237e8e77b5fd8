//! Issue 13: the global MPC must not take time going backwards, or a clock in nanoseconds passed
//! as seconds, as a normal update.

mod common;

use common::{settings_at, sphere_then_wall, start, target, team_mpc};
use global_mpc::{FlatGround, MAX_T_NOW_S, MpcStatus};

fn planned(status: MpcStatus) -> bool {
    matches!(status, MpcStatus::Solved | MpcStatus::ConstraintViolation)
}

#[test]
fn issue13_time_going_backwards_is_not_solved_and_keeps_the_plan() {
    let mut mpc = team_mpc(settings_at(0.35), &sphere_then_wall(), target(3.5, 0.0));
    let x = start(0.35);
    for i in 0..3 {
        let r = mpc.update(i as f64 * 0.1, &x, &FlatGround(0.0));
        assert!(planned(r.status), "{:?}", r.status);
    }
    let before = mpc.trajectory().clone();
    let r = mpc.update(0.1, &x, &FlatGround(0.0));
    assert!(
        matches!(r.status, MpcStatus::InvalidInput(why) if why.contains("earlier")),
        "{:?}",
        r.status
    );
    assert_eq!(mpc.trajectory(), &before, "the plan is kept");
    // The same time again is another iteration, and after reset() time may start over.
    assert!(planned(mpc.update(0.2, &x, &FlatGround(0.0)).status));
    mpc.reset();
    assert!(planned(mpc.update(0.0, &x, &FlatGround(0.0)).status));
}

/// t = 1.7e18 (a nanosecond clock passed as seconds) runs forward from any plan, so the check
/// against time going back let it through, and every node time t + k·dt rounded to t (one f64
/// step there is 256 s). It is refused with the reason, against the local MPC's bound
/// (`MAX_T_NOW_S`, one definition for both), before and after a plan exists; the bound itself
/// still plans.
#[test]
fn issue13_a_nanosecond_clock_passed_as_seconds_is_refused_with_a_clear_error() {
    let mut mpc = team_mpc(settings_at(0.35), &sphere_then_wall(), target(3.5, 0.0));
    let x = start(0.35);
    let ns_as_s = 1.7e18;
    let refused = |status: MpcStatus| matches!(status, MpcStatus::InvalidInput(why) if why.contains("MAX_T_NOW_S"));
    let r = mpc.update(ns_as_s, &x, &FlatGround(0.0));
    assert!(refused(r.status), "{:?}", r.status);
    for i in 0..3 {
        assert!(planned(
            mpc.update(i as f64 * 0.1, &x, &FlatGround(0.0)).status
        ));
    }
    let before = mpc.trajectory().clone();
    for t in [ns_as_s, MAX_T_NOW_S * 1.000_001] {
        let r = mpc.update(t, &x, &FlatGround(0.0));
        assert!(refused(r.status), "t = {t}: {:?}", r.status);
        assert_eq!(mpc.trajectory(), &before, "the plan is kept");
    }
    let r = mpc.update(MAX_T_NOW_S, &x, &FlatGround(0.0));
    assert!(planned(r.status), "{:?}", r.status);
    let times = &mpc.trajectory().times_s;
    assert!(
        times.windows(2).all(|w| w[1] > w[0]),
        "node times still increase at the bound"
    );
}
