//! Only walking surfaces reachable from where the robot stands are safe regions: a segmented
//! map also holds the floors of gaps and the tops of obstacles (issue 16).

use nalgebra::{Vector2, Vector3};
use terrain::{HeightMap, SafeRegions, SegmentationSettings, StepLimits, TerrainBox};

/// Floors at z = 0 with three 0.15 m gaps whose floor is 0.6 m down, and a block 1.5 m tall
/// beside them, as one 0.05 m height map over 4 × 2 m.
fn course_map() -> HeightMap {
    let res = 0.05;
    let (nx, ny) = (80usize, 40usize);
    let mut heights = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            let x = (ix as f64 + 0.5) * res;
            let y = (iy as f64 + 0.5) * res;
            let in_gap = [(1.0, 1.15), (1.6, 1.75), (2.2, 2.35)]
                .iter()
                .any(|&(a, b)| x > a && x < b);
            let on_block = x > 3.0 && y > 1.4;
            heights.push(if on_block {
                1.5
            } else if in_gap {
                -0.6
            } else {
                0.0
            });
        }
    }
    HeightMap::new(Vector2::new(0.5 * res, 0.5 * res), res, nx, ny, heights).unwrap()
}

fn heights(r: &SafeRegions) -> Vec<f64> {
    r.regions()
        .iter()
        .map(|g| g.height_at(&g.boundary[0]))
        .collect()
}

#[test]
fn gap_floors_and_block_tops_are_not_reachable_walking_surfaces() {
    let settings = SegmentationSettings {
        // Small enough for the gap floors to survive segmentation, as a wider gap's would.
        min_width_m: 0.01,
        min_area_m2: 0.0,
        margin_m: 0.02,
        ..SegmentationSettings::default()
    };
    let mut regions = SafeRegions::from_height_map(&course_map(), &settings).unwrap();
    let before = heights(&regions);
    assert!(before.iter().any(|&z| z < -0.5), "a gap floor: {before:?}");
    assert!(before.iter().any(|&z| z > 1.4), "the block top: {before:?}");
    let dropped = regions.retain_reachable(&Vector3::new(0.3, 0.3, 0.0), &StepLimits::UNITREE);
    let after = heights(&regions);
    assert!(dropped >= 2, "{dropped}");
    assert!(after.iter().all(|z| z.abs() < 1e-6), "{after:?}");
    // The floor past the last gap is still there.
    assert!(
        regions
            .regions()
            .iter()
            .any(|g| g.contains(&Vector2::new(3.5, 0.5), 0.0)),
        "the last floor: {:?}",
        regions
            .regions()
            .iter()
            .map(|g| &g.boundary)
            .collect::<Vec<_>>()
    );
}

#[test]
fn a_step_too_high_or_a_gap_too_wide_ends_what_is_reachable() {
    let boxes = [
        TerrainBox::from_bounds(0.0, 1.0, 0.0, 1.0, -0.5, 0.0),
        // 0.15 m up across a 0.2 m gap: reachable.
        TerrainBox::from_bounds(1.2, 2.0, 0.0, 1.0, -0.5, 0.15),
        // 0.3 m further up, no gap: too high.
        TerrainBox::from_bounds(2.0, 3.0, 0.0, 1.0, -0.5, 0.45),
        // Level with the first, 0.8 m away: too far.
        TerrainBox::from_bounds(-1.8, -0.8, 0.0, 1.0, -0.5, 0.0),
    ];
    let mut regions = SafeRegions::from_boxes(&boxes, 0.02).unwrap();
    assert_eq!(regions.len(), 4);
    let dropped = regions.retain_reachable(&Vector3::new(0.5, 0.5, 0.0), &StepLimits::UNITREE);
    assert_eq!(dropped, 2);
    let mut h = heights(&regions);
    h.sort_by(f64::total_cmp);
    assert!(
        (h[0] - 0.0).abs() < 1e-9 && (h[1] - 0.15).abs() < 1e-9,
        "{h:?}"
    );
}

#[test]
fn nothing_is_reachable_from_a_start_far_from_every_region() {
    let floor = TerrainBox::from_bounds(0.0, 1.0, 0.0, 1.0, -0.5, 0.0);
    let mut regions = SafeRegions::from_boxes(&[floor], 0.02).unwrap();
    assert_eq!(
        regions.retain_reachable(&Vector3::new(5.0, 5.0, 0.0), &StepLimits::UNITREE),
        1
    );
    assert!(regions.is_empty());
}
