//! Small dense kernels on column-major slices (leading dimension = number of rows).
//!
//! Why hand-written: the stage matrices are 6–50 wide, where a general BLAS spends more time
//! packing than computing, and `matrixmultiply` (behind nalgebra's `gemm`) may allocate its
//! packing buffer, which the real-time path must not do. Every loop here runs down a column
//! (unit stride) so that LLVM vectorises it; the dot-product kernels keep four independent
//! accumulators for the same reason. [`Kernels`] selects an AVX2+FMA build of the same code at
//! run time when the CPU has it.

/// The kernel set, chosen once per solver.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Kernels {
    /// Read only on x86_64, the one architecture with an AVX2 build (an arm64 planner host
    /// runs the portable kernels).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    avx2: bool,
}

macro_rules! kernel_bodies {
    () => {
        /// `C += A·B` on the rows `i ≥ row0(j)` of each column block (the blocks of 4 columns
        /// starting at `j` skip the 8-row panels wholly above the diagonal), `A: m×k` (ld `m`),
        /// `B: k×n` (ld `k`), `C: m×n` (ld `ldc`). With `lower = false` every row is computed.
        /// Register-blocked: an 8×4 block of `C` stays in registers across the whole `k` loop.
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        pub(super) fn gemm_nn_blocked(
            m: usize,
            n: usize,
            k: usize,
            a: &[f64],
            b: &[f64],
            c: &mut [f64],
            ldc: usize,
            lower: bool,
        ) {
            let a = &a[..m * k];
            let b = &b[..k * n];
            let mut j = 0;
            while j < n {
                let nb = (n - j).min(4);
                let i_start = if lower { (j / 8) * 8 } else { 0 };
                let mut i = i_start;
                while i + 8 <= m {
                    let mut acc = [[0.0f64; 8]; 4];
                    for p in 0..k {
                        let ap: &[f64; 8] = a[p * m + i..p * m + i + 8].try_into().unwrap();
                        for cc in 0..4 {
                            if cc < nb {
                                let bv = b[(j + cc) * k + p];
                                for r in 0..8 {
                                    acc[cc][r] += ap[r] * bv;
                                }
                            }
                        }
                    }
                    for cc in 0..nb {
                        let col = &mut c[(j + cc) * ldc + i..(j + cc) * ldc + i + 8];
                        for r in 0..8 {
                            col[r] += acc[cc][r];
                        }
                    }
                    i += 8;
                }
                if i < m {
                    let rows = m - i;
                    let mut acc = [[0.0f64; 8]; 4];
                    for p in 0..k {
                        let ap = &a[p * m + i..p * m + m];
                        for cc in 0..nb {
                            let bv = b[(j + cc) * k + p];
                            for r in 0..rows {
                                acc[cc][r] += ap[r] * bv;
                            }
                        }
                    }
                    for cc in 0..nb {
                        let col = &mut c[(j + cc) * ldc + i..(j + cc) * ldc + m];
                        for r in 0..rows {
                            col[r] += acc[cc][r];
                        }
                    }
                }
                j += 4;
            }
        }

        /// `C[i,j] += Σ_p A[p,i]·B[p,j]` for `i ≥ j` (lower triangle of `AᵀB`), `A, B: k×n`,
        /// `C: n×n` with leading dimension `ldc`.
        #[inline(always)]
        pub(super) fn gemm_tn_lower(
            n: usize,
            k: usize,
            a: &[f64],
            b: &[f64],
            c: &mut [f64],
            ldc: usize,
        ) {
            for j in 0..n {
                let bj = &b[j * k..(j + 1) * k];
                for i in j..n {
                    let ai = &a[i * k..(i + 1) * k];
                    c[j * ldc + i] += dot(ai, bj);
                }
            }
        }

        /// `Σ a_i b_i` with four accumulators.
        #[inline(always)]
        pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
            let n = a.len().min(b.len());
            let (a, b) = (&a[..n], &b[..n]);
            let mut acc = [0.0f64; 4];
            let chunks = n / 4;
            for c in 0..chunks {
                for l in 0..4 {
                    acc[l] += a[4 * c + l] * b[4 * c + l];
                }
            }
            let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
            for i in 4 * chunks..n {
                s += a[i] * b[i];
            }
            s
        }

        /// `y += A·x`, `A: m×n`.
        #[inline(always)]
        pub(super) fn gemv_n(m: usize, n: usize, a: &[f64], lda: usize, x: &[f64], y: &mut [f64]) {
            let y = &mut y[..m];
            for j in 0..n {
                let xj = x[j];
                let aj = &a[j * lda..j * lda + m];
                for i in 0..m {
                    y[i] += aj[i] * xj;
                }
            }
        }

        /// `y += Aᵀ·x`, `A: m×n`.
        #[inline(always)]
        pub(super) fn gemv_t(m: usize, n: usize, a: &[f64], lda: usize, x: &[f64], y: &mut [f64]) {
            let x = &x[..m];
            for j in 0..n {
                y[j] += dot(&a[j * lda..j * lda + m], x);
            }
        }

        /// In-place partial Cholesky of the symmetric `n×n` matrix `m` (lower triangle): the
        /// first `nc` columns become the factor `[L11; L21]` and the trailing lower triangle
        /// becomes the Schur complement `M22 − L21·L21ᵀ`. `reg` is added to each pivot.
        /// Returns false on a non-positive or non-finite pivot.
        #[inline(always)]
        pub(super) fn partial_cholesky(
            n: usize,
            nc: usize,
            m: &mut [f64],
            ld: usize,
            reg: f64,
        ) -> bool {
            for j in 0..nc {
                let d = m[j * ld + j] + reg;
                if !(d > 1e-300 && d.is_finite()) {
                    return false;
                }
                let ljj = d.sqrt();
                let inv = 1.0 / ljj;
                m[j * ld + j] = ljj;
                for i in j + 1..n {
                    m[j * ld + i] *= inv;
                }
                let (left, right) = m.split_at_mut((j + 1) * ld);
                let lj = &left[j * ld..j * ld + n];
                for c in j + 1..n {
                    let f = lj[c];
                    if f != 0.0 {
                        let off = (c - j - 1) * ld;
                        let col = &mut right[off..off + n];
                        for r in c..n {
                            col[r] -= lj[r] * f;
                        }
                    }
                }
            }
            true
        }

        /// Solves `L y = x` in place, `L` the lower triangle of the leading `n×n` block (ld `ld`).
        #[inline(always)]
        pub(super) fn trsv_ln(n: usize, l: &[f64], ld: usize, x: &mut [f64]) {
            for j in 0..n {
                let xj = x[j] / l[j * ld + j];
                x[j] = xj;
                let col = &l[j * ld..j * ld + n];
                for i in j + 1..n {
                    x[i] -= col[i] * xj;
                }
            }
        }

        /// Solves `Lᵀ y = x` in place.
        #[inline(always)]
        pub(super) fn trsv_lt(n: usize, l: &[f64], ld: usize, x: &mut [f64]) {
            for j in (0..n).rev() {
                let col = &l[j * ld..j * ld + n];
                let s = dot(&col[j + 1..n], &x[j + 1..n]);
                x[j] = (x[j] - s) / col[j];
            }
        }

        /// `y += M·x` for symmetric `M` (`n×n`, ld `ld`) given by its lower triangle.
        #[inline(always)]
        pub(super) fn symv_lower(n: usize, m: &[f64], ld: usize, x: &[f64], y: &mut [f64]) {
            for j in 0..n {
                let col = &m[j * ld..j * ld + n];
                let xj = x[j];
                y[j] += col[j] * xj;
                let mut s = 0.0;
                for i in j + 1..n {
                    y[i] += col[i] * xj;
                    s += col[i] * x[i];
                }
                y[j] += s;
            }
        }
    };
}

mod generic {
    kernel_bodies!();
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)] // The AVX2/FMA intrinsics and their raw-pointer loads are unsafe by nature.
mod avx2 {
    // Each entry point compiles the shared bodies with AVX2+FMA enabled.
    // The AVX2 gemm below replaces the portable body of the same name.
    #[allow(dead_code)]
    mod bodies {
        kernel_bodies!();
    }
    macro_rules! wrap {
        ($name:ident ( $($arg:ident : $ty:ty),* ) $(-> $ret:ty)?) => {
            #[target_feature(enable = "avx2,fma")]
            pub(super) fn $name($($arg: $ty),*) $(-> $ret)? {
                bodies::$name($($arg),*)
            }
        };
    }

    /// AVX2+FMA register-blocked `C += A·B` (same contract as the portable
    /// `gemm_nn_blocked`): 8×4 blocks of `C` in eight `ymm` accumulators, explicit FMAs
    /// (LLVM does not contract `a*b + c` on its own and spilled the portable version's arrays).
    #[target_feature(enable = "avx2,fma")]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn gemm_nn_blocked(
        m: usize,
        n: usize,
        k: usize,
        a: &[f64],
        b: &[f64],
        c: &mut [f64],
        ldc: usize,
        lower: bool,
    ) {
        use core::arch::x86_64::*;
        assert!(a.len() >= m * k && b.len() >= k * n);
        assert!(n == 0 || c.len() >= (n - 1) * ldc + m);
        let (ap, bp, cp) = (a.as_ptr(), b.as_ptr(), c.as_mut_ptr());
        let mut j = 0;
        while j + 4 <= n {
            let mut i = if lower { (j / 8) * 8 } else { 0 };
            // SAFETY (all blocks below): every index is < m*k for `a`, < k*n for `b` and
            // < (n-1)*ldc + m for `c`, as asserted above.
            unsafe {
                while i + 8 <= m {
                    let mut acc = [_mm256_setzero_pd(); 8];
                    for p in 0..k {
                        let a0 = _mm256_loadu_pd(ap.add(p * m + i));
                        let a1 = _mm256_loadu_pd(ap.add(p * m + i + 4));
                        for cc in 0..4 {
                            let bv = _mm256_broadcast_sd(&*bp.add((j + cc) * k + p));
                            acc[2 * cc] = _mm256_fmadd_pd(a0, bv, acc[2 * cc]);
                            acc[2 * cc + 1] = _mm256_fmadd_pd(a1, bv, acc[2 * cc + 1]);
                        }
                    }
                    for cc in 0..4 {
                        let c0 = cp.add((j + cc) * ldc + i);
                        _mm256_storeu_pd(c0, _mm256_add_pd(_mm256_loadu_pd(c0), acc[2 * cc]));
                        let c1 = c0.add(4);
                        _mm256_storeu_pd(c1, _mm256_add_pd(_mm256_loadu_pd(c1), acc[2 * cc + 1]));
                    }
                    i += 8;
                }
                while i + 4 <= m {
                    let mut acc = [_mm256_setzero_pd(); 4];
                    for p in 0..k {
                        let a0 = _mm256_loadu_pd(ap.add(p * m + i));
                        for cc in 0..4 {
                            let bv = _mm256_broadcast_sd(&*bp.add((j + cc) * k + p));
                            acc[cc] = _mm256_fmadd_pd(a0, bv, acc[cc]);
                        }
                    }
                    for cc in 0..4 {
                        let c0 = cp.add((j + cc) * ldc + i);
                        _mm256_storeu_pd(c0, _mm256_add_pd(_mm256_loadu_pd(c0), acc[cc]));
                    }
                    i += 4;
                }
                while i < m {
                    for cc in 0..4 {
                        let mut sum = 0.0;
                        for p in 0..k {
                            sum += *ap.add(p * m + i) * *bp.add((j + cc) * k + p);
                        }
                        *cp.add((j + cc) * ldc + i) += sum;
                    }
                    i += 1;
                }
            }
            j += 4;
        }
        if j < n {
            // Remaining columns: the portable body (vectorised by the enabled features).
            for jj in j..n {
                let i0 = if lower { (jj / 8) * 8 } else { 0 };
                for p in 0..k {
                    let bv = b[jj * k + p];
                    let col = &mut c[jj * ldc + i0..jj * ldc + m];
                    let ac = &a[p * m + i0..p * m + m];
                    for r in 0..col.len() {
                        col[r] += ac[r] * bv;
                    }
                }
            }
        }
    }
    wrap!(gemm_tn_lower(n: usize, k: usize, a: &[f64], b: &[f64], c: &mut [f64], ldc: usize));
    wrap!(gemv_n(m: usize, n: usize, a: &[f64], lda: usize, x: &[f64], y: &mut [f64]));
    wrap!(gemv_t(m: usize, n: usize, a: &[f64], lda: usize, x: &[f64], y: &mut [f64]));
    wrap!(partial_cholesky(n: usize, nc: usize, m: &mut [f64], ld: usize, reg: f64) -> bool);
    wrap!(trsv_ln(n: usize, l: &[f64], ld: usize, x: &mut [f64]));
    wrap!(trsv_lt(n: usize, l: &[f64], ld: usize, x: &mut [f64]));
    wrap!(symv_lower(n: usize, m: &[f64], ld: usize, x: &[f64], y: &mut [f64]));
    wrap!(dot(a: &[f64], b: &[f64]) -> f64);
}

macro_rules! dispatch {
    ($self:ident, $name:ident ( $($arg:expr),* )) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if $self.avx2 {
                // SAFETY: `avx2` is only true when the CPU reported AVX2 and FMA at construction.
                #[allow(unsafe_code)]
                return unsafe { avx2::$name($($arg),*) };
            }
        }
        generic::$name($($arg),*)
    }};
}

impl Kernels {
    /// Detects the CPU features once.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            Self {
                avx2: is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Self { avx2: false }
        }
    }

    /// The portable build (used by tests to cross-check the vectorised one).
    #[allow(dead_code)]
    pub(crate) fn portable() -> Self {
        Self { avx2: false }
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn gemm_nn_blocked(
        self,
        m: usize,
        n: usize,
        k: usize,
        a: &[f64],
        b: &[f64],
        c: &mut [f64],
        ldc: usize,
        lower: bool,
    ) {
        dispatch!(self, gemm_nn_blocked(m, n, k, a, b, c, ldc, lower))
    }
    pub(crate) fn gemm_tn_lower(
        self,
        n: usize,
        k: usize,
        a: &[f64],
        b: &[f64],
        c: &mut [f64],
        ldc: usize,
    ) {
        dispatch!(self, gemm_tn_lower(n, k, a, b, c, ldc))
    }
    pub(crate) fn gemv_n(
        self,
        m: usize,
        n: usize,
        a: &[f64],
        lda: usize,
        x: &[f64],
        y: &mut [f64],
    ) {
        dispatch!(self, gemv_n(m, n, a, lda, x, y))
    }
    pub(crate) fn gemv_t(
        self,
        m: usize,
        n: usize,
        a: &[f64],
        lda: usize,
        x: &[f64],
        y: &mut [f64],
    ) {
        dispatch!(self, gemv_t(m, n, a, lda, x, y))
    }
    pub(crate) fn partial_cholesky(
        self,
        n: usize,
        nc: usize,
        m: &mut [f64],
        ld: usize,
        reg: f64,
    ) -> bool {
        dispatch!(self, partial_cholesky(n, nc, m, ld, reg))
    }
    pub(crate) fn trsv_ln(self, n: usize, l: &[f64], ld: usize, x: &mut [f64]) {
        dispatch!(self, trsv_ln(n, l, ld, x))
    }
    pub(crate) fn trsv_lt(self, n: usize, l: &[f64], ld: usize, x: &mut [f64]) {
        dispatch!(self, trsv_lt(n, l, ld, x))
    }
    pub(crate) fn symv_lower(self, n: usize, m: &[f64], ld: usize, x: &[f64], y: &mut [f64]) {
        dispatch!(self, symv_lower(n, m, ld, x, y))
    }
    pub(crate) fn dot(self, a: &[f64], b: &[f64]) -> f64 {
        dispatch!(self, dot(a, b))
    }
}
