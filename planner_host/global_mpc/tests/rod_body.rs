//! The rod between the robots is a collision body (bug C: only the payload and the robots were
//! spheres, so an obstacle between a robot and the payload at rod height went through the rod).

mod common;

use common::{closed_loop, settings_at, start, target, team_mpc};
use global_mpc::{Body, BodySphere, FlatGround, GlobalMpc, Obstacle, PayloadState};
use nalgebra::Vector3;

/// A short horizontal bar across the path at the rod's height (0.35 m, the robots' base height
/// with the rod mounted there), between the payload's path (y = 0) and robot 0's (y = 0.5): it
/// ends 0.15 m from each of their clearance spheres' centres' paths, so no sphere touches it.
fn bar_between_the_spheres() -> Obstacle {
    Obstacle::Bar {
        a: Vector3::new(1.0, 0.17, 0.35),
        b: Vector3::new(1.0, 0.33, 0.35),
        radius_m: 0.02,
    }
}

/// The rod's clearance to `o` at `x`, m, from the geometry alone: the segment between the rod
/// ends, minus the rod's radius.
fn rod_clearance(mpc: &GlobalMpc, o: &Obstacle, x: &PayloadState) -> f64 {
    let g = mpc.geometry();
    let end0 = x.p + x.q * g.rod_end_in_payload(0);
    let end1 = x.p + x.q * g.rod_end_in_payload(1);
    o.segment_distance(&end0, &end1).0 - mpc.settings().rod_radius_m
}

fn run(rod_collision: bool) -> (GlobalMpc, Vec<PayloadState>, f64) {
    let mut settings = settings_at(0.35);
    settings.sqp_iterations = 2;
    settings.rod_collision = rod_collision;
    let bar = bar_between_the_spheres();
    let mut mpc = team_mpc(settings, &[bar], target(2.5, 0.0));
    let (visited, reports) = closed_loop(&mut mpc, start(0.35), &FlatGround(0.0), 110, 0.1);
    // Every update's plan is accepted; where the plan yaws the rod around the bar's end, the
    // rotation's linearization leaves a few millimetres of violation at the far end of a
    // horizon (and a dynamics defect of the same size; reported, not hidden), never at the states the team visits (checked below).
    let mut worst: f64 = 0.0;
    for (i, r) in reports.iter().enumerate() {
        assert!(r.plan_accepted, "rod {rod_collision} update {i}: {r:?}");
        for v in &r.violations {
            worst = worst.min(v.value);
        }
    }
    eprintln!("rod {rod_collision}: worst reported violation {worst:.4} m");
    assert!(worst > -0.01);
    let closest = visited
        .iter()
        .map(|x| rod_clearance(&mpc, &bar, x))
        .fold(f64::INFINITY, f64::min);
    (mpc, visited, closest)
}

#[test]
fn the_rod_keeps_clear_of_a_bar_between_the_payload_and_a_robot() {
    // Without the rod body the plan walks straight through the bar.
    let (_, visited, closest) = run(false);
    eprintln!("without the rod body: closest rod clearance {closest:.3} m");
    assert!(closest < -0.03, "the rod went through the bar: {closest}");
    assert!(visited.last().unwrap().p.x > 2.3);
    // With it, the team ducks or rises past the bar and still arrives.
    let (mpc, visited, closest) = run(true);
    let (low, high) = visited.iter().fold((f64::INFINITY, 0.0f64), |(l, h), x| {
        (l.min(x.p.z), h.max(x.p.z))
    });
    eprintln!(
        "with the rod body: closest rod clearance {closest:.4} m, payload z {low:.3}..{high:.3}"
    );
    assert!(closest >= -1e-3, "the rod touched the bar: {closest}");
    let end = visited.last().unwrap();
    assert!(
        end.p.x > 2.3 && (end.p.z - 0.35).abs() < 0.02,
        "through and back to nominal: {}",
        end.p
    );
    // The MPC's own barrier of the rod body agrees with the geometry.
    let rod = mpc
        .collision_spheres()
        .iter()
        .position(|s| s.body == Body::Rod)
        .unwrap();
    for x in &visited {
        let b = mpc.barrier_value(rod, &bar_between_the_spheres(), x);
        assert!((b - rod_clearance(&mpc, &bar_between_the_spheres(), x)).abs() < 1e-9);
    }
}

#[test]
fn the_rod_body_is_a_capsule_from_rod_end_to_rod_end_and_robots_can_be_boxes() {
    let mut settings = settings_at(0.35);
    settings.robot_spheres = BodySphere::covering_box(0.38, 0.28, 0.12, 0.02);
    let mpc = team_mpc(settings, &[], target(1.0, 0.0));
    let bodies = mpc.collision_spheres();
    assert_eq!(bodies.len(), 1 + 2 * 2 + 1);
    let rod = bodies.last().unwrap();
    assert_eq!(rod.body, Body::Rod);
    assert_eq!(rod.radius_m, 0.02);
    assert_eq!(rod.half_axis_payload, mpc.geometry().rod_end_in_payload(0));
    assert_eq!(rod.offset_payload, Vector3::zeros());
    // Robot 0's two spheres sit along its length at its base, ahead and behind.
    let r0: Vec<_> = bodies.iter().filter(|s| s.body == Body::Robot(0)).collect();
    assert_eq!(r0.len(), 2);
    assert!((r0[0].offset_payload - Vector3::new(-0.095, 0.5, 0.0)).norm() < 1e-12);
    assert!((r0[1].offset_payload - Vector3::new(0.095, 0.5, 0.0)).norm() < 1e-12);
}
