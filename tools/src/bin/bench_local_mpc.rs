//! Latency of one local-MPC update (one SQP real-time iteration: shift, linearize, one QP on the
//! OCP solver) at the paper's 3 s horizon, for a Go1 trotting at 0.3 m/s on the paper's stepping
//! stones, closed loop on the MPC's own prediction model; then how it scales with the number of
//! shooting intervals N. The footstep planning (terrain footholds and swing paths) is timed
//! separately: it runs once per update too, but it is the terrain crate's cost.
//!
//! Knobs for experiments (environment): `LOCAL_MPC_WARM=cold|primal|pd` (QP warm start),
//! `LOCAL_MPC_MU0=<f64>` (initial barrier), `LOCAL_MPC_TOL=<f64>` (all three QP tolerances),
//! `LOCAL_MPC_NO_SCALING=1` (skip the N sweep).

use std::time::Instant;

use local_mpc::fixtures::Harness;
use local_mpc::nalgebra::Vector3;
use local_mpc::{LocalMpcSettings, UpdateStatus};
use terrain::SafeRegions;
use tools::{LatencyStats, json_line};

const SPEED_M_S: f64 = 0.3;

struct Run {
    update_us: Vec<f64>,
    update_cpu_us: Vec<f64>,
    build_us: Vec<f64>,
    solve_us: Vec<f64>,
    footsteps_us: Vec<f64>,
    qp_iterations: Vec<f64>,
    /// Largest multiple-shooting gap of each update's linearization point (mixed units: m,
    /// rad, m/s, rad/s): how far the shifted previous plan is from being dynamically consistent.
    defects: Vec<f64>,
    failures: usize,
    n: usize,
}

fn regions() -> SafeRegions {
    let bars = terrain::scenarios::SteppingBars::paper(-0.45, 12, -1.0, 1.0);
    SafeRegions::from_boxes(&bars.boxes((-1.5, 8.0, -1.0, 1.0)), 0.03)
        .expect("stepping-stone regions")
}

/// Runs `updates` closed-loop updates (after `warmup` untimed ones) with `intervals` nodes.
fn run(intervals: usize, warmup: usize, updates: usize) -> Run {
    // Same fine start as the default grid; N only changes how finely the rest is cut.
    let mut settings = LocalMpcSettings {
        intervals,
        ..LocalMpcSettings::default()
    };
    if let Ok(w) = std::env::var("LOCAL_MPC_WARM") {
        settings.solver.warm_start = match w.as_str() {
            "primal" => ocp_qp::WarmStart::Primal,
            "pd" => ocp_qp::WarmStart::PrimalDual,
            _ => ocp_qp::WarmStart::Cold,
        };
    }
    if let Ok(t) = std::env::var("LOCAL_MPC_TOL") {
        let tol: f64 = t.parse().expect("tolerance");
        settings.solver.tol_dual = tol;
        settings.solver.tol_primal = tol;
        settings.solver.tol_comp = tol;
    }
    if let Ok(m) = std::env::var("LOCAL_MPC_MU0") {
        settings.solver.mu0 = m.parse().expect("mu0");
    }
    // The tests' closed loop (`local_mpc::fixtures`), from x = -0.05 m on the stepping stones.
    let mut h = Harness::new(
        regions(),
        -0.05,
        0.0,
        Vector3::new(SPEED_M_S, 0.0, 0.0),
        settings,
    );
    let mut out = Run {
        update_us: Vec::new(),
        update_cpu_us: Vec::new(),
        build_us: Vec::new(),
        solve_us: Vec::new(),
        footsteps_us: Vec::new(),
        qp_iterations: Vec::new(),
        defects: Vec::new(),
        failures: 0,
        n: intervals,
    };
    for i in 0..warmup + updates {
        let feet = h.feet(&h.x.clone());
        let t_fs = Instant::now();
        let contacts = h.plan_contacts_from(&feet);
        let fs_us = t_fs.elapsed().as_secs_f64() * 1e6;
        let cpu0 = thread_cpu_ns();
        let t_up = Instant::now();
        let info = h.update_with(contacts);
        let up_us = t_up.elapsed().as_secs_f64() * 1e6;
        let cpu_us = match (cpu0, thread_cpu_ns()) {
            (Some(a), Some(b)) => Some(b.saturating_sub(a) as f64 * 1e-3),
            _ => None,
        };
        if info.status != UpdateStatus::Solved {
            out.failures += 1;
        }
        if i >= warmup {
            out.update_us.push(up_us);
            if let Some(c) = cpu_us {
                out.update_cpu_us.push(c);
            }
            out.build_us.push(info.build_s * 1e6);
            out.solve_us.push(info.solve_s * 1e6);
            out.footsteps_us.push(fs_us);
            out.qp_iterations
                .push(info.qp.map_or(0.0, |q| q.iterations as f64));
            out.defects.push(info.defect_inf_norm);
        }
        // Advance the prediction model by the first interval of the (latest) plan.
        if h.mpc.plan().is_some() {
            h.advance();
        }
    }
    out
}

/// CPU time of the calling thread, ns (Linux `/proc/thread-self/schedstat`, first field). The
/// machine is shared, so wall time includes preemption; on-CPU time is the load-robust figure.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn main() {
    let default_n = LocalMpcSettings::default().intervals;
    println!(
        "bench_local_mpc: Go1, trot 0.3 m/s on stepping stones, 3 s horizon, one SQP-RTI iteration per update"
    );

    let mut main_run = run(default_n, 10, 300);
    let update = LatencyStats::from_samples_us(&mut main_run.update_us);
    let update_cpu = (!main_run.update_cpu_us.is_empty())
        .then(|| LatencyStats::from_samples_us(&mut main_run.update_cpu_us));
    let build = LatencyStats::from_samples_us(&mut main_run.build_us);
    let solve = LatencyStats::from_samples_us(&mut main_run.solve_us);
    let footsteps = LatencyStats::from_samples_us(&mut main_run.footsteps_us);
    println!("{}", update.describe(&format!("update N={default_n}")));
    if let Some(c) = &update_cpu {
        // The kernel's accounting here is tick-quantized, so only the mean is meaningful.
        println!(
            "update N={default_n} on-CPU mean {:>9.3} µs (thread CPU time; preemption excluded)",
            c.mean_us
        );
    }
    println!("{}", build.describe("  shift+linearize+QP write"));
    println!("{}", solve.describe("  QP solve (ocp_qp)"));
    println!("{}", footsteps.describe("footstep plan (terrain)"));
    println!(
        "  mean QP iterations {:.1}, failed updates {}, mean largest shooting gap {:.3}",
        mean(&main_run.qp_iterations),
        main_run.failures,
        mean(&main_run.defects)
    );

    let mut scaling = Vec::new();
    let sizes: &[usize] = if std::env::var("LOCAL_MPC_NO_SCALING").is_ok() {
        &[]
    } else {
        &[12, 18, 24, 32, 48, 64]
    };
    for &n in sizes {
        let mut r = run(n, 5, 100);
        let iters = mean(&r.qp_iterations);
        let defect = mean(&r.defects);
        let s = LatencyStats::from_samples_us(&mut r.update_us);
        let cpu_mean = if r.update_cpu_us.is_empty() {
            f64::NAN
        } else {
            mean(&r.update_cpu_us)
        };
        let sv = LatencyStats::from_samples_us(&mut r.solve_us);
        println!(
            "{}  (on-CPU mean {:.0} µs, solve p50 {:.0} µs, {:.1} IPM iterations, {} failed, mean gap {:.3})",
            s.describe(&format!("update N={}", r.n)),
            cpu_mean,
            sv.p50_us,
            iters,
            r.failures,
            defect
        );
        scaling.push(format!(
            "{{\"n\":{},\"p50_us\":{:.1},\"p99_us\":{:.1},\"max_us\":{:.1},\"cpu_mean_us\":{},\"solve_p50_us\":{:.1},\"qp_iterations\":{:.2},\"failures\":{},\"mean_defect\":{:.4}}}",
            r.n, s.p50_us, s.p99_us, s.max_us,
            if cpu_mean.is_finite() { format!("{cpu_mean:.1}") } else { "null".to_string() },
            sv.p50_us, iters, r.failures, defect
        ));
    }

    println!(
        "{}",
        json_line(
            "bench_local_mpc",
            &[
                ("intervals", default_n.to_string()),
                ("horizon_s", "3.0".to_string()),
                ("update", format!("{{{}}}", update.json_fields())),
                (
                    "update_cpu_mean_us",
                    update_cpu.map_or("null".to_string(), |c| format!("{:.1}", c.mean_us)),
                ),
                ("build", format!("{{{}}}", build.json_fields())),
                ("solve", format!("{{{}}}", solve.json_fields())),
                ("footsteps", format!("{{{}}}", footsteps.json_fields())),
                (
                    "mean_qp_iterations",
                    format!("{:.2}", mean(&main_run.qp_iterations))
                ),
                ("failed_updates", main_run.failures.to_string()),
                ("mean_defect", format!("{:.4}", mean(&main_run.defects))),
                ("target_p99_us", "5000".to_string()),
                ("scaling", format!("[{}]", scaling.join(","))),
            ],
        )
    );
}
