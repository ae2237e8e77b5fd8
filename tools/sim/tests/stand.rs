//! With the MRA-WBC: the team stands under a payload 3 kg heavier than assumed and a ±15 N random
//! force; adaptation must clearly reduce the steady-state height error.
// Joint/leg/robot indices address several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use sim::stand::{StandConfig, run_stand};

#[test]
fn adaptation_clearly_reduces_the_height_error_of_the_team_stand() {
    let config = StandConfig::default();
    let on = run_stand(&config, true).unwrap();
    let off = run_stand(&config, false).unwrap();
    println!("on: {}\noff: {}", on.to_json(), off.to_json());
    assert!(on.stayed_up && off.stayed_up);
    assert_eq!(on.degraded_ticks, [0, 0]);
    assert!(on.max_rod_length_error_m < 2e-3 && off.max_rod_length_error_m < 2e-3);
    // Without adaptation the unmodelled 1.5 kg per robot sags the bases by millimetres...
    assert!(off.mean_height_error_m() > 3e-3, "off: {:?}", off);
    // ...and adaptation removes most of it.
    assert!(
        on.mean_height_error_m() < 0.5 * off.mean_height_error_m(),
        "on {} m vs off {} m",
        on.mean_height_error_m(),
        off.mean_height_error_m()
    );
}
