//! The firmware node's safety across processes, on the standing mock HAL (real clock, short
//! settings): malformed plans of every kind are rejected and counted and leave the tracked plan
//! alone; a plan gone stale, or the planner's node reported dead, takes the robot to the safe
//! stand and then to damping; a fresh plan ends a stand but not damping; a robot that answers
//! late at start-up is tracked as any other, one that goes silent is damped and says so.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use firmware::config::SupervisionConfig;
use firmware::node::FirmwareNode;
use firmware::standing::{StandingHal, standing_plan};
use firmware::{EstimatedState, RobotController, Tracking};
use hal::clock::monotonic_ns;
use hal::safety::SafetyConfig;
use hal::{MotorMode, RobotCommand};
use mra_wbc::WbcSettings;
use nalgebra::Vector3;
use quad_model::Model;
use robot_messages::{FirmwareMode, Header, RobotPlanMsg};
use state_estimator::EstimatorSettings;
use terrain::{GaitParams, GaitSchedule};

const ROBOT: u32 = 3;

fn node(supervision: SupervisionConfig) -> (FirmwareNode<StandingHal>, Arc<AtomicBool>) {
    node_on(supervision, StandingHal::new(&Model::go1(), 0.3))
}

fn node_on(
    supervision: SupervisionConfig,
    hal: StandingHal,
) -> (FirmwareNode<StandingHal>, Arc<AtomicBool>) {
    let model = Model::go1();
    let gait = GaitSchedule::new(0.0, GaitParams::stand(0.5)).unwrap();
    let estimator = EstimatedState::new(
        &model,
        EstimatorSettings::default(),
        gait,
        0.0,
        Vector3::zeros(),
    )
    .unwrap();
    let controller = RobotController::new(
        &model,
        WbcSettings::default(),
        hal,
        SafetyConfig::go1(),
        estimator,
        1.25e-3,
    )
    .unwrap();
    let dead = Arc::new(AtomicBool::new(false));
    (
        FirmwareNode::new(controller, ROBOT, supervision, dead.clone()),
        dead,
    )
}

/// A valid standing plan from now, sequence `seq`.
fn plan(seq: u64, horizon_s: f64) -> RobotPlanMsg {
    let model = Model::go1();
    let q = model.standing_configuration(0.3);
    RobotPlanMsg {
        header: Header::new(ROBOT, seq, monotonic_ns()),
        plan: standing_plan(&model, &q, monotonic_ns() as f64 * 1e-9, horizon_s, seq),
    }
}

fn ticks(node: &mut FirmwareNode<StandingHal>, n: usize) {
    for _ in 0..n {
        node.tick();
        std::thread::sleep(Duration::from_micros(1250));
    }
}

/// Ticks until the node is in `mode` (at most 2 s of ticks); the time it took, s.
fn tick_until(node: &mut FirmwareNode<StandingHal>, mode: FirmwareMode) -> f64 {
    let start = std::time::Instant::now();
    while node.mode() != mode {
        assert!(
            start.elapsed() < Duration::from_secs(2),
            "still {:?}, waiting for {mode:?}",
            node.mode()
        );
        ticks(node, 1);
    }
    start.elapsed().as_secs_f64()
}

fn last_command(node: &FirmwareNode<StandingHal>) -> RobotCommand {
    *node.controller().safety().inner().last_command()
}

fn assert_every_motor_damped(node: &FirmwareNode<StandingHal>) {
    assert!(
        last_command(node)
            .motors
            .iter()
            .all(|m| m.mode == MotorMode::Damping)
    );
}

#[test]
fn firmware_rejects_and_counts_every_kind_of_malformed_plan() {
    let (mut node, _) = node(SupervisionConfig::default());
    ticks(&mut node, 4);
    assert_eq!(node.mode(), FirmwareMode::WaitingForPlan);
    assert!(node.on_plan(&plan(10, 1.0), monotonic_ns()));
    ticks(&mut node, 2);
    assert_eq!(node.mode(), FirmwareMode::Tracking);
    let tracked = *node.controller().plan();
    let mut bad = Vec::new();
    let mut p = plan(11, 1.0);
    p.plan.nodes[1].v[4] = f64::NAN;
    bad.push(("NaN", p));
    let mut p = plan(12, 1.0);
    p.plan.nodes[0].q[7] = 1e9;
    bad.push(("out of bounds", p));
    let mut p = plan(13, 1.0);
    p.header.version = 2;
    bad.push(("wrong message version", p));
    let mut p = plan(14, 1.0);
    p.plan.version = 9;
    bad.push(("wrong plan version", p));
    let mut p = plan(15, 1.0);
    p.plan.t_state_s -= 1.0;
    bad.push(("time backwards", p));
    let mut p = plan(16, 1.0);
    p.plan.nodes[1].t_s = p.plan.nodes[0].t_s;
    bad.push(("node times not increasing", p));
    bad.push(("sequence not increasing", plan(10, 1.0)));
    let mut p = plan(17, 1.0);
    p.header.robot = ROBOT + 1;
    bad.push(("another robot's", p));
    let mut p = plan(18, 1.0);
    p.plan.node_count = 1000;
    bad.push(("node count", p));
    for (what, p) in &bad {
        assert!(!node.on_plan(p, monotonic_ns()), "{what} plan accepted");
    }
    assert_eq!(node.diagnostics().plans_rejected, bad.len() as u64);
    assert_eq!(node.diagnostics().plans_accepted, 1);
    assert_eq!(*node.controller().plan(), tracked);
    ticks(&mut node, 4);
    assert_eq!(node.mode(), FirmwareMode::Tracking);
    // The next valid plan goes through.
    assert!(node.on_plan(&plan(19, 1.0), monotonic_ns()));
}

#[test]
fn firmware_stands_on_a_stale_plan_then_damps() {
    let supervision = SupervisionConfig {
        max_plan_age_s: 0.02,
        stand_s: 0.05,
        ..SupervisionConfig::default()
    };
    let (mut node, _) = node(supervision);
    ticks(&mut node, 2);
    assert!(node.on_plan(&plan(1, 1.0), monotonic_ns()));
    ticks(&mut node, 1);
    assert_eq!(node.mode(), FirmwareMode::Tracking);
    // No new plan for longer than max_plan_age_s: the stand, on the WBC's servo command.
    let waited = tick_until(&mut node, FirmwareMode::SafeStand);
    assert!(waited >= 0.015, "stood after {waited} s");
    assert!(matches!(
        node.controller().tracking(),
        Tracking::StandAt { .. }
    ));
    assert_eq!(last_command(&node).motors[0].mode, MotorMode::Servo);
    // A fresh plan ends the stand.
    assert!(node.on_plan(&plan(2, 1.0), monotonic_ns()));
    ticks(&mut node, 1);
    assert_eq!(node.mode(), FirmwareMode::Tracking);
    // Silence again: the stand, then, stand_s later, damping (latched: a plan no longer helps).
    tick_until(&mut node, FirmwareMode::SafeStand);
    let stood = tick_until(&mut node, FirmwareMode::Damping);
    assert!(stood >= 0.045, "damped after {stood} s of standing");
    assert_eq!(node.diagnostics().safe_stand_entries, 2);
    ticks(&mut node, 1);
    assert_every_motor_damped(&node);
    assert!(node.on_plan(&plan(3, 1.0), monotonic_ns()));
    ticks(&mut node, 2);
    assert_eq!(node.mode(), FirmwareMode::Damping);
}

#[test]
fn firmware_stands_when_the_plan_runs_out_or_the_planner_node_is_dead() {
    // Plans never go stale by age here: only the horizon and the dead flag act.
    let supervision = SupervisionConfig {
        max_plan_age_s: 100.0,
        ..SupervisionConfig::default()
    };
    let (mut node, dead) = node(supervision);
    ticks(&mut node, 2);
    // A plan whose last node is 10 ms away: past it the robot stands.
    assert!(node.on_plan(&plan(1, 0.01), monotonic_ns()));
    ticks(&mut node, 1);
    tick_until(&mut node, FirmwareMode::SafeStand);
    // A fresh plan, then the planner's node reported dead: stand at the next tick.
    assert!(node.on_plan(&plan(2, 1.0), monotonic_ns()));
    ticks(&mut node, 2);
    assert_eq!(node.mode(), FirmwareMode::Tracking);
    dead.store(true, Ordering::Relaxed);
    ticks(&mut node, 1);
    assert_eq!(node.mode(), FirmwareMode::SafeStand);
    assert_eq!(node.diagnostics().safe_stand_entries, 2);
}

#[test]
fn a_robot_that_answers_late_is_tracked_and_one_that_goes_silent_is_damped_and_says_so() {
    // Silent for the first 100 ticks (125 ms: a simulator waiting for a teammate's host), each
    // tick a failed read and a blind write: twelve times what the armed watchdog tolerates.
    let hal = StandingHal::new(&Model::go1(), 0.3).silent_for(0..100);
    let (mut node, _) = node_on(SupervisionConfig::default(), hal);
    ticks(&mut node, 110);
    assert!(node.controller().safety().faults().is_empty());
    assert_eq!(node.mode(), FirmwareMode::WaitingForPlan);
    assert!(node.on_plan(&plan(1, 1.0), monotonic_ns()));
    ticks(&mut node, 2);
    assert_eq!(node.mode(), FirmwareMode::Tracking);
    assert_eq!(last_command(&node).motors[0].mode, MotorMode::Servo);

    // Silent from its 20th read on: the watchdog latches, and the node reports damping, which
    // is what the motors get, rather than tracking.
    let hal = StandingHal::new(&Model::go1(), 0.3).silent_for(20..u64::MAX);
    let (mut node, _) = node_on(SupervisionConfig::default(), hal);
    ticks(&mut node, 2);
    assert!(node.on_plan(&plan(1, 1.0), monotonic_ns()));
    ticks(&mut node, 2);
    assert_eq!(node.mode(), FirmwareMode::Tracking);
    tick_until(&mut node, FirmwareMode::Damping);
    assert!(
        node.controller()
            .safety()
            .faults()
            .contains(hal::safety::Faults::WATCHDOG)
    );
    assert_eq!(node.diagnostics().safe_stand_entries, 0);
    ticks(&mut node, 1);
    assert_every_motor_damped(&node);
}
