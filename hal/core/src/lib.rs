//! Hardware abstraction for a 12-motor quadruped: state/command types, the Hal trait, safety layer, mock.
#![no_std]
#![warn(missing_docs)]
