//! Global team MPC (paper §III-A): plans the payload's safe trajectory `x_b^des[t, t+T]` that every
//! robot's local MPC follows, keeping the payload and both robots clear of obstacles.
//!
//! * [`team`]: the contract types the local MPC consumes ([`TeamGeometry`], [`PayloadState`],
//!   [`PayloadTrajectory`] with `sample(t)`).
//! * [`dynamics`]: the payload's rigid-body model, its unit-quaternion-preserving discretization
//!   and the 12-dimensional error-state Jacobians.
//! * [`obstacles`]: spheres (the paper), boxes and bars as signed distances; the team's
//!   collision bodies (payload and robot spheres, the rod's capsule).
//! * [`reference`](mod@reference): the reference from the user's target and the terrain height
//!   (flat ground, any `Fn(x, y)`, or `terrain::HeightMap`, the planner's one height-map type).
//! * [`route`]: the A* route around what the team can neither pass under nor over, which the
//!   reference follows instead of the straight line (no barrier local minimum in front of an
//!   obstacle), with `Unreachable` and stall reports.
//! * [`mpc`]: the SQP with real-time iteration, hard barriers, and the report of every violation.
//! * [`qp`]: the QP backend (`ocp_qp`'s Riccati interior point; Clarabel as an option).
//!
//! Why an SQP with hard constraints rather than the authors' soft penalties: a penalty trades
//! collision against tracking, so a heavy payload or a tight corridor can buy a collision with
//! a small cost; hard rows make every QP step collision-free (for convex obstacles the linearized
//! barrier under-estimates the true one) and whatever still fails is listed, not averaged away.
//!
//! ```
//! use global_mpc::nalgebra::{UnitQuaternion, Vector2, Vector3};
//! use global_mpc::{
//!     FlatGround, GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle, PayloadInertia, PayloadState,
//!     Target, TeamGeometry,
//! };
//! let geometry = TeamGeometry::symmetric(1.0, 0.0); // 1 m rod at the robots' base height
//! let inertia = PayloadInertia::rod_with_point_payload(5.0, 1.0, 2.0);
//! let wall = Obstacle::box_from_corners(Vector3::new(1.0, -3.0, 0.55), Vector3::new(1.3, 3.0, 1.5));
//! let mut settings = GlobalMpcSettings::default();
//! settings.reference.nominal_height_m = 0.5;
//! let mut mpc = GlobalMpc::new(settings, inertia, geometry, &[wall]).unwrap();
//! mpc.set_target(Target { position_xy: Vector2::new(3.0, 0.0), yaw_rad: 0.0 });
//! let x0 = PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.5), UnitQuaternion::identity());
//! let report = mpc.update(0.0, &x0, &FlatGround(0.0));
//! assert_eq!(report.status, MpcStatus::Solved, "{:?}", report.violations);
//! let plan = mpc.trajectory(); // x_b^des[t, t + 5 s]
//! let robot_0_in_2_s = plan.robot_position(mpc.geometry(), 0, 2.0).unwrap();
//! assert!(robot_0_in_2_s.z <= 0.6);
//! ```
#![warn(missing_docs)]

/// The linear-algebra crate of the public API, so users need not pin a matching version.
pub use nalgebra;

pub mod dynamics;
pub mod mpc;
pub mod obstacles;
pub mod qp;
pub mod reference;
pub mod route;
pub mod team;

pub use dynamics::PayloadInertia;
pub use mpc::{
    BarrierForm, BodySphere, ConstraintId, GlobalMpc, GlobalMpcError, GlobalMpcSettings,
    MAX_T_NOW_S, MpcStatus, PlanRejection, UpdateReport, Violation,
};
pub use obstacles::{Body, CollisionSphere, Obstacle};
pub use qp::{QpBackend, QpStatus};
pub use reference::{FlatGround, ReferenceSettings, Target, TerrainHeight};
pub use route::{RouteSettings, RouteStatus};
pub use team::{
    N_ROBOTS, PayloadState, PayloadTrajectory, TeamGeometry, payload_from_robots, rod_yaw,
};
