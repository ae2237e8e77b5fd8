//! Obstacle barriers `B = d_j(c_s(x)) − r_s ≥ 0`: which face of a box each collision sphere keeps
//! to, the barriers' values and error-state gradients at every node, their rows in the QP (hard or
//! discrete-time CBF), and their values on the nonlinear plan.

use nalgebra::SMatrix;
use quad_model::spatial::skew;

use super::{BarrierForm, ConstraintId, GlobalMpc, Violation};
use crate::dynamics::NX;
use crate::reference::TerrainHeight;
use crate::team::PayloadState;

impl GlobalMpc {
    /// Picks the box face each (obstacle, sphere) pair keeps to over the whole horizon.
    pub(super) fn choose_faces(&mut self, terrain: &dyn TerrainHeight) {
        let n = self.settings.horizon_nodes;
        let ns = self.spheres.len();
        // One face per (obstacle, sphere) for the whole horizon: the one the reference leaves a
        // box through with the least depth at its deepest node (the way around, under or over);
        // choosing per node would let neighbouring nodes pick opposite faces (enter vs exit) and
        // make the QP infeasible.
        self.face_choice.clear();
        for j in 0..self.obstacles.len() {
            for s in 0..ns {
                let r = self.spheres[s].radius_m;
                let o = &self.obstacles[j];
                let mut worst = [f64::NEG_INFINITY; 6];
                let mut inside = false;
                for k in 0..=n {
                    let (c_ref, _) = self.body_point(s, o, &self.x_ref[k]);
                    if let Some(depths) = o.face_depths(&c_ref, r) {
                        inside = true;
                        for f in 0..6 {
                            worst[f] = worst[f].max(depths[f]);
                        }
                    }
                }
                let ground = terrain.height_at(self.x_ref[0].p.x, self.x_ref[0].p.y);
                let bottom_ok = o.bottom_z() - r - ground >= self.settings.robot_height_min_m;
                let top_ok = o.top_z() + r - ground <= self.settings.robot_height_max_m;
                let mut best = None;
                if inside {
                    // Plus how far the measured start is on the wrong side of the face: a team
                    // already under a box must not be told to leave it through the back face
                    // within one node.
                    let (c0, _) = self.body_point(s, o, &self.x_bar[0]);
                    for (f, &worst_depth) in worst.iter().enumerate() {
                        if (f == 4 && !bottom_ok) || (f == 5 && !top_ok) {
                            continue;
                        }
                        // Weighted above the reference's depth: the start cannot move fast.
                        let d = worst_depth + 2.0 * (-o.face_barrier(f, &c0, r).0).max(0.0);
                        if best.is_none_or(|(_, bd)| d < bd) {
                            best = Some((f, d));
                        }
                    }
                }
                self.face_choice.push(best.map(|(f, _)| f));
            }
        }
    }

    /// Barrier values and their error-state gradients at every node, with the faces chosen by
    /// [`Self::choose_faces`].
    pub(super) fn linearize_barriers(&mut self) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        let ns = self.spheres.len();
        for k in 0..=n {
            let x = self.x_bar[k];
            let rot = x.q.to_rotation_matrix().into_inner();
            for s in 0..ns {
                let r = self.spheres[s].radius_m;
                for (j, o) in self.obstacles.iter().enumerate() {
                    let (c, a) = self.body_point(s, o, &x);
                    let (c_ref, _) = self.body_point(s, o, &self.x_ref[k]);
                    // The chosen face only where the plan can reach its side by then: a node
                    // whose point is still on the wrong side by more than `face_switch_speed ·
                    // t_k` keeps the signed distance at its own point (the face it faces now).
                    let reach = self.settings.face_switch_speed_mps * k as f64 * dt;
                    let face = self.face_choice[j * ns + s].filter(|&f| {
                        o.face_depths(&c_ref, r).is_some()
                            && o.face_depths(&c, r).is_none()
                            && -o.face_barrier(f, &c, r).0 <= reach
                    });
                    // A capsule's face barrier is linear along its axis: least at an end.
                    let (c, a) = match face {
                        Some(f) if self.spheres[s].is_capsule() => {
                            let sp = &self.spheres[s];
                            let w = x.p + sp.offset_world;
                            let a0 = sp.offset_payload - sp.half_axis_payload;
                            let a1 = sp.offset_payload + sp.half_axis_payload;
                            let (c0, c1) = (w + x.q * a0, w + x.q * a1);
                            if o.face_barrier(f, &c0, r).0 <= o.face_barrier(f, &c1, r).0 {
                                (c0, a0)
                            } else {
                                (c1, a1)
                            }
                        }
                        _ => (c, a),
                    };
                    // ∂c/∂δθ = −R[a]× (right perturbation q = q̄ Exp(δθ)).
                    let dc_dtheta = -rot * skew(&a);
                    let (h, g) = match face {
                        Some(f) => o.face_barrier(f, &c, r),
                        None => {
                            let (d, g) = o.signed_distance(&c);
                            (d - r, g)
                        }
                    };
                    let row = j * ns + s;
                    self.h_val[k][row] = h;
                    let mut grad = SMatrix::<f64, 1, NX>::zeros();
                    grad.fixed_view_mut::<1, 3>(0, 0).copy_from(&g.transpose());
                    grad.fixed_view_mut::<1, 3>(0, 3)
                        .copy_from(&(g.transpose() * dc_dtheta));
                    self.h_grad[k][row] = grad;
                }
            }
        }
    }

    /// Stage `k`'s barrier rows (the first `obstacles · spheres` rows of its constraints).
    pub(super) fn fill_barrier_rows(&mut self, k: usize) {
        let terminal = k == self.settings.horizon_nodes;
        let rows = self.obstacles.len() * self.spheres.len();
        let act = self.settings.activation_distance_m;
        let margin = self.settings.barrier_margin_m;
        let st = &mut self.ws.qp.stages[k];
        match self.settings.barrier {
            BarrierForm::Hard => {
                if k >= 1 {
                    for row in 0..rows {
                        let h = self.h_val[k][row];
                        if h < act {
                            st.C.row_mut(row).copy_from(&self.h_grad[k][row]);
                            st.lg[row] = margin - h;
                        }
                    }
                }
            }
            BarrierForm::DiscreteCbf { gamma } => {
                if !terminal {
                    // h_{k+1} + G_{k+1}(Aδx + Bδu + b) ≥ (1 − γ)(h_k + G_k δx).
                    for row in 0..rows {
                        let (h0, h1) = (self.h_val[k][row], self.h_val[k + 1][row]);
                        if h0.min(h1) < act {
                            let g1 = &self.h_grad[k + 1][row];
                            let c = g1 * self.a_k[k] - (1.0 - gamma) * self.h_grad[k][row];
                            st.C.row_mut(row).copy_from(&c);
                            st.D.row_mut(row).copy_from(&(g1 * self.b_k[k]));
                            st.lg[row] =
                                margin + (1.0 - gamma) * h0 - h1 - (g1 * self.defect[k])[0];
                        }
                    }
                }
            }
        }
    }

    /// Every collision sphere's barrier violated at state `x` of node `node`.
    pub(super) fn barrier_violations_at(&self, node: usize, x: &PayloadState) -> Vec<Violation> {
        let mut out = Vec::new();
        let tol = self.settings.violation_tolerance;
        for s in 0..self.spheres.len() {
            for (j, o) in self.obstacles.iter().enumerate() {
                let h = self.barrier_value(s, o, x);
                if h < -tol {
                    out.push(Violation {
                        node,
                        constraint: ConstraintId::Obstacle {
                            obstacle: j,
                            sphere: s,
                            body: self.spheres[s].body,
                        },
                        value: h,
                    });
                }
            }
        }
        out
    }

    /// The smallest obstacle-barrier value over the plan's nodes 1..=N and all spheres, m
    /// (`+∞` without obstacles).
    pub fn min_barrier(&self) -> f64 {
        let mut m = f64::INFINITY;
        for x in &self.x_bar[1..] {
            for s in 0..self.spheres.len() {
                for o in &self.obstacles {
                    m = m.min(self.barrier_value(s, o, x));
                }
            }
        }
        m
    }
}
