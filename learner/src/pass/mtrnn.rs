//! MTRNN forward and backward passes (MODEL.md, Eq. 4) of one worker:
//! leaky-integrator units, synchronous update, input mixing with alpha.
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
//!
//! A worker computes its own fast rows; the slow layer (S rows) and the
//! output, every worker alike. One meeting per step each way: the new h^f
//! (forward) and every row of a_t (backward), after which each worker takes
//! the full dot products `W^T a` for its own columns.

use super::common::output;
use super::exchange::Exchange;
use super::{Bwd, Fwd, Lane, Sweep, Worker, pre_rows};
use crate::float::Float;
use crate::grads::GradJob;
use crate::kernels::{col, col_mut, fill_cols, mm, mm_t, mm_t_cols};
use crate::layout::Sizes;
use crate::layout::mtrnn_ix::*;

pub(super) fn forward<T: Float, E: Exchange<T>>(w: Worker<'_, T, E, Fwd>) {
    let (inp, lane, ex, mut out) = w.parts();
    let net = inp.net;
    let (s, b) = (inp.dims.s, inp.dims.b);
    let (kf, lf, ks, ls) = inp.dims.leaks();
    let (fw, ld) = (inp.w, inp.w.ld);
    let (w_fx, w_ff, w_fs, b_f) = (
        fw.fast(FAST_FROM_INPUT),
        fw.fast(FAST_FROM_FAST),
        fw.fast(FAST_FROM_SLOW),
        net.tensor(FAST_BIAS),
    );
    let (w_ss, b_s) = (net.tensor(SLOW_FROM_SLOW), net.tensor(SLOW_BIAS));
    let b_y = net.tensor(OUTPUT_BIAS);
    let rows = ex.rows();
    let (r0, own) = (rows.start, inp.dims.own(&rows));
    lane.start(inp.p, &mut out);
    lane.u_f.fill(T::zero());
    lane.u_s.copy_from_slice(inp.p);
    for t in 0..inp.n {
        inp.mix.input(&mut lane.x_mix, &lane.y, inp.x, t);
        // Own fast rows.
        let terms = [
            (w_fx, &lane.x_mix[..]),
            (w_ff, &lane.h_f),
            (w_fs, &lane.h_s),
        ];
        pre_rows(&mut lane.pre_f, b_f, terms, (ld, r0, b));
        let h_own = &mut lane.h_f_new[own.clone()];
        for ((u, &a), h) in lane.u_f.iter_mut().zip(&lane.pre_f).zip(h_own.iter_mut()) {
            *u = lf * *u + kf * a;
            *h = *u;
        }
        T::tanh_all(h_own);
        // The slow layer, from the previous h^f.
        let pre_s = &mut lane.pre_s;
        fill_cols(pre_s, b_s);
        mm_t(pre_s, fw.slow_t(0), ld, &lane.h_f, b);
        mm(pre_s, w_ss, s, 0, &lane.h_s, b);
        for ((u, &a), h) in lane
            .u_s
            .iter_mut()
            .zip(pre_s.iter())
            .zip(lane.h_s.iter_mut())
        {
            *u = ls * *u + ks * a;
            *h = *u;
        }
        T::tanh_all(&mut lane.h_s);
        ex.share(&mut lane.h_f_new);
        std::mem::swap(&mut lane.h_f, &mut lane.h_f_new);
        output(&mut lane.y, fw.out_t(), ld, b_y, &lane.h_f, b);
        if let Some(o) = &mut out {
            o.step(inp, t, [&lane.x_mix, &lane.h_f, &lane.h_s, &lane.y]);
        }
    }
}

pub(super) fn backward<T: Float, E: Exchange<T>>(w: Worker<'_, T, E, Bwd>) {
    let (inp, lane, ex, mut out) = w.parts();
    let net = inp.net;
    let (f, s, b) = (inp.dims.f, inp.dims.s, inp.dims.b);
    let (kf, lf, ks, ls) = inp.dims.leaks();
    let (fw, ld) = (inp.w, inp.w.ld);
    let (w_fx, w_ff, w_fs, w_ss) = (
        fw.fast(FAST_FROM_INPUT),
        fw.fast(FAST_FROM_FAST),
        fw.fast(FAST_FROM_SLOW),
        net.tensor(SLOW_FROM_SLOW),
    );
    let one = T::one();
    let rows = ex.rows();
    let own = inp.dims.own(&rows);
    let (r0, m) = (rows.start, own.len());
    let Lane {
        a_f: [a_f, ..],
        a_full,
        a_s: a_s_all,
        rec_f,
        cur_f,
        carry_f,
        rec_s,
        carry_s,
        g_x,
        g_out,
        ..
    } = lane;
    for v in [
        &mut *rec_f,
        &mut *carry_f,
        &mut *rec_s,
        &mut *carry_s,
        &mut *g_x,
    ] {
        v.fill(T::zero());
    }
    for t in (0..inp.n).rev() {
        inp.output_back(t, g_x, g_out, rec_f, cur_f, r0);
        let af_t = col_mut(a_f, m, t);
        let h1 = &col(inp.hf, f * b, t + 1)[own.clone()];
        for (((a, &g), &h), c) in af_t
            .iter_mut()
            .zip(cur_f.iter())
            .zip(h1)
            .zip(carry_f.iter_mut())
        {
            let gu = g * (one - h * h) + *c;
            *a = kf * gu;
            *c = lf * gu;
        }
        for (((a, &g), &h), c) in a_s_all[0]
            .iter_mut()
            .zip(rec_s.iter())
            .zip(col(inp.hs, s * b, t + 1))
            .zip(carry_s.iter_mut())
        {
            let gu = g * (one - h * h) + *c;
            *a = ks * gu;
            *c = ls * gu;
        }
        if let Some(o) = &mut out {
            o.step(t, g_out, a_s_all);
        }
        // Every row of a_t, then W^T a: full dot products, for the own
        // columns of W_ff (the own rows of h^f_{t-1}) and for every column
        // of the thin W_fx and W_fs, as one thread computes them.
        a_full[own.clone()].copy_from_slice(col(a_f, m, t));
        ex.share(a_full);
        let a_s: &[T] = &a_s_all[0];
        rec_f.fill(T::zero());
        mm_t_cols(rec_f, w_ff, ld, r0, a_full, b);
        mm(rec_f, fw.slow_t(0), ld, r0, a_s, b);
        rec_s.fill(T::zero());
        mm_t(rec_s, w_fs, ld, a_full, b);
        mm_t(rec_s, w_ss, s, a_s, b);
        g_x.fill(T::zero());
        mm_t(g_x, w_fx, ld, a_full, b);
    }
    if let Some(o) = out {
        // u^s_{-1} = p and h^s_{-1} = tanh p both depend on p.
        for (((g, &r), &c), &h) in
            o.dp.iter_mut()
                .zip(rec_s.iter())
                .zip(carry_s.iter())
                .zip(&inp.hs[..s * b])
        {
            *g = r * (one - h * h) + c;
        }
    }
}

/// Every weight gradient as one GEMM over the steps (and the block's
/// columns): `dW = A H_prev^T`.
pub(super) fn weight_jobs<'a, T: Float>(sz: Sizes, w: &Sweep<'a, T>) -> Vec<GradJob<'a, T>> {
    let (d, f, s) = (sz.input, sz.fast, sz.slow);
    let fb = f * w.b;
    let (a_f, a_s) = (&w.a_f[0][..], &w.a_s[0][..]);
    let job = GradJob::new;
    vec![
        job(FAST_FROM_INPUT, f, d, a_f, Some(w.xt)),
        job(FAST_FROM_FAST, f, f, a_f, Some(w.hf)),
        job(FAST_FROM_SLOW, f, s, a_f, Some(w.hs)),
        job(FAST_BIAS, f, 0, a_f, None),
        job(SLOW_FROM_FAST, s, f, a_s, Some(w.hf)),
        job(SLOW_FROM_SLOW, s, s, a_s, Some(w.hs)),
        job(SLOW_BIAS, s, 0, a_s, None),
        job(OUTPUT_FROM_FAST, d, f, w.gout, Some(&w.hf[fb..])),
        job(OUTPUT_BIAS, d, 0, w.gout, None),
    ]
}
