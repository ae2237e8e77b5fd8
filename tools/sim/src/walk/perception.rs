//! The terrain as each robot's planners see it.
//!
//! On the robot the safe regions come from the terrain receiver: an elevation map built from
//! point clouds and segmented online (the paper's pipeline). That map lives in the robot's
//! odometry frame, the frame of its state estimate: a stone is mapped where the robot, with its
//! estimate of then, saw it. So the estimator's drift moves the map with the robot, and only the
//! drift since a stone was seen puts a foothold off it. A map given in the world frame would
//! instead put every foothold off by the whole drift since the start (several centimetres after
//! 4 m on flat ground, enough for two Aliengos to step onto a bar's edge and fall).
//!
//! [`TerrainReceiver`] emulates that receiver from the simulator's truth, as the simulated IMU
//! and encoders are: every `period_s` it registers the world's walkable tops in the robot's
//! odometry frame with the estimator's error of `lag_s` before (the time between seeing a stone
//! and stepping on it). It knows the terrain exactly otherwise: segmentation errors are the
//! terrain crate's own tests' business.

use std::collections::VecDeque;

use nalgebra::Vector2;
use terrain::{ConvexRegion, SafeRegions, TerrainError};

use super::WalkTerrain;

/// How the planners see the terrain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TerrainView {
    /// In the world frame, exact: as if the robot were localized in a known map.
    World,
    /// In the robot's odometry frame, as the robot's own terrain receiver maps it (module docs).
    Odometry {
        /// Time between two map updates, s.
        period_s: f64,
        /// Age of the estimator's error the map is registered with, s: how long before
        /// stepping on it the terrain was seen.
        lag_s: f64,
    },
}

impl TerrainView {
    /// A map updated at 10 Hz from terrain seen 1 s ahead (about 0.3 m at the walking tests'
    /// speeds, the near edge of what a robot's depth camera sees well).
    pub const RECEIVER: TerrainView = TerrainView::Odometry {
        period_s: 0.1,
        lag_s: 1.0,
    };
}

/// A planar pose: position (x, y, m) and yaw (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarPose {
    /// Position in x-y, m.
    pub xy: Vector2<f64>,
    /// Heading, rad.
    pub yaw: f64,
}

/// One robot's terrain receiver (module docs).
#[derive(Clone, Debug)]
pub struct TerrainReceiver {
    /// The walkable tops in the world frame, not yet shrunk.
    surfaces: Vec<ConvexRegion>,
    margin_m: f64,
    view: TerrainView,
    /// (time s, estimated pose, true pose), oldest first, back to `lag_s` ago.
    history: VecDeque<(f64, PlanarPose, PlanarPose)>,
    next_update_s: f64,
}

impl TerrainReceiver {
    /// A receiver of `terrain`'s walkable tops, each shrunk by `margin_m` into a safe region.
    pub fn new(
        terrain: &WalkTerrain,
        margin_m: f64,
        view: TerrainView,
    ) -> Result<Self, TerrainError> {
        if let TerrainView::Odometry { period_s, lag_s } = view
            && !(period_s.is_finite() && period_s > 0.0 && lag_s.is_finite() && lag_s >= 0.0)
        {
            return Err(TerrainError::InvalidSetting(
                "terrain view period_s / lag_s",
            ));
        }
        // The tops as the planners' own box model cuts them (a higher box hides a lower top),
        // and the slopes.
        let surfaces = terrain.surfaces()?;
        Ok(Self {
            surfaces,
            margin_m,
            view,
            history: VecDeque::new(),
            next_update_s: 0.0,
        })
    }

    /// The regions before any estimate exists: the world's (the estimator starts at the true
    /// start pose).
    pub fn initial(&self) -> Result<SafeRegions, TerrainError> {
        SafeRegions::from_polygons(self.surfaces.clone(), self.margin_m)
    }

    /// Records the estimated and true base pose at `t_s`; returns the new map when an update is
    /// due (never with [`TerrainView::World`]).
    pub fn observe(
        &mut self,
        t_s: f64,
        estimate: PlanarPose,
        truth: PlanarPose,
    ) -> Option<Result<SafeRegions, TerrainError>> {
        let TerrainView::Odometry { period_s, lag_s } = self.view else {
            return None;
        };
        self.history.push_back((t_s, estimate, truth));
        // Keep the newest pose at least `lag_s` old, and everything after it.
        while self.history.len() > 1 && self.history[1].0 <= t_s - lag_s {
            self.history.pop_front();
        }
        if t_s < self.next_update_s {
            return None;
        }
        self.next_update_s = t_s + period_s;
        let (_, est, tru) = self.history.front().copied()?;
        // World point w is seen at R(yaw_e − yaw_t)(w − p_t) + p_e.
        let yaw = est.yaw - tru.yaw;
        let (s, c) = yaw.sin_cos();
        let turned = Vector2::new(c * tru.xy.x - s * tru.xy.y, s * tru.xy.x + c * tru.xy.y);
        let translation = est.xy - turned;
        let moved: Option<Vec<ConvexRegion>> = self
            .surfaces
            .iter()
            .map(|r| r.moved(yaw, &translation))
            .collect();
        Some(match moved {
            Some(moved) => SafeRegions::from_polygons(moved, self.margin_m),
            None => Err(TerrainError::NonFinite(
                "base pose of the terrain registration",
            )),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, yaw: f64) -> PlanarPose {
        PlanarPose {
            xy: Vector2::new(x, y),
            yaw,
        }
    }

    fn bars() -> WalkTerrain {
        WalkTerrain::Bars(terrain::scenarios::SteppingBars::paper(1.0, 5, -1.0, 1.0))
    }

    #[test]
    fn the_odometry_map_moves_with_the_estimate_of_lag_ago() {
        let view = TerrainView::Odometry {
            period_s: 0.1,
            lag_s: 0.5,
        };
        let mut rx = TerrainReceiver::new(&bars(), 0.05, view).unwrap();
        let world = rx.initial().unwrap();
        let truth = pose(1.0, 0.2, 0.1);
        // The estimate 3 cm ahead and 0.02 rad turned from the truth, constant.
        let est = pose(1.03, 0.2, 0.12);
        let mut last = None;
        for k in 0..=10 {
            if let Some(map) = rx.observe(0.1 * k as f64, est, truth) {
                last = Some(map.unwrap());
            }
        }
        let map = last.unwrap();
        assert_eq!(map.len(), world.len());
        // A world point at the truth's base is seen at the estimate's.
        let (s, c) = 0.02_f64.sin_cos();
        for (r_world, r_map) in world.regions().iter().zip(map.regions()) {
            for p in [Vector2::new(1.2, 0.1), Vector2::new(2.0, -0.3)] {
                let d = p - truth.xy;
                let seen = est.xy + Vector2::new(c * d.x - s * d.y, s * d.x + c * d.y);
                let diff = r_map.signed_distance(&seen) - r_world.signed_distance(&p);
                assert!(diff.abs() < 1e-9, "{diff}");
            }
        }
    }

    #[test]
    fn the_map_lags_the_estimate() {
        let view = TerrainView::Odometry {
            period_s: 0.1,
            lag_s: 1.0,
        };
        let mut rx = TerrainReceiver::new(&bars(), 0.0, view).unwrap();
        let world = rx.initial().unwrap();
        let probe = Vector2::new(0.5, 0.0);
        let mut shift_seen = Vec::new();
        // The estimate drifts +1 cm/s in x while the truth stands.
        for k in 0..=30 {
            let t = 0.1 * k as f64;
            if let Some(map) = rx.observe(t, pose(0.01 * t, 0.0, 0.0), pose(0.0, 0.0, 0.0)) {
                let map = map.unwrap();
                let r = world
                    .regions()
                    .iter()
                    .position(|r| r.contains(&probe, 0.0))
                    .unwrap();
                // How far the region's near edge moved in x, seen from inside.
                let shift = world.regions()[r].signed_distance(&probe)
                    - map.regions()[r].signed_distance(&probe);
                shift_seen.push((t, shift));
            }
        }
        for (t, shift) in shift_seen {
            let expected = 0.01 * (t - 1.0).max(0.0);
            assert!(
                (shift.abs() - expected).abs() < 1e-9,
                "t {t}: {shift} vs {expected}"
            );
        }
    }

    #[test]
    fn the_world_view_never_updates_and_bad_settings_are_refused() {
        let mut rx = TerrainReceiver::new(&bars(), 0.05, TerrainView::World).unwrap();
        assert!(
            rx.observe(0.0, pose(1.0, 0.0, 0.0), pose(0.0, 0.0, 0.0))
                .is_none()
        );
        for (period_s, lag_s) in [(0.0, 1.0), (f64::NAN, 1.0), (0.1, -1.0)] {
            let view = TerrainView::Odometry { period_s, lag_s };
            assert!(TerrainReceiver::new(&bars(), 0.05, view).is_err());
        }
    }
}
