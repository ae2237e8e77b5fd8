//! What a robot's planner follows: a [`Route`] of its own (a robot walking alone, the walking
//! tests), or its share of the team's payload plan from the global MPC (paper §III-A → §III-B:
//! `p_r,i = p_b + R_b·[0, ±l/2, 0]ᵀ + c_i`, see [`robot_target`]).
//!
//! A team plan is replaced whenever the global MPC publishes a new one (100 Hz); between two, the
//! local MPC's 3 s horizon reads the last one, which covers 5 s from its start. Times outside the
//! plan read its ends (before its start: its first state; after its end: its last, at rest, so
//! a planner that stopped hearing from the global MPC walks to the last planned pose and stops).

use std::sync::Arc;

use global_mpc::{PayloadState, PayloadTrajectory, TeamGeometry};
use nalgebra::Vector3;

use crate::route::Route;
use crate::target::{RobotTarget, robot_target};

/// How far ahead of the update a team member reads the desired velocity of its Raibert feedback
/// `√(z/g)·(v − v_des)` from its reference, s.
///
/// Why: the global MPC plans from the estimated payload state, so the team plan's first state
/// moves at the measured velocity, and so does the reference at the update time; as `v_des` it
/// cancelled the feedback exactly. The plan then brakes towards what the team is meant to do
/// within its first nodes (0.1 s apart); 0.3 s on, the reference moves as the team should. With
/// the feedback cancelled, the team of course (a) walking diagonally onto the bars drifted
/// sideways at 0.15–0.25 m/s against plans that asked for none, its bases rolled 0.1 rad
/// towards the drift with every foothold placed under where the plan wanted the hips, and it
/// walked off the end of the bars (0.8 m beyond its route within 5 s). A robot on its own
/// route has no such start (its reference's velocity now is the route's): its lookahead is 0.
pub const TEAM_DESIRED_VELOCITY_LOOKAHEAD_S: f64 = 0.3;

/// One robot's share of the team's payload plan.
#[derive(Clone, Debug)]
pub struct TeamShare {
    /// The payload plan `x_b^des[t, t + T]` (shared by the robots' planners, never copied).
    pub plan: Arc<PayloadTrajectory>,
    /// The team's geometry (rod length, each robot's base offset from its rod end).
    pub geometry: TeamGeometry,
    /// Which robot: 0 at the payload's `+l/2` end, 1 at `−l/2`.
    pub robot: usize,
}

/// Why a guide was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GuideError {
    /// The payload plan has no state, or a state that is not finite.
    BadPlan,
    /// The robot index is not 0 or 1.
    BadRobot,
}

impl core::fmt::Display for GuideError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            GuideError::BadPlan => write!(f, "the payload plan is empty or not finite"),
            GuideError::BadRobot => write!(f, "the robot index is not 0 or 1"),
        }
    }
}

impl std::error::Error for GuideError {}

impl TeamShare {
    /// Robot `robot`'s share of `plan`; refused when the plan is empty or not finite (the
    /// planner keeps what it follows).
    pub fn new(
        plan: Arc<PayloadTrajectory>,
        geometry: TeamGeometry,
        robot: usize,
    ) -> Result<Self, GuideError> {
        if robot >= global_mpc::N_ROBOTS {
            return Err(GuideError::BadRobot);
        }
        let finite = !plan.states.is_empty()
            && plan.times_s.len() == plan.states.len()
            && plan.times_s.iter().all(|t| t.is_finite())
            && plan.states.iter().all(PayloadState::is_finite);
        if !finite {
            return Err(GuideError::BadPlan);
        }
        Ok(Self {
            plan,
            geometry,
            robot,
        })
    }

    /// The payload state at `t_s`, clamped to the plan's span (`sample` clamps the start);
    /// after its end, at rest.
    fn payload_at(&self, t_s: f64) -> PayloadState {
        if t_s >= self.plan.end_time_s() || t_s.is_nan() {
            let end = self.plan.states[self.plan.states.len() - 1];
            return PayloadState::at_rest(end.p, end.q);
        }
        self.plan.sample(t_s).unwrap_or(self.plan.states[0])
    }
}

/// What a planner follows.
// A route is fixed-capacity (no heap) and the guide lives once per planner: its size is no cost.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Guide {
    /// A route of its own.
    Route(Route),
    /// Its share of the team's payload plan.
    Team(TeamShare),
}

impl Guide {
    /// The target at `t_s`, yaw unwrapped to within π of `yaw_near` (rad; a route's own yaw is
    /// continuous and ignores it).
    pub fn at(&self, t_s: f64, yaw_near: f64) -> RobotTarget {
        match self {
            Guide::Route(route) => route.at(t_s),
            Guide::Team(share) => robot_target(
                &share.geometry,
                &share.payload_at(t_s),
                share.robot,
                yaw_near,
            ),
        }
    }

    /// How far after an update its desired velocity (the `v_des` of the Raibert feedback) is
    /// read from the reference, s: 0 for a route, [`TEAM_DESIRED_VELOCITY_LOOKAHEAD_S`] for a
    /// team share, whose plan starts at the measured state.
    pub fn desired_velocity_lookahead_s(&self) -> f64 {
        match self {
            Guide::Route(_) => 0.0,
            Guide::Team(_) => TEAM_DESIRED_VELOCITY_LOOKAHEAD_S,
        }
    }

    /// The heading at the guide's start, rad.
    pub fn start_yaw(&self) -> f64 {
        match self {
            Guide::Route(route) => route.start_yaw(),
            Guide::Team(share) => {
                let first = share.plan.states[0];
                let x_axis = first.q * Vector3::x();
                x_axis[1].atan2(x_axis[0])
            }
        }
    }
}

impl From<Route> for Guide {
    fn from(route: Route) -> Self {
        Guide::Route(route)
    }
}

impl From<TeamShare> for Guide {
    fn from(share: TeamShare) -> Self {
        Guide::Team(share)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn moving_plan() -> Arc<PayloadTrajectory> {
        let mut plan = PayloadTrajectory::constant(
            1.0,
            0.1,
            50,
            PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.45), UnitQuaternion::identity()),
        );
        for (t, s) in plan.times_s.iter().zip(plan.states.iter_mut()) {
            s.p.x = 0.3 * (t - 1.0);
            s.v.x = 0.3;
        }
        Arc::new(plan)
    }

    #[test]
    fn a_team_share_reads_the_plan_through_the_rod_and_rests_after_its_end() {
        let geometry = TeamGeometry::symmetric(1.0, 0.1);
        let guide = Guide::from(TeamShare::new(moving_plan(), geometry, 1).unwrap());
        let mid = guide.at(2.0, 0.0);
        assert!(
            (mid.p - Vector3::new(0.3, -0.5, 0.35)).norm() < 1e-12,
            "{}",
            mid.p
        );
        assert!((mid.v - Vector3::new(0.3, 0.0, 0.0)).norm() < 1e-12);
        // Before the start: the first state (with its velocity); after the end: the last pose at
        // rest.
        assert!((guide.at(0.0, 0.0).p - Vector3::new(0.0, -0.5, 0.35)).norm() < 1e-12);
        let end = guide.at(100.0, 0.0);
        assert!((end.p.x - 0.3 * 5.0).abs() < 1e-9, "{}", end.p);
        assert_eq!(end.v, Vector3::zeros());
        assert_eq!(guide.start_yaw(), 0.0);
    }

    #[test]
    fn a_plan_that_is_empty_or_not_finite_is_refused() {
        let geometry = TeamGeometry::symmetric(1.0, 0.1);
        let mut bad = (*moving_plan()).clone();
        bad.states[3].p.y = f64::NAN;
        assert_eq!(
            TeamShare::new(Arc::new(bad), geometry, 0).unwrap_err(),
            GuideError::BadPlan
        );
        let mut empty = (*moving_plan()).clone();
        empty.states.clear();
        empty.times_s.clear();
        assert_eq!(
            TeamShare::new(Arc::new(empty), geometry, 0).unwrap_err(),
            GuideError::BadPlan
        );
        assert_eq!(
            TeamShare::new(moving_plan(), geometry, 2).unwrap_err(),
            GuideError::BadRobot
        );
    }
}
