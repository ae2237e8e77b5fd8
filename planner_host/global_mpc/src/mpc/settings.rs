//! The tunables of the global MPC, validated once at construction.
// `!(a <= b)` is deliberate in the settings checks: it also rejects NaN, which `a > b` would pass.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool)]

use nalgebra::{SMatrix, Vector3};

use super::GlobalMpcError;
use crate::dynamics::{NU, NX};
use crate::qp::QpBackend;
use crate::reference::ReferenceSettings;

/// How obstacle barriers enter the QP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BarrierForm {
    /// `B(x_k) ≥ 0` at every node k ≥ 1.
    Hard,
    /// Discrete-time control barrier `B(x_{k+1}) ≥ (1 − γ)B(x_k)`, `0 < γ ≤ 1` (γ = 1 is `Hard`).
    /// Slows the approach to obstacles, and lets a plan that starts inside one climb out.
    DiscreteCbf {
        /// Decay rate γ per node.
        gamma: f64,
    },
}

/// A collision sphere on a body: on a robot, offset from its base in the robot's frame taken as
/// the payload frame (the robots walk with the payload's heading; the rod's small roll/pitch
/// tilts these offsets, conservatively); on the payload, offset from the payload frame's origin
/// (the rod's midpoint) in that frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodySphere {
    /// Offset from the body's origin (a robot's base, the payload frame's origin), m.
    pub offset_m: Vector3<f64>,
    /// Clearance radius, m.
    pub radius_m: f64,
}

impl BodySphere {
    /// Spheres whose union contains a robot's body box, `length_m` along the robot's x (forward,
    /// the payload's x), `width_m` along y, `height_m` along z, centred on the base, each sphere
    /// grown by `margin_m`.
    ///
    /// The box is cut into `count` equal slices along its length; each slice lies in the ball of
    /// its half-diagonal `½√((L/n)² + W² + H²)` around its centre, so the union of the `n` balls
    /// (plus the margin) contains the box. More slices hug a long body closer (the radius tends
    /// to `½√(W² + H²)`) and cost one barrier row per obstacle and node each. `count` 0 is
    /// taken as 1.
    pub fn covering_box_with(
        length_m: f64,
        width_m: f64,
        height_m: f64,
        margin_m: f64,
        count: usize,
    ) -> Vec<BodySphere> {
        Self::covering_box_grid([length_m, width_m, height_m], margin_m, [count, 1, 1])
    }

    /// Spheres whose union contains the box `size_m` (`[length, width, height]`, centred on the
    /// base), the box cut into `counts[a]` equal slices along each axis `a` (0 taken as 1): each
    /// cell lies in the ball of its half-diagonal around its centre, grown by `margin_m`. A grid
    /// hugs a flat body far closer than slices along its length alone: an A1's trunk and stance
    /// (0.40 × 0.30 × 0.11 m) in 4 × 3 × 1 cells reaches 0.09 m above its base, in 2 slices 0.19 m,
    /// which is what decides how low a team must crouch under a hanging obstacle.
    pub fn covering_box_grid(
        size_m: [f64; 3],
        margin_m: f64,
        counts: [usize; 3],
    ) -> Vec<BodySphere> {
        let n = counts.map(|c| c.max(1));
        let cell: [f64; 3] = core::array::from_fn(|a| size_m[a] / n[a] as f64);
        let radius_m =
            0.5 * (cell[0] * cell[0] + cell[1] * cell[1] + cell[2] * cell[2]).sqrt() + margin_m;
        let centre = |a: usize, i: usize| -0.5 * size_m[a] + (i as f64 + 0.5) * cell[a];
        let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    out.push(BodySphere {
                        offset_m: Vector3::new(centre(0, i), centre(1, j), centre(2, k)),
                        radius_m,
                    });
                }
            }
        }
        out
    }

    /// [`Self::covering_box_with`] with as many slices as the body is longer than it is wide or
    /// high (`⌈L / max(W, H)⌉`, 1 to 3): an Aliengo trunk (0.60 × 0.30 m) or an A1/Go1 trunk
    /// (0.38 × 0.22–0.28 m) gets 2 spheres.
    pub fn covering_box(
        length_m: f64,
        width_m: f64,
        height_m: f64,
        margin_m: f64,
    ) -> Vec<BodySphere> {
        let across = width_m.max(height_m);
        let count = if across > 0.0 {
            (length_m / across).ceil().clamp(1.0, 3.0) as usize
        } else {
            3
        };
        Self::covering_box_with(length_m, width_m, height_m, margin_m, count)
    }
}

/// Settings of the global MPC.
#[derive(Clone, Debug, PartialEq)]
pub struct GlobalMpcSettings {
    /// Number of intervals `N` (horizon `T = N·dt`).
    pub horizon_nodes: usize,
    /// Node spacing, s.
    pub dt_s: f64,
    /// Stage weight on the error `x ⊖ x_ref` = `[δp, δθ, δv, δω]`.
    pub q_weight: SMatrix<f64, NX, NX>,
    /// Input weight on `[F, τ]`.
    pub r_weight: SMatrix<f64, NU, NU>,
    /// Terminal weight `Q_f`.
    pub qf_weight: SMatrix<f64, NX, NX>,
    /// Lower input bound `[F (N, net, gravity included), τ (N·m)]`.
    pub u_min: [f64; NU],
    /// Upper input bound.
    pub u_max: [f64; NU],
    /// Lowest robot base height above the terrain under it, m.
    pub robot_height_min_m: f64,
    /// Highest robot base height above the terrain under it, m.
    pub robot_height_max_m: f64,
    /// Collision spheres of the payload (`R_j,b` minus the obstacle's own size), offsets in the
    /// payload frame. Default: one sphere of 0.10 m around `p_b`; a payload hanging below the
    /// rod is covered with [`BodySphere::covering_box_grid`] moved down by its drop.
    pub payload_spheres: Vec<BodySphere>,
    /// Collision spheres of each robot (same for both), around its base. Default: one sphere of
    /// 0.10 m at the base; [`BodySphere::covering_box`] builds them from the robot's body box.
    pub robot_spheres: Vec<BodySphere>,
    /// How barriers enter the QP.
    pub barrier: BarrierForm,
    /// Back-off added to every linearized barrier row, m: absorbs the linearization error of
    /// the rotation part so the nonlinear barrier stays ≥ 0 after a real-time iteration.
    pub barrier_margin_m: f64,
    /// Speed at which the plan is assumed able to move to the side of a box face it chose (see
    /// [`Obstacle::face_depths`](crate::Obstacle::face_depths)): nearer nodes keep the face they
    /// face now, m/s.
    pub face_switch_speed_mps: f64,
    /// Barrier rows of points farther than this from an obstacle are dropped, m.
    pub activation_distance_m: f64,
    /// SQP iterations per update (1 = real-time iteration).
    pub sqp_iterations: usize,
    /// Stop iterating within an update once the step's infinity norm is below this.
    pub step_tolerance: f64,
    /// Reference shape.
    pub reference: ReferenceSettings,
    /// Constraint values below `−violation_tolerance` are reported.
    pub violation_tolerance: f64,
    /// QP solver.
    pub backend: QpBackend,
    /// An update whose plan has a multiple-shooting defect above this (worst error-state
    /// component: m, rad, m/s or rad/s) is rejected. Default 0.25: a real-time iteration leaves
    /// defects of about 1e-2 at most in the scenarios; a failed QP's iterate leaves 1e3 and more.
    pub reject_defect_max: f64,
    /// An update whose plan has an input outside `[u_min, u_max]` by more than this fraction of
    /// `u_max − u_min` is rejected. Default 0.1 (the QP keeps inputs inside their bounds, so any
    /// excess means a broken step).
    pub reject_input_excess: f64,
    /// Time over which a kept plan is braked to rest at its end, s (default 1.0): see
    /// [`GlobalMpc::trajectory`](super::GlobalMpc::trajectory). Longer brakes more gently and
    /// stops earlier along the plan.
    pub fallback_brake_time_s: f64,
    /// Model the rod from rod end 0 to rod end 1 as a collision capsule
    /// ([`Body::Rod`](crate::Body::Rod)), default true. Off: only the payload's and the robots'
    /// spheres keep clear, and an obstacle between them at rod height goes through the rod.
    pub rod_collision: bool,
    /// Radius of the rod's capsule, m (default 0.02: a 4 cm tube; add any clearance wanted).
    pub rod_radius_m: f64,
    /// The route the reference follows around obstacles.
    pub route: crate::route::RouteSettings,
    /// How far from the measured payload the reference may start, m: it starts where the
    /// previous one was due now, within this of the team (default 0.1; 0 restarts it at the
    /// measured position every update). See `GlobalMpc::update`'s reference anchoring.
    pub reference_lead_m: f64,
}

impl Default for GlobalMpcSettings {
    fn default() -> Self {
        let q =
            SMatrix::<f64, NX, NX>::from_diagonal(&SMatrix::<f64, NX, 1>::from_column_slice(&[
                50.0, 50.0, 200.0, // position
                20.0, 20.0, 20.0, // orientation
                5.0, 5.0, 5.0, // velocity
                1.0, 1.0, 1.0, // angular velocity
            ]));
        Self {
            horizon_nodes: 50,
            dt_s: 0.1,
            q_weight: q,
            r_weight: SMatrix::<f64, NU, NU>::from_diagonal(
                &SMatrix::<f64, NU, 1>::from_column_slice(&[0.01, 0.01, 0.01, 0.1, 0.1, 0.1]),
            ),
            qf_weight: 5.0 * q,
            u_min: [-30.0, -30.0, -40.0, -5.0, -5.0, -5.0],
            u_max: [30.0, 30.0, 40.0, 5.0, 5.0, 5.0],
            robot_height_min_m: 0.15,
            robot_height_max_m: 0.60,
            payload_spheres: vec![BodySphere {
                offset_m: Vector3::zeros(),
                radius_m: 0.10,
            }],
            robot_spheres: vec![BodySphere {
                offset_m: Vector3::zeros(),
                radius_m: 0.10,
            }],
            barrier: BarrierForm::Hard,
            barrier_margin_m: 0.005,
            face_switch_speed_mps: 0.3,
            activation_distance_m: 1.0,
            sqp_iterations: 1,
            step_tolerance: 1e-4,
            reference: ReferenceSettings::default(),
            violation_tolerance: 1e-3,
            backend: QpBackend::default(),
            reject_defect_max: 0.25,
            reject_input_excess: 0.1,
            fallback_brake_time_s: 1.0,
            rod_collision: true,
            rod_radius_m: 0.02,
            route: crate::route::RouteSettings::default(),
            reference_lead_m: 0.1,
        }
    }
}

impl GlobalMpcSettings {
    pub(super) fn validate(&self) -> Result<(), GlobalMpcError> {
        use GlobalMpcError::InvalidSetting as E;
        let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
        if self.horizon_nodes < 2 {
            return Err(E("horizon_nodes"));
        }
        if !(self.dt_s > 0.0 && self.dt_s.is_finite()) {
            return Err(E("dt_s"));
        }
        if !finite(self.q_weight.as_slice())
            || !finite(self.qf_weight.as_slice())
            || !finite(self.r_weight.as_slice())
        {
            return Err(E("weights"));
        }
        if self.r_weight.symmetric_eigenvalues().min() <= 0.0 {
            return Err(E("r_weight (must be positive definite)"));
        }
        if self.q_weight.symmetric_eigenvalues().min() < 0.0
            || self.qf_weight.symmetric_eigenvalues().min() < 0.0
        {
            return Err(E("q_weight / qf_weight (must be positive semidefinite)"));
        }
        if (0..NU).any(|i| {
            !(self.u_min[i] <= self.u_max[i])
                || !self.u_min[i].is_finite()
                || !self.u_max[i].is_finite()
        }) {
            return Err(E("u_min / u_max"));
        }
        if !(self.robot_height_min_m < self.robot_height_max_m) {
            return Err(E("robot_height_min_m / robot_height_max_m"));
        }
        if self
            .robot_spheres
            .iter()
            .chain(&self.payload_spheres)
            .any(|s| !(s.radius_m >= 0.0) || !finite(s.offset_m.as_slice()))
        {
            return Err(E("collision radii"));
        }
        if let BarrierForm::DiscreteCbf { gamma } = self.barrier
            && !(gamma > 0.0 && gamma <= 1.0)
        {
            return Err(E("barrier gamma (0 < γ ≤ 1)"));
        }
        if !(self.barrier_margin_m >= 0.0) || !(self.face_switch_speed_mps > 0.0) {
            return Err(E("barrier_margin_m"));
        }
        if !(self.activation_distance_m > 0.0)
            || self.sqp_iterations == 0
            || !(self.violation_tolerance >= 0.0)
        {
            return Err(E(
                "activation_distance_m / sqp_iterations / violation_tolerance",
            ));
        }
        if !(self.reject_defect_max > 0.0)
            || !(self.reject_input_excess >= 0.0)
            || !(self.fallback_brake_time_s > 0.0 && self.fallback_brake_time_s.is_finite())
        {
            return Err(E(
                "reject_defect_max / reject_input_excess / fallback_brake_time_s",
            ));
        }
        if !(self.rod_radius_m >= 0.0 && self.rod_radius_m.is_finite()) {
            return Err(E("rod_radius_m"));
        }
        if !(self.reference_lead_m >= 0.0 && self.reference_lead_m.is_finite()) {
            return Err(E("reference_lead_m"));
        }
        if !self.route.is_valid() {
            return Err(E("route"));
        }
        let r = &self.reference;
        if !(r.max_speed_mps >= 0.0
            && r.max_yaw_rate_radps >= 0.0
            && r.nominal_height_m.is_finite())
        {
            return Err(E("reference"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every point of the `l × w × h` box around the origin (a 9 × 9 × 9 grid with its faces,
    /// edges and corners) lies in some sphere.
    fn assert_covers(spheres: &[BodySphere], l: f64, w: f64, h: f64) {
        for i in 0..=8 {
            for j in 0..=8 {
                for k in 0..=8 {
                    let p = Vector3::new(
                        l * (i as f64 / 8.0 - 0.5),
                        w * (j as f64 / 8.0 - 0.5),
                        h * (k as f64 / 8.0 - 0.5),
                    );
                    assert!(
                        spheres
                            .iter()
                            .any(|s| (p - s.offset_m).norm() <= s.radius_m + 1e-12),
                        "{l}×{w}×{h} in {} spheres: {p} is outside",
                        spheres.len()
                    );
                }
            }
        }
    }

    /// Every point of the box (a 9 × 9 × 9 grid with its faces, edges and corners) lies in some
    /// sphere; without the margin the spheres are as small as the construction allows (a slice's
    /// corner lies on its sphere).
    #[test]
    fn covering_spheres_contain_the_body_box() {
        for (l, w, h, count) in [
            (0.60, 0.30, 0.15, 2),
            (0.60, 0.30, 0.15, 3),
            (0.38, 0.25, 0.12, 2),
            (0.38, 0.22, 0.12, 1),
        ] {
            let spheres = BodySphere::covering_box_with(l, w, h, 0.0, count);
            assert_eq!(spheres.len(), count);
            assert_covers(&spheres, l, w, h);
            let corner = Vector3::new(-0.5 * l, 0.5 * w, 0.5 * h);
            assert!(((corner - spheres[0].offset_m).norm() - spheres[0].radius_m).abs() < 1e-12);
        }
        // The default slice count of an Aliengo and a Go1 trunk, and the margin.
        assert_eq!(BodySphere::covering_box(0.60, 0.30, 0.15, 0.0).len(), 2);
        let go1 = BodySphere::covering_box(0.38, 0.28, 0.12, 0.02);
        assert_eq!(go1.len(), 2);
        let bare = BodySphere::covering_box_with(0.38, 0.28, 0.12, 0.0, 2);
        assert!((go1[0].radius_m - bare[0].radius_m - 0.02).abs() < 1e-12);
        // The Go1's half-width (0.14 m) is inside the spheres, unlike the default 0.10 m sphere.
        assert!(go1[0].radius_m > 0.14);
    }

    /// A grid of cells covers the box as the slices do, and reaches far less above it.
    #[test]
    fn a_grid_of_spheres_contains_the_body_box_and_hugs_its_top() {
        let (l, w, h) = (0.40, 0.30, 0.114);
        let grid = BodySphere::covering_box_grid([l, w, h], 0.0, [4, 3, 1]);
        assert_eq!(grid.len(), 12);
        assert_covers(&grid, l, w, h);
        let top = |s: &[BodySphere]| {
            s.iter()
                .map(|s| s.offset_m.z + s.radius_m)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let slices = BodySphere::covering_box_with(l, w, h, 0.0, 2);
        assert!(top(&grid) < 0.095, "{}", top(&grid));
        assert!(top(&slices) > 0.185, "{}", top(&slices));
        // Slices along the length are the grid with one cell across.
        assert_eq!(
            BodySphere::covering_box_with(l, w, h, 0.01, 3),
            BodySphere::covering_box_grid([l, w, h], 0.01, [3, 1, 1])
        );
    }
}
