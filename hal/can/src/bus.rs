//! The bus abstraction the backend drives, and an in-memory bus for tests.
//!
//! Why our own two-method trait rather than embedded-can's `nb::Can`: matching its "would block"
//! needs the `nb` crate, and the backend needs only "try to send" and "try to receive". Adapting
//! any embedded-can driver is a few lines; SocketCAN's adapter is in [`crate::socket`].
//!
//! The bus error is embedded-can's `Error`, as `nb::Can` asks of its drivers, so every bus says
//! what went wrong through [`embedded_can::Error::kind`] and the backend can tell lost frames
//! (an overrun: the link still works) from a bus that has failed.

use embedded_can::{ErrorKind, Frame, Id};
use heapless::Deque;

/// A non-blocking CAN bus.
pub trait CanBus {
    /// Frame type.
    type Frame: Frame;
    /// Bus error; its [`kind`](embedded_can::Error::kind) decides what the backend does with it
    /// (see [`crate::backend::bus_error_kind`]). Implementations MUST report frames lost to a
    /// full receive buffer as [`ErrorKind::Overrun`] and keep the remaining frames receivable.
    type Error: embedded_can::Error;

    /// Queues `frame` for transmission. `Ok(false)` when the transmit queue is full (would block).
    fn try_transmit(&mut self, frame: &Self::Frame) -> Result<bool, Self::Error>;

    /// The next received frame, `Ok(None)` when none is queued.
    fn try_receive(&mut self) -> Result<Option<Self::Frame>, Self::Error>;
}

/// A bus that can give out a second handle on itself, for a second sender (the dead-man): what
/// either handle transmits goes onto the same bus.
///
/// Implementations MUST let the second handle transmit while the first is in use on another
/// thread, and SHOULD NOT make it share the first one's receive queue in a way that steals
/// frames: the second handle is only ever used to transmit.
pub trait TryCloneBus: CanBus + Sized {
    /// Another handle on the same bus.
    fn try_clone(&self) -> Result<Self, Self::Error>;
}

/// A classic CAN frame held in memory (≤ 8 data bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemFrame {
    id: Id,
    remote: bool,
    dlc: usize,
    data: [u8; 8],
}

impl Frame for MemFrame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        if data.len() > 8 {
            return None;
        }
        let mut d = [0u8; 8];
        d[..data.len()].copy_from_slice(data);
        Some(MemFrame {
            id: id.into(),
            remote: false,
            dlc: data.len(),
            data: d,
        })
    }

    fn new_remote(id: impl Into<Id>, dlc: usize) -> Option<Self> {
        (dlc <= 8).then(|| MemFrame {
            id: id.into(),
            remote: true,
            dlc,
            data: [0; 8],
        })
    }

    fn is_extended(&self) -> bool {
        matches!(self.id, Id::Extended(_))
    }

    fn is_remote_frame(&self) -> bool {
        self.remote
    }

    fn id(&self) -> Id {
        self.id
    }

    fn dlc(&self) -> usize {
        self.dlc
    }

    fn data(&self) -> &[u8] {
        if self.remote {
            &[]
        } else {
            &self.data[..self.dlc]
        }
    }
}

/// An in-memory bus: what the host transmits is queued for the "motors" side
/// ([`MemoryBus::take_sent`]); what the motors side injects ([`MemoryBus::inject`]) is what the
/// host receives. Capacity `N` frames each way; a full transmit queue reports "would block".
#[derive(Debug)]
pub struct MemoryBus<const N: usize> {
    sent: Deque<MemFrame, N>,
    inbox: Deque<MemFrame, N>,
    /// Make the next `n` transmissions fail with [`BusFault`] (fault injection).
    pub fail_transmits: u32,
    /// Make the next `n` receive calls fail with [`BusFault`] before any frame is taken (fault
    /// injection; the inbox keeps its frames).
    pub fail_receives: u32,
    /// The kind of the injected faults. Default [`ErrorKind::Other`].
    pub fault_kind: ErrorKind,
}

/// The error the in-memory bus reports when told to fail, of the kind it was told.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BusFault(pub ErrorKind);

impl embedded_can::Error for BusFault {
    fn kind(&self) -> ErrorKind {
        self.0
    }
}

impl core::fmt::Display for BusFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "injected bus fault: {}", self.0)
    }
}

#[cfg(feature = "std")]
impl std::error::Error for BusFault {}

impl<const N: usize> Default for MemoryBus<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> MemoryBus<N> {
    /// Empty queues.
    pub fn new() -> Self {
        MemoryBus {
            sent: Deque::new(),
            inbox: Deque::new(),
            fail_transmits: 0,
            fail_receives: 0,
            fault_kind: ErrorKind::Other,
        }
    }

    /// Motors side: the oldest frame the host sent.
    pub fn take_sent(&mut self) -> Option<MemFrame> {
        self.sent.pop_front()
    }

    /// Frames the host sent and nobody took yet.
    pub fn sent_len(&self) -> usize {
        self.sent.len()
    }

    /// Motors side: queues a frame for the host. Returns it back when the inbox is full.
    pub fn inject(&mut self, frame: MemFrame) -> Result<(), MemFrame> {
        self.inbox.push_back(frame)
    }
}

impl<const N: usize> CanBus for MemoryBus<N> {
    type Frame = MemFrame;
    type Error = BusFault;

    fn try_transmit(&mut self, frame: &MemFrame) -> Result<bool, BusFault> {
        if self.fail_transmits > 0 {
            self.fail_transmits -= 1;
            return Err(BusFault(self.fault_kind));
        }
        Ok(self.sent.push_back(*frame).is_ok())
    }

    fn try_receive(&mut self) -> Result<Option<MemFrame>, BusFault> {
        if self.fail_receives > 0 {
            self.fail_receives -= 1;
            return Err(BusFault(self.fault_kind));
        }
        Ok(self.inbox.pop_front())
    }
}

/// An in-memory bus that several handles share (feature `std`): each handle transmits into and
/// receives from the same two queues, so a second handle ([`TryCloneBus::try_clone`], the
/// dead-man's) and the motors' side (a test thread, through [`SharedMemoryBus::with`]) see one
/// bus, as two sockets on one CAN interface do.
///
/// Why a lock: the handles live on different threads. Each call holds it only for one queue
/// operation, as a kernel holds its socket's lock, never across a caller's own code.
#[cfg(feature = "std")]
#[derive(Debug, Default)]
pub struct SharedMemoryBus<const N: usize> {
    bus: std::sync::Arc<std::sync::Mutex<MemoryBus<N>>>,
}

#[cfg(feature = "std")]
impl<const N: usize> SharedMemoryBus<N> {
    /// A new bus with empty queues and one handle on it.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs `f` on the bus (the motors' side: [`MemoryBus::take_sent`], [`MemoryBus::inject`],
    /// fault injection). A handle whose holder panicked leaves the queues usable.
    pub fn with<R>(&self, f: impl FnOnce(&mut MemoryBus<N>) -> R) -> R {
        f(&mut self
            .bus
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner))
    }
}

#[cfg(feature = "std")]
impl<const N: usize> CanBus for SharedMemoryBus<N> {
    type Frame = MemFrame;
    type Error = BusFault;

    fn try_transmit(&mut self, frame: &MemFrame) -> Result<bool, BusFault> {
        self.with(|bus| bus.try_transmit(frame))
    }

    fn try_receive(&mut self) -> Result<Option<MemFrame>, BusFault> {
        self.with(|bus| bus.try_receive())
    }
}

#[cfg(feature = "std")]
impl<const N: usize> TryCloneBus for SharedMemoryBus<N> {
    fn try_clone(&self) -> Result<Self, BusFault> {
        Ok(SharedMemoryBus {
            bus: std::sync::Arc::clone(&self.bus),
        })
    }
}
