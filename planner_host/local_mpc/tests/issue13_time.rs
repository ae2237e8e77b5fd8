//! Issue 13: the local MPC's update time must be a plausible, non-decreasing run time in seconds.

mod common;

use common::*;
use local_mpc::*;
use nalgebra::Vector3;

#[test]
fn issue13_t_now_in_nanoseconds_is_invalid_input_not_solved() {
    let mut h = flat_trot(Vector3::new(0.3, 0.0, 0.0), LocalMpcSettings::default());
    walk(&mut h, 2);
    let before = h.mpc.plan().unwrap().clone();
    // A monotonic clock in ns passed as s: every node offset rounds away at 1.7e18. (The
    // contacts of the last update: the footstep planner is not under test here.)
    h.t = 1.7e18;
    let info = h.update_with(h.last_contacts.clone());
    assert!(
        matches!(info.status, UpdateStatus::InvalidInput(_)),
        "{info:?}"
    );
    assert_eq!(h.mpc.plan().unwrap().times_s, before.times_s, "plan kept");
}

#[test]
fn issue13_time_going_backwards_is_invalid_input_until_reset() {
    let mut h = flat_trot(Vector3::new(0.3, 0.0, 0.0), LocalMpcSettings::default());
    walk(&mut h, 3);
    let now = h.t;
    h.t = now - 0.05;
    let info = h.update_with(h.last_contacts.clone());
    assert!(
        matches!(info.status, UpdateStatus::InvalidInput(_)),
        "{info:?}"
    );
    // The same time again is fine (another iteration on the same grid).
    h.t = now;
    assert_eq!(h.update().status, UpdateStatus::Solved);
    // After reset() time may start over.
    h.mpc.reset();
    h.t = 0.0;
    assert_eq!(h.update().status, UpdateStatus::Solved);
}
