//! The forward and backward passes of both models, each written once over
//! a range of fast-layer rows (`exchange::Exchange`): one thread is the
//! range `0..F` (`Solo`), several threads split the rows of one sequence
//! and meet through a `Meeting` on the workspace's [`Team`].
//!
//! - `common.rs`: input mixing, leak, output layer, its gradient, the error;
//! - `mtrnn.rs`, `mtgru.rs`: the equations of MODEL.md, per worker;
//! - `exchange.rs`: how the workers' rows meet;
//! - `api.rs`: the passes as `Network` methods, with their checks;
//! - `workspace.rs`: the buffers a pass reuses ([`Workspace`]);
//! - `fallback.rs`: one thread in for the team while another process holds
//!   a core;
//! - here: each worker's buffers (`Lane`), what the lead worker writes
//!   into the workspace, and the dispatch onto the team.
//!
//! Why rows: the Case 2 MTGRU's fast weights are 2.7 MB and a core here has
//! 2 MB of L2; split, each core streams only its rows and keeps them in its
//! own cache.

mod api;
pub(crate) mod common;
pub(crate) mod exchange;
mod fallback;
mod mtgru;
mod mtrnn;
pub mod workspace;

pub use workspace::Workspace;

use std::ops::Range;
use std::sync::{Mutex, PoisonError};

use crate::float::Float;
use crate::kernels::col_mut;
use crate::layout::Sizes;
use crate::network::Network;
use crate::params::ModelKind;
use crate::team::Team;
use common::{Mix, leak, mix_of};
use exchange::{Exchange, Meeting, Solo};
pub(crate) use fallback::{Fallback, Mode};

/// One worker's buffers: its rows of the fast layer's per-step gates and
/// gradients, and the vectors it works on.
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
    /// Buffers of the worker owning `rows` for `n` predicted steps.
    pub(crate) fn new(kind: ModelKind, sizes: Sizes, rows: Range<usize>, n: usize) -> Self {
        let (d, f, s) = (sizes.input, sizes.fast, sizes.slow);
        let m = rows.len();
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

    fn of(net: &Network<T>) -> Self {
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

impl<T: Float> Lane<T> {
    /// The initial states h^f = 0 and h^s = tanh p, which the lead also
    /// writes into column 0.
    fn start(&mut self, p: &[T], out: &mut Option<FwdOut<'_, T>>) {
        self.h_f.fill(T::zero());
        for (h, &u) in self.h_s.iter_mut().zip(p) {
            *h = u.tanh();
        }
        if let Some(o) = out {
            o.start(&self.h_f, &self.h_s);
        }
    }
}

/// `out = bias + sum of W v` over `terms` in order, for the rows `r0..r0 +
/// out.len()` of column-major weights with `ld` rows: one worker's rows of
/// a fast-layer pre-activation.
#[inline]
pub(crate) fn pre_rows<T: Float>(
    out: &mut [T],
    bias: &[T],
    terms: [(&[T], &[T]); 3],
    ld: usize,
    r0: usize,
) {
    out.copy_from_slice(&bias[r0..r0 + out.len()]);
    for (w, v) in terms {
        crate::kernels::gemv_rows(out, w, ld, r0, v);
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
    /// W_yf^T (F x D) and the slow gates' from_fast^T (F x S; MTRNN: [0]).
    pub wt_out: &'a [T],
    pub wt_sf: &'a [Vec<T>; 3],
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
        crate::kernels::gemv_rows(cur_f, self.wt_out, self.dims.f, r0, g_out);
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

/// A pass as one worker runs it, whichever [`Exchange`] it meets through.
trait Work<T: Float, O>: Sync {
    type Result: Send;
    fn run<E: Exchange<T>>(&self, lane: &mut Lane<T>, ex: &mut E, out: Option<O>) -> Self::Result;
}

/// One worker of a pass: its lane, its side of the meetings, and (the lead
/// only) what it writes into the workspace: [`FwdOut`] or [`BwdOut`].
pub(crate) struct Worker<'a, T, E, O: Pass> {
    pub inp: &'a Inputs<'a, T>,
    pub lane: &'a mut Lane<T>,
    pub ex: &'a mut E,
    pub out: Option<O::Out<'a, T>>,
}

impl<'a, T, E, O: Pass> Worker<'a, T, E, O> {
    /// (inputs, lane, exchange, the lead's outputs).
    #[allow(clippy::type_complexity)]
    pub fn parts(
        self,
    ) -> (
        &'a Inputs<'a, T>,
        &'a mut Lane<T>,
        &'a mut E,
        Option<O::Out<'a, T>>,
    ) {
        (self.inp, self.lane, self.ex, self.out)
    }
}

/// The direction of a pass, naming what its lead writes.
pub(crate) trait Pass {
    type Out<'a, T: 'a>;
}

/// The forward pass.
pub(crate) struct Fwd;
/// The backward pass.
pub(crate) struct Bwd;

impl Pass for Fwd {
    type Out<'a, T: 'a> = FwdOut<'a, T>;
}
impl Pass for Bwd {
    type Out<'a, T: 'a> = BwdOut<'a, T>;
}

struct Forward<'a, T>(Inputs<'a, T>);
struct Backward<'a, T>(Inputs<'a, T>);

impl<'o, T: Float> Work<T, FwdOut<'o, T>> for Forward<'_, T> {
    type Result = T;
    fn run<E: Exchange<T>>(&self, lane: &mut Lane<T>, ex: &mut E, out: Option<FwdOut<'o, T>>) -> T {
        let inp = &self.0;
        let w = Worker::<T, E, Fwd> { inp, lane, ex, out };
        match self.0.net.spec().kind {
            ModelKind::Mtrnn => mtrnn::forward(w),
            ModelKind::Mtgru => mtgru::forward(w),
        }
    }
}

impl<'o, T: Float> Work<T, BwdOut<'o, T>> for Backward<'_, T> {
    type Result = ();
    fn run<E: Exchange<T>>(&self, lane: &mut Lane<T>, ex: &mut E, out: Option<BwdOut<'o, T>>) {
        let inp = &self.0;
        let w = Worker::<T, E, Bwd> { inp, lane, ex, out };
        match self.0.net.spec().kind {
            ModelKind::Mtrnn => mtrnn::backward(w),
            ModelKind::Mtgru => mtgru::backward(w),
        }
    }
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

/// Runs `work` in `mode`: on the one lane ([`Solo`], in place), on every
/// worker of `team` (worker 0 leading), or on the team's one-thread
/// stand-in; returns the lead's result.
fn run_pass<T: Float, O: Send, W: Work<T, O>>(
    mode: Mode,
    workers: Workers<'_, T>,
    fast: usize,
    out: O,
    work: &W,
) -> W::Result {
    let Workers {
        lanes,
        meeting,
        team,
        fallback,
    } = workers;
    let (meet, fb) = match (mode, meeting, fallback) {
        (Mode::Team, Some(meet), _) => (meet, None),
        (Mode::Stand, Some(meet), Some(fb)) => (meet, Some(fb)),
        _ => return work.run(&mut lanes[0], &mut Solo { rows: fast }, Some(out)),
    };
    if let Some(fb) = fb {
        return work.run(&mut fb.lane, &mut Solo { rows: fast }, Some(out));
    }
    let lanes: Vec<Mutex<&mut Lane<T>>> = lanes.iter_mut().map(Mutex::new).collect();
    let out = Mutex::new(Some(out));
    let mut results = team.broadcast(|k| {
        let lane = lanes.get(k)?;
        let mut lane = lane.lock().unwrap_or_else(PoisonError::into_inner);
        let lead = if k == 0 {
            out.lock().unwrap_or_else(PoisonError::into_inner).take()
        } else {
            None
        };
        Some(work.run(&mut lane, &mut meet.crew(k, fast), lead))
    });
    match results.swap_remove(0) {
        Some(r) => r,
        // Worker 0 always has a lane (a meeting has at least one).
        None => unreachable!("worker 0 has no lane"),
    }
}

/// The workers a workspace holds: their lanes, how they meet, their team
/// and the team's stand-in.
struct Workers<'a, T> {
    lanes: &'a mut [Lane<T>],
    meeting: Option<&'a Meeting<T>>,
    team: &'a Team,
    fallback: Option<&'a mut Fallback<T>>,
}

/// Forward pass over `x` (`D x (n + 1)`, column-major); returns the loss.
/// The states stay in the workspace for [`backward`].
pub(crate) fn forward<T: Float>(net: &Network<T>, ws: &mut Workspace<T>, x: &[T], n: usize) -> T {
    let loss_channels = ws.loss_channels;
    let mix = mix_of!(ws);
    let Workspace {
        p,
        xt,
        y,
        hf,
        hs,
        rh,
        gs,
        wt_out,
        wt_sf,
        lanes,
        meeting,
        team,
        fallback,
        mode,
        ..
    } = ws;
    *mode = match (meeting.as_ref(), fallback.as_mut()) {
        (Some(_), Some(fb)) => fb.policy.choose(),
        (Some(_), None) => Mode::Team,
        _ => Mode::Solo,
    };
    let work = Forward(Inputs {
        net,
        dims: Dims::of(net),
        x,
        mix: &mix,
        n,
        p,
        wt_out,
        wt_sf,
        y: &[],
        hf: &[],
        hs: &[],
        gs: &[],
        scale: T::zero(),
    });
    let out = FwdOut {
        xt,
        y,
        hf,
        hs,
        rh,
        gs,
    };
    let fast = net.spec().sizes.fast;
    let started = std::time::Instant::now();
    let workers = Workers {
        lanes,
        meeting: meeting.as_ref(),
        team,
        fallback: fallback.as_mut(),
    };
    let se = run_pass(*mode, workers, fast, out, &work);
    if let Some(fb) = fallback {
        fb.policy.record(*mode, started.elapsed().as_secs_f64());
    }
    se / T::of_f64((n * loss_channels) as f64)
}

/// Backward pass after [`forward`] with the same `x`: dL/dp into the
/// workspace, and the weight gradient added to `grad` when given.
pub(crate) fn backward<T: Float>(
    net: &Network<T>,
    ws: &mut Workspace<T>,
    x: &[T],
    n: usize,
    grad: Option<&mut [T]>,
) {
    let scale = T::of_f64(2.0 / (n * ws.loss_channels) as f64);
    let mix = mix_of!(ws);
    let Workspace {
        dp,
        xt,
        y,
        hf,
        hs,
        rh,
        gs,
        as_,
        gout,
        wt_out,
        wt_sf,
        lanes,
        meeting,
        team,
        scratch,
        fallback,
        mode,
        ..
    } = ws;
    let mode = *mode;
    let work = Backward(Inputs {
        net,
        dims: Dims::of(net),
        x,
        mix: &mix,
        n,
        p: &[],
        wt_out,
        wt_sf,
        y,
        hf,
        hs,
        gs,
        scale,
    });
    let out = BwdOut {
        gout: &mut *gout,
        a_s: &mut *as_,
        dp,
    };
    let fast = net.spec().sizes.fast;
    let workers = Workers {
        lanes,
        meeting: meeting.as_ref(),
        team,
        fallback: fallback.as_mut(),
    };
    run_pass(mode, workers, fast, out, &work);
    // Recognition freezes the weights: no weight gradients at all.
    let Some(grad) = grad else {
        return;
    };
    // The weight GEMMs read every row of the fast gradients: one lane's
    // buffers are whole already; a team's are gathered into its stand-in's
    // lane, which is idle while the team runs.
    let solo = Team::solo();
    let (a_f, team): (&[Vec<T>; 3], &Team) = match fallback {
        Some(fb) if mode == Mode::Stand => {
            // The stand-in ran on one thread: so do its weight gradients.
            (&fb.lane.a_f, &solo)
        }
        Some(fb) => {
            for (g, a) in fb.lane.a_f.iter_mut().enumerate() {
                if !a.is_empty() {
                    gather_rows(lanes, g, a, fast, n);
                }
            }
            (&fb.lane.a_f, team)
        }
        None => (&lanes[0].a_f, team),
    };
    let sweep = Sweep {
        a_f,
        a_s: as_,
        rh_f: rh,
        gs,
        hf,
        hs,
        xt,
        gout,
    };
    let jobs = match net.spec().kind {
        ModelKind::Mtrnn => mtrnn::weight_jobs(net.spec().sizes, &sweep),
        ModelKind::Mtgru => mtgru::weight_jobs(net.spec().sizes, &sweep),
    };
    crate::grads::run(net, grad, jobs, n, scratch, team);
}

/// What the weight gradients are one GEMM over time of, after a backward
/// sweep: the per-step pre-activation gradients and the forward pass's
/// states (`dW = A H_prev^T`).
pub(crate) struct Sweep<'a, T> {
    pub a_f: &'a [Vec<T>; 3],
    pub a_s: &'a [Vec<T>; 3],
    /// MTGRU: r * h^f and the slow gates (r * h^s at index 3).
    pub rh_f: &'a [T],
    pub gs: &'a [Vec<T>; 4],
    pub hf: &'a [T],
    pub hs: &'a [T],
    pub xt: &'a [T],
    pub gout: &'a [T],
}

/// Every lane's rows of its gradients `a_f[g]` (`rows x n` each) into `out`
/// (`f x n`).
fn gather_rows<T: Float>(lanes: &[Lane<T>], g: usize, out: &mut [T], f: usize, n: usize) {
    let threads = lanes.len();
    for (k, lane) in lanes.iter().enumerate() {
        let r = exchange::row_range(f, threads, k);
        let m = r.len();
        for t in 0..n {
            out[t * f + r.start..t * f + r.end].copy_from_slice(&lane.a_f[g][t * m..(t + 1) * m]);
        }
    }
}
