/* Run-up maps: scipy.signal.stft as the oracle of the frequency map and (at a constant speed whose
 * angle grid falls on the time samples) of the order map; an order line where it belongs in both
 * maps of a run-up and its order track's amplitude; the generator's BPFO ridge in the envelope
 * maps of a 600 -> 1800 rpm run-up (from its speed and from its pre-generated markers); the rpm
 * grid; errors.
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
#include "rebsim/maps.h"
#include "rebsim/marker.h"
#include "rebsim/pulse.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846
#define BPFO 4.88

/* Write x[n], the map and its STFT parameters for tests/support/stft_check.py and run it. */
static void scipy_oracle(const double *x, size_t n, const reb_map *m, double rate, size_t win, size_t hop, double tol)
{
    char *dir = test_mkdtemp("maps");
    assert_non_null(dir);
    char path[4200];
    test_write_f64(dir, "x.f64", x, n);
    const size_t nf = reb_map_frames(m), nb = reb_map_bins(m);
    test_write_f64(dir, "out.f64", reb_map_data(m), nf * nb);
    snprintf(path, sizeof path, "%s/params.json", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "{\"fs_hz\": %.17g, \"window_len\": %zu, \"hop\": %zu, \"nfft\": %zu, \"window\": \"hann\", "
               "\"scale\": \"amplitude\", \"first_bin\": %zu, \"bins\": %zu, \"frames\": %zu, \"tol\": %g}\n",
            rate, win, hop, win * reb_map_config_of(m)->zero_pad,
            (size_t)lround(reb_map_bin0(m) / reb_map_bin_step(m)), nb, nf, tol);
    fclose(f);
    char arg[4300];
    snprintf(arg, sizeof arg, "'%s'", dir);
    int rc = test_python("stft_check.py", arg);
    test_rmtree(dir);
    free(dir);
    if (rc == 77) skip();
    assert_int_equal(rc, 0);
}

/* shaft 10 -> 30 Hz in 6 s (theta = 10 t + 5 t^2 / 3), a component of order 3.5, amplitude 2.385 */
#define RU_FS 4000.0
#define RU_T 6.0
#define RU_Q 3.5
#define RU_A 2.385

static double *runup(size_t *n, double **speed)
{
    *n = (size_t)(RU_FS * RU_T);
    double *x = test_calloc_d(*n);
    *speed = test_calloc_d(*n);
    for (size_t i = 0; i < *n; i++) {
        const double t = (double)i / RU_FS, th = 10.0 * t + 5.0 * t * t / 3.0;
        (*speed)[i] = 10.0 + 10.0 * t / 3.0;
        x[i] = RU_A * sin(2.0 * PI * RU_Q * th) + 0.5 * sin(2.0 * PI * 222.0 * t); /* plus a fixed 222 Hz line */
    }
    return x;
}

/* time at which the run-up's shaft reaches k revolutions: 5/3 t^2 + 10 t - k = 0 */
static double t_at_rev(double k)
{
    const double a = 5.0 / 3.0, b = 10.0;
    return 2.0 * k / (b + sqrt(b * b + 4.0 * a * k));
}

static size_t peak_bin(const double *row, size_t a, size_t b)
{
    size_t k = a;
    for (size_t i = a; i <= b; i++)
        if (row[i] > row[k]) k = i;
    return k;
}

static void test_frequency_map_scipy(void **state)
{
    (void)state;
    size_t n;
    double *speed, *x = runup(&n, &speed);
    reb_map_config c = reb_map_config_default(REB_MAP_FREQUENCY, RU_FS, n);
    c.window_s = 0.256;
    c.zero_pad = 2;
    c.f_max_hz = 500.0;
    reb_map *m = NULL;
    assert_int_equal(reb_map_create(&m, &c, speed), REB_OK);
    assert_int_equal(reb_map_execute(m, x), REB_OK);
    scipy_oracle(x, n, m, RU_FS, 1024, 256, 1e-12);
    /* the order-3.5 line at 3.5 x the frame's speed, within one bin, in every frame; the 222 Hz
     * line stays at 222 Hz */
    const size_t nf = reb_map_frames(m), nb = reb_map_bins(m);
    const double df = reb_map_bin_step(m), *rpm = reb_map_frame_rpm(m), *t = reb_map_frame_time_s(m);
    for (size_t j = 0; j < nf; j++) {
        const double *row = reb_map_data(m) + j * nb;
        /* the mean over the frame's samples: the speed half a sample before the frame centre */
        assert_near(rpm[j], 60.0 * (10.0 + 10.0 * (t[j] - 0.5 / RU_FS) / 3.0), 1e-6);
        const double f = RU_Q * rpm[j] / 60.0;
        const size_t k = peak_bin(row, (size_t)((f - 20.0) / df), (size_t)((f + 20.0) / df));
        assert_true(fabs((double)k * df - f) <= df);
        const size_t k2 = peak_bin(row, (size_t)(212.0 / df), (size_t)(232.0 / df));
        if (fabs(f - 222.0) > 30.0) assert_true(fabs((double)k2 * df - 222.0) <= df);
    }
    reb_map_destroy(m);
    free(x);
    free(speed);
}

/* The order map of the same run-up: the component is a horizontal line at order 3.5 and its track
 * reads its amplitude; the fixed 222 Hz line moves through the orders. A cancelled execute stops
 * at its poll and leaves the object as good as new. */
static void test_order_map_runup(void **state)
{
    (void)state;
    size_t n;
    double *speed, *x = runup(&n, &speed);
    reb_map_config c = reb_map_config_default(REB_MAP_ORDER, RU_FS, n);
    c.window_rev = 16.0;
    c.order_max = 30.0;
    reb_map *m = NULL;
    assert_int_equal(reb_map_create(&m, &c, speed), REB_OK);
    assert_int_equal(reb_map_execute(m, x), REB_OK);
    const size_t nf = reb_map_frames(m), nb = reb_map_bins(m);
    const double dq = reb_map_bin_step(m);
    assert_near(dq, 1.0 / 16.0, 1e-12);
    assert_true(reb_map_samples_per_rev(m) >= 380); /* the first (slowest) revolution, 0.096 s at 4 kHz */
    double *tr = test_calloc_d(nf);
    assert_int_equal(reb_map_track(m, RU_Q, 0, tr), REB_OK);
    const double *rpm = reb_map_frame_rpm(m), *t = reb_map_frame_time_s(m);
    double worst = 0.0;
    for (size_t j = 0; j < nf; j++) {
        const double *row = reb_map_data(m) + j * nb;
        const size_t k = peak_bin(row, 0, nb - 1);
        assert_true(fabs((double)k * dq - RU_Q) <= dq);
        worst = fmax(worst, fabs(tr[j] / RU_A - 1.0));
        /* the frame's rpm is its 16 revolutions over their duration: from the analytic angle at the
         * frame's centre time, 8 revolutions either side */
        const double th_c = 10.0 * t[j] + 5.0 * t[j] * t[j] / 3.0;
        const double ta = t_at_rev(th_c - 8.0), tb = t_at_rev(th_c + 8.0);
        assert_true(fabs(rpm[j] - 60.0 * 16.0 / (tb - ta)) < 1e-3 * rpm[j]);
    }
    printf("order map: %zu frames x %zu bins (%zu samples/rev), track of order %.1f within %.2g %% of %.3f\n", nf,
           nb, reb_map_samples_per_rev(m), RU_Q, 100.0 * worst, RU_A);
    assert_true(worst < 0.005);
    /* cancellation: polled before each step of execute (here the angular resampling and the
     * frames); "stop" at either returns REB_ECANCELED there, and the next execute of the same
     * object gives the map above bit for bit */
    test_cancel cs = {0, 0, 0};
    c.cancel = test_cancel_poll;
    c.cancel_user = &cs;
    reb_map *mc = NULL;
    assert_int_equal(reb_map_create(&mc, &c, speed), REB_OK);
    for (int k = 1; k <= 2; k++) {
        cs = (test_cancel){0, k, 0};
        test_cancel_expect(reb_map_execute(mc, x), &cs, k);
    }
    cs = (test_cancel){0, 0, 0};
    assert_int_equal(reb_map_execute(mc, x), REB_OK);
    assert_int_equal(cs.polls, 2);
    assert_int_equal(reb_map_frames(mc), nf);
    assert_memory_equal(reb_map_data(mc), reb_map_data(m), nf * nb * sizeof(double));
    reb_map_destroy(mc);
    free(tr);
    reb_map_destroy(m);
    free(x);
    free(speed);
}

/* Constant 25 Hz at 2 kHz with 80 samples per revolution: the angle samples are the time samples
 * from the first marker (one revolution in), so the order map is scipy's STFT of x[80:] with the
 * axis in orders. Also: an order between bins reads its amplitude in the track (Hann). */
static void test_order_map_scipy(void **state)
{
    (void)state;
    const double fs = 2000.0;
    const size_t n = 12000;
    double *x = test_calloc_d(n), *speed = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) {
        const double t = (double)i / fs;
        speed[i] = 25.0;
        x[i] = 1.7 * cos(2.0 * PI * 25.0 * 2.3 * t + 0.4) + 0.9 * sin(2.0 * PI * 25.0 * 7.0 * t);
    }
    reb_map_config c = reb_map_config_default(REB_MAP_ORDER, fs, n);
    c.samples_per_rev = 80;
    c.window_rev = 12.8; /* 1024 samples */
    reb_map *m = NULL;
    assert_int_equal(reb_map_create(&m, &c, speed), REB_OK);
    assert_int_equal(reb_map_execute(m, x), REB_OK);
    assert_int_equal(reb_map_samples_per_rev(m), 80);
    /* the spline passes through the samples: equal to the rounding of the marker times */
    scipy_oracle(x + 80, n - 81, m, 80.0, 1024, 256, 1e-9);
    const size_t nf = reb_map_frames(m);
    double *tr = test_calloc_d(nf);
    assert_int_equal(reb_map_track(m, 2.3, 0, tr), REB_OK); /* 2.3 x 12.8 = bin 29.44 */
    for (size_t j = 0; j < nf; j++) assert_near(tr[j], 1.7, 1e-3 * 1.7);
    assert_int_equal(reb_map_track(m, 7.0, 0, tr), REB_OK);
    for (size_t j = 0; j < nf; j++) assert_near(tr[j], 0.9, 1e-3 * 0.9);
    assert_int_equal(reb_map_track(m, 45.0, 0, tr), REB_OK); /* beyond order 40 */
    assert_true(isnan(tr[0]));
    free(tr);
    reb_map_destroy(m);
    free(x);
    free(speed);
}

typedef struct {
    double *x, *marker, *speed;
    size_t n;
} gen_t;

static gen_t generate_runup(void)
{
    double *pulse = NULL;
    size_t np = 0;
    assert_int_equal(reb_pulse_builtin(25000.0, &pulse, &np), REB_OK);
    reb_gen_config c = reb_gen_config_default();
    c.duration_s = 10.0;
    c.speed.kind = REB_SPEED_RAMP;
    c.speed.start_hz = 10.0;
    c.speed.end_hz = 30.0;
    reb_synth *s = NULL;
    assert_int_equal(reb_synth_create(&s, &c, pulse, np), REB_OK);
    gen_t g;
    g.n = reb_synth_length(s);
    g.x = test_calloc_d(g.n);
    g.marker = test_calloc_d(g.n);
    g.speed = test_calloc_d(g.n);
    size_t ni = 0;
    assert_int_equal(reb_synth_run(s, g.x, g.marker, g.speed, NULL, 0, &ni), REB_OK);
    reb_synth_destroy(s);
    free(pulse);
    return g;
}

/* The BPFO ridge of a generated 600 -> 1800 rpm run-up where the generator puts it: in the envelope
 * order map at 4.88 in every frame (from the true speed and from the pre-generated markers), in
 * the envelope rpm-frequency map at 4.88 x the frame's speed; and on the rpm grid. */
static void test_bpfo_ridge(void **state)
{
    (void)state;
    gen_t g = generate_runup();
    const double fs = 25000.0;
    for (int from_markers = 0; from_markers < 2; from_markers++) {
        reb_map_config c = reb_map_config_default(REB_MAP_ORDER, fs, g.n);
        c.envelope = 1;
        reb_map *m = NULL;
        if (from_markers) {
            size_t nm = 0;
            int r = reb_markers_from_array(g.marker, g.n, fs, NULL, 0, &nm);
            assert_true(r == REB_ERANGE);
            double *t = test_calloc_d(nm);
            assert_int_equal(reb_markers_from_array(g.marker, g.n, fs, t, nm, &nm), REB_OK);
            assert_int_equal(reb_map_create_markers(&m, &c, t, nm, BPFO), REB_OK);
            free(t);
        } else {
            assert_int_equal(reb_map_create(&m, &c, g.speed), REB_OK);
        }
        assert_int_equal(reb_map_execute(m, g.x), REB_OK);
        const size_t nf = reb_map_frames(m), nb = reb_map_bins(m);
        const double dq = reb_map_bin_step(m);
        size_t off = 0;
        for (size_t j = 0; j < nf; j++) {
            const double *row = reb_map_data(m) + j * nb;
            const size_t k = peak_bin(row, (size_t)(4.0 / dq), (size_t)(6.0 / dq));
            if (fabs((double)k * dq - BPFO) > dq) off++;
        }
        printf("envelope order map (%s): %zu frames x %zu bins (bin %.3f order, top %.2f), BPFO peak off by more than "
               "a bin in %zu frames\n",
               from_markers ? "pre-generated markers" : "true speed", nf, nb, dq, reb_map_bin0(m) + dq * (double)(nb - 1),
               off);
        assert_int_equal(off, 0);
        /* rpm grid 600..1800 step 100: every bin filled, the binned ridge at 4.88 */
        double *grid = test_calloc_d(13 * nb);
        size_t count[13];
        assert_int_equal(reb_map_rpm_bins(m, 600.0, 100.0, 13, grid, count), REB_OK);
        for (size_t r = 1; r < 12; r++) {
            assert_true(count[r] > 0);
            const size_t k = peak_bin(grid + r * nb, (size_t)(4.0 / dq), (size_t)(6.0 / dq));
            assert_true(fabs((double)k * dq - BPFO) <= dq);
        }
        free(grid);
        reb_map_destroy(m);
    }
    reb_map_config c = reb_map_config_default(REB_MAP_FREQUENCY, fs, g.n);
    c.envelope = 1;
    c.window_s = 0.25; /* 4 Hz bins; the impact rate moves 2.4 Hz within a frame */
    reb_map *m = NULL;
    assert_int_equal(reb_map_create(&m, &c, g.speed), REB_OK);
    assert_int_equal(reb_map_execute(m, g.x), REB_OK);
    const size_t nf = reb_map_frames(m), nb = reb_map_bins(m);
    const double df = reb_map_bin_step(m), *rpm = reb_map_frame_rpm(m);
    size_t off = 0;
    for (size_t j = 0; j < nf; j++) {
        const double f = BPFO * rpm[j] / 60.0;
        const size_t k = peak_bin(reb_map_data(m) + j * nb, (size_t)(0.8 * f / df), (size_t)(1.2 * f / df));
        if (fabs((double)k * df - f) > df) off++;
    }
    printf("envelope rpm-frequency map: %zu frames x %zu bins (%.1f Hz), impact-rate peak off by more than a bin in "
           "%zu frames\n", nf, nb, df, off);
    assert_int_equal(off, 0);
    reb_map_destroy(m);
    free(g.x);
    free(g.marker);
    free(g.speed);
}

static void test_invalid(void **state)
{
    (void)state;
    const size_t n = 4000;
    double *speed = test_calloc_d(n), *x = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) speed[i] = 20.0;
    const reb_map_config good = reb_map_config_default(REB_MAP_FREQUENCY, 1000.0, n);
    reb_map_config c;
    reb_map *m = NULL;
#define BAD(stmt) assert_config_einval(reb_map_create_any, m, c, good, stmt)
#define reb_map_create_any(o, cc) reb_map_create(o, cc, speed)
    BAD(c.fs_hz = 0.0);
    BAD(c.n = 2);
    BAD(c.domain = (reb_map_domain)4);
    BAD(c.overlap = 1.0);
    BAD(c.zero_pad = 0);
    BAD(c.envelope = 2);
    BAD(c.window_s = 0.0);
    BAD(c.window_s = 10.0);                          /* longer than the 4 s record */
    BAD(c.f_max_hz = -5.0);
    BAD((c.envelope = 1, c.lp_hz = 600.0));          /* at Nyquist */
    BAD(c.domain = REB_MAP_ORDER; c.window_rev = 0.0);
    BAD(c.domain = REB_MAP_ORDER; c.window_rev = 100.0); /* 80 revolutions in the record */
    BAD(c.domain = REB_MAP_ORDER; c.samples_per_rev = 2);
    BAD(speed[7] = NAN);
    speed[7] = 20.0;
    BAD(speed[9] = -1.0);
    speed[9] = 20.0;
#undef reb_map_create_any
#undef BAD
    c = good;
    c.domain = REB_MAP_ORDER;
    assert_int_equal(reb_map_create(&m, &c, NULL), REB_EINVAL); /* an order map needs a speed */
    double t2[1] = {0.5};
    assert_int_equal(reb_map_create_markers(&m, &c, t2, 1, 1.0), REB_EINVAL);
    assert_int_equal(reb_map_create_markers(&m, &good, t2, 1, 1.0), REB_EINVAL); /* markers: order maps only */
    for (size_t i = 0; i < n; i++) speed[i] = 0.1;                                 /* 0.4 revolutions */
    assert_int_equal(reb_map_create(&m, &c, speed), REB_EINVAL);
    /* a frequency map without a speed has no rpm: no rpm grid, no track */
    assert_int_equal(reb_map_create(&m, &good, NULL), REB_OK);
    assert_true(isnan(reb_map_frame_rpm(m)[0]));
    x[100] = INFINITY;
    assert_int_equal(reb_map_execute(m, x), REB_EINVAL);
    double out[200 * 51];
    assert_int_equal(reb_map_rpm_bins(m, 0.0, 10.0, 2, out, NULL), REB_EINVAL);
    assert_int_equal(reb_map_track(m, 1.0, 0, out), REB_EINVAL);
    assert_int_equal(reb_map_track(m, -1.0, 0, out), REB_EINVAL);
    reb_map_destroy(m);
    reb_map_destroy(NULL);
    free(speed);
    free(x);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frequency_map_scipy),
        cmocka_unit_test(test_order_map_runup),
        cmocka_unit_test(test_order_map_scipy),
        cmocka_unit_test(test_bpfo_ridge),
        cmocka_unit_test(test_invalid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
