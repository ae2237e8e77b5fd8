//! Adaptation laws with the smooth projection operator (Lavretsky & Gibson 2011).
//!
//! The uncertainty of the floating-base rows is modelled as θ = α‖η‖ + β (paper §III-C) and its
//! estimate θ̂ = α̂‖η‖ + β̂ is compensated by μ_adapt = −θ̂. The estimates follow
//! α̂̇ = Γ·Proj(α̂, y_α), β̂̇ = Γ·Proj(β̂, y_β) with y_α = −GᵀPη̃‖η‖ and y_β = −GᵀPη̃.
//! μ_adapt acts on the floating-base rows; the stance legs' joint rows that keep their feet
//! still under it are formed with the rest of ν̈_ff ([`crate::stance`]).
//!
//! Why the projection: a pure gradient law lets the estimates drift without bound under noise or
//! unmodelled dynamics; projection keeps each estimate inside a configured convex set while
//! leaving the law untouched in its interior (so the Lyapunov argument still holds). The set is
//! the ellipsoid ‖S θ‖ ≤ 1 with S = diag(1/θ_max,k), so every coordinate gets its own bound
//! (linear and angular accelerations have different units). The convex function is
//! f(θ) = ((1 + ε)‖Sθ‖² − 1)/ε: f ≤ 0 inside the shrunk set ‖Sθ‖² ≤ 1/(1 + ε) where the law
//! is unmodified, f = 1 on the bound, and between them the component of Γy along ∇f is removed
//! progressively (the Γ-weighted form keeps Proj a descent-compatible direction for any SPD Γ).
//!
//! Discretization at the loop rate: θ̂ ← θ̂ + dt·Γ·Proj(θ̂, y). An explicit Euler step can step
//! past the bound even though the continuous law cannot, so after the step the estimate is
//! pulled radially back onto the ellipsoid if it left it; this keeps the guarantee exact for any
//! input (checked by a property test).
#![allow(non_snake_case)]

use nalgebra::{SMatrix, SVector};

/// 6-vector of the floating-base coordinates.
pub type Vector6 = SVector<f64, 6>;
/// 6 x 6 matrix.
pub type Matrix6 = SMatrix<f64, 6, 6>;

/// The bound set ‖S θ‖ ≤ 1 of one estimate and the width ε of its boundary layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectionBound {
    /// Per-coordinate bound θ_max,k (> 0), same units as the estimate.
    pub max: [f64; 6],
    /// Boundary-layer width ε (> 0); the law is unmodified for ‖Sθ‖² ≤ 1/(1 + ε).
    pub epsilon: f64,
}

impl ProjectionBound {
    /// Whether all bounds and ε are finite and positive.
    pub fn is_valid(&self) -> bool {
        self.epsilon.is_finite()
            && self.epsilon > 0.0
            && self.max.iter().all(|m| m.is_finite() && *m > 0.0)
    }

    /// ‖S θ‖² (≤ 1 inside the bound set).
    pub fn normalized_norm_squared(&self, theta: &Vector6) -> f64 {
        (0..6)
            .map(|k| {
                let r = theta[k] / self.max[k];
                r * r
            })
            .sum()
    }

    /// The convex function f(θ) and its gradient.
    pub fn f_and_gradient(&self, theta: &Vector6) -> (f64, Vector6) {
        let e = self.epsilon;
        let f = ((1.0 + e) * self.normalized_norm_squared(theta) - 1.0) / e;
        let grad =
            Vector6::from_fn(|k, _| 2.0 * (1.0 + e) / e * theta[k] / (self.max[k] * self.max[k]));
        (f, grad)
    }
}

/// Γ·Proj(θ, y): Γy, with the part along ∇f removed in proportion to f when θ is in the boundary
/// layer and Γy points outward.
pub fn projection(
    theta: &Vector6,
    y: &Vector6,
    gamma: &Matrix6,
    bound: &ProjectionBound,
) -> Vector6 {
    let gy = gamma * y;
    let (f, grad) = bound.f_and_gradient(theta);
    let outward = grad.dot(&gy);
    if f > 0.0 && outward > 0.0 {
        let g_grad = gamma * grad;
        let denom = grad.dot(&g_grad);
        if denom > 0.0 {
            return gy - g_grad * (outward * f.min(1.0) / denom);
        }
    }
    gy
}

/// One explicit-Euler step θ ← θ + dt Γ Proj(θ, y), then the radial pull-back onto the bound set.
/// Non-finite inputs leave θ unchanged (so a bad tick cannot poison the estimate).
pub fn projected_step(
    theta: &mut Vector6,
    y: &Vector6,
    gamma: &Matrix6,
    bound: &ProjectionBound,
    dt_s: f64,
) {
    if !(dt_s.is_finite() && dt_s >= 0.0) || y.iter().any(|v| !v.is_finite()) {
        return;
    }
    let step = projection(theta, y, gamma, bound) * dt_s;
    let next = *theta + step;
    if next.iter().any(|v| !v.is_finite()) {
        return;
    }
    *theta = next;
    let n2 = bound.normalized_norm_squared(theta);
    if n2 > 1.0 {
        *theta /= libm::sqrt(n2);
        // Rounding of the division may leave it a hair outside; shrink by one ulp-scale factor.
        if bound.normalized_norm_squared(theta) > 1.0 {
            *theta *= 1.0 - 4.0 * f64::EPSILON;
        }
    }
}

/// The estimates α̂, β̂ of the floating-base uncertainty and their adaptation gains.
#[derive(Clone, Debug, PartialEq)]
pub struct Adaptation {
    /// α̂ (coefficient of ‖η‖), units of acceleration per unit of ‖η‖.
    pub alpha_hat: Vector6,
    /// β̂ (offset), m/s² on the linear rows, rad/s² on the angular rows.
    pub beta_hat: Vector6,
    /// Γ (6 x 6 symmetric positive definite).
    pub gamma: Matrix6,
    /// Bound of α̂.
    pub alpha_bound: ProjectionBound,
    /// Bound of β̂.
    pub beta_bound: ProjectionBound,
}

impl Adaptation {
    /// θ̂ = α̂‖η‖ + β̂.
    pub fn theta_hat(&self, eta_norm: f64) -> Vector6 {
        self.alpha_hat * eta_norm + self.beta_hat
    }

    /// One step of the adaptation laws with y_β = −GᵀPη̃ (base rows) and y_α = y_β‖η‖.
    pub fn update(&mut self, gt_p_eta_tilde: &Vector6, eta_norm: f64, dt_s: f64) {
        let y_beta = -gt_p_eta_tilde;
        let y_alpha = y_beta * eta_norm;
        projected_step(
            &mut self.alpha_hat,
            &y_alpha,
            &self.gamma,
            &self.alpha_bound,
            dt_s,
        );
        projected_step(
            &mut self.beta_hat,
            &y_beta,
            &self.gamma,
            &self.beta_bound,
            dt_s,
        );
    }

    /// Zero both estimates.
    pub fn reset(&mut self) {
        self.alpha_hat = Vector6::zeros();
        self.beta_hat = Vector6::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bound() -> ProjectionBound {
        ProjectionBound {
            max: [1.0, 2.0, 3.0, 0.5, 0.5, 0.5],
            epsilon: 0.1,
        }
    }

    #[test]
    fn interior_is_unmodified() {
        let theta = Vector6::zeros();
        let y = Vector6::from([1.0, -2.0, 3.0, 0.0, 0.1, 0.0]);
        let g = Matrix6::identity() * 2.0;
        assert_eq!(projection(&theta, &y, &g, &bound()), g * y);
    }

    #[test]
    fn outward_push_on_the_bound_is_removed() {
        // On the bound (f = 1), a push along the gradient yields no outward motion.
        let mut theta = Vector6::zeros();
        theta[0] = 1.0;
        let y = Vector6::from([5.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let p = projection(&theta, &y, &Matrix6::identity(), &bound());
        assert!(p[0].abs() < 1e-12);
        // Inward pushes are untouched.
        let p_in = projection(&theta, &(-y), &Matrix6::identity(), &bound());
        assert_eq!(p_in, -y);
    }
}
