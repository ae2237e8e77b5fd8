//! Per-robot local MPC (paper §III-B): follows the robot's share of the payload plan over a 3 s
//! horizon with a 24-state floating-base model, honouring friction cones, the contact schedule,
//! swing-foot heights and the safe touchdown regions; solved by SQP with real-time iteration on
//! the shared structure-exploiting OCP solver.
//!
//! Pipeline of one update ([`LocalMpc::update`]): robot target from the payload plan
//! ([`target`]) → contact plan from the gait and the footholds ([`contact`]) → linearize the
//! prediction model ([`dynamics`]) at the shifted previous plan → one QP → the plan the
//! whole-body controller samples ([`LocalPlan::sample`]).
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
