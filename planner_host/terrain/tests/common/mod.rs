//! Shared scenario setup of the integration tests: the paper's bars on a 4 m × 4 m, 0.05 m map.
#![allow(dead_code)]

use nalgebra::Vector2;
use terrain::scenarios::SteppingBars;
use terrain::{HeightMap, SafeRegions, SegmentationSettings, TerrainBox};

pub const RES: f64 = 0.05;
pub const N: usize = 80;
/// Floor extent of every scenario.
pub const FLOOR: (f64, f64, f64, f64) = (-2.5, 2.5, -2.5, 2.5);

/// Centre of cell (0, 0) so that the 80 × 80 cells tile [−2, 2]².
pub fn origin() -> Vector2<f64> {
    Vector2::new(-2.0 + 0.5 * RES, -2.0 + 0.5 * RES)
}

/// Six bars whose edges do not fall on cell borders (x from −1.93 m), y in [−1.6, 1.6].
pub fn bars(with_floor: bool) -> SteppingBars {
    SteppingBars {
        with_floor,
        ..SteppingBars::paper(-1.93, 6, -1.6, 1.6)
    }
}

pub fn bar_boxes(with_floor: bool) -> Vec<TerrainBox> {
    bars(with_floor).boxes(FLOOR)
}

pub fn map_of(boxes: &[TerrainBox]) -> HeightMap {
    HeightMap::from_boxes(boxes, origin(), RES, N, N, None).unwrap()
}

pub fn regions_of_map(boxes: &[TerrainBox]) -> SafeRegions {
    SafeRegions::from_height_map(&map_of(boxes), &SegmentationSettings::default()).unwrap()
}

/// Exact highest box top a disk of `radius` over `p` touches (the ground truth).
pub fn true_max_height(boxes: &[TerrainBox], p: &Vector2<f64>, radius: f64) -> Option<f64> {
    boxes
        .iter()
        .filter(|b| b.meets_disk(p, radius))
        .map(TerrainBox::top)
        .reduce(f64::max)
}

/// Whether `p` is inside bar `k` shrunk by `margin` (with `tol` slack).
pub fn in_bar_with_margin(
    b: &SteppingBars,
    p: &Vector2<f64>,
    margin: f64,
    tol: f64,
) -> Option<usize> {
    (0..b.count).find(|&k| {
        let (x0, x1, y0, y1) = b.bar_rect(k);
        p.x >= x0 + margin - tol
            && p.x <= x1 - margin + tol
            && p.y >= y0 + margin - tol
            && p.y <= y1 - margin + tol
    })
}
