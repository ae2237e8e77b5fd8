//! Foothold projection on the paper's stepping-stone bars: every projected foothold lies on a bar
//! with the margin, the projection is the optimum of ‖p_nom − p‖ + f_kin(p) (checked against a
//! brute-force search), and with no region in reach the status says so.

mod common;

use common::*;
use nalgebra::{Vector2, Vector3};
use proptest::prelude::*;
use std::sync::OnceLock;
use terrain::scenarios::SteppingBars;
use terrain::{
    FootholdError, FootholdPlanner, FootholdSettings, GaitParams, GaitSchedule, KinematicLimits,
    SafeRegions, TerrainBox,
};

const HIP_Z: f64 = 0.38;

/// Segmented once per test binary: the property tests project hundreds of cases onto it.
fn planner_on_map() -> &'static FootholdPlanner {
    static PLANNER: OnceLock<FootholdPlanner> = OnceLock::new();
    PLANNER.get_or_init(|| {
        FootholdPlanner::new(
            regions_of_map(&bar_boxes(true)),
            FootholdSettings::default(),
        )
        .unwrap()
    })
}

fn planner_on_boxes() -> &'static FootholdPlanner {
    static PLANNER: OnceLock<FootholdPlanner> = OnceLock::new();
    PLANNER.get_or_init(|| {
        let regions = SafeRegions::from_boxes(&bar_boxes(true), 0.05).unwrap();
        FootholdPlanner::new(regions, FootholdSettings::default()).unwrap()
    })
}

fn check_on_bar(
    b: &SteppingBars,
    planner: &FootholdPlanner,
    hip: Vector3<f64>,
    p_nom: Vector3<f64>,
) {
    let f = planner
        .project(0, &p_nom, &hip)
        .expect("a bar is always in reach over the field");
    let k = in_bar_with_margin(b, &f.p_proj.xy(), 0.05, 1e-9);
    assert!(
        k.is_some(),
        "foothold {:?} not on a bar with margin (nominal {:?})",
        f.p_proj,
        p_nom
    );
    assert!(f.p_proj.z.abs() < 1e-9, "foothold height {}", f.p_proj.z);
    assert!(
        f.constraint
            .iter()
            .all(|h| h.signed_distance(&f.p_proj.xy()) <= 1e-9)
    );
    assert!((f.normal.dot(&f.p_proj) - f.offset).abs() < 1e-9);
    assert!((f.p_proj - hip).norm() <= KinematicLimits::default().max_reach_m + 1e-6);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn footholds_on_bars_have_the_margin(
        hx in -1.9f64..1.5, hy in -1.3f64..1.3, dx in -0.25f64..0.25, dy in -0.25f64..0.25,
    ) {
        let b = bars(true);
        let hip = Vector3::new(hx, hy, HIP_Z);
        let p_nom = Vector3::new(hx + dx, hy + dy, 0.0);
        check_on_bar(&b, planner_on_map(), hip, p_nom);
        check_on_bar(&b, planner_on_boxes(), hip, p_nom);
    }

    #[test]
    fn projection_is_optimal(
        hx in -1.9f64..1.5, hy in -1.3f64..1.3, dx in -0.45f64..0.45, dy in -0.45f64..0.45,
        hz in 0.3f64..0.47,
    ) {
        let planner = planner_on_map();
        let limits = planner.settings().limits;
        let hip = Vector3::new(hx, hy, hz);
        let p_nom = Vector3::new(hx + dx, hy + dy, 0.0);
        let cost = |p: &Vector3<f64>| {
            let d = (p - hip).norm();
            let e = (d - limits.nominal_reach_m).max(0.0);
            (p.xy() - p_nom.xy()).norm() + limits.weight * e * e
        };
        // Brute force: a 5 mm grid over every region, hard limits applied.
        let mut brute = f64::INFINITY;
        for r in planner.regions().regions() {
            // Farther than the hard reach in x-y alone: no feasible point (keeps the oracle fast).
            if r.signed_distance(&hip.xy()) > limits.max_reach_m {
                continue;
            }
            let (x0, x1) = r.boundary.iter().fold((f64::MAX, f64::MIN), |a, v| (a.0.min(v.x), a.1.max(v.x)));
            let (y0, y1) = r.boundary.iter().fold((f64::MAX, f64::MIN), |a, v| (a.0.min(v.y), a.1.max(v.y)));
            let (nx, ny) = (((x1 - x0) / 0.005).ceil() as usize, ((y1 - y0) / 0.005).ceil() as usize);
            for i in 0..=nx {
                for j in 0..=ny {
                    let q = Vector2::new(x0 + (x1 - x0) * i as f64 / nx as f64, y0 + (y1 - y0) * j as f64 / ny as f64);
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
        match planner.project(1, &p_nom, &hip) {
            Ok(f) => {
                prop_assert!((cost(&f.p_proj) - f.cost).abs() < 1e-9);
                // The grid is 5 mm; the projection must be at least as good up to that spacing.
                prop_assert!(f.cost <= brute + 0.005, "cost {} vs brute force {}", f.cost, brute);
            }
            Err(e) => {
                prop_assert_eq!(e, FootholdError::NoRegionInReach);
                prop_assert!(brute.is_infinite(), "reported out of reach, brute force found {}", brute);
            }
        }
    }
}

#[test]
fn comfortable_nominal_inside_a_region_is_kept() {
    let planner = planner_on_map();
    let b = bars(true);
    let (x0, x1, _, _) = b.bar_rect(3);
    let p_nom = Vector3::new(0.5 * (x0 + x1) + 0.03, 0.2, 0.0);
    let hip = Vector3::new(p_nom.x, p_nom.y, HIP_Z);
    let f = planner.project(2, &p_nom, &hip).unwrap();
    assert!((f.p_proj.xy() - p_nom.xy()).norm() < 1e-12 && f.cost.abs() < 1e-12);
    assert_eq!(f.leg, 2);
}

#[test]
fn nominal_in_a_gap_moves_to_the_nearer_bar() {
    let planner = planner_on_map();
    let b = bars(true);
    let gap_x0 = b.bar_rect(2).1;
    // 0.03 m into the 0.15 m gap: the near bar (k = 2) wins.
    let p_nom = Vector3::new(gap_x0 + 0.03, 0.0, 0.0);
    let f = planner
        .project(0, &p_nom, &Vector3::new(p_nom.x, 0.0, HIP_Z))
        .unwrap();
    assert_eq!(in_bar_with_margin(&b, &f.p_proj.xy(), 0.05, 1e-9), Some(2));
}

#[test]
fn no_region_in_reach_is_a_status() {
    let planner = planner_on_map();
    // Far above the bars.
    let hip = Vector3::new(0.0, 0.0, 1.5);
    assert_eq!(
        planner.project(0, &Vector3::new(0.0, 0.0, 0.0), &hip),
        Err(FootholdError::NoRegionInReach)
    );
    // Beyond the map.
    let hip = Vector3::new(6.0, 0.0, HIP_Z);
    assert_eq!(
        planner.project(0, &Vector3::new(6.0, 0.0, 0.0), &hip),
        Err(FootholdError::NoRegionInReach)
    );
    // Only the floor of a gap, 0.6 m down: out of the leg's reach.
    let floor = [TerrainBox::from_bounds(-2.5, 2.5, -2.5, 2.5, -0.7, -0.6)];
    let p = FootholdPlanner::new(regions_of_map(&floor), FootholdSettings::default()).unwrap();
    assert_eq!(
        p.project(0, &Vector3::zeros(), &Vector3::new(0.0, 0.0, HIP_Z)),
        Err(FootholdError::NoRegionInReach)
    );
    // No regions at all.
    let empty = SafeRegions::from_boxes(&[], 0.05).unwrap();
    let p = FootholdPlanner::new(empty, FootholdSettings::default()).unwrap();
    assert_eq!(
        p.project(0, &Vector3::zeros(), &Vector3::new(0.0, 0.0, HIP_Z)),
        Err(FootholdError::NoRegionInReach)
    );
}

#[test]
fn bad_input_is_a_status() {
    let planner = planner_on_map();
    let hip = Vector3::new(0.0, 0.0, HIP_Z);
    assert_eq!(
        planner.project(0, &Vector3::new(f64::NAN, 0.0, 0.0), &hip),
        Err(FootholdError::InvalidInput)
    );
    assert_eq!(
        planner.project(4, &Vector3::zeros(), &hip),
        Err(FootholdError::InvalidInput)
    );
    let bad = FootholdSettings {
        limits: KinematicLimits {
            max_reach_m: 0.1,
            ..Default::default()
        },
        ..Default::default()
    };
    assert!(FootholdPlanner::new(regions_of_map(&bar_boxes(true)), bad).is_err());
}

#[test]
fn horizon_plan_lands_every_touchdown_on_a_bar() {
    let mut planner = planner_on_map().clone();
    let b = bars(true);
    let schedule = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5)).unwrap();
    let v = Vector3::new(0.4, 0.0, 0.0);
    // Base walks at 0.4 m/s from x = −1.2; hips at ±0.24 m, ±0.1 m.
    let hip_offsets = [(0.24, -0.1), (0.24, 0.1), (-0.24, -0.1), (-0.24, 0.1)];
    let hip_at = |leg: usize, t: f64| {
        let (ox, oy) = hip_offsets[leg];
        Vector3::new(-1.2 + 0.4 * t + ox, oy, HIP_Z)
    };
    let mut out = Vec::new();
    let n = planner.plan_horizon(
        &schedule,
        0.1,
        3.0,
        hip_at,
        &v,
        &Vector3::new(0.35, 0.0, 0.0),
        0.38,
        9.81,
        &mut out,
    );
    assert_eq!(n, out.len());
    // 3 s of a 0.5 s trot: 6 touchdowns per leg (one leg may have a seventh at the window's end).
    for leg in 0..4 {
        let count = out.iter().filter(|p| p.leg == leg).count();
        assert!((6..=7).contains(&count), "leg {leg}: {count} touchdowns");
    }
    for p in &out {
        assert!(
            p.status.is_ok(),
            "touchdown at {} s: {:?}",
            p.touchdown_s,
            p.status
        );
        assert!(p.touchdown_s > 0.1 && p.touchdown_s <= 3.1);
        assert!(in_bar_with_margin(&b, &p.foothold.p_proj.xy(), 0.05, 1e-9).is_some());
        // The nominal foothold is taken at mid-stance: 0.125 s after touchdown.
        assert!((p.nominal_time_s - p.touchdown_s - 0.125).abs() < 1e-9);
    }
}

#[test]
fn horizon_plan_keeps_its_region_across_updates() {
    // A nominal foothold near the middle of a gap, wobbling by ±5 mm between updates:
    // without hysteresis the chosen bar would flip with the wobble.
    let b = bars(true);
    // Midway between the two regions (not the bars: the map cuts them asymmetrically).
    let regions = planner_on_map().regions();
    let on_bar = |k: usize| {
        let (x0, x1, _, _) = b.bar_rect(k);
        let c = Vector2::new(0.5 * (x0 + x1), 0.0);
        regions
            .regions()
            .iter()
            .find(|r| r.contains(&c, 0.0))
            .unwrap()
    };
    let right_of_2 = on_bar(2)
        .boundary
        .iter()
        .map(|v| v.x)
        .fold(f64::MIN, f64::max);
    let left_of_3 = on_bar(3)
        .boundary
        .iter()
        .map(|v| v.x)
        .fold(f64::MAX, f64::min);
    let mid_gap = 0.5 * (right_of_2 + left_of_3);
    let schedule = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5)).unwrap();
    let zero = Vector3::zeros();
    let run = |hysteresis: f64| {
        let settings = FootholdSettings {
            region_hysteresis_m: hysteresis,
            ..Default::default()
        };
        let mut planner =
            FootholdPlanner::new(planner_on_map().regions().clone(), settings).unwrap();
        let mut out = Vec::new();
        let mut regions_seen = Vec::new();
        for k in 0..6 {
            let wobble = if k % 2 == 0 { -0.005 } else { 0.005 };
            let hip_at = |_: usize, _: f64| Vector3::new(mid_gap + wobble, 0.0, HIP_Z);
            planner.plan_horizon(
                &schedule,
                0.001 * k as f64,
                1.0,
                hip_at,
                &zero,
                &zero,
                0.38,
                9.81,
                &mut out,
            );
            let first = out.iter().find(|p| p.leg == 0).unwrap();
            assert!(first.status.is_ok());
            regions_seen.push(first.foothold.region);
        }
        regions_seen
    };
    let flicker = run(0.0);
    assert!(
        flicker.windows(2).any(|w| w[0] != w[1]),
        "the scenario must flicker without hysteresis"
    );
    let steady = run(0.02);
    assert!(
        steady.windows(2).all(|w| w[0] == w[1]),
        "regions {steady:?}"
    );
}

#[test]
fn a_kept_region_holds_a_touchdown_on_its_bar_as_the_nominal_foothold_crosses_the_gap() {
    // Leg 0 is in the air for the touchdown at 0.25 s, kept on the bar it lifted off for; the
    // base surges forward, so its nominal foothold moves past the middle of the gap and beyond.
    // Kept, the touchdown stays on its bar (at the edge nearest the nominal); not kept, it goes
    // to the next bar. A kept region out of the leg's reach is given up for the best one.
    let planner = planner_on_map();
    let regions = planner.regions();
    let b = bars(true);
    let region_of_bar = |k: usize| {
        let (x0, x1, _, _) = b.bar_rect(k);
        let c = Vector2::new(0.5 * (x0 + x1), 0.0);
        regions
            .regions()
            .iter()
            .position(|r| r.contains(&c, 0.0))
            .unwrap()
    };
    let (bar_2, bar_3) = (region_of_bar(2), region_of_bar(3));
    let (_, x1_of_2, _, _) = b.bar_rect(2);
    let schedule = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5)).unwrap();
    let zero = Vector3::zeros();
    let first_touchdown = |planner: &mut FootholdPlanner, x_hip: f64| {
        let mut out = Vec::new();
        let hip_at = |_: usize, _: f64| Vector3::new(x_hip, 0.0, HIP_Z);
        planner.plan_horizon(
            &schedule, 0.01, 1.0, hip_at, &zero, &zero, 0.38, 9.81, &mut out,
        );
        let first = out.iter().find(|p| p.leg == 0).unwrap().clone();
        assert!(first.status.is_ok(), "{first:?}");
        first
    };
    let mut kept = planner.clone();
    let mut free = planner.clone();
    let td = first_touchdown(&mut free.clone(), x1_of_2 - 0.05).touchdown_s;
    kept.keep_regions([(0, td, bar_2)]);
    for dx in [0.0, 0.05, 0.10, 0.15] {
        let x_hip = x1_of_2 + dx;
        let k = first_touchdown(&mut kept, x_hip);
        assert_eq!(k.foothold.region, bar_2, "kept, hip at {x_hip}: {k:?}");
        assert!(regions.regions()[bar_2].contains(&k.foothold.p_proj.xy(), 1e-9));
        let f = first_touchdown(&mut free, x_hip);
        if dx >= 0.10 {
            assert_eq!(f.foothold.region, bar_3, "not kept, hip at {x_hip}: {f:?}");
        }
    }
    // Far beyond the reach of the kept bar: the best region instead.
    let far = first_touchdown(&mut kept, x1_of_2 + 1.5);
    assert_ne!(far.foothold.region, bar_2, "{far:?}");
    // A single region on its own; a region that does not exist is out of reach.
    let mut out = terrain::Foothold::empty();
    let hip = Vector3::new(x1_of_2 + 0.1, 0.0, HIP_Z);
    planner
        .project_onto(0, &hip, &hip, bar_2, &mut out)
        .unwrap();
    assert_eq!(out.region, bar_2);
    assert_eq!(
        planner.project_onto(0, &hip, &hip, usize::MAX, &mut out),
        Err(FootholdError::NoRegionInReach)
    );
}
