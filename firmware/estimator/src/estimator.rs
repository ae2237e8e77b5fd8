//! [`StateEstimator`]: the linear Kalman filter over IMU acceleration and leg kinematics.
//!
//! # State x (18), world frame
//!
//! | rows | symbol | meaning |
//! |---|---|---|
//! | 0..3 | p | base origin position, m |
//! | 3..6 | v | base origin velocity, m/s |
//! | 6 + 3i..9 + 3i | p_i | foot point (foot-sphere centre) of leg i (FR, FL, RR, RL), m |
//!
//! # Prediction (input: the IMU's specific force a_imu, body frame)
//!
//! a = R·a_imu + g;  p ← p + dt·v + ½dt²·a,  v ← v + dt·a,  p_i ← p_i + dt·ω_calf,i × r ẑ (the
//! foot-sphere centre of a foot rolling on level ground).
//! Q = diag(σ_p²·dt, σ_a²·dt, s_i·σ_f²·dt) with s_i = 1 + (1 − trust_i)·high_suspect.
//!
//! # Measurements z (28), world-aligned
//!
//! | rows | measurement | model (H) | variance |
//! |---|---|---|---|
//! | 3i..3i + 3 | R·fk_i(q): the foot relative to the base | p_i − p | σ_fk² |
//! | 12 + 3i..15 + 3i | ω_calf × r ẑ − R·(J_i·q̇ + ω × fk_i): the base velocity if the foot rolls without slipping | v | s_i·σ_v² |
//! | 24 + i | terrain height at foot i + foot radius | p_i,z | s_i·σ_h² |
//!
//! A leg whose terrain height is not given has its height row dropped (zero row in H, zero
//! innovation: exactly no information). The foot rows' sign — relative position = p_i − p, i.e.
//! +1 on the foot and −1 on the base — is the one the reference notes warn about; the synthetic
//! tests check the filter's foot positions against the kinematics so a flipped sign fails.
//!
//! # Why this design
//!
//! Orientation and angular velocity come from the IMU's own attitude filter, so the remaining
//! problem is linear and a plain Kalman filter is exact for it (no linearization); contact
//! enters only through covariances, so the matrices keep one structure every tick.
//!
//! The filter is three filters, one per world axis, and exactly so: A couples p and v of the
//! same axis only, Q and R are diagonal, and every row of H reads one axis (the table above), so
//! a P that starts block-diagonal by axis (the initial P is diagonal) stays so for ever. Each
//! axis keeps its 6 states (p, v, four foot coordinates) and its 12 rows (relative positions,
//! velocities, heights; the heights are dropped rows on x and y). R is diagonal, so each axis
//! takes its rows one at a time as scalar updates ([`AxisFilter::correct`]): no factorization
//! and no solve, where the 18-state filter factorized a 28 × 28 S every tick; the same estimate
//! (a test checks it against the dense 18-state filter). H has only ±1 entries, so its products
//! are row and column differences. The covariance update is the plain P − k·(Ph)ᵀ (the Joseph
//! form costs twice as much for no difference seen in the tests), exactly symmetric as
//! computed. Everything is `SMatrix` inline storage: no allocation.
//!
//! Not modelled: the IMU's offset from the base origin (its centripetal and tangential
//! accelerations enter as acceleration noise) and accelerometer bias (vertical bias is what the
//! foot height rows observe; horizontal position and yaw are unobservable and drift).

use hal::RobotState;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use quad_model::{
    ConfigVector, Data, Leg, Model, N_LEGS, NJ, TangentVector, compute_foot_jacobians,
};

use crate::settings::{EstimatorError, EstimatorSettings};

/// Size of the filter state: base position (3), base velocity (3), four foot positions (12).
pub const NX: usize = 6 + 3 * N_LEGS;
/// Number of measurement rows: foot relative positions (12), foot velocities (12), heights (4).
pub const NZ: usize = 7 * N_LEGS;

const P_ROW: usize = 0;
const V_ROW: usize = 3;
const FOOT_ROW: usize = 6;

/// States of one axis's filter: base position, base velocity, the four feet's coordinates.
const NA: usize = 2 + N_LEGS;
/// Measurement rows of one axis's filter: relative positions, velocities, heights (one per leg
/// each; the heights are dropped rows except on z).
const NZA: usize = 3 * N_LEGS;
/// Axis-filter state indices.
const A_P: usize = 0;
const A_V: usize = 1;
const A_FOOT: usize = 2;
/// Axis-filter measurement row offsets.
const ZA_VEL: usize = N_LEGS;
const ZA_HEIGHT: usize = 2 * N_LEGS;
/// The vertical axis, the only one with height rows.
const Z_AXIS: usize = 2;

/// The filter state x (18).
pub type StateVector = SVector<f64, NX>;
/// The state covariance P (18 × 18).
pub type StateCovariance = SMatrix<f64, NX, NX>;

/// Index in x (18) of state `local` of axis `axis`'s filter.
const fn global_state(axis: usize, local: usize) -> usize {
    match local {
        A_P => P_ROW + axis,
        A_V => V_ROW + axis,
        foot => FOOT_ROW + 3 * (foot - A_FOOT) + axis,
    }
}

/// Largest accepted accelerometer reading per axis, m/s² (≈ 30 g): far beyond a walking robot's
/// IMU range, so only garbage is refused.
pub const MAX_SPECIFIC_FORCE_MPS2: f64 = 300.0;
/// Largest accepted gyroscope reading per axis, rad/s (≈ 2,900 °/s).
pub const MAX_ANGULAR_RATE_RADPS: f64 = 50.0;
/// Largest accepted joint angle magnitude, rad (a few turns: encoders may count multi-turn).
pub const MAX_JOINT_ANGLE_RAD: f64 = 20.0;
/// Largest accepted joint velocity magnitude, rad/s.
pub const MAX_JOINT_SPEED_RADPS: f64 = 200.0;
/// Largest accepted terrain height magnitude, m.
pub const MAX_TERRAIN_HEIGHT_M: f64 = 1.0e3;
/// Largest accepted time step, s (a longer gap means the estimate is stale: reset instead).
pub const MAX_DT_S: f64 = 0.1;

/// Which input of [`StateEstimator::update`] was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputFault {
    /// A NaN or ±∞ in the robot state.
    NonFinite,
    /// The IMU quaternion's squared norm is outside (0.81, 1.21): not a rotation (smaller drift
    /// is normalized away).
    Quaternion,
    /// An IMU or encoder reading beyond the `MAX_*` bounds of this module.
    OutOfRange,
    /// A contact trust that is NaN or outside [0, 1].
    ContactTrust,
    /// A terrain height that is not finite or beyond [`MAX_TERRAIN_HEIGHT_M`].
    TerrainHeight,
    /// dt not in (0, [`MAX_DT_S`]] s.
    TimeStep,
}

/// Outcome of one [`StateEstimator::update`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EstimatorStatus {
    /// Predicted and corrected.
    Ok,
    /// First valid sample (after construction or [`StateEstimator::reset`]): the state was set
    /// from the kinematics (base at rest, its height from the trusted feet with a terrain height,
    /// horizontal position kept), no filtering yet.
    Initialized,
    /// The input was refused; nothing changed.
    InvalidInput(InputFault),
    /// An innovation variance was not positive or the result was not finite: the
    /// state was kept as before the tick and the covariance reset to its initial value, so the
    /// next valid tick starts afresh.
    NumericalFailure,
}

impl EstimatorStatus {
    /// True when the tick produced an estimate (`Ok` or `Initialized`).
    pub fn is_ok(self) -> bool {
        matches!(self, EstimatorStatus::Ok | EstimatorStatus::Initialized)
    }
}

/// Inputs of a tick after validation, in the filter's units and types.
struct Sample {
    quaternion_xyzw: [f64; 4],
    gyro: Vector3<f64>,
    accel: Vector3<f64>,
    joint_q: [f64; NJ],
    joint_dq: [f64; NJ],
}

fn within(x: f32, bound: f64) -> bool {
    (x as f64).abs() <= bound
}

/// Checks and widens the inputs; nothing of the filter is touched.
fn validate(
    state: &RobotState,
    contact_trust: &[f64; N_LEGS],
    terrain_height_at_feet: &[Option<f64>; N_LEGS],
    dt_s: f64,
) -> Result<Sample, InputFault> {
    if !state.is_finite() {
        return Err(InputFault::NonFinite);
    }
    if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= MAX_DT_S) {
        return Err(InputFault::TimeStep);
    }
    if !contact_trust.iter().all(|t| (0.0..=1.0).contains(t)) {
        return Err(InputFault::ContactTrust);
    }
    if !terrain_height_at_feet
        .iter()
        .flatten()
        .all(|h| h.is_finite() && h.abs() <= MAX_TERRAIN_HEIGHT_M)
    {
        return Err(InputFault::TerrainHeight);
    }
    let imu = &state.imu;
    let in_range = imu
        .accelerometer
        .iter()
        .all(|a| within(*a, MAX_SPECIFIC_FORCE_MPS2))
        && imu
            .gyroscope
            .iter()
            .all(|w| within(*w, MAX_ANGULAR_RATE_RADPS))
        && state
            .motors
            .iter()
            .all(|m| within(m.q, MAX_JOINT_ANGLE_RAD) && within(m.dq, MAX_JOINT_SPEED_RADPS));
    if !in_range {
        return Err(InputFault::OutOfRange);
    }
    let quat = imu.quaternion_xyzw.map(f64::from);
    let n2: f64 = quat.iter().map(|c| c * c).sum();
    if !(n2 > 0.81 && n2 < 1.21) {
        return Err(InputFault::Quaternion);
    }
    let inv = 1.0 / libm::sqrt(n2);
    let mut sample = Sample {
        quaternion_xyzw: quat.map(|c| c * inv),
        gyro: Vector3::from(imu.gyroscope.map(f64::from)),
        accel: Vector3::from(imu.accelerometer.map(f64::from)),
        joint_q: [0.0; NJ],
        joint_dq: [0.0; NJ],
    };
    for (j, m) in state.motors.iter().enumerate() {
        sample.joint_q[j] = m.q as f64;
        sample.joint_dq[j] = m.dq as f64;
    }
    Ok(sample)
}

/// The base and foot state of a quadruped from its IMU and joint encoders (see the module docs
/// for the filter). Build once with [`StateEstimator::new`]; call [`StateEstimator::update`]
/// once per control tick; read the estimate through the accessors. Never allocates, never
/// panics.
#[derive(Clone, Debug)]
pub struct StateEstimator {
    model: Model,
    data: Data,
    settings: EstimatorSettings,
    initialized: bool,
    /// The filters of the world x, y and z axes; together x (18) and its block-diagonal P.
    axes: [AxisFilter; 3],
    /// World ← base rotation of the last accepted sample.
    r_wb: Matrix3<f64>,
    quaternion_xyzw: [f64; 4],
    /// Base angular velocity in the base frame (the gyroscope), rad/s.
    omega_base: Vector3<f64>,
    joint_q: [f64; NJ],
    joint_dq: [f64; NJ],
    /// Velocity of each foot-sphere centre when the sphere rolls on the ground without slipping,
    /// ω_calf × (r·ẑ) (world), m/s: what a stance foot point moves at (see [`Self::rolling`]).
    rolling_velocity: [Vector3<f64>; N_LEGS],
    /// This tick's measurement rows of each axis.
    measurements: [AxisMeasurements; 3],
}

/// One row of the measurement matrix H of an axis filter: +1 on state `plus`, −1 on state
/// `minus`, zero elsewhere (both `None`: a dropped row).
#[derive(Clone, Copy, Debug, PartialEq)]
struct HRow {
    plus: Option<usize>,
    minus: Option<usize>,
}

impl HRow {
    const NONE: HRow = HRow {
        plus: None,
        minus: None,
    };

    fn single(plus: usize) -> Self {
        HRow {
            plus: Some(plus),
            minus: None,
        }
    }

    fn difference(plus: usize, minus: usize) -> Self {
        HRow {
            plus: Some(plus),
            minus: Some(minus),
        }
    }

    /// Σ_k H_k·y(k) over this row's non-zero entries.
    #[inline(always)]
    fn apply(&self, y: impl Fn(usize) -> f64) -> f64 {
        self.plus.map_or(0.0, &y) - self.minus.map_or(0.0, &y)
    }
}

/// The measurement rows of one axis filter for a tick: H, z and the diagonal of R.
#[derive(Clone, Copy, Debug)]
struct AxisMeasurements {
    h: [HRow; NZA],
    z: SVector<f64, NZA>,
    r_diag: SVector<f64, NZA>,
}

impl AxisMeasurements {
    /// Every row dropped (the update skips a dropped row, whatever its z and variance).
    fn empty() -> Self {
        AxisMeasurements {
            h: [HRow::NONE; NZA],
            z: SVector::zeros(),
            r_diag: SVector::zeros(),
        }
    }
}

/// The Kalman filter of one world axis: base position, base velocity and the four feet's
/// coordinates along it (indices `A_P`, `A_V`, `A_FOOT + i`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct AxisFilter {
    x: SVector<f64, NA>,
    p: SMatrix<f64, NA, NA>,
}

impl AxisFilter {
    /// Prediction with this axis's acceleration `a` (world, gravity included), the foot points'
    /// rolling velocities `foot_velocity` and the process noise: `q_p`, `q_v` on the base
    /// position and velocity, `q_foot[i]` on foot i (variances over this tick).
    fn predict(
        &mut self,
        a: f64,
        foot_velocity: [f64; N_LEGS],
        dt: f64,
        (q_p, q_v, q_foot): (f64, f64, [f64; N_LEGS]),
    ) {
        self.x[A_P] += dt * self.x[A_V] + 0.5 * dt * dt * a;
        self.x[A_V] += dt * a;
        for (i, u) in foot_velocity.iter().enumerate() {
            self.x[A_FOOT + i] += dt * u;
        }
        // P ← A·P·Aᵀ with A = I + dt·E (E: v into p), written out: only the p row and column
        // change, P_p· += dt·P_v·, then P_·p += dt·P_·v.
        for c in 0..NA {
            self.p[(A_P, c)] += dt * self.p[(A_V, c)];
        }
        for r in 0..NA {
            self.p[(r, A_P)] += dt * self.p[(r, A_V)];
        }
        self.p[(A_P, A_P)] += q_p;
        self.p[(A_V, A_V)] += q_v;
        for (i, q) in q_foot.iter().enumerate() {
            self.p[(A_FOOT + i, A_FOOT + i)] += q;
        }
    }

    /// The Kalman correction with `m`, one row at a time; false if a row's innovation variance
    /// is not positive (then x and P are partly updated: the caller restores them).
    ///
    /// Why row by row: R is diagonal, so the rows are independent measurements, and their
    /// sequential scalar updates are the batch update (equal in exact arithmetic; the test
    /// against the dense filter sees 1e-15) with no factorization or solve: a row costs one
    /// rank-one update of the 6 × 6 P. A dropped row is skipped. P stays exactly symmetric:
    /// its update subtracts ph_r·ph_c/s, the same product in either order.
    fn correct(&mut self, m: &AxisMeasurements) -> bool {
        for (r, row) in m.h.iter().enumerate() {
            if *row == HRow::NONE {
                continue;
            }
            // P·hᵀ, and s = h·P·hᵀ + R_rr.
            let ph = SVector::<f64, NA>::from_fn(|i, _| row.apply(|k| self.p[(i, k)]));
            let s = row.apply(|k| ph[k]) + m.r_diag[r];
            if s.is_nan() || s <= 0.0 {
                return false;
            }
            let inv_s = 1.0 / s;
            let innovation = m.z[r] - row.apply(|k| self.x[k]);
            self.x += ph * (innovation * inv_s);
            for c in 0..NA {
                for i in 0..NA {
                    self.p[(i, c)] -= ph[i] * ph[c] * inv_s;
                }
            }
        }
        true
    }

    fn is_finite(&self) -> bool {
        self.x.iter().chain(self.p.iter()).all(|c| c.is_finite())
    }
}

impl StateEstimator {
    /// An estimator for `model` (only its kinematics and gravity are used) with `settings`,
    /// checked once. The state is uninitialized until the first valid [`Self::update`].
    pub fn new(model: &Model, settings: EstimatorSettings) -> Result<Self, EstimatorError> {
        settings.validate()?;
        let mut estimator = StateEstimator {
            model: model.clone(),
            data: Data::new(model),
            settings,
            initialized: false,
            axes: [AxisFilter {
                x: SVector::zeros(),
                p: SMatrix::zeros(),
            }; 3],
            r_wb: Matrix3::identity(),
            quaternion_xyzw: [0.0, 0.0, 0.0, 1.0],
            omega_base: Vector3::zeros(),
            joint_q: [0.0; NJ],
            joint_dq: [0.0; NJ],
            rolling_velocity: [Vector3::zeros(); N_LEGS],
            measurements: [AxisMeasurements::empty(); 3],
        };
        estimator.reset_covariance();
        Ok(estimator)
    }

    /// The settings in use.
    pub fn settings(&self) -> &EstimatorSettings {
        &self.settings
    }

    /// Forgets the estimate (keeps the horizontal base position): the next valid sample
    /// initializes the state again.
    pub fn reset(&mut self) {
        self.initialized = false;
        self.reset_covariance();
    }

    /// Moves the estimated base to `position_m` (world), the feet with it, covariance unchanged:
    /// for the start pose in a map (x, y and yaw are unobservable from proprioception). Before
    /// the first sample it sets the horizontal start; the height is then taken from the feet.
    pub fn set_base_position(&mut self, position_m: Vector3<f64>) {
        let shift = position_m - self.base_position();
        for (axis, filter) in self.axes.iter_mut().enumerate() {
            filter.x[A_P] += shift[axis];
            for i in 0..N_LEGS {
                filter.x[A_FOOT + i] += shift[axis];
            }
        }
    }

    /// P ← its initial value: diagonal, so block-diagonal by axis as the filter needs.
    fn reset_covariance(&mut self) {
        let sp2 = self.settings.initial_position_std_m * self.settings.initial_position_std_m;
        let sv2 = self.settings.initial_velocity_std_mps * self.settings.initial_velocity_std_mps;
        for filter in &mut self.axes {
            filter.p = SMatrix::from_diagonal_element(sp2);
            filter.p[(A_V, A_V)] = sv2;
        }
    }

    /// One tick: the HAL `state` (IMU and encoders), each leg's contact trust ∈ [0, 1] from the
    /// plan's schedule (see [`crate::scheduled_trust`]), the terrain (ground surface) height
    /// under each foot, m, world (`None` drops that foot's height row; on flat ground at z = 0
    /// pass `Some(0.0)`), and the time since the previous tick, s.
    ///
    /// Invalid input is refused as a whole ([`EstimatorStatus::InvalidInput`]) and changes
    /// nothing, so the estimate stays the last good one and the next good sample continues it.
    pub fn update(
        &mut self,
        state: &RobotState,
        contact_trust: [f64; N_LEGS],
        terrain_height_at_feet: [Option<f64>; N_LEGS],
        dt_s: f64,
    ) -> EstimatorStatus {
        let sample = match validate(state, &contact_trust, &terrain_height_at_feet, dt_s) {
            Ok(s) => s,
            Err(fault) => return EstimatorStatus::InvalidInput(fault),
        };
        let [qx, qy, qz, qw] = sample.quaternion_xyzw;
        self.r_wb = quad_model::spatial::quaternion_to_matrix(qx, qy, qz, qw);
        self.quaternion_xyzw = sample.quaternion_xyzw;
        self.omega_base = sample.gyro;
        self.joint_q = sample.joint_q;
        self.joint_dq = sample.joint_dq;
        // Kinematics with the base at the world origin and at rest: foot_position is R·fk_i and
        // J_i·v is R·(J_i·q̇ + ω × fk_i), the two measurement inputs.
        let (q_rel, v_rel) = self.relative_q_v();
        compute_foot_jacobians(&self.model, &mut self.data, &q_rel);
        self.rolling_velocity = self.rolling();
        if !self.initialized {
            self.initialize(&contact_trust, &terrain_height_at_feet);
            return EstimatorStatus::Initialized;
        }
        let before = self.axes;
        self.predict(&sample.accel, &contact_trust, dt_s);
        self.build_measurements(&v_rel, &contact_trust, &terrain_height_at_feet);
        let mut ok = true;
        for (filter, m) in self.axes.iter_mut().zip(&self.measurements) {
            ok = ok && filter.correct(m) && filter.is_finite();
        }
        if ok {
            EstimatorStatus::Ok
        } else {
            self.axes = before;
            self.reset_covariance();
            EstimatorStatus::NumericalFailure
        }
    }

    /// `q` with the base at the origin and the measured orientation and joints; `v` with zero
    /// base linear velocity, the gyroscope and the joint velocities.
    fn relative_q_v(&self) -> (ConfigVector, TangentVector) {
        let mut q = ConfigVector::zeros();
        let mut v = TangentVector::zeros();
        for k in 0..4 {
            q[3 + k] = self.quaternion_xyzw[k];
        }
        for a in 0..3 {
            v[3 + a] = self.omega_base[a];
        }
        for j in 0..NJ {
            q[7 + j] = self.joint_q[j];
            v[6 + j] = self.joint_dq[j];
        }
        (q, v)
    }

    /// ω_calf × (r·ẑ) per leg (world), after the foot Jacobians of this sample: the velocity of
    /// a foot-sphere centre rolling without slipping on level ground, with ω_calf the calf's
    /// angular velocity (the gyroscope plus the leg's joint rates about their axes).
    ///
    /// Why: the point of a stance foot that stays put is the sphere's contact point, not its
    /// centre (the model's foot point). As the calf turns through a stance the centre rolls
    /// forward by r·Δθ; taken as still, it made the leg odometry read about 9 % short on a Go1
    /// trotting at 0.3 m/s in MuJoCo (0.38 m of drift over 4.4 m; foot radius 2 cm, calf rate
    /// ≈1 rad/s). Level ground is assumed for the rolling direction (the height rows assume
    /// the terrain height under the foot in the same way).
    fn rolling(&self) -> [Vector3<f64>; N_LEGS] {
        let radius = self.model.foot_radius();
        core::array::from_fn(|leg| {
            let mut omega = self.omega_base;
            for k in 0..3 {
                let j = 3 * leg + k;
                // Joint j moves body j + 1; its axis is given in that body's frame.
                omega += self.data.b_r_body[j + 1] * self.model.joint(j).axis * self.joint_dq[j];
            }
            (self.r_wb * omega).cross(&Vector3::new(0.0, 0.0, radius))
        })
    }

    /// Foot-sphere centre height above the ground surface in stance, m.
    fn foot_height_over_terrain(&self) -> f64 {
        self.model.foot_radius()
    }

    fn initialize(
        &mut self,
        contact_trust: &[f64; N_LEGS],
        terrain_height_at_feet: &[Option<f64>; N_LEGS],
    ) {
        // Height: the mean over trusted feet standing on a known terrain height.
        let (mut sum, mut n) = (0.0, 0.0);
        for leg in Leg::ALL {
            let i = leg.index();
            if let (true, Some(h)) = (contact_trust[i] >= 0.5, terrain_height_at_feet[i]) {
                sum += h + self.foot_height_over_terrain() - self.data.foot_position[i].z;
                n += 1.0;
            }
        }
        if n > 0.0 {
            self.axes[Z_AXIS].x[A_P] = sum / n;
        }
        for (axis, filter) in self.axes.iter_mut().enumerate() {
            filter.x[A_V] = 0.0;
            for i in 0..N_LEGS {
                filter.x[A_FOOT + i] = filter.x[A_P] + self.data.foot_position[i][axis];
            }
        }
        self.reset_covariance();
        self.initialized = true;
    }

    /// Variance multiplier of a foot of contact trust `trust`: 1 + (1 − trust)·high_suspect.
    fn suspicion(&self, trust: f64) -> f64 {
        1.0 + (1.0 - trust) * self.settings.untrusted_contact_scale
    }

    fn predict(&mut self, accel_body: &Vector3<f64>, contact_trust: &[f64; N_LEGS], dt: f64) {
        let a = self.r_wb * accel_body + self.model.gravity();
        let s = &self.settings;
        let q_p = s.base_position_walk_m_per_sqrt_s * s.base_position_walk_m_per_sqrt_s * dt;
        let q_v = s.acceleration_walk_mps_per_sqrt_s * s.acceleration_walk_mps_per_sqrt_s * dt;
        let q_f = s.foot_position_walk_m_per_sqrt_s * s.foot_position_walk_m_per_sqrt_s * dt;
        let q_foot = contact_trust.map(|t| q_f * self.suspicion(t));
        for (axis, filter) in self.axes.iter_mut().enumerate() {
            // A stance foot point rolls with its sphere; a swing foot's state is not held to
            // anything and takes the same small motion harmlessly.
            let rolling = core::array::from_fn(|i| self.rolling_velocity[i][axis]);
            filter.predict(a[axis], rolling, dt, (q_p, q_v, q_foot));
        }
    }

    fn build_measurements(
        &mut self,
        v_rel: &TangentVector,
        contact_trust: &[f64; N_LEGS],
        terrain_height_at_feet: &[Option<f64>; N_LEGS],
    ) {
        let s = self.settings;
        let var_fk = s.foot_position_std_m * s.foot_position_std_m;
        let var_v = s.foot_velocity_std_mps * s.foot_velocity_std_mps;
        let var_h = s.foot_height_std_m * s.foot_height_std_m;
        let foot_height = self.foot_height_over_terrain();
        for i in 0..N_LEGS {
            let scale = self.suspicion(contact_trust[i]);
            let foot_velocity = self.data.foot_jacobian[i] * v_rel;
            for (axis, m) in self.measurements.iter_mut().enumerate() {
                // Relative position: z = p_i − p (+1 on the foot, −1 on the base).
                m.h[i] = HRow::difference(A_FOOT + i, A_P);
                m.z[i] = self.data.foot_position[i][axis];
                m.r_diag[i] = var_fk;
                // Stance foot at rest: z = v.
                let row = ZA_VEL + i;
                m.h[row] = HRow::single(A_V);
                m.z[row] = self.rolling_velocity[i][axis] - foot_velocity[axis];
                m.r_diag[row] = var_v * scale;
            }
            // Height: the vertical axis only; a dropped row (zero in H, zero innovation) carries
            // no information, as do the other axes' height rows (left as `empty` made them).
            let m = &mut self.measurements[Z_AXIS];
            let row = ZA_HEIGHT + i;
            m.r_diag[row] = var_h * scale;
            match terrain_height_at_feet[i] {
                Some(h) => {
                    m.h[row] = HRow::single(A_FOOT + i);
                    m.z[row] = h + foot_height;
                }
                None => {
                    m.h[row] = HRow::NONE;
                    m.z[row] = 0.0;
                }
            }
        }
    }

    /// Whether the state has been initialized from a valid sample.
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// The filter state x (see the module docs for its layout).
    pub fn state(&self) -> StateVector {
        let mut x = StateVector::zeros();
        for (axis, filter) in self.axes.iter().enumerate() {
            for local in 0..NA {
                x[global_state(axis, local)] = filter.x[local];
            }
        }
        x
    }

    /// The state covariance P (block-diagonal by axis, see the module docs).
    pub fn covariance(&self) -> StateCovariance {
        let mut p = StateCovariance::zeros();
        for (axis, filter) in self.axes.iter().enumerate() {
            for r in 0..NA {
                for c in 0..NA {
                    p[(global_state(axis, r), global_state(axis, c))] = filter.p[(r, c)];
                }
            }
        }
        p
    }

    /// Base origin position in the world, m.
    pub fn base_position(&self) -> Vector3<f64> {
        Vector3::from_fn(|axis, _| self.axes[axis].x[A_P])
    }

    /// Base origin velocity in the world frame, m/s.
    pub fn base_velocity_world(&self) -> Vector3<f64> {
        Vector3::from_fn(|axis, _| self.axes[axis].x[A_V])
    }

    /// Base origin velocity in the base frame, m/s (`v[0..3]` of the Pinocchio convention).
    pub fn base_velocity_base(&self) -> Vector3<f64> {
        self.r_wb.tr_mul(&self.base_velocity_world())
    }

    /// Base orientation, unit quaternion (x, y, z, w), from the IMU.
    pub fn orientation_xyzw(&self) -> [f64; 4] {
        self.quaternion_xyzw
    }

    /// World ← base rotation matrix, from the IMU.
    pub fn rotation(&self) -> &Matrix3<f64> {
        &self.r_wb
    }

    /// Base angular velocity in the base frame, rad/s (the gyroscope).
    pub fn angular_velocity_base(&self) -> Vector3<f64> {
        self.omega_base
    }

    /// Estimated foot points (foot-sphere centres) in the world, m, Unitree order.
    pub fn foot_positions(&self) -> [Vector3<f64>; N_LEGS] {
        core::array::from_fn(|i| Vector3::from_fn(|axis, _| self.axes[axis].x[A_FOOT + i]))
    }

    /// Pinocchio-convention configuration: [base position (world), quaternion (x, y, z, w),
    /// joint angles (encoders)], what `mra_wbc::MraWbc::tick` takes.
    pub fn q(&self) -> ConfigVector {
        let mut q = ConfigVector::zeros();
        let p = self.base_position();
        for a in 0..3 {
            q[a] = p[a];
        }
        for k in 0..4 {
            q[3 + k] = self.quaternion_xyzw[k];
        }
        for j in 0..NJ {
            q[7 + j] = self.joint_q[j];
        }
        q
    }

    /// Pinocchio-convention velocity: [base linear velocity (base frame), base angular velocity
    /// (base frame), joint velocities (encoders)].
    pub fn v(&self) -> TangentVector {
        let mut v = TangentVector::zeros();
        let lin = self.base_velocity_base();
        for a in 0..3 {
            v[a] = lin[a];
            v[3 + a] = self.omega_base[a];
        }
        for j in 0..NJ {
            v[6 + j] = self.joint_dq[j];
        }
        v
    }
}

#[cfg(test)]
mod tests {
    //! The three axis filters against the dense 18-state filter of the module table.
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Rows of the dense model: each axis's 12 rows in turn (x and y with their dropped heights).
    const NZ_DENSE: usize = 3 * NZA;

    /// A standing Go1's state with joints, IMU and rates disturbed by `rng` (only the filter's
    /// algebra is under test here, so the motion need not be consistent).
    fn noisy_state(model: &Model, rng: &mut ChaCha8Rng) -> RobotState {
        let q = model.standing_configuration(0.30);
        let mut state = RobotState::default();
        for (m, qj) in state.motors.iter_mut().zip(q.iter().skip(7)) {
            m.q = (*qj + rng.random_range(-0.2..0.2)) as f32;
            m.dq = rng.random_range(-3.0..3.0);
        }
        let half: f64 = rng.random_range(-0.1..0.1);
        state.imu.quaternion_xyzw = [half.sin() as f32, 0.0, 0.0, half.cos() as f32];
        state.imu.gyroscope = [0.3, -0.2, 0.5];
        state.imu.accelerometer = [
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(8.0..11.0),
        ];
        state
    }

    /// The dense H row of axis `axis`'s row `row`, from the module table (not from `HRow`).
    fn dense_row(axis: usize, row: usize, height_known: bool) -> SVector<f64, NX> {
        let mut h = SVector::<f64, NX>::zeros();
        let leg = row % N_LEGS;
        match row / N_LEGS {
            0 => {
                h[FOOT_ROW + 3 * leg + axis] = 1.0;
                h[P_ROW + axis] = -1.0;
            }
            1 => h[V_ROW + axis] = 1.0,
            _ => {
                if axis == Z_AXIS && height_known {
                    h[FOOT_ROW + 3 * leg + 2] = 1.0;
                }
            }
        }
        h
    }

    #[test]
    fn the_three_axis_filters_give_the_dense_18_state_filter() {
        let model = Model::go1();
        let mut est = StateEstimator::new(&model, EstimatorSettings::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let dt = 1.0 / 800.0;
        let first = noisy_state(&model, &mut rng);
        assert!(est.update(&first, [1.0; 4], [Some(0.0); 4], dt).is_ok());
        let mut worst = 0.0_f64;
        for tick in 0..400 {
            let (x0, p0) = (est.state(), est.covariance());
            let state = noisy_state(&model, &mut rng);
            let trust: [f64; 4] = core::array::from_fn(|_| rng.random_range(0.0..=1.0));
            let terrain: [Option<f64>; 4] =
                core::array::from_fn(|i| (tick % 7 != i).then(|| rng.random_range(-0.05..0.05)));
            assert_eq!(est.update(&state, trust, terrain, dt), EstimatorStatus::Ok);

            // Dense prediction: x ← A·x + u, P ← A·P·Aᵀ + Q.
            let mut a_mat = SMatrix::<f64, NX, NX>::identity();
            let accel =
                est.r_wb * Vector3::from(state.imu.accelerometer.map(f64::from)) + model.gravity();
            let mut u = StateVector::zeros();
            let s = est.settings;
            let mut q = StateVector::zeros();
            for k in 0..3 {
                a_mat[(P_ROW + k, V_ROW + k)] = dt;
                u[P_ROW + k] = 0.5 * dt * dt * accel[k];
                u[V_ROW + k] = dt * accel[k];
                q[P_ROW + k] = s.base_position_walk_m_per_sqrt_s.powi(2) * dt;
                q[V_ROW + k] = s.acceleration_walk_mps_per_sqrt_s.powi(2) * dt;
                for i in 0..N_LEGS {
                    u[FOOT_ROW + 3 * i + k] = dt * est.rolling_velocity[i][k];
                    q[FOOT_ROW + 3 * i + k] = s.foot_position_walk_m_per_sqrt_s.powi(2)
                        * dt
                        * (1.0 + (1.0 - trust[i]) * s.untrusted_contact_scale);
                }
            }
            let x = a_mat * x0 + u;
            let p = a_mat * p0 * a_mat.transpose() + SMatrix::from_diagonal(&q);

            // Dense correction over all 36 rows.
            let mut h = SMatrix::<f64, NZ_DENSE, NX>::zeros();
            let mut z = SVector::<f64, NZ_DENSE>::zeros();
            let mut r = SMatrix::<f64, NZ_DENSE, NZ_DENSE>::zeros();
            for axis in 0..3 {
                for row in 0..NZA {
                    let k = axis * NZA + row;
                    let known = terrain[row % N_LEGS].is_some();
                    let h_row = dense_row(axis, row, known);
                    h.set_row(k, &h_row.transpose());
                    z[k] = est.measurements[axis].z[row];
                    // A dropped row (zero in H) gets a unit variance, so S stays invertible
                    // and the row carries no information, as in the filter.
                    r[(k, k)] = if h_row.iter().all(|e| *e == 0.0) {
                        1.0
                    } else {
                        est.measurements[axis].r_diag[row]
                    };
                }
            }
            let s_mat = h * p * h.transpose() + r;
            let k_gain = p * h.transpose() * s_mat.try_inverse().unwrap();
            let x_dense = x + k_gain * (z - h * x);
            let p_dense = (SMatrix::<f64, NX, NX>::identity() - k_gain * h) * p;

            let dx = (est.state() - x_dense).amax() / x_dense.amax();
            let dp = (est.covariance() - p_dense).amax() / p_dense.amax();
            worst = worst.max(dx).max(dp);
        }
        assert!(
            worst < 1e-9,
            "largest relative difference to the dense filter: {worst:e}"
        );
    }
}
