//! Placeholder until the wbc stage lands: fails loudly so nobody mistakes it for a result.

fn main() {
    eprintln!("bench_wbc: not implemented yet");
    std::process::exit(1);
}
