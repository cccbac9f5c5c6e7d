//! The weight gradients after a backward sweep, as a list of independent
//! jobs (one GEMM `dW += A B^T` over all steps, or one bias sum, per
//! tensor), run on one thread or shared among several. Every tensor is its
//! own slice of the gradient and belongs to one job, so the split changes
//! nothing in the result. Why: at Case 2 the MTGRU's weight GEMMs are 68M
//! multiply-adds, about 2 ms on one core, left serial after the two-thread
//! sweep.

use crate::float::Float;
use crate::kernels::{add_col_sums, grad_gemm};
use crate::network::Network;
use crate::team::Team;

use std::sync::{Mutex, PoisonError};

/// `dW (rows x cols) += A B^T` over `n` steps (`A`: rows x n, `B`: cols x
/// n), or `db += row sums of A` when `b` is `None`.
pub(crate) struct Job<'a, T> {
    pub tensor: usize,
    pub rows: usize,
    pub cols: usize,
    pub a: &'a [T],
    pub b: Option<&'a [T]>,
}

impl<'a, T> Job<'a, T> {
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

/// Runs `jobs` on the team's workers (one scratch buffer of `max(D, S) x
/// max(F, D, S)` each in `scratch`, as many as workers), the largest first,
/// each to the worker with the least work so far.
pub(crate) fn run<T: Float>(
    net: &Network<T>,
    grad: &mut [T],
    mut jobs: Vec<Job<'_, T>>,
    n: usize,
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
    let mut lanes: Vec<Vec<(Job<'_, T>, &mut [T])>> = (0..workers).map(|_| Vec::new()).collect();
    let mut load = vec![0usize; workers];
    for job in jobs {
        let Some(dw) = slices[job.tensor].take() else {
            continue;
        };
        let k = (0..workers).min_by_key(|&k| load[k]).unwrap_or(0);
        load[k] += job.cost();
        lanes[k].push((job, dw));
    }
    let work = |lane: Vec<(Job<'_, T>, &mut [T])>, scratch: &mut [T]| {
        for (job, dw) in lane {
            match job.b {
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
