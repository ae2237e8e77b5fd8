//! The MRA-WBC tick: tracking error, reference model with its reference WBC, adaptive WBC,
//! adaptation laws and the hybrid motor command.
//!
//! One tick (paper Fig. 1, MRA-WBC block):
//! 1. validate the inputs (finite, unit quaternion, sane dt); bad input → safe command;
//! 2. nominal-model kinematics and dynamics at the measured state; η = [q ⊖ q_opt; v − v_opt];
//! 3. reference model (adaptation on): the nominal robot's state (q̂, v̂), its own kinematics
//!    and dynamics, and the *reference WBC* (same QP, no adaptive term) giving μ̂_nom;
//! 4. θ̂ = α̂‖η‖ + β̂ and μ_adapt = −θ̂ on the floating-base rows;
//! 5. the WBC QP at the measured state around ν̈_d + μ_adapt → μ_nom, F, τ;
//! 6. adaptation laws with η̃ = η̂ − η; then the reference model is integrated one step with
//!    ν̈̂ = ν̈_d + μ̂_nom (semi-implicit Euler on the Lie group);
//! 7. the per-motor hybrid command (q_opt, q̇_opt, τ, Kp, Kd) in f32.
//!
//! The reference model is kept as a robot state rather than as an error state η̂ so that a jump
//! of the plan (q_opt) moves η and η̂ alike and does not show up as η̃.
#![allow(non_snake_case)]
// Index loops follow the per-joint / per-leg notation of the equations.
#![allow(clippy::needless_range_loop)]

use hal::{MotorCommand, RobotCommand};
use nalgebra::{SVector, Vector3};
use quad_model::{
    ConfigVector, Data, Model, TangentVector, compute_foot_bias_accelerations,
    compute_foot_jacobians, crba, difference, integrate, nonlinear_effects,
};

use crate::adaptation::{Adaptation, Vector6};
use crate::formulation::{
    ClfTerms, EtaVector, N_EQ, N_IN, N_LEGS, N_X, PMatrix, ROW_CLF, ROW_FRICTION, Reduction,
    RigidBodyTerms, TaskTargets, WbcQp, X_SLACK, formulate_wbc, joint_torques,
};
use crate::lyapunov::{LyapunovError, lyapunov_block, lyapunov_diagonal};
use crate::qp::{QpInfo, QpSolver, QpStatus};
use crate::settings::{ClfMode, ClfRate, NV, WbcSettings};

/// What the WBC tracks this tick (from the local MPC plan). World-frame feet, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WbcReference {
    /// Planned configuration (base pose and joint angles).
    pub q_opt: ConfigVector,
    /// Planned generalized velocity (base-local twist, joint rates).
    pub v_opt: TangentVector,
    /// Desired generalized acceleration ν̈_d (feed-forward; zeros when unknown).
    pub vdot_d: TangentVector,
    /// Planned ground-reaction forces F_opt on the robot (world, N); ignored for swing legs.
    pub f_opt: [Vector3<f64>; 4],
    /// Stance (true) / swing per leg, Unitree order FR, FL, RR, RL.
    pub contact: [bool; 4],
    /// Swing-foot desired position (world, m).
    pub p_foot_d: [Vector3<f64>; 4],
    /// Swing-foot desired velocity (world, m/s).
    pub v_foot_d: [Vector3<f64>; 4],
    /// Swing-foot desired acceleration (world, m/s²).
    pub a_foot_d: [Vector3<f64>; 4],
    /// Projected safe footholds (touchdown targets; reported as foothold errors).
    pub p_proj: [Vector3<f64>; 4],
}

impl WbcReference {
    /// Standing still at `q_opt` on four feet, each carrying a quarter of `weight_n` (N); the
    /// foot targets are zero (set them with [`WbcReference::with_footholds`]).
    pub fn standing(q_opt: ConfigVector, weight_n: f64) -> Self {
        Self {
            q_opt,
            v_opt: TangentVector::zeros(),
            vdot_d: TangentVector::zeros(),
            f_opt: [Vector3::new(0.0, 0.0, weight_n / 4.0); 4],
            contact: [true; 4],
            p_foot_d: [Vector3::zeros(); 4],
            v_foot_d: [Vector3::zeros(); 4],
            a_foot_d: [Vector3::zeros(); 4],
            p_proj: [Vector3::zeros(); 4],
        }
    }

    /// The same plan with `feet` (world) as the swing targets and projected footholds of every
    /// leg (e.g. the measured stance feet), so that `foothold_error` means something.
    pub fn with_footholds(mut self, feet: [Vector3<f64>; 4]) -> Self {
        self.p_foot_d = feet;
        self.p_proj = feet;
        self
    }

    fn is_bounded(&self) -> bool {
        let v3 = |a: &[Vector3<f64>; 4]| a.iter().all(|v| v.iter().all(|x| bounded(*x)));
        self.q_opt.iter().all(|x| bounded(*x))
            && self.v_opt.iter().all(|x| bounded(*x))
            && self.vdot_d.iter().all(|x| bounded(*x))
            && v3(&self.f_opt)
            && v3(&self.p_foot_d)
            && v3(&self.v_foot_d)
            && v3(&self.a_foot_d)
            && v3(&self.p_proj)
    }
}

/// Largest magnitude accepted for any input entry (SI units: m, rad, m/s, N, ...). Far beyond
/// any physical state, but small enough that squares in V = ηᵀPη, the QP data and the f32 motor
/// command stay finite: a finite 1e300 would otherwise turn into ∞ and then NaN (0·∞) downstream.
pub const MAX_INPUT_MAGNITUDE: f64 = 1e6;

fn bounded(x: f64) -> bool {
    x.abs() <= MAX_INPUT_MAGNITUDE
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
    pub mu: [f64; 18],
    /// Foot forces of the solution (world, N).
    pub forces: [Vector3<f64>; 4],
    /// Bit j set: joint j's torque limit is active.
    pub torque_limits_active: u16,
    /// Bit i set: a friction-pyramid or normal-force row of leg i is active.
    pub friction_active: u8,
    /// The CLF row is active.
    pub clf_active: bool,
    /// ‖p_foot − p_proj‖ per leg (m), the foothold error of the paper's cost.
    pub foothold_error: [f64; 4],
    /// Whether the reference model was reset onto the measured state this tick.
    pub reference_reset: bool,
}

/// What a tick produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WbcOutput {
    /// Joint torques (N·m), motor order.
    pub tau: [f64; 12],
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

/// Everything one WBC solve needs besides the settings: model data and its QP.
#[derive(Clone, Debug)]
struct WbcStage {
    data: Data,
    qp: WbcQp,
    solver: QpSolver<N_X, N_EQ, N_IN>,
    reduction: Reduction,
}

impl WbcStage {
    fn new(model: &Model, settings: &WbcSettings) -> Self {
        Self {
            data: Data::new(model),
            qp: WbcQp::new(),
            solver: QpSolver::new(settings.qp),
            reduction: Reduction::default(),
        }
    }

    /// Kinematics and dynamics of the nominal model at (q, v).
    fn update_model(&mut self, model: &Model, q: &ConfigVector, v: &TangentVector) {
        compute_foot_jacobians(model, &mut self.data, q);
        compute_foot_bias_accelerations(model, &mut self.data, q, v);
        crba(model, &mut self.data, q);
        nonlinear_effects(model, &mut self.data, q, v);
    }

    fn terms(&self) -> RigidBodyTerms<'_> {
        rigid_body_terms(&self.data)
    }

    fn solve(
        &mut self,
        settings: &WbcSettings,
        reference: &WbcReference,
        vdot_ff: &TangentVector,
        clf: &ClfTerms,
        lambda: f64,
        tau_max: &[f64; 12],
    ) -> QpInfo {
        let targets = TaskTargets {
            vdot_feedforward: vdot_ff,
            f_opt: &reference.f_opt,
            contact: &reference.contact,
            p_foot_d: &reference.p_foot_d,
            v_foot_d: &reference.v_foot_d,
            a_foot_d: &reference.a_foot_d,
        };
        // A borrow of `data` alone, so `qp` can be borrowed mutably beside it.
        let terms = rigid_body_terms(&self.data);
        self.reduction = formulate_wbc(
            &mut self.qp,
            settings,
            &terms,
            &targets,
            clf,
            lambda,
            tau_max,
        );
        if self.reduction.singular_leg.is_some() {
            return QpInfo {
                status: QpStatus::InvalidInput,
                iterations: 0,
                objective: f64::INFINITY,
                active_inequalities: 0,
            };
        }
        self.solver.solve(&self.qp)
    }
}

/// μ_adapt over all 18 coordinates from its floating-base part `mu_base` (= −θ̂).
///
/// θ̂ lives on the floating-base rows only (Γ is 6 x 6), but a base acceleration of a robot
/// standing on its feet implies joint accelerations: a stance foot stays put, so
/// J_{i,b} μ_b + J_{i,j} μ_j = 0 with J_{i,j} the 3 x 3 block of leg i's joints. Completing μ_adapt
/// this way matters: left at zero on the joint rows, the QP's stance rows would have to add the
/// leg motion to μ_nom, and minimizing ‖μ_nom‖ would then cancel the adaptive base acceleration
/// instead of the leg motion. Swing legs get no adaptive joint acceleration; a (near-)singular
/// leg (straight knee) gets none either rather than a huge one.
pub fn adaptive_acceleration(data: &Data, contact: &[bool; 4], mu_base: &Vector6) -> TangentVector {
    let mut mu = TangentVector::zeros();
    for k in 0..6 {
        mu[k] = mu_base[k];
    }
    for (i, stance) in contact.iter().enumerate() {
        if !stance {
            continue;
        }
        let j = &data.foot_jacobian[i];
        let j_leg: nalgebra::Matrix3<f64> = j.fixed_view::<3, 3>(0, 6 + 3 * i).into_owned();
        let j_base: nalgebra::SMatrix<f64, 3, 6> = j.fixed_view::<3, 6>(0, 0).into_owned();
        let rhs = -(j_base * mu_base);
        let det = j_leg.determinant();
        let scale = j_leg.amax().max(f64::MIN_POSITIVE);
        if det.abs() <= 1e-6 * scale * scale * scale {
            continue;
        }
        if let Some(inv) = j_leg.try_inverse() {
            let mj = inv * rhs;
            for a in 0..3 {
                mu[6 + 3 * i + a] = mj[a];
            }
        }
    }
    mu
}

/// The model-reference adaptive whole-body controller. Construct once with [`MraWbc::new`]
/// (allocation-free afterwards); call [`MraWbc::tick`] at the loop rate.
#[derive(Clone, Debug)]
pub struct MraWbc {
    model: Model,
    settings: WbcSettings,
    p_mat: PMatrix,
    lambda: f64,
    tau_max: [f64; 12],
    real: WbcStage,
    reference: WbcStage,
    adaptation: Adaptation,
    adaptation_on: bool,
    /// Reference-model state (q̂, v̂); `None` until the first valid tick or after a reset.
    q_hat: ConfigVector,
    v_hat: TangentVector,
    reference_valid: bool,
    output: WbcOutput,
}

fn finite_positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn finite_nonnegative(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

impl MraWbc {
    /// Builds the controller for the *nominal* model (the robot plus whatever payload share it
    /// assumes, e.g. via `Model::add_base_point_mass`). Solves the Lyapunov equation for P and
    /// validates every setting; all storage is sized here.
    pub fn new(model_nominal: &Model, settings: WbcSettings) -> Result<Self, WbcError> {
        let s = &settings;
        if !s.w_mu.iter().all(|w| finite_positive(*w)) {
            return Err(WbcError::InvalidSetting("w_mu"));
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
        let p_mat = lyapunov_diagonal::<{ 2 * NV }>(&s.k_p, &s.k_d, &s.q_l_pos, &s.q_l_vel)
            .map_err(WbcError::Lyapunov)?;
        // The PD law's guaranteed decay rate of V: per coordinate the smallest root of
        // det(Q − λP) = 0, then the minimum over coordinates.
        let mut pd_rate = f64::INFINITY;
        for i in 0..NV {
            let (p_ee, p_ed, p_dd) = lyapunov_block(s.k_p[i], s.k_d[i], s.q_l_pos[i], s.q_l_vel[i])
                .map_err(WbcError::Lyapunov)?;
            let (q1, q2) = (s.q_l_pos[i], s.q_l_vel[i]);
            let a = p_ee * p_dd - p_ed * p_ed;
            let b = q1 * p_dd + q2 * p_ee;
            let c = q1 * q2;
            let disc = libm::sqrt((b * b - 4.0 * a * c).max(0.0));
            pd_rate = pd_rate.min((b - disc) / (2.0 * a));
        }
        let lambda = match s.clf_rate {
            ClfRate::Absolute(l) => l,
            ClfRate::FractionOfPd(f) => f * pd_rate,
        };
        if !finite_nonnegative(lambda) {
            return Err(WbcError::InvalidSetting("clf_rate"));
        }
        let limits = model_nominal.limits();
        let tau_max: [f64; 12] =
            core::array::from_fn(|j| limits.tau_max[j] * s.torque_limit_fraction);
        if !tau_max.iter().all(|t| finite_positive(*t)) {
            return Err(WbcError::InvalidSetting("model torque limits"));
        }
        let adaptation = Adaptation {
            alpha_hat: Vector6::zeros(),
            beta_hat: Vector6::zeros(),
            gamma: s.gamma,
            alpha_bound: s.alpha_bound,
            beta_bound: s.beta_bound,
        };
        let real = WbcStage::new(model_nominal, s);
        let reference = WbcStage::new(model_nominal, s);
        let q0 = model_nominal.standing_configuration(0.3);
        let adaptation_on = s.adaptation;
        let mut wbc = Self {
            model: model_nominal.clone(),
            settings,
            p_mat,
            lambda,
            tau_max,
            real,
            reference,
            adaptation,
            adaptation_on,
            q_hat: q0,
            v_hat: TangentVector::zeros(),
            reference_valid: false,
            output: WbcOutput {
                tau: [0.0; 12],
                command: RobotCommand::damping(0.0),
                diagnostics: WbcDiagnostics {
                    status: WbcStatus::InvalidInput,
                    qp: QpInfo::UNSOLVED,
                    reference_qp: QpInfo::UNSOLVED,
                    v_clf: 0.0,
                    psi_clf: 0.0,
                    clf_slack: 0.0,
                    clf_rate: lambda,
                    eta_norm: 0.0,
                    eta_tilde_norm: 0.0,
                    theta_hat: [0.0; 6],
                    alpha_hat: [0.0; 6],
                    beta_hat: [0.0; 6],
                    mu: [0.0; 18],
                    forces: [Vector3::zeros(); 4],
                    torque_limits_active: 0,
                    friction_active: 0,
                    clf_active: false,
                    foothold_error: [0.0; 4],
                    reference_reset: false,
                },
            },
        };
        wbc.output.command = wbc.safe_command(&q0);
        Ok(wbc)
    }

    /// Switches the adaptation on or off. Off: θ̂ = 0, the reference model is not run (its QP is
    /// skipped); switching on starts from zero estimates and a reference model on the measured
    /// state.
    pub fn set_adaptation(&mut self, on: bool) {
        if on != self.adaptation_on {
            self.adaptation.reset();
            self.reference_valid = false;
            self.reference.solver.reset_warm_start();
        }
        self.adaptation_on = on;
    }

    /// Whether adaptation is on.
    pub fn adaptation(&self) -> bool {
        self.adaptation_on
    }

    /// Zeroes the estimates and re-seeds the reference model at the next tick (e.g. after the
    /// robot was put down again).
    pub fn reset(&mut self) {
        self.adaptation.reset();
        self.reference_valid = false;
        self.real.solver.reset_warm_start();
        self.reference.solver.reset_warm_start();
    }

    /// The settings in use.
    pub fn settings(&self) -> &WbcSettings {
        &self.settings
    }

    /// The Lyapunov matrix P (36 x 36) of V = ηᵀPη.
    pub fn p_mat(&self) -> &PMatrix {
        &self.p_mat
    }

    /// λ of the CLF condition (1/s).
    pub fn clf_rate(&self) -> f64 {
        self.lambda
    }

    /// The torque bounds used by the QP (model limits times `torque_limit_fraction`).
    pub fn torque_bounds(&self) -> &[f64; 12] {
        &self.tau_max
    }

    /// The WBC QP of the last tick, as solved (for tests and offline analysis).
    pub fn last_qp(&self) -> &WbcQp {
        &self.real.qp
    }

    /// The solution x of the last WBC QP (layout in [`crate::formulation`]) and its summary.
    pub fn last_qp_solution(&self) -> (&SVector<f64, N_X>, &QpInfo) {
        (self.real.solver.solution(), self.real.solver.info())
    }

    /// The solution of the last reference WBC QP and its summary.
    pub fn last_reference_qp_solution(&self) -> (&SVector<f64, N_X>, &QpInfo) {
        (
            self.reference.solver.solution(),
            self.reference.solver.info(),
        )
    }

    /// The reference WBC QP of the last tick.
    pub fn last_reference_qp(&self) -> &WbcQp {
        &self.reference.qp
    }

    /// The last output.
    pub fn output(&self) -> &WbcOutput {
        &self.output
    }

    /// The adaptation state (α̂, β̂, Γ, bounds).
    pub fn adaptation_state(&self) -> &Adaptation {
        &self.adaptation
    }

    /// η = [q ⊖ q_opt; v − v_opt], with the rows of swing-leg joints set to zero.
    ///
    /// q ⊖ q_opt is `quad_model::difference` (the SE(3) log on the base, so the orientation
    /// error is a rotation vector, not a difference of Euler angles). A swing leg is steered by the
    /// swing-foot task towards p_foot_d instead; its joint angles in q_opt are not required to be
    /// consistent with that path (the planner plans feet, not swing-leg joints), and a CLF on them
    /// would fight the foot task.
    pub fn tracking_error(
        q: &ConfigVector,
        v: &TangentVector,
        reference: &WbcReference,
    ) -> EtaVector {
        let e = difference(&reference.q_opt, q);
        let mut eta = EtaVector::zeros();
        for k in 0..NV {
            let swing = k >= 6 && !reference.contact[(k - 6) / 3];
            if !swing {
                eta[k] = e[k];
                eta[NV + k] = v[k] - reference.v_opt[k];
            }
        }
        eta
    }

    /// The safe command: motor PD towards the planned joint angles with no torque.
    fn safe_command(&self, q_opt: &ConfigVector) -> RobotCommand {
        let mut command = RobotCommand::damping(self.settings.safe_kd as f32);
        for (j, m) in command.motors.iter_mut().enumerate() {
            let qj = q_opt[7 + j];
            // Only a sane target: a huge finite f64 would become ±∞ as f32.
            if bounded(qj) {
                *m = MotorCommand::servo(
                    qj as f32,
                    0.0,
                    0.0,
                    self.settings.safe_kp as f32,
                    self.settings.safe_kd as f32,
                );
            }
        }
        command
    }

    fn fail(&mut self, status: WbcStatus, q_opt: &ConfigVector) -> &WbcOutput {
        let command = self.safe_command(q_opt);
        self.output.tau = [0.0; 12];
        self.output.command = command;
        // No solution was applied: an earlier tick's μ, forces and constraint activity must not
        // be read as this tick's.
        let d = &mut self.output.diagnostics;
        d.status = status;
        d.mu = [0.0; NV];
        d.forces = [Vector3::zeros(); N_LEGS];
        d.psi_clf = 0.0;
        d.clf_slack = 0.0;
        d.torque_limits_active = 0;
        d.friction_active = 0;
        d.clf_active = false;
        &self.output
    }

    /// The safe command for input that cannot be used; the QP summaries of an earlier tick must
    /// not be reported as this tick's.
    fn reject_input(&mut self, q_opt: &ConfigVector) -> &WbcOutput {
        self.output.diagnostics.qp = QpInfo::UNSOLVED;
        self.output.diagnostics.reference_qp = QpInfo::UNSOLVED;
        self.fail(WbcStatus::InvalidInput, q_opt)
    }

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

    fn inputs_valid(
        q: &ConfigVector,
        v: &TangentVector,
        reference: &WbcReference,
        dt_s: f64,
    ) -> bool {
        // `bounded` is false for NaN and ±∞ too.
        q.iter().all(|x| bounded(*x))
            && v.iter().all(|x| bounded(*x))
            && reference.is_bounded()
            && dt_s.is_finite()
            && dt_s > 0.0
            && dt_s <= 0.1
    }

    /// One control tick at the measured state (q, v) with the plan `reference`; `dt_s` is the
    /// time since the previous tick (1/800 s nominally), used to integrate the reference model
    /// and the adaptation laws. Never panics, never allocates, never returns NaN: on bad input
    /// or a failed QP the output holds the safe command and a status saying why.
    pub fn tick(
        &mut self,
        q: &ConfigVector,
        v: &TangentVector,
        reference: &WbcReference,
        dt_s: f64,
    ) -> &WbcOutput {
        if !Self::inputs_valid(q, v, reference, dt_s) {
            return self.reject_input(&reference.q_opt);
        }
        let (Some(q_unit), Some(q_opt_unit)) =
            (Self::normalized(q), Self::normalized(&reference.q_opt))
        else {
            return self.reject_input(&reference.q_opt);
        };
        let q = &q_unit;
        let mut reference_unit = *reference;
        reference_unit.q_opt = q_opt_unit;
        let reference = &reference_unit;
        let eta = Self::tracking_error(q, v, reference);
        let eta_norm = eta.norm();
        let clf = ClfTerms::new(&self.p_mat, &eta);

        // Reference model and its WBC.
        let mut reference_reset = false;
        let mut eta_tilde = EtaVector::zeros();
        let mut mu_hat = TangentVector::zeros();
        let mut reference_info = QpInfo::UNSOLVED;
        if self.adaptation_on {
            if self.reference_valid {
                let eta_hat = Self::tracking_error(&self.q_hat, &self.v_hat, reference);
                eta_tilde = eta_hat - eta;
                if eta_tilde.norm().is_nan()
                    || eta_tilde.norm() > self.settings.reference_reset_threshold
                {
                    self.reference_valid = false;
                }
            }
            if !self.reference_valid {
                self.q_hat = *q;
                self.v_hat = *v;
                self.reference_valid = true;
                reference_reset = true;
                eta_tilde = EtaVector::zeros();
            }
            let eta_hat = eta + eta_tilde;
            let clf_hat = ClfTerms::new(&self.p_mat, &eta_hat);
            let (q_hat, v_hat) = (self.q_hat, self.v_hat);
            self.reference.update_model(&self.model, &q_hat, &v_hat);
            reference_info = self.reference.solve(
                &self.settings,
                reference,
                &reference.vdot_d,
                &clf_hat,
                self.lambda,
                &self.tau_max,
            );
            match reference_info.status {
                QpStatus::Solved | QpStatus::MaxIterations => {
                    mu_hat = self
                        .reference
                        .reduction
                        .full_mu(self.reference.solver.solution());
                }
                _ => {
                    // The reference robot follows the PD law when its QP has no answer.
                    for k in 0..NV {
                        mu_hat[k] = -self.settings.k_p[k] * eta_hat[k]
                            - self.settings.k_d[k] * eta_hat[NV + k];
                    }
                }
            }
        }

        // θ̂ and the adaptive WBC.
        let theta_hat = if self.adaptation_on {
            self.adaptation.theta_hat(eta_norm)
        } else {
            Vector6::zeros()
        };
        self.real.update_model(&self.model, q, v);
        let mu_adapt = adaptive_acceleration(&self.real.data, &reference.contact, &(-theta_hat));
        let vdot_ff = reference.vdot_d + mu_adapt;
        let info = self.real.solve(
            &self.settings,
            reference,
            &vdot_ff,
            &clf,
            self.lambda,
            &self.tau_max,
        );

        // Adaptation laws (before deciding the command, so a failed QP still adapts the
        // estimates only from valid signals; the law does not depend on the QP).
        if self.adaptation_on {
            // Only the six floating-base rows of GᵀPη̃ enter the law: form just those rows of
            // Pη̃ instead of the whole 36 x 36 product.
            let gt_p_base =
                Vector6::from_fn(|k, _| self.p_mat.row(NV + k).transpose().dot(&eta_tilde));
            self.adaptation.update(&gt_p_base, eta_norm, dt_s);
            // Reference model step: ν̈̂ = ν̈_d + μ̂_nom.
            let mut v_next = self.v_hat;
            for k in 0..NV {
                v_next[k] += dt_s * (reference.vdot_d[k] + mu_hat[k]);
            }
            let q_next = integrate(&self.q_hat, &(v_next * dt_s));
            if q_next.iter().all(|x| x.is_finite()) && v_next.iter().all(|x| x.is_finite()) {
                self.q_hat = q_next;
                self.v_hat = v_next;
            } else {
                self.reference_valid = false;
            }
        }

        // Diagnostics common to every outcome.
        let d = &mut self.output.diagnostics;
        d.qp = info;
        d.reference_qp = reference_info;
        d.v_clf = clf.v;
        d.clf_rate = self.lambda;
        d.eta_norm = eta_norm;
        d.eta_tilde_norm = eta_tilde.norm();
        d.theta_hat = theta_hat.into();
        d.alpha_hat = self.adaptation.alpha_hat.into();
        d.beta_hat = self.adaptation.beta_hat.into();
        d.reference_reset = reference_reset;
        for i in 0..N_LEGS {
            d.foothold_error[i] = (self.real.data.foot_position[i] - reference.p_proj[i]).norm();
        }

        let status = match info.status {
            QpStatus::Solved => WbcStatus::Ok,
            QpStatus::MaxIterations => WbcStatus::MaxIterations,
            _ if self.real.reduction.singular_leg.is_some() => {
                return self.fail(WbcStatus::SingularStanceLeg, &reference.q_opt);
            }
            _ => return self.fail(WbcStatus::QpFailed, &reference.q_opt),
        };
        let x = *self.real.solver.solution();
        let mut tau = joint_torques(&self.real.terms(), &self.real.reduction, &x);
        if status == WbcStatus::MaxIterations {
            for (t, m) in tau.iter_mut().zip(&self.tau_max) {
                *t = t.clamp(-m, *m);
            }
        }
        if !tau.iter().all(|t| t.is_finite()) {
            return self.fail(WbcStatus::QpFailed, &reference.q_opt);
        }
        let mu: SVector<f64, NV> = self.real.reduction.full_mu(&x);
        let slack = x[X_SLACK];
        let d = &mut self.output.diagnostics;
        d.status = if status == WbcStatus::Ok && slack > 1e-6 {
            WbcStatus::ClfRelaxed
        } else {
            status
        };
        d.mu = mu.into();
        d.psi_clf = clf.psi(&mu, self.lambda);
        d.clf_slack = slack;
        d.forces = self.real.reduction.full_forces(&x);
        let solver = &self.real.solver;
        d.torque_limits_active = 0;
        for j in 0..12 {
            if solver.inequality_active(2 * j) || solver.inequality_active(2 * j + 1) {
                d.torque_limits_active |= 1 << j;
            }
        }
        d.friction_active = 0;
        for i in 0..N_LEGS {
            if (0..6).any(|k| solver.inequality_active(ROW_FRICTION + 6 * i + k)) {
                d.friction_active |= 1 << i;
            }
        }
        d.clf_active = solver.inequality_active(ROW_CLF);

        for j in 0..12 {
            let leg = j / 3;
            let (kp, kd) = if reference.contact[leg] {
                (self.settings.stance_motor_kp, self.settings.stance_motor_kd)
            } else {
                (self.settings.swing_motor_kp, self.settings.swing_motor_kd)
            };
            self.output.command.motors[j] = MotorCommand::servo(
                reference.q_opt[7 + j] as f32,
                reference.v_opt[6 + j] as f32,
                tau[j] as f32,
                kp as f32,
                kd as f32,
            );
        }
        self.output.tau = tau;
        &self.output
    }
}

/// The rigid-body terms of the WBC formulation, read from a model's `Data` after
/// `update_model` filled it.
fn rigid_body_terms(data: &Data) -> RigidBodyTerms<'_> {
    RigidBodyTerms {
        mass_matrix: &data.m,
        nle: &data.nle,
        foot_jacobian: &data.foot_jacobian,
        foot_bias_acceleration: &data.foot_bias_acceleration,
        foot_position: &data.foot_position,
        foot_velocity: &data.foot_velocity,
    }
}
