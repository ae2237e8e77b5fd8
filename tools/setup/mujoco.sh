#!/usr/bin/env bash
# Fetches (once) the MuJoCo 3.17.0 shared library and headers from the official Python wheel into
# .deps/mujoco, adds the libmujoco.so link mujoco-rs links against, and prints the library folder.
# Callers export MUJOCO_DYNAMIC_LINK_DIR and LD_LIBRARY_PATH to it.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
dest="$root/.deps/mujoco"
lib="$dest/lib"
if [ ! -f "$lib/libmujoco.so.3.17.0" ] || [ ! -L "$lib/libmujoco.so" ]; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  python3 -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
    -d "$tmp" mujoco==3.17.0 >&2
  wheel=$(ls "$tmp"/mujoco-3.17.0-*.whl)
  python3 - "$wheel" "$dest" <<'PY'
import sys, zipfile, os
wheel, dest = sys.argv[1], sys.argv[2]
os.makedirs(os.path.join(dest, "lib"), exist_ok=True)
with zipfile.ZipFile(wheel) as z:
    for name in z.namelist():
        if name == "mujoco/libmujoco.so.3.17.0":
            with open(os.path.join(dest, "lib", "libmujoco.so.3.17.0"), "wb") as f:
                f.write(z.read(name))
        elif name.startswith("mujoco/include/"):
            out = os.path.join(dest, "include", name[len("mujoco/include/"):])
            if name.endswith("/"):
                continue
            os.makedirs(os.path.dirname(out), exist_ok=True)
            with open(out, "wb") as f:
                f.write(z.read(name))
PY
  ln -sfn libmujoco.so.3.17.0 "$lib/libmujoco.so"
fi
test -f "$lib/libmujoco.so.3.17.0"
echo "$lib"
