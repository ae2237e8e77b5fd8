//! The per-motor hybrid command {q, q̇, τ, Kp, Kd} the controller hands to the HAL, in f32, and
//! the safe command it sends when it has no valid solution.

use hal::{MotorCommand, RobotCommand};
use quad_model::{ConfigVector, NJ};

use crate::law::ControlLaw;
use crate::messages::{WbcReference, bounded};
use crate::settings::WbcSettings;

/// The safe command: motor PD towards the planned joint angles, clamped into the model's joint
/// limits, with no torque. The clamp matters because this is the command for input that could
/// not be used: a plan angle of 1e5 rad is finite and "bounded", and Kp·(1e5 − q) would ask the
/// motor for its full torque toward an end stop.
pub(crate) fn safe_command(law: &ControlLaw, q_opt: &ConfigVector) -> RobotCommand {
    let settings = &law.settings;
    let limits = law.model.limits();
    let mut command = RobotCommand::damping(settings.safe_kd as f32);
    for (j, m) in command.motors.iter_mut().enumerate() {
        let qj = q_opt[7 + j];
        // Only a sane target: a huge finite f64 would become ±∞ as f32.
        if bounded(qj) {
            *m = MotorCommand::servo(
                qj.clamp(limits.q_min[j], limits.q_max[j]) as f32,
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

#[cfg(test)]
mod tests {
    use super::*;
    use quad_model::Model;

    #[test]
    fn issue13_safe_command_targets_are_clamped_to_joint_limits() {
        let model = Model::go1();
        let law = ControlLaw::new(&model, WbcSettings::default()).unwrap();
        let limits = *model.limits();
        let mut q_opt = model.standing_configuration(0.3);
        q_opt[7] = 1e5; // FR hip: the finding's 1e5 rad plan angle
        q_opt[8] = -1e5; // FR thigh
        q_opt[9] = 0.5 * (limits.q_min[2] + limits.q_max[2]); // FR calf, in range: unchanged
        let command = safe_command(&law, &q_opt);
        assert_eq!(command.motors[0].q, limits.q_max[0] as f32);
        assert_eq!(command.motors[1].q, limits.q_min[1] as f32);
        assert_eq!(command.motors[2].q, q_opt[9] as f32);
        for (j, m) in command.motors.iter().enumerate() {
            let q = f64::from(m.q);
            assert!(
                q >= limits.q_min[j] - 1e-6 && q <= limits.q_max[j] + 1e-6,
                "joint {j}: {q}"
            );
            assert_eq!(f64::from(m.kp), law.settings.safe_kp);
        }
    }
}
