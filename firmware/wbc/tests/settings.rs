//! Construction validates every setting: a bad one is an error naming it, never a controller
//! that later divides by zero or runs an unstable error dynamics.
#![allow(clippy::field_reassign_with_default)]

use mra_wbc::lyapunov::LyapunovError;
use mra_wbc::{ClfMode, ClfRate, MraWbc, WbcError, WbcSettings};
use quad_model::Model;

type Edit = fn(&mut WbcSettings);

#[test]
fn bad_settings_are_rejected_with_a_reason() {
    let model = Model::go1();
    assert!(MraWbc::new(&model, WbcSettings::default()).is_ok());
    let cases: [(&str, Edit); 14] = [
        ("w_mu", |s| s.w_mu[7] = 0.0),
        ("w_force", |s| s.w_force = f64::NAN),
        ("w_foot/foot_kp/foot_kd", |s| s.foot_kd = -1.0),
        ("friction", |s| s.friction = 0.0),
        ("f_normal_min/f_normal_max", |s| s.f_normal_max = 1.0),
        ("torque_limit_fraction", |s| s.torque_limit_fraction = 1.5),
        ("clf_mode", |s| {
            s.clf_mode = ClfMode::Soft {
                linear: 1.0,
                quadratic: 0.0,
            }
        }),
        ("gamma (must be symmetric positive definite)", |s| {
            s.gamma[(0, 1)] = 5.0
        }),
        ("gamma (must be symmetric positive definite)", |s| {
            s.gamma[(2, 2)] = -1.0
        }),
        ("alpha_bound/beta_bound", |s| s.beta_bound.epsilon = 0.0),
        ("reference_reset_threshold", |s| {
            s.reference_reset_threshold = 0.0
        }),
        ("motor gains", |s| s.safe_kd = -2.0),
        ("qp", |s| s.qp.max_iterations = 0),
        ("clf_rate", |s| s.clf_rate = ClfRate::Absolute(-1.0)),
    ];
    for (name, edit) in cases {
        let mut s = WbcSettings::default();
        edit(&mut s);
        assert_eq!(
            MraWbc::new(&model, s).err(),
            Some(WbcError::InvalidSetting(name)),
            "{name}"
        );
    }
    // Gains that do not make A_m Hurwitz (or a Q_L that is not positive definite) have no P.
    for edit in [
        (|s: &mut WbcSettings| s.k_p[3] = 0.0) as Edit,
        |s| s.k_d[12] = -1.0,
        |s| s.q_l_vel[0] = 0.0,
    ] {
        let mut s = WbcSettings::default();
        edit(&mut s);
        assert_eq!(
            MraWbc::new(&model, s).err(),
            Some(WbcError::Lyapunov(LyapunovError::NotPositive))
        );
    }
}
