//! Per-robot local MPC: 24-state floating-base SQP with real-time iteration.
#![warn(missing_docs)]

pub mod dynamics;
pub mod layout;
pub mod rotation;
