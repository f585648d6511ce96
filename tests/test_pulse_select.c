/* The workshop's whole procedures (pulse.h): reb_pulse_select equals its steps (find, choose, cut,
 * window) on a recording with known onsets, H1 of a channel by itself is a unit impulse, the ADC
 * range; reb_pulse_inspect finds the built-in pulse's dominant 1.85 kHz mode at every trimmed
 * length with the documented resolutions and agreement rule; every invalid field is named.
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

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "rebsim/error.h"
#include "rebsim/pulse.h"
#include "support/test_util.h"

#define FS 25600.0

static void expect_error(int rc, int code, const char *needle)
{
    if (rc != code) fail_msg("returned %d, expected %d (%s)", rc, code, reb_last_error());
    if (!strstr(reb_last_error(), needle)) fail_msg("message '%s' lacks '%s'", reb_last_error(), needle);
}

/* Copies of the built-in pulse at known onsets and sizes in 20 mg Gaussian noise with a DC. */
static double *recording(size_t *n_out)
{
    static const double t_on[] = {0.30, 1.10, 1.80, 2.60, 3.40};
    static const double amp[] = {1.0, 0.6, 2.0, 0.3, 1.2};
    double *p = NULL;
    size_t np = 0;
    assert_int_equal(reb_pulse_builtin(FS, &p, &np), REB_OK);
    const size_t n = (size_t)(4.2 * FS);
    double *x = test_calloc_d(n);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    assert_non_null(r);
    gsl_rng_set(r, 2385);
    for (size_t i = 0; i < n; i++) x[i] = gsl_ran_gaussian(r, 0.02) + 0.013;
    gsl_rng_free(r);
    for (size_t k = 0; k < sizeof t_on / sizeof t_on[0]; k++) {
        const size_t s = (size_t)llround(t_on[k] * FS);
        for (size_t i = 0; i < np && s + i < n; i++) x[s + i] += amp[k] * p[i];
    }
    free(p);
    *n_out = n;
    return x;
}

static void test_select_equals_its_steps(void **state)
{
    (void)state;
    size_t n;
    double *x = recording(&n);
    reb_pulse_select_config c = reb_pulse_select_config_default(FS);
    assert_true(c.pre_trigger_s == 0.0005 && c.length_s == 0.0 && c.exp_end == 1.0 && !c.keep_dc && !c.adc_bits);
    reb_pulse_selection s;
    assert_int_equal(reb_pulse_select(x, n, NULL, &c, &s), REB_OK);
    assert_int_equal(s.n_hits, 5);
    assert_int_equal(s.chosen, 2); /* the 2.0 hit covers the largest fraction */
    assert_near(s.hits[2].onset_s, 1.80, 1e-3);
    assert_near(s.start_s, (double)(s.hits[2].onset - (size_t)llround(0.0005 * FS)) / FS, 0.0);
    assert_true(s.full_scale == 0.0);
    /* the same as the steps */
    reb_hit *h = NULL;
    size_t nh = 0, chosen = 0;
    reb_recording_stats st;
    assert_int_equal(reb_hits_find(x, n, &c.hits, &h, &nh, &st), REB_OK);
    assert_int_equal(reb_hits_choose(h, nh, &chosen), REB_OK);
    double *cut = NULL;
    size_t nc = 0;
    assert_int_equal(reb_pulse_cut(x, n, FS, &h[chosen], st.dc, 0.0005, 0.0, &cut, &nc), REB_OK);
    assert_int_equal(nc, s.n_pulse);
    assert_memory_equal(cut, s.pulse, nc * sizeof *cut);
    assert_true(st.dc == s.stats.dc);
    reb_pulse_selection_free(&s);
    assert_null(s.pulse);

    /* a fixed length, the DC kept, an exponential window to 0.1 */
    c.length_s = 0.2;
    c.keep_dc = 1;
    c.exp_end = 0.1;
    assert_int_equal(reb_pulse_select(x, n, NULL, &c, &s), REB_OK);
    assert_int_equal(s.n_pulse, (size_t)llround(0.2 * FS));
    free(cut);
    assert_int_equal(reb_pulse_cut(x, n, FS, &h[chosen], 0.0, 0.0005, 0.2, &cut, &nc), REB_OK);
    const size_t from = (size_t)llround(0.0005 * FS);
    assert_int_equal(reb_pulse_exp_window(cut, nc, from, 0.1), REB_OK);
    assert_memory_equal(cut, s.pulse, nc * sizeof *cut);
    reb_pulse_selection_free(&s);

    /* the range of a 16-bit ADC: codes (|x| > 1) give 32767 */
    c = reb_pulse_select_config_default(FS);
    c.adc_bits = 16;
    assert_int_equal(reb_pulse_select(x, n, NULL, &c, &s), REB_OK);
    assert_true(s.full_scale == 32767.0);
    assert_near(s.hits[s.chosen].fraction, s.hits[s.chosen].peak / 32767.0, 1e-15);
    reb_pulse_selection_free(&s);
    free(cut);
    free(h);
    free(x);
}

/* H1 of a channel by itself: S_fx / S_ff = 1 on every excited bin and 0 on the bins without
 * excitation (reb_pulse_h1), so h is the inverse DFT of a 0/1 mask M: h[0] = mean(M) and, by
 * Parseval, sum h^2 = mean(M^2) = mean(M) too. */
static void test_select_h1_of_itself(void **state)
{
    (void)state;
    size_t n;
    double *x = recording(&n);
    reb_pulse_select_config c = reb_pulse_select_config_default(FS);
    c.length_s = 0.3;
    reb_pulse_selection s;
    assert_int_equal(reb_pulse_select(x, n, x, &c, &s), REB_OK);
    assert_int_equal(s.h1_hits, 5); /* every hit holds 0.3 s before the next */
    assert_int_equal(s.n_pulse, (size_t)llround(0.3 * FS));
    double energy = 0.0;
    for (size_t i = 0; i < s.n_pulse; i++) energy += s.pulse[i] * s.pulse[i];
    printf("H1 of itself: h[0] = %.12f, sum h^2 = %.12f\n", s.pulse[0], energy);
    assert_true(s.pulse[0] > 0.95 && s.pulse[0] <= 1.0 + 1e-12);
    assert_near(energy, s.pulse[0], 1e-9);
    reb_pulse_selection_free(&s);
    /* a length only some hits hold before the next one (the chosen one always does: it was cut) */
    c.length_s = 0.75;
    assert_int_equal(reb_pulse_select(x, n, x, &c, &s), REB_OK);
    assert_int_equal(s.h1_hits, 4); /* all but the hit at 1.1 s (0.7 s before the next) */
    reb_pulse_selection_free(&s);
    free(x);
}

static void test_select_errors(void **state)
{
    (void)state;
    size_t n;
    double *x = recording(&n);
    reb_pulse_selection s;
    reb_pulse_select_config c = reb_pulse_select_config_default(FS);
    c.pre_trigger_s = -1.0;
    expect_error(reb_pulse_select(x, n, NULL, &c, &s), REB_EINVAL, "pre_trigger_s");
    c = reb_pulse_select_config_default(FS);
    c.length_s = NAN;
    expect_error(reb_pulse_select(x, n, NULL, &c, &s), REB_EINVAL, "length_s");
    c = reb_pulse_select_config_default(FS);
    c.exp_end = 0.0;
    expect_error(reb_pulse_select(x, n, NULL, &c, &s), REB_EINVAL, "exp_end");
    c = reb_pulse_select_config_default(FS);
    c.adc_bits = 40;
    expect_error(reb_pulse_select(x, n, NULL, &c, &s), REB_EINVAL, "adc_bits 40");
    c = reb_pulse_select_config_default(FS);
    c.adc_bits = 24;
    c.hits.full_scale = 55.0;
    expect_error(reb_pulse_select(x, n, NULL, &c, &s), REB_EINVAL, "either full_scale or adc_bits");
    c = reb_pulse_select_config_default(FS);
    c.length_s = 2.0; /* longer than the gap to the next hit */
    assert_int_equal(reb_pulse_select(x, n, NULL, &c, &s), REB_ERANGE);
    c = reb_pulse_select_config_default(FS);
    c.hits.full_scale = 1.0; /* every hit saturated */
    assert_int_equal(reb_pulse_select(x, n, NULL, &c, &s), REB_ENODATA);
    double *quiet = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) quiet[i] = 1e-3 * sin(0.01 * (double)i);
    c = reb_pulse_select_config_default(FS);
    expect_error(reb_pulse_select(quiet, n, NULL, &c, &s), REB_ENODATA, "no hit");
    assert_null(s.hits);
    free(quiet);
    free(x);
}

static void test_inspect_builtin(void **state)
{
    (void)state;
    double *p = NULL;
    size_t np = 0;
    const double fs = 25000.0;
    assert_int_equal(reb_pulse_builtin(fs, &p, &np), REB_OK);
    reb_pulse_inspection r;
    assert_int_equal(reb_pulse_inspect(p, np, fs, NULL, &r), REB_OK);
    assert_int_equal(r.n_trims, 4);
    assert_int_equal(r.reference, 0);
    static const double res_hz[] = {2.0, 5.0, 20.0, 100.0};
    for (size_t L = 0; L < 4; L++) {
        const reb_pulse_trim *t = &r.trims[L];
        assert_near(t->resolution_hz, res_hz[L], 1e-12);
        assert_near(t->max_characteristic_hz, 1.0 / t->length_s, 0.0);
        assert_true(t->n_resonances >= 1 && t->n_resonances <= 8);
        /* the dominant mode of the built-in pulse (1.85 kHz) is the strongest down to 0.05 s and
         * still found, within the resolution, at 0.01 s (where the slower 6.3 kHz mode leads) */
        printf("%.3g s: strongest %.1f Hz, %zu of %zu agree\n", t->length_s, t->resonances[0].freq_hz, t->n_agree,
               t->n_resonances);
        int found = 0;
        for (size_t i = 0; i < t->n_resonances; i++)
            found |= fabs(t->resonances[i].freq_hz - 1850.0) <= fmax(t->resolution_hz, 10.0);
        assert_true(found);
        if (t->length_s >= 0.05) assert_true(fabs(t->resonances[0].freq_hz - 1850.0) <= 10.0);
        assert_true(t->resonances[0].level_db == 0.0);
        /* the trimmed pulse is the start of the pulse minus its own mean */
        double mean = 0;
        for (size_t i = 0; i < t->samples; i++) mean += p[i];
        mean /= (double)t->samples;
        assert_near(t->x[t->samples / 3], p[t->samples / 3] - mean, 1e-12);
        /* agreement: within the coarser resolution of a resonance of the longest length */
        size_t agree = 0;
        for (size_t i = 0; i < t->n_resonances; i++) {
            int ok = 0;
            for (size_t j = 0; j < r.trims[0].n_resonances; j++)
                ok |= fabs(r.trims[0].resonances[j].freq_hz - t->resonances[i].freq_hz) <= fmax(t->resolution_hz, 2.0);
            assert_int_equal(t->agrees[i], ok);
            agree += (size_t)ok;
        }
        assert_int_equal(agree, t->n_agree);
    }
    assert_int_equal(r.trims[0].n_agree, r.trims[0].n_resonances); /* the reference agrees with itself */
    reb_pulse_inspection_free(&r);
    assert_null(r.trims);

    /* the longest length is the reference wherever it is; a window widens but keeps the mode */
    const double lengths[] = {0.05, 0.4};
    reb_pulse_inspect_config c = reb_pulse_inspect_config_default();
    c.lengths_s = lengths;
    c.n_lengths = 2;
    c.exp_end = 0.05;
    c.max_peaks = 3;
    assert_int_equal(reb_pulse_inspect(p, np, fs, &c, &r), REB_OK);
    assert_int_equal(r.reference, 1);
    assert_true(r.trims[1].n_resonances <= 3);
    assert_true(fabs(r.trims[1].resonances[0].freq_hz - 1850.0) <= 10.0);
    reb_pulse_inspection_free(&r);

    /* errors, each naming the field */
    const double too_long[] = {0.2, 0.7};
    c = reb_pulse_inspect_config_default();
    c.lengths_s = too_long;
    c.n_lengths = 2;
    expect_error(reb_pulse_inspect(p, np, fs, &c, &r), REB_ERANGE, "shorter than the requested length 0.7 s");
    const double negative[] = {-0.1};
    c.lengths_s = negative;
    c.n_lengths = 1;
    expect_error(reb_pulse_inspect(p, np, fs, &c, &r), REB_EINVAL, "not a positive length");
    c = reb_pulse_inspect_config_default();
    c.max_peaks = 0;
    expect_error(reb_pulse_inspect(p, np, fs, &c, &r), REB_EINVAL, "max_peaks");
    c = reb_pulse_inspect_config_default();
    c.exp_end = 1.5;
    expect_error(reb_pulse_inspect(p, np, fs, &c, &r), REB_EINVAL, "exp_end");
    expect_error(reb_pulse_inspect(p, np, -1.0, NULL, &r), REB_EINVAL, "fs_hz");
    assert_null(r.trims);
    free(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_select_equals_its_steps),
        cmocka_unit_test(test_select_h1_of_itself),
        cmocka_unit_test(test_select_errors),
        cmocka_unit_test(test_inspect_builtin),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
