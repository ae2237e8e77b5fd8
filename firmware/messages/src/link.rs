//! The iceoryx2 services, opened with one set of settings by every process (iceoryx2 refuses to
//! open a service with settings that contradict its creator's, so both sides call these).
//!
//! Every service keeps "latest wins" semantics: safe overflow on, a small subscriber buffer, no
//! history, so a slow reader sees the newest message and never a queue of old ones.

use iceoryx2::node::NodeView;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::ipc;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use crate::{
    DiagnosticsMsg, RobotPlanMsg, RobotStateMsg, TeamPlanMsg, diagnostics_service, plan_service,
    state_service, team_plan_service,
};

/// The iceoryx2 service flavour of every link: inter-process shared memory.
pub type Ipc = ipc::Service;

/// Name prefix of a planner host's node: the firmware watches for dead nodes of this name.
pub const PLANNER_NODE_PREFIX: &str = "planner_host";

/// Name prefix of a firmware's node.
pub const FIRMWARE_NODE_PREFIX: &str = "firmware";

/// Why a link could not be set up (the iceoryx2 error, as text: set-up only).
#[derive(Debug)]
pub struct LinkError(pub String);

impl core::fmt::Display for LinkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "iceoryx2: {}", self.0)
    }
}

impl std::error::Error for LinkError {}

fn err<E: core::fmt::Debug>(what: &str) -> impl FnOnce(E) -> LinkError + '_ {
    move |e| LinkError(format!("{what}: {e:?}"))
}

/// A node named `name`.
pub fn node(name: &str) -> Result<Node<Ipc>, LinkError> {
    // iceoryx2 warns on stderr that no config file exists (the defaults are what we want);
    // `IOX2_LOG_LEVEL` still overrides.
    set_log_level_from_env_or(LogLevel::Error);
    let name = NodeName::new(name).map_err(err("node name"))?;
    NodeBuilder::new()
        .name(&name)
        // The firmware handles its own signals (a stop ends the loop through the safe path).
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(err("node"))
}

fn open<T: ZeroCopySend + core::fmt::Debug + 'static>(
    node: &Node<Ipc>,
    service: &str,
    publishers: usize,
) -> Result<PortFactory<Ipc, T, ()>, LinkError> {
    let name: ServiceName = service.try_into().map_err(err("service name"))?;
    node.service_builder(&name)
        .publish_subscribe::<T>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(2)
        .history_size(0)
        .max_publishers(publishers)
        .max_subscribers(8)
        .open_or_create()
        .map_err(err(service))
}

/// Robot `robot`'s plan service. Two publishers: the planner host and one more (a standby
/// planner, or a test injecting a corrupted plan).
pub fn plan_port(
    node: &Node<Ipc>,
    robot: u32,
) -> Result<PortFactory<Ipc, RobotPlanMsg, ()>, LinkError> {
    open(node, &plan_service(robot), 2)
}

/// Robot `robot`'s state service.
pub fn state_port(
    node: &Node<Ipc>,
    robot: u32,
) -> Result<PortFactory<Ipc, RobotStateMsg, ()>, LinkError> {
    open(node, &state_service(robot), 1)
}

/// Robot `robot`'s diagnostics service.
pub fn diagnostics_port(
    node: &Node<Ipc>,
    robot: u32,
) -> Result<PortFactory<Ipc, DiagnosticsMsg, ()>, LinkError> {
    open(node, &diagnostics_service(robot), 1)
}

/// The plan service of the team whose robot 0 is `first_robot` ([`team_plan_service`]).
pub fn team_plan_port(
    node: &Node<Ipc>,
    first_robot: u32,
) -> Result<PortFactory<Ipc, TeamPlanMsg, ()>, LinkError> {
    open(node, &team_plan_service(first_robot), 1)
}

/// A publisher of a service.
pub fn publisher<T: ZeroCopySend + core::fmt::Debug + 'static>(
    port: &PortFactory<Ipc, T, ()>,
) -> Result<Publisher<Ipc, T, ()>, LinkError> {
    port.publisher_builder().create().map_err(err("publisher"))
}

/// A subscriber of a service.
pub fn subscriber<T: ZeroCopySend + core::fmt::Debug + 'static>(
    port: &PortFactory<Ipc, T, ()>,
) -> Result<Subscriber<Ipc, T, ()>, LinkError> {
    port.subscriber_builder()
        .create()
        .map_err(err("subscriber"))
}

/// Loans a sample, writes `value`, sends it (allocates once, in `loan_uninit`: not for a
/// real-time thread). Returns false when the send failed.
pub fn send<T: ZeroCopySend + core::fmt::Debug + 'static>(
    publisher: &Publisher<Ipc, T, ()>,
    value: T,
) -> bool {
    match publisher.loan_uninit() {
        Ok(sample) => sample.write_payload(value).send().is_ok(),
        Err(_) => false,
    }
}

/// Liveness of the nodes whose name starts with `prefix`, as iceoryx2 sees them; removes the
/// stale resources of dead ones (so the answer changes from `dead` to `none` after a call).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Liveness {
    /// Nodes alive.
    pub alive: usize,
    /// Nodes whose process died without cleaning up.
    pub dead: usize,
}

/// Counts the alive and dead nodes named `prefix…` (allocates: not for a real-time thread).
pub fn liveness(prefix: &str) -> Liveness {
    let mut out = Liveness::default();
    let _ = Node::<Ipc>::list(Config::global_config(), |state| {
        let named = |d: &Option<iceoryx2::node::NodeDetails>| {
            d.as_ref()
                .is_some_and(|d| d.name().as_str().starts_with(prefix))
        };
        match state {
            NodeState::Alive(view) if named(view.details()) => out.alive += 1,
            NodeState::Dead(view) if named(view.details()) => {
                out.dead += 1;
                let _ = view.try_remove_stale_resources();
            }
            _ => {}
        }
        CallbackProgression::Continue
    });
    out
}
