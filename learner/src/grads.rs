//! The weight gradients after a backward sweep, as a list of independent
//! jobs (one GEMM `dW += A B^T` over all steps, or one bias sum, per
//! tensor), run on one thread or shared among several. Every tensor is its
//! own slice of the gradient and belongs to one job, so the split changes
//! nothing in the result. Why: at Case 2 the MTGRU's weight GEMMs are 68M
//! multiply-adds, about 2 ms on one core, left serial after the two-thread
//! sweep.

use crate::float::Float;
use crate::kernels::{add_col_sums, grad_gemm, grad_gemm_block, grad_gemm_cols};
use crate::network::Network;
use crate::team::Team;

use std::sync::{Mutex, PoisonError};

/// `dW (rows x cols) += A B^T` over `n` steps (`A`: rows x n, `B`: cols x
/// n), or `db += row sums of A` when `b` is `None`.
pub(crate) struct GradJob<'a, T> {
    pub tensor: usize,
    pub rows: usize,
    pub cols: usize,
    pub a: &'a [T],
    pub b: Option<&'a [T]>,
}

impl<'a, T> GradJob<'a, T> {
    pub(crate) fn new(
        tensor: usize,
        rows: usize,
        cols: usize,
        a: &'a [T],
        b: Option<&'a [T]>,
    ) -> Self {
        Self {
            tensor,
            rows,
            cols,
            a,
            b,
        }
    }

    fn cost(&self) -> usize {
        self.rows * self.cols.max(1)
    }
}

/// Products at least this large on both sides are cut by columns among
/// several workers.
const SPLIT_FROM: usize = 64;

/// A job, or columns `col0..col0 + job.cols` of one whose `B` has `ld`
/// rows.
struct Piece<'a, T> {
    job: GradJob<'a, T>,
    col0: usize,
    ld: usize,
}

impl<'a, T> Piece<'a, T> {
    fn whole(job: GradJob<'a, T>) -> Self {
        let ld = job.cols;
        Self { job, col0: 0, ld }
    }

    fn cols(job: &GradJob<'a, T>, j0: usize, j1: usize) -> Self {
        Self {
            job: GradJob::new(job.tensor, job.rows, j1 - j0, job.a, job.b),
            col0: j0,
            ld: job.cols,
        }
    }
}

/// Runs `jobs` on the team's workers (one scratch buffer of `max(D, S) x
/// max(F, D, S)` each in `scratch`, as many as workers), the largest first,
/// each to the worker with the least work so far. `block`: the sums run
/// over the steps of a block of sequences, through faer's GEMM
/// ([`grad_gemm_block`]); else over one sequence's, as before.
pub(crate) fn run<T: Float>(
    net: &Network<T>,
    grad: &mut [T],
    mut jobs: Vec<GradJob<'_, T>>,
    (n, block): (usize, bool),
    scratch: &mut [Vec<T>],
    team: &Team,
) {
    // Every tensor's slice of the gradient, by tensor index.
    let tensors = &net.layout().tensors;
    let mut order: Vec<usize> = (0..tensors.len()).collect();
    order.sort_by_key(|&i| tensors[i].offset);
    let mut slices: Vec<Option<&mut [T]>> = (0..tensors.len()).map(|_| None).collect();
    let mut rest = grad;
    let mut at = 0;
    for i in order {
        let t = &tensors[i];
        let (_, tail) = rest.split_at_mut(t.offset - at);
        let (mine, tail) = tail.split_at_mut(t.len());
        slices[i] = Some(mine);
        rest = tail;
        at = t.offset + t.len();
    }
    jobs.sort_by_key(|j| std::cmp::Reverse(j.cost()));
    let workers = scratch.len().clamp(1, team.threads());
    // With several workers the large products are cut by columns of dW,
    // one piece per worker, so that one F x F gradient does not hold up
    // the rest (each entry is still computed once, the same way).
    let mut pieces = Vec::with_capacity(jobs.len() + workers * 4);
    for job in jobs {
        let Some(dw) = slices[job.tensor].take() else {
            continue;
        };
        let cut =
            workers > 1 && job.b.is_some() && job.rows >= SPLIT_FROM && job.cols >= SPLIT_FROM;
        if !cut {
            pieces.push((Piece::whole(job), dw));
            continue;
        }
        let mut rest = dw;
        for k in 0..workers {
            let (j0, j1) = (job.cols * k / workers, job.cols * (k + 1) / workers);
            let (mine, tail) = std::mem::take(&mut rest).split_at_mut((j1 - j0) * job.rows);
            rest = tail;
            pieces.push((Piece::cols(&job, j0, j1), mine));
        }
    }
    pieces.sort_by_key(|(p, _)| std::cmp::Reverse(p.job.cost()));
    let mut lanes: Vec<Vec<(Piece<'_, T>, &mut [T])>> = (0..workers).map(|_| Vec::new()).collect();
    let mut load = vec![0usize; workers];
    for (piece, dw) in pieces {
        let k = (0..workers).min_by_key(|&k| load[k]).unwrap_or(0);
        load[k] += piece.job.cost();
        lanes[k].push((piece, dw));
    }
    let work = |lane: Vec<(Piece<'_, T>, &mut [T])>, scratch: &mut [T]| {
        for (Piece { job, col0, ld }, dw) in lane {
            match job.b {
                Some(b) if block => grad_gemm_block(dw, job.rows, job.cols, job.a, b, n),
                Some(b) if ld != job.cols => {
                    grad_gemm_cols(dw, job.rows, (col0, job.cols, ld), job.a, b, n);
                }
                Some(b) => grad_gemm(dw, job.rows, job.cols, job.a, b, n, scratch),
                None => add_col_sums(dw, job.a, n),
            }
        }
    };
    if workers == 1 {
        let lane = lanes.pop().unwrap_or_default();
        work(lane, &mut scratch[0]);
        return;
    }
    let lanes: Vec<Mutex<(Vec<_>, &mut Vec<T>)>> = lanes
        .into_iter()
        .zip(scratch.iter_mut())
        .map(Mutex::new)
        .collect();
    team.broadcast(|k| {
        if let Some(cell) = lanes.get(k) {
            let mut cell = cell.lock().unwrap_or_else(PoisonError::into_inner);
            let (lane, scratch) = &mut *cell;
            work(std::mem::take(lane), scratch);
        }
    });
}
