//! The shipped courses run in closed loop — global MPC → local MPCs → MRA-WBC → MuJoCo, every
//! robot on its estimator — as the `course` binary runs them: each must reach its goal within
//! its time limit, with no fall, no touchdown outside a safe region and no obstacle touched.
//! Test names contain `walk`, with the other closed-loop walking tests.

use course::Course;
use sim::walk::{CourseOutcome, TeamCourseReport, run_team_course};
use std::path::PathBuf;

fn scenario(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn load(name: &str) -> Course {
    course::load(scenario(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Shipped course `name` with its line `shipped` replaced by `edited` (which must be there).
fn shipped_edited(name: &str, shipped: &str, edited: &str) -> Course {
    let text = std::fs::read_to_string(scenario(name)).unwrap();
    assert!(text.contains(shipped), "{name}: no {shipped}");
    Course::from_toml(&text.replace(shipped, edited), &format!("{name}, {edited}"))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn run(course: &Course, time_limit_s: Option<f64>) -> TeamCourseReport {
    let mut config = course.team_run().unwrap_or_else(|e| panic!("{e}"));
    if let Some(t) = time_limit_s {
        config.walk.duration_s = t;
    }
    let (report, _) = run_team_course(&config, None).unwrap_or_else(|e| panic!("{e}"));
    println!("{}", report.to_json());
    report
}

/// Everything the issue asks of a shipped course.
fn assert_reached_safely(name: &str, course: &Course, report: &TeamCourseReport) {
    assert_eq!(report.outcome, CourseOutcome::Reached, "{name}");
    let t = report.time_to_goal_s.unwrap();
    assert!(t <= course.time_limit_s(), "{name}: {t} s");
    assert!(
        report.clearance.min_m().is_none_or(|d| d >= 0.0),
        "{name}: {:?}",
        report.clearance
    );
    for (i, r) in report.team.robots.iter().enumerate() {
        assert!(!r.fell, "{name}: robot {i} fell at {:?}", r.fall_time_s);
        assert_eq!(r.non_foot_contact_ticks, 0, "{name}: robot {i}");
        assert_eq!(
            r.touchdowns_outside_safe_regions, 0,
            "{name}: robot {i}: first {:?}",
            r.first_touchdown_outside
        );
        // A failed local update keeps the previous plan for one period (course (a) had 5 of
        // 28,558); more than one in a thousand is not a walking team any more.
        assert!(
            r.mpc_failures * 1000 <= r.mpc_updates,
            "{name}: robot {i}: {} of {} local updates failed",
            r.mpc_failures,
            r.mpc_updates
        );
    }
    // Rejected global updates are allowed: the team follows the braked fallback (course (b)
    // rejects some 5 % of its updates while crouching under the box) and must still get there.
    assert!(report.reached_safely(), "{name}");
    assert!(report.team.rod_length_error_max_m < 5e-3, "{name}");
}

#[test]
fn walk_course_c_flat_ground_with_a_turn_reaches_its_goal_safely() {
    let course = load("c_flat_turn.toml");
    let report = run(&course, None);
    assert_reached_safely("c", &course, &report);
    // It turned to the goal's heading on the way: the route is 6.4 m along x, then 4.8 m along
    // y; the midpoint ends within the tolerance, the team facing +y (0.3° off when measured).
    assert!(report.final_goal_distance_m <= 0.2);
    assert!(report.global.route_point == 1);
    assert!(
        report.final_goal_yaw_error_rad < 3f64.to_radians(),
        "{:.1}°",
        report.final_goal_yaw_error_rad.to_degrees()
    );
}

#[test]
fn walk_course_a_the_paper_obstacle_course_reaches_its_goal_safely() {
    let course = load("a_paper_obstacle_course.toml");
    let report = run(&course, None);
    assert_reached_safely("a", &course, &report);
    // The obstacles were near enough to matter: the route went round them.
    assert!(report.global.routed_updates > 0);
    assert!(report.clearance.min_m().is_some_and(|d| d < 0.5));
}

#[test]
fn walk_course_a_under_other_seeds_crosses_the_first_bars_without_drifting_off_them() {
    // The first 20 s of course (a) under random forces the shipped file does not draw: the team
    // walks onto the first row of bars towards the route's corner beside the block. Before the
    // team members' Raibert feedback acted against the team plan's velocity (it acted against
    // the plan's first state, which is the measured one), each of these seeds drifted sideways
    // off the bars' end or fell: seed 2 at 13.3 s, 3 at 11.9 s, 4 at 18.8 s.
    let text = std::fs::read_to_string(scenario("a_paper_obstacle_course.toml")).unwrap();
    assert!(text.contains("\nseed = 1\n"));
    for seed in [2, 3, 4] {
        let name = format!("a, seed {seed}");
        let course = Course::from_toml(
            &text.replace("\nseed = 1\n", &format!("\nseed = {seed}\n")),
            &name,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let report = run(&course, Some(20.0));
        assert_eq!(report.outcome, CourseOutcome::TimeLimit, "{name}");
        for (i, r) in report.team.robots.iter().enumerate() {
            assert!(
                !r.fell,
                "{name}: robot {i} fell at {:?}: {:?}",
                r.fall_time_s, r.fall_cause
            );
            assert_eq!(r.non_foot_contact_ticks, 0, "{name}: robot {i}");
            assert_eq!(r.touchdowns_outside_safe_regions, 0, "{name}: robot {i}");
        }
        // Past the bars (they end at x = 3.4 m; the goal is at x = 13.8 m).
        assert!(
            report.final_goal_distance_m < 10.4,
            "{name}: {}",
            report.final_goal_distance_m
        );
    }
}

#[test]
fn walk_course_b_the_hardware_experiment_passes_under_the_hanging_box() {
    let course = load("b_hardware_hanging_box.toml");
    let report = run(&course, None);
    assert_reached_safely("b", &course, &report);
    // Under the box the team crouched: the payload came down from its walking height.
    let lowest = report
        .team
        .robots
        .iter()
        .map(|r| r.min_base_height_m)
        .fold(f64::INFINITY, f64::min);
    assert!(lowest < 0.23, "lowest base {lowest}");
}

#[test]
fn walk_course_b_with_the_box_1_cm_higher_still_passes_under_it_clear_of_the_box() {
    // The plan kept the robots' collision spheres exactly clear of the box (the barrier's 5 mm
    // back-off aside) and the walking trunks strayed by more: with the box at 0.297 m the team
    // passed 1 mm clear, and at 0.31 m a Go1's hip touched the box's leading edge at 5.6 s.
    // The robots' spheres now reach `ROBOT_TRACKING_MARGIN_M` beyond their body boxes.
    let course = shipped_edited(
        "b_hardware_hanging_box.toml",
        "min_m = [2.0, -1.0, 0.297]",
        "min_m = [2.0, -1.0, 0.31]",
    );
    let report = run(&course, None);
    assert_reached_safely("b, box at 0.31 m", &course, &report);
    let margin = report.clearance.min_m().unwrap();
    assert!(margin > 0.005, "b, box at 0.31 m: clearance {margin} m");
}

#[test]
fn walk_course_b_with_two_a1s_passes_under_the_box_without_a_hip_touching_it() {
    // The robots' collision spheres covered trunk and feet only; an A1's front hip housings
    // stand 2.6 cm ahead of its feet, and with two A1s (no Go1 whose larger box covered them)
    // robot 1's front-left hip touched the box's leading edge at 5.6 s.
    let course = shipped_edited(
        "b_hardware_hanging_box.toml",
        "robots = [\"a1\", \"go1\"]",
        "robots = [\"a1\", \"a1\"]",
    );
    let report = run(&course, None);
    assert_reached_safely("b, two A1s", &course, &report);
}

#[test]
fn walk_course_d_stepping_stones_reaches_its_goal_safely() {
    let course = load("d_stepping_stones.toml");
    let report = run(&course, None);
    assert_reached_safely("d", &course, &report);
}

#[test]
fn walk_course_e_slope_and_stairs_goes_up_the_slope_and_down_the_stairs_safely() {
    let course = load("e_slope_and_stairs.toml");
    let report = run(&course, None);
    assert_reached_safely("e", &course, &report);
    // The goal lies past the stairs, 7.5 m from the start: both robots walked all of it.
    for (i, r) in report.team.robots.iter().enumerate() {
        assert!(
            r.distance_walked_m > 7.0,
            "robot {i}: {} m",
            r.distance_walked_m
        );
    }
}

#[test]
fn walk_course_e_turned_so_its_robots_reach_each_step_one_after_the_other_still_gets_down_safely() {
    // Facing 0.4 rad right of the line of travel, robot 0 walks 0.39 m ahead of robot 1, so on
    // the slope and at each step one robot stands lower than the other. With the rod's
    // reference level over the highest ground under the team, the lower robot was held up by
    // the difference, and robot 0's trunk came down on a tread at 18.5 s (at 0.6 rad either
    // way, a hip or thigh on the slope at 7-10 s). The reference rolls the rod with the ground.
    let course = shipped_edited(
        "e_slope_and_stairs.toml",
        "goal_xy_m = [7.5, 0.0]",
        "goal_xy_m = [7.5, 0.0]\ngoal_yaw_rad = -0.4",
    );
    let report = run(&course, None);
    assert_reached_safely("e, turned -0.4 rad", &course, &report);
}

/// Wall times are the one thing two runs may not share.
fn without_timings(mut report: TeamCourseReport) -> TeamCourseReport {
    report.global.update_total_us = 0.0;
    report.global.update_max_us = 0.0;
    report
}

#[test]
fn walk_course_run_with_a_fixed_seed_gives_identical_metrics_twice() {
    // The first 6 s of course (a): the team crosses the first bars under the random force.
    let course = load("a_paper_obstacle_course.toml");
    let first = without_timings(run(&course, Some(6.0)));
    let second = without_timings(run(&course, Some(6.0)));
    assert_eq!(first.outcome, CourseOutcome::TimeLimit);
    assert!(first.global.updates > 500);
    assert_eq!(first, second);
    assert_eq!(
        first.team.robots[0].state_hash,
        second.team.robots[0].state_hash
    );
}

#[test]
fn a_course_the_walking_loop_cannot_walk_yet_is_refused_naming_the_field() {
    // A height map: the walking loop's terrain receiver registers boxes and slopes only.
    let text = r#"
name = "grid"
time_limit_s = 10.0

[terrain.height_map]
origin_m = [-1.0, -1.0]
resolution_m = 0.5
nx = 6
ny = 5
heights_m = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

[team]
robots = ["go1", "go1"]
rod = { length_m = 1.0, mass_kg = 1.0 }

[payload]
mass_kg = 5.0

[target]
goal_xy_m = [1.0, 0.0]
"#;
    let course = Course::from_toml(text, "grid").unwrap_or_else(|e| panic!("{e}"));
    let error = course.team_run().unwrap_err();
    assert_eq!(error.field, "terrain.height_map", "{error}");
    assert_eq!(error.kind, course::ErrorKind::Invalid);
}

#[test]
fn walk_course_with_its_goal_behind_a_wall_ends_unreachable_with_the_team_stopped_safely() {
    // A wall across the whole floor 1.5 m ahead: no way under, over or around it.
    let text = r#"
name = "goal behind a wall"
time_limit_s = 30.0

[terrain]
floors = [{ x_m = [-1.5, 5.0], y_m = [-3.0, 3.0] }]

[[obstacles]]
name = "wall"
shape = "box"
mount = "standing"
min_m = [1.5, -3.0, 0.0]
max_m = [1.8, 3.0, 1.5]

[team]
robots = ["go1", "go1"]
rod = { length_m = 1.0, mass_kg = 1.0 }

[payload]
mass_kg = 5.0

[target]
goal_xy_m = [3.5, 0.0]
"#;
    let course = Course::from_toml(text, "wall").unwrap_or_else(|e| panic!("{e}"));
    let report = run(&course, None);
    assert_eq!(report.outcome, CourseOutcome::Unreachable);
    assert!(!report.reached_safely());
    // It gave up long before the time limit, standing clear of the wall, nobody fell.
    let ended = report.team.robots[0].duration_s;
    assert!(ended < 10.0, "{ended} s");
    assert!(report.global.unreachable_updates > 0);
    assert!(report.clearance.min_m().is_none_or(|d| d > 0.0));
    for r in &report.team.robots {
        assert!(!r.fell, "{:?}", r.fall_cause);
        assert_eq!(r.touchdowns_outside_safe_regions, 0);
    }
    assert!(report.final_goal_distance_m > 3.0);
}
