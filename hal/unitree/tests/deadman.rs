//! Issue 13, the dead-man on a real backend: a loop that stalls cannot damp itself and the robot
//! holds the last LowCmd it received, so the dead-man sends damping through the UDP backend's
//! own send-only handle (`UnitreeUdp::command_sink`). A fake robot on 127.0.0.1 records every
//! datagram and when it arrived.

use hal::deadman::{DeadMan, DeadManConfig, Heartbeat};
use hal::{Hal, MotorCommand, RobotCommand};
use hal_unitree::udp::{UdpConfig, UnitreeUdp};
use hal_unitree::{LowCmd, MAX_LOW_CMD_LEN, Robot, encode_low_cmd};
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The loop's period and the dead-man's resend interval.
const PERIOD: Duration = Duration::from_millis(2);
/// How late the loop may be before damping goes out: generous, because this VM is shared and a
/// loop merely late by scheduling must not trip it.
const MARGIN: Duration = Duration::from_millis(50);
/// Allowance for the scheduler of a shared machine on top of the dead-man's own latency (one
/// poll, a quarter period) when asserting when damping starts and stops.
const SLACK: Duration = Duration::from_millis(50);
const DAMPING_KD: f32 = 3.0;

/// A robot that only listens: every datagram it receives, with its arrival time.
struct Recorder {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Vec<(Instant, Vec<u8>)>>,
}

impl Recorder {
    fn start() -> Recorder {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket
            .set_read_timeout(Some(Duration::from_millis(2)))
            .unwrap();
        let addr = socket.local_addr().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let thread = std::thread::spawn(move || {
            let mut received = Vec::with_capacity(4096);
            let mut buf = [0u8; 2048];
            while !stop2.load(Ordering::Relaxed) {
                if let Ok(n) = socket.recv(&mut buf) {
                    received.push((Instant::now(), buf[..n].to_vec()));
                }
            }
            received
        });
        Recorder { addr, stop, thread }
    }

    /// Lets the last datagrams in flight arrive, stops and returns what arrived.
    fn stop(self) -> Vec<(Instant, Vec<u8>)> {
        std::thread::sleep(Duration::from_millis(20));
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap()
    }
}

/// The bytes the UDP encoder writes for `command` (Go1 layout, the backend's default header).
fn datagram(command: &RobotCommand) -> Vec<u8> {
    let mut buf = [0u8; MAX_LOW_CMD_LEN];
    let n = encode_low_cmd(Robot::Go1, &LowCmd::from_robot_command(command), &mut buf).unwrap();
    buf[..n].to_vec()
}

/// A control loop on time for `duration`: one servo command and one beat per period. Returns
/// the instant just before its first and its last beat.
fn run_loop(
    udp: &mut UnitreeUdp,
    servo: &RobotCommand,
    heartbeat: &Heartbeat,
    duration: Duration,
) -> (Instant, Instant) {
    let start = Instant::now();
    let mut next = start;
    let (mut first, mut last) = (None, start);
    while start.elapsed() < duration {
        udp.write_command(servo).unwrap();
        last = Instant::now();
        first.get_or_insert(last);
        heartbeat.beat();
        next += PERIOD;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    (first.unwrap(), last)
}

#[test]
fn issue_13_udp_deadman_puts_damping_on_the_wire_while_the_loop_stalls() {
    let robot = Recorder::start();
    let config = UdpConfig::new(Robot::Go1)
        .with_robot_addr(robot.addr)
        .with_local_addr("127.0.0.1:0".parse().unwrap());
    let mut udp = UnitreeUdp::open(config).unwrap();
    let deadman_config = DeadManConfig {
        period_ns: PERIOD.as_nanos() as u64,
        margin_ns: MARGIN.as_nanos() as u64,
        damping_kd: DAMPING_KD,
    };
    let (deadman, heartbeat) = DeadMan::spawn(udp.command_sink().unwrap(), deadman_config).unwrap();
    let servo = RobotCommand {
        motors: [MotorCommand::servo(0.1, 0.0, 0.0, 20.0, 0.5); 12],
    };

    let (_, last_beat) = run_loop(&mut udp, &servo, &heartbeat, Duration::from_millis(200));
    assert_eq!(deadman.damping_sent(), 0, "a loop on time is left alone");
    // The loop stalls for 1 s (a solver that does not return).
    std::thread::sleep(Duration::from_secs(1));
    assert!(heartbeat.stalled());
    let (resumed, _) = run_loop(&mut udp, &servo, &heartbeat, Duration::from_millis(300));
    assert!(!heartbeat.stalled());
    let sent = deadman.damping_sent();
    let sink = deadman.stop().unwrap();
    let received = robot.stop();

    let (damping_bytes, servo_bytes) = (
        datagram(&RobotCommand::damping(DAMPING_KD)),
        datagram(&servo),
    );
    assert!(
        received
            .iter()
            .all(|(_, d)| *d == damping_bytes || *d == servo_bytes),
        "only the loop's commands and the encoder's damping reach the robot"
    );
    let damping: Vec<Instant> = received
        .iter()
        .filter(|(_, d)| *d == damping_bytes)
        .map(|(t, _)| *t)
        .collect();
    let deadline = last_beat + PERIOD + MARGIN;
    let first = *damping.first().expect("damping reached the robot");
    assert!(first >= deadline, "damping before the loop's deadline");
    assert!(
        first <= deadline + SLACK,
        "first damping {:?} after the deadline",
        first - deadline
    );
    // One per period during the ~950 ms past the deadline (~475); a loaded machine sends
    // fewer, never a handful.
    assert!(
        damping.len() >= 20,
        "only {} damping datagrams",
        damping.len()
    );
    let last = *damping.last().unwrap();
    assert!(
        last <= resumed + SLACK,
        "damping went on {:?} after the loop beat again",
        last.saturating_duration_since(resumed)
    );
    assert!(
        received.iter().any(|(t, d)| *t > last && *d == servo_bytes),
        "the loop's own commands follow"
    );
    assert_eq!(damping.len() as u64, sent, "every damping datagram arrived");
    assert_eq!(sink.sent(), sent);
}
