//! The file's schema: what serde reads, field by field. `FORMAT.md` is the same reference for
//! people writing files; a test checks that it names every key.
//!
//! Conventions: SI units in the field names (`_m`, `_kg`, `_s`, `_n`, `_rad`), world frame with z
//! up, the team walking towards +x at the start. A range `[a, b]` needs `a < b`. Every table
//! rejects keys it does not know (`deny_unknown_fields`), so a typo is an error, not a default.
//! Optional fields say their default; `Option` fields that stay `None` are resolved by
//! [`crate::Course`] (e.g. the base height of the robot kinds).

use quad_model::RobotKind;
use serde::{Deserialize, Serialize};

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

fn zero() -> f64 {
    0.0
}
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
fn slab_m() -> f64 {
    0.1
}
fn is_slab(v: &f64) -> bool {
    *v == 0.1
}
fn stone_bottom_m() -> f64 {
    -0.6
}
fn is_stone_bottom(v: &f64) -> bool {
    *v == -0.6
}
fn bar_width_m() -> f64 {
    0.45
}
fn is_bar_width(v: &f64) -> bool {
    *v == 0.45
}
fn bar_gap_m() -> f64 {
    0.15
}
fn is_bar_gap(v: &f64) -> bool {
    *v == 0.15
}
fn bar_drop_m() -> f64 {
    0.6
}
fn is_bar_drop(v: &f64) -> bool {
    *v == 0.6
}

/// A whole course file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CourseFile {
    /// Short name of the course (free text, for reports). Required.
    pub name: String,
    /// Simulated time after which a run that has not reached the target fails (s, > 0).
    /// Required.
    pub time_limit_s: f64,
    /// Sensor imperfections of the simulated robots. Default `unitree_like`.
    #[serde(default, skip_serializing_if = "is_default")]
    pub sensors: SensorModel,
    /// The ground. Required, with at least one walkable surface.
    pub terrain: TerrainSpec,
    /// Static collision geometry. Default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSpec>,
    /// The two robots and the rod. Required.
    pub team: TeamSpecFile,
    /// The payload at the rod's middle. Required.
    pub payload: PayloadSpecFile,
    /// Random force on the payload. Default none.
    #[serde(default, skip_serializing_if = "is_default")]
    pub disturbance: DisturbanceSpec,
    /// Where the team goes. Required.
    pub target: TargetSpec,
    /// Controller settings this course changes. Default: none changed.
    #[serde(default, skip_serializing_if = "is_default")]
    pub controller: ControllerOverrides,
}

/// Sensor imperfections ([`sim::SensorSpec`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorModel {
    /// [`sim::SensorSpec::unitree_like`]: encoder, IMU and foot-force noise and 2 ticks of
    /// latency of the order of a Unitree robot's.
    #[default]
    UnitreeLike,
    /// Exact, current readings.
    Ideal,
}

/// The ground: walkable surfaces (floors, stones, bar rows, slopes, stairs, or a height map) and
/// surfaces that are not walkable (pits, the ground plane).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainSpec {
    /// MuJoCo's infinite plane at z = 0 under everything. It is never a walkable surface for the
    /// planners (a foot there is a foot in a gap): give a floor for ground to walk on. Default
    /// false.
    #[serde(default, skip_serializing_if = "is_default")]
    pub ground_plane: bool,
    /// Walkable slabs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub floors: Vec<FloorSpec>,
    /// Walkable stepping stones, as boxes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stones: Vec<StoneSpec>,
    /// Rows of walkable bars across x, separated by gaps (the paper's stepping stones).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bar_rows: Vec<BarRowSpec>,
    /// Walkable slopes along x.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub slopes: Vec<SlopeSpec>,
    /// Walkable staircases along x.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stairs: Vec<StairsSpec>,
    /// Slabs that are NOT walkable: the bottom of the gaps, where a robot lands when it misses.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pits: Vec<FloorSpec>,
    /// A walkable height grid; excludes floors, stones, bar rows, slopes and stairs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_map: Option<HeightMapSpec>,
}

/// A horizontal slab whose top is walkable (or, in `pits`, not).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorSpec {
    /// Extent along x, `[x0, x1]` (m). Required.
    pub x_m: [f64; 2],
    /// Extent along y, `[y0, y1]` (m). Required.
    pub y_m: [f64; 2],
    /// Height of the top face (m). Default 0.
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub top_z_m: f64,
    /// Thickness below the top face (m, > 0). Default 0.1.
    #[serde(default = "slab_m", skip_serializing_if = "is_slab")]
    pub thickness_m: f64,
}

/// A stepping stone: a box whose top is walkable.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoneSpec {
    /// Extent along x, `[x0, x1]` (m). Required.
    pub x_m: [f64; 2],
    /// Extent along y, `[y0, y1]` (m). Required.
    pub y_m: [f64; 2],
    /// Height of the top face (m). Default 0.
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub top_z_m: f64,
    /// Height of the bottom face (m, below `top_z_m`). Default −0.6 (the paper's 0.6 m gaps).
    #[serde(default = "stone_bottom_m", skip_serializing_if = "is_stone_bottom")]
    pub bottom_z_m: f64,
}

/// `count` bars across the walking direction x, the first one's near edge at `x_start_m`, each
/// `width_m` deep along x, `gap_m` apart ([`terrain::scenarios::SteppingBars`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BarRowSpec {
    /// x of the first bar's near edge (m). Required.
    pub x_start_m: f64,
    /// Number of bars (≥ 1). Required.
    pub count: usize,
    /// Depth of each bar along x (m, > 0). Default 0.45 (the paper's).
    #[serde(default = "bar_width_m", skip_serializing_if = "is_bar_width")]
    pub width_m: f64,
    /// Gap between neighbouring bars along x (m, ≥ 0). Default 0.15 (the paper's).
    #[serde(default = "bar_gap_m", skip_serializing_if = "is_bar_gap")]
    pub gap_m: f64,
    /// Extent along y, `[y0, y1]` (m). Required.
    pub y_m: [f64; 2],
    /// Height of the bar tops (m). Default 0.
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub top_z_m: f64,
    /// Depth of the bars below their tops (m, > 0). Default 0.6 (the paper's).
    #[serde(default = "bar_drop_m", skip_serializing_if = "is_bar_drop")]
    pub drop_m: f64,
}

/// A plane rising (or falling) along x: top face at `z_m[0]` over `x = x_m[0]` and `z_m[1]` over
/// `x = x_m[1]`, `thickness_m` thick under it ([`sim::Ramp`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlopeSpec {
    /// Extent along x, `[x0, x1]` (m). Required.
    pub x_m: [f64; 2],
    /// Extent along y, `[y0, y1]` (m). Required.
    pub y_m: [f64; 2],
    /// Heights of the top face at `x0` and at `x1` (m). Required; the slope must stay under
    /// 45°.
    pub z_m: [f64; 2],
    /// Slab thickness along the face's normal (m, > 0). Default 0.1.
    #[serde(default = "slab_m", skip_serializing_if = "is_slab")]
    pub thickness_m: f64,
}

/// A straight staircase along +x: `steps` treads of `tread_m`, the k-th (from 0) with its top at
/// `base_z_m + (k + 1)·rise_m`, the first one's near edge at `x_start_m`. A negative rise goes
/// down. Each tread is a box reaching 0.1 m below the lower of `base_z_m` and its top.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StairsSpec {
    /// x of the first tread's near edge (m). Required.
    pub x_start_m: f64,
    /// Number of treads (≥ 1). Required.
    pub steps: usize,
    /// Depth of each tread along x (m, > 0). Required.
    pub tread_m: f64,
    /// Height from one tread to the next (m, non-zero). Required.
    pub rise_m: f64,
    /// Extent along y, `[y0, y1]` (m). Required.
    pub y_m: [f64; 2],
    /// Height of the floor the stairs start from (m). Default 0.
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub base_z_m: f64,
}

/// A regular height grid ([`terrain::HeightMap`]): cell `(ix, iy)` is centred at
/// `origin_m + resolution_m·(ix, iy)` and has height `heights_m[iy·nx + ix]` (rows along y). In
/// the simulator every cell is a box of its height.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightMapSpec {
    /// World x-y of the centre of cell (0, 0) (m). Required.
    pub origin_m: [f64; 2],
    /// Cell size (m, > 0). Required.
    pub resolution_m: f64,
    /// Cells along x (≥ 2). Required.
    pub nx: usize,
    /// Cells along y (≥ 2). Required.
    pub ny: usize,
    /// `nx·ny` finite heights (m), row-major with rows along y. Required.
    pub heights_m: Vec<f64>,
    /// Bottom of the cells' boxes in the simulator (m, below every height). Default: 0.1 below
    /// the lowest height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bottom_z_m: Option<f64>,
}

/// Shape of an obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// Axis-aligned box from `min_m` to `max_m`.
    Box,
    /// Sphere of `radius_m` about `center_m`.
    Sphere,
    /// Capsule of `radius_m` about the segment `from_m`–`to_m`.
    Bar,
}

/// How an obstacle is held: checked against the terrain under it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mount {
    /// Its lowest point is at or below the surface under its centre: it stands on the ground
    /// (a block, a wall, a post).
    Standing,
    /// Its lowest point is above the surface under its centre: there is room beneath it (a low
    /// wall to pass under, a hanging box).
    Hanging,
}

/// One obstacle ([`global_mpc::Obstacle`]). Which size fields are required depends on `shape`;
/// the others must be absent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Label for reports (free text). Default empty.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// `box`, `sphere` or `bar`. Required.
    pub shape: Shape,
    /// `standing` or `hanging`. Required.
    pub mount: Mount,
    /// Box: lower corner (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_m: Option<[f64; 3]>,
    /// Box: upper corner (m), above `min_m` on every axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_m: Option<[f64; 3]>,
    /// Sphere: centre (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_m: Option<[f64; 3]>,
    /// Bar: first end of the axis (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_m: Option<[f64; 3]>,
    /// Bar: second end of the axis (m), not equal to `from_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_m: Option<[f64; 3]>,
    /// Sphere and bar: radius (m, > 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
}

/// The two robots, the rod joining them and where they start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeamSpecFile {
    /// Robot 0 (on the rod's +y end) and robot 1 (−y end): `a1`, `go1` or `aliengo`. Required.
    pub robots: [RobotKind; 2],
    /// Rod midpoint's x-y at the start (m); the team faces +x with the rod along y, standing on
    /// the walkable surface there at the controllers' base height. Default `[0, 0]`.
    #[serde(default, skip_serializing_if = "is_default")]
    pub start_xy_m: [f64; 2],
    /// The rod. Required.
    pub rod: RodSpecFile,
}

/// The rod: rigid, uniform, two rotational joints at each end.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodSpecFile {
    /// Distance between the two attachment points (m, > 0). Required.
    pub length_m: f64,
    /// Mass (kg, > 0). Required.
    pub mass_kg: f64,
    /// Collision radius (m, > 0). Default 0.02.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// `c_i`: offset from rod end i to robot i's base (m, world-aligned, the paper's
    /// `p_r,i = p_b + R·[0, ±l/2, 0] + c_i`). Default: each rod end on top of its robot's trunk,
    /// `[0, 0, −trunk half height]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attachment_offsets_m: Option<[[f64; 3]; 2]>,
}

/// The payload: a box hung at the rod's middle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpecFile {
    /// True mass, what the physics uses (kg, > 0). Required.
    pub mass_kg: f64,
    /// Box half extents (m, > 0). Default `[0.1, 0.1, 0.05]` (the paper's 10 kg box).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_extents_m: Option<[f64; 3]>,
    /// Its centre's distance below the rod axis (m). Default 0.08.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drop_m: Option<f64>,
    /// True principal moments of inertia about its centre, along x, y, z (kg·m², > 0). Default:
    /// a uniform solid box of `mass_kg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kgm2: Option<[f64; 3]>,
    /// What the controllers are told. Default: the truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assumed: Option<AssumedPayload>,
}

/// The payload the controllers model (they adapt to the difference).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssumedPayload {
    /// Assumed mass (kg, > 0). Required in this table.
    pub mass_kg: f64,
    /// Assumed principal moments of inertia about its centre (kg·m², > 0). Default: the true
    /// inertia scaled by `mass_kg / true mass`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kgm2: Option<[f64; 3]>,
}

/// Random force on the payload: every `period_s` a new force, each world component uniform in
/// its range, held in between.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Symmetric bound: every component in `[−force_n, force_n]` (N, ≥ 0). Default 0. Excludes
    /// `min_n`/`max_n`.
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub force_n: f64,
    /// Per-axis lower bounds (N); with `max_n`, instead of `force_n`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_n: Option<[f64; 3]>,
    /// Per-axis upper bounds (N), each ≥ the lower one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_n: Option<[f64; 3]>,
    /// A new force every this many seconds (s, > 0). Default 0.5.
    #[serde(default = "half_second", skip_serializing_if = "is_half_second")]
    pub period_s: f64,
    /// Seed of the force stream and of the sensor noise. Default 0.
    #[serde(default, skip_serializing_if = "is_default")]
    pub seed: u64,
}

fn half_second() -> f64 {
    0.5
}
fn is_half_second(v: &f64) -> bool {
    *v == 0.5
}

impl Default for DisturbanceSpec {
    fn default() -> Self {
        DisturbanceSpec {
            force_n: 0.0,
            min_n: None,
            max_n: None,
            period_s: half_second(),
            seed: 0,
        }
    }
}

/// Where the team goes: through the waypoints in order, then to the goal. Positions are the rod
/// midpoint's x-y.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Final x-y of the rod midpoint (m). Required.
    pub goal_xy_m: [f64; 2],
    /// Final heading of the team (rad, 0 = facing +x). Default 0.
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub goal_yaw_rad: f64,
    /// Intermediate x-y points passed in order before the goal (m). Default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub waypoints_xy_m: Vec<[f64; 2]>,
    /// The goal is reached within this distance (m, > 0). Default 0.2.
    #[serde(
        default = "goal_tolerance_m",
        skip_serializing_if = "is_goal_tolerance"
    )]
    pub tolerance_m: f64,
}

fn goal_tolerance_m() -> f64 {
    0.2
}
fn is_goal_tolerance(v: &f64) -> bool {
    *v == 0.2
}

/// The controller settings a course may change: a small explicit set.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerOverrides {
    /// Nominal base height above the walking surface (m, > 0). Default: the robot kinds' walking
    /// height (A1 and Go1 0.28, Aliengo 0.35; the lower of the two robots'); on terrain with a
    /// riser of 0.05 m or more between walkable surfaces, the mean of their stair heights (A1
    /// 0.30, Go1 0.32, Aliengo 0.40).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_height_m: Option<f64>,
    /// The payload's top speed along its route (m/s, > 0). Default 0.3 (the global MPC's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walking_speed_mps: Option<f64>,
    /// Footholds keep this far inside the edges of every walkable surface (m, ≥ 0). Default
    /// 0.08 (the walking loop's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foothold_margin_m: Option<f64>,
}
