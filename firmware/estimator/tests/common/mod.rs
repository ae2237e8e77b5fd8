//! Synthetic robot for the estimator's tests: a base following a prescribed motion over feet
//! held at given world points, with the joint angles and rates that motion implies (leg inverse
//! kinematics on `quad_model`), and the IMU and encoder readings a perfect robot would give.
//! A stance foot (zero prescribed velocity) is a sphere rolling without slipping, as MuJoCo's
//! feet are: its centre moves at ω_calf × r ẑ.
#![allow(dead_code)]

use hal::RobotState;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use quad_model::{ConfigVector, Data, Model, TangentVector, compute_foot_jacobians};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Control period of the firmware, s.
pub const DT: f64 = 1.0 / 800.0;
/// Standard gravity, m/s² (the model's).
pub const G: f64 = 9.81;

/// A base pose and twist (world) over feet at world points; `q`, `v` are kept consistent.
pub struct Synthetic {
    pub model: Model,
    data: Data,
    pub position: Vector3<f64>,
    pub rotation: UnitQuaternion<f64>,
    /// Base velocity, world frame, m/s.
    pub velocity: Vector3<f64>,
    /// Base acceleration, world frame, m/s².
    pub acceleration: Vector3<f64>,
    /// Angular velocity, base frame, rad/s.
    pub omega: Vector3<f64>,
    /// Where each foot point is (world); a foot with a velocity moves with it.
    pub feet: [Vector3<f64>; 4],
    /// Foot velocities, world, m/s (zero in stance).
    pub foot_velocity: [Vector3<f64>; 4],
    /// The rolling velocity of each stance foot's centre, ω_calf × r ẑ (world), m/s.
    pub rolling_velocity: [Vector3<f64>; 4],
    pub joints: [f64; 12],
    pub joint_rates: [f64; 12],
    pub rng: ChaCha8Rng,
    /// Noise standard deviations: accelerometer m/s², encoder angle rad, encoder rate rad/s.
    pub accel_std: f64,
    pub q_std: f64,
    pub dq_std: f64,
}

impl Synthetic {
    /// Go1 standing at `height` with yaw `yaw` (rad), feet where its standing pose puts them.
    pub fn go1_standing(height: f64, yaw: f64) -> Self {
        let model = Model::go1();
        let mut data = Data::new(&model);
        let q = model.standing_configuration(height);
        // Feet on the ground (sphere centres one radius above z = 0) from the level pose; the
        // base is then tilted and turned over them.
        compute_foot_jacobians(&model, &mut data, &q);
        let feet = data.foot_position;
        let rotation = UnitQuaternion::from_euler_angles(0.02, -0.03, yaw);
        let mut joints = [0.0; 12];
        for j in 0..12 {
            joints[j] = q[7 + j];
        }
        let mut s = Synthetic {
            model,
            data,
            position: Vector3::new(q[0], q[1], q[2]),
            rotation,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            omega: Vector3::zeros(),
            feet,
            foot_velocity: [Vector3::zeros(); 4],
            rolling_velocity: [Vector3::zeros(); 4],
            joints,
            joint_rates: [0.0; 12],
            rng: ChaCha8Rng::seed_from_u64(7),
            accel_std: 0.0,
            q_std: 0.0,
            dq_std: 0.0,
        };
        s.solve_legs();
        s
    }

    pub fn q(&self) -> ConfigVector {
        let mut q = ConfigVector::zeros();
        q[0] = self.position.x;
        q[1] = self.position.y;
        q[2] = self.position.z;
        q[3] = self.rotation.i;
        q[4] = self.rotation.j;
        q[5] = self.rotation.k;
        q[6] = self.rotation.w;
        for j in 0..12 {
            q[7 + j] = self.joints[j];
        }
        q
    }

    pub fn rotation_matrix(&self) -> Matrix3<f64> {
        *self.rotation.to_rotation_matrix().matrix()
    }

    /// Joint angles putting every foot at its world point (Newton on each leg's 3 joints), and
    /// joint rates giving each foot its world velocity under the base twist.
    pub fn solve_legs(&mut self) {
        let mut q = self.q();
        quad_model::solve_feet_positions(
            &self.model,
            &mut self.data,
            &mut q,
            &self.feet,
            20,
            1e-13,
        )
        .expect("leg singular in a test pose");
        for j in 0..12 {
            self.joints[j] = q[7 + j];
        }
        let mut v = TangentVector::zeros();
        let v_base = self.rotation.inverse() * self.velocity;
        for a in 0..3 {
            v[a] = v_base[a];
            v[3 + a] = self.omega[a];
        }
        // The rolling velocity depends on the joint rates it changes: a fixed point, contracting
        // by about r / leg length ≈ 0.07 per pass.
        for _ in 0..8 {
            let target: [Vector3<f64>; 4] =
                core::array::from_fn(|i| self.foot_velocity[i] + self.rolling_velocity[i]);
            quad_model::solve_feet_velocities(&self.data, &mut v, &target)
                .expect("leg singular in a test pose");
            for j in 0..12 {
                self.joint_rates[j] = v[6 + j];
            }
            self.rolling_velocity = core::array::from_fn(|leg| {
                if self.foot_velocity[leg] != Vector3::zeros() {
                    return Vector3::zeros();
                }
                let mut omega = self.omega;
                for k in 0..3 {
                    let j = 3 * leg + k;
                    omega +=
                        self.data.b_r_body[j + 1] * self.model.joint(j).axis * self.joint_rates[j];
                }
                (self.rotation * omega).cross(&Vector3::new(0.0, 0.0, self.model.foot_radius()))
            });
        }
    }

    /// Advances the motion by `dt` (exact for constant velocity and angular velocity).
    pub fn advance(&mut self, dt: f64) {
        self.position += self.velocity * dt + 0.5 * self.acceleration * dt * dt;
        self.velocity += self.acceleration * dt;
        self.rotation *= UnitQuaternion::from_scaled_axis(self.omega * dt);
        for leg in 0..4 {
            self.feet[leg] += (self.foot_velocity[leg] + self.rolling_velocity[leg]) * dt;
        }
        self.solve_legs();
    }

    fn gauss(&mut self, std: f64) -> f64 {
        use rand::Rng;
        if std == 0.0 {
            return 0.0;
        }
        let u1: f64 = self.rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = self.rng.random::<f64>();
        std * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// The HAL sample of the current instant (with the configured noise).
    pub fn state(&mut self) -> RobotState {
        let mut state = RobotState::default();
        let specific_force =
            self.rotation.inverse() * (self.acceleration + Vector3::new(0.0, 0.0, G));
        state.imu.quaternion_xyzw = [
            self.rotation.i as f32,
            self.rotation.j as f32,
            self.rotation.k as f32,
            self.rotation.w as f32,
        ];
        for a in 0..3 {
            state.imu.gyroscope[a] = self.omega[a] as f32;
            state.imu.accelerometer[a] = (specific_force[a] + self.gauss(self.accel_std)) as f32;
        }
        for j in 0..12 {
            state.motors[j].q = (self.joints[j] + self.gauss(self.q_std)) as f32;
            state.motors[j].dq = (self.joint_rates[j] + self.gauss(self.dq_std)) as f32;
        }
        state
    }
}
