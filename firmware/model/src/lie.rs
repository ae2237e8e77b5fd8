//! The configuration manifold: `integrate` (q ⊕ v) and `difference` (q1 ⊖ q0).
//!
//! The base lives on SE(3) with the tangent expressed in the base frame, so a base twist
//! `(v, ω)` held for unit time moves the base along the SE(3) exponential, `M₁ = M₀·exp(v, ω)`,
//! exactly as Pinocchio's free-flyer; joints are Euclidean. Keeping Pinocchio's convention means a
//! velocity from the estimator, the planners and Pinocchio all integrate to the same pose.

use nalgebra::{Matrix3, Vector3};

use crate::spatial::{quaternion_to_matrix, skew};
use crate::{ConfigVector, NJ, TangentVector};

/// Hamilton product of quaternions stored (x, y, z, w).
#[inline]
fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = *a;
    let [bx, by, bz, bw] = *b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Coefficients `((1 − cos θ)/θ², (θ − sin θ)/θ³)` of the SE(3) left Jacobian `V(ω)`,
/// with Taylor series near zero where the closed forms lose precision.
fn v_coefficients(theta: f64) -> (f64, f64) {
    if theta < 1e-4 {
        let t2 = theta * theta;
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let (s, c) = crate::spatial::sincos(theta);
        let t2 = theta * theta;
        ((1.0 - c) / t2, (theta - s) / (t2 * theta))
    }
}

/// `q ⊕ v`: the configuration reached from `q` following the constant velocity `v` for unit time.
pub fn integrate(q: &ConfigVector, v: &TangentVector) -> ConfigVector {
    let quat = [q[3], q[4], q[5], q[6]];
    let r0 = quaternion_to_matrix(q[3], q[4], q[5], q[6]);
    let lin = Vector3::new(v[0], v[1], v[2]);
    let w = Vector3::new(v[3], v[4], v[5]);
    let theta = w.norm();
    // exp of the rotation as a quaternion: (sin(θ/2)·ω/θ, cos(θ/2)).
    let (s_half, c_half) = crate::spatial::sincos(0.5 * theta);
    let k = if theta < 1e-8 {
        0.5 - theta * theta / 48.0
    } else {
        s_half / theta
    };
    let dq = [w.x * k, w.y * k, w.z * k, c_half];
    let (a, b) = v_coefficients(theta);
    let wx = skew(&w);
    let t = lin + wx * lin * a + wx * (wx * lin) * b;
    let p = Vector3::new(q[0], q[1], q[2]) + r0 * t;
    let mut nq = quat_mul(&quat, &dq);
    // Same hemisphere as the input (Pinocchio keeps the sign), then one Newton step to unit norm.
    let dot = nq[0] * quat[0] + nq[1] * quat[1] + nq[2] * quat[2] + nq[3] * quat[3];
    let sign = if dot < 0.0 { -1.0 } else { 1.0 };
    let n2 = nq.iter().map(|c| c * c).sum::<f64>();
    let scale = sign * (3.0 - n2) * 0.5;
    for c in &mut nq {
        *c *= scale;
    }
    let mut out = ConfigVector::zeros();
    out[0] = p.x;
    out[1] = p.y;
    out[2] = p.z;
    out[3] = nq[0];
    out[4] = nq[1];
    out[5] = nq[2];
    out[6] = nq[3];
    for j in 0..NJ {
        out[7 + j] = q[7 + j] + v[6 + j];
    }
    out
}

/// `q1 ⊖ q0`: the constant velocity that takes `q0` to `q1` in unit time, so
/// `integrate(q0, difference(q0, q1)) = q1` (base: SE(3) logarithm of `M₀⁻¹·M₁`).
pub fn difference(q0: &ConfigVector, q1: &ConfigVector) -> TangentVector {
    let a = [q0[3], q0[4], q0[5], q0[6]];
    let b = [q1[3], q1[4], q1[5], q1[6]];
    let a_conj = [-a[0], -a[1], -a[2], a[3]];
    let mut d = quat_mul(&a_conj, &b);
    if d[3] < 0.0 {
        for c in &mut d {
            *c = -*c;
        }
    }
    let n = libm::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    let theta = 2.0 * libm::atan2(n, d[3]);
    let scale = if n < 1e-10 { 2.0 / d[3] } else { theta / n };
    let w = Vector3::new(d[0] * scale, d[1] * scale, d[2] * scale);
    let r0 = quaternion_to_matrix(q0[3], q0[4], q0[5], q0[6]);
    let t = r0.transpose() * Vector3::new(q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]);
    // V⁻¹ = I − ½[ω]× + c·[ω]×², c = (1 − θ sin θ / (2(1 − cos θ)))/θ².
    let c = if theta < 1e-4 {
        1.0 / 12.0 + theta * theta / 720.0
    } else {
        let (s, co) = crate::spatial::sincos(theta);
        (1.0 - theta * s / (2.0 * (1.0 - co))) / (theta * theta)
    };
    let wx = skew(&w);
    let v_inv = Matrix3::identity() - wx * 0.5 + wx * wx * c;
    let lin = v_inv * t;
    let mut out = TangentVector::zeros();
    for i in 0..3 {
        out[i] = lin[i];
        out[3 + i] = w[i];
    }
    for j in 0..NJ {
        out[6 + j] = q1[7 + j] - q0[7 + j];
    }
    out
}
