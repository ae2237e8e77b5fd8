#!/usr/bin/env bash
# The project's test command: sets up everything it needs on a fresh machine (Python reference
# environment, MuJoCo library, Rust components, bare-metal target, cargo-nextest; every version from
# tools/setup/pins.txt), then runs every check. A second run reuses what the first installed.
# Exits non-zero on the first failure; nothing is skipped silently.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

step() { printf '\n==> %s\n' "$*"; }

# A fresh run writes about 3.5 GB (target/ 2.5 GB, .venv 0.9 GB): said up front, since a full disk
# otherwise shows up minutes later as a linker's bus error.
free_mb=$(df -Pm "$root" | awk 'NR == 2 { print $4 }')
echo "run_all.sh: ${free_mb} MB free where the checkout is (a fresh run writes about 3,500 MB)" >&2
if [ "$free_mb" -lt 4000 ]; then
  echo "run_all.sh: warning: under 4,000 MB free; the build may run out of disk" >&2
fi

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

step "cross-build: the firmware and planner_host binaries for the robots' arm64 computers (aarch64-unknown-linux-gnu, linked by Debian's gcc-aarch64-linux-gnu)"
if ! command -v aarch64-linux-gnu-gcc >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "run_all.sh: installing the aarch64 cross linker (gcc-aarch64-linux-gnu)" >&2
    apt-get update -qq >&2 && apt-get install -y -qq gcc-aarch64-linux-gnu libc6-dev-arm64-cross >&2
  fi
  command -v aarch64-linux-gnu-gcc >/dev/null || {
    echo "run_all.sh: FAILED: no aarch64-linux-gnu-gcc to link the arm64 firmware (Debian/Ubuntu: apt-get install gcc-aarch64-linux-gnu)" >&2
    exit 1
  }
fi
CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc \
  cargo build --quiet --release --target aarch64-unknown-linux-gnu \
  -p firmware --bin firmware -p planner_host --bin planner_host
for arm_bin in firmware planner_host; do
  arm_bin="${CARGO_TARGET_DIR:-$root/target}/aarch64-unknown-linux-gnu/release/$arm_bin"
  [ -x "$arm_bin" ] || { echo "run_all.sh: FAILED: $arm_bin was not produced" >&2; exit 1; }
done

step "clippy"
cargo clippy --quiet --workspace --all-targets -- -D warnings

step "reference data still reproduces from Pinocchio"
bash tools/pinocchio/check_reference.sh

step "doc tests"
cargo test --quiet --workspace --doc

# Last, so the run closes on nextest's summary of every test.
step "tests"
cargo nextest run --workspace --no-fail-fast
