//! The immutable [`Model`]: 13 rigid bodies (the free-flying base and 4 legs × 3 revolute joints),
//! joint placements and axes, foot points, limits and collision hints.
//!
//! Why a fixed topology instead of a general kinematic tree: every robot this project drives is a
//! Unitree quadruped, so the parent of every body is known at compile time (base → hip → thigh →
//! calf). The algorithms unroll over `[leg][joint]` with fixed-size nalgebra types, which removes
//! the index indirection and dynamic dispatch of a general tree and keeps every buffer inline (no
//! allocation, `no_std`).

use nalgebra::{Matrix3, Vector3};

use crate::description::{Collision, Geometry, Origin, RobotDescription};
use crate::spatial::rpy_to_matrix;
use crate::{ConfigVector, N_LEGS, NJ, NQ};

/// Number of rigid bodies: the base and 12 leg links.
pub const N_BODIES: usize = 13;
/// Capacity of the collision-hint table of a model.
pub const MAX_COLLISIONS: usize = 48;

/// A leg, in Unitree's order (the order of motors, joints and feet everywhere in the project).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Leg {
    /// Front right.
    FR = 0,
    /// Front left.
    FL = 1,
    /// Rear right.
    RR = 2,
    /// Rear left.
    RL = 3,
}

impl Leg {
    /// All legs in Unitree order.
    pub const ALL: [Leg; N_LEGS] = [Leg::FR, Leg::FL, Leg::RR, Leg::RL];

    /// Index 0..4 (FR, FL, RR, RL).
    #[inline]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The leg of index 0..4, `None` otherwise.
    pub const fn from_index(index: usize) -> Option<Leg> {
        match index {
            0 => Some(Leg::FR),
            1 => Some(Leg::FL),
            2 => Some(Leg::RR),
            3 => Some(Leg::RL),
            _ => None,
        }
    }

    /// Unitree's two-letter prefix ("FR", …) used in URDF names.
    pub const fn name(self) -> &'static str {
        match self {
            Leg::FR => "FR",
            Leg::FL => "FL",
            Leg::RR => "RR",
            Leg::RL => "RL",
        }
    }

    /// Index of the first of this leg's joints in the 12 joints (`3·leg`).
    #[inline]
    pub const fn first_joint(self) -> usize {
        3 * self as usize
    }
}

/// Joint limits in Unitree joint order (index `3·leg + joint`).
///
/// Built-in models use Unitree's legged_sdk software position limits (tighter than the URDF's and
/// what the robot's own PositionProtect enforces) together with the URDF's velocity and effort
/// limits; a model loaded from URDF uses the URDF's four numbers (see
/// [`Model::set_limits`] to replace them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit, rad.
    pub q_min: [f64; NJ],
    /// Upper position limit, rad.
    pub q_max: [f64; NJ],
    /// Speed limit (symmetric), rad/s.
    pub dq_max: [f64; NJ],
    /// Torque limit (symmetric), N·m.
    pub tau_max: [f64; NJ],
}

impl JointLimits {
    /// Limits with the same `[hip, thigh, calf]` numbers on all four legs.
    pub const fn per_leg(
        q_min: [f64; 3],
        q_max: [f64; 3],
        dq_max: [f64; 3],
        tau_max: [f64; 3],
    ) -> Self {
        let mut l = JointLimits {
            q_min: [0.0; NJ],
            q_max: [0.0; NJ],
            dq_max: [0.0; NJ],
            tau_max: [0.0; NJ],
        };
        let mut i = 0;
        while i < NJ {
            l.q_min[i] = q_min[i % 3];
            l.q_max[i] = q_max[i % 3];
            l.dq_max[i] = dq_max[i % 3];
            l.tau_max[i] = tau_max[i % 3];
            i += 1;
        }
        l
    }

    /// `true` when joint `j` at `q` (rad) lies inside `[q_min, q_max]`.
    pub fn contains(&self, j: usize, q: f64) -> bool {
        j < NJ && q >= self.q_min[j] && q <= self.q_max[j]
    }
}

/// Mass properties of one rigid body, in its own (joint) frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body-frame axes, kg·m².
    pub inertia: Matrix3<f64>,
}

impl BodyInertia {
    /// Zero mass.
    pub const ZERO: BodyInertia = BodyInertia {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// Rotational inertia about the body-frame origin (parallel-axis theorem), kg·m².
    pub fn inertia_about_origin(&self) -> Matrix3<f64> {
        let c = &self.com;
        self.inertia + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.mass
    }
}

/// Placement and axis of a revolute joint: the joint frame at q = 0 relative to the parent body
/// frame (`x_parent = rotation·x_joint + translation`); the child body's frame is the joint frame
/// rotated by `q` about `axis`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointPlacement {
    /// Rotation parent ← joint at q = 0.
    pub rotation: Matrix3<f64>,
    /// Joint origin in the parent body frame, m.
    pub translation: Vector3<f64>,
    /// Unit rotation axis in the joint (= child body) frame.
    pub axis: Vector3<f64>,
}

/// A collision hint for the simulator's world builder: a primitive rigidly attached to a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyCollision {
    /// Body index (0 = base, `1 + 3·leg + joint`).
    pub body: usize,
    /// Rotation body ← shape.
    pub rotation: Matrix3<f64>,
    /// Shape origin in the body frame, m.
    pub translation: Vector3<f64>,
    /// The primitive.
    pub geometry: Geometry,
}

/// Why a model could not be built.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// A number was NaN or infinite.
    NonFinite,
    /// A moving body ended up without positive mass.
    NonPositiveMass {
        /// Body index.
        body: usize,
    },
    /// A joint axis was (near) zero.
    DegenerateAxis {
        /// Joint index (Unitree order).
        joint: usize,
    },
    /// A body index was out of range.
    BadBodyIndex {
        /// The offending index.
        body: usize,
    },
    /// More collision shapes than [`MAX_COLLISIONS`].
    TooManyCollisionShapes,
    /// A joint's armature (reflected rotor inertia) was negative.
    NegativeArmature {
        /// Joint index (Unitree order).
        joint: usize,
    },
    /// The URDF text could not be parsed.
    #[cfg(feature = "urdf")]
    Urdf(std::string::String),
    /// The URDF lacks a joint or link the quadruped layout needs (named).
    #[cfg(feature = "urdf")]
    Missing(std::string::String),
    /// The URDF's structure is not a free-floating base with 4 chains of 3 revolute joints.
    #[cfg(feature = "urdf")]
    NotAQuadruped(std::string::String),
}

impl core::fmt::Display for ModelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ModelError::NonFinite => write!(f, "model parameter is NaN or infinite"),
            ModelError::NonPositiveMass { body } => write!(f, "body {body} has no positive mass"),
            ModelError::DegenerateAxis { joint } => write!(f, "joint {joint} has a zero axis"),
            ModelError::BadBodyIndex { body } => write!(f, "body index {body} out of range"),
            ModelError::TooManyCollisionShapes => {
                write!(f, "more than {MAX_COLLISIONS} collision shapes")
            }
            ModelError::NegativeArmature { joint } => {
                write!(f, "joint {joint} has a negative armature")
            }
            #[cfg(feature = "urdf")]
            ModelError::Urdf(e) => write!(f, "URDF parse error: {e}"),
            #[cfg(feature = "urdf")]
            ModelError::Missing(what) => write!(f, "URDF lacks {what}"),
            #[cfg(feature = "urdf")]
            ModelError::NotAQuadruped(why) => {
                write!(f, "URDF is not a Unitree-style quadruped: {why}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ModelError {}

/// Short inline name (no allocation): the robot name, truncated to 32 bytes.
#[derive(Clone, Copy, PartialEq, Eq)]
struct Name {
    bytes: [u8; 32],
    len: usize,
}

impl Name {
    fn new(s: &str) -> Self {
        let mut bytes = [0u8; 32];
        // Truncate on a char boundary so `as_str` stays valid UTF-8.
        let mut len = s.len().min(32);
        while !s.is_char_boundary(len) {
            len -= 1;
        }
        bytes[..len].copy_from_slice(&s.as_bytes()[..len]);
        Name { bytes, len }
    }
    fn as_str(&self) -> &str {
        core::str::from_utf8(&self.bytes[..self.len]).unwrap_or("?")
    }
}

impl core::fmt::Debug for Name {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// A Unitree quadruped's rigid-body model. Immutable once built, except for the explicit builder
/// operations ([`Model::add_base_point_mass`], [`Model::set_limits`], [`Model::set_armature`]).
#[derive(Clone, Debug)]
pub struct Model {
    name: Name,
    bodies: [BodyInertia; N_BODIES],
    joints: [JointPlacement; NJ],
    foot_in_calf: [Vector3<f64>; N_LEGS],
    foot_radius: f64,
    limits: JointLimits,
    armature: [f64; NJ],
    gravity: Vector3<f64>,
    collisions: [Option<BodyCollision>; MAX_COLLISIONS],
    // Derived quantities the algorithms read every call, refreshed by `refresh`.
    pub(crate) first_moment: [Vector3<f64>; N_BODIES],
    pub(crate) inertia_origin: [Matrix3<f64>; N_BODIES],
    pub(crate) placement_is_identity: [bool; NJ],
    pub(crate) axis_kind: [AxisKind; NJ],
    total_mass: f64,
}

/// How a joint's parent ← child rotation is applied. Unitree legs rotate about the +x (hip) and
/// +y (thigh, calf) axes of unrotated joint frames, so the common case touches 2 of 3 coordinates
/// (4 multiplications per rotated vector instead of 9); anything else takes the general path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum AxisKind {
    X,
    Y,
    Z,
    General,
}

/// Accumulates links into bodies (the merge shared by the built-ins and the URDF loader).
pub(crate) struct Builder {
    name: Name,
    mass: [f64; N_BODIES],
    first_moment: [Vector3<f64>; N_BODIES],
    inertia_origin: [Matrix3<f64>; N_BODIES],
    joints: [JointPlacement; NJ],
    limits: JointLimits,
    foot_in_calf: [Vector3<f64>; N_LEGS],
    foot_radius: f64,
    collisions: [Option<BodyCollision>; MAX_COLLISIONS],
    n_collisions: usize,
}

/// Composes a chain of URDF origins into one placement (rotation, translation).
pub(crate) fn compose(chain: &[Origin]) -> (Matrix3<f64>, Vector3<f64>) {
    let mut r = Matrix3::identity();
    let mut p = Vector3::zeros();
    for o in chain {
        p += r * Vector3::from(o.xyz);
        r *= rpy_to_matrix(&o.rpy);
    }
    (r, p)
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

impl Builder {
    pub(crate) fn new(name: &str) -> Self {
        Builder {
            name: Name::new(name),
            mass: [0.0; N_BODIES],
            first_moment: [Vector3::zeros(); N_BODIES],
            inertia_origin: [Matrix3::zeros(); N_BODIES],
            joints: [JointPlacement {
                rotation: Matrix3::identity(),
                translation: Vector3::zeros(),
                axis: Vector3::x(),
            }; NJ],
            limits: JointLimits::per_leg([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]),
            foot_in_calf: [Vector3::zeros(); N_LEGS],
            foot_radius: 0.0,
            collisions: [None; MAX_COLLISIONS],
            n_collisions: 0,
        }
    }

    /// Appends a link's inertia (and collision shapes) to `body`, as Pinocchio appends the
    /// inertia of a link attached by fixed joints to its parent joint's body.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add_link(
        &mut self,
        body: usize,
        chain: &[Origin],
        inertial: &Origin,
        mass: f64,
        inertia: &[f64; 6],
        collisions: &[Collision],
    ) -> Result<(), ModelError> {
        if body >= N_BODIES {
            return Err(ModelError::BadBodyIndex { body });
        }
        if !finite(&[mass]) || !finite(inertia) || !finite(&inertial.xyz) || !finite(&inertial.rpy)
        {
            return Err(ModelError::NonFinite);
        }
        let (r_link, p_link) = compose(chain);
        if !finite(r_link.as_slice()) || !finite(p_link.as_slice()) {
            return Err(ModelError::NonFinite);
        }
        if mass != 0.0 {
            let r_in = r_link * rpy_to_matrix(&inertial.rpy);
            let c = p_link + r_link * Vector3::from(inertial.xyz);
            let [ixx, ixy, ixz, iyy, iyz, izz] = *inertia;
            let i_local = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
            let i_com = r_in * i_local * r_in.transpose();
            self.mass[body] += mass;
            self.first_moment[body] += c * mass;
            self.inertia_origin[body] +=
                i_com + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * mass;
        }
        for col in collisions {
            if self.n_collisions == MAX_COLLISIONS {
                return Err(ModelError::TooManyCollisionShapes);
            }
            let (r_shape, p_shape) = compose(&[col.origin]);
            self.collisions[self.n_collisions] = Some(BodyCollision {
                body,
                rotation: r_link * r_shape,
                translation: p_link + r_link * p_shape,
                geometry: col.geometry,
            });
            self.n_collisions += 1;
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn set_joint(
        &mut self,
        joint: usize,
        chain: &[Origin],
        axis: [f64; 3],
        lower: f64,
        upper: f64,
        effort: f64,
        velocity: f64,
    ) -> Result<(), ModelError> {
        // Position limits may be infinite (URDF `continuous` joints), never NaN.
        if !finite(&axis) || !finite(&[effort, velocity]) || lower.is_nan() || upper.is_nan() {
            return Err(ModelError::NonFinite);
        }
        let (rotation, translation) = compose(chain);
        let a = Vector3::from(axis);
        let n = a.norm();
        if n < 1e-12 {
            return Err(ModelError::DegenerateAxis { joint });
        }
        self.joints[joint] = JointPlacement {
            rotation,
            translation,
            axis: a / n,
        };
        self.limits.q_min[joint] = lower;
        self.limits.q_max[joint] = upper;
        self.limits.tau_max[joint] = effort;
        self.limits.dq_max[joint] = velocity;
        Ok(())
    }

    pub(crate) fn set_foot(
        &mut self,
        leg: usize,
        chain: &[Origin],
        radius: f64,
    ) -> Result<(), ModelError> {
        let (_, p) = compose(chain);
        if !finite(p.as_slice()) || !radius.is_finite() {
            return Err(ModelError::NonFinite);
        }
        self.foot_in_calf[leg] = p;
        self.foot_radius = radius;
        Ok(())
    }

    pub(crate) fn build(self) -> Result<Model, ModelError> {
        let mut bodies = [BodyInertia::ZERO; N_BODIES];
        for (b, body) in bodies.iter_mut().enumerate() {
            let m = self.mass[b];
            if m.is_nan() || m <= 0.0 {
                return Err(ModelError::NonPositiveMass { body: b });
            }
            let c = self.first_moment[b] / m;
            let i_com = self.inertia_origin[b]
                - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
            *body = BodyInertia {
                mass: m,
                com: c,
                inertia: i_com,
            };
        }
        let mut model = Model {
            name: self.name,
            bodies,
            joints: self.joints,
            foot_in_calf: self.foot_in_calf,
            foot_radius: self.foot_radius,
            limits: self.limits,
            // URDF has no rotor inertia; built-ins set theirs (see `builtin`).
            armature: [0.0; NJ],
            gravity: Vector3::new(0.0, 0.0, -9.81),
            collisions: self.collisions,
            first_moment: [Vector3::zeros(); N_BODIES],
            inertia_origin: [Matrix3::zeros(); N_BODIES],
            placement_is_identity: [false; NJ],
            axis_kind: [AxisKind::General; NJ],
            total_mass: 0.0,
        };
        model.refresh();
        Ok(model)
    }
}

impl Model {
    /// Builds a model from URDF-shaped records (the path shared by built-ins and the URDF loader).
    pub fn from_description(d: &RobotDescription) -> Result<Model, ModelError> {
        let mut b = Builder::new(d.name);
        for l in d.links {
            b.add_link(
                l.body,
                l.chain,
                &l.inertial,
                l.mass,
                &l.inertia,
                l.collision,
            )?;
        }
        for (j, r) in d.joints.iter().enumerate() {
            b.set_joint(j, r.chain, r.axis, r.lower, r.upper, r.effort, r.velocity)?;
        }
        for (leg, p) in d.foot_in_calf.iter().enumerate() {
            b.set_foot(
                leg,
                &[Origin {
                    xyz: *p,
                    rpy: [0.0; 3],
                }],
                d.foot_radius,
            )?;
        }
        b.build()
    }

    /// Recomputes the derived per-body quantities after a builder operation.
    fn refresh(&mut self) {
        self.total_mass = 0.0;
        for b in 0..N_BODIES {
            let body = &self.bodies[b];
            self.first_moment[b] = body.com * body.mass;
            self.inertia_origin[b] = body.inertia_about_origin();
            self.total_mass += body.mass;
        }
        for j in 0..NJ {
            self.placement_is_identity[j] = self.joints[j].rotation == Matrix3::identity();
            let a = self.joints[j].axis;
            self.axis_kind[j] = match (self.placement_is_identity[j], a.x, a.y, a.z) {
                (true, 1.0, 0.0, 0.0) => AxisKind::X,
                (true, 0.0, 1.0, 0.0) => AxisKind::Y,
                (true, 0.0, 0.0, 1.0) => AxisKind::Z,
                _ => AxisKind::General,
            };
        }
    }

    /// Robot name ("go1", "a1", "aliengo", or the URDF's `<robot name>`).
    pub fn name(&self) -> &str {
        self.name.as_str()
    }

    /// Sum of all body masses, kg.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Joint limits (see [`JointLimits`] for which numbers).
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Replaces the joint limits (builder operation).
    pub fn set_limits(&mut self, limits: JointLimits) {
        self.limits = limits;
    }

    /// Armature of each joint (Unitree order), kg·m²: the reflected inertia of the motor's rotor,
    /// `I_rotor · N²` (rotor inertia about its axis times the gear ratio squared), which the joint
    /// accelerates on top of the links. It enters the dynamics as Pinocchio's (and MuJoCo's)
    /// `armature` does: [`crba`](crate::crba) adds it to M's joint diagonal and
    /// [`rnea`](crate::rnea) adds `armature·q̈` to the joint torques; nonlinear effects, gravity
    /// and the centroidal momentum matrix do not depend on it.
    ///
    /// Built-in models carry their robot's values (see [`Model::go1`]); a model loaded from URDF
    /// has zero (URDF has no such field) until [`Model::set_armature`].
    pub fn armature(&self) -> &[f64; NJ] {
        &self.armature
    }

    /// Replaces the armature, kg·m² per joint in Unitree order (builder operation). A NaN,
    /// infinite or negative entry leaves the model unchanged and is reported.
    pub fn set_armature(&mut self, armature_kg_m2: [f64; NJ]) -> Result<(), ModelError> {
        if !finite(&armature_kg_m2) {
            return Err(ModelError::NonFinite);
        }
        if let Some(joint) = armature_kg_m2.iter().position(|a| *a < 0.0) {
            return Err(ModelError::NegativeArmature { joint });
        }
        self.armature = armature_kg_m2;
        Ok(())
    }

    /// Gravity in the world frame, m/s² (Pinocchio's default (0, 0, −9.81)).
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }

    /// Mass properties of body `b` (0 = base, `1 + 3·leg + joint`).
    ///
    /// # Panics
    /// If `b >= N_BODIES` (a programming error; use [`N_BODIES`]).
    pub fn body(&self, b: usize) -> &BodyInertia {
        &self.bodies[b]
    }

    /// All body mass properties (index 0 = base, `1 + 3·leg + joint`).
    pub fn bodies(&self) -> &[BodyInertia; N_BODIES] {
        &self.bodies
    }

    /// Placement and axis of joint `j` (Unitree order `3·leg + joint`) in its parent body frame.
    ///
    /// # Panics
    /// If `j >= NJ`.
    pub fn joint(&self, j: usize) -> &JointPlacement {
        &self.joints[j]
    }

    /// Parent body of body `b` (`None` for the base): the base for hips, else the previous link.
    pub fn parent_body(b: usize) -> Option<usize> {
        match b {
            0 => None,
            b if b >= N_BODIES => None,
            b if (b - 1) % 3 == 0 => Some(0),
            b => Some(b - 1),
        }
    }

    /// Hip (abduction) joint origin in the base frame, m.
    pub fn hip_position(&self, leg: Leg) -> Vector3<f64> {
        self.joints[leg.first_joint()].translation
    }

    /// Foot point (centre of the foot sphere) in the calf frame, m.
    pub fn foot_in_calf(&self, leg: Leg) -> Vector3<f64> {
        self.foot_in_calf[leg.index()]
    }

    /// Radius of the foot sphere, m. The ground contact point lies this far below the foot point.
    pub fn foot_radius(&self) -> f64 {
        self.foot_radius
    }

    /// Collision hints (primitives attached to bodies), in URDF order.
    pub fn collisions(&self) -> impl Iterator<Item = &BodyCollision> {
        self.collisions.iter().flatten()
    }

    /// Adds a point mass rigidly to the base (e.g. a payload share), at `position_in_base` (m).
    /// A non-positive or non-finite mass or position leaves the model unchanged; use
    /// [`Model::try_add_base_point_mass`] to learn about it.
    pub fn add_base_point_mass(&mut self, mass_kg: f64, position_in_base: Vector3<f64>) {
        let _ = self.try_add_base_point_mass(mass_kg, position_in_base);
    }

    /// [`Model::add_base_point_mass`], reporting bad input.
    pub fn try_add_base_point_mass(
        &mut self,
        mass_kg: f64,
        position_in_base: Vector3<f64>,
    ) -> Result<(), ModelError> {
        if !mass_kg.is_finite() || !finite(position_in_base.as_slice()) {
            return Err(ModelError::NonFinite);
        }
        if mass_kg <= 0.0 {
            return Err(ModelError::NonPositiveMass { body: 0 });
        }
        let base = self.bodies[0];
        let m = base.mass + mass_kg;
        let c = (base.com * base.mass + position_in_base * mass_kg) / m;
        // Parallel axis: both parts about the new centre of mass.
        let shift = |d: Vector3<f64>, mass: f64| {
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
        };
        let inertia =
            base.inertia + shift(base.com - c, base.mass) + shift(position_in_base - c, mass_kg);
        self.bodies[0] = BodyInertia {
            mass: m,
            com: c,
            inertia,
        };
        self.refresh();
        Ok(())
    }

    /// A level stance: base at `(0, 0, base_height_m)` with identity orientation, hips at zero,
    /// each foot sphere touching the ground (`z = 0`) directly below its thigh joint.
    ///
    /// The height is clamped to what the legs reach (between 30 % and 99 % of full extension
    /// below the thigh joints), so the result is always a valid configuration.
    pub fn standing_configuration(&self, base_height_m: f64) -> ConfigVector {
        let mut q = ConfigVector::zeros();
        q[6] = 1.0; // quaternion w (x, y, z, w order)
        let mut height = if base_height_m.is_finite() {
            base_height_m
        } else {
            0.0
        };
        // Reachable band of every leg, as (min, max) base heights.
        let mut band = (f64::NEG_INFINITY, f64::INFINITY);
        for leg in Leg::ALL {
            let j = leg.first_joint();
            let z_thigh = self.joints[j].translation.z + self.joints[j + 1].translation.z;
            let l1 = self.joints[j + 2].translation.norm();
            let l2 = self.foot_in_calf[leg.index()].norm();
            let reach = l1 + l2;
            band.0 = band.0.max(self.foot_radius - z_thigh + 0.3 * reach);
            band.1 = band.1.min(self.foot_radius - z_thigh + 0.99 * reach);
        }
        height = height.clamp(band.0, band.1.max(band.0));
        q[2] = height;
        for leg in Leg::ALL {
            let j = leg.first_joint();
            let (thigh, calf) = self.sagittal_ik(leg, height);
            q[7 + j + 1] = thigh;
            q[7 + j + 2] = calf;
        }
        q
    }

    /// Thigh and calf angles putting the foot below the thigh joint at base height `height`
    /// (hip at zero), by Newton's method on the sagittal-plane foot position.
    fn sagittal_ik(&self, leg: Leg, height: f64) -> (f64, f64) {
        let j = leg.first_joint();
        let target_z = self.foot_radius
            - height
            - self.joints[j].translation.z
            - self.joints[j + 1].translation.z;
        let (p_calf, foot) = (
            self.joints[j + 2].translation,
            self.foot_in_calf[leg.index()],
        );
        // Foot relative to the thigh joint in the hip frame, for pitch joints about y.
        let fk = |t: f64, c: f64| {
            let (st, ct) = crate::spatial::sincos(t);
            let (stc, ctc) = crate::spatial::sincos(t + c);
            let x = ct * p_calf.x + st * p_calf.z + ctc * foot.x + stc * foot.z;
            let z = -st * p_calf.x + ct * p_calf.z - stc * foot.x + ctc * foot.z;
            (x, z)
        };
        let (mut t, mut c) = (0.8, -1.6);
        for _ in 0..50 {
            let (x, z) = fk(t, c);
            let (ex, ez) = (x, z - target_z);
            if ex.abs() + ez.abs() < 1e-13 {
                break;
            }
            let h = 1e-7;
            let (xt, zt) = fk(t + h, c);
            let (xc, zc) = fk(t, c + h);
            let (a, b, cc, d) = ((xt - x) / h, (xc - x) / h, (zt - z) / h, (zc - z) / h);
            let det = a * d - b * cc;
            if det.abs() < 1e-12 {
                break;
            }
            t -= (d * ex - b * ez) / det;
            c -= (-cc * ex + a * ez) / det;
        }
        (t, c)
    }
}

/// Checks a configuration vector's quaternion is (close to) unit and every entry finite.
pub fn is_valid_configuration(q: &ConfigVector) -> bool {
    let n2 = q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6];
    (0..NQ).all(|i| q[i].is_finite()) && (n2 - 1.0).abs() < 1e-6
}

impl RobotDescription {
    /// Builds the model (shorthand for [`Model::from_description`]).
    pub fn build(&self) -> Result<Model, ModelError> {
        Model::from_description(self)
    }
}
