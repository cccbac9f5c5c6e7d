//! The forward and backward passes of both models, each written once over
//! a range of fast-layer rows (`exchange::Exchange`): one thread is the
//! range `0..F` (`Solo`), several threads split the rows of one sequence
//! and meet through a `Meeting` on the workspace's [`Team`].
//!
//! - `common.rs`: input mixing, leak, output layer, its gradient, the error;
//! - `mtrnn.rs`, `mtgru.rs`: the equations of MODEL.md, per worker;
//! - `exchange.rs`: how the workers' rows meet;
//! - `api.rs`: the passes as `Network` methods, with their checks;
//! - `block.rs`: many sequences as the columns of one pass ([`Block`]),
//!   whose products are GEMMs; the equations are the same code;
//! - `workspace.rs`: the buffers a pass reuses ([`Workspace`]);
//! - `fallback.rs`: one thread in for the team while another process holds
//!   a core;
//! - `lane.rs`: each worker's buffers; `io.rs`: what the workers read and
//!   what the lead writes into the workspace; `weights.rs`: the weights
//!   with a row per fast unit, copied into 64-byte-aligned columns;
//! - here: the dispatch onto the team, and the weight-gradient jobs after
//!   a backward sweep.
//!
//! Why rows: the Case 2 MTGRU's fast weights are 2.7 MB and a core here has
//! 2 MB of L2; split, each core streams only its rows and keeps them in its
//! own cache.

mod api;
pub mod block;
pub(crate) mod common;
pub(crate) mod exchange;
mod fallback;
mod io;
mod lane;
mod mtgru;
mod mtrnn;
mod weights;
pub mod workspace;

pub use block::Block;
pub use workspace::Workspace;

use std::sync::{Mutex, PoisonError};

use crate::float::Float;
use crate::network::Network;
use crate::params::ModelKind;
use crate::team::Team;
use common::mix_of;
pub(crate) use common::pre_rows;
use exchange::{Exchange, Meeting, Solo};
pub(crate) use fallback::{Fallback, Mode};
pub(crate) use io::{BwdOut, Dims, FwdOut, Inputs};
pub(crate) use lane::Lane;
pub(crate) use weights::FastWeights;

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
    type Result = ();
    fn run<E: Exchange<T>>(&self, lane: &mut Lane<T>, ex: &mut E, out: Option<FwdOut<'o, T>>) {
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
    let meet = match (mode, meeting, fallback) {
        (Mode::Team, Some(meet), _) => meet,
        (Mode::Stand, _, Some(fb)) => {
            return work.run(&mut fb.lane, &mut Solo { rows: fast }, Some(out));
        }
        _ => return work.run(&mut lanes[0], &mut Solo { rows: fast }, Some(out)),
    };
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

/// Forward pass over `x` (`D x b` per step for `n + 1` steps, column-major,
/// `b` = the workspace's columns, whose predicted steps are in
/// `ws.col_steps`); each column's squared error goes to `ws.se`. The
/// states stay in the workspace for [`backward`].
pub(crate) fn forward<T: Float>(net: &Network<T>, ws: &mut Workspace<T>, x: &[T], n: usize) {
    let mix = mix_of!(ws);
    ws.se.fill(T::zero());
    let Workspace {
        cols,
        col_steps,
        se,
        p,
        xt,
        y,
        hf,
        hs,
        rh,
        gs,
        weights,
        lanes,
        meeting,
        team,
        fallback,
        mode,
        ..
    } = ws;
    // A team workspace always has its fallback (`Workspace::with_team`).
    *mode = fallback
        .as_mut()
        .map_or(Mode::Solo, |fb| fb.policy.choose());
    let work = Forward(Inputs {
        net,
        dims: Dims::of(net, *cols),
        x,
        mix: &mix,
        n,
        steps: col_steps,
        p,
        w: weights,
        y: &[],
        hf: &[],
        hs: &[],
        gs: &[],
        scale: &[],
    });
    let out = FwdOut {
        xt,
        y,
        hf,
        hs,
        rh,
        gs,
        se,
    };
    let fast = net.spec().sizes.fast;
    let started = std::time::Instant::now();
    let workers = Workers {
        lanes,
        meeting: meeting.as_ref(),
        team,
        fallback: fallback.as_mut(),
    };
    run_pass(*mode, workers, fast, out, &work);
    if let Some(fb) = fallback {
        fb.policy.record(*mode, started.elapsed().as_secs_f64());
    }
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
    let lc = ws.loss_channels;
    for (sc, &steps) in ws.col_scale.iter_mut().zip(&ws.col_steps) {
        *sc = T::of_f64(2.0 / (steps * lc) as f64);
    }
    let mix = mix_of!(ws);
    let Workspace {
        cols,
        col_steps,
        col_scale,
        dp,
        xt,
        y,
        hf,
        hs,
        rh,
        gs,
        as_,
        gout,
        weights,
        lanes,
        meeting,
        team,
        scratch,
        fallback,
        mode,
        ..
    } = ws;
    let mode = *mode;
    let b = *cols;
    let work = Backward(Inputs {
        net,
        dims: Dims::of(net, b),
        x,
        mix: &mix,
        n,
        steps: col_steps,
        p: &[],
        w: weights,
        y,
        hf,
        hs,
        gs,
        scale: col_scale,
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
        b,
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
    crate::grads::run(net, grad, jobs, (n * b, b > 1), scratch, team);
}

/// What the weight gradients are one GEMM over time of, after a backward
/// sweep: the per-step pre-activation gradients and the forward pass's
/// states (`dW = A H_prev^T`).
pub(crate) struct Sweep<'a, T> {
    /// The block's columns: each buffer holds `b` columns per step, so a
    /// GEMM over `n b` columns sums over steps and sequences at once.
    pub b: usize,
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
