//! The weights with one row per fast unit, as the passes read them
//! ([`FastWeights`]): the fast layer's `from_input`, `from_slow` and
//! `from_fast` (each gate's, for the MTGRU), and the transposes W_yf^T and
//! from_fast^T of the output and slow layers, whose own rows are too few
//! for the matrix-vector tiles.
//!
//! Each forward pass copies them into columns of [`FastWeights::ld`] rows
//! (F rounded up to 16), every column starting on a 64-byte boundary, and
//! the backward pass after it reads the same copy. In the network's own
//! layout a column of F = 450 f32 is 1,800 bytes, so 7 columns in 8 start
//! inside a cache line and every vector load of them spans two lines. On a
//! Zen 4 core a C copy of the gemv tiles took 5.01 us for one worker's 224
//! rows x 501 columns in the network's layout and 4.01 us aligned, and
//! `bench train` went 3-11% faster (`docs/benchmarks.md`, step 8). The copy
//! costs one pass over the weights per forward pass.
//!
//! Only the layout changes: the values, and the order of every sum, are
//! the network's. The padding rows hold 0 and never reach a stored value
//! (the kernels' tails load whole vectors and drop or zero the lanes past
//! the rows they sum), so a pass gives the same bits as before.

use crate::float::Float;
use crate::layout::{Sizes, TensorLayout, mtgru_ix, mtrnn_ix};
use crate::network::Network;
use crate::params::ModelKind;

/// Elements per column boundary: 64 bytes of f32, 128 of f64.
const ALIGN: usize = 16;

/// The copy, refreshed by every forward pass ([`Self::refresh`]).
#[derive(Debug, Clone)]
pub(crate) struct FastWeights<T> {
    /// Rows of every column: F rounded up to [`ALIGN`].
    pub ld: usize,
    buf: Vec<T>,
    /// Where `buf`'s first 64-byte boundary is (set by `refresh`: a cloned
    /// workspace's buffer may sit elsewhere, and reads its copy at the old
    /// offsets until its next refresh).
    start: usize,
    /// Each matrix: its tensor, whether it is stored transposed (the
    /// tensor is `rows x F`), its columns and its offset after `start`.
    mats: Vec<Mat>,
    /// The matrix of each tensor read untransposed (`None`: not one).
    of_tensor: Vec<Option<usize>>,
    out: usize,
    slow: [usize; 3],
}

#[derive(Debug, Clone, Copy)]
struct Mat {
    tensor: usize,
    transposed: bool,
    cols: usize,
    at: usize,
}

impl<T: Float> FastWeights<T> {
    /// Room for a `kind` network's matrices (all 0 until the first
    /// refresh).
    pub fn new(kind: ModelKind, sizes: Sizes) -> Self {
        let (d, f, s) = (sizes.input, sizes.fast, sizes.slow);
        let ld = f.div_ceil(ALIGN) * ALIGN;
        let mut mats = Vec::new();
        let mut at = 0;
        let mut add = |tensor: usize, transposed: bool, cols: usize| {
            mats.push(Mat {
                tensor,
                transposed,
                cols,
                at,
            });
            at += ld * cols;
            mats.len() - 1
        };
        let mut of_tensor = vec![None; TensorLayout::new(kind, sizes).tensors.len()];
        let (out, slow) = match kind {
            ModelKind::Mtrnn => {
                use mtrnn_ix::*;
                for (t, cols) in [
                    (FAST_FROM_INPUT, d),
                    (FAST_FROM_FAST, f),
                    (FAST_FROM_SLOW, s),
                ] {
                    of_tensor[t] = Some(add(t, false, cols));
                }
                let sf = add(SLOW_FROM_FAST, true, s);
                (add(OUTPUT_FROM_FAST, true, d), [sf; 3])
            }
            ModelKind::Mtgru => {
                use mtgru_ix::*;
                for g in 0..3 {
                    for (t, cols) in [
                        (fast_from_input(g), d),
                        (fast_from_slow(g), s),
                        (fast_from_fast(g), f),
                    ] {
                        of_tensor[t] = Some(add(t, false, cols));
                    }
                }
                let slow = [0, 1, 2].map(|g| add(slow_from_fast(g), true, s));
                (add(OUTPUT_FROM_FAST, true, d), slow)
            }
        };
        Self {
            ld,
            buf: vec![T::zero(); at + ALIGN],
            start: 0,
            mats,
            of_tensor,
            out,
            slow,
        }
    }

    /// Copies `net`'s weights in (every pass's first step: the weights may
    /// have changed since the last pass).
    pub fn refresh(&mut self, net: &Network<T>) {
        let f = net.spec().sizes.fast;
        let start = self.buf.as_ptr().align_offset(64);
        let start = if start < ALIGN { start } else { 0 };
        if start != self.start {
            // A clone whose buffer is aligned differently: the old copy's
            // values would sit in the new padding rows.
            self.buf.fill(T::zero());
            self.start = start;
        }
        let ld = self.ld;
        for m in &self.mats {
            let src = net.tensor(m.tensor);
            let dst = &mut self.buf[self.start + m.at..][..ld * m.cols];
            if m.transposed {
                // src is rows x F: its column j is row j of the copy.
                let rows = m.cols;
                for (j, col) in src.chunks_exact(rows).enumerate() {
                    for (i, &v) in col.iter().enumerate() {
                        dst[i * ld + j] = v;
                    }
                }
            } else {
                for (d, s) in dst.chunks_exact_mut(ld).zip(src.chunks_exact(f)) {
                    d[..f].copy_from_slice(s);
                }
            }
        }
    }

    fn mat(&self, k: usize) -> &[T] {
        let m = &self.mats[k];
        &self.buf[self.start + m.at..][..self.ld * m.cols]
    }

    /// A fast-layer tensor (F x cols), columns of [`Self::ld`] rows.
    pub fn fast(&self, tensor: usize) -> &[T] {
        match self.of_tensor.get(tensor).copied().flatten() {
            Some(k) => self.mat(k),
            None => unreachable!("tensor {tensor} has no aligned copy"),
        }
    }

    /// W_yf^T (F x D).
    pub fn out_t(&self) -> &[T] {
        self.mat(self.out)
    }

    /// Slow gate g's from_fast^T (F x S; MTRNN: any g).
    pub fn slow_t(&self, g: usize) -> &[T] {
        self.mat(self.slow[g])
    }
}

#[cfg(test)]
mod tests {
    use super::FastWeights;
    use crate::layout::{Sizes, mtgru_ix, mtrnn_ix};
    use crate::network::{NetSpec, Network};
    use crate::params::ModelKind;

    /// Every copied matrix holds the network's values at (row, column),
    /// transposed where it says so, 0 in the padding rows, and every column
    /// starts on a 64-byte boundary; a second refresh sees changed weights,
    /// and a third one after the boundary moved (as in a clone whose buffer
    /// sits elsewhere) leaves no old value in the padding.
    #[test]
    fn the_copy_is_the_network_in_aligned_columns() {
        let sizes = Sizes {
            input: 3,
            fast: 45,
            slow: 4,
            sequences: 2,
        };
        for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
            let spec = NetSpec {
                kind,
                sizes,
                tau_fast: 5.0,
                tau_slow: 70.0,
            };
            let mut net = Network::<f32>::init(spec, 3);
            let mut w = FastWeights::new(kind, sizes);
            assert_eq!(w.ld, 48);
            for round in 0..3 {
                if round == 1 {
                    net.params_mut()
                        .iter_mut()
                        .for_each(|v| *v = 2.0 * *v + 1.0);
                }
                if round == 2 {
                    // As a clone would: the same values at a start that is
                    // no longer on the buffer's 64-byte boundary.
                    let moved = (w.start + 3) % 16;
                    if moved > w.start {
                        w.buf.rotate_right(moved - w.start);
                    } else {
                        w.buf.rotate_left(w.start - moved);
                    }
                    w.start = moved;
                }
                w.refresh(&net);
                let (fast, out, slow): (Vec<usize>, usize, Vec<usize>) = match kind {
                    ModelKind::Mtrnn => (
                        vec![
                            mtrnn_ix::FAST_FROM_INPUT,
                            mtrnn_ix::FAST_FROM_FAST,
                            mtrnn_ix::FAST_FROM_SLOW,
                        ],
                        mtrnn_ix::OUTPUT_FROM_FAST,
                        vec![mtrnn_ix::SLOW_FROM_FAST],
                    ),
                    ModelKind::Mtgru => (
                        (0..3)
                            .flat_map(|g| {
                                [
                                    mtgru_ix::fast_from_input(g),
                                    mtgru_ix::fast_from_slow(g),
                                    mtgru_ix::fast_from_fast(g),
                                ]
                            })
                            .collect(),
                        mtgru_ix::OUTPUT_FROM_FAST,
                        (0..3).map(mtgru_ix::slow_from_fast).collect(),
                    ),
                };
                let check = |copy: &[f32], tensor: usize, transposed: bool| {
                    let t = &net.layout().tensors[tensor];
                    let src = net.tensor(tensor);
                    let cols = if transposed { t.rows } else { t.cols };
                    assert_eq!(copy.len(), w.ld * cols, "{}", t.name);
                    assert_eq!(copy.as_ptr() as usize % 64, 0, "{}", t.name);
                    for j in 0..cols {
                        for i in 0..w.ld {
                            let want = match (i < sizes.fast, transposed) {
                                (false, _) => 0.0,
                                (true, false) => src[j * t.rows + i],
                                (true, true) => src[i * t.rows + j],
                            };
                            assert_eq!(copy[j * w.ld + i], want, "{} ({i}, {j})", t.name);
                        }
                    }
                };
                for &t in &fast {
                    check(w.fast(t), t, false);
                }
                check(w.out_t(), out, true);
                for (g, &t) in slow.iter().enumerate() {
                    check(w.slow_t(g), t, true);
                }
            }
        }
    }
}
