/* Cepstral pre-whitening: unit mean square, a flat amplitude spectrum with the phase kept, a
 * single impulse unchanged in shape, and its purpose: discrete components (shaft harmonics far
 * stronger than the fault) removed so that the envelope spectrum's strongest line is the fault's.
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

#include "rebsim/envelope.h"
#include "rebsim/error.h"
#include "rebsim/prewhiten.h"
#include "rebsim/spectrum.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846
#define SEED 2385u

/* Coloured noise (a one-pole low-pass), two tones and an offset: a spectrum far from flat. */
static void coloured(double *x, size_t n, unsigned long seed)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, seed);
    double s = 0.0;
    for (size_t i = 0; i < n; i++) {
        s = 0.95 * s + gsl_ran_gaussian(r, 1.0);
        x[i] = s + 30.0 * sin(0.0731 * (double)i) + 4.0 * cos(1.234 * (double)i) + 2.385;
    }
    gsl_rng_free(r);
}

static void test_flat_and_phase(void **state)
{
    (void)state;
    const size_t lengths[] = {4096, 4095, 1009};
    for (size_t li = 0; li < 3; li++) {
        const size_t n = lengths[li], nb = reb_spectrum_len(n);
        double *x = test_calloc_d(n), *y = test_calloc_d(n);
        double *ax = test_calloc_d(nb), *rx = test_calloc_d(nb), *ix = test_calloc_d(nb);
        double *ay = test_calloc_d(nb), *ry = test_calloc_d(nb), *iy = test_calloc_d(nb);
        coloured(x, n, SEED + li);
        reb_prewhiten *p;
        assert_int_equal(reb_prewhiten_create(&p, n), REB_OK);
        assert_int_equal(reb_prewhiten_n(p), n);
        assert_int_equal(reb_prewhiten_execute(p, x, y), REB_OK);
        double ms = 0.0, mean = 0.0;
        for (size_t i = 0; i < n; i++) {
            ms += y[i] * y[i];
            mean += y[i];
        }
        assert_near(ms / (double)n, 1.0, 1e-12);
        assert_near(mean / (double)n, 0.0, 1e-12);
        reb_spectrum_config sc = reb_spectrum_config_default(n, 1.0);
        reb_spectrum *s;
        assert_int_equal(reb_spectrum_create(&s, &sc), REB_OK);
        assert_int_equal(reb_spectrum_execute_complex(s, x, ax, rx, ix), REB_OK);
        assert_int_equal(reb_spectrum_execute_complex(s, y, ay, ry, iy), REB_OK);
        /* one-sided amplitude 2 |Y_k| / (n sqrt(M)) x n = 2 / sqrt(M) with M = n - 1 (odd n) or
         * n - 2 (even n) non-zero bins */
        const double flat = 2.0 / sqrt((double)(n % 2 ? n - 1 : n - 2));
        for (size_t k = 1; k < nb; k++) {
            if (n % 2 == 0 && k == n / 2) {
                assert_near(ay[k], 0.0, 1e-12);
                continue;
            }
            assert_near(ay[k], flat, 1e-12 * flat * 100.0);
            double d = atan2(iy[k], ry[k]) - atan2(ix[k], rx[k]);
            d = remainder(d, 2.0 * PI);
            assert_near(d, 0.0, 1e-9);
        }
        assert_near(ay[0], 0.0, 1e-12);
        reb_spectrum_destroy(s);
        /* in place gives the same */
        assert_int_equal(reb_prewhiten_execute(p, x, x), REB_OK);
        for (size_t i = 0; i < n; i++) assert_true(x[i] == y[i]);
        reb_prewhiten_destroy(p);
        free(x); free(y); free(ax); free(rx); free(ix); free(ay); free(ry); free(iy);
    }
}

/* A single impulse already has a flat spectrum: it comes back as an impulse at the same place
 * (minus the DC and Nyquist bins), scaled to unit mean square. */
static void test_impulse(void **state)
{
    (void)state;
    const size_t n = 1024, at = 300;
    double *x = test_calloc_d(n), *y = test_calloc_d(n);
    x[at] = -7.5;
    reb_prewhiten *p;
    assert_int_equal(reb_prewhiten_create(&p, n), REB_OK);
    assert_int_equal(reb_prewhiten_execute(p, x, y), REB_OK);
    size_t top = 0;
    for (size_t i = 0; i < n; i++)
        if (fabs(y[i]) > fabs(y[top])) top = i;
    assert_int_equal(top, at);
    assert_true(y[at] < 0.0);
    /* Y_k = -exp(-2 pi j k at / n) but at DC and Nyquist, M = n - 2: y_i = -(n delta_(i,at) - 1 -
     * (-1)^(i - at)) / sqrt(n - 2), so y_at = -sqrt(n - 2) and +-2 / sqrt(n - 2) elsewhere */
    assert_near(y[at], -sqrt((double)(n - 2)), 1e-9);
    for (size_t i = 0; i < n; i++)
        if (i != at) assert_near(y[i], ((i - at) % 2 ? 0.0 : 2.0) / sqrt((double)(n - 2)), 1e-12);
    reb_prewhiten_destroy(p);
    free(x);
    free(y);
}

/* Shaft harmonics 1x..12x at 29.93 Hz, each 30 times the fault signal's RMS, plus impacts at
 * 107.31 Hz (BPFO of an SKF 6205) exciting a 3 kHz resonance, plus noise. Without whitening the
 * strongest envelope line between 5 and 400 Hz is a shaft multiple; after it, the fault line. */
static void test_removes_discrete(void **state)
{
    (void)state;
    const double fs = 12000.0, fr = 29.93, bpfo = 3.5848 * fr;
    const size_t n = 120000, nb = reb_spectrum_len(n);
    double *x = test_calloc_d(n), *y = test_calloc_d(n), *amp = test_calloc_d(nb);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, SEED + 9);
    for (double t = 0.001; t < (double)n / fs; t += (1.0 + 0.01 * gsl_ran_gaussian(r, 1.0)) / bpfo) {
        size_t i0 = (size_t)ceil(t * fs);
        for (size_t i = i0; i < i0 + 60 && i < n; i++) {
            double u = (double)i / fs - t;
            x[i] += exp(-u / 0.0008) * sin(2.0 * PI * 3000.0 * u);
        }
    }
    double ms = 0.0;
    for (size_t i = 0; i < n; i++) ms += x[i] * x[i];
    const double a = 30.0 * sqrt(ms / (double)n) * sqrt(2.0);
    for (size_t i = 0; i < n; i++) {
        for (int h = 1; h <= 12; h++) x[i] += a * cos(2.0 * PI * h * fr * (double)i / fs + 0.7 * h);
        x[i] += gsl_ran_gaussian(r, 0.2 * sqrt(ms / (double)n));
    }
    gsl_rng_free(r);
    reb_envelope_config ec = reb_envelope_config_default(n, fs);
    ec.hp_hz = 0.0; /* the full band: whitening alone is to separate them */
    reb_envelope *e;
    assert_int_equal(reb_envelope_create(&e, &ec), REB_OK);
    size_t kx, ky;
    const double df = fs / (double)n;
    assert_int_equal(reb_envelope_spectrum(e, x, NULL, amp), REB_OK);
    assert_int_equal(reb_spectrum_peak(amp, nb, df, 5.0, 400.0, &kx, NULL), REB_OK);
    reb_prewhiten *p;
    assert_int_equal(reb_prewhiten_create(&p, n), REB_OK);
    assert_int_equal(reb_prewhiten_execute(p, x, y), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, y, NULL, amp), REB_OK);
    assert_int_equal(reb_spectrum_peak(amp, nb, df, 5.0, 400.0, &ky, NULL), REB_OK);
    print_message("strongest envelope line: %.2f Hz raw (%.3f x shaft), %.2f Hz whitened (BPFO %.2f Hz)\n",
                  (double)kx * df, (double)kx * df / fr, (double)ky * df, bpfo);
    assert_true(fabs((double)kx * df / fr - round((double)kx * df / fr)) < 0.01); /* a shaft multiple */
    assert_true(fabs((double)ky * df - bpfo) <= 0.01 * bpfo);
    reb_prewhiten_destroy(p);
    reb_envelope_destroy(e);
    free(x);
    free(y);
    free(amp);
}

static void test_errors(void **state)
{
    (void)state;
    reb_prewhiten *p = (reb_prewhiten *)1;
    assert_int_equal(reb_prewhiten_create(&p, 3), REB_EINVAL);
    assert_null(p);
    assert_int_equal(reb_prewhiten_create(&p, 16), REB_OK);
    double x[16];
    for (int i = 0; i < 16; i++) x[i] = 2.385;
    assert_int_equal(reb_prewhiten_execute(p, x, x), REB_ENODATA);
    x[5] = NAN;
    assert_int_equal(reb_prewhiten_execute(p, x, x), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "5"));
    reb_prewhiten_destroy(p);
    reb_prewhiten_destroy(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flat_and_phase),
        cmocka_unit_test(test_impulse),
        cmocka_unit_test(test_removes_discrete),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
