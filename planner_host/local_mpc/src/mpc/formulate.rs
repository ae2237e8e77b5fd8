//! The QP of one real-time iteration, one `formulate_*` function per physical requirement.
//!
//! Decision vector of stage k: the increments `δx_k` (24, [`crate::layout`]: `p, Θ, v, ω, q_j`)
//! and, before the terminal node, `δu_k` (12: per leg a ground force where the interval's mode
//! is stance, the joint velocities where it is swing). Every bound and row is written for the
//! increments at the guess `(x̄_k, ū_k)`, so it holds `lb − g(x̄, ū) ≤ G δ ≤ ub − g(x̄, ū)`.
//!
//! General rows of stage k, per leg `i` (block of [`rows_per_leg`] rows): the friction pyramid
//! ([`FRICTION_ROWS`] rows), the swing foot's height band (one row), the touchdown region's
//! half-planes (`H` rows). A row a node does not use keeps infinite bounds, so the shapes never
//! change from one update to the next.

use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use ocp_qp::{INF, Stage};
use quad_model::N_LEGS;

use super::{LocalMpc, LocalMpcSettings, foot_position_jacobian};
use crate::contact::{ContactPlan, Touchdown};
use crate::dynamics::{
    GRAVITY, IntervalModel, LegKinematics, ReducedInput, StateVector, linearize,
};
use crate::layout::{NX, P, QJ, TH, V, W};
use crate::target::RobotTarget;

/// Rows of the friction pyramid per stance leg.
pub(super) const FRICTION_ROWS: usize = 4;

/// General rows per leg: the friction pyramid, the swing height band, `max_half_planes`
/// touchdown half-planes.
pub(super) fn rows_per_leg(max_half_planes: usize) -> usize {
    FRICTION_ROWS + 1 + max_half_planes
}

/// Most half-planes of a touchdown region that are ranked for the QP's `H` rows.
const RANKED_HALF_PLANES: usize = 16;

impl LocalMpc {
    /// Linearizes at the guess and writes every stage of the QP. Returns the largest defect.
    pub(super) fn build_qp(&mut self, contacts: &ContactPlan) -> f64 {
        let s = &self.settings;
        let n = s.intervals;
        let rows_per_leg = rows_per_leg(s.max_half_planes);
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
            if !terminal {
                let model = IntervalModel {
                    params: &self.params,
                    contact: self.modes[k],
                    dt_s: dt,
                };
                let gap = formulate_dynamics(
                    stage,
                    &model,
                    &x,
                    &self.us[k],
                    &self.kin[k],
                    &self.xs[k + 1],
                );
                defect = defect.max(gap);
            }
            formulate_tracking_cost(
                stage,
                s,
                &x,
                &self.targets[k],
                &self.q_j_nominal,
                cost_scale,
            );
            if !terminal {
                formulate_inputs(
                    stage,
                    s,
                    &self.modes[k],
                    &self.us[k],
                    dt,
                    weight,
                    &self.dq_max,
                );
            }
            formulate_joint_limits(stage, &x, k, &self.q_min, &self.q_max);
            stage.C.fill(0.0);
            stage.D.fill(0.0);
            stage.lg.fill(-INF);
            stage.ug.fill(INF);
            for leg in 0..N_LEGS {
                let r0 = leg * rows_per_leg;
                if !terminal && self.modes[k][leg] {
                    let f = self.us[k].fixed_rows::<3>(3 * leg).into_owned();
                    formulate_friction(stage, r0, leg, &f, s.mu);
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
                let p_ref = if touchdown {
                    swing.touchdown.p_proj
                } else {
                    swing
                        .path
                        .position(t_k.clamp(swing.liftoff_s, swing.touchdown_s))
                };
                formulate_swing_foot(stage, s, r0, &p_foot, &jf, &p_ref);
                if touchdown {
                    let jxy = jf.fixed_rows::<2>(0).into_owned();
                    formulate_foothold(
                        stage,
                        r0,
                        s.max_half_planes,
                        &swing.touchdown,
                        &p_foot,
                        &jxy,
                    );
                }
            }
        }
        defect
    }
}

/// The multiple-shooting dynamics `δx_{k+1} = A δx_k + B δu_k + (Φ(x̄_k, ū_k) − x̄_{k+1})`,
/// linearized at the guess. Returns the largest component of the gap.
fn formulate_dynamics(
    stage: &mut Stage,
    model: &IntervalModel<'_>,
    x: &StateVector,
    u: &ReducedInput,
    kin: &LegKinematics,
    x_next: &StateVector,
) -> f64 {
    let lin = linearize(model, x, u, kin);
    stage.A.copy_from(&lin.a);
    stage.B.copy_from(&lin.b);
    let gap = lin.x_next - x_next;
    stage.b.copy_from(&gap);
    inf_norm(&gap)
}

/// The state cost: the base's deviation from the robot's target and the joints' from the
/// nominal posture, weighted per second of the interval (`cost_scale`, the terminal weight's
/// seconds at the last node). Overwrites `Q` and `q`, to which the swing-foot term adds.
fn formulate_tracking_cost(
    stage: &mut Stage,
    s: &LocalMpcSettings,
    x: &StateVector,
    tg: &RobotTarget,
    q_j_nominal: &SVector<f64, 12>,
    cost_scale: f64,
) {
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
        .copy_from(&(x.fixed_rows::<12>(QJ) - q_j_nominal));
    stage.Q.fill(0.0);
    for i in 0..NX {
        let w = if i < QJ { s.w_base[i] } else { s.w_joint } * cost_scale;
        stage.Q[(i, i)] = w;
        stage.q[i] = w * err[i];
    }
}

/// The input slots of one interval: a stance leg's force pulled to an even share of the weight
/// with its normal component boxed, a swing leg's joint velocities regularized and boxed by the
/// joint speed limits.
fn formulate_inputs(
    stage: &mut Stage,
    s: &LocalMpcSettings,
    mode: &[bool; N_LEGS],
    u_guess: &ReducedInput,
    dt: f64,
    weight: f64,
    dq_max: &[f64; 12],
) {
    let n_stance = mode.iter().filter(|c| **c).count().max(1) as f64;
    stage.R.fill(0.0);
    stage.S.fill(0.0);
    for leg in 0..N_LEGS {
        for c in 0..3 {
            let i = 3 * leg + c;
            let u = u_guess[i];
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
                stage.lbu[i] = -dq_max[i] - u;
                stage.ubu[i] = dq_max[i] - u;
            }
        }
    }
}

/// The joint limits as state bounds (stage 0 is pinned to the measurement, so it has none).
fn formulate_joint_limits(
    stage: &mut Stage,
    x: &StateVector,
    k: usize,
    q_min: &[f64; 12],
    q_max: &[f64; 12],
) {
    for i in 0..NX {
        if i >= QJ && k > 0 {
            stage.lbx[i] = q_min[i - QJ] - x[i];
            stage.ubx[i] = q_max[i - QJ] - x[i];
        } else {
            stage.lbx[i] = -INF;
            stage.ubx[i] = INF;
        }
    }
}

/// The friction pyramid `|F_x|, |F_y| ≤ (μ/√2) F_z` of stance leg `leg` at the force guess `f`,
/// in the rows `r0..r0 + FRICTION_ROWS`: inscribed in the cone of coefficient `μ`, the same
/// pyramid as the whole-body controller's (`mra_wbc::formulation`).
///
/// Why inscribed: with the circumscribed `|F_x| ≤ μ F_z` the plan asked for up to √2 times the
/// horizontal force the WBC may apply. On a Go1 walking at 0.3 m/s the plan braked at up to
/// 5 m/s² with the rear feet unloaded; the WBC could apply about a third of that, the base ran
/// ahead of every plan, and each new plan braked harder.
fn formulate_friction(stage: &mut Stage, r0: usize, leg: usize, f: &Vector3<f64>, mu: f64) {
    let mu = mu / core::f64::consts::SQRT_2;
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
        stage.ug[r0 + j] = -a.dot(f);
    }
}

/// A swing foot (or one touching down at this node) follows `p_ref`, the swing path's point or
/// the touchdown point: its height stays in a band of ± the tolerance (a row), its x-y position
/// is pulled to the path by a Gauss-Newton cost on the foot position `p_foot` with Jacobian `jf`.
fn formulate_swing_foot(
    stage: &mut Stage,
    s: &LocalMpcSettings,
    r0: usize,
    p_foot: &Vector3<f64>,
    jf: &SMatrix<f64, 3, NX>,
    p_ref: &Vector3<f64>,
) {
    let (z_ref, xy_ref) = (p_ref[2], p_ref.xy());
    let row = r0 + FRICTION_ROWS;
    for c in 0..NX {
        stage.C[(row, c)] = jf[(2, c)];
    }
    stage.lg[row] = z_ref - p_foot[2] - s.swing_height_tolerance_m;
    stage.ug[row] = z_ref - p_foot[2] + s.swing_height_tolerance_m;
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
}

/// The foothold: at the touchdown node the foot's x-y position (`p_foot`, Jacobian `jxy`) lies
/// in the touchdown region, through the `h_max` half-planes `aᵀp ≤ b` closest to binding at the
/// planned foothold (of its first [`RANKED_HALF_PLANES`]).
fn formulate_foothold(
    stage: &mut Stage,
    r0: usize,
    h_max: usize,
    touchdown: &Touchdown,
    p_foot: &Vector3<f64>,
    jxy: &SMatrix<f64, 2, NX>,
) {
    let hp = &touchdown.half_planes;
    let mut order: [usize; RANKED_HALF_PLANES] = core::array::from_fn(|i| i);
    let count = hp.len().min(RANKED_HALF_PLANES);
    let slack = |i: usize| hp[i].1 - hp[i].0.dot(&touchdown.p_proj.xy());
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

/// Largest absolute component; ∞ when any is NaN (so a NaN gap is never hidden by `max`).
fn inf_norm<const R: usize>(v: &SVector<f64, R>) -> f64 {
    v.iter().fold(0.0, |m: f64, x| {
        if x.is_nan() {
            f64::INFINITY
        } else {
            m.max(x.abs())
        }
    })
}
