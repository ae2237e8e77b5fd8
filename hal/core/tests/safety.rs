//! One test per safety function of the layer, driven through the mock.

use hal::mock::{Fault, MockHal};
use hal::safety::{Faults, SafetyConfig, SafetyConfigError, SafetyError, SafetyLayer};
use hal::{Error, ErrorKind, Hal, MotorCommand, MotorMode, RobotCommand, RobotState};
use proptest::prelude::*;

type Mock = MockHal<256, 8>;

fn standing() -> RobotState {
    let mut s = RobotState::default();
    for leg in 0..4 {
        s.motors[3 * leg].q = 0.0;
        s.motors[3 * leg + 1].q = 0.8;
        s.motors[3 * leg + 2].q = -1.5;
    }
    s
}

fn servo_hold(s: &RobotState) -> RobotCommand {
    let mut c = RobotCommand::default();
    for (m, st) in c.motors.iter_mut().zip(s.motors.iter()) {
        *m = MotorCommand::servo(st.q, 0.0, 0.0, 20.0, 0.5);
    }
    c
}

fn layer() -> SafetyLayer<Mock> {
    SafetyLayer::new(Mock::new(1_250_000), SafetyConfig::go1()).unwrap()
}

fn is_damping(c: &RobotCommand, kd: f32) -> bool {
    c.motors.iter().all(|m| *m == MotorCommand::damping(kd))
}

/// One loop tick: push a sample, read it through the layer, write `cmd`.
fn tick(l: &mut SafetyLayer<Mock>, s: RobotState, cmd: &RobotCommand) -> RobotCommand {
    l.inner_mut().push_state(s).unwrap();
    let mut out = RobotState::default();
    l.read_state(&mut out).unwrap();
    let _ = l.write_command(cmd);
    *l.inner().last_command().unwrap()
}

#[test]
fn nominal_commands_pass_unchanged() {
    let mut l = layer();
    let s = standing();
    let sent = tick(&mut l, s, &servo_hold(&s));
    assert_eq!(sent, servo_hold(&s));
    assert!(l.faults().is_empty());
}

#[test]
fn position_targets_are_clamped_into_joint_limits() {
    let mut l = layer();
    let s = standing();
    let mut c = servo_hold(&s);
    c.motors[0].q = 3.0; // Go1 hip limit 1.047
    c.motors[2].q = 0.0; // Go1 calf range −2.721..−0.837
    let sent = tick(&mut l, s, &c);
    assert_eq!(sent.motors[0].q, 1.047);
    assert_eq!(sent.motors[2].q, -0.837);
    assert!(l.faults().is_empty(), "clamping a target is not a fault");
}

#[test]
fn measured_joint_outside_its_range_trips_damping() {
    let mut l = layer();
    let mut s = standing();
    s.motors[4].q = 2.966 + 0.2; // FL thigh beyond limit + 5° margin
    let sent = tick(&mut l, s, &servo_hold(&standing()));
    assert!(l.faults().contains(Faults::POSITION));
    assert!(is_damping(&sent, 2.0));
    // Still outside: faults cannot be cleared.
    assert!(!l.clear_faults().is_empty());
}

#[test]
fn torque_is_limited_including_the_predicted_pd_part() {
    let mut l = layer();
    let s = standing();
    let mut c = servo_hold(&s);
    c.motors[0].tau = 100.0; // limit 23.7
    c.motors[3].tau = -100.0;
    // PD alone predicts 20·(0.5 − 0) = 10 N·m; with τ_ff = 20 the sum 30 is over 23.7.
    c.motors[6].q = 0.5;
    c.motors[6].tau = 20.0;
    let sent = tick(&mut l, s, &c);
    assert_eq!(sent.motors[0].tau, 23.7);
    assert_eq!(sent.motors[3].tau, -23.7);
    let pd = 20.0 * (0.5 - s.motors[6].q);
    assert!(
        (pd + sent.motors[6].tau - 23.7).abs() < 1e-4,
        "τ_ff lowered to {}",
        sent.motors[6].tau
    );
    // Gains are bounded too.
    let mut c = servo_hold(&s);
    c.motors[1].kp = 1e6;
    c.motors[1].kd = -4.0;
    let sent = tick(&mut l, s, &c);
    assert_eq!((sent.motors[1].kp, sent.motors[1].kd), (200.0, 0.0));
}

#[test]
fn sustained_power_over_the_limit_trips_damping_but_a_short_peak_does_not() {
    let mut cfg = SafetyConfig::go1();
    cfg.power_limit_w = 100.0;
    cfg.power_window = 10;
    let mut l = SafetyLayer::new(Mock::new(1000), cfg).unwrap();
    let calm = standing();
    let mut hot = standing();
    for m in hot.motors.iter_mut() {
        m.tau_est = 10.0;
        m.dq = -2.0; // 12 · |10 · −2| = 240 W
    }
    for _ in 0..10 {
        tick(&mut l, calm, &servo_hold(&calm));
    }
    for _ in 0..3 {
        tick(&mut l, hot, &servo_hold(&calm)); // mean 72 W over the window
    }
    assert!(l.faults().is_empty(), "mean {} W", l.mean_power_w());
    let mut sent = RobotCommand::default();
    for _ in 0..7 {
        sent = tick(&mut l, hot, &servo_hold(&calm));
    }
    assert!(
        l.faults().contains(Faults::POWER),
        "mean {} W",
        l.mean_power_w()
    );
    assert!(is_damping(&sent, 2.0));
}

#[test]
fn missed_reads_trip_the_watchdog_into_damping() {
    let mut l = layer();
    let s = standing();
    tick(&mut l, s, &servo_hold(&s));
    let mut out = RobotState::default();
    for _ in 0..8 {
        assert_eq!(
            l.read_state(&mut out).unwrap_err().kind(),
            ErrorKind::Timeout
        ); // empty script
    }
    assert!(l.faults().is_empty(), "8 missed reads are tolerated");
    assert!(l.read_state(&mut out).is_err());
    assert!(l.faults().contains(Faults::WATCHDOG));
    l.write_command(&servo_hold(&s)).unwrap();
    assert!(is_damping(l.inner().last_command().unwrap(), 2.0));
    // Samples come back: the operator may clear, then commands pass again.
    l.inner_mut().push_state(s).unwrap();
    l.read_state(&mut out).unwrap();
    assert!(l.clear_faults().is_empty());
    assert_eq!(tick(&mut l, s, &servo_hold(&s)), servo_hold(&s));
}

#[test]
fn writing_without_fresh_reads_trips_the_watchdog() {
    let mut l = layer();
    let s = standing();
    tick(&mut l, s, &servo_hold(&s));
    for _ in 0..9 {
        l.write_command(&servo_hold(&s)).unwrap();
    }
    assert!(l.faults().contains(Faults::WATCHDOG));
}

#[test]
fn stale_corrupted_and_nan_samples_are_rejected_and_count_as_missed() {
    let mut l = layer();
    let s = standing();
    tick(&mut l, s, &servo_hold(&s));
    l.inner_mut().push(s, Fault::Stale).unwrap();
    l.inner_mut().push(s, Fault::NaN).unwrap();
    l.inner_mut().push(s, Fault::Corrupted).unwrap();
    let mut out = RobotState::default();
    assert_eq!(
        l.read_state(&mut out),
        Err(SafetyError::InvalidSample(ErrorKind::Stale))
    );
    assert_eq!(
        l.read_state(&mut out),
        Err(SafetyError::InvalidSample(ErrorKind::Format))
    );
    assert_eq!(
        l.read_state(&mut out),
        Err(SafetyError::Inner(ErrorKind::Crc))
    );
    assert_eq!(
        out,
        RobotState::default(),
        "nothing invalid reaches the controller"
    );
    assert_eq!(l.counters().invalid_samples, 2);
    assert_eq!(l.counters().failed_reads, 1);
}

#[test]
fn stale_controller_output_trips_damping() {
    let mut l = layer();
    let s = standing();
    let mut out = RobotState::default();
    for _ in 0..20 {
        l.inner_mut().push_state(s).unwrap();
        l.read_state(&mut out).unwrap();
        l.write_command_computed_at(&servo_hold(&s), out.tick)
            .unwrap();
    }
    assert!(l.faults().is_empty());
    // The planner thread stalled at tick 5 while the loop kept reading.
    l.inner_mut().push_state(s).unwrap();
    l.read_state(&mut out).unwrap();
    l.write_command_computed_at(&servo_hold(&s), 5).unwrap();
    assert!(l.faults().contains(Faults::STALE_COMMAND));
    assert!(is_damping(l.inner().last_command().unwrap(), 2.0));
}

#[test]
fn estop_latches_damping_until_released_and_cleared() {
    let mut l = layer();
    let s = standing();
    l.set_estop(true);
    assert!(is_damping(&tick(&mut l, s, &servo_hold(&s)), 2.0));
    assert!(!l.clear_faults().is_empty(), "cannot clear while pressed");
    l.set_estop(false);
    assert!(
        is_damping(&tick(&mut l, s, &servo_hold(&s)), 2.0),
        "release alone does not resume"
    );
    assert!(l.clear_faults().is_empty());
    assert_eq!(tick(&mut l, s, &servo_hold(&s)), servo_hold(&s));
}

#[test]
fn non_finite_command_is_replaced_by_damping_and_reported() {
    let mut l = layer();
    let s = standing();
    tick(&mut l, s, &servo_hold(&s));
    l.inner_mut().push_state(s).unwrap();
    let mut out = RobotState::default();
    l.read_state(&mut out).unwrap();
    let mut c = servo_hold(&s);
    c.motors[7].tau = f32::INFINITY;
    let e = l.write_command(&c).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::OutOfRange);
    assert!(l.faults().contains(Faults::NON_FINITE_COMMAND));
    assert!(is_damping(l.inner().last_command().unwrap(), 2.0));
}

#[test]
fn unknown_modes_are_sent_as_damping() {
    let mut l = layer();
    let s = standing();
    let mut c = servo_hold(&s);
    c.motors[0].mode = MotorMode::Other(0x42);
    c.motors[0].tau = 5.0;
    let sent = tick(&mut l, s, &c);
    assert_eq!(sent.motors[0], MotorCommand::damping(0.5));
}

#[test]
fn invalid_configurations_are_refused() {
    let mut cfg = SafetyConfig::go1();
    cfg.q_min[3] = 2.0;
    assert_eq!(
        SafetyLayer::new(Mock::new(1), cfg).unwrap_err(),
        SafetyConfigError::EmptyJointRange(3)
    );
    let mut cfg = SafetyConfig::go1();
    cfg.damping_kd = f32::NAN;
    assert_eq!(
        SafetyLayer::new(Mock::new(1), cfg).unwrap_err(),
        SafetyConfigError::NonFinite
    );
    let mut cfg = SafetyConfig::go1();
    cfg.power_window = 0;
    assert_eq!(
        SafetyLayer::new(Mock::new(1), cfg).unwrap_err(),
        SafetyConfigError::PowerWindow
    );
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -1e4f32..1e4,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => any::<f32>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Whatever the controller and the sensors produce, what reaches the motors is finite and
    /// within the torque, gain and joint limits.
    #[test]
    fn nothing_unsafe_ever_reaches_a_motor(
        vals in proptest::collection::vec(any_f32(), 60),
        meas in proptest::collection::vec(-3.0f32..3.0, 24),
        modes in proptest::collection::vec(0u8..3, 12),
    ) {
        let mut l = layer();
        let mut s = standing();
        for i in 0..12 {
            s.motors[i].q += meas[i] * 0.01;
            s.motors[i].dq = meas[12 + i];
        }
        let mut c = RobotCommand::default();
        for i in 0..12 {
            let v = &vals[5 * i..5 * i + 5];
            c.motors[i] = MotorCommand {
                mode: [MotorMode::Servo, MotorMode::Damping, MotorMode::Other(7)][modes[i] as usize],
                q: v[0], dq: v[1], tau: v[2], kp: v[3], kd: v[4],
            };
        }
        let sent = tick(&mut l, s, &c);
        let cfg = SafetyConfig::go1();
        prop_assert!(sent.is_finite());
        for (i, m) in sent.motors.iter().enumerate() {
            prop_assert!(m.tau.abs() <= cfg.tau_max[i]);
            prop_assert!((0.0..=cfg.kp_max).contains(&m.kp));
            prop_assert!((0.0..=cfg.kd_max).contains(&m.kd));
            if m.mode == MotorMode::Servo {
                prop_assert!(m.q >= cfg.q_min[i] && m.q <= cfg.q_max[i]);
            } else {
                prop_assert_eq!(m.mode, MotorMode::Damping);
                prop_assert_eq!((m.tau, m.kp), (0.0, 0.0));
            }
        }
    }
}
