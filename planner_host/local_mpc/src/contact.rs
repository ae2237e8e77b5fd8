//! The contact plan the MPC honours: when each leg swings, along which path, and where it must land.
//!
//! The MPC does not decide the gait or the footholds (the terrain crate's gait schedule and
//! foothold projection do, see [`crate::footsteps`]); it consumes them through this plain data
//! structure, so the optimization can be tested on any schedule. A leg is in stance whenever it is
//! not inside one of its swings.

use nalgebra::{Vector2, Vector3};
use quad_model::N_LEGS;
use robot_plan::SwingCurve;

/// Where a swing must end: the projected foothold and the convex safe region around it.
#[derive(Clone, Debug, PartialEq)]
pub struct Touchdown {
    /// Projected safe foothold `p_proj` (world), m.
    pub p_proj: Vector3<f64>,
    /// Index of the safe region it lies in.
    pub region: usize,
    /// Region as half-planes `a·p_xy ≤ b` (world x-y), already shrunk by the safety margin.
    pub half_planes: Vec<(Vector2<f64>, f64)>,
}

impl Touchdown {
    /// Largest violation `max(a·p_xy − b)` over the half-planes (≤ 0 inside), m for unit `a`.
    pub fn violation(&self, p_xy: &Vector2<f64>) -> f64 {
        self.half_planes
            .iter()
            .map(|(a, b)| a.dot(p_xy) - b)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// One swing of one leg.
#[derive(Clone, Debug)]
pub struct Swing {
    /// Lift-off time, s.
    pub liftoff_s: f64,
    /// Touchdown time, s (> lift-off).
    pub touchdown_s: f64,
    /// The foot contact point's reference path between the two (the terrain crate plans it so
    /// that it clears the terrain; the plan message carries it to the WBC as is).
    pub path: SwingCurve,
    /// The landing target.
    pub touchdown: Touchdown,
}

/// Errors of a malformed contact plan.
#[derive(Clone, Debug, PartialEq)]
pub enum ContactPlanError {
    /// A swing of `leg` ends before it starts, or overlaps (or precedes) the previous one.
    Unordered {
        /// Leg index (FR, FL, RR, RL).
        leg: usize,
    },
    /// A swing has a non-finite time or target.
    NonFinite {
        /// Leg index.
        leg: usize,
    },
}

impl core::fmt::Display for ContactPlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ContactPlanError::Unordered { leg } => write!(f, "swings of leg {leg} are not ordered"),
            ContactPlanError::NonFinite { leg } => write!(f, "a swing of leg {leg} is not finite"),
        }
    }
}

impl std::error::Error for ContactPlanError {}

/// Swings of each leg (FR, FL, RR, RL), in time order; stance everywhere else.
#[derive(Clone, Debug, Default)]
pub struct ContactPlan {
    /// Per leg, its swings sorted by time and disjoint.
    pub swings: [Vec<Swing>; N_LEGS],
}

impl ContactPlan {
    /// All legs in stance.
    pub fn stance() -> Self {
        Self::default()
    }

    /// Checks ordering and finiteness.
    pub fn validate(&self) -> Result<(), ContactPlanError> {
        for (leg, swings) in self.swings.iter().enumerate() {
            let mut last_end = f64::NEG_INFINITY;
            for s in swings {
                let finite = s.liftoff_s.is_finite()
                    && s.touchdown_s.is_finite()
                    && s.touchdown.p_proj.iter().all(|v| v.is_finite())
                    && s.touchdown
                        .half_planes
                        .iter()
                        .all(|(a, b)| a.iter().all(|v| v.is_finite()) && b.is_finite());
                if !finite {
                    return Err(ContactPlanError::NonFinite { leg });
                }
                if s.touchdown_s <= s.liftoff_s || s.liftoff_s < last_end {
                    return Err(ContactPlanError::Unordered { leg });
                }
                last_end = s.touchdown_s;
            }
        }
        Ok(())
    }

    /// The swing of `leg` whose open interval `(lift-off, touchdown)` contains `t_s`.
    pub fn swing_at(&self, leg: usize, t_s: f64) -> Option<&Swing> {
        self.swings[leg]
            .iter()
            .find(|s| s.liftoff_s < t_s && t_s < s.touchdown_s)
    }

    /// True when `leg` is on the ground at `t_s`.
    pub fn in_contact(&self, leg: usize, t_s: f64) -> bool {
        self.swing_at(leg, t_s).is_none()
    }

    /// The first swing of `leg` that has not touched down at `t_s`.
    pub fn next_swing(&self, leg: usize, t_s: f64) -> Option<&Swing> {
        self.swings[leg].iter().find(|s| s.touchdown_s > t_s)
    }
}
