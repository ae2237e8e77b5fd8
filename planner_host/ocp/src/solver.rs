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

use crate::kernels::Kernels;
use crate::qp::{OcpError, OcpQp, StageDims, check_dims, finite_lower, finite_upper};
use nalgebra::DVector;

/// How [`OcpSolver::solve`] initialises its iterate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WarmStart {
    /// From zero states and inputs (`x_0 = x0`), zero multipliers, slacks from `mu0`.
    Cold,
    /// States, inputs and dynamics multipliers from the `OcpSolution` passed to `solve` (e.g.
    /// the previous SQP solution shifted by one node); inequality slacks and multipliers are
    /// rebuilt from that trajectory and `mu0`. The robust choice for SQP-RTI.
    Primal,
    /// As `Primal`, and also the inequality slacks/multipliers of the solution, floored at
    /// `warm_start_floor` (an interior point cannot start on the boundary). Fewest iterations
    /// when the active set barely changes; can be slower than `Primal` when it does.
    PrimalDual,
}

/// Solver settings. `OcpSettings::default()` is tuned for the MPCs of this project.
///
/// Tuning hints: for SQP-RTI use `warm_start: WarmStart::Primal` (or `PrimalDual`) and a small
/// `max_iter` (10–15): the status is then `MaxIterations` when the cap is hit, with a usable but
/// less accurate iterate. Lower `mu0` (e.g. 1) for problems scaled to O(1) multipliers or when
/// warm starting close to the solution; raise it (1e3) when the weights are very large. Tolerances are relative to
/// `1 + ‖data‖∞` of the respective residual's data (see the field docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OcpSettings {
    /// Iteration cap (default 50). Each iteration is one Riccati factorisation plus two solves.
    pub max_iter: usize,
    /// Stationarity tolerance, relative to `1 + max ‖q, r‖∞` (default 1e-8).
    pub tol_dual: f64,
    /// Dynamics and inequality residual tolerance, relative to `1 + max ‖b, x0‖∞` (default 1e-8).
    pub tol_primal: f64,
    /// Mean complementarity `tᵀλ/m` tolerance (default 1e-8).
    pub tol_comp: f64,
    /// Initial barrier parameter: slacks start at `max(slack, √mu0)` with multipliers `mu0/t`
    /// (default 100, i.e. slacks ≥ 10 and multipliers ≤ 10: a start far inside the bounds that
    /// suits multipliers of the size of the MPCs' force and tracking costs).
    pub mu0: f64,
    /// Initialisation (default [`WarmStart::Cold`]).
    pub warm_start: WarmStart,
    /// Floor of warm-started slacks and multipliers with [`WarmStart::PrimalDual`] (default 1e-2;
    /// lower is closer to the previous solution, higher recovers faster from active-set changes).
    pub warm_start_floor: f64,
    /// Regularisation added to each Cholesky pivot of `R + BᵀPB` (default 1e-10); keeps
    /// semidefinite input costs factorable.
    pub reg: f64,
    /// Primal-dual regularisation of equality rows (default 1e-9): their Newton step uses the
    /// weight `1/eq_reg`; smaller is closer to an exact Newton step, larger is better conditioned.
    pub eq_reg: f64,
    /// Fraction of the step to the boundary of `t, λ ≥ 0` (default 0.995).
    pub step_fraction: f64,
    /// Infeasibility certificate threshold (default 1e8): stop as infeasible once the
    /// multipliers prove that every feasible point has `‖z‖∞` above this.
    pub infeasibility_ratio: f64,
}

impl Default for OcpSettings {
    fn default() -> Self {
        Self {
            max_iter: 50,
            tol_dual: 1e-8,
            tol_primal: 1e-8,
            tol_comp: 1e-8,
            mu0: 100.0,
            warm_start: WarmStart::Cold,
            warm_start_floor: 1e-2,
            reg: 1e-10,
            eq_reg: 1e-9,
            step_fraction: 0.995,
            infeasibility_ratio: 1e8,
        }
    }
}

impl OcpSettings {
    fn validate(&self) -> Result<(), OcpError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if self.max_iter == 0 {
            return Err(OcpError::InvalidSetting("max_iter must be ≥ 1"));
        }
        if !pos(self.tol_dual) || !pos(self.tol_primal) || !pos(self.tol_comp) {
            return Err(OcpError::InvalidSetting(
                "tolerances must be finite and > 0",
            ));
        }
        if !pos(self.mu0) {
            return Err(OcpError::InvalidSetting("mu0 must be finite and > 0"));
        }
        if !pos(self.warm_start_floor) {
            return Err(OcpError::InvalidSetting(
                "warm_start_floor must be finite and > 0",
            ));
        }
        if !pos(self.eq_reg) {
            return Err(OcpError::InvalidSetting("eq_reg must be finite and > 0"));
        }
        if !(self.reg.is_finite() && self.reg >= 0.0) {
            return Err(OcpError::InvalidSetting("reg must be finite and ≥ 0"));
        }
        if !(self.step_fraction > 0.0 && self.step_fraction < 1.0) {
            return Err(OcpError::InvalidSetting("step_fraction must be in (0, 1)"));
        }
        if self.infeasibility_ratio.is_nan() || self.infeasibility_ratio <= 1.0 {
            return Err(OcpError::InvalidSetting("infeasibility_ratio must be > 1"));
        }
        Ok(())
    }
}

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolveStatus {
    /// All tolerances met; the solution holds the optimum.
    Solved,
    /// `max_iter` reached; the solution holds the last (finite) iterate.
    MaxIterations,
    /// Primal infeasibility proven (see the module docs); the solution is left unchanged.
    Infeasible,
    /// A factorisation failed or a non-finite number appeared (indefinite cost, data with
    /// NaN/∞ in a matrix); the solution is left unchanged.
    NumericalError,
    /// The QP's shapes differ from the solver's dimensions; the solution is left unchanged.
    InvalidProblem,
}

/// Summary of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveInfo {
    /// Outcome.
    pub status: SolveStatus,
    /// Interior-point iterations performed (factorisations).
    pub iterations: usize,
    /// Objective at the returned iterate (NaN when nothing was returned).
    pub objective: f64,
    /// Largest dynamics or inequality residual (∞-norm) at the returned iterate.
    pub primal_residual: f64,
    /// Largest stationarity residual (∞-norm) at the returned iterate.
    pub dual_residual: f64,
    /// Mean complementarity `tᵀλ/m` at the returned iterate (0 without inequalities).
    pub mu: f64,
}

/// Primal-dual solution, also the warm-start input.
///
/// Inequality vectors of stage k have length `nu + nx + ng` and the layout
/// `[u bounds (nu), x bounds (nx), general rows (ng)]`; sides with infinite bounds hold 0.
#[derive(Clone, Debug, PartialEq)]
pub struct OcpSolution {
    /// States `x_0..=x_N` (`x_0 = x0`).
    pub x: Vec<DVector<f64>>,
    /// Inputs `u_0..u_{N-1}` plus an empty `u_N` (the terminal stage has `nu = 0`).
    pub u: Vec<DVector<f64>>,
    /// Dynamics multipliers `π_0..π_{N-1}` (`π_k` has `nx_{k+1}` entries; it is the gradient of
    /// the optimal cost-to-go at `x_{k+1}`).
    pub pi: Vec<DVector<f64>>,
    /// Multipliers of the lower sides (≥ 0).
    pub lam_lb: Vec<DVector<f64>>,
    /// Multipliers of the upper sides (≥ 0).
    pub lam_ub: Vec<DVector<f64>>,
    /// Slacks of the lower sides (`G z − lb`).
    pub t_lb: Vec<DVector<f64>>,
    /// Slacks of the upper sides (`ub − G z`).
    pub t_ub: Vec<DVector<f64>>,
}

impl OcpSolution {
    /// A zero solution of the given stage sizes.
    pub fn new(dims: &[StageDims]) -> Self {
        let n = dims.len();
        let nc = |d: &StageDims| d.nu + d.nx + d.ng;
        Self {
            x: dims.iter().map(|d| DVector::zeros(d.nx)).collect(),
            u: dims.iter().map(|d| DVector::zeros(d.nu)).collect(),
            pi: (1..n).map(|k| DVector::zeros(dims[k].nx)).collect(),
            lam_lb: dims.iter().map(|d| DVector::zeros(nc(d))).collect(),
            lam_ub: dims.iter().map(|d| DVector::zeros(nc(d))).collect(),
            t_lb: dims.iter().map(|d| DVector::zeros(nc(d))).collect(),
            t_ub: dims.iter().map(|d| DVector::zeros(nc(d))).collect(),
        }
    }

    /// Shifts the trajectory one stage towards the start (for warm starting the next receding
    /// horizon problem): stage k takes stage k+1's values where the sizes agree; the last
    /// stages keep theirs (a repeat of the tail). No allocation.
    pub fn shift(&mut self) {
        fn shift_vecs(v: &mut [DVector<f64>]) {
            for k in 0..v.len().saturating_sub(1) {
                let (a, b) = v.split_at_mut(k + 1);
                if a[k].len() == b[0].len() {
                    a[k].copy_from(&b[0]);
                }
            }
        }
        shift_vecs(&mut self.x);
        let n = self.u.len();
        if n >= 2 {
            shift_vecs(&mut self.u[..n - 1]);
        }
        shift_vecs(&mut self.pi);
        shift_vecs(&mut self.lam_lb);
        shift_vecs(&mut self.lam_ub);
        shift_vecs(&mut self.t_lb);
        shift_vecs(&mut self.t_ub);
    }
}

/// Work buffers of one stage (column-major flat matrices).
#[derive(Clone, Debug)]
struct StageWork {
    nx: usize,
    nu: usize,
    ng: usize,
    nx1: usize,
    nz: usize,
    nc: usize,
    // Constraint data gathered at the start of each solve.
    lb: Vec<f64>,
    ub: Vec<f64>,
    has_l: Vec<bool>,
    has_u: Vec<bool>,
    // Inputs with equal bounds (e.g. zero swing-leg forces): held fixed and eliminated from the
    // Riccati factorisation instead of being squeezed between two barriers, which would make
    // W = λ/t blow up and ruin the conditioning near the solution.
    fixed: Vec<bool>,
    // Equality rows (equal finite bounds on a state or a general row, e.g. stance feet that must
    // not move): a free multiplier `nu_eq` and a primal-dual regularised Newton step
    // (weight 1/eq_reg) instead of two barriers that would have to close a zero-width gap.
    eq: Vec<bool>,
    nu_eq: Vec<f64>,
    r_e: Vec<f64>,
    dnu: Vec<f64>,
    // Raw stationarity of each fixed input (= its equality multiplier, sign per `lam_lb`).
    fix_mult: Vec<f64>,
    // Sparse rows of [D C] (column index into z = [u; x]).
    g_ptr: Vec<usize>,
    g_idx: Vec<usize>,
    g_val: Vec<f64>,
    // Iterate.
    z: Vec<f64>,
    pi: Vec<f64>,
    t_l: Vec<f64>,
    lam_l: Vec<f64>,
    t_u: Vec<f64>,
    lam_u: Vec<f64>,
    // Residuals.
    r_d: Vec<f64>,
    cert: Vec<f64>,
    r_dyn: Vec<f64>,
    r_pl: Vec<f64>,
    r_pu: Vec<f64>,
    rc_l: Vec<f64>,
    rc_u: Vec<f64>,
    // Step.
    dz: Vec<f64>,
    dpi: Vec<f64>,
    dt_l: Vec<f64>,
    dlam_l: Vec<f64>,
    dt_u: Vec<f64>,
    dlam_u: Vec<f64>,
    // Riccati.
    ba: Vec<f64>,
    // [B A] by columns (row indices and values), used instead of the dense products when the
    // dynamics Jacobians are sparse (e.g. integrators, forces entering only the velocity rows).
    ba_ptr: Vec<usize>,
    ba_idx: Vec<usize>,
    ba_val: Vec<f64>,
    ba_sparse: bool,
    // Lower triangle of the stage Hessian [R Sᵀ; S Q] (z = [u; x], ld nz), copied once per
    // solve; each factorisation starts from it.
    h0: Vec<f64>,
    // [B A]ᵀ (nz × nx1), so that [B A]ᵀ·(P·[B A]) runs as a column-oriented product.
    bat: Vec<f64>,
    pba: Vec<f64>,
    m: Vec<f64>,
    p_mat: Vec<f64>,
    gt: Vec<f64>,
    pb: Vec<f64>,
    p_vec: Vec<f64>,
    tmp: Vec<f64>,
}

impl StageWork {
    fn new(d: StageDims, nx1: usize) -> Self {
        let nz = d.nu + d.nx;
        let nc = nz + d.ng;
        let z = |n: usize| vec![0.0; n];
        Self {
            nx: d.nx,
            nu: d.nu,
            ng: d.ng,
            nx1,
            nz,
            nc,
            lb: z(nc),
            ub: z(nc),
            has_l: vec![false; nc],
            has_u: vec![false; nc],
            fixed: vec![false; d.nu],
            eq: vec![false; nc],
            nu_eq: z(nc),
            r_e: z(nc),
            dnu: z(nc),
            fix_mult: vec![0.0; d.nu],
            g_ptr: vec![0; d.ng + 1],
            g_idx: Vec::with_capacity(d.ng * nz),
            g_val: Vec::with_capacity(d.ng * nz),
            z: z(nz),
            pi: z(nx1),
            t_l: z(nc),
            lam_l: z(nc),
            t_u: z(nc),
            lam_u: z(nc),
            r_d: z(nz),
            cert: z(nz),
            r_dyn: z(nx1),
            r_pl: z(nc),
            r_pu: z(nc),
            rc_l: z(nc),
            rc_u: z(nc),
            dz: z(nz),
            dpi: z(nx1),
            dt_l: z(nc),
            dlam_l: z(nc),
            dt_u: z(nc),
            dlam_u: z(nc),
            ba: z(nx1 * nz),
            bat: z(nx1 * nz),
            h0: z(nz * nz),
            ba_ptr: vec![0; nz + 1],
            ba_idx: Vec::with_capacity(nx1 * nz),
            ba_val: Vec::with_capacity(nx1 * nz),
            ba_sparse: false,
            pba: z(nx1 * nz),
            m: z(nz * nz),
            p_mat: z(d.nx * d.nx),
            gt: z(nz),
            pb: z(nx1),
            p_vec: z(d.nx),
            tmp: z(nz.max(nx1)),
        }
    }

    /// `G_i · v` for constraint `i` (box or general row) and a vector `v` over `z`.
    #[inline]
    fn g_row_dot(&self, i: usize, v: &[f64]) -> f64 {
        if i < self.nz {
            v[i]
        } else {
            let r = i - self.nz;
            let mut s = 0.0;
            for p in self.g_ptr[r]..self.g_ptr[r + 1] {
                s += self.g_val[p] * v[self.g_idx[p]];
            }
            s
        }
    }
}

/// `out += G_iᵀ · wt` for the constraint rows of a stage (a free function so that callers can
/// borrow the output from another field of the same stage).
#[inline]
fn g_row_axpy(
    nz: usize,
    ptr: &[usize],
    idx: &[usize],
    val: &[f64],
    i: usize,
    wt: f64,
    out: &mut [f64],
) {
    if i < nz {
        out[i] += wt;
    } else {
        let r = i - nz;
        for p in ptr[r]..ptr[r + 1] {
            out[idx[p]] += val[p] * wt;
        }
    }
}

/// Structure-exploiting interior-point solver for [`OcpQp`]s of fixed stage sizes.
#[derive(Clone, Debug)]
pub struct OcpSolver {
    dims: Vec<StageDims>,
    settings: OcpSettings,
    work: Vec<StageWork>,
    kernels: Kernels,
}

/// Scalars of one residual evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct Residuals {
    stat: f64,
    eq: f64,
    ineq: f64,
    mu: f64,
    finite: bool,
    infeasible: bool,
    /// Largest term summed into the stationarity residual (for the relative tolerance).
    dual_scale: f64,
    /// Largest term of the primal residuals.
    primal_scale: f64,
    /// Sum of all residual entries (NaN detector).
    sum: f64,
    /// Farkas value over the ℓ1 norm of the certificate residual (a lower bound on ‖z‖∞ of
    /// every feasible point); 0 when the multipliers certify nothing.
    cert_ratio: f64,
    /// ‖z‖∞ of the current iterate.
    z_max: f64,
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

    fn solution_shapes_ok(&self, sol: &OcpSolution) -> bool {
        let n = self.dims.len();
        if sol.x.len() != n
            || sol.u.len() != n
            || sol.pi.len() != n - 1
            || sol.lam_lb.len() != n
            || sol.lam_ub.len() != n
            || sol.t_lb.len() != n
            || sol.t_ub.len() != n
        {
            return false;
        }
        self.work.iter().enumerate().all(|(k, w)| {
            sol.x[k].len() == w.nx
                && sol.u[k].len() == w.nu
                && (k + 1 == n || sol.pi[k].len() == w.nx1)
                && sol.lam_lb[k].len() == w.nc
                && sol.lam_ub[k].len() == w.nc
                && sol.t_lb[k].len() == w.nc
                && sol.t_ub[k].len() == w.nc
        })
    }

    /// Copies bounds and the sparse rows of `[D C]`; false when some `lb > ub` (infeasible).
    fn gather_constraints(&mut self, qp: &OcpQp) -> bool {
        let mut consistent = true;
        for (k, (w, st)) in self.work.iter_mut().zip(&qp.stages).enumerate() {
            let (nu, nx, nz) = (w.nu, w.nx, w.nz);
            for j in 0..nu {
                w.lb[j] = st.lbu[j];
                w.ub[j] = st.ubu[j];
            }
            for j in 0..nx {
                w.lb[nu + j] = st.lbx[j];
                w.ub[nu + j] = st.ubx[j];
            }
            for i in 0..w.ng {
                w.lb[nz + i] = st.lg[i];
                w.ub[nz + i] = st.ug[i];
            }
            for i in 0..w.nc {
                // x_0 is fixed data: its bounds are not constraints of the QP.
                let dropped = k == 0 && i >= nu && i < nz;
                w.has_l[i] = !dropped && finite_lower(w.lb[i]);
                w.has_u[i] = !dropped && finite_upper(w.ub[i]);
                if w.has_l[i] && w.has_u[i] && w.lb[i] > w.ub[i] {
                    consistent = false;
                }
                let tight = 1e-12 * (1.0 + w.lb[i].abs());
                let equal = w.has_l[i] && w.has_u[i] && (w.ub[i] - w.lb[i]).abs() <= tight;
                if i < nu {
                    w.fixed[i] = equal;
                }
                w.eq[i] = equal && i >= nu;
                if equal {
                    w.has_l[i] = false;
                    w.has_u[i] = false;
                }
            }
            w.g_idx.clear();
            w.g_val.clear();
            w.g_ptr[0] = 0;
            let d = st.D.as_slice();
            let c = st.C.as_slice();
            let ng = w.ng;
            for i in 0..ng {
                for j in 0..nu {
                    let v = d[j * ng + i];
                    if v != 0.0 {
                        w.g_idx.push(j);
                        w.g_val.push(v);
                    }
                }
                for j in 0..nx {
                    let v = c[j * ng + i];
                    if v != 0.0 {
                        w.g_idx.push(nu + j);
                        w.g_val.push(v);
                    }
                }
                w.g_ptr[i + 1] = w.g_idx.len();
            }
            let m = &mut w.h0;
            m.fill(0.0);
            let nf = if k == 0 { nu } else { nz };
            // Lower triangle of [R Sᵀ... ; S Q] in z = [u; x] order, ld = nz.
            let r_s = st.R.as_slice();
            for j in 0..nu {
                for i in j..nu {
                    m[j * nz + i] = r_s[j * nu + i];
                }
            }
            if nf == nz {
                let s_s = st.S.as_slice();
                let q_s = st.Q.as_slice();
                for j in 0..nu {
                    for i in 0..nx {
                        m[j * nz + nu + i] = s_s[i * nu + j];
                    }
                }
                for j in 0..nx {
                    for i in j..nx {
                        m[(nu + j) * nz + nu + i] = q_s[j * nx + i];
                    }
                }
            }
            // [B A] as one nx1 × nz block.
            let nx1 = w.nx1;
            w.ba[..nx1 * nu].copy_from_slice(st.B.as_slice());
            w.ba[nx1 * nu..nx1 * nz].copy_from_slice(st.A.as_slice());
            w.ba_idx.clear();
            w.ba_val.clear();
            for j in 0..nz {
                for i in 0..nx1 {
                    let v = w.ba[j * nx1 + i];
                    w.bat[i * nz + j] = v;
                    if v != 0.0 {
                        w.ba_idx.push(i);
                        w.ba_val.push(v);
                    }
                }
                w.ba_ptr[j + 1] = w.ba_idx.len();
            }
            // Below ~1/4 density the column-sparse products beat the blocked dense kernels.
            w.ba_sparse = 4 * w.ba_idx.len() < nx1 * nz;
        }
        consistent
    }

    fn initialize(&mut self, qp: &OcpQp, sol: &OcpSolution) {
        let s = self.settings;
        let n = self.work.len();
        for k in 0..n {
            let w = &mut self.work[k];
            let nu = w.nu;
            match s.warm_start {
                WarmStart::Cold => {
                    w.z.fill(0.0);
                    w.pi.fill(0.0);
                }
                WarmStart::Primal | WarmStart::PrimalDual => {
                    w.z[..nu].copy_from_slice(sol.u[k].as_slice());
                    w.z[nu..].copy_from_slice(sol.x[k].as_slice());
                    if k + 1 < n {
                        w.pi.copy_from_slice(sol.pi[k].as_slice());
                    }
                }
            }
            if k == 0 {
                w.z[nu..].copy_from_slice(qp.x0.as_slice());
            }
            for j in 0..nu {
                if w.fixed[j] {
                    w.z[j] = w.lb[j];
                }
            }
            let dual = s.warm_start == WarmStart::PrimalDual;
            for i in 0..w.nc {
                w.nu_eq[i] = if dual && w.eq[i] {
                    sol.lam_ub[k][i] - sol.lam_lb[k][i]
                } else {
                    0.0
                };
                if w.has_l[i] {
                    // A side without dual information (t = λ = 0, e.g. a fresh solution) is
                    // initialised as in the primal warm start.
                    if dual && (sol.t_lb[k][i] > 0.0 || sol.lam_lb[k][i] > 0.0) {
                        w.t_l[i] = sol.t_lb[k][i].max(s.warm_start_floor);
                        w.lam_l[i] = sol.lam_lb[k][i].max(s.warm_start_floor);
                    } else {
                        let slack = w.g_row_dot(i, &w.z) - w.lb[i];
                        w.t_l[i] = slack.max(s.mu0.sqrt());
                        w.lam_l[i] = s.mu0 / w.t_l[i];
                    }
                } else {
                    w.t_l[i] = 1.0;
                    w.lam_l[i] = 0.0;
                }
                if w.has_u[i] {
                    // A side without dual information (t = λ = 0, e.g. a fresh solution) is
                    // initialised as in the primal warm start.
                    if dual && (sol.t_ub[k][i] > 0.0 || sol.lam_ub[k][i] > 0.0) {
                        w.t_u[i] = sol.t_ub[k][i].max(s.warm_start_floor);
                        w.lam_u[i] = sol.lam_ub[k][i].max(s.warm_start_floor);
                    } else {
                        let slack = w.ub[i] - w.g_row_dot(i, &w.z);
                        w.t_u[i] = slack.max(s.mu0.sqrt());
                        w.lam_u[i] = s.mu0 / w.t_u[i];
                    }
                } else {
                    w.t_u[i] = 1.0;
                    w.lam_u[i] = 0.0;
                }
            }
        }
    }

    fn active_count(&self) -> usize {
        self.work
            .iter()
            .map(|w| {
                w.has_l.iter().filter(|&&h| h).count() + w.has_u.iter().filter(|&&h| h).count()
            })
            .sum()
    }

    /// Residuals of the KKT system at the current iterate, and the infeasibility certificate test.
    fn residuals(&mut self, qp: &OcpQp, infeasibility_ratio: f64) -> Residuals {
        let kern = self.kernels;
        let n = self.work.len();
        let mut r = Residuals {
            finite: true,
            ..Residuals::default()
        };
        let (mut comp, mut m) = (0.0, 0usize);
        let (mut cert_l1, mut farkas) = (0.0, 0.0);
        for k in 0..n {
            let (head, tail) = self.work.split_at_mut(k);
            let w = &mut tail[0];
            let st = &qp.stages[k];
            let (nu, nx, nz, nx1) = (w.nu, w.nx, w.nz, w.nx1);
            // Dual part: adjoint of the dynamics and of the inequalities.
            w.cert.fill(0.0);
            if nx1 > 0 {
                kern.gemv_t(nx1, nz, &w.ba, nx1, &w.pi, &mut w.cert);
                farkas += kern.dot(&w.pi, st.b.as_slice());
            }
            if k > 0 {
                let prev = &head[k - 1];
                for i in 0..nx {
                    w.cert[nu + i] -= prev.pi[i];
                }
            }
            for i in 0..w.nc {
                if w.eq[i] {
                    let gz = w.g_row_dot(i, &w.z);
                    w.r_e[i] = gz - w.lb[i];
                    r.sum += w.r_e[i];
                    r.ineq = r.ineq.max(w.r_e[i].abs());
                    r.primal_scale = r.primal_scale.max(gz.abs());
                    let d_eff = if k == 0 {
                        w.lb[i] - w.g_x_part(i)
                    } else {
                        w.lb[i]
                    };
                    farkas -= w.nu_eq[i] * d_eff;
                    g_row_axpy(nz, &w.g_ptr, &w.g_idx, &w.g_val, i, w.nu_eq[i], &mut w.cert);
                    continue;
                }
                let dl = if w.has_l[i] { w.lam_l[i] } else { 0.0 };
                let du = if w.has_u[i] { w.lam_u[i] } else { 0.0 };
                if dl != 0.0 || du != 0.0 {
                    g_row_axpy(nz, &w.g_ptr, &w.g_idx, &w.g_val, i, du - dl, &mut w.cert);
                }
            }
            // Primal residuals and complementarity.
            for i in 0..w.nc {
                if w.has_l[i] || w.has_u[i] {
                    let gz = w.g_row_dot(i, &w.z);
                    r.primal_scale = r.primal_scale.max(gz.abs());
                    // At stage 0 the x part is data: the bound shifts by C x0, as in the oracle.
                    if w.has_l[i] {
                        w.r_pl[i] = gz - w.lb[i] - w.t_l[i];
                        r.sum += w.r_pl[i];
                        r.ineq = r.ineq.max(w.r_pl[i].abs());
                        comp += w.t_l[i] * w.lam_l[i];
                        m += 1;
                        let lb_eff = if k == 0 {
                            w.lb[i] - w.g_x_part(i)
                        } else {
                            w.lb[i]
                        };
                        farkas += w.lam_l[i] * lb_eff;
                    }
                    if w.has_u[i] {
                        w.r_pu[i] = w.ub[i] - gz - w.t_u[i];
                        r.sum += w.r_pu[i];
                        r.ineq = r.ineq.max(w.r_pu[i].abs());
                        comp += w.t_u[i] * w.lam_u[i];
                        m += 1;
                        let ub_eff = if k == 0 {
                            w.ub[i] - w.g_x_part(i)
                        } else {
                            w.ub[i]
                        };
                        farkas -= w.lam_u[i] * ub_eff;
                    }
                }
            }
            if k == 0 {
                // x_0 is not a variable: no stationarity in x_0; A_0 x0 acts as offset of b_0.
                w.cert[nu..nz].fill(0.0);
                let mut ax0 = 0.0;
                for i in 0..nx1 {
                    let mut s = 0.0;
                    for j in 0..nx {
                        s += w.ba[(nu + j) * nx1 + i] * w.z[nu + j];
                    }
                    ax0 += w.pi[i] * s;
                }
                farkas += ax0;
            }
            // A fixed input's equality multiplier ν cancels its certificate entry and adds
            // ν·value to the Farkas sum.
            for j in 0..nu {
                if w.fixed[j] {
                    farkas += w.cert[j] * w.lb[j];
                }
            }
            for j in 0..nz {
                if j >= nu || !w.fixed[j] {
                    cert_l1 += w.cert[j].abs();
                }
            }
            // Stationarity: cert + H z + g.
            w.r_d.copy_from_slice(&w.cert);
            kern.symv_lower(nu, st.R.as_slice(), nu, &w.z[..nu], &mut w.r_d[..nu]);
            if k > 0 {
                kern.gemv_n(nu, nx, st.S.as_slice(), nu, &w.z[nu..], &mut w.r_d[..nu]);
                let (ru, rx) = w.r_d.split_at_mut(nu);
                kern.gemv_t(nu, nx, st.S.as_slice(), nu, &w.z[..nu], rx);
                kern.symv_lower(nx, st.Q.as_slice(), nx, &w.z[nu..], rx);
                let _ = ru;
                for j in 0..nx {
                    w.r_d[nu + j] += st.q[j];
                }
            } else {
                kern.gemv_n(nu, nx, st.S.as_slice(), nu, &w.z[nu..], &mut w.r_d[..nu]);
                w.r_d[nu..nz].fill(0.0);
            }
            for j in 0..nu {
                w.r_d[j] += st.r[j];
            }
            for j in 0..nz {
                r.dual_scale = r
                    .dual_scale
                    .max(w.cert[j].abs())
                    .max((w.r_d[j] - w.cert[j]).abs());
            }
            for j in 0..nu {
                if w.fixed[j] {
                    w.fix_mult[j] = w.r_d[j];
                    w.r_d[j] = 0.0;
                }
            }
            for j in 0..nz {
                r.stat = r.stat.max(w.r_d[j].abs());
                // f64::max drops NaN: the plain sum is what catches a NaN anywhere.
                r.sum += w.r_d[j];
            }
            // Dynamics residual A x + B u + b − x_{k+1} (needs the next stage's state).
            if nx1 > 0 {
                w.r_dyn.copy_from_slice(st.b.as_slice());
                kern.gemv_n(nx1, nz, &w.ba, nx1, &w.z, &mut w.r_dyn);
                for &v in &w.r_dyn {
                    r.primal_scale = r.primal_scale.max(v.abs());
                }
            }
        }
        for k in 0..n - 1 {
            let (head, tail) = self.work.split_at_mut(k + 1);
            let w = &mut head[k];
            let next = &tail[0];
            for i in 0..w.nx1 {
                w.r_dyn[i] -= next.z[next.nu + i];
                r.eq = r.eq.max(w.r_dyn[i].abs());
                r.sum += w.r_dyn[i];
            }
        }
        r.mu = if m > 0 { comp / m as f64 } else { 0.0 };
        r.finite = r.sum.is_finite()
            && r.stat.is_finite()
            && r.eq.is_finite()
            && r.ineq.is_finite()
            && r.mu.is_finite()
            && farkas.is_finite();
        r.infeasible = m > 0 && farkas > 0.0 && farkas >= infeasibility_ratio * cert_l1;
        r.cert_ratio = if farkas > 0.0 && cert_l1 > 0.0 {
            farkas / cert_l1
        } else if farkas > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        let mut z_max: f64 = 0.0;
        for w in &self.work {
            for &v in &w.z {
                z_max = z_max.max(v.abs());
            }
        }
        r.z_max = z_max;
        r
    }

    /// Builds the barrier-augmented Hessians and runs the matrix Riccati recursion.
    fn factorize(&mut self, reg: f64) -> bool {
        let kern = self.kernels;
        let n = self.work.len();
        let w_eq = 1.0 / self.settings.eq_reg;
        for k in (0..n).rev() {
            let (head, tail) = self.work.split_at_mut(k + 1);
            let w = &mut head[k];
            let (nu, nx, nz, nx1) = (w.nu, w.nx, w.nz, w.nx1);
            // Stage 0 only factors its inputs: x_0 is fixed, so P_0 is never needed.
            let nf = if k == 0 { nu } else { nz };
            let m = &mut w.m;
            // The stage Hessian (constant during a solve), then the barrier and Riccati terms.
            m.copy_from_slice(&w.h0);
            // Barrier terms Gᵀ W G.
            for i in 0..w.nc {
                let mut wt = 0.0;
                if w.has_l[i] {
                    wt += w.lam_l[i] / w.t_l[i];
                }
                if w.has_u[i] {
                    wt += w.lam_u[i] / w.t_u[i];
                }
                if w.eq[i] {
                    wt = w_eq;
                }
                if wt == 0.0 {
                    continue;
                }
                if i < nz {
                    if i < nf {
                        m[i * nz + i] += wt;
                    }
                } else {
                    let r = i - nz;
                    let (p0, p1) = (w.g_ptr[r], w.g_ptr[r + 1]);
                    for a in p0..p1 {
                        let ca = w.g_idx[a];
                        if ca >= nf {
                            continue;
                        }
                        let va = w.g_val[a] * wt;
                        for b in p0..p1 {
                            let cb = w.g_idx[b];
                            if cb >= ca && cb < nf {
                                m[ca * nz + cb] += va * w.g_val[b];
                            }
                        }
                    }
                }
            }
            if nx1 > 0 {
                let next = &tail[0];
                w.pba[..nx1 * nf].fill(0.0);
                if w.ba_sparse {
                    // P·[B A]: one axpy of a column of P per nonzero of [B A].
                    let p_mat = &next.p_mat;
                    for j in 0..nf {
                        let col = &mut w.pba[j * nx1..(j + 1) * nx1];
                        for p in w.ba_ptr[j]..w.ba_ptr[j + 1] {
                            let (r, v) = (w.ba_idx[p], w.ba_val[p]);
                            let pc = &p_mat[r * nx1..(r + 1) * nx1];
                            for i in 0..nx1 {
                                col[i] += v * pc[i];
                            }
                        }
                    }
                    // [B A]ᵀ·(P·[B A]), lower triangle: sparse column of [B A] against a dense
                    // column of P·[B A].
                    for j in 0..nf {
                        let pc = &w.pba[j * nx1..(j + 1) * nx1];
                        for i in j..nf {
                            let mut acc = 0.0;
                            for p in w.ba_ptr[i]..w.ba_ptr[i + 1] {
                                acc += w.ba_val[p] * pc[w.ba_idx[p]];
                            }
                            m[j * nz + i] += acc;
                        }
                    }
                } else {
                    kern.gemm_nn_blocked(nx1, nf, nx1, &next.p_mat, &w.ba, &mut w.pba, nx1, false);
                    if nf == nz {
                        kern.gemm_nn_blocked(nz, nz, nx1, &w.bat, &w.pba, m, nz, true);
                    } else {
                        kern.gemm_tn_lower(nf, nx1, &w.ba, &w.pba, m, nz);
                    }
                }
            }
            for j in 0..nu {
                if w.fixed[j] {
                    for p in 0..j {
                        m[p * nz + j] = 0.0;
                    }
                    for i in j + 1..nf {
                        m[j * nz + i] = 0.0;
                    }
                    m[j * nz + j] = 1.0;
                }
            }
            if !kern.partial_cholesky(nf, nu, m, nz, reg) {
                return false;
            }
            if k > 0 {
                // P_k: the Schur complement, mirrored to a full symmetric matrix.
                for j in 0..nx {
                    for i in j..nx {
                        let v = m[(nu + j) * nz + nu + i];
                        w.p_mat[j * nx + i] = v;
                        w.p_mat[i * nx + j] = v;
                    }
                }
            }
        }
        true
    }

    /// Complementarity right-hand side: `t∘λ` (predictor, `None`) or
    /// `t∘λ + Δt_aff∘Δλ_aff − σμ` (corrector).
    fn set_comp_rhs(&mut self, target: Option<f64>) {
        for w in &mut self.work {
            for i in 0..w.nc {
                match target {
                    None => {
                        w.rc_l[i] = w.t_l[i] * w.lam_l[i];
                        w.rc_u[i] = w.t_u[i] * w.lam_u[i];
                    }
                    Some(smu) => {
                        w.rc_l[i] = w.t_l[i] * w.lam_l[i] + w.dt_l[i] * w.dlam_l[i] - smu;
                        w.rc_u[i] = w.t_u[i] * w.lam_u[i] + w.dt_u[i] * w.dlam_u[i] - smu;
                    }
                }
            }
        }
    }

    /// Whether the multipliers of the full Newton step (λ clipped at 0) form an infeasibility
    /// certificate. On infeasible problems the slacks of the conflicting rows collapse and the
    /// step length with them, while the *direction* of the dual step already points along the
    /// Farkas certificate; evaluated only when the step is short.
    fn full_step_certifies(
        &mut self,
        qp: &OcpQp,
        infeasibility_ratio: f64,
        stall_ratio: f64,
    ) -> bool {
        for w in &mut self.work {
            for i in 0..w.nx1 {
                w.dpi[i] += w.pi[i];
            }
            for i in 0..w.nc {
                w.rc_l[i] = (w.lam_l[i] + w.dlam_l[i]).max(0.0);
                w.rc_u[i] = (w.lam_u[i] + w.dlam_u[i]).max(0.0);
                w.dnu[i] += w.nu_eq[i];
            }
            std::mem::swap(&mut w.pi, &mut w.dpi);
            std::mem::swap(&mut w.lam_l, &mut w.rc_l);
            std::mem::swap(&mut w.lam_u, &mut w.rc_u);
            std::mem::swap(&mut w.nu_eq, &mut w.dnu);
        }
        let probe = self.residuals(qp, infeasibility_ratio);
        for w in &mut self.work {
            std::mem::swap(&mut w.pi, &mut w.dpi);
            std::mem::swap(&mut w.lam_l, &mut w.rc_l);
            std::mem::swap(&mut w.lam_u, &mut w.rc_u);
            std::mem::swap(&mut w.nu_eq, &mut w.dnu);
            for i in 0..w.nx1 {
                w.dpi[i] -= w.pi[i];
            }
            for i in 0..w.nc {
                w.dnu[i] -= w.nu_eq[i];
            }
        }
        // Called only while the primal residual is large (the probe swaps multipliers only).
        probe.finite && (probe.infeasible || probe.cert_ratio >= stall_ratio * (1.0 + probe.z_max))
    }

    /// Complementarity right-hand side `t∘λ − target` (no second-order term).
    fn set_comp_rhs_centred(&mut self, target: f64) {
        for w in &mut self.work {
            for i in 0..w.nc {
                w.rc_l[i] = w.t_l[i] * w.lam_l[i] - target;
                w.rc_u[i] = w.t_u[i] * w.lam_u[i] - target;
            }
        }
    }

    /// Solves the Newton system for the current right-hand sides (factorisation reused).
    fn solve_newton(&mut self, _qp: &OcpQp) {
        let kern = self.kernels;
        let n = self.work.len();
        let w_eq = 1.0 / self.settings.eq_reg;
        // Gradient of the condensed LQ problem.
        for w in &mut self.work {
            w.gt.copy_from_slice(&w.r_d);
            for i in 0..w.nc {
                let mut c = 0.0;
                if w.has_l[i] {
                    c += (w.rc_l[i] + w.lam_l[i] * w.r_pl[i]) / w.t_l[i];
                }
                if w.has_u[i] {
                    c -= (w.rc_u[i] + w.lam_u[i] * w.r_pu[i]) / w.t_u[i];
                }
                if w.eq[i] {
                    c = w.r_e[i] * w_eq;
                }
                if c != 0.0 {
                    g_row_axpy(w.nz, &w.g_ptr, &w.g_idx, &w.g_val, i, c, &mut w.gt);
                }
            }
        }
        // Backward vector recursion.
        for k in (0..n).rev() {
            let (head, tail) = self.work.split_at_mut(k + 1);
            let w = &mut head[k];
            let (nu, nz, nx1) = (w.nu, w.nz, w.nx1);
            let nf = if k == 0 { nu } else { nz };
            if nx1 > 0 {
                let next = &tail[0];
                // pb = P_{k+1} b̃ + p_{k+1}, with the linearised dynamics
                // Δx_{k+1} = [B A] Δz + b̃ and b̃ = r_dyn (the Newton step closes the gap).
                w.pb.copy_from_slice(&next.p_vec);
                for i in 0..nx1 {
                    w.tmp[i] = w.r_dyn[i];
                }
                kern.gemv_n(nx1, nx1, &next.p_mat, nx1, &w.tmp[..nx1], &mut w.pb);
                kern.gemv_t(nx1, nf, &w.ba, nx1, &w.pb, &mut w.gt[..nf]);
            }
            for j in 0..nu {
                if w.fixed[j] {
                    w.gt[j] = 0.0;
                }
            }
            kern.trsv_ln(nu, &w.m, nz, &mut w.gt[..nu]);
            if k > 0 {
                // p_k = ge_x − L21 l.
                let nx = w.nx;
                w.p_vec.copy_from_slice(&w.gt[nu..nz]);
                for j in 0..nu {
                    let lj = w.gt[j];
                    let col = &w.m[j * nz + nu..j * nz + nz];
                    for i in 0..nx {
                        w.p_vec[i] -= col[i] * lj;
                    }
                }
            }
        }
        // Forward recursion.
        for k in 0..n {
            let (head, tail) = self.work.split_at_mut(k + 1);
            let w = &mut head[k];
            let (nu, nx, nz, nx1) = (w.nu, w.nx, w.nz, w.nx1);
            if k == 0 {
                w.dz[nu..].fill(0.0);
            }
            // du = −L11⁻ᵀ (l + L21ᵀ dx).
            let (du, dx) = w.dz.split_at_mut(nu);
            du.copy_from_slice(&w.gt[..nu]);
            if k > 0 {
                for j in 0..nu {
                    du[j] += kern.dot(&w.m[j * nz + nu..j * nz + nz], &dx[..nx]);
                }
            }
            kern.trsv_lt(nu, &w.m, nz, du);
            for v in du.iter_mut() {
                *v = -*v;
            }
            if nx1 > 0 {
                let next = &mut tail[0];
                let nnu = next.nu;
                let dxn = &mut next.dz[nnu..];
                dxn[..nx1].copy_from_slice(&w.r_dyn[..nx1]);
                kern.gemv_n(nx1, nz, &w.ba, nx1, &w.dz, dxn);
                w.dpi.copy_from_slice(&next.p_vec);
                kern.gemv_n(nx1, nx1, &next.p_mat, nx1, dxn, &mut w.dpi);
            }
        }
        // Slack and multiplier steps.
        for w in &mut self.work {
            for i in 0..w.nc {
                if w.eq[i] {
                    w.dnu[i] = (w.g_row_dot(i, &w.dz) + w.r_e[i]) * w_eq;
                }
                if w.has_l[i] || w.has_u[i] {
                    let gdz = w.g_row_dot(i, &w.dz);
                    if w.has_l[i] {
                        w.dt_l[i] = gdz + w.r_pl[i];
                        w.dlam_l[i] = -(w.rc_l[i] + w.lam_l[i] * w.dt_l[i]) / w.t_l[i];
                    }
                    if w.has_u[i] {
                        w.dt_u[i] = w.r_pu[i] - gdz;
                        w.dlam_u[i] = -(w.rc_u[i] + w.lam_u[i] * w.dt_u[i]) / w.t_u[i];
                    }
                }
            }
        }
    }

    /// Largest `α` (∞ when nothing limits it) keeping `t + αΔt ≥ 0` and `λ + αΔλ ≥ 0`.
    fn max_step(&self) -> f64 {
        let mut alpha: f64 = f64::INFINITY;
        let mut upd = |v: f64, dv: f64| {
            if dv < 0.0 {
                alpha = alpha.min(-v / dv);
            }
        };
        for w in &self.work {
            for i in 0..w.nc {
                if w.has_l[i] {
                    upd(w.t_l[i], w.dt_l[i]);
                    upd(w.lam_l[i], w.dlam_l[i]);
                }
                if w.has_u[i] {
                    upd(w.t_u[i], w.dt_u[i]);
                    upd(w.lam_u[i], w.dlam_u[i]);
                }
            }
        }
        alpha
    }

    /// `Σ (t + αΔt)(λ + αΔλ)` over the active sides.
    fn mu_after(&self, alpha: f64) -> f64 {
        let mut s = 0.0;
        for w in &self.work {
            for i in 0..w.nc {
                if w.has_l[i] {
                    s += (w.t_l[i] + alpha * w.dt_l[i]) * (w.lam_l[i] + alpha * w.dlam_l[i]);
                }
                if w.has_u[i] {
                    s += (w.t_u[i] + alpha * w.dt_u[i]) * (w.lam_u[i] + alpha * w.dlam_u[i]);
                }
            }
        }
        s
    }

    fn take_step(&mut self, alpha: f64) {
        for (k, w) in self.work.iter_mut().enumerate() {
            let nf = if k == 0 { w.nu } else { w.nz };
            for j in 0..nf {
                w.z[j] += alpha * w.dz[j];
            }
            for i in 0..w.nx1 {
                w.pi[i] += alpha * w.dpi[i];
            }
            for i in 0..w.nc {
                if w.eq[i] {
                    w.nu_eq[i] += alpha * w.dnu[i];
                }
                // The fraction-to-boundary rule keeps t, λ > 0 in exact arithmetic; the floor
                // keeps rounding from producing a zero that would divide W = λ/t.
                if w.has_l[i] {
                    w.t_l[i] = (w.t_l[i] + alpha * w.dt_l[i]).max(f64::MIN_POSITIVE);
                    w.lam_l[i] = (w.lam_l[i] + alpha * w.dlam_l[i]).max(f64::MIN_POSITIVE);
                }
                if w.has_u[i] {
                    w.t_u[i] = (w.t_u[i] + alpha * w.dt_u[i]).max(f64::MIN_POSITIVE);
                    w.lam_u[i] = (w.lam_u[i] + alpha * w.dlam_u[i]).max(f64::MIN_POSITIVE);
                }
            }
        }
    }

    fn objective(&mut self, qp: &OcpQp) -> f64 {
        let kern = self.kernels;
        let mut f = 0.0;
        for (w, st) in self.work.iter_mut().zip(&qp.stages) {
            let (nu, nx, nz) = (w.nu, w.nx, w.nz);
            let tmp = &mut w.tmp[..nz];
            tmp.fill(0.0);
            let (tu, tx) = tmp.split_at_mut(nu);
            kern.symv_lower(nu, st.R.as_slice(), nu, &w.z[..nu], tu);
            kern.symv_lower(nx, st.Q.as_slice(), nx, &w.z[nu..], tx);
            // uᵀ S x counted once: put S x into the u part with weight 2 (½ zᵀHz below).
            let mut sx = 0.0;
            for j in 0..nx {
                let col = &st.S.as_slice()[j * nu..(j + 1) * nu];
                sx += w.z[nu + j] * kern.dot(col, &w.z[..nu]);
            }
            f += 0.5 * kern.dot(&w.z, tmp) + sx;
            f += kern.dot(st.r.as_slice(), &w.z[..nu]) + kern.dot(st.q.as_slice(), &w.z[nu..]);
        }
        f
    }

    fn write_solution(&self, sol: &mut OcpSolution) {
        for (k, w) in self.work.iter().enumerate() {
            let nu = w.nu;
            sol.u[k].as_mut_slice().copy_from_slice(&w.z[..nu]);
            sol.x[k].as_mut_slice().copy_from_slice(&w.z[nu..]);
            if w.nx1 > 0 {
                sol.pi[k].as_mut_slice().copy_from_slice(&w.pi);
            }
            for i in 0..w.nc {
                let (l, u) = (w.has_l[i], w.has_u[i]);
                sol.lam_lb[k][i] = if l { w.lam_l[i] } else { 0.0 };
                sol.t_lb[k][i] = if l { w.t_l[i] } else { 0.0 };
                sol.lam_ub[k][i] = if u { w.lam_u[i] } else { 0.0 };
                sol.t_ub[k][i] = if u { w.t_u[i] } else { 0.0 };
                if w.eq[i] {
                    sol.lam_lb[k][i] = (-w.nu_eq[i]).max(0.0);
                    sol.lam_ub[k][i] = w.nu_eq[i].max(0.0);
                }
                if i < nu && w.fixed[i] {
                    sol.lam_lb[k][i] = w.fix_mult[i].max(0.0);
                    sol.lam_ub[k][i] = (-w.fix_mult[i]).max(0.0);
                }
            }
        }
    }
}

impl StageWork {
    /// The `C x0` part of general row `i` at stage 0 (0 for box rows of `u`).
    fn g_x_part(&self, i: usize) -> f64 {
        if i < self.nz {
            return 0.0;
        }
        let r = i - self.nz;
        let mut s = 0.0;
        for p in self.g_ptr[r]..self.g_ptr[r + 1] {
            if self.g_idx[p] >= self.nu {
                s += self.g_val[p] * self.z[self.g_idx[p]];
            }
        }
        s
    }
}

/// `(1 + max ‖q, r‖∞, 1 + max ‖b, x0‖∞)`: the scales of the relative tolerances.
fn data_scales(qp: &OcpQp) -> (f64, f64) {
    let inf = |v: &DVector<f64>| v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let mut d: f64 = 0.0;
    let mut p: f64 = inf(&qp.x0);
    for st in &qp.stages {
        d = d.max(inf(&st.q)).max(inf(&st.r));
        p = p.max(inf(&st.b));
    }
    (1.0 + d, 1.0 + p)
}
