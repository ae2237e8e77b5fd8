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
//! ```
//! use terrain::nalgebra::{Vector2, Vector3};
//! use terrain::scenarios::SteppingBars;
//! use terrain::*;
//!
//! // The paper's bars, rasterised to a 0.05 m map and segmented.
//! let bars = SteppingBars::paper(-0.93, 3, -0.8, 0.8);
//! let boxes = bars.boxes((-1.0, 1.0, -1.0, 1.0));
//! let map = HeightMap::from_boxes(&boxes, Vector2::new(-0.975, -0.975), 0.05, 40, 40, None)?;
//! let regions = SafeRegions::from_height_map(&map, &SegmentationSettings::default())?;
//!
//! // A nominal foothold in a gap is moved onto a bar, with the margin.
//! let planner = FootholdPlanner::new(regions, FootholdSettings::default())?;
//! let gap_x = bars.bar_rect(0).1 + 0.05;
//! let hip = Vector3::new(gap_x, 0.0, 0.38);
//! let p_nom = raibert_nominal_foothold(hip, Vector3::zeros(), Vector3::zeros(), 0.38, 9.81);
//! let foothold = planner.project(0, &p_nom, &hip).expect("a bar in reach");
//! assert!(foothold.constraint.iter().all(|h| h.signed_distance(&foothold.p_proj.xy()) <= 1e-9));
//!
//! // The trot schedule says when that foot swings; the swing clears the bar edges.
//! let gait = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5))?;
//! let mut swings = Vec::new();
//! gait.swing_phases(0, 0.0, 1.0, &mut swings);
//! let s = swings[0];
//! let lift = Vector3::new(bars.bar_rect(0).0 + 0.2, 0.0, 0.0);
//! let swing = SwingTrajectory::plan(lift, foothold.p_proj, s.liftoff_s, s.touchdown_s,
//!                                   planner.regions(), &SwingSettings::default())
//!     .expect("clears");
//! assert!(swing.z_apex > 0.0);
//! # Ok::<(), TerrainError>(())
//! ```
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
pub use regions::{
    SafeRegions, SegmentationSettings, StepLimits, highest_surface, largest_riser_m,
    riser_clearance_m,
};
pub use swing::{SwingError, SwingSettings, SwingTrajectory};
