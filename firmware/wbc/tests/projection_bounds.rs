//! Property: the discretized projected adaptation law keeps every estimate inside its bound set,
//! for any adaptation signal, any SPD Γ, any step and any starting point inside the set.
#![allow(clippy::needless_range_loop, clippy::field_reassign_with_default)]

use mra_wbc::adaptation::{Matrix6, ProjectionBound, Vector6, projected_step};
use proptest::prelude::*;

fn vec6(range: f64) -> impl Strategy<Value = Vector6> {
    prop::array::uniform6(-range..range).prop_map(Vector6::from)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]
    #[test]
    fn estimates_stay_within_bounds(
        max in prop::array::uniform6(0.01f64..100.0),
        epsilon in 0.01f64..1.0,
        start in vec6(1.0),
        ys in prop::collection::vec(vec6(1e6), 1..40),
        gamma_factor in prop::array::uniform6(-1.0f64..1.0),
        gamma_scale in 1e-3f64..1e4,
        dt in 0.0f64..0.1,
    ) {
        let bound = ProjectionBound { max, epsilon };
        // Start anywhere inside the set: scale a unit-cube point into the ellipsoid.
        let mut theta = Vector6::from_fn(|k, _| start[k] * max[k] / 6f64.sqrt());
        // An SPD Γ = B Bᵀ + c I from arbitrary entries.
        let b = Matrix6::from_fn(|i, j| gamma_factor[(i + 2 * j) % 6]);
        let gamma = (b * b.transpose() + Matrix6::identity() * 0.1) * gamma_scale;
        for y in &ys {
            projected_step(&mut theta, y, &gamma, &bound, dt);
            prop_assert!(theta.iter().all(|v| v.is_finite()));
            prop_assert!(bound.normalized_norm_squared(&theta) <= 1.0 + 1e-12,
                "left the bound: {}", bound.normalized_norm_squared(&theta));
        }
    }

    #[test]
    fn non_finite_signals_leave_the_estimate_unchanged(v in 0usize..6, which in 0usize..3) {
        let bound = ProjectionBound { max: [1.0; 6], epsilon: 0.1 };
        let mut theta = Vector6::from_element(0.1);
        let before = theta;
        let mut y = Vector6::from_element(1.0);
        y[v] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][which];
        projected_step(&mut theta, &y, &Matrix6::identity(), &bound, 0.01);
        prop_assert_eq!(theta, before);
    }
}
