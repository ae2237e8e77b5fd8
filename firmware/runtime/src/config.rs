//! The firmware binary's configuration: a TOML file, then command-line flags over it, checked
//! once, completely, before anything is opened or moves ([`FirmwareConfig::validate`]). Typed
//! enums, no string lookups with silent defaults: an unknown key is an error too.
//!
//! ```toml
//! robot = "go1"              # go1 | a1 | aliengo
//! robot_index = 0            # which robot of a team (the iceoryx2 service names carry it)
//!
//! [hal]
//! backend = "unitree-udp"    # unitree-udp | socketcan | sim (the simulator served on loopback)
//! robot_addr = "192.168.123.10:8007"
//! local_addr = "192.168.123.162:8090"
//! can_interfaces = ["can0", "can1", "can2", "can3"]
//!
//! [rt]
//! period_us = 1250           # 800 Hz
//! priority = 80              # SCHED_FIFO 1..=99; 0 = stay SCHED_OTHER
//! cpu = 1                    # optional: pin the loop to this CPU
//! lock_memory = true         # mlockall(MCL_CURRENT | MCL_FUTURE)
//! max_sleep_us = 0           # 0: one sleep per period; 150 on a quiet VM (see RtConfig)
//!
//! [safety]
//! max_plan_age_s = 0.05      # no plan newer than this → safe stand
//! stand_s = 2.0              # then damping
//! damping_kd = 2.0
//!
//! [gait]
//! period_s = 0.5
//! duty = 0.6
//!
//! [gains]                    # optional WBC overrides
//! foot_kp = 400.0
//! ```

use std::net::SocketAddr;
use std::path::Path;

use hal::safety::SafetyConfig;
use mra_wbc::WbcSettings;
use quad_model::NV;
use serde::Deserialize;
use terrain::GaitParams;

/// The robot the firmware runs: the model crate's kind, read by its lower-case name.
pub use quad_model::RobotKind;

/// The safety layer's limits of `kind`: Unitree's own for the Go1 and A1, the model's joint and
/// torque limits for the Aliengo.
pub fn safety_config(kind: RobotKind) -> SafetyConfig {
    match kind {
        RobotKind::Go1 => SafetyConfig::go1(),
        RobotKind::A1 => SafetyConfig::a1(),
        RobotKind::Aliengo => {
            let lim = *kind.model().limits();
            SafetyConfig::new(
                lim.q_min.map(|x| x as f32),
                lim.q_max.map(|x| x as f32),
                lim.tau_max.map(|x| x as f32),
                lim.dq_max.map(|x| x as f32),
            )
        }
    }
}

/// `kind` from a flag's value.
fn parse_robot(s: &str) -> Result<RobotKind, ConfigError> {
    RobotKind::from_name(s)
        .ok_or_else(|| ConfigError::Invalid(format!("robot {s:?}: expected go1, a1 or aliengo")))
}

/// Which HAL backend drives the motors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HalBackend {
    /// Unitree's low-level UDP protocol (Go1, A1).
    UnitreeUdp,
    /// MIT-mode motors on SocketCAN, one bus per leg.
    Socketcan,
    /// The simulator (`sim serve`) over the Unitree UDP protocol on loopback.
    Sim,
}

impl HalBackend {
    fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "unitree-udp" => Ok(HalBackend::UnitreeUdp),
            "socketcan" => Ok(HalBackend::Socketcan),
            "sim" => Ok(HalBackend::Sim),
            _ => Err(ConfigError::Invalid(format!(
                "hal {s:?}: expected unitree-udp, socketcan or sim"
            ))),
        }
    }
}

/// `[hal]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HalConfig {
    /// The backend. Default `unitree-udp`.
    pub backend: HalBackend,
    /// The robot's address (Unitree UDP). Default 192.168.123.10:8007 (the Go1's MCU); for
    /// `sim`, 127.0.0.1:8007 unless set.
    pub robot_addr: Option<SocketAddr>,
    /// Local address to bind (Unitree UDP). Default 0.0.0.0:8090 (`sim`: 127.0.0.1:0); bind the
    /// robot link's interface address on a robot (see the README).
    pub local_addr: Option<SocketAddr>,
    /// SocketCAN interfaces, one per leg (FR, FL, RR, RL). Default can0..can3.
    pub can_interfaces: Vec<String>,
}

impl Default for HalConfig {
    fn default() -> Self {
        HalConfig {
            backend: HalBackend::UnitreeUdp,
            robot_addr: None,
            local_addr: None,
            can_interfaces: (0..4).map(|i| format!("can{i}")).collect(),
        }
    }
}

/// `[rt]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RtConfig {
    /// Loop period, µs. Default 1250 (800 Hz). 500 ..= 10000.
    pub period_us: u64,
    /// SCHED_FIFO priority 1 ..= 99, 0 to stay SCHED_OTHER. Default 80 (above the kernel's
    /// threaded IRQs at 50, below its watchdogs at 99). Where not permitted, the loop warns
    /// and runs SCHED_OTHER.
    pub priority: u8,
    /// CPU to pin the loop to (best isolated with `isolcpus`/`nohz_full`). Default none.
    pub cpu: Option<usize>,
    /// Lock all memory (no page faults in the loop). Default true.
    pub lock_memory: bool,
    /// The longest single sleep of the wait between ticks, µs; 0 (the default) sleeps each
    /// wait whole. Under a hypervisor that hands an idle CPU to other work after a polling
    /// window (KVM: 200 µs), 150 keeps the CPU the loop's and its tick at its pace
    /// ([`crate::rt::sleep_until_bounded_ns`]), on a quiet VM only: the CPU then never halts,
    /// and a host that limits the VM's CPU time may stall it for tens of ms once its other CPUs
    /// are busy too. 0, or 50 ..= `period_us`.
    pub max_sleep_us: u64,
}

impl Default for RtConfig {
    fn default() -> Self {
        RtConfig {
            period_us: 1250,
            priority: 80,
            cpu: None,
            lock_memory: true,
            max_sleep_us: 0,
        }
    }
}

/// `[safety]`: what the firmware does when the planner goes quiet.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisionConfig {
    /// A plan whose state is older than this (s, against the current sample) is stale: safe
    /// stand. Default 0.05 (ten 200 Hz plan periods). Smaller reacts sooner to a dead planner
    /// and trips on a planner stall.
    pub max_plan_age_s: f64,
    /// How long the safe stand lasts before damping, s. Default 2.0.
    pub stand_s: f64,
    /// Damping gain of every motor, N·m·s/rad. Default 2.0.
    pub damping_kd: f32,
    /// How long the firmware waits for a first plan before damping, s. Default 30.
    pub first_plan_timeout_s: f64,
    /// The safety layer's watchdog: the longest gap between two HAL samples before it latches
    /// damping, s, and as many loop periods of consecutive ticks without a sample. Default: the
    /// robot's safety limits' own (0.01 s, 8 periods). Raise it only for a host that stalls
    /// whole processes (a loaded VM), never on a robot.
    pub watchdog_gap_s: Option<f64>,
}

impl Default for SupervisionConfig {
    fn default() -> Self {
        SupervisionConfig {
            max_plan_age_s: 0.05,
            stand_s: 2.0,
            damping_kd: 2.0,
            first_plan_timeout_s: 30.0,
            watchdog_gap_s: None,
        }
    }
}

/// `[gait]`: the contact schedule the estimator trusts the feet by (the planner's).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitConfig {
    /// Gait period, s. Default 0.5.
    pub period_s: f64,
    /// Duty factor (stance fraction). Default 0.6 (trot). 1.0 stands.
    pub duty: f64,
}

impl Default for GaitConfig {
    fn default() -> Self {
        GaitConfig {
            period_s: 0.5,
            duty: 0.6,
        }
    }
}

impl GaitConfig {
    /// The gait: a stand for duty 1, else a trot.
    pub fn params(&self) -> GaitParams {
        if self.duty >= 1.0 {
            GaitParams::stand(self.period_s)
        } else {
            GaitParams::trot(self.period_s, self.duty)
        }
    }
}

/// `[gains]`: overrides of the WBC's defaults (each documented on [`WbcSettings`]).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GainsConfig {
    /// Task-space position gains K_P (18).
    pub k_p: Option<Vec<f64>>,
    /// Task-space velocity gains K_D (18).
    pub k_d: Option<Vec<f64>>,
    /// Swing-foot position gain, 1/s².
    pub foot_kp: Option<f64>,
    /// Swing-foot velocity gain, 1/s.
    pub foot_kd: Option<f64>,
    /// Payload adaptation on (default) or off.
    pub adaptation: Option<bool>,
}

/// Everything the firmware binary is run with.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FirmwareConfig {
    /// Robot model.
    pub robot: RobotKind,
    /// Index of the robot in its team (service names), default 0.
    #[serde(default)]
    pub robot_index: u32,
    /// HAL.
    #[serde(default)]
    pub hal: HalConfig,
    /// Real-time settings.
    #[serde(default)]
    pub rt: RtConfig,
    /// Supervision of the plan link.
    #[serde(default)]
    pub safety: SupervisionConfig,
    /// Gait.
    #[serde(default)]
    pub gait: GaitConfig,
    /// WBC gains.
    #[serde(default)]
    pub gains: GainsConfig,
    /// Stop after this long, s (tests, profiling); default: run until killed.
    #[serde(default)]
    pub duration_s: Option<f64>,
}

/// A configuration refused.
#[derive(Debug)]
pub enum ConfigError {
    /// The file could not be read.
    Read(String, std::io::Error),
    /// The file is not valid TOML or has unknown keys or wrong types.
    Parse(toml::de::Error),
    /// A flag or value is out of range.
    Invalid(String),
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::Read(path, e) => write!(f, "cannot read {path}: {e}"),
            ConfigError::Parse(e) => write!(f, "config: {e}"),
            ConfigError::Invalid(s) => write!(f, "config: {s}"),
        }
    }
}

impl std::error::Error for ConfigError {}

/// Usage of the firmware binary.
pub const USAGE: &str = "usage: firmware [--config FILE] [--robot go1|a1|aliengo] \
[--robot-index N] [--hal unitree-udp|socketcan|sim] [--robot-addr IP:PORT] [--local-addr IP:PORT] \
[--priority 0..99] [--cpu N] [--max-sleep-us U] [--no-mlock] [--duration-s S] [--max-plan-age-s S] \
[--stand-s S]";

fn value(args: &[String], k: usize) -> Result<&str, ConfigError> {
    args.get(k + 1)
        .map(String::as_str)
        .ok_or_else(|| ConfigError::Invalid(format!("{}: missing value", args[k])))
}

fn number<T: std::str::FromStr>(flag: &str, s: &str) -> Result<T, ConfigError> {
    s.parse()
        .map_err(|_| ConfigError::Invalid(format!("{flag} {s}: not a valid number")))
}

fn address(flag: &str, s: &str) -> Result<SocketAddr, ConfigError> {
    s.parse()
        .map_err(|_| ConfigError::Invalid(format!("{flag} {s}: expected IP:PORT")))
}

impl FirmwareConfig {
    /// Parses a TOML document.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(ConfigError::Parse)
    }

    /// The configuration of the command line `args` (after the program name): `--config FILE`
    /// first if given (else a Go1 with every default), then each flag over it; validated.
    pub fn from_args(args: &[String]) -> Result<Self, ConfigError> {
        let mut config = match args.iter().position(|a| a == "--config") {
            Some(k) => {
                let path = value(args, k)?;
                Self::from_file(Path::new(path))?
            }
            None => Self::from_toml("robot = \"go1\"")?,
        };
        let mut k = 0;
        while k < args.len() {
            let flag = args[k].as_str();
            if flag == "--no-mlock" {
                config.rt.lock_memory = false;
                k += 1;
                continue;
            }
            let v = value(args, k)?;
            match flag {
                "--config" => {}
                "--robot" => config.robot = parse_robot(v)?,
                "--robot-index" => config.robot_index = number(flag, v)?,
                "--hal" => config.hal.backend = HalBackend::parse(v)?,
                "--robot-addr" => config.hal.robot_addr = Some(address(flag, v)?),
                "--local-addr" => config.hal.local_addr = Some(address(flag, v)?),
                "--priority" => config.rt.priority = number(flag, v)?,
                "--cpu" => config.rt.cpu = Some(number(flag, v)?),
                "--max-sleep-us" => config.rt.max_sleep_us = number(flag, v)?,
                "--duration-s" => config.duration_s = Some(number(flag, v)?),
                "--max-plan-age-s" => config.safety.max_plan_age_s = number(flag, v)?,
                "--stand-s" => config.safety.stand_s = number(flag, v)?,
                _ => return Err(ConfigError::Invalid(format!("unknown flag {flag}"))),
            }
            k += 2;
        }
        config.validate()?;
        Ok(config)
    }

    /// Reads and parses `path` (not yet validated: flags may follow).
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Read(path.display().to_string(), e))?;
        Self::from_toml(&text)
    }

    /// Checks every value's range, the WBC settings built from the gains and the gait.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |s: String| Err(ConfigError::Invalid(s));
        if !crate::rt::PERIOD_US.contains(&self.rt.period_us) {
            return bad(format!(
                "rt.period_us {}: expected {:?}",
                self.rt.period_us,
                crate::rt::PERIOD_US
            ));
        }
        let max_sleep_us = self.rt.max_sleep_us;
        if !crate::rt::max_sleep_us_is_valid(max_sleep_us, self.rt.period_us) {
            return bad(format!(
                "rt.max_sleep_us {max_sleep_us}: expected 0 or 50..={} (rt.period_us)",
                self.rt.period_us
            ));
        }
        if self.rt.priority > 99 {
            return bad(format!("rt.priority {}: expected 0..=99", self.rt.priority));
        }
        if let Some(cpu) = self.rt.cpu {
            let n = std::thread::available_parallelism().map_or(1, |n| n.get());
            if cpu >= n {
                return bad(format!("rt.cpu {cpu}: this machine has CPUs 0..{n}"));
            }
        }
        let s = &self.safety;
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(s.max_plan_age_s) || !positive(s.stand_s) || !positive(s.first_plan_timeout_s)
        {
            return bad(
                "safety: max_plan_age_s, stand_s and first_plan_timeout_s must be > 0".into(),
            );
        }
        if !(s.damping_kd.is_finite() && s.damping_kd >= 0.0 && s.damping_kd <= 20.0) {
            return bad(format!(
                "safety.damping_kd {}: expected 0..=20",
                s.damping_kd
            ));
        }
        if let Some(g) = s.watchdog_gap_s
            && !(g.is_finite() && (0.002..=0.2).contains(&g))
        {
            return bad(format!("safety.watchdog_gap_s {g}: expected 0.002..=0.2"));
        }
        if let Some(d) = self.duration_s
            && !positive(d)
        {
            return bad(format!("duration_s {d}: must be > 0"));
        }
        if self.hal.backend == HalBackend::Socketcan && self.hal.can_interfaces.len() != 4 {
            return bad(format!(
                "hal.can_interfaces: one per leg (4), got {}",
                self.hal.can_interfaces.len()
            ));
        }
        if self.hal.backend != HalBackend::Socketcan && self.robot == RobotKind::Aliengo {
            return bad("robot aliengo: the Unitree UDP wire format is for go1 and a1".into());
        }
        terrain::GaitSchedule::new(0.0, self.gait.params())
            .map_err(|e| ConfigError::Invalid(format!("gait: {e}")))?;
        mra_wbc::MraWbc::new(&self.robot.model(), self.wbc_settings()?)
            .map_err(|e| ConfigError::Invalid(format!("gains: {e}")))?;
        self.safety_config()
            .validate()
            .map_err(|e| ConfigError::Invalid(format!("safety limits: {e}")))?;
        Ok(())
    }

    /// The safety layer's configuration: the robot's limits with the `[safety]` watchdog.
    pub fn safety_config(&self) -> SafetyConfig {
        let mut c = safety_config(self.robot);
        if let Some(g) = self.safety.watchdog_gap_s {
            c.max_sample_gap_ns = (g * 1e9) as u64;
            let periods = (g * 1e6 / self.rt.period_us as f64).ceil() as u32;
            c.max_missed_reads = c.max_missed_reads.max(periods);
        }
        c
    }

    /// The WBC settings: the defaults with the `[gains]` overrides.
    pub fn wbc_settings(&self) -> Result<WbcSettings, ConfigError> {
        let mut w = WbcSettings::default();
        let g = &self.gains;
        let array = |name: &str, v: &Vec<f64>| -> Result<[f64; NV], ConfigError> {
            <[f64; NV]>::try_from(v.as_slice()).map_err(|_| {
                ConfigError::Invalid(format!("gains.{name}: {NV} values, got {}", v.len()))
            })
        };
        if let Some(v) = &g.k_p {
            w.k_p = array("k_p", v)?;
        }
        if let Some(v) = &g.k_d {
            w.k_d = array("k_d", v)?;
        }
        if let Some(x) = g.foot_kp {
            w.foot_kp = x;
        }
        if let Some(x) = g.foot_kd {
            w.foot_kd = x;
        }
        if let Some(x) = g.adaptation {
            w.adaptation = x;
        }
        Ok(w)
    }

    /// The robot's address for the UDP backends.
    pub fn robot_addr(&self) -> SocketAddr {
        self.hal
            .robot_addr
            .unwrap_or_else(|| match self.hal.backend {
                HalBackend::Sim => SocketAddr::from(([127, 0, 0, 1], 8007)),
                _ => SocketAddr::from(([192, 168, 123, 10], 8007)),
            })
    }

    /// The local address for the UDP backends.
    pub fn local_addr(&self) -> SocketAddr {
        self.hal
            .local_addr
            .unwrap_or_else(|| match self.hal.backend {
                HalBackend::Sim => SocketAddr::from(([127, 0, 0, 1], 0)),
                _ => SocketAddr::from(([0, 0, 0, 0], 8090)),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn firmware_config_file_and_flags_parse_and_bad_values_are_errors() {
        let c = FirmwareConfig::from_toml(
            "robot = \"a1\"\n[hal]\nbackend = \"sim\"\n[rt]\npriority = 70\ncpu = 0\n",
        )
        .unwrap();
        assert_eq!(c.robot, RobotKind::A1);
        assert_eq!(c.hal.backend, HalBackend::Sim);
        assert_eq!(c.rt.priority, 70);
        assert_eq!(c.robot_addr(), SocketAddr::from(([127, 0, 0, 1], 8007)));
        c.validate().unwrap();
        // Unknown keys, wrong enum values and wrong types are parse errors.
        assert!(FirmwareConfig::from_toml("robot = \"go1\"\nspeed = 3\n").is_err());
        assert!(FirmwareConfig::from_toml("robot = \"go2\"\n").is_err());
        assert!(FirmwareConfig::from_toml("robot = \"go1\"\n[rt]\npriority = \"high\"\n").is_err());
        // Flags over the defaults, validated.
        let c = FirmwareConfig::from_args(&args("--hal sim --priority 0 --duration-s 3")).unwrap();
        assert_eq!(c.rt.priority, 0);
        assert_eq!(c.duration_s, Some(3.0));
        for bad in [
            "--priority 120",
            "--robot spot",
            "--hal can",
            "--duration-s -1",
            "--cpu 4096",
            "--max-plan-age-s 0",
            "--config /dev/null --robot go1",
            "--robot aliengo",
            "--frobnicate 1",
            "--robot",
        ] {
            let e = FirmwareConfig::from_args(&args(bad));
            assert!(e.is_err(), "{bad} accepted");
        }
        // The bound on one sleep: 0 (none) or 50 µs up to the period.
        let c = FirmwareConfig::from_toml("robot = \"go1\"\n[rt]\nmax_sleep_us = 150\n").unwrap();
        assert_eq!(c.rt.max_sleep_us, 150);
        c.validate().unwrap();
        for bad in [
            "--max-sleep-us 20",
            "--max-sleep-us 2000",
            "--max-sleep-us -1",
        ] {
            let e = FirmwareConfig::from_args(&args(bad)).and_then(|c| c.validate());
            assert!(e.is_err(), "{bad} accepted");
        }
        let e = FirmwareConfig::from_toml("robot = \"go1\"\n[safety]\nwatchdog_gap_s = 5.0\n")
            .unwrap()
            .validate();
        assert!(e.is_err());
        let e = FirmwareConfig::from_toml("robot = \"go1\"\n[gains]\nk_p = [1.0, 2.0]\n")
            .unwrap()
            .validate();
        assert!(e.is_err());
        assert!(FirmwareConfig::from_args(&args("--config /nonexistent/firmware.toml")).is_err());
    }

    #[test]
    fn firmware_shipped_configs_parse_and_validate() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("config");
        for name in ["go1-sim.toml", "go1-team-sim.toml", "go1.toml"] {
            let mut c = FirmwareConfig::from_file(&dir.join(name)).unwrap();
            // The robot's file pins CPU 3 of its four; this machine may have fewer.
            c.rt.cpu = None;
            c.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}
