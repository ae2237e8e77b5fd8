//! Random and mutated inputs for every wire decoder of the project, checking that none panics
//! and that every accepted input survives decode → encode → decode unchanged.
//!
//! Decoders: Unitree LowCmd and LowState, Go1 and A1 layouts ([`hal_unitree::wire`]), and the
//! MIT motor reply ([`hal_can::mit::decode_reply`], Ben Katz and AK80-9 ranges). Inputs: a quarter
//! purely random bytes of random length; the rest a valid packet of random contents, mutated by
//! bit flips, truncation, extension or byte substitutions, and for the Unitree packets re-sealed
//! with a correct CRC half of the time, so that the mutated fields reach the field decoders
//! instead of stopping at the CRC check.
//!
//! Round trip: the decoded value is encoded and decoded again. For the Unitree packets every
//! byte is a field, so the re-encoding must equal the accepted input byte for byte, and
//! encoding the second decode must give the same bytes again (every field, NaN included,
//! compares by its bits).
//! For MIT replies likewise: every bit of a 6- or 8-byte reply is a field, and
//! `hal_can::mit::encode_reply` rounds to the nearest count, so re-encoding the decoded reply
//! must give the accepted frame back byte for byte, on the same arbitration ID. A LowCmd whose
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
    /// Panics plus round-trip failures per decoder, in [`DECODERS`] order.
    pub failures_by_decoder: [u64; 6],
}

/// Names of the decoders, in the order of [`FuzzReport::failures_by_decoder`].
pub const DECODERS: [&str; 6] = [
    "go1_low_cmd",
    "a1_low_cmd",
    "go1_low_state",
    "a1_low_state",
    "mit_reply_ben_katz",
    "mit_reply_ak80_9",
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
}

const TARGETS: [Target; 6] = [
    Target::LowCmd(Robot::Go1),
    Target::LowCmd(Robot::A1),
    Target::LowState(Robot::Go1),
    Target::LowState(Robot::A1),
    Target::MitReply(MotorRanges::BEN_KATZ),
    Target::MitReply(MotorRanges::AK80_9),
];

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
    let mut buf = vec![0u8; MAX_LOW_STATE_LEN + 64];
    // The default hook would print every caught panic; a count is what this run reports.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for k in 0..cases {
        let t = (k % TARGETS.len() as u64) as usize;
        let target = TARGETS[t];
        let len = input(&mut rng, target, &mut buf);
        let bytes = &buf[..len];
        let id = rng.random_range(0..0x800u16);
        match catch_unwind(AssertUnwindSafe(|| check(target, bytes, id))) {
            Ok(Outcome::Rejected) => {}
            Ok(Outcome::RoundTrip(same)) => {
                report.accepted += 1;
                report.round_trip_failures += u64::from(!same);
                report.failures_by_decoder[t] += u64::from(!same);
            }
            Ok(Outcome::OutsideDomain) => {
                report.accepted += 1;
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
fn input(rng: &mut ChaCha8Rng, target: Target, buf: &mut [u8]) -> usize {
    if rng.random_ratio(1, 4) {
        let len = rng.random_range(0..buf.len());
        rng.fill_bytes(&mut buf[..len]);
        return len;
    }
    let mut len = valid_packet(rng, target, buf);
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
    let unitree = !matches!(target, Target::MitReply(_));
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
    }
}

/// Decodes `bytes` with `target`'s decoder and, when accepted, checks the round trip. `id` is
/// the arbitration ID of the MIT frame (its data are `bytes`, up to 8 of them).
fn check(target: Target, bytes: &[u8], id: u16) -> Outcome {
    match target {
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
