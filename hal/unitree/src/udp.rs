//! Non-blocking UDP backend: talks to the robot's motion MCU the way legged_sdk's low-level
//! `UDP` class does (one LowCmd datagram per tick to 192.168.123.10:8007, LowState datagrams
//! back), without its thread or its blocking receive.
//!
//! Why non-blocking: the firmware loop owns the timing (800 Hz); a blocking `recv` would hand
//! the deadline to the network. `read_state` drains whatever datagrams are queued (bounded by
//! [`MAX_DRAIN`]) and keeps the newest valid one; `write_command` encodes into a buffer owned by
//! the backend and hands it to the kernel. Neither allocates. The worst-case blocking time is the
//! duration of at most [`MAX_DRAIN`] + 1 non-blocking system calls (a few µs), reported as
//! [`MAX_BLOCKING_NS`].
//!
//! Traffic from others. The socket is connected to the robot's address, so the kernel queues
//! only datagrams from exactly that address and port: a flood from any other port or host never
//! reaches the receive buffer, cannot crowd the robot's datagrams out of it and cannot use up
//! the drain budget. (A source check on every datagram stays, for what was queued before the
//! connect.) What the protocol cannot stop is a sender that uses the robot's own address (see
//! the README on running the link on a dedicated interface).
//!
//! Ticks from the future. The robot's `tick` counts real time ([`Robot::tick_period_ns`]), so a
//! genuine tick never runs ahead of the host's clock: with `off = t_host − tick · period`, every
//! genuine datagram has `off ≥ c` for the clocks' fixed offset `c`. The backend keeps the
//! smallest `off` it accepted and refuses a datagram whose `off` is more than
//! [`UdpConfig::max_tick_lead_ns`] below it ([`UdpError::TickAhead`]). So one forged datagram
//! can move the tick baseline at most that far ahead of the robot's, and the genuine robot is
//! locked out (its ticks stale) for at most that long, instead of for as long as the forged
//! tick says (one datagram with tick + 10⁶ ms was 17 minutes). A host that stalls, or a robot
//! that was silent, is no problem: the host's clock ran on meanwhile.
//!
//! Time. Every accepted sample is stamped with the machine's `CLOCK_MONOTONIC`
//! ([`hal::clock`], the clock every process of a team pairs states and plans on) at the moment
//! its datagram was taken from the socket, and [`hal::Hal::sample_clock_ns`] reads that same clock,
//! so the safety layer can tell how old the last sample is when a read fails or the loop writes
//! without reading (its watchdog runs on time, not on a count of calls).
//!
//! A second sender. A stalled loop cannot damp itself, and the robot holds the last LowCmd it
//! received. [`UnitreeUdp::command_sink`] gives a send-only handle on the same connected socket
//! ([`UdpCommandSink`], for `hal::deadman`), which encodes exactly as `write_command` does and
//! never receives, so it takes no LowState away from the loop.

use crate::convert::{LowStateReceiver, ReceiveError, RxCounters};
use crate::wire::{self, CodecError, LowCmd, MAX_LOW_CMD_LEN, MAX_LOW_STATE_LEN, Robot};
use hal::{CommandSink, ErrorKind, RobotCommand, RobotState};
use std::io;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant};

/// Robot MCU address for low-level control (legged_sdk examples: `udp(LOWLEVEL, 8090,
/// "192.168.123.10", 8007)`; `udp.h` `UDP_SERVER_PORT = 8007`).
pub const DEFAULT_ROBOT_ADDR: SocketAddrV4 =
    SocketAddrV4::new(Ipv4Addr::new(192, 168, 123, 10), 8007);
/// Local port the Go1 low-level examples bind (`example_position.cpp`: 8090). legged_sdk's
/// `udp.h` default `UDP_CLIENT_PORT` is 8080.
pub const DEFAULT_LOCAL_PORT: u16 = 8090;
/// Datagrams examined per `read_state` call at most (bounds its running time; the rest wait for
/// the next tick).
pub const MAX_DRAIN: usize = 32;
/// Default of [`UdpConfig::max_tick_lead_ns`]: 5 ms, several times the Go1 tick's 1 ms
/// resolution plus loopback/Ethernet latency, and below the 10 ms the safety layer's watchdog
/// tolerates by default, so one forged tick cannot trip it.
pub const DEFAULT_MAX_TICK_LEAD_NS: u64 = 5_000_000;

/// Worst-case blocking of `read_state` / `write_command`: a bound on [`MAX_DRAIN`] + 1
/// non-blocking system calls. A claim for the trait's contract, not a measured figure (see the
/// `bench_hal` benchmark of the `tools` crate for measurements).
pub const MAX_BLOCKING_NS: u64 = 100_000;

/// Where to reach the robot and which local address to bind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UdpConfig {
    /// Packet layout.
    pub robot: Robot,
    /// Robot address; datagrams from any other source are ignored (and counted).
    pub robot_addr: SocketAddr,
    /// Local address to bind (port 0 lets the OS choose).
    pub local_addr: SocketAddr,
    /// How far, ns, a LowState's tick may run ahead of the host's clock relative to the
    /// earliest-arriving datagram accepted so far (see the module docs). Default
    /// [`DEFAULT_MAX_TICK_LEAD_NS`]; raise it only for a peer whose tick is not real time
    /// (a benchmark answering faster than its tick advances).
    pub max_tick_lead_ns: u64,
}

impl UdpConfig {
    /// The defaults for `robot`: robot at 192.168.123.10:8007, bound to 0.0.0.0:8090.
    pub fn new(robot: Robot) -> Self {
        UdpConfig {
            robot,
            robot_addr: SocketAddr::V4(DEFAULT_ROBOT_ADDR),
            local_addr: SocketAddr::V4(SocketAddrV4::new(
                Ipv4Addr::UNSPECIFIED,
                DEFAULT_LOCAL_PORT,
            )),
            max_tick_lead_ns: DEFAULT_MAX_TICK_LEAD_NS,
        }
    }

    /// Same configuration with another robot address.
    pub fn with_robot_addr(mut self, addr: SocketAddr) -> Self {
        self.robot_addr = addr;
        self
    }

    /// Same configuration with another local address.
    pub fn with_local_addr(mut self, addr: SocketAddr) -> Self {
        self.local_addr = addr;
        self
    }

    /// Same configuration with another [`UdpConfig::max_tick_lead_ns`].
    pub fn with_max_tick_lead_ns(mut self, lead_ns: u64) -> Self {
        self.max_tick_lead_ns = lead_ns;
        self
    }
}

/// Errors of the UDP backend.
#[derive(Debug)]
pub enum UdpError {
    /// A socket call failed.
    Io(io::Error),
    /// The newest datagram(s) of this call were all rejected; the last reason is given.
    Receive(ReceiveError),
    /// A command could not be encoded (non-finite value); nothing was sent.
    Encode(CodecError),
    /// No datagram from the robot was queued.
    NoSample,
    /// A LowState's tick ran further ahead of the host's clock than
    /// [`UdpConfig::max_tick_lead_ns`] allows (a forged or corrupted tick); it was dropped.
    TickAhead {
        /// Widened tick of the dropped datagram.
        tick: u64,
        /// How far it ran ahead, ns, beyond the earliest-arriving accepted datagram.
        lead_ns: u64,
    },
}

impl hal::Error for UdpError {
    fn kind(&self) -> ErrorKind {
        match self {
            UdpError::Io(e) => match e.kind() {
                io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut => ErrorKind::Timeout,
                io::ErrorKind::ConnectionRefused
                | io::ErrorKind::ConnectionReset
                | io::ErrorKind::NotConnected
                | io::ErrorKind::NetworkUnreachable
                | io::ErrorKind::HostUnreachable
                | io::ErrorKind::AddrNotAvailable => ErrorKind::Disconnected,
                io::ErrorKind::AddrInUse
                | io::ErrorKind::InvalidInput
                | io::ErrorKind::PermissionDenied => ErrorKind::InvalidConfig,
                _ => ErrorKind::Other,
            },
            UdpError::Receive(e) => hal::Error::kind(e),
            UdpError::Encode(e) => hal::Error::kind(e),
            UdpError::NoSample => ErrorKind::Timeout,
            UdpError::TickAhead { .. } => ErrorKind::Format,
        }
    }
}

impl std::fmt::Display for UdpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UdpError::Io(e) => write!(f, "UDP socket error: {e}"),
            UdpError::Receive(e) => write!(f, "LowState dropped: {e}"),
            UdpError::Encode(e) => write!(f, "LowCmd not sent: {e}"),
            UdpError::NoSample => f.write_str("no LowState queued"),
            UdpError::TickAhead { tick, lead_ns } => write!(
                f,
                "LowState dropped: tick {tick} runs {lead_ns} ns ahead of the host's clock"
            ),
        }
    }
}

impl std::error::Error for UdpError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            UdpError::Io(e) => Some(e),
            UdpError::Receive(e) => Some(e),
            UdpError::Encode(e) => Some(e),
            UdpError::NoSample | UdpError::TickAhead { .. } => None,
        }
    }
}

/// The Unitree low-level UDP backend.
#[derive(Debug)]
pub struct UnitreeUdp {
    config: UdpConfig,
    socket: UdpSocket,
    receiver: LowStateReceiver,
    cmd: LowCmd,
    tx: [u8; MAX_LOW_CMD_LEN],
    rx: [u8; MAX_LOW_STATE_LEN + 1],
    clock: TickClock,
    foreign_datagrams: u64,
    ticks_ahead: u64,
    sent: u64,
}

/// The smallest `t_host − tick · period` accepted so far, and the test of a new tick against it
/// (module docs, "Ticks from the future").
#[derive(Clone, Copy, Debug)]
struct TickClock {
    period_ns: i128,
    max_lead_ns: i128,
    min_offset_ns: Option<i128>,
}

impl TickClock {
    fn new(robot: Robot, max_lead_ns: u64) -> Self {
        TickClock {
            period_ns: robot.tick_period_ns() as i128,
            max_lead_ns: max_lead_ns as i128,
            min_offset_ns: None,
        }
    }

    fn offset_ns(&self, tick: u64, now_ns: u64) -> i128 {
        now_ns as i128 - tick as i128 * self.period_ns
    }

    /// How far `tick`, received at `now_ns`, runs ahead beyond the allowed lead (`None`: it
    /// does not).
    fn excess_lead_ns(&self, tick: u64, now_ns: u64) -> Option<u64> {
        let min = self.min_offset_ns?;
        let lead = min - self.offset_ns(tick, now_ns);
        (lead > self.max_lead_ns).then(|| u64::try_from(lead).unwrap_or(u64::MAX))
    }

    fn accepted(&mut self, tick: u64, now_ns: u64) {
        let off = self.offset_ns(tick, now_ns);
        self.min_offset_ns = Some(self.min_offset_ns.map_or(off, |m| m.min(off)));
    }
}

impl UnitreeUdp {
    /// Binds the local address, connects the socket to the robot's address (so the kernel
    /// delivers only the robot's datagrams) and makes it non-blocking. Sends nothing.
    pub fn open(config: UdpConfig) -> Result<Self, UdpError> {
        let socket = UdpSocket::bind(config.local_addr).map_err(UdpError::Io)?;
        socket.connect(config.robot_addr).map_err(UdpError::Io)?;
        socket.set_nonblocking(true).map_err(UdpError::Io)?;
        Ok(UnitreeUdp {
            config,
            socket,
            receiver: LowStateReceiver::new(config.robot),
            cmd: LowCmd::default(),
            tx: [0; MAX_LOW_CMD_LEN],
            rx: [0; MAX_LOW_STATE_LEN + 1],
            clock: TickClock::new(config.robot, config.max_tick_lead_ns),
            foreign_datagrams: 0,
            ticks_ahead: 0,
            sent: 0,
        })
    }

    /// The configuration this backend was opened with.
    pub fn config(&self) -> &UdpConfig {
        &self.config
    }

    /// The bound local address (useful with port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, UdpError> {
        self.socket.local_addr().map_err(UdpError::Io)
    }

    /// Accepted/rejected LowState counts.
    pub fn counters(&self) -> &RxCounters {
        &self.receiver.counters
    }

    /// Datagrams ignored because they came from another address than the robot's (only
    /// those queued before the socket was connected: the kernel filters the rest).
    pub fn foreign_datagrams(&self) -> u64 {
        self.foreign_datagrams
    }

    /// LowStates dropped because their tick ran ahead of the host's clock
    /// ([`UdpError::TickAhead`]).
    pub fn ticks_ahead(&self) -> u64 {
        self.ticks_ahead
    }

    /// LowCmd datagrams handed to the kernel.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// The full last accepted LowState (battery, remote bytes, rpy, …).
    pub fn last_packet(&self) -> &crate::LowState {
        self.receiver.last_packet()
    }

    /// Blocks up to `timeout` until a datagram is queued (for tests and start-up, never in the
    /// control loop). Returns whether one is.
    pub fn wait_readable(&mut self, timeout: Duration) -> Result<bool, UdpError> {
        let deadline = Instant::now() + timeout;
        loop {
            match self.socket.peek_from(&mut self.rx[..1]) {
                Ok(_) => return Ok(true),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
                Err(e) => return Err(UdpError::Io(e)),
            }
            if Instant::now() >= deadline {
                return Ok(false);
            }
            std::thread::sleep(Duration::from_micros(100));
        }
    }

    /// A send-only handle on this backend's socket, for a second sender such as the dead-man
    /// (`hal::deadman::DeadMan::spawn(udp.command_sink()?, config)`): it sends LowCmds to the
    /// robot encoded exactly as [`hal::Hal::write_command`] encodes them, through a duplicate of
    /// the connected socket, and never reads from it.
    pub fn command_sink(&self) -> Result<UdpCommandSink, UdpError> {
        Ok(UdpCommandSink {
            robot: self.config.robot,
            socket: self.socket.try_clone().map_err(UdpError::Io)?,
            cmd: LowCmd::default(),
            tx: [0; MAX_LOW_CMD_LEN],
            sent: 0,
        })
    }
}

/// Encodes `command` into `cmd`/`tx` and hands the datagram to the kernel: the one send path of
/// the backend and of its [`UdpCommandSink`], so the robot gets the same bytes from either.
/// Refuses a non-finite command before touching `cmd` (nothing is sent).
fn send_low_cmd(
    robot: Robot,
    socket: &UdpSocket,
    cmd: &mut LowCmd,
    tx: &mut [u8; MAX_LOW_CMD_LEN],
    command: &RobotCommand,
) -> Result<(), UdpError> {
    if let Some(i) = command.motors.iter().position(|m| !m.is_finite()) {
        return Err(UdpError::Encode(CodecError::NonFinite { motor: Some(i) }));
    }
    cmd.set_robot_command(command);
    let n = wire::encode_low_cmd(robot, cmd, tx).map_err(UdpError::Encode)?;
    let sent = socket.send(&tx[..n]).map_err(UdpError::Io)?;
    if sent != n {
        return Err(UdpError::Io(io::Error::from(io::ErrorKind::WriteZero)));
    }
    Ok(())
}

/// A send-only handle on a [`UnitreeUdp`]'s socket ([`UnitreeUdp::command_sink`]).
///
/// It owns a duplicate of the connected, non-blocking socket and its own LowCmd and buffer, so
/// sending shares nothing with the loop but the kernel's socket: a loop stalled while holding
/// its `UnitreeUdp` does not keep the sink from sending. Sending encodes into the sink's own
/// buffer and does not allocate.
#[derive(Debug)]
pub struct UdpCommandSink {
    robot: Robot,
    socket: UdpSocket,
    cmd: LowCmd,
    tx: [u8; MAX_LOW_CMD_LEN],
    sent: u64,
}

impl UdpCommandSink {
    /// LowCmd datagrams this sink handed to the kernel.
    pub fn sent(&self) -> u64 {
        self.sent
    }
}

impl hal::ErrorType for UdpCommandSink {
    type Error = UdpError;
}

impl CommandSink for UdpCommandSink {
    fn send_command(&mut self, command: &RobotCommand) -> Result<(), UdpError> {
        send_low_cmd(
            self.robot,
            &self.socket,
            &mut self.cmd,
            &mut self.tx,
            command,
        )?;
        self.sent += 1;
        Ok(())
    }
}

impl hal::ErrorType for UnitreeUdp {
    type Error = UdpError;
}

impl hal::Hal for UnitreeUdp {
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), UdpError> {
        let mut newest = *out;
        let mut got_one = false;
        let mut last_reject = None;
        for _ in 0..MAX_DRAIN {
            let (n, from) = match self.socket.recv_from(&mut self.rx) {
                Ok(x) => x,
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                // A refused earlier send (ICMP port unreachable) surfaces here on Linux.
                Err(e) => return Err(UdpError::Io(e)),
            };
            if from != self.config.robot_addr {
                self.foreign_datagrams += 1;
                continue;
            }
            let now = hal::clock::monotonic_ns();
            // Accept on a copy, so a sample whose tick runs ahead leaves the baseline alone.
            let mut trial = self.receiver.clone();
            let mut sample = newest;
            match trial.accept(&self.rx[..n], now, &mut sample) {
                Ok(()) => match self.clock.excess_lead_ns(sample.tick, now) {
                    None => {
                        self.clock.accepted(sample.tick, now);
                        self.receiver = trial;
                        newest = sample;
                        got_one = true;
                    }
                    Some(lead_ns) => {
                        self.ticks_ahead += 1;
                        last_reject = Some(UdpError::TickAhead {
                            tick: sample.tick,
                            lead_ns,
                        });
                    }
                },
                Err(e) => {
                    // Keeps the receiver's count of the reason.
                    self.receiver = trial;
                    last_reject = Some(UdpError::Receive(e));
                }
            }
        }
        if got_one {
            *out = newest;
            Ok(())
        } else if let Some(e) = last_reject {
            Err(e)
        } else {
            Err(UdpError::NoSample)
        }
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), UdpError> {
        send_low_cmd(
            self.config.robot,
            &self.socket,
            &mut self.cmd,
            &mut self.tx,
            command,
        )?;
        self.sent += 1;
        Ok(())
    }

    fn max_blocking_ns(&self) -> u64 {
        MAX_BLOCKING_NS
    }

    /// The clock every sample is stamped with on receipt (module docs, "Time"): it never
    /// decreases and is never earlier than a returned sample's timestamp, which is this clock
    /// read when its datagram was taken (or the previous timestamp, whichever is later).
    fn sample_clock_ns(&self) -> Option<u64> {
        Some(hal::clock::monotonic_ns())
    }
}
