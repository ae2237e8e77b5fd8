//! The QP backend of the SQP: the stagewise QP of the `ocp_qp` crate, solved by its
//! structure-exploiting interior-point method (Riccati recursion, linear in the horizon) or, for
//! checking and as a fallback, by Clarabel through `ocp_qp::oracle` (general sparse, tens of ms).

use ocp_qp::{
    OcpError, OcpQp, OcpSettings, OcpSolution, OcpSolver, SolveStatus, StageDims, WarmStart,
};

pub use ocp_qp::INF;

/// Which solver runs the QPs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QpBackend {
    /// `ocp_qp::OcpSolver` with these settings (the real-time path).
    Ocp(OcpSettings),
    /// Clarabel via `ocp_qp::oracle` (allocates; for checks and comparison; feature `clarabel`).
    #[cfg(feature = "clarabel")]
    Clarabel,
}

impl Default for QpBackend {
    /// `ocp_qp` warm started with the last QP's multipliers ([`WarmStart::PrimalDual`], see
    /// [`QpWorkspace::prepare_warm_start`]) floored at 1e-3 (the barrier rows' slacks are
    /// millimetres to metres: 1e-2 kept too many of them far from the boundary), a lower initial
    /// barrier for the rows without multipliers (`mu0` 10: the payload QP's multipliers are
    /// small, its forces a few newtons) and 1e-5 tolerances, ample for a real-time iteration
    /// whose linearization error is larger (the plans move by a fraction of a millimetre against
    /// 1e-6). On the bench's course this takes about 2.6 interior-point iterations per update,
    /// against 3.2 at 1e-6 and 7.4 solving every QP cold (mu0 100 gave the same count: with
    /// multipliers carried over it only seeds rows that had none).
    fn default() -> Self {
        QpBackend::Ocp(OcpSettings {
            mu0: 10.0,
            tol_dual: 1e-5,
            tol_primal: 1e-5,
            tol_comp: 1e-5,
            warm_start: WarmStart::PrimalDual,
            warm_start_floor: 1e-3,
            ..OcpSettings::default()
        })
    }
}

/// Outcome of one QP solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// Converged to the requested accuracy.
    Solved,
    /// Iteration limit reached (the iterate is still used, and counted in the report).
    MaxIterations,
    /// Primal infeasible: the linearized constraints cannot all hold.
    Infeasible,
    /// Numerical trouble, an unbounded problem or a malformed QP.
    NumericalError,
}

/// Stage sizes of the payload QP: `horizon + 1` stages of 12 error states, 6 inputs (none at the
/// terminal) and `ng` general rows.
pub fn stage_dims(horizon: usize, nx: usize, nu: usize, ng: usize) -> Vec<StageDims> {
    (0..=horizon)
        .map(|k| StageDims::new(nx, if k < horizon { nu } else { 0 }, ng))
        .collect()
}

/// The QP, the chosen solver and its solution buffers, all sized once.
pub struct QpWorkspace {
    /// The problem data, overwritten every SQP iteration.
    pub qp: OcpQp,
    /// The solution (`x[k]` = δx_k, `u[k]` = δu_k).
    pub solution: OcpSolution,
    solver: Option<OcpSolver>,
    backend: QpBackend,
    /// `solution` holds multipliers and slacks of a QP solved by `ocp_qp` (the warm start).
    duals_valid: bool,
}

impl QpWorkspace {
    /// Allocates everything for `dims`.
    pub fn new(dims: &[StageDims], backend: QpBackend) -> Result<Self, OcpError> {
        let solver = match backend {
            QpBackend::Ocp(settings) => Some(OcpSolver::new(dims, settings)?),
            #[cfg(feature = "clarabel")]
            QpBackend::Clarabel => None,
        };
        Ok(Self {
            qp: OcpQp::new(dims)?,
            solution: OcpSolution::new(dims),
            solver,
            backend,
            duals_valid: false,
        })
    }

    /// Forgets the multipliers of the last solve: the next warm start rebuilds every slack and
    /// multiplier from the QP and `mu0` (after a failed solve, a reset or new obstacles).
    pub fn forget_duals(&mut self) {
        self.duals_valid = false;
    }

    /// Moves the last solution's multipliers `shift_nodes` (≥ 0, any fraction) towards the start
    /// by linear interpolation between stages, the way the MPC resamples its plan for the
    /// elapsed time: the new stage k takes the old solution at `k + shift_nodes`, clamped to the
    /// last input stage; the terminal stage keeps its own (its layout has no input rows). A
    /// shift past the horizon forgets the multipliers instead. No allocation.
    pub fn shift_duals(&mut self, shift_nodes: f64) {
        let sol = &mut self.solution;
        let n = sol.u.len().saturating_sub(1);
        if !(shift_nodes >= 0.0 && shift_nodes < n as f64) {
            self.duals_valid = false;
            return;
        }
        if !self.duals_valid || shift_nodes == 0.0 {
            return;
        }
        // New stage k reads old stages ≥ k only, so ascending k works in place.
        fn resample(v: &mut [nalgebra::DVector<f64>], shift: f64) {
            let last = v.len() - 1;
            for k in 0..v.len() {
                let phi = k as f64 + shift;
                let i0 = (phi.floor() as usize).min(last);
                let f = if i0 < last { phi - i0 as f64 } else { 0.0 };
                if i0 > k {
                    let (head, tail) = v.split_at_mut(i0);
                    head[k].copy_from(&tail[0]);
                }
                if f > 0.0 {
                    // head[k] now holds old stage i0; tail[0] is old stage i0 + 1 (untouched).
                    let (head, tail) = v.split_at_mut(i0 + 1);
                    for (d, &b) in head[k].iter_mut().zip(tail[0].iter()) {
                        *d += f * (b - *d);
                    }
                }
            }
        }
        for v in [&mut sol.lam_lb, &mut sol.lam_ub] {
            resample(&mut v[..n], shift_nodes);
        }
        resample(&mut sol.pi, shift_nodes);
    }

    /// Prepares `solution` as the warm start of the QP just filled in `qp`, which is linearized
    /// at the current plan: the step is zero (states and inputs δ = 0, the plan itself), the
    /// slacks are the constraint margins of the new QP at δ = 0 (so the start is consistent with
    /// the new linearization point, not the old one), the multipliers those of the last solve
    /// (shifted by [`Self::shift_duals`]). Without valid multipliers, slacks and multipliers are
    /// cleared and the solver rebuilds them from `mu0`.
    pub fn prepare_warm_start(&mut self) {
        let valid = self.duals_valid;
        let sol = &mut self.solution;
        for v in sol.x.iter_mut().chain(sol.u.iter_mut()) {
            v.fill(0.0);
        }
        if !valid {
            for v in sol
                .lam_lb
                .iter_mut()
                .chain(sol.lam_ub.iter_mut())
                .chain(sol.t_lb.iter_mut())
                .chain(sol.t_ub.iter_mut())
                .chain(sol.pi.iter_mut())
            {
                v.fill(0.0);
            }
            return;
        }
        for (k, st) in self.qp.stages.iter().enumerate() {
            // Layout [u bounds, x bounds, general rows]; at δ = 0 a lower side's slack is −lb and
            // an upper side's is ub (negative where the new linearization is violated there: the
            // solver floors it, the infeasible-start iteration repairs it).
            let lower = st.lbu.iter().chain(st.lbx.iter()).chain(st.lg.iter());
            for (t, &lb) in sol.t_lb[k].iter_mut().zip(lower) {
                *t = if lb > -INF { -lb } else { 0.0 };
            }
            let upper = st.ubu.iter().chain(st.ubx.iter()).chain(st.ug.iter());
            for (t, &ub) in sol.t_ub[k].iter_mut().zip(upper) {
                *t = if ub < INF { ub } else { 0.0 };
            }
        }
    }

    /// The backend in use.
    pub fn backend(&self) -> QpBackend {
        self.backend
    }

    /// Solves the current QP into `solution`; returns the status and the solver's iterations.
    pub fn solve(&mut self) -> (QpStatus, usize) {
        match self.solver.as_mut() {
            Some(solver) => {
                let info = solver.solve(&self.qp, &mut self.solution);
                // The solver leaves `solution` untouched on failure: its multipliers then belong
                // to an older QP and must not seed the next one.
                self.duals_valid = matches!(
                    info.status,
                    SolveStatus::Solved | SolveStatus::MaxIterations
                );
                let status = match info.status {
                    SolveStatus::Solved => QpStatus::Solved,
                    SolveStatus::MaxIterations => QpStatus::MaxIterations,
                    SolveStatus::Infeasible => QpStatus::Infeasible,
                    _ => QpStatus::NumericalError,
                };
                (status, info.iterations)
            }
            #[cfg(feature = "clarabel")]
            None => {
                let oracle = ocp_qp::oracle::solve_with_clarabel(&self.qp);
                use ocp_qp::oracle::ClarabelStatus as C;
                let status = match oracle.status {
                    C::Solved | C::AlmostSolved => QpStatus::Solved,
                    C::PrimalInfeasible | C::AlmostPrimalInfeasible => QpStatus::Infeasible,
                    C::MaxIterations | C::MaxTime => QpStatus::MaxIterations,
                    _ => QpStatus::NumericalError,
                };
                if matches!(status, QpStatus::Solved | QpStatus::MaxIterations) {
                    for (dst, src) in self.solution.x.iter_mut().zip(&oracle.x) {
                        dst.copy_from(src);
                    }
                    for (dst, src) in self.solution.u.iter_mut().zip(&oracle.u) {
                        if dst.len() == src.len() {
                            dst.copy_from(src);
                        }
                    }
                }
                (status, oracle.iterations as usize)
            }
            // Without the `clarabel` feature every backend is `Ocp`, whose solver `new` always
            // builds; should that ever change, the update reports a failed QP rather than panic.
            #[cfg(not(feature = "clarabel"))]
            None => (QpStatus::NumericalError, 0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A double integrator pushed to x = 1 with |u| ≤ 0.6 and a speed row: both backends agree.
    #[test]
    fn both_backends_agree_on_a_bounded_double_integrator() {
        let n = 10;
        let dims = stage_dims(n, 2, 1, 1);
        let mut results = Vec::new();
        for backend in [QpBackend::default(), QpBackend::Clarabel] {
            let mut ws = QpWorkspace::new(&dims, backend).unwrap();
            let dt = 0.1;
            for k in 0..=n {
                let s = &mut ws.qp.stages[k];
                s.Q[(0, 0)] = 10.0;
                s.q[0] = -10.0;
                if k < n {
                    s.A.copy_from_slice(&[1.0, 0.0, dt, 1.0]);
                    s.B.copy_from_slice(&[0.5 * dt * dt, dt]);
                    s.R[(0, 0)] = 1e-3;
                    s.lbu[0] = -0.6;
                    s.ubu[0] = 0.6;
                }
                s.C[(0, 1)] = 1.0;
                s.ug[0] = 0.25;
            }
            let (status, _) = ws.solve();
            assert_eq!(status, QpStatus::Solved, "{backend:?}");
            assert!((ws.solution.u[0][0] - 0.6).abs() < 1e-5, "full push first");
            assert!(
                ws.solution.x.iter().any(|x| (x[1] - 0.25).abs() < 1e-4),
                "speed limit active"
            );
            results.push(ws.solution.x.clone());
        }
        for (a, b) in results[0].iter().zip(&results[1]) {
            assert!((a - b).norm() < 1e-5);
        }
    }

    /// Multipliers move with the plan: a shift of 1.25 nodes puts old stage k + 1.25 (linear
    /// between k + 1 and k + 2) at stage k, clamps at the last input stage and leaves the
    /// terminal stage alone; a failed or forgotten solve leaves nothing to shift.
    #[test]
    fn duals_are_resampled_in_time_like_the_plan() {
        let n = 6;
        let dims = stage_dims(n, 2, 1, 1);
        let mut ws = QpWorkspace::new(&dims, QpBackend::default()).unwrap();
        ws.duals_valid = true;
        for k in 0..=n {
            ws.solution.lam_lb[k].fill(k as f64);
            ws.solution.lam_ub[k].fill(10.0 * k as f64);
        }
        for k in 0..n {
            ws.solution.pi[k].fill(-(k as f64));
        }
        ws.shift_duals(1.25);
        for k in 0..n {
            let want = (k as f64 + 1.25).min((n - 1) as f64);
            assert!((ws.solution.lam_lb[k][0] - want).abs() < 1e-12, "stage {k}");
            assert!(
                (ws.solution.lam_ub[k][2] - 10.0 * want).abs() < 1e-12,
                "stage {k}"
            );
            assert!((ws.solution.pi[k][1] + want).abs() < 1e-12, "stage {k}");
        }
        assert_eq!(ws.solution.lam_lb[n][0], n as f64, "terminal kept");
        // A shift beyond the horizon forgets, and then prepare_warm_start clears the duals.
        ws.shift_duals(n as f64 + 0.5);
        ws.prepare_warm_start();
        assert!(
            ws.solution
                .lam_lb
                .iter()
                .all(|v| v.iter().all(|&l| l == 0.0))
        );
    }

    /// The warm start is the zero step with the new QP's margins as slacks.
    #[test]
    fn warm_start_is_the_zero_step_at_the_new_linearization() {
        let dims = stage_dims(2, 1, 1, 1);
        let mut ws = QpWorkspace::new(&dims, QpBackend::default()).unwrap();
        ws.duals_valid = true;
        ws.solution.x[1][0] = 3.0;
        ws.solution.u[0][0] = -1.0;
        let st = &mut ws.qp.stages[1];
        st.lbu[0] = -0.5;
        st.ubu[0] = 2.0;
        st.lg[0] = 0.25; // violated at the zero step: slack −0.25, floored by the solver
        ws.prepare_warm_start();
        assert_eq!(ws.solution.x[1][0], 0.0);
        assert_eq!(ws.solution.u[0][0], 0.0);
        // Layout [u bounds, x bounds, general rows].
        assert_eq!(ws.solution.t_lb[1][0], 0.5);
        assert_eq!(ws.solution.t_ub[1][0], 2.0);
        assert_eq!(ws.solution.t_lb[1][2], -0.25);
        assert_eq!(ws.solution.t_ub[1][2], 0.0, "infinite side");
    }

    #[test]
    fn infeasible_constraints_are_reported_by_both_backends() {
        let dims = stage_dims(3, 1, 1, 1);
        for backend in [QpBackend::default(), QpBackend::Clarabel] {
            let mut ws = QpWorkspace::new(&dims, backend).unwrap();
            for k in 0..3 {
                let s = &mut ws.qp.stages[k];
                s.A[(0, 0)] = 1.0;
                s.B[(0, 0)] = 1.0;
                s.R[(0, 0)] = 1.0;
                s.lbu[0] = -0.1;
                s.ubu[0] = 0.1;
            }
            // x_1 ≥ 5 is out of reach from x0 = 0 with |u| ≤ 0.1.
            ws.qp.stages[1].C[(0, 0)] = 1.0;
            ws.qp.stages[1].lg[0] = 5.0;
            assert_eq!(ws.solve().0, QpStatus::Infeasible, "{backend:?}");
        }
    }
}
