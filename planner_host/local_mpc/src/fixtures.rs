//! A Go1 trotting under the local MPC, closed loop on the MPC's own prediction model (each
//! update's first interval is applied, then the clock advances by it): the set-up shared by
//! this crate's tests and the local-MPC benchmark, so that both measure the same scenario.
//!
//! Behind the `fixtures` feature: scaffolding for checks and benchmarks, not planner code.

use std::sync::Arc;

use nalgebra::{SVector, Vector3};
use quad_model::{Leg, Model, N_LEGS};
use terrain::{FootholdSettings, GaitParams, GaitSchedule, SafeRegions, SwingSettings, TerrainBox};

use crate::footsteps::{FootstepInput, FootstepPlanner};
use crate::layout::{P, QJ, TH, V};
use crate::mpc::state_from_pinocchio;
use crate::rotation::rotation_zyx;
use crate::{ContactPlan, LocalMpc, LocalMpcSettings, RobotTarget, StateVector, UpdateInfo};

/// Base height of the standing Go1 above the ground it starts on, m.
pub const BASE_HEIGHT_M: f64 = crate::planner::GO1_BASE_HEIGHT_M;

/// The robot of the fixtures.
pub fn go1() -> Model {
    Model::go1()
}

/// Foothold settings for the Go1's leg length ([`crate::planner::go1_footholds`]).
pub fn foothold_settings() -> FootholdSettings {
    crate::planner::go1_footholds()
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
    /// Base position at t = 0, m (world).
    pub p0: Vector3<f64>,
    /// Base velocity, m/s (world).
    pub v: Vector3<f64>,
}

impl ConstantVelocity {
    /// The target at time `t`, s: level, not turning.
    pub fn at(&self, t: f64) -> RobotTarget {
        RobotTarget {
            p: self.p0 + self.v * t,
            theta: Vector3::zeros(),
            v: self.v,
            omega: Vector3::zeros(),
        }
    }
}

/// The closed loop: the MPC, its footstep planner and trot, the state and the clock.
pub struct Harness {
    /// The robot.
    pub model: Model,
    /// The MPC under test.
    pub mpc: LocalMpc,
    /// Footholds and swing paths on the harness's terrain.
    pub footsteps: FootstepPlanner,
    /// A trot (0.5 s period, 0.6 duty) from t = 0.
    pub gait: GaitSchedule,
    /// The constant-velocity target followed unless `custom_target` is set.
    pub target: ConstantVelocity,
    /// When set, followed instead of `target` (e.g. a share of a payload plan).
    pub custom_target: Option<Arc<dyn Fn(f64) -> RobotTarget>>,
    /// The state of the prediction model.
    pub x: StateVector,
    /// The clock, s.
    pub t: f64,
    /// The contact plan of the latest update.
    pub last_contacts: ContactPlan,
}

impl Harness {
    /// Go1 standing with its base at (x0, 0, ground + BASE_HEIGHT_M), trotting from t = 0 at
    /// velocity `v` over `regions`.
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

    /// World positions of the feet at state `x`.
    pub fn feet(&mut self, x: &StateVector) -> [Vector3<f64>; N_LEGS] {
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

    /// The target being followed, as a function of time that owns what it reads.
    fn target_fn(&self) -> impl Fn(f64) -> RobotTarget + use<> {
        let constant = self.target;
        let custom = self.custom_target.clone();
        move |t: f64| match &custom {
            Some(f) => f(t),
            None => constant.at(t),
        }
    }

    /// Plans footholds and swings at the current time and state (the footstep planner's part of
    /// an update).
    pub fn plan_contacts(&mut self) -> ContactPlan {
        let feet = self.feet(&self.x.clone());
        self.plan_contacts_from(&feet)
    }

    /// [`Harness::plan_contacts`] with the feet already at hand (`feet` at the current state),
    /// so that a benchmark times the footstep planner alone.
    pub fn plan_contacts_from(&mut self, feet: &[Vector3<f64>; N_LEGS]) -> ContactPlan {
        let target = self.target_fn();
        let hips: [Vector3<f64>; N_LEGS] =
            core::array::from_fn(|i| self.model.hip_position(Leg::ALL[i]));
        let input = FootstepInput {
            t_now_s: self.t,
            horizon_s: self.mpc.settings().horizon_s,
            feet,
            v: self.x.fixed_rows::<3>(V).into_owned(),
            v_des: target(self.t).v,
            z_des_m: BASE_HEIGHT_M,
        };
        self.footsteps
            .plan(&self.gait, &input, |leg, t| {
                let tg = target(t);
                tg.p + rotation_zyx(&tg.theta) * hips[leg]
            })
            .expect("footstep plan")
    }

    /// One MPC update at the current time and state with `contacts` (the MPC's part of an
    /// update); the contacts are kept as [`Harness::last_contacts`].
    pub fn update_with(&mut self, contacts: ContactPlan) -> UpdateInfo {
        let target = self.target_fn();
        let info = self.mpc.update(self.t, &self.x, &target, &contacts);
        self.last_contacts = contacts;
        info
    }

    /// Plans the contacts and runs one MPC update at the current time and state.
    pub fn update(&mut self) -> UpdateInfo {
        let contacts = self.plan_contacts();
        self.update_with(contacts)
    }

    /// Applies the plan's first interval to the prediction model and advances the clock.
    ///
    /// # Panics
    /// When the MPC has no plan yet.
    pub fn advance(&mut self) {
        let plan = self.mpc.plan().expect("a plan");
        let dt = plan.times_s[1] - plan.times_s[0];
        let (u0, mode0) = (plan.inputs[0], plan.modes[0]);
        let (x_next, _) = self.mpc.predict(&self.x, &u0, mode0, dt);
        self.x = x_next;
        self.t += dt;
    }
}
