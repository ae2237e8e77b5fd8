//! The payload MPC's own QPs, solved by the structure-exploiting solver and by Clarabel (the
//! independent oracle), must agree.

mod common;

use common::{sphere_beside_the_path, start, target, team_mpc};
use global_mpc::{FlatGround, GlobalMpcSettings, Obstacle};
use nalgebra::Vector3;
use ocp_qp::{OcpSettings, OcpSolution, OcpSolver, SolveStatus, oracle};

#[test]
fn global_mpc_qps_match_clarabel() {
    let obstacles = [
        sphere_beside_the_path(),
        Obstacle::box_from_corners(Vector3::new(0.9, -3.0, 0.55), Vector3::new(1.2, 3.0, 1.5)),
        Obstacle::Bar {
            a: Vector3::new(1.0, -2.0, 0.1),
            b: Vector3::new(1.0, 2.0, 0.1),
            radius_m: 0.02,
        },
    ];
    let settings = GlobalMpcSettings {
        sqp_iterations: 3,
        ..Default::default()
    };
    let mut mpc = team_mpc(settings, &obstacles, target(3.0, 0.3));
    let mut x = start(0.35);
    let mut compared = 0;
    for i in 0..6 {
        let t = i as f64 * 0.1;
        mpc.update(t, &x, &FlatGround(0.0));
        let qp = mpc.last_qp().clone();
        let dims = qp.dims();
        let active_rows: usize = qp
            .stages
            .iter()
            .map(|s| s.lg.iter().filter(|v| v.is_finite()).count())
            .sum();
        let mut solver = OcpSolver::new(&dims, OcpSettings::default()).unwrap();
        let mut ours = OcpSolution::new(&dims);
        let info = solver.solve(&qp, &mut ours);
        let reference = oracle::solve_with_clarabel(&qp);
        assert_eq!(info.status, SolveStatus::Solved, "update {i}");
        assert!(
            matches!(reference.status, oracle::ClarabelStatus::Solved),
            "update {i}: {:?}",
            reference.status
        );
        let rel = (info.objective - reference.objective).abs() / (1.0 + reference.objective.abs());
        assert!(
            rel < 1e-6,
            "update {i}: objective {} vs Clarabel {}",
            info.objective,
            reference.objective
        );
        for k in 0..dims.len() {
            let dx = (&ours.x[k] - &reference.x[k]).amax();
            // Objectives agree to 1e-6; the force weight is small (0.01), so the optimum is flat
            // along some directions and both solvers' 1e-8 tolerances leave sub-millimetre
            // differences in the states.
            assert!(dx < 1e-3, "update {i} node {k}: |δx − δx_clarabel| = {dx}");
        }
        assert!(active_rows > 0 || i == 0, "barrier rows take part");
        compared += 1;
        x = mpc.trajectory().sample(t + 0.1).unwrap();
    }
    assert_eq!(compared, 6);
}
