//! The planner host binary: `planner_host [flags]` (`--help`). One local MPC thread per robot
//! (see the crate README); ends on SIGINT/SIGTERM or after `--duration-s` and prints one JSON
//! line per robot of what its thread did.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use planner_host::args::{HostArgs, USAGE};
use planner_host::local::run_local;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}");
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
    let results: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = (args.first_robot..args.first_robot + args.robots)
            .map(|robot| {
                let (args, stop) = (&args, &stop);
                scope.spawn(move || run_local(args, robot, stop))
            })
            .collect();
        handles.into_iter().map(|h| h.join()).collect()
    });
    let mut failed = false;
    for r in results {
        match r {
            Ok(Ok(s)) => println!(
                "{}",
                serde_json::json!({
                    "bench": "planner_host",
                    "robot": s.robot,
                    "states": s.states,
                    "bad_states": s.bad_states,
                    "updates": s.updates,
                    "failures": s.failures,
                    "published": s.published,
                    "mean_update_ms": s.mean_update_ms,
                    "max_update_ms": s.max_update_ms,
                })
            ),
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
    if failed {
        std::process::exit(1);
    }
}
