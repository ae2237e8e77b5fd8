//! Dense, strictly convex QP solver for the WBC: the Goldfarb–Idnani dual active-set method.
//!
//! Why this method: the WBC QP is small (tens of variables), dense, strictly convex (every
//! decision variable carries a quadratic weight) and changes a little from one 800 Hz tick to the
//! next. A dual active-set method starts from the unconstrained minimum, adds violated constraints
//! one at a time and keeps the current point optimal for the active set, so
//! - every iteration costs O(n²) on fixed-size storage (no factorization from scratch),
//! - primal infeasibility is *detected* (no step can reduce the violation of a constraint whose
//!   normal lies in the cone of the active normals), which matters for the CLF constraint,
//! - a warm start is a hint about which inequalities to add first (the previous tick's active set),
//!   which never breaks the method's invariants: any violated constraint may be chosen next.
//!
//! Problem form (all sizes are const generics; storage is inline, the solver never allocates):
//!
//! ```text
//! minimize    ½ xᵀ H x + gᵀ x
//! subject to  a_jᵀ x  = b_j      j < ME     (columns of `a_eq`)
//!             c_iᵀ x ≥ d_i      i < MI     (columns of `c_in`; d_i = −∞ disables row i)
//! ```
//!
//! The representation follows Goldfarb & Idnani (1983): with H = L Lᵀ, a matrix J (initially
//! L⁻ᵀ) and an upper-triangular R with Jᵀ N_A = [R; 0] for the active normals N_A, so that the
//! primal step is z = J₂ J₂ᵀ n and the dual step r = R⁻¹ J₁ᵀ n. Adding a constraint updates J
//! by one Householder reflection, dropping one restores R by Givens rotations.
// Index loops mirror the linear-algebra notation of the method; iterator chains would hide it.
#![allow(clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector};

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// Optimal within the tolerance: the solution satisfies every constraint.
    Solved,
    /// The iteration bound was reached; the point is optimal for a subset of the constraints
    /// but may violate others.
    MaxIterations,
    /// No point satisfies the constraints (a dual certificate was found).
    Infeasible,
    /// The Hessian is not (numerically) positive definite.
    NotConvex,
    /// The data holds NaN or ±∞ where a finite number is required.
    InvalidInput,
    /// Not solved yet.
    Unsolved,
}

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpSettings {
    /// Bound on active-set changes (each add or drop of a constraint is one iteration). The ME
    /// equalities are always added first (and counted), so a solve makes at most
    /// max(`max_iterations`, ME) changes; the bound then stops the inequality phase.
    pub max_iterations: usize,
    /// A constraint counts as satisfied if its residual, relative to the norm of its normal
    /// (so in units of x), is above −`feasibility_tolerance`.
    pub feasibility_tolerance: f64,
    /// Use the previous solve's active set as the order in which to add constraints.
    pub warm_start: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            feasibility_tolerance: 1e-9,
            warm_start: true,
        }
    }
}

/// Summary of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpInfo {
    /// Outcome.
    pub status: QpStatus,
    /// Active-set changes made (adds plus drops, equalities included).
    pub iterations: usize,
    /// ½ xᵀHx + gᵀx at the returned point; +∞ when there is no meaningful point (infeasible,
    /// invalid data, unsolved), so that no NaN leaves the solver.
    pub objective: f64,
    /// Number of active inequality constraints at the returned point.
    pub active_inequalities: usize,
}

impl QpInfo {
    /// The summary of a problem not solved (yet).
    pub const UNSOLVED: QpInfo = QpInfo {
        status: QpStatus::Unsolved,
        iterations: 0,
        objective: f64::INFINITY,
        active_inequalities: 0,
    };
}

/// The data of one QP, stored inline. Fill it in place every tick.
#[derive(Clone, Debug)]
pub struct QpProblem<const N: usize, const ME: usize, const MI: usize> {
    /// Hessian H (symmetric positive definite), N x N.
    pub h: SMatrix<f64, N, N>,
    /// Linear cost g.
    pub g: SVector<f64, N>,
    /// Equality normals, one column per constraint: a_jᵀ x = b_j.
    pub a_eq: SMatrix<f64, N, ME>,
    /// Equality right-hand sides.
    pub b_eq: SVector<f64, ME>,
    /// Inequality normals, one column per constraint: c_iᵀ x ≥ d_i.
    pub c_in: SMatrix<f64, N, MI>,
    /// Inequality lower bounds; `f64::NEG_INFINITY` disables a row.
    pub d_in: SVector<f64, MI>,
}

impl<const N: usize, const ME: usize, const MI: usize> Default for QpProblem<N, ME, MI> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const ME: usize, const MI: usize> QpProblem<N, ME, MI> {
    /// An empty problem: H = I, no active row (all equalities 0 = 0 must be overwritten or the
    /// problem is degenerate; all inequalities disabled).
    pub fn new() -> Self {
        Self {
            h: SMatrix::identity(),
            g: SVector::zeros(),
            a_eq: SMatrix::zeros(),
            b_eq: SVector::zeros(),
            c_in: SMatrix::zeros(),
            d_in: SVector::from_element(f64::NEG_INFINITY),
        }
    }

    /// ½ xᵀHx + gᵀx.
    pub fn objective(&self, x: &SVector<f64, N>) -> f64 {
        0.5 * x.dot(&(self.h * x)) + self.g.dot(x)
    }

    /// Largest constraint violation at x (equalities |aᵀx − b|, inequalities max(0, d − cᵀx)).
    pub fn max_violation(&self, x: &SVector<f64, N>) -> f64 {
        let mut worst: f64 = 0.0;
        for j in 0..ME {
            worst = worst.max((self.a_eq.column(j).dot(x) - self.b_eq[j]).abs());
        }
        for i in 0..MI {
            if self.d_in[i].is_finite() {
                worst = worst.max(self.d_in[i] - self.c_in.column(i).dot(x));
            }
        }
        worst
    }
}

/// Sentinel for "no constraint" in the active list.
const NONE: usize = usize::MAX;

/// Goldfarb–Idnani solver with inline work storage for problems of size (N, ME, MI).
#[derive(Clone, Debug)]
pub struct QpSolver<const N: usize, const ME: usize, const MI: usize> {
    settings: QpSettings,
    /// J (N x N): orthogonal-complement basis in the H⁻¹ metric, rotated as constraints change.
    j_mat: SMatrix<f64, N, N>,
    /// R (N x N upper triangular, leading q x q block used).
    r_mat: SMatrix<f64, N, N>,
    x: SVector<f64, N>,
    /// Multipliers of the active constraints, by position in `active`.
    u: [f64; N],
    /// Active constraint ids (j < ME: equality j; ME + i: inequality i), first `q` used.
    active: [usize; N],
    q: usize,
    /// Work vectors.
    d: SVector<f64, N>,
    z: SVector<f64, N>,
    r: SVector<f64, N>,
    /// Whether inequality i is active (by id), and the previous solve's set for warm start.
    is_active: [bool; MI],
    hint: [bool; MI],
    /// 1/‖c_i‖ to rank violations in units of x, where `norm_known` (this solve).
    inv_norm: [f64; MI],
    norm_known: [bool; MI],
    eq_multipliers: SVector<f64, ME>,
    in_multipliers: SVector<f64, MI>,
    info: QpInfo,
}

impl<const N: usize, const ME: usize, const MI: usize> Default for QpSolver<N, ME, MI> {
    fn default() -> Self {
        Self::new(QpSettings::default())
    }
}

impl<const N: usize, const ME: usize, const MI: usize> QpSolver<N, ME, MI> {
    /// A solver with its work storage; no allocation here or later.
    pub fn new(settings: QpSettings) -> Self {
        Self {
            settings,
            j_mat: SMatrix::zeros(),
            r_mat: SMatrix::zeros(),
            x: SVector::zeros(),
            u: [0.0; N],
            active: [NONE; N],
            q: 0,
            d: SVector::zeros(),
            z: SVector::zeros(),
            r: SVector::zeros(),
            is_active: [false; MI],
            hint: [false; MI],
            inv_norm: [0.0; MI],
            norm_known: [false; MI],
            eq_multipliers: SVector::zeros(),
            in_multipliers: SVector::zeros(),
            info: QpInfo::UNSOLVED,
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// Replace the settings (e.g. turn warm start off).
    pub fn set_settings(&mut self, settings: QpSettings) {
        self.settings = settings;
    }

    /// Forget the warm-start hint.
    pub fn reset_warm_start(&mut self) {
        self.hint = [false; MI];
    }

    /// The point of the last solve (meaningful for `Solved` and `MaxIterations`).
    pub fn solution(&self) -> &SVector<f64, N> {
        &self.x
    }

    /// Multipliers of the equalities (sign convention: H x + g = Σ λ_j a_j + Σ μ_i c_i).
    pub fn eq_multipliers(&self) -> &SVector<f64, ME> {
        &self.eq_multipliers
    }

    /// Multipliers of the inequalities (≥ 0; zero for inactive rows).
    pub fn in_multipliers(&self) -> &SVector<f64, MI> {
        &self.in_multipliers
    }

    /// Whether inequality `i` was active at the last solution.
    pub fn inequality_active(&self, i: usize) -> bool {
        i < MI && self.is_active[i]
    }

    /// Summary of the last solve.
    pub fn info(&self) -> &QpInfo {
        &self.info
    }

    fn finish(&mut self, status: QpStatus, iterations: usize, qp: &QpProblem<N, ME, MI>) -> QpInfo {
        self.eq_multipliers.as_mut_slice().fill(0.0);
        self.in_multipliers.as_mut_slice().fill(0.0);
        let mut n_in = 0;
        for k in 0..self.q {
            let id = self.active[k];
            if id < ME {
                self.eq_multipliers[id] = self.u[k];
            } else {
                self.in_multipliers[id - ME] = self.u[k];
                n_in += 1;
            }
        }
        let objective = match status {
            QpStatus::Solved | QpStatus::MaxIterations => qp.objective(&self.x),
            _ => f64::INFINITY,
        };
        if status == QpStatus::Solved {
            self.hint = self.is_active;
        } else {
            self.hint = [false; MI];
        }
        if !matches!(status, QpStatus::Solved | QpStatus::MaxIterations) {
            // Never hand out a half-updated point: callers that ignore the status get zeros.
            self.x.as_mut_slice().fill(0.0);
        }
        self.info = QpInfo {
            status,
            iterations,
            objective,
            active_inequalities: n_in,
        };
        self.info
    }

    fn data_is_finite(qp: &QpProblem<N, ME, MI>) -> bool {
        // v·0 is ±0 for a finite v and NaN for NaN or ±∞, so a sum of such products is zero iff
        // every value is finite. Eight independent sums without an early exit vectorize (an
        // early-exit search, a single serial sum, or a test of the exponent bits costs more).
        fn add_zero_products(values: &[f64], acc: &mut [f64; 8]) {
            let mut chunks = values.chunks_exact(8);
            for chunk in &mut chunks {
                for l in 0..8 {
                    acc[l] += chunk[l] * 0.0;
                }
            }
            for (l, v) in chunks.remainder().iter().enumerate() {
                acc[l] += v * 0.0;
            }
        }
        let mut acc = [0.0; 8];
        for values in [
            qp.h.as_slice(),
            qp.g.as_slice(),
            qp.a_eq.as_slice(),
            qp.b_eq.as_slice(),
            qp.c_in.as_slice(),
        ] {
            add_zero_products(values, &mut acc);
        }
        acc.iter().sum::<f64>() == 0.0 && qp.d_in.iter().all(|v| !v.is_nan() && *v != f64::INFINITY)
    }

    /// Cholesky H = UᵀU (U = Lᵀ upper triangular, built in `r_mat`'s storage), then
    /// J = L⁻ᵀ = U⁻¹. False if H is not positive definite. Leaves `r_mat` zero, as R must start.
    ///
    /// Envelope (skyline) form: column j of U is zero above top_j, the first nonzero row of
    /// column j of H (a Cholesky factor has no fill outside the envelope), and the WBC Hessian is
    /// a 6 × 6 base block, the swing legs' 3-slots coupled to it, and a diagonal for the forces
    /// and δ, so most of the dense algorithm's products are exact zeros. Each entry inside the
    /// envelope is still computed as by the dense algorithm, subtracting the same terms in the
    /// same order; the terms left out are ±0 and do not change a sum, so U and J are
    /// bit-identical to the dense factorization's. The back substitution skips the zero entries
    /// of U⁻¹ for the same reason. Column-oriented on the column-major storage, so every inner
    /// loop runs over contiguous memory.
    fn factor(&mut self, h: &SMatrix<f64, N, N>) -> bool {
        let hs = h.as_slice();
        let u = self.r_mat.as_mut_slice();
        u.fill(0.0);
        // top[j] ≤ j: H[k, j] = 0 (hence U[k, j] = 0) for k < top[j]; only H's upper triangle
        // is read.
        let mut top = [0; N];
        for j in 0..N {
            top[j] = hs[j * N..j * N + j]
                .iter()
                .position(|&v| v != 0.0)
                .unwrap_or(j);
        }
        let mut col_j = [0.0; N];
        let mut inv_diag = [0.0; N];
        for j in 0..N {
            let t_j = top[j];
            col_j[t_j..j].copy_from_slice(&u[j * N + t_j..j * N + j]);
            let h_jj = hs[j * N + j];
            let mut s = h_jj;
            for k in t_j..j {
                s -= col_j[k] * col_j[k];
            }
            // The pivot is judged against its own diagonal entry, not against the largest one:
            // the WBC Hessian spans ~14 decades (base rows blown up by a stance elimination
            // through a near-straight knee next to 1e-3 force weights), and a global floor
            // 1e-14·max H_kk rejected such positive-definite matrices as not convex. A pivot
            // that lost all but 1e-14 of its own entry to cancellation is the true breakdown.
            if s.is_nan() || h_jj <= 0.0 || s <= 1e-14 * h_jj {
                return false;
            }
            let ujj = libm::sqrt(s);
            u[j * N + j] = ujj;
            // One division per column; the rest are multiplications (divisions serialize).
            let inv = 1.0 / ujj;
            inv_diag[j] = inv;
            for i in (j + 1)..N {
                let t_i = top[i];
                if t_i > j {
                    // U[j, i] lies above column i's envelope: it stays 0.
                    continue;
                }
                let col_i = &mut u[i * N..i * N + j + 1];
                let mut s = hs[i * N + j];
                for k in t_j.max(t_i)..j {
                    s -= col_j[k] * col_i[k];
                }
                col_i[j] = s * inv;
            }
        }
        // J = U⁻¹, column c by back substitution with axpys on columns of U.
        let js = self.j_mat.as_mut_slice();
        js.fill(0.0);
        for c in 0..N {
            let x = &mut js[c * N..(c + 1) * N];
            x[c] = 1.0;
            for k in (0..=c).rev() {
                x[k] *= inv_diag[k];
                let xk = x[k];
                if xk == 0.0 {
                    continue;
                }
                let col_k = &u[k * N..k * N + k];
                for i in top[k]..k {
                    x[i] -= xk * col_k[i];
                }
            }
        }
        u.fill(0.0);
        true
    }

    /// d = Jᵀ n, z = J₂ d₂ (columns q..N), r = R⁻¹ d₁ (first q).
    ///
    /// d is accumulated over the rows of J (i outer): each d_k still sums J_ik n_i in ascending
    /// i from 0, as the column dot product does, so the values are the same, but the N sums are
    /// independent chains instead of N serial ones. d and z are summed in local arrays, which
    /// stay in registers, rather than through `self`.
    fn directions(&mut self, n: &[f64]) {
        let q = self.q;
        let js = self.j_mat.as_slice();
        let mut d = [0.0; N];
        for i in 0..N {
            let n_i = n[i];
            for k in 0..N {
                d[k] += js[k * N + i] * n_i;
            }
        }
        let mut z = [0.0; N];
        for k in q..N {
            let dk = d[k];
            let col = &js[k * N..(k + 1) * N];
            for i in 0..N {
                z[i] += col[i] * dk;
            }
        }
        self.d.as_mut_slice().copy_from_slice(&d);
        self.z.as_mut_slice().copy_from_slice(&z);
        for i in (0..q).rev() {
            let mut s = self.d[i];
            for k in (i + 1)..q {
                s -= self.r_mat[(i, k)] * self.r[k];
            }
            self.r[i] = s / self.r_mat[(i, i)];
        }
    }

    /// Appends the constraint whose d = Jᵀn is in `self.d`: rotates d₂ onto its first entry.
    fn add_constraint(&mut self, id: usize, multiplier: f64) -> bool {
        let q = self.q;
        // One Householder reflection H = I − τvvᵀ with H d₂ = β e₁, applied as J₂ ← J₂H. It
        // does what the classic sequence of Givens rotations does with a third fewer flops, in
        // two passes over contiguous columns.
        let mut sigma = 0.0;
        for k in (q + 1)..N {
            sigma += self.d[k] * self.d[k];
        }
        if sigma > 0.0 {
            let alpha = self.d[q];
            let norm = libm::sqrt(alpha * alpha + sigma);
            // β of the opposite sign to α, so v₀ = α − β does not cancel.
            let beta = if alpha <= 0.0 { norm } else { -norm };
            let v0 = alpha - beta;
            let tau = 2.0 / (v0 * v0 + sigma);
            let js = self.j_mat.as_mut_slice();
            // w = J₂ v.
            let mut w = [0.0; N];
            for k in q..N {
                let vk = if k == q { v0 } else { self.d[k] };
                let col = &js[k * N..(k + 1) * N];
                for i in 0..N {
                    w[i] += col[i] * vk;
                }
            }
            // J₂ ← J₂ − τ w vᵀ.
            for k in q..N {
                let vk = tau * if k == q { v0 } else { self.d[k] };
                let col = &mut js[k * N..(k + 1) * N];
                for i in 0..N {
                    col[i] -= w[i] * vk;
                }
            }
            self.d[q] = beta;
            for k in (q + 1)..N {
                self.d[k] = 0.0;
            }
        }
        for i in 0..=q {
            self.r_mat[(i, q)] = self.d[i];
        }
        self.active[q] = id;
        self.u[q] = multiplier;
        self.q = q + 1;
        if id >= ME {
            self.is_active[id - ME] = true;
        }
        // Dependence shows as a vanishing new diagonal of R.
        self.d[q].abs() > 1e-13 * self.d.norm().max(f64::MIN_POSITIVE)
    }

    /// Drops the active constraint at position `pos`, restoring R to triangular form.
    fn drop_constraint(&mut self, pos: usize) {
        let q = self.q;
        let id = self.active[pos];
        if id >= ME && id != NONE {
            self.is_active[id - ME] = false;
        }
        for k in pos..(q - 1) {
            self.active[k] = self.active[k + 1];
            self.u[k] = self.u[k + 1];
            for i in 0..N {
                self.r_mat[(i, k)] = self.r_mat[(i, k + 1)];
            }
        }
        self.active[q - 1] = NONE;
        self.u[q - 1] = 0.0;
        for i in 0..N {
            self.r_mat[(i, q - 1)] = 0.0;
        }
        self.q = q - 1;
        let js = self.j_mat.as_mut_slice();
        for jr in pos..(q - 1) {
            let a = self.r_mat[(jr, jr)];
            let b = self.r_mat[(jr + 1, jr)];
            if b == 0.0 {
                continue;
            }
            let h = libm::hypot(a, b);
            let (c, s) = (a / h, b / h);
            self.r_mat[(jr, jr)] = h;
            self.r_mat[(jr + 1, jr)] = 0.0;
            for k in (jr + 1)..(q - 1) {
                let t0 = self.r_mat[(jr, k)];
                let t1 = self.r_mat[(jr + 1, k)];
                self.r_mat[(jr, k)] = c * t0 + s * t1;
                self.r_mat[(jr + 1, k)] = -s * t0 + c * t1;
            }
            let (left, right) = js.split_at_mut((jr + 1) * N);
            let col0 = &mut left[jr * N..(jr + 1) * N];
            let col1 = &mut right[..N];
            for i in 0..N {
                let t0 = col0[i];
                let t1 = col1[i];
                col0[i] = c * t0 + s * t1;
                col1[i] = -s * t0 + c * t1;
            }
        }
    }

    /// Solves `qp`. Never panics and never allocates; see [`QpStatus`] for the outcomes.
    pub fn solve(&mut self, qp: &QpProblem<N, ME, MI>) -> QpInfo {
        self.q = 0;
        self.active = [NONE; N];
        self.u = [0.0; N];
        self.is_active = [false; MI];
        // R needs no reset here: `factor` zeroes it, and nothing reads it before.
        if !Self::data_is_finite(qp) {
            return self.finish(QpStatus::InvalidInput, 0, qp);
        }
        if !self.factor(&qp.h) {
            return self.finish(QpStatus::NotConvex, 0, qp);
        }
        // Unconstrained minimum x = −H⁻¹g = −J Jᵀ g.
        let jtg = self.j_mat.tr_mul(&qp.g);
        self.x = -(self.j_mat * jtg);
        let tol = self.settings.feasibility_tolerance;
        let mut iterations = 0;

        // Equalities: full steps onto each, multipliers of either sign.
        for e in 0..ME {
            let n = qp.a_eq.column(e);
            let ns = n.as_slice();
            let nnorm = n.norm();
            self.directions(ns);
            let residual = qp.b_eq[e] - n.dot(&self.x);
            let z_dot_n = self.z.dot(&n);
            let d_sq = self.d.norm_squared();
            if nnorm == 0.0 || z_dot_n <= 1e-12 * d_sq {
                // Dependent on the equalities already active: consistent or infeasible.
                if residual.abs() <= tol * nnorm.max(1.0) {
                    continue;
                }
                return self.finish(QpStatus::Infeasible, iterations, qp);
            }
            let t = residual / z_dot_n;
            self.x.axpy(t, &self.z, 1.0);
            for k in 0..self.q {
                self.u[k] -= t * self.r[k];
            }
            iterations += 1;
            if !self.add_constraint(e, t) {
                return self.finish(QpStatus::Infeasible, iterations, qp);
            }
        }

        // 1/‖c_i‖ is needed only for rows found violated (most never are), so each is computed
        // the first time its row is, and kept for the rest of the solve.
        self.norm_known = [false; MI];
        let warm = self.settings.warm_start;

        loop {
            // Step 1: pick a violated inequality, hinted ones first.
            let mut best = NONE;
            let mut best_v = -tol;
            let mut best_hinted = false;
            // All residuals first, in a loop of their own: the MI dot products are independent
            // and overlap in the pipeline, where computed between the tests below each waited
            // on the branches before it (same values; bench_wbc: QP p50 5.1 → 4.8 µs).
            let mut residuals = [0.0; MI];
            for i in 0..MI {
                residuals[i] = qp.c_in.column(i).dot(&self.x) - qp.d_in[i];
            }
            for i in 0..MI {
                if self.is_active[i] || !qp.d_in[i].is_finite() {
                    continue;
                }
                let residual = residuals[i];
                if residual >= 0.0 {
                    // Satisfied whatever the row's norm (a zero row with d ≤ 0 included).
                    continue;
                }
                if !self.norm_known[i] {
                    let nn = qp.c_in.column(i).norm();
                    self.inv_norm[i] = if nn > 0.0 { 1.0 / nn } else { 0.0 };
                    self.norm_known[i] = true;
                }
                let s = residual * self.inv_norm[i];
                let degenerate_row = self.inv_norm[i] == 0.0;
                if degenerate_row {
                    // 0ᵀx ≥ d: infeasible iff d > 0.
                    if qp.d_in[i] > tol {
                        return self.finish(QpStatus::Infeasible, iterations, qp);
                    }
                    continue;
                }
                if s >= -tol {
                    continue;
                }
                let hinted = warm && self.hint[i];
                if (hinted && !best_hinted) || (hinted == best_hinted && s < best_v) {
                    best = i;
                    best_v = s;
                    best_hinted = hinted;
                }
            }
            if best == NONE {
                return self.finish(QpStatus::Solved, iterations, qp);
            }
            let p = best;
            let np = qp.c_in.column(p);
            let mut u_new = 0.0;
            // Step 2: move until constraint p is satisfied with equality (then add it).
            loop {
                if iterations >= self.settings.max_iterations {
                    return self.finish(QpStatus::MaxIterations, iterations, qp);
                }
                iterations += 1;
                self.directions(np.as_slice());
                let s_p = np.dot(&self.x) - qp.d_in[p];
                // Partial step: the first active inequality whose multiplier reaches zero.
                let mut t1 = f64::INFINITY;
                let mut drop_pos = NONE;
                for k in 0..self.q {
                    if self.active[k] >= ME && self.r[k] > 0.0 {
                        let ratio = self.u[k] / self.r[k];
                        if ratio < t1 {
                            t1 = ratio;
                            drop_pos = k;
                        }
                    }
                }
                let z_dot_n = self.z.dot(&np);
                let d_sq = self.d.norm_squared();
                let t2 = if z_dot_n > 1e-12 * d_sq {
                    -s_p / z_dot_n
                } else {
                    f64::INFINITY
                };
                if t1 == f64::INFINITY && t2 == f64::INFINITY {
                    return self.finish(QpStatus::Infeasible, iterations, qp);
                }
                if t2 == f64::INFINITY {
                    // Dual step only: the normal is in the span of the active ones.
                    for k in 0..self.q {
                        self.u[k] -= t1 * self.r[k];
                    }
                    u_new += t1;
                    self.drop_constraint(drop_pos);
                    continue;
                }
                let t = t1.min(t2);
                self.x.axpy(t, &self.z, 1.0);
                for k in 0..self.q {
                    self.u[k] -= t * self.r[k];
                }
                u_new += t;
                if t2 <= t1 {
                    if !self.add_constraint(ME + p, u_new) {
                        // z ≠ 0 was checked, so this is a numerical breakdown: report it as
                        // infeasible rather than continue on a corrupted factorization.
                        return self.finish(QpStatus::Infeasible, iterations, qp);
                    }
                    break;
                }
                self.drop_constraint(drop_pos);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_qp_matches_hand_solution() {
        // min ½‖x − (2, −3)‖² s.t. x ≤ 1, x ≥ −1 componentwise, x0 + x1 = 0.5.
        let mut qp = QpProblem::<2, 1, 4>::new();
        qp.g = SVector::from([-2.0, 3.0]);
        qp.a_eq = SMatrix::from_column_slice(&[1.0, 1.0]);
        qp.b_eq[0] = 0.5;
        let rows = [[-1.0, 0.0], [0.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
        for (i, r) in rows.iter().enumerate() {
            qp.c_in[(0, i)] = r[0];
            qp.c_in[(1, i)] = r[1];
        }
        qp.d_in = SVector::from([-1.0, -1.0, -1.0, -1.0]);
        let mut s = QpSolver::<2, 1, 4>::default();
        let info = s.solve(&qp);
        assert_eq!(info.status, QpStatus::Solved);
        // x0 = 1 (upper bound), x1 = −0.5.
        assert!((s.solution()[0] - 1.0).abs() < 1e-12);
        assert!((s.solution()[1] + 0.5).abs() < 1e-12);
        assert!(s.inequality_active(0));
        // Solve again warm: same answer.
        let info2 = s.solve(&qp);
        assert_eq!(info2.status, QpStatus::Solved);
        assert!(info2.iterations <= info.iterations);
    }

    #[test]
    fn contradictory_bounds_are_infeasible() {
        let mut qp = QpProblem::<1, 0, 2>::new();
        qp.c_in[(0, 0)] = 1.0;
        qp.d_in[0] = 1.0; // x ≥ 1
        qp.c_in[(0, 1)] = -1.0;
        qp.d_in[1] = 0.0; // x ≤ 0
        let mut s = QpSolver::<1, 0, 2>::default();
        assert_eq!(s.solve(&qp).status, QpStatus::Infeasible);
        assert_eq!(s.solution()[0], 0.0);
    }

    #[test]
    fn bad_data_yields_status() {
        let mut qp = QpProblem::<2, 0, 0>::new();
        qp.g[0] = f64::NAN;
        let mut s = QpSolver::<2, 0, 0>::default();
        assert_eq!(s.solve(&qp).status, QpStatus::InvalidInput);
        qp.g[0] = 0.0;
        qp.h[(1, 1)] = -1.0;
        assert_eq!(s.solve(&qp).status, QpStatus::NotConvex);
    }
}
