//! A scriptable HAL for tests: the test queues state samples, each with an optional fault, and
//! inspects the commands the code under test wrote.
//!
//! Capacities are const generics over inline `heapless` storage, so the mock also works in
//! `no_std` tests and never allocates. Samples are stamped by the mock (tick + 1 per produced
//! sample, its clock advanced by one period per produced sample and by [`MockHal::advance_ns`])
//! so scripts only describe the physics.
//!
//! Two faults, [`Fault::Stale`] and [`Fault::NaN`], make the mock break the [`Hal`] contract on
//! purpose (they model a broken backend): they exist to test that consumers such as
//! [`crate::safety::SafetyLayer`] catch such samples. The others are legal behaviour.

use crate::{ErrorKind, ErrorType, Hal, RobotCommand, RobotState};
use heapless::Deque;

/// What happens to one scripted sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fault {
    /// Delivered normally.
    #[default]
    None,
    /// Lost: the read returns [`ErrorKind::Timeout`]; the tick still advances (the robot produced it).
    Dropped,
    /// Arrives late: the next `n` reads (this one included) return [`ErrorKind::Timeout`], the
    /// read after them delivers it, stamped with its production tick and the delivery time.
    Delayed(u32),
    /// Fails its checksum: the read returns [`ErrorKind::Crc`].
    Corrupted,
    /// Contract violation on purpose: the read returns `Ok` with the previous sample again
    /// (same tick and timestamp).
    Stale,
    /// Contract violation on purpose: the read returns `Ok` with motor 0's `q` and the IMU's
    /// first gyroscope axis set to NaN.
    NaN,
}

/// The script already holds `S` samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScriptFull;

impl core::fmt::Display for ScriptFull {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("the mock's sample script is full")
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ScriptFull {}

/// The scriptable mock. `S`: script capacity (samples queued at once); `C`: how many of the most
/// recent commands are kept.
#[derive(Debug)]
pub struct MockHal<const S: usize, const C: usize> {
    script: Deque<(RobotState, Fault), S>,
    delayed: Option<(RobotState, u32)>,
    recorded: Deque<RobotCommand, C>,
    last_delivered: Option<RobotState>,
    period_ns: u64,
    now_ns: u64,
    tick: u64,
    reads: u64,
    writes_ok: u64,
    write_failures: u32,
    write_failure_kind: ErrorKind,
}

impl<const S: usize, const C: usize> MockHal<S, C> {
    /// An empty mock whose samples are `period_ns` apart.
    pub fn new(period_ns: u64) -> Self {
        MockHal {
            script: Deque::new(),
            delayed: None,
            recorded: Deque::new(),
            last_delivered: None,
            period_ns,
            now_ns: 0,
            tick: 0,
            reads: 0,
            writes_ok: 0,
            write_failures: 0,
            write_failure_kind: ErrorKind::Timeout,
        }
    }

    /// Queues a sample delivered normally.
    pub fn push_state(&mut self, state: RobotState) -> Result<(), ScriptFull> {
        self.push(state, Fault::None)
    }

    /// Queues a sample with a fault.
    pub fn push(&mut self, state: RobotState, fault: Fault) -> Result<(), ScriptFull> {
        self.script
            .push_back((state, fault))
            .map_err(|_| ScriptFull)
    }

    /// Samples still queued (including a delayed one in flight).
    pub fn pending(&self) -> usize {
        self.script.len() + usize::from(self.delayed.is_some())
    }

    /// The next `n` writes fail with `kind` and record nothing.
    pub fn fail_writes(&mut self, n: u32, kind: ErrorKind) {
        self.write_failures = n;
        self.write_failure_kind = kind;
    }

    /// Recorded commands, oldest first (at most `C`, the most recent).
    pub fn commands(&self) -> impl Iterator<Item = &RobotCommand> {
        self.recorded.iter()
    }

    /// The last command written successfully.
    pub fn last_command(&self) -> Option<&RobotCommand> {
        self.recorded.back()
    }

    /// Successful writes since construction (also those no longer kept).
    pub fn writes(&self) -> u64 {
        self.writes_ok
    }

    /// Read calls since construction.
    pub fn reads(&self) -> u64 {
        self.reads
    }

    /// Moves the mock's clock forward by `dt_ns` without producing a sample: the time a stalled
    /// controller spends away (the next sample is stamped that much later).
    pub fn advance_ns(&mut self, dt_ns: u64) {
        self.now_ns = self.now_ns.saturating_add(dt_ns);
    }

    fn stamp(&mut self, mut state: RobotState) -> RobotState {
        self.tick += 1;
        self.now_ns = self.now_ns.saturating_add(self.period_ns);
        state.tick = self.tick;
        state.timestamp_ns = self.now_ns;
        state
    }

    fn deliver(&mut self, state: RobotState, out: &mut RobotState) {
        self.last_delivered = Some(state);
        *out = state;
    }
}

impl<const S: usize, const C: usize> ErrorType for MockHal<S, C> {
    type Error = ErrorKind;
}

impl<const S: usize, const C: usize> Hal for MockHal<S, C> {
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), ErrorKind> {
        self.reads += 1;
        if let Some((state, left)) = self.delayed {
            if left > 0 {
                self.delayed = Some((state, left - 1));
                return Err(ErrorKind::Timeout);
            }
            self.delayed = None;
            // Delivered now: the production tick, a receive time that is not earlier than the
            // last delivered sample's.
            let mut s = state;
            let last_ts = self.last_delivered.map_or(0, |l| l.timestamp_ns);
            s.timestamp_ns = s.timestamp_ns.max(last_ts).max(self.now_ns);
            self.deliver(s, out);
            return Ok(());
        }
        let Some((state, fault)) = self.script.pop_front() else {
            return Err(ErrorKind::Timeout);
        };
        match fault {
            Fault::None => {
                let s = self.stamp(state);
                self.deliver(s, out);
                Ok(())
            }
            Fault::Dropped => {
                self.stamp(state);
                Err(ErrorKind::Timeout)
            }
            Fault::Delayed(n) => {
                let s = self.stamp(state);
                if n == 0 {
                    self.deliver(s, out);
                    return Ok(());
                }
                self.delayed = Some((s, n - 1));
                Err(ErrorKind::Timeout)
            }
            Fault::Corrupted => {
                self.stamp(state);
                Err(ErrorKind::Crc)
            }
            Fault::Stale => {
                let s = self.last_delivered.unwrap_or_default();
                *out = s;
                Ok(())
            }
            Fault::NaN => {
                let mut s = self.stamp(state);
                s.motors[0].q = f32::NAN;
                s.imu.gyroscope[0] = f32::NAN;
                self.deliver(s, out);
                Ok(())
            }
        }
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), ErrorKind> {
        if self.write_failures > 0 {
            self.write_failures -= 1;
            return Err(self.write_failure_kind);
        }
        if !command.is_finite() {
            return Err(ErrorKind::OutOfRange);
        }
        if self.recorded.is_full() {
            self.recorded.pop_front();
        }
        // Cannot fail: one slot was just freed if needed (C = 0 keeps nothing).
        let _ = self.recorded.push_back(*command);
        self.writes_ok += 1;
        Ok(())
    }

    fn max_blocking_ns(&self) -> u64 {
        0
    }

    fn sample_clock_ns(&self) -> Option<u64> {
        Some(self.now_ns)
    }
}
