//! A team member's Raibert feedback acts against the velocity its team plan wants, not against
//! the plan's first state, which the global MPC takes from the measured payload state.

use std::sync::Arc;

use global_mpc::{PayloadState, PayloadTrajectory, TeamGeometry};
use local_mpc::guide::{TEAM_DESIRED_VELOCITY_LOOKAHEAD_S, TeamShare};
use local_mpc::planner::{PlannerSettings, RobotPlanner};
use nalgebra::{UnitQuaternion, Vector3};
use quad_model::{RobotKind, TangentVector};
use terrain::{GaitParams, GaitSchedule, SafeRegions, TerrainBox};

// The plan below has braked by the time the desired velocity is read.
const _: () = assert!(TEAM_DESIRED_VELOCITY_LOOKAHEAD_S > 0.2);

/// Sideways velocity the team is measured at, m/s.
const V_Y_MPS: f64 = 0.3;

/// A payload plan that starts at the measured sideways velocity and brakes to rest within
/// `brake_s` (0.1 s nodes over 5 s), as the global MPC's plan of a team pushed sideways does.
fn braking_plan(p0: Vector3<f64>, brake_s: f64) -> PayloadTrajectory {
    let dt = 0.1;
    let times_s: Vec<f64> = (0..=50).map(|k| k as f64 * dt).collect();
    let v_y = |t: f64| V_Y_MPS * (1.0 - t / brake_s).max(0.0);
    // Distance covered: the integral of the linear ramp.
    let y = |t: f64| {
        let s = t.min(brake_s);
        V_Y_MPS * (s - 0.5 * s * s / brake_s)
    };
    let states = times_s
        .iter()
        .map(|&t| PayloadState {
            p: p0 + Vector3::new(0.0, y(t), 0.0),
            q: UnitQuaternion::identity(),
            v: Vector3::new(0.0, v_y(t), 0.0),
            omega: Vector3::zeros(),
        })
        .collect();
    PayloadTrajectory {
        t0_s: 0.0,
        inputs: vec![[0.0; 6]; times_s.len() - 1],
        times_s,
        states,
    }
}

#[test]
fn a_team_member_pushed_sideways_steps_out_against_the_velocity_its_plan_wants() {
    let kind = RobotKind::Go1;
    let model = kind.model();
    let settings = PlannerSettings::unitree_trot_for(kind);
    let base_height_m = settings.base_height_m;
    let geometry = TeamGeometry::symmetric(1.0, 0.05);
    let mut q = model.standing_configuration(base_height_m);
    // Robot 0 stands where its share of the plan's first state puts it (no gap to close).
    let p_robot = Vector3::new(q[0], q[1], q[2]);
    let p0 = p_robot - geometry.robot_position(&Vector3::zeros(), &UnitQuaternion::identity(), 0);
    let plan = braking_plan(p0, 0.2);
    let share = TeamShare::new(Arc::new(plan.clone()), geometry, 0).unwrap();
    let floor = TerrainBox::from_bounds(-3.0, 3.0, -3.0, 3.0, -0.5, 0.0);
    let regions = SafeRegions::from_boxes(&[floor], 0.05).unwrap();
    let trot = GaitParams::trot(0.5, 0.6);
    let gait = GaitSchedule::new(0.0, trot).unwrap();
    let mut planner = RobotPlanner::new(&model, settings, regions, gait, share).unwrap();
    q[0] = p_robot.x;
    q[1] = p_robot.y;
    let mut v = TangentVector::zeros();
    v[1] = V_Y_MPS; // base frame = world frame at zero yaw
    let outcome = planner.plan(0.0, &q, &v);
    assert!(outcome.plan.is_some(), "{:?}", outcome.info);

    // The diagonal pairs land together with mirrored hips: the mean of a pair's footholds is the
    // hips' mean under the reference at mid-stance plus the feedback √(z/g)·(v − v_des).
    let contacts = planner.mpc_mut().plan().unwrap().contacts.clone();
    let stance_s = trot.period_s * trot.duty_factor;
    let gain = (base_height_m / 9.81).sqrt();
    let mut checked = 0;
    for (a, b) in [(0, 3), (1, 2)] {
        let (Some(sa), Some(sb)) = (contacts.swings[a].first(), contacts.swings[b].first()) else {
            continue;
        };
        assert!((sa.touchdown_s - sb.touchdown_s).abs() < 1e-9);
        let t_mid = sa.touchdown_s + 0.5 * stance_s;
        let hips_y = geometry
            .robot_position(
                &plan.sample(t_mid).unwrap().p,
                &UnitQuaternion::identity(),
                0,
            )
            .y;
        let mean_y = 0.5 * (sa.touchdown.p_proj.y + sb.touchdown.p_proj.y);
        let feedback = mean_y - hips_y;
        // v_des is the plan's velocity once braked (0), not its first state's (0.3 m/s), which
        // would cancel the feedback.
        let expected = gain * V_Y_MPS;
        assert!(
            (feedback - expected).abs() < 0.01,
            "legs {a}+{b}: footholds {feedback:.4} m out from the hips, expected {expected:.4}"
        );
        checked += 1;
    }
    assert!(checked > 0, "no swing in the horizon");
}
