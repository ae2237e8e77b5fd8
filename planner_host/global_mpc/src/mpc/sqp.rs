//! The SQP with real-time iteration: one update linearizes around the (shifted) plan, fills the
//! error-state QP and applies its step, `sqp_iterations` times; and the QP's rows that every stage
//! has whatever the obstacles: the tracking cost, the linearized dynamics and the input bounds.

use super::{
    BarrierForm, ConstraintId, GlobalMpc, MAX_T_NOW_S, MpcStatus, PlanRejection, UpdateReport,
    Violation,
};
use crate::dynamics::{self, ErrorState, NU, difference, retract};
use crate::qp::{INF, QpStatus};
use crate::reference::{TerrainHeight, build_reference_along};
use crate::team::PayloadState;

impl GlobalMpc {
    /// One MPC update at time `t_s` from the measured payload state `x0`, over the terrain
    /// `terrain`.
    pub fn update(
        &mut self,
        t_s: f64,
        x0: &PayloadState,
        terrain: &dyn TerrainHeight,
    ) -> UpdateReport {
        let mut report = UpdateReport {
            status: MpcStatus::Solved,
            sqp_iterations: 0,
            qp_iterations: 0,
            qp_max_iterations: 0,
            step_norm: 0.0,
            violations: Vec::new(),
            plan_accepted: false,
            rejection: None,
            route: crate::route::RouteStatus::Direct,
            stalled: false,
        };
        // A non-finite target would turn the whole reference (which `reference()` exposes) into
        // NaN and only surface later as a numerical QP failure.
        let target_finite = self
            .target
            .is_none_or(|t| t.position_xy.iter().all(|v| v.is_finite()) && t.yaw_rad.is_finite());
        let invalid = if !t_s.is_finite() || !x0.is_finite() || !target_finite {
            Some("time, measured state or target not finite")
        } else if t_s.abs() > MAX_T_NOW_S {
            // Node times t + k·dt would all round to one value (see MAX_T_NOW_S).
            Some("t_s beyond MAX_T_NOW_S (a clock in ns passed as s?)")
        } else if self.has_plan && t_s < self.plan.t0_s {
            // Time going back behind the plan's start is a broken clock or a replay, not a
            // reason to drop the plan and start from rest as if nothing had happened.
            Some("t_s earlier than the plan's start (reset() to restart time)")
        } else {
            None
        };
        if let Some(why) = invalid {
            report.status = MpcStatus::InvalidInput(why);
            report.rejection = Some(PlanRejection::InvalidInput);
            return report;
        }
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        self.warm_start(t_s, x0);
        let target = self.target.unwrap_or(crate::reference::Target {
            position_xy: x0.p.xy(),
            yaw_rad: crate::reference::yaw_of(&x0.q),
        });
        // The reference follows the route around what the team can neither pass under nor
        // over (or holds the pose when there is no way), not the straight line into it.
        let (target, stalled) = self.update_route(t_s, x0, &target, terrain);
        report.route = self.route.status;
        report.stalled = stalled;
        // A team with no way to its goal stops where it is: no pull towards where it was due.
        let anchored = if self.route.status == crate::route::RouteStatus::Unreachable {
            *x0
        } else {
            self.reference_start(t_s, x0)
        };
        build_reference_along(
            &anchored,
            &self.route.via,
            &target,
            terrain,
            &self.geometry,
            &self.settings.reference,
            dt,
            &mut self.x_ref,
        );
        self.x_ref_t0_s = Some(t_s);

        // The start itself: a measured state inside a barrier cannot be planned away by hard rows.
        let start_violations = self.barrier_violations_at(0, x0);
        let start_infeasible = !start_violations.is_empty();
        if start_infeasible {
            report.violations.extend(start_violations);
            if self.settings.barrier == BarrierForm::Hard {
                report.status = MpcStatus::InfeasibleStart;
                report.rejection = Some(PlanRejection::InfeasibleStart);
                self.publish_fallback(t_s, x0);
                return report;
            }
        }

        // The QP's multipliers follow the plan in time (resampled for the elapsed time, like the
        // plan itself), so they match the nodes of the new linearization.
        self.ws.shift_duals((t_s - self.qp_t0_s) / dt);
        self.qp_t0_s = t_s;
        for _ in 0..self.settings.sqp_iterations {
            self.linearize(terrain);
            self.fill_qp(terrain);
            // Every QP is linearized at the current plan, so its warm start is the zero step
            // with the new QP's margins as slacks and the last QP's multipliers.
            self.ws.prepare_warm_start();
            let (status, iterations) = self.ws.solve();
            report.sqp_iterations += 1;
            report.qp_iterations += iterations;
            match status {
                QpStatus::Solved => {}
                // Real-time iteration: a capped interior-point iterate is still a step; counted.
                QpStatus::MaxIterations => report.qp_max_iterations += 1,
                _ => {
                    report.status = MpcStatus::QpFailed(status);
                    break;
                }
            }
            // Check the whole step before applying any of it: a non-finite number must never
            // reach the plan (amax would silently skip a NaN).
            let finite = self
                .ws
                .solution
                .x
                .iter()
                .chain(self.ws.solution.u.iter())
                .all(|v| v.iter().all(|e| e.is_finite()));
            if !finite {
                report.status = MpcStatus::QpFailed(QpStatus::NumericalError);
                // Nor may its multipliers seed the next QP.
                self.ws.forget_duals();
                break;
            }
            let mut step = 0.0f64;
            let mut dx = ErrorState::zeros();
            for k in 0..=n {
                dx.copy_from(&self.ws.solution.x[k]);
                step = step.max(dx.amax());
                self.x_bar[k] = retract(&self.x_bar[k], &dx);
            }
            for k in 0..n {
                let du = &self.ws.solution.u[k];
                step = step.max(du.amax());
                for i in 0..NU {
                    self.u_bar[k][i] += du[i];
                }
            }
            report.step_norm = step;
            if step < self.settings.step_tolerance {
                break;
            }
        }
        // Node 0 is the measurement (the QP keeps δx_0 = 0, this removes round-off).
        self.x_bar[0] = *x0;
        if let MpcStatus::QpFailed(status) = report.status {
            self.reject(t_s, x0, PlanRejection::QpFailed(status), &mut report);
            return report;
        }
        let finite = self.x_bar.iter().all(PayloadState::is_finite)
            && self.u_bar.iter().all(|u| u.iter().all(|v| v.is_finite()));
        if !finite {
            self.reject(t_s, x0, PlanRejection::NonFinite, &mut report);
            return report;
        }
        let found = self.check_plan(terrain);
        if start_infeasible {
            report.status = MpcStatus::InfeasibleStart;
        } else if !found.is_empty() {
            report.status = MpcStatus::ConstraintViolation;
        }
        report.violations.extend(found);
        match self.gross_violation(&report.violations) {
            Some(why) => self.reject(t_s, x0, why, &mut report),
            None => {
                self.publish_accepted(t_s);
                report.plan_accepted = true;
            }
        }
        report
    }

    /// The first violation that makes a plan meaningless: a dynamics defect above
    /// `reject_defect_max` or an input outside its bounds by more than `reject_input_excess` of
    /// its range. Barrier and height violations are reported, not rejected: the QP's hard rows
    /// keep them at linearization-error size, and the last plan would be no safer.
    /// Where this update's reference starts: the measured state, its x-y moved to where the
    /// previous reference was due now, if that is within [`GlobalMpcSettings::reference_lead_m`]
    /// of the measured x-y (else that far towards it).
    ///
    /// Why: a reference restarted at the measured position every update has no memory of where
    /// the team should be by now, so only the weak velocity cost holds the team to the speed
    /// limit. In closed loop the local planners walk a few centimetres per second faster than the
    /// velocity they are given; with every update forgiving the position they gained, a team
    /// asked for 0.2 m/s walked 0.28 m/s. Anchored in time, a team that runs ahead has the
    /// reference behind it and is pulled back; the lead bounds how far a team that is held up
    /// (at an obstacle, on a stall) is pulled on.
    ///
    /// [`GlobalMpcSettings::reference_lead_m`]: super::GlobalMpcSettings::reference_lead_m
    pub(super) fn reference_start(&self, t_s: f64, x0: &PayloadState) -> PayloadState {
        let lead = self.settings.reference_lead_m;
        let Some(t0) = self.x_ref_t0_s.filter(|_| lead > 0.0) else {
            return *x0;
        };
        let dt = self.settings.dt_s;
        let s = ((t_s - t0) / dt).max(0.0);
        let k = (s.floor() as usize).min(self.x_ref.len().saturating_sub(2));
        let alpha = (s - k as f64).clamp(0.0, 1.0);
        let Some(next) = self.x_ref.get(k + 1) else {
            return *x0;
        };
        let due = self.x_ref[k].p.xy().lerp(&next.p.xy(), alpha);
        let gap = due - x0.p.xy();
        let gap = if gap.norm() > lead {
            gap * (lead / gap.norm())
        } else {
            gap
        };
        let mut start = *x0;
        start.p.x += gap.x;
        start.p.y += gap.y;
        start
    }

    fn gross_violation(&self, violations: &[Violation]) -> Option<PlanRejection> {
        let s = &self.settings;
        violations.iter().find_map(|v| match v.constraint {
            ConstraintId::Dynamics if -v.value > s.reject_defect_max => {
                Some(PlanRejection::DynamicsDefect {
                    node: v.node,
                    defect: -v.value,
                })
            }
            ConstraintId::Input { index }
                if -v.value > s.reject_input_excess * (s.u_max[index] - s.u_min[index]) =>
            {
                Some(PlanRejection::InputBounds {
                    node: v.node,
                    index,
                    excess: -v.value,
                })
            }
            _ => None,
        })
    }

    /// Drops this update's plan: the fallback is published and the failed QP's multipliers are
    /// forgotten (they belong to a problem whose step was thrown away).
    fn reject(
        &mut self,
        t_s: f64,
        x0: &PayloadState,
        why: PlanRejection,
        report: &mut UpdateReport,
    ) {
        report.plan_accepted = false;
        report.rejection = Some(why);
        self.ws.forget_duals();
        self.publish_fallback(t_s, x0);
    }

    /// Dynamics Jacobians and multiple-shooting defects on every interval, then the obstacle
    /// barriers at every node.
    fn linearize(&mut self, terrain: &dyn TerrainHeight) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        for k in 0..n {
            dynamics::step_jacobians(
                &self.inertia,
                &self.inertia_inv,
                &self.x_bar[k],
                dt,
                &mut self.a_k[k],
                &mut self.b_k[k],
            );
            let next = dynamics::step(
                &self.inertia,
                &self.inertia_inv,
                &self.x_bar[k],
                &self.u_bar[k],
                dt,
            );
            self.defect[k] = difference(&next, &self.x_bar[k + 1]);
        }
        self.choose_faces(terrain);
        self.linearize_barriers();
    }

    /// The QP of one SQP iteration, stage by stage: cost, dynamics and input bounds here, then
    /// the barrier and robot-height rows.
    fn fill_qp(&mut self, terrain: &dyn TerrainHeight) {
        let n = self.settings.horizon_nodes;
        self.ws.qp.x0.fill(0.0);
        for k in 0..=n {
            self.fill_cost_and_dynamics(k);
            let st = &mut self.ws.qp.stages[k];
            st.C.fill(0.0);
            st.D.fill(0.0);
            st.lg.fill(f64::NEG_INFINITY);
            st.ug.fill(f64::INFINITY);
            self.fill_barrier_rows(k);
            self.fill_height_rows(k, terrain);
            // The solver reads ±INF as absent; keep NaN out of it whatever the inputs were.
            let st = &mut self.ws.qp.stages[k];
            for v in st.lg.iter_mut().chain(st.ug.iter_mut()) {
                if v.is_nan() {
                    *v = 0.0;
                }
                *v = v.clamp(-INF, INF);
            }
        }
    }

    /// Stage `k`'s tracking cost of `x ⊖ x_ref` and `u`, and (before the terminal node) its
    /// linearized dynamics and input bounds, all in the step from `(x̄_k, ū_k)`.
    fn fill_cost_and_dynamics(&mut self, k: usize) {
        let terminal = k == self.settings.horizon_nodes;
        let s = &self.settings;
        let st = &mut self.ws.qp.stages[k];
        let w = if terminal { &s.qf_weight } else { &s.q_weight };
        let err = difference(&self.x_bar[k], &self.x_ref[k]);
        st.Q.copy_from(w);
        st.q.copy_from(&(w * err));
        if !terminal {
            st.A.copy_from(&self.a_k[k]);
            st.B.copy_from(&self.b_k[k]);
            st.b.copy_from(&self.defect[k]);
            st.R.copy_from(&s.r_weight);
            st.r.copy_from(&(s.r_weight * self.u_bar[k]));
            for i in 0..NU {
                st.lbu[i] = s.u_min[i] - self.u_bar[k][i];
                st.ubu[i] = s.u_max[i] - self.u_bar[k][i];
            }
        }
    }
}
