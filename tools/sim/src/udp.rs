//! A simulated robot served over Unitree's low-level UDP wire protocol, on loopback only.
//!
//! Why: the firmware binary's Unitree backend (`hal_unitree::udp::UnitreeUdp`) should run
//! unchanged against the simulator, so the simulator speaks the robot's side of the same bytes:
//! it decodes LowCmd with `hal_unitree`'s receiver, applies it, steps, and answers with a LowState
//! encoded by the same codec. Serving is lockstep — one control tick per received command — so a
//! host loop sets the pace and a run stays deterministic whatever the wall-clock timing.
//!
//! Only loopback addresses are accepted, for binding and as peers: the simulator never talks to a
//! network.

use crate::world::World;
use hal_unitree::{LowCmd, LowCmdReceiver, LowState, MAX_LOW_CMD_LEN, MAX_LOW_STATE_LEN, Robot};
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

/// Why serving failed.
#[derive(Debug)]
pub enum ServeError {
    /// The address is not a loopback address (the simulator serves 127.0.0.1 only).
    NotLoopback(SocketAddr),
    /// Socket error.
    Io(io::Error),
    /// No valid command arrived within the timeout.
    Timeout,
    /// Encoding the state failed (a codec error; should not happen with finite states).
    Encode(hal_unitree::CodecError),
}

impl core::fmt::Display for ServeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ServeError::NotLoopback(a) => write!(f, "{a} is not a loopback address"),
            ServeError::Io(e) => write!(f, "socket error: {e}"),
            ServeError::Timeout => write!(f, "no valid LowCmd within the timeout"),
            ServeError::Encode(e) => write!(f, "LowState encoding failed: {e}"),
        }
    }
}

impl std::error::Error for ServeError {}

impl From<io::Error> for ServeError {
    fn from(e: io::Error) -> Self {
        ServeError::Io(e)
    }
}

/// Serves robot `robot` of a [`World`] as a Unitree MCU on a loopback UDP socket.
pub struct UdpRobotServer {
    socket: UdpSocket,
    wire: Robot,
    robot: usize,
    receiver: LowCmdReceiver,
    peer: Option<SocketAddr>,
    rx: [u8; MAX_LOW_CMD_LEN + 64],
    tx: [u8; MAX_LOW_STATE_LEN],
    packet: LowCmd,
    state_packet: LowState,
    /// Datagrams from non-loopback sources, ignored.
    pub foreign_datagrams: u64,
}

impl UdpRobotServer {
    /// Binds `addr` (must be loopback; port 0 picks a free port) to serve robot `robot` with the
    /// `wire` packet layout.
    pub fn bind(addr: SocketAddr, wire: Robot, robot: usize) -> Result<Self, ServeError> {
        if !addr.ip().is_loopback() {
            return Err(ServeError::NotLoopback(addr));
        }
        let socket = UdpSocket::bind(addr)?;
        Ok(UdpRobotServer {
            socket,
            wire,
            robot,
            receiver: LowCmdReceiver::new(wire),
            peer: None,
            rx: [0; MAX_LOW_CMD_LEN + 64],
            tx: [0; MAX_LOW_STATE_LEN],
            packet: LowCmd::default(),
            state_packet: LowState::default(),
            foreign_datagrams: 0,
        })
    }

    /// The bound address (give it to the host as its robot address).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Accept/reject counters of the LowCmd receiver.
    pub fn counters(&self) -> &hal_unitree::RxCounters {
        &self.receiver.counters
    }

    /// Waits up to `timeout` for one valid LowCmd and applies it to the robot (the next
    /// [`World::step`] executes it). Invalid datagrams are counted and skipped.
    pub fn receive_command(
        &mut self,
        world: &mut World,
        timeout: Duration,
    ) -> Result<(), ServeError> {
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return Err(ServeError::Timeout);
            }
            self.socket.set_read_timeout(Some(left))?;
            let (n, from) = match self.socket.recv_from(&mut self.rx) {
                Ok(x) => x,
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(ServeError::Timeout);
                }
                Err(e) => return Err(ServeError::Io(e)),
            };
            if !from.ip().is_loopback() {
                self.foreign_datagrams += 1;
                continue;
            }
            let mut command = hal::RobotCommand::default();
            if self
                .receiver
                .accept(&self.rx[..n], &mut self.packet, &mut command)
                .is_err()
            {
                continue;
            }
            self.peer = Some(from);
            // A command the world refuses (negative gains) is dropped like a malformed packet:
            // the motors keep the previous one, as a Unitree MCU would.
            let _ = world.set_command(self.robot, &command);
            return Ok(());
        }
    }

    /// Sends the robot's current sensor sample to the last peer (no-op before the first command).
    pub fn send_state(&mut self, world: &World) -> Result<(), ServeError> {
        let Some(peer) = self.peer else { return Ok(()) };
        let state = world.sensor_state(self.robot);
        self.state_packet.set_robot_state(&state);
        let n = hal_unitree::encode_low_state(self.wire, &self.state_packet, &mut self.tx)
            .map_err(ServeError::Encode)?;
        self.socket.send_to(&self.tx[..n], peer)?;
        Ok(())
    }

    /// Lockstep serving for a single-robot world: for each of `ticks` ticks, wait for a command,
    /// step the world once, answer with the new state. Returns the ticks served before a timeout.
    pub fn serve(
        &mut self,
        world: &mut World,
        ticks: u64,
        timeout: Duration,
    ) -> Result<u64, ServeError> {
        for k in 0..ticks {
            match self.receive_command(world, timeout) {
                Ok(()) => {}
                Err(ServeError::Timeout) => return Ok(k),
                Err(e) => return Err(e),
            }
            world.step();
            self.send_state(world)?;
        }
        Ok(ticks)
    }
}

/// Lockstep serving of every robot of a world, one server each: per tick, wait for a command
/// from every robot's host, step once, answer every host. Returns the ticks served before a
/// timeout (a host that stops sending ends the run).
pub fn serve_all(
    servers: &mut [UdpRobotServer],
    world: &mut World,
    ticks: u64,
    timeout: Duration,
) -> Result<u64, ServeError> {
    for k in 0..ticks {
        for server in servers.iter_mut() {
            match server.receive_command(world, timeout) {
                Ok(()) => {}
                Err(ServeError::Timeout) => return Ok(k),
                Err(e) => return Err(e),
            }
        }
        world.step();
        for server in servers.iter_mut() {
            server.send_state(world)?;
        }
    }
    Ok(ticks)
}
