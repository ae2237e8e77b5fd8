//! Unitree quadruped models and allocation-free rigid-body dynamics (RNEA, CRBA, Jacobians, CoM, centroidal).
#![no_std]
#![warn(missing_docs)]
