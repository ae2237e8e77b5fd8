//! What the whole-body controller tracks at one tick: [`PlanSample`], evaluated from the plan
//! message ([`crate::PlanMessage::sample`]) or, on the host, from the local MPC's plan.

use nalgebra::Vector3;
use quad_model::{ConfigVector, N_LEGS, TangentVector};

/// Largest magnitude accepted for any entry of a plan or a tick's input (SI units: m, rad, m/s,
/// N, ...). Far beyond any physical state, but small enough that squares in V = ηᵀPη, the QP data
/// and the f32 motor command stay finite: a finite 1e300 would otherwise turn into ∞ and then
/// NaN (0·∞) downstream.
pub const MAX_INPUT_MAGNITUDE: f64 = 1e6;

/// True when `x` is finite and within [`MAX_INPUT_MAGNITUDE`] (false for NaN and ±∞).
#[inline]
pub fn bounded(x: f64) -> bool {
    x.abs() <= MAX_INPUT_MAGNITUDE
}

/// The per-tick reference. Pinocchio conventions: `q` = [p, quaternion (x, y, z, w), q_j],
/// `v` = [v_base, ω_base (base frame), q̇_j]. Foot positions are the robot model's foot point,
/// the foot-sphere centre (`quad_model`'s convention, what the WBC's kinematics computes); the
/// plan itself holds contact points on the terrain and converts when sampled
/// (`quad_model::foot_centre_from_contact_point`). World-frame feet, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSample {
    /// Planned configuration `q_opt` (19).
    pub q_opt: ConfigVector,
    /// Planned generalized velocity `v_opt` (18).
    pub v_opt: TangentVector,
    /// Desired generalized acceleration ν̈_d (feed-forward, 18; zeros when unknown).
    pub vdot_d: TangentVector,
    /// Planned ground-reaction force per leg on the robot (world), N; zero for swing legs.
    pub f_opt: [Vector3<f64>; N_LEGS],
    /// Stance (true) or swing per leg (FR, FL, RR, RL), from the contact schedule.
    pub contact: [bool; N_LEGS],
    /// Desired foot position (world, foot-sphere centre): the swing path, or the stance foot, m.
    pub p_foot_d: [Vector3<f64>; N_LEGS],
    /// Desired foot velocity (world), m/s.
    pub v_foot_d: [Vector3<f64>; N_LEGS],
    /// Desired foot acceleration (world), m/s².
    pub a_foot_d: [Vector3<f64>; N_LEGS],
    /// Projected safe foothold of the current or next swing of each leg (world, foot-sphere
    /// centre over it), m; the WBC reports its foothold error against it.
    pub p_proj: [Vector3<f64>; N_LEGS],
}

impl PlanSample {
    /// Standing still at `q_opt` on four feet, each carrying a quarter of `weight_n` (N); the
    /// foot targets are zero (set them with [`PlanSample::with_footholds`]).
    pub fn standing(q_opt: ConfigVector, weight_n: f64) -> Self {
        Self {
            q_opt,
            v_opt: TangentVector::zeros(),
            vdot_d: TangentVector::zeros(),
            f_opt: [Vector3::new(0.0, 0.0, weight_n / N_LEGS as f64); N_LEGS],
            contact: [true; N_LEGS],
            p_foot_d: [Vector3::zeros(); N_LEGS],
            v_foot_d: [Vector3::zeros(); N_LEGS],
            a_foot_d: [Vector3::zeros(); N_LEGS],
            p_proj: [Vector3::zeros(); N_LEGS],
        }
    }

    /// The same plan with `feet` (world, foot-sphere centres) as the swing targets and projected
    /// footholds of every leg (e.g. the measured stance feet), so that a foothold error means
    /// something.
    pub fn with_footholds(mut self, feet: [Vector3<f64>; N_LEGS]) -> Self {
        self.p_foot_d = feet;
        self.p_proj = feet;
        self
    }

    /// True when every entry is finite and within [`MAX_INPUT_MAGNITUDE`].
    pub fn is_bounded(&self) -> bool {
        let v3 = |a: &[Vector3<f64>; N_LEGS]| a.iter().all(|v| v.iter().all(|x| bounded(*x)));
        self.q_opt.iter().all(|x| bounded(*x))
            && self.v_opt.iter().all(|x| bounded(*x))
            && self.vdot_d.iter().all(|x| bounded(*x))
            && v3(&self.f_opt)
            && v3(&self.p_foot_d)
            && v3(&self.v_foot_d)
            && v3(&self.a_foot_d)
            && v3(&self.p_proj)
    }
}
