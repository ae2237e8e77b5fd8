//! The plan between updates: the previous plan shifted to the new time is the next linearization
//! trajectory (the warm start), and the linearization trajectory after the step is published as
//! the new plan.

use nalgebra::Vector3;

use super::GlobalMpc;
use crate::dynamics::{Input, NU};
use crate::team::PayloadState;

impl GlobalMpc {
    /// Shifts the previous plan to `t_s` by resampling it (any elapsed time, not just whole nodes),
    /// or starts from rest at `x0` when there is none.
    pub(super) fn warm_start(&mut self, t_s: f64, x0: &PayloadState) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        if self.has_plan && t_s >= self.plan.t0_s {
            for k in 0..=n {
                let t = t_s + k as f64 * dt;
                if let Some(s) = self.plan.sample(t) {
                    self.x_bar[k] = s;
                }
                if k < n
                    && let Some(u) = self.plan.sample_input(t)
                {
                    self.u_bar[k] = Input::from_column_slice(&u);
                }
            }
        } else {
            // At rest at the start: every node is as collision-free as the start, so the first
            // linearization is feasible whenever the start is.
            let rest = PayloadState {
                v: Vector3::zeros(),
                omega: Vector3::zeros(),
                ..*x0
            };
            self.x_bar.iter_mut().for_each(|x| *x = rest);
            self.u_bar.iter_mut().for_each(|u| u.fill(0.0));
        }
        self.x_bar[0] = *x0;
    }

    /// Publishes the linearization trajectory as the plan starting at `t_s`.
    pub(super) fn publish(&mut self, t_s: f64) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        self.plan.t0_s = t_s;
        self.plan.times_s.resize(n + 1, 0.0);
        self.plan.states.resize(n + 1, self.x_bar[0]);
        self.plan.inputs.resize(n, [0.0; NU]);
        for k in 0..=n {
            self.plan.times_s[k] = t_s + k as f64 * dt;
            self.plan.states[k] = self.x_bar[k];
        }
        for k in 0..n {
            self.plan.inputs[k].copy_from_slice(self.u_bar[k].as_slice());
        }
        self.has_plan = true;
    }
}
