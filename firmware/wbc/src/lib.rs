//! Model-reference adaptive whole-body controller (MRA-WBC): feedback-linearized QP, CLF, adaptation, dense QP solver.
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod adaptation;
pub mod lyapunov;
pub mod qp;
