//! Random and mutated inputs for every wire decoder of the project, checking that none panics
//! and that every accepted input survives decode → encode → decode unchanged.
//!
//! Decoders: Unitree LowCmd and LowState, Go1 and A1 layouts ([`hal_unitree::wire`]), the MIT
//! motor reply ([`hal_can::mit::decode_reply`], Ben Katz and AK80-9 ranges) and the robot plan
//! message's byte form ([`robot_plan::PlanMessage::read_bytes`], which also validates). Inputs: a
//! quarter purely random bytes of random length (for the plan, half of them of exactly its
//! length, so that they get past the length check); the rest a valid packet of random contents,
//! mutated by bit flips, truncation, extension or byte substitutions, and for the Unitree packets
//! re-sealed with a correct CRC half of the time, so that the mutated fields reach the field
//! decoders instead of stopping at the CRC check. A plan is ~26 kB of which most is unused
//! capacity, so its mutations also overwrite a field in use (a count, a time, a coordinate) with
//! an edge value (NaN, ±∞, 0, a count past its capacity, just past the magnitude bound) to reach
//! every check of `validate`.
//!
//! Round trip: the decoded value is encoded and decoded again. For the Unitree packets every
//! byte is a field, so the re-encoding must equal the accepted input byte for byte, and
//! encoding the second decode must give the same bytes again (every field, NaN included,
//! compares by its bits).
//! For MIT replies likewise: every bit of a 6- or 8-byte reply is a field, and
//! `hal_can::mit::encode_reply` rounds to the nearest count, so re-encoding the decoded reply
//! must give the accepted frame back byte for byte, on the same arbitration ID. A plan message
//! that validates must give its input back byte for byte through `to_bytes` (every byte of the
//! byte form is read into a field, unused slots and reserved bytes included), and sampling it at
//! a random time, what the WBC does next with it, must not panic either. A LowCmd whose
//! decoded
//! values lie outside what the host-side encoder sends — a non-finite set-point (the encoder
//! refuses it) or a Kp/Kd above [`hal_unitree::wire::KP_MAX`]/[`hal_unitree::wire::KD_MAX`]
//! (the encoder clamps to the range both signed and unsigned readings agree on) — cannot be
//! re-encoded to itself by design; it is counted as `outside_encoder_domain`, not as a failure.

use hal_can::MemFrame;
use hal_can::mit::{self, MotorRanges};
use hal_unitree::wire::{self, KD_MAX, KP_MAX, WireMotorCmd};
use hal_unitree::{LowCmd, LowState, MAX_LOW_CMD_LEN, MAX_LOW_STATE_LEN, Robot, crc};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot_plan::{MAX_INPUT_MAGNITUDE, MAX_PLAN_NODES, MAX_SWINGS_PER_LEG, PlanMessage};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// What a fuzz run found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FuzzReport {
    /// Inputs fed.
    pub cases: u64,
    /// Inputs a decoder accepted.
    pub accepted: u64,
    /// Decoder (or round-trip) calls that panicked.
    pub panics: u64,
    /// Accepted inputs whose second decode differed from the first.
    pub round_trip_failures: u64,
    /// Accepted LowCmds the encoder cannot reproduce by design (see the module docs).
    pub outside_encoder_domain: u64,
    /// Inputs fed per decoder, in [`DECODERS`] order.
    pub cases_by_decoder: [u64; N_DECODERS],
    /// Inputs accepted per decoder, in [`DECODERS`] order.
    pub accepted_by_decoder: [u64; N_DECODERS],
    /// Panics plus round-trip failures per decoder, in [`DECODERS`] order.
    pub failures_by_decoder: [u64; N_DECODERS],
}

/// Number of decoders fuzzed.
pub const N_DECODERS: usize = 7;

/// Names of the decoders, in the order of the per-decoder counts of [`FuzzReport`].
pub const DECODERS: [&str; N_DECODERS] = [
    "go1_low_cmd",
    "a1_low_cmd",
    "go1_low_state",
    "a1_low_state",
    "mit_reply_ben_katz",
    "mit_reply_ak80_9",
    "plan_message",
];

impl FuzzReport {
    /// No panic and no round-trip failure.
    pub fn passed(&self) -> bool {
        self.panics == 0 && self.round_trip_failures == 0
    }
}

/// The decoders, one per case in turn.
#[derive(Clone, Copy, Debug)]
enum Target {
    LowCmd(Robot),
    LowState(Robot),
    MitReply(MotorRanges),
    Plan,
}

const TARGETS: [Target; N_DECODERS] = [
    Target::LowCmd(Robot::Go1),
    Target::LowCmd(Robot::A1),
    Target::LowState(Robot::Go1),
    Target::LowState(Robot::A1),
    Target::MitReply(MotorRanges::BEN_KATZ),
    Target::MitReply(MotorRanges::AK80_9),
    Target::Plan,
];

/// Longest input for the wire packets (the largest, a Go1 LowState, plus room to extend it).
const MAX_PACKET_INPUT: usize = MAX_LOW_STATE_LEN + 64;

/// The plan message's buffers, allocated once per run (the message is ~26 kB): the message
/// valid inputs are written from and decoded into, and the re-encoding of an accepted one.
struct PlanScratch {
    message: Box<PlanMessage>,
    bytes: Vec<u8>,
}

/// Outcome of one input.
enum Outcome {
    Rejected,
    RoundTrip(bool),
    OutsideDomain,
}

/// Feeds `cases` inputs, drawn from `seed`, to the decoders in turn.
pub fn run(cases: u64, seed: u64) -> FuzzReport {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut report = FuzzReport::default();
    let mut buf = vec![0u8; PlanMessage::BYTE_LEN + 64];
    let mut plan = PlanScratch {
        message: Box::new(PlanMessage::EMPTY),
        bytes: vec![0u8; PlanMessage::BYTE_LEN],
    };
    // The default hook would print every caught panic; a count is what this run reports.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for k in 0..cases {
        let t = (k % TARGETS.len() as u64) as usize;
        let target = TARGETS[t];
        let cap = match target {
            Target::Plan => buf.len(),
            _ => MAX_PACKET_INPUT,
        };
        let len = input(&mut rng, target, &mut buf[..cap], &mut plan);
        let bytes = &buf[..len];
        let id = rng.random_range(0..0x800u16);
        let t_sample = rng.random_range(-1.0..1.0);
        report.cases_by_decoder[t] += 1;
        match catch_unwind(AssertUnwindSafe(|| {
            check(target, bytes, id, t_sample, &mut plan)
        })) {
            Ok(Outcome::Rejected) => {}
            Ok(Outcome::RoundTrip(same)) => {
                report.accepted += 1;
                report.accepted_by_decoder[t] += 1;
                report.round_trip_failures += u64::from(!same);
                report.failures_by_decoder[t] += u64::from(!same);
            }
            Ok(Outcome::OutsideDomain) => {
                report.accepted += 1;
                report.accepted_by_decoder[t] += 1;
                report.outside_encoder_domain += 1;
            }
            Err(_) => {
                report.panics += 1;
                report.failures_by_decoder[t] += 1;
            }
        }
        report.cases += 1;
    }
    std::panic::set_hook(hook);
    report
}

/// Writes one input for `target` into `buf`, returns its length.
fn input(rng: &mut ChaCha8Rng, target: Target, buf: &mut [u8], plan: &mut PlanScratch) -> usize {
    let is_plan = matches!(target, Target::Plan);
    if rng.random_ratio(1, 4) {
        let len = if is_plan && rng.random_ratio(1, 2) {
            PlanMessage::BYTE_LEN
        } else {
            rng.random_range(0..buf.len())
        };
        rng.fill_bytes(&mut buf[..len]);
        return len;
    }
    let mut len = match target {
        Target::Plan => {
            valid_plan(rng, &mut plan.message);
            let edited = rng.random_ratio(1, 2);
            if edited {
                edit_plan_field(rng, &mut plan.message);
            }
            let written = plan.message.to_bytes(&mut buf[..PlanMessage::BYTE_LEN]);
            let len = if written.is_ok() {
                PlanMessage::BYTE_LEN
            } else {
                0
            };
            // Half the plans get one field in use edited and nothing more, so that each check
            // of `validate` is met alone; the other half the byte mutations below.
            if edited {
                return len;
            }
            len
        }
        _ => valid_packet(rng, target, buf),
    };
    match rng.random_range(0..4) {
        0 => {
            for _ in 0..rng.random_range(1..=8) {
                let bit = rng.random_range(0..len * 8);
                buf[bit / 8] ^= 1 << (bit % 8);
            }
        }
        1 => len = rng.random_range(0..len),
        2 => {
            let extra = rng.random_range(1..=(buf.len() - len).min(64));
            rng.fill_bytes(&mut buf[len..len + extra]);
            len += extra;
        }
        _ => {
            for _ in 0..rng.random_range(1..=16) {
                let at = rng.random_range(0..len);
                buf[at] = [0x00, 0xFF, 0x7F, 0x80, rng.random()][rng.random_range(0..5)];
            }
        }
    }
    let unitree = matches!(target, Target::LowCmd(_) | Target::LowState(_));
    if unitree && len >= 8 && rng.random_ratio(1, 2) {
        crc::seal(&mut buf[..len]);
    }
    len
}

fn random_f32(rng: &mut ChaCha8Rng) -> f32 {
    match rng.random_range(0..8) {
        0 => f32::from_bits(rng.random()),
        1 => [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0][rng.random_range(0..4)],
        _ => rng.random_range(-50.0..50.0),
    }
}

/// A plan that validates, of random contents, into `message`. Node slots beyond the count are
/// zero or hold random bits in their time, configuration and flags (a receiver must not read
/// them); reserved bytes are random (nobody checks them, the byte form keeps them).
fn valid_plan(rng: &mut ChaCha8Rng, message: &mut PlanMessage) {
    let m = message;
    *m = PlanMessage::EMPTY;
    let coordinate = |rng: &mut ChaCha8Rng| rng.random_range(-20.0..20.0);
    m.sequence = rng.random();
    m.t_state_s = rng.random_range(-1e3..1e6);
    m.foot_radius_m = rng.random_range(0.0..0.05);
    let n = rng.random_range(1..=MAX_PLAN_NODES);
    m.node_count = n as u32;
    let mut t = m.t_state_s;
    for (k, node) in m.nodes.iter_mut().enumerate() {
        if k >= n {
            if rng.random_ratio(1, 2) {
                node.t_s = f64::from_bits(rng.random());
                node.q
                    .iter_mut()
                    .for_each(|x| *x = f64::from_bits(rng.random()));
                node.contact = rng.random();
            }
            continue;
        }
        t += rng.random_range(1e-3..0.3);
        node.t_s = t;
        for x in node
            .q
            .iter_mut()
            .chain(node.v.iter_mut())
            .chain(node.vdot.iter_mut())
        {
            *x = coordinate(rng);
        }
        let quaternion: [f64; 4] = core::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let norm = quaternion.iter().map(|x| x * x).sum::<f64>().sqrt();
        let unit = if norm > 1e-3 {
            quaternion.map(|c| c / norm)
        } else {
            [0.0, 0.0, 0.0, 1.0]
        };
        node.q[3..7].copy_from_slice(&unit);
        for f in node.f_grf_n.iter_mut().chain(node.p_foot_m.iter_mut()) {
            *f = [0; 3].map(|_| rng.random_range(-500.0..500.0));
        }
        node.contact = [0; 4].map(|_| rng.random_range(0..=1));
        node.reserved = rng.random();
    }
    for (leg, swings) in m.swings.iter_mut().enumerate() {
        let count = rng.random_range(0..=MAX_SWINGS_PER_LEG);
        m.swing_count[leg] = count as u32;
        let mut end = m.t_state_s + rng.random_range(-1.0..1.0);
        for sw in swings.iter_mut().take(count) {
            let c = &mut sw.curve;
            c.t_liftoff_s = end + rng.random_range(0.0..0.3);
            c.t_touchdown_s = c.t_liftoff_s + rng.random_range(0.05..0.5);
            end = c.t_touchdown_s;
            c.p_liftoff_m = [0; 3].map(|_| coordinate(rng));
            c.p_touchdown_m = [0; 3].map(|_| coordinate(rng));
            c.z_apex_m = coordinate(rng);
            c.xy_hold = rng.random_range(0.0..0.45);
            sw.p_proj_m = [0; 3].map(|_| coordinate(rng));
            sw.region = rng.random();
            sw.reserved = rng.random();
        }
    }
    debug_assert_eq!(m.validate(), Ok(()));
}

/// Overwrites one field of `m` that a receiver reads (a count, or a number of a node or swing in
/// use) with an edge value; the byte form is written afterwards, so no layout is repeated here.
fn edit_plan_field(rng: &mut ChaCha8Rng, m: &mut PlanMessage) {
    let edge_f64 = |rng: &mut ChaCha8Rng| -> f64 {
        match rng.random_range(0..9) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => -0.0,
            5 => MAX_INPUT_MAGNITUDE * (1.0 + f64::EPSILON),
            6 => -MAX_INPUT_MAGNITUDE,
            7 => f64::MIN_POSITIVE / 2.0,
            _ => f64::from_bits(rng.random()),
        }
    };
    let edge_count = |rng: &mut ChaCha8Rng| -> u32 {
        let capacities = [MAX_PLAN_NODES as u32, MAX_SWINGS_PER_LEG as u32];
        let c = capacities[rng.random_range(0..2)];
        [0, 1, c - 1, c, c + 1, u32::MAX, rng.random()][rng.random_range(0..7)]
    };
    let nodes = m.nodes().len().max(1);
    match rng.random_range(0..6) {
        0 => m.version = edge_count(rng),
        1 => m.node_count = edge_count(rng),
        2 => m.swing_count[rng.random_range(0..4)] = edge_count(rng),
        3 => {
            let x = edge_f64(rng);
            match rng.random_range(0..2) {
                0 => m.t_state_s = x,
                _ => m.foot_radius_m = x,
            }
        }
        4 => {
            let node = &mut m.nodes[rng.random_range(0..nodes)];
            let x = edge_f64(rng);
            match rng.random_range(0..7) {
                0 => node.t_s = x,
                1 => node.q[rng.random_range(0..node.q.len())] = x,
                2 => node.v[rng.random_range(0..node.v.len())] = x,
                3 => node.vdot[rng.random_range(0..node.vdot.len())] = x,
                4 => node.f_grf_n[rng.random_range(0..4)][rng.random_range(0..3)] = x,
                5 => node.p_foot_m[rng.random_range(0..4)][rng.random_range(0..3)] = x,
                _ => node.contact[rng.random_range(0..4)] = rng.random(),
            }
        }
        _ => {
            let leg = rng.random_range(0..4);
            let count = m.swings(leg).len();
            if count == 0 {
                return;
            }
            let sw = &mut m.swings[leg][rng.random_range(0..count)];
            let x = edge_f64(rng);
            let c = &mut sw.curve;
            match rng.random_range(0..7) {
                0 => c.t_liftoff_s = x,
                1 => c.t_touchdown_s = x,
                2 => c.p_liftoff_m[rng.random_range(0..3)] = x,
                3 => c.p_touchdown_m[rng.random_range(0..3)] = x,
                4 => c.z_apex_m = x,
                5 => c.xy_hold = x,
                _ => sw.p_proj_m[rng.random_range(0..3)] = x,
            }
        }
    }
}

/// A valid packet of random contents for `target`.
fn valid_packet(rng: &mut ChaCha8Rng, target: Target, buf: &mut [u8]) -> usize {
    match target {
        Target::LowCmd(robot) => {
            let mut cmd = LowCmd::default();
            for m in cmd.motor_cmd.iter_mut() {
                *m = WireMotorCmd {
                    mode: rng.random(),
                    q: rng.random_range(-3.0..3.0),
                    dq: rng.random_range(-30.0..30.0),
                    tau: rng.random_range(-40.0..40.0),
                    kp: rng.random_range(0.0..300.0),
                    kd: rng.random_range(0.0..20.0),
                    reserve: [rng.random(), rng.random(), rng.random()],
                };
            }
            rng.fill_bytes(&mut cmd.wireless_remote);
            cmd.sn = [rng.random(), rng.random()];
            wire::encode_low_cmd(robot, &cmd, buf).unwrap_or(0)
        }
        Target::LowState(robot) => {
            let mut s = LowState::default();
            s.imu.quaternion = [0; 4].map(|_| random_f32(rng));
            s.imu.rpy = [0; 3].map(|_| random_f32(rng));
            s.imu.temperature = rng.random();
            for m in s.motor_state.iter_mut() {
                m.mode = rng.random();
                m.q = random_f32(rng);
                m.dq = random_f32(rng);
                m.ddq = f32::from(rng.random::<i16>());
                m.tau_est = f32::from(rng.random::<i16>()) / 256.0;
                m.q_raw = random_f32(rng);
                m.temperature = rng.random();
            }
            s.bms.soc = rng.random();
            s.bms.current_ma = rng.random();
            s.tick = rng.random();
            s.foot_force = [rng.random(), rng.random(), rng.random(), rng.random()];
            wire::encode_low_state(robot, &s, buf).unwrap_or(0)
        }
        Target::MitReply(ranges) => {
            let temperature_error = rng.random_ratio(1, 2).then(|| (rng.random(), rng.random()));
            let frame: Result<MemFrame, _> = mit::encode_reply(
                0,
                rng.random(),
                &ranges,
                rng.random_range(ranges.p_min..ranges.p_max),
                rng.random_range(ranges.v_min..ranges.v_max),
                rng.random_range(ranges.t_min..ranges.t_max),
                temperature_error,
            );
            let Ok(frame) = frame else { return 0 };
            let data = embedded_can::Frame::data(&frame);
            buf[..data.len()].copy_from_slice(data);
            data.len()
        }
        // Written by `valid_plan`, which needs the message scratch.
        Target::Plan => 0,
    }
}

/// Decodes `bytes` with `target`'s decoder and, when accepted, checks the round trip. `id` is
/// the arbitration ID of the MIT frame (its data are `bytes`, up to 8 of them); `t_sample` in
/// [−1, 1) picks where an accepted plan is sampled, from before its first node to after its last.
fn check(target: Target, bytes: &[u8], id: u16, t_sample: f64, plan: &mut PlanScratch) -> Outcome {
    match target {
        Target::Plan => {
            if plan.message.read_bytes(bytes).is_err() {
                return Outcome::Rejected;
            }
            let nodes = plan.message.nodes();
            let (t0, t1) = (nodes[0].t_s, nodes[nodes.len() - 1].t_s);
            let t = 0.5 * (t0 + t1) + t_sample * (t1 - t0 + 1.0);
            std::hint::black_box(plan.message.sample(t));
            let same = plan.message.to_bytes(&mut plan.bytes).is_ok() && plan.bytes == bytes;
            Outcome::RoundTrip(same)
        }
        Target::LowCmd(robot) => {
            let mut cmd = LowCmd::default();
            if wire::decode_low_cmd(robot, bytes, &mut cmd).is_err() {
                return Outcome::Rejected;
            }
            let encodable = cmd
                .motor_cmd
                .iter()
                .all(|m| m.q.is_finite() && m.dq.is_finite() && m.kp <= KP_MAX && m.kd <= KD_MAX);
            if !encodable {
                return Outcome::OutsideDomain;
            }
            let (mut first, mut second) = ([0u8; MAX_LOW_CMD_LEN], [0u8; MAX_LOW_CMD_LEN]);
            let Ok(n) = wire::encode_low_cmd(robot, &cmd, &mut first) else {
                return Outcome::RoundTrip(false);
            };
            let mut again = LowCmd::default();
            let same = wire::decode_low_cmd(robot, &first[..n], &mut again).is_ok()
                && wire::encode_low_cmd(robot, &again, &mut second) == Ok(n)
                && first == second
                && first[..n] == *bytes;
            Outcome::RoundTrip(same)
        }
        Target::LowState(robot) => {
            let mut s = LowState::default();
            if wire::decode_low_state(robot, bytes, &mut s).is_err() {
                return Outcome::Rejected;
            }
            let (mut first, mut second) = ([0u8; MAX_LOW_STATE_LEN], [0u8; MAX_LOW_STATE_LEN]);
            let Ok(n) = wire::encode_low_state(robot, &s, &mut first) else {
                return Outcome::RoundTrip(false);
            };
            let mut again = LowState::default();
            let same = wire::decode_low_state(robot, &first[..n], &mut again).is_ok()
                && wire::encode_low_state(robot, &again, &mut second) == Ok(n)
                && first == second
                && first[..n] == *bytes;
            Outcome::RoundTrip(same)
        }
        Target::MitReply(ranges) => {
            let Some(frame) = embedded_can::StandardId::new(id).and_then(|sid| {
                <MemFrame as embedded_can::Frame>::new(sid, &bytes[..bytes.len().min(8)])
            }) else {
                return Outcome::Rejected;
            };
            let Ok(reply) = mit::decode_reply(&frame, &ranges) else {
                return Outcome::Rejected;
            };
            let te = reply.temperature_c.zip(reply.error);
            let again: Result<MemFrame, _> = mit::encode_reply(
                id,
                reply.id,
                &ranges,
                reply.position,
                reply.velocity,
                reply.torque,
                te,
            );
            let Ok(again) = again else {
                return Outcome::RoundTrip(false);
            };
            let same = embedded_can::Frame::id(&again) == embedded_can::Frame::id(&frame)
                && embedded_can::Frame::data(&again) == embedded_can::Frame::data(&frame)
                && mit::decode_reply(&again, &ranges) == Ok(reply);
            Outcome::RoundTrip(same)
        }
    }
}
