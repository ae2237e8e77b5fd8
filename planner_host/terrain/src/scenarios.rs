//! Terrain scenarios as boxes: the paper's stepping-stone bars and stairs. Shared by the tests,
//! the benchmark and the simulator world so they all walk on the same ground.

use crate::TerrainBox;

/// Parallel bars across the walking direction x, separated by gaps (the paper's stepping stones:
/// 0.45 m wide, 0.15 m gaps, 0.6 m drop).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteppingBars {
    /// x of the first bar's near edge (m).
    pub x_start_m: f64,
    /// Number of bars.
    pub count: usize,
    /// Bar width along x (m).
    pub bar_width_m: f64,
    /// Gap between bars along x (m).
    pub gap_m: f64,
    /// Lateral extent of the bars (m).
    pub y_min_m: f64,
    /// Lateral extent of the bars (m).
    pub y_max_m: f64,
    /// Height of the bar tops (m).
    pub top_z_m: f64,
    /// Depth of the gaps below the tops (m).
    pub drop_m: f64,
    /// Whether a floor closes the gaps at `top_z_m − drop_m` (else they are bottomless).
    pub with_floor: bool,
}

impl SteppingBars {
    /// The paper's bars: 0.45 m wide, 0.15 m gaps, 0.6 m drop, tops at z = 0, floor present.
    pub fn paper(x_start_m: f64, count: usize, y_min_m: f64, y_max_m: f64) -> Self {
        Self {
            x_start_m,
            count,
            bar_width_m: 0.45,
            gap_m: 0.15,
            y_min_m,
            y_max_m,
            top_z_m: 0.0,
            drop_m: 0.6,
            with_floor: true,
        }
    }

    /// Top face of bar `k` as `(x0, x1, y0, y1)`.
    pub fn bar_rect(&self, k: usize) -> (f64, f64, f64, f64) {
        let x0 = self.x_start_m + k as f64 * (self.bar_width_m + self.gap_m);
        (x0, x0 + self.bar_width_m, self.y_min_m, self.y_max_m)
    }

    /// The bars (and the floor, spanning `floor_xy = (x0, x1, y0, y1)`) as boxes.
    pub fn boxes(&self, floor_xy: (f64, f64, f64, f64)) -> Vec<TerrainBox> {
        let bottom = self.top_z_m - self.drop_m;
        let mut out: Vec<TerrainBox> = (0..self.count)
            .map(|k| {
                let (x0, x1, y0, y1) = self.bar_rect(k);
                TerrainBox::from_bounds(x0, x1, y0, y1, bottom, self.top_z_m)
            })
            .collect();
        if self.with_floor {
            let (x0, x1, y0, y1) = floor_xy;
            out.push(TerrainBox::from_bounds(
                x0,
                x1,
                y0,
                y1,
                bottom - 0.1,
                bottom,
            ));
        }
        out
    }
}

/// A straight staircase climbing along +x: `steps` treads of `tread_m` depth, each `rise_m`
/// higher (`rise_m > 0`; walk towards −x to descend), the first tread's near edge at `x_start_m` and its top at
/// `z0_m + rise_m`, standing on a floor at `z0_m` that spans `floor_xy`.
pub fn stairs(
    x_start_m: f64,
    steps: usize,
    tread_m: f64,
    rise_m: f64,
    (y_min_m, y_max_m): (f64, f64),
    z0_m: f64,
    floor_xy: (f64, f64, f64, f64),
) -> Vec<TerrainBox> {
    let (fx0, fx1, fy0, fy1) = floor_xy;
    let mut out = vec![TerrainBox::from_bounds(
        fx0,
        fx1,
        fy0,
        fy1,
        z0_m - 0.1,
        z0_m,
    )];
    for k in 0..steps {
        let x0 = x_start_m + k as f64 * tread_m;
        let top = z0_m + (k + 1) as f64 * rise_m;
        // The last tread extends to the end of the floor so the climb ends on a landing.
        let x1 = if k + 1 == steps { fx1 } else { x0 + tread_m };
        out.push(TerrainBox::from_bounds(
            x0,
            x1,
            y_min_m,
            y_max_m,
            z0_m.min(top),
            z0_m.max(top),
        ));
    }
    out
}
