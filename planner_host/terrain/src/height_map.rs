//! Terrain inputs: a height grid (as an elevation mapper produces) and axis-aligned boxes (as a
//! scenario file describes stepping stones, stairs and blocks), with rasterisation of the latter.

use crate::TerrainError;
use nalgebra::{Vector2, Vector3};

/// An axis-aligned box of a scenario; its top face is walkable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainBox {
    /// Centre (m, world).
    pub center: [f64; 3],
    /// Half extents along x, y, z (m), non-negative.
    pub half_extents: [f64; 3],
}

impl TerrainBox {
    /// The box spanning `[x0, x1] × [y0, y1]` from height `z_bottom` to `z_top`.
    pub fn from_bounds(x0: f64, x1: f64, y0: f64, y1: f64, z_bottom: f64, z_top: f64) -> Self {
        Self {
            center: [0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z_bottom + z_top)],
            half_extents: [
                0.5 * (x1 - x0).abs(),
                0.5 * (y1 - y0).abs(),
                0.5 * (z_top - z_bottom).abs(),
            ],
        }
    }

    /// Height of the top face (m).
    #[inline]
    pub fn top(&self) -> f64 {
        self.center[2] + self.half_extents[2]
    }

    /// x-y bounds `(x0, x1, y0, y1)`.
    #[inline]
    pub fn xy_bounds(&self) -> (f64, f64, f64, f64) {
        let [cx, cy, _] = self.center;
        let [hx, hy, _] = self.half_extents;
        (cx - hx, cx + hx, cy - hy, cy + hy)
    }

    /// Whether `p_xy` lies over the box (closed).
    #[inline]
    pub fn contains_xy(&self, p_xy: &Vector2<f64>) -> bool {
        let (x0, x1, y0, y1) = self.xy_bounds();
        p_xy.x >= x0 && p_xy.x <= x1 && p_xy.y >= y0 && p_xy.y <= y1
    }

    /// Whether the box's x-y rectangle meets the disk of `radius` around `p_xy`.
    #[inline]
    pub fn meets_disk(&self, p_xy: &Vector2<f64>, radius: f64) -> bool {
        let (x0, x1, y0, y1) = self.xy_bounds();
        let dx = (x0 - p_xy.x).max(p_xy.x - x1).max(0.0);
        let dy = (y0 - p_xy.y).max(p_xy.y - y1).max(0.0);
        dx * dx + dy * dy <= radius * radius
    }

    pub(crate) fn validate(&self, index: usize) -> Result<(), TerrainError> {
        let ok = self.center.iter().all(|c| c.is_finite())
            && self.half_extents.iter().all(|h| h.is_finite() && *h >= 0.0);
        if ok {
            Ok(())
        } else {
            Err(TerrainError::InvalidBox(index))
        }
    }
}

/// A regular height grid: cell `(ix, iy)` has its centre at `origin + resolution·(ix, iy)` and
/// height `heights[iy·nx + ix]` (row-major, rows along y). NaN heights mean "unknown" and are never
/// walkable.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightMap {
    origin: Vector2<f64>,
    resolution_m: f64,
    nx: usize,
    ny: usize,
    heights: Vec<f64>,
}

impl HeightMap {
    /// A grid from its heights (NaN = unknown; ±∞ rejected).
    pub fn new(
        origin: Vector2<f64>,
        resolution_m: f64,
        nx: usize,
        ny: usize,
        heights: Vec<f64>,
    ) -> Result<Self, TerrainError> {
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(TerrainError::InvalidResolution(resolution_m));
        }
        if nx < 2 || ny < 2 {
            return Err(TerrainError::InvalidDimensions { nx, ny });
        }
        if heights.len() != nx * ny {
            return Err(TerrainError::LengthMismatch {
                expected: nx * ny,
                got: heights.len(),
            });
        }
        if !(origin.x.is_finite() && origin.y.is_finite()) {
            return Err(TerrainError::NonFinite("origin"));
        }
        if heights.iter().any(|h| h.is_infinite()) {
            return Err(TerrainError::NonFinite("height"));
        }
        Ok(Self {
            origin,
            resolution_m,
            nx,
            ny,
            heights,
        })
    }

    /// A grid sampling `height(x, y)` at every cell centre.
    pub fn from_fn(
        origin: Vector2<f64>,
        resolution_m: f64,
        nx: usize,
        ny: usize,
        height: impl Fn(f64, f64) -> f64,
    ) -> Result<Self, TerrainError> {
        let mut heights = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                let x = origin.x + resolution_m * ix as f64;
                let y = origin.y + resolution_m * iy as f64;
                heights.push(height(x, y));
            }
        }
        Self::new(origin, resolution_m, nx, ny, heights)
    }

    /// Rasterises boxes: each cell takes the highest top face among the boxes over its centre, or
    /// `ground` where there is none (`None`: unknown, i.e. a bottomless gap).
    pub fn from_boxes(
        boxes: &[TerrainBox],
        origin: Vector2<f64>,
        resolution_m: f64,
        nx: usize,
        ny: usize,
        ground: Option<f64>,
    ) -> Result<Self, TerrainError> {
        for (i, b) in boxes.iter().enumerate() {
            b.validate(i)?;
        }
        let empty = ground.unwrap_or(f64::NAN);
        Self::from_fn(origin, resolution_m, nx, ny, |x, y| {
            let p = Vector2::new(x, y);
            boxes
                .iter()
                .filter(|b| b.contains_xy(&p))
                .map(TerrainBox::top)
                .fold(
                    empty,
                    |acc, top| if acc.is_nan() { top } else { acc.max(top) },
                )
        })
    }

    /// World x-y of the centre of cell (0, 0).
    pub fn origin(&self) -> Vector2<f64> {
        self.origin
    }
    /// Cell size (m).
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }
    /// Cells along x.
    pub fn nx(&self) -> usize {
        self.nx
    }
    /// Cells along y.
    pub fn ny(&self) -> usize {
        self.ny
    }
    /// Heights, row-major (`iy·nx + ix`), NaN = unknown.
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    /// Height of a cell (NaN when unknown). Panics on an index outside the grid.
    #[inline]
    pub fn cell_height(&self, ix: usize, iy: usize) -> f64 {
        self.heights[iy * self.nx + ix]
    }

    /// Centre of a cell in world x-y.
    #[inline]
    pub fn cell_center(&self, ix: usize, iy: usize) -> Vector2<f64> {
        self.origin + Vector2::new(ix as f64, iy as f64) * self.resolution_m
    }

    /// The cell whose square contains `p_xy`, if inside the grid.
    pub fn cell_of(&self, p_xy: &Vector2<f64>) -> Option<(usize, usize)> {
        let f = (p_xy - self.origin) / self.resolution_m;
        let (ix, iy) = ((f.x + 0.5).floor(), (f.y + 0.5).floor());
        (ix >= 0.0 && iy >= 0.0 && ix < self.nx as f64 && iy < self.ny as f64)
            .then_some((ix as usize, iy as usize))
    }

    /// The cell whose square contains `p_xy`; outside the grid, the edge cell nearest to it (each
    /// index clamped to the grid, a NaN coordinate to index 0). For lookups that must answer
    /// everywhere, e.g. a planner whose horizon reaches past the mapped area.
    pub fn nearest_cell(&self, p_xy: &Vector2<f64>) -> (usize, usize) {
        let f = (p_xy - self.origin) / self.resolution_m;
        let clamp = |v: f64, n: usize| {
            let i = (v + 0.5).floor();
            if i.is_nan() {
                0
            } else {
                (i.max(0.0) as usize).min(n - 1)
            }
        };
        (clamp(f.x, self.nx), clamp(f.y, self.ny))
    }

    /// Bilinear height (m) between the four surrounding cell centres; the nearest cell's height
    /// when one of them is unknown; `None` outside the grid or over unknown ground.
    pub fn height_at(&self, p_xy: &Vector2<f64>) -> Option<f64> {
        let (ix, iy) = self.cell_of(p_xy)?;
        let f = (p_xy - self.origin) / self.resolution_m;
        let x0 = (f.x.floor().max(0.0) as usize).min(self.nx - 2);
        let y0 = (f.y.floor().max(0.0) as usize).min(self.ny - 2);
        let (tx, ty) = (
            (f.x - x0 as f64).clamp(0.0, 1.0),
            (f.y - y0 as f64).clamp(0.0, 1.0),
        );
        let h00 = self.cell_height(x0, y0);
        let h10 = self.cell_height(x0 + 1, y0);
        let h01 = self.cell_height(x0, y0 + 1);
        let h11 = self.cell_height(x0 + 1, y0 + 1);
        let h = (1.0 - ty) * ((1.0 - tx) * h00 + tx * h10) + ty * ((1.0 - tx) * h01 + tx * h11);
        if h.is_finite() {
            Some(h)
        } else {
            let own = self.cell_height(ix, iy);
            own.is_finite().then_some(own)
        }
    }

    /// Surface normal from central differences of the neighbouring cells (unit, z > 0); `None`
    /// outside the grid or where the neighbourhood is unknown.
    pub fn normal_at(&self, p_xy: &Vector2<f64>) -> Option<Vector3<f64>> {
        let (ix, iy) = self.cell_of(p_xy)?;
        let (xa, xb) = (ix.saturating_sub(1), (ix + 1).min(self.nx - 1));
        let (ya, yb) = (iy.saturating_sub(1), (iy + 1).min(self.ny - 1));
        let dzdx = (self.cell_height(xb, iy) - self.cell_height(xa, iy))
            / ((xb - xa) as f64 * self.resolution_m);
        let dzdy = (self.cell_height(ix, yb) - self.cell_height(ix, ya))
            / ((yb - ya) as f64 * self.resolution_m);
        let n = Vector3::new(-dzdx, -dzdy, 1.0);
        n.iter().all(|c| c.is_finite()).then(|| n.normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_grids() {
        let o = Vector2::zeros();
        assert!(matches!(
            HeightMap::new(o, 0.0, 2, 2, vec![0.0; 4]),
            Err(TerrainError::InvalidResolution(_))
        ));
        assert!(matches!(
            HeightMap::new(o, 0.1, 1, 2, vec![0.0; 2]),
            Err(TerrainError::InvalidDimensions { .. })
        ));
        assert!(matches!(
            HeightMap::new(o, 0.1, 2, 2, vec![0.0; 3]),
            Err(TerrainError::LengthMismatch { .. })
        ));
        assert!(matches!(
            HeightMap::new(o, 0.1, 2, 2, vec![0.0, f64::INFINITY, 0.0, 0.0]),
            Err(TerrainError::NonFinite(_))
        ));
    }

    #[test]
    fn bilinear_reproduces_a_plane() {
        let m = HeightMap::from_fn(Vector2::new(-1.0, -1.0), 0.05, 41, 41, |x, y| {
            0.2 * x - 0.1 * y + 0.3
        })
        .unwrap();
        let p = Vector2::new(0.123, -0.456);
        assert!((m.height_at(&p).unwrap() - (0.2 * p.x - 0.1 * p.y + 0.3)).abs() < 1e-12);
        let n = m.normal_at(&p).unwrap();
        let expected = Vector3::new(-0.2, 0.1, 1.0).normalize();
        assert!((n - expected).norm() < 1e-9);
        assert!(m.height_at(&Vector2::new(5.0, 0.0)).is_none());
    }

    #[test]
    fn nearest_cell_is_the_containing_cell_inside_and_the_edge_cell_outside() {
        let m = HeightMap::new(Vector2::zeros(), 0.5, 3, 2, vec![0.0; 6]).unwrap();
        for p in [
            Vector2::new(0.2, 0.1),
            Vector2::new(0.9, 0.6),
            Vector2::new(1.2, -0.2),
        ] {
            assert_eq!(Some(m.nearest_cell(&p)), m.cell_of(&p), "{p}");
        }
        assert_eq!(m.nearest_cell(&Vector2::new(-4.0, 0.3)), (0, 1));
        assert_eq!(m.nearest_cell(&Vector2::new(9.0, -9.0)), (2, 0));
        assert_eq!(m.nearest_cell(&Vector2::new(f64::NAN, 9.0)), (0, 1));
    }

    #[test]
    fn boxes_rasterise_to_highest_top_or_ground() {
        let boxes = [
            TerrainBox::from_bounds(0.0, 1.0, 0.0, 1.0, -1.0, 0.0),
            TerrainBox::from_bounds(0.4, 0.6, 0.0, 1.0, 0.0, 0.2),
        ];
        let m =
            HeightMap::from_boxes(&boxes, Vector2::new(0.025, 0.025), 0.05, 30, 20, None).unwrap();
        assert_eq!(m.height_at(&Vector2::new(0.1, 0.5)), Some(0.0));
        assert_eq!(m.height_at(&Vector2::new(0.5, 0.5)), Some(0.2));
        assert_eq!(m.height_at(&Vector2::new(1.3, 0.5)), None);
    }
}
