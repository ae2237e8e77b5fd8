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

use crate::convert::{LowStateReceiver, ReceiveError, RxCounters};
use crate::wire::{self, CodecError, LowCmd, MAX_LOW_CMD_LEN, MAX_LOW_STATE_LEN, Robot};
use hal::{ErrorKind, RobotCommand, RobotState};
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
        }
    }
}

impl std::error::Error for UdpError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            UdpError::Io(e) => Some(e),
            UdpError::Receive(e) => Some(e),
            UdpError::Encode(e) => Some(e),
            UdpError::NoSample => None,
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
    epoch: Instant,
    foreign_datagrams: u64,
    sent: u64,
}

impl UnitreeUdp {
    /// Binds the local address and makes the socket non-blocking. Sends nothing.
    pub fn open(config: UdpConfig) -> Result<Self, UdpError> {
        let socket = UdpSocket::bind(config.local_addr).map_err(UdpError::Io)?;
        socket.set_nonblocking(true).map_err(UdpError::Io)?;
        Ok(UnitreeUdp {
            config,
            socket,
            receiver: LowStateReceiver::new(config.robot),
            cmd: LowCmd::default(),
            tx: [0; MAX_LOW_CMD_LEN],
            rx: [0; MAX_LOW_STATE_LEN + 1],
            epoch: Instant::now(),
            foreign_datagrams: 0,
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

    /// Datagrams ignored because they came from another address than the robot's.
    pub fn foreign_datagrams(&self) -> u64 {
        self.foreign_datagrams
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

    fn now_ns(&self) -> u64 {
        self.epoch.elapsed().as_nanos() as u64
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
            let now = self.now_ns();
            match self.receiver.accept(&self.rx[..n], now, &mut newest) {
                Ok(()) => got_one = true,
                Err(e) => last_reject = Some(e),
            }
        }
        if got_one {
            *out = newest;
            Ok(())
        } else if let Some(e) = last_reject {
            Err(UdpError::Receive(e))
        } else {
            Err(UdpError::NoSample)
        }
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), UdpError> {
        if let Some(i) = command.motors.iter().position(|m| !m.is_finite()) {
            return Err(UdpError::Encode(CodecError::NonFinite { motor: Some(i) }));
        }
        self.cmd.set_robot_command(command);
        let n = wire::encode_low_cmd(self.config.robot, &self.cmd, &mut self.tx)
            .map_err(UdpError::Encode)?;
        let sent = self
            .socket
            .send_to(&self.tx[..n], self.config.robot_addr)
            .map_err(UdpError::Io)?;
        if sent != n {
            return Err(UdpError::Io(io::Error::from(io::ErrorKind::WriteZero)));
        }
        self.sent += 1;
        Ok(())
    }

    fn max_blocking_ns(&self) -> u64 {
        MAX_BLOCKING_NS
    }
}
