//! Terrain side of the local motion planner (paper §III-B): where a foot may land and how it gets
//! there.
//!
//! The pipeline, in the order the local MPC uses it:
//!
//! 1. [`HeightMap`] (a grid, e.g. from an elevation mapper) or [`TerrainBox`]es of a scenario
//!    describe the ground.
//! 2. [`SafeRegions`] segments the ground into convex planar [`ConvexRegion`]s, each already
//!    shrunk by a margin from every edge, with its plane and its x-y half-planes.
//! 3. [`GaitSchedule`] says when each leg is in contact ([`Gait::Trot`], [`Gait::Stand`]),
//!    switchable at run time with a continuous phase.
//! 4. [`raibert_nominal_foothold`] gives the nominal foothold under the hip at mid-stance with
//!    velocity feedback, and [`FootholdPlanner`] projects it onto the best reachable region,
//!    minimising ‖p_nom − p_proj‖ + f_kin(p_proj); the result carries the region as the convex
//!    constraint the MPC imposes on the foot at touchdown.
//! 5. [`SwingTrajectory`] joins liftoff and touchdown with an apex raised until the path clears the
//!    terrain in between.
//!
//! Everything is in SI units in the world frame (z up). Segmentation allocates (it runs when the
//! map changes); projection and swing evaluation have in-place variants that reuse buffers.
#![warn(missing_docs)]

mod error;
mod foothold;
mod gait;
pub mod geometry;
mod height_map;
mod regions;
pub mod scenarios;
mod swing;

/// The linear-algebra crate of the public API, re-exported so users match its version.
pub use nalgebra;

pub use error::TerrainError;
pub use foothold::{
    Foothold, FootholdError, FootholdPlanner, FootholdSettings, KinematicLimits, PlannedFoothold,
    raibert_nominal_foothold,
};
pub use gait::{Gait, GaitParams, GaitSchedule, N_LEGS, StancePhase, SwingPhase};
pub use geometry::{ConvexRegion, HalfPlane};
pub use height_map::{HeightMap, TerrainBox};
pub use regions::{SafeRegions, SegmentationSettings};
pub use swing::{SwingError, SwingSettings, SwingTrajectory};
