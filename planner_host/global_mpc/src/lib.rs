//! Global team MPC (paper §III-A): plans the payload's safe trajectory `x_b^des[t, t+T]` that every
//! robot's local MPC follows, keeping the payload and both robots clear of obstacles.
#![warn(missing_docs)]

pub mod team;

pub use team::{N_ROBOTS, PayloadState, PayloadTrajectory, TeamGeometry};
