//! From the gait schedule and the safe terrain to the [`ContactPlan`] the MPC honours: the
//! footholds of every touchdown in the horizon (Raibert heuristic at mid-stance, projected onto
//! the safe regions by the terrain crate) and the swing paths between them.
//!
//! The planner remembers where each foot last stood, so a swing in progress keeps its lift-off
//! point from one update to the next and only its landing point is re-projected (the velocity
//! feedback of the Raibert heuristic moves it). Later swings start where the previous one lands.
//!
//! Landing lock: once a swing is past [`FootstepPlanner::landing_lock_fraction`] of its duration
//! (default 0: as soon as it has lifted off), its landing (projected foothold and region) is
//! frozen until it touches down. Why: when the nominal foothold sits midway between two bars, the
//! velocity feedback of a re-plan can flip the projection to the next bar (0.30 m away) tens of
//! milliseconds before touchdown; the prediction model cannot follow that late and the foot
//! lands over the gap. A landing chosen at lift-off is reachable because the whole swing is
//! planned towards it.
//!
//! Region lock: from lift-off on, a swing lands on the region it lifted off for; the velocity
//! feedback still moves its landing point inside that region until the landing lock, but no
//! longer to another stone (see [`terrain::FootholdPlanner::keep_regions`] for the fall this
//! prevents). Only a region that went out of the leg's reach is given up.
//!
//! Fallback: a swing that is not yet locked and finds no foothold within reach, or whose path
//! cannot clear the terrain, steps in place instead (it lands where it lifted off, projected
//! onto the nearest safe region within [`STEP_IN_PLACE_REACH_M`]) and is counted
//! ([`FootstepPlanner::fallbacks`]). Why: one such swing anywhere in the 3 s horizon (a
//! foothold beyond the end of a floor, a swing beside a block) used to fail the whole contact
//! plan, so the robot lost every plan until the obstacle was out of the horizon; stepping in
//! place keeps the nearer, feasible steps and leaves it to the MPC and the global plan to stop
//! or steer. A locked swing does not fall back: its landing must not move late.

use nalgebra::Vector3;
use quad_model::N_LEGS;
use terrain::{
    FootholdPlanner, FootholdSettings, GaitSchedule, PlannedFoothold, SafeRegions, SwingPhase,
    SwingSettings, SwingTrajectory, TerrainError,
};

use crate::contact::{ContactPlan, Swing, Touchdown};
use crate::dynamics::GRAVITY;

/// Why no contact plan could be made.
#[derive(Clone, Debug, PartialEq)]
pub enum FootstepError {
    /// No safe region within reach for a touchdown of `leg` at `touchdown_s`.
    NoFoothold {
        /// Leg index.
        leg: usize,
        /// Touchdown time, s.
        touchdown_s: f64,
    },
    /// The swing of `leg` could not be planned over the terrain.
    Swing {
        /// Leg index.
        leg: usize,
        /// The terrain crate's reason.
        error: terrain::SwingError,
    },
    /// A measured foot position or the base velocity is not finite.
    NonFinite,
    /// The update time is not finite or beyond [`crate::mpc::MAX_T_NOW_S`] (a clock in
    /// nanoseconds passed as seconds), or the horizon is not a positive finite length: at such
    /// times one gait period is below the resolution of an f64 and the plan could never advance.
    InvalidTime,
}

impl core::fmt::Display for FootstepError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FootstepError::NoFoothold { leg, touchdown_s } => {
                write!(
                    f,
                    "no safe foothold in reach for leg {leg} at t = {touchdown_s:.3} s"
                )
            }
            FootstepError::Swing { leg, error } => write!(f, "swing of leg {leg}: {error}"),
            FootstepError::NonFinite => write!(f, "non-finite foot position or velocity"),
            FootstepError::InvalidTime => write!(
                f,
                "update time or horizon out of range (a clock in ns passed as s?)"
            ),
        }
    }
}

impl std::error::Error for FootstepError {}

/// What the footstep planner needs to know about the robot's motion at the update.
#[derive(Clone, Copy, Debug)]
pub struct FootstepInput<'a> {
    /// Update time, s.
    pub t_now_s: f64,
    /// Planning window, s (the MPC horizon).
    pub horizon_s: f64,
    /// Measured foot contact points (soles, world, as [`crate::LocalMpc::leg_kinematics`] gives
    /// them), m.
    pub feet: &'a [Vector3<f64>; N_LEGS],
    /// Measured base velocity (world), m/s.
    pub v: Vector3<f64>,
    /// Desired base velocity now (world), m/s.
    pub v_des: Vector3<f64>,
    /// Desired base height above the feet, m (the Raibert gain `√(z/g)`).
    pub z_des_m: f64,
}

/// Builds contact plans on a terrain (see the module docs).
#[derive(Clone, Debug)]
pub struct FootstepPlanner {
    footholds: FootholdPlanner,
    swing_settings: SwingSettings,
    last_stance: [Option<Vector3<f64>>; N_LEGS],
    planned: Vec<PlannedFoothold>,
    phases: Vec<SwingPhase>,
    landing_lock_fraction: f64,
    locked: [Option<LockedLanding>; N_LEGS],
    /// The region each swing in the air lands on: (touchdown time, region index).
    region_locks: [Option<(f64, usize)>; N_LEGS],
    region_lock: bool,
    fallbacks: u64,
}

/// How far from its lift-off point a step in place may land (the distance to the nearest safe
/// region), m: a foot stands at most the regions' margin outside them, plus slip.
pub const STEP_IN_PLACE_REACH_M: f64 = 0.12;

/// The frozen landing of a swing in progress.
#[derive(Clone, Debug)]
struct LockedLanding {
    touchdown_s: f64,
    touchdown: Touchdown,
}

/// Default [`FootstepPlanner::landing_lock_fraction`]: lock at lift-off.
pub const DEFAULT_LANDING_LOCK_FRACTION: f64 = 0.0;

impl FootstepPlanner {
    /// A planner on `regions`.
    pub fn new(
        regions: SafeRegions,
        foothold_settings: FootholdSettings,
        swing_settings: SwingSettings,
    ) -> Result<Self, TerrainError> {
        Ok(Self {
            footholds: FootholdPlanner::new(regions, foothold_settings)?,
            swing_settings,
            last_stance: [None; N_LEGS],
            planned: Vec::new(),
            phases: Vec::new(),
            landing_lock_fraction: DEFAULT_LANDING_LOCK_FRACTION,
            locked: [const { None }; N_LEGS],
            region_locks: [None; N_LEGS],
            region_lock: true,
            fallbacks: 0,
        })
    }

    /// Fraction of a swing's duration (in [0, 1]) after which its landing no longer moves
    /// (see the module docs). Default [`DEFAULT_LANDING_LOCK_FRACTION`] (0, at lift-off);
    /// larger values let the velocity feedback correct a landing for longer, at the risk of a
    /// late jump to another region; 1 turns the lock off.
    pub fn landing_lock_fraction(&self) -> f64 {
        self.landing_lock_fraction
    }

    /// Sets [`FootstepPlanner::landing_lock_fraction`]; `None` (and no change) outside [0, 1].
    pub fn set_landing_lock_fraction(&mut self, fraction: f64) -> Option<()> {
        if !(0.0..=1.0).contains(&fraction) {
            return None;
        }
        self.landing_lock_fraction = fraction;
        Some(())
    }

    /// Whether a swing keeps the region it lifted off for (module docs; default true).
    pub fn region_lock(&self) -> bool {
        self.region_lock
    }

    /// Turns the region lock on or off (off: a swing's region is re-chosen at every update until
    /// the landing lock, as before the lock existed; for comparisons).
    pub fn set_region_lock(&mut self, on: bool) {
        self.region_lock = on;
        self.region_locks = [None; N_LEGS];
    }

    /// The landing of `leg`'s swing `phase` if it is locked at `t_now_s`; drops a lock whose
    /// swing has landed.
    fn locked_landing(
        &mut self,
        leg: usize,
        phase: &SwingPhase,
        t_now_s: f64,
    ) -> Option<Touchdown> {
        let lock = self.locked[leg].as_ref()?;
        if t_now_s >= lock.touchdown_s {
            self.locked[leg] = None;
            return None;
        }
        ((lock.touchdown_s - phase.touchdown_s).abs() < 1e-6).then(|| lock.touchdown.clone())
    }

    /// True when `phase` is past the lock point at `t_now_s` (and has not landed).
    fn past_lock_point(&self, phase: &SwingPhase, t_now_s: f64) -> bool {
        let lock_s =
            phase.liftoff_s + self.landing_lock_fraction * (phase.touchdown_s - phase.liftoff_s);
        // Fraction 1 never locks: the swing has landed when its touchdown is reached.
        self.landing_lock_fraction < 1.0 && t_now_s >= lock_s && t_now_s < phase.touchdown_s
    }

    /// Replaces the regions by the same regions seen from a moved frame
    /// ([`terrain::FootholdPlanner::set_moved_regions`]); landings already locked stay where they
    /// were planned, as a swing under way does not follow a map update.
    pub fn set_moved_regions(&mut self, regions: SafeRegions) -> Result<(), TerrainError> {
        self.footholds.set_moved_regions(regions)
    }

    /// The safe regions.
    pub fn regions(&self) -> &SafeRegions {
        self.footholds.regions()
    }

    /// Contact plan over `[t_now, t_now + horizon]`; `hip_at(leg, t)` is the hip position (world)
    /// the target trajectory predicts.
    pub fn plan(
        &mut self,
        schedule: &GaitSchedule,
        input: &FootstepInput<'_>,
        hip_at: impl FnMut(usize, f64) -> Vector3<f64>,
    ) -> Result<ContactPlan, FootstepError> {
        let finite = input.feet.iter().all(|p| p.iter().all(|v| v.is_finite()))
            && input
                .v
                .iter()
                .chain(input.v_des.iter())
                .all(|v| v.is_finite());
        if !finite {
            return Err(FootstepError::NonFinite);
        }
        let time_ok = input.t_now_s.is_finite()
            && input.t_now_s.abs() <= crate::mpc::MAX_T_NOW_S
            && input.horizon_s.is_finite()
            && input.horizon_s > 0.0;
        if !time_ok {
            return Err(FootstepError::InvalidTime);
        }
        let t0 = input.t_now_s;
        let t1 = t0 + input.horizon_s;
        for leg in 0..N_LEGS {
            if schedule.in_contact(leg, t0) || self.last_stance[leg].is_none() {
                self.last_stance[leg] = Some(input.feet[leg]);
            }
        }
        // A swing in the air keeps the region it lifted off for (module docs).
        for lock in self.region_locks.iter_mut() {
            if lock.is_some_and(|(touchdown_s, _)| t0 >= touchdown_s) {
                *lock = None;
            }
        }
        self.footholds.keep_regions(
            self.region_locks
                .iter()
                .enumerate()
                .filter_map(|(leg, lock)| lock.map(|(td, region)| (leg, td, region))),
        );
        // Footholds for every touchdown up to one gait period past the horizon, so a swing that
        // starts inside the horizon always knows where it lands.
        let extra = schedule.params_at(t1).period_s;
        self.footholds.plan_horizon(
            schedule,
            t0 - 1e-9,
            input.horizon_s + extra,
            hip_at,
            &input.v,
            &input.v_des,
            input.z_des_m,
            -GRAVITY[2],
            &mut self.planned,
        );
        let mut plan = ContactPlan::default();
        for leg in 0..N_LEGS {
            schedule.swing_phases(leg, t0, t1, &mut self.phases);
            let mut p_lift = self.last_stance[leg].unwrap_or(input.feet[leg]);
            let phases = core::mem::take(&mut self.phases);
            for phase in &phases {
                let (touchdown, path) = match self.locked_landing(leg, phase, t0) {
                    Some(locked) => {
                        let path = self.swing(leg, p_lift, &locked, phase)?;
                        (locked, path)
                    }
                    None => {
                        let planned = self
                            .projected_landing(leg, phase)
                            .and_then(|td| Ok((td.clone(), self.swing(leg, p_lift, &td, phase)?)));
                        let (touchdown, path) = match planned {
                            Ok(planned) => planned,
                            Err(error) => {
                                let fallback = self.step_in_place(p_lift).ok_or(error.clone())?;
                                let path = self
                                    .swing(leg, p_lift, &fallback, phase)
                                    .map_err(|_| error)?;
                                self.fallbacks += 1;
                                (fallback, path)
                            }
                        };
                        if self.past_lock_point(phase, t0) {
                            self.locked[leg] = Some(LockedLanding {
                                touchdown_s: phase.touchdown_s,
                                touchdown: touchdown.clone(),
                            });
                        }
                        (touchdown, path)
                    }
                };
                let in_the_air = phase.liftoff_s <= t0 && t0 < phase.touchdown_s;
                if self.region_lock && in_the_air && self.region_locks[leg].is_none() {
                    self.region_locks[leg] = Some((phase.touchdown_s, touchdown.region));
                }
                let p_proj = touchdown.p_proj;
                plan.swings[leg].push(Swing {
                    liftoff_s: phase.liftoff_s,
                    touchdown_s: phase.touchdown_s,
                    path: path.curve(),
                    touchdown,
                });
                p_lift = p_proj;
            }
            self.phases = phases;
        }
        Ok(plan)
    }

    /// Swings that stepped in place instead (see the module docs), since construction.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks
    }

    /// The swing path of `leg` from `p_lift` to `touchdown` over `phase`.
    fn swing(
        &self,
        leg: usize,
        p_lift: Vector3<f64>,
        touchdown: &Touchdown,
        phase: &SwingPhase,
    ) -> Result<SwingTrajectory, FootstepError> {
        SwingTrajectory::plan(
            p_lift,
            touchdown.p_proj,
            phase.liftoff_s,
            phase.touchdown_s,
            self.footholds.regions(),
            &self.swing_settings,
        )
        .map_err(|error| FootstepError::Swing { leg, error })
    }

    /// A landing at `p_lift` projected onto the nearest safe region, if one is within
    /// [`STEP_IN_PLACE_REACH_M`].
    fn step_in_place(&self, p_lift: Vector3<f64>) -> Option<Touchdown> {
        let regions = self.footholds.regions();
        let (index, distance) = regions.nearest_region(&p_lift)?;
        if distance > STEP_IN_PLACE_REACH_M {
            return None;
        }
        let region = regions.region(index)?;
        Some(Touchdown {
            p_proj: region.lift(&region.closest_point(&p_lift.xy())),
            region: index,
            half_planes: region.half_planes.iter().map(|h| (h.a, h.b)).collect(),
        })
    }

    /// The projected foothold this update planned for `leg`'s swing `phase`.
    fn projected_landing(
        &self,
        leg: usize,
        phase: &SwingPhase,
    ) -> Result<Touchdown, FootstepError> {
        let planned = self
            .planned
            .iter()
            .filter(|p| p.leg == leg)
            .min_by(|a, b| {
                let da = (a.touchdown_s - phase.touchdown_s).abs();
                let db = (b.touchdown_s - phase.touchdown_s).abs();
                da.partial_cmp(&db).unwrap_or(core::cmp::Ordering::Equal)
            })
            .filter(|p| (p.touchdown_s - phase.touchdown_s).abs() < 1e-6);
        let no_foothold = FootstepError::NoFoothold {
            leg,
            touchdown_s: phase.touchdown_s,
        };
        let Some(planned) = planned else {
            return Err(no_foothold);
        };
        if planned.status.is_err() {
            return Err(no_foothold);
        }
        let fh = &planned.foothold;
        Ok(Touchdown {
            p_proj: fh.p_proj,
            region: fh.region,
            half_planes: fh.constraint.iter().map(|h| (h.a, h.b)).collect(),
        })
    }
}
