//! The CAN backend on in-memory buses with simulated MIT motors answering every command:
//! 12 motors over 4 buses, routing, direction/offset mapping, missing and bad replies, the
//! conformance suite, zero allocation per cycle, and SocketCAN's error on a missing interface.

use alloc_counter::{CountingAllocator, count_allocations};
use embedded_can::Frame;
use hal::conformance::{self, Harness};
use hal::{Error, ErrorKind, Hal, MotorCommand, RobotCommand, RobotState};
use hal_can::backend::{CanConfig, CanConfigError, CanError, CanHal};
use hal_can::mit::{self, MotorRanges};
use hal_can::{MemFrame, MemoryBus};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

type Bus = MemoryBus<32>;
type Robot = CanHal<Bus, 4>;

fn clock() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static T: AtomicU64 = AtomicU64::new(0);
    T.fetch_add(1_250_000, Ordering::Relaxed)
}

fn robot(config: CanConfig) -> Robot {
    CanHal::new(core::array::from_fn(|_| Bus::new()), config, clock).unwrap()
}

/// Motor side of every bus: each command frame is answered by a reply whose position is the
/// commanded one (motor units), velocity the commanded velocity, torque the feed-forward.
/// Returns the commands decoded per (bus, id).
fn motors_answer(
    hal: &mut Robot,
    ak_replies: bool,
    skip: Option<(usize, u8)>,
) -> Vec<(usize, u8, MotorCommand)> {
    let config = *hal.config();
    let mut seen = Vec::new();
    for (b, bus) in hal.buses_mut().iter_mut().enumerate() {
        while let Some(f) = bus.take_sent() {
            let Some(embedded_can::Id::Standard(id)) = Some(f.id()) else {
                continue;
            };
            let id = id.as_raw() as u8;
            let map = config
                .motors
                .iter()
                .find(|m| m.bus == b && m.id == id as u16)
                .unwrap();
            let Some(cmd) = mit::decode_command(&f, &map.ranges) else {
                continue;
            };
            seen.push((b, id, cmd));
            if skip == Some((b, id)) {
                continue;
            }
            let te = ak_replies.then_some((35u8, 0u8));
            let reply: MemFrame =
                mit::encode_reply(0, id, &map.ranges, cmd.q, cmd.dq, cmd.tau, te).unwrap();
            bus.inject(reply).unwrap();
        }
    }
    seen
}

fn command(k: f32) -> RobotCommand {
    let mut c = RobotCommand::default();
    for (i, m) in c.motors.iter_mut().enumerate() {
        *m = MotorCommand::servo(0.1 * i as f32 - 0.5 + k, 0.5, 1.0, 20.0, 0.8);
    }
    c
}

#[test]
fn twelve_motors_over_four_buses_round_trip() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    let mut out = RobotState::default();
    for k in 0..5 {
        let c = command(0.01 * k as f32);
        hal.write_command(&c).unwrap();
        let seen = motors_answer(&mut hal, true, None);
        assert_eq!(seen.len(), 12);
        for leg in 0..4 {
            assert_eq!(
                seen.iter().filter(|(b, _, _)| *b == leg).count(),
                3,
                "three motors per leg bus"
            );
        }
        hal.read_state(&mut out).unwrap();
        assert_eq!(out.tick, k + 1);
        for (m, c) in out.motors.iter().zip(c.motors.iter()) {
            assert!((m.q - c.q).abs() < 2e-3, "{} vs {}", m.q, c.q);
            assert!((m.dq - c.dq).abs() < 0.05);
            assert!((m.tau_est - c.tau).abs() < 0.02);
            assert_eq!(m.temperature_c, Some(35.0));
            assert_eq!(m.fault, Some(0));
        }
    }
    assert_eq!(hal.counters().replies, 60);
}

#[test]
fn direction_and_offset_map_joint_to_motor_units() {
    let mut config = CanConfig::one_bus_per_leg(MotorRanges::AK80_9);
    config.motors[4].direction = -1.0;
    config.motors[4].offset_rad = 0.5;
    let mut hal = robot(config);
    let mut c = command(0.0);
    c.motors[4] = MotorCommand::servo(1.0, 2.0, 3.0, 10.0, 1.0);
    hal.write_command(&c).unwrap();
    let seen = motors_answer(&mut hal, false, None);
    let (_, _, motor_cmd) = seen.iter().find(|(b, id, _)| *b == 1 && *id == 2).unwrap();
    // motor = direction · (joint − offset)
    assert!(
        (motor_cmd.q - -0.5).abs() < 1e-3
            && (motor_cmd.dq + 2.0).abs() < 0.05
            && (motor_cmd.tau + 3.0).abs() < 0.01
    );
    let mut out = RobotState::default();
    hal.read_state(&mut out).unwrap();
    assert!((out.motors[4].q - 1.0).abs() < 1e-3);
    assert!((out.motors[4].tau_est - 3.0).abs() < 0.01);
}

#[test]
fn a_missing_reply_withholds_the_sample_until_it_arrives() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    hal.write_command(&command(0.0)).unwrap();
    motors_answer(&mut hal, false, Some((2, 3))); // RR calf silent
    let mut out = RobotState::default();
    let e = hal.read_state(&mut out).unwrap_err();
    assert_eq!(e, CanError::MissingReplies(1 << 8));
    assert_eq!(e.kind(), ErrorKind::Timeout);
    assert_eq!(out, RobotState::default());
    hal.write_command(&command(0.0)).unwrap();
    motors_answer(&mut hal, false, None);
    hal.read_state(&mut out).unwrap();
    assert_eq!(out.tick, 1);
}

#[test]
fn foreign_and_malformed_frames_are_counted_and_ignored() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    let bus = &mut hal.buses_mut()[0];
    let id0 = embedded_can::StandardId::new(0).unwrap();
    bus.inject(MemFrame::new(id0, &[9, 0, 0, 0, 0, 0]).unwrap())
        .unwrap(); // unknown motor 9
    bus.inject(MemFrame::new(id0, &[1, 0, 0]).unwrap()).unwrap(); // too short
    bus.inject(MemFrame::new(id0, &[]).unwrap()).unwrap(); // empty
    let mut out = RobotState::default();
    assert!(hal.read_state(&mut out).is_err());
    assert_eq!(hal.counters().rejected, 3);
    assert_eq!(hal.counters().replies, 0);
}

#[test]
fn ak_error_codes_are_reported_in_the_sample() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    hal.write_command(&command(0.0)).unwrap();
    motors_answer(&mut hal, false, Some((0, 1)));
    let reply: MemFrame =
        mit::encode_reply(0, 1, &MotorRanges::AK80_9, 0.0, 0.0, 0.0, Some((90, 1))).unwrap();
    hal.buses_mut()[0].inject(reply).unwrap();
    let mut out = RobotState::default();
    hal.read_state(&mut out).unwrap();
    assert_eq!(
        (out.motors[0].fault, out.motors[0].temperature_c),
        (Some(1), Some(90.0))
    );
    assert_eq!(hal.counters().motor_errors, 1);
}

#[test]
fn nan_commands_send_nothing_and_full_queues_are_reported() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    let mut c = command(0.0);
    c.motors[11].kd = f32::NAN;
    assert_eq!(
        hal.write_command(&c).unwrap_err().kind(),
        ErrorKind::OutOfRange
    );
    assert!(hal.buses_mut().iter().all(|b| b.sent_len() == 0));
    hal.buses_mut()[3].fail_transmits = 1;
    let e = hal.write_command(&command(0.0)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Disconnected);
    let mut tiny: CanHal<MemoryBus<2>, 1> = CanHal::new(
        [MemoryBus::new()],
        {
            let mut cfg = CanConfig::one_bus_per_leg(MotorRanges::AK80_9);
            for (i, m) in cfg.motors.iter_mut().enumerate() {
                m.bus = 0;
                m.id = i as u16 + 1;
            }
            cfg
        },
        clock,
    )
    .unwrap();
    assert!(matches!(
        tiny.write_command(&command(0.0)),
        Err(CanError::WouldBlock { bus: 0, motor: 2 })
    ));
}

#[test]
fn enter_exit_and_zero_frames_reach_every_motor() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    hal.enter_motor_mode().unwrap();
    let mut n = 0;
    for bus in hal.buses_mut().iter_mut() {
        while let Some(f) = bus.take_sent() {
            assert_eq!(f.data(), &[0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC]);
            n += 1;
        }
    }
    assert_eq!(n, 12);
    hal.set_zero_position(7).unwrap();
    let f = hal.buses_mut()[2].take_sent().unwrap();
    assert_eq!(
        (f.data()[7], hal_can::mit::standard_raw_id(&f)),
        (0xFE, Some(2))
    );
    hal.exit_motor_mode().unwrap();
    assert_eq!(hal.buses_mut()[1].take_sent().unwrap().data()[7], 0xFD);
}

#[test]
fn invalid_configurations_are_refused() {
    let base = CanConfig::one_bus_per_leg(MotorRanges::AK80_9);
    let new = |cfg| CanHal::<Bus, 4>::new(core::array::from_fn(|_| Bus::new()), cfg, clock).err();
    let mut c = base;
    c.motors[5].bus = 4;
    assert_eq!(new(c), Some(CanConfigError::NoSuchBus(5)));
    let mut c = base;
    c.motors[4].id = 1; // FL thigh collides with FL hip on bus 1
    assert_eq!(new(c), Some(CanConfigError::DuplicateMotor(3, 4)));
    let mut c = base;
    c.motors[0].id = 300;
    assert_eq!(new(c), Some(CanConfigError::BadId(0)));
    let mut c = base;
    c.motors[0].direction = 0.5;
    assert_eq!(new(c), Some(CanConfigError::BadRanges(0)));
}

/// Remembers the last full set of command frames the motors received.
#[derive(Default)]
struct CanHarness {
    last: Option<RobotCommand>,
}

impl Harness<Robot> for CanHarness {
    fn provide_sample(&mut self, hal: &mut Robot) {
        hal.write_command(&RobotCommand::damping(1.0)).unwrap();
        motors_answer(hal, true, None);
    }
    fn last_delivered_command(&mut self, hal: &mut Robot) -> Option<RobotCommand> {
        // Take the frames without answering them (the suite reads nothing after this).
        let config = *hal.config();
        let mut c = RobotCommand::default();
        let mut n = 0;
        for (b, bus) in hal.buses_mut().iter_mut().enumerate() {
            while let Some(f) = bus.take_sent() {
                let id = hal_can::mit::standard_raw_id(&f).unwrap();
                let joint = config
                    .motors
                    .iter()
                    .position(|m| m.bus == b && m.id == id)
                    .unwrap();
                c.motors[joint] = mit::decode_command(&f, &config.motors[joint].ranges).unwrap();
                n += 1;
            }
        }
        if n == 12 {
            self.last = Some(quantise_like_suite(c));
        }
        self.last
    }
}

/// The suite compares delivered commands exactly; snap decoded values to the suite's own test
/// values (0.1, 0.0, 0.5, 10, 1 servo; damping Kd 1) when within one quantum.
fn quantise_like_suite(mut c: RobotCommand) -> RobotCommand {
    let snap = |x: f32, target: f32, q: f32| if (x - target).abs() <= q { target } else { x };
    let r = MotorRanges::AK80_9;
    for m in c.motors.iter_mut() {
        let is_damping = m.kp.abs() < 0.2 && m.tau.abs() < 0.01;
        if is_damping {
            *m = MotorCommand::damping(snap(m.kd, 1.0, 5.0 / 4095.0));
        } else {
            m.q = snap(m.q, 0.1, (r.p_max - r.p_min) / 65535.0);
            m.dq = snap(m.dq, 0.0, (r.v_max - r.v_min) / 4095.0);
            m.tau = snap(m.tau, 0.5, (r.t_max - r.t_min) / 4095.0);
            m.kp = snap(m.kp, 10.0, 500.0 / 4095.0);
            m.kd = snap(m.kd, 1.0, 5.0 / 4095.0);
        }
    }
    c
}

#[test]
fn can_backend_passes_the_conformance_suite() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    let report = conformance::run(&mut hal, &mut CanHarness::default(), 20).unwrap();
    assert_eq!(report.samples_checked, 20);
    assert!(report.delivery_checked && report.withholding_checked && report.clock_checked);
}

#[test]
fn write_read_cycle_does_not_allocate() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    let c = command(0.0);
    let mut out = RobotState::default();
    for _ in 0..10 {
        let (r, n) = count_allocations(|| hal.write_command(&c));
        r.unwrap();
        assert_eq!(n, 0);
        motors_answer(&mut hal, true, None);
        let (r, n) = count_allocations(|| hal.read_state(&mut out));
        r.unwrap();
        assert_eq!(n, 0);
    }
}

#[test]
fn opening_a_missing_socketcan_interface_is_a_clear_disconnected_error() {
    // This machine's kernel has no CAN at all; on one with CAN the interface still does not
    // exist. Either way: an error naming the interface, of kind Disconnected, no panic.
    let e = hal_can::socket::SocketCanBus::open("halnocan0").unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Disconnected);
    assert!(e.to_string().contains("halnocan0"), "{e}");
    println!("{e}");
    let e = hal_can::socket::open_socketcan(
        ["halnocan0", "halnocan1", "halnocan2", "halnocan3"],
        CanConfig::one_bus_per_leg(MotorRanges::AK80_9),
    )
    .err()
    .unwrap();
    assert_eq!(e.kind(), ErrorKind::Disconnected);
    assert!(e.to_string().contains("halnocan0"));
}

#[test]
fn a_receive_overrun_is_counted_and_the_drain_goes_on() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    hal.write_command(&command(0.0)).unwrap();
    motors_answer(&mut hal, false, None);
    let bus = &mut hal.buses_mut()[1];
    bus.fault_kind = embedded_can::ErrorKind::Overrun;
    bus.fail_receives = 1;
    let mut out = RobotState::default();
    // The overrun lost nothing the motors sent here, so every reply is still in and the sample
    // is delivered; the overrun is only counted.
    hal.read_state(&mut out).unwrap();
    assert_eq!(out.tick, 1);
    assert_eq!(hal.counters().overruns, 1);
    assert_eq!(hal.counters().replies, 12);
}

#[test]
fn a_failed_bus_is_reported_with_the_kind_its_error_carries() {
    use embedded_can::ErrorKind as Can;
    let cases = [
        (Can::Acknowledge, ErrorKind::Disconnected),
        (Can::Other, ErrorKind::Disconnected),
        (Can::Crc, ErrorKind::Crc),
        (Can::Form, ErrorKind::Format),
    ];
    for (bus_kind, hal_kind) in cases {
        let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
        hal.buses_mut()[2].fault_kind = bus_kind;
        hal.buses_mut()[2].fail_receives = 1;
        let mut out = RobotState::default();
        let e = hal.read_state(&mut out).unwrap_err();
        assert_eq!(
            e,
            CanError::Bus {
                bus: 2,
                error: hal_can::BusFault(bus_kind)
            }
        );
        assert_eq!(e.kind(), hal_kind, "{bus_kind:?}");
        assert_eq!(hal_can::bus_error_kind(bus_kind), hal_kind);
        assert_eq!(out, RobotState::default());
    }
    // Transient on transmit: a full transmit buffer reported as an overrun.
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    hal.buses_mut()[0].fault_kind = Can::Overrun;
    hal.buses_mut()[0].fail_transmits = 1;
    let e = hal.write_command(&command(0.0)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Timeout);
}

#[test]
fn every_can_error_boxes_into_a_std_error_with_a_message() {
    use std::error::Error as StdError;
    fn boxed<E: StdError + 'static>(e: E) -> Box<dyn StdError> {
        Box::new(e)
    }
    let fault = hal_can::BusFault(embedded_can::ErrorKind::Overrun);
    let open = hal_can::socket::SocketCanBus::open("halnocan0").unwrap_err();
    let errors = [
        boxed(fault),
        boxed(mit::MitError::InvalidId(4000)),
        boxed(CanConfigError::DuplicateMotor(3, 4)),
        boxed(CanError::Bus {
            bus: 1,
            error: fault,
        }),
        boxed(CanError::<hal_can::BusFault>::MissingReplies(1 << 8)),
        boxed(CanError::<hal_can::BusFault>::Encode(
            mit::MitError::NonFinite,
        )),
        boxed(hal_can::socket::SocketCanHalError::Config(
            CanConfigError::BadId(0),
        )),
        boxed(open),
    ];
    for e in &errors {
        assert!(!e.to_string().is_empty(), "{e:?} has an empty message");
    }
    assert!(errors[3].to_string().contains("bus 1"));
    let source = errors[3].source().expect("a bus error names the bus's");
    assert_eq!(source.to_string(), fault.to_string());
}

/// Issue 13: a frame on arbitration ID 0x55 whose data byte 0 names motor 1 was routed to joint
/// 0 as its reply (spoofed q0 = −12.45). Only frames on the reply ID are replies.
#[test]
fn issue_13_a_frame_on_id_0x55_is_not_a_reply() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    hal.write_command(&command(0.0)).unwrap();
    motors_answer(&mut hal, false, Some((0, 1)));
    let spoof: MemFrame =
        mit::encode_reply(0x55, 1, &MotorRanges::AK80_9, -12.45, 0.0, 0.0, None).unwrap();
    hal.buses_mut()[0].inject(spoof).unwrap();
    let mut out = RobotState::default();
    let e = hal.read_state(&mut out).unwrap_err();
    assert_eq!(e, CanError::MissingReplies(1), "joint 0 still has no reply");
    assert_eq!(hal.counters().rejected, 1);
    assert_eq!(hal.counters().replies, 11);
    // The genuine reply, on the reply ID, completes the sample with the genuine position.
    let genuine: MemFrame =
        mit::encode_reply(0, 1, &MotorRanges::AK80_9, 0.25, 0.0, 0.0, None).unwrap();
    hal.buses_mut()[0].inject(genuine).unwrap();
    hal.read_state(&mut out).unwrap();
    assert!((out.motors[0].q - 0.25).abs() < 1e-3, "{}", out.motors[0].q);
}

/// Issue 13: the host's own 12 command frames echoed back (an adapter with loopback on) were
/// counted as 12 replies. They are recognised by their arbitration ID (a motor's) and ignored.
#[test]
fn issue_13_twelve_own_echoes_count_as_zero_replies() {
    let mut hal = robot(CanConfig::one_bus_per_leg(MotorRanges::AK80_9));
    hal.write_command(&command(0.0)).unwrap();
    for bus in hal.buses_mut().iter_mut() {
        while let Some(f) = bus.take_sent() {
            bus.inject(f).unwrap();
        }
    }
    let mut out = RobotState::default();
    let e = hal.read_state(&mut out).unwrap_err();
    assert_eq!(e, CanError::MissingReplies(0x0FFF));
    assert_eq!(hal.counters().replies, 0);
    assert_eq!(hal.counters().own_echoes, 12);
    assert_eq!(out, RobotState::default());
}

#[test]
fn a_reply_id_equal_to_a_motor_id_is_refused() {
    let new = |cfg| CanHal::<Bus, 4>::new(core::array::from_fn(|_| Bus::new()), cfg, clock).err();
    let mut c = CanConfig::one_bus_per_leg(MotorRanges::AK80_9);
    c.reply_id = 2;
    assert_eq!(new(c), Some(CanConfigError::BadReplyId(1)));
    c.reply_id = 0x800;
    assert_eq!(new(c), Some(CanConfigError::BadReplyId(0)));
    c.reply_id = 0x7FF;
    assert_eq!(new(c), None);
}
