//! The filter on synthetic data with exact kinematics: velocity convergence, gravity
//! compensation, the sign of the foot rows, contact trust, terrain height, and refused input.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{DT, Synthetic};
use nalgebra::Vector3;
use state_estimator::{EstimatorSettings, EstimatorStatus, InputFault, StateEstimator};

const FLAT: [Option<f64>; 4] = [Some(0.0); 4];

/// An update's inputs (state, trust, terrain heights, dt) and the fault it must be refused with.
type RefusedCase = (hal::RobotState, [f64; 4], [Option<f64>; 4], f64, InputFault);

fn estimator(robot: &Synthetic) -> StateEstimator {
    StateEstimator::new(&robot.model, EstimatorSettings::default()).unwrap()
}

/// Starts the estimator on the robot at rest and sets its horizontal start to the truth.
fn started(robot: &mut Synthetic) -> StateEstimator {
    let mut est = estimator(robot);
    est.set_base_position(Vector3::new(robot.position.x, robot.position.y, 0.0));
    let state = robot.state();
    assert_eq!(
        est.update(&state, [1.0; 4], FLAT, DT),
        EstimatorStatus::Initialized
    );
    est
}

#[test]
fn velocity_converges_for_a_base_moving_at_constant_velocity_over_fixed_feet() {
    let mut robot = Synthetic::go1_standing(0.30, 0.4);
    let mut est = started(&mut robot);
    // The base starts moving (translation and yaw) while the estimator believes it is at rest.
    robot.velocity = Vector3::new(0.25, -0.15, 0.04);
    robot.omega = Vector3::new(0.0, 0.0, 0.3);
    robot.solve_legs();
    assert_eq!(est.base_velocity_world(), Vector3::zeros());
    let mut errors = Vec::new();
    for _ in 0..320 {
        robot.advance(DT);
        let state = robot.state();
        assert_eq!(est.update(&state, [1.0; 4], FLAT, DT), EstimatorStatus::Ok);
        errors.push((est.base_velocity_world() - robot.velocity).norm());
    }
    // Converged within 0.1 s, and stays there.
    let late = errors[80..].iter().cloned().fold(0.0, f64::max);
    assert!(late < 2e-3, "velocity error after 0.1 s: {late} m/s");
    // The base-frame velocity is the world one rotated into the base.
    let v_base = robot.rotation.inverse() * robot.velocity;
    assert!((est.base_velocity_base() - v_base).norm() < 2e-3);
    let v = est.v();
    assert!((Vector3::new(v[0], v[1], v[2]) - v_base).norm() < 2e-3);
    // And the base position followed the motion (started at the truth).
    assert!((est.base_position() - robot.position).norm() < 5e-3);
}

#[test]
fn foot_position_estimates_match_the_kinematics_and_the_feet_in_the_world() {
    // The reference design's known pitfall is the sign of the foot rows (relative position
    // p_i − p): with it flipped, the filter's feet end up mirrored through the base.
    let mut robot = Synthetic::go1_standing(0.30, -0.7);
    let mut est = started(&mut robot);
    robot.velocity = Vector3::new(-0.15, 0.1, 0.0);
    robot.omega = Vector3::new(0.05, 0.0, -0.2);
    robot.solve_legs();
    for _ in 0..240 {
        robot.advance(DT);
        let state = robot.state();
        let status = est.update(&state, [1.0; 4], FLAT, DT);
        assert_eq!(status, EstimatorStatus::Ok);
    }
    let feet = est.foot_positions();
    let p = est.base_position();
    // The kinematic foot positions of the current joint angles, world.
    let mut data = quad_model::Data::new(&robot.model);
    quad_model::forward_kinematics(&robot.model, &mut data, &robot.q());
    for leg in 0..4 {
        let world = robot.feet[leg];
        assert!(
            (feet[leg] - world).norm() < 3e-3,
            "leg {leg}: estimate {:?} vs world {:?}",
            feet[leg],
            world
        );
        // Relative to the estimated base, the estimated foot is where the kinematics put it.
        let rel_kin = data.foot_position[leg] - robot.position;
        assert!((feet[leg] - p - rel_kin).norm() < 3e-3, "leg {leg}");
        // A foot of a standing robot is below its base.
        assert!(feet[leg].z < p.z - 0.2);
    }
}

#[test]
fn standing_still_with_the_imu_reading_plus_g_does_not_drift_over_10_s() {
    let mut robot = Synthetic::go1_standing(0.28, 0.0);
    robot.accel_std = 0.05;
    robot.q_std = 1e-3;
    robot.dq_std = 0.02;
    let mut est = started(&mut robot);
    let start = robot.position;
    let (mut max_v, mut max_dz) = (0.0f64, 0.0f64);
    for _ in 0..8000 {
        let state = robot.state();
        assert_eq!(est.update(&state, [1.0; 4], FLAT, DT), EstimatorStatus::Ok);
        max_v = max_v.max(est.base_velocity_world().norm());
        max_dz = max_dz.max((est.base_position().z - start.z).abs());
    }
    let drift = (est.base_position() - start).norm();
    eprintln!("10 s standing: drift {drift:.2e} m, max |v| {max_v:.2e} m/s, max dz {max_dz:.2e} m");
    assert!(drift < 2e-3, "drift {drift} m");
    assert!(max_dz < 2e-3, "height excursion {max_dz} m");
    assert!(max_v < 0.02, "velocity excursion {max_v} m/s");
}

#[test]
fn a_swing_foot_of_zero_trust_barely_pulls_the_base() {
    // The front-right foot moves forward at 0.5 m/s (a swing) while the base stands still.
    let run = |trust_fr: f64| {
        let mut robot = Synthetic::go1_standing(0.30, 0.0);
        let mut est = started(&mut robot);
        robot.foot_velocity[0] = Vector3::new(0.5, 0.0, 0.2);
        robot.solve_legs();
        let mut worst: f64 = 0.0;
        for _ in 0..80 {
            robot.advance(DT);
            let state = robot.state();
            let trust = [trust_fr, 1.0, 1.0, 1.0];
            assert!(
                est.update(&state, trust, [None, FLAT[1], FLAT[2], FLAT[3]], DT)
                    .is_ok()
            );
            worst = worst.max(est.base_velocity_world().norm());
        }
        (worst, (est.foot_positions()[0] - robot.feet[0]).norm())
    };
    let (v_swing, foot_swing) = run(0.0);
    let (v_stance, _) = run(1.0);
    eprintln!(
        "base speed error with the moving foot: trust 0 {v_swing:.4} m/s, trust 1 {v_stance:.4} m/s"
    );
    assert!(v_swing < 0.01, "trust 0: {v_swing} m/s");
    // Trusting the moving foot would corrupt the base velocity: the trust is what protects it.
    assert!(v_stance > 5.0 * v_swing, "trust 1: {v_stance} m/s");
    // The swing foot's estimate follows the kinematics.
    assert!(
        foot_swing < 5e-3,
        "swing foot estimate off by {foot_swing} m"
    );
}

#[test]
fn the_terrain_height_sets_the_base_height_and_none_drops_the_row() {
    let run = |terrain: [Option<f64>; 4]| {
        let mut robot = Synthetic::go1_standing(0.30, 0.0);
        let mut est = started(&mut robot);
        for _ in 0..1600 {
            let state = robot.state();
            assert!(est.update(&state, [1.0; 4], terrain, DT).is_ok());
        }
        est.base_position().z - robot.position.z
    };
    // Told the ground is 2 cm higher than it is, the filter lifts the base by 2 cm.
    let raised = run([Some(0.02); 4]);
    assert!((raised - 0.02).abs() < 1e-3, "raised: {raised}");
    // Without terrain heights the height is only dead-reckoned: it stays where it started.
    let dropped = run([None; 4]);
    assert!(dropped.abs() < 1e-3, "dropped: {dropped}");
}

#[test]
fn nan_input_is_rejected_without_poisoning_the_state() {
    let mut robot = Synthetic::go1_standing(0.30, 0.2);
    let mut est = started(&mut robot);
    robot.velocity = Vector3::new(0.1, 0.0, 0.0);
    robot.solve_legs();
    for _ in 0..100 {
        robot.advance(DT);
        let s = robot.state();
        assert!(est.update(&s, [1.0; 4], FLAT, DT).is_ok());
    }
    let (x, p) = (est.state(), est.covariance());
    let (q, v) = (est.q(), est.v());
    let good = robot.state();
    let mut cases: Vec<RefusedCase> = Vec::new();
    let mut s = good;
    s.imu.accelerometer[2] = f32::NAN;
    cases.push((s, [1.0; 4], FLAT, DT, InputFault::NonFinite));
    let mut s = good;
    s.motors[7].dq = f32::INFINITY;
    cases.push((s, [1.0; 4], FLAT, DT, InputFault::NonFinite));
    let mut s = good;
    s.imu.quaternion_xyzw = [0.0; 4];
    cases.push((s, [1.0; 4], FLAT, DT, InputFault::Quaternion));
    let mut s = good;
    s.imu.gyroscope[0] = 1e30;
    cases.push((s, [1.0; 4], FLAT, DT, InputFault::OutOfRange));
    cases.push((
        good,
        [1.0, f64::NAN, 1.0, 1.0],
        FLAT,
        DT,
        InputFault::ContactTrust,
    ));
    cases.push((
        good,
        [1.0, 1.0, 1.5, 1.0],
        FLAT,
        DT,
        InputFault::ContactTrust,
    ));
    cases.push((
        good,
        [1.0; 4],
        [Some(f64::NAN), None, None, None],
        DT,
        InputFault::TerrainHeight,
    ));
    cases.push((good, [1.0; 4], FLAT, f64::NAN, InputFault::TimeStep));
    cases.push((good, [1.0; 4], FLAT, 0.0, InputFault::TimeStep));
    for (k, (s, trust, terrain, dt, fault)) in cases.iter().enumerate() {
        assert_eq!(
            est.update(s, *trust, *terrain, *dt),
            EstimatorStatus::InvalidInput(*fault),
            "case {k}"
        );
        // Bit for bit nothing changed (NaN != NaN would fail these too).
        assert_eq!(est.state(), x, "case {k}");
        assert_eq!(est.covariance(), p, "case {k}");
        assert_eq!((est.q(), est.v()), (q, v), "case {k}");
    }
    // Good samples continue the estimate.
    for _ in 0..100 {
        robot.advance(DT);
        let s = robot.state();
        assert_eq!(est.update(&s, [1.0; 4], FLAT, DT), EstimatorStatus::Ok);
    }
    assert!((est.base_velocity_world() - robot.velocity).norm() < 2e-3);
    assert!((est.base_position() - robot.position).norm() < 3e-3);
}

#[test]
fn garbage_before_the_first_good_sample_leaves_the_estimator_uninitialized() {
    let mut robot = Synthetic::go1_standing(0.30, 0.0);
    let mut est = estimator(&robot);
    let mut s = robot.state();
    s.motors[0].q = f32::NAN;
    assert_eq!(
        est.update(&s, [1.0; 4], FLAT, DT),
        EstimatorStatus::InvalidInput(InputFault::NonFinite)
    );
    assert!(!est.is_initialized());
    let s = robot.state();
    assert_eq!(
        est.update(&s, [1.0; 4], FLAT, DT),
        EstimatorStatus::Initialized
    );
    assert!((est.base_position().z - robot.position.z).abs() < 1e-4);
}
