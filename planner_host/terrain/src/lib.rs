//! Terrain: height maps, safe planar regions, gait schedule, swing trajectories, projected footholds.
#![warn(missing_docs)]
