//! A swing that finds no foothold steps in place instead of failing the whole contact plan
//! (issue 16: one swing that could not be planned anywhere in the horizon made every update
//! fail, with no fallback).

use local_mpc::footsteps::{FootstepInput, FootstepPlanner, STEP_IN_PLACE_REACH_M};
use nalgebra::Vector3;
use terrain::{FootholdSettings, GaitParams, GaitSchedule, SafeRegions, SwingSettings, TerrainBox};

/// Feet of a robot standing at the origin, 0.2 m ahead and behind, 0.15 m to the sides.
fn feet() -> [Vector3<f64>; 4] {
    [
        Vector3::new(0.2, 0.15, 0.0),
        Vector3::new(0.2, -0.15, 0.0),
        Vector3::new(-0.2, 0.15, 0.0),
        Vector3::new(-0.2, -0.15, 0.0),
    ]
}

/// A footstep planner with the default settings on the top of `ground` (2 cm margin).
fn planner_on(ground: TerrainBox) -> FootstepPlanner {
    let regions = SafeRegions::from_boxes(&[ground], 0.02).unwrap();
    FootstepPlanner::new(
        regions,
        FootholdSettings::default(),
        SwingSettings::default(),
    )
    .unwrap()
}

#[test]
fn a_swing_with_no_foothold_in_reach_steps_in_place_and_the_plan_stands() {
    // The floor ends 0.3 m ahead and nothing follows; the target runs on at 1 m/s, so the
    // touchdowns late in the 3 s horizon have no region within the legs' reach.
    let floor = TerrainBox::from_bounds(-2.0, 0.3, -1.0, 1.0, -0.5, 0.0);
    let mut planner = planner_on(floor);
    let gait = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.6)).unwrap();
    let feet = feet();
    let hips = feet.map(|f| Vector3::new(f.x, f.y, 0.3));
    let v_des = Vector3::new(1.0, 0.0, 0.0);
    let input = FootstepInput {
        t_now_s: 0.0,
        horizon_s: 3.0,
        feet: &feet,
        v: Vector3::zeros(),
        v_des,
        z_des_m: 0.3,
    };
    let plan = planner
        .plan(&gait, &input, |leg, t| hips[leg] + v_des * t)
        .expect("the plan stands: the unreachable swings step in place");
    assert!(planner.fallbacks() > 0);
    let regions = planner.regions();
    let mut landings = 0;
    for leg in 0..4 {
        for swing in &plan.swings[leg] {
            let td = &swing.touchdown;
            let d = regions.signed_distance(td.region, &td.p_proj.xy()).unwrap();
            assert!(
                d <= 1e-9,
                "leg {leg}: landing {} outside its region",
                td.p_proj
            );
            landings += 1;
        }
        // The last landing is on the floor, not past its end.
        let last = plan.swings[leg].last().unwrap();
        assert!(last.touchdown.p_proj.x <= 0.3, "leg {leg}");
    }
    assert!(landings >= 4 * 5, "{landings} landings");
}

#[test]
fn a_foot_far_from_every_region_still_fails_the_plan() {
    // The only region is 1 m away from every foot: no step in place can land, the error stands.
    let far = TerrainBox::from_bounds(1.5, 3.0, -1.0, 1.0, -0.5, 0.0);
    let mut planner = planner_on(far);
    let gait = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.6)).unwrap();
    let feet = feet();
    const { assert!(STEP_IN_PLACE_REACH_M < 1.0) };
    let input = FootstepInput {
        t_now_s: 0.0,
        horizon_s: 3.0,
        feet: &feet,
        v: Vector3::zeros(),
        v_des: Vector3::zeros(),
        z_des_m: 0.3,
    };
    let hips = feet.map(|f| Vector3::new(f.x, f.y, 0.3));
    assert!(planner.plan(&gait, &input, |leg, _| hips[leg]).is_err());
}
