//! The plan's joint motion of stance legs made consistent with their contact.
//!
//! A stance foot does not move, so a stance leg's joint rates and accelerations follow from the
//! base's: J_{i,b} v_b + J_{i,j} q̇_i = 0 and J_{i,b} ν̈_b + J_{i,j} q̈_i + J̇_i v = 0, with J_{i,j}
//! the leg's 3 x 3 block of the foot Jacobian. The plan's own values for them are finite
//! differences and interval-held inputs of the local MPC, which models contact per interval
//! while the schedule switches exactly; around a touchdown or a lift-off they can belong to the
//! swing (measured on a Go1 trotting: stance joint rates off by 1.5 rad/s and accelerations by
//! 165 rad/s² in the double-support phase). The WBC's tracking error and its CLF then demanded
//! base motion to match them. The cheapest way to shrink ‖μ‖² was to let the base drop: μ_z
//! reached −12 m/s² and every foot force fell to its 5 N minimum. The CLF's slack rose to
//! 7–15 m/s² in every double support. A stance leg's joint motion is not the plan's to
//! choose: the base motion and the contact fix it. The base rows, the swing legs and
//! (near-)singular stance legs keep the plan's values.

use nalgebra::{Matrix3, SMatrix, Vector3};
use quad_model::{Data, N_LEGS, TangentVector};

/// The joint rates (or accelerations) of stance leg `leg` that give its foot `rhs` beyond what
/// the base part of the motion gives: J_{i,j} x = rhs, with J_{i,j} the leg's 3 x 3 block of the
/// foot Jacobian in `data`. `None` for a (near-)singular leg (straight knee), whose joint rates
/// would be huge.
pub(crate) fn stance_leg_joint_rates(
    data: &Data,
    leg: usize,
    rhs: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let j_leg: Matrix3<f64> = data.foot_jacobian[leg]
        .fixed_view::<3, 3>(0, 6 + 3 * leg)
        .into_owned();
    let det = j_leg.determinant();
    let scale = j_leg.amax().max(f64::MIN_POSITIVE);
    if det.abs() <= 1e-6 * scale * scale * scale {
        return None;
    }
    j_leg.try_inverse().map(|inv| inv * rhs)
}

/// The base block J_{i,b} (3 x 6) of leg `leg`'s foot Jacobian.
fn base_block(data: &Data, leg: usize) -> SMatrix<f64, 3, 6> {
    data.foot_jacobian[leg]
        .fixed_view::<3, 6>(0, 0)
        .into_owned()
}

/// `v_opt` with the joint rows of every stance leg replaced by the rates that keep its foot
/// still under the plan's base twist at the state in `data` (after
/// `quad_model::compute_foot_jacobians`): J_{i,j} q̇_i = −J_{i,b} v_b.
pub fn stance_consistent_velocity(
    data: &Data,
    contact: &[bool; N_LEGS],
    v_opt: &TangentVector,
) -> TangentVector {
    let mut v = *v_opt;
    let base = v_opt.fixed_rows::<6>(0).into_owned();
    for (i, stance) in contact.iter().enumerate() {
        if *stance && let Some(qd) = stance_leg_joint_rates(data, i, &-(base_block(data, i) * base))
        {
            v.fixed_rows_mut::<3>(6 + 3 * i).copy_from(&qd);
        }
    }
    v
}

/// `vdot` with the joint rows of every stance leg replaced by the accelerations that keep its
/// foot still under the base rows of `vdot` at the state in `data` (after the foot Jacobians and
/// `quad_model::compute_foot_bias_accelerations`): J_{i,j} q̈_i = −(J_{i,b} ν̈_b + J̇_i v), so
/// J_i ν̈ + J̇_i v = 0.
pub fn stance_consistent_acceleration(
    data: &Data,
    contact: &[bool; N_LEGS],
    vdot: &TangentVector,
) -> TangentVector {
    let mut out = *vdot;
    let base = vdot.fixed_rows::<6>(0).into_owned();
    for (i, stance) in contact.iter().enumerate() {
        if !stance {
            continue;
        }
        let rhs = -(base_block(data, i) * base + data.foot_bias_acceleration[i]);
        if let Some(qdd) = stance_leg_joint_rates(data, i, &rhs) {
            out.fixed_rows_mut::<3>(6 + 3 * i).copy_from(&qdd);
        }
    }
    out
}
