/* Shaft-speed profiles: exact angle, crossings, tables, validation.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rebsim/error.h"
#include "rebsim/speed.h"
#include "support/test_util.h"

#define TWO_PI 6.283185307179586476925286766559

/* Composite Simpson integral of the profile's speed over [a, b] with n (even) intervals. */
static double simpson_speed(const reb_speed *s, double a, double b, size_t n)
{
    double h = (b - a) / (double)n, acc = reb_speed_hz(s, a) + reb_speed_hz(s, b);
    for (size_t i = 1; i < n; i++) acc += (i % 2 ? 4.0 : 2.0) * reb_speed_hz(s, a + (double)i * h);
    return acc * h / 3.0;
}

static void expect_error(const reb_speed_config *c, double dur, int code, const char *needle)
{
    reb_speed *s = (reb_speed *)0x1;
    reb_clear_error();
    int rc = reb_speed_create(&s, c, dur);
    if (rc != code) print_error("expected %d, got %d (%s)\n", code, rc, reb_last_error());
    assert_int_equal(rc, code);
    assert_null(s);
    assert_true(strlen(reb_last_error()) > 0);
    if (needle && !strstr(reb_last_error(), needle))
        fail_msg("message '%s' does not name '%s'", reb_last_error(), needle);
}

static void test_default_is_paper_profile(void **state)
{
    (void)state;
    reb_speed_config c = reb_speed_config_default();
    assert_int_equal(c.kind, REB_SPEED_SINE);
    assert_near(c.shaft_hz, 1000.0 / 60.0, 1e-12);
    assert_near(c.fm_amp_hz, 5.5, 0.0);
    assert_near(c.fm_rate_hz, 1.0, 0.0);
    reb_speed *s = NULL;
    assert_int_equal(reb_speed_create(&s, &c, 1.0), REB_OK);
    /* a whole modulation period: the mean is the nominal speed */
    assert_near(reb_speed_mean_hz(s), 1000.0 / 60.0, 1e-12);
    assert_near(reb_speed_duration_s(s), 1.0, 0.0);
    assert_near(reb_speed_hz(s, 0.25), 1000.0 / 60.0 + 5.5, 1e-12);
    reb_speed_destroy(s);
}

static void test_sine_angle_is_exact_integral(void **state)
{
    (void)state;
    reb_speed_config c = reb_speed_config_default();
    c.fm_phase_rad = 0.731;
    c.fm_rate_hz = 1.37;
    reb_speed *s = NULL;
    assert_int_equal(reb_speed_create(&s, &c, 3.0), REB_OK);
    for (double t = 0.0; t <= 3.0; t += 0.3791) {
        double ref = simpson_speed(s, 0.0, t, 2000);
        assert_near(reb_speed_angle_rev(s, t), ref, 1e-10);
    }
    /* mean = angle(T)/T, and T=3 s is not a whole number of modulation periods */
    assert_near(reb_speed_mean_hz(s), reb_speed_angle_rev(s, 3.0) / 3.0, 1e-15);
    reb_speed_destroy(s);
}

static void test_crossing_precision(void **state)
{
    (void)state;
    reb_speed_config c = reb_speed_config_default();
    reb_speed *s = NULL;
    assert_int_equal(reb_speed_create(&s, &c, 10.0), REB_OK);
    double tprev = 0.0;
    for (int k = 1; k < 160; k++) {
        double a = (double)k / 4.88 * 0.2 + 0.0123 * k;
        double t;
        assert_int_equal(reb_speed_time_at_angle(s, a, 0.0, &t), REB_OK);
        assert_true(t >= tprev);
        tprev = t;
        /* reached at t, not yet reached 2e-12 s earlier */
        assert_true(reb_speed_angle_rev(s, t) >= a);
        assert_true(reb_speed_angle_rev(s, t - 2e-12) < a);
        double t2;
        assert_int_equal(reb_speed_time_at_angle(s, a, t * 0.5, &t2), REB_OK);
        assert_near(t2, t, 2e-12);
    }
    double t;
    /* already past: the start time is returned */
    assert_int_equal(reb_speed_time_at_angle(s, 1.0, 5.0, &t), REB_OK);
    assert_near(t, 5.0, 0.0);
    reb_clear_error();
    assert_int_equal(reb_speed_time_at_angle(s, 1e6, 0.0, &t), REB_ERANGE);
    assert_true(strlen(reb_last_error()) > 0);
    assert_int_equal(reb_speed_time_at_angle(s, NAN, 0.0, &t), REB_EINVAL);
    reb_speed_destroy(s);
}

static void test_constant_and_ramp(void **state)
{
    (void)state;
    reb_speed_config c = reb_speed_config_default();
    c.kind = REB_SPEED_CONSTANT;
    c.shaft_hz = 23.75;
    reb_speed *s = NULL;
    assert_int_equal(reb_speed_create(&s, &c, 2.0), REB_OK);
    double t;
    assert_int_equal(reb_speed_time_at_angle(s, 10.0, 0.0, &t), REB_OK);
    assert_near(t, 10.0 / 23.75, 1e-12);
    reb_speed_destroy(s);

    /* run-up 5 -> 35 Hz from 0.5 s over 1.2 s, then hold */
    c.kind = REB_SPEED_RAMP;
    c.start_hz = 5.0;
    c.end_hz = 35.0;
    c.ramp_start_s = 0.5;
    c.ramp_s = 1.2;
    assert_int_equal(reb_speed_create(&s, &c, 3.0), REB_OK);
    assert_near(reb_speed_hz(s, 0.2), 5.0, 0.0);
    assert_near(reb_speed_hz(s, 1.1), 20.0, 1e-12);
    assert_near(reb_speed_hz(s, 2.5), 35.0, 0.0);
    /* 0.5*5 + (5*1.2 + 0.5*25*1.2^2) + 35*1.3 */
    assert_near(reb_speed_angle_rev(s, 3.0), 2.5 + 24.0 + 45.5, 1e-12);
    assert_near(reb_speed_angle_rev(s, 1.37), simpson_speed(s, 0.5, 1.37, 10) + 2.5, 1e-12);
    assert_near(reb_speed_mean_hz(s), 72.0 / 3.0, 1e-12);
    reb_speed_destroy(s);

    /* coast-down to rest over the whole signal (ramp_s = 0): the speed reaches 0 */
    c.start_hz = 12.0;
    c.end_hz = 0.0;
    c.ramp_start_s = 0.0;
    c.ramp_s = 0.0;
    assert_int_equal(reb_speed_create(&s, &c, 2.0), REB_OK);
    assert_near(reb_speed_hz(s, 2.0), 0.0, 0.0);
    assert_near(reb_speed_angle_rev(s, 2.0), 12.0, 1e-12);
    assert_int_equal(reb_speed_time_at_angle(s, 12.0 + 1e-9, 0.0, &t), REB_ERANGE);
    /* angle(t) = 12 t - 3 t^2 = 9 at t = 1 */
    assert_int_equal(reb_speed_time_at_angle(s, 9.0, 0.0, &t), REB_OK);
    assert_near(t, 1.0, 1e-12);
    reb_speed_destroy(s);
}

static void test_random_within_bounds(void **state)
{
    (void)state;
    reb_speed_config c = reb_speed_config_default();
    c.kind = REB_SPEED_RANDOM;
    c.shaft_hz = 20.0;
    c.random_min_hz = 17.5;
    c.random_max_hz = 21.0;
    c.random_bw_hz = 3.0;
    c.random_seed = 42;
    reb_speed *s = NULL, *s2 = NULL, *s3 = NULL;
    assert_int_equal(reb_speed_create(&s, &c, 8.0), REB_OK);
    assert_int_equal(reb_speed_create(&s2, &c, 8.0), REB_OK);
    c.random_seed = 43;
    assert_int_equal(reb_speed_create(&s3, &c, 8.0), REB_OK);
    double lo = INFINITY, hi = -INFINITY, diff = 0.0;
    for (size_t i = 0; i <= 80000; i++) {
        double t = (double)i * 1e-4, f = reb_speed_hz(s, t);
        lo = fmin(lo, f);
        hi = fmax(hi, f);
        assert_true(f == reb_speed_hz(s2, t));
        diff = fmax(diff, fabs(f - reb_speed_hz(s3, t)));
    }
    assert_true(lo >= 17.5 && hi <= 21.0);
    /* the extremes actually use the range (one side touches its limit within the grid bound) */
    assert_true(lo < 17.5 + 0.1 || hi > 21.0 - 0.1);
    assert_true(hi - lo > 1.0);
    assert_true(diff > 0.1);
    for (double t = 0.0; t <= 8.0; t += 0.777)
        assert_near(reb_speed_angle_rev(s, t), simpson_speed(s, 0.0, t, 4000), 1e-9);
    reb_speed_destroy(s);
    reb_speed_destroy(s2);
    reb_speed_destroy(s3);
}

static void test_table_monotone_no_overshoot(void **state)
{
    (void)state;
    /* a step with flat parts: a natural cubic spline would overshoot both plateaus */
    const double tt[] = {0.0, 0.4, 0.8, 1.0, 1.6, 2.0};
    const double vv[] = {10.0, 10.0, 30.0, 30.0, 30.0, 12.0};
    reb_speed_config c = test_table_config(tt, vv, 6, REB_INTERP_MONOTONE);
    reb_speed *s = NULL;
    assert_int_equal(reb_speed_create(&s, &c, 2.0), REB_OK);
    for (size_t r = 0; r + 1 < 6; r++) {
        double prev = vv[r];
        double lo = fmin(vv[r], vv[r + 1]), hi = fmax(vv[r], vv[r + 1]);
        for (int k = 0; k <= 200; k++) {
            double t = tt[r] + (tt[r + 1] - tt[r]) * k / 200.0, f = reb_speed_hz(s, t);
            assert_true(f >= lo - 1e-12 && f <= hi + 1e-12);
            /* monotone between rows, in the direction of the data */
            if (vv[r + 1] >= vv[r]) assert_true(f >= prev - 1e-12);
            else assert_true(f <= prev + 1e-12);
            prev = f;
        }
        assert_near(reb_speed_hz(s, tt[r]), vv[r], 1e-12);
    }
    /* the angle is the exact integral of the interpolant */
    for (double t = 0.05; t <= 2.0; t += 0.1731)
        assert_near(reb_speed_angle_rev(s, t), simpson_speed(s, 0.0, t, 20000), 1e-9);
    reb_speed_destroy(s);

    /* linear: trapezoids, exactly */
    c.interp = REB_INTERP_LINEAR;
    assert_int_equal(reb_speed_create(&s, &c, 2.0), REB_OK);
    assert_near(reb_speed_hz(s, 0.6), 20.0, 1e-12);
    assert_near(reb_speed_angle_rev(s, 0.8), 4.0 + 8.0, 1e-12);
    assert_near(reb_speed_angle_rev(s, 2.0), 4.0 + 8.0 + 6.0 + 18.0 + 8.4, 1e-12);
    reb_speed_destroy(s);
}

static void test_table_span_hold_and_zero_speed(void **state)
{
    (void)state;
    const double tt[] = {0.5, 1.0, 1.5, 2.0};
    const double vv[] = {8.0, 0.0, 0.0, 8.0};
    reb_speed_config c = test_table_config(tt, vv, 4, REB_INTERP_LINEAR);
    expect_error(&c, 2.0, REB_ERANGE, "spans");
    c.hold_ends = 1;
    reb_speed *s = NULL;
    assert_int_equal(reb_speed_create(&s, &c, 2.5), REB_OK);
    assert_near(reb_speed_hz(s, 0.2), 8.0, 0.0);
    assert_near(reb_speed_hz(s, 2.3), 8.0, 0.0);
    assert_near(reb_speed_angle_rev(s, 0.25), 2.0, 1e-12);
    assert_near(reb_speed_angle_rev(s, 1.0), 4.0 + 2.0, 1e-12);
    /* stopped on [1, 1.5]: the angle is flat, the next crossing lies after the restart */
    assert_near(reb_speed_angle_rev(s, 1.5), 6.0, 1e-12);
    double t;
    assert_int_equal(reb_speed_time_at_angle(s, 6.0 + 1e-6, 1.0, &t), REB_OK);
    assert_true(t > 1.5 && t < 1.5 + 1e-3);
    /* angle(1.5 + u) = 6 + 8 u^2: 7 rev at u = sqrt(1/8) */
    assert_int_equal(reb_speed_time_at_angle(s, 7.0, 0.0, &t), REB_OK);
    assert_near(t, 1.5 + sqrt(0.125), 1e-12);
    reb_speed_destroy(s);
    /* span covering [0, duration] needs no hold */
    c.hold_ends = 0;
    const double t2[] = {-0.1, 3.0};
    const double v2[] = {5.0, 5.0};
    c.table_t_s = t2;
    c.table_hz = v2;
    c.table_n = 2;
    c.interp = REB_INTERP_MONOTONE;
    assert_int_equal(reb_speed_create(&s, &c, 3.0), REB_OK);
    assert_near(reb_speed_angle_rev(s, 2.0), 10.0, 1e-12);
    reb_speed_destroy(s);
}

static void test_table_bad_rows(void **state)
{
    (void)state;
    double tt[] = {0.0, 0.5, 1.0, 1.5};
    double vv[] = {8.0, 9.0, 10.0, 11.0};
    reb_speed_config c = test_table_config(tt, vv, 4, REB_INTERP_MONOTONE);
    vv[2] = NAN;
    expect_error(&c, 1.0, REB_EINVAL, "row 2 (0-based)");
    vv[2] = -1.0;
    expect_error(&c, 1.0, REB_EINVAL, "row 2 (0-based)");
    vv[2] = INFINITY;
    expect_error(&c, 1.0, REB_EINVAL, "row 2 (0-based)");
    vv[2] = 10.0;
    tt[3] = 1.0;
    expect_error(&c, 1.0, REB_EINVAL, "row 3 (0-based)");
    tt[3] = 0.9;
    expect_error(&c, 1.0, REB_EINVAL, "row 3 (0-based)");
    tt[3] = NAN;
    expect_error(&c, 1.0, REB_EINVAL, "row 3 (0-based)");
    tt[3] = 1.5;
    c.table_n = 1;
    expect_error(&c, 1.0, REB_EINVAL, "rows");
    c.table_n = 4;
    c.table_hz = NULL;
    expect_error(&c, 1.0, REB_EINVAL, "NULL");
    c.table_hz = vv;
    c.interp = (reb_interp)7;
    expect_error(&c, 1.0, REB_EINVAL, "interp");
}

static void test_invalid_parameters(void **state)
{
    (void)state;
    reb_speed_config d = reb_speed_config_default(), c;
    c = d;
    expect_error(&c, 0.0, REB_EINVAL, "duration");
    expect_error(&c, NAN, REB_EINVAL, "duration");
    c.fm_amp_hz = 17.0;
    expect_error(&c, 1.0, REB_EINVAL, "fm_amp_hz");
    c.fm_amp_hz = -1.0;
    expect_error(&c, 1.0, REB_EINVAL, "fm_amp_hz");
    c = d;
    c.fm_rate_hz = 0.0;
    expect_error(&c, 1.0, REB_EINVAL, "fm_rate_hz");
    c = d;
    c.fm_phase_rad = NAN;
    expect_error(&c, 1.0, REB_EINVAL, "fm_phase_rad");
    c = d;
    c.shaft_hz = NAN;
    expect_error(&c, 1.0, REB_EINVAL, "shaft_hz");
    c.kind = REB_SPEED_CONSTANT;
    c.shaft_hz = -2.0;
    expect_error(&c, 1.0, REB_EINVAL, "shaft_hz");
    c = d;
    c.kind = REB_SPEED_RAMP;
    c.start_hz = -1.0;
    expect_error(&c, 1.0, REB_EINVAL, "start_hz");
    c.start_hz = 3.0;
    c.end_hz = NAN;
    expect_error(&c, 1.0, REB_EINVAL, "end_hz");
    c.end_hz = 3.0;
    c.ramp_start_s = -0.1;
    expect_error(&c, 1.0, REB_EINVAL, "ramp_start_s");
    c.ramp_start_s = 1.0;
    expect_error(&c, 1.0, REB_EINVAL, "ramp_start_s");
    c.ramp_start_s = 0.0;
    c.ramp_s = -1.0;
    expect_error(&c, 1.0, REB_EINVAL, "ramp_s");
    c = d;
    c.kind = REB_SPEED_RANDOM;
    c.random_min_hz = 17.0;
    expect_error(&c, 1.0, REB_EINVAL, "random_min_hz");
    c = d;
    c.kind = REB_SPEED_RANDOM;
    c.random_min_hz = -1.0;
    expect_error(&c, 1.0, REB_EINVAL, "random_min_hz");
    c.random_min_hz = 10.0;
    c.random_max_hz = NAN;
    expect_error(&c, 1.0, REB_EINVAL, "random_max_hz");
    c.random_max_hz = 20.0;
    c.random_bw_hz = 0.0;
    expect_error(&c, 1.0, REB_EINVAL, "random_bw_hz");
    c = d;
    c.kind = (reb_speed_kind)99;
    expect_error(&c, 1.0, REB_EINVAL, "kind");
}

static void test_sample_fills_speed(void **state)
{
    (void)state;
    reb_speed_config c = reb_speed_config_default();
    reb_speed *s = NULL;
    assert_int_equal(reb_speed_create(&s, &c, 1.0), REB_OK);
    double v[100];
    reb_speed_sample(s, 0.125, 1000.0, v, 100);
    for (size_t i = 0; i < 100; i++)
        assert_near(v[i], 1000.0 / 60.0 + 5.5 * sin(TWO_PI * (0.125 + (double)i / 1000.0)), 1e-12);
    reb_speed_destroy(s);
    reb_speed_destroy(NULL);
}

/* The speed bounds of a config, per family (the generator's impact-rate bound uses the maximum). */
static void test_config_bounds(void **state)
{
    (void)state;
    reb_speed_config c = reb_speed_config_default();
    c.kind = REB_SPEED_SINE;
    c.shaft_hz = 20.5;
    c.fm_amp_hz = -3.25; /* the sign of the amplitude does not matter to the bounds */
    assert_near(reb_speed_config_max_hz(&c), 23.75, 0);
    assert_near(reb_speed_config_min_hz(&c), 17.25, 0);
    c.kind = REB_SPEED_RAMP;
    c.start_hz = 31.5;
    c.end_hz = 7.25;
    assert_near(reb_speed_config_max_hz(&c), 31.5, 0);
    assert_near(reb_speed_config_min_hz(&c), 7.25, 0);
    c.kind = REB_SPEED_RANDOM;
    assert_near(reb_speed_config_max_hz(&c), c.random_max_hz, 0);
    const double t[3] = {0, 1, 2}, v[3] = {12.5, 3.75, 44.125};
    c = test_table_config(t, v, 3, REB_INTERP_LINEAR);
    assert_near(reb_speed_config_max_hz(&c), 44.125, 0);
    assert_near(reb_speed_config_min_hz(&c), 3.75, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_is_paper_profile),
        cmocka_unit_test(test_sine_angle_is_exact_integral),
        cmocka_unit_test(test_crossing_precision),
        cmocka_unit_test(test_constant_and_ramp),
        cmocka_unit_test(test_random_within_bounds),
        cmocka_unit_test(test_table_monotone_no_overshoot),
        cmocka_unit_test(test_table_span_hold_and_zero_speed),
        cmocka_unit_test(test_table_bad_rows),
        cmocka_unit_test(test_invalid_parameters),
        cmocka_unit_test(test_sample_fills_speed),
        cmocka_unit_test(test_config_bounds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
