#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod controller;
pub mod estimated;

pub use controller::{
    ControllerCounters, ControllerError, RobotController, StateSource, TickError,
};
pub use estimated::EstimatedState;
