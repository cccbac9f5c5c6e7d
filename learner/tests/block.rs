//! The batched pass ([`Block`]: sequences as the columns of one pass, GEMM
//! products) against one-sequence passes, and by finite differences.
//!
//! - f64: the block's per-sequence losses, summed gradient and dL/dp equal
//!   B one-sequence passes to 1e-12 relative; f32 to 1e-5 (loss) and 1e-4
//!   (gradient, in norm), as the batched-learner issue asks.
//! - Sequences of unequal length share a block: the shorter ones are masked.
//! - A block of one column is the one-sequence pass, bit for bit.
//! - Finite differences of the sum of the block's losses, every parameter.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use mtdata_learner::{Block, Masks, ModelKind, Network, Sizes, SlowStart};
use nalgebra::DMatrix;

fn sizes(fast: usize) -> Sizes {
    Sizes {
        input: 5,
        fast,
        slow: 3,
        sequences: 7,
    }
}

/// Lengths that differ, so the block masks some columns for many steps.
const LENS: [usize; 7] = [12, 9, 12, 4, 11, 12, 2];

fn seqs(d: usize) -> Vec<DMatrix<f64>> {
    LENS.iter()
        .enumerate()
        .map(|(j, &t)| crate::common::random_seq(d, t, 100 + j as u64))
        .collect()
}

/// (per-sequence losses, summed gradient with each sequence's dL/dp in its
/// slow_init row) from one pass per sequence.
fn one_by_one<T: mtdata_learner::Float>(
    net: &Network<T>,
    xs: &[DMatrix<T>],
    alpha: T,
) -> (Vec<T>, Vec<T>) {
    let mut ws = net.workspace(16);
    let mut grad = vec![T::zero(); net.params().len()];
    let mut losses = Vec::new();
    for (j, x) in xs.iter().enumerate() {
        losses.push(net.forward(&mut ws, x, Some(j), alpha).unwrap());
        net.backward(&mut ws, x, Some(j), alpha, true, &mut grad)
            .unwrap();
    }
    (losses, grad)
}

fn as_block<T: mtdata_learner::Float>(
    net: &Network<T>,
    xs: &[DMatrix<T>],
    alpha: T,
    cols: usize,
) -> (Vec<T>, Vec<T>) {
    let refs: Vec<&DMatrix<T>> = xs.iter().collect();
    let block = Block::pack(&refs).unwrap();
    let mut ws = net.workspace_block(16, cols);
    let starts: Vec<SlowStart<'_, T>> = (0..xs.len()).map(SlowStart::Row).collect();
    let mut grad = vec![T::zero(); net.params().len()];
    net.forward_block(&mut ws, &block, &starts, None, alpha)
        .unwrap();
    let losses: Vec<T> = ws.losses().collect();
    net.backward_block(&mut ws, &block, Some(&mut grad))
        .unwrap();
    let si = &net.layout().tensors[net.layout().tensors.len() - 1];
    for j in 0..xs.len() {
        for (k, &g) in ws.slow_start_grad_of(j).iter().enumerate() {
            grad[si.offset + k * si.rows + j] += g;
        }
    }
    (losses, grad)
}

fn rel_norm(a: &[f64], b: &[f64]) -> f64 {
    let diff: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let norm: f64 = b.iter().map(|y| y * y).sum();
    (diff / norm).sqrt()
}

#[test]
fn a_block_equals_its_sequences_one_by_one_in_f64() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        for fast in [6, 37] {
            let net = crate::common::random_net(kind, sizes(fast), 1.5, 4.0, 3, 0.6);
            let xs = seqs(5);
            let (l1, g1) = one_by_one(&net, &xs, 0.7);
            // The whole block at once, and in a workspace wider than it.
            for cols in [7, 9] {
                let (lb, gb) = as_block(&net, &xs, 0.7, cols);
                for (a, b) in lb.iter().zip(&l1) {
                    assert!(
                        (a - b).abs() <= 1e-12 * b.abs(),
                        "{kind:?} F {fast}: {a} vs {b}"
                    );
                }
                let r = rel_norm(&gb, &g1);
                assert!(r <= 1e-12, "{kind:?} F {fast}: gradient {r:e} relative");
            }
        }
    }
}

#[test]
fn a_block_equals_its_sequences_one_by_one_in_f32() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let net64 = crate::common::random_net(kind, sizes(45), 1.0, 20.0, 5, 0.5);
        let net = Network::<f32>::from_params(
            *net64.spec(),
            net64.params().iter().map(|&v| v as f32).collect(),
        )
        .unwrap();
        let xs: Vec<DMatrix<f32>> = seqs(5).iter().map(|x| x.map(|v| v as f32)).collect();
        let (l1, g1) = one_by_one(&net, &xs, 0.9);
        let (lb, gb) = as_block(&net, &xs, 0.9, 7);
        for (a, b) in lb.iter().zip(&l1) {
            assert!((a - b).abs() <= 1e-5 * b.abs(), "{kind:?}: {a} vs {b}");
        }
        let f = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<_>>();
        let r = rel_norm(&f(&gb), &f(&g1));
        assert!(r <= 1e-4, "{kind:?}: gradient {r:e} relative");
    }
}

/// One column through the block path is the one-sequence pass's bits.
#[test]
fn a_block_of_one_is_the_one_sequence_pass() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let net = crate::common::random_net(kind, sizes(37), 1.0, 5.0, 9, 0.6);
        let xs = seqs(5);
        let (l1, g1) = one_by_one(&net, &xs[..1], 0.9);
        let (lb, gb) = as_block(&net, &xs[..1], 0.9, 1);
        assert_eq!(l1[0].to_bits(), lb[0].to_bits());
        assert!(g1.iter().zip(&gb).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}

/// Masks (recognition's hidden command channels, a closed-loop tail) apply
/// to every column alike: the block equals the masked one-sequence passes.
#[test]
fn masked_blocks_equal_masked_sequences() {
    use mtdata_learner::Feed;
    let kind = ModelKind::Mtgru;
    let net = crate::common::random_net(kind, sizes(9), 1.0, 5.0, 4, 0.6);
    let xs = seqs(5);
    let masks = Masks {
        alpha: 0.8,
        closed_from: Some(6),
        feed: vec![
            Feed::Hidden,
            Feed::Given,
            Feed::Mixed,
            Feed::Pinned,
            Feed::Mixed,
        ],
    };
    let p: Vec<Vec<f64>> = (0..xs.len())
        .map(|j| vec![0.1 * j as f64, -0.2, 0.3])
        .collect();
    let mut ws = net.workspace(16);
    let mut want = Vec::new();
    for (x, p) in xs.iter().zip(&p) {
        let l = net
            .forward_masked(&mut ws, x, SlowStart::State(p), &masks)
            .unwrap();
        net.backward_masked(&mut ws, x, None).unwrap();
        want.push((l, ws.slow_start_grad().to_vec()));
    }
    let refs: Vec<&DMatrix<f64>> = xs.iter().collect();
    let block = Block::pack(&refs).unwrap();
    let mut wb = net.workspace_block(16, xs.len());
    let starts: Vec<SlowStart<'_, f64>> = p.iter().map(|p| SlowStart::State(p)).collect();
    net.forward_block(&mut wb, &block, &starts, Some(&masks), 0.0)
        .unwrap();
    net.backward_block(&mut wb, &block, None).unwrap();
    for (j, (l, dp)) in want.iter().enumerate() {
        let lb = wb.losses().nth(j).unwrap();
        assert!((lb - l).abs() <= 1e-12 * l.abs(), "loss {j}: {lb} vs {l}");
        for (a, b) in wb.slow_start_grad_of(j).iter().zip(dp) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1e-3),
                "dp {j}: {a} vs {b}"
            );
        }
    }
}

/// Central differences of the sum of the block's losses against the
/// block's own gradient, for every parameter (slow_init included).
#[test]
fn block_gradient_matches_finite_differences() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let mut net = crate::common::random_net(kind, sizes(6), 2.0, 5.0, 8, 0.7);
        let xs = seqs(5);
        let refs: Vec<&DMatrix<f64>> = xs.iter().collect();
        let block = Block::pack(&refs).unwrap();
        let mut ws = net.workspace_block(16, xs.len());
        let (_, grad) = as_block(&net, &xs, 0.6, xs.len());
        let starts: Vec<SlowStart<'_, f64>> = (0..xs.len()).map(SlowStart::Row).collect();
        let h = 1e-4;
        let mut worst: f64 = 0.0;
        for i in 0..net.params().len() {
            let orig = net.params()[i];
            let mut at = |delta: f64| {
                net.params_mut()[i] = orig + delta;
                net.forward_block(&mut ws, &block, &starts, None, 0.6)
                    .unwrap();
                ws.losses().sum::<f64>()
            };
            let numeric = (at(h) - at(-h)) / (2.0 * h);
            net.params_mut()[i] = orig;
            let err = (grad[i] - numeric).abs() / (grad[i].abs() + numeric.abs()).max(1e-6);
            worst = worst.max(err);
        }
        assert!(worst < 1e-6, "{kind:?}: worst relative error {worst:e}");
    }
}
