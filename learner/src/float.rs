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
    /// `tanh` of every element (f32: a vectorised rational approximation
    /// within 4e-7; f64: libm).
    fn tanh_all(v: &mut [Self]);
    /// Logistic sigmoid of every element (f32 through the same `tanh`).
    fn sigmoid_all(v: &mut [Self]);
}

impl Float for f32 {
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
