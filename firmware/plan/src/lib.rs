//! The plan shared by the local MPC (host) and the MRA-WBC (firmware): the message the planner
//! publishes ([`PlanMessage`], plain `#[repr(C)]` data of fixed capacity, versioned), the swing
//! curve both sides evaluate ([`SwingCurve`]) and the per-tick reference the WBC tracks
//! ([`PlanSample`], from [`PlanMessage::sample`]).
//!
//! One definition each: the planner's swing paths are [`SwingCurve`]s (the terrain crate plans
//! their apex and hold, this crate evaluates them), and the WBC's reference type is
//! [`PlanSample`] (`mra_wbc::WbcReference` names it).
//!
//! Foot point: the message holds contact points (on the terrain the planner plans on); the
//! sample holds the model's foot point, the foot-sphere centre, one foot radius above. The
//! conversion is `quad_model::foot_centre_from_contact_point` and its inverse.
//!
//! `no_std` without `alloc`: the firmware links it.
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

mod message;
mod sample;
mod swing;

pub use message::{
    MAX_PLAN_NODES, MAX_SWINGS_PER_LEG, PLAN_FORMAT_VERSION, PlanError, PlanMessage, PlanNode,
    PlanSwing,
};
pub use sample::{MAX_INPUT_MAGNITUDE, PlanSample, bounded};
pub use swing::SwingCurve;
