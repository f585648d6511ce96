/* One-sided amplitude spectrum: exact-bin amplitudes, Parseval with the documented scaling,
 * windows, Welch averages, invalid arguments.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rebsim/error.h"
#include "rebsim/spectrum.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846

/* Even, odd and prime lengths. */
static const size_t lengths[] = {1000, 999, 997, 4096, 2};

static void test_len(void **state)
{
    (void)state;
    assert_int_equal(reb_spectrum_len(0), 0);
    assert_int_equal(reb_spectrum_len(1), 1);
    assert_int_equal(reb_spectrum_len(1000), 501);
    assert_int_equal(reb_spectrum_len(999), 500);
}

static void test_sine_exact_bin(void **state)
{
    (void)state;
    const double a = 2.385, fs = 25000.0;
    for (size_t li = 0; li < sizeof lengths / sizeof *lengths; li++) {
        size_t n = lengths[li];
        if (n < 8) continue;
        size_t k0 = n / 7;
        double *x = test_calloc_d(n), *amp = test_calloc_d(reb_spectrum_len(n));
        for (size_t i = 0; i < n; i++)
            x[i] = a * sin(2.0 * PI * (double)k0 * (double)i / (double)n + 0.3);
        reb_spectrum_config cfg = reb_spectrum_config_default(n, fs);
        reb_spectrum *s = NULL;
        assert_int_equal(reb_spectrum_create(&s, &cfg), REB_OK);
        assert_true(fabs(reb_spectrum_df_hz(s) - fs / (double)n) < 1e-12);
        assert_int_equal(reb_spectrum_execute(s, x, amp), REB_OK);
        assert_true(fabs(amp[k0] - a) < 1e-9);
        for (size_t k = 0; k < reb_spectrum_len(n); k++)
            if (k != k0) assert_true(amp[k] < 1e-9);
        reb_spectrum_destroy(s);

        /* Hann window with coherent-gain correction: the same peak. */
        assert_int_equal(reb_spectrum_amplitude(x, n, REB_WINDOW_HANN, amp), REB_OK);
        assert_true(fabs(amp[k0] - a) < 1e-9);
        free(x);
        free(amp);
    }
}

static void test_dc_and_nyquist_not_doubled(void **state)
{
    (void)state;
    size_t n = 1024;
    double *x = test_calloc_d(n), *amp = test_calloc_d(reb_spectrum_len(n));
    for (size_t i = 0; i < n; i++) x[i] = 1.7 + ((i % 2) ? -0.9 : 0.9);
    assert_int_equal(reb_spectrum_amplitude(x, n, REB_WINDOW_NONE, amp), REB_OK);
    assert_true(fabs(amp[0] - 1.7) < 1e-12);
    assert_true(fabs(amp[n / 2] - 0.9) < 1e-12);
    free(x);
    free(amp);
}

static double parseval_sum(const double *amp, size_t n)
{
    size_t nb = reb_spectrum_len(n);
    double s = amp[0] * amp[0];
    for (size_t k = 1; k < nb; k++) {
        int nyq = (n % 2 == 0 && k == n / 2);
        s += nyq ? amp[k] * amp[k] : 0.5 * amp[k] * amp[k];
    }
    return s;
}

static void test_parseval(void **state)
{
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 20220613);
    for (size_t li = 0; li < sizeof lengths / sizeof *lengths; li++) {
        size_t n = lengths[li];
        double *x = test_calloc_d(n), *amp = test_calloc_d(reb_spectrum_len(n));
        double ms = 0.0;
        for (size_t i = 0; i < n; i++) {
            x[i] = 0.4 + gsl_ran_gaussian(r, 1.3);
            ms += x[i] * x[i];
        }
        ms /= (double)n;
        assert_int_equal(reb_spectrum_amplitude(x, n, REB_WINDOW_NONE, amp), REB_OK);
        double sp = parseval_sum(amp, n);
        if (fabs(sp - ms) > 1e-12 * ms) fail_msg("n=%zu: mean square %.15g, spectrum %.15g", n, ms, sp);
        free(x);
        free(amp);
    }
    gsl_rng_free(r);
}

static void test_complex_phase(void **state)
{
    (void)state;
    size_t n = 999, k0 = 37;
    double phi = 0.813, a = 2.385;
    double *x = test_calloc_d(n), *amp = test_calloc_d(500);
    double *re = test_calloc_d(500), *im = test_calloc_d(500);
    for (size_t i = 0; i < n; i++) x[i] = a * cos(2.0 * PI * (double)(k0 * i) / (double)n + phi);
    reb_spectrum_config cfg = reb_spectrum_config_default(n, 1.0);
    reb_spectrum *s = NULL;
    assert_int_equal(reb_spectrum_create(&s, &cfg), REB_OK);
    assert_int_equal(reb_spectrum_execute_complex(s, x, amp, re, im), REB_OK);
    assert_true(fabs(re[k0] - a * cos(phi)) < 1e-9);
    assert_true(fabs(im[k0] - a * sin(phi)) < 1e-9);
    reb_spectrum_destroy(s);
    free(x);
    free(amp);
    free(re);
    free(im);
}

static void test_flattop_off_bin(void **state)
{
    (void)state;
    /* Flat-top: a sine anywhere between bins reads its amplitude within 0.02 dB (0.23 %). */
    size_t n = 4096;
    double *x = test_calloc_d(n), *amp = test_calloc_d(reb_spectrum_len(n));
    for (double frac = 0.0; frac <= 0.5; frac += 0.125) {
        double kf = 301.0 + frac;
        for (size_t i = 0; i < n; i++) x[i] = 2.385 * sin(2.0 * PI * kf * (double)i / (double)n);
        assert_int_equal(reb_spectrum_amplitude(x, n, REB_WINDOW_FLATTOP, amp), REB_OK);
        double pk = 0.0;
        for (size_t k = 295; k < 308; k++) pk = fmax(pk, amp[k]);
        if (fabs(20.0 * log10(pk / 2.385)) > 0.02) fail_msg("offset %.3f bin: peak %.6f", frac, pk);
    }
    free(x);
    free(amp);
}

static void test_welch(void **state)
{
    (void)state;
    size_t n = 50000, seg = 1000;
    double fs = 25000.0, a = 2.385, f = 40.0 * fs / (double)seg; /* bin 40 of a segment */
    double *x = test_calloc_d(n), *out = test_calloc_d(reb_spectrum_len(seg));
    for (size_t i = 0; i < n; i++) x[i] = a * sin(2.0 * PI * f * (double)i / fs + 1.1);
    reb_welch_config cfg = reb_welch_config_default(seg, fs);
    reb_welch *w = NULL;
    size_t m = 0;
    assert_int_equal(reb_welch_create(&w, &cfg), REB_OK);
    assert_int_equal(reb_welch_execute(w, x, n, out, &m), REB_OK);
    assert_int_equal(m, (n - seg) / (seg / 2) + 1);
    assert_true(fabs(out[40] - a) < 1e-9);
    reb_welch_destroy(w);

    /* PSD, one segment, no window: Parseval exactly. */
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 7);
    double ms = 0.0;
    for (size_t i = 0; i < seg; i++) {
        x[i] = gsl_ran_gaussian(r, 0.77);
        ms += x[i] * x[i];
    }
    ms /= (double)seg;
    reb_welch_config pc = {fs, seg, 0, REB_WINDOW_NONE, REB_WELCH_PSD};
    assert_int_equal(reb_welch_create(&w, &pc), REB_OK);
    assert_int_equal(reb_welch_execute(w, x, seg, out, &m), REB_OK);
    double s = 0.0;
    for (size_t k = 0; k < reb_spectrum_len(seg); k++) s += out[k] * fs / (double)seg;
    assert_true(fabs(s - ms) < 1e-12 * ms);
    reb_welch_destroy(w);

    /* PSD with Hann and overlap on white noise of mean square v: mean over bins ~ 2 v / fs
     * (one-sided). 99 half-overlapped segments x 499 bins, about 33000 independent chi2(2)
     * values after the Hann bin correlation (ENBW 1.5): relative std 0.55 %, 4.5 sigma = 2.5 %. */
    ms = 0.0;
    for (size_t i = 0; i < n; i++) {
        x[i] = gsl_ran_gaussian(r, 0.77);
        ms += x[i] * x[i];
    }
    ms /= (double)n;
    pc.window = REB_WINDOW_HANN;
    pc.overlap = seg / 2;
    assert_int_equal(reb_welch_create(&w, &pc), REB_OK);
    assert_int_equal(reb_welch_execute(w, x, n, out, &m), REB_OK);
    s = 0.0;
    for (size_t k = 1; k < seg / 2; k++) s += out[k];
    s /= (double)(seg / 2 - 1);
    double ratio = s / (2.0 * ms / fs);
    print_message("white-noise PSD / (2 mean square / fs) = %.5f\n", ratio);
    if (fabs(ratio - 1.0) > 0.025) fail_msg("white PSD ratio %.5f", ratio);
    reb_welch_destroy(w);
    gsl_rng_free(r);
    free(x);
    free(out);
}

static void test_invalid(void **state)
{
    (void)state;
    reb_spectrum *s = NULL;
    reb_spectrum_config cfg = reb_spectrum_config_default(0, 1000.0);
    reb_clear_error();
    assert_int_equal(reb_spectrum_create(&s, &cfg), REB_EINVAL);
    assert_null(s);
    assert_true(strlen(reb_last_error()) > 0);
    cfg.n = 16;
    cfg.fs_hz = 0.0;
    reb_clear_error();
    assert_int_equal(reb_spectrum_create(&s, &cfg), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
    cfg.fs_hz = NAN;
    assert_int_equal(reb_spectrum_create(&s, &cfg), REB_EINVAL);
    cfg.fs_hz = 1000.0;
    cfg.window = (reb_window)42;
    assert_int_equal(reb_spectrum_create(&s, &cfg), REB_EINVAL);
    cfg.window = REB_WINDOW_NONE;
    assert_int_equal(reb_spectrum_create(&s, &cfg), REB_OK);
    double x[16] = {0}, amp[9];
    x[5] = NAN;
    reb_clear_error();
    assert_int_equal(reb_spectrum_execute(s, x, amp), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "sample 5"));
    reb_spectrum_destroy(s);
    reb_spectrum_destroy(NULL);

    reb_welch *w = NULL;
    reb_welch_config wc = reb_welch_config_default(16, 1000.0);
    wc.overlap = 16;
    reb_clear_error();
    assert_int_equal(reb_welch_create(&w, &wc), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
    wc.overlap = 8;
    wc.segment = 0;
    assert_int_equal(reb_welch_create(&w, &wc), REB_EINVAL);
    wc.segment = 16;
    assert_int_equal(reb_welch_create(&w, &wc), REB_OK);
    reb_clear_error();
    assert_int_equal(reb_welch_execute(w, x, 8, amp, NULL), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
    reb_welch_destroy(w);
    reb_welch_destroy(NULL);
}

/* Two-mode decaying pulse (3.1 kHz and 7.4 kHz resonances), the shape of a measured base pulse. */
static void two_mode_pulse(double *p, size_t n, double fs)
{
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / fs;
        p[i] = exp(-t / 0.0015) * sin(2.0 * PI * 3100.0 * t) + 0.6 * exp(-t / 0.0008) * sin(2.0 * PI * 7400.0 * t);
    }
}

static void test_mask_periodic(void **state)
{
    (void)state;
    /* A signal that repeats the trimmed pulse exactly: binned signal spectrum = mask. */
    const double fs = 25000.0, period = 0.01228; /* 307 samples, 81.4 Hz */
    const size_t nt = 307, reps = 81, n = nt * reps, np = 1000;
    assert_int_equal(reb_mask_len(period, fs), reb_spectrum_len(nt));
    double *pulse = test_calloc_d(np), *x = test_calloc_d(n), *amp = test_calloc_d(reb_spectrum_len(n));
    size_t nm = reb_mask_len(period, fs);
    double *mask = test_calloc_d(nm), *binned = test_calloc_d(nm), df;
    two_mode_pulse(pulse, np, fs);
    for (size_t r = 0; r < reps; r++) memcpy(x + r * nt, pulse, nt * sizeof *x);
    assert_int_equal(reb_mask_compute(pulse, np, fs, period, mask, &df), REB_OK);
    assert_true(fabs(df - fs / 307.0) < 1e-12);
    assert_int_equal(reb_spectrum_amplitude(x, n, REB_WINDOW_NONE, amp), REB_OK);
    reb_mask_report rep;
    assert_int_equal(reb_mask_compare(mask, nm, df, amp, reb_spectrum_len(n), fs / (double)n, NULL,
                                      0, 20.0, binned, &rep), REB_OK);
    for (size_t j = 0; j < nm; j++) assert_true(fabs(binned[j] - mask[j]) < 1e-9 * (mask[j] + 1e-6));
    assert_true(fabs(rep.offset_db) < 1e-9 && rep.max_diff_db < 1e-9);
    assert_true(rep.corr_db > 1.0 - 1e-12);
    assert_int_equal(rep.n_bands_found, 2); /* the two resonances */
    print_message("periodic: %zu bins compared in %zu bands\n", rep.n_compared, rep.n_bands_found);

    /* Jittered impact times (2 %, paper) with the pulse cut at the next impact: the energy moves
     * within a bin; the shape (dB correlation) stays, and the level (energy per period) too. */
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 4819);
    memset(x, 0, n * sizeof *x);
    double t0 = 0.0;
    while (1) {
        double t1 = t0 + period * (1.0 + 0.02 * gsl_ran_gaussian(r, 1.0));
        size_t a = (size_t)round(t0 * fs), b = (size_t)round(t1 * fs);
        if (b > n) break;
        memcpy(x + a, pulse, (b - a) * sizeof *x);
        t0 = t1;
    }
    assert_int_equal(reb_spectrum_amplitude(x, n, REB_WINDOW_NONE, amp), REB_OK);
    reb_band bands[] = {{2000.0, 4500.0}, {6000.0, 9000.0}};
    assert_int_equal(reb_mask_compare(mask, nm, df, amp, reb_spectrum_len(n), fs / (double)n, bands,
                                      2, 20.0, binned, &rep), REB_OK);
    print_message("jittered: offset %.3f dB, mean dev %.3f dB, max dev %.3f dB, corr %.4f (%zu bins)\n",
                  rep.offset_db, rep.mean_dev_db, rep.max_dev_db, rep.corr_db, rep.n_compared);
    assert_true(rep.corr_db > 0.95);
    assert_true(fabs(rep.offset_db) < 1.0);
    gsl_rng_free(r);

    /* Errors. */
    reb_clear_error();
    assert_int_equal(reb_mask_compute(pulse, 0, fs, period, mask, NULL), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
    assert_int_equal(reb_mask_compute(pulse, np, fs, 1e-6, mask, NULL), REB_EINVAL);
    assert_int_equal(reb_mask_compute(pulse, np, 0.0, period, mask, NULL), REB_EINVAL);
    reb_band bad = {5.0, 5.0};
    assert_int_equal(reb_mask_compare(mask, nm, df, amp, 10, 1.0, &bad, 1, 20.0, binned, &rep), REB_EINVAL);
    assert_int_equal(reb_mask_compare(mask, nm, 0.0, amp, 10, 1.0, NULL, 0, 20.0, binned, &rep), REB_EINVAL);
    reb_band far = {1e6, 2e6};
    assert_int_equal(reb_mask_compare(mask, nm, df, amp, 10, 1.0, &far, 1, 20.0, binned, &rep), REB_ENODATA);
    free(pulse);
    free(x);
    free(amp);
    free(mask);
    free(binned);
}

/* The binning of reb_mask_compare (runs of fine bins per mask bin) against the definition: fine
 * bin k adds amp[k]^2 to mask bin round(k df_amp / df_mask), in increasing k; the square roots bit
 * for bit, at spacings whose ratio puts fine bins exactly halfway (ties round away from zero), at
 * irrational-looking ratios and with fine bins beyond the mask. */
static void test_mask_binning_exact(void **state)
{
    (void)state;
    const size_t na = 20011, nm = 97;
    double *amp = test_calloc_d(na), *mask = test_calloc_d(nm), *got = test_calloc_d(nm), *want = test_calloc_d(nm);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 11);
    for (size_t k = 0; k < na; k++) amp[k] = gsl_rng_uniform_pos(r);
    for (size_t j = 0; j < nm; j++) mask[j] = 1.0 + (double)j;
    const double ratios[][2] = {{1.0, 2.0}, {1.0, 4.0}, {0.3, 1.7}, {25000.0 / 1500000.0, 81.43322475570032},
                                {1.0, 1.0}, {3.0, 1.0}, {1.0 / 3.0, 250.0}};
    for (size_t c = 0; c < sizeof ratios / sizeof ratios[0]; c++) {
        const double da = ratios[c][0], dm = ratios[c][1];
        for (size_t j = 0; j < nm; j++) want[j] = 0.0;
        for (size_t k = 0; k < na; k++) {
            const double j = round((double)k * da / dm);
            if (j < (double)nm) want[(size_t)j] += amp[k] * amp[k];
        }
        for (size_t j = 0; j < nm; j++) want[j] = sqrt(want[j]);
        reb_mask_report rep;
        const int rc = reb_mask_compare(mask, nm, dm, amp, na, da, NULL, 0, 200.0, got, &rep);
        assert_true(rc == REB_OK || rc == REB_ENODATA);
        for (size_t j = 0; j < nm; j++)
            if (memcmp(&got[j], &want[j], sizeof got[j]) != 0)
                fail_msg("spacings %g / %g: mask bin %zu is %.17g, the definition gives %.17g", da, dm, j, got[j],
                         want[j]);
    }
    gsl_rng_free(r);
    free(amp);
    free(mask);
    free(got);
    free(want);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_len),
        cmocka_unit_test(test_sine_exact_bin),
        cmocka_unit_test(test_dc_and_nyquist_not_doubled),
        cmocka_unit_test(test_parseval),
        cmocka_unit_test(test_complex_phase),
        cmocka_unit_test(test_flattop_off_bin),
        cmocka_unit_test(test_welch),
        cmocka_unit_test(test_invalid),
        cmocka_unit_test(test_mask_periodic),
        cmocka_unit_test(test_mask_binning_exact),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
