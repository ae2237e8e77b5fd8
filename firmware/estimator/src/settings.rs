//! Noise settings of the filter, with units, defaults and tuning hints; validated once in
//! [`crate::StateEstimator::new`] (by [`EstimatorSettings::validate`]).
//!
//! Process noises are given as random-walk densities (per √s), so the filter behaves the same
//! at 500 Hz, 800 Hz or 1 kHz: the per-tick process variance is σ²·dt. Measurement noises are
//! standard deviations of one sample.

/// Noise model of the linear Kalman filter. Every field is a standard deviation (> 0, finite)
/// except [`EstimatorSettings::untrusted_contact_scale`] (≥ 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorSettings {
    /// Random walk of the base position beyond `v·dt`, m/√s (covers integration and latency
    /// errors). Default 0.01. Larger lets the kinematic rows correct the position faster.
    pub base_position_walk_m_per_sqrt_s: f64,
    /// Random walk of the base velocity, (m/s)/√s: the uncertainty of the IMU acceleration
    /// (noise, bias, the IMU's offset from the base origin, contact impacts). Default 0.5. Larger
    /// trusts the legs' velocity rows more than the integrated acceleration (less lag, more
    /// encoder noise in the estimate).
    pub acceleration_walk_mps_per_sqrt_s: f64,
    /// Random walk of a trusted stance foot, m/√s (foot slip, terrain compliance). Default 0.02.
    /// A foot of trust 0 walks [`EstimatorSettings::untrusted_contact_scale`] + 1 times the variance.
    pub foot_position_walk_m_per_sqrt_s: f64,
    /// Standard deviation of a kinematic foot position relative to the base (per axis), m:
    /// encoder noise through the leg plus link length errors. Default 0.002.
    pub foot_position_std_m: f64,
    /// Standard deviation of the base velocity seen through a stance leg (per axis), m/s:
    /// joint-velocity and gyroscope noise through the leg, small foot rolling. Default 0.05.
    pub foot_velocity_std_mps: f64,
    /// Standard deviation of a stance foot's height above the given terrain height, m.
    /// Default 0.005.
    pub foot_height_std_m: f64,
    /// `high_suspect` of the reference design: a foot of contact trust `t` has its process
    /// variance and the variances of its velocity and height rows multiplied by
    /// `1 + (1 − t)·untrusted_contact_scale`. Default 100 (a swing foot barely pulls the base);
    /// 0 makes contact irrelevant (for tests).
    pub untrusted_contact_scale: f64,
    /// Initial standard deviation of the base and foot positions, m. Default 0.05.
    pub initial_position_std_m: f64,
    /// Initial standard deviation of the base velocity, m/s. Default 0.5.
    pub initial_velocity_std_mps: f64,
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        EstimatorSettings {
            base_position_walk_m_per_sqrt_s: 0.01,
            acceleration_walk_mps_per_sqrt_s: 0.5,
            foot_position_walk_m_per_sqrt_s: 0.02,
            foot_position_std_m: 0.002,
            foot_velocity_std_mps: 0.05,
            foot_height_std_m: 0.005,
            untrusted_contact_scale: 100.0,
            initial_position_std_m: 0.05,
            initial_velocity_std_mps: 0.5,
        }
    }
}

/// Why a [`crate::StateEstimator`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EstimatorError {
    /// A setting is not finite, or not positive where it must be (the field's name).
    InvalidSetting(&'static str),
}

impl core::fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EstimatorError::InvalidSetting(name) => write!(f, "invalid estimator setting: {name}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for EstimatorError {}

impl EstimatorSettings {
    /// Checks every field once: standard deviations finite and > 0 (a zero measurement variance
    /// would make the innovation covariance singular), the contact scale finite and ≥ 0.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        let positive = [
            (
                self.base_position_walk_m_per_sqrt_s,
                "base_position_walk_m_per_sqrt_s",
            ),
            (
                self.acceleration_walk_mps_per_sqrt_s,
                "acceleration_walk_mps_per_sqrt_s",
            ),
            (
                self.foot_position_walk_m_per_sqrt_s,
                "foot_position_walk_m_per_sqrt_s",
            ),
            (self.foot_position_std_m, "foot_position_std_m"),
            (self.foot_velocity_std_mps, "foot_velocity_std_mps"),
            (self.foot_height_std_m, "foot_height_std_m"),
            (self.initial_position_std_m, "initial_position_std_m"),
            (self.initial_velocity_std_mps, "initial_velocity_std_mps"),
        ];
        for (value, name) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(EstimatorError::InvalidSetting(name));
            }
        }
        if !(self.untrusted_contact_scale.is_finite() && self.untrusted_contact_scale >= 0.0) {
            return Err(EstimatorError::InvalidSetting("untrusted_contact_scale"));
        }
        Ok(())
    }
}
