//! Index layout of the MPC's state and reduced input (why reduced: see [`crate::dynamics`]).

/// State dimension: `[p (3), Θ (3), v (3), ω (3), q_j (12)]`.
pub const NX: usize = 24;
/// Reduced QP input dimension: three per leg (stance: `F_i`, swing: `q̇_i`).
pub const NU: usize = 12;
/// Offset of the base position `p` (world, m).
pub const P: usize = 0;
/// Offset of the ZYX Euler angles `Θ` (rad).
pub const TH: usize = 3;
/// Offset of the base linear velocity `v` (world, m/s).
pub const V: usize = 6;
/// Offset of the base angular velocity `ω` (world, rad/s).
pub const W: usize = 9;
/// Offset of the joint angles `q_j` (rad).
pub const QJ: usize = 12;
