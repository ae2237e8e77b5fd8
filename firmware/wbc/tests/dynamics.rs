//! The eliminations of the QP (τ, stance-leg joint accelerations, swing forces) must not change
//! what is solved: at every solved tick the reported μ, F and τ satisfy the paper's constraints
//! on all 18 rows, re-evaluated here with freshly computed rigid-body terms rather than the
//! reduced rows the QP was built from:
//! M(ν̈_d + μ_adapt + μ) + C = Σ J_iᵀF_i + Bᵀτ, J_i ν̈ + J̇_i v = 0 for stance feet, F_i = 0 for
//! swing feet.
#![allow(clippy::needless_range_loop)]

use mra_wbc::testbed::{Scenario, payload_models};
use mra_wbc::{WbcSettings, WbcStatus};
use nalgebra::Vector3;
use quad_model::{
    Data, TangentVector, compute_foot_bias_accelerations, compute_foot_jacobians, crba,
    nonlinear_effects,
};

#[test]
fn solutions_satisfy_full_body_dynamics_stance_and_zero_swing_force() {
    let (nominal, _) = payload_models();
    let mut data = Data::new(&nominal);
    let mut s = Scenario::new(true, WbcSettings::default(), 31);
    s.disturbance_n = 15.0;
    s.plan_front_right_swing((0.3, 0.7));
    let (mut checked, mut swing_checked) = (0, 0);
    for _ in 0..800 {
        let (q, v) = (s.plant.q, s.plant.v);
        let out = s.step();
        let r = s.reference;
        let d = &out.diagnostics;
        if !matches!(d.status, WbcStatus::Ok | WbcStatus::ClfRelaxed) {
            continue;
        }
        compute_foot_jacobians(&nominal, &mut data, &q);
        compute_foot_bias_accelerations(&nominal, &mut data, &q, &v);
        let m = *crba(&nominal, &mut data, &q);
        let c = *nonlinear_effects(&nominal, &mut data, &q, &v);
        let theta = nalgebra::SVector::<f64, 6>::from_column_slice(&d.theta_hat);
        let mu = TangentVector::from_column_slice(&d.mu);
        // ν̈_ff as the WBC forms it: ν̈_d − θ̂ on the base rows, the stance legs' joint rows made
        // contact-consistent.
        let mut vdot_d = r.vdot_d;
        for k in 0..6 {
            vdot_d[k] -= theta[k];
        }
        let vdot_ff = mra_wbc::stance::stance_consistent_acceleration(&data, &r.contact, &vdot_d);
        let vdot = vdot_ff + mu;
        let mut residual = m * vdot + c;
        for i in 0..4 {
            residual -= data.foot_jacobian[i].transpose() * d.forces[i];
        }
        for j in 0..12 {
            residual[6 + j] -= out.tau[j];
        }
        let scale = 1.0 + c.amax();
        assert!(
            residual.amax() <= 1e-8 * scale,
            "tick {}: dynamics residual {} ({residual:?})",
            s.ticks,
            residual.amax()
        );
        for i in 0..4 {
            if r.contact[i] {
                let a_foot = data.foot_jacobian[i] * vdot + data.foot_bias_acceleration[i];
                assert!(
                    a_foot.norm() <= 1e-8 * (1.0 + vdot.amax()),
                    "tick {}: stance foot {i} accelerates at {a_foot:?}",
                    s.ticks
                );
            } else {
                assert_eq!(d.forces[i], Vector3::zeros(), "swing foot {i} pushes");
                swing_checked += 1;
            }
        }
        checked += 1;
    }
    assert!(checked > 750, "only {checked} ticks solved");
    assert!(swing_checked > 250, "the swing phase must be exercised");
}
