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
//! approximate. The rod is a capsule: its barrier is the segment's distance, linearized at the
//! segment's point closest to the obstacle (the envelope theorem gives the gradient), which is
//! convex in translation too. With [`BarrierForm::DiscreteCbf`] the rows become `B_{k+1} ≥ (1 − γ)B_k`, written on
//! stage k through the linearized dynamics `δx_{k+1} = Aδx_k + Bδu_k + b` (so a general stagewise
//! solver can take them). Rows of an obstacle farther than `activation_distance_m` from a point are
//! left unbounded, so the solver drops them.
//!
//! Layout, one purpose per file: the settings and their validation (`settings.rs`), the report
//! types (`report.rs`), construction and accessors (here), the SQP with real-time iteration
//! and the QP's cost and dynamics rows (`sqp.rs`), the obstacle barriers' face choice,
//! linearization and rows (`barriers.rs`), the robot-height rows (`heights.rs`), the plan kept
//! between updates and the fallback after a rejected update (`plan.rs`), the nonlinear check of
//! a plan (`check.rs`) and the route's re-planning and stall watch (`routing.rs`).
//!
//! An update's plan is published only if it passes the acceptance check (no QP failure, finite,
//! defects and input excess within `reject_defect_max` / `reject_input_excess`); otherwise the
//! last accepted plan stays, braked to rest at its end ([`GlobalMpc::trajectory`]).
#![allow(non_snake_case)]
// `!(a <= b)` is deliberate in the checks: it also rejects NaN, which `a > b` would pass.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool)]

mod barriers;
mod check;
mod heights;
mod plan;
mod report;
mod routing;
mod settings;
mod sqp;

pub use report::{ConstraintId, GlobalMpcError, MpcStatus, PlanRejection, UpdateReport, Violation};
pub use settings::{BarrierForm, BodySphere, GlobalMpcSettings};

use heights::N_HEIGHT_ROWS;

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::dynamics::{ErrorState, Input, MatA, MatB, NU, NX, PayloadInertia};
use crate::obstacles::{Body, CollisionSphere, Obstacle};
use crate::qp::{QpWorkspace, stage_dims};
use crate::reference::Target;
use crate::team::{N_ROBOTS, PayloadState, PayloadTrajectory, TeamGeometry};

/// Largest |t| a planner's update accepts, s (about 31 years of run time), for the global MPC's
/// `t_s` and the local MPC's `t_now_s` alike (`local_mpc` re-exports this one definition). Node
/// times are `t + τ_k` in f64; at 1e9 s their spacing still resolves 1e-7 s, while a clock in
/// nanoseconds passed as seconds (~1.7e18, where one f64 step is 256 s) rounds every offset of
/// the horizon away and lays all nodes at one time.
pub const MAX_T_NOW_S: f64 = 1e9;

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
    /// Time of `x_ref[0]`, s (`None` before the first reference).
    x_ref_t0_s: Option<f64>,
    plan: PayloadTrajectory,
    has_plan: bool,
    /// The last plan that passed the acceptance check (what a rejected update falls back to).
    accepted: PayloadTrajectory,
    has_accepted: bool,
    /// The plan the fallback is computed from (scratch).
    fallback_src: PayloadTrajectory,
    /// The obstacles' version the published fallback was braked for (`None`: no fallback).
    fallback_for: Option<u64>,
    /// Counts [`Self::set_obstacles`] calls.
    obstacles_version: u64,
    ws: QpWorkspace,
    /// Time of node 0 of the QP whose multipliers `ws` keeps for the warm start, s.
    qp_t0_s: f64,
    a_k: Vec<MatA>,
    b_k: Vec<MatB>,
    defect: Vec<ErrorState>,
    /// Barrier values and gradients (w.r.t. δx) at each node, `[node][obstacle·spheres + sphere]`.
    h_val: Vec<Vec<f64>>,
    h_grad: Vec<Vec<SMatrix<f64, 1, NX>>>,
    /// Box face chosen per `obstacle·spheres + sphere` (see `choose_faces`).
    face_choice: Vec<Option<usize>>,
    /// The route planner and the route between updates.
    router: crate::route::RoutePlanner,
    route: routing::RouteState,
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
        let mut spheres: Vec<CollisionSphere> = settings
            .payload_spheres
            .iter()
            .map(|s| CollisionSphere {
                body: Body::Payload,
                offset_payload: s.offset_m,
                offset_world: Vector3::zeros(),
                radius_m: s.radius_m,
                half_axis_payload: Vector3::zeros(),
            })
            .collect();
        for robot in 0..N_ROBOTS {
            for s in &settings.robot_spheres {
                spheres.push(CollisionSphere {
                    body: Body::Robot(robot),
                    offset_payload: geometry.rod_end_in_payload(robot) + s.offset_m,
                    offset_world: geometry.base_offset[robot],
                    radius_m: s.radius_m,
                    half_axis_payload: Vector3::zeros(),
                });
            }
        }
        if settings.rod_collision && geometry.rod_length_m > 0.0 {
            // From rod end 1 (−l/2) to rod end 0 (+l/2) through the payload frame's origin.
            spheres.push(CollisionSphere {
                body: Body::Rod,
                offset_payload: Vector3::zeros(),
                offset_world: Vector3::zeros(),
                radius_m: settings.rod_radius_m,
                half_axis_payload: geometry.rod_end_in_payload(0),
            });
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
            x_ref_t0_s: None,
            plan: PayloadTrajectory::constant(0.0, settings.dt_s, n, rest),
            has_plan: false,
            accepted: PayloadTrajectory::constant(0.0, settings.dt_s, n, rest),
            has_accepted: false,
            fallback_src: PayloadTrajectory::constant(0.0, settings.dt_s, n, rest),
            fallback_for: None,
            obstacles_version: 0,
            ws: QpWorkspace::new(&stage_dims(n, NX, NU, N_HEIGHT_ROWS), settings.backend)
                .map_err(|_| GlobalMpcError::InvalidSetting("backend (QP solver settings)"))?,
            qp_t0_s: 0.0,
            a_k: vec![MatA::zeros(); n],
            b_k: vec![MatB::zeros(); n],
            defect: vec![ErrorState::zeros(); n],
            h_val: Vec::new(),
            h_grad: Vec::new(),
            face_choice: Vec::new(),
            router: crate::route::RoutePlanner::new(settings.route),
            route: routing::RouteState::new(),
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
        self.route.valid = false;
        self.obstacles_version += 1;
        Ok(())
    }

    /// Sets the user's target (the reference heads there).
    pub fn set_target(&mut self, target: Target) {
        if self.target != Some(target) {
            self.route.restart();
        }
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

    /// The collision bodies (index 0: payload; then robot 0's spheres, then robot 1's; then the
    /// rod's capsule when [`GlobalMpcSettings::rod_collision`]).
    pub fn collision_spheres(&self) -> &[CollisionSphere] {
        &self.spheres
    }

    /// The current plan `x_b^des[t, t+T]` with its inputs: what the robots follow.
    ///
    /// After an accepted update ([`UpdateReport::plan_accepted`]) it is that update's plan. After
    /// a rejected one it is the **last accepted plan**, on its own node times, unchanged up to
    /// the rejection's time `t_s` and then braked to rest along its own path:
    ///
    /// * it stops at its pose of time `t_stop − T_b/2` (`T_b = fallback_brake_time_s`,
    ///   `t_stop = t_N − dt` its last node but one), or, if one of its nodes from `t_s` on now
    ///   collides with an obstacle (they may have changed), at its last node before that one
    ///   that does not (at the pose of `t_s` if even the next node collides);
    /// * it is re-timed over `[t_b, t_b + 2(t_pose − t_b)]`, `t_b = max(t_s, t_pose − T_b/2)`,
    ///   with speed factor `1 − u/(2(t_pose − t_b))`: the team slows uniformly along the path to
    ///   rest at that pose, and holds it (zero velocity, zero net force) from then on, also
    ///   when sampled after the plan's end.
    ///
    /// So with no collision ahead the plan is unchanged up to `T_b` before `t_stop`, which a
    /// streak of rejected updates shorter than the horizon never reaches. Why: the caller keeps
    /// following the plan it already had, whose nodes passed the nonlinear check, and if no
    /// update is accepted for a whole horizon the team stops on that checked path instead of
    /// running off its end with the last node's velocity. A streak of rejections keeps one
    /// fallback (braked again only when the obstacles change). Before any accepted plan, a
    /// rejected update publishes the measured state held at rest (the team stops where it is).
    pub fn trajectory(&self) -> &PayloadTrajectory {
        &self.plan
    }

    /// The last plan that passed the acceptance check, as it was published (`None` before one).
    pub fn last_accepted_plan(&self) -> Option<&PayloadTrajectory> {
        self.has_accepted.then_some(&self.accepted)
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
        self.has_accepted = false;
        self.fallback_for = None;
        self.route.restart();
        self.x_ref_t0_s = None;
        self.ws.forget_duals();
    }

    /// Centre of collision sphere `s` for the payload state `x` (a capsule's middle).
    pub fn sphere_center(&self, s: usize, x: &PayloadState) -> Vector3<f64> {
        let sp = &self.spheres[s];
        x.p + x.q * sp.offset_payload + sp.offset_world
    }

    /// The point of body `s` nearest to obstacle `o` at state `x` (the centre of a sphere; the
    /// closest point of a capsule's axis) in the world, and its offset `a` in the payload frame,
    /// so that the point is `p_b + R(q_b)·a + c`.
    pub fn body_point(
        &self,
        s: usize,
        o: &Obstacle,
        x: &PayloadState,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let sp = &self.spheres[s];
        if !sp.is_capsule() {
            return (self.sphere_center(s, x), sp.offset_payload);
        }
        let (a0, a1) = (
            sp.offset_payload - sp.half_axis_payload,
            sp.offset_payload + sp.half_axis_payload,
        );
        let w = x.p + sp.offset_world;
        let (_, t, _) = o.segment_distance(&(w + x.q * a0), &(w + x.q * a1));
        let a = a0 + t * (a1 - a0);
        (w + x.q * a, a)
    }

    /// The barrier `d_j(body) − r_s` of body `s` against obstacle `o` at state `x`, m: the
    /// nonlinear value the check and [`Self::min_barrier`] use (exact for a capsule).
    pub fn barrier_value(&self, s: usize, o: &Obstacle, x: &PayloadState) -> f64 {
        let sp = &self.spheres[s];
        if sp.is_capsule() {
            let w = x.p + sp.offset_world;
            let a0 = w + x.q * (sp.offset_payload - sp.half_axis_payload);
            let a1 = w + x.q * (sp.offset_payload + sp.half_axis_payload);
            o.segment_distance(&a0, &a1).0 - sp.radius_m
        } else {
            o.signed_distance(&self.sphere_center(s, x)).0 - sp.radius_m
        }
    }
}
