//! Built-in parameter sets, so the firmware needs no files.
//!
//! Each robot's file holds Unitree's URDF records verbatim (see its header for the exact source);
//! they are merged into bodies by the same code as the URDF loader, and tests check that each
//! built-in equals the model loaded from its URDF in `firmware/model/urdf/` (A1 and Go1: copies of
//! example-robot-data; Aliengo: written from these records by `export_urdf`, see the README there).
//!
//! Position limits are replaced by Unitree's legged_sdk software limits (what the robot's
//! PositionProtect enforces); velocity and torque limits stay the URDF's:
//!
//! | robot | hip (rad) | thigh (rad) | calf (rad) | τ max hip/thigh/calf (N·m) | q̇ max (rad/s) |
//! |---|---|---|---|---|---|
//! | Go1 | ±1.047 | −0.663..2.966 | −2.721..−0.837 | 23.7 / 23.7 / 35.55 | 30.1 / 30.1 / 20.06 |
//! | A1 | ±0.802 | −1.05..4.19 | −2.7..−0.916 | 33.5 | 21 |
//! | Aliengo | −0.873..1.047 | −0.524..3.927 | −2.775..−0.611 | 35.278 / 35.278 / 44.4 | 20 / 20 / 15.89 |

//!
//! # Armature (reflected rotor inertia)
//!
//! Each joint is driven through a gearbox by a motor whose rotor spins `N` times as fast as the
//! joint, so the joint sees the rotor's inertia about its axis times `N²` on top of the links
//! ([`Model::armature`]). The URDFs carry each rotor as a link fixed to the parent body, which
//! counts its mass and its inertia at the parent's speed but not its spin; the armature is
//! derived here from those very records: `I_rotor` = the rotor link's inertia about its joint's
//! axis, times the gear ratio squared (hip and thigh 6.33, calf 9.33, [`GEAR_RATIO`]).
//!
//! | robot | `I_rotor` hip/thigh, calf (kg·m²) | armature hip/thigh, calf (kg·m²) | rotor numbers from |
//! |---|---|---|---|
//! | Go1 | 1.11842e-4, 1.11842e-4 | 4.4814e-3, 9.7357e-3 | Go1 URDF `*_rotor` links |
//! | A1 | 1.11842e-4, 1.11842e-4 | 4.4814e-3, 9.7357e-3 | Go1's: A1's URDF has no rotor links |
//! | Aliengo | 1.38702e-4, 1.33031e-4 | 5.5576e-3, 1.15802e-2 | Aliengo URDF `*_rotor` links |
//!
//! The gear ratios are Go1's as the project has them (6.33 : 1 at hip and thigh, 9.33 : 1 at the
//! calf; some Go1 models round them to 6 and 9). A1 and Aliengo use them as well: no source at
//! hand states theirs, so their armature is an estimate of the right order, not a measured
//! figure. Replace it with [`Model::set_armature`] when a robot's drives are identified.

mod a1;
mod aliengo;
mod go1;

use crate::description::RobotDescription;
use crate::model::{JointLimits, Model, compose};
use crate::spatial::rpy_to_matrix;
use nalgebra::{Matrix3, Vector3};

/// Gear ratio (rotor turns per joint turn) of the hip, thigh and calf drives; see the module
/// docs for which robots it is measured on.
pub(crate) const GEAR_RATIO: [f64; 3] = [6.33, 6.33, 9.33];

/// Inertia (kg·m²) of joint `j`'s rotor about the joint axis, from the rotor link the URDF
/// fixes to the joint's parent body (`{leg}_{hip|thigh|calf}_rotor`); `None` if there is none.
fn rotor_inertia_about_axis(d: &RobotDescription, j: usize) -> Option<f64> {
    const PARTS: [&str; 3] = ["hip", "thigh", "calf"];
    let leg = crate::model::Leg::from_index(j / 3)?;
    let parent = Model::parent_body(1 + j)?;
    let link = d.links.iter().find(|l| {
        let part = l
            .name
            .strip_prefix(leg.name())
            .and_then(|r| r.strip_prefix('_'));
        l.body == parent && part.and_then(|r| r.strip_prefix(PARTS[j % 3])) == Some("_rotor")
    })?;
    // The joint's axis in the parent body frame, then in the rotor's principal frame.
    let ((r_joint, _), (r_link, _)) = (compose(d.joints[j].chain), compose(link.chain));
    let axis = r_joint * Vector3::from(d.joints[j].axis).normalize();
    let a = (r_link * rpy_to_matrix(&link.inertial.rpy)).transpose() * axis;
    let [ixx, ixy, ixz, iyy, iyz, izz] = link.inertia;
    let i = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    Some(a.dot(&(i * a)))
}

/// Armature per joint (kg·m², Unitree order) of a built-in robot: its rotor links' inertia about
/// the joint axes (Go1's for the A1, whose URDF has none) times [`GEAR_RATIO`]².
fn built_in_armature(d: &RobotDescription) -> Option<[f64; crate::NJ]> {
    let rotors = if d.name == "a1" { &go1::DESCRIPTION } else { d };
    let mut armature = [0.0; crate::NJ];
    for (j, a) in armature.iter_mut().enumerate() {
        let n = GEAR_RATIO[j % 3];
        *a = rotor_inertia_about_axis(rotors, j)? * n * n;
    }
    Some(armature)
}

/// Unitree legged_sdk software position limits `(q_min, q_max)` per `[hip, thigh, calf]`.
///
/// Aliengo's hip range is asymmetric in the SDK table (−0.873..1.047) and applies as written to
/// every leg, which is what the SDK does.
fn sdk_position_limits(name: &str) -> ([f64; 3], [f64; 3]) {
    match name {
        "go1" => ([-1.047, -0.663, -2.721], [1.047, 2.966, -0.837]),
        "a1" => ([-0.802, -1.05, -2.7], [0.802, 4.19, -0.916]),
        _ => ([-0.873, -0.524, -2.775], [1.047, 3.927, -0.611]),
    }
}

fn built_in(description: &crate::description::RobotDescription) -> Model {
    // The records are constants checked by the test suite, so this cannot fail at run time.
    let mut model = match Model::from_description(description) {
        Ok(m) => m,
        Err(e) => panic!("built-in {} parameters are invalid: {e}", description.name),
    };
    let (q_min, q_max) = sdk_position_limits(description.name);
    let mut limits: JointLimits = *model.limits();
    for j in 0..crate::NJ {
        limits.q_min[j] = q_min[j % 3];
        limits.q_max[j] = q_max[j % 3];
    }
    model.set_limits(limits);
    let armature = built_in_armature(description).and_then(|a| model.set_armature(a).ok());
    if armature.is_none() {
        panic!("built-in {} rotor records are missing", description.name);
    }
    model
}

impl Model {
    /// Unitree Go1 (13.1 kg with rotors, cameras and sensors as in the URDF), with its rotors'
    /// armature (4.48e-3 kg·m² hip and thigh, 9.74e-3 calf; derived in `builtin/mod.rs`).
    pub fn go1() -> Model {
        built_in(&go1::DESCRIPTION)
    }

    /// Unitree A1 (13.7 kg).
    pub fn a1() -> Model {
        built_in(&a1::DESCRIPTION)
    }

    /// Unitree Aliengo (unitree_ros aliengo_description).
    pub fn aliengo() -> Model {
        built_in(&aliengo::DESCRIPTION)
    }

    /// The URDF-shaped description behind a built-in model, by name ("a1", "go1", "aliengo").
    pub fn built_in_description(
        name: &str,
    ) -> Option<&'static crate::description::RobotDescription> {
        match name {
            "go1" => Some(&go1::DESCRIPTION),
            "a1" => Some(&a1::DESCRIPTION),
            "aliengo" => Some(&aliengo::DESCRIPTION),
            _ => None,
        }
    }
}
