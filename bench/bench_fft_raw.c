/* The reference of bench_analyze.sh: the raw FFTW transforms of the lengths an analysis planned,
 * as FFTW is plainly used: for each length one r2c and one c2r plan (FFTW_ESTIMATE, in place, as
 * the library plans), executed as many times as the chain transforms that length. Prints the time
 * of the plans, of the executions, and of both (the reference), wall and CPU. Not a test.
 * usage: bench_fft_raw N:R2C:C2R ...   e.g. 1500000:3:1 2361960:2:1 (rebsim's summary.json lists
 * the lengths under "transforms")
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <fftw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "bench_util.h"

int main(int argc, char **argv)
{
    double plan_w = 0.0, exec_w = 0.0, plan_c = 0.0, exec_c = 0.0;
    size_t total = 0;
    if (argc < 2) { /* bench/run.sh runs every benchmark without arguments: this one is bench_analyze.sh's tool */
        printf("usage: bench_fft_raw N:R2C:C2R ... (run by bench_analyze.sh)\n");
        return 0;
    }
    for (int a = 1; a < argc; a++) {
        size_t n = 0;
        int nr = 0, nc = 0;
        if (sscanf(argv[a], "%zu:%d:%d", &n, &nr, &nc) != 3 || n < 2 || n > 0x7fffffff) {
            fprintf(stderr, "bench_fft_raw: '%s' is not N:R2C:C2R\n", argv[a]);
            return 2;
        }
        double *b = fftw_malloc((n + 2) * sizeof *b);
        if (!b) return 1;
        for (size_t i = 0; i < n + 2; i++) b[i] = sin(0.001 * (double)i); /* touched: not timed */
        double w0 = now_s(), c0 = cpu_s();
        fftw_plan r = fftw_plan_dft_r2c_1d((int)n, b, (fftw_complex *)b, FFTW_ESTIMATE);
        fftw_plan c = fftw_plan_dft_c2r_1d((int)n, (fftw_complex *)b, b, FFTW_ESTIMATE);
        double w1 = now_s(), c1 = cpu_s();
        for (int k = 0; k < nr; k++) fftw_execute(r);
        for (int k = 0; k < nc; k++) fftw_execute(c);
        double w2 = now_s(), c2 = cpu_s();
        plan_w += w1 - w0;
        plan_c += c1 - c0;
        exec_w += w2 - w1;
        exec_c += c2 - c1;
        total += (size_t)(nr + nc);
        fftw_destroy_plan(r);
        fftw_destroy_plan(c);
        fftw_free(b);
    }
    printf("raw FFTW: %zu transforms of %d lengths: plans %.3f s, executions %.3f s, reference %.3f s wall "
           "(CPU %.3f + %.3f = %.3f s)\n",
           total, argc - 1, plan_w, exec_w, plan_w + exec_w, plan_c, exec_c, plan_c + exec_c);
    return 0;
}
