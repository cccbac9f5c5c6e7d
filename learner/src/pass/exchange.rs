//! How the workers of one pass meet: each worker owns a contiguous range of
//! fast-layer rows, and twice a step (MTGRU) or once (MTRNN) the rows have
//! to meet. [`Exchange`] is that meeting; the passes are written once over
//! it.
//!
//! - [`Solo`]: one worker owns every row. Sharing is a no-op and a sum is
//!   computed straight into its target, so a one-thread pass makes no copy,
//!   takes no lock and waits on no one.
//! - [`Crew`]: one of several workers in a [`crate::team::Team`]. A meeting
//!   publishes the worker's part in its slot, waits at a [`SpinBarrier`] and
//!   reads the others' parts. Sums over workers are taken in worker order,
//!   so a result depends on the thread count (summation order) but never on
//!   timing.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use crate::float::Float;

/// One worker's side of the meetings of a pass.
pub(crate) trait Exchange<T: Float> {
    /// The fast rows this worker owns.
    fn rows(&self) -> Range<usize>;

    /// Whether this worker writes what every worker computes alike (the
    /// slow layer, the output) and adds the terms every worker knows to a
    /// sum ([`Self::sum`]) once.
    fn lead(&self) -> bool;

    /// `full` (one entry per fast row) holds this worker's rows; afterwards
    /// it holds every worker's.
    fn share(&mut self, full: &mut [T]);

    /// `acc[keep] += ` every worker's `part`, where `part` adds its terms to
    /// the buffer it is given (`acc` itself for [`Solo`], so the sum is
    /// computed in place, in `part`'s order).
    fn sum(&mut self, acc: &mut [T], keep: &[Range<usize>], part: impl FnOnce(&mut [T]));
}

/// The only worker: owns rows `0..rows`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solo {
    pub rows: usize,
}

impl<T: Float> Exchange<T> for Solo {
    fn rows(&self) -> Range<usize> {
        0..self.rows
    }
    fn lead(&self) -> bool {
        true
    }
    #[inline]
    fn share(&mut self, _full: &mut [T]) {}
    #[inline]
    fn sum(&mut self, acc: &mut [T], _keep: &[Range<usize>], part: impl FnOnce(&mut [T])) {
        part(acc);
    }
}

/// Worker `k` of a team, meeting the others through shared slots.
pub(crate) struct Crew<'a, T> {
    pub k: usize,
    pub rows: Range<usize>,
    pub meet: &'a Meeting<T>,
    /// Meetings so far in this pass: consecutive meetings use alternate
    /// slot sets, so a worker that runs ahead into the next meeting never
    /// overwrites a slot a slower one is still reading.
    pub count: usize,
}

impl<T: Float> Exchange<T> for Crew<'_, T> {
    fn rows(&self) -> Range<usize> {
        self.rows.clone()
    }
    fn lead(&self) -> bool {
        self.k == 0
    }

    fn share(&mut self, full: &mut [T]) {
        let slots = &self.meet.slots[self.count % 2];
        self.count += 1;
        slots.with(self.k, |s| {
            s[self.rows.clone()].copy_from_slice(&full[self.rows.clone()]);
        });
        self.meet.barrier.wait();
        let (f, n) = (full.len(), self.meet.threads);
        slots.each(|j, s| {
            if j != self.k {
                let r = row_range(f, n, j);
                full[r.clone()].copy_from_slice(&s[r]);
            }
        });
    }

    fn sum(&mut self, acc: &mut [T], keep: &[Range<usize>], part: impl FnOnce(&mut [T])) {
        let slots = &self.meet.slots[self.count % 2];
        self.count += 1;
        slots.with(self.k, |s| {
            let s = &mut s[..acc.len()];
            s.fill(T::zero());
            part(s);
        });
        self.meet.barrier.wait();
        slots.each(|_, s| {
            for r in keep {
                for (o, &p) in acc[r.clone()].iter_mut().zip(&s[r.clone()]) {
                    *o += p;
                }
            }
        });
    }
}

/// What the workers of a team share in a pass: a barrier and two sets of
/// slots (one buffer per worker each).
#[derive(Debug)]
pub(crate) struct Meeting<T> {
    pub threads: usize,
    barrier: SpinBarrier,
    slots: [Slots<T>; 2],
}

impl<T: Float> Meeting<T> {
    /// For `threads` workers exchanging vectors of up to `len` entries.
    pub(crate) fn new(threads: usize, len: usize) -> Self {
        Self {
            threads,
            barrier: SpinBarrier::new(threads),
            slots: [Slots::new(threads, len), Slots::new(threads, len)],
        }
    }

    /// Worker `k`'s side, at the start of a pass.
    pub(crate) fn crew(&self, k: usize, fast: usize) -> Crew<'_, T> {
        Crew {
            k,
            rows: row_range(fast, self.threads, k),
            meet: self,
            count: 0,
        }
    }
}

impl<T: Clone> Clone for Meeting<T> {
    /// New meetings (a barrier at rest) with copies of the slots.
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
            barrier: SpinBarrier::new(self.threads),
            slots: [slots(&self.slots[0]), slots(&self.slots[1])],
        }
    }
}

/// Row range of worker `k` of `threads` over `rows` rows, cut at multiples
/// of 16 (a full AVX-512 vector of f32) where possible.
pub(crate) fn row_range(rows: usize, threads: usize, k: usize) -> Range<usize> {
    let per = rows.div_ceil(threads).next_multiple_of(16);
    (k * per).min(rows)..((k + 1) * per).min(rows)
}

/// A barrier that spins, then yields, for meetings microseconds apart,
/// where `std::sync::Barrier`'s sleep and wake-up would cost more than the
/// work between them.
#[derive(Debug)]
struct SpinBarrier {
    n: usize,
    count: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    fn new(n: usize) -> Self {
        Self {
            n,
            count: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
        }
    }

    /// Returns once all `n` workers have called it.
    fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.count.fetch_add(1, Ordering::AcqRel) + 1 == self.n {
            self.count.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == generation {
            // A meeting is normally a few microseconds away; when it is
            // not, the other worker was descheduled (another process has
            // its core), and spinning would only keep it off.
            if spins < SPINS {
                std::hint::spin_loop();
                spins += 1;
            } else {
                std::thread::yield_now();
            }
        }
    }
}

/// Spins before a waiting worker yields its core (~10-50 us).
const SPINS: u32 = 2000;

/// One buffer per worker that the others read after a barrier.
#[derive(Debug)]
struct Slots<T> {
    slots: Vec<Mutex<Vec<T>>>,
}

impl<T: Float> Slots<T> {
    fn new(threads: usize, len: usize) -> Self {
        Self {
            slots: (0..threads)
                .map(|_| Mutex::new(vec![T::zero(); len]))
                .collect(),
        }
    }

    /// `f(slot k)`, mutable.
    fn with(&self, k: usize, f: impl FnOnce(&mut [T])) {
        let mut s = self.slots[k].lock().unwrap_or_else(PoisonError::into_inner);
        f(&mut s);
    }

    /// `f(j, slot j)` for every worker j in order.
    fn each(&self, mut f: impl FnMut(usize, &[T])) {
        for (j, slot) in self.slots.iter().enumerate() {
            let s = slot.lock().unwrap_or_else(PoisonError::into_inner);
            f(j, &s);
        }
    }
}
