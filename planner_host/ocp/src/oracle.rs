//! The stagewise QP as one sparse conic QP for Clarabel, the independent oracle.
//!
//! Public behind the `oracle` feature (not `cfg(test)`) so that the tests of every crate that
//! builds an [`OcpQp`] (the local and the global MPC) can check our solver against Clarabel on
//! their own problems; a default build leaves Clarabel out. The real-time path never touches
//! this module: it allocates freely.
//!
//! Variable order: `[u_0, x_1, u_1, x_2, …, u_{N-1}, x_N]` (`x_0 = x0` is eliminated, so its
//! bounds are dropped exactly as the solver drops them). Rows: the dynamics as a zero cone, then
//! every finite bound side as a nonnegative cone row.
#![allow(non_snake_case)]

use crate::qp::{OcpQp, finite_lower, finite_upper};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
use nalgebra::DVector;

pub use clarabel::solver::SolverStatus as ClarabelStatus;

/// Clarabel's standard form `min ½zᵀPz + qᵀz + constant  s.t.  A z + s = b, s ∈ cones`.
pub struct ClarabelQp {
    /// Upper triangle of the Hessian.
    pub p: CscMatrix<f64>,
    /// Linear cost.
    pub q: Vec<f64>,
    /// Constraint matrix.
    pub a: CscMatrix<f64>,
    /// Constraint right-hand side.
    pub b: Vec<f64>,
    /// `[ZeroConeT(dynamics rows), NonnegativeConeT(inequality rows)]`.
    pub cones: Vec<SupportedConeT<f64>>,
    /// Cost terms that depend on `x0` only (added to Clarabel's objective to compare objectives).
    pub constant: f64,
    /// Offset of `u_k` in `z` (`k < N`).
    pub u_offset: Vec<usize>,
    /// Offset of `x_k` in `z` (`k ≥ 1`; entry 0 unused).
    pub x_offset: Vec<usize>,
    x0: DVector<f64>,
    nu: Vec<usize>,
    nx: Vec<usize>,
}

/// What Clarabel found.
#[derive(Clone, Debug)]
pub struct OracleSolution {
    /// Clarabel's status.
    pub status: ClarabelStatus,
    /// States `x_0..=x_N` (`x_0 = x0`).
    pub x: Vec<DVector<f64>>,
    /// Inputs `u_0..u_{N-1}`, plus an empty `u_N` (same layout as [`crate::OcpSolution::u`]).
    pub u: Vec<DVector<f64>>,
    /// Objective of the original problem (including the `x0`-only terms).
    pub objective: f64,
    /// Clarabel's iteration count.
    pub iterations: u32,
}

/// Builds the Clarabel form of `qp`.
pub fn to_clarabel(qp: &OcpQp) -> ClarabelQp {
    let n = qp.horizon();
    let st = &qp.stages;
    let nx: Vec<usize> = st.iter().map(|s| s.Q.nrows()).collect();
    let nu: Vec<usize> = st.iter().map(|s| s.R.nrows()).collect();
    let mut u_offset = vec![0; n + 1];
    let mut x_offset = vec![0; n + 1];
    let mut nz = 0;
    for k in 0..=n {
        if k > 0 {
            x_offset[k] = nz;
            nz += nx[k];
        }
        u_offset[k] = nz;
        nz += nu[k];
    }
    let x0 = &qp.x0;
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let mut q = vec![0.0; nz];
    let mut constant = 0.0;
    let mut push_p = |r: usize, c: usize, v: f64| {
        if v != 0.0 {
            let (r, c) = if r <= c { (r, c) } else { (c, r) };
            pi.push(r);
            pj.push(c);
            pv.push(v);
        }
    };
    for k in 0..=n {
        let s = &st[k];
        for j in 0..nu[k] {
            for i in j..nu[k] {
                push_p(u_offset[k] + i, u_offset[k] + j, s.R[(i, j)]);
            }
            q[u_offset[k] + j] += s.r[j];
        }
        if k == 0 {
            // x_0 is data: its quadratic and linear terms are a constant, the cross term is linear in u_0.
            let sx = &s.S * x0;
            for j in 0..nu[0] {
                q[u_offset[0] + j] += sx[j];
            }
            let mut c = s.q.dot(x0);
            for j in 0..nx[0] {
                for i in 0..nx[0] {
                    let qij = if i >= j { s.Q[(i, j)] } else { s.Q[(j, i)] };
                    c += 0.5 * x0[i] * qij * x0[j];
                }
            }
            constant = c;
        } else {
            for j in 0..nx[k] {
                for i in j..nx[k] {
                    push_p(x_offset[k] + i, x_offset[k] + j, s.Q[(i, j)]);
                }
                q[x_offset[k] + j] += s.q[j];
                for i in 0..nu[k] {
                    push_p(u_offset[k] + i, x_offset[k] + j, s.S[(i, j)]);
                }
            }
        }
    }
    let p = CscMatrix::new_from_triplets(nz, nz, pi, pj, pv);

    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut row = 0;
    // Dynamics: x_{k+1} − A x_k − B u_k = b_k.
    for k in 0..n {
        let s = &st[k];
        let ax0 = if k == 0 {
            &s.A * x0
        } else {
            DVector::zeros(nx[k + 1])
        };
        for i in 0..nx[k + 1] {
            ai.push(row);
            aj.push(x_offset[k + 1] + i);
            av.push(1.0);
            for j in 0..nu[k] {
                if s.B[(i, j)] != 0.0 {
                    ai.push(row);
                    aj.push(u_offset[k] + j);
                    av.push(-s.B[(i, j)]);
                }
            }
            if k > 0 {
                for j in 0..nx[k] {
                    if s.A[(i, j)] != 0.0 {
                        ai.push(row);
                        aj.push(x_offset[k] + j);
                        av.push(-s.A[(i, j)]);
                    }
                }
            }
            b.push(s.b[i] + ax0[i]);
            row += 1;
        }
    }
    let n_eq = row;
    // One inequality row `sign·(coefficients)·z ≤ rhs` at a time.
    let mut add_row = |coeffs: &[(usize, f64)], sign: f64, rhs: f64, row: &mut usize| {
        for &(c, v) in coeffs {
            if v != 0.0 {
                ai.push(*row);
                aj.push(c);
                av.push(sign * v);
            }
        }
        b.push(rhs);
        *row += 1;
    };
    for k in 0..=n {
        let s = &st[k];
        for j in 0..nu[k] {
            let c = [(u_offset[k] + j, 1.0)];
            if finite_upper(s.ubu[j]) {
                add_row(&c, 1.0, s.ubu[j], &mut row);
            }
            if finite_lower(s.lbu[j]) {
                add_row(&c, -1.0, -s.lbu[j], &mut row);
            }
        }
        if k > 0 {
            for j in 0..nx[k] {
                let c = [(x_offset[k] + j, 1.0)];
                if finite_upper(s.ubx[j]) {
                    add_row(&c, 1.0, s.ubx[j], &mut row);
                }
                if finite_lower(s.lbx[j]) {
                    add_row(&c, -1.0, -s.lbx[j], &mut row);
                }
            }
        }
        let cx0 = if k == 0 {
            &s.C * x0
        } else {
            DVector::zeros(s.C.nrows())
        };
        for i in 0..s.C.nrows() {
            let mut coeffs: Vec<(usize, f64)> =
                (0..nu[k]).map(|j| (u_offset[k] + j, s.D[(i, j)])).collect();
            if k > 0 {
                coeffs.extend((0..nx[k]).map(|j| (x_offset[k] + j, s.C[(i, j)])));
            }
            if finite_upper(s.ug[i]) {
                add_row(&coeffs, 1.0, s.ug[i] - cx0[i], &mut row);
            }
            if finite_lower(s.lg[i]) {
                add_row(&coeffs, -1.0, -(s.lg[i] - cx0[i]), &mut row);
            }
        }
    }
    let a = CscMatrix::new_from_triplets(row, nz, ai, aj, av);
    let mut cones = vec![SupportedConeT::ZeroConeT(n_eq)];
    if row > n_eq {
        cones.push(SupportedConeT::NonnegativeConeT(row - n_eq));
    }
    ClarabelQp {
        p,
        q,
        a,
        b,
        cones,
        constant,
        u_offset,
        x_offset,
        x0: x0.clone(),
        nu,
        nx,
    }
}

impl ClarabelQp {
    /// Solves with the given Clarabel settings.
    pub fn solve(&self, settings: DefaultSettings<f64>) -> OracleSolution {
        let mut solver =
            match DefaultSolver::new(&self.p, &self.q, &self.a, &self.b, &self.cones, settings) {
                Ok(s) => s,
                Err(_) => {
                    return OracleSolution {
                        status: ClarabelStatus::NumericalError,
                        x: Vec::new(),
                        u: Vec::new(),
                        objective: f64::NAN,
                        iterations: 0,
                    };
                }
            };
        solver.solve();
        let sol = &solver.solution;
        let n = self.nx.len() - 1;
        let x = (0..=n)
            .map(|k| {
                if k == 0 {
                    self.x0.clone()
                } else {
                    DVector::from_column_slice(
                        &sol.x[self.x_offset[k]..self.x_offset[k] + self.nx[k]],
                    )
                }
            })
            .collect();
        let u = (0..=n)
            .map(|k| {
                DVector::from_column_slice(&sol.x[self.u_offset[k]..self.u_offset[k] + self.nu[k]])
            })
            .collect();
        OracleSolution {
            status: sol.status,
            x,
            u,
            objective: sol.obj_val + self.constant,
            iterations: sol.iterations,
        }
    }
}

/// Clarabel settings tight enough to serve as a reference (1e-10 gaps and residuals, quiet).
pub fn oracle_settings() -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        tol_ktratio: 1e-8,
        max_iter: 200,
        ..DefaultSettings::default()
    }
}

/// Converts and solves `qp` with [`oracle_settings`].
pub fn solve_with_clarabel(qp: &OcpQp) -> OracleSolution {
    to_clarabel(qp).solve(oracle_settings())
}
