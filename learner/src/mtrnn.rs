//! MTRNN forward and backward passes (MODEL.md, Eq. 4): leaky-integrator
//! units, synchronous update, input mixing with alpha.
//!
//! Forward, step t = 0..n-1 (buffer column k = t + 1; column 0 holds the
//! initial state u^f = 0, h^f = 0, u^s = p, h^s = tanh p):
//!
//! ```text
//! x~_t  = x_0 (t = 0),  alpha y_t + (1 - alpha) x_t (t >= 1)
//! u^f_t = (1 - 1/tau_f) u^f_{t-1} + (1/tau_f)(W_fx x~_t + W_ff h^f_{t-1} + W_fs h^s_{t-1} + b_f)
//! u^s_t = (1 - 1/tau_s) u^s_{t-1} + (1/tau_s)(W_sf h^f_{t-1} + W_ss h^s_{t-1} + b_s)
//! y_{t+1} = tanh(W_yf h^f_t + b_y)
//! ```
//!
//! Backward keeps, going down in t: the gradient reaching h_t through the
//! recurrence from step t + 1 (`rec`), the leak's carry into u_{t-1}
//! (`carry`), and the gradient on x~_{t+1}, which reaches y_{t+1} through the
//! feedback path with factor alpha. The per-step pre-activation gradients
//! `a_t = (1/tau) dL/du_t` are stored so that every weight gradient is one
//! GEMM over time afterwards: `dW = A H_prev^T`.

use crate::float::Float;
use crate::grads::{self, Job};
use crate::kernels::{col, col_mut, col_pair, gemv, gemv_t};
use crate::layout::mtrnn_ix::*;
use crate::network::{Network, Workspace};

/// Mixed input x~_t into `xt` column t: `first * x_0` at t = 0 (0 for a
/// hidden channel), else `alpha y_t + (1 - alpha) x_t` per channel.
#[inline]
pub(crate) fn mix_input<T: Float>(xt: &mut [T], y: &[T], x: &[T], m: &Mix<'_, T>, t: usize) {
    let d = m.first.len();
    let out = col_mut(xt, d, t);
    let xs = col(x, d, t);
    if t == 0 {
        for ((o, &xv), &w) in out.iter_mut().zip(xs).zip(m.first) {
            *o = w * xv;
        }
    } else {
        let ys = col(y, d, t);
        for (((o, &yv), &xv), &a) in out.iter_mut().zip(ys).zip(xs).zip(m.alpha(t)) {
            *o = a * yv + (T::one() - a) * xv;
        }
    }
}

/// The per-channel masks of a pass, borrowed from the workspace.
pub(crate) struct Mix<'a, T> {
    pub first: &'a [T],
    pub early: &'a [T],
    pub late: &'a [T],
    pub late_from: usize,
    pub loss: &'a [T],
}

impl<T> Mix<'_, T> {
    /// Per-channel ratio of step t >= 1.
    #[inline]
    pub fn alpha(&self, t: usize) -> &[T] {
        if t >= self.late_from {
            self.late
        } else {
            self.early
        }
    }
}

/// Splits the mask fields off a workspace so the pass can borrow the rest.
macro_rules! mix_of {
    ($ws:expr) => {
        $crate::mtrnn::Mix {
            first: &$ws.first_w,
            early: &$ws.alpha_early,
            late: &$ws.alpha_late,
            late_from: $ws.late_from,
            loss: &$ws.loss_w,
        }
    };
}
pub(crate) use mix_of;

/// y_{t+1} = tanh(W_yf h^f_t + b_y) into `y` column k, from `wt` = W_yf^T
/// (F x D); returns its squared error over the channels in the loss.
#[inline]
pub(crate) fn output<T: Float>(
    y: &mut [T],
    wt: &[T],
    b: &[T],
    h: &[T],
    x: &[T],
    loss: &[T],
    k: usize,
) -> T {
    let d = b.len();
    let yk = col_mut(y, d, k);
    yk.copy_from_slice(b);
    gemv_t(yk, wt, h);
    T::tanh_all(yk);
    let mut se = T::zero();
    for ((&v, &target), &lw) in yk.iter().zip(col(x, d, k)).zip(loss) {
        let e = v - target;
        se += lw * e * e;
    }
    se
}

/// Output-layer backward of step t: gout_t from the loss and the feedback
/// gradient `gx` (on x~_{t+1}, which took y_{t+1} with step t+1's ratio).
#[inline]
pub(crate) fn output_backward<T: Float>(
    gout: &mut [T],
    y: &[T],
    x: &[T],
    gx: &[T],
    t: usize,
    scale: T,
    m: &Mix<'_, T>,
) {
    let d = gx.len();
    let go = col_mut(gout, d, t);
    let (yk, xk) = (col(y, d, t + 1), col(x, d, t + 1));
    let alpha = m.alpha(t + 1);
    for i in 0..d {
        let gy = scale * m.loss[i] * (yk[i] - xk[i]) + alpha[i] * gx[i];
        go[i] = gy * (T::one() - yk[i] * yk[i]);
    }
}

/// Time-constant factors (1/tau, 1 - 1/tau).
pub(crate) fn leak<T: Float>(tau: f64) -> (T, T) {
    let k = T::of_f64(1.0 / tau);
    (k, T::one() - k)
}

pub(crate) fn forward<T: Float>(net: &Network<T>, ws: &mut Workspace<T>, x: &[T], n: usize) -> T {
    let sz = net.spec().sizes;
    let (d, f, s) = (sz.input, sz.fast, sz.slow);
    let (kf, lf) = leak::<T>(net.spec().tau_fast);
    let (ks, ls) = leak::<T>(net.spec().tau_slow);
    let (w_fx, w_ff, w_fs, b_f) = (
        net.tensor(FAST_FROM_INPUT),
        net.tensor(FAST_FROM_FAST),
        net.tensor(FAST_FROM_SLOW),
        net.tensor(FAST_BIAS),
    );
    let (w_ss, b_s) = (net.tensor(SLOW_FROM_SLOW), net.tensor(SLOW_BIAS));
    let b_y = net.tensor(OUTPUT_BIAS);
    let loss_channels = ws.loss_channels;
    let mix = mix_of!(ws);
    let Workspace {
        p,
        xt,
        y,
        hf,
        hs,
        uf,
        us,
        vf,
        vs,
        wt_out,
        wt_sf: [wt_sf, ..],
        ..
    } = ws;
    let [pre_f, ..] = vf;
    let [pre_s, ..] = vs;
    uf[..f].fill(T::zero());
    hf[..f].fill(T::zero());
    us[..s].copy_from_slice(p);
    for (h, &u) in hs[..s].iter_mut().zip(p.iter()) {
        *h = u.tanh();
    }
    let mut se = T::zero();
    for t in 0..n {
        mix_input(xt, y, x, &mix, t);
        let (xin, hf0, hs0) = (col(xt, d, t), col(hf, f, t), col(hs, s, t));
        pre_f.copy_from_slice(b_f);
        gemv(pre_f, w_fx, xin);
        gemv(pre_f, w_ff, hf0);
        gemv(pre_f, w_fs, hs0);
        pre_s.copy_from_slice(b_s);
        gemv_t(pre_s, wt_sf, hf0);
        gemv(pre_s, w_ss, hs0);
        let (u0, u1) = col_pair(uf, f, t);
        for ((u1, &u0), &a) in u1.iter_mut().zip(u0).zip(pre_f.iter()) {
            *u1 = lf * u0 + kf * a;
        }
        let (u0, u1) = col_pair(us, s, t);
        for ((u1, &u0), &a) in u1.iter_mut().zip(u0).zip(pre_s.iter()) {
            *u1 = ls * u0 + ks * a;
        }
        let h = col_mut(hf, f, t + 1);
        h.copy_from_slice(col(uf, f, t + 1));
        T::tanh_all(h);
        let h = col_mut(hs, s, t + 1);
        h.copy_from_slice(col(us, s, t + 1));
        T::tanh_all(h);
        se += output(y, wt_out, b_y, col(hf, f, t + 1), x, mix.loss, t + 1);
    }
    se / T::of_f64((n * loss_channels) as f64)
}

pub(crate) fn backward<T: Float>(
    net: &Network<T>,
    ws: &mut Workspace<T>,
    x: &[T],
    n: usize,
    grad: Option<&mut [T]>,
) {
    let sz = net.spec().sizes;
    let (d, f, s) = (sz.input, sz.fast, sz.slow);
    let (kf, lf) = leak::<T>(net.spec().tau_fast);
    let (ks, ls) = leak::<T>(net.spec().tau_slow);
    let (w_fx, w_ff, w_fs) = (
        net.tensor(FAST_FROM_INPUT),
        net.tensor(FAST_FROM_FAST),
        net.tensor(FAST_FROM_SLOW),
    );
    let w_ss = net.tensor(SLOW_FROM_SLOW);
    let scale = T::of_f64(2.0 / (n * ws.loss_channels) as f64);
    let mix = mix_of!(ws);
    let Workspace {
        dp,
        xt,
        y,
        hf,
        hs,
        af,
        as_,
        gout,
        vf,
        vs,
        vd: gx,
        scratch,
        wt_out,
        wt_sf: [wt_sf, ..],
        ..
    } = ws;
    let ([a_f, ..], [a_s, ..]) = (af, as_);
    let [rec_f, cur_f, carry_f, _] = vf;
    let [rec_s, carry_s, ..] = vs;
    for v in [
        &mut *rec_f,
        &mut *carry_f,
        &mut *rec_s,
        &mut *carry_s,
        &mut *gx,
    ] {
        v.fill(T::zero());
    }
    for t in (0..n).rev() {
        output_backward(gout, y, x, gx, t, scale, &mix);
        cur_f.copy_from_slice(rec_f);
        gemv(cur_f, wt_out, col(gout, d, t));
        let af_t = col_mut(a_f, f, t);
        for (((a, &g), &h), c) in af_t
            .iter_mut()
            .zip(cur_f.iter())
            .zip(col(hf, f, t + 1))
            .zip(carry_f.iter_mut())
        {
            let gu = g * (T::one() - h * h) + *c;
            *a = kf * gu;
            *c = lf * gu;
        }
        let as_t = col_mut(a_s, s, t);
        for (((a, &g), &h), c) in as_t
            .iter_mut()
            .zip(rec_s.iter())
            .zip(col(hs, s, t + 1))
            .zip(carry_s.iter_mut())
        {
            let gu = g * (T::one() - h * h) + *c;
            *a = ks * gu;
            *c = ls * gu;
        }
        let (af_t, as_t) = (col(a_f, f, t), col(a_s, s, t));
        rec_f.fill(T::zero());
        gemv_t(rec_f, w_ff, af_t);
        gemv(rec_f, wt_sf, as_t);
        rec_s.fill(T::zero());
        gemv_t(rec_s, w_fs, af_t);
        gemv_t(rec_s, w_ss, as_t);
        gx.fill(T::zero());
        gemv_t(gx, w_fx, af_t);
    }
    // u^s_{-1} = p and h^s_{-1} = tanh p both depend on p.
    for (((g, &r), &c), &h) in dp
        .iter_mut()
        .zip(rec_s.iter())
        .zip(carry_s.iter())
        .zip(&hs[..s])
    {
        *g = r * (T::one() - h * h) + c;
    }
    // Recognition freezes the weights: no weight gradients at all.
    let Some(grad) = grad else {
        return;
    };
    weight_grads(
        net,
        grad,
        a_f,
        a_s,
        hf,
        hs,
        xt,
        gout,
        std::slice::from_mut(scratch),
        n,
    );
}

/// Every weight gradient as one GEMM over the `n` steps: `dW = A H_prev^T`,
/// on as many threads as `scratch` has buffers (`grads.rs`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn weight_grads<T: Float>(
    net: &Network<T>,
    grad: &mut [T],
    a_f: &[T],
    a_s: &[T],
    hf: &[T],
    hs: &[T],
    xt: &[T],
    gout: &[T],
    scratch: &mut [Vec<T>],
    n: usize,
) {
    let sz = net.spec().sizes;
    let (d, f, s) = (sz.input, sz.fast, sz.slow);
    let job = Job::new;
    let jobs = vec![
        job(FAST_FROM_INPUT, f, d, a_f, Some(xt)),
        job(FAST_FROM_FAST, f, f, a_f, Some(hf)),
        job(FAST_FROM_SLOW, f, s, a_f, Some(hs)),
        job(FAST_BIAS, f, 0, a_f, None),
        job(SLOW_FROM_FAST, s, f, a_s, Some(hf)),
        job(SLOW_FROM_SLOW, s, s, a_s, Some(hs)),
        job(SLOW_BIAS, s, 0, a_s, None),
        job(OUTPUT_FROM_FAST, d, f, gout, Some(&hf[f..])),
        job(OUTPUT_BIAS, d, 0, gout, None),
    ];
    grads::run(net, grad, jobs, n, scratch);
}
