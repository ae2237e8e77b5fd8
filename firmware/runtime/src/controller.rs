//! The per-robot 800 Hz part of the walking loop, written against the HAL only, so that a
//! firmware binary can run it unchanged: read the state through the [`SafetyLayer`] → estimate
//! the base state ([`StateSource`]) → sample the newest plan at the sample's time → MRA-WBC's
//! command → write the hybrid command through the [`SafetyLayer`] → MRA-WBC's reference model
//! and adaptation laws. The last step needs nothing of the command and changes only the next
//! tick's θ̂, so it runs after the write: the command leaves that much sooner after the read.
//!
//! The plan arrives as the firmware's plan message ([`robot_plan::PlanMessage`], handed over by
//! the caller through [`RobotController::install_plan`], which validates it); the controller
//! keeps tracking the previous one until then, and holds the pose it first measured until a first
//! plan arrives. Each tick evaluates the message at the sample's own time (swing feet exactly on
//! their curves; foot points converted to the WBC's foot-sphere centres by the message itself).

use hal::safety::{SafetyConfig, SafetyConfigError, SafetyLayer};
use hal::{Hal, RobotCommand, RobotState};
use mra_wbc::{MraWbc, WbcError, WbcOutput, WbcReference, WbcSettings, WbcStageNs, WbcStatus};
use nalgebra::Vector3;
use quad_model::{ConfigVector, Model, N_LEGS, TangentVector};
use robot_plan::PlanMessage;

/// Where the WBC's base state comes from: the seam for the state estimator. The firmware's
/// estimator implements it ([`crate::EstimatedState`]), and so does the simulator's ground truth
/// (`sim::walk::GroundTruth`).
pub trait StateSource {
    /// The state `(q, v)` (Pinocchio convention, see the README) at the time of `sample`, given
    /// the plan's contact flags and each leg's projected foothold at that time (world, foot-sphere
    /// centre over the terrain: the landing of the leg's current or next swing) and the tick
    /// length `dt_s`; `None` when no usable estimate exists (the tick then sends nothing and is
    /// counted).
    fn estimate(
        &mut self,
        sample: &RobotState,
        contact: &[bool; N_LEGS],
        footholds: &[Vector3<f64>; N_LEGS],
        dt_s: f64,
    ) -> Option<(ConfigVector, TangentVector)>;
}

/// Why a tick sent no command (the motors keep the previous one; the safety layer's watchdog
/// takes over if this persists).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TickError {
    /// The HAL (through the safety layer) delivered no new sample.
    NoSample,
    /// The state source had no estimate.
    NoEstimate,
}

/// Counters of one controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ControllerCounters {
    /// Ticks that sent a command.
    pub ticks: u64,
    /// Ticks whose WBC status was neither `Ok` nor `ClfRelaxed`.
    pub degraded_wbc_ticks: u64,
    /// Ticks without a new sample.
    pub missed_samples: u64,
    /// Ticks without an estimate.
    pub missed_estimates: u64,
    /// Ticks that held the first measured pose because no plan had arrived yet.
    pub ticks_without_plan: u64,
    /// Plans refused by [`RobotController::install_plan`] (malformed messages).
    pub rejected_plans: u64,
    /// Ticks whose command the safety layer refused to pass (an error on write).
    pub refused_writes: u64,
    /// Ticks that sent the damping command ([`RobotController::damp`]).
    pub damping_ticks: u64,
}

/// What the controller tracks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tracking {
    /// The first measured pose, no plan yet.
    FirstPose,
    /// The installed plan.
    Plan,
    /// The installed plan until `settle_s` (s, sample clock: when the swings in progress at the
    /// stop have touched down), then a stand on the pose and feet the plan has there.
    StandAt {
        /// The plan time the stand freezes at.
        settle_s: f64,
    },
    /// Every motor in damping with this gain (N·m·s/rad); the estimator keeps running.
    Damping {
        /// Damping gain, N·m·s/rad.
        kd: f32,
    },
}

/// Wall time of each stage of the last tick, ns (`hal::clock::monotonic_ns`, the clock the
/// MRA-WBC's stages are timed with too; reading it a dozen times a tick costs well under a
/// microsecond, and allocates nothing).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StageNs {
    /// HAL read through the safety layer.
    pub read_ns: u64,
    /// The plan evaluated at the tick's time (the WBC's reference).
    pub reference_ns: u64,
    /// The state source (the estimator).
    pub estimate_ns: u64,
    /// MRA-WBC's command (model, WBC QP build and solve, hybrid command).
    pub wbc_ns: u64,
    /// The MRA-WBC's stages, those of `wbc_ns` and of `adaptation_ns`.
    pub wbc: WbcStageNs,
    /// HAL write through the safety layer (shaping included).
    pub write_ns: u64,
    /// MRA-WBC's reference model and adaptation laws, after the write.
    pub adaptation_ns: u64,
}

impl StageNs {
    /// From the start of the read to the end of the write: how long after the state was read
    /// the command went out.
    pub fn sense_to_command_ns(&self) -> u64 {
        self.read_ns + self.reference_ns + self.estimate_ns + self.wbc_ns + self.write_ns
    }
}

/// Why a controller could not be built.
#[derive(Debug)]
pub enum ControllerError {
    /// The WBC refused its settings.
    Wbc(WbcError),
    /// The safety layer refused its configuration.
    Safety(SafetyConfigError),
}

impl core::fmt::Display for ControllerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ControllerError::Wbc(e) => write!(f, "wbc: {e}"),
            ControllerError::Safety(e) => write!(f, "safety layer: {e}"),
        }
    }
}

impl std::error::Error for ControllerError {}

/// One robot's 800 Hz loop (see the module docs).
pub struct RobotController<H: Hal, S: StateSource> {
    safety: SafetyLayer<H>,
    state_source: S,
    wbc: MraWbc,
    // Preallocated once; a plan received by reference is copied in, so installing allocates
    // nothing.
    plan: Box<PlanMessage>,
    tracking: Tracking,
    hold: Option<WbcReference>,
    weight_n: f64,
    dt_s: f64,
    sample: RobotState,
    estimate: Option<(f64, ConfigVector, TangentVector)>,
    last_command: RobotCommand,
    stages: StageNs,
    counters: ControllerCounters,
}

impl<H: Hal, S: StateSource> RobotController<H, S> {
    /// A controller for the nominal `model` (what the WBC believes it drives), ticking every
    /// `dt_s` seconds, on `hal` guarded by `safety`.
    pub fn new(
        model: &Model,
        wbc_settings: WbcSettings,
        hal: H,
        safety: SafetyConfig,
        state_source: S,
        dt_s: f64,
    ) -> Result<Self, ControllerError> {
        let mut wbc = MraWbc::new(model, wbc_settings).map_err(ControllerError::Wbc)?;
        wbc.set_stage_clock(Some(hal::clock::monotonic_ns));
        let damping = RobotCommand::damping(safety.damping_kd);
        let safety = SafetyLayer::new(hal, safety).map_err(ControllerError::Safety)?;
        Ok(Self {
            safety,
            state_source,
            wbc,
            plan: Box::new(PlanMessage::EMPTY),
            tracking: Tracking::FirstPose,
            hold: None,
            weight_n: model.total_mass() * model.gravity().norm(),
            dt_s,
            sample: RobotState::default(),
            estimate: None,
            last_command: damping,
            stages: StageNs::default(),
            counters: ControllerCounters::default(),
        })
    }

    /// Makes `plan` the one tracked from the next tick on (the previous one is dropped), after
    /// checking it ([`PlanMessage::validate`]); a malformed plan is refused, counted, and the
    /// previous plan stays.
    pub fn install_plan(&mut self, plan: Box<PlanMessage>) -> Result<(), robot_plan::PlanError> {
        match plan.validate() {
            Ok(()) => {
                self.plan = plan;
                self.start_tracking();
                Ok(())
            }
            Err(e) => {
                self.counters.rejected_plans += 1;
                Err(e)
            }
        }
    }

    /// [`RobotController::install_plan`] for a plan held elsewhere (a shared-memory sample):
    /// checked, then copied into the controller's own buffer; allocates nothing.
    pub fn install_plan_from(&mut self, plan: &PlanMessage) -> Result<(), robot_plan::PlanError> {
        match plan.validate() {
            Ok(()) => {
                *self.plan = *plan;
                self.start_tracking();
                Ok(())
            }
            Err(e) => {
                self.counters.rejected_plans += 1;
                Err(e)
            }
        }
    }

    fn start_tracking(&mut self) {
        // A plan ends a stand (it is fresh); damping stays latched until a restart.
        if !matches!(self.tracking, Tracking::Damping { .. }) {
            self.tracking = Tracking::Plan;
            self.hold = None;
        }
    }

    /// Counts a plan refused before it reached the controller (a link-level check failed).
    pub fn count_rejected_plan(&mut self) {
        self.counters.rejected_plans += 1;
    }

    /// Stops following the plan safely: the swings in progress at the last sample's time are
    /// finished on the plan, then the robot stands on the pose and feet the plan has at that
    /// moment (before any plan: keeps holding the first pose). Idempotent.
    pub fn stand(&mut self) {
        if self.tracking != Tracking::Plan {
            return;
        }
        let t_s = self.sample.timestamp_ns as f64 * 1e-9;
        let mut settle_s = t_s;
        // A swing in progress at `settle_s` pushes it to its touchdown; a few rounds cover
        // gaits whose swings overlap (a trot needs one).
        for _ in 0..N_LEGS {
            let mut later = settle_s;
            for leg in 0..N_LEGS {
                if let Some(sw) = self.plan.swing_at(leg, settle_s) {
                    later = later.max(sw.curve.t_touchdown_s);
                }
            }
            if later == settle_s {
                break;
            }
            settle_s = later;
        }
        let end = self.plan.nodes().last().map_or(t_s, |n| n.t_s);
        self.tracking = Tracking::StandAt {
            settle_s: settle_s.min(end),
        };
        self.hold = None;
    }

    /// Puts every motor in damping with gain `kd` (N·m·s/rad) from the next tick on; latched.
    pub fn damp(&mut self, kd: f32) {
        self.tracking = Tracking::Damping { kd };
    }

    /// Writes the last command again (damping before the first) through the safety layer, for
    /// a tick without a sample on a link that answers commands (a Unitree MCU, `sim serve`):
    /// the robot keeps talking, and the safety layer counts the blind write and damps if the
    /// samples stay away. Returns whether the write went out.
    pub fn resend_last_command(&mut self) -> bool {
        self.safety.write_command(&self.last_command).is_ok()
    }

    /// What the controller tracks.
    pub fn tracking(&self) -> Tracking {
        self.tracking
    }

    /// The plan installed last (empty before the first).
    pub fn plan(&self) -> &PlanMessage {
        &self.plan
    }

    /// The last HAL sample read.
    pub fn sample(&self) -> &RobotState {
        &self.sample
    }

    /// One tick: read → estimate → plan sample → WBC command → safety → write → reference model
    /// and adaptation.
    pub fn tick(&mut self) -> Result<&WbcOutput, TickError> {
        let lap = |since_ns: &mut u64| {
            let now_ns = hal::clock::monotonic_ns();
            let ns = now_ns.saturating_sub(*since_ns);
            *since_ns = now_ns;
            ns
        };
        let mut since = hal::clock::monotonic_ns();
        self.stages = StageNs::default();
        let read = self.safety.read_state(&mut self.sample);
        self.stages.read_ns = lap(&mut since);
        if read.is_err() {
            self.counters.missed_samples += 1;
            return Err(TickError::NoSample);
        }
        let t_s = self.sample.timestamp_ns as f64 * 1e-9;
        let reference = match self.tracking {
            Tracking::Plan => Some(self.plan.sample(t_s)),
            Tracking::StandAt { settle_s } if t_s < settle_s => Some(self.plan.sample(t_s)),
            Tracking::StandAt { settle_s } => Some(*self.hold.get_or_insert_with(|| {
                let at = self.plan.sample(settle_s);
                WbcReference::standing(at.q_opt, self.weight_n).with_footholds(at.p_foot_d)
            })),
            Tracking::FirstPose | Tracking::Damping { .. } => self.hold,
        };
        self.stages.reference_ns = lap(&mut since);
        let (contact, footholds) = reference
            .map_or(([true; N_LEGS], [Vector3::zeros(); N_LEGS]), |r| {
                (r.contact, r.p_proj)
            });
        let estimate = self
            .state_source
            .estimate(&self.sample, &contact, &footholds, self.dt_s);
        self.stages.estimate_ns = lap(&mut since);
        if let Tracking::Damping { kd } = self.tracking {
            if let Some((q, v)) = estimate {
                self.estimate = Some((t_s, q, v));
            }
            self.last_command = RobotCommand::damping(kd);
            if self
                .safety
                .write_command_computed_at(&self.last_command, self.sample.tick)
                .is_err()
            {
                self.counters.refused_writes += 1;
            }
            self.counters.damping_ticks += 1;
            self.counters.ticks += 1;
            return Ok(self.wbc.output());
        }
        let Some((q, v)) = estimate else {
            self.counters.missed_estimates += 1;
            return Err(TickError::NoEstimate);
        };
        self.estimate = Some((t_s, q, v));
        let reference = match reference {
            Some(r) => r,
            None => {
                // Before the first plan: hold the pose first measured, each foot carrying a
                // quarter of the weight.
                let hold = WbcReference::standing(q, self.weight_n);
                self.hold = Some(hold);
                hold
            }
        };
        if self.tracking == Tracking::FirstPose {
            self.counters.ticks_without_plan += 1;
        }
        let out = self.wbc.compute_command(&q, &v, &reference, self.dt_s);
        self.stages.wbc_ns = lap(&mut since);
        let solved = matches!(
            out.diagnostics.status,
            WbcStatus::Ok | WbcStatus::ClfRelaxed
        );
        let command = out.command;
        self.last_command = command;
        if !solved {
            self.counters.degraded_wbc_ticks += 1;
        }
        if self
            .safety
            .write_command_computed_at(&command, self.sample.tick)
            .is_err()
        {
            self.counters.refused_writes += 1;
        }
        self.stages.write_ns = lap(&mut since);
        self.wbc.update_adaptation();
        self.stages.adaptation_ns = lap(&mut since);
        self.stages.wbc = *self.wbc.stage_ns();
        self.counters.ticks += 1;
        Ok(self.wbc.output())
    }

    /// Wall time of each stage of the last tick (zero for a stage it did not reach).
    pub fn stage_ns(&self) -> &StageNs {
        &self.stages
    }

    /// The state estimate of the last tick that had one: (time s, q, v).
    pub fn last_estimate(&self) -> Option<&(f64, ConfigVector, TangentVector)> {
        self.estimate.as_ref()
    }

    /// Counters.
    pub fn counters(&self) -> &ControllerCounters {
        &self.counters
    }

    /// The safety layer (faults, counters).
    pub fn safety(&self) -> &SafetyLayer<H> {
        &self.safety
    }

    /// The WBC.
    pub fn wbc(&self) -> &MraWbc {
        &self.wbc
    }

    /// The state source.
    pub fn state_source(&self) -> &S {
        &self.state_source
    }
}
