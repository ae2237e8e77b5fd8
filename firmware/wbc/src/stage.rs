//! One WBC solve: the nominal model's kinematics and dynamics at a state, the QP formulated
//! from them and the plan, and its solution.
//!
//! The controller holds two of these (the adaptive WBC at the measured state, the reference WBC
//! at the reference model's state), each with its own data and warm start, so the two solves of
//! a tick never disturb each other.

use nalgebra::{SVector, Vector3};
use quad_model::{ConfigVector, Data, Model, N_LEGS, NJ, TangentVector, compute_all_terms};

use crate::elimination::WbcQpSolver;
use crate::formulation::{
    ClfTerms, N_X, ROW_CLF, ROW_FRICTION, Reduction, RigidBodyTerms, TaskTargets, WbcQp,
    formulate_wbc,
};
use crate::law::ControlLaw;
use crate::messages::WbcReference;
use crate::qp::QpInfo;
use crate::settings::WbcSettings;
use crate::stance::stance_consistent_acceleration;

/// Everything one WBC solve needs besides the law: model data and its QP.
#[derive(Clone, Debug)]
pub(crate) struct WbcStage {
    /// Kinematics and dynamics of the nominal model at the state of the last solve.
    pub data: Data,
    /// The QP of the last solve, as formulated (over x, with the floating-base equalities).
    pub qp: WbcQp,
    /// Its solver (the equalities eliminated first, [`crate::elimination`]) and warm start.
    pub solver: WbcQpSolver,
    /// The eliminations that map x back to (μ, F, τ).
    pub reduction: Reduction,
    /// ν̈_ff of the last solve as formulated: the caller's, with the stance legs' joint rows
    /// made contact-consistent ([`stance_consistent_acceleration`]).
    pub vdot_ff: TangentVector,
}

/// Which constraints of a solution are active, as reported in the diagnostics.
pub(crate) struct ConstraintActivity {
    /// Bit j: joint j's torque limit.
    pub torque_limits: u16,
    /// Bit i: a friction-pyramid or normal-force row of leg i.
    pub friction: u8,
    /// The CLF row.
    pub clf: bool,
}

impl WbcStage {
    pub fn new(model: &Model, settings: &WbcSettings) -> Self {
        Self {
            data: Data::new(model),
            qp: WbcQp::new(),
            solver: WbcQpSolver::new(settings.qp),
            reduction: Reduction::default(),
            vdot_ff: TangentVector::zeros(),
        }
    }

    /// Kinematics and dynamics of the nominal model at (q, v): foot Jacobians, foot velocities
    /// and bias accelerations, M(q), nonlinear effects.
    pub fn update_model(&mut self, model: &Model, q: &ConfigVector, v: &TangentVector) {
        compute_all_terms(model, &mut self.data, q, v);
    }

    /// The rigid-body terms `update_model` computed.
    pub fn terms(&self) -> RigidBodyTerms<'_> {
        RigidBodyTerms::of(&self.data)
    }

    /// Formulates the QP around the feed-forward acceleration `vdot_ff`, its stance legs' joint
    /// rows made contact-consistent at the state of `update_model` (kept in
    /// [`WbcStage::vdot_ff`]), with the CLF `clf`, and solves it. A singular stance leg is
    /// reported as invalid input without a solve.
    pub fn solve(
        &mut self,
        law: &ControlLaw,
        reference: &WbcReference,
        vdot_ff: &TangentVector,
        clf: &ClfTerms,
    ) -> QpInfo {
        self.formulate(law, reference, vdot_ff, clf);
        self.solve_formulated()
    }

    /// The first half of [`Self::solve`]: the QP, without solving it.
    pub fn formulate(
        &mut self,
        law: &ControlLaw,
        reference: &WbcReference,
        vdot_ff: &TangentVector,
        clf: &ClfTerms,
    ) {
        self.vdot_ff = stance_consistent_acceleration(&self.data, &reference.contact, vdot_ff);
        let targets = TaskTargets {
            vdot_feedforward: &self.vdot_ff,
            f_opt: &reference.f_opt,
            contact: &reference.contact,
            p_foot_d: &reference.p_foot_d,
            v_foot_d: &reference.v_foot_d,
            a_foot_d: &reference.a_foot_d,
        };
        // A borrow of `data` alone, so `qp` can be borrowed mutably beside it.
        let terms = RigidBodyTerms::of(&self.data);
        self.reduction = formulate_wbc(
            &mut self.qp,
            &law.settings,
            &terms,
            &targets,
            clf,
            law.lambda,
            &law.tau_max,
        );
    }

    /// The second half of [`Self::solve`]: the QP of the last [`Self::formulate`], solved (over
    /// y, the floating-base equalities eliminated; the solution and its objective are reported
    /// over x). A singular stance leg, or base rows that do not determine μ_b, are reported as
    /// invalid input without a solve.
    pub fn solve_formulated(&mut self) -> QpInfo {
        if self.reduction.singular_leg.is_some() {
            return self.solver.refuse();
        }
        self.solver.solve(&self.qp)
    }

    /// The solution x of the last solve (zero unless it was solved or stopped at the iteration
    /// bound).
    pub fn solution(&self) -> &SVector<f64, N_X> {
        self.solver.solution()
    }

    /// The summary of the last solve.
    pub fn info(&self) -> &QpInfo {
        self.solver.info()
    }

    /// The constraints active at the last solution.
    pub fn constraint_activity(&self) -> ConstraintActivity {
        let solver = &self.solver;
        let mut torque_limits = 0;
        for j in 0..NJ {
            if solver.inequality_active(2 * j) || solver.inequality_active(2 * j + 1) {
                torque_limits |= 1 << j;
            }
        }
        let mut friction = 0;
        for i in 0..N_LEGS {
            if (0..6).any(|k| solver.inequality_active(ROW_FRICTION + 6 * i + k)) {
                friction |= 1 << i;
            }
        }
        ConstraintActivity {
            torque_limits,
            friction,
            clf: solver.inequality_active(ROW_CLF),
        }
    }

    /// ‖p_foot − p_proj‖ per leg (m) at the state of `update_model`.
    pub fn foothold_error(&self, p_proj: &[Vector3<f64>; N_LEGS]) -> [f64; N_LEGS] {
        core::array::from_fn(|i| (self.data.foot_position[i] - p_proj[i]).norm())
    }
}
