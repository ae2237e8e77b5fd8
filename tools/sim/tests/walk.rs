//! Walking in MuJoCo under the whole loop below the global MPC (issue 15): footholds and the
//! local MPC on a thread of their own → MRA-WBC → safety layer → simulated motors, in lockstep.

use sim::walk::{RouteSegment, WalkConfig, run_walk};

/// Test 4a: one Go1 trots in place for 20 s without falling, its base within 5 cm of the start.
#[test]
fn walk_go1_trots_in_place() {
    let config = WalkConfig::go1_trot(vec![RouteSegment::hold(20.0)], 20.0);
    let start = std::time::Instant::now();
    let report = run_walk(&config).unwrap();
    println!(
        "walk_go1_trots_in_place ({:.1} s wall): {}",
        start.elapsed().as_secs_f64(),
        report.to_json()
    );
    assert!(report.duration_s >= 20.0 - 1e-6);
    assert!(!report.fell, "{report:?}");
    assert_eq!(report.non_foot_contact_ticks, 0, "{report:?}");
    assert!(report.min_base_height_m > config.fall_height_m);
    assert!(report.max_position_error_m <= 0.05, "drift {report:?}");
    assert!(report.touchdowns > 100, "it must really trot: {report:?}");
    assert_eq!(report.mpc_failures, 0, "{report:?}");
    assert_eq!(report.controller.degraded_wbc_ticks, 0, "{report:?}");
    assert_eq!(report.safety_faults, 0, "{report:?}");
}

/// The planner runs on its own thread, yet a fixed seed gives the same run twice: the
/// controller always waits for exactly the plan that is due.
#[test]
fn walk_loop_with_a_fixed_seed_gives_identical_metrics_twice() {
    let config = WalkConfig::go1_trot(vec![RouteSegment::hold(1.5)], 1.5);
    let a = run_walk(&config).unwrap();
    let b = run_walk(&config).unwrap();
    println!("{}", a.to_json());
    assert!(a.touchdowns > 0 && a.mpc_updates > 0);
    assert_eq!(a, b);
}
