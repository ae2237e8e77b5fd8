//! The walking loop's 800 Hz part — safety layer, state estimator, plan sample, MRA-WBC — does
//! not touch the heap once running: counted by a global allocator over two gait periods of a
//! Go1 trotting in MuJoCo. Only `RobotController::tick` is counted; the planner (host side,
//! allowed to allocate) runs before each count, and the physics step after it.

use std::cell::RefCell;
use std::rc::Rc;

use alloc_counter::{CountingAllocator, count_allocations};
use nalgebra::Vector3;
use sim::scenario::Scenario;
use sim::walk::{
    EstimatedState, RobotController, RobotPlanner, Route, RouteSegment, SharedRobot,
    StateSourceKind, WALKABLE_TOP_Z_M, WalkConfig, safety_config,
};
use sim::world::World;
use terrain::{GaitSchedule, SafeRegions};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn walk_controller_tick_allocates_nothing() {
    let config = WalkConfig::go1_trot(vec![RouteSegment::straight([1.0, 0.0], 1.0, 0.3)], 2.0);
    let StateSourceKind::Estimator(estimator_settings) = config.state_source else {
        panic!("the default state source is the estimator");
    };
    let mut scn = Scenario::single(config.kind, config.base_height_m);
    scn.sensors = config.sensors;
    let dt = scn.control_dt_s();
    let world = Rc::new(RefCell::new(World::new(scn).unwrap()));
    let (q0, _) = world.borrow().robot_q_v(0);
    let start = Vector3::new(q0[0], q0[1], q0[2]);
    let route = Route::new(start, 0.0, &config.route).unwrap();
    let gait = GaitSchedule::new(0.0, config.gait).unwrap();
    let model = config.kind.model();
    let settings = config.planner_settings();
    let regions =
        SafeRegions::from_boxes(&config.terrain.walkable(), config.region_margin_m).unwrap();
    let mut planner = RobotPlanner::new(&model, settings, regions, gait.clone(), route).unwrap();
    let state =
        EstimatedState::new(&model, estimator_settings, gait, WALKABLE_TOP_Z_M, start).unwrap();
    let mut controller = RobotController::new(
        &model,
        config.wbc.clone(),
        SharedRobot::new(world.clone(), 0),
        safety_config(config.kind),
        state,
        dt,
    )
    .unwrap();

    let ticks_per_period = (config.gait.period_s / dt).round() as u64;
    let (mut counted, mut allocations, mut sent) = (0u64, 0u64, 0u64);
    for k in 0..3 * ticks_per_period {
        // Host side, not counted: a new plan every MPC period from the last estimate.
        if k % config.mpc_period_ticks == 0
            && let Some((t, q, v)) = controller.last_estimate().copied()
            && let Some(plan) = planner.plan(t, &q, &v).plan
        {
            controller.install_plan(plan).unwrap();
        }
        let (result, n) = count_allocations(|| controller.tick().is_ok());
        // The first period warms up (first estimate, first plan, the QP's first active sets).
        if k >= ticks_per_period {
            allocations += n;
            counted += 1;
            sent += u64::from(result);
        }
        world.borrow_mut().step();
    }
    assert_eq!(counted, 2 * ticks_per_period);
    // The ticks really ran the whole chain: commands went out on a walking plan.
    assert!(
        sent >= counted - 4,
        "{sent} of {counted} ticks sent a command"
    );
    assert_eq!(controller.counters().degraded_wbc_ticks, 0);
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in {counted} ticks"
    );
}
