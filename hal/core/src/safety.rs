//! The safety layer the firmware puts between its controller and any [`Hal`].
//!
//! It owns the last word on what reaches the motors. Every command passes through, in order:
//! the latched-fault check (any fault → damping), the finiteness check, command staleness,
//! then shaping ([`bound_motor_command`]). Shaping bounds what each motor will *do*, not only
//! what it is told: the torque the motor's own PD law produces from the command and the last
//! measured state, [`motor_pd_torque`] = Kp(q* − q) + Kd(q̇* − q̇) + τ_ff, is kept within the
//! motor's torque limit (derated by its health, below). Gains, targets and τ_ff are first
//! clamped into their ranges (q* into the joint limits, q̇* into the speed limit, τ_ff into
//! ±limit); if the PD part still does not fit in what τ_ff leaves, q* and q̇* are moved toward the
//! measured q and q̇ by the one factor that makes it fit, which keeps the direction the
//! controller asked for and only shortens the step. Only where that cannot work (a measured
//! state outside the target bounds, or f32 rounding) are the gains and τ_ff scaled down too.
//! The prediction runs in f64, so no finite f32 input (3e38 included) overflows it.
//!
//! Motor health is read from every sample: a motor reporting a fault code or the overheat mode,
//! a temperature at or above [`SafetyConfig::motor_temp_critical_c`], or a battery at or below
//! [`SafetyConfig::battery_critical_soc_percent`] latches damping; between the warning and
//! critical thresholds the torque limit is derated linearly down to
//! [`SafetyConfig::derate_floor`] of its nominal value. Unknown values (a backend that cannot
//! report them) change nothing and are flagged in [`SafetyLayer::health`].
//!
//! The watchdog runs on the HAL's monotonic time: two consecutive samples further apart than
//! [`SafetyConfig::max_sample_gap_ns`] (a loop that stopped calling and resumed), or, when the
//! backend tells the time ([`Hal::sample_clock_ns`]), a failed read or a write that much after the last
//! sample, trip it. The count of consecutive failed reads stays as a second check for backends
//! that cannot tell the time of a failed read. The watchdog guards a link that has delivered:
//! until the first sample (after construction or [`SafetyLayer::clear_faults`]) failed reads and
//! blind writes count nothing, since a robot that answers later than its host starts (a
//! simulator waiting for a teammate's host, a bus still coming up) has not gone silent; before
//! that sample the controller has no state to command from anyway. A loop that stalls cannot
//! damp itself: the `deadman` module (feature `std`) sends damping from another thread
//! meanwhile.
//!
//! Faults (e-stop, power limit, joint outside its range, watchdog, stale controller, non-finite
//! command, motor fault, overheat, battery) are **latched**: from then on only damping (Kd only,
//! zero torque, zero Kp) is sent until [`SafetyLayer::clear_faults`] is called with the cause
//! gone. This mirrors legged_control's `SafetyChecker` (a defined state, never a panic) and
//! Unitree's PowerProtect (which drops all motors to mode 0 and stays there).
//!
//! The power check follows the idea of legged_sdk's `Safety::PowerProtect` (estimate
//! P = Σ|τ_est · q̇| over the 12 joints and compare with a limit; the SDK's limit is
//! factor/10 · 1000 W and it trips on a counter that rises while P is above it): here the mean of P
//! over a sliding window of samples is compared with the limit, which has the same effect
//! (tolerate short peaks, stop sustained overload) with one tunable less.

use crate::{
    Battery, Error, ErrorKind, ErrorType, Hal, MotorCommand, MotorMode, MotorState, NUM_MOTORS,
    RobotCommand, RobotState,
};

/// Largest power window, samples.
pub const POWER_WINDOW_MAX: usize = 64;

/// Limits and thresholds. All angles rad, speeds rad/s, torques N·m, gains SI, times ns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyConfig {
    /// Lower joint limit per motor, rad. Position targets are clamped into [q_min, q_max].
    pub q_min: [f32; NUM_MOTORS],
    /// Upper joint limit per motor, rad.
    pub q_max: [f32; NUM_MOTORS],
    /// A measured joint further than this outside [q_min, q_max] trips the position fault, rad.
    /// Default 0.087 rad (5°, legged_sdk PositionProtect's default margin).
    pub position_margin_rad: f32,
    /// Torque limit per motor, N·m (symmetric), before derating.
    pub tau_max: [f32; NUM_MOTORS],
    /// Speed limit per motor, rad/s: velocity targets are clamped into ±dq_max.
    pub dq_max: [f32; NUM_MOTORS],
    /// Largest Kp passed through, N·m/rad. Default 200.
    pub kp_max: f32,
    /// Largest Kd passed through, N·m·s/rad. Default 10.
    pub kd_max: f32,
    /// Kd of the damping command, N·m·s/rad. Default 2 (soft enough to let a robot sit down).
    pub damping_kd: f32,
    /// Power limit, W, on the window mean of Σ|τ_est · q̇|. Default 1000 W (legged_sdk's
    /// PowerProtect factor 10; lower it for bench tests).
    pub power_limit_w: f32,
    /// Power window, samples (1..=[`POWER_WINDOW_MAX`]). Default 20 (25 ms at 800 Hz).
    pub power_window: usize,
    /// Largest time between two consecutive samples, and, when the backend tells the time,
    /// between the last sample and a failed read or a write, ns, before the watchdog trips.
    /// Default 10 ms (8 periods at 800 Hz); raise it for a slower loop.
    pub max_sample_gap_ns: u64,
    /// Consecutive failed, stale or invalid reads tolerated (also writes without a read in
    /// between) before the watchdog trips; the check for backends without [`Hal::sample_clock_ns`].
    /// Default 8 (10 ms at 800 Hz).
    pub max_missed_reads: u32,
    /// Largest age, in samples, of the state a command was computed from
    /// ([`SafetyLayer::write_command_computed_at`]). Default 8.
    pub max_command_age: u64,
    /// Motor temperature above which the torque limit is derated, °C. Default 70 °C, a project
    /// choice well below the critical one; set it from the motor's datasheet.
    pub motor_temp_warn_c: f32,
    /// Motor temperature at or above which the layer damps, °C. Default 100 °C (a project
    /// choice; the motors' own protections — Unitree's overheat mode, MIT error 1 — are acted on
    /// whatever their temperature).
    pub motor_temp_critical_c: f32,
    /// Battery state of charge below which the torque limit is derated, %. Default 20 %.
    pub battery_warn_soc_percent: f32,
    /// Battery state of charge at or below which the layer damps (lets the robot sit down
    /// before the BMS cuts power), %. Default 5 %.
    pub battery_critical_soc_percent: f32,
    /// Fraction of the torque limit left when a temperature or the charge reaches its critical
    /// threshold (0..=1); derating is linear from 1 at the warning threshold. Default 0.5.
    pub derate_floor: f32,
}

/// Why a configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SafetyConfigError {
    /// A limit is NaN or infinite.
    NonFinite,
    /// q_min > q_max for this motor.
    EmptyJointRange(usize),
    /// A torque, speed, gain limit, margin, damping gain or power limit is negative (or zero
    /// where zero makes no sense: `power_limit_w`, `max_sample_gap_ns`).
    Negative,
    /// `power_window` is 0 or above [`POWER_WINDOW_MAX`].
    PowerWindow,
    /// A warning threshold is not on the safe side of its critical one, or `derate_floor` is
    /// outside 0..=1.
    HealthThresholds,
}

impl core::fmt::Display for SafetyConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SafetyConfigError::NonFinite => f.write_str("a safety limit is NaN or infinite"),
            SafetyConfigError::EmptyJointRange(i) => {
                write!(f, "joint range of motor {i} is empty (q_min > q_max)")
            }
            SafetyConfigError::Negative => f.write_str(
                "a torque, speed, gain, margin, damping or power limit is negative (or the power limit or sample gap zero)",
            ),
            SafetyConfigError::PowerWindow => write!(
                f,
                "power window is 0 or above {POWER_WINDOW_MAX} samples"
            ),
            SafetyConfigError::HealthThresholds => f.write_str(
                "a warning threshold is not below its critical one (temperature) or above it (charge), or derate_floor is outside 0..=1",
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for SafetyConfigError {}

impl SafetyConfig {
    /// A configuration with the given joint, torque and speed limits and the documented
    /// defaults.
    pub fn new(
        q_min: [f32; NUM_MOTORS],
        q_max: [f32; NUM_MOTORS],
        tau_max: [f32; NUM_MOTORS],
        dq_max: [f32; NUM_MOTORS],
    ) -> Self {
        SafetyConfig {
            q_min,
            q_max,
            position_margin_rad: 0.087,
            tau_max,
            dq_max,
            kp_max: 200.0,
            kd_max: 10.0,
            damping_kd: 2.0,
            power_limit_w: 1000.0,
            power_window: 20,
            max_sample_gap_ns: 10_000_000,
            max_missed_reads: 8,
            max_command_age: 8,
            motor_temp_warn_c: 70.0,
            motor_temp_critical_c: 100.0,
            battery_warn_soc_percent: 20.0,
            battery_critical_soc_percent: 5.0,
            derate_floor: 0.5,
        }
    }

    fn per_leg(min: [f32; 3], max: [f32; 3], tau: [f32; 3], dq: [f32; 3]) -> Self {
        let leg = |v: [f32; 3]| core::array::from_fn(|i| v[i % 3]);
        SafetyConfig::new(leg(min), leg(max), leg(tau), leg(dq))
    }

    /// Go1: legged_sdk `go1_const.h` joint limits (hip ±1.047, thigh −0.663..2.966, calf
    /// −2.721..−0.837 rad) and the Go1 URDF torque and speed limits (23.7, 23.7, 35.55 N·m;
    /// 30.1, 30.1, 20.06 rad/s).
    pub fn go1() -> Self {
        Self::per_leg(
            [-1.047, -0.663, -2.721],
            [1.047, 2.966, -0.837],
            [23.7, 23.7, 35.55],
            [30.1, 30.1, 20.06],
        )
    }

    /// A1: legged_sdk `a1_const.h` joint limits (hip ±0.802, thigh −1.05..4.19, calf
    /// −2.7..−0.916 rad) and the A1 URDF torque and speed limits 33.5 N·m, 21 rad/s.
    pub fn a1() -> Self {
        Self::per_leg(
            [-0.802, -1.05, -2.7],
            [0.802, 4.19, -0.916],
            [33.5, 33.5, 33.5],
            [21.0, 21.0, 21.0],
        )
    }

    /// Checks every field once, at construction of the layer.
    pub fn validate(&self) -> Result<(), SafetyConfigError> {
        let scalars = [
            self.position_margin_rad,
            self.kp_max,
            self.kd_max,
            self.damping_kd,
            self.power_limit_w,
        ];
        let health = [
            self.motor_temp_warn_c,
            self.motor_temp_critical_c,
            self.battery_warn_soc_percent,
            self.battery_critical_soc_percent,
            self.derate_floor,
        ];
        let all = self
            .q_min
            .iter()
            .chain(&self.q_max)
            .chain(&self.tau_max)
            .chain(&self.dq_max)
            .chain(&scalars)
            .chain(&health);
        if all.clone().any(|x| !x.is_finite()) {
            return Err(SafetyConfigError::NonFinite);
        }
        if let Some(i) = (0..NUM_MOTORS).find(|&i| self.q_min[i] > self.q_max[i]) {
            return Err(SafetyConfigError::EmptyJointRange(i));
        }
        if self
            .tau_max
            .iter()
            .chain(&self.dq_max)
            .chain(&scalars)
            .any(|&x| x < 0.0)
            || self.power_limit_w <= 0.0
            || self.max_sample_gap_ns == 0
        {
            return Err(SafetyConfigError::Negative);
        }
        if self.power_window == 0 || self.power_window > POWER_WINDOW_MAX {
            return Err(SafetyConfigError::PowerWindow);
        }
        if self.motor_temp_warn_c >= self.motor_temp_critical_c
            || self.battery_warn_soc_percent <= self.battery_critical_soc_percent
            || !(0.0..=1.0).contains(&self.derate_floor)
        {
            return Err(SafetyConfigError::HealthThresholds);
        }
        Ok(())
    }
}

/// Latched fault flags (a bit set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Faults(pub u16);

impl Faults {
    /// The e-stop input was pressed.
    pub const ESTOP: Faults = Faults(1 << 0);
    /// The window mean of Σ|τ·q̇| exceeded the power limit.
    pub const POWER: Faults = Faults(1 << 1);
    /// A measured joint left its range by more than the margin.
    pub const POSITION: Faults = Faults(1 << 2);
    /// Samples too far apart in time, a failed read or a write too long after the last sample,
    /// or too many consecutive missed reads.
    pub const WATCHDOG: Faults = Faults(1 << 3);
    /// A command was computed from a state older than `max_command_age` samples.
    pub const STALE_COMMAND: Faults = Faults(1 << 4);
    /// The controller produced a NaN or infinite command.
    pub const NON_FINITE_COMMAND: Faults = Faults(1 << 5);
    /// A motor reported a fault code or its overheat mode ([`MotorState::reports_fault`]).
    pub const MOTOR_FAULT: Faults = Faults(1 << 6);
    /// A motor temperature reached [`SafetyConfig::motor_temp_critical_c`].
    pub const OVERHEAT: Faults = Faults(1 << 7);
    /// The battery's charge fell to [`SafetyConfig::battery_critical_soc_percent`].
    pub const BATTERY: Faults = Faults(1 << 8);

    /// No fault.
    pub const fn none() -> Faults {
        Faults(0)
    }
    /// True when no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// True when every flag of `other` is set.
    pub const fn contains(self, other: Faults) -> bool {
        self.0 & other.0 == other.0
    }
    fn insert(&mut self, other: Faults) {
        self.0 |= other.0;
    }

    /// Every flag with its name, in bit order.
    const NAMED: [(Faults, &'static str); 9] = [
        (Faults::ESTOP, "ESTOP"),
        (Faults::POWER, "POWER"),
        (Faults::POSITION, "POSITION"),
        (Faults::WATCHDOG, "WATCHDOG"),
        (Faults::STALE_COMMAND, "STALE_COMMAND"),
        (Faults::NON_FINITE_COMMAND, "NON_FINITE_COMMAND"),
        (Faults::MOTOR_FAULT, "MOTOR_FAULT"),
        (Faults::OVERHEAT, "OVERHEAT"),
        (Faults::BATTERY, "BATTERY"),
    ];
}

/// The set flags' names joined by `+` (`WATCHDOG+POWER`), `none` when empty, and any bit
/// without a name in hex, so that a report never hides a flag.
impl core::fmt::Display for Faults {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.is_empty() {
            return f.write_str("none");
        }
        let mut rest = self.0;
        let mut first = true;
        for (flag, name) in Self::NAMED {
            if self.contains(flag) {
                f.write_str(if first { "" } else { "+" })?;
                f.write_str(name)?;
                rest &= !flag.0;
                first = false;
            }
        }
        if rest != 0 {
            write!(f, "{}{rest:#06x}", if first { "" } else { "+" })?;
        }
        Ok(())
    }
}

/// Errors of the safety layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SafetyError<E> {
    /// The wrapped HAL failed.
    Inner(E),
    /// The wrapped HAL returned a sample that breaks the `Hal` contract (kind `Stale` for a tick
    /// that did not advance or a timestamp going back, `Format` for NaN/inf); it was discarded.
    InvalidSample(ErrorKind),
    /// The command had a NaN or infinite value: damping was sent instead (and
    /// [`Faults::NON_FINITE_COMMAND`] latched). Kind [`ErrorKind::OutOfRange`], as the `Hal`
    /// contract asks of a refused non-finite command.
    NonFiniteCommand,
}

impl<E: Error> Error for SafetyError<E> {
    fn kind(&self) -> ErrorKind {
        match self {
            SafetyError::Inner(e) => e.kind(),
            SafetyError::InvalidSample(k) => *k,
            SafetyError::NonFiniteCommand => ErrorKind::OutOfRange,
        }
    }
}

impl<E: core::fmt::Display> core::fmt::Display for SafetyError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SafetyError::Inner(e) => write!(f, "wrapped HAL failed: {e}"),
            SafetyError::InvalidSample(k) => {
                write!(f, "sample breaks the Hal contract ({k}); discarded")
            }
            SafetyError::NonFiniteCommand => {
                f.write_str("non-finite command; damping sent instead")
            }
        }
    }
}

#[cfg(feature = "std")]
impl<E: std::error::Error + 'static> std::error::Error for SafetyError<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SafetyError::Inner(e) => Some(e),
            _ => None,
        }
    }
}

/// Counters for diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SafetyCounters {
    /// Reads that failed in the wrapped HAL.
    pub failed_reads: u64,
    /// Samples discarded as stale or non-finite.
    pub invalid_samples: u64,
    /// Commands replaced by damping.
    pub damped_commands: u64,
    /// Commands whose targets, gains or torque were clamped.
    pub shaped_commands: u64,
    /// Samples in which some motor's torque limit was derated (temperature or battery).
    pub derated_samples: u64,
    /// Samples in which some motor reported a fault code or its overheat mode.
    pub motor_fault_samples: u64,
}

/// Motor and battery health as the layer last saw it, for diagnostics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HealthReport {
    /// Torque limit in force per motor after derating, N·m.
    pub tau_limit: [f32; NUM_MOTORS],
    /// Bit i set: motor i reported a fault code or its overheat mode in the last sample.
    pub motors_reporting_fault: u16,
    /// Bit i set: motor i's temperature or fault code is unknown (the backend cannot report
    /// it, e.g. MIT replies of DLC 6), so neither could be acted on.
    pub motors_health_unknown: u16,
    /// The hottest motor with a known temperature: (index, °C).
    pub hottest_motor: Option<(usize, f32)>,
    /// The battery as last reported.
    pub battery: Battery,
}

/// The torque the motor's own PD law produces for `command` at the measured `state`, N·m:
/// Kp(q* − q) + Kd(q̇* − q̇) + τ_ff, evaluated in f64 so no finite f32 input overflows.
///
/// A damping command (Kp = 0, q̇* = 0, τ_ff = 0) gives the viscous torque −Kd·q̇.
pub fn motor_pd_torque(command: &MotorCommand, state: &MotorState) -> f64 {
    let f = f64::from;
    f(command.kp) * (f(command.q) - f(state.q))
        + f(command.kd) * (f(command.dq) - f(state.dq))
        + f(command.tau)
}

/// Bounds of one motor's command, as [`bound_motor_command`] applies them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorLimits {
    /// Joint range for the position target, rad.
    pub q_min: f32,
    /// Upper end of the joint range, rad.
    pub q_max: f32,
    /// Speed limit for the velocity target, rad/s.
    pub dq_max: f32,
    /// Torque limit of the PD law's output, N·m (≥ 0).
    pub tau_max: f32,
    /// Largest Kp, N·m/rad.
    pub kp_max: f32,
    /// Largest Kd, N·m·s/rad.
    pub kd_max: f32,
}

/// Relative slack kept below the torque limit when gains are scaled, so that f32 rounding of the
/// scaled values cannot push the prediction back over it.
const SCALE_SLACK: f64 = 1e-5;

/// Relative slack kept below the PD budget when targets are moved: the moved targets are rounded
/// to f32 (an ulp of a few rad times Kp 200 is ~1e-4 N·m), and without it that rounding would
/// fall to the gain scaling, which changes the controller's gains for nothing.
const TARGET_SLACK: f64 = 1e-4;

/// One motor's command, bounded: finite input in, a command whose fields are within `limits` and
/// whose [`motor_pd_torque`] at `measured` is within ±`tau_max` out. Without a measured state
/// only the ranges are applied. Servo commands keep their mode; any other mode becomes damping.
///
/// Order (the module docs say why): clamp every field into its range; if the PD part does not
/// fit in what τ_ff leaves, move q* and q̇* toward the measured state by the one factor that
/// makes it fit; if the result still exceeds the limit (a measured state outside the target
/// bounds, or rounding), scale Kp, Kd and τ_ff down together.
pub fn bound_motor_command(
    command: &MotorCommand,
    measured: Option<&MotorState>,
    limits: &MotorLimits,
) -> MotorCommand {
    let t_max = limits.tau_max;
    let mut m = match command.mode {
        MotorMode::Servo => MotorCommand::servo(
            command.q.clamp(limits.q_min, limits.q_max),
            command.dq.clamp(-limits.dq_max, limits.dq_max),
            command.tau.clamp(-t_max, t_max),
            command.kp.clamp(0.0, limits.kp_max),
            command.kd.clamp(0.0, limits.kd_max),
        ),
        // Damping, and any mode this layer does not know how to bound, becomes damping.
        _ => MotorCommand::damping(command.kd.clamp(0.0, limits.kd_max)),
    };
    let Some(s) = measured else {
        return m;
    };
    let t = f64::from(t_max);
    if m.mode == MotorMode::Servo {
        let pd = motor_pd_torque(&m, s) - f64::from(m.tau);
        let (lo, hi) = (-t - f64::from(m.tau), t - f64::from(m.tau));
        // lo ≤ 0 ≤ hi, so the factor is in [0, 1): the targets move toward the measured state.
        let factor = if pd > hi {
            Some(hi / pd * (1.0 - TARGET_SLACK))
        } else if pd < lo {
            Some(lo / pd * (1.0 - TARGET_SLACK))
        } else {
            None
        };
        if let Some(k) = factor {
            let toward = |target: f32, meas: f32| {
                (f64::from(meas) + k * (f64::from(target) - f64::from(meas))) as f32
            };
            m.q = toward(m.q, s.q).clamp(limits.q_min, limits.q_max);
            m.dq = toward(m.dq, s.dq).clamp(-limits.dq_max, limits.dq_max);
        }
    }
    let total = motor_pd_torque(&m, s).abs();
    if total > t {
        let k = t / total * (1.0 - SCALE_SLACK);
        m.kp = (f64::from(m.kp) * k) as f32;
        m.kd = (f64::from(m.kd) * k) as f32;
        m.tau = (f64::from(m.tau) * k) as f32;
        if motor_pd_torque(&m, s).abs() > t {
            // Not reached with the slack above; zero output is the bound that always holds.
            m.kp = 0.0;
            m.kd = 0.0;
            m.tau = 0.0;
        }
    }
    m
}

/// Derating factor for a value `excess` of the way from its warning (0) to its critical (1)
/// threshold: 1 at or before the warning, `floor` at the critical one, linear between.
fn derate(excess: f32, floor: f32) -> f32 {
    1.0 - (1.0 - floor) * excess.clamp(0.0, 1.0)
}

/// Wraps a HAL and enforces [`SafetyConfig`]. Implements [`Hal`] itself, so the firmware loop
/// reads and writes through it.
#[derive(Debug)]
pub struct SafetyLayer<H> {
    inner: H,
    config: SafetyConfig,
    faults: Faults,
    estop_pressed: bool,
    last_state: Option<RobotState>,
    /// Timestamp of the last accepted sample, ns; `None` until one arrives after construction
    /// or [`SafetyLayer::clear_faults`] (the watchdog's time baseline).
    last_sample_ns: Option<u64>,
    missed_reads: u32,
    writes_since_read: u32,
    power_ring: [f32; POWER_WINDOW_MAX],
    power_len: usize,
    power_next: usize,
    /// Torque limit per motor after derating, N·m.
    tau_limit: [f32; NUM_MOTORS],
    counters: SafetyCounters,
}

impl<H: Hal> SafetyLayer<H> {
    /// Wraps `inner` after validating `config`.
    pub fn new(inner: H, config: SafetyConfig) -> Result<Self, SafetyConfigError> {
        config.validate()?;
        Ok(SafetyLayer {
            inner,
            config,
            faults: Faults::none(),
            estop_pressed: false,
            last_state: None,
            last_sample_ns: None,
            missed_reads: 0,
            writes_since_read: 0,
            power_ring: [0.0; POWER_WINDOW_MAX],
            power_len: 0,
            power_next: 0,
            tau_limit: config.tau_max,
            counters: SafetyCounters::default(),
        })
    }

    /// The wrapped HAL.
    pub fn inner(&self) -> &H {
        &self.inner
    }

    /// The wrapped HAL, mutably (for backend-specific calls; bypassing the layer for writes
    /// defeats it).
    pub fn inner_mut(&mut self) -> &mut H {
        &mut self.inner
    }

    /// The configuration in force.
    pub fn config(&self) -> &SafetyConfig {
        &self.config
    }

    /// Latched faults; empty when commands pass through (shaped).
    pub fn faults(&self) -> Faults {
        self.faults
    }

    /// Diagnostics counters.
    pub fn counters(&self) -> &SafetyCounters {
        &self.counters
    }

    /// Motor and battery health from the last accepted sample, and the derated torque limits.
    pub fn health(&self) -> HealthReport {
        let mut report = HealthReport {
            tau_limit: self.tau_limit,
            motors_reporting_fault: 0,
            motors_health_unknown: 0,
            hottest_motor: None,
            battery: Battery::default(),
        };
        let Some(s) = &self.last_state else {
            report.motors_health_unknown = (1 << NUM_MOTORS) - 1;
            return report;
        };
        for (i, m) in s.motors.iter().enumerate() {
            if m.reports_fault() {
                report.motors_reporting_fault |= 1 << i;
            }
            if m.temperature_c.is_none() || m.fault.is_none() {
                report.motors_health_unknown |= 1 << i;
            }
            if let Some(t) = m.temperature_c
                && report.hottest_motor.is_none_or(|(_, hot)| t > hot)
            {
                report.hottest_motor = Some((i, t));
            }
        }
        report.battery = s.battery;
        report
    }

    /// The window mean of Σ|τ_est·q̇| over the last samples, W.
    pub fn mean_power_w(&self) -> f32 {
        if self.power_len == 0 {
            return 0.0;
        }
        self.power_ring[..self.power_len].iter().sum::<f32>() / self.power_len as f32
    }

    /// Feeds the e-stop input (call every tick with the input's state). Pressing latches
    /// [`Faults::ESTOP`]; releasing does not clear it.
    pub fn set_estop(&mut self, pressed: bool) {
        self.estop_pressed = pressed;
        if pressed {
            self.faults.insert(Faults::ESTOP);
        }
    }

    /// Clears the latched faults if the e-stop is released and the last measured joints are
    /// within range with healthy motors and battery; returns the faults still set. The watchdog
    /// (its time baseline included) and the power window restart.
    pub fn clear_faults(&mut self) -> Faults {
        if self.estop_pressed {
            return self.faults;
        }
        if let Some(s) = self.last_state
            && (self.position_violation(&s) || !self.health_faults(&s).is_empty())
        {
            return self.faults;
        }
        self.faults = Faults::none();
        self.missed_reads = 0;
        self.writes_since_read = 0;
        self.last_sample_ns = None;
        self.power_len = 0;
        self.power_next = 0;
        self.faults
    }

    fn position_violation(&self, s: &RobotState) -> bool {
        let m = self.config.position_margin_rad;
        (0..NUM_MOTORS).any(|i| {
            let q = s.motors[i].q;
            q < self.config.q_min[i] - m || q > self.config.q_max[i] + m
        })
    }

    /// The health faults `s` shows (motor fault, overheat, battery), without latching them.
    fn health_faults(&self, s: &RobotState) -> Faults {
        let c = &self.config;
        let mut f = Faults::none();
        if s.motors.iter().any(MotorState::reports_fault) {
            f.insert(Faults::MOTOR_FAULT);
        }
        if s.motors.iter().any(|m| {
            m.temperature_c
                .is_some_and(|t| t >= c.motor_temp_critical_c)
        }) {
            f.insert(Faults::OVERHEAT);
        }
        if s.battery
            .soc_percent
            .is_some_and(|soc| soc <= c.battery_critical_soc_percent)
        {
            f.insert(Faults::BATTERY);
        }
        f
    }

    /// Latches the health faults of `s` and derates the torque limits by its temperatures and
    /// charge.
    fn apply_health(&mut self, s: &RobotState) {
        let c = self.config;
        let health = self.health_faults(s);
        self.faults.insert(health);
        if health.contains(Faults::MOTOR_FAULT) {
            self.counters.motor_fault_samples += 1;
        }
        let battery = s.battery.soc_percent.map_or(1.0, |soc| {
            let span = c.battery_warn_soc_percent - c.battery_critical_soc_percent;
            derate((c.battery_warn_soc_percent - soc) / span, c.derate_floor)
        });
        let span = c.motor_temp_critical_c - c.motor_temp_warn_c;
        let mut derated = false;
        for (i, m) in s.motors.iter().enumerate() {
            let thermal = m.temperature_c.map_or(1.0, |t| {
                derate((t - c.motor_temp_warn_c) / span, c.derate_floor)
            });
            let factor = thermal.min(battery);
            derated |= factor < 1.0;
            self.tau_limit[i] = c.tau_max[i] * factor;
        }
        if derated {
            self.counters.derated_samples += 1;
        }
    }

    fn miss(&mut self) {
        if self.last_sample_ns.is_none() {
            // Not armed yet (module docs): nothing has been heard that could have gone silent.
            return;
        }
        self.missed_reads = self.missed_reads.saturating_add(1);
        if self.missed_reads > self.config.max_missed_reads {
            self.faults.insert(Faults::WATCHDOG);
        }
    }

    /// Trips the watchdog when the backend's clock says the last sample is too old.
    fn check_sample_age(&mut self) {
        if let (Some(now), Some(last)) = (self.inner.sample_clock_ns(), self.last_sample_ns)
            && now.saturating_sub(last) > self.config.max_sample_gap_ns
        {
            self.faults.insert(Faults::WATCHDOG);
        }
    }

    fn push_power(&mut self, s: &RobotState) {
        let p: f32 = s.motors.iter().map(|m| (m.tau_est * m.dq).abs()).sum();
        self.power_ring[self.power_next] = p;
        self.power_next = (self.power_next + 1) % self.config.power_window;
        self.power_len = (self.power_len + 1).min(self.config.power_window);
        if self.power_len == self.config.power_window
            && self.mean_power_w() > self.config.power_limit_w
        {
            self.faults.insert(Faults::POWER);
        }
    }

    fn limits(&self, i: usize) -> MotorLimits {
        let c = &self.config;
        MotorLimits {
            q_min: c.q_min[i],
            q_max: c.q_max[i],
            dq_max: c.dq_max[i],
            tau_max: self.tau_limit[i],
            kp_max: c.kp_max,
            kd_max: c.kd_max,
        }
    }

    /// The command actually sent for `command`, given the current faults and last state.
    /// Pure apart from latching [`Faults::NON_FINITE_COMMAND`] and counting.
    pub fn shape(&mut self, command: &RobotCommand) -> RobotCommand {
        if self.faults.is_empty() && !command.is_finite() {
            self.faults.insert(Faults::NON_FINITE_COMMAND);
        }
        let damp = !self.faults.is_empty();
        let asked = if damp {
            self.counters.damped_commands += 1;
            RobotCommand::damping(self.config.damping_kd)
        } else {
            *command
        };
        let mut out = asked;
        for (i, m) in out.motors.iter_mut().enumerate() {
            let measured = self.last_state.as_ref().map(|s| &s.motors[i]);
            *m = bound_motor_command(m, measured, &self.limits(i));
        }
        if !out.is_finite() {
            // Unreachable with finite input and validated limits; kept as the last line.
            self.faults.insert(Faults::NON_FINITE_COMMAND);
            self.counters.damped_commands += u64::from(!damp);
            return RobotCommand::damping(self.config.damping_kd);
        }
        if !damp && out != asked {
            self.counters.shaped_commands += 1;
        }
        out
    }

    /// Like [`Hal::write_command`], for a controller that says which sample (`state_tick`) the
    /// command was computed from: a command older than `max_command_age` samples latches
    /// [`Faults::STALE_COMMAND`] (a stalled planner/controller thread), and so does one that
    /// claims a sample the layer has not read yet (`state_tick` ahead of the last sample: no
    /// command can be computed from the future, so its age is unknown, not zero).
    pub fn write_command_computed_at(
        &mut self,
        command: &RobotCommand,
        state_tick: u64,
    ) -> Result<(), SafetyError<H::Error>> {
        if let Some(s) = &self.last_state
            && (state_tick > s.tick
                || s.tick.saturating_sub(state_tick) > self.config.max_command_age)
        {
            self.faults.insert(Faults::STALE_COMMAND);
        }
        self.write_shaped(command)
    }

    fn write_shaped(&mut self, command: &RobotCommand) -> Result<(), SafetyError<H::Error>> {
        self.writes_since_read = self.writes_since_read.saturating_add(1);
        if self.writes_since_read > 1 {
            // Writing again without a fresh sample in between: the loop is running blind.
            self.miss();
        }
        self.check_sample_age();
        let out = self.shape(command);
        self.inner.write_command(&out).map_err(SafetyError::Inner)?;
        if command.is_finite() {
            Ok(())
        } else {
            Err(SafetyError::NonFiniteCommand)
        }
    }
}

impl<H: Hal> ErrorType for SafetyLayer<H> {
    type Error = SafetyError<H::Error>;
}

impl<H: Hal> Hal for SafetyLayer<H> {
    fn read_state(&mut self, out: &mut RobotState) -> Result<(), Self::Error> {
        let mut s = *out;
        if let Err(e) = self.inner.read_state(&mut s) {
            self.counters.failed_reads += 1;
            self.miss();
            self.check_sample_age();
            return Err(SafetyError::Inner(e));
        }
        let kind = if !s.is_finite() {
            Some(ErrorKind::Format)
        } else if let Some(last) = &self.last_state {
            (s.tick <= last.tick || s.timestamp_ns < last.timestamp_ns).then_some(ErrorKind::Stale)
        } else {
            None
        };
        if let Some(kind) = kind {
            self.counters.invalid_samples += 1;
            self.miss();
            self.check_sample_age();
            return Err(SafetyError::InvalidSample(kind));
        }
        if let Some(last) = self.last_sample_ns
            && s.timestamp_ns.saturating_sub(last) > self.config.max_sample_gap_ns
        {
            // The loop (or the link) was away longer than allowed; the motors held the last
            // command meanwhile.
            self.faults.insert(Faults::WATCHDOG);
        }
        self.last_sample_ns = Some(s.timestamp_ns);
        self.missed_reads = 0;
        self.writes_since_read = 0;
        if self.position_violation(&s) {
            self.faults.insert(Faults::POSITION);
        }
        self.apply_health(&s);
        self.push_power(&s);
        self.last_state = Some(s);
        *out = s;
        Ok(())
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), Self::Error> {
        self.write_shaped(command)
    }

    fn max_blocking_ns(&self) -> u64 {
        self.inner.max_blocking_ns()
    }

    fn sample_clock_ns(&self) -> Option<u64> {
        self.inner.sample_clock_ns()
    }
}
