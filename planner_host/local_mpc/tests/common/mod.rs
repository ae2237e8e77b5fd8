//! Shared harness of the local MPC tests: a Go1 trotting on boxes, closed loop on the MPC's own
//! prediction model (each update's first interval is applied, then the clock advances by it).
#![allow(dead_code)]

use local_mpc::footsteps::{FootstepInput, FootstepPlanner};
use local_mpc::layout::{P, QJ, TH, V};
use local_mpc::mpc::state_from_pinocchio;
use local_mpc::rotation::rotation_zyx;
use local_mpc::*;
use nalgebra::{SVector, Vector3};
use quad_model::{Leg, Model};
use terrain::{
    FootholdSettings, GaitParams, GaitSchedule, KinematicLimits, SafeRegions, SwingSettings,
    TerrainBox,
};

pub const BASE_HEIGHT_M: f64 = 0.28;

pub fn go1() -> Model {
    Model::go1()
}

pub fn foothold_settings() -> FootholdSettings {
    FootholdSettings {
        limits: KinematicLimits {
            nominal_reach_m: 0.30,
            max_reach_m: 0.38,
            weight: 20.0,
            min_hip_clearance_m: 0.12,
        },
        ..FootholdSettings::default()
    }
}

/// A flat floor with its top at z = 0.
pub fn flat_floor() -> SafeRegions {
    SafeRegions::from_boxes(
        &[TerrainBox::from_bounds(-5.0, 10.0, -5.0, 5.0, -0.5, 0.0)],
        0.02,
    )
    .unwrap()
}

/// Constant-velocity target at base height `z` from `p0`.
#[derive(Clone, Copy, Debug)]
pub struct ConstantVelocity {
    pub p0: Vector3<f64>,
    pub v: Vector3<f64>,
}

impl ConstantVelocity {
    pub fn at(&self, t: f64) -> RobotTarget {
        RobotTarget {
            p: self.p0 + self.v * t,
            theta: Vector3::zeros(),
            v: self.v,
            omega: Vector3::zeros(),
        }
    }
}

pub struct Harness {
    pub model: Model,
    pub mpc: LocalMpc,
    pub footsteps: FootstepPlanner,
    pub gait: GaitSchedule,
    pub target: ConstantVelocity,
    /// When set, followed instead of `target` (e.g. a share of a payload plan).
    pub custom_target: Option<std::sync::Arc<dyn Fn(f64) -> RobotTarget>>,
    pub x: StateVector,
    pub t: f64,
    pub last_contacts: ContactPlan,
}

impl Harness {
    /// Go1 standing with its base at (x0, 0, ground + BASE_HEIGHT_M), trotting from t = 0.
    pub fn new(
        regions: SafeRegions,
        x0: f64,
        ground_z: f64,
        v: Vector3<f64>,
        settings: LocalMpcSettings,
    ) -> Self {
        let model = go1();
        let mut q = model.standing_configuration(BASE_HEIGHT_M);
        q[0] = x0;
        q[2] += ground_z;
        let x = state_from_pinocchio(&q, &SVector::zeros(), 0.0);
        let mpc = LocalMpc::new(&model, settings).unwrap();
        let footsteps =
            FootstepPlanner::new(regions, foothold_settings(), SwingSettings::default()).unwrap();
        let gait = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.6)).unwrap();
        let target = ConstantVelocity {
            p0: x.fixed_rows::<3>(P).into_owned(),
            v,
        };
        Self {
            model,
            mpc,
            footsteps,
            gait,
            target,
            custom_target: None,
            x,
            t: 0.0,
            last_contacts: ContactPlan::stance(),
        }
    }

    pub fn feet(&mut self, x: &StateVector) -> [Vector3<f64>; 4] {
        let kin = self
            .mpc
            .leg_kinematics(&x.fixed_rows::<12>(QJ).into_owned());
        let r = rotation_zyx(&x.fixed_rows::<3>(TH).into_owned());
        core::array::from_fn(|i| x.fixed_rows::<3>(P) + r * kin.h[i])
    }

    /// The target being followed at `t`.
    pub fn target_at(&self, t: f64) -> RobotTarget {
        match &self.custom_target {
            Some(f) => f(t),
            None => self.target.at(t),
        }
    }

    /// Plans the contacts and runs one MPC update at the current time and state.
    pub fn update(&mut self) -> UpdateInfo {
        let feet = self.feet(&self.x.clone());
        let constant = self.target;
        let custom = self.custom_target.clone();
        let target = move |t: f64| match &custom {
            Some(f) => f(t),
            None => constant.at(t),
        };
        let hips: [Vector3<f64>; 4] =
            core::array::from_fn(|i| self.model.hip_position(Leg::ALL[i]));
        let input = FootstepInput {
            t_now_s: self.t,
            horizon_s: self.mpc.settings().horizon_s,
            feet: &feet,
            v: self.x.fixed_rows::<3>(V).into_owned(),
            v_des: target(self.t).v,
            z_des_m: BASE_HEIGHT_M,
        };
        let contacts = self
            .footsteps
            .plan(&self.gait, &input, |leg, t| {
                let tg = target(t);
                tg.p + rotation_zyx(&tg.theta) * hips[leg]
            })
            .expect("footstep plan");
        let info = self.mpc.update(self.t, &self.x, &target, &contacts);
        self.last_contacts = contacts;
        info
    }

    /// Applies the plan's first interval to the prediction model and advances the clock.
    pub fn advance(&mut self) {
        let plan = self.mpc.plan().expect("a plan").clone();
        let dt = plan.times_s[1] - plan.times_s[0];
        let (x_next, _) = self
            .mpc
            .predict(&self.x, &plan.inputs[0], plan.modes[0], dt);
        self.x = x_next;
        self.t += dt;
    }
}

/// The plan honours its own constraints: swing-foot height bands along the swing paths at every
/// swing node, and joint limits at every node after the first.
pub fn assert_swing_heights_and_joint_limits(plan: &LocalPlan, model: &Model, band_m: f64) {
    let n = plan.modes.len();
    for k in 1..=n {
        for leg in 0..4 {
            if plan.modes[k - 1][leg] {
                continue;
            }
            let t_k = plan.times_s[k];
            let mid = 0.5 * (plan.times_s[k - 1] + t_k);
            let Some(sw) = plan.contacts.swing_at(leg, mid) else {
                continue;
            };
            let touchdown = if k == n {
                plan.contacts.in_contact(leg, t_k)
            } else {
                plan.modes[k][leg]
            };
            let z_ref = if touchdown {
                sw.touchdown.p_proj.z
            } else {
                sw.path.position(t_k).z
            };
            let z = plan.feet[k][leg].z;
            assert!(
                (z - z_ref).abs() <= band_m + 1e-6,
                "node {k} leg {leg}: foot z {z:.4} vs path {z_ref:.4}"
            );
        }
        let limits = model.limits();
        for j in 0..12 {
            let q = plan.states[k][QJ + j];
            assert!(
                q >= limits.q_min[j] - 1e-6 && q <= limits.q_max[j] + 1e-6,
                "node {k} joint {j}: {q}"
            );
        }
    }
}

/// Friction pyramid on every stance force and zero force on every swing leg, for every interval.
pub fn assert_contact_forces(plan: &LocalPlan, mu: f64, f_max: f64) {
    for (k, (f, mode)) in plan.forces.iter().zip(&plan.modes).enumerate() {
        for leg in 0..4 {
            let fl = f[leg];
            if mode[leg] {
                let tol = 1e-6 * (1.0 + fl.z.abs());
                assert!(
                    fl.z >= -tol && fl.z <= f_max + tol,
                    "interval {k} leg {leg}: f_z {}",
                    fl.z
                );
                assert!(
                    fl.x.abs() <= mu * fl.z + tol,
                    "interval {k} leg {leg}: |f_x| {} > μ f_z {}",
                    fl.x,
                    mu * fl.z
                );
                assert!(
                    fl.y.abs() <= mu * fl.z + tol,
                    "interval {k} leg {leg}: |f_y| {} > μ f_z {}",
                    fl.y,
                    mu * fl.z
                );
            } else {
                assert_eq!(
                    fl,
                    Vector3::zeros(),
                    "interval {k} leg {leg}: swing leg with force"
                );
            }
        }
    }
}
