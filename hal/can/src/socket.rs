//! SocketCAN buses (Linux) through the socketcan crate.
//!
//! Each interface is opened non-blocking; "would block" on send or receive is the bus's
//! "queue full" / "nothing queued". Opening a missing interface (or any interface on a kernel
//! without CAN support) is an [`OpenError`] of kind [`hal::ErrorKind::Disconnected`] naming the
//! interface — never a panic.
//!
//! The socket also asks the kernel for the error frames of controller problems and bus-off, so
//! the two conditions the backend acts on reach it as errors with their embedded-can kind
//! (`error_frame_outcome`): a receive-buffer overflow is an `Overrun` (frames lost, keep
//! draining), bus-off a bus that is gone. Other error frames (warning and passive levels, which
//! the controller recovers from by itself) are skipped, as before.

use crate::backend::{CanConfig, CanConfigError, CanHal};
use crate::bus::{CanBus, TryCloneBus};
use embedded_can::Error as _;
use socketcan::errors::{CAN_ERR_BUSOFF, CAN_ERR_CRTL};
use socketcan::{CanErrorFrame, CanFrame, CanSocket, ErrorCause, Socket, SocketOptions};
use std::io;
use std::os::fd::AsFd;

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
            socket.set_error_filter(CAN_ERR_CRTL | CAN_ERR_BUSOFF)?;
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

/// What an error frame means for the bus: the error to report when it is one the backend acts
/// on (receive-buffer overflow: kind `Overrun`; bus-off), `None` when it is to be skipped.
fn error_frame_outcome(frame: CanErrorFrame) -> Option<socketcan::Error> {
    let error = frame.into_error();
    let bus_off = error.causes().any(|c| matches!(c, ErrorCause::BusOff));
    let overrun = error.kind() == embedded_can::ErrorKind::Overrun;
    (bus_off || overrun).then_some(socketcan::Error::Can(error))
}

impl CanBus for SocketCanBus {
    type Frame = CanFrame;
    /// Socket errors (kind `Other`) and the bus errors of `error_frame_outcome`.
    type Error = socketcan::Error;

    fn try_transmit(&mut self, frame: &CanFrame) -> Result<bool, socketcan::Error> {
        match self.socket.write_frame(frame) {
            Ok(()) => Ok(true),
            Err(e) if would_block(&e) => Ok(false),
            Err(e) => Err(socketcan::Error::Io(e)),
        }
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, socketcan::Error> {
        loop {
            match self.socket.read_frame() {
                // Error frames report bus conditions, not motor replies.
                Ok(CanFrame::Error(f)) => match error_frame_outcome(f) {
                    Some(e) => return Err(e),
                    None => continue,
                },
                Ok(f) => return Ok(Some(f)),
                Err(e) if would_block(&e) => return Ok(None),
                Err(e) => return Err(socketcan::Error::Io(e)),
            }
        }
    }
}

/// A duplicate of the socket (the same kernel socket under a second descriptor), for the
/// dead-man's [`crate::CanCommandSink`]: its frames go out on the interface like the loop's,
/// and, sent from the same socket, are not looped back to the loop as foreign frames. The
/// duplicate shares the receive queue, which is why the sink only transmits.
impl TryCloneBus for SocketCanBus {
    fn try_clone(&self) -> Result<Self, socketcan::Error> {
        let fd = self
            .socket
            .as_fd()
            .try_clone_to_owned()
            .map_err(socketcan::Error::Io)?;
        Ok(SocketCanBus {
            socket: CanSocket::from(fd),
        })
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
            SocketCanHalError::Config(e) => write!(f, "invalid CAN motor configuration: {e}"),
        }
    }
}

impl std::error::Error for SocketCanHalError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SocketCanHalError::Open(e) => Some(e),
            SocketCanHalError::Config(e) => Some(e),
        }
    }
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
    CanHal::new(buses, config, hal::clock::monotonic_ns).map_err(SocketCanHalError::Config)
}

#[cfg(test)]
mod tests {
    #[test]
    fn socketcan_error_frames_become_errors_only_for_overrun_and_bus_off() {
        use super::error_frame_outcome;
        use hal::ErrorKind;
        use socketcan::CanErrorFrame;
        use socketcan::errors::{CAN_ERR_BUSOFF, CAN_ERR_CRTL, ControllerProblems};
        let frame = |bits: u32, controller: ControllerProblems| {
            CanErrorFrame::new_error(bits, &[0, controller.bits(), 0, 0, 0, 0, 0, 0]).unwrap()
        };
        let overflow = error_frame_outcome(frame(CAN_ERR_CRTL, ControllerProblems::RX_OVERFLOW))
            .expect("an overflow is reported");
        assert_eq!(
            embedded_can::Error::kind(&overflow),
            embedded_can::ErrorKind::Overrun
        );
        let bus_off = error_frame_outcome(frame(CAN_ERR_BUSOFF, ControllerProblems::empty()))
            .expect("bus-off is reported");
        assert_eq!(
            crate::bus_error_kind(embedded_can::Error::kind(&bus_off)),
            ErrorKind::Disconnected
        );
        assert!(
            error_frame_outcome(frame(CAN_ERR_CRTL, ControllerProblems::RX_WARNING)).is_none(),
            "a warning level is skipped"
        );
    }
}
