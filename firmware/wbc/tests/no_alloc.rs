//! The tick never touches the heap: 100,000 ticks on recorded closed-loop states (stand, push,
//! swing, adaptation on, both QPs every tick), counted by a global allocator.

mod common;

use alloc_counter::{CountingAllocator, count_allocations};
use common::scenario::{DT, Scenario};
use mra_wbc::{MraWbc, WbcSettings, WbcStatus};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn hundred_thousand_ticks_allocate_nothing() {
    let mut s = Scenario::new(true, WbcSettings::default(), 99);
    s.disturbance_n = 15.0;
    s.plan_front_right_swing((0.5, 0.9));
    let mut states = Vec::with_capacity(1000);
    for _ in 0..1000 {
        states.push((s.plant.q, s.plant.v, s.reference));
        s.step();
    }
    let (nominal, _) = common::scenario::payload_models();
    let mut wbc = MraWbc::new(&nominal, WbcSettings::default()).unwrap();
    let (solved, allocations) = count_allocations(|| {
        let mut solved = 0usize;
        for k in 0..100_000 {
            let (q, v, r) = &states[k % states.len()];
            let out = wbc.tick(q, v, r, DT);
            solved += matches!(
                out.diagnostics.status,
                WbcStatus::Ok | WbcStatus::ClfRelaxed
            ) as usize;
        }
        solved
    });
    assert_eq!(
        allocations, 0,
        "the tick allocated {allocations} times in 100,000 ticks"
    );
    // The run exercised the real path, not the early-out of a failure.
    assert!(solved > 99_000, "only {solved} ticks solved");
}
