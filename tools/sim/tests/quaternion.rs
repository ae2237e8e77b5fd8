//! The simulator's quaternion boundary: MuJoCo's (w, x, y, z) becomes the project's
//! (x, y, z, w) so that the rotation a controller sees is the rotation MuJoCo simulates.

use hal::{Hal, RobotState};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::MjtObjBase;
use nalgebra::Matrix3;
use quad_model::spatial::quaternion_to_matrix;
use sim::convention::{rotation_from_mujoco, xyzw, xyzw_from_mujoco};
use sim::{RobotKind, Scenario, World};

/// MuJoCo's body orientation `xmat` (row-major 3 x 3) as a matrix.
fn mujoco_matrix(xmat: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(xmat)
}

/// The model's rotation matrix of a quaternion in the project's order (x, y, z, w).
fn model_matrix(xyzw: [f64; 4]) -> Matrix3<f64> {
    quaternion_to_matrix(xyzw[0], xyzw[1], xyzw[2], xyzw[3])
}

#[test]
fn a_rotated_body_in_mujoco_has_the_same_rotation_matrix_through_our_order() {
    // Components all different, so a wrong permutation or a sign slip changes the matrix.
    for quat in [
        "0.8 0.1 -0.3 0.5",
        "0.2 -0.7 0.4 0.55",
        "0 0 0 1",
        "0.5 0.5 0.5 -0.5",
    ] {
        let xml = format!(
            r#"<mujoco><worldbody><body name="b" pos="0 0 1" quat="{quat}"><freejoint/>
               <geom type="box" size="0.1 0.2 0.3" mass="1"/></body></worldbody></mujoco>"#
        );
        let model = Box::new(MjModel::from_xml_string(&xml).unwrap());
        let body = model.name_to_id(MjtObjBase::mjOBJ_BODY, "b").unwrap();
        let mut data = MjData::new(model);
        data.forward();
        let r_mujoco = mujoco_matrix(&data.xmat()[body]);
        let qpos_wxyz = &data.qpos()[3..7];

        // The model's configuration order (values unchanged).
        let r_model = model_matrix(xyzw_from_mujoco(qpos_wxyz));
        assert!(
            (r_model - r_mujoco).amax() < 1e-12,
            "{quat}: {r_model} vs {r_mujoco}"
        );
        // The IMU path: a rotation, then the HAL's f32 (x, y, z, w).
        let imu: [f32; 4] = xyzw(&rotation_from_mujoco(qpos_wxyz)).map(|x| x as f32);
        let r_imu = model_matrix(imu.map(f64::from));
        assert!(
            (r_imu - r_mujoco).amax() < 1e-6,
            "{quat}: {r_imu} vs {r_mujoco}"
        );
    }
}

#[test]
fn the_simulated_imu_reports_the_trunk_rotation_mujoco_computed() {
    let mut world = World::new(Scenario::single(RobotKind::Go1, 0.3)).unwrap();
    // The first sample is taken right after MuJoCo's forward pass, so both describe one state.
    let mut state = RobotState::default();
    world.robot(0).read_state(&mut state).unwrap();
    let trunk = world
        .mj_data()
        .model()
        .name_to_id(MjtObjBase::mjOBJ_BODY, "r0_trunk")
        .unwrap();
    let r_mujoco = mujoco_matrix(&world.mj_data().xmat()[trunk]);
    let r_imu = model_matrix(state.imu.quaternion_xyzw.map(f64::from));
    assert!((r_imu - r_mujoco).amax() < 1e-6, "{r_imu} vs {r_mujoco}");
    let (_, base_xyzw) = world.base_pose(0);
    assert!((model_matrix(base_xyzw) - r_mujoco).amax() < 1e-12);
}
