//! Regression for the closed-loop failure at tick 2307 (seen only with the workspace feature set,
//! whose last-ulp differences in sin/cos/sqrt steer the trajectory there): a stance leg near a
//! straight knee made the elimination μ_j = K μ_b + k put ~1e11 on the base-acceleration diagonal
//! of H next to the 2e-3 force weights. H was positive definite (smallest eigenvalue 2e-3), yet
//! the Cholesky floor, 1e-14 times the *largest* diagonal entry, rejected the force pivots and the
//! solver reported `NotConvex` on a problem Clarabel solves.
//!
//! The QP below has that structure (the recorded one depends on the trajectory, hence on the
//! feature set): base block ~3e11 from a rank-deficient-looking K_iᵀK_i plus a small μ weight,
//! force weights 2e-3, slack weight 2e3, base-dynamics equalities with ~3e3 base entries, and a
//! friction pyramid with unilateral f_z bounds.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Oracle, clarabel_solve};
use mra_wbc::qp::{QpProblem, QpSolver, QpStatus};
use nalgebra::{SMatrix, SVector};

const N: usize = 19;
const ME: usize = 6;
const MI: usize = 50;

fn tick2307_like_qp() -> QpProblem<N, ME, MI> {
    let mut qp = QpProblem::<N, ME, MI>::new();
    // K (3 x 6) of a leg whose 3 x 3 joint block is near singular: large, nearly rank one.
    let mut k = SMatrix::<f64, 3, 6>::zeros();
    let big = [2847.3, -161.9, 1529.8, -71.5, -287.5, 101.8];
    for c in 0..6 {
        k[(0, c)] = big[c];
        k[(1, c)] = 1.2 * big[c] + 0.5 * (c as f64 + 1.0);
        k[(2, c)] = -2.2 * big[c] + 0.3 * (6.0 - c as f64);
    }
    let w_mu = 1e-2;
    let hb = (k.transpose() * k) * 1e4 + SMatrix::<f64, 6, 6>::identity() * w_mu;
    for r in 0..6 {
        for c in 0..6 {
            qp.h[(r, c)] = hb[(r, c)];
        }
    }
    for i in 6..18 {
        qp.h[(i, i)] = 2e-3;
    }
    qp.h[(18, 18)] = 2e3;
    for r in 0..6 {
        qp.g[r] = 1e4 * big[r] * 350.0;
    }
    for leg in 0..4 {
        qp.g[8 + 3 * leg] = -0.0986;
    }
    qp.g[18] = 1e3;
    // Base dynamics: base rows scaled like the eliminated ones, forces summing to the load.
    for e in 0..ME {
        for r in 0..6 {
            qp.a_eq[(r, e)] =
                if r == e { 1.0 } else { 0.0 } * 3e3 + 0.01 * big[r] * (e as f64 - 2.5);
        }
        for leg in 0..4 {
            let axis = e % 3;
            let lever = if e < 3 { 1.0 } else { 0.2 * (leg as f64 - 1.5) };
            qp.a_eq[(6 + 3 * leg + axis, e)] = lever;
        }
        qp.b_eq[e] = if e == 2 { 150.0 } else { 0.0 };
    }
    // Friction pyramid (μ/√2 ≈ 0.212) and 5 N ≤ f_z ≤ 500 N for every foot; δ ≥ 0.
    let m = 0.3 / 2f64.sqrt();
    for leg in 0..4 {
        let (fx, fy, fz) = (6 + 3 * leg, 7 + 3 * leg, 8 + 3 * leg);
        let rows = [(fx, 1.0), (fx, -1.0), (fy, 1.0), (fy, -1.0)];
        for (j, (col, sign)) in rows.iter().enumerate() {
            let i = 24 + 6 * leg + j;
            qp.c_in[(*col, i)] = -sign;
            qp.c_in[(fz, i)] = m;
            qp.d_in[i] = 0.0;
        }
        qp.c_in[(fz, 28 + 6 * leg)] = 1.0;
        qp.d_in[28 + 6 * leg] = 5.0;
        qp.c_in[(fz, 29 + 6 * leg)] = -1.0;
        qp.d_in[29 + 6 * leg] = -500.0;
    }
    qp.c_in[(18, 49)] = 1.0;
    qp.d_in[49] = 0.0;
    for i in 0..24 {
        qp.d_in[i] = f64::NEG_INFINITY;
    }
    qp.d_in[48] = f64::NEG_INFINITY;
    qp
}

#[test]
fn wide_scale_positive_definite_hessian_is_solved_like_clarabel() {
    let qp = tick2307_like_qp();
    let eig = qp.h.symmetric_eigenvalues();
    assert!(eig.min() > 1e-3, "the Hessian must be positive definite");
    assert!(
        eig.max() / eig.min() > 1e14,
        "the case needs ~14 decades of scale"
    );
    let mut solver = QpSolver::<N, ME, MI>::default();
    let info = solver.solve(&qp);
    let Oracle::Solved { x, objective } = clarabel_solve(&qp) else {
        panic!("Clarabel must solve this QP");
    };
    assert_eq!(info.status, QpStatus::Solved, "{info:?}");
    let ours = solver.solution();
    assert!(qp.max_violation(ours) < 1e-6, "{}", qp.max_violation(ours));
    let x_ref = SVector::<f64, N>::from_column_slice(&x);
    let rel = (info.objective - objective).abs() / objective.abs().max(1.0);
    assert!(
        rel < 1e-6,
        "objective {} vs clarabel {objective}",
        info.objective
    );
    // The forces are what the robot gets: they must agree to well below a newton.
    for i in 6..18 {
        assert!(
            (ours[i] - x_ref[i]).abs() < 1e-2,
            "x[{i}]: {} vs {}",
            ours[i],
            x_ref[i]
        );
    }
}
