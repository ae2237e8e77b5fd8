//! Placeholder until the global stage lands: fails loudly so nobody mistakes it for a result.

fn main() {
    eprintln!("bench_global_mpc: not implemented yet");
    std::process::exit(1);
}
