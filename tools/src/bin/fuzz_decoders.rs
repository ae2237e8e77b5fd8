//! Fuzzes every decoder of bytes from outside (Unitree LowCmd/LowState for Go1 and A1, MIT
//! motor replies, the robot plan message) with random and mutated inputs: no panic, and every
//! accepted input survives decode → encode unchanged (see `tools::fuzz`).
//!
//! `cargo run --release -p tools --bin fuzz_decoders -- [--cases N] [--seed S]` (default 1,000,000
//! cases, seed 0). Prints a summary and ends with one JSON line (`cases`, `panics`,
//! `round_trip_failures`, …, and per decoder `cases_by_decoder`, `accepted_by_decoder`,
//! `failures_by_decoder`); exits 1 on any panic or round-trip failure, 2 on bad arguments.

use std::time::Instant;
use tools::fuzz::DECODERS;
use tools::json_line;

/// `{"go1_low_cmd":n,…}`: one count per decoder, in [`DECODERS`] order.
fn by_decoder(counts: &[u64]) -> String {
    let fields: Vec<String> = DECODERS
        .iter()
        .zip(counts)
        .map(|(name, n)| format!("\"{name}\":{n}"))
        .collect();
    format!("{{{}}}", fields.join(","))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut cases, mut seed) = (1_000_000u64, 0u64);
    let mut k = 0;
    while k < args.len() {
        let value = args.get(k + 1).and_then(|v| v.parse::<u64>().ok());
        match (args[k].as_str(), value) {
            ("--cases", Some(v)) => cases = v,
            ("--seed", Some(v)) => seed = v,
            _ => {
                eprintln!("usage: fuzz_decoders [--cases N] [--seed S] (whole numbers)");
                std::process::exit(2);
            }
        }
        k += 2;
    }
    let start = Instant::now();
    let r = tools::fuzz::run(cases, seed);
    let secs = start.elapsed().as_secs_f64();
    println!(
        "fuzz_decoders: {} cases (seed {seed}) in {secs:.1} s: {} accepted, {} panics, {} round-trip failures, {} LowCmds outside the encoder's domain",
        r.cases, r.accepted, r.panics, r.round_trip_failures, r.outside_encoder_domain
    );
    for (k, name) in DECODERS.iter().enumerate() {
        println!(
            "  {name:<20} {:>9} cases {:>9} accepted {:>3} failures",
            r.cases_by_decoder[k], r.accepted_by_decoder[k], r.failures_by_decoder[k]
        );
    }
    println!(
        "{}",
        json_line(
            "fuzz_decoders",
            &[
                ("cases", r.cases.to_string()),
                ("seed", seed.to_string()),
                ("accepted", r.accepted.to_string()),
                ("panics", r.panics.to_string()),
                ("round_trip_failures", r.round_trip_failures.to_string()),
                (
                    "outside_encoder_domain",
                    r.outside_encoder_domain.to_string()
                ),
                ("cases_by_decoder", by_decoder(&r.cases_by_decoder)),
                ("accepted_by_decoder", by_decoder(&r.accepted_by_decoder)),
                ("failures_by_decoder", by_decoder(&r.failures_by_decoder)),
                ("seconds", format!("{secs:.2}")),
            ],
        )
    );
    if !r.passed() {
        std::process::exit(1);
    }
}
