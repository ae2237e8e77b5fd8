//! Identities the algorithms must satisfy for any state, checked on random states (proptest) for
//! all three built-in robots: M symmetric positive definite, RNEA = M·a + nle, CRBA columns =
//! RNEA with unit accelerations, J·v = foot velocity, A_g's linear rows = m·J_com, and the
//! integrate/difference round trip; `compute_all_terms` equals its four algorithms bit for bit.

#![allow(clippy::needless_range_loop)] // leg indices address several parallel arrays

use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use quad_model::{
    ConfigVector, Data, Model, NV, TangentVector, compute_all_terms,
    compute_centroidal_momentum_matrix, compute_foot_bias_accelerations, compute_foot_jacobians,
    compute_generalized_gravity, crba, difference, integrate, jacobian_center_of_mass,
    nonlinear_effects, rnea,
};

fn models() -> [Model; 3] {
    [Model::a1(), Model::go1(), Model::aliengo()]
}

fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    let scale = b.iter().chain(a).fold(1.0_f64, |m, x| m.max(x.abs()));
    let err = a
        .iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        err <= tol * scale,
        "{what}: error {err:e} (scale {scale})\n {a:?}\n {b:?}"
    );
}

prop_compose! {
    fn config()(p in prop::array::uniform3(-2.0..2.0f64),
                quat in prop::array::uniform4(-1.0..1.0f64),
                joints in prop::array::uniform12(-3.0..3.0f64)) -> ConfigVector {
        let mut quat = quat;
        let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n < 1e-3 { quat = [0.0, 0.0, 0.0, 1.0]; } else { for x in &mut quat { *x /= n; } }
        let mut q = ConfigVector::zeros();
        q.fixed_rows_mut::<3>(0).copy_from_slice(&p);
        q.fixed_rows_mut::<4>(3).copy_from_slice(&quat);
        q.fixed_rows_mut::<12>(7).copy_from_slice(&joints);
        q
    }
}

prop_compose! {
    fn tangent(bound: f64)(x in prop::collection::vec(-bound..bound, NV)) -> TangentVector {
        TangentVector::from_column_slice(&x)
    }
}

proptest! {
    // Regressions live beside this file (tests/properties.proptest-regressions); naming that
    // place explicitly spares proptest's default lookup, which searches for a lib.rs next to an
    // integration test and warns on every run before falling back to the same file.
    #![proptest_config(ProptestConfig {
        cases: 64,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("proptest-regressions"))),
        ..ProptestConfig::default()
    })]

    #[test]
    fn mass_matrix_is_symmetric_positive_definite(q in config()) {
        for model in models() {
            let mut data = Data::new(&model);
            let m = *crba(&model, &mut data, &q);
            prop_assert_eq!(m, m.transpose());
            let chol = m.cholesky();
            prop_assert!(chol.is_some(), "{}: M not positive definite", model.name());
            // Smallest eigenvalue bounded away from zero (the lightest link still has inertia).
            let l = chol.unwrap().l();
            let min_pivot = (0..NV).map(|i| l[(i, i)]).fold(f64::INFINITY, f64::min);
            prop_assert!(min_pivot > 1e-4, "{}: pivot {min_pivot}", model.name());
        }
    }

    #[test]
    fn rnea_is_mass_matrix_times_acceleration_plus_nonlinear_effects(q in config(), v in tangent(3.0), a in tangent(10.0)) {
        for model in models() {
            let mut data = Data::new(&model);
            let tau = *rnea(&model, &mut data, &q, &v, &a);
            let m = *crba(&model, &mut data, &q);
            let nle = *nonlinear_effects(&model, &mut data, &q, &v);
            assert_close("rnea = M a + nle", tau.as_slice(), (m * a + nle).as_slice(), 1e-10);
        }
    }

    #[test]
    fn crba_columns_equal_rnea_with_unit_accelerations(q in config()) {
        for model in models() {
            let mut data = Data::new(&model);
            let m = *crba(&model, &mut data, &q);
            let g = *compute_generalized_gravity(&model, &mut data, &q);
            let zero = TangentVector::zeros();
            for i in 0..NV {
                let mut e = TangentVector::zeros();
                e[i] = 1.0;
                let col = rnea(&model, &mut data, &q, &zero, &e) - g;
                assert_close("M column", m.column(i).as_slice(), col.as_slice(), 1e-10);
            }
        }
    }

    #[test]
    fn jacobians_are_consistent_with_velocities_and_momentum(q in config(), v in tangent(3.0)) {
        for model in models() {
            let mut data = Data::new(&model);
            compute_foot_jacobians(&model, &mut data, &q);
            let jac = data.foot_jacobian;
            compute_foot_bias_accelerations(&model, &mut data, &q, &v);
            for leg in 0..4 {
                assert_close("J v = foot velocity", (jac[leg] * v).as_slice(), data.foot_velocity[leg].as_slice(), 1e-11);
            }
            let jc = *jacobian_center_of_mass(&model, &mut data, &q);
            let ag = *compute_centroidal_momentum_matrix(&model, &mut data, &q);
            let linear = ag.fixed_rows::<3>(0).into_owned();
            assert_close("A_g linear = m J_com", linear.as_slice(), (jc * model.total_mass()).as_slice(), 1e-11);
        }
    }

    #[test]
    fn foot_bias_acceleration_is_the_derivative_of_jacobian_times_v(q in config(), v in tangent(2.0)) {
        let model = Model::go1();
        let mut data = Data::new(&model);
        compute_foot_bias_accelerations(&model, &mut data, &q, &v);
        let jdv = data.foot_bias_acceleration;
        // Central difference of J(q(t))·v along q(t) = q ⊕ t·v (v constant, so d/dt(Jv) = J̇v).
        let h = 1e-5;
        compute_foot_jacobians(&model, &mut data, &integrate(&q, &(v * h)));
        let plus = data.foot_jacobian;
        compute_foot_jacobians(&model, &mut data, &integrate(&q, &(v * -h)));
        let minus = data.foot_jacobian;
        for leg in 0..4 {
            let fd: Vector3<f64> = (plus[leg] * v - minus[leg] * v) / (2.0 * h);
            assert_close("J̇v vs finite difference", jdv[leg].as_slice(), fd.as_slice(), 1e-6);
        }
    }

    #[test]
    fn integrate_and_difference_round_trip(q0 in config(), v in tangent(1.0)) {
        // |ω| < π keeps the SE(3) logarithm on its principal branch.
        let q1 = integrate(&q0, &v);
        let back = difference(&q0, &q1);
        assert_close("difference(q, q ⊕ v) = v", back.as_slice(), v.as_slice(), 1e-10);
        let q2 = integrate(&q0, &difference(&q0, &q1));
        let same_sign = q2.fixed_rows::<4>(3).dot(&q1.fixed_rows::<4>(3)) > 0.0;
        prop_assert!(same_sign);
        assert_close("q0 ⊕ (q1 ⊖ q0) = q1", q2.as_slice(), q1.as_slice(), 1e-10);
        let n = q1.fixed_rows::<4>(3).norm();
        prop_assert!((n - 1.0).abs() < 1e-12, "quaternion norm {n}");
    }

    #[test]
    fn compute_all_terms_is_bit_identical_to_the_four_algorithms_in_turn(q in config(), v in tangent(3.0)) {
        for model in models() {
            let mut each = Data::new(&model);
            compute_foot_jacobians(&model, &mut each, &q);
            compute_foot_bias_accelerations(&model, &mut each, &q, &v);
            crba(&model, &mut each, &q);
            nonlinear_effects(&model, &mut each, &q, &v);
            let mut all = Data::new(&model);
            compute_all_terms(&model, &mut all, &q, &v);
            prop_assert_eq!(all.foot_position, each.foot_position);
            prop_assert_eq!(all.foot_jacobian, each.foot_jacobian);
            prop_assert_eq!(all.foot_velocity, each.foot_velocity);
            prop_assert_eq!(all.foot_bias_acceleration, each.foot_bias_acceleration);
            prop_assert_eq!(all.m, each.m);
            prop_assert_eq!(all.nle, each.nle);
        }
    }
}
