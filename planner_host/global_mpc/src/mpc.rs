//! The global MPC: SQP with real-time iteration over the payload's error-state QP.
//!
//! Each [`GlobalMpc::update`] shifts the previous plan to the new time (warm start), pins node 0 to
//! the measured state, rebuilds the reference, linearizes dynamics, cost and constraints around the
//! plan and solves one QP per SQP iteration (`sqp_iterations` of them, 1 = real-time iteration).
//! The QP is warm started consistently with that shift: its unknowns are the step from the
//! (shifted) plan, so the start is the zero step, with the slacks of the new QP's constraints at
//! that point and the previous QP's multipliers resampled for the elapsed time like the plan
//! (`QpWorkspace::shift_duals`); this roughly halves the interior-point iterations per update.
//! After the step, every constraint is evaluated on the **nonlinear** functions at every node and
//! each violation is listed in the report: a linearization that looked feasible does not hide a
//! real collision.
//!
//! Constraints are hard. Obstacle barriers `B = d_j(c_s(x)) − r_s ≥ 0` (signed distance of
//! collision sphere `s` to obstacle `j`) are linearized with the rotation Jacobian of the sphere's
//! centre `c_s = p + R(q)a + w`: `∂c/∂δθ = −R[a]×`. Because a convex obstacle's signed distance is
//! convex, its linearization under-estimates it, so a step that satisfies the linearized barrier of
//! a point that moves by translation also satisfies the true barrier; only the rotation part is
//! approximate. With [`BarrierForm::DiscreteCbf`] the rows become `B_{k+1} ≥ (1 − γ)B_k`, written on
//! stage k through the linearized dynamics `δx_{k+1} = Aδx_k + Bδu_k + b` (so a general stagewise
//! solver can take them). Rows of an obstacle farther than `activation_distance_m` from a point are
//! left unbounded, so the solver drops them.
#![allow(non_snake_case)]
// `!(a <= b)` is deliberate in the settings checks: it also rejects NaN, which `a > b` would pass.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool)]

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::dynamics::{
    self, ErrorState, Input, MatA, MatB, NU, NX, PayloadInertia, difference, retract,
};
use quad_model::spatial::skew;

use crate::obstacles::{Body, CollisionSphere, Obstacle};
use crate::qp::{INF, QpBackend, QpStatus, QpWorkspace, stage_dims};
use crate::reference::{ReferenceSettings, Target, TerrainHeight, build_reference};
use crate::team::{N_ROBOTS, PayloadState, PayloadTrajectory, TeamGeometry};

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

/// Which constraint a [`Violation`] refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintId {
    /// Barrier of collision sphere `sphere` (of `body`) against obstacle `obstacle`.
    Obstacle {
        /// Obstacle index.
        obstacle: usize,
        /// Index into [`GlobalMpc::collision_spheres`].
        sphere: usize,
        /// Owner of the sphere.
        body: Body,
    },
    /// `p^z_r,i − terrain ≥ h_min`.
    RobotHeightMin {
        /// Robot index.
        robot: usize,
    },
    /// `p^z_r,i − terrain ≤ h_max`.
    RobotHeightMax {
        /// Robot index.
        robot: usize,
    },
    /// `u_min ≤ u ≤ u_max`, component `index`.
    Input {
        /// Input component 0..6.
        index: usize,
    },
    /// The planned step `k → k+1` does not follow the dynamics (multiple-shooting defect, m or
    /// rad or m/s or rad/s in the worst component).
    Dynamics,
}

/// One constraint found violated in a plan: at `node`, `value` < 0 is how far (in the
/// constraint's unit: m for barriers and heights, N or N·m for inputs; the defect size for
/// dynamics, reported as a negative number).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// Node index (0 = the measured start).
    pub node: usize,
    /// Which constraint.
    pub constraint: ConstraintId,
    /// Its (negative) value.
    pub value: f64,
}

/// Outcome of an update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpcStatus {
    /// Every QP solved and the plan satisfies every nonlinear constraint at every node.
    Solved,
    /// The QPs solved but the nonlinear check found violations (listed in the report); the plan is
    /// still the best available.
    ConstraintViolation,
    /// The measured start is inside an obstacle's barrier (listed at node 0). With
    /// [`BarrierForm::Hard`] no QP is attempted and the previous plan (shifted) is kept; with
    /// [`BarrierForm::DiscreteCbf`] the plan is computed and climbs out.
    InfeasibleStart,
    /// A QP failed (infeasible linearization, iteration limit, numerics); the plan is the previous
    /// one, shifted, or the last successful SQP iterate of this update.
    QpFailed(QpStatus),
    /// The time, the measured state or the target is not finite; nothing changed.
    InvalidInput,
}

/// What an update did.
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateReport {
    /// Outcome.
    pub status: MpcStatus,
    /// SQP iterations performed (QPs solved).
    pub sqp_iterations: usize,
    /// Interior-point iterations summed over the QPs.
    pub qp_iterations: usize,
    /// QPs that stopped at the solver's iteration cap (their iterate was used as the step).
    pub qp_max_iterations: usize,
    /// Infinity norm of the last SQP step in the error state.
    pub step_norm: f64,
    /// Every violated constraint of the resulting plan (and of the start), none hidden.
    pub violations: Vec<Violation>,
}

/// Errors of construction.
#[derive(Clone, Debug, PartialEq)]
pub enum GlobalMpcError {
    /// A setting is out of range; the string names it.
    InvalidSetting(&'static str),
    /// Obstacle `index` has non-finite or negative parameters.
    InvalidObstacle(usize),
    /// Mass not positive or inertia not symmetric positive definite.
    InvalidInertia,
}

impl core::fmt::Display for GlobalMpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            GlobalMpcError::InvalidSetting(s) => write!(f, "invalid global MPC setting: {s}"),
            GlobalMpcError::InvalidObstacle(i) => write!(f, "obstacle {i} is invalid"),
            GlobalMpcError::InvalidInertia => {
                write!(f, "payload mass/inertia is not positive definite")
            }
        }
    }
}

impl std::error::Error for GlobalMpcError {}

/// A sphere on a robot, in the robot's frame taken as the payload frame (the robots walk with the
/// payload's heading; the rod's small roll/pitch tilts these offsets, conservatively).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotSphere {
    /// Offset from the robot's base, m.
    pub offset_m: Vector3<f64>,
    /// Clearance radius, m.
    pub radius_m: f64,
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
    /// Clearance radius of the payload around `p_b`, m (`R_j,b` minus the obstacle's own size).
    pub payload_radius_m: f64,
    /// Collision spheres of each robot (same for both), around its base.
    pub robot_spheres: Vec<RobotSphere>,
    /// How barriers enter the QP.
    pub barrier: BarrierForm,
    /// Back-off added to every linearized barrier row, m: absorbs the linearization error of
    /// the rotation part so the nonlinear barrier stays ≥ 0 after a real-time iteration.
    pub barrier_margin_m: f64,
    /// Speed at which the plan is assumed able to move to the side of a box face it chose (see
    /// [`Obstacle::face_depths`]): nearer nodes keep the face they face now, m/s.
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
            payload_radius_m: 0.10,
            robot_spheres: vec![RobotSphere {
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
        }
    }
}

impl GlobalMpcSettings {
    fn validate(&self) -> Result<(), GlobalMpcError> {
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
        if !(self.payload_radius_m >= 0.0)
            || self
                .robot_spheres
                .iter()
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

/// Index of the two robot-height rows after the barrier rows.
const N_HEIGHT_ROWS: usize = N_ROBOTS;

/// The global team MPC.
pub struct GlobalMpc {
    settings: GlobalMpcSettings,
    inertia: PayloadInertia,
    inertia_inv: Matrix3<f64>,
    geometry: TeamGeometry,
    obstacles: Vec<Obstacle>,
    spheres: Vec<CollisionSphere>,
    target: Option<Target>,
    /// Linearization trajectory `x̄_k`, `ū_k`.
    x_bar: Vec<PayloadState>,
    u_bar: Vec<Input>,
    x_ref: Vec<PayloadState>,
    plan: PayloadTrajectory,
    has_plan: bool,
    ws: QpWorkspace,
    /// Time of node 0 of the QP whose multipliers `ws` keeps for the warm start, s.
    qp_t0_s: f64,
    a_k: Vec<MatA>,
    b_k: Vec<MatB>,
    defect: Vec<ErrorState>,
    /// Barrier values and gradients (w.r.t. δx) at each node, `[node][obstacle·spheres + sphere]`.
    h_val: Vec<Vec<f64>>,
    h_grad: Vec<Vec<SMatrix<f64, 1, NX>>>,
    /// Box face chosen per `obstacle·spheres + sphere` (see `linearize`).
    face_choice: Vec<Option<usize>>,
}

impl GlobalMpc {
    /// Builds the MPC. The number of obstacles fixes the QP's size; [`Self::set_obstacles`] with a
    /// different count re-sizes (allocates).
    pub fn new(
        settings: GlobalMpcSettings,
        inertia: PayloadInertia,
        geometry: TeamGeometry,
        obstacles: &[Obstacle],
    ) -> Result<Self, GlobalMpcError> {
        settings.validate()?;
        if !(inertia.mass_kg > 0.0 && inertia.mass_kg.is_finite())
            || (inertia.inertia - inertia.inertia.transpose()).norm()
                > 1e-9 * inertia.inertia.norm().max(1.0)
            || !(inertia.inertia.symmetric_eigenvalues().min() > 0.0)
        {
            return Err(GlobalMpcError::InvalidInertia);
        }
        let inertia_inv = inertia
            .inertia
            .try_inverse()
            .ok_or(GlobalMpcError::InvalidInertia)?;
        if !(geometry.rod_length_m >= 0.0 && geometry.rod_length_m.is_finite())
            || !geometry
                .base_offset
                .iter()
                .all(|c| c.iter().all(|v| v.is_finite()))
        {
            return Err(GlobalMpcError::InvalidSetting("geometry"));
        }
        let mut spheres = vec![CollisionSphere {
            body: Body::Payload,
            offset_payload: Vector3::zeros(),
            offset_world: Vector3::zeros(),
            radius_m: settings.payload_radius_m,
        }];
        for robot in 0..N_ROBOTS {
            for s in &settings.robot_spheres {
                spheres.push(CollisionSphere {
                    body: Body::Robot(robot),
                    offset_payload: geometry.rod_end_in_payload(robot) + s.offset_m,
                    offset_world: geometry.base_offset[robot],
                    radius_m: s.radius_m,
                });
            }
        }
        let n = settings.horizon_nodes;
        let rest = PayloadState::at_rest(Vector3::zeros(), nalgebra::UnitQuaternion::identity());
        let mut mpc = Self {
            inertia,
            inertia_inv,
            geometry,
            obstacles: Vec::new(),
            spheres,
            target: None,
            x_bar: vec![rest; n + 1],
            u_bar: vec![Input::zeros(); n],
            x_ref: vec![rest; n + 1],
            plan: PayloadTrajectory::constant(0.0, settings.dt_s, n, rest),
            has_plan: false,
            ws: QpWorkspace::new(&stage_dims(n, NX, NU, N_HEIGHT_ROWS), settings.backend)
                .map_err(|_| GlobalMpcError::InvalidSetting("backend (QP solver settings)"))?,
            qp_t0_s: 0.0,
            a_k: vec![MatA::zeros(); n],
            b_k: vec![MatB::zeros(); n],
            defect: vec![ErrorState::zeros(); n],
            h_val: Vec::new(),
            h_grad: Vec::new(),
            face_choice: Vec::new(),
            settings,
        };
        mpc.set_obstacles(obstacles)?;
        Ok(mpc)
    }

    /// Replaces the obstacles (re-sizes the QP when their number changes).
    pub fn set_obstacles(&mut self, obstacles: &[Obstacle]) -> Result<(), GlobalMpcError> {
        if let Some(i) = obstacles.iter().position(|o| !o.is_valid()) {
            return Err(GlobalMpcError::InvalidObstacle(i));
        }
        if obstacles.len() != self.obstacles.len() || self.h_val.is_empty() {
            let n = self.settings.horizon_nodes;
            let rows = obstacles.len() * self.spheres.len();
            self.ws = QpWorkspace::new(
                &stage_dims(n, NX, NU, rows + N_HEIGHT_ROWS),
                self.settings.backend,
            )
            .map_err(|_| GlobalMpcError::InvalidSetting("backend (QP solver settings)"))?;
            self.h_val = vec![vec![0.0; rows]; n + 1];
            self.h_grad = vec![vec![SMatrix::zeros(); rows]; n + 1];
        }
        // Barrier rows now mean other obstacles: their multipliers would mislead the solver.
        self.ws.forget_duals();
        self.obstacles.clear();
        self.obstacles.extend_from_slice(obstacles);
        Ok(())
    }

    /// Sets the user's target (the reference heads there).
    pub fn set_target(&mut self, target: Target) {
        self.target = Some(target);
    }

    /// The settings.
    pub fn settings(&self) -> &GlobalMpcSettings {
        &self.settings
    }

    /// The QP of the last SQP iteration (error-state form, `ocp_qp` layout), e.g. to check it
    /// against another solver.
    pub fn last_qp(&self) -> &ocp_qp::OcpQp {
        &self.ws.qp
    }

    /// The team geometry.
    pub fn geometry(&self) -> &TeamGeometry {
        &self.geometry
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The collision spheres (index 0: payload; then robot 0's, then robot 1's).
    pub fn collision_spheres(&self) -> &[CollisionSphere] {
        &self.spheres
    }

    /// The current plan `x_b^des[t, t+T]` with its inputs.
    pub fn trajectory(&self) -> &PayloadTrajectory {
        &self.plan
    }

    /// The reference used by the last update, node by node.
    pub fn reference(&self) -> &[PayloadState] {
        &self.x_ref
    }

    /// Robot `robot`'s target base positions at the plan's nodes.
    pub fn robot_trajectory(&self, robot: usize) -> Vec<Vector3<f64>> {
        self.plan.robot_positions(&self.geometry, robot)
    }

    /// Forgets the plan; the next update starts from rest at the measured state.
    pub fn reset(&mut self) {
        self.has_plan = false;
        self.ws.forget_duals();
    }

    /// Centre of collision sphere `s` for the payload state `x`.
    pub fn sphere_center(&self, s: usize, x: &PayloadState) -> Vector3<f64> {
        let sp = &self.spheres[s];
        x.p + x.q * sp.offset_payload + sp.offset_world
    }

    /// One MPC update at time `t_s` from the measured payload state `x0`, over the terrain
    /// `terrain`.
    pub fn update(
        &mut self,
        t_s: f64,
        x0: &PayloadState,
        terrain: &dyn TerrainHeight,
    ) -> UpdateReport {
        let mut report = UpdateReport {
            status: MpcStatus::Solved,
            sqp_iterations: 0,
            qp_iterations: 0,
            qp_max_iterations: 0,
            step_norm: 0.0,
            violations: Vec::new(),
        };
        // A non-finite target would turn the whole reference (which `reference()` exposes) into
        // NaN and only surface later as a numerical QP failure.
        let target_finite = self
            .target
            .is_none_or(|t| t.position_xy.iter().all(|v| v.is_finite()) && t.yaw_rad.is_finite());
        if !t_s.is_finite() || !x0.is_finite() || !target_finite {
            report.status = MpcStatus::InvalidInput;
            return report;
        }
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        self.warm_start(t_s, x0);
        let target = self.target.unwrap_or(crate::reference::Target {
            position_xy: x0.p.xy(),
            yaw_rad: crate::reference::yaw_of(&x0.q),
        });
        build_reference(
            x0,
            &target,
            terrain,
            &self.geometry,
            &self.settings.reference,
            dt,
            &mut self.x_ref,
        );

        // The start itself: a measured state inside a barrier cannot be planned away by hard rows.
        let start_violations = self.barrier_violations_at(0, x0);
        let start_infeasible = !start_violations.is_empty();
        if start_infeasible {
            report.violations.extend(start_violations);
            if self.settings.barrier == BarrierForm::Hard {
                report.status = MpcStatus::InfeasibleStart;
                self.publish(t_s);
                return report;
            }
        }

        // The QP's multipliers follow the plan in time (resampled for the elapsed time, like the
        // plan itself), so they match the nodes of the new linearization.
        self.ws.shift_duals((t_s - self.qp_t0_s) / dt);
        self.qp_t0_s = t_s;
        for _ in 0..self.settings.sqp_iterations {
            self.linearize(terrain);
            self.fill_qp(terrain);
            // Every QP is linearized at the current plan, so its warm start is the zero step
            // with the new QP's margins as slacks and the last QP's multipliers.
            self.ws.prepare_warm_start();
            let (status, iterations) = self.ws.solve();
            report.sqp_iterations += 1;
            report.qp_iterations += iterations;
            match status {
                QpStatus::Solved => {}
                // Real-time iteration: a capped interior-point iterate is still a step; counted.
                QpStatus::MaxIterations => report.qp_max_iterations += 1,
                _ => {
                    report.status = MpcStatus::QpFailed(status);
                    break;
                }
            }
            // Check the whole step before applying any of it: a non-finite number must never
            // reach the plan (amax would silently skip a NaN).
            let finite = self
                .ws
                .solution
                .x
                .iter()
                .chain(self.ws.solution.u.iter())
                .all(|v| v.iter().all(|e| e.is_finite()));
            if !finite {
                report.status = MpcStatus::QpFailed(QpStatus::NumericalError);
                // Nor may its multipliers seed the next QP.
                self.ws.forget_duals();
                break;
            }
            let mut step = 0.0f64;
            let mut dx = ErrorState::zeros();
            for k in 0..=n {
                dx.copy_from(&self.ws.solution.x[k]);
                step = step.max(dx.amax());
                self.x_bar[k] = retract(&self.x_bar[k], &dx);
            }
            for k in 0..n {
                let du = &self.ws.solution.u[k];
                step = step.max(du.amax());
                for i in 0..NU {
                    self.u_bar[k][i] += du[i];
                }
            }
            report.step_norm = step;
            if step < self.settings.step_tolerance {
                break;
            }
        }
        // Node 0 is the measurement (the QP keeps δx_0 = 0, this removes round-off).
        self.x_bar[0] = *x0;
        self.publish(t_s);
        if let MpcStatus::QpFailed(_) = report.status {
            return report;
        }
        let found = self.check_plan(terrain);
        if start_infeasible {
            report.status = MpcStatus::InfeasibleStart;
        } else if !found.is_empty() {
            report.status = MpcStatus::ConstraintViolation;
        }
        report.violations.extend(found);
        report
    }

    /// Shifts the previous plan to `t_s` by resampling it (any elapsed time, not just whole nodes),
    /// or starts from rest at `x0` when there is none.
    fn warm_start(&mut self, t_s: f64, x0: &PayloadState) {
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

    fn publish(&mut self, t_s: f64) {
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

    /// Barrier values and their error-state gradients at every node; dynamics Jacobians and
    /// defects on every interval.
    fn linearize(&mut self, terrain: &dyn TerrainHeight) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        for k in 0..n {
            dynamics::step_jacobians(
                &self.inertia,
                &self.inertia_inv,
                &self.x_bar[k],
                dt,
                &mut self.a_k[k],
                &mut self.b_k[k],
            );
            let next = dynamics::step(
                &self.inertia,
                &self.inertia_inv,
                &self.x_bar[k],
                &self.u_bar[k],
                dt,
            );
            self.defect[k] = difference(&next, &self.x_bar[k + 1]);
        }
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
                    let c_ref = self.sphere_center(s, &self.x_ref[k]);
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
                    let c0 = self.sphere_center(s, &self.x_bar[0]);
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
        for k in 0..=n {
            let x = self.x_bar[k];
            let rot = x.q.to_rotation_matrix().into_inner();
            for s in 0..ns {
                let c = self.sphere_center(s, &x);
                // ∂c/∂δθ = −R[a]× (right perturbation q = q̄ Exp(δθ)).
                let dc_dtheta = -rot * skew(&self.spheres[s].offset_payload);
                let c_ref = self.sphere_center(s, &self.x_ref[k]);
                let r = self.spheres[s].radius_m;
                for (j, o) in self.obstacles.iter().enumerate() {
                    // The chosen face only where the plan can reach its side by then: a node
                    // whose point is still on the wrong side by more than `face_switch_speed ·
                    // t_k` keeps the signed distance at its own point (the face it faces now).
                    let reach = self.settings.face_switch_speed_mps * k as f64 * dt;
                    let face = self.face_choice[j * ns + s].filter(|&f| {
                        o.face_depths(&c_ref, r).is_some()
                            && o.face_depths(&c, r).is_none()
                            && -o.face_barrier(f, &c, r).0 <= reach
                    });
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

    fn fill_qp(&mut self, terrain: &dyn TerrainHeight) {
        let n = self.settings.horizon_nodes;
        let ns = self.spheres.len();
        let rows = self.obstacles.len() * ns;
        let act = self.settings.activation_distance_m;
        let margin = self.settings.barrier_margin_m;
        let s = &self.settings;
        self.ws.qp.x0.fill(0.0);
        for k in 0..=n {
            let terminal = k == n;
            let st = &mut self.ws.qp.stages[k];
            let w = if terminal { &s.qf_weight } else { &s.q_weight };
            let err = difference(&self.x_bar[k], &self.x_ref[k]);
            st.Q.copy_from(w);
            st.q.copy_from(&(w * err));
            if !terminal {
                st.A.copy_from(&self.a_k[k]);
                st.B.copy_from(&self.b_k[k]);
                st.b.copy_from(&self.defect[k]);
                st.R.copy_from(&s.r_weight);
                st.r.copy_from(&(s.r_weight * self.u_bar[k]));
                for i in 0..NU {
                    st.lbu[i] = s.u_min[i] - self.u_bar[k][i];
                    st.ubu[i] = s.u_max[i] - self.u_bar[k][i];
                }
            }
            st.C.fill(0.0);
            st.D.fill(0.0);
            st.lg.fill(f64::NEG_INFINITY);
            st.ug.fill(f64::INFINITY);
            // Barrier rows.
            match s.barrier {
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
            // Robot heights above the terrain under each robot (terrain slope neglected in the
            // Jacobian: stepping-stone maps are piecewise flat).
            if k >= 1 {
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
            // The solver reads ±INF as absent; keep NaN out of it whatever the inputs were.
            for v in st.lg.iter_mut().chain(st.ug.iter_mut()) {
                if v.is_nan() {
                    *v = 0.0;
                }
                *v = v.clamp(-INF, INF);
            }
        }
    }

    fn barrier_violations_at(&self, node: usize, x: &PayloadState) -> Vec<Violation> {
        let mut out = Vec::new();
        let tol = self.settings.violation_tolerance;
        for s in 0..self.spheres.len() {
            let c = self.sphere_center(s, x);
            for (j, o) in self.obstacles.iter().enumerate() {
                let h = o.signed_distance(&c).0 - self.spheres[s].radius_m;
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

    /// Every nonlinear constraint of the plan at every node (k ≥ 1 for states; the start was
    /// checked before planning).
    fn check_plan(&self, terrain: &dyn TerrainHeight) -> Vec<Violation> {
        let mut out = Vec::new();
        let n = self.settings.horizon_nodes;
        let s = &self.settings;
        let tol = s.violation_tolerance;
        for k in 1..=n {
            let x = &self.x_bar[k];
            out.extend(self.barrier_violations_at(k, x));
            for robot in 0..N_ROBOTS {
                let pr = self.geometry.robot_position(&x.p, &x.q, robot);
                let height = pr.z - terrain.height_at(pr.x, pr.y);
                if height - s.robot_height_min_m < -tol {
                    out.push(Violation {
                        node: k,
                        constraint: ConstraintId::RobotHeightMin { robot },
                        value: height - s.robot_height_min_m,
                    });
                }
                if s.robot_height_max_m - height < -tol {
                    out.push(Violation {
                        node: k,
                        constraint: ConstraintId::RobotHeightMax { robot },
                        value: s.robot_height_max_m - height,
                    });
                }
            }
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

    /// The smallest obstacle-barrier value over the plan's nodes 1..=N and all spheres, m
    /// (`+∞` without obstacles).
    pub fn min_barrier(&self) -> f64 {
        let mut m = f64::INFINITY;
        for x in &self.x_bar[1..] {
            for s in 0..self.spheres.len() {
                let c = self.sphere_center(s, x);
                for o in &self.obstacles {
                    m = m.min(o.signed_distance(&c).0 - self.spheres[s].radius_m);
                }
            }
        }
        m
    }
}
