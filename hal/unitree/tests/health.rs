//! Unitree motor and battery health from the wire into the safety layer: LowState's motor
//! temperature and mode byte, and the Go1 BMS block.

use hal::mock::MockHal;
use hal::safety::{Faults, SafetyConfig, SafetyLayer};
use hal::{Hal, MotorCommand, MotorMode, RobotCommand, RobotState};
use hal_unitree::wire::{LowState, Robot, WireBms};
use hal_unitree::{LowStateReceiver, encode_low_state};

/// A Go1 LowState datagram of a robot standing, motors at 40 °C, `edit` applied last.
fn datagram(tick: u32, edit: impl Fn(&mut LowState)) -> Vec<u8> {
    let mut packet = LowState {
        tick,
        ..LowState::default()
    };
    for (j, m) in packet.motor_state.iter_mut().take(12).enumerate() {
        m.mode = MotorMode::SERVO_BYTE;
        m.q = [0.0, 0.8, -1.5][j % 3];
        m.temperature = 40;
    }
    edit(&mut packet);
    let mut buf = vec![0u8; 1024];
    let n = encode_low_state(Robot::Go1, &packet, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

/// Receives `bytes` as the host does, then runs one tick of the safety layer on the sample;
/// returns the sample, the layer and what it sent for a servo hold.
fn through_the_layer(bytes: &[u8]) -> (RobotState, SafetyLayer<MockHal<2, 2>>, RobotCommand) {
    let mut rx = LowStateReceiver::new(Robot::Go1);
    let mut sample = RobotState::default();
    rx.accept(bytes, 1_000_000, &mut sample).unwrap();
    let mut layer = SafetyLayer::new(MockHal::new(1_000_000), SafetyConfig::go1()).unwrap();
    layer.inner_mut().push_state(sample).unwrap();
    let mut out = RobotState::default();
    layer.read_state(&mut out).unwrap();
    let hold = RobotCommand {
        motors: core::array::from_fn(|j| MotorCommand::servo(out.motors[j].q, 0.0, 0.0, 20.0, 0.5)),
    };
    layer.write_command(&hold).unwrap();
    let sent = *layer.inner().last_command().unwrap();
    (out, layer, sent)
}

fn all_damping(c: &RobotCommand) -> bool {
    c.motors
        .iter()
        .all(|m| m.mode == MotorMode::Damping && m.kp == 0.0)
}

#[test]
fn issue13_unitree_motor_temperature_120c_damps() {
    let bytes = datagram(1, |p| p.motor_state[4].temperature = 120);
    let (sample, layer, sent) = through_the_layer(&bytes);
    assert_eq!(sample.motors[4].temperature_c, Some(120.0));
    assert!(layer.faults().contains(Faults::OVERHEAT));
    assert!(all_damping(&sent));
    assert_eq!(layer.health().hottest_motor, Some((4, 120.0)));
}

#[test]
fn unitree_overheat_mode_byte_damps() {
    let bytes = datagram(1, |p| p.motor_state[9].mode = MotorMode::OVERHEAT_BYTE);
    let (sample, layer, sent) = through_the_layer(&bytes);
    assert_eq!(sample.motors[9].mode, MotorMode::Overheat);
    assert_eq!(
        sample.motors[9].fault, None,
        "the wire carries no fault code"
    );
    assert!(layer.faults().contains(Faults::MOTOR_FAULT));
    assert!(all_damping(&sent));
}

#[test]
fn healthy_unitree_sample_passes_servo_commands() {
    let (sample, layer, sent) = through_the_layer(&datagram(1, |_| ()));
    assert_eq!(sample.motors[0].temperature_c, Some(40.0));
    assert!(layer.faults().is_empty());
    assert!(sent.motors.iter().all(|m| m.mode == MotorMode::Servo));
}

#[test]
fn go1_bms_block_becomes_the_battery_and_a_flat_one_damps() {
    let bms = WireBms {
        version_h: 1,
        version_l: 2,
        status: 8,
        soc: 3,
        current_ma: -4500,
        cycle: 12,
        bq_ntc: [31, 33],
        mcu_ntc: [40, 41],
        cell_voltage_mv: [3520, 3488, 3520, 3520, 3520, 3520, 0, 0, 0, 0],
    };
    let (sample, layer, sent) = through_the_layer(&datagram(1, |p| p.bms = bms));
    let b = sample.battery;
    assert_eq!(b.soc_percent, Some(3.0));
    assert_eq!(b.min_cell_voltage_v, Some(3.488));
    assert!((b.voltage_v.unwrap() - 21.088).abs() < 1e-4);
    assert_eq!(
        (b.current_a, b.temperature_c, b.status),
        (Some(-4.5), Some(33.0), Some(8))
    );
    assert!(layer.faults().contains(Faults::BATTERY));
    assert!(all_damping(&sent));
    assert_eq!(layer.health().battery, b);
}

#[test]
fn an_empty_bms_block_is_no_reading_not_a_flat_battery() {
    let (sample, layer, _) = through_the_layer(&datagram(1, |p| p.bms = WireBms::default()));
    assert_eq!(sample.battery, hal::Battery::default());
    assert!(layer.faults().is_empty());
}
