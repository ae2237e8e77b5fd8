//! Our interior-point solver against Clarabel (the independent oracle) on random feasible QPs.
mod common;

use common::*;
use ocp_qp::oracle::{ClarabelStatus, solve_with_clarabel};
use ocp_qp::{OcpQp, OcpSettings, OcpSolution, OcpSolver, SolveStatus};

/// Solves with both and checks solution and objective; returns our iteration count.
///
/// Tolerances: the objectives agree to 1e-6 (relative); the trajectories to 1e-4 relative,
/// because for a convex QP ‖z − z*‖ ≤ √(2·gap/λ_min(H)) and with μ ≤ 1e-10 over tens of
/// constraints on a Hessian with λ_min = 0.1 that bound is ~1e-4 on degenerate instances (on
/// the others the agreement is ~1e-8).
fn check(qp: &OcpQp, label: &str) -> usize {
    let dims = qp.dims();
    let oracle = solve_with_clarabel(qp);
    assert_eq!(
        oracle.status,
        ClarabelStatus::Solved,
        "{label}: oracle failed"
    );
    // Oracle-grade accuracy: an interior point's error scales with √μ on degenerate problems
    // (equal or weakly active bounds), so μ is driven two decades below the default.
    let settings = OcpSettings {
        tol_comp: 1e-10,
        ..OcpSettings::default()
    };
    let mut solver = OcpSolver::new(&dims, settings).unwrap();
    let mut sol = OcpSolution::new(&dims);
    let info = solver.solve(qp, &mut sol);
    assert_eq!(info.status, SolveStatus::Solved, "{label}: {info:?}");
    let scale = 1.0 + max_abs(&oracle.x).max(max_abs(&oracle.u));
    let dx = max_abs_diff(&sol.x, &oracle.x);
    let du = max_abs_diff(&sol.u, &oracle.u);
    assert!(
        dx <= 1e-4 * scale && du <= 1e-4 * scale,
        "{label}: dx {dx:e} du {du:e}"
    );
    let dobj = (info.objective - oracle.objective).abs();
    assert!(
        dobj <= 1e-6 * (1.0 + oracle.objective.abs()),
        "{label}: objective {} vs {}",
        info.objective,
        oracle.objective
    );
    // The returned objective is the objective of the returned trajectory.
    let f = qp.objective(&sol.x, &sol.u);
    assert!(
        (f - info.objective).abs() <= 1e-9 * (1.0 + f.abs()),
        "{label}: objective bookkeeping"
    );
    info.iterations
}

#[test]
fn random_small_qps_match_clarabel() {
    let mut rng = rng(1);
    let mut iters = Vec::new();
    for case in 0..300 {
        let n = 1 + case % 8;
        let vary = case % 3 == 0;
        let dims = random_dims(&mut rng, n, 5, 3, 3, vary);
        let style = BoundStyle {
            p_finite: [0.0, 0.3, 0.7, 1.0][case % 4],
            p_tight: 0.3,
            // Every other case has sparse dynamics (the column-sparse Riccati products).
            p_zero_dyn: if case % 2 == 0 { 0.0 } else { 0.85 },
        };
        let qp = random_qp(&mut rng, &dims, style);
        iters.push(check(&qp, &format!("case {case} dims {dims:?}")));
    }
    let max_it = iters.iter().max().unwrap();
    assert!(*max_it < 40, "iteration counts {iters:?}");
}

#[test]
fn mpc_sized_qps_match_clarabel() {
    let mut rng = rng(2);
    for (case, (nx, nu, ng, n)) in [(24, 24, 10, 8), (12, 6, 4, 20), (13, 6, 0, 15)]
        .into_iter()
        .enumerate()
    {
        let dims = random_dims(&mut rng, n, nx, nu, ng, false);
        let dims: Vec<_> = dims
            .iter()
            .enumerate()
            .map(|(k, _)| ocp_qp::StageDims::new(nx, if k < n { nu } else { 0 }, ng))
            .collect();
        let qp = random_qp(
            &mut rng,
            &dims,
            BoundStyle {
                p_finite: 0.5,
                p_tight: 0.2,
                p_zero_dyn: [0.0, 0.9][case % 2],
            },
        );
        check(&qp, &format!("mpc case {case}"));
    }
}

#[test]
fn mpc_shaped_qps_match_clarabel() {
    for seed in 0..3 {
        check(
            &ocp_qp::testing::legged_mpc_qp(12, 3.0, seed),
            &format!("legged seed {seed}"),
        );
        check(
            &ocp_qp::testing::payload_mpc_qp(25, 5.0, seed),
            &format!("payload seed {seed}"),
        );
    }
}
