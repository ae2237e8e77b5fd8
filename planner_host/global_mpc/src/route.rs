//! The route the reference follows: a shortest path on a 2D grid around the obstacles the team
//! can neither pass under nor over, so the MPC's barriers never face an obstacle head-on on the
//! straight line to the target (where a barrier's gradient points straight back and the plan
//! stops in front of it, every QP solved: a local minimum).

/// What the route planner gave the reference in an update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RouteStatus {
    /// The straight line to the target: routing is off, there is no target or no obstacle, or
    /// the line is free.
    Direct,
    /// A path around obstacles (its corners are [`GlobalMpc::route`](crate::GlobalMpc::route)).
    Path,
    /// No path to the target exists through the grid: the reference holds the current position
    /// and the team stops.
    Unreachable,
}

/// Tunables of the route planner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RouteSettings {
    /// Plan routes at all (default true). Off: the reference is the straight line.
    pub enabled: bool,
    /// Grid cell size, m (default 0.05). Smaller finds narrower gaps, costs quadratically more.
    pub cell_m: f64,
    /// Clearance kept by the route beyond the collision bodies, m (default 0.10): room for the
    /// MPC to round corners without touching its barriers.
    pub margin_m: f64,
    /// The grid covers the box around the payload and the target grown by this, m (default 2.5).
    pub grid_margin_m: f64,
    /// Re-plan at least every this many updates (default 50: 0.5 s at 100 Hz).
    pub replan_every_updates: usize,
    /// Re-plan when the payload is farther than this from the route, m (default 0.3).
    pub replan_deviation_m: f64,
    /// Stall window, s (default 2.0).
    pub stall_window_s: f64,
    /// Progress along the route that a stall window must show, m (default 0.02).
    pub stall_progress_m: f64,
    /// Within this of the target (x-y) the team is there: no stall, m (default 0.1).
    pub goal_tolerance_m: f64,
}

impl Default for RouteSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            cell_m: 0.05,
            margin_m: 0.10,
            grid_margin_m: 2.5,
            replan_every_updates: 50,
            replan_deviation_m: 0.3,
            stall_window_s: 2.0,
            stall_progress_m: 0.02,
            goal_tolerance_m: 0.1,
        }
    }
}

impl RouteSettings {
    /// True when every value is in range.
    pub fn is_valid(&self) -> bool {
        self.cell_m > 0.0
            && self.cell_m.is_finite()
            && self.margin_m >= 0.0
            && self.margin_m.is_finite()
            && self.grid_margin_m >= 0.0
            && self.grid_margin_m.is_finite()
            && self.replan_every_updates > 0
            && self.replan_deviation_m > 0.0
            && self.stall_window_s > 0.0
            && self.stall_progress_m >= 0.0
            && self.goal_tolerance_m >= 0.0
    }
}
