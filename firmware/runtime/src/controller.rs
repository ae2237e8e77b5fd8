//! The per-robot 800 Hz part of the walking loop, written against the HAL only, so that a
//! firmware binary can run it unchanged: read the state through the [`SafetyLayer`] → estimate
//! the base state ([`StateSource`]) → sample the newest plan at the sample's time → MRA-WBC →
//! write the hybrid command through the [`SafetyLayer`].
//!
//! The plan arrives as the firmware's plan message ([`robot_plan::PlanMessage`], handed over by
//! the caller through [`RobotController::install_plan`], which validates it); the controller
//! keeps tracking the previous one until then, and holds the pose it first measured until a first
//! plan arrives. Each tick evaluates the message at the sample's own time (swing feet exactly on
//! their curves; foot points converted to the WBC's foot-sphere centres by the message itself).

use hal::safety::{SafetyConfig, SafetyConfigError, SafetyLayer};
use hal::{Hal, RobotState};
use mra_wbc::{MraWbc, WbcError, WbcOutput, WbcReference, WbcSettings, WbcStatus};
use quad_model::{ConfigVector, Model, N_LEGS, TangentVector};
use robot_plan::PlanMessage;

/// Where the WBC's base state comes from: the seam for the state estimator. The firmware's
/// estimator implements it ([`crate::EstimatedState`]), and so does the simulator's ground truth
/// (`sim::walk::GroundTruth`).
pub trait StateSource {
    /// The state `(q, v)` (Pinocchio convention, see the README) at the time of `sample`, given
    /// the plan's contact flags at that time and the tick length `dt_s`; `None` when no usable
    /// estimate exists (the tick then sends nothing and is counted).
    fn estimate(
        &mut self,
        sample: &RobotState,
        contact: &[bool; N_LEGS],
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
    plan: Option<Box<PlanMessage>>,
    hold: Option<WbcReference>,
    weight_n: f64,
    dt_s: f64,
    sample: RobotState,
    estimate: Option<(f64, ConfigVector, TangentVector)>,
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
        let wbc = MraWbc::new(model, wbc_settings).map_err(ControllerError::Wbc)?;
        let safety = SafetyLayer::new(hal, safety).map_err(ControllerError::Safety)?;
        Ok(Self {
            safety,
            state_source,
            wbc,
            plan: None,
            hold: None,
            weight_n: model.total_mass() * model.gravity().norm(),
            dt_s,
            sample: RobotState::default(),
            estimate: None,
            counters: ControllerCounters::default(),
        })
    }

    /// Makes `plan` the one tracked from the next tick on (the previous one is dropped), after
    /// checking it ([`PlanMessage::validate`]); a malformed plan is refused, counted, and the
    /// previous plan stays.
    pub fn install_plan(&mut self, plan: Box<PlanMessage>) -> Result<(), robot_plan::PlanError> {
        match plan.validate() {
            Ok(()) => {
                self.plan = Some(plan);
                Ok(())
            }
            Err(e) => {
                self.counters.rejected_plans += 1;
                Err(e)
            }
        }
    }

    /// One tick: read → estimate → plan sample → WBC → safety → write.
    pub fn tick(&mut self) -> Result<&WbcOutput, TickError> {
        if self.safety.read_state(&mut self.sample).is_err() {
            self.counters.missed_samples += 1;
            return Err(TickError::NoSample);
        }
        let t_s = self.sample.timestamp_ns as f64 * 1e-9;
        let reference = match (&self.plan, &self.hold) {
            (Some(plan), _) => Some(plan.sample(t_s)),
            (None, Some(hold)) => Some(*hold),
            (None, None) => None,
        };
        let contact = reference.map_or([true; N_LEGS], |r| r.contact);
        let Some((q, v)) = self
            .state_source
            .estimate(&self.sample, &contact, self.dt_s)
        else {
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
        if self.plan.is_none() {
            self.counters.ticks_without_plan += 1;
        }
        let out = self.wbc.tick(&q, &v, &reference, self.dt_s);
        let solved = matches!(
            out.diagnostics.status,
            WbcStatus::Ok | WbcStatus::ClfRelaxed
        );
        let command = out.command;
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
        self.counters.ticks += 1;
        Ok(self.wbc.output())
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
