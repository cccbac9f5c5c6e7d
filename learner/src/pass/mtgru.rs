//! MTGRU forward and backward passes (MODEL.md, Eqs. 5-8) of one worker.
//!
//! Each context layer is a GRU cell G(input, h) with the paper's update-gate
//! convention `G = (1 - z) h + z c`, mixed with the previous state by the
//! time constant: `h_t = (1/tau) G + (1 - 1/tau) h_{t-1}`. The fast cell's
//! input is `[x~_t ; h^s_{t-1}]`, the slow cell's is `h^f_{t-1}`; both read
//! only the previous step (synchronous update). Gate tensors are separate
//! per source (`from_input`, `from_slow`, `from_fast`), so the candidate's
//! recurrent weight multiplies `r * h`, which the forward pass stores for the
//! weight-gradient GEMM.
//!
//! Backward, per step and cell with `gG = (1/tau) dL/dh_t`:
//! `dh_{t-1} += (1 - 1/tau) dL/dh_t + gG (1 - z)`,
//! `a_z = gG (c - h) z (1 - z)`, `a_c = gG z (1 - c^2)`,
//! `g_rh = U_c^T a_c`, `dh_{t-1} += g_rh r`, `a_r = g_rh h r (1 - r)`,
//! then every `a` flows back through its gate's weights to its sources.
//!
//! A worker computes its own fast rows; the slow cell and the output, every
//! worker alike. Two meetings per step each way: `r * h^f` and the new h^f
//! (forward); every row of a_z and a_c, then of a_r (backward), after each
//! of which a worker takes full dot products for its own columns. Fewer
//! cannot be: the candidate needs every row of `r * h^f`, the next step
//! every row of h^f, `U_c^T a_c` every row of a_c, and a_r needs that.

use super::common::output;
use super::exchange::Exchange;
use super::{Bwd, FastWeights, Fwd, Lane, Sweep, Worker, pre_rows};
use crate::float::Float;
use crate::grads::GradJob;
use crate::kernels::{col, col_mut, fill_cols, mm, mm_t, mm_t_cols};
use crate::layout::Sizes;
use crate::layout::mtgru_ix::*;

/// Gate indices: reset, update, candidate (and r * h in the slow gates).
const R: usize = 0;
const Z: usize = 1;
const C: usize = 2;
const RH: usize = 3;

pub(super) fn forward<T: Float, E: Exchange<T>>(w: Worker<'_, T, E, Fwd>) {
    let (inp, lane, ex, mut out) = w.parts();
    let net = inp.net;
    let (s, b) = (inp.dims.s, inp.dims.b);
    let (kf, lf, ks, ls) = inp.dims.leaks();
    let rows = ex.rows();
    let own = inp.dims.own(&rows);
    let (r0, m) = (rows.start, own.len());
    lane.start(inp.p, &mut out);
    let Lane {
        gate_f,
        h_f,
        h_f_new,
        rh_f,
        h_s,
        h_s_new,
        gate_s,
        x_mix,
        y,
        ..
    } = lane;
    let b_y = net.tensor(OUTPUT_BIAS);
    let (fw, ld) = (inp.w, inp.w.ld);
    for t in 0..inp.n {
        inp.mix.input(x_mix, y, inp.x, t);
        // Own rows of the fast reset and update gates, then of r * h.
        for g in [R, Z] {
            let a = col_mut(&mut gate_f[g], m, t);
            pre_rows(
                a,
                net.tensor(fast_bias(g)),
                fast_terms(fw, g, x_mix, h_s, h_f),
                (ld, r0, b),
            );
            T::sigmoid_all(a);
        }
        let r = col(&gate_f[R], m, t);
        for ((o, &r), &h) in rh_f[own.clone()].iter_mut().zip(r).zip(&h_f[own.clone()]) {
            *o = r * h;
        }
        ex.share(rh_f);
        // Own rows of the candidate and of the new fast state.
        let [_, z_f, c_f] = &mut *gate_f;
        let c = col_mut(c_f, m, t);
        pre_rows(
            c,
            net.tensor(fast_bias(C)),
            fast_terms(fw, C, x_mix, h_s, rh_f),
            (ld, r0, b),
        );
        T::tanh_all(c);
        let (z, c) = (col(z_f, m, t), col(c_f, m, t));
        mix_state(&mut h_f_new[own.clone()], &h_f[own.clone()], z, c, kf, lf);
        // The slow cell.
        for g in [R, Z] {
            let a = &mut gate_s[g];
            fill_cols(a, net.tensor(slow_bias(g)));
            mm_t(a, fw.slow_t(g), ld, h_f, b);
            mm(a, net.tensor(slow_from_slow(g)), s, 0, h_s, b);
            T::sigmoid_all(a);
        }
        let [r_s, z_s, c_s, rh_s] = &mut *gate_s;
        for ((o, &r), &h) in rh_s.iter_mut().zip(r_s.iter()).zip(h_s.iter()) {
            *o = r * h;
        }
        fill_cols(c_s, net.tensor(slow_bias(C)));
        mm_t(c_s, fw.slow_t(C), ld, h_f, b);
        mm(c_s, net.tensor(slow_from_slow(C)), s, 0, rh_s, b);
        T::tanh_all(c_s);
        mix_state(h_s_new, h_s, z_s, c_s, ks, ls);
        ex.share(h_f_new);
        std::mem::swap(h_f, h_f_new);
        std::mem::swap(h_s, h_s_new);
        output(y, fw.out_t(), ld, b_y, h_f, b);
        if let Some(o) = &mut out {
            col_mut(o.rh, rh_f.len(), t).copy_from_slice(rh_f);
            for (g, v) in gate_s.iter().enumerate() {
                col_mut(&mut o.gs[g], v.len(), t).copy_from_slice(v);
            }
            o.step(inp, t, [x_mix, h_f, h_s, y]);
        }
    }
}

/// The fast gate g's sources in order: x~, h^s, and h^f (r * h^f for the
/// candidate).
#[inline]
fn fast_terms<'a, T: Float>(
    w: &'a FastWeights<T>,
    g: usize,
    x: &'a [T],
    h_s: &'a [T],
    h_f: &'a [T],
) -> [(&'a [T], &'a [T]); 3] {
    [
        (w.fast(fast_from_input(g)), x),
        (w.fast(fast_from_slow(g)), h_s),
        (w.fast(fast_from_fast(g)), h_f),
    ]
}

/// `h_t = k ((1 - z) h_{t-1} + z c) + l h_{t-1}`.
#[inline]
fn mix_state<T: Float>(h1: &mut [T], h0: &[T], z: &[T], c: &[T], k: T, l: T) {
    let one = T::one();
    for i in 0..h1.len() {
        h1[i] = k * ((one - z[i]) * h0[i] + z[i] * c[i]) + l * h0[i];
    }
}

/// One cell's update and candidate gradients at one step, for the rows
/// `gh`, `h0`, the gates and `a` hold: writes `a_z, a_c` and adds the
/// direct gradient on `h_{t-1}` to `rec_h`.
#[inline]
fn cell_zc<T: Float>(
    gh: &[T],
    h0: &[T],
    [z, c]: [&[T]; 2],
    [az, ac]: [&mut [T]; 2],
    rec_h: &mut [T],
    (k, l): (T, T),
) {
    let one = T::one();
    for i in 0..gh.len() {
        let g = k * gh[i];
        rec_h[i] += l * gh[i] + g * (one - z[i]);
        az[i] = g * (c[i] - h0[i]) * z[i] * (one - z[i]);
        ac[i] = g * z[i] * (one - c[i] * c[i]);
    }
}

/// The reset path, once `grh = U_c^T a_c` is known for the rows: writes
/// `a_r` and adds the reset path's gradient on `h_{t-1}` to `rec_h`.
#[inline]
fn cell_r<T: Float>(grh: &[T], h0: &[T], r: &[T], ar: &mut [T], rec_h: &mut [T]) {
    let one = T::one();
    for i in 0..grh.len() {
        rec_h[i] += grh[i] * r[i];
        ar[i] = grh[i] * h0[i] * r[i] * (one - r[i]);
    }
}

pub(super) fn backward<T: Float, E: Exchange<T>>(w: Worker<'_, T, E, Bwd>) {
    let (inp, lane, ex, mut out) = w.parts();
    let net = inp.net;
    let (f, s, b) = (inp.dims.f, inp.dims.s, inp.dims.b);
    let (fb, sb) = (f * b, s * b);
    let (kf, lf, ks, ls) = inp.dims.leaks();
    let rows = ex.rows();
    let own_rows = inp.dims.own(&rows);
    let (r0, m) = (rows.start, own_rows.len());
    let (fw, ld) = (inp.w, inp.w.ld);
    let Lane {
        gate_f,
        a_f,
        a_full,
        rec_f,
        cur_f,
        grh_f,
        new_f,
        rec_s,
        grh_s,
        new_s,
        a_s,
        g_x,
        g_out,
        ..
    } = lane;
    let block = |g: usize| g * fb..(g + 1) * fb;
    let own = |g: usize| g * fb + own_rows.start..g * fb + own_rows.end;
    for v in [&mut *rec_f, &mut *rec_s, &mut *g_x] {
        v.fill(T::zero());
    }
    for t in (0..inp.n).rev() {
        inp.output_back(t, g_x, g_out, rec_f, cur_f, r0);
        new_f.fill(T::zero());
        new_s.fill(T::zero());
        // The fast cell's own rows; every row of a_z and a_c meets, and
        // each worker takes the full dot products of U_c^T a_c for its rows.
        let [ar, az, ac] = &mut *a_f;
        let (ar, az, ac) = (col_mut(ar, m, t), col_mut(az, m, t), col_mut(ac, m, t));
        let h0 = &col(inp.hf, fb, t)[own_rows.clone()];
        let gate = |g: usize| col(&gate_f[g], m, t);
        cell_zc(
            cur_f,
            h0,
            [gate(Z), gate(C)],
            [&mut *az, &mut *ac],
            new_f,
            (kf, lf),
        );
        a_full[own(Z)].copy_from_slice(az);
        a_full[own(C)].copy_from_slice(ac);
        ex.share(&mut a_full[fb..]);
        grh_f.fill(T::zero());
        let u_c = fw.fast(fast_from_fast(C));
        mm_t_cols(grh_f, u_c, ld, r0, &a_full[block(C)], b);
        cell_r(grh_f, h0, gate(R), ar, new_f);
        a_full[own(R)].copy_from_slice(ar);
        // The slow cell, every worker alike.
        let hs0 = col(inp.hs, sb, t);
        let gate = |g: usize| col(&inp.gs[g], sb, t);
        let [ar_s, az_s, ac_s] = &mut *a_s;
        cell_zc(
            rec_s,
            hs0,
            [gate(Z), gate(C)],
            [&mut az_s[..], &mut ac_s[..]],
            new_s,
            (ks, ls),
        );
        grh_s.fill(T::zero());
        mm_t(grh_s, net.tensor(slow_from_slow(C)), s, ac_s, b);
        cell_r(grh_s, hs0, gate(R), ar_s, new_s);
        if let Some(o) = &mut out {
            o.step(t, g_out, a_s);
        }
        // Every row of a_r meets; then W^T a gate by gate: full dot
        // products for every column of the thin weights and for the own
        // columns of the fast ones, in one thread's order.
        ex.share(&mut a_full[block(R)]);
        g_x.fill(T::zero());
        for g in [R, Z, C] {
            let a = &a_full[block(g)];
            mm_t(g_x, fw.fast(fast_from_input(g)), ld, a, b);
            mm_t(new_s, fw.fast(fast_from_slow(g)), ld, a, b);
            if g != C {
                mm_t_cols(new_f, fw.fast(fast_from_fast(g)), ld, r0, a, b);
            }
            let a = &a_s[g];
            mm(new_f, fw.slow_t(g), ld, r0, a, b);
            if g != C {
                mm_t(new_s, net.tensor(slow_from_slow(g)), s, a, b);
            }
        }
        rec_f.copy_from_slice(new_f);
        rec_s.copy_from_slice(new_s);
    }
    if let Some(o) = out {
        // h^s_{-1} = tanh p.
        for ((g, &r), &h) in o.dp.iter_mut().zip(rec_s.iter()).zip(&inp.hs[..sb]) {
            *g = r * (T::one() - h * h);
        }
    }
}

/// Every weight gradient as one GEMM over the steps, from the per-step
/// pre-activation gradients and the forward pass's states.
pub(super) fn weight_jobs<'a, T: Float>(sz: Sizes, w: &Sweep<'a, T>) -> Vec<GradJob<'a, T>> {
    let (d, f, s) = (sz.input, sz.fast, sz.slow);
    let fb = f * w.b;
    let job = GradJob::new;
    let mut jobs = Vec::with_capacity(23);
    for g in [R, Z, C] {
        let (a, a_s) = (&w.a_f[g][..], &w.a_s[g][..]);
        let from_fast = if g == C { w.rh_f } else { w.hf };
        let from_slow = if g == C { &w.gs[RH][..] } else { w.hs };
        jobs.extend([
            job(fast_from_input(g), f, d, a, Some(w.xt)),
            job(fast_from_slow(g), f, s, a, Some(w.hs)),
            job(fast_from_fast(g), f, f, a, Some(from_fast)),
            job(fast_bias(g), f, 0, a, None),
            job(slow_from_fast(g), s, f, a_s, Some(w.hf)),
            job(slow_from_slow(g), s, s, a_s, Some(from_slow)),
            job(slow_bias(g), s, 0, a_s, None),
        ]);
    }
    jobs.push(job(OUTPUT_FROM_FAST, d, f, w.gout, Some(&w.hf[fb..])));
    jobs.push(job(OUTPUT_BIAS, d, 0, w.gout, None));
    jobs
}
