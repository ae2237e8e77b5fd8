//! Issue 15, deliverable 5: a swing's landing must not move once the swing is under way. Closed
//! loop on the MPC's own prediction model over stepping-stone bars (the paper's 0.45 m bars with
//! 0.15 and 0.16 m gaps, and mixed 0.30 / 0.45 / 0.60 m bars with 0.10–0.20 m gaps), ~1,100
//! updates in all: the velocity feedback sweeps the nominal footholds across every bar and gap.

mod common;

use std::collections::BTreeMap;

use common::*;
use local_mpc::*;
use nalgebra::Vector3;
use terrain::{SafeRegions, TerrainBox};

/// Bars of the given (width, gap following it) from x = -0.45, tops at z = 0, 0.6 m deep gaps
/// over a floor, then a floor to walk off onto.
fn bars(layout: &[(f64, f64)]) -> SafeRegions {
    let mut boxes = vec![TerrainBox::from_bounds(-1.5, 12.0, -1.0, 1.0, -1.0, -0.6)];
    let mut x = -0.45;
    for &(width, gap) in layout {
        boxes.push(TerrainBox::from_bounds(x, x + width, -1.0, 1.0, -0.6, 0.0));
        x += width + gap;
    }
    SafeRegions::from_boxes(&boxes, 0.03).unwrap()
}

/// What one run saw.
#[derive(Debug, Default)]
struct Run {
    /// Swings in progress whose landing (region or foothold) changed after the lock point.
    moved: usize,
    /// Executed landings (the prediction model's foot at touchdown) outside their region.
    in_gap: usize,
    /// Touchdowns planned outside their region.
    planned_outside: usize,
    /// Swings followed from lift-off to touchdown.
    landed: usize,
    /// Swings whose region changed after lift-off.
    region_moved: usize,
}

/// `updates` updates over `regions` with the planner's lock at `lock_fraction`; landings are
/// watched from `watch_fraction` of each swing on. The region lock is on or off, and the base's
/// forward velocity is kicked by up to `kick_mps` every tenth update (a push, or the surge of a
/// long step, as the planner sees it).
fn run_with(
    regions: SafeRegions,
    updates: usize,
    lock_fraction: f64,
    watch_fraction: f64,
    region_lock: bool,
    kick_mps: f64,
) -> Run {
    let mut h = Harness::new(
        regions,
        -0.05,
        0.0,
        Vector3::new(0.3, 0.0, 0.0),
        LocalMpcSettings::default(),
    );
    h.footsteps
        .set_landing_lock_fraction(lock_fraction)
        .unwrap();
    h.footsteps.set_region_lock(region_lock);
    // (leg, touchdown time in µs) → the region at the first update after lift-off.
    let mut lifted: BTreeMap<(usize, i64), usize> = BTreeMap::new();
    let mut out = Run::default();
    // (leg, touchdown time in µs) → the landing seen once past the lock point.
    let mut seen: BTreeMap<(usize, i64), Touchdown> = BTreeMap::new();
    for step in 0..updates {
        let info = h.update();
        assert_eq!(info.status, UpdateStatus::Solved, "step {step}: {info:?}");
        let plan = h.mpc.plan().unwrap();
        for td in &plan.touchdowns {
            if td.target.violation(&td.p_foot.xy()) > 1e-4 {
                out.planned_outside += 1;
            }
        }
        for leg in 0..4 {
            for sw in &h.last_contacts.swings[leg] {
                if sw.liftoff_s <= h.t && h.t < sw.touchdown_s {
                    let key = (leg, (sw.touchdown_s * 1e6).round() as i64);
                    let first = *lifted.entry(key).or_insert(sw.touchdown.region);
                    if first != sw.touchdown.region {
                        out.region_moved += 1;
                    }
                }
                let lock_s = sw.liftoff_s + watch_fraction * (sw.touchdown_s - sw.liftoff_s);
                if !(sw.liftoff_s <= h.t && lock_s <= h.t && h.t < sw.touchdown_s) {
                    continue;
                }
                let key = (leg, (sw.touchdown_s * 1e6).round() as i64);
                match seen.get(&key) {
                    Some(first) if *first != sw.touchdown => out.moved += 1,
                    Some(_) => {}
                    None => {
                        seen.insert(key, sw.touchdown.clone());
                    }
                }
            }
        }
        let before = h.t;
        h.advance();
        if step % 10 == 9 {
            h.x[layout::V] += kick_mps * (1.7 * step as f64).sin();
        }
        // Swings that touched down during this step: where did the model's foot land?
        let feet = h.feet(&h.x.clone());
        for (&(leg, td_us), target) in &seen {
            let td_s = td_us as f64 * 1e-6;
            if before < td_s && td_s <= h.t + 1e-9 {
                out.landed += 1;
                // The region is the bar shrunk by its 0.03 m margin: beyond that, the foot is off it.
                if target.violation(&feet[leg].xy()) > 0.03 {
                    out.in_gap += 1;
                }
            }
        }
    }
    out
}

fn course_runs(lock_fraction: f64, watch_fraction: f64) -> Vec<Run> {
    course_runs_with(lock_fraction, watch_fraction, true, 0.0)
}

fn course_runs_with(
    lock_fraction: f64,
    watch_fraction: f64,
    region_lock: bool,
    kick_mps: f64,
) -> Vec<Run> {
    let paper = |gap| bars(&[(0.45, gap); 16]);
    let mixed = bars(&[
        (0.45, 0.15),
        (0.30, 0.10),
        (0.60, 0.20),
        (0.45, 0.12),
        (0.30, 0.18),
        (0.60, 0.10),
        (0.45, 0.20),
        (0.30, 0.15),
        (0.60, 0.12),
        (0.45, 0.18),
        (0.30, 0.20),
        (0.60, 0.15),
    ]);
    vec![
        run_with(
            paper(0.15),
            400,
            lock_fraction,
            watch_fraction,
            region_lock,
            kick_mps,
        ),
        run_with(
            paper(0.16),
            300,
            lock_fraction,
            watch_fraction,
            region_lock,
            kick_mps,
        ),
        run_with(
            mixed,
            400,
            lock_fraction,
            watch_fraction,
            region_lock,
            kick_mps,
        ),
    ]
}

#[test]
fn landing_lock_keeps_a_swing_in_progress_on_its_bar() {
    let lock = footsteps::DEFAULT_LANDING_LOCK_FRACTION;
    let runs = course_runs(lock, lock);
    for (i, r) in runs.iter().enumerate() {
        eprintln!("course {i}: {r:?}");
        assert!(r.landed > 80, "course {i}: {r:?}");
        assert_eq!(
            r.moved, 0,
            "course {i}: a landing moved after the lock: {r:?}"
        );
        assert_eq!(r.planned_outside, 0, "course {i}: {r:?}");
        assert_eq!(r.in_gap, 0, "course {i}: {r:?}");
    }
}

#[test]
fn landing_lock_off_lets_landings_jump_late_on_the_same_courses() {
    // The same courses with the lock off (fraction 1), watched from lift-off: landings of swings
    // in progress do move, so the courses exercise what the lock prevents.
    let runs = course_runs(1.0, 0.0);
    let moved: usize = runs.iter().map(|r| r.moved).sum();
    for (i, r) in runs.iter().enumerate() {
        eprintln!("course {i} (no lock): {r:?}");
    }
    assert!(moved > 0, "{runs:?}");
}

/// The velocity kicks of the region-lock test, m/s.
const KICK_MPS: f64 = 0.3;

#[test]
fn region_lock_keeps_a_swing_on_the_stone_it_lifted_off_for_while_its_landing_point_still_moves() {
    // The robot planner's landing lock (half way through a swing) leaves the first half of
    // every swing free: without the region lock, the velocity feedback of kicked bases sends
    // some swings in the air to another bar; with it, none changes its bar, while landing points still follow the
    // feedback inside their bar, and no executed landing is in a gap.
    let free = course_runs_with(0.5, 0.0, false, KICK_MPS);
    let free_moved: usize = free.iter().map(|r| r.region_moved).sum();
    for (i, r) in free.iter().enumerate() {
        eprintln!("course {i} (no region lock): {r:?}");
    }
    assert!(
        free_moved > 0,
        "the courses must exercise the lock: {free:?}"
    );
    let free_in_gap: usize = free.iter().map(|r| r.in_gap).sum();
    assert!(free_in_gap > 0, "a late switch lands in a gap: {free:?}");
    let locked = course_runs_with(0.5, 0.0, true, KICK_MPS);
    for (i, r) in locked.iter().enumerate() {
        eprintln!("course {i} (region lock): {r:?}");
        assert!(r.landed > 80, "course {i}: {r:?}");
        assert_eq!(r.region_moved, 0, "course {i}: {r:?}");
        assert_eq!(r.planned_outside, 0, "course {i}: {r:?}");
        assert_eq!(r.in_gap, 0, "course {i}: {r:?}");
    }
    let still_moving: usize = locked.iter().map(|r| r.moved).sum();
    assert!(
        still_moving > 0,
        "landing points must still follow the feedback: {locked:?}"
    );
}
