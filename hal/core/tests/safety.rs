//! One test per safety function of the layer, driven through the mock.

use hal::mock::{Fault, MockHal};
use hal::safety::{
    Faults, SafetyConfig, SafetyConfigError, SafetyError, SafetyLayer, motor_pd_torque,
};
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
    // τ_ff is kept; the target moves toward the measured angle until the PD part fits in the
    // 3.7 N·m τ_ff leaves.
    assert_eq!(sent.motors[6].tau, 20.0);
    let total = motor_pd_torque(&sent.motors[6], &s.motors[6]);
    assert!(total <= 23.7 && total > 23.69, "predicted {total} N·m");
    assert!(sent.motors[6].q > s.motors[6].q && sent.motors[6].q < 0.5);
    // Gains are bounded too.
    let mut c = servo_hold(&s);
    c.motors[1].kp = 1e6;
    c.motors[1].kd = -4.0;
    let sent = tick(&mut l, s, &c);
    assert_eq!((sent.motors[1].kp, sent.motors[1].kd), (200.0, 0.0));
}

/// The largest |Kp(q* − q) + Kd(q̇* − q̇) + τ_ff| over the motors, as a fraction of each motor's
/// limit (≤ 1 when every motor is within its limit).
fn worst_torque_ratio(sent: &RobotCommand, s: &RobotState, tau_max: &[f32; 12]) -> f64 {
    (0..12)
        .map(|i| motor_pd_torque(&sent.motors[i], &s.motors[i]).abs() / f64::from(tau_max[i]))
        .fold(0.0, f64::max)
}

#[test]
fn issue13_dq_target_1e30_with_kd_10_stays_within_the_torque_limit() {
    let mut l = layer();
    let s = standing();
    let mut c = servo_hold(&s);
    for m in c.motors.iter_mut() {
        m.dq = 1e30;
        m.kd = 10.0;
    }
    let sent = tick(&mut l, s, &c);
    let cfg = SafetyConfig::go1();
    assert!(worst_torque_ratio(&sent, &s, &cfg.tau_max) <= 1.0);
    for (i, m) in sent.motors.iter().enumerate() {
        assert!(m.dq.abs() <= cfg.dq_max[i], "motor {i}: q̇* = {}", m.dq);
        assert_eq!(m.mode, MotorMode::Servo);
    }
}

#[test]
fn issue13_targets_of_3e38_do_not_overflow_the_torque_check() {
    let mut l = layer();
    let mut s = standing();
    s.motors[5].dq = 3e38; // a measured speed that large is finite and must not break the bound
    let mut c = servo_hold(&s);
    for m in c.motors.iter_mut() {
        *m = MotorCommand::servo(3e38, -3e38, 3e38, 3e38, 3e38);
    }
    let sent = tick(&mut l, s, &c);
    assert!(sent.is_finite());
    assert!(worst_torque_ratio(&sent, &s, &SafetyConfig::go1().tau_max) <= 1.0);
}

#[test]
fn issue13_kp_200_kd_10_toward_the_far_joint_limit_stays_within_go1_limits() {
    let cfg = SafetyConfig::go1();
    let s = standing();
    // Each of hip, thigh, calf of the front-right leg aims at the joint limit farthest from where
    // it stands, at full speed, with the largest gains allowed: the finding's 712, 1,019 and
    // 659 N·m requests.
    let mut c = servo_hold(&s);
    for j in 0..3 {
        let q = s.motors[j].q;
        let far = if cfg.q_max[j] - q > q - cfg.q_min[j] {
            (cfg.q_max[j], cfg.dq_max[j])
        } else {
            (cfg.q_min[j], -cfg.dq_max[j])
        };
        c.motors[j] = MotorCommand::servo(far.0, far.1, 0.0, 200.0, 10.0);
        let asked = motor_pd_torque(&c.motors[j], &s.motors[j]).abs();
        assert!(
            asked > 10.0 * f64::from(cfg.tau_max[j]),
            "joint {j} asks {asked}"
        );
    }
    let mut l = layer();
    let sent = tick(&mut l, s, &c);
    for j in 0..3 {
        let got = motor_pd_torque(&sent.motors[j], &s.motors[j]).abs();
        assert!(got <= f64::from(cfg.tau_max[j]), "joint {j}: {got} N·m");
        // The gains the controller chose are kept; the step toward the target is shortened.
        assert_eq!((sent.motors[j].kp, sent.motors[j].kd), (200.0, 10.0));
        assert!(
            got > 0.99 * f64::from(cfg.tau_max[j]),
            "joint {j}: {got} N·m, not full torque"
        );
    }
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
fn a_robot_that_answers_late_at_start_up_does_not_trip_the_watchdog() {
    // A host up 50 ticks before its robot (a simulator waiting for a teammate's host): each
    // tick a failed read and a blind write, five times what an armed watchdog tolerates.
    let mut l = layer();
    let s = standing();
    let mut out = RobotState::default();
    for _ in 0..50 {
        assert!(l.read_state(&mut out).is_err());
        l.write_command(&RobotCommand::damping(2.0)).unwrap();
    }
    assert!(l.faults().is_empty(), "{:?}", l.faults());
    // The first sample arms it: commands pass, and a link that goes silent now trips it.
    assert_eq!(tick(&mut l, s, &servo_hold(&s)), servo_hold(&s));
    for _ in 0..9 {
        let _ = l.read_state(&mut out);
    }
    assert!(l.faults().contains(Faults::WATCHDOG));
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

/// Issue 13: a state tick from the future (u64::MAX) was taken as age 0.
#[test]
fn issue13_a_command_computed_at_a_future_tick_is_not_age_zero() {
    let mut l = layer();
    let s = standing();
    let mut out = RobotState::default();
    l.inner_mut().push_state(s).unwrap();
    l.read_state(&mut out).unwrap();
    l.write_command_computed_at(&servo_hold(&s), out.tick)
        .unwrap();
    assert!(
        l.faults().is_empty(),
        "a command from the sample just read is fine"
    );
    l.inner_mut().push_state(s).unwrap();
    l.read_state(&mut out).unwrap();
    l.write_command_computed_at(&servo_hold(&s), u64::MAX)
        .unwrap();
    assert!(l.faults().contains(Faults::STALE_COMMAND));
    assert!(is_damping(l.inner().last_command().unwrap(), 2.0));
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

fn huge_or_nominal() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -50.0f32..50.0,
        1 => -3e38f32..3e38,
        1 => prop_oneof![Just(1e30f32), Just(-1e30), Just(3e38), Just(-3e38), Just(0.0)],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4000))]

    /// The finding's property: for random finite commands (huge values included) and random
    /// measured states, the torque each motor's PD law will produce from what the layer sends,
    /// |Kp(q* − q) + Kd(q̇* − q̇) + τ_ff|, is within that motor's limit, and q̇* within its speed
    /// limit.
    #[test]
    fn predicted_motor_torque_is_within_the_limit(
        vals in proptest::collection::vec(huge_or_nominal(), 60),
        q_off in proptest::collection::vec(-0.08f32..0.08, 12),
        dq in proptest::collection::vec(huge_or_nominal(), 12),
        damping in proptest::collection::vec(proptest::bool::weighted(0.2), 12),
    ) {
        let mut l = layer();
        let mut s = standing();
        for i in 0..12 {
            s.motors[i].q += q_off[i];
            s.motors[i].dq = dq[i];
        }
        let mut c = RobotCommand::default();
        for i in 0..12 {
            let v = &vals[5 * i..5 * i + 5];
            c.motors[i] = MotorCommand::servo(v[0], v[1], v[2], v[3].abs(), v[4].abs());
            if damping[i] {
                c.motors[i] = MotorCommand::damping(v[4].abs());
            }
        }
        let sent = tick(&mut l, s, &c);
        let cfg = SafetyConfig::go1();
        prop_assert!(sent.is_finite());
        for i in 0..12 {
            let t = motor_pd_torque(&sent.motors[i], &s.motors[i]);
            prop_assert!(t.abs() <= f64::from(cfg.tau_max[i]), "motor {}: {} N·m from {:?}", i, t, sent.motors[i]);
            prop_assert!(sent.motors[i].dq.abs() <= cfg.dq_max[i]);
        }
    }
}

#[test]
fn issue13_controller_silent_for_1s_then_reading_again_trips_the_watchdog() {
    let mut l = layer();
    let s = standing();
    for _ in 0..10 {
        tick(&mut l, s, &servo_hold(&s));
    }
    assert!(l.faults().is_empty());
    // The controller stops calling for 1 s; the robot keeps running on the backend's clock.
    l.inner_mut().advance_ns(1_000_000_000);
    let sent = tick(&mut l, s, &servo_hold(&s));
    assert!(l.faults().contains(Faults::WATCHDOG));
    assert!(is_damping(&sent, 2.0));
}

#[test]
fn issue13_controller_silent_for_1s_then_writing_again_trips_the_watchdog() {
    let mut l = layer();
    let s = standing();
    for _ in 0..10 {
        tick(&mut l, s, &servo_hold(&s));
    }
    l.inner_mut().advance_ns(1_000_000_000);
    // It resumes with a write, before reading: one call, so no count could notice.
    l.write_command(&servo_hold(&s)).unwrap();
    assert!(l.faults().contains(Faults::WATCHDOG));
    assert!(is_damping(l.inner().last_command().unwrap(), 2.0));
}

#[test]
fn a_gap_within_the_allowed_sample_gap_is_tolerated_and_clearing_restarts_the_clock() {
    let mut l = layer();
    let s = standing();
    tick(&mut l, s, &servo_hold(&s));
    l.inner_mut().advance_ns(8_000_000); // 8 ms + one period < 10 ms
    tick(&mut l, s, &servo_hold(&s));
    assert!(l.faults().is_empty());
    l.inner_mut().advance_ns(20_000_000);
    tick(&mut l, s, &servo_hold(&s));
    assert!(l.faults().contains(Faults::WATCHDOG));
    assert!(l.clear_faults().is_empty());
    assert_eq!(tick(&mut l, s, &servo_hold(&s)), servo_hold(&s));
}

#[test]
fn motor_fault_code_latches_damping_until_the_motor_reports_none() {
    let mut l = layer();
    let mut s = standing();
    s.motors[7].fault = Some(2); // MIT over-current
    let sent = tick(&mut l, s, &servo_hold(&s));
    assert!(l.faults().contains(Faults::MOTOR_FAULT));
    assert!(is_damping(&sent, 2.0));
    assert_eq!(l.health().motors_reporting_fault, 1 << 7);
    assert!(!l.clear_faults().is_empty(), "the motor still reports it");
    s.motors[7].fault = Some(0);
    tick(&mut l, s, &servo_hold(&s));
    assert!(l.clear_faults().is_empty());
}

#[test]
fn motor_overheat_mode_latches_damping() {
    let mut l = layer();
    let mut s = standing();
    s.motors[2].mode = MotorMode::Overheat;
    let sent = tick(&mut l, s, &servo_hold(&s));
    assert!(l.faults().contains(Faults::MOTOR_FAULT));
    assert!(is_damping(&sent, 2.0));
}

#[test]
fn temperature_between_warning_and_critical_derates_the_torque_limit() {
    let mut l = layer();
    let mut s = standing();
    s.motors[0].temperature_c = Some(85.0); // halfway from 70 to 100 °C: 75 % of the limit
    s.motors[1].temperature_c = Some(40.0);
    let mut c = servo_hold(&s);
    c.motors[0].tau = 100.0;
    c.motors[1].tau = 100.0;
    let sent = tick(&mut l, s, &c);
    assert!(l.faults().is_empty(), "derating is not a fault");
    assert!(
        (sent.motors[0].tau - 0.75 * 23.7).abs() < 1e-4,
        "{}",
        sent.motors[0].tau
    );
    assert_eq!(sent.motors[1].tau, 23.7);
    let h = l.health();
    assert_eq!(h.hottest_motor, Some((0, 85.0)));
    assert!((h.tau_limit[0] - 0.75 * 23.7).abs() < 1e-4);
    assert_eq!(l.counters().derated_samples, 1);
}

#[test]
fn critical_temperature_latches_damping() {
    let mut l = layer();
    let mut s = standing();
    s.motors[11].temperature_c = Some(100.0);
    let sent = tick(&mut l, s, &servo_hold(&s));
    assert!(l.faults().contains(Faults::OVERHEAT));
    assert!(is_damping(&sent, 2.0));
}

#[test]
fn low_battery_derates_and_a_flat_one_damps() {
    let mut l = layer();
    let mut s = standing();
    s.battery.soc_percent = Some(12.5); // halfway from 20 to 5 %: 75 % of the limit
    let mut c = servo_hold(&s);
    c.motors[2].tau = -100.0;
    let sent = tick(&mut l, s, &c);
    assert!(l.faults().is_empty());
    assert!(
        (sent.motors[2].tau + 0.75 * 35.55).abs() < 1e-4,
        "{}",
        sent.motors[2].tau
    );
    s.battery.soc_percent = Some(5.0);
    let sent = tick(&mut l, s, &servo_hold(&s));
    assert!(l.faults().contains(Faults::BATTERY));
    assert!(is_damping(&sent, 2.0));
}

#[test]
fn unknown_health_changes_nothing_and_is_reported() {
    let mut l = layer();
    let mut s = standing();
    for m in s.motors.iter_mut() {
        m.temperature_c = None;
        m.fault = None;
    }
    s.motors[4].temperature_c = Some(30.0);
    s.motors[4].fault = Some(0);
    let mut c = servo_hold(&s);
    c.motors[0].tau = 100.0;
    let sent = tick(&mut l, s, &c);
    assert!(l.faults().is_empty());
    assert_eq!(sent.motors[0].tau, 23.7);
    assert_eq!(l.health().motors_health_unknown, 0xFFF & !(1 << 4));
}

#[test]
fn health_thresholds_in_the_wrong_order_are_refused() {
    let mut cfg = SafetyConfig::go1();
    cfg.motor_temp_warn_c = cfg.motor_temp_critical_c;
    assert_eq!(
        SafetyLayer::new(Mock::new(1), cfg).unwrap_err(),
        SafetyConfigError::HealthThresholds
    );
    let mut cfg = SafetyConfig::go1();
    cfg.derate_floor = 1.5;
    assert_eq!(
        SafetyLayer::new(Mock::new(1), cfg).unwrap_err(),
        SafetyConfigError::HealthThresholds
    );
}

#[test]
fn faults_display_names_every_set_flag_and_no_other() {
    assert_eq!(Faults::none().to_string(), "none");
    assert_eq!(Faults::WATCHDOG.to_string(), "WATCHDOG");
    let two = Faults(Faults::ESTOP.0 | Faults::BATTERY.0);
    assert_eq!(two.to_string(), "ESTOP+BATTERY");
    // A bit no constant names is still shown, so a report cannot hide it.
    assert_eq!(
        Faults(Faults::POWER.0 | 1 << 12).to_string(),
        "POWER+0x1000"
    );
    for bit in 0..9 {
        let name = Faults(1 << bit).to_string();
        assert!(
            !name.contains('+') && !name.starts_with("0x"),
            "bit {bit}: {name}"
        );
    }
}
