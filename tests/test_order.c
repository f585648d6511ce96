/* Angular resampling, envelope order spectrum, sharpness; the paper's conclusion on generated
 * signals (Sec. 3.2.5): pre-generated markers give the sharpest fault line.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <gsl/gsl_interp.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rebsim/envelope.h"
#include "rebsim/error.h"
#include "rebsim/marker.h"
#include "rebsim/order.h"
#include "rebsim/pulse.h"
#include "rebsim/spectrum.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846

/* Linear chirp of the shaft: f(t) = F0 + (F1 - F0) t / T, theta(t) = F0 t + (F1 - F0) t^2 / (2 T).
 * The signal is sin(2 pi Q theta(t)): order Q exactly, at a frequency rising from 73 to 219 Hz. */
#define CH_FS 10000.0
#define CH_T 4.0
#define CH_F0 10.0
#define CH_F1 30.0
#define CH_Q 7.3

static double chirp_time_at_rev(double k)
{
    /* a t^2 + b t - k = 0, a = (F1 - F0) / (2T), b = F0 */
    double a = (CH_F1 - CH_F0) / (2.0 * CH_T), b = CH_F0;
    return 2.0 * k / (b + sqrt(b * b + 4.0 * a * k));
}

/* Local order from each pair of consecutive upward zero crossings of y (angle axis in rev). */
static double worst_order_error(const double *y, const double *ang, size_t len, double q)
{
    double prev = -1.0, worst = 0.0;
    for (size_t j = 1; j < len; j++) {
        if (y[j - 1] < 0.0 && y[j] >= 0.0) {
            double a = ang[j - 1] + (ang[j] - ang[j - 1]) * y[j - 1] / (y[j - 1] - y[j]);
            if (prev >= 0.0) worst = fmax(worst, fabs(1.0 / (a - prev) / q - 1.0));
            prev = a;
        }
    }
    return worst;
}

static void test_chirp_constant_order(void **state)
{
    (void)state;
    const size_t n = (size_t)(CH_FS * CH_T);
    double *x = test_calloc_d(n), t[100];
    for (size_t i = 0; i < n; i++) {
        double ti = (double)i / CH_FS;
        x[i] = sin(2.0 * PI * CH_Q * (CH_F0 * ti + (CH_F1 - CH_F0) * ti * ti / (2.0 * CH_T)));
    }
    size_t m = 0;
    for (double k = 1.0; chirp_time_at_rev(k) <= (double)(n - 1) / CH_FS; k += 1.0) t[m++] = chirp_time_at_rev(k);
    assert_true(m > 70);
    const reb_angle_map maps[] = {REB_MAP_CUBIC, REB_MAP_LINEAR};
    const reb_order_interp kinds[] = {REB_ORDER_CSPLINE, REB_ORDER_STEFFEN, REB_ORDER_LINEAR};
    for (size_t mi = 0; mi < 2; mi++) {
        for (size_t ki = 0; ki < 3; ki++) {
            reb_resample_config rc = reb_resample_config_default(CH_FS, 1.0);
            rc.samples_per_cycle = 128;
            rc.map = maps[mi];
            rc.interp = kinds[ki];
            reb_resampler *r = NULL;
            assert_int_equal(reb_resampler_create(&r, &rc, n, t, m), REB_OK);
            size_t len = reb_resampler_len(r);
            assert_int_equal(len, (m - 1) * 128);
            double *y = test_calloc_d(len), *ang = test_calloc_d(len), *tt = test_calloc_d(len);
            assert_int_equal(reb_resampler_execute(r, x, y, tt, ang), REB_OK);
            /* Exact markers land on whole revolutions: the resampled times are those markers. */
            assert_true(tt[0] == t[0] && tt[128] == t[1]);
            double w = worst_order_error(y, ang, len, CH_Q);
            print_message("map %d interp %d: worst local order error %.3g %%\n", (int)maps[mi],
                          (int)kinds[ki], 100.0 * w);
            /* The paper's linear map assumes a constant speed within each revolution; the speed
             * here changes by 5 % (first revolution) to 0.6 % (last) per revolution, so only the
             * cubic map meets 0.1 % everywhere (its worst case is in the first revolutions). */
            if (maps[mi] == REB_MAP_CUBIC && w > 1e-3) fail_msg("local order error %.3g", w);
            if (maps[mi] == REB_MAP_LINEAR && w > 2e-2) fail_msg("linear map error %.3g", w);
            reb_resampler_destroy(r);
            free(y);
            free(ang);
            free(tt);
        }
    }
    free(x);
}

/* The resampler's own uniform-grid interpolants give the values of GSL's (gsl_interp_linear,
 * _cspline: natural cubic spline, _steffen) on the grid t_i = i / fs, to rounding: random data
 * (and a short record, n = 3 and 4, where the spline system has one or two unknowns), random
 * markers, every interpolation evaluated at the resampler's output times. The 600000-sample
 * records are longer than one spline window (2^17 samples): sparse angle samples (37 per cycle,
 * each in its own short window) and dense ones (60000 per cycle, windows of some 45000 samples
 * meeting inside the record) give GSL's spline of the whole record. */
static void test_interp_matches_gsl(void **state)
{
    (void)state;
    const size_t sizes[] = {3, 4, 5, 200, 5000, 600000, 600000};
    const reb_order_interp kinds[] = {REB_ORDER_LINEAR, REB_ORDER_CSPLINE, REB_ORDER_STEFFEN};
    const gsl_interp_type *types[3] = {gsl_interp_linear, gsl_interp_cspline, gsl_interp_steffen};
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 7);
    for (size_t si = 0; si < sizeof sizes / sizeof *sizes; si++) {
        const size_t n = sizes[si];
        /* long records at 1 Hz: instants in samples are then exact, so that the rounding of
         * t fs (some n ulp) does not hide what the windows do */
        const double fs = n > 5000 ? 1.0 : 1000.0;
        double *x = test_calloc_d(n), *tg = test_calloc_d(n), t[12];
        for (size_t i = 0; i < n; i++) {
            tg[i] = (double)i / fs;
            /* runs of equal and monotone values exercise Steffen's limiter */
            x[i] = (i % 7 == 3 && i > 0) ? x[i - 1] : gsl_rng_uniform(rng) - 0.5;
        }
        const double span = (double)(n - 1) / fs;
        const size_t m = n > 12 ? 12 : 2;
        for (size_t k = 0; k < m; k++) t[k] = span * ((double)k + 0.3 * gsl_rng_uniform(rng)) / (double)m;
        t[m - 1] = span;
        for (size_t ki = 0; ki < 3; ki++) {
            reb_resample_config rc = reb_resample_config_default(fs, 1.0);
            rc.samples_per_cycle = si == 6 ? 60000 : 37;
            rc.interp = kinds[ki];
            reb_resampler *r = NULL;
            assert_int_equal(reb_resampler_create(&r, &rc, n, t, m), REB_OK);
            size_t len = reb_resampler_len(r);
            double *y = test_calloc_d(len), *tt = test_calloc_d(len);
            assert_int_equal(reb_resampler_execute(r, x, y, tt, NULL), REB_OK);
            gsl_interp *gi = gsl_interp_alloc(types[ki], n);
            assert_non_null(gi);
            assert_int_equal(gsl_interp_init(gi, tg, x, n), 0);
            double worst = 0.0;
            for (size_t j = 0; j < len; j++) {
                double tj = fmin(tg[n - 1], tt[j]);
                worst = fmax(worst, fabs(y[j] - gsl_interp_eval(gi, tg, x, tj, NULL)));
            }
            if (worst > 1e-12) fail_msg("n %zu, interpolation %d: %.3g from GSL", n, (int)kinds[ki], worst);
            gsl_interp_free(gi);
            reb_resampler_destroy(r);
            free(y);
            free(tt);
        }
        free(x);
        free(tg);
    }
    gsl_rng_free(rng);
}

static void test_antialias(void **state)
{
    (void)state;
    /* 10 Hz shaft, exact markers every 0.1 s, 32 samples per revolution (320 samples/s, Nyquist
     * 160 Hz): the order-3.25 component (32.5 Hz) must survive, a 3 kHz component would alias.
     * An 8th-order zero-phase low-pass at 100 Hz removes it first: gain (100/3000)^16 ~ 0 at 3 kHz,
     * 1 - 2e-8 at 32.5 Hz. Checked in the interior (the filter's end effects, envelope.h). */
    const double fs = 10000.0;
    const size_t n = 20000;
    double *x = test_calloc_d(n), t[21];
    for (size_t i = 0; i < n; i++) {
        double ti = (double)i / fs;
        x[i] = sin(2.0 * PI * 32.5 * ti) + 0.5 * sin(2.0 * PI * 3000.0 * ti);
    }
    for (size_t k = 0; k < 20; k++) t[k] = 0.1 * (double)k;
    double err[2];
    for (int aa = 0; aa < 2; aa++) {
        reb_resample_config rc = reb_resample_config_default(fs, 1.0);
        rc.samples_per_cycle = 32;
        rc.antialias_hz = aa ? 100.0 : 0.0;
        reb_resampler *r = NULL;
        assert_int_equal(reb_resampler_create(&r, &rc, n, t, 20), REB_OK);
        size_t len = reb_resampler_len(r);
        double *y = test_calloc_d(len), *ang = test_calloc_d(len);
        assert_int_equal(reb_resampler_execute(r, x, y, NULL, ang), REB_OK);
        err[aa] = 0.0;
        for (size_t j = 64; j + 64 < len; j++) err[aa] = fmax(err[aa], fabs(y[j] - sin(2.0 * PI * 3.25 * ang[j])));
        reb_resampler_destroy(r);
        free(y);
        free(ang);
    }
    print_message("max deviation without anti-alias %.3g, with %.3g\n", err[0], err[1]);
    assert_true(err[0] > 0.3);
    assert_true(err[1] < 1e-3);
    free(x);
}

static void test_auto_spc(void **state)
{
    (void)state;
    /* Longest interval 0.01864 s at 25 kHz = 466 samples = 2 x 233 -> 480 = 2^5 3 5. */
    const double t1[] = {0.0, 0.01, 0.01 + 0.01864, 0.035};
    assert_int_equal(reb_order_auto_spc(t1, 4, 25000.0), 480);
    const double t2[] = {0.0, 0.02}; /* 500 = 2^2 5^3 is already smooth */
    assert_int_equal(reb_order_auto_spc(t2, 2, 25000.0), 500);
    const double t3[] = {0.0, 0.0001, 0.0002}; /* 2.5 samples: at least 8 */
    assert_int_equal(reb_order_auto_spc(t3, 3, 25000.0), 8);
    const double t4[] = {0.0, 0.00044}; /* 11 samples -> 12 */
    assert_int_equal(reb_order_auto_spc(t4, 2, 25000.0), 12);
    const double t5[] = {0.0, 0.0974}; /* 2435 = 5 x 487 -> 2450 = 2 5^2 7^2 */
    assert_int_equal(reb_order_auto_spc(t5, 2, 25000.0), 2450);
    const double bad[] = {0.0, 0.02, 0.01};
    assert_int_equal(reb_order_auto_spc(bad, 3, 25000.0), 0);
    assert_int_equal(reb_order_auto_spc(t2, 1, 25000.0), 0);
    assert_int_equal(reb_order_auto_spc(t2, 2, 0.0), 0);
}

static void test_sharpness(void **state)
{
    (void)state;
    double amp[200] = {0};
    reb_sharpness sh;
    amp[100] = 2.0;
    amp[97] = 0.1; /* 4.85: in the band, 3 bins from the peak */
    assert_int_equal(reb_sharpness_measure(amp, 200, 0.05, 5.0, 0.25, 0.05, &sh), REB_OK);
    assert_int_equal(sh.bin, 100);
    assert_true(fabs(sh.sharpness - 4.0 / 4.01) < 1e-12);
    for (size_t k = 0; k < 200; k++) amp[k] = 1.0;
    amp[100] = 2.0;
    assert_int_equal(reb_sharpness_measure(amp, 200, 0.05, 5.0, 0.25, 0.05, &sh), REB_OK);
    /* 11 bins in 4.75..5.25: energy 10 + 4, of which 1 + 4 + 1 within one bin of the peak. */
    assert_true(fabs(sh.sharpness - 6.0 / 14.0) < 1e-12);
    assert_true(fabs(sh.peak_to_mean - 2.0 / (12.0 / 11.0)) < 1e-12);
    /* the floor: median of the flanks 4.0..4.75 and 5.25..6.0 (30 bins of 1.0), 11 band bins */
    assert_int_equal(sh.floor_bins, 30);
    assert_int_equal(sh.band_bins, 11);
    assert_true(sh.floor == 1.0);
    /* threshold: P_fa(t) = 0.01 for M = 11 band bins, floor the 15th of 30 flank bins (order.h),
     * solved by scipy (integrate.quad of stats.beta(15, 16).pdf(u) (1 - (1 - (1 - u)^(t^2))^11),
     * optimize.brentq): 3.6305207262649883; M = 501, m = 1500: 3.9660095236201345 */
    assert_true(fabs(sh.floor_threshold - 3.6305207262649883) < 1e-6);
    assert_false(sh.above_floor); /* 2.0 < 3.63 x 1.0 */
    amp[100] = 3.7;
    assert_int_equal(reb_sharpness_measure(amp, 200, 0.05, 5.0, 0.25, 0.05, &sh), REB_OK);
    assert_true(sh.above_floor);
    assert_int_equal(reb_sharpness_measure(amp, 200, 0.0, 5.0, 0.25, 0.05, &sh), REB_EINVAL);
    assert_int_equal(reb_sharpness_measure(amp, 200, 0.05, 50.0, 0.25, 0.05, &sh), REB_ENODATA);
}

/* The noise-floor flag on noise alone: amplitudes of complex Gaussian noise (Rayleigh), 20000
 * bands of 9 and of 501 bins with flanks of 24 and 1500 bins. The threshold accounts for the
 * floor being estimated from the flanks, so a band's largest bin passes it with probability 0.01:
 * the rate must lie within 0.7 .. 1.35 % (5 binomial sigma of 20000 trials at 1 %: 0.07 % each;
 * measured 1.18 % and 1.04 %). */
static void test_sharpness_floor_noise(void **state)
{
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    assert_non_null(r);
    gsl_rng_set(r, 7);
    const size_t widths[2] = {4, 250}; /* half band in bins: 9 and 501 band bins */
    for (size_t w = 0; w < 2; w++) {
        const size_t hb = widths[w], nb = 10 * hb + 10;
        double *amp = test_calloc_d(nb);
        size_t pass = 0, trials = 20000;
        for (size_t t = 0; t < trials; t++) {
            for (size_t k = 0; k < nb; k++) amp[k] = hypot(gsl_ran_gaussian(r, 1.0), gsl_ran_gaussian(r, 1.0));
            reb_sharpness sh;
            assert_int_equal(reb_sharpness_measure(amp, nb, 1.0, (double)(nb / 2), (double)hb, 1.0, &sh), REB_OK);
            assert_int_equal(sh.band_bins, 2 * hb + 1);
            assert_int_equal(sh.floor_bins, 6 * hb);
            if (hb == 250) assert_true(fabs(sh.floor_threshold - 3.9660095236201345) < 1e-6);
            pass += (size_t)sh.above_floor;
        }
        const double rate = (double)pass / (double)trials;
        print_message("band of %zu bins: %.2f %% of noise bands above the floor\n", 2 * hb + 1, 100.0 * rate);
        if (!(rate > 0.007 && rate < 0.0135)) fail_msg("false-alarm rate %.4f for %zu bins", rate, 2 * hb + 1);
        free(amp);
    }
    gsl_rng_free(r);
}

/* A constant-speed AM signal with exact shaft markers: the envelope order spectrum has its line
 * at the modulation order with the amplitude of spectrum.h (derivation as in test_envelope.c:
 * Ghp Glp m with both gains ~1, here evaluated in orders). */
static void test_order_envelope_am(void **state)
{
    (void)state;
    const double fs = 25000.0, shaft = 20.0, q = 4.88, m_depth = 0.4;
    const size_t n = 50000; /* 2 s, 40 revolutions */
    double *x = test_calloc_d(n), t[64];
    for (size_t i = 0; i < n; i++) {
        double ti = (double)i / fs;
        x[i] = (1.0 + m_depth * cos(2.0 * PI * q * shaft * ti)) * sin(2.0 * PI * 6000.0 * ti);
    }
    size_t m = 0;
    for (size_t k = 0; (double)k / shaft <= (double)(n - 1) / fs; k++) t[m++] = (double)k / shaft;
    reb_order_config oc = reb_order_config_default(fs, 1.0, shaft);
    oc.resample.samples_per_cycle = 2048; /* 41 kHz equivalent: the 6 kHz carrier is kept */
    reb_order_analysis *o = NULL;
    assert_int_equal(reb_order_create(&o, &oc, n, t, m), REB_OK);
    size_t nb = reb_order_spectrum_len(o);
    double df = reb_order_df(o), *amp = test_calloc_d(nb);
    assert_true(fabs(df - 1.0 / (double)(m - 1)) < 1e-12);
    assert_int_equal(reb_order_execute(o, x, NULL, NULL, amp), REB_OK);
    size_t k;
    double v;
    assert_int_equal(reb_spectrum_peak(amp, nb, df, 1.0, 20.0, &k, &v), REB_OK);
    if (fabs((double)k * df - q) > df) fail_msg("order line at %g, expected %g", (double)k * df, q);
    /* 4.88 x 39 rev = 190.3 cycles: 0.32 bin off a bin, rectangular scalloping
     * sinc(0.32) = 0.84 at most; check the flat-top window, which reads within 0.02 dB. */
    reb_order_destroy(o);
    oc.env.window = REB_WINDOW_FLATTOP;
    assert_int_equal(reb_order_create(&o, &oc, n, t, m), REB_OK);
    assert_int_equal(reb_order_execute(o, x, NULL, NULL, amp), REB_OK);
    assert_int_equal(reb_spectrum_peak(amp, nb, df, 1.0, 20.0, &k, &v), REB_OK);
    if (fabs(v / m_depth - 1.0) > 0.02) fail_msg("order line amplitude %g, expected %g", v, m_depth);
    reb_order_destroy(o);
    free(x);
    free(amp);
}

static void test_invalid(void **state)
{
    (void)state;
    double x[100] = {0}, t_ok[] = {0.001, 0.002, 0.003}, t_bad[] = {0.001, 0.003, 0.002};
    double t_out[] = {0.001, 0.5};
    reb_resample_config rc = reb_resample_config_default(10000.0, 1.0);
    reb_resampler *r = NULL;
    reb_clear_error();
    assert_int_equal(reb_resampler_create(&r, &rc, 100, t_bad, 3), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
    assert_int_equal(reb_resampler_create(&r, &rc, 100, t_ok, 1), REB_EINVAL);
    assert_int_equal(reb_resampler_create(&r, &rc, 100, t_out, 2), REB_ERANGE);
    assert_int_equal(reb_resampler_create(&r, &rc, 0, t_ok, 3), REB_EINVAL);
    rc.samples_per_cycle = 1;
    assert_int_equal(reb_resampler_create(&r, &rc, 100, t_ok, 3), REB_EINVAL);
    rc.samples_per_cycle = 16;
    rc.antialias_hz = 5000.0;
    assert_int_equal(reb_resampler_create(&r, &rc, 100, t_ok, 3), REB_EINVAL);
    rc.antialias_hz = 0.0;
    assert_int_equal(reb_resampler_create(&r, &rc, 100, t_ok, 3), REB_OK);
    double y[32];
    x[7] = NAN;
    assert_int_equal(reb_resampler_execute(r, x, y, NULL, NULL), REB_EINVAL);
    reb_resampler_destroy(r);
    reb_resampler_destroy(NULL);

    /* Cut-offs converted to orders at or above the angle-domain Nyquist order. */
    x[7] = 0.0;
    reb_order_config oc = reb_order_config_default(10000.0, 1.0, 1000.0);
    oc.resample.samples_per_cycle = 16; /* Nyquist 8 orders; 2000 Hz / 1000 Hz = 2, 500 Hz -> 0.5 */
    reb_order_analysis *o = NULL;
    oc.env.hp_hz = 9000.0;
    reb_clear_error();
    assert_int_equal(reb_order_create(&o, &oc, 100, t_ok, 3), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "Nyquist"));
    oc.shaft_hz = 0.0;
    assert_int_equal(reb_order_create(&o, &oc, 100, t_ok, 3), REB_EINVAL);
    reb_order_destroy(NULL);

    /* Markers from a speed array: lengths must agree; a stopped shaft gives no marker. */
    double speed[100];
    for (size_t i = 0; i < 100; i++) speed[i] = 1000.0;
    oc = reb_order_config_default(10000.0, 1.0, 1000.0);
    oc.resample.samples_per_cycle = 16;
    oc.env.hp_hz = 0.0;
    oc.env.lp_hz = 0.0;
    reb_clear_error();
    assert_int_equal(reb_order_create_from_speed(&o, &oc, 100, speed, 99), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "different lengths"));
    assert_int_equal(reb_order_create_from_speed(&o, &oc, 100, speed, 100), REB_OK);
    assert_int_equal(reb_order_len(o), (9 - 1) * 16); /* crossings at 1..9 ms */
    reb_order_destroy(o);
    for (size_t i = 0; i < 100; i++) speed[i] = 0.0;
    assert_int_equal(reb_order_create_from_speed(&o, &oc, 100, speed, 100), REB_ENODATA);
    speed[4] = NAN;
    assert_int_equal(reb_order_create_from_speed(&o, &oc, 100, speed, 100), REB_EINVAL);
}

/* ---- generated signals (Sec. 3.2.5, the paper's conclusion) ----
 * The generator's reference case (25 kHz, 1 s, 1000 rpm +/- 5.5 Hz at 1 Hz, BPFO 4.88, 2 % jitter)
 * with the built-in base pulse. Envelope order spectra from pre-generated markers (order 4.88: one
 * cycle per impact), reconstructed shaft markers (order 1) and reconstructed bearing markers
 * (order 4.88), and the frequency-domain envelope spectrum. Sharpness as order.h: +/- 0.25 order
 * band, +/- 1 bin peak. The smearing by the markers is measured at constant amplitude
 * (REB_AMP_NONE); the FRF amplitude law, which the built-in pulse's 20 Hz mount mode makes vary
 * from 0.6 to 1.5 over the speed range, adds the same sidebands to every line of every set
 * (test_generated_frf_sidebands). */
typedef struct {
    double *signal, *marker, *speed;
    reb_impact *imp;
    size_t n, n_imp;
} gen_run;

static void generate(uint64_t seed, reb_amp_mode amp, gen_run *g)
{
    reb_gen_config cfg = reb_gen_config_default();
    cfg.impacts.seed = seed;
    cfg.amp = amp;
    double *pulse = NULL;
    size_t np = 0;
    assert_int_equal(reb_pulse_builtin(cfg.fs_hz, &pulse, &np), REB_OK);
    reb_synth *s = NULL;
    if (reb_synth_create(&s, &cfg, pulse, np) != REB_OK) fail_msg("synth: %s", reb_last_error());
    g->n = reb_synth_length(s);
    g->signal = test_calloc_d(g->n);
    g->marker = test_calloc_d(g->n);
    g->speed = test_calloc_d(g->n);
    g->imp = calloc(g->n, sizeof *g->imp);
    assert_non_null(g->imp);
    assert_int_equal(reb_synth_run(s, g->signal, g->marker, g->speed, g->imp, g->n, &g->n_imp), REB_OK);
    reb_synth_destroy(s);
    free(pulse);
}

static void gen_free(gen_run *g)
{
    free(g->signal);
    free(g->marker);
    free(g->speed);
    free(g->imp);
}

/* Sharpness of the envelope order spectrum's fault line h x 4.88 for h = 1 .. n_h (sh[h - 1]). */
static void order_sharpness_h(const gen_run *g, const double *t, size_t m, double order, double shaft_hz,
                              size_t n_h, double *sh_out, double *peak_order, double *df_out)
{
    reb_order_config oc = reb_order_config_default(25000.0, order, shaft_hz);
    oc.resample.samples_per_cycle = (size_t)ceil(2048.0 / order); /* >= 25 kHz equivalent */
    reb_order_analysis *o = NULL;
    if (reb_order_create(&o, &oc, g->n, t, m) != REB_OK) fail_msg("order: %s", reb_last_error());
    size_t nb = reb_order_spectrum_len(o);
    double *amp = test_calloc_d(nb), df = reb_order_df(o);
    assert_int_equal(reb_order_execute(o, g->signal, NULL, NULL, amp), REB_OK);
    for (size_t h = 1; h <= n_h; h++) {
        reb_sharpness sh;
        assert_int_equal(reb_sharpness_measure(amp, nb, df, 4.88 * (double)h, 0.25, df, &sh), REB_OK);
        sh_out[h - 1] = sh.sharpness;
        if (h == 1 && peak_order) *peak_order = sh.f_peak;
    }
    if (df_out) *df_out = df;
    reb_order_destroy(o);
    free(amp);
}

static double order_sharpness(const gen_run *g, const double *t, size_t m, double order,
                              double shaft_hz, double *peak_order, double *df_out)
{
    double s;
    order_sharpness_h(g, t, m, order, shaft_hz, 1, &s, peak_order, df_out);
    return s;
}

static double mean_speed(const gen_run *g)
{
    double mean_hz = 0.0;
    for (size_t i = 0; i < g->n; i++) mean_hz += g->speed[i];
    return mean_hz / (double)g->n;
}

static void test_generated_markers_and_sharpness(void **state)
{
    (void)state;
    const uint64_t seeds[] = {1, 2, 3, 4, 5};
    for (size_t si = 0; si < 5; si++) {
        gen_run g;
        generate(seeds[si], REB_AMP_NONE, &g);
        const double fs = 25000.0;
        double *tp = test_calloc_d(g.n_imp + 1), ts[64], tb[256];
        size_t mp = 0, ms = 0, mb = 0;
        /* (a) one pre-generated marker per impact */
        assert_int_equal(reb_markers_from_array(g.marker, g.n, fs, tp, g.n_imp + 1, &mp), REB_OK);
        if (mp != g.n_imp || mp < 81 || mp > 83) fail_msg("seed %llu: %zu markers, %zu impacts",
                                                          (unsigned long long)seeds[si], mp, g.n_imp);
        for (size_t k = 0; k < mp; k++) assert_true(fabs(tp[k] - (double)g.imp[k].start / fs) < 1e-12);
        /* (b) reconstructed shaft and bearing markers */
        reb_recon_config rs = reb_recon_config_default(fs, 1.0), rb = reb_recon_config_default(fs, 4.88);
        assert_int_equal(reb_markers_reconstruct(&rs, g.speed, g.n, NULL, ts, 64, &ms), REB_OK);
        assert_int_equal(reb_markers_reconstruct(&rb, g.speed, g.n, NULL, tb, 256, &mb), REB_OK);
        assert_int_equal(ms, 16);
        assert_true(mb >= 78 && mb <= 82);
        /* Each reconstructed marker within 1 % of a sample of the analytic crossing of the
         * generator's exact profile (marker k = cycle k + 1: angle (k + 1) / order). */
        reb_gen_config gc = reb_gen_config_default();
        reb_speed *prof = NULL;
        assert_int_equal(reb_speed_create(&prof, &gc.speed, gc.duration_s), REB_OK);
        for (size_t k = 0; k < ms + mb; k++) {
            double ord = k < ms ? 1.0 : 4.88, tk, tm = k < ms ? ts[k] : tb[k - ms];
            size_t c = k < ms ? k : k - ms;
            assert_int_equal(reb_speed_time_at_angle(prof, (double)(c + 1) / ord, 0.0, &tk), REB_OK);
            if (fabs(tm - tk) * fs > 0.01) fail_msg("marker %zu (order %g): %.3g samples off", c, ord, (tm - tk) * fs);
        }
        reb_speed_destroy(prof);

        const double mean_hz = mean_speed(&g);
        double pk, df;
        double s_pre = order_sharpness(&g, tp, mp, 4.88, mean_hz, &pk, &df);
        double s_shaft = order_sharpness(&g, ts, ms, 1.0, mean_hz, NULL, NULL);
        double s_bear = order_sharpness(&g, tb, mb, 4.88, mean_hz, NULL, NULL);

        /* Frequency-domain envelope spectrum at the mean fault frequency. */
        reb_envelope_config ec = reb_envelope_config_default(g.n, fs);
        reb_envelope *e = NULL;
        assert_int_equal(reb_envelope_create(&e, &ec), REB_OK);
        size_t nb = reb_spectrum_len(g.n);
        double *amp = test_calloc_d(nb), dfh = reb_envelope_df_hz(e);
        assert_int_equal(reb_envelope_spectrum(e, g.signal, NULL, amp), REB_OK);
        reb_sharpness shf;
        assert_int_equal(reb_sharpness_measure(amp, nb, dfh, 4.88 * mean_hz, 0.25 * mean_hz, dfh, &shf), REB_OK);
        reb_envelope_destroy(e);
        free(amp);

        print_message("seed %llu: order peak %.4f (bin %.4f); sharpness pre %.3f shaft %.3f bearing "
                      "%.3f freq %.3f\n", (unsigned long long)seeds[si], pk, df, s_pre, s_shaft,
                      s_bear, shf.sharpness);
        if (fabs(pk - 4.88) > df) fail_msg("seed %llu: peak at %.4f order", (unsigned long long)seeds[si], pk);
        if (!(s_pre > s_shaft && s_pre > s_bear && s_pre > shf.sharpness))
            fail_msg("seed %llu: pre-generated markers not the sharpest", (unsigned long long)seeds[si]);
        /* Margin: sharpness saturates near 1, so compare the energy leaked out of the peak bins,
         * 1 - sharpness. Pre-generated markers leak 3e-4..1e-3 of the band energy, the least
         * leaking other version 1.3e-2..1.1e-1: 18 (seed 1) to 270 times more. Required: at most a
         * tenth of the least-leaking other version's leakage, for every seed. */
        double leak = 1.0 - s_pre, other = fmin(1.0 - s_shaft, fmin(1.0 - s_bear, 1.0 - shf.sharpness));
        print_message("         leakage pre %.2e, least other %.2e (ratio %.1f)\n", leak, other, other / leak);
        if (!(leak <= other / 10.0))
            fail_msg("seed %llu: leakage %.3g not below a tenth of %.3g", (unsigned long long)seeds[si], leak, other);
        free(tp);
        gen_free(&g);
    }
}

/* The FRF amplitude law (the built-in pulse, REB_AMP_FRF): impact i is scaled by a_i = H(f_i) /
 * H(f_mean), 0.6 .. 1.5 here. With pre-generated markers the angle-domain envelope is, cycle by
 * cycle, a_i times one shape, so every harmonic h of the fault order carries the sidebands of the
 * sequence a_i: the line at bin h C (C cycles) and at h C + k the DFT of a_i at k. Its sharpness is
 * then S_AM = sum_{|k| <= 1} |A_k|^2 / sum_{|k| <= K} |A_k|^2, K = floor(0.25 C / 4.88) bins, the
 * same at every harmonic: computed here from the generator's own amplitudes (ground truth). The
 * reconstructed markers' errors add a smearing that grows with the harmonic number (Sec. 3.2.5:
 * "clearly smeared"), visible at 3x-5x where the AM alone leaves the pre-generated line as sharp as
 * at 1x. Measured over seeds 1-5: pre-generated within 0.012 of S_AM (0.949-0.950) at every
 * harmonic - the rest is the spreading seen without the AM, each pulse's shape stretched to its
 * own cycle - so within 0.02 is asserted; the reconstructed sets' mean over 3x-5x lies 0.2-0.6
 * below the pre-generated one, 0.15 is asserted. */
static void test_generated_frf_sidebands(void **state)
{
    (void)state;
    enum { H = 5 };
    for (uint64_t seed = 1; seed <= 5; seed++) {
        gen_run g;
        generate(seed, REB_AMP_FRF, &g);
        const double fs = 25000.0, mean_hz = mean_speed(&g);
        double *tp = test_calloc_d(g.n_imp + 1), ts[64], tb[256];
        size_t mp = 0, ms = 0, mb = 0;
        assert_int_equal(reb_markers_from_array(g.marker, g.n, fs, tp, g.n_imp + 1, &mp), REB_OK);
        reb_recon_config rs = reb_recon_config_default(fs, 1.0), rb = reb_recon_config_default(fs, 4.88);
        assert_int_equal(reb_markers_reconstruct(&rs, g.speed, g.n, NULL, ts, 64, &ms), REB_OK);
        assert_int_equal(reb_markers_reconstruct(&rb, g.speed, g.n, NULL, tb, 256, &mb), REB_OK);
        double s_pre[H], s_shaft[H], s_bear[H];
        order_sharpness_h(&g, tp, mp, 4.88, mean_hz, H, s_pre, NULL, NULL);
        order_sharpness_h(&g, ts, ms, 1.0, mean_hz, H, s_shaft, NULL, NULL);
        order_sharpness_h(&g, tb, mb, 4.88, mean_hz, H, s_bear, NULL, NULL);
        /* S_AM from the amplitudes of the C = mp - 1 cycles (the impacts starting them) */
        const size_t C = mp - 1, K = (size_t)floor(0.25 * (double)C / 4.88 + 1e-9);
        double amin = INFINITY, amax = -INFINITY, e_in = 0.0, e_band = 0.0;
        for (size_t i = 0; i < C; i++) {
            amin = fmin(amin, g.imp[i].amplitude);
            amax = fmax(amax, g.imp[i].amplitude);
        }
        for (long k = -(long)K; k <= (long)K; k++) {
            double re = 0.0, im = 0.0;
            for (size_t i = 0; i < C; i++) {
                const double ph = -2.0 * PI * (double)k * (double)i / (double)C;
                re += g.imp[i].amplitude * cos(ph);
                im += g.imp[i].amplitude * sin(ph);
            }
            e_band += re * re + im * im;
            if (labs(k) <= 1) e_in += re * re + im * im;
        }
        const double s_am = e_in / e_band;
        print_message("seed %llu: a_i %.3f .. %.3f, S_AM %.4f\n", (unsigned long long)seed, amin, amax, s_am);
        if (!(amin < 0.7 && amax > 1.3)) fail_msg("seed %llu: the FRF law hardly varies", (unsigned long long)seed);
        double pre_hi = 0.0, shaft_hi = 0.0, bear_hi = 0.0;
        for (size_t h = 0; h < H; h++) {
            print_message("  %zux: pre %.3f shaft %.3f bearing %.3f\n", h + 1, s_pre[h], s_shaft[h], s_bear[h]);
            if (fabs(s_pre[h] - s_am) > 0.02)
                fail_msg("seed %llu %zux: pre-generated %.4f, the AM allows %.4f", (unsigned long long)seed, h + 1,
                         s_pre[h], s_am);
            if (h >= 2) {
                pre_hi += s_pre[h] / 3.0;
                shaft_hi += s_shaft[h] / 3.0;
                bear_hi += s_bear[h] / 3.0;
            }
        }
        if (!(shaft_hi < pre_hi - 0.15 && bear_hi < pre_hi - 0.15))
            fail_msg("seed %llu: 3x-5x mean sharpness pre %.3f shaft %.3f bearing %.3f: reconstructed not smeared",
                     (unsigned long long)seed, pre_hi, shaft_hi, bear_hi);
        free(tp);
        gen_free(&g);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_chirp_constant_order),
        cmocka_unit_test(test_interp_matches_gsl),
        cmocka_unit_test(test_antialias),
        cmocka_unit_test(test_auto_spc),
        cmocka_unit_test(test_sharpness),
        cmocka_unit_test(test_order_envelope_am),
        cmocka_unit_test(test_invalid),
        cmocka_unit_test(test_generated_markers_and_sharpness),
        cmocka_unit_test(test_generated_frf_sidebands),
        cmocka_unit_test(test_sharpness_floor_noise),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
