//! Many sequences in one pass ([`Block`]): the sequences are the columns of
//! every state, so each step's products are matrix products `W H` over the
//! block, in which every weight load feeds one multiply-add per sequence,
//! instead of one matrix-vector product per sequence.
//!
//! The equations are the one-sequence pass's (`mtrnn.rs`, `mtgru.rs`,
//! written once over a block of `b` columns): only the product differs,
//! matrix-vector for one column and GEMM for several (`kernels::mm`). A
//! block of one column is the one-sequence pass, bit for bit.
//!
//! Sequences of unequal length share a block: each column has its own
//! predicted steps, past which its loss and gradient are 0 (masked, never
//! padded into the loss); the padding frames are 0.

use nalgebra::DMatrix;

use super::workspace::Workspace;
use crate::error::{Error, Result};
use crate::float::Float;
use crate::masks::{Masks, SlowStart};
use crate::network::Network;

/// Sequences packed as the columns of one pass: `D x b` per step, for the
/// longest sequence's steps, zero-padded.
#[derive(Debug, Clone, PartialEq)]
pub struct Block<T> {
    d: usize,
    b: usize,
    /// Frames of the longest sequence.
    len: usize,
    x: Vec<T>,
    steps: Vec<usize>,
}

impl<T: Float> Block<T> {
    /// Packs `seqs` (each `D x T_j`, one column per step, at least 2 steps).
    pub fn pack(seqs: &[&DMatrix<T>]) -> Result<Self> {
        let Some(first) = seqs.first() else {
            return Err(Error::Mismatch {
                what: "sequences in a block",
                model: "at least 1".into(),
                data: "0".into(),
            });
        };
        let (d, b) = (first.nrows(), seqs.len());
        let len = seqs.iter().map(|s| s.ncols()).max().unwrap_or(0);
        let mut x = vec![T::zero(); d * b * len];
        let mut steps = Vec::with_capacity(b);
        for (j, s) in seqs.iter().enumerate() {
            if s.nrows() != d || s.ncols() < 2 {
                return Err(Error::Mismatch {
                    what: "block sequence (channels x steps, at least 2 steps)",
                    model: format!("{d} x >= 2"),
                    data: format!("{} x {}", s.nrows(), s.ncols()),
                });
            }
            for (t, frame) in s.as_slice().chunks_exact(d).enumerate() {
                let at = (t * b + j) * d;
                x[at..at + d].copy_from_slice(frame);
            }
            steps.push(s.ncols() - 1);
        }
        Ok(Self {
            d,
            b,
            len,
            x,
            steps,
        })
    }

    /// Sequences (columns).
    pub fn cols(&self) -> usize {
        self.b
    }

    /// Frames of the longest sequence.
    pub fn max_len(&self) -> usize {
        self.len
    }

    /// Each sequence's predicted steps (its frames - 1).
    pub fn steps(&self) -> &[usize] {
        &self.steps
    }
}

impl<T: Float> Network<T> {
    /// Buffers for blocks of up to `cols` sequences of up to `max_len`
    /// frames, on one thread ([`Workspace::columns`]).
    pub fn workspace_block(&self, max_len: usize, cols: usize) -> Workspace<T> {
        Workspace::columns(self.spec().kind, self.spec().sizes, max_len, cols)
    }

    /// Forward pass over every sequence of `block`, each from its own slow
    /// start (`starts[j]`), under `masks` (`None`: every channel mixed at
    /// `alpha`, as in training). Each sequence's loss is in
    /// [`Workspace::losses`]; the states stay for [`Self::backward_block`].
    pub fn forward_block(
        &self,
        ws: &mut Workspace<T>,
        block: &Block<T>,
        starts: &[SlowStart<'_, T>],
        masks: Option<&Masks>,
        alpha: T,
    ) -> Result<()> {
        self.check_block(ws, block)?;
        if starts.len() != block.b {
            return Err(Error::Mismatch {
                what: "slow starts of a block",
                model: block.b.to_string(),
                data: starts.len().to_string(),
            });
        }
        let sz = self.spec().sizes;
        for start in starts {
            match *start {
                SlowStart::Row(r) if r >= sz.sequences => {
                    return Err(Error::Mismatch {
                        what: "slow_init row",
                        model: format!("{} rows", sz.sequences),
                        data: r.to_string(),
                    });
                }
                SlowStart::State(p) if p.len() != sz.slow => {
                    return Err(Error::Mismatch {
                        what: "slow state length",
                        model: sz.slow.to_string(),
                        data: p.len().to_string(),
                    });
                }
                _ => {}
            }
        }
        match masks {
            Some(m) => {
                m.check(sz.input)?;
                ws.set_masks(m);
            }
            None => ws.set_uniform(alpha),
        }
        ws.set_cols(block.b);
        for (j, &start) in starts.iter().enumerate() {
            self.gather_slow_init_col(ws, j, start);
        }
        let n = block.len - 1;
        ws.steps = n;
        ws.col_steps.copy_from_slice(&block.steps);
        ws.weights.refresh(self);
        crate::pass::forward(self, ws, &block.x, n);
        Ok(())
    }

    /// Backward pass after [`Self::forward_block`] with the same block: the
    /// weight gradient of the sum of the sequences' losses added to `grad`
    /// when given (the `slow_init` tensor left alone), and each sequence's
    /// dL/dp in [`Workspace::slow_start_grad_of`].
    pub fn backward_block(
        &self,
        ws: &mut Workspace<T>,
        block: &Block<T>,
        grad: Option<&mut [T]>,
    ) -> Result<()> {
        self.check_block(ws, block)?;
        let glen = grad.as_ref().map_or(self.layout().len, |g| g.len());
        if glen != self.layout().len || ws.steps + 1 != block.len || ws.cols != block.b {
            return Err(Error::Mismatch {
                what: "gradient length / frames / columns of the last forward pass",
                model: format!("{} / {} / {}", self.layout().len, ws.steps + 1, ws.cols),
                data: format!("{} / {} / {}", glen, block.len, block.b),
            });
        }
        crate::pass::backward(self, ws, &block.x, ws.steps, grad);
        Ok(())
    }

    fn check_block(&self, ws: &Workspace<T>, block: &Block<T>) -> Result<()> {
        let s = self.spec().sizes;
        if block.d != s.input {
            return Err(Error::Mismatch {
                what: "channels",
                model: s.input.to_string(),
                data: block.d.to_string(),
            });
        }
        if block.b > ws.max_cols || block.len > ws.max_steps + 1 || ws.lanes.len() != 1 {
            return Err(Error::Mismatch {
                what: "block (columns, frames) for the workspace",
                model: format!("<= {}, <= {}", ws.max_cols, ws.max_steps + 1),
                data: format!("{}, {}", block.b, block.len),
            });
        }
        Ok(())
    }
}
