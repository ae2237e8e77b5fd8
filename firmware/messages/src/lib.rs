#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod link;
mod types;

pub use types::*;

/// Service name of robot `robot`'s plan (local MPC → firmware).
pub fn plan_service(robot: u32) -> String {
    format!("mra/robot/{robot}/plan")
}

/// Service name of robot `robot`'s state (firmware → planners).
pub fn state_service(robot: u32) -> String {
    format!("mra/robot/{robot}/state")
}

/// Service name of robot `robot`'s diagnostics (firmware → anyone).
pub fn diagnostics_service(robot: u32) -> String {
    format!("mra/robot/{robot}/diagnostics")
}

/// Service name of the plan of the team whose robot 0 is robot `first_robot` (global MPC →
/// local planners and observers). Keyed by a robot index, as the robots' own services are, so
/// that two teams (or two test runs) on one machine never share a plan.
pub fn team_plan_service(first_robot: u32) -> String {
    format!("mra/team/{first_robot}/plan")
}

/// The clock of every [`Header::stamp_ns`], of the firmware's samples and of every plan time:
/// the machine's `CLOCK_MONOTONIC` (`hal::clock`).
pub use hal::clock::monotonic_ns;
