//! Placeholder until the ocp stage lands: fails loudly so nobody mistakes it for a result.

fn main() {
    eprintln!("bench_ocp: not implemented yet");
    std::process::exit(1);
}
