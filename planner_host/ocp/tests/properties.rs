//! Behavioural tests: unconstrained LQR against a direct KKT solve, infeasibility against
//! Clarabel's verdict, warm start, update in place, bad input.
mod common;

use common::*;
use ocp_qp::nalgebra::{DMatrix, DVector};
use ocp_qp::oracle::{ClarabelStatus, solve_with_clarabel};
use ocp_qp::{OcpQp, OcpSettings, OcpSolution, OcpSolver, SolveStatus, StageDims, WarmStart};

/// Solves the equality-constrained QP (no inequalities) by one dense KKT system
/// `[H Eᵀ; E 0] [z; y] = [−g; e]` over `z = [u_0, x_1, u_1, …, x_N]`.
fn dense_kkt_solution(qp: &OcpQp) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
    let c = ocp_qp::oracle::to_clarabel(qp);
    let nz = c.q.len();
    let n_eq = c.b.len();
    let mut h = DMatrix::zeros(nz, nz);
    for col in 0..nz {
        for p in c.p.colptr[col]..c.p.colptr[col + 1] {
            let row = c.p.rowval[p];
            h[(row, col)] += c.p.nzval[p];
            if row != col {
                h[(col, row)] += c.p.nzval[p];
            }
        }
    }
    let mut e = DMatrix::zeros(n_eq, nz);
    for col in 0..nz {
        for p in c.a.colptr[col]..c.a.colptr[col + 1] {
            e[(c.a.rowval[p], col)] = c.a.nzval[p];
        }
    }
    let mut kkt = DMatrix::zeros(nz + n_eq, nz + n_eq);
    kkt.view_mut((0, 0), (nz, nz)).copy_from(&h);
    kkt.view_mut((nz, 0), (n_eq, nz)).copy_from(&e);
    kkt.view_mut((0, nz), (nz, n_eq)).copy_from(&e.transpose());
    let mut rhs = DVector::zeros(nz + n_eq);
    for i in 0..nz {
        rhs[i] = -c.q[i];
    }
    for i in 0..n_eq {
        rhs[nz + i] = c.b[i];
    }
    let z = kkt.lu().solve(&rhs).expect("KKT matrix is nonsingular");
    let n = qp.horizon();
    let x = (0..=n)
        .map(|k| {
            if k == 0 {
                qp.x0.clone()
            } else {
                z.rows(c.x_offset[k], qp.stages[k].Q.nrows()).into_owned()
            }
        })
        .collect();
    let u = (0..=n)
        .map(|k| z.rows(c.u_offset[k], qp.stages[k].R.nrows()).into_owned())
        .collect();
    (x, u)
}

#[test]
fn unconstrained_lqr_matches_dense_kkt_in_one_iteration() {
    let mut rng = rng(11);
    for case in 0..40 {
        let dims = random_dims(&mut rng, 1 + case % 10, 6, 4, 2, case % 2 == 0);
        let qp = random_qp(
            &mut rng,
            &dims,
            BoundStyle {
                p_finite: 0.0,
                p_tight: 0.0,
                p_zero_dyn: 0.0,
            },
        );
        let (x_ref, u_ref) = dense_kkt_solution(&qp);
        let mut solver = OcpSolver::new(&dims, OcpSettings::default()).unwrap();
        let mut sol = OcpSolution::new(&dims);
        let info = solver.solve(&qp, &mut sol);
        assert_eq!(info.status, SolveStatus::Solved, "case {case}: {info:?}");
        // Without inequalities the Newton step is the exact solution.
        assert_eq!(info.iterations, 1, "case {case}");
        let scale = 1.0 + max_abs(&x_ref).max(max_abs(&u_ref));
        let err = max_abs_diff(&sol.x, &x_ref).max(max_abs_diff(&sol.u, &u_ref));
        assert!(err <= 1e-9 * scale, "case {case}: error {err:e}");
        // π_k is the cost-to-go gradient: check stationarity in x_N directly.
        let st = &qp.stages[dims.len() - 1];
        let grad = &st.Q * &sol.x[dims.len() - 1] + &st.q;
        assert!(
            (grad - &sol.pi[dims.len() - 2]).amax() <= 1e-8 * scale,
            "case {case}: terminal π"
        );
    }
}

/// Makes a feasible random QP infeasible in one of several ways.
fn make_infeasible(qp: &mut OcpQp, how: usize) {
    let n = qp.horizon();
    match how {
        // A terminal state box that the bounded inputs cannot reach.
        0 => {
            for st in qp.stages.iter_mut().take(n) {
                st.lbu.fill(-0.01);
                st.ubu.fill(0.01);
                st.lbx.fill(f64::NEG_INFINITY);
                st.ubx.fill(f64::INFINITY);
                st.lg.fill(f64::NEG_INFINITY);
                st.ug.fill(f64::INFINITY);
            }
            let last = &mut qp.stages[n];
            last.lbx.fill(1e3);
            last.ubx.fill(1e3 + 1.0);
        }
        // Two general rows asking for incompatible values of the same combination.
        1 => {
            let st = &mut qp.stages[n];
            let nx = st.Q.nrows();
            st.C = DMatrix::zeros(2, nx);
            st.C[(0, 0)] = 1.0;
            st.C[(1, 0)] = -1.0;
            st.lg = DVector::from_vec(vec![1.0, 1.0]);
            st.ug = DVector::from_vec(vec![f64::INFINITY, f64::INFINITY]);
        }
        // Equal bounds on an input that contradict a general row on the same input.
        _ => {
            let st = &mut qp.stages[0];
            st.lbu[0] = 0.5;
            st.ubu[0] = 0.5;
            let (ng, nx, nu) = (1, st.Q.nrows(), st.R.nrows());
            st.C = DMatrix::zeros(ng, nx);
            st.D = DMatrix::zeros(ng, nu);
            st.D[(0, 0)] = 1.0;
            st.lg = DVector::from_vec(vec![2.0]);
            st.ug = DVector::from_vec(vec![3.0]);
        }
    }
}

#[test]
fn infeasible_problems_are_reported_like_clarabel() {
    let mut rng = rng(12);
    for case in 0..30 {
        let how = case % 3;
        let n = 2 + case % 5;
        let mut dims = random_dims(&mut rng, n, 4, 3, 0, false);
        if how == 1 {
            dims[n].ng = 2;
        }
        if how == 2 {
            dims[0].ng = 1;
        }
        let mut qp = random_qp(
            &mut rng,
            &dims,
            BoundStyle {
                p_finite: 0.5,
                p_tight: 0.0,
                p_zero_dyn: 0.0,
            },
        );
        make_infeasible(&mut qp, how);
        let oracle = solve_with_clarabel(&qp);
        assert!(
            matches!(
                oracle.status,
                ClarabelStatus::PrimalInfeasible | ClarabelStatus::AlmostPrimalInfeasible
            ),
            "case {case}: Clarabel says {:?}",
            oracle.status
        );
        let mut solver = OcpSolver::new(&dims, OcpSettings::default()).unwrap();
        let mut sol = OcpSolution::new(&dims);
        let before = sol.clone();
        let info = solver.solve(&qp, &mut sol);
        assert_eq!(
            info.status,
            SolveStatus::Infeasible,
            "case {case} (kind {how}): {info:?}"
        );
        assert_eq!(
            sol, before,
            "an infeasible solve leaves the solution untouched"
        );
    }
}

#[test]
fn contradictory_bounds_are_infeasible_at_once() {
    let dims = vec![StageDims::new(2, 1, 0), StageDims::new(2, 0, 0)];
    let mut qp = OcpQp::new(&dims).unwrap();
    qp.stages[0].R[(0, 0)] = 1.0;
    qp.stages[0].lbu[0] = 1.0;
    qp.stages[0].ubu[0] = 0.0;
    let info = OcpSolver::new(&dims, OcpSettings::default())
        .unwrap()
        .solve(&qp, &mut OcpSolution::new(&dims));
    assert_eq!(info.status, SolveStatus::Infeasible);
}

#[test]
fn warm_started_solves_equal_the_cold_solve() {
    for (label, qp) in [
        ("legged", ocp_qp::testing::legged_mpc_qp(10, 3.0, 3)),
        ("payload", ocp_qp::testing::payload_mpc_qp(20, 5.0, 3)),
    ] {
        let dims = qp.dims();
        let tight = OcpSettings {
            tol_comp: 1e-10,
            ..OcpSettings::default()
        };
        let mut cold = OcpSolution::new(&dims);
        let info_cold = OcpSolver::new(&dims, tight).unwrap().solve(&qp, &mut cold);
        assert_eq!(info_cold.status, SolveStatus::Solved, "{label}");
        let scale = 1.0 + max_abs(&cold.x).max(max_abs(&cold.u));
        for (mode, mu0) in [
            (WarmStart::Primal, 1.0),
            (WarmStart::PrimalDual, 1e-2),
            (WarmStart::Primal, 100.0),
        ] {
            // From the solution itself, from a perturbed copy and from the shifted solution.
            for start in 0..3 {
                let mut warm = cold.clone();
                match start {
                    0 => {}
                    1 => {
                        for x in warm.x.iter_mut().chain(warm.u.iter_mut()) {
                            x.apply(|v| *v *= 1.05);
                        }
                    }
                    _ => warm.shift(),
                }
                let settings = OcpSettings {
                    warm_start: mode,
                    mu0,
                    ..tight
                };
                let info = OcpSolver::new(&dims, settings)
                    .unwrap()
                    .solve(&qp, &mut warm);
                assert_eq!(
                    info.status,
                    SolveStatus::Solved,
                    "{label} {mode:?} start {start}"
                );
                let err = max_abs_diff(&warm.x, &cold.x).max(max_abs_diff(&warm.u, &cold.u));
                assert!(
                    err <= 1e-5 * scale,
                    "{label} {mode:?} start {start}: {err:e}"
                );
                assert!(
                    (info.objective - info_cold.objective).abs()
                        <= 1e-7 * (1.0 + info_cold.objective.abs())
                );
            }
        }
    }
}

#[test]
fn update_in_place_equals_fresh_construction() {
    let mut rng = rng(13);
    let dims = random_dims(&mut rng, 6, 5, 3, 2, true);
    let mut qp = OcpQp::new(&dims).unwrap();
    let mut solver = OcpSolver::new(&dims, OcpSettings::default()).unwrap();
    let mut sol = OcpSolution::new(&dims);
    for round in 0..5 {
        // Overwrite the data of the same QP and solve with the same solver and solution...
        fill_random(
            &mut rng,
            &mut qp,
            BoundStyle {
                p_finite: 0.6,
                p_tight: 0.3,
                p_zero_dyn: 0.0,
            },
        );
        let info = solver.solve(&qp, &mut sol);
        // ...and compare with a freshly built QP, solver and solution.
        let fresh_qp = qp.clone();
        let mut fresh_sol = OcpSolution::new(&dims);
        let fresh = OcpSolver::new(&dims, OcpSettings::default())
            .unwrap()
            .solve(&fresh_qp, &mut fresh_sol);
        assert_eq!(info.status, SolveStatus::Solved, "round {round}");
        assert_eq!(info, fresh, "round {round}: same iterations and residuals");
        assert_eq!(sol, fresh_sol, "round {round}: bit-identical solution");
    }
}

#[test]
fn portable_and_vectorised_kernels_agree() {
    let qp = ocp_qp::testing::legged_mpc_qp(8, 3.0, 5);
    let dims = qp.dims();
    let mut a = OcpSolution::new(&dims);
    let mut b = OcpSolution::new(&dims);
    let ia = OcpSolver::new(&dims, OcpSettings::default())
        .unwrap()
        .solve(&qp, &mut a);
    let mut portable = OcpSolver::new(&dims, OcpSettings::default()).unwrap();
    portable.use_portable_kernels();
    let ib = portable.solve(&qp, &mut b);
    assert_eq!(ia.status, SolveStatus::Solved);
    assert_eq!(ib.status, SolveStatus::Solved);
    assert!(max_abs_diff(&a.x, &b.x).max(max_abs_diff(&a.u, &b.u)) <= 1e-7 * (1.0 + max_abs(&a.u)));
}

#[test]
fn bad_input_gives_errors_and_statuses_not_panics() {
    assert!(OcpQp::new(&[StageDims::new(2, 1, 0)]).is_err());
    assert!(OcpQp::new(&[StageDims::new(2, 1, 0), StageDims::new(2, 1, 0)]).is_err());
    let dims = vec![StageDims::new(2, 1, 0), StageDims::new(2, 0, 0)];
    assert!(
        OcpSolver::new(
            &dims,
            OcpSettings {
                max_iter: 0,
                ..OcpSettings::default()
            }
        )
        .is_err()
    );
    assert!(
        OcpSolver::new(
            &dims,
            OcpSettings {
                mu0: f64::NAN,
                ..OcpSettings::default()
            }
        )
        .is_err()
    );
    let mut solver = OcpSolver::new(&dims, OcpSettings::default()).unwrap();
    let mut qp = OcpQp::new(&dims).unwrap();
    qp.stages[0].R[(0, 0)] = 1.0;
    qp.stages[1].Q.fill_with_identity();
    // Wrong shape.
    let mut bad = qp.clone();
    bad.stages[0].A = DMatrix::zeros(3, 2);
    let mut sol = OcpSolution::new(&dims);
    assert_eq!(
        solver.solve(&bad, &mut sol).status,
        SolveStatus::InvalidProblem
    );
    // NaN in the data: reported, and the solution stays finite.
    let mut nan = qp.clone();
    nan.stages[0].B[(0, 0)] = f64::NAN;
    assert_eq!(
        solver.solve(&nan, &mut sol).status,
        SolveStatus::NumericalError
    );
    assert!(
        sol.x
            .iter()
            .chain(&sol.u)
            .all(|v| v.iter().all(|e| e.is_finite()))
    );
    // Indefinite input cost without bounds: the factorisation fails cleanly.
    let mut indefinite = qp.clone();
    indefinite.stages[0].R[(0, 0)] = -1.0;
    indefinite.stages[0].r[0] = 1.0; // so that the start is not already a stationary point
    assert_eq!(
        solver.solve(&indefinite, &mut sol).status,
        SolveStatus::NumericalError
    );
    // Solution buffers of the wrong size.
    let mut wrong = OcpSolution::new(&[StageDims::new(3, 1, 0), StageDims::new(3, 0, 0)]);
    assert_eq!(
        solver.solve(&qp, &mut wrong).status,
        SolveStatus::InvalidProblem
    );
}
