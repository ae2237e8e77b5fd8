#!/usr/bin/env bash
# Makes sure the Rust tools the test command uses are there, at the versions tools/setup/pins.txt
# gives: the C compiler Rust links with (gcc from apt where it is missing and we are root), the
# rustfmt and clippy components and the bare-metal target (through rustup), and cargo-nextest. A
# cargo-nextest of the pinned version already on PATH is used as it is; otherwise the pinned
# version is built once with `cargo install --locked` into .deps/cargo (a few minutes) and reused
# from there. Prints the folder to put first on PATH (empty when none is needed).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
source "$here/pins.sh"

if ! command -v cargo >/dev/null || ! command -v rustup >/dev/null; then
  echo "rust_tools.sh: cargo and rustup are needed (https://rustup.rs)" >&2
  exit 1
fi

# Rust links through the system C compiler (`cc`), and a few dependencies build C code with it.
if ! command -v cc >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "rust_tools.sh: no C compiler (cc) for linking; installing gcc" >&2
    apt-get update -qq >&2 && apt-get install -y -qq gcc libc6-dev >&2
  fi
  command -v cc >/dev/null || { echo "rust_tools.sh: no C compiler (cc); install gcc (Debian/Ubuntu: apt-get install gcc)" >&2; exit 1; }
fi

# ensure_rustup KIND: adds every pinned rustup component or target (KIND) that is missing.
ensure_rustup() {
  local kind=$1 installed name
  installed=$(rustup "$kind" list --installed)
  while read -r name _; do
    # Components are listed with their host triple appended, targets as they are.
    if ! grep -qE "^$name(-|\$)" <<<"$installed"; then
      echo "rust_tools.sh: adding the $name $kind" >&2
      rustup "$kind" add "$name" >&2
    fi
  done < <(pin_list "$kind")
}
ensure_rustup component
ensure_rustup target

nextest_version=$(pin_version cargo cargo-nextest)
nextest_ok() { # $1: a cargo-nextest binary
  [ -x "$1" ] && "$1" nextest --version 2>/dev/null | grep -q "^cargo-nextest $nextest_version "
}
local_bin="$root/.deps/cargo/bin"
if nextest_ok "$(command -v cargo-nextest || true)"; then
  echo ""
elif nextest_ok "$local_bin/cargo-nextest"; then
  echo "$local_bin"
else
  echo "rust_tools.sh: building cargo-nextest $nextest_version into .deps/cargo (once)" >&2
  cargo install --quiet --locked --root "$root/.deps/cargo" cargo-nextest --version "=$nextest_version" >&2
  nextest_ok "$local_bin/cargo-nextest" || { echo "rust_tools.sh: cargo-nextest $nextest_version did not install" >&2; exit 1; }
  echo "$local_bin"
fi
