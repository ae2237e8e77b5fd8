//! The local MPC's output: the optimal trajectory over the horizon and what the whole-body
//! controller tracks at each of its ticks ([`LocalPlan::sample`]).
//!
//! States are interpolated linearly between nodes and inputs held over each interval (the
//! discretization's zero-order hold); the swing feet follow the contact plan's swing paths, which
//! end at the projected footholds the MPC constrained its touchdowns to.

use nalgebra::{SVector, Vector3};
use quad_model::N_LEGS;

use crate::contact::{ContactPlan, Touchdown};
use crate::dynamics::{ReducedInput, StateVector};
use crate::layout::{P, QJ, TH, V, W};
use crate::rotation::{quaternion_zyx, rotation_zyx};

/// A touchdown the plan makes: the foot's planned position at the first stance node after a swing.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedTouchdown {
    /// Leg index (FR, FL, RR, RL).
    pub leg: usize,
    /// Node index of the touchdown.
    pub node: usize,
    /// Node time, s.
    pub t_s: f64,
    /// Planned foot position (world), m.
    pub p_foot: Vector3<f64>,
    /// The region and foothold it was constrained to.
    pub target: Touchdown,
}

/// The plan over the horizon.
#[derive(Clone, Debug)]
pub struct LocalPlan {
    /// Node times, s (N + 1).
    pub times_s: Vec<f64>,
    /// `x_opt` at each node (N + 1).
    pub states: Vec<StateVector>,
    /// Reduced QP inputs per interval (N).
    pub inputs: Vec<ReducedInput>,
    /// `F_opt` per interval and leg (world, N; zero for swing legs).
    pub forces: Vec<[Vector3<f64>; N_LEGS]>,
    /// `q̇_opt` per interval (N): the swing legs' inputs and the stance legs' implied velocities.
    pub joint_velocities: Vec<SVector<f64, 12>>,
    /// Contact mode of each interval as the MPC modelled it (N).
    pub modes: Vec<[bool; N_LEGS]>,
    /// Foot contact points (soles, world) at each node (N + 1), m.
    pub feet: Vec<[Vector3<f64>; N_LEGS]>,
    /// Every touchdown within the horizon.
    pub touchdowns: Vec<PlannedTouchdown>,
    /// The contact plan (schedule, swing paths, footholds) the plan was made for.
    pub contacts: ContactPlan,
    /// Mass of the prediction model, kg.
    pub mass_kg: f64,
}

/// What the whole-body controller needs at one tick; the fields mirror `mra_wbc::WbcReference`
/// (Pinocchio conventions: `q` = [p, quat (x, y, z, w), q_j], `v` = [v_base, ω_base (base frame), q̇_j]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSample {
    /// Desired configuration `q_opt` (19).
    pub q_opt: SVector<f64, 19>,
    /// Desired generalized velocity `v_opt` (18).
    pub v_opt: SVector<f64, 18>,
    /// Desired generalized acceleration (feed-forward `ν̈_d`, 18).
    pub vdot_d: SVector<f64, 18>,
    /// Planned ground reaction force per leg (world), N.
    pub f_opt: [Vector3<f64>; N_LEGS],
    /// Contact flag per leg (from the contact schedule).
    pub contact: [bool; N_LEGS],
    /// Desired foot position (world): the swing path, or the planned stance foot, m. Like every
    /// foot position of the plan, it is the contact point (sole) on the terrain surface; the
    /// robot model's foot point (`quad_model` foot-sphere centre) is `Model::foot_radius` above.
    pub p_foot_d: [Vector3<f64>; N_LEGS],
    /// Desired foot velocity (world), m/s.
    pub v_foot_d: [Vector3<f64>; N_LEGS],
    /// Desired foot acceleration (world), m/s².
    pub a_foot_d: [Vector3<f64>; N_LEGS],
    /// Projected safe foothold of the current or next swing of each leg (world), m.
    pub p_proj: [Vector3<f64>; N_LEGS],
}

impl LocalPlan {
    /// Interval index `k` with `t_k ≤ t < t_{k+1}` (clamped) and the fraction within it. A
    /// non-finite `t_s` reads the start of the plan, so no NaN time turns into a NaN reference.
    fn locate(&self, t_s: f64) -> (usize, f64) {
        let n = self.times_s.len() - 1;
        if t_s.is_nan() || t_s <= self.times_s[0] {
            return (0, 0.0);
        }
        if t_s >= self.times_s[n] {
            return (n - 1, 1.0);
        }
        let k = self
            .times_s
            .partition_point(|&t| t <= t_s)
            .saturating_sub(1)
            .min(n - 1);
        let span = self.times_s[k + 1] - self.times_s[k];
        (
            k,
            if span > 0.0 {
                (t_s - self.times_s[k]) / span
            } else {
                0.0
            },
        )
    }

    /// Start time of the plan, s.
    pub fn t0_s(&self) -> f64 {
        self.times_s[0]
    }

    /// End time of the plan, s.
    pub fn end_s(&self) -> f64 {
        *self.times_s.last().unwrap_or(&0.0)
    }

    /// The state at `t_s` (linear between nodes, clamped to the horizon).
    pub fn state_at(&self, t_s: f64) -> StateVector {
        let (k, a) = self.locate(t_s);
        self.states[k] * (1.0 - a) + self.states[k + 1] * a
    }

    /// Forces, joint velocities and modelled contact modes held at `t_s`.
    pub fn input_at(&self, t_s: f64) -> ([Vector3<f64>; N_LEGS], SVector<f64, 12>, [bool; N_LEGS]) {
        let (k, _) = self.locate(t_s);
        (self.forces[k], self.joint_velocities[k], self.modes[k])
    }

    /// The WBC reference at `t_s`.
    pub fn sample(&self, t_s: f64) -> PlanSample {
        let (k, a) = self.locate(t_s);
        let x = self.state_at(t_s);
        let dt = (self.times_s[k + 1] - self.times_s[k]).max(1e-9);
        let th = x.fixed_rows::<3>(TH).into_owned();
        let r = rotation_zyx(&th);
        let rt = r.transpose();
        let quat = quaternion_zyx(&th);
        let mut q_opt = SVector::<f64, 19>::zeros();
        q_opt
            .fixed_rows_mut::<3>(0)
            .copy_from(&x.fixed_rows::<3>(P));
        q_opt[3] = quat.i;
        q_opt[4] = quat.j;
        q_opt[5] = quat.k;
        q_opt[6] = quat.w;
        q_opt
            .fixed_rows_mut::<12>(7)
            .copy_from(&x.fixed_rows::<12>(QJ));
        let v_w = x.fixed_rows::<3>(V).into_owned();
        let w_w = x.fixed_rows::<3>(W).into_owned();
        let v_l = rt * v_w;
        let w_l = rt * w_w;
        let qd = self.joint_velocities[k];
        let mut v_opt = SVector::<f64, 18>::zeros();
        v_opt.fixed_rows_mut::<3>(0).copy_from(&v_l);
        v_opt.fixed_rows_mut::<3>(3).copy_from(&w_l);
        v_opt.fixed_rows_mut::<12>(6).copy_from(&qd);
        // Accelerations held over the interval; the base-frame linear velocity's derivative is
        // Rᵀ p̈ − ω_l × v_l (Pinocchio's free-flyer convention).
        let acc_w =
            (self.states[k + 1].fixed_rows::<3>(V) - self.states[k].fixed_rows::<3>(V)) / dt;
        let alpha_w =
            (self.states[k + 1].fixed_rows::<3>(W) - self.states[k].fixed_rows::<3>(W)) / dt;
        let mut vdot_d = SVector::<f64, 18>::zeros();
        vdot_d
            .fixed_rows_mut::<3>(0)
            .copy_from(&(rt * acc_w - w_l.cross(&v_l)));
        vdot_d.fixed_rows_mut::<3>(3).copy_from(&(rt * alpha_w));
        if k + 1 < self.joint_velocities.len() {
            let next_dt = (self.times_s[k + 2] - self.times_s[k + 1]).max(1e-9);
            let qdd = (self.joint_velocities[k + 1] - qd) / (0.5 * (dt + next_dt));
            vdot_d.fixed_rows_mut::<12>(6).copy_from(&qdd);
        }
        let mut out = PlanSample {
            q_opt,
            v_opt,
            vdot_d,
            f_opt: [Vector3::zeros(); N_LEGS],
            contact: [true; N_LEGS],
            p_foot_d: [Vector3::zeros(); N_LEGS],
            v_foot_d: [Vector3::zeros(); N_LEGS],
            a_foot_d: [Vector3::zeros(); N_LEGS],
            p_proj: [Vector3::zeros(); N_LEGS],
        };
        for leg in 0..N_LEGS {
            let in_contact = self.contacts.in_contact(leg, t_s);
            out.contact[leg] = in_contact;
            out.f_opt[leg] = if in_contact {
                self.forces[k][leg]
            } else {
                Vector3::zeros()
            };
            let stance_foot = self.feet[k][leg] * (1.0 - a) + self.feet[k + 1][leg] * a;
            match self.contacts.swing_at(leg, t_s) {
                Some(sw) => {
                    out.p_foot_d[leg] = sw.path.position(t_s);
                    out.v_foot_d[leg] = sw.path.velocity(t_s);
                    out.a_foot_d[leg] = sw.path.acceleration(t_s);
                    out.p_proj[leg] = sw.touchdown.p_proj;
                }
                None => {
                    out.p_foot_d[leg] = stance_foot;
                    out.p_proj[leg] = match self.contacts.next_swing(leg, t_s) {
                        Some(sw) => sw.touchdown.p_proj,
                        None => stance_foot,
                    };
                }
            }
        }
        out
    }

    /// The per-node and per-interval lists have the lengths the accessors index with (a plan
    /// made by the MPC always has; one handed over through `set_plan` might not).
    pub(crate) fn is_well_formed(&self) -> bool {
        let nodes = self.times_s.len();
        nodes >= 2
            && self.states.len() == nodes
            && self.feet.len() == nodes
            && self.inputs.len() == nodes - 1
            && self.forces.len() == nodes - 1
            && self.joint_velocities.len() == nodes - 1
            && self.modes.len() == nodes - 1
    }

    /// True when every number in the plan is finite.
    pub fn is_finite(&self) -> bool {
        self.states.iter().all(|x| x.iter().all(|v| v.is_finite()))
            && self
                .forces
                .iter()
                .all(|f| f.iter().all(|p| p.iter().all(|v| v.is_finite())))
            && self
                .joint_velocities
                .iter()
                .all(|q| q.iter().all(|v| v.is_finite()))
    }
}
