//! The WBC QP of paper eq. (WBC), one `formulate_*` function per physical requirement.
//!
//! # Decision vector x (N_X = 19): one 3-slot per leg, whatever its contact state
//!
//! | slice | size | meaning | units |
//! |---|---|---|---|
//! | `x[0..6]` | 6 | μ_b, the floating-base rows of μ (base-local linear, angular) | m/s², rad/s² |
//! | `x[6 + 3i .. 9 + 3i]`, leg i in stance | 3 | F_i, the foot force on the robot, world-aligned | N |
//! | `x[6 + 3i .. 9 + 3i]`, leg i in swing | 3 | μ_{j,i}, the joint rows of μ of leg i | rad/s² |
//! | `x[18]` | 1 | δ, slack of the CLF row (see [`ClfMode`]) | m/s² |
//!
//! μ is the correction of the tangent-space acceleration, ν̈ = ν̈_ff + μ with
//! ν̈_ff = ν̈_d + μ_adapt; it is μ_nom of the paper's μ = μ_nom + μ_adapt: the adaptive part −θ̂
//! is fixed during the solve and enters through ν̈_ff, while the cost and the CLF act on μ_nom
//! (with θ̂ ≈ θ the error dynamics seen by the CLF are η̇ = Dη + Gμ_nom).
//!
//! The paper's QP has μ (18), τ (12) and F (12) as variables with the full-body dynamics
//! M(ν̈_d + μ) + C = Σ J_iᵀF_i + Bᵀτ, the stance condition and zero swing forces as equalities.
//! Three exact eliminations shrink it from 42 variables and 36 equalities to 19 and 6, which
//! makes the dense solve about four times cheaper, without changing its solution:
//! - τ: the 12 actuated rows give τ = τ₀ + M_j μ − Σ J_{i,j}ᵀF_i explicitly
//!   (τ₀ = M_j ν̈_ff + C_j); torque limits stay exact linear inequalities in x, and τ is reported
//!   by [`joint_torques`];
//! - stance legs (feet held in place, a *hard* constraint, so the controller never plans a
//!   sliding foot): J_i(ν̈_ff + μ) + J̇_i v = 0 with J_i = [J_{i,b} J_{i,leg}] gives the leg's joint
//!   accelerations μ_{j,i} = K_i μ_b + k_i with K_i = −J_{i,leg}⁻¹J_{i,b} and
//!   k_i = −J_{i,leg}⁻¹(J_i ν̈_ff + J̇_i v) (J_{i,leg} is the leg's 3 x 3 block, invertible away
//!   from a straight knee; a singular stance leg is reported, see [`Reduction::singular_leg`]);
//! - swing legs: F_i = 0, so their slot carries their joint accelerations instead.
//!
//! The QP is built in this form, which reads like the paper; before the solve a fourth exact
//! elimination solves its six equalities for μ_b ([`crate::elimination`]), so the solver is
//! given 13 variables and no equality.
//!
//! Every quantity that is linear in (μ, F) is built as a row over the full (μ, F) and mapped to x
//! by [`Reduction::reduce`], so each `formulate_*` reads like the paper's equation.
//!
//! # Equalities (ME = 6)
//!
//! | rows | requirement |
//! |---|---|
//! | 0..6 | floating-base rows of the dynamics: M_b(ν̈_ff + μ) + C_b = Σ_stance J_{i,b}ᵀF_i |
//!
//! # Inequalities (MI = 50; unused rows have d = −∞)
//!
//! | rows | requirement |
//! |---|---|
//! | 2j, 2j + 1 (j < 12) | torque limits −τ_max,j ≤ τ_j ≤ τ_max,j |
//! | 24 + 6i .. 30 + 6i | stance leg i: inscribed friction pyramid \|f_x\|, \|f_y\| ≤ (μ_friction/√2) f_z and f_min ≤ f_z ≤ f_max (world z normal: flat ground) |
//! | 48 | CLF: Ψ_clf = V̇ + λV ≤ δ, scaled by 1/(norm of its row in x) |
//! | 49 | δ ≥ 0 |
//!
//! # Cost
//!
//! ```text
//! μᵀW_μμ + Σ_stance (F_i − F_opt,i)ᵀW_F(F_i − F_opt,i) + Σ_swing ‖J_i(ν̈_ff + μ) + J̇_i v − a_cmd,i‖²_{W_p} + ρ₁δ + ρ₂δ²
//! ```
//!
//! where a_cmd,i = a_foot_d + K_p(p_foot_d − p_i) + K_d(v_foot_d − v_i). The paper's foothold
//! term ‖p_f − p_proj‖ is pursued at the acceleration level this way: the swing trajectory
//! (p_foot_d, v_foot_d, a_foot_d) from the planner ends at the projected safe foothold p_proj,
//! and a position error cannot be weighted directly in an acceleration-level QP.
#![allow(non_snake_case)]
// Index loops follow the row/column notation of the QP matrices.
#![allow(clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector, Vector3};
use quad_model::Data;

use crate::qp::QpProblem;
use crate::settings::{ClfMode, NV, WbcSettings};

/// Legs of the model (the one definition is `quad_model`'s; re-exported for the layout below).
pub use quad_model::N_LEGS;
/// Actuated joints of the model (`quad_model`'s), one torque-limit pair each.
pub use quad_model::NJ;

// The layout below is derived from the model's sizes, so it cannot drift from them: 19
// variables, 6 equalities, 50 inequalities for the Unitree quadrupeds.

/// Number of decision variables.
pub const N_X: usize = X_SLACK + 1;
/// Number of equality rows.
pub const N_EQ: usize = 6;
/// Number of inequality rows.
pub const N_IN: usize = ROW_SLACK + 1;
/// Offset of μ_b in x.
pub const X_BASE: usize = 0;
/// Offset of the first leg slot in x (leg i at `X_LEG + 3 i`).
pub const X_LEG: usize = 6;
/// Index of the CLF slack δ in x.
pub const X_SLACK: usize = X_LEG + 3 * N_LEGS;
/// First friction row (after a lower and an upper torque limit per joint).
pub const ROW_FRICTION: usize = 2 * NJ;
/// CLF row (after six friction-pyramid and normal-force rows per leg).
pub const ROW_CLF: usize = ROW_FRICTION + 6 * N_LEGS;
/// Slack sign row.
pub const ROW_SLACK: usize = ROW_CLF + 1;
/// Number of η coordinates.
pub const N_ETA: usize = 2 * NV;

/// The WBC QP type.
pub type WbcQp = QpProblem<N_X, N_EQ, N_IN>;
/// A row over the decision vector x.
pub type ReducedRow = SVector<f64, N_X>;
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

impl<'a> RigidBodyTerms<'a> {
    /// The terms a model's `Data` holds after `quad_model::compute_all_terms`.
    pub fn of(data: &'a Data) -> Self {
        RigidBodyTerms {
            mass_matrix: &data.m,
            nle: &data.nle,
            foot_jacobian: &data.foot_jacobian,
            foot_bias_acceleration: &data.foot_bias_acceleration,
            foot_position: &data.foot_position,
            foot_velocity: &data.foot_velocity,
        }
    }
}

/// What the QP is asked to track this tick (a subset of [`crate::WbcReference`]).
#[derive(Clone, Copy, Debug)]
pub struct TaskTargets<'a> {
    /// ν̈_ff = ν̈_d + μ_adapt: the acceleration the dynamics and contact rows are built around.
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

/// A block-diagonal P given by its 2 × 2 block per coordinate k, (p_ee, p_ed, p_dd) =
/// (P[k, k], P[k, n + k], P[n + k, n + k]), zero elsewhere: the form of the controller's P
/// ([`crate::lyapunov::lyapunov_diagonal`]).
pub type PBlocks = [(f64, f64, f64); NV];

/// The blocks of a P whose only non-zero entries are those of [`PBlocks`].
pub fn p_blocks(p_mat: &PMatrix) -> PBlocks {
    core::array::from_fn(|k| (p_mat[(k, k)], p_mat[(k, NV + k)], p_mat[(NV + k, NV + k)]))
}

/// Pη for a block-diagonal P: two products per row instead of 36 (why: Pη is formed twice a
/// tick, and the 36 × 36 P is 10 kB the tick would otherwise pull through the cache). The
/// same values as the dense product, whose other terms are exact zeros.
pub fn p_blocks_times(p_blocks: &PBlocks, eta: &EtaVector) -> EtaVector {
    EtaVector::from_fn(|r, _| {
        let k = r % NV;
        let (p_ee, p_ed, p_dd) = p_blocks[k];
        if r < NV {
            p_ee * eta[k] + p_ed * eta[NV + k]
        } else {
            p_ed * eta[k] + p_dd * eta[NV + k]
        }
    })
}

impl ClfTerms {
    /// Evaluates the CLF at η.
    pub fn new(p_mat: &PMatrix, eta: &EtaVector) -> Self {
        Self::from_p_eta(eta, &(p_mat * eta))
    }

    /// [`ClfTerms::new`] for a block-diagonal P given by its blocks.
    pub fn from_blocks(p_blocks: &PBlocks, eta: &EtaVector) -> Self {
        Self::from_p_eta(eta, &p_blocks_times(p_blocks, eta))
    }

    fn from_p_eta(eta: &EtaVector, p_eta: &EtaVector) -> Self {
        let v = eta.dot(p_eta);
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

/// The eliminations that map the paper's (μ, τ, F) onto x (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reduction {
    /// Stance (true) or swing per leg.
    pub contact: [bool; N_LEGS],
    /// K_i = −J_{i,leg}⁻¹J_{i,b} of stance legs (zero for swing legs).
    pub k_mat: [SMatrix<f64, 3, 6>; N_LEGS],
    /// k_i = −J_{i,leg}⁻¹(J_i ν̈_ff + J̇_i v) of stance legs.
    pub k_vec: [Vector3<f64>; N_LEGS],
    /// τ₀ = M_j ν̈_ff + C_j, the torques at μ = 0, F = 0.
    pub tau0: [f64; NJ],
    /// A stance leg whose 3 x 3 Jacobian block is (numerically) singular: then no QP is built.
    pub singular_leg: Option<usize>,
}

impl Default for Reduction {
    fn default() -> Self {
        Self {
            contact: [true; N_LEGS],
            k_mat: [SMatrix::zeros(); N_LEGS],
            k_vec: [Vector3::zeros(); N_LEGS],
            tau0: [0.0; NJ],
            singular_leg: None,
        }
    }
}

impl Reduction {
    /// Maps the linear function a_μᵀμ + b_Fᵀ F + c over the full (μ, F) onto x: returns the row r
    /// and constant c' with a_μᵀμ + b_Fᵀ F + c = rᵀx + c'.
    pub fn reduce(&self, a_mu: &[f64; NV], b_f: &[f64; 3 * N_LEGS], c: f64) -> (ReducedRow, f64) {
        self.reduce_entries(|k| a_mu[k], |k| b_f[k], c)
    }

    /// [`Reduction::reduce`] with the entries a_μ[k], b_F[k] read through functions, so a row of
    /// M or of a Jacobian is reduced in place instead of being copied into arrays first.
    fn reduce_entries(
        &self,
        a_mu: impl Fn(usize) -> f64,
        b_f: impl Fn(usize) -> f64,
        c: f64,
    ) -> (ReducedRow, f64) {
        let mut row = ReducedRow::zeros();
        let mut constant = c;
        for k in 0..6 {
            row[X_BASE + k] = a_mu(k);
        }
        for i in 0..N_LEGS {
            let slot = X_LEG + 3 * i;
            if self.contact[i] {
                for a in 0..3 {
                    let al = a_mu(6 + 3 * i + a);
                    if al != 0.0 {
                        for k in 0..6 {
                            row[X_BASE + k] += al * self.k_mat[i][(a, k)];
                        }
                        constant += al * self.k_vec[i][a];
                    }
                    row[slot + a] = b_f(3 * i + a);
                }
            } else {
                for a in 0..3 {
                    row[slot + a] = a_mu(6 + 3 * i + a);
                }
            }
        }
        (row, constant)
    }

    /// μ over all 18 coordinates from x.
    pub fn full_mu(&self, x: &SVector<f64, N_X>) -> SVector<f64, NV> {
        let mut mu = SVector::<f64, NV>::zeros();
        let mu_b: SVector<f64, 6> = x.fixed_rows::<6>(X_BASE).into_owned();
        mu.fixed_rows_mut::<6>(0).copy_from(&mu_b);
        for i in 0..N_LEGS {
            let mj = if self.contact[i] {
                self.k_mat[i] * mu_b + self.k_vec[i]
            } else {
                x.fixed_rows::<3>(X_LEG + 3 * i).into_owned()
            };
            mu.fixed_rows_mut::<3>(6 + 3 * i).copy_from(&mj);
        }
        mu
    }

    /// Foot forces from x (zero for swing legs).
    pub fn full_forces(&self, x: &SVector<f64, N_X>) -> [Vector3<f64>; N_LEGS] {
        core::array::from_fn(|i| {
            if self.contact[i] {
                x.fixed_rows::<3>(X_LEG + 3 * i).into_owned()
            } else {
                Vector3::zeros()
            }
        })
    }
}

/// Adds w·(rᵀx + c)² to the cost (H += 2w rrᵀ, g += 2wc r), skipping the zero entries of r.
fn add_squared(qp: &mut WbcQp, row: &ReducedRow, c: f64, w: f64) {
    let w2 = 2.0 * w;
    // Most rows touch only a few of the 19 slots (μ_b and one leg): gather the nonzero ones
    // once, so the rank-one update costs nnz² instead of 19² tests. Same additions, same order.
    let mut nz = [0usize; N_X];
    let mut n_nz = 0;
    for (k, r) in row.iter().enumerate() {
        if *r != 0.0 {
            nz[n_nz] = k;
            n_nz += 1;
        }
    }
    let nz = &nz[..n_nz];
    let h = qp.h.as_mut_slice();
    for &i in nz {
        let ri = row[i];
        for &j in nz {
            // Column-major: (i, j) is at j·N_X + i.
            h[j * N_X + i] += w2 * ri * row[j];
        }
        qp.g[i] += w2 * c * ri;
    }
}

fn mass_row(terms: &RigidBodyTerms, r: usize) -> [f64; NV] {
    core::array::from_fn(|k| terms.mass_matrix[(r, k)])
}

/// Row r of Σ J_iᵀF_i over the full F, negated (the dynamics move it to the left-hand side).
fn minus_jacobian_column(terms: &RigidBodyTerms, r: usize) -> [f64; 3 * N_LEGS] {
    core::array::from_fn(|k| -terms.foot_jacobian[k / 3][(k % 3, r)])
}

/// Resets `qp` to the empty problem of this layout (all inequalities disabled).
pub fn formulate_clear(qp: &mut WbcQp) {
    // Slice fills become memsets; nalgebra's element-wise `fill` walks a strided iterator and
    // costs several microseconds per tick on these ~12 KB.
    qp.h.as_mut_slice().fill(0.0);
    qp.g.as_mut_slice().fill(0.0);
    qp.a_eq.as_mut_slice().fill(0.0);
    qp.b_eq.as_mut_slice().fill(0.0);
    qp.c_in.as_mut_slice().fill(0.0);
    qp.d_in.as_mut_slice().fill(f64::NEG_INFINITY);
}

/// Contact: a stance foot does not accelerate, J_i(ν̈_ff + μ) + J̇_i v = 0, which fixes the leg's
/// joint accelerations (K_i, k_i); a swing foot exerts no force. Also τ₀.
pub fn formulate_contact(terms: &RigidBodyTerms, targets: &TaskTargets) -> Reduction {
    let mut red = Reduction {
        contact: *targets.contact,
        ..Reduction::default()
    };
    for i in 0..N_LEGS {
        if !targets.contact[i] {
            continue;
        }
        let j = &terms.foot_jacobian[i];
        let j_leg: nalgebra::Matrix3<f64> = j.fixed_view::<3, 3>(0, 6 + 3 * i).into_owned();
        let scale = j_leg.amax();
        let det = j_leg.determinant();
        let inv = if scale > 0.0 && det.abs() > 1e-6 * scale * scale * scale {
            j_leg.try_inverse()
        } else {
            None
        };
        let Some(inv) = inv else {
            red.singular_leg = Some(i);
            continue;
        };
        let j_base: SMatrix<f64, 3, 6> = j.fixed_view::<3, 6>(0, 0).into_owned();
        red.k_mat[i] = -(inv * j_base);
        red.k_vec[i] = -(inv * (j * targets.vdot_feedforward + terms.foot_bias_acceleration[i]));
    }
    red.tau0 = core::array::from_fn(|jnt| {
        let r = 6 + jnt;
        let mut s = terms.nle[r];
        for k in 0..NV {
            s += terms.mass_matrix[(r, k)] * targets.vdot_feedforward[k];
        }
        s
    });
    red
}

/// Cost μᵀW_μμ (minimal correction of the planned acceleration), over all 18 rows of μ; a
/// swing leg's joint rows weigh `w_mu_swing` instead of `w_mu` (see [`WbcSettings::w_mu_swing`]).
pub fn formulate_mu_cost(qp: &mut WbcQp, settings: &WbcSettings, red: &Reduction) {
    // μ_k in x is a unit row (base rows, swing joints) or, for a stance joint, row a of K_i on
    // μ_b plus k_i[a]. Those rows are added directly instead of through `reduce` and
    // `add_squared`, and each entry of the 6 × 6 base block is summed in a register over the
    // stance rows (36 independent sums instead of 432 read-modify-writes of H in memory). Each
    // entry gets the same products in the same order (k ascending) as with one rank-one update
    // per row, so H and g are bit-identical to those updates. Products with a zero entry of K_i
    // are added rather than skipped: for finite K_i they are ±0, and an entry that starts at +0
    // (after `formulate_clear`) or a positive weight is not changed by adding ±0.
    let h = qp.h.as_mut_slice();
    for k in 0..6 {
        h[(X_BASE + k) * N_X + X_BASE + k] += 2.0 * settings.w_mu[k];
    }
    // The stance joints' rows: weight 2w_μ,k, row a of K_i, constant k_i[a].
    let mut weight = [0.0; NV - 6];
    let mut k_row = [[0.0; 6]; NV - 6];
    let mut k_const = [0.0; NV - 6];
    let mut n_rows = 0;
    for k in 6..NV {
        let (i, a) = ((k - 6) / 3, (k - 6) % 3);
        if red.contact[i] {
            weight[n_rows] = 2.0 * settings.w_mu[k];
            k_row[n_rows] = core::array::from_fn(|p| red.k_mat[i][(a, p)]);
            k_const[n_rows] = red.k_vec[i][a];
            n_rows += 1;
        } else {
            // A swing leg's joint: a unit row on its slot.
            let s = X_LEG + 3 * i + a;
            h[s * N_X + s] += 2.0 * settings.w_mu_swing;
        }
    }
    for q in 0..6 {
        for p in 0..6 {
            let entry = &mut h[(X_BASE + q) * N_X + X_BASE + p];
            let mut s = *entry;
            for n in 0..n_rows {
                s += weight[n] * k_row[n][p] * k_row[n][q];
            }
            *entry = s;
        }
    }
    for p in 0..6 {
        let mut s = qp.g[X_BASE + p];
        for n in 0..n_rows {
            s += weight[n] * k_const[n] * k_row[n][p];
        }
        qp.g[X_BASE + p] = s;
    }
}

/// Cost (F − F_opt)ᵀW_F(F − F_opt) of the stance feet (stay close to the planner's forces).
pub fn formulate_force_cost(
    qp: &mut WbcQp,
    settings: &WbcSettings,
    targets: &TaskTargets,
    red: &Reduction,
) {
    for i in 0..N_LEGS {
        if !red.contact[i] {
            continue;
        }
        for a in 0..3 {
            let k = X_LEG + 3 * i + a;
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
    red: &Reduction,
) {
    let zero_f = [0.0; 3 * N_LEGS];
    for i in 0..N_LEGS {
        if red.contact[i] {
            continue;
        }
        let j = &terms.foot_jacobian[i];
        let a_cmd = targets.a_foot_d[i]
            + (targets.p_foot_d[i] - terms.foot_position[i]) * settings.foot_kp
            + (targets.v_foot_d[i] - terms.foot_velocity[i]) * settings.foot_kd;
        let c = j * targets.vdot_feedforward + terms.foot_bias_acceleration[i] - a_cmd;
        for a in 0..3 {
            let row_mu: [f64; NV] = core::array::from_fn(|k| j[(a, k)]);
            let (row, c0) = red.reduce(&row_mu, &zero_f, c[a]);
            add_squared(qp, &row, c0, settings.w_foot);
        }
    }
}

/// Floating-base rows of M(ν̈_ff + μ) + C = Σ J_iᵀF_i + Bᵀτ (B selects the joints, so these
/// six rows carry no τ): the forces must produce the commanded base motion.
pub fn formulate_floating_base_dynamics(
    qp: &mut WbcQp,
    terms: &RigidBodyTerms,
    targets: &TaskTargets,
    red: &Reduction,
) {
    for r in 0..6 {
        let a = mass_row(terms, r);
        let b = minus_jacobian_column(terms, r);
        let mut c = terms.nle[r];
        for k in 0..NV {
            c += a[k] * targets.vdot_feedforward[k];
        }
        let (row, c0) = red.reduce(&a, &b, c);
        qp.a_eq.set_column(r, &row);
        qp.b_eq[r] = -c0;
    }
}

/// Torque limits −τ_max ≤ τ ≤ τ_max on τ = τ₀ + M_j μ − Σ J_{i,j}ᵀF_i.
pub fn formulate_torque_limits(
    qp: &mut WbcQp,
    terms: &RigidBodyTerms,
    red: &Reduction,
    tau_max: &[f64; NJ],
) {
    // Row r of M and of −Σ J_iᵀF_i are reduced in place (12 rows a tick) and written into C
    // directly: the same entries as `reduce` of the copied rows, without the copies.
    let c_in = qp.c_in.as_mut_slice();
    for jnt in 0..NJ {
        let r = 6 + jnt;
        let (row, c0) = red.reduce_entries(
            |k| terms.mass_matrix[(r, k)],
            |k| -terms.foot_jacobian[k / 3][(k % 3, r)],
            red.tau0[jnt],
        );
        let (up, lo) = (2 * jnt, 2 * jnt + 1);
        // τ = rᵀx + c₀: τ ≤ τ_max ⇔ −rᵀx ≥ c₀ − τ_max; τ ≥ −τ_max ⇔ rᵀx ≥ −τ_max − c₀.
        for k in 0..N_X {
            c_in[up * N_X + k] = -row[k];
            c_in[lo * N_X + k] = row[k];
        }
        qp.d_in[up] = c0 - tau_max[jnt];
        qp.d_in[lo] = -tau_max[jnt] - c0;
    }
}

/// Friction pyramid (inscribed in the cone of coefficient μ_friction) and normal-force bounds
/// for each stance foot; swing rows stay disabled (their force is zero by construction).
pub fn formulate_friction_cone(qp: &mut WbcQp, settings: &WbcSettings, red: &Reduction) {
    let mu_p = settings.friction / core::f64::consts::SQRT_2;
    for i in 0..N_LEGS {
        if !red.contact[i] {
            continue;
        }
        let (fx, fy, fz) = (X_LEG + 3 * i, X_LEG + 3 * i + 1, X_LEG + 3 * i + 2);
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

/// CLF row Ψ_clf = ηᵀ(PD + DᵀP)η + 2ηᵀPGμ + λV ≤ δ, divided by the norm of its row in x so
/// that δ is an acceleration and its penalty does not depend on the size of η; plus δ's own
/// row and cost.
pub fn formulate_clf(
    qp: &mut WbcQp,
    settings: &WbcSettings,
    clf: &ClfTerms,
    lambda: f64,
    red: &Reduction,
) {
    let (linear, quadratic, slack_coefficient) = match settings.clf_mode {
        ClfMode::Soft { linear, quadratic } => (linear, quadratic, 1.0),
        // δ still exists (the layout is fixed) but is decoupled from every row: δ = 0.
        ClfMode::Hard | ClfMode::Off => (0.0, 1.0, 0.0),
    };
    qp.h[(X_SLACK, X_SLACK)] += 2.0 * quadratic;
    qp.g[X_SLACK] += linear;
    if settings.clf_mode == ClfMode::Off {
        return;
    }
    let a: [f64; NV] = core::array::from_fn(|k| 2.0 * clf.gt_p_eta[k]);
    let (row, c0) = red.reduce(&a, &[0.0; 3 * N_LEGS], clf.drift + lambda * clf.v);
    let scale = row.norm();
    if scale.is_nan() || scale <= 1e-12 {
        // Ψ does not depend on x: the row is δ ≥ Ψ (or nothing when it holds anyway).
        qp.c_in[(X_SLACK, ROW_CLF)] = slack_coefficient;
        qp.d_in[ROW_CLF] = if slack_coefficient == 0.0 && c0 <= 0.0 {
            f64::NEG_INFINITY
        } else {
            c0
        };
    } else {
        // −rᵀx/s + δ ≥ c₀/s.
        qp.c_in.set_column(ROW_CLF, &(-row / scale));
        qp.c_in[(X_SLACK, ROW_CLF)] = slack_coefficient;
        qp.d_in[ROW_CLF] = c0 / scale;
    }
    if slack_coefficient != 0.0 {
        qp.c_in[(X_SLACK, ROW_SLACK)] = 1.0;
        qp.d_in[ROW_SLACK] = 0.0;
    }
}

/// τ = τ₀ + M_j μ − Σ J_{i,j}ᵀF_i from a solution x.
pub fn joint_torques(terms: &RigidBodyTerms, red: &Reduction, x: &SVector<f64, N_X>) -> [f64; NJ] {
    let mu = red.full_mu(x);
    let forces = red.full_forces(x);
    core::array::from_fn(|jnt| {
        let r = 6 + jnt;
        let mut s = red.tau0[jnt];
        for k in 0..NV {
            s += terms.mass_matrix[(r, k)] * mu[k];
        }
        for (i, f) in forces.iter().enumerate() {
            for a in 0..3 {
                s -= terms.foot_jacobian[i][(a, r)] * f[a];
            }
        }
        s
    })
}

/// The whole QP for one state, in the order of the tables above. When a stance leg is singular
/// (`Reduction::singular_leg`), the QP is left empty and must not be solved.
pub fn formulate_wbc(
    qp: &mut WbcQp,
    settings: &WbcSettings,
    terms: &RigidBodyTerms,
    targets: &TaskTargets,
    clf: &ClfTerms,
    lambda: f64,
    tau_max: &[f64; NJ],
) -> Reduction {
    formulate_clear(qp);
    let red = formulate_contact(terms, targets);
    if red.singular_leg.is_some() {
        return red;
    }
    formulate_mu_cost(qp, settings, &red);
    formulate_force_cost(qp, settings, targets, &red);
    formulate_swing_foot_task(qp, settings, terms, targets, &red);
    formulate_floating_base_dynamics(qp, terms, targets, &red);
    formulate_torque_limits(qp, terms, &red, tau_max);
    formulate_friction_cone(qp, settings, &red);
    formulate_clf(qp, settings, clf, lambda, &red);
    red
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lyapunov::lyapunov_diagonal;

    #[test]
    fn the_block_product_equals_the_dense_one_bit_for_bit() {
        let s = WbcSettings::default();
        let p = lyapunov_diagonal::<N_ETA>(&s.k_p, &s.k_d, &s.q_l_pos, &s.q_l_vel).unwrap();
        let blocks = p_blocks(&p);
        // A deterministic spread of signs and magnitudes (zeros included: swing-leg rows).
        let eta = EtaVector::from_fn(|r, _| {
            if r % 7 == 3 {
                0.0
            } else {
                libm::sin(1.7 * r as f64 + 0.3) * 10f64.powi(r as i32 % 5 - 2)
            }
        });
        assert_eq!(p_blocks_times(&blocks, &eta), p * eta);
        assert_eq!(
            ClfTerms::from_blocks(&blocks, &eta),
            ClfTerms::new(&p, &eta)
        );
        for k in 0..6 {
            let dense = p.row(NV + k).transpose().dot(&eta);
            assert_eq!(p_blocks_times(&blocks, &eta)[NV + k], dense);
        }
    }
}
