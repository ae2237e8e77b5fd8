//! Unitree legged_sdk low-level UDP wire format (Go1 3.8.x, A1 3.3.x) and backend.
#![warn(missing_docs)]
