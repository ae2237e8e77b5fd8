//! Robot descriptions as URDF-shaped records, before they are merged into a [`Model`](crate::Model).
//!
//! Why an intermediate form: the built-in parameter sets (firmware, no files) and the URDF loader
//! (host, start-up) must produce the *same* model. Both first produce a [`RobotDescription`] —
//! one record per URDF link with its own inertial origin and the chain of fixed-joint origins
//! that attaches it to a moving body — and a single function, [`Model::from_description`](crate::Model::from_description),
//! merges rigidly attached links into the 13 moving bodies exactly as Pinocchio's URDF parser does
//! (fixed joints become frames; their links' inertias are appended to the parent joint's body).
//! Keeping the records verbatim keeps every number traceable to its URDF line.

/// A URDF `<origin xyz rpy>`: translation (m) and roll-pitch-yaw (rad, applied as
/// `R = Rz(yaw)·Ry(pitch)·Rx(roll)`, the URDF convention).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Origin {
    /// Translation of the child frame in the parent frame, m.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw of the child frame in the parent frame, rad.
    pub rpy: [f64; 3],
}

impl Origin {
    /// The identity placement.
    pub const IDENTITY: Origin = Origin {
        xyz: [0.0; 3],
        rpy: [0.0; 3],
    };
}

/// A primitive collision shape (URDF `<collision><geometry>`), in its link frame after `origin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Geometry {
    /// Box with full edge lengths, m.
    Box {
        /// Edge lengths along x, y, z, m.
        size: [f64; 3],
    },
    /// Cylinder along its local z axis.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Full length, m.
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
}

/// One collision shape of a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// Placement of the shape in the link frame.
    pub origin: Origin,
    /// The shape.
    pub geometry: Geometry,
}

/// One URDF link, attached to a moving body through a chain of fixed joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkRecord {
    /// URDF link name.
    pub name: &'static str,
    /// Moving body it rides on: 0 = base, `1 + 3·leg + joint` (Unitree order).
    pub body: usize,
    /// Fixed-joint origins from the body frame down to this link, outermost first (empty for the
    /// body's own link).
    pub chain: &'static [Origin],
    /// URDF `<inertial><origin>`: centre of mass and principal-axes rotation in the link frame.
    pub inertial: Origin,
    /// Mass, kg.
    pub mass: f64,
    /// Inertia about the centre of mass in the inertial frame: ixx, ixy, ixz, iyy, iyz, izz (kg·m²).
    pub inertia: [f64; 6],
    /// Collision shapes of the link.
    pub collision: &'static [Collision],
}

/// One actuated revolute joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointRecord {
    /// URDF joint name.
    pub name: &'static str,
    /// Origins from the parent *body* frame to the joint frame at q = 0 (the parent link's fixed
    /// chain, then the joint's own `<origin>`).
    pub chain: &'static [Origin],
    /// Rotation axis in the joint frame (need not be normalised; it is normalised when merged).
    pub axis: [f64; 3],
    /// URDF lower position limit, rad.
    pub lower: f64,
    /// URDF upper position limit, rad.
    pub upper: f64,
    /// URDF effort limit, N·m.
    pub effort: f64,
    /// URDF velocity limit, rad/s.
    pub velocity: f64,
}

/// A whole quadruped: what the URDF says, in Unitree's leg order.
#[derive(Clone, Copy, Debug)]
pub struct RobotDescription {
    /// Robot name (for messages).
    pub name: &'static str,
    /// Every link carrying mass or collision geometry.
    pub links: &'static [LinkRecord],
    /// The 12 actuated joints, index `3·leg + joint`.
    pub joints: &'static [JointRecord; 12],
    /// Foot point (centre of the foot sphere, the URDF foot link's origin) in each calf frame, m.
    pub foot_in_calf: [[f64; 3]; crate::N_LEGS],
    /// Radius of the foot sphere, m.
    pub foot_radius: f64,
}
