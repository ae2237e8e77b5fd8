//! The firmware binary's two threads.
//!
//! The real-time thread ([`run_loop`]) wakes on absolute `CLOCK_MONOTONIC` deadlines, takes
//! every plan the subscriber holds (`receive` does not allocate), ticks the
//! [`FirmwareNode`], and pushes the state (every 4th tick: 200 Hz at 800 Hz) and the
//! diagnostics (every 16th) into a preallocated lock-free queue. It never loans a sample:
//! iceoryx2 0.10's `loan_uninit` allocates once per sample.
//!
//! The non-real-time thread ([`publisher_thread`]) drains that queue, loans and sends each
//! message, and every 50 ms asks iceoryx2 which planner nodes are alive or dead (raising the
//! flag the real-time thread's supervision reads).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crossbeam::queue::ArrayQueue;
use hal::Hal;
use iceoryx2::port::subscriber::Subscriber;
use robot_messages::link::{self, Ipc, LinkError, PLANNER_NODE_PREFIX};
use robot_messages::{DiagnosticsMsg, RobotPlanMsg, RobotStateMsg};

use crate::controller::StageNs;
use crate::node::FirmwareNode;
use crate::rt::Periodic;
use hal::clock::monotonic_ns;

/// A message for the non-real-time thread to publish.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum Outgoing {
    /// Robot state.
    State(RobotStateMsg),
    /// Diagnostics.
    Diagnostics(DiagnosticsMsg),
}

/// Capacity of the queue between the threads (messages; the oldest is dropped when full).
pub const OUTGOING_CAPACITY: usize = 64;

/// The state goes out every this many ticks (200 Hz at 800 Hz).
pub const STATE_EVERY_TICKS: u64 = 4;

/// The diagnostics go out every this many ticks (50 Hz at 800 Hz).
pub const DIAGNOSTICS_EVERY_TICKS: u64 = 16;

/// Timing of one loop iteration, ns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickTiming {
    /// Wake-up time minus its deadline.
    pub late_ns: u64,
    /// Taking the plans the subscriber holds (receive, check, install).
    pub plans_ns: u64,
    /// The firmware tick (safety layer read, estimator, plan sample, WBC, safety layer write).
    pub tick_ns: u64,
    /// Pushing the outgoing messages.
    pub publish_ns: u64,
    /// Publication → receipt of the plan accepted in this iteration, if any.
    pub plan_latency_ns: Option<u64>,
}

/// Takes every plan the subscriber holds, oldest first (each checked and counted; the newest
/// valid one is tracked). Returns the latency of the last accepted one.
pub fn take_plans<H: Hal>(
    node: &mut FirmwareNode<H>,
    plans: &Subscriber<Ipc, RobotPlanMsg, ()>,
) -> Option<u64> {
    let mut latency = None;
    // A bounded drain: the buffer holds at most 2, a misbehaving publisher cannot keep the
    // loop here.
    for _ in 0..4 {
        match plans.receive() {
            Ok(Some(sample)) => {
                let now = monotonic_ns();
                if node.on_plan(&sample, now) {
                    latency = Some(node.diagnostics().plan_latency_last_ns);
                }
            }
            Ok(None) | Err(_) => break,
        }
    }
    latency
}

/// One iteration after the wake-up: plans, tick, outgoing messages. `k` is the iteration
/// index. Allocates nothing.
pub fn iterate<H: Hal>(
    node: &mut FirmwareNode<H>,
    plans: &Subscriber<Ipc, RobotPlanMsg, ()>,
    out: &ArrayQueue<Outgoing>,
    k: u64,
    timing: &mut TickTiming,
) {
    let t0 = monotonic_ns();
    timing.plan_latency_ns = take_plans(node, plans);
    let t1 = monotonic_ns();
    node.tick();
    let t2 = monotonic_ns();
    if k.is_multiple_of(STATE_EVERY_TICKS)
        && let Some(state) = node.state_message(t2)
    {
        out.force_push(Outgoing::State(state));
    }
    if k.is_multiple_of(DIAGNOSTICS_EVERY_TICKS) {
        out.force_push(Outgoing::Diagnostics(node.diagnostics_message(t2)));
    }
    let t3 = monotonic_ns();
    timing.plans_ns = t1 - t0;
    timing.tick_ns = t2 - t1;
    timing.publish_ns = t3 - t2;
}

/// The real-time loop: at each of `periodic`'s deadlines, [`iterate`], until `stop` is raised or
/// `max_ticks` ran; `on_tick` sees each iteration's timing and the controller's stage times of
/// its tick (keep it allocation-free).
pub fn run_loop<H: Hal>(
    node: &mut FirmwareNode<H>,
    plans: &Subscriber<Ipc, RobotPlanMsg, ()>,
    out: &ArrayQueue<Outgoing>,
    mut periodic: Periodic,
    stop: &AtomicBool,
    max_ticks: Option<u64>,
    mut on_tick: impl FnMut(&TickTiming, &StageNs),
) -> Periodic {
    let mut timing = TickTiming::default();
    let mut k = 0u64;
    while !stop.load(Ordering::Relaxed) && max_ticks.is_none_or(|n| k < n) {
        let overruns = periodic.overruns;
        let (_, late) = periodic.wait();
        timing.late_ns = late;
        iterate(node, plans, out, k, &mut timing);
        node.record_timing(
            late,
            timing.plans_ns + timing.tick_ns + timing.publish_ns,
            periodic.overruns > overruns,
        );
        on_tick(&timing, node.controller().stage_ns());
        k += 1;
    }
    periodic
}

/// The non-real-time side of robot `robot`'s link (see the module docs), until `stop`.
pub fn publisher_thread(
    robot: u32,
    out: Arc<ArrayQueue<Outgoing>>,
    planner_dead: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
) -> Result<(), LinkError> {
    let node = link::node(&format!("firmware_{robot}_publisher"))?;
    let state = link::publisher(&link::state_port(&node, robot)?)?;
    let diagnostics = link::publisher(&link::diagnostics_port(&node, robot)?)?;
    let mut last_check = std::time::Instant::now();
    while !stop.load(Ordering::Relaxed) {
        while let Some(msg) = out.pop() {
            match msg {
                Outgoing::State(s) => link::send(&state, s),
                Outgoing::Diagnostics(d) => link::send(&diagnostics, d),
            };
        }
        if last_check.elapsed() >= Duration::from_millis(50) {
            last_check = std::time::Instant::now();
            let planners = link::liveness(&format!("{PLANNER_NODE_PREFIX}_{robot}"));
            // A dead planner node raises the flag; a live one (restarted) lowers it.
            if planners.alive > 0 {
                planner_dead.store(false, Ordering::Relaxed);
            } else if planners.dead > 0 {
                planner_dead.store(true, Ordering::Relaxed);
            }
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    Ok(())
}
