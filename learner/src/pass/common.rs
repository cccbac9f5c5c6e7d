//! The pieces both models share: the input mixing, the time constant's leak,
//! the output layer and its gradient, and the squared error.

use crate::float::Float;
use crate::kernels::{col, gemv_rows, gemv_t_ld};

/// The per-channel masks of a pass, borrowed from the workspace (see
/// `masks.rs`): input weight at step 0, ratio before / from `late_from`,
/// loss weight.
pub(crate) struct Mix<'a, T> {
    pub first: &'a [T],
    pub early: &'a [T],
    pub late: &'a [T],
    pub late_from: usize,
    pub loss: &'a [T],
}

impl<T: Float> Mix<'_, T> {
    /// Per-channel ratio of step t >= 1.
    #[inline]
    pub fn alpha(&self, t: usize) -> &[T] {
        if t >= self.late_from {
            self.late
        } else {
            self.early
        }
    }

    /// The mixed input x~_t into `xin`: `first * x_0` at t = 0 (0 for a
    /// hidden channel), else `alpha y_t + (1 - alpha) x_t` per channel, with
    /// `y` the prediction of step t.
    #[inline]
    pub fn input(&self, xin: &mut [T], y: &[T], x: &[T], t: usize) {
        let xs = col(x, xin.len(), t);
        if t == 0 {
            for ((o, &xv), &w) in xin.iter_mut().zip(xs).zip(self.first) {
                *o = w * xv;
            }
        } else {
            for (((o, &yv), &xv), &a) in xin.iter_mut().zip(y).zip(xs).zip(self.alpha(t)) {
                *o = a * yv + (T::one() - a) * xv;
            }
        }
    }

    /// Squared error of prediction `y` against frame `k` of `x`, over the
    /// channels in the loss.
    #[inline]
    pub fn squared_error(&self, y: &[T], x: &[T], k: usize) -> T {
        let mut se = T::zero();
        for ((&v, &target), &lw) in y.iter().zip(col(x, y.len(), k)).zip(self.loss) {
            let e = v - target;
            se += lw * e * e;
        }
        se
    }

    /// Output-layer gradient of step t into `gout`: from the loss (`scale`
    /// times the error of y_{t+1}) and from the feedback gradient `gx` on
    /// x~_{t+1}, which took y_{t+1} with step t+1's ratio; through tanh.
    #[inline]
    pub fn output_grad(&self, gout: &mut [T], y: &[T], x: &[T], gx: &[T], scale: T, t: usize) {
        let d = gout.len();
        let (yk, xk) = (col(y, d, t + 1), col(x, d, t + 1));
        let alpha = self.alpha(t + 1);
        for i in 0..d {
            let gy = scale * self.loss[i] * (yk[i] - xk[i]) + alpha[i] * gx[i];
            gout[i] = gy * (T::one() - yk[i] * yk[i]);
        }
    }
}

/// Splits the mask fields off a workspace so the pass can borrow the rest.
macro_rules! mix_of {
    ($ws:expr) => {
        $crate::pass::common::Mix {
            first: &$ws.first_w,
            early: &$ws.alpha_early,
            late: &$ws.alpha_late,
            late_from: $ws.late_from,
            loss: &$ws.loss_w,
        }
    };
}
pub(crate) use mix_of;

/// The prediction y_{t+1} = tanh(W_yf h^f_t + b_y) into `y`, from `wt` =
/// W_yf^T (F x D, columns of `ld` rows): D dot products of length F.
#[inline]
pub(crate) fn output<T: Float>(y: &mut [T], wt: &[T], ld: usize, b: &[T], h: &[T]) {
    y.copy_from_slice(b);
    gemv_t_ld(y, wt, ld, h);
    T::tanh_all(y);
}

/// A time constant's factors (1/tau, 1 - 1/tau).
#[inline]
pub(crate) fn leak<T: Float>(tau: f64) -> (T, T) {
    let k = T::of_f64(1.0 / tau);
    (k, T::one() - k)
}

/// `out = bias + sum of W v` over `terms` in order, for the rows `r0..r0 +
/// out.len()` of column-major weights with `ld` rows: one worker's rows of
/// a fast-layer pre-activation.
#[inline]
pub(crate) fn pre_rows<T: Float>(
    out: &mut [T],
    bias: &[T],
    terms: [(&[T], &[T]); 3],
    ld: usize,
    r0: usize,
) {
    out.copy_from_slice(&bias[r0..r0 + out.len()]);
    for (w, v) in terms {
        gemv_rows(out, w, ld, r0, v);
    }
}
