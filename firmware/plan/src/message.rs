//! The plan message: what the local MPC hands to the WBC, as plain fixed-size data.
//!
//! Why this shape: the link between the planner process and the firmware (iceoryx2, next) moves
//! one value type without serialization, so the message is `#[repr(C)]` with fixed-size arrays
//! of numbers only (no references, no enums with data, flags as `u8`), sized for the local MPC's
//! nodes ([`MAX_PLAN_NODES`]) and the swings of its 3 s horizon ([`MAX_SWINGS_PER_LEG`]), and
//! carries a format version. Base motion is sampled at the MPC's nodes (the WBC interpolates
//! between them, [`PlanMessage::sample`]); the swing feet are carried as their curves
//! ([`SwingCurve`]), which the WBC evaluates exactly at its tick, because linear interpolation
//! between nodes up to 195 ms apart would cut every swing's apex off.
//!
//! Every position in the message is a contact point on the terrain (see `quad_model`'s foot
//! point conventions); [`PlanMessage::sample`] converts to the model's foot point with
//! [`PlanMessage::foot_radius_m`].
//!
//! A receiver calls [`PlanMessage::validate`] once per message, then [`PlanMessage::sample`] at
//! every tick; [`PlanMessage::to_bytes`] / [`PlanMessage::from_bytes`] give a byte form
//! (little-endian, fields in declaration order, no padding) for logs and links that copy bytes.

use nalgebra::Vector3;
use quad_model::{N_LEGS, NQ, NV, foot_centre_from_contact_point};

use crate::sample::{PlanSample, bounded};
use crate::swing::SwingCurve;

/// Format version written by this crate; a receiver rejects any other.
pub const PLAN_FORMAT_VERSION: u32 = 1;

/// Node capacity: the local MPC's `N + 1` nodes (default N = 18, so 19), with room for N up to 31.
pub const MAX_PLAN_NODES: usize = 32;

/// Swings per leg the message holds: a trot of 0.5 s period has at most 7 swings of a leg
/// touching a 3 s horizon; 12 leaves room for gaits down to a 0.3 s period.
pub const MAX_SWINGS_PER_LEG: usize = 12;

/// Tolerance on a node quaternion's squared norm (the planner writes unit quaternions).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// The plan at one node time; the held values (joint rates, feed-forward acceleration, forces)
/// apply from this node to the next one (from the last node on, they are its own).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanNode {
    /// Node time, s (same clock as the tick time given to [`PlanMessage::sample`]).
    pub t_s: f64,
    /// Configuration (19): base position (world), quaternion (x, y, z, w), joint angles.
    pub q: [f64; NQ],
    /// Generalized velocity (18, Pinocchio: base twist in the base frame, joint rates); the base
    /// part is interpolated between nodes, the joint rates are held.
    pub v: [f64; NV],
    /// Feed-forward generalized acceleration ν̈_d (18), held.
    pub vdot: [f64; NV],
    /// Ground-reaction force per leg on the robot (world), N, held; zero for a swinging leg.
    pub f_grf_n: [[f64; 3]; N_LEGS],
    /// Foot contact point per leg (world), m; stance feet are interpolated between nodes.
    pub p_foot_m: [[f64; 3]; N_LEGS],
    /// Contact mode the MPC modelled from this node to the next, per leg: 1 stance, 0 swing.
    /// (The per-tick contact flag comes from the swings, exactly.)
    pub contact: [u8; N_LEGS],
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: [u8; 4],
}

impl PlanNode {
    /// All zeros (unused node slots).
    pub const ZERO: Self = Self {
        t_s: 0.0,
        q: [0.0; NQ],
        v: [0.0; NV],
        vdot: [0.0; NV],
        f_grf_n: [[0.0; 3]; N_LEGS],
        p_foot_m: [[0.0; 3]; N_LEGS],
        contact: [0; N_LEGS],
        reserved: [0; 4],
    };
}

/// One swing of one leg and where it lands.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSwing {
    /// The foot contact point's path; it ends at `p_proj_m`.
    pub curve: SwingCurve,
    /// Projected safe foothold (world contact point), m.
    pub p_proj_m: [f64; 3],
    /// Index of the safe region the foothold lies in (the planner's numbering).
    pub region: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u32,
}

impl PlanSwing {
    /// All zeros (unused swing slots).
    pub const ZERO: Self = Self {
        curve: SwingCurve::ZERO,
        p_proj_m: [0.0; 3],
        region: 0,
        reserved: 0,
    };
}

/// The plan message (see the module docs).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanMessage {
    /// [`PLAN_FORMAT_VERSION`] of the writer.
    pub version: u32,
    /// Nodes in use, 1 ..= [`MAX_PLAN_NODES`].
    pub node_count: u32,
    /// Sequence number of the plan, increasing by one per plan the planner publishes.
    pub sequence: u64,
    /// Time of the measured state the plan was computed from, s.
    pub t_state_s: f64,
    /// Foot radius of the robot model, m: the model's foot point (sphere centre) is this far
    /// above each contact point of the message.
    pub foot_radius_m: f64,
    /// Swings in use per leg, 0 ..= [`MAX_SWINGS_PER_LEG`].
    pub swing_count: [u32; N_LEGS],
    /// Nodes in time order; only the first `node_count` are read.
    pub nodes: [PlanNode; MAX_PLAN_NODES],
    /// Per leg, its swings in time order and disjoint; only the first `swing_count[leg]` are read.
    pub swings: [[PlanSwing; MAX_SWINGS_PER_LEG]; N_LEGS],
}

/// Why a message is rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PlanError {
    /// The format version is not [`PLAN_FORMAT_VERSION`].
    WrongVersion {
        /// The version found.
        found: u32,
    },
    /// `node_count` is zero or above [`MAX_PLAN_NODES`] (or a plan has more nodes than that).
    NodeCount,
    /// A leg has more swings than [`MAX_SWINGS_PER_LEG`].
    SwingCount {
        /// Leg index.
        leg: usize,
    },
    /// A number is NaN or ±∞, or beyond [`crate::MAX_INPUT_MAGNITUDE`] (times need only be finite).
    NotFinite,
    /// Node times do not increase strictly.
    TimesNotIncreasing {
        /// The first node whose time is not after its predecessor's.
        node: usize,
    },
    /// A node quaternion is not of unit norm.
    NotUnitQuaternion {
        /// Node index.
        node: usize,
    },
    /// A swing ends before it starts, overlaps the previous one or has a hold out of range.
    SwingsNotOrdered {
        /// Leg index.
        leg: usize,
    },
    /// A contact flag is neither 0 nor 1.
    ContactFlag,
    /// The byte form has the wrong length.
    ByteLength,
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlanError::WrongVersion { found } => {
                write!(
                    f,
                    "plan format version {found}, expected {PLAN_FORMAT_VERSION}"
                )
            }
            PlanError::NodeCount => write!(f, "plan node count out of 1..={MAX_PLAN_NODES}"),
            PlanError::SwingCount { leg } => {
                write!(f, "leg {leg} has more than {MAX_SWINGS_PER_LEG} swings")
            }
            PlanError::NotFinite => write!(f, "plan holds a non-finite or unbounded number"),
            PlanError::TimesNotIncreasing { node } => {
                write!(f, "plan node {node} is not after its predecessor")
            }
            PlanError::NotUnitQuaternion { node } => {
                write!(f, "plan node {node} has a non-unit quaternion")
            }
            PlanError::SwingsNotOrdered { leg } => {
                write!(f, "swings of leg {leg} are not ordered or not valid")
            }
            PlanError::ContactFlag => write!(f, "a contact flag is neither 0 nor 1"),
            PlanError::ByteLength => write!(f, "plan byte form has the wrong length"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for PlanError {}

fn finite3(p: &[f64; 3]) -> bool {
    p.iter().all(|x| bounded(*x))
}

fn vec3(p: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

fn lerp3(a: &[f64; 3], b: &[f64; 3], s: f64) -> Vector3<f64> {
    vec3(a) * (1.0 - s) + vec3(b) * s
}

impl PlanMessage {
    /// An empty message of the current version (no nodes: it does not validate until filled).
    pub const EMPTY: Self = Self {
        version: PLAN_FORMAT_VERSION,
        node_count: 0,
        sequence: 0,
        t_state_s: 0.0,
        foot_radius_m: 0.0,
        swing_count: [0; N_LEGS],
        nodes: [PlanNode::ZERO; MAX_PLAN_NODES],
        swings: [[PlanSwing::ZERO; MAX_SWINGS_PER_LEG]; N_LEGS],
    };

    /// The nodes in use (clamped to the capacity, so an unvalidated count cannot index out).
    pub fn nodes(&self) -> &[PlanNode] {
        &self.nodes[..(self.node_count as usize).min(MAX_PLAN_NODES)]
    }

    /// The swings of `leg` in use (clamped like [`PlanMessage::nodes`]); empty for a bad leg.
    pub fn swings(&self, leg: usize) -> &[PlanSwing] {
        match (self.swings.get(leg), self.swing_count.get(leg)) {
            (Some(s), Some(&n)) => &s[..(n as usize).min(MAX_SWINGS_PER_LEG)],
            _ => &[],
        }
    }

    /// Checks the version, the counts against the capacities, that every number is finite and
    /// bounded, node times strictly increasing, unit quaternions, ordered valid swings and 0/1
    /// flags.
    pub fn validate(&self) -> Result<(), PlanError> {
        if self.version != PLAN_FORMAT_VERSION {
            return Err(PlanError::WrongVersion {
                found: self.version,
            });
        }
        let n = self.node_count as usize;
        if n == 0 || n > MAX_PLAN_NODES {
            return Err(PlanError::NodeCount);
        }
        for (leg, &count) in self.swing_count.iter().enumerate() {
            if count as usize > MAX_SWINGS_PER_LEG {
                return Err(PlanError::SwingCount { leg });
            }
        }
        if !self.t_state_s.is_finite() || !bounded(self.foot_radius_m) || self.foot_radius_m < 0.0 {
            return Err(PlanError::NotFinite);
        }
        for (k, node) in self.nodes().iter().enumerate() {
            let numbers = node
                .q
                .iter()
                .chain(node.v.iter())
                .chain(node.vdot.iter())
                .all(|x| bounded(*x))
                && node.f_grf_n.iter().all(finite3)
                && node.p_foot_m.iter().all(finite3);
            if !numbers || !node.t_s.is_finite() {
                return Err(PlanError::NotFinite);
            }
            // Both times are finite here, so `<=` also covers "not after".
            if k > 0 && node.t_s <= self.nodes[k - 1].t_s {
                return Err(PlanError::TimesNotIncreasing { node: k });
            }
            let n2: f64 = node.q[3..7].iter().map(|x| x * x).sum();
            if (n2 - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                return Err(PlanError::NotUnitQuaternion { node: k });
            }
            if node.contact.iter().any(|&c| c > 1) {
                return Err(PlanError::ContactFlag);
            }
        }
        for leg in 0..N_LEGS {
            let mut last_end = f64::NEG_INFINITY;
            for sw in self.swings(leg) {
                let c = &sw.curve;
                let numbers = finite3(&c.p_liftoff_m)
                    && finite3(&c.p_touchdown_m)
                    && bounded(c.z_apex_m)
                    && finite3(&sw.p_proj_m);
                if !numbers || !c.t_liftoff_s.is_finite() || !c.t_touchdown_s.is_finite() {
                    return Err(PlanError::NotFinite);
                }
                if !c.is_valid() || c.t_liftoff_s < last_end {
                    return Err(PlanError::SwingsNotOrdered { leg });
                }
                last_end = c.t_touchdown_s;
            }
        }
        Ok(())
    }

    /// The swing of `leg` whose open interval (lift-off, touchdown) contains `t_s`.
    pub fn swing_at(&self, leg: usize, t_s: f64) -> Option<&PlanSwing> {
        self.swings(leg)
            .iter()
            .find(|s| s.curve.t_liftoff_s < t_s && t_s < s.curve.t_touchdown_s)
    }

    /// The first swing of `leg` that has not touched down at `t_s`.
    pub fn next_swing(&self, leg: usize, t_s: f64) -> Option<&PlanSwing> {
        self.swings(leg)
            .iter()
            .find(|s| s.curve.t_touchdown_s > t_s)
    }

    /// Node `k` with `t_k ≤ t < t_{k+1}` and the fraction of the way to node `k + 1`; before
    /// the first node (or for a NaN time) the first node, from the last node on the last, with
    /// fraction 0.
    fn locate(&self, t_s: f64) -> (usize, f64) {
        let nodes = self.nodes();
        let last = nodes.len().saturating_sub(1);
        if nodes.is_empty() || t_s.is_nan() || t_s <= nodes[0].t_s {
            return (0, 0.0);
        }
        if t_s >= nodes[last].t_s {
            return (last, 0.0);
        }
        let k = nodes
            .partition_point(|n| n.t_s <= t_s)
            .saturating_sub(1)
            .min(last);
        let span = nodes[k + 1].t_s - nodes[k].t_s;
        (
            k,
            if span > 0.0 {
                (t_s - nodes[k].t_s) / span
            } else {
                0.0
            },
        )
    }

    /// What the WBC tracks at `t_s`: base pose and twist and joint angles interpolated linearly
    /// between the nodes around `t_s` (the quaternion normalised after blending), joint rates,
    /// feed-forward acceleration and forces held from the node at or before `t_s`; contact flags
    /// and swing feet from the swing curves evaluated exactly at `t_s`; stance feet interpolated.
    /// Feet are converted to the model's foot point (see [`PlanSample`]).
    ///
    /// Call it on a message that passed [`PlanMessage::validate`]. It never panics or allocates;
    /// on an unvalidated message the numbers may be meaningless (a zero quaternion gives NaN,
    /// which the WBC's input check turns into its safe command).
    pub fn sample(&self, t_s: f64) -> PlanSample {
        let (k, a) = self.locate(t_s);
        let n0 = &self.nodes[k];
        let n1 = &self.nodes[(k + 1).min(self.nodes().len().saturating_sub(1))];
        let mut out = PlanSample::standing(Default::default(), 0.0);
        for i in 0..NQ {
            out.q_opt[i] = n0.q[i] * (1.0 - a) + n1.q[i] * a;
        }
        // Blend the quaternion on the same hemisphere, then back to unit norm.
        let dot: f64 = (3..7).map(|i| n0.q[i] * n1.q[i]).sum();
        let sign = if dot < 0.0 { -1.0 } else { 1.0 };
        let mut n2 = 0.0;
        for i in 3..7 {
            out.q_opt[i] = n0.q[i] * (1.0 - a) + sign * n1.q[i] * a;
            n2 += out.q_opt[i] * out.q_opt[i];
        }
        let inv = 1.0 / libm::sqrt(n2);
        for i in 3..7 {
            out.q_opt[i] *= inv;
        }
        for i in 0..NV {
            out.v_opt[i] = if i < 6 {
                n0.v[i] * (1.0 - a) + n1.v[i] * a
            } else {
                n0.v[i]
            };
            out.vdot_d[i] = n0.vdot[i];
        }
        let r = self.foot_radius_m;
        for leg in 0..N_LEGS {
            let stance_foot = lerp3(&n0.p_foot_m[leg], &n1.p_foot_m[leg], a);
            match self.swing_at(leg, t_s) {
                Some(sw) => {
                    out.contact[leg] = false;
                    out.f_opt[leg] = Vector3::zeros();
                    out.p_foot_d[leg] = foot_centre_from_contact_point(&sw.curve.position(t_s), r);
                    out.v_foot_d[leg] = sw.curve.velocity(t_s);
                    out.a_foot_d[leg] = sw.curve.acceleration(t_s);
                    out.p_proj[leg] = foot_centre_from_contact_point(&vec3(&sw.p_proj_m), r);
                }
                None => {
                    out.contact[leg] = true;
                    out.f_opt[leg] = vec3(&n0.f_grf_n[leg]);
                    out.p_foot_d[leg] = foot_centre_from_contact_point(&stance_foot, r);
                    out.v_foot_d[leg] = Vector3::zeros();
                    out.a_foot_d[leg] = Vector3::zeros();
                    let target = match self.next_swing(leg, t_s) {
                        Some(sw) => vec3(&sw.p_proj_m),
                        None => stance_foot,
                    };
                    out.p_proj[leg] = foot_centre_from_contact_point(&target, r);
                }
            }
        }
        out
    }

    /// Length of the byte form, bytes.
    pub const BYTE_LEN: usize = 4
        + 4
        + 8
        + 8
        + 8
        + 4 * N_LEGS
        + MAX_PLAN_NODES * (8 * (1 + NQ + 2 * NV + 6 * N_LEGS) + N_LEGS + 4)
        + N_LEGS * MAX_SWINGS_PER_LEG * (8 * (10 + 3) + 8);

    /// Writes the byte form (little-endian, fields in declaration order, the whole capacity)
    /// into `out`, which must be [`PlanMessage::BYTE_LEN`] long.
    pub fn to_bytes(&self, out: &mut [u8]) -> Result<(), PlanError> {
        if out.len() != Self::BYTE_LEN {
            return Err(PlanError::ByteLength);
        }
        let mut w = Writer { buf: out, pos: 0 };
        w.u32(self.version);
        w.u32(self.node_count);
        w.u64(self.sequence);
        w.f64(self.t_state_s);
        w.f64(self.foot_radius_m);
        self.swing_count.iter().for_each(|c| w.u32(*c));
        for n in &self.nodes {
            w.f64(n.t_s);
            n.q.iter()
                .chain(n.v.iter())
                .chain(n.vdot.iter())
                .chain(n.f_grf_n.iter().flatten())
                .chain(n.p_foot_m.iter().flatten())
                .for_each(|x| w.f64(*x));
            n.contact
                .iter()
                .chain(n.reserved.iter())
                .for_each(|b| w.u8(*b));
        }
        for sw in self.swings.iter().flatten() {
            let c = &sw.curve;
            [c.t_liftoff_s, c.t_touchdown_s]
                .iter()
                .chain(c.p_liftoff_m.iter())
                .chain(c.p_touchdown_m.iter())
                .chain([c.z_apex_m, c.xy_hold].iter())
                .chain(sw.p_proj_m.iter())
                .for_each(|x| w.f64(*x));
            w.u32(sw.region);
            w.u32(sw.reserved);
        }
        Ok(())
    }

    /// Reads the byte form written by [`PlanMessage::to_bytes`] into `self` and validates it
    /// (in place: the message is ~26 kB, too large to return by value on a small stack).
    pub fn read_bytes(&mut self, bytes: &[u8]) -> Result<(), PlanError> {
        if bytes.len() != Self::BYTE_LEN {
            return Err(PlanError::ByteLength);
        }
        let mut r = Reader { buf: bytes, pos: 0 };
        self.version = r.u32();
        self.node_count = r.u32();
        self.sequence = r.u64();
        self.t_state_s = r.f64();
        self.foot_radius_m = r.f64();
        self.swing_count.iter_mut().for_each(|c| *c = r.u32());
        for n in &mut self.nodes {
            n.t_s = r.f64();
            n.q.iter_mut()
                .chain(n.v.iter_mut())
                .chain(n.vdot.iter_mut())
                .chain(n.f_grf_n.iter_mut().flatten())
                .chain(n.p_foot_m.iter_mut().flatten())
                .for_each(|x| *x = r.f64());
            n.contact
                .iter_mut()
                .chain(n.reserved.iter_mut())
                .for_each(|b| *b = r.u8());
        }
        for sw in self.swings.iter_mut().flatten() {
            let c = &mut sw.curve;
            c.t_liftoff_s = r.f64();
            c.t_touchdown_s = r.f64();
            c.p_liftoff_m.iter_mut().for_each(|x| *x = r.f64());
            c.p_touchdown_m.iter_mut().for_each(|x| *x = r.f64());
            c.z_apex_m = r.f64();
            c.xy_hold = r.f64();
            sw.p_proj_m.iter_mut().for_each(|x| *x = r.f64());
            sw.region = r.u32();
            sw.reserved = r.u32();
        }
        self.validate()
    }
}

/// Little-endian writer into a buffer whose length the caller checked.
struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn put<const N: usize>(&mut self, bytes: [u8; N]) {
        if let Some(dst) = self.buf.get_mut(self.pos..self.pos + N) {
            dst.copy_from_slice(&bytes);
        }
        self.pos += N;
    }
    fn u8(&mut self, x: u8) {
        self.put([x]);
    }
    fn u32(&mut self, x: u32) {
        self.put(x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.put(x.to_le_bytes());
    }
    fn f64(&mut self, x: f64) {
        self.put(x.to_le_bytes());
    }
}

/// Little-endian reader from a buffer whose length the caller checked (reads past it give 0).
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        if let Some(src) = self.buf.get(self.pos..self.pos + N) {
            out.copy_from_slice(src);
        }
        self.pos += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
}
