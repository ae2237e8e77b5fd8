//! Random stagewise QPs that are feasible by construction (a trajectory satisfying the dynamics
//! is drawn first and every bound is placed around it).
#![allow(dead_code, non_snake_case)]

use ocp_qp::nalgebra::{DMatrix, DVector};
use ocp_qp::{OcpQp, StageDims};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn randn(rng: &mut impl Rng, r: usize, c: usize, scale: f64) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| scale * (rng.random::<f64>() * 2.0 - 1.0))
}

pub fn randv(rng: &mut impl Rng, n: usize, scale: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| scale * (rng.random::<f64>() * 2.0 - 1.0))
}

/// Random stage sizes: `n` input stages, dims within the given caps (nu ≥ 1 on input stages).
pub fn random_dims(
    rng: &mut impl Rng,
    n: usize,
    nx_max: usize,
    nu_max: usize,
    ng_max: usize,
    vary: bool,
) -> Vec<StageDims> {
    let nx0 = rng.random_range(1..=nx_max);
    let nu0 = rng.random_range(1..=nu_max);
    let ng0 = rng.random_range(0..=ng_max);
    (0..=n)
        .map(|k| {
            let (nx, nu, ng) = if vary {
                (
                    rng.random_range(1..=nx_max),
                    rng.random_range(1..=nu_max),
                    rng.random_range(0..=ng_max),
                )
            } else {
                (nx0, nu0, ng0)
            };
            StageDims::new(nx, if k < n { nu } else { 0 }, ng)
        })
        .collect()
}

/// How the bounds are placed around the feasible trajectory.
#[derive(Clone, Copy)]
pub struct BoundStyle {
    /// Probability that a side is finite.
    pub p_finite: f64,
    /// Probability that a finite side is tight (the unconstrained optimum likely violates it).
    pub p_tight: f64,
    /// Probability that an entry of `A`, `B` is zero (sparse dynamics take another code path).
    pub p_zero_dyn: f64,
}

/// A new QP of sizes `dims` filled by [`fill_random`] (its feasible trajectory dropped).
pub fn random_qp(rng: &mut impl Rng, dims: &[StageDims], style: BoundStyle) -> OcpQp {
    let mut qp = OcpQp::new(dims).unwrap();
    fill_random(rng, &mut qp, style);
    qp
}

/// Fills `qp` (with the sizes of `dims`) with random data; returns the feasible trajectory.
pub fn fill_random(
    rng: &mut impl Rng,
    qp: &mut OcpQp,
    style: BoundStyle,
) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
    let n = qp.horizon();
    let dims = qp.dims();
    qp.x0 = randv(rng, dims[0].nx, 1.0);
    let mut xs = vec![qp.x0.clone()];
    let mut us = Vec::new();
    for k in 0..=n {
        let d = dims[k];
        let st = &mut qp.stages[k];
        let nz = d.nx + d.nu;
        // A positive definite stage Hessian over [u; x], split into R, S, Q.
        let l = randn(rng, nz, nz, 1.0);
        let h = &l * l.transpose() / nz as f64 + DMatrix::identity(nz, nz) * 0.1;
        st.R.copy_from(&h.view((0, 0), (d.nu, d.nu)));
        st.S.copy_from(&h.view((0, d.nu), (d.nu, d.nx)));
        st.Q.copy_from(&h.view((d.nu, d.nu), (d.nx, d.nx)));
        st.q = randv(rng, d.nx, 1.0);
        st.r = randv(rng, d.nu, 1.0);
        let u = randv(rng, d.nu, 1.0);
        if k < n {
            let nx1 = dims[k + 1].nx;
            st.A = randn(rng, nx1, d.nx, 1.0 / (d.nx as f64).sqrt());
            st.B = randn(rng, nx1, d.nu, 1.0);
            for v in st.A.iter_mut().chain(st.B.iter_mut()) {
                if rng.random::<f64>() < style.p_zero_dyn {
                    *v = 0.0;
                }
            }
            st.b = randv(rng, nx1, 0.3);
            let xn = &st.A * &xs[k] + &st.B * &u + &st.b;
            xs.push(xn);
        }
        let x = &xs[k];
        for j in 0..d.nu {
            (st.lbu[j], st.ubu[j]) = bounds(rng, style, u[j]);
        }
        for j in 0..d.nx {
            // No exact equalities on states: an equality on a state that no input reaches, next
            // to tight inequalities, is a degenerate QP (see the crate docs, limitations).
            st.lbx[j] = side(rng, style, x[j], true);
            st.ubx[j] = side(rng, style, x[j], false);
        }
        st.C = randn(rng, d.ng, d.nx, 1.0);
        st.D = randn(rng, d.ng, d.nu, 1.0);
        let g = &st.C * x + &st.D * &u;
        for i in 0..d.ng {
            (st.lg[i], st.ug[i]) = bounds(rng, style, g[i]);
        }
        us.push(u);
    }
    (xs, us)
}

pub fn max_abs_diff(a: &[DVector<f64>], b: &[DVector<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

pub fn max_abs(a: &[DVector<f64>]) -> f64 {
    a.iter().map(|x| x.amax()).fold(0.0, f64::max)
}

fn side(rng: &mut impl Rng, style: BoundStyle, v: f64, lower: bool) -> f64 {
    if rng.random::<f64>() >= style.p_finite {
        return if lower {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
    }
    // A tight side sits just beyond the feasible point (strictly feasible, likely active); an
    // exactly tight one-sided bound on a component no decision can move would make the
    // multiplier non-unique (a degenerate QP that interior points cannot finish accurately).
    let gap = if rng.random::<f64>() < style.p_tight {
        1e-3 * rng.random::<f64>()
    } else {
        rng.random::<f64>() * 1.5
    };
    if lower { v - gap } else { v + gap }
}

/// Bounds around `v`: an equality `(v, v)` with probability `p_tight / 5` (when bounds are
/// enabled at all), otherwise two independent sides.
fn bounds(rng: &mut impl Rng, style: BoundStyle, v: f64) -> (f64, f64) {
    if style.p_finite > 0.0 && rng.random::<f64>() < 0.2 * style.p_tight {
        return (v, v);
    }
    (side(rng, style, v, true), side(rng, style, v, false))
}
