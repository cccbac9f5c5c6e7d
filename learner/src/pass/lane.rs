//! One worker's buffers ([`Lane`]): its rows of the fast layer's per-step
//! gates and gradients, and the vectors it works on.

use std::ops::Range;

use super::FwdOut;
use crate::float::Float;
use crate::layout::Sizes;
use crate::params::ModelKind;

/// One worker's buffers, for a block of `b` sequences: each vector below
/// holds its entries for every column (`rows x b`, column-major).
#[derive(Debug, Clone)]
pub(crate) struct Lane<T> {
    /// MTGRU: own rows of the fast r, z, c, `rows x steps` (MTRNN: empty).
    pub gate_f: [Vec<T>; 3],
    /// Own rows of the fast pre-activation gradients `a = dL/d(pre)`,
    /// `rows x steps` (MTGRU: r, z, c; MTRNN: index 0 only).
    pub a_f: [Vec<T>; 3],
    /// h^f of the previous step and the new one (all F rows).
    pub h_f: Vec<T>,
    pub h_f_new: Vec<T>,
    /// MTGRU: r * h^f (all rows).
    pub rh_f: Vec<T>,
    /// Every row of the fast gradients `a` of the current step, shared by
    /// the workers: `[r | z | c]`, F each (MTRNN: one block).
    pub a_full: Vec<T>,
    /// Own rows: MTRNN's u^f, the fast pre-activation; backward: the
    /// gradient on h^f_t through the recurrence, with the output's added,
    /// the leak's carry into u_{t-1} (MTRNN), the MTGRU's `U_c^T a_c` and
    /// the gradient on h^f_{t-1} being formed.
    pub u_f: Vec<T>,
    pub pre_f: Vec<T>,
    pub rec_f: Vec<T>,
    pub cur_f: Vec<T>,
    pub carry_f: Vec<T>,
    pub grh_f: Vec<T>,
    pub new_f: Vec<T>,
    /// The slow layer (S), which every worker computes alike: state, new
    /// state, MTRNN's u^s and pre-activation, the backward recurrence and
    /// carry, `U_c^T a_c`, the forward gates (r, z, c, r * h) and the
    /// gradients (r, z, c; MTRNN: index 0).
    pub h_s: Vec<T>,
    pub h_s_new: Vec<T>,
    pub u_s: Vec<T>,
    pub pre_s: Vec<T>,
    pub rec_s: Vec<T>,
    pub carry_s: Vec<T>,
    pub grh_s: Vec<T>,
    pub new_s: Vec<T>,
    pub gate_s: [Vec<T>; 4],
    pub a_s: [Vec<T>; 3],
    /// The mixed input x~_t, the prediction; backward: the gradient on
    /// x~_{t+1} and the output gradient (D).
    pub x_mix: Vec<T>,
    pub y: Vec<T>,
    pub g_x: Vec<T>,
    pub g_out: Vec<T>,
}

impl<T: Float> Lane<T> {
    /// Buffers of the worker owning `rows` for `n` predicted steps of `b`
    /// sequences.
    pub(crate) fn new(
        kind: ModelKind,
        sizes: Sizes,
        rows: Range<usize>,
        n: usize,
        b: usize,
    ) -> Self {
        let (d, f, s) = (sizes.input * b, sizes.fast * b, sizes.slow * b);
        let m = rows.len() * b;
        let z = |len: usize| vec![T::zero(); len];
        let gru = kind == ModelKind::Mtgru;
        let if_gru = |len: usize| if gru { z(len) } else { Vec::new() };
        let if_rnn = |len: usize| if gru { Vec::new() } else { z(len) };
        Self {
            gate_f: std::array::from_fn(|_| if_gru(m * n)),
            a_f: std::array::from_fn(|i| if i == 0 { z(m * n) } else { if_gru(m * n) }),
            h_f: z(f),
            h_f_new: z(f),
            rh_f: if_gru(f),
            a_full: z(if gru { 3 * f } else { f }),
            u_f: if_rnn(m),
            pre_f: if_rnn(m),
            rec_f: z(m),
            cur_f: z(m),
            carry_f: if_rnn(m),
            grh_f: if_gru(m),
            new_f: if_gru(m),
            h_s: z(s),
            h_s_new: z(s),
            u_s: if_rnn(s),
            pre_s: if_rnn(s),
            rec_s: z(s),
            carry_s: if_rnn(s),
            grh_s: if_gru(s),
            new_s: if_gru(s),
            gate_s: std::array::from_fn(|_| if_gru(s)),
            a_s: std::array::from_fn(|i| if i == 0 { z(s) } else { if_gru(s) }),
            x_mix: z(d),
            y: z(d),
            g_x: z(d),
            g_out: z(d),
        }
    }
}

impl<T: Float> Lane<T> {
    /// Every buffer resized from `old` columns to `b` (each one's length is
    /// its columns times a fixed size; capacity is kept).
    pub(crate) fn refit(&mut self, old: usize, b: usize) {
        let Self {
            gate_f,
            a_f,
            h_f,
            h_f_new,
            rh_f,
            a_full,
            u_f,
            pre_f,
            rec_f,
            cur_f,
            carry_f,
            grh_f,
            new_f,
            h_s,
            h_s_new,
            u_s,
            pre_s,
            rec_s,
            carry_s,
            grh_s,
            new_s,
            gate_s,
            a_s,
            x_mix,
            y,
            g_x,
            g_out,
        } = self;
        let vecs = [
            h_f, h_f_new, rh_f, a_full, u_f, pre_f, rec_f, cur_f, carry_f, grh_f, new_f, h_s,
            h_s_new, u_s, pre_s, rec_s, carry_s, grh_s, new_s, x_mix, y, g_x, g_out,
        ];
        let arrays = gate_f
            .iter_mut()
            .chain(a_f.iter_mut())
            .chain(gate_s.iter_mut())
            .chain(a_s.iter_mut());
        for v in vecs.into_iter().chain(arrays) {
            let len = v.len() / old * b;
            v.resize(len, T::zero());
        }
    }

    /// The initial states h^f = 0 and h^s = tanh p, which the lead also
    /// writes into column 0.
    pub(crate) fn start(&mut self, p: &[T], out: &mut Option<FwdOut<'_, T>>) {
        self.h_f.fill(T::zero());
        for (h, &u) in self.h_s.iter_mut().zip(p) {
            *h = u.tanh();
        }
        if let Some(o) = out {
            o.start(&self.h_f, &self.h_s);
        }
    }
}
