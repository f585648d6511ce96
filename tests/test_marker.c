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

#include "analysis/analysis_internal.h"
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

/* The speed comparison against its definition sample by sample: the grid speed of
 * reb_marker_speed_grid (the interpolation between the interval midpoints, evaluated at each
 * t = i / fs) minus the truth, squared errors summed in sample order per block of REB__FBLK and
 * the blocks added in order, over the samples from the first to the last midpoint: the same bits
 * as reb_markers_compare, which takes each marker interval's samples together. On the paper's
 * record (order 4.88 and 1), on markers whose midpoints fall on samples, with 2 and 3 markers, on 1
 * and 2 threads. */
static void check_compare_per_sample(const double *t, size_t m, double order, const double *truth, size_t n,
                                     double fs)
{
    double *grid = test_calloc_d(n);
    assert_int_equal(reb_marker_speed_grid(t, m, order, fs, n, grid), REB_OK);
    const double first = 0.5 * (t[0] + t[1]), last = 0.5 * (t[m - 2] + t[m - 1]);
    double s2 = 0.0, mx = 0.0;
    size_t count = 0;
    for (size_t b0 = 0; b0 < n; b0 += REB__FBLK) {
        double part = 0.0;
        for (size_t i = b0; i < n && i < b0 + REB__FBLK; i++) {
            const double ti = (double)i / fs;
            if (ti < first || ti > last) continue;
            const double e = fabs(grid[i] - truth[i]);
            part += e * e;
            mx = e > mx ? e : mx;
            count++;
        }
        s2 += part;
    }
    assert_true(count > 0);
    for (unsigned th = 1; th <= 2; th++) {
        reb_marker_compare got;
        assert_int_equal(reb__markers_compare_mt(t, m, order, truth, n, fs, NULL, 0, th, &got), REB_OK);
        assert_int_equal(got.n_speed, count);
        assert_true(got.speed_max_hz == mx);
        assert_true(got.speed_rms_hz == sqrt(s2 / (double)count));
        /* against the grid speed itself every error is zero, also on a midpoint where the two
         * intervals meeting there differ in the last bit (an error of one ulp would show) */
        assert_int_equal(reb__markers_compare_mt(t, m, order, grid, n, fs, NULL, 0, th, &got), REB_OK);
        assert_int_equal(got.n_speed, count);
        assert_true(got.speed_max_hz == 0.0 && got.speed_rms_hz == 0.0);
    }
    free(grid);
}

static void test_marker_compare_per_sample(void **state)
{
    (void)state;
    double *speed = test_calloc_d(N), *truth = test_calloc_d(N), t[200];
    reb_speed *sp = paper_speed(speed);
    for (size_t i = 0; i < N; i++) truth[i] = speed[i] + 0.02 * sin(0.0031 * (double)i);
    for (int pass = 0; pass < 2; pass++) {
        const double order = pass ? 4.88 : 1.0;
        reb_recon_config rc = reb_recon_config_default(FS, order);
        size_t m = 0;
        assert_int_equal(reb_markers_reconstruct(&rc, speed, N, NULL, t, 200, &m), REB_OK);
        check_compare_per_sample(t, m, order, truth, N, FS);
    }
    /* midpoints exactly on samples (markers on even samples at 1024 Hz, intervals of 2 to 28
     * samples, neighbours up to 6 times apart in speed, where the two intervals meeting at a
     * midpoint give different values there): a sample on a midpoint is the interval's that ends
     * there */
    const size_t n2 = 3 * 1024;
    double *tr2 = test_calloc_d(n2), t2[200];
    for (size_t i = 0; i < n2; i++) tr2[i] = 64.0 + 3.0 * sin(0.01 * (double)i);
    size_t m2 = 0, a = 0;
    for (size_t k = 0; k < 150; k++, a += 1 + 4 * (k % 2) + (k * k) % 11) t2[m2++] = 2.0 * (double)a / 1024.0;
    check_compare_per_sample(t2, m2, 1.0, tr2, n2, 1024.0);
    check_compare_per_sample(t2 + 10, 2, 1.0, tr2, n2, 1024.0);
    check_compare_per_sample(t2 + 20, 3, 2.0, tr2, n2, 1024.0);
    reb_speed_destroy(sp);
    free(speed);
    free(truth);
    free(tr2);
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

/* ---- the threaded variants of the pipeline (analysis_internal.h): the public results, bit for bit ---- */

/* reb__markers_reconstruct_mt at 1, 2 and 3 threads against reb_markers_reconstruct (markers and
 * wave), for the configuration cfg on speed v[n]; returns the marker count. */
static size_t check_recon_mt(const reb_recon_config *cfg, const double *v, size_t n)
{
    const size_t nb = reb__nblocks(n);
    double *ref = test_calloc_d(n), *wave_ref = test_calloc_d(n), *wave = test_calloc_d(n);
    double *phi0 = test_calloc_d(nb + 1), sum = 0.0, sum_ref = 0.0;
    size_t m_ref = 0;
    assert_int_equal(reb_markers_reconstruct(cfg, v, n, wave_ref, ref, n, &m_ref), REB_OK);
    for (size_t i = 0; i < n; i++) sum_ref += v[i];
    assert_int_equal(reb__speed_scan(v, n, cfg, 1, phi0, &sum), REB_OK);
    assert_true(sum == sum_ref); /* the plain sum from sample 0 on */
    for (unsigned th = 1; th <= 3; th++) {
        for (int with_wave = 0; with_wave < 2; with_wave++) {
            double *t = NULL;
            size_t m = 0;
            memset(wave, 0, n * sizeof *wave);
            assert_int_equal(reb__markers_reconstruct_mt(cfg, v, n, phi0, with_wave ? wave : NULL, th, &t, &m), REB_OK);
            if (m != m_ref) fail_msg("%u threads, wave %d: %zu markers, one pass %zu", th, with_wave, m, m_ref);
            assert_memory_equal(t, ref, m * sizeof *t);
            if (with_wave) assert_memory_equal(wave, wave_ref, n * sizeof *wave);
            free(t);
        }
    }
    free(ref);
    free(wave_ref);
    free(wave);
    free(phi0);
    return m_ref;
}

/* The paper's profile over 10.5 s (4 blocks and a part) at shaft and bearing rate, each refinement,
 * a phase; the two configurations scanned side by side give the cycle counts of each alone. */
static void test_reconstruct_threads(void **state)
{
    (void)state;
    const size_t n = 262500;
    double *v = test_calloc_d(n);
    reb_speed_config sc = reb_speed_config_default();
    reb_speed *sp = NULL;
    assert_int_equal(reb_speed_create(&sp, &sc, 10.5), REB_OK);
    reb_speed_sample(sp, 0.0, FS, v, n);
    reb_speed_destroy(sp);
    const reb_refine refs[3] = {REB_REFINE_NONE, REB_REFINE_LINEAR, REB_REFINE_EXACT};
    for (int k = 0; k < 3; k++) {
        reb_recon_config c = reb_recon_config_default(FS, k == 1 ? 1.0 : 4.88);
        c.refine = refs[k];
        c.phase = k == 2 ? 0.3 : 0.0;
        size_t m = check_recon_mt(&c, v, n);
        assert_true(m > (k == 1 ? 170u : 840u)); /* 175 revolutions, 854 bearing cycles */
    }
    const size_t nb = reb__nblocks(n);
    reb_recon_config two[2] = {reb_recon_config_default(FS, 1.0), reb_recon_config_default(FS, 4.88)};
    double *both = test_calloc_d(2 * (nb + 1)), *one = test_calloc_d(nb + 1), sum;
    assert_int_equal(reb__speed_scan(v, n, two, 2, both, &sum), REB_OK);
    for (int k = 0; k < 2; k++) {
        assert_int_equal(reb__speed_scan(v, n, &two[k], 1, one, &sum), REB_OK);
        assert_memory_equal(both + (size_t)k * (nb + 1), one, (nb + 1) * sizeof *one);
    }
    free(both);
    free(one);
    free(v);
}

/* Crossings exactly on the first sample of blocks 1 .. 4: fs = 65536 Hz (= REB__FBLK per second),
 * 1 Hz, phase 1 - 2^-17, so the cycle count (exact in binary) is -2^-17 at the last sample of each
 * block and +2^-17 at the first one of the next: the previous sine comes from the entering count. */
static void test_reconstruct_block_edge(void **state)
{
    (void)state;
    const double fs = (double)REB__FBLK;
    const size_t n = 4 * REB__FBLK + 100;
    double *v = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) v[i] = 1.0;
    const reb_refine refs[3] = {REB_REFINE_NONE, REB_REFINE_LINEAR, REB_REFINE_EXACT};
    for (int k = 0; k < 3; k++) {
        reb_recon_config c = reb_recon_config_default(fs, 1.0);
        c.refine = refs[k];
        c.phase = 1.0 - ldexp(1.0, -17);
        assert_int_equal(check_recon_mt(&c, v, n), 4);
        double t[4];
        size_t m = 0;
        assert_int_equal(reb_markers_reconstruct(&c, v, n, NULL, t, 4, &m), REB_OK);
        for (size_t j = 0; j < 4; j++) {
            const double edge = (double)((j + 1) * REB__FBLK) / fs; /* sample j0 of block j + 1 */
            if (k == 0) assert_true(t[j] == edge);                  /* no refinement: that sample */
            else assert_true(fabs(t[j] - (edge - 0.5 / fs)) < 1e-9 / fs); /* the exact crossing half a sample earlier */
        }
    }
    free(v);
}

/* A speed so high that the room estimate is not trusted (count first, then fill), and a speed
 * with a stop: the same markers as the one-pass scan. */
static void test_reconstruct_threads_extremes(void **state)
{
    (void)state;
    const size_t n = 3 * REB__FBLK + 7;
    double *v = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) v[i] = 2.5e12 + 1e9 * sin(1e-3 * (double)i);
    reb_recon_config c = reb_recon_config_default(1000.0, 1.0);
    assert_true(check_recon_mt(&c, v, n) > n / 8);
    for (size_t i = 0; i < n; i++) v[i] = i > 70000 && i < 140000 ? 0.0 : 37.3;
    c = reb_recon_config_default(FS, 4.88);
    assert_true(check_recon_mt(&c, v, n) > 900); /* 5.06 s running at 182 cycles/s */
    free(v);
}

/* Pre-generated markers and the comparison with the truth at 1..3 threads: the public results. */
static void test_array_compare_threads(void **state)
{
    (void)state;
    const size_t n = 5 * REB__FBLK + 1234;
    double *v = test_calloc_d(n), *mk = test_calloc_d(n), *t_ref = test_calloc_d(n);
    reb_speed_config sc = reb_speed_config_default();
    reb_speed *sp = NULL;
    assert_int_equal(reb_speed_create(&sp, &sc, (double)n / FS), REB_OK);
    reb_speed_sample(sp, 0.0, FS, v, n);
    reb_speed_destroy(sp);
    reb_recon_config c = reb_recon_config_default(FS, 4.88);
    size_t m_ref = 0, k_max = 0;
    assert_int_equal(reb_markers_reconstruct(&c, v, n, NULL, t_ref, n, &m_ref), REB_OK);
    for (size_t k = 0; k < m_ref; k++) {
        size_t i = (size_t)floor(t_ref[k] * FS);
        mk[i] = 1.0;
        k_max = i > k_max ? i : k_max;
    }
    double *t_arr = test_calloc_d(n);
    size_t m_arr = 0;
    assert_int_equal(reb_markers_from_array(mk, n, FS, t_arr, n, &m_arr), REB_OK);
    assert_int_equal(m_arr, m_ref);
    /* the truth is slightly off the markers' speed: the errors are not zero */
    double *truth = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) truth[i] = v[i] + 0.01 * sin(0.013 * (double)i);
    reb_marker_compare want, got;
    assert_int_equal(reb_markers_compare(t_ref, m_ref, 4.88, truth, n, FS, t_arr, m_arr, &want), REB_OK);
    assert_true(want.n_speed > n - 2 * (size_t)(FS / (4.88 * 10.0)) && want.speed_rms_hz > 1e-3);
    for (unsigned th = 1; th <= 3; th++) {
        double *t = NULL;
        size_t m = 0;
        assert_int_equal(reb__markers_from_array_mt(mk, n, FS, th, &t, &m), REB_OK);
        assert_int_equal(m, m_arr);
        assert_memory_equal(t, t_arr, m * sizeof *t);
        free(t);
        assert_int_equal(reb__markers_compare_mt(t_ref, m_ref, 4.88, truth, n, FS, t_arr, m_arr, th, &got), REB_OK);
        assert_memory_equal(&got, &want, sizeof got);
    }
    /* errors name the sample by its index in the whole record, at any thread count */
    truth[3 * REB__FBLK + 5] = NAN;
    mk[2 * REB__FBLK + 9] = INFINITY;
    char msg[2][256];
    for (unsigned th = 1; th <= 2; th++) {
        double *t = NULL;
        size_t m = 0;
        reb_clear_error();
        assert_int_equal(reb__markers_compare_mt(t_ref, m_ref, 4.88, truth, n, FS, NULL, 0, th, &got), REB_EINVAL);
        assert_non_null(strstr(reb_last_error(), "true speed sample 196613 is NaN"));
        assert_int_equal(reb__markers_from_array_mt(mk, n, FS, th, &t, &m), REB_EINVAL);
        assert_null(t);
        snprintf(msg[th - 1], sizeof msg[0], "%s", reb_last_error());
        assert_non_null(strstr(msg[th - 1], "marker array sample 131081 is infinite"));
    }
    v[4 * REB__FBLK + 3] = -1.0;
    double *phi0 = test_calloc_d(reb__nblocks(n) + 1), sum;
    reb_clear_error();
    assert_int_equal(reb__speed_scan(v, n, &c, 1, phi0, &sum), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "speed sample 262147 is -1"));
    free(phi0);
    free(v);
    free(mk);
    free(t_ref);
    free(t_arr);
    free(truth);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_from_array),
        cmocka_unit_test(test_reconstruct_shaft),
        cmocka_unit_test(test_reconstruct_bearing),
        cmocka_unit_test(test_reconstruct_sparse_sine),
        cmocka_unit_test(test_marker_speed),
        cmocka_unit_test(test_marker_compare_per_sample),
        cmocka_unit_test(test_tacho),
        cmocka_unit_test(test_invalid),
        cmocka_unit_test(test_reconstruct_threads),
        cmocka_unit_test(test_reconstruct_block_edge),
        cmocka_unit_test(test_reconstruct_threads_extremes),
        cmocka_unit_test(test_array_compare_threads),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
