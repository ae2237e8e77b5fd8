//! Placeholder until the terrain stage lands: fails loudly so nobody mistakes it for a result.

fn main() {
    eprintln!("bench_terrain: not implemented yet");
    std::process::exit(1);
}
