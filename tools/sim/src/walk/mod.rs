//! Walking in MuJoCo under the real pipeline below the global MPC: per robot, footholds and the
//! local MPC at 200 Hz ([`local_mpc::planner`]) → plan → MRA-WBC at 800 Hz ([`RobotController`]) →
//! `SafetyLayer` → the simulated motors.
//!
//! Lockstep and honest about time: at every MPC period (4 control ticks) each robot's
//! controller hands the state it estimated at `t` to its planner thread, and the plan computed
//! from it is installed in the controller at `t + 5 ms`, one MPC period later, as if it had been
//! computed in real time; until then the controller tracks the previous plan. The physics and
//! the controllers run on the calling thread, each robot's planner on a thread of its own, so a
//! step of the loop uses two cores, and the result does not depend on thread timing: the
//! controller always waits for exactly the plan that is due (a fixed seed gives identical
//! metrics twice, tested).
//!
//! The controller reads its base state through [`StateSource`]: by default the firmware's state
//! estimator on the HAL sample ([`EstimatedState`], contact trust from the gait schedule), the
//! simulator's ground truth ([`GroundTruth`]) only behind [`WalkConfig::state_source`]. The
//! report compares the estimate with MuJoCo's ground truth at every tick. Commands reach the
//! world through the `SafetyLayer` and the world's HAL ([`SharedRobot`]).
//!
//! No panics: a failed update (footholds or MPC) keeps the previous plan and is counted, as is
//! every WBC tick that was not solved normally ([`WalkReport`]).

pub mod global;
pub mod perception;
pub mod route;

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::mpsc;

use hal::{ErrorKind, Hal, RobotCommand, RobotState};
use local_mpc::LocalMpcSettings;
use mra_wbc::WbcSettings;
use nalgebra::Vector3;
use quad_model::{ConfigVector, N_LEGS, TangentVector};
use state_estimator::EstimatorSettings;
use terrain::{FootholdSettings, GaitParams, GaitSchedule, SafeRegions, SwingSettings};

pub use firmware::{
    ControllerCounters, ControllerError, EstimatedState, RobotController, StateSource, TickError,
};
pub use global::{
    GlobalPlanning, GlobalStats, WALKING_SURFACE_REACH_M, payload_from_robots,
    walking_surface_height,
};
pub use local_mpc::planner::{
    ConvergingReference, PlanOutcome, PlannerError, PlannerSettings, RobotPlanner,
};
pub use perception::{PlanarPose, TerrainReceiver, TerrainView};
pub use route::{Route, RouteError, RouteSegment};

use crate::RobotKind;
use crate::scenario::{Scenario, ScenarioError, SensorSpec, TerrainBox};
use crate::world::World;

/// A world shared by the loop's HAL handles and ground-truth readers (one thread).
pub type SharedWorld = Rc<RefCell<World>>;

/// Robot `robot` of a shared world behind the HAL: what the controller's safety layer wraps.
pub struct SharedRobot {
    world: SharedWorld,
    robot: usize,
}

impl SharedRobot {
    /// The HAL of robot `robot` (an index the world has).
    pub fn new(world: SharedWorld, robot: usize) -> Self {
        Self { world, robot }
    }
}

impl hal::ErrorType for SharedRobot {
    type Error = ErrorKind;
}

impl Hal for SharedRobot {
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), ErrorKind> {
        self.world.borrow_mut().robot(self.robot).read_state(out)
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), ErrorKind> {
        self.world.borrow_mut().set_command(self.robot, command)
    }

    fn max_blocking_ns(&self) -> u64 {
        0
    }
}

/// The simulator's ground truth as the controller's state source (behind
/// [`StateSourceKind::GroundTruth`]: to tell a controller problem from an estimator one).
pub struct GroundTruth {
    world: SharedWorld,
    robot: usize,
}

impl GroundTruth {
    /// Ground truth of robot `robot`.
    pub fn new(world: SharedWorld, robot: usize) -> Self {
        Self { world, robot }
    }
}

impl StateSource for GroundTruth {
    fn estimate(
        &mut self,
        _sample: &RobotState,
        _contact: &[bool; N_LEGS],
        _footholds: &[Vector3<f64>; N_LEGS],
        _dt_s: f64,
    ) -> Option<(ConfigVector, TangentVector)> {
        Some(self.world.borrow().robot_q_v(self.robot))
    }
}

/// Where the WBC's base state comes from in a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StateSourceKind {
    /// The firmware's state estimator on the HAL sample, with these noise settings (the
    /// default: the loop as it runs on the robot).
    Estimator(EstimatorSettings),
    /// MuJoCo's ground truth, exact and without latency.
    GroundTruth,
}

impl Default for StateSourceKind {
    fn default() -> Self {
        StateSourceKind::Estimator(EstimatorSettings::default())
    }
}

/// The state source of a run, either kind behind one type for the controller (the
/// controller's own stage times say how long its estimates took).
enum RunStateSource {
    Estimated(Box<EstimatedState>),
    Truth(GroundTruth),
}

impl StateSource for RunStateSource {
    fn estimate(
        &mut self,
        sample: &RobotState,
        contact: &[bool; N_LEGS],
        footholds: &[Vector3<f64>; N_LEGS],
        dt_s: f64,
    ) -> Option<(ConfigVector, TangentVector)> {
        match self {
            RunStateSource::Estimated(e) => e.estimate(sample, contact, footholds, dt_s),
            RunStateSource::Truth(g) => g.estimate(sample, contact, footholds, dt_s),
        }
    }
}

/// The ground of a walking run, one description for the MuJoCo world, the planner's safe
/// regions and the estimator's terrain height: every walkable top is at [`WALKABLE_TOP_Z_M`].
#[derive(Clone, Debug, PartialEq)]
pub enum WalkTerrain {
    /// Flat ground (MuJoCo's ground plane), one safe region.
    Flat,
    /// A floor up to the first bar, the bars, a floor after the last one; the gaps drop to a
    /// pit floor that is no safe region (a foot there is a foot in a gap). The bars' tops must
    /// be at [`WALKABLE_TOP_Z_M`].
    Bars(terrain::scenarios::SteppingBars),
    /// The walkable surfaces of a world built elsewhere (a course file's): the boxes' tops and
    /// the slopes are the safe footholds, at any height (each foot's terrain height follows
    /// the footholds its swings landed on), and the world holds them and whatever else it was
    /// built with.
    Surfaces {
        /// Walkable boxes (their uncovered top faces).
        boxes: std::sync::Arc<[TerrainBox]>,
        /// Sloped walkable faces.
        slopes: std::sync::Arc<[terrain::ConvexRegion]>,
    },
}

/// Height of every walkable top of a [`WalkTerrain`] (floors and bar tops), m: the state
/// estimator's terrain height under every foot.
pub const WALKABLE_TOP_Z_M: f64 = 0.0;

/// Half size of the floors around a walking run, m.
const FLOOR_HALF_SIZE_M: f64 = 20.0;

impl WalkTerrain {
    /// Test 4d's ground: the five bars of test 4c (0.45 m wide, 0.15 m gaps) from x = 4.6 m,
    /// 3 m wide, so a team starting at the origin walks 4 m on the floor before them.
    pub fn bars_after_4_m() -> Self {
        WalkTerrain::Bars(terrain::scenarios::SteppingBars::paper(4.6, 5, -1.5, 1.5))
    }

    /// The boxes whose tops are safe footholds.
    pub fn walkable(&self) -> Vec<TerrainBox> {
        let h = FLOOR_HALF_SIZE_M;
        match self {
            WalkTerrain::Flat => vec![TerrainBox::from_bounds(
                -h,
                h,
                -h,
                h,
                WALKABLE_TOP_Z_M - 0.5,
                WALKABLE_TOP_Z_M,
            )],
            WalkTerrain::Bars(bars) => {
                let bottom = bars.top_z_m - bars.drop_m;
                let (first, ..) = bars.bar_rect(0);
                let (_, last, ..) = bars.bar_rect(bars.count.saturating_sub(1));
                let only_bars = terrain::scenarios::SteppingBars {
                    with_floor: false,
                    ..*bars
                };
                let mut out = vec![
                    TerrainBox::from_bounds(-h, first - bars.gap_m, -h, h, bottom, bars.top_z_m),
                    TerrainBox::from_bounds(last + bars.gap_m, h, -h, h, bottom, bars.top_z_m),
                ];
                out.extend(only_bars.boxes((0.0, 0.0, 0.0, 0.0)));
                out
            }
            WalkTerrain::Surfaces { boxes, .. } => boxes.to_vec(),
        }
    }

    /// Every walkable surface as a polygon on its plane, not shrunk: the boxes' uncovered top
    /// faces (a higher box hides part of a lower top) and the slopes.
    pub fn surfaces(&self) -> Result<Vec<terrain::ConvexRegion>, terrain::TerrainError> {
        let mut out = SafeRegions::from_boxes(&self.walkable(), 0.0)?
            .regions()
            .to_vec();
        if let WalkTerrain::Surfaces { slopes, .. } = self {
            out.extend(slopes.iter().cloned());
        }
        Ok(out)
    }

    /// The world's terrain: the walkable boxes and, under bars, the pit floor.
    fn world_boxes(&self) -> Vec<TerrainBox> {
        let h = FLOOR_HALF_SIZE_M;
        match self {
            WalkTerrain::Flat => Vec::new(),
            WalkTerrain::Surfaces { boxes, .. } => boxes.to_vec(),
            WalkTerrain::Bars(bars) => {
                let bottom = bars.top_z_m - bars.drop_m;
                let mut out = self.walkable();
                out.push(TerrainBox::from_bounds(-h, h, -h, h, bottom - 0.1, bottom));
                out
            }
        }
    }

    /// Whether `p` (a MuJoCo contact point, world) lies on a walkable top: inside its x-y
    /// rectangle and within `tolerance_m` of its height.
    pub fn on_walkable_top(&self, p: &[f64; 3], tolerance_m: f64) -> bool {
        let on_box = self.walkable().iter().any(|b| {
            let (x0, x1, y0, y1) = b.xy_bounds();
            (x0..=x1).contains(&p[0])
                && (y0..=y1).contains(&p[1])
                && (p[2] - b.top()).abs() <= tolerance_m
        });
        let xy = nalgebra::Vector2::new(p[0], p[1]);
        on_box
            || matches!(self, WalkTerrain::Surfaces { slopes, .. } if slopes
                .iter()
                .any(|s| s.contains(&xy, 0.0) && (p[2] - s.height_at(&xy)).abs() <= tolerance_m))
    }
}

/// What to run: one robot following a route over a [`WalkTerrain`].
#[derive(Clone, Debug)]
pub struct WalkConfig {
    /// The robot.
    pub kind: RobotKind,
    /// The ground.
    pub terrain: WalkTerrain,
    /// Margin (m) by which the safe regions are shrunk from the walkable tops' edges: the
    /// footholds stay this far inside. Default 0.08: the foot-sphere radius (2 cm), the landing
    /// error of a swing (1–3 cm) and the estimator's drift (1.5 % of the distance; with
    /// [`TerrainView::RECEIVER`] only the drift since the terrain was seen). Chosen while the
    /// planners still saw the map in the world frame: with 0.02 an A1 crossing bars put a foot
    /// on a bar's edge, where the nominal foothold over a gap was projected, and it slid off the
    /// side; with 0.05 its feet landed near edges often enough to slip, its estimate drifted
    /// 4.6 % and it fell at the last gap.
    pub region_margin_m: f64,
    /// How the planners see the terrain. Default [`TerrainView::RECEIVER`]: in the robot's
    /// odometry frame, as its own terrain receiver maps it.
    pub terrain_view: TerrainView,
    /// Base height above the ground, standing and walking, m.
    pub base_height_m: f64,
    /// The gait, from t = 0.
    pub gait: GaitParams,
    /// The route's legs, from the start pose.
    pub route: Vec<RouteSegment>,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Local-MPC update period, in control ticks (4: 200 Hz at the 800 Hz control rate).
    pub mpc_period_ticks: u64,
    /// Local MPC settings.
    pub mpc: LocalMpcSettings,
    /// WBC settings.
    pub wbc: WbcSettings,
    /// Foothold planner settings.
    pub footholds: FootholdSettings,
    /// Swing path settings.
    pub swing: SwingSettings,
    /// Rate (1/s) at which the planners' reference closes the gap to the route
    /// ([`ConvergingReference`]).
    pub convergence_rate_per_s: f64,
    /// SQP iterations per local-MPC update ([`PlannerSettings::sqp_iterations`]).
    pub sqp_iterations: usize,
    /// Sensor noise and latency of the simulated robot.
    pub sensors: SensorSpec,
    /// The WBC's base state: the estimator (default) or ground truth.
    pub state_source: StateSourceKind,
    /// The base below this height (m) counts as a fall.
    pub fall_height_m: f64,
    /// Seed of the world's random streams.
    pub seed: u64,
}

impl WalkConfig {
    /// A Go1 trotting (0.5 s period, 0.6 duty) along `route` for `duration_s` on flat ground,
    /// on its state estimator with Unitree-like sensor noise and latency.
    pub fn go1_trot(route: Vec<RouteSegment>, duration_s: f64) -> Self {
        Self::trot(RobotKind::Go1, route, duration_s)
    }

    /// What each robot's planner is built with.
    pub fn planner_settings(&self) -> PlannerSettings {
        PlannerSettings {
            mpc: self.mpc.clone(),
            footholds: self.footholds,
            swing: self.swing,
            base_height_m: self.base_height_m,
            convergence_rate_per_s: self.convergence_rate_per_s,
            sqp_iterations: self.sqp_iterations,
        }
    }

    /// Robot `kind` trotting as [`WalkConfig::go1_trot`] (same gait, base height and planner
    /// settings; the A1's legs are 6 % shorter than the Go1's, 0.2 m thigh and calf).
    pub fn trot(kind: RobotKind, route: Vec<RouteSegment>, duration_s: f64) -> Self {
        // Every kind walks the Go1's trot here (the A1 on its slightly shorter legs; the team's
        // Aliengos take their own, see `TeamWalkConfig::aliengo_pair`).
        let planner = PlannerSettings::unitree_trot_for(RobotKind::Go1);
        WalkConfig {
            kind,
            terrain: WalkTerrain::Flat,
            region_margin_m: 0.08,
            terrain_view: TerrainView::RECEIVER,
            base_height_m: planner.base_height_m,
            gait: GaitParams::trot(0.5, 0.6),
            route,
            duration_s,
            mpc_period_ticks: 4,
            mpc: planner.mpc,
            wbc: WbcSettings {
                // No payload: nothing to adapt to, and the test is of the walking itself.
                adaptation: false,
                ..WbcSettings::default()
            },
            footholds: planner.footholds,
            swing: planner.swing,
            convergence_rate_per_s: planner.convergence_rate_per_s,
            sqp_iterations: planner.sqp_iterations,
            sensors: SensorSpec::unitree_like(),
            state_source: StateSourceKind::default(),
            fall_height_m: 0.15,
            seed: 1,
        }
    }
}

impl WalkConfig {
    /// Robot `kind` walking in a team joined by a rod: its own trot at its own walking height
    /// ([`PlannerSettings::unitree_trot_for`]), adaptation on, and the team's damping of the
    /// horizontal base velocity (weight 1000 instead of 100; why: [`TeamWalkConfig::aliengo_pair`]).
    /// A fall is the base below 0.2 m for the Aliengo, 0.15 m for the smaller robots.
    pub fn team_member(kind: RobotKind, route: Vec<RouteSegment>, duration_s: f64) -> Self {
        let mut walk = WalkConfig::trot(kind, route, duration_s);
        let planner = PlannerSettings::unitree_trot_for(kind);
        walk.base_height_m = planner.base_height_m;
        walk.mpc = planner.mpc;
        walk.mpc.w_base[6] = 1000.0;
        walk.mpc.w_base[7] = 1000.0;
        walk.footholds = planner.footholds;
        if kind == RobotKind::Aliengo {
            walk.fall_height_m = 0.2;
        }
        walk.wbc.adaptation = true;
        walk
    }
}

/// Metrics of one run (robot 0), all from MuJoCo's ground truth.
///
/// The estimator figures compare the state the WBC used at a tick with MuJoCo's state at that
/// instant (latency included: that is the error the controller lives with); with
/// [`StateSourceKind::GroundTruth`] they are zero.
#[derive(Clone, Debug, PartialEq)]
pub struct WalkReport {
    /// Simulated time, s.
    pub duration_s: f64,
    /// The base went below [`WalkConfig::fall_height_m`] or something other than a foot touched
    /// the ground.
    pub fell: bool,
    /// Simulated time of the first tick that counted as a fall, s.
    pub fall_time_s: Option<f64>,
    /// What made it a fall: the geoms that touched (a body part of any robot touching anything
    /// counts), or the base's height.
    pub fall_cause: Option<String>,
    /// Lowest base height, m.
    pub min_base_height_m: f64,
    /// Ticks with a non-foot contact.
    pub non_foot_contact_ticks: u64,
    /// Largest horizontal distance between the base and the route's position, m.
    pub max_position_error_m: f64,
    /// Horizontal distance between the base and the route's position at the end, m.
    pub final_position_error_m: f64,
    /// RMSE of the horizontal base velocity (world) against the route's, per tick, m/s.
    pub velocity_rmse_m_s: f64,
    /// RMSE of the gait-period mean of the horizontal base velocity against the route's mean
    /// over the same period (the trot's sway within a step removed), m/s.
    pub velocity_rmse_period_mean_m_s: f64,
    /// Largest |yaw − route yaw|, rad.
    pub max_yaw_error_rad: f64,
    /// Local-MPC updates run.
    pub mpc_updates: u64,
    /// Updates that gave no plan (footholds or MPC failed): the previous plan was kept.
    pub mpc_failures: u64,
    /// Mean and largest multiple-shooting gap of the MPC's linearization point.
    pub shooting_gap_mean: f64,
    /// See `shooting_gap_mean`.
    pub shooting_gap_max: f64,
    /// Swings that stepped in place for want of a foothold or a clear path
    /// ([`local_mpc::footsteps`]' fallback).
    pub footstep_fallbacks: u64,
    /// Interior-point iterations of the local MPC's QP per update: mean and largest.
    pub qp_iterations_mean: f64,
    /// Largest of them.
    pub qp_iterations_max: u64,
    /// The controller's counters (degraded WBC ticks among them).
    pub controller: ControllerCounters,
    /// Commands the safety layer replaced by damping.
    pub damped_commands: u64,
    /// Commands the safety layer clamped.
    pub shaped_commands: u64,
    /// Faults latched by the safety layer at the end (bit set, 0 = none).
    pub safety_faults: u16,
    /// Touchdowns MuJoCo reported.
    pub touchdowns: usize,
    /// Touchdowns MuJoCo reported whose contact point is not on a walkable top (in a gap, on a
    /// bar's side, on the pit floor).
    pub touchdowns_outside_safe_regions: usize,
    /// The first of those, if any (when, which leg, where).
    pub first_touchdown_outside: Option<crate::world::Touchdown>,
    /// Simulated time of the first update that gave no plan, s.
    pub first_mpc_failure_s: Option<f64>,
    /// RMSE of the estimated base velocity (world, 3-D) against MuJoCo's, over the ticks with
    /// an estimate, m/s.
    pub estimator_velocity_rmse_m_s: f64,
    /// Largest |estimated − true| base height, m.
    pub estimator_height_error_max_m: f64,
    /// Largest horizontal distance between the estimated and the true base position, m.
    pub estimator_drift_max_m: f64,
    /// The distance walked: the true base's horizontal path sampled once per gait period (so
    /// the trot's sway within a step does not count as walking), m.
    pub distance_walked_m: f64,
    /// Hash of the world's state at the end (equal ⇔ bit-identical run).
    pub state_hash: u64,
}

/// Wall time per stage of a walking run, s. The controller stage contains the estimator's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTiming {
    /// The whole run.
    pub wall_s: f64,
    /// MuJoCo steps.
    pub physics_s: f64,
    /// Controller ticks (safety layer, state source, plan sample, MRA-WBC).
    pub controller_s: f64,
    /// Of those, the state source (the estimator, or reading ground truth).
    pub estimator_s: f64,
    /// Planner updates (footholds, swing paths, local MPC) on the planner thread.
    pub planner_s: f64,
    /// The loop waiting for a plan that was due.
    pub waiting_s: f64,
    /// Control ticks run.
    pub ticks: u64,
    /// Planner updates run.
    pub updates: u64,
}

impl StageTiming {
    /// Simulated seconds per wall second.
    pub fn sim_speed(&self, simulated_s: f64) -> f64 {
        simulated_s / self.wall_s.max(f64::MIN_POSITIVE)
    }
}

/// Accumulated stage times of a run.
#[derive(Default)]
struct Timing {
    wall: std::time::Duration,
    physics: std::time::Duration,
    controller: std::time::Duration,
    /// Of the controller ticks, the state source ([`RobotController::stage_ns`]).
    estimator: std::time::Duration,
    planner: std::time::Duration,
    waiting: std::time::Duration,
}

/// How far (m) a touchdown's contact point may be from a walkable top's height and still count
/// as on it (MuJoCo's contact point sits within its penetration, a millimetre or two).
pub const TOUCHDOWN_HEIGHT_TOLERANCE_M: f64 = 0.01;

/// Below this distance walked (m) the drift fraction is reported against it instead: trotting
/// in place would otherwise divide by almost nothing.
pub const MIN_DISTANCE_FOR_DRIFT_M: f64 = 0.1;

impl WalkReport {
    /// [`WalkReport::estimator_drift_max_m`] as a fraction of the distance walked (at least
    /// [`MIN_DISTANCE_FOR_DRIFT_M`]).
    pub fn estimator_drift_fraction(&self) -> f64 {
        self.estimator_drift_max_m / self.distance_walked_m.max(MIN_DISTANCE_FOR_DRIFT_M)
    }

    /// The report as a JSON value.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "duration_s": self.duration_s,
            "fell": self.fell,
            "fall_time_s": self.fall_time_s,
            "fall_cause": self.fall_cause,
            "min_base_height_m": self.min_base_height_m,
            "non_foot_contact_ticks": self.non_foot_contact_ticks,
            "max_position_error_m": self.max_position_error_m,
            "final_position_error_m": self.final_position_error_m,
            "velocity_rmse_m_s": self.velocity_rmse_m_s,
            "velocity_rmse_period_mean_m_s": self.velocity_rmse_period_mean_m_s,
            "max_yaw_error_deg": self.max_yaw_error_rad.to_degrees(),
            "mpc_updates": self.mpc_updates,
            "mpc_failures": self.mpc_failures,
            "shooting_gap_mean": self.shooting_gap_mean,
            "shooting_gap_max": self.shooting_gap_max,
            "footstep_fallbacks": self.footstep_fallbacks,
            "qp_iterations_mean": self.qp_iterations_mean,
            "qp_iterations_max": self.qp_iterations_max,
            "degraded_wbc_ticks": self.controller.degraded_wbc_ticks,
            "ticks_without_plan": self.controller.ticks_without_plan,
            "rejected_plans": self.controller.rejected_plans,
            "missed_samples": self.controller.missed_samples,
            "damped_commands": self.damped_commands,
            "shaped_commands": self.shaped_commands,
            "safety_faults": self.safety_faults,
            "touchdowns": self.touchdowns,
            "touchdowns_outside_safe_regions": self.touchdowns_outside_safe_regions,
            "first_touchdown_outside": self.first_touchdown_outside.as_ref().map(|td| serde_json::json!({
                "time_s": td.time_s, "leg": td.leg, "position_m": td.position,
            })),
            "first_mpc_failure_s": self.first_mpc_failure_s,
            "missed_estimates": self.controller.missed_estimates,
            "estimator_velocity_rmse_m_s": self.estimator_velocity_rmse_m_s,
            "estimator_height_error_max_m": self.estimator_height_error_max_m,
            "estimator_drift_max_m": self.estimator_drift_max_m,
            "distance_walked_m": self.distance_walked_m,
            "estimator_drift_fraction": self.estimator_drift_fraction(),
            "state_hash": format!("{:016x}", self.state_hash),
        })
    }
}

/// Why a run could not start or went on.
#[derive(Debug)]
pub enum WalkError {
    /// The world could not be built.
    Scenario(ScenarioError),
    /// The route was refused.
    Route(RouteError),
    /// The gait was refused.
    Gait(terrain::TerrainError),
    /// The planner could not be built.
    Planner(PlannerError),
    /// The controller could not be built.
    Controller(ControllerError),
    /// The state estimator refused its settings.
    Estimator(state_estimator::EstimatorError),
    /// The planner thread stopped answering.
    PlannerStopped,
    /// A robot model could not carry its payload share.
    Model(quad_model::ModelError),
    /// The global MPC refused its settings, inertia or obstacles.
    GlobalMpc(global_mpc::GlobalMpcError),
    /// A course run was asked for something it cannot run; the string says what.
    Course(&'static str),
}

impl core::fmt::Display for WalkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WalkError::Scenario(e) => write!(f, "scenario: {e}"),
            WalkError::Route(e) => write!(f, "route: {e}"),
            WalkError::Gait(e) => write!(f, "gait: {e}"),
            WalkError::Planner(e) => write!(f, "planner: {e}"),
            WalkError::Controller(e) => write!(f, "controller: {e}"),
            WalkError::Estimator(e) => write!(f, "estimator: {e}"),
            WalkError::PlannerStopped => write!(f, "the planner thread stopped"),
            WalkError::Model(e) => write!(f, "robot model: {e}"),
            WalkError::GlobalMpc(e) => write!(f, "global MPC: {e}"),
            WalkError::Course(e) => write!(f, "course: {e}"),
        }
    }
}

impl std::error::Error for WalkError {}

/// The safety layer's limits of each robot kind, the firmware's.
pub use firmware::config::safety_config;

/// What the planner thread plans from: the state estimated at `t_s`, and the terrain receiver's
/// new map when one arrived since the last request.
struct PlanRequest {
    t_s: f64,
    q: ConfigVector,
    v: TangentVector,
    regions: Option<SafeRegions>,
    /// A new team plan to follow, when the global MPC published one since the last request.
    guide: Option<local_mpc::guide::TeamShare>,
}

/// Runs `config` (see the module docs).
pub fn run_walk(config: &WalkConfig) -> Result<WalkReport, WalkError> {
    run_walk_timed(config).map(|(report, _)| report)
}

/// [`run_walk`], also reporting where the wall time went (kept out of the report, which is
/// bit-identical for a fixed seed while wall times are not).
pub fn run_walk_timed(config: &WalkConfig) -> Result<(WalkReport, StageTiming), WalkError> {
    let mut scn = Scenario::single(config.kind, config.base_height_m);
    apply_ground_and_sensors(&mut scn, config);
    let (mut reports, timing, _) = run_loop(config, scn, vec![config.kind.model()], None)?;
    Ok((reports.remove(0), timing))
}

/// What to run as a team (test 4d): two robots of `walk.kind` joined by a rod carrying a
/// payload heavier than the controllers are told, under a random force on the payload; every
/// per-robot setting comes from `walk`, and both follow its route's legs side by side.
#[derive(Clone, Debug)]
pub struct TeamWalkConfig {
    /// Per-robot settings (kind, gait, route legs, planner, WBC with adaptation on or off,
    /// terrain, sensors, seed).
    pub walk: WalkConfig,
    /// The rod between the robots' anchors.
    pub rod: crate::scenario::RodSpec,
    /// The payload's true mass, kg.
    pub payload_true_kg: f64,
    /// The payload mass the controllers are told, kg (each robot's planner and WBC carry half
    /// of it, of the rod and of the gimbals at its anchor).
    pub payload_assumed_kg: f64,
    /// The random force on the payload.
    pub force: crate::scenario::ForceSpec,
}

impl TeamWalkConfig {
    /// Two Aliengos on the paper's 1 m rod with its 10 kg payload believed to be 7 kg, ±15 N on
    /// every axis redrawn every 0.5 s, trotting along `route` for `duration_s` on their
    /// estimators, adaptation on. The Aliengo walks at its own standing height (0.35 m) with the
    /// foothold planner's default reach, which is the Aliengo's.
    ///
    /// The local MPC weighs the base's horizontal velocity error 1000 (the single robot's
    /// tuning has 100): with 100 the team swayed sideways as one, ±0.15 m at a period of about
    /// 5 s under the random force (±1 cm without it), a lightly damped mode of the two
    /// planners pulling on one payload; on the bars the sway grew to ±0.35 m and the team fell
    /// after the last bar. With 300 it swayed ±0.07 m, with 1000 ±0.03 m. A faster convergence
    /// to the route instead (6/s or 10/s instead of 3/s) made it fall within 6 s.
    pub fn aliengo_pair(route: Vec<RouteSegment>, duration_s: f64) -> Self {
        TeamWalkConfig {
            walk: WalkConfig::team_member(RobotKind::Aliengo, route, duration_s),
            rod: crate::scenario::RodSpec::PAPER,
            payload_true_kg: 10.0,
            payload_assumed_kg: 7.0,
            force: crate::scenario::ForceSpec::symmetric(
                crate::scenario::ForceSpec::PAPER_RANGE_N,
                0.5,
            ),
        }
    }
}

/// Metrics of a team run: each robot's report and the team's own.
#[derive(Clone, Debug, PartialEq)]
pub struct TeamWalkReport {
    /// Robot 0 (on the +y side) and robot 1.
    pub robots: Vec<WalkReport>,
    /// Largest |rod length − its length| seen, m (the rod's joints are ball joints in MuJoCo;
    /// this is how far they let the anchors drift apart or together).
    pub rod_length_error_max_m: f64,
    /// RMS of the payload's height minus its height at the start, m.
    pub payload_height_rms_error_m: f64,
    /// Largest |payload height − its height at the start|, m.
    pub payload_height_max_error_m: f64,
}

impl TeamWalkReport {
    /// The report as a JSON value.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "robots": self.robots.iter().map(WalkReport::to_json).collect::<Vec<_>>(),
            "rod_length_error_max_m": self.rod_length_error_max_m,
            "payload_height_rms_error_m": self.payload_height_rms_error_m,
            "payload_height_max_error_m": self.payload_height_max_error_m,
        })
    }
}

/// Runs the team `config` (see [`TeamWalkConfig`]).
pub fn run_team_walk(config: &TeamWalkConfig) -> Result<TeamWalkReport, WalkError> {
    run_team_walk_timed(config).map(|(report, _)| report)
}

/// [`run_team_walk`], also reporting where the wall time went (both robots' stages summed).
pub fn run_team_walk_timed(
    config: &TeamWalkConfig,
) -> Result<(TeamWalkReport, StageTiming), WalkError> {
    let walk = &config.walk;
    let team = crate::scenario::TeamSpec {
        rod: config.rod,
        payload: crate::scenario::PayloadSpec {
            mass_kg: config.payload_true_kg,
            ..crate::scenario::PayloadSpec::PAPER
        },
        force: config.force,
    };
    let mut scn = Scenario::team([walk.kind; 2], walk.base_height_m, team);
    apply_ground_and_sensors(&mut scn, walk);
    let models = team_models(&scn, config.payload_assumed_kg)?;
    let (robots, timing, team) = run_loop(walk, scn, models, None)?;
    Ok((team.report(robots), timing))
}

/// Each robot's model as its controllers believe it: the robot, carrying half of the assumed
/// payload, of the rod and of the gimbals at its rod anchor.
fn team_models(
    scn: &Scenario,
    payload_assumed_kg: f64,
) -> Result<Vec<quad_model::Model>, WalkError> {
    let team = scn.team.ok_or(WalkError::Course("the world has no team"))?;
    let share = (payload_assumed_kg + team.rod.mass_kg + 4.0 * crate::mjcf::GIMBAL_MASS_KG) / 2.0;
    scn.robots
        .iter()
        .map(|robot| {
            let mut model = robot.kind.model();
            model
                .try_add_base_point_mass(share, Vector3::from(robot.rod_anchor_in_base))
                .map_err(WalkError::Model)?;
            Ok(model)
        })
        .collect()
}

/// A team's run through a course: the world (built from a course file), each robot's walking
/// settings, and the global MPC on top that leads the team to its goal.
#[derive(Clone, Debug)]
pub struct TeamCourseConfig {
    /// Per-robot settings: planner, WBC (adaptation on or off), gait, sensors, seed, the
    /// walkable surfaces (`terrain`, [`WalkTerrain::Surfaces`]) and the time limit
    /// (`duration_s`). Its route is not used: the robots follow the global MPC's plan (before
    /// the first one arrives, 10 ms after the start, they stand).
    pub walk: WalkConfig,
    /// The world, with its team, obstacles, sensors and seed.
    pub scenario: Scenario,
    /// The payload mass the controllers are told, kg.
    pub payload_assumed_kg: f64,
    /// The global MPC and the goal.
    pub global: GlobalPlanning,
}

/// How a course run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CourseOutcome {
    /// The rod midpoint came within the goal tolerance and the team stood there.
    Reached,
    /// A robot fell (base below its fall height, or a body part touched anything).
    Fell,
    /// The time limit passed first.
    TimeLimit,
    /// The global MPC found no route to the goal for [`global::GIVE_UP_S`]; the team stopped.
    Unreachable,
    /// The team made no progress along its route for [`global::GIVE_UP_S`]; it stopped.
    Stalled,
}

impl CourseOutcome {
    /// Lowercase name, as in the JSON report.
    pub fn name(self) -> &'static str {
        match self {
            CourseOutcome::Reached => "reached",
            CourseOutcome::Fell => "fell",
            CourseOutcome::TimeLimit => "time_limit",
            CourseOutcome::Unreachable => "unreachable",
            CourseOutcome::Stalled => "stalled",
        }
    }
}

/// Smallest signed distances to any obstacle over a run, measured on MuJoCo's geometry, m
/// (`None`: nothing came within [`CLEARANCE_SEARCH_M`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Clearances {
    /// The payload box.
    pub payload_m: Option<f64>,
    /// The rod capsule.
    pub rod_m: Option<f64>,
    /// Each robot's geoms (trunk, legs, feet).
    pub robots_m: [Option<f64>; 2],
}

impl Clearances {
    /// Keeps the smaller of each figure of `self` and `other`.
    pub fn lower(&mut self, other: &Clearances) {
        let lower = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        self.payload_m = lower(self.payload_m, other.payload_m);
        self.rod_m = lower(self.rod_m, other.rod_m);
        self.robots_m = [
            lower(self.robots_m[0], other.robots_m[0]),
            lower(self.robots_m[1], other.robots_m[1]),
        ];
    }

    /// The smallest of them all.
    pub fn min_m(&self) -> Option<f64> {
        [
            self.payload_m,
            self.rod_m,
            self.robots_m[0],
            self.robots_m[1],
        ]
        .into_iter()
        .flatten()
        .reduce(f64::min)
    }
}

/// Obstacles farther than this from every moving geom are not measured, m.
pub const CLEARANCE_SEARCH_M: f64 = 1.0;

/// Metrics of a course run.
#[derive(Clone, Debug, PartialEq)]
pub struct TeamCourseReport {
    /// How it ended.
    pub outcome: CourseOutcome,
    /// When the goal was first reached, s.
    pub time_to_goal_s: Option<f64>,
    /// The rod midpoint's distance to the goal at the end, m.
    pub final_goal_distance_m: f64,
    /// |team heading (from MuJoCo's rod ends) − the goal's heading| at the end, rad.
    pub final_goal_yaw_error_rad: f64,
    /// Clearances to the obstacles, sampled at the global MPC's rate.
    pub clearance: Clearances,
    /// The same for each obstacle, in the world's order (a course file's).
    pub clearance_by_obstacle: Vec<Clearances>,
    /// RMS and largest distance of the rod midpoint (MuJoCo) from the global plan followed, m.
    pub payload_position_rms_error_m: f64,
    /// Largest of them.
    pub payload_position_max_error_m: f64,
    /// RMS and largest height error of the rod midpoint against that plan, m.
    pub payload_plan_height_rms_error_m: f64,
    /// Largest of them.
    pub payload_plan_height_max_error_m: f64,
    /// Each robot's final adaptation estimates `[α̂ (6), β̂ (6)]`.
    pub adaptation: [[f64; 12]; 2],
    /// The global MPC's figures.
    pub global: GlobalStats,
    /// The team's report: each robot's (its route figures against its share of the plan) and
    /// the rod and payload height figures.
    pub team: TeamWalkReport,
}

impl TeamCourseReport {
    /// Whether the goal was reached safely: reached, nobody fell, no touchdown outside a safe
    /// region, no obstacle touched.
    pub fn reached_safely(&self) -> bool {
        self.outcome == CourseOutcome::Reached
            && self
                .team
                .robots
                .iter()
                .all(|r| !r.fell && r.touchdowns_outside_safe_regions == 0)
            && self.clearance.min_m().is_none_or(|d| d >= 0.0)
    }

    /// The report as a JSON value (timings of the global MPC included, so it is not part of the
    /// identity of two runs; compare the reports themselves for that).
    pub fn to_json(&self) -> serde_json::Value {
        let g = &self.global;
        serde_json::json!({
            "outcome": self.outcome.name(),
            "reached_safely": self.reached_safely(),
            "time_to_goal_s": self.time_to_goal_s,
            "final_goal_distance_m": self.final_goal_distance_m,
            "final_goal_yaw_error_deg": self.final_goal_yaw_error_rad.to_degrees(),
            "min_clearance_m": {
                "payload": self.clearance.payload_m,
                "rod": self.clearance.rod_m,
                "robot_0": self.clearance.robots_m[0],
                "robot_1": self.clearance.robots_m[1],
                "all": self.clearance.min_m(),
            },
            "min_clearance_by_obstacle_m": self.clearance_by_obstacle.iter().map(|c| serde_json::json!({
                "payload": c.payload_m,
                "rod": c.rod_m,
                "robot_0": c.robots_m[0],
                "robot_1": c.robots_m[1],
            })).collect::<Vec<_>>(),
            "local_mpc": {
                "updates": self.team.robots.iter().map(|r| r.mpc_updates).sum::<u64>(),
                "failures": self.team.robots.iter().map(|r| r.mpc_failures).sum::<u64>(),
                "qp_iterations_mean": self.team.robots.iter().map(|r| r.qp_iterations_mean).sum::<f64>() / self.team.robots.len().max(1) as f64,
                "qp_iterations_max": self.team.robots.iter().map(|r| r.qp_iterations_max).max(),
                "footstep_fallbacks": self.team.robots.iter().map(|r| r.footstep_fallbacks).sum::<u64>(),
            },
            "touchdowns_outside_safe_regions": self.team.robots.iter().map(|r| r.touchdowns_outside_safe_regions).sum::<usize>(),
            "falls": self.team.robots.iter().filter(|r| r.fell).count(),
            "payload_position_rms_error_m": self.payload_position_rms_error_m,
            "payload_position_max_error_m": self.payload_position_max_error_m,
            "payload_height_rms_error_m": self.payload_plan_height_rms_error_m,
            "payload_height_max_error_m": self.payload_plan_height_max_error_m,
            "adaptation": self.adaptation.iter().map(|a| serde_json::json!({
                "alpha_hat": &a[..6], "beta_hat": &a[6..],
            })).collect::<Vec<_>>(),
            "global_mpc": {
                "updates": g.updates,
                "failures": g.failures,
                "rejected": {
                    "qp_failed": g.rejected_qp,
                    "start_in_barrier": g.rejected_start,
                    "dynamics_defect": g.rejected_dynamics,
                    "input_bounds": g.rejected_inputs,
                },
                "constraint_violations": g.constraint_violations,
                "routed_updates": g.routed_updates,
                "unreachable_updates": g.unreachable_updates,
                "stalled_updates": g.stalled_updates,
                "qp_iterations_mean": g.qp_iterations as f64 / g.updates.max(1) as f64,
                "qp_iterations_max": g.qp_iterations_max,
                "update_mean_us": g.update_mean_us(),
                "update_max_us": g.update_max_us,
            },
            "team": self.team.to_json(),
        })
    }
}

/// Where a course run is, for a progress display.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CourseProgress {
    /// Simulated time, s.
    pub t_s: f64,
    /// The time limit, s.
    pub limit_s: f64,
    /// The rod midpoint's distance to the goal, m.
    pub goal_distance_m: f64,
    /// Simulated seconds per wall second so far.
    pub sim_speed: f64,
}

/// Runs the team through a course (see [`TeamCourseConfig`]); `progress` is called about every
/// simulated half second.
pub fn run_team_course(
    config: &TeamCourseConfig,
    progress: Option<&mut dyn FnMut(&CourseProgress)>,
) -> Result<(TeamCourseReport, StageTiming), WalkError> {
    config.global.validate().map_err(WalkError::Course)?;
    if !matches!(config.walk.terrain, WalkTerrain::Surfaces { .. }) {
        return Err(WalkError::Course(
            "a course's terrain is its walkable surfaces",
        ));
    }
    let models = team_models(&config.scenario, config.payload_assumed_kg)?;
    let course = CourseRun {
        planning: config.global.clone(),
        progress,
    };
    let (robots, timing, team) =
        run_loop(&config.walk, config.scenario.clone(), models, Some(course))?;
    let metrics = team
        .course
        .clone()
        .ok_or(WalkError::Course("no course metrics"))?;
    let report = team.report(robots);
    let fell = report.robots.iter().any(|r| r.fell);
    let n = metrics.samples.max(1) as f64;
    Ok((
        TeamCourseReport {
            outcome: if fell {
                CourseOutcome::Fell
            } else if metrics.settled {
                CourseOutcome::Reached
            } else if metrics.stats.unreachable && metrics.stats.stuck_s >= global::GIVE_UP_S {
                CourseOutcome::Unreachable
            } else if metrics.stats.stuck_s >= global::GIVE_UP_S {
                CourseOutcome::Stalled
            } else {
                CourseOutcome::TimeLimit
            },
            time_to_goal_s: metrics.reached_s,
            final_goal_distance_m: metrics.goal_distance_m,
            final_goal_yaw_error_rad: metrics.goal_yaw_error_rad,
            clearance: metrics.clearance,
            clearance_by_obstacle: metrics.clearance_by_obstacle,
            payload_position_rms_error_m: (metrics.position_sq / n).sqrt(),
            payload_position_max_error_m: metrics.position_max,
            payload_plan_height_rms_error_m: (metrics.height_sq / n).sqrt(),
            payload_plan_height_max_error_m: metrics.height_max,
            adaptation: metrics.adaptation,
            global: metrics.stats,
            team: report,
        },
        timing,
    ))
}

/// The world's ground, sensors and seed from `config`.
fn apply_ground_and_sensors(scn: &mut Scenario, config: &WalkConfig) {
    scn.sensors = config.sensors;
    scn.seed = config.seed;
    scn.ground_plane = config.terrain == WalkTerrain::Flat;
    scn.terrain = config.terrain.world_boxes();
}

/// What a team run measures beyond each robot's report.
#[derive(Clone, Debug, Default, PartialEq)]
struct TeamMetrics {
    rod_length_error_max_m: f64,
    payload_height_sq_sum: f64,
    payload_height_error_max_m: f64,
    payload_samples: u64,
    /// A course run's own figures.
    course: Option<CourseMetrics>,
}

impl TeamMetrics {
    fn report(&self, robots: Vec<WalkReport>) -> TeamWalkReport {
        let n = self.payload_samples.max(1) as f64;
        TeamWalkReport {
            robots,
            rod_length_error_max_m: self.rod_length_error_max_m,
            payload_height_rms_error_m: (self.payload_height_sq_sum / n).sqrt(),
            payload_height_max_error_m: self.payload_height_error_max_m,
        }
    }
}

/// A course run's part of the loop: the global MPC and where the run reports progress.
struct CourseRun<'p> {
    planning: GlobalPlanning,
    progress: Option<&'p mut dyn FnMut(&CourseProgress)>,
}

/// What a course run measures as it goes.
#[derive(Clone, Debug, Default, PartialEq)]
struct CourseMetrics {
    reached_s: Option<f64>,
    settled: bool,
    goal_distance_m: f64,
    goal_yaw_error_rad: f64,
    clearance: Clearances,
    clearance_by_obstacle: Vec<Clearances>,
    position_sq: f64,
    position_max: f64,
    height_sq: f64,
    height_max: f64,
    samples: u64,
    adaptation: [[f64; 12]; 2],
    stats: GlobalStats,
}

/// One robot's part of the loop.
struct Rig {
    controller: RobotController<SharedRobot, RunStateSource>,
    /// What the robot's planner follows: its route, or its share of the last team plan (the
    /// reference its tracking is measured against).
    guide: local_mpc::guide::Guide,
    receiver: TerrainReceiver,
    metrics: Metrics,
    outcomes: mpsc::Receiver<(PlanOutcome, std::time::Duration)>,
    pending: bool,
    /// The team plan to send with the next request.
    next_guide: Option<local_mpc::guide::TeamShare>,
}

/// The walking loop over every robot of `scn` (see the module docs), each robot's WBC, planner
/// and estimator built on `models[i]` (what that robot believes it is: the robot plus any
/// payload share it is told of). Each robot follows `config.route`'s legs from its own start.
fn run_loop(
    config: &WalkConfig,
    scn: Scenario,
    models: Vec<quad_model::Model>,
    course: Option<CourseRun<'_>>,
) -> Result<(Vec<WalkReport>, StageTiming, TeamMetrics), WalkError> {
    let surfaces = config.terrain.surfaces().map_err(WalkError::Gait)?;
    let dt = scn.control_dt_s();
    let world: SharedWorld = Rc::new(RefCell::new(World::new(scn).map_err(WalkError::Scenario)?));
    let n_robots = world.borrow().num_robots();
    let gait = GaitSchedule::new(0.0, config.gait).map_err(WalkError::Gait)?;
    let settings = config.planner_settings();
    let ticks = (config.duration_s / dt).round() as u64;
    let period = config.mpc_period_ticks.max(1);
    let gait_period_ticks = ((config.gait.period_s / dt).round() as usize).max(1);
    let payload_z0 = world.borrow().payload_pose().map(|(p, _)| p[2]);
    let mut timing = Timing::default();
    let mut team = TeamMetrics::default();
    let mut planners = Vec::new();
    let mut rigs = Vec::new();
    // The request senders, robot by robot: owned by the scope's closure below, so however it
    // returns (an error included) they are dropped, each planner thread's `recv` ends and the
    // scope can join it.
    let mut requests: Vec<mpsc::Sender<PlanRequest>> = Vec::new();
    for (i, model) in models.iter().enumerate().take(n_robots) {
        let (q0, _) = world.borrow().robot_q_v(i);
        let start = Vector3::new(q0[0], q0[1], q0[2]);
        let route = Route::new(start, 0.0, &config.route).map_err(WalkError::Route)?;
        let state_source = match config.state_source {
            StateSourceKind::Estimator(settings) => RunStateSource::Estimated(Box::new(
                EstimatedState::new(
                    model,
                    settings,
                    gait.clone(),
                    global::surface_height_under(&surfaces, start.x, start.y).unwrap_or(0.0),
                    start,
                )
                .map_err(WalkError::Estimator)?,
            )),
            StateSourceKind::GroundTruth => {
                RunStateSource::Truth(GroundTruth::new(world.clone(), i))
            }
        };
        let receiver =
            TerrainReceiver::new(&config.terrain, config.region_margin_m, config.terrain_view)
                .map_err(WalkError::Gait)?;
        let regions = receiver.initial().map_err(WalkError::Gait)?;
        planners.push(
            RobotPlanner::new(model, settings.clone(), regions, gait.clone(), route)
                .map_err(WalkError::Planner)?,
        );
        let controller = RobotController::new(
            model,
            config.wbc.clone(),
            SharedRobot::new(world.clone(), i),
            safety_config(world.borrow().kind(i)),
            state_source,
            dt,
        )
        .map_err(WalkError::Controller)?;
        let (request_tx, request_rx) = mpsc::channel::<PlanRequest>();
        requests.push(request_tx);
        let (outcome_tx, outcomes) = mpsc::channel::<(PlanOutcome, std::time::Duration)>();
        rigs.push((
            Rig {
                controller,
                guide: route.into(),
                receiver,
                metrics: Metrics::new(gait_period_ticks, i),
                outcomes,
                pending: false,
                next_guide: None,
            },
            request_rx,
            outcome_tx,
        ));
    }
    let run_start = std::time::Instant::now();
    let mut robots: Vec<Rig> = Vec::new();
    let (planning, mut progress) = match course {
        Some(c) => (Some(c.planning), c.progress),
        None => (None, None),
    };
    if planning.is_some() && n_robots != global_mpc::N_ROBOTS {
        return Err(WalkError::Course("a course is run by a team of two"));
    }
    let mut course_metrics = planning.as_ref().map(|_| CourseMetrics::default());
    // Ticks run: all of them, unless a course run ended early.
    let mut ticks_run = 0;
    let walkable: std::sync::Arc<[terrain::ConvexRegion]> = surfaces.clone().into();
    std::thread::scope(|scope| -> Result<(), WalkError> {
        let requests = requests;
        let mut layer = match planning {
            Some(p) => Some(
                global::GlobalLayer::spawn(scope, p, walkable.clone(), dt)
                    .map_err(WalkError::GlobalMpc)?,
            ),
            None => None,
        };
        let mut settled_ticks = 0u64;
        for ((rig, request_rx, outcome_tx), mut planner) in rigs.drain(..).zip(planners.drain(..)) {
            // Each robot's planner on a thread of its own.
            scope.spawn(move || {
                while let Ok(request) = request_rx.recv() {
                    let start = std::time::Instant::now();
                    if let Some(share) = request.guide {
                        planner.set_guide(share);
                    }
                    let outcome = match request.regions {
                        Some(regions) => planner
                            .set_moved_regions(regions)
                            .map_or_else(PlanOutcome::terrain_refused, |()| {
                                planner.plan(request.t_s, &request.q, &request.v)
                            }),
                        None => planner.plan(request.t_s, &request.q, &request.v),
                    };
                    if outcome_tx.send((outcome, start.elapsed())).is_err() {
                        break;
                    }
                }
            });
            robots.push(rig);
        }
        for k in 0..ticks {
            ticks_run = k + 1;
            if let Some(layer) = layer.as_mut()
                && layer.due(k)
            {
                // The global plan from the state one global period ago is due now.
                let waited = std::time::Instant::now();
                let plan = layer.collect().map_err(|()| WalkError::PlannerStopped)?;
                timing.waiting += waited.elapsed();
                if let Some(plan) = plan {
                    let geometry = layer.planning().geometry;
                    for (i, rig) in robots.iter_mut().enumerate() {
                        // Refused only if not finite, which a published plan is not.
                        if let Ok(share) =
                            local_mpc::guide::TeamShare::new(plan.clone(), geometry, i)
                        {
                            rig.guide = share.clone().into();
                            rig.next_guide = Some(share);
                        }
                    }
                }
            }
            for (i, rig) in robots.iter_mut().enumerate() {
                if k % period == 0 && rig.pending {
                    // The plan from the state one MPC period ago is due now.
                    let waited = std::time::Instant::now();
                    let (outcome, planning) =
                        rig.outcomes.recv().map_err(|_| WalkError::PlannerStopped)?;
                    timing.waiting += waited.elapsed();
                    timing.planner += planning;
                    rig.pending = false;
                    rig.metrics.record_update(&outcome, world.borrow().time_s());
                    if let Some(plan) = outcome.plan {
                        // A refused plan is counted by the controller, which keeps the previous.
                        let _ = rig.controller.install_plan(plan);
                    }
                }
                // A tick without a sample or estimate sends nothing; the safety layer's
                // watchdog handles a run of them, and the counters report them.
                let ticked = std::time::Instant::now();
                let fresh = rig.controller.tick().is_ok();
                timing.controller += ticked.elapsed();
                timing.estimator +=
                    std::time::Duration::from_nanos(rig.controller.stage_ns().estimate_ns);
                // The estimate is of this instant (the WBC used it as such): compare before
                // the step.
                if fresh && let Some((_, q, v)) = rig.controller.last_estimate() {
                    rig.metrics
                        .record_estimate(&world.borrow().robot_q_v(i), q, v);
                }
                if k % period == 0
                    && let Some((t, q, v)) = rig.controller.last_estimate()
                {
                    let (qt, _) = world.borrow().robot_q_v(i);
                    let regions = rig
                        .receiver
                        .observe(*t, planar_pose(q), planar_pose(&qt))
                        .transpose()
                        .map_err(WalkError::Gait)?;
                    let request = PlanRequest {
                        t_s: *t,
                        q: *q,
                        v: *v,
                        regions,
                        guide: rig.next_guide.take(),
                    };
                    requests[i]
                        .send(request)
                        .map_err(|_| WalkError::PlannerStopped)?;
                    rig.pending = true;
                }
            }
            if let Some(layer) = layer.as_mut()
                && layer.due(k)
            {
                let estimates: Vec<_> = robots
                    .iter()
                    .filter_map(|rig| rig.controller.last_estimate())
                    .map(|(t, q, v)| {
                        (
                            *t,
                            Vector3::new(q[0], q[1], q[2]),
                            base_velocity_world(q, v),
                        )
                    })
                    .collect();
                // No request without both estimates (the next due tick then collects nothing
                // and the planners keep the plan they have).
                if let [(t, p0, v0), (_, p1, v1)] = estimates[..] {
                    layer
                        .request(t, [(p0, v0), (p1, v1)])
                        .map_err(|()| WalkError::PlannerStopped)?;
                }
            }
            let stepped = std::time::Instant::now();
            world.borrow_mut().step();
            timing.physics += stepped.elapsed();
            let t = world.borrow().time_s();
            {
                let w = world.borrow();
                for rig in robots.iter_mut() {
                    let target = rig.guide.at(t, rig.guide.start_yaw());
                    rig.metrics.record_tick(&w, &target, config.fall_height_m);
                }
            }
            let mut finished = false;
            if let (Some(layer), Some(m)) = (layer.as_ref(), course_metrics.as_mut()) {
                finished = record_course_tick(
                    &mut world.borrow_mut(),
                    k,
                    layer,
                    m,
                    &mut settled_ticks,
                    dt,
                );
                if robots.iter().any(|rig| rig.metrics.fall_time_s.is_some()) {
                    finished = true;
                }
                if let Some(report) = progress.as_mut()
                    && (k % (0.5 / dt).round().max(1.0) as u64 == 0 || finished)
                {
                    report(&CourseProgress {
                        t_s: t,
                        limit_s: config.duration_s,
                        goal_distance_m: m.goal_distance_m,
                        sim_speed: t / run_start.elapsed().as_secs_f64().max(1e-9),
                    });
                }
            }
            let w = world.borrow();
            if let Some(e) = w.rod_length_error_m() {
                team.rod_length_error_max_m = team.rod_length_error_max_m.max(e);
            }
            if let (Some(z0), Some((p, _))) = (payload_z0, w.payload_pose()) {
                let e = p[2] - z0;
                team.payload_height_sq_sum += e * e;
                team.payload_height_error_max_m = team.payload_height_error_max_m.max(e.abs());
                team.payload_samples += 1;
            }
            drop(w);
            if finished {
                break;
            }
        }
        for rig in robots.iter_mut() {
            if rig.pending {
                let _ = rig.outcomes.recv();
            }
        }
        if let (Some(layer), Some(m)) = (layer.as_mut(), course_metrics.as_mut()) {
            layer.drain();
            m.stats = layer.stats().clone();
            for (i, rig) in robots.iter().enumerate() {
                let a = rig.controller.wbc().adaptation_state();
                m.adaptation[i] = core::array::from_fn(|j| {
                    if j < 6 {
                        a.alpha_hat[j]
                    } else {
                        a.beta_hat[j - 6]
                    }
                });
            }
        }
        timing.wall = run_start.elapsed();
        Ok(())
    })?;

    let w = world.borrow();
    let mut reports = Vec::new();
    let mut updates = 0;
    for (i, rig) in robots.iter().enumerate() {
        let metrics = &rig.metrics;
        let controller = &rig.controller;
        let safety = controller.safety();
        let outside = |td: &&crate::world::Touchdown| {
            td.robot == i
                && !config
                    .terrain
                    .on_walkable_top(&td.position, TOUCHDOWN_HEIGHT_TOLERANCE_M)
        };
        updates += metrics.updates;
        reports.push(WalkReport {
            duration_s: w.time_s(),
            fell: metrics.fall_time_s.is_some(),
            fall_time_s: metrics.fall_time_s,
            fall_cause: metrics.fall_cause.clone(),
            min_base_height_m: metrics.min_height,
            non_foot_contact_ticks: metrics.non_foot_ticks,
            max_position_error_m: metrics.max_pos_err,
            final_position_error_m: metrics.last_pos_err,
            velocity_rmse_m_s: (metrics.v_sq / metrics.n.max(1) as f64).sqrt(),
            velocity_rmse_period_mean_m_s: (metrics.v_mean_sq / metrics.n_mean.max(1) as f64)
                .sqrt(),
            max_yaw_error_rad: metrics.max_yaw_err,
            mpc_updates: metrics.updates,
            mpc_failures: metrics.failures,
            shooting_gap_mean: metrics.gap_sum / metrics.gap_n.max(1) as f64,
            shooting_gap_max: metrics.gap_max,
            footstep_fallbacks: metrics.footstep_fallbacks,
            qp_iterations_mean: metrics.qp_iterations as f64 / metrics.updates.max(1) as f64,
            qp_iterations_max: metrics.qp_iterations_max,
            controller: *controller.counters(),
            damped_commands: safety.counters().damped_commands,
            shaped_commands: safety.counters().shaped_commands,
            safety_faults: safety.faults().0,
            touchdowns: w.touchdowns().iter().filter(|td| td.robot == i).count(),
            touchdowns_outside_safe_regions: w.touchdowns().iter().filter(outside).count(),
            first_touchdown_outside: w.touchdowns().iter().find(outside).copied(),
            first_mpc_failure_s: metrics.first_failure_s,
            estimator_velocity_rmse_m_s: (metrics.est_v_sq / metrics.est_n.max(1) as f64).sqrt(),
            estimator_height_error_max_m: metrics.est_h_max,
            estimator_drift_max_m: metrics.est_drift_max,
            distance_walked_m: metrics.distance,
            state_hash: w.state_hash(),
        });
    }
    let timing = StageTiming {
        wall_s: timing.wall.as_secs_f64(),
        physics_s: timing.physics.as_secs_f64(),
        controller_s: timing.controller.as_secs_f64(),
        estimator_s: timing.estimator.as_secs_f64(),
        planner_s: timing.planner.as_secs_f64(),
        waiting_s: timing.waiting.as_secs_f64(),
        ticks: ticks_run,
        updates,
    };
    team.course = course_metrics;
    Ok((reports, timing, team))
}

/// One tick of a course run's own metrics, after the physics step; true when the run is over
/// (the team stood at the goal for the settle time).
fn record_course_tick(
    world: &mut World,
    k: u64,
    layer: &global::GlobalLayer,
    m: &mut CourseMetrics,
    settled_ticks: &mut u64,
    dt_s: f64,
) -> bool {
    let t = world.time_s();
    if layer.due(k) {
        let per_obstacle = world.clearances(CLEARANCE_SEARCH_M);
        m.clearance_by_obstacle
            .resize(per_obstacle.len(), Clearances::default());
        for (seen, [payload, rod, r0, r1]) in m.clearance_by_obstacle.iter_mut().zip(per_obstacle) {
            seen.lower(&Clearances {
                payload_m: payload,
                rod_m: rod,
                robots_m: [r0, r1],
            });
        }
        let all = m
            .clearance_by_obstacle
            .iter()
            .fold(Clearances::default(), |mut a, c| {
                a.lower(c);
                a
            });
        m.clearance = all;
    }
    let Some((a, b)) = world.rod_anchors() else {
        return false;
    };
    let mid = (Vector3::from(a) + Vector3::from(b)) / 2.0;
    if let Some(s) = layer.plan().and_then(|p| p.sample(t)) {
        let e = mid - s.p;
        m.position_sq += e.norm_squared();
        m.position_max = m.position_max.max(e.norm());
        m.height_sq += e.z * e.z;
        m.height_max = m.height_max.max(e.z.abs());
        m.samples += 1;
    }
    let planning = layer.planning();
    let check = layer.goal_check(&mid);
    m.goal_distance_m = check.distance_m;
    let yaw = global_mpc::rod_yaw(&Vector3::from(a), &Vector3::from(b));
    m.goal_yaw_error_rad = global_mpc::reference::wrap_angle(yaw - planning.goal_yaw_rad).abs();
    if check.heading_for_goal && check.distance_m <= planning.goal_tolerance_m {
        m.reached_s.get_or_insert(t);
        *settled_ticks += 1;
    } else {
        *settled_ticks = 0;
    }
    if *settled_ticks as f64 * dt_s >= planning.settle_s {
        m.settled = true;
    }
    m.settled || layer.stats().stuck_s >= global::GIVE_UP_S
}

/// Running metrics of a run.
struct Metrics {
    robot: usize,
    fall_time_s: Option<f64>,
    fall_cause: Option<String>,
    min_height: f64,
    non_foot_ticks: u64,
    max_pos_err: f64,
    last_pos_err: f64,
    v_sq: f64,
    n: u64,
    window: usize,
    v_err_ring: std::collections::VecDeque<[f64; 2]>,
    v_err_sum: [f64; 2],
    v_mean_sq: f64,
    n_mean: u64,
    max_yaw_err: f64,
    updates: u64,
    failures: u64,
    first_failure_s: Option<f64>,
    gap_sum: f64,
    gap_n: u64,
    gap_max: f64,
    footstep_fallbacks: u64,
    qp_iterations: u64,
    qp_iterations_max: u64,
    est_v_sq: f64,
    est_n: u64,
    est_h_max: f64,
    est_drift_max: f64,
    distance: f64,
    ticks: usize,
    last_period_xy: Option<[f64; 2]>,
}

impl Metrics {
    fn new(window: usize, robot: usize) -> Self {
        Self {
            robot,
            fall_time_s: None,
            fall_cause: None,
            min_height: f64::INFINITY,
            non_foot_ticks: 0,
            max_pos_err: 0.0,
            last_pos_err: 0.0,
            v_sq: 0.0,
            n: 0,
            window,
            v_err_ring: std::collections::VecDeque::with_capacity(window + 1),
            v_err_sum: [0.0; 2],
            v_mean_sq: 0.0,
            n_mean: 0,
            max_yaw_err: 0.0,
            updates: 0,
            failures: 0,
            first_failure_s: None,
            gap_sum: 0.0,
            gap_n: 0,
            gap_max: 0.0,
            footstep_fallbacks: 0,
            qp_iterations: 0,
            qp_iterations_max: 0,
            est_v_sq: 0.0,
            est_n: 0,
            est_h_max: 0.0,
            est_drift_max: 0.0,
            distance: 0.0,
            ticks: 0,
            last_period_xy: None,
        }
    }

    /// The estimate `(q, v)` against the truth `(q, v)` of the same instant.
    fn record_estimate(
        &mut self,
        truth: &(ConfigVector, TangentVector),
        q: &ConfigVector,
        v: &TangentVector,
    ) {
        let (qt, vt) = truth;
        let e_p = Vector3::new(q[0] - qt[0], q[1] - qt[1], q[2] - qt[2]);
        let e_v = base_velocity_world(q, v) - base_velocity_world(qt, vt);
        self.est_v_sq += e_v.norm_squared();
        self.est_n += 1;
        self.est_h_max = self.est_h_max.max(e_p.z.abs());
        self.est_drift_max = self.est_drift_max.max(e_p.xy().norm());
    }

    fn record_update(&mut self, outcome: &PlanOutcome, t_s: f64) {
        self.updates += 1;
        self.footstep_fallbacks = self.footstep_fallbacks.max(outcome.footstep_fallbacks);
        if outcome.failed() {
            self.failures += 1;
            self.first_failure_s.get_or_insert(t_s);
        }
        if let Some(qp) = outcome.info.as_ref().and_then(|i| i.qp.as_ref()) {
            self.qp_iterations += qp.iterations as u64;
            self.qp_iterations_max = self.qp_iterations_max.max(qp.iterations as u64);
        }
        if let Some(info) = &outcome.info
            && info.defect_inf_norm.is_finite()
        {
            self.gap_sum += info.defect_inf_norm;
            self.gap_n += 1;
            self.gap_max = self.gap_max.max(info.defect_inf_norm);
        }
    }

    fn record_tick(&mut self, world: &World, target: &local_mpc::RobotTarget, fall_height_m: f64) {
        let (q, v) = world.robot_q_v(self.robot);
        self.min_height = self.min_height.min(q[2]);
        let contacts = world.non_foot_contacts_of(self.robot);
        if contacts > 0 {
            self.non_foot_ticks += 1;
        }
        if (q[2] < fall_height_m || contacts > 0) && self.fall_time_s.is_none() {
            self.fall_time_s = Some(world.time_s());
            self.fall_cause = Some(if contacts > 0 {
                world
                    .non_foot_contact_names_of(self.robot)
                    .iter()
                    .map(|(a, b)| format!("{a} touched {b}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            } else {
                format!("base at {:.3} m", q[2])
            });
        }
        let pos_err = ((q[0] - target.p[0]).powi(2) + (q[1] - target.p[1]).powi(2)).sqrt();
        self.max_pos_err = self.max_pos_err.max(pos_err);
        self.last_pos_err = pos_err;
        if self.ticks.is_multiple_of(self.window) {
            if let Some([x, y]) = self.last_period_xy {
                self.distance += ((q[0] - x).powi(2) + (q[1] - y).powi(2)).sqrt();
            }
            self.last_period_xy = Some([q[0], q[1]]);
        }
        self.ticks += 1;
        let quat = base_orientation(&q);
        let v_world = quat * Vector3::new(v[0], v[1], v[2]);
        let e = [v_world[0] - target.v[0], v_world[1] - target.v[1]];
        self.v_sq += e[0] * e[0] + e[1] * e[1];
        self.n += 1;
        self.v_err_ring.push_back(e);
        self.v_err_sum = [self.v_err_sum[0] + e[0], self.v_err_sum[1] + e[1]];
        if self.v_err_ring.len() > self.window
            && let Some(old) = self.v_err_ring.pop_front()
        {
            self.v_err_sum = [self.v_err_sum[0] - old[0], self.v_err_sum[1] - old[1]];
        }
        if self.v_err_ring.len() == self.window {
            let m = self.v_err_sum;
            let k = self.window as f64;
            self.v_mean_sq += (m[0] / k).powi(2) + (m[1] / k).powi(2);
            self.n_mean += 1;
        }
        let (_, _, yaw) = quat.euler_angles();
        let d = local_mpc::rotation::unwrap_angle(yaw, target.theta[2]) - target.theta[2];
        self.max_yaw_err = self.max_yaw_err.max(d.abs());
    }
}

/// The base's planar pose of a Pinocchio-convention `q`.
fn planar_pose(q: &ConfigVector) -> PlanarPose {
    let (_, _, yaw) = base_orientation(q).euler_angles();
    PlanarPose {
        xy: nalgebra::Vector2::new(q[0], q[1]),
        yaw,
    }
}

/// The base orientation of a Pinocchio-convention `q` (quaternion x, y, z, w at `q[3..7]`).
fn base_orientation(q: &ConfigVector) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]))
}

/// The base velocity in the world frame from a Pinocchio-convention `(q, v)` (`v[0..3]` is in
/// the base frame).
fn base_velocity_world(q: &ConfigVector, v: &TangentVector) -> Vector3<f64> {
    base_orientation(q) * Vector3::new(v[0], v[1], v[2])
}
