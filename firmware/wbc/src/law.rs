//! What stays fixed once the controller is built: the nominal model, the validated settings,
//! the Lyapunov matrix P, the CLF rate λ and the QP's torque bounds.
//!
//! Gathered in one value so that both WBC solves of a tick (the reference WBC and the adaptive
//! one) read the same law, and so that construction — the only fallible step — is one function.

use quad_model::{Model, NJ};

use crate::formulation::{PBlocks, PMatrix, p_blocks};
use crate::lyapunov::{lyapunov_diagonal, pd_decay_rate};
use crate::messages::WbcError;
use crate::settings::{ClfRate, NV, WbcSettings};

/// The control law of one controller, fixed after [`ControlLaw::new`].
#[derive(Clone, Debug)]
pub(crate) struct ControlLaw {
    /// The nominal model (robot plus the payload share it assumes).
    pub model: Model,
    /// The settings, validated.
    pub settings: WbcSettings,
    /// P of V = ηᵀPη (36 x 36).
    pub p_mat: PMatrix,
    /// The same P as its 2 x 2 block per coordinate (it is zero elsewhere), for the tick's Pη.
    pub p_blocks: PBlocks,
    /// λ of Ψ_clf = V̇ + λV (1/s).
    pub lambda: f64,
    /// Torque bounds of the QP: the model's limits times `torque_limit_fraction` (N·m).
    pub tau_max: [f64; NJ],
}

impl ControlLaw {
    /// Validates `settings`, solves the Lyapunov equation for P, chooses λ and reads the
    /// torque bounds of `model_nominal`.
    pub fn new(model_nominal: &Model, settings: WbcSettings) -> Result<Self, WbcError> {
        settings.validate()?;
        let s = &settings;
        let p_mat = lyapunov_diagonal::<{ 2 * NV }>(&s.k_p, &s.k_d, &s.q_l_pos, &s.q_l_vel)
            .map_err(WbcError::Lyapunov)?;
        let pd_rate =
            pd_decay_rate(&s.k_p, &s.k_d, &s.q_l_pos, &s.q_l_vel).map_err(WbcError::Lyapunov)?;
        let lambda = match s.clf_rate {
            ClfRate::Absolute(l) => l,
            ClfRate::FractionOfPd(f) => f * pd_rate,
        };
        if !(lambda.is_finite() && lambda >= 0.0) {
            return Err(WbcError::InvalidSetting("clf_rate"));
        }
        let limits = model_nominal.limits();
        let tau_max: [f64; NJ] =
            core::array::from_fn(|j| limits.tau_max[j] * s.torque_limit_fraction);
        if !tau_max.iter().all(|t| t.is_finite() && *t > 0.0) {
            return Err(WbcError::InvalidSetting("model torque limits"));
        }
        Ok(Self {
            model: model_nominal.clone(),
            settings,
            p_blocks: p_blocks(&p_mat),
            p_mat,
            lambda,
            tau_max,
        })
    }
}
