//! Real-time set-up of the loop's thread and its clock: `mlockall`, `SCHED_FIFO` at a chosen
//! priority, an optional CPU pin, and absolute-time sleeps on `CLOCK_MONOTONIC`.
//!
//! Why absolute sleeps: a relative `sleep(period − work)` adds every wake-up's lateness to the
//! next deadline and the loop drifts; `clock_nanosleep(TIMER_ABSTIME)` on deadlines
//! `t0 + k·period` keeps the k-th tick's deadline fixed whatever happened before it.
//!
//! Each step that is not permitted (no `CAP_SYS_NICE`, an `RLIMIT_MEMLOCK` too small, a CPU
//! outside the cgroup's set) is reported in [`RtReport`] with the reason and the loop runs
//! without it: a development machine still runs the firmware, and the report says plainly that
//! its timing is not real-time.

use hal::clock::monotonic_ns;
use nix::sys::mman::{MlockAllFlags, mlockall};
use nix::sys::time::TimeSpec;
use nix::time::{ClockId, ClockNanosleepFlags, clock_gettime, clock_nanosleep};

/// What the real-time set-up achieved (each `Err` is the reason a step was not taken).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RtReport {
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`.
    pub memory_locked: Result<(), String>,
    /// SCHED_FIFO at this priority.
    pub fifo_priority: Result<u8, String>,
    /// Pinned to this CPU.
    pub cpu: Result<Option<usize>, String>,
}

impl RtReport {
    /// Warnings for what did not take effect, one line each.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Err(e) = &self.memory_locked {
            out.push(format!(
                "warning: memory not locked ({e}): page faults can stall the loop"
            ));
        }
        if let Err(e) = &self.fifo_priority {
            out.push(format!(
                "warning: not SCHED_FIFO ({e}): running SCHED_OTHER, timing is not real-time \
                 (run as root, with CAP_SYS_NICE, or LimitRTPRIO in the systemd unit)"
            ));
        }
        if let Err(e) = &self.cpu {
            out.push(format!("warning: not pinned ({e})"));
        }
        out
    }
}

/// Locks memory (if `lock_memory`), makes the calling thread SCHED_FIFO at `priority` (if > 0)
/// and pins it to `cpu` (if given). Never fails: see [`RtReport`].
pub fn setup_current_thread(lock_memory: bool, priority: u8, cpu: Option<usize>) -> RtReport {
    let memory_locked = if lock_memory {
        mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE)
            .map_err(|e| format!("mlockall: {e}"))
    } else {
        Err("disabled by configuration".into())
    };
    let fifo_priority = if priority == 0 {
        Err("priority 0 configured".into())
    } else {
        set_fifo(priority).map(|()| priority)
    };
    let cpu = match cpu {
        None => Ok(None),
        Some(c) => {
            let mut set = nix::sched::CpuSet::new();
            set.set(c)
                .and_then(|()| nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), &set))
                .map(|()| Some(c))
                .map_err(|e| format!("sched_setaffinity to CPU {c}: {e}"))
        }
    };
    RtReport {
        memory_locked,
        fifo_priority,
        cpu,
    }
}

/// SCHED_FIFO at `priority` for the calling thread.
#[allow(unsafe_code)]
fn set_fifo(priority: u8) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: `pthread_self()` is the calling thread, alive for the call; `param` is a valid,
    // initialised `sched_param` that outlives the call, which only reads it.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "pthread_setschedparam(SCHED_FIFO, {priority}): {}",
            std::io::Error::from_raw_os_error(rc)
        ))
    }
}

/// The scheduling policy and priority of the calling thread as the kernel reports them
/// (`("SCHED_FIFO", 80)`), to check that the set-up took.
#[allow(unsafe_code)]
pub fn current_policy() -> (&'static str, i32) {
    let mut policy = 0;
    let mut param = libc::sched_param { sched_priority: 0 };
    // SAFETY: both out-pointers are valid for writes for the duration of the call.
    let rc = unsafe { libc::pthread_getschedparam(libc::pthread_self(), &mut policy, &mut param) };
    if rc != 0 {
        return ("unknown", 0);
    }
    let name = match policy {
        libc::SCHED_FIFO => "SCHED_FIFO",
        libc::SCHED_RR => "SCHED_RR",
        libc::SCHED_OTHER => "SCHED_OTHER",
        _ => "other",
    };
    (name, param.sched_priority)
}

/// A request to the kernel's power management that CPUs wake from idle within 0 µs (no deep
/// C-states, whose exit latency lands on the wake-up of every tick), held for as long as this
/// value lives: the kernel drops the request when `/dev/cpu_dma_latency` is closed. Where the
/// machine has no cpuidle driver (some VMs) the request is accepted and changes nothing.
#[derive(Debug)]
pub struct WakeupLatencyHold {
    _file: std::fs::File,
}

/// Asks for 0 µs wake-up latency from idle (what cyclictest does unless told not to). The error
/// is the warning to print: the loop runs without the request.
pub fn hold_zero_wakeup_latency() -> Result<WakeupLatencyHold, String> {
    use std::io::Write;
    const PATH: &str = "/dev/cpu_dma_latency";
    let warning = |e: std::io::Error| {
        format!("warning: wake-up latency not held ({PATH}: {e}): idle states can delay wake-ups")
    };
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .open(PATH)
        .map_err(warning)?;
    // The device takes the latency as a binary 32-bit integer, µs.
    file.write_all(&0i32.to_ne_bytes()).map_err(warning)?;
    Ok(WakeupLatencyHold { _file: file })
}

/// Sleeps until `deadline_ns` on `CLOCK_MONOTONIC` (absolute; returns at once if it has
/// passed), retrying when a signal interrupts. Allocates nothing.
pub fn sleep_until_ns(deadline_ns: u64) {
    let t = TimeSpec::new(
        (deadline_ns / 1_000_000_000) as _,
        (deadline_ns % 1_000_000_000) as _,
    );
    while let Err(nix::errno::Errno::EINTR) = clock_nanosleep(
        ClockId::CLOCK_MONOTONIC,
        ClockNanosleepFlags::TIMER_ABSTIME,
        &t,
    ) {}
}

/// The loop periods the firmware runs at, µs.
pub const PERIOD_US: core::ops::RangeInclusive<u64> = 500..=10_000;

/// Whether `max_sleep_us` bounds a wait of a `period_us` loop sensibly: 0 (no bound), or from
/// 50 µs (shorter sleeps are mostly wake-up overhead) up to the period.
pub fn max_sleep_us_is_valid(max_sleep_us: u64, period_us: u64) -> bool {
    max_sleep_us == 0 || (50..=period_us).contains(&max_sleep_us)
}

/// Where a wait that may sleep at most `max_sleep_ns` at a time (0: no bound) sets its next
/// wake-up, `now_ns` being the clock: the deadline, or `max_sleep_ns` from now if sooner.
pub fn next_wake_ns(now_ns: u64, deadline_ns: u64, max_sleep_ns: u64) -> u64 {
    if max_sleep_ns == 0 {
        deadline_ns
    } else {
        deadline_ns.min(now_ns.saturating_add(max_sleep_ns))
    }
}

/// Sleeps until `deadline_ns` in absolute sleeps of at most `max_sleep_ns` each (0: one sleep);
/// returns the clock at the wake-up that found the deadline passed.
///
/// Why bound a sleep: a hypervisor that sees its virtual CPU halt polls for it a short while
/// (KVM's `halt_poll_ns`, 200 µs by default) and then gives the physical CPU to other work. On
/// this project's VM the loop's tick after a whole-period sleep takes about 1.7 times as long
/// as after short sleeps (p50 about 50 against 29 µs), and what slows it was not found from
/// inside: fixed arithmetic and random reads of 256 kB slow by 0–30 % and 0–20 %
/// (`latency_profile --idle-penalty`), and running the WBC on a copy and reading the node's
/// memory 150 µs before the deadline, then spinning to it, won back 6 of the 21 µs (README).
/// Waking within the polling window keeps the tick at its pace. The cost: the virtual CPU never
/// halts, so the host counts it busy, and a host that caps the VM's CPU time stalled the loop
/// for up to 30 ms here once the other CPU was busy as well. On a robot's own computer, with an
/// isolated CPU, no one else runs on it and one sleep is right.
pub fn sleep_until_bounded_ns(deadline_ns: u64, max_sleep_ns: u64) -> u64 {
    loop {
        let now = monotonic_ns();
        if now >= deadline_ns {
            return now;
        }
        sleep_until_ns(next_wake_ns(now, deadline_ns, max_sleep_ns));
    }
}

/// CPU time the calling thread has used, ns (`CLOCK_THREAD_CPUTIME_ID`; 0 if unreadable).
pub fn thread_cpu_ns() -> u64 {
    clock_gettime(ClockId::CLOCK_THREAD_CPUTIME_ID).map_or(0, |t| {
        t.tv_sec() as u64 * 1_000_000_000 + t.tv_nsec() as u64
    })
}

/// Deadlines `t0 + k·period` and the lateness of each wake-up against its deadline.
#[derive(Clone, Copy, Debug)]
pub struct Periodic {
    period_ns: u64,
    next_ns: u64,
    /// The longest single sleep of a wait, ns (0: the whole wait is one sleep).
    max_sleep_ns: u64,
    /// Wake-ups later than one period (a deadline missed).
    pub overruns: u64,
    /// Deadlines skipped after an overrun (the loop re-phases rather than bursting to catch up).
    pub skipped: u64,
}

impl Periodic {
    /// The first deadline one period from now.
    pub fn new(period_ns: u64) -> Self {
        Periodic {
            period_ns,
            next_ns: monotonic_ns() + period_ns,
            max_sleep_ns: 0,
            overruns: 0,
            skipped: 0,
        }
    }

    /// Sleeps until the next deadline; returns (wake-up time, lateness), ns. A wake-up more than
    /// a period late counts as an overrun and the deadlines already missed are skipped.
    pub fn wait(&mut self) -> (u64, u64) {
        let deadline = self.next_ns;
        let woke = sleep_until_bounded_ns(deadline, self.max_sleep_ns);
        let late = woke.saturating_sub(deadline);
        self.next_ns = deadline + self.period_ns;
        if late >= self.period_ns {
            self.overruns += 1;
            let missed = late / self.period_ns;
            self.skipped += missed;
            self.next_ns += missed * self.period_ns;
        }
        (woke, late)
    }

    /// Waits in sleeps of at most `max_sleep_ns` each (0: one sleep per wait; see
    /// [`sleep_until_bounded_ns`]).
    pub fn with_max_sleep_ns(mut self, max_sleep_ns: u64) -> Self {
        self.max_sleep_ns = max_sleep_ns;
        self
    }

    /// The period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel's current wake-up latency bound, µs (`/dev/cpu_dma_latency` reads it back).
    fn current_wakeup_latency_us() -> std::io::Result<i32> {
        use std::io::Read;
        let mut bytes = [0u8; 4];
        std::fs::File::open("/dev/cpu_dma_latency")?.read_exact(&mut bytes)?;
        Ok(i32::from_ne_bytes(bytes))
    }

    #[test]
    fn a_bounded_sleep_steps_to_its_deadline_and_never_past_it() {
        // Unbounded: straight to the deadline.
        assert_eq!(next_wake_ns(1_000, 2_250_000, 0), 2_250_000);
        // Bounded: steps of the bound, then the deadline itself.
        let (deadline, bound) = (1_250_000, 150_000);
        let mut now = 0;
        let mut steps = 0;
        while now < deadline {
            let wake = next_wake_ns(now, deadline, bound);
            assert!(wake > now && wake - now <= bound && wake <= deadline);
            now = wake;
            steps += 1;
        }
        assert_eq!((now, steps), (deadline, 9));
        // Near the end of the clock's range the step saturates instead of wrapping.
        assert_eq!(next_wake_ns(u64::MAX - 10, u64::MAX, bound), u64::MAX);
    }

    #[test]
    fn a_bounded_wait_wakes_at_its_deadlines_not_before() {
        let mut periodic = Periodic::new(2_000_000).with_max_sleep_ns(150_000);
        for _ in 0..5 {
            let deadline = periodic.next_ns;
            let (woke, late) = periodic.wait();
            assert!(
                woke >= deadline,
                "woke {woke} before its deadline {deadline}"
            );
            assert_eq!(late, woke - deadline);
        }
    }

    #[test]
    fn the_wakeup_latency_request_holds_while_its_value_lives() {
        match hold_zero_wakeup_latency() {
            // (What it reads once dropped depends on other processes' requests too.)
            Ok(_hold) => assert_eq!(current_wakeup_latency_us().unwrap(), 0),
            // Without the right to write the device (not root), the reason names it.
            Err(w) => {
                assert!(w.contains("/dev/cpu_dma_latency"), "{w}");
                assert!(
                    std::fs::OpenOptions::new()
                        .write(true)
                        .open("/dev/cpu_dma_latency")
                        .is_err(),
                    "the device opens for writing but the hold failed: {w}"
                );
            }
        }
    }
}
