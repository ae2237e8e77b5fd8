//! The dead-man: damping sent from another thread while the control loop misses its deadline.
//!
//! A stalled loop (a solver that does not return, a page fault storm, a priority inversion)
//! cannot damp itself, and Unitree's motors hold the last command they received. So a second
//! thread watches a [`Heartbeat`] the loop beats once per tick, and when no beat came for one
//! period plus a configurable margin it writes [`RobotCommand::damping`] through its own handle
//! to the motors (the `sink`, a [`CommandSink`]), once per period, until the loop beats again.
//!
//! Why this shape: the beat is one relaxed atomic increment, so the 800 Hz loop neither
//! allocates nor blocks nor reads a clock for it; all timing is on the dead-man's side, which
//! notes when the count last changed. The sink is a second handle owned by the dead-man (not a
//! lock shared with the loop): on a real robot the backend's own send-only handle
//! (`UnitreeUdp::command_sink`, `CanHal::command_sink`), so a loop stalled inside its own code
//! never keeps it from sending; any [`crate::Hal`] also serves (the mock in tests). When the loop resumes, its [`crate::safety::SafetyLayer`] sees the time gap in its
//! samples and latches its watchdog, so the loop too stays in damping until cleared.
//!
//! Only with the `std` feature (it needs a thread and a clock).

use crate::{CommandSink, RobotCommand};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Timing of the dead-man.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeadManConfig {
    /// The loop's period, ns: the deadline of each beat and the resend interval of damping.
    /// Default 1.25 ms (800 Hz).
    pub period_ns: u64,
    /// How far past its deadline the loop may be before damping goes out, ns. Default 10 ms,
    /// the safety layer's default sample gap; lower it on a quiet real-time kernel.
    pub margin_ns: u64,
    /// Kd of the damping command, N·m·s/rad. Default 2, the safety layer's default.
    pub damping_kd: f32,
}

impl Default for DeadManConfig {
    fn default() -> Self {
        DeadManConfig {
            period_ns: 1_250_000,
            margin_ns: 10_000_000,
            damping_kd: 2.0,
        }
    }
}

/// Why the dead-man did not start.
#[derive(Debug)]
pub enum DeadManError {
    /// `period_ns` is 0, or `damping_kd` negative or not finite.
    InvalidConfig,
    /// The operating system refused the thread.
    Spawn(std::io::Error),
}

impl core::fmt::Display for DeadManError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DeadManError::InvalidConfig => {
                f.write_str("dead-man period is 0 or its damping gain negative or not finite")
            }
            DeadManError::Spawn(e) => write!(f, "dead-man thread not started: {e}"),
        }
    }
}

impl std::error::Error for DeadManError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            DeadManError::Spawn(e) => Some(e),
            DeadManError::InvalidConfig => None,
        }
    }
}

#[derive(Debug, Default)]
struct Shared {
    beats: AtomicU64,
    damping_sent: AtomicU64,
    stalled: AtomicBool,
    stop: AtomicBool,
}

/// The loop's side: beat once per tick. Cloneable, `Send`, allocation-free to use.
#[derive(Clone, Debug)]
pub struct Heartbeat {
    shared: Arc<Shared>,
}

impl Heartbeat {
    /// Says "this tick's deadline was met". One atomic increment: no allocation, no lock, no
    /// system call.
    pub fn beat(&self) {
        self.shared.beats.fetch_add(1, Ordering::Relaxed);
    }

    /// True while the dead-man is damping because the loop is late.
    pub fn stalled(&self) -> bool {
        self.shared.stalled.load(Ordering::Relaxed)
    }
}

/// The watching thread. Dropping it stops the thread (and the sink with it).
#[derive(Debug)]
pub struct DeadMan<H> {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<H>>,
}

impl<H: CommandSink + Send + 'static> DeadMan<H> {
    /// Starts the thread, which arms at the first beat (a loop still starting up is not late)
    /// and from then on damps through `sink` whenever no beat came for
    /// `period_ns + margin_ns`.
    pub fn spawn(sink: H, config: DeadManConfig) -> Result<(Self, Heartbeat), DeadManError> {
        if config.period_ns == 0 || !(config.damping_kd >= 0.0 && config.damping_kd.is_finite()) {
            return Err(DeadManError::InvalidConfig);
        }
        let shared = Arc::new(Shared::default());
        let watched = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("dead-man".into())
            .spawn(move || watch(sink, config, &watched))
            .map_err(DeadManError::Spawn)?;
        let heartbeat = Heartbeat {
            shared: Arc::clone(&shared),
        };
        Ok((
            DeadMan {
                shared,
                thread: Some(thread),
            },
            heartbeat,
        ))
    }

    /// Damping commands the sink accepted so far.
    pub fn damping_sent(&self) -> u64 {
        self.shared.damping_sent.load(Ordering::Relaxed)
    }

    /// Stops the thread and hands the sink back (`None` if the thread itself failed).
    pub fn stop(mut self) -> Option<H> {
        self.shared.stop.store(true, Ordering::Relaxed);
        self.thread.take().and_then(|t| t.join().ok())
    }
}

impl<H> Drop for DeadMan<H> {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn watch<H: CommandSink>(mut sink: H, config: DeadManConfig, shared: &Shared) -> H {
    let period = Duration::from_nanos(config.period_ns);
    let deadline = period + Duration::from_nanos(config.margin_ns);
    // Poll a few times per period so the detection latency stays near the deadline.
    let poll = (period / 4).max(Duration::from_micros(50));
    let damping = RobotCommand::damping(config.damping_kd);
    let mut seen = shared.beats.load(Ordering::Relaxed);
    let mut seen_at = Instant::now();
    let mut armed = false;
    let mut last_sent: Option<Instant> = None;
    while !shared.stop.load(Ordering::Relaxed) {
        std::thread::sleep(poll);
        let beats = shared.beats.load(Ordering::Relaxed);
        let now = Instant::now();
        if beats != seen {
            seen = beats;
            seen_at = now;
            armed = true;
            last_sent = None;
            shared.stalled.store(false, Ordering::Relaxed);
            continue;
        }
        if !armed || now.duration_since(seen_at) <= deadline {
            continue;
        }
        shared.stalled.store(true, Ordering::Relaxed);
        if last_sent.is_none_or(|t| now.duration_since(t) >= period) {
            last_sent = Some(now);
            // A failed send is retried one period later; there is nobody to report it to but
            // the count.
            if sink.send_command(&damping).is_ok() {
                shared.damping_sent.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    sink
}
