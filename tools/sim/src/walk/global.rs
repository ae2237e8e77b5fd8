//! The global MPC on top of the walking team (paper §III-A over §III-B): at 100 Hz it plans the
//! payload's trajectory from the payload state the robots' estimators give, and each robot's
//! local MPC follows its share of that plan through the rod geometry ([`local_mpc::guide`]).
//!
//! Honest about time as the local MPCs are: the plan computed from the state at `t` (on a
//! thread of its own) reaches the local planners with their first request at `t + 10 ms`, one
//! global period later; until then they follow the previous plan. The loop waits for exactly
//! the plan that is due, so the run does not depend on thread timing.
//!
//! Where the payload is: the global MPC models rod and payload as one rigid body whose origin is
//! the rod's midpoint. Its state is taken from the two robots' estimated bases through the
//! team geometry ([`payload_from_robots`]): the rod ends are the bases minus their offsets
//! `c_i`, the midpoint is the position, the rod's direction gives yaw and roll (the rod's spin
//! about its own axis is not observable from its ends and is taken as level), the mean base
//! velocity the velocity and the ends' relative velocity the angular velocity across the rod.
//!
//! Every update's plan is passed on: an accepted one, or after a rejected update the MPC's own
//! fallback (the last accepted plan braked to rest before anything it would now hit,
//! [`GlobalMpc::trajectory`]), so a team whose global MPC keeps failing slows and stops. The
//! route status and the stall flag of the last update are the run's, and a team stalled or
//! facing an unreachable goal for [`GIVE_UP_S`] ends the run with that status.

use std::sync::Arc;
use std::sync::mpsc;

use global_mpc::nalgebra::{Vector2, Vector3};
pub use global_mpc::payload_from_robots;
use global_mpc::{
    GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle, PayloadInertia, PayloadState,
    PayloadTrajectory, RouteStatus, Target, TeamGeometry,
};
use terrain::ConvexRegion;

/// What the global MPC on top of a team's walk is built with, and where the team goes.
#[derive(Clone, Debug)]
pub struct GlobalPlanning {
    /// The MPC's settings (its reference's nominal height is the payload's, the rod midpoint's,
    /// above the walking surface).
    pub settings: GlobalMpcSettings,
    /// The rod and payload as the controllers believe them (the assumed mass).
    pub inertia: PayloadInertia,
    /// Rod length and each robot's base offset `c_i` from its rod end.
    pub geometry: TeamGeometry,
    /// The obstacles, as in the world.
    pub obstacles: Vec<Obstacle>,
    /// Rod-midpoint x-y points passed in order, the last one the goal, m.
    pub route_xy_m: Vec<[f64; 2]>,
    /// The team's heading at the goal, rad.
    pub goal_yaw_rad: f64,
    /// The goal is reached when the rod midpoint (MuJoCo's) is this close to it, m.
    pub goal_tolerance_m: f64,
    /// A waypoint is passed when the estimated rod midpoint is this close to it, m.
    pub waypoint_radius_m: f64,
    /// Global-MPC update period, in control ticks (8: 100 Hz at the 800 Hz control rate).
    pub period_ticks: u64,
    /// The run ends this long after the goal is reached, s (the team comes to rest there).
    pub settle_s: f64,
}

impl GlobalPlanning {
    /// Checks what the loop cannot run with.
    pub(super) fn validate(&self) -> Result<(), &'static str> {
        if self.route_xy_m.is_empty() {
            return Err("the route has no goal");
        }
        let finite = self
            .route_xy_m
            .iter()
            .flatten()
            .chain([
                &self.goal_yaw_rad,
                &self.goal_tolerance_m,
                &self.waypoint_radius_m,
                &self.settle_s,
            ])
            .all(|v| v.is_finite());
        if !finite
            || self.goal_tolerance_m <= 0.0
            || self.waypoint_radius_m <= 0.0
            || self.settle_s < 0.0
        {
            return Err("route, goal tolerance, waypoint radius or settle time");
        }
        if self.period_ticks == 0 {
            return Err("period_ticks");
        }
        Ok(())
    }
}

/// Height of the walking surface under `(x, y)`, m: the support height at `(x, y)` plus the mean
/// of the support heights around it on a ring of [`FOOTPRINT_RADIUS_M`] less its own, the ground a
/// Unitree robot's four feet stand on when its base is at `(x, y)` whatever its heading.
///
/// The support height at a point is the highest walkable surface under it; over a gap, the lowest
/// surface within [`WALKING_SURFACE_REACH_M`] at its point nearest (the payload is carried over a
/// gap at the height it is carried over the stones); far from every surface, the highest surface
/// anywhere, else 0.
///
/// Why the footprint: a base kept at its height above the ground under its centre alone either
/// stretches its legs past their reach on a step down (with the highest surface in reach, a team
/// of Go1s walked 0.28 m above a landing to its edge, and their front feet found no foothold 9 cm
/// below) or crouches before it (with the lowest, the bases came 5 cm down while all four feet
/// were still on the landing, and a calf, flat under the crouch, came down on the landing's edge).
/// Over the footprint, the base goes down the step as its feet do. On level ground, stones and
/// gaps included, every sample reads the same height, and the result is that height exactly.
pub fn walking_surface_height(surfaces: &[ConvexRegion], x_m: f64, y_m: f64) -> f64 {
    let Some(centre) = support_height(surfaces, &Vector2::new(x_m, y_m)) else {
        let any = surfaces
            .iter()
            .flat_map(|s| s.boundary.iter().map(|v| s.height_at(v)))
            .fold(f64::NEG_INFINITY, f64::max);
        return if any.is_finite() { any } else { 0.0 };
    };
    let (mut deviation_sum, mut samples) = (0.0, 0usize);
    for k in 0..FOOTPRINT_SAMPLES {
        let angle = core::f64::consts::TAU * k as f64 / FOOTPRINT_SAMPLES as f64;
        let p = Vector2::new(
            x_m + FOOTPRINT_RADIUS_M * angle.cos(),
            y_m + FOOTPRINT_RADIUS_M * angle.sin(),
        );
        if let Some(h) = support_height(surfaces, &p) {
            deviation_sum += h - centre;
            samples += 1;
        }
    }
    if samples == 0 {
        centre
    } else {
        centre + deviation_sum / samples as f64
    }
}

/// The support height at `p` ([`walking_surface_height`]): the highest surface under it, else the
/// lowest within [`WALKING_SURFACE_REACH_M`]; `None` when no surface is that close.
fn support_height(surfaces: &[ConvexRegion], p: &Vector2<f64>) -> Option<f64> {
    surface_height_under(surfaces, p.x, p.y).or_else(|| {
        let near = surfaces
            .iter()
            .filter(|s| s.signed_distance(p) <= WALKING_SURFACE_REACH_M)
            .map(|s| s.height_at(&s.closest_point(p)))
            .fold(f64::INFINITY, f64::min);
        near.is_finite().then_some(near)
    })
}

/// Radius of the ring of feet around a base that [`walking_surface_height`] averages over, m:
/// half the hip-to-hip length of a Unitree robot (0.38 m on a Go1, 0.40 m on an A1, 0.48 m on an
/// Aliengo).
pub const FOOTPRINT_RADIUS_M: f64 = 0.2;

/// Points on the ring of [`FOOTPRINT_RADIUS_M`].
const FOOTPRINT_SAMPLES: usize = 16;

/// Height of the highest walkable surface right under `(x, y)`, m; `None` off every surface.
pub fn surface_height_under(surfaces: &[ConvexRegion], x_m: f64, y_m: f64) -> Option<f64> {
    let p = Vector2::new(x_m, y_m);
    terrain::highest_surface(surfaces, &p, 1e-9).map(|s| s.height_at(&p))
}

/// How far around a point [`walking_surface_height`] looks for a walkable top, m: more than half
/// of the widest gap a team steps over (0.2 m in the courses).
pub const WALKING_SURFACE_REACH_M: f64 = 0.25;

/// One update's request.
struct Request {
    t_s: f64,
    state: PayloadState,
    target: Target,
}

/// One update's result.
struct Outcome {
    status: MpcStatus,
    accepted: bool,
    rejection: Option<global_mpc::PlanRejection>,
    route: RouteStatus,
    stalled: bool,
    qp_iterations: usize,
    plan: Arc<PayloadTrajectory>,
    elapsed: std::time::Duration,
}

/// How long a run goes on while the team is stalled or its goal unreachable, s.
pub const GIVE_UP_S: f64 = 3.0;

/// The global MPC's figures over a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GlobalStats {
    /// Updates run.
    pub updates: u64,
    /// Updates whose plan was rejected (the team followed the braked fallback instead).
    pub failures: u64,
    /// Of them, updates whose QP failed.
    pub rejected_qp: u64,
    /// The start was inside a barrier.
    pub rejected_start: u64,
    /// A multiple-shooting defect above tolerance.
    pub rejected_dynamics: u64,
    /// An input beyond its bounds.
    pub rejected_inputs: u64,
    /// Updates whose accepted plan had a reported constraint violation.
    pub constraint_violations: u64,
    /// Updates that followed a route around obstacles.
    pub routed_updates: u64,
    /// Updates that found the goal unreachable.
    pub unreachable_updates: u64,
    /// Updates flagged stalled (no progress along the route).
    pub stalled_updates: u64,
    /// How long the team had been stalled or facing an unreachable goal at the end, s.
    pub stuck_s: f64,
    /// Whether the last update found the goal unreachable.
    pub unreachable: bool,
    /// Whether the last update was flagged stalled.
    pub stalled: bool,
    /// Interior-point iterations, summed over the updates.
    pub qp_iterations: u64,
    /// Largest interior-point iteration count of one update.
    pub qp_iterations_max: u64,
    /// Wall time of the updates, µs, summed (not part of a run's identity).
    pub update_total_us: f64,
    /// Largest wall time of one update, µs.
    pub update_max_us: f64,
    /// Index of the route point the team heads for at the end.
    pub route_point: usize,
}

impl GlobalStats {
    /// Mean wall time of an update, µs.
    pub fn update_mean_us(&self) -> f64 {
        self.update_total_us / self.updates.max(1) as f64
    }
}

/// The loop's side of the global MPC thread.
pub(super) struct GlobalLayer {
    requests: mpsc::Sender<Request>,
    outcomes: mpsc::Receiver<Outcome>,
    pending: bool,
    planning: GlobalPlanning,
    /// The last accepted plan: what the local planners follow.
    plan: Option<Arc<PayloadTrajectory>>,
    stats: GlobalStats,
    control_dt_s: f64,
}

/// Where the team is against the goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct GoalCheck {
    /// Rod midpoint's distance to the goal, m.
    pub distance_m: f64,
    /// Whether the last route point is the one headed for.
    pub heading_for_goal: bool,
}

impl GlobalLayer {
    /// Starts the MPC thread inside `scope`.
    pub(super) fn spawn<'scope>(
        scope: &'scope std::thread::Scope<'scope, '_>,
        planning: GlobalPlanning,
        surfaces: Arc<[ConvexRegion]>,
        control_dt_s: f64,
    ) -> Result<Self, global_mpc::GlobalMpcError> {
        let mut mpc = GlobalMpc::new(
            planning.settings.clone(),
            planning.inertia,
            planning.geometry,
            &planning.obstacles,
        )?;
        let (request_tx, request_rx) = mpsc::channel::<Request>();
        let (outcome_tx, outcomes) = mpsc::channel::<Outcome>();
        scope.spawn(move || {
            let heights = |x: f64, y: f64| walking_surface_height(&surfaces, x, y);
            while let Ok(request) = request_rx.recv() {
                let start = std::time::Instant::now();
                mpc.set_target(request.target);
                let report = mpc.update(request.t_s, &request.state, &heights);
                let outcome = Outcome {
                    status: report.status,
                    accepted: report.plan_accepted,
                    rejection: report.rejection,
                    route: report.route,
                    stalled: report.stalled,
                    qp_iterations: report.qp_iterations,
                    plan: Arc::new(mpc.trajectory().clone()),
                    elapsed: start.elapsed(),
                };
                if outcome_tx.send(outcome).is_err() {
                    break;
                }
            }
        });
        Ok(Self {
            requests: request_tx,
            outcomes,
            pending: false,
            planning,
            plan: None,
            stats: GlobalStats::default(),
            control_dt_s,
        })
    }

    /// Whether tick `k` is a global-MPC tick.
    pub(super) fn due(&self, k: u64) -> bool {
        k.is_multiple_of(self.planning.period_ticks)
    }

    /// Collects the plan due at this tick (requested one period ago): the accepted plan or the
    /// fallback (module docs); `None` when nothing was requested. `Err` when the thread
    /// stopped.
    pub(super) fn collect(&mut self) -> Result<Option<Arc<PayloadTrajectory>>, ()> {
        if !self.pending {
            return Ok(None);
        }
        let outcome = self.outcomes.recv().map_err(|_| ())?;
        self.pending = false;
        let s = &mut self.stats;
        s.updates += 1;
        s.qp_iterations += outcome.qp_iterations as u64;
        s.qp_iterations_max = s.qp_iterations_max.max(outcome.qp_iterations as u64);
        let us = outcome.elapsed.as_secs_f64() * 1e6;
        s.update_total_us += us;
        s.update_max_us = s.update_max_us.max(us);
        if !outcome.accepted {
            s.failures += 1;
            use global_mpc::PlanRejection as R;
            match outcome.rejection {
                Some(R::QpFailed(_)) => s.rejected_qp += 1,
                Some(R::InfeasibleStart) => s.rejected_start += 1,
                Some(R::DynamicsDefect { .. }) => s.rejected_dynamics += 1,
                Some(R::InputBounds { .. }) => s.rejected_inputs += 1,
                _ => {}
            }
        } else if outcome.status == MpcStatus::ConstraintViolation {
            s.constraint_violations += 1;
        }
        s.unreachable = outcome.route == RouteStatus::Unreachable;
        s.stalled = outcome.stalled;
        s.routed_updates += u64::from(outcome.route == RouteStatus::Path);
        s.unreachable_updates += u64::from(s.unreachable);
        s.stalled_updates += u64::from(s.stalled);
        let period_s = self.planning.period_ticks as f64 * self.control_dt_s;
        s.stuck_s = if s.unreachable || s.stalled {
            s.stuck_s + period_s
        } else {
            0.0
        };
        self.plan = Some(outcome.plan.clone());
        Ok(Some(outcome.plan))
    }

    /// Requests the update from the robots' estimated bases at `t_s`; advances along the route
    /// first when the estimated midpoint is near the point headed for.
    pub(super) fn request(
        &mut self,
        t_s: f64,
        bases: [(Vector3<f64>, Vector3<f64>); 2],
    ) -> Result<(), ()> {
        let state = payload_from_robots(&self.planning.geometry, bases);
        let route = &self.planning.route_xy_m;
        let i = &mut self.stats.route_point;
        while *i + 1 < route.len()
            && (state.p.xy() - Vector2::from(route[*i])).norm() < self.planning.waypoint_radius_m
        {
            *i += 1;
        }
        let point = Vector2::from(route[*i]);
        let target = Target {
            position_xy: point,
            // Heading on between waypoints; the goal's heading at the goal.
            yaw_rad: if *i + 1 == route.len() {
                self.planning.goal_yaw_rad
            } else {
                global_mpc::reference::yaw_of(&state.q)
            },
        };
        self.requests
            .send(Request { t_s, state, target })
            .map_err(|_| ())?;
        self.pending = true;
        Ok(())
    }

    /// Waits for an update still running (the end of a run).
    pub(super) fn drain(&mut self) {
        if self.pending {
            let _ = self.outcomes.recv();
            self.pending = false;
        }
    }

    /// The rod midpoint `midpoint` (world, m) against the goal.
    pub(super) fn goal_check(&self, midpoint: &Vector3<f64>) -> GoalCheck {
        let route = &self.planning.route_xy_m;
        let goal = Vector2::from(route[route.len() - 1]);
        GoalCheck {
            distance_m: (midpoint.xy() - goal).norm(),
            heading_for_goal: self.stats.route_point + 1 == route.len(),
        }
    }

    /// The plan the local planners follow.
    pub(super) fn plan(&self) -> Option<&Arc<PayloadTrajectory>> {
        self.plan.as_ref()
    }

    /// The settings.
    pub(super) fn planning(&self) -> &GlobalPlanning {
        &self.planning
    }

    /// The figures so far.
    pub(super) fn stats(&self) -> &GlobalStats {
        &self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain::TerrainBox;

    #[test]
    fn a_gap_reads_the_height_of_the_stones_around_it() {
        let regions = |boxes: &[TerrainBox]| {
            terrain::SafeRegions::from_boxes(boxes, 0.0)
                .unwrap()
                .regions()
                .to_vec()
        };
        let stones = regions(&[
            TerrainBox::from_bounds(0.0, 0.45, -1.0, 1.0, -0.6, 0.1),
            TerrainBox::from_bounds(0.6, 1.05, -1.0, 1.0, -0.6, 0.1),
        ]);
        let top = stones[0].height_at(&Vector2::zeros());
        assert!((top - 0.1).abs() < 1e-12);
        // Over the gap between the stones (not the pit's −0.6), and on a stone.
        assert_eq!(walking_surface_height(&stones, 0.52, 0.0), top);
        assert_eq!(walking_surface_height(&stones, 0.2, 0.5), top);
        assert_eq!(surface_height_under(&stones, 0.2, 0.5), Some(top));
        assert_eq!(surface_height_under(&stones, 0.52, 0.0), None);
        // Far from every stone: the highest surface; no stones at all: 0.
        let higher = regions(&[
            TerrainBox::from_bounds(0.0, 0.45, -1.0, 1.0, -0.6, 0.1),
            TerrainBox::from_bounds(3.0, 4.0, 3.0, 4.0, -0.6, 0.3),
        ]);
        assert_eq!(walking_surface_height(&higher, 0.2, 0.0), top);
        assert!((walking_surface_height(&higher, 9.0, 9.0) - 0.3).abs() < 1e-12);
        assert_eq!(walking_surface_height(&[], 0.0, 0.0), 0.0);
        // On a slope, the mean over the ring is the height at the centre.
        let slope = terrain::ConvexRegion::new(
            &[
                Vector2::new(0.0, 0.0),
                Vector2::new(2.0, 0.0),
                Vector2::new(2.0, 1.0),
                Vector2::new(0.0, 1.0),
            ],
            Vector3::new(-0.1, 0.0, 1.0),
            0.0,
        )
        .unwrap();
        let h = walking_surface_height(core::slice::from_ref(&slope), 1.0, 0.5);
        assert!((h - 0.1).abs() < 1e-12, "{h}");
    }

    /// A landing at 0.27 m above a tread at 0.18 m (edge at x = 5): the walking surface goes down
    /// the step over the footprint, not all at once at either end of it.
    #[test]
    fn a_step_down_is_walked_down_over_the_footprint() {
        let surfaces = terrain::SafeRegions::from_boxes(
            &[
                TerrainBox::from_bounds(3.5, 5.0, -1.5, 1.5, -0.1, 0.27),
                TerrainBox::from_bounds(5.0, 5.3, -1.5, 1.5, -0.1, 0.18),
            ],
            0.0,
        )
        .unwrap()
        .regions()
        .to_vec();
        let h = |x: f64| walking_surface_height(&surfaces, x, 0.0);
        let r = FOOTPRINT_RADIUS_M;
        // Every foot on the landing: its height.
        assert_eq!(h(5.0 - r - 0.01), 0.27);
        // Feet on both: between the two, the more so the more feet are down.
        let (before, at, after) = (h(5.0 - r / 2.0), h(5.0), h(5.0 + r / 2.0));
        assert!(0.18 < after && after < at && at < before && before < 0.27);
        assert!((at - 0.225).abs() < 0.01, "{at}");
        // Every foot on the tread: its height.
        assert_eq!(h(5.0 + r + 0.01), 0.18);
    }
}
