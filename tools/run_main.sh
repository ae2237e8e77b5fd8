#!/usr/bin/env bash
# The project's main job, until the closed-loop obstacle course exists: the model demo, then the
# closed-loop team stand in MuJoCo (two Aliengos joined by a rod, 10 kg payload the MRA-WBCs
# believe is 7 kg, ±15 N random force, 20 s, adaptation on vs off). Sets up what it needs (the
# MuJoCo library from its Python wheel) by itself on a fresh machine.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

MUJOCO_DYNAMIC_LINK_DIR=$(bash tools/setup/mujoco.sh)
export MUJOCO_DYNAMIC_LINK_DIR
export LD_LIBRARY_PATH="$MUJOCO_DYNAMIC_LINK_DIR${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"

printf '==> robot models and dynamics\n'
cargo run --quiet --release -p tools --bin demo
printf '\n==> MuJoCo team stand with the MRA-WBC (adaptation on, then off)\n'
cargo run --quiet --release -p sim --bin stand -- "$@"
