//! A real-time update that finds nothing to report does not touch the heap (counting global
//! allocator, per thread): every buffer, the QP's warm start included, is sized at construction.

use alloc_counter::{CountingAllocator, count_allocations};
use global_mpc::{
    FlatGround, GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle, PayloadInertia, PayloadState,
    Target, TeamGeometry,
};
use nalgebra::{UnitQuaternion, Vector2, Vector3};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn update_does_not_allocate() {
    let mut settings = GlobalMpcSettings::default();
    settings.reference.nominal_height_m = 0.35;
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
    let mut x = PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.35), UnitQuaternion::identity());
    let dt = 0.05;
    for i in 0..20 {
        let t = i as f64 * dt;
        let (report, allocations) = count_allocations(|| mpc.update(t, &x, &FlatGround(0.0)));
        assert_eq!(report.status, MpcStatus::Solved, "update {i}: {report:?}");
        // The first update grows the per-obstacle face choice once.
        if i > 0 {
            assert_eq!(allocations, 0, "update {i} allocated");
        }
        x = mpc.trajectory().sample(t + dt).unwrap();
    }
}
