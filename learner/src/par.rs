//! Several threads on one sequence: the fast layer's rows are split into
//! contiguous ranges, one per thread, so each core streams (and keeps in
//! its own L2 cache) only its rows of the fast weights. Why: the Case 2
//! MTGRU's fast weights are 2.7 MB, each core here has 2 MB of L2, and one
//! thread spent most of its time waiting on L3 for them.
//!
//! Threads meet at a [`SpinBarrier`] twice per time step and swap their rows
//! through [`Slots`]. Sums over threads are always taken in thread order, so
//! a result depends on the thread count (summation order) but never on
//! timing. The small slow layer and the output layer are computed by every
//! thread alike, which costs less than another meeting would.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use crate::float::Float;
use crate::kernels::col;
use crate::layout::Sizes;
use crate::mtrnn::Mix;
use crate::network::Network;
use crate::params::ModelKind;

/// A barrier that spins (then yields), for meetings microseconds apart where
/// `std::sync::Barrier`'s sleep and wake-up would cost more than the work.
#[derive(Debug)]
pub(crate) struct SpinBarrier {
    n: usize,
    count: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            count: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
        }
    }

    /// Returns once all `n` threads have called it.
    pub(crate) fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.count.fetch_add(1, Ordering::AcqRel) + 1 == self.n {
            self.count.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == generation {
            // ~10-50 us of spinning, then yield: a meeting is normally
            // microseconds away, unless the other thread was descheduled.
            if spins < 2000 {
                std::hint::spin_loop();
                spins += 1;
            } else {
                // Oversubscribed (more threads than free cores): let the
                // others run.
                std::thread::yield_now();
            }
        }
    }
}

/// One buffer per thread that the others read after a barrier.
#[derive(Debug)]
pub(crate) struct Slots<T> {
    slots: Vec<Mutex<Vec<T>>>,
}

impl<T: Float> Slots<T> {
    pub(crate) fn new(threads: usize, len: usize) -> Self {
        Self {
            slots: (0..threads)
                .map(|_| Mutex::new(vec![T::zero(); len]))
                .collect(),
        }
    }

    /// Thread `k` publishes `v` (at the start of its slot).
    pub(crate) fn put(&self, k: usize, v: &[T]) {
        let mut s = self.slots[k].lock().unwrap_or_else(PoisonError::into_inner);
        s[..v.len()].copy_from_slice(v);
    }

    /// `f(j, slot j)` for every thread j in order.
    pub(crate) fn each(&self, mut f: impl FnMut(usize, &[T])) {
        for (j, slot) in self.slots.iter().enumerate() {
            let s = slot.lock().unwrap_or_else(PoisonError::into_inner);
            f(j, &s);
        }
    }
}

/// Row range `[r0, r1)` of thread `k` of `threads` over `rows` rows, cut at
/// multiples of 16 (a full AVX-512 vector of f32) where possible.
pub(crate) fn row_range(rows: usize, threads: usize, k: usize) -> (usize, usize) {
    let per = rows.div_ceil(threads).next_multiple_of(16);
    ((k * per).min(rows), ((k + 1) * per).min(rows))
}

/// Thread `k`'s buffers: its rows of the fast gates and of their gradients
/// for every step, and the full-length vectors it keeps for itself.
#[derive(Debug, Clone)]
pub(crate) struct Part<T> {
    pub r0: usize,
    pub r1: usize,
    /// Own rows of the MTGRU's r, z, c, `rows x steps` (empty for the
    /// MTRNN).
    pub gates: [Vec<T>; 3],
    /// Own rows of the pre-activation gradients, `rows x steps` (MTGRU:
    /// r, z, c; MTRNN: index 0 only).
    pub a: [Vec<T>; 3],
    /// Full-length working vectors: fast state, reset-gated fast state,
    /// slow state, mixed input, prediction, and a scratch of each size.
    pub hf: Vec<T>,
    pub rh: Vec<T>,
    pub hs: Vec<T>,
    pub hs_new: Vec<T>,
    pub xin: Vec<T>,
    pub y: Vec<T>,
    pub own: [Vec<T>; 4],
    pub slow: [Vec<T>; 8],
    pub partial: Vec<T>,
}

/// What a multi-threaded workspace holds beyond the single-threaded one.
#[derive(Debug)]
pub(crate) struct Par<T> {
    pub threads: usize,
    pub parts: Vec<Part<T>>,
    pub barrier: SpinBarrier,
    /// MTGRU forward: own rows of r * h, own rows of the new state;
    /// backward: the partial `U_c^T a_c`, then the partial gradients on
    /// (x~, h^s, h^f). MTRNN: the two sets of each alternate by step.
    pub fwd_a: Slots<T>,
    pub fwd_b: Slots<T>,
    pub bwd_a: Slots<T>,
    pub bwd_b: Slots<T>,
    /// One weight-gradient scratch per thread (`grads.rs`).
    pub scratch: Vec<Vec<T>>,
}

impl<T: Float> Par<T> {
    /// Buffers for `threads` threads over `sizes` and `n` predicted steps;
    /// the per-step gates (and gradients beyond the first) for the MTGRU only.
    pub(crate) fn new(kind: ModelKind, threads: usize, sizes: Sizes, n: usize) -> Self {
        let (d, f, s) = (sizes.input, sizes.fast, sizes.slow);
        let gru = kind == ModelKind::Mtgru;
        let z = |len: usize| vec![T::zero(); len];
        let parts = (0..threads)
            .map(|k| {
                let (r0, r1) = row_range(f, threads, k);
                let m = r1 - r0;
                Part {
                    r0,
                    r1,
                    gates: std::array::from_fn(|_| if gru { z(m * n) } else { Vec::new() }),
                    a: std::array::from_fn(|i| if gru || i == 0 { z(m * n) } else { Vec::new() }),
                    hf: z(f),
                    rh: z(f),
                    hs: z(s),
                    hs_new: z(s),
                    xin: z(d),
                    y: z(d),
                    own: std::array::from_fn(|_| z(m)),
                    slow: std::array::from_fn(|_| z(s)),
                    partial: z(d + s + f),
                }
            })
            .collect();
        Self {
            threads,
            parts,
            barrier: SpinBarrier::new(threads),
            fwd_a: Slots::new(threads, f),
            fwd_b: Slots::new(threads, f),
            bwd_a: Slots::new(threads, d + s + f),
            bwd_b: Slots::new(threads, d + s + f),
            scratch: (0..threads)
                .map(|_| z(d.max(s) * f.max(d).max(s)))
                .collect(),
        }
    }
}

impl<T: Float> Par<T> {
    /// Every thread's rows of its gradients `a[g]` (`rows x n` each) into
    /// `out` (`f x n`), which the weight GEMMs read whole.
    pub(crate) fn gather_rows(&self, g: usize, out: &mut [T], f: usize, n: usize) {
        for part in &self.parts {
            let m = part.r1 - part.r0;
            for t in 0..n {
                out[t * f + part.r0..t * f + part.r1]
                    .copy_from_slice(&part.a[g][t * m..(t + 1) * m]);
            }
        }
    }
}

impl<T: Clone> Clone for Par<T> {
    fn clone(&self) -> Self {
        let slots = |s: &Slots<T>| Slots {
            slots: s
                .slots
                .iter()
                .map(|m| Mutex::new(m.lock().unwrap_or_else(PoisonError::into_inner).clone()))
                .collect(),
        };
        Self {
            threads: self.threads,
            parts: self.parts.clone(),
            barrier: SpinBarrier::new(self.threads),
            fwd_a: slots(&self.fwd_a),
            fwd_b: slots(&self.fwd_b),
            bwd_a: slots(&self.bwd_a),
            bwd_b: slots(&self.bwd_b),
            scratch: self.scratch.clone(),
        }
    }
}

/// What every thread of a pass reads. `slots`: the MTGRU's two meetings per
/// step, or the MTRNN's one meeting on even and odd steps.
pub(crate) struct Shared<'a, T> {
    pub net: &'a Network<T>,
    pub x: &'a [T],
    pub mix: &'a Mix<'a, T>,
    pub n: usize,
    pub threads: usize,
    pub barrier: &'a SpinBarrier,
    pub slots: [&'a Slots<T>; 2],
    /// W_yf^T and the slow layer's from_fast^T (`Network::run_forward`).
    pub wt_out: &'a [T],
    pub wt_sf: &'a [Vec<T>; 3],
}

/// Runs `work(k, part k, main)` on one thread per part; the calling thread
/// is thread 0 and alone gets `Some(main)` (the outputs it writes).
pub(crate) fn run<T: Float, M: Send, R: Send>(
    parts: &mut [Part<T>],
    main: M,
    work: impl Fn(usize, &mut Part<T>, Option<M>) -> R + Sync,
) -> R {
    let (p0, rest) = parts.split_at_mut(1);
    std::thread::scope(|scope| {
        for (j, part) in rest.iter_mut().enumerate() {
            let work = &work;
            scope.spawn(move || {
                work(j + 1, part, None);
            });
        }
        work(0, &mut p0[0], Some(main))
    })
}

/// x~_t into a thread's own `xin`: `first * x_0` at t = 0, else
/// `alpha y_t + (1 - alpha) x_t` (as `mtrnn::mix_input`).
pub(crate) fn mix_local<T: Float>(xin: &mut [T], y: &[T], x: &[T], mix: &Mix<'_, T>, t: usize) {
    let xs = col(x, xin.len(), t);
    if t == 0 {
        for ((o, &xv), &w) in xin.iter_mut().zip(xs).zip(mix.first) {
            *o = w * xv;
        }
    } else {
        for (((o, &yv), &xv), &a) in xin.iter_mut().zip(y).zip(xs).zip(mix.alpha(t)) {
            *o = a * yv + (T::one() - a) * xv;
        }
    }
}

/// Squared error of prediction `y` against frame `k` of `x`, over the
/// channels in the loss.
pub(crate) fn squared_error<T: Float>(y: &[T], x: &[T], loss: &[T], k: usize) -> T {
    let mut se = T::zero();
    for ((&v, &target), &lw) in y.iter().zip(col(x, y.len(), k)).zip(loss) {
        let e = v - target;
        se += lw * e * e;
    }
    se
}

/// Output-layer gradient of step t (as `mtrnn::output_backward`), into a
/// thread's own `gout`.
pub(crate) fn output_grad<T: Float>(
    gout: &mut [T],
    y: &[T],
    x: &[T],
    gx: &[T],
    mix: &Mix<'_, T>,
    scale: T,
    t: usize,
) {
    let d = gout.len();
    let (yk, xk) = (col(y, d, t + 1), col(x, d, t + 1));
    let alpha = mix.alpha(t + 1);
    for i in 0..d {
        let gy = scale * mix.loss[i] * (yk[i] - xk[i]) + alpha[i] * gx[i];
        gout[i] = gy * (T::one() - yk[i] * yk[i]);
    }
}
