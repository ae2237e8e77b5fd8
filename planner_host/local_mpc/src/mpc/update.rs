//! The real-time iteration: one SQP step per update (grid, guess, QP, one solve, checks, step)
//! and the report of what it did.

use ocp_qp::{SolveInfo, SolveStatus};

use super::LocalMpc;
use crate::contact::ContactPlan;
use crate::dynamics::StateVector;
use crate::target::RobotTarget;

// The largest |t_now| an update accepts is the planners' one bound on their clock, defined with
// the global MPC (which this crate builds on) so that both MPCs refuse the same times.
pub use global_mpc::MAX_T_NOW_S;

/// Outcome of one update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UpdateStatus {
    /// The QP was solved and the step applied: a new plan is available.
    Solved,
    /// The QP solver did not report success; the previous plan is kept.
    QpFailed(SolveStatus),
    /// The step (or the plan it gives) holds a NaN or infinity; the previous plan is kept.
    NonFinite,
    /// The step exceeded [`LocalMpcSettings::max_step`]; the previous plan is kept.
    Diverged,
    /// The measured state, the time (non-finite, beyond [`MAX_T_NOW_S`], or earlier than the
    /// previous update's), the target or the contact plan was not usable; nothing changed.
    InvalidInput(&'static str),
}

/// What one update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateInfo {
    /// Outcome.
    pub status: UpdateStatus,
    /// The QP solver's report (absent when the QP was not solved at all).
    pub qp: Option<SolveInfo>,
    /// Largest component of the SQP state step.
    pub step_inf_norm: f64,
    /// Largest dynamics defect of the linearization point (multiple-shooting gaps).
    pub defect_inf_norm: f64,
    /// Wall time spent linearizing and writing the QP, s.
    pub build_s: f64,
    /// Wall time spent in the QP solver, s.
    pub solve_s: f64,
    /// Swings landing inside the horizon that no interval midpoint falls in: the grid is too
    /// coarse for the gait there, so the MPC keeps that foot on the ground (see
    /// [`LocalMpcSettings::intervals`]). Zero with the default grid and a trot's swings.
    pub unresolved_swings: usize,
}

impl LocalMpc {
    /// One real-time iteration at time `t_now_s` from the measured state `x_measured`, following
    /// `target(t)` (the robot's share of the payload plan, see [`crate::target`]) with the given
    /// contact plan. On success the new plan is in [`LocalMpc::plan`].
    pub fn update(
        &mut self,
        t_now_s: f64,
        x_measured: &StateVector,
        target: &dyn Fn(f64) -> RobotTarget,
        contacts: &ContactPlan,
    ) -> UpdateInfo {
        let invalid = |why| UpdateInfo {
            status: UpdateStatus::InvalidInput(why),
            qp: None,
            step_inf_norm: 0.0,
            defect_inf_norm: 0.0,
            build_s: 0.0,
            solve_s: 0.0,
            unresolved_swings: 0,
        };
        if !t_now_s.is_finite() || !x_measured.iter().all(|v| v.is_finite()) {
            return invalid("measured state or time not finite");
        }
        if t_now_s.abs() > MAX_T_NOW_S {
            return invalid("t_now_s beyond MAX_T_NOW_S (a clock in ns passed as s?)");
        }
        if self.last_t_now_s.is_some_and(|last| t_now_s < last) {
            return invalid("t_now_s earlier than the previous update's (reset() to restart time)");
        }
        if contacts.validate().is_err() {
            return invalid("contact plan malformed");
        }
        // A plan handed over by `set_plan` is indexed per node when shifted: check its shape.
        if self.plan.as_ref().is_some_and(|p| !p.is_well_formed()) {
            return invalid("previous plan malformed (reset() to start from the target)");
        }
        // 1. Grid, modes, targets.
        if let Err(why) = self.lay_grid(t_now_s, x_measured, target, contacts) {
            return invalid(why);
        }
        self.last_t_now_s = Some(t_now_s);
        let n = self.settings.intervals;
        let t_build = std::time::Instant::now();
        // 2. Guess: the shifted previous plan, or the target with the measured joints.
        self.initialize_guess(x_measured);
        // 3. Linearize and write the QP.
        let defect = self.build_qp(contacts);
        // 4. Solve once, check, apply.
        // The linearization point already holds the previous step (that is the RTI warm
        // start), so the QP's primal guess is zero. The QP itself starts cold with the default
        // solver settings; with `WarmStart::PrimalDual` the previous inequality multipliers and
        // slacks (same stage layout) left in `solution` are reused.
        for v in self.solution.x.iter_mut().chain(self.solution.u.iter_mut()) {
            v.fill(0.0);
        }
        let build_s = t_build.elapsed().as_secs_f64();
        let t_solve = std::time::Instant::now();
        let info = self.solver.solve(&self.qp, &mut self.solution);
        let solve_s = t_solve.elapsed().as_secs_f64();
        let mut out = UpdateInfo {
            status: UpdateStatus::Solved,
            qp: Some(info),
            step_inf_norm: 0.0,
            defect_inf_norm: defect,
            build_s,
            solve_s,
            unresolved_swings: self.unresolved_swings(contacts),
        };
        if info.status != SolveStatus::Solved {
            out.status = UpdateStatus::QpFailed(info.status);
            return out;
        }
        let mut step_norm: f64 = 0.0;
        for k in 0..=n {
            for v in self.solution.x[k].iter() {
                step_norm = if v.is_finite() {
                    step_norm.max(v.abs())
                } else {
                    f64::INFINITY
                };
            }
            // Inputs are bounded by the QP itself (force box and cones, joint speed limits);
            // only their finiteness is checked.
            if k < n && !self.solution.u[k].iter().all(|v| v.is_finite()) {
                step_norm = f64::INFINITY;
            }
        }
        out.step_inf_norm = step_norm;
        if !step_norm.is_finite() {
            out.status = UpdateStatus::NonFinite;
            return out;
        }
        if step_norm > self.settings.max_step {
            out.status = UpdateStatus::Diverged;
            return out;
        }
        let plan = self.apply_step(contacts);
        match plan {
            Some(p) => self.plan = Some(p),
            None => out.status = UpdateStatus::NonFinite,
        }
        out
    }
}
