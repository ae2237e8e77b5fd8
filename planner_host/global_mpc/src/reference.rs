//! The reference trajectory `x_b^ref` from the user's target and the terrain's height map
//! (paper §III-A): a straight line in x-y at a limited speed, the yaw turning to the target's yaw
//! at a limited rate, and each rod end at the nominal carrying height above the terrain under its
//! robot: the rod rolls where the two robots stand at different heights (the whole rod lifted
//! where the terrain under its middle stands higher than a step between the robots explains),
//! pitch level.
//!
//! Why each robot's own terrain: with the rod level at the carrying height above the highest
//! terrain under the payload and both robots, a team that met a slope or a step at an angle
//! held the robot on the lower ground up by the difference. Turned 0.4 or 0.6 rad off its line
//! on course (e)'s slope and stairs (one robot 0.39 or 0.56 m ahead of the other), ten of eleven
//! such teams fell, a hip, thigh, calf or trunk on the ground; with the rolled rod all eleven
//! got down.
//!
//! The line goes through the corners of the route ([`crate::route`]) when obstacles the team can
//! neither pass under nor over stand in the way: a straight line into such an obstacle left the
//! barriers a local minimum in front of it (the plan stopped there, every update solved). Going
//! under or over an obstacle, and the clearance itself, stay the MPC's job.

use nalgebra::{UnitQuaternion, Vector2, Vector3};
use terrain::HeightMap;

use crate::team::{N_ROBOTS, PayloadState, TeamGeometry};

/// Terrain height `z = h(x, y)` in the world, m.
pub trait TerrainHeight {
    /// Height of the ground at `(x, y)`, m.
    fn height_at(&self, x_m: f64, y_m: f64) -> f64;
}

impl<F: Fn(f64, f64) -> f64> TerrainHeight for F {
    fn height_at(&self, x_m: f64, y_m: f64) -> f64 {
        self(x_m, y_m)
    }
}

/// Flat ground at a fixed height, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatGround(pub f64);

impl TerrainHeight for FlatGround {
    fn height_at(&self, _x_m: f64, _y_m: f64) -> f64 {
        self.0
    }
}

/// A terrain map read by the global MPC: the height of the cell that contains `(x, y)`, piecewise
/// constant like the stepping-stone maps it is rasterised from (the robot-height rows neglect the
/// slope). Outside the map, the nearest edge cell's height: the reference looks up to a rod length
/// beyond the payload, so the map's border extends outwards rather than ending in a cliff. An
/// unknown cell (NaN) answers NaN, which the reference cannot follow: give the gaps a height
/// (`HeightMap::from_boxes(.., Some(ground))`) for the global MPC.
///
/// [`HeightMap::height_at`] (bilinear between cell centres, `None` outside) gives the same height
/// at every cell centre. The inherent method shadows this one, so call it as
/// `TerrainHeight::height_at(&map, x, y)`.
impl TerrainHeight for HeightMap {
    fn height_at(&self, x_m: f64, y_m: f64) -> f64 {
        let (ix, iy) = self.nearest_cell(&Vector2::new(x_m, y_m));
        self.cell_height(ix, iy)
    }
}

/// The user's target: where the payload's middle should end up and facing which way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Target x-y of the payload, m.
    pub position_xy: Vector2<f64>,
    /// Target yaw of the payload frame, rad.
    pub yaw_rad: f64,
}

/// Shape of the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSettings {
    /// Payload height above the terrain while carrying, m.
    pub nominal_height_m: f64,
    /// Speed limit along the line, m/s (the authors use about 0.3 m/s).
    pub max_speed_mps: f64,
    /// Yaw rate limit, rad/s.
    pub max_yaw_rate_radps: f64,
}

impl Default for ReferenceSettings {
    fn default() -> Self {
        Self {
            nominal_height_m: 0.30,
            max_speed_mps: 0.3,
            max_yaw_rate_radps: 0.3,
        }
    }
}

/// Wraps an angle to `(−π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

/// Yaw of `q` (rotation of the payload's x axis about world z), rad.
pub fn yaw_of(q: &UnitQuaternion<f64>) -> f64 {
    let x = q * Vector3::x();
    if x.x.abs() + x.y.abs() < 1e-9 {
        // x axis vertical: the y axis is [−sin ψ, cos ψ] in the horizontal plane.
        let y = q * Vector3::y();
        return (-y.x).atan2(y.y);
    }
    x.y.atan2(x.x)
}

/// Fills `out[k]` (node `k` at `k·dt_s` after the start) with the reference from `start` to
/// `target`. Velocities are the finite differences of the positions (zero at the last node), so
/// the reference is consistent with `ṗ = v`.
pub fn build_reference(
    start: &PayloadState,
    target: &Target,
    terrain: &dyn TerrainHeight,
    geometry: &TeamGeometry,
    settings: &ReferenceSettings,
    dt_s: f64,
    out: &mut [PayloadState],
) {
    build_reference_along(start, &[], target, terrain, geometry, settings, dt_s, out);
}

/// [`build_reference`] along the polyline from `start` through the points `via` to `target`
/// instead of the straight line (the route around obstacles, [`crate::route`]): the same speed
/// limit along the polyline's arc length, the same yaw, heights and velocities.
#[allow(clippy::too_many_arguments)]
pub fn build_reference_along(
    start: &PayloadState,
    via: &[Vector2<f64>],
    target: &Target,
    terrain: &dyn TerrainHeight,
    geometry: &TeamGeometry,
    settings: &ReferenceSettings,
    dt_s: f64,
    out: &mut [PayloadState],
) {
    let start_xy = start.p.xy();
    // Corner i of the polyline: the start, the points via, the target.
    let corner = |i: usize| match i {
        0 => start_xy,
        i if i <= via.len() => via[i - 1],
        _ => target.position_xy,
    };
    let corners = via.len() + 2;
    let distance: f64 = (1..corners)
        .map(|i| (corner(i) - corner(i - 1)).norm())
        .sum();
    let at = |s: f64| {
        let mut left = s;
        for i in 1..corners {
            let (a, b) = (corner(i - 1), corner(i));
            let len = (b - a).norm();
            if left <= len && len > 1e-12 {
                return a + (b - a) * (left / len);
            }
            left -= len;
        }
        target.position_xy
    };
    let yaw0 = yaw_of(&start.q);
    let yaw_error = wrap_angle(target.yaw_rad - yaw0);
    let n = out.len();
    for (k, node) in out.iter_mut().enumerate() {
        let t = k as f64 * dt_s;
        let travelled = (settings.max_speed_mps * t).min(distance);
        let xy = if travelled >= distance {
            target.position_xy
        } else {
            at(travelled)
        };
        let turned = (settings.max_yaw_rate_radps * t).min(yaw_error.abs()) * yaw_error.signum();
        let yaw = yaw0 + turned;
        let level = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        // The terrain under each robot with the rod level (a rolled rod's ends come in by
        // 1 − cos(roll) of their distance: 2.5 mm for a 1 m rod over a 0.1 m step).
        let on_ground = Vector3::new(xy.x, xy.y, 0.0);
        let under_robot: [f64; N_ROBOTS] = core::array::from_fn(|robot| {
            let r = geometry.robot_position(&on_ground, &level, robot);
            terrain.height_at(r.x, r.y)
        });
        let (z, roll) = rod_height_and_roll(
            terrain.height_at(xy.x, xy.y),
            under_robot,
            geometry.rod_length_m,
        );
        *node = PayloadState::at_rest(
            Vector3::new(xy.x, xy.y, z + settings.nominal_height_m),
            UnitQuaternion::from_euler_angles(roll, 0.0, yaw),
        );
    }
    for k in 0..n.saturating_sub(1) {
        out[k].v = (out[k + 1].p - out[k].p) / dt_s;
        // Body-frame, as `PayloadState::omega`: the rotation from one node to the next.
        out[k].omega = (out[k].q.inverse() * out[k + 1].q).scaled_axis() / dt_s;
    }
}

/// The largest height difference between the two rod ends the reference asks for, as a fraction
/// of the rod's length (the sine of the rod's roll): 0.5, a 30° rod. Terrain that differs more
/// under the two robots is beyond what the team walks; the bound keeps the roll defined.
const MAX_ROD_END_RISE: f64 = 0.5;

/// The height of the rod's middle above which the carrying height is added, m, and the rod's
/// roll, rad (robot 0's end, at the payload frame's `+y`, up for a positive roll): each end over
/// the terrain under its robot, `under_robot`, unless the terrain under the middle,
/// `under_payload`, stands higher than a step between the robots explains.
pub(crate) fn rod_height_and_roll(
    under_payload: f64,
    under_robot: [f64; N_ROBOTS],
    rod_length_m: f64,
) -> (f64, f64) {
    // Unknown terrain under a robot (NaN) reads as the terrain under the payload.
    let [end_0, end_1] = under_robot.map(|g| if g.is_finite() { g } else { under_payload });
    // A rod of no length (both robots at one point) has no roll to give.
    let rise = if rod_length_m > 0.0 {
        ((end_0 - end_1) / rod_length_m).clamp(-MAX_ROD_END_RISE, MAX_ROD_END_RISE)
    } else {
        0.0
    };
    // The middle over the terrain under it as the ends are over theirs, less half their
    // difference: a step between the two robots (the middle over either side of it) leaves the
    // rod straight between its ends, a bump under the middle alone lifts the whole rod.
    let middle = 0.5 * (end_0 + end_1);
    let lowest_middle = under_payload - 0.5 * (end_0 - end_1).abs();
    (middle.max(lowest_middle), rise.asin())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_respects_speed_limit_and_terrain() {
        let geometry = TeamGeometry::symmetric(1.0, 0.0);
        // A 0.2 m step up for x > 1 m.
        let terrain = |x: f64, _y: f64| if x > 1.0 { 0.2 } else { 0.0 };
        let start = PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.3), UnitQuaternion::identity());
        let target = Target {
            position_xy: Vector2::new(3.0, 0.0),
            yaw_rad: 0.0,
        };
        let settings = ReferenceSettings::default();
        let mut out = vec![start; 51];
        build_reference(
            &start, &target, &terrain, &geometry, &settings, 0.1, &mut out,
        );
        for w in out.windows(2) {
            let speed = (w[1].p.xy() - w[0].p.xy()).norm() / 0.1;
            assert!(speed <= settings.max_speed_mps + 1e-9);
        }
        for node in &out {
            let ground = terrain(node.p.x, node.p.y);
            assert!(node.p.z >= ground + settings.nominal_height_m - 1e-12);
        }
        assert!((out[50].p.x - 1.5).abs() < 1e-9, "5 s at 0.3 m/s");
        assert!((out[50].p.z - 0.5).abs() < 1e-12);
        assert!((out[10].v.x - 0.3).abs() < 1e-9);
    }

    /// A team walking along its rod (yaw −90°: robot 0 in front) down a 0.09 m step at x = 1: the
    /// rod rolls so that each end stays at the carrying height above the ground under its own
    /// robot, and the angular velocity is the one of the orientations.
    #[test]
    fn each_rod_end_is_carried_above_the_ground_under_its_robot() {
        let geometry = TeamGeometry::symmetric(1.0, 0.1);
        let terrain = |x: f64, _y: f64| if x > 1.0 { 0.0 } else { 0.09 };
        let yaw = -std::f64::consts::FRAC_PI_2;
        let start = PayloadState::at_rest(
            Vector3::new(0.0, 0.0, 0.39),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        );
        let target = Target {
            position_xy: Vector2::new(3.0, 0.0),
            yaw_rad: yaw,
        };
        let settings = ReferenceSettings::default();
        let dt = 0.1;
        let mut out = vec![start; 51];
        build_reference(
            &start, &target, &terrain, &geometry, &settings, dt, &mut out,
        );
        let mut rolled = 0;
        for node in &out {
            // The ground is read where the end would be with the rod level (a rolled rod's ends
            // come in by 1 − cos(roll): 2 mm here, enough to cross the edge in the test).
            let level = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_of(&node.q));
            for robot in 0..N_ROBOTS {
                let end = node.p + node.q * geometry.rod_end_in_payload(robot);
                let under = node.p + level * geometry.rod_end_in_payload(robot);
                let ground = terrain(under.x, under.y);
                assert!(
                    (end.z - ground - settings.nominal_height_m).abs() < 1e-9,
                    "robot {robot} at x = {:.3}: end {:.4} over ground {ground}",
                    end.x,
                    end.z
                );
            }
            rolled += usize::from(node.q.euler_angles().0.abs() > 0.05);
        }
        // The front robot (0.5 m ahead) is down once the middle passes x = 0.5 m, the rear one
        // not before x = 1.5 m, the end of 5 s at 0.3 m/s: 34 nodes with a robot on each level.
        assert_eq!(rolled, 34);
        for k in 0..50 {
            let predicted = out[k].q * UnitQuaternion::from_scaled_axis(out[k].omega * dt);
            assert!(predicted.angle_to(&out[k + 1].q) < 1e-9, "node {k}");
        }
        // Level ground under both robots: the rod level, the middle at the carrying height.
        assert_eq!(rod_height_and_roll(0.2, [0.2, 0.2], 1.0), (0.2, 0.0));
        // The middle over a bump: both ends up with it; over a step between the robots, on
        // either side of it: straight between the ends.
        assert_eq!(rod_height_and_roll(0.3, [0.2, 0.2], 1.0), (0.3, 0.0));
        for under_payload in [0.0, 0.1] {
            let (z, roll) = rod_height_and_roll(under_payload, [0.1, 0.0], 1.0);
            assert!((z - 0.05).abs() < 1e-15 && (roll - 0.1f64.asin()).abs() < 1e-15);
        }
        // Unknown ground under a robot: the payload's; a rod of no length: level.
        assert_eq!(rod_height_and_roll(0.2, [f64::NAN, 0.2], 1.0), (0.2, 0.0));
        assert_eq!(rod_height_and_roll(0.2, [0.2, 0.2], 0.0), (0.2, 0.0));
    }

    #[test]
    fn reference_stops_at_the_target_and_turns_at_the_rate_limit() {
        let geometry = TeamGeometry::symmetric(1.0, 0.0);
        let start = PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.3), UnitQuaternion::identity());
        let target = Target {
            position_xy: Vector2::new(0.5, 0.0),
            yaw_rad: 1.0,
        };
        let mut out = vec![start; 51];
        build_reference(
            &start,
            &target,
            &FlatGround(0.0),
            &geometry,
            &ReferenceSettings::default(),
            0.1,
            &mut out,
        );
        assert!((out[50].p.x - 0.5).abs() < 1e-12);
        assert!(out[50].v.norm() < 1e-12);
        assert!((yaw_of(&out[10].q) - 0.3).abs() < 1e-9);
        assert!((yaw_of(&out[50].q) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn height_map_lookup_is_the_containing_cell_and_the_nearest_edge_cell_outside() {
        // 4 × 4 cells of 0.5 m whose squares tile [−1, 1]² (centre of cell (0, 0) at −0.75).
        let map = HeightMap::new(
            Vector2::new(-0.75, -0.75),
            0.5,
            4,
            4,
            (0..16).map(f64::from).collect(),
        )
        .unwrap();
        let h = |x, y| TerrainHeight::height_at(&map, x, y);
        assert_eq!(h(-0.9, -0.9), 0.0);
        assert_eq!(h(0.1, -0.9), 2.0);
        assert_eq!(h(0.1, 0.6), 14.0);
        assert_eq!(h(50.0, 50.0), 15.0);
        // At the map's edges and past them in each direction: the edge cell.
        assert_eq!(h(-1.0, -1.0), 0.0);
        assert_eq!(h(0.99, 0.99), 15.0);
        assert_eq!(h(-7.0, 0.1), 8.0);
        assert_eq!(h(0.1, -7.0), 2.0);
        assert_eq!(h(7.0, 0.1), 11.0);
        // Both lookups of the one map agree at every cell centre.
        for iy in 0..4 {
            for ix in 0..4 {
                let c = map.cell_center(ix, iy);
                assert_eq!(Some(h(c.x, c.y)), map.height_at(&c), "cell ({ix}, {iy})");
            }
        }
        assert!(matches!(
            HeightMap::new(Vector2::zeros(), 0.5, 2, 2, vec![0.0; 3]),
            Err(terrain::TerrainError::LengthMismatch { .. })
        ));
        assert!(matches!(
            HeightMap::new(Vector2::zeros(), 0.0, 2, 2, vec![0.0; 4]),
            Err(terrain::TerrainError::InvalidResolution(_))
        ));
    }
}
