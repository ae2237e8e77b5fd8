//! One robot's local planner thread: at each period, the newest state the firmware published →
//! footholds, swing paths, local MPC ([`RobotPlanner::plan`]) → the plan message, published.
//!
//! The thread sleeps to absolute deadlines (`Instant`-based; a late update re-phases rather
//! than bursting). A state older than the last one planned from is not planned again; an update
//! that gives no plan publishes nothing (the firmware keeps tracking the previous plan, and
//! stands if that goes on).
//!
//! In a team ([`TeamLink`]), the robot's model carries its share of the payload and the rod at
//! its rod end, the MPC damps the base's horizontal velocity harder (the in-process team's
//! tuning, `sim::walk::WalkConfig::team_member`: two planners pulling on one payload sway
//! otherwise), and before each update the thread takes the newest payload plan the global MPC
//! accepted and follows its share of it ([`TeamShare`]); until the first one it holds the pose
//! it was first seen at, which is where its share of a plan from that moment puts it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use global_mpc::TeamGeometry;
use local_mpc::guide::TeamShare;
use local_mpc::planner::{PlannerSettings, RobotPlanner};
use local_mpc::route::{Route, RouteSegment};
use quad_model::{ConfigVector, TangentVector};
use robot_messages::link::{self, PLANNER_NODE_PREFIX};
use robot_messages::{Header, RobotPlanMsg, RobotStateMsg, monotonic_ns};
use terrain::{GaitParams, GaitSchedule, SafeRegions, TerrainBox};

use crate::args::HostArgs;
use crate::team::PlanSlot;

/// What a local planner thread of a team reads: the global MPC's plans and the rod.
#[derive(Clone, Debug)]
pub struct TeamLink {
    /// The newest accepted payload plan.
    pub slot: Arc<PlanSlot>,
    /// The team's geometry.
    pub geometry: TeamGeometry,
    /// Which end of the rod: 0 (at `+l/2`) or 1.
    pub index: usize,
    /// Mass the robot carries at its rod end, kg.
    pub carried_kg: f64,
}

/// What one robot's planner thread did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LocalStats {
    /// Robot index.
    pub robot: u32,
    /// Valid state messages received.
    pub states: u64,
    /// State messages refused (version, non-finite).
    pub bad_states: u64,
    /// MPC updates run.
    pub updates: u64,
    /// Updates that gave no plan.
    pub failures: u64,
    /// Plans published.
    pub published: u64,
    /// Longest update, ms.
    pub max_update_ms: f64,
    /// Mean update, ms.
    pub mean_update_ms: f64,
    /// Team plans taken from the global MPC (0 for a robot alone).
    pub team_plans: u64,
}

fn yaw_of(q: &[f64]) -> f64 {
    let (x, y, z, w) = (q[3], q[4], q[5], q[6]);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// Runs robot `robot`'s planner until `stop` (or the duration in `args`), following the team's
/// plans when `team` is given.
pub fn run_local(
    args: &HostArgs,
    robot: u32,
    team: Option<&TeamLink>,
    stop: &AtomicBool,
) -> Result<LocalStats, String> {
    let e = |x: link::LinkError| x.to_string();
    let node = link::node(&format!("{PLANNER_NODE_PREFIX}_{robot}")).map_err(e)?;
    let states = link::subscriber(&link::state_port(&node, robot).map_err(e)?).map_err(e)?;
    let plans = link::publisher(&link::plan_port(&node, robot).map_err(e)?).map_err(e)?;
    let mut settings = PlannerSettings::unitree_trot_for(args.kind);
    // Standing on the spot: the route holds the pose the robot is first seen at.
    let route_legs = [RouteSegment::hold(1e9)];
    let gait_params = if args.duty >= 1.0 {
        GaitParams::stand(args.gait_period_s)
    } else {
        GaitParams::trot(args.gait_period_s, args.duty)
    };
    let gait = GaitSchedule::new(0.0, gait_params).map_err(|e| format!("gait: {e}"))?;
    // No terrain receiver on this host yet: flat ground at the start height, 20 m around, its
    // edges 8 cm inside as in the walking tests.
    let floor = TerrainBox::from_bounds(-20.0, 20.0, -20.0, 20.0, -0.5, 0.0);
    let regions = SafeRegions::from_boxes(&[floor], 0.08).map_err(|e| format!("regions: {e}"))?;
    let mut model = args.kind.model();
    let mut team_generation = 0u64;
    if let Some(team) = team {
        settings.mpc.w_base[6] = 1000.0;
        settings.mpc.w_base[7] = 1000.0;
        let end = -team.geometry.base_offset[team.index];
        model
            .try_add_base_point_mass(team.carried_kg, end)
            .map_err(|e| format!("carried mass: {e}"))?;
    }
    let mut planner: Option<RobotPlanner> = None;
    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    let started = Instant::now();
    let mut next = started;
    let mut stats = LocalStats {
        robot,
        ..LocalStats::default()
    };
    let mut total_update_s = 0.0;
    let mut last_t_s = f64::NEG_INFINITY;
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
            next = now;
        }
        let mut newest: Option<RobotStateMsg> = None;
        while let Ok(Some(sample)) = states.receive() {
            if sample.check().is_ok() && sample.header.robot == robot {
                stats.states += 1;
                newest = Some(*sample);
            } else {
                stats.bad_states += 1;
            }
        }
        let Some(state) = newest else { continue };
        if state.t_s <= last_t_s {
            continue;
        }
        last_t_s = state.t_s;
        let planner = match &mut planner {
            Some(p) => p,
            None => {
                // The route starts where the robot is when its first state arrives.
                let start = nalgebra::Vector3::new(state.q[0], state.q[1], state.q[2]);
                let route = Route::new(start, yaw_of(&state.q), &route_legs)
                    .map_err(|e| format!("route: {e}"))?;
                planner.insert(
                    RobotPlanner::new(
                        &model,
                        settings.clone(),
                        regions.clone(),
                        gait.clone(),
                        route,
                    )
                    .map_err(|e| format!("planner: {e}"))?,
                )
            }
        };
        if let Some(team) = team
            && let Some((generation, plan)) = team.slot.newer_than(team_generation)
        {
            team_generation = generation;
            // Refused only when not finite, which an accepted plan is not.
            if let Ok(share) = TeamShare::new(plan, team.geometry, team.index) {
                planner.set_guide(share);
                stats.team_plans += 1;
            }
        }
        let q = ConfigVector::from_column_slice(&state.q);
        let v = TangentVector::from_column_slice(&state.v);
        let t0 = Instant::now();
        let outcome = planner.plan(state.t_s, &q, &v);
        let dt = t0.elapsed().as_secs_f64();
        stats.updates += 1;
        total_update_s += dt;
        stats.max_update_ms = stats.max_update_ms.max(dt * 1e3);
        match outcome.plan {
            Some(plan) => {
                sequence += 1;
                let msg = RobotPlanMsg {
                    header: Header::new(robot, sequence, monotonic_ns()),
                    plan: *plan,
                };
                if link::send(&plans, msg) {
                    stats.published += 1;
                }
            }
            None => stats.failures += 1,
        }
    }
    stats.mean_update_ms = total_update_s * 1e3 / stats.updates.max(1) as f64;
    Ok(stats)
}
