//! The route in the update: when to re-plan it, the part still ahead as the reference's corners,
//! and the stall watch on the progress along it.

use nalgebra::Vector2;

use super::GlobalMpc;
use crate::reference::{Target, TerrainHeight, yaw_of};
use crate::route::{RouteStatus, TeamShape, nearest_on_polyline};
use crate::team::{N_ROBOTS, PayloadState};

/// Route state between updates.
#[derive(Clone, Debug)]
pub(super) struct RouteState {
    pub(super) status: RouteStatus,
    /// False: re-plan at the next update (obstacles or target changed, reset).
    pub(super) valid: bool,
    /// Updates since the last plan.
    pub(super) age: usize,
    /// Where the payload was when the route was last planned.
    pub(super) planned_from: Vector2<f64>,
    /// Route searches since construction.
    pub(super) searches: usize,
    /// Segment of the path the payload was last nearest to (the search looks ahead of it only).
    pub(super) segment: usize,
    /// Corners the reference goes through: the nearest point of the path, then its remaining
    /// corners (the target is added by the reference).
    pub(super) via: Vec<Vector2<f64>>,
    /// Path length still ahead at the last update, m (`None` right after a (re)plan).
    pub(super) last_remaining: Option<f64>,
    /// Distance made good along the route(s) since the target was set, m.
    pub(super) progress: f64,
    /// Time and progress when progress was last made (by `stall_progress_m`).
    pub(super) anchor: Option<(f64, f64)>,
}

impl RouteState {
    pub(super) fn new() -> Self {
        Self {
            status: RouteStatus::Direct,
            valid: false,
            age: 0,
            planned_from: Vector2::zeros(),
            searches: 0,
            segment: 0,
            via: Vec::with_capacity(64),
            last_remaining: None,
            progress: 0.0,
            anchor: None,
        }
    }

    /// Forget the path and the stall watch (a new target).
    pub(super) fn restart(&mut self) {
        self.valid = false;
        self.last_remaining = None;
        self.progress = 0.0;
        self.anchor = None;
    }
}

impl GlobalMpc {
    /// Re-plans the route if due and sets the reference's corners (`route.via`); returns the
    /// target the reference heads for (the current pose when unreachable) and whether the team
    /// has stalled.
    pub(super) fn update_route(
        &mut self,
        t_s: f64,
        x0: &PayloadState,
        target: &Target,
        terrain: &dyn TerrainHeight,
    ) -> (Target, bool) {
        let rs = self.settings.route;
        let here = x0.p.xy();
        self.route.via.clear();
        let routed = rs.enabled && self.target.is_some() && !self.obstacles.is_empty();
        let mut remaining = (target.position_xy - here).norm();
        if routed {
            let unreachable = self.route.status == RouteStatus::Unreachable;
            // Off the route, or (unreachable: no route) moved away from where it was planned.
            let deviated = if unreachable || self.router.path().is_empty() {
                (here - self.route.planned_from).norm() > rs.replan_deviation_m
            } else {
                nearest_on_polyline(&self.router.path()[self.route.segment..], &here).2
                    > rs.replan_deviation_m
            };
            // An unreachable target is searched again only when something changed (obstacles,
            // target, the team's place): a search that fails explores the whole grid, tens of
            // milliseconds on a course, and would fail the same way.
            let due = !unreachable && self.route.age >= rs.replan_every_updates;
            if !self.route.valid || due || deviated {
                let z =
                    self.geometry.base_offset.iter().map(|c| c.z).sum::<f64>() / N_ROBOTS as f64;
                let team = TeamShape {
                    bodies: &self.spheres,
                    base_offset_z_m: z,
                    height_range_m: (
                        self.settings.robot_height_min_m,
                        self.settings.robot_height_max_m,
                    ),
                };
                self.route.status = self.router.plan(
                    here,
                    yaw_of(&x0.q),
                    target.position_xy,
                    target.yaw_rad,
                    &team,
                    &self.obstacles,
                    terrain,
                );
                self.route.valid = true;
                self.route.searches += 1;
                self.route.planned_from = here;
                self.route.age = 0;
                self.route.segment = 0;
                self.route.last_remaining = None;
            }
            self.route.age += 1;
            if self.route.status == RouteStatus::Path {
                let path = self.router.path();
                let (i, q, _) = nearest_on_polyline(&path[self.route.segment..], &here);
                let i = i + self.route.segment;
                self.route.segment = i;
                self.route.via.push(q);
                // Corners after the nearest point, without the target (the reference adds it).
                self.route
                    .via
                    .extend_from_slice(&path[i + 1..path.len() - 1]);
                remaining = (q - here).norm();
                let mut prev = q;
                for p in path[i + 1..].iter() {
                    remaining += (p - prev).norm();
                    prev = *p;
                }
            }
        } else {
            self.route.status = RouteStatus::Direct;
            self.route.valid = false;
        }
        // Stall watch: progress along the route, counted across re-plans without jumps.
        if let Some(last) = self.route.last_remaining {
            self.route.progress += last - remaining;
        }
        self.route.last_remaining = Some(remaining);
        let at_goal = (target.position_xy - here).norm() <= rs.goal_tolerance_m;
        let anchor = self.route.anchor.get_or_insert((t_s, self.route.progress));
        if at_goal || self.route.progress >= anchor.1 + rs.stall_progress_m {
            *anchor = (t_s, self.route.progress);
        }
        let unreachable = routed && self.route.status == RouteStatus::Unreachable;
        let stalled = !unreachable && !at_goal && t_s - anchor.0 >= rs.stall_window_s;
        if unreachable {
            // No way there: hold the current pose, the team stops.
            (
                Target {
                    position_xy: here,
                    yaw_rad: yaw_of(&x0.q),
                },
                false,
            )
        } else {
            (*target, stalled)
        }
    }

    /// The route's corners from where it was last planned to the target (empty when the target
    /// is unreachable, or before routing).
    pub fn route(&self) -> &[Vector2<f64>] {
        self.router.path()
    }

    /// The route's status at the last update.
    pub fn route_status(&self) -> RouteStatus {
        self.route.status
    }

    /// How many route searches the updates have run since construction (a diagnostic: each
    /// costs milliseconds, see [`RouteSettings::replan_every_updates`]).
    ///
    /// [`RouteSettings::replan_every_updates`]: crate::route::RouteSettings::replan_every_updates
    pub fn route_searches(&self) -> usize {
        self.route.searches
    }
}
