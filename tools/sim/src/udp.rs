//! A simulated robot served over Unitree's low-level UDP wire protocol, on loopback only.
//!
//! Why: the firmware binary's Unitree backend (`hal_unitree::udp::UnitreeUdp`) should run
//! unchanged against the simulator, so the simulator speaks the robot's side of the same bytes:
//! it decodes LowCmd with `hal_unitree`'s receiver, applies it, steps, and answers with a LowState
//! encoded by the same codec. Serving is lockstep — one control tick per received command — so a
//! host loop sets the pace and a run stays deterministic whatever the wall-clock timing, but
//! never faster than real time: a step waits until one tick period of wall time has passed
//! since the previous step, and commands that arrive meanwhile replace the pending one (the
//! newest wins, as on a robot whose MCU runs on its own clock). A lockstep host that waits for
//! each answer gets exactly one step per command; a host that floods gets at most one step per
//! tick period, so the simulated time never runs ahead of the wall clock.
//!
//! One peer per robot: the one given to [`UdpRobotServer::with_peer`], or else the source of
//! the first valid command. Datagrams from any other source are refused (counted, never
//! applied, never answered): a real robot answers whoever commands it, the simulator does not
//! let a second local process take over or receive its state.
//!
//! What is on the wire besides the HAL's fields, as a Unitree MCU fills it: `tick` in the
//! robot's documented unit ([`Robot::tick_period_ns`]: ms on the Go1, µs on the A1) from the
//! sample's simulated time, `imu.rpy` from the IMU orientation, an IMU temperature, and on the
//! Go1 the battery block of a charged pack.
//!
//! Only loopback addresses are accepted, for binding and as peers: the simulator never talks to a
//! network.

use crate::world::World;
use hal_unitree::wire::WireBms;
use hal_unitree::{LowCmd, LowCmdReceiver, LowState, MAX_LOW_CMD_LEN, MAX_LOW_STATE_LEN, Robot};
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

/// IMU temperature the simulated robot reports, °C (a warm IMU board; the simulator has no
/// thermal model).
pub const IMU_TEMPERATURE_C: i8 = 35;

/// Cells of the simulated Go1 battery that report a voltage (the Go1's 21.6 V pack is 6S; the
/// BMS block has room for 10, the rest read 0).
pub const BATTERY_CELLS: usize = 6;

/// Voltage of each cell of the charged simulated pack, mV.
pub const CELL_VOLTAGE_MV: u16 = 4150;

/// Draw of the robot's electronics besides the motors, W (sets the reported battery current).
pub const IDLE_POWER_W: f32 = 30.0;

/// The BMS block a charged pack reports while delivering `power_w`: state of charge 95 %,
/// [`BATTERY_CELLS`] cells at [`CELL_VOLTAGE_MV`], room-temperature sensors, the current the
/// power takes at the pack voltage (negative: discharge).
pub fn charged_battery(power_w: f32) -> WireBms {
    let mut cell_voltage_mv = [0u16; 10];
    cell_voltage_mv[..BATTERY_CELLS].fill(CELL_VOLTAGE_MV);
    let pack_v = (BATTERY_CELLS as f32) * f32::from(CELL_VOLTAGE_MV) * 1e-3;
    WireBms {
        version_h: 1,
        version_l: 0,
        status: 0,
        soc: 95,
        current_ma: -(power_w / pack_v * 1e3) as i32,
        cycle: 12,
        bq_ntc: [27, 27],
        mcu_ntc: [30, 30],
        cell_voltage_mv,
    }
}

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
    /// The world's control period is shorter than one unit of the wire's `tick`, so the tick
    /// could not advance every step (Go1: control rates above 1 kHz).
    TickRate {
        /// The world's control rate, Hz.
        control_rate_hz: f64,
    },
}

impl core::fmt::Display for ServeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ServeError::NotLoopback(a) => write!(f, "{a} is not a loopback address"),
            ServeError::Io(e) => write!(f, "socket error: {e}"),
            ServeError::Timeout => write!(f, "no valid LowCmd within the timeout"),
            ServeError::Encode(e) => write!(f, "LowState encoding failed: {e}"),
            ServeError::TickRate { control_rate_hz } => write!(
                f,
                "control rate {control_rate_hz} Hz is too fast for the wire's tick unit"
            ),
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
    last_step: Option<Instant>,
    /// Datagrams from non-loopback sources, ignored.
    pub foreign_datagrams: u64,
    /// Datagrams from a loopback source other than the served peer, refused.
    pub refused_datagrams: u64,
    /// Valid commands replaced by a newer one before a step used them (a host sending faster
    /// than the tick period).
    pub coalesced_commands: u64,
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
            last_step: None,
            foreign_datagrams: 0,
            refused_datagrams: 0,
            coalesced_commands: 0,
        })
    }

    /// Serves only `peer` (must be loopback) from the start, instead of the first sender.
    pub fn with_peer(mut self, peer: SocketAddr) -> Result<Self, ServeError> {
        if !peer.ip().is_loopback() {
            return Err(ServeError::NotLoopback(peer));
        }
        self.peer = Some(peer);
        Ok(self)
    }

    /// The peer served (configured, or the first valid command's source; `None` before).
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }

    /// The bound address (give it to the host as its robot address).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Accept/reject counters of the LowCmd receiver.
    pub fn counters(&self) -> &hal_unitree::RxCounters {
        &self.receiver.counters
    }

    /// Waits up to `timeout` for one valid LowCmd from the peer and applies it to the robot (the
    /// next [`World::step`] executes it). Invalid datagrams are counted and skipped, other
    /// senders refused.
    pub fn receive_command(
        &mut self,
        world: &mut World,
        timeout: Duration,
    ) -> Result<(), ServeError> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(ServeError::Timeout);
            }
            self.socket.set_read_timeout(Some(left))?;
            match self.take_datagram(world) {
                Ok(true) => return Ok(()),
                Ok(false) => {}
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(ServeError::Timeout);
                }
                Err(e) => return Err(ServeError::Io(e)),
            }
        }
    }

    /// Sleeps until one tick period of wall time has passed since this robot's previous step
    /// (the rate limit), then applies the newest valid command that arrived meanwhile.
    pub fn pace(&mut self, world: &mut World) -> Result<(), ServeError> {
        let period = Duration::from_secs_f64(world.scenario().control_dt_s());
        if let Some(last) = self.last_step {
            let due = last + period;
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        self.socket.set_nonblocking(true)?;
        let drained = (|| {
            // Bounded: a flood cannot keep the step waiting.
            for _ in 0..MAX_COALESCE {
                match self.take_datagram(world) {
                    Ok(true) => self.coalesced_commands += 1,
                    Ok(false) => {}
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                    Err(e) => return Err(e),
                }
            }
            Ok(())
        })();
        self.socket.set_nonblocking(false)?;
        drained?;
        self.last_step = Some(Instant::now());
        Ok(())
    }

    /// Receives one datagram; `Ok(true)` when it was a valid command from the peer (applied).
    fn take_datagram(&mut self, world: &mut World) -> io::Result<bool> {
        let (n, from) = self.socket.recv_from(&mut self.rx)?;
        if !from.ip().is_loopback() {
            self.foreign_datagrams += 1;
            return Ok(false);
        }
        if self.peer.is_some_and(|p| p != from) {
            self.refused_datagrams += 1;
            return Ok(false);
        }
        let mut command = hal::RobotCommand::default();
        if self
            .receiver
            .accept(&self.rx[..n], &mut self.packet, &mut command)
            .is_err()
        {
            return Ok(false);
        }
        self.peer = Some(from);
        // A command the world refuses (negative gains) is dropped like a malformed packet:
        // the motors keep the previous one, as a Unitree MCU would.
        let _ = world.set_command(self.robot, &command);
        Ok(true)
    }

    /// Sends the robot's current sensor sample to the peer (no-op before the first command).
    pub fn send_state(&mut self, world: &World) -> Result<(), ServeError> {
        let Some(peer) = self.peer else { return Ok(()) };
        let state = world.sensor_state(self.robot);
        self.state_packet.set_robot_state(&state);
        // What a Unitree MCU fills beyond the HAL's fields (module docs).
        self.state_packet.tick = (state.timestamp_ns / self.wire.tick_period_ns()) as u32;
        let [x, y, z, w] = state.imu.quaternion_xyzw;
        let (roll, pitch, yaw) =
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
                .euler_angles();
        self.state_packet.imu.rpy = [roll, pitch, yaw];
        self.state_packet.imu.temperature = IMU_TEMPERATURE_C;
        let motor_power_w: f32 = state.motors.iter().map(|m| (m.tau_est * m.dq).abs()).sum();
        self.state_packet.bms = charged_battery(IDLE_POWER_W + motor_power_w);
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
        check_tick_rate(world, self.wire)?;
        for k in 0..ticks {
            match self.receive_command(world, timeout) {
                Ok(()) => {}
                Err(ServeError::Timeout) => return Ok(k),
                Err(e) => return Err(e),
            }
            self.pace(world)?;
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
    serve_all_observed(servers, world, ticks, timeout, |_| {})
}

/// [`serve_all`], calling `observe` with the world after every step (a run's extremes: the rod's
/// stretch, the payload's lowest point).
pub fn serve_all_observed(
    servers: &mut [UdpRobotServer],
    world: &mut World,
    ticks: u64,
    timeout: Duration,
    mut observe: impl FnMut(&World),
) -> Result<u64, ServeError> {
    for server in servers.iter() {
        check_tick_rate(world, server.wire)?;
    }
    for k in 0..ticks {
        for server in servers.iter_mut() {
            match server.receive_command(world, timeout) {
                Ok(()) => {}
                Err(ServeError::Timeout) => return Ok(k),
                Err(e) => return Err(e),
            }
        }
        for server in servers.iter_mut() {
            server.pace(world)?;
        }
        world.step();
        observe(world);
        for server in servers.iter_mut() {
            server.send_state(world)?;
        }
    }
    Ok(ticks)
}

/// Datagrams [`UdpRobotServer::pace`] drains at most before a step.
const MAX_COALESCE: usize = 256;

/// Refuses a world whose control period is shorter than one wire tick unit (the tick would not
/// advance every step and the host would drop samples as stale).
fn check_tick_rate(world: &World, wire: Robot) -> Result<(), ServeError> {
    let period_ns = world.scenario().control_dt_s() * 1e9;
    if period_ns < wire.tick_period_ns() as f64 {
        return Err(ServeError::TickRate {
            control_rate_hz: world.scenario().physics.control_rate_hz,
        });
    }
    Ok(())
}
