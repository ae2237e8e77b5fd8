#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod config;
pub mod controller;
pub mod estimated;
pub mod node;
pub mod rt;
pub mod run;
pub mod standing;

pub use controller::{
    ControllerCounters, ControllerError, RobotController, StageNs, StateSource, TickError, Tracking,
};
pub use estimated::EstimatedState;
