//! Inverse dynamics (RNEA) and the joint-space mass matrix (CRBA).
//!
//! RNEA runs Featherstone's recursion in body frames (spatial velocities and accelerations as
//! linear/angular 3-vector pairs, force then torque for wrenches), unrolled over 4 legs × 3
//! joints. Gravity enters as a fictitious upward acceleration of the base, as in Pinocchio.
//!
//! CRBA works in the *base* frame instead: every body's inertia is expressed once about the base
//! origin, composite inertias are plain sums down each leg, and each entry of M is a dot product
//! of a joint's motion subspace with a composite momentum. For a floating base this is the same
//! matrix Pinocchio returns (base velocity in the base frame) at a fraction of the cost, because
//! the legs are independent: M's joint block is block-diagonal over legs.

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::data::Data;
use crate::kinematics::{
    axis_in_base, base_frame_kinematics, foot_bias_accelerations_from_poses,
    foot_jacobians_from_poses, joint_rotations, rot, rot_t,
};
use crate::model::Model;
use crate::spatial::skew;
use crate::{ConfigVector, N_LEGS, NV, TangentVector};

/// Momentum `I·(v, ω)` of body `b` from its inertia about its own origin: (m·v + ω × h, I_O·ω + h × v).
#[inline(always)]
fn inertia_times(
    model: &Model,
    b: usize,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let m = model.body(b).mass;
    let h = &model.first_moment[b];
    (v * m + w.cross(h), model.inertia_origin[b] * w + h.cross(v))
}

/// Wrench of body `b` for spatial acceleration `(a, α)` at spatial velocity `(v, ω)`:
/// `I·a + (v, ω) ×* I·(v, ω)`.
#[inline(always)]
fn body_wrench(
    model: &Model,
    b: usize,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
    a: &Vector3<f64>,
    alpha: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (fa, na) = inertia_times(model, b, a, alpha);
    let (fv, nv) = inertia_times(model, b, v, w);
    (fa + w.cross(&fv), na + w.cross(&nv) + v.cross(&fv))
}

/// RNEA body after [`joint_rotations`] at q: fills `data.tau`. `None` for `v` or `a` means zero
/// (nonlinear effects and gravity share the code; the compiler specialises each inlined call).
#[inline(always)]
fn rnea_impl(model: &Model, data: &mut Data, v: Option<&TangentVector>, a: Option<&TangentVector>) {
    let g_base = data.r_wb.transpose() * model.gravity();
    let (v0, w0) = match v {
        Some(v) => (
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        ),
        None => (Vector3::zeros(), Vector3::zeros()),
    };
    let (a0, al0) = match a {
        Some(a) => (
            Vector3::new(a[0], a[1], a[2]) - g_base,
            Vector3::new(a[3], a[4], a[5]),
        ),
        None => (-g_base, Vector3::zeros()),
    };
    let (f0, n0) = body_wrench(model, 0, &v0, &w0, &a0, &al0);
    let (mut f_base, mut n_base) = (f0, n0);
    for leg in 0..N_LEGS {
        let k0 = 3 * leg;
        let (mut vp, mut wp, mut ap, mut alp) = (v0, w0, a0, al0);
        for k in k0..k0 + 3 {
            let joint = model.joint(k);
            let t = &joint.translation;
            let qd = v.map_or(0.0, |v| v[6 + k]);
            let qdd = a.map_or(0.0, |a| a[6 + k]);
            let s_qd = joint.axis * qd;
            let vc = rot_t(model, data, k, &(vp + wp.cross(t)));
            let wc = rot_t(model, data, k, &wp) + s_qd;
            let ac = rot_t(model, data, k, &(ap + alp.cross(t))) + vc.cross(&s_qd);
            let alc = rot_t(model, data, k, &alp) + joint.axis * qdd + wc.cross(&s_qd);
            let (f, n) = body_wrench(model, k + 1, &vc, &wc, &ac, &alc);
            data.f_lin[k + 1] = f;
            data.f_ang[k + 1] = n;
            (vp, wp, ap, alp) = (vc, wc, ac, alc);
        }
        // Backward pass down this leg: project on the axis, push the wrench to the parent.
        for k in (k0..k0 + 3).rev() {
            let joint = model.joint(k);
            let (f, n) = (data.f_lin[k + 1], data.f_ang[k + 1]);
            // The rotor's reflected inertia is driven by the joint alone (Pinocchio's armature).
            let rotor = a.map_or(0.0, |a| model.armature()[k] * a[6 + k]);
            data.tau[6 + k] = joint.axis.dot(&n) + rotor;
            let rf = rot(model, data, k, &f);
            let rn = rot(model, data, k, &n) + joint.translation.cross(&rf);
            if k == k0 {
                f_base += rf;
                n_base += rn;
            } else {
                data.f_lin[k] += rf;
                data.f_ang[k] += rn;
            }
        }
    }
    data.tau.fixed_rows_mut::<3>(0).copy_from(&f_base);
    data.tau.fixed_rows_mut::<3>(3).copy_from(&n_base);
}

/// Inverse dynamics by the recursive Newton–Euler algorithm:
/// `τ = M(q)·a + C(q, v)·v + g(q)`, M including the joints' armature
/// ([`Model::armature`]). Fills and returns `data.tau`.
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &ConfigVector,
    v: &TangentVector,
    a: &TangentVector,
) -> &'a TangentVector {
    joint_rotations(model, data, q);
    rnea_impl(model, data, Some(v), Some(a));
    &data.tau
}

/// Nonlinear effects `C(q, v)·v + g(q)` (RNEA at zero acceleration). Fills and returns `data.nle`.
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &ConfigVector,
    v: &TangentVector,
) -> &'a TangentVector {
    joint_rotations(model, data, q);
    rnea_impl(model, data, Some(v), None);
    data.nle = data.tau;
    &data.nle
}

/// Generalized gravity `g(q)` (RNEA at zero velocity and acceleration). Fills and returns `data.g`.
pub fn compute_generalized_gravity<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &ConfigVector,
) -> &'a TangentVector {
    joint_rotations(model, data, q);
    rnea_impl(model, data, None, None);
    data.g = data.tau;
    &data.g
}

/// Base-frame kinematics, composite inertias about the base origin and joint motion subspaces;
/// shared by CRBA, the CoM Jacobian and the centroidal momentum matrix.
pub(crate) fn composite_inertias(model: &Model, data: &mut Data, q: &ConfigVector) {
    joint_rotations(model, data, q);
    base_frame_kinematics(model, data);
    composite_inertias_from_poses(model, data);
}

/// [`composite_inertias`] after [`joint_rotations`] and [`base_frame_kinematics`].
#[inline]
fn composite_inertias_from_poses(model: &Model, data: &mut Data) {
    let mut total_mass = model.body(0).mass;
    let mut total_h = model.first_moment[0];
    let mut total_i = model.inertia_origin[0];
    for leg in 0..N_LEGS {
        let k0 = 3 * leg;
        let (mut m_sub, mut h_sub, mut i_sub) = (0.0, Vector3::zeros(), Matrix3::zeros());
        for k in (k0..k0 + 3).rev() {
            let b = k + 1;
            let body = model.body(b);
            let (r, p) = (&data.b_r_body[b], &data.b_p_body[b]);
            let c = r * body.com + p;
            let i_rot = r * body.inertia * r.transpose();
            m_sub += body.mass;
            h_sub += c * body.mass;
            i_sub +=
                i_rot + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * body.mass;
            data.c_mass[b] = m_sub;
            data.c_h[b] = h_sub;
            data.c_i[b] = i_sub;
            let axis = axis_in_base(model, data, k);
            data.s_ang[k] = axis;
            data.s_lin[k] = p.cross(&axis);
        }
        total_mass += m_sub;
        total_h += h_sub;
        total_i += i_sub;
    }
    data.c_mass[0] = total_mass;
    data.c_h[0] = total_h;
    data.c_i[0] = total_i;
}

/// Momentum of composite `b` moving with joint `k`'s unit motion: `(m·s + σ × h, I·σ + h × s)`.
#[inline(always)]
pub(crate) fn composite_momentum(
    s_lin: &[Vector3<f64>; crate::NJ],
    s_ang: &[Vector3<f64>; crate::NJ],
    mass: f64,
    h: &Vector3<f64>,
    inertia: &Matrix3<f64>,
    k: usize,
) -> (Vector3<f64>, Vector3<f64>) {
    let (s, sigma) = (&s_lin[k], &s_ang[k]);
    (s * mass + sigma.cross(h), inertia * sigma + h.cross(s))
}

/// Joint-space mass matrix M(q) by the composite rigid-body algorithm, the joints' armature
/// ([`Model::armature`]) added to its joint diagonal as Pinocchio does. Fills and returns `data.m`
/// (both triangles).
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &ConfigVector) -> &'a SMatrix<f64, NV, NV> {
    composite_inertias(model, data, q);
    mass_matrix_from_composites(model, data);
    &data.m
}

/// The CRBA's mass matrix into `data.m` from [`composite_inertias`].
#[inline]
fn mass_matrix_from_composites(model: &Model, data: &mut Data) {
    // Built on the stack and stored once: indexing into `data.m` through the `&mut` is slower.
    let mut m = SMatrix::<f64, NV, NV>::zeros();
    let (mt, h, it) = (data.c_mass[0], data.c_h[0], data.c_i[0]);
    // R·I·Rᵀ sums are symmetric only up to rounding; M is promised exactly symmetric.
    let it = (it + it.transpose()) * 0.5;
    let hx = skew(&h);
    for i in 0..3 {
        m[(i, i)] = mt;
    }
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&it);
    for leg in 0..N_LEGS {
        let k0 = 3 * leg;
        for k in k0..k0 + 3 {
            let (f, n) = composite_momentum(
                &data.s_lin,
                &data.s_ang,
                data.c_mass[k + 1],
                &data.c_h[k + 1],
                &data.c_i[k + 1],
                k,
            );
            let col = 6 + k;
            for i in 0..3 {
                m[(i, col)] = f[i];
                m[(col, i)] = f[i];
                m[(3 + i, col)] = n[i];
                m[(col, 3 + i)] = n[i];
            }
            // Ancestors of joint k in its leg (and itself): S_iᵀ·(I_k^c·S_k).
            for i in k0..=k {
                let value = data.s_lin[i].dot(&f) + data.s_ang[i].dot(&n);
                m[(6 + i, col)] = value;
                m[(col, 6 + i)] = value;
            }
            // The rotor's reflected inertia couples to nothing but its own joint.
            m[(col, col)] += model.armature()[k];
        }
    }
    data.m = m;
}

/// What a whole-body controller reads at (q, v), with the joint rotations and base-frame poses
/// computed once instead of once per algorithm: the foot positions and Jacobians, the foot
/// velocities and bias accelerations, M(q) and the nonlinear effects — bit for bit what
/// [`crate::compute_foot_jacobians`], [`crate::compute_foot_bias_accelerations`], [`crba`] and
/// [`nonlinear_effects`] give called in turn (each of them starts by recomputing those poses,
/// which none of the others changes). Pinocchio's `computeAllTerms`, restricted to these.
pub fn compute_all_terms(model: &Model, data: &mut Data, q: &ConfigVector, v: &TangentVector) {
    joint_rotations(model, data, q);
    base_frame_kinematics(model, data);
    foot_jacobians_from_poses(model, data, q);
    foot_bias_accelerations_from_poses(model, data, q, v);
    composite_inertias_from_poses(model, data);
    mass_matrix_from_composites(model, data);
    rnea_impl(model, data, Some(v), None);
    data.nle = data.tau;
}
