//! The dead-man against a loop that stalls: damping goes out during the stall and stops when the
//! loop beats again; the loop's beat allocates nothing.

use alloc_counter::{CountingAllocator, count_allocations};
use hal::deadman::{DeadMan, DeadManConfig};
use hal::mock::MockHal;
use hal::{Hal, MotorCommand, RobotCommand, RobotState};
use std::time::{Duration, Instant};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

type Mock = MockHal<4, 512>;

/// Runs a loop against `robot` at `period` for `duration`, beating every tick.
fn run_loop(robot: &mut Mock, beat: &dyn Fn(), period: Duration, duration: Duration) {
    let start = Instant::now();
    let mut next = start;
    while start.elapsed() < duration {
        let mut s = RobotState::default();
        let _ = robot.read_state(&mut s);
        robot
            .write_command(&RobotCommand {
                motors: [MotorCommand::servo(0.0, 0.0, 1.0, 20.0, 0.5); 12],
            })
            .unwrap();
        beat();
        next += period;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
}

#[test]
fn deadman_sends_damping_while_the_loop_stalls_and_stops_when_it_resumes() {
    // A generous margin: this VM is shared, and a loop merely late by scheduling must not trip.
    let config = DeadManConfig {
        period_ns: 2_000_000,
        margin_ns: 100_000_000,
        damping_kd: 3.0,
    };
    let (deadman, heartbeat) = DeadMan::spawn(Mock::new(1), config).unwrap();
    let mut robot = Mock::new(2_000_000);
    let period = Duration::from_millis(2);
    run_loop(
        &mut robot,
        &|| heartbeat.beat(),
        period,
        Duration::from_millis(200),
    );
    assert_eq!(deadman.damping_sent(), 0, "a loop on time is left alone");
    assert!(!heartbeat.stalled());

    // The loop stalls for 1 s (a solver that does not return).
    std::thread::sleep(Duration::from_secs(1));
    let during = deadman.damping_sent();
    assert!(heartbeat.stalled());
    // 1 s − 102 ms at one command per 2 ms is ~450; a loaded machine sends fewer, never none.
    assert!(
        during >= 20,
        "only {during} damping commands during the stall"
    );

    run_loop(
        &mut robot,
        &|| heartbeat.beat(),
        period,
        Duration::from_millis(300),
    );
    let after = deadman.damping_sent();
    assert!(!heartbeat.stalled());
    assert!(
        after <= during + 2,
        "damping kept going after the loop resumed: {during} → {after}"
    );
    let sink = deadman.stop().unwrap();
    assert_eq!(sink.writes(), after);
    assert!(
        sink.commands().all(|c| *c == RobotCommand::damping(3.0)),
        "the dead-man sends damping only"
    );
}

#[test]
fn deadman_waits_for_the_first_beat_before_arming() {
    let config = DeadManConfig {
        period_ns: 1_000_000,
        margin_ns: 5_000_000,
        damping_kd: 2.0,
    };
    let (deadman, _heartbeat) = DeadMan::spawn(Mock::new(1), config).unwrap();
    std::thread::sleep(Duration::from_millis(100));
    assert_eq!(
        deadman.damping_sent(),
        0,
        "a loop still starting up is not late"
    );
}

#[test]
fn the_heartbeat_allocates_nothing() {
    let (_deadman, heartbeat) = DeadMan::spawn(Mock::new(1), DeadManConfig::default()).unwrap();
    let ((), allocations) = count_allocations(|| {
        for _ in 0..10_000 {
            heartbeat.beat();
        }
    });
    assert_eq!(allocations, 0);
}

#[test]
fn invalid_deadman_configurations_are_refused() {
    let config = DeadManConfig {
        period_ns: 0,
        ..DeadManConfig::default()
    };
    assert!(DeadMan::spawn(Mock::new(1), config).is_err());
    let config = DeadManConfig {
        damping_kd: f32::NAN,
        ..DeadManConfig::default()
    };
    assert!(DeadMan::spawn(Mock::new(1), config).is_err());
}
