//! Bakes the MuJoCo library folder into the binaries' run path, so tests and tools run without
//! LD_LIBRARY_PATH once built (the folder comes from tools/setup/mujoco.sh via
//! MUJOCO_DYNAMIC_LINK_DIR, the same variable mujoco-rs links with).
fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
