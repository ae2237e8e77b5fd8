#!/usr/bin/env python3
"""Compares committed reference data with freshly generated data (see check_reference.sh).

Metadata and inputs (q, v, a) must be identical; every output must agree within
2e-10 · max |fresh| per quantity. That is five times tighter than the Rust tests' 1e-9: the
generator is deterministic (a rerun here reproduces the file bit for bit); elsewhere the last of
the 11 stored digits may flip (at most 1e-10 relative), and a looser check would let a tampered or
stale reference use up the tests' whole margin. Exits non-zero with the first mismatches listed.

Usage: compare_reference.py COMMITTED_DIR FRESH_DIR
"""
import json
import os
import sys

from robots import ROBOTS

TOLERANCE = 2e-10
INPUTS = {"q", "v", "a", "case"}
# Lists of per-case outputs; every other key is metadata (compared exactly, as inputs are).
SECTIONS = ("cases", "full", "armature_cases")


def scaled_error(ours, reference):
    """max |ours - reference| / max |reference|: how the tests measure a quantity's error."""
    scale = max([1e-300] + [abs(x) for x in reference])
    return max(abs(a - b) for a, b in zip(ours, reference)) / scale


def fail(title, problems, hint=None):
    """Prints the first 40 problems under `title` (and `hint`) to stderr and exits non-zero."""
    print(title, file=sys.stderr)
    for p in problems[:40]:
        print("  " + p, file=sys.stderr)
    if len(problems) > 40:
        print(f"  ... and {len(problems) - 40} more", file=sys.stderr)
    if hint:
        print(hint, file=sys.stderr)
    sys.exit(1)


def main():
    committed_dir, fresh_dir = sys.argv[1], sys.argv[2]
    problems = []
    for robot in ROBOTS:
        with open(os.path.join(committed_dir, f"{robot}.json")) as f:
            old = json.load(f)
        with open(os.path.join(fresh_dir, f"{robot}.json")) as f:
            new = json.load(f)
        for key in new:
            if key in SECTIONS:
                continue
            if old.get(key) != new[key]:
                problems.append(f"{robot}: metadata {key!r}: committed {old.get(key)!r}, fresh {new[key]!r}")
        worst = 0.0
        for section in SECTIONS:
            if len(old.get(section, [])) != len(new[section]):
                problems.append(f"{robot}: {section}: {len(old.get(section, []))} committed vs {len(new[section])} fresh")
                continue
            for i, (o, n) in enumerate(zip(old[section], new[section])):
                if set(o) != set(n):
                    problems.append(f"{robot} {section}[{i}]: keys differ: {sorted(set(o) ^ set(n))}")
                    continue
                for key, fresh in n.items():
                    ref = o[key]
                    if key in INPUTS:
                        if ref != fresh:
                            problems.append(f"{robot} {section}[{i}].{key}: inputs differ")
                        continue
                    if len(ref) != len(fresh):
                        problems.append(f"{robot} {section}[{i}].{key}: length {len(ref)} vs {len(fresh)}")
                        continue
                    err = scaled_error(ref, fresh)
                    worst = max(worst, err)
                    if err > TOLERANCE:
                        problems.append(f"{robot} {section}[{i}].{key}: scaled error {err:.3e} > {TOLERANCE:g}")
        print(f"check_reference: {robot}: {len(new['cases'])} cases, {len(new['full'])} full, worst scaled difference {worst:.3e}")
    if problems:
        fail("check_reference: committed reference data does NOT match Pinocchio:", problems,
             "Regenerate with tools/pinocchio/generate_reference.py firmware/model/tests/data and review.")
    print("check_reference: committed data reproduces from Pinocchio")


if __name__ == "__main__":
    main()
