//! MuJoCo world behind the HAL: two quadrupeds, a rod, a payload, stepping stones.
//!
//! The mission is judged in closed loop against an independent physics engine, so this crate
//! builds a MuJoCo world from a [`Scenario`] (terrain boxes and ramps, obstacles, one or two Unitree
//! robots from `quad_model`'s own numbers, the rod with two rotational DOF at each end closing
//! the loop, a payload whose true mass the controllers do not know, a seeded random force on it)
//! and puts each robot behind the [`hal::Hal`] trait ([`World::robot`]), so the firmware code that
//! drives hardware drives the simulation. [`udp`] serves a simulated robot over Unitree's UDP wire
//! protocol on loopback, for the unchanged Unitree backend.
//!
//! Layout: [`scenario`] (the description, validated once), [`robot`] (kinds and their numbers),
//! [`convention`] (MuJoCo's (w, x, y, z) quaternions to the project's (x, y, z, w)),
//! [`mjcf`] (MJCF text generation), [`world`] (stepping, motor model, sensors, ground truth),
//! [`udp`] (loopback Unitree wire serving) and [`serve_args`] (its binary's command line),
//! [`stand`] (the MRA-WBC team-stand comparison run by `src/bin/stand.rs` and its test), [`walk`]
//! (the walking loop: local MPC on its own thread per robot → MRA-WBC → safety layer, lockstep
//! with the physics).
//!
//! Timing: control (HAL) ticks at 800 Hz like the WBC, two MuJoCo steps of 0.625 ms per tick
//! (`implicitfast` integrator, elliptic friction cones); the motor law runs at every physics step.
//! [`World::step`] is lockstep: nothing depends on wall time, and a run is a pure function of its
//! [`Scenario`] and seed (tested by hashing the state, in one process and across two).
//!
//! Ground truth for metrics ([`World`]): base poses and Pinocchio-convention `(q, v)`
//! ([`World::robot_q_v`]), payload pose, rod length error, foot forces and contacts, every
//! touchdown, contacts of non-foot geometry, and the minimum distance from any robot/rod/payload
//! geom to any obstacle (MuJoCo's `mj_geomDistance`).
//!
//! Not modelled: robot–robot and robot–rod collisions (movers only collide with the static world),
//! motor temperature (reported as 30 °C), and the teams start level with yaw 0 and the rod along
//! world y (robot 0 on the +y side, as `global_mpc::TeamGeometry`).
//!
//! Build: mujoco-rs links against `libmujoco.so` found through `MUJOCO_DYNAMIC_LINK_DIR`
//! (`export MUJOCO_DYNAMIC_LINK_DIR=$(bash tools/setup/mujoco.sh)`); `build.rs` bakes that folder
//! into the binaries' rpath, so they also run without `LD_LIBRARY_PATH`.
#![warn(missing_docs)]

pub mod convention;
pub mod mjcf;
pub mod robot;
pub mod scenario;
pub mod serve_args;
pub mod stand;
pub mod udp;
pub mod walk;
pub mod world;

pub use robot::RobotKind;
pub use scenario::{
    ForceSpec, Obstacle, PayloadSpec, PhysicsSpec, Ramp, RobotSpec, RodSpec, Scenario,
    ScenarioError, SensorSpec, TeamSpec, TerrainBox, stepping_stone_row,
};
pub use stand::{StandConfig, StandReport, run_stand};
pub use world::{Clearance, SimRobot, Touchdown, World};
