//! Robot kinds and their numbers, taken from the firmware's `quad_model`.
//!
//! The simulator must simulate the same robot the controller models (masses, inertias, joint
//! placements, limits, collision shapes), so it reads `quad_model`'s URDF-shaped description
//! instead of keeping its own copy of Unitree's numbers.

use crate::scenario::RobotSpec;
use quad_model::description::{Geometry, RobotDescription};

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
/// width hold the trunk's collision box and the feet (spheres included) of the standing pose;
/// the height is the trunk box's, twice its reach above the base (the legs below are inside the
/// width and length). What the global MPC's collision spheres of a robot cover.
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
}
