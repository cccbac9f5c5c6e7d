//! The pieces both models share: the input mixing, the time constant's leak,
//! the output layer and its gradient, and the squared error.

use crate::float::Float;
use crate::kernels::{col, fill_cols, mm, mm_t};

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

    /// The mixed input x~_t into `xin` (`D x b`, a column per sequence):
    /// `first * x_0` at t = 0 (0 for a hidden channel), else `alpha y_t +
    /// (1 - alpha) x_t` per channel, with `y` the prediction of step t.
    #[inline]
    pub fn input(&self, xin: &mut [T], y: &[T], x: &[T], t: usize) {
        let (xs, d) = (col(x, xin.len(), t), self.first.len());
        if t == 0 {
            for (oc, xc) in xin.chunks_exact_mut(d).zip(xs.chunks_exact(d)) {
                for ((o, &xv), &w) in oc.iter_mut().zip(xc).zip(self.first) {
                    *o = w * xv;
                }
            }
        } else {
            let cols = xin.chunks_exact_mut(d).zip(y.chunks_exact(d));
            for ((oc, yc), xc) in cols.zip(xs.chunks_exact(d)) {
                for (((o, &yv), &xv), &a) in oc.iter_mut().zip(yc).zip(xc).zip(self.alpha(t)) {
                    *o = a * yv + (T::one() - a) * xv;
                }
            }
        }
    }

    /// Adds to `se[j]` the squared error of column j of prediction `y`
    /// against frame `k` of `x`, over the channels in the loss, for each
    /// column whose sequence has frame `k` (`k <= steps[j]`).
    #[inline]
    pub fn squared_errors(&self, se: &mut [T], y: &[T], x: &[T], k: usize, steps: &[usize]) {
        let d = self.loss.len();
        let cols = y.chunks_exact(d).zip(col(x, y.len(), k).chunks_exact(d));
        for (((yc, xc), se), &n) in cols.zip(se.iter_mut()).zip(steps) {
            if k > n {
                continue;
            }
            let mut sum = T::zero();
            for ((&v, &target), &lw) in yc.iter().zip(xc).zip(self.loss) {
                let e = v - target;
                sum += lw * e * e;
            }
            *se += sum;
        }
    }

    /// Output-layer gradient of step t into `gout`: from the loss (`scale[j]`
    /// times the error of y_{t+1} in column j, for a sequence that has frame
    /// t + 1) and from the feedback gradient `gx` on x~_{t+1}, which took
    /// y_{t+1} with step t+1's ratio; through tanh.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn output_grad(
        &self,
        gout: &mut [T],
        y: &[T],
        x: &[T],
        gx: &[T],
        (scale, steps): (&[T], &[usize]),
        t: usize,
    ) {
        let (db, d) = (gout.len(), self.loss.len());
        let (yk, xk) = (col(y, db, t + 1), col(x, db, t + 1));
        let alpha = self.alpha(t + 1);
        for (j, (&sc, &n)) in scale.iter().zip(steps).enumerate() {
            let sc = if t < n { sc } else { T::zero() };
            let c = j * d;
            for i in 0..d {
                let (yv, xv) = (yk[c + i], xk[c + i]);
                let gy = sc * self.loss[i] * (yv - xv) + alpha[i] * gx[c + i];
                gout[c + i] = gy * (T::one() - yv * yv);
            }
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

/// The prediction y_{t+1} = tanh(W_yf h^f_t + b_y) into `y` (`D x b`), from
/// `wt` = W_yf^T (F x D, columns of `ld` rows): D dot products of length F
/// per column.
#[inline]
pub(crate) fn output<T: Float>(y: &mut [T], wt: &[T], ld: usize, bias: &[T], h: &[T], b: usize) {
    fill_cols(y, bias);
    mm_t(y, wt, ld, h, b);
    T::tanh_all(y);
}

/// A time constant's factors (1/tau, 1 - 1/tau).
#[inline]
pub(crate) fn leak<T: Float>(tau: f64) -> (T, T) {
    let k = T::of_f64(1.0 / tau);
    (k, T::one() - k)
}

/// `out = bias + sum of W v` over `terms` in order, for the rows `r0..r0 +
/// m` of column-major weights with `ld` rows, in each of `b` columns (`m =
/// out.len() / b`): one worker's rows of a fast-layer pre-activation.
#[inline]
pub(crate) fn pre_rows<T: Float>(
    out: &mut [T],
    bias: &[T],
    terms: [(&[T], &[T]); 3],
    (ld, r0, b): (usize, usize, usize),
) {
    let m = out.len() / b;
    fill_cols(out, &bias[r0..r0 + m]);
    for (w, v) in terms {
        mm(out, w, ld, r0, v, b);
    }
}
