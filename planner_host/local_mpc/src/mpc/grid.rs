//! The shooting grid: node offsets, the node times of an update with each interval's contact mode
//! and target, and the swings the grid is too coarse to model.

use super::LocalMpc;
use crate::contact::ContactPlan;
use crate::dynamics::StateVector;
use crate::layout::TH;
use crate::rotation::unwrap_angle;
use crate::target::RobotTarget;
use quad_model::N_LEGS;

/// Node offsets `τ_0 = 0 < … < τ_N = T`: `fine` intervals of `fine_dt`, then even ones.
pub fn time_grid(horizon_s: f64, intervals: usize, fine: usize, fine_dt_s: f64) -> Vec<f64> {
    let fine = fine.min(intervals);
    let fine_end = fine as f64 * fine_dt_s;
    let coarse = intervals - fine;
    let coarse_dt = if coarse > 0 {
        (horizon_s - fine_end) / coarse as f64
    } else {
        0.0
    };
    let mut out = Vec::with_capacity(intervals + 1);
    for k in 0..=intervals {
        let t = if k <= fine {
            k as f64 * fine_dt_s
        } else {
            fine_end + (k - fine) as f64 * coarse_dt
        };
        out.push(t);
    }
    if coarse == 0 {
        // All fine: stretch to the horizon so τ_N = T.
        let scale = horizon_s / fine_end.max(f64::MIN_POSITIVE);
        out.iter_mut().for_each(|t| *t *= scale);
    }
    out
}

impl LocalMpc {
    /// Lays the node times `t_now + τ_k`, gives every interval the contact mode at its midpoint
    /// and reads the target at every node (yaw unwrapped along the horizon from the measured
    /// one). Fails on a non-finite target.
    pub(super) fn lay_grid(
        &mut self,
        t_now_s: f64,
        x_measured: &StateVector,
        target: &dyn Fn(f64) -> RobotTarget,
        contacts: &ContactPlan,
    ) -> Result<(), &'static str> {
        let n = self.settings.intervals;
        for k in 0..=n {
            self.times[k] = t_now_s + self.offsets[k];
        }
        // Offsets below the resolution of t_now would collapse intervals to zero length.
        if self.times.windows(2).any(|w| w[1] <= w[0]) {
            return Err("node times not increasing at this t_now_s (f64 resolution)");
        }
        for k in 0..n {
            let mid = 0.5 * (self.times[k] + self.times[k + 1]);
            self.modes[k] = core::array::from_fn(|leg| contacts.in_contact(leg, mid));
        }
        self.targets.clear();
        let mut yaw = x_measured[TH + 2];
        for k in 0..=n {
            let mut tg = target(self.times[k]);
            tg.theta[2] = unwrap_angle(tg.theta[2], yaw);
            yaw = tg.theta[2];
            let finite =
                tg.p.iter()
                    .chain(tg.theta.iter())
                    .chain(tg.v.iter())
                    .chain(tg.omega.iter())
                    .all(|v| v.is_finite());
            if !finite {
                return Err("target not finite");
            }
            self.targets.push(tg);
        }
        Ok(())
    }

    /// Swings between the first and the last interval midpoint that contain no midpoint, i.e.
    /// that no interval of the current grid models. (One that has landed before the first
    /// midpoint, or lifts off after the last, is at the edge of the horizon, not a grid defect.)
    pub(super) fn unresolved_swings(&self, contacts: &ContactPlan) -> usize {
        let n = self.settings.intervals;
        let mid = |k: usize| 0.5 * (self.times[k] + self.times[k + 1]);
        let (first, last) = (mid(0), mid(n - 1));
        let mut count = 0;
        for leg in 0..N_LEGS {
            for sw in &contacts.swings[leg] {
                if sw.touchdown_s <= first || sw.liftoff_s >= last {
                    continue;
                }
                let modelled = (0..n).any(|k| sw.liftoff_s < mid(k) && mid(k) < sw.touchdown_s);
                if !modelled {
                    count += 1;
                }
            }
        }
        count
    }
}
