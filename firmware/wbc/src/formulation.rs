//! The WBC QP of paper eq. (WBC), one `formulate_*` function per physical requirement.
//!
//! # Decision vector x (N_X = 31)
//!
//! | slice | size | meaning | units |
//! |---|---|---|---|
//! | `x[0..18]`  | 18 | μ, the correction of the tangent-space acceleration: ν̈ = ν̈_d + μ_adapt + μ | m/s², rad/s² |
//! | `x[18..30]` | 12 | F, foot forces F_i = x[18 + 3i .. 21 + 3i], world-aligned, on the robot | N |
//! | `x[30]`     | 1  | δ, slack of the CLF row (see [`ClfMode`]) | m/s² |
//!
//! The joint torques τ are not decision variables: the 12 actuated rows of the full-body dynamics
//! M(ν̈_d + μ_adapt + μ) + C = Σ J_iᵀF_i + Bᵀτ give them explicitly,
//! τ = τ₀ + M_j μ − Σ J_{i,j}ᵀ F_i with τ₀ = M_j(ν̈_d + μ_adapt) + C_j, so they are eliminated
//! (31 instead of 43 variables, a third of the solver's cost) while their limits stay exact
//! linear inequalities in x, and τ is reported from the solution by [`joint_torques`].
//!
//! Here μ is the *nominal* part μ_nom of the paper's μ = μ_nom + μ_adapt: the adaptive part
//! −θ̂ is fixed during the solve and enters the dynamics and contact rows through
//! `vdot_feedforward` = ν̈_d + μ_adapt, while the cost and the CLF act on μ_nom (with θ̂ ≈ θ the
//! error dynamics seen by the CLF are η̇ = Dη + Gμ_nom).
//!
//! # Equalities (ME = 18, always all used, whatever the contact state)
//!
//! | rows | requirement |
//! |---|---|
//! | 0..6   | floating-base rows of the dynamics: M_b μ − Σ J_{i,b}ᵀF_i = −(M_b ν̈_ff + C_b) |
//! | 6 + 3i .. 9 + 3i | stance leg i: the foot stays in place, J_i(ν̈_ff + μ) + J̇_i v = 0 (hard constraint, so the controller never plans a sliding foot); swing leg i: F_i = 0 |
//!
//! # Inequalities (MI = 50; unused rows have d = −∞)
//!
//! | rows | requirement |
//! |---|---|
//! | 2j, 2j + 1 (j < 12) | torque limits −τ_max,j ≤ τ_j ≤ τ_max,j |
//! | 24 + 6i .. 30 + 6i | stance leg i: inscribed friction pyramid \|f_x\|, \|f_y\| ≤ (μ_friction/√2) f_z and f_min ≤ f_z ≤ f_max (world z normal: flat ground) |
//! | 48 | CLF: Ψ_clf = V̇ + λV ≤ δ, scaled by 1/‖2GᵀPη‖ |
//! | 49 | δ ≥ 0 |
//!
//! # Cost
//!
//! ```text
//! μᵀW_μμ + (F − F_opt)ᵀW_F(F − F_opt) + Σ_swing ‖J_i(ν̈_ff + μ) + J̇_i v − a_cmd,i‖²_{W_p} + ρ₁δ + ρ₂δ²
//! ```
//!
//! where a_cmd,i = a_foot_d + K_p(p_foot_d − p_i) + K_d(v_foot_d − v_i). The
//! paper's foothold term ‖p_f − p_proj‖ is pursued at the acceleration level this way: the swing
//! trajectory (p_foot_d, v_foot_d, a_foot_d) from the planner ends at the projected safe
//! foothold p_proj, and a position error cannot be weighted directly in an acceleration-level QP.
#![allow(non_snake_case)]
// Index loops follow the row/column notation of the QP matrices.
#![allow(clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector, Vector3};

use crate::qp::QpProblem;
use crate::settings::{ClfMode, NV, WbcSettings};

/// Number of decision variables.
pub const N_X: usize = 31;
/// Number of equality rows.
pub const N_EQ: usize = 18;
/// Number of inequality rows.
pub const N_IN: usize = 50;
/// Offset of μ in x.
pub const X_MU: usize = 0;
/// Offset of F in x.
pub const X_F: usize = 18;
/// Index of the CLF slack δ in x.
pub const X_SLACK: usize = 30;
/// First friction row.
pub const ROW_FRICTION: usize = 24;
/// CLF row.
pub const ROW_CLF: usize = 48;
/// Slack sign row.
pub const ROW_SLACK: usize = 49;
/// Number of legs.
pub const N_LEGS: usize = 4;
/// Number of η coordinates.
pub const N_ETA: usize = 2 * NV;

/// The WBC QP type.
pub type WbcQp = QpProblem<N_X, N_EQ, N_IN>;

/// η = [e; ė] (36).
pub type EtaVector = SVector<f64, N_ETA>;
/// P (36 x 36).
pub type PMatrix = SMatrix<f64, N_ETA, N_ETA>;

/// Rigid-body terms of the nominal model at the state the QP is built for (world-aligned foot
/// quantities, as `quad_model::Data` provides them).
#[derive(Clone, Copy, Debug)]
pub struct RigidBodyTerms<'a> {
    /// Joint-space inertia M (18 x 18).
    pub mass_matrix: &'a SMatrix<f64, NV, NV>,
    /// Nonlinear effects C = Coriolis/centrifugal + gravity (18).
    pub nle: &'a SVector<f64, NV>,
    /// Foot Jacobians J_i (3 x 18).
    pub foot_jacobian: &'a [SMatrix<f64, 3, NV>; N_LEGS],
    /// J̇_i v.
    pub foot_bias_acceleration: &'a [Vector3<f64>; N_LEGS],
    /// Foot positions p_i (world).
    pub foot_position: &'a [Vector3<f64>; N_LEGS],
    /// Foot velocities (world).
    pub foot_velocity: &'a [Vector3<f64>; N_LEGS],
}

/// What the QP is asked to track this tick (a subset of [`crate::WbcReference`]).
#[derive(Clone, Copy, Debug)]
pub struct TaskTargets<'a> {
    /// ν̈_d + μ_adapt: the acceleration the dynamics and contact rows are built around.
    pub vdot_feedforward: &'a SVector<f64, NV>,
    /// F_opt per leg (world, N).
    pub f_opt: &'a [Vector3<f64>; N_LEGS],
    /// Stance (true) or swing per leg.
    pub contact: &'a [bool; N_LEGS],
    /// Swing-foot desired position (world).
    pub p_foot_d: &'a [Vector3<f64>; N_LEGS],
    /// Swing-foot desired velocity (world).
    pub v_foot_d: &'a [Vector3<f64>; N_LEGS],
    /// Swing-foot desired acceleration (world).
    pub a_foot_d: &'a [Vector3<f64>; N_LEGS],
}

/// CLF quantities at the current η: V = ηᵀPη, ηᵀ(PD + DᵀP)η and GᵀPη.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClfTerms {
    /// V(η).
    pub v: f64,
    /// ηᵀ(PD + DᵀP)η = 2 (Pη)_e · ė.
    pub drift: f64,
    /// GᵀPη (the ė half of Pη).
    pub gt_p_eta: SVector<f64, NV>,
}

impl ClfTerms {
    /// Evaluates the CLF at η.
    pub fn new(p_mat: &PMatrix, eta: &EtaVector) -> Self {
        let p_eta = p_mat * eta;
        let v = eta.dot(&p_eta);
        let mut drift = 0.0;
        for k in 0..NV {
            drift += 2.0 * p_eta[k] * eta[NV + k];
        }
        Self {
            v,
            drift,
            gt_p_eta: p_eta.fixed_rows::<NV>(NV).into_owned(),
        }
    }

    /// Ψ_clf for a given μ: V̇ + λV = drift + 2(GᵀPη)·μ + λV.
    pub fn psi(&self, mu: &SVector<f64, NV>, lambda: f64) -> f64 {
        self.drift + 2.0 * self.gt_p_eta.dot(mu) + lambda * self.v
    }
}

/// Resets `qp` to the empty problem of this layout (all inequalities disabled).
pub fn formulate_clear(qp: &mut WbcQp) {
    qp.h.fill(0.0);
    qp.g.fill(0.0);
    qp.a_eq.fill(0.0);
    qp.b_eq.fill(0.0);
    qp.c_in.fill(0.0);
    qp.d_in.fill(f64::NEG_INFINITY);
}

/// Cost μᵀW_μμ (minimal correction of the planned acceleration).
pub fn formulate_mu_cost(qp: &mut WbcQp, settings: &WbcSettings) {
    for k in 0..NV {
        qp.h[(X_MU + k, X_MU + k)] += 2.0 * settings.w_mu[k];
    }
}

/// Cost (F − F_opt)ᵀW_F(F − F_opt) (stay close to the planner's ground-reaction forces).
pub fn formulate_force_cost(qp: &mut WbcQp, settings: &WbcSettings, targets: &TaskTargets) {
    for i in 0..N_LEGS {
        for a in 0..3 {
            let k = X_F + 3 * i + a;
            qp.h[(k, k)] += 2.0 * settings.w_force;
            qp.g[k] -= 2.0 * settings.w_force * targets.f_opt[i][a];
        }
    }
}

/// Swing-foot task: ‖J_i(ν̈_ff + μ) + J̇_i v − a_cmd,i‖²_{W_p} for every swing leg.
pub fn formulate_swing_foot_task(
    qp: &mut WbcQp,
    settings: &WbcSettings,
    terms: &RigidBodyTerms,
    targets: &TaskTargets,
) {
    for i in 0..N_LEGS {
        if targets.contact[i] {
            continue;
        }
        let j = &terms.foot_jacobian[i];
        let a_cmd = targets.a_foot_d[i]
            + (targets.p_foot_d[i] - terms.foot_position[i]) * settings.foot_kp
            + (targets.v_foot_d[i] - terms.foot_velocity[i]) * settings.foot_kd;
        let c = j * targets.vdot_feedforward + terms.foot_bias_acceleration[i] - a_cmd;
        let w2 = 2.0 * settings.w_foot;
        // H_μμ += 2 W_p JᵀJ, g_μ += 2 W_p Jᵀc; a swing leg's Jacobian is nonzero on the base and
        // its own 3 joints only, but the full product is cheap enough at this size.
        for col in 0..NV {
            for row in 0..NV {
                let mut s = 0.0;
                for a in 0..3 {
                    s += j[(a, row)] * j[(a, col)];
                }
                qp.h[(X_MU + row, X_MU + col)] += w2 * s;
            }
            let mut s = 0.0;
            for a in 0..3 {
                s += j[(a, col)] * c[a];
            }
            qp.g[X_MU + col] += w2 * s;
        }
    }
}

/// Floating-base rows of M(ν̈_ff + μ) + C = Σ J_iᵀF_i + Bᵀτ (B selects the joints, so these
/// six rows carry no τ): the forces must produce the commanded base motion.
pub fn formulate_floating_base_dynamics(
    qp: &mut WbcQp,
    terms: &RigidBodyTerms,
    targets: &TaskTargets,
) {
    let m = terms.mass_matrix;
    for r in 0..6 {
        for k in 0..NV {
            qp.a_eq[(X_MU + k, r)] = m[(r, k)];
        }
        for i in 0..N_LEGS {
            for a in 0..3 {
                qp.a_eq[(X_F + 3 * i + a, r)] = -terms.foot_jacobian[i][(a, r)];
            }
        }
        let mut tau0 = terms.nle[r];
        for k in 0..NV {
            tau0 += m[(r, k)] * targets.vdot_feedforward[k];
        }
        qp.b_eq[r] = -tau0;
    }
}

/// Contact rows: a stance foot does not accelerate, J_i(ν̈_ff + μ) + J̇_i v = 0; a swing foot
/// exerts no force, F_i = 0.
pub fn formulate_contact(qp: &mut WbcQp, terms: &RigidBodyTerms, targets: &TaskTargets) {
    for i in 0..N_LEGS {
        let j = &terms.foot_jacobian[i];
        let jv = j * targets.vdot_feedforward;
        for a in 0..3 {
            let row = 6 + 3 * i + a;
            if targets.contact[i] {
                for k in 0..NV {
                    qp.a_eq[(X_MU + k, row)] = j[(a, k)];
                }
                qp.b_eq[row] = -(jv[a] + terms.foot_bias_acceleration[i][a]);
            } else {
                qp.a_eq[(X_F + 3 * i + a, row)] = 1.0;
                qp.b_eq[row] = 0.0;
            }
        }
    }
}

/// τ₀ = M_j ν̈_ff + C_j (the torques at μ = 0, F = 0) for the 12 joints.
pub fn torque_offset(terms: &RigidBodyTerms, vdot_feedforward: &SVector<f64, NV>) -> [f64; 12] {
    let m = terms.mass_matrix;
    core::array::from_fn(|j| {
        let r = 6 + j;
        let mut s = terms.nle[r];
        for k in 0..NV {
            s += m[(r, k)] * vdot_feedforward[k];
        }
        s
    })
}

/// Torque limits −τ_max ≤ τ ≤ τ_max on τ = τ₀ + M_j μ − Σ J_{i,j}ᵀF_i.
pub fn formulate_torque_limits(
    qp: &mut WbcQp,
    terms: &RigidBodyTerms,
    tau0: &[f64; 12],
    tau_max: &[f64; 12],
) {
    let m = terms.mass_matrix;
    for jnt in 0..12 {
        let r = 6 + jnt;
        let (up, lo) = (2 * jnt, 2 * jnt + 1);
        for k in 0..NV {
            qp.c_in[(X_MU + k, up)] = -m[(r, k)];
            qp.c_in[(X_MU + k, lo)] = m[(r, k)];
        }
        for i in 0..N_LEGS {
            for a in 0..3 {
                let jt = terms.foot_jacobian[i][(a, r)];
                qp.c_in[(X_F + 3 * i + a, up)] = jt;
                qp.c_in[(X_F + 3 * i + a, lo)] = -jt;
            }
        }
        // τ ≤ τ_max ⇔ −(τ − τ₀) ≥ τ₀ − τ_max; τ ≥ −τ_max ⇔ (τ − τ₀) ≥ −τ_max − τ₀.
        qp.d_in[up] = tau0[jnt] - tau_max[jnt];
        qp.d_in[lo] = -tau_max[jnt] - tau0[jnt];
    }
}

/// Friction pyramid (inscribed in the cone of coefficient μ_friction) and normal-force bounds
/// for each stance foot; swing rows stay disabled (their force is zero by equality).
pub fn formulate_friction_cone(qp: &mut WbcQp, settings: &WbcSettings, contact: &[bool; N_LEGS]) {
    let mu_p = settings.friction / core::f64::consts::SQRT_2;
    for i in 0..N_LEGS {
        if !contact[i] {
            continue;
        }
        let (fx, fy, fz) = (X_F + 3 * i, X_F + 3 * i + 1, X_F + 3 * i + 2);
        let base = ROW_FRICTION + 6 * i;
        // μ' f_z ∓ f_x ≥ 0, μ' f_z ∓ f_y ≥ 0.
        let rows = [(fx, -1.0), (fx, 1.0), (fy, -1.0), (fy, 1.0)];
        for (k, (var, sign)) in rows.iter().enumerate() {
            qp.c_in[(fz, base + k)] = mu_p;
            qp.c_in[(*var, base + k)] = *sign;
            qp.d_in[base + k] = 0.0;
        }
        qp.c_in[(fz, base + 4)] = 1.0;
        qp.d_in[base + 4] = settings.f_normal_min;
        qp.c_in[(fz, base + 5)] = -1.0;
        qp.d_in[base + 5] = -settings.f_normal_max;
    }
}

/// CLF row Ψ_clf = ηᵀ(PD + DᵀP)η + 2ηᵀPGμ + λV ≤ δ, divided by ‖2GᵀPη‖ so that δ is an
/// acceleration and its penalty does not depend on the size of η; plus δ's own rows and cost.
pub fn formulate_clf(qp: &mut WbcQp, settings: &WbcSettings, clf: &ClfTerms, lambda: f64) {
    let (linear, quadratic, slack_coefficient) = match settings.clf_mode {
        ClfMode::Soft { linear, quadratic } => (linear, quadratic, 1.0),
        // δ still exists (the layout is fixed) but is decoupled from every row: δ = 0.
        ClfMode::Hard => (0.0, 1.0, 0.0),
        ClfMode::Off => (0.0, 1.0, 0.0),
    };
    qp.h[(X_SLACK, X_SLACK)] += 2.0 * quadratic;
    qp.g[X_SLACK] += linear;
    if settings.clf_mode == ClfMode::Off {
        return;
    }
    let scale = 2.0 * clf.gt_p_eta.norm();
    let rhs = clf.drift + lambda * clf.v;
    if scale.is_nan() || scale <= 1e-12 {
        // GᵀPη = 0: μ cannot change V̇; the row is 0 ≥ rhs − δ.
        qp.c_in[(X_SLACK, ROW_CLF)] = slack_coefficient;
        qp.d_in[ROW_CLF] = if slack_coefficient == 0.0 && rhs <= 0.0 {
            f64::NEG_INFINITY
        } else {
            rhs
        };
    } else {
        // −2(GᵀPη)·μ/s + δ ≥ rhs/s.
        for k in 0..NV {
            qp.c_in[(X_MU + k, ROW_CLF)] = -2.0 * clf.gt_p_eta[k] / scale;
        }
        qp.c_in[(X_SLACK, ROW_CLF)] = slack_coefficient;
        qp.d_in[ROW_CLF] = rhs / scale;
    }
    if slack_coefficient != 0.0 {
        qp.c_in[(X_SLACK, ROW_SLACK)] = 1.0;
        qp.d_in[ROW_SLACK] = 0.0;
    }
}

/// τ = τ₀ + M_j μ − Σ J_{i,j}ᵀF_i from a solution x.
pub fn joint_torques(terms: &RigidBodyTerms, tau0: &[f64; 12], x: &SVector<f64, N_X>) -> [f64; 12] {
    let m = terms.mass_matrix;
    core::array::from_fn(|jnt| {
        let r = 6 + jnt;
        let mut s = tau0[jnt];
        for k in 0..NV {
            s += m[(r, k)] * x[X_MU + k];
        }
        for i in 0..N_LEGS {
            for a in 0..3 {
                s -= terms.foot_jacobian[i][(a, r)] * x[X_F + 3 * i + a];
            }
        }
        s
    })
}

/// The whole QP for one state, in the order of the table above.
pub fn formulate_wbc(
    qp: &mut WbcQp,
    settings: &WbcSettings,
    terms: &RigidBodyTerms,
    targets: &TaskTargets,
    clf: &ClfTerms,
    lambda: f64,
    tau_max: &[f64; 12],
) -> [f64; 12] {
    formulate_clear(qp);
    formulate_mu_cost(qp, settings);
    formulate_force_cost(qp, settings, targets);
    formulate_swing_foot_task(qp, settings, terms, targets);
    formulate_floating_base_dynamics(qp, terms, targets);
    formulate_contact(qp, terms, targets);
    let tau0 = torque_offset(terms, targets.vdot_feedforward);
    formulate_torque_limits(qp, terms, &tau0, tau_max);
    formulate_friction_cone(qp, settings, targets.contact);
    formulate_clf(qp, settings, clf, lambda);
    tau0
}
