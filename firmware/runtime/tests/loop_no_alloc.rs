//! The firmware's running loop — absolute-time sleeps, iceoryx2 `receive` of the plans, their
//! checks and installation, the 800 Hz tick, the state and diagnostics pushed to the link
//! thread's queue — does not touch the heap once started: counted by a global allocator over
//! 1,600 iterations (2 s at 800 Hz) on the standing mock HAL, with another thread publishing a
//! valid plan every 5 ms and a malformed one now and then.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use alloc_counter::{CountingAllocator, count_allocations};
use crossbeam::queue::ArrayQueue;
use firmware::config::SupervisionConfig;
use firmware::node::FirmwareNode;
use firmware::rt::Periodic;
use firmware::run::{OUTGOING_CAPACITY, Outgoing, run_loop};
use firmware::standing::{StandingHal, standing_plan};
use firmware::{EstimatedState, RobotController};
use hal::safety::SafetyConfig;
use mra_wbc::WbcSettings;
use nalgebra::Vector3;
use quad_model::Model;
use robot_messages::link;
use robot_messages::{FirmwareMode, Header, RobotPlanMsg, monotonic_ns};
use state_estimator::EstimatorSettings;
use terrain::{GaitParams, GaitSchedule};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn firmware_loop_allocates_nothing_after_start_up() {
    // A robot index of its own, so concurrent runs do not share services.
    let robot = 500 + std::process::id() % 10_000;
    let model = Model::go1();
    let dt = 1.25e-3;
    let gait = GaitSchedule::new(0.0, GaitParams::stand(0.5)).unwrap();
    let estimator = EstimatedState::new(
        &model,
        EstimatorSettings::default(),
        gait,
        0.0,
        Vector3::zeros(),
    )
    .unwrap();
    let hal = StandingHal::new(&model, 0.3);
    // This loop runs without SCHED_FIFO, beside the rest of the test run: a stall of more than
    // the robot's 10 ms latched the watchdog, and the loop then counted the damping path, not
    // the tracking one this test is about. (The watchdog has tests of its own.)
    let mut safety = SafetyConfig::go1();
    safety.max_sample_gap_ns = 200_000_000;
    safety.max_missed_reads = 160;
    let controller =
        RobotController::new(&model, WbcSettings::default(), hal, safety, estimator, dt).unwrap();
    let dead = Arc::new(AtomicBool::new(false));
    let mut node = FirmwareNode::new(controller, robot, SupervisionConfig::default(), dead);
    let ipc = link::node(&format!("firmware_{robot}")).unwrap();
    let plans = link::subscriber(&link::plan_port(&ipc, robot).unwrap()).unwrap();
    let out = ArrayQueue::<Outgoing>::new(OUTGOING_CAPACITY);
    let stop_planner = Arc::new(AtomicBool::new(false));
    let planner = {
        let stop = stop_planner.clone();
        let model = model.clone();
        std::thread::spawn(move || {
            let ipc = link::node(&format!("planner_host_{robot}")).unwrap();
            let publisher = link::publisher(&link::plan_port(&ipc, robot).unwrap()).unwrap();
            let q = model.standing_configuration(0.3);
            let mut sequence = 0;
            while !stop.load(Ordering::Relaxed) {
                sequence += 1;
                let t = monotonic_ns() as f64 * 1e-9;
                let mut msg = RobotPlanMsg {
                    header: Header::new(robot, sequence, monotonic_ns()),
                    plan: standing_plan(&model, &q, t, 1.0, sequence),
                };
                if sequence % 20 == 0 {
                    msg.plan.nodes[1].q[9] = f64::NAN;
                }
                link::send(&publisher, msg);
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        })
    };
    let stop = AtomicBool::new(false);
    // Start-up, not counted: the first estimate, the first plan, the QP's first active sets,
    // the queue's and iceoryx2's first use.
    run_loop(
        &mut node,
        &plans,
        &out,
        Periodic::new(1_250_000),
        &stop,
        Some(400),
        |_, _| {},
    );
    let before = *node.diagnostics();
    let mut late_max = 0;
    // Counted in bounded sleeps (as a hypervisor-hosted rig runs it), the stepping included.
    let (_, allocations) = count_allocations(|| {
        run_loop(
            &mut node,
            &plans,
            &out,
            Periodic::new(1_250_000).with_max_sleep_ns(150_000),
            &stop,
            Some(1600),
            |t, _| {
                late_max = late_max.max(t.late_ns);
                // Drain like the link thread would (popping allocates nothing either).
                while out.len() > OUTGOING_CAPACITY / 2 {
                    let _ = out.pop();
                }
            },
        )
    });
    stop_planner.store(true, Ordering::Relaxed);
    planner.join().unwrap();
    let after = *node.diagnostics();
    println!(
        "ticks {} accepted {} rejected {} wake-up late max {} µs",
        after.ticks - before.ticks,
        after.plans_accepted - before.plans_accepted,
        after.plans_rejected - before.plans_rejected,
        late_max / 1000
    );
    assert_eq!(after.ticks - before.ticks, 1600);
    // The loop really took plans over the link, and refused the malformed ones.
    assert!(
        after.plans_accepted - before.plans_accepted > 100,
        "{after:?}"
    );
    assert!(
        after.plans_rejected - before.plans_rejected > 5,
        "{after:?}"
    );
    assert_eq!(
        node.mode(),
        FirmwareMode::Tracking,
        "safety faults {:?}",
        node.controller().safety().faults()
    );
    assert_eq!(after.degraded_wbc_ticks, 0, "{after:?}");
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in 1600 loop iterations"
    );
}
