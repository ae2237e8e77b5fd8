//! Convex planar regions and the 2-D polygon operations behind them.
//!
//! A safe region is a convex polygon in world x-y lifted onto a plane. Keeping the polygon in x-y
//! (rather than in the plane's own coordinates) is what the MPC wants: the touchdown constraint is
//! then linear in the foot's x-y, `a·p_xy ≤ b`, plus the plane equation `n·p = offset` for its
//! height. Half-plane normals `a` are unit vectors so `a·p − b` is a signed distance in metres.

use nalgebra::{Vector2, Vector3};

/// One side of a convex polygon: `a·p_xy ≤ b`, with `a` a unit vector (outward normal of the edge).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfPlane {
    /// Outward unit normal of the edge in world x-y.
    pub a: Vector2<f64>,
    /// Offset (m): the edge is `a·p = b`.
    pub b: f64,
}

impl HalfPlane {
    /// `a·p − b` (m): negative inside, zero on the edge line, positive outside.
    #[inline]
    pub fn signed_distance(&self, p: &Vector2<f64>) -> f64 {
        self.a.dot(p) - self.b
    }
}

/// A convex safe region: a CCW polygon in world x-y, already shrunk by the segmentation margin,
/// lying on the plane `normal·p = offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexRegion {
    /// Unit plane normal (world), with a positive z component.
    pub normal: Vector3<f64>,
    /// Plane offset (m): points of the plane satisfy `normal·p = offset`.
    pub offset: f64,
    /// Counter-clockwise polygon in world x-y (m), no repeated or collinear vertices.
    pub boundary: Vec<Vector2<f64>>,
    /// `a·p_xy ≤ b` form of `boundary`, one per edge (edge i runs from vertex i to i+1).
    pub half_planes: Vec<HalfPlane>,
}

impl ConvexRegion {
    /// Builds a region from a polygon (any vertex order; the convex hull is taken, so a
    /// non-convex input becomes its hull) and a plane. `None` if the polygon has no area, the
    /// normal is not finite or points downward/horizontally.
    pub fn new(points: &[Vector2<f64>], normal: Vector3<f64>, offset: f64) -> Option<Self> {
        let norm = normal.norm();
        if !(norm.is_finite() && norm > 0.0 && offset.is_finite()) {
            return None;
        }
        let normal_unit = normal / norm;
        // Steeper than ~84°: the height function would blow up, and no foot stands there anyway.
        if normal_unit.z < 0.1 || points.iter().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
            return None;
        }
        let boundary = convex_hull(points);
        if boundary.len() < 3 || polygon_area(&boundary) < 1e-12 {
            return None;
        }
        let half_planes = half_planes_of(&boundary);
        Some(Self {
            normal: normal_unit,
            offset: offset / norm,
            boundary,
            half_planes,
        })
    }

    /// A horizontal region at height `z` (m).
    pub fn horizontal(points: &[Vector2<f64>], z: f64) -> Option<Self> {
        Self::new(points, Vector3::z(), z)
    }

    /// Height (m) of the region's plane above `p_xy` (defined everywhere, also outside the polygon).
    #[inline]
    pub fn height_at(&self, p_xy: &Vector2<f64>) -> f64 {
        (self.offset - self.normal.x * p_xy.x - self.normal.y * p_xy.y) / self.normal.z
    }

    /// The 3-D point of the plane above `p_xy`.
    #[inline]
    pub fn lift(&self, p_xy: &Vector2<f64>) -> Vector3<f64> {
        Vector3::new(p_xy.x, p_xy.y, self.height_at(p_xy))
    }

    /// Whether `p_xy` is inside the polygon or within `tolerance_m` outside it.
    #[inline]
    pub fn contains(&self, p_xy: &Vector2<f64>, tolerance_m: f64) -> bool {
        self.half_planes
            .iter()
            .all(|h| h.signed_distance(p_xy) <= tolerance_m)
    }

    /// Signed Euclidean distance (m) from `p_xy` to the polygon border in x-y: negative inside
    /// (minus the distance to the nearest edge), positive outside (distance to the polygon).
    pub fn signed_distance(&self, p_xy: &Vector2<f64>) -> f64 {
        let worst = self
            .half_planes
            .iter()
            .map(|h| h.signed_distance(p_xy))
            .fold(f64::NEG_INFINITY, f64::max);
        if worst <= 0.0 {
            worst
        } else {
            (self.closest_point(p_xy) - p_xy).norm()
        }
    }

    /// The point of the polygon nearest to `p_xy` in x-y (`p_xy` itself when inside).
    pub fn closest_point(&self, p_xy: &Vector2<f64>) -> Vector2<f64> {
        if self.contains(p_xy, 0.0) {
            return *p_xy;
        }
        let n = self.boundary.len();
        let mut best = self.boundary[0];
        let mut best_d2 = f64::INFINITY;
        for i in 0..n {
            let q = closest_on_segment(p_xy, &self.boundary[i], &self.boundary[(i + 1) % n]);
            let d2 = (q - p_xy).norm_squared();
            if d2 < best_d2 {
                best_d2 = d2;
                best = q;
            }
        }
        best
    }

    /// Polygon area in x-y (m²).
    pub fn area(&self) -> f64 {
        polygon_area(&self.boundary)
    }

    /// Area-weighted centroid in x-y.
    pub fn centroid(&self) -> Vector2<f64> {
        polygon_centroid(&self.boundary)
    }

    /// The region carried by the planar rigid motion `p ↦ R(yaw_rad)·p + translation_m` of
    /// x-y (z kept): the same surface seen from a frame turned by `-yaw_rad` about the vertical
    /// and moved, e.g. a map registered in a robot's odometry frame. `None` when the motion is
    /// not finite.
    pub fn moved(&self, yaw_rad: f64, translation_m: &Vector2<f64>) -> Option<Self> {
        if !(yaw_rad.is_finite() && translation_m.iter().all(|c| c.is_finite())) {
            return None;
        }
        let (s, c) = yaw_rad.sin_cos();
        let turn = |v: &Vector2<f64>| Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y);
        let points: Vec<Vector2<f64>> = self
            .boundary
            .iter()
            .map(|p| turn(p) + translation_m)
            .collect();
        let normal_xy = turn(&self.normal.xy());
        let normal = Vector3::new(normal_xy.x, normal_xy.y, self.normal.z);
        // A point p of the old plane, n·p = offset, moves to p' = R p + t with n' = R n, so
        // n'·p' = offset + n'·t.
        let offset = self.offset + normal_xy.dot(translation_m);
        Self::new(&points, normal, offset)
    }

    /// The region with every edge moved inward by `margin_m` (x-y), or `None` when nothing is
    /// left. The plane is kept.
    pub fn shrunk(&self, margin_m: f64) -> Option<Self> {
        self.shrunk_per_edge(|_| margin_m)
    }

    /// The region with edge `i` (from vertex `i` to `i + 1`) moved inward by `margin_m(i)`
    /// (x-y), or `None` when nothing is left. The plane is kept.
    pub fn shrunk_per_edge(&self, margin_m: impl Fn(usize) -> f64) -> Option<Self> {
        let mut poly = self.boundary.clone();
        for (i, h) in self.half_planes.iter().enumerate() {
            let shifted = HalfPlane {
                a: h.a,
                b: h.b - margin_m(i),
            };
            poly = clip_polygon(&poly, &shifted);
            if poly.len() < 3 {
                return None;
            }
        }
        Self::new(&poly, self.normal, self.offset)
    }
}

/// The point of segment `[a, b]` nearest to `p`.
#[inline]
pub fn closest_on_segment(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> Vector2<f64> {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 <= 0.0 {
        return *a;
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    a + ab * t
}

fn cross(o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Convex hull, counter-clockwise, without collinear vertices (Andrew's monotone chain).
pub fn convex_hull(points: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let mut pts: Vec<Vector2<f64>> = points.to_vec();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup_by(|a, b| (*a - *b).norm_squared() < 1e-24);
    if pts.len() < 3 {
        return pts;
    }
    // A relative tolerance keeps nearly collinear grid points (cell centres) off the hull.
    let eps = 1e-12;
    let mut hull: Vec<Vector2<f64>> = Vec::with_capacity(pts.len() * 2);
    // Lower chain left to right, then upper chain right to left; the upper one never pops into
    // the lower (`floor`).
    for (pass, floor) in [(0, 2), (1, 0)] {
        let floor = if pass == 0 { floor } else { hull.len() + 1 };
        let iter: Box<dyn Iterator<Item = &Vector2<f64>>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev().skip(1))
        };
        for p in iter {
            while hull.len() >= floor
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= eps
            {
                hull.pop();
            }
            hull.push(*p);
        }
    }
    hull.pop();
    hull
}

/// Signed area (m²), positive for counter-clockwise polygons.
pub fn polygon_area(poly: &[Vector2<f64>]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    0.5 * (0..n)
        .map(|i| poly[i].perp(&poly[(i + 1) % n]))
        .sum::<f64>()
}

fn polygon_centroid(poly: &[Vector2<f64>]) -> Vector2<f64> {
    let n = poly.len();
    let area = polygon_area(poly);
    if area.abs() < 1e-15 {
        return poly.iter().sum::<Vector2<f64>>() / n.max(1) as f64;
    }
    let mut c = Vector2::zeros();
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        c += (p + q) * p.perp(&q);
    }
    c / (6.0 * area)
}

/// Outward unit-normal half-planes of a CCW polygon.
pub fn half_planes_of(ccw: &[Vector2<f64>]) -> Vec<HalfPlane> {
    let n = ccw.len();
    (0..n)
        .filter_map(|i| {
            let (p, q) = (ccw[i], ccw[(i + 1) % n]);
            let e = q - p;
            let len = e.norm();
            (len > 0.0).then(|| {
                let a = Vector2::new(e.y, -e.x) / len;
                HalfPlane { a, b: a.dot(&p) }
            })
        })
        .collect()
}

/// Sutherland–Hodgman clip of a convex polygon by one half-plane.
pub fn clip_polygon(poly: &[Vector2<f64>], h: &HalfPlane) -> Vec<Vector2<f64>> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 1);
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let (dp, dq) = (h.signed_distance(&p), h.signed_distance(&q));
        if dp <= 0.0 {
            out.push(p);
        }
        if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
            out.push(p + (q - p) * (dp / (dp - dq)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Vector2<f64>> {
        vec![
            Vector2::new(x0, y0),
            Vector2::new(x1, y0),
            Vector2::new(x1, y1),
            Vector2::new(x0, y1),
        ]
    }

    #[test]
    fn hull_drops_collinear_and_interior_points() {
        let mut pts = square(0.0, 0.0, 1.0, 1.0);
        pts.push(Vector2::new(0.5, 0.0));
        pts.push(Vector2::new(0.5, 0.5));
        let hull = convex_hull(&pts);
        assert_eq!(hull.len(), 4);
        assert!((polygon_area(&hull) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn signed_distance_inside_and_outside() {
        let r = ConvexRegion::horizontal(&square(0.0, 0.0, 1.0, 2.0), 0.3).unwrap();
        assert!((r.signed_distance(&Vector2::new(0.5, 1.0)) + 0.5).abs() < 1e-12);
        assert!((r.signed_distance(&Vector2::new(2.0, 1.0)) - 1.0).abs() < 1e-12);
        // Diagonal from a corner: Euclidean, not the max of the half-plane distances.
        let d = r.signed_distance(&Vector2::new(2.0, 3.0));
        assert!((d - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(r.height_at(&Vector2::new(7.0, 7.0)), 0.3);
    }

    #[test]
    fn a_moved_region_holds_the_moved_points_at_their_old_heights() {
        // A slope, so the plane's motion is checked, not only the polygon's.
        let r = ConvexRegion::new(
            &square(0.0, 0.0, 1.0, 0.5),
            Vector3::new(-0.2, 0.1, 1.0),
            0.05,
        )
        .unwrap();
        let (yaw, t) = (0.3_f64, Vector2::new(0.4, -1.2));
        let m = r.moved(yaw, &t).unwrap();
        let (s, c) = yaw.sin_cos();
        let carry = |p: Vector2<f64>| Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y) + t;
        for p in [
            Vector2::new(0.5, 0.25),
            Vector2::new(0.05, 0.45),
            Vector2::new(1.3, 0.2),
            Vector2::new(-0.4, 0.9),
        ] {
            let q = carry(p);
            assert!((m.signed_distance(&q) - r.signed_distance(&p)).abs() < 1e-12);
            assert!((m.height_at(&q) - r.height_at(&p)).abs() < 1e-12);
        }
        assert!((m.area() - r.area()).abs() < 1e-12);
        assert!(r.moved(f64::NAN, &t).is_none());
        assert!(r.moved(0.0, &Vector2::new(f64::INFINITY, 0.0)).is_none());
    }

    #[test]
    fn shrink_moves_every_edge_inward() {
        let r = ConvexRegion::horizontal(&square(0.0, 0.0, 1.0, 0.5), 0.0).unwrap();
        let s = r.shrunk(0.1).unwrap();
        assert!((s.area() - 0.8 * 0.3).abs() < 1e-12);
        assert!(r.shrunk(0.26).is_none());
    }

    #[test]
    fn sloped_plane_height() {
        let n = Vector3::new(-0.3, 0.0, 1.0);
        let r = ConvexRegion::new(&square(0.0, 0.0, 1.0, 1.0), n, 0.0).unwrap();
        assert!((r.height_at(&Vector2::new(1.0, 0.0)) - 0.3).abs() < 1e-12);
        assert!((r.normal.norm() - 1.0).abs() < 1e-12);
    }
}
