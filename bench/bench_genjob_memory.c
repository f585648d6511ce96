/* The C side of bench_python.sh: a generation job of the reference case made whole in memory
 * (built-in pulse, reb_genjob_create, signal + marker + speed into arrays of the full length in
 * blocks of 2^20 samples, the impacts, meta.json), as rebsim.generate() does it from Python.
 * The arrays are allocated as numpy allocates large arrays on Linux (madvise MADV_HUGEPAGE):
 * on this project's VMs a 4 KiB page's first touch costs about 8 us, so plain malloc would make
 * the C side slower than Python for a reason that is not the library's.
 * usage: bench_genjob_memory [DURATION_S [REPEATS]]  (default 600 s, best of 3, after a 1 s warm-up). Prints the best
 * wall and CPU times in s on the last line as "best_s <t> cpu_s <t>". Not a test.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#define _DEFAULT_SOURCE 1 /* madvise */
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <time.h>

#include "rebsim/genjob.h"

static double clock_s(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* n doubles, 2 MiB aligned, with huge pages advised (numpy's policy for arrays of 4 MiB and more). */
static double *big(size_t n)
{
    void *p = NULL;
    const size_t bytes = n * sizeof(double);
    if (posix_memalign(&p, (size_t)1 << 21, bytes ? bytes : 1) != 0) return NULL;
    if (bytes >= ((size_t)1 << 22)) (void)madvise(p, bytes, MADV_HUGEPAGE);
    return p;
}

/* One run; wall seconds (*cpu_s: CPU seconds of the process), or -1 on error (printed). */
static double run(double duration_s, size_t *n_out, size_t *n_imp, double *cpu_s)
{
    const double t0 = clock_s(CLOCK_MONOTONIC), c0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
    reb_genjob_params p;
    reb_genjob_params_init(&p);
    p.cfg.duration_s = duration_s;
    reb_genjob *j = NULL;
    double *sig = NULL, *mark = NULL, *spd = NULL, dt = -1.0;
    reb_impact *imp = NULL;
    char *meta = NULL;
    if (reb_genjob_create(&j, &p, NULL) != REB_OK) goto done;
    const size_t n = reb_genjob_length(j), step = (size_t)1 << 20, cap = 65536;
    sig = big(n);
    mark = big(n);
    spd = big(n);
    imp = malloc(cap * sizeof *imp);
    if (!sig || !mark || !spd || !imp) goto done;
    size_t pos = 0;
    while (pos < n) {
        size_t got = 0, gi = 0, m = n - pos < step ? n - pos : step;
        if (reb_genjob_next(j, sig + pos, mark + pos, spd + pos, m, imp, cap, &got, &gi) != REB_OK || got == 0) goto done;
        pos += got;
    }
    size_t len = 0;
    reb_genjob_meta_json(j, NULL, 0, &len);
    if (!(meta = malloc(len + 1)) || reb_genjob_meta_json(j, meta, len + 1, &len) != REB_OK) goto done;
    *n_out = n;
    *n_imp = reb_genjob_impacts(j);
    dt = clock_s(CLOCK_MONOTONIC) - t0;
    *cpu_s = clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0;
done:
    if (dt < 0) fprintf(stderr, "bench_genjob_memory: %s\n", reb_last_error());
    free(meta);
    free(imp);
    free(spd);
    free(mark);
    free(sig);
    reb_genjob_destroy(j);
    reb_genjob_params_free(&p);
    return dt;
}

int main(int argc, char **argv)
{
    const double duration = argc > 1 ? atof(argv[1]) : 600.0;
    const int reps = argc > 2 ? atoi(argv[2]) : 3;
    double best = -1.0, best_cpu = -1.0, cpu = 0.0;
    size_t n = 0, ni = 0;
    if (run(1.0, &n, &ni, &cpu) < 0) return 1; /* warm-up, as the Python side: first FFTW plan, page tables */
    for (int r = 0; r < reps; r++) {
        const double t = run(duration, &n, &ni, &cpu);
        if (t < 0) return 1;
        if (best < 0 || t < best) best = t;
        if (best_cpu < 0 || cpu < best_cpu) best_cpu = cpu;
    }
    printf("C generation job in memory, reference case %g s: %zu samples, %zu impacts, best of %d %.3f s "
           "(CPU %.3f s; %.0f Msample/s, signal + marker + speed)\n", duration, n, ni, reps, best, best_cpu,
           (double)n / best / 1e6);
    printf("best_s %.6f cpu_s %.6f\n", best, best_cpu);
    return 0;
}
