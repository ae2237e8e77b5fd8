#!/usr/bin/env bash
# Fetches (once) the MuJoCo shared library and headers from the official Python wheel, at the
# version tools/setup/pins.txt gives, into .deps/mujoco, adds the libmujoco.so link mujoco-rs links
# against, and prints the library folder. Callers export MUJOCO_DYNAMIC_LINK_DIR and
# LD_LIBRARY_PATH to it.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
source "$here/pins.sh"
version=$(pin_version wheel mujoco)
dest="$root/.deps/mujoco"
lib="$dest/lib"
if [ ! -f "$lib/libmujoco.so.$version" ] || [ "$(readlink "$lib/libmujoco.so" 2>/dev/null)" != "libmujoco.so.$version" ]; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  python3 -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
    -d "$tmp" "mujoco==$version" >&2
  wheel=$(ls "$tmp"/mujoco-"$version"-*.whl)
  rm -rf "$dest"
  python3 - "$wheel" "$dest" "$version" <<'PY'
import sys, zipfile, os
wheel, dest, version = sys.argv[1], sys.argv[2], sys.argv[3]
library = f"mujoco/libmujoco.so.{version}"
os.makedirs(os.path.join(dest, "lib"), exist_ok=True)
with zipfile.ZipFile(wheel) as z:
    names = z.namelist()
    if library not in names:
        sys.exit(f"mujoco.sh: {library} is not in {os.path.basename(wheel)}")
    for name in names:
        if name == library:
            with open(os.path.join(dest, "lib", os.path.basename(library)), "wb") as f:
                f.write(z.read(name))
        elif name.startswith("mujoco/include/") and not name.endswith("/"):
            out = os.path.join(dest, "include", name[len("mujoco/include/"):])
            os.makedirs(os.path.dirname(out), exist_ok=True)
            with open(out, "wb") as f:
                f.write(z.read(name))
PY
  ln -sfn "libmujoco.so.$version" "$lib/libmujoco.so"
fi
test -f "$lib/libmujoco.so.$version"
echo "$lib"
