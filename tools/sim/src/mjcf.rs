//! MJCF text generated from a [`Scenario`] and the firmware's robot descriptions.
//!
//! Why generate rather than load Unitree's files: MuJoCo's URDF import turns the A1 into a
//! fixed-base model and rejects Go1's massless base link, and the team (rod closing a kinematic
//! loop, payload) has no file anyway. Generating the text from `quad_model`'s URDF-shaped records
//! keeps the simulated robot numerically the robot the controller models.
//!
//! Modelling choices, all visible in the generated text:
//! - Each moving body gets ONE inertial: the URDF links riding on it merged with the parallel-axis
//!   theorem, as Pinocchio (and `quad_model`) merge fixed joints. Collision shapes are kept per
//!   link; the calf's foot sphere is replaced by a named sphere at the model's foot point.
//! - Collision filtering by bits: static geometry (ground, terrain, obstacles) has contype 1 /
//!   conaffinity 2, everything that moves (robots, rod, payload) contype 2 / conaffinity 1, so
//!   movers hit the world but not each other (robots do not self-collide, as on the real team
//!   where legs of one robot never meet; robot–robot contact is not modelled).
//! - The rod: two hinges (yaw about base z, then roll about base x) at robot 0's anchor, the rigid
//!   rod, two hinges (roll, yaw) at its far end to a small end link, and a `weld` equality from
//!   that end link to robot 1's trunk. That gives exactly the paper's two rotational DOF at each
//!   connection and closes the loop with six independent constraint rows (robot 1's trunk is a free
//!   body, so none of the rows is redundant).
//! - Each hinge's `armature` is the robot model's ([`quad_model::Model::armature`], the motors'
//!   reflected rotor inertia), so the simulated rotors are the ones the controllers model.
//! - Motors are `motor` actuators with gear 1 whose controls the simulator computes (hybrid PD +
//!   feed-forward, torque and speed clamps) at every physics step.

use crate::scenario::{Obstacle, Scenario};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use quad_model::Model;
use quad_model::description::{Geometry, Origin, RobotDescription};
use std::fmt::Write;

/// Leg names in Unitree order.
pub const LEG_NAMES: [&str; 4] = ["FR", "FL", "RR", "RL"];
/// Joint names within a leg.
pub const JOINT_NAMES: [&str; 3] = ["hip", "thigh", "calf"];

/// Mass of each of the four small gimbal bodies of the rod joints (kg): MuJoCo needs moving bodies
/// with mass; this is 0.2 kg in total, counted in the team's true mass.
pub const GIMBAL_MASS_KG: f64 = 0.05;

fn f(x: f64) -> String {
    // Shortest text that parses back to the same f64, so the MJCF carries the exact numbers.
    format!("{x:?}")
}

fn v3(v: &[f64; 3]) -> String {
    format!("{} {} {}", f(v[0]), f(v[1]), f(v[2]))
}

fn q4(q: &UnitQuaternion<f64>) -> String {
    format!("{} {} {} {}", f(q.w), f(q.i), f(q.j), f(q.k))
}

fn rot(o: &Origin) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2])
}

/// Composes a chain of URDF origins into one placement (translation, rotation).
fn compose(chain: &[Origin]) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let mut p = Vector3::zeros();
    let mut r = UnitQuaternion::identity();
    for o in chain {
        p += r * Vector3::from(o.xyz);
        r *= rot(o);
    }
    (p, r)
}

/// Merged mass properties of one moving body (body frame).
struct Merged {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

fn merge_inertials(desc: &RobotDescription, body: usize) -> Merged {
    let mut mass = 0.0;
    let mut first = Vector3::zeros();
    let mut parts = Vec::new();
    for link in desc.links.iter().filter(|l| l.body == body && l.mass > 0.0) {
        let (p, r) = compose(link.chain);
        let c = p + r * Vector3::from(link.inertial.xyz);
        let ri = r * rot(&link.inertial);
        let [ixx, ixy, ixz, iyy, iyz, izz] = link.inertia;
        let local = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let rm = ri.to_rotation_matrix();
        let i_body = rm.matrix() * local * rm.matrix().transpose();
        mass += link.mass;
        first += link.mass * c;
        parts.push((link.mass, c, i_body));
    }
    let com = if mass > 0.0 {
        first / mass
    } else {
        Vector3::zeros()
    };
    let mut inertia = Matrix3::zeros();
    for (m, c, i) in parts {
        let d = c - com;
        inertia += i + m * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
    }
    Merged { mass, com, inertia }
}

fn inertial_xml(out: &mut String, m: &Merged, indent: &str) {
    let i = &m.inertia;
    let _ = writeln!(
        out,
        "{indent}<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
        v3(&[m.com.x, m.com.y, m.com.z]),
        f(m.mass),
        f(i[(0, 0)]),
        f(i[(1, 1)]),
        f(i[(2, 2)]),
        f(i[(0, 1)]),
        f(i[(0, 2)]),
        f(i[(1, 2)])
    );
}

/// Collision geoms of the links riding on `body`; foot spheres on calves are skipped (the builder
/// writes a named foot sphere instead).
fn link_geoms(out: &mut String, desc: &RobotDescription, body: usize, prefix: &str, indent: &str) {
    let is_calf = body > 0 && (body - 1) % 3 == 2;
    let mut k = 0;
    for link in desc.links.iter().filter(|l| l.body == body) {
        let (p, r) = compose(link.chain);
        for c in link.collision {
            let gp = p + r * Vector3::from(c.origin.xyz);
            let gr = r * rot(&c.origin);
            let (ty, size) = match c.geometry {
                Geometry::Box { size } => {
                    ("box", v3(&[size[0] / 2.0, size[1] / 2.0, size[2] / 2.0]))
                }
                Geometry::Cylinder { radius, length } => {
                    ("cylinder", format!("{} {}", f(radius), f(length / 2.0)))
                }
                Geometry::Sphere { radius } => {
                    if is_calf {
                        continue;
                    }
                    ("sphere", f(radius))
                }
            };
            let _ = writeln!(
                out,
                "{indent}<geom name=\"{prefix}{}_{k}\" type=\"{ty}\" size=\"{size}\" pos=\"{}\" quat=\"{}\" class=\"mover\"/>",
                link.name,
                v3(&[gp.x, gp.y, gp.z]),
                q4(&gr)
            );
            k += 1;
        }
    }
}

/// Position of the IMU in the base frame: the URDF's `imu_link` if present, else the base origin.
pub fn imu_position(desc: &RobotDescription) -> [f64; 3] {
    desc.links
        .iter()
        .find(|l| l.name == "imu_link" && l.body == 0)
        .map(|l| {
            let (p, _) = compose(l.chain);
            [p.x, p.y, p.z]
        })
        .unwrap_or([0.0; 3])
}

/// Name prefix of robot `i`'s elements (`r0_`, `r1_`).
pub fn robot_prefix(i: usize) -> String {
    format!("r{i}_")
}

/// MJCF name of robot `i`'s joint `j` (Unitree index).
pub fn joint_name(i: usize, j: usize) -> String {
    format!("r{i}_{}_{}_joint", LEG_NAMES[j / 3], JOINT_NAMES[j % 3])
}

/// MJCF name of robot `i`'s motor `j`.
pub fn motor_name(i: usize, j: usize) -> String {
    format!("r{i}_{}_{}_motor", LEG_NAMES[j / 3], JOINT_NAMES[j % 3])
}

/// MJCF name of robot `i`'s foot sphere on `leg`.
pub fn foot_name(i: usize, leg: usize) -> String {
    format!("r{i}_{}_foot", LEG_NAMES[leg])
}

/// Writes one robot (trunk with its free joint, legs, motors are written separately).
fn robot_xml(out: &mut String, i: usize, desc: &RobotDescription, model: &Model, scn: &Scenario) {
    let limits = model.limits();
    let spec = &scn.robots[i];
    let pre = robot_prefix(i);
    let _ = writeln!(
        out,
        "    <body name=\"{pre}trunk\" pos=\"{}\">",
        v3(&spec.base_position)
    );
    let _ = writeln!(out, "      <freejoint name=\"{pre}root\"/>");
    inertial_xml(out, &merge_inertials(desc, 0), "      ");
    link_geoms(out, desc, 0, &pre, "      ");
    let _ = writeln!(
        out,
        "      <site name=\"{pre}imu\" pos=\"{}\"/>",
        v3(&imu_position(desc))
    );
    let _ = writeln!(
        out,
        "      <site name=\"{pre}anchor\" pos=\"{}\"/>",
        v3(&spec.rod_anchor_in_base)
    );
    for (leg, leg_name) in LEG_NAMES.iter().enumerate() {
        let mut indent = String::from("      ");
        for (j, joint_short) in JOINT_NAMES.iter().enumerate() {
            let idx = 3 * leg + j;
            let joint = &desc.joints[idx];
            let (p, r) = compose(joint.chain);
            let axis = Vector3::from(joint.axis).normalize();
            let _ = writeln!(
                out,
                "{indent}<body name=\"{pre}{}_{}\" pos=\"{}\" quat=\"{}\">",
                leg_name,
                joint_short,
                v3(&[p.x, p.y, p.z]),
                q4(&r)
            );
            indent.push_str("  ");
            let _ = writeln!(
                out,
                "{indent}<joint name=\"{}\" type=\"hinge\" axis=\"{}\" range=\"{} {}\" armature=\"{}\" damping=\"{}\" frictionloss=\"{}\"/>",
                joint_name(i, idx),
                v3(&[axis.x, axis.y, axis.z]),
                f(limits.q_min[idx]),
                f(limits.q_max[idx]),
                f(model.armature()[idx]),
                f(scn.physics.joint_damping),
                f(scn.physics.joint_frictionloss)
            );
            let body = 1 + idx;
            inertial_xml(out, &merge_inertials(desc, body), &indent);
            link_geoms(out, desc, body, &pre, &indent);
            if j == 2 {
                let _ = writeln!(
                    out,
                    "{indent}<geom name=\"{}\" type=\"sphere\" size=\"{}\" pos=\"{}\" class=\"mover\" condim=\"3\"/>",
                    foot_name(i, leg),
                    f(desc.foot_radius),
                    v3(&desc.foot_in_calf[leg])
                );
            }
        }
        for _ in 0..3 {
            indent.truncate(indent.len() - 2);
            let _ = writeln!(out, "{indent}</body>");
        }
    }
    if let (0, Some(team)) = (i, &scn.team) {
        rod_xml(out, scn, team);
    }
    let _ = writeln!(out, "    </body>");
}

fn gimbal_inertial(out: &mut String, indent: &str) {
    let _ = writeln!(
        out,
        "{indent}<inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"2e-5 2e-5 2e-5\"/>",
        f(GIMBAL_MASS_KG)
    );
}

fn rod_xml(out: &mut String, scn: &Scenario, team: &crate::scenario::TeamSpec) {
    let a = scn.robots[0].rod_anchor_in_base;
    let l = team.rod.length_m;
    let m = team.rod.mass_kg;
    let r = team.rod.radius_m;
    let _ = writeln!(out, "      <body name=\"rod_yaw_a\" pos=\"{}\">", v3(&a));
    let _ = writeln!(
        out,
        "        <joint name=\"rod_yaw_a_joint\" type=\"hinge\" axis=\"0 0 1\"/>"
    );
    gimbal_inertial(out, "        ");
    let _ = writeln!(out, "        <body name=\"rod\">");
    let _ = writeln!(
        out,
        "          <joint name=\"rod_roll_a_joint\" type=\"hinge\" axis=\"1 0 0\"/>"
    );
    // Uniform slender rod along −y: I = m l²/12 across, m r²/2 along.
    let i_across = m * l * l / 12.0;
    let i_along = m * r * r / 2.0;
    let _ = writeln!(
        out,
        "          <inertial pos=\"0 {} 0\" mass=\"{}\" diaginertia=\"{} {} {}\"/>",
        f(-l / 2.0),
        f(m),
        f(i_across),
        f(i_along),
        f(i_across)
    );
    // The capsule stops short of both anchors so it does not start inside the trunks' boxes
    // (movers do not collide with each other anyway; this keeps obstacle distances honest).
    let _ = writeln!(
        out,
        "          <geom name=\"rod_geom\" type=\"capsule\" fromto=\"0 0 0 0 {} 0\" size=\"{}\" class=\"mover\"/>",
        f(-l),
        f(r)
    );
    let p = &team.payload;
    let _ = writeln!(
        out,
        "          <body name=\"payload\" pos=\"0 {} {}\">",
        f(-l / 2.0),
        f(-p.drop_m)
    );
    let h = p.half_extents;
    let [ixx, iyy, izz] = p.principal_inertia_kgm2();
    let _ = writeln!(
        out,
        "            <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{} {} {}\"/>",
        f(p.mass_kg),
        f(ixx),
        f(iyy),
        f(izz)
    );
    let _ = writeln!(
        out,
        "            <geom name=\"payload_geom\" type=\"box\" size=\"{}\" class=\"mover\"/>",
        v3(&h)
    );
    let _ = writeln!(out, "          </body>");
    let _ = writeln!(
        out,
        "          <body name=\"rod_roll_b\" pos=\"0 {} 0\">",
        f(-l)
    );
    let _ = writeln!(
        out,
        "            <joint name=\"rod_roll_b_joint\" type=\"hinge\" axis=\"1 0 0\"/>"
    );
    gimbal_inertial(out, "            ");
    let _ = writeln!(out, "            <body name=\"rod_yaw_b\">");
    let _ = writeln!(
        out,
        "              <joint name=\"rod_yaw_b_joint\" type=\"hinge\" axis=\"0 0 1\"/>"
    );
    gimbal_inertial(out, "              ");
    let _ = writeln!(out, "            </body>");
    let _ = writeln!(out, "          </body>");
    let _ = writeln!(out, "        </body>");
    let _ = writeln!(out, "      </body>");
}

/// The complete MJCF text for a validated scenario, with the descriptions of its robots.
///
/// Geometry and mass come from the URDF-shaped descriptions; joint ranges, peak torques and speeds
/// from the models' limits (the SDK position limits the firmware enforces), joint armature from
/// the models.
pub fn generate(scn: &Scenario, descs: &[&RobotDescription], models: &[Model]) -> String {
    let mut out = String::new();
    let mu = scn.physics.friction;
    let _ = writeln!(out, "<mujoco model=\"team\">");
    let _ = writeln!(
        out,
        "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>"
    );
    let _ = writeln!(
        out,
        "  <option timestep=\"{}\" gravity=\"0 0 {}\" integrator=\"implicitfast\" cone=\"elliptic\"/>",
        f(scn.physics_dt_s()),
        f(-scn.physics.gravity)
    );
    let _ = writeln!(out, "  <default>");
    let _ = writeln!(
        out,
        "    <default class=\"static\"><geom contype=\"1\" conaffinity=\"2\" friction=\"{} 0.005 0.0001\"/></default>",
        f(mu)
    );
    let _ = writeln!(
        out,
        "    <default class=\"mover\"><geom contype=\"2\" conaffinity=\"1\" friction=\"{} 0.005 0.0001\"/></default>",
        f(mu)
    );
    let _ = writeln!(out, "  </default>");
    let _ = writeln!(out, "  <worldbody>");
    if scn.ground_plane {
        let _ = writeln!(
            out,
            "    <geom name=\"ground\" type=\"plane\" size=\"0 0 1\" class=\"static\"/>"
        );
    }
    for (k, b) in scn.terrain.iter().enumerate() {
        let _ = writeln!(
            out,
            "    <geom name=\"terrain_{k}\" type=\"box\" pos=\"{}\" size=\"{}\" class=\"static\"/>",
            v3(&b.center),
            v3(&b.half_extents)
        );
    }
    for (k, r) in scn.ramps.iter().enumerate() {
        let (center, half, angle) = r.as_box();
        let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), angle);
        let _ = writeln!(
            out,
            "    <geom name=\"ramp_{k}\" type=\"box\" pos=\"{}\" quat=\"{}\" size=\"{}\" class=\"static\"/>",
            v3(&center),
            q4(&q),
            v3(&half)
        );
    }
    for (k, o) in scn.obstacles.iter().enumerate() {
        let name = format!("obstacle_{k}");
        let identity = q4(&UnitQuaternion::identity());
        let geom = match o {
            Obstacle::Sphere { center, radius_m } => format!(
                "type=\"sphere\" pos=\"{}\" quat=\"{identity}\" size=\"{}\"",
                v3(&(*center).into()),
                f(*radius_m)
            ),
            Obstacle::Box {
                center,
                half_extents,
            } => format!(
                "type=\"box\" pos=\"{}\" quat=\"{identity}\" size=\"{}\"",
                v3(&(*center).into()),
                v3(&(*half_extents).into())
            ),
            // The capsule from `a` to `b`: MuJoCo places and orients it from the two ends.
            Obstacle::Bar { a, b, radius_m } => {
                let (a, b): ([f64; 3], [f64; 3]) = ((*a).into(), (*b).into());
                format!(
                    "type=\"capsule\" fromto=\"{} {}\" size=\"{}\"",
                    v3(&a),
                    v3(&b),
                    f(*radius_m)
                )
            }
        };
        let _ = writeln!(out, "    <geom name=\"{name}\" {geom} class=\"static\"/>");
    }
    for (i, d) in descs.iter().enumerate() {
        robot_xml(&mut out, i, d, &models[i], scn);
    }
    let _ = writeln!(out, "  </worldbody>");
    if scn.team.is_some() {
        let _ = writeln!(out, "  <equality>");
        // A stiff weld (time constant of 4 physics steps; MuJoCo needs at least 2 to stay stable)
        // keeps the rigid rod's length error small.
        let _ = writeln!(
            out,
            "    <weld name=\"rod_closure\" body1=\"rod_yaw_b\" body2=\"r1_trunk\" solref=\"{} 1\" solimp=\"0.95 0.99 0.001\"/>",
            f(4.0 * scn.physics_dt_s())
        );
        let _ = writeln!(out, "  </equality>");
    }
    let _ = writeln!(out, "  <actuator>");
    for (i, m) in models.iter().enumerate() {
        for j in 0..12 {
            let t = m.limits().tau_max[j];
            let _ = writeln!(
                out,
                "    <motor name=\"{}\" joint=\"{}\" gear=\"1\" ctrlrange=\"{} {}\"/>",
                motor_name(i, j),
                joint_name(i, j),
                f(-t),
                f(t)
            );
        }
    }
    let _ = writeln!(out, "  </actuator>");
    let _ = writeln!(out, "  <sensor>");
    for i in 0..descs.len() {
        let _ = writeln!(
            out,
            "    <accelerometer name=\"r{i}_accel\" site=\"r{i}_imu\"/>"
        );
    }
    let _ = writeln!(out, "  </sensor>");
    let _ = writeln!(out, "</mujoco>");
    out
}
