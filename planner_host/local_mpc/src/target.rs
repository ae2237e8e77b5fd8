//! The robot's target `x_r^des` from the payload plan (paper §III-A/B).
//!
//! Position `p_r,i = p_b + R_b·[0, ±l/2, 0]ᵀ + c_i` ([`TeamGeometry::robot_position`]) and its time
//! derivative `ṗ_r,i = v_b + ω_b,world × (R_b·[0, ±l/2, 0]ᵀ)` (`c_i` is world-aligned, hence
//! constant). The base should stay level while it carries the rod (each rod end has two rotational
//! joints, so the rod's roll and pitch do not reach the base): the target orientation keeps only
//! the payload's heading (yaw of its x axis) and the yaw rate of its angular velocity.

use global_mpc::{PayloadState, PayloadTrajectory, TeamGeometry};
use nalgebra::Vector3;

use crate::rotation::unwrap_angle;

/// The robot's target base state at one instant (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotTarget {
    /// Base position, m.
    pub p: Vector3<f64>,
    /// ZYX Euler angles `[roll, pitch, yaw]`, rad.
    pub theta: Vector3<f64>,
    /// Base linear velocity, m/s.
    pub v: Vector3<f64>,
    /// Base angular velocity (world), rad/s.
    pub omega: Vector3<f64>,
}

/// The target of robot `robot` (0: `+l/2`, 1: `−l/2`) for the payload state `payload`, with the
/// yaw unwrapped to within π of `yaw_near` (rad).
pub fn robot_target(
    geometry: &TeamGeometry,
    payload: &PayloadState,
    robot: usize,
    yaw_near: f64,
) -> RobotTarget {
    let rod_end_world = payload.q * geometry.rod_end_in_payload(robot);
    let omega_world = payload.q * payload.omega;
    let x_axis = payload.q * Vector3::x();
    let yaw = unwrap_angle(x_axis[1].atan2(x_axis[0]), yaw_near);
    RobotTarget {
        p: geometry.robot_position(&payload.p, &payload.q, robot),
        theta: Vector3::new(0.0, 0.0, yaw),
        v: payload.v + omega_world.cross(&rod_end_world),
        omega: Vector3::new(0.0, 0.0, omega_world[2]),
    }
}

/// Targets at each of `times_s` (clamped to the plan's ends), yaw unwrapped continuously from
/// `yaw_near`. Writes into `out` (cleared first); `None` if the plan is empty.
pub fn robot_targets(
    geometry: &TeamGeometry,
    plan: &PayloadTrajectory,
    robot: usize,
    times_s: &[f64],
    yaw_near: f64,
    out: &mut Vec<RobotTarget>,
) -> Option<()> {
    out.clear();
    let mut yaw = yaw_near;
    for &t in times_s {
        let s = plan.sample(t)?;
        let target = robot_target(geometry, &s, robot, yaw);
        yaw = target.theta[2];
        out.push(target);
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn velocity_is_the_derivative_of_position() {
        let geometry = TeamGeometry::symmetric(1.2, 0.1);
        let state = PayloadState {
            p: Vector3::new(1.0, 2.0, 0.6),
            q: UnitQuaternion::from_euler_angles(0.1, -0.05, 0.8),
            v: Vector3::new(0.3, -0.1, 0.02),
            omega: Vector3::new(0.05, 0.1, 0.4),
        };
        for robot in 0..2 {
            let h = 1e-6;
            let advance = |dt: f64| PayloadState {
                p: state.p + state.v * dt,
                q: state.q * UnitQuaternion::from_scaled_axis(state.omega * dt),
                ..state
            };
            let tp = robot_target(&geometry, &advance(h), robot, 0.0);
            let tm = robot_target(&geometry, &advance(-h), robot, 0.0);
            let t0 = robot_target(&geometry, &state, robot, 0.0);
            let fd = (tp.p - tm.p) / (2.0 * h);
            assert!((fd - t0.v).norm() < 1e-6, "robot {robot}: {fd} vs {}", t0.v);
            // Rod end sits at ±l/2 along the payload y axis, offset c_i below.
            let expected = state.p
                + state.q * Vector3::new(0.0, if robot == 0 { 0.6 } else { -0.6 }, 0.0)
                - Vector3::new(0.0, 0.0, 0.1);
            assert!((t0.p - expected).norm() < 1e-12);
            let yaw_rate = (tp.theta[2] - tm.theta[2]) / (2.0 * h);
            assert!(
                (yaw_rate - t0.omega[2]).abs() < 0.05,
                "{yaw_rate} vs {}",
                t0.omega[2]
            );
        }
    }
}
