/* Phase markers: pre-generated, reconstructed (Formulas 3 and 4) against the analytic crossings of
 * the paper's speed profile, tacho with hysteresis, speed from markers, comparisons, bad input.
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
#include "rebsim/marker.h"
#include "rebsim/speed.h"
#include "support/test_util.h"

#define FS 25000.0
#define N 25000 /* 1 s, the paper's record */

/* The paper's profile (1000 rpm +/- 5.5 Hz at 1 Hz) sampled on the 25 kHz grid. */
static reb_speed *paper_speed(double *speed_hz)
{
    reb_speed_config sc = reb_speed_config_default();
    reb_speed *sp = NULL;
    assert_int_equal(reb_speed_create(&sp, &sc, 1.0), REB_OK);
    reb_speed_sample(sp, 0.0, FS, speed_hz, N);
    return sp;
}

static void test_from_array(void **state)
{
    (void)state;
    double *mk = test_calloc_d(1000), t[8];
    size_t idx[] = {0, 17, 305, 999}, m = 0;
    for (size_t i = 0; i < 4; i++) mk[idx[i]] = 1.0;
    assert_int_equal(reb_markers_from_array(mk, 1000, FS, t, 8, &m), REB_OK);
    assert_int_equal(m, 4);
    for (size_t i = 0; i < 4; i++) assert_true(t[i] == (double)idx[i] / FS);
    assert_int_equal(reb_markers_from_array(mk, 1000, FS, t, 2, &m), REB_ERANGE);
    assert_int_equal(m, 4);
    memset(mk, 0, 1000 * sizeof *mk);
    assert_int_equal(reb_markers_from_array(mk, 1000, FS, t, 8, &m), REB_ENODATA);
    free(mk);
}

/* Reconstructed markers against the analytic crossing times of the exact profile angle. */
static void check_reconstruction(double order, size_t expect_lo, size_t expect_hi)
{
    double *speed = test_calloc_d(N), *t = test_calloc_d(200), *wave = test_calloc_d(N);
    reb_speed *sp = paper_speed(speed);
    const reb_refine modes[] = {REB_REFINE_EXACT, REB_REFINE_LINEAR, REB_REFINE_NONE};
    for (size_t mi = 0; mi < 3; mi++) {
        reb_recon_config rc = reb_recon_config_default(FS, order);
        rc.refine = modes[mi];
        size_t m = 0;
        assert_int_equal(reb_markers_reconstruct(&rc, speed, N, wave, t, 200, &m), REB_OK);
        if (m < expect_lo || m > expect_hi) fail_msg("order %g: %zu markers", order, m);
        double worst = 0.0;
        for (size_t k = 0; k < m; k++) {
            double tk;
            /* Marker k is the (k+1)-th cycle: angle (k + 1) / order revolutions. */
            assert_int_equal(reb_speed_time_at_angle(sp, (double)(k + 1) / order, 0.0, &tk), REB_OK);
            double e = (t[k] - tk) * FS; /* in samples */
            if (modes[mi] == REB_REFINE_NONE) e = t[k] * FS - ceil(tk * FS - 1e-9);
            worst = fmax(worst, fabs(e));
        }
        print_message("order %.2f refine %d: %zu markers, worst error %.3g sample\n", order,
                      (int)modes[mi], m, worst);
        /* Sub-sample refinement within 1 % of a sample; no refinement: the first sample at or
         * after the crossing (to rounding). */
        if (worst > (modes[mi] == REB_REFINE_NONE ? 1e-9 : 0.01))
            fail_msg("order %g refine %d: error %g sample", order, (int)modes[mi], worst);
    }
    /* The wave is Formula 3/4: sin(2 pi order theta). */
    assert_true(fabs(wave[0]) < 1e-15);
    reb_speed_destroy(sp);
    free(speed);
    free(t);
    free(wave);
}

static void test_reconstruct_shaft(void **state)
{
    (void)state;
    check_reconstruction(1.0, 16, 16); /* 16.67 rev in 1 s; the crossing at t = 0 has no predecessor */
}

static void test_reconstruct_bearing(void **state)
{
    (void)state;
    check_reconstruction(4.88, 78, 82); /* 4.88 x 16.67 = 81.3 cycles */
}

/* Without the wave the sine is evaluated only near integer and half-integer cycle counts: the same
 * markers, bit for bit, as with every sample evaluated (the wave asked for), on a speed that
 * varies, stops, creeps (a cycle count resting near a half-integer) and runs fast, for each
 * refinement and a phase. */
static void test_reconstruct_sparse_sine(void **state)
{
    (void)state;
    const size_t n = 200000;
    const double fs = 10000.0;
    double *sp = test_calloc_d(n), *wave = test_calloc_d(n), *a = test_calloc_d(n), *b = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / fs;
        sp[i] = t < 5.0 ? 12.0 + 9.0 * sin(2.0 * 3.14159265358979323846 * 0.7 * t) : t < 7.0 ? 0.0 : t < 12.0 ? 1e-4 : 300.0;
    }
    const reb_refine refs[3] = {REB_REFINE_NONE, REB_REFINE_LINEAR, REB_REFINE_EXACT};
    for (int k = 0; k < 3; k++) {
        reb_recon_config c = reb_recon_config_default(fs, k == 1 ? 4.88 : 1.0);
        c.refine = refs[k];
        c.phase = k == 2 ? 0.5 : 0.0;
        size_t ma = 0, mb = 0;
        assert_int_equal(reb_markers_reconstruct(&c, sp, n, wave, a, n, &ma), REB_OK);
        assert_int_equal(reb_markers_reconstruct(&c, sp, n, NULL, b, n, &mb), REB_OK);
        assert_int_equal(ma, mb);
        assert_true(ma > 100);
        assert_memory_equal(a, b, ma * sizeof *a);
    }
    free(sp);
    free(wave);
    free(a);
    free(b);
}

static void test_marker_speed(void **state)
{
    (void)state;
    double *speed = test_calloc_d(N), *grid = test_calloc_d(N), t[200], mid[200], hz[200];
    reb_speed *sp = paper_speed(speed);
    for (int pass = 0; pass < 2; pass++) {
        double order = pass ? 4.88 : 1.0;
        reb_recon_config rc = reb_recon_config_default(FS, order);
        size_t m = 0;
        assert_int_equal(reb_markers_reconstruct(&rc, speed, N, NULL, t, 200, &m), REB_OK);
        assert_int_equal(reb_marker_speed(t, m, order, mid, hz), REB_OK);
        assert_int_equal(reb_marker_speed_grid(t, m, order, FS, N, grid), REB_OK);
        /* Interval mean vs midpoint value: f'' T^2 / 24; linear interpolation between
         * midpoints: f'' T^2 / 8; f'' <= 5.5 (2 pi)^2 = 217 Hz/s^2, largest where the speed is
         * lowest (11.17 Hz), so T <= 1 / (order * 11.17 Hz). */
        double tc = 1.0 / (order * (16.6667 - 5.5)), bound = 217.2 * tc * tc * (1.0 / 24.0 + 1.0 / 8.0) * 1.05;
        reb_marker_compare cmp;
        double ref[200];
        for (size_t k = 0; k < m; k++)
            assert_int_equal(reb_speed_time_at_angle(sp, (double)(k + 1) / order, 0.0, &ref[k]), REB_OK);
        assert_int_equal(reb_markers_compare(t, m, order, speed, N, FS, ref, m, &cmp), REB_OK);
        print_message("order %.2f: speed RMS %.4g Hz, max %.4g Hz (bound %.4g), timing max %.3g s\n",
                      order, cmp.speed_rms_hz, cmp.speed_max_hz, bound, cmp.timing_max_s);
        assert_true(cmp.speed_max_hz < bound);
        assert_true(cmp.timing_max_s < 0.01 / FS);
        assert_int_equal(cmp.n_timing, m);
        /* Grid speed equals the midpoint speeds at the midpoints (to the grid step). */
        size_t i5 = (size_t)ceil(mid[5] * FS);
        assert_true(fabs(grid[i5] - hz[5]) < fabs(hz[6] - hz[4]) + 1e-9);
    }
    reb_speed_destroy(sp);
    free(speed);
    free(grid);
}

static void test_tacho(void **state)
{
    (void)state;
    /* Two pulses per revolution, 20 % duty, from the paper's profile, 5 V, with noise of
     * 0.15 V std: rising edges at angles k/2, markers every second pulse (once per revolution). */
    double *speed = test_calloc_d(N), *x = test_calloc_d(N), t[100];
    reb_speed *sp = paper_speed(speed);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 4819);
    for (size_t i = 0; i < N; i++) {
        double a = 2.0 * reb_speed_angle_rev(sp, (double)i / FS) + 0.5; /* pulse k starts at k/2 - 1/4 rev */
        double frac = a - floor(a);
        x[i] = (frac < 0.2 ? 5.0 : 0.0) + gsl_ran_gaussian(r, 0.15);
    }
    reb_tacho_config tc = reb_tacho_config_default(FS);
    tc.threshold = 2.5;
    tc.hysteresis = 1.5;
    tc.pulses_per_rev = 2;
    size_t m = 0;
    assert_int_equal(reb_markers_from_tacho(&tc, x, N, t, 100, &m), REB_OK);
    /* Pulse starts at a = 1, 2, ... i.e. angle (j - 0.5) / 2 rev, j = 1..33; every second from the
     * first: angles 0.25, 1.25, ... -> 17 markers up to 16.25 rev. */
    assert_int_equal(m, 17);
    for (size_t k = 0; k < m; k++) {
        double tk;
        assert_int_equal(reb_speed_time_at_angle(sp, 0.25 + (double)k, 0.0, &tk), REB_OK);
        assert_true(fabs(t[k] - tk) < 1.0 / FS);
    }
    /* Without hysteresis the noise on the edges re-triggers. */
    tc.hysteresis = 0.0;
    tc.pulses_per_rev = 1;
    tc.threshold = 0.0;
    size_t m0 = 0;
    int rc = reb_markers_from_tacho(&tc, x, N, t, 100, &m0);
    assert_true(rc == REB_ERANGE || m0 > 33);
    /* Falling slope with ppr 1: one marker per pulse end. */
    tc.threshold = 2.5;
    tc.hysteresis = 1.5;
    tc.falling = 1;
    assert_int_equal(reb_markers_from_tacho(&tc, x, N, t, 100, &m), REB_OK);
    assert_int_equal(m, 33);
    gsl_rng_free(r);
    reb_speed_destroy(sp);
    free(speed);
    free(x);
}

static void test_invalid(void **state)
{
    (void)state;
    double t_bad[] = {0.1, 0.3, 0.2, 0.4}, mid[4], hz[4], speed[16], t[4];
    size_t m;
    reb_clear_error();
    assert_int_equal(reb_marker_speed(t_bad, 4, 1.0, mid, hz), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "does not increase"));
    reb_clear_error();
    assert_int_equal(reb_marker_speed(t_bad, 1, 1.0, mid, hz), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "at least 2"));
    assert_int_equal(reb_marker_speed(t_bad, 2, 0.0, mid, hz), REB_EINVAL);
    assert_int_equal(reb_marker_speed_grid(t_bad, 2, 1.0, 0.0, 4, speed), REB_EINVAL);
    reb_marker_compare cmp;
    assert_int_equal(reb_markers_compare(t_bad, 4, 1.0, speed, 0, FS, NULL, 0, &cmp), REB_EINVAL);

    for (size_t i = 0; i < 16; i++) speed[i] = 16.0;
    reb_recon_config rc = reb_recon_config_default(FS, 1.0);
    speed[3] = NAN;
    reb_clear_error();
    assert_int_equal(reb_markers_reconstruct(&rc, speed, 16, NULL, t, 4, &m), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "speed sample 3"));
    speed[3] = -1.0;
    assert_int_equal(reb_markers_reconstruct(&rc, speed, 16, NULL, t, 4, &m), REB_EINVAL);
    speed[3] = 16.0;
    assert_int_equal(reb_markers_reconstruct(&rc, speed, 1, NULL, t, 4, &m), REB_EINVAL);
    assert_int_equal(reb_markers_reconstruct(&rc, speed, 16, NULL, t, 4, &m), REB_ENODATA);
    rc.order = -2.0;
    assert_int_equal(reb_markers_reconstruct(&rc, speed, 16, NULL, t, 4, &m), REB_EINVAL);
    rc.order = 1.0;
    rc.phase = 1.0;
    assert_int_equal(reb_markers_reconstruct(&rc, speed, 16, NULL, t, 4, &m), REB_EINVAL);
    rc.phase = 0.0;
    rc.fs_hz = 0.0;
    assert_int_equal(reb_markers_reconstruct(&rc, speed, 16, NULL, t, 4, &m), REB_EINVAL);

    reb_tacho_config tc = reb_tacho_config_default(FS);
    tc.pulses_per_rev = 0;
    assert_int_equal(reb_markers_from_tacho(&tc, speed, 16, t, 4, &m), REB_EINVAL);
    tc.pulses_per_rev = 1;
    tc.hysteresis = -1.0;
    assert_int_equal(reb_markers_from_tacho(&tc, speed, 16, t, 4, &m), REB_EINVAL);
    tc.hysteresis = 0.1;
    speed[2] = NAN;
    assert_int_equal(reb_markers_from_tacho(&tc, speed, 16, t, 4, &m), REB_EINVAL);
    assert_int_equal(reb_markers_from_array(speed, 16, FS, t, 4, &m), REB_EINVAL);
    assert_int_equal(reb_markers_from_array(speed, 0, -1.0, t, 4, &m), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_from_array),
        cmocka_unit_test(test_reconstruct_shaft),
        cmocka_unit_test(test_reconstruct_bearing),
        cmocka_unit_test(test_reconstruct_sparse_sine),
        cmocka_unit_test(test_marker_speed),
        cmocka_unit_test(test_tacho),
        cmocka_unit_test(test_invalid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
