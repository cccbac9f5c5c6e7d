//! Helpers shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used)]

use mtdata_learner::{ModelKind, NetSpec, Network, Sizes, TensorLayout};
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A tiny network with every parameter (biases and slow_init too) drawn
/// uniformly from [-scale, scale], so no gradient is trivially zero.
pub fn random_net(
    kind: ModelKind,
    sizes: Sizes,
    tau_fast: f64,
    tau_slow: f64,
    seed: u64,
    scale: f64,
) -> Network<f64> {
    let spec = NetSpec {
        kind,
        sizes,
        tau_fast,
        tau_slow,
    };
    let len = TensorLayout::new(kind, sizes).len;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let params = (0..len).map(|_| rng.random_range(-scale..scale)).collect();
    Network::from_params(spec, params).unwrap()
}

/// A random `D x T` sequence in [-0.9, 0.9].
pub fn random_seq(d: usize, t: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    DMatrix::from_fn(d, t, |_, _| rng.random_range(-0.9..0.9))
}
