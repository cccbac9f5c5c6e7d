//! The MTGRU passes of `mtgru.rs` on several threads (see `par.rs`): thread
//! k owns fast rows `r0..r1` and computes their gates, states and
//! gradients; per step the threads swap `r * h` and the new state (forward),
//! and the partial products `U_c^T a_c` and `W^T a` (backward). Same
//! equations and order of operations per element; only the sums over rows
//! are split per thread and added in thread order.

use crate::float::Float;
use crate::kernels::{col, col_mut, gemv, gemv_rows, gemv_t, gemv_t_rows};
use crate::layout::mtgru_ix::*;
use crate::mtgru::weight_grads;
use crate::mtrnn::{leak, mix_of};
use crate::network::{Network, Workspace};
use crate::par::{Part, Shared, mix_local, output_grad, row_range, run, squared_error};

const R: usize = 0;
const Z: usize = 1;
const C: usize = 2;

/// Forward outputs only the calling thread (thread 0) writes.
struct MainFwd<'a, T> {
    xt: &'a mut [T],
    y: &'a mut [T],
    hf: &'a mut [T],
    hs: &'a mut [T],
    gs: &'a mut [Vec<T>; 4],
    rh: &'a mut [T],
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
        gf,
        gs,
        wt_out,
        wt_sf,
        par: Some(par),
        ..
    } = ws
    else {
        return crate::mtgru::forward(net, ws, x, n);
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
    let main = MainFwd {
        xt,
        y,
        hf,
        hs,
        gs,
        rh: &mut gf[3],
    };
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
    let b_y = net.tensor(OUTPUT_BIAS);
    let one = T::one();
    let (r0, r1) = (part.r0, part.r1);
    let m = r1 - r0;
    let Part {
        gates,
        hf,
        rh,
        hs,
        hs_new,
        xin,
        y,
        own,
        slow,
        ..
    } = part;
    hf.fill(T::zero());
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
        // Own rows of the fast reset and update gates.
        for g in [R, Z] {
            let a = col_mut(&mut gates[g], m, t);
            a.copy_from_slice(&net.tensor(fast_bias(g))[r0..r1]);
            gemv_rows(a, net.tensor(fast_from_input(g)), f, r0, xin);
            gemv_rows(a, net.tensor(fast_from_slow(g)), f, r0, hs);
            gemv_rows(a, net.tensor(fast_from_fast(g)), f, r0, hf);
            T::sigmoid_all(a);
        }
        let [rh_own, h_own, ..] = &mut *own;
        for ((o, &r), &h) in rh_own.iter_mut().zip(col(&gates[R], m, t)).zip(&hf[r0..r1]) {
            *o = r * h;
        }
        sh.slots[0].put(k, rh_own);
        sh.barrier.wait();
        sh.slots[0].each(|j, v| {
            let (a0, a1) = row_range(f, sh.threads, j);
            rh[a0..a1].copy_from_slice(&v[..a1 - a0]);
        });
        if let Some(mo) = &mut main {
            col_mut(mo.rh, f, t).copy_from_slice(rh);
        }
        // Own rows of the candidate and of the new fast state.
        let c = col_mut(&mut gates[C], m, t);
        c.copy_from_slice(&net.tensor(fast_bias(C))[r0..r1]);
        gemv_rows(c, net.tensor(fast_from_input(C)), f, r0, xin);
        gemv_rows(c, net.tensor(fast_from_slow(C)), f, r0, hs);
        gemv_rows(c, net.tensor(fast_from_fast(C)), f, r0, rh);
        T::tanh_all(c);
        let (z, c) = (col(&gates[Z], m, t), col(&gates[C], m, t));
        for i in 0..m {
            let h0 = hf[r0 + i];
            h_own[i] = kf * ((one - z[i]) * h0 + z[i] * c[i]) + lf * h0;
        }
        sh.slots[1].put(k, h_own);
        // The slow cell, in every thread alike (S rows).
        let [rs, zs, cs, rhs, ..] = &mut *slow;
        for (g, a) in [(R, &mut *rs), (Z, &mut *zs)] {
            a.copy_from_slice(net.tensor(slow_bias(g)));
            gemv_t(a, &sh.wt_sf[g], hf);
            gemv(a, net.tensor(slow_from_slow(g)), hs);
            T::sigmoid_all(a);
        }
        for ((o, &r), &h) in rhs.iter_mut().zip(rs.iter()).zip(hs.iter()) {
            *o = r * h;
        }
        cs.copy_from_slice(net.tensor(slow_bias(C)));
        gemv_t(cs, &sh.wt_sf[C], hf);
        gemv(cs, net.tensor(slow_from_slow(C)), rhs);
        T::tanh_all(cs);
        for i in 0..s {
            hs_new[i] = ks * ((one - zs[i]) * hs[i] + zs[i] * cs[i]) + ls * hs[i];
        }
        if let Some(mo) = &mut main {
            for (g, v) in [&*rs, &*zs, &*cs, &*rhs].into_iter().enumerate() {
                col_mut(&mut mo.gs[g], s, t).copy_from_slice(v);
            }
        }
        sh.barrier.wait();
        sh.slots[1].each(|j, v| {
            let (a0, a1) = row_range(f, sh.threads, j);
            hf[a0..a1].copy_from_slice(&v[..a1 - a0]);
        });
        hs.copy_from_slice(hs_new);
        // The output, in every thread alike.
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

/// Backward inputs every thread reads (the forward pass's full states).
struct SharedBwd<'a, T> {
    y: &'a [T],
    hf: &'a [T],
    hs: &'a [T],
    gs: &'a [Vec<T>; 4],
    scale: T,
}

/// Backward outputs only thread 0 writes.
struct MainBwd<'a, T> {
    gout: &'a mut [T],
    as_: &'a mut [Vec<T>; 3],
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
        gf,
        gs,
        af,
        as_,
        gout,
        wt_out,
        wt_sf,
        par: Some(par),
        ..
    } = ws
    else {
        return crate::mtgru::backward(net, ws, x, n, grad);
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
    let sb = SharedBwd {
        y,
        hf,
        hs,
        gs,
        scale,
    };
    let main = MainBwd { gout, as_, dp };
    run(&mut par.parts, main, |k, part, main| {
        bwd_worker(k, &sh, &sb, part, main)
    });
    let Some(grad) = grad else {
        return;
    };
    // The weight GEMMs want every row of the gate gradients.
    for (g, a) in af.iter_mut().enumerate() {
        par.gather_rows(g, a, f, n);
    }
    weight_grads(
        net,
        grad,
        af,
        as_,
        gf,
        gs,
        hf,
        hs,
        xt,
        gout,
        &mut par.scratch,
        n,
    );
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
    let one = T::one();
    let (r0, r1) = (part.r0, part.r1);
    let m = r1 - r0;
    let mix = sh.mix;
    let Part {
        gates,
        a,
        rh: grh_part,
        xin: gx,
        y: gout,
        own,
        slow,
        partial,
        ..
    } = part;
    let [rec_f, cur_f, new_f, grh] = own;
    let [rec_s, new_s, grh_s, ar_s, az_s, ac_s, ..] = slow;
    rec_f.fill(T::zero());
    rec_s.fill(T::zero());
    gx.fill(T::zero());
    for t in (0..sh.n).rev() {
        // Output layer (every thread alike).
        output_grad(gout, sb.y, sh.x, gx, mix, sb.scale, t);
        if let Some(mo) = &mut main {
            col_mut(mo.gout, d, t).copy_from_slice(gout);
        }
        cur_f.copy_from_slice(rec_f);
        gemv_rows(cur_f, sh.wt_out, f, r0, gout);
        // Own rows of the fast cell: z and c first, r after the swap.
        let h0 = &col(sb.hf, f, t)[r0..r1];
        let (r, z, c) = (
            col(&gates[R], m, t),
            col(&gates[Z], m, t),
            col(&gates[C], m, t),
        );
        {
            let [_, az, ac] = &mut *a;
            let (az, ac) = (col_mut(az, m, t), col_mut(ac, m, t));
            for i in 0..m {
                let g = kf * cur_f[i];
                new_f[i] = lf * cur_f[i] + g * (one - z[i]);
                az[i] = g * (c[i] - h0[i]) * z[i] * (one - z[i]);
                ac[i] = g * z[i] * (one - c[i] * c[i]);
            }
        }
        grh_part.fill(T::zero());
        gemv_t_rows(
            grh_part,
            net.tensor(fast_from_fast(C)),
            f,
            r0,
            col(&a[C], m, t),
        );
        sh.slots[0].put(k, grh_part);
        // The slow cell (every thread alike), as `mtgru::cell_backward`.
        let hs0 = col(sb.hs, s, t);
        let (rs, zs, cs) = (
            col(&sb.gs[R], s, t),
            col(&sb.gs[Z], s, t),
            col(&sb.gs[C], s, t),
        );
        for i in 0..s {
            let g = ks * rec_s[i];
            new_s[i] = ls * rec_s[i] + g * (one - zs[i]);
            az_s[i] = g * (cs[i] - hs0[i]) * zs[i] * (one - zs[i]);
            ac_s[i] = g * zs[i] * (one - cs[i] * cs[i]);
        }
        grh_s.fill(T::zero());
        gemv_t(grh_s, net.tensor(slow_from_slow(C)), ac_s);
        for i in 0..s {
            new_s[i] += grh_s[i] * rs[i];
            ar_s[i] = grh_s[i] * hs0[i] * rs[i] * (one - rs[i]);
        }
        if let Some(mo) = &mut main {
            for (g, v) in [&*ar_s, &*az_s, &*ac_s].into_iter().enumerate() {
                col_mut(&mut mo.as_[g], s, t).copy_from_slice(v);
            }
        }
        sh.barrier.wait();
        grh.fill(T::zero());
        sh.slots[0].each(|_, v| {
            for (o, &p) in grh.iter_mut().zip(&v[r0..r1]) {
                *o += p;
            }
        });
        {
            let ar = col_mut(&mut a[R], m, t);
            for i in 0..m {
                new_f[i] += grh[i] * r[i];
                ar[i] = grh[i] * h0[i] * r[i] * (one - r[i]);
            }
        }
        // Own rows' share of the gradients on x~, h^s and h^f.
        partial.fill(T::zero());
        {
            let (gx_p, rest) = partial.split_at_mut(d);
            let (ns_p, nf_p) = rest.split_at_mut(s);
            for g in [R, Z, C] {
                let ag = col(&a[g], m, t);
                gemv_t_rows(gx_p, net.tensor(fast_from_input(g)), f, r0, ag);
                gemv_t_rows(ns_p, net.tensor(fast_from_slow(g)), f, r0, ag);
                if g != C {
                    gemv_t_rows(nf_p, net.tensor(fast_from_fast(g)), f, r0, ag);
                }
            }
        }
        sh.slots[1].put(k, partial);
        sh.barrier.wait();
        gx.fill(T::zero());
        sh.slots[1].each(|_, v| {
            for (o, &p) in gx.iter_mut().zip(&v[..d]) {
                *o += p;
            }
            for (o, &p) in new_s.iter_mut().zip(&v[d..d + s]) {
                *o += p;
            }
            for (o, &p) in new_f.iter_mut().zip(&v[d + s + r0..d + s + r1]) {
                *o += p;
            }
        });
        for (g, a_s) in [&*ar_s, &*az_s, &*ac_s].into_iter().enumerate() {
            gemv_rows(new_f, &sh.wt_sf[g], f, r0, a_s);
            if g != C {
                gemv_t(new_s, net.tensor(slow_from_slow(g)), a_s);
            }
        }
        rec_f.copy_from_slice(new_f);
        rec_s.copy_from_slice(new_s);
    }
    if let Some(mo) = &mut main {
        // h^s_{-1} = tanh p.
        for ((g, &r), &h) in mo.dp.iter_mut().zip(rec_s.iter()).zip(&sb.hs[..s]) {
            *g = r * (one - h * h);
        }
    }
}
