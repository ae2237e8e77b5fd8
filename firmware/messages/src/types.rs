//! The message types. `ZeroCopySend` is an unsafe trait: its derive (on types whose fields all
//! implement it) writes an `unsafe impl`, and [`RobotPlanMsg`] implements it by hand because the
//! plan message lives in a `no_std` crate without iceoryx2. That is the only `unsafe` here.
#![allow(unsafe_code)]

use iceoryx2::prelude::ZeroCopySend;
use quad_model::{NJ, NQ, NV};
use robot_plan::{PLAN_FORMAT_VERSION, PlanError, PlanMessage};

/// Format version of every message of this crate (the header's layout and each body's); a
/// receiver rejects any other. The plan inside [`RobotPlanMsg`] carries its own as well
/// ([`robot_plan::PLAN_FORMAT_VERSION`]).
pub const MESSAGE_FORMAT_VERSION: u32 = 1;

/// What every message starts with.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
pub struct Header {
    /// [`MESSAGE_FORMAT_VERSION`] of the writer.
    pub version: u32,
    /// Index of the robot the message is about (0 for team messages).
    pub robot: u32,
    /// One more than the previous message of the same publisher (the first is 1).
    pub sequence: u64,
    /// Publisher's `CLOCK_MONOTONIC` at publication, ns ([`crate::monotonic_ns`]).
    pub stamp_ns: u64,
}

impl Header {
    /// A header of the current version.
    pub const fn new(robot: u32, sequence: u64, stamp_ns: u64) -> Self {
        Header {
            version: MESSAGE_FORMAT_VERSION,
            robot,
            sequence,
            stamp_ns,
        }
    }
}

/// Why a received message is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MessageError {
    /// The header's format version is not [`MESSAGE_FORMAT_VERSION`].
    WrongVersion {
        /// The version found.
        found: u32,
    },
    /// The message is about another robot.
    WrongRobot {
        /// The robot index found.
        found: u32,
    },
    /// The sequence number did not increase.
    SequenceNotIncreasing,
    /// The plan's state time went backwards (a plan older than the one tracked).
    TimeWentBackwards,
    /// The plan itself is malformed ([`PlanMessage::validate`]).
    Plan(PlanError),
}

impl core::fmt::Display for MessageError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            MessageError::WrongVersion { found } => write!(
                f,
                "message format version {found}, expected {MESSAGE_FORMAT_VERSION}"
            ),
            MessageError::WrongRobot { found } => write!(f, "message is about robot {found}"),
            MessageError::SequenceNotIncreasing => write!(f, "sequence number did not increase"),
            MessageError::TimeWentBackwards => write!(f, "plan time went backwards"),
            MessageError::Plan(e) => write!(f, "plan: {e}"),
        }
    }
}

impl std::error::Error for MessageError {}

/// Robot plan: local MPC → firmware, 200 Hz. The walking issue's plan message behind a header.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotPlanMsg {
    /// Header (`robot` is the robot the plan is for).
    pub header: Header,
    /// The plan (its own version, sequence and state time inside).
    pub plan: PlanMessage,
}

// SAFETY: `RobotPlanMsg` is `#[repr(C)]` and, through `PlanMessage` and its `#[repr(C)]` node,
// swing and swing-curve types, made only of `u8`, `u32`, `u64` and `f64` fields and fixed-size
// arrays of them: no pointers, references or handles, valid in any process that maps it, the
// same layout on both sides (one definition, compiled into both programs).
unsafe impl ZeroCopySend for RobotPlanMsg {}

impl RobotPlanMsg {
    /// An empty plan message (does not validate until filled).
    pub const EMPTY: Self = Self {
        header: Header::new(0, 0, 0),
        plan: PlanMessage::EMPTY,
    };

    /// Checks the header (version, robot `robot`), the plan ([`PlanMessage::validate`], which
    /// checks [`PLAN_FORMAT_VERSION`] among the rest) and that it follows `previous`, the
    /// (sequence, plan state time) of the last plan accepted: the sequence increases and the
    /// state time does not go back.
    pub fn check(&self, robot: u32, previous: Option<(u64, f64)>) -> Result<(), MessageError> {
        if self.header.version != MESSAGE_FORMAT_VERSION {
            return Err(MessageError::WrongVersion {
                found: self.header.version,
            });
        }
        if self.header.robot != robot {
            return Err(MessageError::WrongRobot {
                found: self.header.robot,
            });
        }
        self.plan.validate().map_err(MessageError::Plan)?;
        if let Some((sequence, t_state_s)) = previous {
            if self.header.sequence <= sequence {
                return Err(MessageError::SequenceNotIncreasing);
            }
            if self.plan.t_state_s < t_state_s {
                return Err(MessageError::TimeWentBackwards);
            }
        }
        Ok(())
    }

    /// Time of the last node (s, firmware sample clock): past it the plan has run out.
    pub fn horizon_end_s(&self) -> f64 {
        self.plan
            .nodes()
            .last()
            .map_or(f64::NEG_INFINITY, |n| n.t_s)
    }
}

// The plan format the wrapper was written for.
const _: () = assert!(PLAN_FORMAT_VERSION == 1);

/// What the firmware is doing ([`RobotStateMsg::mode`], [`DiagnosticsMsg::mode`]).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FirmwareMode {
    /// Holding the first measured pose, no plan yet.
    WaitingForPlan = 0,
    /// Tracking a plan.
    Tracking = 1,
    /// No fresh plan (stale, planner dead): standing on the pose at that moment.
    SafeStand = 2,
    /// After the stand: every motor in damping.
    Damping = 3,
}

impl FirmwareMode {
    /// The mode of a wire value (`None` for an unknown one).
    pub fn from_u32(x: u32) -> Option<Self> {
        match x {
            0 => Some(Self::WaitingForPlan),
            1 => Some(Self::Tracking),
            2 => Some(Self::SafeStand),
            3 => Some(Self::Damping),
            _ => None,
        }
    }
}

/// Robot state: firmware → planners, every 4th tick (200 Hz).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct RobotStateMsg {
    /// Header.
    pub header: Header,
    /// Time of the HAL sample the estimate is of, s (the firmware's sample clock, the plans'
    /// clock).
    pub t_s: f64,
    /// Estimated configuration (19, Pinocchio convention: quaternion x, y, z, w).
    pub q: [f64; NQ],
    /// Estimated generalized velocity (18, base twist in the base frame).
    pub v: [f64; NV],
    /// Measured joint torques (12), N·m.
    pub tau_j_nm: [f64; NJ],
    /// Firmware tick count.
    pub tick: u64,
    /// [`FirmwareMode`] as `u32`.
    pub mode: u32,
    /// Sequence number of the plan tracked (its header's), 0 for none.
    pub plan_sequence: u32,
}

impl RobotStateMsg {
    /// All zeros but the header's version.
    pub const ZERO: Self = Self {
        header: Header::new(0, 0, 0),
        t_s: 0.0,
        q: [0.0; NQ],
        v: [0.0; NV],
        tau_j_nm: [0.0; NJ],
        tick: 0,
        mode: 0,
        plan_sequence: 0,
    };

    /// Checks the version and that every number is finite.
    pub fn check(&self) -> Result<(), MessageError> {
        if self.header.version != MESSAGE_FORMAT_VERSION {
            return Err(MessageError::WrongVersion {
                found: self.header.version,
            });
        }
        let finite = self.t_s.is_finite()
            && self.q.iter().chain(self.v.iter()).all(|x| x.is_finite())
            && self.tau_j_nm.iter().all(|x| x.is_finite());
        if !finite {
            return Err(MessageError::Plan(PlanError::NotFinite));
        }
        Ok(())
    }
}

/// Node capacity of a team plan: the global MPC's 5 s horizon at 0.1 s nodes, with room.
pub const MAX_TEAM_NODES: usize = 64;

/// Robots a team plan can address.
pub const MAX_TEAM_ROBOTS: usize = 4;

/// One node of the payload's planned trajectory.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
pub struct TeamNode {
    /// Node time, s (robot 0's sample clock).
    pub t_s: f64,
    /// Payload (rod centre) position, world, m.
    pub p_m: [f64; 3],
    /// Payload orientation, quaternion (x, y, z, w).
    pub quat_xyzw: [f64; 4],
    /// Payload linear velocity, world, m/s.
    pub v_m_s: [f64; 3],
    /// Payload angular velocity, world, rad/s.
    pub w_rad_s: [f64; 3],
}

/// Team plan: global MPC → local planners, 100 Hz.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct TeamPlanMsg {
    /// Header (`robot`: the index of the team's robot 0, as in [`crate::team_plan_service`]).
    pub header: Header,
    /// Nodes in use, 1 ..= [`MAX_TEAM_NODES`].
    pub node_count: u32,
    /// Robots in the team, 1 ..= [`MAX_TEAM_ROBOTS`].
    pub robot_count: u32,
    /// Where each robot holds the rod, in the payload frame, m.
    pub grip_offset_m: [[f64; 3]; MAX_TEAM_ROBOTS],
    /// Nodes in time order; only the first `node_count` are read.
    pub nodes: [TeamNode; MAX_TEAM_NODES],
}

impl TeamPlanMsg {
    /// An empty team plan (does not check until filled).
    pub const EMPTY: Self = Self {
        header: Header::new(0, 0, 0),
        node_count: 0,
        robot_count: 0,
        grip_offset_m: [[0.0; 3]; MAX_TEAM_ROBOTS],
        nodes: [TeamNode {
            t_s: 0.0,
            p_m: [0.0; 3],
            quat_xyzw: [0.0; 4],
            v_m_s: [0.0; 3],
            w_rad_s: [0.0; 3],
        }; MAX_TEAM_NODES],
    };

    /// Checks the version, the counts, finite numbers and increasing node times.
    pub fn check(&self) -> Result<(), MessageError> {
        if self.header.version != MESSAGE_FORMAT_VERSION {
            return Err(MessageError::WrongVersion {
                found: self.header.version,
            });
        }
        let n = self.node_count as usize;
        if n == 0 || n > MAX_TEAM_NODES {
            return Err(MessageError::Plan(PlanError::NodeCount));
        }
        if self.robot_count == 0 || self.robot_count as usize > MAX_TEAM_ROBOTS {
            return Err(MessageError::WrongRobot {
                found: self.robot_count,
            });
        }
        let mut last = f64::NEG_INFINITY;
        for (k, node) in self.nodes[..n].iter().enumerate() {
            let finite = node
                .p_m
                .iter()
                .chain(&node.quat_xyzw)
                .chain(&node.v_m_s)
                .chain(&node.w_rad_s)
                .all(|x| x.is_finite());
            if !finite || !node.t_s.is_finite() {
                return Err(MessageError::Plan(PlanError::NotFinite));
            }
            if node.t_s <= last {
                return Err(MessageError::Plan(PlanError::TimesNotIncreasing {
                    node: k,
                }));
            }
            last = node.t_s;
        }
        if !self.grip_offset_m.iter().flatten().all(|x| x.is_finite()) {
            return Err(MessageError::Plan(PlanError::NotFinite));
        }
        Ok(())
    }
}

/// Firmware diagnostics: firmware → anyone, 50 Hz. Counters are totals since start.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
pub struct DiagnosticsMsg {
    /// Header.
    pub header: Header,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks that woke up after their deadline (the next tick's start).
    pub overruns: u64,
    /// Largest wake-up lateness so far, ns.
    pub wakeup_late_max_ns: u64,
    /// Longest tick (read → write) so far, ns.
    pub tick_max_ns: u64,
    /// Plans accepted.
    pub plans_accepted: u64,
    /// Plans rejected (malformed, wrong version, time backwards, out of order).
    pub plans_rejected: u64,
    /// Times the firmware fell back to the safe stand (stale plan or dead planner).
    pub safe_stand_entries: u64,
    /// Latency of the last accepted plan, publication → receipt, ns.
    pub plan_latency_last_ns: u64,
    /// Ticks without a new HAL sample.
    pub missed_samples: u64,
    /// Ticks whose WBC status was not normal.
    pub degraded_wbc_ticks: u64,
    /// Commands the safety layer replaced by damping.
    pub damped_commands: u64,
    /// [`FirmwareMode`] as `u32`.
    pub mode: u32,
    /// Faults latched by the safety layer (bit set).
    pub safety_faults: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_padding_free_and_8_byte_aligned() {
        // Sizes are sums of their fields: no implicit padding that could leak stale bytes.
        assert_eq!(core::mem::size_of::<Header>(), 24);
        assert_eq!(
            core::mem::size_of::<RobotStateMsg>(),
            24 + 8 * (1 + NQ + NV + NJ + 1) + 8
        );
        assert_eq!(
            core::mem::size_of::<RobotPlanMsg>(),
            24 + core::mem::size_of::<PlanMessage>()
        );
        assert_eq!(core::mem::size_of::<DiagnosticsMsg>(), 24 + 11 * 8 + 8);
        assert_eq!(core::mem::align_of::<RobotPlanMsg>(), 8);
    }
}
