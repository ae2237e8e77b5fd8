//! The primal-dual solution: its shape, the warm start it carries in, the result written out.

use super::OcpSolver;
use crate::qp::StageDims;
use nalgebra::DVector;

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

impl OcpSolver {
    pub(super) fn solution_shapes_ok(&self, sol: &OcpSolution) -> bool {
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

    pub(super) fn write_solution(&self, sol: &mut OcpSolution) {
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
