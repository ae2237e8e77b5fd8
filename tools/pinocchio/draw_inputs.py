#!/usr/bin/env python3
"""Draws, once per robot, the inputs of the Pinocchio reference cases (firmware/model/tests/data/inputs).

The inputs are data: drawn here once, committed, and read by generate_reference.py, which
regenerates only Pinocchio's outputs. (Repeating the draw is not reproducible bit for bit: the last
bit of a normalized quaternion depends on the numpy version and the CPU's vector path.)

Per case: base position uniform in [-1, 1]^3 m (4 decimals), a uniformly random unit quaternion
(x, y, z, w), joint angles uniform within the URDF limits ([-pi, pi] for a continuous joint;
5 decimals), v uniform in [-2, 2] and
a in [-5, 5] (4 decimals), all in the project's joint order (FR, FL, RR, RL; hip, thigh, calf).

Usage: draw_inputs.py ROBOT SEED [--cases N]   (refuses to overwrite an existing inputs file)
"""
import argparse
import json
import os
import sys

import numpy as np

from generate_reference import INPUTS_DIR
from robots import LEGS, PARTS, load


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot")
    parser.add_argument("seed", type=int)
    parser.add_argument("--cases", type=int, default=100)
    args = parser.parse_args()
    out = os.path.join(INPUTS_DIR, f"{args.robot}.json")
    if os.path.exists(out):
        sys.exit(f"draw_inputs: {out} exists; inputs are drawn once (delete it to redraw on purpose)")

    model = load(args.robot)[0]
    lower, upper = [], []
    for leg in LEGS:
        for part in PARTS:
            idx_q = model.joints[model.getJointId(f"{leg}_{part}_joint")].idx_q
            lo, hi = model.lowerPositionLimit[idx_q], model.upperPositionLimit[idx_q]
            # A continuous joint has no URDF limits: one full turn.
            lower.append(lo if np.isfinite(lo) else -np.pi)
            upper.append(hi if np.isfinite(hi) else np.pi)

    rng = np.random.default_rng(args.seed)
    cases = []
    for _ in range(args.cases):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q = np.concatenate([
            np.round(rng.uniform(-1.0, 1.0, 3), 4),
            quat,
            np.round(rng.uniform(np.array(lower), np.array(upper)), 5),
        ])
        v = np.round(rng.uniform(-2.0, 2.0, 18), 4)
        a = np.round(rng.uniform(-5.0, 5.0, 18), 4)
        cases.append({"q": [float(x) for x in q], "v": [float(x) for x in v], "a": [float(x) for x in a]})

    os.makedirs(INPUTS_DIR, exist_ok=True)
    with open(out, "w") as f:
        json.dump({"drawn_by": "tools/pinocchio/draw_inputs.py", "robot": args.robot, "seed": args.seed,
                   "cases": cases}, f, separators=(",", ":"))
        f.write("\n")
    print(f"draw_inputs: {len(cases)} cases -> {out}")


if __name__ == "__main__":
    main()
