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

/// Issue 13 (found while fixing the update time): the footstep planner, asked for a plan at
/// t = 1.7e18 s (nanoseconds passed as seconds), looped for good, since a gait period is below
/// the resolution of an f64 there. It must refuse the time instead.
#[test]
fn issue13_footstep_planning_at_a_nanosecond_clock_is_refused_not_a_hang() {
    use local_mpc::footsteps::{FootstepError, FootstepInput, FootstepPlanner};
    use terrain::{
        FootholdSettings, GaitParams, GaitSchedule, SafeRegions, SwingSettings, TerrainBox,
    };

    let model = quad_model::Model::go1();
    let floor = TerrainBox::from_bounds(-5.0, 5.0, -5.0, 5.0, -0.5, 0.0);
    let regions = SafeRegions::from_boxes(&[floor], 0.02).unwrap();
    let mut footsteps = FootstepPlanner::new(
        regions,
        FootholdSettings::default(),
        SwingSettings::default(),
    )
    .unwrap();
    let gait = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.6)).unwrap();
    let feet: [Vector3<f64>; 4] = core::array::from_fn(|i| {
        model.hip_position(quad_model::Leg::ALL[i]) - Vector3::new(0.0, 0.0, 0.28)
    });
    for (t_now_s, horizon_s) in [
        (1.7e18, 3.0),
        (f64::NAN, 3.0),
        (0.0, f64::INFINITY),
        (0.0, -1.0),
    ] {
        let input = FootstepInput {
            t_now_s,
            horizon_s,
            feet: &feet,
            v: Vector3::zeros(),
            v_des: Vector3::zeros(),
            z_des_m: 0.28,
        };
        let hip = |leg: usize, _t: f64| model.hip_position(quad_model::Leg::ALL[leg]);
        assert!(
            matches!(
                footsteps.plan(&gait, &input, hip),
                Err(FootstepError::InvalidTime)
            ),
            "t = {t_now_s}, horizon = {horizon_s}"
        );
    }
}
