//! ZYX Euler angles `Θ = [roll φ, pitch θ, yaw ψ]`, `R = Rz(ψ)·Ry(θ)·Rx(φ)`, the orientation part
//! of the local MPC's state.
//!
//! Why Euler angles: the MPC state must be a vector the QP can add increments to; over a 3 s
//! horizon a walking robot's roll and pitch stay far from the ZYX singularity at `θ = ±π/2`, and
//! yaw is unwrapped against the current heading so no jump of 2π appears in a plan. The angular
//! velocity `ω` is world-frame, related to the Euler rates by `ω = E(Θ)·Θ̇`.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// `R(Θ) = Rz(ψ)·Ry(θ)·Rx(φ)`: base frame to world.
pub fn rotation_zyx(theta: &Vector3<f64>) -> Matrix3<f64> {
    // URDF's roll-pitch-yaw is the same ZYX convention.
    quad_model::spatial::rpy_to_matrix(&[theta[0], theta[1], theta[2]])
}

/// The orientation as a unit quaternion (for the Pinocchio configuration `q`).
pub fn quaternion_zyx(theta: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(theta[0], theta[1], theta[2])
}

/// ZYX Euler angles of `q`, yaw unwrapped to lie within π of `yaw_near` (rad).
pub fn euler_zyx(q: &UnitQuaternion<f64>, yaw_near: f64) -> Vector3<f64> {
    let (r, p, y) = q.euler_angles();
    Vector3::new(r, p, unwrap_angle(y, yaw_near))
}

/// ZYX Euler angles of a rotation matrix, yaw unwrapped near `yaw_near` (rad).
pub fn euler_zyx_of_matrix(r: &Matrix3<f64>, yaw_near: f64) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    euler_zyx(&q, yaw_near)
}

/// `angle + 2πk` closest to `near`.
pub fn unwrap_angle(angle: f64, near: f64) -> f64 {
    let two_pi = 2.0 * core::f64::consts::PI;
    angle - two_pi * ((angle - near) / two_pi).round()
}

/// `E(Θ)` with `ω_world = E(Θ)·Θ̇`.
pub fn euler_rate_to_omega_world(theta: &Vector3<f64>) -> Matrix3<f64> {
    let (sp, cp) = theta[1].sin_cos();
    let (sy, cy) = theta[2].sin_cos();
    Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0)
}

/// `E(Θ)⁻¹` with `Θ̇ = E(Θ)⁻¹·ω_world`. Singular at pitch `±π/2`; the caller keeps pitch away.
pub fn omega_world_to_euler_rate(theta: &Vector3<f64>) -> Matrix3<f64> {
    let (sp, cp) = theta[1].sin_cos();
    let (sy, cy) = theta[2].sin_cos();
    // Closed form of the inverse of `euler_rate_to_omega_world`; cp is clamped so a wild
    // iterate yields large (caught) numbers instead of inf.
    let cp = if cp.abs() < 1e-9 {
        1e-9_f64.copysign(cp)
    } else {
        cp
    };
    Matrix3::new(
        cy / cp,
        sy / cp,
        0.0,
        -sy,
        cy,
        0.0,
        cy * sp / cp,
        sy * sp / cp,
        1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_matches_nalgebra_euler_convention() {
        let th = Vector3::new(0.3, -0.2, 2.5);
        let r = rotation_zyx(&th);
        let q = quaternion_zyx(&th);
        assert!((r - q.to_rotation_matrix().into_inner()).norm() < 1e-12);
        let back = euler_zyx_of_matrix(&r, 2.4);
        assert!((back - th).norm() < 1e-12);
    }

    #[test]
    fn euler_rate_map_matches_finite_difference_of_rotation() {
        let th = Vector3::new(0.1, 0.4, -1.0);
        let th_dot = Vector3::new(0.7, -0.3, 0.5);
        let h = 1e-6;
        let r_dot =
            (rotation_zyx(&(th + th_dot * h)) - rotation_zyx(&(th - th_dot * h))) / (2.0 * h);
        // [ω]× = Ṙ·Rᵀ for a world-frame angular velocity.
        let w_skew = r_dot * rotation_zyx(&th).transpose();
        let w = Vector3::new(w_skew[(2, 1)], w_skew[(0, 2)], w_skew[(1, 0)]);
        assert!((w - euler_rate_to_omega_world(&th) * th_dot).norm() < 1e-8);
        let prod = omega_world_to_euler_rate(&th) * euler_rate_to_omega_world(&th);
        assert!((prod - Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn unwrap_picks_nearest_branch() {
        let pi = core::f64::consts::PI;
        assert!((unwrap_angle(-pi + 0.1, pi - 0.1) - (pi + 0.1)).abs() < 1e-12);
        assert!((unwrap_angle(0.2, 0.0) - 0.2).abs() < 1e-12);
    }
}
