//! The reference model of the MRA-WBC (paper Fig. 1): the nominal robot's state (q̂, v̂), driven
//! by its own *reference WBC* (the same QP without the adaptive term) and integrated at the loop
//! rate; its tracking error η̂ gives η̃ = η̂ − η, the signal the adaptation laws learn from.
//!
//! The reference model is kept as a robot state rather than as an error state η̂ so that a jump
//! of the plan (q_opt) moves η and η̂ alike and does not show up as η̃.
// Index loops follow the per-coordinate notation of the equations.
#![allow(clippy::needless_range_loop)]

use quad_model::{ConfigVector, Model, TangentVector, integrate};

use crate::controller::MraWbc;
use crate::formulation::{ClfTerms, EtaVector};
use crate::law::ControlLaw;
use crate::messages::WbcReference;
use crate::qp::{QpInfo, QpStatus};
use crate::settings::{NV, WbcSettings};
use crate::stage::WbcStage;

/// The reference robot and its WBC.
#[derive(Clone, Debug)]
pub(crate) struct ReferenceModel {
    /// The reference WBC's solve.
    pub stage: WbcStage,
    /// Reference-model configuration q̂.
    q_hat: ConfigVector,
    /// Reference-model velocity v̂.
    v_hat: TangentVector,
    /// False until the first valid tick and after a reset: the next tick re-seeds (q̂, v̂) on the
    /// measured state.
    valid: bool,
}

/// What the reference model contributes to one tick.
pub(crate) struct ReferenceTracking {
    /// η̃ = η̂ − η.
    pub eta_tilde: EtaVector,
    /// μ̂_nom of the reference WBC (the PD law when its QP has no answer).
    pub mu_hat: TangentVector,
    /// The feed-forward acceleration the reference WBC was built around (ν̈_d, stance joints
    /// made contact-consistent at (q̂, v̂)): the reference model advances with ν̈_ff + μ̂_nom.
    pub vdot_ff: TangentVector,
    /// The reference WBC QP's summary.
    pub info: QpInfo,
    /// Whether (q̂, v̂) was re-seeded on the measured state this tick.
    pub reset: bool,
}

impl ReferenceTracking {
    /// Adaptation off: no reference model, no η̃.
    pub fn off() -> Self {
        ReferenceTracking {
            eta_tilde: EtaVector::zeros(),
            mu_hat: TangentVector::zeros(),
            vdot_ff: TangentVector::zeros(),
            info: QpInfo::UNSOLVED,
            reset: false,
        }
    }
}

impl ReferenceModel {
    /// A reference model to be seeded at the first tick; `q0` is only a placeholder state.
    pub fn new(model: &Model, settings: &WbcSettings, q0: ConfigVector) -> Self {
        Self {
            stage: WbcStage::new(model, settings),
            q_hat: q0,
            v_hat: TangentVector::zeros(),
            valid: false,
        }
    }

    /// Re-seed on the measured state at the next tick and forget the reference WBC's warm start.
    pub fn invalidate(&mut self) {
        self.valid = false;
        self.stage.solver.reset_warm_start();
    }

    /// η̃ at the measured state (q, v) with tracking error `eta` — re-seeding the reference model
    /// when it is unset or has run further than `reference_reset_threshold` from the robot —
    /// and the reference WBC's μ̂_nom at (q̂, v̂).
    pub fn track(
        &mut self,
        law: &ControlLaw,
        q: &ConfigVector,
        v: &TangentVector,
        reference: &WbcReference,
        eta: &EtaVector,
    ) -> ReferenceTracking {
        let mut reset = false;
        let mut eta_tilde = EtaVector::zeros();
        if self.valid {
            let eta_hat = MraWbc::tracking_error(&self.q_hat, &self.v_hat, reference);
            eta_tilde = eta_hat - eta;
            if eta_tilde.norm().is_nan()
                || eta_tilde.norm() > law.settings.reference_reset_threshold
            {
                self.valid = false;
            }
        }
        if !self.valid {
            self.q_hat = *q;
            self.v_hat = *v;
            self.valid = true;
            reset = true;
            eta_tilde = EtaVector::zeros();
        }
        let eta_hat = eta + eta_tilde;
        let clf_hat = ClfTerms::from_blocks(&law.p_blocks, &eta_hat);
        let (q_hat, v_hat) = (self.q_hat, self.v_hat);
        self.stage.update_model(&law.model, &q_hat, &v_hat);
        let info = self
            .stage
            .solve(law, reference, &reference.vdot_d, &clf_hat);
        let mut mu_hat = TangentVector::zeros();
        match info.status {
            QpStatus::Solved | QpStatus::MaxIterations => {
                mu_hat = self.stage.reduction.full_mu(self.stage.solution());
            }
            _ => {
                // The reference robot follows the PD law when its QP has no answer.
                for k in 0..NV {
                    mu_hat[k] =
                        -law.settings.k_p[k] * eta_hat[k] - law.settings.k_d[k] * eta_hat[NV + k];
                }
            }
        }
        ReferenceTracking {
            eta_tilde,
            mu_hat,
            vdot_ff: self.stage.vdot_ff,
            info,
            reset,
        }
    }

    /// One step of the reference model with ν̈̂ = ν̈_ff + μ̂_nom (semi-implicit Euler on the Lie
    /// group); a non-finite result unsets the model instead.
    pub fn advance(&mut self, vdot_ff: &TangentVector, mu_hat: &TangentVector, dt_s: f64) {
        let mut v_next = self.v_hat;
        for k in 0..NV {
            v_next[k] += dt_s * (vdot_ff[k] + mu_hat[k]);
        }
        let q_next = integrate(&self.q_hat, &(v_next * dt_s));
        if q_next.iter().all(|x| x.is_finite()) && v_next.iter().all(|x| x.is_finite()) {
            self.q_hat = q_next;
            self.v_hat = v_next;
        } else {
            self.valid = false;
        }
    }
}
