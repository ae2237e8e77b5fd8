//! Gait schedules are consistent with their period and duty factor over any horizon, and run-time
//! switches keep the phase continuous and never cut a swing short.

use proptest::prelude::*;
use terrain::{Gait, GaitParams, GaitSchedule, StancePhase, SwingPhase};

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn trot_schedule_matches_period_and_duty(
        period in 0.3f64..1.0, duty in 0.5f64..0.9, t0 in -5.0f64..5.0, start in -3.0f64..3.0,
    ) {
        let g = GaitSchedule::new(start, GaitParams::trot(period, duty)).unwrap();
        let horizon = 3.0;
        let mut swings: Vec<SwingPhase> = Vec::new();
        let mut all = Vec::new();
        for leg in 0..4 {
            g.swing_phases(leg, t0, t0 + horizon, &mut swings);
            // About horizon/period swings, each (1 − duty)·period long, one period apart.
            let expected = horizon / period;
            prop_assert!((swings.len() as f64 - expected).abs() <= 2.0);
            for s in &swings {
                prop_assert!((s.touchdown_s - s.liftoff_s - (1.0 - duty) * period).abs() < 1e-9);
                prop_assert!(s.touchdown_s > t0 && s.liftoff_s < t0 + horizon);
                // The boolean schedule agrees: swinging inside, in contact just outside.
                let mid = 0.5 * (s.liftoff_s + s.touchdown_s);
                prop_assert!(!g.in_contact(leg, mid));
                prop_assert!(g.in_contact(leg, s.touchdown_s + 1e-7));
                prop_assert!(g.in_contact(leg, s.liftoff_s - 1e-7));
                let progress = g.swing_progress(leg, mid).unwrap();
                prop_assert!((progress - 0.5).abs() < 1e-6);
            }
            for w in swings.windows(2) {
                prop_assert!((w[1].liftoff_s - w[0].liftoff_s - period).abs() < 1e-9);
            }
            all.push(swings.clone());
        }
        // Diagonal pairs together, the pairs half a period apart.
        let first_liftoff = |l: usize| all[l].iter().map(|s| s.liftoff_s).find(|&t| t > t0 + period).unwrap();
        prop_assert!((first_liftoff(0) - first_liftoff(3)).abs() < 1e-9);
        prop_assert!((first_liftoff(1) - first_liftoff(2)).abs() < 1e-9);
        let dt = (first_liftoff(0) - first_liftoff(1)).abs();
        prop_assert!((dt - 0.5 * period).abs() < 1e-9);
        // Contact fraction over the sampled horizon ≈ duty.
        let mut flags = Vec::new();
        let n = 6000;
        g.sample(t0, horizon / n as f64, n, &mut flags);
        let contact = flags.iter().map(|f| f[0] as usize).sum::<usize>() as f64 / n as f64;
        prop_assert!((contact - duty).abs() < 1.0 / (horizon / period) + 1e-3);
    }

    #[test]
    fn switching_keeps_phase_and_whole_swings(
        period in 0.3f64..0.8, duty in 0.5f64..0.8, period2 in 0.3f64..0.8, duty2 in 0.5f64..0.8,
        t_req in 0.0f64..2.0, t_req2 in 2.5f64..4.0,
    ) {
        let mut g = GaitSchedule::new(0.0, GaitParams::trot(period, duty)).unwrap();
        let t_stand = g.request(t_req, GaitParams::stand(period)).unwrap();
        prop_assert!(t_stand >= t_req && t_stand <= t_req + period);
        let t_trot = g.request(t_req2.max(t_stand + 0.01), GaitParams::trot(period2, duty2)).unwrap();
        // Continuous phase at both switches.
        for ts in [t_stand, t_trot] {
            prop_assert!((g.phase(ts - 1e-9) - g.phase(ts + 1e-9)).abs() < 1e-6);
        }
        // Standing between the switches.
        prop_assert!(g.contact_flags(0.5 * (t_stand + t_trot)) == [true; 4]);
        // Every swing is whole: the duration of the gait it belongs to.
        let mut swings = Vec::new();
        for leg in 0..4 {
            g.swing_phases(leg, -1.0, t_trot + 3.0, &mut swings);
            for s in &swings {
                let len = s.touchdown_s - s.liftoff_s;
                let expected = if s.liftoff_s < t_stand { (1.0 - duty) * period } else { (1.0 - duty2) * period2 };
                prop_assert!((len - expected).abs() < 1e-9, "leg {} swing {:?}: {} s, expected {} s", leg, s, len, expected);
                prop_assert!(s.touchdown_s <= t_stand + 1e-9 || s.liftoff_s >= t_trot - 1e-9);
            }
        }
    }
}

#[test]
fn stance_phases_give_mid_stance() {
    let g = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.6)).unwrap();
    let mut stances: Vec<StancePhase> = Vec::new();
    g.stance_phases(0, 0.0, 1.0, &mut stances);
    // FR: stance [k·0.5, k·0.5 + 0.3).
    assert_eq!(stances.len(), 2);
    assert!(
        (stances[0].touchdown_s - 0.0).abs() < 1e-12 && (stances[0].liftoff_s - 0.3).abs() < 1e-12
    );
    assert!((stances[1].mid_s().unwrap() - 0.65).abs() < 1e-12);
    let stand = GaitSchedule::new(0.0, GaitParams::stand(0.5)).unwrap();
    stand.stance_phases(1, 0.0, 3.0, &mut stances);
    assert_eq!(stances.len(), 1);
    assert!(stances[0].mid_s().is_none());
    assert_eq!(stand.params_at(1.0).gait, Gait::Stand);
}

#[test]
fn a_new_request_replaces_a_pending_one() {
    let mut g = GaitSchedule::new(0.0, GaitParams::trot(0.5, 0.5)).unwrap();
    let t = g.request(0.3, GaitParams::stand(0.5)).unwrap();
    assert!((t - 0.5).abs() < 1e-12);
    // Changing one's mind before 0.5 s: keep trotting, nothing switches.
    let t2 = g.request(0.4, GaitParams::trot(0.5, 0.5)).unwrap();
    assert!((t2 - 0.4).abs() < 1e-12);
    assert_eq!(g.contact_flags(0.6), [true, false, false, true]);
}
