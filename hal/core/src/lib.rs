//! Hardware abstraction for a 12-motor quadruped: state/command types, the [`Hal`] trait, a
//! safety layer that wraps any HAL, a scriptable mock, and a conformance suite.
//!
//! The firmware loop talks to motors only through [`Hal`], so the same loop drives a Go1 or an
//! A1 over Unitree's UDP protocol (`hal_unitree`), MIT-mode CAN motors (`hal_can`), the MuJoCo
//! simulator, or [`mock::MockHal`]. The crate is `no_std` without `alloc`: every type has a fixed
//! size so a whole sample or command is a plain `Copy` value on the real-time stack.
//!
//! Layout:
//! - [`types`]: [`RobotState`], [`RobotCommand`] and their parts (Unitree motor order).
//! - [`error`]: [`ErrorType`], [`Error`], [`ErrorKind`] (embedded-hal style).
//! - [`safety`]: [`safety::SafetyLayer`], limits, torque bound of the motors' PD law, power
//!   protection, watchdog on time, motor and battery health, e-stop.
//! - `deadman` (feature `std`): damping from another thread while the loop is stalled.
//! - [`mock`]: [`mock::MockHal`], scripted samples with fault injection, recorded commands.
//! - [`conformance`]: checks every implementation must pass, driven through a small harness.
//!
//! The firmware loop reads and writes through the safety layer, whatever the backend:
//!
//! ```
//! use hal::mock::MockHal;
//! use hal::safety::{SafetyConfig, SafetyLayer};
//! use hal::{Hal, MotorCommand, RobotCommand, RobotState};
//!
//! let mut robot = SafetyLayer::new(MockHal::<8, 4>::new(1_250_000), SafetyConfig::go1()).unwrap();
//! let mut standing = RobotState::default();
//! for leg in 0..hal::NUM_LEGS {
//!     standing.motors[3 * leg + 1].q = 0.8; // thigh, rad
//!     standing.motors[3 * leg + 2].q = -1.5; // calf, rad
//! }
//! robot.inner_mut().push_state(standing).unwrap();
//! let mut state = RobotState::default();
//! if robot.read_state(&mut state).is_ok() {
//!     // ... estimate, plan, WBC ...
//!     let mut command = RobotCommand::default();
//!     for (m, s) in command.motors.iter_mut().zip(state.motors.iter()) {
//!         *m = MotorCommand::servo(s.q, 0.0, 80.0, 30.0, 1.0); // 80 N·m asked
//!     }
//!     robot.write_command(&command).unwrap();
//! }
//! // The torque request was cut to the Go1 hip limit before reaching the motors.
//! assert_eq!(robot.inner().last_command().unwrap().motors[0].tau, 23.7);
//! // A joint measured outside its range (calf at 0 rad) latches damping.
//! robot.inner_mut().push_state(RobotState::default()).unwrap();
//! robot.read_state(&mut state).unwrap();
//! assert!(!robot.faults().is_empty());
//! ```
#![no_std]
#![warn(missing_docs)]

// `std` adds `std::error::Error` impls, the machine's clock and the dead-man thread; the firmware
// core never needs it.
#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
pub mod clock;
pub mod conformance;
#[cfg(feature = "std")]
pub mod deadman;
pub mod error;
pub mod mock;
pub mod safety;
pub mod types;

pub use error::{Error, ErrorKind, ErrorType};
pub use types::{
    Battery, Imu, MotorCommand, MotorMode, MotorState, NUM_LEGS, NUM_MOTORS, RobotCommand,
    RobotState,
};

/// Upper bound, for every implementation, on how long one call of [`Hal::read_state`] or
/// [`Hal::write_command`] may block: 0.5 ms, under half of the 800 Hz WBC period (1.25 ms), so a
/// loop that reads and writes once per tick keeps its deadline even when both calls hit their
/// bound.
pub const MAX_BLOCKING_NS: u64 = 500_000;

/// A robot's motors and sensors, read and commanded once per control tick.
///
/// # What implementations MUST guarantee
///
/// 1. **Monotonic samples.** Across successful [`read_state`](Hal::read_state) calls,
///    `RobotState::tick` is strictly increasing and `RobotState::timestamp_ns` is
///    non-decreasing. A sample whose source tick did not advance is not returned as `Ok`: it is
///    reported as [`ErrorKind::Stale`] (or [`ErrorKind::Timeout`] if nothing arrived at all).
/// 2. **Finite samples.** An `Ok` sample has only finite floating-point fields
///    ([`RobotState::is_finite`]); a sample that decodes to NaN/inf is rejected with
///    [`ErrorKind::Format`].
/// 3. **No partial output.** When `read_state` returns `Err`, `out` is left exactly as it was.
/// 4. **Bounded blocking.** Neither method blocks longer than
///    [`max_blocking_ns`](Hal::max_blocking_ns), which is at most [`MAX_BLOCKING_NS`].
///    Network backends are non-blocking (bound ≈ 0): "no packet yet" is an immediate
///    [`ErrorKind::Timeout`].
/// 5. **A failed read does not touch the motors.** `read_state` never writes to the motors, and
///    an `Err` from it does not cancel, queue or alter any command: the motors keep executing the
///    last command they received (until their own firmware timeout, if any), and the next
///    [`write_command`](Hal::write_command) sends exactly what it is given. Deciding what to
///    command after failed reads is the caller's job — [`safety::SafetyLayer`] switches to
///    damping after a configurable number of them.
/// 6. **No non-finite command reaches a motor.** `write_command` with any NaN/inf field
///    returns [`ErrorKind::OutOfRange`] and never forwards those values: a backend sends
///    nothing, [`safety::SafetyLayer`] sends damping instead. Finite values beyond what the wire
///    can encode are clamped to the wire's range before packing, never wrapped.
/// 7. **What `Ok` from `write_command` means.** The whole command was handed to the transport
///    (a UDP datagram accepted by the kernel, every CAN frame queued, the simulator's actuators
///    set); it does not mean the motors applied it. On `Err`, some motors may have received it
///    (e.g. one CAN bus of four failed); the caller should send a fresh command next tick.
///
/// The conformance suite in [`conformance`] checks 1–3 and 6 for any implementation.
pub trait Hal: ErrorType {
    /// Reads the newest state sample into `out`.
    ///
    /// Returns `Ok` only with a sample newer than the previously returned one. See the trait
    /// docs for the invariants.
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), Self::Error>;

    /// Sends one batched command to all motors. See the trait docs for the invariants.
    fn write_command(&mut self, command: &RobotCommand) -> Result<(), Self::Error>;

    /// The longest one call of `read_state` or `write_command` of this implementation can
    /// block, ns (≤ [`MAX_BLOCKING_NS`]). The default claims the trait-wide bound.
    fn max_blocking_ns(&self) -> u64 {
        MAX_BLOCKING_NS
    }

    /// The backend's monotonic clock now, ns, on the same clock as
    /// [`RobotState::timestamp_ns`], or `None` when the backend cannot tell (the default).
    ///
    /// It lets a consumer judge the age of the last sample when a read fails or when it writes
    /// without reading: [`safety::SafetyLayer`] trips its watchdog on time, not on a count of
    /// calls, when this is available. Implementations MUST return values that never decrease and
    /// are never earlier than the timestamp of a sample already returned; the call must not block.
    fn sample_clock_ns(&self) -> Option<u64> {
        None
    }
}

/// A send-only handle to a robot's motors: what a second sender (the `deadman` thread, a
/// firmware timer) needs to put a command on the wire without the control loop's [`Hal`].
///
/// Why a trait of its own rather than a second [`Hal`]: a handle that also read would take the
/// robot's samples from under the loop (two handles on one socket share its receive queue), so a
/// sink only sends. Every [`Hal`] is a sink (its [`Hal::write_command`]); a backend gives out a
/// separate sink of its own (`hal_unitree::udp::UnitreeUdp::command_sink`,
/// `hal_can::CanHal::command_sink`) so that a loop stalled while holding its [`Hal`] does not
/// hold the sink too.
///
/// Implementations MUST keep [`Hal`]'s invariants 4, 6 and 7 for [`send_command`]: bounded
/// blocking, no non-finite value forwarded, `Ok` meaning the whole command went to the
/// transport. A sink is encoded exactly like its backend's `write_command`, so the motors
/// cannot tell who sent a command.
///
/// [`send_command`]: CommandSink::send_command
pub trait CommandSink: ErrorType {
    /// Sends one batched command to all motors, as [`Hal::write_command`] does.
    fn send_command(&mut self, command: &RobotCommand) -> Result<(), Self::Error>;
}

impl<H: Hal + ?Sized> CommandSink for H {
    fn send_command(&mut self, command: &RobotCommand) -> Result<(), Self::Error> {
        self.write_command(command)
    }
}

impl<T: Hal + ?Sized> Hal for &mut T {
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), Self::Error> {
        T::read_state(self, out)
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), Self::Error> {
        T::write_command(self, command)
    }

    fn max_blocking_ns(&self) -> u64 {
        T::max_blocking_ns(self)
    }

    fn sample_clock_ns(&self) -> Option<u64> {
        T::sample_clock_ns(self)
    }
}
