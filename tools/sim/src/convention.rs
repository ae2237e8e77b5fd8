//! MuJoCo's conventions turned into the project's at the simulator's boundary.
//!
//! MuJoCo writes orientations scalar first, (w, x, y, z): a free joint's `qpos[3..7]`, `xquat`
//! and the MJCF `quat` attribute. The project uses one order everywhere else, (x, y, z, w)
//! (`quad_model`'s `q[3..7]`, `hal::Imu::quaternion_xyzw`). Every crossing goes through these
//! functions, so the reordering is written once and tested once (tests/quaternion.rs compares
//! the rotation matrix of the converted quaternion with MuJoCo's own `xmat`).

use nalgebra::{Quaternion, UnitQuaternion};

/// The project's (x, y, z, w) from MuJoCo's (w, x, y, z) (the first four entries of `wxyz`,
/// e.g. a free joint's `qpos[3..7]`), values unchanged.
pub fn xyzw_from_mujoco(wxyz: &[f64]) -> [f64; 4] {
    [wxyz[1], wxyz[2], wxyz[3], wxyz[0]]
}

/// MuJoCo's (w, x, y, z) from the project's (x, y, z, w), values unchanged.
pub fn mujoco_from_xyzw(xyzw: [f64; 4]) -> [f64; 4] {
    let [x, y, z, w] = xyzw;
    [w, x, y, z]
}

/// The rotation of MuJoCo's quaternion (w, x, y, z), normalized (nalgebra's `Quaternion::new`
/// is scalar first too; this keeps that third spelling out of the callers).
pub fn rotation_from_mujoco(wxyz: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]))
}

/// A rotation as the project's (x, y, z, w).
pub fn xyzw(rotation: &UnitQuaternion<f64>) -> [f64; 4] {
    [rotation.i, rotation.j, rotation.k, rotation.w]
}
