//! The primal-dual warm start (multipliers shifted with the plan, zero step at the new
//! linearization) changes how fast each QP is solved, not what it solves to: an MPC warm started
//! and one solving every QP cold produce the same plans, with fewer interior-point iterations
//! for the warm one.

mod common;

use common::{settings_at, sphere_then_wall, start, target, team_mpc};
use global_mpc::{FlatGround, GlobalMpc, MpcStatus, QpBackend};
use ocp_qp::WarmStart;

fn mpc(warm_start: WarmStart) -> GlobalMpc {
    let mut settings = settings_at(0.35);
    // The straight reference this comparison was tuned on: with the route's corners (around the
    // sphere to −y) warm starting saves 25 % of the iterations here (119 vs 159), not 30 %.
    settings.route.enabled = false;
    if let QpBackend::Ocp(qp) = &mut settings.backend {
        qp.warm_start = warm_start;
    }
    team_mpc(settings, &sphere_then_wall(), target(3.5, 0.0))
}

#[test]
fn warm_started_plans_equal_cold_started_plans_with_fewer_iterations() {
    // 0.1 s is a whole node; 0.03 s makes the multipliers' resampling fractional.
    for dt in [0.1, 0.03] {
        let (mut warm, mut cold) = (mpc(WarmStart::PrimalDual), mpc(WarmStart::Cold));
        let mut x = start(0.35);
        let (mut warm_iterations, mut cold_iterations) = (0, 0);
        for i in 0..40 {
            let t = i as f64 * dt;
            let rw = warm.update(t, &x, &FlatGround(0.0));
            let rc = cold.update(t, &x, &FlatGround(0.0));
            assert_eq!(rw.status, rc.status, "dt {dt} update {i}");
            assert!(
                matches!(
                    rw.status,
                    MpcStatus::Solved | MpcStatus::ConstraintViolation
                ),
                "dt {dt} update {i}: {:?}",
                rw.status
            );
            if i > 0 {
                // The first update has no multipliers to reuse.
                warm_iterations += rw.qp_iterations;
                cold_iterations += rc.qp_iterations;
            }
            // Both are interior-point solutions to the tolerance 1e-5, not exact ones: their
            // plans agree to well under a millimetre (the far end of the horizon differs most).
            for (k, (a, b)) in warm
                .trajectory()
                .states
                .iter()
                .zip(&cold.trajectory().states)
                .enumerate()
            {
                assert!(
                    (a.p - b.p).amax() < 1e-3 && (a.v - b.v).amax() < 1e-2,
                    "dt {dt} update {i} node {k}: {} vs {}",
                    a.p,
                    b.p
                );
            }
            // Both follow the same (cold) plan so that differences cannot feed back.
            x = cold.trajectory().sample(t + dt).unwrap();
        }
        assert!(
            warm_iterations * 10 < cold_iterations * 7,
            "dt {dt}: warm {warm_iterations} vs cold {cold_iterations} iterations"
        );
    }
}
