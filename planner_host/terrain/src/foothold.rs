//! Footholds (paper §III-B): the Raibert nominal foothold and its projection onto a safe region.
//!
//! The nominal foothold lies beneath the hip at mid-stance with velocity feedback,
//! `p_nom = p_hip + √(z_des/g)·(v − v_des)`, and is projected onto the best region within the leg's
//! reach by `min ‖p_nom − p_proj‖ + f_kin(p_proj)` over `p_proj ∈ Π` (the regions). Why this shape:
//!
//! * The objective is convex on each convex region (a norm plus a convex, non-decreasing function of
//!   the hip distance of an affine lift), so each region has one best point; the best region is the
//!   one with the least optimum. Regions are few (tens), so all in reach are tried.
//! * `f_kin(p) = w·max(0, ‖p − p_hip‖ − r_nom)²` is zero in the comfortable workspace, so the
//!   projection is the plain nearest point of the region whenever that is comfortable — the common
//!   case, computed exactly. Otherwise the minimum of the convex objective is either interior (on
//!   the chord from the hip's foot on the plane to `p_nom`; exactly so for horizontal regions, a
//!   close approximation on slopes) or on an edge, each found by a 1-D golden-section search.
//!   Regions and edges whose distance to `p_nom` already exceeds the best cost are skipped
//!   (`f_kin ≥ 0` makes that distance a lower bound).
//! * `‖p − p_hip‖ ≤ r_max` and a foot at least `min_hip_clearance_m` below the hip are hard: a
//!   region that violates them everywhere is out of reach. With no region in reach the status is
//!   [`FootholdError::NoRegionInReach`]; a point outside every region (a gap) is never returned.
//!
//! The chosen region is returned as the convex touchdown constraint for the MPC: its x-y
//! half-planes (already shrunk by the segmentation margin) and its plane.

use crate::gait::{GaitSchedule, N_LEGS, StancePhase};
use crate::geometry::{ConvexRegion, HalfPlane};
use crate::{SafeRegions, TerrainError};
use nalgebra::{Vector2, Vector3};
use std::fmt;

/// Nominal foothold `p_hip + √(z_des/g)·(v − v_des)` (x-y feedback only; z is `p_hip`'s).
///
/// `p_hip_at_midstance` is the point beneath the hip at mid-stance (m, world), `v` the base
/// velocity and `v_des` the desired one (m/s, world), `z_des` the desired base height (m) and `g`
/// gravity (m/s², positive). A non-positive or non-finite `z_des/g` gives no feedback (never NaN).
pub fn raibert_nominal_foothold(
    p_hip_at_midstance: Vector3<f64>,
    v: Vector3<f64>,
    v_des: Vector3<f64>,
    z_des: f64,
    g: f64,
) -> Vector3<f64> {
    let ratio = z_des / g;
    let gain = if ratio.is_finite() && ratio > 0.0 {
        ratio.sqrt()
    } else {
        0.0
    };
    let dv = v - v_des;
    let fb = if dv.iter().all(|c| c.is_finite()) {
        dv * gain
    } else {
        Vector3::zeros()
    };
    p_hip_at_midstance + Vector3::new(fb.x, fb.y, 0.0)
}

/// Kinematic limits of a leg, measured from the hip (abduction joint) in 3-D.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicLimits {
    /// Hip–foot distance (m) below which `f_kin` is zero. Default 0.42 (Aliengo, 0.25 m thigh and
    /// calf, standing ~0.38 m); about 0.32 for A1/Go1.
    pub nominal_reach_m: f64,
    /// Hard hip–foot distance limit (m). Default 0.48; under the straight-leg length.
    pub max_reach_m: f64,
    /// Weight `w` of `f_kin = w·(d − r_nom)²` (1/m, so the cost stays in metres). Default 20.
    pub weight: f64,
    /// The foot must be at least this far below the hip (m). Default 0.15.
    pub min_hip_clearance_m: f64,
}

impl Default for KinematicLimits {
    fn default() -> Self {
        Self {
            nominal_reach_m: 0.42,
            max_reach_m: 0.48,
            weight: 20.0,
            min_hip_clearance_m: 0.15,
        }
    }
}

/// Settings of the [`FootholdPlanner`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootholdSettings {
    /// Kinematic limits (same for all legs; the hip position carries the per-leg geometry).
    pub limits: KinematicLimits,
    /// Golden-section iterations when `f_kin` is active. Default 32 (chord resolution ~1e-7).
    pub search_iterations: usize,
    /// Cost advantage (m) the region chosen for the same touchdown in the previous
    /// [`FootholdPlanner::plan_horizon`] call keeps, so footholds do not flicker between two
    /// almost equally good stones from one update to the next. Default 0.02; 0 disables.
    pub region_hysteresis_m: f64,
}

impl Default for FootholdSettings {
    fn default() -> Self {
        Self {
            limits: KinematicLimits::default(),
            search_iterations: 32,
            region_hysteresis_m: 0.02,
        }
    }
}

impl FootholdSettings {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TerrainError> {
        let l = &self.limits;
        if !(l.nominal_reach_m.is_finite() && l.nominal_reach_m > 0.0) {
            return Err(TerrainError::InvalidSetting("nominal_reach_m"));
        }
        if !(l.max_reach_m.is_finite() && l.max_reach_m >= l.nominal_reach_m) {
            return Err(TerrainError::InvalidSetting("max_reach_m"));
        }
        if !(l.weight.is_finite() && l.weight >= 0.0) {
            return Err(TerrainError::InvalidSetting("weight"));
        }
        if !l.min_hip_clearance_m.is_finite() {
            return Err(TerrainError::InvalidSetting("min_hip_clearance_m"));
        }
        if !(self.region_hysteresis_m.is_finite() && self.region_hysteresis_m >= 0.0) {
            return Err(TerrainError::InvalidSetting("region_hysteresis_m"));
        }
        Ok(())
    }
}

/// Why no foothold was returned. (Hard limits hold to 1e-6 m: the searches converge onto them.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FootholdError {
    /// No safe region lies within the leg's kinematic limits.
    NoRegionInReach,
    /// Non-finite nominal foothold or hip position, or a leg index ≥ 4.
    InvalidInput,
}

impl fmt::Display for FootholdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoRegionInReach => write!(f, "no safe region within the leg's reach"),
            Self::InvalidInput => write!(f, "non-finite foothold input or bad leg index"),
        }
    }
}

impl std::error::Error for FootholdError {}

/// A projected foothold and the constraint the MPC imposes on the foot at touchdown:
/// `constraint[i].a · p_xy ≤ constraint[i].b` for all i, and `normal · p = offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct Foothold {
    /// Leg (0..4, FR, FL, RR, RL).
    pub leg: usize,
    /// Projected foothold (m, world), on the region's plane.
    pub p_proj: Vector3<f64>,
    /// Index of the chosen region in [`SafeRegions::regions`].
    pub region: usize,
    /// The region's half-planes in world x-y (convex, already shrunk by the margin).
    pub constraint: Vec<HalfPlane>,
    /// The region's unit plane normal.
    pub normal: Vector3<f64>,
    /// The region's plane offset (m): `normal · p = offset`.
    pub offset: f64,
    /// The objective value `‖p_nom − p_proj‖ + f_kin(p_proj)` (m).
    pub cost: f64,
}

impl Foothold {
    /// An empty foothold to be filled by [`FootholdPlanner::project_into`].
    pub fn empty() -> Self {
        Self::with_capacity(0)
    }

    /// An empty foothold whose constraint buffer holds `half_planes` without reallocating
    /// (see [`FootholdPlanner::max_half_planes`]).
    pub fn with_capacity(half_planes: usize) -> Self {
        Self {
            leg: 0,
            p_proj: Vector3::zeros(),
            region: usize::MAX,
            constraint: Vec::with_capacity(half_planes),
            normal: Vector3::z(),
            offset: 0.0,
            cost: f64::INFINITY,
        }
    }
}

/// One planned touchdown over the horizon.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedFoothold {
    /// Leg (0..4).
    pub leg: usize,
    /// Touchdown time (s).
    pub touchdown_s: f64,
    /// Time (s) of the nominal foothold: mid-stance, or touchdown when the stance has no end.
    pub nominal_time_s: f64,
    /// Nominal foothold before projection (m, world).
    pub p_nom: Vector3<f64>,
    /// The projection (valid when `status` is `Ok`).
    pub foothold: Foothold,
    /// Outcome of the projection.
    pub status: Result<(), FootholdError>,
}

/// Projects nominal footholds onto the safe regions of a terrain.
#[derive(Clone, Debug)]
pub struct FootholdPlanner {
    regions: SafeRegions,
    settings: FootholdSettings,
    stances: Vec<StancePhase>,
    /// (leg, touchdown time, region) of the previous horizon plan, for the hysteresis.
    previous: Vec<(usize, f64, usize)>,
    /// (leg, touchdown time, region) whose region is kept whatever the costs
    /// ([`Self::keep_regions`]).
    kept: Vec<(usize, f64, usize)>,
}

impl FootholdPlanner {
    /// A planner over `regions`.
    pub fn new(regions: SafeRegions, settings: FootholdSettings) -> Result<Self, TerrainError> {
        settings.validate()?;
        Ok(Self {
            regions,
            settings,
            stances: Vec::with_capacity(32),
            previous: Vec::with_capacity(64),
            kept: Vec::with_capacity(N_LEGS),
        })
    }

    /// The regions projected onto.
    pub fn regions(&self) -> &SafeRegions {
        &self.regions
    }

    /// Replaces the regions (new map); settings are kept.
    pub fn set_regions(&mut self, regions: SafeRegions) {
        self.regions = regions;
        // Region indices of the old terrain mean nothing on the new one.
        self.previous.clear();
        self.kept.clear();
    }

    /// Replaces the regions by the same regions seen from a moved frame (same count and order,
    /// e.g. a map re-registered as the robot's odometry drifts): unlike
    /// [`Self::set_regions`], the choice between regions keeps its hysteresis. `Err` (and no
    /// change, [`TerrainError::LengthMismatch`] with the region counts) when the count differs,
    /// since indices would then mean other regions.
    pub fn set_moved_regions(&mut self, regions: SafeRegions) -> Result<(), TerrainError> {
        if regions.len() != self.regions.len() {
            return Err(TerrainError::LengthMismatch {
                expected: self.regions.len(),
                got: regions.len(),
            });
        }
        self.regions = regions;
        Ok(())
    }

    /// Most half-planes of any region: a [`Foothold::with_capacity`] of this size never
    /// reallocates in [`Self::project_into`].
    pub fn max_half_planes(&self) -> usize {
        self.regions
            .regions()
            .iter()
            .map(|r| r.half_planes.len())
            .max()
            .unwrap_or(0)
    }

    /// The settings.
    pub fn settings(&self) -> &FootholdSettings {
        &self.settings
    }

    /// Projects `p_nom` (only its x-y matters; the height comes from the region) for a foot whose
    /// hip is at `p_hip` (m, world).
    pub fn project(
        &self,
        leg: usize,
        p_nom: &Vector3<f64>,
        p_hip: &Vector3<f64>,
    ) -> Result<Foothold, FootholdError> {
        let mut out = Foothold::empty();
        self.project_into(leg, p_nom, p_hip, &mut out)?;
        Ok(out)
    }

    /// [`Self::project`] into an existing foothold (reuses its constraint buffer: no allocation
    /// once the buffer has grown to the largest region).
    pub fn project_into(
        &self,
        leg: usize,
        p_nom: &Vector3<f64>,
        p_hip: &Vector3<f64>,
        out: &mut Foothold,
    ) -> Result<(), FootholdError> {
        self.project_preferring(leg, p_nom, p_hip, None, out)
    }

    /// [`Self::project_into`] where region `preferred` (if any) wins unless another region is
    /// better by more than `region_hysteresis_m`.
    pub fn project_preferring(
        &self,
        leg: usize,
        p_nom: &Vector3<f64>,
        p_hip: &Vector3<f64>,
        preferred: Option<usize>,
        out: &mut Foothold,
    ) -> Result<(), FootholdError> {
        check_input(leg, p_nom, p_hip)?;
        let limits = &self.settings.limits;
        let (p_nom_xy, hip_xy) = (p_nom.xy(), p_hip.xy());
        let iterations = self.settings.search_iterations;
        // (region, point, cost, cost minus the preference bonus)
        let mut best: Option<(usize, Vector2<f64>, f64, f64)> = None;
        for (i, region) in self.regions.regions().iter().enumerate() {
            // Cheap reject: the whole region is farther than the hard reach in x-y.
            if region.signed_distance(&hip_xy) > limits.max_reach_m {
                continue;
            }
            let bonus = if preferred == Some(i) {
                self.settings.region_hysteresis_m
            } else {
                0.0
            };
            let bound = best.map_or(f64::INFINITY, |b| b.3 + bonus);
            let Some((q, cost)) =
                best_in_region(region, &p_nom_xy, p_hip, limits, iterations, bound)
            else {
                continue;
            };
            if best.is_none_or(|b| cost - bonus < b.3) {
                best = Some((i, q, cost, cost - bonus));
            }
        }
        let (i, q, cost, _) = best.ok_or(FootholdError::NoRegionInReach)?;
        self.fill(leg, i, &q, cost, out);
        Ok(())
    }

    /// Writes the foothold at `q` (x-y) on region `region` of cost `cost` into `out`.
    fn fill(&self, leg: usize, region: usize, q: &Vector2<f64>, cost: f64, out: &mut Foothold) {
        let r = &self.regions.regions()[region];
        out.leg = leg;
        out.p_proj = r.lift(q);
        out.region = region;
        out.constraint.clear();
        out.constraint.extend_from_slice(&r.half_planes);
        out.normal = r.normal;
        out.offset = r.offset;
        out.cost = cost;
    }

    /// Touchdowns (leg, touchdown time s, region index) whose region the following
    /// [`Self::plan_horizon`] calls keep: their foothold is the best point of that region, not of
    /// the best region, as long as the region is in reach (else the usual choice). Replaces the
    /// previous list; no allocation for up to one touchdown per leg.
    ///
    /// Why: a swing under way must not switch to another stone. The velocity feedback moves the
    /// nominal foothold with every update; when it sits near the middle of a gap, a surge of the
    /// base flips the best region to the next stone (0.3 m or more away) while the foot is in the
    /// air, and what is left of the swing cannot get there: an Aliengo's hind foot lifted to step
    /// on its bar again, was sent to the floor beyond the gap half way through the swing and came
    /// down 0.11 m short, in the gap.
    pub fn keep_regions(&mut self, kept: impl IntoIterator<Item = (usize, f64, usize)>) {
        self.kept.clear();
        self.kept.extend(kept);
    }

    /// The best point of region `region` alone for `p_nom` (see [`Self::project_preferring`]);
    /// `NoRegionInReach` when that region is out of the leg's reach or does not exist.
    pub fn project_onto(
        &self,
        leg: usize,
        p_nom: &Vector3<f64>,
        p_hip: &Vector3<f64>,
        region: usize,
        out: &mut Foothold,
    ) -> Result<(), FootholdError> {
        check_input(leg, p_nom, p_hip)?;
        let r = self
            .regions
            .regions()
            .get(region)
            .ok_or(FootholdError::NoRegionInReach)?;
        let limits = &self.settings.limits;
        let (q, cost) = best_in_region(
            r,
            &p_nom.xy(),
            p_hip,
            limits,
            self.settings.search_iterations,
            f64::INFINITY,
        )
        .ok_or(FootholdError::NoRegionInReach)?;
        self.fill(leg, region, &q, cost, out);
        Ok(())
    }

    /// Projects the footholds of every touchdown of every leg in the open window `(t0_s, t0_s + horizon_s)`.
    ///
    /// `hip_at(leg, t)` is the hip position (m, world) the base plan predicts at time `t`; the
    /// nominal foothold is taken at mid-stance (`raibert_nominal_foothold` with `v`, `v_des`,
    /// `z_des`, `g`) and the reach is measured from the same hip. `out` is reused entry by entry
    /// (its buffers survive between calls). A touchdown planned in the previous call keeps its
    /// region unless another is better by `region_hysteresis_m`. Returns how many touchdowns were
    /// planned.
    #[allow(clippy::too_many_arguments)]
    pub fn plan_horizon(
        &mut self,
        schedule: &GaitSchedule,
        t0_s: f64,
        horizon_s: f64,
        mut hip_at: impl FnMut(usize, f64) -> Vector3<f64>,
        v: &Vector3<f64>,
        v_des: &Vector3<f64>,
        z_des: f64,
        g: f64,
        out: &mut Vec<PlannedFoothold>,
    ) -> usize {
        let mut count = 0;
        let t1 = t0_s + horizon_s;
        let mut stances = std::mem::take(&mut self.stances);
        let capacity = self.max_half_planes();
        for leg in 0..N_LEGS {
            schedule.stance_phases(leg, t0_s, t1, &mut stances);
            for st in stances
                .iter()
                .filter(|s| s.touchdown_s > t0_s && s.touchdown_s < t1)
            {
                let t_nom = st.mid_s().unwrap_or(st.touchdown_s);
                let p_hip = hip_at(leg, t_nom);
                let p_nom = raibert_nominal_foothold(p_hip, *v, *v_des, z_des, g);
                if count == out.len() {
                    out.push(PlannedFoothold {
                        leg,
                        touchdown_s: 0.0,
                        nominal_time_s: 0.0,
                        p_nom,
                        foothold: Foothold::with_capacity(capacity),
                        status: Err(FootholdError::NoRegionInReach),
                    });
                }
                let entry = &mut out[count];
                entry.leg = leg;
                entry.touchdown_s = st.touchdown_s;
                entry.nominal_time_s = t_nom;
                entry.p_nom = p_nom;
                let preferred = region_of(&self.previous, leg, st.touchdown_s);
                let kept = region_of(&self.kept, leg, st.touchdown_s).is_some_and(|region| {
                    self.project_onto(leg, &p_nom, &p_hip, region, &mut entry.foothold)
                        .is_ok()
                });
                entry.status = if kept {
                    Ok(())
                } else {
                    self.project_preferring(leg, &p_nom, &p_hip, preferred, &mut entry.foothold)
                };
                count += 1;
            }
        }
        self.stances = stances;
        out.truncate(count);
        self.previous.clear();
        self.previous.extend(
            out.iter()
                .filter(|p| p.status.is_ok())
                .map(|p| (p.leg, p.touchdown_s, p.foothold.region)),
        );
        count
    }
}

/// The region recorded for `leg`'s touchdown at `touchdown_s` in `list` of (leg, touchdown
/// time s, region).
fn region_of(list: &[(usize, f64, usize)], leg: usize, touchdown_s: f64) -> Option<usize> {
    list.iter()
        .find(|(l, td, _)| *l == leg && (td - touchdown_s).abs() < 1e-6)
        .map(|(_, _, region)| *region)
}

/// `InvalidInput` for a leg index ≥ 4 or a non-finite nominal foothold or hip.
fn check_input(
    leg: usize,
    p_nom: &Vector3<f64>,
    p_hip: &Vector3<f64>,
) -> Result<(), FootholdError> {
    if leg >= N_LEGS || !p_nom.iter().chain(p_hip.iter()).all(|v| v.is_finite()) {
        return Err(FootholdError::InvalidInput);
    }
    Ok(())
}

/// Golden-section minimum of a convex function on `[0, 1]`: `(argmin, min)`.
fn golden_section(mut f: impl FnMut(f64) -> f64, iterations: usize) -> (f64, f64) {
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (0.0, 1.0);
    let mut c = b - (b - a) * INV_PHI;
    let mut d = a + (b - a) * INV_PHI;
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iterations {
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - (b - a) * INV_PHI;
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + (b - a) * INV_PHI;
            fd = f(d);
        }
    }
    // The ends too: the minimum of a convex function may sit exactly on one.
    let mid = 0.5 * (a + b);
    [(mid, f(mid)), (0.0, f(0.0)), (1.0, f(1.0))]
        .into_iter()
        .fold(
            (mid, f64::INFINITY),
            |best, c| if c.1 < best.1 { c } else { best },
        )
}

/// Best point of one region and its cost, or `None` when the region is out of reach or cannot
/// beat `bound` (the best cost found so far in other regions).
///
/// The objective is convex on the region, so its minimum is either the unconstrained minimum
/// (on the chord from the hip's foot on the plane to `p_nom`, exactly so on horizontal planes)
/// when that lies inside, or on an edge; each is a 1-D convex search. Hard limits enter the
/// searches as steep convex penalties and are checked exactly on the result.
fn best_in_region(
    region: &ConvexRegion,
    p_nom_xy: &Vector2<f64>,
    p_hip: &Vector3<f64>,
    limits: &KinematicLimits,
    iterations: usize,
    bound: f64,
) -> Option<(Vector2<f64>, f64)> {
    let reach = |q: &Vector2<f64>| (region.lift(q) - p_hip).norm();
    let z_max = p_hip.z - limits.min_hip_clearance_m;
    let cost = |q: &Vector2<f64>| {
        let excess = (reach(q) - limits.nominal_reach_m).max(0.0);
        (p_nom_xy - q).norm() + limits.weight * excess * excess
    };
    // The penalised searches converge onto the kink at a hard limit from either side; a
    // micrometre of slack keeps such a minimiser instead of discarding the region.
    const LIMIT_TOL: f64 = 1e-6;
    let feasible = |q: &Vector2<f64>| {
        reach(q) <= limits.max_reach_m + LIMIT_TOL && region.height_at(q) <= z_max + LIMIT_TOL
    };
    const PENALTY: f64 = 1e3;
    let penalised = |q: &Vector2<f64>| {
        cost(q)
            + PENALTY
                * ((reach(q) - limits.max_reach_m).max(0.0)
                    + (region.height_at(q) - z_max).max(0.0))
    };

    let q_nom = region.closest_point(p_nom_xy);
    let lower_bound = (p_nom_xy - q_nom).norm();
    if lower_bound >= bound {
        return None;
    }
    if reach(&q_nom) <= limits.nominal_reach_m && region.height_at(&q_nom) <= z_max {
        // f_kin vanishes at the nearest point, which minimises the distance term: optimal.
        return Some((q_nom, lower_bound));
    }
    let mut best: Option<(Vector2<f64>, f64)> = None;
    let offer = |q: Vector2<f64>, best: &mut Option<(Vector2<f64>, f64)>| {
        if feasible(&q) {
            let c = cost(&q);
            if best.is_none_or(|(_, b)| c < b) {
                *best = Some((q, c));
            }
        }
    };
    // A 1-D convex search on the segment [a, b] (skipped when even its nearest point to p_nom
    // cannot beat what is known, since f_kin ≥ 0).
    let search_segment = |a: Vector2<f64>,
                          b: Vector2<f64>,
                          best: &mut Option<(Vector2<f64>, f64)>| {
        let seg_bound = (crate::geometry::closest_on_segment(p_nom_xy, &a, &b) - p_nom_xy).norm();
        let known = best.map_or(bound, |(_, c)| c.min(bound));
        let hip_gap =
            (crate::geometry::closest_on_segment(&p_hip.xy(), &a, &b) - p_hip.xy()).norm();
        if seg_bound >= known || hip_gap > limits.max_reach_m {
            return;
        }
        let (lambda, _) = golden_section(|l| penalised(&(a + (b - a) * l)), iterations);
        offer(a + (b - a) * lambda, best);
    };
    // Interior candidate: between the point of the plane nearest the hip and p_nom (exact on a
    // horizontal plane by symmetry); on a tilted plane refined by alternating line searches.
    let signed = region.normal.dot(p_hip) - region.offset;
    let hip_foot = (p_hip - region.normal * signed).xy();
    let chord = p_nom_xy - hip_foot;
    let (lambda, _) = golden_section(|l| penalised(&(hip_foot + chord * l)), iterations);
    let mut q_int = hip_foot + chord * lambda;
    let tilted = region.normal.x.abs() + region.normal.y.abs() > 1e-9;
    if tilted && chord.norm() > 1e-12 {
        let along = chord / chord.norm();
        let across = Vector2::new(-along.y, along.x);
        let span = limits.max_reach_m;
        for _ in 0..3 {
            for dir in [across, along] {
                let a = q_int - dir * span;
                let (l, _) =
                    golden_section(|l| penalised(&(a + dir * (2.0 * span * l))), iterations);
                q_int = a + dir * (2.0 * span * l);
            }
        }
    }
    if region.contains(&q_int, 0.0) {
        offer(q_int, &mut best);
    }
    // Edge candidates.
    let n = region.boundary.len();
    for i in 0..n {
        search_segment(region.boundary[i], region.boundary[(i + 1) % n], &mut best);
    }
    // The foot-below-hip limit is a line on a tilted plane; its chord across the polygon is one
    // more place the minimum can sit.
    let a_line = Vector2::new(-region.normal.x, -region.normal.y);
    let norm = a_line.norm();
    if norm > 1e-9 {
        let (a_line, b_line) = (
            a_line / norm,
            (z_max * region.normal.z - region.offset) / norm,
        );
        let (q0, d) = (a_line * b_line, Vector2::new(-a_line.y, a_line.x));
        let (mut t_lo, mut t_hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for h in &region.half_planes {
            let (slope, room) = (h.a.dot(&d), h.b - h.a.dot(&q0));
            if slope.abs() < 1e-12 {
                if room < 0.0 {
                    t_hi = f64::NEG_INFINITY;
                }
            } else if slope > 0.0 {
                t_hi = t_hi.min(room / slope);
            } else {
                t_lo = t_lo.max(room / slope);
            }
        }
        if t_lo < t_hi {
            search_segment(q0 + d * t_lo, q0 + d * t_hi, &mut best);
        }
    }
    best.filter(|(_, c)| *c < bound)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raibert_feedback() {
        let p = raibert_nominal_foothold(
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.5, 0.0, 0.0),
            Vector3::new(0.3, 0.1, 0.0),
            0.4,
            9.81,
        );
        let k = (0.4f64 / 9.81).sqrt();
        assert!((p - Vector3::new(1.0 + 0.2 * k, -0.1 * k, 0.0)).norm() < 1e-12);
        let q =
            raibert_nominal_foothold(Vector3::zeros(), Vector3::x(), Vector3::zeros(), 0.4, 0.0);
        assert_eq!(q, Vector3::zeros());
    }

    #[test]
    fn moved_regions_must_be_the_same_regions() {
        let boxes = |n: usize| -> Vec<crate::TerrainBox> {
            (0..n)
                .map(|i| {
                    let x = i as f64;
                    crate::TerrainBox::from_bounds(x, x + 0.5, -1.0, 1.0, -0.5, 0.0)
                })
                .collect()
        };
        let two = SafeRegions::from_boxes(&boxes(2), 0.0).unwrap();
        let mut planner = FootholdPlanner::new(two.clone(), FootholdSettings::default()).unwrap();
        let three = SafeRegions::from_boxes(&boxes(3), 0.0).unwrap();
        assert_eq!(
            planner.set_moved_regions(three),
            Err(TerrainError::LengthMismatch {
                expected: 2,
                got: 3
            })
        );
        assert_eq!(planner.regions().len(), 2);
        assert_eq!(planner.set_moved_regions(two), Ok(()));
    }
}
