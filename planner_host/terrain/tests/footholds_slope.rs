//! Projection onto tilted regions (a 20° ramp with a step), checked against brute force.

mod common;

use common::*;
use nalgebra::{Vector2, Vector3};
use proptest::prelude::*;
use std::sync::OnceLock;
use terrain::{
    FootholdError, FootholdPlanner, FootholdSettings, HeightMap, SafeRegions, SegmentationSettings,
};

fn ramp_height(x: f64, y: f64) -> f64 {
    let slope = 20f64.to_radians().tan();
    if x < 0.0 {
        slope * x + 0.05 * y
    } else {
        0.3 + 0.05 * y
    }
}

fn planner() -> &'static FootholdPlanner {
    static PLANNER: OnceLock<FootholdPlanner> = OnceLock::new();
    PLANNER.get_or_init(|| {
        let map = HeightMap::from_fn(origin(), RES, N, N, ramp_height).unwrap();
        let regions = SafeRegions::from_height_map(&map, &SegmentationSettings::default()).unwrap();
        assert!(regions.len() >= 2, "ramp and landing are separate planes");
        FootholdPlanner::new(regions, FootholdSettings::default()).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn tilted_projection_is_optimal(
        hx in -1.5f64..1.5, hy in -1.3f64..1.3, dx in -0.45f64..0.45, dy in -0.45f64..0.45, hz in 0.3f64..0.45,
    ) {
        let planner = planner();
        let limits = planner.settings().limits;
        let ground = ramp_height(hx, hy);
        let hip = Vector3::new(hx, hy, ground + hz);
        let p_nom = Vector3::new(hx + dx, hy + dy, ground);
        let cost = |p: &Vector3<f64>| {
            let e = ((p - hip).norm() - limits.nominal_reach_m).max(0.0);
            (p.xy() - p_nom.xy()).norm() + limits.weight * e * e
        };
        let mut brute = f64::INFINITY;
        for r in planner.regions().regions() {
            if r.signed_distance(&hip.xy()) > limits.max_reach_m {
                continue;
            }
            for i in 0..=200 {
                for j in 0..=200 {
                    let q = Vector2::new(hx - 0.5 + i as f64 * 0.005, hy - 0.5 + j as f64 * 0.005);
                    let p = r.lift(&q);
                    if r.contains(&q, 0.0)
                        && (p - hip).norm() <= limits.max_reach_m
                        && p.z <= hip.z - limits.min_hip_clearance_m
                    {
                        brute = brute.min(cost(&p));
                    }
                }
            }
        }
        match planner.project(0, &p_nom, &hip) {
            Ok(f) => prop_assert!(f.cost <= brute + 0.005, "cost {} vs brute force {}", f.cost, brute),
            Err(e) => {
                prop_assert_eq!(e, FootholdError::NoRegionInReach);
                prop_assert!(brute.is_infinite(), "out of reach, brute force found {}", brute);
            }
        }
    }
}
