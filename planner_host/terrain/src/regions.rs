//! Safe planar regions: segmentation of a height map into convex polygons on planes.
//!
//! Why this design: the foothold projection and the MPC need *convex* regions (a foot constraint
//! `a·p_xy ≤ b` is only linear on a convex set), and they need them to be *conservative* — a region
//! must never reach over an edge the map cannot see exactly. The segmentation therefore works on
//! cell centres, whose heights are the only facts the map holds:
//!
//! 1. A plane is fitted to every cell's 3 × 3 neighbourhood. A cell is *flat* when the worst
//!    residual is below `max_roughness_m` and the slope below `max_slope_rad`; cells next to a step,
//!    a gap or unknown ground are not (their window straddles the edge).
//! 2. Flat cells are grown into 4-connected components of one plane, seeds flattest first: a cell
//!    joins when its height is predicted within `plane_tolerance_m` and its normal within
//!    `max_normal_change_rad` both by its neighbour's local plane and by the least-squares plane
//!    of the component so far (the neighbour test alone walks across a crease, where the local
//!    fits turn a few degrees per cell); a least-squares plane is fitted to each component.
//! 3. The component's *support* is its cells plus the adjacent non-flat cells whose own height lies
//!    on that plane: the last row of a stepping stone is rough only because its neighbour drops, its
//!    centre is still on the stone. The true edge lies between the last on-plane centre and the
//!    first off-plane one, so a polygon through support centres is inside the true surface and at
//!    most one cell short of it.
//! 4. The polygon is the convex hull of the support centres when the hull holds no cell outside the
//!    support (the common case: stones, treads, slopes); otherwise a greedy cover by maximal
//!    axis-aligned rectangles of support cells (inner convex approximation of a non-convex patch).
//! 5. Every polygon is shrunk by `margin_m`; what is smaller than `min_area_m2` or narrower than
//!    `min_width_m` is dropped (small patches, the floor of a narrow gap).
//!
//! The same pass keeps a conservative obstacle model for swing clearance: smooth cells are their
//! local plane, rough cells (edges) the maximum of their neighbourhood, so a stone's edge is never
//! lower or shorter in the model than in the world.

use crate::geometry::{ConvexRegion, convex_hull};
use crate::{HeightMap, TerrainBox, TerrainError};
use nalgebra::{Matrix3, Vector2, Vector3};

/// How far a foothold keeps from the foot of a riser of height `rise_m` beyond the region margin,
/// m: the rise itself.
///
/// Why: the shank of a Unitree leg leaves the foot backward and upward at about 45° (less when the
/// base is low), so a foot planted closer to a riser than its height puts the shank into the
/// riser's top edge. Walking down 9 cm stairs, a Go1 front foot planted 8 cm past the landing's
/// edge brought its calf down on that edge. Only a riser behind a step down matters to the knee,
/// but which side is behind depends on the walking direction, so every riser edge gets it.
pub fn riser_clearance_m(rise_m: f64) -> f64 {
    rise_m.max(0.0)
}

/// Height of the riser across edge `edge` of `surfaces[region]`, m: how far the highest other
/// surface just outside the edge (within [`RISER_PROBE_M`]) rises above the region's own height
/// there, 0 when nothing higher adjoins.
fn riser_height_m(surfaces: &[ConvexRegion], region: usize, edge: usize) -> f64 {
    let s = &surfaces[region];
    let n = s.boundary.len();
    let (a, b) = (s.boundary[edge], s.boundary[(edge + 1) % n]);
    let outward = s.half_planes[edge].a;
    let mut rise: f64 = 0.0;
    for k in 1..RISER_SAMPLES {
        let on_edge = a + (b - a) * (k as f64 / RISER_SAMPLES as f64);
        let probe = on_edge + outward * RISER_PROBE_M;
        for (j, other) in surfaces.iter().enumerate() {
            if j != region && other.contains(&probe, 1e-9) {
                rise = rise.max(other.height_at(&probe) - s.height_at(&on_edge));
            }
        }
    }
    rise
}

/// The tallest riser between `surfaces` (m): how far any surface rises above the edge of another
/// that it adjoins ([`SafeRegions::from_polygons`]); 0 on level ground, stones across gaps and
/// slopes included.
pub fn largest_riser_m(surfaces: &[ConvexRegion]) -> f64 {
    (0..surfaces.len())
        .flat_map(|i| (0..surfaces[i].half_planes.len()).map(move |edge| (i, edge)))
        .map(|(i, edge)| riser_height_m(surfaces, i, edge))
        .fold(0.0, f64::max)
}

/// How far outside an edge [`riser_height_m`] looks for a higher surface, m: a riser is a
/// surface that adjoins the edge, not one across a gap.
const RISER_PROBE_M: f64 = 0.02;

/// Intervals along an edge at whose inner points [`riser_height_m`] probes.
const RISER_SAMPLES: usize = 8;

/// What a walking robot can step between ([`SafeRegions::retain_reachable`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepLimits {
    /// Widest horizontal gap between two regions' borders (m, regions as shrunk by their
    /// margin: a gap in the ground plus both margins).
    pub max_gap_m: f64,
    /// Largest height difference across that gap (m).
    pub max_step_m: f64,
}

impl StepLimits {
    /// A Unitree robot's: gaps up to 0.45 m between shrunk regions (a 0.2 m gap plus 0.08 m
    /// margins on both sides, with room to spare), steps up or down to 0.2 m.
    pub const UNITREE: StepLimits = StepLimits {
        max_gap_m: 0.45,
        max_step_m: 0.2,
    };
}

/// Whether a foot can step from region `a` to region `b`: their borders are within
/// `limits.max_gap_m` of each other and the surfaces' heights where they come closest differ by
/// at most `limits.max_step_m`. Convex polygons that do not overlap come closest at a vertex of
/// one of them, so the vertices of both are the candidates.
fn step_between(a: &ConvexRegion, b: &ConvexRegion, limits: &StepLimits) -> bool {
    let mut best: Option<(f64, f64)> = None;
    let candidates = a
        .boundary
        .iter()
        .map(|v| (a, b, v))
        .chain(b.boundary.iter().map(|v| (b, a, v)));
    for (from, to, v) in candidates {
        let gap = to.signed_distance(v).max(0.0);
        let rise = (to.lift(&to.closest_point(v)).z - from.lift(v).z).abs();
        if best.is_none_or(|(g, r)| gap < g || (gap == g && rise < r)) {
            best = Some((gap, rise));
        }
    }
    best.is_some_and(|(gap, rise)| gap <= limits.max_gap_m && rise <= limits.max_step_m)
}

/// Tunables of [`SafeRegions::from_height_map`]. Defaults suit a 0.05 m map of stepping stones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentationSettings {
    /// Distance (m) every region border keeps from an edge of the walkable surface. Default 0.05;
    /// at least the foot radius plus half a cell so a foot never overhangs.
    pub margin_m: f64,
    /// Steepest walkable slope (rad). Default 0.52 (30°).
    pub max_slope_rad: f64,
    /// Largest residual (m) of a cell's 3 × 3 plane fit for it to count as flat. Default 0.02;
    /// raise for noisy maps, lower to exclude small steps.
    pub max_roughness_m: f64,
    /// Largest deviation (m) of a cell from the plane of the region it joins. Default 0.02.
    pub plane_tolerance_m: f64,
    /// Largest normal change (rad) between neighbouring cells of one region. Default 0.15.
    pub max_normal_change_rad: f64,
    /// Smallest region area (m², after the margin). Default 0.004.
    pub min_area_m2: f64,
    /// Smallest region width (m, after the margin): the region must hold a disk of this diameter.
    /// Default 0.04.
    pub min_width_m: f64,
    /// Most rectangles per non-convex component. Default 8.
    pub max_rectangles_per_component: usize,
}

impl Default for SegmentationSettings {
    fn default() -> Self {
        Self {
            margin_m: 0.05,
            max_slope_rad: 30f64.to_radians(),
            max_roughness_m: 0.02,
            plane_tolerance_m: 0.02,
            max_normal_change_rad: 0.15,
            min_area_m2: 0.004,
            min_width_m: 0.04,
            max_rectangles_per_component: 8,
        }
    }
}

impl SegmentationSettings {
    /// Checks every field against its range.
    pub fn validate(&self) -> Result<(), TerrainError> {
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !nonneg(self.margin_m) {
            return Err(TerrainError::InvalidSetting("margin_m"));
        }
        if !(pos(self.max_slope_rad) && self.max_slope_rad < 1.5) {
            return Err(TerrainError::InvalidSetting("max_slope_rad"));
        }
        if !pos(self.max_roughness_m) {
            return Err(TerrainError::InvalidSetting("max_roughness_m"));
        }
        if !pos(self.plane_tolerance_m) {
            return Err(TerrainError::InvalidSetting("plane_tolerance_m"));
        }
        if !pos(self.max_normal_change_rad) {
            return Err(TerrainError::InvalidSetting("max_normal_change_rad"));
        }
        if !nonneg(self.min_area_m2) {
            return Err(TerrainError::InvalidSetting("min_area_m2"));
        }
        if !nonneg(self.min_width_m) {
            return Err(TerrainError::InvalidSetting("min_width_m"));
        }
        Ok(())
    }
}

/// Obstacle model of one cell for swing clearance.
#[derive(Clone, Copy, Debug)]
enum CellObstacle {
    Unknown,
    /// Locally planar: height `z + g·(p − centre)`.
    Smooth {
        z: f64,
        gx: f64,
        gy: f64,
    },
    /// Edge or rough: the highest height of the 3 × 3 neighbourhood over the whole square.
    Rough {
        z_max: f64,
    },
}

#[derive(Clone, Debug)]
enum Source {
    Map {
        map: HeightMap,
        obstacles: Vec<CellObstacle>,
    },
    Boxes(Vec<TerrainBox>),
    Polygons(Vec<ConvexRegion>),
}

/// The safe regions of a terrain and the terrain queries the planners need.
#[derive(Clone, Debug)]
pub struct SafeRegions {
    regions: Vec<ConvexRegion>,
    source: Source,
}

impl SafeRegions {
    /// Segments a height map (see the module docs for the method).
    pub fn from_height_map(
        map: &HeightMap,
        settings: &SegmentationSettings,
    ) -> Result<Self, TerrainError> {
        settings.validate()?;
        let (regions, obstacles) = segment(map, settings);
        Ok(Self {
            regions,
            source: Source::Map {
                map: map.clone(),
                obstacles,
            },
        })
    }

    /// Regions from the top faces of scenario boxes, each shrunk by `margin_m`. Where a higher box
    /// covers part of a lower top face, that part is cut out (the rest covered by maximal
    /// rectangles).
    pub fn from_boxes(boxes: &[TerrainBox], margin_m: f64) -> Result<Self, TerrainError> {
        if !(margin_m.is_finite() && margin_m >= 0.0) {
            return Err(TerrainError::InvalidSetting("margin_m"));
        }
        for (i, b) in boxes.iter().enumerate() {
            b.validate(i)?;
        }
        let mut regions = Vec::new();
        for (i, b) in boxes.iter().enumerate() {
            let mut free = vec![b.xy_bounds()];
            for (j, other) in boxes.iter().enumerate() {
                // A box of equal top wins only once (the lower index keeps its face).
                let above = other.top() > b.top() || (other.top() == b.top() && j < i);
                if j != i && above {
                    free = free
                        .iter()
                        .flat_map(|r| rect_minus(*r, other.xy_bounds()))
                        .collect();
                }
            }
            prune_contained(&mut free);
            for (x0, x1, y0, y1) in free {
                let corners = [
                    Vector2::new(x0, y0),
                    Vector2::new(x1, y0),
                    Vector2::new(x1, y1),
                    Vector2::new(x0, y1),
                ];
                if let Some(r) =
                    ConvexRegion::horizontal(&corners, b.top()).and_then(|r| r.shrunk(margin_m))
                {
                    regions.push(r);
                }
            }
        }
        Ok(Self {
            regions,
            source: Source::Boxes(boxes.to_vec()),
        })
    }

    /// Regions from scenario polygons on planes (the walkable surfaces themselves), each shrunk by
    /// `margin_m`, and an edge at the foot of a riser (a higher surface right across it) by its
    /// [`riser_clearance_m`] more. Regions that vanish under the margin are dropped; one that
    /// would vanish only under the riser clearances keeps the plain margin.
    pub fn from_polygons(surfaces: Vec<ConvexRegion>, margin_m: f64) -> Result<Self, TerrainError> {
        if !(margin_m.is_finite() && margin_m >= 0.0) {
            return Err(TerrainError::InvalidSetting("margin_m"));
        }
        let regions = surfaces
            .iter()
            .enumerate()
            .filter_map(|(i, s)| {
                s.shrunk_per_edge(|edge| {
                    margin_m + riser_clearance_m(riser_height_m(&surfaces, i, edge))
                })
                .or_else(|| s.shrunk(margin_m))
            })
            .collect();
        Ok(Self {
            regions,
            source: Source::Polygons(surfaces),
        })
    }

    /// Keeps only the regions a robot standing at `start` (world, m: a foot or the point under
    /// its base) can walk to, stepping from region to region across gaps of at most
    /// `limits.max_gap_m` and heights of at most `limits.max_step_m`; returns how many were
    /// dropped. The start's region is the one nearest to it; with no region within
    /// `limits.max_gap_m` of it, every region is dropped (nothing is reachable).
    ///
    /// Why: a segmented map also holds surfaces no foot should be planned on — the floor of a
    /// gap 0.6 m below the stones, the top of a block — and the foothold projection takes the
    /// nearest region, whichever it is. Reachability from where the robot stands is what tells
    /// a walking surface from the rest, whatever the map's absolute heights.
    pub fn retain_reachable(&mut self, start: &Vector3<f64>, limits: &StepLimits) -> usize {
        let n = self.regions.len();
        let mut reached = vec![false; n];
        let mut frontier = Vec::new();
        if let Some((first, d)) = self.nearest_region(start)
            && d <= limits.max_gap_m
        {
            reached[first] = true;
            frontier.push(first);
        }
        while let Some(i) = frontier.pop() {
            let from = &self.regions[i];
            for (j, (to, seen)) in self.regions.iter().zip(reached.iter_mut()).enumerate() {
                if !*seen && step_between(from, to, limits) {
                    *seen = true;
                    frontier.push(j);
                }
            }
        }
        let mut keep = reached.iter();
        self.regions.retain(|_| *keep.next().unwrap_or(&false));
        n - self.regions.len()
    }

    /// All regions (index = region id used by [`crate::Foothold::region`]).
    pub fn regions(&self) -> &[ConvexRegion] {
        &self.regions
    }

    /// Region `index`, if it exists.
    pub fn region(&self, index: usize) -> Option<&ConvexRegion> {
        self.regions.get(index)
    }

    /// Number of regions.
    pub fn len(&self) -> usize {
        self.regions.len()
    }

    /// Whether no safe region was found.
    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }

    /// The height map the regions came from, if any.
    pub fn height_map(&self) -> Option<&HeightMap> {
        match &self.source {
            Source::Map { map, .. } => Some(map),
            _ => None,
        }
    }

    /// Terrain height (m) at `p_xy` (not only on safe regions); `None` where unknown / no ground.
    pub fn height_at(&self, p_xy: &Vector2<f64>) -> Option<f64> {
        match &self.source {
            Source::Map { map, .. } => map.height_at(p_xy),
            Source::Boxes(boxes) => boxes
                .iter()
                .filter(|b| b.contains_xy(p_xy))
                .map(TerrainBox::top)
                .reduce(f64::max),
            Source::Polygons(surfaces) => {
                highest_surface(surfaces, p_xy, 1e-12).map(|s| s.height_at(p_xy))
            }
        }
    }

    /// Terrain normal (unit, world) at `p_xy`; `None` where unknown / no ground.
    pub fn normal_at(&self, p_xy: &Vector2<f64>) -> Option<Vector3<f64>> {
        match &self.source {
            Source::Map { map, .. } => map.normal_at(p_xy),
            Source::Boxes(boxes) => boxes.iter().any(|b| b.contains_xy(p_xy)).then(Vector3::z),
            Source::Polygons(surfaces) => highest_surface(surfaces, p_xy, 1e-12).map(|s| s.normal),
        }
    }

    /// The region nearest to `p` (3-D distance from `p` to the region's polygon lifted onto its
    /// plane) and that distance (m). `None` when there is no region.
    pub fn nearest_region(&self, p: &Vector3<f64>) -> Option<(usize, f64)> {
        if !p.iter().all(|c| c.is_finite()) {
            return None;
        }
        let p_xy = p.xy();
        self.regions
            .iter()
            .enumerate()
            .map(|(i, r)| (i, (r.lift(&r.closest_point(&p_xy)) - p).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Signed x-y distance (m) from `p_xy` to the border of region `region`: negative inside,
    /// positive outside; `None` for an unknown region index.
    pub fn signed_distance(&self, region: usize, p_xy: &Vector2<f64>) -> Option<f64> {
        if !(p_xy.x.is_finite() && p_xy.y.is_finite()) {
            return None;
        }
        self.regions.get(region).map(|r| r.signed_distance(p_xy))
    }

    /// Highest terrain (m) that a foot of `radius_m` over `p_xy` could touch, by the conservative
    /// obstacle model (edges extended by up to a cell on a height map; exact for boxes and
    /// polygons). `None` where there is no known ground under the disk.
    pub fn max_height_in_disk(&self, p_xy: &Vector2<f64>, radius_m: f64) -> Option<f64> {
        if !(p_xy.x.is_finite() && p_xy.y.is_finite() && radius_m.is_finite()) {
            return None;
        }
        let r = radius_m.max(0.0);
        match &self.source {
            Source::Boxes(boxes) => boxes
                .iter()
                .filter(|b| b.meets_disk(p_xy, r))
                .map(TerrainBox::top)
                .reduce(f64::max),
            Source::Polygons(surfaces) => surfaces
                .iter()
                .filter(|s| s.signed_distance(p_xy) <= r)
                .map(|s| s.height_at(&s.closest_point(p_xy)).max(s.height_at(p_xy)))
                .reduce(f64::max),
            Source::Map { map, obstacles } => {
                let res = map.resolution_m();
                let f = (p_xy - map.origin()) / res;
                let reach = r / res + 0.5;
                let clamp = |v: f64, n: usize| v.clamp(0.0, (n - 1) as f64) as usize;
                if f.x + reach < 0.0
                    || f.y + reach < 0.0
                    || f.x - reach > (map.nx() - 1) as f64
                    || f.y - reach > (map.ny() - 1) as f64
                {
                    return None;
                }
                let (x0, x1) = (
                    clamp((f.x - reach).ceil(), map.nx()),
                    clamp((f.x + reach).floor(), map.nx()),
                );
                let (y0, y1) = (
                    clamp((f.y - reach).ceil(), map.ny()),
                    clamp((f.y + reach).floor(), map.ny()),
                );
                let own = map.cell_of(p_xy);
                let mut best: Option<f64> = None;
                for iy in y0..=y1 {
                    for ix in x0..=x1 {
                        let c = map.cell_center(ix, iy);
                        let half = 0.5 * res;
                        let dx = ((p_xy.x - c.x).abs() - half).max(0.0);
                        let dy = ((p_xy.y - c.y).abs() - half).max(0.0);
                        if dx * dx + dy * dy > r * r {
                            continue;
                        }
                        let h = match obstacles[iy * map.nx() + ix] {
                            CellObstacle::Unknown => continue,
                            // A smooth cell only matters under the foot itself: its plane
                            // continues into the smooth neighbours within the fit tolerance.
                            CellObstacle::Smooth { z, gx, gy } => {
                                if own != Some((ix, iy)) {
                                    continue;
                                }
                                z + gx * (p_xy.x - c.x) + gy * (p_xy.y - c.y)
                            }
                            CellObstacle::Rough { z_max } => z_max,
                        };
                        best = Some(best.map_or(h, |b: f64| b.max(h)));
                    }
                }
                best
            }
        }
    }
}

/// The highest of `surfaces` over `p_xy` (inside it, or within `tolerance_m` outside its
/// edges, m), if any: the top a point stands on where surfaces overlap in plan (a stone over
/// the gap's floor, a tread over the floor under the stairs).
pub fn highest_surface<'a>(
    surfaces: &'a [ConvexRegion],
    p_xy: &Vector2<f64>,
    tolerance_m: f64,
) -> Option<&'a ConvexRegion> {
    surfaces
        .iter()
        .filter(|s| s.contains(p_xy, tolerance_m))
        .max_by(|a, b| a.height_at(p_xy).total_cmp(&b.height_at(p_xy)))
}

type Rect = (f64, f64, f64, f64);

/// `a \ b` as up to four maximal (overlapping) rectangles.
fn rect_minus(a: Rect, b: Rect) -> Vec<Rect> {
    let (ax0, ax1, ay0, ay1) = a;
    let (bx0, bx1, by0, by1) = b;
    if bx0 >= ax1 || bx1 <= ax0 || by0 >= ay1 || by1 <= ay0 {
        return vec![a];
    }
    let mut out = Vec::with_capacity(4);
    if bx0 > ax0 {
        out.push((ax0, bx0, ay0, ay1));
    }
    if bx1 < ax1 {
        out.push((bx1, ax1, ay0, ay1));
    }
    if by0 > ay0 {
        out.push((ax0, ax1, ay0, by0));
    }
    if by1 < ay1 {
        out.push((ax0, ax1, by1, ay1));
    }
    out
}

fn prune_contained(rects: &mut Vec<Rect>) {
    let inside = |a: &Rect, b: &Rect| a.0 >= b.0 && a.1 <= b.1 && a.2 >= b.2 && a.3 <= b.3;
    let mut keep = vec![true; rects.len()];
    for i in 0..rects.len() {
        for j in 0..rects.len() {
            if i != j && keep[j] && inside(&rects[i], &rects[j]) && (rects[i] != rects[j] || j < i)
            {
                keep[i] = false;
                break;
            }
        }
    }
    let mut k = 0;
    rects.retain(|_| {
        k += 1;
        keep[k - 1]
    });
}

/// 3 × 3 plane fit of one cell.
#[derive(Clone, Copy, Debug)]
struct CellFit {
    z: f64,
    /// Plane height at the centre (mean of the window).
    z_fit: f64,
    gx: f64,
    gy: f64,
    /// Largest residual of the window's plane fit, m.
    residual: f64,
    flat: bool,
}

/// The least-squares plane of a growing component, `z = c0 + c1·x + c2·y` in coordinates
/// relative to its seed's centre, kept as normal equations so each admitted cell costs O(1).
struct GrowingPlane {
    origin: Vector2<f64>,
    ata: Matrix3<f64>,
    atb: Vector3<f64>,
    count: usize,
    /// The seed's local plane (z, gx, gy), used while the cells cannot determine one.
    seed: (f64, f64, f64),
    /// The current plane (z at the origin, gx, gy).
    plane: (f64, f64, f64),
}

impl GrowingPlane {
    fn new(origin: Vector2<f64>, seed: &CellFit) -> Self {
        Self {
            origin,
            ata: Matrix3::zeros(),
            atb: Vector3::zeros(),
            count: 0,
            seed: (seed.z_fit, seed.gx, seed.gy),
            plane: (seed.z_fit, seed.gx, seed.gy),
        }
    }

    fn add(&mut self, centre: Vector2<f64>, z: f64, resolution_m: f64) {
        let d = centre - self.origin;
        let row = Vector3::new(1.0, d.x, d.y);
        self.ata += row * row.transpose();
        self.atb += row * z;
        self.count += 1;
        // Re-solved for every early cell, then every 16th: the plane of a large component barely
        // moves per cell, and the solve per admitted cell doubled the segmentation time.
        if self.count > 16 && !self.count.is_multiple_of(16) {
            return;
        }
        // Until the cells span both directions (a strip or fewer than 3 cells), the slope across
        // is undetermined: keep the seed's local plane.
        let n = self.count as f64;
        let spread = self.ata.determinant() > 1e-6 * n.powi(3) * resolution_m.powi(4);
        self.plane = match (spread, self.ata.cholesky()) {
            (true, Some(ch)) => {
                let c = ch.solve(&self.atb);
                if c.iter().all(|v| v.is_finite()) {
                    (c.x, c.y, c.z)
                } else {
                    self.seed
                }
            }
            _ => self.seed,
        };
    }

    fn height_at(&self, centre: Vector2<f64>) -> f64 {
        let d = centre - self.origin;
        self.plane.0 + self.plane.1 * d.x + self.plane.2 * d.y
    }
}

/// Cosine of the angle between the normals of two planes of slopes `(gx, gy)`.
fn normal_cos(a: (f64, f64), b: (f64, f64)) -> f64 {
    (1.0 + a.0 * b.0 + a.1 * b.1)
        / ((1.0 + a.0 * a.0 + a.1 * a.1).sqrt() * (1.0 + b.0 * b.0 + b.1 * b.1).sqrt())
}

fn segment(map: &HeightMap, s: &SegmentationSettings) -> (Vec<ConvexRegion>, Vec<CellObstacle>) {
    let (nx, ny, res) = (map.nx(), map.ny(), map.resolution_m());
    let n = nx * ny;
    let h = map.heights();
    let max_grad = s.max_slope_rad.tan();

    // 1. Local plane fits and the obstacle model.
    let mut fits = vec![
        CellFit {
            z: f64::NAN,
            z_fit: f64::NAN,
            gx: 0.0,
            gy: 0.0,
            residual: f64::INFINITY,
            flat: false
        };
        n
    ];
    let mut obstacles = vec![CellObstacle::Unknown; n];
    for iy in 0..ny {
        for ix in 0..nx {
            let i = iy * nx + ix;
            let z = h[i];
            if z.is_nan() {
                continue;
            }
            let interior = ix > 0 && iy > 0 && ix + 1 < nx && iy + 1 < ny;
            let mut z_max = z;
            let mut window = [f64::NAN; 9];
            for (k, w) in window.iter_mut().enumerate() {
                let (dx, dy) = (k % 3, k / 3);
                if let (Some(jx), Some(jy)) = ((ix + dx).checked_sub(1), (iy + dy).checked_sub(1))
                    && jx < nx
                    && jy < ny
                {
                    *w = h[jy * nx + jx];
                    if w.is_finite() {
                        z_max = z_max.max(*w);
                    }
                }
            }
            let complete = interior && window.iter().all(|w| w.is_finite());
            fits[i].z = z;
            if !complete {
                obstacles[i] = CellObstacle::Rough { z_max };
                continue;
            }
            let mean = window.iter().sum::<f64>() / 9.0;
            let (mut sx, mut sy) = (0.0, 0.0);
            // Symmetric window: the slopes decouple, Σdx² = 6·res² for each axis.
            for (k, w) in window.iter().enumerate() {
                sx += ((k % 3) as f64 - 1.0) * w;
                sy += ((k / 3) as f64 - 1.0) * w;
            }
            let (gx, gy) = (sx / (6.0 * res), sy / (6.0 * res));
            let resid = window
                .iter()
                .enumerate()
                .map(|(k, w)| {
                    let (dx, dy) = (((k % 3) as f64 - 1.0) * res, ((k / 3) as f64 - 1.0) * res);
                    (w - (mean + gx * dx + gy * dy)).abs()
                })
                .fold(0.0, f64::max);
            let smooth = resid <= s.max_roughness_m;
            fits[i] = CellFit {
                z,
                z_fit: mean,
                gx,
                gy,
                residual: resid,
                flat: smooth && gx.hypot(gy) <= max_grad,
            };
            obstacles[i] = if smooth {
                CellObstacle::Smooth { z: mean, gx, gy }
            } else {
                CellObstacle::Rough { z_max }
            };
        }
    }

    // 2. Region growing over flat cells. A cell joins when it continues its neighbour's local
    // plane and also the component's own least-squares plane (height and normal): a neighbour
    // test alone walks across a crease, whose local fits turn a few degrees per cell. Seeds are
    // taken flattest first, so a component starts inside a plane, not on a crease between two.
    let cos_max = s.max_normal_change_rad.cos();
    let mut label = vec![u32::MAX; n];
    let mut components: Vec<Vec<usize>> = Vec::new();
    let mut queue = Vec::new();
    let mut seeds: Vec<usize> = (0..n).filter(|&i| fits[i].flat).collect();
    seeds.sort_by(|&a, &b| {
        fits[a]
            .residual
            .total_cmp(&fits[b].residual)
            .then(a.cmp(&b))
    });
    for seed in seeds {
        if label[seed] != u32::MAX {
            continue;
        }
        let id = components.len() as u32;
        let mut cells = vec![seed];
        label[seed] = id;
        let seed_centre = map.cell_center(seed % nx, seed / nx);
        let mut plane = GrowingPlane::new(seed_centre, &fits[seed]);
        plane.add(seed_centre, fits[seed].z, res);
        queue.clear();
        queue.push(seed);
        // Breadth first, so the component's plane is fitted to a compact patch as it grows.
        let mut head = 0;
        while head < queue.len() {
            let c = queue[head];
            head += 1;
            let (cx, cy) = (c % nx, c / nx);
            let fc = fits[c];
            let neighbours = [
                (cx > 0).then(|| c - 1),
                (cx + 1 < nx).then(|| c + 1),
                (cy > 0).then(|| c - nx),
                (cy + 1 < ny).then(|| c + nx),
            ];
            for nb in neighbours.into_iter().flatten() {
                let fn_ = fits[nb];
                if !fn_.flat || label[nb] != u32::MAX {
                    continue;
                }
                let dx = ((nb % nx) as f64 - cx as f64) * res;
                let dy = ((nb / nx) as f64 - cy as f64) * res;
                let predicted = fc.z_fit + fc.gx * dx + fc.gy * dy;
                let continues_neighbour = (fn_.z_fit - predicted).abs() <= s.plane_tolerance_m
                    && normal_cos((fc.gx, fc.gy), (fn_.gx, fn_.gy)) >= cos_max;
                let centre = map.cell_center(nb % nx, nb / nx);
                let on_component = (fn_.z_fit - plane.height_at(centre)).abs()
                    <= s.plane_tolerance_m
                    && normal_cos((plane.plane.1, plane.plane.2), (fn_.gx, fn_.gy)) >= cos_max;
                if continues_neighbour && on_component {
                    label[nb] = id;
                    cells.push(nb);
                    queue.push(nb);
                    plane.add(centre, fn_.z, res);
                }
            }
        }
        components.push(cells);
    }

    // 3.–5. Plane, support, polygons per component.
    let mut regions = Vec::new();
    for cells in &components {
        if cells.len() < 2 {
            continue;
        }
        let Some((gx, gy, z0, x_ref)) = fit_plane(map, cells, &fits) else {
            continue;
        };
        let plane = |p: &Vector2<f64>| z0 + gx * (p.x - x_ref.x) + gy * (p.y - x_ref.y);
        let (mut bx0, mut bx1, mut by0, mut by1) = (usize::MAX, 0, usize::MAX, 0);
        for &c in cells {
            bx0 = bx0.min(c % nx);
            bx1 = bx1.max(c % nx);
            by0 = by0.min(c / nx);
            by1 = by1.max(c / nx);
        }
        let (bx0, by0) = (bx0.saturating_sub(1), by0.saturating_sub(1));
        let (bx1, by1) = ((bx1 + 1).min(nx - 1), (by1 + 1).min(ny - 1));
        let (w, hgt) = (bx1 - bx0 + 1, by1 - by0 + 1);
        let on_plane = |ix: usize, iy: usize| {
            let z = map.cell_height(ix, iy);
            z.is_finite() && (z - plane(&map.cell_center(ix, iy))).abs() <= s.plane_tolerance_m
        };
        let mut support = vec![false; w * hgt];
        for &c in cells {
            let (ix, iy) = (c % nx, c / nx);
            if on_plane(ix, iy) {
                support[(iy - by0) * w + (ix - bx0)] = true;
            }
        }
        // Re-admit the on-plane rim: non-flat cells 8-adjacent to the component.
        let core = support.clone();
        for ly in 0..hgt {
            for lx in 0..w {
                let (ix, iy) = (lx + bx0, ly + by0);
                let i = iy * nx + ix;
                if core[ly * w + lx] || fits[i].flat || !on_plane(ix, iy) {
                    continue;
                }
                let touches = (ly.saturating_sub(1)..=(ly + 1).min(hgt - 1)).any(|my| {
                    (lx.saturating_sub(1)..=(lx + 1).min(w - 1)).any(|mx| core[my * w + mx])
                });
                if touches {
                    support[ly * w + lx] = true;
                }
            }
        }
        let centres: Vec<Vector2<f64>> = (0..w * hgt)
            .filter(|&k| support[k])
            .map(|k| map.cell_center(k % w + bx0, k / w + by0))
            .collect();
        if centres.len() < 3 {
            continue;
        }
        let normal = Vector3::new(-gx, -gy, 1.0);
        let offset = normal.dot(&Vector3::new(x_ref.x, x_ref.y, z0));
        let hull = convex_hull(&centres);
        let mut polygons: Vec<Vec<Vector2<f64>>> = Vec::new();
        if hull.len() >= 3 && hull_is_filled(map, &hull, &support, (bx0, by0, w, hgt)) {
            polygons.push(hull);
        } else {
            for (rx0, rx1, ry0, ry1) in cover_with_rectangles(&support, w, hgt, res, s) {
                let a = map.cell_center(rx0 + bx0, ry0 + by0);
                let b = map.cell_center(rx1 + bx0, ry1 + by0);
                polygons.push(vec![a, Vector2::new(b.x, a.y), b, Vector2::new(a.x, b.y)]);
            }
        }
        for poly in polygons {
            let Some(region) =
                ConvexRegion::new(&poly, normal, offset).and_then(|r| r.shrunk(s.margin_m))
            else {
                continue;
            };
            if region.area() >= s.min_area_m2 && region.shrunk(0.5 * s.min_width_m).is_some() {
                regions.push(region);
            }
        }
    }
    (regions, obstacles)
}

/// Least-squares plane z = z0 + gx·(x − x_ref.x) + gy·(y − x_ref.y) over the cells; the mean of
/// the local fits when the cells are collinear.
fn fit_plane(
    map: &HeightMap,
    cells: &[usize],
    fits: &[CellFit],
) -> Option<(f64, f64, f64, Vector2<f64>)> {
    let nx = map.nx();
    let x_ref = map.cell_center(cells[0] % nx, cells[0] / nx);
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    for &c in cells {
        let p = map.cell_center(c % nx, c / nx) - x_ref;
        let row = Vector3::new(p.x, p.y, 1.0);
        ata += row * row.transpose();
        atb += row * fits[c].z;
    }
    let count = cells.len() as f64;
    let solution = ata
        .cholesky()
        .map(|ch| ch.solve(&atb))
        .filter(|x| x.iter().all(|v| v.is_finite()));
    match solution {
        // Collinear cells leave one slope undetermined by the cells themselves: take it from the
        // local fits instead (they see the neighbours across the strip).
        Some(x) if ata.determinant().abs() > 1e-9 * count.powi(3) * map.resolution_m().powi(4) => {
            Some((x.x, x.y, x.z, x_ref))
        }
        _ => {
            let gx = cells.iter().map(|&c| fits[c].gx).sum::<f64>() / count;
            let gy = cells.iter().map(|&c| fits[c].gy).sum::<f64>() / count;
            let z0 = cells
                .iter()
                .map(|&c| {
                    let p = map.cell_center(c % nx, c / nx) - x_ref;
                    fits[c].z - gx * p.x - gy * p.y
                })
                .sum::<f64>()
                / count;
            z0.is_finite().then_some((gx, gy, z0, x_ref))
        }
    }
}

/// Whether every grid centre inside the hull is a support cell (the support is convex at grid
/// resolution, so the hull is an inner approximation of the surface).
fn hull_is_filled(
    map: &HeightMap,
    hull: &[Vector2<f64>],
    support: &[bool],
    (bx0, by0, w, h): (usize, usize, usize, usize),
) -> bool {
    let planes = crate::geometry::half_planes_of(hull);
    // Points on the hull border count as inside: a missing centre there is a notch too.
    let tol = 1e-9 * map.resolution_m();
    (0..w * h).all(|k| {
        support[k] || {
            let c = map.cell_center(k % w + bx0, k / w + by0);
            planes.iter().any(|p| p.signed_distance(&c) > tol)
        }
    })
}

/// Greedy cover of a non-convex support by maximal rectangles (in local cell indices,
/// inclusive `(x0, x1, y0, y1)`): each step takes the rectangle of not-yet-covered support cells
/// with the largest usable area after the margin, then grows it over covered support cells.
fn cover_with_rectangles(
    support: &[bool],
    w: usize,
    h: usize,
    res: f64,
    s: &SegmentationSettings,
) -> Vec<(usize, usize, usize, usize)> {
    let usable =
        |cells: usize| ((cells as f64 - 1.0) * res - 2.0 * s.margin_m - s.min_width_m).max(0.0);
    let mut covered = vec![false; w * h];
    let mut out = Vec::new();
    let mut heights = vec![0usize; w];
    let mut stack: Vec<usize> = Vec::with_capacity(w + 1);
    while out.len() < s.max_rectangles_per_component {
        let mut best = (0.0, (0, 0, 0, 0));
        heights.iter_mut().for_each(|v| *v = 0);
        for row in 0..h {
            for (col, height) in heights.iter_mut().enumerate() {
                let k = row * w + col;
                *height = if support[k] && !covered[k] {
                    *height + 1
                } else {
                    0
                };
            }
            stack.clear();
            for col in 0..=w {
                let cur = if col < w { heights[col] } else { 0 };
                while let Some(&top) = stack.last() {
                    if heights[top] < cur {
                        break;
                    }
                    stack.pop();
                    let hh = heights[top];
                    let left = stack.last().map_or(0, |&l| l + 1);
                    let width = col - left;
                    let score = usable(width) * usable(hh);
                    if hh > 0 && score > best.0 {
                        best = (score, (left, col - 1, row + 1 - hh, row));
                    }
                }
                stack.push(col);
            }
        }
        if best.0 <= 0.0 {
            break;
        }
        let (mut x0, mut x1, mut y0, mut y1) = best.1;
        let col_ok = |x: usize, y0: usize, y1: usize| (y0..=y1).all(|y| support[y * w + x]);
        let row_ok = |y: usize, x0: usize, x1: usize| (x0..=x1).all(|x| support[y * w + x]);
        loop {
            let mut grew = false;
            if x0 > 0 && col_ok(x0 - 1, y0, y1) {
                x0 -= 1;
                grew = true;
            }
            if x1 + 1 < w && col_ok(x1 + 1, y0, y1) {
                x1 += 1;
                grew = true;
            }
            if y0 > 0 && row_ok(y0 - 1, x0, x1) {
                y0 -= 1;
                grew = true;
            }
            if y1 + 1 < h && row_ok(y1 + 1, x0, x1) {
                y1 += 1;
                grew = true;
            }
            if !grew {
                break;
            }
        }
        for y in y0..=y1 {
            for x in x0..=x1 {
                covered[y * w + x] = true;
            }
        }
        out.push((x0, x1, y0, y1));
    }
    out
}
