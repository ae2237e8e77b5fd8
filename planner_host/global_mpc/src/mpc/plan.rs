//! The plan between updates: the previous plan shifted to the new time is the next linearization
//! trajectory (the warm start), and the linearization trajectory after the step is published as
//! the new plan, if it passes the acceptance check; otherwise the last accepted plan, braked to
//! rest at its end, is published (see [`GlobalMpc::trajectory`]).

use nalgebra::Vector3;

use super::GlobalMpc;
use crate::dynamics::{Input, NU};
use crate::team::{PayloadState, PayloadTrajectory};

impl GlobalMpc {
    /// Shifts the previous plan to `t_s` by resampling it (any elapsed time, not just whole nodes),
    /// or starts from rest at `x0` when there is none or it has ended (its last node, held over
    /// the whole horizon with its velocity, would be a linearization far from any motion).
    pub(super) fn warm_start(&mut self, t_s: f64, x0: &PayloadState) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        if self.has_plan && t_s >= self.plan.t0_s && t_s < self.plan.end_time_s() {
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

    /// Publishes an accepted plan and keeps a copy to fall back to.
    pub(super) fn publish_accepted(&mut self, t_s: f64) {
        self.publish(t_s);
        copy_trajectory(&mut self.accepted, &self.plan);
        self.has_accepted = true;
    }

    /// Publishes the fallback after a rejected update (see [`GlobalMpc::trajectory`]): the last
    /// accepted plan with its final `fallback_brake_time_s` re-timed to a stop, or `x0` held at
    /// rest from `t_s` when no plan was ever accepted.
    pub(super) fn publish_fallback(&mut self, t_s: f64, x0: &PayloadState) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        self.has_plan = true;
        if !self.has_accepted {
            let rest = PayloadState {
                v: Vector3::zeros(),
                omega: Vector3::zeros(),
                ..*x0
            };
            self.plan.t0_s = t_s;
            self.plan.times_s.resize(n + 1, 0.0);
            self.plan.states.resize(n + 1, rest);
            self.plan.inputs.resize(n, [0.0; NU]);
            for k in 0..=n {
                self.plan.times_s[k] = t_s + k as f64 * dt;
                self.plan.states[k] = rest;
            }
            self.plan.inputs.iter_mut().for_each(|u| u.fill(0.0));
            return;
        }
        let a = &self.accepted;
        // At rest from the last node but one, so the last interval's input (which `sample_input`
        // also holds after the end) is zero.
        let t_stop = a.times_s[a.times_s.len().saturating_sub(2)];
        let brake = self
            .settings
            .fallback_brake_time_s
            .min(t_stop - a.t0_s)
            .max(1e-9);
        let t_brake = t_stop - brake;
        copy_trajectory(&mut self.plan, a);
        // τ(t): the accepted plan's time reached at time t. Identity before t_brake, then
        // τ̇ = 1 − u/T_b (u = t − t_brake) down to zero at t_stop: τ(t_stop) = t_stop − T_b/2.
        for k in 0..self.plan.states.len() {
            let t = self.plan.times_s[k];
            if t <= t_brake {
                continue;
            }
            let u = (t - t_brake).min(brake);
            let rate = 1.0 - u / brake;
            let tau = t_brake + u - u * u / (2.0 * brake);
            let mut x = a.sample(tau).unwrap_or(self.plan.states[k]);
            x.v *= rate;
            x.omega *= rate;
            self.plan.states[k] = x;
        }
        // The inputs of the re-timed stretch from the re-timed velocities (F is the net force,
        // gravity included: v̇ = F/m; Euler's equation for τ), the last one zero (at rest).
        let m = self.inertia.mass_kg;
        let inertia = self.inertia.inertia;
        for k in 0..self.plan.inputs.len() {
            if self.plan.times_s[k + 1] <= t_brake {
                continue;
            }
            let span = (self.plan.times_s[k + 1] - self.plan.times_s[k]).max(1e-9);
            let (x, y) = (&self.plan.states[k], &self.plan.states[k + 1]);
            let f = m * (y.v - x.v) / span;
            let w = x.omega;
            let tau = inertia * (y.omega - w) / span + w.cross(&(inertia * w));
            self.plan.inputs[k] = [f.x, f.y, f.z, tau.x, tau.y, tau.z];
        }
    }
}

/// `*to = from.clone()` in place: the derived `clone_from` of a struct allocates new vectors,
/// this reuses `to`'s (the update must not allocate).
fn copy_trajectory(to: &mut PayloadTrajectory, from: &PayloadTrajectory) {
    to.t0_s = from.t0_s;
    to.times_s.clone_from(&from.times_s);
    to.states.clone_from(&from.states);
    to.inputs.clone_from(&from.inputs);
}
