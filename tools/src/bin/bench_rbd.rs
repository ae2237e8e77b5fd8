//! Placeholder until the rbd stage lands: fails loudly so nobody mistakes it for a result.

fn main() {
    eprintln!("bench_rbd: not implemented yet");
    std::process::exit(1);
}
