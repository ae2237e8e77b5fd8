//! quad_model against Pinocchio 4.1 on A1, Go1 and Aliengo: every algorithm, 100 random
//! configurations, velocities and accelerations per robot, for the model loaded from the URDFs in
//! firmware/model/urdf/ *and* for the built-in parameter sets. (Aliengo's URDF is written from its
//! built-in records by the export_urdf tool; its Pinocchio run still checks the whole of quad_model's
//! dynamics, and the URDF-loaded model checks the loader on that file.)
//!
//! The data (tests/data/ROBOT.json) is written by tools/pinocchio/generate_reference.py, already
//! permuted from Pinocchio's joint order (FL, FR, RL, RR) into Unitree's (FR, FL, RR, RL);
//! tools/pinocchio/check_reference.sh regenerates it and fails if it no longer matches.
//!
//! Armature: the reference data's main cases are Pinocchio's model of the URDF, whose armature is
//! zero, so the built-in models (which carry their rotors' armature) are compared with their
//! armature set to zero; `armature_cases` hold RNEA and M with Pinocchio's `model.armature` set
//! (a different value per joint), compared with the URDF-loaded and built-in models given that
//! same armature.
//!
//! Tolerance: for each quantity, `max |ours − pinocchio| ≤ 1e-9 · max |pinocchio|` (relative
//! to the quantity's largest entry, with no floor, so small quantities such as foot positions or
//! CoM Jacobian products are held to the same relative standard as torques).

use nalgebra::{SMatrix, Vector3};
use quad_model::{
    ConfigVector, Data, Model, NJ, NV, TangentVector, center_of_mass,
    compute_centroidal_momentum_matrix, compute_foot_bias_accelerations, compute_foot_jacobians,
    compute_generalized_gravity, crba, difference, forward_kinematics, integrate,
    jacobian_center_of_mass, nonlinear_effects, rnea,
};
use serde_json::Value;

const TOLERANCE: f64 = 1e-9;

fn reference(robot: &str) -> Value {
    let text = match robot {
        "a1" => include_str!("data/a1.json"),
        "go1" => include_str!("data/go1.json"),
        "aliengo" => include_str!("data/aliengo.json"),
        _ => unreachable!(),
    };
    serde_json::from_str(text).expect("reference JSON parses")
}

fn urdf_model(robot: &str) -> Model {
    let text = match robot {
        "a1" => include_str!("../urdf/a1.urdf"),
        "go1" => include_str!("../urdf/go1.urdf"),
        "aliengo" => include_str!("../urdf/aliengo.urdf"),
        _ => unreachable!(),
    };
    Model::from_urdf_str(text).expect("URDF loads")
}

fn numbers(case: &Value, key: &str) -> Vec<f64> {
    case[key]
        .as_array()
        .unwrap_or_else(|| panic!("reference lacks {key}"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// Asserts the tolerance and returns the scaled error (for the summary line).
fn check(what: &str, case: usize, ours: &[f64], reference: &[f64]) -> f64 {
    // The tiny floor only keeps an all-zero quantity from dividing by zero.
    let scale = reference
        .iter()
        .fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()));
    check_scaled(what, case, ours, reference, scale)
}

/// [`check`] with an explicit scale (for differences of stored quantities, whose rounding
/// is relative to the operands, not to the difference).
fn check_scaled(what: &str, case: usize, ours: &[f64], reference: &[f64], scale: f64) -> f64 {
    assert_eq!(ours.len(), reference.len(), "{what}: length");
    let err = ours
        .iter()
        .zip(reference)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        err <= TOLERANCE * scale,
        "{what}, case {case}: max error {err:e} > {TOLERANCE:e}·{scale}\n ours {ours:?}\n pin  {reference:?}"
    );
    err / scale
}

fn row_major<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<f64> {
    let mut out = Vec::with_capacity(R * C);
    for r in 0..R {
        for c in 0..C {
            out.push(m[(r, c)]);
        }
    }
    out
}

fn stacked(v: &[Vector3<f64>; 4]) -> Vec<f64> {
    v.iter().flat_map(|p| p.iter().copied()).collect()
}

/// `model` with zero armature: the main reference cases are for Pinocchio's URDF model, which
/// has none.
fn without_armature(mut model: Model) -> Model {
    model
        .set_armature([0.0; NJ])
        .expect("zero armature is valid");
    model
}

fn compare(model: &Model, robot: &str, label: &str) {
    assert_eq!(
        model.armature(),
        &[0.0; NJ],
        "{label}: reference is armature-free"
    );
    let doc = reference(robot);
    let total_mass = doc["total_mass"].as_f64().unwrap();
    assert!(
        (model.total_mass() - total_mass).abs() <= TOLERANCE * total_mass,
        "{label}: total mass"
    );
    let cases = doc["cases"].as_array().unwrap();
    assert!(cases.len() >= 100, "at least 100 cases");
    let mut data = Data::new(model);
    let mut worst = 0.0_f64;
    let mut lie_cases = 0;
    for (i, case) in cases.iter().enumerate() {
        let q = ConfigVector::from_column_slice(&numbers(case, "q"));
        let v = TangentVector::from_column_slice(&numbers(case, "v"));
        let a = TangentVector::from_column_slice(&numbers(case, "a"));
        let w = &mut worst;
        let mut chk = |what: &str, ours: &[f64], key: &str| {
            *w = w.max(check(
                &format!("{label} {what}"),
                i,
                ours,
                &numbers(case, key),
            ))
        };

        chk("rnea", rnea(model, &mut data, &q, &v, &a).as_slice(), "tau");
        chk(
            "nonlinear effects",
            nonlinear_effects(model, &mut data, &q, &v).as_slice(),
            "nle",
        );
        chk(
            "gravity",
            compute_generalized_gravity(model, &mut data, &q).as_slice(),
            "g",
        );

        forward_kinematics(model, &mut data, &q);
        chk(
            "foot positions (FK)",
            &stacked(&data.foot_position),
            "foot_position",
        );
        compute_foot_bias_accelerations(model, &mut data, &q, &v);
        chk(
            "foot velocities",
            &stacked(&data.foot_velocity),
            "foot_velocity",
        );
        chk(
            "J̇·v",
            &stacked(&data.foot_bias_acceleration),
            "foot_bias_acceleration",
        );
        chk(
            "foot positions (J̇v pass)",
            &stacked(&data.foot_position),
            "foot_position",
        );
        compute_foot_jacobians(model, &mut data, &q);
        let ja: Vec<f64> = data
            .foot_jacobian
            .iter()
            .flat_map(|j| (j * a).iter().copied().collect::<Vec<_>>())
            .collect();
        chk("foot Jacobians · a", &ja, "foot_jacobian_a");
        chk(
            "foot positions (Jacobian pass)",
            &stacked(&data.foot_position),
            "foot_position",
        );

        let com = center_of_mass(model, &mut data, &q);
        chk("CoM", com.as_slice(), "com");
        let jc = *jacobian_center_of_mass(model, &mut data, &q);
        chk("CoM Jacobian · a", (jc * a).as_slice(), "com_jacobian_a");
        chk("CoM (Jacobian pass)", data.com.as_slice(), "com");
        let ag = *compute_centroidal_momentum_matrix(model, &mut data, &q);
        chk(
            "A_g · a",
            (ag * a).as_slice(),
            "centroidal_momentum_matrix_a",
        );

        if case.get("integrate_q_v").is_some() {
            lie_cases += 1;
            chk("integrate", integrate(&q, &v).as_slice(), "integrate_q_v");
            let next =
                ConfigVector::from_column_slice(&numbers(&cases[(i + 1) % cases.len()], "q"));
            chk(
                "difference",
                difference(&q, &next).as_slice(),
                "difference_q_next",
            );
        }
        // M·a = τ − nle checks every case's mass matrix along a random direction.
        let m = *crba(model, &mut data, &q);
        let tau: Vec<f64> = numbers(case, "tau");
        let nle: Vec<f64> = numbers(case, "nle");
        let ma: Vec<f64> = tau.iter().zip(&nle).map(|(t, n)| t - n).collect();
        let scale = tau
            .iter()
            .chain(&nle)
            .fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()));
        *w = w.max(check_scaled(
            &format!("{label} M·a"),
            i,
            (m * a).as_slice(),
            &ma,
            scale,
        ));
    }
    assert!(lie_cases >= 20, "integrate/difference cases present");

    let full = doc["full"].as_array().unwrap();
    assert!(!full.is_empty());
    for entry in full {
        let i = entry["case"].as_u64().unwrap() as usize;
        let q = ConfigVector::from_column_slice(&numbers(&cases[i], "q"));
        let w = &mut worst;
        let mut chk = |what: &str, ours: &[f64], key: &str| {
            *w = w.max(check(
                &format!("{label} {what}"),
                i,
                ours,
                &numbers(entry, key),
            ))
        };
        let m: SMatrix<f64, NV, NV> = *crba(model, &mut data, &q);
        chk("M (full)", &row_major(&m), "m");
        compute_foot_jacobians(model, &mut data, &q);
        let j: Vec<f64> = data.foot_jacobian.iter().flat_map(row_major).collect();
        chk("foot Jacobians (full)", &j, "foot_jacobian");
        chk(
            "CoM Jacobian (full)",
            &row_major(jacobian_center_of_mass(model, &mut data, &q)),
            "com_jacobian",
        );
        chk(
            "A_g (full)",
            &row_major(compute_centroidal_momentum_matrix(model, &mut data, &q)),
            "centroidal_momentum_matrix",
        );
    }
    println!(
        "{label}: {} cases, worst scaled error {worst:.3e}",
        cases.len()
    );
}

/// RNEA and M of `model` given the reference's armature, against Pinocchio with the same
/// `model.armature`; returns the worst scaled error.
fn compare_with_armature(mut model: Model, robot: &str, label: &str) -> f64 {
    let doc = reference(robot);
    let armature: [f64; NJ] = numbers(&doc, "armature")
        .try_into()
        .expect("12 armature values");
    model
        .set_armature(armature)
        .expect("reference armature is valid");
    let cases = doc["cases"].as_array().unwrap();
    let entries = doc["armature_cases"].as_array().unwrap();
    assert!(!entries.is_empty(), "{label}: armature cases present");
    let mut data = Data::new(&model);
    let mut worst = 0.0_f64;
    for entry in entries {
        let i = entry["case"].as_u64().unwrap() as usize;
        let q = ConfigVector::from_column_slice(&numbers(&cases[i], "q"));
        let v = TangentVector::from_column_slice(&numbers(&cases[i], "v"));
        let a = TangentVector::from_column_slice(&numbers(&cases[i], "a"));
        let tau = rnea(&model, &mut data, &q, &v, &a);
        let what = format!("{label} rnea with armature");
        worst = worst.max(check(&what, i, tau.as_slice(), &numbers(entry, "tau")));
        let m = *crba(&model, &mut data, &q);
        let what = format!("{label} M with armature");
        worst = worst.max(check(&what, i, &row_major(&m), &numbers(entry, "m")));
    }
    worst
}

#[test]
fn armature_enters_rnea_and_crba_as_in_pinocchio() {
    for robot in ["a1", "go1", "aliengo"] {
        let built_in = Model::built_in_description(robot).unwrap().build().unwrap();
        for (model, label) in [(urdf_model(robot), "URDF"), (built_in, "built-in")] {
            let worst = compare_with_armature(model, robot, &format!("{robot} ({label})"));
            println!("{robot} ({label}) with armature: worst scaled error {worst:.3e}");
        }
    }
    // The check can fail: the armature's torque belongs to each joint's own acceleration.
    let doc = reference("go1");
    let entry = &doc["armature_cases"][0];
    let rnea_without_armature = {
        let model = urdf_model("go1");
        let mut data = Data::new(&model);
        let case = &doc["cases"][0];
        let (q, v, a) = (
            ConfigVector::from_column_slice(&numbers(case, "q")),
            TangentVector::from_column_slice(&numbers(case, "v")),
            TangentVector::from_column_slice(&numbers(case, "a")),
        );
        *rnea(&model, &mut data, &q, &v, &a)
    };
    let gap = rnea_without_armature
        .iter()
        .zip(numbers(entry, "tau"))
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        gap > 1e-4,
        "armature cases differ from armature-free RNEA ({gap:e})"
    );
}

#[test]
fn go1_from_urdf_matches_pinocchio() {
    compare(&urdf_model("go1"), "go1", "go1 (URDF)");
}

#[test]
fn go1_built_in_matches_pinocchio() {
    compare(&without_armature(Model::go1()), "go1", "go1 (built-in)");
}

#[test]
fn a1_from_urdf_matches_pinocchio() {
    compare(&urdf_model("a1"), "a1", "a1 (URDF)");
}

#[test]
fn a1_built_in_matches_pinocchio() {
    compare(&without_armature(Model::a1()), "a1", "a1 (built-in)");
}

#[test]
fn aliengo_from_urdf_matches_pinocchio() {
    compare(&urdf_model("aliengo"), "aliengo", "aliengo (URDF)");
}

#[test]
fn aliengo_built_in_matches_pinocchio() {
    compare(
        &without_armature(Model::aliengo()),
        "aliengo",
        "aliengo (built-in)",
    );
}
