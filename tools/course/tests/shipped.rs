//! The shipped scenario files: each loads, its MuJoCo world builds with the terrain and the
//! obstacles where the file puts them, and its goal is reachable ground outside every obstacle.

use course::Course;
use global_mpc::Obstacle;
use mujoco_rs::wrappers::mj_model::MjtObjBase;
use nalgebra::{Vector2, Vector3};
use sim::World;
use std::path::PathBuf;

fn scenario_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn shipped() -> Vec<(String, Course)> {
    let mut files: Vec<_> = std::fs::read_dir(scenario_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            let course = course::load(p).unwrap_or_else(|e| panic!("{e}"));
            (name, course)
        })
        .collect()
}

fn load(name: &str) -> Course {
    course::load(scenario_dir().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Bottom and top of MuJoCo geom `name` (axis-aligned box or capsule) in the built world.
fn geom_z_range(world: &World, name: &str) -> (f64, f64) {
    let m = world.mj_data().model();
    let g = m.name_to_id(MjtObjBase::mjOBJ_GEOM, name).unwrap();
    let c = world.mj_data().geom_xpos()[g];
    let r = world.mj_data().geom_xmat()[g];
    let s = m.geom_size()[g];
    // Half height along world z of a box: Σ |R_zk| s_k.
    let half = r[6].abs() * s[0] + r[7].abs() * s[1] + r[8].abs() * s[2];
    (c[2] - half, c[2] + half)
}

#[test]
fn there_are_five_shipped_scenarios_a_to_e_each_starting_with_a_comment() {
    let names: Vec<String> = shipped().into_iter().map(|(n, _)| n).collect();
    assert_eq!(names.len(), 5, "{names:?}");
    for (name, letter) in names.iter().zip(["a_", "b_", "c_", "d_", "e_"]) {
        assert!(name.starts_with(letter), "{name}");
        let text = std::fs::read_to_string(scenario_dir().join(name)).unwrap();
        assert!(
            text.starts_with("# "),
            "{name} starts with what it reproduces"
        );
    }
}

#[test]
fn every_shipped_scenario_loads_and_its_mujoco_world_builds() {
    for (name, course) in shipped() {
        let scn = course.scenario();
        let n_obstacles = scn.obstacles.len();
        let n_boxes = scn.terrain.len();
        let n_ramps = scn.ramps.len();
        let world = World::new(scn).unwrap_or_else(|e| panic!("{name}: {e}"));
        let m = world.mj_data().model();
        for (prefix, n) in [
            ("obstacle", n_obstacles),
            ("terrain", n_boxes),
            ("ramp", n_ramps),
        ] {
            for k in 0..n {
                assert!(
                    m.name_to_id(MjtObjBase::mjOBJ_GEOM, &format!("{prefix}_{k}"))
                        .is_some(),
                    "{name}: {prefix}_{k}"
                );
            }
        }
        assert_eq!(world.num_robots(), 2, "{name}");
        // Nothing of the team starts inside an obstacle.
        let mut world = world;
        if let Some(c) = world.min_obstacle_distance(0.05) {
            panic!(
                "{name}: {} starts {} m from obstacle {}",
                c.mover, c.distance_m, c.obstacle
            );
        }
        // The robots stand on the walkable surface: feet at its height (foot radius 2 cm).
        for i in 0..2 {
            for leg in 0..4 {
                let p = world.foot_position(i, leg);
                let h = course
                    .walkable_height_at([p[0], p[1]])
                    .expect("foot over ground");
                assert!(
                    (p[2] - 0.02 - h).abs() < 0.03,
                    "{name}: robot {i} foot {leg} at {p:?}"
                );
            }
        }
    }
}

#[test]
fn the_paper_courses_low_wall_has_its_bottom_0_55_m_above_the_walking_surface() {
    let course = load("a_paper_obstacle_course.toml");
    let world = World::new(course.scenario()).unwrap();
    let wall = course
        .spec()
        .obstacles
        .iter()
        .position(|o| o.name == "low wall")
        .unwrap();
    let (bottom, _) = geom_z_range(&world, &format!("obstacle_{wall}"));
    let surface = course.walkable_height_at([7.15, 0.0]).unwrap();
    assert!(
        (bottom - surface - 0.55).abs() < 1e-9,
        "{bottom} over {surface}"
    );
    // The block stands on the floor beside the path, its +y face 0.3 m off the centre line.
    let block = course.obstacles()[0];
    let (d, _) = block.signed_distance(&Vector3::new(5.0, 0.0, 0.5));
    assert!((d - 0.3).abs() < 1e-9);
    let (bottom, top) = geom_z_range(&world, "obstacle_0");
    assert!(bottom.abs() < 1e-9 && (top - 1.5).abs() < 1e-9);
}

#[test]
fn the_paper_courses_gaps_are_0_15_m_wide_in_the_world_and_no_region_for_the_planners() {
    let course = load("a_paper_obstacle_course.toml");
    let scn = course.scenario();
    let terrain = course.planner_terrain();
    let regions = terrain.safe_regions(0.0).unwrap();
    // Gap centres along the path: floor → bars → floor, twice.
    let mut gap_centres = Vec::new();
    for (first_edge, bars) in [(1.0, 4), (9.0, 3)] {
        let mut x = first_edge;
        for _ in 0..=bars {
            gap_centres.push(x + 0.075);
            x += 0.15 + 0.45;
        }
    }
    assert_eq!(gap_centres.len(), 9);
    for &x in &gap_centres {
        for y in [-0.5, 0.0, 0.5] {
            let p = Vector2::new(x, y);
            // In the world, the only box under a gap is the pit 0.6 m down.
            let tops: Vec<f64> = scn
                .terrain
                .iter()
                .filter(|b| b.contains_xy(&p))
                .map(|b| b.top())
                .collect();
            assert!(
                tops.len() == 1 && (tops[0] + 0.6).abs() < 1e-12,
                "x = {x}: {tops:?}"
            );
            assert!(course.walkable_height_at([x, y]).is_none(), "x = {x}");
            assert!(
                regions.regions().iter().all(|r| !r.contains(&p, 0.0)),
                "x = {x}: a region over a gap"
            );
            // Each gap is 0.15 m wide: its edges are 0.075 m from its centre.
            for side in [-1.0, 1.0] {
                let edge = [x + side * 0.0751, y];
                assert_eq!(course.walkable_height_at(edge), Some(0.0), "edge of {x}");
            }
        }
    }
    // A 0.45 m bar between the first two gaps.
    let bar = Vector2::new(1.15 + 0.225, 0.0);
    assert!(regions.regions().iter().any(|r| r.contains(&bar, 0.0)));
}

#[test]
fn the_hardware_box_needs_the_team_to_drop_8_cm_below_0_30_m() {
    let course = load("b_hardware_hanging_box.toml");
    assert_eq!(course.base_height_m(), 0.30);
    let overlap_at = |base_height_m: f64| {
        // The same team standing right under the box: MuJoCo's distance is minus the overlap.
        let mut spec = course.spec().clone();
        spec.controller.base_height_m = Some(base_height_m);
        let text = toml::to_string(&spec).unwrap();
        let mut scn = Course::from_toml(&text, "b").unwrap().scenario();
        for o in &mut scn.obstacles {
            if let Obstacle::Box { center, .. } = o {
                center.x = 0.0;
            }
        }
        let mut world = World::new(scn).unwrap();
        world.min_obstacle_distance(0.5).unwrap()
    };
    let nominal = overlap_at(0.30);
    assert!(
        (nominal.distance_m + 0.08).abs() < 0.005,
        "at 0.30 m the team overlaps the box by {} m ({})",
        -nominal.distance_m,
        nominal.mover
    );
    assert!(nominal.mover.contains("rod"), "{}", nominal.mover);
    let lowered = overlap_at(0.22 - 0.001);
    assert!(lowered.distance_m > 0.0, "{lowered:?}");
    // The controllers know the rod and the container, 5 kg, not the 4 kg inside.
    assert_eq!(
        course.assumed_payload_mass_kg() + course.spec().team.rod.mass_kg,
        5.0
    );
    assert_eq!(
        course.payload().mass_kg - course.assumed_payload_mass_kg(),
        4.0
    );
}

#[test]
fn the_slope_is_a_ramp_in_the_world_and_a_tilted_region_for_the_planners() {
    let course = load("e_slope_and_stairs.toml");
    let world = World::new(course.scenario()).unwrap();
    let (bottom, top) = geom_z_range(&world, "ramp_0");
    // Its top face's high end is at 0.27 m; the slab's low end reaches 0.1 m under the floor.
    assert!(
        (top - 0.27).abs() < 1e-9 && bottom < -0.09,
        "{bottom} {top}"
    );
    let regions = course.planner_terrain().safe_regions(0.0).unwrap();
    let mid = Vector2::new(2.5, 0.0);
    let on_slope = regions
        .regions()
        .iter()
        .find(|r| r.contains(&mid, 0.0))
        .unwrap();
    let angle = on_slope.normal.z.acos();
    assert!((angle - (0.27f64 / 2.0).atan()).abs() < 1e-9);
    assert!((on_slope.height_at(&mid) - 0.135).abs() < 1e-9);
    // The treads: 0.18 and 0.09 m.
    assert_eq!(course.walkable_height_at([5.15, 0.0]), Some(0.18));
    assert!((course.walkable_height_at([5.45, 0.0]).unwrap() - 0.09).abs() < 1e-12);
}

#[test]
fn every_goal_is_on_a_walkable_surface_and_outside_every_obstacle() {
    for (name, course) in shipped() {
        let goal = course.goal();
        let margin = course.foothold_margin_m();
        let regions = course.planner_terrain().safe_regions(margin).unwrap();
        let g = goal.position_xy;
        assert!(
            regions.regions().iter().any(|r| r.contains(&g, 0.0)),
            "{name}: goal {g:?} in no safe region"
        );
        let h = course.walkable_height_at([g.x, g.y]).unwrap();
        let geometry = course.team_geometry();
        let q = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, goal.yaw_rad);
        let c = course.attachment_offsets_m();
        let payload = Vector3::new(g.x, g.y, h + course.base_height_m() - c[0][2]);
        for o in course.obstacles() {
            assert!(
                o.signed_distance(&payload).0 > 0.1,
                "{name}: payload at goal"
            );
            for i in 0..2 {
                let base = geometry.robot_position(&payload, &q, i);
                assert!(
                    o.signed_distance(&base).0 > 0.3,
                    "{name}: robot {i} at goal"
                );
                let foot_xy = Vector2::new(base.x, base.y);
                assert!(
                    regions.regions().iter().any(|r| r.contains(&foot_xy, 0.0)),
                    "{name}: robot {i} at the goal over no region"
                );
            }
        }
    }
}

#[test]
fn the_world_and_the_global_mpc_get_the_same_obstacles() {
    for (name, course) in shipped() {
        assert_eq!(course.scenario().obstacles, course.obstacles(), "{name}");
    }
}

#[test]
fn each_shipped_file_holds_what_its_comment_promises() {
    // (a) two Aliengos, 10 kg believed 7 kg, ±15 N; bars of 0.45 m with 0.15 m gaps.
    let a = load("a_paper_obstacle_course.toml");
    let s = a.spec();
    assert_eq!(a.robot_kinds(), [sim::RobotKind::Aliengo; 2]);
    assert_eq!(
        (s.payload.mass_kg, a.assumed_payload_mass_kg()),
        (10.0, 7.0)
    );
    assert_eq!(s.disturbance.force_n, 15.0);
    assert!(
        s.terrain
            .bar_rows
            .iter()
            .all(|r| r.width_m == 0.45 && r.gap_m == 0.15)
    );
    let names: Vec<&str> = s.obstacles.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["block", "low wall", "standing bar"]);
    // (b) an A1 and a Go1 on a 1 m rod at 0.30 m.
    let b = load("b_hardware_hanging_box.toml");
    assert_eq!(b.robot_kinds(), [sim::RobotKind::A1, sim::RobotKind::Go1]);
    assert_eq!(b.spec().team.rod.length_m, 1.0);
    // (c) flat, the goal 8 m from the start, reached after a turn.
    let c = load("c_flat_turn.toml");
    let g = c.goal().position_xy;
    assert!((g.norm() - 8.0).abs() < 1e-12);
    let route = c.route_xy_m();
    let (w, e) = (route[0], route[1]);
    let cross = w[0] * (e[1] - w[1]) - w[1] * (e[0] - w[0]);
    assert!(cross.abs() > 1.0, "the route turns");
    assert!(c.spec().obstacles.is_empty() && c.spec().terrain.floors.len() == 1);
    // (d) stones only.
    let d = load("d_stepping_stones.toml");
    let t = &d.spec().terrain;
    assert!(t.floors.is_empty() && t.bar_rows.is_empty() && t.stones.len() > 2);
    // (e) a slope and stairs.
    let e = load("e_slope_and_stairs.toml");
    let t = &e.spec().terrain;
    assert!(!t.slopes.is_empty() && !t.stairs.is_empty());
}

#[test]
fn robots_walk_at_their_stair_heights_only_where_the_terrain_has_steps() {
    // (e): 9 cm risers; the Go1s take their stair height.
    let stairs = load("e_slope_and_stairs.toml");
    assert!((stairs.largest_riser_m() - 0.09).abs() < 1e-9);
    assert_eq!(stairs.base_height_m(), 0.32);
    // Floors, a slope, stones across gaps: no riser, the flat-ground heights.
    let a = load("a_paper_obstacle_course.toml");
    assert_eq!(a.largest_riser_m(), 0.0);
    assert_eq!(a.base_height_m(), 0.35);
    let d = load("d_stepping_stones.toml");
    assert_eq!(d.largest_riser_m(), 0.0);
    assert_eq!(d.base_height_m(), 0.28);
    let c = load("c_flat_turn.toml");
    assert_eq!(c.largest_riser_m(), 0.0);
    assert_eq!(c.base_height_m(), 0.28);
    // The same stairs under a pair of A1s: theirs, 0.30 m; an override still wins.
    let text = std::fs::read_to_string(stairs_path()).unwrap();
    let a1s = text.replace(r#"robots = ["go1", "go1"]"#, r#"robots = ["a1", "a1"]"#);
    assert_eq!(Course::from_toml(&a1s, "e").unwrap().base_height_m(), 0.30);
    // An A1 beside a Go1: between the two, 0.31 m.
    let mixed = text.replace(r#"robots = ["go1", "go1"]"#, r#"robots = ["a1", "go1"]"#);
    let h = Course::from_toml(&mixed, "e").unwrap().base_height_m();
    assert!((h - 0.31).abs() < 1e-12, "{h}");
    let fixed = format!("{text}\n[controller]\nbase_height_m = 0.3\n");
    assert_eq!(Course::from_toml(&fixed, "e").unwrap().base_height_m(), 0.3);
}

fn stairs_path() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/e_slope_and_stairs.toml")
}
