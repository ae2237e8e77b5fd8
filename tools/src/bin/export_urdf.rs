//! Writes a URDF from one of quad_model's built-in descriptions, so a robot whose Unitree URDF
//! cannot be copied into the repository (Aliengo) still has a URDF for the loader tests and for
//! Pinocchio, carrying exactly the numbers the firmware runs on.
//!
//! Usage: `export_urdf ROBOT > firmware/model/urdf/ROBOT.urdf` (ROBOT: a1, go1, aliengo).
//!
//! What is written: every link record (inertial, mass, inertia, collision shapes), the twelve
//! revolute joints with their origin, axis and URDF limits, and the fixed joints that attach the
//! other links, in Unitree's tree and names (`base` → `floating_base` → `trunk`, legs
//! `{leg}_{hip,thigh,calf}_joint`, feet on `{leg}_foot_fixed`). The records keep each link's
//! chain of fixed-joint origins from its moving body, not its parent link, so the tree is
//! recovered from the chains: a link's parent is the link on the same body whose chain is its own
//! minus the last origin. Fixed joints are not named in the records; they get Unitree's names
//! where the pattern is fixed (`floating_base`, `imu_joint`, `{leg}_foot_fixed`) and
//! `{child}_joint` otherwise (Unitree's own pattern for rotors). Visual meshes are not in the
//! records and are not written. Numbers use Rust's shortest round-trip form (`{:?}`), so a
//! parser reads back the very `f64` of the record.

use std::fmt::Write as _;
use std::process::ExitCode;

use quad_model::Model;
use quad_model::description::{Collision, Geometry, LinkRecord, Origin, RobotDescription};

/// Unitree's name of the free-flyer root link, used when its record is absent (a link with
/// neither mass nor collision shape has none).
const ROOT_LINK: &str = "base";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [robot] = args.as_slice() else {
        eprintln!("usage: export_urdf ROBOT   (a1, go1, aliengo; the URDF goes to stdout)");
        return ExitCode::from(2);
    };
    let Some(description) = Model::built_in_description(robot) else {
        eprintln!("export_urdf: no built-in description named {robot:?} (a1, go1, aliengo)");
        return ExitCode::from(2);
    };
    match urdf(description) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("export_urdf: {robot}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The URDF text of `d`.
///
/// # Errors
/// If a record's chain has no parent link among the records (the tree cannot be recovered).
fn urdf(d: &RobotDescription) -> Result<String, String> {
    let mut out = String::new();
    let w = &mut out;
    // Writing into a String cannot fail. (XML forbids a double hyphen inside the comment, hence no
    // command line there.)
    let _ = writeln!(w, r#"<?xml version="1.0" ?>"#);
    let _ = writeln!(
        w,
        "<!-- Written by the export_urdf tool (tools/src/bin/export_urdf.rs) from quad_model's \
         built-in records of {0} (firmware/model/src/builtin/{0}.rs, whose header names the \
         source); regenerate rather than edit. -->",
        d.name
    );
    let _ = writeln!(w, r#"<robot name="{}">"#, d.name);
    if !d.links.iter().any(|l| l.body == 0 && l.chain.is_empty()) {
        let _ = writeln!(w, r#"  <link name="{ROOT_LINK}"/>"#);
    }
    for link in d.links {
        if let Some((last, outer)) = link.chain.split_last() {
            let parent = link_at(d, link.body, outer)?;
            write_joint(
                w,
                &fixed_joint_name(link.name),
                &parent,
                link.name,
                last,
                None,
            );
        } else if link.body > 0 {
            write_actuated_joint(w, d, link.body - 1)?;
        }
        write_link(w, link);
    }
    // Moving bodies whose own link has no record still need their joint and link.
    for joint in 0..d.joints.len() {
        let body = joint + 1;
        if !d.links.iter().any(|l| l.body == body && l.chain.is_empty()) {
            write_actuated_joint(w, d, joint)?;
            let _ = writeln!(w, r#"  <link name="{}"/>"#, body_link(d, body));
        }
    }
    let _ = writeln!(w, "</robot>");
    Ok(out)
}

/// Name of the link whose frame is `body`'s frame: its record, else Unitree's name for it.
fn body_link(d: &RobotDescription, body: usize) -> String {
    if let Some(l) = d
        .links
        .iter()
        .find(|l| l.body == body && l.chain.is_empty())
    {
        return l.name.to_string();
    }
    if body == 0 {
        return ROOT_LINK.to_string();
    }
    let joint = d.joints[body - 1].name;
    joint.strip_suffix("_joint").unwrap_or(joint).to_string()
}

/// Name of the link whose frame sits at `chain` below `body`'s frame.
fn link_at(d: &RobotDescription, body: usize, chain: &[Origin]) -> Result<String, String> {
    if chain.is_empty() {
        return Ok(body_link(d, body));
    }
    d.links
        .iter()
        .find(|l| l.body == body && l.chain == chain)
        .map(|l| l.name.to_string())
        .ok_or_else(|| format!("no link record on body {body} at the fixed chain {chain:?}"))
}

/// Unitree's name for the fixed joint whose child is `child`.
fn fixed_joint_name(child: &str) -> String {
    match child {
        "trunk" => "floating_base".to_string(),
        "imu_link" => "imu_joint".to_string(),
        _ if child.ends_with("_foot") => format!("{child}_fixed"),
        _ => format!("{child}_joint"),
    }
}

/// URDF limits of a revolute joint: `(lower, upper, effort, velocity)`.
type Limits = (f64, f64, f64, f64);

/// Actuated joint `joint` (Unitree order), hanging off the base (hip) or the previous body.
fn write_actuated_joint(w: &mut String, d: &RobotDescription, joint: usize) -> Result<(), String> {
    let r = &d.joints[joint];
    let parent_body = if joint.is_multiple_of(3) { 0 } else { joint };
    let Some((last, outer)) = r.chain.split_last() else {
        return Err(format!("joint {} has an empty chain", r.name));
    };
    let parent = link_at(d, parent_body, outer)?;
    let child = body_link(d, joint + 1);
    let limits = (r.lower, r.upper, r.effort, r.velocity);
    write_joint(w, r.name, &parent, &child, last, Some((r.axis, limits)));
    Ok(())
}

/// A fixed joint (`motion` = None) or a revolute one (axis and limits; `continuous` when both
/// position limits are infinite, as the URDF loader reads such a joint back).
fn write_joint(
    w: &mut String,
    name: &str,
    parent: &str,
    child: &str,
    origin: &Origin,
    motion: Option<([f64; 3], Limits)>,
) {
    let kind = match motion {
        None => "fixed",
        Some((_, (lower, upper, _, _))) if lower.is_infinite() && upper.is_infinite() => {
            "continuous"
        }
        Some(_) => "revolute",
    };
    let _ = writeln!(w, r#"  <joint name="{name}" type="{kind}">"#);
    let _ = writeln!(w, "    {}", origin_tag(origin));
    let _ = writeln!(w, r#"    <parent link="{parent}"/>"#);
    let _ = writeln!(w, r#"    <child link="{child}"/>"#);
    if let Some((axis, (lower, upper, effort, velocity))) = motion {
        let _ = writeln!(w, r#"    <axis xyz="{}"/>"#, triple(&axis));
        if kind == "continuous" {
            let _ = writeln!(
                w,
                r#"    <limit effort="{effort:?}" velocity="{velocity:?}"/>"#
            );
        } else {
            let _ = writeln!(
                w,
                r#"    <limit effort="{effort:?}" lower="{lower:?}" upper="{upper:?}" velocity="{velocity:?}"/>"#
            );
        }
    }
    let _ = writeln!(w, "  </joint>");
}

fn write_link(w: &mut String, l: &LinkRecord) {
    let _ = writeln!(w, r#"  <link name="{}">"#, l.name);
    for c in l.collision {
        write_collision(w, c);
    }
    let [ixx, ixy, ixz, iyy, iyz, izz] = l.inertia;
    let _ = writeln!(w, "    <inertial>");
    let _ = writeln!(w, "      {}", origin_tag(&l.inertial));
    let _ = writeln!(w, r#"      <mass value="{:?}"/>"#, l.mass);
    let _ = writeln!(
        w,
        r#"      <inertia ixx="{ixx:?}" ixy="{ixy:?}" ixz="{ixz:?}" iyy="{iyy:?}" iyz="{iyz:?}" izz="{izz:?}"/>"#
    );
    let _ = writeln!(w, "    </inertial>");
    let _ = writeln!(w, "  </link>");
}

fn write_collision(w: &mut String, c: &Collision) {
    let geometry = match c.geometry {
        Geometry::Box { size } => format!(r#"<box size="{}"/>"#, triple(&size)),
        Geometry::Cylinder { radius, length } => {
            format!(r#"<cylinder length="{length:?}" radius="{radius:?}"/>"#)
        }
        Geometry::Sphere { radius } => format!(r#"<sphere radius="{radius:?}"/>"#),
    };
    let _ = writeln!(w, "    <collision>");
    let _ = writeln!(w, "      {}", origin_tag(&c.origin));
    let _ = writeln!(w, "      <geometry>");
    let _ = writeln!(w, "        {geometry}");
    let _ = writeln!(w, "      </geometry>");
    let _ = writeln!(w, "    </collision>");
}

fn origin_tag(o: &Origin) -> String {
    format!(
        r#"<origin rpy="{}" xyz="{}"/>"#,
        triple(&o.rpy),
        triple(&o.xyz)
    )
}

/// Three numbers, space-separated, each in its shortest round-trip form.
fn triple(v: &[f64; 3]) -> String {
    format!("{:?} {:?} {:?}", v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use quad_model::{Leg, N_BODIES, NJ};

    /// The written URDF, read by quad_model's loader, gives bit for bit the model of the records
    /// (URDF limits on both sides; the built-ins swap in the SDK's afterwards).
    #[test]
    fn written_urdf_loads_as_the_records() {
        for robot in ["a1", "go1", "aliengo"] {
            let d = Model::built_in_description(robot).unwrap();
            let loaded = Model::from_urdf_str(&urdf(d).unwrap()).unwrap();
            let records = Model::from_description(d).unwrap();
            assert_eq!(loaded.name(), records.name());
            for b in 0..N_BODIES {
                assert_eq!(loaded.body(b), records.body(b), "{robot} body {b}");
            }
            for j in 0..NJ {
                assert_eq!(loaded.joint(j), records.joint(j), "{robot} joint {j}");
            }
            assert_eq!(loaded.limits(), records.limits(), "{robot} limits");
            for leg in Leg::ALL {
                assert_eq!(loaded.foot_in_calf(leg), records.foot_in_calf(leg));
            }
            assert_eq!(loaded.foot_radius(), records.foot_radius());
            let shapes = |m: &Model| m.collisions().copied().collect::<Vec<_>>();
            assert_eq!(shapes(&loaded), shapes(&records), "{robot} collisions");
        }
    }

    /// The committed Aliengo URDF is what the writer produces from today's records.
    #[test]
    fn committed_aliengo_urdf_is_current() {
        let d = Model::built_in_description("aliengo").unwrap();
        assert!(
            urdf(d).unwrap() == include_str!("../../../firmware/model/urdf/aliengo.urdf"),
            "firmware/model/urdf/aliengo.urdf is stale: rewrite it with \
             `cargo run -p tools --bin export_urdf -- aliengo > firmware/model/urdf/aliengo.urdf`"
        );
    }
}
