//! State estimator of the firmware: base pose and twist and the four foot positions of a
//! quadruped from its IMU and joint encoders, at the WBC's 800 Hz. `#![no_std]`, no `alloc`,
//! fixed-size nalgebra matrices; never panics (bad input gives a status and leaves the estimate
//! as it was).
//!
//! The reference design is the linear Kalman filter the MIT Cheetah software and legged_control
//! run: orientation and angular velocity straight from the IMU, a Kalman filter over base
//! position, base velocity and foot positions predicted with the IMU acceleration and corrected
//! with leg kinematics (each foot relative to the base, a stance foot at rest, a stance foot on
//! the terrain); contact from the plan's schedule enters through the covariances with a trust
//! ramp at both ends of each stance ([`scheduled_trust`]).
//!
//! | module | role |
//! |---|---|
//! | [`estimator`] | [`StateEstimator`]: the filter, its state and measurement layout, [`EstimatorStatus`] |
//! | [`settings`] | [`EstimatorSettings`]: noise model with units, defaults and tuning hints |
//! | [`trust`] | contact trust from the schedule's stance phase |
//!
//! The output is the Pinocchio-convention `(q, v)` of `quad_model` (base linear velocity in the
//! base frame), what `mra_wbc::MraWbc::tick` takes; the foot point is `quad_model`'s (the
//! foot-sphere centre), so a foot on the ground sits `Model::foot_radius` above the terrain.
//!
//! ```
//! use quad_model::Model;
//! use state_estimator::{EstimatorSettings, EstimatorStatus, StateEstimator};
//! let model = Model::go1();
//! let mut estimator = StateEstimator::new(&model, EstimatorSettings::default()).unwrap();
//! // Standing still on flat ground (z = 0), all four feet trusted, IMU reading +g.
//! let q = model.standing_configuration(0.30);
//! let mut state = hal::RobotState::default();
//! for (m, qj) in state.motors.iter_mut().zip(q.iter().skip(7)) {
//!     m.q = *qj as f32;
//! }
//! state.imu.accelerometer = [0.0, 0.0, 9.81];
//! let dt = 1.0 / 800.0;
//! assert_eq!(estimator.update(&state, [1.0; 4], [Some(0.0); 4], dt), EstimatorStatus::Initialized);
//! assert_eq!(estimator.update(&state, [1.0; 4], [Some(0.0); 4], dt), EstimatorStatus::Ok);
//! assert!((estimator.base_position().z - 0.30).abs() < 1e-3);
//! let (_q, _v) = (estimator.q(), estimator.v()); // for mra_wbc::MraWbc::tick
//! ```
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod estimator;
pub mod settings;
pub mod trust;

pub use estimator::{EstimatorStatus, InputFault, NX, NZ, StateEstimator};
pub use settings::{EstimatorError, EstimatorSettings};
pub use trust::{TRUST_RAMP_FRACTION, scheduled_trust, stance_trust};

// hal and quad_model count legs and joints separately; the filter reads one with the other's size.
const _: () = assert!(hal::NUM_LEGS == quad_model::N_LEGS);
const _: () = assert!(hal::NUM_MOTORS == quad_model::NJ);
