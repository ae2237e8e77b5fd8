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
//!
//! ```
//! use local_mpc::footsteps::{FootstepInput, FootstepPlanner};
//! use local_mpc::mpc::state_from_pinocchio;
//! use local_mpc::nalgebra::{SVector, Vector3};
//! use local_mpc::{LocalMpc, LocalMpcSettings, RobotTarget, UpdateStatus};
//! use terrain::{FootholdSettings, GaitParams, GaitSchedule, SafeRegions, SwingSettings, TerrainBox};
//!
//! let model = quad_model::Model::go1();
//! let mut mpc = LocalMpc::new(&model, LocalMpcSettings::default()).unwrap();
//! let floor = TerrainBox::from_bounds(-5.0, 5.0, -5.0, 5.0, -0.5, 0.0);
//! let regions = SafeRegions::from_boxes(&[floor], 0.02).unwrap();
//! let mut footsteps =
//!     FootstepPlanner::new(regions, FootholdSettings::default(), SwingSettings::default()).unwrap();
//! let gait = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.6)).unwrap();
//!
//! // Measured state (Pinocchio q, v) and the robot's share of the payload plan.
//! let q = model.standing_configuration(0.28);
//! let x = state_from_pinocchio(&q, &SVector::zeros(), 0.0);
//! let p0 = Vector3::new(q[0], q[1], q[2]);
//! let target = |t: f64| RobotTarget {
//!     p: p0 + Vector3::new(0.2 * t, 0.0, 0.0),
//!     theta: Vector3::zeros(),
//!     v: Vector3::new(0.2, 0.0, 0.0),
//!     omega: Vector3::zeros(),
//! };
//! let kin = mpc.leg_kinematics(&x.fixed_rows::<12>(12).into_owned());
//! let feet: [Vector3<f64>; 4] = core::array::from_fn(|i| p0 + kin.h[i]);
//! let input = FootstepInput {
//!     t_now_s: 0.0,
//!     horizon_s: 3.0,
//!     feet: &feet,
//!     v: Vector3::zeros(),
//!     v_des: target(0.0).v,
//!     z_des_m: 0.28,
//! };
//! let hip = |leg: usize, t: f64| target(t).p + model.hip_position(quad_model::Leg::ALL[leg]);
//! let contacts = footsteps.plan(&gait, &input, hip).unwrap();
//!
//! let info = mpc.update(0.0, &x, &target, &contacts);
//! assert_eq!(info.status, UpdateStatus::Solved);
//! // What the whole-body controller tracks 1.25 ms later.
//! let reference = mpc.plan().unwrap().sample(0.00125);
//! assert!(reference.contact.iter().all(|c| *c));
//! ```
#![warn(missing_docs)]
// Index loops over legs and nodes mirror the equations (leg i, node k) across several arrays.
#![allow(clippy::needless_range_loop)]

pub mod contact;
pub mod dynamics;
#[cfg(feature = "fixtures")]
pub mod fixtures;
pub mod footsteps;
pub mod guide;
pub mod kinematics;
pub mod layout;
pub mod mpc;
pub mod plan;
pub mod planner;
pub mod rotation;
pub mod route;
pub mod target;

/// The linear-algebra crate of the public API (so dependents need not pin it themselves).
pub use nalgebra;

pub use contact::{ContactPlan, Swing, Touchdown};
pub use dynamics::{ReducedInput, RigidBodyParams, StateVector};
pub use mpc::{LocalMpc, LocalMpcError, LocalMpcSettings, UpdateInfo, UpdateStatus};
pub use plan::{LocalPlan, PlannedTouchdown};
/// The plan message and the per-tick sample, shared with the firmware.
pub use robot_plan::{self, PlanMessage, PlanSample};
pub use target::{RobotTarget, robot_target, robot_targets};
