//! Latency of one global-MPC update (one SQP real-time iteration) at the paper's 5 s horizon
//! (50 nodes of 0.1 s), in the course's situation: a block over half the path, a low wall and a
//! bar ahead, the team moving. Prints p50/p99/max of wall time, the mean on-CPU time per update
//! (the machine may be shared: wall time includes preemption) and ends with one JSON line.
//!
//! Options for tuning the QP settings: `--mu0 X`, `--floor X` (warm-start floor of slacks and
//! multipliers), `--tol X` (all three tolerances), `--cold` (no warm start), `--update-only`
//! (skip the cold QP re-solve, e.g. to profile the update alone).

use std::time::Instant;

use global_mpc::nalgebra::{UnitQuaternion, Vector2, Vector3};
use global_mpc::{
    FlatGround, GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle, PayloadInertia, PayloadState,
    Target, TeamGeometry,
};
use tools::{LatencyStats, json_line};

/// CPU time of the calling thread, ns (Linux `/proc/thread-self/schedstat`, first field).
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

fn main() {
    let mut settings = GlobalMpcSettings::default();
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let update_only = args.iter().any(|a| a == "--update-only");
    args.retain(|a| a != "--update-only");
    // Irrefutable when `global_mpc` is built without its `clarabel` backend.
    #[allow(irrefutable_let_patterns)]
    if let global_mpc::QpBackend::Ocp(qp) = &mut settings.backend {
        let mut i = 0;
        while i < args.len() {
            let value = || -> f64 {
                match args.get(i + 1).and_then(|v| v.parse().ok()) {
                    Some(v) => v,
                    None => {
                        eprintln!("bench_global_mpc: {} needs a number", args[i]);
                        std::process::exit(2);
                    }
                }
            };
            match args[i].as_str() {
                "--mu0" => qp.mu0 = value(),
                "--floor" => qp.warm_start_floor = value(),
                "--tol" => {
                    let t = value();
                    (qp.tol_dual, qp.tol_primal, qp.tol_comp) = (t, t, t);
                }
                "--cold" => {
                    qp.warm_start = ocp_qp::WarmStart::Cold;
                    i += 1;
                    continue;
                }
                other => {
                    eprintln!("bench_global_mpc: unknown option {other}");
                    std::process::exit(2);
                }
            }
            i += 2;
        }
        println!(
            "QP settings: mu0 {}, warm start {:?} (floor {}), tolerance {}",
            qp.mu0, qp.warm_start, qp.warm_start_floor, qp.tol_dual
        );
    }
    let nodes = settings.horizon_nodes;
    let obstacles = [
        Obstacle::box_from_corners(Vector3::new(1.5, 0.0, 0.0), Vector3::new(3.5, 2.0, 1.5)),
        Obstacle::box_from_corners(Vector3::new(5.0, -3.0, 0.55), Vector3::new(5.3, 3.0, 1.5)),
        Obstacle::Bar {
            a: Vector3::new(7.0, -2.0, 0.2),
            b: Vector3::new(7.0, 2.0, 0.2),
            radius_m: 0.03,
        },
        Obstacle::Sphere {
            center: Vector3::new(9.0, 1.0, 0.4),
            radius_m: 0.3,
        },
    ];
    let mut mpc = match GlobalMpc::new(
        settings,
        PayloadInertia::rod_with_point_payload(5.0, 1.0, 2.0),
        TeamGeometry::symmetric(1.0, 0.0),
        &obstacles,
    ) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("bench_global_mpc: {e}");
            std::process::exit(1);
        }
    };
    mpc.set_target(Target {
        position_xy: Vector2::new(10.0, 0.0),
        yaw_rad: 0.0,
    });
    let terrain = FlatGround(0.0);
    let mut x = PayloadState::at_rest(Vector3::new(0.0, -0.6, 0.30), UnitQuaternion::identity());
    let dt = 0.01; // the paper's 100 Hz
    let (warmup, samples) = (20, 300);
    let mut latencies = Vec::with_capacity(samples);
    let mut cpu_us = Vec::with_capacity(samples);
    let mut failures = 0usize;
    let mut ipm_iterations = 0usize;
    let mut max_ipm_iterations = 0usize;
    // The QP alone, re-solved cold from the plan's last QP (the update's own warm start is not
    // reproduced here), for scale against the update's time.
    let mut qp_latencies = Vec::with_capacity(samples);
    let dims = mpc.last_qp().dims();
    let qp_settings = match mpc.settings().backend {
        global_mpc::QpBackend::Ocp(s) => ocp_qp::OcpSettings {
            warm_start: ocp_qp::WarmStart::Cold,
            ..s
        },
        #[allow(unreachable_patterns)]
        // `Clarabel` exists only with global_mpc's `clarabel` feature.
        _ => ocp_qp::OcpSettings::default(),
    };
    let mut solver = match ocp_qp::OcpSolver::new(&dims, qp_settings) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("bench_global_mpc: {e}");
            std::process::exit(1);
        }
    };
    let mut solution = ocp_qp::OcpSolution::new(&dims);
    for i in 0..warmup + samples {
        let t = i as f64 * dt;
        let cpu0 = thread_cpu_ns();
        let start = Instant::now();
        let report = mpc.update(t, &x, &terrain);
        let elapsed_us = start.elapsed().as_secs_f64() * 1e6;
        let cpu1 = thread_cpu_ns();
        if !matches!(
            report.status,
            MpcStatus::Solved | MpcStatus::ConstraintViolation
        ) {
            failures += 1;
        }
        if i >= warmup {
            latencies.push(elapsed_us);
            if let (Some(a), Some(b)) = (cpu0, cpu1) {
                cpu_us.push(b.saturating_sub(a) as f64 * 1e-3);
            }
            ipm_iterations += report.qp_iterations;
            max_ipm_iterations = max_ipm_iterations.max(report.qp_iterations);
            if !update_only {
                let qp = mpc.last_qp();
                let start = Instant::now();
                let _ = solver.solve(qp, &mut solution);
                qp_latencies.push(start.elapsed().as_secs_f64() * 1e6);
            }
        }
        x = mpc.trajectory().sample(t + dt).unwrap_or(x);
    }
    let stats = LatencyStats::from_samples_us(&mut latencies);
    let qp_stats =
        (!qp_latencies.is_empty()).then(|| LatencyStats::from_samples_us(&mut qp_latencies));
    let mean_ipm = ipm_iterations as f64 / samples as f64;
    let cpu_mean = cpu_us.iter().sum::<f64>() / cpu_us.len().max(1) as f64;
    println!("{}", stats.describe("global_mpc update (1 SQP it)"));
    // schedstat advances at context switches and ticks, so single deltas are coarse; the mean
    // over all samples is what it measures well.
    println!("on-CPU mean per update: {cpu_mean:.1} µs");
    if let Some(q) = &qp_stats {
        println!("{}", q.describe("cold QP re-solve (for scale)"));
    }
    println!("interior-point iterations per update: mean {mean_ipm:.1}, max {max_ipm_iterations}");
    println!("horizon {nodes} nodes, 4 obstacles, {failures} non-solved updates, backend ocp_qp");
    println!(
        "{}",
        json_line(
            "bench_global_mpc",
            &[
                ("update", format!("{{{}}}", stats.json_fields())),
                ("update_cpu_mean_us", format!("{cpu_mean:.1}")),
                (
                    "qp_cold_resolve",
                    qp_stats
                        .as_ref()
                        .map_or("null".into(), |q| format!("{{{}}}", q.json_fields())),
                ),
                ("mean_ipm_iterations", format!("{mean_ipm:.2}")),
                ("max_ipm_iterations", max_ipm_iterations.to_string()),
                ("nodes", nodes.to_string()),
                ("failures", failures.to_string()),
                ("backend", "\"ocp_qp\"".into()),
                ("target_p99_us", "2000".into()),
            ],
        )
    );
}
