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
