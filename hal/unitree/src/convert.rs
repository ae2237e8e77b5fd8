//! Mapping between the wire records and the backend-independent `hal` types, and the stateful
//! receivers that turn a stream of datagrams into checked samples (with counters).
//!
//! The receivers are `no_std` and allocation-free so the same code validates packets in the UDP
//! backend, in a simulator serving the wire format, and under the fuzzer.
//!
//! Quaternion order: the wire carries the IMU orientation as (w, x, y, z), the HAL as the
//! project's (x, y, z, w); [`hal_quaternion_from_wire`] and [`wire_quaternion_from_hal`] are the
//! only conversion, used in both directions.

use crate::wire::{self, CodecError, LowCmd, LowState, Robot, WireBms, WireMotorCmd};
use hal::{Battery, MotorCommand, MotorMode, NUM_MOTORS, RobotCommand, RobotState};

impl LowCmd {
    /// The packet the host sends for `command`: SDK defaults for the header (head 0xFE 0xEF,
    /// levelFlag 0xFF), motor slots 0..12 from `command`, slots 12..20 as the SDK's
    /// `InitCmdData` leaves them ([`WireMotorCmd::SDK_INIT`]).
    ///
    /// Values are copied unchanged; the encoder clamps τ, Kp, Kd to the wire ranges and refuses
    /// non-finite values.
    pub fn from_robot_command(command: &RobotCommand) -> LowCmd {
        let mut cmd = LowCmd::default();
        cmd.set_robot_command(command);
        cmd
    }

    /// Overwrites motor slots 0..12 with `command`, leaving the header and other slots alone
    /// (the allocation-free path the UDP backend uses every tick).
    pub fn set_robot_command(&mut self, command: &RobotCommand) {
        for (slot, m) in self.motor_cmd.iter_mut().zip(command.motors.iter()) {
            *slot = WireMotorCmd {
                mode: m.mode.to_byte(),
                q: m.q,
                dq: m.dq,
                tau: m.tau,
                kp: m.kp,
                kd: m.kd,
                reserve: [0; 3],
            };
        }
    }

    /// Robot side: the joint commands in slots 0..12.
    pub fn to_robot_command(&self) -> RobotCommand {
        let mut out = RobotCommand::default();
        for (m, w) in out.motors.iter_mut().zip(self.motor_cmd.iter()) {
            *m = MotorCommand {
                mode: MotorMode::from_byte(w.mode),
                q: w.q,
                dq: w.dq,
                tau: w.tau,
                kp: w.kp,
                kd: w.kd,
            };
        }
        out
    }
}

impl LowState {
    /// Robot side: the packet a simulated robot sends for `state`. `tick` is truncated to the
    /// wire's 32 bits; foot forces are rounded and saturated to i16; temperatures saturate to i8
    /// (an unknown one is sent as 0 °C, the wire has no "unknown"). The roll/pitch/yaw block and
    /// the battery block are left zero (not carried back from [`RobotState`]).
    pub fn from_robot_state(state: &RobotState) -> LowState {
        let mut s = LowState::default();
        s.set_robot_state(state);
        s
    }

    /// Overwrites the fields [`RobotState`] carries, leaving the others alone.
    pub fn set_robot_state(&mut self, state: &RobotState) {
        self.tick = state.tick as u32;
        self.imu.quaternion = wire_quaternion_from_hal(state.imu.quaternion_xyzw);
        self.imu.gyroscope = state.imu.gyroscope;
        self.imu.accelerometer = state.imu.accelerometer;
        for (w, m) in self.motor_state.iter_mut().zip(state.motors.iter()) {
            w.mode = m.mode.to_byte();
            w.q = m.q;
            w.dq = m.dq;
            w.tau_est = m.tau_est;
            w.q_raw = m.q;
            w.dq_raw = m.dq;
            w.temperature = round_half_away(m.temperature_c.unwrap_or(0.0)) as i8;
        }
        for (w, f) in self.foot_force.iter_mut().zip(state.foot_force.iter()) {
            *w = round_half_away(*f) as i16;
        }
    }

    /// Host side: fills `out` from this packet (motor slots 0..12), with `tick` and
    /// `timestamp_ns` as given. Returns [`CodecError::NonFinite`] without touching `out` when a
    /// value the HAL exposes is NaN or infinite.
    pub fn to_robot_state(
        &self,
        tick: u64,
        timestamp_ns: u64,
        out: &mut RobotState,
    ) -> Result<(), CodecError> {
        let mut s = RobotState {
            tick,
            timestamp_ns,
            ..RobotState::default()
        };
        for (i, (m, w)) in s.motors.iter_mut().zip(self.motor_state.iter()).enumerate() {
            if !(w.q.is_finite() && w.dq.is_finite()) {
                return Err(CodecError::NonFinite { motor: Some(i) });
            }
            m.q = w.q;
            m.dq = w.dq;
            m.tau_est = w.tau_est;
            m.temperature_c = Some(w.temperature as f32);
            // The mode byte is the only fault indication the wire carries (0x08: the driver's
            // overheat protection); there is no fault code.
            m.mode = MotorMode::from_byte(w.mode);
            m.fault = None;
        }
        s.battery = battery_from_wire(&self.bms);
        s.imu.quaternion_xyzw = hal_quaternion_from_wire(self.imu.quaternion);
        s.imu.gyroscope = self.imu.gyroscope;
        s.imu.accelerometer = self.imu.accelerometer;
        for (f, w) in s.foot_force.iter_mut().zip(self.foot_force.iter()) {
            *f = *w as f32;
        }
        if !s.is_finite() {
            return Err(CodecError::NonFinite { motor: None });
        }
        *out = s;
        Ok(())
    }
}

/// The HAL's battery from the Go1 BMS block. A block of zeros (no version, no charge, no cell
/// voltage: the A1, which has no such block, and simulators that leave it empty) is "no reading",
/// every field `None`, so an absent battery is not taken for a flat one. Cells reading 0 mV are
/// absent cells (the block has room for 10).
pub fn battery_from_wire(bms: &WireBms) -> Battery {
    let cells = || bms.cell_voltage_mv.iter().filter(|&&mv| mv > 0);
    if bms.version_h == 0 && bms.version_l == 0 && bms.soc == 0 && cells().next().is_none() {
        return Battery::default();
    }
    let mv_to_v = |mv: u32| mv as f32 / 1000.0;
    Battery {
        soc_percent: Some(bms.soc as f32),
        voltage_v: cells()
            .next()
            .map(|_| mv_to_v(cells().map(|&mv| mv as u32).sum())),
        min_cell_voltage_v: cells().min().map(|&mv| mv_to_v(mv as u32)),
        current_a: Some(bms.current_ma as f32 / 1000.0),
        temperature_c: Some(bms.bq_ntc[0].max(bms.bq_ntc[1]) as f32),
        status: Some(bms.status),
    }
}

/// The HAL's IMU quaternion, (x, y, z, w), from the wire's (w, x, y, z) (legged_sdk's
/// `IMU::quaternion`, scalar first). The one place the two orders meet for Unitree robots.
pub const fn hal_quaternion_from_wire(wxyz: [f32; 4]) -> [f32; 4] {
    let [w, x, y, z] = wxyz;
    [x, y, z, w]
}

/// The wire's IMU quaternion, (w, x, y, z), from the HAL's (x, y, z, w); the inverse of
/// [`hal_quaternion_from_wire`].
pub const fn wire_quaternion_from_hal(xyzw: [f32; 4]) -> [f32; 4] {
    let [x, y, z, w] = xyzw;
    [w, x, y, z]
}

/// Rounds half away from zero (`f32::round` is not in `core`); the `as` casts that follow
/// saturate and map NaN to 0.
fn round_half_away(x: f32) -> f32 {
    if x >= 0.0 { x + 0.5 } else { x - 0.5 }
}

/// Why a received packet was dropped, counted by the receivers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RxCounters {
    /// Packets accepted.
    pub accepted: u64,
    /// Dropped: wrong length.
    pub length_errors: u64,
    /// Dropped: CRC mismatch (legged_sdk counts these as `RecvCRCError`).
    pub crc_errors: u64,
    /// Dropped: head bytes / levelFlag not a low-level command.
    pub header_errors: u64,
    /// Dropped: a NaN or infinite value.
    pub non_finite: u64,
    /// Dropped: the robot's tick did not advance.
    pub stale: u64,
}

impl RxCounters {
    /// All dropped packets.
    pub fn rejected(&self) -> u64 {
        self.length_errors + self.crc_errors + self.header_errors + self.non_finite + self.stale
    }

    fn count(&mut self, e: &ReceiveError) {
        match e {
            ReceiveError::Codec(CodecError::Length { .. } | CodecError::BufferTooSmall { .. }) => {
                self.length_errors += 1
            }
            ReceiveError::Codec(CodecError::Crc { .. }) => self.crc_errors += 1,
            ReceiveError::Codec(CodecError::Header) => self.header_errors += 1,
            ReceiveError::Codec(CodecError::NonFinite { .. }) => self.non_finite += 1,
            ReceiveError::Stale { .. } => self.stale += 1,
        }
    }
}

/// Why [`LowStateReceiver::accept`] dropped a packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReceiveError {
    /// The packet failed to decode.
    Codec(CodecError),
    /// The robot tick did not advance past the last accepted sample.
    Stale {
        /// Widened tick of the last accepted sample.
        last: u64,
        /// Widened tick of this packet.
        got: u64,
    },
}

impl hal::Error for ReceiveError {
    fn kind(&self) -> hal::ErrorKind {
        match self {
            ReceiveError::Codec(e) => hal::Error::kind(e),
            ReceiveError::Stale { .. } => hal::ErrorKind::Stale,
        }
    }
}

impl core::fmt::Display for ReceiveError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReceiveError::Codec(e) => e.fmt(f),
            ReceiveError::Stale { last, got } => {
                write!(f, "tick {got} does not advance past {last}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ReceiveError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReceiveError::Codec(e) => Some(e),
            ReceiveError::Stale { .. } => None,
        }
    }
}

/// Host side: validates LowState datagrams and produces samples that satisfy the `hal::Hal`
/// invariants (strictly increasing tick, non-decreasing timestamp, finite values).
///
/// The robot's 32-bit tick is widened to 64 bits by counting wrap-arounds: a tick that is
/// smaller than the previous one by more than half the range is taken as a wrap, anything else
/// that does not advance is stale.
#[derive(Clone, Debug)]
pub struct LowStateReceiver {
    robot: Robot,
    scratch: LowState,
    last_tick: Option<u64>,
    last_timestamp_ns: u64,
    /// Accept/reject counts since construction.
    pub counters: RxCounters,
}

impl LowStateReceiver {
    /// A receiver for `robot`'s LowState layout.
    pub fn new(robot: Robot) -> Self {
        LowStateReceiver {
            robot,
            scratch: LowState::default(),
            last_tick: None,
            last_timestamp_ns: 0,
            counters: RxCounters::default(),
        }
    }

    /// The layout this receiver expects.
    pub fn robot(&self) -> Robot {
        self.robot
    }

    /// The full decoded packet of the last accepted sample (battery, remote bytes, …).
    pub fn last_packet(&self) -> &LowState {
        &self.scratch
    }

    /// Checks and converts one datagram received at `timestamp_ns` (monotonic). On success
    /// `out` holds the new sample; on error `out` is untouched and the reason is counted.
    pub fn accept(
        &mut self,
        bytes: &[u8],
        timestamp_ns: u64,
        out: &mut RobotState,
    ) -> Result<(), ReceiveError> {
        let r = self.accept_inner(bytes, timestamp_ns, out);
        match &r {
            Ok(()) => self.counters.accepted += 1,
            Err(e) => self.counters.count(e),
        }
        r
    }

    fn accept_inner(
        &mut self,
        bytes: &[u8],
        timestamp_ns: u64,
        out: &mut RobotState,
    ) -> Result<(), ReceiveError> {
        let mut packet = LowState::default();
        wire::decode_low_state(self.robot, bytes, &mut packet).map_err(ReceiveError::Codec)?;
        let tick = widen_tick(self.last_tick, packet.tick);
        if let Some(last) = self.last_tick
            && tick <= last
        {
            return Err(ReceiveError::Stale { last, got: tick });
        }
        let timestamp_ns = timestamp_ns.max(self.last_timestamp_ns);
        packet
            .to_robot_state(tick, timestamp_ns, out)
            .map_err(ReceiveError::Codec)?;
        self.last_tick = Some(tick);
        self.last_timestamp_ns = timestamp_ns;
        self.scratch = packet;
        Ok(())
    }
}

/// Widens a 32-bit wrapping tick given the last widened value.
fn widen_tick(last: Option<u64>, raw: u32) -> u64 {
    let Some(last) = last else { return raw as u64 };
    let last_raw = last as u32;
    let epoch = last & !0xFFFF_FFFF;
    if raw < last_raw && last_raw - raw > u32::MAX / 2 {
        (epoch + (1u64 << 32)) | raw as u64
    } else {
        epoch | raw as u64
    }
}

/// Robot side: validates LowCmd datagrams and counts rejects (for a simulated robot).
#[derive(Clone, Debug)]
pub struct LowCmdReceiver {
    robot: Robot,
    /// Accept/reject counts since construction (`stale` is unused: commands carry no tick).
    pub counters: RxCounters,
}

impl LowCmdReceiver {
    /// A receiver for `robot`'s LowCmd layout.
    pub fn new(robot: Robot) -> Self {
        LowCmdReceiver {
            robot,
            counters: RxCounters::default(),
        }
    }

    /// Decodes one datagram into `out` (full packet) and `command` (joint slots). Non-finite
    /// set-points in the joint slots are rejected. Outputs are untouched on error.
    pub fn accept(
        &mut self,
        bytes: &[u8],
        out: &mut LowCmd,
        command: &mut RobotCommand,
    ) -> Result<(), ReceiveError> {
        let mut packet = LowCmd::default();
        let r = wire::decode_low_cmd(self.robot, bytes, &mut packet).and_then(|()| {
            let c = packet.to_robot_command();
            match c.motors.iter().position(|m| !m.is_finite()) {
                Some(i) => Err(CodecError::NonFinite { motor: Some(i) }),
                None => Ok(c),
            }
        });
        match r {
            Ok(c) => {
                self.counters.accepted += 1;
                *out = packet;
                *command = c;
                Ok(())
            }
            Err(e) => {
                let e = ReceiveError::Codec(e);
                self.counters.count(&e);
                Err(e)
            }
        }
    }
}

const _: () = assert!(NUM_MOTORS <= wire::MOTOR_SLOTS);

#[cfg(test)]
mod tests {
    use super::{hal_quaternion_from_wire, widen_tick, wire_quaternion_from_hal};
    use crate::wire::{LowState, Robot, encode_low_state};
    use crate::{LowStateReceiver, crc};
    use hal::RobotState;

    /// `v` rotated by the unit quaternion (x, y, z, w): v + 2w(u × v) + 2u × (u × v), u = (x, y, z).
    fn rotate_xyzw(q: [f32; 4], v: [f32; 3]) -> [f32; 3] {
        let cross = |a: [f32; 3], b: [f32; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let (u, w) = ([q[0], q[1], q[2]], q[3]);
        let uv = cross(u, v);
        let uuv = cross(u, uv);
        core::array::from_fn(|k| v[k] + 2.0 * w * uv[k] + 2.0 * uuv[k])
    }

    /// Bytes 22..38 of a Go1 LowState: the IMU quaternion, four f32 in the wire's (w, x, y, z).
    const GO1_QUATERNION: core::ops::Range<usize> = 22..38;

    #[test]
    fn a_rotation_on_the_wire_is_the_same_rotation_in_the_hal_and_back() {
        // 90° about z, written on the wire scalar first: the body x axis points along world y.
        let h = core::f32::consts::FRAC_1_SQRT_2;
        let wire_wxyz = [h, 0.0, 0.0, h];
        let mut packet = [0u8; 807];
        encode_low_state(Robot::Go1, &LowState::default(), &mut packet).unwrap();
        for (k, x) in wire_wxyz.iter().enumerate() {
            let at = GO1_QUATERNION.start + 4 * k;
            packet[at..at + 4].copy_from_slice(&x.to_le_bytes());
        }
        crc::seal(&mut packet);

        let mut state = RobotState::default();
        LowStateReceiver::new(Robot::Go1)
            .accept(&packet, 0, &mut state)
            .unwrap();
        assert_eq!(state.imu.quaternion_xyzw, [0.0, 0.0, h, h]);
        let x_axis = rotate_xyzw(state.imu.quaternion_xyzw, [1.0, 0.0, 0.0]);
        for (got, want) in x_axis.iter().zip([0.0, 1.0, 0.0]) {
            assert!((got - want).abs() < 1e-6, "{x_axis:?}");
        }

        // The robot side writes the same bytes for that state.
        let mut echoed = [0u8; 807];
        encode_low_state(Robot::Go1, &LowState::from_robot_state(&state), &mut echoed).unwrap();
        assert_eq!(echoed[GO1_QUATERNION], packet[GO1_QUATERNION]);
    }

    #[test]
    fn quaternion_conversions_are_inverse_permutations() {
        // Distinct components, so any other permutation would show.
        let wire_wxyz = [0.9, 0.1, -0.2, 0.3];
        assert_eq!(hal_quaternion_from_wire(wire_wxyz), [0.1, -0.2, 0.3, 0.9]);
        assert_eq!(
            wire_quaternion_from_hal(hal_quaternion_from_wire(wire_wxyz)),
            wire_wxyz
        );
    }

    #[test]
    fn tick_widening_counts_wraps_and_keeps_order() {
        assert_eq!(widen_tick(None, 5), 5);
        assert_eq!(widen_tick(Some(5), 6), 6);
        assert_eq!(widen_tick(Some(u32::MAX as u64), 2), (1u64 << 32) | 2);
        assert_eq!(widen_tick(Some((1u64 << 32) | 7), 3), (1u64 << 32) | 3); // goes back: caller calls it stale
    }
}
