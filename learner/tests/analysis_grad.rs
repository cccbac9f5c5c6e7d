//! Finite-difference checks of the masked passes that generation and
//! recognition use (`masks.rs`): per-channel feedback (hidden, pinned,
//! given, mixed, closed loop from a step) and the loss mask, in f64 on tiny
//! networks (D = 3, F = 4, S = 2, T = 7), both models, every parameter,
//! and the gradient with respect to a given slow start p, which is all
//! recognition descends on.
//!
//! The measure of `gradcheck.rs` without its round-off allowance: relative
//! error |a - n| / max(|a| + |n|, 1e-8) against the fourth-order central
//! difference with h = 1e-3.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use mtdata_learner::{Feed, Masks, ModelKind, Network, Sizes, SlowStart};
use nalgebra::DMatrix;

const SIZES: Sizes = Sizes {
    input: 3,
    fast: 4,
    slow: 2,
    sequences: 2,
};
const STEPS: usize = 7;
const H: f64 = 1e-3;

fn rel(a: f64, n: f64) -> f64 {
    (a - n).abs() / (a.abs() + n.abs()).max(1e-8)
}

fn central(mut at: impl FnMut(f64) -> f64) -> f64 {
    let (p2, p1, m1, m2) = (at(2.0 * H), at(H), at(-H), at(-2.0 * H));
    ((m2 - p2) + 8.0 * (p1 - m1)) / (12.0 * H)
}

/// The masks exercised: channel 0 hidden, 1 mixed, 2 pinned; and all mixed
/// with closed loop from step 4; and hidden + closed loop together.
fn cases() -> Vec<(&'static str, Masks)> {
    vec![
        (
            "hidden/mixed/pinned",
            Masks::uniform(3, 0.9)
                .with(&[0], Feed::Hidden)
                .with(&[2], Feed::Pinned),
        ),
        ("closed from 4", Masks::uniform(3, 0.5).closed_from(4)),
        (
            "given/mixed/hidden",
            Masks::uniform(3, 0.9)
                .with(&[0], Feed::Given)
                .with(&[1], Feed::Hidden),
        ),
        (
            "hidden + closed from 3",
            Masks::uniform(3, 0.3)
                .with(&[2], Feed::Hidden)
                .closed_from(3),
        ),
    ]
}

/// Max relative error over every weight (slow_init excluded: a masked pass
/// from a given state does not read it) and over p.
fn max_error(kind: ModelKind, masks: &Masks) -> (f64, String) {
    let mut net: Network<f64> = crate::common::random_net(kind, SIZES, 1.0, 5.0, 7, 0.8);
    let x: DMatrix<f64> = crate::common::random_seq(3, STEPS, 11);
    let p = vec![0.3, -0.6];
    let mut ws = net.workspace(STEPS);
    let mut grad = vec![0.0; net.params().len()];
    net.forward_masked(&mut ws, &x, SlowStart::State(&p), masks)
        .unwrap();
    net.backward_masked(&mut ws, &x, Some(&mut grad)).unwrap();
    let dp = ws.slow_start_grad().to_vec();
    let mut worst = (0.0, String::new());
    let tensors = net.layout().tensors.clone();
    for t in tensors.iter().filter(|t| t.name != "slow_init") {
        for i in t.offset..t.offset + t.len() {
            let orig = net.params()[i];
            let numeric = central(|delta| {
                net.params_mut()[i] = orig + delta;
                net.forward_masked(&mut ws, &x, SlowStart::State(&p), masks)
                    .unwrap()
            });
            net.params_mut()[i] = orig;
            let e = rel(grad[i], numeric);
            if e > worst.0 {
                worst = (e, format!("{}[{}]", t.name, i - t.offset));
            }
        }
    }
    for k in 0..p.len() {
        let numeric = central(|delta| {
            let mut q = p.clone();
            q[k] += delta;
            net.forward_masked(&mut ws, &x, SlowStart::State(&q), masks)
                .unwrap()
        });
        let e = rel(dp[k], numeric);
        if e > worst.0 {
            worst = (e, format!("p[{k}] analytic {} numeric {numeric}", dp[k]));
        }
    }
    worst
}

#[test]
fn masked_gradients_match_finite_differences() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        for (name, masks) in cases() {
            let (err, at) = max_error(kind, &masks);
            println!("{kind:?} {name}: max rel err {err:.3e} at {at}");
            assert!(err < 1e-6, "{kind:?} {name}: {err:e} at {at}");
        }
    }
}

/// Recognition's path: no weight gradient buffer, and the same dp.
#[test]
fn slow_start_gradient_without_weight_gradients_is_the_same() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let net: Network<f64> = crate::common::random_net(kind, SIZES, 1.0, 5.0, 3, 0.8);
        let x = crate::common::random_seq(3, STEPS, 5);
        let masks = Masks::uniform(3, 0.9).with(&[1], Feed::Hidden);
        let p = [0.2, 0.1];
        let mut ws = net.workspace(STEPS);
        let mut grad = vec![0.0; net.params().len()];
        net.forward_masked(&mut ws, &x, SlowStart::State(&p), &masks)
            .unwrap();
        net.backward_masked(&mut ws, &x, Some(&mut grad)).unwrap();
        let with = ws.slow_start_grad().to_vec();
        net.forward_masked(&mut ws, &x, SlowStart::State(&p), &masks)
            .unwrap();
        net.backward_masked(&mut ws, &x, None).unwrap();
        assert_eq!(with, ws.slow_start_grad());
        assert!(with.iter().any(|g| *g != 0.0));
    }
}

/// A hidden channel's recorded values change nothing: not the loss, not any
/// prediction. So what the network says about it comes from the others.
#[test]
fn hidden_channel_data_is_never_read() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let net: Network<f64> = crate::common::random_net(kind, SIZES, 1.0, 5.0, 3, 0.8);
        let x = crate::common::random_seq(3, STEPS, 5);
        let mut other = x.clone();
        for t in 0..STEPS {
            other[(0, t)] = -x[(0, t)] + 0.5;
        }
        let masks = Masks::uniform(3, 0.9).with(&[0], Feed::Hidden);
        let mut ws = net.workspace(STEPS);
        let run = |ws: &mut mtdata_learner::Workspace<f64>, x: &DMatrix<f64>| {
            let loss = net
                .forward_masked(ws, x, SlowStart::Row(1), &masks)
                .unwrap();
            let y: Vec<f64> = (1..STEPS)
                .flat_map(|t| (0..3).map(move |d| (t, d)))
                .map(|(t, d)| ws.prediction(t, d))
                .collect();
            (loss, y)
        };
        let a = run(&mut ws, &x);
        let b = run(&mut ws, &other);
        assert_eq!(a, b, "{kind:?}");
        // Without the mask the same change does matter (the test can fail).
        let plain = Masks::uniform(3, 0.9);
        let la = net
            .forward_masked(&mut ws, &x, SlowStart::Row(1), &plain)
            .unwrap();
        let lb = net
            .forward_masked(&mut ws, &other, SlowStart::Row(1), &plain)
            .unwrap();
        assert_ne!(la, lb);
    }
}

/// Uniform masks are exactly the training pass (same bits).
#[test]
fn uniform_masks_are_the_training_pass() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let net: Network<f64> = crate::common::random_net(kind, SIZES, 1.0, 5.0, 9, 0.8);
        let x = crate::common::random_seq(3, STEPS, 2);
        let mut ws = net.workspace(STEPS);
        let a = net.forward(&mut ws, &x, Some(0), 0.9).unwrap();
        let b = net
            .forward_masked(&mut ws, &x, SlowStart::Row(0), &Masks::uniform(3, 0.9))
            .unwrap();
        assert_eq!(a, b);
    }
}
