//! Loading a model from URDF text at start-up (feature `urdf`, allocates while loading only).
//!
//! The URDF must describe a Unitree-style quadruped: one root link (the free-flying base), and
//! revolute (or continuous) joints named `{FR,FL,RR,RL}_{hip,thigh,calf}_joint` forming four
//! base → hip → thigh → calf chains, plus a `{leg}_foot` link fixed to each calf. Every other
//! link must hang off a body through fixed joints; its inertia is merged into that body, as
//! Pinocchio's URDF parser does.

use std::collections::HashMap;
use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use crate::description::{Collision, Geometry, Origin};
use crate::model::{Builder, Leg, Model, ModelError};

const PARTS: [&str; 3] = ["hip", "thigh", "calf"];

fn origin(p: &urdf_rs::Pose) -> Origin {
    Origin {
        xyz: p.xyz.0,
        rpy: p.rpy.0,
    }
}

impl Model {
    /// Parses URDF text into a model. Position limits are the URDF's (infinite for continuous
    /// joints); replace them with [`Model::set_limits`] if the SDK's are wanted.
    pub fn from_urdf_str(urdf: &str) -> Result<Model, ModelError> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| ModelError::Urdf(e.to_string()))?;
        let joint_by_child: HashMap<&str, &urdf_rs::Joint> = robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect();
        let joint_by_name: HashMap<&str, &urdf_rs::Joint> =
            robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !joint_by_child.contains_key(n))
            .collect();
        let [root] = roots.as_slice() else {
            return Err(ModelError::NotAQuadruped(format!(
                "expected one root link, found {}",
                roots.len()
            )));
        };
        // Moving body of every actuated joint's child link.
        let mut moving: HashMap<&str, usize> = HashMap::new();
        for leg in Leg::ALL {
            for (p, part) in PARTS.iter().enumerate() {
                let name = format!("{}_{}_joint", leg.name(), part);
                let j = joint_by_name
                    .get(name.as_str())
                    .ok_or_else(|| ModelError::Missing(format!("joint {name}")))?;
                if !matches!(
                    j.joint_type,
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
                ) {
                    return Err(ModelError::NotAQuadruped(format!("{name} is not revolute")));
                }
                moving.insert(j.child.link.as_str(), 1 + leg.first_joint() + p);
            }
        }
        // Body a link rides on and the fixed-joint chain from that body's frame to the link.
        let body_and_chain = |link: &str| -> Result<(usize, Vec<Origin>), ModelError> {
            let mut chain = Vec::new();
            let mut current = link;
            loop {
                if current == *root {
                    chain.reverse();
                    return Ok((0, chain));
                }
                if let Some(&b) = moving.get(current) {
                    chain.reverse();
                    return Ok((b, chain));
                }
                let j = joint_by_child[current];
                if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                    return Err(ModelError::NotAQuadruped(format!(
                        "joint {} is neither fixed nor a leg joint",
                        j.name
                    )));
                }
                chain.push(origin(&j.origin));
                current = j.parent.link.as_str();
                if chain.len() > robot.joints.len() {
                    return Err(ModelError::NotAQuadruped("cycle in the link tree".into()));
                }
            }
        };
        let mut b = Builder::new(&robot.name);
        for link in &robot.links {
            let (body, chain) = body_and_chain(&link.name)?;
            let collisions: Vec<Collision> = link
                .collision
                .iter()
                .filter_map(|c| {
                    let geometry = match &c.geometry {
                        // Sensor placeholders (millimetre boxes) are not contact geometry.
                        urdf_rs::Geometry::Box { size }
                            if size.0.iter().cloned().fold(0.0, f64::max) < 0.005 =>
                        {
                            return None;
                        }
                        urdf_rs::Geometry::Box { size } => Geometry::Box { size: size.0 },
                        urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                            radius: *radius,
                            length: *length,
                        },
                        urdf_rs::Geometry::Sphere { radius } => {
                            Geometry::Sphere { radius: *radius }
                        }
                        _ => return None,
                    };
                    Some(Collision {
                        origin: origin(&c.origin),
                        geometry,
                    })
                })
                .collect();
            let i = &link.inertial.inertia;
            b.add_link(
                body,
                &chain,
                &origin(&link.inertial.origin),
                link.inertial.mass.value,
                &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
                &collisions,
            )?;
        }
        for leg in Leg::ALL {
            for (p, part) in PARTS.iter().enumerate() {
                let k = leg.first_joint() + p;
                let j = joint_by_name[format!("{}_{}_joint", leg.name(), part).as_str()];
                let (parent_body, mut chain) = body_and_chain(&j.parent.link)?;
                let expected = if p == 0 { 0 } else { k };
                if parent_body != expected {
                    return Err(ModelError::NotAQuadruped(format!(
                        "{} does not hang off the expected body",
                        j.name
                    )));
                }
                chain.push(origin(&j.origin));
                let (lower, upper) = match j.joint_type {
                    urdf_rs::JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                    _ => (j.limit.lower, j.limit.upper),
                };
                b.set_joint(
                    k,
                    &chain,
                    j.axis.xyz.0,
                    lower,
                    upper,
                    j.limit.effort,
                    j.limit.velocity,
                )?;
            }
            let foot: String = format!("{}_foot", leg.name());
            let (foot_body, chain) = body_and_chain(&foot)?;
            if foot_body != leg.first_joint() + 3 {
                return Err(ModelError::NotAQuadruped(format!(
                    "{foot} is not fixed to the calf"
                )));
            }
            let link = robot
                .links
                .iter()
                .find(|l| l.name == foot)
                .ok_or_else(|| ModelError::Missing(format!("link {foot}")))?;
            let radius = link
                .collision
                .iter()
                .find_map(|c| match c.geometry {
                    urdf_rs::Geometry::Sphere { radius } => Some(radius),
                    _ => None,
                })
                .unwrap_or(0.0);
            b.set_foot(leg.index(), &chain, radius)?;
        }
        b.build()
    }
}
