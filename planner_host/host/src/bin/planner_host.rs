//! The planner host binary: `planner_host [flags]` (`--help`). One local MPC thread per robot
//! and, with `--team`, the global MPC on a thread of its own (see the crate README); ends on
//! SIGINT/SIGTERM or after `--duration-s` and prints one JSON line per robot of what its thread
//! did, and one for the global MPC's.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use planner_host::args::{HELP, HostArgs, USAGE};
use planner_host::global::{self, GlobalStats, run_global};
use planner_host::local::{LocalStats, TeamLink, run_local};
use planner_host::team::PlanSlot;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}\n{HELP}");
        return;
    }
    let args = match HostArgs::parse(&args) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("planner_host: {e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        if let Err(e) = signal_hook::flag::register(signal, stop.clone()) {
            eprintln!("planner_host: signal: {e}");
            std::process::exit(1);
        }
    }
    let slot = Arc::new(PlanSlot::new());
    let links: Vec<Option<TeamLink>> = (0..args.robots)
        .map(|k| {
            args.team.as_ref().map(|team| TeamLink {
                slot: slot.clone(),
                geometry: global::geometry(team),
                index: k as usize,
                carried_kg: team.carried_kg(),
            })
        })
        .collect();
    let (global_result, results) = std::thread::scope(|scope| {
        let global = args.team.as_ref().map(|team| {
            let (args, stop, slot) = (&args, &stop, &slot);
            std::thread::Builder::new()
                .name("global-mpc".into())
                .spawn_scoped(scope, move || run_global(args, team, slot, stop))
                .expect("spawn the global MPC thread")
        });
        let handles: Vec<_> = links
            .iter()
            .enumerate()
            .map(|(k, link)| {
                let robot = args.first_robot + k as u32;
                let (args, stop) = (&args, &stop);
                std::thread::Builder::new()
                    .name(format!("local-mpc-{robot}"))
                    .spawn_scoped(scope, move || run_local(args, robot, link.as_ref(), stop))
                    .expect("spawn a local MPC thread")
            })
            .collect();
        let results: Vec<_> = handles.into_iter().map(|h| h.join()).collect();
        (global.map(|h| h.join()), results)
    });
    let mut failed = false;
    for r in results {
        match r {
            Ok(Ok(s)) => println!("{}", local_json(&s)),
            Ok(Err(e)) => {
                eprintln!("planner_host: {e}");
                failed = true;
            }
            Err(_) => {
                eprintln!("planner_host: a planner thread panicked");
                failed = true;
            }
        }
    }
    match global_result {
        None => {}
        Some(Ok(Ok(s))) => println!("{}", global_json(&s)),
        Some(Ok(Err(e))) => {
            eprintln!("planner_host: global MPC: {e}");
            failed = true;
        }
        Some(Err(_)) => {
            eprintln!("planner_host: the global MPC thread panicked");
            failed = true;
        }
    }
    if failed {
        std::process::exit(1);
    }
}

fn local_json(s: &LocalStats) -> serde_json::Value {
    serde_json::json!({
        "bench": "planner_host",
        "robot": s.robot,
        "states": s.states,
        "bad_states": s.bad_states,
        "updates": s.updates,
        "failures": s.failures,
        "published": s.published,
        "team_plans": s.team_plans,
        "mean_update_ms": s.mean_update_ms,
        "max_update_ms": s.max_update_ms,
    })
}

fn global_json(s: &GlobalStats) -> serde_json::Value {
    serde_json::json!({
        "bench": "planner_host_global",
        "states": s.states,
        "bad_states": s.bad_states,
        "late_periods": s.late_periods,
        "no_new_state": s.no_new_state,
        "unpaired": s.unpaired,
        "updates": s.updates,
        "failures": s.failures,
        "last_failure": s.last_failure,
        "accepted": s.accepted,
        "published": s.published,
        "mean_update_ms": s.mean_update_ms,
        "max_update_ms": s.max_update_ms,
    })
}
