//! Problem data of the stagewise optimal-control QP.
//!
//! The layout follows HPIPM's `ocp_qp` (stage k holds the dynamics *leaving* it), so that a QP
//! written for HPIPM maps one to one. Every matrix is a dense `nalgebra` [`DMatrix`]: the MPCs
//! overwrite their values each SQP iteration while the shapes (the structure) stay fixed.
#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

/// Sizes of one stage: state `nx`, input `nu` and general-constraint count `ng`.
///
/// The terminal stage (the last one) must have `nu == 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StageDims {
    /// State dimension of this stage.
    pub nx: usize,
    /// Input dimension of this stage (0 for the terminal stage).
    pub nu: usize,
    /// Number of general (two-sided) constraints `lg ≤ C x + D u ≤ ug` of this stage.
    pub ng: usize,
}

impl StageDims {
    /// Shorthand constructor.
    pub const fn new(nx: usize, nu: usize, ng: usize) -> Self {
        Self { nx, nu, ng }
    }
}

/// Errors of problem or solver construction.
#[derive(Clone, Debug, PartialEq)]
pub enum OcpError {
    /// Fewer than two stages (the horizon needs at least one input stage plus the terminal one).
    TooFewStages,
    /// The terminal stage has `nu > 0`.
    TerminalInput,
    /// A matrix or vector has a shape that differs from what the dimensions imply.
    Shape {
        /// Stage index.
        stage: usize,
        /// Field name (`"A"`, `"lbx"`, …).
        field: &'static str,
        /// Expected (rows, cols).
        expected: (usize, usize),
        /// Found (rows, cols).
        found: (usize, usize),
    },
    /// `x0` has the wrong length.
    InitialState {
        /// Expected length (`nx` of stage 0).
        expected: usize,
        /// Found length.
        found: usize,
    },
    /// A setting is out of its valid range; the string names it.
    InvalidSetting(&'static str),
}

impl core::fmt::Display for OcpError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            OcpError::TooFewStages => write!(f, "an OCP QP needs at least two stages"),
            OcpError::TerminalInput => write!(f, "the terminal stage must have nu = 0"),
            OcpError::Shape {
                stage,
                field,
                expected,
                found,
            } => write!(
                f,
                "stage {stage}: {field} is {}x{}, expected {}x{}",
                found.0, found.1, expected.0, expected.1
            ),
            OcpError::InitialState { expected, found } => {
                write!(f, "x0 has length {found}, expected {expected}")
            }
            OcpError::InvalidSetting(name) => write!(f, "invalid setting: {name}"),
        }
    }
}

impl std::error::Error for OcpError {}

/// Data of one stage `k` (HPIPM naming).
///
/// Cost `½ xᵀQx + uᵀSx + ½ uᵀRu + qᵀx + rᵀu`; dynamics to the next stage
/// `x_{k+1} = A x + B u + b`; bounds `lbx ≤ x ≤ ubx`, `lbu ≤ u ≤ ubu`, `lg ≤ C x + D u ≤ ug`.
/// Bounds may be `±∞` (or any magnitude ≥ [`INF`]); such sides are dropped by the solver.
///
/// Only the lower triangles of `Q` and `R` are read (they are symmetric by definition).
/// For the terminal stage `A`, `B`, `b` have zero rows and `nu = 0`.
/// At stage 0 the state is fixed to [`OcpQp::x0`], so `lbx_0`/`ubx_0` are ignored.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    /// Dynamics state matrix, `nx_{k+1} × nx_k`.
    pub A: DMatrix<f64>,
    /// Dynamics input matrix, `nx_{k+1} × nu_k`.
    pub B: DMatrix<f64>,
    /// Dynamics offset, `nx_{k+1}`.
    pub b: DVector<f64>,
    /// State Hessian, `nx × nx` (symmetric, lower triangle read).
    pub Q: DMatrix<f64>,
    /// Cross term, `nu × nx` (cost `uᵀ S x`).
    pub S: DMatrix<f64>,
    /// Input Hessian, `nu × nu` (symmetric, lower triangle read).
    pub R: DMatrix<f64>,
    /// State gradient, `nx`.
    pub q: DVector<f64>,
    /// Input gradient, `nu`.
    pub r: DVector<f64>,
    /// General-constraint state matrix, `ng × nx`.
    pub C: DMatrix<f64>,
    /// General-constraint input matrix, `ng × nu`.
    pub D: DMatrix<f64>,
    /// General-constraint lower bound, `ng`.
    pub lg: DVector<f64>,
    /// General-constraint upper bound, `ng`.
    pub ug: DVector<f64>,
    /// State lower bound, `nx`.
    pub lbx: DVector<f64>,
    /// State upper bound, `nx`.
    pub ubx: DVector<f64>,
    /// Input lower bound, `nu`.
    pub lbu: DVector<f64>,
    /// Input upper bound, `nu`.
    pub ubu: DVector<f64>,
}

/// Bounds whose magnitude reaches this value count as infinite (the side is dropped).
pub const INF: f64 = 1e20;

/// True when `bound` is a finite lower bound (not `-∞` and not below `-INF`).
#[inline]
pub(crate) fn finite_lower(bound: f64) -> bool {
    bound > -INF
}

/// True when `bound` is a finite upper bound.
#[inline]
pub(crate) fn finite_upper(bound: f64) -> bool {
    bound < INF
}

impl Stage {
    /// A stage of the given sizes with zero costs and dynamics and all bounds infinite.
    pub fn zeros(dims: StageDims, nx_next: usize) -> Self {
        let StageDims { nx, nu, ng } = dims;
        Self {
            A: DMatrix::zeros(nx_next, nx),
            B: DMatrix::zeros(nx_next, nu),
            b: DVector::zeros(nx_next),
            Q: DMatrix::zeros(nx, nx),
            S: DMatrix::zeros(nu, nx),
            R: DMatrix::zeros(nu, nu),
            q: DVector::zeros(nx),
            r: DVector::zeros(nu),
            C: DMatrix::zeros(ng, nx),
            D: DMatrix::zeros(ng, nu),
            lg: DVector::from_element(ng, f64::NEG_INFINITY),
            ug: DVector::from_element(ng, f64::INFINITY),
            lbx: DVector::from_element(nx, f64::NEG_INFINITY),
            ubx: DVector::from_element(nx, f64::INFINITY),
            lbu: DVector::from_element(nu, f64::NEG_INFINITY),
            ubu: DVector::from_element(nu, f64::INFINITY),
        }
    }

    /// The sizes of this stage.
    pub fn dims(&self) -> StageDims {
        StageDims {
            nx: self.Q.nrows(),
            nu: self.R.nrows(),
            ng: self.C.nrows(),
        }
    }

    fn check(&self, k: usize, dims: StageDims, nx_next: usize) -> Result<(), OcpError> {
        let StageDims { nx, nu, ng } = dims;
        let m = |field, mat: &DMatrix<f64>, r, c| {
            if mat.shape() == (r, c) {
                Ok(())
            } else {
                Err(OcpError::Shape {
                    stage: k,
                    field,
                    expected: (r, c),
                    found: mat.shape(),
                })
            }
        };
        let v = |field, vec: &DVector<f64>, n| {
            if vec.len() == n {
                Ok(())
            } else {
                Err(OcpError::Shape {
                    stage: k,
                    field,
                    expected: (n, 1),
                    found: (vec.len(), 1),
                })
            }
        };
        m("A", &self.A, nx_next, nx)?;
        m("B", &self.B, nx_next, nu)?;
        v("b", &self.b, nx_next)?;
        m("Q", &self.Q, nx, nx)?;
        m("S", &self.S, nu, nx)?;
        m("R", &self.R, nu, nu)?;
        v("q", &self.q, nx)?;
        v("r", &self.r, nu)?;
        m("C", &self.C, ng, nx)?;
        m("D", &self.D, ng, nu)?;
        v("lg", &self.lg, ng)?;
        v("ug", &self.ug, ng)?;
        v("lbx", &self.lbx, nx)?;
        v("ubx", &self.ubx, nx)?;
        v("lbu", &self.lbu, nu)?;
        v("ubu", &self.ubu, nu)
    }
}

/// The stagewise QP: `stages[0..=N]` (the last is terminal) and the fixed initial state `x0`.
///
/// ```text
/// minimize  Σ_{k<N} ( ½ xₖᵀQₖxₖ + uₖᵀSₖxₖ + ½ uₖᵀRₖuₖ + qₖᵀxₖ + rₖᵀuₖ ) + ½ x_NᵀQ_N x_N + q_Nᵀx_N
/// s.t.      x_{k+1} = Aₖxₖ + Bₖuₖ + bₖ,   x₀ = x0
///           lbxₖ ≤ xₖ ≤ ubxₖ,  lbuₖ ≤ uₖ ≤ ubuₖ,  lgₖ ≤ Cₖxₖ + Dₖuₖ ≤ ugₖ
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct OcpQp {
    /// The `N + 1` stages; `stages[N]` is terminal (`nu = 0`, empty dynamics).
    pub stages: Vec<Stage>,
    /// Initial state (length `nx_0`).
    pub x0: DVector<f64>,
}

impl OcpQp {
    /// Allocates a QP of the given stage sizes (`dims.len() = N + 1`), zero data, infinite bounds.
    pub fn new(dims: &[StageDims]) -> Result<Self, OcpError> {
        check_dims(dims)?;
        let n = dims.len();
        let stages = (0..n)
            .map(|k| Stage::zeros(dims[k], if k + 1 < n { dims[k + 1].nx } else { 0 }))
            .collect();
        Ok(Self {
            stages,
            x0: DVector::zeros(dims[0].nx),
        })
    }

    /// Number of input stages `N` (`stages.len() - 1`).
    pub fn horizon(&self) -> usize {
        self.stages.len().saturating_sub(1)
    }

    /// The stage sizes (allocates the returned vector).
    pub fn dims(&self) -> Vec<StageDims> {
        self.stages.iter().map(Stage::dims).collect()
    }

    /// Checks every shape against `dims` (what a solver built for `dims` expects).
    pub fn check_shapes(&self, dims: &[StageDims]) -> Result<(), OcpError> {
        check_dims(dims)?;
        if self.stages.len() != dims.len() {
            return Err(OcpError::Shape {
                stage: self.stages.len().min(dims.len()),
                field: "stages",
                expected: (dims.len(), 1),
                found: (self.stages.len(), 1),
            });
        }
        if self.x0.len() != dims[0].nx {
            return Err(OcpError::InitialState {
                expected: dims[0].nx,
                found: self.x0.len(),
            });
        }
        let n = dims.len();
        for (k, stage) in self.stages.iter().enumerate() {
            stage.check(k, dims[k], if k + 1 < n { dims[k + 1].nx } else { 0 })?;
        }
        Ok(())
    }

    /// The objective at the trajectory `(x, u)` (`x.len() = N + 1`, `u.len() ≥ N`).
    pub fn objective(&self, x: &[DVector<f64>], u: &[DVector<f64>]) -> f64 {
        let mut f = 0.0;
        for (k, st) in self.stages.iter().enumerate() {
            let xk = &x[k];
            f += 0.5 * quad_lower(&st.Q, xk) + st.q.dot(xk);
            if st.R.nrows() > 0 {
                let uk = &u[k];
                f += 0.5 * quad_lower(&st.R, uk) + st.r.dot(uk) + uk.dot(&(&st.S * xk));
            }
        }
        f
    }
}

/// `vᵀ M v` reading only the lower triangle of `M`.
fn quad_lower(m: &DMatrix<f64>, v: &DVector<f64>) -> f64 {
    let n = v.len();
    let mut s = 0.0;
    for j in 0..n {
        s += m[(j, j)] * v[j] * v[j];
        for i in j + 1..n {
            s += 2.0 * m[(i, j)] * v[i] * v[j];
        }
    }
    s
}

pub(crate) fn check_dims(dims: &[StageDims]) -> Result<(), OcpError> {
    if dims.len() < 2 {
        return Err(OcpError::TooFewStages);
    }
    if dims[dims.len() - 1].nu != 0 {
        return Err(OcpError::TerminalInput);
    }
    Ok(())
}
