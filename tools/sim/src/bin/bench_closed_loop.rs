//! The closed walking loop as a benchmark: simulated seconds per wall second and where the wall
//! time goes (physics, estimator, the rest of the controller ticks, the planner threads, the
//! loop waiting for a plan that is due). The planner column overlaps the others: each robot's
//! planner runs on its own thread while the loop steps physics and the controllers.
//!
//! Scenarios: `4d` (default), test 4d with adaptation on: two Aliengos on their estimators
//! carry the payload 4 m over flat ground and on across five bars; `4b`, one Go1 on test 4b's
//! route (4 m forward, a 90° turn, 2 m sideways).
//!
//! `cargo run --release -p sim --bin bench_closed_loop [-- --scenario 4d|4b] [--seed N]`. Ends
//! with one JSON line whose `sim_speed` is simulated s per wall s (≥ 1: the loop keeps up with
//! real time), with every stage in µs per control tick of the loop (all robots' ticks of one
//! instant together) and the planner in µs per update of one robot.

use sim::walk::{
    StageTiming, TeamWalkConfig, WalkConfig, WalkTerrain, route, run_team_walk_timed,
    run_walk_timed,
};

/// What one run reports to the table: simulated s, fell, MPC failures, robots.
struct Outcome {
    simulated_s: f64,
    fell: bool,
    mpc_failures: u64,
    robots: usize,
}

fn usage() -> ! {
    eprintln!("usage: bench_closed_loop [--scenario 4d|4b] [--seed N]");
    std::process::exit(2);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut seed = 1u64;
    let mut scenario = String::from("4d");
    let mut k = 1;
    while k < args.len() {
        match (args[k].as_str(), args.get(k + 1)) {
            ("--seed", Some(v)) => seed = v.parse().unwrap_or_else(|_| usage()),
            ("--scenario", Some(v)) if v == "4d" || v == "4b" => scenario = v.clone(),
            _ => usage(),
        }
        k += 2;
    }
    let (description, run) = match scenario.as_str() {
        "4b" => (
            "test 4b (a Go1 on its estimator: 4 m forward, 90° turn, 2 m sideways)",
            run_4b(seed),
        ),
        _ => (
            "test 4d (two Aliengos on their estimators carry the payload 4 m, then over five bars; adaptation on)",
            run_4d(seed),
        ),
    };
    let (outcome, t) = match run {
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
    let sim_speed = t.sim_speed(outcome.simulated_s);
    println!("scenario: {description}");
    println!(
        "simulated {:.2} s in {:.2} s wall: sim_speed {sim_speed:.2}; fell {}; MPC failures {}",
        outcome.simulated_s, t.wall_s, outcome.fell, outcome.mpc_failures
    );
    println!("{:<34} {:>12} {:>14}", "stage", "total s", "µs per tick");
    for (name, total) in [
        ("physics (MuJoCo step)", t.physics_s),
        ("estimators", t.estimator_s),
        ("controller ticks w/o estimators", controller_rest),
        ("waiting for a due plan", t.waiting_s),
        ("loop bookkeeping and metrics", other),
    ] {
        println!("{name:<34} {total:>12.3} {:>14.1}", per_tick(total));
    }
    println!(
        "{:<34} {:>12.3} {:>14.1}   (own threads; µs per update: {:.1})",
        "planners (footholds + local MPC)",
        t.planner_s,
        per_tick(t.planner_s),
        per_update(t.planner_s)
    );
    println!(
        "{}",
        serde_json::json!({
            "scenario": scenario,
            "robots": outcome.robots,
            "sim_speed": sim_speed,
            "simulated_s": outcome.simulated_s,
            "wall_s": t.wall_s,
            "ticks": t.ticks,
            "updates": t.updates,
            "physics_us_per_tick": per_tick(t.physics_s),
            "estimator_us_per_tick": per_tick(t.estimator_s),
            "controller_without_estimator_us_per_tick": per_tick(controller_rest),
            "waiting_us_per_tick": per_tick(t.waiting_s),
            "other_us_per_tick": per_tick(other),
            "planner_us_per_update": per_update(t.planner_s),
            "fell": outcome.fell,
            "mpc_failures": outcome.mpc_failures,
        })
    );
}

fn run_4b(seed: u64) -> Result<(Outcome, StageTiming), sim::walk::WalkError> {
    let legs = route::forward_turn_sideways();
    let duration = legs.iter().map(|s| s.duration_s).sum();
    let mut config = WalkConfig::go1_trot(legs, duration);
    config.seed = seed;
    let (report, timing) = run_walk_timed(&config)?;
    let outcome = Outcome {
        simulated_s: report.duration_s,
        fell: report.fell,
        mpc_failures: report.mpc_failures,
        robots: 1,
    };
    Ok((outcome, timing))
}

fn run_4d(seed: u64) -> Result<(Outcome, StageTiming), sim::walk::WalkError> {
    let legs = route::flat_then_bars();
    let duration = legs.iter().map(|s| s.duration_s).sum();
    let mut config = TeamWalkConfig::aliengo_pair(legs, duration);
    config.walk.terrain = WalkTerrain::bars_after_4_m();
    config.walk.seed = seed;
    let (report, timing) = run_team_walk_timed(&config)?;
    let outcome = Outcome {
        simulated_s: report.robots.first().map_or(0.0, |r| r.duration_s),
        fell: report.robots.iter().any(|r| r.fell),
        mpc_failures: report.robots.iter().map(|r| r.mpc_failures).sum(),
        robots: report.robots.len(),
    };
    Ok((outcome, timing))
}
