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
//! * [`oracle`]: the same QP as one sparse conic problem for Clarabel, to check our solver in
//!   the tests of every crate.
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
pub mod oracle;
mod qp;
mod solver;
pub mod testing;

/// The nalgebra version of the data types, re-exported so that consumers match it.
pub use nalgebra;
pub use qp::{INF, OcpError, OcpQp, Stage, StageDims};
pub use solver::{OcpSettings, OcpSolution, OcpSolver, SolveInfo, SolveStatus, WarmStart};
