//! The base's reference attitude follows the ground under its feet (issue 16, the stairs of
//! course (e)): level on level ground, exactly; pitched with a staircase; rolled with a side step.

use local_mpc::planner::ground_attitude;
use nalgebra::Vector3;
use terrain::{SafeRegions, TerrainBox};

/// Nominal feet of a Go1-sized robot, base frame (m): FR, FL, RR, RL.
const HIPS: [[f64; 2]; 4] = [[0.19, -0.13], [0.19, 0.13], [-0.19, -0.13], [-0.19, 0.13]];

fn hips() -> [Vector3<f64>; 4] {
    HIPS.map(|[x, y]| Vector3::new(x, y, 0.0))
}

/// Safe ground of box tops, each `(x, y, top z)` (m).
fn regions(tops: &[([f64; 2], [f64; 2], f64)]) -> SafeRegions {
    let boxes: Vec<TerrainBox> = tops
        .iter()
        .map(|&(x, y, z)| TerrainBox::from_bounds(x[0], x[1], y[0], y[1], z - 0.1, z))
        .collect();
    SafeRegions::from_boxes(&boxes, 0.0).unwrap()
}

#[test]
fn level_ground_and_stones_give_exactly_level() {
    // Stones with gaps at the feet: every foot reads the stones' height.
    let stones = regions(&[
        ([-1.0, -0.25], [-1.0, 1.0], 0.0),
        ([-0.1, 0.1], [-1.0, 1.0], 0.0),
        ([0.25, 1.0], [-1.0, 1.0], 0.0),
    ]);
    for yaw in [0.0, 0.3, -2.0] {
        let a = ground_attitude(&stones, &hips(), &Vector3::new(0.0, 0.0, 0.3), yaw);
        assert_eq!(a, [0.0, 0.0], "yaw {yaw}");
    }
}

#[test]
fn going_down_stairs_pitches_the_nose_down() {
    // A landing at 0.27 m, a tread at 0.18 m from x = 5: hind feet up, front feet down.
    let stairs = regions(&[
        ([3.5, 5.0], [-1.5, 1.5], 0.27),
        ([5.0, 5.3], [-1.5, 1.5], 0.18),
    ]);
    let p = Vector3::new(5.05, 0.0, 0.5);
    let [roll, pitch] = ground_attitude(&stairs, &hips(), &p, 0.0);
    assert!(roll.abs() < 1e-12, "{roll}");
    assert!((pitch - (0.09f64).atan2(0.38)).abs() < 1e-12, "{pitch}");
    // Walking back up the same stairs (turned round): nose up.
    let [_, up] = ground_attitude(&stairs, &hips(), &p, core::f64::consts::PI);
    assert!((up + pitch).abs() < 1e-12, "{up}");
}

#[test]
fn a_side_step_rolls_the_high_side_up() {
    // Left feet (y > 0) on a kerb 0.1 m up.
    let kerb = regions(&[
        ([-1.0, 1.0], [-1.0, 0.0], 0.0),
        ([-1.0, 1.0], [0.0, 1.0], 0.1),
    ]);
    let [roll, pitch] = ground_attitude(&kerb, &hips(), &Vector3::new(0.0, 0.0, 0.3), 0.0);
    assert!(pitch.abs() < 1e-12, "{pitch}");
    assert!((roll - (0.1f64).atan2(0.26)).abs() < 1e-12, "{roll}");
}

#[test]
fn no_regions_give_level() {
    let none = regions(&[]);
    let a = ground_attitude(&none, &hips(), &Vector3::new(0.0, 0.0, 0.3), 0.0);
    assert_eq!(a, [0.0, 0.0]);
}
