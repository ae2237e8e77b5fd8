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

mod a1;
mod aliengo;
mod go1;

use crate::model::{JointLimits, Model};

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
    model
}

impl Model {
    /// Unitree Go1 (13.1 kg with rotors, cameras and sensors as in the URDF).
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
