//! The stagewise QP of one SQP iteration and the solver behind it.
//!
//! The data layout is the `ocp_qp` contract (HPIPM naming, stage k holds the dynamics leaving it),
//! so the same stages feed the structure-exploiting solver and Clarabel. [`solve_clarabel`] is the
//! general sparse interior-point path: the oracle in tests and the fallback backend.
#![allow(non_snake_case)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// Bounds of this magnitude or more count as infinite (the row is dropped).
pub const INF: f64 = 1e20;

/// One stage: cost `½xᵀQx + uᵀSx + ½uᵀRu + qᵀx + rᵀu`, dynamics `x⁺ = Ax + Bu + b`,
/// bounds `lbu ≤ u ≤ ubu`, `lg ≤ Cx + Du ≤ ug` (`lbx/ubx` of the contract are unused here).
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    /// Dynamics state matrix.
    pub A: DMatrix<f64>,
    /// Dynamics input matrix.
    pub B: DMatrix<f64>,
    /// Dynamics offset.
    pub b: DVector<f64>,
    /// State Hessian (symmetric).
    pub Q: DMatrix<f64>,
    /// Cross term (`uᵀSx`).
    pub S: DMatrix<f64>,
    /// Input Hessian (symmetric).
    pub R: DMatrix<f64>,
    /// State gradient.
    pub q: DVector<f64>,
    /// Input gradient.
    pub r: DVector<f64>,
    /// General-constraint state matrix.
    pub C: DMatrix<f64>,
    /// General-constraint input matrix.
    pub D: DMatrix<f64>,
    /// General-constraint lower bound.
    pub lg: DVector<f64>,
    /// General-constraint upper bound.
    pub ug: DVector<f64>,
    /// Input lower bound.
    pub lbu: DVector<f64>,
    /// Input upper bound.
    pub ubu: DVector<f64>,
}

impl Stage {
    /// Zero data, infinite bounds.
    pub fn zeros(nx: usize, nu: usize, ng: usize, nx_next: usize) -> Self {
        Self {
            A: DMatrix::zeros(nx_next, nx),
            B: DMatrix::zeros(nx_next, nu),
            b: DVector::zeros(nx_next),
            Q: DMatrix::zeros(nx, nx),
            S: DMatrix::zeros(nu, nx),
            R: DMatrix::zeros(nu, nu),
            q: DVector::zeros(nx),
            r: DVector::zeros(nu),
            C: DMatrix::zeros(ng, nx),
            D: DMatrix::zeros(ng, nu),
            lg: DVector::from_element(ng, f64::NEG_INFINITY),
            ug: DVector::from_element(ng, f64::INFINITY),
            lbu: DVector::from_element(nu, f64::NEG_INFINITY),
            ubu: DVector::from_element(nu, f64::INFINITY),
        }
    }
}

/// The QP: `stages[0..=N]` (the last has `nu = 0`) and the fixed initial state.
#[derive(Clone, Debug, PartialEq)]
pub struct StagewiseQp {
    /// Stages, terminal last.
    pub stages: Vec<Stage>,
    /// Initial state `x_0`.
    pub x0: DVector<f64>,
}

impl StagewiseQp {
    /// `N + 1` stages of `nx` states, `nu` inputs (0 at the terminal) and `ng` general rows.
    pub fn new(horizon: usize, nx: usize, nu: usize, ng: usize) -> Self {
        let stages = (0..=horizon)
            .map(|k| {
                if k < horizon {
                    Stage::zeros(nx, nu, ng, nx)
                } else {
                    Stage::zeros(nx, 0, ng, 0)
                }
            })
            .collect();
        Self {
            stages,
            x0: DVector::zeros(nx),
        }
    }

    /// Number of input stages `N`.
    pub fn horizon(&self) -> usize {
        self.stages.len() - 1
    }

    /// The objective at `(x, u)`.
    pub fn objective(&self, x: &[DVector<f64>], u: &[DVector<f64>]) -> f64 {
        let mut f = 0.0;
        for (k, st) in self.stages.iter().enumerate() {
            f += 0.5 * x[k].dot(&(&st.Q * &x[k])) + st.q.dot(&x[k]);
            if st.R.nrows() > 0 {
                f +=
                    0.5 * u[k].dot(&(&st.R * &u[k])) + st.r.dot(&u[k]) + u[k].dot(&(&st.S * &x[k]));
            }
        }
        f
    }
}

/// Outcome of a QP solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// Converged to the requested accuracy.
    Solved,
    /// Iteration limit reached.
    MaxIterations,
    /// Primal infeasible: the linearized constraints cannot all hold.
    Infeasible,
    /// Numerical trouble (or a dual-infeasible, unbounded problem).
    NumericalError,
}

/// A QP solution: `x[0..=N]`, `u[0..N]`.
#[derive(Clone, Debug, PartialEq)]
pub struct QpSolution {
    /// States, `x[0] = x0`.
    pub x: Vec<DVector<f64>>,
    /// Inputs.
    pub u: Vec<DVector<f64>>,
    /// Objective value.
    pub objective: f64,
    /// Solver iterations.
    pub iterations: usize,
}

impl QpSolution {
    /// Zero solution of the sizes of `qp`.
    pub fn zeros_like(qp: &StagewiseQp) -> Self {
        Self {
            x: qp
                .stages
                .iter()
                .map(|s| DVector::zeros(s.Q.nrows()))
                .collect(),
            u: qp.stages[..qp.horizon()]
                .iter()
                .map(|s| DVector::zeros(s.R.nrows()))
                .collect(),
            objective: 0.0,
            iterations: 0,
        }
    }
}

/// Solves `qp` with Clarabel (sparse interior point; allocates). Variables `[u_0, x_1, …, x_N]`,
/// `x_0` eliminated; dynamics as a zero cone, finite bound sides as nonnegative rows.
pub fn solve_clarabel(qp: &StagewiseQp, out: &mut QpSolution) -> QpStatus {
    let n = qp.horizon();
    let st = &qp.stages;
    // Offsets of u_k and x_k in z.
    let mut u_off = vec![0; n];
    let mut x_off = vec![usize::MAX; n + 1];
    let mut nz = 0;
    for k in 0..n {
        u_off[k] = nz;
        nz += st[k].R.nrows();
        x_off[k + 1] = nz;
        nz += st[k + 1].Q.nrows();
    }
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let mut lin = vec![0.0; nz];
    let upper = |i: usize,
                 j: usize,
                 v: f64,
                 pi: &mut Vec<usize>,
                 pj: &mut Vec<usize>,
                 pv: &mut Vec<f64>| {
        if v != 0.0 && i <= j {
            pi.push(i);
            pj.push(j);
            pv.push(v);
        }
    };
    let x0 = &qp.x0;
    for k in 0..=n {
        let s = &st[k];
        let nx = s.Q.nrows();
        let nu = s.R.nrows();
        if k >= 1 {
            for c in 0..nx {
                for r in 0..nx {
                    upper(
                        x_off[k] + r,
                        x_off[k] + c,
                        s.Q[(r, c)],
                        &mut pi,
                        &mut pj,
                        &mut pv,
                    );
                }
                lin[x_off[k] + c] += s.q[c];
            }
        }
        if nu > 0 {
            for c in 0..nu {
                for r in 0..nu {
                    upper(
                        u_off[k] + r,
                        u_off[k] + c,
                        s.R[(r, c)],
                        &mut pi,
                        &mut pj,
                        &mut pv,
                    );
                }
            }
            // uᵀSx: with x_0 fixed it is linear in u_0; otherwise a cross block (u before x_k? no:
            // u_k sits after x_k in z, so the upper triangle holds Sᵀ at (x_k, u_k)).
            let su = &s.r
                + if k == 0 {
                    &s.S * x0
                } else {
                    DVector::zeros(nu)
                };
            for c in 0..nu {
                lin[u_off[k] + c] += su[c];
            }
            if k >= 1 {
                for r in 0..nu {
                    for c in 0..nx {
                        upper(
                            x_off[k] + c,
                            u_off[k] + r,
                            s.S[(r, c)],
                            &mut pi,
                            &mut pj,
                            &mut pv,
                        );
                    }
                }
            }
        }
    }
    let p = CscMatrix::new_from_triplets(nz, nz, pi, pj, pv);

    // Constraints: A z + s = b.
    let (mut ai, mut aj, mut av, mut bvec) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0;
    // Dynamics: x_{k+1} − A x_k − B u_k = b (+ A x0 at k = 0).
    for k in 0..n {
        let s = &st[k];
        let nxn = s.A.nrows();
        let rhs = if k == 0 {
            &s.b + &s.A * x0
        } else {
            s.b.clone()
        };
        for r in 0..nxn {
            ai.push(row + r);
            aj.push(x_off[k + 1] + r);
            av.push(1.0);
            if k >= 1 {
                for c in 0..s.A.ncols() {
                    if s.A[(r, c)] != 0.0 {
                        ai.push(row + r);
                        aj.push(x_off[k] + c);
                        av.push(-s.A[(r, c)]);
                    }
                }
            }
            for c in 0..s.B.ncols() {
                if s.B[(r, c)] != 0.0 {
                    ai.push(row + r);
                    aj.push(u_off[k] + c);
                    av.push(-s.B[(r, c)]);
                }
            }
            bvec.push(rhs[r]);
        }
        row += nxn;
    }
    let n_eq = row;
    // Inequalities: each finite side as one row `±(Cx + Du) ≤ ±bound`.
    for k in 0..=n {
        let s = &st[k];
        let nu = s.R.nrows();
        for c in 0..nu {
            if s.ubu[c] < INF {
                ai.push(row);
                aj.push(u_off[k] + c);
                av.push(1.0);
                bvec.push(s.ubu[c]);
                row += 1;
            }
            if s.lbu[c] > -INF {
                ai.push(row);
                aj.push(u_off[k] + c);
                av.push(-1.0);
                bvec.push(-s.lbu[c]);
                row += 1;
            }
        }
        for g in 0..s.C.nrows() {
            // With x_0 fixed, stage 0's C x_0 moves to the right-hand side.
            let cx0 = if k == 0 { (s.C.row(g) * x0)[0] } else { 0.0 };
            for (sign, bound, finite) in [
                (1.0, s.ug[g], s.ug[g] < INF),
                (-1.0, s.lg[g], s.lg[g] > -INF),
            ] {
                if !finite {
                    continue;
                }
                if k >= 1 {
                    for c in 0..s.C.ncols() {
                        if s.C[(g, c)] != 0.0 {
                            ai.push(row);
                            aj.push(x_off[k] + c);
                            av.push(sign * s.C[(g, c)]);
                        }
                    }
                }
                for c in 0..nu {
                    if s.D[(g, c)] != 0.0 {
                        ai.push(row);
                        aj.push(u_off[k] + c);
                        av.push(sign * s.D[(g, c)]);
                    }
                }
                bvec.push(sign * (bound - cx0));
                row += 1;
            }
        }
    }
    let a = CscMatrix::new_from_triplets(row, nz, ai, aj, av);
    let cones = [
        SupportedConeT::ZeroConeT(n_eq),
        SupportedConeT::NonnegativeConeT(row - n_eq),
    ];
    let settings = match DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(100)
        .build()
    {
        Ok(s) => s,
        Err(_) => return QpStatus::NumericalError,
    };
    let mut solver = match DefaultSolver::new(&p, &lin, &a, &bvec, &cones, settings) {
        Ok(s) => s,
        Err(_) => return QpStatus::NumericalError,
    };
    solver.solve();
    let status = match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => QpStatus::Solved,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            QpStatus::Infeasible
        }
        SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::MaxIterations,
        _ => QpStatus::NumericalError,
    };
    let z = &solver.solution.x;
    out.x[0].copy_from(x0);
    for k in 0..n {
        for (i, v) in out.u[k].iter_mut().enumerate() {
            *v = z[u_off[k] + i];
        }
        for (i, v) in out.x[k + 1].iter_mut().enumerate() {
            *v = z[x_off[k + 1] + i];
        }
    }
    out.iterations = solver.solution.iterations as usize;
    out.objective = qp.objective(&out.x, &out.u);
    status
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A double integrator pushed to x = 1 with |u| ≤ 0.6: checks dynamics, costs and bounds
    /// reach Clarabel the right way round (the bound must be active, the dynamics must hold).
    #[test]
    fn double_integrator_with_active_input_bound() {
        let n = 10;
        let mut qp = StagewiseQp::new(n, 2, 1, 1);
        let dt = 0.1;
        for k in 0..=n {
            let s = &mut qp.stages[k];
            s.Q[(0, 0)] = 10.0;
            s.q[0] = -10.0; // ½·10(x−1)²
            if k < n {
                s.A.copy_from(&DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]));
                s.B.copy_from(&DMatrix::from_row_slice(2, 1, &[0.5 * dt * dt, dt]));
                s.R[(0, 0)] = 1e-3;
                s.lbu[0] = -0.6;
                s.ubu[0] = 0.6;
            }
            // Velocity at most 0.25 at every node (general row).
            s.C[(0, 1)] = 1.0;
            s.ug[0] = 0.25;
        }
        let mut sol = QpSolution::zeros_like(&qp);
        assert_eq!(solve_clarabel(&qp, &mut sol), QpStatus::Solved);
        assert!(
            (sol.u[0][0] - 0.6).abs() < 1e-5,
            "full push first: {}",
            sol.u[0][0]
        );
        for k in 0..n {
            let s = &qp.stages[k];
            let pred = &s.A * &sol.x[k] + &s.B * &sol.u[k] + &s.b;
            assert!((pred - &sol.x[k + 1]).norm() < 1e-7);
            assert!(sol.x[k + 1][1] <= 0.25 + 1e-6);
        }
        assert!(
            sol.x.iter().any(|x| (x[1] - 0.25).abs() < 1e-4),
            "speed limit active"
        );
    }

    #[test]
    fn infeasible_constraints_are_reported() {
        let mut qp = StagewiseQp::new(3, 1, 1, 1);
        for k in 0..3 {
            qp.stages[k].A[(0, 0)] = 1.0;
            qp.stages[k].B[(0, 0)] = 1.0;
            qp.stages[k].R[(0, 0)] = 1.0;
            qp.stages[k].lbu[0] = -0.1;
            qp.stages[k].ubu[0] = 0.1;
        }
        // x_1 ≥ 5 is out of reach from x0 = 0 with |u| ≤ 0.1.
        qp.stages[1].C[(0, 0)] = 1.0;
        qp.stages[1].lg[0] = 5.0;
        let mut sol = QpSolution::zeros_like(&qp);
        assert_eq!(solve_clarabel(&qp, &mut sol), QpStatus::Infeasible);
    }
}
