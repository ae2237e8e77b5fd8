//! Shared helpers of the benchmark and profiler binaries: latency statistics and the one line of
//! JSON each of them ends its output with; the decoder fuzzer behind `fuzz_decoders` ([`fuzz`]).
#![warn(missing_docs)]

#[cfg(feature = "io")]
pub mod fuzz;

use std::fmt::Write as _;

/// Latency percentiles of a set of samples, in microseconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatencyStats {
    /// Number of samples.
    pub count: usize,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Largest sample.
    pub max_us: f64,
    /// Arithmetic mean.
    pub mean_us: f64,
}

impl LatencyStats {
    /// Percentiles (nearest-rank) of `samples_us`, which are sorted in place.
    ///
    /// # Panics
    /// If `samples_us` is empty or holds a NaN: a benchmark with no valid sample has no figures.
    pub fn from_samples_us(samples_us: &mut [f64]) -> Self {
        assert!(!samples_us.is_empty(), "no latency samples");
        samples_us.sort_by(|a, b| a.partial_cmp(b).expect("NaN latency sample"));
        let rank = |p: f64| {
            // The tolerance keeps binary rounding of p·n (0.999 · 1000 = 999.000…1) from
            // moving a percentile up one rank.
            let k = ((p / 100.0) * samples_us.len() as f64 - 1e-9).ceil() as usize;
            samples_us[k.clamp(1, samples_us.len()) - 1]
        };
        Self {
            count: samples_us.len(),
            p50_us: rank(50.0),
            p99_us: rank(99.0),
            p999_us: rank(99.9),
            max_us: *samples_us.last().unwrap(),
            mean_us: samples_us.iter().sum::<f64>() / samples_us.len() as f64,
        }
    }

    /// A human-readable line: `label  p50 … p99 … p99.9 … max … (n samples)`.
    pub fn describe(&self, label: &str) -> String {
        format!(
            "{label:<28} p50 {:>9.3} µs  p99 {:>9.3} µs  p99.9 {:>9.3} µs  max {:>9.3} µs  ({} samples)",
            self.p50_us, self.p99_us, self.p999_us, self.max_us, self.count
        )
    }

    /// The figures as a JSON object body: `"p50_us":…,"p99_us":…,…`.
    pub fn json_fields(&self) -> String {
        format!(
            "\"p50_us\":{:.4},\"p99_us\":{:.4},\"p999_us\":{:.4},\"max_us\":{:.4},\"mean_us\":{:.4},\"samples\":{}",
            self.p50_us, self.p99_us, self.p999_us, self.max_us, self.mean_us, self.count
        )
    }
}

/// Builds the closing JSON line of a benchmark: `{"bench":NAME, KEY: VALUE, …}` where each value
/// is already JSON text (a number, or an object from [`LatencyStats::json_fields`] wrapped in
/// braces, …).
pub fn json_line(bench: &str, fields: &[(&str, String)]) -> String {
    let mut out = format!("{{\"bench\":\"{bench}\"");
    for (key, value) in fields {
        let _ = write!(out, ",\"{key}\":{value}");
    }
    out.push('}');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let mut samples: Vec<f64> = (1..=1000).map(f64::from).collect();
        samples.reverse();
        let stats = LatencyStats::from_samples_us(&mut samples);
        assert_eq!(stats.p50_us, 500.0);
        assert_eq!(stats.p99_us, 990.0);
        assert_eq!(stats.p999_us, 999.0);
        assert_eq!(stats.max_us, 1000.0);
        assert_eq!(stats.count, 1000);
    }

    #[test]
    fn json_line_is_one_object() {
        let mut samples = vec![2.0, 1.0];
        let stats = LatencyStats::from_samples_us(&mut samples);
        let line = json_line(
            "demo",
            &[
                ("rnea", format!("{{{}}}", stats.json_fields())),
                ("allocations", "0".into()),
            ],
        );
        assert!(line.starts_with("{\"bench\":\"demo\",\"rnea\":{\"p50_us\":1.0000"));
        assert!(line.ends_with(",\"allocations\":0}"));
    }
}
