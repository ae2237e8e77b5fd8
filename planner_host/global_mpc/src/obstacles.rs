//! Obstacles as signed-distance fields, and the points of the team that must keep clear of them.
//!
//! The paper models obstacles as spheres (`B = ‖O_j − p‖ − R_j ≥ 0`). Its course also has a
//! 2 × 2 × 1.5 m block, a low wall to crawl under and a bar: a sphere around a block or a wall is
//! far too conservative (a wall's bounding sphere reaches the ground), so boxes and bars enter the
//! same barrier through their signed distance `d(p)`; the barrier is `d(p) − r ≥ 0` with `r` the
//! clearance radius of the team's point, and a sphere's signed distance gives back the paper's form.
//!
//! The team's bodies: the payload's sphere, each robot's spheres (one by default, or a cover of
//! its body box, [`BodySphere::covering_box`](crate::BodySphere::covering_box)) and the rod, a
//! capsule from rod end to rod end. The rod is an exact segment distance
//! ([`Obstacle::segment_distance`]) rather than a chain of spheres: one barrier row per obstacle
//! instead of one per sphere, no over-approximation between spheres, and the same convexity in
//! translation that makes a point's linearized barrier conservative.

use nalgebra::Vector3;

/// An obstacle in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Obstacle {
    /// A sphere (the paper's obstacle model).
    Sphere {
        /// Centre `O_j`, m.
        center: Vector3<f64>,
        /// Radius, m.
        radius_m: f64,
    },
    /// An axis-aligned box (a block, a wall, a hanging box).
    Box {
        /// Centre, m.
        center: Vector3<f64>,
        /// Half extents along x, y, z, m (all > 0).
        half_extents: Vector3<f64>,
    },
    /// A bar: the points within `radius_m` of the segment from `a` to `b` (a capsule).
    Bar {
        /// First end of the axis, m.
        a: Vector3<f64>,
        /// Second end of the axis, m.
        b: Vector3<f64>,
        /// Radius, m.
        radius_m: f64,
    },
}

impl Obstacle {
    /// An axis-aligned box from its lower and upper corners.
    pub fn box_from_corners(lower: Vector3<f64>, upper: Vector3<f64>) -> Self {
        Obstacle::Box {
            center: 0.5 * (lower + upper),
            half_extents: 0.5 * (upper - lower).abs(),
        }
    }

    /// True when every parameter is finite and sizes are non-negative.
    pub fn is_valid(&self) -> bool {
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        match self {
            Obstacle::Sphere { center, radius_m } => {
                finite(center) && radius_m.is_finite() && *radius_m >= 0.0
            }
            Obstacle::Box {
                center,
                half_extents,
            } => finite(center) && finite(half_extents) && half_extents.iter().all(|&h| h > 0.0),
            Obstacle::Bar { a, b, radius_m } => {
                finite(a) && finite(b) && radius_m.is_finite() && *radius_m >= 0.0
            }
        }
    }

    /// Signed distance from `p` to the obstacle's surface (negative inside), m, and its gradient
    /// with respect to `p` (unit length almost everywhere).
    pub fn signed_distance(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        match self {
            Obstacle::Sphere { center, radius_m } => {
                let d = p - center;
                let n = d.norm();
                (n - radius_m, unit_or_up(&d, n))
            }
            Obstacle::Bar { a, b, radius_m } => {
                let ab = b - a;
                let len2 = ab.norm_squared();
                let s = if len2 > 0.0 {
                    ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d = p - (a + s * ab);
                let n = d.norm();
                (n - radius_m, unit_or_up(&d, n))
            }
            Obstacle::Box {
                center,
                half_extents,
            } => {
                let rel = p - center;
                let q = rel.abs() - half_extents;
                let outside = q.map(|x| x.max(0.0));
                let n_out = outside.norm();
                if n_out > 0.0 {
                    let g = outside.component_mul(&rel.map(sign)) / n_out;
                    (n_out, g)
                } else {
                    // Inside: the nearest face is the axis with the largest (least negative) q.
                    let axis = q.imax();
                    let mut g = Vector3::zeros();
                    g[axis] = sign(rel[axis]);
                    (q[axis], g)
                }
            }
        }
    }
}

impl Obstacle {
    /// Signed distance from the segment `a`–`b` to the obstacle (the least signed distance of
    /// any of its points), m; the parameter `t ∈ [0, 1]` of the closest point `a + t(b − a)`;
    /// and the gradient of the distance with respect to a translation of the segment, which is
    /// the signed distance's gradient at the closest point (envelope theorem).
    ///
    /// Every obstacle is convex, so its signed distance is a convex function of the point and,
    /// along the segment, of `t`: a golden-section search finds the minimum (to `1e-9` of the
    /// segment's length; on a plateau, e.g. a segment parallel to a box face, any of its points).
    /// As a function of the segment's translation the distance is the signed distance of a
    /// convex set (the obstacle swept by the reversed segment), so it is convex too and its
    /// linearization under-estimates it, as for a point.
    pub fn segment_distance(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> (f64, f64, Vector3<f64>) {
        let f = |t: f64| self.signed_distance(&(a + t * (b - a))).0;
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        if (b - a).norm_squared() > 0.0 {
            const INV_PHI: f64 = 0.618_033_988_749_894_9;
            let mut x1 = hi - INV_PHI * (hi - lo);
            let mut x2 = lo + INV_PHI * (hi - lo);
            let (mut f1, mut f2) = (f(x1), f(x2));
            while hi - lo > 1e-9 {
                if f1 <= f2 {
                    hi = x2;
                    x2 = x1;
                    f2 = f1;
                    x1 = hi - INV_PHI * (hi - lo);
                    f1 = f(x1);
                } else {
                    lo = x1;
                    x1 = x2;
                    f1 = f2;
                    x2 = lo + INV_PHI * (hi - lo);
                    f2 = f(x2);
                }
            }
        }
        // The ends too: the minimum of a convex function on [0, 1] may sit at one of them.
        let mut best = 0.5 * (lo + hi);
        let mut d_best = f(best);
        for t in [0.0, 1.0] {
            let d = f(t);
            if d < d_best {
                best = t;
                d_best = d;
            }
        }
        let (d, g) = self.signed_distance(&(a + best * (b - a)));
        (d, best, g)
    }

    /// For a box, when `p` lies inside it inflated by `radius_m`: how far `p` has to move to leave
    /// through each face, indexed `2·axis + side` (side 0: the −axis face, 1: the +axis face; so
    /// 4 is the bottom, 5 the top). `None` outside, and for spheres and bars.
    ///
    /// Why: outside a box the signed distance's gradient is the normal of the nearest face, so a
    /// team in front of a low wall or a hanging box is only told "stop", never "duck", and the plan
    /// stalls at the face. Any face's half-space is a valid inner approximation of "outside a
    /// convex box" (it under-estimates the signed distance), so choosing the face by where the
    /// reference wants to go selects the way around (under, beside, over) without giving up safety.
    pub fn face_depths(&self, p: &Vector3<f64>, radius_m: f64) -> Option<[f64; 6]> {
        let Obstacle::Box {
            center,
            half_extents,
        } = self
        else {
            return None;
        };
        let inflated = half_extents.add_scalar(radius_m);
        let rel = p - center;
        if (rel.abs() - inflated).max() >= 0.0 {
            return None;
        }
        let mut depths = [0.0; 6];
        for axis in 0..3 {
            depths[2 * axis] = inflated[axis] + rel[axis];
            depths[2 * axis + 1] = inflated[axis] - rel[axis];
        }
        Some(depths)
    }

    /// Barrier of face `face` (index as in [`Self::face_depths`]) of a box inflated by
    /// `radius_m`, and its gradient, at `p`: `n_f·(p − centre) − h_f − radius_m`. For spheres and
    /// bars (no faces) the signed-distance barrier.
    pub fn face_barrier(
        &self,
        face: usize,
        p: &Vector3<f64>,
        radius_m: f64,
    ) -> (f64, Vector3<f64>) {
        let Obstacle::Box {
            center,
            half_extents,
        } = self
        else {
            let (d, g) = self.signed_distance(p);
            return (d - radius_m, g);
        };
        let axis = (face / 2).min(2);
        let side = if face.is_multiple_of(2) { -1.0 } else { 1.0 };
        let mut normal = Vector3::zeros();
        normal[axis] = side;
        (
            side * (p[axis] - center[axis]) - half_extents[axis] - radius_m,
            normal,
        )
    }

    /// Lowest point of the obstacle, m.
    pub fn bottom_z(&self) -> f64 {
        match self {
            Obstacle::Sphere { center, radius_m } => center.z - radius_m,
            Obstacle::Box {
                center,
                half_extents,
            } => center.z - half_extents.z,
            Obstacle::Bar { a, b, radius_m } => a.z.min(b.z) - radius_m,
        }
    }

    /// Highest point of the obstacle, m.
    pub fn top_z(&self) -> f64 {
        match self {
            Obstacle::Sphere { center, radius_m } => center.z + radius_m,
            Obstacle::Box {
                center,
                half_extents,
            } => center.z + half_extents.z,
            Obstacle::Bar { a, b, radius_m } => a.z.max(b.z) + radius_m,
        }
    }
}

fn sign(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}

/// The direction of `d`, or straight up at the centre where every direction is as good: up is the
/// way a carried payload can always go.
fn unit_or_up(d: &Vector3<f64>, n: f64) -> Vector3<f64> {
    if n > 1e-12 { d / n } else { Vector3::z() }
}

/// Which part of the team a collision point belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Body {
    /// The payload (with the rod's middle).
    Payload,
    /// Robot 0 or 1.
    Robot(usize),
    /// The rod from rod end 0 to rod end 1, through the payload (a capsule).
    Rod,
}

/// A sphere (or a capsule) on the team that keeps clear of every obstacle: its centre is
/// `p_b + R(q_b)·a + c` with `a` in the payload frame and `c` world-aligned. A capsule sweeps the
/// sphere along `a ± h` (`h = half_axis_payload`, payload frame), e.g. the rod.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionSphere {
    /// The body it belongs to (for reports).
    pub body: Body,
    /// Offset `a` in the payload frame, m (a robot's rod end, or a point on the payload).
    pub offset_payload: Vector3<f64>,
    /// Offset `c` in the world frame, m (a robot's base offset `c_i` plus any vertical shift).
    pub offset_world: Vector3<f64>,
    /// Clearance radius `R_j,b` / `R_j,r,i`, m (the part's size around the centre).
    pub radius_m: f64,
    /// Half axis `h` of a capsule in the payload frame, m (zero for a sphere).
    pub half_axis_payload: Vector3<f64>,
}

impl CollisionSphere {
    /// True for a capsule (non-zero half axis).
    pub fn is_capsule(&self) -> bool {
        self.half_axis_payload != Vector3::zeros()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_gradient(o: &Obstacle, p: Vector3<f64>) {
        let (_, g) = o.signed_distance(&p);
        let h = 1e-6;
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = h;
            let fd = (o.signed_distance(&(p + e)).0 - o.signed_distance(&(p - e)).0) / (2.0 * h);
            assert!(
                (fd - g[i]).abs() < 1e-6,
                "{o:?} at {p}: d/dp{i} {fd} vs {}",
                g[i]
            );
        }
    }

    #[test]
    fn sphere_is_the_papers_barrier() {
        let o = Obstacle::Sphere {
            center: Vector3::new(1.0, 0.0, 0.5),
            radius_m: 0.3,
        };
        let p = Vector3::new(2.0, 1.0, 0.5);
        assert!((o.signed_distance(&p).0 - (2f64.sqrt() - 0.3)).abs() < 1e-12);
        check_gradient(&o, p);
    }

    #[test]
    fn box_distance_outside_inside_and_gradients() {
        let o =
            Obstacle::box_from_corners(Vector3::new(0.0, 0.0, 0.0), Vector3::new(2.0, 2.0, 1.5));
        // Face, edge and corner regions outside, and inside.
        assert!((o.signed_distance(&Vector3::new(3.0, 1.0, 0.5)).0 - 1.0).abs() < 1e-12);
        assert!((o.signed_distance(&Vector3::new(3.0, 3.0, 0.5)).0 - 2f64.sqrt()).abs() < 1e-12);
        assert!((o.signed_distance(&Vector3::new(-1.0, -2.0, 3.5)).0 - 3.0).abs() < 1e-12);
        assert!((o.signed_distance(&Vector3::new(1.0, 0.2, 0.75)).0 + 0.2).abs() < 1e-12);
        for p in [
            Vector3::new(3.0, 1.0, 0.5),
            Vector3::new(3.0, 3.1, 0.4),
            Vector3::new(1.0, 0.2, 0.75),
        ] {
            check_gradient(&o, p);
        }
    }

    #[test]
    fn face_depths_and_face_barriers_of_a_hanging_box() {
        let o =
            Obstacle::box_from_corners(Vector3::new(1.0, -2.0, 0.22), Vector3::new(1.4, 2.0, 0.6));
        let under = Vector3::new(1.2, 0.0, 0.30);
        let d = o.face_depths(&under, 0.05).unwrap();
        assert!(
            (d[4] - 0.13).abs() < 1e-12,
            "down to 0.17 through the bottom"
        );
        assert!((d[0] - 0.25).abs() < 1e-12 && (d[1] - 0.25).abs() < 1e-12);
        assert!(o.face_depths(&Vector3::new(0.5, 0.0, 0.3), 0.05).is_none());
        // The face barrier never exceeds the true signed-distance barrier (inner approximation).
        for (x, z) in [(0.5, 0.3), (0.9, 0.1), (1.2, 0.1), (1.2, 0.3), (2.0, 0.7)] {
            let p = Vector3::new(x, 0.3, z);
            for f in 0..6 {
                let (h, n) = o.face_barrier(f, &p, 0.05);
                assert!(
                    h <= o.signed_distance(&p).0 - 0.05 + 1e-12,
                    "face {f} at {p}"
                );
                assert!((n.norm() - 1.0).abs() < 1e-12);
            }
        }
        let (h, n) = o.face_barrier(4, &Vector3::new(0.5, 0.0, 0.30), 0.05);
        assert_eq!(n, Vector3::new(0.0, 0.0, -1.0));
        assert!((h - (0.17 - 0.30)).abs() < 1e-12);
    }

    #[test]
    fn bar_distance_to_the_segment() {
        let o = Obstacle::Bar {
            a: Vector3::new(0.0, -1.0, 0.6),
            b: Vector3::new(0.0, 1.0, 0.6),
            radius_m: 0.05,
        };
        assert!((o.signed_distance(&Vector3::new(0.0, 0.3, 0.3)).0 - 0.25).abs() < 1e-12);
        assert!((o.signed_distance(&Vector3::new(0.0, 2.0, 0.6)).0 - 0.95).abs() < 1e-12);
        check_gradient(&o, Vector3::new(0.2, 0.3, 0.3));
        check_gradient(&o, Vector3::new(0.2, 1.3, 0.3));
        assert!(o.is_valid());
        assert!(
            !Obstacle::Sphere {
                center: Vector3::zeros(),
                radius_m: f64::NAN
            }
            .is_valid()
        );
    }

    /// The segment distance against a brute-force minimum over 20 001 points of the segment, and
    /// its translation gradient (outside, where it is smooth) against central differences, for
    /// each obstacle kind and a segment passing beside, crossing and lying parallel to a face.
    #[test]
    fn segment_distance_is_the_least_distance_of_its_points() {
        let obstacles = [
            Obstacle::Sphere {
                center: Vector3::new(1.0, 0.2, 0.4),
                radius_m: 0.3,
            },
            Obstacle::box_from_corners(Vector3::new(0.8, -0.3, 0.0), Vector3::new(1.2, 0.3, 1.0)),
            Obstacle::Bar {
                a: Vector3::new(1.0, 0.0, 0.0),
                b: Vector3::new(1.0, 0.0, 1.0),
                radius_m: 0.05,
            },
            Obstacle::Bar {
                a: Vector3::new(1.0, 0.17, 0.35),
                b: Vector3::new(1.0, 0.33, 0.35),
                radius_m: 0.02,
            },
        ];
        let segments = [
            (Vector3::new(0.5, -0.5, 0.35), Vector3::new(0.5, 0.5, 0.35)),
            (
                Vector3::new(1.05, -0.5, 0.35),
                Vector3::new(1.05, 0.5, 0.35),
            ),
            (Vector3::new(0.3, -0.5, 0.8), Vector3::new(1.6, 0.4, 1.3)),
            (Vector3::new(0.6, -0.5, 1.2), Vector3::new(0.6, 0.5, 1.2)),
        ];
        for o in &obstacles {
            for (a, b) in &segments {
                let (d, t, g) = o.segment_distance(a, b);
                let brute = (0..=20_000)
                    .map(|i| o.signed_distance(&(a + (i as f64 / 20_000.0) * (b - a))).0)
                    .fold(f64::INFINITY, f64::min);
                assert!(d <= brute + 1e-9, "{o:?} {a} {b}: {d} vs {brute}");
                assert!(d >= brute - 1e-4, "{o:?} {a} {b}: {d} vs {brute}");
                assert!((0.0..=1.0).contains(&t));
                if d <= 0.0 {
                    // Inside, the least distance sits on a kink (two faces equally near).
                    continue;
                }
                let h = 1e-6;
                for i in 0..3 {
                    let mut e = Vector3::zeros();
                    e[i] = h;
                    let fd = (o.segment_distance(&(a + e), &(b + e)).0
                        - o.segment_distance(&(a - e), &(b - e)).0)
                        / (2.0 * h);
                    assert!(
                        (fd - g[i]).abs() < 1e-4,
                        "{o:?} {a} {b}: d/dp{i} {fd} vs {}",
                        g[i]
                    );
                }
            }
        }
    }
}
