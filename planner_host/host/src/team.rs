//! What the global MPC thread and the local planner threads of a team share: the payload state
//! from the two robots' states, the newest accepted payload plan (an in-process slot), and the
//! plan as the team plan message.
//!
//! Why a slot and not a queue: the global MPC publishes at 100 Hz and each local planner reads
//! at 200 Hz; a local planner wants the newest plan, never a backlog. The slot holds one
//! `Arc<PayloadTrajectory>` behind a mutex held only to swap or clone the `Arc` (the local
//! threads are not hard real-time; the firmware never touches it), with a generation number so
//! that a reader takes each plan once.

use std::sync::{Arc, Mutex};

use global_mpc::nalgebra::{UnitQuaternion, Vector3};
pub use global_mpc::payload_from_robots;
use global_mpc::{PayloadTrajectory, TeamGeometry};
use robot_messages::{Header, MAX_TEAM_NODES, TeamNode, TeamPlanMsg};

/// The base position and velocity (world) of a robot state message: `q[0..3]` and the base's
/// linear velocity `v[0..3]`, which the state carries in the base frame (rotated by `q[3..7]`,
/// x, y, z, w).
pub fn base_of(q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
    let rotation = UnitQuaternion::from_quaternion(global_mpc::nalgebra::Quaternion::new(
        q[6], q[3], q[4], q[5],
    ));
    (
        Vector3::new(q[0], q[1], q[2]),
        rotation * Vector3::new(v[0], v[1], v[2]),
    )
}

/// The newest accepted payload plan, shared by the global MPC thread (writer) and the local
/// planner threads (readers); see the module docs.
#[derive(Debug, Default)]
pub struct PlanSlot {
    newest: Mutex<Option<(u64, Arc<PayloadTrajectory>)>>,
}

impl PlanSlot {
    /// An empty slot.
    pub fn new() -> Self {
        Self::default()
    }

    /// Replaces the plan; returns its generation (1 for the first).
    pub fn put(&self, plan: Arc<PayloadTrajectory>) -> u64 {
        let mut slot = self.newest.lock().unwrap_or_else(|e| e.into_inner());
        let generation = slot.as_ref().map_or(0, |(g, _)| *g) + 1;
        *slot = Some((generation, plan));
        generation
    }

    /// The plan, if one newer than generation `seen` is there (0: none seen yet).
    pub fn newer_than(&self, seen: u64) -> Option<(u64, Arc<PayloadTrajectory>)> {
        let slot = self.newest.lock().unwrap_or_else(|e| e.into_inner());
        slot.as_ref()
            .filter(|(g, _)| *g > seen)
            .map(|(g, plan)| (*g, plan.clone()))
    }
}

/// The team plan message of `plan`: its first [`MAX_TEAM_NODES`] nodes (the global MPC's 5 s
/// at 0.1 s fit), each robot's grip `[0, ±l/2, 0]` in the payload frame. `first_robot` is the
/// index of the team's robot 0 (the header's robot).
pub fn team_plan_msg(
    plan: &PayloadTrajectory,
    geometry: &TeamGeometry,
    first_robot: u32,
    sequence: u64,
    stamp_ns: u64,
) -> TeamPlanMsg {
    let mut msg = TeamPlanMsg::EMPTY;
    msg.header = Header::new(first_robot, sequence, stamp_ns);
    let n = plan
        .states
        .len()
        .min(plan.times_s.len())
        .min(MAX_TEAM_NODES);
    msg.node_count = n as u32;
    msg.robot_count = global_mpc::N_ROBOTS as u32;
    for (i, grip) in msg
        .grip_offset_m
        .iter_mut()
        .take(global_mpc::N_ROBOTS)
        .enumerate()
    {
        *grip = geometry.rod_end_in_payload(i).into();
    }
    for (node, (t_s, s)) in msg
        .nodes
        .iter_mut()
        .zip(plan.times_s.iter().zip(&plan.states))
    {
        let q = s.q.quaternion();
        *node = TeamNode {
            t_s: *t_s,
            p_m: s.p.into(),
            quat_xyzw: [q.i, q.j, q.k, q.w],
            v_m_s: s.v.into(),
            w_rad_s: s.omega.into(),
        };
    }
    msg
}

#[cfg(test)]
mod tests {
    use super::*;
    use global_mpc::PayloadState;

    #[test]
    fn a_base_velocity_is_turned_from_the_base_frame_to_the_world() {
        // Yawed 90°: the base's forward velocity is the world's +y.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = [1.0, 2.0, 0.3, 0.0, 0.0, h, h];
        let (p, v) = base_of(&q, &[0.5, 0.0, 0.0]);
        assert_eq!(p, Vector3::new(1.0, 2.0, 0.3));
        assert!((v - Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-12, "{v}");
    }

    #[test]
    fn the_slot_gives_each_plan_once_and_the_newest_only() {
        let slot = PlanSlot::new();
        assert!(slot.newer_than(0).is_none());
        let rest = PayloadState::at_rest(Vector3::zeros(), UnitQuaternion::identity());
        let a = Arc::new(PayloadTrajectory::constant(0.0, 0.1, 3, rest));
        let b = Arc::new(PayloadTrajectory::constant(0.01, 0.1, 3, rest));
        assert_eq!(slot.put(a), 1);
        assert_eq!(slot.put(b.clone()), 2);
        let (g, plan) = slot.newer_than(0).unwrap();
        assert_eq!(g, 2);
        assert!(Arc::ptr_eq(&plan, &b));
        assert!(slot.newer_than(2).is_none());
    }

    #[test]
    fn the_team_plan_message_carries_the_plan_and_checks() {
        let geometry = TeamGeometry::symmetric(1.0, 0.057);
        let start = PayloadState::at_rest(
            Vector3::new(0.0, 0.0, 0.34),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3),
        );
        // More nodes than the message holds: the first ones are sent.
        let plan = PayloadTrajectory::constant(2.0, 0.1, MAX_TEAM_NODES + 5, start);
        let msg = team_plan_msg(&plan, &geometry, 7, 3, 42);
        msg.check().unwrap();
        assert_eq!(msg.header.robot, 7);
        assert_eq!(msg.node_count as usize, MAX_TEAM_NODES);
        assert_eq!(msg.robot_count, 2);
        assert_eq!(msg.grip_offset_m[0], [0.0, 0.5, 0.0]);
        assert_eq!(msg.grip_offset_m[1], [0.0, -0.5, 0.0]);
        let node = msg.nodes[MAX_TEAM_NODES - 1];
        assert_eq!(node.t_s, plan.times_s[MAX_TEAM_NODES - 1]);
        let q = start.q.quaternion();
        assert_eq!(node.quat_xyzw, [q.i, q.j, q.k, q.w]);
        assert_eq!(node.p_m, [0.0, 0.0, 0.34]);
    }
}
