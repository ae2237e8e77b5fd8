//! What the caller chooses and what it gets back: settings, warm-start mode, status and summary.

use crate::qp::OcpError;

/// How [`OcpSolver::solve`](super::OcpSolver::solve) initialises its iterate.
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
    pub(super) fn validate(&self) -> Result<(), OcpError> {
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
