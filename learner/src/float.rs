//! The float types the networks run on: f32 for training, f64 for checks.

/// A float the networks are generic over (implemented for `f32` and `f64`).
///
/// `nalgebra::RealField` gives `tanh`, `exp` and `sqrt`; `'static` lets
/// nalgebra's `gemm` dispatch to matrixmultiply's SIMD kernels for f32/f64.
pub trait Float: nalgebra::RealField + Copy + Send + Sync + 'static {
    /// Converts from f64 (rounding for f32).
    fn of_f64(x: f64) -> Self;
    /// Converts to f64 (exact).
    fn as_f64(self) -> f64;
}

impl Float for f32 {
    fn of_f64(x: f64) -> Self {
        x as f32
    }
    fn as_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Float for f64 {
    fn of_f64(x: f64) -> Self {
        x
    }
    fn as_f64(self) -> f64 {
        self
    }
}
