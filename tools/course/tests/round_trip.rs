//! Every section survives a write and a read back, with every optional field given; the shipped
//! files too; and FORMAT.md documents every key.

use course::Course;

/// Every field of every section, none at its default.
const FULL: &str = r#"name = "every field"
time_limit_s = 42.5
sensors = "ideal"

[terrain]
ground_plane = true
floors = [
    { x_m = [-2.0, 1.0], y_m = [-2.0, 2.0], top_z_m = 0.01, thickness_m = 0.2 },
    { x_m = [4.7, 6.0], y_m = [-1.5, 1.5], top_z_m = 0.28 },
]
stones = [{ x_m = [1.2, 1.6], y_m = [-1.0, 1.0], top_z_m = 0.02, bottom_z_m = -0.5 }]
bar_rows = [{ x_start_m = 1.8, count = 2, width_m = 0.4, gap_m = 0.1, y_m = [-1.5, 1.5], top_z_m = 0.03, drop_m = 0.5 }]
slopes = [{ x_m = [2.8, 3.8], y_m = [-1.5, 1.5], z_m = [0.03, 0.13], thickness_m = 0.15 }]
stairs = [{ x_start_m = 3.8, steps = 3, tread_m = 0.3, rise_m = 0.05, y_m = [-1.5, 1.5], base_z_m = 0.13 }]
pits = [{ x_m = [-3.0, 6.0], y_m = [-3.0, 3.0], top_z_m = -0.55, thickness_m = 0.05 }]

[[obstacles]]
name = "box"
shape = "box"
mount = "hanging"
min_m = [0.5, 1.2, 0.6]
max_m = [0.8, 1.9, 0.9]

[[obstacles]]
name = "ball"
shape = "sphere"
mount = "standing"
center_m = [-1.5, -1.6, 0.2]
radius_m = 0.25

[[obstacles]]
name = "post"
shape = "bar"
mount = "standing"
from_m = [-1.5, 1.7, 0.0]
to_m = [-1.5, 1.7, 0.8]
radius_m = 0.04

[team]
robots = ["a1", "aliengo"]
start_xy_m = [-0.5, 0.1]
rod = { length_m = 0.9, mass_kg = 1.2, radius_m = 0.025, attachment_offsets_m = [[0.0, 0.0, -0.06], [0.01, 0.0, -0.07]] }

[payload]
mass_kg = 6.0
half_extents_m = [0.12, 0.1, 0.06]
drop_m = 0.1
inertia_kgm2 = [0.05, 0.06, 0.07]
assumed = { mass_kg = 4.5, inertia_kgm2 = [0.04, 0.05, 0.06] }

[disturbance]
min_n = [-5.0, -6.0, -7.0]
max_n = [5.0, 6.0, 8.0]
period_s = 0.25
seed = 99

[target]
goal_xy_m = [5.0, 0.2]
goal_yaw_rad = 0.3
waypoints_xy_m = [[1.0, 0.0], [3.0, 0.1]]
tolerance_m = 0.15

[controller]
base_height_m = 0.3
walking_speed_mps = 0.25
foothold_margin_m = 0.05
"#;

/// A height-map course: a 12 × 7 grid, flat with a raised square.
fn height_map_course() -> String {
    let (nx, ny) = (12, 7);
    let heights: Vec<String> = (0..nx * ny)
        .map(|k| {
            let (ix, iy) = (k % nx, k / nx);
            if (5..8).contains(&ix) && (2..5).contains(&iy) {
                "0.1".to_string()
            } else {
                "0.0".to_string()
            }
        })
        .collect();
    format!(
        r#"name = "grid"
time_limit_s = 10.0

[terrain.height_map]
origin_m = [-1.25, -1.5]
resolution_m = 0.5
nx = {nx}
ny = {ny}
heights_m = [{}]
bottom_z_m = -0.2

[team]
robots = ["go1", "go1"]
rod = {{ length_m = 1.0, mass_kg = 1.0 }}

[payload]
mass_kg = 5.0

[target]
goal_xy_m = [3.5, 0.0]
"#,
        heights.join(", ")
    )
}

fn round_trip(c: &Course) -> Course {
    let text = c.to_toml().unwrap();
    Course::from_toml(&text, "written").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

#[test]
fn every_section_survives_a_write_and_a_read() {
    let a = Course::from_toml(FULL, "full").unwrap_or_else(|e| panic!("{e}"));
    let b = round_trip(&a);
    let (a, b) = (a.spec(), b.spec());
    assert_eq!(a.name, b.name);
    assert_eq!(a.time_limit_s, b.time_limit_s);
    assert_eq!(a.sensors, b.sensors);
    assert_eq!(a.terrain, b.terrain);
    assert_eq!(a.obstacles, b.obstacles);
    assert_eq!(a.team, b.team);
    assert_eq!(a.payload, b.payload);
    assert_eq!(a.disturbance, b.disturbance);
    assert_eq!(a.target, b.target);
    assert_eq!(a.controller, b.controller);
    assert_eq!(a, b);
    // Nothing was at its default, so nothing was left out.
    assert_eq!(b.terrain.stairs[0].base_z_m, 0.13);
    assert_eq!(b.disturbance.seed, 99);
}

#[test]
fn the_full_course_builds_its_world_and_its_regions() {
    let c = Course::from_toml(FULL, "full").unwrap();
    let scn = c.scenario();
    assert_eq!(scn.seed, 99);
    assert!(scn.ground_plane);
    assert_eq!(
        scn.team.unwrap().payload.inertia_kgm2,
        Some([0.05, 0.06, 0.07])
    );
    // Two robots of different kinds with their own offsets: the rod ends are level and 0.9 m
    // apart along −y.
    let a0 = [
        scn.robots[0].base_position[2] + scn.robots[0].rod_anchor_in_base[2],
        scn.robots[1].base_position[2] + scn.robots[1].rod_anchor_in_base[2],
    ];
    assert!((a0[0] - a0[1]).abs() < 1e-12);
    sim::World::new(scn).unwrap();
    let regions = c
        .planner_terrain()
        .safe_regions(c.foothold_margin_m())
        .unwrap();
    assert!(!regions.is_empty());
    assert_eq!(c.walking_speed_mps(), 0.25);
    let inertia = c.assumed_team_inertia();
    assert!((inertia.mass_kg - 5.7).abs() < 1e-12);
}

#[test]
fn a_height_map_course_round_trips_and_its_world_and_regions_build() {
    let text = height_map_course();
    let a = Course::from_toml(&text, "grid").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(round_trip(&a), a);
    let scn = a.scenario();
    assert_eq!(scn.terrain.len(), 12 * 7);
    sim::World::new(scn).unwrap();
    let regions = a.planner_terrain().safe_regions(0.02).unwrap();
    assert!(!regions.is_empty());
    // The raised square is 0.1 m up in the planners' map.
    assert!((a.walkable_height_at([1.25, 0.0]).unwrap() - 0.1).abs() < 1e-12);
}

#[test]
fn the_shipped_files_round_trip() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for e in std::fs::read_dir(dir).unwrap() {
        let c = course::load(e.unwrap().path()).unwrap();
        assert_eq!(round_trip(&c), c);
    }
}

/// Every key a file can hold, from the full course and the height map.
fn keys_of(table: &toml::Table, out: &mut Vec<String>) {
    for (k, v) in table {
        out.push(k.clone());
        match v {
            toml::Value::Table(t) => keys_of(t, out),
            toml::Value::Array(a) => {
                for item in a {
                    if let toml::Value::Table(t) = item {
                        keys_of(t, out);
                    }
                }
            }
            _ => {}
        }
    }
}

#[test]
fn format_md_documents_every_key() {
    let doc =
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("FORMAT.md"))
            .unwrap();
    let mut keys = Vec::new();
    for text in [FULL.to_string(), height_map_course()] {
        keys_of(&text.parse::<toml::Table>().unwrap(), &mut keys);
    }
    // `force_n` is the alternative to min_n/max_n, not in the full file.
    keys.push("force_n".into());
    for k in keys {
        // A key is documented as `key`, a table by its header (`[team.rod]`, `[[obstacles]]`).
        let documented = doc.contains(&format!("`{k}`"))
            || doc.contains(&format!("[{k}]`"))
            || doc.contains(&format!("[{k}]]`"))
            || doc.contains(&format!(".{k}]`"));
        assert!(documented, "FORMAT.md does not document `{k}`");
    }
}
