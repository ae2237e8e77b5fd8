//! One conformance suite for every [`Hal`] implementation (the mock, the Unitree UDP backend,
//! the CAN backend, the simulator): it checks the invariants written on the trait that can be
//! observed from outside.
//!
//! Each implementation's test supplies a [`Harness`] that knows how to make a fresh sample
//! appear (push one into the mock, have the fake robot peer answer, make simulated motors reply)
//! and, optionally, what the "motors" last received. The suite is `no_std` and returns a
//! [`Violation`] instead of panicking, so it can also run on a target.
//!
//! Timing (invariant 4) is not measured here: the project keeps timing out of tests. The suite
//! only checks that the declared bound is within [`MAX_BLOCKING_NS`]. A backend that tells the
//! time ([`Hal::sample_clock_ns`]) has its clock checked against its samples: never behind the
//! newest one, never going back.

use crate::{
    Error, ErrorKind, Hal, MAX_BLOCKING_NS, MotorCommand, MotorMode, RobotCommand, RobotState,
};

/// What the suite needs from an implementation's test.
pub trait Harness<H: Hal> {
    /// Arrange that the next `read_state` has a new sample to return (block here if the
    /// transport needs time; this is test code).
    fn provide_sample(&mut self, hal: &mut H);

    /// Arrange that the next `read_state` has nothing new to return.
    fn provide_nothing(&mut self, _hal: &mut H) {}

    /// Whether [`provide_nothing`](Harness::provide_nothing) can really withhold samples. A
    /// simulator that produces a fresh sample on every read answers `false`, and the suite then
    /// skips the "nothing new → `Err`, output untouched" checks (reported in
    /// [`Report::withholding_checked`]).
    fn can_withhold_samples(&self) -> bool {
        true
    }

    /// The last command the motors (mock, fake peer, simulated bus) actually received, if the
    /// harness can observe it. Returning `None` makes the suite skip the delivery checks, which
    /// it reports in [`Report::delivery_checked`].
    fn last_delivered_command(&mut self, _hal: &mut H) -> Option<RobotCommand> {
        None
    }
}

/// A broken invariant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Violation {
    /// `max_blocking_ns()` exceeds the trait-wide bound.
    BlockingBoundTooLarge(u64),
    /// `read_state` returned `Ok` although nothing new was provided.
    OkWithoutNewSample,
    /// `read_state` failed although a sample was provided.
    NoSampleAfterProvide(ErrorKind),
    /// `out` was modified by a failing `read_state`.
    OutputChangedOnError,
    /// The tick did not strictly increase.
    TickNotIncreasing {
        /// Previous tick.
        previous: u64,
        /// This tick.
        got: u64,
    },
    /// The timestamp went backwards.
    TimestampDecreased {
        /// Previous timestamp, ns.
        previous: u64,
        /// This timestamp, ns.
        got: u64,
    },
    /// A sample returned as `Ok` contains NaN or infinity.
    NonFiniteSample,
    /// A finite command was refused.
    FiniteCommandRejected(ErrorKind),
    /// A command with a NaN was accepted, or refused with another kind than `OutOfRange`.
    NonFiniteCommandNotRefused(Option<ErrorKind>),
    /// The motors received something else than the last accepted command (e.g. a NaN command
    /// leaked through, or a command written after a failed read was dropped).
    WrongCommandDelivered,
    /// `sample_clock_ns()` read earlier than the timestamp of a sample already returned (the
    /// safety layer would see that sample as younger than it is).
    SampleClockBehindSample {
        /// The newest sample's timestamp, ns.
        sample_ns: u64,
        /// The clock read after it, ns.
        clock_ns: u64,
    },
    /// `sample_clock_ns()` went backwards between two calls.
    SampleClockDecreased {
        /// Previous reading, ns.
        previous: u64,
        /// This reading, ns.
        got: u64,
    },
}

impl core::fmt::Display for Violation {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Violation::BlockingBoundTooLarge(ns) => write!(
                f,
                "max_blocking_ns() = {ns} ns exceeds MAX_BLOCKING_NS = {MAX_BLOCKING_NS} ns"
            ),
            Violation::OkWithoutNewSample => {
                f.write_str("read_state returned Ok although no new sample was provided")
            }
            Violation::NoSampleAfterProvide(k) => {
                write!(f, "read_state failed ({k}) although a sample was provided")
            }
            Violation::OutputChangedOnError => f.write_str("a failing read_state modified `out`"),
            Violation::TickNotIncreasing { previous, got } => {
                write!(f, "tick {got} does not increase past {previous}")
            }
            Violation::TimestampDecreased { previous, got } => {
                write!(f, "timestamp went back from {previous} ns to {got} ns")
            }
            Violation::NonFiniteSample => f.write_str("an Ok sample contains NaN or infinity"),
            Violation::FiniteCommandRejected(k) => {
                write!(f, "a finite command was refused ({k})")
            }
            Violation::NonFiniteCommandNotRefused(None) => {
                f.write_str("a command with a NaN was accepted")
            }
            Violation::NonFiniteCommandNotRefused(Some(k)) => write!(
                f,
                "a command with a NaN was refused as {k}, not as {}",
                ErrorKind::OutOfRange
            ),
            Violation::WrongCommandDelivered => {
                f.write_str("the motors received another command than the last accepted one")
            }
            Violation::SampleClockBehindSample {
                sample_ns,
                clock_ns,
            } => write!(
                f,
                "sample clock reads {clock_ns} ns, behind the sample stamped {sample_ns} ns"
            ),
            Violation::SampleClockDecreased { previous, got } => {
                write!(f, "sample clock went back from {previous} ns to {got} ns")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Violation {}

/// What the suite checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Report {
    /// Successful reads checked for monotonicity and finiteness.
    pub samples_checked: usize,
    /// Whether the harness could observe delivered commands (if false, the delivery checks of
    /// invariants 5 and 6 did not run).
    pub delivery_checked: bool,
    /// Whether "nothing new → `Err` with `out` untouched" (invariant 3) was checked.
    pub withholding_checked: bool,
    /// Whether the backend's [`Hal::sample_clock_ns`] was checked against its samples (false
    /// for a backend that cannot tell the time).
    pub clock_checked: bool,
}

fn sentinel_state() -> RobotState {
    let mut s = RobotState {
        tick: 0xDEAD_BEEF,
        timestamp_ns: 0xFEED_F00D,
        ..RobotState::default()
    };
    for (i, m) in s.motors.iter_mut().enumerate() {
        m.q = 1000.0 + i as f32;
        m.tau_est = -7.0;
    }
    s.foot_force = [1.5; crate::NUM_LEGS];
    s
}

/// Runs every check with `samples` consecutive samples. The HAL is left with motors commanded
/// to damping (Kd = 1).
pub fn run<H: Hal, X: Harness<H>>(
    hal: &mut H,
    harness: &mut X,
    samples: usize,
) -> Result<Report, Violation> {
    let mut report = Report::default();
    let bound = hal.max_blocking_ns();
    if bound > MAX_BLOCKING_NS {
        return Err(Violation::BlockingBoundTooLarge(bound));
    }

    // Invariant 3 and "no new sample → Err".
    if harness.can_withhold_samples() {
        harness.provide_nothing(hal);
        let mut out = sentinel_state();
        if hal.read_state(&mut out).is_ok() {
            return Err(Violation::OkWithoutNewSample);
        }
        if out != sentinel_state() {
            return Err(Violation::OutputChangedOnError);
        }
        report.withholding_checked = true;
    }

    // Invariants 1 and 2, and the sample clock's contract.
    let mut previous: Option<RobotState> = None;
    let mut previous_clock: Option<u64> = None;
    for _ in 0..samples {
        harness.provide_sample(hal);
        let mut s = sentinel_state();
        if let Err(e) = hal.read_state(&mut s) {
            return Err(Violation::NoSampleAfterProvide(e.kind()));
        }
        if !s.is_finite() {
            return Err(Violation::NonFiniteSample);
        }
        if let Some(p) = previous {
            if s.tick <= p.tick {
                return Err(Violation::TickNotIncreasing {
                    previous: p.tick,
                    got: s.tick,
                });
            }
            if s.timestamp_ns < p.timestamp_ns {
                return Err(Violation::TimestampDecreased {
                    previous: p.timestamp_ns,
                    got: s.timestamp_ns,
                });
            }
        }
        if let Some(clock_ns) = hal.sample_clock_ns() {
            if clock_ns < s.timestamp_ns {
                return Err(Violation::SampleClockBehindSample {
                    sample_ns: s.timestamp_ns,
                    clock_ns,
                });
            }
            if let Some(p) = previous_clock
                && clock_ns < p
            {
                return Err(Violation::SampleClockDecreased {
                    previous: p,
                    got: clock_ns,
                });
            }
            previous_clock = Some(clock_ns);
            report.clock_checked = true;
        }
        previous = Some(s);
        report.samples_checked += 1;
    }

    // Invariant 6: finite commands go through, non-finite ones are refused and not delivered.
    let good = RobotCommand {
        motors: [MotorCommand::servo(0.1, 0.0, 0.5, 10.0, 1.0); crate::NUM_MOTORS],
    };
    if let Err(e) = hal.write_command(&good) {
        return Err(Violation::FiniteCommandRejected(e.kind()));
    }
    if let Some(delivered) = harness.last_delivered_command(hal)
        && delivered != good
    {
        return Err(Violation::WrongCommandDelivered);
    }
    let mut bad = good;
    bad.motors[4].tau = f32::NAN;
    match hal.write_command(&bad) {
        Ok(()) => return Err(Violation::NonFiniteCommandNotRefused(None)),
        Err(e) if e.kind() != ErrorKind::OutOfRange => {
            return Err(Violation::NonFiniteCommandNotRefused(Some(e.kind())));
        }
        Err(_) => {}
    }
    if let Some(delivered) = harness.last_delivered_command(hal) {
        report.delivery_checked = true;
        // Either the good command is still the last delivered one (the bad one was dropped) or
        // a safe replacement was sent; the NaN itself must never arrive.
        if delivered != good
            && !(delivered.is_finite() && delivered.motors.iter().all(|m| m.tau == 0.0))
        {
            return Err(Violation::WrongCommandDelivered);
        }
    }

    // Invariant 5: a failed read does not stop the next command.
    harness.provide_nothing(hal);
    let mut out = sentinel_state();
    let _ = hal.read_state(&mut out);
    let damping = RobotCommand::damping(1.0);
    if let Err(e) = hal.write_command(&damping) {
        return Err(Violation::FiniteCommandRejected(e.kind()));
    }
    if report.delivery_checked {
        // Exactly `damping` for a plain backend; a wrapper may substitute its own damping gain.
        let is_damping = |c: &RobotCommand| {
            c.is_finite()
                && c.motors
                    .iter()
                    .all(|m| m.mode == MotorMode::Damping && m.tau == 0.0 && m.kp == 0.0)
        };
        match harness.last_delivered_command(hal) {
            Some(c) if is_damping(&c) => {}
            _ => return Err(Violation::WrongCommandDelivered),
        }
    }
    Ok(report)
}
