//! MIT-mode CAN motors (Ben Katz firmware, CubeMars AK series) behind [`hal::Hal`].
//!
//! - [`mit`]: the frame codec, generic over embedded-can's `Frame`, `no_std`, no allocation,
//!   with per-motor value ranges (AK80-9 and friends).
//! - [`bus`]: the two-method bus trait the backend drives, an in-memory bus for tests and its
//!   shared form (feature `std`) for a second sender.
//! - [`backend`]: [`backend::CanHal`], 12 motors over up to `NB` buses.
//! - [`socket`] (feature `socketcan`, Linux): SocketCAN buses via the socketcan crate.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

pub mod backend;
pub mod bus;
pub mod mit;
#[cfg(feature = "socketcan")]
pub mod socket;

pub use backend::{
    CanCommandSink, CanConfig, CanConfigError, CanError, CanHal, MotorMap, bus_error_kind,
};
#[cfg(feature = "std")]
pub use bus::SharedMemoryBus;
pub use bus::{BusFault, CanBus, MemFrame, MemoryBus, TryCloneBus};
pub use mit::{MitError, MotorRanges};
