//! Solve times of the stagewise QP solver (`ocp_qp`) on MPC-shaped problems.
//!
//! Problems: `ocp_qp::testing::legged_mpc_qp` (24 states, 24 inputs, 28 general rows per stage,
//! friction pyramids, zero swing forces, stance-foot equalities, joint boxes; 3 s horizon) at
//! N = 30 and 50, and `payload_mpc_qp` (12 states, 6 inputs, obstacle and height rows, input
//! boxes; 5 s horizon) at N = 50.
//!
//! * cold: every solve from scratch (`WarmStart::Cold`), initial state perturbed each sample.
//! * warm: SQP-RTI-like sequence: x0 drifts a little each sample and the previous solution is
//!   the warm start (`WarmStart::PrimalDual`, default floor: the setting recommended for
//!   SQP-RTI).
//!
//! Wall-clock percentiles include the machine's load; `cpu mean` is the thread's own CPU time
//! per solve (Linux schedstat), the figure to compare across loads.
//!
//! Ends with one JSON line: `{"bench":"ocp", "<case>_<cold|warm>": {p50_us, …, iterations}}`.

use ocp_qp::{OcpQp, OcpSettings, OcpSolution, OcpSolver, SolveStatus, WarmStart};
use std::time::Instant;
use tools::{LatencyStats, json_line};

#[global_allocator]
static ALLOCATOR: alloc_counter::CountingAllocator = alloc_counter::CountingAllocator;

const SAMPLES: usize = 200;

/// CPU time of the calling thread in seconds (Linux `schedstat`, nanoseconds on CPU), so that
/// the figures can be read apart from the machine's load; `None` elsewhere.
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

struct CaseResult {
    stats: LatencyStats,
    max_iterations: usize,
    mean_iterations: f64,
    allocations: u64,
    cpu_mean_us: Option<f64>,
}

fn run(qp0: &OcpQp, warm: bool) -> CaseResult {
    let dims = qp0.dims();
    let settings = if warm {
        OcpSettings {
            warm_start: WarmStart::PrimalDual,
            ..OcpSettings::default()
        }
    } else {
        OcpSettings::default()
    };
    let mut solver = OcpSolver::new(&dims, settings).expect("solver");
    let mut sol = OcpSolution::new(&dims);
    let mut qp = qp0.clone();
    // One cold solve so that the warm sequence starts from a solution.
    let first = OcpSolver::new(&dims, OcpSettings::default())
        .expect("solver")
        .solve(&qp, &mut sol);
    assert_eq!(
        first.status,
        SolveStatus::Solved,
        "initial solve: {first:?}"
    );
    let mut samples = Vec::with_capacity(SAMPLES);
    let (mut max_it, mut sum_it, mut allocations) = (0, 0, 0);
    let mut cpu_s = 0.0;
    let mut cpu_ok = true;
    for s in 0..SAMPLES {
        // Deterministic small drift of the initial state (as between two MPC updates).
        let phase = s as f64 * 0.37;
        for i in 0..qp.x0.len() {
            qp.x0[i] = qp0.x0[i] + 0.01 * (phase + i as f64).sin();
        }
        let c0 = thread_cpu_s();
        let t0 = Instant::now();
        let (info, allocs) = alloc_counter::count_allocations(|| solver.solve(&qp, &mut sol));
        samples.push(t0.elapsed().as_secs_f64() * 1e6);
        match (c0, thread_cpu_s()) {
            (Some(a), Some(b)) => cpu_s += b - a,
            _ => cpu_ok = false,
        }
        assert!(
            matches!(info.status, SolveStatus::Solved),
            "sample {s} ({}): {info:?}",
            if warm { "warm" } else { "cold" }
        );
        max_it = max_it.max(info.iterations);
        sum_it += info.iterations;
        allocations += allocs;
    }
    CaseResult {
        stats: LatencyStats::from_samples_us(&mut samples),
        max_iterations: max_it,
        mean_iterations: sum_it as f64 / SAMPLES as f64,
        allocations,
        cpu_mean_us: cpu_ok.then_some(cpu_s / SAMPLES as f64 * 1e6),
    }
}

fn main() {
    let cases: [(&str, OcpQp); 3] = [
        (
            "legged_24x24_n30",
            ocp_qp::testing::legged_mpc_qp(30, 3.0, 7),
        ),
        (
            "legged_24x24_n50",
            ocp_qp::testing::legged_mpc_qp(50, 3.0, 7),
        ),
        (
            "payload_12x6_n50",
            ocp_qp::testing::payload_mpc_qp(50, 5.0, 7),
        ),
    ];
    let mut fields = Vec::new();
    for (name, qp) in &cases {
        for warm in [false, true] {
            let r = run(qp, warm);
            let label = format!("{name}_{}", if warm { "warm" } else { "cold" });
            let cpu = r
                .cpu_mean_us
                .map_or("null".to_string(), |v| format!("{v:.1}"));
            println!(
                "{}  cpu mean {} µs  iterations mean {:.1} max {}  allocations {}",
                r.stats.describe(&label),
                cpu,
                r.mean_iterations,
                r.max_iterations,
                r.allocations
            );
            fields.push((
                label,
                format!(
                    "{{{},\"cpu_mean_us\":{},\"mean_iterations\":{:.2},\"max_iterations\":{},\"allocations\":{}}}",
                    r.stats.json_fields(),
                    cpu,
                    r.mean_iterations,
                    r.max_iterations,
                    r.allocations
                ),
            ));
        }
    }
    let fields: Vec<(&str, String)> = fields
        .iter()
        .map(|(k, v)| (k.as_str(), v.clone()))
        .collect();
    println!("{}", json_line("ocp", &fields));
}
