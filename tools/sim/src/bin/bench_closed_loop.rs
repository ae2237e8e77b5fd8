//! The closed walking loop as a benchmark: simulated seconds per wall second and where the wall
//! time goes (physics, estimator, the rest of the controller ticks, the planner threads, the
//! loop waiting for a plan that is due). The planner column overlaps the others: each robot's
//! planner runs on its own thread while the loop steps physics and the controllers.
//!
//! Scenarios: `4d` (default), test 4d with adaptation on: two Aliengos on their estimators
//! carry the payload 4 m over flat ground and on across five bars; `4b`, one Go1 on test 4b's
//! route (4 m forward, a 90° turn, 2 m sideways).
//!
//! `cargo run --release -p sim --bin bench_closed_loop [-- --scenario 4d|4b] [--seed N]
//! [--sqp-iterations N]`. Ends with one JSON line whose `sim_speed` is simulated s per wall s
//! (≥ 1: the loop keeps up with real time), with every stage in µs per control tick of the loop
//! (all robots' ticks of one instant together) and the planner in µs per update of one robot,
//! and the tracking figures and shooting gaps of the run. `--sqp-iterations` (default 1, the
//! real-time iteration) runs more SQP iterations per local-MPC update: what closing the shooting
//! gaps would buy in tracking.

use sim::walk::{
    StageTiming, TeamWalkConfig, WalkConfig, WalkTerrain, route, run_team_walk_timed,
    run_walk_timed,
};

/// What one run reports to the table: simulated s, fell, MPC failures, robots, and the tracking
/// figures of the robots (means over robots; largest where it says so).
struct Outcome {
    simulated_s: f64,
    fell: bool,
    mpc_failures: u64,
    robots: usize,
    velocity_rmse_period_mean_m_s: f64,
    max_position_error_m: f64,
    max_yaw_error_deg: f64,
    shooting_gap_mean: f64,
    shooting_gap_max: f64,
}

impl Outcome {
    fn of(robots: &[sim::walk::WalkReport]) -> Self {
        let n = robots.len().max(1) as f64;
        let mean =
            |f: &dyn Fn(&sim::walk::WalkReport) -> f64| robots.iter().map(f).sum::<f64>() / n;
        let max =
            |f: &dyn Fn(&sim::walk::WalkReport) -> f64| robots.iter().map(f).fold(0.0, f64::max);
        Self {
            simulated_s: robots.first().map_or(0.0, |r| r.duration_s),
            fell: robots.iter().any(|r| r.fell),
            mpc_failures: robots.iter().map(|r| r.mpc_failures).sum(),
            robots: robots.len(),
            velocity_rmse_period_mean_m_s: mean(&|r| r.velocity_rmse_period_mean_m_s),
            max_position_error_m: max(&|r| r.max_position_error_m),
            max_yaw_error_deg: max(&|r| r.max_yaw_error_rad.to_degrees()),
            shooting_gap_mean: mean(&|r| r.shooting_gap_mean),
            shooting_gap_max: max(&|r| r.shooting_gap_max),
        }
    }
}

fn usage() -> ! {
    eprintln!("usage: bench_closed_loop [--scenario 4d|4b] [--seed N] [--sqp-iterations N]");
    std::process::exit(2);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut seed = 1u64;
    let mut scenario = String::from("4d");
    let mut sqp_iterations = 1usize;
    let mut k = 1;
    while k < args.len() {
        match (args[k].as_str(), args.get(k + 1)) {
            ("--seed", Some(v)) => seed = v.parse().unwrap_or_else(|_| usage()),
            ("--scenario", Some(v)) if v == "4d" || v == "4b" => scenario = v.clone(),
            ("--sqp-iterations", Some(v)) => {
                sqp_iterations = v
                    .parse()
                    .ok()
                    .filter(|&n| n >= 1)
                    .unwrap_or_else(|| usage())
            }
            _ => usage(),
        }
        k += 2;
    }
    let (description, run) = match scenario.as_str() {
        "4b" => (
            "test 4b (a Go1 on its estimator: 4 m forward, 90° turn, 2 m sideways)",
            run_4b(seed, sqp_iterations),
        ),
        _ => (
            "test 4d (two Aliengos on their estimators carry the payload 4 m, then over five bars; adaptation on)",
            run_4d(seed, sqp_iterations),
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
            "sqp_iterations": sqp_iterations,
            "velocity_rmse_period_mean_m_s": outcome.velocity_rmse_period_mean_m_s,
            "max_position_error_m": outcome.max_position_error_m,
            "max_yaw_error_deg": outcome.max_yaw_error_deg,
            "shooting_gap_mean": outcome.shooting_gap_mean,
            "shooting_gap_max": outcome.shooting_gap_max,
        })
    );
}

fn run_4b(
    seed: u64,
    sqp_iterations: usize,
) -> Result<(Outcome, StageTiming), sim::walk::WalkError> {
    let legs = route::forward_turn_sideways();
    let duration = legs.iter().map(|s| s.duration_s).sum();
    let mut config = WalkConfig::go1_trot(legs, duration);
    config.seed = seed;
    config.sqp_iterations = sqp_iterations;
    let (report, timing) = run_walk_timed(&config)?;
    Ok((Outcome::of(core::slice::from_ref(&report)), timing))
}

fn run_4d(
    seed: u64,
    sqp_iterations: usize,
) -> Result<(Outcome, StageTiming), sim::walk::WalkError> {
    let legs = route::flat_then_bars();
    let duration = legs.iter().map(|s| s.duration_s).sum();
    let mut config = TeamWalkConfig::aliengo_pair(legs, duration);
    config.walk.terrain = WalkTerrain::bars_after_4_m();
    config.walk.seed = seed;
    config.walk.sqp_iterations = sqp_iterations;
    let (report, timing) = run_team_walk_timed(&config)?;
    Ok((Outcome::of(&report.robots), timing))
}
