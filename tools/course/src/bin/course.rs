//! `course FILE [--out METRICS.json] [--no-adaptation] [--quiet]`: runs a course file in closed
//! loop — global MPC (100 Hz) → local MPCs (200 Hz) → MRA-WBC (800 Hz) → MuJoCo — with a progress
//! line on stderr, then prints a summary table and the metrics JSON (also written to `--out`,
//! by default `target/course/<file stem>.json`) as the last stdout line.
//!
//! Exit status: 0 when the team reached the goal safely (no fall, no touchdown outside a safe
//! region, no obstacle touched), 1 when it did not, 2 when the file or the arguments are bad
//! (nothing runs).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use sim::walk::{CourseProgress, TeamCourseReport, run_team_course};

struct Args {
    file: PathBuf,
    out: Option<PathBuf>,
    adaptation: bool,
    quiet: bool,
}

const USAGE: &str = "usage: course FILE [--out METRICS.json] [--no-adaptation] [--quiet]";

fn parse_args() -> Result<Args, String> {
    let mut file = None;
    let mut out = None;
    let mut adaptation = true;
    let mut quiet = false;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a path")?)),
            "--no-adaptation" => adaptation = false,
            "--quiet" => quiet = true,
            "-h" | "--help" => return Err(USAGE.to_string()),
            s if s.starts_with('-') => return Err(format!("unknown option {s}\n{USAGE}")),
            s if file.is_none() => file = Some(PathBuf::from(s)),
            s => return Err(format!("one course file only (also got {s})\n{USAGE}")),
        }
    }
    Ok(Args {
        file: file.ok_or_else(|| USAGE.to_string())?,
        out,
        adaptation,
        quiet,
    })
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let course = match course::load(&args.file) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let mut config = match course.team_run() {
        Ok(c) => c,
        Err(mut e) => {
            e.file = args.file.display().to_string();
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    config.walk.wbc.adaptation = args.adaptation;
    let name = course.spec().name.clone();
    eprintln!(
        "course '{name}': {} + {}, goal {:?}, time limit {} s",
        config.scenario.robots[0].kind.name(),
        config.scenario.robots[1].kind.name(),
        course.spec().target.goal_xy_m,
        course.time_limit_s()
    );
    let quiet = args.quiet;
    let mut show = |p: &CourseProgress| {
        if quiet {
            return;
        }
        let width = 30;
        let done = ((p.t_s / p.limit_s).clamp(0.0, 1.0) * width as f64) as usize;
        eprint!(
            "\r[{}{}] t {:6.1}/{:.0} s  speed {:4.2}x  to go {:5.2} m ",
            "#".repeat(done),
            ".".repeat(width - done),
            p.t_s,
            p.limit_s,
            p.sim_speed,
            p.goal_distance_m
        );
        let _ = std::io::stderr().flush();
    };
    let (report, timing) = match run_team_course(&config, Some(&mut show)) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("\nthe run could not start: {e}");
            return ExitCode::from(2);
        }
    };
    if !quiet {
        eprintln!();
    }
    let simulated_s = report.team.robots[0].duration_s;
    let mut json = report.to_json();
    json["course"] = serde_json::json!(name);
    json["file"] = serde_json::json!(args.file.display().to_string());
    json["adaptation_on"] = serde_json::json!(args.adaptation);
    json["simulated_s"] = serde_json::json!(simulated_s);
    json["sim_speed"] = serde_json::json!(timing.sim_speed(simulated_s));
    json["local_mpc_update_mean_ms"] =
        serde_json::json!(timing.planner_s * 1e3 / timing.updates.max(1) as f64);
    print_summary(&name, &report, simulated_s, timing.sim_speed(simulated_s));
    let out = args.out.unwrap_or_else(|| {
        let stem = args
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "course".into());
        PathBuf::from("target/course").join(format!("{stem}.json"))
    });
    let line = json.to_string();
    if let Some(dir) = out.parent()
        && !dir.as_os_str().is_empty()
        && let Err(e) = std::fs::create_dir_all(dir)
    {
        eprintln!("cannot create {}: {e}", dir.display());
    }
    match std::fs::write(&out, format!("{line}\n")) {
        Ok(()) => eprintln!("metrics written to {}", out.display()),
        Err(e) => eprintln!("cannot write {}: {e}", out.display()),
    }
    println!("{line}");
    if report.reached_safely() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn print_summary(name: &str, r: &TeamCourseReport, simulated_s: f64, sim_speed: f64) {
    let opt = |v: Option<f64>| v.map_or("—".to_string(), |d| format!("{d:.3}"));
    let robots = &r.team.robots;
    let rows: Vec<(&str, String)> = vec![
        ("course", name.to_string()),
        ("outcome", r.outcome.name().to_string()),
        ("reached safely", r.reached_safely().to_string()),
        ("time to goal (s)", opt(r.time_to_goal_s)),
        ("simulated (s)", format!("{simulated_s:.2}")),
        (
            "distance to goal at end (m)",
            format!("{:.3}", r.final_goal_distance_m),
        ),
        (
            "heading error at end (deg)",
            format!("{:.1}", r.final_goal_yaw_error_rad.to_degrees()),
        ),
        ("min clearance payload (m)", opt(r.clearance.payload_m)),
        ("min clearance rod (m)", opt(r.clearance.rod_m)),
        ("min clearance robot 0 (m)", opt(r.clearance.robots_m[0])),
        ("min clearance robot 1 (m)", opt(r.clearance.robots_m[1])),
        (
            "touchdowns (outside safe regions)",
            format!(
                "{} ({})",
                robots.iter().map(|x| x.touchdowns).sum::<usize>(),
                robots
                    .iter()
                    .map(|x| x.touchdowns_outside_safe_regions)
                    .sum::<usize>()
            ),
        ),
        (
            "falls",
            robots.iter().filter(|x| x.fell).count().to_string(),
        ),
        (
            "payload position error RMS / max (m)",
            format!(
                "{:.4} / {:.4}",
                r.payload_position_rms_error_m, r.payload_position_max_error_m
            ),
        ),
        (
            "payload height error RMS / max (m)",
            format!(
                "{:.4} / {:.4}",
                r.payload_plan_height_rms_error_m, r.payload_plan_height_max_error_m
            ),
        ),
        (
            "rod length error max (m)",
            format!("{:.4}", r.team.rod_length_error_max_m),
        ),
        (
            "global MPC updates (failed)",
            format!("{} ({})", r.global.updates, r.global.failures),
        ),
        (
            "global MPC QP iterations mean / max",
            format!(
                "{:.1} / {}",
                r.global.qp_iterations as f64 / r.global.updates.max(1) as f64,
                r.global.qp_iterations_max
            ),
        ),
        (
            "global MPC update mean / max (ms)",
            format!(
                "{:.2} / {:.2}",
                r.global.update_mean_us() / 1e3,
                r.global.update_max_us / 1e3
            ),
        ),
        (
            "local MPC updates (failed)",
            format!(
                "{} ({})",
                robots.iter().map(|x| x.mpc_updates).sum::<u64>(),
                robots.iter().map(|x| x.mpc_failures).sum::<u64>()
            ),
        ),
        (
            "β̂ linear, robot 0 / 1 (m/s²)",
            format!(
                "{:.2?} / {:.2?}",
                &r.adaptation[0][6..9],
                &r.adaptation[1][6..9]
            ),
        ),
        ("sim speed (sim s per wall s)", format!("{sim_speed:.2}")),
    ];
    let w = rows
        .iter()
        .map(|(k, _)| k.chars().count())
        .max()
        .unwrap_or(0);
    for (k, v) in rows {
        println!("{k:<w$}  {v}");
    }
}
