#!/usr/bin/env bash
# Creates (once) the project's Python environment in .venv with the reference libraries the tests
# compare against: Pinocchio (rigid-body dynamics) and example-robot-data (Unitree URDFs), every
# package at the version tools/setup/pins.txt gives, and nothing else (installed without dependency
# resolution, then checked with `pip check`). Prints the environment's python path on stdout.
# Idempotent: while .venv holds exactly the pinned set, a second call only checks it.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
source "$here/pins.sh"
venv="$root/.venv"
stamp="$venv/.project-requirements"
requirements=$(pin_list pip | awk '{ print $1 "==" $2 }')

if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$requirements" ]; then
  if ! command -v python3 >/dev/null; then
    echo "python_env.sh: python3 is not installed; install Python 3.9 or newer" >&2
    exit 1
  fi
  # Debian and Ubuntu ship the venv module's ensurepip separately (python3-venv).
  if ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
      echo "python_env.sh: the Python venv module is missing; installing python3-venv" >&2
      apt-get update -qq >&2 && apt-get install -y -qq python3-venv >&2
    fi
    if ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
      echo "python_env.sh: python3 has no working venv module (on Debian/Ubuntu: apt-get install python3-venv)" >&2
      exit 1
    fi
  fi
  rm -rf "$venv"
  python3 -m venv "$venv" >&2
  # shellcheck disable=SC2086 # one requirement a word
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-cache-dir --no-deps $requirements >&2
  "$venv/bin/python" -m pip check >&2
  echo "$requirements" > "$stamp"
fi
"$venv/bin/python" -c 'import pinocchio' >&2
echo "$venv/bin/python"
