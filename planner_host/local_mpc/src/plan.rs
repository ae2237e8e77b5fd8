//! The local MPC's output: the optimal trajectory over the horizon, what the whole-body
//! controller tracks at each of its ticks ([`LocalPlan::sample`]) and the message that carries
//! the plan to it ([`LocalPlan::to_message`]).
//!
//! States are interpolated linearly between nodes and inputs held over each interval (the
//! discretization's zero-order hold); the swing feet follow the contact plan's swing paths, which
//! end at the projected footholds the MPC constrained its touchdowns to.

use nalgebra::{SVector, Vector3};
use quad_model::{N_LEGS, foot_centre_from_contact_point};
use robot_plan::{
    MAX_PLAN_NODES, MAX_SWINGS_PER_LEG, PlanError, PlanMessage, PlanSample, PlanSwing,
};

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
    /// Foot radius of the robot model, m: its foot point (sphere centre) is this far above
    /// each contact point of the plan.
    pub foot_radius_m: f64,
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

    /// The WBC reference at `t_s`: the state interpolated in the MPC's own coordinates (ZYX
    /// Euler angles, world velocities), inputs held, swing feet on their curves; feet as the
    /// model's foot point (see [`PlanSample`]). At node times it equals what the plan's message
    /// samples ([`LocalPlan::to_message`]).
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
        let mut out = PlanSample::standing(q_opt, 0.0);
        out.v_opt = v_opt;
        out.vdot_d = vdot_d;
        let centre = |p: &Vector3<f64>| foot_centre_from_contact_point(p, self.foot_radius_m);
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
                    out.p_foot_d[leg] = centre(&sw.path.position(t_s));
                    out.v_foot_d[leg] = sw.path.velocity(t_s);
                    out.a_foot_d[leg] = sw.path.acceleration(t_s);
                    out.p_proj[leg] = centre(&sw.touchdown.p_proj);
                }
                None => {
                    out.p_foot_d[leg] = centre(&stance_foot);
                    out.p_proj[leg] = centre(&match self.contacts.next_swing(leg, t_s) {
                        Some(sw) => sw.touchdown.p_proj,
                        None => stance_foot,
                    });
                }
            }
        }
        out
    }

    /// The plan as the message the WBC receives, numbered `sequence`, written into `out`
    /// (whose previous content is overwritten entirely; the message is ~26 kB, so the caller
    /// keeps one). Node k holds the sample at `t_k` (base pose and twist, joint rates and
    /// feed-forward acceleration of the interval after it) with the raw forces, the contact
    /// points and the modelled mode of that interval (the last node those of the last interval);
    /// every swing of the contact plan goes in as its curve. Fails when the plan has more nodes
    /// or swings than the message holds, or when the result does not validate (e.g. NaN).
    pub fn to_message(&self, sequence: u64, out: &mut PlanMessage) -> Result<(), PlanError> {
        let nodes = self.times_s.len();
        if !self.is_well_formed() || nodes > MAX_PLAN_NODES {
            return Err(PlanError::NodeCount);
        }
        *out = PlanMessage::EMPTY;
        out.sequence = sequence;
        out.t_state_s = self.t0_s();
        out.foot_radius_m = self.foot_radius_m;
        out.node_count = nodes as u32;
        for (k, &t_k) in self.times_s.iter().enumerate() {
            let s = self.sample(t_k);
            let interval = k.min(nodes - 2);
            let node = &mut out.nodes[k];
            node.t_s = t_k;
            node.q.copy_from_slice(s.q_opt.as_slice());
            node.v.copy_from_slice(s.v_opt.as_slice());
            node.vdot.copy_from_slice(s.vdot_d.as_slice());
            for leg in 0..N_LEGS {
                node.f_grf_n[leg] = self.forces[interval][leg].into();
                node.p_foot_m[leg] = self.feet[k][leg].into();
                node.contact[leg] = u8::from(self.modes[interval][leg]);
            }
        }
        for leg in 0..N_LEGS {
            let swings = &self.contacts.swings[leg];
            if swings.len() > MAX_SWINGS_PER_LEG {
                return Err(PlanError::SwingCount { leg });
            }
            out.swing_count[leg] = swings.len() as u32;
            for (slot, sw) in out.swings[leg].iter_mut().zip(swings) {
                *slot = PlanSwing {
                    curve: sw.path,
                    p_proj_m: sw.touchdown.p_proj.into(),
                    region: u32::try_from(sw.touchdown.region).unwrap_or(u32::MAX),
                    reserved: 0,
                };
            }
        }
        out.validate()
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
