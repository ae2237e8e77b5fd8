//! The hal crate's conformance suite, run against a simulated robot.

use hal::conformance::{Harness, run};
use hal::{Hal, RobotCommand, RobotState};
use sim::{RobotKind, Scenario, SimRobot, World};

struct Stepper;

impl<'w> Harness<SimRobot<'w>> for Stepper {
    fn provide_sample(&mut self, hal: &mut SimRobot<'w>) {
        hal.step_world();
    }

    fn provide_nothing(&mut self, hal: &mut SimRobot<'w>) {
        // A fresh world holds its start sample; consuming it leaves nothing new until a step.
        let mut s = RobotState::default();
        let _ = hal.read_state(&mut s);
    }

    fn last_delivered_command(&mut self, hal: &mut SimRobot<'w>) -> Option<RobotCommand> {
        Some(hal.applied_command())
    }
}

#[test]
fn a_simulated_robot_passes_the_hal_conformance_suite() {
    for kind in [RobotKind::A1, RobotKind::Go1] {
        let mut world = World::new(Scenario::single(kind, 0.3)).unwrap();
        let mut robot = world.robot(0);
        let report = run(&mut robot, &mut Stepper, 50).unwrap();
        assert_eq!(report.samples_checked, 50);
        assert!(report.delivery_checked);
        // The stepper can withhold samples (no step, no new sample): that check must have run.
        assert!(report.withholding_checked);
    }
}
