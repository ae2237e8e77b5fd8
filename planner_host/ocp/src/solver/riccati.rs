//! The Newton system of the interior point: complementarity right-hand sides, the barrier-
//! augmented Riccati factorisation and the solve that reuses it for predictor and corrector.

use super::OcpSolver;
use super::workspace::g_row_axpy;
use crate::qp::OcpQp;

impl OcpSolver {
    /// `t∘λ + Δt_aff∘Δλ_aff − σμ` (corrector).
    pub(super) fn set_comp_rhs(&mut self, target: Option<f64>) {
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

    /// Complementarity right-hand side `t∘λ − target` (no second-order term).
    pub(super) fn set_comp_rhs_centred(&mut self, target: f64) {
        for w in &mut self.work {
            for i in 0..w.nc {
                w.rc_l[i] = w.t_l[i] * w.lam_l[i] - target;
                w.rc_u[i] = w.t_u[i] * w.lam_u[i] - target;
            }
        }
    }

    /// Builds the barrier-augmented Hessians and runs the matrix Riccati recursion.
    pub(super) fn factorize(&mut self, reg: f64) -> bool {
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

    /// Solves the Newton system for the current right-hand sides (factorisation reused).
    pub(super) fn solve_newton(&mut self, _qp: &OcpQp) {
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
}
