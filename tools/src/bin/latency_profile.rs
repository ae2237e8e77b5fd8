//! Latency profile of the firmware loop with real timing: the `firmware` crate's loop (the
//! binary's own code: absolute-time sleeps, SCHED_FIFO, mlockall, iceoryx2 plans, the 800 Hz
//! tick, the link thread) against the standing mock HAL or the simulator served over Unitree UDP,
//! with a planner thread publishing a standing plan at 200 Hz from the firmware's state messages.
//!
//! `cargo run --release -p tools --bin latency_profile -- [--hal mock|sim] [--robot-addr ADDR]
//! [--duration-s S] [--priority P] [--cpu N] [--period-us U] [--max-sleep-us M] [--vs-cyclictest]
//! [--idle-penalty] [--plot FILE]`
//!
//! Reports, as HdrHistogram percentiles (µs): wake-up lateness, each stage of the tick (HAL read,
//! plan sample, estimation, the MRA-WBC's command, HAL write, then the MRA-WBC's reference model
//! and adaptation laws; the MRA-WBC's stages — model, reference model, QP build, QP solve,
//! adaptation, command), `sense_to_command` (start of the read to end of the write), the whole
//! tick, the plans' receipt, the whole iteration, and planner → firmware latency: the plan's
//! publication stamp to its receipt by the loop (`plan_latency`, which includes waiting up to a
//! period for the next tick) and by a busy-polling subscriber (`plan_transport`, the link alone:
//! a SCHED_FIFO subscriber busy-polling on the loop's CPU, measured before the loop), `CLOCK_MONOTONIC` both. `--vs-cyclictest` first runs
//! cyclictest (Debian's rt-tests) for the same duration at the same period, priority and CPU,
//! then the loop, and prints the loop's lateness percentiles over cyclictest's. `--plot` writes
//! the wake-up lateness histograms as an SVG. The last line is JSON (keys such as
//! `wakeup_late_p999_us`). A run in which some recorded tick read a sample and did not run the
//! MRA-WBC (the loop fell to damping or lost its estimate) exits 1 after its report: its figures
//! are not the controller's. Ticks without a new sample (a simulator behind) are counted.

use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crossbeam::queue::ArrayQueue;
use firmware::config::SupervisionConfig;
use firmware::node::FirmwareNode;
use firmware::rt;
use firmware::run::{self, OUTGOING_CAPACITY, Outgoing};
use firmware::standing::{StandingHal, standing_plan};
use firmware::{EstimatedState, RobotController};
use hal::Hal;
use hdrhistogram::Histogram;
use mra_wbc::WbcStageNs;
use robot_messages::link;
use robot_messages::{Header, RobotPlanMsg, monotonic_ns};

const USAGE: &str = "usage: latency_profile [--hal mock|sim] [--robot-addr IP:PORT] \
[--duration-s S] [--priority 0..99] [--cpu N] [--period-us U] [--max-sleep-us M] [--vs-cyclictest] \
[--idle-penalty] [--plot FILE]";

#[derive(Clone, Debug)]
struct Args {
    sim: bool,
    robot_addr: std::net::SocketAddr,
    duration_s: f64,
    priority: u8,
    cpu: Option<usize>,
    period_us: u64,
    max_sleep_us: u64,
    vs_cyclictest: bool,
    idle_penalty: bool,
    plot: Option<String>,
}

fn parse(args: &[String]) -> Result<Args, String> {
    let mut a = Args {
        sim: false,
        robot_addr: "127.0.0.1:8007".parse().expect("a valid literal"),
        duration_s: 10.0,
        priority: 80,
        cpu: None,
        period_us: 1250,
        max_sleep_us: 0,
        vs_cyclictest: false,
        idle_penalty: false,
        plot: None,
    };
    let mut k = 0;
    while k < args.len() {
        let flag = args[k].as_str();
        let switch = match flag {
            "--vs-cyclictest" => Some(&mut a.vs_cyclictest),
            "--idle-penalty" => Some(&mut a.idle_penalty),
            _ => None,
        };
        if let Some(on) = switch {
            *on = true;
            k += 1;
            continue;
        }
        // The flag's value, asked for only by the flags that take one (so an unknown flag given
        // last is named as such, not as a missing value).
        let value = || {
            args.get(k + 1)
                .map(String::as_str)
                .ok_or_else(|| format!("{flag}: missing value"))
        };
        let bad = |v: &str| format!("{flag} {v}: invalid value");
        match flag {
            "--hal" => {
                a.sim = match value()? {
                    "mock" => false,
                    "sim" => true,
                    v => return Err(format!("--hal {v}: expected mock or sim")),
                }
            }
            "--robot-addr" => {
                let v = value()?;
                a.robot_addr = v.parse().map_err(|_| bad(v))?
            }
            "--duration-s" => {
                let v = value()?;
                a.duration_s = v
                    .parse()
                    .ok()
                    .filter(|d: &f64| d.is_finite() && *d > 0.0 && *d <= 3600.0)
                    .ok_or_else(|| bad(v))?
            }
            "--priority" => {
                let v = value()?;
                a.priority = v.parse().ok().filter(|p| *p <= 99).ok_or_else(|| bad(v))?
            }
            "--cpu" => {
                let v = value()?;
                a.cpu = Some(v.parse().map_err(|_| bad(v))?)
            }
            "--period-us" => {
                let v = value()?;
                a.period_us = v
                    .parse()
                    .ok()
                    .filter(|p| rt::PERIOD_US.contains(p))
                    .ok_or_else(|| bad(v))?
            }
            "--max-sleep-us" => {
                let v = value()?;
                a.max_sleep_us = v
                    .parse()
                    .ok()
                    .filter(|m| rt::max_sleep_us_is_valid(*m, a.period_us))
                    .ok_or_else(|| bad(v))?
            }
            "--plot" => a.plot = Some(value()?.to_string()),
            _ => return Err(format!("unknown flag {flag}")),
        }
        k += 2;
    }
    Ok(a)
}

/// A histogram of nanoseconds from 1 ns to 10 s, 3 significant digits (preallocated: recording
/// allocates nothing).
fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("valid bounds")
}

/// The histograms of one run.
struct Profile {
    late: Histogram<u64>,
    plans: Histogram<u64>,
    read: Histogram<u64>,
    reference: Histogram<u64>,
    estimate: Histogram<u64>,
    wbc: Histogram<u64>,
    /// The WBC's stages, in the order of `mra_wbc::WbcStageNs::NAMES`.
    wbc_stages: [Histogram<u64>; WbcStageNs::NAMES.len()],
    write: Histogram<u64>,
    /// The reference model and adaptation laws, after the write.
    adaptation: Histogram<u64>,
    /// Start of the read to end of the write.
    sense_to_command: Histogram<u64>,
    tick: Histogram<u64>,
    iteration: Histogram<u64>,
    plan_latency: Histogram<u64>,
    /// Recorded ticks without a new HAL sample (the last command resent, no WBC: a simulator
    /// served over UDP falls behind now and then).
    ticks_without_sample: u64,
    /// Recorded ticks that had a sample and did not run the MRA-WBC (damping, no estimate).
    ticks_without_wbc: u64,
    /// The safety layer's latched faults at the end of the run.
    safety_faults: hal::safety::Faults,
}

impl Profile {
    fn new() -> Self {
        Profile {
            late: histogram(),
            plans: histogram(),
            read: histogram(),
            reference: histogram(),
            estimate: histogram(),
            wbc: histogram(),
            wbc_stages: core::array::from_fn(|_| histogram()),
            write: histogram(),
            adaptation: histogram(),
            sense_to_command: histogram(),
            tick: histogram(),
            iteration: histogram(),
            plan_latency: histogram(),
            ticks_without_sample: 0,
            ticks_without_wbc: 0,
            safety_faults: hal::safety::Faults::default(),
        }
    }
}

const QUANTILES: [(&str, f64); 5] = [
    ("p50", 0.5),
    ("p99", 0.99),
    ("p999", 0.999),
    ("p9999", 0.9999),
    ("max", 1.0),
];

fn us(h: &Histogram<u64>, q: f64) -> f64 {
    if h.is_empty() {
        return 0.0;
    }
    let ns = if q >= 1.0 {
        h.max()
    } else {
        h.value_at_quantile(q)
    };
    ns as f64 * 1e-3
}

/// Prints one table row, `label`, the sample count and each of [`QUANTILES`] of `h` in µs, and
/// puts the same figures in `json` as `{key}_{quantile}_us` (0.1 µs).
fn percentile_row(json: &mut serde_json::Value, label: &str, key: &str, h: &Histogram<u64>) {
    print!("{label:<16} {:>9}", h.len());
    for (quantile, q) in QUANTILES {
        let v = us(h, q);
        print!(" {v:>9.1}");
        json[format!("{key}_{quantile}_us")] = serde_json::json!((v * 10.0).round() / 10.0);
    }
    println!();
}

/// Prints one table row, `label`, with the ratio of `num` to `den` at each of [`QUANTILES`],
/// and puts it in `json` as `{key}_{quantile}` (0.01).
fn ratio_row(
    json: &mut serde_json::Value,
    label: &str,
    key: &str,
    num: &Histogram<u64>,
    den: &Histogram<u64>,
) {
    print!("{label:<16} {:>9}", "");
    for (quantile, q) in QUANTILES {
        let ratio = us(num, q) / us(den, q).max(1e-3);
        print!(" {ratio:>9.2}");
        json[format!("{key}_{quantile}")] = serde_json::json!((ratio * 100.0).round() / 100.0);
    }
    println!();
}

fn run_loop_profile(args: &Args) -> Result<(Profile, serde_json::Value), String> {
    let model = quad_model::Model::go1();
    let dt_s = args.period_us as f64 * 1e-6;
    // Robot index of this run's own (a profiler next to a running firmware must not share).
    let robot = 3000 + std::process::id() % 10_000;
    let gait = terrain::GaitSchedule::new(0.0, terrain::GaitParams::stand(0.5))
        .map_err(|e| e.to_string())?;
    let estimator = EstimatedState::new(
        &model,
        state_estimator::EstimatorSettings::default(),
        gait,
        0.0,
        nalgebra::Vector3::zeros(),
    )
    .map_err(|e| e.to_string())?;
    if args.sim {
        let udp = hal_unitree::udp::UdpConfig::new(hal_unitree::Robot::Go1)
            .with_robot_addr(args.robot_addr)
            .with_local_addr("127.0.0.1:0".parse().expect("a valid literal"));
        let hal = hal_unitree::udp::UnitreeUdp::open(udp).map_err(|e| e.to_string())?;
        profile_with(args, &model, hal, estimator, dt_s, robot)
    } else {
        let hal = StandingHal::new(&model, 0.3);
        profile_with(args, &model, hal, estimator, dt_s, robot)
    }
}

fn profile_with<H: Hal>(
    args: &Args,
    model: &quad_model::Model,
    hal: H,
    estimator: EstimatedState,
    dt_s: f64,
    robot: u32,
) -> Result<(Profile, serde_json::Value), String> {
    let wbc = mra_wbc::WbcSettings {
        adaptation: true,
        ..mra_wbc::WbcSettings::default()
    };
    let controller = RobotController::new(
        model,
        wbc,
        hal,
        hal::safety::SafetyConfig::go1(),
        estimator,
        dt_s,
    )
    .map_err(|e| e.to_string())?;
    let dead = Arc::new(AtomicBool::new(false));
    let stop = Arc::new(AtomicBool::new(false));
    let mut node = FirmwareNode::new(
        controller,
        robot,
        SupervisionConfig::default(),
        dead.clone(),
    );
    let ipc = link::node(&format!("latency_profile_{robot}")).map_err(|e| e.to_string())?;
    let plans = link::subscriber(&link::plan_port(&ipc, robot).map_err(|e| e.to_string())?)
        .map_err(|e| e.to_string())?;
    let out = Arc::new(ArrayQueue::<Outgoing>::new(OUTGOING_CAPACITY));
    let link_thread = {
        let (out, dead, stop) = (out.clone(), dead.clone(), stop.clone());
        std::thread::spawn(move || run::publisher_thread(robot, out, dead, stop))
    };
    // The planner: a standing plan at the newest state, every 5 ms, stamped at publication.
    let planner = {
        let stop = stop.clone();
        let model = model.clone();
        std::thread::spawn(move || -> Result<(), String> {
            let ipc = link::node(&format!("planner_host_{robot}")).map_err(|e| e.to_string())?;
            let states =
                link::subscriber(&link::state_port(&ipc, robot).map_err(|e| e.to_string())?)
                    .map_err(|e| e.to_string())?;
            let plans = link::publisher(&link::plan_port(&ipc, robot).map_err(|e| e.to_string())?)
                .map_err(|e| e.to_string())?;
            let mut sequence = 0;
            while !stop.load(Ordering::Relaxed) {
                let mut newest = None;
                while let Ok(Some(s)) = states.receive() {
                    newest = Some(*s);
                }
                if let Some(s) = newest {
                    sequence += 1;
                    let q = quad_model::ConfigVector::from_column_slice(&s.q);
                    let plan = standing_plan(&model, &q, s.t_s, 1.0, sequence);
                    link::send(
                        &plans,
                        RobotPlanMsg {
                            header: Header::new(robot, sequence, monotonic_ns()),
                            plan,
                        },
                    );
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            Ok(())
        })
    };
    let report = rt::setup_current_thread(true, args.priority, args.cpu);
    for w in report.warnings() {
        eprintln!("latency_profile: {w}");
    }
    let _wakeup_latency = rt::hold_zero_wakeup_latency()
        .inspect_err(|w| eprintln!("latency_profile: {w}"))
        .ok();
    let (policy, priority) = rt::current_policy();
    let period_ns = args.period_us * 1000;
    let ticks = (args.duration_s * 1e9 / period_ns as f64).round() as u64;
    let mut p = Profile::new();
    // One second of start-up (first plan, the QP's first active sets) is not recorded.
    let warm_up = 1_000_000_000 / period_ns;
    let mut k = 0u64;
    let (wall_0, cpu_0) = (monotonic_ns(), rt::thread_cpu_ns());
    let periodic = {
        let record = |t: &run::TickTiming, stages: &firmware::StageNs| {
            k += 1;
            if k <= warm_up {
                return;
            }
            let _ = p.late.record(t.late_ns.max(1));
            let _ = p.plans.record(t.plans_ns.max(1));
            let _ = p.tick.record(t.tick_ns.max(1));
            let _ = p
                .iteration
                .record((t.plans_ns + t.tick_ns + t.publish_ns).max(1));
            let _ = p.read.record(stages.read_ns.max(1));
            if stages.reference_ns > 0 {
                let _ = p.reference.record(stages.reference_ns);
            }
            // The estimate's stage runs on every tick that read a sample.
            if stages.estimate_ns == 0 {
                p.ticks_without_sample += 1;
            } else {
                let _ = p.estimate.record(stages.estimate_ns);
                if stages.wbc_ns == 0 {
                    p.ticks_without_wbc += 1;
                }
            }
            if stages.wbc_ns > 0 {
                let _ = p.wbc.record(stages.wbc_ns);
                for (h, ns) in p.wbc_stages.iter_mut().zip(stages.wbc.values()) {
                    let _ = h.record(ns.max(1));
                }
            }
            if stages.write_ns > 0 {
                let _ = p.write.record(stages.write_ns);
                let _ = p.sense_to_command.record(stages.sense_to_command_ns());
            }
            if stages.adaptation_ns > 0 {
                let _ = p.adaptation.record(stages.adaptation_ns);
            }
            if let Some(l) = t.plan_latency_ns {
                let _ = p.plan_latency.record(l.max(1));
            }
        };
        run::run_loop(
            &mut node,
            &plans,
            &out,
            rt::Periodic::new(period_ns).with_max_sleep_ns(args.max_sleep_us * 1000),
            &AtomicBool::new(false),
            Some(ticks + warm_up),
            record,
        )
    };
    let loop_cpu_fraction =
        (rt::thread_cpu_ns() - cpu_0) as f64 / (monotonic_ns() - wall_0).max(1) as f64;
    stop.store(true, Ordering::Relaxed);
    let _ = link_thread.join();
    let _ = planner.join();
    let d = *node.diagnostics();
    let c = *node.controller().counters();
    p.safety_faults = node.controller().safety().faults();
    let info = serde_json::json!({
        "hal": if args.sim { "sim" } else { "mock" },
        "period_us": args.period_us,
        "duration_s": args.duration_s,
        "sched_policy": policy,
        "sched_priority": priority,
        "cpu": args.cpu,
        "memory_locked": report.memory_locked.is_ok(),
        "ticks_without_sample": p.ticks_without_sample,
        "ticks_without_wbc": p.ticks_without_wbc,
        "max_sleep_us": args.max_sleep_us,
        "loop_cpu_fraction": (loop_cpu_fraction * 1e4).round() / 1e4,
        "overruns": periodic.overruns,
        "plans_accepted": d.plans_accepted,
        "plans_rejected": d.plans_rejected,
        "degraded_wbc_ticks": d.degraded_wbc_ticks,
        "safe_stand_entries": d.safe_stand_entries,
        "missed_samples": d.missed_samples,
        "missed_estimates": c.missed_estimates,
        "damping_ticks": c.damping_ticks,
        "safety_faults": p.safety_faults.0,
        "final_mode": format!("{:?}", node.mode()),
    });
    Ok((p, info))
}

/// The link's own latency, apart from the loop's polling: `n` plan messages, each stamped at
/// publication on one thread and taken by a subscriber busy-polling on another (SCHED_FIFO
/// `priority` on `cpu`, or the last CPU; the sender on another CPU), stamp → receipt. The
/// firmware adds up to one period to this, waiting for its next tick.
fn transport_latency(n: usize, priority: u8, cpu: Option<usize>) -> Result<Histogram<u64>, String> {
    let robot = 6000 + std::process::id() % 10_000;
    let cpus = std::thread::available_parallelism().map_or(1, |c| c.get());
    let rx_cpu = cpu.unwrap_or(cpus - 1);
    let tx_cpu = (rx_cpu + 1) % cpus;
    let e = |x: link::LinkError| x.to_string();
    let done = Arc::new(AtomicBool::new(false));
    let ready = Arc::new(AtomicBool::new(false));
    let receiver = {
        let (done, ready) = (done.clone(), ready.clone());
        std::thread::spawn(move || -> Result<Histogram<u64>, String> {
            let node = link::node(&format!("latency_probe_rx_{robot}")).map_err(e)?;
            let rx = link::subscriber(&link::plan_port(&node, robot).map_err(e)?).map_err(e)?;
            // Only when a second CPU is there for the sender: a busy-polling FIFO thread
            // would otherwise starve it.
            if cpus > 1 {
                let _ = rt::setup_current_thread(false, priority, Some(rx_cpu));
            }
            ready.store(true, Ordering::Release);
            let mut h = histogram();
            while !done.load(Ordering::Relaxed) {
                match rx.receive() {
                    Ok(Some(sample)) => {
                        let now = monotonic_ns();
                        let _ = h.record(now.saturating_sub(sample.header.stamp_ns).max(1));
                    }
                    Ok(None) => std::hint::spin_loop(),
                    Err(_) => break,
                }
            }
            Ok(h)
        })
    };
    let send_all = || -> Result<(), String> {
        if cpus > 1 {
            let _ = rt::setup_current_thread(false, 0, Some(tx_cpu));
        }
        let node = link::node(&format!("latency_probe_tx_{robot}")).map_err(e)?;
        let tx = link::publisher(&link::plan_port(&node, robot).map_err(e)?).map_err(e)?;
        while !ready.load(Ordering::Acquire) {
            std::thread::sleep(Duration::from_millis(1));
        }
        let mut msg = RobotPlanMsg::EMPTY;
        for k in 0..n as u64 {
            msg.header = Header::new(robot, k + 1, monotonic_ns());
            link::send(&tx, msg);
            std::thread::sleep(Duration::from_micros(500));
        }
        Ok(())
    };
    let sent = std::thread::scope(|scope| scope.spawn(send_all).join());
    done.store(true, Ordering::Relaxed);
    let h = receiver
        .join()
        .map_err(|_| "probe receiver panicked".to_string())??;
    sent.map_err(|_| "probe sender panicked".to_string())??;
    Ok(h)
}

/// The longest single sleep of the idle-penalty probe's short-sleep series, µs: inside a KVM
/// host's default halt-polling window (200 µs), so the virtual CPU is never given up.
const IDLE_PROBE_SHORT_SLEEP_US: u64 = 150;

/// A fixed amount of arithmetic with nothing but registers: 16 independent multiply-add chains
/// (throughput-bound, like the WBC's dense products; no loads or stores, so no cache is
/// involved), about 20 µs here, the order of the loop's tick. `x` comes through `black_box`, so
/// nothing is folded away.
#[inline(never)]
fn register_kernel(x: f64) -> f64 {
    let mut acc = [1.0f64; 16];
    for i in 0..8_000 {
        let xi = x * f64::from(i);
        for a in &mut acc {
            *a = *a * 0.999_999 + xi;
        }
    }
    acc.iter().sum()
}

/// Cache lines the memory kernel reads: 256 kB, about the loop's own working set (the firmware
/// node is 132 kB, the plan and the MRA-WBC's code add to it).
const IDLE_PROBE_LINES: usize = 4096;

/// One read of each of [`IDLE_PROBE_LINES`] cache lines of `buffer`, in an order the hardware
/// prefetchers cannot follow (line i·2654435761 mod 4096, an odd multiplier: each line once).
#[inline(never)]
fn memory_kernel(buffer: &[u64]) -> u64 {
    const WORDS_PER_LINE: usize = 8;
    let mut sum = 0u64;
    for i in 0..IDLE_PROBE_LINES {
        let line = i.wrapping_mul(2_654_435_761) % IDLE_PROBE_LINES;
        sum = sum.wrapping_add(buffer[line * WORDS_PER_LINE]);
    }
    sum
}

/// Periods per block of the idle-penalty probe: the two kinds of wait alternate in blocks of
/// half a second at 800 Hz, so a host that gets busier during the probe weighs on both alike.
const IDLE_PROBE_BLOCK: u64 = 400;

/// What a whole-period sleep costs the work after it: the two kernels' times after whole
/// sleeps (`whole`) and after sleeps of at most [`IDLE_PROBE_SHORT_SLEEP_US`] (`short`).
struct IdleProbe {
    /// [`register_kernel`], timed first after each wait: (whole, short).
    register: (Histogram<u64>, Histogram<u64>),
    /// [`memory_kernel`], right after it: (whole, short).
    memory: (Histogram<u64>, Histogram<u64>),
}

/// The idle-penalty probe at the loop's period, priority and CPU: after each wait, the
/// register-only kernel, then the memory kernel, timed; `duration_s` of whole-period sleeps (the
/// loop's default wait) and as much of sleeps of at most [`IDLE_PROBE_SHORT_SLEEP_US`], in
/// alternating blocks. On a computer whose CPU is the loop's own both pairs agree. A virtual CPU
/// that halts a whole period may come back to a core that ran other work meanwhile: a slower
/// register kernel says the core itself is slower, a slower memory kernel that the caches were
/// emptied.
fn idle_penalty(args: &Args, duration_s: f64) -> Result<IdleProbe, String> {
    let (priority, cpu, period_ns) = (args.priority, args.cpu, args.period_us * 1000);
    let n = (duration_s * 1e9 / period_ns as f64).round() as u64;
    std::thread::spawn(move || {
        let _ = rt::setup_current_thread(false, priority, cpu);
        let buffer: Vec<u64> = (0..8 * IDLE_PROBE_LINES as u64).collect();
        // (longest single sleep, ns; the register kernel's times, the memory kernel's)
        let mut series = [
            (0, histogram(), histogram()),
            (IDLE_PROBE_SHORT_SLEEP_US * 1000, histogram(), histogram()),
        ];
        for block in 0..n.div_ceil(IDLE_PROBE_BLOCK) {
            let periods = IDLE_PROBE_BLOCK.min(n - block * IDLE_PROBE_BLOCK);
            for (max_sleep_ns, register, memory) in &mut series {
                let mut periodic = rt::Periodic::new(period_ns).with_max_sleep_ns(*max_sleep_ns);
                for _ in 0..periods {
                    periodic.wait();
                    let t0 = monotonic_ns();
                    std::hint::black_box(register_kernel(std::hint::black_box(1e-9)));
                    let t1 = monotonic_ns();
                    std::hint::black_box(memory_kernel(std::hint::black_box(&buffer)));
                    let t2 = monotonic_ns();
                    let _ = register.record((t1 - t0).max(1));
                    let _ = memory.record((t2 - t1).max(1));
                }
            }
        }
        let [
            (_, register_whole, memory_whole),
            (_, register_short, memory_short),
        ] = series;
        IdleProbe {
            register: (register_whole, register_short),
            memory: (memory_whole, memory_short),
        }
    })
    .join()
    .map_err(|_| "idle-penalty probe panicked".to_string())
}

/// Runs cyclictest at the same period, priority and CPU for `duration_s`; its latency
/// histogram (1 µs buckets) as an HdrHistogram of ns.
fn cyclictest(args: &Args) -> Result<Histogram<u64>, String> {
    let mut cmd = Command::new("cyclictest");
    cmd.args(["-m", "-q", "-t", "1", "-h", "20000"])
        .arg(format!("-p{}", args.priority))
        .arg(format!("-i{}", args.period_us))
        .arg(format!("-D{}", args.duration_s.ceil() as u64));
    if let Some(cpu) = args.cpu {
        cmd.arg(format!("-a{cpu}"));
    }
    let out = cmd.output().map_err(|e| {
        format!("cyclictest: {e} (install Debian's rt-tests: apt-get install rt-tests)")
    })?;
    if !out.status.success() {
        return Err(format!(
            "cyclictest failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let mut h = histogram();
    let text = String::from_utf8_lossy(&out.stdout);
    let mut max_us = 0u64;
    for line in text.lines() {
        let mut f = line.split_whitespace();
        if let (Some(a), Some(b)) = (f.next(), f.next())
            && let (Ok(bucket), Ok(count)) = (a.parse::<u64>(), b.parse::<u64>())
            && count > 0
        {
            // Bucket b holds latencies in [b, b + 1) µs: record its middle.
            let _ = h.record_n(bucket * 1000 + 500, count);
        }
        if let Some(rest) = line.strip_prefix("# Max Latencies:") {
            max_us = rest.trim().parse().unwrap_or(0);
        }
    }
    if h.is_empty() {
        return Err("cyclictest printed no histogram".into());
    }
    // Beyond the histogram's range cyclictest only counts overflows; its max is exact.
    if max_us * 1000 > h.max() {
        let _ = h.record(max_us * 1000);
    }
    Ok(h)
}

fn svg_plot(path: &str, series: &[(&str, &Histogram<u64>, &str)]) -> std::io::Result<()> {
    // Wake-up lateness, 1 µs bins up to the largest max, log10(count + 1) bars per series.
    let (w, h) = (900.0, 420.0);
    let max_us = series
        .iter()
        .map(|(_, hist, _)| hist.max() / 1000 + 1)
        .max()
        .unwrap_or(1)
        .clamp(10, 2000);
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\">\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\
         <text x=\"10\" y=\"20\" font-family=\"sans-serif\" font-size=\"14\">Wake-up lateness \
         (µs, x) — log10(count + 1) (y)</text>"
    );
    let max_log = series
        .iter()
        .flat_map(|(_, hist, _)| {
            hist.iter_linear(1000)
                .map(|v| v.count_since_last_iteration())
        })
        .max()
        .map_or(1.0, |c| ((c + 1) as f64).log10().max(1.0));
    for (k, (name, hist, colour)) in series.iter().enumerate() {
        svg += &format!(
            "<text x=\"{}\" y=\"40\" fill=\"{colour}\" font-family=\"sans-serif\" \
             font-size=\"12\">{name}: p50 {:.0}, p99 {:.0}, p99.9 {:.0}, max {:.0} µs</text>",
            10 + k * 440,
            us(hist, 0.5),
            us(hist, 0.99),
            us(hist, 0.999),
            us(hist, 1.0)
        );
        let mut path_d = String::new();
        for v in hist.iter_linear(1000) {
            let x_us = v.value_iterated_to() as f64 / 1000.0;
            if x_us > max_us as f64 {
                break;
            }
            let c = ((v.count_since_last_iteration() + 1) as f64).log10();
            let x = 40.0 + x_us / max_us as f64 * (w - 60.0);
            let y = h - 30.0 - c / max_log * (h - 90.0);
            path_d += &format!(
                "{}{x:.1},{y:.1} ",
                if path_d.is_empty() { "M" } else { "L" }
            );
        }
        svg += &format!(
            "<path d=\"{path_d}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.5\"/>"
        );
    }
    svg += &format!(
        "<line x1=\"40\" y1=\"{0}\" x2=\"{1}\" y2=\"{0}\" stroke=\"black\"/>\
         <text x=\"40\" y=\"{2}\" font-size=\"11\">0</text>\
         <text x=\"{3}\" y=\"{2}\" font-size=\"11\">{max_us} µs</text></svg>",
        h - 30.0,
        w - 20.0,
        h - 12.0,
        w - 80.0
    );
    std::fs::write(path, svg)
}

/// The value, or the error said and exit status 1.
fn or_exit<T>(result: Result<T, String>) -> T {
    result.unwrap_or_else(|e| {
        eprintln!("latency_profile: {e}");
        std::process::exit(1)
    })
}

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    if argv.iter().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}");
        return;
    }
    let args = match parse(&argv) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("latency_profile: {e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    let reference = args.vs_cyclictest.then(|| {
        eprintln!(
            "latency_profile: cyclictest, {} s at {} µs, SCHED_FIFO {}, cpu {:?} ...",
            args.duration_s, args.period_us, args.priority, args.cpu
        );
        or_exit(cyclictest(&args))
    });
    let idle = args.idle_penalty.then(|| {
        let duration_s = args.duration_s.min(5.0);
        eprintln!(
            "latency_profile: idle penalty, {duration_s} s each of whole sleeps and of sleeps \
             of at most {IDLE_PROBE_SHORT_SLEEP_US} µs, alternating ..."
        );
        or_exit(idle_penalty(&args, duration_s))
    });
    // Before the loop: the loop's set-up makes this thread SCHED_FIFO on the pinned CPU, where
    // a busy-polling receiver would starve its own sender.
    let transport = or_exit(
        transport_latency(4000, args.priority, args.cpu)
            .map_err(|e| format!("transport probe: {e}")),
    );
    eprintln!(
        "latency_profile: firmware loop, {} s at {} µs ...",
        args.duration_s, args.period_us
    );
    let (p, info) = or_exit(run_loop_profile(&args));
    let mut json = serde_json::json!({ "bench": "latency_profile" });
    if let (serde_json::Value::Object(m), serde_json::Value::Object(i)) = (&mut json, info) {
        m.extend(i);
    }
    let mut rows: Vec<(String, &Histogram<u64>)> = [
        ("wakeup_late", &p.late),
        ("plans_receive", &p.plans),
        ("hal_read", &p.read),
        ("reference", &p.reference),
        ("estimate", &p.estimate),
        ("wbc", &p.wbc),
    ]
    .map(|(n, h)| (n.to_string(), h))
    .into();
    rows.extend(
        WbcStageNs::NAMES
            .iter()
            .zip(&p.wbc_stages)
            .map(|(n, h)| (format!("wbc_{n}"), h)),
    );
    rows.extend(
        [
            ("hal_write", &p.write),
            ("adaptation", &p.adaptation),
            ("sense_to_command", &p.sense_to_command),
            ("tick", &p.tick),
            ("iteration", &p.iteration),
            ("plan_latency", &p.plan_latency),
            ("plan_transport", &transport),
        ]
        .map(|(n, h)| (n.to_string(), h)),
    );
    println!(
        "{:<16} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}   (µs)",
        "stage", "samples", "p50", "p99", "p99.9", "p99.99", "max"
    );
    for (name, h) in rows {
        percentile_row(&mut json, &name, &name, h);
    }
    if let Some(c) = &reference {
        percentile_row(&mut json, "cyclictest", "cyclictest", c);
        ratio_row(&mut json, "ratio", "wakeup_late_vs_cyclictest", &p.late, c);
    }
    if let Some(probe) = &idle {
        for (kernel, (whole, short)) in [("register", &probe.register), ("memory", &probe.memory)] {
            for (wait, h) in [("whole", whole), ("short", short)] {
                let name = format!("{kernel}_{wait}");
                percentile_row(&mut json, &name, &format!("idle_{name}"), h);
            }
            let label = format!("{kernel} penalty");
            ratio_row(
                &mut json,
                &label,
                &format!("idle_{kernel}_penalty"),
                whole,
                short,
            );
        }
    }
    if let Some(path) = &args.plot {
        let mut series = vec![("firmware loop", &p.late, "#c03030")];
        if let Some(c) = &reference {
            series.push(("cyclictest", c, "#3050c0"));
        }
        match svg_plot(path, &series) {
            Ok(()) => eprintln!("latency_profile: histogram plot written to {path}"),
            Err(e) => eprintln!("latency_profile: plot {path}: {e}"),
        }
    }
    println!("{json}");
    // Figures of a loop that stopped running the MRA-WBC (damping, a safe stand's hold without
    // estimates) are not the controller's: said, and the run fails.
    if p.ticks_without_wbc > 0 || p.wbc.is_empty() {
        eprintln!(
            "latency_profile: FAILED: {} of {} recorded ticks had a sample and ran no MRA-WBC, \
             {} ran it (final mode {}, safety faults {}, {} safe-stand entries, {} damping \
             ticks, {} ticks without an estimate)",
            p.ticks_without_wbc,
            p.tick.len(),
            p.wbc.len(),
            json["final_mode"],
            p.safety_faults,
            json["safe_stand_entries"],
            json["damping_ticks"],
            json["missed_estimates"],
        );
        std::process::exit(1);
    }
}
