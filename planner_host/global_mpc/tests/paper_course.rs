//! The paper's obstacle course (tools/course/scenarios/a_paper_obstacle_course.toml) with a
//! perfect tracker: a large block beside the path, a low wall to pass under and a bar standing
//! on the path, from x = 0 to the goal at x = 13.8 m. The walking surfaces are at z = 0 and the
//! stepping-stone gaps are filled for the planner (as `HeightMap::from_boxes(.., Some(ground))`
//! gives the global MPC), so the terrain is flat here.

mod common;

use common::{print_violations, settings_at, start, target, team_mpc};
use global_mpc::{BodySphere, FlatGround, MpcStatus, Obstacle, RouteStatus};
use nalgebra::Vector3;

fn course() -> [Obstacle; 3] {
    [
        Obstacle::box_from_corners(Vector3::new(4.0, -2.3, 0.0), Vector3::new(6.0, -0.3, 1.5)),
        Obstacle::box_from_corners(Vector3::new(7.0, -2.5, 0.55), Vector3::new(7.3, 2.5, 1.5)),
        Obstacle::Bar {
            a: Vector3::new(12.0, 0.0, 0.0),
            b: Vector3::new(12.0, 0.0, 1.0),
            radius_m: 0.05,
        },
    ]
}

#[test]
fn the_paper_course_is_driven_through_with_every_update_solved() {
    let goal = target(13.8, 0.0);
    // The default robot spheres, and the Aliengo's 0.60 × 0.30 × 0.15 m trunk as two spheres
    // of 0.225 m (which must duck under the wall: their tops are at 0.575 m at 0.35 m).
    for (label, robot_spheres) in [
        ("default spheres", None),
        (
            "Aliengo trunk",
            Some(BodySphere::covering_box(0.60, 0.30, 0.15, 0.0)),
        ),
    ] {
        let mut settings = settings_at(0.35);
        if let Some(spheres) = robot_spheres {
            settings.robot_spheres = spheres;
        }
        let obstacles = course();
        let mut mpc = team_mpc(settings, &obstacles, goal);
        let mut x = start(0.35);
        let dt = 0.1;
        let mut clearance = f64::INFINITY;
        let mut lowest = f64::INFINITY;
        let mut updates = 0;
        for i in 0..700 {
            let t = i as f64 * dt;
            let r = mpc.update(t, &x, &FlatGround(0.0));
            updates += 1;
            assert!(
                r.status == MpcStatus::Solved && r.plan_accepted && !r.stalled,
                "{label} update {i} at {:?}: {}",
                x.p.as_slice(),
                print_violations(&r)
            );
            assert_ne!(r.route, RouteStatus::Unreachable, "{label} update {i}");
            x = mpc.trajectory().sample(t + dt).unwrap();
            lowest = lowest.min(x.p.z);
            for b in 0..mpc.collision_spheres().len() {
                for o in &obstacles {
                    clearance = clearance.min(mpc.barrier_value(b, o, &x));
                }
            }
            if (x.p.xy() - goal.position_xy).norm() < 0.02 && x.v.norm() < 0.01 {
                break;
            }
        }
        eprintln!(
            "{label}: at the goal after {updates} updates ({:?}), least clearance {clearance:.4} m, \
             lowest payload {lowest:.3} m",
            x.p.as_slice()
        );
        assert!(
            (x.p.xy() - goal.position_xy).norm() < 0.02,
            "{label}: {}",
            x.p
        );
        assert!(clearance >= 0.0, "{label}: clearance {clearance}");
    }
}
