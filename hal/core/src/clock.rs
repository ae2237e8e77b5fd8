//! The clock every sample, deadline and message stamp of a machine is on: `CLOCK_MONOTONIC`.
//!
//! Why one clock, and this one: a team's firmwares and its planner host are separate processes
//! that pair each other's states and plans by time (the global MPC reads the rod from two
//! robots' states of the same instant; a plan is evaluated at the sample's time). A clock that
//! starts when a process opens its HAL puts two processes started 0.2 s apart 0.2 s apart.
//! `CLOCK_MONOTONIC` is shared by every process of a machine and never stepped by NTP.

/// `CLOCK_MONOTONIC` now, ns. 0 if the clock cannot be read (it always can on Linux).
pub fn monotonic_ns() -> u64 {
    nix::time::clock_gettime(nix::time::ClockId::CLOCK_MONOTONIC).map_or(0, |t| {
        t.tv_sec() as u64 * 1_000_000_000 + t.tv_nsec() as u64
    })
}
