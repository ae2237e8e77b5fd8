//! The per-stage work buffers, sized once, and how each solve fills them from the QP (bounds,
//! sparse constraint rows, equalities) and from the warm start (the initial iterate).

use super::{OcpSolution, OcpSolver, WarmStart};
use crate::qp::{OcpQp, StageDims, finite_lower, finite_upper};

/// Work buffers of one stage (column-major flat matrices).
#[derive(Clone, Debug)]
pub(super) struct StageWork {
    pub(super) nx: usize,
    pub(super) nu: usize,
    pub(super) ng: usize,
    pub(super) nx1: usize,
    pub(super) nz: usize,
    pub(super) nc: usize,
    // Constraint data gathered at the start of each solve.
    pub(super) lb: Vec<f64>,
    pub(super) ub: Vec<f64>,
    pub(super) has_l: Vec<bool>,
    pub(super) has_u: Vec<bool>,
    // Inputs with equal bounds (e.g. zero swing-leg forces): held fixed and eliminated from the
    // Riccati factorisation instead of being squeezed between two barriers, which would make
    // W = λ/t blow up and ruin the conditioning near the solution.
    pub(super) fixed: Vec<bool>,
    // Equality rows (equal finite bounds on a state or a general row, e.g. stance feet that must
    // not move): a free multiplier `nu_eq` and a primal-dual regularised Newton step
    // (weight 1/eq_reg) instead of two barriers that would have to close a zero-width gap.
    pub(super) eq: Vec<bool>,
    pub(super) nu_eq: Vec<f64>,
    pub(super) r_e: Vec<f64>,
    pub(super) dnu: Vec<f64>,
    // Raw stationarity of each fixed input (= its equality multiplier, sign per `lam_lb`).
    pub(super) fix_mult: Vec<f64>,
    // Sparse rows of [D C] (column index into z = [u; x]).
    pub(super) g_ptr: Vec<usize>,
    pub(super) g_idx: Vec<usize>,
    pub(super) g_val: Vec<f64>,
    // Iterate.
    pub(super) z: Vec<f64>,
    pub(super) pi: Vec<f64>,
    pub(super) t_l: Vec<f64>,
    pub(super) lam_l: Vec<f64>,
    pub(super) t_u: Vec<f64>,
    pub(super) lam_u: Vec<f64>,
    // Residuals.
    pub(super) r_d: Vec<f64>,
    pub(super) cert: Vec<f64>,
    pub(super) r_dyn: Vec<f64>,
    pub(super) r_pl: Vec<f64>,
    pub(super) r_pu: Vec<f64>,
    pub(super) rc_l: Vec<f64>,
    pub(super) rc_u: Vec<f64>,
    // Step.
    pub(super) dz: Vec<f64>,
    pub(super) dpi: Vec<f64>,
    pub(super) dt_l: Vec<f64>,
    pub(super) dlam_l: Vec<f64>,
    pub(super) dt_u: Vec<f64>,
    pub(super) dlam_u: Vec<f64>,
    // Riccati.
    pub(super) ba: Vec<f64>,
    // [B A] by columns (row indices and values), used instead of the dense products when the
    // dynamics Jacobians are sparse (e.g. integrators, forces entering only the velocity rows).
    pub(super) ba_ptr: Vec<usize>,
    pub(super) ba_idx: Vec<usize>,
    pub(super) ba_val: Vec<f64>,
    pub(super) ba_sparse: bool,
    // Lower triangle of the stage Hessian [R Sᵀ; S Q] (z = [u; x], ld nz), copied once per
    // solve; each factorisation starts from it.
    pub(super) h0: Vec<f64>,
    // [B A]ᵀ (nz × nx1), so that [B A]ᵀ·(P·[B A]) runs as a column-oriented product.
    pub(super) bat: Vec<f64>,
    pub(super) pba: Vec<f64>,
    pub(super) m: Vec<f64>,
    pub(super) p_mat: Vec<f64>,
    pub(super) gt: Vec<f64>,
    pub(super) pb: Vec<f64>,
    pub(super) p_vec: Vec<f64>,
    pub(super) tmp: Vec<f64>,
}

impl StageWork {
    pub(super) fn new(d: StageDims, nx1: usize) -> Self {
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
    pub(super) fn g_row_dot(&self, i: usize, v: &[f64]) -> f64 {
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

impl StageWork {
    /// The `C x0` part of general row `i` at stage 0 (0 for box rows of `u`).
    pub(super) fn g_x_part(&self, i: usize) -> f64 {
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

/// `out += G_iᵀ · wt` for the constraint rows of a stage (a free function so that callers can
/// borrow the output from another field of the same stage).
#[inline]
pub(super) fn g_row_axpy(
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

impl OcpSolver {
    /// Copies bounds and the sparse rows of `[D C]`; false when some `lb > ub` (infeasible).
    pub(super) fn gather_constraints(&mut self, qp: &OcpQp) -> bool {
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

    pub(super) fn initialize(&mut self, qp: &OcpQp, sol: &OcpSolution) {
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

    pub(super) fn active_count(&self) -> usize {
        self.work
            .iter()
            .map(|w| {
                w.has_l.iter().filter(|&&h| h).count() + w.has_u.iter().filter(|&&h| h).count()
            })
            .sum()
    }
}
