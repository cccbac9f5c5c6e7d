//! How the workers of one pass meet: each worker owns a contiguous range of
//! fast-layer rows, computes its rows of every vector, and where a step
//! needs every row of one, the rows meet. [`Exchange`] is that meeting; the
//! passes are written once over it.
//!
//! - [`Solo`]: one worker owns every row, and a meeting is a no-op: a
//!   one-thread pass makes no copy, takes no lock and waits on no one.
//! - [`Crew`]: one of several workers in a [`crate::team::Team`]. A meeting
//!   publishes the worker's rows in its slot, waits at a [`SpinBarrier`] and
//!   copies the others' rows.
//!
//! Only rows travel, never partial sums: every sum over rows is a full dot
//! product that one worker takes (for the columns it owns), in the order
//! one thread takes it. So a pass on any number of threads gives the same
//! bits as on one.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use crate::float::Float;

/// One worker's side of the meetings of a pass.
pub(crate) trait Exchange<T: Float> {
    /// The fast rows this worker owns.
    fn rows(&self) -> Range<usize>;

    /// `full` (one or more blocks of one entry per fast row) holds this
    /// worker's rows of each block; afterwards it holds every worker's.
    fn share(&mut self, full: &mut [T]);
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
    #[inline]
    fn share(&mut self, _full: &mut [T]) {}
}

/// Worker `k` of a team, meeting the others through shared slots.
pub(crate) struct Crew<'a, T> {
    pub k: usize,
    pub fast: usize,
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

    fn share(&mut self, full: &mut [T]) {
        let slots = &self.meet.slots[self.count % 2];
        self.count += 1;
        let (f, n) = (self.fast, self.meet.threads);
        let in_block = |b: usize, r: &Range<usize>| b * f + r.start..b * f + r.end;
        let blocks = full.len() / f;
        slots.with(self.k, |s| {
            for b in 0..blocks {
                let r = in_block(b, &self.rows);
                s[r.clone()].copy_from_slice(&full[r]);
            }
        });
        self.meet.barrier.wait();
        slots.each(|j, s| {
            if j != self.k {
                let rows = row_range(f, n, j);
                for b in 0..blocks {
                    let r = in_block(b, &rows);
                    full[r.clone()].copy_from_slice(&s[r]);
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
            fast,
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

/// Row range of worker `k` of `threads` over `rows` rows: equal shares cut
/// at the multiple of 16 (a full AVX-512 vector of f32) nearest to each
/// boundary, the last worker taking the rest. (Rounding every share up
/// instead gave F = 450 a 240 / 210 split, and the second worker waited.)
pub(crate) fn row_range(rows: usize, threads: usize, k: usize) -> Range<usize> {
    let cut = |j: usize| {
        if j >= threads {
            return rows;
        }
        let exact = rows * j / threads;
        ((exact + 8) / 16 * 16).min(rows)
    };
    cut(k)..cut(k + 1).max(cut(k))
}

/// A barrier that spins, then yields, for meetings microseconds apart,
/// where `std::sync::Barrier`'s sleep and wake-up would cost more than the
/// work between them. (Sleeping after the spins instead was measured
/// slower still with another process holding a core: 37 against 24 ms per
/// Case 2 MTGRU step. That case is the stand-in's, `fallback.rs`.)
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
            if spins < SPINS {
                std::hint::spin_loop();
                spins += 1;
            } else {
                std::thread::yield_now();
            }
        }
    }
}

/// Spins before a waiting worker yields (~10-50 us): a meeting is normally
/// a few microseconds away.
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

#[cfg(test)]
mod tests {
    use super::row_range;

    /// The workers' rows cover every row once, in order, at multiples of 16
    /// inside, and split F = 450 in two nearly equal halves.
    #[test]
    fn row_ranges_tile_the_rows() {
        for rows in [1, 16, 17, 33, 45, 100, 450, 1000] {
            for threads in 1..=4 {
                let mut next = 0;
                for k in 0..threads {
                    let r = row_range(rows, threads, k);
                    assert_eq!(r.start, next, "{rows} rows, {threads} threads, worker {k}");
                    assert!(k + 1 == threads || r.end.is_multiple_of(16) || r.end == rows);
                    next = r.end;
                }
                assert_eq!(next, rows);
            }
        }
        assert_eq!(
            (row_range(450, 2, 0), row_range(450, 2, 1)),
            (0..224, 224..450)
        );
    }
}
