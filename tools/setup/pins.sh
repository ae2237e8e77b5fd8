# Sourced by the set-up scripts: reads tools/setup/pins.txt, the one place versions are written.
# pin_version KIND NAME   prints NAME's version of that kind, or fails naming what is missing.
# pin_list KIND           prints "name version" for every pin of that kind.
pins_file="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/pins.txt"

pin_list() {
  awk -v kind="$1" '$1 == kind { print $2, $3 }' "$pins_file"
}

pin_version() {
  local version
  version=$(awk -v kind="$1" -v name="$2" '$1 == kind && $2 == name { print $3 }' "$pins_file")
  if [ -z "$version" ]; then
    echo "pins.sh: no '$1 $2' line in $pins_file" >&2
    return 1
  fi
  echo "$version"
}
