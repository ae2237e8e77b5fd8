//! Closed-loop and solver tests of the local MPC (issue deliverable 5).

mod common;

use common::*;
use local_mpc::layout::{P, V};
use local_mpc::*;
use nalgebra::Vector3;

#[test]
fn flat_ground_trot_tracks_constant_velocity() {
    let settings = LocalMpcSettings::default();
    let (mu, f_max) = (settings.mu, settings.f_z_max_n);
    let mut h = Harness::new(
        flat_floor(),
        0.0,
        0.0,
        Vector3::new(0.3, 0.0, 0.0),
        settings,
    );
    let mut swings_seen = 0;
    while h.t < 2.5 {
        let info = h.update();
        assert_eq!(
            info.status,
            UpdateStatus::Solved,
            "t = {:.3}: {info:?}",
            h.t
        );
        let plan = h.mpc.plan().unwrap();
        assert!(plan.is_finite());
        assert_contact_forces(plan, mu, f_max);
        swings_seen += plan.modes[0].iter().filter(|c| !**c).count();
        h.advance();
    }
    let tg = h.target.at(h.t);
    let p = h.x.fixed_rows::<3>(P).into_owned();
    let v = h.x.fixed_rows::<3>(V).into_owned();
    println!(
        "t {:.3} p {:?} target {:?} v {:?}",
        h.t,
        p.transpose(),
        tg.p.transpose(),
        v.transpose()
    );
    assert!(
        swings_seen > 50,
        "the robot must actually trot ({swings_seen} swing-leg intervals)"
    );
    assert!(
        (p.xy() - tg.p.xy()).norm() < 0.05,
        "position error {}",
        (p - tg.p).norm()
    );
    assert!((p.z - tg.p.z).abs() < 0.03, "height error {}", p.z - tg.p.z);
    assert!(
        (v - tg.v).norm() < 0.1,
        "velocity error {}",
        (v - tg.v).norm()
    );
}
