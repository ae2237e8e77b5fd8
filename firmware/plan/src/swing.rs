//! The swing-foot curve: the one evaluation of a swing path, used by the terrain crate's swing
//! planner (which chooses the apex and the hold), by the local MPC and by the WBC at its own
//! tick time.
//!
//! Shape: the x-y path is the straight segment from lift-off to touchdown, timed by a quintic
//! smoothstep over `[hold, 1 − hold]` of the normalised swing time (the foot lifts and lands
//! vertically during the holds); the height rises from the lift-off height to the apex over the
//! first half and descends to the touchdown height over the second, each half a quintic
//! smoothstep. Position, velocity and acceleration are continuous, velocity is zero at both
//! ends. Six numbers and two points describe it, so the plan message carries the curve itself
//! and the WBC evaluates it exactly at any tick instead of interpolating between plan nodes.

use nalgebra::{Vector2, Vector3};

/// Quintic smoothstep q(s) = 10s³ − 15s⁴ + 6s⁵ and its first two derivatives, s clamped to [0, 1].
#[inline]
fn quintic(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let s2 = s * s;
    (
        s2 * s * (10.0 - 15.0 * s + 6.0 * s2),
        30.0 * s2 * (1.0 - s) * (1.0 - s),
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )
}

/// One swing of one foot's contact point (world), plain data as the plan message carries it.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingCurve {
    /// Lift-off time, s.
    pub t_liftoff_s: f64,
    /// Touchdown time, s (> lift-off).
    pub t_touchdown_s: f64,
    /// Lift-off position (world), m.
    pub p_liftoff_m: [f64; 3],
    /// Touchdown position (world), m.
    pub p_touchdown_m: [f64; 3],
    /// Apex height (world z) reached at mid-swing, m.
    pub z_apex_m: f64,
    /// Fraction of the swing at each end with no x-y motion, in [0, 0.45).
    pub xy_hold: f64,
}

impl SwingCurve {
    /// A curve that stays at the origin (the value of unused message slots).
    pub const ZERO: Self = Self {
        t_liftoff_s: 0.0,
        t_touchdown_s: 0.0,
        p_liftoff_m: [0.0; 3],
        p_touchdown_m: [0.0; 3],
        z_apex_m: 0.0,
        xy_hold: 0.0,
    };

    /// Largest `xy_hold` (exclusive): the x-y motion needs a part of the swing to happen in.
    pub const MAX_XY_HOLD: f64 = 0.45;

    /// Swing duration, s.
    pub fn duration_s(&self) -> f64 {
        self.t_touchdown_s - self.t_liftoff_s
    }

    /// Normalised time τ ∈ [0, 1] of `t_s`; a NaN time reads as lift-off rather than spreading
    /// NaN into the WBC.
    #[inline]
    pub fn phase(&self, t_s: f64) -> f64 {
        let tau = (t_s - self.t_liftoff_s) / self.duration_s();
        if tau.is_nan() {
            0.0
        } else {
            tau.clamp(0.0, 1.0)
        }
    }

    /// (z, dz/dτ, d²z/dτ²) at normalised time τ, m.
    #[inline]
    pub fn height(&self, tau: f64) -> (f64, f64, f64) {
        let (z0, z1, za) = (self.p_liftoff_m[2], self.p_touchdown_m[2], self.z_apex_m);
        if tau <= 0.5 {
            let (q, dq, ddq) = quintic(2.0 * tau);
            (
                z0 + (za - z0) * q,
                (za - z0) * 2.0 * dq,
                (za - z0) * 4.0 * ddq,
            )
        } else {
            let (q, dq, ddq) = quintic(2.0 * tau - 1.0);
            (
                za + (z1 - za) * q,
                (z1 - za) * 2.0 * dq,
                (z1 - za) * 4.0 * ddq,
            )
        }
    }

    /// x-y progress (q, dq/dτ, d²q/dτ²) along the lift-off → touchdown segment: a quintic over
    /// `[hold, 1 − hold]`.
    #[inline]
    fn xy_progress(&self, tau: f64) -> (f64, f64, f64) {
        let span = 1.0 - 2.0 * self.xy_hold;
        let (q, dq, ddq) = quintic((tau - self.xy_hold) / span);
        (q, dq / span, ddq / (span * span))
    }

    fn xy_start(&self) -> Vector2<f64> {
        Vector2::new(self.p_liftoff_m[0], self.p_liftoff_m[1])
    }

    fn xy_delta(&self) -> Vector2<f64> {
        Vector2::new(self.p_touchdown_m[0], self.p_touchdown_m[1]) - self.xy_start()
    }

    /// x-y position at normalised time τ (world), m.
    #[inline]
    pub fn xy(&self, tau: f64) -> Vector2<f64> {
        let (q, _, _) = self.xy_progress(tau);
        self.xy_start() + self.xy_delta() * q
    }

    /// Position at `t_s` (world), m; clamped to the endpoints outside the swing.
    pub fn position(&self, t_s: f64) -> Vector3<f64> {
        let tau = self.phase(t_s);
        let xy = self.xy(tau);
        Vector3::new(xy.x, xy.y, self.height(tau).0)
    }

    /// Velocity at `t_s` (world), m/s; zero outside the swing.
    pub fn velocity(&self, t_s: f64) -> Vector3<f64> {
        if !(t_s >= self.t_liftoff_s && t_s <= self.t_touchdown_s) {
            return Vector3::zeros();
        }
        let tau = self.phase(t_s);
        let d = self.duration_s();
        let (_, dq, _) = self.xy_progress(tau);
        let dxy = self.xy_delta() * (dq / d);
        Vector3::new(dxy.x, dxy.y, self.height(tau).1 / d)
    }

    /// Acceleration at `t_s` (world), m/s²; zero outside the swing.
    pub fn acceleration(&self, t_s: f64) -> Vector3<f64> {
        if !(t_s >= self.t_liftoff_s && t_s <= self.t_touchdown_s) {
            return Vector3::zeros();
        }
        let tau = self.phase(t_s);
        let d2 = self.duration_s() * self.duration_s();
        let (_, _, ddq) = self.xy_progress(tau);
        let axy = self.xy_delta() * (ddq / d2);
        Vector3::new(axy.x, axy.y, self.height(tau).2 / d2)
    }

    /// True when the times and points are finite, touchdown follows lift-off and the hold is in
    /// range (what evaluation needs to give finite values).
    pub fn is_valid(&self) -> bool {
        let finite = [
            self.t_liftoff_s,
            self.t_touchdown_s,
            self.z_apex_m,
            self.xy_hold,
        ]
        .iter()
        .chain(self.p_liftoff_m.iter())
        .chain(self.p_touchdown_m.iter())
        .all(|v| v.is_finite());
        finite
            && self.t_touchdown_s > self.t_liftoff_s
            && (0.0..Self::MAX_XY_HOLD).contains(&self.xy_hold)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(hold: f64) -> SwingCurve {
        SwingCurve {
            t_liftoff_s: 1.0,
            t_touchdown_s: 1.3,
            p_liftoff_m: [0.0, 0.0, 0.1],
            p_touchdown_m: [0.3, 0.1, 0.2],
            z_apex_m: 0.28,
            xy_hold: hold,
        }
    }

    #[test]
    fn swing_curve_derivatives_match_finite_differences() {
        for c in [curve(0.0), curve(0.2)] {
            for t in [1.05, 1.11, 1.2, 1.27] {
                let h = 1e-6;
                let v_fd = (c.position(t + h) - c.position(t - h)) / (2.0 * h);
                let a_fd = (c.velocity(t + h) - c.velocity(t - h)) / (2.0 * h);
                assert!((v_fd - c.velocity(t)).norm() < 1e-6);
                assert!((a_fd - c.acceleration(t)).norm() < 1e-4);
            }
            assert_eq!(c.position(1.0), Vector3::new(0.0, 0.0, 0.1));
            assert_eq!(c.position(1.3), Vector3::new(0.3, 0.1, 0.2));
            assert!((c.position(1.15).z - 0.28).abs() < 1e-12);
            assert_eq!(c.position(f64::NAN), c.position(1.0));
            assert_eq!(c.velocity(f64::NAN), Vector3::zeros());
        }
        assert!(curve(0.1).is_valid());
        assert!(!curve(0.45).is_valid());
        assert!(!SwingCurve::ZERO.is_valid());
    }
}
