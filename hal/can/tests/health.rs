//! MIT motor health through the CAN backend into the safety layer: AK replies (DLC 8) carry
//! temperature and error code, which the layer acts on; Ben Katz replies (DLC 6) carry neither,
//! which the state reports as unknown.

use embedded_can::Frame;
use hal::safety::{Faults, SafetyConfig, SafetyLayer};
use hal::{Hal, MotorCommand, RobotCommand, RobotState};
use hal_can::backend::{CanConfig, CanHal};
use hal_can::mit::{self, MotorRanges};
use hal_can::{MemFrame, MemoryBus};

type Robot = SafetyLayer<CanHal<MemoryBus<32>, 4>>;

/// Standing joint angles within the Go1 limits the layer uses, rad.
fn standing_q(joint: usize) -> f32 {
    [0.0, 0.8, -1.5][joint % 3]
}

fn robot() -> Robot {
    let config = CanConfig::one_bus_per_leg(MotorRanges::AK80_9);
    let clock = || {
        use std::sync::atomic::{AtomicU64, Ordering};
        static T: AtomicU64 = AtomicU64::new(0);
        T.fetch_add(1_250_000, Ordering::Relaxed)
    };
    let hal = CanHal::new(core::array::from_fn(|_| MemoryBus::new()), config, clock).unwrap();
    SafetyLayer::new(hal, SafetyConfig::go1()).unwrap()
}

fn hold() -> RobotCommand {
    RobotCommand {
        motors: core::array::from_fn(|j| MotorCommand::servo(standing_q(j), 0.0, 1.0, 20.0, 0.5)),
    }
}

/// Writes `command` through the layer, then every motor answers at its standing angle with the
/// (temperature °C, error code) `health(joint)` gives (`None`: a DLC 6 reply). Returns the
/// commands the motors decoded, in joint order.
fn cycle(
    robot: &mut Robot,
    command: &RobotCommand,
    health: impl Fn(usize) -> Option<(u8, u8)>,
) -> Vec<MotorCommand> {
    robot.write_command(command).unwrap();
    let config = *robot.inner().config();
    let mut received = vec![MotorCommand::default(); 12];
    for (bus_index, bus) in robot.inner_mut().buses_mut().iter_mut().enumerate() {
        while let Some(f) = bus.take_sent() {
            let id = mit::standard_raw_id(&f).unwrap();
            let joint = (0..12)
                .find(|&j| config.motors[j].bus == bus_index && config.motors[j].id == id)
                .unwrap();
            received[joint] = mit::decode_command(&f, &config.motors[joint].ranges).unwrap();
            let reply: MemFrame = mit::encode_reply(
                0,
                id as u8,
                &config.motors[joint].ranges,
                standing_q(joint),
                0.0,
                0.0,
                health(joint),
            )
            .unwrap();
            assert_eq!(reply.dlc(), if health(joint).is_some() { 8 } else { 6 });
            bus.inject(reply).unwrap();
        }
    }
    received
}

#[test]
fn issue13_mit_error_code_1_at_95c_faults_and_servo_commands_do_not_pass() {
    let mut robot = robot();
    let sick = |j: usize| Some(if j == 4 { (95, 1) } else { (40, 0) });
    cycle(&mut robot, &hold(), sick);
    let mut out = RobotState::default();
    robot.read_state(&mut out).unwrap();
    assert_eq!(
        (out.motors[4].temperature_c, out.motors[4].fault),
        (Some(95.0), Some(1))
    );
    assert!(robot.faults().contains(Faults::MOTOR_FAULT));
    assert_eq!(robot.health().motors_reporting_fault, 1 << 4);
    // The next servo command reaches every motor as damping: no position gain, no torque.
    let received = cycle(&mut robot, &hold(), sick);
    for (j, m) in received.iter().enumerate() {
        assert_eq!(m.kp, 0.0, "motor {j} still has a position gain");
        assert!(m.tau.abs() < 0.01, "motor {j} still gets {} N·m", m.tau);
    }
}

#[test]
fn mit_95c_without_an_error_code_derates_but_servo_commands_pass() {
    let mut robot = robot();
    let warm = |j: usize| Some(if j == 4 { (95, 0) } else { (40, 0) });
    cycle(&mut robot, &hold(), warm);
    let mut out = RobotState::default();
    robot.read_state(&mut out).unwrap();
    assert!(robot.faults().is_empty());
    // 95 °C is 25/30 of the way from the 70 °C warning to the 100 °C critical threshold.
    let expected = 23.7 * (1.0 - 0.5 * 25.0 / 30.0);
    assert!((robot.health().tau_limit[4] - expected).abs() < 1e-3);
    let received = cycle(&mut robot, &hold(), warm);
    assert!(
        (received[4].kp - 20.0).abs() < 0.2,
        "servo passes: Kp {}",
        received[4].kp
    );
}

#[test]
fn dlc6_replies_report_temperature_and_fault_as_unknown() {
    let mut robot = robot();
    cycle(&mut robot, &hold(), |_| None);
    let mut out = RobotState::default();
    robot.read_state(&mut out).unwrap();
    for m in &out.motors {
        assert_eq!((m.temperature_c, m.fault), (None, None));
    }
    assert!(robot.faults().is_empty());
    assert_eq!(robot.health().motors_health_unknown, 0xFFF);
    assert_eq!(robot.health().hottest_motor, None);
}
