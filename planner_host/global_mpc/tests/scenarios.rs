//! Scenario tests of the global MPC: the paper's obstacle situations, checked on the nonlinear
//! constraints of the converged or closed-loop plan.

mod common;

use common::{
    assert_all_solved, closed_loop, print_violations, settings_at, sphere_beside_the_path, start,
    target, team, team_mpc,
};
use global_mpc::{
    BarrierForm, ConstraintId, FlatGround, GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle,
    PayloadInertia, PayloadState,
};
use nalgebra::{UnitQuaternion, Vector3};

#[test]
fn no_obstacles_tracks_the_reference() {
    let settings = GlobalMpcSettings {
        sqp_iterations: 3,
        ..Default::default()
    };
    let mut mpc = team_mpc(settings, &[], target(1.0, 0.0));
    let (visited, reports) = closed_loop(&mut mpc, start(0.30), &FlatGround(0.0), 60, 0.1);
    for r in &reports {
        assert_eq!(r.status, MpcStatus::Solved, "{}", print_violations(r));
    }
    let end = visited.last().unwrap();
    assert!(
        (end.p - Vector3::new(1.0, 0.0, 0.30)).norm() < 0.05,
        "ended at {}",
        end.p
    );
    // Speed stays near the reference's limit.
    for w in visited.windows(2) {
        assert!((w[1].p - w[0].p).norm() / 0.1 < 0.40, "too fast");
    }
}

/// Payload z and both robots' base z at a state.
fn heights(mpc: &GlobalMpc, x: &PayloadState) -> [f64; 3] {
    let g = mpc.geometry();
    [
        x.p.z,
        g.robot_position(&x.p, &x.q, 0).z,
        g.robot_position(&x.p, &x.q, 1).z,
    ]
}

fn sphere_scene() -> (GlobalMpcSettings, Obstacle) {
    (settings_at(0.35), sphere_beside_the_path())
}

#[test]
fn sphere_in_the_way_converged_plan_goes_around_with_every_constraint_satisfied() {
    let (mut settings, sphere) = sphere_scene();
    settings.sqp_iterations = 40;
    settings.step_tolerance = 1e-7;
    let mut mpc = team_mpc(settings, &[sphere], target(3.0, 0.0));
    let report = mpc.update(0.0, &start(0.35), &FlatGround(0.0));
    assert_eq!(
        report.status,
        MpcStatus::Solved,
        "{}",
        print_violations(&report)
    );
    assert!(report.violations.is_empty());
    // Checked again here on the nonlinear barriers at every node, every sphere.
    let min_barrier = mpc.min_barrier();
    assert!(min_barrier >= -1e-3, "closest approach {min_barrier}");
    assert!(mpc.check_current_plan(&FlatGround(0.0)).is_empty());
    let plan = mpc.trajectory();
    let last = plan.states.last().unwrap();
    assert!(
        last.p.x > 1.2,
        "the plan gets past the sphere, ends at {}",
        last.p
    );
    let deviation = plan.states.iter().map(|s| s.p.y.abs()).fold(0.0, f64::max);
    let yaw = plan.states.iter().map(|s| s.q.angle()).fold(0.0, f64::max);
    assert!(
        deviation > 0.3 || yaw > 0.3,
        "went around: max |y| {deviation}, max rotation {yaw}"
    );
}

#[test]
fn sphere_in_the_way_closed_loop_stays_safe_at_every_update() {
    for barrier in [BarrierForm::Hard, BarrierForm::DiscreteCbf { gamma: 0.3 }] {
        let (mut settings, sphere) = sphere_scene();
        settings.sqp_iterations = 2;
        settings.barrier = barrier;
        let mut mpc = team_mpc(settings, &[sphere], target(2.0, 0.0));
        let (visited, reports) = closed_loop(&mut mpc, start(0.35), &FlatGround(0.0), 110, 0.1);
        assert_all_solved(&format!("{barrier:?}"), &visited, &reports);
        let end = visited.last().unwrap();
        assert!(end.p.x > 1.8, "{barrier:?}: reached x = {}", end.p.x);
    }
}

#[test]
fn low_wall_team_crawls_under_and_returns_to_nominal() {
    let mut settings = settings_at(0.50);
    settings.robot_height_min_m = 0.25;
    settings.sqp_iterations = 2;
    // A wall across the whole path with 0.55 m of clearance below it.
    let wall =
        Obstacle::box_from_corners(Vector3::new(1.0, -3.0, 0.55), Vector3::new(1.3, 3.0, 1.5));
    let mut mpc = team_mpc(settings, &[wall], target(3.2, 0.0));
    let (visited, reports) = closed_loop(&mut mpc, start(0.50), &FlatGround(0.0), 120, 0.1);
    assert_all_solved("", &visited, &reports);
    let clear = 0.55 - 0.10; // wall bottom minus the clearance radii (payload and robots)
    let mut under = 0;
    for x in &visited {
        if x.p.x > 1.0 && x.p.x < 1.3 {
            under += 1;
            for h in heights(&mpc, x) {
                assert!(
                    h <= clear + 1e-3,
                    "at x = {:.2} a height is {h:.3} > {clear}",
                    x.p.x
                );
            }
        }
    }
    assert!(under >= 3, "the run passes the wall");
    let end = visited.last().unwrap();
    assert!(end.p.x > 3.0, "passed the wall, at {}", end.p);
    for h in heights(&mpc, end) {
        assert!((h - 0.50).abs() < 0.02, "back to nominal: {h}");
    }
}

#[test]
fn hanging_box_lowers_the_team_under_it_and_recovers() {
    // The paper's hardware run: a box hanging 0.22 m above the ground, robots at 0.30 m. Geometry
    // decided here: the rod's ends sit at the robots' base height (c_i = 0), the box spans the
    // whole path so the robots pass under it too; a robot's trunk reaches 0.05 m above its base
    // (A1/Go1 trunk half height) and the rod 0.03 m around its middle. So under the box both
    // robots' bases must be at most 0.17 m high and the payload at most 0.19 m; the robots can
    // crouch to 0.15 m.
    let mut settings = settings_at(0.30);
    settings.robot_height_min_m = 0.15;
    settings.robot_height_max_m = 0.40;
    settings.payload_spheres[0].radius_m = 0.03;
    settings.robot_spheres = vec![global_mpc::BodySphere {
        offset_m: Vector3::zeros(),
        radius_m: 0.05,
    }];
    settings.sqp_iterations = 2;
    let hanging =
        Obstacle::box_from_corners(Vector3::new(1.0, -2.0, 0.22), Vector3::new(1.4, 2.0, 0.60));
    let mut mpc = team_mpc(settings, &[hanging], target(3.2, 0.0));
    let (visited, reports) = closed_loop(&mut mpc, start(0.30), &FlatGround(0.0), 120, 0.1);
    assert_all_solved("", &visited, &reports);
    let mut lowest: f64 = 1.0;
    for x in &visited {
        let [hp, h0, h1] = heights(&mpc, x);
        lowest = lowest.min(h0.max(h1));
        if x.p.x > 1.0 && x.p.x < 1.4 {
            assert!(
                h0 <= 0.17 + 1e-3 && h1 <= 0.17 + 1e-3,
                "robots at {h0:.3}/{h1:.3} under the box"
            );
            assert!(hp <= 0.19 + 1e-3);
        }
    }
    assert!(
        lowest <= 0.171,
        "the team dropped under the box: lowest {lowest}"
    );
    let end = visited.last().unwrap();
    assert!(end.p.x > 3.0);
    for h in heights(&mpc, end) {
        assert!((h - 0.30).abs() < 0.02, "back to the nominal 0.30 m: {h}");
    }
}

#[test]
fn start_inside_an_obstacle_gives_a_clear_status() {
    let (inertia, geometry) = team();
    let sphere = Obstacle::Sphere {
        center: Vector3::new(0.05, 0.0, 0.35),
        radius_m: 0.2,
    };
    let mut mpc =
        GlobalMpc::new(GlobalMpcSettings::default(), inertia, geometry, &[sphere]).unwrap();
    mpc.set_target(target(2.0, 0.0));
    let report = mpc.update(0.0, &start(0.35), &FlatGround(0.0));
    assert_eq!(report.status, MpcStatus::InfeasibleStart);
    assert!(!report.violations.is_empty());
    for v in &report.violations {
        assert_eq!(v.node, 0);
        assert!(v.value < 0.0);
        assert!(matches!(
            v.constraint,
            ConstraintId::Obstacle { obstacle: 0, .. }
        ));
    }
    assert!(mpc.trajectory().states.iter().all(PayloadState::is_finite));

    // The discrete-time barrier lets the plan climb out: the barrier may start negative and
    // must not decrease faster than (1 − γ) per node.
    let settings = GlobalMpcSettings {
        // Climbing out needs h to grow by γ|h| per node: small γ asks what the input bounds allow.
        barrier: BarrierForm::DiscreteCbf { gamma: 0.05 },
        sqp_iterations: 10,
        ..Default::default()
    };
    let mut mpc = team_mpc(settings, &[sphere], target(2.0, 0.0));
    let report = mpc.update(0.0, &start(0.35), &FlatGround(0.0));
    assert_eq!(report.status, MpcStatus::InfeasibleStart);
    assert!(mpc.trajectory().states.iter().all(PayloadState::is_finite));
    let last = *mpc.trajectory().states.last().unwrap();
    let (d_end, _) = sphere.signed_distance(&last.p);
    assert!(
        d_end - 0.10 > 0.0,
        "climbed out by the end of the horizon: {d_end}"
    );

    // Non-finite input is refused without touching the plan.
    let mut bad = start(0.35);
    bad.p.x = f64::NAN;
    assert!(matches!(
        mpc.update(0.1, &bad, &FlatGround(0.0)).status,
        MpcStatus::InvalidInput(_)
    ));
    // So is a non-finite target: no NaN reference is built, the plan stays finite.
    let plan_before = mpc.trajectory().clone();
    mpc.set_target(target(2.0, f64::NAN));
    assert!(matches!(
        mpc.update(0.1, &start(0.35), &FlatGround(0.0)).status,
        MpcStatus::InvalidInput(_)
    ));
    assert!(mpc.reference().iter().all(PayloadState::is_finite));
    assert_eq!(mpc.trajectory(), &plan_before);
}

#[test]
fn violations_of_a_plan_are_listed_not_hidden() {
    let settings = GlobalMpcSettings {
        sqp_iterations: 5,
        ..Default::default()
    };
    let mut mpc = team_mpc(settings, &[], target(2.0, 0.0));
    assert_eq!(
        mpc.update(0.0, &start(0.30), &FlatGround(0.0)).status,
        MpcStatus::Solved
    );
    // An obstacle appears on the planned path: the old plan now collides, and the check says
    // where, with what, by how much.
    let block =
        Obstacle::box_from_corners(Vector3::new(0.6, -2.0, 0.0), Vector3::new(0.8, 2.0, 1.5));
    mpc.set_obstacles(&[block]).unwrap();
    let found = mpc.check_current_plan(&FlatGround(0.0));
    assert!(!found.is_empty());
    assert!(found.iter().any(|v| matches!(
        v.constraint,
        ConstraintId::Obstacle {
            body: global_mpc::Body::Payload,
            ..
        }
    )));
    assert!(found.iter().any(|v| matches!(
        v.constraint,
        ConstraintId::Obstacle {
            body: global_mpc::Body::Robot(1),
            ..
        }
    )));
    assert!(found.iter().all(|v| v.value < 0.0 && v.node >= 1));
    // The same plan over ground 1 m lower puts both robots above h_max, over ground 0.5 m higher
    // below h_min: each robot's height bound is reported at every node.
    let n = mpc.settings().horizon_nodes;
    for (ground, want_max) in [(-1.0, true), (0.5, false)] {
        let found = mpc.check_current_plan(&FlatGround(ground));
        for robot in 0..2 {
            let hits = found
                .iter()
                .filter(|v| match v.constraint {
                    ConstraintId::RobotHeightMax { robot: r } => want_max && r == robot,
                    ConstraintId::RobotHeightMin { robot: r } => !want_max && r == robot,
                    _ => false,
                })
                .count();
            assert_eq!(hits, n, "ground {ground}: robot {robot}");
        }
    }
}

/// The QP's robot-height rows are the linearization of the rod geometry `p_z(p_b, q_b ⊗ Exp(δθ))`:
/// checked against central differences at a rolled, pitched and yawed rod (a level rod leaves the
/// rotation part zero, so the scenarios above cannot catch a wrong sign there).
#[test]
fn robot_height_rows_match_finite_differences_of_the_rod_geometry() {
    let (inertia, geometry) = team();
    let settings = GlobalMpcSettings {
        sqp_iterations: 1,
        ..Default::default()
    };
    let mut mpc = GlobalMpc::new(settings, inertia, geometry, &[]).unwrap();
    let q0 = UnitQuaternion::from_euler_angles(0.3, -0.1, 0.4);
    let x0 = PayloadState::at_rest(Vector3::new(0.2, -0.1, 0.35), q0);
    mpc.update(0.0, &x0, &FlatGround(0.0));
    // Without a previous plan every node is linearized at the resting start; no obstacles, so
    // the two height rows are the first rows of C.
    let stage = &mpc.last_qp().stages[1];
    let (h_min, h_max) = (
        mpc.settings().robot_height_min_m,
        mpc.settings().robot_height_max_m,
    );
    let h = 1e-6;
    for robot in 0..2 {
        let row = stage.C.row(robot);
        assert_eq!((row[0], row[1], row[2]), (0.0, 0.0, 1.0), "robot {robot}");
        for c in 0..3 {
            let mut d = Vector3::zeros();
            d[c] = h;
            let z = |d: Vector3<f64>| {
                geometry
                    .robot_position(&x0.p, &(q0 * UnitQuaternion::from_scaled_axis(d)), robot)
                    .z
            };
            let fd = (z(d) - z(-d)) / (2.0 * h);
            assert!(
                (row[3 + c] - fd).abs() < 1e-7,
                "robot {robot}, dz/dtheta_{c}: {} vs finite difference {fd}",
                row[3 + c]
            );
        }
        let z0 = geometry.robot_position(&x0.p, &q0, robot).z;
        assert!((stage.lg[robot] - (h_min - z0)).abs() < 1e-12);
        assert!((stage.ug[robot] - (h_max - z0)).abs() < 1e-12);
    }
}

#[test]
fn bad_settings_are_refused_at_construction() {
    let (inertia, geometry) = team();
    let bad = GlobalMpcSettings {
        dt_s: f64::NAN,
        ..Default::default()
    };
    assert!(GlobalMpc::new(bad, inertia, geometry, &[]).is_err());
    let bad = GlobalMpcSettings {
        barrier: BarrierForm::DiscreteCbf { gamma: 1.5 },
        ..Default::default()
    };
    assert!(GlobalMpc::new(bad, inertia, geometry, &[]).is_err());
    let bad_obstacle = Obstacle::Sphere {
        center: Vector3::zeros(),
        radius_m: -1.0,
    };
    assert_eq!(
        GlobalMpc::new(
            GlobalMpcSettings::default(),
            inertia,
            geometry,
            &[bad_obstacle]
        )
        .err(),
        Some(global_mpc::GlobalMpcError::InvalidObstacle(0))
    );
    let no_mass = PayloadInertia {
        mass_kg: 0.0,
        ..inertia
    };
    assert!(GlobalMpc::new(GlobalMpcSettings::default(), no_mass, geometry, &[]).is_err());
}

#[test]
fn block_over_half_the_path_is_passed_beside_it() {
    // The course's 2 × 2 × 1.5 m block, standing on the ground across the left half of the
    // path: too tall to pass over (h_max), no room under; the team moves right and back.
    let mut settings = settings_at(0.35);
    settings.sqp_iterations = 2;
    let block =
        Obstacle::box_from_corners(Vector3::new(1.2, -0.2, 0.0), Vector3::new(3.2, 1.8, 1.5));
    let mut mpc = team_mpc(settings, &[block], target(5.0, 0.0));
    let (visited, reports) = closed_loop(&mut mpc, start(0.35), &FlatGround(0.0), 200, 0.1);
    assert_all_solved("", &visited, &reports);
    // Every visited state clears the block with every collision sphere (nonlinear check), and
    // the robots pass it on its right (y below its side) or turned, never through it.
    let mut beside = 0;
    for x in &visited {
        for (i, sphere) in mpc.collision_spheres().iter().enumerate() {
            let c = mpc.sphere_center(i, x);
            let h = block.signed_distance(&c).0 - sphere.radius_m;
            assert!(h >= -1e-3, "sphere {i} at {c} penetrates the block by {h}");
        }
        if x.p.x > 1.2 && x.p.x < 3.2 {
            beside += 1;
            assert!(
                x.p.y < -0.2,
                "the payload passes right of the block: y = {}",
                x.p.y
            );
        }
    }
    assert!(beside >= 5, "the run passes the block");
    let end = visited.last().unwrap();
    assert!(
        (end.p - Vector3::new(5.0, 0.0, 0.35)).norm() < 0.1,
        "reached the target: {}",
        end.p
    );
}

#[test]
fn horizontal_bar_lowers_the_payload_through_its_signed_distance() {
    // A bar across the path at 0.45 m (axis), 0.03 m thick, with the payload carried at 0.35 m
    // and 0.10 m clearance radii: the team must duck to 0.32 m under it. Round, so no face choice:
    // the bar's own signed-distance gradient tilts down once the team is below its axis.
    let mut settings = settings_at(0.35);
    settings.sqp_iterations = 2;
    let bar = Obstacle::Bar {
        a: Vector3::new(1.0, -3.0, 0.45),
        b: Vector3::new(1.0, 3.0, 0.45),
        radius_m: 0.03,
    };
    let mut mpc = team_mpc(settings, &[bar], target(2.5, 0.0));
    let (visited, reports) = closed_loop(&mut mpc, start(0.35), &FlatGround(0.0), 110, 0.1);
    assert_all_solved("", &visited, &reports);
    let lowest = visited.iter().map(|x| x.p.z).fold(f64::INFINITY, f64::min);
    assert!(
        lowest <= 0.32 + 1e-3,
        "ducked under the bar: lowest payload {lowest}"
    );
    let end = visited.last().unwrap();
    assert!(
        end.p.x > 2.3 && (end.p.z - 0.35).abs() < 0.02,
        "through and back up: {}",
        end.p
    );
}
