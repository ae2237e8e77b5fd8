//! The routes of the walking tests (the route type itself is the planner's,
//! [`local_mpc::route`]).

pub use local_mpc::route::{MAX_SEGMENTS, Route, RouteError, RouteSegment};

/// Test 4b's legs, also the closed-loop benchmark's: a second standing, 4 m forward at 0.3 m/s,
/// a 90° turn on the spot at 0.5 rad/s, 2 m sideways (to the left) at 0.3 m/s, a second standing.
pub fn forward_turn_sideways() -> Vec<RouteSegment> {
    vec![
        RouteSegment::hold(1.0),
        RouteSegment::straight([1.0, 0.0], 4.0, 0.3),
        RouteSegment::turn(core::f64::consts::FRAC_PI_2, 0.5),
        RouteSegment::straight([0.0, 1.0], 2.0, 0.3),
        RouteSegment::hold(1.0),
    ]
}

/// Test 4d's legs, also the closed-loop benchmark's: a second standing, 4 m forward at 0.3 m/s
/// on flat ground, 4.2 m on at 0.2 m/s (over [`super::WalkTerrain::bars_after_4_m`]'s bars),
/// a second standing.
pub fn flat_then_bars() -> Vec<RouteSegment> {
    vec![
        RouteSegment::hold(1.0),
        RouteSegment::straight([1.0, 0.0], 4.0, 0.3),
        RouteSegment::straight([1.0, 0.0], 4.2, 0.2),
        RouteSegment::hold(1.0),
    ]
}
