#!/usr/bin/env bash
# The project's main job: the simulated obstacle course. Runs shipped course (a) — two Aliengos
# joined by a 1 m rod carry a 10 kg payload their controllers believe is 7 kg, under a ±15 N
# random force, over stepping-stone bars, past a block, under a low wall and around a standing
# bar — in closed loop: global MPC (100 Hz) → local MPCs (200 Hz) → MRA-WBC (800 Hz) → MuJoCo.
# Extra arguments go to the runner (another course file first, e.g.
# tools/course/scenarios/c_flat_turn.toml; --out FILE; --no-adaptation; --quiet). Sets up what
# it needs (the MuJoCo library from its Python wheel) by itself on a fresh machine. Its exit
# status is the runner's: 0 only when the team reached the goal safely.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

MUJOCO_DYNAMIC_LINK_DIR=$(bash tools/setup/mujoco.sh)
export MUJOCO_DYNAMIC_LINK_DIR
export LD_LIBRARY_PATH="$MUJOCO_DYNAMIC_LINK_DIR${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"

course=tools/course/scenarios/a_paper_obstacle_course.toml
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then
  course=$1
  shift
fi
cargo run --quiet --release --bin course -- "$course" "$@"
