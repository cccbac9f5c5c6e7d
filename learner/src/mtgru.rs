//! MTGRU forward and backward passes (MODEL.md, Eqs. 5-8).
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

use crate::float::Float;
use crate::grads::{self, Job};
use crate::kernels::{col, col_mut, gemv, gemv_t};
use crate::layout::mtgru_ix::*;
use crate::mtrnn::{leak, mix_input, mix_of, output, output_backward};
use crate::network::{Network, Workspace};

const R: usize = 0;
const Z: usize = 1;
const C: usize = 2;

pub(crate) fn forward<T: Float>(net: &Network<T>, ws: &mut Workspace<T>, x: &[T], n: usize) -> T {
    let sz = net.spec().sizes;
    let (d, f, s) = (sz.input, sz.fast, sz.slow);
    let (kf, lf) = leak::<T>(net.spec().tau_fast);
    let (ks, ls) = leak::<T>(net.spec().tau_slow);
    let b_y = net.tensor(OUTPUT_BIAS);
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
        ..
    } = ws;
    hf[..f].fill(T::zero());
    for (h, &u) in hs[..s].iter_mut().zip(p.iter()) {
        *h = u.tanh();
    }
    let mut se = T::zero();
    for t in 0..n {
        mix_input(xt, y, x, &mix, t);
        let (xin, hf0, hs0) = (col(xt, d, t), col(hf, f, t), col(hs, s, t));
        // Fast cell.
        for g in [R, Z] {
            let a = col_mut(&mut gf[g], f, t);
            a.copy_from_slice(net.tensor(fast_bias(g)));
            gemv(a, net.tensor(fast_from_input(g)), xin);
            gemv(a, net.tensor(fast_from_slow(g)), hs0);
            gemv(a, net.tensor(fast_from_fast(g)), hf0);
            T::sigmoid_all(a);
        }
        let [r_f, z_f, c_f, rh_f] = &mut *gf;
        let rh = col_mut(rh_f, f, t);
        for ((o, &r), &h) in rh.iter_mut().zip(col(r_f, f, t)).zip(hf0) {
            *o = r * h;
        }
        let c = col_mut(c_f, f, t);
        c.copy_from_slice(net.tensor(fast_bias(C)));
        gemv(c, net.tensor(fast_from_input(C)), xin);
        gemv(c, net.tensor(fast_from_slow(C)), hs0);
        gemv(c, net.tensor(fast_from_fast(C)), col(rh_f, f, t));
        T::tanh_all(c);
        // Slow cell.
        for g in [R, Z] {
            let a = col_mut(&mut gs[g], s, t);
            a.copy_from_slice(net.tensor(slow_bias(g)));
            gemv_t(a, &wt_sf[g], hf0);
            gemv(a, net.tensor(slow_from_slow(g)), hs0);
            T::sigmoid_all(a);
        }
        let [r_s, z_s, c_s, rh_s] = &mut *gs;
        let rh = col_mut(rh_s, s, t);
        for ((o, &r), &h) in rh.iter_mut().zip(col(r_s, s, t)).zip(hs0) {
            *o = r * h;
        }
        let c = col_mut(c_s, s, t);
        c.copy_from_slice(net.tensor(slow_bias(C)));
        gemv_t(c, &wt_sf[C], hf0);
        gemv(c, net.tensor(slow_from_slow(C)), col(rh_s, s, t));
        T::tanh_all(c);
        // New states.
        mix_state(hf, f, t, col(z_f, f, t), col(c_f, f, t), kf, lf);
        mix_state(hs, s, t, col(z_s, s, t), col(c_s, s, t), ks, ls);
        se += output(y, wt_out, b_y, col(hf, f, t + 1), x, mix.loss, t + 1);
    }
    se / T::of_f64((n * loss_channels) as f64)
}

/// `h_t = k ((1 - z) h_{t-1} + z c) + l h_{t-1}` into column t + 1.
#[inline]
fn mix_state<T: Float>(h: &mut [T], rows: usize, t: usize, z: &[T], c: &[T], k: T, l: T) {
    let (a, b) = h.split_at_mut((t + 1) * rows);
    let (h0, h1) = (&a[t * rows..], &mut b[..rows]);
    for i in 0..rows {
        h1[i] = k * ((T::one() - z[i]) * h0[i] + z[i] * c[i]) + l * h0[i];
    }
}

/// Gate backward of one cell at one step: writes `a_r, a_z, a_c` (column t)
/// and adds the direct and reset-path gradient on `h_{t-1}` to `rec_h`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn cell_backward<T: Float>(
    gh: &[T],
    h0: &[T],
    gates: &[Vec<T>; 4],
    a: &mut [Vec<T>; 3],
    u_c: &[T],
    grh: &mut [T],
    rec_h: &mut [T],
    t: usize,
    k: T,
    l: T,
) {
    let rows = gh.len();
    let one = T::one();
    let (r, z, c) = (
        col(&gates[R], rows, t),
        col(&gates[Z], rows, t),
        col(&gates[C], rows, t),
    );
    {
        let [ar, az, ac] = &mut *a;
        let (az, ac) = (col_mut(az, rows, t), col_mut(ac, rows, t));
        for i in 0..rows {
            let g = k * gh[i];
            rec_h[i] += l * gh[i] + g * (one - z[i]);
            az[i] = g * (c[i] - h0[i]) * z[i] * (one - z[i]);
            ac[i] = g * z[i] * (one - c[i] * c[i]);
        }
        grh.fill(T::zero());
        gemv_t(grh, u_c, ac);
        let ar = col_mut(ar, rows, t);
        for i in 0..rows {
            rec_h[i] += grh[i] * r[i];
            ar[i] = grh[i] * h0[i] * r[i] * (one - r[i]);
        }
    }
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
        vf,
        vs,
        vd: gx,
        scratch,
        wt_out,
        wt_sf,
        ..
    } = ws;
    let [rec_f, cur_f, grh_f, new_f] = vf;
    let [rec_s, grh_s, new_s, _] = vs;
    for v in [&mut *rec_f, &mut *rec_s, &mut *gx] {
        v.fill(T::zero());
    }
    for t in (0..n).rev() {
        output_backward(gout, y, x, gx, t, scale, &mix);
        cur_f.copy_from_slice(rec_f);
        gemv(cur_f, wt_out, col(gout, d, t));
        let (hf0, hs0) = (col(hf, f, t), col(hs, s, t));
        new_f.fill(T::zero());
        new_s.fill(T::zero());
        cell_backward(
            cur_f,
            hf0,
            gf,
            af,
            net.tensor(fast_from_fast(C)),
            grh_f,
            new_f,
            t,
            kf,
            lf,
        );
        cell_backward(
            rec_s,
            hs0,
            gs,
            as_,
            net.tensor(slow_from_slow(C)),
            grh_s,
            new_s,
            t,
            ks,
            ls,
        );
        gx.fill(T::zero());
        for g in [R, Z, C] {
            let a = col(&af[g], f, t);
            gemv_t(gx, net.tensor(fast_from_input(g)), a);
            gemv_t(new_s, net.tensor(fast_from_slow(g)), a);
            if g != C {
                gemv_t(new_f, net.tensor(fast_from_fast(g)), a);
            }
            let a = col(&as_[g], s, t);
            gemv(new_f, &wt_sf[g], a);
            if g != C {
                gemv_t(new_s, net.tensor(slow_from_slow(g)), a);
            }
        }
        rec_f.copy_from_slice(new_f);
        rec_s.copy_from_slice(new_s);
    }
    // h^s_{-1} = tanh p.
    for ((g, &r), &h) in dp.iter_mut().zip(rec_s.iter()).zip(&hs[..s]) {
        *g = r * (T::one() - h * h);
    }
    // Recognition freezes the weights: no weight gradients at all.
    let Some(grad) = grad else {
        return;
    };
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
        std::slice::from_mut(scratch),
        n,
    );
}

/// Every weight gradient as one GEMM over the `n` steps, from the per-step
/// pre-activation gradients `af`/`as_` and the forward pass's states, on
/// as many threads as `scratch` has buffers (`grads.rs`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn weight_grads<T: Float>(
    net: &Network<T>,
    grad: &mut [T],
    af: &[Vec<T>; 3],
    as_: &[Vec<T>; 3],
    gf: &[Vec<T>; 4],
    gs: &[Vec<T>; 4],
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
    let mut jobs = Vec::with_capacity(24);
    for g in [R, Z, C] {
        let (a, a_s) = (&af[g][..], &as_[g][..]);
        let from_fast = if g == C { &gf[3][..] } else { hf };
        let from_slow = if g == C { &gs[3][..] } else { hs };
        jobs.extend([
            job(fast_from_input(g), f, d, a, Some(xt)),
            job(fast_from_slow(g), f, s, a, Some(hs)),
            job(fast_from_fast(g), f, f, a, Some(from_fast)),
            job(fast_bias(g), f, 0, a, None),
            job(slow_from_fast(g), s, f, a_s, Some(hf)),
            job(slow_from_slow(g), s, s, a_s, Some(from_slow)),
            job(slow_bias(g), s, 0, a_s, None),
        ]);
    }
    jobs.push(job(OUTPUT_FROM_FAST, d, f, gout, Some(&hf[f..])));
    jobs.push(job(OUTPUT_BIAS, d, 0, gout, None));
    grads::run(net, grad, jobs, n, scratch);
}
