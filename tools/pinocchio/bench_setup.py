#!/usr/bin/env python3
"""Prepares the Pinocchio side of `bench_rbd --vs-pinocchio`: writes the Go1 model (from
example-robot-data's URDF, free-flyer root) in Pinocchio's text serialization, and the
benchmark's configurations permuted from the project's joint order (FR, FL, RR, RL) into
Pinocchio's (tree order), followed by the four foot frame names.

Usage: bench_setup.py OUT_DIR CONFIGS_PROJECT_ORDER.txt
  input: first line N, then N lines of q (19) v (18) a (18), project order.
  output: OUT_DIR/go1_model.txt, OUT_DIR/configs_pinocchio.txt
"""
import os
import sys

import numpy as np
import pinocchio as pin

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from generate_reference import LEGS, PARTS, urdf_path  # noqa: E402


def main():
    out_dir, configs = sys.argv[1], sys.argv[2]
    model = pin.buildModelFromUrdf(urdf_path("go1"), pin.JointModelFreeFlyer())
    model.saveToText(os.path.join(out_dir, "go1_model.txt"))
    perm_q, perm_v = list(range(7)), list(range(6))
    for leg in LEGS:
        for part in PARTS:
            j = model.joints[model.getJointId(f"{leg}_{part}_joint")]
            perm_q.append(j.idx_q)
            perm_v.append(j.idx_v)
    with open(configs) as f:
        n = int(f.readline())
        rows = [np.array([float(x) for x in f.readline().split()]) for _ in range(n)]
    with open(os.path.join(out_dir, "configs_pinocchio.txt"), "w") as f:
        f.write(f"{n}\n")
        for row in rows:
            q, v, a = row[:19], row[19:37], row[37:55]
            qp, vp, ap = np.zeros(19), np.zeros(18), np.zeros(18)
            qp[perm_q], vp[perm_v], ap[perm_v] = q, v, a
            f.write(" ".join(repr(float(x)) for x in np.concatenate([qp, vp, ap])) + "\n")
        f.write(" ".join(f"{leg}_foot" for leg in LEGS) + "\n")


if __name__ == "__main__":
    main()
