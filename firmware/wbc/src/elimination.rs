//! The WBC QP without its equalities: the six floating-base rows of the dynamics solved for μ_b.
//!
//! The equalities of [`crate::formulation`] are A x = b with A = [A_b A_r], A_b the 6 × 6 block
//! on μ_b = x[0..6]. A_b maps a base acceleration, the stance legs' joints following it with the
//! feet held, to the base rows of M(ν̈_ff + μ): the rate of change of the robot's momentum that
//! base acceleration causes. It is invertible (M_bb, the trunk-dominated locked inertia, plus the
//! legs' smaller share), so
//!
//! ```text
//! μ_b = E y + e,  E = −A_b⁻¹A_r,  e = A_b⁻¹b,  y = x[6..19]  (x = T y + t, T = [E; I], t = [e; 0])
//! ```
//!
//! and the QP over x becomes one over y (N_Y = 13) with no equality:
//!
//! ```text
//! H_y = TᵀHT,  g_y = Tᵀ(Ht + g),  c_y,i = Tᵀc_i,  d_y,i = d_i − c_iᵀt
//! ```
//!
//! Why: the dual active-set solver spends the 6 equalities as 6 of its ~8 iterations per solve,
//! each O(N²) at N = 19, and every one of its operations is O(N²) or O(N³). On 13 variables
//! with nothing to add first, a solve costs about a third, and the elimination itself is a
//! few thousand flops. The solution is the same point: the eliminated QP is the same problem
//! in other coordinates.
// Index loops follow the block notation above.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix6, SMatrix, SVector, Vector6};

use crate::formulation::{N_EQ, N_IN, N_X, WbcQp, X_BASE};
use crate::qp::{QpInfo, QpProblem, QpSettings, QpSolver, QpStatus};

/// Variables of the eliminated QP: x without μ_b.
pub const N_Y: usize = N_X - N_EQ;

/// The QP over y.
pub type EliminatedQp = QpProblem<N_Y, 0, N_IN>;

// μ_b is x[0..6], the block the six equalities are solved for.
const _: () = assert!(X_BASE == 0 && N_EQ == 6);

/// μ_b as an affine function of y: μ_b = E y + e.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseElimination {
    /// E = −A_b⁻¹A_r (6 × 13).
    pub e_mat: SMatrix<f64, N_EQ, N_Y>,
    /// e = A_b⁻¹b.
    pub e_vec: Vector6<f64>,
}

impl Default for BaseElimination {
    fn default() -> Self {
        Self {
            e_mat: SMatrix::zeros(),
            e_vec: Vector6::zeros(),
        }
    }
}

impl BaseElimination {
    /// Solves the equalities of `qp` for μ_b. `None` if A_b is numerically singular (a pivot
    /// below 1e-12 of the largest) or not finite.
    pub fn of(qp: &WbcQp) -> Option<Self> {
        // Row e of A is column e of `a_eq` (one normal per column).
        let a_b = Matrix6::from_fn(|e, k| qp.a_eq[(X_BASE + k, e)]);
        let lu = a_b.lu();
        let u = lu.u();
        let largest = (0..N_EQ).fold(0.0f64, |m, k| m.max(u[(k, k)].abs()));
        // `max` passes NaN by, so each pivot is tested for it too.
        let singular = |k: usize| {
            let pivot = u[(k, k)].abs();
            pivot.is_nan() || pivot <= 1e-12 * largest
        };
        if !largest.is_finite() || (0..N_EQ).any(singular) {
            return None;
        }
        let mut rhs = SMatrix::<f64, N_EQ, { N_Y + 1 }>::zeros();
        for e in 0..N_EQ {
            for m in 0..N_Y {
                rhs[(e, m)] = -qp.a_eq[(N_EQ + m, e)];
            }
            rhs[(e, N_Y)] = qp.b_eq[e];
        }
        let solved = lu.solve(&rhs)?;
        let e_mat = solved.fixed_columns::<N_Y>(0).into_owned();
        let e_vec = solved.column(N_Y).into_owned();
        if !(e_mat.iter().all(|v| v.is_finite()) && e_vec.iter().all(|v| v.is_finite())) {
            return None;
        }
        Some(Self { e_mat, e_vec })
    }

    /// Writes the QP over y into `out` (see the module docs).
    ///
    /// Every product is an axpy over 13 contiguous entries of the column-major storage (E is
    /// gathered by rows first), so the loops vectorize.
    pub fn eliminate(&self, qp: &WbcQp, out: &mut EliminatedQp) {
        // Row k of E, contiguous.
        let e_rows: [[f64; N_Y]; N_EQ] =
            core::array::from_fn(|k| core::array::from_fn(|m| self.e_mat[(k, m)]));
        let e_vec = &self.e_vec;
        let h = qp.h.as_slice();
        // Column c of H over the rows of y: H[6.., c].
        let h_r = |c: usize| -> &[f64] { &h[c * N_X + N_EQ..(c + 1) * N_X] };
        // W = H_bb E + H_br (6 × 13, by columns) and H_bb e + g_b.
        let mut w = [[0.0; N_EQ]; N_Y];
        for m in 0..N_Y {
            let col = &h[(N_EQ + m) * N_X..(N_EQ + m) * N_X + N_EQ];
            w[m].copy_from_slice(col);
            for k in 0..N_EQ {
                let ekm = e_rows[k][m];
                let h_col_k = &h[k * N_X..k * N_X + N_EQ];
                for p in 0..N_EQ {
                    w[m][p] += h_col_k[p] * ekm;
                }
            }
        }
        let mut h_e_g = [0.0; N_EQ];
        h_e_g.copy_from_slice(&qp.g.as_slice()[..N_EQ]);
        for k in 0..N_EQ {
            let h_col_k = &h[k * N_X..k * N_X + N_EQ];
            for p in 0..N_EQ {
                h_e_g[p] += h_col_k[p] * e_vec[k];
            }
        }
        // H_y = H_rr + H_rb E + Eᵀ W, column by column; then the upper triangle is mirrored so
        // that H_y is exactly symmetric (the two halves round differently).
        let hy = out.h.as_mut_slice();
        for j in 0..N_Y {
            let col = &mut hy[j * N_Y..(j + 1) * N_Y];
            col.copy_from_slice(h_r(N_EQ + j));
            for k in 0..N_EQ {
                let (ekj, wkj) = (e_rows[k][j], w[j][k]);
                let h_rb_k = h_r(k);
                for i in 0..N_Y {
                    col[i] += h_rb_k[i] * ekj + e_rows[k][i] * wkj;
                }
            }
        }
        for j in 0..N_Y {
            for i in (j + 1)..N_Y {
                hy[j * N_Y + i] = hy[i * N_Y + j];
            }
        }
        // g_y = g_r + H_rb e + Eᵀ(H_bb e + g_b).
        let gy = out.g.as_mut_slice();
        gy.copy_from_slice(&qp.g.as_slice()[N_EQ..]);
        for k in 0..N_EQ {
            let h_rb_k = h_r(k);
            for m in 0..N_Y {
                gy[m] += h_rb_k[m] * e_vec[k] + e_rows[k][m] * h_e_g[k];
            }
        }
        // c_y = c_r + Eᵀc_b, d_y = d − c_b·e; rows without a μ_b entry (friction, slack) are
        // copied, disabled rows zeroed.
        let c = qp.c_in.as_slice();
        let c_y = out.c_in.as_mut_slice();
        for i in 0..N_IN {
            let col = &c[i * N_X..(i + 1) * N_X];
            let out_col = &mut c_y[i * N_Y..(i + 1) * N_Y];
            let d = qp.d_in[i];
            out.d_in[i] = d;
            if d == f64::NEG_INFINITY {
                out_col.fill(0.0);
                continue;
            }
            out_col.copy_from_slice(&col[N_EQ..]);
            let c_b = &col[..N_EQ];
            if c_b.iter().all(|v| *v == 0.0) {
                continue;
            }
            let mut d_y = d;
            for k in 0..N_EQ {
                let cbk = c_b[k];
                for m in 0..N_Y {
                    out_col[m] += cbk * e_rows[k][m];
                }
                d_y -= cbk * e_vec[k];
            }
            out.d_in[i] = d_y;
        }
    }

    /// x = [E y + e; y].
    pub fn expand(&self, y: &SVector<f64, N_Y>) -> SVector<f64, N_X> {
        let mut x = SVector::<f64, N_X>::zeros();
        let mu_b = self.e_mat * y + self.e_vec;
        x.fixed_rows_mut::<N_EQ>(X_BASE).copy_from(&mu_b);
        x.fixed_rows_mut::<N_Y>(N_EQ).copy_from(y);
        x
    }
}

/// The WBC QP's solver: the equalities eliminated ([`BaseElimination`]), the QP over y solved
/// (warm-started by the previous solve's active set), the solution and its objective reported
/// over x. Inequality indices are the same over x and y.
#[derive(Clone, Debug)]
pub struct WbcQpSolver {
    eliminated: EliminatedQp,
    solver: QpSolver<N_Y, 0, N_IN>,
    /// The last solution (zero unless solved or stopped at the iteration bound).
    x: SVector<f64, N_X>,
    info: QpInfo,
}

impl WbcQpSolver {
    /// A solver with its work storage; no allocation here or later.
    pub fn new(settings: QpSettings) -> Self {
        Self {
            eliminated: EliminatedQp::new(),
            solver: QpSolver::new(settings),
            x: SVector::zeros(),
            info: QpInfo::UNSOLVED,
        }
    }

    /// Solves `qp`; base rows that do not determine μ_b are reported as invalid input.
    pub fn solve(&mut self, qp: &WbcQp) -> QpInfo {
        let Some(elimination) = BaseElimination::of(qp) else {
            return self.refuse();
        };
        elimination.eliminate(qp, &mut self.eliminated);
        let mut info = self.solver.solve(&self.eliminated);
        self.x = SVector::zeros();
        if matches!(info.status, QpStatus::Solved | QpStatus::MaxIterations) {
            self.x = elimination.expand(self.solver.solution());
            info.objective = qp.objective(&self.x);
        }
        self.info = info;
        info
    }

    /// Records a problem not solved because its data cannot be used (no solution, invalid
    /// input), as [`Self::solve`] does for singular base rows.
    pub fn refuse(&mut self) -> QpInfo {
        self.x = SVector::zeros();
        self.info = QpInfo {
            status: QpStatus::InvalidInput,
            ..QpInfo::UNSOLVED
        };
        self.info
    }

    /// The solution x of the last solve.
    pub fn solution(&self) -> &SVector<f64, N_X> {
        &self.x
    }

    /// The summary of the last solve.
    pub fn info(&self) -> &QpInfo {
        &self.info
    }

    /// Whether inequality `i` was active at the last solution.
    pub fn inequality_active(&self, i: usize) -> bool {
        self.solver.inequality_active(i)
    }

    /// Forget the warm-start hint.
    pub fn reset_warm_start(&mut self) {
        self.solver.reset_warm_start();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic entries of both signs over several decades.
    fn entry(seed: usize) -> f64 {
        let s = libm::sin(12.9898 * seed as f64 + 78.233);
        s * 10f64.powi((seed % 4) as i32 - 1)
    }

    /// A WBC-shaped QP: H = BᵀB + I (positive definite), six equalities whose A_b is diagonally
    /// dominant, some rows without a μ_b entry, some disabled.
    fn problem() -> WbcQp {
        let mut qp = WbcQp::new();
        let b = SMatrix::<f64, N_X, N_X>::from_fn(|r, c| entry(r * N_X + c));
        qp.h = b.transpose() * b + SMatrix::identity();
        qp.g = SVector::from_fn(|r, _| entry(1000 + r));
        for e in 0..N_EQ {
            for k in 0..N_X {
                qp.a_eq[(k, e)] = entry(2000 + e * N_X + k);
            }
            qp.a_eq[(e, e)] += 30.0;
            qp.b_eq[e] = entry(3000 + e);
        }
        for i in 0..N_IN {
            for k in 0..N_X {
                let base_free = i % 3 == 1 && k < N_EQ;
                qp.c_in[(k, i)] = if base_free {
                    0.0
                } else {
                    entry(4000 + i * N_X + k)
                };
            }
            qp.d_in[i] = if i % 5 == 4 {
                f64::NEG_INFINITY
            } else {
                entry(9000 + i)
            };
        }
        qp
    }

    #[test]
    fn the_eliminated_qp_is_the_same_problem_in_y() {
        let qp = problem();
        let elimination = BaseElimination::of(&qp).expect("A_b is diagonally dominant");
        let mut out = EliminatedQp::new();
        elimination.eliminate(&qp, &mut out);
        let scale = 1.0 + qp.h.amax();
        let mut offset = None;
        for trial in 0..20 {
            let y = SVector::<f64, N_Y>::from_fn(|r, _| entry(20_000 + 100 * trial + r));
            let x = elimination.expand(&y);
            // Every x it yields satisfies the equalities.
            for e in 0..N_EQ {
                let residual = qp.a_eq.column(e).dot(&x) - qp.b_eq[e];
                assert!(
                    residual.abs() <= 1e-12 * scale * (1.0 + x.amax()),
                    "{residual}"
                );
            }
            // The objectives differ by a constant ...
            let diff = qp.objective(&x) - out.objective(&y);
            let first = *offset.get_or_insert(diff);
            assert!((diff - first).abs() <= 1e-10 * scale * (1.0 + x.norm_squared()));
            // ... and each enabled inequality has the same residual.
            for i in 0..N_IN {
                assert_eq!(
                    out.d_in[i] == f64::NEG_INFINITY,
                    qp.d_in[i] == f64::NEG_INFINITY
                );
                if qp.d_in[i].is_finite() {
                    let rx = qp.c_in.column(i).dot(&x) - qp.d_in[i];
                    let ry = out.c_in.column(i).dot(&y) - out.d_in[i];
                    assert!((rx - ry).abs() <= 1e-11 * (1.0 + rx.abs()) * (1.0 + x.amax()));
                }
            }
        }
        assert_eq!(out.h, out.h.transpose());
    }

    #[test]
    fn base_rows_that_do_not_determine_mu_b_are_refused() {
        let mut qp = problem();
        // Equality 5 a copy of equality 4 on μ_b: A_b singular.
        for k in 0..N_EQ {
            qp.a_eq[(k, 5)] = qp.a_eq[(k, 4)];
        }
        assert_eq!(BaseElimination::of(&qp), None);
        qp = problem();
        qp.a_eq[(2, 3)] = f64::NAN;
        assert_eq!(BaseElimination::of(&qp), None);
    }
}
