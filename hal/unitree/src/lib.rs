//! Unitree legged_sdk low-level UDP: the Go1 (3.8.x) and A1 (3.3.x) wire formats and a
//! non-blocking UDP backend implementing [`hal::Hal`].
//!
//! The codec ([`wire`], [`crc`], [`convert`]) is `no_std` and allocation-free, and implements
//! both directions: the host encodes LowCmd and decodes LowState; a (simulated) robot decodes
//! LowCmd and encodes LowState with the same functions, so a simulator served over loopback is
//! checked by exactly the bytes a real robot would see. The UDP backend (feature `std`, on by
//! default) lives in [`udp`].
//!
//! Every wire constant names its source next to its definition (legged_sdk headers, the
//! disassembled `refineCmd`/`refineState`/`crc32` of the shipped library, free-dog-sdk).
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

pub mod convert;
pub mod crc;
#[cfg(feature = "std")]
pub mod udp;
pub mod wire;

pub use convert::{LowCmdReceiver, LowStateReceiver, ReceiveError, RxCounters};
pub use wire::{
    CodecError, LowCmd, LowState, MAX_LOW_CMD_LEN, MAX_LOW_STATE_LEN, Robot, decode_low_cmd,
    decode_low_state, encode_low_cmd, encode_low_state,
};
