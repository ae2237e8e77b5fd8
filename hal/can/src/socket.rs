//! SocketCAN buses (Linux) through the socketcan crate.
//!
//! Each interface is opened non-blocking; "would block" on send or receive is the bus's
//! "queue full" / "nothing queued". Opening a missing interface (or any interface on a kernel
//! without CAN support) is an [`OpenError`] of kind [`hal::ErrorKind::Disconnected`] naming the
//! interface — never a panic.

use crate::backend::{CanConfig, CanConfigError, CanHal};
use crate::bus::CanBus;
use socketcan::{CanFrame, CanSocket, Socket};
use std::io;
use std::sync::OnceLock;
use std::time::Instant;

/// A SocketCAN interface as a [`CanBus`].
#[derive(Debug)]
pub struct SocketCanBus {
    socket: CanSocket,
}

/// Why an interface could not be opened.
#[derive(Debug)]
pub struct OpenError {
    /// Interface name as given (truncated to the 15 bytes Linux allows).
    pub interface: heapless::String<16>,
    /// The OS error.
    pub error: io::Error,
}

impl std::fmt::Display for OpenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "cannot open CAN interface `{}`: {}",
            self.interface, self.error
        )
    }
}

impl std::error::Error for OpenError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

impl hal::Error for OpenError {
    fn kind(&self) -> hal::ErrorKind {
        match self.error.kind() {
            io::ErrorKind::PermissionDenied => hal::ErrorKind::InvalidConfig,
            // No such device, address family not supported (no CAN in the kernel), interface down.
            _ => hal::ErrorKind::Disconnected,
        }
    }
}

impl SocketCanBus {
    /// Opens `interface` (e.g. "can0") non-blocking.
    pub fn open(interface: &str) -> Result<Self, OpenError> {
        let open = || -> io::Result<CanSocket> {
            let socket = CanSocket::open(interface)?;
            socket.set_nonblocking(true)?;
            Ok(socket)
        };
        open()
            .map(|socket| SocketCanBus { socket })
            .map_err(|error| {
                let mut name = heapless::String::new();
                for c in interface.chars().take(15) {
                    let _ = name.push(c);
                }
                OpenError {
                    interface: name,
                    error,
                }
            })
    }
}

fn would_block(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

impl CanBus for SocketCanBus {
    type Frame = CanFrame;
    type Error = io::Error;

    fn try_transmit(&mut self, frame: &CanFrame) -> Result<bool, io::Error> {
        match self.socket.write_frame(frame) {
            Ok(()) => Ok(true),
            Err(e) if would_block(&e) => Ok(false),
            Err(e) => Err(e),
        }
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, io::Error> {
        loop {
            match self.socket.read_frame() {
                // Error frames report bus conditions, not motor replies: skip them.
                Ok(CanFrame::Error(_)) => continue,
                Ok(f) => return Ok(Some(f)),
                Err(e) if would_block(&e) => return Ok(None),
                Err(e) => return Err(e),
            }
        }
    }
}

/// Either failure of [`open_socketcan`].
#[derive(Debug)]
pub enum SocketCanHalError {
    /// An interface did not open.
    Open(OpenError),
    /// The joint configuration is invalid for these buses.
    Config(CanConfigError),
}

impl hal::Error for SocketCanHalError {
    fn kind(&self) -> hal::ErrorKind {
        match self {
            SocketCanHalError::Open(e) => hal::Error::kind(e),
            SocketCanHalError::Config(_) => hal::ErrorKind::InvalidConfig,
        }
    }
}

impl std::fmt::Display for SocketCanHalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SocketCanHalError::Open(e) => e.fmt(f),
            SocketCanHalError::Config(e) => write!(f, "invalid CAN motor configuration: {e:?}"),
        }
    }
}

impl std::error::Error for SocketCanHalError {}

fn monotonic_ns() -> u64 {
    static EPOCH: OnceLock<Instant> = OnceLock::new();
    EPOCH.get_or_init(Instant::now).elapsed().as_nanos() as u64
}

/// Opens `interfaces` (one per bus, e.g. `["can0", "can1", "can2", "can3"]`) and builds the
/// backend. Sends nothing: call `enter_motor_mode` when ready.
pub fn open_socketcan<const NB: usize>(
    interfaces: [&str; NB],
    config: CanConfig,
) -> Result<CanHal<SocketCanBus, NB>, SocketCanHalError> {
    let mut buses: [Option<SocketCanBus>; NB] = std::array::from_fn(|_| None);
    for (slot, name) in buses.iter_mut().zip(interfaces) {
        *slot = Some(SocketCanBus::open(name).map_err(SocketCanHalError::Open)?);
    }
    let buses = buses.map(|b| b.expect("every slot was filled above or we returned"));
    CanHal::new(buses, config, monotonic_ns).map_err(SocketCanHalError::Config)
}
