//! The QP backend of the SQP: the stagewise QP of the `ocp_qp` crate, solved by its
//! structure-exploiting interior-point method (Riccati recursion, linear in the horizon) or, for
//! checking and as a fallback, by Clarabel through `ocp_qp::oracle` (general sparse, tens of ms).

use ocp_qp::{OcpError, OcpQp, OcpSettings, OcpSolution, OcpSolver, SolveStatus, StageDims};

pub use ocp_qp::INF;

/// Which solver runs the QPs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QpBackend {
    /// `ocp_qp::OcpSolver` with these settings (the real-time path).
    Ocp(OcpSettings),
    /// Clarabel via `ocp_qp::oracle` (allocates; for checks and comparison).
    Clarabel,
}

impl Default for QpBackend {
    /// `ocp_qp` with a lower initial barrier (`mu0` 10: the payload QP's multipliers are small,
    /// its forces are a few newtons) and 1e-6 tolerances, ample for a real-time iteration whose
    /// linearization error is larger; fewer interior-point iterations than the solver's defaults.
    fn default() -> Self {
        QpBackend::Ocp(OcpSettings {
            mu0: 10.0,
            tol_dual: 1e-6,
            tol_primal: 1e-6,
            tol_comp: 1e-6,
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
}

impl QpWorkspace {
    /// Allocates everything for `dims`.
    pub fn new(dims: &[StageDims], backend: QpBackend) -> Result<Self, OcpError> {
        let solver = match backend {
            QpBackend::Ocp(settings) => Some(OcpSolver::new(dims, settings)?),
            QpBackend::Clarabel => None,
        };
        Ok(Self {
            qp: OcpQp::new(dims)?,
            solution: OcpSolution::new(dims),
            solver,
            backend,
        })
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
                let status = match info.status {
                    SolveStatus::Solved => QpStatus::Solved,
                    SolveStatus::MaxIterations => QpStatus::MaxIterations,
                    SolveStatus::Infeasible => QpStatus::Infeasible,
                    _ => QpStatus::NumericalError,
                };
                (status, info.iterations)
            }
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
