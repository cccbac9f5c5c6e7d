//! The MTRNN passes of `mtrnn.rs` on several threads (see `par.rs`): thread
//! k owns fast rows `r0..r1`. One meeting per step: the new fast state
//! (forward), the partial products `W^T a` (backward). Each meeting's slots
//! alternate between two sets by step parity, so a thread that runs ahead
//! into the next step never overwrites what a slower one is still reading.

use crate::float::Float;
use crate::kernels::{col, col_mut, gemv, gemv_rows, gemv_t, gemv_t_rows};
use crate::layout::mtrnn_ix::*;
use crate::mtrnn::{leak, mix_of, weight_grads};
use crate::network::{Network, Workspace};
use crate::par::{Part, Shared, mix_local, output_grad, row_range, run, squared_error};

struct MainFwd<'a, T> {
    xt: &'a mut [T],
    y: &'a mut [T],
    hf: &'a mut [T],
    hs: &'a mut [T],
}

pub(crate) fn forward<T: Float>(net: &Network<T>, ws: &mut Workspace<T>, x: &[T], n: usize) -> T {
    let loss_channels = ws.loss_channels;
    let mix = mix_of!(ws);
    let Workspace {
        p,
        xt,
        y,
        hf,
        hs,
        wt_out,
        wt_sf,
        par: Some(par),
        ..
    } = ws
    else {
        return crate::mtrnn::forward(net, ws, x, n);
    };
    let p: &[T] = p;
    let sh = Shared {
        net,
        x,
        mix: &mix,
        n,
        threads: par.threads,
        barrier: &par.barrier,
        slots: [&par.fwd_a, &par.fwd_b],
        wt_out,
        wt_sf,
    };
    let main = MainFwd { xt, y, hf, hs };
    let se = run(&mut par.parts, main, |k, part, main| {
        fwd_worker(k, &sh, part, p, main)
    });
    se / T::of_f64((n * loss_channels) as f64)
}

fn fwd_worker<T: Float>(
    k: usize,
    sh: &Shared<'_, T>,
    part: &mut Part<T>,
    p: &[T],
    mut main: Option<MainFwd<'_, T>>,
) -> T {
    let net = sh.net;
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
    let (r0, r1) = (part.r0, part.r1);
    let Part {
        hf,
        hs,
        hs_new: us,
        xin,
        y,
        own,
        slow,
        ..
    } = part;
    let [uf, pre, h_own, _] = &mut *own;
    let [pre_s, ..] = &mut *slow;
    uf.fill(T::zero());
    hf.fill(T::zero());
    us.copy_from_slice(p);
    for (h, &u) in hs.iter_mut().zip(p) {
        *h = u.tanh();
    }
    if let Some(mo) = &mut main {
        col_mut(mo.hf, f, 0).copy_from_slice(hf);
        col_mut(mo.hs, s, 0).copy_from_slice(hs);
    }
    let mut se = T::zero();
    let mix = sh.mix;
    for t in 0..sh.n {
        mix_local(xin, y, sh.x, mix, t);
        if let Some(mo) = &mut main {
            col_mut(mo.xt, d, t).copy_from_slice(xin);
        }
        // Own fast rows.
        pre.copy_from_slice(&b_f[r0..r1]);
        gemv_rows(pre, w_fx, f, r0, xin);
        gemv_rows(pre, w_ff, f, r0, hf);
        gemv_rows(pre, w_fs, f, r0, hs);
        for ((u, &a), h) in uf.iter_mut().zip(pre.iter()).zip(h_own.iter_mut()) {
            *u = lf * *u + kf * a;
            *h = *u;
        }
        T::tanh_all(h_own);
        let slots = sh.slots[t % 2];
        slots.put(k, h_own);
        // The slow layer, in every thread alike.
        pre_s.copy_from_slice(b_s);
        gemv_t(pre_s, &sh.wt_sf[0], hf);
        gemv(pre_s, w_ss, hs);
        for (u, &a) in us.iter_mut().zip(pre_s.iter()) {
            *u = ls * *u + ks * a;
        }
        hs.copy_from_slice(us);
        T::tanh_all(hs);
        sh.barrier.wait();
        slots.each(|j, v| {
            let (a0, a1) = row_range(f, sh.threads, j);
            hf[a0..a1].copy_from_slice(&v[..a1 - a0]);
        });
        y.copy_from_slice(b_y);
        gemv_t(y, sh.wt_out, hf);
        T::tanh_all(y);
        if let Some(mo) = &mut main {
            col_mut(mo.hf, f, t + 1).copy_from_slice(hf);
            col_mut(mo.hs, s, t + 1).copy_from_slice(hs);
            col_mut(mo.y, d, t + 1).copy_from_slice(y);
            se += squared_error(y, sh.x, mix.loss, t + 1);
        }
    }
    se
}

struct SharedBwd<'a, T> {
    y: &'a [T],
    hf: &'a [T],
    hs: &'a [T],
    scale: T,
}

struct MainBwd<'a, T> {
    gout: &'a mut [T],
    a_s: &'a mut [T],
    dp: &'a mut [T],
}

pub(crate) fn backward<T: Float>(
    net: &Network<T>,
    ws: &mut Workspace<T>,
    x: &[T],
    n: usize,
    grad: Option<&mut [T]>,
) {
    let sz = net.spec().sizes;
    let f = sz.fast;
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
        wt_out,
        wt_sf,
        par: Some(par),
        ..
    } = ws
    else {
        return crate::mtrnn::backward(net, ws, x, n, grad);
    };
    let sh = Shared {
        net,
        x,
        mix: &mix,
        n,
        threads: par.threads,
        barrier: &par.barrier,
        slots: [&par.bwd_a, &par.bwd_b],
        wt_out,
        wt_sf,
    };
    let sb = SharedBwd { y, hf, hs, scale };
    let [a_f, ..] = af;
    let [a_s, ..] = as_;
    let main = MainBwd { gout, a_s, dp };
    run(&mut par.parts, main, |k, part, main| {
        bwd_worker(k, &sh, &sb, part, main)
    });
    let Some(grad) = grad else {
        return;
    };
    par.gather_rows(0, a_f, f, n);
    weight_grads(net, grad, a_f, a_s, hf, hs, xt, gout, &mut par.scratch, n);
}

fn bwd_worker<T: Float>(
    k: usize,
    sh: &Shared<'_, T>,
    sb: &SharedBwd<'_, T>,
    part: &mut Part<T>,
    mut main: Option<MainBwd<'_, T>>,
) {
    let net = sh.net;
    let sz = net.spec().sizes;
    let (d, f, s) = (sz.input, sz.fast, sz.slow);
    let (kf, lf) = leak::<T>(net.spec().tau_fast);
    let (ks, ls) = leak::<T>(net.spec().tau_slow);
    let (w_fx, w_ff, w_fs, w_ss) = (
        net.tensor(FAST_FROM_INPUT),
        net.tensor(FAST_FROM_FAST),
        net.tensor(FAST_FROM_SLOW),
        net.tensor(SLOW_FROM_SLOW),
    );
    let one = T::one();
    let (r0, r1) = (part.r0, part.r1);
    let m = r1 - r0;
    let mix = sh.mix;
    let Part {
        a,
        xin: gx,
        y: gout,
        own,
        slow,
        partial,
        ..
    } = part;
    let [rec_f, cur_f, carry_f, _] = &mut *own;
    let [rec_s, carry_s, a_s, ..] = &mut *slow;
    for v in [
        &mut *rec_f,
        &mut *carry_f,
        &mut *rec_s,
        &mut *carry_s,
        &mut *gx,
    ] {
        v.fill(T::zero());
    }
    for t in (0..sh.n).rev() {
        output_grad(gout, sb.y, sh.x, gx, mix, sb.scale, t);
        if let Some(mo) = &mut main {
            col_mut(mo.gout, d, t).copy_from_slice(gout);
        }
        cur_f.copy_from_slice(rec_f);
        gemv_rows(cur_f, sh.wt_out, f, r0, gout);
        let af_t = col_mut(&mut a[0], m, t);
        let h1 = &col(sb.hf, f, t + 1)[r0..r1];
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
        // The slow layer, in every thread alike.
        for (((a, &g), &h), c) in a_s
            .iter_mut()
            .zip(rec_s.iter())
            .zip(col(sb.hs, s, t + 1))
            .zip(carry_s.iter_mut())
        {
            let gu = g * (one - h * h) + *c;
            *a = ks * gu;
            *c = ls * gu;
        }
        if let Some(mo) = &mut main {
            col_mut(mo.a_s, s, t).copy_from_slice(a_s);
        }
        // Own rows' share of the gradients on x~, h^s and h^f.
        let af_t = col(&a[0], m, t);
        partial.fill(T::zero());
        {
            let (gx_p, rest) = partial.split_at_mut(d);
            let (rs_p, rf_p) = rest.split_at_mut(s);
            gemv_t_rows(gx_p, w_fx, f, r0, af_t);
            gemv_t_rows(rs_p, w_fs, f, r0, af_t);
            gemv_t_rows(rf_p, w_ff, f, r0, af_t);
        }
        let slots = sh.slots[t % 2];
        slots.put(k, partial);
        sh.barrier.wait();
        gx.fill(T::zero());
        rec_s.fill(T::zero());
        rec_f.fill(T::zero());
        slots.each(|_, v| {
            for (o, &p) in gx.iter_mut().zip(&v[..d]) {
                *o += p;
            }
            for (o, &p) in rec_s.iter_mut().zip(&v[d..d + s]) {
                *o += p;
            }
            for (o, &p) in rec_f.iter_mut().zip(&v[d + s + r0..d + s + r1]) {
                *o += p;
            }
        });
        gemv_rows(rec_f, &sh.wt_sf[0], f, r0, a_s);
        gemv_t(rec_s, w_ss, a_s);
    }
    if let Some(mo) = &mut main {
        // u^s_{-1} = p and h^s_{-1} = tanh p both depend on p.
        for (((g, &r), &c), &h) in mo
            .dp
            .iter_mut()
            .zip(rec_s.iter())
            .zip(carry_s.iter())
            .zip(&sb.hs[..s])
        {
            *g = r * (one - h * h) + c;
        }
    }
}
