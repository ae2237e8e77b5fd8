#!/usr/bin/env python3
"""Generates the Pinocchio reference data that quad_model's tests compare against.

For A1, Go1 and Aliengo (the URDFs named in robots.py: example-robot-data's for A1 and Go1, the
committed export_urdf output for Aliengo; loaded by Pinocchio with a free-flyer root joint) it reads the committed inputs (configurations, velocities and accelerations in
firmware/model/tests/data/inputs/ROBOT.json, drawn once by draw_inputs.py) and records what
Pinocchio computes: RNEA, nonlinear effects, gravity, foot positions, velocities and classical
accelerations at zero joint acceleration (J̇·v), foot Jacobians, CoM, its Jacobian, the centroidal
momentum matrix, and integrate/difference on the configuration manifold.

Ordering: Pinocchio orders the joints of these URDFs by its tree traversal (FL, FR, RL, RR); the
project uses Unitree's motor order (FR, FL, RR, RL). Everything written here is already permuted
into the project's order (q, v, a, every output vector, rows and columns of every matrix, the
order of the feet), so the Rust tests compare index by index. The permutation is derived from the
joint names, not hard-coded.

Size: every case stores the inputs and the vector outputs; the full matrices (M, foot Jacobians,
CoM Jacobian, A_g) are stored for the first FULL_CASES cases, and for all cases through their
products with the case's random acceleration `a` (M·a is tau − nle; J·a, J_c·a, A_g·a are stored),
which keeps the files small while every case still exercises every matrix.

Inputs are data, not a computation to repeat: they are read from the inputs file and written back
unchanged, so the result does not depend on this machine's numpy or vector unit; outputs carry 11
significant digits (rounding at most 5e-11 relative, 20
times below the tests' 1e-9). integrate/difference are recorded for the first LIE_CASES cases.

Armature: the main data are for the URDF's model, whose armature is zero (URDF has no such field).
`armature_cases` records RNEA and the full M of the first FULL_CASES cases once more with
`model.armature` set to ARMATURE (Unitree order, a different value on every joint so that a joint
mixed up shows), which Pinocchio adds to M's joint diagonal and, as armature·a, to the RNEA
torques.

Usage: generate_reference.py OUT_DIR   (writes OUT_DIR/ROBOT.json for every robot of robots.py)
"""
import hashlib
import json
import os
import sys

import numpy as np
import pinocchio as pin

from robots import LEGS, PARTS, ROBOTS, load

FULL_CASES = 3
LIE_CASES = 20
# kg·m² per joint, Unitree order: around Unitree's reflected rotor inertias (4e-3 to 1.2e-2).
ARMATURE = [round(4e-3 + 7e-4 * j, 6) for j in range(12)]
INPUTS_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "firmware", "model", "tests", "data", "inputs")


def read_inputs(robot):
    """The committed (q, v, a) of every case, as float arrays (JSON numbers read back exactly)."""
    path = os.path.join(INPUTS_DIR, f"{robot}.json")
    if not os.path.isfile(path):
        sys.exit(f"generate_reference: {path} missing; draw it once with draw_inputs.py")
    with open(path) as f:
        doc = json.load(f)
    draws = []
    for i, case in enumerate(doc["cases"]):
        q, v, a = (np.array(case[k], dtype=float) for k in ("q", "v", "a"))
        if q.shape != (19,) or v.shape != (18,) or a.shape != (18,):
            sys.exit(f"generate_reference: {path} case {i}: q/v/a must have 19/18/18 entries")
        draws.append((q, v, a))
    return draws


def num(x):
    """11 significant digits, as a JSON number."""
    return float(f"{x:.11g}")


def vec(xs):
    return [num(x) for x in np.asarray(xs).ravel()]


def main():
    out_dir = sys.argv[1]
    os.makedirs(out_dir, exist_ok=True)
    for robot in ROBOTS:
        # The Rust tests load the committed copies; load() checks they are the very files
        # Pinocchio reads.
        model, path, label = load(robot)
        text = open(path, "rb").read()
        data = model.createData()
        assert model.nq == 19 and model.nv == 18, (model.nq, model.nv)

        # perm_v[k] = Pinocchio's v index of our tangent index k (base identical); same for q.
        perm_v = list(range(6))
        perm_q = list(range(7))
        for leg in LEGS:
            for part in PARTS:
                jid = model.getJointId(f"{leg}_{part}_joint")
                assert jid < model.njoints, f"{leg}_{part}_joint missing"
                perm_v.append(model.joints[jid].idx_v)
                perm_q.append(model.joints[jid].idx_q)
        perm_v = np.array(perm_v)
        perm_q = np.array(perm_q)
        feet = [model.getFrameId(f"{leg}_foot") for leg in LEGS]

        def to_pin_q(q):
            out = np.zeros(19)
            out[perm_q] = q
            return out

        def to_pin_v(v):
            out = np.zeros(18)
            out[perm_v] = v
            return out

        def from_pin_q(q):
            return np.asarray(q)[perm_q]

        def from_pin_v(v):
            return np.asarray(v)[perm_v]

        draws = read_inputs(robot)
        cases, full = [], []
        for i in range(len(draws)):
            q, v, a = draws[i]
            qp, vp, ap = to_pin_q(q), to_pin_v(v), to_pin_v(a)
            tau = from_pin_v(pin.rnea(model, data, qp, vp, ap))
            nle = from_pin_v(pin.nonLinearEffects(model, data, qp, vp))
            g = from_pin_v(pin.computeGeneralizedGravity(model, data, qp))

            pin.forwardKinematics(model, data, qp, vp, np.zeros(18))
            pin.updateFramePlacements(model, data)
            lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            foot_pos = [data.oMf[f].translation.copy() for f in feet]
            foot_vel = [pin.getFrameVelocity(model, data, f, lwa).linear.copy() for f in feet]
            foot_acc = [pin.getFrameClassicalAcceleration(model, data, f, lwa).linear.copy() for f in feet]

            pin.computeJointJacobians(model, data, qp)
            pin.updateFramePlacements(model, data)
            jac = [pin.getFrameJacobian(model, data, f, lwa)[:3, perm_v] for f in feet]

            com = pin.centerOfMass(model, data, qp)
            jcom = pin.jacobianCenterOfMass(model, data, qp)[:, perm_v]
            ag = pin.ccrba(model, data, qp, vp)[:, perm_v].copy()

            m = pin.crba(model, data, qp)
            m = np.triu(m) + np.triu(m, 1).T
            m = m[np.ix_(perm_v, perm_v)]

            q_next = draws[(i + 1) % len(draws)][0]
            integ = from_pin_q(pin.integrate(model, qp, vp))
            diff = from_pin_v(pin.difference(model, qp, to_pin_q(q_next)))

            case = {
                "q": [float(x) for x in q],
                "v": [float(x) for x in v],
                "a": [float(x) for x in a],
                "tau": vec(tau),
                "nle": vec(nle),
                "g": vec(g),
                "foot_position": vec(foot_pos),
                "foot_velocity": vec(foot_vel),
                "foot_bias_acceleration": vec(foot_acc),
                "foot_jacobian_a": vec([j @ a for j in jac]),
                "com": vec(com),
                "com_jacobian_a": vec(jcom @ a),
                "centroidal_momentum_matrix_a": vec(ag @ a),
            }
            if i < LIE_CASES:
                case["integrate_q_v"] = vec(integ)
                case["difference_q_next"] = vec(diff)
            cases.append(case)
            if i < FULL_CASES:
                full.append({
                    "case": i,
                    "m": vec(m),
                    "foot_jacobian": vec(jac),
                    "com_jacobian": vec(jcom),
                    "centroidal_momentum_matrix": vec(ag),
                })
        # The same dynamics with armature on the joints (the model is restored afterwards).
        armature_cases = []
        model.armature = to_pin_v(np.concatenate([np.zeros(6), ARMATURE]))
        arm_data = model.createData()
        for i in range(FULL_CASES):
            q, v, a = draws[i]
            qp, vp, ap = to_pin_q(q), to_pin_v(v), to_pin_v(a)
            tau = from_pin_v(pin.rnea(model, arm_data, qp, vp, ap))
            m = pin.crba(model, arm_data, qp)
            m = np.triu(m) + np.triu(m, 1).T
            armature_cases.append({"case": i, "tau": vec(tau), "m": vec(m[np.ix_(perm_v, perm_v)])})
        model.armature = np.zeros(18)
        doc = {
            "generator": "tools/pinocchio/generate_reference.py",
            "pinocchio_version": pin.__version__,
            "robot": robot,
            "urdf": label,
            "urdf_sha256": hashlib.sha256(text).hexdigest(),
            "joint_order": [f"{leg}_{part}_joint" for leg in LEGS for part in PARTS],
            "pinocchio_joint_order": [n for n in model.names[2:]],
            "layout": "matrices row-major; foot quantities stacked FR, FL, RR, RL; "
                      "difference_q_next = difference(q of this case, q of the next case, wrapping to case 0)",
            "total_mass": num(sum(inertia.mass for inertia in model.inertias)),
            "cases": cases,
            "full": full,
            "armature": ARMATURE,
            "armature_cases": armature_cases,
        }
        with open(os.path.join(out_dir, f"{robot}.json"), "w") as f:
            json.dump(doc, f, separators=(",", ":"))
            f.write("\n")


if __name__ == "__main__":
    main()
