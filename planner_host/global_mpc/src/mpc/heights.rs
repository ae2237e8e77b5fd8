//! Robot heights `h_min ≤ p^z_r,i − terrain(p^x_r,i, p^y_r,i) ≤ h_max`: their rows in the QP
//! (after the barrier rows) and their values on the nonlinear plan.

use quad_model::spatial::skew;

use super::{ConstraintId, GlobalMpc, Violation};
use crate::reference::TerrainHeight;
use crate::team::{N_ROBOTS, PayloadState};

/// Rows of the robot heights, after the barrier rows: one per robot.
pub(super) const N_HEIGHT_ROWS: usize = N_ROBOTS;

impl GlobalMpc {
    /// Stage `k`'s robot-height rows (none at the measured node 0). The terrain's slope is
    /// neglected in the Jacobian: stepping-stone maps are piecewise flat.
    pub(super) fn fill_height_rows(&mut self, k: usize, terrain: &dyn TerrainHeight) {
        if k == 0 {
            return;
        }
        let rows = self.obstacles.len() * self.spheres.len();
        let s = &self.settings;
        let st = &mut self.ws.qp.stages[k];
        let x = self.x_bar[k];
        let rot = x.q.to_rotation_matrix().into_inner();
        for robot in 0..N_ROBOTS {
            let a = self.geometry.rod_end_in_payload(robot);
            let pr = self.geometry.robot_position(&x.p, &x.q, robot);
            let ground = terrain.height_at(pr.x, pr.y);
            let dz_dtheta = (-rot * skew(&a)).row(2).into_owned();
            let row = rows + robot;
            st.C[(row, 2)] = 1.0;
            for c in 0..3 {
                st.C[(row, 3 + c)] = dz_dtheta[c];
            }
            st.lg[row] = s.robot_height_min_m + ground - pr.z;
            st.ug[row] = s.robot_height_max_m + ground - pr.z;
        }
    }

    /// Appends to `out` every robot-height bound violated at state `x` of node `node`.
    pub(super) fn push_height_violations(
        &self,
        node: usize,
        x: &PayloadState,
        terrain: &dyn TerrainHeight,
        out: &mut Vec<Violation>,
    ) {
        let s = &self.settings;
        let tol = s.violation_tolerance;
        for robot in 0..N_ROBOTS {
            let pr = self.geometry.robot_position(&x.p, &x.q, robot);
            let height = pr.z - terrain.height_at(pr.x, pr.y);
            if height - s.robot_height_min_m < -tol {
                out.push(Violation {
                    node,
                    constraint: ConstraintId::RobotHeightMin { robot },
                    value: height - s.robot_height_min_m,
                });
            }
            if s.robot_height_max_m - height < -tol {
                out.push(Violation {
                    node,
                    constraint: ConstraintId::RobotHeightMax { robot },
                    value: s.robot_height_max_m - height,
                });
            }
        }
    }
}
