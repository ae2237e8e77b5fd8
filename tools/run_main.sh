#!/usr/bin/env bash
# The project's main job. Sets up what it needs on a fresh machine by itself.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
cargo run --quiet --release -p tools --bin demo
