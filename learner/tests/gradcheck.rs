//! Central finite-difference checks of the hand-written BPTT, in f64, on
//! tiny networks (D = 3, F = 4, S = 2, T = 6), for every parameter of every
//! tensor (slow_init included), both models, alpha in {0, 0.5, 0.9},
//! tau_s in {1, 5} (and tau_f in {1, 2}, so the fast leak is covered too).
//!
//! Relative error of one parameter: |a - n| / max(|a| + |n|, 1e-8), with `a`
//! the analytic and `n` the numerical derivative. `n` is the fourth-order
//! central difference (-L(+2h) + 8 L(+h) - 8 L(-h) + L(-2h)) / 12h with
//! h = 1e-3: the two-point one at h = 1e-5 leaves ~3e-12 of round-off
//! (eps * L / h), which is already 2e-6 relative on the smallest derivatives
//! here (~1e-6). The floor only matters for derivatives that are zero in
//! both, where it turns the error into an absolute one.
//!
//! The numeric side still carries ~eps * L / h = 1e-13 of round-off, which
//! is 4e-6 of a 3e-8 derivative (a few of those occur at F = 21); that much
//! (10 eps L / h) is taken off the difference before dividing, so a
//! change of summation order in the forward pass cannot fail the check.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use mtdata_learner::{ModelKind, NetSpec, Network, Sizes};

const SIZES: Sizes = Sizes {
    input: 3,
    fast: 4,
    slow: 2,
    sequences: 2,
};

/// Max relative error over every parameter, and the tensor where it occurs.
fn max_error(kind: ModelKind, alpha: f64, tau_fast: f64, tau_slow: f64) -> (f64, String) {
    max_error_at(kind, SIZES, 6, alpha, tau_fast, tau_slow)
}

fn max_error_at(
    kind: ModelKind,
    sizes: Sizes,
    steps: usize,
    alpha: f64,
    tau_fast: f64,
    tau_slow: f64,
) -> (f64, String) {
    max_error_threads(kind, sizes, steps, alpha, tau_fast, tau_slow, 1)
}

fn max_error_threads(
    kind: ModelKind,
    sizes: Sizes,
    steps: usize,
    alpha: f64,
    tau_fast: f64,
    tau_slow: f64,
    threads: usize,
) -> (f64, String) {
    let mut net = crate::common::random_net(kind, sizes, tau_fast, tau_slow, 7, 0.8);
    let x = crate::common::random_seq(sizes.input, steps, 11);
    let row = Some(1);
    let mut ws = net.workspace_threads(steps, threads);
    assert_eq!(ws.threads(), threads);
    let mut grad = vec![0.0; net.params().len()];
    net.forward(&mut ws, &x, row, alpha).unwrap();
    net.backward(&mut ws, &x, row, alpha, true, &mut grad)
        .unwrap();
    let h = 1e-3;
    let mut worst = (0.0, String::new());
    let mut raw: f64 = 0.0;
    let tensors = net.layout().tensors.clone();
    for t in &tensors {
        for i in t.offset..t.offset + t.len() {
            let orig = net.params()[i];
            let mut at = |delta: f64| {
                net.params_mut()[i] = orig + delta;
                net.forward(&mut ws, &x, row, alpha).unwrap()
            };
            let (p2, p1, m1, m2) = (at(2.0 * h), at(h), at(-h), at(-2.0 * h));
            net.params_mut()[i] = orig;
            // Differences first: summed as written, 7L - 8L + L rounds to ~1e-16
            // even when the loss does not depend on the parameter at all.
            let numeric = ((m2 - p2) + 8.0 * (p1 - m1)) / (12.0 * h);
            let analytic = grad[i];
            let noise = 10.0 * f64::EPSILON * p1.abs().max(1.0) / h;
            let scale = (analytic.abs() + numeric.abs()).max(1e-8);
            raw = raw.max((analytic - numeric).abs() / scale);
            let rel = ((analytic - numeric).abs() - noise).max(0.0) / scale;
            if rel > worst.0 {
                worst = (
                    rel,
                    format!(
                        "{}[{}] analytic {analytic:e} numeric {numeric:e}",
                        t.name,
                        i - t.offset
                    ),
                );
            }
        }
    }
    worst.1 = format!("{} (before taking off round-off: {raw:.3e})", worst.1);
    worst
}

fn check(kind: ModelKind) {
    let mut overall: f64 = 0.0;
    for alpha in [0.0, 0.5, 0.9] {
        for tau_slow in [1.0, 5.0] {
            for tau_fast in [1.0, 2.0] {
                let (err, at) = max_error(kind, alpha, tau_fast, tau_slow);
                println!(
                    "{kind:?} alpha {alpha} tau_f {tau_fast} tau_s {tau_slow}: max rel err {err:.3e} at {at}"
                );
                assert!(
                    err < 1e-6,
                    "{kind:?} alpha {alpha} tau_s {tau_slow}: {err:e} at {at}"
                );
                overall = overall.max(err);
            }
        }
    }
    println!("{kind:?}: overall max relative error {overall:.3e}");
}

#[test]
fn mtrnn_gradient_matches_finite_differences() {
    check(ModelKind::Mtrnn);
}

#[test]
fn mtgru_gradient_matches_finite_differences() {
    check(ModelKind::Mtgru);
}

/// The slow_init row of another sequence, and all of slow_init when it is
/// not learned, get no gradient.
#[test]
fn slow_init_gradient_only_on_the_sequence_row() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let net = crate::common::random_net(kind, SIZES, 1.0, 5.0, 3, 0.8);
        let x = crate::common::random_seq(3, 6, 5);
        let si = net.layout().find("slow_init").unwrap().clone();
        let mut ws = net.workspace(6);
        for learn in [true, false] {
            let mut grad = vec![0.0; net.params().len()];
            net.forward(&mut ws, &x, Some(1), 0.5).unwrap();
            net.backward(&mut ws, &x, Some(1), 0.5, learn, &mut grad)
                .unwrap();
            for k in 0..si.cols {
                let g0 = grad[si.offset + k * si.rows];
                let g1 = grad[si.offset + k * si.rows + 1];
                assert_eq!(g0, 0.0);
                assert_eq!(g1 != 0.0, learn, "{kind:?} learn {learn}");
            }
        }
    }
}

/// Sizes above 5 route the weight gradients through nalgebra's gemm
/// (matrixmultiply) instead of the thin kernels the tiny nets use.
#[test]
fn gradient_through_the_gemm_path() {
    let sizes = Sizes {
        input: 7,
        fast: 8,
        slow: 6,
        sequences: 2,
    };
    check_both_at(sizes, 9, 0.9, 1);
}

/// Both models at `sizes` over `steps` steps (tau_f 1, tau_s 5) on
/// `threads` threads: max relative error below 1e-6.
fn check_both_at(sizes: Sizes, steps: usize, alpha: f64, threads: usize) {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let (err, at) = max_error_threads(kind, sizes, steps, alpha, 1.0, 5.0, threads);
        println!(
            "{kind:?} D {} F {} S {} T {steps}, alpha {alpha}, {threads} thread(s): max rel err {err:.3e} at {at}",
            sizes.input, sizes.fast, sizes.slow
        );
        assert!(err < 1e-6, "{kind:?}: {err:e} at {at}");
    }
}

/// Sizes that take the SIMD kernels through full vectors, several column
/// blocks and a partial vector (F = 21: 2 x 8 + 5 f64 lanes on AVX-512,
/// 5 x 4 + 1 on AVX2), with the transposed slow and output weights.
#[test]
fn gradient_through_the_simd_tiles() {
    let sizes = Sizes {
        input: 5,
        fast: 21,
        slow: 9,
        sequences: 2,
    };
    check_both_at(sizes, 4, 0.9, 1);
}

/// Training runs in f32, with the vectorised activations; from MODEL.md's
/// initialisation, at Case 2's input width and 30 steps, its loss and
/// gradient match f64's up to f32 rounding. (The uniform [-0.8, 0.8]
/// weights of the checks above are chaotic at F = 150: there f32 and f64
/// part ways after a few steps, whatever the kernels.)
#[test]
fn f32_pass_matches_f64() {
    let sizes = Sizes {
        input: 43,
        fast: 150,
        slow: 8,
        sequences: 1,
    };
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let spec = NetSpec {
            kind,
            sizes,
            tau_fast: 1.0,
            tau_slow: 20.0,
        };
        let net = Network::<f64>::init(spec, 5);
        let x = crate::common::random_seq(43, 30, 9);
        let mut ws = net.workspace(30);
        let mut g64 = vec![0.0; net.params().len()];
        let l64 = net.forward(&mut ws, &x, Some(0), 0.9).unwrap();
        net.backward(&mut ws, &x, Some(0), 0.9, true, &mut g64)
            .unwrap();
        let net32 = net.cast::<f32>();
        let x32 = x.map(|v| v as f32);
        let mut ws32 = net32.workspace(30);
        let mut g32 = vec![0.0f32; net.params().len()];
        let l32 = net32.forward(&mut ws32, &x32, Some(0), 0.9).unwrap();
        net32
            .backward(&mut ws32, &x32, Some(0), 0.9, true, &mut g32)
            .unwrap();
        let loss_err = (f64::from(l32) - l64).abs() / l64;
        let diff: f64 = g64
            .iter()
            .zip(&g32)
            .map(|(a, &b)| (a - f64::from(b)).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm: f64 = g64.iter().map(|a| a * a).sum::<f64>().sqrt();
        println!(
            "{kind:?}: loss rel err {loss_err:.2e}, gradient rel err {:.2e}",
            diff / norm
        );
        assert!(loss_err < 1e-5, "{kind:?} loss {l32} vs {l64}");
        assert!(
            diff / norm < 2e-5,
            "{kind:?} gradient rel err {}",
            diff / norm
        );
    }
}

/// The two-thread backward passes against finite differences, at the sizes
/// of `gradient_through_the_simd_tiles` (F = 21: rows 0..16 and 16..21).
#[test]
fn threaded_gradient_matches_finite_differences() {
    let sizes = Sizes {
        input: 5,
        fast: 21,
        slow: 9,
        sequences: 2,
    };
    for alpha in [0.0, 0.9] {
        check_both_at(sizes, 4, alpha, 2);
    }
}

/// The passes split over 2 and 3 threads (`Network::workspace_threads`)
/// give one thread's loss, predictions, states and gradient bit for bit
/// (rows travel between the workers, never partial sums), under masks and
/// from a given slow state too, and so does the team's one-thread
/// stand-in.
#[test]
fn threaded_passes_match_one_thread() {
    // F = 70 also cuts the F x F weight gradients among the threads.
    for fast in [45, 70] {
        for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
            threaded_matches_one_thread(kind, fast);
        }
    }
}

fn threaded_matches_one_thread(kind: ModelKind, fast: usize) {
    use mtdata_learner::{Feed, Masks, SlowStart};
    let sizes = Sizes {
        input: 5,
        fast,
        slow: 4,
        sequences: 2,
    };
    let net = crate::common::random_net(kind, sizes, 1.0, 5.0, 3, 0.3);
    let x = crate::common::random_seq(5, 12, 4);
    for threads in [2, 3] {
        let mut one = net.workspace(12);
        let mut g1 = vec![0.0; net.params().len()];
        let l1 = net.forward(&mut one, &x, Some(1), 0.7).unwrap();
        net.backward(&mut one, &x, Some(1), 0.7, true, &mut g1)
            .unwrap();
        let mut ws = net.workspace_threads(12, threads);
        assert_eq!(ws.threads(), threads);
        ws.set_fallback(Some(false));
        let mut g = vec![0.0; net.params().len()];
        let l = net.forward(&mut ws, &x, Some(1), 0.7).unwrap();
        net.backward(&mut ws, &x, Some(1), 0.7, true, &mut g)
            .unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            l.to_bits(),
            l1.to_bits(),
            "{kind:?} {threads} threads: loss"
        );
        for t in 1..12 {
            for c in 0..5 {
                let (a, b) = (ws.prediction(t, c), one.prediction(t, c));
                assert_eq!(a.to_bits(), b.to_bits(), "{threads} threads: y[{t}][{c}]");
            }
        }
        for k in 0..12 {
            assert_eq!(bits(ws.fast_state(k)), bits(one.fast_state(k)));
            assert_eq!(bits(ws.slow_state(k)), bits(one.slow_state(k)));
        }
        assert_eq!(bits(&g), bits(&g1), "{kind:?} {threads} threads: gradient");
        assert!(g.iter().any(|&v| v.abs() > 1e-3), "a gradient to compare");
        // The team's one-thread stand-in (the fallback when another process
        // holds a core).
        let mut stand = net.workspace_threads(12, threads);
        stand.set_fallback(Some(true));
        let mut gs = vec![0.0; net.params().len()];
        let ls = net.forward(&mut stand, &x, Some(1), 0.7).unwrap();
        net.backward(&mut stand, &x, Some(1), 0.7, true, &mut gs)
            .unwrap();
        assert_eq!(
            ls.to_bits(),
            l.to_bits(),
            "{kind:?} {threads}: stand-in loss"
        );
        assert_eq!(bits(&gs), bits(&g), "{kind:?} {threads}: stand-in gradient");
        // Masks (a hidden channel, closed loop from step 6) and a given state.
        let masks = Masks::uniform(5, 0.5)
            .with(&[2], Feed::Hidden)
            .closed_from(6);
        let p = [0.3, -0.2, 0.1, 0.05];
        let la = net
            .forward_masked(&mut ws, &x, SlowStart::State(&p), &masks)
            .unwrap();
        net.backward_masked(&mut ws, &x, None).unwrap();
        let lb = net
            .forward_masked(&mut one, &x, SlowStart::State(&p), &masks)
            .unwrap();
        net.backward_masked(&mut one, &x, None).unwrap();
        assert_eq!(la.to_bits(), lb.to_bits());
        assert_eq!(bits(ws.slow_start_grad()), bits(one.slow_start_grad()));
    }
}
