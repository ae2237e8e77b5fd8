//! End to end, three processes on this machine: `sim serve` (a simulated Go1 behind the Unitree
//! UDP protocol on loopback, standing in for the robot's MCU), the `firmware` binary (800 Hz,
//! SCHED_FIFO where permitted) and the `planner_host` binary (the local MPC at 200 Hz), linked
//! by iceoryx2 shared memory. The test watches the firmware's state messages as any other
//! subscriber would (estimated base height and attitude, the firmware's mode) and reads each
//! program's closing JSON line.
//!
//! One robot, and a team of two joined by the rod: `sim serve --team` (two Go1s, one UDP port
//! each), two `firmware` processes and one `planner_host --team` (the global MPC and both local
//! MPCs, each on a thread of its own).
//!
//! The simulator is run under SCHED_FIFO 70 when `chrt` permits (it plays the MCU, which is
//! hardware on a robot), the planner host at nice −10: the test command runs these tests beside
//! MuJoCo tests that load both cores. Not SCHED_FIFO: a debug-build planner behind its 200 Hz
//! never sleeps, and a real-time task that never sleeps spends the kernel's real-time budget
//! (95 %) until every real-time task of its CPU, the firmware too, is throttled for tens of
//! milliseconds (seen: a 33 ms stall of the firmware and its watchdog tripping).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use robot_messages::link;
use robot_messages::{
    FirmwareMode, Header, RobotPlanMsg, RobotStateMsg, TeamPlanMsg, monotonic_ns,
};

/// Where the test's binaries are: next to `planner_host`, after one `cargo build` of the other
/// two (fast when they are fresh: the workspace test command has built them already).
fn binaries() -> PathBuf {
    static BUILT: Mutex<bool> = Mutex::new(false);
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_planner_host"));
    let dir = exe
        .parent()
        .expect("a binary has a directory")
        .to_path_buf();
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if !*built {
        let target_dir = dir.parent().expect("the profile directory has a parent");
        let mut cmd = Command::new(option_env!("CARGO").unwrap_or("cargo"));
        cmd.args(["build", "--quiet", "-p", "firmware", "-p", "sim"])
            .args(["--bin", "firmware", "--bin", "serve", "--target-dir"])
            .arg(target_dir)
            .current_dir(env!("CARGO_MANIFEST_DIR"));
        if dir.ends_with("release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("cargo runs");
        assert!(status.success(), "building firmware and serve failed");
        *built = true;
    }
    dir
}

/// A port and a robot index of this test's own (tests run in parallel processes).
fn unique(offset: u32) -> (u16, u32) {
    let k = std::process::id() % 2000;
    (20_000 + (k * 8 + offset) as u16, 1000 + k * 8 + offset)
}

struct Run {
    serve: Child,
    firmware: Child,
    planner: Option<Child>,
}

/// Spawns binary `name` of `dir` under `launcher` (e.g. `chrt -f 70`, `nice -n -10`) when that
/// works here, else plainly.
fn spawn(dir: &Path, name: &str, args: &[String], launcher: &[&str]) -> Child {
    let launcher_works = !launcher.is_empty()
        && Command::new(launcher[0])
            .args(&launcher[1..])
            .arg("true")
            .status()
            .is_ok_and(|s| s.success());
    let mut cmd = if launcher_works {
        let mut c = Command::new(launcher[0]);
        c.args(&launcher[1..]).arg(dir.join(name));
        c
    } else {
        Command::new(dir.join(name))
    };
    cmd.args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn {name}: {e}"))
}

fn words(s: &str) -> Vec<String> {
    s.split_whitespace().map(String::from).collect()
}

impl Run {
    fn start(port: u16, robot: u32, firmware_s: f64, planner_s: f64, extra: &str) -> Run {
        let dir = binaries();
        let config = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../firmware/runtime/config/go1-sim.toml")
            .display()
            .to_string();
        let serve = spawn(
            &dir,
            "serve",
            &words(&format!("--port {port} --timeout-s 2")),
            &["chrt", "-f", "70"],
        );
        std::thread::sleep(Duration::from_millis(300));
        let planner = spawn(
            &dir,
            "planner_host",
            &words(&format!("--first-robot {robot} --duration-s {planner_s}")),
            &["nice", "-n", "-10"],
        );
        let firmware = spawn(
            &dir,
            "firmware",
            &words(&format!(
                "--config {config} --robot-addr 127.0.0.1:{port} --robot-index {robot} \
                 --duration-s {firmware_s} {extra}"
            )),
            &[],
        );
        Run {
            serve,
            firmware,
            planner: Some(planner),
        }
    }

    /// Waits for the firmware, then the planner host (unless a test killed it already) and the
    /// simulator, stops `watcher` through `stop`, and gathers what they reported.
    fn finish(self, stop: &AtomicBool, watcher: std::thread::JoinHandle<Vec<Seen>>) -> Finished {
        let (fw_ok, fw_out, fw_err) = finish(self.firmware, Duration::from_secs(40));
        let planner = self.planner.map(|p| finish(p, Duration::from_secs(10)));
        let (_, sv_out, sv_err) = finish(self.serve, Duration::from_secs(10));
        stop.store(true, Ordering::Relaxed);
        let seen = watcher.join().unwrap();
        let fw = last_json(&fw_out);
        let (pl_ok, pl_err, planner_line) = match planner {
            Some((ok, out, err)) => {
                let line = format!("planner: {out}{err}\n");
                (ok, err, line)
            }
            None => (true, String::new(), String::new()),
        };
        let report = format!(
            "firmware: {fw}\n{fw_err}\n{planner_line}serve: {sv_out}{sv_err}\n{}",
            summary(&seen)
        );
        println!("{report}");
        Finished {
            fw_ok,
            pl_ok,
            fw,
            fw_err,
            pl_err,
            sv_out,
            seen,
            report,
        }
    }
}

/// What a finished run reported.
struct Finished {
    /// The firmware exited successfully.
    fw_ok: bool,
    /// The planner host exited successfully (true when the test killed it).
    pl_ok: bool,
    /// The firmware's closing JSON line.
    fw: serde_json::Value,
    fw_err: String,
    pl_err: String,
    /// The simulator's standard output.
    sv_out: String,
    /// Every state message the watcher saw.
    seen: Vec<Seen>,
    /// Everything above, for assertion messages.
    report: String,
}

/// Output of a finished child: (success, stdout, stderr).
fn finish(mut child: Child, limit: Duration) -> (bool, String, String) {
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break Some(s);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut out = String::new();
    let mut err = String::new();
    if let Some(mut o) = child.stdout.take() {
        let _ = o.read_to_string(&mut out);
    }
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    (status.is_some_and(|s| s.success()), out, err)
}

fn last_json(out: &str) -> serde_json::Value {
    out.lines()
        .rev()
        .find_map(|l| serde_json::from_str(l).ok())
        .unwrap_or(serde_json::Value::Null)
}

/// One state message as the test saw it.
#[derive(Clone, Copy, Debug)]
struct Seen {
    wall_s: f64,
    t_s: f64,
    mode: Option<FirmwareMode>,
    z_m: f64,
    roll: f64,
    pitch: f64,
}

fn roll_pitch(q: &[f64]) -> (f64, f64) {
    let (x, y, z, w) = (q[3], q[4], q[5], q[6]);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}

/// Subscribes to robot `robot`'s state until `stop`; the newest state is also kept in `latest`.
fn watch(
    robot: u32,
    stop: Arc<AtomicBool>,
    latest: Arc<Mutex<Option<RobotStateMsg>>>,
) -> std::thread::JoinHandle<Vec<Seen>> {
    std::thread::spawn(move || {
        let node = link::node(&format!("e2e_watch_{robot}")).unwrap();
        let states = link::subscriber(&link::state_port(&node, robot).unwrap()).unwrap();
        let start = Instant::now();
        let mut seen = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            while let Ok(Some(s)) = states.receive() {
                let (roll, pitch) = roll_pitch(&s.q);
                seen.push(Seen {
                    wall_s: start.elapsed().as_secs_f64(),
                    t_s: s.t_s,
                    mode: FirmwareMode::from_u32(s.mode),
                    z_m: s.q[2],
                    roll,
                    pitch,
                });
                *latest.lock().unwrap() = Some(*s);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        seen
    })
}

fn summary(seen: &[Seen]) -> String {
    // One line per 0.5 s of the run.
    let mut out = String::new();
    let mut next = 0.0;
    for s in seen {
        if s.wall_s >= next {
            out += &format!(
                "  wall {:5.2} s  t {:7.3} s  {:?}  z {:.3} m  roll {:+.3}  pitch {:+.3}\n",
                s.wall_s, s.t_s, s.mode, s.z_m, s.roll, s.pitch
            );
            next += 0.5;
        }
    }
    out
}

/// Upright and at height: estimated base above `z_min` m, |roll|, |pitch| below 0.35 rad.
fn upright(s: &Seen, z_min: f64) -> bool {
    s.z_m > z_min && s.roll.abs() < 0.35 && s.pitch.abs() < 0.35
}

#[test]
fn e2e_go1_trots_in_place_for_10_s_across_three_processes() {
    let (port, robot) = unique(0);
    let stop = Arc::new(AtomicBool::new(false));
    let latest = Arc::new(Mutex::new(None));
    let watcher = watch(robot, stop.clone(), latest.clone());
    let run = Run::start(port, robot, 12.0, 13.0, "");
    let Finished {
        fw_ok,
        pl_ok,
        fw,
        fw_err,
        pl_err,
        sv_out,
        seen,
        report,
    } = run.finish(&stop, watcher);
    assert!(fw_ok && pl_ok, "a process failed\n{report}");
    assert!(
        !fw_err.contains("panicked") && !pl_err.contains("panicked"),
        "{report}"
    );
    // Tracking plans from the first one on, for at least 10 s, upright all along.
    let first = seen
        .iter()
        .position(|s| s.mode == Some(FirmwareMode::Tracking))
        .unwrap_or_else(|| panic!("never tracked a plan\n{report}"));
    let tracking = &seen[first..];
    let last = tracking
        .iter()
        .rposition(|s| s.mode == Some(FirmwareMode::Tracking))
        .unwrap();
    let tracked_s = tracking[last].t_s - tracking[0].t_s;
    assert!(tracked_s >= 10.0, "tracked {tracked_s:.2} s\n{report}");
    // A planner stall beyond 50 ms is a (correct) safe stand and the trot resumes; a few are
    // tolerated on a loaded machine, damping is not.
    assert!(
        tracking[..=last].iter().all(|s| matches!(
            s.mode,
            Some(FirmwareMode::Tracking | FirmwareMode::SafeStand)
        )),
        "left tracking\n{report}"
    );
    assert!(
        fw["safe_stand_entries"].as_u64().unwrap_or(u64::MAX) <= 3,
        "{report}"
    );
    assert!(
        tracking[..=last].iter().all(|s| upright(s, 0.2)),
        "fell\n{report}"
    );
    assert_eq!(fw["safety_faults"], 0, "{report}");
    assert_eq!(fw["plans_rejected"], 0, "{report}");
    // MuJoCo's truth at the end agrees: the base is still up.
    let z = last_json(&sv_out)["base_positions"][0][2]
        .as_f64()
        .unwrap_or(0.0);
    assert!(z > 0.2, "MuJoCo base height {z}\n{report}");
}

#[test]
fn e2e_killing_planner_host_makes_the_go1_stand_then_damp() {
    let (port, robot) = unique(1);
    let stop = Arc::new(AtomicBool::new(false));
    let latest = Arc::new(Mutex::new(None));
    let watcher = watch(robot, stop.clone(), latest.clone());
    let mut run = Run::start(port, robot, 9.0, 30.0, "--stand-s 2");
    // Kill the planner (SIGKILL: no clean-up, its iceoryx2 node is left dead) after 3 s of
    // tracking.
    let started = Instant::now();
    let mut tracking_since = None;
    while started.elapsed() < Duration::from_secs(15) {
        let mode = latest
            .lock()
            .unwrap()
            .and_then(|s: RobotStateMsg| FirmwareMode::from_u32(s.mode));
        if mode == Some(FirmwareMode::Tracking) {
            let t = *tracking_since.get_or_insert_with(Instant::now);
            if t.elapsed() > Duration::from_secs(3) {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut planner = run.planner.take().unwrap();
    planner.kill().unwrap();
    let _ = planner.wait();
    let Finished {
        fw_ok,
        fw,
        fw_err,
        seen,
        report,
        ..
    } = run.finish(&stop, watcher);
    assert!(fw_ok, "firmware failed\n{report}");
    assert!(!fw_err.contains("panicked"), "{report}");
    assert!(tracking_since.is_some(), "never tracked\n{report}");
    // Tracking → safe stand → damping, in that order, each once.
    let mut modes: Vec<FirmwareMode> = seen.iter().filter_map(|s| s.mode).collect();
    modes.dedup();
    let from = modes
        .iter()
        .position(|m| *m == FirmwareMode::Tracking)
        .unwrap();
    assert_eq!(
        &modes[from..],
        &[
            FirmwareMode::Tracking,
            FirmwareMode::SafeStand,
            FirmwareMode::Damping
        ],
        "{report}"
    );
    assert_eq!(fw["safe_stand_entries"], 1, "{report}");
    assert_eq!(fw["final_mode"], "Damping", "{report}");
    // Upright through tracking and the stand; under damping it sits down, without tipping.
    let stand: Vec<&Seen> = seen
        .iter()
        .filter(|s| s.mode == Some(FirmwareMode::SafeStand))
        .collect();
    let stand_s = stand.last().unwrap().t_s - stand[0].t_s;
    assert!(stand_s > 1.5, "stood {stand_s:.2} s\n{report}");
    assert!(
        stand.iter().all(|s| upright(s, 0.2)),
        "fell in the stand\n{report}"
    );
    assert!(
        seen.iter()
            .all(|s| s.roll.abs() < 0.35 && s.pitch.abs() < 0.35),
        "tipped over\n{report}"
    );
}

#[test]
fn e2e_corrupted_plans_are_rejected_and_counted_while_trotting() {
    let (port, robot) = unique(2);
    let stop = Arc::new(AtomicBool::new(false));
    let latest = Arc::new(Mutex::new(None));
    let watcher = watch(robot, stop.clone(), latest.clone());
    let run = Run::start(port, robot, 8.0, 9.0, "");
    // Once tracking, inject one malformed plan of each kind through a second publisher.
    let node = link::node(&format!("e2e_injector_{robot}")).unwrap();
    let injector = link::publisher(&link::plan_port(&node, robot).unwrap()).unwrap();
    let model = quad_model::Model::go1();
    let started = Instant::now();
    let mut injected = 0;
    while started.elapsed() < Duration::from_secs(20) && injected < 5 {
        let state = *latest.lock().unwrap();
        let Some(state) = state else {
            std::thread::sleep(Duration::from_millis(10));
            continue;
        };
        if FirmwareMode::from_u32(state.mode) != Some(FirmwareMode::Tracking) {
            std::thread::sleep(Duration::from_millis(10));
            continue;
        }
        std::thread::sleep(Duration::from_millis(500));
        let q = quad_model::ConfigVector::from_column_slice(&state.q);
        let mut msg = RobotPlanMsg {
            header: Header::new(robot, u64::MAX - 10 + injected, monotonic_ns()),
            plan: firmware::standing::standing_plan(&model, &q, state.t_s, 1.0, 1),
        };
        match injected {
            0 => msg.plan.nodes[0].q[8] = f64::NAN,
            1 => msg.header.version = 99,
            2 => msg.plan.version = 7,
            3 => msg.plan.t_state_s = state.t_s - 5.0,
            _ => msg.plan.nodes[1].t_s = msg.plan.nodes[0].t_s - 0.1,
        }
        assert!(link::send(&injector, msg));
        injected += 1;
    }
    let Finished {
        fw_ok,
        pl_ok,
        fw,
        fw_err,
        seen,
        report,
        ..
    } = run.finish(&stop, watcher);
    assert_eq!(injected, 5, "{report}");
    assert!(fw_ok && pl_ok, "a process failed\n{report}");
    assert!(!fw_err.contains("panicked"), "{report}");
    assert_eq!(fw["plans_rejected"], 5, "{report}");
    let first = seen
        .iter()
        .position(|s| s.mode == Some(FirmwareMode::Tracking))
        .unwrap();
    let last = seen
        .iter()
        .rposition(|s| s.mode == Some(FirmwareMode::Tracking))
        .unwrap();
    assert!(
        seen[first..=last].iter().all(|s| matches!(
            s.mode,
            Some(FirmwareMode::Tracking | FirmwareMode::SafeStand)
        ) && upright(s, 0.2)),
        "left tracking or fell\n{report}"
    );
    assert!(
        fw["safe_stand_entries"].as_u64().unwrap_or(u64::MAX) <= 3,
        "{report}"
    );
}

/// Every JSON line of `out`.
fn json_lines(out: &str) -> Vec<serde_json::Value> {
    out.lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// Subscribes to the team plan of the team whose robot 0 is `first_robot` until `stop`: (plans
/// received, plans that failed their check, the newest plan).
fn watch_team_plans(
    first_robot: u32,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<(u64, u64, Option<Box<TeamPlanMsg>>)> {
    std::thread::spawn(move || {
        let node = link::node(&format!("e2e_watch_team_{first_robot}")).unwrap();
        let plans = link::subscriber(&link::team_plan_port(&node, first_robot).unwrap()).unwrap();
        let (mut good, mut bad, mut newest) = (0, 0, None);
        while !stop.load(Ordering::Relaxed) {
            while let Ok(Some(p)) = plans.receive() {
                if p.check().is_ok() && p.header.robot == first_robot {
                    good += 1;
                    newest = Some(Box::new(*p));
                } else {
                    bad += 1;
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        (good, bad, newest)
    })
}

/// Where robot `i` of `serve --team` starts: its base at y = ±l/2 of the 1 m rod.
const TEAM_START_XY: [&str; 2] = ["0,0.5", "0,-0.5"];
/// The Go1's rod mount above its base (its trunk's top), m, and the payload the test serves.
const MOUNT_HEIGHT_M: f64 = 0.057;
const PAYLOAD_KG: f64 = 5.0;
const ROD_KG: f64 = 1.0;

/// Two Go1s joined by the paper's rod with a 5 kg payload trot in place for 10 s across four
/// processes: `serve --team` (both robots, robot i on port P + i), one `firmware` per robot
/// (started where the simulator placed it, its model carrying half of payload and rod at the
/// mount), one `planner_host --team` whose global MPC holds the team's start pose.
#[test]
fn e2e_go1_team_on_the_rod_trots_in_place_for_10_s_across_four_processes() {
    // Two ports and two robot indices of this test's own.
    let (port, robot) = unique(4);
    let robots = [robot, robot + 1];
    let stop = Arc::new(AtomicBool::new(false));
    let watchers: Vec<_> = robots
        .iter()
        .map(|&r| watch(r, stop.clone(), Arc::new(Mutex::new(None))))
        .collect();
    let team_watcher = watch_team_plans(robot, stop.clone());
    let dir = binaries();
    let config = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../firmware/runtime/config/go1-team-sim.toml")
        .display()
        .to_string();
    let serve = spawn(
        &dir,
        "serve",
        &words(&format!(
            "--team --payload-kg {PAYLOAD_KG} --port {port} --timeout-s 2"
        )),
        &["chrt", "-f", "70"],
    );
    std::thread::sleep(Duration::from_millis(300));
    let planner = spawn(
        &dir,
        "planner_host",
        &words(&format!(
            "--team --first-robot {robot} --payload-kg {PAYLOAD_KG} --rod-kg {ROD_KG} \
             --mount-height-m {MOUNT_HEIGHT_M} --duration-s 13"
        )),
        &["nice", "-n", "-10"],
    );
    let carried_kg = 0.5 * (PAYLOAD_KG + ROD_KG);
    // The second firmware starts 0.2 s after the first. The simulator steps the team in
    // lockstep, so robot 0 answers only once both hosts send: its firmware runs 160 ticks
    // unanswered, as a host that comes up before its robot does. (Its watchdog once latched
    // damping there.) Both stop on one SIGTERM: the first to stop freezes the lockstep world,
    // and its teammate's watchdog rightly trips if that lasts 50 ms.
    let stagger_s = 0.2;
    let started = std::time::Instant::now();
    let firmware: Vec<Child> = (0..2)
        .map(|i| {
            if i > 0 {
                std::thread::sleep(Duration::from_secs_f64(stagger_s));
            }
            spawn(
                &dir,
                "firmware",
                &words(&format!(
                    "--config {config} --robot-addr 127.0.0.1:{} --robot-index {} \
                     --start-xy {} --carried-kg {carried_kg} --carried-z-m {MOUNT_HEIGHT_M} \
                     --duration-s 20",
                    port + i as u16,
                    robots[i],
                    TEAM_START_XY[i],
                )),
                &[],
            )
        })
        .collect();
    std::thread::sleep(Duration::from_secs_f64(12.0 + stagger_s).saturating_sub(started.elapsed()));
    let pids: Vec<String> = firmware.iter().map(|c| c.id().to_string()).collect();
    let _ = Command::new("kill").arg("-TERM").args(&pids).status();
    let fw: Vec<(bool, String, String)> = firmware
        .into_iter()
        .map(|c| finish(c, Duration::from_secs(40)))
        .collect();
    let (pl_ok, pl_out, pl_err) = finish(planner, Duration::from_secs(10));
    let (_, sv_out, sv_err) = finish(serve, Duration::from_secs(10));
    stop.store(true, Ordering::Relaxed);
    let seen: Vec<Vec<Seen>> = watchers.into_iter().map(|w| w.join().unwrap()).collect();
    let (team_plans, bad_team_plans, newest_team_plan) = team_watcher.join().unwrap();
    let fw_json: Vec<serde_json::Value> = fw.iter().map(|(_, out, _)| last_json(out)).collect();
    let planner_lines = json_lines(&pl_out);
    let sv = last_json(&sv_out);
    let mut report = String::new();
    for i in 0..2 {
        report += &format!(
            "firmware {i}: {}\n{}\nrobot {i}:\n{}",
            fw_json[i],
            fw[i].2,
            summary(&seen[i])
        );
    }
    report += &format!(
        "planner: {pl_out}{pl_err}\nserve: {sv_out}{sv_err}\nteam plans seen: {team_plans} \
         ({bad_team_plans} bad)\n"
    );
    println!("{report}");
    assert!(
        fw.iter().all(|(ok, _, _)| *ok) && pl_ok,
        "a process failed\n{report}"
    );
    assert!(
        fw.iter().all(|(_, _, err)| !err.contains("panicked")) && !pl_err.contains("panicked"),
        "{report}"
    );
    // Each robot: tracking plans for at least 10 s, never standing or damping in between,
    // upright all along.
    for (i, seen) in seen.iter().enumerate() {
        let first = seen
            .iter()
            .position(|s| s.mode == Some(FirmwareMode::Tracking))
            .unwrap_or_else(|| panic!("robot {i} never tracked a plan\n{report}"));
        let last = seen
            .iter()
            .rposition(|s| s.mode == Some(FirmwareMode::Tracking))
            .unwrap();
        let tracking = &seen[first..=last];
        let tracked_s = tracking[tracking.len() - 1].t_s - tracking[0].t_s;
        assert!(
            tracked_s >= 10.0,
            "robot {i} tracked {tracked_s:.2} s\n{report}"
        );
        assert!(
            tracking
                .iter()
                .all(|s| s.mode == Some(FirmwareMode::Tracking)),
            "robot {i} left tracking\n{report}"
        );
        assert!(
            tracking.iter().all(|s| upright(s, 0.2)),
            "robot {i} fell\n{report}"
        );
        let f = &fw_json[i];
        assert_eq!(f["safe_stand_entries"], 0, "robot {i}\n{report}");
        assert_eq!(f["safety_faults"], 0, "robot {i}\n{report}");
        assert_eq!(f["plans_rejected"], 0, "robot {i}\n{report}");
    }
    // The planner host: the global MPC thread planned and published, every update solved; both
    // local threads followed its plans and published their own.
    let global = planner_lines
        .iter()
        .find(|l| l["bench"] == "planner_host_global")
        .unwrap_or_else(|| panic!("no global MPC line\n{report}"));
    assert!(global["accepted"].as_u64().unwrap_or(0) > 0, "{report}");
    assert!(global["published"].as_u64().unwrap_or(0) > 0, "{report}");
    assert_eq!(global["failures"], 0, "{report}");
    for r in robots {
        let local = planner_lines
            .iter()
            .find(|l| l["bench"] == "planner_host" && l["robot"] == r)
            .unwrap_or_else(|| panic!("no line of robot {r}'s local MPC\n{report}"));
        assert!(local["published"].as_u64().unwrap_or(0) > 0, "{report}");
        assert!(local["team_plans"].as_u64().unwrap_or(0) > 0, "{report}");
    }
    // An observer received the team plans, each well formed, the last one holding the start.
    assert!(team_plans > 0 && bad_team_plans == 0, "{report}");
    let plan = newest_team_plan.unwrap();
    let end = plan.nodes[plan.node_count as usize - 1];
    assert!(
        end.p_m[0].hypot(end.p_m[1]) < 0.3,
        "the team plan left the start: {:?}\n{report}",
        end.p_m
    );
    // MuJoCo's truth: both bases up at the end, the rod attached all along (its ends never
    // more than 3 cm off its length) and the payload never on the ground.
    for i in 0..2 {
        let z = sv["base_positions"][i][2].as_f64().unwrap_or(0.0);
        assert!(z > 0.2, "MuJoCo base {i} height {z}\n{report}");
    }
    let rod = sv["rod_length_error_max_m"]
        .as_f64()
        .unwrap_or(f64::INFINITY);
    assert!(rod < 0.03, "rod length error {rod} m\n{report}");
    let payload_z = sv["payload_z_min_m"].as_f64().unwrap_or(0.0);
    assert!(payload_z > 0.1, "payload down to {payload_z} m\n{report}");
}
