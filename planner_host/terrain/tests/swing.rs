//! Swing paths never intersect the terrain: sampled densely and compared against the exact box
//! geometry (not the planner's own model), over bars, stairs and blocks.

mod common;

use common::*;
use nalgebra::{Vector2, Vector3};
use proptest::prelude::*;
use terrain::scenarios::stairs;
use terrain::{SafeRegions, SwingError, SwingSettings, SwingTrajectory, TerrainBox};

/// Lowest `z(t) − terrain` over 4001 samples (m), terrain = highest box top within the foot radius.
fn min_clearance(s: &SwingTrajectory, boxes: &[TerrainBox], radius: f64) -> f64 {
    (0..=4000)
        .map(|k| {
            let t = s.t_liftoff_s + s.duration_s() * k as f64 / 4000.0;
            let p = s.position(t);
            true_max_height(boxes, &p.xy(), radius).map_or(f64::INFINITY, |h| p.z - h)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A point of region `r`: x spread over its extent by `u`, y near the centre line by `v`.
fn point_in(r: &terrain::ConvexRegion, u: f64, v: f64) -> Vector3<f64> {
    let (x0, x1) = r
        .boundary
        .iter()
        .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.x), a.1.max(p.x)));
    r.lift(&r.closest_point(&Vector2::new(x0 + (x1 - x0) * u, -0.3 + 0.6 * v)))
}

/// The region containing `p` at height `z`.
fn region_at(regions: &SafeRegions, p: Vector2<f64>, z: f64) -> usize {
    (0..regions.len())
        .find(|&k| {
            let r = &regions.regions()[k];
            r.contains(&p, 0.0) && (r.height_at(&p) - z).abs() < 1e-6
        })
        .unwrap_or_else(|| panic!("no region at {p:?}, z = {z}"))
}

fn check_swing(
    boxes: &[TerrainBox],
    regions: &SafeRegions,
    i: usize,
    j: usize,
    u: [f64; 4],
    d: f64,
) {
    let settings = SwingSettings::default();
    let a = point_in(&regions.regions()[i], u[0], u[1]);
    // A step of a leg: at most 0.6 m ahead or behind.
    let b = point_in(&regions.regions()[j], u[2], u[3]);
    let rj = &regions.regions()[j];
    let b = rj.lift(&rj.closest_point(&Vector2::new(b.x.clamp(a.x - 0.6, a.x + 0.6), b.y)));
    let s = SwingTrajectory::plan(a, b, 1.0, 1.0 + d, regions, &settings)
        .unwrap_or_else(|e| panic!("no swing from {a:?} to {b:?}: {e}"));
    let c = min_clearance(&s, boxes, settings.foot_radius_m);
    assert!(
        c >= -1e-9,
        "swing {a:?} -> {b:?} clips the terrain by {c} m (apex {})",
        s.z_apex
    );
    assert!(s.z_apex <= a.z.max(b.z) + settings.max_apex_height_m + 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn bar_to_bar_swings_clear_the_edges(
        bar in 0usize..6, step in -1i32..=1, u in prop::array::uniform4(0.0f64..1.0), d in 0.15f64..0.4,
    ) {
        let b = bars(true);
        let boxes = bar_boxes(true);
        let regions = regions_of_map(&boxes);
        let target = (bar as i32 + step).clamp(0, 5) as usize;
        let centre = |k: usize| {
            let (x0, x1, _, _) = b.bar_rect(k);
            Vector2::new(0.5 * (x0 + x1), 0.0)
        };
        let (i, j) = (region_at(&regions, centre(bar), 0.0), region_at(&regions, centre(target), 0.0));
        check_swing(&boxes, &regions, i, j, u, d);
    }

    #[test]
    fn stair_swings_clear_the_risers(
        tread in 0usize..5, up in any::<bool>(), u in prop::array::uniform4(0.0f64..1.0), d in 0.15f64..0.4,
    ) {
        let boxes = stairs(-1.03, 5, 0.32, 0.15, (-1.5, 1.5), 0.0, FLOOR);
        let regions = regions_of_map(&boxes);
        // Level k: 0 the floor before the stairs, k ≥ 1 tread k − 1.
        let level = |k: usize| {
            if k == 0 {
                region_at(&regions, Vector2::new(-1.5, 0.0), 0.0)
            } else {
                let x0 = -1.03 + (k - 1) as f64 * 0.32;
                region_at(&regions, Vector2::new(x0 + 0.16, 0.0), 0.15 * k as f64)
            }
        };
        let (lo, hi) = (level(tread), level(tread + 1));
        let (i, j) = if up { (lo, hi) } else { (hi, lo) };
        check_swing(&boxes, &regions, i, j, u, d);
    }
}

#[test]
fn apex_is_raised_over_a_block_and_an_impossible_wall_is_a_status() {
    let floor = TerrainBox::from_bounds(-2.5, 2.5, -2.5, 2.5, -0.1, 0.0);
    let block = TerrainBox::from_bounds(-0.05, 0.05, -1.0, 1.0, 0.0, 0.2);
    let boxes = [floor, block];
    for regions in [
        regions_of_map(&boxes),
        SafeRegions::from_boxes(&boxes, 0.05).unwrap(),
    ] {
        let a = Vector3::new(-0.2, 0.0, 0.0);
        let b = Vector3::new(0.2, 0.0, 0.0);
        let s = SwingTrajectory::plan(a, b, 0.0, 0.3, &regions, &SwingSettings::default()).unwrap();
        assert!(
            s.z_apex > 0.2 + 0.03,
            "apex {} not above the 0.2 m block plus clearance",
            s.z_apex
        );
        assert!(min_clearance(&s, &boxes, 0.02) >= -1e-9);
        // The unchecked default apex would clip it: the check is what lifts the foot.
        let naive = SwingTrajectory::new(a, b, 0.0, 0.3, 0.08).unwrap();
        assert!(min_clearance(&naive, &boxes, 0.02) < 0.0);
    }
    let wall = TerrainBox::from_bounds(-0.05, 0.05, -1.0, 1.0, 0.0, 1.0);
    let regions = SafeRegions::from_boxes(&[floor, wall], 0.05).unwrap();
    let r = SwingTrajectory::plan(
        Vector3::new(-0.2, 0.0, 0.0),
        Vector3::new(0.2, 0.0, 0.0),
        0.0,
        0.3,
        &regions,
        &SwingSettings::default(),
    );
    assert!(matches!(r, Err(SwingError::CannotClear { .. })), "{r:?}");
}

#[test]
fn flat_ground_keeps_the_nominal_apex() {
    let boxes = [TerrainBox::from_bounds(-2.5, 2.5, -2.5, 2.5, -0.1, 0.0)];
    let regions = regions_of_map(&boxes);
    let s = SwingTrajectory::plan(
        Vector3::new(-0.1, 0.0, 0.0),
        Vector3::new(0.15, 0.05, 0.0),
        0.0,
        0.25,
        &regions,
        &SwingSettings::default(),
    )
    .unwrap();
    assert!((s.z_apex - 0.08).abs() < 1e-12);
    assert!(
        SwingTrajectory::plan(
            Vector3::new(f64::NAN, 0.0, 0.0),
            Vector3::zeros(),
            0.0,
            0.25,
            &regions,
            &SwingSettings::default()
        )
        .is_err()
    );
}
