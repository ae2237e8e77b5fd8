//! Latency of one global-MPC update (one SQP real-time iteration) at the paper's 5 s horizon
//! (50 nodes of 0.1 s), in the course's situation: a block over half the path, a low wall and a
//! bar ahead, the team moving. Prints p50/p99/max and ends with one JSON line.

use std::time::Instant;

use global_mpc::nalgebra::{UnitQuaternion, Vector2, Vector3};
use global_mpc::{
    FlatGround, GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle, PayloadInertia, PayloadState,
    Target, TeamGeometry,
};
use tools::{LatencyStats, json_line};

fn main() {
    let settings = GlobalMpcSettings::default();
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
    let mut failures = 0usize;
    let mut ipm_iterations = 0usize;
    // The QP alone, re-solved from the plan's last QP, to split the update's time into solver and
    // linearization/assembly/checks.
    let mut qp_latencies = Vec::with_capacity(samples);
    let dims = mpc.last_qp().dims();
    let qp_settings = match mpc.settings().backend {
        global_mpc::QpBackend::Ocp(s) => s,
        global_mpc::QpBackend::Clarabel => ocp_qp::OcpSettings::default(),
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
        let start = Instant::now();
        let report = mpc.update(t, &x, &terrain);
        let elapsed_us = start.elapsed().as_secs_f64() * 1e6;
        if !matches!(
            report.status,
            MpcStatus::Solved | MpcStatus::ConstraintViolation
        ) {
            failures += 1;
        }
        if i >= warmup {
            latencies.push(elapsed_us);
            ipm_iterations += report.qp_iterations;
            let qp = mpc.last_qp();
            let start = Instant::now();
            let _ = solver.solve(qp, &mut solution);
            qp_latencies.push(start.elapsed().as_secs_f64() * 1e6);
        }
        x = mpc.trajectory().sample(t + dt).unwrap_or(x);
    }
    let stats = LatencyStats::from_samples_us(&mut latencies);
    let qp_stats = LatencyStats::from_samples_us(&mut qp_latencies);
    let mean_ipm = ipm_iterations as f64 / samples as f64;
    println!("{}", stats.describe("global_mpc update (1 SQP it)"));
    println!("{}", qp_stats.describe("  of which the QP solve"));
    println!("mean interior-point iterations per update: {mean_ipm:.1}");
    println!("horizon {nodes} nodes, 4 obstacles, {failures} non-solved updates, backend ocp_qp");
    println!(
        "{}",
        json_line(
            "bench_global_mpc",
            &[
                ("update", format!("{{{}}}", stats.json_fields())),
                ("qp_solve", format!("{{{}}}", qp_stats.json_fields())),
                ("mean_ipm_iterations", format!("{mean_ipm:.2}")),
                ("nodes", nodes.to_string()),
                ("failures", failures.to_string()),
                ("backend", "\"ocp_qp\"".into()),
                ("target_p99_us", "2000".into()),
            ],
        )
    );
}
