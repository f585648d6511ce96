/* Benchmark of the run-up tools on a generated 600 -> 1800 rpm run-up at 25 kHz (built-in SYNTHETIC
 * pulse, default 60 s): the tacholess speed (tacholess.h) and the four maps of maps.h (signal and
 * envelope, frequency and order frames), each timed (wall and CPU) and stated as a ratio to the raw
 * FFTW transforms it performs, measured in the same run: plan + execute (FFTW_ESTIMATE) of the
 * record-length r2c and c2r of the envelope's Hilbert transform where an envelope is computed, and
 * one plan plus as many executes of the frame transform as the stage makes (the tacholess ridge
 * search transforms every frame twice: once for the path, once for its sub-grid refinement). The
 * rest of each stage (filters, resampling, the ridge's dynamic programming, the demodulation's
 * banded solves) is what the ratio adds. Also the speed error against the generator's truth and
 * the peak resident memory. Not a test. usage: bench_runup [seconds]   (default 60)
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <fftw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "core/fftw_lock.h"
#include "rebsim/error.h"
#include "rebsim/maps.h"
#include "rebsim/pulse.h"
#include "rebsim/stft.h"
#include "rebsim/synth.h"
#include "rebsim/tacholess.h"

static int check(int rc, const char *what)
{
    if (rc != REB_OK) fprintf(stderr, "bench_runup: %s: %s\n", what, reb_last_error());
    return rc;
}

/* Plan + execute of a raw r2c and c2r of n samples (the envelope's Hilbert transform). */
static double raw_hilbert_s(size_t n)
{
    double *in = fftw_malloc(n * sizeof *in);
    fftw_complex *out = fftw_malloc((n / 2 + 1) * sizeof *out);
    if (!in || !out) return NAN;
    for (size_t i = 0; i < n; i++) in[i] = sin(0.001 * (double)i);
    double t0 = now_s();
    reb__fftw_lock();
    fftw_plan f = fftw_plan_dft_r2c_1d((int)n, in, out, FFTW_ESTIMATE);
    fftw_plan b = fftw_plan_dft_c2r_1d((int)n, out, in, FFTW_ESTIMATE);
    reb__fftw_unlock();
    fftw_execute(f);
    fftw_execute(b);
    double t = now_s() - t0;
    reb__fftw_lock();
    fftw_destroy_plan(f);
    fftw_destroy_plan(b);
    reb__fftw_unlock();
    fftw_free(in);
    fftw_free(out);
    return t;
}

/* One plan and `count` executes of an r2c of nfft points (the frames of an STFT). */
static double raw_frames_s(size_t nfft, size_t count)
{
    double *in = fftw_malloc(nfft * sizeof *in);
    fftw_complex *out = fftw_malloc((nfft / 2 + 1) * sizeof *out);
    if (!in || !out) return NAN;
    for (size_t i = 0; i < nfft; i++) in[i] = sin(0.01 * (double)i);
    double t0 = now_s();
    reb__fftw_lock();
    fftw_plan f = fftw_plan_dft_r2c_1d((int)nfft, in, out, FFTW_ESTIMATE);
    reb__fftw_unlock();
    for (size_t k = 0; k < count; k++) fftw_execute(f);
    double t = now_s() - t0;
    reb__fftw_lock();
    fftw_destroy_plan(f);
    reb__fftw_unlock();
    fftw_free(in);
    fftw_free(out);
    return t;
}

static size_t next_pow2(size_t v)
{
    size_t p = 1;
    while (p < v) p <<= 1;
    return p;
}

int main(int argc, char **argv)
{
    const double seconds = argc > 1 ? atof(argv[1]) : 60.0;
    double *pulse = NULL;
    size_t np = 0;
    reb_gen_config g = reb_gen_config_default();
    g.duration_s = seconds;
    g.speed.kind = REB_SPEED_RAMP;
    g.speed.start_hz = 10.0;
    g.speed.end_hz = 30.0;
    reb_synth *syn = NULL;
    if (check(reb_pulse_builtin(g.fs_hz, &pulse, &np), "pulse") || check(reb_synth_create(&syn, &g, pulse, np), "synth"))
        return 1;
    const size_t n = reb_synth_length(syn);
    const double fs = g.fs_hz;
    double *x = malloc(n * sizeof *x), *truth = malloc(n * sizeof *truth), *est = malloc(n * sizeof *est);
    size_t ni = 0;
    if (!x || !truth || !est || check(reb_synth_run(syn, x, NULL, truth, NULL, 0, &ni), "generate")) return 1;
    reb_synth_destroy(syn);
    free(pulse);
    printf("bench_runup: %.0f s at %.0f Hz (%zu samples), 600 -> 1800 rpm, built-in SYNTHETIC pulse\n", seconds, fs,
           n);
    const double hilbert = raw_hilbert_s(n);

    /* tacholess speed: BPFO 4.88 in the envelope, 500..2000 rpm */
    reb_tacholess_config tc = reb_tacholess_config_default(fs, n, 4.88, 500.0, 2000.0);
    reb_tacholess *t = NULL;
    reb_tacholess_report rep;
    double w0 = now_s(), c0 = cpu_s();
    if (check(reb_tacholess_create(&t, &tc), "tacholess") || check(reb_tacholess_execute(t, x, est, &rep), "tacholess"))
        return 1;
    double wt = now_s() - w0, ct = cpu_s() - c0;
    reb_tacholess_error e;
    check(reb_tacholess_compare(est, truth, n, &e), "compare");
    const size_t win = (size_t)lround(rep.window_s * rep.fs_analysis_hz);
    const double raw_t = hilbert + raw_frames_s(next_pow2(4 * win), 2 * rep.n_frames);
    printf("tacholess speed: %.2f s wall, %.2f s CPU; %zu frames of %zu points at %.0f Hz; raw transforms %.3f s: "
           "ratio %.1f (CPU %.1f); error RMS %.3f %%, max %.3f %%\n",
           wt, ct, rep.n_frames, next_pow2(4 * win), rep.fs_analysis_hz, raw_t, wt / raw_t, ct / raw_t, e.rms_pct,
           e.max_pct);
    reb_tacholess_destroy(t);
    free(est);

    /* the maps (CLI defaults: signal frames 0.1 s, envelope frames 0.25 s, 8 revolutions, order max 50) */
    const char *names[4] = {"signal frequency map", "envelope frequency map", "signal order map", "envelope order map"};
    for (int k = 0; k < 4; k++) {
        const int order = k >= 2, env = k % 2;
        reb_map_config mc = reb_map_config_default(order ? REB_MAP_ORDER : REB_MAP_FREQUENCY, fs, n);
        mc.envelope = env;
        if (env && !order) mc.window_s = 0.25;
        if (!env && order) mc.order_max = 50.0;
        reb_map *m = NULL;
        w0 = now_s();
        c0 = cpu_s();
        if (check(reb_map_create(&m, &mc, truth), names[k]) || check(reb_map_execute(m, x), names[k])) return 1;
        double wm = now_s() - w0, cm = cpu_s() - c0;
        const size_t nf = reb_map_frames(m);
        const size_t frame = order ? (size_t)lround(mc.window_rev * (double)reb_map_samples_per_rev(m))
                                   : (size_t)lround(mc.window_s * fs);
        const double raw = (env ? hilbert : 0.0) + raw_frames_s(frame * mc.zero_pad, nf);
        printf("%s: %.2f s wall, %.2f s CPU; %zu frames x %zu bins (frame %zu points); raw transforms %.3f s: ratio "
               "%.1f (CPU %.1f)\n",
               names[k], wm, cm, nf, reb_map_bins(m), frame, raw, wm / raw, cm / raw);
        reb_map_destroy(m);
    }
    printf("peak resident memory %.0f MiB (signal and true speed %.0f MiB)\n", peak_mib(),
           2.0 * (double)n * sizeof(double) / 1048576.0);
    free(x);
    free(truth);
    return 0;
}
