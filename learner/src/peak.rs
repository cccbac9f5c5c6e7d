//! This machine's measured f32 FMA peak, for the benchmarks' "share of the
//! arithmetic limit": a Rust port of `bench/fma_peak.c`. Each thread runs
//! 12 independent FMA chains on the widest vectors the CPU has (AVX-512,
//! AVX2 + FMA; through pulp, so no `unsafe` here), enough to hide the FMA
//! latency; all threads run at once, as the learner's do.

use std::time::Instant;

use pulp::{Simd, WithSimd};

/// Chains per thread: 12 hide a 4-cycle latency at 2 FMAs per cycle.
const CHAINS: usize = 12;

struct Chains {
    iters: u64,
}

impl WithSimd for Chains {
    /// (FMAs done, a checksum that keeps the work from being optimised out).
    type Output = (f64, f32);

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> (f64, f32) {
        let b = simd.splat_f32s(0.999_999);
        let c = simd.splat_f32s(1e-7);
        let mut a: [S::f32s; CHAINS] = std::array::from_fn(|i| simd.splat_f32s(i as f32));
        for _ in 0..self.iters {
            for v in &mut a {
                *v = simd.mul_add_f32s(*v, b, c);
            }
        }
        let lanes = size_of::<S::f32s>() / size_of::<f32>();
        let sum = a.iter().map(|&v| simd.reduce_sum_f32s(v)).sum();
        ((self.iters as usize * CHAINS * lanes) as f64, sum)
    }
}

/// f32 multiply-adds per second, in G, of `threads` threads running at
/// once for about `seconds` each: the machine's arithmetic limit for that
/// many cores.
pub fn fma_peak_g(threads: usize, seconds: f64) -> f64 {
    let arch = pulp::Arch::new();
    // Calibrate one thread's iterations per second on a short run.
    let probe = 2_000_000;
    let t = Instant::now();
    let _ = arch.dispatch(Chains { iters: probe });
    let per_s = probe as f64 / t.elapsed().as_secs_f64().max(1e-9);
    let iters = (per_s * seconds).max(1.0) as u64;
    let runs: Vec<(f64, f64)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads.max(1))
            .map(|_| {
                scope.spawn(move || {
                    let t = Instant::now();
                    let (fmas, sum) = arch.dispatch(Chains { iters });
                    std::hint::black_box(sum);
                    (fmas, t.elapsed().as_secs_f64())
                })
            })
            .collect();
        handles.into_iter().filter_map(|h| h.join().ok()).collect()
    });
    runs.iter().map(|(fmas, s)| fmas / s.max(1e-9)).sum::<f64>() / 1e9
}
