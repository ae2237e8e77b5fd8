#!/usr/bin/env bash
# Creates (once) the project's Python environment in .venv with the reference libraries the tests
# compare against: Pinocchio (rigid-body dynamics) and example-robot-data (Unitree URDFs).
# Prints the environment's python path on stdout. Idempotent: a second call only checks.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
venv="$root/.venv"
stamp="$venv/.project-requirements"
requirements="pin==4.1.0 example-robot-data==6.0.0 numpy"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$requirements" ]; then
  python3 -m venv "$venv" >&2
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check $requirements >&2
  echo "$requirements" > "$stamp"
fi
"$venv/bin/python" -c 'import pinocchio' >&2
echo "$venv/bin/python"
