//! The reference is anchored in time: a team that walks faster than it is planned to is pulled
//! back to the speed limit. In closed loop the local planners walk a few centimetres per second
//! faster than the velocity they are given; with the reference restarted at the team every
//! update, a team asked for 0.2 m/s walked 0.28 m/s in MuJoCo.

use global_mpc::nalgebra::{UnitQuaternion, Vector2, Vector3};
use global_mpc::{
    FlatGround, GlobalMpc, GlobalMpcSettings, PayloadInertia, PayloadState, Target, TeamGeometry,
};

/// Mean speed over the last 15 s of 20 s of a team that walks the plan's mean velocity over
/// its next 0.3 s (what a local MPC with a 3 s horizon makes of it) plus `bias_mps` along x
/// (the tracking error of the layers below), with `lead_m` of anchoring.
fn mean_speed(lead_m: f64, bias_mps: f64) -> f64 {
    let mut settings = GlobalMpcSettings::default();
    settings.reference.nominal_height_m = 0.35;
    settings.reference.max_speed_mps = 0.2;
    settings.reference_lead_m = lead_m;
    let inertia = PayloadInertia::rod_with_point_payload(5.0, 1.0, 1.0);
    let geometry = TeamGeometry::symmetric(1.0, -0.06);
    let mut mpc = GlobalMpc::new(settings, inertia, geometry, &[]).unwrap();
    mpc.set_target(Target {
        position_xy: Vector2::new(50.0, 0.0),
        yaw_rad: 0.0,
    });
    let mut x = PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.35), UnitQuaternion::identity());
    let (dt, steps) = (0.01, 2000);
    let mut x_at_5_s = 0.0;
    for k in 0..steps {
        let t = k as f64 * dt;
        let report = mpc.update(t, &x, &FlatGround(0.0));
        assert!(report.plan_accepted, "{t}: {report:?}");
        let plan = mpc.trajectory();
        let ahead: Vector3<f64> = (1..=30)
            .map(|i| plan.sample(t + i as f64 * dt).unwrap().v)
            .sum::<Vector3<f64>>()
            / 30.0;
        let next = plan.sample(t + dt).unwrap();
        let v = ahead + Vector3::new(bias_mps, 0.0, 0.0);
        x = PayloadState {
            p: x.p + v * dt,
            v,
            ..next
        };
        if k == 500 {
            x_at_5_s = x.p.x;
        }
    }
    (x.p.x - x_at_5_s) / ((steps - 500) as f64 * dt)
}

#[test]
fn a_team_that_walks_faster_than_planned_is_held_to_the_speed_limit() {
    let restarted = mean_speed(0.0, 0.05);
    let anchored = mean_speed(0.1, 0.05);
    eprintln!("0.05 m/s too fast below: restarted {restarted:.3} m/s, anchored {anchored:.3} m/s");
    assert!(restarted > 0.24, "{restarted}");
    assert!((anchored - 0.2).abs() < 0.01, "{anchored}");
    // Without a bias both walk the speed limit.
    assert!((mean_speed(0.1, 0.0) - 0.2).abs() < 0.005);
}
