//! Model-reference adaptive whole-body controller (MRA-WBC) of paper §III-C: the 800 Hz,
//! allocation-free core of the firmware that turns the local planner's output (optimized base
//! state and joint motion, ground-reaction forces F_opt, safe footholds, contact schedule) into
//! joint torques while compensating for a payload the model does not know.
//!
//! | module | role |
//! |---|---|
//! | [`lyapunov`] | A_m from K_P, K_D; P from A_mᵀP + PA_m = −Q_L |
//! | [`formulation`] | the WBC QP, one `formulate_*` per physical requirement; decision layout |
//! | [`elimination`] | the floating-base equalities solved for μ_b: the QP the solver is given (13 variables, no equality) |
//! | [`qp`] | the dense Goldfarb–Idnani QP solver (fixed-size, warm start, status) |
//! | [`adaptation`] | θ̂ = α̂‖η‖ + β̂ with the projected adaptation laws |
//! | [`messages`] | what a tick takes and returns: [`WbcReference`], [`WbcOutput`], [`WbcDiagnostics`], [`WbcStatus`], [`WbcError`] |
//! | [`controller`] | [`MraWbc`]: the tick wiring reference model + reference WBC, adaptation, adaptive WBC, hybrid motor command |
//! | [`settings`] | [`WbcSettings`] with documented defaults and tuning hints |
//! | [`stance`] | the plan's stance-leg joint rates and accelerations made consistent with contact |
//! | `testbed` | a pinned-feet rigid-body plant and the payload stand scenario (tests, benchmarks; feature `testbed`, off by default) |
//!
//! # Decisions (where the paper leaves room)
//!
//! - **Error coordinates**: e = q ⊖ q_opt with `quad_model::difference` (SE(3) log on the base:
//!   the orientation error is a rotation vector), ė = v − v_opt. Swing-leg joints are left out of
//!   η; the swing-foot task steers them (the planner plans feet, not swing-leg joint angles).
//! - **QP size**: τ, the stance legs' joint accelerations and the swing legs' forces are
//!   eliminated exactly, leaving 19 variables and 6 equalities (see [`formulation`]), and the six
//!   floating-base equalities are then solved for μ_b, so the solver sees 13 variables and no
//!   equality ([`elimination`]); stance feet are therefore held by a hard constraint, and torque
//!   limits remain exact inequalities.
//! - **Friction**: 4-sided pyramid inscribed in the cone (μ/√2), plus min/max normal force.
//! - **CLF infeasibility**: by default Ψ_clf ≤ δ with a penalized slack δ ≥ 0 (status
//!   [`WbcStatus::ClfRelaxed`]); [`ClfMode::Hard`] makes an unattainable CLF an infeasible QP.
//!   Any QP without a solution (and any bad input) yields the *safe command*: zero torque with a
//!   motor PD towards q_opt's joints ([`WbcSettings::safe_kp`], [`WbcSettings::safe_kd`]).
//! - **Adaptation**: θ̂ acts on the 6 floating-base rows as in the paper; the stance joints'
//!   rows of ν̈_ff are completed so the feet stay put under it ([`stance`]), otherwise the
//!   μ-cost would cancel it. The reference model is the nominal robot's *state*, driven by the
//!   reference WBC and integrated at the loop rate, so jumps of the plan do not appear as η̃.
//! - **Solver**: Goldfarb–Idnani dual active set on inline storage; the warm start orders the
//!   additions by the previous tick's active set (on the recorded problems of `bench_wbc` it
//!   saves little: 8.32 vs 8.44 iterations per solve of the 19-variable form, 6 of them the
//!   equalities; the eliminated form takes 2.32).
//!
//! ```
//! use mra_wbc::{MraWbc, WbcReference, WbcSettings, WbcStatus};
//! use quad_model::{Model, TangentVector};
//! let mut model = Model::go1();
//! model.add_base_point_mass(7.0, nalgebra::Vector3::zeros()); // payload share the WBC assumes
//! let mut wbc = MraWbc::new(&model, WbcSettings::default()).unwrap();
//! let q = model.standing_configuration(0.3);
//! let reference = WbcReference::standing(q, model.total_mass() * 9.81);
//! let out = wbc.tick(&q, &TangentVector::zeros(), &reference, 1.0 / 800.0);
//! assert_eq!(out.diagnostics.status, WbcStatus::Ok);
//! let _torques = out.tau; // N·m, motor order; `out.command` is the hybrid command for the HAL
//! // Comparing with and without adaptation: `wbc.set_adaptation(false)`.
//! ```
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod adaptation;
mod command;
pub mod controller;
pub mod elimination;
pub mod formulation;
mod law;
pub mod lyapunov;
pub mod messages;
pub mod qp;
mod reference_model;
pub mod settings;
mod stage;
pub mod stance;
#[cfg(feature = "testbed")]
pub mod testbed;

pub use controller::{MraWbc, StageClock, WbcStageNs};
pub use messages::{WbcDiagnostics, WbcError, WbcOutput, WbcReference, WbcStatus};
pub use settings::{ClfMode, ClfRate, WbcSettings};

// The HAL carries its own leg and motor counts (it does not depend on the model crate); this
// crate joins the two, so this is where they are held equal.
const _: () = assert!(hal::NUM_LEGS == quad_model::N_LEGS);
const _: () = assert!(hal::NUM_MOTORS == quad_model::NJ);
