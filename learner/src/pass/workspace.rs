//! The buffers a forward/backward pass reuses from step to step
//! ([`Workspace`]): every step's states and gradients, each worker's
//! `Lane`, and the team the workers meet on.

use super::exchange::{Meeting, row_range};
use super::{Fallback, FastWeights, Lane, Mode};
use crate::float::Float;
use crate::layout::Sizes;
use crate::masks::Masks;
use crate::params::ModelKind;
use crate::team::Team;

/// Preallocated buffers of one forward/backward pass: activations of all
/// steps (column `k` holds step `k - 1`; column 0 the initial state) and
/// the backward sweep's per-step gradients, so the time loops allocate
/// nothing, and the workers' own buffers (`Lane`). (Once per backward
/// pass, the weight-gradient job list is a few small vectors.)
#[derive(Debug, Clone)]
pub struct Workspace<T> {
    pub(crate) max_steps: usize,
    pub(crate) steps: usize,
    /// Sequences per pass, one column each (`Self::columns`); every buffer
    /// below holds each step's entries for every column.
    pub(crate) cols: usize,
    /// The most columns the buffers hold (`cols` is at most this).
    pub(crate) max_cols: usize,
    /// Each column's predicted steps in the last pass, its loss scale (2 /
    /// (steps x channels in the loss)) and its squared error.
    pub(crate) col_steps: Vec<usize>,
    pub(crate) col_scale: Vec<T>,
    pub(crate) se: Vec<T>,
    /// The slow start and dL/dp, `S x cols`.
    pub(crate) p: Vec<T>,
    pub(crate) dp: Vec<T>,
    /// Per step: mixed input (D), prediction (D), states (F, S).
    pub(crate) xt: Vec<T>,
    pub(crate) y: Vec<T>,
    pub(crate) hf: Vec<T>,
    pub(crate) hs: Vec<T>,
    /// MTGRU, per step: r * h^f (F) and the slow gates r, z, c, r * h^s.
    pub(crate) rh: Vec<T>,
    pub(crate) gs: [Vec<T>; 4],
    /// Per step: the slow pre-activation gradients (MTRNN: index 0) and
    /// the output gradient. (The fast ones are in the lanes.)
    pub(crate) as_: [Vec<T>; 3],
    pub(crate) gout: Vec<T>,
    /// One weight-gradient scratch per worker: the transposed gradient of a
    /// short-and-wide tensor (max(D, S) x F).
    pub(crate) scratch: Vec<Vec<T>>,
    /// The weights with a row per fast unit in aligned columns, W_yf^T and
    /// the slow gates' from_fast^T among them (their own rows are too few
    /// for fast dot products, so both passes multiply by the transposes),
    /// refreshed by each forward pass for the backward pass after it.
    pub(crate) weights: FastWeights<T>,
    /// One lane per worker; several meet through `meeting` on `team`.
    pub(crate) lanes: Vec<Lane<T>>,
    pub(crate) meeting: Option<Meeting<T>>,
    pub(crate) team: Team,
    /// With a team: its one-thread stand-in and when to use it.
    pub(crate) fallback: Option<Fallback<T>>,
    /// How the last forward pass ran.
    pub(crate) mode: Mode,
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
    /// `max_len` steps (predictions `max_len - 1`), on one thread.
    pub fn new(kind: ModelKind, sizes: Sizes, max_len: usize) -> Self {
        Self::columns(kind, sizes, max_len, 1)
    }

    /// Buffers for passes over blocks of up to `cols` sequences at once, as
    /// the columns of every state (one thread; the products of a step are
    /// then matrix products). `cols = 1` is [`Self::new`].
    pub fn columns(kind: ModelKind, sizes: Sizes, max_len: usize, cols: usize) -> Self {
        let n = max_len.saturating_sub(1);
        let b = cols.max(1);
        let (d, f, s) = (sizes.input * b, sizes.fast * b, sizes.slow * b);
        let z = |len: usize| vec![T::zero(); len];
        let gru = kind == ModelKind::Mtgru;
        let if_gru = |len: usize| if gru { z(len) } else { Vec::new() };
        Self {
            max_steps: n,
            steps: 0,
            cols: b,
            max_cols: b,
            col_steps: vec![0; b],
            col_scale: z(b),
            se: z(b),
            p: z(s),
            dp: z(s),
            xt: z(d * n),
            y: z(d * (n + 1)),
            hf: z(f * (n + 1)),
            hs: z(s * (n + 1)),
            rh: if_gru(f * n),
            gs: std::array::from_fn(|_| if_gru(s * n)),
            as_: std::array::from_fn(|i| if i == 0 { z(s * n) } else { if_gru(s * n) }),
            gout: z(d * n),
            scratch: vec![z(scratch_len(sizes))],
            weights: FastWeights::new(kind, sizes),
            lanes: vec![Lane::new(kind, sizes, 0..sizes.fast, n, b)],
            meeting: None,
            team: Team::solo(),
            fallback: None,
            mode: Mode::Solo,
            first_w: vec![T::one(); sizes.input],
            alpha_early: z(sizes.input),
            alpha_late: z(sizes.input),
            late_from: usize::MAX,
            loss_w: vec![T::one(); sizes.input],
            loss_channels: sizes.input,
        }
    }

    /// The same buffers, with the passes split over the workers of `team`
    /// by rows of the fast layer (at most one worker per 16 fast units; one
    /// worker: as [`Self::new`]). Results are one thread's bits: only rows
    /// pass between the workers, never partial sums.
    pub fn with_team(mut self, kind: ModelKind, sizes: Sizes, team: &Team) -> Self {
        let f = sizes.fast;
        let threads = team.threads().min(f.div_ceil(16)).max(1);
        // A block of several sequences runs on one thread: its products
        // are matrix products, and blocks, not rows, go to the threads.
        if threads == 1 || self.cols > 1 {
            return self;
        }
        let n = self.max_steps;
        self.lanes = (0..threads)
            .map(|k| Lane::new(kind, sizes, row_range(f, threads, k), n, 1))
            .collect();
        self.scratch = vec![vec![T::zero(); scratch_len(sizes)]; threads];
        // The largest meeting: the MTGRU's a_r, a_z, a_c.
        self.meeting = Some(Meeting::new(threads, 3 * f));
        self.team = team.clone();
        self.fallback = Some(Fallback::new(kind, sizes, n));
        self
    }

    /// Whether the passes of a team workspace run on the team (`Some(false)`),
    /// always on its one-thread stand-in (`Some(true)`), or (`None`, the
    /// default) on the stand-in only while the team's passes are slowed by
    /// another process (see `pass/fallback.rs`). The results are the same
    /// bits either way. No effect on a one-thread workspace.
    pub fn set_fallback(&mut self, fallback: Option<bool>) {
        if let Some(fb) = &mut self.fallback {
            fb.policy.forced = fallback.map(|on| if on { Mode::Stand } else { Mode::Team });
        }
    }

    /// Threads the passes run on.
    pub fn threads(&self) -> usize {
        self.lanes.len()
    }

    pub(crate) fn set_uniform(&mut self, alpha: T) {
        self.first_w.fill(T::one());
        self.alpha_early.fill(alpha);
        self.alpha_late.fill(alpha);
        self.late_from = usize::MAX;
        self.loss_w.fill(T::one());
        self.loss_channels = self.loss_w.len();
    }

    pub(crate) fn set_masks(&mut self, masks: &Masks) {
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
        let dim = self.first_w.len();
        self.y[t * dim + d]
    }

    /// Sets the columns of the next passes to `b` (1..=the most the buffers
    /// hold): the vectors a step works on are resized, within the capacity
    /// they were made with.
    pub(crate) fn set_cols(&mut self, b: usize) {
        debug_assert!((1..=self.max_cols).contains(&b));
        if b == self.cols {
            return;
        }
        let old = self.cols;
        for lane in &mut self.lanes {
            lane.refit(old, b);
        }
        for v in [&mut self.p, &mut self.dp, &mut self.se, &mut self.col_scale] {
            let len = v.len() / old * b;
            v.resize(len, T::zero());
        }
        self.col_steps.resize(b, 0);
        self.cols = b;
    }

    /// Each column's loss in the last forward pass (MSE over its steps and
    /// the channels in the loss); the first `b` of a block of `b`.
    pub fn losses(&self) -> impl Iterator<Item = T> + '_ {
        let lc = self.loss_channels;
        self.se
            .iter()
            .zip(&self.col_steps)
            .map(move |(&se, &n)| se / T::of_f64((n * lc) as f64))
    }

    /// Steps predicted by the last forward pass (T - 1).
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Cf activations of the last forward pass: `k = 0` is the initial state
    /// (0), `k = t + 1` the state after step t, which predicts frame t + 1;
    /// `k` up to [`Self::steps`].
    pub fn fast_state(&self, k: usize) -> &[T] {
        let f = self.lanes[0].h_f.len() / self.cols;
        self.hf.get(k * f..(k + 1) * f).unwrap_or(&[])
    }

    /// Cs activations, indexed as [`Self::fast_state`] (`k = 0`: tanh p).
    pub fn slow_state(&self, k: usize) -> &[T] {
        let s = self.p.len() / self.cols;
        self.hs.get(k * s..(k + 1) * s).unwrap_or(&[])
    }

    /// dL/dp of the last backward pass: the gradient with respect to the
    /// slow start (`u^s_{-1} = p` for the MTRNN, `h^s_{-1} = tanh p` for both).
    pub fn slow_start_grad(&self) -> &[T] {
        &self.dp
    }

    /// [`Self::slow_start_grad`] of column `j` of a block (`S` entries).
    pub fn slow_start_grad_of(&self, j: usize) -> &[T] {
        let s = self.dp.len() / self.cols;
        &self.dp[j * s..(j + 1) * s]
    }
}

/// One weight-gradient scratch: the transposed gradient of a short-and-wide
/// tensor, `max(D, S) x max(F, D, S)`.
fn scratch_len(sizes: Sizes) -> usize {
    let (d, f, s) = (sizes.input, sizes.fast, sizes.slow);
    d.max(s) * f.max(d).max(s)
}
