//! The solver's and the formulation's fast paths give bit-identical results to the code they
//! replaced: the envelope Cholesky factorization, the row-ordered `directions`, the finiteness
//! test without the exponent-bit scan, the register-accumulated μ cost and the in-place torque
//! limits. `reference` is the solver as it was (dense factorization, column-ordered d = Jᵀn),
//! copied verbatim; `formulate_*_reference` are the replaced formulation functions. Both are
//! run on the WBC QPs of a closed loop (warm-started in tick order, as in the controller), on
//! random QPs with the WBC's kind of zero structure, and on random data, and every output is
//! compared bit for bit (`to_bits`, so even the sign of a zero counts).
#![allow(clippy::needless_range_loop, clippy::field_reassign_with_default)]

use mra_wbc::formulation::{
    ClfTerms, N_EQ, N_IN, N_X, NJ, Reduction, RigidBodyTerms, TaskTargets, WbcQp, formulate_clear,
    formulate_clf, formulate_contact, formulate_floating_base_dynamics, formulate_force_cost,
    formulate_friction_cone, formulate_mu_cost, formulate_swing_foot_task, formulate_torque_limits,
    formulate_wbc,
};
use mra_wbc::qp::{QpInfo, QpProblem, QpSettings, QpSolver, QpStatus};
use mra_wbc::testbed::{Scenario, payload_models};
use mra_wbc::{ClfMode, ClfRate, WbcSettings};
use nalgebra::{SMatrix, SVector, Vector3};
use quad_model::{Data, compute_all_terms};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The Goldfarb–Idnani solver before the fast paths (verbatim but for the unused accessors).
mod reference {
    use mra_wbc::qp::{QpInfo, QpProblem, QpSettings, QpStatus};
    use nalgebra::{SMatrix, SVector};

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
        /// 1/‖c_i‖ to rank violations in units of x.
        inv_norm: [f64; MI],
        eq_multipliers: SVector<f64, ME>,
        in_multipliers: SVector<f64, MI>,
        info: QpInfo,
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
                eq_multipliers: SVector::zeros(),
                in_multipliers: SVector::zeros(),
                info: QpInfo::UNSOLVED,
            }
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

        fn finish(
            &mut self,
            status: QpStatus,
            iterations: usize,
            qp: &QpProblem<N, ME, MI>,
        ) -> QpInfo {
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
            // A value is NaN or ±∞ iff all its exponent bits are set. OR-ing that test over the
            // slice without an early exit is integer work the compiler vectorizes (an early-exit
            // search, or a float sum with its serial dependency, costs several times more here).
            fn all_finite(values: &[f64]) -> bool {
                const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
                !values
                    .iter()
                    .fold(false, |bad, v| bad | (v.to_bits() & EXPONENT == EXPONENT))
            }
            all_finite(qp.h.as_slice())
                && all_finite(qp.g.as_slice())
                && all_finite(qp.a_eq.as_slice())
                && all_finite(qp.b_eq.as_slice())
                && all_finite(qp.c_in.as_slice())
                && qp.d_in.iter().all(|v| !v.is_nan() && *v != f64::INFINITY)
        }

        /// Cholesky H = UᵀU (U = Lᵀ upper triangular, built in `r_mat`'s storage), then
        /// J = L⁻ᵀ = U⁻¹. False if H is not positive definite.
        ///
        /// Column-oriented on the column-major storage, so every inner loop runs over contiguous
        /// memory (this factorization is a fifth of the solve at this size).
        fn factor(&mut self, h: &SMatrix<f64, N, N>) -> bool {
            let hs = h.as_slice();
            let u = self.r_mat.as_mut_slice();
            u.fill(0.0);
            let mut col_j = [0.0; N];
            let mut inv_diag = [0.0; N];
            for j in 0..N {
                col_j[..j].copy_from_slice(&u[j * N..j * N + j]);
                let h_jj = hs[j * N + j];
                let mut s = h_jj;
                for k in 0..j {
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
                    let col_i = &mut u[i * N..i * N + j + 1];
                    let mut s = hs[i * N + j];
                    for k in 0..j {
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
                    let col_k = &u[k * N..k * N + k + 1];
                    x[k] *= inv_diag[k];
                    let xk = x[k];
                    for i in 0..k {
                        x[i] -= xk * col_k[i];
                    }
                }
            }
            u.fill(0.0);
            true
        }

        /// d = Jᵀ n, z = J₂ d₂ (columns q..N), r = R⁻¹ d₁ (first q).
        fn directions(&mut self, n: &[f64]) {
            let q = self.q;
            let js = self.j_mat.as_slice();
            for k in 0..N {
                let col = &js[k * N..(k + 1) * N];
                let mut s = 0.0;
                for i in 0..N {
                    s += col[i] * n[i];
                }
                self.d[k] = s;
            }
            self.z.as_mut_slice().fill(0.0);
            for k in q..N {
                let dk = self.d[k];
                let col = &js[k * N..(k + 1) * N];
                for i in 0..N {
                    self.z[i] += col[i] * dk;
                }
            }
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
            self.r_mat.as_mut_slice().fill(0.0);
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

            for i in 0..MI {
                // Disabled rows are never ranked: skip their norms.
                let nn = if qp.d_in[i].is_finite() {
                    qp.c_in.column(i).norm()
                } else {
                    0.0
                };
                self.inv_norm[i] = if nn > 0.0 { 1.0 / nn } else { 0.0 };
            }
            let warm = self.settings.warm_start;

            loop {
                // Step 1: pick a violated inequality, hinted ones first.
                let mut best = NONE;
                let mut best_v = -tol;
                let mut best_hinted = false;
                for i in 0..MI {
                    if self.is_active[i] || !qp.d_in[i].is_finite() {
                        continue;
                    }
                    let s = (qp.c_in.column(i).dot(&self.x) - qp.d_in[i]) * self.inv_norm[i];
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
}

/// Bit patterns of a vector (so −0 ≠ +0 and NaNs compare).
fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// Asserts that two solves returned the same status, counts, objective, point, multipliers and
/// active set, bit for bit.
fn assert_same_solve<const N: usize, const ME: usize, const MI: usize>(
    new: (&QpSolver<N, ME, MI>, QpInfo),
    old: (&reference::QpSolver<N, ME, MI>, QpInfo),
    what: &str,
) {
    let ((s, a), (r, b)) = (new, old);
    assert_eq!(a.status, b.status, "{what}: status");
    assert_eq!(a.iterations, b.iterations, "{what}: iterations");
    assert_eq!(
        a.active_inequalities, b.active_inequalities,
        "{what}: active inequalities"
    );
    assert_eq!(
        a.objective.to_bits(),
        b.objective.to_bits(),
        "{what}: objective {} vs {}",
        a.objective,
        b.objective
    );
    assert_eq!(
        bits(s.solution().as_slice()),
        bits(r.solution().as_slice()),
        "{what}: x"
    );
    assert_eq!(
        bits(s.eq_multipliers().as_slice()),
        bits(r.eq_multipliers().as_slice()),
        "{what}: equality multipliers"
    );
    assert_eq!(
        bits(s.in_multipliers().as_slice()),
        bits(r.in_multipliers().as_slice()),
        "{what}: inequality multipliers"
    );
    for i in 0..MI {
        assert_eq!(
            s.inequality_active(i),
            r.inequality_active(i),
            "{what}: row {i} active"
        );
    }
}

/// A new and a reference solver fed the same sequence of problems (so warm starts match too).
struct Pair<const N: usize, const ME: usize, const MI: usize> {
    new: QpSolver<N, ME, MI>,
    old: reference::QpSolver<N, ME, MI>,
    statuses: Vec<QpStatus>,
}

impl<const N: usize, const ME: usize, const MI: usize> Pair<N, ME, MI> {
    fn new(settings: QpSettings) -> Self {
        Self {
            new: QpSolver::new(settings),
            old: reference::QpSolver::new(settings),
            statuses: Vec::new(),
        }
    }

    fn check(&mut self, qp: &QpProblem<N, ME, MI>, what: &str) {
        let a = self.new.solve(qp);
        let b = self.old.solve(qp);
        assert_same_solve((&self.new, a), (&self.old, b), what);
        self.statuses.push(a.status);
    }

    fn count(&self, status: QpStatus) -> usize {
        self.statuses.iter().filter(|s| **s == status).count()
    }
}

fn cold() -> QpSettings {
    QpSettings {
        warm_start: false,
        ..QpSettings::default()
    }
}

#[test]
fn the_solver_is_bit_identical_on_closed_loop_wbc_problems() {
    // The benchmark's run: payload mismatch, ±15 N pushes, a front-right swing.
    let mut s = Scenario::new(true, WbcSettings::default(), 42);
    s.disturbance_n = 15.0;
    s.plan_front_right_swing((1.0, 1.6));
    let mut adaptive = Pair::<N_X, N_EQ, N_IN>::new(QpSettings::default());
    let mut reference_wbc = Pair::<N_X, N_EQ, N_IN>::new(QpSettings::default());
    let mut adaptive_cold = Pair::<N_X, N_EQ, N_IN>::new(cold());
    for t in 0..1600 {
        s.step();
        adaptive.check(s.wbc.last_qp(), &format!("tick {t}"));
        adaptive_cold.check(s.wbc.last_qp(), &format!("tick {t} cold"));
        reference_wbc.check(s.wbc.last_reference_qp(), &format!("tick {t} reference"));
    }
    assert_eq!(adaptive.count(QpStatus::Solved), 1600);
    assert_eq!(reference_wbc.count(QpStatus::Solved), 1600);

    // Infeasible problems: a hard CLF at an unattainable rate, 4 cm below the plan.
    let mut settings = WbcSettings::default();
    settings.clf_mode = ClfMode::Hard;
    settings.clf_rate = ClfRate::Absolute(2000.0);
    let mut s = Scenario::new(false, settings, 7);
    s.reference.q_opt[2] += 0.04;
    let mut hard = Pair::<N_X, N_EQ, N_IN>::new(QpSettings::default());
    for t in 0..100 {
        s.step();
        hard.check(s.wbc.last_qp(), &format!("hard CLF tick {t}"));
    }
    assert!(hard.count(QpStatus::Infeasible) >= 10);
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    (0..4).map(|_| rng.random_range(-1.0..1.0)).sum::<f64>() * 0.9
}

/// A random QP of the WBC's shape and zero structure: H a sum of weighted rank-one terms on a
/// dense base block, legs either coupled to the base (swing) or diagonal (stance), a diagonal
/// slack; torque-limit pairs (a row and its negation), sparse friction rows, a dense CLF row.
/// Bounds are set around a random point, so some are active, some violated by the
/// unconstrained minimum; a few problems are infeasible, not convex or hold NaN/∞, and some
/// are fully dense.
fn structured_qp(rng: &mut ChaCha8Rng) -> QpProblem<N_X, N_EQ, N_IN> {
    const N: usize = N_X;
    let mut qp = QpProblem::<N, N_EQ, N_IN>::new();
    qp.h = SMatrix::zeros();
    let dense = rng.random_bool(0.1);
    let swing: [bool; 4] = core::array::from_fn(|_| rng.random_bool(0.3));
    let scale = |rng: &mut ChaCha8Rng| 10f64.powf(rng.random_range(-3.0..6.0));
    let add_row = |qp: &mut QpProblem<N, N_EQ, N_IN>, row: &SVector<f64, N>, w: f64| {
        qp.h += row * row.transpose() * (2.0 * w);
    };
    for _ in 0..8 {
        let mut row = SVector::<f64, N>::zeros();
        for k in 0..6 {
            // Some exact zeros inside the base block too.
            if rng.random_bool(0.8) {
                row[k] = normal(rng);
            }
        }
        add_row(&mut qp, &row, scale(rng));
    }
    for (i, &sw) in swing.iter().enumerate() {
        let slot = 6 + 3 * i;
        for a in 0..3 {
            let mut row = SVector::<f64, N>::zeros();
            row[slot + a] = 1.0;
            if sw || dense {
                for k in 0..N - 1 {
                    if dense || k < 6 || (slot..slot + 3).contains(&k) {
                        row[k] += normal(rng);
                    }
                }
            }
            add_row(&mut qp, &row, scale(rng));
        }
    }
    qp.h[(N - 1, N - 1)] += 2.0;
    for k in 0..N {
        qp.h[(k, k)] += 1e-3;
    }
    qp.g = SVector::from_fn(|_, _| 10.0 * normal(rng));
    let x_feas = SVector::<f64, N>::from_fn(|_, _| 3.0 * normal(rng));
    for e in 0..N_EQ {
        if rng.random_bool(0.05) {
            continue; // a zero equality row: 0 = 0
        }
        for r in 0..N - 1 {
            if r < 6 || !swing[(r - 6) / 3] || dense {
                qp.a_eq[(r, e)] = normal(rng);
            }
        }
        if e > 0 && rng.random_bool(0.05) {
            let prev = qp.a_eq.column(e - 1).into_owned();
            qp.a_eq.set_column(e, &prev); // dependent (and consistent) equality
        }
        qp.b_eq[e] = qp.a_eq.column(e).dot(&x_feas);
    }
    let slack_of = |rng: &mut ChaCha8Rng| {
        if rng.random_bool(0.5) {
            rng.random_range(0.0..2.0)
        } else {
            0.0
        }
    };
    for j in 0..12 {
        if rng.random_bool(0.1) {
            continue;
        }
        let leg = j / 3;
        let mut row = SVector::<f64, N>::zeros();
        for k in 0..N - 1 {
            if dense || k < 6 || (6 + 3 * leg..9 + 3 * leg).contains(&k) || rng.random_bool(0.1) {
                row[k] = normal(rng);
            }
        }
        let c0 = row.dot(&x_feas);
        qp.c_in.set_column(2 * j, &(-row));
        qp.d_in[2 * j] = -c0 - slack_of(rng);
        qp.c_in.set_column(2 * j + 1, &row);
        qp.d_in[2 * j + 1] = c0 - slack_of(rng);
    }
    for i in 24..48 {
        if rng.random_bool(0.3) {
            continue;
        }
        let leg = (i - 24) / 6;
        for a in 0..3 {
            if rng.random_bool(0.7) {
                qp.c_in[(6 + 3 * leg + a, i)] = normal(rng);
            }
        }
        qp.d_in[i] = qp.c_in.column(i).dot(&x_feas) - slack_of(rng);
    }
    for r in 0..N {
        qp.c_in[(r, 48)] = normal(rng);
    }
    qp.d_in[48] = qp.c_in.column(48).dot(&x_feas) - slack_of(rng);
    qp.c_in[(N - 1, 49)] = 1.0;
    qp.d_in[49] = 0.0;
    match rng.random_range(0..40) {
        0 => {
            // Farkas: the last two torque rows of a pair both tightened past each other.
            qp.d_in[0] = 1.0;
            qp.d_in[1] = 1.0;
            qp.c_in.set_column(1, &(-qp.c_in.column(0).into_owned()));
        }
        1 => qp.h[(7, 7)] = -1.0,
        2 => qp.g[3] = f64::NAN,
        3 => qp.c_in[(5, 30)] = f64::INFINITY,
        4 => qp.d_in[30] = f64::NAN,
        _ => {}
    }
    qp
}

#[test]
fn the_solver_is_bit_identical_on_structured_random_problems() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_f1de);
    let mut warm = Pair::<N_X, N_EQ, N_IN>::new(QpSettings::default());
    let mut cold = Pair::<N_X, N_EQ, N_IN>::new(cold());
    let mut short = Pair::<N_X, N_EQ, N_IN>::new(QpSettings {
        max_iterations: 5,
        ..QpSettings::default()
    });
    for t in 0..3000 {
        let qp = structured_qp(&mut rng);
        warm.check(&qp, &format!("problem {t} warm"));
        cold.check(&qp, &format!("problem {t} cold"));
        short.check(&qp, &format!("problem {t} 5 iterations"));
    }
    for status in [
        QpStatus::Solved,
        QpStatus::Infeasible,
        QpStatus::NotConvex,
        QpStatus::InvalidInput,
    ] {
        assert!(warm.count(status) > 0, "no {status:?} problem");
    }
    assert!(short.count(QpStatus::MaxIterations) > 0);
}

/// `formulate_mu_cost` as it was: one rank-one update per stance row, zero entries skipped.
fn formulate_mu_cost_reference(qp: &mut WbcQp, settings: &WbcSettings, red: &Reduction) {
    let h = qp.h.as_mut_slice();
    for k in 0..18 {
        let w2 = 2.0 * settings.w_mu[k];
        let unit_slot = if k < 6 {
            Some(k)
        } else {
            let (i, a) = ((k - 6) / 3, (k - 6) % 3);
            if red.contact[i] {
                let k_row = &red.k_mat[i];
                let c = red.k_vec[i][a];
                for p in 0..6 {
                    let ri = k_row[(a, p)];
                    if ri == 0.0 {
                        continue;
                    }
                    for q in 0..6 {
                        let rj = k_row[(a, q)];
                        if rj != 0.0 {
                            h[q * N_X + p] += w2 * ri * rj;
                        }
                    }
                    qp.g[p] += w2 * c * ri;
                }
                None
            } else {
                Some(6 + 3 * i + a)
            }
        };
        if let Some(s) = unit_slot {
            let w2 = if k < 6 { w2 } else { 2.0 * settings.w_mu_swing };
            h[s * N_X + s] += w2;
        }
    }
}

/// `formulate_torque_limits` as it was: `reduce` of copied rows, columns set through nalgebra.
fn formulate_torque_limits_reference(
    qp: &mut WbcQp,
    terms: &RigidBodyTerms,
    red: &Reduction,
    tau_max: &[f64; NJ],
) {
    for jnt in 0..NJ {
        let r = 6 + jnt;
        let mass_row: [f64; 18] = core::array::from_fn(|k| terms.mass_matrix[(r, k)]);
        let minus_jacobian_column: [f64; 12] =
            core::array::from_fn(|k| -terms.foot_jacobian[k / 3][(k % 3, r)]);
        let (row, c0) = red.reduce(&mass_row, &minus_jacobian_column, red.tau0[jnt]);
        let (up, lo) = (2 * jnt, 2 * jnt + 1);
        qp.c_in.set_column(up, &(-row));
        qp.d_in[up] = c0 - tau_max[jnt];
        qp.c_in.set_column(lo, &row);
        qp.d_in[lo] = -tau_max[jnt] - c0;
    }
}

fn assert_same_qp(a: &WbcQp, b: &WbcQp, what: &str) {
    let parts = |qp: &WbcQp| {
        [
            ("H", bits(qp.h.as_slice())),
            ("g", bits(qp.g.as_slice())),
            ("A", bits(qp.a_eq.as_slice())),
            ("b", bits(qp.b_eq.as_slice())),
            ("C", bits(qp.c_in.as_slice())),
            ("d", bits(qp.d_in.as_slice())),
        ]
    };
    for ((name, x), (_, y)) in parts(a).into_iter().zip(parts(b)) {
        assert_eq!(x, y, "{what}: {name}");
    }
}

/// The whole QP with the new functions and with the replaced ones in their place.
fn assert_formulations_agree(
    settings: &WbcSettings,
    terms: &RigidBodyTerms,
    targets: &TaskTargets,
    clf: &ClfTerms,
    tau_max: &[f64; NJ],
    what: &str,
) {
    let mut new = WbcQp::new();
    let red = formulate_wbc(&mut new, settings, terms, targets, clf, 3.0, tau_max);
    if red.singular_leg.is_some() {
        return;
    }
    let mut old = WbcQp::new();
    formulate_clear(&mut old);
    let red_old = formulate_contact(terms, targets);
    assert_eq!(red, red_old);
    formulate_mu_cost_reference(&mut old, settings, &red);
    formulate_force_cost(&mut old, settings, targets, &red);
    formulate_swing_foot_task(&mut old, settings, terms, targets, &red);
    formulate_floating_base_dynamics(&mut old, terms, targets, &red);
    formulate_torque_limits_reference(&mut old, terms, &red, tau_max);
    formulate_friction_cone(&mut old, settings, &red);
    formulate_clf(&mut old, settings, clf, 3.0, &red);
    assert_same_qp(&new, &old, what);
    // Each function on its own, too (on a cleared problem).
    let (mut a, mut b) = (WbcQp::new(), WbcQp::new());
    formulate_mu_cost(&mut a, settings, &red);
    formulate_mu_cost_reference(&mut b, settings, &red);
    formulate_torque_limits(&mut a, terms, &red, tau_max);
    formulate_torque_limits_reference(&mut b, terms, &red, tau_max);
    assert_same_qp(&a, &b, what);
}

fn clf_terms(rng: &mut ChaCha8Rng) -> ClfTerms {
    ClfTerms {
        v: rng.random_range(0.0..10.0),
        drift: 10.0 * normal(rng),
        gt_p_eta: SVector::from_fn(|_, _| normal(rng)),
    }
}

#[test]
fn the_formulation_is_bit_identical_on_closed_loop_states() {
    let (nominal, _) = payload_models();
    let mut data = Data::new(&nominal);
    let settings = WbcSettings::default();
    let tau_max = [
        23.7, 23.7, 35.55, 23.7, 23.7, 35.55, 23.7, 23.7, 35.55, 23.7, 23.7, 35.55,
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut s = Scenario::new(true, WbcSettings::default(), 42);
    s.disturbance_n = 15.0;
    s.plan_front_right_swing((0.2, 0.6));
    for t in 0..600 {
        s.step();
        compute_all_terms(&nominal, &mut data, &s.plant.q, &s.plant.v);
        let r = &s.reference;
        let terms = RigidBodyTerms::of(&data);
        // Every contact pattern, not just the scenario's.
        let contact: [bool; 4] = core::array::from_fn(|i| (t >> i) & 1 == 0);
        let targets = TaskTargets {
            vdot_feedforward: &r.vdot_d,
            f_opt: &r.f_opt,
            contact: &contact,
            p_foot_d: &r.p_foot_d,
            v_foot_d: &r.v_foot_d,
            a_foot_d: &r.a_foot_d,
        };
        let clf = clf_terms(&mut rng);
        assert_formulations_agree(
            &settings,
            &terms,
            &targets,
            &clf,
            &tau_max,
            &format!("tick {t}"),
        );
    }
}

#[test]
fn the_formulation_is_bit_identical_on_random_dense_data() {
    // A dense M (cross-leg entries too) and Jacobians with exact zeros scattered in them: the
    // fast paths must not rely on the model's structure.
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut settings = WbcSettings::default();
    for t in 0..2000 {
        let sparse = |rng: &mut ChaCha8Rng| {
            if rng.random_bool(0.2) {
                0.0
            } else {
                10f64.powf(rng.random_range(-2.0..1.0)) * normal(rng)
            }
        };
        let m = SMatrix::<f64, 18, 18>::from_fn(|_, _| sparse(&mut rng));
        let nle = SVector::<f64, 18>::from_fn(|_, _| sparse(&mut rng));
        let jac: [SMatrix<f64, 3, 18>; 4] = core::array::from_fn(|i| {
            let mut j = SMatrix::<f64, 3, 18>::from_fn(|_, _| sparse(&mut rng));
            for a in 0..3 {
                j[(a, 6 + 3 * i + a)] += 3.0; // a well-conditioned leg block
            }
            j
        });
        let v3 = |rng: &mut ChaCha8Rng| Vector3::from_fn(|_, _| normal(rng));
        let bias: [Vector3<f64>; 4] = core::array::from_fn(|_| v3(&mut rng));
        let pos: [Vector3<f64>; 4] = core::array::from_fn(|_| v3(&mut rng));
        let vel: [Vector3<f64>; 4] = core::array::from_fn(|_| v3(&mut rng));
        let f_opt: [Vector3<f64>; 4] = core::array::from_fn(|_| v3(&mut rng));
        let p_d: [Vector3<f64>; 4] = core::array::from_fn(|_| v3(&mut rng));
        let v_d: [Vector3<f64>; 4] = core::array::from_fn(|_| v3(&mut rng));
        let a_d: [Vector3<f64>; 4] = core::array::from_fn(|_| v3(&mut rng));
        let vdot = SVector::<f64, 18>::from_fn(|_, _| sparse(&mut rng));
        let contact: [bool; 4] = core::array::from_fn(|i| (t >> i) & 1 == 0);
        settings.w_mu = core::array::from_fn(|_| 10f64.powf(rng.random_range(-3.0..1.0)));
        let terms = RigidBodyTerms {
            mass_matrix: &m,
            nle: &nle,
            foot_jacobian: &jac,
            foot_bias_acceleration: &bias,
            foot_position: &pos,
            foot_velocity: &vel,
        };
        let targets = TaskTargets {
            vdot_feedforward: &vdot,
            f_opt: &f_opt,
            contact: &contact,
            p_foot_d: &p_d,
            v_foot_d: &v_d,
            a_foot_d: &a_d,
        };
        let tau_max: [f64; NJ] = core::array::from_fn(|_| rng.random_range(5.0..40.0));
        let clf = clf_terms(&mut rng);
        assert_formulations_agree(
            &settings,
            &terms,
            &targets,
            &clf,
            &tau_max,
            &format!("draw {t}"),
        );
    }
}
