//! Scenario description: everything a world is built from, as plain data.
//!
//! A scenario is data rather than an MJCF file so tests and binaries can vary one number (rod
//! length, payload mass, force range, noise) without touching XML, and so the MJCF the simulator
//! runs is always generated from the same robot numbers the firmware's model uses.

use crate::robot::RobotKind;

/// Axis-aligned box of terrain (floor slab, stepping-stone bar), world frame, metres: the terrain
/// crate's type, so the world the robots walk on and the map the planners segment are built from
/// the same boxes.
pub use terrain::TerrainBox;

/// A row of stepping-stone bars along x: `count` bars of length `bar_length_m` (x) separated by
/// gaps of `gap_m` that go down to the ground, starting at `x0_m`, spanning `±half_width_m` in y,
/// tops at `top_z_m`.
pub fn stepping_stone_row(
    x0_m: f64,
    bar_length_m: f64,
    gap_m: f64,
    count: usize,
    half_width_m: f64,
    top_z_m: f64,
) -> Vec<TerrainBox> {
    (0..count)
        .map(|k| {
            let x = x0_m + k as f64 * (bar_length_m + gap_m);
            // Down to the ground (z = 0): the gaps between the stones go down to it.
            TerrainBox::from_bounds(
                x,
                x + bar_length_m,
                -half_width_m,
                half_width_m,
                0.0,
                top_z_m,
            )
        })
        .collect()
}

/// Static collision geometry that robots, rod and payload can hit, world frame: the global MPC's
/// obstacle, so the world is built from the obstacles the planner avoids. A sphere and an
/// axis-aligned box become MuJoCo geoms of that shape, a bar the capsule around its axis (the
/// points within its radius of the segment, as the planner's signed distance has it). Its
/// clearance is a metric ([`crate::World::min_obstacle_distance`]).
pub use global_mpc::Obstacle;

/// Where one robot starts and which model it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotSpec {
    /// A1, Go1 or Aliengo.
    pub kind: RobotKind,
    /// Base (trunk frame) position in world at start (m).
    pub base_position: [f64; 3],
    /// Joint angles at start (rad), Unitree order.
    pub joint_positions: [f64; 12],
    /// Point on the base where the rod is joined (base frame, m). Used only in a team.
    pub rod_anchor_in_base: [f64; 3],
}

/// The rod joining the two robots (rigid, uniform).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RodSpec {
    /// Distance between the two attachment points (m).
    pub length_m: f64,
    /// Rod mass (kg), uniform along its length.
    pub mass_kg: f64,
    /// Collision radius of the rod (capsule, m).
    pub radius_m: f64,
}

impl RodSpec {
    /// The paper's rod: 1 m between the attachment points, 1 kg; a 0.02 m collision radius.
    pub const PAPER: RodSpec = RodSpec {
        length_m: 1.0,
        mass_kg: 1.0,
        radius_m: 0.02,
    };
}

/// The payload hung at the rod's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadSpec {
    /// True mass (kg) — what the physics uses; controllers are told something else.
    pub mass_kg: f64,
    /// Box half extents (m).
    pub half_extents: [f64; 3],
    /// Payload centre below the rod axis (m, positive = down).
    pub drop_m: f64,
    /// Principal moments of inertia about the payload's centre along its x, y, z axes (kg·m²);
    /// `None`: a solid box of `mass_kg` and `half_extents`.
    pub inertia_kgm2: Option<[f64; 3]>,
}

impl PayloadSpec {
    /// The paper's 10 kg payload: a 0.2 × 0.2 × 0.1 m box whose centre hangs 0.08 m below the
    /// rod's axis.
    pub const PAPER: PayloadSpec = PayloadSpec {
        mass_kg: 10.0,
        half_extents: [0.1, 0.1, 0.05],
        drop_m: 0.08,
        inertia_kgm2: None,
    };

    /// Principal moments of inertia about the payload's centre (kg·m²): [`Self::inertia_kgm2`],
    /// or those of a uniform solid box, `m (b² + c²) / 3` with half extents `a, b, c`.
    pub fn principal_inertia_kgm2(&self) -> [f64; 3] {
        let (m, h) = (self.mass_kg, self.half_extents);
        self.inertia_kgm2.unwrap_or([
            m * (h[1] * h[1] + h[2] * h[2]) / 3.0,
            m * (h[0] * h[0] + h[2] * h[2]) / 3.0,
            m * (h[0] * h[0] + h[1] * h[1]) / 3.0,
        ])
    }
}

/// A ramp of terrain: a box turned about the world y axis whose top face rises (or falls) along
/// x from `z_m[0]` at `x_m[0]` to `z_m[1]` at `x_m[1]`, spanning `y_m` across, `thickness_m`
/// thick below that face. Axis-aligned [`TerrainBox`]es cannot hold a slope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ramp {
    /// x of the low and high ends of the top face's centre line (m), `x_m[0] < x_m[1]`.
    pub x_m: [f64; 2],
    /// Lateral extent (m), `y_m[0] < y_m[1]`.
    pub y_m: [f64; 2],
    /// Heights of the top face at `x_m[0]` and `x_m[1]` (m).
    pub z_m: [f64; 2],
    /// Thickness of the slab under the top face, along its normal (m, > 0).
    pub thickness_m: f64,
}

impl Ramp {
    /// Angle of the top face about world y (rad): positive when it rises along +x.
    pub fn pitch_rad(&self) -> f64 {
        (self.z_m[1] - self.z_m[0]).atan2(self.x_m[1] - self.x_m[0])
    }

    /// Height of the top face above `x` (m), for `x` in `x_m`.
    pub fn height_at(&self, x: f64) -> f64 {
        let s = (x - self.x_m[0]) / (self.x_m[1] - self.x_m[0]);
        self.z_m[0] + s * (self.z_m[1] - self.z_m[0])
    }

    /// Unit normal of the top face (world frame, z up).
    pub fn normal(&self) -> [f64; 3] {
        let a = self.pitch_rad();
        [-a.sin(), 0.0, a.cos()]
    }

    /// The box's centre (m), half extents along its own axes (m) and its rotation about world y
    /// (rad, MuJoCo's right-handed angle: the negative of [`Self::pitch_rad`]).
    pub fn as_box(&self) -> ([f64; 3], [f64; 3], f64) {
        let (dx, dz) = (self.x_m[1] - self.x_m[0], self.z_m[1] - self.z_m[0]);
        let n = self.normal();
        let h = self.thickness_m / 2.0;
        let center = [
            self.x_m[0] + dx / 2.0 - n[0] * h,
            (self.y_m[0] + self.y_m[1]) / 2.0,
            self.z_m[0] + dz / 2.0 - n[2] * h,
        ];
        let half = [
            (dx * dx + dz * dz).sqrt() / 2.0,
            (self.y_m[1] - self.y_m[0]) / 2.0,
            h,
        ];
        (center, half, -self.pitch_rad())
    }

    fn is_valid(&self) -> bool {
        let all = self.x_m.iter().chain(&self.y_m).chain(&self.z_m);
        all.clone().all(|v| v.is_finite())
            && self.x_m[0] < self.x_m[1]
            && self.y_m[0] < self.y_m[1]
            && self.thickness_m.is_finite()
            && self.thickness_m > 0.0
    }
}

/// Random external force on the payload (paper: each component in ±15 N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceSpec {
    /// Lower bound per world axis (N).
    pub min_n: [f64; 3],
    /// Upper bound per world axis (N).
    pub max_n: [f64; 3],
    /// A new force is drawn every this many seconds (held constant in between).
    pub resample_period_s: f64,
}

impl ForceSpec {
    /// No disturbance.
    pub const NONE: ForceSpec = ForceSpec {
        min_n: [0.0; 3],
        max_n: [0.0; 3],
        resample_period_s: 1.0,
    };

    /// The paper's bound on each component of the random force, N.
    pub const PAPER_RANGE_N: f64 = 15.0;

    /// The paper's disturbance, every component uniform in ±[`Self::PAPER_RANGE_N`], redrawn
    /// every `resample_period_s` (the paper does not say how often).
    pub fn paper(resample_period_s: f64) -> Self {
        Self::symmetric(Self::PAPER_RANGE_N, resample_period_s)
    }

    /// Every component uniform in [−f, f] N.
    pub fn symmetric(f_n: f64, resample_period_s: f64) -> Self {
        ForceSpec {
            min_n: [-f_n; 3],
            max_n: [f_n; 3],
            resample_period_s,
        }
    }
}

/// Two robots joined by the rod carrying the payload.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamSpec {
    /// Rod.
    pub rod: RodSpec,
    /// Payload (true numbers).
    pub payload: PayloadSpec,
    /// Random force on the payload.
    pub force: ForceSpec,
}

impl TeamSpec {
    /// The paper's team, [`RodSpec::PAPER`] and [`PayloadSpec::PAPER`], under `force` (e.g.
    /// [`ForceSpec::paper`]).
    pub fn paper(force: ForceSpec) -> Self {
        TeamSpec {
            rod: RodSpec::PAPER,
            payload: PayloadSpec::PAPER,
            force,
        }
    }
}

/// Sensor imperfections. Standard deviations of zero-mean Gaussian noise, latency in control ticks.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorSpec {
    /// Joint angle noise (rad).
    pub q_std: f64,
    /// Joint velocity noise (rad/s).
    pub dq_std: f64,
    /// Gyroscope noise (rad/s).
    pub gyro_std: f64,
    /// Accelerometer noise (m/s²).
    pub accel_std: f64,
    /// Orientation noise: small random rotation per axis (rad).
    pub quat_std_rad: f64,
    /// Foot force noise (N).
    pub foot_force_std: f64,
    /// The state a robot reads is this many control ticks old (0 = current).
    pub latency_ticks: usize,
}

impl SensorSpec {
    /// Imperfections of the order of a Unitree robot's, the figures every estimator-fed run
    /// uses: encoder angle 1e-3 rad and rate 0.03 rad/s, gyroscope 0.005 rad/s, accelerometer
    /// 0.05 m/s², attitude 0.002 rad per axis (the IMU's own filter), foot force 1 N, and two
    /// control ticks (2.5 ms at 800 Hz) between a sample and its use.
    pub const fn unitree_like() -> Self {
        SensorSpec {
            q_std: 1e-3,
            dq_std: 0.03,
            gyro_std: 0.005,
            accel_std: 0.05,
            quat_std_rad: 0.002,
            foot_force_std: 1.0,
            latency_ticks: 2,
        }
    }
}

/// Time stepping and contact. The joints' armature (rotor inertia) is not a setting here: it is
/// the robot model's ([`quad_model::Model::armature`]), so simulator and controllers share it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsSpec {
    /// Control (HAL) rate (Hz): one `World::step` advances 1/control_rate_hz seconds.
    pub control_rate_hz: f64,
    /// Physics steps per control tick; the motor PD runs at every physics step, as Unitree's
    /// motor drivers close their loop faster than the controller.
    pub substeps: u32,
    /// Sliding friction coefficient between feet/bodies and terrain.
    pub friction: f64,
    /// Gravity (m/s², positive number; acts along −z).
    pub gravity: f64,
    /// Viscous joint damping (N·m·s/rad).
    pub joint_damping: f64,
    /// Dry joint friction (N·m, MuJoCo `frictionloss`).
    pub joint_frictionloss: f64,
}

impl Default for PhysicsSpec {
    fn default() -> Self {
        // 800 Hz control like the WBC, physics at 1.6 kHz (0.625 ms): stiff enough for foot contact
        // with default solref, and a motor PD sampled twice per command like a drive's inner loop.
        PhysicsSpec {
            control_rate_hz: 800.0,
            substeps: 2,
            friction: 0.8,
            gravity: 9.81,
            joint_damping: 0.01,
            joint_frictionloss: 0.05,
        }
    }
}

/// A complete world description.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Stepping and contact.
    pub physics: PhysicsSpec,
    /// Infinite ground plane at z = 0 (under everything; gaps between stones go down to it).
    pub ground_plane: bool,
    /// Terrain boxes.
    pub terrain: Vec<TerrainBox>,
    /// Sloped terrain (MuJoCo geoms `ramp_k`); empty in every built-in scenario.
    pub ramps: Vec<Ramp>,
    /// Obstacles.
    pub obstacles: Vec<Obstacle>,
    /// One or two robots.
    pub robots: Vec<RobotSpec>,
    /// Rod, payload and force; requires exactly two robots whose anchors are `rod.length_m` apart
    /// along world −y from robot 0 to robot 1 (robot 0 on the +y side, as `TeamGeometry`).
    pub team: Option<TeamSpec>,
    /// Sensor noise and latency.
    pub sensors: SensorSpec,
    /// Seed of every random stream (force and noise use separate streams derived from it).
    pub seed: u64,
}

impl Scenario {
    /// One robot standing on flat ground with its base at `base_height_m`, no team.
    pub fn single(kind: RobotKind, base_height_m: f64) -> Self {
        let robot = crate::robot::standing_spec(kind, [0.0, 0.0, base_height_m]);
        Scenario {
            physics: PhysicsSpec::default(),
            ground_plane: true,
            terrain: Vec::new(),
            ramps: Vec::new(),
            obstacles: Vec::new(),
            robots: vec![robot],
            team: None,
            sensors: SensorSpec::default(),
            seed: 0,
        }
    }

    /// Two robots side by side (robot 0 at +y) joined by a level rod, standing with their bases
    /// at `base_height_m`, team centre at (x, y) = (0, 0).
    pub fn team(kinds: [RobotKind; 2], base_height_m: f64, team: TeamSpec) -> Self {
        let l = team.rod.length_m;
        let mut r0 = crate::robot::standing_spec(kinds[0], [0.0, 0.0, base_height_m]);
        let mut r1 = crate::robot::standing_spec(kinds[1], [0.0, 0.0, base_height_m]);
        // Put the anchors at y = ±l/2 and at the same height so the rod starts level.
        let anchor_z = base_height_m + r0.rod_anchor_in_base[2];
        r0.base_position = [
            -r0.rod_anchor_in_base[0],
            l / 2.0 - r0.rod_anchor_in_base[1],
            base_height_m,
        ];
        r1.base_position = [
            -r1.rod_anchor_in_base[0],
            -l / 2.0 - r1.rod_anchor_in_base[1],
            anchor_z - r1.rod_anchor_in_base[2],
        ];
        Scenario {
            physics: PhysicsSpec::default(),
            ground_plane: true,
            terrain: Vec::new(),
            ramps: Vec::new(),
            obstacles: Vec::new(),
            robots: vec![r0, r1],
            team: Some(team),
            sensors: SensorSpec::default(),
            seed: 0,
        }
    }

    /// Control tick length (s).
    pub fn control_dt_s(&self) -> f64 {
        1.0 / self.physics.control_rate_hz
    }

    /// Physics step length (s).
    pub fn physics_dt_s(&self) -> f64 {
        self.control_dt_s() / self.physics.substeps as f64
    }
}

/// Why a scenario cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum ScenarioError {
    /// Zero or more than two robots.
    RobotCount(usize),
    /// A team needs exactly two robots.
    TeamNeedsTwoRobots,
    /// The anchors of the two robots are not `rod.length_m` apart along −y (m: actual distance).
    RodDoesNotFit(f64),
    /// A number is non-finite, negative where it must not be, or out of range (field name).
    BadValue(&'static str),
    /// MuJoCo rejected the generated model (its message).
    Mujoco(String),
}

impl core::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScenarioError::RobotCount(n) => {
                write!(f, "a scenario needs one or two robots, got {n}")
            }
            ScenarioError::TeamNeedsTwoRobots => {
                write!(f, "a team (rod, payload) needs exactly two robots")
            }
            ScenarioError::RodDoesNotFit(d) => {
                write!(
                    f,
                    "robot anchors are {d} m apart, not the rod length along -y"
                )
            }
            ScenarioError::BadValue(what) => write!(f, "invalid scenario value: {what}"),
            ScenarioError::Mujoco(msg) => write!(f, "MuJoCo rejected the generated model: {msg}"),
        }
    }
}

impl std::error::Error for ScenarioError {}

impl Scenario {
    /// Checks the numbers once, so building and stepping need no further checks.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let n = self.robots.len();
        if n == 0 || n > 2 {
            return Err(ScenarioError::RobotCount(n));
        }
        let p = &self.physics;
        if !(p.control_rate_hz.is_finite() && p.control_rate_hz > 0.0) {
            return Err(ScenarioError::BadValue("physics.control_rate_hz"));
        }
        if p.substeps == 0 {
            return Err(ScenarioError::BadValue("physics.substeps"));
        }
        if !(p.friction.is_finite() && p.friction > 0.0) {
            return Err(ScenarioError::BadValue("physics.friction"));
        }
        if !(p.gravity.is_finite() && p.gravity >= 0.0) {
            return Err(ScenarioError::BadValue("physics.gravity"));
        }
        if ![p.joint_damping, p.joint_frictionloss]
            .iter()
            .all(|x| x.is_finite() && *x >= 0.0)
        {
            return Err(ScenarioError::BadValue("physics joint parameters"));
        }
        for b in &self.terrain {
            if !b.center.iter().all(|x| x.is_finite())
                || !b.half_extents.iter().all(|x| x.is_finite() && *x > 0.0)
            {
                return Err(ScenarioError::BadValue("terrain box"));
            }
        }
        if !self.ramps.iter().all(Ramp::is_valid) {
            return Err(ScenarioError::BadValue("ramp"));
        }
        for o in &self.obstacles {
            // MuJoCo needs a size on every geom: no zero radius, no zero-length bar.
            let sized = match o {
                Obstacle::Sphere { radius_m, .. } => *radius_m > 0.0,
                Obstacle::Box { .. } => true,
                Obstacle::Bar { a, b, radius_m } => *radius_m > 0.0 && (b - a).norm() > 0.0,
            };
            if !(o.is_valid() && sized) {
                return Err(ScenarioError::BadValue("obstacle"));
            }
        }
        for r in &self.robots {
            if !r
                .base_position
                .iter()
                .chain(r.joint_positions.iter())
                .chain(r.rod_anchor_in_base.iter())
                .all(|x| x.is_finite())
            {
                return Err(ScenarioError::BadValue("robot pose"));
            }
        }
        let s = &self.sensors;
        for (v, name) in [
            (s.q_std, "sensors.q_std"),
            (s.dq_std, "sensors.dq_std"),
            (s.gyro_std, "sensors.gyro_std"),
            (s.accel_std, "sensors.accel_std"),
            (s.quat_std_rad, "sensors.quat_std_rad"),
            (s.foot_force_std, "sensors.foot_force_std"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ScenarioError::BadValue(name));
            }
        }
        if let Some(team) = &self.team {
            if n != 2 {
                return Err(ScenarioError::TeamNeedsTwoRobots);
            }
            let t = team;
            if !(t.rod.length_m.is_finite() && t.rod.length_m > 0.0) {
                return Err(ScenarioError::BadValue("rod.length_m"));
            }
            if !(t.rod.mass_kg.is_finite() && t.rod.mass_kg > 0.0) {
                return Err(ScenarioError::BadValue("rod.mass_kg"));
            }
            if !(t.rod.radius_m.is_finite() && t.rod.radius_m > 0.0) {
                return Err(ScenarioError::BadValue("rod.radius_m"));
            }
            if !(t.payload.mass_kg.is_finite() && t.payload.mass_kg > 0.0) {
                return Err(ScenarioError::BadValue("payload.mass_kg"));
            }
            if !t
                .payload
                .half_extents
                .iter()
                .all(|x| x.is_finite() && *x > 0.0)
                || !t.payload.drop_m.is_finite()
                || !t
                    .payload
                    .principal_inertia_kgm2()
                    .iter()
                    .all(|x| x.is_finite() && *x > 0.0)
            {
                return Err(ScenarioError::BadValue("payload geometry"));
            }
            let f = &t.force;
            let bounds_ok = (0..3).all(|k| {
                f.min_n[k].is_finite() && f.max_n[k].is_finite() && f.min_n[k] <= f.max_n[k]
            });
            if !(f.resample_period_s.is_finite() && f.resample_period_s > 0.0 && bounds_ok) {
                return Err(ScenarioError::BadValue("force"));
            }
            // The rod is built along −y from robot 0's anchor; robot 1's anchor must sit at its end.
            let a0 = anchor_world(&self.robots[0]);
            let a1 = anchor_world(&self.robots[1]);
            let expected = [a0[0], a0[1] - t.rod.length_m, a0[2]];
            let err = ((a1[0] - expected[0]).powi(2)
                + (a1[1] - expected[1]).powi(2)
                + (a1[2] - expected[2]).powi(2))
            .sqrt();
            if err > 1e-9 {
                let d =
                    ((a1[0] - a0[0]).powi(2) + (a1[1] - a0[1]).powi(2) + (a1[2] - a0[2]).powi(2))
                        .sqrt();
                return Err(ScenarioError::RodDoesNotFit(d));
            }
        }
        Ok(())
    }
}

/// Rod anchor of a robot in world at its start pose (bases start level, yaw 0).
fn anchor_world(r: &RobotSpec) -> [f64; 3] {
    [
        r.base_position[0] + r.rod_anchor_in_base[0],
        r.base_position[1] + r.rod_anchor_in_base[1],
        r.base_position[2] + r.rod_anchor_in_base[2],
    ]
}
