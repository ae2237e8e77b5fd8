//! Issue 13, the watchdog on time and the dead-man on the CAN backend: the backend tells the
//! safety layer the time of its reply clock, and a stalled loop gets damping on the buses from
//! the dead-man's own handles (`CanHal::command_sink`), here on shared in-memory buses whose
//! motor side a test thread reads (the kernel of this machine has no CAN).

use hal::deadman::{DeadMan, DeadManConfig, Heartbeat};
use hal::safety::{Faults, SafetyConfig, SafetyLayer};
use hal::{Hal, MotorCommand, RobotCommand, RobotState};
use hal_can::backend::{CanConfig, CanHal};
use hal_can::mit::{self, MotorRanges};
use hal_can::{MemFrame, MemoryBus, SharedMemoryBus};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The reply clock of the clock test, set by the test itself.
static NOW_NS: AtomicU64 = AtomicU64::new(0);

fn set_clock() -> u64 {
    NOW_NS.load(Ordering::Relaxed)
}

/// Standing joint angles within the Go1 limits the layer uses, rad.
fn standing_q(joint: usize) -> f32 {
    [0.0, 0.8, -1.5][joint % 3]
}

fn standing() -> RobotCommand {
    RobotCommand {
        motors: core::array::from_fn(|j| MotorCommand::servo(standing_q(j), 0.0, 0.0, 20.0, 0.5)),
    }
}

/// Every motor answers each command frame it was sent at its standing angle (DLC 6).
fn motors_answer(hal: &mut CanHal<MemoryBus<32>, 4>) {
    let config = *hal.config();
    for (b, bus) in hal.buses_mut().iter_mut().enumerate() {
        while let Some(f) = bus.take_sent() {
            let id = mit::standard_raw_id(&f).unwrap();
            let joint = (0..12)
                .find(|&j| config.motors[j].bus == b && config.motors[j].id == id)
                .unwrap();
            let reply: MemFrame = mit::encode_reply(
                0,
                id as u8,
                &config.motors[joint].ranges,
                standing_q(joint),
                0.0,
                0.0,
                None,
            )
            .unwrap();
            bus.inject(reply).unwrap();
        }
    }
}

/// The safety layer judges the age of the last sample by the HAL's clock, which the CAN backend
/// did not tell: when the motors stopped answering, the watchdog waited for 9 failed reads
/// instead of the allowed time. The backend's clock is its reply clock; 30 ms after the last
/// sample (three times the default gap) the first failed read trips the watchdog.
#[test]
fn issue_13_can_sample_clock_is_the_reply_clock_and_trips_the_watchdog_on_time() {
    let config = CanConfig::one_bus_per_leg(MotorRanges::AK80_9);
    let mut hal = CanHal::new(
        core::array::from_fn(|_| MemoryBus::new()),
        config,
        set_clock,
    )
    .unwrap();
    NOW_NS.store(1_000_000_000, Ordering::Relaxed);
    hal.write_command(&standing()).unwrap();
    motors_answer(&mut hal);
    let mut out = RobotState::default();
    hal.read_state(&mut out).unwrap();
    assert_eq!(out.timestamp_ns, 1_000_000_000);
    assert_eq!(hal.sample_clock_ns(), Some(1_000_000_000));
    NOW_NS.store(1_500_000_000, Ordering::Relaxed);
    assert_eq!(hal.sample_clock_ns(), Some(1_500_000_000));

    let mut layer = SafetyLayer::new(hal, SafetyConfig::go1()).unwrap();
    NOW_NS.store(2_000_000_000, Ordering::Relaxed);
    layer.write_command(&standing()).unwrap();
    motors_answer(layer.inner_mut());
    layer.read_state(&mut out).unwrap();
    assert!(layer.faults().is_empty(), "{:?}", layer.faults());
    // The motors fall silent (unpowered, cable off): no reply to the next command.
    NOW_NS.store(2_030_000_000, Ordering::Relaxed);
    layer.write_command(&standing()).unwrap();
    assert!(layer.read_state(&mut out).is_err());
    assert!(
        layer.faults().contains(Faults::WATCHDOG),
        "{:?}",
        layer.faults()
    );
}

type Bus = SharedMemoryBus<1024>;

/// The loop's period and the dead-man's resend interval.
const PERIOD: Duration = Duration::from_millis(2);
/// How late the loop may be before damping goes out: generous, because this VM is shared and a
/// loop merely late by scheduling must not trip it.
const MARGIN: Duration = Duration::from_millis(50);
/// Allowance for the scheduler of a shared machine on top of the dead-man's own latency (one
/// poll, a quarter period) and the motor side's 0.2 ms poll.
const SLACK: Duration = Duration::from_millis(50);
const DAMPING_KD: f32 = 3.0;

/// The motors' side of the four buses: every frame sent, with its bus and when it was taken.
struct Motors {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Vec<(Instant, usize, MemFrame)>>,
}

impl Motors {
    fn start(buses: [Bus; 4]) -> Motors {
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let thread = std::thread::spawn(move || {
            let mut received = Vec::with_capacity(32_768);
            while !stop2.load(Ordering::Relaxed) {
                for (b, bus) in buses.iter().enumerate() {
                    while let Some(f) = bus.with(|bus| bus.take_sent()) {
                        received.push((Instant::now(), b, f));
                    }
                }
                std::thread::sleep(Duration::from_micros(200));
            }
            received
        });
        Motors { stop, thread }
    }

    fn stop(self) -> Vec<(Instant, usize, MemFrame)> {
        std::thread::sleep(Duration::from_millis(20));
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap()
    }
}

/// A control loop on time for `duration`: one command and one beat per period. Returns the
/// instant just before its first and its last beat.
fn run_loop(
    can: &mut CanHal<Bus, 4>,
    command: &RobotCommand,
    heartbeat: &Heartbeat,
    duration: Duration,
) -> (Instant, Instant) {
    let start = Instant::now();
    let mut next = start;
    let (mut first, mut last) = (None, start);
    while start.elapsed() < duration {
        can.write_command(command).unwrap();
        last = Instant::now();
        first.get_or_insert(last);
        heartbeat.beat();
        next += PERIOD;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    (first.unwrap(), last)
}

fn monotonic_ns() -> u64 {
    static EPOCH: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    EPOCH.get_or_init(Instant::now).elapsed().as_nanos() as u64
}

#[test]
fn issue_13_can_deadman_puts_damping_on_the_buses_while_the_loop_stalls() {
    let buses: [Bus; 4] = core::array::from_fn(|_| Bus::new());
    let motors = Motors::start(core::array::from_fn(|b| {
        hal_can::TryCloneBus::try_clone(&buses[b]).unwrap()
    }));
    let config = CanConfig::one_bus_per_leg(MotorRanges::AK80_9);
    let mut can = CanHal::new(buses, config, monotonic_ns).unwrap();
    let deadman_config = DeadManConfig {
        period_ns: PERIOD.as_nanos() as u64,
        margin_ns: MARGIN.as_nanos() as u64,
        damping_kd: DAMPING_KD,
    };
    let (deadman, heartbeat) = DeadMan::spawn(can.command_sink().unwrap(), deadman_config).unwrap();

    let servo = standing();
    let (_, last_beat) = run_loop(&mut can, &servo, &heartbeat, Duration::from_millis(200));
    assert_eq!(deadman.damping_sent(), 0, "a loop on time is left alone");
    // The loop stalls for 1 s (a solver that does not return).
    std::thread::sleep(Duration::from_secs(1));
    assert!(heartbeat.stalled());
    let (resumed, _) = run_loop(&mut can, &servo, &heartbeat, Duration::from_millis(300));
    assert!(!heartbeat.stalled());
    let sent = deadman.damping_sent();
    drop(deadman);
    let received = motors.stop();

    // The frames the encoder writes for each motor, per (bus, id).
    let frame_of = |joint: usize, command: &RobotCommand| -> (usize, MemFrame) {
        let m = config.motors[joint];
        let f = mit::encode_command(m.id, &m.ranges, &command.motors[joint]).unwrap();
        (m.bus, f)
    };
    let damping_frames: Vec<(usize, MemFrame)> = (0..12)
        .map(|j| frame_of(j, &RobotCommand::damping(DAMPING_KD)))
        .collect();
    let servo_frames: Vec<(usize, MemFrame)> = (0..12).map(|j| frame_of(j, &servo)).collect();
    assert!(
        received.iter().all(|(_, b, f)| {
            damping_frames.contains(&(*b, *f)) || servo_frames.contains(&(*b, *f))
        }),
        "only the loop's commands and the encoder's damping reach the motors"
    );
    let damping: Vec<Instant> = received
        .iter()
        .filter(|(_, b, f)| damping_frames.contains(&(*b, *f)))
        .map(|(t, _, _)| *t)
        .collect();
    let deadline = last_beat + PERIOD + MARGIN;
    let first = *damping.first().expect("damping reached the motors");
    assert!(first >= deadline, "damping before the loop's deadline");
    assert!(
        first <= deadline + SLACK,
        "first damping {:?} after the deadline",
        first - deadline
    );
    assert!(
        damping.len() >= 20 * 12,
        "only {} damping frames",
        damping.len()
    );
    let last = *damping.last().unwrap();
    assert!(
        last <= resumed + SLACK,
        "damping went on {:?} after the loop beat again",
        last.saturating_duration_since(resumed)
    );
    assert!(
        received
            .iter()
            .any(|(t, b, f)| *t > last && servo_frames.contains(&(*b, *f))),
        "the loop's own commands follow"
    );
    assert_eq!(
        damping.len() as u64,
        12 * sent,
        "every damping command reached all 12 motors"
    );
}
