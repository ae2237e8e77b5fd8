//! The prediction model of the local MPC: floating-base dynamics with the legs' inertia neglected
//! (paper §III-B, after Grandia et al.), discretized for multiple shooting on a non-uniform grid.
//!
//! State `x = [p (world), Θ (ZYX Euler), v (world), ω (world), q_j]` (24, [`crate::layout`]).
//! The whole robot's mass `m` and its composite inertia `I_c` (about the CoM, base frame, at the
//! nominal standing posture) are lumped on the base: the moment arms of the forces are taken
//! from the CoM `p + R·c`, while the translational equation is written for the base origin `p`
//! itself (the CoM offset `c` of a Unitree robot is a few cm; the terms `ω̇ × Rc` and
//! `ω × (ω × Rc)` it would add are neglected), so
//!
//! ```text
//! v̇ = Σ F_i / m + g,   ω̇ = I_w⁻¹ (Σ (p_foot,i − p_com) × F_i − ω × I_w ω),   I_w = R I_c Rᵀ
//! ṗ = v,   Θ̇ = E(Θ)⁻¹ ω,   q̇_j = u_q
//! ```
//!
//! The QP input is *reduced* to 12 numbers, three per leg: a stance leg's slot holds its ground
//! reaction force `F_i` (world), a swing leg's slot its joint velocities `q̇_i`. The other half of
//! `u_r = [F, q̇_j]` is eliminated exactly: a swing leg's force is zero, and a stance leg's joint
//! velocities follow from "stance foot stationary", `v + ω × (R h_i) + R J_i q̇_i = 0`, solved for
//! `q̇_i` with the leg Jacobian (exact up to the damping of its inverse, see [`LegKinematics`]:
//! the residual foot velocity is about `damping² / σ_min(J_i)²` of the base's, ~1e-4 with the
//! default 1 mm for a bent leg). That halves the input dimension and removes 12 equality rows per
//! stage, which is what makes a 24-state, 3 s horizon fit the 5 ms budget.
//!
//! Discretization over `dt` with the input held: `p` and `v` integrate the constant acceleration
//! exactly, `ω` by explicit Euler, `Θ` and the stance legs' joints with the midpoint velocity (so a
//! stance foot's drift over a long interval is second order). Jacobians are central finite
//! differences of this cheap map (a few hundred flops per evaluation) with respect to the base
//! state, the inputs and the feet's base-frame positions; the latter are chained with the leg
//! Jacobians `∂h_i/∂q_i` from the robot model. The dependence of the leg Jacobian itself on `q_j`
//! is left out of the linearization (an inexact Newton step; the defects stay exact, so the SQP
//! fixed point is unchanged).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use quad_model::N_LEGS;

use crate::layout::{NU, NX, P, QJ, TH, V, W};
use crate::rotation::{omega_world_to_euler_rate, rotation_zyx};

/// Gravity in the world frame, m/s².
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// The MPC's 24-vector state.
pub type StateVector = SVector<f64, NX>;
/// The QP's reduced 12-vector input (per leg: force if in stance, joint velocity if in swing).
pub type ReducedInput = SVector<f64, NU>;

/// Lumped rigid-body parameters of the robot for the prediction model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBodyParams {
    /// Total mass `m`, kg.
    pub mass_kg: f64,
    /// CoM `c` in the base frame (relative to the base origin), m.
    pub com_base: Vector3<f64>,
    /// Composite rotational inertia about the CoM, base frame, kg·m².
    pub inertia_base: Matrix3<f64>,
    /// Its inverse.
    pub inertia_base_inv: Matrix3<f64>,
}

impl RigidBodyParams {
    /// Parameters from mass, CoM and inertia; `None` if the inertia is not positive definite.
    pub fn new(mass_kg: f64, com_base: Vector3<f64>, inertia_base: Matrix3<f64>) -> Option<Self> {
        if !(mass_kg > 0.0 && mass_kg.is_finite()) {
            return None;
        }
        let sym = 0.5 * (inertia_base + inertia_base.transpose());
        sym.cholesky()?;
        Some(Self {
            mass_kg,
            com_base,
            inertia_base: sym,
            inertia_base_inv: sym.try_inverse()?,
        })
    }
}

/// The legs' kinematics at one configuration, in the base frame (base at the origin, level).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegKinematics {
    /// `h_i`: foot contact point relative to the base origin, base frame, m.
    pub h: [Vector3<f64>; N_LEGS],
    /// `J_i = ∂h_i/∂q_i` (3×3, columns hip, thigh, calf).
    pub jac: [Matrix3<f64>; N_LEGS],
    /// A (damped near singular postures) inverse of `J_i`.
    pub jac_inv: [Matrix3<f64>; N_LEGS],
}

impl LegKinematics {
    /// Builds the inverses (damped least squares with `damping²` added to `J Jᵀ` so a straight
    /// leg yields bounded joint velocities instead of a failure).
    pub fn new(h: [Vector3<f64>; N_LEGS], jac: [Matrix3<f64>; N_LEGS], damping: f64) -> Self {
        let jac_inv = core::array::from_fn(|i| {
            let j = jac[i];
            let jjt = j * j.transpose() + Matrix3::identity() * (damping * damping);
            match jjt.try_inverse() {
                Some(inv) => j.transpose() * inv,
                None => Matrix3::zeros(),
            }
        });
        Self { h, jac, jac_inv }
    }
}

/// Everything one shooting interval needs besides the state and input.
#[derive(Clone, Copy, Debug)]
pub struct IntervalModel<'a> {
    /// Rigid-body parameters.
    pub params: &'a RigidBodyParams,
    /// Contact flag of each leg over the interval.
    pub contact: [bool; N_LEGS],
    /// Interval length, s.
    pub dt_s: f64,
}

/// Ground reaction forces (world) implied by a reduced input.
pub fn forces(contact: &[bool; N_LEGS], u: &ReducedInput) -> [Vector3<f64>; N_LEGS] {
    core::array::from_fn(|i| {
        if contact[i] {
            Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2])
        } else {
            Vector3::zeros()
        }
    })
}

/// What an interval's step takes from the Euler angles Θ alone: computed once per
/// linearization and shared by every finite difference that leaves Θ alone (all but 6 of the
/// 73 steps), which halves the linearization's time with the same numbers.
struct Attitude {
    /// World ← base rotation R(Θ).
    r: Matrix3<f64>,
    /// R·c, the CoM offset in the world frame, m.
    com_w: Vector3<f64>,
    /// R·I·Rᵀ and its inverse.
    inertia_w: Matrix3<f64>,
    inertia_w_inv: Matrix3<f64>,
    /// E(Θ)⁻¹: world angular velocity → Euler-angle rates.
    euler_rate: Matrix3<f64>,
}

impl Attitude {
    fn of(m: &IntervalModel<'_>, x: &StateVector) -> Self {
        let th = x.fixed_rows::<3>(TH).into_owned();
        let r = rotation_zyx(&th);
        Attitude {
            r,
            com_w: r * m.params.com_base,
            inertia_w: r * m.params.inertia_base * r.transpose(),
            inertia_w_inv: r * m.params.inertia_base_inv * r.transpose(),
            euler_rate: omega_world_to_euler_rate(&th),
        }
    }
}

/// `x_{k+1} = Φ(x_k, u_k)` with explicit foot positions `h` (base frame) and leg-Jacobian inverses,
/// `attitude` that of `x`'s Θ. Also returns the joint velocities the interval used (the full
/// `q̇_j` of `u_r`).
fn step_impl(
    m: &IntervalModel<'_>,
    x: &StateVector,
    u: &ReducedInput,
    h: &[Vector3<f64>; N_LEGS],
    jac_inv: &[Matrix3<f64>; N_LEGS],
    attitude: &Attitude,
) -> (StateVector, SVector<f64, 12>) {
    let dt = m.dt_s;
    let p = x.fixed_rows::<3>(P).into_owned();
    let th = x.fixed_rows::<3>(TH).into_owned();
    let v = x.fixed_rows::<3>(V).into_owned();
    let w = x.fixed_rows::<3>(W).into_owned();
    let r = attitude.r;
    let f = forces(&m.contact, u);
    let com_w = attitude.com_w;

    let mut f_sum = Vector3::zeros();
    let mut tau = Vector3::zeros();
    for i in 0..N_LEGS {
        f_sum += f[i];
        tau += (r * h[i] - com_w).cross(&f[i]);
    }
    let a = f_sum / m.params.mass_kg + GRAVITY;
    let (i_w, i_w_inv) = (attitude.inertia_w, attitude.inertia_w_inv);
    let alpha = i_w_inv * (tau - w.cross(&(i_w * w)));

    let v_mid = v + 0.5 * dt * a;
    let w_mid = w + 0.5 * dt * alpha;
    let mut qd = SVector::<f64, 12>::zeros();
    for i in 0..N_LEGS {
        let qd_i = if m.contact[i] {
            // Base-frame velocity of the (fixed) foot point relative to the base, negated.
            let rt = r.transpose();
            -(jac_inv[i] * (rt * v_mid + (rt * w_mid).cross(&h[i])))
        } else {
            Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2])
        };
        qd.fixed_rows_mut::<3>(3 * i).copy_from(&qd_i);
    }

    let mut xn = *x;
    xn.fixed_rows_mut::<3>(P)
        .copy_from(&(p + dt * v + 0.5 * dt * dt * a));
    xn.fixed_rows_mut::<3>(V).copy_from(&(v + dt * a));
    xn.fixed_rows_mut::<3>(W).copy_from(&(w + dt * alpha));
    xn.fixed_rows_mut::<3>(TH)
        .copy_from(&(th + dt * attitude.euler_rate * w_mid));
    let q_next = x.fixed_rows::<12>(QJ) + dt * qd;
    xn.fixed_rows_mut::<12>(QJ).copy_from(&q_next);
    (xn, qd)
}

/// One shooting interval: the next state and the joint velocities used (full `q̇_j`).
pub fn step(
    m: &IntervalModel<'_>,
    x: &StateVector,
    u: &ReducedInput,
    kin: &LegKinematics,
) -> (StateVector, SVector<f64, 12>) {
    step_impl(m, x, u, &kin.h, &kin.jac_inv, &Attitude::of(m, x))
}

/// Linearization of one interval at `(x̄, ū)`: `x_{k+1} ≈ Φ̄ + A (x − x̄) + B (u − ū)`.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// `Φ(x̄, ū)`.
    pub x_next: StateVector,
    /// Joint velocities at `(x̄, ū)`.
    pub qd: SVector<f64, 12>,
    /// `∂Φ/∂x` (24×24).
    pub a: SMatrix<f64, NX, NX>,
    /// `∂Φ/∂u` (24×12).
    pub b: SMatrix<f64, NX, NU>,
}

/// Finite-difference step relative to the magnitude of the perturbed entry.
fn fd_step(value: f64) -> f64 {
    1e-6 * (1.0 + value.abs())
}

/// Linearizes one interval (central differences, see the module docs for what is neglected).
pub fn linearize(
    m: &IntervalModel<'_>,
    x: &StateVector,
    u: &ReducedInput,
    kin: &LegKinematics,
) -> Linearization {
    let attitude = Attitude::of(m, x);
    let (x_next, qd) = step_impl(m, x, u, &kin.h, &kin.jac_inv, &attitude);
    let mut a = SMatrix::<f64, NX, NX>::zeros();
    let mut b = SMatrix::<f64, NX, NU>::zeros();
    // Base state columns (p, Θ, v, ω); q_j enters only through h (below) and the identity.
    for j in 0..QJ {
        let e = fd_step(x[j]);
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += e;
        xm[j] -= e;
        let d = if (TH..TH + 3).contains(&j) {
            (step_impl(m, &xp, u, &kin.h, &kin.jac_inv, &Attitude::of(m, &xp)).0
                - step_impl(m, &xm, u, &kin.h, &kin.jac_inv, &Attitude::of(m, &xm)).0)
                / (2.0 * e)
        } else {
            (step_impl(m, &xp, u, &kin.h, &kin.jac_inv, &attitude).0
                - step_impl(m, &xm, u, &kin.h, &kin.jac_inv, &attitude).0)
                / (2.0 * e)
        };
        a.set_column(j, &d);
    }
    for j in 0..NU {
        let e = fd_step(u[j]);
        let mut up = *u;
        let mut um = *u;
        up[j] += e;
        um[j] -= e;
        let d = (step_impl(m, x, &up, &kin.h, &kin.jac_inv, &attitude).0
            - step_impl(m, x, &um, &kin.h, &kin.jac_inv, &attitude).0)
            / (2.0 * e);
        b.set_column(j, &d);
    }
    // q_j columns: identity on the joints plus the foot-position chain ∂Φ/∂h_i · J_i.
    for j in 0..12 {
        a[(QJ + j, QJ + j)] = 1.0;
    }
    for leg in 0..N_LEGS {
        let mut d_h = SMatrix::<f64, NX, 3>::zeros();
        for c in 0..3 {
            let e = fd_step(kin.h[leg][c]);
            let mut hp = kin.h;
            let mut hm = kin.h;
            hp[leg][c] += e;
            hm[leg][c] -= e;
            let d = (step_impl(m, x, u, &hp, &kin.jac_inv, &attitude).0
                - step_impl(m, x, u, &hm, &kin.jac_inv, &attitude).0)
                / (2.0 * e);
            d_h.set_column(c, &d);
        }
        let chain = d_h * kin.jac[leg];
        let mut block = a.fixed_view_mut::<NX, 3>(0, QJ + 3 * leg);
        block += chain;
    }
    Linearization { x_next, qd, a, b }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> RigidBodyParams {
        RigidBodyParams::new(
            12.0,
            Vector3::new(0.01, 0.0, -0.005),
            Matrix3::from_diagonal(&Vector3::new(0.07, 0.26, 0.3)),
        )
        .unwrap()
    }

    /// A planar 3-link-ish leg stand-in: h(q) smooth, J its exact derivative.
    fn toy_h(q: &Vector3<f64>, hip: Vector3<f64>) -> Vector3<f64> {
        let (l1, l2) = (0.21, 0.21);
        let x = -l1 * q[1].sin() - l2 * (q[1] + q[2]).sin();
        let zl = -l1 * q[1].cos() - l2 * (q[1] + q[2]).cos();
        hip + Vector3::new(
            x,
            0.08 * q[0].cos() - zl * q[0].sin(),
            zl * q[0].cos() + 0.08 * q[0].sin(),
        )
    }

    fn toy_kin(qj: &SVector<f64, 12>) -> LegKinematics {
        let hips = [
            Vector3::new(0.19, -0.05, 0.0),
            Vector3::new(0.19, 0.05, 0.0),
            Vector3::new(-0.19, -0.05, 0.0),
            Vector3::new(-0.19, 0.05, 0.0),
        ];
        let h = core::array::from_fn(|i| toy_h(&qj.fixed_rows::<3>(3 * i).into_owned(), hips[i]));
        let jac = core::array::from_fn(|i| {
            let q = qj.fixed_rows::<3>(3 * i).into_owned();
            let mut j = Matrix3::zeros();
            for c in 0..3 {
                let mut qp = q;
                let mut qm = q;
                qp[c] += 1e-6;
                qm[c] -= 1e-6;
                j.set_column(c, &((toy_h(&qp, hips[i]) - toy_h(&qm, hips[i])) / 2e-6));
            }
            j
        });
        LegKinematics::new(h, jac, 1e-3)
    }

    fn state() -> StateVector {
        let mut x = StateVector::zeros();
        x.fixed_rows_mut::<3>(P)
            .copy_from(&Vector3::new(0.1, -0.2, 0.3));
        x.fixed_rows_mut::<3>(TH)
            .copy_from(&Vector3::new(0.05, -0.1, 0.7));
        x.fixed_rows_mut::<3>(V)
            .copy_from(&Vector3::new(0.5, 0.1, -0.05));
        x.fixed_rows_mut::<3>(W)
            .copy_from(&Vector3::new(0.2, -0.3, 0.4));
        for leg in 0..N_LEGS {
            x[QJ + 3 * leg] = 0.05 * leg as f64;
            x[QJ + 3 * leg + 1] = 0.8;
            x[QJ + 3 * leg + 2] = -1.6;
        }
        x
    }

    #[test]
    fn stance_foot_stays_put_to_second_order() {
        let p = params();
        let x = state();
        let kin = toy_kin(&x.fixed_rows::<12>(QJ).into_owned());
        let u = ReducedInput::from_fn(|i, _| if i % 3 == 2 { 30.0 } else { 1.0 });
        let foot_world = |x: &StateVector, leg: usize| {
            let k = toy_kin(&x.fixed_rows::<12>(QJ).into_owned());
            x.fixed_rows::<3>(P) + rotation_zyx(&x.fixed_rows::<3>(TH).into_owned()) * k.h[leg]
        };
        let mut drift = [0.0; 2];
        for (slot, dt) in [0.02, 0.01].into_iter().enumerate() {
            let m = IntervalModel {
                params: &p,
                contact: [true; N_LEGS],
                dt_s: dt,
            };
            let (xn, _) = step(&m, &x, &u, &kin);
            drift[slot] = (foot_world(&xn, 0) - foot_world(&x, 0)).norm();
        }
        // Halving dt divides the drift by ~4 or more (no first-order slip).
        assert!(drift[1] < drift[0] / 3.0, "drift {drift:?}");
        assert!(drift[0] < 1e-3, "drift {drift:?}");
    }

    #[test]
    fn linearization_predicts_perturbed_steps() {
        let p = params();
        let x = state();
        let qj = x.fixed_rows::<12>(QJ).into_owned();
        let kin = toy_kin(&qj);
        let u = ReducedInput::from_fn(|i, _| if i % 3 == 2 { 30.0 } else { 0.5 });
        let m = IntervalModel {
            params: &p,
            contact: [true, false, false, true],
            dt_s: 0.05,
        };
        let lin = linearize(&m, &x, &u, &kin);
        let dx = StateVector::from_fn(|i, _| 1e-4 * ((i as f64) * 0.7).sin());
        let du = ReducedInput::from_fn(|i, _| 1e-3 * ((i as f64) * 1.3).cos());
        let xp = x + dx;
        let kin_p = toy_kin(&xp.fixed_rows::<12>(QJ).into_owned());
        let exact = step(&m, &xp, &(u + du), &kin_p).0;
        let predicted = lin.x_next + lin.a * dx + lin.b * du;
        let err = (exact - predicted).norm();
        let change = (exact - lin.x_next).norm();
        // Only the leg-Jacobian variation is neglected: the error is a small fraction of the change.
        assert!(err < 0.05 * change, "err {err} change {change}");
    }

    #[test]
    fn free_fall_without_contact() {
        let p = params();
        let x = state();
        let kin = toy_kin(&x.fixed_rows::<12>(QJ).into_owned());
        let m = IntervalModel {
            params: &p,
            contact: [false; N_LEGS],
            dt_s: 0.1,
        };
        let (xn, _) = step(&m, &x, &ReducedInput::zeros(), &kin);
        assert!((xn[V + 2] - (x[V + 2] - 0.981)).abs() < 1e-12);
        assert!((xn[P + 2] - (x[P + 2] + 0.1 * x[V + 2] - 0.5 * 0.01 * 9.81)).abs() < 1e-12);
    }
}
