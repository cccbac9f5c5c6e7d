/* The measured peak of f32 FMAs on one core, for the README's "share of the
   physical limit": 12 independent AVX-512 FMA chains (enough to hide the
   latency), 200M iterations. Run one copy per core at once for the machine.
   gcc -O3 -march=native bench/fma_peak.c -o /tmp/fma_peak && /tmp/fma_peak
   (at -O2 gcc keeps the accumulators in memory and measures a quarter of it) */
#include <immintrin.h>
#include <stdio.h>
#include <time.h>
int main(void) {
  __m512 a[12]; __m512 b = _mm512_set1_ps(0.999999f), c = _mm512_set1_ps(1e-7f);
  for (int i = 0; i < 12; i++) a[i] = _mm512_set1_ps((float)i);
  struct timespec t0, t1; clock_gettime(CLOCK_MONOTONIC, &t0);
  long iters = 200000000;
  for (long k = 0; k < iters; k++) {
    for (int i = 0; i < 12; i++) a[i] = _mm512_fmadd_ps(a[i], b, c);
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  double s = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  float sum = 0; for (int i = 0; i < 12; i++) sum += _mm512_reduce_add_ps(a[i]);
  double fmas = (double)iters * 12 * 16;
  printf("%.1f GFMA/s f32 (%.3f s, check %g)\n", fmas / s / 1e9, s, sum);
  return 0;
}
