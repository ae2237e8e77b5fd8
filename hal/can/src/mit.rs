//! The MIT-mode ("mini cheetah") motor protocol, generic over any embedded-can [`Frame`].
//!
//! Facts (Ben Katz's motor controller firmware `can.cpp`/`math_ops.cpp`, and TMotorCANControl for
//! the CubeMars AK series): classic CAN, 11-bit standard ID = motor ID, 1 Mbit/s.
//! - Command, 8 bytes, big-endian bit packing: p 16 bits | v 12 | Kp 12 | Kd 12 | τ 12, i.e.
//!   `p[15:8] p[7:0] v[11:4] v[3:0]·kp[11:8] kp[7:0] kd[11:4] kd[3:0]·t[11:8] t[7:0]`. The motor
//!   applies τ = Kp(p* − p) + Kd(v* − v) + τ_ff.
//! - Scaling: `x_int = (x − min)·(2^bits − 1)/(max − min)` truncated; back with the inverse. The
//!   firmware does not clamp, so out-of-range values would spill into the neighbouring field:
//!   this codec clamps first. Commands are truncated as the firmware does; replies, which only
//!   simulated motors and tests encode here, are rounded to the nearest count
//!   ([`float_to_uint_rounded`]), so that a decoded reply re-encodes to the same bytes.
//! - Reply, 6 bytes (Ben Katz): `id p[15:8] p[7:0] v[11:4] v[3:0]·t[11:8] t[7:0]`; 8 bytes (AK
//!   series) add temperature (°C, unscaled u8) and an error code.
//! - Special frames: `FF ×7` then `FC` enter motor mode, `FD` exit, `FE` set zero position.
//!
//! A command whose packed bytes happen to be `FF ×7, FC..FE` (every field at its maximum) would be
//! read by the motor as a special frame; the encoder lowers Kd by one count in that case.

use embedded_can::{Frame, Id, StandardId};
use hal::{MotorCommand, MotorMode};

/// Value ranges a motor's firmware uses to scale each field (all in joint/output units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorRanges {
    /// Position range, rad (position wraps at ±p_max on the motor).
    pub p_min: f32,
    /// Upper end of the position range, rad.
    pub p_max: f32,
    /// Velocity range, rad/s.
    pub v_min: f32,
    /// Upper end of the velocity range, rad/s.
    pub v_max: f32,
    /// Kp range, N·m/rad.
    pub kp_min: f32,
    /// Upper end of the Kp range.
    pub kp_max: f32,
    /// Kd range, N·m·s/rad.
    pub kd_min: f32,
    /// Upper end of the Kd range.
    pub kd_max: f32,
    /// Torque range, N·m.
    pub t_min: f32,
    /// Upper end of the torque range.
    pub t_max: f32,
}

const fn symmetric(p: f32, v: f32, t: f32) -> MotorRanges {
    MotorRanges {
        p_min: -p,
        p_max: p,
        v_min: -v,
        v_max: v,
        kp_min: 0.0,
        kp_max: 500.0,
        kd_min: 0.0,
        kd_max: 5.0,
        t_min: -t,
        t_max: t,
    }
}

impl MotorRanges {
    /// Ben Katz's firmware defaults: P ±12.5 rad, V ±45 rad/s, Kp 0..500, Kd 0..5, T ±18 N·m.
    pub const BEN_KATZ: MotorRanges = symmetric(12.5, 45.0, 18.0);
    /// CubeMars AK80-9: P ±12.5, V ±50, T ±18 (Kp 0..500, Kd 0..5 for every AK).
    pub const AK80_9: MotorRanges = symmetric(12.5, 50.0, 18.0);
    /// CubeMars AK10-9: V ±50, T ±65.
    pub const AK10_9: MotorRanges = symmetric(12.5, 50.0, 65.0);
    /// CubeMars AK60-6: V ±50, T ±15.
    pub const AK60_6: MotorRanges = symmetric(12.5, 50.0, 15.0);
    /// CubeMars AK70-10: V ±50, T ±25.
    pub const AK70_10: MotorRanges = symmetric(12.5, 50.0, 25.0);
    /// CubeMars AK80-6: V ±76, T ±12.
    pub const AK80_6: MotorRanges = symmetric(12.5, 76.0, 12.0);
    /// CubeMars AK80-64: V ±8, T ±144.
    pub const AK80_64: MotorRanges = symmetric(12.5, 8.0, 144.0);

    /// True when every range is finite and non-empty.
    pub fn is_valid(&self) -> bool {
        let pairs = [
            (self.p_min, self.p_max),
            (self.v_min, self.v_max),
            (self.kp_min, self.kp_max),
            (self.kd_min, self.kd_max),
            (self.t_min, self.t_max),
        ];
        pairs
            .iter()
            .all(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi)
    }
}

/// Prefix of every special frame.
pub const SPECIAL_PREFIX: [u8; 7] = [0xFF; 7];
/// Last byte of "enter motor mode".
pub const ENTER_MOTOR_MODE: u8 = 0xFC;
/// Last byte of "exit motor mode".
pub const EXIT_MOTOR_MODE: u8 = 0xFD;
/// Last byte of "set current position as zero" (the motor is silent for about a second after).
pub const SET_ZERO_POSITION: u8 = 0xFE;

/// Why a frame could not be built or parsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MitError {
    /// The motor ID does not fit an 11-bit standard ID.
    InvalidId(u16),
    /// A command value is NaN or infinite.
    NonFinite,
    /// A reply frame has a length other than 6 or 8, is extended or remote.
    Format,
    /// The frame type refused to build a frame with this ID and data.
    FrameConstruction,
}

impl hal::Error for MitError {
    fn kind(&self) -> hal::ErrorKind {
        match self {
            MitError::InvalidId(_) => hal::ErrorKind::InvalidConfig,
            MitError::NonFinite => hal::ErrorKind::OutOfRange,
            MitError::Format => hal::ErrorKind::Format,
            MitError::FrameConstruction => hal::ErrorKind::Other,
        }
    }
}

impl core::fmt::Display for MitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            MitError::InvalidId(id) => write!(f, "motor ID {id} is not an 11-bit standard ID"),
            MitError::NonFinite => f.write_str("command value is NaN or infinite"),
            MitError::Format => {
                f.write_str("reply frame is not a 6- or 8-byte standard data frame")
            }
            MitError::FrameConstruction => f.write_str("the frame type refused this ID and data"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for MitError {}

/// `(clamp(x) − min)·(2^bits − 1)/(max − min)`, truncated.
pub fn float_to_uint(x: f32, min: f32, max: f32, bits: u32) -> u16 {
    let levels = ((1u32 << bits) - 1) as f32;
    // Clamp the integer too: float rounding at x = max must not produce 2^bits.
    (((x.clamp(min, max) - min) * levels / (max - min)) as u32).min((1u32 << bits) - 1) as u16
}

/// `(clamp(x) − min)·(2^bits − 1)/(max − min)`, rounded to the nearest count: the exact
/// inverse of [`uint_to_float`] on its values (the f32 error of the round trip is far below
/// half a count, where truncation turns a value a hair below its count into the count below).
pub fn float_to_uint_rounded(x: f32, min: f32, max: f32, bits: u32) -> u16 {
    let levels = ((1u32 << bits) - 1) as f32;
    // The scaled value is ≥ 0 after the clamp, so adding one half and truncating rounds it; the
    // integer clamp keeps float rounding at x = max from producing 2^bits.
    (((x.clamp(min, max) - min) * levels / (max - min) + 0.5) as u32).min((1u32 << bits) - 1) as u16
}

/// Inverse of [`float_to_uint`] and [`float_to_uint_rounded`].
pub fn uint_to_float(x: u16, min: f32, max: f32, bits: u32) -> f32 {
    let levels = ((1u32 << bits) - 1) as f32;
    x as f32 * (max - min) / levels + min
}

fn standard_id(id: u16) -> Result<StandardId, MitError> {
    StandardId::new(id).ok_or(MitError::InvalidId(id))
}

/// The 8 data bytes of a command, in motor units. [`MotorMode::Damping`] (and any mode other
/// than servo) is sent as Kp = 0, τ = 0, v* = 0 with the command's Kd.
pub fn pack_command(ranges: &MotorRanges, cmd: &MotorCommand) -> Result<[u8; 8], MitError> {
    if !cmd.is_finite() {
        return Err(MitError::NonFinite);
    }
    let (p, v, kp, kd, t) = match cmd.mode {
        MotorMode::Servo => (cmd.q, cmd.dq, cmd.kp, cmd.kd, cmd.tau),
        _ => (0.0, 0.0, 0.0, cmd.kd, 0.0),
    };
    let r = ranges;
    let p = float_to_uint(p, r.p_min, r.p_max, 16);
    let v = float_to_uint(v, r.v_min, r.v_max, 12);
    let kp = float_to_uint(kp, r.kp_min, r.kp_max, 12);
    let mut kd = float_to_uint(kd, r.kd_min, r.kd_max, 12);
    let t = float_to_uint(t, r.t_min, r.t_max, 12);
    let pack = |kd: u16| {
        [
            (p >> 8) as u8,
            p as u8,
            (v >> 4) as u8,
            (((v & 0xF) << 4) | (kp >> 8)) as u8,
            kp as u8,
            (kd >> 4) as u8,
            (((kd & 0xF) << 4) | (t >> 8)) as u8,
            t as u8,
        ]
    };
    let mut data = pack(kd);
    if data[..7] == SPECIAL_PREFIX && (ENTER_MOTOR_MODE..=SET_ZERO_POSITION).contains(&data[7]) {
        kd -= 1;
        data = pack(kd);
    }
    Ok(data)
}

/// A command frame for motor `id`.
pub fn encode_command<F: Frame>(
    id: u16,
    ranges: &MotorRanges,
    cmd: &MotorCommand,
) -> Result<F, MitError> {
    let data = pack_command(ranges, cmd)?;
    F::new(standard_id(id)?, &data).ok_or(MitError::FrameConstruction)
}

fn special<F: Frame>(id: u16, last: u8) -> Result<F, MitError> {
    let mut data = [0xFF; 8];
    data[7] = last;
    F::new(standard_id(id)?, &data).ok_or(MitError::FrameConstruction)
}

/// "Enter motor mode" for motor `id`.
pub fn enter_motor_mode<F: Frame>(id: u16) -> Result<F, MitError> {
    special(id, ENTER_MOTOR_MODE)
}

/// "Exit motor mode" for motor `id`.
pub fn exit_motor_mode<F: Frame>(id: u16) -> Result<F, MitError> {
    special(id, EXIT_MOTOR_MODE)
}

/// "Set the current position as zero" for motor `id`.
pub fn set_zero_position<F: Frame>(id: u16) -> Result<F, MitError> {
    special(id, SET_ZERO_POSITION)
}

/// A decoded reply, in motor units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorReply {
    /// Motor ID (data byte 0).
    pub id: u8,
    /// Position, rad.
    pub position: f32,
    /// Velocity, rad/s.
    pub velocity: f32,
    /// Torque, N·m.
    pub torque: f32,
    /// Temperature, °C (8-byte AK replies only).
    pub temperature_c: Option<u8>,
    /// Error code (8-byte AK replies only; 0 = none).
    pub error: Option<u8>,
}

/// The motor ID a reply carries (data byte 0), for routing before full decoding.
pub fn reply_id<F: Frame>(frame: &F) -> Option<u8> {
    frame.data().first().copied()
}

/// Decodes a reply with the given motor's ranges. Total: any frame gives `Ok` or an error.
pub fn decode_reply<F: Frame>(frame: &F, ranges: &MotorRanges) -> Result<MotorReply, MitError> {
    if frame.is_extended() || frame.is_remote_frame() {
        return Err(MitError::Format);
    }
    let d = frame.data();
    if d.len() != 6 && d.len() != 8 {
        return Err(MitError::Format);
    }
    let p = (d[1] as u16) << 8 | d[2] as u16;
    let v = (d[3] as u16) << 4 | (d[4] >> 4) as u16;
    let t = ((d[4] & 0x0F) as u16) << 8 | d[5] as u16;
    let (temperature_c, error) = if d.len() == 8 {
        (Some(d[6]), Some(d[7]))
    } else {
        (None, None)
    };
    Ok(MotorReply {
        id: d[0],
        position: uint_to_float(p, ranges.p_min, ranges.p_max, 16),
        velocity: uint_to_float(v, ranges.v_min, ranges.v_max, 12),
        torque: uint_to_float(t, ranges.t_min, ranges.t_max, 12),
        temperature_c,
        error,
    })
}

/// Robot/motor side (for simulated motors and tests): a reply frame, 6 bytes when
/// `temperature_error` is `None`, 8 bytes otherwise. The frame ID is `host_id`. Values are
/// rounded to the nearest count, so a reply decoded by [`decode_reply`] encodes back to the
/// same bytes, and an encoded value is within half a count of what was given.
pub fn encode_reply<F: Frame>(
    host_id: u16,
    motor_id: u8,
    ranges: &MotorRanges,
    position: f32,
    velocity: f32,
    torque: f32,
    temperature_error: Option<(u8, u8)>,
) -> Result<F, MitError> {
    if !(position.is_finite() && velocity.is_finite() && torque.is_finite()) {
        return Err(MitError::NonFinite);
    }
    let p = float_to_uint_rounded(position, ranges.p_min, ranges.p_max, 16);
    let v = float_to_uint_rounded(velocity, ranges.v_min, ranges.v_max, 12);
    let t = float_to_uint_rounded(torque, ranges.t_min, ranges.t_max, 12);
    let mut data = [
        motor_id,
        (p >> 8) as u8,
        p as u8,
        (v >> 4) as u8,
        (((v & 0xF) << 4) | (t >> 8)) as u8,
        t as u8,
        0,
        0,
    ];
    let len = match temperature_error {
        Some((temp, err)) => {
            data[6] = temp;
            data[7] = err;
            8
        }
        None => 6,
    };
    F::new(standard_id(host_id)?, &data[..len]).ok_or(MitError::FrameConstruction)
}

/// Decodes a command frame (motor side), in motor units; `None` for special frames or a wrong
/// length.
pub fn decode_command<F: Frame>(frame: &F, ranges: &MotorRanges) -> Option<MotorCommand> {
    let d = frame.data();
    if d.len() != 8
        || d[..7] == SPECIAL_PREFIX && (ENTER_MOTOR_MODE..=SET_ZERO_POSITION).contains(&d[7])
    {
        return None;
    }
    let p = (d[0] as u16) << 8 | d[1] as u16;
    let v = (d[2] as u16) << 4 | (d[3] >> 4) as u16;
    let kp = ((d[3] & 0xF) as u16) << 8 | d[4] as u16;
    let kd = (d[5] as u16) << 4 | (d[6] >> 4) as u16;
    let t = ((d[6] & 0xF) as u16) << 8 | d[7] as u16;
    Some(MotorCommand::servo(
        uint_to_float(p, ranges.p_min, ranges.p_max, 16),
        uint_to_float(v, ranges.v_min, ranges.v_max, 12),
        uint_to_float(t, ranges.t_min, ranges.t_max, 12),
        uint_to_float(kp, ranges.kp_min, ranges.kp_max, 12),
        uint_to_float(kd, ranges.kd_min, ranges.kd_max, 12),
    ))
}

/// The ID of a frame if it is a standard one.
pub fn standard_raw_id<F: Frame>(frame: &F) -> Option<u16> {
    match frame.id() {
        Id::Standard(s) => Some(s.as_raw()),
        Id::Extended(_) => None,
    }
}
