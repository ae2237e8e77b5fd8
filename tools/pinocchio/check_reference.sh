#!/usr/bin/env bash
# Regenerates quad_model's Pinocchio reference data into a temporary folder from the committed
# inputs (firmware/model/tests/data/inputs, drawn once by draw_inputs.py) and compares it with the
# committed data (firmware/model/tests/data): the inputs must come back identical, the outputs equal
# within 2e-10 relative (five times tighter than the tests, see compare_reference.py). Fails loudly
# on any mismatch, so stale data cannot hide behind passing tests.
# First, Aliengo's URDF (firmware/model/urdf/aliengo.urdf, written by export_urdf from the built-in
# records) must be what the writer produces today, and the writer must be faithful: A1 and Go1
# written the same way are, for Pinocchio, example-robot-data's robots (check_export.py).
# Uses $PYTHON (the project's venv python) when set, else creates/finds it with
# tools/setup/python_env.sh.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
if [ -z "${PYTHON:-}" ]; then
  PYTHON=$(bash "$root/tools/setup/python_env.sh")
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

mkdir "$tmp/export"
for robot in $("$PYTHON" -c 'import sys; sys.path.insert(0, sys.argv[1]); import robots; print(*robots.ROBOTS)' "$here"); do
  cargo run --quiet --manifest-path "$root/Cargo.toml" -p tools --bin export_urdf -- "$robot" >"$tmp/export/$robot.urdf"
done
if ! cmp -s "$tmp/export/aliengo.urdf" "$root/firmware/model/urdf/aliengo.urdf"; then
  echo "check_reference: firmware/model/urdf/aliengo.urdf is not export_urdf's output; rewrite it with" >&2
  echo "  cargo run -p tools --bin export_urdf -- aliengo > firmware/model/urdf/aliengo.urdf" >&2
  exit 1
fi
echo "check_reference: firmware/model/urdf/aliengo.urdf is export_urdf's output"
"$PYTHON" "$here/check_export.py" "$tmp/export"

"$PYTHON" "$here/generate_reference.py" "$tmp"
"$PYTHON" "$here/compare_reference.py" "$root/firmware/model/tests/data" "$tmp"

# The comparison must also fail when it should: a copy of the fresh data with one output moved by
# 1e-8 relative (the tests' own tolerance is 1e-9) has to be refused. The output moved is the
# largest entry of its quantity, because both the tests and compare_reference.py scale errors by
# that entry (moving a small entry by 1e-8 of itself stays below their thresholds).
mkdir "$tmp/stale"
"$PYTHON" - "$tmp" "$here" <<'PY'
import json, os, sys
tmp = sys.argv[1]
sys.path.insert(0, sys.argv[2])
from robots import ROBOTS
for robot in ROBOTS:
    with open(os.path.join(tmp, f"{robot}.json")) as f:
        doc = json.load(f)
    if robot == "go1":
        nle = doc["cases"][17]["nle"]
        nle[max(range(len(nle)), key=lambda k: abs(nle[k]))] *= 1 + 1e-8
    with open(os.path.join(tmp, "stale", f"{robot}.json"), "w") as f:
        json.dump(doc, f)
PY
if "$PYTHON" "$here/compare_reference.py" "$tmp/stale" "$tmp" >/dev/null 2>&1; then
  echo "check_reference: the comparison accepted stale data (one output off by 1e-8 relative)" >&2
  exit 1
fi
echo "check_reference: stale data (one output off by 1e-8) is refused"
