/* Built-in synthetic base pulse (resonance bands, ADC-like values, peak, decay) and the decay time.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rebsim/error.h"
#include "rebsim/pulse.h"
#include "rebsim/spectrum.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static size_t count_distinct(const double *x, size_t n)
{
    double *s = malloc(n * sizeof *s);
    assert_non_null(s);
    memcpy(s, x, n * sizeof *s);
    qsort(s, n, sizeof *s, cmp_double);
    size_t d = n ? 1 : 0;
    for (size_t i = 1; i < n; i++) d += s[i] != s[i - 1];
    free(s);
    return d;
}

/* Index of the largest bin with frequency in [lo, hi]. */
static size_t argmax_band(const double *a, size_t nb, double df, double lo, double hi)
{
    size_t best = 0;
    double v = -1.0;
    for (size_t k = 0; k < nb; k++) {
        double f = (double)k * df;
        if (f >= lo && f <= hi && a[k] > v) {
            v = a[k];
            best = k;
        }
    }
    return best;
}

static double *spectrum_of(const double *x, size_t n, size_t *nb)
{
    *nb = reb_spectrum_len(n);
    double *a = malloc(*nb * sizeof *a);
    assert_non_null(a);
    assert_int_equal(reb_spectrum_amplitude(x, n, REB_WINDOW_NONE, a), REB_OK);
    return a;
}

static void test_builtin_shape(void **state)
{
    (void)state;
    double *x = NULL;
    size_t n = 0;
    const double fs = 25000.0;
    assert_int_equal(reb_pulse_builtin(fs, &x, &n), REB_OK);
    assert_int_equal(n, 12500);
    assert_int_equal(reb_pulse_builtin_length(fs), 12500);

    double peak = 0.0;
    for (size_t i = 0; i < n; i++) peak = fmax(peak, fabs(x[i]));
    printf("built-in pulse: peak %.4f g, %zu distinct values\n", peak, count_distinct(x, n));
    assert_true(peak >= 45.0 && peak <= 55.0);
    assert_true(count_distinct(x, n) > 5600);
    /* Every value is a 24-bit code of the +/-55 g range. */
    const double lsb = 110.0 / 16777216.0;
    for (size_t i = 0; i < n; i += 97) {
        double code = x[i] / lsb;
        assert_true(fabs(code - nearbyint(code)) < 1e-6);
    }

    size_t nb;
    double *a = spectrum_of(x, n, &nb);
    const double df = fs / (double)n;
    /* The one-sided spectrum peaks inside both bands ... */
    size_t k1 = argmax_band(a, nb, df, 1700.0, 2000.0), k2 = argmax_band(a, nb, df, 5000.0, 8000.0);
    printf("band peaks %.1f Hz and %.1f Hz\n", (double)k1 * df, (double)k2 * df);
    assert_true(k1 > 0 && k2 > 0);
    assert_true(a[k1] > a[k1 - 1] && a[k1] > a[k1 + 1]);
    assert_true(a[k2] > a[k2 - 1] && a[k2] > a[k2 + 1]);
    /* ... and these are the two largest local maxima of the spectrum smoothed over 11 bins (22 Hz). */
    double *sm = calloc(nb, sizeof *sm);
    assert_non_null(sm);
    for (size_t k = 5; k + 5 < nb; k++) {
        for (size_t j = k - 5; j <= k + 5; j++) sm[k] += a[j];
        sm[k] /= 11.0;
    }
    double top[2] = {0, 0};
    size_t at[2] = {0, 0};
    for (size_t k = 6; k + 6 < nb; k++) {
        if (!(sm[k] > sm[k - 1] && sm[k] >= sm[k + 1])) continue;
        if (sm[k] > top[0]) {
            top[1] = top[0];
            at[1] = at[0];
            top[0] = sm[k];
            at[0] = k;
        } else if (sm[k] > top[1]) {
            top[1] = sm[k];
            at[1] = k;
        }
    }
    double f0 = (double)at[0] * df, f1 = (double)at[1] * df;
    printf("two largest smoothed maxima: %.1f Hz, %.1f Hz\n", f0, f1);
    int in1 = (f0 >= 1700 && f0 <= 2000) || (f1 >= 1700 && f1 <= 2000);
    int in2 = (f0 >= 5000 && f0 <= 8000) || (f1 >= 5000 && f1 <= 8000);
    assert_true(in1 && in2);

    double decay;
    int decayed = -1;
    assert_int_equal(reb_pulse_decay_time(x, n, fs, 0.0, NULL, &decay, &decayed), REB_OK);
    printf("decay time %.4f s\n", decay);
    assert_true(decayed == 1);
    assert_true(decay >= 0.4 && decay <= 0.6);
    /* With the noise floor of the pulse itself (1 mg RMS) as the pre-hit level: the same answer,
     * because 2 mg lies below the -60 dB threshold. */
    double decay2;
    assert_int_equal(reb_pulse_decay_time(x, n, fs, 1e-3, NULL, &decay2, NULL), REB_OK);
    assert_true(decay2 == decay);
    free(sm);
    free(a);
    free(x);
}

static void test_builtin_deterministic_any_rate(void **state)
{
    (void)state;
    double *x = NULL, *y = NULL;
    size_t n = 0, m = 0;
    assert_int_equal(reb_pulse_builtin(25000.0, &x, &n), REB_OK);
    double *z = malloc(n * sizeof *z);
    assert_non_null(z);
    assert_int_equal(reb_pulse_builtin_fill(25000.0, z, n), REB_OK);
    assert_memory_equal(x, z, n * sizeof *x);
    free(z);
    /* Designed in continuous time: at 48 kHz the same resonances (within one 2 Hz bin). */
    assert_int_equal(reb_pulse_builtin(48000.0, &y, &m), REB_OK);
    assert_int_equal(m, 24000);
    size_t na, nb;
    double *a = spectrum_of(x, n, &na), *b = spectrum_of(y, m, &nb);
    double df = 2.0;
    size_t ka = argmax_band(a, na, df, 1700, 2000), kb = argmax_band(b, nb, df, 1700, 2000);
    assert_true(labs((long)ka - (long)kb) <= 1);
    ka = argmax_band(a, na, df, 5000, 8000);
    kb = argmax_band(b, nb, df, 5000, 8000);
    assert_true(labs((long)ka - (long)kb) <= 1);
    /* The sample at t = 2 ms is the same point of the same curve: 50 vs 96 samples in. Both
     * are quantised with a 6.6 micro-g step and carry independent 1 mg noise. */
    assert_true(fabs(x[50] - y[96]) < 0.02);
    free(a);
    free(b);
    free(x);
    free(y);
    const char *label = reb_pulse_builtin_label();
    assert_non_null(strstr(label, "synthetic"));
    assert_non_null(strstr(label, "not a measurement"));
}

static void test_builtin_invalid(void **state)
{
    (void)state;
    double *x = (double *)&x;
    size_t n = 7;
    /* 1000 and 1500 Hz: every mode (the lowest at 700 Hz) lies above 0.45 fs, and the pulse used
     * to come back as a constant -55 g (0/0 scaled); the message names the lowest usable rate */
    const double bad[] = {0.0, -25000.0, 500.0, 1000.0, 1500.0, 1599.0, NAN, INFINITY, 2e6};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        reb_clear_error();
        assert_int_equal(reb_pulse_builtin(bad[i], &x, &n), REB_EINVAL);
        assert_null(x);
        assert_int_equal(n, 0);
        assert_true(reb_last_error()[0] != '\0');
        assert_int_equal(reb_pulse_builtin_length(bad[i]), 0);
        assert_non_null(strstr(reb_last_error(), "1600"));
    }
    assert_int_equal(reb_pulse_builtin_length(1600.0), 800);
    double buf[16];
    reb_clear_error();
    assert_int_equal(reb_pulse_builtin_fill(25000.0, buf, 16), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "12500"));
}

/* Exponentially decaying 1 kHz sine, tau = 50 ms: the 10 ms RMS envelope (10 whole periods) falls
 * as e^{-t/tau}, so 60 dB are reached at tau ln(1000) after the first window's start; the decay
 * time is that plus half a window. */
static void test_decay_ground_truth(void **state)
{
    (void)state;
    const double fs = 25600.0, tau = 0.05;
    size_t n = 25600;
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / fs;
        x[i] = 3.7 * sin(2 * PI * 1000.0 * t) * exp(-t / tau);
    }
    double d;
    int decayed = 0;
    assert_int_equal(reb_pulse_decay_time(x, n, fs, 0.0, NULL, &d, &decayed), REB_OK);
    double expect = tau * log(1000.0) + 0.005;
    printf("decay %.5f s, expected %.5f s\n", d, expect);
    assert_true(decayed);
    assert_true(fabs(d - expect) < 2.0 / fs);
    /* A noise floor of 1 % of the amplitude: threshold 2 x 0.037 dominates the -60 dB level.
     * The RMS over [t, t + W) of the decaying sine is 3.7/sqrt(2) g e^{-t/tau} with
     * g = sqrt(tau/(2W) (1 - e^{-2W/tau})), so it reaches 0.074 at tau ln(3.7 g / (sqrt(2) 0.074)). */
    assert_int_equal(reb_pulse_decay_time(x, n, fs, 0.037, NULL, &d, &decayed), REB_OK);
    const double g = sqrt(tau / 0.02 * (1.0 - exp(-0.02 / tau)));
    expect = tau * log(3.7 * g / (sqrt(2.0) * 0.074)) + 0.005;
    assert_true(fabs(d - expect) < 2.0 / fs);
    /* -40 dB and a 20 ms window. */
    reb_decay_config c = reb_decay_config_default();
    c.drop_db = 40.0;
    c.window_s = 0.02;
    assert_int_equal(reb_pulse_decay_time(x, n, fs, 0.0, &c, &d, NULL), REB_OK);
    assert_true(fabs(d - (tau * log(100.0) + 0.01)) < 2.0 / fs);
    /* A steady sine never decays. */
    for (size_t i = 0; i < n; i++) x[i] = sin(2 * PI * 1000.0 * (double)i / fs);
    assert_int_equal(reb_pulse_decay_time(x, n, fs, 0.0, NULL, &d, &decayed), REB_OK);
    assert_int_equal(decayed, 0);
    assert_true(d == 1.0);
    free(x);
}

static void test_decay_invalid(void **state)
{
    (void)state;
    double x[300] = {0}, d = -1.0;
    reb_decay_config c = reb_decay_config_default();
    reb_clear_error();
    assert_int_equal(reb_pulse_decay_time(x, 300, 25000.0, 0.0, NULL, &d, NULL), REB_ENODATA);
    assert_true(reb_last_error()[0] != '\0');
    x[3] = 1.0;
    assert_int_equal(reb_pulse_decay_time(x, 200, 25000.0, 0.0, NULL, &d, NULL), REB_EINVAL);
    assert_int_equal(reb_pulse_decay_time(x, 300, 0.0, 0.0, NULL, &d, NULL), REB_EINVAL);
    assert_int_equal(reb_pulse_decay_time(x, 300, 25000.0, -1.0, NULL, &d, NULL), REB_EINVAL);
    assert_int_equal(reb_pulse_decay_time(x, 300, 25000.0, NAN, NULL, &d, NULL), REB_EINVAL);
    c.window_s = 0.0;
    assert_int_equal(reb_pulse_decay_time(x, 300, 25000.0, 0.0, &c, &d, NULL), REB_EINVAL);
    c = reb_decay_config_default();
    c.drop_db = -3.0;
    assert_int_equal(reb_pulse_decay_time(x, 300, 25000.0, 0.0, &c, &d, NULL), REB_EINVAL);
    c = reb_decay_config_default();
    c.noise_factor = -1.0;
    assert_int_equal(reb_pulse_decay_time(x, 300, 25000.0, 0.0, &c, &d, NULL), REB_EINVAL);
    x[7] = NAN;
    reb_clear_error();
    assert_int_equal(reb_pulse_decay_time(x, 300, 25000.0, 0.0, NULL, &d, NULL), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "7"));
    assert_true(d == -1.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_builtin_shape),
        cmocka_unit_test(test_builtin_deterministic_any_rate),
        cmocka_unit_test(test_builtin_invalid),
        cmocka_unit_test(test_decay_ground_truth),
        cmocka_unit_test(test_decay_invalid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
