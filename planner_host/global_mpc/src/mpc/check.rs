//! The nonlinear check of a plan: every constraint evaluated on the true functions at every node,
//! so a linearization that looked feasible cannot hide a real violation.

use super::{ConstraintId, GlobalMpc, Violation};
use crate::dynamics::{self, NU, difference};
use crate::reference::TerrainHeight;

impl GlobalMpc {
    /// Every nonlinear constraint of the plan at every node (k ≥ 1 for states; the start was
    /// checked before planning).
    pub(super) fn check_plan(&self, terrain: &dyn TerrainHeight) -> Vec<Violation> {
        let mut out = Vec::new();
        let n = self.settings.horizon_nodes;
        let s = &self.settings;
        let tol = s.violation_tolerance;
        for k in 1..=n {
            let x = &self.x_bar[k];
            out.extend(self.barrier_violations_at(k, x));
            self.push_height_violations(k, x, terrain, &mut out);
        }
        for k in 0..n {
            for i in 0..NU {
                let u = self.u_bar[k][i];
                let margin = (u - s.u_min[i]).min(s.u_max[i] - u);
                if margin < -tol {
                    out.push(Violation {
                        node: k,
                        constraint: ConstraintId::Input { index: i },
                        value: margin,
                    });
                }
            }
            let next = dynamics::step(
                &self.inertia,
                &self.inertia_inv,
                &self.x_bar[k],
                &self.u_bar[k],
                s.dt_s,
            );
            let defect = difference(&next, &self.x_bar[k + 1]).amax();
            if defect > tol {
                out.push(Violation {
                    node: k,
                    constraint: ConstraintId::Dynamics,
                    value: -defect,
                });
            }
        }
        out
    }

    /// Re-checks the current plan against every nonlinear constraint (what [`Self::update`]
    /// reports), e.g. after changing obstacles.
    pub fn check_current_plan(&self, terrain: &dyn TerrainHeight) -> Vec<Violation> {
        self.check_plan(terrain)
    }
}
