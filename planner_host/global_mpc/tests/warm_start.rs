//! The primal-dual warm start (multipliers shifted with the plan, zero step at the new
//! linearization) changes how fast each QP is solved, not what it solves to: an MPC warm started
//! and one solving every QP cold produce the same plans, with fewer interior-point iterations
//! for the warm one.

use global_mpc::{
    FlatGround, GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle, PayloadInertia, PayloadState,
    QpBackend, Target, TeamGeometry,
};
use nalgebra::{UnitQuaternion, Vector2, Vector3};
use ocp_qp::WarmStart;

fn mpc(warm_start: WarmStart) -> GlobalMpc {
    let mut settings = GlobalMpcSettings::default();
    settings.reference.nominal_height_m = 0.35;
    if let QpBackend::Ocp(qp) = &mut settings.backend {
        qp.warm_start = warm_start;
    }
    let obstacles = [
        Obstacle::Sphere {
            center: Vector3::new(1.3, 0.8, 0.35),
            radius_m: 0.6,
        },
        Obstacle::box_from_corners(Vector3::new(2.4, -3.0, 0.55), Vector3::new(2.7, 3.0, 1.5)),
    ];
    let mut mpc = GlobalMpc::new(
        settings,
        PayloadInertia::rod_with_point_payload(5.0, 1.0, 2.0),
        TeamGeometry::symmetric(1.0, 0.0),
        &obstacles,
    )
    .unwrap();
    mpc.set_target(Target {
        position_xy: Vector2::new(3.5, 0.0),
        yaw_rad: 0.0,
    });
    mpc
}

#[test]
fn warm_started_plans_equal_cold_started_plans_with_fewer_iterations() {
    // 0.1 s is a whole node; 0.03 s makes the multipliers' resampling fractional.
    for dt in [0.1, 0.03] {
        let (mut warm, mut cold) = (mpc(WarmStart::PrimalDual), mpc(WarmStart::Cold));
        let mut x = PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.35), UnitQuaternion::identity());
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
