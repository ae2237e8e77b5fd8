//! [`Data`]: every result and scratch buffer of the algorithms, sized once.
//!
//! Why one struct with public result fields (as Pinocchio's `Data`): the controller calls several
//! algorithms per tick on the same configuration and reads their results in place, without
//! copies or allocation. Each field's doc says which function fills it.

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::model::{Model, N_BODIES};
use crate::{N_LEGS, NJ, NV, TangentVector};

/// Results and work buffers of the rigid-body algorithms for one [`Model`].
#[derive(Clone, Debug)]
pub struct Data {
    /// Joint-space mass matrix M(q) (18 × 18, symmetric, both triangles filled). Filled by [`crate::crba`].
    pub m: SMatrix<f64, NV, NV>,
    /// Nonlinear effects C(q, v)·v + g(q). Filled by [`crate::nonlinear_effects`].
    pub nle: TangentVector,
    /// Generalized gravity g(q). Filled by [`crate::compute_generalized_gravity`].
    pub g: TangentVector,
    /// Inverse dynamics τ = M(q)·a + C(q, v)·v + g(q) (base rows: the wrench on the base, base frame,
    /// force then torque). Filled by [`crate::rnea`].
    pub tau: TangentVector,
    /// Foot points (foot-sphere centres) in the world frame, m. Filled by
    /// [`crate::forward_kinematics`], [`crate::compute_foot_jacobians`] and
    /// [`crate::compute_foot_bias_accelerations`].
    pub foot_position: [Vector3<f64>; N_LEGS],
    /// Foot-point velocities in the world frame, m/s (`J·v`). Filled by
    /// [`crate::compute_foot_bias_accelerations`].
    pub foot_velocity: [Vector3<f64>; N_LEGS],
    /// Foot Jacobians (3 × 18): map `v` to the foot point's velocity, world-aligned. Filled by
    /// [`crate::compute_foot_jacobians`].
    pub foot_jacobian: [SMatrix<f64, 3, NV>; N_LEGS],
    /// `J̇·v`: the foot point's classical acceleration at zero generalized acceleration,
    /// world-aligned, m/s². Filled by [`crate::compute_foot_bias_accelerations`].
    pub foot_bias_acceleration: [Vector3<f64>; N_LEGS],
    /// Centre of mass in the world frame, m. Filled by [`crate::center_of_mass`],
    /// [`crate::jacobian_center_of_mass`], [`crate::compute_centroidal_momentum_matrix`].
    pub com: Vector3<f64>,
    /// CoM Jacobian (3 × 18): maps `v` to the CoM velocity in the world frame. Filled by
    /// [`crate::jacobian_center_of_mass`].
    pub com_jacobian: SMatrix<f64, 3, NV>,
    /// Centroidal momentum matrix A_g (6 × 18): maps `v` to the momentum about the CoM in
    /// world-aligned axes, linear rows first (Pinocchio's `ccrba`). Filled by
    /// [`crate::compute_centroidal_momentum_matrix`].
    pub centroidal_momentum_matrix: SMatrix<f64, 6, NV>,
    /// World ← body rotation of every body (0 = base). Filled by [`crate::forward_kinematics`].
    pub o_r_body: [Matrix3<f64>; N_BODIES],
    /// Body origins in the world frame, m. Filled by [`crate::forward_kinematics`].
    pub o_p_body: [Vector3<f64>; N_BODIES],
    /// Base ← body rotation of every body. Filled by [`crate::forward_kinematics`], the foot
    /// Jacobian and bias-acceleration functions, [`crate::crba`] and the three CoM/centroidal
    /// functions; not by [`crate::rnea`], [`crate::nonlinear_effects`] or
    /// [`crate::compute_generalized_gravity`], whose recursion works body to body.
    pub b_r_body: [Matrix3<f64>; N_BODIES],
    /// Body origins in the base frame, m. Filled by the same functions as [`Data::b_r_body`].
    pub b_p_body: [Vector3<f64>; N_BODIES],

    // Work buffers.
    pub(crate) r_wb: Matrix3<f64>,
    pub(crate) li_r: [Matrix3<f64>; NJ],
    /// `(sin q, cos q)` of every joint, for the axis-aligned fast paths.
    pub(crate) sc: [(f64, f64); NJ],
    pub(crate) f_lin: [Vector3<f64>; N_BODIES],
    pub(crate) f_ang: [Vector3<f64>; N_BODIES],
    /// Composite (subtree) inertias in the base frame: mass, first moment, inertia about the base origin.
    pub(crate) c_mass: [f64; N_BODIES],
    pub(crate) c_h: [Vector3<f64>; N_BODIES],
    pub(crate) c_i: [Matrix3<f64>; N_BODIES],
    /// Joint motion subspaces in the base frame (velocity at the base origin, angular velocity).
    pub(crate) s_lin: [Vector3<f64>; NJ],
    pub(crate) s_ang: [Vector3<f64>; NJ],
}

impl Data {
    /// Buffers for `model`, all zero (identity rotations).
    pub fn new(_model: &Model) -> Data {
        let z = Vector3::zeros();
        let i = Matrix3::identity();
        Data {
            m: SMatrix::zeros(),
            nle: TangentVector::zeros(),
            g: TangentVector::zeros(),
            tau: TangentVector::zeros(),
            foot_position: [z; N_LEGS],
            foot_velocity: [z; N_LEGS],
            foot_jacobian: [SMatrix::zeros(); N_LEGS],
            foot_bias_acceleration: [z; N_LEGS],
            com: z,
            com_jacobian: SMatrix::zeros(),
            centroidal_momentum_matrix: SMatrix::zeros(),
            o_r_body: [i; N_BODIES],
            o_p_body: [z; N_BODIES],
            b_r_body: [i; N_BODIES],
            b_p_body: [z; N_BODIES],
            r_wb: i,
            li_r: [i; NJ],
            sc: [(0.0, 1.0); NJ],
            f_lin: [z; N_BODIES],
            f_ang: [z; N_BODIES],
            c_mass: [0.0; N_BODIES],
            c_h: [z; N_BODIES],
            c_i: [Matrix3::zeros(); N_BODIES],
            s_lin: [z; NJ],
            s_ang: [z; NJ],
        }
    }
}
