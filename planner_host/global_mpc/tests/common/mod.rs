//! Shared set-up of the global MPC's integration tests: the team the planner is told about, its
//! start and target, the sphere and wall of the course, and a closed loop with perfect tracking.
// Each test binary uses its own subset of these.
#![allow(dead_code)]

use global_mpc::{
    GlobalMpc, GlobalMpcSettings, MpcStatus, Obstacle, PayloadInertia, PayloadState, Target,
    TeamGeometry, TerrainHeight, UpdateReport,
};
use nalgebra::{UnitQuaternion, Vector2, Vector3};

/// 5 kg rod and container, 2 kg payload share known to the planner; 1 m rod at base height.
pub fn team() -> (PayloadInertia, TeamGeometry) {
    (
        PayloadInertia::rod_with_point_payload(5.0, 1.0, 2.0),
        TeamGeometry::symmetric(1.0, 0.0),
    )
}

/// The payload at rest, level, at the origin and `height` m up.
pub fn start(height: f64) -> PayloadState {
    PayloadState::at_rest(Vector3::new(0.0, 0.0, height), UnitQuaternion::identity())
}

/// A target on the x axis, `x_m` ahead, facing `yaw_rad`.
pub fn target(x_m: f64, yaw_rad: f64) -> Target {
    Target {
        position_xy: Vector2::new(x_m, 0.0),
        yaw_rad,
    }
}

/// The default settings with the payload carried `nominal_height_m` above the ground.
pub fn settings_at(nominal_height_m: f64) -> GlobalMpcSettings {
    let mut settings = GlobalMpcSettings::default();
    settings.reference.nominal_height_m = nominal_height_m;
    settings
}

/// A sphere too big to pass under or over, in front of robot 0 and the payload (centre at
/// y = 0.8): the team has to go around it, to −y.
pub fn sphere_beside_the_path() -> Obstacle {
    Obstacle::Sphere {
        center: Vector3::new(1.3, 0.8, 0.35),
        radius_m: 0.6,
    }
}

/// The sphere, then a wall across the path 2.4 m ahead with 0.55 m of clearance below it.
pub fn sphere_then_wall() -> [Obstacle; 2] {
    [
        sphere_beside_the_path(),
        Obstacle::box_from_corners(Vector3::new(2.4, -3.0, 0.55), Vector3::new(2.7, 3.0, 1.5)),
    ]
}

/// The MPC of [`team`] among `obstacles`, heading for `target`.
pub fn team_mpc(settings: GlobalMpcSettings, obstacles: &[Obstacle], target: Target) -> GlobalMpc {
    let (inertia, geometry) = team();
    let mut mpc = GlobalMpc::new(settings, inertia, geometry, obstacles).unwrap();
    mpc.set_target(target);
    mpc
}

/// Closed loop with perfect tracking: after each update the team is where the plan says it is
/// `dt` later. Returns the payload states visited and the reports.
pub fn closed_loop(
    mpc: &mut GlobalMpc,
    x0: PayloadState,
    terrain: &dyn TerrainHeight,
    steps: usize,
    dt: f64,
) -> (Vec<PayloadState>, Vec<UpdateReport>) {
    let mut x = x0;
    let mut visited = vec![x];
    let mut reports = Vec::new();
    for i in 0..steps {
        let t = i as f64 * dt;
        let report = mpc.update(t, &x, terrain);
        x = mpc.trajectory().sample(t + dt).unwrap();
        visited.push(x);
        reports.push(report);
    }
    (visited, reports)
}

/// The status and the first violations of a report, for assertion messages.
pub fn print_violations(r: &UpdateReport) -> String {
    format!(
        "{:?}: {:?}",
        r.status,
        &r.violations[..r.violations.len().min(8)]
    )
}

/// Every update of a closed loop solved with every nonlinear constraint satisfied; `label` names
/// the run in the message, with the update, where it started and what it violated.
pub fn assert_all_solved(label: &str, visited: &[PayloadState], reports: &[UpdateReport]) {
    for (i, r) in reports.iter().enumerate() {
        assert_eq!(
            r.status,
            MpcStatus::Solved,
            "{label} update {i} at {:?}: {}",
            visited[i].p.as_slice(),
            print_violations(r)
        );
    }
}
