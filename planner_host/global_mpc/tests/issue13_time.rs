//! Issue 13: the global MPC must not take time going backwards as a normal update.

mod common;

use common::{settings_at, sphere_then_wall, start, target, team_mpc};
use global_mpc::{FlatGround, MpcStatus};

#[test]
fn issue13_time_going_backwards_is_not_solved_and_keeps_the_plan() {
    let mut mpc = team_mpc(settings_at(0.35), &sphere_then_wall(), target(3.5, 0.0));
    let x = start(0.35);
    for i in 0..3 {
        let r = mpc.update(i as f64 * 0.1, &x, &FlatGround(0.0));
        assert!(
            matches!(r.status, MpcStatus::Solved | MpcStatus::ConstraintViolation),
            "{:?}",
            r.status
        );
    }
    let before = mpc.trajectory().clone();
    let r = mpc.update(0.1, &x, &FlatGround(0.0));
    assert_eq!(r.status, MpcStatus::InvalidInput);
    assert_eq!(mpc.trajectory(), &before, "the plan is kept");
    // The same time again is another iteration, and after reset() time may start over.
    assert_ne!(
        mpc.update(0.2, &x, &FlatGround(0.0)).status,
        MpcStatus::InvalidInput
    );
    mpc.reset();
    assert_ne!(
        mpc.update(0.0, &x, &FlatGround(0.0)).status,
        MpcStatus::InvalidInput
    );
}
