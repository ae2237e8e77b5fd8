//! The state estimator against MuJoCo ground truth: one Go1 on the MRA-WBC stand loop swaying
//! its base (a commanded oscillation of a few centimetres in x, y and z at 0.5–0.8 Hz, so the
//! base really moves), all four feet in stance. The estimator is fed only the HAL sample, with
//! encoder, IMU and orientation noise and two ticks of latency on, and the WBC runs on the
//! estimate (closed loop), as the firmware will. Ground truth (`World::robot_q_v`) is only
//! compared with.
#![allow(clippy::needless_range_loop)]

use hal::Hal;
use mra_wbc::{MraWbc, WbcReference, WbcSettings, WbcStatus};
use nalgebra::Vector3;
use sim::{RobotKind, Scenario, SensorSpec, World};
use state_estimator::{EstimatorSettings, EstimatorStatus, StateEstimator};
use std::f64::consts::TAU;

/// Sensor imperfections of the run: the Unitree-like figures the walking loop uses too
/// (encoder, IMU and attitude noise, two ticks of latency).
const SENSORS: SensorSpec = SensorSpec::unitree_like();

/// Commanded base sway: amplitude (m) and frequency (Hz) per world axis.
const SWAY: [(f64, f64); 3] = [(0.03, 0.6), (0.03, 0.5), (0.025, 0.8)];

/// Sway offset, velocity and acceleration of the base reference at time `t` (s).
fn sway(t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let mut p = Vector3::zeros();
    let mut v = Vector3::zeros();
    let mut a = Vector3::zeros();
    for (k, (amp, f)) in SWAY.iter().enumerate() {
        let w = TAU * f;
        // The amplitude ramps up linearly over the first second, so the sway starts from the
        // nominal pose without a jump in position; the terms under `t < 1` are the ramp's
        // derivatives.
        let ramp = (t / 1.0).min(1.0);
        p[k] = ramp * amp * (w * t).sin();
        v[k] = ramp * amp * w * (w * t).cos() + if t < 1.0 { amp * (w * t).sin() } else { 0.0 };
        a[k] = -ramp * amp * w * w * (w * t).sin()
            + if t < 1.0 {
                2.0 * amp * w * (w * t).cos()
            } else {
                0.0
            };
    }
    (p, v, a)
}

/// Sets the joints of the base reference `q_opt` (and their rates in `v_opt`) so that its feet
/// stay at `feet` (world): the sway must move the base over fixed feet, or the WBC's joint
/// tracking rows would hold the base back. Newton steps per leg from the previous reference
/// joints (they change by micro-radians per tick), then q̇ = −J_leg⁻¹·J_base·v_base.
fn keep_feet_at(
    model: &quad_model::Model,
    data: &mut quad_model::Data,
    q_opt: &mut quad_model::ConfigVector,
    v_opt: &mut quad_model::TangentVector,
    feet: &[Vector3<f64>; 4],
) {
    quad_model::solve_feet_positions(model, data, q_opt, feet, 3, 0.0)
        .expect("reference leg singular");
    quad_model::solve_feet_velocities(data, v_opt, &[Vector3::zeros(); 4])
        .expect("reference leg singular");
}

/// Figures of one run.
#[derive(Debug)]
struct Figures {
    velocity_rmse_mps: f64,
    velocity_base_rmse_mps: f64,
    height_max_error_m: f64,
    height_mean_abs_error_m: f64,
    horizontal_drift_end_m: f64,
    horizontal_drift_max_m: f64,
    distance_m: f64,
    foot_max_error_m: f64,
    true_speed_rms_mps: f64,
    degraded_ticks: u64,
    stayed_up: bool,
}

fn run(duration_s: f64, seed: u64) -> Figures {
    let kind = RobotKind::Go1;
    let mut scn = Scenario::single(kind, 0.30);
    scn.sensors = SENSORS;
    scn.seed = seed;
    let dt = scn.control_dt_s();
    let model = kind.model();
    let mut world = World::new(scn).unwrap();
    let mut wbc = MraWbc::new(&model, WbcSettings::default()).unwrap();
    let mut est = StateEstimator::new(&model, EstimatorSettings::default()).unwrap();
    let (q_start, _) = world.robot_q_v(0);
    // The start pose in the map: x, y are unobservable from proprioception, the height is not.
    est.set_base_position(Vector3::new(q_start[0], q_start[1], 0.0));
    let mut q_nominal = model.standing_configuration(0.30);
    q_nominal[0] = q_start[0];
    q_nominal[1] = q_start[1];
    let weight = model.total_mass() * 9.81;
    let mut data = quad_model::Data::new(&model);
    quad_model::forward_kinematics(&model, &mut data, &q_nominal);
    let feet_nominal = data.foot_position;
    let mut q_opt = q_nominal;
    let mut state = hal::RobotState::default();
    let ticks = (duration_s / dt).round() as usize;
    // Metrics after the first second (the sway ramps up, the estimate settles).
    let settle = (1.0 / dt) as usize;
    let (mut sv, mut svb, mut n) = (0.0, 0.0, 0.0);
    let (mut h_max, mut h_sum) = (0.0f64, 0.0);
    let (mut drift_max, mut drift_end) = (0.0f64, 0.0);
    let mut foot_max = 0.0f64;
    let mut speed_sq = 0.0;
    let mut distance = 0.0;
    let mut last_xy: Option<(f64, f64)> = None;
    let mut degraded = 0;
    let mut stayed_up = true;
    for k in 0..ticks {
        let t = k as f64 * dt;
        // Firmware's view: the HAL sample (noisy, 2 ticks old) into the estimator, its (q, v)
        // into the WBC.
        let mut fresh = world.robot(0).read_state(&mut state).is_ok();
        if k == 0 {
            fresh = true;
        }
        let status = if fresh {
            est.update(&state, [1.0; 4], [Some(0.0); 4], dt)
        } else {
            EstimatorStatus::Ok
        };
        assert!(status.is_ok(), "tick {k}: {status:?}");
        let (dp, dv, da) = sway(t);
        let mut v_opt = quad_model::TangentVector::zeros();
        for a in 0..3 {
            q_opt[a] = q_nominal[a] + dp[a];
            // The reference base is level, so its base frame is the world's.
            v_opt[a] = dv[a];
        }
        keep_feet_at(&model, &mut data, &mut q_opt, &mut v_opt, &feet_nominal);
        let mut reference = WbcReference::standing(q_opt, weight);
        reference.v_opt = v_opt;
        for a in 0..3 {
            reference.vdot_d[a] = da[a];
        }
        let out = wbc.tick(&est.q(), &est.v(), &reference, dt);
        if !matches!(
            out.diagnostics.status,
            WbcStatus::Ok | WbcStatus::ClfRelaxed
        ) {
            degraded += 1;
        }
        let command = out.command;
        world.robot(0).write_command(&command).unwrap();

        // Ground truth of this instant, compared with the estimate.
        let (q_true, v_true) = world.robot_q_v(0);
        if q_true[2] < 0.15 {
            stayed_up = false;
        }
        let r_true =
            quad_model::spatial::quaternion_to_matrix(q_true[3], q_true[4], q_true[5], q_true[6]);
        let v_base_true = Vector3::new(v_true[0], v_true[1], v_true[2]);
        let v_world_true = r_true * v_base_true;
        let xy_true = (q_true[0], q_true[1]);
        if let Some((x0, y0)) = last_xy {
            distance += ((xy_true.0 - x0).powi(2) + (xy_true.1 - y0).powi(2)).sqrt();
        }
        last_xy = Some(xy_true);
        if k >= settle {
            let e_v = est.base_velocity_world() - v_world_true;
            sv += e_v.norm_squared();
            svb += (est.base_velocity_base() - v_base_true).norm_squared();
            speed_sq += v_world_true.norm_squared();
            n += 1.0;
            let p = est.base_position();
            let e_h = (p.z - q_true[2]).abs();
            h_max = h_max.max(e_h);
            h_sum += e_h;
            drift_end = ((p.x - q_true[0]).powi(2) + (p.y - q_true[1]).powi(2)).sqrt();
            drift_max = drift_max.max(drift_end);
            let feet = est.foot_positions();
            for leg in 0..4 {
                let f = world.foot_position(0, leg);
                foot_max = foot_max.max((feet[leg] - Vector3::from(f)).norm());
            }
        }
        world.step();
    }
    Figures {
        velocity_rmse_mps: (sv / n).sqrt(),
        velocity_base_rmse_mps: (svb / n).sqrt(),
        height_max_error_m: h_max,
        height_mean_abs_error_m: h_sum / n,
        horizontal_drift_end_m: drift_end,
        horizontal_drift_max_m: drift_max,
        distance_m: distance,
        foot_max_error_m: foot_max,
        true_speed_rms_mps: (speed_sq / n).sqrt(),
        degraded_ticks: degraded,
        stayed_up,
    }
}

#[test]
fn the_estimator_tracks_mujoco_ground_truth_while_the_wbc_sways_a_go1_on_its_estimate() {
    let f = run(10.0, 3);
    println!("estimator vs MuJoCo ground truth, Go1 swaying 10 s: {f:?}");
    assert!(f.stayed_up && f.degraded_ticks == 0, "{f:?}");
    // The base really moved: a test of a standing robot would prove nothing about velocity.
    assert!(f.true_speed_rms_mps > 0.08, "{f:?}");
    assert!(f.distance_m > 1.0, "{f:?}");
    assert!(f.velocity_rmse_mps <= 0.05, "{f:?}");
    assert!(f.velocity_base_rmse_mps <= 0.05, "{f:?}");
    assert!(f.height_max_error_m <= 0.01, "{f:?}");
    assert!(f.height_mean_abs_error_m <= 0.005, "{f:?}");
    // Feet do not slip here, so x and y barely drift: within 5 % of the path and 2 cm.
    assert!(
        f.horizontal_drift_max_m <= (0.05 * f.distance_m).min(0.02),
        "{f:?}"
    );
    assert!(f.horizontal_drift_end_m <= f.horizontal_drift_max_m);
    // The estimated feet are MuJoCo's foot-sphere centres (the one foot point).
    assert!(f.foot_max_error_m <= 0.02, "{f:?}");
}
