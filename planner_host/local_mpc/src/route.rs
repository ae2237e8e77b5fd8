//! The commanded motion of a walking test: a start pose and a list of legs, each a constant
//! body-frame velocity and yaw rate held for a duration; the base stays level at its start
//! height. [`Route::at`] integrates it in closed form, so the target is exact at any time the
//! MPC asks for (its 3 s horizon reaches past the end, where the robot holds the last pose).

use crate::RobotTarget;
use nalgebra::Vector3;

/// One leg of a route.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RouteSegment {
    /// Duration, s.
    pub duration_s: f64,
    /// Velocity in the heading frame (forward, left), m/s.
    pub velocity_body: [f64; 2],
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
}

impl RouteSegment {
    /// Standing still for `duration_s`.
    pub fn hold(duration_s: f64) -> Self {
        Self {
            duration_s,
            velocity_body: [0.0; 2],
            yaw_rate: 0.0,
        }
    }

    /// Walking `distance_m` straight along the heading-frame direction `(forward, left)` (a unit
    /// vector) at `speed_m_s`.
    pub fn straight(direction: [f64; 2], distance_m: f64, speed_m_s: f64) -> Self {
        Self {
            duration_s: distance_m / speed_m_s,
            velocity_body: [direction[0] * speed_m_s, direction[1] * speed_m_s],
            yaw_rate: 0.0,
        }
    }

    /// Turning on the spot by `angle_rad` at `rate_rad_s` (> 0).
    pub fn turn(angle_rad: f64, rate_rad_s: f64) -> Self {
        Self {
            duration_s: angle_rad.abs() / rate_rad_s,
            velocity_body: [0.0; 2],
            yaw_rate: rate_rad_s * angle_rad.signum(),
        }
    }
}

/// Most legs a route holds (fixed, so a route is a plain `Copy` value a thread can own).
pub const MAX_SEGMENTS: usize = 8;

/// A start pose and its legs (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Route {
    start: Vector3<f64>,
    start_yaw: f64,
    segments: [RouteSegment; MAX_SEGMENTS],
    len: usize,
}

/// Why a route was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RouteError {
    /// More than [`MAX_SEGMENTS`] legs.
    TooManySegments,
    /// A non-finite number or a negative duration.
    BadValue,
}

impl core::fmt::Display for RouteError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RouteError::TooManySegments => write!(f, "a route holds at most {MAX_SEGMENTS} legs"),
            RouteError::BadValue => write!(f, "a route leg is not finite or lasts < 0 s"),
        }
    }
}

impl std::error::Error for RouteError {}

impl Route {
    /// From the base position `start` (world, m) and heading `start_yaw` (rad) through `legs`.
    pub fn new(
        start: Vector3<f64>,
        start_yaw: f64,
        legs: &[RouteSegment],
    ) -> Result<Self, RouteError> {
        if legs.len() > MAX_SEGMENTS {
            return Err(RouteError::TooManySegments);
        }
        let finite = start.iter().all(|x| x.is_finite())
            && start_yaw.is_finite()
            && legs.iter().all(|s| {
                s.duration_s.is_finite()
                    && s.duration_s >= 0.0
                    && s.yaw_rate.is_finite()
                    && s.velocity_body.iter().all(|x| x.is_finite())
            });
        if !finite {
            return Err(RouteError::BadValue);
        }
        let mut segments = [RouteSegment::hold(0.0); MAX_SEGMENTS];
        segments[..legs.len()].copy_from_slice(legs);
        Ok(Self {
            start,
            start_yaw,
            segments,
            len: legs.len(),
        })
    }

    /// Heading at the start, rad.
    pub fn start_yaw(&self) -> f64 {
        self.start_yaw
    }

    /// The legs.
    pub fn segments(&self) -> &[RouteSegment] {
        &self.segments[..self.len]
    }

    /// Total duration, s.
    pub fn duration_s(&self) -> f64 {
        self.segments().iter().map(|s| s.duration_s).sum()
    }

    /// The target at `t_s` (t = 0 at the start; before it the start pose, after the end the
    /// final pose, at rest). A NaN time reads the start.
    pub fn at(&self, t_s: f64) -> RobotTarget {
        let mut p = self.start;
        let mut yaw = self.start_yaw;
        let mut left = if t_s.is_nan() { 0.0 } else { t_s.max(0.0) };
        for s in self.segments() {
            let tau = left.min(s.duration_s);
            let [vx, vy] = s.velocity_body;
            // ∫₀^τ R(ψ₀ + w s) v_b ds, exactly (the limit w → 0 is the straight line).
            let w = s.yaw_rate;
            let (c0, s0) = (yaw.cos(), yaw.sin());
            let (int_c, int_s) = if w.abs() > 1e-12 {
                let y1 = yaw + w * tau;
                ((y1.sin() - s0) / w, (c0 - y1.cos()) / w)
            } else {
                (c0 * tau, s0 * tau)
            };
            p += Vector3::new(vx * int_c - vy * int_s, vx * int_s + vy * int_c, 0.0);
            yaw += w * tau;
            if left < s.duration_s {
                let (c, sn) = (yaw.cos(), yaw.sin());
                return RobotTarget {
                    p,
                    theta: Vector3::new(0.0, 0.0, yaw),
                    v: Vector3::new(vx * c - vy * sn, vx * sn + vy * c, 0.0),
                    omega: Vector3::new(0.0, 0.0, w),
                };
            }
            left -= s.duration_s;
        }
        RobotTarget {
            p,
            theta: Vector3::new(0.0, 0.0, yaw),
            v: Vector3::zeros(),
            omega: Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn route_position_is_the_integral_of_its_velocity() {
        let route = Route::new(
            Vector3::new(0.5, -0.2, 0.28),
            0.3,
            &[
                RouteSegment::straight([1.0, 0.0], 1.2, 0.3),
                RouteSegment {
                    duration_s: 2.0,
                    velocity_body: [0.2, 0.1],
                    yaw_rate: 0.4,
                },
                RouteSegment::turn(core::f64::consts::FRAC_PI_2, 0.5),
                RouteSegment::straight([0.0, 1.0], 0.6, 0.3),
            ],
        )
        .unwrap();
        let h = 1e-5;
        let mut t = 0.013;
        while t < route.duration_s() + 1.0 {
            let (a, b, c) = (route.at(t - h), route.at(t), route.at(t + h));
            let fd_v = (c.p - a.p) / (2.0 * h);
            let fd_w = (c.theta[2] - a.theta[2]) / (2.0 * h);
            assert!((fd_v - b.v).norm() < 1e-6, "t {t}: {fd_v} vs {}", b.v);
            assert!((fd_w - b.omega[2]).abs() < 1e-6, "t {t}");
            assert_eq!(b.p[2], 0.28);
            t += 0.097;
        }
        // After the end: at rest, at the final pose.
        let end = route.at(1e3);
        assert_eq!(end.v, Vector3::zeros());
        assert!((end.theta[2] - (0.3 + 0.8 + core::f64::consts::FRAC_PI_2)).abs() < 1e-12);
        // The first leg is 1.2 m along the start heading.
        let p1 = route.at(4.0).p;
        assert!(
            (p1 - Vector3::new(0.5 + 1.2 * 0.3f64.cos(), -0.2 + 1.2 * 0.3f64.sin(), 0.28)).norm()
                < 1e-12
        );
    }
}
