//! Settings of the MRA-WBC, with defaults, units and tuning hints; validated once in
//! [`crate::MraWbc::new`] (by `WbcSettings::validate`).

use crate::adaptation::{Matrix6, ProjectionBound};
use crate::messages::WbcError;
use crate::qp::QpSettings;

/// Number of tangent (velocity) coordinates, 6 floating-base + 12 joints: the model's own, so
/// every per-coordinate setting has exactly one entry per coordinate of `quad_model`'s `v`.
pub use quad_model::NV;

/// How the CLF condition Ψ_clf = V̇ + λV ≤ 0 enters the QP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClfMode {
    /// Ψ_clf ≤ δ with a slack δ ≥ 0 penalized by `linear`·δ + `quadratic`·δ². The CLF row is
    /// normalized by the norm of its row over the decision vector, so δ is in units of μ (m/s², rad/s²): `linear` is the cost of one
    /// unit of acceleration by which the CLF is relaxed, to compare with W_μ. This is the
    /// default: when torque limits or friction make the CLF unattainable the QP stays feasible
    /// and the controller does the best it can (reported as [`crate::WbcStatus::ClfRelaxed`]).
    Soft {
        /// Linear penalty of δ (exact-penalty part; larger than the CLF multiplier ⇒ δ = 0).
        linear: f64,
        /// Quadratic penalty of δ (keeps the Hessian positive definite).
        quadratic: f64,
    },
    /// Ψ_clf ≤ 0 strictly. When it cannot be met the QP is infeasible and the controller sends
    /// the safe command (for tests and comparisons).
    Hard,
    /// No CLF row (the μ cost alone; for comparisons).
    Off,
}

/// How λ of the CLF condition is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClfRate {
    /// λ in 1/s.
    Absolute(f64),
    /// λ as a fraction of the decay rate that the PD law μ = −K_P e − K_D ė itself guarantees
    /// for V (min over coordinates of the smallest generalized eigenvalue of (Q_L, P)); a
    /// fraction < 1 keeps the PD law feasible for the CLF row, so the slack is only needed when
    /// other constraints bind.
    FractionOfPd(f64),
}

/// Gains, weights and limits of the MRA-WBC. Coordinates follow the tangent space
/// v = [v_base_local (3), ω_base_local (3), q̇_j (12)].
#[derive(Clone, Debug, PartialEq)]
pub struct WbcSettings {
    /// K_P per tangent coordinate (1/s²). Defaults: base position 100, base orientation 150,
    /// joints 100. Higher is stiffer tracking but needs more torque authority.
    pub k_p: [f64; NV],
    /// K_D per tangent coordinate (1/s). Defaults: critically damped, 2√K_P.
    pub k_d: [f64; NV],
    /// Q_L = diag(q_pos, q_vel): weight of e and ė in −V̇ of the PD law. Default q_pos = K_P,
    /// q_vel = 1, which makes V decay at a rate close to the PD law's own (≈0.6 √K_P); with
    /// Q_L = I the CLF would be needlessly slow on the position errors.
    pub q_l_pos: [f64; NV],
    /// Velocity part of Q_L (see `q_l_pos`).
    pub q_l_vel: [f64; NV],
    /// λ of Ψ_clf = V̇ + λV ≤ 0. Default 0.8 of the PD rate.
    pub clf_rate: ClfRate,
    /// CLF handling. Default soft with linear 1e3 and quadratic 1e3 (per (m/s²)).
    pub clf_mode: ClfMode,
    /// W_μ per tangent coordinate (cost μᵀW_μμ, per (m/s²)² or (rad/s²)²). Default 1 on every
    /// coordinate. Relative to W_F it sets how much the QP prefers changing the motion over
    /// changing the forces from F_opt. Much cheaper joint rows (e.g. 0.1) let the min-norm CLF
    /// solution settle into a tilted stance under a payload error (seen as a 5° roll in the
    /// closed-loop test), because the CLF is then met mostly through joint-space corrections.
    pub w_mu: [f64; NV],
    /// W_μ of each joint row of a *swing* leg, per (rad/s²)², replacing that row's `w_mu`
    /// while the leg swings. Default 1e-3: a swing leg's joints are the swing-foot task's to
    /// move, and must be much cheaper than the base. With the stance value 1 the QP served the
    /// swing-foot task by accelerating the base instead (a foot acceleration of a few m/s² costs
    /// ~25x less through μ_b than through joint accelerations ≈5x larger): on a Go1 walking at
    /// 0.3 m/s the stance feet pushed forward at their friction limit against a planned
    /// deceleration of 2 m/s², and the robot ran ahead of its plan until it fell.
    pub w_mu_swing: f64,
    /// W_F: weight of (F − F_opt)ᵀ(F − F_opt) per leg and axis, per N². Default 1e-3.
    pub w_force: f64,
    /// W_p: weight of the swing-foot acceleration task per (m/s²)². Default 1000: a foot
    /// acceleration needs joint accelerations ≈5x larger (leg lever ≈0.2 m), so with W_μ = 1 a
    /// weight of 10 tracks only a third of a_cmd (≈3 cm lag on a 6 cm step in the test), 1000
    /// tracks within a few mm.
    pub w_foot: f64,
    /// Swing-foot PD on (p_foot_d, v_foot_d) in world frame: a_cmd = a_foot_d + K_p Δp + K_d Δv.
    /// Default 400 1/s².
    pub foot_kp: f64,
    /// Swing-foot velocity gain. Default 40 1/s.
    pub foot_kd: f64,
    /// Coulomb friction coefficient μ_friction of the ground. The QP uses the 4-sided pyramid
    /// inscribed in the cone, |f_x|, |f_y| ≤ (μ_friction/√2) f_z, so every admitted force is
    /// inside the true cone. Default 0.6.
    pub friction: f64,
    /// Minimum normal force of a stance foot (N). Default 5 (keeps contact definite).
    pub f_normal_min: f64,
    /// Maximum normal force of a stance foot (N). Default 500.
    pub f_normal_max: f64,
    /// Fraction of the model's torque limits used as the QP bound (margin for the motor's own
    /// PD term and model error). Default 0.95.
    pub torque_limit_fraction: f64,
    /// Γ of the adaptation laws (6 x 6 SPD, floating-base rows). Default diag(200, 200, 200,
    /// 100, 100, 100): a 3 kg payload error on a 20 kg robot is learnt in ≈2 s in the closed-loop
    /// test. Larger adapts faster but amplifies noise; halve it if θ̂ chatters.
    pub gamma: Matrix6,
    /// Bound of α̂ (coefficient of ‖η‖; units m/s² per unit ‖η‖). Default 20 on each row.
    pub alpha_bound: ProjectionBound,
    /// Bound of β̂ (m/s² on linear rows, rad/s² on angular rows). Default 6 m/s² (60% of g)
    /// linear, 20 rad/s² angular.
    pub beta_bound: ProjectionBound,
    /// Start with adaptation on. Default true.
    pub adaptation: bool,
    /// Reset the reference model onto the measured state when ‖η̂ − η‖ exceeds this (guards
    /// against wind-up after a fall or a large push). Default 1.0.
    pub reference_reset_threshold: f64,
    /// Motor PD gains sent with the torque for stance joints (N·m/rad, N·m·s/rad). Default 0, 0
    /// (pure torque, as in the paper); a small kd (≈0.5) damps hardware vibration.
    pub stance_motor_kp: f64,
    /// See `stance_motor_kp`.
    pub stance_motor_kd: f64,
    /// Motor PD gains for swing joints. Default 0, 0. A nonzero kp pulls towards q_opt's joint
    /// angles, which must then be consistent with the swing-foot path (the WBC itself tracks
    /// p_foot_d, not the swing-leg joints of q_opt).
    pub swing_motor_kp: f64,
    /// See `swing_motor_kp`.
    pub swing_motor_kd: f64,
    /// Safe command when no valid QP solution exists: motor PD towards q_opt's joints with zero
    /// torque (N·m/rad). Default 20.
    pub safe_kp: f64,
    /// Damping of the safe command (N·m·s/rad). Default 2.
    pub safe_kd: f64,
    /// Settings of both QP solves. Default: 200 iterations, tolerance 1e-9, warm start.
    pub qp: QpSettings,
}

impl Default for WbcSettings {
    fn default() -> Self {
        let k_p: [f64; NV] = core::array::from_fn(|i| match i {
            0..=2 => 100.0,
            3..=5 => 150.0,
            _ => 100.0,
        });
        let k_d: [f64; NV] = core::array::from_fn(|i| 2.0 * libm::sqrt(k_p[i]));
        let w_mu = [1.0; NV];
        let mut gamma = Matrix6::zeros();
        for k in 0..6 {
            gamma[(k, k)] = if k < 3 { 200.0 } else { 100.0 };
        }
        Self {
            k_p,
            k_d,
            q_l_pos: k_p,
            q_l_vel: [1.0; NV],
            clf_rate: ClfRate::FractionOfPd(0.8),
            clf_mode: ClfMode::Soft {
                linear: 1e3,
                quadratic: 1e3,
            },
            w_mu,
            w_mu_swing: 1e-3,
            w_force: 1e-3,
            w_foot: 1000.0,
            foot_kp: 400.0,
            foot_kd: 40.0,
            friction: 0.6,
            f_normal_min: 5.0,
            f_normal_max: 500.0,
            torque_limit_fraction: 0.95,
            gamma,
            alpha_bound: ProjectionBound {
                max: [20.0; 6],
                epsilon: 0.1,
            },
            beta_bound: ProjectionBound {
                max: [6.0, 6.0, 6.0, 20.0, 20.0, 20.0],
                epsilon: 0.1,
            },
            adaptation: true,
            reference_reset_threshold: 1.0,
            stance_motor_kp: 0.0,
            stance_motor_kd: 0.0,
            swing_motor_kp: 0.0,
            swing_motor_kd: 0.0,
            safe_kp: 20.0,
            safe_kd: 2.0,
            qp: QpSettings::default(),
        }
    }
}

impl WbcSettings {
    /// Checks every weight, limit and gain once, before the controller is built: each must be
    /// finite and of the sign its meaning requires (the Lyapunov equation is checked where P is
    /// solved). The error names the first offending setting.
    pub(crate) fn validate(&self) -> Result<(), WbcError> {
        let s = self;
        if !s.w_mu.iter().all(|w| finite_positive(*w)) {
            return Err(WbcError::InvalidSetting("w_mu"));
        }
        if !finite_positive(s.w_mu_swing) {
            return Err(WbcError::InvalidSetting("w_mu_swing"));
        }
        if !finite_positive(s.w_force) {
            return Err(WbcError::InvalidSetting("w_force"));
        }
        if !finite_nonnegative(s.w_foot)
            || !finite_nonnegative(s.foot_kp)
            || !finite_nonnegative(s.foot_kd)
        {
            return Err(WbcError::InvalidSetting("w_foot/foot_kp/foot_kd"));
        }
        if !finite_positive(s.friction) {
            return Err(WbcError::InvalidSetting("friction"));
        }
        if !(finite_nonnegative(s.f_normal_min)
            && s.f_normal_max.is_finite()
            && s.f_normal_max > s.f_normal_min)
        {
            return Err(WbcError::InvalidSetting("f_normal_min/f_normal_max"));
        }
        if !(finite_positive(s.torque_limit_fraction) && s.torque_limit_fraction <= 1.0) {
            return Err(WbcError::InvalidSetting("torque_limit_fraction"));
        }
        if let ClfMode::Soft { linear, quadratic } = s.clf_mode
            && !(finite_nonnegative(linear) && finite_positive(quadratic))
        {
            return Err(WbcError::InvalidSetting("clf_mode"));
        }
        let gamma_sym = (s.gamma - s.gamma.transpose()).amax() <= 1e-12 * s.gamma.amax();
        if !gamma_sym || !s.gamma.iter().all(|g| g.is_finite()) || s.gamma.cholesky().is_none() {
            return Err(WbcError::InvalidSetting(
                "gamma (must be symmetric positive definite)",
            ));
        }
        if !s.alpha_bound.is_valid() || !s.beta_bound.is_valid() {
            return Err(WbcError::InvalidSetting("alpha_bound/beta_bound"));
        }
        if !finite_positive(s.reference_reset_threshold) {
            return Err(WbcError::InvalidSetting("reference_reset_threshold"));
        }
        let motor = [
            s.stance_motor_kp,
            s.stance_motor_kd,
            s.swing_motor_kp,
            s.swing_motor_kd,
            s.safe_kp,
            s.safe_kd,
        ];
        if !motor.iter().all(|g| finite_nonnegative(*g)) {
            return Err(WbcError::InvalidSetting("motor gains"));
        }
        if s.qp.max_iterations == 0 || !finite_positive(s.qp.feasibility_tolerance) {
            return Err(WbcError::InvalidSetting("qp"));
        }
        Ok(())
    }
}

fn finite_positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn finite_nonnegative(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}
