//! The closed walking loop as a benchmark: simulated seconds per wall second and where the wall
//! time goes (physics, estimator, the rest of the controller tick, the planner thread, the loop
//! waiting for a plan that is due). The two planner columns overlap the others: the planner runs
//! on its own thread while the loop steps physics and the controller.
//!
//! The scenario is the single-robot one that walks today: test 4b's route (a Go1 on its
//! estimator walks 4 m forward at 0.3 m/s, turns 90° on the spot, walks 2 m sideways). The
//! issue asks for the team of test 4d; that scenario is added when the team walks.
//!
//! `cargo run --release -p sim --bin bench_closed_loop [-- --seed N]`. Ends with one JSON line
//! whose `sim_speed` is simulated s per wall s (≥ 1: the loop keeps up with real time), with
//! every stage as µs per control tick (per planner update for the planner).

use sim::walk::{WalkConfig, run_walk_timed};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut seed = 1u64;
    let mut k = 1;
    while k < args.len() {
        match (
            args[k].as_str(),
            args.get(k + 1).and_then(|v| v.parse::<u64>().ok()),
        ) {
            ("--seed", Some(v)) => seed = v,
            _ => {
                eprintln!("usage: bench_closed_loop [--seed N]");
                std::process::exit(2);
            }
        }
        k += 2;
    }
    let route = sim::walk::route::forward_turn_sideways();
    let duration = route.iter().map(|s| s.duration_s).sum();
    let mut config = WalkConfig::go1_trot(route, duration);
    config.seed = seed;
    let (report, t) = match run_walk_timed(&config) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("bench_closed_loop: {e}");
            std::process::exit(1);
        }
    };
    let per_tick = |s: f64| 1e6 * s / t.ticks.max(1) as f64;
    let per_update = |s: f64| 1e6 * s / t.updates.max(1) as f64;
    let controller_rest = t.controller_s - t.estimator_s;
    let other = t.wall_s - t.physics_s - t.controller_s - t.waiting_s;
    let sim_speed = t.sim_speed(report.duration_s);
    println!("scenario: test 4b (Go1 on its estimator, 4 m forward, 90° turn, 2 m sideways)");
    println!(
        "simulated {:.2} s in {:.2} s wall: sim_speed {sim_speed:.2}; fell {}; MPC failures {}",
        report.duration_s, t.wall_s, report.fell, report.mpc_failures
    );
    println!("{:<34} {:>12} {:>14}", "stage", "total s", "µs per tick");
    for (name, total) in [
        ("physics (MuJoCo step)", t.physics_s),
        ("estimator", t.estimator_s),
        ("controller tick without estimator", controller_rest),
        ("waiting for a due plan", t.waiting_s),
        ("loop bookkeeping and metrics", other),
    ] {
        println!("{name:<34} {total:>12.3} {:>14.1}", per_tick(total));
    }
    println!(
        "{:<34} {:>12.3} {:>14.1}   (own thread; µs per update: {:.1})",
        "planner (footholds + local MPC)",
        t.planner_s,
        per_tick(t.planner_s),
        per_update(t.planner_s)
    );
    println!(
        "{}",
        serde_json::json!({
            "scenario": "4b",
            "sim_speed": sim_speed,
            "simulated_s": report.duration_s,
            "wall_s": t.wall_s,
            "ticks": t.ticks,
            "updates": t.updates,
            "physics_us_per_tick": per_tick(t.physics_s),
            "estimator_us_per_tick": per_tick(t.estimator_s),
            "controller_without_estimator_us_per_tick": per_tick(controller_rest),
            "waiting_us_per_tick": per_tick(t.waiting_s),
            "other_us_per_tick": per_tick(other),
            "planner_us_per_update": per_update(t.planner_s),
            "fell": report.fell,
            "mpc_failures": report.mpc_failures,
        })
    );
}
