//! The host side of one robot's walking loop: footholds and swing paths from the gait and the
//! terrain, then one local-MPC update, from the state the robot's controller estimated.
//!
//! [`RobotPlanner::plan`] is one 200 Hz update. The walking loop runs one per robot on a thread
//! of its own and hands each plan to the robot's controller one MPC period later: in process
//! (the simulator's lockstep loop) or across processes (the planner host).

use crate::footsteps::{FootstepError, FootstepInput, FootstepPlanner};
use crate::layout::{P, QJ, TH, V};
use crate::mpc::state_from_pinocchio;
use crate::rotation::rotation_zyx;
use crate::{LocalMpc, LocalMpcError, LocalMpcSettings, RobotTarget, UpdateInfo, UpdateStatus};
use nalgebra::Vector3;
use quad_model::{ConfigVector, Leg, Model, N_LEGS, TangentVector};
use robot_plan::PlanMessage;
use terrain::{FootholdSettings, GaitSchedule, SafeRegions, SwingSettings, TerrainError};

use crate::guide::Guide;

/// Why a planner could not be built.
#[derive(Debug)]
pub enum PlannerError {
    /// The MPC refused its settings.
    Mpc(LocalMpcError),
    /// The foothold planner refused its settings or regions.
    Terrain(TerrainError),
}

impl core::fmt::Display for PlannerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlannerError::Mpc(e) => write!(f, "local MPC: {e}"),
            PlannerError::Terrain(e) => write!(f, "footstep planner: {e}"),
        }
    }
}

impl std::error::Error for PlannerError {}

/// What one update produced.
#[derive(Debug)]
pub struct PlanOutcome {
    /// The new plan as the firmware's plan message, `None` when the update failed (the
    /// controller keeps the previous one).
    pub plan: Option<Box<PlanMessage>>,
    /// The MPC's report (`None` when the footstep planner failed before it).
    pub info: Option<UpdateInfo>,
    /// The footstep planner's error, if it failed.
    pub footsteps: Option<FootstepError>,
    /// Why a new map was refused (the update then planned nothing).
    pub terrain: Option<TerrainError>,
    /// Swings that stepped in place for want of a foothold or a clear path, all updates so far
    /// ([`FootstepPlanner::fallbacks`]; 0 when the map was refused).
    pub footstep_fallbacks: u64,
}

impl PlanOutcome {
    /// The outcome of an update whose new map was refused.
    pub fn terrain_refused(error: TerrainError) -> Self {
        Self {
            plan: None,
            info: None,
            footsteps: None,
            terrain: Some(error),
            footstep_fallbacks: 0,
        }
    }

    /// True when the update gave no new plan.
    pub fn failed(&self) -> bool {
        self.plan.is_none()
    }
}

/// How one robot plans.
#[derive(Clone, Debug)]
pub struct PlannerSettings {
    /// Local MPC settings.
    pub mpc: LocalMpcSettings,
    /// Foothold planner settings.
    pub footholds: FootholdSettings,
    /// Swing path settings.
    pub swing: SwingSettings,
    /// Base height above the feet, m (the Raibert gain's height).
    pub base_height_m: f64,
    /// Rate (1/s) at which the reference the planner follows closes the gap between the
    /// measured base and the guide ([`ConvergingReference`]).
    pub convergence_rate_per_s: f64,
    /// SQP iterations per update (at least 1; 0 counts as 1). 1 is the real-time iteration the
    /// paper runs at 200 Hz; each more costs one more linearization and QP, at the same time and
    /// state. Test 4b tracks the same with 2 as with 1 (`bench_closed_loop --sqp-iterations`).
    pub sqp_iterations: usize,
}

impl PlannerSettings {
    /// The trot tuned in MuJoCo on Unitree robots (the walking tests' planner), for a robot whose
    /// base stands `base_height_m` above its feet, with the foothold planner's `footholds`
    /// (its leg reach). The MPC's defaults are its own closed-loop tuning; in MuJoCo the base
    /// height weight went 800 → 5000, because with 800 the plan let the base sink ~3 cm during
    /// each two-leg stance, and the horizontal velocity weight 20 → 100, because with 20 the
    /// base swayed back and forth with a growing amplitude (±0.2 m/s after 3 s) until a Go1
    /// fell. The reference converges to the route at 3/s ([`ConvergingReference`]).
    pub fn unitree_trot(base_height_m: f64, footholds: FootholdSettings) -> Self {
        PlannerSettings {
            mpc: LocalMpcSettings {
                w_base: [
                    300.0, 300.0, 5000.0, 100.0, 100.0, 100.0, 100.0, 100.0, 20.0, 5.0, 5.0, 5.0,
                ],
                nominal_base_height_m: base_height_m,
                ..LocalMpcSettings::default()
            },
            footholds,
            swing: SwingSettings::default(),
            base_height_m,
            convergence_rate_per_s: 3.0,
            sqp_iterations: 1,
        }
    }
}

impl PlannerSettings {
    /// [`PlannerSettings::unitree_trot`] for `kind` at its walking height: the Go1 and the A1
    /// at 0.28 m with a Go1's reach (nominal 0.30 m, at most 0.38 m; an A1's legs are a little
    /// shorter, 0.2 m thigh and calf against 0.213 m, see the README on course (e)), the
    /// Aliengo at 0.35 m with the foothold planner's default reach, which is the Aliengo's.
    /// What the walking tests run (a team adds its own damping, see the simulator's
    /// `TeamWalkConfig::aliengo_pair`).
    pub fn unitree_trot_for(kind: quad_model::RobotKind) -> Self {
        match kind {
            quad_model::RobotKind::Go1 | quad_model::RobotKind::A1 => {
                Self::unitree_trot(GO1_BASE_HEIGHT_M, go1_footholds())
            }
            quad_model::RobotKind::Aliengo => {
                Self::unitree_trot(ALIENGO_BASE_HEIGHT_M, FootholdSettings::default())
            }
        }
    }
}

impl PlannerSettings {
    /// The base height (m) at which `kind` walks on terrain with steps (stairs, a landing): taller
    /// than on flat ground, about three quarters of its leg length, where its knees bend less.
    ///
    /// Why: stepping down a riser, the calf leaves the foot backward and upward at an angle set
    /// by the knee's bend; the more bent, the flatter, and a flat calf meets the edge behind the
    /// foot. Down 9 cm stairs with 0.3 m treads (course (e)) a pair of Go1s at 0.28 m, of A1s at
    /// 0.28 m and of Aliengos at 0.35 m each touched an edge with a calf or the trunk; the Go1s
    /// at 0.30 and 0.32 m (at 0.32 m also at 0.2 m/s and with ±15 N pushes), the A1s at 0.30 m
    /// (not at 0.31 or 0.32 m, where a thigh or the trunk touched) and the Aliengos at 0.40 m
    /// reached the goal.
    pub fn stair_base_height_m(kind: quad_model::RobotKind) -> f64 {
        match kind {
            quad_model::RobotKind::Go1 => 0.32,
            quad_model::RobotKind::A1 => 0.30,
            quad_model::RobotKind::Aliengo => 0.40,
        }
    }
}

/// Walking base height of the Go1 and the A1 above their feet, m.
pub const GO1_BASE_HEIGHT_M: f64 = 0.28;

/// Walking base height of the Aliengo above its feet, m.
pub const ALIENGO_BASE_HEIGHT_M: f64 = 0.35;

/// Foothold settings for a Go1's leg length, also used for the A1's slightly shorter legs:
/// nominal reach 0.30 m, hard reach 0.38 m.
pub fn go1_footholds() -> FootholdSettings {
    FootholdSettings {
        limits: terrain::KinematicLimits {
            nominal_reach_m: 0.30,
            max_reach_m: 0.38,
            weight: 20.0,
            min_hip_clearance_m: 0.12,
        },
        ..FootholdSettings::default()
    }
}

/// One robot's footstep planner and local MPC, following a [`Guide`]: a route of its own or its
/// share of the team's payload plan.
pub struct RobotPlanner {
    mpc: LocalMpc,
    footsteps: FootstepPlanner,
    gait: GaitSchedule,
    guide: Guide,
    /// The safe ground the base's attitude follows ([`ground_attitude`]): the footstep planner's
    /// regions, `None` when they are level (all horizontal at one height), where the attitude is
    /// zero and is not computed.
    ground: Option<SafeRegions>,
    hips: [Vector3<f64>; N_LEGS],
    base_height_m: f64,
    convergence_rate_per_s: f64,
    sqp_iterations: usize,
    yaw: f64,
    /// Sequence number of the last plan message sent.
    sequence: u64,
}

impl RobotPlanner {
    /// A planner for `model` on `regions`, walking `gait` after `guide` (a [`crate::route::Route`]
    /// or a [`crate::guide::TeamShare`]).
    pub fn new(
        model: &Model,
        settings: PlannerSettings,
        regions: SafeRegions,
        gait: GaitSchedule,
        guide: impl Into<Guide>,
    ) -> Result<Self, PlannerError> {
        let guide = guide.into();
        let PlannerSettings {
            mpc,
            footholds,
            swing,
            base_height_m,
            convergence_rate_per_s,
            sqp_iterations,
        } = settings;
        let mut mpc = LocalMpc::new(model, mpc).map_err(PlannerError::Mpc)?;
        // The point the Raibert heuristic puts each foot under: the foot of the nominal stance in
        // x-y (a Unitree thigh sits ~8 cm outboard of its hip joint, so a foot under the hip
        // joint would stand that much too narrow), at the hip's height for the reach checks.
        let nominal = *mpc.nominal_joints();
        let kin = mpc.leg_kinematics(&nominal);
        let hips = core::array::from_fn(|i| {
            let hip = model.hip_position(Leg::ALL[i]);
            Vector3::new(kin.h[i].x, kin.h[i].y, hip.z)
        });
        let ground = uneven(&regions);
        let mut footsteps =
            FootstepPlanner::new(regions, footholds, swing).map_err(PlannerError::Terrain)?;
        // Landings lock half way through a swing, not at lift-off (the planner's default): locked
        // at lift-off, the trot in place failed 3,232 of 3,999 MPC updates and the Go1 fell,
        // because the locked target could no longer follow the base's own drift; at one half a
        // re-plan still cannot move a landing late in the swing, which is what the lock is for.
        footsteps.set_landing_lock_fraction(0.5);
        Ok(Self {
            mpc,
            footsteps,
            gait,
            yaw: guide.start_yaw(),
            guide,
            ground,
            hips,
            base_height_m,
            convergence_rate_per_s,
            sqp_iterations,
            sequence: 0,
        })
    }

    /// One update at `t_s` from the estimated state `(q, v)`.
    pub fn plan(&mut self, t_s: f64, q: &ConfigVector, v: &TangentVector) -> PlanOutcome {
        let x = state_from_pinocchio(q, v, self.yaw);
        self.yaw = x[TH + 2];
        let kin = self
            .mpc
            .leg_kinematics(&x.fixed_rows::<12>(QJ).into_owned());
        let r = rotation_zyx(&x.fixed_rows::<3>(TH).into_owned());
        let feet: [Vector3<f64>; N_LEGS] =
            core::array::from_fn(|i| x.fixed_rows::<3>(P) + r * kin.h[i]);
        let reference = ConvergingReference::new(
            &self.guide,
            t_s,
            &x.fixed_rows::<3>(P).into_owned(),
            x[TH + 2],
            self.convergence_rate_per_s,
        );
        let hips = self.hips;
        let ground = self.ground.as_ref();
        let target = |t: f64| -> RobotTarget {
            let mut tg = reference.at(t);
            if let Some(ground) = ground {
                let [roll, pitch] = ground_attitude(ground, &hips, &tg.p, tg.theta[2]);
                tg.theta[0] += roll;
                tg.theta[1] += pitch;
            }
            tg
        };
        let input = FootstepInput {
            t_now_s: t_s,
            horizon_s: self.mpc.settings().horizon_s,
            feet: &feet,
            v: x.fixed_rows::<3>(V).into_owned(),
            v_des: target(t_s + self.guide.desired_velocity_lookahead_s()).v,
            z_des_m: self.base_height_m,
        };
        let contacts = match self.footsteps.plan(&self.gait, &input, |leg, t| {
            let tg = target(t);
            tg.p + rotation_zyx(&tg.theta) * hips[leg]
        }) {
            Ok(c) => c,
            Err(e) => {
                return PlanOutcome {
                    plan: None,
                    info: None,
                    footsteps: Some(e),
                    terrain: None,
                    footstep_fallbacks: self.footsteps.fallbacks(),
                };
            }
        };
        let mut info = self.mpc.update(t_s, &x, &target, &contacts);
        // Further SQP iterations re-linearize at the plan just found, at the same time and
        // state (the shift onto the same grid is the identity). The gap reported stays the warm
        // start's: what the real-time iteration leaves, which the extra iterations close.
        let warm_start_gap = info.defect_inf_norm;
        for _ in 1..self.sqp_iterations {
            if info.status != UpdateStatus::Solved {
                break;
            }
            info = self.mpc.update(t_s, &x, &target, &contacts);
            info.defect_inf_norm = warm_start_gap;
        }
        let plan = match info.status {
            UpdateStatus::Solved => self.mpc.plan().and_then(|plan| {
                self.sequence += 1;
                let mut message = Box::new(PlanMessage::EMPTY);
                plan.to_message(self.sequence, &mut message).ok()?;
                Some(message)
            }),
            _ => None,
        };
        PlanOutcome {
            plan,
            info: Some(info),
            footsteps: None,
            terrain: None,
            footstep_fallbacks: self.footsteps.fallbacks(),
        }
    }

    /// Replaces the safe regions by the same regions seen from a moved frame (a terrain
    /// receiver's map update as the robot's odometry drifts).
    pub fn set_moved_regions(&mut self, regions: SafeRegions) -> Result<(), TerrainError> {
        let ground = uneven(&regions);
        self.footsteps.set_moved_regions(regions)?;
        self.ground = ground;
        Ok(())
    }

    /// The local MPC: its last plan, and its prediction model (which works in the MPC's own
    /// scratch space, hence `mut`).
    pub fn mpc_mut(&mut self) -> &mut LocalMpc {
        &mut self.mpc
    }

    /// What the planner follows.
    pub fn guide(&self) -> &Guide {
        &self.guide
    }

    /// Follows `guide` from the next update on (a new team plan from the global MPC). The
    /// reference still starts at the measured base and converges to the guide, so a new plan
    /// never makes the reference jump.
    pub fn set_guide(&mut self, guide: impl Into<Guide>) {
        self.guide = guide.into();
    }
}

/// Roll and pitch (rad, ZYX) of the ground under a base at `p` (world, m) with yaw `yaw_rad`: the
/// slope, across and along the body, of the safe ground under its nominal feet `hips` (base frame,
/// [`RobotPlanner`]'s). Added to the guide's attitude, so that the base lies parallel to the
/// ground its feet stand on.
///
/// Why: on stairs the front and the hind feet stand a step apart in height. With the base level,
/// a Go1 going down 9 cm steps (0.3 m treads, its feet 0.38 m apart) had its hind legs folded under
/// it while the front legs reached the tread below, and a hind thigh came down on the landing's
/// edge. Pitched with the stairs, both pairs of legs keep their working height. On level ground
/// every foot reads the same height and the attitude is exactly zero.
pub fn ground_attitude(
    regions: &SafeRegions,
    hips: &[Vector3<f64>; N_LEGS],
    p: &Vector3<f64>,
    yaw_rad: f64,
) -> [f64; 2] {
    let (s, c) = yaw_rad.sin_cos();
    let mut heights = [0.0; N_LEGS];
    for (h, hip) in heights.iter_mut().zip(hips) {
        let xy = nalgebra::Vector2::new(p.x + c * hip.x - s * hip.y, p.y + s * hip.x + c * hip.y);
        match ground_height(regions, &xy) {
            Some(z) => *h = z,
            None => return [0.0; 2],
        }
    }
    // Mean height and body coordinate of the legs on each side of an axis.
    let side = |pick: &dyn Fn(usize) -> bool, coordinate: &dyn Fn(usize) -> f64| {
        let legs = (0..N_LEGS).filter(|&i| pick(i));
        let n = legs.clone().count().max(1) as f64;
        let h = legs.clone().map(|i| heights[i]).sum::<f64>() / n;
        let x = legs.map(coordinate).sum::<f64>() / n;
        (h, x)
    };
    let (h_front, x_front) = side(&|i| hips[i].x > 0.0, &|i| hips[i].x);
    let (h_hind, x_hind) = side(&|i| hips[i].x <= 0.0, &|i| hips[i].x);
    let (h_left, y_left) = side(&|i| hips[i].y > 0.0, &|i| hips[i].y);
    let (h_right, y_right) = side(&|i| hips[i].y <= 0.0, &|i| hips[i].y);
    // A positive pitch turns the nose down, a positive roll lifts the left side.
    let pitch = (h_hind - h_front).atan2(x_front - x_hind);
    let roll = (h_left - h_right).atan2(y_left - y_right);
    if pitch.is_finite() && roll.is_finite() {
        [roll, pitch]
    } else {
        [0.0; 2]
    }
}

/// A copy of `regions` when they are not level ([`RobotPlanner`]'s `ground`).
fn uneven(regions: &SafeRegions) -> Option<SafeRegions> {
    let mut planes = regions.regions().iter().map(|r| (r.normal, r.offset));
    let first = planes.next();
    let level = first
        .is_none_or(|(n, offset)| n == Vector3::z() && planes.all(|(m, o)| m == n && o == offset));
    (!level).then(|| regions.clone())
}

/// Height (m) of the safe ground at `p_xy`: the highest region over it, else the nearest region
/// at its point nearest to `p_xy` (a foot over a gap or a margin lands there); `None` without
/// regions.
fn ground_height(regions: &SafeRegions, p_xy: &nalgebra::Vector2<f64>) -> Option<f64> {
    let over = terrain::highest_surface(regions.regions(), p_xy, 0.0).map(|r| r.height_at(p_xy));
    over.or_else(|| {
        regions
            .regions()
            .iter()
            .map(|r| (r.signed_distance(p_xy), r))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, r)| r.height_at(&r.closest_point(p_xy)))
    })
}

/// The reference one update follows: the guide (a route, or the robot's share of the payload
/// plan), approached from the measured base. Its planar
/// position and yaw start at the measured ones and converge to the guide's exponentially,
/// `p(t) = p_guide(t) + e·exp(−k (t − t_now))` with `e` the gap at `t_now` (velocities are the
/// derivatives); height, roll and pitch are the guide's. Footholds (the hips under this
/// reference at mid-stance, the Raibert feedback against its velocity) and the MPC's cost read
/// the same reference, so the feet support the motion the MPC plans.
///
/// Why not the route itself: a robot a few centimetres ahead of its route then had every
/// foothold placed behind its hips. On a Go1 walking at 0.3 m/s the front feet landed 10–15 cm
/// behind their nominal place, the vertical forces pitched the base nose-down and the robot ran
/// ahead ever faster (to 1 m/s) until it fell. Nor the route's motion from the measured base
/// alone: the Raibert term then holds the robot at the route's velocity and a position gap
/// never closes (0.42 m, constant, in the same run). The global MPC's plans start from the estimated
/// payload state in the same way.
#[derive(Clone, Copy, Debug)]
pub struct ConvergingReference<'a> {
    guide: &'a Guide,
    /// The measured yaw at `t_now`, near which the guide's yaw is unwrapped.
    yaw_near: f64,
    t_now_s: f64,
    gap_xy: nalgebra::Vector2<f64>,
    gap_yaw: f64,
    rate: f64,
}

impl<'a> ConvergingReference<'a> {
    /// The reference at `t_now_s` for a base measured at `p` (world, m) with yaw `yaw` (rad),
    /// closing the gap at `rate_per_s` (1/s; a non-finite or negative rate is taken as 0, no
    /// convergence). A non-finite measurement gives the guide itself.
    pub fn new(
        guide: &'a Guide,
        t_now_s: f64,
        p: &Vector3<f64>,
        yaw: f64,
        rate_per_s: f64,
    ) -> Self {
        let yaw_near = if yaw.is_finite() { yaw } else { 0.0 };
        let now = guide.at(t_now_s, yaw_near);
        let gap_yaw = crate::rotation::unwrap_angle(yaw, now.theta[2]) - now.theta[2];
        let finite = p.iter().all(|c| c.is_finite()) && gap_yaw.is_finite();
        Self {
            guide,
            yaw_near,
            t_now_s,
            gap_xy: if finite {
                p.xy() - now.p.xy()
            } else {
                nalgebra::Vector2::zeros()
            },
            gap_yaw: if finite { gap_yaw } else { 0.0 },
            rate: if rate_per_s.is_finite() {
                rate_per_s.max(0.0)
            } else {
                0.0
            },
        }
    }

    /// `exp(−k (t − t_now))` (1 before t_now).
    fn decay(&self, t_s: f64) -> f64 {
        (-self.rate * (t_s - self.t_now_s).max(0.0)).exp()
    }

    /// The reference at `t_s` (≥ t_now; earlier times read the gap at t_now).
    pub fn at(&self, t_s: f64) -> RobotTarget {
        let mut tg = self.guide.at(t_s, self.yaw_near);
        let decay = self.decay(t_s);
        tg.p.x += self.gap_xy.x * decay;
        tg.p.y += self.gap_xy.y * decay;
        tg.theta[2] += self.gap_yaw * decay;
        tg.v.x -= self.rate * self.gap_xy.x * decay;
        tg.v.y -= self.rate * self.gap_xy.y * decay;
        tg.omega[2] -= self.rate * self.gap_yaw * decay;
        tg
    }
}
