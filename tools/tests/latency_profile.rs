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
    // The probe: the same kernel after both kinds of wait, and their ratio per percentile.
    for series in ["kernel_whole", "kernel_short"] {
        let p50 = number(&format!("idle_{series}_p50_us"));
        let max = number(&format!("idle_{series}_max_us"));
        assert!(p50 > 0.0 && p50 <= max, "{series}: {json}");
    }
    let ratio = number("idle_penalty_p50");
    let expected = number("idle_kernel_whole_p50_us") / number("idle_kernel_short_p50_us");
    // Both rounded to 0.1 µs and the ratio to 0.01 in the JSON.
    assert!(
        ratio > 0.0 && (ratio - expected).abs() <= 0.02 * expected + 0.01,
        "{ratio} vs {expected}: {json}"
    );
}
