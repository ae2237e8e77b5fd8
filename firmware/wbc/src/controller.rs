//! The MRA-WBC tick: [`MraWbc`] wires the reference model, the adaptation laws and the adaptive
//! WBC together, in the order of the paper's Fig. 1 (MRA-WBC block).
//!
//! One tick, one function each:
//! 1. validate the inputs (finite, unit quaternion, sane dt); bad input → safe command
//!    ([`crate::messages`]);
//! 2. the nominal model at the measured state; the stance legs' planned joint rates made
//!    consistent with their contact ([`crate::stance`]); η = [q ⊖ q_opt; v − v_opt]
//!    ([`MraWbc::tracking_error`]) and its CLF terms;
//! 3. reference model (adaptation on): the nominal robot's state (q̂, v̂), its own kinematics and
//!    dynamics and the *reference WBC* (same QP, no adaptive term) giving μ̂_nom and η̃ = η̂ − η
//!    (`reference_model`);
//! 4. θ̂ = α̂‖η‖ + β̂ and μ_adapt = −θ̂ on the floating-base rows;
//! 5. the WBC QP at the measured state around ν̈_ff = ν̈_d + μ_adapt → μ_nom, F, τ (`stage`;
//!    the stance legs' joint rows of ν̈_ff, μ_adapt's share included, are made
//!    contact-consistent first,
//!    [`crate::stance::stance_consistent_acceleration`]);
//! 6. adaptation laws with η̃; then the reference model is integrated one step with
//!    ν̈̂ = ν̈_ff + μ̂_nom (ν̈_ff of the reference WBC; semi-implicit Euler on the Lie group);
//! 7. the per-motor hybrid command (q_opt, q̇_opt, τ, Kp, Kd) in f32 (`command`).
//!
//! [`MraWbc::tick`] runs them all; a loop that wants its command out as early as possible calls
//! [`MraWbc::compute_command`] (1, 2, 4, 5, 7), sends the command, then
//! [`MraWbc::update_adaptation`] (3, 6): the command uses θ̂ of the estimates so far and
//! nothing else of the reference model, so the order does not change a single value.
//!
//! The types the tick takes and returns live in [`crate::messages`] and are re-exported here and
//! at the crate root.

use nalgebra::SVector;
use quad_model::{ConfigVector, Model, NJ, TangentVector, difference};

use crate::adaptation::{Adaptation, Vector6};
use crate::command::{hybrid_command, safe_command};
use crate::formulation::{
    ClfTerms, EtaVector, N_X, PMatrix, WbcQp, X_SLACK, joint_torques, p_blocks_times,
};
use crate::law::ControlLaw;
use crate::qp::{QpInfo, QpStatus};
use crate::reference_model::{ReferenceModel, ReferenceTracking};
use crate::settings::{NV, WbcSettings};
use crate::stage::WbcStage;
use crate::stance::stance_consistent_velocity;

use crate::messages::validate_inputs;
pub use crate::messages::{
    MAX_INPUT_MAGNITUDE, WbcDiagnostics, WbcError, WbcOutput, WbcReference, WbcStatus,
};

/// The model-reference adaptive whole-body controller. Construct once with [`MraWbc::new`]
/// (allocation-free afterwards); call [`MraWbc::tick`] at the loop rate.
#[derive(Clone, Debug)]
pub struct MraWbc {
    law: ControlLaw,
    /// The adaptive WBC at the measured state.
    real: WbcStage,
    /// The reference model and its reference WBC.
    reference_model: ReferenceModel,
    adaptation: Adaptation,
    adaptation_on: bool,
    output: WbcOutput,
    /// Clock of the stage times, if any (see [`MraWbc::set_stage_clock`]).
    stage_clock: Option<StageClock>,
    stage_ns: WbcStageNs,
    /// What [`MraWbc::update_adaptation`] needs of the tick whose command was computed last.
    pending: Option<PendingAdaptation>,
}

/// The signals of one tick the reference model and the adaptation laws run on.
#[derive(Clone, Copy, Debug)]
struct PendingAdaptation {
    /// The measured state (unit quaternion).
    q: ConfigVector,
    v: TangentVector,
    /// The plan, stance legs' joint rates made contact-consistent.
    reference: WbcReference,
    /// η and ‖η‖.
    eta: EtaVector,
    eta_norm: f64,
    dt_s: f64,
}

/// A monotonic clock in ns (e.g. `hal::clock::monotonic_ns`): the `no_std` controller cannot
/// read one itself.
pub type StageClock = fn() -> u64;

/// Wall time of each stage of the last tick, ns, read with the clock given to
/// [`MraWbc::set_stage_clock`] (all zero without one, and on rejected input).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WbcStageNs {
    /// Kinematics and dynamics of the nominal model at the measured state (CRBA, RNEA, foot
    /// Jacobians and bias accelerations), and the tracking error η.
    pub model_ns: u64,
    /// The reference model's tick: its own kinematics and dynamics, reference WBC QP build and
    /// solve, η̃.
    pub reference_ns: u64,
    /// Formulation of the WBC QP.
    pub build_ns: u64,
    /// Solve of the WBC QP.
    pub qp_ns: u64,
    /// The adaptation laws and the reference model's step.
    pub adaptation_ns: u64,
    /// Diagnostics and the hybrid command from the solution.
    pub command_ns: u64,
}

impl WbcStageNs {
    /// Short names of the stages, in the order of [`Self::values`] (for reports).
    pub const NAMES: [&'static str; 6] =
        ["model", "reference", "build", "qp", "adaptation", "command"];

    /// The stage times in the order of [`Self::NAMES`], ns.
    pub fn values(&self) -> [u64; 6] {
        [
            self.model_ns,
            self.reference_ns,
            self.build_ns,
            self.qp_ns,
            self.adaptation_ns,
            self.command_ns,
        ]
    }
}

/// Successive readings of an optional clock: each [`Lap::next`] is the time since the last.
struct Lap {
    clock: Option<StageClock>,
    last_ns: u64,
}

impl Lap {
    fn start(clock: Option<StageClock>) -> Self {
        let last_ns = clock.map_or(0, |c| c());
        Lap { clock, last_ns }
    }

    fn next(&mut self) -> u64 {
        let Some(clock) = self.clock else {
            return 0;
        };
        let now = clock();
        let lap = now.saturating_sub(self.last_ns);
        self.last_ns = now;
        lap
    }
}

impl MraWbc {
    /// Builds the controller for the *nominal* model (the robot plus whatever payload share it
    /// assumes, e.g. via `Model::add_base_point_mass`). Solves the Lyapunov equation for P and
    /// validates every setting; all storage is sized here.
    pub fn new(model_nominal: &Model, settings: WbcSettings) -> Result<Self, WbcError> {
        let law = ControlLaw::new(model_nominal, settings)?;
        let s = &law.settings;
        let adaptation = Adaptation {
            alpha_hat: Vector6::zeros(),
            beta_hat: Vector6::zeros(),
            gamma: s.gamma,
            alpha_bound: s.alpha_bound,
            beta_bound: s.beta_bound,
        };
        let q0 = model_nominal.standing_configuration(0.3);
        let real = WbcStage::new(model_nominal, s);
        let reference_model = ReferenceModel::new(model_nominal, s, q0);
        let adaptation_on = s.adaptation;
        let output = WbcOutput {
            tau: [0.0; NJ],
            command: safe_command(&law, &q0),
            diagnostics: WbcDiagnostics::initial(law.lambda),
        };
        Ok(Self {
            law,
            real,
            reference_model,
            adaptation,
            adaptation_on,
            output,
            stage_clock: None,
            stage_ns: WbcStageNs::default(),
            pending: None,
        })
    }

    /// Switches the adaptation on or off. Off: θ̂ = 0, the reference model is not run (its QP is
    /// skipped); switching on starts from zero estimates and a reference model on the measured
    /// state.
    pub fn set_adaptation(&mut self, on: bool) {
        if on != self.adaptation_on {
            self.adaptation.reset();
            self.reference_model.invalidate();
            self.pending = None;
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
        self.reference_model.invalidate();
        self.pending = None;
        self.real.solver.reset_warm_start();
    }

    /// The settings in use.
    pub fn settings(&self) -> &WbcSettings {
        &self.law.settings
    }

    /// The Lyapunov matrix P (36 x 36) of V = ηᵀPη.
    pub fn p_mat(&self) -> &PMatrix {
        &self.law.p_mat
    }

    /// λ of the CLF condition (1/s).
    pub fn clf_rate(&self) -> f64 {
        self.law.lambda
    }

    /// The torque bounds used by the QP (model limits times `torque_limit_fraction`).
    pub fn torque_bounds(&self) -> &[f64; NJ] {
        &self.law.tau_max
    }

    /// The WBC QP of the last tick, as solved (for tests and offline analysis).
    pub fn last_qp(&self) -> &WbcQp {
        &self.real.qp
    }

    /// The solution x of the last WBC QP (layout in [`crate::formulation`]) and its summary.
    pub fn last_qp_solution(&self) -> (&SVector<f64, N_X>, &QpInfo) {
        (self.real.solution(), self.real.info())
    }

    /// The solution of the last reference WBC QP and its summary.
    pub fn last_reference_qp_solution(&self) -> (&SVector<f64, N_X>, &QpInfo) {
        let stage = &self.reference_model.stage;
        (stage.solution(), stage.info())
    }

    /// The reference WBC QP of the last tick.
    pub fn last_reference_qp(&self) -> &WbcQp {
        &self.reference_model.stage.qp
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

    /// One control tick at the measured state (q, v) with the plan `reference`; `dt_s` is the
    /// time since the previous tick (1/800 s nominally), used to integrate the reference model
    /// and the adaptation laws. Never panics, never allocates, never returns NaN: on bad input
    /// or a failed QP the output holds the safe command and a status saying why.
    ///
    /// The same as [`Self::compute_command`] followed by [`Self::update_adaptation`].
    pub fn tick(
        &mut self,
        q: &ConfigVector,
        v: &TangentVector,
        reference: &WbcReference,
        dt_s: f64,
    ) -> &WbcOutput {
        self.compute_command(q, v, reference, dt_s);
        self.update_adaptation();
        &self.output
    }

    /// The first half of [`Self::tick`]: the command (steps 1, 2, 4, 5 and 7 of the module
    /// docs). The adaptive WBC uses θ̂ of the estimates so far, and nothing of this tick's
    /// reference model, so the command can go out before the reference model and the
    /// adaptation laws run ([`Self::update_adaptation`], which must follow before the next
    /// tick; the output's reference-model diagnostics and α̂, β̂ are filled in there).
    pub fn compute_command(
        &mut self,
        q: &ConfigVector,
        v: &TangentVector,
        reference: &WbcReference,
        dt_s: f64,
    ) -> &WbcOutput {
        self.stage_ns = WbcStageNs::default();
        self.pending = None;
        let Some((q_unit, reference_unit)) = validate_inputs(q, v, reference, dt_s) else {
            return self.reject_input(&reference.q_opt);
        };
        let mut lap = Lap::start(self.stage_clock);
        // The nominal model at the measured state, once per tick: the adaptive WBC's QP below
        // is built on it, and the stance legs' planned joint rates are made consistent with
        // their contact on it (see [`crate::stance`]).
        self.real.update_model(&self.law.model, &q_unit, v);
        let mut reference_unit = reference_unit;
        reference_unit.v_opt = stance_consistent_velocity(
            &self.real.data,
            &reference_unit.contact,
            &reference_unit.v_opt,
        );
        let (q, reference) = (&q_unit, &reference_unit);
        let eta = Self::tracking_error(q, v, reference);
        let eta_norm = eta.norm();
        let clf = ClfTerms::from_blocks(&self.law.p_blocks, &eta);
        self.stage_ns.model_ns = lap.next();

        let theta_hat = if self.adaptation_on {
            self.adaptation.theta_hat(eta_norm)
        } else {
            Vector6::zeros()
        };
        // The WBC QP at the measured state around ν̈_ff = ν̈_d + μ_adapt, μ_adapt = −θ̂ on the
        // floating-base rows. The stance joints' rows that keep the feet still under that base
        // acceleration are the stage's to form
        // ([`crate::stance::stance_consistent_acceleration`]), once, for the whole of ν̈_ff.
        let mut vdot_ff = reference.vdot_d;
        for k in 0..6 {
            vdot_ff[k] -= theta_hat[k];
        }
        self.real.formulate(&self.law, reference, &vdot_ff, &clf);
        self.stage_ns.build_ns = lap.next();
        let info = self.real.solve_formulated();
        self.stage_ns.qp_ns = lap.next();

        self.report_tick(info, &clf, eta_norm, &theta_hat, reference);
        self.apply_solution(info, reference, &clf);
        self.stage_ns.command_ns = lap.next();
        // Whatever the QP's outcome, the adaptation learns from this tick's valid signals.
        self.pending = Some(PendingAdaptation {
            q: q_unit,
            v: *v,
            reference: reference_unit,
            eta,
            eta_norm,
            dt_s,
        });
        &self.output
    }

    /// The second half of [`Self::tick`] (steps 3 and 6): the reference model and its WBC at
    /// (q̂, v̂), η̃, the adaptation laws and the reference model's step, for the tick of the last
    /// [`Self::compute_command`]. Does nothing when that tick's input was rejected, when it has
    /// run already, or with adaptation off.
    pub fn update_adaptation(&mut self) {
        let Some(p) = self.pending.take() else {
            return;
        };
        let mut lap = Lap::start(self.stage_clock);
        let tracking = if self.adaptation_on {
            self.reference_model
                .track(&self.law, &p.q, &p.v, &p.reference, &p.eta)
        } else {
            ReferenceTracking::off()
        };
        self.stage_ns.reference_ns = lap.next();
        if self.adaptation_on {
            self.adapt(&tracking.eta_tilde, p.eta_norm, p.dt_s);
            self.reference_model
                .advance(&tracking.vdot_ff, &tracking.mu_hat, p.dt_s);
        }
        let d = &mut self.output.diagnostics;
        d.reference_qp = tracking.info;
        d.eta_tilde_norm = tracking.eta_tilde.norm();
        d.reference_reset = tracking.reset;
        d.alpha_hat = self.adaptation.alpha_hat.into();
        d.beta_hat = self.adaptation.beta_hat.into();
        self.stage_ns.adaptation_ns = lap.next();
    }

    /// Times the stages of every following tick with `clock` ([`Self::stage_ns`]); `None`
    /// stops it (the default: no clock is read).
    pub fn set_stage_clock(&mut self, clock: Option<StageClock>) {
        self.stage_clock = clock;
    }

    /// Wall time of each stage of the last tick (zero without a stage clock).
    pub fn stage_ns(&self) -> &WbcStageNs {
        &self.stage_ns
    }

    /// One step of the adaptation laws from η̃.
    fn adapt(&mut self, eta_tilde: &EtaVector, eta_norm: f64, dt_s: f64) {
        // Only the six floating-base rows of GᵀPη̃ enter the law.
        let p_eta_tilde = p_blocks_times(&self.law.p_blocks, eta_tilde);
        let gt_p_base = Vector6::from_fn(|k, _| p_eta_tilde[NV + k]);
        self.adaptation.update(&gt_p_base, eta_norm, dt_s);
    }

    /// Diagnostics of the adaptive WBC common to every outcome of a tick whose input was
    /// usable (the reference model's are [`Self::update_adaptation`]'s).
    fn report_tick(
        &mut self,
        info: QpInfo,
        clf: &ClfTerms,
        eta_norm: f64,
        theta_hat: &Vector6,
        reference: &WbcReference,
    ) {
        let d = &mut self.output.diagnostics;
        d.qp = info;
        d.v_clf = clf.v;
        d.clf_rate = self.law.lambda;
        d.eta_norm = eta_norm;
        d.theta_hat = (*theta_hat).into();
        d.foothold_error = self.real.foothold_error(&reference.p_proj);
    }

    /// Turns the WBC QP's outcome into the output: τ and the hybrid command when it was solved,
    /// the safe command and a status saying why otherwise.
    fn apply_solution(
        &mut self,
        info: QpInfo,
        reference: &WbcReference,
        clf: &ClfTerms,
    ) -> &WbcOutput {
        let status = match info.status {
            QpStatus::Solved => WbcStatus::Ok,
            QpStatus::MaxIterations => WbcStatus::MaxIterations,
            _ if self.real.reduction.singular_leg.is_some() => {
                return self.fail(WbcStatus::SingularStanceLeg, &reference.q_opt);
            }
            _ => return self.fail(WbcStatus::QpFailed, &reference.q_opt),
        };
        let x = *self.real.solution();
        let mut tau = joint_torques(&self.real.terms(), &self.real.reduction, &x);
        if status == WbcStatus::MaxIterations {
            for (t, m) in tau.iter_mut().zip(&self.law.tau_max) {
                *t = t.clamp(-m, *m);
            }
        }
        if !tau.iter().all(|t| t.is_finite()) {
            return self.fail(WbcStatus::QpFailed, &reference.q_opt);
        }
        let mu: SVector<f64, NV> = self.real.reduction.full_mu(&x);
        let slack = x[X_SLACK];
        let activity = self.real.constraint_activity();
        let d = &mut self.output.diagnostics;
        d.status = if status == WbcStatus::Ok && slack > 1e-6 {
            WbcStatus::ClfRelaxed
        } else {
            status
        };
        d.mu = mu.into();
        d.psi_clf = clf.psi(&mu, self.law.lambda);
        d.clf_slack = slack;
        d.forces = self.real.reduction.full_forces(&x);
        d.torque_limits_active = activity.torque_limits;
        d.friction_active = activity.friction;
        d.clf_active = activity.clf;

        hybrid_command(
            &self.law.settings,
            reference,
            &tau,
            &mut self.output.command,
        );
        self.output.tau = tau;
        &self.output
    }

    fn fail(&mut self, status: WbcStatus, q_opt: &ConfigVector) -> &WbcOutput {
        self.output.tau = [0.0; NJ];
        self.output.command = safe_command(&self.law, q_opt);
        self.output.diagnostics.clear_solution(status);
        &self.output
    }

    /// The safe command for input that cannot be used; the QP summaries of an earlier tick must
    /// not be reported as this tick's.
    fn reject_input(&mut self, q_opt: &ConfigVector) -> &WbcOutput {
        self.output.diagnostics.qp = QpInfo::UNSOLVED;
        self.output.diagnostics.reference_qp = QpInfo::UNSOLVED;
        self.fail(WbcStatus::InvalidInput, q_opt)
    }
}
