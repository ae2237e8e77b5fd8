//! Per-robot local MPC: 24-state floating-base SQP with real-time iteration.
#![warn(missing_docs)]
