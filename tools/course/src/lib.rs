//! Course files: one TOML file describes an experiment (terrain, obstacles, the team, the
//! payload, the disturbance, the target, the time limit and a few controller settings), and
//! everything a run needs is derived from it, so the simulated world, the planners' terrain and
//! the global MPC's obstacles cannot disagree.
//!
//! ```no_run
//! let course = course::load("tools/course/scenarios/a_paper_obstacle_course.toml")?;
//! let scenario = course.scenario(); // the MuJoCo world: sim::World::new(scenario)
//! let terrain = course.planner_terrain(); // walkable surfaces; gaps are no region
//! let regions = terrain.safe_regions(course.foothold_margin_m());
//! let obstacles = course.obstacles(); // global_mpc::Obstacle, as in the world
//! # Ok::<(), course::CourseError>(())
//! ```
//!
//! Why this shape:
//! - Loading is all or nothing ([`load`]): the schema is read with serde (every table
//!   `deny_unknown_fields`), then every value is checked once ([`Course`] exists only when the
//!   whole file is valid). An error names the field path and line ([`CourseError`]): schema
//!   errors get the path from `serde_path_to_error` and the line from toml's span; semantic
//!   errors look the path up in toml's spanned document.
//! - The file describes surfaces as a person would (floors, stones, bar rows, slopes, stairs, a
//!   height grid; pits that are not walkable); the derived types are the consumers' own
//!   ([`sim::Scenario`], [`terrain::TerrainBox`], [`terrain::SafeRegions`],
//!   [`global_mpc::Obstacle`], [`global_mpc::TeamGeometry`]), built in one place each.
//!
//! The reference of every field, with units and defaults, is `FORMAT.md` next to this crate
//! (and the docs of [`mod@format`]).
#![warn(missing_docs)]

mod error;
pub mod format;
mod validate;

use error::Spans;
pub use error::{CourseError, ErrorKind};
pub use format::CourseFile;
use format::{Mount, ObstacleSpec, SensorModel, Shape};
use global_mpc::{Obstacle, PayloadInertia, TeamGeometry};
use nalgebra::{Matrix3, Vector2, Vector3};
use std::path::Path;
use terrain::{
    ConvexRegion, HeightMap, SafeRegions, SegmentationSettings, TerrainBox, TerrainError,
};

/// Reads, parses and checks a course file.
pub fn load(path: impl AsRef<Path>) -> Result<Course, CourseError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CourseError {
        kind: ErrorKind::Io,
        file: file.clone(),
        field: String::new(),
        line: None,
        reason: e.to_string(),
    })?;
    Course::from_toml(&text, &file)
}

/// A valid course: every value checked, every default resolved on request.
#[derive(Clone, Debug, PartialEq)]
pub struct Course {
    spec: CourseFile,
}

/// Default rod collision radius (m), the simulator's paper rod.
const ROD_RADIUS_M: f64 = sim::RodSpec::PAPER.radius_m;
/// Default foothold margin (m), the walking loop's region margin.
const FOOTHOLD_MARGIN_M: f64 = 0.08;

impl Course {
    /// Parses and checks `text`; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Course, CourseError> {
        let spans = Spans::new(text);
        let de = toml::de::Deserializer::parse(text).map_err(|e| {
            let line = e.span().map(|s| spans.line_of(s.start));
            CourseError {
                kind: ErrorKind::Syntax,
                file: file.to_string(),
                field: String::new(),
                line,
                reason: e.message().to_string(),
            }
        })?;
        let spec: CourseFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            CourseError {
                kind: ErrorKind::Schema,
                file: file.to_string(),
                field: if field == "." { String::new() } else { field },
                line: inner.span().map(|s| spans.line_of(s.start)),
                reason: inner.message().to_string(),
            }
        })?;
        let course = Course { spec };
        validate::check(&course).map_err(|(path, reason)| CourseError {
            kind: ErrorKind::Invalid,
            file: file.to_string(),
            line: spans.line(&path),
            field: path.to_string(),
            reason,
        })?;
        Ok(course)
    }

    /// The file as read (defaults not yet resolved).
    pub fn spec(&self) -> &CourseFile {
        &self.spec
    }

    /// The file as TOML text (defaults left out); loads back to an equal course.
    pub fn to_toml(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(&self.spec)
    }

    /// Simulated time limit (s).
    pub fn time_limit_s(&self) -> f64 {
        self.spec.time_limit_s
    }

    /// The robots' kinds, robot 0 (rod's +y end) first.
    pub fn robot_kinds(&self) -> [sim::RobotKind; 2] {
        self.spec.team.robots
    }

    /// Nominal base height above the walking surface (m): the override, else the lower of the
    /// two kinds' walking heights; on terrain with steps (a riser of [`STEP_RISER_M`] or more
    /// between walkable surfaces) the mean of their stair walking heights
    /// (`local_mpc::planner::PlannerSettings::stair_base_height_m`).
    ///
    /// Why the mean on steps: down course (e)'s stairs an A1 and a Go1 fell at 0.30 m (the A1's
    /// stair height, a Go1 calf on an edge) and reached the goal at 0.31 and 0.32 m.
    pub fn base_height_m(&self) -> f64 {
        use local_mpc::planner::PlannerSettings;
        self.spec.controller.base_height_m.unwrap_or_else(|| {
            let kinds = self.robot_kinds();
            if self.largest_riser_m() >= STEP_RISER_M {
                kinds
                    .iter()
                    .map(|&k| PlannerSettings::stair_base_height_m(k))
                    .sum::<f64>()
                    / kinds.len() as f64
            } else {
                kinds
                    .iter()
                    .map(|&k| PlannerSettings::unitree_trot_for(k).base_height_m)
                    .fold(f64::INFINITY, f64::min)
            }
        })
    }

    /// The tallest riser between the course's walkable surfaces (m; 0 on a height map, whose
    /// surfaces come from segmentation).
    pub fn largest_riser_m(&self) -> f64 {
        let terrain = self.planner_terrain();
        if terrain.height_map.is_some() {
            return 0.0;
        }
        terrain
            .surfaces()
            .map_or(0.0, |surfaces| terrain::largest_riser_m(&surfaces))
    }

    /// The payload's top speed along its route (m/s).
    pub fn walking_speed_mps(&self) -> f64 {
        self.spec
            .controller
            .walking_speed_mps
            .unwrap_or(global_mpc::ReferenceSettings::default().max_speed_mps)
    }

    /// How far inside every walkable edge footholds stay (m).
    pub fn foothold_margin_m(&self) -> f64 {
        self.spec
            .controller
            .foothold_margin_m
            .unwrap_or(FOOTHOLD_MARGIN_M)
    }

    /// Goal x-y of the rod midpoint (m) and heading (rad).
    pub fn goal(&self) -> global_mpc::Target {
        let g = self.spec.target.goal_xy_m;
        global_mpc::Target {
            position_xy: Vector2::new(g[0], g[1]),
            yaw_rad: self.spec.target.goal_yaw_rad,
        }
    }

    /// The route: the waypoints, then the goal (rod midpoint x-y, m).
    pub fn route_xy_m(&self) -> Vec<[f64; 2]> {
        let t = &self.spec.target;
        let mut out = t.waypoints_xy_m.clone();
        out.push(t.goal_xy_m);
        out
    }

    /// Rod collision radius (m).
    pub fn rod_radius_m(&self) -> f64 {
        self.spec.team.rod.radius_m.unwrap_or(ROD_RADIUS_M)
    }

    /// `c_i` of both robots (m, world-aligned): the file's, or the rod ends on top of the trunks.
    pub fn attachment_offsets_m(&self) -> [[f64; 3]; 2] {
        self.spec.team.rod.attachment_offsets_m.unwrap_or_else(|| {
            self.robot_kinds().map(|k| {
                let h = sim::robot::trunk_half_height(sim::robot::description(k));
                [0.0, 0.0, -h]
            })
        })
    }

    /// The global MPC's team geometry (rod length and `c_i`).
    pub fn team_geometry(&self) -> TeamGeometry {
        let c = self.attachment_offsets_m();
        TeamGeometry {
            rod_length_m: self.spec.team.rod.length_m,
            base_offset: c.map(Vector3::from),
        }
    }

    /// The true payload as the simulator builds it.
    pub fn payload(&self) -> sim::PayloadSpec {
        let p = &self.spec.payload;
        sim::PayloadSpec {
            mass_kg: p.mass_kg,
            half_extents: p
                .half_extents_m
                .unwrap_or(sim::PayloadSpec::PAPER.half_extents),
            drop_m: p.drop_m.unwrap_or(sim::PayloadSpec::PAPER.drop_m),
            inertia_kgm2: p.inertia_kgm2,
        }
    }

    /// The payload mass the controllers are told (kg).
    pub fn assumed_payload_mass_kg(&self) -> f64 {
        let p = &self.spec.payload;
        p.assumed.map(|a| a.mass_kg).unwrap_or(p.mass_kg)
    }

    /// The payload's principal inertia the controllers are told (kg·m², about its centre).
    pub fn assumed_payload_inertia_kgm2(&self) -> [f64; 3] {
        let truth = self.payload();
        let scale = self.assumed_payload_mass_kg() / truth.mass_kg;
        self.spec
            .payload
            .assumed
            .and_then(|a| a.inertia_kgm2)
            .unwrap_or(truth.principal_inertia_kgm2().map(|i| i * scale))
    }

    /// What the global MPC models: assumed payload plus the rod, about the rod's middle (the
    /// payload frame), the payload's own inertia moved by its drop below the rod axis.
    pub fn assumed_team_inertia(&self) -> PayloadInertia {
        let rod = &self.spec.team.rod;
        let m = self.assumed_payload_mass_kg();
        let d = self.payload().drop_m;
        let [ix, iy, iz] = self.assumed_payload_inertia_kgm2();
        let i_rod = rod.mass_kg * rod.length_m * rod.length_m / 12.0;
        // Parallel axis: the payload's centre is d below the frame origin (about x and y).
        let inertia = Matrix3::from_diagonal(&Vector3::new(
            ix + m * d * d + i_rod,
            iy + m * d * d,
            iz + i_rod,
        ));
        PayloadInertia {
            mass_kg: m + rod.mass_kg,
            inertia,
        }
    }

    /// The obstacles, in file order, as the global MPC and the simulator take them.
    pub fn obstacles(&self) -> Vec<Obstacle> {
        self.spec.obstacles.iter().map(obstacle_of).collect()
    }

    /// Walkable boxes: floors, stones, bar rows, stair treads, in that order, then the height
    /// map's cells (one box per cell) for the simulator.
    fn walkable_boxes(&self) -> Vec<TerrainBox> {
        let t = &self.spec.terrain;
        let mut out = Vec::new();
        for f in &t.floors {
            out.push(floor_box(f));
        }
        for s in &t.stones {
            out.push(TerrainBox::from_bounds(
                s.x_m[0],
                s.x_m[1],
                s.y_m[0],
                s.y_m[1],
                s.bottom_z_m,
                s.top_z_m,
            ));
        }
        for r in &t.bar_rows {
            let bars = terrain::scenarios::SteppingBars {
                x_start_m: r.x_start_m,
                count: r.count,
                bar_width_m: r.width_m,
                gap_m: r.gap_m,
                y_min_m: r.y_m[0],
                y_max_m: r.y_m[1],
                top_z_m: r.top_z_m,
                drop_m: r.drop_m,
                with_floor: false,
            };
            out.extend(bars.boxes((0.0, 0.0, 0.0, 0.0)));
        }
        for s in &t.stairs {
            for k in 0..s.steps {
                let x0 = s.x_start_m + k as f64 * s.tread_m;
                let top = s.base_z_m + (k + 1) as f64 * s.rise_m;
                out.push(TerrainBox::from_bounds(
                    x0,
                    x0 + s.tread_m,
                    s.y_m[0],
                    s.y_m[1],
                    s.base_z_m.min(top) - 0.1,
                    top,
                ));
            }
        }
        out
    }

    /// The height map's cells as boxes (the simulator's version of the grid).
    fn height_map_boxes(&self) -> Vec<TerrainBox> {
        let Some(h) = &self.spec.terrain.height_map else {
            return Vec::new();
        };
        let lowest = h.heights_m.iter().copied().fold(f64::INFINITY, f64::min);
        let bottom = h.bottom_z_m.unwrap_or(lowest - 0.1);
        let r = h.resolution_m;
        let mut out = Vec::with_capacity(h.nx * h.ny);
        for iy in 0..h.ny {
            for ix in 0..h.nx {
                let (x, y) = (h.origin_m[0] + r * ix as f64, h.origin_m[1] + r * iy as f64);
                out.push(TerrainBox::from_bounds(
                    x - r / 2.0,
                    x + r / 2.0,
                    y - r / 2.0,
                    y + r / 2.0,
                    bottom,
                    h.heights_m[iy * h.nx + ix],
                ));
            }
        }
        out
    }

    /// The slopes as the simulator's ramps.
    pub fn ramps(&self) -> Vec<sim::Ramp> {
        self.spec
            .terrain
            .slopes
            .iter()
            .map(|s| sim::Ramp {
                x_m: s.x_m,
                y_m: s.y_m,
                z_m: s.z_m,
                thickness_m: s.thickness_m,
            })
            .collect()
    }

    /// The height map, if the terrain is one.
    pub fn height_map(&self) -> Option<HeightMap> {
        let h = self.spec.terrain.height_map.as_ref()?;
        HeightMap::new(
            Vector2::from(h.origin_m),
            h.resolution_m,
            h.nx,
            h.ny,
            h.heights_m.clone(),
        )
        .ok()
    }

    /// The walkable terrain the planners segment: no pits, no ground plane, so every gap is no
    /// region.
    pub fn planner_terrain(&self) -> PlannerTerrain {
        let [x, y] = self.spec.team.start_xy_m;
        let mut terrain = PlannerTerrain {
            boxes: self.walkable_boxes(),
            slopes: self.ramps().iter().filter_map(slope_surface).collect(),
            height_map: self.height_map(),
            start_m: Vector3::new(x, y, 0.0),
        };
        // Where the team stands: the surface under the rod midpoint.
        terrain.start_m.z = terrain.height_at([x, y]).unwrap_or(0.0);
        terrain
    }

    /// Height of the highest walkable surface over `xy` (m), `None` over a gap or off the map.
    pub fn walkable_height_at(&self, xy: [f64; 2]) -> Option<f64> {
        self.planner_terrain().height_at(xy)
    }

    /// Robot `i`'s base position at the start (m): standing at the base height over the surface
    /// under the rod midpoint, both rod ends level.
    pub fn start_base_positions(&self) -> [[f64; 3]; 2] {
        let [x, y] = self.spec.team.start_xy_m;
        let ground = self.walkable_height_at([x, y]).unwrap_or(0.0);
        let c = self.attachment_offsets_m();
        let l = self.spec.team.rod.length_m;
        // Robot 0's base at the base height; the rod ends at the same height.
        let rod_z = ground + self.base_height_m() - c[0][2];
        [
            [x + c[0][0], y + l / 2.0 + c[0][1], rod_z + c[0][2]],
            [x + c[1][0], y - l / 2.0 + c[1][1], rod_z + c[1][2]],
        ]
    }

    /// The simulator's world.
    pub fn scenario(&self) -> sim::Scenario {
        let kinds = self.robot_kinds();
        let spec = &self.spec;
        let rod = sim::RodSpec {
            length_m: spec.team.rod.length_m,
            mass_kg: spec.team.rod.mass_kg,
            radius_m: self.rod_radius_m(),
        };
        let d = &spec.disturbance;
        let force = match (d.min_n, d.max_n) {
            (Some(min_n), Some(max_n)) => sim::ForceSpec {
                min_n,
                max_n,
                resample_period_s: d.period_s,
            },
            _ => sim::ForceSpec::symmetric(d.force_n, d.period_s),
        };
        let team = sim::TeamSpec {
            rod,
            payload: self.payload(),
            force,
        };
        let mut scn = sim::Scenario::team(kinds, self.base_height_m(), team);
        let bases = self.start_base_positions();
        let c = self.attachment_offsets_m();
        let ground = self.walkable_height_at(spec.team.start_xy_m).unwrap_or(0.0);
        for (i, robot) in scn.robots.iter_mut().enumerate() {
            // Joint angles of a stance at this robot's height above the ground under it.
            let mut standing =
                sim::robot::standing_spec(kinds[i], [0.0, 0.0, bases[i][2] - ground]);
            standing.base_position = bases[i];
            standing.rod_anchor_in_base = c[i].map(|v| -v);
            *robot = standing;
        }
        scn.ground_plane = spec.terrain.ground_plane;
        let mut boxes = self.walkable_boxes();
        boxes.extend(self.height_map_boxes());
        boxes.extend(spec.terrain.pits.iter().map(floor_box));
        scn.terrain = boxes;
        scn.ramps = self.ramps();
        scn.obstacles = self.obstacles();
        scn.sensors = match spec.sensors {
            SensorModel::UnitreeLike => sim::SensorSpec::unitree_like(),
            SensorModel::Ideal => sim::SensorSpec::default(),
        };
        scn.seed = d.seed;
        scn
    }
}

impl Course {
    /// The closed-loop run of this course: the world, each robot's walking settings (the team
    /// trot of the lower robot's kind at the course's base height and foothold margin, on its
    /// estimator, adaptation on), and the global MPC with the course's obstacles, the assumed
    /// payload, the team geometry and the route to the goal.
    ///
    /// Refused (naming the field) when the walking loop cannot run the course yet: a height map
    /// (the walking loop's terrain receiver registers boxes and slopes).
    pub fn team_run(&self) -> Result<sim::walk::TeamCourseConfig, CourseError> {
        let terrain = self.planner_terrain();
        if terrain.height_map.is_some() {
            return Err(CourseError {
                kind: ErrorKind::Invalid,
                file: String::new(),
                field: "terrain.height_map".to_string(),
                line: None,
                reason: "the walking loop does not walk on height maps yet".to_string(),
            });
        }
        let kinds = self.robot_kinds();
        // The smaller robot's trot when the kinds differ (an A1 and a Go1 walk the same one).
        let kind = if kinds[0] == sim::RobotKind::Aliengo {
            kinds[1]
        } else {
            kinds[0]
        };
        let mut walk = sim::walk::WalkConfig::team_member(kind, Vec::new(), self.time_limit_s());
        walk.terrain = sim::walk::WalkTerrain::Surfaces {
            boxes: terrain.boxes.into(),
            slopes: terrain.slopes.into(),
        };
        walk.base_height_m = self.base_height_m();
        walk.mpc.nominal_base_height_m = walk.base_height_m;
        walk.region_margin_m = self.foothold_margin_m();
        let scenario = self.scenario();
        walk.sensors = scenario.sensors;
        walk.seed = scenario.seed;
        let geometry = self.team_geometry();
        let mut settings = global_mpc::GlobalMpcSettings::default();
        // The payload frame is the rod's midpoint, `−c_i` above the bases.
        settings.reference.nominal_height_m = self.base_height_m() - geometry.base_offset[0].z;
        settings.reference.max_speed_mps = self.walking_speed_mps();
        // How low the team may crouch under an obstacle: 60 % of its walking height (a Go1 at
        // 0.17 m, an Aliengo at 0.21 m), where its legs still reach footholds at a trot.
        settings.robot_height_min_m = ROBOT_HEIGHT_MIN_FRACTION * self.base_height_m();
        settings.robot_spheres = self.robot_collision_spheres();
        settings.payload_spheres = self.payload_collision_spheres();
        settings.rod_radius_m = self.rod_radius_m();
        let target = &self.spec.target;
        Ok(sim::walk::TeamCourseConfig {
            walk,
            scenario,
            payload_assumed_kg: self.assumed_payload_mass_kg(),
            global: sim::walk::GlobalPlanning {
                settings,
                inertia: self.assumed_team_inertia(),
                geometry,
                obstacles: self.obstacles(),
                route_xy_m: self.route_xy_m(),
                goal_yaw_rad: target.goal_yaw_rad,
                goal_tolerance_m: target.tolerance_m,
                waypoint_radius_m: WAYPOINT_RADIUS_M,
                period_ticks: GLOBAL_MPC_PERIOD_TICKS,
                settle_s: SETTLE_S,
            },
        })
    }
}

impl Course {
    /// Each robot's collision spheres for the global MPC: a grid of cells of at most
    /// [`ROBOT_SPHERE_CELL_M`] over the body box of the larger of the two robots (trunk and
    /// standing feet, [`sim::robot::body_box`]), each cell in the sphere of its half-diagonal.
    /// The union holds the box grown by [`ROBOT_TRACKING_MARGIN_M`], for what a walking trunk
    /// strays from its plan.
    ///
    /// Why a grid rather than a few spheres along the body: a sphere is as tall as it is wide, so
    /// two spheres over an A1 reach 0.19 m above its base where the trunk reaches 0.06 m; under
    /// a box hanging 0.30 m up the team would have to crouch to 0.11 m. In 0.13 m cells it
    /// reaches 0.09 m.
    pub fn robot_collision_spheres(&self) -> Vec<global_mpc::BodySphere> {
        let h = self.base_height_m();
        let size = self
            .robot_kinds()
            .map(|k| sim::robot::body_box(k, h))
            .into_iter()
            .reduce(|a, b| core::array::from_fn(|i| a[i].max(b[i])))
            .unwrap_or([0.0; 3]);
        let counts = size.map(|s| (s / ROBOT_SPHERE_CELL_M).ceil().max(1.0) as usize);
        global_mpc::BodySphere::covering_box_grid(
            size,
            ROBOT_TRACKING_MARGIN_M,
            [counts[0], counts[1], 1],
        )
    }

    /// The payload's collision spheres for the global MPC: a grid of cells of at most
    /// [`PAYLOAD_SPHERE_CELL_M`] over its box, which hangs its drop below the rod's midpoint (the
    /// payload frame's origin), as in the world.
    pub fn payload_collision_spheres(&self) -> Vec<global_mpc::BodySphere> {
        let payload = self.payload();
        let size = payload.half_extents.map(|h| 2.0 * h);
        let counts = size.map(|s| (s / PAYLOAD_SPHERE_CELL_M).ceil().max(1.0) as usize);
        let mut spheres = global_mpc::BodySphere::covering_box_grid(size, 0.0, counts);
        for s in &mut spheres {
            s.offset_m.z -= payload.drop_m;
        }
        spheres
    }
}

/// Largest cell of the grid of a robot's collision spheres, along its length and width (m).
pub const ROBOT_SPHERE_CELL_M: f64 = 0.13;

/// How far each robot's collision spheres reach beyond its body box (m): what a walking robot's
/// trunk strays from the plan's (the trot's bounce, its pitch and roll, the tracking error).
pub const ROBOT_TRACKING_MARGIN_M: f64 = 0.01;

/// Largest cell of the grid of the payload's collision spheres (m).
pub const PAYLOAD_SPHERE_CELL_M: f64 = 0.1;

/// The riser (m) from which a course's terrain counts as having steps, and its robots walk at
/// their stair heights ([`Course::base_height_m`]): the foot's own clearance over an edge.
pub const STEP_RISER_M: f64 = 0.05;

/// The global MPC's lowest robot base height, as a fraction of the walking height.
pub const ROBOT_HEIGHT_MIN_FRACTION: f64 = 0.6;

/// A waypoint counts as passed within this distance of the rod midpoint (m).
const WAYPOINT_RADIUS_M: f64 = 0.3;
/// The global MPC's period in control ticks: 100 Hz at 800 Hz.
const GLOBAL_MPC_PERIOD_TICKS: u64 = 8;
/// How long the team stands within the goal tolerance before a run ends (s).
const SETTLE_S: f64 = 1.0;

/// The walkable terrain of a course as the planners take it.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerTerrain {
    /// Walkable boxes (their top faces are the surfaces).
    pub boxes: Vec<TerrainBox>,
    /// Sloped surfaces (whole top faces, not yet shrunk).
    pub slopes: Vec<ConvexRegion>,
    /// A height grid (then `boxes` and `slopes` are empty).
    pub height_map: Option<HeightMap>,
    /// Where the team starts, on the surface under the rod midpoint (m): a height map's regions
    /// are those reachable from here.
    pub start_m: Vector3<f64>,
}

impl PlannerTerrain {
    /// The safe regions, every surface shrunk by `margin_m`: a height map is segmented with the
    /// default settings at that margin and only the regions a Unitree robot can walk to from the
    /// start are kept (a map also holds gap floors and obstacle tops,
    /// [`SafeRegions::retain_reachable`]); boxes give their uncovered top faces (the file names
    /// its walkable surfaces, pits and obstacles are none of them); slopes their faces.
    pub fn safe_regions(&self, margin_m: f64) -> Result<SafeRegions, TerrainError> {
        if let Some(map) = &self.height_map {
            let settings = SegmentationSettings {
                margin_m,
                ..SegmentationSettings::default()
            };
            let mut regions = SafeRegions::from_height_map(map, &settings)?;
            regions.retain_reachable(&self.start_m, &terrain::StepLimits::UNITREE);
            return Ok(regions);
        }
        if self.slopes.is_empty() {
            return SafeRegions::from_boxes(&self.boxes, margin_m);
        }
        SafeRegions::from_polygons(self.surfaces()?, margin_m)
    }

    /// The walkable surfaces of boxes and slopes, not shrunk: the boxes' uncovered top faces and
    /// the slopes' faces (none for a height map).
    pub fn surfaces(&self) -> Result<Vec<ConvexRegion>, TerrainError> {
        let mut surfaces = SafeRegions::from_boxes(&self.boxes, 0.0)?
            .regions()
            .to_vec();
        surfaces.extend(self.slopes.iter().cloned());
        Ok(surfaces)
    }

    /// Height of the highest walkable surface over `xy` (m), `None` where there is none.
    pub fn height_at(&self, xy: [f64; 2]) -> Option<f64> {
        let p = Vector2::from(xy);
        if let Some(map) = &self.height_map {
            return map.height_at(&p);
        }
        let boxes = self
            .boxes
            .iter()
            .filter(|b| b.contains_xy(&p))
            .map(TerrainBox::top);
        let slopes = self
            .slopes
            .iter()
            .filter(|s| s.contains(&p, 1e-9))
            .map(|s| s.height_at(&p));
        boxes.chain(slopes).reduce(f64::max)
    }
}

fn floor_box(f: &format::FloorSpec) -> TerrainBox {
    TerrainBox::from_bounds(
        f.x_m[0],
        f.x_m[1],
        f.y_m[0],
        f.y_m[1],
        f.top_z_m - f.thickness_m,
        f.top_z_m,
    )
}

/// A ramp's top face as a region on its plane.
fn slope_surface(r: &sim::Ramp) -> Option<ConvexRegion> {
    let n = Vector3::from(r.normal());
    let p0 = Vector3::new(r.x_m[0], r.y_m[0], r.z_m[0]);
    let corners = [
        Vector2::new(r.x_m[0], r.y_m[0]),
        Vector2::new(r.x_m[1], r.y_m[0]),
        Vector2::new(r.x_m[1], r.y_m[1]),
        Vector2::new(r.x_m[0], r.y_m[1]),
    ];
    ConvexRegion::new(&corners, n, n.dot(&p0))
}

/// The global MPC's (and the world's) obstacle of a checked entry.
fn obstacle_of(o: &ObstacleSpec) -> Obstacle {
    let v = |a: Option<[f64; 3]>| Vector3::from(a.unwrap_or_default());
    match o.shape {
        Shape::Box => Obstacle::box_from_corners(v(o.min_m), v(o.max_m)),
        Shape::Sphere => Obstacle::Sphere {
            center: v(o.center_m),
            radius_m: o.radius_m.unwrap_or_default(),
        },
        Shape::Bar => Obstacle::Bar {
            a: v(o.from_m),
            b: v(o.to_m),
            radius_m: o.radius_m.unwrap_or_default(),
        },
    }
}

/// Lowest point of an obstacle (m) and the x-y of its centre.
fn lowest_point_and_center(o: &Obstacle) -> (f64, [f64; 2]) {
    match o {
        Obstacle::Sphere { center, radius_m } => (center.z - radius_m, [center.x, center.y]),
        Obstacle::Box {
            center,
            half_extents,
        } => (center.z - half_extents.z, [center.x, center.y]),
        Obstacle::Bar { a, b, radius_m } => {
            let m = 0.5 * (a + b);
            (a.z.min(b.z) - radius_m, [m.x, m.y])
        }
    }
}

/// Whether `mount` agrees with where the obstacle is.
fn mount_holds(course: &Course, o: &Obstacle, mount: Mount) -> Result<(), String> {
    let (low, xy) = lowest_point_and_center(o);
    let surface = course
        .walkable_height_at(xy)
        .or(course.spec.terrain.ground_plane.then_some(0.0));
    let Some(surface) = surface else {
        return match mount {
            Mount::Hanging => Ok(()),
            Mount::Standing => Err(format!(
                "a standing obstacle needs a surface under its centre ({:.3}, {:.3})",
                xy[0], xy[1]
            )),
        };
    };
    let touches = low <= surface + 1e-6;
    match (mount, touches) {
        (Mount::Standing, false) => Err(format!(
            "standing, but its lowest point is {:.3} m above the surface under it",
            low - surface
        )),
        (Mount::Hanging, true) => Err(format!(
            "hanging, but its lowest point is {:.3} m below the surface under it (it stands)",
            surface - low
        )),
        _ => Ok(()),
    }
}
