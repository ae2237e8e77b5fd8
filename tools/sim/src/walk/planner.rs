//! The host side of one robot's walking loop: footholds and swing paths from the gait and the
//! terrain, then one local-MPC update, from the state the robot's controller estimated.
//!
//! [`RobotPlanner::plan`] is one 200 Hz update; [`super::run_walk`] runs it on a thread of its
//! own per robot and hands its plan to the controller one MPC period later.

use local_mpc::footsteps::{FootstepError, FootstepInput, FootstepPlanner};
use local_mpc::layout::{P, QJ, TH, V};
use local_mpc::mpc::state_from_pinocchio;
use local_mpc::rotation::rotation_zyx;
use local_mpc::{LocalMpc, LocalMpcError, LocalMpcSettings, RobotTarget, UpdateInfo, UpdateStatus};
use nalgebra::Vector3;
use quad_model::{ConfigVector, Leg, Model, N_LEGS, TangentVector};
use robot_plan::PlanMessage;
use terrain::{FootholdSettings, GaitSchedule, SafeRegions, SwingSettings, TerrainError};

use super::route::Route;

/// Why a planner could not be built.
#[derive(Debug)]
pub enum PlannerError {
    /// The MPC refused its settings.
    Mpc(LocalMpcError),
    /// The foothold planner refused its settings or regions.
    Terrain(TerrainError),
}

impl core::fmt::Display for PlannerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlannerError::Mpc(e) => write!(f, "local MPC: {e}"),
            PlannerError::Terrain(e) => write!(f, "footstep planner: {e}"),
        }
    }
}

impl std::error::Error for PlannerError {}

/// What one update produced.
#[derive(Debug)]
pub struct PlanOutcome {
    /// The new plan as the firmware's plan message, `None` when the update failed (the
    /// controller keeps the previous one).
    pub plan: Option<Box<PlanMessage>>,
    /// The MPC's report (`None` when the footstep planner failed before it).
    pub info: Option<UpdateInfo>,
    /// The footstep planner's error, if it failed.
    pub footsteps: Option<FootstepError>,
}

impl PlanOutcome {
    /// True when the update gave no new plan.
    pub fn failed(&self) -> bool {
        self.plan.is_none()
    }
}

/// How one robot plans.
#[derive(Clone, Debug)]
pub struct PlannerSettings {
    /// Local MPC settings.
    pub mpc: LocalMpcSettings,
    /// Foothold planner settings.
    pub footholds: FootholdSettings,
    /// Swing path settings.
    pub swing: SwingSettings,
    /// Base height above the feet, m (the Raibert gain's height).
    pub base_height_m: f64,
}

/// One robot's footstep planner and local MPC, following a [`Route`].
pub struct RobotPlanner {
    mpc: LocalMpc,
    footsteps: FootstepPlanner,
    gait: GaitSchedule,
    route: Route,
    hips: [Vector3<f64>; N_LEGS],
    base_height_m: f64,
    yaw: f64,
    /// Sequence number of the last plan message sent.
    sequence: u64,
}

impl RobotPlanner {
    /// A planner for `model` on `regions`, walking `gait` along `route`.
    pub fn new(
        model: &Model,
        settings: PlannerSettings,
        regions: SafeRegions,
        gait: GaitSchedule,
        route: Route,
    ) -> Result<Self, PlannerError> {
        let PlannerSettings {
            mpc,
            footholds,
            swing,
            base_height_m,
        } = settings;
        let mut mpc = LocalMpc::new(model, mpc).map_err(PlannerError::Mpc)?;
        // The point the Raibert heuristic puts each foot under: the foot of the nominal stance in
        // x-y (a Unitree thigh sits ~8 cm outboard of its hip joint, so a foot under the hip
        // joint would stand that much too narrow), at the hip's height for the reach checks.
        let nominal = *mpc.nominal_joints();
        let kin = mpc.leg_kinematics(&nominal);
        let hips = core::array::from_fn(|i| {
            let hip = model.hip_position(Leg::ALL[i]);
            Vector3::new(kin.h[i].x, kin.h[i].y, hip.z)
        });
        let mut footsteps =
            FootstepPlanner::new(regions, footholds, swing).map_err(PlannerError::Terrain)?;
        // Landings lock half way through a swing, not at lift-off (the planner's default): locked
        // at lift-off, the trot in place failed 3,232 of 3,999 MPC updates and the Go1 fell,
        // because the locked target could no longer follow the base's own drift; at one half a
        // re-plan still cannot move a landing late in the swing, which is what the lock is for.
        footsteps.set_landing_lock_fraction(0.5);
        Ok(Self {
            mpc,
            footsteps,
            gait,
            yaw: route.start_yaw(),
            route,
            hips,
            base_height_m,
            sequence: 0,
        })
    }

    /// One update at `t_s` from the estimated state `(q, v)`.
    pub fn plan(&mut self, t_s: f64, q: &ConfigVector, v: &TangentVector) -> PlanOutcome {
        let x = state_from_pinocchio(q, v, self.yaw);
        self.yaw = x[TH + 2];
        let kin = self
            .mpc
            .leg_kinematics(&x.fixed_rows::<12>(QJ).into_owned());
        let r = rotation_zyx(&x.fixed_rows::<3>(TH).into_owned());
        let feet: [Vector3<f64>; N_LEGS] =
            core::array::from_fn(|i| x.fixed_rows::<3>(P) + r * kin.h[i]);
        let route = &self.route;
        let target = |t: f64| -> RobotTarget { route.at(t) };
        let input = FootstepInput {
            t_now_s: t_s,
            horizon_s: self.mpc.settings().horizon_s,
            feet: &feet,
            v: x.fixed_rows::<3>(V).into_owned(),
            v_des: target(t_s).v,
            z_des_m: self.base_height_m,
        };
        let hips = self.hips;
        let contacts = match self.footsteps.plan(&self.gait, &input, |leg, t| {
            let tg = target(t);
            tg.p + rotation_zyx(&tg.theta) * hips[leg]
        }) {
            Ok(c) => c,
            Err(e) => {
                return PlanOutcome {
                    plan: None,
                    info: None,
                    footsteps: Some(e),
                };
            }
        };
        let info = self.mpc.update(t_s, &x, &target, &contacts);
        let plan = match info.status {
            UpdateStatus::Solved => self.mpc.plan().and_then(|plan| {
                self.sequence += 1;
                let mut message = Box::new(PlanMessage::EMPTY);
                plan.to_message(self.sequence, &mut message).ok()?;
                Some(message)
            }),
            _ => None,
        };
        PlanOutcome {
            plan,
            info: Some(info),
            footsteps: None,
        }
    }

    /// The route followed.
    pub fn route(&self) -> &Route {
        &self.route
    }
}
