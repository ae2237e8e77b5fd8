#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod args;
pub mod global;
pub mod local;
pub mod team;
