//! A network's settings and flat parameters ([`Network`]), and the buffers a
//! forward/backward pass reuses from step to step ([`Workspace`]).

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::float::Float;
use crate::kernels::transpose_into;
use crate::layout::{Layout, Sizes};
use crate::masks::{Masks, SlowStart};
use crate::par::Par;
use crate::params::ModelKind;
use crate::{mtgru_par, mtrnn_par};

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
    layout: Layout,
    params: Vec<T>,
}

impl<T: Float> Network<T> {
    /// All parameters 0.
    pub fn zeros(spec: NetSpec) -> Self {
        let layout = Layout::new(spec.kind, spec.sizes);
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
        let layout = Layout::new(spec.kind, spec.sizes);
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
    pub fn layout(&self) -> &Layout {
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

    /// Buffers for sequences of up to `max_steps` steps.
    pub fn workspace(&self, max_steps: usize) -> Workspace<T> {
        Workspace::new(self.spec.kind, self.spec.sizes, max_steps)
    }

    /// Buffers for sequences of up to `max_steps` steps whose passes run on
    /// `threads` threads ([`Workspace::with_threads`]).
    pub fn workspace_threads(&self, max_steps: usize, threads: usize) -> Workspace<T> {
        Workspace::new(self.spec.kind, self.spec.sizes, max_steps).with_threads(
            self.spec.kind,
            self.spec.sizes,
            threads,
        )
    }

    fn check_input(&self, ws: &Workspace<T>, x: &DMatrix<T>, row: Option<usize>) -> Result<()> {
        let s = self.spec.sizes;
        if x.nrows() != s.input {
            return Err(Error::Mismatch {
                what: "channels",
                model: s.input.to_string(),
                data: x.nrows().to_string(),
            });
        }
        if x.ncols() < 2 || x.ncols() > ws.max_steps + 1 {
            return Err(Error::Mismatch {
                what: "sequence length (steps; workspace limit)",
                model: format!("2..={}", ws.max_steps + 1),
                data: x.ncols().to_string(),
            });
        }
        if let Some(r) = row
            && r >= s.sequences
        {
            return Err(Error::Mismatch {
                what: "slow_init row",
                model: format!("{} rows", s.sequences),
                data: r.to_string(),
            });
        }
        Ok(())
    }

    /// Forward pass over `x` (`D x T`, model units, one column per step) from
    /// `slow_init` row `row` (`None`: p = 0) at mixing ratio `alpha`. Returns
    /// the loss (MSE over steps 1..T-1); the states stay in `ws` for
    /// [`Self::backward`] and [`Workspace::prediction`].
    pub fn forward(
        &self,
        ws: &mut Workspace<T>,
        x: &DMatrix<T>,
        row: Option<usize>,
        alpha: T,
    ) -> Result<T> {
        self.check_input(ws, x, row)?;
        let start = row.map_or(SlowStart::Zero, SlowStart::Row);
        self.gather_slow_init(ws, start);
        ws.set_uniform(alpha);
        Ok(self.run_forward(ws, x))
    }

    /// Forward pass with per-channel feedback and loss ([`Masks`]) from any
    /// slow start. The loss is the MSE over the channels in the loss only.
    pub fn forward_masked(
        &self,
        ws: &mut Workspace<T>,
        x: &DMatrix<T>,
        start: SlowStart<'_, T>,
        masks: &Masks,
    ) -> Result<T> {
        let row = match start {
            SlowStart::Row(r) => Some(r),
            _ => None,
        };
        self.check_input(ws, x, row)?;
        masks.check(self.spec.sizes.input)?;
        if let SlowStart::State(p) = start
            && p.len() != self.spec.sizes.slow
        {
            return Err(Error::Mismatch {
                what: "slow state length",
                model: self.spec.sizes.slow.to_string(),
                data: p.len().to_string(),
            });
        }
        self.gather_slow_init(ws, start);
        ws.set_masks(masks);
        Ok(self.run_forward(ws, x))
    }

    fn run_forward(&self, ws: &mut Workspace<T>, x: &DMatrix<T>) -> T {
        let n = x.ncols() - 1;
        ws.steps = n;
        // W_yf (D x F) and the slow layer's from_fast (S x F) have too few
        // rows for the matrix-vector tiles: both passes multiply by their
        // transposes instead, as dot products of length F (measured at Case
        // 2: the D x F and S x F products had cost as much as the fast
        // layer's share of a thread). The backward pass reuses them.
        let s = self.spec.sizes;
        let (output, slow_from_fast): (usize, &[usize]) = match self.spec.kind {
            ModelKind::Mtrnn => (
                crate::layout::mtrnn_ix::OUTPUT_FROM_FAST,
                &[crate::layout::mtrnn_ix::SLOW_FROM_FAST],
            ),
            ModelKind::Mtgru => (
                crate::layout::mtgru_ix::OUTPUT_FROM_FAST,
                &[
                    crate::layout::mtgru_ix::slow_from_fast(0),
                    crate::layout::mtgru_ix::slow_from_fast(1),
                    crate::layout::mtgru_ix::slow_from_fast(2),
                ],
            ),
        };
        transpose_into(&mut ws.wt_out, self.tensor(output), s.input);
        for (wt, &i) in ws.wt_sf.iter_mut().zip(slow_from_fast) {
            transpose_into(wt, self.tensor(i), s.slow);
        }
        match self.spec.kind {
            ModelKind::Mtrnn => mtrnn_par::forward(self, ws, x.as_slice(), n),
            ModelKind::Mtgru => mtgru_par::forward(self, ws, x.as_slice(), n),
        }
    }

    /// Backward pass after [`Self::forward`] with the same `x`, `row` and
    /// `alpha`: adds the loss gradient to `grad` (layout order). The
    /// `slow_init` row gets its gradient only when `learn_slow_init`.
    pub fn backward(
        &self,
        ws: &mut Workspace<T>,
        x: &DMatrix<T>,
        row: Option<usize>,
        alpha: T,
        learn_slow_init: bool,
        grad: &mut [T],
    ) -> Result<()> {
        self.check_input(ws, x, row)?;
        debug_assert!(ws.alpha_early.iter().all(|&a| a == alpha));
        self.backward_masked(ws, x, Some(&mut *grad))?;
        if let (true, Some(r)) = (learn_slow_init, row) {
            let si = &self.layout.tensors[self.layout.tensors.len() - 1];
            let rows = si.rows;
            for (k, &g) in ws.dp.iter().enumerate() {
                grad[si.offset + k * rows + r] += g;
            }
        }
        Ok(())
    }

    /// Backward pass after [`Self::forward_masked`] (or [`Self::forward`])
    /// with the same `x`, under the masks of that pass. Adds the weight
    /// gradient to `grad` when given (the `slow_init` tensor is left alone);
    /// the gradient with respect to the slow start p is always computed and
    /// read with [`Workspace::slow_start_grad`]. Recognition passes `None`:
    /// weights frozen, only p is fitted, and the weight GEMMs are skipped.
    pub fn backward_masked(
        &self,
        ws: &mut Workspace<T>,
        x: &DMatrix<T>,
        grad: Option<&mut [T]>,
    ) -> Result<()> {
        self.check_input(ws, x, None)?;
        let glen = grad.as_ref().map_or(self.layout.len, |g| g.len());
        if glen != self.layout.len || ws.steps + 1 != x.ncols() {
            return Err(Error::Mismatch {
                what: "gradient length / steps of the last forward pass",
                model: format!("{} / {}", self.layout.len, ws.steps + 1),
                data: format!("{} / {}", glen, x.ncols()),
            });
        }
        let n = ws.steps;
        match self.spec.kind {
            ModelKind::Mtrnn => mtrnn_par::backward(self, ws, x.as_slice(), n, grad),
            ModelKind::Mtgru => mtgru_par::backward(self, ws, x.as_slice(), n, grad),
        }
        Ok(())
    }

    /// Component `k` of the learned slow initial state of training sequence
    /// `row` (`slow_init` is column-major `sequences x S`).
    pub fn slow_init_at(&self, row: usize, k: usize) -> T {
        let si = &self.layout.tensors[self.layout.tensors.len() - 1];
        self.params[si.offset + k * si.rows + row]
    }

    /// Copies the slow start (a `slow_init` row, column-major `sequences x S`,
    /// a given state, or 0) into `ws.p`.
    fn gather_slow_init(&self, ws: &mut Workspace<T>, start: SlowStart<'_, T>) {
        for (k, p) in ws.p.iter_mut().enumerate() {
            *p = match start {
                SlowStart::Row(r) => self.slow_init_at(r, k),
                SlowStart::State(v) => v.get(k).copied().unwrap_or_else(T::zero),
                SlowStart::Zero => T::zero(),
            };
        }
    }
}

/// Preallocated buffers of one forward/backward pass: activations of all
/// steps (column `k` holds step `k - 1`; column 0 the initial state) and
/// the backward sweep's per-step gradients, so the time loops allocate
/// nothing. (Once per backward pass, the weight-gradient job list is a few
/// small vectors, and a threaded pass spawns its threads.)
#[derive(Debug, Clone)]
pub struct Workspace<T> {
    pub(crate) max_steps: usize,
    pub(crate) steps: usize,
    pub(crate) p: Vec<T>,
    pub(crate) dp: Vec<T>,
    pub(crate) xt: Vec<T>,
    pub(crate) y: Vec<T>,
    pub(crate) hf: Vec<T>,
    pub(crate) hs: Vec<T>,
    pub(crate) uf: Vec<T>,
    pub(crate) us: Vec<T>,
    // MTGRU gates (forward): reset, update, candidate, reset * h.
    pub(crate) gf: [Vec<T>; 4],
    pub(crate) gs: [Vec<T>; 4],
    // Gradients w.r.t. pre-activations; MTRNN uses index 0 only.
    pub(crate) af: [Vec<T>; 3],
    pub(crate) as_: [Vec<T>; 3],
    pub(crate) gout: Vec<T>,
    pub(crate) vf: [Vec<T>; 4],
    pub(crate) vs: [Vec<T>; 4],
    pub(crate) vd: Vec<T>,
    // Transposed weight gradient of a short-and-wide tensor (max(D, S) x F).
    pub(crate) scratch: Vec<T>,
    // W_yf^T (F x D) and the slow gates' from_fast^T (F x S; MTRNN: [0]),
    // refreshed by each backward pass: their rows are too few for fast
    // dot products, so the backward sweep multiplies by the transposes.
    pub(crate) wt_out: Vec<T>,
    pub(crate) wt_sf: [Vec<T>; 3],
    // Several threads on one sequence (`par.rs`); None: one thread.
    pub(crate) par: Option<Par<T>>,
    // Per-channel masks of the last forward pass (see `masks.rs`): input
    // weight at step 0, ratio before / from `late_from`, loss weight.
    pub(crate) first_w: Vec<T>,
    pub(crate) alpha_early: Vec<T>,
    pub(crate) alpha_late: Vec<T>,
    pub(crate) late_from: usize,
    pub(crate) loss_w: Vec<T>,
    pub(crate) loss_channels: usize,
}

impl<T: Float> Workspace<T> {
    /// Buffers for a `kind` network with `sizes` and sequences of up to
    /// `max_len` steps (predictions `max_len - 1`).
    pub fn new(kind: ModelKind, sizes: Sizes, max_len: usize) -> Self {
        let n = max_len.saturating_sub(1);
        let (d, f, s) = (sizes.input, sizes.fast, sizes.slow);
        let z = |len: usize| vec![T::zero(); len];
        let gru = kind == ModelKind::Mtgru;
        let if_gru = |len: usize| if gru { z(len) } else { Vec::new() };
        let if_rnn = |len: usize| if gru { Vec::new() } else { z(len) };
        Self {
            max_steps: n,
            steps: 0,
            p: z(s),
            dp: z(s),
            xt: z(d * n),
            y: z(d * (n + 1)),
            hf: z(f * (n + 1)),
            hs: z(s * (n + 1)),
            uf: if_rnn(f * (n + 1)),
            us: if_rnn(s * (n + 1)),
            gf: std::array::from_fn(|_| if_gru(f * n)),
            gs: std::array::from_fn(|_| if_gru(s * n)),
            af: std::array::from_fn(|i| if i == 0 { z(f * n) } else { if_gru(f * n) }),
            as_: std::array::from_fn(|i| if i == 0 { z(s * n) } else { if_gru(s * n) }),
            gout: z(d * n),
            vf: std::array::from_fn(|_| z(f)),
            vs: std::array::from_fn(|_| z(s)),
            vd: z(d),
            scratch: z(d.max(s) * f.max(d).max(s)),
            par: None,
            wt_out: z(f * d),
            wt_sf: std::array::from_fn(|i| if i == 0 { z(f * s) } else { if_gru(f * s) }),
            first_w: vec![T::one(); d],
            alpha_early: z(d),
            alpha_late: z(d),
            late_from: usize::MAX,
            loss_w: vec![T::one(); d],
            loss_channels: d,
        }
    }

    /// The same buffers, with the passes split over `threads` threads by
    /// rows of the fast layer (one thread: as [`Self::new`]; at most one
    /// thread per 16 fast units). Worth it where the fast layer is wide
    /// (Case 2: F = 450); results differ from one thread's by float
    /// rounding only.
    pub fn with_threads(mut self, kind: ModelKind, sizes: Sizes, threads: usize) -> Self {
        let threads = threads.min(sizes.fast.div_ceil(16));
        self.par = (threads > 1).then(|| Par::new(kind, threads, sizes, self.max_steps));
        self
    }

    /// Threads the passes run on.
    pub fn threads(&self) -> usize {
        self.par.as_ref().map_or(1, |p| p.threads)
    }

    fn set_uniform(&mut self, alpha: T) {
        self.first_w.fill(T::one());
        self.alpha_early.fill(alpha);
        self.alpha_late.fill(alpha);
        self.late_from = usize::MAX;
        self.loss_w.fill(T::one());
        self.loss_channels = self.loss_w.len();
    }

    fn set_masks(&mut self, masks: &Masks) {
        for c in 0..self.loss_w.len() {
            let (first, early, late, loss) = masks.factors(c);
            self.first_w[c] = T::of_f64(first);
            self.alpha_early[c] = T::of_f64(early);
            self.alpha_late[c] = T::of_f64(late);
            self.loss_w[c] = T::of_f64(loss);
        }
        self.late_from = masks.closed_from.unwrap_or(usize::MAX);
        self.loss_channels = masks.feed.iter().filter(|f| f.in_loss()).count();
    }

    /// Prediction of step `t` (1..T-1) for channel `d` from the last forward pass.
    pub fn prediction(&self, t: usize, d: usize) -> T {
        let dim = self.vd.len();
        self.y[t * dim + d]
    }

    /// Steps predicted by the last forward pass (T - 1).
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Cf activations of the last forward pass: `k = 0` is the initial state
    /// (0), `k = t + 1` the state after step t, which predicts frame t + 1;
    /// `k` up to [`Self::steps`].
    pub fn fast_state(&self, k: usize) -> &[T] {
        let f = self.vf[0].len();
        self.hf.get(k * f..(k + 1) * f).unwrap_or(&[])
    }

    /// Cs activations, indexed as [`Self::fast_state`] (`k = 0`: tanh p).
    pub fn slow_state(&self, k: usize) -> &[T] {
        let s = self.vs[0].len();
        self.hs.get(k * s..(k + 1) * s).unwrap_or(&[])
    }

    /// dL/dp of the last backward pass: the gradient with respect to the
    /// slow start (`u^s_{-1} = p` for the MTRNN, `h^s_{-1} = tanh p` for both).
    pub fn slow_start_grad(&self) -> &[T] {
        &self.dp
    }
}
