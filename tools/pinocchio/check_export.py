#!/usr/bin/env python3
"""Shows the export_urdf writer faithful: A1 and Go1 written from quad_model's built-in records
must be, for Pinocchio, the robots of example-robot-data's URDFs they were recorded from. Because
the same writer writes Aliengo's committed URDF from its records, that file then stands for the
built-in Aliengo (whose Unitree URDF no registry carries).

Per robot: total mass, and on the first CASES committed input cases (in the project's joint
order, mapped to each model's own order by joint name) the mass matrix (CRBA), RNEA and the foot
frame placements (position and rotation) must agree within TOLERANCE · max |reference| per
quantity. Visual meshes and the names of fixed joints are not compared (not in the records, and
neither changes the dynamics).

Usage: check_export.py WRITTEN_DIR   (holding export_urdf's ROBOT.urdf for every robot of
EXAMPLE_ROBOT_DATA)
"""
import json
import os
import sys

import numpy as np
import pinocchio as pin

from compare_reference import fail, scaled_error
from generate_reference import INPUTS_DIR
from robots import EXAMPLE_ROBOT_DATA, LEGS, PARTS, example_robot_data_urdf

CASES = 10
TOLERANCE = 1e-12


def project_order(model):
    """(perm_q, perm_v, foot frame ids): model indices of the project's q, v and feet."""
    perm_q, perm_v = list(range(7)), list(range(6))
    for leg in LEGS:
        for part in PARTS:
            jid = model.getJointId(f"{leg}_{part}_joint")
            assert jid < model.njoints, f"{leg}_{part}_joint missing"
            assert model.joints[jid].nq == 1, f"{leg}_{part}_joint is not a one-angle joint"
            perm_q.append(model.joints[jid].idx_q)
            perm_v.append(model.joints[jid].idx_v)
    feet = [model.getFrameId(f"{leg}_foot") for leg in LEGS]
    return np.array(perm_q), np.array(perm_v), feet


def evaluate(model, q, v, a):
    """Total mass and, at (q, v, a) in the project's order, M, τ and the foot placements."""
    data = model.createData()
    perm_q, perm_v, feet = project_order(model)
    qp, vp, ap = np.zeros(model.nq), np.zeros(model.nv), np.zeros(model.nv)
    qp[perm_q], vp[perm_v], ap[perm_v] = q, v, a
    m = pin.crba(model, data, qp)
    m = (np.triu(m) + np.triu(m, 1).T)[np.ix_(perm_v, perm_v)]
    tau = pin.rnea(model, data, qp, vp, ap)[perm_v]
    pin.framesForwardKinematics(model, data, qp)
    feet_pose = np.concatenate([np.concatenate([data.oMf[f].translation, data.oMf[f].rotation.ravel()]) for f in feet])
    return {"M": m.ravel(), "rnea": tau, "foot placements": feet_pose}


def main():
    written_dir = sys.argv[1]
    problems = []
    for robot in EXAMPLE_ROBOT_DATA:
        reference = pin.buildModelFromUrdf(example_robot_data_urdf(robot), pin.JointModelFreeFlyer())
        written = pin.buildModelFromUrdf(os.path.join(written_dir, f"{robot}.urdf"), pin.JointModelFreeFlyer())
        masses = [sum(i.mass for i in m.inertias) for m in (reference, written)]
        if abs(masses[0] - masses[1]) > TOLERANCE * masses[0]:
            problems.append(f"{robot}: total mass {masses[1]!r} written vs {masses[0]!r}")
        with open(os.path.join(INPUTS_DIR, f"{robot}.json")) as f:
            cases = json.load(f)["cases"][:CASES]
        worst = 0.0
        for i, case in enumerate(cases):
            q, v, a = (np.array(case[k], dtype=float) for k in ("q", "v", "a"))
            ref, ours = evaluate(reference, q, v, a), evaluate(written, q, v, a)
            for what in ref:
                err = scaled_error(ours[what], ref[what])
                worst = max(worst, err)
                if err > TOLERANCE:
                    problems.append(f"{robot} case {i}: {what}: scaled error {err:.3e} > {TOLERANCE:g}")
        print(f"check_export: {robot}: written URDF vs example-robot-data, {len(cases)} cases, worst scaled difference {worst:.3e}")
    if problems:
        fail("check_export: export_urdf's output is NOT the robot it was recorded from:", problems)
    print("check_export: export_urdf writes A1 and Go1 as Pinocchio reads example-robot-data's URDFs")


if __name__ == "__main__":
    main()
