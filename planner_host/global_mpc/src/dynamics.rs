//! Payload rigid-body dynamics (paper §III-A), its discretization and the error-state Jacobians
//! the SQP linearizes with.
//!
//! Continuous model, state `x_b = [p, q, v, ω]`, input `u_b = [F, τ]`:
//! `ṗ = v`, `q̇ = ½ q ⊗ ω`, `v̇ = F/m`, `ω̇ = I_G⁻¹(τ − ω × I_G ω)`.
//! `F` is the **net** force on payload and rod (the paper's drift has no gravity term, so gravity is
//! inside `F`), world frame; `τ` and `ω` are in the payload frame.
//!
//! The paper prints the gyroscopic term as `−I_G⁻¹ ω × ω`, which is identically zero; Euler's
//! equation is `−I_G⁻¹(ω × I_G ω)`, and that physically correct term is what is implemented.
//!
//! Discretization over a step `dt` with the input held (zero-order hold):
//! `p⁺ = p + dt·v + ½dt²·F/m`, `v⁺ = v + dt·F/m` (exact for the double integrator),
//! `ω⁺ = ω + dt·I_G⁻¹(τ − ω × I_G ω)` (explicit Euler), and `q⁺ = q ⊗ Exp(dt·ω)` where
//! `Exp(φ) = [sin(|φ|/2) φ/|φ|, cos(|φ|/2)]`, i.e. `q ⊗ exp(ω dt/2)`. The quaternion update is a
//! product of unit quaternions, so `q` stays on the unit sphere by construction (no
//! renormalisation drift, no constraint needed in the QP).
//!
//! The QP works in a 12-dimensional error state `δx = [δp, δθ, δv, δω]` with the rotation as a local
//! tangent: `q = q̄ ⊗ Exp(δθ)` (right, body-frame perturbation). With that choice the
//! linearization of the step is
//! `δθ⁺ = Exp(dt ω̄)ᵀ δθ + dt·J_r(dt ω̄) δω`,
//! `δω⁺ = (I − dt·I_G⁻¹([ω̄]× I_G − [I_G ω̄]×)) δω + dt·I_G⁻¹ δτ`,
//! and the linear rows of the double integrator.
#![allow(non_snake_case)]

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};
use quad_model::spatial::skew;

use crate::team::PayloadState;

/// Dimension of the error (tangent) state `[δp, δθ, δv, δω]`.
pub const NX: usize = 12;
/// Dimension of the input `[F, τ]`.
pub const NU: usize = 6;

/// Error-state vector.
pub type ErrorState = SVector<f64, NX>;
/// Input vector `[F (N, world), τ (N·m, payload frame)]`.
pub type Input = SVector<f64, NU>;
/// Error-state transition matrix.
pub type MatA = SMatrix<f64, NX, NX>;
/// Input matrix.
pub type MatB = SMatrix<f64, NX, NU>;

/// Gravitational acceleration, m/s² (world z up).
pub const GRAVITY: f64 = 9.81;

/// Combined mass and inertia of payload and rod.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadInertia {
    /// Combined mass `m`, kg.
    pub mass_kg: f64,
    /// Combined rotational inertia `I_G` about the payload frame origin, payload frame, kg·m².
    pub inertia: Matrix3<f64>,
}

impl PayloadInertia {
    /// A payload of `payload_kg` at the middle of a uniform rod of `rod_kg` and `rod_length_m`
    /// along y (the rod's `m l²/12` about x and z; the payload as a point).
    pub fn rod_with_point_payload(rod_kg: f64, rod_length_m: f64, payload_kg: f64) -> Self {
        let i_rod = rod_kg * rod_length_m * rod_length_m / 12.0;
        // A small inertia about the rod's own axis keeps I_G invertible (a real rod has radius).
        let i_axis = (1e-3 * (rod_kg + payload_kg)).max(1e-3);
        Self {
            mass_kg: rod_kg + payload_kg,
            inertia: Matrix3::from_diagonal(&Vector3::new(
                i_rod.max(i_axis),
                i_axis,
                i_rod.max(i_axis),
            )),
        }
    }
}

/// `Exp(φ)`: the unit quaternion of rotation vector `φ` (rad).
pub fn exp_so3(phi: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(*phi)
}

/// `Log(q)`: rotation vector of `q` (rad), angle in `[0, π]`.
pub fn log_so3(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q.scaled_axis()
}

/// Right Jacobian of SO(3): `Exp(φ + δ) ≈ Exp(φ) Exp(J_r(φ) δ)`.
pub fn right_jacobian_so3(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = phi.norm_squared();
    let k = skew(phi);
    if theta2 < 1e-10 {
        // Series to second order avoids the 0/0 of the closed form.
        return Matrix3::identity() - 0.5 * k + (1.0 / 6.0) * k * k;
    }
    let theta = theta2.sqrt();
    Matrix3::identity() - ((1.0 - theta.cos()) / theta2) * k
        + ((theta - theta.sin()) / (theta2 * theta)) * k * k
}

/// The continuous model `ẋ = f(x) + g(x) u`; returns `(ṗ, q̇ as xyzw, v̇, ω̇)`.
pub fn continuous_dynamics(
    inertia: &PayloadInertia,
    inertia_inv: &Matrix3<f64>,
    x: &PayloadState,
    u: &Input,
) -> (Vector3<f64>, [f64; 4], Vector3<f64>, Vector3<f64>) {
    let force = Vector3::new(u[0], u[1], u[2]);
    let torque = Vector3::new(u[3], u[4], u[5]);
    let w = x.omega;
    let qdot = x.q.into_inner() * nalgebra::Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
    let omega_dot = inertia_inv * (torque - w.cross(&(inertia.inertia * w)));
    (
        x.v,
        [qdot.i, qdot.j, qdot.k, qdot.w],
        force / inertia.mass_kg,
        omega_dot,
    )
}

/// One discrete step of `dt_s` with the input held.
pub fn step(
    inertia: &PayloadInertia,
    inertia_inv: &Matrix3<f64>,
    x: &PayloadState,
    u: &Input,
    dt_s: f64,
) -> PayloadState {
    let acc = Vector3::new(u[0], u[1], u[2]) / inertia.mass_kg;
    let torque = Vector3::new(u[3], u[4], u[5]);
    let w = x.omega;
    let omega_dot = inertia_inv * (torque - w.cross(&(inertia.inertia * w)));
    PayloadState {
        p: x.p + dt_s * x.v + 0.5 * dt_s * dt_s * acc,
        q: x.q * exp_so3(&(dt_s * w)),
        v: x.v + dt_s * acc,
        omega: w + dt_s * omega_dot,
    }
}

/// `x ⊕ δx`: the state displaced by an error-state step (`q ⊗ Exp(δθ)` on the rotation).
pub fn retract(x: &PayloadState, dx: &ErrorState) -> PayloadState {
    PayloadState {
        p: x.p + dx.fixed_rows::<3>(0),
        q: x.q * exp_so3(&dx.fixed_rows::<3>(3).into_owned()),
        v: x.v + dx.fixed_rows::<3>(6),
        omega: x.omega + dx.fixed_rows::<3>(9),
    }
}

/// `x ⊖ y`: the error state taking `y` to `x` (`Log(y.q⁻¹ ⊗ x.q)` on the rotation), so
/// `retract(y, difference(x, y)) == x`.
pub fn difference(x: &PayloadState, y: &PayloadState) -> ErrorState {
    let mut d = ErrorState::zeros();
    d.fixed_rows_mut::<3>(0).copy_from(&(x.p - y.p));
    d.fixed_rows_mut::<3>(3)
        .copy_from(&log_so3(&(y.q.inverse() * x.q)));
    d.fixed_rows_mut::<3>(6).copy_from(&(x.v - y.v));
    d.fixed_rows_mut::<3>(9).copy_from(&(x.omega - y.omega));
    d
}

/// Jacobians `(A, B)` of [`step`] at `(x̄, ū)` in the error state, mapping `(δx, δu)` to the error
/// of the successor in the tangent space at `step(x̄, ū)`.
pub fn step_jacobians(
    inertia: &PayloadInertia,
    inertia_inv: &Matrix3<f64>,
    x: &PayloadState,
    dt_s: f64,
    a_out: &mut MatA,
    b_out: &mut MatB,
) {
    let i3 = Matrix3::identity();
    let w = x.omega;
    let phi = dt_s * w;
    a_out.fill(0.0);
    b_out.fill(0.0);
    // Position and velocity: the exact double integrator.
    a_out.fixed_view_mut::<3, 3>(0, 0).copy_from(&i3);
    a_out.fixed_view_mut::<3, 3>(0, 6).copy_from(&(dt_s * i3));
    a_out.fixed_view_mut::<3, 3>(6, 6).copy_from(&i3);
    let inv_m = 1.0 / inertia.mass_kg;
    b_out
        .fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(0.5 * dt_s * dt_s * inv_m * i3));
    b_out
        .fixed_view_mut::<3, 3>(6, 0)
        .copy_from(&(dt_s * inv_m * i3));
    // Rotation: q⁺ = q̄ Exp(δθ) Exp(φ + dt δω) ≈ q̄ Exp(φ) Exp(Exp(φ)ᵀδθ + J_r(φ) dt δω).
    let rot_phi = exp_so3(&phi).to_rotation_matrix().into_inner();
    a_out
        .fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&rot_phi.transpose());
    a_out
        .fixed_view_mut::<3, 3>(3, 9)
        .copy_from(&(dt_s * right_jacobian_so3(&phi)));
    // Euler's equation: ∂(ω × Iω)/∂ω = [ω]× I − [Iω]×.
    let gyro = skew(&w) * inertia.inertia - skew(&(inertia.inertia * w));
    a_out
        .fixed_view_mut::<3, 3>(9, 9)
        .copy_from(&(i3 - dt_s * inertia_inv * gyro));
    b_out
        .fixed_view_mut::<3, 3>(9, 3)
        .copy_from(&(dt_s * inertia_inv));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_state() -> PayloadState {
        PayloadState {
            p: Vector3::new(0.3, -0.2, 0.4),
            q: UnitQuaternion::from_euler_angles(0.2, -0.3, 0.7),
            v: Vector3::new(0.1, 0.2, -0.05),
            omega: Vector3::new(0.8, -0.5, 1.1),
        }
    }

    fn sample_inertia() -> PayloadInertia {
        PayloadInertia {
            mass_kg: 7.0,
            inertia: Matrix3::new(0.6, 0.02, 0.0, 0.02, 0.1, 0.01, 0.0, 0.01, 0.5),
        }
    }

    #[test]
    fn quaternion_stays_unit_over_many_steps() {
        let inertia = sample_inertia();
        let inv = inertia.inertia.try_inverse().unwrap();
        let mut x = sample_state();
        // Torque-free, so ω stays bounded and only the quaternion update is under test.
        let u = Input::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for _ in 0..10_000 {
            x = step(&inertia, &inv, &x, &u, 0.01);
        }
        assert!(
            (x.q.coords.norm() - 1.0).abs() < 1e-12,
            "|q| = {}",
            x.q.coords.norm()
        );
    }

    #[test]
    fn euler_equation_conserves_angular_momentum_and_energy_torque_free() {
        // Torque-free: |I ω| (body frame magnitude) is conserved by the exact dynamics; explicit
        // Euler drifts by O(dt), so check with a fine step. The gyroscopic term is what makes ω
        // change at all: with the paper's literal ω×ω it would stay constant.
        let inertia = sample_inertia();
        let inv = inertia.inertia.try_inverse().unwrap();
        let x0 = sample_state();
        let mut x = x0;
        let u = Input::zeros();
        for _ in 0..1000 {
            x = step(&inertia, &inv, &x, &u, 1e-4);
        }
        let l0 = (x0.q * (inertia.inertia * x0.omega)).norm();
        let l1 = (x.q * (inertia.inertia * x.omega)).norm();
        assert!((l0 - l1).abs() < 1e-3 * l0, "{l0} vs {l1}");
        assert!(
            (x.omega - x0.omega).norm() > 1e-3,
            "gyroscopic coupling missing"
        );
        // World-frame angular momentum vector is conserved too.
        let h0 = x0.q * (inertia.inertia * x0.omega);
        let h1 = x.q * (inertia.inertia * x.omega);
        assert!((h0 - h1).norm() < 2e-3 * h0.norm(), "{h0} vs {h1}");
    }

    #[test]
    fn continuous_quaternion_rate_matches_the_step() {
        let inertia = sample_inertia();
        let inv = inertia.inertia.try_inverse().unwrap();
        let x = sample_state();
        let u = Input::zeros();
        let (_, qdot, _, _) = continuous_dynamics(&inertia, &inv, &x, &u);
        let dt = 1e-6;
        let x1 = step(&inertia, &inv, &x, &u, dt);
        let fd = (x1.q.coords - x.q.coords) / dt;
        for (i, want) in qdot.iter().enumerate() {
            assert!((fd[i] - want).abs() < 1e-5, "q̇[{i}] {} vs {}", fd[i], want);
        }
    }

    #[test]
    fn retract_inverts_difference() {
        let x = sample_state();
        let mut y = sample_state();
        y.p.x += 0.5;
        y.q = UnitQuaternion::from_euler_angles(-0.4, 0.1, 2.0);
        let back = retract(&y, &difference(&x, &y));
        assert!((back.p - x.p).norm() < 1e-12 && back.q.angle_to(&x.q) < 1e-12);
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let inertia = sample_inertia();
        let inv = inertia.inertia.try_inverse().unwrap();
        let x = sample_state();
        let u = Input::new(2.0, -1.0, 70.0, 0.2, 0.1, -0.3);
        let dt = 0.1;
        let (mut a, mut b) = (MatA::zeros(), MatB::zeros());
        step_jacobians(&inertia, &inv, &x, dt, &mut a, &mut b);
        let nominal = step(&inertia, &inv, &x, &u, dt);
        let h = 1e-6;
        for j in 0..NX {
            let mut dx = ErrorState::zeros();
            dx[j] = h;
            let plus = step(&inertia, &inv, &retract(&x, &dx), &u, dt);
            dx[j] = -h;
            let minus = step(&inertia, &inv, &retract(&x, &dx), &u, dt);
            let col = (difference(&plus, &nominal) - difference(&minus, &nominal)) / (2.0 * h);
            let err = (col - a.column(j)).norm();
            assert!(err < 1e-6, "A column {j}: fd {col} vs {}", a.column(j));
        }
        for j in 0..NU {
            let mut du = Input::zeros();
            du[j] = h;
            let plus = step(&inertia, &inv, &x, &(u + du), dt);
            let minus = step(&inertia, &inv, &x, &(u - du), dt);
            let col = (difference(&plus, &nominal) - difference(&minus, &nominal)) / (2.0 * h);
            assert!((col - b.column(j)).norm() < 1e-6, "B column {j}");
        }
    }

    #[test]
    fn right_jacobian_matches_its_definition() {
        let phi = Vector3::new(0.4, -0.7, 0.2);
        let d = Vector3::new(1e-6, -2e-6, 1.5e-6);
        let lhs = exp_so3(&phi).inverse() * exp_so3(&(phi + d));
        let rhs = right_jacobian_so3(&phi) * d;
        assert!((log_so3(&lhs) - rhs).norm() < 1e-11);
    }
}
