//! What every worker of a pass reads ([`Inputs`], [`Dims`]) and what the
//! lead worker writes into the workspace ([`FwdOut`], [`BwdOut`]).

use super::FastWeights;
use super::common::{Mix, leak};
use crate::float::Float;
use crate::kernels::col_mut;
use crate::network::Network;

/// Layer sizes, the block's columns (sequences) and time-constant factors
/// (1/tau, 1 - 1/tau) of a pass.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Dims<T> {
    pub f: usize,
    pub s: usize,
    /// Sequences in the block, one column each: every vector of a pass is
    /// `rows x b` column-major, and each step's products are `W H` over
    /// the block (1: matrix-vector products, the one-sequence pass).
    pub b: usize,
    pub kf: T,
    pub lf: T,
    pub ks: T,
    pub ls: T,
}

impl<T: Float> Dims<T> {
    /// (1/tau_f, 1 - 1/tau_f, 1/tau_s, 1 - 1/tau_s).
    pub fn leaks(&self) -> (T, T, T, T) {
        (self.kf, self.lf, self.ks, self.ls)
    }

    /// The entries of a `rows x b` vector that the worker owning `rows`
    /// (of F) computes: its rows for one column; every entry for a block
    /// (whose pass runs on one worker with every row).
    pub fn own(&self, rows: &std::ops::Range<usize>) -> std::ops::Range<usize> {
        if self.b == 1 {
            rows.clone()
        } else {
            debug_assert!(rows.start == 0 && rows.end == self.f);
            0..self.f * self.b
        }
    }

    pub(crate) fn of(net: &Network<T>, b: usize) -> Self {
        let (sz, spec) = (net.spec().sizes, net.spec());
        let (kf, lf) = leak::<T>(spec.tau_fast);
        let (ks, ls) = leak::<T>(spec.tau_slow);
        Self {
            f: sz.fast,
            s: sz.slow,
            b,
            kf,
            lf,
            ks,
            ls,
        }
    }
}

/// What every worker of a pass reads.
pub(crate) struct Inputs<'a, T> {
    pub net: &'a Network<T>,
    pub dims: Dims<T>,
    /// The sequences, `D x b` per step for `n + 1` steps, column-major.
    pub x: &'a [T],
    pub mix: &'a Mix<'a, T>,
    /// Predicted steps (of the longest sequence in the block).
    pub n: usize,
    /// Each column's predicted steps: past them, its loss and its gradients
    /// are 0.
    pub steps: &'a [usize],
    /// The slow start (forward), `S x b`.
    pub p: &'a [T],
    /// The fast-row weights, aligned (`weights.rs`): the fast layer's,
    /// W_yf^T and the slow gates' from_fast^T.
    pub w: &'a FastWeights<T>,
    /// The forward pass's predictions and states (backward).
    pub y: &'a [T],
    pub hf: &'a [T],
    pub hs: &'a [T],
    /// The forward pass's slow gates r, z, c, r * h (MTGRU backward).
    pub gs: &'a [Vec<T>],
    /// Each column's d(loss)/d(squared error): 2 / (its steps x channels in
    /// the loss).
    pub scale: &'a [T],
}

impl<T: Float> Inputs<'_, T> {
    /// The top of a backward step t: the output gradient into `g_out` (from
    /// the loss and `gx`, the gradient on x~_{t+1}), and into `cur_f` the
    /// whole gradient on the own rows of h^f_t: `rec_f` (through the
    /// recurrence) plus the output layer's `W_yf^T g_out`.
    #[inline]
    pub fn output_back(
        &self,
        t: usize,
        gx: &[T],
        g_out: &mut [T],
        rec_f: &[T],
        cur_f: &mut [T],
        r0: usize,
    ) {
        self.mix
            .output_grad(g_out, self.y, self.x, gx, (self.scale, self.steps), t);
        cur_f.copy_from_slice(rec_f);
        let b = self.dims.b;
        crate::kernels::mm(cur_f, self.w.out_t(), self.w.ld, r0, g_out, b);
    }
}

/// What the lead worker writes into the workspace during a forward pass:
/// every step's mixed input, prediction and states, and the MTGRU's r * h^f
/// and slow gates, for the backward pass and the weight gradients.
pub(crate) struct FwdOut<'a, T> {
    pub xt: &'a mut [T],
    pub y: &'a mut [T],
    pub hf: &'a mut [T],
    pub hs: &'a mut [T],
    pub rh: &'a mut [T],
    pub gs: &'a mut [Vec<T>; 4],
    /// Each column's squared error so far.
    pub se: &'a mut [T],
}

impl<T: Float> FwdOut<'_, T> {
    /// The initial states into column 0.
    pub fn start(&mut self, h_f: &[T], h_s: &[T]) {
        col_mut(self.hf, h_f.len(), 0).copy_from_slice(h_f);
        col_mut(self.hs, h_s.len(), 0).copy_from_slice(h_s);
    }

    /// Step t's input, the states after it and its prediction y_{t+1}, and
    /// the prediction's squared error added to each column's.
    pub fn step(&mut self, inp: &Inputs<'_, T>, t: usize, [x_mix, h_f, h_s, y]: [&[T]; 4]) {
        col_mut(self.xt, x_mix.len(), t).copy_from_slice(x_mix);
        col_mut(self.hf, h_f.len(), t + 1).copy_from_slice(h_f);
        col_mut(self.hs, h_s.len(), t + 1).copy_from_slice(h_s);
        col_mut(self.y, y.len(), t + 1).copy_from_slice(y);
        inp.mix.squared_errors(self.se, y, inp.x, t + 1, inp.steps);
    }
}

/// What the lead worker writes during a backward pass: every step's output
/// gradient and slow-layer gradients, and dL/dp.
pub(crate) struct BwdOut<'a, T> {
    pub gout: &'a mut [T],
    pub a_s: &'a mut [Vec<T>; 3],
    pub dp: &'a mut [T],
}

impl<T: Float> BwdOut<'_, T> {
    /// Step t's output gradient and slow-layer gradients.
    pub fn step(&mut self, t: usize, g_out: &[T], a_s: &[Vec<T>; 3]) {
        col_mut(self.gout, g_out.len(), t).copy_from_slice(g_out);
        for (o, a) in self.a_s.iter_mut().zip(a_s) {
            if !a.is_empty() {
                col_mut(o, a.len(), t).copy_from_slice(a);
            }
        }
    }
}
