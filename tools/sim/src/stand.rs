//! The stand comparison: two robots joined by the rod hold a payload heavier than their
//! controllers assume, under a random force, with the MRA-WBC's adaptation on and off.
//!
//! Each robot runs its own `mra_wbc::MraWbc` on a nominal model: the firmware model of its kind
//! plus its share of what the team is told it carries (rod, gimbals and the *assumed* payload,
//! split evenly) as a point mass at its rod joint. The physics carries the *true* payload. The
//! controller's state input is the simulator's ground-truth base state (no state estimator
//! exists yet); its commands go through the HAL like on hardware.

use crate::RobotKind;
use crate::mjcf::GIMBAL_MASS_KG;
use crate::scenario::{ForceSpec, PayloadSpec, RodSpec, Scenario, TeamSpec};
use crate::world::World;
use hal::Hal;
use mra_wbc::{MraWbc, WbcReference, WbcSettings, WbcStatus};
use nalgebra::Vector3;

/// What to run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StandConfig {
    /// Robot kinds (robot 0 on the +y side).
    pub kinds: [RobotKind; 2],
    /// Nominal (commanded) base height (m).
    pub base_height_m: f64,
    /// Rod length (m) and mass (kg, known to the controllers).
    pub rod: RodSpec,
    /// True payload mass (kg).
    pub payload_true_kg: f64,
    /// Payload mass the controllers assume (kg).
    pub payload_assumed_kg: f64,
    /// Random force on the payload: each component uniform in ±this (N).
    pub force_n: f64,
    /// Only the vertical component is random (the horizontal ones stay zero); `false` draws all
    /// three components in ±`force_n`.
    pub force_vertical_only: bool,
    /// The force is redrawn every this many seconds.
    pub force_period_s: f64,
    /// Simulated duration (s).
    pub duration_s: f64,
    /// Metrics are averaged over the last this many seconds (steady state).
    pub window_s: f64,
    /// Seed of the force (and any noise) streams.
    pub seed: u64,
}

impl Default for StandConfig {
    fn default() -> Self {
        // The paper's simulation: two Aliengos, 10 kg true payload, 7 kg assumed, ±15 N.
        StandConfig {
            kinds: [RobotKind::Aliengo, RobotKind::Aliengo],
            base_height_m: 0.35,
            rod: RodSpec::PAPER,
            payload_true_kg: PayloadSpec::PAPER.mass_kg,
            payload_assumed_kg: 7.0,
            force_n: ForceSpec::PAPER_RANGE_N,
            // "Random external forces ... to simulate a time-varying load": a vertical force.
            force_vertical_only: true,
            force_period_s: 0.5,
            duration_s: 20.0,
            window_s: 10.0,
            seed: 1,
        }
    }
}

/// Result of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct StandReport {
    /// Adaptation on or off.
    pub adaptation: bool,
    /// Mean |z − z_nominal| per robot over the window (m).
    pub height_error_m: [f64; 2],
    /// Mean signed z − z_nominal per robot over the window (m; negative = sagging).
    pub height_bias_m: [f64; 2],
    /// Mean base tilt (angle between base z and world z) per robot over the window (rad).
    pub tilt_rad: [f64; 2],
    /// Largest rod length error over the run (m).
    pub max_rod_length_error_m: f64,
    /// Ticks whose WBC status was not `Ok`/`ClfRelaxed` (per robot).
    pub degraded_ticks: [u64; 2],
    /// Whether both robots stayed up (base above half the nominal height) throughout.
    pub stayed_up: bool,
    /// Simulated seconds per wall-clock second, WBC included.
    pub sim_speed: f64,
    /// Simulated seconds per CPU second of the running thread, WBC included (`None` when the
    /// platform does not report thread CPU time).
    pub sim_speed_cpu: Option<f64>,
}

/// Why a run could not start.
#[derive(Debug)]
pub enum StandError {
    /// The world could not be built.
    Scenario(crate::ScenarioError),
    /// A controller could not be built.
    Wbc(mra_wbc::WbcError),
    /// The nominal model rejected the payload share.
    Model(quad_model::ModelError),
}

impl core::fmt::Display for StandError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StandError::Scenario(e) => write!(f, "scenario: {e}"),
            StandError::Wbc(e) => write!(f, "wbc: {e:?}"),
            StandError::Model(e) => write!(f, "model: {e:?}"),
        }
    }
}

impl std::error::Error for StandError {}

/// CPU time this thread has run (s), from Linux's `/proc/thread-self/schedstat` (ns on CPU);
/// `None` elsewhere. Wall-clock speed on a shared machine mostly measures the other processes.
pub fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn tilt(quat_xyzw: [f64; 4]) -> f64 {
    let [x, y, _, _] = quat_xyzw;
    (1.0 - 2.0 * (x * x + y * y)).clamp(-1.0, 1.0).acos()
}

fn team_scenario(config: &StandConfig) -> Scenario {
    let team = TeamSpec {
        rod: config.rod,
        payload: PayloadSpec {
            mass_kg: config.payload_true_kg,
            ..PayloadSpec::PAPER
        },
        force: if config.force_vertical_only {
            ForceSpec {
                min_n: [0.0, 0.0, -config.force_n],
                max_n: [0.0, 0.0, config.force_n],
                resample_period_s: config.force_period_s,
            }
        } else {
            ForceSpec::symmetric(config.force_n, config.force_period_s)
        },
    };
    let mut scn = Scenario::team(config.kinds, config.base_height_m, team);
    scn.seed = config.seed;
    scn
}

/// Simulated seconds per wall second of the stand's world alone (joint-PD hold instead of the
/// WBC), over `duration_s`: the physics' share of the stand's cost. Returns (per wall second,
/// per thread CPU second if known).
pub fn physics_only_speed(
    config: &StandConfig,
    duration_s: f64,
) -> Result<(f64, Option<f64>), StandError> {
    let scn = team_scenario(config);
    let q0 = [scn.robots[0].joint_positions, scn.robots[1].joint_positions];
    let ticks = (duration_s * scn.physics.control_rate_hz).round() as u64;
    let dt = scn.control_dt_s();
    let mut world = World::new(scn).map_err(StandError::Scenario)?;
    let mut commands = [hal::RobotCommand::default(); 2];
    for (c, q) in commands.iter_mut().zip(q0.iter()) {
        for (m, qj) in c.motors.iter_mut().zip(q.iter()) {
            *m = hal::MotorCommand::servo(*qj as f32, 0.0, 0.0, 200.0, 4.0);
        }
    }
    let start = std::time::Instant::now();
    let cpu_start = thread_cpu_s();
    for _ in 0..ticks {
        for (i, c) in commands.iter().enumerate() {
            let _ = world.robot(i).write_command(c);
        }
        world.step();
    }
    let sim_s = ticks as f64 * dt;
    let cpu = cpu_start
        .zip(thread_cpu_s())
        .map(|(a, b)| sim_s / (b - a).max(1e-9));
    Ok((sim_s / start.elapsed().as_secs_f64().max(1e-9), cpu))
}

/// Runs the stand for `config` with adaptation `adaptation`.
pub fn run_stand(config: &StandConfig, adaptation: bool) -> Result<StandReport, StandError> {
    let scn = team_scenario(config);
    let g = scn.physics.gravity;
    let dt = scn.control_dt_s();
    let anchors = [
        scn.robots[0].rod_anchor_in_base,
        scn.robots[1].rod_anchor_in_base,
    ];
    let mut world = World::new(scn).map_err(StandError::Scenario)?;
    // What the controllers are told they carry: rod, gimbals and the assumed payload, halved.
    let share = (config.payload_assumed_kg + config.rod.mass_kg + 4.0 * GIMBAL_MASS_KG) / 2.0;
    let mut wbcs = Vec::new();
    let mut refs = Vec::new();
    let mut z_nom = [0.0; 2];
    for i in 0..2 {
        let mut model = config.kinds[i].model();
        model
            .try_add_base_point_mass(share, Vector3::from(anchors[i]))
            .map_err(StandError::Model)?;
        let settings = WbcSettings {
            adaptation,
            ..WbcSettings::default()
        };
        let mut wbc = MraWbc::new(&model, settings).map_err(StandError::Wbc)?;
        wbc.set_adaptation(adaptation);
        let (q_start, _) = world.robot_q_v(i);
        let mut q_opt = model.standing_configuration(config.base_height_m);
        q_opt[0] = q_start[0];
        q_opt[1] = q_start[1];
        z_nom[i] = q_opt[2];
        refs.push(WbcReference::standing(q_opt, model.total_mass() * g));
        wbcs.push(wbc);
    }
    let ticks = (config.duration_s / dt).round() as u64;
    let window_start = ((config.duration_s - config.window_s) / dt).round() as u64;
    let mut sum_abs = [0.0; 2];
    let mut sum_signed = [0.0; 2];
    let mut sum_tilt = [0.0; 2];
    let mut n = 0.0;
    let mut max_rod: f64 = 0.0;
    let mut degraded = [0u64; 2];
    let mut stayed_up = true;
    let mut state = hal::RobotState::default();
    let start = std::time::Instant::now();
    let cpu_start = thread_cpu_s();
    for k in 0..ticks {
        for i in 0..2 {
            // The HAL sample is read as firmware would; the WBC gets ground truth (no estimator yet).
            let _ = world.robot(i).read_state(&mut state);
            let (q, v) = world.robot_q_v(i);
            let out = wbcs[i].tick(&q, &v, &refs[i], dt);
            if !matches!(
                out.diagnostics.status,
                WbcStatus::Ok | WbcStatus::ClfRelaxed
            ) {
                degraded[i] += 1;
            }
            let command = out.command;
            // The WBC never emits non-finite commands; a refusal would leave the last command on.
            let _ = world.robot(i).write_command(&command);
        }
        world.step();
        if let Some(e) = world.rod_length_error_m() {
            max_rod = max_rod.max(e);
        }
        for i in 0..2 {
            let (p, quat) = world.base_pose(i);
            if p[2] < 0.5 * z_nom[i] {
                stayed_up = false;
            }
            if k >= window_start {
                sum_abs[i] += (p[2] - z_nom[i]).abs();
                sum_signed[i] += p[2] - z_nom[i];
                sum_tilt[i] += tilt(quat);
            }
        }
        if k >= window_start {
            n += 1.0;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let cpu = cpu_start
        .zip(thread_cpu_s())
        .map(|(a, b)| b - a)
        .filter(|c| *c > 0.0);
    let n = f64::max(n, 1.0);
    Ok(StandReport {
        adaptation,
        height_error_m: [sum_abs[0] / n, sum_abs[1] / n],
        height_bias_m: [sum_signed[0] / n, sum_signed[1] / n],
        tilt_rad: [sum_tilt[0] / n, sum_tilt[1] / n],
        max_rod_length_error_m: max_rod,
        degraded_ticks: degraded,
        stayed_up,
        sim_speed: ticks as f64 * dt / wall.max(1e-9),
        sim_speed_cpu: cpu.map(|c| ticks as f64 * dt / c),
    })
}

impl StandReport {
    /// Mean of the two robots' height errors (m).
    pub fn mean_height_error_m(&self) -> f64 {
        (self.height_error_m[0] + self.height_error_m[1]) / 2.0
    }

    /// Mean of the two robots' tilts (rad).
    pub fn mean_tilt_rad(&self) -> f64 {
        (self.tilt_rad[0] + self.tilt_rad[1]) / 2.0
    }

    /// The report as a JSON value.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "adaptation": self.adaptation,
            "height_error_m": self.height_error_m,
            "height_bias_m": self.height_bias_m,
            "mean_height_error_m": self.mean_height_error_m(),
            "tilt_deg": [self.tilt_rad[0].to_degrees(), self.tilt_rad[1].to_degrees()],
            "mean_tilt_deg": self.mean_tilt_rad().to_degrees(),
            "max_rod_length_error_m": self.max_rod_length_error_m,
            "degraded_ticks": self.degraded_ticks,
            "stayed_up": self.stayed_up,
            "sim_speed": self.sim_speed,
            "sim_speed_cpu": self.sim_speed_cpu,
        })
    }
}
