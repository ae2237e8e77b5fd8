//! PD error dynamics A_m and the Lyapunov matrix P of the CLF V = ηᵀPη (paper §III-C).
//!
//! With η = [e; ė] over the n generalized (tangent) coordinates and μ = −K_P e − K_D ė,
//! η̇ = A_m η with A_m = [[0, I], [−K_P, −K_D]]. P solves A_mᵀP + P A_m = −Q_L.
//!
//! Why two solvers: the gains and Q_L of the controller are diagonal per coordinate, and then
//! the equation decouples into n independent 2 x 2 equations with a closed-form solution
//! ([`lyapunov_block`]), which is what the controller uses (exact, cheap, no iteration at start-up
//! on a microcontroller). [`solve_lyapunov`] is a general solver (matrix-sign-function Newton
//! iteration) for any Hurwitz A and symmetric Q; the tests check that both agree and that the
//! residual of the equation vanishes, so the closed form is verified independently.
#![allow(non_snake_case)]

use nalgebra::SMatrix;

/// Why a Lyapunov solve failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LyapunovError {
    /// A gain or weight is not strictly positive (then A_m is not Hurwitz or Q_L not PD).
    NotPositive,
    /// A matrix in the iteration was singular (A has an eigenvalue on the imaginary axis).
    Singular,
    /// The iteration did not converge in the allowed number of steps.
    NotConverged,
}

/// P block of one coordinate with gains (k_p, k_d) and Q_L = diag(q_pos, q_vel):
/// returns (p_ee, p_ed, p_dd) with P = [[p_ee, p_ed], [p_ed, p_dd]].
///
/// From AᵀP + PA = −Q with A = [[0, 1], [−k_p, −k_d]]:
/// −2 k_p p_ed = −q_pos, 2 p_ed − 2 k_d p_dd = −q_vel, p_ee − k_d p_ed − k_p p_dd = 0.
pub fn lyapunov_block(
    k_p: f64,
    k_d: f64,
    q_pos: f64,
    q_vel: f64,
) -> Result<(f64, f64, f64), LyapunovError> {
    let all_positive = [k_p, k_d, q_pos, q_vel]
        .iter()
        .all(|v| v.is_finite() && *v > 0.0);
    if !all_positive {
        return Err(LyapunovError::NotPositive);
    }
    let p_ed = q_pos / (2.0 * k_p);
    let p_dd = (2.0 * p_ed + q_vel) / (2.0 * k_d);
    let p_ee = k_p * p_dd + k_d * p_ed;
    Ok((p_ee, p_ed, p_dd))
}

/// The decay rate of V = ηᵀPη that the PD law μ = −K_P e − K_D ė itself guarantees (1/s), for
/// diagonal gains and Q_L over n coordinates: per coordinate the smallest root λ of
/// det(Q − λP) = 0 (the smallest generalized eigenvalue of (Q, P), so −V̇ = ηᵀQη ≥ λV), then the
/// minimum over coordinates. The slices must have equal lengths.
pub fn pd_decay_rate(
    k_p: &[f64],
    k_d: &[f64],
    q_pos: &[f64],
    q_vel: &[f64],
) -> Result<f64, LyapunovError> {
    let mut rate = f64::INFINITY;
    for (i, &k_p_i) in k_p.iter().enumerate() {
        let (p_ee, p_ed, p_dd) = lyapunov_block(k_p_i, k_d[i], q_pos[i], q_vel[i])?;
        let (q1, q2) = (q_pos[i], q_vel[i]);
        let a = p_ee * p_dd - p_ed * p_ed;
        let b = q1 * p_dd + q2 * p_ee;
        let c = q1 * q2;
        let disc = libm::sqrt((b * b - 4.0 * a * c).max(0.0));
        rate = rate.min((b - disc) / (2.0 * a));
    }
    Ok(rate)
}

/// A_m = [[0, I], [−diag(k_p), −diag(k_d)]] for n coordinates (M = 2n).
pub fn assemble_a_m<const M: usize>(k_p: &[f64], k_d: &[f64]) -> SMatrix<f64, M, M> {
    let n = M / 2;
    let mut a = SMatrix::<f64, M, M>::zeros();
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        a[(n + i, i)] = -k_p[i];
        a[(n + i, n + i)] = -k_d[i];
    }
    a
}

/// P for diagonal gains and Q_L = diag(q_pos, q_vel), assembled from the 2 x 2 blocks.
pub fn lyapunov_diagonal<const M: usize>(
    k_p: &[f64],
    k_d: &[f64],
    q_pos: &[f64],
    q_vel: &[f64],
) -> Result<SMatrix<f64, M, M>, LyapunovError> {
    let n = M / 2;
    let mut p = SMatrix::<f64, M, M>::zeros();
    for i in 0..n {
        let (p_ee, p_ed, p_dd) = lyapunov_block(k_p[i], k_d[i], q_pos[i], q_vel[i])?;
        p[(i, i)] = p_ee;
        p[(i, n + i)] = p_ed;
        p[(n + i, i)] = p_ed;
        p[(n + i, n + i)] = p_dd;
    }
    Ok(p)
}

/// General solve of AᵀP + PA = −Q for Hurwitz A by the Newton iteration of the matrix sign
/// function: A_{k+1} = ½(A_k + A_k⁻¹), Q_{k+1} = ½(Q_k + A_k⁻ᵀ Q_k A_k⁻¹); A_k → −I and
/// P = ½ lim Q_k. Quadratic convergence; no allocation (fixed-size LU).
pub fn solve_lyapunov<const M: usize>(
    a: &SMatrix<f64, M, M>,
    q: &SMatrix<f64, M, M>,
    max_iterations: usize,
) -> Result<SMatrix<f64, M, M>, LyapunovError> {
    let mut ak = *a;
    let mut qk = *q;
    for _ in 0..max_iterations {
        let Some(inv) = ak.try_inverse() else {
            return Err(LyapunovError::Singular);
        };
        let a_next = (ak + inv) * 0.5;
        let q_next = (qk + inv.transpose() * qk * inv) * 0.5;
        let change = (a_next - ak).amax();
        ak = a_next;
        qk = q_next;
        if change <= 1e-13 * (1.0 + ak.amax()) {
            // Converged to −I only if A was Hurwitz.
            let deviation = (ak + SMatrix::<f64, M, M>::identity()).amax();
            if deviation > 1e-8 {
                return Err(LyapunovError::NotPositive);
            }
            let p = qk * 0.5;
            return Ok((p + p.transpose()) * 0.5);
        }
    }
    Err(LyapunovError::NotConverged)
}

/// max |AᵀP + PA + Q| (zero for an exact solution).
pub fn lyapunov_residual<const M: usize>(
    a: &SMatrix<f64, M, M>,
    p: &SMatrix<f64, M, M>,
    q: &SMatrix<f64, M, M>,
) -> f64 {
    (a.transpose() * p + p * a + q).amax()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_and_general_solver_agree_with_zero_residual() {
        const M: usize = 36;
        let n = M / 2;
        let k_p: [f64; 18] = core::array::from_fn(|i| 50.0 + 37.0 * i as f64);
        let k_d: [f64; 18] = core::array::from_fn(|i| 5.0 + 1.3 * i as f64);
        let q_pos: [f64; 18] = core::array::from_fn(|i| 1.0 + 0.5 * i as f64);
        let q_vel: [f64; 18] = core::array::from_fn(|i| 0.5 + 0.1 * i as f64);
        let a = assemble_a_m::<M>(&k_p, &k_d);
        let mut q = SMatrix::<f64, M, M>::zeros();
        for i in 0..n {
            q[(i, i)] = q_pos[i];
            q[(n + i, n + i)] = q_vel[i];
        }
        let p_block = lyapunov_diagonal::<M>(&k_p, &k_d, &q_pos, &q_vel).unwrap();
        let p_general = solve_lyapunov(&a, &q, 100).unwrap();
        let scale = p_block.amax();
        assert!(lyapunov_residual(&a, &p_block, &q) < 1e-9 * scale);
        assert!(lyapunov_residual(&a, &p_general, &q) < 1e-8 * scale);
        assert!((p_block - p_general).amax() < 1e-9 * scale);
        // P must be positive definite for V to be a Lyapunov function.
        assert!(p_block.cholesky().is_some());
    }

    #[test]
    fn general_solver_handles_coupled_gains() {
        // Non-diagonal K_P, K_D (coupled coordinates) and a full Q.
        const M: usize = 6;
        let mut a = SMatrix::<f64, M, M>::zeros();
        let kp = nalgebra::Matrix3::new(40.0, 5.0, 0.0, 5.0, 30.0, 2.0, 0.0, 2.0, 20.0);
        let kd = nalgebra::Matrix3::new(8.0, 1.0, 0.0, 1.0, 6.0, 0.5, 0.0, 0.5, 4.0);
        a.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&nalgebra::Matrix3::identity());
        a.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-kp));
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-kd));
        let b = SMatrix::<f64, M, M>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 * 0.1);
        let q = b * b.transpose() + SMatrix::<f64, M, M>::identity();
        let p = solve_lyapunov(&a, &q, 100).unwrap();
        assert!(lyapunov_residual(&a, &p, &q) < 1e-9 * p.amax());
    }

    #[test]
    fn unstable_or_bad_gains_are_rejected() {
        assert_eq!(
            lyapunov_block(0.0, 1.0, 1.0, 1.0),
            Err(LyapunovError::NotPositive)
        );
        assert_eq!(
            lyapunov_block(1.0, f64::NAN, 1.0, 1.0),
            Err(LyapunovError::NotPositive)
        );
        let a = nalgebra::Matrix2::new(0.0, 1.0, 1.0, -1.0); // eigenvalues of both signs
        let q = nalgebra::Matrix2::identity();
        assert!(solve_lyapunov(&a, &q, 100).is_err());
    }
}
