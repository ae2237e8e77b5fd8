//! The UDP backend against a fake robot on 127.0.0.1: a thread, started and stopped by each
//! test, that decodes every LowCmd with the robot-side codec and answers with a LowState whose
//! joints echo the commanded positions. Also: the conformance suite, allocation-freedom of the
//! read/write cycle, and rejection/counting of bad datagrams.

use alloc_counter::{CountingAllocator, count_allocations};
use hal::conformance::{self, Harness};
use hal::safety::{Faults, SafetyConfig, SafetyLayer};
use hal::{Error, ErrorKind, Hal, MotorCommand, RobotCommand, RobotState};
use hal_unitree::udp::{UdpConfig, UdpError, UnitreeUdp};
use hal_unitree::{LowCmd, LowCmdReceiver, LowState, Robot, encode_low_state};
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// What the peer does with each valid LowCmd.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Answer {
    /// A valid LowState with a fresh tick.
    Echo,
    /// A LowState with one payload byte flipped after the CRC was computed.
    Corrupt,
    /// A LowState one byte short.
    Truncated,
    /// The same tick as the previous answer.
    SameTick,
    /// Only a forged LowState (valid CRC, from the robot's address) with this raw tick.
    Forged(u32),
}

struct FakeRobot {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    last_command: Arc<Mutex<Option<RobotCommand>>>,
    answer: Arc<Mutex<Answer>>,
    thread: Option<JoinHandle<u64>>,
}

impl FakeRobot {
    fn start(robot: Robot) -> FakeRobot {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket
            .set_read_timeout(Some(Duration::from_millis(5)))
            .unwrap();
        let addr = socket.local_addr().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let last_command = Arc::new(Mutex::new(None));
        let answer = Arc::new(Mutex::new(Answer::Echo));
        let (stop2, last2, answer2) = (stop.clone(), last_command.clone(), answer.clone());
        let thread = std::thread::spawn(move || {
            let mut rx = LowCmdReceiver::new(robot);
            let mut buf = [0u8; 2048];
            let mut tx = [0u8; 1024];
            // The tick counts real time in the robot's unit, as a real MCU's does (the host
            // refuses ticks that run ahead of its clock); `cycle` paces the host so that it
            // advances between answers.
            let start = std::time::Instant::now();
            let clock_tick =
                || 1000 + (start.elapsed().as_nanos() as u64 / robot.tick_period_ns()) as u32;
            let mut tick = 1000u32;
            let mut packet = LowCmd::default();
            let mut cmd = RobotCommand::default();
            while !stop2.load(Ordering::Relaxed) {
                let Ok((n, from)) = socket.recv_from(&mut buf) else {
                    continue;
                };
                if rx.accept(&buf[..n], &mut packet, &mut cmd).is_err() {
                    continue;
                }
                *last2.lock().unwrap() = Some(cmd);
                let mode = *answer2.lock().unwrap();
                if mode != Answer::SameTick {
                    tick = clock_tick().max(tick + 1);
                }
                let mut state = RobotState {
                    tick: match mode {
                        Answer::Forged(t) => t as u64,
                        _ => tick as u64,
                    },
                    ..RobotState::default()
                };
                for (m, c) in state.motors.iter_mut().zip(cmd.motors.iter()) {
                    m.q = c.q;
                    m.dq = c.dq;
                    m.tau_est = c.tau;
                    m.mode = c.mode;
                    m.temperature_c = Some(31.0);
                }
                state.foot_force = [1.0, 2.0, 3.0, 4.0];
                let len =
                    encode_low_state(robot, &LowState::from_robot_state(&state), &mut tx).unwrap();
                let len = match mode {
                    Answer::Corrupt => {
                        tx[100] ^= 0x40;
                        len
                    }
                    Answer::Truncated => len - 1,
                    _ => len,
                };
                socket.send_to(&tx[..len], from).unwrap();
            }
            rx.counters.accepted
        });
        FakeRobot {
            addr,
            stop,
            last_command,
            answer,
            thread: Some(thread),
        }
    }

    fn set_answer(&self, a: Answer) {
        *self.answer.lock().unwrap() = a;
    }

    fn last_command(&self) -> Option<RobotCommand> {
        *self.last_command.lock().unwrap()
    }

    /// Stops the thread and returns how many LowCmd it accepted.
    fn stop(mut self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for FakeRobot {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Host loop period of these tests: above the Go1's 1 ms tick, so the fake robot's real-time
/// tick advances between two answers.
const TICK_PACE: Duration = Duration::from_micros(1250);

fn open(robot: Robot, peer: &FakeRobot) -> UnitreeUdp {
    let config = UdpConfig::new(robot)
        .with_robot_addr(peer.addr)
        .with_local_addr("127.0.0.1:0".parse().unwrap());
    UnitreeUdp::open(config).unwrap()
}

fn command(k: usize) -> RobotCommand {
    let mut c = RobotCommand::default();
    for (i, m) in c.motors.iter_mut().enumerate() {
        *m = MotorCommand::servo(0.01 * (k + i) as f32, 0.5, 1.0 + 0.25 * i as f32, 30.0, 1.5);
    }
    c
}

/// Paces the host like a control loop (longer than one Go1 tick, 1 ms), writes, waits for the
/// answer, reads.
fn cycle(
    hal: &mut UnitreeUdp,
    cmd: &RobotCommand,
    out: &mut RobotState,
) -> Result<(), hal_unitree::udp::UdpError> {
    std::thread::sleep(TICK_PACE);
    hal.write_command(cmd)?;
    assert!(
        hal.wait_readable(Duration::from_secs(2)).unwrap(),
        "fake robot did not answer"
    );
    hal.read_state(out)
}

fn loopback_echo(robot: Robot) {
    let peer = FakeRobot::start(robot);
    let mut hal = open(robot, &peer);
    let mut out = RobotState::default();
    let mut last_tick = 0;
    for k in 0..50 {
        let cmd = command(k);
        cycle(&mut hal, &cmd, &mut out).unwrap();
        assert!(out.tick > last_tick);
        last_tick = out.tick;
        for (m, c) in out.motors.iter().zip(cmd.motors.iter()) {
            assert_eq!(m.q, c.q);
            assert_eq!(m.dq, c.dq);
            // τ went through two 1/256 quantisations (LowCmd, LowState).
            assert!((m.tau_est - c.tau).abs() <= 1.0 / 256.0 + 1e-6);
            assert_eq!(m.temperature_c, Some(31.0));
        }
        assert_eq!(out.foot_force, [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(peer.last_command().unwrap().motors[3].kp, 30.0);
    }
    assert_eq!(hal.counters().accepted, 50);
    assert_eq!(hal.counters().rejected(), 0);
    assert_eq!(peer.stop(), 50);
}

#[test]
fn go1_loopback_with_fake_robot() {
    loopback_echo(Robot::Go1);
}

#[test]
fn a1_loopback_with_fake_robot() {
    loopback_echo(Robot::A1);
}

#[test]
fn bad_datagrams_are_rejected_counted_and_leave_the_sample_alone() {
    let peer = FakeRobot::start(Robot::Go1);
    let mut hal = open(Robot::Go1, &peer);
    let mut out = RobotState::default();
    cycle(&mut hal, &command(0), &mut out).unwrap();
    let good = out;
    let expect_rejected = |hal: &mut UnitreeUdp, out: &mut RobotState, answer, kind| {
        let good = *out;
        peer.set_answer(answer);
        let e = cycle(hal, &command(1), out).unwrap_err();
        assert_eq!(e.kind(), kind);
        assert_eq!(
            *out, good,
            "a rejected datagram leaves the last sample alone"
        );
    };
    expect_rejected(&mut hal, &mut out, Answer::Corrupt, ErrorKind::Crc);
    expect_rejected(&mut hal, &mut out, Answer::Truncated, ErrorKind::Format);
    peer.set_answer(Answer::Echo);
    cycle(&mut hal, &command(2), &mut out).unwrap();
    // The peer now repeats the tick it just sent.
    expect_rejected(&mut hal, &mut out, Answer::SameTick, ErrorKind::Stale);
    let c = hal.counters();
    assert_eq!(
        (c.accepted, c.crc_errors, c.length_errors, c.stale),
        (2, 1, 1, 1)
    );
    // Nothing queued: an immediate timeout, not a block.
    assert_eq!(
        hal.read_state(&mut out).unwrap_err().kind(),
        ErrorKind::Timeout
    );
    peer.set_answer(Answer::Echo);
    cycle(&mut hal, &command(2), &mut out).unwrap();
    assert!(out.tick > good.tick);
}

/// Other sources never reach the connected socket: nothing is even queued.
#[test]
fn datagrams_from_other_addresses_are_ignored() {
    let peer = FakeRobot::start(Robot::Go1);
    let mut hal = open(Robot::Go1, &peer);
    let intruder = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut tx = [0u8; 807];
    let n = encode_low_state(
        Robot::Go1,
        &LowState {
            tick: 5,
            ..LowState::default()
        },
        &mut tx,
    )
    .unwrap();
    intruder
        .send_to(&tx[..n], hal.local_addr().unwrap())
        .unwrap();
    assert!(!hal.wait_readable(Duration::from_millis(100)).unwrap());
    let mut out = RobotState::default();
    assert_eq!(
        hal.read_state(&mut out).unwrap_err().kind(),
        ErrorKind::Timeout
    );
    // The robot is still heard.
    cycle(&mut hal, &command(0), &mut out).unwrap();
}

/// Issue 13: one forged LowState from the robot's address with tick + 10⁶ was accepted, and then
/// every genuine packet was rejected as stale (17 minutes of lock-out). Also a raw tick of
/// u32::MAX, the furthest future the wire carries. Both are dropped as `TickAhead`, the baseline
/// stays, and the genuine robot's next answer is accepted.
#[test]
fn issue_13_a_forged_future_tick_does_not_lock_out_the_robot() {
    let peer = FakeRobot::start(Robot::Go1);
    let mut hal = open(Robot::Go1, &peer);
    let mut out = RobotState::default();
    for k in 0..5 {
        cycle(&mut hal, &command(k), &mut out).unwrap();
    }
    for forged in [out.tick as u32 + 1_000_000, u32::MAX] {
        let before = out;
        peer.set_answer(Answer::Forged(forged));
        let e = cycle(&mut hal, &command(9), &mut out).unwrap_err();
        assert!(matches!(e, UdpError::TickAhead { .. }), "{e}");
        assert_eq!(out, before, "a dropped datagram leaves the sample alone");
        peer.set_answer(Answer::Echo);
        cycle(&mut hal, &command(10), &mut out).unwrap();
        assert!(out.tick > before.tick && out.tick < before.tick + 1000);
    }
    assert_eq!(hal.ticks_ahead(), 2);
    assert_eq!(
        hal.counters().stale,
        0,
        "no genuine packet was taken as stale"
    );
}

/// A host that stalls for longer than the allowed lead still accepts the robot's next tick: the
/// test is against the host's clock, not a fixed jump per sample.
#[test]
fn a_host_stall_is_not_taken_for_a_forged_tick() {
    let peer = FakeRobot::start(Robot::Go1);
    let mut hal = open(Robot::Go1, &peer);
    let mut out = RobotState::default();
    cycle(&mut hal, &command(0), &mut out).unwrap();
    let before = out.tick;
    std::thread::sleep(Duration::from_millis(60));
    cycle(&mut hal, &command(1), &mut out).unwrap();
    assert!(out.tick >= before + 60, "{} after {before}", out.tick);
    assert_eq!(hal.ticks_ahead(), 0);
}

/// Issue 13: 50k datagrams/s from a second port used up the 32-datagram drain budget: 68 % / 20 %
/// of reads succeeded and the longest `read_state` took 4.5 ms. The flood (valid Go1 LowStates,
/// sent from another port of the robot's host; bounded to 1 s and 50,000 datagrams, it stops by
/// itself) now never reaches the connected socket.
///
/// The duration assert is a functional bound, not a performance figure: the 95th percentile of
/// the calls must stay within the HAL contract's 0.5 ms ([`hal::MAX_BLOCKING_NS`], five times
/// this backend's own claim). The unfixed drain of 32 queued datagrams made nearly every call
/// exceed it; the longest single call is printed but not asserted, because on a loaded 2-core
/// VM one call now and then is preempted for a few milliseconds (seen: 1.7–2.7 ms in about one
/// run in three, with the fix in place).
#[test]
fn issue_13_read_state_stays_bounded_under_a_50k_per_s_flood_from_another_port() {
    const FLOOD_PER_MS: usize = 50;
    const FLOOD_MS: usize = 1000;
    let peer = FakeRobot::start(Robot::Go1);
    let mut hal = open(Robot::Go1, &peer);
    let target = hal.local_addr().unwrap();
    let flooder = std::thread::spawn(move || {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut tx = [0u8; 807];
        let n = encode_low_state(Robot::Go1, &LowState::default(), &mut tx).unwrap();
        let start = std::time::Instant::now();
        let mut sent = 0usize;
        for ms in 0..FLOOD_MS {
            for _ in 0..FLOOD_PER_MS {
                let tick = (sent as u32).wrapping_mul(7919);
                tx[755..759].copy_from_slice(&tick.to_le_bytes());
                hal_unitree::crc::seal(&mut tx[..n]);
                if socket.send_to(&tx[..n], target).is_ok() {
                    sent += 1;
                }
            }
            // Paced to 50 per ms; catches up without sleeping when behind.
            let due = Duration::from_millis(ms as u64 + 1);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        (sent, start.elapsed())
    });
    let mut out = RobotState::default();
    let (mut reads, mut ok, mut longest) = (0u32, 0u32, Duration::ZERO);
    let mut durations = Vec::with_capacity(4096);
    while !flooder.is_finished() {
        std::thread::sleep(TICK_PACE);
        hal.write_command(&command(1)).unwrap();
        // Give the robot's answer time to arrive (wait_readable would also see nothing else).
        hal.wait_readable(Duration::from_millis(20)).unwrap();
        let t = std::time::Instant::now();
        let r = hal.read_state(&mut out);
        let took = t.elapsed();
        longest = longest.max(took);
        durations.push(took);
        reads += 1;
        ok += u32::from(r.is_ok());
    }
    let (sent, took) = flooder.join().unwrap();
    let rate = sent as f64 / took.as_secs_f64();
    let fraction = ok as f64 / reads as f64;
    durations.sort();
    let p95 = durations[(durations.len() * 95 / 100).min(durations.len().saturating_sub(1))];
    eprintln!(
        "flood: {sent} datagrams in {took:?} ({rate:.0}/s); reads {ok}/{reads} ok, p95 {p95:?}, longest {longest:?}"
    );
    assert!(sent >= 10_000, "the flood did not happen ({sent} sent)");
    assert!(reads >= 100, "too few reads to judge ({reads})");
    assert!(fraction >= 0.95, "only {ok} of {reads} reads succeeded");
    assert!(
        p95 <= Duration::from_nanos(hal::MAX_BLOCKING_NS),
        "95th percentile of read_state {p95:?} (longest {longest:?})"
    );
}

/// Issue 13, the watchdog on time: the safety layer judges the age of the last sample by the
/// HAL's clock, which the UDP backend did not tell, so a loop that read once and then only
/// wrote was judged on a count of calls. Its clock is the one its samples are stamped with on
/// receipt; 60 ms after the last sample (three times the allowed gap, one write, no missed read
/// to count) the watchdog trips.
#[test]
fn issue_13_udp_sample_clock_is_the_receive_clock_and_trips_the_watchdog_on_time() {
    let peer = FakeRobot::start(Robot::Go1);
    let mut hal = open(Robot::Go1, &peer);
    let mut out = RobotState::default();
    cycle(&mut hal, &command(0), &mut out).unwrap();
    let before = hal
        .sample_clock_ns()
        .expect("the UDP backend tells the time");
    assert!(before >= out.timestamp_ns);
    cycle(&mut hal, &command(1), &mut out).unwrap();
    let after = hal.sample_clock_ns().unwrap();
    assert!(
        before <= out.timestamp_ns && out.timestamp_ns <= after,
        "the sample was stamped on the clock read around it: {before} ≤ {} ≤ {after}",
        out.timestamp_ns
    );

    let standing = RobotCommand {
        motors: core::array::from_fn(|j| {
            MotorCommand::servo([0.0, 0.8, -1.5][j % 3], 0.0, 0.0, 20.0, 0.5)
        }),
    };
    // 20 ms allowed: twice the default, so a loaded machine does not trip it between the read
    // and the write that follows it.
    let config = SafetyConfig {
        max_sample_gap_ns: 20_000_000,
        ..SafetyConfig::go1()
    };
    let mut layer = SafetyLayer::new(hal, config).unwrap();
    layer.write_command(&standing).unwrap();
    assert!(
        layer
            .inner_mut()
            .wait_readable(Duration::from_secs(2))
            .unwrap()
    );
    layer.read_state(&mut out).unwrap();
    layer.write_command(&standing).unwrap();
    assert!(layer.faults().is_empty(), "{:?}", layer.faults());
    std::thread::sleep(Duration::from_millis(60));
    layer.write_command(&standing).unwrap();
    assert!(
        layer.faults().contains(Faults::WATCHDOG),
        "{:?}",
        layer.faults()
    );
}

#[test]
fn non_finite_command_is_not_sent() {
    let peer = FakeRobot::start(Robot::Go1);
    let mut hal = open(Robot::Go1, &peer);
    let mut c = command(0);
    c.motors[11].q = f32::NAN;
    assert_eq!(
        hal.write_command(&c).unwrap_err().kind(),
        ErrorKind::OutOfRange
    );
    assert_eq!(hal.sent(), 0);
    assert!(!hal.wait_readable(Duration::from_millis(50)).unwrap());
    assert_eq!(peer.stop(), 0);
}

#[test]
fn read_write_cycle_does_not_allocate() {
    let peer = FakeRobot::start(Robot::Go1);
    let mut hal = open(Robot::Go1, &peer);
    let mut out = RobotState::default();
    let cmd = command(3);
    cycle(&mut hal, &cmd, &mut out).unwrap(); // warm-up
    for _ in 0..20 {
        let (r, allocations) = count_allocations(|| hal.write_command(&cmd));
        r.unwrap();
        assert_eq!(allocations, 0, "write_command allocated");
        assert!(hal.wait_readable(Duration::from_secs(2)).unwrap());
        let (r, allocations) = count_allocations(|| hal.read_state(&mut out));
        r.unwrap();
        assert_eq!(allocations, 0, "read_state allocated");
        let (r, allocations) = count_allocations(|| hal.read_state(&mut out)); // the empty-queue path
        assert_eq!(r.unwrap_err().kind(), ErrorKind::Timeout);
        assert_eq!(allocations, 0, "read_state (no datagram) allocated");
    }
}

struct UdpHarness<'a>(&'a FakeRobot);

impl Harness<UnitreeUdp> for UdpHarness<'_> {
    fn provide_sample(&mut self, hal: &mut UnitreeUdp) {
        // The robot answers each command: send one, wait for its LowState.
        std::thread::sleep(TICK_PACE);
        hal.write_command(&RobotCommand::damping(1.0)).unwrap();
        assert!(hal.wait_readable(Duration::from_secs(2)).unwrap());
    }
    fn last_delivered_command(&mut self, _hal: &mut UnitreeUdp) -> Option<RobotCommand> {
        // Wait until the peer has the latest datagram: its answer comes after recording.
        std::thread::sleep(Duration::from_millis(20));
        self.0.last_command()
    }
}

#[test]
fn udp_backend_passes_the_conformance_suite() {
    for robot in [Robot::Go1, Robot::A1] {
        let peer = FakeRobot::start(robot);
        let mut hal = open(robot, &peer);
        let report = conformance::run(&mut hal, &mut UdpHarness(&peer), 20).unwrap();
        assert_eq!(report.samples_checked, 20);
        assert!(report.delivery_checked && report.withholding_checked && report.clock_checked);
    }
}

#[test]
fn opening_an_address_in_use_is_a_clear_error() {
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let config = UdpConfig::new(Robot::Go1).with_local_addr(taken.local_addr().unwrap());
    let e = UnitreeUdp::open(config).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidConfig);
    assert!(e.to_string().contains("socket"));
}

#[test]
fn defaults_are_the_sdk_addresses() {
    let c = UdpConfig::new(Robot::Go1);
    assert_eq!(c.robot_addr, "192.168.123.10:8007".parse().unwrap());
    assert_eq!(c.local_addr.port(), 8090);
}
