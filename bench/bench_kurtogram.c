/* The fast kurtogram of 10 s at 48 kHz (480 000 samples), 7 levels (include/rebsim/kurtogram.h),
 * against the limits it needs, measured in the same run:
 *   - the raw FFTW transforms: one r2c and one c2r of n (the analytic signal);
 *   - the raw filtering: the complex multiply-adds of the tree's filters (17 taps for every kept
 *     sample of the two-band splits at depths 0..L-1, 25 for the three-band splits at depths
 *     0..L-2) as plain decimating FIR loops over one buffer, with no tree, no kurtosis and no
 *     bookkeeping.
 * The result is the kurtogram's time as a ratio to FFT + filtering (1.0 = no overhead beyond the
 * arithmetic the method needs) and to the FFT pair alone. Best of 5. Not a test; `make bench`.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <fftw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "rebsim/kurtogram.h"

#define FS 48000.0
#define N 480000
#define LEVELS 7u
#define REPS 5
#define PI 3.14159265358979323846

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One decimating complex FIR pass: m outputs of `taps` taps, stride D through s. */
static double fir_pass(const double *sr, const double *si, size_t len, const double *hr, const double *hi,
                       size_t taps, size_t D, double *yr, double *yi)
{
    const size_t m = len / D;
    double acc = 0.0;
    for (size_t k = 0; k < m; k++) {
        const size_t c = D * k + D - 1;
        const size_t top = c + 1 < taps ? c + 1 : taps;
        double ar = 0.0, ai = 0.0;
        for (size_t i = 0; i < top; i++) {
            ar += hr[i] * sr[c - i] - hi[i] * si[c - i];
            ai += hr[i] * si[c - i] + hi[i] * sr[c - i];
        }
        yr[k] = ar;
        yi[k] = ai;
        acc += ar;
    }
    return acc;
}

/* The filtering the tree needs, as flat loops over the record's first len samples per node row. */
static double t_filters(const double *xr, const double *xi, double *yr, double *yi, double *mac)
{
    double hr[25], hi[25];
    for (int i = 0; i < 25; i++) {
        hr[i] = 0.01 * cos(0.3 * i);
        hi[i] = 0.01 * sin(0.3 * i);
    }
    double t0 = now_s(), sink = 0.0;
    *mac = 0.0;
    for (unsigned d = 0; d < LEVELS; d++) {
        const size_t nodes = (size_t)1 << d, len = (size_t)N >> d;
        for (size_t p = 0; p < nodes; p++) {
            for (int side = 0; side < 2; side++) sink += fir_pass(xr, xi, len, hr, hi, 17, 2, yr, yi);
            *mac += 2.0 * 17.0 * (double)(len / 2);
            if (d + 2 <= LEVELS) {
                for (int b = 0; b < 3; b++) sink += fir_pass(xr, xi, len, hr, hi, 25, 3, yr, yi);
                *mac += 3.0 * 25.0 * (double)(len / 3);
            }
        }
    }
    double t = now_s() - t0;
    if (sink == 12345.678) printf("(sink)\n");
    return t;
}

int main(void)
{
    double *x = malloc(N * sizeof *x), *xi = malloc(N * sizeof *xi);
    double *yr = malloc(N * sizeof *yr), *yi = malloc(N * sizeof *yi);
    double *buf = fftw_malloc(2 * (N / 2 + 1) * sizeof *buf);
    if (!x || !xi || !yr || !yi || !buf) return 1;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 2385);
    for (size_t i = 0; i < N; i++) {
        x[i] = gsl_ran_gaussian(r, 1.0);
        xi[i] = gsl_ran_gaussian(r, 1.0);
    }
    gsl_rng_free(r);

    reb_kurtogram_config c = reb_kurtogram_config_default(N, FS);
    c.levels = LEVELS;
    reb_kurtogram *k;
    if (reb_kurtogram_create(&k, &c) != REB_OK) {
        fprintf(stderr, "%s\n", reb_last_error());
        return 1;
    }
    fftw_plan fwd = fftw_plan_dft_r2c_1d(N, buf, (fftw_complex *)buf, FFTW_ESTIMATE);
    fftw_plan inv = fftw_plan_dft_c2r_1d(N, (fftw_complex *)buf, buf, FFTW_ESTIMATE);
    double best_k = 1e30, best_fft = 1e30, best_fir = 1e30, mac = 0.0;
    reb_kurtogram_band b;
    for (int rep = 0; rep < REPS; rep++) {
        double t0 = now_s();
        if (reb_kurtogram_execute(k, x, &b) != REB_OK) return 1;
        best_k = fmin(best_k, now_s() - t0);
        for (size_t i = 0; i < N; i++) buf[i] = x[i];
        t0 = now_s();
        fftw_execute(fwd);
        fftw_execute(inv);
        best_fft = fmin(best_fft, now_s() - t0);
        best_fir = fmin(best_fir, t_filters(x, xi, yr, yi, &mac));
    }
    size_t cells = 0;
    for (size_t row = 0; row < reb_kurtogram_rows(k); row++) cells += reb_kurtogram_row_bands(k, row);
    printf("fast kurtogram, %d samples (10 s at 48 kHz), %u levels (%zu bands): %.1f ms (%.1f Msample/s)\n",
           N, LEVELS, cells, 1e3 * best_k, 1e-6 * N / best_k);
    printf("  limit: FFTW r2c + c2r of n %.1f ms; the tree's filters as plain loops (%.3g complex MACs, "
           "%.1f per sample) %.1f ms\n", 1e3 * best_fft, mac, mac / N, 1e3 * best_fir);
    printf("  ratio: %.2fx (FFT + filters), %.1fx the FFT pair alone\n", best_k / (best_fft + best_fir),
           best_k / best_fft);
    printf("  (white noise: chosen band %.0f..%.0f Hz, K = %.3f)\n", b.lo_hz, b.hi_hz, b.kurtosis);
    fftw_destroy_plan(fwd);
    fftw_destroy_plan(inv);
    reb_kurtogram_destroy(k);
    fftw_free(buf);
    free(x);
    free(xi);
    free(yr);
    free(yi);
    return 0;
}
