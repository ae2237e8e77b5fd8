//! Walking in MuJoCo under the real pipeline below the global MPC: per robot, footholds and the
//! local MPC at 200 Hz ([`planner`]) → plan → MRA-WBC at 800 Hz ([`controller`]) →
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
//! The controller reads its base state through [`StateSource`], the estimator's seam: the
//! simulator's ground truth ([`GroundTruth`]) today. Commands reach the world through the
//! `SafetyLayer` and the world's HAL ([`SharedRobot`]).
//!
//! No panics: a failed update (footholds or MPC) keeps the previous plan and is counted, as is
//! every WBC tick that was not solved normally ([`WalkReport`]).

pub mod controller;
pub mod planner;
pub mod route;

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::mpsc;

use hal::safety::SafetyConfig;
use hal::{ErrorKind, Hal, RobotCommand, RobotState};
use local_mpc::LocalMpcSettings;
use mra_wbc::WbcSettings;
use nalgebra::Vector3;
use quad_model::{ConfigVector, N_LEGS, TangentVector};
use terrain::{FootholdSettings, GaitParams, GaitSchedule, SafeRegions, SwingSettings};

pub use controller::{
    ControllerCounters, ControllerError, RobotController, StateSource, TickError, reference_at,
};
pub use planner::{PlanOutcome, PlannerError, PlannerSettings, RobotPlanner};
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

/// The simulator's ground truth as the controller's state source (until the estimator is in).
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
        _dt_s: f64,
    ) -> Option<(ConfigVector, TangentVector)> {
        Some(self.world.borrow().robot_q_v(self.robot))
    }
}

/// What to run: one robot on flat ground following a route.
#[derive(Clone, Debug)]
pub struct WalkConfig {
    /// The robot.
    pub kind: RobotKind,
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
    /// Sensor noise and latency of the simulated robot.
    pub sensors: SensorSpec,
    /// The base below this height (m) counts as a fall.
    pub fall_height_m: f64,
    /// Seed of the world's random streams.
    pub seed: u64,
}

impl WalkConfig {
    /// A Go1 trotting (0.5 s period, 0.6 duty) along `route` for `duration_s`.
    pub fn go1_trot(route: Vec<RouteSegment>, duration_s: f64) -> Self {
        WalkConfig {
            kind: RobotKind::Go1,
            base_height_m: local_mpc::fixtures::BASE_HEIGHT_M,
            gait: GaitParams::trot(0.5, 0.6),
            route,
            duration_s,
            mpc_period_ticks: 4,
            mpc: LocalMpcSettings {
                // Tuned in MuJoCo (the defaults are the MPC's own closed-loop tuning): base
                // height 800 → 5000, because with 800 the plan let the base sink ~3 cm during
                // each two-leg stance; horizontal velocity 20 → 100, because with 20 the base
                // swayed back and forth with a growing amplitude (±0.2 m/s after 3 s) until
                // the Go1 fell.
                w_base: [
                    300.0, 300.0, 5000.0, 100.0, 100.0, 100.0, 100.0, 100.0, 20.0, 5.0, 5.0, 5.0,
                ],
                ..LocalMpcSettings::default()
            },
            wbc: WbcSettings {
                // No payload: nothing to adapt to, and the test is of the walking itself.
                adaptation: false,
                ..WbcSettings::default()
            },
            footholds: local_mpc::fixtures::foothold_settings(),
            swing: SwingSettings::default(),
            sensors: SensorSpec::default(),
            fall_height_m: 0.15,
            seed: 1,
        }
    }
}

/// Metrics of one run (robot 0), all from MuJoCo's ground truth.
#[derive(Clone, Debug, PartialEq)]
pub struct WalkReport {
    /// Simulated time, s.
    pub duration_s: f64,
    /// The base went below [`WalkConfig::fall_height_m`] or something other than a foot touched
    /// the ground.
    pub fell: bool,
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
    /// The controller's counters (degraded WBC ticks among them).
    pub controller: ControllerCounters,
    /// Commands the safety layer replaced by damping.
    pub damped_commands: u64,
    /// Commands the safety layer clamped.
    pub shaped_commands: u64,
    /// Faults latched by the safety layer at the end (bit set, 0 = none).
    pub safety_faults: u8,
    /// Touchdowns MuJoCo reported.
    pub touchdowns: usize,
    /// Hash of the world's state at the end (equal ⇔ bit-identical run).
    pub state_hash: u64,
}

impl WalkReport {
    /// The report as a JSON value.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "duration_s": self.duration_s,
            "fell": self.fell,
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
            "degraded_wbc_ticks": self.controller.degraded_wbc_ticks,
            "ticks_without_plan": self.controller.ticks_without_plan,
            "missed_samples": self.controller.missed_samples,
            "damped_commands": self.damped_commands,
            "shaped_commands": self.shaped_commands,
            "safety_faults": self.safety_faults,
            "touchdowns": self.touchdowns,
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
    /// The planner thread stopped answering.
    PlannerStopped,
}

impl core::fmt::Display for WalkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WalkError::Scenario(e) => write!(f, "scenario: {e}"),
            WalkError::Route(e) => write!(f, "route: {e}"),
            WalkError::Gait(e) => write!(f, "gait: {e}"),
            WalkError::Planner(e) => write!(f, "planner: {e}"),
            WalkError::Controller(e) => write!(f, "controller: {e}"),
            WalkError::PlannerStopped => write!(f, "the planner thread stopped"),
        }
    }
}

impl std::error::Error for WalkError {}

/// The safety limits of a robot kind: Unitree's own for the Go1 and A1, the model's joint and
/// torque limits for the Aliengo.
pub fn safety_config(kind: RobotKind) -> SafetyConfig {
    match kind {
        RobotKind::Go1 => SafetyConfig::go1(),
        RobotKind::A1 => SafetyConfig::a1(),
        RobotKind::Aliengo => {
            let lim = *kind.model().limits();
            SafetyConfig::new(
                lim.q_min.map(|x| x as f32),
                lim.q_max.map(|x| x as f32),
                lim.tau_max.map(|x| x as f32),
            )
        }
    }
}

/// A state the planner thread plans from: (time s, q, v).
type PlanRequest = (f64, ConfigVector, TangentVector);

/// Runs `config` (see the module docs).
pub fn run_walk(config: &WalkConfig) -> Result<WalkReport, WalkError> {
    let mut scn = Scenario::single(config.kind, config.base_height_m);
    scn.sensors = config.sensors;
    scn.seed = config.seed;
    // The ground plane at z = 0, and the planners' safe region its top.
    let floor = TerrainBox::from_bounds(-20.0, 20.0, -20.0, 20.0, -0.5, 0.0);
    let dt = scn.control_dt_s();
    let world: SharedWorld = Rc::new(RefCell::new(World::new(scn).map_err(WalkError::Scenario)?));
    let (q0, _) = world.borrow().robot_q_v(0);
    let route = Route::new(Vector3::new(q0[0], q0[1], q0[2]), 0.0, &config.route)
        .map_err(WalkError::Route)?;
    let gait = GaitSchedule::new(0.0, config.gait).map_err(WalkError::Gait)?;
    let model = config.kind.model();
    let regions = SafeRegions::from_boxes(&[floor], 0.02).map_err(WalkError::Gait)?;
    let settings = PlannerSettings {
        mpc: config.mpc.clone(),
        footholds: config.footholds,
        swing: config.swing,
        base_height_m: config.base_height_m,
    };
    let mut planner =
        RobotPlanner::new(&model, settings, regions, gait, route).map_err(WalkError::Planner)?;
    let mut controller = RobotController::new(
        &model,
        config.wbc.clone(),
        SharedRobot::new(world.clone(), 0),
        safety_config(config.kind),
        GroundTruth::new(world.clone(), 0),
        dt,
    )
    .map_err(WalkError::Controller)?;

    let ticks = (config.duration_s / dt).round() as u64;
    let period = config.mpc_period_ticks.max(1);
    let gait_period_ticks = ((config.gait.period_s / dt).round() as usize).max(1);
    let mut metrics = Metrics::new(gait_period_ticks);

    std::thread::scope(|scope| -> Result<(), WalkError> {
        let (request_tx, request_rx) = mpsc::channel::<PlanRequest>();
        let (outcome_tx, outcome_rx) = mpsc::channel::<PlanOutcome>();
        scope.spawn(move || {
            while let Ok((t, q, v)) = request_rx.recv() {
                if outcome_tx.send(planner.plan(t, &q, &v)).is_err() {
                    break;
                }
            }
        });
        let mut pending = false;
        for k in 0..ticks {
            if k % period == 0 && pending {
                // The plan from the state one MPC period ago is due now.
                let outcome = outcome_rx.recv().map_err(|_| WalkError::PlannerStopped)?;
                pending = false;
                metrics.record_update(&outcome);
                if let Some(plan) = outcome.plan {
                    controller.install_plan(plan);
                }
            }
            // A tick without a sample or estimate sends nothing; the safety layer's watchdog
            // handles a run of them, and the counters report them.
            let _ = controller.tick();
            if k % period == 0
                && let Some((t, q, v)) = controller.last_estimate()
            {
                request_tx
                    .send((*t, *q, *v))
                    .map_err(|_| WalkError::PlannerStopped)?;
                pending = true;
            }
            world.borrow_mut().step();
            let w = world.borrow();
            let t = w.time_s();
            metrics.record_tick(&w, &route.at(t), config.fall_height_m);
        }
        if pending {
            let _ = outcome_rx.recv();
        }
        Ok(())
    })?;

    let w = world.borrow();
    let safety = controller.safety();
    Ok(WalkReport {
        duration_s: w.time_s(),
        fell: metrics.fell,
        min_base_height_m: metrics.min_height,
        non_foot_contact_ticks: metrics.non_foot_ticks,
        max_position_error_m: metrics.max_pos_err,
        final_position_error_m: metrics.last_pos_err,
        velocity_rmse_m_s: (metrics.v_sq / metrics.n.max(1) as f64).sqrt(),
        velocity_rmse_period_mean_m_s: (metrics.v_mean_sq / metrics.n_mean.max(1) as f64).sqrt(),
        max_yaw_error_rad: metrics.max_yaw_err,
        mpc_updates: metrics.updates,
        mpc_failures: metrics.failures,
        shooting_gap_mean: metrics.gap_sum / metrics.gap_n.max(1) as f64,
        shooting_gap_max: metrics.gap_max,
        controller: *controller.counters(),
        damped_commands: safety.counters().damped_commands,
        shaped_commands: safety.counters().shaped_commands,
        safety_faults: safety.faults().0,
        touchdowns: w.touchdowns().len(),
        state_hash: w.state_hash(),
    })
}

/// Running metrics of a run.
struct Metrics {
    fell: bool,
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
    gap_sum: f64,
    gap_n: u64,
    gap_max: f64,
}

impl Metrics {
    fn new(window: usize) -> Self {
        Self {
            fell: false,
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
            gap_sum: 0.0,
            gap_n: 0,
            gap_max: 0.0,
        }
    }

    fn record_update(&mut self, outcome: &PlanOutcome) {
        self.updates += 1;
        if outcome.failed() {
            self.failures += 1;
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
        let (q, v) = world.robot_q_v(0);
        self.min_height = self.min_height.min(q[2]);
        let contacts = world.non_foot_contacts();
        if contacts > 0 {
            self.non_foot_ticks += 1;
        }
        if q[2] < fall_height_m || contacts > 0 {
            self.fell = true;
        }
        let pos_err = ((q[0] - target.p[0]).powi(2) + (q[1] - target.p[1]).powi(2)).sqrt();
        self.max_pos_err = self.max_pos_err.max(pos_err);
        self.last_pos_err = pos_err;
        let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[6], q[3], q[4], q[5],
        ));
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
