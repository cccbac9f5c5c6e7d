//! Where each named parameter tensor lives in the flat parameter vector.
//!
//! All parameters of a network sit in one `Vec<T>` so the optimiser, the
//! clipping norm and the finite-difference check are plain loops over one
//! slice; the models take `to x from` column-major views of it by index.

use serde::{Deserialize, Serialize};

use crate::params::ModelKind;

/// Layer sizes of a network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Sizes {
    /// IO layer (D, the number of channels).
    pub input: usize,
    /// Fast context layer (F).
    pub fast: usize,
    /// Slow context layer (S).
    pub slow: usize,
    /// Training sequences (rows of `slow_init`).
    pub sequences: usize,
}

/// One named tensor: a `rows x cols` column-major block at `offset`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TensorSpec {
    /// Name, e.g. `fast.from_input`.
    pub name: String,
    /// Receiving units (or sequences for `slow_init`).
    pub rows: usize,
    /// Sending units; 1 for biases.
    pub cols: usize,
    /// Biases are stored as 1-D tensors in checkpoints.
    pub vector: bool,
    /// Start in the flat parameter vector.
    pub offset: usize,
}

impl TensorSpec {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }
    /// True for an empty tensor (a size of 0, which `check` rules out).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Checkpoint shape: `[rows]` for biases, else `[rows, cols]`.
    pub fn shape(&self) -> Vec<usize> {
        if self.vector {
            vec![self.rows]
        } else {
            vec![self.rows, self.cols]
        }
    }
    /// Inputs feeding each receiving unit (the init's fan-in); 0 for biases
    /// and `slow_init`, which start at 0.
    pub fn fan_in(&self) -> usize {
        if self.vector || self.name == "slow_init" {
            0
        } else {
            self.cols
        }
    }
}

/// Gate names of the MTGRU, in tensor order.
pub const GATES: [&str; 3] = ["reset", "update", "candidate"];

/// Tensor indices of the MTRNN.
pub mod mtrnn_ix {
    #![allow(missing_docs)]
    pub const FAST_FROM_INPUT: usize = 0;
    pub const FAST_FROM_FAST: usize = 1;
    pub const FAST_FROM_SLOW: usize = 2;
    pub const FAST_BIAS: usize = 3;
    pub const SLOW_FROM_FAST: usize = 4;
    pub const SLOW_FROM_SLOW: usize = 5;
    pub const SLOW_BIAS: usize = 6;
    pub const OUTPUT_FROM_FAST: usize = 7;
    pub const OUTPUT_BIAS: usize = 8;
    pub const SLOW_INIT: usize = 9;
}

/// Tensor indices of the MTGRU: gate `g` (0 reset, 1 update, 2 candidate).
pub mod mtgru_ix {
    #![allow(missing_docs)]
    pub const fn fast_from_input(g: usize) -> usize {
        4 * g
    }
    pub const fn fast_from_slow(g: usize) -> usize {
        4 * g + 1
    }
    pub const fn fast_from_fast(g: usize) -> usize {
        4 * g + 2
    }
    pub const fn fast_bias(g: usize) -> usize {
        4 * g + 3
    }
    pub const fn slow_from_fast(g: usize) -> usize {
        12 + 3 * g
    }
    pub const fn slow_from_slow(g: usize) -> usize {
        12 + 3 * g + 1
    }
    pub const fn slow_bias(g: usize) -> usize {
        12 + 3 * g + 2
    }
    pub const OUTPUT_FROM_FAST: usize = 21;
    pub const OUTPUT_BIAS: usize = 22;
    pub const SLOW_INIT: usize = 23;
}

/// The tensors of one network, in order, and the total parameter count.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TensorLayout {
    /// Tensors in storage order.
    pub tensors: Vec<TensorSpec>,
    /// Total number of parameters.
    pub len: usize,
}

impl TensorLayout {
    /// The layout of a `kind` network with `sizes`.
    pub fn new(kind: ModelKind, s: Sizes) -> Self {
        let (d, f, sl) = (s.input, s.fast, s.slow);
        let mut list: Vec<(String, usize, usize, bool)> = Vec::new();
        let mut push = |name: String, rows, cols, vector| list.push((name, rows, cols, vector));
        match kind {
            ModelKind::Mtrnn => {
                push("fast.from_input".into(), f, d, false);
                push("fast.from_fast".into(), f, f, false);
                push("fast.from_slow".into(), f, sl, false);
                push("fast.bias".into(), f, 1, true);
                push("slow.from_fast".into(), sl, f, false);
                push("slow.from_slow".into(), sl, sl, false);
                push("slow.bias".into(), sl, 1, true);
            }
            ModelKind::Mtgru => {
                for g in GATES {
                    push(format!("fast.{g}.from_input"), f, d, false);
                    push(format!("fast.{g}.from_slow"), f, sl, false);
                    push(format!("fast.{g}.from_fast"), f, f, false);
                    push(format!("fast.{g}.bias"), f, 1, true);
                }
                for g in GATES {
                    push(format!("slow.{g}.from_fast"), sl, f, false);
                    push(format!("slow.{g}.from_slow"), sl, sl, false);
                    push(format!("slow.{g}.bias"), sl, 1, true);
                }
            }
        }
        push("output.from_fast".into(), d, f, false);
        push("output.bias".into(), d, 1, true);
        push("slow_init".into(), s.sequences, sl, false);
        let mut offset = 0;
        let tensors = list
            .into_iter()
            .map(|(name, rows, cols, vector)| {
                let t = TensorSpec {
                    name,
                    rows,
                    cols,
                    vector,
                    offset,
                };
                offset += t.len();
                t
            })
            .collect();
        Self {
            tensors,
            len: offset,
        }
    }

    /// The tensor called `name`.
    pub fn find(&self, name: &str) -> Option<&TensorSpec> {
        self.tensors.iter().find(|t| t.name == name)
    }
}
