//! Unitree quadruped models (A1, Go1, Aliengo) and allocation-free rigid-body dynamics: RNEA,
//! CRBA, foot Jacobians and `J̇·v`, centre of mass, its Jacobian and the centroidal momentum
//! matrix. `#![no_std]`, no `alloc`, fixed-size nalgebra types; results agree with Pinocchio 4.1
//! to 1e-9 (see `tests/pinocchio_reference.rs`).
//!
//! # Floating-base convention (used by every crate of the project)
//!
//! The generalized coordinates are Pinocchio's free-flyer ones:
//!
//! | vector | size | layout |
//! |---|---|---|
//! | [`ConfigVector`] `q` | 19 | base position in the **world** frame (3), base orientation quaternion **(x, y, z, w)** (4), joint angles (12) |
//! | [`TangentVector`] `v` | 18 | base linear velocity **in the base frame** (3), base angular velocity **in the base frame** (3), joint velocities (12) |
//!
//! * Joints and legs are in **Unitree's motor order**: legs FR, FL, RR, RL ([`Leg`]); in each leg
//!   hip (abduction), thigh, calf; joint index `3·leg + joint`, so `q[7 + 3·leg + joint]` and
//!   `v[6 + 3·leg + joint]`. (Pinocchio orders a URDF's joints by its tree, FL, FR, RL, RR for
//!   these robots; the reference tests permute.)
//! * Body index 0 is the base, body `1 + 3·leg + joint` is the link moved by that joint.
//! * The base rows of τ (from [`rnea`]) are the wrench on the base in the base frame, force
//!   then torque, matching `v`'s layout.
//! * Foot Jacobians, foot velocities, `J̇·v`, the CoM, its Jacobian and the centroidal momentum
//!   are expressed in **world-aligned** axes (`LOCAL_WORLD_ALIGNED` in Pinocchio's terms).
//! * The foot point is the centre of the foot sphere (the URDF foot link's origin); the ground
//!   contact lies [`Model::foot_radius`] below it. Planners, footholds and the plan message work
//!   with the contact point (it lies on the terrain they plan on); every crossing between the two
//!   goes through [`contact_point_from_foot_centre`] and [`foot_centre_from_contact_point`].
//! * SI units throughout; gravity (0, 0, −9.81) m/s² in the world frame.
//!
//! # Model and data
//!
//! [`Model`] never changes once built (built-in: [`Model::go1`], [`Model::a1`],
//! [`Model::aliengo`]; from URDF text with the `urdf` feature). [`Data::new`] sizes every
//! result and scratch buffer once; every algorithm takes `(model, data, q, …)`, recomputes the
//! kinematics it needs from `q` (so calls never depend on each other's order), writes its result
//! into `data` and returns a reference to it.
//!
//! The algorithms never panic and never allocate (tests/allocation.rs counts). They do not
//! validate `q`/`v` (a per-call check would tax every caller): finite inputs with a unit
//! quaternion give finite results, so real-time callers check their state once per tick with
//! [`is_valid_configuration`] and `is_finite` on `v`.
//!
//! ```
//! use quad_model::{Data, Model, TangentVector, crba, rnea};
//! let model = Model::go1();
//! let mut data = Data::new(&model);
//! let q = model.standing_configuration(0.30);
//! let m = *crba(&model, &mut data, &q);
//! let tau = *rnea(&model, &mut data, &q, &TangentVector::zeros(), &TangentVector::zeros());
//! assert!((m[(0, 0)] - model.total_mass()).abs() < 1e-12);
//! // Standing still, the base must be held up by exactly its weight.
//! assert!((tau[2] - model.total_mass() * 9.81).abs() < 1e-9);
//! ```
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

mod builtin;
mod centroidal;
mod data;
pub mod description;
mod dynamics;
mod kind;
mod kinematics;
mod lie;
mod model;
pub mod spatial;
#[cfg(feature = "urdf")]
mod urdf;

pub use centroidal::{center_of_mass, compute_centroidal_momentum_matrix, jacobian_center_of_mass};
pub use data::Data;
pub use dynamics::{compute_all_terms, compute_generalized_gravity, crba, nonlinear_effects, rnea};
pub use kind::RobotKind;
pub use kinematics::{
    compute_foot_bias_accelerations, compute_foot_jacobians, forward_kinematics,
    solve_feet_positions, solve_feet_velocities,
};
pub use lie::{difference, integrate};
pub use model::{
    BodyCollision, BodyInertia, JointLimits, JointPlacement, Leg, MAX_COLLISIONS, Model,
    ModelError, N_BODIES, is_valid_configuration,
};

/// The ground contact point of a foot whose sphere centre (the model's foot point) is
/// `p_centre`: `foot_radius_m` below it along the vertical, the lowest point of the sphere,
/// which is where it touches the horizontal bar tops and floors the planners plan on. `p_centre`
/// and the result are in the same frame, whose z axis is taken as the vertical (world z; the
/// local MPC applies it in the base frame, the same while the base is level).
pub fn contact_point_from_foot_centre(
    p_centre: &nalgebra::Vector3<f64>,
    foot_radius_m: f64,
) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(p_centre.x, p_centre.y, p_centre.z - foot_radius_m)
}

/// The foot-sphere centre (the model's foot point) of a foot touching at `p_contact`: the
/// inverse of [`contact_point_from_foot_centre`].
pub fn foot_centre_from_contact_point(
    p_contact: &nalgebra::Vector3<f64>,
    foot_radius_m: f64,
) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(p_contact.x, p_contact.y, p_contact.z + foot_radius_m)
}

/// Size of the configuration vector `q`.
pub const NQ: usize = 19;
/// Size of the tangent (velocity) vector `v`.
pub const NV: usize = 18;
/// Number of actuated joints.
pub const NJ: usize = 12;
/// Legs of a quadruped, in Unitree's order FR, FL, RR, RL.
pub const N_LEGS: usize = 4;

/// `q` = [base position, world (3) | quaternion x, y, z, w (4) | joint angles (12)].
pub type ConfigVector = nalgebra::SVector<f64, NQ>;
/// `v` = [base linear velocity, base frame (3) | base angular velocity, base frame (3) | joint velocities (12)].
pub type TangentVector = nalgebra::SVector<f64, NV>;
