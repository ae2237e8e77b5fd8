//! The firmware binary: one robot's 800 Hz loop on absolute-time sleeps, SCHED_FIFO, memory
//! locked, plans from iceoryx2, state and diagnostics back (see the crate README).
//!
//! `firmware [--config FILE] [flags]` (`firmware --help` lists them). A bad configuration is an
//! error (exit 2) before the HAL is opened.
//!
//! A robot of a team takes three more flags ([`MEMBER_USAGE`]): where it starts in the team's
//! map (`--start-xy X,Y`: the estimator's x and y are unobservable, so two robots that both
//! started at the origin would put the rod between them at zero length), and the share of the
//! rod and payload its model carries (`--carried-kg KG` at `--carried-z-m Z` above the base,
//! on the base's z axis: where the rod is mounted). They live here, not in the configuration
//! file, until `FirmwareConfig` grows a `[team]` table. Ends on SIGINT/SIGTERM or after `--duration-s`,
//! with a few damping ticks, and prints one JSON line of what the run counted.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crossbeam::queue::ArrayQueue;
use firmware::config::{FirmwareConfig, HalBackend, RobotKind, USAGE};
use firmware::node::FirmwareNode;
use firmware::rt::{self, RtReport};
use firmware::run::{self, OUTGOING_CAPACITY, Outgoing};
use firmware::{EstimatedState, RobotController};
use hal::Hal;
use nalgebra::Vector3;
use robot_messages::link;
use robot_messages::link::FIRMWARE_NODE_PREFIX;

/// The team member's flags (module docs).
const MEMBER_USAGE: &str = "team member: [--start-xy X,Y] [--carried-kg KG] [--carried-z-m Z]";

/// A team member's start and carried share (module docs); the defaults are a robot alone.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Member {
    /// Start position in the map, x and y, m (default the origin).
    start_xy_m: [f64; 2],
    /// Mass the model carries on the base's z axis, kg (default 0: none).
    carried_kg: f64,
    /// Height of that mass above the base origin, m (default 0).
    carried_z_m: f64,
}

impl Member {
    /// Takes the member's flags out of `args`, leaving the configuration's.
    fn take(args: &mut Vec<String>) -> Result<Self, String> {
        let mut m = Member {
            start_xy_m: [0.0; 2],
            carried_kg: 0.0,
            carried_z_m: 0.0,
        };
        let mut k = 0;
        while k < args.len() {
            let flag = args[k].clone();
            if !matches!(
                flag.as_str(),
                "--start-xy" | "--carried-kg" | "--carried-z-m"
            ) {
                k += 1;
                continue;
            }
            let v = args
                .get(k + 1)
                .cloned()
                .ok_or_else(|| format!("{flag}: missing value"))?;
            args.drain(k..k + 2);
            let num = |s: &str| {
                s.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("{flag} {v}: expected a number"))
            };
            match flag.as_str() {
                "--start-xy" => {
                    let xy: Vec<&str> = v.split(',').collect();
                    if xy.len() != 2 {
                        return Err(format!("{flag} {v}: expected X,Y"));
                    }
                    m.start_xy_m = [num(xy[0])?, num(xy[1])?];
                }
                "--carried-kg" => {
                    m.carried_kg = num(&v)?;
                    if m.carried_kg < 0.0 {
                        return Err(format!("{flag} {v}: expected a mass >= 0"));
                    }
                }
                _ => m.carried_z_m = num(&v)?,
            }
        }
        Ok(m)
    }
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}\n{MEMBER_USAGE}");
        return;
    }
    let member = match Member::take(&mut args) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("firmware: {e}\n{MEMBER_USAGE}");
            std::process::exit(2);
        }
    };
    let config = match FirmwareConfig::from_args(&args) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("firmware: {e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    let result = match config.hal.backend {
        HalBackend::UnitreeUdp | HalBackend::Sim => {
            let wire = match config.robot {
                RobotKind::Go1 => hal_unitree::Robot::Go1,
                // `validate` refuses the Aliengo on this backend.
                _ => hal_unitree::Robot::A1,
            };
            let udp = hal_unitree::udp::UdpConfig::new(wire)
                .with_robot_addr(config.robot_addr())
                .with_local_addr(config.local_addr());
            match hal_unitree::udp::UnitreeUdp::open(udp) {
                Ok(h) => run_with(&config, &member, h),
                Err(e) => Err(format!("unitree udp: {e}")),
            }
        }
        HalBackend::Socketcan => {
            let names: [&str; 4] = core::array::from_fn(|i| config.hal.can_interfaces[i].as_str());
            let can = hal_can::CanConfig::one_bus_per_leg(hal_can::MotorRanges::AK80_9);
            match hal_can::socket::open_socketcan(names, can) {
                Ok(mut h) => match h.enter_motor_mode() {
                    Ok(()) => run_with(&config, &member, h),
                    Err(e) => Err(format!("socketcan: enter motor mode: {e:?}")),
                },
                Err(e) => Err(format!("socketcan: {e:?}")),
            }
        }
    };
    if let Err(e) = result {
        eprintln!("firmware: {e}");
        std::process::exit(1);
    }
}

fn run_with<H: Hal>(config: &FirmwareConfig, member: &Member, hal: H) -> Result<(), String> {
    let mut model = config.robot.model();
    if member.carried_kg > 0.0 {
        model
            .try_add_base_point_mass(
                member.carried_kg,
                Vector3::new(0.0, 0.0, member.carried_z_m),
            )
            .map_err(|e| format!("carried mass: {e}"))?;
    }
    let [x0, y0] = member.start_xy_m;
    let dt_s = config.rt.period_us as f64 * 1e-6;
    let gait = terrain::GaitSchedule::new(0.0, config.gait.params()).map_err(|e| e.to_string())?;
    let estimator = EstimatedState::new(
        &model,
        state_estimator::EstimatorSettings::default(),
        gait,
        0.0,
        Vector3::new(x0, y0, 0.0),
    )
    .map_err(|e| format!("estimator: {e}"))?;
    let wbc = config.wbc_settings().map_err(|e| e.to_string())?;
    let controller =
        RobotController::new(&model, wbc, hal, config.safety_config(), estimator, dt_s)
            .map_err(|e| e.to_string())?;
    let robot = config.robot_index;
    let planner_dead = Arc::new(AtomicBool::new(false));
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone()).map_err(|e| format!("signal: {e}"))?;
    }
    let mut node = FirmwareNode::new(
        controller,
        robot,
        config.safety.clone(),
        planner_dead.clone(),
    );
    let ipc = link::node(&format!("{FIRMWARE_NODE_PREFIX}_{robot}")).map_err(|e| e.to_string())?;
    let plans = link::subscriber(&link::plan_port(&ipc, robot).map_err(|e| e.to_string())?)
        .map_err(|e| e.to_string())?;
    let out = Arc::new(ArrayQueue::<Outgoing>::new(OUTGOING_CAPACITY));
    let publisher = {
        let (out, dead, stop) = (out.clone(), planner_dead.clone(), stop.clone());
        std::thread::Builder::new()
            .name("firmware-link".into())
            .spawn(move || run::publisher_thread(robot, out, dead, stop))
            .map_err(|e| e.to_string())?
    };
    // After the link thread exists, so that it stays SCHED_OTHER; mlockall covers the process.
    let report: RtReport =
        rt::setup_current_thread(config.rt.lock_memory, config.rt.priority, config.rt.cpu);
    for w in report.warnings() {
        eprintln!("firmware: {w}");
    }
    let _wakeup_latency = rt::hold_zero_wakeup_latency()
        .inspect_err(|w| eprintln!("firmware: {w}"))
        .ok();
    let (policy, priority) = rt::current_policy();
    eprintln!(
        "firmware: robot {robot} ({:?}), {} µs period, {policy} priority {priority}, cpu {:?}",
        config.robot, config.rt.period_us, report.cpu
    );
    let period_ns = config.rt.period_us * 1000;
    let max_ticks = config
        .duration_s
        .map(|d| (d * 1e9 / period_ns as f64).round() as u64);
    let periodic = rt::Periodic::new(period_ns).with_max_sleep_ns(config.rt.max_sleep_us * 1000);
    let periodic = run::run_loop(
        &mut node,
        &plans,
        &out,
        periodic,
        &stop,
        max_ticks,
        |_, _| {},
    );
    // Stopping: damping for a few ticks, so the motors are not left holding the last command.
    stop.store(true, Ordering::Relaxed);
    let mut timing = run::TickTiming::default();
    let mut damp = rt::Periodic::new(period_ns);
    node.damp(config.safety.damping_kd);
    for k in 0..8 {
        damp.wait();
        run::iterate(&mut node, &plans, &out, k, &mut timing);
    }
    let link_result = publisher.join();
    let d = *node.diagnostics();
    let c = *node.controller().counters();
    println!(
        "{}",
        serde_json::json!({
            "bench": "firmware",
            "robot": robot,
            "ticks": d.ticks,
            "overruns": periodic.overruns,
            "skipped_deadlines": periodic.skipped,
            "wakeup_late_max_us": d.wakeup_late_max_ns as f64 * 1e-3,
            "tick_max_us": d.tick_max_ns as f64 * 1e-3,
            "plans_accepted": d.plans_accepted,
            "plans_rejected": d.plans_rejected,
            "controller_rejected_plans": c.rejected_plans,
            "safe_stand_entries": d.safe_stand_entries,
            "damping_ticks": c.damping_ticks,
            "missed_samples": d.missed_samples,
            "degraded_wbc_ticks": d.degraded_wbc_ticks,
            "safety_faults": d.safety_faults,
            "final_mode": format!("{:?}", node.mode()),
            "sched_policy": policy,
            "sched_priority": priority,
            "memory_locked": report.memory_locked.is_ok(),
        })
    );
    match link_result {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(format!("link thread: {e}")),
        Err(_) => Err("link thread panicked".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn a_team_members_flags_are_taken_out_and_the_rest_left_to_the_config() {
        let mut a =
            args("--robot-index 3 --start-xy 0,-0.5 --carried-kg 3 --carried-z-m 0.057 --hal sim");
        let m = Member::take(&mut a).unwrap();
        assert_eq!(m.start_xy_m, [0.0, -0.5]);
        assert_eq!((m.carried_kg, m.carried_z_m), (3.0, 0.057));
        assert_eq!(a, args("--robot-index 3 --hal sim"));
        // Alone: the origin, nothing carried.
        let mut alone = args("--hal sim");
        assert_eq!(Member::take(&mut alone).unwrap().carried_kg, 0.0);
        for bad in [
            "--start-xy 1",
            "--start-xy 1,2,3",
            "--start-xy x,0",
            "--carried-kg -1",
            "--carried-kg nan",
            "--carried-z-m",
        ] {
            assert!(Member::take(&mut args(bad)).is_err(), "{bad}");
        }
    }
}
