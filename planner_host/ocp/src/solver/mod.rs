//! Primal-dual interior-point solver (Mehrotra predictor-corrector) with a Riccati recursion.
//!
//! # Method
//! Every inequality side with a finite bound gets a slack `t ≥ 0` and a multiplier `λ ≥ 0`
//! (`G z − lb = t_l`, `ub − G z = t_u`, `G` a unit row for a box bound or a row of `[D C]`).
//! Eliminating `t` and `λ` from the Newton system leaves an equality-constrained LQ problem whose
//! Hessian is the stage Hessian plus `Gᵀ W G`, `W = λ/t` (diagonal for boxes, a sparse rank-`ng`
//! term for general rows). That LQ problem is solved by a Riccati recursion in
//! `O(N·(nx+nu)³)`: per stage one product `P·[B A]`, one `[B A]ᵀ(P·[B A])`, and a partial Cholesky
//! that factors `R + BᵀPB` and leaves the next `P` as its Schur complement. The predictor and
//! the corrector share the factorisation; only the vector recursion is repeated. Primal and dual
//! steps use one step length (fraction to the boundary `step_fraction`).
//!
//! The iterate may violate the dynamics and the inequalities (infeasible start): residuals are
//! driven to zero by the Newton steps, so any warm start (shifted, perturbed) is accepted.
//!
//! # Infeasibility
//! When the problem is primal infeasible the multipliers `(π, λ)` grow without bound and their
//! direction approaches a Farkas certificate: `Eᵀπ + Gᵀ(λ_u − λ_l) ≈ 0` (no cost term) with
//! `φ = Σ πₖᵀbₖ + Σ λ_l·lb − λ_u·ub > 0`. Every iteration the solver evaluates that certificate
//! on the current multipliers; because `φ ≤ ‖Eᵀπ + Gᵀ(λ_u−λ_l)‖₁ · ‖z‖∞` holds at every feasible
//! point `z`, a certificate with `φ ≥ infeasibility_ratio · ‖…‖₁` proves that any feasible point
//! has `‖z‖∞ ≥ infeasibility_ratio`; the solver then stops with [`SolveStatus::Infeasible`].
//! The multipliers of the full Newton step are tested the same way whenever the step is short
//! (on infeasible problems the slacks of the conflicting rows collapse before the multipliers
//! grow large). When the iteration breaks down (failed factorisation, overflow, or the
//! iteration cap with the primal residual still large) a weaker, scale-relative certificate is
//! accepted: every feasible point would have to be 1000 times larger than the iterate
//! (`φ/‖…‖₁ ≥ 1e3·(1 + ‖z‖∞)`).
//! Contradictory bounds (`lb > ub` on one row) are reported at once. Dual infeasibility
//! (unbounded objective) is not detected: it shows up as a failed factorisation
//! ([`SolveStatus::NumericalError`]) or [`SolveStatus::MaxIterations`].
//!
//! # Allocation
//! [`OcpSolver::new`] sizes every buffer; [`OcpSolver::solve`] never touches the heap (tested
//! with a counting allocator).
#![allow(non_snake_case)]

mod line_search;
mod residuals;
mod riccati;
mod settings;
mod solution;
mod workspace;

pub use settings::{OcpSettings, SolveInfo, SolveStatus, WarmStart};
pub use solution::OcpSolution;

use crate::kernels::Kernels;
use crate::qp::{OcpError, OcpQp, StageDims, check_dims};
use residuals::{Residuals, data_scales};
use workspace::StageWork;

/// Structure-exploiting interior-point solver for [`OcpQp`]s of fixed stage sizes.
#[derive(Clone, Debug)]
pub struct OcpSolver {
    dims: Vec<StageDims>,
    settings: OcpSettings,
    work: Vec<StageWork>,
    kernels: Kernels,
}

impl OcpSolver {
    /// Builds a solver for QPs with these stage sizes (`dims.len() = N + 1`); all buffers are
    /// allocated here.
    pub fn new(dims: &[StageDims], settings: OcpSettings) -> Result<Self, OcpError> {
        check_dims(dims)?;
        settings.validate()?;
        let n = dims.len();
        let work = (0..n)
            .map(|k| StageWork::new(dims[k], if k + 1 < n { dims[k + 1].nx } else { 0 }))
            .collect();
        Ok(Self {
            dims: dims.to_vec(),
            settings,
            work,
            kernels: Kernels::detect(),
        })
    }

    /// The stage sizes this solver was built for.
    pub fn dims(&self) -> &[StageDims] {
        &self.dims
    }

    /// Current settings.
    pub fn settings(&self) -> &OcpSettings {
        &self.settings
    }

    /// Replaces the settings (validated; no reallocation).
    pub fn set_settings(&mut self, settings: OcpSettings) -> Result<(), OcpError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// Forces the portable (non-AVX2) kernels; for tests that compare both builds.
    #[doc(hidden)]
    pub fn use_portable_kernels(&mut self) {
        self.kernels = Kernels::portable();
    }

    /// Solves `qp`. `sol` is read as the warm start (per [`OcpSettings::warm_start`]) and
    /// overwritten with the result when the status is `Solved` or `MaxIterations`. Never
    /// allocates; never panics on bad data (shape mismatches give `InvalidProblem`).
    pub fn solve(&mut self, qp: &OcpQp, sol: &mut OcpSolution) -> SolveInfo {
        let fail = |status, iterations| SolveInfo {
            status,
            iterations,
            objective: f64::NAN,
            primal_residual: f64::NAN,
            dual_residual: f64::NAN,
            mu: f64::NAN,
        };
        if qp.check_shapes(&self.dims).is_err() || !self.solution_shapes_ok(sol) {
            return fail(SolveStatus::InvalidProblem, 0);
        }
        if !self.gather_constraints(qp) {
            return fail(SolveStatus::Infeasible, 0);
        }
        let (scale_dual, scale_primal) = data_scales(qp);
        self.initialize(qp, sol);
        let s = self.settings;
        let mut iterations = 0;
        let mut status = SolveStatus::MaxIterations;
        let mut res = Residuals::default();
        // When the iteration breaks down (failed factorisation, overflow, iteration cap with the
        // primal residual still large) while the multipliers diverge, their certificate is
        // accepted at a weaker, scale-relative level: every feasible point would have to be
        // STALL_RATIO times larger than the iterate.
        const STALL_RATIO: f64 = 1e3;
        let primal_tol = |r: &Residuals| s.tol_primal * scale_primal.max(1.0 + r.primal_scale);
        let diverged = |r: &Residuals| {
            r.eq.max(r.ineq) > primal_tol(r) && r.cert_ratio >= STALL_RATIO * (1.0 + r.z_max)
        };
        loop {
            let prev = res;
            res = self.residuals(qp, s.infeasibility_ratio);
            if !res.finite {
                let status = if diverged(&prev) {
                    SolveStatus::Infeasible
                } else {
                    SolveStatus::NumericalError
                };
                return fail(status, iterations);
            }
            // Tolerances relative to the data and to the terms that cancel in each residual, so
            // that rounding in large multipliers or states cannot block convergence.
            if res.stat <= s.tol_dual * scale_dual.max(1.0 + res.dual_scale)
                && res.eq.max(res.ineq) <= s.tol_primal * scale_primal.max(1.0 + res.primal_scale)
                && res.mu <= s.tol_comp
            {
                status = SolveStatus::Solved;
                break;
            }
            if res.infeasible {
                return fail(SolveStatus::Infeasible, iterations);
            }
            if iterations >= s.max_iter {
                if diverged(&res) {
                    return fail(SolveStatus::Infeasible, iterations);
                }
                break;
            }
            iterations += 1;
            // A pivot lost to rounding (slacks near 0 make W = λ/t huge) is retried with a
            // stronger pivot regularisation: the step is then inexact, which the next residual
            // evaluation corrects.
            if !self.factorize(s.reg)
                && !self.factorize(s.reg.max(1e-8))
                && !self.factorize(s.reg.max(1e-5))
            {
                let status = if diverged(&res) {
                    SolveStatus::Infeasible
                } else {
                    SolveStatus::NumericalError
                };
                return fail(status, iterations);
            }
            // Predictor (affine scaling): target complementarity 0.
            self.set_comp_rhs(None);
            self.solve_newton(qp);
            let alpha_aff = self.max_step().min(1.0);
            let m = self.active_count();
            if m > 0 {
                let mu_aff = self.mu_after(alpha_aff) / m as f64;
                let sigma = (mu_aff / res.mu).clamp(0.0, 1.0).powi(3);
                self.set_comp_rhs(Some(sigma * res.mu));
                self.solve_newton(qp);
            }
            let mut alpha = (s.step_fraction * self.max_step()).min(1.0);
            if m > 0 && self.mu_after(alpha) / m as f64 > res.mu {
                // Safeguard: the second-order correction can overshoot on degenerate problems
                // (the step then raises complementarity and the iteration cycles). Fall back to
                // a plain centred Newton step towards 0.1·μ, which is a descent direction for it.
                self.set_comp_rhs_centred(0.1 * res.mu);
                self.solve_newton(qp);
                alpha = (s.step_fraction * self.max_step()).min(1.0);
            }
            if alpha < 0.1
                && m > 0
                && res.eq.max(res.ineq) > primal_tol(&res)
                && self.full_step_certifies(qp, s.infeasibility_ratio, STALL_RATIO)
            {
                return fail(SolveStatus::Infeasible, iterations);
            }
            self.take_step(alpha);
        }
        let objective = self.objective(qp);
        if !objective.is_finite() {
            return fail(SolveStatus::NumericalError, iterations);
        }
        self.write_solution(sol);
        SolveInfo {
            status,
            iterations,
            objective,
            primal_residual: res.eq.max(res.ineq),
            dual_residual: res.stat,
            mu: res.mu,
        }
    }
}
