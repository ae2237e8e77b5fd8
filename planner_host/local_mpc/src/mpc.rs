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
//! QP rows of stage k, per leg `i` (block of `5 + H` rows, `H` = max half-planes per region):
//! `[0..4)` friction pyramid `|F_x|, |F_y| ≤ μ F_z` (stance intervals), `4` swing-foot height
//! band around the swing path (`t_k` inside a swing), `[5..5+H)` touchdown region half-planes
//! (first node of a stance after a swing).
#![allow(non_snake_case)]

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};
use ocp_qp::{INF, OcpQp, OcpSettings, OcpSolution, OcpSolver, SolveInfo, SolveStatus, StageDims};

use crate::contact::ContactPlan;
use crate::dynamics::{
    GRAVITY, IntervalModel, LegKinematics, ReducedInput, RigidBodyParams, StateVector, forces,
    linearize, step,
};
use crate::kinematics::RobotKinematics;
use crate::layout::{NU, NX, P, QJ, TH, V, W};
use crate::plan::{LocalPlan, PlannedTouchdown};
use crate::rotation::{euler_rate_to_omega_world, rotation_zyx, skew, unwrap_angle};
use crate::target::RobotTarget;

/// Rows of the friction pyramid per stance leg.
const FRICTION_ROWS: usize = 4;

/// Tuning of the local MPC. Weights are per second of horizon (the running cost is integrated
/// over each interval) unless stated otherwise.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalMpcSettings {
    /// Horizon length `T`, s (paper: 3 s).
    pub horizon_s: f64,
    /// Number of shooting intervals `N`. Choose it so the coarse intervals are shorter than a
    /// swing (default: 3 × 25 ms, then 15 × 195 ms, for a trot's 0.2 s swings): every swing then
    /// owns at least one interval midpoint, hence its own touchdown node. The cost grows about
    /// linearly with `N` (see `bench_local_mpc`); 18 is the smallest that keeps that property
    /// with the 3 s horizon. The price of coarse intervals is plan quality far out: one mode
    /// per ~0.2 s interval and one SQP iteration per re-laid grid leave multiple-shooting gaps
    /// ([`UpdateInfo::defect_inf_norm`], mostly angular velocity) of ~3 at N = 18 against ~1 at
    /// N = 24 (the bench prints them), so the coarse tail is a rough preview. The gaps come from
    /// re-laying the grid at every update, not from the model (see the module docs).
    pub intervals: usize,
    /// Number of fine intervals at the start of the horizon.
    pub fine_intervals: usize,
    /// Length of each fine interval, s (the rest of the horizon is split evenly).
    pub fine_dt_s: f64,
    /// Friction coefficient `μ` of the pyramid.
    pub mu: f64,
    /// Normal-force bounds of a stance leg, N.
    pub f_z_min_n: f64,
    /// Upper normal-force bound of a stance leg, N.
    pub f_z_max_n: f64,
    /// Weights on `[p (3), Θ (3), v (3), ω (3)]` deviation from the target.
    pub w_base: [f64; 12],
    /// Weight on joint-angle deviation from the nominal posture.
    pub w_joint: f64,
    /// Weight on the deviation of each GRF from an even share of the weight, per N².
    pub w_force: f64,
    /// Weight on swing-leg joint velocities.
    pub w_joint_velocity: f64,
    /// Weight (per node, not per second) on the swing foot's x-y deviation from its path.
    pub w_swing_foot: f64,
    /// Terminal weight = running weights × this many seconds.
    pub terminal_weight_s: f64,
    /// Half-width of the band the swing foot's height must stay in around the path, m.
    pub swing_height_tolerance_m: f64,
    /// Most half-planes per touchdown region the QP has rows for (`H`); a region with more keeps
    /// the ones closest to binding at its foothold (of its first 16) and the others are not
    /// enforced, so `H` should cover the regions' edge count (4 for the boxes' rectangles).
    pub max_half_planes: usize,
    /// Base height of the nominal standing posture (for the joint regularization and the
    /// composite inertia), m.
    pub nominal_base_height_m: f64,
    /// Damping of the leg-Jacobian inverse (keeps a straight leg bounded), m.
    pub jacobian_damping: f64,
    /// An SQP state step whose largest component (m, rad, m/s, rad/s) exceeds this is treated
    /// as divergence.
    pub max_step: f64,
    /// Settings of the OCP QP solver. The default starts each QP cold: the SQP is warm started
    /// through its linearization point (the shifted previous plan), not through the QP.
    pub solver: OcpSettings,
}

impl Default for LocalMpcSettings {
    fn default() -> Self {
        Self {
            horizon_s: 3.0,
            intervals: 18,
            fine_intervals: 3,
            fine_dt_s: 0.025,
            mu: 0.6,
            f_z_min_n: 0.0,
            f_z_max_n: 300.0,
            w_base: [
                300.0, 300.0, 800.0, 100.0, 100.0, 100.0, 20.0, 20.0, 20.0, 5.0, 5.0, 5.0,
            ],
            w_joint: 1.0,
            w_force: 1e-2,
            w_joint_velocity: 0.05,
            w_swing_foot: 200.0,
            terminal_weight_s: 1.0,
            swing_height_tolerance_m: 0.01,
            max_half_planes: 4,
            nominal_base_height_m: 0.28,
            jacobian_damping: 1e-3,
            max_step: 10.0,
            // One QP per update is an inexact Newton step anyway: 1e-6 (relative) saves a
            // third of the interior-point iterations against the solver's 1e-8 default. The
            // iteration cap bounds the worst case (typically 6-9 are needed); hitting it is
            // reported and the previous plan kept.
            solver: OcpSettings {
                tol_dual: 1e-6,
                tol_primal: 1e-6,
                tol_comp: 1e-6,
                max_iter: 25,
                ..OcpSettings::default()
            },
        }
    }
}

/// Errors of construction or of bad input.
#[derive(Clone, Debug, PartialEq)]
pub enum LocalMpcError {
    /// A setting is out of range; the string names it.
    InvalidSetting(&'static str),
    /// The robot model's lumped inertia is not positive definite.
    DegenerateModel,
    /// The QP solver rejected the problem layout.
    Solver(ocp_qp::OcpError),
}

impl core::fmt::Display for LocalMpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LocalMpcError::InvalidSetting(s) => write!(f, "invalid local MPC setting: {s}"),
            LocalMpcError::DegenerateModel => {
                write!(f, "robot model has a degenerate lumped inertia")
            }
            LocalMpcError::Solver(e) => write!(f, "OCP solver: {e}"),
        }
    }
}

impl std::error::Error for LocalMpcError {}

/// Outcome of one update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UpdateStatus {
    /// The QP was solved and the step applied: a new plan is available.
    Solved,
    /// The QP solver did not report success; the previous plan is kept.
    QpFailed(SolveStatus),
    /// The step (or the plan it gives) holds a NaN or infinity; the previous plan is kept.
    NonFinite,
    /// The step exceeded [`LocalMpcSettings::max_step`]; the previous plan is kept.
    Diverged,
    /// The measured state, the target or the contact plan was not usable; nothing changed.
    InvalidInput(&'static str),
}

/// What one update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateInfo {
    /// Outcome.
    pub status: UpdateStatus,
    /// The QP solver's report (absent when the QP was not solved at all).
    pub qp: Option<SolveInfo>,
    /// Largest component of the SQP state step.
    pub step_inf_norm: f64,
    /// Largest dynamics defect of the linearization point (multiple-shooting gaps).
    pub defect_inf_norm: f64,
    /// Wall time spent linearizing and writing the QP, s.
    pub build_s: f64,
    /// Wall time spent in the QP solver, s.
    pub solve_s: f64,
    /// Swings landing inside the horizon that no interval midpoint falls in: the grid is too
    /// coarse for the gait there, so the MPC keeps that foot on the ground (see
    /// [`LocalMpcSettings::intervals`]). Zero with the default grid and a trot's swings.
    pub unresolved_swings: usize,
}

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
    modes: Vec<[bool; 4]>,
    kin: Vec<LegKinematics>,
    targets: Vec<RobotTarget>,
    plan: Option<LocalPlan>,
}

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

/// Finite and strictly positive.
fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn inf_norm<const R: usize>(v: &SVector<f64, R>) -> f64 {
    v.iter().fold(0.0, |m: f64, x| {
        if x.is_nan() {
            f64::INFINITY
        } else {
            m.max(x.abs())
        }
    })
}

impl LocalMpc {
    /// Builds the MPC for `model` (lumped inertia at the nominal standing posture) and allocates
    /// the QP and its solver once.
    pub fn new(
        model: &quad_model::Model,
        settings: LocalMpcSettings,
    ) -> Result<Self, LocalMpcError> {
        let s = &settings;
        if !(s.horizon_s > 0.0 && s.horizon_s.is_finite()) {
            return Err(LocalMpcError::InvalidSetting("horizon_s"));
        }
        if s.intervals < 1 || s.fine_intervals > s.intervals {
            return Err(LocalMpcError::InvalidSetting("intervals"));
        }
        if !positive(s.fine_dt_s)
            || (s.fine_intervals as f64 * s.fine_dt_s >= s.horizon_s
                && s.fine_intervals < s.intervals)
        {
            return Err(LocalMpcError::InvalidSetting("fine_dt_s"));
        }
        if !positive(s.mu) {
            return Err(LocalMpcError::InvalidSetting("mu"));
        }
        if !(s.f_z_max_n > s.f_z_min_n && s.f_z_min_n >= 0.0) {
            return Err(LocalMpcError::InvalidSetting("f_z bounds"));
        }
        if s.swing_height_tolerance_m.is_nan() || s.swing_height_tolerance_m < 0.0 {
            return Err(LocalMpcError::InvalidSetting("swing_height_tolerance_m"));
        }
        // A negative or NaN weight makes the QP non-convex or NaN: refuse it here rather than
        // report a failed QP at every update.
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        if !s.w_base.iter().all(|w| non_negative(*w)) {
            return Err(LocalMpcError::InvalidSetting("w_base"));
        }
        let weights = [
            (s.w_joint, "w_joint"),
            (s.w_force, "w_force"),
            (s.w_joint_velocity, "w_joint_velocity"),
            (s.w_swing_foot, "w_swing_foot"),
            (s.terminal_weight_s, "terminal_weight_s"),
            (s.jacobian_damping, "jacobian_damping"),
        ];
        if let Some((_, name)) = weights.iter().find(|(w, _)| !non_negative(*w)) {
            return Err(LocalMpcError::InvalidSetting(name));
        }
        if !positive(s.nominal_base_height_m) {
            return Err(LocalMpcError::InvalidSetting("nominal_base_height_m"));
        }
        if s.max_step.is_nan() || s.max_step <= 0.0 {
            return Err(LocalMpcError::InvalidSetting("max_step"));
        }
        let mut kinematics = RobotKinematics::new(model);
        let q_stand = model.standing_configuration(s.nominal_base_height_m);
        let q_j_nominal: SVector<f64, 12> = q_stand.fixed_rows::<12>(7).into_owned();
        let params = kinematics
            .rigid_body_params(&q_j_nominal)
            .ok_or(LocalMpcError::DegenerateModel)?;
        let limits = model.limits();
        let offsets = time_grid(s.horizon_s, s.intervals, s.fine_intervals, s.fine_dt_s);
        let ng = 4 * (FRICTION_ROWS + 1 + s.max_half_planes);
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
            modes: vec![[true; 4]; n],
            kin: vec![neutral_kin; n + 1],
            targets: Vec::with_capacity(n + 1),
            plan: None,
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

    /// Forgets the previous plan: the next update starts from the target.
    pub fn reset(&mut self) {
        self.plan = None;
    }

    /// Evaluates the dynamics of the prediction model for one interval (e.g. to simulate it).
    pub fn predict(
        &mut self,
        x: &StateVector,
        u: &ReducedInput,
        contact: [bool; 4],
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

    /// One real-time iteration at time `t_now_s` from the measured state `x_measured`, following
    /// `target(t)` (the robot's share of the payload plan, see [`crate::target`]) with the given
    /// contact plan. On success the new plan is in [`LocalMpc::plan`].
    pub fn update(
        &mut self,
        t_now_s: f64,
        x_measured: &StateVector,
        target: &dyn Fn(f64) -> RobotTarget,
        contacts: &ContactPlan,
    ) -> UpdateInfo {
        let invalid = |why| UpdateInfo {
            status: UpdateStatus::InvalidInput(why),
            qp: None,
            step_inf_norm: 0.0,
            defect_inf_norm: 0.0,
            build_s: 0.0,
            solve_s: 0.0,
            unresolved_swings: 0,
        };
        if !t_now_s.is_finite() || !x_measured.iter().all(|v| v.is_finite()) {
            return invalid("measured state or time not finite");
        }
        if contacts.validate().is_err() {
            return invalid("contact plan malformed");
        }
        // A plan handed over by `set_plan` is indexed per node when shifted: check its shape.
        if self.plan.as_ref().is_some_and(|p| !p.is_well_formed()) {
            return invalid("previous plan malformed (reset() to start from the target)");
        }
        let n = self.settings.intervals;
        // 1. Grid, modes, targets.
        for k in 0..=n {
            self.times[k] = t_now_s + self.offsets[k];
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
                return invalid("target not finite");
            }
            self.targets.push(tg);
        }
        let t_build = std::time::Instant::now();
        // 2. Guess: the shifted previous plan, or the target with the measured joints.
        self.initialize_guess(x_measured);
        // 3. Linearize and write the QP.
        let defect = self.build_qp(contacts);
        // 4. Solve once, check, apply.
        // The linearization point already holds the previous step (that is the RTI warm
        // start), so the QP's primal guess is zero. The QP itself starts cold with the default
        // solver settings; with `WarmStart::PrimalDual` the previous inequality multipliers and
        // slacks (same stage layout) left in `solution` are reused.
        for v in self.solution.x.iter_mut().chain(self.solution.u.iter_mut()) {
            v.fill(0.0);
        }
        let build_s = t_build.elapsed().as_secs_f64();
        let t_solve = std::time::Instant::now();
        let info = self.solver.solve(&self.qp, &mut self.solution);
        let solve_s = t_solve.elapsed().as_secs_f64();
        let mut out = UpdateInfo {
            status: UpdateStatus::Solved,
            qp: Some(info),
            step_inf_norm: 0.0,
            defect_inf_norm: defect,
            build_s,
            solve_s,
            unresolved_swings: self.unresolved_swings(contacts),
        };
        if info.status != SolveStatus::Solved {
            out.status = UpdateStatus::QpFailed(info.status);
            return out;
        }
        let mut step_norm: f64 = 0.0;
        for k in 0..=n {
            for v in self.solution.x[k].iter() {
                step_norm = if v.is_finite() {
                    step_norm.max(v.abs())
                } else {
                    f64::INFINITY
                };
            }
            // Inputs are bounded by the QP itself (force box and cones, joint speed limits);
            // only their finiteness is checked.
            if k < n && !self.solution.u[k].iter().all(|v| v.is_finite()) {
                step_norm = f64::INFINITY;
            }
        }
        out.step_inf_norm = step_norm;
        if !step_norm.is_finite() {
            out.status = UpdateStatus::NonFinite;
            return out;
        }
        if step_norm > self.settings.max_step {
            out.status = UpdateStatus::Diverged;
            return out;
        }
        let plan = self.apply_step(contacts);
        match plan {
            Some(p) => self.plan = Some(p),
            None => out.status = UpdateStatus::NonFinite,
        }
        out
    }

    /// Swings between the first and the last interval midpoint that contain no midpoint, i.e.
    /// that no interval of the current grid models. (One that has landed before the first
    /// midpoint, or lifts off after the last, is at the edge of the horizon, not a grid defect.)
    fn unresolved_swings(&self, contacts: &ContactPlan) -> usize {
        let n = self.settings.intervals;
        let mid = |k: usize| 0.5 * (self.times[k] + self.times[k + 1]);
        let (first, last) = (mid(0), mid(n - 1));
        let mut count = 0;
        for leg in 0..4 {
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

    /// Fills `xs`, `us` for the current grid.
    fn initialize_guess(&mut self, x_measured: &StateVector) {
        let n = self.settings.intervals;
        let weight = self.params.mass_kg * -GRAVITY[2];
        let share = |mode: &[bool; 4]| weight / mode.iter().filter(|c| **c).count().max(1) as f64;
        match &self.plan {
            Some(prev) => {
                for k in 0..=n {
                    self.xs[k] = prev.state_at(self.times[k]);
                }
                for k in 0..n {
                    let mid = 0.5 * (self.times[k] + self.times[k + 1]);
                    let (f_prev, qd_prev, c_prev) = prev.input_at(mid);
                    let mode = self.modes[k];
                    for leg in 0..4 {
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
                    for leg in 0..4 {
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

    /// Linearizes at the guess and writes every stage of the QP. Returns the largest defect.
    fn build_qp(&mut self, contacts: &ContactPlan) -> f64 {
        let s = &self.settings;
        let n = s.intervals;
        let h_max = s.max_half_planes;
        let rows_per_leg = FRICTION_ROWS + 1 + h_max;
        let mu = s.mu;
        let weight = self.params.mass_kg * -GRAVITY[2];
        for k in 0..=n {
            let qj = self.xs[k].fixed_rows::<12>(QJ).into_owned();
            self.kin[k] = self.kinematics.legs(&qj, s.jacobian_damping);
        }
        self.qp.x0.fill(0.0);
        let mut defect: f64 = 0.0;
        for k in 0..=n {
            let terminal = k == n;
            let dt = if terminal {
                0.0
            } else {
                self.times[k + 1] - self.times[k]
            };
            let cost_scale = if terminal { s.terminal_weight_s } else { dt };
            let x = self.xs[k];
            let stage = &mut self.qp.stages[k];
            // Dynamics.
            if !terminal {
                let model = IntervalModel {
                    params: &self.params,
                    contact: self.modes[k],
                    dt_s: dt,
                };
                let lin = linearize(&model, &x, &self.us[k], &self.kin[k]);
                stage.A.copy_from(&lin.a);
                stage.B.copy_from(&lin.b);
                let gap = lin.x_next - self.xs[k + 1];
                defect = defect.max(inf_norm(&gap));
                stage.b.copy_from(&gap);
            }
            // State cost.
            let tg = &self.targets[k];
            let mut err = SVector::<f64, NX>::zeros();
            err.fixed_rows_mut::<3>(P)
                .copy_from(&(x.fixed_rows::<3>(P) - tg.p));
            err.fixed_rows_mut::<3>(TH)
                .copy_from(&(x.fixed_rows::<3>(TH) - tg.theta));
            err.fixed_rows_mut::<3>(V)
                .copy_from(&(x.fixed_rows::<3>(V) - tg.v));
            err.fixed_rows_mut::<3>(W)
                .copy_from(&(x.fixed_rows::<3>(W) - tg.omega));
            err.fixed_rows_mut::<12>(QJ)
                .copy_from(&(x.fixed_rows::<12>(QJ) - self.q_j_nominal));
            stage.Q.fill(0.0);
            for i in 0..NX {
                let w = if i < QJ { s.w_base[i] } else { s.w_joint } * cost_scale;
                stage.Q[(i, i)] = w;
                stage.q[i] = w * err[i];
            }
            // Input cost and bounds.
            if !terminal {
                let mode = self.modes[k];
                let n_stance = mode.iter().filter(|c| **c).count().max(1) as f64;
                stage.R.fill(0.0);
                stage.S.fill(0.0);
                for leg in 0..4 {
                    for c in 0..3 {
                        let i = 3 * leg + c;
                        let u = self.us[k][i];
                        if mode[leg] {
                            let f_ref = if c == 2 { weight / n_stance } else { 0.0 };
                            stage.R[(i, i)] = s.w_force * dt;
                            stage.r[i] = s.w_force * dt * (u - f_ref);
                            if c == 2 {
                                stage.lbu[i] = s.f_z_min_n - u;
                                stage.ubu[i] = s.f_z_max_n - u;
                            } else {
                                stage.lbu[i] = -INF;
                                stage.ubu[i] = INF;
                            }
                        } else {
                            stage.R[(i, i)] = s.w_joint_velocity * dt;
                            stage.r[i] = s.w_joint_velocity * dt * u;
                            stage.lbu[i] = -self.dq_max[i] - u;
                            stage.ubu[i] = self.dq_max[i] - u;
                        }
                    }
                }
            }
            // State bounds: joint limits (stage 0 is pinned to the measurement).
            for i in 0..NX {
                if i >= QJ && k > 0 {
                    stage.lbx[i] = self.q_min[i - QJ] - x[i];
                    stage.ubx[i] = self.q_max[i - QJ] - x[i];
                } else {
                    stage.lbx[i] = -INF;
                    stage.ubx[i] = INF;
                }
            }
            // General rows.
            stage.C.fill(0.0);
            stage.D.fill(0.0);
            stage.lg.fill(-INF);
            stage.ug.fill(INF);
            for leg in 0..4 {
                let r0 = leg * rows_per_leg;
                if !terminal && self.modes[k][leg] {
                    let f = self.us[k].fixed_rows::<3>(3 * leg).into_owned();
                    let rows = [
                        [1.0, 0.0, -mu],
                        [-1.0, 0.0, -mu],
                        [0.0, 1.0, -mu],
                        [0.0, -1.0, -mu],
                    ];
                    for (j, row) in rows.iter().enumerate() {
                        let a = Vector3::new(row[0], row[1], row[2]);
                        for c in 0..3 {
                            stage.D[(r0 + j, 3 * leg + c)] = a[c];
                        }
                        stage.ug[r0 + j] = -a.dot(&f);
                    }
                }
                if k == 0 {
                    continue;
                }
                let prev_swing = !self.modes[k - 1][leg];
                if !prev_swing {
                    continue;
                }
                let t_k = self.times[k];
                let mid_prev = 0.5 * (self.times[k - 1] + t_k);
                let Some(swing) = contacts.swing_at(leg, mid_prev) else {
                    continue;
                };
                let touchdown = if terminal {
                    contacts.in_contact(leg, t_k)
                } else {
                    self.modes[k][leg]
                };
                let (p_foot, jf) = foot_position_jacobian(&x, &self.kin[k], leg);
                let (z_ref, xy_ref) = if touchdown {
                    (swing.touchdown.p_proj[2], swing.touchdown.p_proj.xy())
                } else {
                    let p = swing
                        .path
                        .position(t_k.clamp(swing.liftoff_s, swing.touchdown_s));
                    (p[2], p.xy())
                };
                // Height band.
                for c in 0..NX {
                    stage.C[(r0 + FRICTION_ROWS, c)] = jf[(2, c)];
                }
                stage.lg[r0 + FRICTION_ROWS] = z_ref - p_foot[2] - s.swing_height_tolerance_m;
                stage.ug[r0 + FRICTION_ROWS] = z_ref - p_foot[2] + s.swing_height_tolerance_m;
                // x-y tracking of the path (Gauss-Newton on the foot position).
                let jxy = jf.fixed_rows::<2>(0).into_owned();
                let exy: Vector2<f64> = p_foot.xy() - xy_ref;
                let w = s.w_swing_foot;
                let jtj = jxy.transpose() * jxy * w;
                let jte = jxy.transpose() * exy * w;
                for a in 0..NX {
                    stage.q[a] += jte[a];
                    for b in 0..NX {
                        stage.Q[(a, b)] += jtj[(a, b)];
                    }
                }
                if touchdown {
                    let hp = &swing.touchdown.half_planes;
                    // Keep the H half-planes closest to binding at the foothold.
                    let mut order: [usize; 16] = core::array::from_fn(|i| i);
                    let count = hp.len().min(16);
                    let slack = |i: usize| hp[i].1 - hp[i].0.dot(&swing.touchdown.p_proj.xy());
                    order[..count].sort_by(|&a, &b| {
                        slack(a)
                            .partial_cmp(&slack(b))
                            .unwrap_or(core::cmp::Ordering::Equal)
                    });
                    for (j, &i) in order[..count.min(h_max)].iter().enumerate() {
                        let (a, b) = hp[i];
                        let row = a.transpose() * jxy;
                        for c in 0..NX {
                            stage.C[(r0 + FRICTION_ROWS + 1 + j, c)] = row[c];
                        }
                        stage.ug[r0 + FRICTION_ROWS + 1 + j] = b - a.dot(&p_foot.xy());
                    }
                }
            }
        }
        defect
    }

    /// Applies the QP step to the guess and builds the plan; `None` if anything is not finite.
    fn apply_step(&mut self, contacts: &ContactPlan) -> Option<LocalPlan> {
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
            let f: [Vector3<f64>; 4] = core::array::from_fn(|leg| {
                let (p, j) = foot_position_jacobian(&self.xs[k], &self.kin[k], leg);
                p + j * dxs
            });
            feet.push(f);
        }
        let mut touchdowns = Vec::new();
        for k in 1..=n {
            for leg in 0..4 {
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
        })
    }
}
