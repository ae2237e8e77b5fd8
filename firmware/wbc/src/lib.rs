//! Model-reference adaptive whole-body controller (MRA-WBC) of paper §III-C: the 800 Hz,
//! allocation-free core of the firmware that turns the local planner's output (optimized base
//! state and joint motion, ground-reaction forces F_opt, safe footholds, contact schedule) into
//! joint torques while compensating for a payload the model does not know.
//!
//! | module | role |
//! |---|---|
//! | [`lyapunov`] | A_m from K_P, K_D; P from A_mᵀP + PA_m = −Q_L |
//! | [`formulation`] | the WBC QP, one `formulate_*` per physical requirement; decision layout |
//! | [`qp`] | the dense Goldfarb–Idnani QP solver (fixed-size, warm start, status) |
//! | [`adaptation`] | θ̂ = α̂‖η‖ + β̂ with the projected adaptation laws |
//! | [`controller`] | [`MraWbc`]: reference model + reference WBC, adaptive WBC, hybrid motor command |
//! | [`settings`] | [`WbcSettings`] with documented defaults and tuning hints |
//! | [`testbed`] | a pinned-feet rigid-body plant and the payload stand scenario (tests, benchmarks) |
//!
//! ```no_run
//! use mra_wbc::{MraWbc, WbcReference, WbcSettings};
//! use quad_model::{Model, TangentVector};
//! let mut model = Model::go1();
//! model.add_base_point_mass(7.0, nalgebra::Vector3::zeros()); // payload share the WBC assumes
//! let mut wbc = MraWbc::new(&model, WbcSettings::default()).unwrap();
//! let q = model.standing_configuration(0.3);
//! let reference = WbcReference::standing(q, model.total_mass() * 9.81);
//! let out = wbc.tick(&q, &TangentVector::zeros(), &reference, 1.0 / 800.0);
//! let _torques = out.tau; // and out.command for the HAL
//! ```
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod adaptation;
pub mod controller;
pub mod formulation;
pub mod lyapunov;
pub mod qp;
pub mod settings;
pub mod testbed;

pub use controller::{MraWbc, WbcDiagnostics, WbcError, WbcOutput, WbcReference, WbcStatus};
pub use settings::{ClfMode, ClfRate, WbcSettings};
