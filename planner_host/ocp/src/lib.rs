//! Structure-exploiting solver for optimal-control QPs (stagewise dynamics, costs, inequalities).
//!
//! Both MPCs of the planner (the 24-state local MPC per robot and the 13-state payload MPC)
//! reduce each SQP iteration to the same QP shape: a cost that is a sum of stage terms, linear
//! dynamics linking consecutive stages, and bounds/general constraints per stage. A general
//! sparse solver (Clarabel) ignores that chain structure and costs tens of milliseconds at
//! these sizes; a Riccati recursion exploits it and is linear in the horizon length.
//!
//! * [`OcpQp`] / [`Stage`] / [`StageDims`]: the problem data (HPIPM-style names), allocated once
//!   and overwritten in place every SQP iteration.
//! * [`OcpSolver`]: a Mehrotra predictor-corrector interior-point method whose Newton systems
//!   are solved by a Riccati recursion; no heap allocation in [`OcpSolver::solve`].
//! * [`OcpSolution`]: primal-dual solution and warm-start input ([`OcpSolution::shift`] for
//!   receding horizons).
//! * `oracle` (feature `oracle`): the same QP as one sparse conic problem for Clarabel, to
//!   check our solver in the tests of every crate.
//! * `testing` (feature `testing`): synthetic QPs shaped like the two MPCs, for tests and the
//!   solver benchmark.
//!
//! Both scaffolding modules are opt-in features, so that a default build compiles neither them
//! nor Clarabel.
//!
//! # Conventions
//! * `dims.len() = N + 1`; the terminal stage has `nu = 0`. Stage k's `A, B, b` map to stage
//!   k+1, so `nx` may change from stage to stage (and `nu`, `ng` too).
//! * `x_0` is fixed to `qp.x0`: the bounds `lbx_0/ubx_0` are ignored; general rows of stage 0
//!   act on `u_0` with `C_0 x0` moved to the bounds.
//! * A bound side of magnitude ≥ [`INF`] (or ±∞) is dropped. Equal bounds are equalities:
//!   inputs with `lbu = ubu` are held fixed and eliminated exactly (zero swing-leg forces cost
//!   nothing); states and general rows with `lb = ub` get a free multiplier and a regularised
//!   Newton step ([`OcpSettings::eq_reg`]).
//! * [`OcpSolution::u`] has `N + 1` entries, the last empty; `pi[k]` (N entries) is the
//!   multiplier of `x_{k+1} = A x_k + B u_k + b`.
//!
//! # Use in an SQP-RTI loop
//! 1. Once: `OcpQp::new(&dims)`, `OcpSolver::new(&dims, settings)`, `OcpSolution::new(&dims)`.
//! 2. Each update: overwrite the matrices/vectors of the `OcpQp` in place (same shapes), call
//!    `solver.solve(&qp, &mut sol)`, use `sol` when the status is `Solved` (or `MaxIterations`
//!    if you cap `max_iter`; the iterate is then feasible only approximately). On `Infeasible`,
//!    `NumericalError`, `InvalidProblem` the solution is left untouched: keep the previous plan.
//! 3. Before the next update, `sol.shift()` to move the plan one node forward.
//!
//! Recommended settings for that loop: `warm_start: WarmStart::PrimalDual` (≈ 4–7 iterations on
//! the MPC-shaped problems of `testing`, against 12–18 cold). Compare against the
//! `oracle` with `tol_comp: 1e-10` (the default 1e-8 gives ~1e-4 accuracy on degenerate
//! problems, see `tests/against_clarabel.rs`).
//!
//! # Limitations
//! * Degenerate QPs where an active constraint is fixed by data (an exact equality or a tight
//!   bound on a state that no input influences, next to other tight rows) make the
//!   multipliers non-unique; the interior point then stalls and reports `MaxIterations` or
//!   `NumericalError` instead of `Solved`. Equalities are handled exactly for inputs and by a
//!   regularised step elsewhere, which is accurate as long as the equality rows are not
//!   dependent on active inequalities.
//! * Dual infeasibility (an objective unbounded below) is not detected as such.
//! * Accuracy of the trajectory scales with √(gap) on degenerate problems (see
//!   `tests/against_clarabel.rs`); lower `tol_comp` for oracle comparisons.
//!
//! ```
//! use ocp_qp::{OcpQp, OcpSettings, OcpSolution, OcpSolver, SolveStatus, StageDims};
//! // Double integrator, 10 steps, |u| ≤ 1, drive x from (1, 0) to the origin.
//! let dims: Vec<StageDims> = (0..=10).map(|k| StageDims::new(2, if k < 10 { 1 } else { 0 }, 0)).collect();
//! let mut qp = OcpQp::new(&dims).unwrap();
//! qp.x0[0] = 1.0;
//! for (k, st) in qp.stages.iter_mut().enumerate() {
//!     st.Q.fill_with_identity();
//!     if k < 10 {
//!         st.A.copy_from_slice(&[1.0, 0.0, 0.1, 1.0]); // column-major
//!         st.B.copy_from_slice(&[0.005, 0.1]);
//!         st.R[(0, 0)] = 0.1;
//!         st.lbu[0] = -1.0;
//!         st.ubu[0] = 1.0;
//!     }
//! }
//! let mut solver = OcpSolver::new(&dims, OcpSettings::default()).unwrap();
//! let mut sol = OcpSolution::new(&dims);
//! let info = solver.solve(&qp, &mut sol);
//! assert_eq!(info.status, SolveStatus::Solved);
//! assert!(sol.u[0][0] >= -1.0 - 1e-8);
//! ```
#![warn(missing_docs)]
// Index loops mirror the stage-wise formulas (several arrays indexed by one constraint index).
#![allow(clippy::needless_range_loop)]

mod kernels;
#[cfg(feature = "oracle")]
pub mod oracle;
mod qp;
mod solver;
#[cfg(feature = "testing")]
pub mod testing;

/// The nalgebra version of the data types, re-exported so that consumers match it.
pub use nalgebra;
pub use qp::{INF, OcpError, OcpQp, Stage, StageDims};
pub use solver::{OcpSettings, OcpSolution, OcpSolver, SolveInfo, SolveStatus, WarmStart};
