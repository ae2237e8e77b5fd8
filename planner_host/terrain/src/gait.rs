//! Gait scheduling: which leg is in contact when, over any horizon, switchable at run time.
//!
//! Why this design: one continuous phase clock φ(t) (cycles) drives every gait, so switching gait,
//! period or duty factor never makes the phase jump — only its rate changes. A leg's own phase is
//! `frac(φ + offset_leg)`: stance on `[0, duty)`, swing on `[duty, 1)`, touchdown at 0. A switch
//! requested at `t_now` takes effect at the first instant ≥ `t_now` at which every leg is in contact
//! under both the old and the new gait (a touchdown or liftoff instant counts), so no leg is ever
//! teleported from mid-swing to the ground or made to start a swing half done. This is why a trot's
//! duty factor must be ≥ 0.5 (no flight phase: a flying trot has no such instant).
//!
//! The schedule is a list of segments `(t_start, params, φ_start)`; queries walk them in time order.

use crate::TerrainError;

/// Legs per robot, in Unitree's order FR, FL, RR, RL: the model crate's constant, so a gait
/// schedule and the robot it drives cannot disagree on it.
pub use quad_model::N_LEGS;

/// The gaits the scheduler knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gait {
    /// All four feet on the ground.
    Stand,
    /// Diagonal pairs (FR + RL, FL + RR) alternate, half a cycle apart.
    Trot,
}

impl Gait {
    /// Phase offset of each leg (cycles), FR, FL, RR, RL.
    pub fn phase_offsets(&self) -> [f64; N_LEGS] {
        match self {
            Gait::Stand => [0.0; N_LEGS],
            Gait::Trot => [0.0, 0.5, 0.5, 0.0],
        }
    }
}

/// A gait with its timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitParams {
    /// Which gait.
    pub gait: Gait,
    /// Cycle period (s), > 0. For [`Gait::Stand`] it only sets the rate of the phase clock.
    pub period_s: f64,
    /// Fraction of the cycle each leg is in stance, in [0.5, 1) for a trot (ignored for stand).
    pub duty_factor: f64,
}

impl GaitParams {
    /// Trot with the given period (s) and duty factor.
    pub fn trot(period_s: f64, duty_factor: f64) -> Self {
        Self {
            gait: Gait::Trot,
            period_s,
            duty_factor,
        }
    }

    /// Standing, with the phase clock running at `period_s`.
    pub fn stand(period_s: f64) -> Self {
        Self {
            gait: Gait::Stand,
            period_s,
            duty_factor: 1.0,
        }
    }

    /// Checks the ranges (see the field docs).
    pub fn validate(&self) -> Result<(), TerrainError> {
        if !(self.period_s.is_finite() && self.period_s > 1e-3) {
            return Err(TerrainError::InvalidSetting("period_s"));
        }
        if self.gait == Gait::Trot && !(self.duty_factor >= 0.5 && self.duty_factor < 1.0) {
            return Err(TerrainError::InvalidSetting("duty_factor"));
        }
        Ok(())
    }

    /// Leg phase in [0, 1) given the clock φ.
    #[inline]
    fn leg_phase(&self, leg: usize, phi: f64) -> f64 {
        (phi + self.gait.phase_offsets()[leg]).rem_euclid(1.0)
    }

    /// In contact at clock φ (touchdown instant included, liftoff instant excluded).
    #[inline]
    fn in_contact(&self, leg: usize, phi: f64) -> bool {
        self.gait == Gait::Stand || self.leg_phase(leg, phi) < self.duty_factor
    }

    /// In contact or exactly at a contact event at clock φ.
    fn in_contact_closed(&self, leg: usize, phi: f64) -> bool {
        const EPS: f64 = 1e-9;
        if self.gait == Gait::Stand {
            return true;
        }
        let s = self.leg_phase(leg, phi);
        s <= self.duty_factor + EPS || s >= 1.0 - EPS
    }
}

/// One swing of one leg: liftoff and touchdown times (s). Either may lie outside the queried
/// window (the swing in progress at its start, the one that ends after it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingPhase {
    /// Liftoff time (s).
    pub liftoff_s: f64,
    /// Touchdown time (s).
    pub touchdown_s: f64,
}

/// One stance of one leg. `liftoff_s` is `f64::INFINITY` for a stance that never ends under the
/// current schedule (standing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StancePhase {
    /// Touchdown time (s); `f64::NEG_INFINITY` when the stance began before the schedule.
    pub touchdown_s: f64,
    /// Next liftoff (s).
    pub liftoff_s: f64,
}

impl StancePhase {
    /// Mid-stance time (s), where the nominal foothold is taken under the hip; `None` for an
    /// unbounded stance.
    pub fn mid_s(&self) -> Option<f64> {
        let m = 0.5 * (self.touchdown_s + self.liftoff_s);
        m.is_finite().then_some(m)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    t_start: f64,
    params: GaitParams,
    phi_start: f64,
}

impl Segment {
    #[inline]
    fn phi(&self, t: f64) -> f64 {
        self.phi_start + (t - self.t_start) / self.params.period_s
    }
    #[inline]
    fn time_of(&self, phi: f64) -> f64 {
        self.t_start + (phi - self.phi_start) * self.params.period_s
    }
}

/// The contact schedule of the four legs over time.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitSchedule {
    segments: Vec<Segment>,
}

impl GaitSchedule {
    /// A schedule running `params` from `t0_s` on (and, for queries, before it), phase 0 at `t0_s`.
    pub fn new(t0_s: f64, params: GaitParams) -> Result<Self, TerrainError> {
        params.validate()?;
        if !t0_s.is_finite() {
            return Err(TerrainError::NonFinite("t0_s"));
        }
        Ok(Self {
            segments: vec![Segment {
                t_start: t0_s,
                params,
                phi_start: 0.0,
            }],
        })
    }

    fn segment_index(&self, t: f64) -> usize {
        // Segments are few; the last one starting at or before t (the first for earlier times).
        self.segments
            .iter()
            .rposition(|s| s.t_start <= t)
            .unwrap_or(0)
    }

    /// Gait parameters in force at `t`.
    pub fn params_at(&self, t: f64) -> GaitParams {
        self.segments[self.segment_index(t)].params
    }

    /// The continuous phase clock φ(t) (cycles).
    pub fn phase(&self, t: f64) -> f64 {
        self.segments[self.segment_index(t)].phi(t)
    }

    /// Requests a switch to `params` at or after `t_now_s`; returns the time (s) it takes effect
    /// (the first instant with all legs in contact under both gaits, see the module docs). A
    /// pending switch later than `t_now_s` is replaced.
    pub fn request(&mut self, t_now_s: f64, params: GaitParams) -> Result<f64, TerrainError> {
        params.validate()?;
        if !t_now_s.is_finite() {
            return Err(TerrainError::NonFinite("t_now_s"));
        }
        while self.segments.len() > 1 && self.segments.last().is_some_and(|s| s.t_start > t_now_s) {
            self.segments.pop();
        }
        let current = *self
            .segments
            .last()
            .expect("a schedule always has a segment");
        if current.params == params {
            return Ok(t_now_s);
        }
        let phi_now = current.phi(t_now_s.max(current.t_start));
        // Candidate instants: now and every contact event of either gait in the next two cycles.
        let mut best = f64::INFINITY;
        let mut consider = |phi: f64| {
            if phi >= phi_now - 1e-12
                && phi < best
                && (0..N_LEGS).all(|l| {
                    current.params.in_contact_closed(l, phi) && params.in_contact_closed(l, phi)
                })
            {
                best = phi;
            }
        };
        consider(phi_now);
        for g in [&current.params, &params] {
            for leg in 0..N_LEGS {
                let off = g.gait.phase_offsets()[leg];
                for event in [0.0, g.duty_factor] {
                    let base = (event - off).rem_euclid(1.0);
                    let k0 = (phi_now - base).floor();
                    for k in 0..3 {
                        consider(base + k0 + k as f64);
                    }
                }
            }
        }
        if !best.is_finite() {
            // Unreachable for validated parameters (duty ≥ 0.5 always has an all-contact
            // instant within a cycle); kept as an error rather than a panic.
            return Err(TerrainError::InvalidSetting(
                "no common all-contact instant",
            ));
        }
        let phi_switch = best.max(phi_now);
        let t_switch = if phi_switch == phi_now {
            t_now_s.max(current.t_start)
        } else {
            current.time_of(phi_switch)
        };
        self.segments.push(Segment {
            t_start: t_switch,
            params,
            phi_start: phi_switch,
        });
        // Forget history older than a few cycles so the list stays short in long runs.
        let horizon = t_now_s - 4.0 * self.max_period();
        while self.segments.len() > 2 && self.segments[1].t_start < horizon {
            self.segments.remove(0);
        }
        Ok(t_switch)
    }

    fn max_period(&self) -> f64 {
        self.segments
            .iter()
            .map(|s| s.params.period_s)
            .fold(0.0, f64::max)
    }

    /// Whether `leg` (0..4, FR, FL, RR, RL) is in contact at `t`.
    pub fn in_contact(&self, leg: usize, t: f64) -> bool {
        let s = &self.segments[self.segment_index(t)];
        s.params.in_contact(leg % N_LEGS, s.phi(t))
    }

    /// Contact flags of the four legs at `t`.
    pub fn contact_flags(&self, t: f64) -> [bool; N_LEGS] {
        let s = &self.segments[self.segment_index(t)];
        let phi = s.phi(t);
        [0, 1, 2, 3].map(|l| s.params.in_contact(l, phi))
    }

    /// Contact flags at `t0_s + k·dt_s`, k = 0..n, into `out` (cleared first).
    pub fn sample(&self, t0_s: f64, dt_s: f64, n: usize, out: &mut Vec<[bool; N_LEGS]>) {
        out.clear();
        out.extend((0..n).map(|k| self.contact_flags(t0_s + k as f64 * dt_s)));
    }

    /// Contact flags sampled every `dt_s` over `[t0_s, t0_s + horizon_s)` (allocating twin of
    /// [`Self::sample`]); empty for a non-positive or non-finite step or horizon.
    pub fn schedule(&self, t0_s: f64, horizon_s: f64, dt_s: f64) -> Vec<[bool; N_LEGS]> {
        let mut out = Vec::new();
        if dt_s.is_finite() && dt_s > 0.0 && horizon_s.is_finite() && horizon_s > 0.0 {
            let n = (horizon_s / dt_s).ceil() as usize;
            self.sample(t0_s, dt_s, n, &mut out);
        }
        out
    }

    /// Swing progress in [0, 1) of `leg` at `t`, `None` in stance.
    pub fn swing_progress(&self, leg: usize, t: f64) -> Option<f64> {
        let s = &self.segments[self.segment_index(t)];
        let p = s.params;
        if p.in_contact(leg, s.phi(t)) {
            return None;
        }
        Some((p.leg_phase(leg, s.phi(t)) - p.duty_factor) / (1.0 - p.duty_factor))
    }

    /// Calls `f(time, is_touchdown)` for every contact event of `leg` in `[ta, tb]`, in time order.
    fn for_each_event(&self, leg: usize, ta: f64, tb: f64, mut f: impl FnMut(f64, bool)) {
        for (k, seg) in self.segments.iter().enumerate() {
            let start = if k == 0 {
                f64::NEG_INFINITY
            } else {
                seg.t_start
            };
            let end = self
                .segments
                .get(k + 1)
                .map_or(f64::INFINITY, |n| n.t_start);
            let (lo, hi) = (start.max(ta), end.min(tb));
            if lo > hi || seg.params.gait == Gait::Stand {
                continue;
            }
            let off = seg.params.gait.phase_offsets()[leg];
            let (phi_lo, phi_hi) = (seg.phi(lo), seg.phi(hi));
            // Leg phase s = φ + off: touchdown at integers, liftoff at integer + duty.
            let mut n = (phi_lo + off).floor() - 1.0;
            while n <= (phi_hi + off).ceil() {
                for (event, touchdown) in [(0.0, true), (seg.params.duty_factor, false)] {
                    let t = seg.time_of(n + event - off);
                    // At a switch instant the old gait still lands its swinging feet (a
                    // touchdown ends a swing that began under it), while liftoffs belong to the
                    // new gait; a duplicate touchdown from the new gait is harmless.
                    let in_segment = t >= start && (t < end || (touchdown && t <= end));
                    if t >= lo && t <= hi && in_segment {
                        f(t, touchdown);
                    }
                }
                n += 1.0;
            }
        }
    }

    /// Swing phases of `leg` overlapping `(t0_s, t1_s)` (touching at an end does not count; none
    /// for non-finite times), into `out` (cleared first).
    pub fn swing_phases(&self, leg: usize, t0_s: f64, t1_s: f64, out: &mut Vec<SwingPhase>) {
        out.clear();
        if !(t0_s.is_finite() && t1_s.is_finite()) {
            return;
        }
        let leg = leg % N_LEGS;
        let pad = 2.0 * self.max_period();
        let mut liftoff: Option<f64> = None;
        self.for_each_event(leg, t0_s - pad, t1_s + pad, |t, touchdown| {
            if touchdown {
                if let Some(lo) = liftoff.take()
                    && t > t0_s
                    && lo < t1_s
                {
                    out.push(SwingPhase {
                        liftoff_s: lo,
                        touchdown_s: t,
                    });
                }
            } else {
                liftoff = Some(t);
            }
        });
    }

    /// Stance phases of `leg` overlapping `(t0_s, t1_s)`, into `out` (cleared first).
    pub fn stance_phases(&self, leg: usize, t0_s: f64, t1_s: f64, out: &mut Vec<StancePhase>) {
        out.clear();
        if !(t0_s.is_finite() && t1_s.is_finite()) {
            return;
        }
        let leg = leg % N_LEGS;
        let pad = 2.0 * self.max_period();
        let (ta, tb) = (t0_s - pad, t1_s + pad);
        let mut touchdown: Option<f64> = self.in_contact(leg, ta).then_some(f64::NEG_INFINITY);
        self.for_each_event(leg, ta, tb, |t, is_touchdown| {
            if is_touchdown {
                touchdown.get_or_insert(t);
            } else if let Some(td) = touchdown.take()
                && t > t0_s
                && td < t1_s
            {
                out.push(StancePhase {
                    touchdown_s: td,
                    liftoff_s: t,
                });
            }
        });
        // Still in contact at the end of the padded window: a stand (no end), since a trot's
        // stance is shorter than the pad.
        if let Some(td) = touchdown
            && td < t1_s
        {
            out.push(StancePhase {
                touchdown_s: td,
                liftoff_s: f64::INFINITY,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trot_pairs_alternate() {
        let g = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5)).unwrap();
        assert_eq!(g.contact_flags(0.1), [true, false, false, true]);
        assert_eq!(g.contact_flags(0.3), [false, true, true, false]);
        let flags = g.schedule(0.0, 0.5, 0.05);
        assert_eq!(flags.len(), 10);
        assert_eq!(flags[2], [true, false, false, true]);
        assert_eq!(flags[7], [false, true, true, false]);
        assert!(g.schedule(0.0, 1.0, 0.0).is_empty());
        let mut swings = Vec::new();
        g.swing_phases(0, 0.0, 1.0, &mut swings);
        assert_eq!(swings.len(), 2);
        assert!(
            (swings[0].liftoff_s - 0.25).abs() < 1e-12
                && (swings[0].touchdown_s - 0.5).abs() < 1e-12
        );
    }

    #[test]
    fn rejects_flying_trot_and_bad_period() {
        assert!(GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.4)).is_err());
        assert!(GaitSchedule::new(0.0, GaitParams::trot(0.0, 0.6)).is_err());
        assert!(GaitSchedule::new(0.0, GaitParams::trot(f64::NAN, 0.6)).is_err());
    }

    #[test]
    fn switch_waits_for_touchdown() {
        let mut g = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5)).unwrap();
        // At 0.3 s FL and RR swing until 0.5 s: standing may only begin then.
        let t = g.request(0.3, GaitParams::stand(0.5)).unwrap();
        assert!((t - 0.5).abs() < 1e-12);
        assert_eq!(g.contact_flags(0.4), [false, true, true, false]);
        assert_eq!(g.contact_flags(0.6), [true; 4]);
        assert!((g.phase(0.6) - 1.2).abs() < 1e-12);
    }
}
