//! The float types the networks run on: f32 for training, f64 for checks.

use crate::simd;

/// A float the networks are generic over (implemented for `f32` and `f64`).
///
/// `nalgebra::RealField` gives `tanh`, `exp` and `sqrt`; `'static` lets
/// nalgebra's `gemm` dispatch to matrixmultiply's SIMD kernels for f32/f64.
pub trait Float: nalgebra::RealField + Copy + Send + Sync + 'static {
    /// Converts from f64 (rounding for f32).
    fn of_f64(x: f64) -> Self;
    /// Converts to f64 (exact).
    fn as_f64(self) -> f64;
    /// `y += W[r0.., :] x` for column-major `W` with `ld` rows and
    /// `x.len()` columns (rows `r0..r0 + y.len()`), SIMD.
    fn gemv(y: &mut [Self], w: &[Self], ld: usize, r0: usize, x: &[Self]);
    /// `y += W[r0.., :]^T g` for column-major `W` with `ld` rows and
    /// `y.len()` columns (rows `r0..r0 + g.len()`), SIMD.
    fn gemv_t(y: &mut [Self], w: &[Self], ld: usize, r0: usize, g: &[Self]);
    /// `C += A B` on one thread, for the batched passes (faer's GEMM): `C` is
    /// `m x n` column-major with columns `ldc` apart, `A` is `m x k` and `B`
    /// is `k x n` (each an [`Op`] over a column-major slice).
    fn gemm(c: &mut [Self], ldc: usize, a: Op<'_, Self>, b: Op<'_, Self>, mnk: [usize; 3]);
    /// `tanh` of every element (f32: a vectorised rational approximation
    /// within 4e-7; f64: libm).
    fn tanh_all(v: &mut [Self]);
    /// Logistic sigmoid of every element (f32 through the same `tanh`).
    fn sigmoid_all(v: &mut [Self]);
}

/// An operand of [`Float::gemm`] (`r x c`), from a column-major slice with
/// columns `ld` apart.
#[derive(Debug, Clone, Copy)]
pub enum Op<'a, T> {
    /// `A[i, j] = w[i + j ld]`.
    N(&'a [T], usize),
    /// `A = W^T` with `W` (`c x r`) stored so: `A[i, j] = w[j + i ld]`.
    T(&'a [T], usize),
}

/// [`Float::gemm`] through faer, for one concrete float type.
macro_rules! faer_gemm {
    ($t:ty) => {
        fn gemm(c: &mut [$t], ldc: usize, a: Op<'_, $t>, b: Op<'_, $t>, mnk: [usize; 3]) {
            use faer::{Accum, MatMut, MatRef, Par, linalg::matmul::matmul};
            let [m, n, k] = mnk;
            if m == 0 || n == 0 || k == 0 {
                return;
            }
            fn view<'a>(op: Op<'a, $t>, rows: usize, cols: usize) -> MatRef<'a, $t> {
                match op {
                    Op::N(w, ld) => MatRef::from_column_major_slice_with_stride(w, rows, cols, ld),
                    Op::T(w, ld) => {
                        MatRef::from_column_major_slice_with_stride(w, cols, rows, ld).transpose()
                    }
                }
            }
            let dst = MatMut::from_column_major_slice_with_stride_mut(c, m, n, ldc);
            matmul(dst, Accum::Add, view(a, m, k), view(b, k, n), 1.0, Par::Seq);
        }
    };
}

impl Float for f32 {
    faer_gemm!(f32);
    fn gemv(y: &mut [Self], w: &[Self], ld: usize, r0: usize, x: &[Self]) {
        simd::f32k::gemv(y, w, ld, r0, x);
    }
    fn gemv_t(y: &mut [Self], w: &[Self], ld: usize, r0: usize, g: &[Self]) {
        simd::f32k::gemv_t(y, w, ld, r0, g);
    }
    fn tanh_all(v: &mut [Self]) {
        simd::f32k::tanh_all(v);
    }
    fn sigmoid_all(v: &mut [Self]) {
        simd::f32k::sigmoid_all(v);
    }
    fn of_f64(x: f64) -> Self {
        x as f32
    }
    fn as_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Float for f64 {
    faer_gemm!(f64);
    fn gemv(y: &mut [Self], w: &[Self], ld: usize, r0: usize, x: &[Self]) {
        simd::f64k::gemv(y, w, ld, r0, x);
    }
    fn gemv_t(y: &mut [Self], w: &[Self], ld: usize, r0: usize, g: &[Self]) {
        simd::f64k::gemv_t(y, w, ld, r0, g);
    }
    fn tanh_all(v: &mut [Self]) {
        simd::f64k::tanh_all(v);
    }
    fn sigmoid_all(v: &mut [Self]) {
        simd::f64k::sigmoid_all(v);
    }
    fn of_f64(x: f64) -> Self {
        x
    }
    fn as_f64(self) -> f64 {
        self
    }
}
