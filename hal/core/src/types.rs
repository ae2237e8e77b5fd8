//! State and command types shared by every backend.
//!
//! Values are `f32` because every wire format we talk to (Unitree UDP, MIT-mode CAN) carries
//! single precision or less; widening to `f64` happens in the model/WBC crates. Arrays are fixed
//! size so a whole sample or command is `Copy` and lives on the stack of a real-time loop.

/// Number of actuated joints of a quadruped: [`NUM_LEGS`] legs × (hip, thigh, calf).
///
/// The same number as `quad_model::NJ`; hal stays independent of the model crate, so the two are
/// tied by a compile-time assertion in `mra_wbc`, the crate that sees both.
pub const NUM_MOTORS: usize = NUM_LEGS * 3;

/// Number of legs (foot-force channels), in Unitree's order FR, FL, RR, RL.
///
/// The same number as `quad_model::N_LEGS`, tied to it by a compile-time assertion in `mra_wbc`
/// (hal does not depend on the model crate).
pub const NUM_LEGS: usize = 4;

/// Motor control mode.
///
/// The numeric values are Unitree's `mode` byte (legged_sdk `comm.h` comments and the
/// `unitree_legged_sdk` examples: 0x00 idle/damping, 0x0A servo / FOC closed loop, 0x08 reported
/// when the driver is overheated). MIT-mode CAN motors have no mode field; their backend maps
/// [`MotorMode::Damping`] to Kp = 0, τ = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MotorMode {
    /// Motor output off except viscous damping (Kd only, zero torque). The safe state.
    #[default]
    Damping,
    /// Hybrid position/velocity/torque control: τ = Kp(q_des − q) + Kd(dq_des − dq) + τ_ff.
    Servo,
    /// Reported by the motor driver when it protects itself from overheating (state only).
    Overheat,
    /// Any other mode byte a motor reported (state only; never commanded by this crate).
    Other(u8),
}

impl MotorMode {
    /// Unitree wire value of the damping mode.
    pub const DAMPING_BYTE: u8 = 0x00;
    /// Unitree wire value of the servo (FOC closed-loop) mode.
    pub const SERVO_BYTE: u8 = 0x0A;
    /// Unitree wire value reported by an overheated motor.
    pub const OVERHEAT_BYTE: u8 = 0x08;

    /// The Unitree mode byte.
    pub const fn to_byte(self) -> u8 {
        match self {
            MotorMode::Damping => Self::DAMPING_BYTE,
            MotorMode::Servo => Self::SERVO_BYTE,
            MotorMode::Overheat => Self::OVERHEAT_BYTE,
            MotorMode::Other(b) => b,
        }
    }

    /// Parses a Unitree mode byte (total: unknown bytes become [`MotorMode::Other`]).
    pub const fn from_byte(b: u8) -> Self {
        match b {
            Self::DAMPING_BYTE => MotorMode::Damping,
            Self::SERVO_BYTE => MotorMode::Servo,
            Self::OVERHEAT_BYTE => MotorMode::Overheat,
            other => MotorMode::Other(other),
        }
    }
}

/// Measured state of one motor, at the joint (after any gear ratio and direction mapping).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorState {
    /// Joint angle, rad.
    pub q: f32,
    /// Joint velocity, rad/s.
    pub dq: f32,
    /// Estimated joint torque (from motor current), N·m.
    pub tau_est: f32,
    /// Motor (winding or driver) temperature, °C; `None` when the backend cannot measure it
    /// (MIT replies of DLC 6), so "unknown" is never mistaken for a cool motor.
    pub temperature_c: Option<f32>,
    /// Mode the motor reports it is in ([`MotorMode::Overheat`] is the Unitree driver's own
    /// over-temperature protection).
    pub mode: MotorMode,
    /// Backend-specific fault code, `Some(0)` = the motor reports no fault, `None` = the backend
    /// has no fault code to report (Unitree's wire carries none besides the mode byte; MIT
    /// replies of DLC 6). MIT-mode AK motors: 1 over-temperature, 2 over-current,
    /// 3 over-voltage, 4 under-voltage, 5 encoder, 6 phase-current unbalance.
    pub fault: Option<u8>,
}

impl MotorState {
    /// True when the motor itself reports a fault: a nonzero fault code or the overheat mode.
    pub fn reports_fault(&self) -> bool {
        self.fault.is_some_and(|code| code != 0) || self.mode == MotorMode::Overheat
    }
}

/// The robot's battery as its management system (BMS) reports it; every field `None` when the
/// backend has no battery reading (the A1's LowState has no BMS block, CAN motors none at all).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Battery {
    /// State of charge, %, 0..=100.
    pub soc_percent: Option<f32>,
    /// Pack voltage, V (sum of the reported cell voltages).
    pub voltage_v: Option<f32>,
    /// Lowest reported cell voltage, V.
    pub min_cell_voltage_v: Option<f32>,
    /// Pack current, A, with the BMS's sign.
    pub current_a: Option<f32>,
    /// Highest reported battery temperature, °C.
    pub temperature_c: Option<f32>,
    /// The BMS's own status byte (vendor-specific; reported, not interpreted).
    pub status: Option<u8>,
}

impl Battery {
    /// True when every reported value is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.soc_percent,
            self.voltage_v,
            self.min_cell_voltage_v,
            self.current_a,
            self.temperature_c,
        ]
        .iter()
        .all(|v| v.is_none_or(f32::is_finite))
    }
}

/// Inertial measurement of the trunk IMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imu {
    /// Orientation of the IMU (body) frame in the world, unit quaternion in the project's one
    /// order **(x, y, z, w)**, scalar last — the order of `quad_model`'s `q[3..7]`, so it is
    /// copied into the model's configuration without reordering. Backends whose source uses
    /// another order convert at their boundary (Unitree's wire and MuJoCo are (w, x, y, z)).
    pub quaternion_xyzw: [f32; 4],
    /// Angular velocity in the body frame, rad/s.
    pub gyroscope: [f32; 3],
    /// Specific force (proper acceleration) in the body frame, m/s².
    pub accelerometer: [f32; 3],
}

impl Default for Imu {
    /// Identity orientation, at rest, no gravity reading (an IMU-less backend reports this).
    fn default() -> Self {
        Imu {
            quaternion_xyzw: [0.0, 0.0, 0.0, 1.0],
            gyroscope: [0.0; 3],
            accelerometer: [0.0; 3],
        }
    }
}

/// One state sample of the whole robot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotState {
    /// Sample counter of the source (robot MCU tick, simulator step, …), widened to 64 bits.
    /// Strictly increasing across successful [`crate::Hal::read_state`] calls.
    pub tick: u64,
    /// Monotonic time the sample was taken or received, ns, from a clock private to the
    /// backend (not wall time). Non-decreasing across successful reads.
    pub timestamp_ns: u64,
    /// Motors in Unitree order: index = 3·leg + joint, legs FR, FL, RR, RL, joints hip, thigh, calf.
    pub motors: [MotorState; NUM_MOTORS],
    /// Trunk IMU.
    pub imu: Imu,
    /// Foot contact force sensor readings FR, FL, RR, RL, in the sensor's raw units as reported
    /// (Unitree's are uncalibrated counts, roughly proportional to N). 0 when absent.
    pub foot_force: [f32; NUM_LEGS],
    /// The battery, as far as the backend reports it.
    pub battery: Battery,
}

impl RobotState {
    /// True when every floating-point field is finite (no NaN, no ±inf).
    pub fn is_finite(&self) -> bool {
        self.motors.iter().all(|m| {
            m.q.is_finite()
                && m.dq.is_finite()
                && m.tau_est.is_finite()
                && m.temperature_c.is_none_or(f32::is_finite)
        }) && self.battery.is_finite()
            && self.imu.quaternion_xyzw.iter().all(|x| x.is_finite())
            && self.imu.gyroscope.iter().all(|x| x.is_finite())
            && self.imu.accelerometer.iter().all(|x| x.is_finite())
            && self.foot_force.iter().all(|x| x.is_finite())
    }
}

/// Command for one motor: the hybrid joint command τ = Kp(q − q_meas) + Kd(dq − dq_meas) + τ.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorCommand {
    /// Requested mode. [`MotorMode::Damping`] ignores `q`, `dq`, `tau` and `kp`.
    pub mode: MotorMode,
    /// Desired joint angle, rad.
    pub q: f32,
    /// Desired joint velocity, rad/s.
    pub dq: f32,
    /// Feed-forward joint torque, N·m.
    pub tau: f32,
    /// Position gain, N·m/rad (≥ 0).
    pub kp: f32,
    /// Velocity gain, N·m·s/rad (≥ 0).
    pub kd: f32,
}

impl MotorCommand {
    /// Damping: Kd only, zero torque, zero position gain. The safe command.
    pub const fn damping(kd: f32) -> Self {
        MotorCommand {
            mode: MotorMode::Damping,
            q: 0.0,
            dq: 0.0,
            tau: 0.0,
            kp: 0.0,
            kd,
        }
    }

    /// A servo command with the given set-points and gains.
    pub const fn servo(q: f32, dq: f32, tau: f32, kp: f32, kd: f32) -> Self {
        MotorCommand {
            mode: MotorMode::Servo,
            q,
            dq,
            tau,
            kp,
            kd,
        }
    }

    /// True when every numeric field is finite.
    pub fn is_finite(&self) -> bool {
        self.q.is_finite()
            && self.dq.is_finite()
            && self.tau.is_finite()
            && self.kp.is_finite()
            && self.kd.is_finite()
    }
}

/// One batched command for all motors, written once per control tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotCommand {
    /// Motors in Unitree order (see [`RobotState::motors`]).
    pub motors: [MotorCommand; NUM_MOTORS],
}

impl RobotCommand {
    /// Every motor in damping with gain `kd` (N·m·s/rad).
    pub const fn damping(kd: f32) -> Self {
        RobotCommand {
            motors: [MotorCommand::damping(kd); NUM_MOTORS],
        }
    }

    /// True when every numeric field of every motor is finite.
    pub fn is_finite(&self) -> bool {
        self.motors.iter().all(MotorCommand::is_finite)
    }
}
