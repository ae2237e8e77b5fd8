//! Placeholder until the local stage lands: fails loudly so nobody mistakes it for a result.

fn main() {
    eprintln!("bench_local_mpc: not implemented yet");
    std::process::exit(1);
}
