//! A course's safe regions are the walking surfaces the team can reach from its start: a
//! height map's gap floors and obstacle tops segment into planes too, and must not become
//! footholds (issue 16).

use course::Course;
use nalgebra::Vector2;

/// A 0.05 m grid over 4 × 2 m: floor at z = 0 with two 0.3 m gaps whose floor is 0.6 m down,
/// and a block 1.5 m tall in one corner.
fn course_text() -> String {
    let (nx, ny, res) = (80usize, 40usize, 0.05);
    let heights: Vec<String> = (0..nx * ny)
        .map(|k| {
            let (x, y) = ((k % nx) as f64 * res - 0.5, (k / nx) as f64 * res - 1.0);
            let z = if x > 2.8 && y > 0.4 {
                1.5
            } else if (1.0..1.3).contains(&x) || (2.0..2.3).contains(&x) {
                -0.6
            } else {
                0.0
            };
            format!("{z:.1}")
        })
        .collect();
    format!(
        r#"name = "grid with gaps and a block"
time_limit_s = 10.0

[terrain.height_map]
origin_m = [-0.5, -1.0]
resolution_m = {res}
nx = {nx}
ny = {ny}
heights_m = [{}]

[team]
robots = ["go1", "go1"]
start_xy_m = [0.2, -0.3]
rod = {{ length_m = 1.0, mass_kg = 1.0 }}

[payload]
mass_kg = 5.0

[target]
goal_xy_m = [2.6, -0.3]
"#,
        heights.join(", ")
    )
}

#[test]
fn a_height_maps_gap_floors_and_block_top_are_no_safe_region() {
    let course = Course::from_toml(&course_text(), "grid").unwrap_or_else(|e| panic!("{e}"));
    let terrain = course.planner_terrain();
    let regions = terrain.safe_regions(0.05).unwrap();
    let heights: Vec<f64> = regions
        .regions()
        .iter()
        .map(|r| r.height_at(&r.boundary[0]))
        .collect();
    assert!(heights.iter().all(|z| z.abs() < 1e-3), "{heights:?}");
    // The floors between and after the gaps are there: the team can walk to its goal.
    for x in [0.2, 1.6, 2.6] {
        assert!(
            regions
                .regions()
                .iter()
                .any(|r| r.contains(&Vector2::new(x, -0.3), 0.0)),
            "no region at x = {x}"
        );
    }
}
