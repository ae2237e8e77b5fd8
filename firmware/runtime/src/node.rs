//! The firmware node: one robot's [`RobotController`] behind the process link — plans in
//! ([`FirmwareNode::on_plan`]), supervision of the planner (safe stand, then damping), the
//! state and diagnostics messages out — independent of how it is driven (the binary's 800 Hz
//! loop in [`crate::run`], or a test's lockstep).
//!
//! Safety across processes, every tick ([`FirmwareNode::tick`]):
//! - a plan is accepted only if its header and body check ([`RobotPlanMsg::check`]: version,
//!   robot, NaN/limits, node times, sequence increasing, state time not going back); anything
//!   else is rejected and counted, and the previous plan stays;
//! - tracking a plan whose state is older than `max_plan_age_s`, or past its last node, or
//!   with the planner's node reported dead, takes the robot to the safe stand
//!   ([`RobotController::stand`]: finish the swings in progress, then stand);
//! - `stand_s` after that, every motor goes to damping (latched until restart), and so does a
//!   firmware that never got a first plan within `first_plan_timeout_s`;
//! - a fault the safety layer latched (it then sends only damping) puts the node in damping
//!   too, so that the mode it reports is what the motors do.
//!
//! Nothing here allocates after [`FirmwareNode::new`], and nothing panics on input.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use hal::Hal;
use robot_messages::{DiagnosticsMsg, FirmwareMode, Header, RobotPlanMsg, RobotStateMsg};

use crate::config::SupervisionConfig;
use crate::{EstimatedState, RobotController, Tracking};

/// One robot's firmware between its controller and the process link (see the module docs).
pub struct FirmwareNode<H: Hal> {
    controller: RobotController<H, EstimatedState>,
    robot: u32,
    supervision: SupervisionConfig,
    previous: Option<(u64, f64)>,
    mode: FirmwareMode,
    first_sample_s: Option<f64>,
    stand_since_s: f64,
    planner_dead: Arc<AtomicBool>,
    diagnostics: DiagnosticsMsg,
    state_sequence: u64,
    diagnostics_sequence: u64,
    plan_sequence: u64,
}

impl<H: Hal> FirmwareNode<H> {
    /// The node of robot `robot` around `controller`; `planner_dead` is raised by whoever
    /// watches the planner's iceoryx2 node (the firmware's non-real-time thread).
    pub fn new(
        controller: RobotController<H, EstimatedState>,
        robot: u32,
        supervision: SupervisionConfig,
        planner_dead: Arc<AtomicBool>,
    ) -> Self {
        FirmwareNode {
            controller,
            robot,
            supervision,
            previous: None,
            mode: FirmwareMode::WaitingForPlan,
            first_sample_s: None,
            stand_since_s: 0.0,
            planner_dead,
            diagnostics: DiagnosticsMsg::default(),
            state_sequence: 0,
            diagnostics_sequence: 0,
            plan_sequence: 0,
        }
    }

    /// A received plan, at `now_ns` (`CLOCK_MONOTONIC`): checked, then installed or rejected
    /// and counted. Returns whether it was accepted.
    pub fn on_plan(&mut self, msg: &RobotPlanMsg, now_ns: u64) -> bool {
        let accepted = msg.check(self.robot, self.previous).is_ok()
            && self.controller.install_plan_from(&msg.plan).is_ok();
        if !accepted {
            // A plan the controller refused is counted there; one refused here, by both.
            self.diagnostics.plans_rejected += 1;
            return false;
        }
        self.previous = Some((msg.header.sequence, msg.plan.t_state_s));
        self.plan_sequence = msg.header.sequence;
        self.diagnostics.plans_accepted += 1;
        self.diagnostics.plan_latency_last_ns = now_ns.saturating_sub(msg.header.stamp_ns);
        if self.controller.tracking() == Tracking::Plan {
            self.mode = FirmwareMode::Tracking;
        }
        true
    }

    /// Supervision, then one controller tick. Returns whether the tick sent a command.
    pub fn tick(&mut self) -> bool {
        self.supervise();
        let sent = match self.controller.tick() {
            Ok(_) => true,
            // Keep the link talking (a Unitree MCU and `sim serve` answer commands).
            Err(_) => self.controller.resend_last_command(),
        };
        let c = self.controller.counters();
        let d = &mut self.diagnostics;
        d.ticks += 1;
        d.missed_samples = c.missed_samples;
        d.degraded_wbc_ticks = c.degraded_wbc_ticks;
        d.damped_commands = self.controller.safety().counters().damped_commands;
        d.safety_faults = u32::from(self.controller.safety().faults().0);
        d.mode = self.mode as u32;
        if self.first_sample_s.is_none() && self.controller.counters().ticks > 0 {
            self.first_sample_s = Some(self.sample_time_s());
        }
        sent
    }

    fn sample_time_s(&self) -> f64 {
        self.controller.sample().timestamp_ns as f64 * 1e-9
    }

    fn supervise(&mut self) {
        let t_s = self.sample_time_s();
        let s = &self.supervision;
        if self.mode != FirmwareMode::Damping && !self.controller.safety().faults().is_empty() {
            // The safety layer sends nothing but damping from a latched fault on: the node says
            // so (in its state and diagnostics) rather than claim to track or stand.
            self.controller.damp(s.damping_kd);
            self.mode = FirmwareMode::Damping;
            return;
        }
        match self.mode {
            FirmwareMode::WaitingForPlan => {
                if let Some(t0) = self.first_sample_s
                    && t_s - t0 > s.first_plan_timeout_s
                {
                    self.controller.damp(s.damping_kd);
                    self.mode = FirmwareMode::Damping;
                }
            }
            FirmwareMode::Tracking => {
                let plan = self.controller.plan();
                let stale = t_s - plan.t_state_s > s.max_plan_age_s
                    || t_s > plan.nodes().last().map_or(f64::NEG_INFINITY, |n| n.t_s);
                if stale || self.planner_dead.load(Ordering::Relaxed) {
                    self.controller.stand();
                    self.mode = FirmwareMode::SafeStand;
                    self.stand_since_s = t_s;
                    self.diagnostics.safe_stand_entries += 1;
                }
            }
            FirmwareMode::SafeStand => {
                if self.controller.tracking() == Tracking::Plan {
                    // A fresh plan arrived (accepted by `on_plan`).
                    self.mode = FirmwareMode::Tracking;
                } else if t_s - self.stand_since_s > s.stand_s {
                    self.controller.damp(s.damping_kd);
                    self.mode = FirmwareMode::Damping;
                }
            }
            FirmwareMode::Damping => {}
        }
    }

    /// Records a wake-up's lateness and whether the loop overran (diagnostics).
    pub fn record_timing(&mut self, late_ns: u64, tick_ns: u64, overran: bool) {
        let d = &mut self.diagnostics;
        d.wakeup_late_max_ns = d.wakeup_late_max_ns.max(late_ns);
        d.tick_max_ns = d.tick_max_ns.max(tick_ns);
        d.overruns += u64::from(overran);
    }

    /// The state message of the last tick (`None` before a first estimate).
    pub fn state_message(&mut self, now_ns: u64) -> Option<RobotStateMsg> {
        let (t_s, q, v) = *self.controller.last_estimate()?;
        self.state_sequence += 1;
        let sample = self.controller.sample();
        let mut msg = RobotStateMsg::ZERO;
        msg.header = Header::new(self.robot, self.state_sequence, now_ns);
        msg.t_s = t_s;
        msg.q.copy_from_slice(q.as_slice());
        msg.v.copy_from_slice(v.as_slice());
        for (out, m) in msg.tau_j_nm.iter_mut().zip(sample.motors.iter()) {
            *out = f64::from(m.tau_est);
        }
        msg.tick = self.diagnostics.ticks;
        msg.mode = self.mode as u32;
        msg.plan_sequence = self.plan_sequence as u32;
        Some(msg)
    }

    /// The diagnostics message now.
    pub fn diagnostics_message(&mut self, now_ns: u64) -> DiagnosticsMsg {
        self.diagnostics_sequence += 1;
        let mut d = self.diagnostics;
        d.header = Header::new(self.robot, self.diagnostics_sequence, now_ns);
        d
    }

    /// Every motor in damping with gain `kd` (N·m·s/rad) from the next tick on; latched.
    pub fn damp(&mut self, kd: f32) {
        self.controller.damp(kd);
        self.mode = FirmwareMode::Damping;
    }

    /// What the firmware is doing.
    pub fn mode(&self) -> FirmwareMode {
        self.mode
    }

    /// The counters so far (header unset).
    pub fn diagnostics(&self) -> &DiagnosticsMsg {
        &self.diagnostics
    }

    /// The controller.
    pub fn controller(&self) -> &RobotController<H, EstimatedState> {
        &self.controller
    }
}
