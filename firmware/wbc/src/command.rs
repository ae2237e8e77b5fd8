//! The per-motor hybrid command {q, q̇, τ, Kp, Kd} the controller hands to the HAL, in f32, and
//! the safe command it sends when it has no valid solution.

use hal::{MotorCommand, RobotCommand};
use quad_model::{ConfigVector, NJ};

use crate::messages::{WbcReference, bounded};
use crate::settings::WbcSettings;

/// The safe command: motor PD towards the planned joint angles with no torque.
pub(crate) fn safe_command(settings: &WbcSettings, q_opt: &ConfigVector) -> RobotCommand {
    let mut command = RobotCommand::damping(settings.safe_kd as f32);
    for (j, m) in command.motors.iter_mut().enumerate() {
        let qj = q_opt[7 + j];
        // Only a sane target: a huge finite f64 would become ±∞ as f32.
        if bounded(qj) {
            *m = MotorCommand::servo(
                qj as f32,
                0.0,
                0.0,
                settings.safe_kp as f32,
                settings.safe_kd as f32,
            );
        }
    }
    command
}

/// Writes the hybrid command of a solved tick into `command`: the plan's joint angles and rates
/// as set-points, `tau` as feed-forward, the stance or swing motor gains by each leg's contact.
pub(crate) fn hybrid_command(
    settings: &WbcSettings,
    reference: &WbcReference,
    tau: &[f64; NJ],
    command: &mut RobotCommand,
) {
    for (j, motor) in command.motors.iter_mut().enumerate() {
        let leg = j / 3;
        let (kp, kd) = if reference.contact[leg] {
            (settings.stance_motor_kp, settings.stance_motor_kd)
        } else {
            (settings.swing_motor_kp, settings.swing_motor_kd)
        };
        *motor = MotorCommand::servo(
            reference.q_opt[7 + j] as f32,
            reference.v_opt[6 + j] as f32,
            tau[j] as f32,
            kp as f32,
            kd as f32,
        );
    }
}
