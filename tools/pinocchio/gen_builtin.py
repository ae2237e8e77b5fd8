#!/usr/bin/env python3
"""Writes the built-in parameter sets of quad_model (firmware/model/src/builtin/<robot>.rs) from a
Unitree URDF, so the firmware carries Unitree's numbers without reading files.

Every record names the URDF link or joint it came from; nothing is merged or rounded here (the
merge of rigidly attached links into their moving body happens in quad_model itself, the same code
that the URDF loader uses, so built-in and loaded models agree by construction and a test checks it).

Continuous joints (no URDF position limits) get infinite limits here; the built-in models replace
position limits with Unitree's SDK numbers anyway.

Usage: gen_builtin.py ROBOT URDF_PATH SOURCE_NOTE > firmware/model/src/builtin/ROBOT.rs
"""
import sys
import xml.etree.ElementTree as ET

from robots import LEGS, PARTS


def floats(text, n):
    vals = [float(x) for x in text.split()] if text else [0.0] * n
    assert len(vals) == n, text
    return vals


def origin(el):
    o = el.find("origin") if el is not None else None
    if o is None:
        return [0.0] * 3, [0.0] * 3
    return floats(o.get("xyz", "0 0 0"), 3), floats(o.get("rpy", "0 0 0"), 3)


def lit(v):
    if v == float("inf"):
        return "f64::INFINITY"
    if v == float("-inf"):
        return "f64::NEG_INFINITY"
    r = repr(float(v))
    return r if ("." in r or "e" in r or "inf" in r) else r + ".0"


def arr(vs):
    return "[" + ", ".join(lit(v) for v in vs) + "]"


def main():
    robot, path, note = sys.argv[1], sys.argv[2], sys.argv[3]
    root = ET.parse(path).getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}
    links = {l.get("name"): l for l in root.findall("link")}
    parent_joint = {j.find("child").get("link"): j for j in joints.values()}
    moving = {}
    for li, leg in enumerate(LEGS):
        for pi, part in enumerate(PARTS):
            j = joints[f"{leg}_{part}_joint"]
            assert j.get("type") in ("revolute", "continuous"), j.get("name")
            moving[j.find("child").get("link")] = 1 + 3 * li + pi
    roots = [n for n in links if n not in parent_joint]
    assert len(roots) == 1, roots

    def body_and_chain(link):
        """Moving body a link is rigidly attached to, and the fixed-joint origins from that body's
        frame down to the link (outermost first)."""
        chain = []
        while link not in moving and link != roots[0]:
            j = parent_joint[link]
            assert j.get("type") == "fixed", (link, j.get("type"))
            chain.append(origin(j))
            link = j.find("parent").get("link")
        return (0 if link == roots[0] else moving[link]), list(reversed(chain))

    out = []
    w = out.append
    w(f"//! Built-in {robot} parameters: Unitree's numbers, one record per URDF link/joint.")
    w("//!")
    w(f"//! Source: {note}.")
    w("//! Written by tools/pinocchio/gen_builtin.py; regenerate rather than edit by hand.")
    w("//! Bodies: 0 = base (free flyer), 1 + 3·leg + joint in Unitree order FR, FL, RR, RL.")
    w("")
    w("// The URDF's literals verbatim (e.g. its 1.5707963267948966), not the std constants.")
    w("#![allow(clippy::approx_constant)]")
    w("")
    w("use crate::description::{Collision, Geometry, JointRecord, LinkRecord, Origin, RobotDescription};")
    w("")
    w("const fn o(xyz: [f64; 3], rpy: [f64; 3]) -> Origin {")
    w("    Origin { xyz, rpy }")
    w("}")
    w("")
    w("/// Every link that carries mass or a collision shape, grouped by the moving body it rides on.")
    w("static LINKS: &[LinkRecord] = &[")
    for name, l in links.items():
        inertial = l.find("inertial")
        mass = float(inertial.find("mass").get("value")) if inertial is not None else 0.0
        cols = []
        for c in l.findall("collision"):
            g = c.find("geometry")[0]
            xyz, rpy = origin(c)
            if g.tag == "box":
                s = floats(g.get("size"), 3)
                if max(s) < 0.005:  # sensor placeholders, not contact geometry
                    continue
                geo = f"Geometry::Box {{ size: {arr(s)} }}"
            elif g.tag == "cylinder":
                geo = f"Geometry::Cylinder {{ radius: {lit(float(g.get('radius')))}, length: {lit(float(g.get('length')))} }}"
            elif g.tag == "sphere":
                geo = f"Geometry::Sphere {{ radius: {lit(float(g.get('radius')))} }}"
            else:
                continue
            cols.append(f"Collision {{ origin: o({arr(xyz)}, {arr(rpy)}), geometry: {geo} }}")
        if mass == 0.0 and not cols:
            continue
        body, chain = body_and_chain(name)
        if inertial is not None:
            ixyz, irpy = origin(inertial)
            t = inertial.find("inertia")
            inertia = [float(t.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]
        else:
            ixyz, irpy, inertia = [0.0] * 3, [0.0] * 3, [0.0] * 6
        w("    LinkRecord {")
        w(f"        name: {name!r},".replace("'", '"'))
        w(f"        body: {body},")
        w("        chain: &[" + ", ".join(f"o({arr(x)}, {arr(r)})" for x, r in chain) + "],")
        w(f"        inertial: o({arr(ixyz)}, {arr(irpy)}),")
        w(f"        mass: {lit(mass)},")
        w(f"        inertia: {arr(inertia)},")
        w("        collision: &[" + ", ".join(cols) + "],")
        w("    },")
    w("];")
    w("")
    w("/// The twelve actuated joints in Unitree order, with the URDF's limits.")
    w("static JOINTS: [JointRecord; 12] = [")
    for leg in LEGS:
        for part in PARTS:
            j = joints[f"{leg}_{part}_joint"]
            pbody, pchain = body_and_chain(j.find("parent").get("link"))
            expected = 0 if part == "hip" else moving[j.find("child").get("link")] - 1
            assert pbody == expected, (j.get("name"), pbody)
            chain = pchain + [origin(j)]
            axis = floats(j.find("axis").get("xyz"), 3)
            lim = j.find("limit")
            w("    JointRecord {")
            w(f'        name: "{leg}_{part}_joint",')
            w("        chain: &[" + ", ".join(f"o({arr(x)}, {arr(r)})" for x, r in chain) + "],")
            w(f"        axis: {arr(axis)},")
            w(f"        lower: {lit(float(lim.get('lower', '-inf')))},")
            w(f"        upper: {lit(float(lim.get('upper', 'inf')))},")
            w(f"        effort: {lit(float(lim.get('effort')))},")
            w(f"        velocity: {lit(float(lim.get('velocity')))},")
            w("    },")
    w("];")
    w("")
    feet = []
    for leg in LEGS:
        body, chain = body_and_chain(f"{leg}_foot")
        assert body == 1 + 3 * LEGS.index(leg) + 2 and len(chain) == 1 and chain[0][1] == [0.0] * 3
        feet.append(arr(chain[0][0]))
    radius = None
    for c in links["FR_foot"].findall("collision"):
        g = c.find("geometry")[0]
        if g.tag == "sphere":
            radius = float(g.get("radius"))
    w("/// The whole description: links, joints, foot points (the foot link's origin in the calf frame).")
    w("pub(crate) static DESCRIPTION: RobotDescription = RobotDescription {")
    w(f'    name: "{robot}",')
    w("    links: LINKS,")
    w("    joints: &JOINTS,")
    w("    foot_in_calf: [" + ", ".join(feet) + "],")
    w(f"    foot_radius: {lit(radius)},")
    w("};")
    print("\n".join(out))


if __name__ == "__main__":
    main()
