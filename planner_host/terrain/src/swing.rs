//! Swing-foot trajectories from liftoff to touchdown that clear the terrain in between.
//!
//! The curve's shape and its evaluation are `robot_plan::SwingCurve`'s (the plan message carries
//! it to the WBC); this module chooses its apex and hold so that it clears the terrain.
//!
//! Why this design: the x-y path is the straight segment from liftoff to touchdown timed by a
//! quintic smoothstep (after a short vertical lift and before a short vertical landing, the
//! `xy_hold`), and the height rises to an apex at mid-swing and descends, each half a
//! quintic — position, velocity and acceleration are continuous and zero-velocity at both ends,
//! which the WBC's swing task tracks without kicks. Clearance is *verified*, not hoped for: the
//! path is cut into intervals on which the height is monotone, and over each interval the foot
//! disk swept along its x-y chord must stay above the terrain's conservative obstacle model
//! ([`SafeRegions::max_height_in_disk`]) by the clearance (faded in near the endpoints, where the
//! foot is on its own stone). When it does not, the apex is raised by the worst deficit and the
//! check repeats; if even the highest allowed apex clips, a status says so. Because every point
//! of an interval is at least as high as the lower end of the interval and inside the swept disk,
//! the check holds for the continuous path, not only at samples.

use crate::SafeRegions;
use nalgebra::Vector3;
use robot_plan::SwingCurve;
use std::fmt;

/// Tunables of [`SwingTrajectory::plan`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingSettings {
    /// Apex above the higher endpoint (m) before any terrain raises it. Default 0.08.
    pub apex_height_m: f64,
    /// Highest apex above the higher endpoint (m) the planner may use. Default 0.35.
    pub max_apex_height_m: f64,
    /// Clearance (m) kept above obstacles away from the endpoints. Default 0.03.
    pub clearance_m: f64,
    /// Foot radius (m): terrain within this x-y distance counts. Default 0.02 (Unitree feet).
    pub foot_radius_m: f64,
    /// x-y distance (m) from an endpoint over which the clearance fades in. Default 0.05.
    pub ramp_distance_m: f64,
    /// Fraction of the swing at each end during which the foot moves only vertically, in
    /// [0, 0.45). Default 0.1. The planner tries larger holds (up to 0.35) when raising the apex
    /// alone cannot clear an edge next to an endpoint.
    pub xy_hold: f64,
    /// Monotone intervals checked per half swing. Default 32.
    pub intervals_per_half: usize,
}

impl Default for SwingSettings {
    fn default() -> Self {
        Self {
            apex_height_m: 0.08,
            max_apex_height_m: 0.35,
            clearance_m: 0.03,
            foot_radius_m: 0.02,
            ramp_distance_m: 0.05,
            xy_hold: 0.1,
            intervals_per_half: 32,
        }
    }
}

/// Why no swing trajectory was produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SwingError {
    /// Non-finite endpoint or time, touchdown not after liftoff, or settings out of range.
    InvalidInput,
    /// Even the highest allowed apex leaves the foot below the terrain plus clearance; the worst
    /// deficit (m) at that apex.
    CannotClear {
        /// Worst height deficit (m).
        deficit_m: f64,
    },
}

impl fmt::Display for SwingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidInput => write!(f, "invalid swing endpoints, times or settings"),
            Self::CannotClear { deficit_m } => {
                write!(
                    f,
                    "swing cannot clear the terrain (deficit {deficit_m:.3} m at the highest apex)"
                )
            }
        }
    }
}

impl std::error::Error for SwingError {}

/// A swing of one foot (the contact point) from liftoff to touchdown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingTrajectory {
    /// Liftoff position (m, world).
    pub p_liftoff: Vector3<f64>,
    /// Touchdown position (m, world).
    pub p_touchdown: Vector3<f64>,
    /// Liftoff time (s).
    pub t_liftoff_s: f64,
    /// Touchdown time (s).
    pub t_touchdown_s: f64,
    /// Apex height (m, world z) reached at mid-swing.
    pub z_apex: f64,
    /// Fraction of the swing at each end with no x-y motion (lift straight up, land straight
    /// down), in [0, 0.45).
    pub xy_hold: f64,
}

impl SwingTrajectory {
    /// A swing with its apex `apex_height_m` above the higher endpoint, without any terrain check.
    pub fn new(
        p_liftoff: Vector3<f64>,
        p_touchdown: Vector3<f64>,
        t_liftoff_s: f64,
        t_touchdown_s: f64,
        apex_height_m: f64,
    ) -> Result<Self, SwingError> {
        let finite = p_liftoff
            .iter()
            .chain(p_touchdown.iter())
            .all(|v| v.is_finite())
            && t_liftoff_s.is_finite()
            && t_touchdown_s.is_finite()
            && apex_height_m.is_finite();
        if !finite || t_touchdown_s <= t_liftoff_s || apex_height_m < 0.0 {
            return Err(SwingError::InvalidInput);
        }
        let z_apex = p_liftoff.z.max(p_touchdown.z) + apex_height_m;
        Ok(Self {
            p_liftoff,
            p_touchdown,
            t_liftoff_s,
            t_touchdown_s,
            z_apex,
            xy_hold: 0.0,
        })
    }

    /// A swing whose path clears `terrain` (see the module docs): the apex starts at
    /// `settings.apex_height_m` and is raised until the check passes.
    pub fn plan(
        p_liftoff: Vector3<f64>,
        p_touchdown: Vector3<f64>,
        t_liftoff_s: f64,
        t_touchdown_s: f64,
        terrain: &SafeRegions,
        settings: &SwingSettings,
    ) -> Result<Self, SwingError> {
        let s = settings;
        let valid = s.apex_height_m >= 0.0
            && s.max_apex_height_m >= s.apex_height_m
            && s.max_apex_height_m.is_finite()
            && s.clearance_m >= 0.0
            && s.clearance_m.is_finite()
            && s.foot_radius_m >= 0.0
            && s.foot_radius_m.is_finite()
            && s.ramp_distance_m > 0.0
            && s.ramp_distance_m.is_finite()
            && s.intervals_per_half >= 1
            && (0.0..0.45).contains(&s.xy_hold);
        if !valid {
            return Err(SwingError::InvalidInput);
        }
        let mut traj = Self::new(
            p_liftoff,
            p_touchdown,
            t_liftoff_s,
            t_touchdown_s,
            s.apex_height_m,
        )?;
        let z_top = p_liftoff.z.max(p_touchdown.z);
        // Where the obstacle model itself reaches above an endpoint (its cell is an edge, a slope
        // cell evaluated a bit off), that excess is the foot's own stone: forgive it near there.
        let excess = |p: &Vector3<f64>| {
            terrain
                .max_height_in_disk(&p.xy(), s.foot_radius_m)
                .map_or(0.0, |h| (h - p.z).max(0.0))
        };
        let (e0, e1) = (excess(&p_liftoff), excess(&p_touchdown));
        let mut worst = f64::INFINITY;
        // Raising the apex first keeps the motion smooth; a longer vertical hold at the ends is
        // for edges right next to liftoff or touchdown, which no apex clears while moving.
        for hold in [s.xy_hold, 0.2, 0.3, 0.35] {
            if hold < s.xy_hold {
                continue;
            }
            traj.xy_hold = hold;
            traj.z_apex = z_top + s.apex_height_m;
            for _ in 0..64 {
                let deficit = traj.worst_deficit(terrain, s, e0, e1);
                // A nanometre of slack absorbs the rounding of box tops and plane heights.
                if deficit <= 1e-9 {
                    return Ok(traj);
                }
                worst = worst.min(deficit);
                if traj.z_apex >= z_top + s.max_apex_height_m {
                    break;
                }
                // The apex lifts the profile by at most its own change, so raising it by the
                // deficit (plus a little) is the smallest step that can fix the worst interval.
                traj.z_apex = (traj.z_apex + deficit + 1e-3).min(z_top + s.max_apex_height_m);
            }
        }
        Err(SwingError::CannotClear { deficit_m: worst })
    }

    /// Swing duration (s).
    pub fn duration_s(&self) -> f64 {
        self.t_touchdown_s - self.t_liftoff_s
    }

    /// The curve this swing follows: its evaluation is `robot_plan`'s, shared with the plan
    /// message the WBC evaluates, so planner and controller cannot disagree on the path.
    pub fn curve(&self) -> SwingCurve {
        SwingCurve {
            t_liftoff_s: self.t_liftoff_s,
            t_touchdown_s: self.t_touchdown_s,
            p_liftoff_m: self.p_liftoff.into(),
            p_touchdown_m: self.p_touchdown.into(),
            z_apex_m: self.z_apex,
            xy_hold: self.xy_hold,
        }
    }

    /// Position (m, world) at time `t` (s), clamped to the endpoints outside the swing.
    pub fn position(&self, t: f64) -> Vector3<f64> {
        self.curve().position(t)
    }

    /// Velocity (m/s) at `t`; zero outside the swing.
    pub fn velocity(&self, t: f64) -> Vector3<f64> {
        self.curve().velocity(t)
    }

    /// Acceleration (m/s²) at `t`; zero outside the swing.
    pub fn acceleration(&self, t: f64) -> Vector3<f64> {
        self.curve().acceleration(t)
    }

    /// Worst `required − available` height (m) over the monotone intervals; ≤ 0 means clear.
    fn worst_deficit(&self, terrain: &SafeRegions, s: &SwingSettings, e0: f64, e1: f64) -> f64 {
        let curve = self.curve();
        let n = 2 * s.intervals_per_half;
        let (a, b) = (self.p_liftoff.xy(), self.p_touchdown.xy());
        let mut worst = f64::NEG_INFINITY;
        for k in 0..n {
            let (t0, t1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            let (p0, p1) = (curve.xy(t0), curve.xy(t1));
            let mid = 0.5 * (p0 + p1);
            let sweep = s.foot_radius_m + 0.5 * (p1 - p0).norm();
            let z_low = curve.height(t0).0.min(curve.height(t1).0);
            let Some(h) = terrain.max_height_in_disk(&mid, sweep) else {
                continue;
            };
            // Distance from the endpoints of the part of the chord nearest to them.
            let d0 = (p0 - a).norm().min((p1 - a).norm());
            let d1 = (p0 - b).norm().min((p1 - b).norm());
            let fade0 = (d0 / s.ramp_distance_m).min(1.0);
            let fade1 = (d1 / s.ramp_distance_m).min(1.0);
            let required =
                h + s.clearance_m * fade0.min(fade1) - e0 * (1.0 - fade0) - e1 * (1.0 - fade1);
            worst = worst.max(required - z_low);
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_apex_and_derivatives() {
        let a = Vector3::new(0.0, 0.0, 0.1);
        let b = Vector3::new(0.3, 0.1, 0.2);
        let s = SwingTrajectory::new(a, b, 1.0, 1.3, 0.08).unwrap();
        assert!((s.position(1.0) - a).norm() < 1e-12);
        assert!((s.position(1.3) - b).norm() < 1e-12);
        assert!((s.position(1.15).z - 0.28).abs() < 1e-12);
        assert!(s.velocity(1.0).norm() < 1e-12 && s.velocity(1.3).norm() < 1e-12);
        // Finite differences of position and velocity.
        let held = SwingTrajectory { xy_hold: 0.2, ..s };
        for (traj, t) in [(s, 1.07), (s, 1.21), (held, 1.07), (held, 1.25)] {
            let h = 1e-6;
            let v_fd = (traj.position(t + h) - traj.position(t - h)) / (2.0 * h);
            let a_fd = (traj.velocity(t + h) - traj.velocity(t - h)) / (2.0 * h);
            assert!((v_fd - traj.velocity(t)).norm() < 1e-6);
            assert!((a_fd - traj.acceleration(t)).norm() < 1e-4);
        }
        // During the hold the foot only rises.
        assert_eq!(held.position(1.03).xy(), a.xy());
        assert!(held.position(1.03).z > a.z);
        assert!(SwingTrajectory::new(a, b, 1.0, 1.0, 0.08).is_err());
        // No NaN out for a NaN time.
        assert_eq!(s.position(f64::NAN), a);
        assert_eq!(s.velocity(f64::NAN), Vector3::zeros());
        assert_eq!(s.acceleration(f64::NAN), Vector3::zeros());
    }
}
