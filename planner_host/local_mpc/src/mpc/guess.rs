//! The linearization point of an update: the previous plan shifted onto the new grid, or the
//! target with the measured joints when there is none.

use nalgebra::Vector3;
use quad_model::N_LEGS;

use super::LocalMpc;
use crate::dynamics::{GRAVITY, StateVector};
use crate::layout::{P, TH, V, W};
use crate::rotation::unwrap_angle;

impl LocalMpc {
    /// Fills `xs`, `us` for the current grid.
    pub(super) fn initialize_guess(&mut self, x_measured: &StateVector) {
        let n = self.settings.intervals;
        let weight = self.params.mass_kg * -GRAVITY[2];
        let share =
            |mode: &[bool; N_LEGS]| weight / mode.iter().filter(|c| **c).count().max(1) as f64;
        match &self.plan {
            Some(prev) => {
                for k in 0..=n {
                    self.xs[k] = prev.state_at(self.times[k]);
                }
                for k in 0..n {
                    let mid = 0.5 * (self.times[k] + self.times[k + 1]);
                    let (f_prev, qd_prev, c_prev) = prev.input_at(mid);
                    let mode = self.modes[k];
                    for leg in 0..N_LEGS {
                        let slot: Vector3<f64> = if mode[leg] {
                            if c_prev[leg] {
                                f_prev[leg]
                            } else {
                                Vector3::new(0.0, 0.0, share(&mode))
                            }
                        } else {
                            qd_prev.fixed_rows::<3>(3 * leg).into_owned()
                        };
                        self.us[k].fixed_rows_mut::<3>(3 * leg).copy_from(&slot);
                    }
                }
            }
            None => {
                for k in 0..=n {
                    let tg = &self.targets[k];
                    let mut x = *x_measured;
                    x.fixed_rows_mut::<3>(P).copy_from(&tg.p);
                    x.fixed_rows_mut::<3>(TH).copy_from(&tg.theta);
                    x.fixed_rows_mut::<3>(V).copy_from(&tg.v);
                    x.fixed_rows_mut::<3>(W).copy_from(&tg.omega);
                    self.xs[k] = x;
                }
                for k in 0..n {
                    let mode = self.modes[k];
                    for leg in 0..N_LEGS {
                        let slot = if mode[leg] {
                            Vector3::new(0.0, 0.0, share(&mode))
                        } else {
                            Vector3::zeros()
                        };
                        self.us[k].fixed_rows_mut::<3>(3 * leg).copy_from(&slot);
                    }
                }
            }
        }
        self.xs[0] = *x_measured;
        // Keep the guessed yaw on the measured branch.
        for k in 1..=n {
            let prev_yaw = self.xs[k - 1][TH + 2];
            self.xs[k][TH + 2] = unwrap_angle(self.xs[k][TH + 2], prev_yaw);
        }
    }
}
