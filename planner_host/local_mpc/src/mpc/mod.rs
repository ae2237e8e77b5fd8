//! The local MPC (paper §III-B): multiple shooting on a non-uniform grid over a 3 s horizon, one
//! SQP iteration per update (real-time iteration), warm started from the shifted previous plan.
//!
//! Each update
//! 1. lays the grid `t_k = t_now + τ_k` (fine near the start where the plan is executed, coarse
//!    later where it only has to be consistent) and gives every interval the contact mode of the
//!    contact plan at its midpoint;
//! 2. shifts the previous plan onto the new grid (interpolating states, re-reading inputs per
//!    leg) and pins `x̄_0` to the measured state;
//! 3. linearizes the dynamics and the foot constraints at every node and writes the stagewise QP
//!    in the increments `(δx, δu)` in place (the QP's shapes never change: rows a node does not use
//!    are given infinite bounds);
//! 4. solves it once with the structure-exploiting OCP solver and applies the full step.
//!
//! A QP that is not solved, a non-finite step or one larger than the divergence limit leaves the
//! previous plan (and its guess) untouched and is reported in [`UpdateInfo::status`].
//!
//! # Multiple-shooting gaps under the real-time iteration (measured diagnosis)
//!
//! [`UpdateInfo::defect_inf_norm`] (the largest gap `Φ(x̄_k, ū_k) − x̄_{k+1}` of the point each
//! QP is linearized at) stays at ~3 (mostly ω, rad/s) with the default grid, update after update.
//! That is *not* an inconsistency between the shooting map and its linearization: repeating the
//! update at a fixed time and state (a full SQP on one problem, test `shooting_gaps`) closes the
//! gaps about quadratically, e.g. 3.0 → 0.79 → 0.068 → 5.5e-3 → 6.8e-4 → 2.1e-5 → 1.8e-6 →
//! 2.2e-7, and the resulting plan has gaps < 1e-7 under [`LocalMpc::predict`]. The gaps in the
//! QP are exact, the step is applied in full (`max_step` only rejects, it never scales), and
//! the midpoint/Euler map is the one the finite differences differentiate.
//!
//! What re-opens them is the warm start of step 2 on a grid that moves with `t_now` (25 ms per
//! update against 195 ms coarse intervals). Measured on the flat-ground trot (gaps per node):
//! right after its step a plan's largest gap is ~0.6-1.2 (the second-order remainder of a step
//! of ~0.4, mostly swing and stance joint angles, through the lever arms `h_i(q_j) × F_i`
//! integrated over 195 ms); after the shift the coarse nodes carry ~0.5 each (linear
//! interpolation of the states across the old nodes, one old interval's input held over a span
//! that straddles two) and one or two nodes ~1-3.4: the coarse intervals whose midpoint crossed
//! a liftoff or touchdown, so their contact mode (and the meaning of the input slot) changed
//! under states that were integrated with the other mode. With a uniform grid advanced by
//! exactly one interval per update (shift = re-indexing, no interpolation), the interior gaps
//! are the previous plan's (≤ 0.03 mostly) and the largest, ~3, sits in the last interval,
//! whose end state is the old plan's end held constant. Averaging the old inputs over each
//! shifted span instead of reading one lowered the shifted gaps only to ~2.3 while the
//! post-step remainder grew to ~2.7, so it is not used. Closing the gaps for real needs coarse
//! nodes that stay put in absolute time between updates (only the junction after the fine
//! part re-laid), or a second SQP iteration, which the 5 ms budget does not allow at N = 18.
//! A trial of the former in `bench_local_mpc` (coarse nodes at multiples of the coarse interval,
//! a junction interval of (0, 195] ms after the fine part, the horizon then 2.8-3.0 s) brought
//! the mean largest gap from 2.86 to 0.56 and the QP iterations from 8.1 to 7.4, but 5 of 310
//! QPs failed (infeasible or out of iterations) around the updates where the anchor node rolls
//! over, so it is not in this version: it needs that roll-over handled, and a grid that is no
//! longer a fixed set of offsets ([`LocalMpc::offsets`]).
//!
//! What the gaps cost in closed loop: nothing measurable. With a second SQP iteration per update
//! (`PlannerSettings::sqp_iterations` = 2, which halves and more the gaps of the plan handed out,
//! test `sqp_iterations`), `bench_closed_loop --sqp-iterations 2` in MuJoCo tracked as with one:
//! on scenario 4d (two Aliengos, payload, bars) gait-period velocity RMSE 0.0395 against 0.0394
//! m/s, largest position error 0.146 against 0.148 m, largest yaw error 1.07° against 1.44°, at
//! 2.4 times the planner time per update. The real-time iteration stays.
//!
//! QP rows of stage k, per leg `i` (block of `5 + H` rows, `H` = max half-planes per region):
//! `[0..4)` friction pyramid `|F_x|, |F_y| ≤ μ F_z` (stance intervals), `4` swing-foot height
//! band around the swing path (`t_k` inside a swing), `[5..5+H)` touchdown region half-planes
//! (first node of a stance after a swing).
#![allow(non_snake_case)]

mod extract;
mod formulate;
mod grid;
mod guess;
mod settings;
mod update;

pub use grid::time_grid;
pub use settings::{LocalMpcError, LocalMpcSettings};
pub use update::{MAX_T_NOW_S, UpdateInfo, UpdateStatus};

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use ocp_qp::{OcpQp, OcpSolution, OcpSolver, StageDims};
use quad_model::N_LEGS;

use crate::dynamics::{
    IntervalModel, LegKinematics, ReducedInput, RigidBodyParams, StateVector, step,
};
use crate::kinematics::RobotKinematics;
use crate::layout::{NU, NX, P, QJ, TH, V, W};
use crate::plan::LocalPlan;
use crate::rotation::{euler_rate_to_omega_world, rotation_zyx};
use crate::target::RobotTarget;
use quad_model::spatial::skew;

/// The per-robot local MPC.
#[derive(Debug)]
pub struct LocalMpc {
    settings: LocalMpcSettings,
    kinematics: RobotKinematics,
    params: RigidBodyParams,
    q_j_nominal: SVector<f64, 12>,
    dq_max: [f64; 12],
    q_min: [f64; 12],
    q_max: [f64; 12],
    /// `τ_k`: node offsets from the update time, s (N + 1).
    offsets: Vec<f64>,
    dims: Vec<StageDims>,
    qp: OcpQp,
    solver: OcpSolver,
    solution: OcpSolution,
    // Linearization point (the current guess) on the current grid.
    times: Vec<f64>,
    xs: Vec<StateVector>,
    us: Vec<ReducedInput>,
    modes: Vec<[bool; N_LEGS]>,
    kin: Vec<LegKinematics>,
    targets: Vec<RobotTarget>,
    plan: Option<LocalPlan>,
    /// `t_now_s` of the last update that got past input validation: time must not go back.
    last_t_now_s: Option<f64>,
}

/// The 24-state from a Pinocchio-convention configuration and velocity (base velocities in the
/// base frame), yaw unwrapped near `yaw_near`.
pub fn state_from_pinocchio(
    q: &SVector<f64, 19>,
    v: &SVector<f64, 18>,
    yaw_near: f64,
) -> StateVector {
    let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q[6], q[3], q[4], q[5],
    ));
    let r = quat.to_rotation_matrix().into_inner();
    let th = crate::rotation::euler_zyx(&quat, yaw_near);
    let mut x = StateVector::zeros();
    x.fixed_rows_mut::<3>(P).copy_from(&q.fixed_rows::<3>(0));
    x.fixed_rows_mut::<3>(TH).copy_from(&th);
    x.fixed_rows_mut::<3>(V)
        .copy_from(&(r * v.fixed_rows::<3>(0)));
    x.fixed_rows_mut::<3>(W)
        .copy_from(&(r * v.fixed_rows::<3>(3)));
    x.fixed_rows_mut::<12>(QJ).copy_from(&q.fixed_rows::<12>(7));
    x
}

/// World position of foot `leg` and its Jacobian `∂p_foot/∂x` (3×24) at `x`.
pub fn foot_position_jacobian(
    x: &StateVector,
    kin: &LegKinematics,
    leg: usize,
) -> (Vector3<f64>, SMatrix<f64, 3, NX>) {
    let th = x.fixed_rows::<3>(TH).into_owned();
    let r = rotation_zyx(&th);
    let rh = r * kin.h[leg];
    let p = x.fixed_rows::<3>(P) + rh;
    let mut j = SMatrix::<f64, 3, NX>::zeros();
    j.fixed_view_mut::<3, 3>(0, P)
        .copy_from(&Matrix3::identity());
    // δ(R h) = δω × R h with δω = E(Θ) δΘ.
    j.fixed_view_mut::<3, 3>(0, TH)
        .copy_from(&(-skew(&rh) * euler_rate_to_omega_world(&th)));
    j.fixed_view_mut::<3, 3>(0, QJ + 3 * leg)
        .copy_from(&(r * kin.jac[leg]));
    (p, j)
}

impl LocalMpc {
    /// Builds the MPC for `model` (lumped inertia at the nominal standing posture) and allocates
    /// the QP and its solver once.
    pub fn new(
        model: &quad_model::Model,
        settings: LocalMpcSettings,
    ) -> Result<Self, LocalMpcError> {
        settings.validate()?;
        let s = &settings;
        let mut kinematics = RobotKinematics::new(model);
        let q_stand = model.standing_configuration(s.nominal_base_height_m);
        let q_j_nominal: SVector<f64, 12> = q_stand.fixed_rows::<12>(7).into_owned();
        let params = kinematics
            .rigid_body_params(&q_j_nominal)
            .ok_or(LocalMpcError::DegenerateModel)?;
        let limits = model.limits();
        let offsets = time_grid(s.horizon_s, s.intervals, s.fine_intervals, s.fine_dt_s);
        let ng = N_LEGS * formulate::rows_per_leg(s.max_half_planes);
        let n = s.intervals;
        let mut dims: Vec<StageDims> = (0..n).map(|_| StageDims::new(NX, NU, ng)).collect();
        dims.push(StageDims::new(NX, 0, ng));
        let qp = OcpQp::new(&dims).map_err(LocalMpcError::Solver)?;
        let solver = OcpSolver::new(&dims, s.solver).map_err(LocalMpcError::Solver)?;
        let solution = OcpSolution::new(&dims);
        let neutral_kin = kinematics.legs(&q_j_nominal, s.jacobian_damping);
        Ok(Self {
            q_j_nominal,
            dq_max: limits.dq_max,
            q_min: limits.q_min,
            q_max: limits.q_max,
            dims,
            qp,
            solver,
            solution,
            times: vec![0.0; n + 1],
            xs: vec![StateVector::zeros(); n + 1],
            us: vec![ReducedInput::zeros(); n],
            modes: vec![[true; N_LEGS]; n],
            kin: vec![neutral_kin; n + 1],
            targets: Vec::with_capacity(n + 1),
            plan: None,
            last_t_now_s: None,
            offsets,
            params,
            kinematics,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &LocalMpcSettings {
        &self.settings
    }

    /// The lumped rigid-body parameters of the prediction model.
    pub fn params(&self) -> &RigidBodyParams {
        &self.params
    }

    /// Nominal joint angles (the posture the joint cost pulls to).
    pub fn nominal_joints(&self) -> &SVector<f64, 12> {
        &self.q_j_nominal
    }

    /// The node offsets `τ_k` of the grid, s.
    pub fn offsets(&self) -> &[f64] {
        &self.offsets
    }

    /// The latest successful plan, if any.
    pub fn plan(&self) -> Option<&LocalPlan> {
        self.plan.as_ref()
    }

    /// The QP of the latest update (for recording and for checking against an oracle).
    pub fn qp(&self) -> &OcpQp {
        &self.qp
    }

    /// The QP solution of the latest update.
    pub fn qp_solution(&self) -> &OcpSolution {
        &self.solution
    }

    /// Stage dimensions of the QP.
    pub fn dims(&self) -> &[StageDims] {
        &self.dims
    }

    /// Changes the divergence limit [`LocalMpcSettings::max_step`] (the only setting that can
    /// change without reallocating).
    pub fn set_divergence_limit(&mut self, max_step: f64) {
        self.settings.max_step = max_step;
    }

    /// Makes `plan` the previous plan the next update is warm started from (e.g. to hand over
    /// from another planner instance). A plan whose lists do not match its node times makes
    /// the updates report [`UpdateStatus::InvalidInput`] until [`LocalMpc::reset`].
    pub fn set_plan(&mut self, plan: LocalPlan) {
        self.plan = Some(plan);
    }

    /// Forgets the previous plan and the last update time: the next update starts from the
    /// target, at any time.
    pub fn reset(&mut self) {
        self.plan = None;
        self.last_t_now_s = None;
    }

    /// Evaluates the dynamics of the prediction model for one interval (e.g. to simulate it).
    pub fn predict(
        &mut self,
        x: &StateVector,
        u: &ReducedInput,
        contact: [bool; N_LEGS],
        dt_s: f64,
    ) -> (StateVector, SVector<f64, 12>) {
        let kin = self.kinematics.legs(
            &x.fixed_rows::<12>(QJ).into_owned(),
            self.settings.jacobian_damping,
        );
        step(
            &IntervalModel {
                params: &self.params,
                contact,
                dt_s,
            },
            x,
            u,
            &kin,
        )
    }

    /// Leg kinematics at joint angles `q_j` (base frame).
    pub fn leg_kinematics(&mut self, q_j: &SVector<f64, 12>) -> LegKinematics {
        self.kinematics.legs(q_j, self.settings.jacobian_damping)
    }
}
