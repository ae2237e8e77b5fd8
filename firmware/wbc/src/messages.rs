//! The values the controller exchanges with the loop: the plan sample it tracks
//! ([`WbcReference`], defined by the `robot_plan` crate), what a tick returns ([`WbcOutput`]: torques, the hybrid command for the
//! HAL, [`WbcDiagnostics`] with a [`WbcStatus`]), why construction fails ([`WbcError`]), and the
//! check every input passes before a tick uses it.
//!
//! Kept apart from the controller so that a reader of the loop (or of a log) finds the whole
//! interface in one place, and the controller module holds only the algorithm.

use hal::RobotCommand;
use nalgebra::Vector3;
use quad_model::{ConfigVector, N_LEGS, NJ, NV, TangentVector};

use crate::lyapunov::LyapunovError;
use crate::qp::QpInfo;

/// Largest magnitude accepted for any input entry (the plan crate's bound, shared with its
/// message check).
pub use robot_plan::MAX_INPUT_MAGNITUDE;
/// What the WBC tracks this tick: the plan crate's per-tick sample (one definition for planner
/// and firmware; `robot_plan::PlanMessage::sample` gives it at the tick time). Its feet are the
/// model's foot point (sphere centre), as the WBC's kinematics computes them.
pub use robot_plan::PlanSample as WbcReference;
pub(crate) use robot_plan::bounded;

/// Quaternion (x, y, z, w) of `q` scaled to unit norm, if its norm is within 10 % of 1
/// (estimators and integrators drift slightly; anything further off is not a rotation).
fn normalized(q: &ConfigVector) -> Option<ConfigVector> {
    let n2 = q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6];
    if !(n2 > 0.81 && n2 < 1.21) {
        return None;
    }
    let inv = 1.0 / libm::sqrt(n2);
    let mut out = *q;
    for k in 3..7 {
        out[k] *= inv;
    }
    Some(out)
}

/// The inputs of a tick as the controller uses them: `q` and the plan's `q_opt` with unit
/// quaternions; `None` when any input is unusable (NaN/∞, an entry beyond
/// [`MAX_INPUT_MAGNITUDE`], a quaternion more than 10 % off unit norm, dt outside (0, 0.1] s).
pub(crate) fn validate_inputs(
    q: &ConfigVector,
    v: &TangentVector,
    reference: &WbcReference,
    dt_s: f64,
) -> Option<(ConfigVector, WbcReference)> {
    // `bounded` is false for NaN and ±∞ too.
    let finite = q.iter().all(|x| bounded(*x))
        && v.iter().all(|x| bounded(*x))
        && reference.is_bounded()
        && dt_s.is_finite()
        && dt_s > 0.0
        && dt_s <= 0.1;
    if !finite {
        return None;
    }
    let (q_unit, q_opt_unit) = (normalized(q)?, normalized(&reference.q_opt)?);
    let mut reference_unit = *reference;
    reference_unit.q_opt = q_opt_unit;
    Some((q_unit, reference_unit))
}

/// Outcome of a tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WbcStatus {
    /// The QP was solved with the CLF met (δ ≈ 0).
    Ok,
    /// The QP was solved with the CLF relaxed (δ > 0): tracking is as good as the limits allow.
    ClfRelaxed,
    /// The QP hit its iteration bound; the point was used with torques clamped to the limits.
    MaxIterations,
    /// The QP was infeasible (or numerically failed): the safe command was sent.
    QpFailed,
    /// A stance leg's Jacobian is singular (straight knee), so the stance condition cannot be
    /// turned into joint accelerations: the safe command was sent.
    SingularStanceLeg,
    /// Input with NaN/∞ or an entry beyond [`MAX_INPUT_MAGNITUDE`], a quaternion whose norm is
    /// more than 10 % off (smaller drift is normalized away) or a bad dt: the safe command was
    /// sent, no internal state was updated and both QP summaries read `Unsolved`.
    InvalidInput,
}

/// Per-tick diagnostics. When the safe command was sent, the fields describing the solution
/// (`mu`, `forces`, `psi_clf`, `clf_slack`, constraint activity) are zero; on rejected input both
/// QP summaries are `Unsolved`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WbcDiagnostics {
    /// Outcome of the tick.
    pub status: WbcStatus,
    /// The WBC QP's solve summary.
    pub qp: QpInfo,
    /// The reference WBC QP's summary (status `Unsolved` when adaptation is off).
    pub reference_qp: QpInfo,
    /// V = ηᵀPη at the measured state.
    pub v_clf: f64,
    /// Ψ_clf = V̇ + λV at the solution (≤ δ).
    pub psi_clf: f64,
    /// CLF slack δ at the solution (m/s²).
    pub clf_slack: f64,
    /// λ in use (1/s).
    pub clf_rate: f64,
    /// ‖η‖ and ‖η̃‖ = ‖η̂ − η‖.
    pub eta_norm: f64,
    /// See `eta_norm`.
    pub eta_tilde_norm: f64,
    /// θ̂ = α̂‖η‖ + β̂ (floating-base rows; m/s², rad/s²).
    pub theta_hat: [f64; 6],
    /// α̂.
    pub alpha_hat: [f64; 6],
    /// β̂.
    pub beta_hat: [f64; 6],
    /// μ_nom from the QP (18).
    pub mu: [f64; NV],
    /// Foot forces of the solution (world, N).
    pub forces: [Vector3<f64>; N_LEGS],
    /// Bit j set: joint j's torque limit is active.
    pub torque_limits_active: u16,
    /// Bit i set: a friction-pyramid or normal-force row of leg i is active.
    pub friction_active: u8,
    /// The CLF row is active.
    pub clf_active: bool,
    /// ‖p_foot − p_proj‖ per leg (m), the foothold error of the paper's cost.
    pub foothold_error: [f64; N_LEGS],
    /// Whether the reference model was reset onto the measured state this tick.
    pub reference_reset: bool,
}

impl WbcDiagnostics {
    /// Before the first tick: no solve yet, the status of rejected input, λ already known.
    pub(crate) fn initial(clf_rate: f64) -> Self {
        WbcDiagnostics {
            status: WbcStatus::InvalidInput,
            qp: QpInfo::UNSOLVED,
            reference_qp: QpInfo::UNSOLVED,
            v_clf: 0.0,
            psi_clf: 0.0,
            clf_slack: 0.0,
            clf_rate,
            eta_norm: 0.0,
            eta_tilde_norm: 0.0,
            theta_hat: [0.0; 6],
            alpha_hat: [0.0; 6],
            beta_hat: [0.0; 6],
            mu: [0.0; NV],
            forces: [Vector3::zeros(); N_LEGS],
            torque_limits_active: 0,
            friction_active: 0,
            clf_active: false,
            foothold_error: [0.0; N_LEGS],
            reference_reset: false,
        }
    }

    /// Records `status` for a tick whose solution was not applied: an earlier tick's μ, forces
    /// and constraint activity must not be read as this tick's.
    pub(crate) fn clear_solution(&mut self, status: WbcStatus) {
        self.status = status;
        self.mu = [0.0; NV];
        self.forces = [Vector3::zeros(); N_LEGS];
        self.psi_clf = 0.0;
        self.clf_slack = 0.0;
        self.torque_limits_active = 0;
        self.friction_active = 0;
        self.clf_active = false;
    }
}

/// What a tick produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WbcOutput {
    /// Joint torques (N·m), motor order.
    pub tau: [f64; NJ],
    /// The hybrid command for the HAL (q = q_opt's joints, dq = v_opt's, tau, kp, kd).
    pub command: RobotCommand,
    /// Diagnostics.
    pub diagnostics: WbcDiagnostics,
}

/// Why construction failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WbcError {
    /// K_P, K_D or Q_L not strictly positive: no Lyapunov matrix.
    Lyapunov(LyapunovError),
    /// A weight, limit or gain is negative, zero where it must be positive, or not finite; the
    /// string names it.
    InvalidSetting(&'static str),
}

impl core::fmt::Display for WbcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WbcError::Lyapunov(e) => write!(f, "Lyapunov equation: {e:?}"),
            WbcError::InvalidSetting(name) => write!(f, "invalid WBC setting: {name}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for WbcError {}
