//! A real-time update that finds nothing to report does not touch the heap (counting global
//! allocator, per thread): every buffer, the QP's warm start included, is sized at construction,
//! and the route's grid by the first plan (with room for re-plans from off its box).

mod common;

use alloc_counter::{CountingAllocator, count_allocations};
use common::{settings_at, sphere_then_wall, start, target, team_mpc};
use global_mpc::{FlatGround, MpcStatus};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn update_does_not_allocate() {
    let mut mpc = team_mpc(settings_at(0.35), &sphere_then_wall(), target(3.5, 0.0));
    let mut x = start(0.35);
    let dt = 0.05;
    // 120 updates: the route is re-planned at updates 50 and 100 (replan_every_updates).
    for i in 0..120 {
        let t = i as f64 * dt;
        let (report, allocations) = count_allocations(|| mpc.update(t, &x, &FlatGround(0.0)));
        assert_eq!(report.status, MpcStatus::Solved, "update {i}: {report:?}");
        // The first update grows the per-obstacle face choice and plans the first route.
        if i > 0 {
            assert_eq!(allocations, 0, "update {i} allocated");
        }
        x = mpc.trajectory().sample(t + dt).unwrap();
    }
}
