//! The team's geometry and the payload's state and planned trajectory: the types the local MPC of
//! every robot consumes.
//!
//! Frames: the payload frame sits at the middle of the rod; the rod lies along the payload's y
//! axis, robot 0 at `+l/2`, robot 1 at `−l/2` (paper §III-A, `p_r,i = p_b + R·[0, ±l/2, 0]ᵀ + c_i`).
//! The offset `c_i` from the rod's end to robot i's base is added **world-aligned**, exactly as the
//! paper writes it: each rod end has two rotational degrees of freedom, so the robot's base does not
//! tilt with the rod and a vertical mount offset stays vertical.

use nalgebra::{UnitQuaternion, Vector3};

/// Number of robots in the team (two robots joined by one rod).
pub const N_ROBOTS: usize = 2;

/// The rod geometry that maps the payload pose to each robot's base position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamGeometry {
    /// Rod length `l` between the two connection points, m.
    pub rod_length_m: f64,
    /// `c_i`: offset from rod connection point i to robot i's base, world-aligned, m.
    pub base_offset: [Vector3<f64>; N_ROBOTS],
}

impl TeamGeometry {
    /// A rod of `rod_length_m` whose ends sit `mount_height_m` above each robot's base
    /// (`c_i = [0, 0, −mount_height_m]`).
    pub fn symmetric(rod_length_m: f64, mount_height_m: f64) -> Self {
        let c = Vector3::new(0.0, 0.0, -mount_height_m);
        Self {
            rod_length_m,
            base_offset: [c, c],
        }
    }

    /// `[0, ±l/2, 0]`: connection point of `robot` in the payload frame (robot 0: `+`, robot 1: `−`).
    ///
    /// Robot indices other than 0 and 1 are treated as robot 1 (there are two robots).
    pub fn rod_end_in_payload(&self, robot: usize) -> Vector3<f64> {
        let sign = if robot == 0 { 1.0 } else { -1.0 };
        Vector3::new(0.0, sign * 0.5 * self.rod_length_m, 0.0)
    }

    /// `p_r,i = p_b + R(q_b)·[0, ±l/2, 0]ᵀ + c_i`: robot `robot`'s base position in the world, m.
    pub fn robot_position(
        &self,
        p_b: &Vector3<f64>,
        q_b: &UnitQuaternion<f64>,
        robot: usize,
    ) -> Vector3<f64> {
        let i = robot.min(N_ROBOTS - 1);
        p_b + q_b * self.rod_end_in_payload(i) + self.base_offset[i]
    }
}

/// The payload's state `x_b = [p_b, q_b, v_b, ω_b]` (paper §III-A).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadState {
    /// Position of the rod's middle in the world, m.
    pub p: Vector3<f64>,
    /// Orientation (payload frame to world).
    pub q: UnitQuaternion<f64>,
    /// Linear velocity in the world frame (`ṗ = v`), m/s.
    pub v: Vector3<f64>,
    /// Angular velocity in the payload (body) frame (`q̇ = ½ q ⊗ ω`), rad/s.
    pub omega: Vector3<f64>,
}

impl PayloadState {
    /// At rest at `p` with orientation `q`.
    pub fn at_rest(p: Vector3<f64>, q: UnitQuaternion<f64>) -> Self {
        Self {
            p,
            q,
            v: Vector3::zeros(),
            omega: Vector3::zeros(),
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.p
            .iter()
            .chain(self.v.iter())
            .chain(self.omega.iter())
            .all(|x| x.is_finite())
            && self.q.coords.iter().all(|x| x.is_finite())
    }

    /// Interpolation at `alpha ∈ [0, 1]` between `self` and `other`: linear on vectors, slerp on
    /// the orientation (shortest arc).
    pub fn interpolate(&self, other: &PayloadState, alpha: f64) -> PayloadState {
        let a = alpha.clamp(0.0, 1.0);
        // try_slerp fails only for (nearly) antipodal orientations, where any arc is as good.
        let q =
            self.q
                .try_slerp(&other.q, a, 1e-12)
                .unwrap_or(if a < 0.5 { self.q } else { other.q });
        PayloadState {
            p: self.p.lerp(&other.p, a),
            q,
            v: self.v.lerp(&other.v, a),
            omega: self.omega.lerp(&other.omega, a),
        }
    }
}

/// The payload's planned trajectory `x_b^des[t0, t0 + T]` and the inputs `u_b = [F_b, τ_b]` that
/// realise it, as the global MPC hands it to the local planners.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadTrajectory {
    /// Time of `states[0]`, s (same clock as the update that produced it).
    pub t0_s: f64,
    /// Node times, s, strictly increasing, `times_s[0] == t0_s`; one per state.
    pub times_s: Vec<f64>,
    /// Payload state at each node.
    pub states: Vec<PayloadState>,
    /// `[F_b (N, world), τ_b (N·m, payload frame)]` held from node k to k+1; one fewer than states.
    pub inputs: Vec<[f64; 6]>,
}

impl PayloadTrajectory {
    /// A trajectory that stays at `state` from `t0_s` over `nodes` intervals of `dt_s`.
    pub fn constant(t0_s: f64, dt_s: f64, nodes: usize, state: PayloadState) -> Self {
        let state = PayloadState {
            v: Vector3::zeros(),
            omega: Vector3::zeros(),
            ..state
        };
        Self {
            t0_s,
            times_s: (0..=nodes).map(|k| t0_s + k as f64 * dt_s).collect(),
            states: vec![state; nodes + 1],
            inputs: vec![[0.0; 6]; nodes],
        }
    }

    /// Last node time, s.
    pub fn end_time_s(&self) -> f64 {
        self.times_s.last().copied().unwrap_or(self.t0_s)
    }

    /// Index `k` of the interval `[times_s[k], times_s[k+1])` holding `t` and the fraction in it;
    /// `t` outside the horizon clamps to the first or last node.
    fn locate(&self, t_s: f64) -> (usize, f64) {
        let n = self.times_s.len();
        if n < 2 || t_s <= self.times_s[0] {
            return (0, 0.0);
        }
        if t_s >= self.times_s[n - 1] {
            return (n - 2, 1.0);
        }
        // partition_point: first node strictly after t, so the interval starts one before it.
        let k = self
            .times_s
            .partition_point(|&tk| tk <= t_s)
            .saturating_sub(1)
            .min(n - 2);
        let span = self.times_s[k + 1] - self.times_s[k];
        let alpha = if span > 0.0 {
            (t_s - self.times_s[k]) / span
        } else {
            0.0
        };
        (k, alpha)
    }

    /// The state at time `t_s`: linear interpolation of p, v, ω and slerp of q between the
    /// neighbouring nodes, clamped to the first/last node outside the horizon. `None` when empty.
    pub fn sample(&self, t_s: f64) -> Option<PayloadState> {
        match self.states.len() {
            0 => None,
            1 => Some(self.states[0]),
            _ => {
                let (k, alpha) = self.locate(t_s);
                Some(self.states[k].interpolate(&self.states[k + 1], alpha))
            }
        }
    }

    /// The input held at time `t_s` (zero-order hold, as the discretization assumes).
    pub fn sample_input(&self, t_s: f64) -> Option<[f64; 6]> {
        if self.inputs.is_empty() {
            return None;
        }
        let (k, _) = self.locate(t_s);
        Some(self.inputs[k.min(self.inputs.len() - 1)])
    }

    /// Robot `robot`'s target base position at time `t_s` from the sampled payload pose.
    pub fn robot_position(
        &self,
        geometry: &TeamGeometry,
        robot: usize,
        t_s: f64,
    ) -> Option<Vector3<f64>> {
        self.sample(t_s)
            .map(|s| geometry.robot_position(&s.p, &s.q, robot))
    }

    /// Robot `robot`'s target base positions at every node (the robot's target trajectory).
    pub fn robot_positions(&self, geometry: &TeamGeometry, robot: usize) -> Vec<Vector3<f64>> {
        self.states
            .iter()
            .map(|s| geometry.robot_position(&s.p, &s.q, robot))
            .collect()
    }
}

/// The team's heading (rad, 0 facing +x) from its rod ends, robot 0's and robot 1's (world): the
/// rod is the payload frame's y axis, robot 0 at its +y end.
pub fn rod_yaw(end_0: &Vector3<f64>, end_1: &Vector3<f64>) -> f64 {
    let y_axis = end_0 - end_1;
    (-y_axis.x).atan2(y_axis.y)
}

/// The payload state (rod midpoint frame) from the two robots' estimated base positions and
/// velocities `(p_i, v_i)` (world): the inverse of `p_r,i = p_b + R_b·[0, ±l/2, 0]ᵀ + c_i`.
///
/// The rod ends are the bases minus their offsets `c_i`; the payload is at their midpoint; the
/// rod's direction (robot 1's end → robot 0's, the payload's y axis) gives yaw and roll, its
/// spin about its own axis is not observable from its ends and is taken as level (pitch 0).
/// The velocity is the mean of the bases', the angular velocity the part of the ends' relative
/// velocity across the rod, turned into the payload frame ([`PayloadState::omega`] is
/// body-frame). The one definition for the planner host's global MPC thread and the
/// simulator's in-process team loop.
pub fn payload_from_robots(
    geometry: &TeamGeometry,
    bases: [(Vector3<f64>, Vector3<f64>); 2],
) -> PayloadState {
    let end = |i: usize| bases[i].0 - geometry.base_offset[i];
    let (end_0, end_1) = (end(0), end(1));
    // The rod's direction: the payload frame's y axis, robot 0 at +y.
    let y_axis = end_0 - end_1;
    let yaw = rod_yaw(&end_0, &end_1);
    let roll = y_axis.z.atan2(y_axis.xy().norm());
    let relative_v = bases[0].1 - bases[1].1;
    let length_sq = y_axis.norm_squared();
    let q = UnitQuaternion::from_euler_angles(roll, 0.0, yaw);
    // ω × d = Δv for the component of ω across d: ω = d × Δv / |d|² (world).
    let omega_world = if length_sq > 1e-12 {
        y_axis.cross(&relative_v) / length_sq
    } else {
        Vector3::zeros()
    };
    PayloadState {
        p: (end_0 + end_1) * 0.5,
        q,
        v: (bases[0].1 + bases[1].1) * 0.5,
        omega: q.inverse() * omega_world,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_payload_state_from_two_bases_inverts_the_team_geometry() {
        let geometry = TeamGeometry::symmetric(1.0, 0.057);
        let truth = PayloadState {
            p: Vector3::new(0.4, -0.2, 0.34),
            q: UnitQuaternion::from_euler_angles(-0.04, 0.0, 1.1),
            v: Vector3::new(0.2, -0.1, 0.01),
            omega: Vector3::new(0.0, 0.0, -0.3),
        };
        let bases = [0, 1].map(|i| {
            let arm = truth.q * geometry.rod_end_in_payload(i);
            (
                geometry.robot_position(&truth.p, &truth.q, i),
                truth.v + (truth.q * truth.omega).cross(&arm),
            )
        });
        let estimate = payload_from_robots(&geometry, bases);
        assert!((estimate.p - truth.p).norm() < 1e-12);
        assert!(estimate.q.angle_to(&truth.q) < 1e-9);
        assert!((estimate.v - truth.v).norm() < 1e-12);
        // Body-frame ω about the payload's z, across the rod: recovered whole.
        assert!(
            (estimate.omega - truth.omega).norm() < 1e-9,
            "{}",
            estimate.omega
        );
    }

    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn robot_positions_follow_the_rod_and_the_world_aligned_offset() {
        let g = TeamGeometry::symmetric(1.0, 0.1);
        let p = Vector3::new(1.0, 2.0, 0.4);
        let level = UnitQuaternion::identity();
        assert!((g.robot_position(&p, &level, 0) - Vector3::new(1.0, 2.5, 0.3)).norm() < 1e-12);
        assert!((g.robot_position(&p, &level, 1) - Vector3::new(1.0, 1.5, 0.3)).norm() < 1e-12);
        // Yaw by 90°: the rod's +y end points to world −x; c_i stays vertical.
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2);
        assert!((g.robot_position(&p, &yaw, 0) - Vector3::new(0.5, 2.0, 0.3)).norm() < 1e-12);
        // Roll by 30°: robot 0's end rises by l/2·sin 30°.
        let roll = UnitQuaternion::from_euler_angles(30f64.to_radians(), 0.0, 0.0);
        let z0 = g.robot_position(&p, &roll, 0).z;
        assert!((z0 - (0.3 + 0.5 * 0.5)).abs() < 1e-12);
    }

    #[test]
    fn sample_interpolates_and_clamps() {
        let a = PayloadState::at_rest(Vector3::zeros(), UnitQuaternion::identity());
        let b = PayloadState {
            p: Vector3::new(1.0, 0.0, 0.0),
            q: UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0),
            v: Vector3::new(2.0, 0.0, 0.0),
            omega: Vector3::zeros(),
        };
        let traj = PayloadTrajectory {
            t0_s: 10.0,
            times_s: vec![10.0, 11.0],
            states: vec![a, b],
            inputs: vec![[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]],
        };
        let mid = traj.sample(10.25).unwrap();
        assert!((mid.p.x - 0.25).abs() < 1e-12 && (mid.v.x - 0.5).abs() < 1e-12);
        let (_, _, yaw) = mid.q.euler_angles();
        assert!(
            (yaw - 0.25).abs() < 1e-12,
            "slerp keeps constant angular rate, got {yaw}"
        );
        let before = traj.sample(-5.0).unwrap();
        let after = traj.sample(50.0).unwrap();
        assert!(before.p.norm() < 1e-12 && before.q.angle_to(&a.q) < 1e-9);
        assert!((after.p - b.p).norm() < 1e-12 && after.q.angle_to(&b.q) < 1e-9);
        assert_eq!(traj.sample_input(10.9).unwrap()[0], 1.0);
        assert!(
            (traj
                .robot_position(&TeamGeometry::symmetric(1.0, 0.0), 1, 10.0)
                .unwrap()
                .y
                + 0.5)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn constant_trajectory_spans_the_horizon() {
        let s = PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.3), UnitQuaternion::identity());
        let traj = PayloadTrajectory::constant(1.0, 0.1, 50, s);
        assert_eq!(traj.states.len(), 51);
        assert_eq!(traj.inputs.len(), 50);
        assert!((traj.end_time_s() - 6.0).abs() < 1e-9);
        assert_eq!(
            PayloadTrajectory {
                t0_s: 0.0,
                times_s: vec![],
                states: vec![],
                inputs: vec![]
            }
            .sample(0.0),
            None
        );
    }
}
