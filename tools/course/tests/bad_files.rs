//! Bad files: each is rejected as a whole, with the field path, the line and the reason.

use course::{Course, CourseError, ErrorKind};

/// A small valid course; each test breaks one thing in it.
const GOOD: &str = r#"name = "test"
time_limit_s = 30.0

[terrain]
floors = [{ x_m = [-1.5, 6.0], y_m = [-1.5, 1.5] }]

[[obstacles]]
shape = "box"
mount = "standing"
min_m = [2.0, 0.8, 0.0]
max_m = [2.5, 1.4, 1.0]

[[obstacles]]
shape = "sphere"
mount = "hanging"
center_m = [3.0, -1.0, 1.0]
radius_m = 0.2

[[obstacles]]
shape = "bar"
mount = "standing"
from_m = [4.0, 1.2, 0.0]
to_m = [4.0, 1.2, 1.0]
radius_m = 0.05

[team]
robots = ["go1", "go1"]
rod = { length_m = 1.0, mass_kg = 1.0 }

[payload]
mass_kg = 5.0

[target]
goal_xy_m = [5.0, 0.0]
"#;

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("{needle} not in the file"))
        + 1
}

/// `GOOD` with `from` replaced by `to` (which must occur once).
fn edited(from: &str, to: &str) -> String {
    assert_eq!(GOOD.matches(from).count(), 1, "{from}");
    GOOD.replace(from, to)
}

fn rejected(text: &str) -> CourseError {
    match Course::from_toml(text, "bad.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

/// The error names `field` at the line holding `line_text`, and says something containing `why`.
fn assert_error(e: &CourseError, kind: ErrorKind, field: &str, line: usize, why: &str) {
    assert_eq!(e.kind, kind, "{e}");
    assert_eq!(e.field, field, "{e}");
    assert_eq!(e.line, Some(line), "{e}");
    assert!(e.reason.contains(why), "{e}");
    let shown = e.to_string();
    assert!(
        shown.starts_with(&format!("bad.toml:{line}: {field}: ")),
        "{shown}"
    );
}

#[test]
fn the_good_file_loads() {
    let c = Course::from_toml(GOOD, "good.toml").unwrap();
    assert_eq!(c.obstacles().len(), 3);
}

#[test]
fn a_negative_radius_names_the_obstacle_and_its_line() {
    let text = edited("radius_m = 0.05", "radius_m = -0.05");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "obstacles[2].radius_m",
        line_of(&text, "radius_m = -0.05"),
        "positive",
    );
}

#[test]
fn nan_is_rejected_where_a_number_is_needed() {
    let text = edited("mass_kg = 5.0", "mass_kg = nan");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "payload.mass_kg",
        line_of(&text, "mass_kg = nan"),
        "finite",
    );
}

#[test]
fn an_unknown_robot_kind_is_a_schema_error_at_its_line() {
    let text = edited(r#"robots = ["go1", "go1"]"#, r#"robots = ["go1", "spot"]"#);
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Schema,
        "team.robots[1]",
        line_of(&text, "spot"),
        "unknown variant `spot`",
    );
}

#[test]
fn an_unknown_key_is_an_error_not_a_silent_default() {
    let text = edited("radius_m = 0.2", "radius = 0.2");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Schema,
        "obstacles[1].radius",
        line_of(&text, "radius = 0.2"),
        "unknown field `radius`",
    );
}

#[test]
fn an_unknown_controller_setting_is_an_error() {
    let text = format!("{GOOD}\n[controller]\nbase_height_m = 0.3\nstep_height_m = 0.1\n");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Schema,
        "controller.step_height_m",
        line_of(&text, "step_height_m"),
        "unknown field `step_height_m`",
    );
}

#[test]
fn a_goal_inside_an_obstacle_is_rejected() {
    let text = edited("goal_xy_m = [5.0, 0.0]", "goal_xy_m = [4.0, 0.9]");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "target.goal_xy_m",
        line_of(&text, "goal_xy_m"),
        "inside obstacles[2]",
    );
}

#[test]
fn a_goal_over_no_walkable_surface_is_rejected() {
    let text = edited("goal_xy_m = [5.0, 0.0]", "goal_xy_m = [9.0, 0.0]");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "target.goal_xy_m",
        line_of(&text, "goal_xy_m"),
        "no walkable surface",
    );
}

#[test]
fn a_rod_length_that_is_not_positive_is_rejected() {
    let text = edited("length_m = 1.0", "length_m = 0.0");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "team.rod.length_m",
        line_of(&text, "length_m = 0.0"),
        "positive",
    );
}

#[test]
fn a_rod_too_short_for_the_robots_to_stand_side_by_side_is_rejected() {
    // Two Go1s need 0.293 m between their bases (their body boxes' half widths); the simulator would
    // let their bodies pass through each other.
    let text = edited("length_m = 1.0", "length_m = 0.25");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "team.rod.length_m",
        line_of(&text, "length_m = 0.25"),
        "overlap",
    );
    // Just wide enough is a course.
    Course::from_toml(&edited("length_m = 1.0", "length_m = 0.3"), "test")
        .unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn empty_terrain_is_rejected() {
    let text = edited(
        "floors = [{ x_m = [-1.5, 6.0], y_m = [-1.5, 1.5] }]",
        "ground_plane = true",
    );
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "terrain",
        line_of(&text, "[terrain]"),
        "empty terrain",
    );
}

#[test]
fn a_start_overlapping_an_obstacle_is_rejected() {
    // A post right where robot 0 stands.
    let text = edited("from_m = [4.0, 1.2, 0.0]", "from_m = [0.0, 0.5, 0.0]");
    let text = text.replace("to_m = [4.0, 1.2, 1.0]", "to_m = [0.0, 0.5, 1.0]");
    let e = rejected(&text);
    // The start is defaulted: the error points at the team table.
    assert_error(
        &e,
        ErrorKind::Invalid,
        "team.start_xy_m",
        line_of(&text, "[team]"),
        "overlaps obstacles[2]",
    );
}

#[test]
fn a_box_turned_inside_out_names_the_axis() {
    let text = edited("max_m = [2.5, 1.4, 1.0]", "max_m = [2.5, 0.7, 1.0]");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "obstacles[0].max_m[1]",
        line_of(&text, "max_m = [2.5, 0.7"),
        "no size",
    );
}

#[test]
fn a_size_field_of_another_shape_is_rejected() {
    let text = edited("center_m = [3.0, -1.0, 1.0]", "min_m = [3.0, -1.0, 1.0]");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "obstacles[1].min_m",
        line_of(&text, "min_m = [3.0"),
        "a sphere has no min_m",
    );
}

#[test]
fn a_hanging_obstacle_that_stands_is_rejected() {
    let text = edited("center_m = [3.0, -1.0, 1.0]", "center_m = [3.0, -1.0, 0.1]");
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "obstacles[1].mount",
        line_of(&text, r#"mount = "hanging""#),
        "hanging, but",
    );
}

#[test]
fn a_missing_field_names_its_table() {
    let text = edited("mass_kg = 5.0\n", "");
    let e = rejected(&text);
    assert_eq!(e.kind, ErrorKind::Schema, "{e}");
    assert_eq!(e.field, "payload", "{e}");
    assert_eq!(e.line, Some(line_of(&text, "[payload]")), "{e}");
    assert!(e.reason.contains("missing field `mass_kg`"), "{e}");
}

#[test]
fn a_wrong_type_names_the_field() {
    let text = edited("time_limit_s = 30.0", r#"time_limit_s = "long""#);
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Schema,
        "time_limit_s",
        line_of(&text, "time_limit_s"),
        "invalid type",
    );
}

#[test]
fn a_syntax_error_gives_its_line() {
    let text = edited("radius_m = 0.2", "radius_m = = 0.2");
    let e = rejected(&text);
    assert_eq!(e.kind, ErrorKind::Syntax, "{e}");
    assert_eq!(e.line, Some(line_of(&text, "= = 0.2")), "{e}");
}

#[test]
fn a_missing_file_is_an_io_error() {
    let e = course::load("no/such/course.toml").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Io);
    assert_eq!(e.file, "no/such/course.toml");
}

#[test]
fn a_height_map_with_the_wrong_number_of_heights_is_rejected() {
    let text = edited(
        "floors = [{ x_m = [-1.5, 6.0], y_m = [-1.5, 1.5] }]",
        "height_map = { origin_m = [-1.5, -1.5], resolution_m = 0.5, nx = 16, ny = 7, heights_m = [0.0, 0.0] }",
    );
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "terrain.height_map.heights_m",
        line_of(&text, "height_map"),
        "has 2 heights, nx·ny = 112",
    );
}

#[test]
fn a_sphere_without_its_radius_points_at_its_table() {
    let text = edited("radius_m = 0.2\n", "");
    let e = rejected(&text);
    assert_eq!(e.kind, ErrorKind::Invalid, "{e}");
    assert_eq!(e.field, "obstacles[1].radius_m", "{e}");
    assert!(e.reason.contains("a sphere needs radius_m"), "{e}");
    // The line of the second obstacle's table (its header or its first key).
    let header = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with("[[obstacles]]"))
        .nth(1)
        .unwrap()
        .0
        + 1;
    let line = e.line.unwrap();
    assert!(
        (header..header + 2).contains(&line),
        "{e}: header at {header}"
    );
}

#[test]
fn a_wrong_type_inside_an_array_of_tables_names_the_element() {
    let text = edited(
        "floors = [{ x_m = [-1.5, 6.0], y_m = [-1.5, 1.5] }]",
        "floors = [{ x_m = [-1.5, 6.0], y_m = [-1.5, 1.5] }, { x_m = 7.0, y_m = [-1.5, 1.5] }]",
    );
    let e = rejected(&text);
    assert_error(
        &e,
        ErrorKind::Schema,
        "terrain.floors[1].x_m",
        line_of(&text, "x_m = 7.0"),
        "invalid type",
    );
}
