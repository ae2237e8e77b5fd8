#!/usr/bin/env bash
# Regenerates quad_model's Pinocchio reference data into a temporary folder and compares it with
# the committed data (firmware/model/tests/data): inputs must be identical, outputs equal within
# 2e-10 relative (five times tighter than the tests, see compare_reference.py). Fails loudly on any mismatch, so stale data cannot hide behind passing tests.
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
"$PYTHON" "$here/generate_reference.py" "$tmp"
"$PYTHON" "$here/compare_reference.py" "$root/firmware/model/tests/data" "$tmp"
