//! The team's global MPC thread (paper §III-A): at each period, the newest state of both robots
//! → the payload state ([`payload_from_robots`]) → one [`GlobalMpc::update`] → the payload plan,
//! put in the [`PlanSlot`] the local planner threads read and published on the team plan
//! service for observers.
//!
//! One clock: the update runs at robot 0's state time (the firmware's sample clock, the clock
//! of every plan), and only on a pair of states at most [`MAX_PAIR_GAP_S`] apart, so that the
//! rod is never read from two robots at two different instants. The thread keeps each robot's
//! last [`PAIRING_HISTORY`] states and plans from the newest pair that is close enough: the two
//! firmwares publish on their own ticks, and a late publisher thread on a loaded machine would
//! otherwise leave the newest two states apart for several periods in a row. Only a `Solved` update's plan is
//! passed on; any other keeps the previous plan (the local planners follow it; it ends at rest)
//! and is counted. The thread sleeps to absolute deadlines as the local threads do.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use global_mpc::nalgebra::Vector2;
use global_mpc::{
    FlatGround, GlobalMpc, GlobalMpcSettings, MpcStatus, PayloadInertia, PayloadTrajectory, Target,
    TeamGeometry,
};
use robot_messages::link::{self, PLANNER_NODE_PREFIX};
use robot_messages::{RobotStateMsg, monotonic_ns};

use crate::args::{HostArgs, TeamArgs};
use crate::team::{PlanSlot, base_of, payload_from_robots, team_plan_msg};

/// Largest difference between the two robots' state times an update plans from, s (a little
/// more than one state period of the firmware, 5 ms).
pub const MAX_PAIR_GAP_S: f64 = 0.012;

/// States kept per robot for pairing (the firmware publishes at 200 Hz: 40 ms of them).
pub const PAIRING_HISTORY: usize = 8;

/// The newest pair `(robot 0's, robot 1's)` of `history` whose times are at most `gap_s` apart.
fn newest_pair(
    history: &[VecDeque<RobotStateMsg>; 2],
    gap_s: f64,
) -> Option<(RobotStateMsg, RobotStateMsg)> {
    history[0].iter().rev().find_map(|r0| {
        history[1]
            .iter()
            .min_by(|a, b| (a.t_s - r0.t_s).abs().total_cmp(&(b.t_s - r0.t_s).abs()))
            .filter(|r1| (r1.t_s - r0.t_s).abs() <= gap_s)
            .map(|r1| (*r0, *r1))
    })
}

/// What the global MPC thread did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GlobalStats {
    /// Valid state messages received, both robots.
    pub states: u64,
    /// State messages refused (version, non-finite, wrong robot).
    pub bad_states: u64,
    /// Periods that began a whole period or more late (the thread re-phases: a loaded machine).
    pub late_periods: u64,
    /// Periods skipped because robot 0 had published no newer state.
    pub no_new_state: u64,
    /// Periods skipped because no two states of the robots were close enough in time.
    pub unpaired: u64,
    /// Updates run.
    pub updates: u64,
    /// Updates whose plan was not passed on (status not `Solved`).
    pub failures: u64,
    /// The status of the last failed update, if any.
    pub last_failure: Option<String>,
    /// Plans passed to the local planners.
    pub accepted: u64,
    /// Of them, published on the team plan service.
    pub published: u64,
    /// Longest update, ms.
    pub max_update_ms: f64,
    /// Mean update, ms.
    pub mean_update_ms: f64,
}

/// The team's geometry of `team`: rod ends `mount_height_m` above the bases.
pub fn geometry(team: &TeamArgs) -> TeamGeometry {
    TeamGeometry::symmetric(team.rod_length_m, team.mount_height_m)
}

/// The global MPC's settings for a team of `args.kind`: the defaults, the payload carried at
/// the local planners' walking height plus the mount.
fn settings(args: &HostArgs, team: &TeamArgs) -> GlobalMpcSettings {
    let base_height_m =
        local_mpc::planner::PlannerSettings::unitree_trot_for(args.kind).base_height_m;
    let mut settings = GlobalMpcSettings::default();
    settings.reference.nominal_height_m = base_height_m + team.mount_height_m;
    settings
}

/// The global MPC of a team and its target: one update from a pair of robot states, the plan
/// passed on only when the update solved.
pub struct TeamPlanner {
    mpc: GlobalMpc,
    geometry: TeamGeometry,
    goal: Option<[f64; 3]>,
    target_set: bool,
}

impl TeamPlanner {
    /// The global MPC of the team `team` of robots of `args.kind`, no obstacles, on flat ground
    /// at z = 0, heading for `team.goal` (or, without one, where the team is first seen).
    pub fn new(args: &HostArgs, team: &TeamArgs) -> Result<Self, String> {
        let geometry = geometry(team);
        let inertia =
            PayloadInertia::rod_with_point_payload(team.rod_kg, team.rod_length_m, team.payload_kg);
        let mpc = GlobalMpc::new(settings(args, team), inertia, geometry, &[])
            .map_err(|e| format!("global MPC: {e}"))?;
        Ok(Self {
            mpc,
            geometry,
            goal: team.goal,
            target_set: false,
        })
    }

    /// The team's geometry.
    pub fn geometry(&self) -> &TeamGeometry {
        &self.geometry
    }

    /// One update at robot 0's state time from the two robots' states: the payload plan when it
    /// solved, else the status (nothing is to be passed on).
    pub fn update(
        &mut self,
        r0: &RobotStateMsg,
        r1: &RobotStateMsg,
    ) -> Result<Arc<PayloadTrajectory>, MpcStatus> {
        let payload = payload_from_robots(
            &self.geometry,
            [base_of(&r0.q, &r0.v), base_of(&r1.q, &r1.v)],
        );
        if !self.target_set {
            // The goal, or where the team is first seen: it trots in place.
            let [x, y, yaw] = self.goal.unwrap_or([
                payload.p.x,
                payload.p.y,
                global_mpc::reference::yaw_of(&payload.q),
            ]);
            self.mpc.set_target(Target {
                position_xy: Vector2::new(x, y),
                yaw_rad: yaw,
            });
            self.target_set = true;
        }
        let report = self.mpc.update(r0.t_s, &payload, &FlatGround(0.0));
        match report.status {
            MpcStatus::Solved => Ok(Arc::new(self.mpc.trajectory().clone())),
            status => Err(status),
        }
    }
}

/// Runs the global MPC of the team of robots `args.first_robot` and `args.first_robot + 1`
/// until `stop` (or the duration in `args`), passing each accepted plan through `slot`.
pub fn run_global(
    args: &HostArgs,
    team: &TeamArgs,
    slot: &PlanSlot,
    stop: &AtomicBool,
) -> Result<GlobalStats, String> {
    let e = |x: link::LinkError| x.to_string();
    let first = args.first_robot;
    let node = link::node(&format!("{PLANNER_NODE_PREFIX}_global_{first}")).map_err(e)?;
    let subscribers = [first, first + 1]
        .map(|robot| link::state_port(&node, robot).and_then(|p| link::subscriber(&p)));
    let [s0, s1] = subscribers;
    let states = [s0.map_err(e)?, s1.map_err(e)?];
    let plans = link::publisher(&link::team_plan_port(&node, first).map_err(e)?).map_err(e)?;
    let mut planner = TeamPlanner::new(args, team)?;
    let period = Duration::from_secs_f64(1.0 / team.global_rate_hz);
    let started = Instant::now();
    let mut next = started;
    let mut stats = GlobalStats::default();
    let mut history: [VecDeque<RobotStateMsg>; 2] =
        core::array::from_fn(|_| VecDeque::with_capacity(PAIRING_HISTORY));
    let mut last_t_s = f64::NEG_INFINITY;
    let mut total_update_s = 0.0;
    let mut sequence = 0u64;
    while !stop.load(Ordering::Relaxed)
        && args
            .duration_s
            .is_none_or(|d| started.elapsed().as_secs_f64() < d)
    {
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            if now - next >= period {
                stats.late_periods += 1;
            }
            next = now;
        }
        for (i, subscriber) in states.iter().enumerate() {
            while let Ok(Some(sample)) = subscriber.receive() {
                if sample.check().is_ok() && sample.header.robot == first + i as u32 {
                    stats.states += 1;
                    if history[i].len() == PAIRING_HISTORY {
                        history[i].pop_front();
                    }
                    history[i].push_back(*sample);
                } else {
                    stats.bad_states += 1;
                }
            }
        }
        if history.iter().any(VecDeque::is_empty) {
            continue;
        }
        let Some((r0, r1)) = newest_pair(&history, MAX_PAIR_GAP_S) else {
            stats.unpaired += 1;
            continue;
        };
        if r0.t_s <= last_t_s {
            stats.no_new_state += 1;
            continue;
        }
        last_t_s = r0.t_s;
        let t0 = Instant::now();
        let outcome = planner.update(&r0, &r1);
        let dt = t0.elapsed().as_secs_f64();
        stats.updates += 1;
        total_update_s += dt;
        stats.max_update_ms = stats.max_update_ms.max(dt * 1e3);
        let plan = match outcome {
            Ok(plan) => plan,
            Err(status) => {
                stats.failures += 1;
                stats.last_failure = Some(format!("{status:?}"));
                continue;
            }
        };
        slot.put(plan.clone());
        stats.accepted += 1;
        sequence += 1;
        let msg = team_plan_msg(&plan, planner.geometry(), first, sequence, monotonic_ns());
        if link::send(&plans, msg) {
            stats.published += 1;
        }
    }
    stats.mean_update_ms = total_update_s * 1e3 / stats.updates.max(1) as f64;
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t_s: f64) -> RobotStateMsg {
        RobotStateMsg {
            t_s,
            ..RobotStateMsg::ZERO
        }
    }

    /// Robot `i`'s state standing in its place of a level team at `(x, y)`, yaw 0, at `t_s`.
    fn standing(i: u32, x: f64, y: f64, t_s: f64) -> RobotStateMsg {
        let mut s = at(t_s);
        let side = if i == 0 { 0.5 } else { -0.5 };
        s.q[..7].copy_from_slice(&[x, y + side, 0.28, 0.0, 0.0, 0.0, 1.0]);
        s
    }

    #[test]
    fn a_team_without_a_goal_holds_where_it_is_first_seen_and_a_failed_update_gives_no_plan() {
        let args = HostArgs::parse(&["--team".to_string()]).unwrap();
        let team = args.team.clone().unwrap();
        let mut planner = TeamPlanner::new(&args, &team).unwrap();
        let plan = planner
            .update(&standing(0, 0.3, -0.2, 1.0), &standing(1, 0.3, -0.2, 1.0))
            .unwrap();
        assert_eq!(plan.t0_s, 1.0);
        let end = plan.states.last().unwrap();
        assert!(
            (end.p.xy() - Vector2::new(0.3, -0.2)).norm() < 0.02,
            "{}",
            end.p
        );
        // The payload at the robots' walking height plus the mount.
        assert!(
            (end.p.z - (0.28 + team.mount_height_m)).abs() < 0.02,
            "{}",
            end.p
        );
        // A state that is not finite does not solve: nothing to pass on.
        let mut bad = standing(1, 0.3, -0.2, 1.01);
        bad.v[0] = f64::NAN;
        assert!(planner.update(&standing(0, 0.3, -0.2, 1.01), &bad).is_err());
    }

    #[test]
    fn the_newest_pair_close_enough_in_time_is_planned_from() {
        let history = |ts: &[f64]| ts.iter().map(|&t| at(t)).collect::<VecDeque<_>>();
        // Robot 1's publisher is late: its newest state is 15 ms behind robot 0's.
        let h = [
            history(&[1.000, 1.005, 1.010, 1.015]),
            history(&[0.995, 1.000]),
        ];
        let (r0, r1) = newest_pair(&h, MAX_PAIR_GAP_S).unwrap();
        assert_eq!((r0.t_s, r1.t_s), (1.010, 1.000));
        // Nothing within the gap.
        let far = [history(&[2.0]), history(&[1.9])];
        assert!(newest_pair(&far, MAX_PAIR_GAP_S).is_none());
    }
}
