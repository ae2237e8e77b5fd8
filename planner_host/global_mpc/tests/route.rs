//! The route around obstacles (bug A: with the reference on the straight line to the target, a
//! bar standing on that line stopped the team 5 mm in front of it for good, every update
//! `Solved`: the bar's barrier gradient points straight back, a local minimum).

mod common;

use common::{closed_loop, print_violations, settings_at, start, target, team_mpc};
use global_mpc::{
    FlatGround, GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle, PayloadState, RouteStatus,
    UpdateReport,
};
use nalgebra::Vector3;

/// A bar standing on the straight line from the start to the target at x = 3 m (1 m high,
/// 5 cm radius, the course's standing bar), in front of the rod's middle.
fn standing_bar() -> Obstacle {
    Obstacle::Bar {
        a: Vector3::new(1.5, 0.0, 0.0),
        b: Vector3::new(1.5, 0.0, 1.0),
        radius_m: 0.05,
    }
}

/// The least barrier of any body against any obstacle over the visited states, m.
fn clearance(mpc: &GlobalMpc, visited: &[PayloadState]) -> f64 {
    let mut m = f64::INFINITY;
    for x in visited {
        for s in 0..mpc.collision_spheres().len() {
            for o in mpc.obstacles() {
                m = m.min(mpc.barrier_value(s, o, x));
            }
        }
    }
    m
}

fn all_solved(label: &str, visited: &[PayloadState], reports: &[UpdateReport]) {
    for (i, r) in reports.iter().enumerate() {
        assert!(
            r.status == MpcStatus::Solved && r.plan_accepted,
            "{label} update {i} at {:?}: {}",
            visited[i].p.as_slice(),
            print_violations(r)
        );
    }
}

/// The route of a first update from the start (then forgotten, so the run starts afresh).
fn first_route(mpc: &mut GlobalMpc) -> Vec<nalgebra::Vector2<f64>> {
    mpc.update(0.0, &start(0.35), &FlatGround(0.0));
    let route = mpc.route().to_vec();
    mpc.reset();
    route
}

fn settings(route: bool) -> GlobalMpcSettings {
    let mut s = settings_at(0.35);
    s.sqp_iterations = 2;
    s.route.enabled = route;
    s
}

#[test]
fn a_bar_standing_on_the_straight_line_is_walked_around() {
    // Without the route, and with the reference restarted at the team every update: the known
    // stall, now flagged. (A reference anchored in time, the default, pulls this team past the
    // bar's side at x = 1.53, y = -0.33: it escapes this minimum, but by luck, not by a route.)
    let mut no_route = settings(false);
    no_route.reference_lead_m = 0.0;
    let mut mpc = team_mpc(no_route, &[standing_bar()], target(3.0, 0.0));
    let (visited, reports) = closed_loop(&mut mpc, start(0.35), &FlatGround(0.0), 150, 0.1);
    let end = visited.last().unwrap();
    eprintln!(
        "straight line: stopped at {:?} yaw {:.3} (bar face at x = 1.45), clearance {:.4}, stalled from update {:?}",
        end.p.as_slice(),
        end.q.euler_angles().2,
        clearance(&mpc, &visited),
        reports.iter().position(|r| r.stalled)
    );
    assert!(end.p.x < 1.45, "stuck in front of the bar: {}", end.p);
    assert!(reports.last().unwrap().stalled, "the stall is reported");
    assert!(reports.iter().all(|r| r.status == MpcStatus::Solved));

    // With the route: around the bar to the target, every update solved, never closer than
    // the clearance radii.
    let mut mpc = team_mpc(settings(true), &[standing_bar()], target(3.0, 0.0));
    let first_route = first_route(&mut mpc);
    let (visited, reports) = closed_loop(&mut mpc, start(0.35), &FlatGround(0.0), 150, 0.1);
    all_solved("route", &visited, &reports);
    assert_eq!(reports[0].route, RouteStatus::Path);
    let end = visited.last().unwrap();
    let c = clearance(&mpc, &visited);
    let side = visited.iter().map(|x| x.p.y.abs()).fold(0.0, f64::max);
    eprintln!(
        "route: reached {:?}, least clearance {c:.4} m, widest |y| {side:.3} m, first route {first_route:?}",
        end.p.as_slice(),
    );
    // The route keeps the team's 1.2 m width (rod, robot spheres, 0.1 m margin) off the bar.
    let widest = first_route.iter().map(|p| p.y.abs()).fold(0.0, f64::max);
    assert!(widest >= 0.7, "{first_route:?}");
    assert!(
        (end.p.xy() - target(3.0, 0.0).position_xy).norm() < 0.1,
        "{}",
        end.p
    );
    assert!(c >= 0.0, "clearance {c}");
    assert!(side > 0.5, "went round the bar");
    assert!(reports.iter().all(|r| !r.stalled));
}

#[test]
fn a_block_beside_the_path_is_passed_on_its_free_side() {
    // The course's block, 2 × 2 × 1.5 m, its +y face 0.3 m right of the straight line: robot 1
    // (at y = −0.5) would walk into it.
    let block =
        Obstacle::box_from_corners(Vector3::new(1.2, -2.3, 0.0), Vector3::new(3.2, -0.3, 1.5));
    let mut mpc = team_mpc(settings(true), &[block], target(5.0, 0.0));
    let route = first_route(&mut mpc);
    let (visited, reports) = closed_loop(&mut mpc, start(0.35), &FlatGround(0.0), 220, 0.1);
    all_solved("block", &visited, &reports);
    assert_eq!(reports[0].route, RouteStatus::Path);
    let route_y = route.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
    assert!(
        route.iter().all(|p| p.y >= -1e-9),
        "never to the block's side: {route:?}"
    );
    // Robot 1, 0.5 m to −y, with its 0.1 m sphere and the 0.1 m margin off the face at −0.3:
    // the payload at y ≥ 0.4 (to the cell).
    assert!(route_y >= 0.4 - 0.05, "{route:?}");
    let beside = visited
        .iter()
        .filter(|x| x.p.x > 1.2 && x.p.x < 3.2)
        .map(|x| x.p.y)
        .fold(f64::INFINITY, f64::min);
    let end = visited.last().unwrap();
    let c = clearance(&mpc, &visited);
    eprintln!(
        "block: route's widest y {route_y:.3}, payload y beside the block ≥ {beside:.3}, clearance {c:.4}, end {:?}",
        end.p.as_slice()
    );
    // Robot 1 (0.5 m to −y, radius 0.1) clears the face at −0.3 with the payload at y ≥ 0.3.
    assert!(beside >= 0.3 - 1e-3, "beside the block at y = {beside}");
    assert!(c >= 0.0);
    assert!(
        (end.p.xy() - target(5.0, 0.0).position_xy).norm() < 0.1,
        "{}",
        end.p
    );
}

#[test]
fn a_wall_across_the_whole_corridor_is_unreachable_and_the_team_stops() {
    // Standing on the ground, 1.5 m high, 20 m wide: no way under, over or around.
    let wall =
        Obstacle::box_from_corners(Vector3::new(1.0, -10.0, 0.0), Vector3::new(1.3, 10.0, 1.5));
    let mut mpc = team_mpc(settings(true), &[wall], target(3.0, 0.0));
    // Walking at 0.3 m/s before the wall is known, the wall appears 0.6 m ahead.
    let mut free = team_mpc(settings(true), &[], target(3.0, 0.0));
    let (visited, _) = closed_loop(&mut free, start(0.35), &FlatGround(0.0), 15, 0.1);
    let x_seen = *visited.last().unwrap();
    assert!(x_seen.v.x > 0.2);
    let mut x = x_seen;
    let mut last = None;
    for i in 0..60 {
        let t = 1.5 + i as f64 * 0.1;
        let r = mpc.update(t, &x, &FlatGround(0.0));
        assert_eq!(r.route, RouteStatus::Unreachable, "update {i}");
        assert!(!r.stalled, "unreachable is its own status, not a stall");
        assert!(r.plan_accepted, "update {i}: {r:?}");
        // The reference holds the pose where the update found the team.
        for node in mpc.reference() {
            assert!((node.p.xy() - x.p.xy()).norm() < 1e-12);
        }
        x = mpc.trajectory().sample(t + 0.1).unwrap();
        last = Some(x);
    }
    let end = last.unwrap();
    eprintln!(
        "wall: seen at x = {:.3} moving {:.2} m/s, stopped at x = {:.3}, speed {:.1e}",
        x_seen.p.x,
        x_seen.v.x,
        end.p.x,
        end.v.norm()
    );
    assert!(end.v.norm() < 1e-2, "stopped: {}", end.v);
    assert!(end.p.x < 1.0 - 0.1, "in front of the wall: {}", end.p);
    assert!(mpc.route().is_empty());
    // Searched once: nothing changed that could open a way (a failing search explores the
    // whole grid).
    assert_eq!(mpc.route_searches(), 1);
    // The wall is taken away: searched again, the way is free.
    mpc.set_obstacles(&[]).unwrap();
    let r = mpc.update(7.5, &end, &FlatGround(0.0));
    assert_eq!(r.route, RouteStatus::Direct);
    assert!(mpc.reference()[10].p.x > end.p.x + 0.2, "walking again");
}

#[test]
fn a_low_wall_the_team_passes_under_at_its_nominal_height_does_not_block() {
    // Bottom 0.55 m above the ground, across the whole corridor; the team at the default 0.30 m
    // (bodies' tops at 0.40 m) walks under it unchanged.
    let wall =
        Obstacle::box_from_corners(Vector3::new(1.0, -10.0, 0.55), Vector3::new(1.3, 10.0, 1.5));
    let s = GlobalMpcSettings {
        sqp_iterations: 2,
        ..Default::default()
    };
    let mut mpc = team_mpc(s, &[wall], target(2.5, 0.0));
    let (visited, reports) = closed_loop(&mut mpc, start(0.30), &FlatGround(0.0), 110, 0.1);
    all_solved("low wall", &visited, &reports);
    assert!(reports.iter().all(|r| r.route == RouteStatus::Direct));
    let end = visited.last().unwrap();
    assert!(
        (end.p.xy() - target(2.5, 0.0).position_xy).norm() < 0.1,
        "{}",
        end.p
    );
    // So does a hanging box the team can pass under only crouched (robot_height_min 0.15 m,
    // robot spheres 0.05 m: bottom 0.22 m).
    let mut s = settings_at(0.30);
    s.robot_height_min_m = 0.15;
    s.payload_spheres[0].radius_m = 0.03;
    s.robot_spheres = vec![global_mpc::BodySphere {
        offset_m: Vector3::zeros(),
        radius_m: 0.05,
    }];
    let hanging = Obstacle::box_from_corners(
        Vector3::new(1.0, -10.0, 0.22),
        Vector3::new(1.4, 10.0, 0.60),
    );
    let mut mpc = team_mpc(s.clone(), &[hanging], target(3.0, 0.0));
    let r = mpc.update(0.0, &start(0.30), &FlatGround(0.0));
    assert_eq!(r.route, RouteStatus::Direct);
    // 3 cm lower it blocks: no allowed height passes under it.
    let lower = Obstacle::box_from_corners(
        Vector3::new(1.0, -10.0, 0.19),
        Vector3::new(1.4, 10.0, 0.60),
    );
    let mut mpc = team_mpc(s, &[lower], target(3.0, 0.0));
    let r = mpc.update(0.0, &start(0.30), &FlatGround(0.0));
    assert_eq!(r.route, RouteStatus::Unreachable);
}

#[test]
fn the_route_is_replanned_when_obstacles_change_and_when_the_team_leaves_it() {
    let mut mpc = team_mpc(settings(true), &[], target(3.0, 0.0));
    let r = mpc.update(0.0, &start(0.35), &FlatGround(0.0));
    assert_eq!(r.route, RouteStatus::Direct);
    assert!(mpc.route().is_empty(), "no obstacles, no planning");
    mpc.set_obstacles(&[standing_bar()]).unwrap();
    let r = mpc.update(0.1, &start(0.35), &FlatGround(0.0));
    assert_eq!(r.route, RouteStatus::Path);
    assert_eq!(mpc.route()[0], start(0.35).p.xy());
    // Pushed 0.5 m to the side (more than replan_deviation_m): planned again from there.
    let mut pushed = start(0.35);
    pushed.p.y = 0.5;
    mpc.update(0.2, &pushed, &FlatGround(0.0));
    assert_eq!(mpc.route()[0], pushed.p.xy());
    // The reference starts along the route, not at the target's straight line.
    let r = mpc.reference();
    assert!(r[10].p.y.abs() > 0.4, "follows the route: {}", r[10].p);
}
