//! A network's settings and flat parameters ([`Network`]). Its passes are
//! in `pass/` (`Network::forward`, `Network::backward`, their workspace).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::float::Float;
use crate::layout::{Sizes, TensorLayout};
use crate::params::ModelKind;

/// What defines a network apart from its weights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NetSpec {
    /// Unit type.
    pub kind: ModelKind,
    /// Layer sizes.
    pub sizes: Sizes,
    /// Fast time constant.
    pub tau_fast: f64,
    /// Slow time constant.
    pub tau_slow: f64,
}

/// An MTRNN or MTGRU with all its parameters in one flat vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Network<T> {
    spec: NetSpec,
    layout: TensorLayout,
    params: Vec<T>,
}

impl<T: Float> Network<T> {
    /// All parameters 0.
    pub fn zeros(spec: NetSpec) -> Self {
        let layout = TensorLayout::new(spec.kind, spec.sizes);
        let params = vec![T::zero(); layout.len];
        Self {
            spec,
            layout,
            params,
        }
    }

    /// MODEL.md's initialisation: every weight matrix N(0, 1/fan_in), biases
    /// and `slow_init` 0. Draws in f64 from ChaCha8 seeded with `seed`, tensor
    /// by tensor in layout order, column-major within a tensor, so f32 and
    /// f64 networks from one seed hold the same values up to rounding.
    pub fn init(spec: NetSpec, seed: u64) -> Self {
        let mut net = Self::zeros(spec);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for t in &net.layout.tensors {
            let fan_in = t.fan_in();
            if fan_in == 0 {
                continue;
            }
            let std = 1.0 / (fan_in as f64).sqrt();
            for v in &mut net.params[t.offset..t.offset + t.len()] {
                let z: f64 = StandardNormal.sample(&mut rng);
                *v = T::of_f64(z * std);
            }
        }
        net
    }

    /// A network from given parameters in layout order.
    pub fn from_params(spec: NetSpec, params: Vec<T>) -> Result<Self> {
        let layout = TensorLayout::new(spec.kind, spec.sizes);
        if params.len() != layout.len {
            return Err(Error::Mismatch {
                what: "parameter count",
                model: layout.len.to_string(),
                data: params.len().to_string(),
            });
        }
        Ok(Self {
            spec,
            layout,
            params,
        })
    }

    /// Settings.
    pub fn spec(&self) -> &NetSpec {
        &self.spec
    }
    /// Tensor layout.
    pub fn layout(&self) -> &TensorLayout {
        &self.layout
    }
    /// All parameters, in layout order.
    pub fn params(&self) -> &[T] {
        &self.params
    }
    /// All parameters, mutable.
    pub fn params_mut(&mut self) -> &mut [T] {
        &mut self.params
    }

    /// Tensor `i` of the layout, column-major.
    #[inline]
    pub fn tensor(&self, i: usize) -> &[T] {
        let t = &self.layout.tensors[i];
        &self.params[t.offset..t.offset + t.len()]
    }

    /// The same network in another float type.
    pub fn cast<U: Float>(&self) -> Network<U> {
        Network {
            spec: self.spec,
            layout: self.layout.clone(),
            params: self.params.iter().map(|&v| U::of_f64(v.as_f64())).collect(),
        }
    }

    /// Component `k` of the learned slow initial state of training sequence
    /// `row` (`slow_init` is column-major `sequences x S`).
    pub fn slow_init_at(&self, row: usize, k: usize) -> T {
        let si = &self.layout.tensors[self.layout.tensors.len() - 1];
        self.params[si.offset + k * si.rows + row]
    }
}
