//! SIMD matrix-vector kernels and element-wise activations, dispatched at run
//! time to the widest instruction set the CPU has (AVX-512, AVX2 + FMA, or
//! scalar) through `pulp`, which keeps `unsafe` out of this crate.
//!
//! Why these and not nalgebra's `gemv`: nalgebra hands matrix-vector products
//! to a generic loop (matrixmultiply has GEMM only), and the time loop of a
//! recurrent network is nothing but matrix-vector products on the previous
//! step's state. Measured on the Case 2 MTGRU (`mtdata bench train`), the
//! autovectorised SSE2 loops these replace ran 26 ms per GD step.
//!
//! - [`gemv`] keeps a tile of up to 8 SIMD vectors of `y` in registers and
//!   streams the columns of `W` through it (one load and one FMA per vector).
//! - [`gemv_t`] takes 4 columns of `W` at a time against one load of `g`, with
//!   two accumulators per column so the FMA latency is hidden.
//! - A tail (the rows after the last whole vector) is loaded as a whole
//!   vector wherever the buffer goes on, and its extra lanes are never stored
//!   (`gemv`) or are set to 0 (`gemv_t`): pulp's partial load is a call
//!   through a table, once per column, which had cost a tenth of the Case 1
//!   instructions. Only the matrix's last columns take it.
//!
//! Results differ from a scalar loop only by float rounding (FMA and a
//! different summation order).

use std::sync::LazyLock;

use pulp::{Arch, Simd, WithSimd};

/// The instruction set, detected once.
static ARCH: LazyLock<Arch> = LazyLock::new(Arch::new);

/// Runs `op` compiled for the widest instruction set the CPU has, so that
/// the loops in it autovectorise to those vectors. (A closure would not do:
/// it stays a function of its own, compiled for the baseline, unless it is
/// `#[inline(always)]`, which closures cannot be on stable Rust.)
pub(crate) fn vectorized<Op: WithSimd>(op: Op) -> Op::Output {
    ARCH.dispatch(op)
}

macro_rules! kernels {
    ($t:ty, $vt:ident, $lanes:ident, $as_simd:ident, $as_mut_simd:ident, $splat:ident,
     $fma:ident, $add:ident, $sum:ident, $pload:ident, $pstore:ident, $less:ident,
     $select:ident) => {
        /// 0, 1, 2, ... for the lane mask of a tail.
        const IOTA: [$t; 16] = [
            0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0,
        ];

        /// `y += W[r0..r0 + y.len(), :] x`, `W` column-major with `ld` rows
        /// and `x.len()` columns.
        pub(crate) fn gemv(y: &mut [$t], w: &[$t], ld: usize, r0: usize, x: &[$t]) {
            debug_assert!(w.len() == ld * x.len() && r0 + y.len() <= ld);
            if y.is_empty() || x.is_empty() {
                return;
            }
            struct Gemv<'a>(&'a mut [$t], &'a [$t], usize, &'a [$t]);
            impl WithSimd for Gemv<'_> {
                type Output = ();
                #[inline(always)]
                fn with_simd<S: Simd>(self, simd: S) {
                    let Gemv(y, w, ld, x) = self;
                    let (m, lanes) = (y.len(), S::$lanes);
                    let mut r = 0;
                    // Full tiles of 8 vectors while more than 8 are left;
                    // the rest (up to 8 vectors and a partial one) is one
                    // tile, so its rows' FMA chains overlap instead of
                    // running in passes of 4, 2, 1 and the tail, each
                    // waiting on FMA latency. (Every row's chain is the
                    // same FMAs in the same column order either way.)
                    while m - r > 8 * lanes {
                        tile::<S, 8>(simd, &mut y[r..r + 8 * lanes], w, ld, r, x);
                        r += 8 * lanes;
                    }
                    let y = &mut y[r..m];
                    match y.len() / lanes {
                        0 => tile::<S, 0>(simd, y, w, ld, r, x),
                        1 => tile::<S, 1>(simd, y, w, ld, r, x),
                        2 => tile::<S, 2>(simd, y, w, ld, r, x),
                        3 => tile::<S, 3>(simd, y, w, ld, r, x),
                        4 => tile::<S, 4>(simd, y, w, ld, r, x),
                        5 => tile::<S, 5>(simd, y, w, ld, r, x),
                        6 => tile::<S, 6>(simd, y, w, ld, r, x),
                        7 => tile::<S, 7>(simd, y, w, ld, r, x),
                        _ => tile::<S, 8>(simd, y, w, ld, r, x),
                    }
                }
            }
            /// Rows `r..r + y.len()` of `y += W x` (`w` starting at row r0
            /// of column 0), held in registers: `N` full vectors and, when
            /// `y.len()` is not `N * lanes`, a partial one.
            #[inline(always)]
            fn tile<S: Simd, const N: usize>(
                simd: S,
                y: &mut [$t],
                w: &[$t],
                ld: usize,
                r: usize,
                x: &[$t],
            ) {
                let len = N * S::$lanes;
                let tail = y.len() - len;
                let (y_full, y_tail) = y.split_at_mut(len);
                let (yv, _) = S::$as_mut_simd(y_full);
                let yv = &mut yv[..N];
                let mut acc: [S::$vt; N] = std::array::from_fn(|i| yv[i]);
                let mut acc_tail = simd.$pload(y_tail);
                let at = r + len;
                for (j, &xj) in x.iter().enumerate() {
                    // The column and everything after it: a tail row's
                    // vector is loaded whole where the buffer goes on (its
                    // other lanes are later rows or the next column, whose
                    // sums are never stored), so only the matrix's end
                    // takes a partial load (a call in pulp).
                    let col = &w[j * ld..];
                    let (cv, _) = S::$as_simd(&col[r..at]);
                    let cv = &cv[..N];
                    let xs = simd.$splat(xj);
                    for i in 0..N {
                        acc[i] = simd.$fma(cv[i], xs, acc[i]);
                    }
                    if tail > 0 {
                        let ct = match col.get(at..at + S::$lanes) {
                            Some(whole) => S::$as_simd(whole).0[0],
                            None => simd.$pload(&col[at..at + tail]),
                        };
                        acc_tail = simd.$fma(ct, xs, acc_tail);
                    }
                }
                yv.copy_from_slice(&acc);
                if tail > 0 {
                    simd.$pstore(y_tail, acc_tail);
                }
            }
            ARCH.dispatch(Gemv(y, &w[r0..], ld, x));
        }

        /// `y += W[r0..r0 + g.len(), :]^T g`, `W` column-major with `ld`
        /// rows and `y.len()` columns: one dot product per column of `W`,
        /// four columns per pass over `g`.
        pub(crate) fn gemv_t(y: &mut [$t], w: &[$t], ld: usize, r0: usize, g: &[$t]) {
            debug_assert!(w.len() == ld * y.len() && r0 + g.len() <= ld);
            struct GemvT<'a>(&'a mut [$t], &'a [$t], usize, &'a [$t]);
            impl WithSimd for GemvT<'_> {
                type Output = ();
                #[inline(always)]
                fn with_simd<S: Simd>(self, simd: S) {
                    let GemvT(y, w, ld, g) = self;
                    let m = g.len();
                    if m == 0 {
                        return;
                    }
                    let (gv, gt) = S::$as_simd(g);
                    let nv = gv.len();
                    let gl = simd.$pload(gt);
                    let zero = simd.$splat(0.0);
                    // Lanes below the tail's length: a column's tail is
                    // loaded whole where the buffer goes on and the other
                    // lanes set to 0, as a partial load (a call in pulp)
                    // would leave them.
                    let (iota, _) = S::$as_simd(&IOTA[..S::$lanes]);
                    let in_tail = simd.$less(iota[0], simd.$splat(gt.len() as $t));
                    let ncols = y.len();
                    let mut ys = y.iter_mut();
                    let mut k0 = 0;
                    while k0 < ncols {
                        let n = (ncols - k0).min(4);
                        // The block's columns; a short block repeats its first.
                        let ks: [usize; 4] =
                            std::array::from_fn(|k| k0 + if k < n { k } else { 0 });
                        let c: [(&[S::$vt], &[$t]); 4] =
                            std::array::from_fn(|k| S::$as_simd(&w[ks[k] * ld..ks[k] * ld + m]));
                        k0 += n;
                        let mut a0 = [zero; 4];
                        let mut a1 = [zero; 4];
                        // Zipped slices of known length: no bounds checks inside.
                        let pairs = gv
                            .chunks_exact(2)
                            .zip(c[0].0.chunks_exact(2))
                            .zip(c[1].0.chunks_exact(2))
                            .zip(c[2].0.chunks_exact(2))
                            .zip(c[3].0.chunks_exact(2));
                        for ((((gp, w0), w1), w2), w3) in pairs {
                            for (j, wj) in [w0, w1, w2, w3].into_iter().enumerate() {
                                a0[j] = simd.$fma(wj[0], gp[0], a0[j]);
                                a1[j] = simd.$fma(wj[1], gp[1], a1[j]);
                            }
                        }
                        if nv % 2 == 1 {
                            let k = nv - 1;
                            for j in 0..4 {
                                a0[j] = simd.$fma(c[j].0[k], gv[k], a0[j]);
                            }
                        }
                        if !gt.is_empty() {
                            for j in 0..4 {
                                let at = ks[j] * ld + nv * S::$lanes;
                                let tail = match w.get(at..at + S::$lanes) {
                                    Some(whole) => {
                                        simd.$select(in_tail, S::$as_simd(whole).0[0], zero)
                                    }
                                    None => simd.$pload(c[j].1),
                                };
                                a1[j] = simd.$fma(tail, gl, a1[j]);
                            }
                        }
                        // All four sums, then the n that are real: indexing
                        // the accumulators by a run-time count would keep
                        // them on the stack.
                        let sums: [$t; 4] =
                            std::array::from_fn(|j| simd.$sum(simd.$add(a0[j], a1[j])));
                        for (yj, s) in ys.by_ref().take(n).zip(sums) {
                            *yj += s;
                        }
                    }
                }
            }
            if y.is_empty() {
                return;
            }
            ARCH.dispatch(GemvT(y, &w[r0..], ld, g));
        }
    };
}

/// f32 kernels.
pub(crate) mod f32k {
    use super::*;
    kernels!(
        f32,
        f32s,
        F32_LANES,
        as_simd_f32s,
        as_mut_simd_f32s,
        splat_f32s,
        mul_add_e_f32s,
        add_f32s,
        reduce_sum_f32s,
        partial_load_f32s,
        partial_store_f32s,
        less_than_f32s,
        select_f32s
    );

    /// `tanh` of every element, by [`tanh`] under the widest instruction set
    /// (the loop autovectorises: the approximation has no branch).
    pub(crate) fn tanh_all(v: &mut [f32]) {
        struct TanhAll<'a>(&'a mut [f32]);
        impl WithSimd for TanhAll<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: Simd>(self, _: S) {
                self.0.iter_mut().for_each(|x| *x = tanh(*x));
            }
        }
        ARCH.dispatch(TanhAll(v));
    }

    /// Logistic sigmoid of every element: `(1 + tanh(x / 2)) / 2`.
    pub(crate) fn sigmoid_all(v: &mut [f32]) {
        struct SigmoidAll<'a>(&'a mut [f32]);
        impl WithSimd for SigmoidAll<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: Simd>(self, _: S) {
                self.0
                    .iter_mut()
                    .for_each(|x| *x = 0.5 + 0.5 * tanh(0.5 * *x));
            }
        }
        ARCH.dispatch(SigmoidAll(v));
    }

    /// `tanh` for f32 as a [13/6] rational function on [-7.99, 7.99]
    /// (Eigen's `ptanh_float`), which autovectorises where libm's `tanhf` is
    /// a scalar call. Its largest error against the exact value is 4e-7
    /// (7 ulp just below 1; `tests` checks it on a dense grid), against
    /// the 6e-8 of rounding f32 once.
    #[inline(always)]
    pub(crate) fn tanh(x: f32) -> f32 {
        const CLAMP: f32 = 7.998_811_7;
        const A: [f32; 7] = [
            4.893_524_6e-3,
            6.372_619_3e-4,
            1.485_722_4e-5,
            5.122_297e-8,
            -8.604_672e-11,
            2.000_188e-13,
            -2.760_768_5e-16,
        ];
        const B: [f32; 4] = [4.893_525e-3, 2.268_434_6e-3, 1.185_347_1e-4, 1.198_258_4e-6];
        let xc = x.clamp(-CLAMP, CLAMP);
        let x2 = xc * xc;
        let p = ((((((A[6] * x2 + A[5]) * x2 + A[4]) * x2 + A[3]) * x2 + A[2]) * x2 + A[1]) * x2
            + A[0])
            * xc;
        let q = ((B[3] * x2 + B[2]) * x2 + B[1]) * x2 + B[0];
        if x.abs() < 4e-4 { x } else { p / q }
    }
}

/// f64 kernels. f64 is the checking type (gradient checks, the reference
/// forward test), so its activations are libm's exact ones.
pub(crate) mod f64k {
    use super::*;
    kernels!(
        f64,
        f64s,
        F64_LANES,
        as_simd_f64s,
        as_mut_simd_f64s,
        splat_f64s,
        mul_add_e_f64s,
        add_f64s,
        reduce_sum_f64s,
        partial_load_f64s,
        partial_store_f64s,
        less_than_f64s,
        select_f64s
    );

    /// `tanh` of every element (libm).
    pub(crate) fn tanh_all(v: &mut [f64]) {
        v.iter_mut().for_each(|x| *x = x.tanh());
    }

    /// Logistic sigmoid of every element.
    pub(crate) fn sigmoid_all(v: &mut [f64]) {
        v.iter_mut().for_each(|x| *x = 1.0 / (1.0 + (-*x).exp()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic values in [-1, 1].
    fn vals(len: usize, seed: u64) -> Vec<f64> {
        (0..len)
            .map(|i| ((i as f64 + 1.0) * (seed as f64 + 0.618)).sin())
            .collect()
    }

    /// Every tile path (8, 4, 2, 1 vectors and a partial one, for 2, 4, 8
    /// and 16 lanes) against a scalar f64 loop, in f32 and f64.
    #[test]
    fn gemv_and_gemv_t_match_a_scalar_loop() {
        for m in 0..=150 {
            for n in [0, 1, 2, 3, 5, 8, 13] {
                let w = vals(m * n, 1);
                let (x, y0) = (vals(n, 2), vals(m, 3));
                let mut want = y0.clone();
                for j in 0..n {
                    for i in 0..m {
                        want[i] += w[j * m + i] * x[j];
                    }
                }
                let mut got = y0.clone();
                f64k::gemv(&mut got, &w, m, 0, &x);
                let mut got32: Vec<f32> = y0.iter().map(|&v| v as f32).collect();
                let w32: Vec<f32> = w.iter().map(|&v| v as f32).collect();
                let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
                f32k::gemv(&mut got32, &w32, m, 0, &x32);
                for i in 0..m {
                    assert!((got[i] - want[i]).abs() < 1e-12, "f64 gemv {m}x{n} row {i}");
                    assert!(
                        (f64::from(got32[i]) - want[i]).abs() < 1e-5,
                        "f32 gemv {m}x{n}"
                    );
                }
                // y (n) += W^T g (m).
                let (g, z0) = (vals(m, 4), vals(n, 5));
                let mut want = z0.clone();
                for j in 0..n {
                    for i in 0..m {
                        want[j] += w[j * m + i] * g[i];
                    }
                }
                let mut got = z0.clone();
                f64k::gemv_t(&mut got, &w, m, 0, &g);
                let mut got32: Vec<f32> = z0.iter().map(|&v| v as f32).collect();
                let g32: Vec<f32> = g.iter().map(|&v| v as f32).collect();
                f32k::gemv_t(&mut got32, &w32, m, 0, &g32);
                for j in 0..n {
                    assert!(
                        (got[j] - want[j]).abs() < 1e-12,
                        "f64 gemv_t {m}x{n} col {j}"
                    );
                    let tol = 1e-6 * (m as f64 + 1.0);
                    assert!(
                        (f64::from(got32[j]) - want[j]).abs() < tol,
                        "f32 gemv_t {m}x{n}"
                    );
                }
            }
        }
    }

    /// Row ranges `r0..r0 + m` of a taller matrix (what one thread of the
    /// two-thread passes multiplies) against the same rows copied out.
    #[test]
    fn row_ranges_match_the_rows_copied_out() {
        for (m, r0, extra) in [(0, 0, 3), (5, 2, 1), (37, 0, 40), (40, 37, 0), (150, 9, 11)] {
            let ld = r0 + m + extra;
            for n in [1, 4, 9] {
                let w = vals(ld * n, 6);
                let sub: Vec<f64> = (0..n)
                    .flat_map(|j| w[j * ld + r0..j * ld + r0 + m].to_vec())
                    .collect();
                let (x, y0) = (vals(n, 7), vals(m, 8));
                let (mut a, mut b) = (y0.clone(), y0.clone());
                f64k::gemv(&mut a, &w, ld, r0, &x);
                f64k::gemv(&mut b, &sub, m, 0, &x);
                assert_eq!(a, b, "gemv m {m} r0 {r0} n {n}");
                let (g, z0) = (vals(m, 9), vals(n, 10));
                let (mut a, mut b) = (z0.clone(), z0.clone());
                f64k::gemv_t(&mut a, &w, ld, r0, &g);
                f64k::gemv_t(&mut b, &sub, m, 0, &g);
                assert_eq!(a, b, "gemv_t m {m} r0 {r0} n {n}");
            }
        }
    }

    /// A tail vector is loaded whole where the buffer goes on, so its other
    /// lanes hold rows outside the range (or the next column): rows that are
    /// NaN or infinite there must not reach a sum.
    #[test]
    fn rows_outside_the_range_never_reach_a_sum() {
        for (m, r0, extra) in [
            (3, 0, 20),
            (17, 5, 30),
            (100, 0, 16),
            (33, 31, 1),
            (2, 1, 40),
        ] {
            let ld = r0 + m + extra;
            for n in [1, 2, 5, 9] {
                let mut w = vals(ld * n, 11);
                let mut w32: Vec<f32> = w.iter().map(|&v| v as f32).collect();
                for j in 0..n {
                    for i in (0..r0).chain(r0 + m..ld) {
                        w[j * ld + i] = if i % 2 == 0 { f64::NAN } else { f64::INFINITY };
                        w32[j * ld + i] = if i % 2 == 0 {
                            f32::NAN
                        } else {
                            f32::NEG_INFINITY
                        };
                    }
                }
                let (x, g) = (vals(n, 12), vals(m, 13));
                let (x32, g32): (Vec<f32>, Vec<f32>) = (
                    x.iter().map(|&v| v as f32).collect(),
                    g.iter().map(|&v| v as f32).collect(),
                );
                let mut y = vec![0.0; m];
                f64k::gemv(&mut y, &w, ld, r0, &x);
                let mut z = vec![0.0; n];
                f64k::gemv_t(&mut z, &w, ld, r0, &g);
                let mut y32 = vec![0.0f32; m];
                f32k::gemv(&mut y32, &w32, ld, r0, &x32);
                let mut z32 = vec![0.0f32; n];
                f32k::gemv_t(&mut z32, &w32, ld, r0, &g32);
                assert!(
                    y.iter().chain(&z).all(|v| v.is_finite()),
                    "f64 m {m} r0 {r0} n {n}"
                );
                assert!(
                    y32.iter().chain(&z32).all(|v| v.is_finite()),
                    "f32 m {m} r0 {r0} n {n}"
                );
            }
        }
    }

    /// The f32 `tanh` and sigmoid on a dense grid of [-12, 12] plus tiny and
    /// huge values, against libm in f64.
    #[test]
    fn f32_activations_are_within_their_stated_error() {
        let mut xs: Vec<f32> = (-1_200_000..=1_200_000).map(|i| i as f32 * 1e-5).collect();
        xs.extend([
            1e-30,
            -1e-30,
            3.9e-4,
            4.1e-4,
            1e4,
            -1e4,
            f32::MAX,
            f32::MIN,
            0.0,
        ]);
        let mut t = xs.clone();
        f32k::tanh_all(&mut t);
        let mut s = xs.clone();
        f32k::sigmoid_all(&mut s);
        let (mut worst_t, mut worst_s) = (0.0f64, 0.0f64);
        for ((&x, &tv), &sv) in xs.iter().zip(&t).zip(&s) {
            let x = f64::from(x);
            worst_t = worst_t.max((f64::from(tv) - x.tanh()).abs());
            worst_s = worst_s.max((f64::from(sv) - 1.0 / (1.0 + (-x).exp())).abs());
            assert!(tv.abs() <= 1.0 && (0.0..=1.0).contains(&sv), "range at {x}");
        }
        assert!(worst_t < 4.5e-7, "tanh error {worst_t:e}");
        assert!(worst_s < 3e-7, "sigmoid error {worst_s:e}");
    }
}
