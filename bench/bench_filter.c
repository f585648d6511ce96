/* Benchmark of the zero-phase Butterworth filtering of the envelope chain (envelope.c): its
 * recursion is latency-bound, and independent spans (segments of a segmented pass, blocks
 * recomputed from their checkpoints) run side by side in lanes. On a record of the paper's rate
 * (25 kHz) and the chain's filters (high-pass 2000 Hz order 4; envelope low-pass 500 Hz order 4,
 * even extension; order 8 and 3 for more and odd sections), each the best of several runs:
 *   span     all sections over 4 spans of 2^18 samples, one by one (reb__filter_span), 2 and 4 at
 *            once in lanes (reb__filter_span_lanes); forward;
 *   filtfilt a segmented reb__filtfilt_run of the whole record with checkpoints, segments alone
 *            (lanes 1) or 4 side by side, on 1 and 2 threads;
 *   blocks   every full block recomputed from the checkpoints (reb__filtfilt_block) alone or 4 at
 *            once (reb__filtfilt_blocks), one thread.
 * Ratios: time / memcpy of the same bytes (the record's doubles, measured in the same run), and
 * lanes' speed-up over alone. Not a test. usage: bench_filter [seconds]   (default: 600)
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "bench_util.h"
#include "rebsim/envelope.h"
#include "rebsim/error.h"

#define REPS 5
#define SPAN ((size_t)1 << 18)

static double g_sink;

static double best_memcpy(double *dst, const double *src, size_t n)
{
    double best = 1e30;
    for (int r = 0; r < REPS; r++) {
        double t0 = now_s();
        memcpy(dst, src, n * sizeof *src);
        double t = now_s() - t0;
        g_sink += dst[r];
        if (t < best) best = t;
    }
    return best;
}

/* Best time of all sections over 4 spans of SPAN samples of x (forward), alone or `lanes` (2, 4) at once. */
static double best_span(const reb_filter *f, const double *x, double *y, int lanes)
{
    double best = 1e30;
    for (int r = 0; r < REPS; r++) {
        double z[REB__LANES][REB__FSEC][2], (*zl[REB__LANES])[2];
        const double *in[REB__LANES];
        double *out[REB__LANES];
        memset(z, 0, sizeof z);
        for (int l = 0; l < REB__LANES; l++) {
            zl[l] = z[l];
            in[l] = x + (size_t)l * SPAN;
            out[l] = y + (size_t)l * SPAN;
        }
        double t0 = now_s();
        if (lanes == 1)
            for (int l = 0; l < REB__LANES; l++) reb__filter_span(f, z[l], in[l], out[l], SPAN, 0);
        else
            for (int l = 0; l < REB__LANES; l += lanes) reb__filter_span_lanes(f, zl + l, in + l, out + l, SPAN, 0, lanes);
        double t = now_s() - t0;
        if (t < best) best = t;
    }
    return best;
}

static double best_filtfilt(reb_filter *f, const double *x, double *y, size_t n, unsigned threads, int lanes,
                            const reb__ckpt *ck)
{
    double best = 1e30;
    reb__filter_set_lanes(f, lanes);
    for (int r = 0; r < REPS; r++) {
        double t0 = now_s();
        if (reb__filtfilt_run(f, x, y, n, threads, ck)) {
            fprintf(stderr, "bench_filter: %s\n", reb_last_error());
            exit(1);
        }
        double t = now_s() - t0;
        if (t < best) best = t;
    }
    reb__filter_set_lanes(f, REB__LANES);
    return best;
}

static double best_blocks(const reb_filter *f, const reb__ckpt *ck, const double *x, double *u, size_t n, int lanes)
{
    double best = 1e30;
    const size_t full = n / REB__FBLK;
    for (int r = 0; r < REPS; r++) {
        memcpy(u, x, full * REB__FBLK * sizeof *u);
        double t0 = now_s();
        for (size_t b = 0; b < full; b += (size_t)lanes) {
            double *ub[REB__LANES];
            int m = (int)(full - b < (size_t)lanes ? full - b : (size_t)lanes);
            for (int l = 0; l < m; l++) ub[l] = u + (b + (size_t)l) * REB__FBLK;
            reb__filtfilt_blocks(f, ck, b, ub, REB__FBLK, m);
        }
        double t = now_s() - t0;
        if (t < best) best = t;
    }
    return best;
}

int main(int argc, char **argv)
{
    const double fs = 25000.0, seconds = argc > 1 ? atof(argv[1]) : 600.0;
    const size_t n = (size_t)(seconds * fs);
    if (!(seconds > 0.0) || n < 4 * SPAN) {
        fprintf(stderr, "bench_filter: need at least %.1f s\n", 4.0 * (double)SPAN / fs);
        return 2;
    }
    const size_t nb = reb__nblocks(n);
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    reb__fstate *fw = malloc(nb * sizeof *fw), *bw = malloc(nb * sizeof *bw);
    if (!x || !y || !fw || !bw) return 1;
    for (size_t i = 0; i < n; i++) x[i] = sin(0.00123 * (double)i) + 0.3 * cos(1.7 * (double)i) + 0.01 * (double)(i % 11);
    reb__ckpt ck = {REB__FBLK, fw, bw};
    const double mc = best_memcpy(y, x, n), mc_span = mc * (double)(4 * SPAN) / (double)n;
    printf("bench_filter: %.0f s at 25 kHz (%zu samples), memcpy %.2f ms (%.2f GB/s), best of %d\n", seconds, n,
           1e3 * mc, 8e-9 * (double)n / mc, REPS);
    printf("  %-26s %-31s %-27s %-27s %s\n", "filter", "span x4 alone/2 lanes/4 lanes", "filtfilt 1 thr alone/lanes",
           "filtfilt 2 thr alone/lanes", "blocks alone/lanes  (x memcpy)");
    const struct {
        const char *name;
        reb_filter_kind kind;
        int order;
        double fc;
        int even;
    } cases[4] = {{"high-pass 2000 Hz, 4", REB_FILTER_HIGHPASS, 4, 2000.0, 0},
                  {"low-pass 500 Hz, 4, even", REB_FILTER_LOWPASS, 4, 500.0, 1},
                  {"high-pass 2000 Hz, 8", REB_FILTER_HIGHPASS, 8, 2000.0, 0},
                  {"low-pass 500 Hz, 3", REB_FILTER_LOWPASS, 3, 500.0, 0}};
    for (int c = 0; c < 4; c++) {
        reb_filter *f = NULL;
        if (reb_filter_create(&f, cases[c].kind, cases[c].order, cases[c].fc, fs, n)) {
            fprintf(stderr, "bench_filter: %s\n", reb_last_error());
            return 1;
        }
        if (cases[c].even) reb__filter_set_even(f);
        double s1 = best_span(f, x, y, 1), s2 = best_span(f, x, y, 2), s4 = best_span(f, x, y, 4);
        double f11 = best_filtfilt(f, x, y, n, 1, 1, &ck), f14 = best_filtfilt(f, x, y, n, 1, 4, &ck);
        double f21 = best_filtfilt(f, x, y, n, 2, 1, &ck), f24 = best_filtfilt(f, x, y, n, 2, 4, &ck);
        double b1 = best_blocks(f, &ck, x, y, n, 1), b4 = best_blocks(f, &ck, x, y, n, 4);
        const double mb = mc * (double)(n / REB__FBLK * REB__FBLK) / (double)n;
        printf("  %-26s %5.1f / %4.1f / %4.1f (%.2fx)  %5.1f / %4.1f (%.2fx)      %5.1f / %4.1f (%.2fx)      %4.1f / %4.1f (%.2fx)\n",
               cases[c].name, s1 / mc_span, s2 / mc_span, s4 / mc_span, s1 / s4, f11 / mc, f14 / mc, f11 / f14, f21 / mc, f24 / mc,
               f21 / f24, b1 / mb, b4 / mb, b1 / b4);
        reb_filter_destroy(f);
    }
    printf("  (ms per 10^6 samples: divide a ratio by %.1f)\n", 1.0 / (1e3 * mc / (double)n * 1e6));
    free(x);
    free(y);
    free(fw);
    free(bw);
    return g_sink == 12345.0;
}
