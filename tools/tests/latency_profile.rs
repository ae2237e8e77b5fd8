//! `latency_profile` end to end, briefly: the firmware loop for 1 s on the mock HAL with the
//! idle-penalty probe before it. It must run the MRA-WBC on every recorded tick (it exits 1
//! otherwise), and its JSON line must hold the loop's and the probe's figures.
#![cfg(feature = "procs")]

use std::process::Command;

#[test]
fn latency_profile_reports_the_loop_and_the_idle_penalty_probe() {
    let out = Command::new(env!("CARGO_BIN_EXE_latency_profile"))
        .args(["--duration-s", "1", "--idle-penalty"])
        .output()
        .expect("latency_profile starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{}\n{stdout}\n{stderr}", out.status);
    let json: serde_json::Value = stdout
        .lines()
        .last()
        .and_then(|l| serde_json::from_str(l).ok())
        .unwrap_or_else(|| panic!("no JSON last line:\n{stdout}"));
    let number = |key: &str| {
        json[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} missing: {json}"))
    };
    // The loop: 800 recorded ticks at 1,250 µs, every one through the MRA-WBC.
    assert_eq!(number("ticks_without_wbc"), 0.0);
    assert!(number("tick_p50_us") > 0.0);
    assert!(number("tick_p50_us") <= number("tick_p99_us"));
    // The probe: each kernel after both kinds of wait, and their ratio per percentile.
    for kernel in ["register", "memory"] {
        for wait in ["whole", "short"] {
            let p50 = number(&format!("idle_{kernel}_{wait}_p50_us"));
            let max = number(&format!("idle_{kernel}_{wait}_max_us"));
            assert!(p50 > 0.0 && p50 <= max, "{kernel}_{wait}: {json}");
        }
        let ratio = number(&format!("idle_{kernel}_penalty_p50"));
        let expected = number(&format!("idle_{kernel}_whole_p50_us"))
            / number(&format!("idle_{kernel}_short_p50_us"));
        // The times are rounded to 0.1 µs in the JSON, the ratio to 0.01.
        assert!(
            ratio > 0.0 && (ratio - expected).abs() <= 0.05 * expected + 0.01,
            "{kernel}: {ratio} vs {expected}: {json}"
        );
    }
}
