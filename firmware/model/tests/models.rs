//! The robot models themselves: built-in parameter sets equal the URDF loader's result, masses
//! and geometry match the URDF numbers, builder operations and error paths behave.

use nalgebra::Vector3;
use quad_model::{
    Data, Leg, Model, ModelError, N_BODIES, NJ, TangentVector, center_of_mass,
    compute_generalized_gravity, forward_kinematics, rnea,
};

const GO1_URDF: &str = include_str!("../urdf/go1.urdf");
const A1_URDF: &str = include_str!("../urdf/a1.urdf");
/// Written by the export_urdf tool from the built-in records (no registry carries Unitree's file).
const ALIENGO_URDF: &str = include_str!("../urdf/aliengo.urdf");

fn assert_same_model(a: &Model, b: &Model) {
    for i in 0..N_BODIES {
        let (x, y) = (a.body(i), b.body(i));
        assert!((x.mass - y.mass).abs() < 1e-14, "body {i} mass");
        assert!((x.com - y.com).norm() < 1e-14, "body {i} com");
        assert!((x.inertia - y.inertia).norm() < 1e-14, "body {i} inertia");
    }
    for j in 0..NJ {
        let (x, y) = (a.joint(j), b.joint(j));
        assert!(
            (x.rotation - y.rotation).norm() < 1e-14,
            "joint {j} rotation"
        );
        assert!(
            (x.translation - y.translation).norm() < 1e-14,
            "joint {j} translation"
        );
        assert!((x.axis - y.axis).norm() < 1e-14, "joint {j} axis");
        assert_eq!(a.limits().tau_max[j], b.limits().tau_max[j]);
        assert_eq!(a.limits().dq_max[j], b.limits().dq_max[j]);
    }
    for leg in Leg::ALL {
        assert_eq!(a.foot_in_calf(leg), b.foot_in_calf(leg));
    }
    assert_eq!(a.foot_radius(), b.foot_radius());
    assert_eq!(a.collisions().count(), b.collisions().count());
}

#[test]
fn built_in_go1_and_a1_equal_their_urdf() {
    assert_same_model(&Model::go1(), &Model::from_urdf_str(GO1_URDF).unwrap());
    assert_same_model(&Model::a1(), &Model::from_urdf_str(A1_URDF).unwrap());
}

#[test]
fn built_in_aliengo_equals_its_urdf() {
    assert_same_model(
        &Model::aliengo(),
        &Model::from_urdf_str(ALIENGO_URDF).unwrap(),
    );
}

#[test]
fn urdf_numbers_arrive_where_expected() {
    // Numbers read off the URDFs by hand (go1.urdf / a1.urdf / unitree_ros aliengo.urdf).
    let go1 = Model::go1();
    assert!((go1.total_mass() - 13.100529).abs() < 1e-9);
    assert_eq!(
        go1.hip_position(Leg::FR),
        Vector3::new(0.1881, -0.04675, 0.0)
    );
    assert_eq!(
        go1.hip_position(Leg::RL),
        Vector3::new(-0.1881, 0.04675, 0.0)
    );
    assert_eq!(go1.foot_in_calf(Leg::FL), Vector3::new(0.0, 0.0, -0.213));
    assert_eq!(go1.foot_radius(), 0.02);
    assert_eq!(go1.limits().tau_max[2], 35.55);
    assert_eq!(go1.limits().dq_max[0], 30.1);
    assert_eq!(go1.limits().q_min[4], -0.663); // SDK thigh limit, not the URDF's −0.686
    let a1 = Model::a1();
    assert!((a1.total_mass() - 13.741).abs() < 1e-9);
    assert_eq!(a1.hip_position(Leg::FL), Vector3::new(0.1805, 0.047, 0.0));
    assert_eq!(a1.limits().tau_max[7], 33.5);
    let aliengo = Model::aliengo();
    assert_eq!(aliengo.name(), "aliengo");
    assert_eq!(
        aliengo.hip_position(Leg::FR),
        Vector3::new(0.2407, -0.051, 0.0)
    );
    assert_eq!(aliengo.foot_in_calf(Leg::RR), Vector3::new(0.0, 0.0, -0.25));
    assert_eq!(aliengo.limits().tau_max[2], 44.4);
    assert_eq!(aliengo.limits().q_max[0], 1.047);
    // trunk 11.644 + imu 0.001 + 4 × (hip 1.993 + thigh 0.639 + calf 0.207 + foot 0.06
    // + rotors 0.146 + 0.146 + 0.132), all from the URDF's <mass> lines.
    assert!(
        (aliengo.total_mass() - 24.937).abs() < 1e-9,
        "aliengo mass {}",
        aliengo.total_mass()
    );
}

#[test]
fn urdf_position_limits_are_kept_when_loading_urdf() {
    let go1 = Model::from_urdf_str(GO1_URDF).unwrap();
    assert_eq!(go1.limits().q_min[1], -0.686);
    assert_eq!(go1.limits().q_max[1], 4.501);
}

#[test]
fn body_tree_and_legs() {
    assert_eq!(Model::parent_body(0), None);
    assert_eq!(Model::parent_body(1), Some(0));
    assert_eq!(Model::parent_body(3), Some(2));
    assert_eq!(Model::parent_body(4), Some(0));
    assert_eq!(Model::parent_body(13), None);
    for (i, leg) in Leg::ALL.iter().enumerate() {
        assert_eq!(leg.index(), i);
        assert_eq!(Leg::from_index(i), Some(*leg));
        assert_eq!(leg.first_joint(), 3 * i);
    }
    assert_eq!(Leg::from_index(4), None);
}

#[test]
fn standing_configuration_puts_feet_on_the_ground_under_the_thighs() {
    for model in [Model::a1(), Model::go1(), Model::aliengo()] {
        let q = model.standing_configuration(0.3);
        let mut data = Data::new(&model);
        forward_kinematics(&model, &mut data, &q);
        for leg in Leg::ALL {
            let foot = data.foot_position[leg.index()];
            let thigh = data.o_p_body[2 + 3 * leg.index()];
            assert!(
                (foot.z - model.foot_radius()).abs() < 1e-9,
                "{} foot height {}",
                model.name(),
                foot.z
            );
            assert!((foot.x - thigh.x).abs() < 1e-9, "{} foot x", model.name());
            for j in leg.first_joint()..leg.first_joint() + 3 {
                assert!(
                    model.limits().contains(j, q[7 + j]),
                    "{} joint {j} = {} outside limits",
                    model.name(),
                    q[7 + j]
                );
            }
        }
        // Held still, the base needs exactly the robot's weight, and nothing else.
        let g = *compute_generalized_gravity(&model, &mut data, &q);
        assert!((g[2] - 9.81 * model.total_mass()).abs() < 1e-9);
        assert!(g[0].abs() < 1e-12 && g[1].abs() < 1e-12);
    }
    // Unreachable heights are clamped, never NaN.
    let model = Model::go1();
    for h in [-1.0, 0.0, 10.0, f64::NAN] {
        let q = model.standing_configuration(h);
        assert!(q.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn base_point_mass_adds_weight_at_the_right_place() {
    let mut model = Model::go1();
    let before = model.clone();
    let q = model.standing_configuration(0.3);
    let mut data = Data::new(&model);
    let com_before = center_of_mass(&before, &mut data, &q);
    let (extra, at) = (3.0, Vector3::new(0.1, -0.05, 0.12));
    model.add_base_point_mass(extra, at);
    assert!((model.total_mass() - before.total_mass() - extra).abs() < 1e-12);
    let com_after = center_of_mass(&model, &mut data, &q);
    // Base frame = world frame at this q except for the height.
    let at_world = at + Vector3::new(0.0, 0.0, q[2]);
    let expected = (com_before * before.total_mass() + at_world * extra) / model.total_mass();
    assert!((com_after - expected).norm() < 1e-12);
    // Angular inertia about the base grows by m·(|r|² I − r rᵀ).
    let zero = TangentVector::zeros();
    let mut spin = TangentVector::zeros();
    spin[5] = 1.0;
    let tau_before = *rnea(&before, &mut data, &q, &zero, &spin);
    let tau_after = *rnea(&model, &mut data, &q, &zero, &spin);
    let added = extra * (at.x * at.x + at.y * at.y);
    assert!((tau_after[5] - tau_before[5] - added).abs() < 1e-12);
    assert_eq!(
        model.try_add_base_point_mass(-1.0, at),
        Err(ModelError::NonPositiveMass { body: 0 })
    );
    assert_eq!(
        model.try_add_base_point_mass(1.0, Vector3::new(f64::NAN, 0.0, 0.0)),
        Err(ModelError::NonFinite)
    );
}

#[test]
fn collision_hints_cover_trunk_and_feet() {
    let model = Model::go1();
    let feet: Vec<_> = model
        .collisions()
        .filter(|c| matches!(c.geometry, quad_model::description::Geometry::Sphere { .. }))
        .collect();
    assert_eq!(feet.len(), 4);
    for (leg, c) in Leg::ALL.iter().zip(&feet) {
        assert_eq!(c.body, 3 + 3 * leg.index());
        assert_eq!(c.translation, model.foot_in_calf(*leg));
    }
    assert!(model.collisions().any(
        |c| c.body == 0 && matches!(c.geometry, quad_model::description::Geometry::Box { .. })
    ));
}

#[test]
fn bad_urdf_is_a_clear_error() {
    assert!(matches!(
        Model::from_urdf_str("not xml"),
        Err(ModelError::Urdf(_))
    ));
    let renamed = GO1_URDF.replace("FR_calf_joint", "FR_knee_joint");
    match Model::from_urdf_str(&renamed) {
        Err(ModelError::Missing(what)) => assert!(what.contains("FR_calf_joint"), "{what}"),
        other => panic!("expected Missing, got {other:?}"),
    }
    let prismatic = GO1_URDF.replacen(
        r#"name="FR_hip_joint" type="revolute""#,
        r#"name="FR_hip_joint" type="prismatic""#,
        1,
    );
    assert!(matches!(
        Model::from_urdf_str(&prismatic),
        Err(ModelError::NotAQuadruped(_))
    ));
}

/// Joints about −x/−y take the general rotation path (the built-ins only use the +x/+y fast
/// paths); flipping every axis and negating every joint coordinate must give the same robot.
#[test]
fn general_axis_path_agrees_with_the_axis_aligned_one() {
    use quad_model::{
        ConfigVector, compute_foot_bias_accelerations, compute_foot_jacobians, crba,
        jacobian_center_of_mass,
    };
    let flipped_text = GO1_URDF
        .replace(r#"<axis xyz="1 0 0"/>"#, r#"<axis xyz="-1 0 0"/>"#)
        .replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 -1 0"/>"#);
    assert_ne!(flipped_text, GO1_URDF);
    let flipped = Model::from_urdf_str(&flipped_text).unwrap();
    let model = Model::from_urdf_str(GO1_URDF).unwrap();
    let mut q = ConfigVector::zeros();
    let mut v = TangentVector::zeros();
    let mut a = TangentVector::zeros();
    let quat = Vector3::new(0.3_f64, -0.2, 0.5);
    let w = (1.0 - quat.norm_squared()).sqrt();
    q.fixed_rows_mut::<3>(3).copy_from(&quat);
    q[6] = w;
    for i in 0..18 {
        v[i] = 0.3 * ((i as f64) * 1.7).sin();
        a[i] = 2.0 * ((i as f64) * 0.9).cos();
    }
    for j in 0..NJ {
        q[7 + j] = 0.4 * ((j as f64) * 2.3).sin() - 0.2;
    }
    // Negate the joint coordinates for the flipped model.
    let (mut qf, mut vf, mut af) = (q, v, a);
    for j in 0..NJ {
        qf[7 + j] = -q[7 + j];
        vf[6 + j] = -v[6 + j];
        af[6 + j] = -a[6 + j];
    }
    let close = |x: &[f64], y: &[f64], what: &str| {
        let err = x
            .iter()
            .zip(y)
            .fold(0.0_f64, |m, (p, r)| m.max((p - r).abs()));
        assert!(err < 1e-12, "{what}: {err:e}");
    };
    let (mut d, mut df) = (Data::new(&model), Data::new(&flipped));
    let tau = *rnea(&model, &mut d, &q, &v, &a);
    let mut tau_f = *rnea(&flipped, &mut df, &qf, &vf, &af);
    for j in 0..NJ {
        tau_f[6 + j] = -tau_f[6 + j];
    }
    close(tau.as_slice(), tau_f.as_slice(), "rnea");
    let m = *crba(&model, &mut d, &q);
    let mf = *crba(&flipped, &mut df, &qf);
    // M_flipped = P·M·P with P = diag(1₆, −1₁₂).
    for r in 0..18 {
        for c in 0..18 {
            let sign = if (r >= 6) != (c >= 6) { -1.0 } else { 1.0 };
            assert!((m[(r, c)] - sign * mf[(r, c)]).abs() < 1e-12, "M[{r},{c}]");
        }
    }
    compute_foot_jacobians(&model, &mut d, &q);
    compute_foot_jacobians(&flipped, &mut df, &qf);
    compute_foot_bias_accelerations(&model, &mut d, &q, &v);
    compute_foot_bias_accelerations(&flipped, &mut df, &qf, &vf);
    for leg in 0..4 {
        close(
            d.foot_position[leg].as_slice(),
            df.foot_position[leg].as_slice(),
            "foot position",
        );
        close(
            d.foot_bias_acceleration[leg].as_slice(),
            df.foot_bias_acceleration[leg].as_slice(),
            "J̇v",
        );
        close(
            (d.foot_jacobian[leg] * v).as_slice(),
            (df.foot_jacobian[leg] * vf).as_slice(),
            "J v",
        );
    }
    let jc = *jacobian_center_of_mass(&model, &mut d, &q);
    let jcf = *jacobian_center_of_mass(&flipped, &mut df, &qf);
    close((jc * v).as_slice(), (jcf * vf).as_slice(), "J_com v");
}

/// A joint origin rotated about the joint's own axis by φ is the same robot with that joint's
/// angle offset by φ; this exercises the non-identity placement path.
#[test]
fn rotated_joint_placement_equals_an_angle_offset() {
    use quad_model::{ConfigVector, compute_foot_bias_accelerations, compute_foot_jacobians, crba};
    let phi = 0.3;
    let text = GO1_URDF.replace(
        r#"<origin rpy="0 0 0" xyz="0.1881 -0.04675 0"/>"#,
        &format!(r#"<origin rpy="{phi} 0 0" xyz="0.1881 -0.04675 0"/>"#),
    );
    assert_ne!(text, GO1_URDF);
    let rotated = Model::from_urdf_str(&text).unwrap();
    let model = Model::from_urdf_str(GO1_URDF).unwrap();
    assert_ne!(rotated.joint(0).rotation, model.joint(0).rotation);
    let mut q = ConfigVector::zeros();
    q[6] = 1.0;
    let mut v = TangentVector::zeros();
    let mut a = TangentVector::zeros();
    for i in 0..18 {
        v[i] = 0.5 * ((i as f64) * 1.3).cos();
        a[i] = 1.5 * ((i as f64) * 0.7).sin();
    }
    for j in 0..NJ {
        q[7 + j] = 0.5 * ((j as f64) * 1.1).cos() - 0.3;
    }
    let mut q_offset = q;
    q_offset[7] += phi;
    let (mut d, mut dr) = (Data::new(&model), Data::new(&rotated));
    let close = |x: &[f64], y: &[f64], what: &str| {
        let err = x
            .iter()
            .zip(y)
            .fold(0.0_f64, |m, (p, r)| m.max((p - r).abs()));
        assert!(err < 1e-12, "{what}: {err:e}");
    };
    close(
        rnea(&model, &mut d, &q_offset, &v, &a).as_slice(),
        rnea(&rotated, &mut dr, &q, &v, &a).as_slice(),
        "rnea",
    );
    close(
        crba(&model, &mut d, &q_offset).as_slice(),
        crba(&rotated, &mut dr, &q).as_slice(),
        "crba",
    );
    compute_foot_jacobians(&model, &mut d, &q_offset);
    compute_foot_jacobians(&rotated, &mut dr, &q);
    compute_foot_bias_accelerations(&model, &mut d, &q_offset, &v);
    compute_foot_bias_accelerations(&rotated, &mut dr, &q, &v);
    for leg in 0..4 {
        close(
            d.foot_jacobian[leg].as_slice(),
            dr.foot_jacobian[leg].as_slice(),
            "foot Jacobian",
        );
        close(
            d.foot_bias_acceleration[leg].as_slice(),
            dr.foot_bias_acceleration[leg].as_slice(),
            "J̇v",
        );
    }
}

#[test]
fn foot_point_contact_point_is_the_lowest_point_of_the_foot_sphere() {
    use quad_model::{contact_point_from_foot_centre, foot_centre_from_contact_point};
    for model in [Model::a1(), Model::go1(), Model::aliengo()] {
        // Standing on the z = 0 floor: the sphere centre is one radius up, the contact on the floor.
        let q = model.standing_configuration(0.3);
        let mut data = Data::new(&model);
        forward_kinematics(&model, &mut data, &q);
        for leg in Leg::ALL {
            let centre = data.foot_position[leg.index()];
            let contact = contact_point_from_foot_centre(&centre, model.foot_radius());
            assert!(
                contact.z.abs() < 1e-9,
                "{} contact z {}",
                model.name(),
                contact.z
            );
            assert_eq!((contact.x, contact.y), (centre.x, centre.y));
            let back = foot_centre_from_contact_point(&contact, model.foot_radius());
            assert!((back - centre).norm() < 1e-15);
        }
    }
}

#[test]
fn built_in_armature_is_rotor_inertia_times_gear_ratio_squared() {
    // Rotor inertia about its axis, read off the URDFs' `*_rotor` links by hand (Go1: Ixx of the
    // hip rotor, Iyy of thigh and calf rotors; Aliengo: likewise, its calf rotor's Iyy), times
    // the gear ratio squared (6.33 hip and thigh, 9.33 calf). The A1's URDF has no rotor links;
    // it takes Go1's rotors.
    let go1 = [
        1.11842e-4 * 6.33 * 6.33,
        1.11842e-4 * 6.33 * 6.33,
        1.11842e-4 * 9.33 * 9.33,
    ];
    let aliengo = [
        1.38702e-4 * 6.33 * 6.33,
        1.38702e-4 * 6.33 * 6.33,
        1.33031e-4 * 9.33 * 9.33,
    ];
    for (model, per_leg) in [
        (Model::go1(), go1),
        (Model::a1(), go1),
        (Model::aliengo(), aliengo),
    ] {
        for j in 0..NJ {
            let (ours, expected) = (model.armature()[j], per_leg[j % 3]);
            assert!(
                (ours - expected).abs() < 1e-15,
                "{} joint {j}: armature {ours} vs {expected}",
                model.name()
            );
        }
    }
    // The figures the documentation states.
    assert!((go1[0] - 4.4814e-3).abs() < 1e-7 && (go1[2] - 9.7357e-3).abs() < 1e-7);
    assert!((aliengo[0] - 5.5576e-3).abs() < 1e-7 && (aliengo[2] - 1.15802e-2).abs() < 1e-7);
}

#[test]
fn urdf_models_have_zero_armature_until_set() {
    for text in [GO1_URDF, A1_URDF, ALIENGO_URDF] {
        let mut model = Model::from_urdf_str(text).unwrap();
        assert_eq!(model.armature(), &[0.0; NJ]);
        let go1 = *Model::go1().armature();
        model.set_armature(go1).unwrap();
        assert_eq!(model.armature(), &go1);
    }
}

#[test]
fn bad_armature_is_a_clear_error_and_changes_nothing() {
    let mut model = Model::go1();
    let before = *model.armature();
    let mut negative = before;
    negative[4] = -1e-3;
    assert_eq!(
        model.set_armature(negative),
        Err(ModelError::NegativeArmature { joint: 4 })
    );
    let mut nan = before;
    nan[7] = f64::NAN;
    assert_eq!(model.set_armature(nan), Err(ModelError::NonFinite));
    assert_eq!(model.armature(), &before);
}

#[test]
fn leg_inverse_kinematics_puts_the_feet_where_asked_and_gives_their_velocities() {
    for model in [Model::a1(), Model::go1(), Model::aliengo()] {
        let mut data = Data::new(&model);
        let q0 = model.standing_configuration(0.3);
        forward_kinematics(&model, &mut data, &q0);
        let targets: [Vector3<f64>; 4] = core::array::from_fn(|leg| {
            data.foot_position[leg] + Vector3::new(0.03, -0.02, 0.04) * (leg as f64 + 1.0) * 0.5
        });
        let mut q = q0;
        let residual =
            quad_model::solve_feet_positions(&model, &mut data, &mut q, &targets, 20, 1e-12)
                .unwrap();
        assert!(residual < 1e-12, "{}: {residual}", model.name());
        assert_eq!(
            q.fixed_rows::<7>(0),
            q0.fixed_rows::<7>(0),
            "base pose kept"
        );
        forward_kinematics(&model, &mut data, &q);
        for (foot, target) in data.foot_position.iter().zip(&targets) {
            assert!((foot - target).norm() < 1e-12);
        }
        let mut v = TangentVector::zeros();
        v[0] = 0.2;
        v[5] = -0.3;
        let wanted: [Vector3<f64>; 4] =
            core::array::from_fn(|leg| Vector3::new(0.0, 0.1 * leg as f64, -0.05));
        quad_model::compute_foot_jacobians(&model, &mut data, &q);
        quad_model::solve_feet_velocities(&data, &mut v, &wanted).unwrap();
        assert_eq!((v[0], v[5]), (0.2, -0.3), "base twist kept");
        for (jac, want) in data.foot_jacobian.iter().zip(&wanted) {
            assert!((jac * v - want).norm() < 1e-12, "{}", model.name());
        }
    }
}
