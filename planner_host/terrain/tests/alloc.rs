//! The per-update paths allocate nothing once their buffers exist: projection into a reused
//! foothold, the horizon plan into a reused list, gait queries into reused vectors, swing
//! evaluation.

mod common;

use alloc_counter::{CountingAllocator, count_allocations};
use common::*;
use nalgebra::Vector3;
use terrain::{
    Foothold, FootholdPlanner, FootholdSettings, GaitParams, GaitSchedule, SwingSettings,
    SwingTrajectory,
};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn planning_update_does_not_allocate() {
    let mut planner = FootholdPlanner::new(
        regions_of_map(&bar_boxes(true)),
        FootholdSettings::default(),
    )
    .unwrap();
    let schedule = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5)).unwrap();
    let hip_at = |leg: usize, t: f64| Vector3::new(-1.0 + 0.3 * t + 0.1 * leg as f64, 0.0, 0.38);
    let (v, v_des) = (Vector3::new(0.3, 0.0, 0.0), Vector3::new(0.3, 0.0, 0.0));
    let mut out = Vec::new();
    // Warm-up with the same number of touchdowns in the window (their count varies with t0).
    planner.plan_horizon(
        &schedule, 0.004, 3.0, hip_at, &v, &v_des, 0.38, 9.81, &mut out,
    );
    let (n, allocations) = count_allocations(|| {
        planner.plan_horizon(
            &schedule, 0.005, 3.0, hip_at, &v, &v_des, 0.38, 9.81, &mut out,
        )
    });
    assert!(n >= 24);
    assert_eq!(allocations, 0);

    let mut f = Foothold::empty();
    planner
        .project_into(
            0,
            &Vector3::new(0.0, 0.0, 0.0),
            &Vector3::new(0.0, 0.0, 0.38),
            &mut f,
        )
        .unwrap();
    let (_, allocations) = count_allocations(|| {
        planner.project_into(
            1,
            &Vector3::new(0.3, 0.1, 0.0),
            &Vector3::new(0.3, 0.1, 0.38),
            &mut f,
        )
    });
    assert_eq!(allocations, 0);

    let regions = planner.regions().clone();
    let settings = SwingSettings::default();
    let (a, b) = (Vector3::new(-1.7, 0.1, 0.0), Vector3::new(-1.2, 0.1, 0.0));
    let (swing, allocations) =
        count_allocations(|| SwingTrajectory::plan(a, b, 0.0, 0.25, &regions, &settings));
    assert!(swing.is_ok());
    assert_eq!(allocations, 0);

    let mut flags = Vec::with_capacity(600);
    let mut swings = Vec::with_capacity(16);
    let swing = SwingTrajectory::new(
        Vector3::zeros(),
        Vector3::new(0.3, 0.0, 0.0),
        0.0,
        0.25,
        0.08,
    )
    .unwrap();
    let (_, allocations) = count_allocations(|| {
        schedule.sample(0.0, 0.005, 600, &mut flags);
        schedule.swing_phases(2, 0.0, 3.0, &mut swings);
        (0..100)
            .map(|k| swing.position(k as f64 * 0.0025).z + swing.acceleration(0.1).x)
            .sum::<f64>()
    });
    assert_eq!(allocations, 0);
}
