//! HAL benchmark: the per-tick costs the firmware pays at the motor interface — Unitree Go1
//! LowCmd encoding (with CRC), LowState validation and decoding, the MIT-mode CAN command for
//! 12 motors on an in-memory bus, the safety layer's shaping, and a full UDP round trip through a
//! fake robot thread on 127.0.0.1 (write LowCmd → robot answers LowState → read).
//!
//! The round trip includes two loopback datagrams and a thread wake-up, so it measures this
//! machine's scheduler more than the code; it is reported for scale.

use hal::mock::MockHal;
use hal::safety::{SafetyConfig, SafetyLayer};
use hal::{Hal, MotorCommand, RobotCommand, RobotState};
use hal_can::backend::{CanConfig, CanHal};
use hal_can::{MemoryBus, MotorRanges};
use hal_unitree::udp::{UdpConfig, UnitreeUdp};
use hal_unitree::{
    LowCmd, LowCmdReceiver, LowState, LowStateReceiver, Robot, encode_low_cmd, encode_low_state,
};
use std::hint::black_box;
use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tools::{LatencyStats, json_line};

const RUNS: usize = 20_000;
const ROUND_TRIPS: usize = 2_000;

fn command() -> RobotCommand {
    let mut c = RobotCommand::default();
    for (i, m) in c.motors.iter_mut().enumerate() {
        *m = MotorCommand::servo(0.05 * i as f32 - 0.3, 0.2, 1.5, 25.0, 0.9);
    }
    c
}

fn time_us(mut f: impl FnMut(usize)) -> LatencyStats {
    let mut samples = Vec::with_capacity(RUNS);
    for k in 0..RUNS {
        let t = Instant::now();
        f(k);
        samples.push(t.elapsed().as_secs_f64() * 1e6);
    }
    LatencyStats::from_samples_us(&mut samples)
}

fn main() {
    let cmd = command();

    // Go1 LowCmd: fill the motor slots and encode with CRC.
    let mut low_cmd = LowCmd::default();
    let mut tx = [0u8; 614];
    let encode = time_us(|_| {
        low_cmd.set_robot_command(black_box(&cmd));
        black_box(encode_low_cmd(Robot::Go1, &low_cmd, &mut tx).expect("finite command"));
    });

    // Go1 LowState: CRC check, decode, tick/finiteness checks, conversion.
    let mut packets = vec![[0u8; 807]; RUNS];
    for (k, p) in packets.iter_mut().enumerate() {
        let s = RobotState {
            tick: k as u64 + 1,
            ..RobotState::default()
        };
        encode_low_state(Robot::Go1, &LowState::from_robot_state(&s), p).expect("buffer fits");
    }
    let mut receiver = LowStateReceiver::new(Robot::Go1);
    let mut out = RobotState::default();
    let decode = time_us(|k| {
        receiver
            .accept(black_box(&packets[k]), k as u64, &mut out)
            .expect("valid packet");
    });

    // MIT-mode CAN: 12 command frames over 4 in-memory buses (frames drained outside the timing).
    let mut can: CanHal<MemoryBus<16>, 4> = CanHal::new(
        core::array::from_fn(|_| MemoryBus::new()),
        CanConfig::one_bus_per_leg(MotorRanges::AK80_9),
        || 0,
    )
    .expect("valid config");
    let mut can_samples = Vec::with_capacity(RUNS);
    for _ in 0..RUNS {
        let t = Instant::now();
        can.write_command(black_box(&cmd))
            .expect("queues have room");
        can_samples.push(t.elapsed().as_secs_f64() * 1e6);
        for bus in can.buses_mut().iter_mut() {
            while bus.take_sent().is_some() {}
        }
    }
    let can_stats = LatencyStats::from_samples_us(&mut can_samples);

    // Safety layer shaping on top of a mock (one fresh sample per tick).
    let mut safety = SafetyLayer::new(MockHal::<4, 1>::new(1_250_000), SafetyConfig::go1())
        .expect("valid config");
    let mut safety_samples = Vec::with_capacity(RUNS);
    let mut state = RobotState::default();
    for _ in 0..RUNS {
        safety
            .inner_mut()
            .push_state(RobotState::default())
            .expect("room");
        safety.read_state(&mut state).expect("sample");
        let t = Instant::now();
        black_box(safety.shape(black_box(&cmd)));
        safety_samples.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let shape = LatencyStats::from_samples_us(&mut safety_samples);

    // UDP round trip through a fake robot on loopback.
    let peer = UdpSocket::bind("127.0.0.1:0").expect("bind loopback");
    peer.set_read_timeout(Some(Duration::from_millis(5)))
        .expect("timeout");
    let peer_addr = peer.local_addr().expect("addr");
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let robot = std::thread::spawn(move || {
        let mut rx = LowCmdReceiver::new(Robot::Go1);
        let (mut buf, mut tx) = ([0u8; 1024], [0u8; 807]);
        let (mut packet, mut c) = (LowCmd::default(), RobotCommand::default());
        let mut tick = 0u64;
        while !stop2.load(Ordering::Relaxed) {
            let Ok((n, from)) = peer.recv_from(&mut buf) else {
                continue;
            };
            if rx.accept(&buf[..n], &mut packet, &mut c).is_ok() {
                tick += 1;
                let s = RobotState {
                    tick,
                    ..RobotState::default()
                };
                let len = encode_low_state(Robot::Go1, &LowState::from_robot_state(&s), &mut tx)
                    .expect("fits");
                let _ = peer.send_to(&tx[..len], from);
            }
        }
    });
    // The peer answers faster than a real robot's millisecond tick advances (one tick per
    // answer, round trips of tens of µs), so its tick runs ahead of the clock by design here.
    let config = UdpConfig::new(Robot::Go1)
        .with_robot_addr(peer_addr)
        .with_local_addr("127.0.0.1:0".parse().expect("addr"))
        .with_max_tick_lead_ns(u64::MAX);
    let mut udp = UnitreeUdp::open(config).expect("open loopback socket");
    let mut rt_samples = Vec::with_capacity(ROUND_TRIPS);
    let mut read_samples = Vec::with_capacity(ROUND_TRIPS);
    for _ in 0..ROUND_TRIPS {
        let t = Instant::now();
        udp.write_command(&cmd).expect("send");
        loop {
            let r = Instant::now();
            let got = udp.read_state(&mut out);
            if got.is_ok() {
                read_samples.push(r.elapsed().as_secs_f64() * 1e6);
                break;
            }
            std::hint::spin_loop();
        }
        rt_samples.push(t.elapsed().as_secs_f64() * 1e6);
    }
    stop.store(true, Ordering::Relaxed);
    robot.join().expect("robot thread");
    let rt = LatencyStats::from_samples_us(&mut rt_samples);
    let read = LatencyStats::from_samples_us(&mut read_samples);

    println!("hal: Go1 wire format, 12 motors (under load if other work runs on this machine)");
    println!("{}", encode.describe("Go1 LowCmd encode+CRC"));
    println!("{}", decode.describe("Go1 LowState check+decode"));
    println!("{}", can_stats.describe("MIT CAN 12 frames / 4 buses"));
    println!("{}", shape.describe("safety layer shape"));
    println!("{}", read.describe("UDP read_state (1 datagram)"));
    println!("{}", rt.describe("UDP round trip (loopback)"));
    println!(
        "{}",
        json_line(
            "bench_hal",
            &[
                ("go1_lowcmd_encode", format!("{{{}}}", encode.json_fields())),
                (
                    "go1_lowstate_decode",
                    format!("{{{}}}", decode.json_fields())
                ),
                (
                    "mit_can_write_12",
                    format!("{{{}}}", can_stats.json_fields())
                ),
                ("safety_shape", format!("{{{}}}", shape.json_fields())),
                ("udp_read_state", format!("{{{}}}", read.json_fields())),
                ("udp_round_trip", format!("{{{}}}", rt.json_fields())),
                ("udp_rejected", udp.counters().rejected().to_string()),
            ],
        )
    );
}
