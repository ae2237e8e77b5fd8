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
//!   case, computed exactly. Otherwise the optimum is searched (golden section) on the chord from
//!   the point nearest to `p_nom` to the point nearest to the hip; both are in the convex region,
//!   so every candidate is too. This is exact when either term is inactive and a close upper bound
//!   otherwise.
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
}

impl Default for FootholdSettings {
    fn default() -> Self {
        Self {
            limits: KinematicLimits::default(),
            search_iterations: 32,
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
        Ok(())
    }
}

/// Why no foothold was returned.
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
        Self {
            leg: 0,
            p_proj: Vector3::zeros(),
            region: usize::MAX,
            constraint: Vec::new(),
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
}

impl FootholdPlanner {
    /// A planner over `regions`.
    pub fn new(regions: SafeRegions, settings: FootholdSettings) -> Result<Self, TerrainError> {
        settings.validate()?;
        Ok(Self {
            regions,
            settings,
            stances: Vec::with_capacity(32),
        })
    }

    /// The regions projected onto.
    pub fn regions(&self) -> &SafeRegions {
        &self.regions
    }

    /// Replaces the regions (new map); settings are kept.
    pub fn set_regions(&mut self, regions: SafeRegions) {
        self.regions = regions;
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
        if leg >= N_LEGS || !p_nom.iter().chain(p_hip.iter()).all(|v| v.is_finite()) {
            return Err(FootholdError::InvalidInput);
        }
        let limits = &self.settings.limits;
        let (p_nom_xy, hip_xy) = (p_nom.xy(), p_hip.xy());
        let mut best: Option<(usize, Vector2<f64>, f64)> = None;
        for (i, region) in self.regions.regions().iter().enumerate() {
            // Cheap reject: the whole region is farther than the hard reach in x-y.
            if region.signed_distance(&hip_xy) > limits.max_reach_m {
                continue;
            }
            let Some((q, cost)) = best_in_region(
                region,
                &p_nom_xy,
                p_hip,
                limits,
                self.settings.search_iterations,
            ) else {
                continue;
            };
            if best.is_none_or(|(_, _, c)| cost < c) {
                best = Some((i, q, cost));
            }
        }
        let (i, q, cost) = best.ok_or(FootholdError::NoRegionInReach)?;
        let region = &self.regions.regions()[i];
        out.leg = leg;
        out.p_proj = region.lift(&q);
        out.region = i;
        out.constraint.clear();
        out.constraint.extend_from_slice(&region.half_planes);
        out.normal = region.normal;
        out.offset = region.offset;
        out.cost = cost;
        Ok(())
    }

    /// Projects the footholds of every touchdown of every leg in `(t0_s, t0_s + horizon_s]`.
    ///
    /// `hip_at(leg, t)` is the hip position (m, world) the base plan predicts at time `t`; the
    /// nominal foothold is taken at mid-stance (`raibert_nominal_foothold` with `v`, `v_des`,
    /// `z_des`, `g`) and the reach is measured from the same hip. `out` is reused entry by entry
    /// (its buffers survive between calls). Returns how many touchdowns were planned.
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
        for leg in 0..N_LEGS {
            schedule.stance_phases(leg, t0_s, t1, &mut stances);
            for st in stances
                .iter()
                .filter(|s| s.touchdown_s > t0_s && s.touchdown_s <= t1)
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
                        foothold: Foothold::empty(),
                        status: Err(FootholdError::NoRegionInReach),
                    });
                }
                let entry = &mut out[count];
                entry.leg = leg;
                entry.touchdown_s = st.touchdown_s;
                entry.nominal_time_s = t_nom;
                entry.p_nom = p_nom;
                entry.status = self.project_into(leg, &p_nom, &p_hip, &mut entry.foothold);
                count += 1;
            }
        }
        self.stances = stances;
        out.truncate(count);
        count
    }
}

/// Best point of one region and its cost, or `None` when the region is out of reach.
fn best_in_region(
    region: &ConvexRegion,
    p_nom_xy: &Vector2<f64>,
    p_hip: &Vector3<f64>,
    limits: &KinematicLimits,
    iterations: usize,
) -> Option<(Vector2<f64>, f64)> {
    let reach = |q: &Vector2<f64>| (region.lift(q) - p_hip).norm();
    let f_kin = |d: f64| {
        let excess = (d - limits.nominal_reach_m).max(0.0);
        limits.weight * excess * excess
    };
    let cost = |q: &Vector2<f64>| (p_nom_xy - q).norm() + f_kin(reach(q));
    let below_hip = |q: &Vector2<f64>| region.height_at(q) <= p_hip.z - limits.min_hip_clearance_m;

    let q_nom = region.closest_point(p_nom_xy);
    let d_nom = reach(&q_nom);
    if d_nom <= limits.nominal_reach_m {
        return below_hip(&q_nom).then(|| (q_nom, cost(&q_nom)));
    }
    let q_hip = region.closest_point(&p_hip.xy());
    if reach(&q_hip) > limits.max_reach_m {
        return None;
    }
    let at = |lambda: f64| q_nom + (q_hip - q_nom) * lambda;
    // Reach is convex along the chord and feasible at its hip end: the feasible part is [lo, 1].
    let mut lo = 0.0;
    if d_nom > limits.max_reach_m {
        let (mut a, mut b) = (0.0, 1.0);
        for _ in 0..48 {
            let m = 0.5 * (a + b);
            if reach(&at(m)) > limits.max_reach_m {
                a = m
            } else {
                b = m
            }
        }
        lo = b;
    }
    // Golden section on the convex cost over [lo, 1].
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (lo, 1.0);
    let mut c = b - (b - a) * INV_PHI;
    let mut d = a + (b - a) * INV_PHI;
    let (mut fc, mut fd) = (cost(&at(c)), cost(&at(d)));
    for _ in 0..iterations {
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - (b - a) * INV_PHI;
            fc = cost(&at(c));
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + (b - a) * INV_PHI;
            fd = cost(&at(d));
        }
    }
    // Compare with the chord's ends so the answer is never worse than the feasible endpoint.
    let mut best = (at(0.5 * (a + b)), f64::INFINITY);
    for lambda in [0.5 * (a + b), lo, 1.0] {
        let q = at(lambda);
        let cq = cost(&q);
        if reach(&q) <= limits.max_reach_m && cq < best.1 {
            best = (q, cq);
        }
    }
    // The chord lies in the region; guard against rounding at its border anyway.
    let q = region.closest_point(&best.0);
    (below_hip(&q) && reach(&q) <= limits.max_reach_m + 1e-9).then(|| (q, cost(&q)))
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
}
