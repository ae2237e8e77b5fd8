//! MuJoCo world behind the HAL: two quadrupeds, a rod, a payload, stepping stones.
#![warn(missing_docs)]
