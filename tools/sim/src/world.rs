//! The simulated world: MuJoCo stepping in lockstep with the control rate, the motor model, the
//! sensors, the payload disturbance and the ground-truth metrics.
//!
//! Lockstep: one [`World::step`] is one control tick (1/`control_rate_hz` s) made of `substeps`
//! MuJoCo steps. Controllers read the state a tick produced and write the command the next tick
//! applies, exactly like a firmware loop against a robot, but nothing runs on wall time, so a run
//! is a pure function of the scenario and its seed. MuJoCo is single-threaded here and every
//! random number comes from ChaCha streams seeded by the scenario, so the same seed gives a
//! bit-identical run.
//!
//! The motor model runs at every physics step (a Unitree drive closes its loop faster than the
//! controller commands it): τ = τ_ff + Kp(q_des − q) + Kd(dq_des − dq) in servo mode (−Kd·dq in
//! damping mode), clamped to the peak torque, and further limited by a torque–speed curve: full
//! torque up to half the no-load speed (the URDF velocity limit), falling linearly to zero torque
//! in the direction of motion at the no-load speed (braking torque stays available).
//!
//! Sensors: encoders, IMU orientation and gyroscope are read from the state at the end of the
//! tick; the accelerometer (MuJoCo's accelerometer sensor) and the foot forces (normal contact
//! forces on the foot spheres, in newtons — a real Unitree reports uncalibrated counts) come from
//! the last physics step's forward pass, i.e. they describe
//! the state one physics step (0.625 ms by default) before the end of the tick.

use crate::convention::{mujoco_from_xyzw, rotation_from_mujoco, xyzw, xyzw_from_mujoco};
use crate::mjcf;
use crate::robot::{self, RobotKind};
use crate::scenario::{Scenario, ScenarioError};
use hal::{ErrorKind, Hal, MotorMode, RobotCommand, RobotState};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::MjtObjBase;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// Fraction of the no-load speed up to which a motor delivers its full torque.
pub const TORQUE_SPEED_KNEE: f64 = 0.5;

/// Normal force (N) above which a foot counts as in contact (touchdown detection).
pub const CONTACT_THRESHOLD_N: f64 = 1.0;

/// Addresses of one robot's elements in MuJoCo's arrays.
#[derive(Clone, Debug)]
struct RobotSlots {
    qpos_root: usize,
    qvel_root: usize,
    qpos_j: [usize; 12],
    qvel_j: [usize; 12],
    act: [usize; 12],
    foot_geoms: [usize; 4],
    accel_adr: usize,
    tau_max: [f64; 12],
    dq_max: [f64; 12],
}

/// A foot touching down: the first tick its normal force exceeds [`CONTACT_THRESHOLD_N`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touchdown {
    /// Simulated time (s).
    pub time_s: f64,
    /// Robot index.
    pub robot: usize,
    /// Leg (Unitree order).
    pub leg: usize,
    /// Contact point in world (m).
    pub position: [f64; 3],
}

/// Closest approach between something that moves and an obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct Clearance {
    /// Signed distance (m), negative when penetrating.
    pub distance_m: f64,
    /// MJCF name of the moving geom (robot part, rod or payload).
    pub mover: String,
    /// Index of the obstacle in `Scenario::obstacles`.
    pub obstacle: usize,
}

/// The simulated team (or single robot) and its environment.
pub struct World {
    data: MjData<Box<MjModel>>,
    scenario: Scenario,
    kinds: Vec<RobotKind>,
    slots: Vec<RobotSlots>,
    commands: Vec<RobotCommand>,
    applied_tau: Vec<[f64; 12]>,
    history: Vec<VecDeque<RobotState>>,
    last_read_tick: Vec<Option<u64>>,
    tick: u64,
    force_rng: ChaCha8Rng,
    noise_rng: ChaCha8Rng,
    payload_force: [f64; 3],
    force_period_ticks: u64,
    payload_body: Option<usize>,
    rod_ids: Option<(usize, usize)>,
    obstacle_geoms: Vec<usize>,
    mover_geoms: Vec<usize>,
    foot_of_geom: Vec<Option<(usize, usize)>>,
    /// The robot each geom belongs to (`None`: terrain, obstacles, the rod, the payload).
    robot_of_geom: Vec<Option<usize>>,
    foot_force: Vec<[f64; 4]>,
    foot_contact: Vec<[bool; 4]>,
    touchdowns: Vec<Touchdown>,
    xml: String,
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller: enough for sensor noise, and exactly reproducible from the seed.
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// The hybrid motor law with torque and torque–speed clamps (see the module docs).
pub fn motor_torque(cmd: &hal::MotorCommand, q: f64, dq: f64, tau_max: f64, dq_max: f64) -> f64 {
    let raw = match cmd.mode {
        MotorMode::Servo => {
            cmd.tau as f64
                + cmd.kp as f64 * (cmd.q as f64 - q)
                + cmd.kd as f64 * (cmd.dq as f64 - dq)
        }
        MotorMode::Damping => -(cmd.kd as f64) * dq,
        _ => 0.0,
    };
    if !raw.is_finite() {
        return 0.0;
    }
    let mut tau = raw.clamp(-tau_max, tau_max);
    if tau * dq > 0.0 {
        let knee = TORQUE_SPEED_KNEE * dq_max;
        let avail = if dq.abs() <= knee {
            tau_max
        } else {
            tau_max * ((dq_max - dq.abs()) / (dq_max - knee)).max(0.0)
        };
        tau = tau.signum() * tau.abs().min(avail);
    }
    tau
}

fn id(model: &MjModel, ty: MjtObjBase, name: &str) -> Result<usize, ScenarioError> {
    model
        .name_to_id(ty, name)
        .ok_or_else(|| ScenarioError::Mujoco(format!("generated model lacks {name}")))
}

impl World {
    /// Builds the world: validates the scenario, generates the MJCF, compiles it with MuJoCo and
    /// puts every robot in its start pose.
    pub fn new(scenario: Scenario) -> Result<World, ScenarioError> {
        scenario.validate()?;
        let kinds: Vec<RobotKind> = scenario.robots.iter().map(|r| r.kind).collect();
        let descs: Vec<_> = kinds.iter().map(|k| robot::description(*k)).collect();
        let models: Vec<quad_model::Model> = kinds.iter().map(|k| k.model()).collect();
        let limits: Vec<quad_model::JointLimits> = models.iter().map(|m| *m.limits()).collect();
        let xml = mjcf::generate(&scenario, &descs, &models);
        let model =
            MjModel::from_xml_string(&xml).map_err(|e| ScenarioError::Mujoco(format!("{e:?}")))?;
        let model = Box::new(model);
        let mut slots = Vec::new();
        for (i, lim) in limits.iter().enumerate() {
            let root = id(&model, MjtObjBase::mjOBJ_JOINT, &format!("r{i}_root"))?;
            let mut s = RobotSlots {
                qpos_root: model.jnt_qposadr()[root] as usize,
                qvel_root: model.jnt_dofadr()[root] as usize,
                qpos_j: [0; 12],
                qvel_j: [0; 12],
                act: [0; 12],
                foot_geoms: [0; 4],
                accel_adr: 0,
                tau_max: [0.0; 12],
                dq_max: [0.0; 12],
            };
            for j in 0..12 {
                let jid = id(&model, MjtObjBase::mjOBJ_JOINT, &mjcf::joint_name(i, j))?;
                s.qpos_j[j] = model.jnt_qposadr()[jid] as usize;
                s.qvel_j[j] = model.jnt_dofadr()[jid] as usize;
                s.act[j] = id(&model, MjtObjBase::mjOBJ_ACTUATOR, &mjcf::motor_name(i, j))?;
                s.tau_max[j] = lim.tau_max[j];
                s.dq_max[j] = lim.dq_max[j];
            }
            for leg in 0..4 {
                s.foot_geoms[leg] = id(&model, MjtObjBase::mjOBJ_GEOM, &mjcf::foot_name(i, leg))?;
            }
            let sid = id(&model, MjtObjBase::mjOBJ_SENSOR, &format!("r{i}_accel"))?;
            s.accel_adr = model.sensor_adr()[sid] as usize;
            slots.push(s);
        }
        let ngeom = model.ngeom() as usize;
        let mut foot_of_geom = vec![None; ngeom];
        for (i, s) in slots.iter().enumerate() {
            for leg in 0..4 {
                foot_of_geom[s.foot_geoms[leg]] = Some((i, leg));
            }
        }
        // Each robot is one tree under the world body (its floating base); the rod and the
        // payload are trees of their own.
        let tree_of = |g: usize| model.body_rootid()[model.geom_bodyid()[g] as usize];
        let robot_trees: Vec<i32> = slots.iter().map(|s| tree_of(s.foot_geoms[0])).collect();
        let robot_of_geom = (0..ngeom)
            .map(|g| robot_trees.iter().position(|&t| t == tree_of(g)))
            .collect();
        let obstacle_geoms = (0..scenario.obstacles.len())
            .map(|k| id(&model, MjtObjBase::mjOBJ_GEOM, &format!("obstacle_{k}")))
            .collect::<Result<Vec<_>, _>>()?;
        let mover_geoms = (0..ngeom)
            .filter(|&g| model.geom_contype()[g] == 2)
            .collect();
        let (payload_body, rod_ids) = if scenario.team.is_some() {
            (
                Some(id(&model, MjtObjBase::mjOBJ_BODY, "payload")?),
                Some((
                    id(&model, MjtObjBase::mjOBJ_SITE, "r0_anchor")?,
                    id(&model, MjtObjBase::mjOBJ_SITE, "r1_anchor")?,
                )),
            )
        } else {
            (None, None)
        };
        let force_period_ticks = scenario
            .team
            .map(|t| {
                ((t.force.resample_period_s * scenario.physics.control_rate_hz).round() as u64)
                    .max(1)
            })
            .unwrap_or(1);
        let n = slots.len();
        let latency = scenario.sensors.latency_ticks;
        let mut data = MjData::new(model);
        // Start pose: bases level at their positions, joints at the given angles, rod hinges at 0.
        {
            let qpos = data.qpos_mut();
            for (s, spec) in slots.iter().zip(scenario.robots.iter()) {
                qpos[s.qpos_root..s.qpos_root + 3].copy_from_slice(&spec.base_position);
                qpos[s.qpos_root + 3..s.qpos_root + 7]
                    .copy_from_slice(&mujoco_from_xyzw([0.0, 0.0, 0.0, 1.0]));
                for j in 0..12 {
                    qpos[s.qpos_j[j]] = spec.joint_positions[j];
                }
            }
        }
        data.forward();
        let seed = scenario.seed;
        let mut world = World {
            data,
            kinds,
            slots,
            commands: vec![RobotCommand::default(); n],
            applied_tau: vec![[0.0; 12]; n],
            history: (0..n)
                .map(|_| VecDeque::with_capacity(latency + 1))
                .collect(),
            last_read_tick: vec![None; n],
            tick: 0,
            // Separate streams so turning noise on does not change the force sequence.
            force_rng: ChaCha8Rng::seed_from_u64(seed ^ 0x0F0F_F00D_0000_0001),
            noise_rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5E45_0000_0000_0002),
            payload_force: [0.0; 3],
            force_period_ticks,
            payload_body,
            rod_ids,
            obstacle_geoms,
            mover_geoms,
            foot_of_geom,
            robot_of_geom,
            foot_force: vec![[0.0; 4]; n],
            foot_contact: vec![[false; 4]; n],
            touchdowns: Vec::new(),
            xml,
            scenario,
        };
        world.update_contacts();
        world.resample_force();
        for i in 0..n {
            let s = world.make_state(i);
            world.history[i].push_back(s);
        }
        Ok(world)
    }

    /// The scenario this world was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The generated MJCF text (for inspection and debugging).
    pub fn mjcf(&self) -> &str {
        &self.xml
    }

    /// Number of robots.
    pub fn num_robots(&self) -> usize {
        self.slots.len()
    }

    /// Kind of robot `i`.
    pub fn kind(&self, i: usize) -> RobotKind {
        self.kinds[i]
    }

    /// Control ticks done.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.data.time()
    }

    /// MuJoCo's data (read-only), for metrics the accessors here do not cover.
    pub fn mj_data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// The HAL of robot `i` for this tick: read its state, write its command.
    ///
    /// # Panics
    /// If `i` is not a robot index (a programming error, not a run-time condition).
    pub fn robot(&mut self, i: usize) -> SimRobot<'_> {
        assert!(i < self.slots.len(), "robot index {i} out of range");
        SimRobot {
            world: self,
            robot: i,
        }
    }

    /// Sets the command robot `i`'s motors apply from the next tick on (as `Hal::write_command`).
    pub fn set_command(&mut self, i: usize, command: &RobotCommand) -> Result<(), ErrorKind> {
        if i >= self.slots.len() {
            return Err(ErrorKind::InvalidConfig);
        }
        if !command.is_finite() || command.motors.iter().any(|m| m.kp < 0.0 || m.kd < 0.0) {
            return Err(ErrorKind::OutOfRange);
        }
        self.commands[i] = *command;
        Ok(())
    }

    /// Advances one control tick: `substeps` physics steps with the motor model applied at each.
    pub fn step(&mut self) {
        for _ in 0..self.scenario.physics.substeps {
            for i in 0..self.slots.len() {
                let s = &self.slots[i];
                let mut tau = [0.0; 12];
                {
                    let qpos = self.data.qpos();
                    let qvel = self.data.qvel();
                    for j in 0..12 {
                        tau[j] = motor_torque(
                            &self.commands[i].motors[j],
                            qpos[s.qpos_j[j]],
                            qvel[s.qvel_j[j]],
                            s.tau_max[j],
                            s.dq_max[j],
                        );
                    }
                }
                let act = s.act;
                let ctrl = self.data.ctrl_mut();
                for j in 0..12 {
                    ctrl[act[j]] = tau[j];
                }
                self.applied_tau[i] = tau;
            }
            self.data.step();
        }
        self.tick += 1;
        self.update_contacts();
        if self.tick.is_multiple_of(self.force_period_ticks) {
            self.resample_force();
        }
        let latency = self.scenario.sensors.latency_ticks;
        for i in 0..self.slots.len() {
            let s = self.make_state(i);
            let h = &mut self.history[i];
            if h.len() > latency {
                h.pop_front();
            }
            h.push_back(s);
        }
    }

    fn resample_force(&mut self) {
        let Some(body) = self.payload_body else {
            return;
        };
        let Some(team) = self.scenario.team else {
            return;
        };
        for k in 0..3 {
            let (lo, hi) = (team.force.min_n[k], team.force.max_n[k]);
            let u: f64 = self.force_rng.random::<f64>();
            self.payload_force[k] = lo + (hi - lo) * u;
        }
        let frc = self.payload_force;
        let x = &mut self.data.xfrc_applied_mut()[body];
        x[..3].copy_from_slice(&frc);
        x[3..].copy_from_slice(&[0.0; 3]);
    }

    fn update_contacts(&mut self) {
        let n = self.slots.len();
        let mut force = vec![[0.0; 4]; n];
        let mut pos = vec![[[0.0; 3]; 4]; n];
        let ncon = self.data.ncon() as usize;
        for c in 0..ncon {
            let con = &self.data.contact()[c];
            let foot = [con.geom1, con.geom2].iter().find_map(|&g| {
                usize::try_from(g)
                    .ok()
                    .and_then(|g| self.foot_of_geom.get(g).copied().flatten())
            });
            if let Some((i, leg)) = foot {
                let fc = self.data.contact_force(c);
                force[i][leg] += fc[0].abs();
                pos[i][leg] = con.pos;
            }
        }
        let t = self.data.time();
        for i in 0..n {
            for leg in 0..4 {
                let now = force[i][leg] > CONTACT_THRESHOLD_N;
                if now && !self.foot_contact[i][leg] {
                    self.touchdowns.push(Touchdown {
                        time_s: t,
                        robot: i,
                        leg,
                        position: pos[i][leg],
                    });
                }
                self.foot_contact[i][leg] = now;
            }
        }
        self.foot_force = force;
    }

    fn make_state(&mut self, i: usize) -> RobotState {
        let s = &self.slots[i];
        let sn = self.scenario.sensors;
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let rng = &mut self.noise_rng;
        let mut noise = |std: f64| if std > 0.0 { std * gauss(rng) } else { 0.0 };
        let mut state = RobotState {
            tick: self.tick,
            timestamp_ns: (self.tick as f64 * 1e9 / self.scenario.physics.control_rate_hz).round()
                as u64,
            ..RobotState::default()
        };
        for j in 0..12 {
            let m = &mut state.motors[j];
            m.q = (qpos[s.qpos_j[j]] + noise(sn.q_std)) as f32;
            m.dq = (qvel[s.qvel_j[j]] + noise(sn.dq_std)) as f32;
            m.tau_est = self.applied_tau[i][j] as f32;
            m.temperature_c = Some(30.0);
            m.mode = self.commands[i].motors[j].mode;
        }
        let qr = s.qpos_root;
        let quat = rotation_from_mujoco(&qpos[qr + 3..qr + 7]);
        let quat = if sn.quat_std_rad > 0.0 {
            let d = nalgebra::Vector3::new(
                noise(sn.quat_std_rad),
                noise(sn.quat_std_rad),
                noise(sn.quat_std_rad),
            );
            quat * nalgebra::UnitQuaternion::from_scaled_axis(d)
        } else {
            quat
        };
        state.imu.quaternion_xyzw = xyzw(&quat).map(|x| x as f32);
        let vr = s.qvel_root;
        for k in 0..3 {
            // MuJoCo's free-joint angular velocity is already in the body frame, like a gyro.
            state.imu.gyroscope[k] = (qvel[vr + 3 + k] + noise(sn.gyro_std)) as f32;
        }
        let sd = self.data.sensordata();
        for k in 0..3 {
            state.imu.accelerometer[k] = (sd[s.accel_adr + k] + noise(sn.accel_std)) as f32;
        }
        for leg in 0..4 {
            state.foot_force[leg] =
                (self.foot_force[i][leg] + noise(sn.foot_force_std)).max(0.0) as f32;
        }
        state
    }

    /// Base configuration and velocity of robot `i` in the project's (Pinocchio) convention:
    /// q = [p_world, quat (x, y, z, w), q_j], v = [v_base_local, ω_base_local, dq]. Ground truth.
    pub fn robot_q_v(&self, i: usize) -> (quad_model::ConfigVector, quad_model::TangentVector) {
        let s = &self.slots[i];
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let mut q = quad_model::ConfigVector::zeros();
        let mut v = quad_model::TangentVector::zeros();
        let r = s.qpos_root;
        q[0] = qpos[r];
        q[1] = qpos[r + 1];
        q[2] = qpos[r + 2];
        let wxyz = &qpos[r + 3..r + 7];
        q.fixed_rows_mut::<4>(3)
            .copy_from_slice(&xyzw_from_mujoco(wxyz));
        let quat = rotation_from_mujoco(wxyz);
        let vr = s.qvel_root;
        // MuJoCo's free joint: linear velocity in world, angular in body; Pinocchio: both in body.
        let v_world = nalgebra::Vector3::new(qvel[vr], qvel[vr + 1], qvel[vr + 2]);
        let v_local = quat.inverse() * v_world;
        v[0] = v_local.x;
        v[1] = v_local.y;
        v[2] = v_local.z;
        v[3] = qvel[vr + 3];
        v[4] = qvel[vr + 4];
        v[5] = qvel[vr + 5];
        for j in 0..12 {
            q[7 + j] = qpos[s.qpos_j[j]];
            v[6 + j] = qvel[s.qvel_j[j]];
        }
        (q, v)
    }

    /// Base position (m) and orientation (quaternion x, y, z, w) of robot `i`. Ground truth.
    pub fn base_pose(&self, i: usize) -> ([f64; 3], [f64; 4]) {
        let (q, _) = self.robot_q_v(i);
        ([q[0], q[1], q[2]], [q[3], q[4], q[5], q[6]])
    }

    /// Payload position (m) and orientation (x, y, z, w), if there is a team. Ground truth.
    pub fn payload_pose(&self) -> Option<([f64; 3], [f64; 4])> {
        let b = self.payload_body?;
        let p = self.data.xpos()[b];
        Some((p, xyzw_from_mujoco(&self.data.xquat()[b])))
    }

    /// World positions of the rod's two attachment points (robot 0's and robot 1's anchors).
    pub fn rod_anchors(&self) -> Option<([f64; 3], [f64; 3])> {
        let (a, b) = self.rod_ids?;
        let xs = self.data.site_xpos();
        Some((xs[a], xs[b]))
    }

    /// |distance between the rod's attachment points − nominal rod length| (m), if a team.
    pub fn rod_length_error_m(&self) -> Option<f64> {
        let (a, b) = self.rod_anchors()?;
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        Some((d - self.scenario.team?.rod.length_m).abs())
    }

    /// Current external force on the payload (N, world).
    pub fn payload_force(&self) -> [f64; 3] {
        self.payload_force
    }

    /// Normal contact force on each foot of robot `i` (N), ground truth of the last physics step.
    pub fn foot_forces(&self, i: usize) -> [f64; 4] {
        self.foot_force[i]
    }

    /// Which feet of robot `i` are in contact (normal force above [`CONTACT_THRESHOLD_N`]).
    pub fn foot_contacts(&self, i: usize) -> [bool; 4] {
        self.foot_contact[i]
    }

    /// Every touchdown so far, in time order.
    pub fn touchdowns(&self) -> &[Touchdown] {
        &self.touchdowns
    }

    /// Contacts of moving geometry other than the feet (a knee, a trunk, the rod or the payload
    /// touching terrain or an obstacle): the number of such contacts at the last physics step.
    pub fn non_foot_contacts(&self) -> usize {
        self.non_foot_contact_pairs().count()
    }

    /// The contacts of [`World::non_foot_contacts`] that are robot `i`'s: a non-foot part of it
    /// touching something, or the rod or the payload touching something (the team's bodies
    /// count against every robot). Another robot's knee on a stone is not robot `i`'s fall.
    pub fn non_foot_contacts_of(&self, i: usize) -> usize {
        self.non_foot_contact_pairs()
            .filter(|gs| self.concerns_robot(gs, i))
            .count()
    }

    /// The MJCF names of the two geoms of each contact of [`World::non_foot_contacts_of`].
    pub fn non_foot_contact_names_of(&self, i: usize) -> Vec<(String, String)> {
        self.non_foot_contact_pairs()
            .filter(|gs| self.concerns_robot(gs, i))
            .map(|[a, b]| (self.geom_name(a), self.geom_name(b)))
            .collect()
    }

    /// Whether contact `gs` is robot `i`'s ([`World::non_foot_contacts_of`]).
    fn concerns_robot(&self, gs: &[usize; 2], i: usize) -> bool {
        let owners = gs.map(|g| self.robot_of_geom[g]);
        owners.contains(&Some(i)) || owners == [None, None]
    }

    /// The geom pairs of the contacts of [`World::non_foot_contacts`].
    fn non_foot_contact_pairs(&self) -> impl Iterator<Item = [usize; 2]> + '_ {
        let ncon = self.data.ncon() as usize;
        let contype = self.data.model().geom_contype();
        self.data.contact()[..ncon]
            .iter()
            .map(|c| [c.geom1 as usize, c.geom2 as usize])
            .filter(move |gs| {
                gs.iter().any(|&g| contype[g] == 2)
                    && gs.iter().all(|&g| self.foot_of_geom[g].is_none())
            })
    }

    fn geom_name(&self, g: usize) -> String {
        self.data
            .model()
            .id_to_name(MjtObjBase::mjOBJ_GEOM, g)
            .unwrap_or("?")
            .to_string()
    }

    /// The MJCF names of the two geoms of each contact counted by [`World::non_foot_contacts`]
    /// (what touched what: a calf on a stone's edge, a trunk on an obstacle).
    pub fn non_foot_contact_names(&self) -> Vec<(String, String)> {
        self.non_foot_contact_pairs()
            .map(|[a, b]| (self.geom_name(a), self.geom_name(b)))
            .collect()
    }

    /// World position of foot `leg` of robot `i` (centre of the foot sphere, m).
    pub fn foot_position(&self, i: usize, leg: usize) -> [f64; 3] {
        self.data.geom_xpos()[self.slots[i].foot_geoms[leg]]
    }

    /// Smallest signed distance between any moving geom (robot parts, rod, payload) and any
    /// obstacle, searched up to `dist_max_m`; `None` when there are no obstacles or nothing is
    /// closer than `dist_max_m`.
    pub fn min_obstacle_distance(&mut self, dist_max_m: f64) -> Option<Clearance> {
        let mut best: Option<(f64, usize, usize)> = None;
        for (k, &og) in self.obstacle_geoms.iter().enumerate() {
            for &mg in &self.mover_geoms {
                let d = self.data.geom_distance(mg, og, dist_max_m, None);
                if d < dist_max_m && best.is_none_or(|b| d < b.0) {
                    best = Some((d, mg, k));
                }
            }
        }
        best.map(|(d, mg, k)| Clearance {
            distance_m: d,
            mover: self
                .data
                .model()
                .id_to_name(MjtObjBase::mjOBJ_GEOM, mg)
                .unwrap_or("?")
                .to_string(),
            obstacle: k,
        })
    }

    /// Smallest signed distance (m, negative when penetrating) from each moving body to each
    /// obstacle, searched up to `dist_max_m`: per obstacle (in the scenario's order)
    /// `[payload, rod, robot 0, robot 1]` (a robot's geoms are its trunk, legs and feet), `None`
    /// where nothing is closer than `dist_max_m`.
    pub fn clearances(&mut self, dist_max_m: f64) -> Vec<[Option<f64>; 4]> {
        let mut all = Vec::with_capacity(self.obstacle_geoms.len());
        for &og in &self.obstacle_geoms {
            let mut out = [None::<f64>; 4];
            for &mg in &self.mover_geoms {
                let name = self
                    .data
                    .model()
                    .id_to_name(MjtObjBase::mjOBJ_GEOM, mg)
                    .unwrap_or("");
                let body = if name.starts_with("payload") {
                    0
                } else if name.starts_with("rod") {
                    1
                } else if name.starts_with("r0_") {
                    2
                } else if name.starts_with("r1_") {
                    3
                } else {
                    continue;
                };
                let d = self.data.geom_distance(mg, og, dist_max_m, None);
                if d < dist_max_m && out[body].is_none_or(|b| d < b) {
                    out[body] = Some(d);
                }
            }
            all.push(out);
        }
        all
    }

    /// 64-bit FNV-1a hash of the physical state (time, qpos, qvel, act, applied forces) bit
    /// patterns: equal hashes after the same number of ticks mean a bit-identical run.
    pub fn state_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: f64| {
            for b in x.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(self.data.time());
        self.data.qpos().iter().for_each(|&x| eat(x));
        self.data.qvel().iter().for_each(|&x| eat(x));
        self.data.act().iter().for_each(|&x| eat(x));
        self.payload_force.iter().for_each(|&x| eat(x));
        h
    }

    /// The sample robot `i`'s sensors deliver now (with latency and noise), without the HAL's
    /// "new sample only" rule (for the UDP server, which sends one per tick anyway).
    pub fn sensor_state(&self, i: usize) -> RobotState {
        self.history[i].front().copied().unwrap_or_default()
    }

    fn read_state_of(&mut self, i: usize, out: &mut RobotState) -> Result<(), ErrorKind> {
        let Some(s) = self.history[i].front() else {
            return Err(ErrorKind::Timeout);
        };
        if self.last_read_tick[i].is_some_and(|t| s.tick <= t) {
            return Err(ErrorKind::Stale);
        }
        *out = *s;
        self.last_read_tick[i] = Some(s.tick);
        Ok(())
    }
}

/// One simulated robot seen through the HAL (borrowed from the [`World`] for a tick).
pub struct SimRobot<'w> {
    world: &'w mut World,
    robot: usize,
}

impl SimRobot<'_> {
    /// Advances the whole world one control tick (as [`World::step`]); for code that holds only
    /// this handle, such as a HAL test harness.
    pub fn step_world(&mut self) {
        self.world.step();
    }

    /// The command this robot's motors are executing (the last one accepted).
    pub fn applied_command(&self) -> RobotCommand {
        self.world.commands[self.robot]
    }
}

impl hal::ErrorType for SimRobot<'_> {
    type Error = ErrorKind;
}

impl Hal for SimRobot<'_> {
    /// The sample of the last tick (or `latency_ticks` older); `Stale` until the world steps.
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), ErrorKind> {
        self.world.read_state_of(self.robot, out)
    }

    /// Sets the command the motors apply from the next [`World::step`] on.
    fn write_command(&mut self, command: &RobotCommand) -> Result<(), ErrorKind> {
        self.world.set_command(self.robot, command)
    }

    fn max_blocking_ns(&self) -> u64 {
        // Both calls are memory copies; stepping happens in World::step, outside the HAL calls.
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hal::MotorCommand;

    #[test]
    fn the_motor_law_is_the_hybrid_command_clamped_to_torque_and_speed() {
        let (tau_max, dq_max) = (30.0, 20.0);
        // Unclamped hybrid law.
        let c = MotorCommand::servo(1.0, 0.5, 2.0, 10.0, 1.0);
        let expected = 2.0 + 10.0 * (1.0 - 0.8) + 1.0 * (0.5 - 0.1);
        assert!((motor_torque(&c, 0.8, 0.1, tau_max, dq_max) - expected).abs() < 1e-6);
        // Peak torque clamp, both signs.
        let c = MotorCommand::servo(0.0, 0.0, 100.0, 0.0, 0.0);
        assert_eq!(motor_torque(&c, 0.0, 0.0, tau_max, dq_max), tau_max);
        let c = MotorCommand::servo(0.0, 0.0, -100.0, 0.0, 0.0);
        assert_eq!(motor_torque(&c, 0.0, 0.0, tau_max, dq_max), -tau_max);
        // Torque–speed curve: full torque to half the no-load speed, none at it, linear between.
        let c = MotorCommand::servo(0.0, 0.0, 100.0, 0.0, 0.0);
        assert_eq!(
            motor_torque(&c, 0.0, 0.5 * dq_max, tau_max, dq_max),
            tau_max
        );
        assert!(
            (motor_torque(&c, 0.0, 0.75 * dq_max, tau_max, dq_max) - 0.5 * tau_max).abs() < 1e-9
        );
        assert_eq!(motor_torque(&c, 0.0, dq_max, tau_max, dq_max), 0.0);
        assert_eq!(motor_torque(&c, 0.0, 2.0 * dq_max, tau_max, dq_max), 0.0);
        // Braking against the motion keeps full torque.
        assert_eq!(motor_torque(&c, 0.0, -dq_max, tau_max, dq_max), tau_max);
        // Damping mode: −Kd·dq, nothing else.
        let d = MotorCommand {
            q: 5.0,
            tau: 9.0,
            kp: 50.0,
            ..MotorCommand::damping(2.0)
        };
        assert_eq!(motor_torque(&d, 0.0, 1.5, tau_max, dq_max), -3.0);
        // Non-finite arithmetic never reaches the actuator.
        let c = MotorCommand::servo(f32::MAX, 0.0, f32::MAX, f32::MAX, 0.0);
        assert!(motor_torque(&c, f64::NEG_INFINITY, 0.0, tau_max, dq_max).is_finite());
    }

    #[test]
    fn the_payload_force_stays_in_range_and_is_redrawn_at_the_configured_period() {
        use crate::scenario::{ForceSpec, PayloadSpec, TeamSpec};
        let team = TeamSpec {
            payload: PayloadSpec {
                mass_kg: 5.0,
                ..PayloadSpec::PAPER
            },
            ..TeamSpec::paper(ForceSpec {
                min_n: [-1.0, 2.0, -15.0],
                max_n: [1.0, 3.0, 15.0],
                resample_period_s: 0.1,
            })
        };
        let scn = Scenario::team([RobotKind::Go1, RobotKind::Go1], 0.3, team);
        let mut world = World::new(scn).unwrap();
        let mut changes = 0;
        let mut last = world.payload_force();
        for _ in 0..800 {
            world.step();
            let f = world.payload_force();
            assert!(
                (-1.0..=1.0).contains(&f[0])
                    && (2.0..=3.0).contains(&f[1])
                    && (-15.0..=15.0).contains(&f[2])
            );
            if f != last {
                changes += 1;
                // Redrawn only on multiples of 80 ticks (0.1 s at 800 Hz).
                assert_eq!(world.tick() % 80, 0);
            }
            // The force really acts on the payload body.
            let b = world.payload_body.unwrap();
            assert_eq!(&world.data.xfrc_applied()[b][..3], &f[..]);
            last = f;
        }
        assert_eq!(changes, 10);
    }

    #[test]
    fn a_ramp_is_a_turned_box_whose_top_face_joins_its_two_edges() {
        use crate::scenario::Ramp;
        let mut scn = Scenario::single(RobotKind::Go1, 0.3);
        // 15° up along +x from (1, 0) to (2, tan 15°), 0.2 m thick.
        let rise = 15f64.to_radians().tan();
        let ramp = Ramp {
            x_m: [1.0, 2.0],
            y_m: [-0.5, 0.5],
            z_m: [0.0, rise],
            thickness_m: 0.2,
        };
        scn.ramps.push(ramp);
        let world = World::new(scn).unwrap();
        let m = world.mj_data().model();
        let g = m.name_to_id(MjtObjBase::mjOBJ_GEOM, "ramp_0").unwrap();
        let c = world.mj_data().geom_xpos()[g];
        let r = world.mj_data().geom_xmat()[g];
        let half = m.geom_size()[g];
        // Both ends of the top face's centre line: centre ± a·x_axis + (t/2)·z_axis (columns of
        // the row-major rotation).
        for (sign, x, z) in [(-1.0, 1.0, 0.0), (1.0, 2.0, rise)] {
            let px = c[0] + sign * half[0] * r[0] + half[2] * r[2];
            let pz = c[2] + sign * half[0] * r[6] + half[2] * r[8];
            assert!((px - x).abs() < 1e-9 && (pz - z).abs() < 1e-9, "{px} {pz}");
        }
        assert!((ramp.height_at(1.5) - rise / 2.0).abs() < 1e-12);
        assert!((ramp.normal()[2] - 15f64.to_radians().cos()).abs() < 1e-12);
        // A scenario without ramps writes none.
        let plain = World::new(Scenario::single(RobotKind::Go1, 0.3)).unwrap();
        assert!(!plain.mjcf().contains("ramp"));
    }

    #[test]
    fn the_payload_takes_its_given_inertia_or_a_solid_boxs() {
        use crate::scenario::{ForceSpec, PayloadSpec, TeamSpec};
        let inertia_of = |payload: PayloadSpec| {
            let team = TeamSpec {
                payload,
                ..TeamSpec::paper(ForceSpec::NONE)
            };
            let world = World::new(Scenario::team([RobotKind::Go1; 2], 0.3, team)).unwrap();
            let m = world.mj_data().model();
            let b = m.name_to_id(MjtObjBase::mjOBJ_BODY, "payload").unwrap();
            m.body_inertia()[b]
        };
        let solid = inertia_of(PayloadSpec::PAPER);
        let expected = PayloadSpec::PAPER.principal_inertia_kgm2();
        // 10 kg, half extents 0.1, 0.1, 0.05: (0.01 + 0.0025)·10/3 about x and y.
        assert!((expected[0] - 0.125 / 3.0).abs() < 1e-12);
        for k in 0..3 {
            assert!((solid[k] - expected[k]).abs() < 1e-9);
        }
        let given = inertia_of(PayloadSpec {
            inertia_kgm2: Some([0.05, 0.06, 0.07]),
            ..PayloadSpec::PAPER
        });
        for (k, want) in [0.05, 0.06, 0.07].into_iter().enumerate() {
            assert!((given[k] - want).abs() < 1e-9, "{given:?}");
        }
    }
}
