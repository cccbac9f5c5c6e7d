//! The few dense kernels the models need, on column-major slices.
//!
//! The recurrent products must run step by step: matrix-vector for one
//! sequence, GEMM (faer) for a block of sequences as columns; everything
//! that can wait until the backward sweep is over (weight gradients) is one
//! matrix product over all steps, which nalgebra hands to matrixmultiply's
//! SIMD `sgemm`/`dgemm`.

use nalgebra::{DMatrixView, DMatrixViewMut};

use crate::float::{Float, Op};

/// `Y += W[r0..r0 + m, :] X` for a block of `b` columns: `Y` is `m x b`
/// (`m = y.len() / b`), `X` is `k x b`, `W` column-major with `ld` rows and
/// `k` columns. One column is the SIMD matrix-vector product of
/// [`crate::simd`] (the one-sequence pass); several are one GEMM, in which each weight load feeds
/// `b` multiply-adds.
#[inline]
pub(crate) fn mm<T: Float>(y: &mut [T], w: &[T], ld: usize, r0: usize, x: &[T], b: usize) {
    if b == 1 {
        return T::gemv(y, w, ld, r0, x);
    }
    let (m, k) = (y.len() / b, x.len() / b);
    if thin(m, k) {
        for (yj, xj) in y.chunks_exact_mut(m).zip(x.chunks_exact(k)) {
            T::gemv(yj, w, ld, r0, xj);
        }
        return;
    }
    T::gemm(y, m, Op::N(&w[r0..], ld), Op::N(x, k), [m, b, k]);
}

/// `Y += W^T G` for a block of `b` columns, `W` column-major with `ld >=
/// g.len() / b` rows (the first `g.len() / b` summed) and `y.len() / b`
/// columns: one column is `gemv_t` of [`crate::simd`] (full-length
/// dot products, SIMD; for a `W` with few rows keep `W^T` and use [`mm`]:
/// `pass/weights.rs` keeps the transposes), several one GEMM.
#[inline]
pub(crate) fn mm_t<T: Float>(y: &mut [T], w: &[T], ld: usize, g: &[T], b: usize) {
    if b == 1 {
        return T::gemv_t(y, w, ld, 0, g);
    }
    let (m, k) = (y.len() / b, g.len() / b);
    if thin(m, k) {
        for (yj, gj) in y.chunks_exact_mut(m).zip(g.chunks_exact(k)) {
            T::gemv_t(yj, w, ld, 0, gj);
        }
        return;
    }
    T::gemm(y, m, Op::T(w, ld), Op::N(g, k), [m, b, k]);
}

/// Products with this few rows or columns of `W` (the slow layer's S = 8)
/// go column by column through the matrix-vector kernels: a GEMM call's
/// fixed cost is more than their work.
#[inline]
fn thin(m: usize, k: usize) -> bool {
    m.min(k) < THIN
}

/// See [`thin`].
const THIN: usize = 16;

/// [`mm_t`] for the columns `c0..c0 + y.len() / b` of `W` (one worker's,
/// [`gemv_t_cols`] for one column).
#[inline]
pub(crate) fn mm_t_cols<T: Float>(y: &mut [T], w: &[T], ld: usize, c0: usize, g: &[T], b: usize) {
    if b == 1 {
        return gemv_t_cols(y, w, ld, c0, g);
    }
    mm_t(y, &w[c0 * ld..], ld, g, b);
}

/// Each of the `out.len() / v.len()` columns of `out` set to `v` (a bias
/// broadcast over a block's columns).
#[inline]
pub(crate) fn fill_cols<T: Copy>(out: &mut [T], v: &[T]) {
    for c in out.chunks_exact_mut(v.len()) {
        c.copy_from_slice(v);
    }
}

/// `dW += A B^T` with `A` (`rows x n`) and `B` (`cols x n`) column-major: the
/// weight gradient summed over `n` steps in one product. When both sides
/// exceed 5, nalgebra hands it to matrixmultiply (`B^T` is a strided view,
/// not a copy); below that nalgebra falls back to a slow generic loop, so the
/// thin shapes (`F x D`, `F x S`, `S x F`, `D x F`) use [`thin_gemm`], and a
/// short-and-wide `dW` goes through `scratch` as its transpose.
pub(crate) fn grad_gemm<T: Float>(
    dw: &mut [T],
    rows: usize,
    cols: usize,
    a: &[T],
    b: &[T],
    n: usize,
    scratch: &mut [T],
) {
    if n == 0 {
        return;
    }
    const SMALL: usize = 5;
    if rows > SMALL && cols > SMALL && n > SMALL {
        let mut dw = DMatrixViewMut::from_slice(dw, rows, cols);
        let a = DMatrixView::from_slice(&a[..rows * n], rows, n);
        let bt = DMatrixView::from_slice_with_strides(&b[..cols * n], n, cols, cols, 1);
        dw.gemm(T::one(), &a, &bt, T::one());
    } else if cols <= rows {
        thin_gemm(dw, rows, cols, a, b, n);
    } else {
        // dW^T (cols x rows) = B A^T, then added transposed.
        let t = &mut scratch[..rows * cols];
        t.fill(T::zero());
        thin_gemm(t, cols, rows, b, a, n);
        for j in 0..cols {
            for i in 0..rows {
                dw[j * rows + i] += t[i * cols + j];
            }
        }
    }
}

/// `dW += A B^T` as [`grad_gemm`] computes it, through faer's GEMM: the
/// weight gradients of a block of sequences, summed over `n` = steps x
/// columns (the block pass; one sequence keeps [`grad_gemm`]'s bits).
pub(crate) fn grad_gemm_block<T: Float>(
    dw: &mut [T],
    rows: usize,
    cols: usize,
    a: &[T],
    b: &[T],
    n: usize,
) {
    T::gemm(dw, rows, Op::N(a, rows), Op::T(b, cols), [rows, cols, n]);
}

/// Columns `j0..j0 + cw` of `dW += A B^T` (`dw` holds just those columns,
/// `rows x cw`; `B` is `ld x n` and its rows `j0..` are taken) when both
/// sides are large: the same matrixmultiply product as [`grad_gemm`]
/// restricted to those columns, so every entry is the same bits.
pub(crate) fn grad_gemm_cols<T: Float>(
    dw: &mut [T],
    rows: usize,
    (j0, cw, ld): (usize, usize, usize),
    a: &[T],
    b: &[T],
    n: usize,
) {
    if n == 0 || cw == 0 {
        return;
    }
    let mut dw = DMatrixViewMut::from_slice(dw, rows, cw);
    let a = DMatrixView::from_slice(&a[..rows * n], rows, n);
    let bt = DMatrixView::from_slice_with_strides(&b[j0..j0 + (n - 1) * ld + cw], n, cw, ld, 1);
    dw.gemm(T::one(), &a, &bt, T::one());
}

/// `C += A B^T` for `C` (`rows x cols`) with few columns: each column of `C`
/// (contiguous, `rows` long) gets `sum_t A[:, t] B[j, t]`, two steps at a time.
/// The loop autovectorises; run under [`crate::simd::vectorized`] it uses the
/// CPU's widest vectors instead of SSE2.
fn thin_gemm<T: Float>(c: &mut [T], rows: usize, cols: usize, a: &[T], b: &[T], n: usize) {
    struct ThinGemm<'a, T>(&'a mut [T], usize, usize, &'a [T], &'a [T], usize);
    impl<T: Float> pulp::WithSimd for ThinGemm<'_, T> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) {
            let ThinGemm(c, rows, cols, a, b, n) = self;
            thin_gemm_body(c, rows, cols, a, b, n);
        }
    }
    crate::simd::vectorized(ThinGemm(c, rows, cols, a, b, n));
}

#[inline(always)]
fn thin_gemm_body<T: Float>(c: &mut [T], rows: usize, cols: usize, a: &[T], b: &[T], n: usize) {
    let mut t = 0;
    while t + 2 <= n {
        let (a0, a1) = (
            &a[t * rows..(t + 1) * rows],
            &a[(t + 1) * rows..(t + 2) * rows],
        );
        let (b0, b1) = (
            &b[t * cols..(t + 1) * cols],
            &b[(t + 1) * cols..(t + 2) * cols],
        );
        for ((cj, &s0), &s1) in c.chunks_exact_mut(rows).zip(b0).zip(b1) {
            for ((ci, &x0), &x1) in cj.iter_mut().zip(a0).zip(a1) {
                *ci += x0 * s0 + x1 * s1;
            }
        }
        t += 2;
    }
    if t < n {
        let (a0, b0) = (&a[t * rows..(t + 1) * rows], &b[t * cols..(t + 1) * cols]);
        for (cj, &s0) in c.chunks_exact_mut(rows).zip(b0) {
            for (ci, &x0) in cj.iter_mut().zip(a0) {
                *ci += x0 * s0;
            }
        }
    }
}

/// `db += sum over columns of A` (`rows x n`): a bias gradient.
pub(crate) fn add_col_sums<T: Float>(db: &mut [T], a: &[T], n: usize) {
    let rows = db.len();
    for col in a.chunks_exact(rows).take(n) {
        for (b, &v) in db.iter_mut().zip(col) {
            *b += v;
        }
    }
}

/// Column `k` of a column-major buffer with `rows` rows.
#[inline]
pub(crate) fn col<T>(buf: &[T], rows: usize, k: usize) -> &[T] {
    &buf[k * rows..(k + 1) * rows]
}

/// Column `k` of a column-major buffer, mutable.
#[inline]
pub(crate) fn col_mut<T>(buf: &mut [T], rows: usize, k: usize) -> &mut [T] {
    &mut buf[k * rows..(k + 1) * rows]
}

/// `y += W[:, c0..c0 + y.len()]^T g` for column-major `W` with `ld >=
/// g.len()` rows (the first `g.len()` summed): full-length dot products for
/// one worker's columns, each the same bits as in [`gemv_t`] over every
/// column (columns go in blocks of four from `c0`, which the row ranges
/// keep at a multiple of 16).
#[inline]
pub(crate) fn gemv_t_cols<T: Float>(y: &mut [T], w: &[T], ld: usize, c0: usize, g: &[T]) {
    T::gemv_t(y, &w[c0 * ld..(c0 + y.len()) * ld], ld, 0, g);
}
