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
    /// Re-plan at least every this many updates (default 50: 0.5 s at 100 Hz; a re-plan of the
    /// 14 m paper course takes about 4 ms). Not while the target is unreachable: that is
    /// searched again when the obstacles or the target change or the team moves by
    /// `replan_deviation_m` (a failing search explores the whole grid, about 25 ms there).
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

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use nalgebra::{Rotation2, Vector2};

use crate::obstacles::{CollisionSphere, Obstacle};
use crate::reference::TerrainHeight;

/// Most cells a grid may have; a longer way is searched on coarser cells (the cell size grows
/// until the grid fits).
pub const MAX_ROUTE_CELLS: usize = 250_000;

/// The team as the route planner sees it: its collision bodies projected on the ground, each
/// with its height relative to the robots' base height.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FootBody {
    /// Centre (or the capsule's middle) in the payload frame's x-y, m.
    offset_xy: Vector2<f64>,
    /// World-aligned x-y offset, m.
    world_xy: Vector2<f64>,
    /// Capsule half axis in the payload frame's x-y, m (zero for a sphere).
    half_axis_xy: Vector2<f64>,
    /// The MPC's clearance radius, m (the route's margin is added on the ground only: the
    /// heights are the MPC's own bounds, exactly).
    radius_m: f64,
    /// Height of the centre above the robots' bases, m.
    dz_m: f64,
}

/// An obstacle's footprint on the ground and its vertical extent.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shape2 {
    /// Disc (centre, radius).
    Disc(Vector2<f64>, f64),
    /// Axis-aligned rectangle (centre, half extents).
    Rect(Vector2<f64>, Vector2<f64>),
    /// 2D capsule (ends, radius).
    Capsule(Vector2<f64>, Vector2<f64>, f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Footprint2 {
    shape: Shape2,
    bottom_z: f64,
    top_z: f64,
}

fn footprint_of(o: &Obstacle) -> Footprint2 {
    let shape = match o {
        Obstacle::Sphere { center, radius_m } => Shape2::Disc(center.xy(), *radius_m),
        Obstacle::Box {
            center,
            half_extents,
        } => Shape2::Rect(center.xy(), half_extents.xy()),
        Obstacle::Bar { a, b, radius_m } => Shape2::Capsule(a.xy(), b.xy(), *radius_m),
    };
    Footprint2 {
        shape,
        bottom_z: o.bottom_z(),
        top_z: o.top_z(),
    }
}

/// Distance from point `p` to segment `a`–`b` in the plane.
fn point_segment(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * ab)).norm()
}

fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// True when the segments `a`–`b` and `c`–`d` cross or touch.
fn segments_intersect(
    a: &Vector2<f64>,
    b: &Vector2<f64>,
    c: &Vector2<f64>,
    d: &Vector2<f64>,
) -> bool {
    let (r, s) = (b - a, d - c);
    let den = cross(&r, &s);
    if den.abs() < 1e-15 {
        return false; // parallel: the end-point distances below are exact then
    }
    let t = cross(&(c - a), &s) / den;
    let u = cross(&(c - a), &r) / den;
    (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)
}

/// Distance between segments `a`–`b` and `c`–`d` in the plane (0 when they cross).
fn segment_segment(a: &Vector2<f64>, b: &Vector2<f64>, c: &Vector2<f64>, d: &Vector2<f64>) -> f64 {
    if segments_intersect(a, b, c, d) {
        return 0.0;
    }
    point_segment(a, c, d)
        .min(point_segment(b, c, d))
        .min(point_segment(c, a, b))
        .min(point_segment(d, a, b))
}

/// Distance from point `p` to the rectangle (0 inside).
fn point_rect(p: &Vector2<f64>, c: &Vector2<f64>, h: &Vector2<f64>) -> f64 {
    ((p - c).abs() - h).map(|v| v.max(0.0)).norm()
}

/// Distance from the segment `a`–`b` to a footprint (0 when they overlap).
fn segment_shape(a: &Vector2<f64>, b: &Vector2<f64>, shape: &Shape2) -> f64 {
    match shape {
        Shape2::Disc(c, r) => (point_segment(c, a, b) - r).max(0.0),
        Shape2::Capsule(p, q, r) => (segment_segment(a, b, p, q) - r).max(0.0),
        Shape2::Rect(c, h) => {
            let d = point_rect(a, c, h).min(point_rect(b, c, h));
            if d == 0.0 || a == b {
                return d;
            }
            let corners = [
                Vector2::new(c.x - h.x, c.y - h.y),
                Vector2::new(c.x + h.x, c.y - h.y),
                Vector2::new(c.x + h.x, c.y + h.y),
                Vector2::new(c.x - h.x, c.y + h.y),
            ];
            let mut m = d;
            for i in 0..4 {
                let (p, q) = (&corners[i], &corners[(i + 1) % 4]);
                if segments_intersect(a, b, p, q) {
                    return 0.0;
                }
                m = m.min(point_segment(p, a, b));
            }
            m
        }
    }
}

/// Occupancy of a cell, computed when the search first asks.
const UNKNOWN: u8 = 0;
const FREE: u8 = 1;
const BLOCKED: u8 = 2;

/// Grid search of the team's way to the target around the obstacles it can neither pass under
/// nor over, and the smoothed path.
///
/// **Blocking.** The team is its collision bodies (payload sphere, robot spheres, rod capsule)
/// with the MPC's clearance radii (plus [`RouteSettings::margin_m`] on the ground), placed at a cell with the
/// payload's x-y there and its heading fixed: the reference keeps the yaw it turns to (the
/// target's) whatever the path's direction, so the team does not turn with the path and its
/// footprint is the same rectangle-like shape at every cell. While it turns from the current
/// yaw to the target's, every yaw in between (steps ≤ 0.2 rad) must fit. An obstacle meets a
/// body where their ground footprints (disc, rectangle or 2D capsule; a sphere's full disc)
/// come closer than the body's radius. Vertically, the team's one free height is the robots'
/// base height `h ∈ [robot_height_min, robot_height_max]` above the terrain (the payload and the
/// rod sit at a fixed height above the bases, the rod level). Body `i` with its centre `e_i`
/// above the bases and radius `r_i` clears an obstacle spanning `[z_bot, z_top]` when
/// `h + e_i + r_i ≤ z_bot` (under) or `h + e_i − r_i ≥ z_top` (over); all bodies meeting one
/// obstacle pass it the same way. The cell is blocked when no single `h` lets every body pass
/// every obstacle it meets: so a hanging box or wall high enough to pass under at some allowed
/// height (not only the nominal one) does not block, a bar standing from the ground to above
/// the team does.
///
/// **Search.** A* on 8-connected cells of [`RouteSettings::cell_m`] over the box around the
/// start and the target grown by [`RouteSettings::grid_margin_m`], with the octile distance as
/// heuristic. Cells within `margin_m` + 2 cells of the start or the target may be blocked (the
/// team may start or end closer to an obstacle than the route's margin); a target that the
/// bodies themselves (without the margin) cannot reach, or no way, is unreachable. The cell
/// path is smoothed by shortcuts along lines of sight (every cell on the line, at half-cell
/// steps, free), leaving the corners.
#[derive(Clone, Debug)]
pub struct RoutePlanner {
    settings: RouteSettings,
    bodies: Vec<FootBody>,
    yaws: Vec<f64>,
    obstacles: Vec<Footprint2>,
    /// Per obstacle: `(under, over)` bounds on h of the bodies meeting it (scratch).
    bounds: Vec<(f64, f64)>,
    h_range: (f64, f64),
    /// How far any body reaches from the payload on the ground, m.
    reach_m: f64,
    ground_default: f64,
    origin: Vector2<f64>,
    cell_m: f64,
    nx: usize,
    ny: usize,
    occupancy: Vec<u8>,
    cost: Vec<f64>,
    parent: Vec<u32>,
    closed: Vec<bool>,
    heap: BinaryHeap<Reverse<(u64, u64, u32)>>,
    cells: Vec<u32>,
    path: Vec<Vector2<f64>>,
}

/// The team as the route planner takes it.
#[derive(Clone, Copy, Debug)]
pub struct TeamShape<'a> {
    /// The MPC's collision bodies.
    pub bodies: &'a [CollisionSphere],
    /// The robots' base offset `c_i` (world-aligned, from the rod end), m; the mean z is used.
    pub base_offset_z_m: f64,
    /// Robot base height range above the terrain, m.
    pub height_range_m: (f64, f64),
}

impl RoutePlanner {
    /// A planner with no path yet.
    pub fn new(settings: RouteSettings) -> Self {
        Self {
            settings,
            bodies: Vec::new(),
            yaws: Vec::new(),
            obstacles: Vec::new(),
            bounds: Vec::new(),
            h_range: (0.0, 0.0),
            reach_m: 0.0,
            ground_default: 0.0,
            origin: Vector2::zeros(),
            cell_m: settings.cell_m,
            nx: 0,
            ny: 0,
            occupancy: Vec::new(),
            cost: Vec::new(),
            parent: Vec::new(),
            closed: Vec::new(),
            heap: BinaryHeap::new(),
            cells: Vec::new(),
            path: Vec::new(),
        }
    }

    /// The last path's corners from the start to the target (empty when unreachable).
    pub fn path(&self) -> &[Vector2<f64>] {
        &self.path
    }

    /// Plans the way from `start_xy` (payload, yaw `start_yaw`) to `target_xy` (yaw
    /// `target_yaw`) for `team` among `obstacles` over `terrain`. On success [`Self::path`]
    /// holds the corners, start and target included; [`RouteStatus::Direct`] when that is the
    /// straight line.
    #[allow(clippy::too_many_arguments)]
    pub fn plan(
        &mut self,
        start_xy: Vector2<f64>,
        start_yaw: f64,
        target_xy: Vector2<f64>,
        target_yaw: f64,
        team: &TeamShape<'_>,
        obstacles: &[Obstacle],
        terrain: &dyn TerrainHeight,
    ) -> RouteStatus {
        self.path.clear();
        self.setup(
            start_xy, start_yaw, target_xy, target_yaw, team, obstacles, terrain,
        );
        let start = self.cell_of(&start_xy);
        let goal = self.cell_of(&target_xy);
        // A target the team's bodies themselves (without the route's margin) cannot reach.
        if self.blocked_with(&target_xy, terrain, 0.0) {
            return RouteStatus::Unreachable;
        }
        if !self.search(start, goal, terrain) {
            return RouteStatus::Unreachable;
        }
        self.smooth(start_xy, target_xy, terrain);
        if self.path.len() <= 2 {
            RouteStatus::Direct
        } else {
            RouteStatus::Path
        }
    }

    /// True when the team placed with its payload at `xy` meets an obstacle it cannot pass at
    /// any allowed height (the blocking rule of [`RoutePlanner`]), after a [`Self::plan`] set
    /// the team and the obstacles up.
    pub fn is_blocked_at(&mut self, xy: Vector2<f64>, terrain: &dyn TerrainHeight) -> bool {
        self.blocked_xy(&xy, terrain)
    }

    #[allow(clippy::too_many_arguments)]
    fn setup(
        &mut self,
        start_xy: Vector2<f64>,
        start_yaw: f64,
        target_xy: Vector2<f64>,
        target_yaw: f64,
        team: &TeamShape<'_>,
        obstacles: &[Obstacle],
        terrain: &dyn TerrainHeight,
    ) {
        self.bodies.clear();
        self.bodies.extend(team.bodies.iter().map(|b| FootBody {
            offset_xy: b.offset_payload.xy(),
            world_xy: b.offset_world.xy(),
            half_axis_xy: b.half_axis_payload.xy(),
            radius_m: b.radius_m,
            dz_m: b.offset_payload.z + b.offset_world.z - team.base_offset_z_m,
        }));
        // How far from the payload any body reaches on the ground, m.
        self.reach_m = self
            .bodies
            .iter()
            .map(|b| (b.offset_xy + b.world_xy).norm() + b.half_axis_xy.norm() + b.radius_m)
            .fold(0.0, f64::max);
        self.obstacles.clear();
        self.obstacles.extend(obstacles.iter().map(footprint_of));
        self.bounds.clear();
        self.bounds.resize(obstacles.len(), (0.0, 0.0));
        self.h_range = team.height_range_m;
        self.yaws.clear();
        self.yaws.reserve(32);
        let turn = crate::reference::wrap_angle(target_yaw - start_yaw);
        // Under 0.02 rad (1 cm at the rod's end) the footprints are the same: the target's yaw.
        if turn.abs() < 0.02 {
            self.yaws.push(target_yaw);
        } else {
            let steps = (turn.abs() / 0.2).ceil() as usize;
            for i in 0..=steps {
                self.yaws.push(start_yaw + i as f64 / steps as f64 * turn);
            }
        }
        let g = terrain.height_at(start_xy.x, start_xy.y);
        self.ground_default = if g.is_finite() { g } else { 0.0 };
        let grow = self.settings.grid_margin_m;
        let lo = start_xy.inf(&target_xy).add_scalar(-grow);
        let hi = start_xy.sup(&target_xy).add_scalar(grow);
        let mut cell = self.settings.cell_m;
        let (mut nx, mut ny);
        loop {
            nx = ((hi.x - lo.x) / cell).ceil() as usize + 1;
            ny = ((hi.y - lo.y) / cell).ceil() as usize + 1;
            if nx * ny <= MAX_ROUTE_CELLS {
                break;
            }
            cell *= 1.5;
        }
        self.cell_m = cell;
        self.nx = nx;
        self.ny = ny;
        self.origin = lo;
        let n = nx * ny;
        // Capacity for a grid 1 m larger on every side, so that the re-plans of a team that
        // moves off the first grid's box (sideways round an obstacle) do not allocate
        // (reserve is a no-op when there is room).
        let pad = (2.0 / cell).ceil() as usize;
        let cap = ((nx + pad) * (ny + pad)).min(MAX_ROUTE_CELLS);
        self.occupancy.clear();
        self.occupancy.reserve(cap);
        self.occupancy.resize(n, UNKNOWN);
        self.cost.clear();
        self.cost.reserve(cap);
        self.cost.resize(n, f64::INFINITY);
        self.parent.clear();
        self.parent.reserve(cap);
        self.parent.resize(n, u32::MAX);
        self.closed.clear();
        self.closed.reserve(cap);
        self.closed.resize(n, false);
        self.heap.clear();
        self.heap.reserve(cap);
        self.cells.clear();
        self.cells.reserve(4 * (nx + ny + pad));
        self.path.reserve(64);
    }

    fn cell_of(&self, xy: &Vector2<f64>) -> usize {
        let ix =
            (((xy.x - self.origin.x) / self.cell_m).round().max(0.0) as usize).min(self.nx - 1);
        let iy =
            (((xy.y - self.origin.y) / self.cell_m).round().max(0.0) as usize).min(self.ny - 1);
        iy * self.nx + ix
    }

    fn center(&self, cell: usize) -> Vector2<f64> {
        let (ix, iy) = (cell % self.nx, cell / self.nx);
        self.origin + Vector2::new(ix as f64, iy as f64) * self.cell_m
    }

    fn blocked(&mut self, cell: usize, terrain: &dyn TerrainHeight) -> bool {
        if self.occupancy[cell] == UNKNOWN {
            let c = self.center(cell);
            self.occupancy[cell] = if self.blocked_xy(&c, terrain) {
                BLOCKED
            } else {
                FREE
            };
        }
        self.occupancy[cell] == BLOCKED
    }

    fn blocked_xy(&mut self, xy: &Vector2<f64>, terrain: &dyn TerrainHeight) -> bool {
        self.blocked_with(xy, terrain, self.settings.margin_m)
    }

    fn blocked_with(
        &mut self,
        xy: &Vector2<f64>,
        terrain: &dyn TerrainHeight,
        margin: f64,
    ) -> bool {
        let g = terrain.height_at(xy.x, xy.y);
        let ground = if g.is_finite() {
            g
        } else {
            self.ground_default
        };
        for &yaw in &self.yaws {
            let rot = Rotation2::new(yaw);
            let mut any = false;
            for (j, o) in self.obstacles.iter().enumerate() {
                let (mut under, mut over) = (f64::INFINITY, f64::NEG_INFINITY);
                // Most cells are far from every obstacle: one distance rules all bodies out.
                if segment_shape(xy, xy, &o.shape) >= self.reach_m + margin {
                    self.bounds[j] = (under, over);
                    continue;
                }
                for b in &self.bodies {
                    let c = xy + rot * b.offset_xy + b.world_xy;
                    let h = rot * b.half_axis_xy;
                    if segment_shape(&(c - h), &(c + h), &o.shape) < b.radius_m + margin {
                        under = under.min(o.bottom_z - ground - b.dz_m - b.radius_m);
                        over = over.max(o.top_z - ground - b.dz_m + b.radius_m);
                    }
                }
                if under.is_finite() {
                    any = true;
                }
                self.bounds[j] = (under, over);
            }
            if !any {
                continue;
            }
            // A height that passes every met obstacle, under or over: if one exists, one of
            // the intervals' ends (or the range's) is one.
            let (h_lo, h_hi) = self.h_range;
            let ok = |h: f64| {
                h >= h_lo - 1e-12
                    && h <= h_hi + 1e-12
                    && self
                        .bounds
                        .iter()
                        .all(|&(u, o)| !u.is_finite() || h <= u || h >= o)
            };
            let fits = ok(h_lo)
                || ok(h_hi)
                || self
                    .bounds
                    .iter()
                    .any(|&(u, o)| u.is_finite() && (ok(u) || ok(o)));
            if !fits {
                return true;
            }
        }
        false
    }

    /// A*; the cell path (goal first) in `cells`. False when the goal cannot be reached.
    fn search(&mut self, start: usize, goal: usize, terrain: &dyn TerrainHeight) -> bool {
        let cell = self.cell_m;
        let escape = self.settings.margin_m + 2.0 * cell;
        let start_xy = self.center(start);
        let goal_xy = self.center(goal);
        let h = |p: Vector2<f64>| {
            let d = (p - goal_xy).abs();
            let (a, b) = (d.x.max(d.y), d.x.min(d.y));
            (a - b) + std::f64::consts::SQRT_2 * b
        };
        self.cost[start] = 0.0;
        self.heap
            .push(Reverse((h(start_xy).to_bits(), u64::MAX, start as u32)));
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        while let Some(Reverse((_, _, c))) = self.heap.pop() {
            let c = c as usize;
            if self.closed[c] {
                continue;
            }
            if c == goal {
                self.cells.clear();
                let mut k = goal;
                while k != start {
                    self.cells.push(k as u32);
                    k = self.parent[k] as usize;
                }
                self.cells.push(start as u32);
                return true;
            }
            self.closed[c] = true;
            let (ix, iy) = ((c % self.nx) as isize, (c / self.nx) as isize);
            for (dx, dy) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let (jx, jy) = (ix + dx, iy + dy);
                if jx < 0 || jy < 0 || jx >= nx || jy >= ny {
                    continue;
                }
                let nb = (jy * nx + jx) as usize;
                if self.closed[nb] {
                    continue;
                }
                let p = self.center(nb);
                if self.blocked(nb, terrain)
                    && (p - start_xy).norm() > escape
                    && (p - goal_xy).norm() > escape
                {
                    continue;
                }
                let step = if dx != 0 && dy != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                } * cell;
                let g = self.cost[c] + step;
                if g < self.cost[nb] {
                    self.cost[nb] = g;
                    self.parent[nb] = c as u32;
                    // Ties in f go to the deeper cell (larger g): far fewer expansions on open
                    // ground, where many cells share the same f.
                    self.heap.push(Reverse((
                        (g + h(p)).to_bits(),
                        u64::MAX - g.to_bits(),
                        nb as u32,
                    )));
                }
            }
        }
        false
    }

    /// True when every cell along `a`–`b` (half-cell steps) is free.
    fn line_free(
        &mut self,
        a: &Vector2<f64>,
        b: &Vector2<f64>,
        terrain: &dyn TerrainHeight,
    ) -> bool {
        let steps = ((b - a).norm() / (0.5 * self.cell_m)).ceil() as usize;
        for i in 0..=steps {
            let t = if steps == 0 {
                0.0
            } else {
                i as f64 / steps as f64
            };
            let c = self.cell_of(&(a + t * (b - a)));
            if self.blocked(c, terrain) {
                return false;
            }
        }
        true
    }

    /// Shortcuts the cell path (in `cells`, goal first) along lines of sight into `path`.
    fn smooth(
        &mut self,
        start_xy: Vector2<f64>,
        target_xy: Vector2<f64>,
        terrain: &dyn TerrainHeight,
    ) {
        self.cells.reverse();
        self.path.push(start_xy);
        let n = self.cells.len();
        // The first free cell of the path: the start may be inside the blocked margin.
        let mut i = 0;
        while i + 1 < n && self.blocked(self.cells[i] as usize, terrain) {
            i += 1;
        }
        if i > 0 {
            let p = self.center(self.cells[i] as usize);
            self.path.push(p);
        }
        let mut anchor = self.center(self.cells[i] as usize);
        while i + 1 < n {
            let mut j = i + 1;
            while j + 1 < n {
                let q = self.center(self.cells[j + 1] as usize);
                if !self.line_free(&anchor, &q, terrain) {
                    break;
                }
                j += 1;
            }
            if j + 1 >= n {
                break;
            }
            anchor = self.center(self.cells[j] as usize);
            self.path.push(anchor);
            i = j;
        }
        self.path.push(target_xy);
    }
}

/// A point at arc length `s` along the polyline `points` (clamped to its ends).
pub fn point_along(points: &[Vector2<f64>], s: f64) -> Vector2<f64> {
    let mut left = s.max(0.0);
    for w in points.windows(2) {
        let len = (w[1] - w[0]).norm();
        if left <= len && len > 0.0 {
            return w[0] + (w[1] - w[0]) * (left / len);
        }
        left -= len;
    }
    points.last().copied().unwrap_or_else(Vector2::zeros)
}

/// Length of the polyline, m.
pub fn polyline_length(points: &[Vector2<f64>]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The point of the polyline nearest to `p`: `(segment index, point, distance)`.
pub fn nearest_on_polyline(
    points: &[Vector2<f64>],
    p: &Vector2<f64>,
) -> (usize, Vector2<f64>, f64) {
    let mut best = (0, points.first().copied().unwrap_or(*p), f64::INFINITY);
    for (i, w) in points.windows(2).enumerate() {
        let ab = w[1] - w[0];
        let len2 = ab.norm_squared();
        let t = if len2 > 0.0 {
            ((p - w[0]).dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = w[0] + t * ab;
        let d = (p - q).norm();
        if d < best.2 {
            best = (i, q, d);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::FlatGround;
    use nalgebra::Vector3;

    /// The 2D distances against sampling both shapes' boundaries and interiors.
    #[test]
    fn segment_to_footprint_distances_match_brute_force() {
        let shapes = [
            Shape2::Disc(Vector2::new(1.0, 0.5), 0.3),
            Shape2::Rect(Vector2::new(1.0, 0.0), Vector2::new(0.2, 0.4)),
            Shape2::Capsule(Vector2::new(0.5, -1.0), Vector2::new(1.5, 1.0), 0.05),
        ];
        let inside = |s: &Shape2, p: &Vector2<f64>| match s {
            Shape2::Disc(c, r) => (p - c).norm() - r,
            Shape2::Rect(c, h) => {
                let q = (p - c).abs() - h;
                if q.max() > 0.0 {
                    q.map(|v| v.max(0.0)).norm()
                } else {
                    q.max()
                }
            }
            Shape2::Capsule(a, b, r) => point_segment(p, a, b) - r,
        };
        let segments = [
            (Vector2::new(0.0, -1.0), Vector2::new(0.0, 1.0)),
            (Vector2::new(0.0, 0.0), Vector2::new(2.0, 0.1)),
            (Vector2::new(1.6, -0.6), Vector2::new(2.0, 0.9)),
            (Vector2::new(0.3, 0.9), Vector2::new(0.3, 0.9)),
        ];
        for s in &shapes {
            for (a, b) in &segments {
                let brute = (0..=4000)
                    .map(|i| inside(s, &(a + (i as f64 / 4000.0) * (b - a))))
                    .fold(f64::INFINITY, f64::min)
                    .max(0.0);
                let d = segment_shape(a, b, s);
                assert!((d - brute).abs() < 1e-3, "{s:?} {a} {b}: {d} vs {brute}");
            }
        }
    }

    fn one_sphere_team() -> Vec<CollisionSphere> {
        vec![CollisionSphere {
            body: crate::Body::Payload,
            offset_payload: Vector3::zeros(),
            offset_world: Vector3::zeros(),
            radius_m: 0.1,
            half_axis_payload: Vector3::zeros(),
        }]
    }

    /// Blocking by height: an obstacle blocks only when no base height in the range passes all
    /// bodies under or over it.
    #[test]
    fn obstacles_block_only_when_no_allowed_height_passes_them() {
        let bodies = one_sphere_team();
        let team = TeamShape {
            bodies: &bodies,
            base_offset_z_m: 0.0,
            height_range_m: (0.2, 0.5),
        };
        let mut planner = RoutePlanner::new(RouteSettings {
            margin_m: 0.0,
            ..Default::default()
        });
        let at = Vector2::new(1.0, 0.0);
        let cases = [
            // Hanging 0.31 m up: under at h = 0.21.
            (
                Vector3::new(0.9, -1.0, 0.31),
                Vector3::new(1.1, 1.0, 1.0),
                false,
            ),
            // Hanging 0.29 m up: the sphere's top is at 0.30 at the lowest height.
            (
                Vector3::new(0.9, -1.0, 0.29),
                Vector3::new(1.1, 1.0, 1.0),
                true,
            ),
            // Standing 0.39 m high: over at h = 0.49.
            (
                Vector3::new(0.9, -1.0, 0.0),
                Vector3::new(1.1, 1.0, 0.39),
                false,
            ),
            // Standing 0.41 m high: no way over.
            (
                Vector3::new(0.9, -1.0, 0.0),
                Vector3::new(1.1, 1.0, 0.41),
                true,
            ),
            // Beside, 0.11 m off the centre: no contact.
            (
                Vector3::new(1.11, -1.0, 0.0),
                Vector3::new(1.5, 1.0, 2.0),
                false,
            ),
        ];
        for (lo, hi, blocks) in cases {
            let o = [Obstacle::box_from_corners(lo, hi)];
            planner.plan(at, 0.0, at, 0.0, &team, &o, &FlatGround(0.0));
            assert_eq!(
                planner.is_blocked_at(at, &FlatGround(0.0)),
                blocks,
                "{lo} – {hi}"
            );
        }
        // A hanging box passable under (h ≤ 0.26) and a standing one passable over (h ≥ 0.45):
        // each alone does not block, together no single height passes both.
        let under_low =
            Obstacle::box_from_corners(Vector3::new(0.9, -1.0, 0.36), Vector3::new(1.1, 1.0, 1.0));
        let standing = Obstacle::box_from_corners(
            Vector3::new(0.95, -1.0, 0.0),
            Vector3::new(1.05, 1.0, 0.35),
        );
        planner.plan(
            at,
            0.0,
            at,
            0.0,
            &team,
            &[under_low, standing],
            &FlatGround(0.0),
        );
        assert!(planner.is_blocked_at(at, &FlatGround(0.0)));
        planner.plan(at, 0.0, at, 0.0, &team, &[standing], &FlatGround(0.0));
        assert!(!planner.is_blocked_at(at, &FlatGround(0.0)));
    }

    #[test]
    fn polyline_helpers() {
        let line = [
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 0.0),
            Vector2::new(1.0, 2.0),
        ];
        assert!((polyline_length(&line) - 3.0).abs() < 1e-12);
        assert!((point_along(&line, 2.0) - Vector2::new(1.0, 1.0)).norm() < 1e-12);
        assert_eq!(point_along(&line, 9.0), line[2]);
        let (i, q, d) = nearest_on_polyline(&line, &Vector2::new(1.5, 1.5));
        assert_eq!(i, 1);
        assert!((q - Vector2::new(1.0, 1.5)).norm() < 1e-12 && (d - 0.5).abs() < 1e-12);
    }
}
