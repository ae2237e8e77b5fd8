//! The safety layer the firmware puts between its controller and any [`Hal`].
//!
//! It owns the last word on what reaches the motors. Every command passes through, in order:
//! the latched-fault check (any fault → damping), the finiteness check, command staleness,
//! then shaping — targets clamped into the joint limits, gains into their ranges, feed-forward
//! torque reduced so the hybrid torque Kp(q* − q) + Kd(q̇* − q̇) + τ predicted from the last
//! measured state stays within the torque limit as far as τ alone can do it: τ is itself kept
//! within ±limit and targets and gains are not changed for this, so a predicted PD part larger
//! than twice the limit is only partly offset (the motor's own saturation bounds the rest).
//! A final finiteness check runs on the result.
//!
//! Faults (e-stop, power limit, joint outside its range, watchdog, stale controller, non-finite
//! command) are **latched**: from then on only damping (Kd only, zero torque, zero Kp) is sent
//! until [`SafetyLayer::clear_faults`] is called with the cause gone. This mirrors
//! legged_control's `SafetyChecker` (a defined state, never a panic) and Unitree's PowerProtect
//! (which drops all motors to mode 0 and stays there).
//!
//! The power check follows the idea of legged_sdk's `Safety::PowerProtect` (estimate
//! P = Σ|τ_est · q̇| over the 12 joints and compare with a limit; the SDK's limit is
//! factor/10 · 1000 W and it trips on a counter that rises while P is above it): here the mean of P
//! over a sliding window of samples is compared with the limit, which has the same effect
//! (tolerate short peaks, stop sustained overload) with one tunable less.

use crate::{
    Error, ErrorKind, ErrorType, Hal, MotorCommand, MotorMode, NUM_MOTORS, RobotCommand, RobotState,
};

/// Largest power window, samples.
pub const POWER_WINDOW_MAX: usize = 64;

/// Limits and thresholds. All angles rad, torques N·m, gains SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyConfig {
    /// Lower joint limit per motor, rad. Position targets are clamped into [q_min, q_max].
    pub q_min: [f32; NUM_MOTORS],
    /// Upper joint limit per motor, rad.
    pub q_max: [f32; NUM_MOTORS],
    /// A measured joint further than this outside [q_min, q_max] trips the position fault, rad.
    /// Default 0.087 rad (5°, legged_sdk PositionProtect's default margin).
    pub position_margin_rad: f32,
    /// Torque limit per motor, N·m (symmetric).
    pub tau_max: [f32; NUM_MOTORS],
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
    /// Consecutive failed, stale or invalid reads tolerated (also writes without a read in
    /// between) before the watchdog trips. Default 8 (10 ms at 800 Hz).
    pub max_missed_reads: u32,
    /// Largest age, in samples, of the state a command was computed from
    /// ([`SafetyLayer::write_command_computed_at`]). Default 8.
    pub max_command_age: u64,
}

/// Why a configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SafetyConfigError {
    /// A limit is NaN or infinite.
    NonFinite,
    /// q_min > q_max for this motor.
    EmptyJointRange(usize),
    /// A torque limit, gain limit, margin, damping gain or power limit is negative (or zero
    /// where zero makes no sense: `power_limit_w`).
    Negative,
    /// `power_window` is 0 or above [`POWER_WINDOW_MAX`].
    PowerWindow,
}

impl core::fmt::Display for SafetyConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SafetyConfigError::NonFinite => f.write_str("a safety limit is NaN or infinite"),
            SafetyConfigError::EmptyJointRange(i) => {
                write!(f, "joint range of motor {i} is empty (q_min > q_max)")
            }
            SafetyConfigError::Negative => f.write_str(
                "a torque, gain, margin, damping or power limit is negative (or the power limit zero)",
            ),
            SafetyConfigError::PowerWindow => write!(
                f,
                "power window is 0 or above {POWER_WINDOW_MAX} samples"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for SafetyConfigError {}

impl SafetyConfig {
    /// A configuration with the given joint and torque limits and the documented defaults.
    pub fn new(
        q_min: [f32; NUM_MOTORS],
        q_max: [f32; NUM_MOTORS],
        tau_max: [f32; NUM_MOTORS],
    ) -> Self {
        SafetyConfig {
            q_min,
            q_max,
            position_margin_rad: 0.087,
            tau_max,
            kp_max: 200.0,
            kd_max: 10.0,
            damping_kd: 2.0,
            power_limit_w: 1000.0,
            power_window: 20,
            max_missed_reads: 8,
            max_command_age: 8,
        }
    }

    fn per_leg(min: [f32; 3], max: [f32; 3], tau: [f32; 3]) -> Self {
        let mut q_min = [0.0; NUM_MOTORS];
        let mut q_max = [0.0; NUM_MOTORS];
        let mut tau_max = [0.0; NUM_MOTORS];
        for i in 0..NUM_MOTORS {
            q_min[i] = min[i % 3];
            q_max[i] = max[i % 3];
            tau_max[i] = tau[i % 3];
        }
        SafetyConfig::new(q_min, q_max, tau_max)
    }

    /// Go1: legged_sdk `go1_const.h` joint limits (hip ±1.047, thigh −0.663..2.966, calf
    /// −2.721..−0.837 rad) and the Go1 URDF torque limits (23.7, 23.7, 35.55 N·m).
    pub fn go1() -> Self {
        Self::per_leg(
            [-1.047, -0.663, -2.721],
            [1.047, 2.966, -0.837],
            [23.7, 23.7, 35.55],
        )
    }

    /// A1: legged_sdk `a1_const.h` joint limits (hip ±0.802, thigh −1.05..4.19, calf
    /// −2.7..−0.916 rad) and the A1 URDF torque limit 33.5 N·m.
    pub fn a1() -> Self {
        Self::per_leg(
            [-0.802, -1.05, -2.7],
            [0.802, 4.19, -0.916],
            [33.5, 33.5, 33.5],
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
        let all = self
            .q_min
            .iter()
            .chain(&self.q_max)
            .chain(&self.tau_max)
            .chain(&scalars);
        if all.clone().any(|x| !x.is_finite()) {
            return Err(SafetyConfigError::NonFinite);
        }
        if let Some(i) = (0..NUM_MOTORS).find(|&i| self.q_min[i] > self.q_max[i]) {
            return Err(SafetyConfigError::EmptyJointRange(i));
        }
        if self.tau_max.iter().chain(&scalars).any(|&x| x < 0.0) || self.power_limit_w <= 0.0 {
            return Err(SafetyConfigError::Negative);
        }
        if self.power_window == 0 || self.power_window > POWER_WINDOW_MAX {
            return Err(SafetyConfigError::PowerWindow);
        }
        Ok(())
    }
}

/// Latched fault flags (a bit set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Faults(pub u8);

impl Faults {
    /// The e-stop input was pressed.
    pub const ESTOP: Faults = Faults(1 << 0);
    /// The window mean of Σ|τ·q̇| exceeded the power limit.
    pub const POWER: Faults = Faults(1 << 1);
    /// A measured joint left its range by more than the margin.
    pub const POSITION: Faults = Faults(1 << 2);
    /// Too many consecutive missed reads (failed, stale, invalid, or none between writes).
    pub const WATCHDOG: Faults = Faults(1 << 3);
    /// A command was computed from a state older than `max_command_age` samples.
    pub const STALE_COMMAND: Faults = Faults(1 << 4);
    /// The controller produced a NaN or infinite command.
    pub const NON_FINITE_COMMAND: Faults = Faults(1 << 5);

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
    missed_reads: u32,
    writes_since_read: u32,
    power_ring: [f32; POWER_WINDOW_MAX],
    power_len: usize,
    power_next: usize,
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
            missed_reads: 0,
            writes_since_read: 0,
            power_ring: [0.0; POWER_WINDOW_MAX],
            power_len: 0,
            power_next: 0,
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
    /// within range; returns the faults still set. The watchdog and power window restart.
    pub fn clear_faults(&mut self) -> Faults {
        if self.estop_pressed {
            return self.faults;
        }
        if let Some(s) = self.last_state
            && self.position_violation(&s)
        {
            return self.faults;
        }
        self.faults = Faults::none();
        self.missed_reads = 0;
        self.writes_since_read = 0;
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

    fn miss(&mut self) {
        self.missed_reads = self.missed_reads.saturating_add(1);
        if self.missed_reads > self.config.max_missed_reads {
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

    /// The command actually sent for `command`, given the current faults and last state.
    /// Pure apart from latching [`Faults::NON_FINITE_COMMAND`] and counting.
    pub fn shape(&mut self, command: &RobotCommand) -> RobotCommand {
        if self.faults.is_empty() && !command.is_finite() {
            self.faults.insert(Faults::NON_FINITE_COMMAND);
        }
        if !self.faults.is_empty() {
            self.counters.damped_commands += 1;
            return RobotCommand::damping(self.config.damping_kd);
        }
        let c = &self.config;
        let mut out = *command;
        let mut shaped = false;
        for (i, m) in out.motors.iter_mut().enumerate() {
            let before = *m;
            match m.mode {
                MotorMode::Servo => {
                    m.q = m.q.clamp(c.q_min[i], c.q_max[i]);
                    m.kp = m.kp.clamp(0.0, c.kp_max);
                    m.kd = m.kd.clamp(0.0, c.kd_max);
                    let t_max = c.tau_max[i];
                    let mut tau = m.tau.clamp(-t_max, t_max);
                    if let Some(s) = &self.last_state {
                        // Predicted hybrid torque at the last measured state; the PD part can
                        // only be met by moving τ_ff, never by raising gains.
                        let pd = m.kp * (m.q - s.motors[i].q) + m.kd * (m.dq - s.motors[i].dq);
                        if pd.is_finite() {
                            let total = (pd + tau).clamp(-t_max, t_max);
                            tau = (total - pd).clamp(-t_max, t_max);
                        }
                    }
                    m.tau = tau;
                }
                // Damping, and any mode this layer does not know how to bound, becomes damping.
                _ => *m = MotorCommand::damping(m.kd.clamp(0.0, c.kd_max)),
            }
            shaped |= *m != before;
        }
        if !out.is_finite() {
            // Unreachable with finite input and validated limits; kept as the last line.
            self.faults.insert(Faults::NON_FINITE_COMMAND);
            self.counters.damped_commands += 1;
            return RobotCommand::damping(self.config.damping_kd);
        }
        if shaped {
            self.counters.shaped_commands += 1;
        }
        out
    }

    /// Like [`Hal::write_command`], for a controller that says which sample (`state_tick`) the
    /// command was computed from: a command older than `max_command_age` samples latches
    /// [`Faults::STALE_COMMAND`] (a stalled planner/controller thread).
    pub fn write_command_computed_at(
        &mut self,
        command: &RobotCommand,
        state_tick: u64,
    ) -> Result<(), SafetyError<H::Error>> {
        if let Some(s) = &self.last_state
            && s.tick.saturating_sub(state_tick) > self.config.max_command_age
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
            return Err(SafetyError::InvalidSample(kind));
        }
        self.missed_reads = 0;
        self.writes_since_read = 0;
        if self.position_violation(&s) {
            self.faults.insert(Faults::POSITION);
        }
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
}
