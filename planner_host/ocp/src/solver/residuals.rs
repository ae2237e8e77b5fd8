//! The KKT residuals at the current iterate, the infeasibility certificate tested on its
//! multipliers, the objective and the data scales of the relative tolerances.

use super::OcpSolver;
use super::workspace::g_row_axpy;
use crate::qp::OcpQp;
use nalgebra::DVector;

/// Scalars of one residual evaluation.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Residuals {
    pub(super) stat: f64,
    pub(super) eq: f64,
    pub(super) ineq: f64,
    pub(super) mu: f64,
    pub(super) finite: bool,
    pub(super) infeasible: bool,
    /// Largest term summed into the stationarity residual (for the relative tolerance).
    pub(super) dual_scale: f64,
    /// Largest term of the primal residuals.
    pub(super) primal_scale: f64,
    /// Sum of all residual entries (NaN detector).
    pub(super) sum: f64,
    /// Farkas value over the ℓ1 norm of the certificate residual (a lower bound on ‖z‖∞ of
    /// every feasible point); 0 when the multipliers certify nothing.
    pub(super) cert_ratio: f64,
    /// ‖z‖∞ of the current iterate.
    pub(super) z_max: f64,
}

impl OcpSolver {
    /// Residuals of the KKT system at the current iterate, and the infeasibility certificate test.
    pub(super) fn residuals(&mut self, qp: &OcpQp, infeasibility_ratio: f64) -> Residuals {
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

    /// Whether the multipliers of the full Newton step (λ clipped at 0) form an infeasibility
    /// certificate. On infeasible problems the slacks of the conflicting rows collapse and the
    /// step length with them, while the *direction* of the dual step already points along the
    /// Farkas certificate; evaluated only when the step is short.
    pub(super) fn full_step_certifies(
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

    pub(super) fn objective(&mut self, qp: &OcpQp) -> f64 {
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
}

/// `(1 + max ‖q, r‖∞, 1 + max ‖b, x0‖∞)`: the scales of the relative tolerances.
pub(super) fn data_scales(qp: &OcpQp) -> (f64, f64) {
    let inf = |v: &DVector<f64>| v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let mut d: f64 = 0.0;
    let mut p: f64 = inf(&qp.x0);
    for st in &qp.stages {
        d = d.max(inf(&st.q)).max(inf(&st.r));
        p = p.max(inf(&st.b));
    }
    (1.0 + d, 1.0 + p)
}
