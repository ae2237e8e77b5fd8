//! Stand comparison: two Aliengos joined by a 1 m rod hold a 10 kg payload their MRA-WBCs think
//! is 7 kg, under a ±15 N random vertical force (the paper's time-varying load; `--all-axes` draws
//! every component in ±15 N), for 20 s, with adaptation on and off. The controllers' state input
//! is the simulator's ground truth (no state estimator exists yet).
//!
//! `cargo run --release -p sim --bin stand [-- --duration 20 --seed 1 --true-kg 10 --assumed-kg 7 --force 15]`. Prints one line per run
//! and ends with one JSON line: both reports and the simulator's speed (simulated s per wall s).

use sim::stand::{StandConfig, physics_only_speed, run_stand};

fn main() {
    let mut config = StandConfig::default();
    let args: Vec<String> = std::env::args().collect();
    let mut k = 1;
    while k < args.len() {
        if args[k] == "--all-axes" {
            config.force_vertical_only = false;
            k += 1;
            continue;
        }
        let value = args.get(k + 1).and_then(|v| v.parse::<f64>().ok());
        match (args[k].as_str(), value) {
            ("--duration", Some(v)) if v > 0.0 => {
                config.duration_s = v;
                config.window_s = config.window_s.min(v / 2.0);
            }
            ("--seed", Some(v)) if v >= 0.0 => config.seed = v as u64,
            ("--true-kg", Some(v)) if v > 0.0 => config.payload_true_kg = v,
            ("--assumed-kg", Some(v)) if v >= 0.0 => config.payload_assumed_kg = v,
            ("--force", Some(v)) if v >= 0.0 => config.force_n = v,
            _ => {
                eprintln!(
                    "usage: stand [--duration S] [--seed N] [--true-kg KG] [--assumed-kg KG] [--force N] [--all-axes]"
                );
                std::process::exit(2);
            }
        }
        k += 2;
    }
    let mut reports = Vec::new();
    for adaptation in [true, false] {
        match run_stand(&config, adaptation) {
            Ok(r) => {
                println!(
                    "adaptation {:>3}: height error {:.4} / {:.4} m (bias {:+.4} / {:+.4}), tilt {:.3} / {:.3} deg, rod error max {:.2e} m, degraded ticks {:?}, stayed up {}, speed {:.2} sim-s/wall-s, {:.2} sim-s/cpu-s",
                    if adaptation { "on" } else { "off" },
                    r.height_error_m[0],
                    r.height_error_m[1],
                    r.height_bias_m[0],
                    r.height_bias_m[1],
                    r.tilt_rad[0].to_degrees(),
                    r.tilt_rad[1].to_degrees(),
                    r.max_rod_length_error_m,
                    r.degraded_ticks,
                    r.stayed_up,
                    r.sim_speed,
                    r.sim_speed_cpu.unwrap_or(f64::NAN)
                );
                reports.push(r);
            }
            Err(e) => {
                eprintln!("stand run failed: {e}");
                std::process::exit(1);
            }
        }
    }
    let (physics_speed, physics_speed_cpu) = match physics_only_speed(&config, 5.0) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("physics-only run failed: {e}");
            std::process::exit(1);
        }
    };
    println!(
        "physics only (joint PD, no WBC): {physics_speed:.2} sim-s/wall-s, {:.2} sim-s/cpu-s",
        physics_speed_cpu.unwrap_or(f64::NAN)
    );
    let json = serde_json::json!({
        "bench": "sim_stand",
        "robots": [config.kinds[0].name(), config.kinds[1].name()],
        "duration_s": config.duration_s,
        "window_s": config.window_s,
        "payload_true_kg": config.payload_true_kg,
        "payload_assumed_kg": config.payload_assumed_kg,
        "force_n": config.force_n,
        "force_vertical_only": config.force_vertical_only,
        "force_period_s": config.force_period_s,
        "on": reports[0].to_json(),
        "off": reports[1].to_json(),
        "height_error_ratio_on_over_off": reports[0].mean_height_error_m() / reports[1].mean_height_error_m(),
        "sim_speed": (reports[0].sim_speed + reports[1].sim_speed) / 2.0,
        "sim_speed_cpu": reports[0].sim_speed_cpu.zip(reports[1].sim_speed_cpu).map(|(a, b)| (a + b) / 2.0),
        "physics_only_sim_speed": physics_speed,
        "physics_only_sim_speed_cpu": physics_speed_cpu,
    });
    println!("{json}");
}
