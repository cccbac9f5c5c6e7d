//! What every worker of a pass reads ([`Inputs`], [`Dims`]) and what the
//! lead worker writes into the workspace ([`FwdOut`], [`BwdOut`]).

use super::FastWeights;
use super::common::{Mix, leak};
use crate::float::Float;
use crate::kernels::col_mut;
use crate::network::Network;

/// Layer sizes and time-constant factors (1/tau, 1 - 1/tau) of a pass.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Dims<T> {
    pub d: usize,
    pub f: usize,
    pub s: usize,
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

    pub(crate) fn of(net: &Network<T>) -> Self {
        let (sz, spec) = (net.spec().sizes, net.spec());
        let (kf, lf) = leak::<T>(spec.tau_fast);
        let (ks, ls) = leak::<T>(spec.tau_slow);
        Self {
            d: sz.input,
            f: sz.fast,
            s: sz.slow,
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
    /// The sequence, `D x (n + 1)` column-major.
    pub x: &'a [T],
    pub mix: &'a Mix<'a, T>,
    /// Predicted steps.
    pub n: usize,
    /// The slow start (forward).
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
    /// d(loss)/d(squared error): 2 / (steps x channels in the loss).
    pub scale: T,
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
            .output_grad(g_out, self.y, self.x, gx, self.scale, t);
        cur_f.copy_from_slice(rec_f);
        crate::kernels::gemv_rows(cur_f, self.w.out_t(), self.w.ld, r0, g_out);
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
}

impl<T: Float> FwdOut<'_, T> {
    /// The initial states into column 0.
    pub fn start(&mut self, h_f: &[T], h_s: &[T]) {
        col_mut(self.hf, h_f.len(), 0).copy_from_slice(h_f);
        col_mut(self.hs, h_s.len(), 0).copy_from_slice(h_s);
    }

    /// Step t's input, the states after it and its prediction y_{t+1};
    /// returns the prediction's squared error.
    pub fn step(&mut self, inp: &Inputs<'_, T>, t: usize, [x_mix, h_f, h_s, y]: [&[T]; 4]) -> T {
        let Dims { d, f, s, .. } = inp.dims;
        col_mut(self.xt, d, t).copy_from_slice(x_mix);
        col_mut(self.hf, f, t + 1).copy_from_slice(h_f);
        col_mut(self.hs, s, t + 1).copy_from_slice(h_s);
        col_mut(self.y, d, t + 1).copy_from_slice(y);
        inp.mix.squared_error(y, inp.x, t + 1)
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
