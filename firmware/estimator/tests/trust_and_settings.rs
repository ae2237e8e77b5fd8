//! The contact-trust ramp of the schedule and the validation of the settings.

use state_estimator::{
    EstimatorError, EstimatorSettings, StateEstimator, TRUST_RAMP_FRACTION, scheduled_trust,
    stance_trust,
};

#[test]
fn the_trust_ramps_linearly_over_the_first_and_last_fifth_of_a_stance() {
    assert_eq!(TRUST_RAMP_FRACTION, 0.2);
    let cases = [
        (0.0, 0.0),
        (0.05, 0.25),
        (0.1, 0.5),
        (0.2, 1.0),
        (0.5, 1.0),
        (0.8, 1.0),
        (0.9, 0.5),
        (0.95, 0.25),
        (1.0, 0.0),
    ];
    for (phase, trust) in cases {
        let t = scheduled_trust(Some(phase));
        assert!((t - trust).abs() < 1e-12, "phase {phase}: {t} vs {trust}");
    }
    // Symmetric about mid-stance, and monotone on each half.
    for k in 0..=100 {
        let s = k as f64 / 100.0;
        assert!((stance_trust(s, 0.2) - stance_trust(1.0 - s, 0.2)).abs() < 1e-12);
        if k < 50 {
            assert!(stance_trust(s, 0.2) <= stance_trust(s + 0.01, 0.2) + 1e-12);
        }
    }
    // Another ramp length.
    assert!((stance_trust(0.05, 0.1) - 0.5).abs() < 1e-12);
}

#[test]
fn a_swing_foot_and_bad_phases_have_zero_trust_and_bad_ramps_are_clamped() {
    assert_eq!(scheduled_trust(None), 0.0);
    for phase in [-0.1, 1.1, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(stance_trust(phase, 0.2), 0.0, "phase {phase}");
    }
    // No division by zero, always in [0, 1].
    for ramp in [0.0, -1.0, f64::NAN, 7.0, f64::INFINITY] {
        for k in 0..=20 {
            let t = stance_trust(k as f64 / 20.0, ramp);
            assert!((0.0..=1.0).contains(&t), "ramp {ramp}: {t}");
        }
    }
    // A ramp longer than half a stance is clamped to half: a triangle peaking at mid-stance.
    assert!((stance_trust(0.5, 7.0) - 1.0).abs() < 1e-12);
    assert!((stance_trust(0.25, 7.0) - 0.5).abs() < 1e-12);
}

#[test]
fn every_setting_is_validated_at_construction_with_its_name() {
    let model = quad_model::Model::go1();
    assert!(StateEstimator::new(&model, EstimatorSettings::default()).is_ok());
    type Setter = fn(&mut EstimatorSettings, f64);
    let fields: [(&str, Setter); 9] = [
        ("base_position_walk_m_per_sqrt_s", |s, x| {
            s.base_position_walk_m_per_sqrt_s = x
        }),
        ("acceleration_walk_mps_per_sqrt_s", |s, x| {
            s.acceleration_walk_mps_per_sqrt_s = x
        }),
        ("foot_position_walk_m_per_sqrt_s", |s, x| {
            s.foot_position_walk_m_per_sqrt_s = x
        }),
        ("foot_position_std_m", |s, x| s.foot_position_std_m = x),
        ("foot_velocity_std_mps", |s, x| s.foot_velocity_std_mps = x),
        ("foot_height_std_m", |s, x| s.foot_height_std_m = x),
        ("untrusted_contact_scale", |s, x| {
            s.untrusted_contact_scale = x
        }),
        ("initial_position_std_m", |s, x| {
            s.initial_position_std_m = x
        }),
        ("initial_velocity_std_mps", |s, x| {
            s.initial_velocity_std_mps = x
        }),
    ];
    for (name, set) in fields {
        // Zero is allowed only for the contact scale (contact then does not matter).
        let bad: &[f64] = if name == "untrusted_contact_scale" {
            &[-1.0, f64::NAN, f64::INFINITY]
        } else {
            &[0.0, -1.0, f64::NAN, f64::INFINITY]
        };
        for &x in bad {
            let mut s = EstimatorSettings::default();
            set(&mut s, x);
            let err = StateEstimator::new(&model, s).unwrap_err();
            assert_eq!(err, EstimatorError::InvalidSetting(name), "{name} = {x}");
            assert!(err.to_string().contains(name));
        }
    }
}
