//! Per-robot local MPC (paper §III-B): follows the robot's share of the payload plan over a 3 s
//! horizon with a 24-state floating-base model, honouring friction cones, the contact schedule,
//! swing-foot heights and the safe touchdown regions; solved by SQP with real-time iteration on
//! the shared structure-exploiting OCP solver.
//!
//! Pipeline of one update ([`LocalMpc::update`]): robot target from the payload plan
//! ([`target`]) → contact plan from the gait and the footholds ([`contact`]) → linearize the
//! prediction model ([`dynamics`]) at the shifted previous plan → one QP → the plan the
//! whole-body controller samples ([`LocalPlan::sample`]).
//!
//! Modelling choices (paper: "floating-base dynamics, leg inertia neglected"):
//! - orientation `Θ` as ZYX Euler angles with world-frame `ω` (yaw unwrapped; pitch stays far
//!   from ±π/2 while walking), whole-body mass and composite inertia lumped on the base;
//! - the QP input is reduced to 12 (per leg: the force in stance, the joint velocities in swing);
//!   the other half of `u_r = [F, q̇_j]` is exact: zero swing forces, and stance joint velocities
//!   from the stationary-foot condition through the leg Jacobian ([`dynamics`]);
//! - friction pyramids use the world z axis as the contact normal (the safe regions are
//!   horizontal bar tops and floors);
//! - a non-uniform grid (fine 25 ms intervals first, even coarse ones to 3 s), each interval with
//!   the contact mode at its midpoint; the swing height is a ±1 cm band around the terrain's
//!   swing path, the touchdown node is held inside the foothold's region by its half-planes.
#![warn(missing_docs)]
// Index loops over legs and nodes mirror the equations (leg i, node k) across several arrays.
#![allow(clippy::needless_range_loop)]

pub mod contact;
pub mod dynamics;
pub mod footsteps;
pub mod kinematics;
pub mod layout;
pub mod mpc;
pub mod plan;
pub mod rotation;
pub mod target;

/// The linear-algebra crate of the public API (so dependents need not pin it themselves).
pub use nalgebra;

pub use contact::{ContactPlan, Swing, SwingPath, Touchdown};
pub use dynamics::{ReducedInput, RigidBodyParams, StateVector};
pub use mpc::{LocalMpc, LocalMpcError, LocalMpcSettings, UpdateInfo, UpdateStatus};
pub use plan::{LocalPlan, PlanSample, PlannedTouchdown};
pub use target::{RobotTarget, robot_target, robot_targets};
