//! Centre of mass, its Jacobian, and the centroidal momentum matrix.
//!
//! All three come from the composite inertias of the CRBA pass (base frame): the subtree below a
//! joint moves its mass-weighted centre about that joint's axis, and the first six rows of M are
//! the system's spatial momentum about the base origin, which a shift to the CoM and one rotation
//! turn into Pinocchio's A_g.

use nalgebra::{SMatrix, Vector3};

use crate::data::Data;
use crate::dynamics::{composite_inertias, composite_momentum};
use crate::kinematics::{base_frame_kinematics, joint_rotations};
use crate::model::{Model, N_BODIES};
use crate::{ConfigVector, N_LEGS, NV};

/// Centre of mass in the world frame, m. Fills `data.com` (and the base-frame kinematics).
pub fn center_of_mass(model: &Model, data: &mut Data, q: &ConfigVector) -> Vector3<f64> {
    joint_rotations(model, data, q);
    base_frame_kinematics(model, data);
    let mut h = model.first_moment[0];
    for b in 1..N_BODIES {
        h += data.b_r_body[b] * model.first_moment[b] + data.b_p_body[b] * model.body(b).mass;
    }
    let c_b = h / model.total_mass();
    data.com = data.r_wb * c_b + Vector3::new(q[0], q[1], q[2]);
    data.com
}

/// CoM Jacobian (3 × 18, world frame): `ċ = J_c·v`. Fills `data.com_jacobian` and `data.com`.
pub fn jacobian_center_of_mass<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &ConfigVector,
) -> &'a SMatrix<f64, 3, NV> {
    composite_inertias(model, data, q);
    let total = data.c_mass[0];
    let c_b = data.c_h[0] / total;
    let r_wb = data.r_wb;
    data.com = r_wb * c_b + Vector3::new(q[0], q[1], q[2]);
    let j = &mut data.com_jacobian;
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&r_wb);
    for i in 0..3 {
        let mut e = Vector3::zeros();
        e[i] = 1.0;
        j.fixed_view_mut::<3, 1>(0, 3 + i)
            .copy_from(&(r_wb * e.cross(&c_b)));
    }
    for leg in 0..N_LEGS {
        for k in 3 * leg..3 * leg + 3 {
            let b = k + 1;
            // Subtree CoM velocity about the joint axis, weighted by its share of the mass.
            let moment = data.c_h[b] - data.b_p_body[b] * data.c_mass[b];
            let col = r_wb * (data.s_ang[k].cross(&moment) / total);
            j.fixed_view_mut::<3, 1>(0, 6 + k).copy_from(&col);
        }
    }
    &data.com_jacobian
}

/// Centroidal momentum matrix A_g (6 × 18): `h_g = A_g·v` is the linear and angular momentum
/// about the CoM in world-aligned axes (linear rows first, as Pinocchio's `ccrba`). Fills
/// `data.centroidal_momentum_matrix` and `data.com`.
pub fn compute_centroidal_momentum_matrix<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &ConfigVector,
) -> &'a SMatrix<f64, 6, NV> {
    composite_inertias(model, data, q);
    let (mt, h, it) = (data.c_mass[0], data.c_h[0], data.c_i[0]);
    let c_b = h / mt;
    let r_wb = data.r_wb;
    data.com = r_wb * c_b + Vector3::new(q[0], q[1], q[2]);
    // Column of the base-origin momentum rows of M, then shifted to the CoM and rotated.
    let put = |data: &mut Data, col: usize, f: Vector3<f64>, n: Vector3<f64>| {
        let a = &mut data.centroidal_momentum_matrix;
        let lin = r_wb * f;
        let ang = r_wb * (n - c_b.cross(&f));
        a.fixed_view_mut::<3, 1>(0, col).copy_from(&lin);
        a.fixed_view_mut::<3, 1>(3, col).copy_from(&ang);
    };
    for i in 0..3 {
        let mut e = Vector3::zeros();
        e[i] = 1.0;
        // Base linear unit velocity: momentum (m·e, h × e); angular: (e × h, I·e).
        put(data, i, e * mt, h.cross(&e));
        put(data, 3 + i, e.cross(&h), it * e);
    }
    for leg in 0..N_LEGS {
        for k in 3 * leg..3 * leg + 3 {
            let (f, n) = composite_momentum(
                &data.s_lin,
                &data.s_ang,
                data.c_mass[k + 1],
                &data.c_h[k + 1],
                &data.c_i[k + 1],
                k,
            );
            put(data, 6 + k, f, n);
        }
    }
    &data.centroidal_momentum_matrix
}
