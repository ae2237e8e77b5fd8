//! The mock's scripting and fault injection, and the conformance suite run against the mock
//! and against the safety layer (and shown to fail on a broken backend).

use hal::conformance::{self, Harness, Violation};
use hal::mock::{Fault, MockHal};
use hal::safety::{SafetyConfig, SafetyLayer};
use hal::{ErrorKind, Hal, MotorCommand, RobotCommand, RobotState};

type Mock = MockHal<64, 16>;

fn state_with_q(q: f32) -> RobotState {
    let mut s = RobotState::default();
    for m in s.motors.iter_mut() {
        m.q = q;
    }
    s
}

#[test]
fn scripted_states_are_delivered_in_order_and_stamped() {
    let mut mock = Mock::new(1_250_000);
    for i in 0..3 {
        mock.push_state(state_with_q(i as f32)).unwrap();
    }
    let mut out = RobotState::default();
    for i in 0..3u64 {
        mock.read_state(&mut out).unwrap();
        assert_eq!(out.motors[0].q, i as f32);
        assert_eq!(out.tick, i + 1);
        assert_eq!(out.timestamp_ns, (i + 1) * 1_250_000);
    }
    assert_eq!(mock.read_state(&mut out), Err(ErrorKind::Timeout));
}

#[test]
fn faults_are_injected_as_scripted() {
    let mut mock = Mock::new(1000);
    mock.push(state_with_q(1.0), Fault::Dropped).unwrap();
    mock.push(state_with_q(2.0), Fault::Corrupted).unwrap();
    mock.push(state_with_q(3.0), Fault::Delayed(2)).unwrap();
    mock.push(state_with_q(4.0), Fault::None).unwrap();
    mock.push(state_with_q(5.0), Fault::Stale).unwrap();
    mock.push(state_with_q(6.0), Fault::NaN).unwrap();
    let mut out = RobotState::default();
    assert_eq!(mock.read_state(&mut out), Err(ErrorKind::Timeout)); // dropped
    assert_eq!(mock.read_state(&mut out), Err(ErrorKind::Crc)); // corrupted
    assert_eq!(mock.read_state(&mut out), Err(ErrorKind::Timeout)); // delayed, 1st
    assert_eq!(mock.read_state(&mut out), Err(ErrorKind::Timeout)); // delayed, 2nd
    assert_eq!(
        out,
        RobotState::default(),
        "failed reads leave the output alone"
    );
    mock.read_state(&mut out).unwrap(); // the delayed sample arrives
    assert_eq!((out.motors[0].q, out.tick), (3.0, 3));
    mock.read_state(&mut out).unwrap();
    assert_eq!((out.motors[0].q, out.tick), (4.0, 4));
    let before = out;
    mock.read_state(&mut out).unwrap(); // stale: same sample again
    assert_eq!(out, before);
    mock.read_state(&mut out).unwrap();
    assert!(out.motors[0].q.is_nan() && !out.is_finite());
}

#[test]
fn commands_are_recorded_and_write_faults_injected() {
    let mut mock = MockHal::<4, 2>::new(1000);
    for i in 0..3 {
        mock.write_command(&RobotCommand::damping(i as f32))
            .unwrap();
    }
    let kept: Vec<f32> = mock.commands().map(|c| c.motors[0].kd).collect();
    assert_eq!(kept, vec![1.0, 2.0], "the most recent C commands are kept");
    assert_eq!(mock.writes(), 3);
    mock.fail_writes(1, ErrorKind::Disconnected);
    assert_eq!(
        mock.write_command(&RobotCommand::damping(9.0)),
        Err(ErrorKind::Disconnected)
    );
    assert_eq!(mock.last_command().unwrap().motors[0].kd, 2.0);
    let mut nan = RobotCommand::damping(1.0);
    nan.motors[3].kd = f32::NAN;
    assert_eq!(mock.write_command(&nan), Err(ErrorKind::OutOfRange));
    assert_eq!(mock.writes(), 3);
}

/// Feeds the mock one clean sample per `provide_sample`.
struct MockHarness;

impl<const S: usize, const C: usize> Harness<MockHal<S, C>> for MockHarness {
    fn provide_sample(&mut self, hal: &mut MockHal<S, C>) {
        hal.push_state(state_with_q(0.2)).unwrap();
    }
    fn last_delivered_command(&mut self, hal: &mut MockHal<S, C>) -> Option<RobotCommand> {
        hal.last_command().copied()
    }
}

#[test]
fn mock_passes_the_conformance_suite() {
    let mut mock = Mock::new(1000);
    let report = conformance::run(&mut mock, &mut MockHarness, 50).unwrap();
    assert_eq!(report.samples_checked, 50);
    assert!(report.delivery_checked && report.withholding_checked && report.clock_checked);
}

/// The mock with a sample clock that runs `lag_ns` behind its samples' timestamps.
struct LaggingClock {
    mock: Mock,
    lag_ns: u64,
}

impl hal::ErrorType for LaggingClock {
    type Error = ErrorKind;
}

impl Hal for LaggingClock {
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), ErrorKind> {
        self.mock.read_state(out)
    }
    fn write_command(&mut self, command: &RobotCommand) -> Result<(), ErrorKind> {
        self.mock.write_command(command)
    }
    fn sample_clock_ns(&self) -> Option<u64> {
        self.mock.sample_clock_ns().map(|t| t - self.lag_ns)
    }
}

impl Harness<LaggingClock> for MockHarness {
    fn provide_sample(&mut self, hal: &mut LaggingClock) {
        hal.mock.push_state(state_with_q(0.2)).unwrap();
    }
}

#[test]
fn conformance_suite_detects_a_sample_clock_behind_the_samples() {
    let mut hal = LaggingClock {
        mock: Mock::new(1000),
        lag_ns: 1,
    };
    assert_eq!(
        conformance::run(&mut hal, &mut MockHarness, 10),
        Err(Violation::SampleClockBehindSample {
            sample_ns: 1000,
            clock_ns: 999
        })
    );
}

/// Scripts a fault on every `provide_sample`, to show the suite catches broken backends.
struct FaultyHarness(Fault);

impl Harness<Mock> for FaultyHarness {
    fn provide_sample(&mut self, hal: &mut Mock) {
        let fault = if hal.reads() < 3 { Fault::None } else { self.0 };
        hal.push(state_with_q(0.2), fault).unwrap();
    }
}

#[test]
fn conformance_suite_detects_stale_and_nan_backends() {
    let mut mock = Mock::new(1000);
    assert!(matches!(
        conformance::run(&mut mock, &mut FaultyHarness(Fault::Stale), 10),
        Err(Violation::TickNotIncreasing { .. })
    ));
    let mut mock = Mock::new(1000);
    assert_eq!(
        conformance::run(&mut mock, &mut FaultyHarness(Fault::NaN), 10),
        Err(Violation::NonFiniteSample)
    );
    let mut mock = Mock::new(1000);
    assert_eq!(
        conformance::run(&mut mock, &mut FaultyHarness(Fault::Corrupted), 10),
        Err(Violation::NoSampleAfterProvide(ErrorKind::Crc))
    );
}

struct SafetyHarness;

impl Harness<SafetyLayer<Mock>> for SafetyHarness {
    fn provide_sample(&mut self, hal: &mut SafetyLayer<Mock>) {
        hal.inner_mut().push_state(state_with_q(0.2)).unwrap();
    }
    fn last_delivered_command(&mut self, hal: &mut SafetyLayer<Mock>) -> Option<RobotCommand> {
        hal.inner().last_command().copied()
    }
}

#[test]
fn safety_layer_passes_the_conformance_suite() {
    // Limits wide enough that the suite's test command passes unshaped.
    let cfg = SafetyConfig::new([-3.0; 12], [3.0; 12], [30.0; 12], [20.0; 12]);
    let mut layer = SafetyLayer::new(Mock::new(1000), cfg).unwrap();
    let report = conformance::run(&mut layer, &mut SafetyHarness, 30).unwrap();
    assert!(report.delivery_checked);
    // The suite's NaN command left the layer in damping, as designed.
    assert!(!layer.faults().is_empty());
    assert_eq!(
        layer.inner().last_command().unwrap().motors[0],
        MotorCommand::damping(2.0)
    );
}
