#!/usr/bin/env bash
# The project's test command: sets up everything it needs on a fresh machine (Python reference
# environment, MuJoCo library, Rust components, bare-metal target, cargo-nextest; every version from
# tools/setup/pins.txt), then runs every check. A second run reuses what the first installed.
# Exits non-zero on the first failure; nothing is skipped silently.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

step() { printf '\n==> %s\n' "$*"; }

step "set-up: Python reference environment (Pinocchio), MuJoCo library, Rust tools (versions: tools/setup/pins.txt)"
PYTHON=$(bash tools/setup/python_env.sh)
export PYTHON
MUJOCO_DYNAMIC_LINK_DIR=$(bash tools/setup/mujoco.sh)
export MUJOCO_DYNAMIC_LINK_DIR
export LD_LIBRARY_PATH="$MUJOCO_DYNAMIC_LINK_DIR${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
tool_bin=$(bash tools/setup/rust_tools.sh)
if [ -n "$tool_bin" ]; then
  export PATH="$tool_bin:$PATH"
fi

step "format"
cargo fmt --all --check

step "no_std: firmware core (model, plan message, WBC, state estimator), hal core and the Unitree and CAN codecs build for a bare-metal target (no alloc, no std)"
cargo build --quiet --target thumbv7em-none-eabihf --no-default-features -p quad_model -p robot_plan -p mra_wbc -p state_estimator -p hal -p hal_unitree -p hal_can

step "clippy"
cargo clippy --quiet --workspace --all-targets -- -D warnings

step "reference data still reproduces from Pinocchio"
bash tools/pinocchio/check_reference.sh

step "doc tests"
cargo test --quiet --workspace --doc

# Last, so the run closes on nextest's summary of every test.
step "tests"
cargo nextest run --workspace --no-fail-fast
