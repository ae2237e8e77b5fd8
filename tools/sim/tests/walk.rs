//! Walking in MuJoCo under the whole loop below the global MPC (issue 15): footholds and the
//! local MPC on a thread of their own → MRA-WBC → safety layer → simulated motors, in lockstep,
//! the WBC on the firmware's state estimator fed by noisy, late sensors.

use sim::walk::{
    RouteSegment, StateSourceKind, TeamWalkConfig, TeamWalkReport, WalkConfig, WalkReport,
    WalkTerrain, run_team_walk, run_walk,
};

/// The estimator targets (while trotting at 0.3 m/s): base velocity RMSE ≤ 0.05 m/s,
/// height error ≤ 1 cm, horizontal drift ≤ 5 % of the distance walked.
fn assert_estimator_targets(report: &WalkReport) {
    assert_eq!(report.controller.missed_estimates, 0, "{report:?}");
    assert!(report.estimator_velocity_rmse_m_s <= 0.05, "{report:?}");
    assert!(report.estimator_height_error_max_m <= 0.01, "{report:?}");
    assert!(report.estimator_drift_fraction() <= 0.05, "{report:?}");
}

/// Test 4a on ground truth, behind the switch: one Go1 trots in place for 20 s without falling,
/// its base within 5 cm of the start (the estimator-fed run is
/// [`walk_go1_trots_in_place_on_the_estimator`]).
#[test]
fn walk_go1_trots_in_place() {
    let mut config = WalkConfig::go1_trot(vec![RouteSegment::hold(20.0)], 20.0);
    config.state_source = StateSourceKind::GroundTruth;
    let report = trot_in_place(&config, "walk_go1_trots_in_place");
    assert_eq!(
        report.estimator_drift_max_m, 0.0,
        "ground truth: {report:?}"
    );
}

/// Test 4a as the issue asks it, on the estimator (the default source) fed by Unitree-like
/// sensor noise and 2.5 ms latency, with the estimator's own targets. (Before the controllers'
/// model had the rotors' armature, the Go1 fell here after 3.3 s.)
#[test]
fn walk_go1_trots_in_place_on_the_estimator() {
    let config = WalkConfig::go1_trot(vec![RouteSegment::hold(20.0)], 20.0);
    let report = trot_in_place(&config, "walk_go1_trots_in_place_on_the_estimator");
    assert_estimator_targets(&report);
}

/// Runs a 20 s trot in place and asserts test 4a's metrics.
fn trot_in_place(config: &WalkConfig, name: &str) -> WalkReport {
    let start = std::time::Instant::now();
    let report = run_walk(config).unwrap();
    println!(
        "{name} ({:.1} s wall): {}",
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
    report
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

/// The WBC runs on the estimator by default (its estimate differs from MuJoCo's state by
/// sensor noise and latency) and on ground truth only behind the switch (then exactly).
#[test]
fn walk_runs_on_the_estimator_by_default_and_on_ground_truth_behind_the_switch() {
    let mut config = WalkConfig::go1_trot(vec![RouteSegment::hold(1.0)], 1.0);
    assert!(matches!(config.state_source, StateSourceKind::Estimator(_)));
    let estimated = run_walk(&config).unwrap();
    config.state_source = StateSourceKind::GroundTruth;
    let truth = run_walk(&config).unwrap();
    println!("estimator: {}", estimated.to_json());
    println!("ground truth: {}", truth.to_json());
    assert!(!estimated.fell && !truth.fell);
    assert!(
        estimated.estimator_velocity_rmse_m_s > 1e-3,
        "{estimated:?}"
    );
    assert!(
        estimated.estimator_height_error_max_m > 1e-5,
        "{estimated:?}"
    );
    assert!(estimated.estimator_drift_max_m > 0.0, "{estimated:?}");
    assert_eq!(truth.estimator_velocity_rmse_m_s, 0.0, "{truth:?}");
    assert_eq!(truth.estimator_height_error_max_m, 0.0, "{truth:?}");
    assert_eq!(truth.estimator_drift_max_m, 0.0, "{truth:?}");
    assert_estimator_targets(&estimated);
}

/// Test 4b: one Go1 walks 4 m forward at 0.3 m/s, turns 90° on the spot, walks 2 m sideways,
/// on its state estimator: velocity and yaw tracked, no fall, no failed MPC update, no
/// degraded WBC tick, and the estimator within its targets.
#[test]
fn walk_go1_forward_turn_and_sideways_on_the_estimator() {
    let route = sim::walk::route::forward_turn_sideways();
    let duration = route.iter().map(|s| s.duration_s).sum();
    let config = WalkConfig::go1_trot(route, duration);
    let start = std::time::Instant::now();
    let report = run_walk(&config).unwrap();
    println!(
        "walk_go1_forward_turn_and_sideways_on_the_estimator ({:.1} s wall): {}",
        start.elapsed().as_secs_f64(),
        report.to_json()
    );
    // Whole ticks: the run ends within one tick (1.25 ms) of the route's end.
    assert!(report.duration_s >= duration - 1.25e-3);
    assert!(!report.fell, "{report:?}");
    assert_eq!(report.non_foot_contact_ticks, 0, "{report:?}");
    // It really walked the route: 4 m + 2 m.
    assert!(report.distance_walked_m > 5.5, "{report:?}");
    assert!(report.final_position_error_m <= 0.1, "{report:?}");
    assert!(report.velocity_rmse_period_mean_m_s <= 0.05, "{report:?}");
    assert!(report.max_yaw_error_rad.to_degrees() <= 5.0, "{report:?}");
    assert_eq!(report.mpc_failures, 0, "{report:?}");
    assert_eq!(report.controller.degraded_wbc_ticks, 0, "{report:?}");
    assert_eq!(report.safety_faults, 0, "{report:?}");
    assert_estimator_targets(&report);
}

/// Five stepping-stone bars as test 4c lays them (0.45 m wide, 0.15 m gaps, the first bar at
/// x = 0.6 m, from a floor to a floor 3.6 m on), crossed at 0.2 m/s by `kind` on its state
/// estimator; asserts every touchdown MuJoCo reports lies on a walkable top (none in a gap, on a
/// bar's side or on the pit floor), no fall, no failed MPC update, no degraded WBC tick.
fn cross_five_bars(kind: sim::RobotKind, name: &str) {
    let bars = terrain::scenarios::SteppingBars::paper(0.6, 5, -1.0, 1.0);
    let route = vec![
        RouteSegment::hold(1.0),
        RouteSegment::straight([1.0, 0.0], 4.2, 0.2),
        RouteSegment::hold(1.0),
    ];
    let duration = route.iter().map(|s| s.duration_s).sum();
    let mut config = WalkConfig::trot(kind, route, duration);
    config.terrain = WalkTerrain::Bars(bars);
    let start = std::time::Instant::now();
    let report = run_walk(&config).unwrap();
    println!(
        "{name} ({:.1} s wall): {}",
        start.elapsed().as_secs_f64(),
        report.to_json()
    );
    assert!(report.duration_s >= duration - 1.25e-3);
    assert!(!report.fell, "{report:?}");
    assert_eq!(report.non_foot_contact_ticks, 0, "{report:?}");
    // It crossed: from the start floor past the last bar (ends at x = 3.45 m) onto the far floor.
    assert!(report.distance_walked_m > 4.0, "{report:?}");
    assert!(report.touchdowns > 0);
    assert_eq!(report.touchdowns_outside_safe_regions, 0, "{report:?}");
    assert_eq!(report.mpc_failures, 0, "{report:?}");
    assert_eq!(report.controller.degraded_wbc_ticks, 0, "{report:?}");
    assert_eq!(report.safety_faults, 0, "{report:?}");
}

/// A Go1 crosses the bars of test 4c on its estimator (the terrain path of the walking loop:
/// the world's bars, the planner's regions and the touchdown check from one description).
#[test]
fn walk_go1_crosses_five_stepping_stone_bars() {
    cross_five_bars(
        sim::RobotKind::Go1,
        "walk_go1_crosses_five_stepping_stone_bars",
    );
}

/// Test 4c: one A1 crosses the five bars at 0.2 m/s.
#[test]
fn walk_a1_crosses_five_stepping_stone_bars() {
    cross_five_bars(
        sim::RobotKind::A1,
        "walk_a1_crosses_five_stepping_stone_bars",
    );
}

/// The team of test 4d: `legs` from the start, adaptation on and off on the same seed.
fn team_runs(legs: Vec<RouteSegment>, terrain: WalkTerrain) -> (TeamWalkReport, TeamWalkReport) {
    let duration = legs.iter().map(|s| s.duration_s).sum();
    let mut config = TeamWalkConfig::aliengo_pair(legs, duration);
    config.walk.terrain = terrain;
    let on = run_team_walk(&config).unwrap();
    config.walk.wbc.adaptation = false;
    let off = run_team_walk(&config).unwrap();
    println!("adaptation on: {}", on.to_json());
    println!("adaptation off: {}", off.to_json());
    println!(
        "payload height RMS error: {:.1} mm with adaptation, {:.1} mm without",
        1e3 * on.payload_height_rms_error_m,
        1e3 * off.payload_height_rms_error_m
    );
    (on, off)
}

/// Both runs of a team: nobody fell or touched the ground with anything but a foot, every
/// touchdown on a walkable top, no failed MPC update or degraded WBC tick, the rod within 5 mm
/// of its length; and adaptation clearly lowers the payload's height error.
fn assert_team_walked(on: &TeamWalkReport, off: &TeamWalkReport, distance_m: f64) {
    for team in [on, off] {
        assert!(team.rod_length_error_max_m <= 5e-3, "{team:?}");
        for r in &team.robots {
            assert!(!r.fell, "{team:?}");
            assert_eq!(r.non_foot_contact_ticks, 0, "{team:?}");
            assert_eq!(r.touchdowns_outside_safe_regions, 0, "{team:?}");
            assert_eq!(r.mpc_failures, 0, "{team:?}");
            assert_eq!(r.controller.degraded_wbc_ticks, 0, "{team:?}");
            assert!(r.distance_walked_m > distance_m, "{team:?}");
        }
    }
    assert!(
        on.payload_height_rms_error_m < 0.8 * off.payload_height_rms_error_m,
        "with {} vs without {}",
        on.payload_height_rms_error_m,
        off.payload_height_rms_error_m
    );
}

/// The first half of test 4d: two Aliengos joined by the 1 m rod, 10 kg payload the
/// controllers believe is 7 kg, ±15 N random force on it, walk 4 m at 0.3 m/s on flat ground
/// on their estimators, once with adaptation and once without.
#[test]
fn walk_team_of_two_aliengos_carries_the_payload_4_m_on_flat_ground() {
    let legs = vec![
        RouteSegment::hold(1.0),
        RouteSegment::straight([1.0, 0.0], 4.0, 0.3),
        RouteSegment::hold(1.0),
    ];
    let (on, off) = team_runs(legs, WalkTerrain::Flat);
    assert_team_walked(&on, &off, 3.8);
}

/// Test 4d whole: the same team walks 4 m on flat ground and then across five bars of test 4c
/// at 0.2 m/s. The estimators drift about 10 cm over the course; each robot's planners see the
/// bars in its odometry frame, as its terrain receiver would map them
/// ([`sim::walk::TerrainView::RECEIVER`]), so the drift moves the map along.
#[test]
fn walk_team_of_two_aliengos_walks_4_m_then_crosses_five_bars() {
    let (on, off) = team_runs(
        sim::walk::route::flat_then_bars(),
        WalkTerrain::bars_after_4_m(),
    );
    assert_team_walked(&on, &off, 7.5);
}
