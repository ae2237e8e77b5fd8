//! Global team MPC (paper §III-A): plans the payload's safe trajectory `x_b^des[t, t+T]` that every
//! robot's local MPC follows, keeping the payload and both robots clear of obstacles.
#![warn(missing_docs)]

/// The linear-algebra crate of the public API, so users need not pin a matching version.
pub use nalgebra;

pub mod dynamics;
pub mod mpc;
pub mod obstacles;
pub mod qp;
pub mod reference;
pub mod team;

pub use dynamics::PayloadInertia;
pub use mpc::{
    BarrierForm, ConstraintId, GlobalMpc, GlobalMpcError, GlobalMpcSettings, MpcStatus,
    RobotSphere, UpdateReport, Violation,
};
pub use obstacles::{Body, CollisionSphere, Obstacle};
pub use qp::{QpBackend, QpStatus};
pub use reference::{FlatGround, HeightGrid, ReferenceSettings, Target, TerrainHeight};
pub use team::{N_ROBOTS, PayloadState, PayloadTrajectory, TeamGeometry};
