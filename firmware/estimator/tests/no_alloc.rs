//! The 800 Hz update never touches the heap: the 18 × 18 covariance, the 28-row correction and
//! its Cholesky solve live on inline storage. Counted by a global allocator over many ticks of a
//! moving base, swing trust, dropped height rows and refused input.

mod common;

use alloc_counter::{CountingAllocator, count_allocations};
use common::{DT, Synthetic};
use nalgebra::Vector3;
use state_estimator::{EstimatorSettings, EstimatorStatus, StateEstimator, scheduled_trust};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn fifty_thousand_updates_allocate_nothing() {
    let mut robot = Synthetic::go1_standing(0.30, 0.1);
    robot.accel_std = 0.05;
    robot.q_std = 1e-3;
    robot.dq_std = 0.02;
    robot.velocity = Vector3::new(0.05, 0.0, 0.0);
    robot.solve_legs();
    // Recorded samples (the synthetic robot itself allocates nothing, but keep it out of the count).
    let mut samples = Vec::with_capacity(400);
    for _ in 0..400 {
        robot.advance(DT);
        samples.push(robot.state());
    }
    let mut bad = samples[10];
    bad.imu.accelerometer[0] = f32::NAN;
    let mut est = StateEstimator::new(&robot.model, EstimatorSettings::default()).unwrap();
    let (ok, allocations) = count_allocations(|| {
        let mut ok = 0usize;
        for k in 0..50_000usize {
            let phase = (k % 400) as f64 / 400.0;
            let trust = [
                scheduled_trust(Some(phase)),
                1.0,
                scheduled_trust(Some(1.0 - phase)),
                1.0,
            ];
            let terrain = if k % 2 == 0 {
                [Some(0.0); 4]
            } else {
                [None, Some(0.0), None, Some(0.0)]
            };
            let sample = if k % 1000 == 999 {
                &bad
            } else {
                &samples[k % 400]
            };
            ok += (est.update(sample, trust, terrain, DT) == EstimatorStatus::Ok) as usize;
            core::hint::black_box((est.q(), est.v(), est.foot_positions()));
        }
        ok
    });
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in 50,000 updates"
    );
    // The count covered the real path (prediction and correction), not refusals.
    assert!(ok > 49_000, "only {ok} updates ran the filter");
}
