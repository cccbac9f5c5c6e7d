/* What bounds a learner pass of one sequence, measured (docs/benchmarks.md,
   "The floor"):
   1. The peak of f32 FMAs whose every 16-lane operand is a fresh 64-byte load,
      as in a matrix-vector product (each weight is used once per time step),
      for weights held in L1, L2 or beyond. For each working-set size it sums a
      buffer into 8 independent AVX-512 FMA chains (enough to hide the
      latency), on 1 and then on 2 threads at once (one buffer each, the way
      the row split gives each core its half of the weights).
   2. The cost of one meeting of 2 threads at a spin barrier with nothing to
      exchange: the least a row-split pass pays per meeting.
   gcc -O3 -march=native -pthread bench/pass_floor.c -o /tmp/pass_floor && /tmp/pass_floor
   `/tmp/pass_floor 8` shifts every load by 8 bytes, as in a column of F = 450
   f32 that starts 8 bytes into a cache line (learner/src/pass/weights.rs). */
#include <immintrin.h>
#include <stdatomic.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef struct { size_t bytes; double fma_per_s; } Job;

/* Bytes every load is shifted by (argument 1; 0: 64-byte aligned). */
static size_t shift_bytes;

static double now_s(void) {
  struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void *run(void *arg) {
  Job *job = arg;
  size_t n = job->bytes / sizeof(float);
  float *base = aligned_alloc(64, n * sizeof(float) + 64);
  float *w = (float *)((char *)base + shift_bytes);
  for (size_t i = 0; i < n; i++) w[i] = 1e-3f * (float)(i % 97);
  __m512 a[8], x = _mm512_set1_ps(0.5f);
  for (int k = 0; k < 8; k++) a[k] = _mm512_setzero_ps();
  /* about 1 G FMAs a pass whatever the size; the best of 5 passes */
  long reps = (long)(1e9 / (double)n) + 1;
  double best = 1e30;
  for (int round = 0; round < 5; round++) {
    double t0 = now_s();
    for (long r = 0; r < reps; r++) {
      for (size_t i = 0; i + 128 <= n; i += 128) {
        for (int k = 0; k < 8; k++)
          a[k] = _mm512_fmadd_ps(_mm512_loadu_ps(w + i + 16 * k), x, a[k]);
      }
    }
    double s = now_s() - t0;
    if (s < best) best = s;
  }
  float sum = 0; for (int k = 0; k < 8; k++) sum += _mm512_reduce_add_ps(a[k]);
  if (sum == 12345.0f) printf("!");
  job->fma_per_s = (double)reps * (double)(n / 128 * 128) / best;
  free(base);
  return NULL;
}

/* A sense-reversing spin barrier for 2 threads, as learner/src/pass/exchange.rs. */
static atomic_int arrived, sense;
static const long MEETINGS = 2000000;

static void meet(int *local) {
  *local = !*local;
  if (atomic_fetch_add(&arrived, 1) == 1) {
    atomic_store(&arrived, 0);
    atomic_store(&sense, *local);
  } else {
    while (atomic_load(&sense) != *local) _mm_pause();
  }
}

static void *meeter(void *arg) {
  (void)arg;
  int local = 0;
  for (long i = 0; i < MEETINGS; i++) meet(&local);
  return NULL;
}

int main(int argc, char **argv) {
  if (argc > 1) shift_bytes = (size_t)atoi(argv[1]) & ~(size_t)3;
  size_t kib[] = {16, 24, 48, 256, 512, 768, 1400, 4096};
  printf("loads shifted by %zu bytes\nworking set per core   1 thread      2 threads (each)\n", shift_bytes);
  for (size_t s = 0; s < sizeof kib / sizeof kib[0]; s++) {
    Job one = {kib[s] * 1024, 0};
    run(&one);
    Job two[2] = {{kib[s] * 1024, 0}, {kib[s] * 1024, 0}};
    pthread_t th[2];
    for (int k = 0; k < 2; k++) pthread_create(&th[k], NULL, run, &two[k]);
    for (int k = 0; k < 2; k++) pthread_join(th[k], NULL);
    double lo = two[0].fma_per_s < two[1].fma_per_s ? two[0].fma_per_s : two[1].fma_per_s;
    printf("%7zu KiB    %8.1f G FMA/s   %8.1f G FMA/s (slower thread)\n", kib[s],
           one.fma_per_s / 1e9, lo / 1e9);
  }
  pthread_t other;
  pthread_create(&other, NULL, meeter, NULL);
  double t0 = now_s();
  meeter(NULL);
  double s = now_s() - t0;
  pthread_join(other, NULL);
  printf("one meeting of 2 threads at a spin barrier: %.0f ns (%ld meetings)\n",
         1e9 * s / MEETINGS, MEETINGS);
  return 0;
}
