//! World behaviour: the robot model MuJoCo simulates equals the firmware's, a dropped robot
//! settles, a joint-PD stand holds, the rod's loop stays closed, sensors tell the truth.
// Joint/leg/robot indices address several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use hal::{ErrorKind, Hal, MotorCommand, RobotCommand, RobotState};
use mujoco_rs::wrappers::mj_model::MjtObjBase;
use nalgebra::Vector3;
use sim::{ForceSpec, Obstacle, RobotKind, Scenario, TeamSpec, World};

fn pd_hold(q: &[f64; 12], kp: f32, kd: f32) -> RobotCommand {
    let mut c = RobotCommand::default();
    for j in 0..12 {
        c.motors[j] = MotorCommand::servo(q[j] as f32, 0.0, 0.0, kp, kd);
    }
    c
}

fn tilt_rad(quat_xyzw: [f64; 4]) -> f64 {
    // Angle between the base z axis and world z: cos = 1 − 2(x² + y²).
    let [x, y, _, _] = quat_xyzw;
    (1.0 - 2.0 * (x * x + y * y)).clamp(-1.0, 1.0).acos()
}

#[test]
fn simulated_joint_armature_is_the_firmware_models() {
    // One definition of the rotors' reflected inertia: MuJoCo's joint armature is quad_model's.
    for kind in [RobotKind::A1, RobotKind::Go1, RobotKind::Aliengo] {
        let world = World::new(Scenario::single(kind, 0.3)).unwrap();
        let model = kind.model();
        let m = world.mj_data().model();
        for j in 0..12 {
            let name = sim::mjcf::joint_name(0, j);
            let joint = m.name_to_id(MjtObjBase::mjOBJ_JOINT, &name).unwrap();
            let mj = m.dof_armature()[m.jnt_dofadr()[joint] as usize];
            let ours = model.armature()[j];
            assert!(
                ours > 1e-3,
                "{kind:?} {name}: the model has its rotors' armature"
            );
            assert_eq!(mj, ours, "{kind:?} {name}: MuJoCo armature");
        }
    }
}

#[test]
fn simulated_mass_properties_equal_the_firmware_model() {
    for kind in [RobotKind::A1, RobotKind::Go1, RobotKind::Aliengo] {
        let world = World::new(Scenario::single(kind, 0.3)).unwrap();
        let model = kind.model();
        let m = world.mj_data().model();
        let trunk = m.name_to_id(MjtObjBase::mjOBJ_BODY, "r0_trunk").unwrap();
        // Bodies from the trunk on belong to the robot (no rod in a single-robot world).
        let mj_mass: f64 = m.body_mass()[trunk..].iter().sum();
        assert!(
            (mj_mass - model.total_mass()).abs() < 1e-9,
            "{kind:?}: {mj_mass} vs {}",
            model.total_mass()
        );
        // Per moving body: same mass and same principal moments (MuJoCo diagonalises).
        let names = [
            "trunk", "FR_hip", "FR_thigh", "FR_calf", "FL_hip", "FL_thigh", "FL_calf", "RR_hip",
            "RR_thigh", "RR_calf", "RL_hip", "RL_thigh", "RL_calf",
        ];
        for (b, name) in names.iter().enumerate() {
            let id = m
                .name_to_id(MjtObjBase::mjOBJ_BODY, &format!("r0_{name}"))
                .unwrap();
            let ours = model.body(b);
            assert!(
                (m.body_mass()[id] - ours.mass).abs() < 1e-9,
                "{kind:?} {name} mass"
            );
            let mut eig: Vec<f64> = ours
                .inertia
                .symmetric_eigenvalues()
                .iter()
                .copied()
                .collect();
            eig.sort_by(f64::total_cmp);
            let mut mj: Vec<f64> = m.body_inertia()[id].to_vec();
            mj.sort_by(f64::total_cmp);
            for k in 0..3 {
                assert!(
                    (eig[k] - mj[k]).abs() < 1e-9 + 1e-6 * eig[k].abs(),
                    "{kind:?} {name} inertia {eig:?} vs {mj:?}"
                );
            }
            let c = m.body_ipos()[id];
            assert!(
                (nalgebra::Vector3::from(c) - ours.com).norm() < 1e-9,
                "{kind:?} {name} com"
            );
        }
    }
}

#[test]
fn a_dropped_robot_with_motors_off_settles_on_the_ground() {
    let mut scn = Scenario::single(RobotKind::Go1, 0.3);
    scn.robots[0].base_position[2] = 0.6;
    let mut world = World::new(scn).unwrap();
    world
        .robot(0)
        .write_command(&RobotCommand::damping(1.0))
        .unwrap();
    for _ in 0..2400 {
        world.step();
    }
    let (_, v) = world.robot_q_v(0);
    let (p, _) = world.base_pose(0);
    assert!(v.norm() < 0.05, "still moving: |v| = {}", v.norm());
    // Collapsed onto its belly or legs: low, but above ground (no tunnelling).
    assert!(p[2] > 0.02 && p[2] < 0.25, "base height {}", p[2]);
    assert!(
        world.touchdowns().len() >= 4,
        "touchdowns {:?}",
        world.touchdowns()
    );
}

#[test]
fn a_joint_pd_stand_holds_its_height() {
    for kind in [RobotKind::A1, RobotKind::Go1, RobotKind::Aliengo] {
        let h = 0.3;
        let scn = Scenario::single(kind, h);
        let q0 = scn.robots[0].joint_positions;
        let h0 = scn.robots[0].base_position[2];
        let mut world = World::new(scn).unwrap();
        let cmd = pd_hold(&q0, 200.0, 4.0);
        for _ in 0..2400 {
            world.robot(0).write_command(&cmd).unwrap();
            world.step();
        }
        let (p, quat) = world.base_pose(0);
        // A PD stand sags under gravity by τ/Kp; 3 cm is a generous bound for Kp = 200.
        assert!(
            (p[2] - h0).abs() < 0.03,
            "{kind:?}: height {} vs {h0}",
            p[2]
        );
        assert!(tilt_rad(quat) < 0.05, "{kind:?}: tilt {}", tilt_rad(quat));
        assert!(
            world.foot_contacts(0).iter().all(|&c| c),
            "{kind:?}: feet {:?}",
            world.foot_contacts(0)
        );
        assert_eq!(world.non_foot_contacts(), 0);
        // Feet carry the robot's weight.
        let w = kind.model().total_mass() * 9.81;
        let sum: f64 = world.foot_forces(0).iter().sum();
        assert!(
            (sum - w).abs() < 0.03 * w,
            "{kind:?}: foot forces {sum} vs weight {w}"
        );
    }
}

#[test]
fn the_closed_chain_keeps_the_rod_length_while_the_robots_move() {
    let team = TeamSpec::paper(ForceSpec::paper(0.25));
    let mut scn = Scenario::team([RobotKind::Go1, RobotKind::A1], 0.3, team);
    scn.seed = 7;
    let q0 = [scn.robots[0].joint_positions, scn.robots[1].joint_positions];
    let mut world = World::new(scn).unwrap();
    let mut max_err: f64 = 0.0;
    let mut min_dz: f64 = 0.0;
    let mut max_dz: f64 = 0.0;
    for k in 0..2400 {
        let t = k as f64 / 800.0;
        for i in 0..2 {
            // Squat the robots out of phase so the rod rolls and the anchors move.
            let s = 0.25 * (2.0 * std::f64::consts::PI * (0.7 + 0.3 * i as f64) * t).sin();
            let mut q = q0[i];
            for leg in 0..4 {
                q[3 * leg + 1] += s;
                q[3 * leg + 2] -= 2.0 * s;
            }
            world
                .robot(i)
                .write_command(&pd_hold(&q, 120.0, 3.0))
                .unwrap();
        }
        world.step();
        if k > 80 {
            max_err = max_err.max(world.rod_length_error_m().unwrap());
        }
        let (a, b) = world.rod_anchors().unwrap();
        min_dz = min_dz.min(a[2] - b[2]);
        max_dz = max_dz.max(a[2] - b[2]);
    }
    // The anchors really moved relative to each other (the rod rolled both ways)...
    assert!(
        max_dz - min_dz > 0.05,
        "anchor height difference range {min_dz}..{max_dz}"
    );
    // ...while the distance between them stayed the rod length (MuJoCo's weld is soft).
    assert!(max_err < 2e-3, "rod length error {max_err} m");
    let (p, _) = world.payload_pose().unwrap();
    assert!(p[2] > 0.2, "payload dropped: {p:?}");
}

#[test]
fn sensors_match_ground_truth_without_noise() {
    let mut world = World::new(Scenario::single(RobotKind::A1, 0.3)).unwrap();
    let q0 = world.scenario().robots[0].joint_positions;
    let mut state = RobotState::default();
    for _ in 0..400 {
        // Make the robot move so velocities are not zero.
        let mut q = q0;
        q[1] += 0.2;
        world
            .robot(0)
            .write_command(&pd_hold(&q, 60.0, 1.0))
            .unwrap();
        world.step();
    }
    world.robot(0).read_state(&mut state).unwrap();
    let (q, v) = world.robot_q_v(0);
    assert_eq!(state.tick, world.tick());
    for j in 0..12 {
        assert_eq!(state.motors[j].q, q[7 + j] as f32);
        assert_eq!(state.motors[j].dq, v[6 + j] as f32);
    }
    // The IMU reports the model's order, (x, y, z, w) = q[3..7], with no reordering.
    for k in 0..4 {
        assert_eq!(state.imu.quaternion_xyzw[k], q[3 + k] as f32);
    }
    for k in 0..3 {
        assert_eq!(state.imu.gyroscope[k], v[3 + k] as f32);
    }
    assert!(v.fixed_rows::<12>(6).norm() > 1e-3, "nothing moved");
    // A second read without a step is stale (HAL invariant 1).
    assert_eq!(world.robot(0).read_state(&mut state), Err(ErrorKind::Stale));
    // At rest the accelerometer reads +g along the (level) body z axis.
    let cmd = pd_hold(&q0, 80.0, 2.0);
    for _ in 0..1600 {
        world.robot(0).write_command(&cmd).unwrap();
        world.step();
    }
    world.robot(0).read_state(&mut state).unwrap();
    let a = state.imu.accelerometer;
    let (q, _) = world.robot_q_v(0);
    let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q[6], q[3], q[4], q[5],
    ));
    let g_body = rot.inverse() * nalgebra::Vector3::new(0.0, 0.0, 9.81);
    for k in 0..3 {
        assert!(
            (a[k] as f64 - g_body[k]).abs() < 0.02,
            "accelerometer {a:?} vs R^T g {g_body:?}"
        );
    }
    let sum: f32 = state.foot_force.iter().sum();
    let w = RobotKind::A1.model().total_mass() * 9.81;
    assert!((sum as f64 - w).abs() < 0.03 * w, "foot force {sum} vs {w}");
}

#[test]
fn noise_and_latency_are_applied_as_configured() {
    let mut scn = Scenario::single(RobotKind::Go1, 0.3);
    scn.sensors.q_std = 0.01;
    scn.sensors.latency_ticks = 3;
    let q0 = scn.robots[0].joint_positions;
    let mut world = World::new(scn).unwrap();
    let mut state = RobotState::default();
    let mut sq = 0.0;
    let mut n = 0.0;
    for k in 0..200u64 {
        world
            .robot(0)
            .write_command(&pd_hold(&q0, 80.0, 2.0))
            .unwrap();
        world.step();
        let r = world.robot(0).read_state(&mut state);
        if k < 3 {
            // Until the pipeline fills, only the first sample (tick 0) exists; later reads are stale.
            assert!(r.is_ok() == (k == 0), "tick {k}: {r:?}");
            continue;
        }
        r.unwrap();
        assert_eq!(state.tick, k + 1 - 3);
        let (q, _) = world.robot_q_v(0);
        if k > 50 {
            for j in 0..12 {
                // Robot at rest: true angle barely changes over 3 ticks, the difference is noise.
                let e = state.motors[j].q as f64 - q[7 + j];
                sq += e * e;
                n += 1.0;
            }
        }
    }
    let std = (sq / n).sqrt();
    assert!((std - 0.01).abs() < 0.0015, "measured noise std {std}");
}

#[test]
fn a_nan_command_is_refused_and_changes_nothing() {
    let mut world = World::new(Scenario::single(RobotKind::Go1, 0.3)).unwrap();
    let mut c = RobotCommand::damping(1.0);
    world.robot(0).write_command(&c).unwrap();
    c.motors[4].tau = f32::NAN;
    assert_eq!(world.robot(0).write_command(&c), Err(ErrorKind::OutOfRange));
    c.motors[4].tau = 0.0;
    c.motors[4].kp = -1.0;
    assert_eq!(world.robot(0).write_command(&c), Err(ErrorKind::OutOfRange));
}

#[test]
fn obstacle_clearance_and_touchdowns_are_measured() {
    let mut scn = Scenario::single(RobotKind::Go1, 0.3);
    let h0 = scn.robots[0].base_position[2];
    // A sphere 0.5 m above the base origin: the nearest robot geometry is the trunk's top face.
    scn.obstacles.push(Obstacle::Sphere {
        center: Vector3::new(0.0, 0.0, h0 + 0.5),
        radius_m: 0.1,
    });
    scn.robots[0].base_position[2] += 0.05;
    let q0 = scn.robots[0].joint_positions;
    let mut world = World::new(scn).unwrap();
    let c = world.min_obstacle_distance(2.0).unwrap();
    let top = 0.114 / 2.0;
    assert!(
        (c.distance_m - (0.5 - 0.05 - 0.1 - top)).abs() < 1e-6,
        "{c:?}"
    );
    assert!(c.mover.starts_with("r0_trunk"), "{c:?}");
    assert!(world.min_obstacle_distance(0.1).is_none());
    for _ in 0..800 {
        world
            .robot(0)
            .write_command(&pd_hold(&q0, 80.0, 2.0))
            .unwrap();
        world.step();
    }
    let td = world.touchdowns();
    assert!(td.len() >= 4, "{td:?}");
    for leg in 0..4 {
        let first = td.iter().find(|t| t.leg == leg).unwrap();
        let foot = world.foot_position(0, leg);
        let dxy =
            ((first.position[0] - foot[0]).powi(2) + (first.position[1] - foot[1]).powi(2)).sqrt();
        assert!(
            dxy < 0.02 && first.position[2].abs() < 0.005,
            "leg {leg}: {first:?} foot now {foot:?}"
        );
    }
}

#[test]
fn a_robot_stands_on_stepping_stones_across_a_gap() {
    // Two bars 0.1 m high, front feet on one, rear feet on the other, a gap down to the ground
    // between them under the trunk.
    let kind = RobotKind::Go1;
    let stone_h = 0.1;
    let mut scn = Scenario::single(kind, 0.3);
    let q0 = scn.robots[0].joint_positions;
    let model = kind.model();
    let hip_x = model.hip_position(quad_model::Leg::FR).x;
    scn.terrain.push(sim::TerrainBox::from_bounds(
        hip_x - 0.1,
        hip_x + 0.1,
        -0.5,
        0.5,
        0.0,
        stone_h,
    ));
    scn.terrain.push(sim::TerrainBox::from_bounds(
        -hip_x - 0.1,
        -hip_x + 0.1,
        -0.5,
        0.5,
        0.0,
        stone_h,
    ));
    scn.robots[0].base_position[2] += stone_h;
    let h0 = scn.robots[0].base_position[2];
    let mut world = World::new(scn).unwrap();
    let cmd = pd_hold(&q0, 200.0, 4.0);
    for _ in 0..1600 {
        world.robot(0).write_command(&cmd).unwrap();
        world.step();
    }
    let (p, _) = world.base_pose(0);
    assert!((p[2] - h0).abs() < 0.03, "height {} vs {h0}", p[2]);
    assert!(world.foot_contacts(0).iter().all(|&c| c));
    for leg in 0..4 {
        // Feet rest on the stones' tops, not in the gap.
        let f = world.foot_position(0, leg);
        assert!(
            (f[2] - model.foot_radius() - stone_h).abs() < 0.005,
            "leg {leg} foot {f:?}"
        );
    }
    // Every touchdown happened on a stone top.
    assert!(
        world
            .touchdowns()
            .iter()
            .all(|t| (t.position[2] - stone_h).abs() < 0.005)
    );
}

#[test]
fn box_and_bar_obstacles_are_measured_and_hit() {
    let mut scn = Scenario::single(RobotKind::A1, 0.3);
    let h0 = scn.robots[0].base_position[2];
    // A horizontal bar along y, 0.3 m in front of the base origin at base height.
    scn.obstacles.push(Obstacle::Bar {
        a: Vector3::new(0.3, -1.0, h0),
        b: Vector3::new(0.3, 1.0, h0),
        radius_m: 0.02,
    });
    // A box far away.
    scn.obstacles.push(Obstacle::Box {
        center: Vector3::new(3.0, 0.0, 0.1),
        half_extents: Vector3::new(0.1, 0.1, 0.1),
    });
    let mut world = World::new(scn).unwrap();
    let c = world.min_obstacle_distance(5.0).unwrap();
    assert_eq!(c.obstacle, 0);
    // The A1 trunk box reaches 0.1335 m forward; the hips' cylinders stick out further forward.
    assert!(
        c.distance_m > 0.0 && c.distance_m < 0.3 - 0.02 - 0.1335 + 1e-9,
        "{c:?}"
    );
    // A robot with its motors off collapses onto a box obstacle under its trunk and rests on it:
    // clearance ≈ 0 (MuJoCo's soft contact lets it sink by at most millimetres).
    let mut scn = Scenario::single(RobotKind::A1, 0.3);
    scn.obstacles.push(Obstacle::Box {
        center: Vector3::new(0.0, 0.0, 0.075),
        half_extents: Vector3::new(0.05, 0.05, 0.075),
    });
    let mut world = World::new(scn).unwrap();
    let before = world.min_obstacle_distance(1.0).unwrap().distance_m;
    assert!(before > 0.05, "starts clear: {before}");
    world
        .robot(0)
        .write_command(&RobotCommand::damping(0.5))
        .unwrap();
    for _ in 0..1600 {
        world.step();
    }
    let c = world.min_obstacle_distance(1.0).unwrap();
    assert!(c.distance_m < 1e-3 && c.distance_m > -5e-3, "{c:?}");
    assert!(c.mover.starts_with("r0_"), "{c:?}");
    assert!(world.non_foot_contacts() > 0);
}

#[test]
fn invalid_scenarios_are_refused_with_a_reason() {
    let team = TeamSpec::paper(ForceSpec::NONE);
    let mut scn = Scenario::team([RobotKind::A1, RobotKind::A1], 0.3, team);
    scn.robots[1].base_position[1] += 0.1;
    assert!(matches!(
        World::new(scn.clone()),
        Err(sim::ScenarioError::RodDoesNotFit(_))
    ));
    scn.robots.pop();
    assert!(matches!(
        World::new(scn.clone()),
        Err(sim::ScenarioError::TeamNeedsTwoRobots)
    ));
    let mut s = Scenario::single(RobotKind::Go1, 0.3);
    s.physics.substeps = 0;
    assert!(matches!(
        World::new(s),
        Err(sim::ScenarioError::BadValue(_))
    ));
    let mut s = Scenario::single(RobotKind::Go1, 0.3);
    s.sensors.q_std = f64::NAN;
    assert!(matches!(
        World::new(s),
        Err(sim::ScenarioError::BadValue(_))
    ));
    let mut s = Scenario::single(RobotKind::Go1, 0.3);
    s.robots.clear();
    assert!(matches!(
        World::new(s),
        Err(sim::ScenarioError::RobotCount(0))
    ));
}

#[test]
fn a_robots_knee_on_the_ground_is_its_own_contact_not_its_teammates() {
    // Robot 0 goes limp and folds onto the ground; robot 1 holds its stand on the rod.
    let team = TeamSpec::paper(ForceSpec::NONE);
    let scn = Scenario::team([RobotKind::Go1, RobotKind::Go1], 0.3, team);
    let q1 = scn.robots[1].joint_positions;
    let mut world = World::new(scn).unwrap();
    let mut first = None;
    for k in 0..1600 {
        world
            .robot(0)
            .write_command(&RobotCommand::damping(0.5))
            .unwrap();
        world
            .robot(1)
            .write_command(&pd_hold(&q1, 120.0, 3.0))
            .unwrap();
        world.step();
        if world.non_foot_contacts_of(0) > 0 {
            first = Some(k);
            break;
        }
    }
    let k = first.expect("the limp robot touched the ground with more than its feet");
    let names = world.non_foot_contact_names_of(0);
    assert!(
        names
            .iter()
            .any(|(a, b)| a.starts_with("r0_") || b.starts_with("r0_")),
        "{names:?}"
    );
    assert_eq!(world.non_foot_contacts_of(1), 0, "tick {k}: {names:?}");
    assert!(world.non_foot_contact_names_of(1).is_empty());
    assert_eq!(world.non_foot_contacts(), world.non_foot_contacts_of(0));
}
