//! After a solved QP: the full step applied to the guess, and the plan read off the new guess
//! (states, inputs, forces, joint velocities, feet, touchdowns).

use nalgebra::Vector3;
use quad_model::N_LEGS;

use super::{LocalMpc, foot_position_jacobian};
use crate::contact::ContactPlan;
use crate::dynamics::{IntervalModel, ReducedInput, StateVector, forces, step};
use crate::plan::{LocalPlan, PlannedTouchdown};

impl LocalMpc {
    /// Applies the QP step to the guess and builds the plan; `None` if anything is not finite.
    pub(super) fn apply_step(&mut self, contacts: &ContactPlan) -> Option<LocalPlan> {
        let n = self.settings.intervals;
        let mut xs = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let dx = &self.solution.x[k];
            let x = self.xs[k] + StateVector::from_fn(|i, _| dx[i]);
            xs.push(x);
        }
        let mut us = Vec::with_capacity(n);
        for k in 0..n {
            let du = &self.solution.u[k];
            us.push(self.us[k] + ReducedInput::from_fn(|i, _| du[i]));
        }
        let mut forces_out = Vec::with_capacity(n);
        let mut qd_out = Vec::with_capacity(n);
        for k in 0..n {
            let model = IntervalModel {
                params: &self.params,
                contact: self.modes[k],
                dt_s: self.times[k + 1] - self.times[k],
            };
            let (_, qd) = step(&model, &xs[k], &us[k], &self.kin[k]);
            forces_out.push(forces(&self.modes[k], &us[k]));
            qd_out.push(qd);
        }
        // Feet at each node from the linearized kinematics (first order in the step).
        let mut feet = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let dx = &self.solution.x[k];
            let dxs = StateVector::from_fn(|i, _| dx[i]);
            let f: [Vector3<f64>; N_LEGS] = core::array::from_fn(|leg| {
                let (p, j) = foot_position_jacobian(&self.xs[k], &self.kin[k], leg);
                p + j * dxs
            });
            feet.push(f);
        }
        let mut touchdowns = Vec::new();
        for k in 1..=n {
            for leg in 0..N_LEGS {
                let prev_swing = !self.modes[k - 1][leg];
                let now_stance = if k == n {
                    contacts.in_contact(leg, self.times[k])
                } else {
                    self.modes[k][leg]
                };
                if prev_swing && now_stance {
                    let mid_prev = 0.5 * (self.times[k - 1] + self.times[k]);
                    if let Some(sw) = contacts.swing_at(leg, mid_prev) {
                        touchdowns.push(PlannedTouchdown {
                            leg,
                            node: k,
                            t_s: self.times[k],
                            p_foot: feet[k][leg],
                            target: sw.touchdown.clone(),
                        });
                    }
                }
            }
        }
        let finite = xs.iter().all(|x| x.iter().all(|v| v.is_finite()))
            && us.iter().all(|u| u.iter().all(|v| v.is_finite()))
            && qd_out.iter().all(|q| q.iter().all(|v| v.is_finite()))
            && feet
                .iter()
                .all(|f| f.iter().all(|p| p.iter().all(|v| v.is_finite())));
        if !finite {
            return None;
        }
        self.xs.copy_from_slice(&xs);
        self.us.copy_from_slice(&us);
        Some(LocalPlan {
            times_s: self.times.clone(),
            states: xs,
            inputs: us,
            forces: forces_out,
            joint_velocities: qd_out,
            modes: self.modes.clone(),
            feet,
            touchdowns,
            contacts: contacts.clone(),
            mass_kg: self.params.mass_kg,
            foot_radius_m: self.kinematics.model().foot_radius(),
        })
    }
}
