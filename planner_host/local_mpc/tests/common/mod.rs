//! Shared harness of the local MPC tests: the crate's fixtures (a Go1 trotting closed loop on
//! the MPC's own prediction model, also what the benchmark runs) and the checks of a plan.
#![allow(dead_code)]

pub use local_mpc::fixtures::*;
use local_mpc::layout::QJ;
use local_mpc::*;
use nalgebra::Vector3;
use quad_model::Model;

/// The Go1 trotting on the flat floor from the origin at velocity `v` (m/s), with `settings`.
pub fn flat_trot(v: Vector3<f64>, settings: LocalMpcSettings) -> Harness {
    Harness::new(flat_floor(), 0.0, 0.0, v, settings)
}

/// Runs `updates` closed-loop updates, each of which must solve, advancing after each.
pub fn walk(h: &mut Harness, updates: usize) {
    for _ in 0..updates {
        assert_eq!(h.update().status, UpdateStatus::Solved);
        h.advance();
    }
}

/// The plan honours its own constraints: swing-foot height bands along the swing paths at every
/// swing node, and joint limits at every node after the first.
pub fn assert_swing_heights_and_joint_limits(plan: &LocalPlan, model: &Model, band_m: f64) {
    let n = plan.modes.len();
    for k in 1..=n {
        for leg in 0..4 {
            if plan.modes[k - 1][leg] {
                continue;
            }
            let t_k = plan.times_s[k];
            let mid = 0.5 * (plan.times_s[k - 1] + t_k);
            let Some(sw) = plan.contacts.swing_at(leg, mid) else {
                continue;
            };
            let touchdown = if k == n {
                plan.contacts.in_contact(leg, t_k)
            } else {
                plan.modes[k][leg]
            };
            let z_ref = if touchdown {
                sw.touchdown.p_proj.z
            } else {
                sw.path.position(t_k).z
            };
            let z = plan.feet[k][leg].z;
            assert!(
                (z - z_ref).abs() <= band_m + 1e-6,
                "node {k} leg {leg}: foot z {z:.4} vs path {z_ref:.4}"
            );
        }
        let limits = model.limits();
        for j in 0..12 {
            let q = plan.states[k][QJ + j];
            assert!(
                q >= limits.q_min[j] - 1e-6 && q <= limits.q_max[j] + 1e-6,
                "node {k} joint {j}: {q}"
            );
        }
    }
}

/// Friction pyramid on every stance force and zero force on every swing leg, for every interval.
pub fn assert_contact_forces(plan: &LocalPlan, mu: f64, f_max: f64) {
    for (k, (f, mode)) in plan.forces.iter().zip(&plan.modes).enumerate() {
        for leg in 0..4 {
            let fl = f[leg];
            if mode[leg] {
                let tol = 1e-6 * (1.0 + fl.z.abs());
                assert!(
                    fl.z >= -tol && fl.z <= f_max + tol,
                    "interval {k} leg {leg}: f_z {}",
                    fl.z
                );
                assert!(
                    fl.x.abs() <= mu * fl.z + tol,
                    "interval {k} leg {leg}: |f_x| {} > μ f_z {}",
                    fl.x,
                    mu * fl.z
                );
                assert!(
                    fl.y.abs() <= mu * fl.z + tol,
                    "interval {k} leg {leg}: |f_y| {} > μ f_z {}",
                    fl.y,
                    mu * fl.z
                );
            } else {
                assert_eq!(
                    fl,
                    Vector3::zeros(),
                    "interval {k} leg {leg}: swing leg with force"
                );
            }
        }
    }
}
