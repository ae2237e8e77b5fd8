//! The plan message the WBC receives (`robot_plan::PlanMessage`) against the local MPC's own
//! plan: equal at the nodes, exact swing curves between them, a byte round trip, and a check
//! that rejects what the WBC must never track.

mod common;

use common::*;
use local_mpc::*;
use nalgebra::Vector3;
use quad_model::{contact_point_from_foot_centre, foot_centre_from_contact_point};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot_plan::{MAX_PLAN_NODES, PLAN_FORMAT_VERSION, PlanError};

/// A trotting plan (12 updates in) and its message.
fn trotting_plan() -> (LocalPlan, Box<PlanMessage>) {
    let mut h = flat_trot(Vector3::new(0.3, 0.0, 0.0), LocalMpcSettings::default());
    walk(&mut h, 12);
    assert_eq!(h.update().status, UpdateStatus::Solved);
    let plan = h.mpc.plan().unwrap().clone();
    let mut msg = Box::new(PlanMessage::EMPTY);
    plan.to_message(7, &mut msg).unwrap();
    (plan, msg)
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

fn close3(a: &[Vector3<f64>; 4], b: &[Vector3<f64>; 4], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).norm() <= tol)
}

#[test]
fn plan_message_sampled_at_nodes_equals_the_local_plan_sample() {
    let (plan, msg) = trotting_plan();
    assert_eq!(msg.version, PLAN_FORMAT_VERSION);
    assert_eq!(msg.sequence, 7);
    assert_eq!(msg.t_state_s, plan.t0_s());
    assert_eq!(msg.node_count as usize, plan.times_s.len());
    for &t in &plan.times_s {
        let (a, b) = (plan.sample(t), msg.sample(t));
        assert!(
            close(a.q_opt.as_slice(), b.q_opt.as_slice(), 1e-12),
            "q at {t}"
        );
        assert!(
            close(a.v_opt.as_slice(), b.v_opt.as_slice(), 1e-12),
            "v at {t}"
        );
        assert!(
            close(a.vdot_d.as_slice(), b.vdot_d.as_slice(), 1e-12),
            "vdot at {t}"
        );
        assert!(close3(&a.f_opt, &b.f_opt, 1e-12), "f at {t}");
        assert_eq!(a.contact, b.contact, "contact at {t}");
        assert!(close3(&a.p_foot_d, &b.p_foot_d, 1e-12), "p_foot at {t}");
        assert!(close3(&a.v_foot_d, &b.v_foot_d, 1e-12), "v_foot at {t}");
        assert!(close3(&a.a_foot_d, &b.a_foot_d, 1e-12), "a_foot at {t}");
        assert!(close3(&a.p_proj, &b.p_proj, 1e-12), "p_proj at {t}");
    }
    // Beyond the horizon and for a bad clock both read the ends of the plan.
    for t in [plan.end_s() + 1.0, f64::NAN] {
        assert!(close(
            plan.sample(t).q_opt.as_slice(),
            msg.sample(t).q_opt.as_slice(),
            1e-12
        ));
    }
}

#[test]
fn plan_message_swing_feet_follow_the_terrain_swing_curve_at_any_tick() {
    let (plan, msg) = trotting_plan();
    let regions = flat_floor();
    let settings = terrain::SwingSettings::default();
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let (t0, t1) = (plan.t0_s(), plan.end_s());
    let (mut swinging, mut above_lerp) = (0, 0);
    for _ in 0..2000 {
        let t = rng.random_range(t0..t1);
        let s = msg.sample(t);
        for leg in 0..4 {
            let Some(sw) = plan.contacts.swing_at(leg, t) else {
                assert!(s.contact[leg]);
                continue;
            };
            assert!(!s.contact[leg]);
            swinging += 1;
            // Terrain's own swing, planned afresh from the same endpoints and times.
            let c = &sw.path;
            let own = terrain::SwingTrajectory::plan(
                Vector3::from(c.p_liftoff_m),
                Vector3::from(c.p_touchdown_m),
                c.t_liftoff_s,
                c.t_touchdown_s,
                &regions,
                &settings,
            )
            .unwrap();
            let p = contact_point_from_foot_centre(&s.p_foot_d[leg], msg.foot_radius_m);
            assert!((p - own.position(t)).norm() < 1e-12, "leg {leg} at {t}");
            assert!((s.v_foot_d[leg] - own.velocity(t)).norm() < 1e-12);
            assert!((s.a_foot_d[leg] - own.acceleration(t)).norm() < 1e-12);
            // Linear interpolation between the nodes would not lift the foot like this.
            let k = plan.times_s.partition_point(|&tk| tk <= t) - 1;
            let a = (t - plan.times_s[k]) / (plan.times_s[k + 1] - plan.times_s[k]);
            let lerp = plan.feet[k][leg] * (1.0 - a) + plan.feet[k + 1][leg] * a;
            if p.z > lerp.z + 0.02 {
                above_lerp += 1;
            }
        }
    }
    assert!(swinging > 500, "{swinging} swing samples");
    assert!(above_lerp > swinging / 4, "{above_lerp} of {swinging}");
}

#[test]
fn plan_message_round_trips_through_bytes() {
    let (_, msg) = trotting_plan();
    let mut bytes = vec![0u8; PlanMessage::BYTE_LEN];
    msg.to_bytes(&mut bytes).unwrap();
    let mut back = Box::new(PlanMessage::EMPTY);
    back.read_bytes(&bytes).unwrap();
    assert_eq!(*back, *msg);
    // Little-endian, version first.
    assert_eq!(bytes[..4], PLAN_FORMAT_VERSION.to_le_bytes());
    assert_eq!(back.read_bytes(&bytes[1..]), Err(PlanError::ByteLength));
    assert_eq!(msg.to_bytes(&mut bytes[1..]), Err(PlanError::ByteLength));
}

#[test]
fn plan_message_validate_rejects_nan_wrong_version_backward_times_and_overfull_counts() {
    let (plan, msg) = trotting_plan();
    assert_eq!(msg.validate(), Ok(()));
    let reject = |f: &dyn Fn(&mut PlanMessage), want: PlanError| {
        let mut m = msg.clone();
        f(&mut m);
        assert_eq!(m.validate(), Err(want));
    };
    reject(&|m| m.nodes[3].v[2] = f64::NAN, PlanError::NotFinite);
    reject(
        &|m| m.nodes[0].f_grf_n[1][2] = f64::INFINITY,
        PlanError::NotFinite,
    );
    reject(
        &|m| m.swings[0][0].curve.z_apex_m = f64::NAN,
        PlanError::NotFinite,
    );
    reject(&|m| m.nodes[2].q[0] = 1e9, PlanError::NotFinite);
    reject(
        &|m| m.version = PLAN_FORMAT_VERSION + 1,
        PlanError::WrongVersion {
            found: PLAN_FORMAT_VERSION + 1,
        },
    );
    reject(
        &|m| m.nodes[5].t_s = m.nodes[4].t_s - 0.01,
        PlanError::TimesNotIncreasing { node: 5 },
    );
    reject(
        &|m| m.nodes[5].t_s = m.nodes[4].t_s,
        PlanError::TimesNotIncreasing { node: 5 },
    );
    reject(
        &|m| m.node_count = MAX_PLAN_NODES as u32 + 1,
        PlanError::NodeCount,
    );
    reject(&|m| m.node_count = 0, PlanError::NodeCount);
    reject(&|m| m.swing_count[2] = 13, PlanError::SwingCount { leg: 2 });
    reject(
        &|m| m.nodes[1].q[6] = 0.5,
        PlanError::NotUnitQuaternion { node: 1 },
    );
    reject(&|m| m.nodes[1].contact[0] = 2, PlanError::ContactFlag);
    reject(
        &|m| {
            let first = m.swings[1][0].curve;
            m.swings[1][1].curve.t_liftoff_s = first.t_touchdown_s - 0.05;
        },
        PlanError::SwingsNotOrdered { leg: 1 },
    );
    // A plan with more nodes than the message holds is refused, not cut.
    let mut long = plan.clone();
    while long.times_s.len() <= MAX_PLAN_NODES {
        let k = long.times_s.len() - 1;
        long.times_s.push(long.times_s[k] + 0.1);
        long.states.push(long.states[k]);
        long.feet.push(long.feet[k]);
        long.inputs.push(long.inputs[k - 1]);
        long.forces.push(long.forces[k - 1]);
        long.joint_velocities.push(long.joint_velocities[k - 1]);
        long.modes.push(long.modes[k - 1]);
    }
    let mut out = Box::new(PlanMessage::EMPTY);
    assert_eq!(long.to_message(0, &mut out), Err(PlanError::NodeCount));
    // The foot-point conversion the message applies is the model's.
    let s = msg.sample(plan.t0_s());
    let stance = (0..4).find(|&l| s.contact[l]).unwrap();
    assert_eq!(
        s.p_foot_d[stance],
        foot_centre_from_contact_point(&plan.feet[0][stance], plan.foot_radius_m)
    );
    assert_eq!(plan.foot_radius_m, quad_model::Model::go1().foot_radius());
}
