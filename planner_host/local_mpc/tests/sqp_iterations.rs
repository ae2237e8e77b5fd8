//! More SQP iterations per update close the multiple-shooting gaps of the plan handed out
//! (issue 15, item 6: what the real-time iteration leaves, and what a second iteration buys).

use local_mpc::planner::{PlannerSettings, RobotPlanner};
use local_mpc::route::{Route, RouteSegment};
use nalgebra::Vector3;
use quad_model::{RobotKind, TangentVector};
use terrain::{GaitParams, GaitSchedule, SafeRegions, TerrainBox};

/// Largest gap `Φ(x_k, u_k) − x_{k+1}` of the planner's last plan under its prediction model.
fn plan_gap(planner: &mut RobotPlanner) -> f64 {
    let mpc = planner.mpc_mut();
    let plan = mpc.plan().expect("a plan").clone();
    (0..plan.modes.len())
        .map(|k| {
            let dt = plan.times_s[k + 1] - plan.times_s[k];
            let (x_next, _) = mpc.predict(&plan.states[k], &plan.inputs[k], plan.modes[k], dt);
            (x_next - plan.states[k + 1]).amax()
        })
        .fold(0.0, f64::max)
}

/// A Go1 standing on flat ground, asked to trot off at 0.3 m/s: its first plan's largest gap
/// after `sqp_iterations` iterations.
fn first_plan_gap(sqp_iterations: usize) -> f64 {
    let kind = RobotKind::Go1;
    let model = kind.model();
    let settings = PlannerSettings {
        sqp_iterations,
        ..PlannerSettings::unitree_trot_for(kind)
    };
    let q = model.standing_configuration(settings.base_height_m);
    let start = Vector3::new(q[0], q[1], q[2]);
    let route = Route::new(start, 0.0, &[RouteSegment::straight([1.0, 0.0], 2.0, 0.3)]).unwrap();
    let floor = TerrainBox::from_bounds(-2.0, 4.0, -2.0, 2.0, -0.5, 0.0);
    let regions = SafeRegions::from_boxes(&[floor], 0.05).unwrap();
    let gait = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.6)).unwrap();
    let mut planner = RobotPlanner::new(&model, settings, regions, gait, route).unwrap();
    let outcome = planner.plan(0.0, &q, &TangentVector::zeros());
    assert!(outcome.plan.is_some(), "{:?}", outcome.info);
    plan_gap(&mut planner)
}

#[test]
fn a_second_sqp_iteration_shrinks_the_shooting_gaps_of_the_plan() {
    let one = first_plan_gap(1);
    let two = first_plan_gap(2);
    println!("largest gap of the first plan: 1 iteration {one:.3e}, 2 iterations {two:.3e}");
    assert!(one > 1e-6, "{one}");
    assert!(two < 0.5 * one, "1 iteration {one}, 2 iterations {two}");
}
