"""The robots of quad_model's Pinocchio reference data, Unitree's joint naming, and the URDF that
Pinocchio loads for each robot (one definition for every script in this folder).

A1 and Go1: the URDFs of the pip package example-robot-data 6.0.0, of which
firmware/model/urdf/{a1,go1}.urdf are verbatim copies (checked on every use, because the Rust
tests load the copies). Aliengo: no registry carries Unitree's description, so Pinocchio loads
firmware/model/urdf/aliengo.urdf, which the export_urdf tool writes from quad_model's built-in
records; check_export.py shows that writer faithful by writing A1 and Go1 the same way.

Continuous joints (Aliengo's thighs): quad_model gives every leg joint one angle coordinate, a
continuous joint being a revolute one without position limits. Pinocchio's continuous joint lives
on the unit circle instead (q = (cos θ, sin θ), nq = 2), which would change the configuration
vector and make integrate/difference wrap angles. load() therefore reads such a joint as an
unbounded revolute joint, which is how quad_model reads it; the dynamics are the same either way.
"""
import os
import re
import sys
import sysconfig

LEGS = ["FR", "FL", "RR", "RL"]  # Unitree motor order, used everywhere in the project
PARTS = ["hip", "thigh", "calf"]
ROBOTS = ("a1", "go1", "aliengo")
# The robots whose URDF comes from example-robot-data; the others' are written by export_urdf.
EXAMPLE_ROBOT_DATA = ("a1", "go1")
URDF_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "firmware", "model", "urdf")


def example_robot_data_urdf(robot):
    """The URDF inside the installed example-robot-data (data-only cmeel package)."""
    roots = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    for root in roots:
        path = os.path.join(
            root, "cmeel.prefix", "share", "example-robot-data", "robots",
            f"{robot}_description", "urdf", f"{robot}.urdf",
        )
        if os.path.isfile(path):
            return path
    sys.exit(f"{robot}.urdf not found under {sorted(roots)}; install example-robot-data")


def reference_urdf(robot):
    """(path, label) of the URDF Pinocchio loads for `robot`; the label is recorded in the data."""
    copy = os.path.join(URDF_DIR, f"{robot}.urdf")
    if robot not in EXAMPLE_ROBOT_DATA:
        return copy, f"firmware/model/urdf/{robot}.urdf (written by export_urdf from quad_model's built-in records)"
    path = example_robot_data_urdf(robot)
    with open(copy, "rb") as a, open(path, "rb") as b:
        if a.read() != b.read():
            sys.exit(f"{copy} differs from {path}; re-copy it")
    return path, f"example-robot-data robots/{robot}_description/urdf/{robot}.urdf"


def load(robot):
    """(Pinocchio model with a free-flyer root, URDF path, label) for `robot`; continuous joints
    are read as revolute joints with infinite position limits (see the module notes)."""
    # Imported here so that the stdlib-only scripts (compare_reference.py, gen_builtin.py) can use
    # the names above without numpy or Pinocchio.
    import numpy as np
    import pinocchio as pin

    path, label = reference_urdf(robot)
    with open(path) as f:
        text = f.read()
    continuous = re.findall(r'<joint\s+name="([^"]+)"\s+type="continuous"', text)
    if continuous:
        text = re.sub(r'(<joint\s+name="[^"]+"\s+)type="continuous"', r'\1type="revolute"', text)
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    for name in continuous:
        idx_q = model.joints[model.getJointId(name)].idx_q
        model.lowerPositionLimit[idx_q] = -np.inf
        model.upperPositionLimit[idx_q] = np.inf
    return model, path, label
