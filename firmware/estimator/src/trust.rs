//! Contact trust from the plan's contact schedule.
//!
//! Why a ramp: at touchdown and lift-off the schedule and the real contact disagree by a few
//! milliseconds (early or late touchdown, the foot rolling off), so a foot is trusted fully only
//! in the middle of its stance. The trust rises linearly over the first [`TRUST_RAMP_FRACTION`]
//! of a stance phase and falls over its last one; a swing foot has trust 0.

/// Fraction of a stance phase over which the trust ramps up (at its start) and down (at its
/// end): 0.2, the reference design's value.
pub const TRUST_RAMP_FRACTION: f64 = 0.2;

/// Contact trust in [0, 1] of a foot at `stance_phase` ∈ [0, 1] of its stance (0 = touchdown,
/// 1 = lift-off), ramping over `ramp_fraction` ∈ (0, 0.5] of the stance at both ends:
/// `min(1, s/r, (1 − s)/r)`.
///
/// Total: a phase outside [0, 1] (the foot is not in stance) or NaN gives 0; a ramp fraction
/// that is not in (0, 0.5] (or NaN) is clamped into it, 0 meaning "no ramp" is taken as the
/// smallest ramp, so the function never divides by zero.
pub fn stance_trust(stance_phase: f64, ramp_fraction: f64) -> f64 {
    if !(0.0..=1.0).contains(&stance_phase) {
        return 0.0;
    }
    let r = if ramp_fraction.is_nan() {
        TRUST_RAMP_FRACTION
    } else {
        ramp_fraction.clamp(f64::EPSILON, 0.5)
    };
    let rising = stance_phase / r;
    let falling = (1.0 - stance_phase) / r;
    rising.min(falling).min(1.0)
}

/// Contact trust of a foot from the schedule: `Some(phase)` in stance (phase ∈ [0, 1]), `None`
/// in swing; with the reference ramp [`TRUST_RAMP_FRACTION`].
pub fn scheduled_trust(stance_phase: Option<f64>) -> f64 {
    stance_phase.map_or(0.0, |s| stance_trust(s, TRUST_RAMP_FRACTION))
}
