//! The error coordinates and the CLF: η uses the SO(3) log for the base orientation, P solves
//! the Lyapunov equation of the configured gains (checked against the general solver and by its
//! residual), and the CLF row of the QP is exactly Ψ_clf = V̇ + λV evaluated at the solution.

use mra_wbc::formulation::{ClfTerms, ROW_CLF, X_SLACK};
use mra_wbc::lyapunov::{assemble_a_m, lyapunov_residual, solve_lyapunov};
use mra_wbc::testbed::Scenario;
use mra_wbc::{MraWbc, WbcReference, WbcSettings};
use nalgebra::{SMatrix, UnitQuaternion, Vector3};
use quad_model::Model;

#[test]
fn orientation_error_is_the_rotation_vector_not_an_euler_difference() {
    let model = Model::go1();
    let q_opt = model.standing_configuration(0.3);
    let reference = WbcReference::standing(q_opt, 100.0);
    // A large rotation about a skew axis, where Euler-angle differences are far from the
    // rotation vector.
    let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
    let angle = 1.2;
    let rot = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
    let mut q = q_opt;
    q[3] = rot.i;
    q[4] = rot.j;
    q[5] = rot.k;
    q[6] = rot.w;
    let eta = MraWbc::tracking_error(&q, &quad_model::TangentVector::zeros(), &reference);
    let e_rot = Vector3::new(eta[3], eta[4], eta[5]);
    assert!(
        (e_rot - axis * angle).norm() < 1e-9,
        "got {e_rot:?}, want {:?}",
        axis * angle
    );
    let (roll, pitch, yaw) = rot.euler_angles();
    assert!(
        (Vector3::new(roll, pitch, yaw) - e_rot).norm() > 0.1,
        "the test rotation must distinguish the two"
    );
}

#[test]
fn p_solves_the_lyapunov_equation_of_the_configured_gains() {
    let mut model = Model::go1();
    model.add_base_point_mass(7.0, Vector3::zeros());
    let settings = WbcSettings::default();
    let wbc = MraWbc::new(&model, settings.clone()).unwrap();
    let p = wbc.p_mat();
    let a_m = assemble_a_m::<36>(&settings.k_p, &settings.k_d);
    let mut q_l = SMatrix::<f64, 36, 36>::zeros();
    for i in 0..18 {
        q_l[(i, i)] = settings.q_l_pos[i];
        q_l[(18 + i, 18 + i)] = settings.q_l_vel[i];
    }
    let residual = lyapunov_residual(&a_m, p, &q_l);
    assert!(residual < 1e-9 * p.amax(), "residual {residual}");
    let general = solve_lyapunov(&a_m, &q_l, 100).unwrap();
    assert!((general - p).amax() < 1e-8 * p.amax());
    assert!(p.cholesky().is_some(), "P must be positive definite");
    // The PD law's decay rate bounds λ from above as configured (0.8 of it by default).
    let lambda = wbc.clf_rate();
    assert!(lambda > 0.0);
    let pd = |eta: &SMatrix<f64, 36, 1>| eta.dot(&(q_l * eta)) / eta.dot(&(p * eta));
    for k in 0..36 {
        let mut eta = SMatrix::<f64, 36, 1>::zeros();
        eta[k] = 1.0;
        assert!(
            pd(&eta) >= lambda,
            "coordinate {k}: PD rate {} below λ {lambda}",
            pd(&eta)
        );
    }
}

#[test]
fn clf_row_is_psi_at_the_solution() {
    let mut s = Scenario::new(false, WbcSettings::default(), 4);
    s.reference.q_opt[2] += 0.03;
    let mut checked = 0;
    for _ in 0..400 {
        let (q, v) = (s.plant.q, s.plant.v);
        let out = s.step();
        let eta = MraWbc::tracking_error(&q, &v, &s.reference);
        let clf = ClfTerms::new(s.wbc.p_mat(), &eta);
        let mu = nalgebra::SVector::<f64, 18>::from_column_slice(&out.diagnostics.mu);
        let psi = clf.psi(&mu, s.wbc.clf_rate());
        assert!((psi - out.diagnostics.psi_clf).abs() <= 1e-9 * (1.0 + psi.abs()));
        // The QP's CLF row is normalized (so δ is an acceleration), and without slack the
        // solution meets Ψ ≤ 0.
        let qp = s.wbc.last_qp();
        let mut row = qp.c_in.column(ROW_CLF).into_owned();
        row[X_SLACK] = 0.0;
        assert!((row.norm() - 1.0).abs() < 1e-9, "CLF row is normalized");
        if out.diagnostics.clf_slack == 0.0 {
            assert!(psi <= 1e-7 * (1.0 + clf.v), "Ψ {psi} > 0 without slack");
            checked += 1;
        }
    }
    assert!(checked > 300);
}

#[test]
fn clf_terms_are_the_papers_v_dot_with_explicit_d_and_g() {
    // V̇ = ηᵀ(PD + DᵀP)η + 2ηᵀPGμ with D = [[0, I], [0, 0]] and G = [0; I] written out as
    // matrices, independently of the shortcut ClfTerms takes; and V̇ is the time derivative of
    // V = ηᵀPη along η̇ = Dη + Gμ (central difference, exact for a quadratic up to rounding).
    let mut model = Model::go1();
    model.add_base_point_mass(7.0, Vector3::zeros());
    let wbc = MraWbc::new(&model, WbcSettings::default()).unwrap();
    let p = wbc.p_mat();
    let mut d_mat = SMatrix::<f64, 36, 36>::zeros();
    let mut g_mat = SMatrix::<f64, 36, 18>::zeros();
    for i in 0..18 {
        d_mat[(i, 18 + i)] = 1.0;
        g_mat[(18 + i, i)] = 1.0;
    }
    let mut rng = mra_wbc::testbed::SplitMix64(17);
    for _ in 0..50 {
        let eta = SMatrix::<f64, 36, 1>::from_fn(|_, _| rng.symmetric());
        let mu = SMatrix::<f64, 18, 1>::from_fn(|_, _| 5.0 * rng.symmetric());
        let v_dot = (eta.transpose() * (p * d_mat + d_mat.transpose() * p) * eta)[0]
            + 2.0 * (eta.transpose() * p * g_mat * mu)[0];
        let clf = ClfTerms::new(p, &eta);
        let scale = 1.0 + v_dot.abs();
        assert!((clf.v - eta.dot(&(p * eta))).abs() <= 1e-12 * (1.0 + clf.v));
        assert!(
            (clf.psi(&mu, 0.0) - v_dot).abs() <= 1e-10 * scale,
            "Ψ(λ = 0) {} vs V̇ {v_dot}",
            clf.psi(&mu, 0.0)
        );
        let lambda = 7.5;
        assert!((clf.psi(&mu, lambda) - (v_dot + lambda * clf.v)).abs() <= 1e-10 * scale);
        let eta_dot = d_mat * eta + g_mat * mu;
        let v_at = |h: f64| {
            let e = eta + eta_dot * h;
            e.dot(&(p * e))
        };
        let h = 1e-4;
        let fd = (v_at(h) - v_at(-h)) / (2.0 * h);
        assert!(
            (fd - v_dot).abs() <= 1e-6 * scale,
            "finite difference {fd} vs {v_dot}"
        );
    }
}

#[test]
fn default_lambda_is_the_configured_fraction_of_the_pd_decay_rate() {
    // Under the PD law V̇ = −ηᵀQ_Lη, so V decays at least at min ηᵀQ_Lη / ηᵀPη. P and Q_L are
    // block diagonal in (e_k, ė_k), so the minimum is over the 2 x 2 blocks; sampled finely over
    // the directions of each block, it must equal λ / 0.8 (the default fraction) and never be
    // below it.
    let mut model = Model::go1();
    model.add_base_point_mass(7.0, Vector3::zeros());
    let settings = WbcSettings::default();
    assert_eq!(settings.clf_rate, mra_wbc::ClfRate::FractionOfPd(0.8));
    let wbc = MraWbc::new(&model, settings.clone()).unwrap();
    let p = wbc.p_mat();
    let pd_rate = wbc.clf_rate() / 0.8;
    let mut sampled_min = f64::INFINITY;
    for k in 0..18 {
        let (p_ee, p_ed, p_dd) = (p[(k, k)], p[(k, 18 + k)], p[(18 + k, 18 + k)]);
        let (q1, q2) = (settings.q_l_pos[k], settings.q_l_vel[k]);
        for s in 0..20_000 {
            let angle = core::f64::consts::PI * s as f64 / 20_000.0;
            let (a, b) = (angle.cos(), angle.sin());
            let ratio =
                (q1 * a * a + q2 * b * b) / (p_ee * a * a + 2.0 * p_ed * a * b + p_dd * b * b);
            assert!(
                ratio >= pd_rate * (1.0 - 1e-12),
                "coordinate {k}: {ratio} < {pd_rate}"
            );
            sampled_min = sampled_min.min(ratio);
        }
    }
    assert!(
        (sampled_min - pd_rate).abs() <= 1e-6 * pd_rate,
        "sampled PD rate {sampled_min} vs {pd_rate}"
    );
}
