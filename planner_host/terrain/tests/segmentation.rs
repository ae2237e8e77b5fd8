//! Segmentation of height maps: the paper's bars are recovered as their rectangles shrunk by the
//! margin (within one cell), gaps never become regions, slopes and stairs segment into planes.

mod common;

use common::*;
use nalgebra::{Vector2, Vector3};
use terrain::scenarios::stairs;
use terrain::{HeightMap, SafeRegions, SegmentationSettings, TerrainBox};

fn check_bars_recovered(with_floor: bool) {
    let b = bars(with_floor);
    let regions = regions_of_map(&bar_boxes(with_floor));
    let margin = SegmentationSettings::default().margin_m;
    for k in 0..b.count {
        let (x0, x1, y0, y1) = b.bar_rect(k);
        let on_bar: Vec<_> = regions
            .regions()
            .iter()
            .filter(|r| r.contains(&Vector2::new(0.5 * (x0 + x1), 0.0), 0.0))
            .collect();
        assert_eq!(
            on_bar.len(),
            1,
            "bar {k}: {} regions over its centre",
            on_bar.len()
        );
        let r = on_bar[0];
        assert!(
            (r.normal - Vector3::z()).norm() < 1e-9,
            "bar {k} normal {:?}",
            r.normal
        );
        assert!(r.height_at(&Vector2::new(x0, y0)).abs() < 1e-9);
        // Inside the true rectangle shrunk by the margin: never over the edge.
        for v in &r.boundary {
            assert!(
                v.x >= x0 + margin - 1e-9
                    && v.x <= x1 - margin + 1e-9
                    && v.y >= y0 + margin - 1e-9
                    && v.y <= y1 - margin + 1e-9,
                "bar {k}: vertex {v:?} outside [{x0}, {x1}] x [{y0}, {y1}] shrunk by {margin}"
            );
        }
        // …and at most one cell short of it on every side.
        let m = margin + RES + 1e-9;
        for c in [
            (x0 + m, y0 + m),
            (x1 - m, y0 + m),
            (x1 - m, y1 - m),
            (x0 + m, y1 - m),
        ] {
            assert!(
                r.contains(&Vector2::new(c.0, c.1), 1e-9),
                "bar {k}: {c:?} not covered"
            );
        }
    }
    // No region reaches into a gap (between the bars, along their whole length).
    for k in 0..b.count - 1 {
        let gap_x0 = b.bar_rect(k).1;
        let gap_x1 = b.bar_rect(k + 1).0;
        for i in 0..=15 {
            for j in 0..=64 {
                let p = Vector2::new(
                    gap_x0 + (gap_x1 - gap_x0) * i as f64 / 15.0,
                    -1.6 + 3.2 * j as f64 / 64.0,
                );
                for (ri, r) in regions.regions().iter().enumerate() {
                    assert!(
                        !r.contains(&p, 0.0),
                        "region {ri} reaches into gap {k} at {p:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn bars_with_floor_recovered_and_gaps_excluded() {
    check_bars_recovered(true);
}

#[test]
fn bottomless_bars_recovered() {
    check_bars_recovered(false);
    // Bottomless: only the bars are regions.
    assert_eq!(regions_of_map(&bar_boxes(false)).len(), 6);
}

#[test]
fn noisy_bars_are_still_recovered_inside_their_edges() {
    // ±5 mm of deterministic pseudo-noise, as an elevation map of real stones would have.
    let b = bars(false);
    let clean = map_of(&bar_boxes(false));
    let noisy: Vec<f64> = clean
        .heights()
        .iter()
        .enumerate()
        .map(|(i, h)| {
            h + 0.005 * (((i as u64).wrapping_mul(2_654_435_761) % 1000) as f64 / 500.0 - 1.0)
        })
        .collect();
    let map = HeightMap::new(clean.origin(), RES, N, N, noisy).unwrap();
    let regions = SafeRegions::from_height_map(&map, &SegmentationSettings::default()).unwrap();
    assert_eq!(regions.len(), b.count);
    for r in regions.regions() {
        assert!(r.normal.z > 0.999 && r.height_at(&Vector2::zeros()).abs() < 0.005);
        let k = in_bar_with_margin(&b, &r.centroid(), 0.05, 0.0).expect("region on a bar");
        for v in &r.boundary {
            assert!(
                in_bar_with_margin(&b, v, 0.05, 1e-9) == Some(k),
                "vertex {v:?} beyond bar {k}'s margin"
            );
        }
        assert!(r.area() > 0.9 * (0.45 - 0.1 - 2.0 * RES) * (3.2 - 0.1 - 2.0 * RES));
    }
}

#[test]
fn regions_from_boxes_are_exact_shrunk_tops() {
    let b = bars(true);
    let regions = SafeRegions::from_boxes(&bar_boxes(true), 0.05).unwrap();
    for k in 0..b.count {
        let (x0, x1, y0, y1) = b.bar_rect(k);
        let r = &regions.regions()[k];
        assert!((r.area() - (x1 - x0 - 0.1) * (y1 - y0 - 0.1)).abs() < 1e-9);
    }
    // The floor is cut around the bars: no floor region lies under a bar.
    for r in &regions.regions()[b.count..] {
        assert!(r.height_at(&Vector2::zeros()) < -0.59);
        for k in 0..b.count {
            let (x0, x1, _, _) = b.bar_rect(k);
            assert!(!r.contains(&Vector2::new(0.5 * (x0 + x1), 0.0), 0.0));
        }
    }
    assert_eq!(regions.height_at(&Vector2::new(-1.7, 0.0)), Some(0.0));
    assert_eq!(
        regions.normal_at(&Vector2::new(-1.7, 0.0)),
        Some(Vector3::z())
    );
}

#[test]
fn queries_nearest_region_and_signed_distance() {
    let b = bars(true);
    let regions = regions_of_map(&bar_boxes(true));
    let (x0, x1, _, _) = b.bar_rect(2);
    let p = Vector3::new(0.5 * (x0 + x1), 0.3, 0.2);
    let (i, d) = regions.nearest_region(&p).unwrap();
    assert!(
        (d - 0.2).abs() < 1e-9,
        "over the bar centre, 0.2 m above: {d}"
    );
    let sd = regions.signed_distance(i, &p.xy()).unwrap();
    // Half the bar width minus the margin and up to one cell.
    assert!(
        (-(0.225 - 0.05) - 1e-9..=-(0.225 - 0.05 - 0.05)).contains(&sd),
        "{sd}"
    );
    assert!(regions.signed_distance(usize::MAX, &p.xy()).is_none());
    let floor = regions.height_at(&Vector2::new(x1 + 0.07, 0.0)).unwrap();
    assert!((floor + 0.6).abs() < 1e-12, "{floor}");
}

#[test]
fn gentle_slope_is_one_tilted_region() {
    let slope = 15f64.to_radians().tan();
    let map = HeightMap::from_fn(origin(), RES, N, N, |x, y| slope * x + 0.02 * y).unwrap();
    let regions = SafeRegions::from_height_map(&map, &SegmentationSettings::default()).unwrap();
    assert_eq!(regions.len(), 1);
    let r = &regions.regions()[0];
    let expected = Vector3::new(-slope, -0.02, 1.0).normalize();
    assert!((r.normal - expected).norm() < 1e-9);
    // The map border is not an edge of the world, but unknown beyond: one cell plus the margin.
    let side = 4.0 - RES - 2.0 * 0.05;
    assert!((r.area() - side * side).abs() < 1e-9, "{}", r.area());
    let p = Vector2::new(0.3, -0.7);
    assert!((r.height_at(&p) - (slope * p.x + 0.02 * p.y)).abs() < 1e-9);
}

#[test]
fn steep_slope_has_no_region() {
    let slope = 40f64.to_radians().tan();
    let map = HeightMap::from_fn(origin(), RES, N, N, |x, _| slope * x).unwrap();
    let regions = SafeRegions::from_height_map(&map, &SegmentationSettings::default()).unwrap();
    assert!(regions.is_empty());
}

#[test]
fn stairs_give_one_horizontal_region_per_tread() {
    let boxes = stairs(-1.03, 5, 0.32, 0.15, (-1.5, 1.5), 0.0, FLOOR);
    let regions = regions_of_map(&boxes);
    for k in 0..5 {
        let x0 = -1.03 + k as f64 * 0.32;
        let x1 = if k == 4 { 2.0 } else { x0 + 0.32 };
        let z = 0.15 * (k + 1) as f64;
        let c = Vector2::new(0.5 * (x0 + x1), 0.0);
        let on: Vec<_> = regions
            .regions()
            .iter()
            .filter(|r| r.contains(&c, 0.0))
            .collect();
        assert_eq!(on.len(), 1, "tread {k}");
        let r = on[0];
        assert!((r.height_at(&c) - z).abs() < 1e-9 && (r.normal - Vector3::z()).norm() < 1e-9);
        for v in &r.boundary {
            assert!(
                v.x >= x0 + 0.05 - 1e-9 && v.x <= x1 - 0.05 + 1e-9,
                "tread {k} vertex {v:?}"
            );
            assert!(v.y >= -1.45 - 1e-9 && v.y <= 1.45 + 1e-9);
        }
        // Depth 0.32 minus two margins, at most a cell short on each side.
        if k < 4 {
            let depth = r.boundary.iter().map(|v| v.x).fold(f64::MIN, f64::max)
                - r.boundary.iter().map(|v| v.x).fold(f64::MAX, f64::min);
            assert!(
                depth >= 0.32 - 0.1 - 2.0 * RES - 1e-9,
                "tread {k} depth {depth}"
            );
        }
    }
}

#[test]
fn non_convex_patch_is_covered_by_inner_rectangles() {
    // An L-shaped platform 0.3 m above a bottomless void.
    let boxes = [
        TerrainBox::from_bounds(-1.0, 1.0, -1.0, -0.2, -0.3, 0.3),
        TerrainBox::from_bounds(-1.0, -0.2, -1.0, 1.0, -0.3, 0.3),
    ];
    let regions = regions_of_map(&boxes);
    assert!(regions.len() >= 2, "an L needs at least two convex pieces");
    let inside_l = |p: &Vector2<f64>, m: f64| {
        let a = p.x >= -1.0 + m && p.x <= 1.0 - m && p.y >= -1.0 + m && p.y <= -0.2 - m;
        let b = p.x >= -1.0 + m && p.x <= -0.2 - m && p.y >= -1.0 + m && p.y <= 1.0 - m;
        a || b
    };
    for r in regions.regions() {
        for v in &r.boundary {
            assert!(
                inside_l(v, 0.05 - 1e-9),
                "vertex {v:?} outside the L shrunk by the margin"
            );
        }
    }
    // Both arms are covered.
    for p in [Vector2::new(0.7, -0.6), Vector2::new(-0.6, 0.7)] {
        assert!(
            regions.regions().iter().any(|r| r.contains(&p, 0.0)),
            "{p:?} uncovered"
        );
    }
}

#[test]
fn a_rock_on_a_platform_is_avoided() {
    let boxes = [
        TerrainBox::from_bounds(-1.5, 1.5, -1.5, 1.5, -0.1, 0.0),
        TerrainBox::from_bounds(0.1, 0.2, 0.1, 0.2, 0.0, 0.08),
    ];
    let regions = regions_of_map(&boxes);
    let rock = Vector2::new(0.15, 0.15);
    for r in regions.regions() {
        assert!(
            r.signed_distance(&rock) > 0.05 + 0.05 - 1e-9,
            "a region comes within the margin of the rock"
        );
    }
    assert!(
        regions
            .regions()
            .iter()
            .any(|r| r.contains(&Vector2::new(-1.0, -1.0), 0.0))
    );
}

#[test]
fn rejects_bad_settings() {
    let map = map_of(&bar_boxes(true));
    let bad = SegmentationSettings {
        max_slope_rad: -1.0,
        ..Default::default()
    };
    assert!(SafeRegions::from_height_map(&map, &bad).is_err());
    assert!(SafeRegions::from_boxes(&bar_boxes(true), f64::NAN).is_err());
}

#[test]
fn rotated_stone_is_one_convex_region_inside_its_edges() {
    // A 0.6 m square stone turned by 30°, 0.3 m above a bottomless void.
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let local = |x: f64, y: f64| (c * x + s * y, -s * x + c * y);
    let map = HeightMap::from_fn(origin(), RES, N, N, |x, y| {
        let (u, v) = local(x - 0.2, y + 0.1);
        if u.abs() <= 0.3 && v.abs() <= 0.3 {
            0.3
        } else {
            f64::NAN
        }
    })
    .unwrap();
    let regions = SafeRegions::from_height_map(&map, &SegmentationSettings::default()).unwrap();
    assert_eq!(regions.len(), 1, "a convex stone is one region");
    let r = &regions.regions()[0];
    assert!((r.height_at(&Vector2::zeros()) - 0.3).abs() < 1e-9);
    for p in &r.boundary {
        let (u, v) = local(p.x - 0.2, p.y + 0.1);
        // Inside the stone by the margin (the hull of on-stone centres is inside a convex stone).
        assert!(
            u.abs() <= 0.3 - 0.05 + 1e-9 && v.abs() <= 0.3 - 0.05 + 1e-9,
            "vertex {p:?} at ({u}, {v})"
        );
    }
    // Not much smaller than the stone shrunk by the margin and a cell's diagonal.
    let inner = 0.6 - 2.0 * (0.05 + RES * std::f64::consts::SQRT_2);
    assert!(r.area() >= inner * inner, "area {}", r.area());
}

#[test]
fn non_finite_queries_answer_none() {
    let regions = regions_of_map(&bar_boxes(true));
    let nan = Vector2::new(f64::NAN, 0.0);
    assert!(regions.height_at(&nan).is_none());
    assert!(regions.normal_at(&nan).is_none());
    assert!(regions.max_height_in_disk(&nan, 0.02).is_none());
    assert!(regions.signed_distance(0, &nan).is_none());
    assert!(
        regions
            .nearest_region(&Vector3::new(0.0, f64::INFINITY, 0.0))
            .is_none()
    );
}

/// A 15° ramp between two flat floors, as a height map: three regions, one per plane, each with
/// its plane's normal, each inside its own surface. Region growing that compared neighbouring
/// cells only walked across both creases (the local fits change by ~7.5° per cell there) and fit
/// one plane to floor, ramp and top.
#[test]
fn a_ramp_between_floors_splits_at_both_creases() {
    let slope = 15f64.to_radians();
    let rise = slope.tan();
    // Floor x < 1, ramp 1 ≤ x ≤ 2, top x > 2 (z = tan 15°).
    let height = |x: f64, _y: f64| rise * (x - 1.0).clamp(0.0, 1.0);
    let map = HeightMap::from_fn(Vector2::new(-0.5, -0.8), 0.05, 71, 33, height).unwrap();
    let regions = SafeRegions::from_height_map(&map, &SegmentationSettings::default()).unwrap();
    let ramp_normal = Vector3::new(-rise, 0.0, 1.0).normalize();
    for (x, normal, name) in [
        (0.3, Vector3::z(), "floor"),
        (1.5, ramp_normal, "ramp"),
        (2.7, Vector3::z(), "top"),
    ] {
        let p = Vector2::new(x, 0.0);
        let over: Vec<_> = regions
            .regions()
            .iter()
            .filter(|r| r.contains(&p, 0.0))
            .collect();
        assert_eq!(over.len(), 1, "{name}: {} regions over x = {x}", over.len());
        let r = over[0];
        let angle = r.normal.dot(&normal).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(
            angle < 1.0,
            "{name}: normal {:?} is {angle:.2}° off",
            r.normal
        );
        // Every vertex lies on the region's own true surface, within 1 cm.
        for v in &r.boundary {
            let err = (r.height_at(v) - height(v.x, v.y)).abs();
            assert!(
                err < 0.01,
                "{name}: vertex {v:?} is {err:.4} m off the terrain"
            );
        }
    }
}
