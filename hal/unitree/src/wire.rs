//! Byte layouts of legged_sdk's low-level packets as they travel on the wire.
//!
//! The SDK's C structs (`comm.h`) are not what is sent: before sending, its `refineCmd` packs
//! each motor command's τ, Kp and Kd into 16-bit integers, and on receipt `refineState` unpacks
//! motor `ddq`, `tauEst`, `ddq_raw` and the BMS cell voltages. The offsets below are those of the
//! packed ("refined") packets, checked against the disassembly of the Go1 SDK 3.8.x
//! `libunitree_legged_sdk.a` (amd64): `refineCmd` copies 27-byte motor records starting at
//! byte 0x16 and stores the CRC at 0x262 = 610; `refineState` reads 32-byte motor records starting
//! at 0x4B = 75. The A1 (3.3.x) layout follows its `comm.h` header block (`levelFlag`,
//! `commVersion`, `robotID`, `SN`, `bandWidth`), checked against the 3.3.4
//! `libunitree_legged_sdk_amd64.so`: its `UDP::SetSend(LowCmd&)` packs the same 27-byte motor
//! records from byte 0x0A with the same scales (256, 32, 16 in `.rodata`), LEDs at 0x226,
//! wirelessRemote at 0x232, reserve at 0x25A, and stores crc32 over 0x97 = 151 words at 0x25E = 606;
//! its `UDP::GetRecv(LowState&)` reads the 32-byte motor records from 0x3F = 63.
//!
//! Both directions of both packets are implemented, so the host (firmware) side encodes LowCmd and
//! decodes LowState and a simulated robot decodes LowCmd and encodes LowState with the same code.
//! Everything here is `no_std` and allocation-free: packets are encoded into and decoded from
//! caller-provided byte slices.
//!
//! `tests/sdk_captures.rs` checks the Go1 layouts against packets legged_sdk 3.8 itself produced
//! and read.

use crate::crc;

/// Slots for motor records in every packet (legged_sdk sizes its arrays for 20 motors; a
/// quadruped uses the first 12).
pub const MOTOR_SLOTS: usize = 20;
/// Wire size of one motor command record (mode 1 + q 4 + dq 4 + τ 2 + Kp 2 + Kd 2 + reserve 12).
pub const MOTOR_CMD_LEN: usize = 27;
/// Wire size of one motor state record (see [`WireMotorState`]).
pub const MOTOR_STATE_LEN: usize = 32;
/// Wire size of the IMU block (quaternion 16, gyroscope 12, accelerometer 12, rpy 12, temperature 1).
pub const IMU_LEN: usize = 53;

/// First two bytes of a Go1 packet (`head`): legged_sdk 3.8's global `UNITREE_LEGGED_SDK::HEAD`
/// holds FE EF (data section of `udp.cpp.o`) and `UDP::InitCmdData` copies it to bytes 0..2;
/// free-dog-sdk sends the same.
pub const GO1_HEAD: [u8; 2] = [0xFE, 0xEF];
/// `levelFlag` of a low-level packet (`comm.h`: `LOWLEVEL = 0xff`; `InitCmdData` stores 0xFF at byte 2).
pub const LOW_LEVEL: u8 = 0xFF;

/// τ is sent as `i16(trunc(τ · 256))` (`refineCmd`: `mulss 256.0f; cvttss2si`).
pub const TAU_SCALE: f32 = 256.0;
/// Kp is sent as 16 bits of `trunc(Kp · 32)` (`refineCmd`: `mulss 32.0f`).
pub const KP_SCALE: f32 = 32.0;
/// Kd is sent as 16 bits of `trunc(Kd · 16)` (`refineCmd`: `mulss 16.0f`).
pub const KD_SCALE: f32 = 16.0;
/// Motor `tauEst` arrives as `i16`, scaled by 1/256 (`refineState`: `mulss 0.00390625f`).
pub const TAU_EST_SCALE: f32 = 1.0 / 256.0;
/// BMS cell voltages arrive as `u8` in units of 32 mV (`refineState`: `mulss 32.0f`).
pub const CELL_VOLTAGE_MV_PER_LSB: u16 = 32;

/// Largest τ the 16-bit field carries, N·m (i16::MAX / 256).
pub const TAU_MAX: f32 = i16::MAX as f32 / TAU_SCALE;
/// Smallest τ the 16-bit field carries, N·m (i16::MIN / 256).
pub const TAU_MIN: f32 = i16::MIN as f32 / TAU_SCALE;
/// Largest Kp packed, N·m/rad. The SDK truncates to 16 bits without saying whether the motor
/// reads them signed, so we stay inside the range both readings agree on: i16::MAX / 32.
pub const KP_MAX: f32 = i16::MAX as f32 / KP_SCALE;
/// Largest Kd packed, N·m·s/rad (i16::MAX / 16, same reasoning as [`KP_MAX`]).
pub const KD_MAX: f32 = i16::MAX as f32 / KD_SCALE;

/// Position sentinel that switches a motor's position loop off (`comm.h` `PosStopF = 2.146E+9f`).
pub const POS_STOP_F: f32 = 2.146e9;
/// Velocity sentinel that switches a motor's velocity loop off (`comm.h` `VelStopF = 16000.0f`).
pub const VEL_STOP_F: f32 = 16000.0;

/// Which robot's packet layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Robot {
    /// Go1, legged_sdk 3.8.x: LowCmd 614 bytes, LowState 807 bytes.
    Go1,
    /// A1, legged_sdk 3.3.x: LowCmd 610 bytes, LowState 771 bytes.
    A1,
}

/// Largest LowCmd of any supported robot, bytes.
pub const MAX_LOW_CMD_LEN: usize = 614;
/// Largest LowState of any supported robot, bytes.
pub const MAX_LOW_STATE_LEN: usize = 807;

/// Byte offsets of one packet layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct CmdLayout {
    len: usize,
    motors: usize,
    after_motors: usize, // Go1: BmsCmd (4 bytes); A1: LED[4] (12 bytes)
    wireless_remote: usize,
    reserve: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct StateLayout {
    len: usize,
    imu: usize,
    motors: usize,
    bms: Option<usize>,
    foot_force: usize,
    foot_force_est: usize,
    tick: usize,
    wireless_remote: usize,
    reserve: usize,
}

// Go1 3.8.x LowCmd: head[2] @0, levelFlag @2, frameReserve @3, SN u32[2] @4, version u32[2] @12,
// bandWidth u16 @20, 20 × 27 motor records @22..562, BmsCmd[4] @562, wirelessRemote[40] @566,
// reserve u32 @606, crc @610 (= 0x262 in refineCmd).
const GO1_CMD: CmdLayout = CmdLayout {
    len: 614,
    motors: 22,
    after_motors: 562,
    wireless_remote: 566,
    reserve: 606,
};
// A1 3.3.x LowCmd: levelFlag @0, commVersion u16 @1, robotID u16 @3, SN u32 @5, bandWidth u8 @9,
// 20 × 27 motor records @10..550, LED[4] × (r, g, b) @550..562, wirelessRemote @562, reserve @602,
// crc @606.
const A1_CMD: CmdLayout = CmdLayout {
    len: 610,
    motors: 10,
    after_motors: 550,
    wireless_remote: 562,
    reserve: 602,
};
// Go1 3.8.x LowState: header as LowCmd to @22, IMU @22..75, 20 × 32 motor records @75..715 (0x4B in
// refineState), BMS @715..739, footForce i16[4] @739, footForceEst @747, tick u32 @755,
// wirelessRemote @759, reserve @799, crc @803.
const GO1_STATE: StateLayout = StateLayout {
    len: 807,
    imu: 22,
    motors: 75,
    bms: Some(715),
    foot_force: 739,
    foot_force_est: 747,
    tick: 755,
    wireless_remote: 759,
    reserve: 799,
};
// A1 3.3.x LowState: header as A1 LowCmd to @10, IMU @10..63, motors @63..703, footForce @703,
// footForceEst @711, tick @719, wirelessRemote @723, reserve @763, crc @767.
const A1_STATE: StateLayout = StateLayout {
    len: 771,
    imu: 10,
    motors: 63,
    bms: None,
    foot_force: 703,
    foot_force_est: 711,
    tick: 719,
    wireless_remote: 723,
    reserve: 763,
};

impl Robot {
    /// Wire length of this robot's LowCmd, bytes.
    pub const fn low_cmd_len(self) -> usize {
        self.cmd_layout().len
    }

    /// Wire length of this robot's LowState, bytes.
    pub const fn low_state_len(self) -> usize {
        self.state_layout().len
    }

    /// Duration of one unit of LowState's `tick`, ns: legged_sdk documents the Go1's `tick` as
    /// "reference real-time from motion controller (unit: ms)" and the A1 3.3.x's in µs.
    pub const fn tick_period_ns(self) -> u64 {
        match self {
            Robot::Go1 => 1_000_000,
            Robot::A1 => 1_000,
        }
    }

    const fn cmd_layout(self) -> CmdLayout {
        match self {
            Robot::Go1 => GO1_CMD,
            Robot::A1 => A1_CMD,
        }
    }

    const fn state_layout(self) -> StateLayout {
        match self {
            Robot::Go1 => GO1_STATE,
            Robot::A1 => A1_STATE,
        }
    }
}

/// Why a packet could not be encoded or decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CodecError {
    /// The output buffer is shorter than the packet.
    BufferTooSmall {
        /// Bytes the packet needs.
        needed: usize,
    },
    /// A received packet has the wrong length for the configured robot.
    Length {
        /// The robot's packet length.
        expected: usize,
        /// Bytes received.
        got: usize,
    },
    /// The stored CRC does not match the computed one.
    Crc {
        /// CRC computed over the covered words.
        computed: u32,
        /// CRC found in the packet's last four bytes.
        stored: u32,
    },
    /// The head bytes or `levelFlag` are not those of a low-level command.
    Header,
    /// A value that must be finite is NaN or infinite (index of the offending motor slot, or
    /// `None` for a non-motor field).
    NonFinite {
        /// Motor slot, if the value belongs to a motor.
        motor: Option<usize>,
    },
}

impl hal::Error for CodecError {
    fn kind(&self) -> hal::ErrorKind {
        match self {
            CodecError::BufferTooSmall { .. } => hal::ErrorKind::InvalidConfig,
            CodecError::Length { .. } | CodecError::Header => hal::ErrorKind::Format,
            CodecError::Crc { .. } => hal::ErrorKind::Crc,
            CodecError::NonFinite { motor: _ } => hal::ErrorKind::OutOfRange,
        }
    }
}

impl core::fmt::Display for CodecError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CodecError::BufferTooSmall { needed } => {
                write!(f, "output buffer shorter than the {needed}-byte packet")
            }
            CodecError::Length { expected, got } => {
                write!(f, "packet of {got} bytes, expected {expected}")
            }
            CodecError::Crc { computed, stored } => {
                write!(
                    f,
                    "CRC mismatch: computed {computed:#010x}, packet carries {stored:#010x}"
                )
            }
            CodecError::Header => f.write_str("not a low-level packet (head bytes / levelFlag)"),
            CodecError::NonFinite { motor: Some(m) } => {
                write!(f, "non-finite value for motor slot {m}")
            }
            CodecError::NonFinite { motor: None } => f.write_str("non-finite value"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for CodecError {}

/// One motor command record as the SDK's `MotorCmd` holds it (before packing).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WireMotorCmd {
    /// Mode byte: 0x0A servo, 0x00 damping.
    pub mode: u8,
    /// Desired angle, rad (f32 on the wire).
    pub q: f32,
    /// Desired velocity, rad/s (f32 on the wire).
    pub dq: f32,
    /// Feed-forward torque, N·m (packed i16 of τ·256).
    pub tau: f32,
    /// Position gain (packed 16 bits of Kp·32).
    pub kp: f32,
    /// Velocity gain (packed 16 bits of Kd·16).
    pub kd: f32,
    /// Reserved words (sent as they are).
    pub reserve: [u32; 3],
}

impl WireMotorCmd {
    /// A slot as the SDK's `InitCmdData` leaves it (captured from legged_sdk 3.8): servo mode
    /// with the position and velocity loops switched off by their sentinels, no gains, no torque,
    /// so the motor holds no target.
    pub const SDK_INIT: WireMotorCmd = WireMotorCmd {
        mode: hal::MotorMode::SERVO_BYTE,
        q: POS_STOP_F,
        dq: VEL_STOP_F,
        tau: 0.0,
        kp: 0.0,
        kd: 0.0,
        reserve: [0; 3],
    };
}

/// One motor state record as the SDK's `MotorState` holds it (after unpacking).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WireMotorState {
    /// Mode byte (0x0A servo, 0x00 damping, 0x08 overheat).
    pub mode: u8,
    /// Angle, rad (f32 @1).
    pub q: f32,
    /// Velocity, rad/s (f32 @5).
    pub dq: f32,
    /// Acceleration, rad/s² (i16 @9, unscaled, so whole numbers only).
    pub ddq: f32,
    /// Estimated torque, N·m (i16 @11, ×1/256).
    pub tau_est: f32,
    /// Raw angle (f32 @13).
    pub q_raw: f32,
    /// Raw velocity (f32 @17).
    pub dq_raw: f32,
    /// Raw acceleration (i16 @21, unscaled).
    pub ddq_raw: f32,
    /// Temperature, °C (i8 @23).
    pub temperature: i8,
    /// Reserved words (u32 @24, @28).
    pub reserve: [u32; 2],
}

/// IMU block (53 bytes on the wire).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WireImu {
    /// Quaternion (w, x, y, z), f32 @0.
    pub quaternion: [f32; 4],
    /// Angular velocity, rad/s, f32 @16.
    pub gyroscope: [f32; 3],
    /// Acceleration, m/s², f32 @28.
    pub accelerometer: [f32; 3],
    /// Roll, pitch, yaw, rad, f32 @40.
    pub rpy: [f32; 3],
    /// Temperature, °C, i8 @52.
    pub temperature: i8,
}

impl Default for WireImu {
    fn default() -> Self {
        WireImu {
            quaternion: [1.0, 0.0, 0.0, 0.0],
            gyroscope: [0.0; 3],
            accelerometer: [0.0; 3],
            rpy: [0.0; 3],
            temperature: 0,
        }
    }
}

/// Battery block of the Go1 LowState (24 bytes on the wire; absent on the A1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WireBms {
    /// Firmware version, high byte (@0).
    pub version_h: u8,
    /// Firmware version, low byte (@1).
    pub version_l: u8,
    /// Status code (@2).
    pub status: u8,
    /// State of charge, % (@3).
    pub soc: u8,
    /// Current, mA (i32 @4).
    pub current_ma: i32,
    /// Charge cycles (u16 @8).
    pub cycle: u16,
    /// Battery-chip temperatures, °C (i8 @10, @11).
    pub bq_ntc: [i8; 2],
    /// MCU temperatures, °C (i8 @12, @13).
    pub mcu_ntc: [i8; 2],
    /// Cell voltages, mV (u8 @14..24, each ×32 mV; encoding truncates to that resolution).
    pub cell_voltage_mv: [u16; 10],
}

/// A low-level command packet (superset of the Go1 and A1 fields).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowCmd {
    /// Go1 head bytes (0xFE 0xEF); not on the A1 wire.
    pub head: [u8; 2],
    /// 0xFF for low level.
    pub level_flag: u8,
    /// Go1 only.
    pub frame_reserve: u8,
    /// Serial number words (the A1 carries only `sn[0]`).
    pub sn: [u32; 2],
    /// Go1 only: version words.
    pub version: [u32; 2],
    /// Go1: u16; A1: u8 (the low byte is sent). The SDK leaves it 0.
    pub band_width: u16,
    /// A1 only.
    pub comm_version: u16,
    /// A1 only.
    pub robot_id: u16,
    /// 20 motor slots; slots 0..12 are the joints in Unitree order.
    pub motor_cmd: [WireMotorCmd; MOTOR_SLOTS],
    /// Go1 only: `BmsCmd` (`off`, then 3 reserved bytes).
    pub bms: [u8; 4],
    /// A1 only: foot LEDs (r, g, b).
    pub led: [[u8; 3]; 4],
    /// Remote-control bytes.
    pub wireless_remote: [u8; 40],
    /// Reserved word.
    pub reserve: u32,
}

impl Default for LowCmd {
    /// What the SDK's `InitCmdData` prepares: head 0xFE 0xEF, levelFlag 0xFF, all 20 motor
    /// slots [`WireMotorCmd::SDK_INIT`], everything else 0.
    fn default() -> Self {
        LowCmd {
            head: GO1_HEAD,
            level_flag: LOW_LEVEL,
            frame_reserve: 0,
            sn: [0; 2],
            version: [0; 2],
            band_width: 0,
            comm_version: 0,
            robot_id: 0,
            motor_cmd: [WireMotorCmd::SDK_INIT; MOTOR_SLOTS],
            bms: [0; 4],
            led: [[0; 3]; 4],
            wireless_remote: [0; 40],
            reserve: 0,
        }
    }
}

/// A low-level state packet (superset of the Go1 and A1 fields).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowState {
    /// Go1 head bytes.
    pub head: [u8; 2],
    /// levelFlag.
    pub level_flag: u8,
    /// Go1 only.
    pub frame_reserve: u8,
    /// Serial number words (the A1 carries only `sn[0]`).
    pub sn: [u32; 2],
    /// Go1 only.
    pub version: [u32; 2],
    /// Go1: u16; A1: u8.
    pub band_width: u16,
    /// A1 only.
    pub comm_version: u16,
    /// A1 only.
    pub robot_id: u16,
    /// Trunk IMU.
    pub imu: WireImu,
    /// 20 motor slots.
    pub motor_state: [WireMotorState; MOTOR_SLOTS],
    /// Go1 only: battery.
    pub bms: WireBms,
    /// Foot force sensors, raw.
    pub foot_force: [i16; 4],
    /// Estimated foot forces (the SDK says typically zero).
    pub foot_force_est: [i16; 4],
    /// Robot MCU tick (Go1 header: ms; A1 header: µs).
    pub tick: u32,
    /// Remote-control bytes.
    pub wireless_remote: [u8; 40],
    /// Reserved word.
    pub reserve: u32,
}

impl Default for LowState {
    fn default() -> Self {
        LowState {
            head: GO1_HEAD,
            level_flag: LOW_LEVEL,
            frame_reserve: 0,
            sn: [0; 2],
            version: [0; 2],
            band_width: 0,
            comm_version: 0,
            robot_id: 0,
            imu: WireImu::default(),
            motor_state: [WireMotorState::default(); MOTOR_SLOTS],
            bms: WireBms::default(),
            foot_force: [0; 4],
            foot_force_est: [0; 4],
            tick: 0,
            wireless_remote: [0; 40],
            reserve: 0,
        }
    }
}

// ---- little-endian field access on a slice whose length the caller has checked ----

fn put_u16(b: &mut [u8], at: usize, v: u16) {
    b[at..at + 2].copy_from_slice(&v.to_le_bytes());
}
fn put_u32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}
fn put_f32(b: &mut [u8], at: usize, v: f32) {
    put_u32(b, at, v.to_bits());
}
fn get_u16(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}
fn get_i16(b: &[u8], at: usize) -> i16 {
    i16::from_le_bytes([b[at], b[at + 1]])
}
fn get_u32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}
fn get_f32(b: &[u8], at: usize) -> f32 {
    f32::from_bits(get_u32(b, at))
}

/// `trunc(clamp(x, lo, hi) · scale)` as i16: the SDK's conversion, made safe by clamping first
/// (the SDK itself truncates a 32-bit integer to 16 bits, so an unclamped 200 N·m would wrap).
fn pack_scaled(x: f32, lo: f32, hi: f32, scale: f32) -> i16 {
    // `as` from f32 to i16 saturates and maps NaN to 0 in Rust; the clamp makes the range explicit.
    (x.clamp(lo, hi) * scale) as i16
}

/// Packs `value` into a motor's 16-bit τ field exactly as the encoder does (clamped).
pub fn pack_tau(value: f32) -> i16 {
    pack_scaled(value, TAU_MIN, TAU_MAX, TAU_SCALE)
}
/// Packs `value` into a motor's 16-bit Kp field exactly as the encoder does (clamped to 0..KP_MAX).
pub fn pack_kp(value: f32) -> i16 {
    pack_scaled(value, 0.0, KP_MAX, KP_SCALE)
}
/// Packs `value` into a motor's 16-bit Kd field exactly as the encoder does (clamped to 0..KD_MAX).
pub fn pack_kd(value: f32) -> i16 {
    pack_scaled(value, 0.0, KD_MAX, KD_SCALE)
}

fn encode_motor_cmd(b: &mut [u8], at: usize, m: &WireMotorCmd) {
    b[at] = m.mode;
    put_f32(b, at + 1, m.q);
    put_f32(b, at + 5, m.dq);
    put_u16(b, at + 9, pack_tau(m.tau) as u16);
    put_u16(b, at + 11, pack_kp(m.kp) as u16);
    put_u16(b, at + 13, pack_kd(m.kd) as u16);
    put_u32(b, at + 15, m.reserve[0]);
    put_u32(b, at + 19, m.reserve[1]);
    put_u32(b, at + 23, m.reserve[2]);
}

fn decode_motor_cmd(b: &[u8], at: usize) -> WireMotorCmd {
    WireMotorCmd {
        mode: b[at],
        q: get_f32(b, at + 1),
        dq: get_f32(b, at + 5),
        tau: get_i16(b, at + 9) as f32 / TAU_SCALE,
        // Kp/Kd read as unsigned: the SDK only ever packs non-negative gains.
        kp: get_u16(b, at + 11) as f32 / KP_SCALE,
        kd: get_u16(b, at + 13) as f32 / KD_SCALE,
        reserve: [
            get_u32(b, at + 15),
            get_u32(b, at + 19),
            get_u32(b, at + 23),
        ],
    }
}

fn encode_motor_state(b: &mut [u8], at: usize, m: &WireMotorState) {
    b[at] = m.mode;
    put_f32(b, at + 1, m.q);
    put_f32(b, at + 5, m.dq);
    put_u16(b, at + 9, m.ddq as i16 as u16);
    put_u16(b, at + 11, (m.tau_est * 256.0) as i16 as u16);
    put_f32(b, at + 13, m.q_raw);
    put_f32(b, at + 17, m.dq_raw);
    put_u16(b, at + 21, m.ddq_raw as i16 as u16);
    b[at + 23] = m.temperature as u8;
    put_u32(b, at + 24, m.reserve[0]);
    put_u32(b, at + 28, m.reserve[1]);
}

fn decode_motor_state(b: &[u8], at: usize) -> WireMotorState {
    WireMotorState {
        mode: b[at],
        q: get_f32(b, at + 1),
        dq: get_f32(b, at + 5),
        ddq: get_i16(b, at + 9) as f32,
        tau_est: get_i16(b, at + 11) as f32 * TAU_EST_SCALE,
        q_raw: get_f32(b, at + 13),
        dq_raw: get_f32(b, at + 17),
        ddq_raw: get_i16(b, at + 21) as f32,
        temperature: b[at + 23] as i8,
        reserve: [get_u32(b, at + 24), get_u32(b, at + 28)],
    }
}

fn encode_imu(b: &mut [u8], at: usize, imu: &WireImu) {
    for (i, v) in imu.quaternion.iter().enumerate() {
        put_f32(b, at + 4 * i, *v);
    }
    for (i, v) in imu.gyroscope.iter().enumerate() {
        put_f32(b, at + 16 + 4 * i, *v);
    }
    for (i, v) in imu.accelerometer.iter().enumerate() {
        put_f32(b, at + 28 + 4 * i, *v);
    }
    for (i, v) in imu.rpy.iter().enumerate() {
        put_f32(b, at + 40 + 4 * i, *v);
    }
    b[at + 52] = imu.temperature as u8;
}

fn decode_imu(b: &[u8], at: usize) -> WireImu {
    let f = |i: usize| get_f32(b, at + 4 * i);
    WireImu {
        quaternion: [f(0), f(1), f(2), f(3)],
        gyroscope: [f(4), f(5), f(6)],
        accelerometer: [f(7), f(8), f(9)],
        rpy: [f(10), f(11), f(12)],
        temperature: b[at + 52] as i8,
    }
}

fn encode_bms(b: &mut [u8], at: usize, bms: &WireBms) {
    b[at] = bms.version_h;
    b[at + 1] = bms.version_l;
    b[at + 2] = bms.status;
    b[at + 3] = bms.soc;
    put_u32(b, at + 4, bms.current_ma as u32);
    put_u16(b, at + 8, bms.cycle);
    b[at + 10] = bms.bq_ntc[0] as u8;
    b[at + 11] = bms.bq_ntc[1] as u8;
    b[at + 12] = bms.mcu_ntc[0] as u8;
    b[at + 13] = bms.mcu_ntc[1] as u8;
    for (i, mv) in bms.cell_voltage_mv.iter().enumerate() {
        b[at + 14 + i] = (mv / CELL_VOLTAGE_MV_PER_LSB).min(u8::MAX as u16) as u8;
    }
}

fn decode_bms(b: &[u8], at: usize) -> WireBms {
    let mut cell_voltage_mv = [0u16; 10];
    for (i, mv) in cell_voltage_mv.iter_mut().enumerate() {
        *mv = b[at + 14 + i] as u16 * CELL_VOLTAGE_MV_PER_LSB;
    }
    WireBms {
        version_h: b[at],
        version_l: b[at + 1],
        status: b[at + 2],
        soc: b[at + 3],
        current_ma: get_u32(b, at + 4) as i32,
        cycle: get_u16(b, at + 8),
        bq_ntc: [b[at + 10] as i8, b[at + 11] as i8],
        mcu_ntc: [b[at + 12] as i8, b[at + 13] as i8],
        cell_voltage_mv,
    }
}

/// Header fields shared by LowCmd and LowState (same bytes in both packets of one robot).
struct Header {
    head: [u8; 2],
    level_flag: u8,
    frame_reserve: u8,
    sn: [u32; 2],
    version: [u32; 2],
    band_width: u16,
    comm_version: u16,
    robot_id: u16,
}

fn encode_header(robot: Robot, b: &mut [u8], h: &Header) {
    match robot {
        Robot::Go1 => {
            b[0..2].copy_from_slice(&h.head);
            b[2] = h.level_flag;
            b[3] = h.frame_reserve;
            put_u32(b, 4, h.sn[0]);
            put_u32(b, 8, h.sn[1]);
            put_u32(b, 12, h.version[0]);
            put_u32(b, 16, h.version[1]);
            put_u16(b, 20, h.band_width);
        }
        Robot::A1 => {
            b[0] = h.level_flag;
            put_u16(b, 1, h.comm_version);
            put_u16(b, 3, h.robot_id);
            put_u32(b, 5, h.sn[0]);
            b[9] = h.band_width as u8;
        }
    }
}

fn decode_header(robot: Robot, b: &[u8]) -> Header {
    match robot {
        Robot::Go1 => Header {
            head: [b[0], b[1]],
            level_flag: b[2],
            frame_reserve: b[3],
            sn: [get_u32(b, 4), get_u32(b, 8)],
            version: [get_u32(b, 12), get_u32(b, 16)],
            band_width: get_u16(b, 20),
            comm_version: 0,
            robot_id: 0,
        },
        Robot::A1 => Header {
            head: [0; 2],
            level_flag: b[0],
            frame_reserve: 0,
            sn: [get_u32(b, 5), 0],
            version: [0; 2],
            band_width: b[9] as u16,
            comm_version: get_u16(b, 1),
            robot_id: get_u16(b, 3),
        },
    }
}

/// Checks length and CRC of a received packet.
fn check_packet(bytes: &[u8], expected: usize) -> Result<(), CodecError> {
    if bytes.len() != expected {
        return Err(CodecError::Length {
            expected,
            got: bytes.len(),
        });
    }
    let computed = crc::packet_crc(bytes);
    let stored = crc::stored_crc(bytes).unwrap_or(0);
    if computed != stored {
        return Err(CodecError::Crc { computed, stored });
    }
    Ok(())
}

/// Host side: encodes `cmd` into `out[..robot.low_cmd_len()]` with τ, Kp, Kd clamped to the
/// 16-bit fields' ranges and the CRC appended. Returns the packet length.
///
/// Non-finite `q`/`dq`/`tau`/`kp`/`kd` in any slot are refused ([`CodecError::NonFinite`]) and
/// nothing is written: an f32 NaN would otherwise reach the motor as a set-point.
pub fn encode_low_cmd(robot: Robot, cmd: &LowCmd, out: &mut [u8]) -> Result<usize, CodecError> {
    let l = robot.cmd_layout();
    if out.len() < l.len {
        return Err(CodecError::BufferTooSmall { needed: l.len });
    }
    for (i, m) in cmd.motor_cmd.iter().enumerate() {
        if !(m.q.is_finite()
            && m.dq.is_finite()
            && m.tau.is_finite()
            && m.kp.is_finite()
            && m.kd.is_finite())
        {
            return Err(CodecError::NonFinite { motor: Some(i) });
        }
    }
    let b = &mut out[..l.len];
    b.fill(0);
    let h = Header {
        head: cmd.head,
        level_flag: cmd.level_flag,
        frame_reserve: cmd.frame_reserve,
        sn: cmd.sn,
        version: cmd.version,
        band_width: cmd.band_width,
        comm_version: cmd.comm_version,
        robot_id: cmd.robot_id,
    };
    encode_header(robot, b, &h);
    for (i, m) in cmd.motor_cmd.iter().enumerate() {
        encode_motor_cmd(b, l.motors + i * MOTOR_CMD_LEN, m);
    }
    match robot {
        Robot::Go1 => b[l.after_motors..l.after_motors + 4].copy_from_slice(&cmd.bms),
        Robot::A1 => {
            for (i, led) in cmd.led.iter().enumerate() {
                b[l.after_motors + 3 * i..l.after_motors + 3 * i + 3].copy_from_slice(led);
            }
        }
    }
    b[l.wireless_remote..l.wireless_remote + 40].copy_from_slice(&cmd.wireless_remote);
    put_u32(b, l.reserve, cmd.reserve);
    crc::seal(b);
    Ok(l.len)
}

/// Robot side: decodes a LowCmd datagram (length, CRC, then head bytes and levelFlag 0xFF are
/// checked, in that order). `out` is only written on success.
pub fn decode_low_cmd(robot: Robot, bytes: &[u8], out: &mut LowCmd) -> Result<(), CodecError> {
    let l = robot.cmd_layout();
    check_packet(bytes, l.len)?;
    let h = decode_header(robot, bytes);
    let head_ok = match robot {
        Robot::Go1 => h.head == GO1_HEAD,
        Robot::A1 => true,
    };
    if !head_ok || h.level_flag != LOW_LEVEL {
        return Err(CodecError::Header);
    }
    let mut cmd = LowCmd {
        head: h.head,
        level_flag: h.level_flag,
        frame_reserve: h.frame_reserve,
        sn: h.sn,
        version: h.version,
        band_width: h.band_width,
        comm_version: h.comm_version,
        robot_id: h.robot_id,
        ..LowCmd::default()
    };
    for (i, m) in cmd.motor_cmd.iter_mut().enumerate() {
        *m = decode_motor_cmd(bytes, l.motors + i * MOTOR_CMD_LEN);
    }
    match robot {
        Robot::Go1 => cmd
            .bms
            .copy_from_slice(&bytes[l.after_motors..l.after_motors + 4]),
        Robot::A1 => {
            cmd.bms = [0; 4];
            for (i, led) in cmd.led.iter_mut().enumerate() {
                led.copy_from_slice(&bytes[l.after_motors + 3 * i..l.after_motors + 3 * i + 3]);
            }
        }
    }
    if robot == Robot::A1 {
        cmd.head = [0; 2];
    }
    cmd.wireless_remote
        .copy_from_slice(&bytes[l.wireless_remote..l.wireless_remote + 40]);
    cmd.reserve = get_u32(bytes, l.reserve);
    *out = cmd;
    Ok(())
}

/// Robot side: encodes `state` into `out[..robot.low_state_len()]` with the CRC appended.
/// Returns the packet length. Floating-point values are sent as they are (a simulator that
/// wants to test the host's NaN handling can send NaN); integer fields saturate.
pub fn encode_low_state(
    robot: Robot,
    state: &LowState,
    out: &mut [u8],
) -> Result<usize, CodecError> {
    let l = robot.state_layout();
    if out.len() < l.len {
        return Err(CodecError::BufferTooSmall { needed: l.len });
    }
    let b = &mut out[..l.len];
    b.fill(0);
    let h = Header {
        head: state.head,
        level_flag: state.level_flag,
        frame_reserve: state.frame_reserve,
        sn: state.sn,
        version: state.version,
        band_width: state.band_width,
        comm_version: state.comm_version,
        robot_id: state.robot_id,
    };
    encode_header(robot, b, &h);
    encode_imu(b, l.imu, &state.imu);
    for (i, m) in state.motor_state.iter().enumerate() {
        encode_motor_state(b, l.motors + i * MOTOR_STATE_LEN, m);
    }
    if let Some(at) = l.bms {
        encode_bms(b, at, &state.bms);
    }
    for i in 0..4 {
        put_u16(b, l.foot_force + 2 * i, state.foot_force[i] as u16);
        put_u16(b, l.foot_force_est + 2 * i, state.foot_force_est[i] as u16);
    }
    put_u32(b, l.tick, state.tick);
    b[l.wireless_remote..l.wireless_remote + 40].copy_from_slice(&state.wireless_remote);
    put_u32(b, l.reserve, state.reserve);
    crc::seal(b);
    Ok(l.len)
}

/// Host side: decodes a LowState datagram after checking its length and CRC. Head bytes and
/// levelFlag are not checked (the SDK does not check them either; the CRC already rejects
/// corruption). `out` is only written on success.
pub fn decode_low_state(robot: Robot, bytes: &[u8], out: &mut LowState) -> Result<(), CodecError> {
    let l = robot.state_layout();
    check_packet(bytes, l.len)?;
    let h = decode_header(robot, bytes);
    let mut s = LowState {
        head: h.head,
        level_flag: h.level_flag,
        frame_reserve: h.frame_reserve,
        sn: h.sn,
        version: h.version,
        band_width: h.band_width,
        comm_version: h.comm_version,
        robot_id: h.robot_id,
        imu: decode_imu(bytes, l.imu),
        ..LowState::default()
    };
    for (i, m) in s.motor_state.iter_mut().enumerate() {
        *m = decode_motor_state(bytes, l.motors + i * MOTOR_STATE_LEN);
    }
    s.bms = match l.bms {
        Some(at) => decode_bms(bytes, at),
        None => WireBms::default(),
    };
    for i in 0..4 {
        s.foot_force[i] = get_i16(bytes, l.foot_force + 2 * i);
        s.foot_force_est[i] = get_i16(bytes, l.foot_force_est + 2 * i);
    }
    s.tick = get_u32(bytes, l.tick);
    s.wireless_remote
        .copy_from_slice(&bytes[l.wireless_remote..l.wireless_remote + 40]);
    s.reserve = get_u32(bytes, l.reserve);
    *out = s;
    Ok(())
}
