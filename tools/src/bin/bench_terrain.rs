//! Terrain stage benchmark: segmentation of a 4 m × 4 m, 0.05 m height map (80 × 80 cells) of the
//! paper's stepping-stone bars, and one planning update of footholds — every touchdown of the four
//! legs in a 3 s horizon of a 0.5 s trot (about 6 per leg), each projected onto the best reachable
//! safe region. Also swing planning (four clearance-checked swings) for reference.
//!
//! Targets (issue 5): projection per update ≤ 100 µs, segmentation ≤ 20 ms.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;
use terrain::nalgebra::{Vector2, Vector3};
use terrain::scenarios::SteppingBars;
use terrain::{
    FootholdPlanner, FootholdSettings, GaitParams, GaitSchedule, HeightMap, SafeRegions,
    SegmentationSettings, SwingSettings, SwingTrajectory,
};
use tools::{LatencyStats, json_line};

const RES: f64 = 0.05;
const N: usize = 80;
const SEGMENTATION_RUNS: usize = 300;
const PROJECTION_RUNS: usize = 5000;
const SWING_RUNS: usize = 2000;

fn main() {
    let bars = SteppingBars::paper(-1.93, 6, -1.6, 1.6);
    let boxes = bars.boxes((-2.5, 2.5, -2.5, 2.5));
    let origin = Vector2::new(-2.0 + 0.5 * RES, -2.0 + 0.5 * RES);
    let map = HeightMap::from_boxes(&boxes, origin, RES, N, N, None).expect("valid map");
    let settings = SegmentationSettings::default();

    // Segmentation.
    let mut seg_us = Vec::with_capacity(SEGMENTATION_RUNS);
    let mut regions = None;
    for _ in 0..SEGMENTATION_RUNS {
        let t = Instant::now();
        let r = SafeRegions::from_height_map(black_box(&map), &settings).expect("valid settings");
        seg_us.push(t.elapsed().as_secs_f64() * 1e6);
        regions = Some(r);
    }
    let regions = regions.expect("at least one run");
    let n_regions = regions.len();
    let seg = LatencyStats::from_samples_us(&mut seg_us);

    // Foothold projection for one planning update.
    let mut planner =
        FootholdPlanner::new(regions.clone(), FootholdSettings::default()).expect("valid settings");
    let schedule = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5)).expect("valid gait");
    let hip_offsets = [(0.24, -0.13), (0.24, 0.13), (-0.24, -0.13), (-0.24, 0.13)];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut out = Vec::new();
    let mut proj_us = Vec::with_capacity(PROJECTION_RUNS);
    let (mut touchdowns, mut failures) = (0usize, 0usize);
    for _ in 0..PROJECTION_RUNS {
        let x0 = rng.random_range(-1.9..-0.3);
        let y0 = rng.random_range(-0.8..0.8);
        let t0 = rng.random_range(0.0..0.5);
        let v = Vector3::new(rng.random_range(0.0..0.4), rng.random_range(-0.1..0.1), 0.0);
        let v_des = Vector3::new(0.3, 0.0, 0.0);
        let hip_at = |leg: usize, t: f64| {
            let (ox, oy) = hip_offsets[leg];
            Vector3::new(x0 + v_des.x * (t - t0) + ox, y0 + oy, 0.38)
        };
        let t = Instant::now();
        let n = planner.plan_horizon(&schedule, t0, 3.0, hip_at, &v, &v_des, 0.38, 9.81, &mut out);
        proj_us.push(t.elapsed().as_secs_f64() * 1e6);
        touchdowns += n;
        failures += out.iter().filter(|p| p.status.is_err()).count();
    }
    let proj = LatencyStats::from_samples_us(&mut proj_us);
    let per_update = touchdowns as f64 / PROJECTION_RUNS as f64;

    // Four swings bar to bar, clearance-checked against the segmented map.
    let swing_settings = SwingSettings::default();
    let mut swing_us = Vec::with_capacity(SWING_RUNS);
    for _ in 0..SWING_RUNS {
        let k = rng.random_range(0..bars.count - 1);
        let (ax0, ax1, _, _) = bars.bar_rect(k);
        let (bx0, bx1, _, _) = bars.bar_rect(k + 1);
        let ends: Vec<(Vector3<f64>, Vector3<f64>)> = (0..4)
            .map(|_| {
                let y = rng.random_range(-1.0..1.0);
                (
                    Vector3::new(rng.random_range(ax0 + 0.1..ax1 - 0.1), y, 0.0),
                    Vector3::new(rng.random_range(bx0 + 0.1..bx1 - 0.1), y + 0.05, 0.0),
                )
            })
            .collect();
        let t = Instant::now();
        for (a, b) in &ends {
            let s = SwingTrajectory::plan(*a, *b, 0.0, 0.25, &regions, &swing_settings);
            black_box(&s);
        }
        swing_us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let swing = LatencyStats::from_samples_us(&mut swing_us);

    println!(
        "terrain: 80 x 80 map at {RES} m of {} bars -> {n_regions} safe regions",
        bars.count
    );
    println!("{}", seg.describe("segmentation (80x80)"));
    println!("{}", proj.describe("footholds / update"));
    println!(
        "  {per_update:.1} touchdowns per update (4 legs, 3 s, 0.5 s trot), {failures} without a region"
    );
    println!("{}", swing.describe("4 swings (clearance)"));
    println!(
        "{}",
        json_line(
            "bench_terrain",
            &[
                ("segmentation", format!("{{{}}}", seg.json_fields())),
                ("projection_update", format!("{{{}}}", proj.json_fields())),
                ("swing_4_legs", format!("{{{}}}", swing.json_fields())),
                ("regions", n_regions.to_string()),
                ("touchdowns_per_update", format!("{per_update:.2}")),
                ("projection_failures", failures.to_string()),
                ("cells", (N * N).to_string()),
            ],
        )
    );
}
