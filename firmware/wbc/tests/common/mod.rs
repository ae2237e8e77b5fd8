//! Shared helpers of the integration tests: Clarabel as the oracle for our QP solver.
#![allow(dead_code)]

#[allow(unused_imports)]
pub use mra_wbc::testbed as scenario;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use mra_wbc::qp::QpProblem;

/// What Clarabel says about a problem.
#[derive(Debug)]
pub enum Oracle {
    /// Optimal point and objective (½xᵀHx + gᵀx).
    Solved { x: Vec<f64>, objective: f64 },
    /// Primal infeasible.
    Infeasible,
    /// Anything else (numerical trouble, max iterations): the comparison is inconclusive.
    Other(SolverStatus),
}

/// Solves `qp` with Clarabel: equalities as a zero cone, c_iᵀx ≥ d_i as −c_iᵀx + s = −d_i, s ≥ 0.
pub fn clarabel_solve<const N: usize, const ME: usize, const MI: usize>(
    qp: &QpProblem<N, ME, MI>,
) -> Oracle {
    let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
    for c in 0..N {
        for r in 0..=c {
            let v = 0.5 * (qp.h[(r, c)] + qp.h[(c, r)]);
            if v != 0.0 {
                pi.push(r);
                pj.push(c);
                pv.push(v);
            }
        }
    }
    let p = CscMatrix::new_from_triplets(N, N, pi, pj, pv);
    let q: Vec<f64> = qp.g.iter().copied().collect();
    let (mut ai, mut aj, mut av, mut b) = (vec![], vec![], vec![], vec![]);
    let mut row = 0;
    for e in 0..ME {
        for c in 0..N {
            let v = qp.a_eq[(c, e)];
            if v != 0.0 {
                ai.push(row);
                aj.push(c);
                av.push(v);
            }
        }
        b.push(qp.b_eq[e]);
        row += 1;
    }
    let n_eq = row;
    for i in 0..MI {
        if !qp.d_in[i].is_finite() {
            continue;
        }
        for c in 0..N {
            let v = qp.c_in[(c, i)];
            if v != 0.0 {
                ai.push(row);
                aj.push(c);
                av.push(-v);
            }
        }
        b.push(-qp.d_in[i]);
        row += 1;
    }
    let n_in = row - n_eq;
    let a = CscMatrix::new_from_triplets(row, N, ai, aj, av);
    let mut cones: Vec<SupportedConeT<f64>> = vec![];
    if n_eq > 0 {
        cones.push(ZeroConeT(n_eq));
    }
    if n_in > 0 {
        cones.push(NonnegativeConeT(n_in));
    }
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        max_iter: 200,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).expect("clarabel setup");
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = solver.solution.x.clone();
            let xv = nalgebra::SVector::<f64, N>::from_column_slice(&x);
            Oracle::Solved {
                x,
                objective: qp.objective(&xv),
            }
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Oracle::Infeasible,
        s => Oracle::Other(s),
    }
}
