//! A HAL of a robot standing still (the mock backend of the allocation test and of the latency
//! profiler): each read is a new sample of the model's standing configuration, the IMU level
//! and at rest (gravity on the accelerometer), stamped with `CLOCK_MONOTONIC`, unless it was
//! told to stay silent for some reads ([`StandingHal::silent_for`]); each write is counted and
//! otherwise dropped.

use hal::{ErrorKind, Hal, MotorState, RobotCommand, RobotState};
use quad_model::Model;

use hal::clock::monotonic_ns;

/// See the module docs.
pub struct StandingHal {
    sample: RobotState,
    reads: u64,
    silent_reads: core::ops::Range<u64>,
    writes: u64,
    last_command: RobotCommand,
}

impl StandingHal {
    /// `model` standing with its base `base_height_m` above the ground.
    pub fn new(model: &Model, base_height_m: f64) -> Self {
        let q = model.standing_configuration(base_height_m);
        let mut sample = RobotState::default();
        for (j, m) in sample.motors.iter_mut().enumerate() {
            *m = MotorState {
                q: q[7 + j] as f32,
                ..MotorState::default()
            };
        }
        sample.imu.quaternion_xyzw = [0.0, 0.0, 0.0, 1.0];
        sample.imu.accelerometer = [0.0, 0.0, 9.81];
        let weight = (model.total_mass() * 9.81 / 4.0) as f32;
        sample.foot_force = [weight; 4];
        StandingHal {
            sample,
            reads: 0,
            silent_reads: 0..0,
            writes: 0,
            last_command: RobotCommand::default(),
        }
    }

    /// The same robot, silent for the reads numbered `reads` (0 is the first): each of them
    /// fails with [`ErrorKind::Timeout`], as a robot not answering yet (or any more) does.
    pub fn silent_for(mut self, reads: core::ops::Range<u64>) -> Self {
        self.silent_reads = reads;
        self
    }

    /// Commands written.
    pub fn writes(&self) -> u64 {
        self.writes
    }

    /// The last command written.
    pub fn last_command(&self) -> &RobotCommand {
        &self.last_command
    }
}

impl hal::ErrorType for StandingHal {
    type Error = ErrorKind;
}

impl Hal for StandingHal {
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), ErrorKind> {
        let read = self.reads;
        self.reads += 1;
        if self.silent_reads.contains(&read) {
            return Err(ErrorKind::Timeout);
        }
        let now = monotonic_ns().max(self.sample.timestamp_ns + 1);
        self.sample.timestamp_ns = now;
        self.sample.tick += 1;
        *out = self.sample;
        Ok(())
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), ErrorKind> {
        self.writes += 1;
        self.last_command = *command;
        Ok(())
    }

    fn max_blocking_ns(&self) -> u64 {
        0
    }

    fn sample_clock_ns(&self) -> Option<u64> {
        Some(monotonic_ns().max(self.sample.timestamp_ns))
    }
}

/// A plan to stand at `q` (the configuration, 19) from `t_state_s` for `horizon_s` (s, the
/// firmware's sample clock): two nodes, no swings, each foot carrying a quarter of the weight.
/// What a planner that only stands publishes (the latency profiler, the tests).
pub fn standing_plan(
    model: &Model,
    q: &quad_model::ConfigVector,
    t_state_s: f64,
    horizon_s: f64,
    sequence: u64,
) -> robot_plan::PlanMessage {
    let mut data = quad_model::Data::new(model);
    quad_model::forward_kinematics(model, &mut data, q);
    let weight = model.total_mass() * model.gravity().norm();
    let mut plan = robot_plan::PlanMessage::EMPTY;
    plan.node_count = 2;
    plan.sequence = sequence;
    plan.t_state_s = t_state_s;
    plan.foot_radius_m = model.foot_radius();
    for (k, node) in plan.nodes[..2].iter_mut().enumerate() {
        node.t_s = t_state_s + k as f64 * horizon_s;
        node.q.copy_from_slice(q.as_slice());
        for leg in 0..quad_model::N_LEGS {
            node.f_grf_n[leg] = [0.0, 0.0, weight / quad_model::N_LEGS as f64];
            let p = quad_model::contact_point_from_foot_centre(
                &data.foot_position[leg],
                model.foot_radius(),
            );
            node.p_foot_m[leg] = [p.x, p.y, p.z];
            node.contact[leg] = 1;
        }
    }
    plan
}
