//! The [`hal::Hal`] backend for 12 MIT-mode motors spread over up to `NB` buses.
//!
//! One tick: `write_command` sends one command frame per motor (each motor answers every frame
//! addressed to it); `read_state` drains the buses, routes each reply by (bus, data byte 0) to its
//! joint, and returns a sample once every joint has answered since the last sample.
//!
//! What counts as a reply: a standard data frame on the arbitration ID the motors answer on
//! ([`CanConfig::reply_id`], the firmware's "CAN master" ID) whose data byte 0 names a motor
//! configured on that bus. Data byte 0 alone is not enough: any node (or a spoofer) can put a
//! motor's ID there, and an adapter that echoes what the host sends would have its own command
//! frames (arbitration ID = a motor's ID) taken for replies. Those echoes are recognised by
//! their ID, counted ([`CanCounters::own_echoes`]) and ignored. A sample
//! is never assembled from a mix of fresh and old replies: until all 12 are in, `read_state`
//! reports [`hal::ErrorKind::Timeout`] and keeps what it has for the next call.
//!
//! Joint ↔ motor mapping: `q_joint = direction · q_motor + offset_rad`, `dq` and `τ` scale by
//! `direction`. There is no IMU or foot sensor on these buses; the sample carries the identity
//! quaternion and zero forces.
//!
//! Time: a sample is stamped with the configured monotonic clock when its last reply was
//! routed, and [`hal::Hal::sample_clock_ns`] reads the same clock, so the safety layer's watchdog
//! can judge the age of the last sample while replies are missing or the loop only writes.
//!
//! A second sender: a stalled loop cannot damp itself, and MIT motors hold their last command.
//! On buses that can give out a second handle ([`TryCloneBus`]: SocketCAN, the shared
//! in-memory bus), [`CanHal::command_sink`] builds a send-only [`CanCommandSink`] for
//! `hal::deadman`, which encodes exactly as `write_command` does (one function for both).

use crate::bus::{CanBus, TryCloneBus};
use crate::mit::{self, MitError, MotorRanges};
use hal::{CommandSink, ErrorKind, MotorCommand, MotorMode, NUM_MOTORS, RobotCommand, RobotState};

/// Frames examined per bus per `read_state` call at most.
pub const MAX_DRAIN_PER_BUS: usize = 64;

/// Where one joint's motor is and how its units map to the joint's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorMap {
    /// Bus index (0..NB).
    pub bus: usize,
    /// Motor CAN ID (11 bits; replies carry it in data byte 0, so it must be ≤ 255).
    pub id: u16,
    /// The motor firmware's ranges.
    pub ranges: MotorRanges,
    /// +1 or −1: motor axis sign relative to the joint axis.
    pub direction: f32,
    /// Joint angle at motor zero, rad.
    pub offset_rad: f32,
}

/// Arbitration ID the MIT firmware answers on unless configured otherwise: Ben Katz's firmware
/// replies on its "CAN master" ID, 0 by default (the AK series in MIT mode does the same).
pub const DEFAULT_REPLY_ID: u16 = 0;

/// Configuration of all 12 joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CanConfig {
    /// Motor of each joint, Unitree order (index 3·leg + joint).
    pub motors: [MotorMap; NUM_MOTORS],
    /// Standard arbitration ID the motors send their replies on (the firmware's "CAN master"
    /// ID, default [`DEFAULT_REPLY_ID`]). Frames on any other ID are not replies. Must differ
    /// from every motor ID, or the host's own commands could not be told from replies.
    pub reply_id: u16,
}

impl CanConfig {
    /// The common layout: one bus per leg (needs `NB` ≥ 4), IDs 1, 2, 3 for hip, thigh, calf,
    /// every motor with `ranges`, direction +1, no offset, replies on [`DEFAULT_REPLY_ID`].
    pub fn one_bus_per_leg(ranges: MotorRanges) -> Self {
        let mut motors = [MotorMap {
            bus: 0,
            id: 1,
            ranges,
            direction: 1.0,
            offset_rad: 0.0,
        }; NUM_MOTORS];
        for (i, m) in motors.iter_mut().enumerate() {
            m.bus = i / 3;
            m.id = (i % 3 + 1) as u16;
        }
        CanConfig {
            motors,
            reply_id: DEFAULT_REPLY_ID,
        }
    }
}

/// Why a configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CanConfigError {
    /// Motor's bus index ≥ the number of buses.
    NoSuchBus(usize),
    /// Motor's ID is not a valid standard ID or does not fit the reply's ID byte.
    BadId(usize),
    /// Two joints use the same (bus, id).
    DuplicateMotor(usize, usize),
    /// Ranges not finite/non-empty, direction not ±1, or offset not finite.
    BadRanges(usize),
    /// The reply ID is not a standard ID, or it equals joint `.0`'s motor ID (replies and the
    /// host's commands would be indistinguishable).
    BadReplyId(usize),
}

impl core::fmt::Display for CanConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CanConfigError::NoSuchBus(j) => write!(f, "joint {j}: its bus index has no bus"),
            CanConfigError::BadId(j) => {
                write!(f, "joint {j}: motor ID is not in 1..=255")
            }
            CanConfigError::DuplicateMotor(a, b) => {
                write!(f, "joints {a} and {b} use the same (bus, motor ID)")
            }
            CanConfigError::BadRanges(j) => write!(
                f,
                "joint {j}: ranges not finite and non-empty, direction not ±1, or offset not finite"
            ),
            CanConfigError::BadReplyId(j) => write!(
                f,
                "reply ID is above 0x7FF or equals the motor ID of joint {j}"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for CanConfigError {}

/// What a bus error means for the robot, from its embedded-can kind: the one place the backend
/// decides it.
///
/// - `Overrun`: frames were lost to a full buffer but the link works, so it is transient
///   ([`ErrorKind::Timeout`]). On receive the backend does not even report it: it counts it
///   ([`CanCounters::overruns`]) and keeps draining, and the replies that were lost hold the
///   sample back as missing replies would.
/// - `Crc`, and `Bit`/`Stuff`/`Form`: a frame was damaged on the wire ([`ErrorKind::Crc`],
///   [`ErrorKind::Format`]).
/// - `Acknowledge`: no node acknowledged, i.e. the motors are unpowered or the cable is off;
///   and everything a driver cannot name (bus off, interface down, an OS error): the bus is
///   gone, [`ErrorKind::Disconnected`].
pub fn bus_error_kind(kind: embedded_can::ErrorKind) -> ErrorKind {
    use embedded_can::ErrorKind as Can;
    match kind {
        Can::Overrun => ErrorKind::Timeout,
        Can::Crc => ErrorKind::Crc,
        Can::Bit | Can::Stuff | Can::Form => ErrorKind::Format,
        _ => ErrorKind::Disconnected,
    }
}

/// Errors of the CAN backend.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CanError<E> {
    /// A bus failed.
    Bus {
        /// Bus index.
        bus: usize,
        /// The bus's error.
        error: E,
    },
    /// A bus's transmit queue was full; motors from `motor` on were not sent this tick.
    WouldBlock {
        /// Bus index.
        bus: usize,
        /// First joint not sent.
        motor: usize,
    },
    /// Not every joint has replied since the last sample (bit i set = joint i missing).
    MissingReplies(u16),
    /// A command was refused (non-finite) and nothing was sent.
    Encode(MitError),
}

impl<E: embedded_can::Error> hal::Error for CanError<E> {
    fn kind(&self) -> ErrorKind {
        match self {
            CanError::Bus { error, .. } => bus_error_kind(embedded_can::Error::kind(error)),
            CanError::WouldBlock { .. } | CanError::MissingReplies(_) => ErrorKind::Timeout,
            CanError::Encode(e) => hal::Error::kind(e),
        }
    }
}

impl<E: core::fmt::Display> core::fmt::Display for CanError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CanError::Bus { bus, error } => write!(f, "CAN bus {bus} failed: {error}"),
            CanError::WouldBlock { bus, motor } => write!(
                f,
                "CAN bus {bus} transmit queue full; joints from {motor} on not sent"
            ),
            CanError::MissingReplies(mask) => {
                write!(
                    f,
                    "joints without a reply since the last sample: {mask:#06x}"
                )
            }
            CanError::Encode(e) => write!(f, "command not sent: {e}"),
        }
    }
}

#[cfg(feature = "std")]
impl<E: std::error::Error + 'static> std::error::Error for CanError<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CanError::Bus { error, .. } => Some(error),
            CanError::Encode(e) => Some(e),
            CanError::WouldBlock { .. } | CanError::MissingReplies(_) => None,
        }
    }
}

/// Counters for diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CanCounters {
    /// Replies routed to a joint.
    pub replies: u64,
    /// Frames dropped: malformed, extended/remote, on another arbitration ID than the reply ID
    /// (and not an echo), or naming an unknown motor.
    pub rejected: u64,
    /// The host's own command frames seen on receive (an adapter or bus that echoes what is
    /// sent): their arbitration ID is a configured motor's ID on that bus. Ignored.
    pub own_echoes: u64,
    /// Replies carrying a non-zero AK error code.
    pub motor_errors: u64,
    /// Receive calls that reported frames lost to a full buffer ([`bus_error_kind`]).
    pub overruns: u64,
}

/// The backend. `B`: bus type; `NB`: number of buses.
pub struct CanHal<B: CanBus, const NB: usize> {
    buses: [B; NB],
    config: CanConfig,
    clock_ns: fn() -> u64,
    latest: RobotState,
    fresh: u16,
    tick: u64,
    last_timestamp_ns: u64,
    counters: CanCounters,
}

const ALL_FRESH: u16 = (1 << NUM_MOTORS) - 1;

impl<B: CanBus, const NB: usize> CanHal<B, NB> {
    /// Validates `config` against the `NB` buses. `clock_ns` is a monotonic clock in ns (the
    /// sample timestamps; on a target, the cycle counter or RTC). Sends nothing.
    pub fn new(
        buses: [B; NB],
        config: CanConfig,
        clock_ns: fn() -> u64,
    ) -> Result<Self, CanConfigError> {
        for (i, m) in config.motors.iter().enumerate() {
            if m.bus >= NB {
                return Err(CanConfigError::NoSuchBus(i));
            }
            if m.id > 0xFF || m.id == 0 {
                return Err(CanConfigError::BadId(i));
            }
            if m.id == config.reply_id {
                return Err(CanConfigError::BadReplyId(i));
            }
            if !m.ranges.is_valid()
                || (m.direction != 1.0 && m.direction != -1.0)
                || !m.offset_rad.is_finite()
            {
                return Err(CanConfigError::BadRanges(i));
            }
            if let Some(j) =
                (0..i).find(|&j| config.motors[j].bus == m.bus && config.motors[j].id == m.id)
            {
                return Err(CanConfigError::DuplicateMotor(j, i));
            }
        }
        if config.reply_id > embedded_can::StandardId::MAX.as_raw() {
            return Err(CanConfigError::BadReplyId(0));
        }
        Ok(CanHal {
            buses,
            config,
            clock_ns,
            latest: RobotState::default(),
            fresh: 0,
            tick: 0,
            last_timestamp_ns: 0,
            counters: CanCounters::default(),
        })
    }

    /// The buses (e.g. the in-memory bus's motor side in tests).
    pub fn buses_mut(&mut self) -> &mut [B; NB] {
        &mut self.buses
    }

    /// The configuration.
    pub fn config(&self) -> &CanConfig {
        &self.config
    }

    /// Diagnostics counters.
    pub fn counters(&self) -> &CanCounters {
        &self.counters
    }

    fn send_all(
        &mut self,
        frame_for: impl Fn(usize, &MotorMap) -> Result<B::Frame, MitError>,
    ) -> Result<(), CanError<B::Error>> {
        send_frames(&mut self.buses, &self.config, frame_for)
    }

    /// A send-only handle for a second sender such as the dead-man
    /// (`hal::deadman::DeadMan::spawn(can.command_sink()?, config)`): a second handle on every
    /// bus ([`TryCloneBus::try_clone`]) and this backend's motor map, so its commands are the
    /// frames `write_command` would send. It never receives, so it takes no reply from the loop.
    pub fn command_sink(&self) -> Result<CanCommandSink<B, NB>, CanError<B::Error>>
    where
        B: TryCloneBus,
    {
        let mut buses: [Option<B>; NB] = core::array::from_fn(|_| None);
        for (bus, (slot, b)) in buses.iter_mut().zip(self.buses.iter()).enumerate() {
            *slot = Some(
                b.try_clone()
                    .map_err(|error| CanError::Bus { bus, error })?,
            );
        }
        Ok(CanCommandSink {
            buses: buses.map(|b| b.expect("every slot was filled above or we returned")),
            config: self.config,
        })
    }

    /// Sends "enter motor mode" to every motor.
    pub fn enter_motor_mode(&mut self) -> Result<(), CanError<B::Error>> {
        self.send_all(|_, m| mit::enter_motor_mode(m.id))
    }

    /// Sends "exit motor mode" to every motor.
    pub fn exit_motor_mode(&mut self) -> Result<(), CanError<B::Error>> {
        self.send_all(|_, m| mit::exit_motor_mode(m.id))
    }

    /// Sends "set zero position" to joint `joint`'s motor (it stays silent ~1 s after).
    pub fn set_zero_position(&mut self, joint: usize) -> Result<(), CanError<B::Error>> {
        let m = self.config.motors[joint.min(NUM_MOTORS - 1)];
        let f = mit::set_zero_position(m.id).map_err(CanError::Encode)?;
        match self.buses[m.bus].try_transmit(&f) {
            Ok(true) => Ok(()),
            Ok(false) => Err(CanError::WouldBlock {
                bus: m.bus,
                motor: joint,
            }),
            Err(error) => Err(CanError::Bus { bus: m.bus, error }),
        }
    }

    fn route(&mut self, bus: usize, frame: &B::Frame) {
        match mit::standard_raw_id(frame) {
            Some(arbitration) if arbitration == self.config.reply_id => {}
            Some(arbitration)
                if self
                    .config
                    .motors
                    .iter()
                    .any(|m| m.bus == bus && m.id == arbitration) =>
            {
                self.counters.own_echoes += 1;
                return;
            }
            _ => {
                self.counters.rejected += 1;
                return;
            }
        }
        let Some(id) = mit::reply_id(frame) else {
            self.counters.rejected += 1;
            return;
        };
        let Some(joint) = self
            .config
            .motors
            .iter()
            .position(|m| m.bus == bus && m.id == id as u16)
        else {
            self.counters.rejected += 1;
            return;
        };
        let map = self.config.motors[joint];
        let Ok(reply) = mit::decode_reply(frame, &map.ranges) else {
            self.counters.rejected += 1;
            return;
        };
        let m = &mut self.latest.motors[joint];
        m.q = map.direction * reply.position + map.offset_rad;
        m.dq = map.direction * reply.velocity;
        m.tau_est = map.direction * reply.torque;
        m.temperature_c = reply.temperature_c.map(f32::from);
        m.fault = reply.error;
        m.mode = match reply.error {
            Some(code) if code != 0 => MotorMode::Other(code),
            _ => MotorMode::Servo,
        };
        if m.reports_fault() {
            self.counters.motor_errors += 1;
        }
        self.counters.replies += 1;
        self.fresh |= 1 << joint;
    }
}

/// Builds one frame per joint with `frame_for` and queues each on its motor's bus. Every frame
/// is built first, so a refused value sends nothing.
fn send_frames<B: CanBus, const NB: usize>(
    buses: &mut [B; NB],
    config: &CanConfig,
    frame_for: impl Fn(usize, &MotorMap) -> Result<B::Frame, MitError>,
) -> Result<(), CanError<B::Error>> {
    let mut frames: [Option<B::Frame>; NUM_MOTORS] = core::array::from_fn(|_| None);
    for (i, m) in config.motors.iter().enumerate() {
        frames[i] = Some(frame_for(i, m).map_err(CanError::Encode)?);
    }
    for (i, f) in frames.iter().enumerate() {
        let bus = config.motors[i].bus;
        let Some(f) = f else { continue };
        match buses[bus].try_transmit(f) {
            Ok(true) => {}
            Ok(false) => return Err(CanError::WouldBlock { bus, motor: i }),
            Err(error) => return Err(CanError::Bus { bus, error }),
        }
    }
    Ok(())
}

/// The command frames of `command` (joint units) on the buses: the one encoding of
/// [`hal::Hal::write_command`] and of [`CanCommandSink`], so the motors get the same frames from
/// either. A non-finite command sends nothing.
fn send_command<B: CanBus, const NB: usize>(
    buses: &mut [B; NB],
    config: &CanConfig,
    command: &RobotCommand,
) -> Result<(), CanError<B::Error>> {
    if !command.is_finite() {
        return Err(CanError::Encode(MitError::NonFinite));
    }
    send_frames(buses, config, |i, m| {
        let c = &command.motors[i];
        // Joint → motor units.
        let motor_cmd = MotorCommand {
            q: m.direction * (c.q - m.offset_rad),
            dq: m.direction * c.dq,
            tau: m.direction * c.tau,
            ..*c
        };
        mit::encode_command(m.id, &m.ranges, &motor_cmd)
    })
}

/// A send-only handle on a [`CanHal`]'s buses ([`CanHal::command_sink`]).
///
/// It owns its second handle on every bus and a copy of the motor map, so sending shares
/// nothing with the loop but the buses themselves: a loop stalled while holding its `CanHal`
/// does not keep the sink from sending. Sending builds the frames on the stack and does not
/// allocate; it blocks no longer than 12 non-blocking transmits.
pub struct CanCommandSink<B: CanBus, const NB: usize> {
    buses: [B; NB],
    config: CanConfig,
}

impl<B: CanBus, const NB: usize> hal::ErrorType for CanCommandSink<B, NB> {
    type Error = CanError<B::Error>;
}

impl<B: CanBus, const NB: usize> CommandSink for CanCommandSink<B, NB> {
    fn send_command(&mut self, command: &RobotCommand) -> Result<(), Self::Error> {
        send_command(&mut self.buses, &self.config, command)
    }
}

impl<B: CanBus, const NB: usize> hal::ErrorType for CanHal<B, NB> {
    type Error = CanError<B::Error>;
}

impl<B: CanBus, const NB: usize> hal::Hal for CanHal<B, NB> {
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), Self::Error> {
        for bus in 0..NB {
            for _ in 0..MAX_DRAIN_PER_BUS {
                match self.buses[bus].try_receive() {
                    Ok(Some(frame)) => self.route(bus, &frame),
                    Ok(None) => break,
                    // Frames already lost; the ones still queued are good (see bus_error_kind).
                    Err(error)
                        if embedded_can::Error::kind(&error)
                            == embedded_can::ErrorKind::Overrun =>
                    {
                        self.counters.overruns += 1;
                    }
                    Err(error) => return Err(CanError::Bus { bus, error }),
                }
            }
        }
        if self.fresh != ALL_FRESH {
            return Err(CanError::MissingReplies(ALL_FRESH & !self.fresh));
        }
        self.fresh = 0;
        self.tick += 1;
        let now = (self.clock_ns)().max(self.last_timestamp_ns);
        self.last_timestamp_ns = now;
        self.latest.tick = self.tick;
        self.latest.timestamp_ns = now;
        *out = self.latest;
        Ok(())
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), Self::Error> {
        send_command(&mut self.buses, &self.config, command)
    }

    fn max_blocking_ns(&self) -> u64 {
        // Non-blocking bus calls only: at most NB · MAX_DRAIN_PER_BUS receives or 12 transmits.
        100_000
    }

    /// The clock the samples are stamped with (module docs, "Time"), never behind the newest
    /// sample's timestamp. `clock_ns` is monotonic by the contract of [`CanHal::new`]; the
    /// `max` keeps this reading consistent with the stamps, which are guarded the same way.
    fn sample_clock_ns(&self) -> Option<u64> {
        Some((self.clock_ns)().max(self.last_timestamp_ns))
    }
}
