//! Synthetic QPs shaped like the two MPCs of the project, for benchmarks and tests.
//!
//! They are not the MPCs (those live in `local_mpc` and `global_mpc`); they reproduce the
//! sizes, the sparsity of the constraint rows and the kinds of bounds (friction pyramids,
//! zero swing forces, stance-foot velocity equalities, joint limits; obstacle half-spaces and
//! height bands) so that solver timings and accuracy checks mean something before and apart
//! from the real models. Deterministic for a given `seed`.

use crate::qp::{OcpQp, StageDims};

/// A small deterministic generator (xorshift64*), to avoid a `rand` dependency in the library.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Stage sizes of [`legged_mpc_qp`]: 24 states, 24 inputs, 28 general rows, `n` input stages.
pub fn legged_dims(n: usize) -> Vec<StageDims> {
    (0..=n)
        .map(|k| StageDims::new(24, if k < n { 24 } else { 0 }, 28))
        .collect()
}

/// Stage sizes of [`payload_mpc_qp`]: 12 states, 6 inputs, 6 general rows, `n` input stages.
pub fn payload_dims(n: usize) -> Vec<StageDims> {
    (0..=n)
        .map(|k| StageDims::new(12, if k < n { 6 } else { 0 }, 6))
        .collect()
}

/// A local-MPC-shaped QP over a `horizon_s` horizon with `n` nodes (uniform grid).
///
/// State `[p, Θ, v, ω, q_j]` (24), input `[F (4×3), q̇_j (12)]` (24), a trot with 0.5 s period:
/// stance legs get a friction pyramid (μ = 0.6) and `0 ≤ f_z ≤ 300 N`, swing legs `f = 0`
/// (equal bounds); every stance foot has the 3 equalities "foot velocity = 0" in `(v, ω, q̇_j)`,
/// swing feet one band on the vertical foot velocity; joint-angle and joint-velocity boxes.
pub fn legged_mpc_qp(n: usize, horizon_s: f64, seed: u64) -> OcpQp {
    let mut rng = Lcg(seed
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407)
        | 1);
    let dims = legged_dims(n);
    let mut qp = OcpQp::new(&dims).expect("valid dims");
    let dt = horizon_s / n as f64;
    let mass = 12.0;
    let inertia = [0.1, 0.25, 0.3];
    let feet = [
        [0.18, -0.13, -0.3],
        [0.18, 0.13, -0.3],
        [-0.18, -0.13, -0.3],
        [-0.18, 0.13, -0.3],
    ];
    let mu = 0.6;
    let q_nom = [0.0, 0.8, -1.6];
    for i in 0..24 {
        qp.x0[i] = 0.02 * rng.uniform();
    }
    qp.x0[2] = 0.3;
    for j in 0..12 {
        qp.x0[12 + j] = q_nom[j % 3] + 0.05 * rng.uniform();
    }
    for (k, st) in qp.stages.iter_mut().enumerate() {
        let t = k as f64 * dt;
        // Cost: track 0.3 m/s forward at 0.3 m height, nominal joints.
        let w = [
            100.0, 100.0, 200.0, 50.0, 50.0, 50.0, 10.0, 10.0, 10.0, 5.0, 5.0, 5.0,
        ];
        let term = if k == n { 10.0 } else { 1.0 };
        for i in 0..24 {
            let wi = term * if i < 12 { w[i] } else { 1.0 };
            st.Q[(i, i)] = wi;
            let xref = match i {
                0 => 0.3 * t,
                2 => 0.3,
                6 => 0.3,
                12.. => q_nom[(i - 12) % 3],
                _ => 0.0,
            };
            st.q[i] = -wi * xref;
        }
        // Joint limits (angles).
        for j in 0..12 {
            let half = [0.8, 1.2, 1.0][j % 3];
            st.lbx[12 + j] = q_nom[j % 3] - half;
            st.ubx[12 + j] = q_nom[j % 3] + half;
        }
        if k == n {
            continue;
        }
        // Contact schedule: pairs (FR, RL) and (FL, RR) alternate every 0.25 s.
        let phase = ((t / 0.25) as usize) % 2;
        let stance = |leg: usize| {
            if leg == 0 || leg == 3 {
                phase == 0
            } else {
                phase == 1
            }
        };
        let n_stance = (0..4).filter(|&l| stance(l)).count() as f64;
        for i in 0..24 {
            st.R[(i, i)] = if i < 12 { 1e-3 } else { 0.1 };
        }
        for leg in 0..4 {
            st.r[3 * leg + 2] = if stance(leg) {
                -1e-3 * mass * 9.81 / n_stance
            } else {
                0.0
            };
        }
        // Dynamics: Euler step of the single-rigid-body model plus joint integrators, with a
        // small random coupling standing in for the linearisation of the rotation terms.
        st.A.fill_with_identity();
        for i in 0..3 {
            st.A[(i, 6 + i)] = dt;
            st.A[(3 + i, 9 + i)] = dt;
            for j in 0..3 {
                st.A[(6 + i, 3 + j)] += 0.05 * dt * rng.uniform();
                st.A[(9 + i, 9 + j)] += 0.05 * dt * rng.uniform();
            }
        }
        for j in 0..12 {
            st.A[(12 + j, 12 + j)] = 1.0;
            st.B[(12 + j, 12 + j)] = dt;
        }
        for leg in 0..4 {
            let r = feet[leg];
            for a in 0..3 {
                st.B[(6 + a, 3 * leg + a)] = dt / mass;
            }
            // ω̇ = I⁻¹ (r × f): columns of [r]×.
            let skew = [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]];
            for a in 0..3 {
                for c in 0..3 {
                    st.B[(9 + a, 3 * leg + c)] = dt * skew[a][c] / inertia[a];
                }
            }
        }
        st.b[8] = -9.81 * dt;
        // Input bounds.
        for j in 0..12 {
            st.lbu[12 + j] = -20.0;
            st.ubu[12 + j] = 20.0;
        }
        for leg in 0..4 {
            let f = 3 * leg;
            if stance(leg) {
                st.lbu[f + 2] = 0.0;
                st.ubu[f + 2] = 300.0;
                // Friction pyramid: ±f_x − μ f_z ≤ 0, ±f_y − μ f_z ≤ 0.
                for (row, (axis, sign)) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)]
                    .into_iter()
                    .enumerate()
                {
                    let g = 4 * leg + row;
                    st.D[(g, f + axis)] = sign;
                    st.D[(g, f + 2)] = -mu;
                    st.ug[g] = 0.0;
                }
            } else {
                for a in 0..3 {
                    st.lbu[f + a] = 0.0;
                    st.ubu[f + a] = 0.0;
                }
            }
            // Foot velocity v + ω × r + J_leg q̇_leg (3 rows per leg).
            for a in 0..3 {
                let g = 16 + 3 * leg + a;
                st.C[(g, 6 + a)] = 1.0;
                let r = feet[leg];
                let skew = [[0.0, r[2], -r[1]], [-r[2], 0.0, r[0]], [r[1], -r[0], 0.0]];
                for c in 0..3 {
                    st.C[(g, 9 + c)] = skew[a][c];
                    st.D[(g, 12 + 3 * leg + c)] =
                        0.2 * rng.uniform() + if a == c { 0.3 } else { 0.0 };
                }
                if stance(leg) {
                    st.lg[g] = 0.0;
                    st.ug[g] = 0.0;
                } else if a == 2 {
                    let vz = 0.5 * (std::f64::consts::TAU * t / 0.5).cos();
                    st.lg[g] = vz - 0.05;
                    st.ug[g] = vz + 0.05;
                }
            }
        }
    }
    qp
}

/// A global-MPC-shaped QP: payload state `[p, Θ, v, ω]` (12), wrench input (6), 5 s horizon
/// with `n` nodes, an obstacle half-space that becomes active mid-horizon, robot height bands
/// and input boxes.
pub fn payload_mpc_qp(n: usize, horizon_s: f64, seed: u64) -> OcpQp {
    let mut rng = Lcg(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let dims = payload_dims(n);
    let mut qp = OcpQp::new(&dims).expect("valid dims");
    let dt = horizon_s / n as f64;
    let mass = 30.0;
    let inertia = [2.0, 0.5, 2.0];
    for i in 0..12 {
        qp.x0[i] = 0.02 * rng.uniform();
    }
    qp.x0[2] = 0.4;
    for (k, st) in qp.stages.iter_mut().enumerate() {
        let t = k as f64 * dt;
        let w = [
            50.0, 50.0, 50.0, 20.0, 20.0, 20.0, 5.0, 5.0, 5.0, 2.0, 2.0, 2.0,
        ];
        let term = if k == n { 20.0 } else { 1.0 };
        for i in 0..12 {
            st.Q[(i, i)] = term * w[i];
            let xref = match i {
                0 => 0.3 * t,
                2 => 0.4,
                6 => 0.3,
                _ => 0.0,
            };
            st.q[i] = -term * w[i] * xref;
        }
        // Obstacle at x ≈ 0.75 m: the linearised barrier n·p ≥ d pushes y.
        let (ox, oy) = (0.75, 0.05);
        let (dx, dy) = (0.3 * t - ox, 0.0 - oy);
        let dist = (dx * dx + dy * dy).sqrt().max(1e-3);
        let (nx_, ny_) = (dx / dist, dy / dist);
        let radius = 0.35;
        st.C[(0, 0)] = nx_;
        st.C[(0, 1)] = ny_;
        st.lg[0] = nx_ * ox + ny_ * oy + radius;
        // The two robots' heights p_z ± (l/2)·roll within [0.25, 0.5] m.
        for (row, sign) in [(1, 1.0), (2, -1.0)] {
            st.C[(row, 2)] = 1.0;
            st.C[(row, 3)] = sign * 0.5;
            st.lg[row] = 0.25;
            st.ug[row] = 0.5;
        }
        // Robot obstacle rows (barriers of the robots, through yaw).
        for row in 3..6 {
            st.C[(row, 0)] = nx_;
            st.C[(row, 1)] = ny_;
            st.C[(row, 5)] = 0.3 * rng.uniform();
            st.lg[row] = nx_ * ox + ny_ * oy + radius - 0.4;
        }
        if k == n {
            continue;
        }
        for i in 0..6 {
            st.R[(i, i)] = if i < 3 { 1e-3 } else { 1e-2 };
        }
        st.r[2] = -1e-3 * mass * 9.81;
        st.A.fill_with_identity();
        for i in 0..3 {
            st.A[(i, 6 + i)] = dt;
            st.A[(3 + i, 9 + i)] = dt;
            for j in 0..3 {
                st.A[(9 + i, 9 + j)] += 0.02 * dt * rng.uniform();
            }
            st.B[(6 + i, i)] = dt / mass;
            st.B[(9 + i, 3 + i)] = dt / inertia[i];
        }
        st.b[8] = -9.81 * dt;
        for i in 0..3 {
            st.lbu[i] = if i == 2 { 0.0 } else { -150.0 };
            st.ubu[i] = if i == 2 { 600.0 } else { 150.0 };
            st.lbu[3 + i] = -40.0;
            st.ubu[3 + i] = 40.0;
        }
    }
    qp
}
