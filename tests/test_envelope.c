/* Envelope analysis: Butterworth design, zero phase, AM lines with derived amplitudes, squared
 * envelope, band-pass, line finder, invalid arguments.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "rebsim/envelope.h"
#include "rebsim/error.h"
#include "rebsim/pulse.h"
#include "rebsim/spectrum.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846

static void test_butterworth_design(void **state)
{
    (void)state;
    const double fs = 25000.0;
    for (int order = 1; order <= 8; order++) {
        reb_filter *lp = NULL, *hp = NULL;
        assert_int_equal(reb_filter_create(&lp, REB_FILTER_LOWPASS, order, 500.0, fs, 100), REB_OK);
        assert_int_equal(reb_filter_create(&hp, REB_FILTER_HIGHPASS, order, 2000.0, fs, 100), REB_OK);
        /* Bilinear transform with prewarping: the digital response is the analog Butterworth at
         * the warped frequency, |H|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^(2N)). */
        for (double f = 50.0; f < 12000.0; f *= 1.37) {
            double r_lp = tan(PI * f / fs) / tan(PI * 500.0 / fs);
            double r_hp = tan(PI * 2000.0 / fs) / tan(PI * f / fs);
            double g_lp = 1.0 / sqrt(1.0 + pow(r_lp, 2.0 * order));
            double g_hp = 1.0 / sqrt(1.0 + pow(r_hp, 2.0 * order));
            assert_true(fabs(reb_filter_gain(lp, f) - g_lp) < 1e-9);
            assert_true(fabs(reb_filter_gain(hp, f) - g_hp) < 1e-9);
        }
        assert_true(fabs(reb_filter_gain(lp, 500.0) - sqrt(0.5)) < 1e-12);
        assert_true(fabs(reb_filter_gain(hp, 2000.0) - sqrt(0.5)) < 1e-12);
        assert_true(fabs(reb_filter_gain(lp, 0.0) - 1.0) < 1e-12);
        assert_true(reb_filter_gain(hp, 0.0) < 1e-12);
        reb_filter_destroy(lp);
        reb_filter_destroy(hp);
    }
}

static void test_filtfilt_zero_phase(void **state)
{
    (void)state;
    /* A pass-band sine comes out with gain |H|^2 and no delay. The odd extension is exact only
     * for signals that are locally linear at the ends, so the check leaves out eight cut-off
     * periods (100 samples) at each end, twice the extension length (see envelope.h). */
    const double fs = 25000.0, f0 = 3187.0;
    const size_t n = 5000;
    double *x = test_calloc_d(n), *y = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) x[i] = 2.385 * sin(2.0 * PI * f0 * (double)i / fs + 0.4);
    reb_filter *hp = NULL;
    assert_int_equal(reb_filter_create(&hp, REB_FILTER_HIGHPASS, 4, 2000.0, fs, n), REB_OK);
    assert_int_equal(reb_filter_filtfilt(hp, x, y, n), REB_OK);
    double g = reb_filter_gain(hp, f0);
    double err = 0.0;
    for (size_t i = 100; i < n - 100; i++) err = fmax(err, fabs(y[i] - g * g * x[i]));
    if (err > 1e-6) fail_msg("zero-phase error %g", err);
    /* In place gives the same result. */
    assert_int_equal(reb_filter_filtfilt(hp, x, x, n), REB_OK);
    assert_memory_equal(x, y, n * sizeof *x);
    reb_filter_destroy(hp);
    free(x);
    free(y);
}

/* AM test signal: x = (1 + m cos(2 pi fm t)) sin(2 pi fc t), fc = 6 kHz, fm = 81.33 Hz, m = 0.4.
 * n = 25206 samples at 25 kHz puts fm on bin 82 (82 fs / n = 81.3298 Hz, 6e-5 bin away), so the
 * rectangular-window amplitude needs no scalloping correction.
 *
 * Expected line (magnitude envelope): the high-pass passes fc and fc +/- fm with the filtfilt gain
 * Ghp(f) = |H(f)|^2 (1 - 1.5e-4 at 6 kHz); the band then holds a(t) sin(2 pi fc t) times that gain,
 * whose Hilbert pair is -a(t) cos(2 pi fc t) (Bedrosian: a(t) is band-limited below fc), so
 * |z| = Ghp a(t) = Ghp (1 + m cos(2 pi fm t)) (a > 0 because m < 1). The envelope low-pass keeps the
 * fm component with gain Glp(fm) = |Hlp(fm)|^2 and mean removal takes out the 1. The one-sided
 * spectrum of m' cos(2 pi fm t) on a bin reads m', so the line is Ghp(fc) Glp(fm) m ~ 0.4.
 * Squared envelope: |z|^2 = Ghp^2 (1 + m^2/2 + 2 m cos(wm t) + (m^2/2) cos(2 wm t)): the line at
 * fm is Ghp^2 Glp(fm) 2 m ~ 0.8, at 2 fm Ghp^2 Glp(2 fm) m^2 / 2 = 0.08.
 * Tolerance 2 %: the ends of a non-periodic record (6049.4 carrier cycles) disturb a few filter
 * lengths of samples at each end of the FFT Hilbert transform and the filters. */
#define AM_N 25206
#define AM_FS 25000.0
#define AM_FM 81.33
#define AM_FC 6000.0
#define AM_M 0.4

static void am_signal(double *x, size_t n, double fc, double fm, double m, double scale)
{
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / AM_FS;
        x[i] += scale * (1.0 + m * cos(2.0 * PI * fm * t)) * sin(2.0 * PI * fc * t);
    }
}

static void check_line(const double *amp, size_t nb, double df, double f, double expect)
{
    size_t k;
    double v;
    /* Strongest line in 20..400 Hz must be within one bin of f and match the expected amplitude. */
    assert_int_equal(reb_spectrum_peak(amp, nb, df, 20.0, 400.0, &k, &v), REB_OK);
    if (fabs((double)k * df - f) > df) fail_msg("line at %.4f Hz, expected %.4f +/- %.4f", (double)k * df, f, df);
    print_message("line at %.4f Hz: amplitude %.6f, expected %.6f (%+.3f %%)\n", (double)k * df, v, expect, 100.0 * (v / expect - 1.0));
    if (fabs(v / expect - 1.0) > 0.02) fail_msg("line amplitude %.6f, expected %.6f", v, expect);
}

static void test_am_magnitude_and_squared(void **state)
{
    (void)state;
    const size_t n = AM_N, nb = reb_spectrum_len(AM_N);
    double *x = test_calloc_d(n), *env = test_calloc_d(n), *amp = test_calloc_d(nb);
    am_signal(x, n, AM_FC, AM_FM, AM_M, 1.0);
    reb_envelope_config cfg = reb_envelope_config_default(n, AM_FS);
    reb_envelope *e = NULL;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, x, env, amp), REB_OK);
    double df = reb_envelope_df_hz(e);
    reb_filter *hp = NULL, *lp = NULL;
    assert_int_equal(reb_filter_create(&hp, REB_FILTER_HIGHPASS, 4, 2000.0, AM_FS, 1), REB_OK);
    assert_int_equal(reb_filter_create(&lp, REB_FILTER_LOWPASS, 4, 500.0, AM_FS, 1), REB_OK);
    double ghp = pow(reb_filter_gain(hp, AM_FC), 2.0), glp = pow(reb_filter_gain(lp, AM_FM), 2.0);
    double glp2 = pow(reb_filter_gain(lp, 2.0 * AM_FM), 2.0);
    check_line(amp, nb, df, AM_FM, ghp * glp * AM_M);
    /* Mean removed: no DC line. */
    assert_true(amp[0] < 1e-3);
    reb_envelope_destroy(e);

    cfg.kind = REB_ENVELOPE_SQUARED;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, x, NULL, amp), REB_OK);
    check_line(amp, nb, df, AM_FM, ghp * ghp * glp * 2.0 * AM_M);
    assert_true(fabs(amp[164] / (ghp * ghp * glp2 * AM_M * AM_M / 2.0) - 1.0) < 0.02);

    /* The line finder on the same spectrum: fundamental and second harmonic. */
    reb_line lines[3];
    reb_line_config lc = reb_line_config_default();
    double f_fault = AM_FM;
    assert_int_equal(reb_lines_find(amp, nb, df, &f_fault, 1, &lc, lines), REB_OK);
    assert_int_equal(lines[0].bin, 82);
    assert_true(fabs(lines[0].f_interp - AM_FM) < 0.5 * df);
    assert_true(lines[0].prominence > 100.0);
    assert_int_equal(lines[1].bin, 164);
    assert_int_equal(lines[1].harmonic, 2);
    reb_envelope_destroy(e);
    reb_filter_destroy(hp);
    reb_filter_destroy(lp);
    free(x);
    free(env);
    free(amp);
}

static void test_am_flattop_off_bin(void **state)
{
    (void)state;
    /* 1 s record: 81.33 Hz lies 0.33 bin off; the flat-top envelope spectrum still reads 0.4. */
    const size_t n = 25000, nb = reb_spectrum_len(n);
    double *x = test_calloc_d(n), *amp = test_calloc_d(nb);
    am_signal(x, n, AM_FC, AM_FM, AM_M, 1.0);
    reb_envelope_config cfg = reb_envelope_config_default(n, AM_FS);
    cfg.window = REB_WINDOW_FLATTOP;
    reb_envelope *e = NULL;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, x, NULL, amp), REB_OK);
    check_line(amp, nb, 1.0, AM_FM, AM_M);
    reb_envelope_destroy(e);
    free(x);
    free(amp);
}

static void test_band_pass(void **state)
{
    (void)state;
    /* Two AM components; the 4-8 kHz band keeps the 6 kHz one (81.33 Hz) and rejects the
     * 10.5 kHz one (123.4 Hz): its line drops by the stop-band gain. */
    const size_t n = AM_N, nb = reb_spectrum_len(AM_N);
    double *x = test_calloc_d(n), *amp = test_calloc_d(nb);
    am_signal(x, n, AM_FC, AM_FM, AM_M, 1.0);
    am_signal(x, n, 10500.0, 123.4, 0.5, 1.0);
    reb_envelope_config cfg = reb_envelope_config_default(n, AM_FS);
    cfg.hp_hz = 4000.0;
    cfg.bp_hi_hz = 8000.0;
    reb_envelope *e = NULL;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, x, NULL, amp), REB_OK);
    double df = reb_envelope_df_hz(e);
    /* Expected as derived above, with the band's filtfilt gain at the carrier (the sidebands
     * fc +/- fm see gains within 1 % of it, which the 2 % tolerance covers). */
    reb_filter *hp = NULL, *lpb = NULL, *lpe = NULL;
    assert_int_equal(reb_filter_create(&hp, REB_FILTER_HIGHPASS, 4, 4000.0, AM_FS, 1), REB_OK);
    assert_int_equal(reb_filter_create(&lpb, REB_FILTER_LOWPASS, 4, 8000.0, AM_FS, 1), REB_OK);
    assert_int_equal(reb_filter_create(&lpe, REB_FILTER_LOWPASS, 4, 500.0, AM_FS, 1), REB_OK);
    double g = pow(reb_filter_gain(hp, AM_FC) * reb_filter_gain(lpb, AM_FC), 2.0) *
               pow(reb_filter_gain(lpe, AM_FM), 2.0);
    check_line(amp, nb, df, AM_FM, AM_M * g);
    reb_filter_destroy(hp);
    reb_filter_destroy(lpb);
    reb_filter_destroy(lpe);
    size_t k;
    double v;
    assert_int_equal(reb_spectrum_peak(amp, nb, df, 120.0, 127.0, &k, &v), REB_OK);
    if (v > 0.02) fail_msg("rejected band still gives a line of %g", v);
    reb_envelope_destroy(e);
    free(x);
    free(amp);
}

/* The record's first sample at the start of an impact, as in every generated signal (the first
 * pulse starts at t = 0): the Hilbert envelope's very first sample is small (2.1 against a level of
 * about 21 in the reference case), and an odd (point-symmetric) extension of the envelope about it
 * made the low-passed envelope start at that value: the dip at t = 0 of the paper's Fig. 15 as drawn
 * before. The envelope low-pass now mirrors its input at the ends (envelope.h), so the first 8 ms
 * (four low-pass periods) stay above half the record's mean envelope (measured: minimum 17.2
 * against a mean of 18.6; the odd extension gave 2.1). */
static void test_edge_at_impact(void **state)
{
    (void)state;
    reb_gen_config gc = reb_gen_config_default();
    double *pulse = NULL;
    size_t np = 0, n_imp = 0;
    assert_int_equal(reb_pulse_builtin(gc.fs_hz, &pulse, &np), REB_OK);
    reb_synth *s = NULL;
    assert_int_equal(reb_synth_create(&s, &gc, pulse, np), REB_OK);
    size_t ng = reb_synth_length(s);
    double *g = test_calloc_d(ng), *genv = test_calloc_d(ng);
    assert_int_equal(reb_synth_run(s, g, NULL, NULL, NULL, 0, &n_imp), REB_OK);
    reb_synth_destroy(s);
    free(pulse);
    reb_envelope_config gcfg = reb_envelope_config_default(ng, gc.fs_hz);
    gcfg.remove_mean = 0;
    reb_envelope *ge = NULL;
    assert_int_equal(reb_envelope_create(&ge, &gcfg), REB_OK);
    assert_int_equal(reb_envelope_execute(ge, g, genv), REB_OK);
    double mean = 0.0, lo = INFINITY;
    for (size_t i = 0; i < ng; i++) mean += genv[i] / (double)ng;
    for (size_t i = 0; i < 200; i++) lo = fmin(lo, genv[i]);
    print_message("generated signal: envelope minimum %.3f over the first 8 ms, mean %.3f\n", lo, mean);
    if (lo < 0.5 * mean) fail_msg("envelope dips to %g at the record start (mean %g)", lo, mean);
    reb_envelope_destroy(ge);
    free(g);
    free(genv);

    /* A train of decaying 6 kHz bursts, one every 307 samples, 81 periods, the first at sample 0:
     * exactly periodic, so only the filters' end extensions can make the first and last periods
     * differ from a middle one. Past two low-pass periods (100 samples) they agree within 1 % of
     * the envelope peak; at the onset itself the mirror extension sees a burst before t = 0 where
     * the middle period sees the previous tail, so there only the range is checked. */
    const size_t per = 307, n = 81 * per, mid = 40 * per;
    double *x = test_calloc_d(n), *env = test_calloc_d(n), *amp = test_calloc_d(reb_spectrum_len(n));
    double *amp2 = test_calloc_d(reb_spectrum_len(n));
    for (size_t i = 0; i < n; i++) {
        double u = (double)(i % per) / AM_FS;
        x[i] = exp(-u / 0.002) * sin(2.0 * PI * AM_FC * u);
    }
    reb_envelope_config cfg = reb_envelope_config_default(n, AM_FS);
    cfg.remove_mean = 0;
    reb_envelope *e = NULL;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, x, env, amp), REB_OK);
    double top = 0.0, bottom = 0.0, dev_start = 0.0, dev_end = 0.0;
    for (size_t i = 0; i < per; i++) top = fmax(top, env[mid + i]);
    for (size_t i = 0; i < per; i++) bottom = fmin(bottom, env[mid + i]); /* low-pass ringing, < 0 */
    for (size_t i = 0; i < per; i++) {
        /* Within the middle period's range below, the bursts' |z| <= 1 above. */
        assert_true(env[i] > bottom - 0.01 && env[i] < 1.0);
        if (i < 100) continue;
        dev_start = fmax(dev_start, fabs(env[i] - env[mid + i]));
        if (i + 100 < per) dev_end = fmax(dev_end, fabs(env[n - per + i] - env[mid + i]));
    }
    print_message("burst train: envelope peak %.4f, first period off by %.3g %%, last by %.3g %%\n", top,
                  100.0 * dev_start / top, 100.0 * dev_end / top);
    if (dev_start > 0.01 * top || dev_end > 0.01 * top)
        fail_msg("end periods off by %g / %g of %g", dev_start, dev_end, top);
    /* Interior periods repeat (measured 9e-8): the reference itself is clean. */
    double rep = 0.0;
    for (size_t i = 0; i < per; i++) rep = fmax(rep, fabs(env[mid + per + i] - env[mid + i]));
    print_message("middle periods differ by %.3g\n", rep);
    assert_true(rep < 1e-6 * top);
    /* The spectrum with and without a caller envelope buffer agree bit for bit, and equal the
     * one-sided spectrum of the returned envelope (spectrum.h scaling), also with a window. */
    assert_int_equal(reb_envelope_spectrum(e, x, NULL, amp2), REB_OK);
    assert_memory_equal(amp, amp2, reb_spectrum_len(n) * sizeof *amp);
    assert_int_equal(reb_spectrum_amplitude(env, n, REB_WINDOW_NONE, amp2), REB_OK);
    for (size_t k = 0; k < reb_spectrum_len(n); k++) assert_true(fabs(amp[k] - amp2[k]) < 1e-12 * top);
    reb_envelope_destroy(e);
    cfg.window = REB_WINDOW_HANN;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, x, env, amp), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, x, NULL, amp2), REB_OK);
    assert_memory_equal(amp, amp2, reb_spectrum_len(n) * sizeof *amp);
    assert_int_equal(reb_spectrum_amplitude(env, n, REB_WINDOW_HANN, amp2), REB_OK);
    for (size_t k = 0; k < reb_spectrum_len(n); k++) assert_true(fabs(amp[k] - amp2[k]) < 1e-12 * top);
    reb_envelope_destroy(e);
    free(x);
    free(env);
    free(amp);
    free(amp2);
}

/* Every block of a filtfilt run recomputed alone from its input x and the checkpoints equals what
 * the run wrote (y); u: scratch of REB__FBLK. */
static void assert_blocks_recomputed(const reb_filter *f, const reb__ckpt *ck, const double *x, const double *y,
                                     size_t n, double *u)
{
    for (size_t b = 0; b * REB__FBLK < n; b++) {
        size_t j0 = b * REB__FBLK, len = j0 + REB__FBLK < n ? REB__FBLK : n - j0;
        memcpy(u, x + j0, len * sizeof *u);
        reb__filtfilt_block(f, ck, b, u, len);
        assert_memory_equal(u, y + j0, len * sizeof *u);
    }
}

/* The same with the full blocks recomputed `lanes` at a time (reb__filtfilt_blocks); u: scratch of
 * REB__LANES x REB__FBLK. */
static void assert_blocks_in_lanes(const reb_filter *f, const reb__ckpt *ck, const double *x, const double *y,
                                   size_t n, double *u, int lanes)
{
    const size_t full = n / REB__FBLK;
    for (size_t b = 0; b < full; b += (size_t)lanes) {
        double *ub[REB__LANES];
        const int m = full - b < (size_t)lanes ? (int)(full - b) : lanes;
        for (int l = 0; l < m; l++) {
            ub[l] = u + (size_t)l * REB__FBLK;
            memcpy(ub[l], x + (b + (size_t)l) * REB__FBLK, REB__FBLK * sizeof *u);
        }
        reb__filtfilt_blocks(f, ck, b, ub, REB__FBLK, m);
        for (int l = 0; l < m; l++) assert_memory_equal(ub[l], y + (b + (size_t)l) * REB__FBLK, REB__FBLK * sizeof *u);
    }
}

/* Segmented passes (envelope.c): a record of 2^17 samples or more runs in segments of 2^16 with
 * warmed-up states. Against the same filter run as one recursion: equal to rounding, i.e. apart by
 * at most twice what a change of the input by one ulp per sample does to the one recursion (the
 * recursions carry rounding: poles near 1 amplify it; a too short warm-up would show as a step at
 * each segment start, orders of magnitude above that); the same bits at 1 and 2
 * threads; and every block recomputed from the checkpoints equals the run. A record with a strong
 * slow component (the high-pass removes 1000 times its output), high-pass and low-pass, orders 4
 * and 3, odd and even extensions, a low-pass cut-off of 60 Hz at 25 kHz (a long warm-up: some
 * 13500 samples of a 65536-sample segment). */
static void test_filtfilt_segments(void **state)
{
    (void)state;
    const size_t n = 5 * ((size_t)1 << 16) + 54321, nb = (n + REB__FBLK - 1) / REB__FBLK;
    double *x = test_calloc_d(n), *y1 = test_calloc_d(n), *y2 = test_calloc_d(n), *y3 = test_calloc_d(n),
           *u = test_calloc_d(REB__LANES * REB__FBLK);
    for (size_t i = 0; i < n; i++)
        x[i] = 1000.0 * sin(0.00123 * (double)i) + sin(1.3 * (double)i) + 0.3 * cos(2.7 * (double)i) +
               0.01 * (double)(i % 11);
    reb__fstate *fw = calloc(nb, sizeof *fw), *bw = calloc(nb, sizeof *bw), *fw2 = calloc(nb, sizeof *fw2),
                *bw2 = calloc(nb, sizeof *bw2);
    assert_non_null(fw);
    assert_non_null(bw);
    assert_non_null(fw2);
    assert_non_null(bw2);
    reb__ckpt ck = {REB__FBLK, fw, bw};
    const struct {
        reb_filter_kind kind;
        int order;
        double fc;
        int even;
    } cases[5] = {{REB_FILTER_HIGHPASS, 4, 2000.0, 0}, {REB_FILTER_LOWPASS, 4, 500.0, 1}, {REB_FILTER_HIGHPASS, 3, 2000.0, 0},
                  {REB_FILTER_LOWPASS, 3, 500.0, 0}, {REB_FILTER_LOWPASS, 4, 60.0, 1}};
    for (int c = 0; c < 5; c++) {
        reb_filter *f = NULL;
        assert_int_equal(reb_filter_create(&f, cases[c].kind, cases[c].order, cases[c].fc, 25000.0, n), REB_OK);
        if (cases[c].even) reb__filter_set_even(f);
        reb__filter_set_segments(f, 0);
        assert_int_equal(reb__filtfilt_run(f, x, y1, n, 2, NULL), REB_OK);
        reb__filter_set_segments(f, 1);
        assert_int_equal(reb__filtfilt_run(f, x, y2, n, 1, NULL), REB_OK);
        memcpy(y3, x, n * sizeof *x);
        assert_int_equal(reb__filtfilt_run(f, y3, y3, n, 2, &ck), REB_OK); /* in place, two threads */
        assert_memory_equal(y2, y3, n * sizeof *y2);
        double range = 0.0, diff = 0.0;
        for (size_t i = 0; i < n; i++) {
            range = fmax(range, fabs(y1[i]));
            diff = fmax(diff, fabs(y2[i] - y1[i]));
        }
        /* the rounding scale: the one recursion on the input moved by one ulp per sample */
        for (size_t i = 0; i < n; i++) y3[i] = nextafter(x[i], i % 2 ? INFINITY : -INFINITY);
        reb__filter_set_segments(f, 0);
        assert_int_equal(reb__filtfilt_run(f, y3, y3, n, 1, NULL), REB_OK);
        reb__filter_set_segments(f, 1);
        double ulp = 0.0;
        for (size_t i = 0; i < n; i++) ulp = fmax(ulp, fabs(y3[i] - y1[i]));
        print_message("filter case %d: segmented - one recursion = %.3g, one-ulp input change = %.3g (output range %.4g)\n",
                      c, diff / range, ulp / range, range);
        assert_true(diff <= 2.0 * ulp);
        assert_blocks_recomputed(f, &ck, x, y2, n, u);
        /* Segments side by side in 1 .. REB__LANES lanes (groups 4 + 1, 3 + 2, 2 + 2 + 1, alone):
         * the same bits and the same checkpoints, on one and two threads. */
        memcpy(fw2, fw, nb * sizeof *fw);
        memcpy(bw2, bw, nb * sizeof *bw);
        for (int lanes = 1; lanes <= REB__LANES; lanes++) {
            reb__filter_set_lanes(f, lanes);
            memset(fw, 0, nb * sizeof *fw);
            memset(bw, 0, nb * sizeof *bw);
            assert_int_equal(reb__filtfilt_run(f, x, y3, n, (unsigned)(1 + lanes % 2), &ck), REB_OK);
            assert_memory_equal(y2, y3, n * sizeof *y2);
            assert_memory_equal(fw, fw2, nb * sizeof *fw);
            assert_memory_equal(bw, bw2, nb * sizeof *bw);
            assert_blocks_in_lanes(f, &ck, x, y2, n, u, lanes);
        }
        reb_filter_destroy(f);
    }
    free(fw);
    free(bw);
    free(fw2);
    free(bw2);
    free(x);
    free(y1);
    free(y2);
    free(y3);
    free(u);
}

/* The lanes of envelope.c (reb__filter_span_lanes) against each lane alone (reb__filter_span): the
 * same output and final states bit for bit, for orders 1 .. 16 (odd: a first-order section, alone
 * in its sweep), high-pass and low-pass, 1 .. REB__LANES lanes, lengths 1 .. 1000, forward and
 * backward, apart and in place, each lane with its own input and starting states. */
static void test_filter_lanes(void **state)
{
    (void)state;
    enum { N = 1000 };
    const size_t lens[4] = {1, 2, 37, N};
    double *x = test_calloc_d(REB__LANES * N), *ref = test_calloc_d(REB__LANES * N), *y = test_calloc_d(REB__LANES * N);
    for (size_t i = 0; i < REB__LANES * N; i++)
        x[i] = sin(0.0123 * (double)i) + 0.3 * cos(1.7 * (double)i) + 1e-3 * (double)(i % 17) - 0.5 * (double)(i / N);
    int cases = 0;
    for (int order = 1; order <= 16; order++)
        for (int kind = 0; kind < 2; kind++) {
            reb_filter *f = NULL;
            assert_int_equal(reb_filter_create(&f, kind ? REB_FILTER_LOWPASS : REB_FILTER_HIGHPASS, order,
                                               kind ? 500.0 : 2000.0, 25000.0, N),
                             REB_OK);
            for (int lanes = 1; lanes <= REB__LANES; lanes++)
                for (int li = 0; li < 4; li++)
                    for (int back = 0; back < 2; back++)
                        for (int inplace = 0; inplace < 2; inplace++) {
                            const size_t len = lens[li];
                            double z0[REB__LANES][REB__FSEC][2], z1[REB__LANES][REB__FSEC][2], (*zl[REB__LANES])[2];
                            const double *in[REB__LANES];
                            double *out[REB__LANES];
                            for (int l = 0; l < REB__LANES; l++)
                                for (int s = 0; s < REB__FSEC; s++)
                                    for (int c = 0; c < 2; c++)
                                        z0[l][s][c] = z1[l][s][c] = 0.1 * (l + 1) * sin(1.0 + s + 0.5 * c + order);
                            for (int l = 0; l < lanes; l++) {
                                const double *xl = x + (size_t)l * N;
                                reb__filter_span(f, z0[l], xl, ref + (size_t)l * N, len, back);
                                zl[l] = z1[l];
                                out[l] = y + (size_t)l * N;
                                if (inplace) memcpy(out[l], xl, len * sizeof *xl);
                                in[l] = inplace ? out[l] : xl;
                            }
                            for (int l = lanes; l < REB__LANES; l++) zl[l] = z1[l];
                            reb__filter_span_lanes(f, zl, in, out, len, back, lanes);
                            for (int l = 0; l < lanes; l++)
                                assert_memory_equal(out[l], ref + (size_t)l * N, len * sizeof *y);
                            assert_memory_equal(z0, z1, sizeof z0); /* lanes beyond `lanes` untouched too */
                            cases++;
                        }
            reb_filter_destroy(f);
        }
    print_message("%d lane cases bit for bit equal to the lanes alone\n", cases);
    free(x);
    free(ref);
    free(y);
}

/* The pass machinery of the pipeline (analysis_internal.h): two threads give the same bits as one,
 * and every block recomputed from the checkpoints alone equals what the whole run wrote. Orders 4
 * (two biquads), 3 (a biquad and a first-order section) and 8; odd and even (mirror) extensions. */
static void test_filtfilt_threads_and_blocks(void **state)
{
    (void)state;
    const size_t n = 3 * REB__FBLK + 12345, nb = (n + REB__FBLK - 1) / REB__FBLK;
    double *x = test_calloc_d(n), *y1 = test_calloc_d(n), *y2 = test_calloc_d(n), *u = test_calloc_d(REB__FBLK);
    for (size_t i = 0; i < n; i++) x[i] = sin(0.0123 * (double)i) + 0.3 * cos(1.7 * (double)i) + 0.01 * (double)(i % 11);
    reb__fstate *fw = calloc(nb, sizeof *fw), *bw = calloc(nb, sizeof *bw);
    assert_non_null(fw);
    assert_non_null(bw);
    reb__ckpt ck = {REB__FBLK, fw, bw};
    const int orders[3] = {4, 3, 8};
    for (int k = 0; k < 6; k++) {
        reb_filter *f = NULL;
        assert_int_equal(reb_filter_create(&f, k % 2 ? REB_FILTER_LOWPASS : REB_FILTER_HIGHPASS, orders[k / 2],
                                           k % 2 ? 500.0 : 2000.0, 25000.0, n),
                         REB_OK);
        if (k % 2) reb__filter_set_even(f);
        assert_int_equal(reb__filtfilt_run(f, x, y1, n, 1, NULL), REB_OK);
        memcpy(y2, x, n * sizeof *x);
        assert_int_equal(reb__filtfilt_run(f, y2, y2, n, 2, &ck), REB_OK); /* in place, two threads */
        assert_memory_equal(y1, y2, n * sizeof *y1);
        assert_blocks_recomputed(f, &ck, x, y1, n, u);
        reb_filter_destroy(f);
    }
    free(fw);
    free(bw);
    free(x);
    free(y1);
    free(y2);
    free(u);
}

/* The envelope chain with a kept copy of the band-selected record (the pipeline's short records)
 * and recomputing it block by block (long records, the public object): the same bits, at 1 and 2
 * threads, with a band-pass (two filters recomputed) and squared. */
typedef struct {
    const double *x;
} keep_src;

static int keep_fill(void *ctx, size_t j0, size_t len, double *out, unsigned worker)
{
    (void)worker;
    memcpy(out, ((const keep_src *)ctx)->x + j0, len * sizeof *out);
    return REB_OK;
}

static void test_envchain_keep(void **state)
{
    (void)state;
    const size_t n = 5 * REB__FBLK + 4321;
    double *x = test_calloc_d(n);
    for (size_t i = 0; i < n; i++)
        x[i] = sin(0.9 * (double)i) * (1.0 + 0.5 * cos(0.004 * (double)i)) + 0.2 * sin(0.05 * (double)i);
    keep_src ks = {x};
    reb__source src = {keep_fill, &ks};
    double *keep = test_calloc_d(n);
    for (int v = 0; v < 4; v++) {
        reb_envelope_config c = reb_envelope_config_default(n, 25000.0);
        if (v & 1) c.bp_hi_hz = 6000.0;
        if (v & 2) c.kind = REB_ENVELOPE_SQUARED;
        double *amp[4], *buf[4];
        for (int r = 0; r < 4; r++) {
            reb__envchain *e = NULL;
            const unsigned threads = r % 2 ? 2 : 1;
            assert_int_equal(reb__envchain_create(&e, &c, threads, r >= 2 ? keep : NULL), REB_OK);
            buf[r] = test_calloc_d(n + 2);
            amp[r] = test_calloc_d(n / 2 + 1);
            assert_int_equal(reb__envchain_run(e, &src, buf[r], amp[r], threads, NULL), REB_OK);
            reb__envchain_destroy(e);
        }
        for (int r = 1; r < 4; r++) assert_memory_equal(amp[0], amp[r], (n / 2 + 1) * sizeof *amp[0]);
        double peak = 0.0;
        for (size_t k = 1; k < n / 2 + 1; k++) peak = fmax(peak, amp[0][k]);
        assert_true(peak > 0.01); /* the 0.004 rad/sample modulation is there: not a vacuous comparison */
        for (int r = 0; r < 4; r++) {
            free(buf[r]);
            free(amp[r]);
        }
    }
    free(keep);
    free(x);
}

static void test_invalid(void **state)
{
    (void)state;
    reb_envelope *e = NULL;
    reb_envelope_config cfg = reb_envelope_config_default(1000, 25000.0);
    struct { double *field; double value; } bad[] = {
        {&cfg.hp_hz, 12500.0}, {&cfg.hp_hz, -1.0}, {&cfg.lp_hz, 13000.0}, {&cfg.bp_hi_hz, 1000.0},
        {&cfg.bp_hi_hz, 12500.0}, {&cfg.fs_hz, 0.0}, {&cfg.hp_hz, NAN},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        double keep = *bad[i].field;
        *bad[i].field = bad[i].value;
        reb_clear_error();
        assert_int_equal(reb_envelope_create(&e, &cfg), REB_EINVAL);
        assert_null(e);
        assert_true(strlen(reb_last_error()) > 0);
        *bad[i].field = keep;
    }
    cfg.n = 0;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_EINVAL);
    cfg.n = 1000;
    cfg.order = 0;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_EINVAL);
    cfg.order = 4;
    assert_int_equal(reb_envelope_create(&e, &cfg), REB_OK);
    double *x = test_calloc_d(1000), *env = test_calloc_d(1000);
    x[17] = NAN;
    reb_clear_error();
    assert_int_equal(reb_envelope_execute(e, x, env), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "17"));
    /* Finite but huge samples: |z|^2 overflows; an error, not an infinite spectrum. */
    for (size_t i = 0; i < 1000; i++) x[i] = (i % 2 ? -1e300 : 1e300);
    reb_clear_error();
    assert_int_equal(reb_envelope_execute(e, x, env), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "overflows"));
    double amp_huge[501];
    assert_int_equal(reb_envelope_spectrum(e, x, NULL, amp_huge), REB_EINVAL);
    reb_envelope_destroy(e);
    reb_envelope_destroy(NULL);

    reb_filter *f = NULL;
    assert_int_equal(reb_filter_create(&f, REB_FILTER_LOWPASS, 4, 12500.0, 25000.0, 10), REB_EINVAL);
    assert_int_equal(reb_filter_create(&f, REB_FILTER_LOWPASS, 17, 100.0, 25000.0, 10), REB_EINVAL);
    assert_int_equal(reb_filter_create(&f, REB_FILTER_LOWPASS, 4, 100.0, 25000.0, 10), REB_OK);
    assert_int_equal(reb_filter_filtfilt(f, x, env, 11), REB_EINVAL);
    assert_int_equal(reb_filter_filtfilt(f, x, env, 0), REB_EINVAL);
    reb_filter_destroy(f);

    reb_line lines[3];
    reb_line_config lc = reb_line_config_default();
    double bad_f = -3.0;
    reb_clear_error();
    assert_int_equal(reb_lines_find(env, 10, 1.0, &bad_f, 1, &lc, lines), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
    size_t k;
    assert_int_equal(reb_spectrum_peak(env, 10, 1.0, 20.0, 30.0, &k, NULL), REB_ENODATA);
    free(x);
    free(env);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_butterworth_design),
        cmocka_unit_test(test_filtfilt_zero_phase),
        cmocka_unit_test(test_am_magnitude_and_squared),
        cmocka_unit_test(test_am_flattop_off_bin),
        cmocka_unit_test(test_band_pass),
        cmocka_unit_test(test_edge_at_impact),
        cmocka_unit_test(test_filtfilt_threads_and_blocks),
        cmocka_unit_test(test_filtfilt_segments),
        cmocka_unit_test(test_filter_lanes),
        cmocka_unit_test(test_envchain_keep),
        cmocka_unit_test(test_invalid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
