//! Forward kinematics, foot Jacobians and foot bias accelerations.
//!
//! Kinematics are computed in the *base* frame first (`b_r_body`, `b_p_body`), then rotated into
//! the world once: the mass matrix, CoM and Jacobians of a floating-base robot only depend on the
//! joint angles in base coordinates, and the base pose enters as a single rotation at the end.

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::data::Data;
use crate::model::{AxisKind, Leg, Model};
use crate::spatial::{axis_rotation, quaternion_to_matrix, skew};
use crate::{ConfigVector, NV, TangentVector};

/// Parent ← child rotation of every leg joint at `q`, and the world ← base rotation.
#[inline]
pub(crate) fn joint_rotations(model: &Model, data: &mut Data, q: &ConfigVector) {
    data.r_wb = quaternion_to_matrix(q[3], q[4], q[5], q[6]);
    for k in 0..crate::NJ {
        let joint = model.joint(k);
        let (s, c) = crate::spatial::sincos(q[7 + k]);
        data.sc[k] = (s, c);
        data.li_r[k] = match model.axis_kind[k] {
            AxisKind::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            AxisKind::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            AxisKind::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
            AxisKind::General => {
                let r = axis_rotation(&joint.axis, s, c);
                if model.placement_is_identity[k] {
                    r
                } else {
                    joint.rotation * r
                }
            }
        };
    }
}

/// `R_k·x`: joint `k`'s parent ← child rotation applied to `x`.
#[inline(always)]
pub(crate) fn rot(model: &Model, data: &Data, k: usize, x: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = data.sc[k];
    match model.axis_kind[k] {
        AxisKind::X => Vector3::new(x.x, c * x.y - s * x.z, s * x.y + c * x.z),
        AxisKind::Y => Vector3::new(c * x.x + s * x.z, x.y, c * x.z - s * x.x),
        AxisKind::Z => Vector3::new(c * x.x - s * x.y, s * x.x + c * x.y, x.z),
        AxisKind::General => data.li_r[k] * x,
    }
}

/// `R_kᵀ·x`: a parent-frame vector expressed in joint `k`'s child frame.
#[inline(always)]
pub(crate) fn rot_t(model: &Model, data: &Data, k: usize, x: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = data.sc[k];
    match model.axis_kind[k] {
        AxisKind::X => Vector3::new(x.x, c * x.y + s * x.z, c * x.z - s * x.y),
        AxisKind::Y => Vector3::new(c * x.x - s * x.z, x.y, s * x.x + c * x.z),
        AxisKind::Z => Vector3::new(c * x.x + s * x.y, c * x.y - s * x.x, x.z),
        AxisKind::General => data.li_r[k].tr_mul(x),
    }
}

/// Joint `k`'s axis in the base frame (a column of its body's rotation when axis-aligned).
#[inline(always)]
pub(crate) fn axis_in_base(model: &Model, data: &Data, k: usize) -> Vector3<f64> {
    let r = &data.b_r_body[k + 1];
    match model.axis_kind[k] {
        AxisKind::X => r.column(0).into(),
        AxisKind::Y => r.column(1).into(),
        AxisKind::Z => r.column(2).into(),
        AxisKind::General => r * model.joint(k).axis,
    }
}

/// `P·R_k`: composes a parent pose's rotation with joint `k`'s rotation.
#[inline(always)]
fn compose(model: &Model, data: &Data, k: usize, p: &Matrix3<f64>) -> Matrix3<f64> {
    let (s, c) = data.sc[k];
    let (p0, p1, p2) = (p.column(0), p.column(1), p.column(2));
    match model.axis_kind[k] {
        AxisKind::X => Matrix3::from_columns(&[p0.into(), p1 * c + p2 * s, p2 * c - p1 * s]),
        AxisKind::Y => Matrix3::from_columns(&[p0 * c - p2 * s, p1.into(), p0 * s + p2 * c]),
        AxisKind::Z => Matrix3::from_columns(&[p0 * c + p1 * s, p1 * c - p0 * s, p2.into()]),
        AxisKind::General => p * data.li_r[k],
    }
}

/// Base-frame pose of every body from the joint rotations.
#[inline]
pub(crate) fn base_frame_kinematics(model: &Model, data: &mut Data) {
    for leg in 0..crate::N_LEGS {
        let k0 = 3 * leg;
        // Hip: its parent is the base, whose base-frame pose is the identity.
        data.b_r_body[k0 + 1] = data.li_r[k0];
        data.b_p_body[k0 + 1] = model.joint(k0).translation;
        for k in k0 + 1..k0 + 3 {
            let (rp, pp) = (data.b_r_body[k], data.b_p_body[k]);
            data.b_r_body[k + 1] = compose(model, data, k, &rp);
            data.b_p_body[k + 1] = rp * model.joint(k).translation + pp;
        }
    }
}

/// Foot points in the base frame.
#[inline]
fn foot_in_base(model: &Model, data: &Data, leg: Leg) -> Vector3<f64> {
    let calf = 3 * leg.index() + 3;
    data.b_r_body[calf] * model.foot_in_calf(leg) + data.b_p_body[calf]
}

/// Forward kinematics: world and base-frame pose of every body, and the foot points.
///
/// Fills `o_r_body`, `o_p_body`, `b_r_body`, `b_p_body`, `foot_position`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &ConfigVector) {
    joint_rotations(model, data, q);
    base_frame_kinematics(model, data);
    let p = Vector3::new(q[0], q[1], q[2]);
    let r_wb = data.r_wb;
    data.o_r_body[0] = r_wb;
    data.o_p_body[0] = p;
    for b in 1..crate::model::N_BODIES {
        data.o_r_body[b] = r_wb * data.b_r_body[b];
        data.o_p_body[b] = r_wb * data.b_p_body[b] + p;
    }
    for leg in Leg::ALL {
        data.foot_position[leg.index()] = r_wb * foot_in_base(model, data, leg) + p;
    }
}

/// Foot Jacobians (world-aligned, 3 × 18 each) and foot positions.
///
/// Column blocks: base linear velocity (base frame) → `R_wb`; base angular velocity →
/// `R_wb·[−r]×` with `r` the foot in the base frame; the leg's three joints → `R_wb·(a × (r − p))`
/// with axis `a` through point `p` (base frame). Other legs' joint columns are zero.
pub fn compute_foot_jacobians(model: &Model, data: &mut Data, q: &ConfigVector) {
    joint_rotations(model, data, q);
    base_frame_kinematics(model, data);
    foot_jacobians_from_poses(model, data, q);
}

/// [`compute_foot_jacobians`] after [`joint_rotations`] and [`base_frame_kinematics`] at `q`.
#[inline]
pub(crate) fn foot_jacobians_from_poses(model: &Model, data: &mut Data, q: &ConfigVector) {
    let p = Vector3::new(q[0], q[1], q[2]);
    let r_wb = data.r_wb;
    for leg in Leg::ALL {
        let r = foot_in_base(model, data, leg);
        data.foot_position[leg.index()] = r_wb * r + p;
        let mut cols = [Vector3::zeros(); 3];
        for (c, k) in cols
            .iter_mut()
            .zip(leg.first_joint()..leg.first_joint() + 3)
        {
            let axis = axis_in_base(model, data, k);
            *c = r_wb * axis.cross(&(r - data.b_p_body[k + 1]));
        }
        let j: &mut SMatrix<f64, 3, NV> = &mut data.foot_jacobian[leg.index()];
        j.fill(0.0);
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&r_wb);
        // R·[−r]×: the base angular-velocity block.
        j.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-(r_wb * skew(&r))));
        for (i, c) in cols.iter().enumerate() {
            j.fixed_view_mut::<3, 1>(0, 6 + leg.first_joint() + i)
                .copy_from(c);
        }
    }
}

/// Foot velocities `J·v` and bias accelerations `J̇·v` (classical accelerations of the foot
/// points at zero generalized acceleration), world-aligned; also the foot positions.
///
/// Computed by the forward velocity/acceleration recursion in body frames (no Jacobian
/// derivative is formed): the foot point's classical acceleration is
/// `a + α × r + ω × (v + ω × r)` from the calf's spatial acceleration `(a, α)` and velocity `(v, ω)`.
pub fn compute_foot_bias_accelerations(
    model: &Model,
    data: &mut Data,
    q: &ConfigVector,
    v: &TangentVector,
) {
    joint_rotations(model, data, q);
    base_frame_kinematics(model, data);
    foot_bias_accelerations_from_poses(model, data, q, v);
}

/// [`compute_foot_bias_accelerations`] after [`joint_rotations`] and [`base_frame_kinematics`]
/// at `q`.
#[inline]
pub(crate) fn foot_bias_accelerations_from_poses(
    model: &Model,
    data: &mut Data,
    q: &ConfigVector,
    v: &TangentVector,
) {
    let p = Vector3::new(q[0], q[1], q[2]);
    let r_wb = data.r_wb;
    let v0 = Vector3::new(v[0], v[1], v[2]);
    let w0 = Vector3::new(v[3], v[4], v[5]);
    for leg in Leg::ALL {
        let (mut vp, mut wp) = (v0, w0);
        let (mut ap, mut alp) = (Vector3::zeros(), Vector3::zeros());
        for k in leg.first_joint()..leg.first_joint() + 3 {
            let joint = model.joint(k);
            let s_qd = joint.axis * v[6 + k];
            let vc = rot_t(model, data, k, &(vp + wp.cross(&joint.translation)));
            let wc = rot_t(model, data, k, &wp) + s_qd;
            ap = rot_t(model, data, k, &(ap + alp.cross(&joint.translation))) + vc.cross(&s_qd);
            alp = rot_t(model, data, k, &alp) + wc.cross(&s_qd);
            vp = vc;
            wp = wc;
        }
        let r = model.foot_in_calf(leg);
        let v_point = vp + wp.cross(&r);
        let a_point = ap + alp.cross(&r) + wp.cross(&v_point);
        let o_r_calf = r_wb * data.b_r_body[3 * leg.index() + 3];
        data.foot_velocity[leg.index()] = o_r_calf * v_point;
        data.foot_bias_acceleration[leg.index()] = o_r_calf * a_point;
        data.foot_position[leg.index()] = r_wb * foot_in_base(model, data, leg) + p;
    }
}

/// Leg inverse kinematics: moves the joint angles of `q` (base pose kept) so that every foot point
/// reaches `feet` (world), by Newton steps on each leg's 3×3 block of the foot Jacobian, at most
/// `max_iterations` of them, stopping once the largest foot error measured before a step is below
/// `tolerance_m`. Returns that last measured error (m), or `None` (with `q` partly moved) when a
/// leg's Jacobian is singular (a straight knee). Leaves `data` at the final `q`'s foot Jacobians.
pub fn solve_feet_positions(
    model: &Model,
    data: &mut Data,
    q: &mut ConfigVector,
    feet: &[Vector3<f64>; crate::N_LEGS],
    max_iterations: usize,
    tolerance_m: f64,
) -> Option<f64> {
    let mut worst = f64::INFINITY;
    for _ in 0..max_iterations {
        compute_foot_jacobians(model, data, q);
        worst = 0.0;
        for leg in 0..crate::N_LEGS {
            let err = feet[leg] - data.foot_position[leg];
            worst = worst.max(err.norm());
            let j_leg = data.foot_jacobian[leg].fixed_view::<3, 3>(0, 6 + 3 * leg);
            let step = j_leg.try_inverse()? * err;
            for k in 0..3 {
                q[7 + 3 * leg + k] += step[k];
            }
        }
        if worst < tolerance_m {
            break;
        }
    }
    compute_foot_jacobians(model, data, q);
    Some(worst)
}

/// The joint rates of `v` (its base twist kept) that give every foot point its world velocity
/// `foot_velocities` at `q`: q̇_leg = J_leg⁻¹ (ṗ_foot − J_base·v_base). Needs `data` to hold
/// `q`'s foot Jacobians (as [`solve_feet_positions`] leaves it); `None` when a leg is singular.
pub fn solve_feet_velocities(
    data: &Data,
    v: &mut TangentVector,
    foot_velocities: &[Vector3<f64>; crate::N_LEGS],
) -> Option<()> {
    for leg in 0..crate::N_LEGS {
        let jac = &data.foot_jacobian[leg];
        let from_base = jac.fixed_view::<3, 6>(0, 0) * v.fixed_rows::<6>(0);
        let rates = jac.fixed_view::<3, 3>(0, 6 + 3 * leg).try_inverse()?
            * (foot_velocities[leg] - from_base);
        for k in 0..3 {
            v[6 + 3 * leg + k] = rates[k];
        }
    }
    Some(())
}
