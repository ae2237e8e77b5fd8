//! The step along a Newton direction: the fraction-to-the-boundary length, the complementarity it
//! would reach, and the update of the iterate.

use super::OcpSolver;

impl OcpSolver {
    /// Largest `α` (∞ when nothing limits it) keeping `t + αΔt ≥ 0` and `λ + αΔλ ≥ 0`.
    pub(super) fn max_step(&self) -> f64 {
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
    pub(super) fn mu_after(&self, alpha: f64) -> f64 {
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

    pub(super) fn take_step(&mut self, alpha: f64) {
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
}
