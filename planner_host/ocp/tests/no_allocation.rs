//! `OcpSolver::solve` never allocates (counting global allocator, per thread).
use alloc_counter::{CountingAllocator, count_allocations};
use ocp_qp::{OcpSettings, OcpSolution, OcpSolver, SolveStatus, WarmStart};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn solve_does_not_allocate() {
    for qp in [
        ocp_qp::testing::legged_mpc_qp(6, 3.0, 1),
        ocp_qp::testing::payload_mpc_qp(12, 5.0, 1),
    ] {
        let dims = qp.dims();
        for warm_start in [WarmStart::Cold, WarmStart::Primal, WarmStart::PrimalDual] {
            let settings = OcpSettings {
                warm_start,
                ..OcpSettings::default()
            };
            let mut solver = OcpSolver::new(&dims, settings).unwrap();
            let mut sol = OcpSolution::new(&dims);
            let mut qp = qp.clone();
            for round in 0..3 {
                qp.x0[0] += 0.01;
                let (info, allocations) = count_allocations(|| {
                    let info = solver.solve(&qp, &mut sol);
                    sol.shift();
                    info
                });
                assert_eq!(
                    info.status,
                    SolveStatus::Solved,
                    "{warm_start:?} round {round}"
                );
                assert_eq!(allocations, 0, "{warm_start:?} round {round}");
            }
        }
        // The failure paths do not allocate either.
        let mut solver = OcpSolver::new(&dims, OcpSettings::default()).unwrap();
        let mut sol = OcpSolution::new(&dims);
        let mut bad = qp.clone();
        bad.stages[0].lbu[0] = 1.0;
        bad.stages[0].ubu[0] = -1.0;
        let (info, allocations) = count_allocations(|| solver.solve(&bad, &mut sol));
        assert_eq!(info.status, SolveStatus::Infeasible);
        assert_eq!(allocations, 0);
    }
}
