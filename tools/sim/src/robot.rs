//! Robot kinds and their numbers, taken from the firmware's `quad_model`.
//!
//! The simulator must simulate the same robot the controller models (masses, inertias, joint
//! placements, limits, collision shapes), so it reads `quad_model`'s URDF-shaped description
//! instead of keeping its own copy of Unitree's numbers.

use crate::scenario::RobotSpec;
use nalgebra::Vector3;
use quad_model::description::{Geometry, RobotDescription};
use quad_model::spatial::rpy_to_matrix;

/// Which Unitree robot: the firmware model's kind, one definition for every crate.
pub use quad_model::RobotKind;

/// The firmware's URDF-shaped description of a robot kind.
pub fn description(kind: RobotKind) -> &'static RobotDescription {
    // Every kind has a built-in description; `None` would be a quad_model bug caught by tests.
    match quad_model::Model::built_in_description(kind.name()) {
        Some(d) => d,
        None => panic!("quad_model has no built-in description for {}", kind.name()),
    }
}

/// Half height of the trunk's collision box (m): the rod is joined on top of the trunk.
pub fn trunk_half_height(desc: &RobotDescription) -> f64 {
    desc.links
        .iter()
        .filter(|l| l.body == 0)
        .flat_map(|l| l.collision.iter())
        .find_map(|c| match c.geometry {
            Geometry::Box { size } => Some(size[2] / 2.0 + c.origin.xyz[2]),
            _ => None,
        })
        .unwrap_or(0.05)
}

/// The box a robot of `kind` fills around its base while standing `base_height_m` above its
/// feet: `[length along x, width along y, height along z]`, m, centred on the base. Length and
/// width hold the trunk's collision box, the hip housings (the collision shapes riding on the
/// hip bodies, which sit at the trunk's corners and reach 2.6 cm in front of an A1's or a Go1's
/// feet) and the feet (spheres included) of the standing pose; the height is the trunk box's,
/// twice its reach above the base (the legs below are inside the width and length). What the
/// global MPC's collision spheres of a robot cover.
pub fn body_box(kind: RobotKind, base_height_m: f64) -> [f64; 3] {
    let desc = description(kind);
    let model = kind.model();
    let mut data = quad_model::Data::new(&model);
    let q = model.standing_configuration(base_height_m);
    quad_model::forward_kinematics(&model, &mut data, &q);
    let r = model.foot_radius();
    let mut half = [0.0f64; 3];
    for c in desc
        .links
        .iter()
        .filter(|l| l.body == 0)
        .flat_map(|l| l.collision.iter())
    {
        if let Geometry::Box { size } = c.geometry {
            for (a, h) in half.iter_mut().enumerate() {
                *h = h.max(c.origin.xyz[a].abs() + size[a] / 2.0);
            }
        }
    }
    // The hip bodies (`1 + 3·leg`): each shape's axis-aligned extent at the standing pose.
    for link in desc.links.iter().filter(|l| l.body % 3 == 1) {
        let (mut p, mut rot) = (data.o_p_body[link.body], data.o_r_body[link.body]);
        for origin in link.chain {
            p += rot * Vector3::from(origin.xyz);
            rot *= rpy_to_matrix(&origin.rpy);
        }
        for c in link.collision {
            let centre = p + rot * Vector3::from(c.origin.xyz) - Vector3::new(q[0], q[1], q[2]);
            let r_c = rot * rpy_to_matrix(&c.origin.rpy);
            for a in 0..2 {
                let reach = match c.geometry {
                    Geometry::Box { size } => {
                        (0..3).map(|k| r_c[(a, k)].abs() * size[k] / 2.0).sum()
                    }
                    // A cylinder along its z axis: half its length along the axis, its radius
                    // across it.
                    Geometry::Cylinder { radius, length } => {
                        let along = r_c[(a, 2)].abs();
                        along * length / 2.0 + radius * (1.0 - along * along).max(0.0).sqrt()
                    }
                    Geometry::Sphere { radius } => radius,
                };
                half[a] = half[a].max(centre[a].abs() + reach);
            }
        }
    }
    for foot in &data.foot_position {
        half[0] = half[0].max((foot.x - q[0]).abs() + r);
        half[1] = half[1].max((foot.y - q[1]).abs() + r);
    }
    half.map(|h| 2.0 * h)
}

/// A robot standing with its base at `base_position` (level, yaw 0), joints at the model's
/// standing configuration for that height, rod anchor on top of the trunk.
pub fn standing_spec(kind: RobotKind, base_position: [f64; 3]) -> RobotSpec {
    let model = kind.model();
    let q = model.standing_configuration(base_position[2]);
    let mut joints = [0.0; 12];
    for (j, x) in joints.iter_mut().enumerate() {
        *x = q[7 + j];
    }
    RobotSpec {
        kind,
        base_position,
        joint_positions: joints,
        rod_anchor_in_base: [0.0, 0.0, trunk_half_height(description(kind))],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_body_box_holds_the_trunk_and_the_standing_feet() {
        for kind in RobotKind::ALL {
            let [l, w, h] = body_box(kind, 0.3);
            println!("{}: {l:.3} × {w:.3} × {h:.3}", kind.name());
            // Longer than wide (the feet stand under the hips, outside the trunk's width).
            assert!(
                l > w && w > 0.2 && w < 0.5 && h > 0.05 && h < 0.2,
                "{kind:?}"
            );
        }
        let [l, ..] = body_box(RobotKind::Aliengo, 0.35);
        assert!(l > body_box(RobotKind::Go1, 0.28)[0]);
    }

    #[test]
    fn a_body_box_reaches_the_front_of_the_hip_housings() {
        // The front hips' cylinders (radius 0.046 m about an axis along y, centred on the hip
        // joint) stand 2.6 cm in front of the feet of an A1 and a Go1: an A1 pair under the
        // hanging box of course (b) touched it with one while the box held only trunk and feet.
        for (kind, hip_x_m) in [(RobotKind::A1, 0.1805), (RobotKind::Go1, 0.1881)] {
            let [l, ..] = body_box(kind, 0.28);
            assert!((l / 2.0 - (hip_x_m + 0.046)).abs() < 1e-9, "{kind:?}: {l}");
        }
    }
}
