//! Latency of the MRA-WBC tick (kinematics and dynamics twice, the reference WBC QP, the WBC QP,
//! adaptation, reference-model step, hybrid command) on recorded closed-loop states: a Go1 with
//! a 10 kg payload the controller believes is 7 kg, pushed by ±15 N, lifting its front-right leg.
//! Also the WBC QP solve alone on the same problems: with its six equalities (warm, as in the
//! loop, and cold), and as the controller solves it, the equalities eliminated first
//! (`mra_wbc::elimination`, elimination included in the time).
//!
//! Run: `cargo run --release -p tools --no-default-features --features wbc --bin bench_wbc`

use std::hint::black_box;
use std::time::Instant;

use alloc_counter::{CountingAllocator, count_allocations};
use mra_wbc::elimination::WbcQpSolver;
use mra_wbc::formulation::{N_EQ, N_IN, N_X, WbcQp};
use mra_wbc::qp::{QpInfo, QpSettings, QpSolver};
use mra_wbc::testbed::{DT, Scenario, payload_models};
use mra_wbc::{MraWbc, WbcSettings, WbcStageNs, WbcStatus};
use tools::{LatencyStats, json_line};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

const RECORDED: usize = 4000;
const ROUNDS: usize = 5;

fn main() {
    // Record states from the closed loop (the plant's steps are not timed).
    let mut scenario = Scenario::new(true, WbcSettings::default(), 42);
    scenario.disturbance_n = 15.0;
    scenario.plan_front_right_swing((1.5, 2.5));
    let mut states = Vec::with_capacity(RECORDED);
    let mut problems: Vec<WbcQp> = Vec::with_capacity(RECORDED);
    for _ in 0..RECORDED {
        states.push((scenario.plant.q, scenario.plant.v, scenario.reference));
        scenario.step();
        problems.push(scenario.wbc.last_qp().clone());
    }

    // The full tick, replayed in order (so warm starts and the reference model behave as in the
    // loop), several rounds on a fresh controller each.
    let (nominal, _) = payload_models();
    let mut samples = Vec::with_capacity(RECORDED * ROUNDS);
    // Each stage's time as the controller reports it (`MraWbc::set_stage_clock`), so the hot
    // loop here and the firmware's 800 Hz loop (`latency_profile`) compare stage by stage.
    let mut stage_samples: [Vec<f64>; WbcStageNs::NAMES.len()] =
        core::array::from_fn(|_| Vec::with_capacity(RECORDED * ROUNDS));
    let mut allocations = 0u64;
    let mut iterations = 0usize;
    let mut solved = 0usize;
    for _ in 0..ROUNDS {
        let mut wbc = MraWbc::new(&nominal, WbcSettings::default()).expect("default settings");
        wbc.set_stage_clock(Some(hal::clock::monotonic_ns));
        for (q, v, r) in &states {
            let t0 = Instant::now();
            let (out, n) = count_allocations(|| *wbc.tick(q, v, r, DT));
            samples.push(t0.elapsed().as_secs_f64() * 1e6);
            for (v, ns) in stage_samples.iter_mut().zip(wbc.stage_ns().values()) {
                v.push(ns as f64 * 1e-3);
            }
            allocations += n;
            iterations += out.diagnostics.qp.iterations + out.diagnostics.reference_qp.iterations;
            solved += matches!(
                out.diagnostics.status,
                WbcStatus::Ok | WbcStatus::ClfRelaxed
            ) as usize;
            black_box(out);
        }
    }
    let ticks = samples.len();
    let tick = LatencyStats::from_samples_us(&mut samples);
    let stages: Vec<LatencyStats> = stage_samples
        .iter_mut()
        .map(|v| LatencyStats::from_samples_us(v))
        .collect();

    // The WBC QP alone.
    let mut warm = QpSolver::<N_X, N_EQ, N_IN>::new(QpSettings::default());
    let mut cold = QpSolver::<N_X, N_EQ, N_IN>::new(QpSettings {
        warm_start: false,
        ..QpSettings::default()
    });
    let (mut warm_us, mut cold_us) = (Vec::new(), Vec::new());
    let (mut warm_iterations, mut cold_iterations) = (0usize, 0usize);
    // Separate passes, so neither variant finds the problem data in cache from the other.
    for _ in 0..ROUNDS {
        warm_iterations += timed_pass(&problems, &mut warm_us, |qp| warm.solve(qp));
        cold_iterations += timed_pass(&problems, &mut cold_us, |qp| cold.solve(qp));
    }
    // As the controller solves it: the equalities eliminated, then the warm-started solve.
    let mut eliminated_solver = WbcQpSolver::new(QpSettings::default());
    let mut eliminated_us = Vec::new();
    let mut eliminated_iterations = 0usize;
    for _ in 0..ROUNDS {
        eliminated_iterations += timed_pass(&problems, &mut eliminated_us, |qp| {
            eliminated_solver.solve(qp)
        });
    }
    let qp_warm = LatencyStats::from_samples_us(&mut warm_us);
    let qp_cold = LatencyStats::from_samples_us(&mut cold_us);
    let qp_eliminated = LatencyStats::from_samples_us(&mut eliminated_us);

    let allocations_per_tick = allocations as f64 / ticks as f64;
    let mean_iterations = iterations as f64 / ticks as f64;
    println!(
        "MRA-WBC tick on {RECORDED} recorded states x {ROUNDS} rounds ({solved}/{ticks} solved)"
    );
    println!("{}", tick.describe("full tick"));
    for (name, st) in WbcStageNs::NAMES.iter().zip(&stages) {
        println!("{}", st.describe(&format!("  stage {name}")));
    }
    println!("{}", qp_warm.describe("WBC QP alone (warm)"));
    println!("{}", qp_cold.describe("WBC QP alone (cold)"));
    println!("{}", qp_eliminated.describe("WBC QP eliminated (warm)"));
    let solves = (ROUNDS * problems.len()) as f64;
    println!(
        "WBC QP iterations per solve: warm {:.2}, cold {:.2}, eliminated {:.2}",
        warm_iterations as f64 / solves,
        cold_iterations as f64 / solves,
        eliminated_iterations as f64 / solves
    );
    println!(
        "allocations per tick {allocations_per_tick}, QP iterations per tick (both QPs) {mean_iterations:.1}"
    );
    println!(
        "{}",
        json_line(
            "wbc",
            &[
                ("tick", format!("{{{}}}", tick.json_fields())),
                (
                    "stages",
                    format!(
                        "{{{}}}",
                        WbcStageNs::NAMES
                            .iter()
                            .zip(&stages)
                            .map(|(n, st)| format!("\"{n}\":{{{}}}", st.json_fields()))
                            .collect::<Vec<_>>()
                            .join(",")
                    )
                ),
                ("qp_warm", format!("{{{}}}", qp_warm.json_fields())),
                ("qp_cold", format!("{{{}}}", qp_cold.json_fields())),
                (
                    "qp_eliminated",
                    format!("{{{}}}", qp_eliminated.json_fields())
                ),
                ("allocations_per_tick", format!("{allocations_per_tick}")),
                ("qp_iterations_per_tick", format!("{mean_iterations:.2}")),
                (
                    "solved_fraction",
                    format!("{:.4}", solved as f64 / ticks as f64)
                ),
            ],
        )
    );
}

/// Solves each of `problems` once with `solve`, pushing each solve's time (µs) to `us`; returns
/// the iterations of the pass.
fn timed_pass(
    problems: &[WbcQp],
    us: &mut Vec<f64>,
    mut solve: impl FnMut(&WbcQp) -> QpInfo,
) -> usize {
    let mut iterations = 0;
    for qp in problems {
        let t0 = Instant::now();
        let info = black_box(solve(black_box(qp)));
        us.push(t0.elapsed().as_secs_f64() * 1e6);
        iterations += info.iterations;
    }
    iterations
}
