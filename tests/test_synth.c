/* The hybrid generator: paper and overlap pulse modes, FRF amplitude law, noise reference power,
 * determinism, block-size independence, validation.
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
#include "rebsim/impacts.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"
#include "rebsim/speed.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

#define TWO_PI 6.283185307179586476925286766559
#define FS 25000.0
#define NP 12500 /* 0.5 s base pulse */

/* A decaying two-resonance pulse (3.1 kHz, 7.3 kHz) on a slow 31 Hz housing mode, so the FRF varies
 * across the shaft-speed range 11..22 Hz. */
static double *make_pulse(size_t n, double fs)
{
    double *p = malloc(n * sizeof *p);
    assert_non_null(p);
    for (size_t m = 0; m < n; m++) {
        double t = (double)m / fs;
        p[m] = exp(-t / 0.004) * sin(TWO_PI * 3100.0 * t) + 0.6 * exp(-t / 0.0025) * sin(TWO_PI * 7300.0 * t + 0.3) +
               0.2 * exp(-t / 0.12) * sin(TWO_PI * 31.0 * t);
    }
    return p;
}

typedef struct {
    size_t n, n_imp;
    double *y, *marker, *speed;
    reb_impact *imp;
} run_out;

static void run_free(run_out *r)
{
    free(r->y);
    free(r->marker);
    free(r->speed);
    free(r->imp);
}

/* Whole signal, streamed in blocks of `block` samples (0 = reb_synth_run). */
static run_out generate(const reb_gen_config *c, const double *p, size_t np, size_t block, const double *bg, size_t nbg)
{
    reb_synth *s = NULL;
    int rc = reb_synth_create(&s, c, p, np);
    if (rc != REB_OK) fail_msg("create: %d %s", rc, reb_last_error());
    if (bg) assert_int_equal(reb_synth_set_background(s, bg, nbg), REB_OK);
    run_out r;
    r.n = reb_synth_length(s);
    r.y = malloc(r.n * sizeof *r.y);
    r.marker = malloc(r.n * sizeof *r.marker);
    r.speed = malloc(r.n * sizeof *r.speed);
    r.imp = calloc(r.n, sizeof *r.imp);
    assert_true(r.y && r.marker && r.speed && r.imp);
    r.n_imp = 0;
    if (block == 0) {
        assert_int_equal(reb_synth_run(s, r.y, r.marker, r.speed, r.imp, r.n, &r.n_imp), REB_OK);
    } else {
        size_t done = 0, got, gi;
        for (;;) {
            assert_int_equal(reb_synth_next(s, r.y + done, r.marker + done, r.speed + done, block, r.imp + r.n_imp,
                                            r.n - r.n_imp, &got, &gi),
                             REB_OK);
            if (got == 0) break;
            done += got;
            r.n_imp += gi;
        }
        assert_int_equal(done, r.n);
    }
    reb_synth_destroy(s);
    return r;
}

static void test_default_config(void **state)
{
    (void)state;
    reb_gen_config c = reb_gen_config_default();
    assert_near(c.fs_hz, 25000.0, 0.0);
    assert_near(c.duration_s, 1.0, 0.0);
    assert_near(c.impacts.order, 4.88, 0.0);
    assert_near(c.impacts.jitter, 0.02, 0.0);
    assert_near(c.impacts.start_phase, 0.0, 0.0);
    assert_true(c.impacts.seed == 1 && c.noise_seed == 1);
    assert_int_equal(c.mode, REB_PULSE_PAPER);
    assert_int_equal(c.amp, REB_AMP_FRF);
    assert_int_equal(c.speed.kind, REB_SPEED_SINE);
    assert_true(isnan(c.snr_db));
    assert_near(c.background_gain, 1.0, 0.0);
    assert_int_equal(reb_gen_config_validate(&c), REB_OK);
}

static void test_paper_reference_case(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    reb_gen_config c = reb_gen_config_default();
    run_out r = generate(&c, p, NP, 0, NULL, 0);
    assert_int_equal(r.n, 25000);
    /* 1 s x 16.667 Hz x 4.88 = 81.3 intervals */
    assert_true(r.n_imp >= 81 && r.n_imp <= 83);
    double mean = (r.imp[r.n_imp - 1].t_s - r.imp[0].t_s) / (double)(r.n_imp - 1);
    assert_near(mean, 0.0123, 0.0123 * 0.01);
    for (size_t i = 0; i + 1 < r.n_imp; i++) {
        assert_int_equal(r.imp[i].index, i);
        assert_near(r.imp[i].period_s, r.imp[i + 1].t_s - r.imp[i].t_s, 0.0);
        assert_int_equal(r.imp[i].start, (size_t)round(r.imp[i].t_s * FS));
    }
    /* the last impact's period reaches past the end */
    assert_true(r.imp[r.n_imp - 1].t_s + r.imp[r.n_imp - 1].period_s >= 1.0 - 0.5 / FS);
    run_free(&r);
    free(p);
}

static void check_paper_tiling(const run_out *r, const double *p, size_t np)
{
    assert_true(r->n_imp > 2);
    for (size_t j = 0; j < r->imp[0].start; j++) assert_true(r->y[j] == 0.0);
    size_t ones = 0;
    for (size_t j = 0; j < r->n; j++) ones += r->marker[j] == 1.0;
    assert_int_equal(ones, r->n_imp); /* no two impacts share a sample here */
    for (size_t i = 0; i < r->n_imp; i++) {
        size_t s0 = r->imp[i].start, s1 = i + 1 < r->n_imp ? r->imp[i + 1].start : r->n;
        assert_true(s1 > s0);
        assert_true(r->marker[s0] == 1.0);
        double a = r->imp[i].amplitude;
        for (size_t m = 0; m < s1 - s0; m++) {
            double want = m < np ? a * p[m] : 0.0;
            if (!(r->y[s0 + m] == want))
                fail_msg("impact %zu sample %zu: %.17g != %.17g", i, m, r->y[s0 + m], want);
            if (m > 0) assert_true(r->marker[s0 + m] == 0.0);
        }
    }
}

static void test_paper_segments_exact(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    reb_gen_config c = reb_gen_config_default();
    c.duration_s = 2.0;
    c.impacts.start_phase = 0.43; /* leading zeros before the first impact */
    run_out r = generate(&c, p, NP, 0, NULL, 0);
    assert_true(r.imp[0].start > 0);
    check_paper_tiling(&r, p, NP);
    run_free(&r);
    /* a base pulse shorter than the period: zero-padded segments */
    run_out r2 = generate(&c, p, 150, 0, NULL, 0);
    check_paper_tiling(&r2, p, 150);
    run_free(&r2);
    free(p);
}

static void test_overlap_is_sum_of_full_pulses(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    reb_gen_config c = reb_gen_config_default();
    c.mode = REB_PULSE_OVERLAP;
    c.duration_s = 1.3;
    run_out r = generate(&c, p, NP, 1000, NULL, 0);
    double *ref = calloc(r.n, sizeof *ref);
    assert_non_null(ref);
    for (size_t i = 0; i < r.n_imp; i++)
        for (size_t m = 0; m < NP && r.imp[i].start + m < r.n; m++) ref[r.imp[i].start + m] += r.imp[i].amplitude * p[m];
    for (size_t j = 0; j < r.n; j++) assert_near(r.y[j], ref[j], 1e-9);
    free(ref);
    run_free(&r);
    free(p);
}

/* Independent FRF value at bin k: direct DFT with the documented one-sided scaling. */
static double dft_amp(const double *p, size_t n, size_t k)
{
    double re = 0.0, im = 0.0;
    for (size_t m = 0; m < n; m++) {
        double ang = TWO_PI * (double)((k * m) % n) / (double)n;
        re += p[m] * cos(ang);
        im -= p[m] * sin(ang);
    }
    int edge = k == 0 || (n % 2 == 0 && k == n / 2);
    return hypot(re, im) * (edge ? 1.0 : 2.0) / (double)n;
}

static double frf_interp(const double *p, size_t n, double fs, double f)
{
    double df = fs / (double)n, x = f / df;
    size_t k = (size_t)floor(x);
    double u = x - (double)k;
    return (1.0 - u) * dft_amp(p, n, k) + u * dft_amp(p, n, k + 1);
}

static void test_frf_amplitudes(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    reb_gen_config c = reb_gen_config_default();
    reb_synth *s = NULL;
    assert_int_equal(reb_synth_create(&s, &c, p, NP), REB_OK);
    size_t nb;
    double df;
    const double *H = reb_synth_frf(s, &nb, &df);
    assert_int_equal(nb, NP / 2 + 1);
    assert_near(df, 2.0, 1e-12);
    const size_t bins[] = {0, 5, 8, 11, 1550, NP / 2};
    for (size_t b = 0; b < sizeof bins / sizeof bins[0]; b++) {
        double want = dft_amp(p, NP, bins[b]);
        assert_near(H[bins[b]], want, 1e-9 * want + 1e-15);
    }
    /* f_mean of a whole number of FM periods is the nominal speed */
    const double f_mean = 1000.0 / 60.0;
    assert_near(reb_speed_mean_hz(reb_synth_speed(s)), f_mean, 1e-12);
    assert_true(reb_synth_amplitude_at(s, reb_speed_mean_hz(reb_synth_speed(s))) == 1.0);
    reb_synth_destroy(s);

    run_out r = generate(&c, p, NP, 0, NULL, 0);
    const double h_mean = frf_interp(p, NP, FS, f_mean);
    double amin = INFINITY, amax = -INFINITY;
    for (size_t i = 0; i < r.n_imp; i++) {
        double fi = f_mean + 5.5 * sin(TWO_PI * r.imp[i].t_s);
        assert_near(r.imp[i].shaft_hz, fi, 1e-12);
        double want = frf_interp(p, NP, FS, fi) / h_mean;
        assert_near(r.imp[i].amplitude, want, 1e-9 * fabs(want));
        amin = fmin(amin, want);
        amax = fmax(amax, want);
    }
    /* the law matters here: the amplitude changes across the FM range */
    assert_true(amax / amin > 1.2);
    run_free(&r);
    free(p);
}

/* The built-in SYNTHETIC pulse's amplitude law over the paper's 11.2-22.2 Hz (issue 10 item 6): its
 * 20 Hz mount mode makes H(f) / H(f_mean) vary from 0.59 to 1.49 instead of 0.999-1.001. Oracle:
 * numpy.fft.rfft of the same pulse (python/rebsim pulse.builtin(25000)), numpy.interp at each
 * speed over the interpolated value at 1000/60 Hz: 0.586558, 0.710520, 1.225433, 1.491849, 0.848845
 * at f_mean - 5.5, 14, 18, 20, f_mean + 5.5 Hz. */
static void test_builtin_frf_speed_range(void **state)
{
    (void)state;
    double *p = NULL;
    size_t np = 0;
    assert_int_equal(reb_pulse_builtin(FS, &p, &np), REB_OK);
    reb_gen_config c = reb_gen_config_default();
    reb_synth *s = NULL;
    assert_int_equal(reb_synth_create(&s, &c, p, np), REB_OK);
    const double fm = 1000.0 / 60.0;
    const double f[] = {fm - 5.5, 14.0, 18.0, 20.0, fm + 5.5};
    const double want[] = {0.586558, 0.710520, 1.225433, 1.491849, 0.848845};
    for (size_t i = 0; i < 5; i++) {
        const double a = reb_synth_amplitude_at(s, f[i]);
        print_message("built-in pulse: H(%.3f Hz) / H(f_mean) = %.6f\n", f[i], a);
        assert_near(a, want[i], 2e-6);
    }
    reb_synth_destroy(s);
    free(p);
}

static void test_other_amplitude_laws(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    reb_gen_config c = reb_gen_config_default();
    c.amp = REB_AMP_POWER;
    c.amp_power = 2.3;
    run_out r = generate(&c, p, NP, 0, NULL, 0);
    for (size_t i = 0; i < r.n_imp; i++)
        assert_near(r.imp[i].amplitude, pow(r.imp[i].shaft_hz / (1000.0 / 60.0), 2.3), 1e-12);
    run_free(&r);
    c.amp = REB_AMP_NONE;
    c.load_zone_depth = 0.7;
    r = generate(&c, p, NP, 0, NULL, 0);
    reb_speed *sp = NULL;
    assert_int_equal(reb_speed_create(&sp, &c.speed, c.duration_s), REB_OK);
    for (size_t i = 0; i < r.n_imp; i++) {
        double th = reb_speed_angle_rev(sp, r.imp[i].t_s);
        assert_near(r.imp[i].amplitude, 1.0 - 0.7 * (1.0 - cos(TWO_PI * th)) / 2.0, 1e-9);
    }
    reb_speed_destroy(sp);
    run_free(&r);
    /* rolling element: cage-rate modulation by the cage angle, cage_order x theta */
    c.load_zone_depth = 0.0;
    c.cage_mod_depth = 0.6;
    c.cage_order = 0.3983;
    r = generate(&c, p, NP, 0, NULL, 0);
    assert_int_equal(reb_speed_create(&sp, &c.speed, c.duration_s), REB_OK);
    double lo = 1.0;
    for (size_t i = 0; i < r.n_imp; i++) {
        double th = reb_speed_angle_rev(sp, r.imp[i].t_s);
        assert_near(r.imp[i].amplitude, 1.0 - 0.6 * (1.0 - cos(TWO_PI * 0.3983 * th)) / 2.0, 1e-9);
        lo = fmin(lo, r.imp[i].amplitude);
    }
    /* 16.7 shaft revolutions = 6.6 cage revolutions: the trough 1 - 0.6 is reached within 2 % */
    assert_true(lo < 0.4 + 0.02);
    reb_speed_destroy(sp);
    run_free(&r);
    /* random scatter max(0, 1 + s e): over 4880 impacts the sample std of s = 0.1 has a standard
     * error of 0.1 / sqrt(2 x 4880) = 0.001; allow 5 of them. Mean 1 within 5 x 0.1 / sqrt(4880). */
    c.cage_mod_depth = 0.0;
    c.amp_scatter = 0.1;
    c.duration_s = 60.0;
    r = generate(&c, p, NP, 0, NULL, 0);
    double sum = 0.0, sum2 = 0.0;
    for (size_t i = 0; i < r.n_imp; i++) {
        sum += r.imp[i].amplitude;
        sum2 += r.imp[i].amplitude * r.imp[i].amplitude;
    }
    const double m = sum / (double)r.n_imp, sd = sqrt(sum2 / (double)r.n_imp - m * m);
    print_message("scatter 0.1 over %zu impacts: mean %.5f, std %.5f (noise_seed %llu)\n", r.n_imp, m, sd,
                  (unsigned long long)c.noise_seed);
    assert_near(m, 1.0, 5.0 * 0.1 / sqrt((double)r.n_imp));
    assert_near(sd, 0.1, 5.0 * 0.1 / sqrt(2.0 * (double)r.n_imp));
    run_free(&r);
    free(p);
}

static void assert_runs_equal(const run_out *a, const run_out *b)
{
    assert_int_equal(a->n, b->n);
    assert_int_equal(a->n_imp, b->n_imp);
    assert_memory_equal(a->y, b->y, a->n * sizeof *a->y);
    assert_memory_equal(a->marker, b->marker, a->n * sizeof *a->marker);
    assert_memory_equal(a->speed, b->speed, a->n * sizeof *a->speed);
    for (size_t i = 0; i < a->n_imp; i++) {
        assert_true(a->imp[i].t_s == b->imp[i].t_s && a->imp[i].start == b->imp[i].start);
        assert_true(a->imp[i].amplitude == b->imp[i].amplitude && a->imp[i].index == b->imp[i].index);
        assert_memory_equal(&a->imp[i].period_s, &b->imp[i].period_s, sizeof(double));
    }
}

static void test_determinism_and_blocks(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    double bg[1001];
    for (size_t i = 0; i < 1001; i++) bg[i] = 0.01 * sin(0.37 * (double)i);
    for (int mode = 0; mode < 2; mode++) {
        reb_gen_config c = reb_gen_config_default();
        c.mode = mode ? REB_PULSE_OVERLAP : REB_PULSE_PAPER;
        c.snr_db = 6.0;
        c.amp_scatter = 0.2;
        c.load_zone_depth = 0.3;
        c.background_gain = 0.5;
        run_out all = generate(&c, p, NP, 0, bg, 1001);
        run_out b1 = generate(&c, p, NP, 1, bg, 1001);
        run_out b777 = generate(&c, p, NP, 777, bg, 1001);
        run_out again = generate(&c, p, NP, 0, bg, 1001);
        assert_runs_equal(&all, &b1);
        assert_runs_equal(&all, &b777);
        assert_runs_equal(&all, &again);
        /* another jitter seed: other impact times, the first (unjittered) excepted */
        c.impacts.seed = 2;
        run_out other = generate(&c, p, NP, 0, bg, 1001);
        size_t m = other.n_imp < all.n_imp ? other.n_imp : all.n_imp, differ = 0;
        for (size_t i = 1; i < m; i++) differ += other.imp[i].t_s != all.imp[i].t_s;
        assert_true(differ >= m - 2);
        run_free(&other);
        run_free(&all);
        run_free(&b1);
        run_free(&b777);
        run_free(&again);
    }
    free(p);
}

static void test_null_signal_keeps_stream(void **state)
{
    (void)state;
    /* blocks without a signal buffer must leave the rest of the stream unchanged */
    double *p = make_pulse(NP, FS);
    reb_gen_config c = reb_gen_config_default();
    c.mode = REB_PULSE_OVERLAP;
    c.snr_db = 10.0;
    run_out ref = generate(&c, p, NP, 0, NULL, 0);
    reb_synth *s = NULL;
    assert_int_equal(reb_synth_create(&s, &c, p, NP), REB_OK);
    double *y = malloc(ref.n * sizeof *y), *mk = malloc(ref.n * sizeof *mk);
    reb_impact imp[200];
    size_t got, gi, n_imp = 0;
    assert_int_equal(reb_synth_next(s, NULL, mk, NULL, 9000, imp, 200, &got, &gi), REB_OK);
    assert_int_equal(got, 9000);
    n_imp += gi;
    assert_memory_equal(mk, ref.marker, 9000 * sizeof *mk);
    assert_int_equal(reb_synth_next(s, y + 9000, NULL, NULL, ref.n, imp + n_imp, 200 - n_imp, &got, &gi), REB_OK);
    assert_int_equal(got, ref.n - 9000);
    n_imp += gi;
    assert_int_equal(n_imp, ref.n_imp);
    assert_memory_equal(y + 9000, ref.y + 9000, got * sizeof *y);
    assert_int_equal(reb_synth_next(s, y, NULL, NULL, 10, NULL, 0, &got, &gi), REB_OK);
    assert_int_equal(got, 0);
    free(y);
    free(mk);
    reb_synth_destroy(s);
    run_free(&ref);
    free(p);
}

static double measured_snr_db(const reb_gen_config *c, const double *p, size_t np, double *p_clean_out, double *p_ref)
{
    reb_gen_config clean = *c;
    clean.snr_db = NAN;
    run_out a = generate(&clean, p, np, 4096, NULL, 0);
    run_out b = generate(c, p, np, 4096, NULL, 0);
    double ps = 0.0, pn = 0.0;
    for (size_t j = 0; j < a.n; j++) {
        ps += a.y[j] * a.y[j];
        pn += (b.y[j] - a.y[j]) * (b.y[j] - a.y[j]);
    }
    reb_synth *s = NULL;
    assert_int_equal(reb_synth_create(&s, c, p, np), REB_OK);
    *p_ref = reb_synth_reference_power(s);
    assert_near(reb_synth_noise_power(s), *p_ref * pow(10.0, -c->snr_db / 10.0), 1e-12 * *p_ref);
    reb_synth_destroy(s);
    *p_clean_out = ps / (double)a.n;
    double snr = 10.0 * log10(ps / pn);
    run_free(&a);
    run_free(&b);
    return snr;
}

static void test_snr(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    struct {
        reb_pulse_mode mode;
        double lz, sc;
        size_t np;
    } cases[] = {
        {REB_PULSE_PAPER, 0.0, 0.0, NP},
        {REB_PULSE_PAPER, 0.6, 0.3, NP},
        {REB_PULSE_PAPER, 0.0, 0.0, 400}, /* shorter than a period: zero-padded segments */
        {REB_PULSE_OVERLAP, 0.0, 0.0, 200}, /* overlap of a pulse shorter than the period */
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        reb_gen_config c = reb_gen_config_default();
        c.duration_s = 12.0;
        c.snr_db = 3.7;
        c.mode = cases[k].mode;
        c.load_zone_depth = cases[k].lz;
        c.amp_scatter = cases[k].sc;
        double p_clean, p_ref, snr = measured_snr_db(&c, p, cases[k].np, &p_clean, &p_ref);
        print_message("snr case %zu: measured %.3f dB (target 3.7), clean/reference power %+.3f dB\n", k, snr,
                      10.0 * log10(p_clean / p_ref));
        if (fabs(snr - 3.7) > 0.5 || fabs(10.0 * log10(p_clean / p_ref)) > 0.5)
            fail_msg("case %zu: measured SNR %.3f dB, clean power %.4g vs reference %.4g", k, snr, p_clean, p_ref);
    }
    free(p);
}

static void test_speed_output(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    reb_gen_config c = reb_gen_config_default();
    c.duration_s = 3.0;
    run_out r = generate(&c, p, NP, 1234, NULL, 0);
    reb_speed *sp = NULL;
    assert_int_equal(reb_speed_create(&sp, &c.speed, c.duration_s), REB_OK);
    for (size_t j = 0; j < r.n; j += 7) assert_near(r.speed[j], reb_speed_hz(sp, (double)j / FS), 1e-12 * r.speed[j]);
    reb_speed_destroy(sp);
    run_free(&r);
    /* random profile: the sampled speed (anchored rotation) matches the formula, in any blocks */
    c.speed.kind = REB_SPEED_RANDOM;
    c.speed.random_seed = 77;
    c.duration_s = 0.3;
    r = generate(&c, p, NP, 0, NULL, 0);
    run_out r1 = generate(&c, p, NP, 1, NULL, 0);
    assert_runs_equal(&r, &r1);
    assert_int_equal(reb_speed_create(&sp, &c.speed, c.duration_s), REB_OK);
    for (size_t j = 0; j < r.n; j++) assert_near(r.speed[j], reb_speed_hz(sp, (double)j / FS), 1e-12 * r.speed[j]);
    reb_speed_destroy(sp);
    run_free(&r);
    run_free(&r1);
    c.duration_s = 3.0;
    /* a table with a stop: no pulse starts while the shaft stands still */
    const double tt[] = {0.0, 0.8, 0.81, 1.6, 1.61, 3.0};
    const double vv[] = {15.0, 15.0, 0.0, 0.0, 15.0, 15.0};
    c.speed.kind = REB_SPEED_TABLE;
    c.speed.table_t_s = tt;
    c.speed.table_hz = vv;
    c.speed.table_n = 6;
    c.speed.interp = REB_INTERP_LINEAR;
    c.amp = REB_AMP_NONE;
    r = generate(&c, p, NP, 999, NULL, 0);
    assert_int_equal(reb_speed_create(&sp, &c.speed, c.duration_s), REB_OK);
    for (size_t j = 0; j < r.n; j += 5) assert_near(r.speed[j], reb_speed_hz(sp, (double)j / FS), 0.0);
    for (size_t i = 0; i < r.n_imp; i++) assert_false(r.imp[i].t_s > 0.81 && r.imp[i].t_s < 1.6);
    reb_speed_destroy(sp);
    run_free(&r);
    free(p);
}

static void test_background(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    double bg[333];
    for (size_t i = 0; i < 333; i++) bg[i] = cos(0.11 * (double)i) - 0.25;
    reb_gen_config c = reb_gen_config_default();
    c.background_gain = 0.37;
    run_out a = generate(&c, p, NP, 0, NULL, 0);
    run_out b = generate(&c, p, NP, 500, bg, 333);
    for (size_t j = 0; j < a.n; j++) assert_true(b.y[j] == a.y[j] + 0.37 * bg[j % 333]);
    run_free(&a);
    run_free(&b);
    free(p);
}

static void test_impact_buffer_limits(void **state)
{
    (void)state;
    double *p = make_pulse(NP, FS);
    reb_gen_config c = reb_gen_config_default();
    reb_synth *s = NULL;
    assert_int_equal(reb_synth_create(&s, &c, p, NP), REB_OK);
    double y[2000];
    reb_impact imp[4];
    size_t got, gi;
    /* impact 0 is at sample 0: a zero-capacity buffer cannot take it */
    reb_clear_error();
    assert_int_equal(reb_synth_next(s, y, NULL, NULL, 2000, imp, 0, &got, &gi), REB_ERANGE);
    assert_true(strlen(reb_last_error()) > 0);
    /* capacity 1: the block ends before the second impact (about sample 300) */
    assert_int_equal(reb_synth_next(s, y, NULL, NULL, 2000, imp, 1, &got, &gi), REB_OK);
    assert_int_equal(gi, 1);
    assert_true(got > 250 && got < 350);
    const size_t first = got;
    assert_int_equal(reb_synth_next(s, y, NULL, NULL, 2000, imp, 1, &got, &gi), REB_OK);
    assert_int_equal(gi, 1);
    assert_int_equal(imp[0].index, 1);
    assert_int_equal(imp[0].start, first); /* the second block begins with the second impact */
    /* run needs a fresh generator */
    reb_clear_error();
    assert_int_equal(reb_synth_run(s, NULL, NULL, NULL, NULL, 0, &gi), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
    reb_synth_destroy(s);
    /* run with a short impact buffer: the signal is complete, REB_ERANGE */
    assert_int_equal(reb_synth_create(&s, &c, p, NP), REB_OK);
    double *full = malloc(25000 * sizeof *full);
    assert_int_equal(reb_synth_run(s, full, NULL, NULL, imp, 4, &gi), REB_ERANGE);
    assert_int_equal(gi, 4);
    reb_synth_destroy(s);
    run_out ref = generate(&c, p, NP, 0, NULL, 0);
    assert_memory_equal(full, ref.y, 25000 * sizeof *full);
    run_free(&ref);
    free(full);
    free(p);
}

static void expect_invalid(const reb_gen_config *c, int code, const char *field)
{
    reb_clear_error();
    int rc = reb_gen_config_validate(c);
    if (rc != code) fail_msg("%s: validate gave %d (%s)", field, rc, reb_last_error());
    if (!strstr(reb_last_error(), field)) fail_msg("'%s' does not name %s", reb_last_error(), field);
    double p[4] = {1.0, 0.5, 0.25, 0.125};
    reb_synth *s = (reb_synth *)0x1;
    reb_clear_error();
    assert_int_equal(reb_synth_create(&s, c, p, 4), code);
    assert_null(s);
    assert_true(strlen(reb_last_error()) > 0);
}

static void test_invalid_config(void **state)
{
    (void)state;
    const reb_gen_config d = reb_gen_config_default();
    reb_gen_config c;
#define BAD(stmt, code, field)                                                                     \
    do {                                                                                           \
        c = d;                                                                                     \
        stmt;                                                                                      \
        expect_invalid(&c, code, field);                                                           \
    } while (0)
    BAD(c.fs_hz = 0.0, REB_EINVAL, "fs_hz");
    BAD(c.fs_hz = -25000.0, REB_EINVAL, "fs_hz");
    BAD(c.fs_hz = NAN, REB_EINVAL, "fs_hz");
    BAD(c.duration_s = 0.0, REB_EINVAL, "duration_s");
    BAD(c.duration_s = INFINITY, REB_EINVAL, "duration_s");
    BAD(c.duration_s = 1e-6, REB_EINVAL, "duration_s");
    BAD(c.duration_s = 1e15, REB_EINVAL, "duration_s");
    BAD(c.impacts.order = 0.0, REB_EINVAL, "order");
    BAD(c.impacts.order = NAN, REB_EINVAL, "order");
    BAD(c.impacts.jitter = -0.01, REB_EINVAL, "jitter");
    BAD(c.impacts.jitter = 1.0, REB_EINVAL, "jitter");
    BAD(c.impacts.start_phase = 1.5, REB_EINVAL, "start_phase");
    BAD(c.speed.fm_amp_hz = 20.0, REB_EINVAL, "fm_amp_hz");
    BAD(c.speed.kind = REB_SPEED_TABLE, REB_EINVAL, "rows");
    BAD(c.mode = (reb_pulse_mode)5, REB_EINVAL, "mode");
    BAD(c.amp = (reb_amp_mode)9, REB_EINVAL, "amplitude mode");
    BAD((c.amp = REB_AMP_POWER, c.amp_power = NAN), REB_EINVAL, "amp_power");
    BAD(c.load_zone_depth = 1.5, REB_EINVAL, "load_zone_depth");
    BAD(c.load_zone_depth = NAN, REB_EINVAL, "load_zone_depth");
    BAD(c.cage_mod_depth = -0.1, REB_EINVAL, "cage_mod_depth");
    BAD((c.cage_mod_depth = 0.5, c.cage_order = 0.0), REB_EINVAL, "cage_order");
    BAD(c.amp_scatter = -1.0, REB_EINVAL, "amp_scatter");
    BAD(c.snr_db = INFINITY, REB_EINVAL, "snr_db");
    BAD(c.background_gain = NAN, REB_EINVAL, "background_gain");
    /* huge but finite speeds (issue 14): impacts closer than two samples, fluctuations above
     * Nyquist; refused up front, naming the field, before any work (they ran for minutes) */
    BAD(c.speed.shaft_hz = 1e12 / 60.0, REB_EINVAL, "shaft_hz");
    BAD((c.speed.kind = REB_SPEED_RAMP, c.speed.end_hz = 1e12 / 60.0), REB_EINVAL, "end_hz");
    BAD((c.speed.kind = REB_SPEED_RAMP, c.speed.start_hz = 3000.0), REB_EINVAL, "start_hz");
    BAD((c.speed.kind = REB_SPEED_RANDOM, c.speed.random_max_hz = 1e9), REB_EINVAL, "random_max_hz");
    BAD((c.speed.kind = REB_SPEED_RANDOM, c.speed.random_bw_hz = 1e12), REB_EINVAL, "random_bw_hz");
    BAD(c.speed.fm_rate_hz = 2e4, REB_EINVAL, "fm_rate_hz");
    BAD(c.impacts.order = 1e6, REB_EINVAL, "order");
    /* found by the meta.json fuzz target: amp_scatter 1e307 made every sample inf; the amplitude
     * chain has ranges now (the same as a dataset spec's where it has one) */
    BAD(c.amp_scatter = 1e307, REB_EINVAL, "amp_scatter");
    BAD(c.amp_scatter = 101.0, REB_EINVAL, "amp_scatter");
    BAD((c.amp = REB_AMP_POWER, c.amp_power = 1e300), REB_EINVAL, "amp_power");
    BAD(c.snr_db = -1e300, REB_EINVAL, "snr_db");
    BAD(c.snr_db = 401.0, REB_EINVAL, "snr_db");
    BAD(c.background_gain = 1e300, REB_EINVAL, "background_gain");
    /* the limit itself: order x highest speed = fs / 2 is still allowed, just above is not */
    c = d;
    c.speed.kind = REB_SPEED_CONSTANT;
    c.impacts.order = 5.0;
    c.speed.shaft_hz = c.fs_hz / 2.0 / c.impacts.order;
    assert_int_equal(reb_gen_config_validate(&c), REB_OK);
    c.speed.shaft_hz = nextafter(c.speed.shaft_hz, INFINITY);
    expect_invalid(&c, REB_EINVAL, "fs_hz / 2");
#undef BAD
}

/* A signal that could overflow is refused at create, once (found by fuzzing: inf samples). */
static void test_create_refuses_overflow(void **state)
{
    (void)state;
    reb_gen_config c = reb_gen_config_default();
    c.mode = REB_PULSE_OVERLAP;
    c.amp = REB_AMP_NONE;
    enum { NPL = 2000 }; /* 0.08 s: at 4.88 x 22.2 Hz some 9 of them overlap */
    static double p[NPL];
    for (size_t i = 0; i < NPL; i++) p[i] = 5e299 * (i % 7 == 0 ? 1.0 : -0.5);
    reb_synth *s = (reb_synth *)0x1;
    reb_clear_error();
    assert_int_equal(reb_synth_create(&s, &c, p, NPL), REB_EINVAL);
    assert_null(s);
    assert_non_null(strstr(reb_last_error(), "could reach"));
    for (size_t i = 0; i < NPL; i++) p[i] *= 1e-290; /* the same shape at 5e9 is fine */
    assert_int_equal(reb_synth_create(&s, &c, p, NPL), REB_OK);
    const double bg[3] = {1e300, 0, -1};
    c.background_gain = 10.0;
    assert_int_equal(reb_synth_set_background(s, bg, 3), REB_OK); /* the gain of the config at create: 1 */
    reb_synth_destroy(s);
    c.background_gain = 1e9;
    assert_int_equal(reb_synth_create(&s, &c, p, NPL), REB_OK);
    reb_clear_error();
    assert_int_equal(reb_synth_set_background(s, bg, 3), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "overflow"));
    reb_synth_destroy(s);
}

static void test_invalid_create(void **state)
{
    (void)state;
    reb_gen_config c = reb_gen_config_default();
    double p[8] = {1.0, -0.5, 0.25, 0.0, 0.1, 0.0, 0.0, 0.0};
    reb_synth *s = NULL;
    struct {
        const double *pulse;
        size_t n;
        const char *needle;
    } bad[] = {{NULL, 8, "empty"}, {p, 0, "empty"}, {p, 1, "2 samples"}};
    for (size_t i = 0; i < 3; i++) {
        reb_clear_error();
        assert_int_equal(reb_synth_create(&s, &c, bad[i].pulse, bad[i].n), REB_EINVAL);
        assert_null(s);
        if (!strstr(reb_last_error(), bad[i].needle)) fail_msg("'%s' lacks '%s'", reb_last_error(), bad[i].needle);
    }
    p[5] = NAN;
    assert_int_equal(reb_synth_create(&s, &c, p, 8), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "sample 5"));
    p[5] = 0.0;
    double zero[8] = {0};
    assert_int_equal(reb_synth_create(&s, &c, zero, 8), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "FRF"));
    c.amp = REB_AMP_NONE;
    c.snr_db = 0.0;
    assert_int_equal(reb_synth_create(&s, &c, zero, 8), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "snr_db"));
    /* a stopped shaft has mean speed 0: the power law is undefined */
    c = reb_gen_config_default();
    c.speed.kind = REB_SPEED_CONSTANT;
    c.speed.shaft_hz = 0.0;
    c.amp = REB_AMP_POWER;
    assert_int_equal(reb_synth_create(&s, &c, p, 8), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "mean speed"));
    /* background: bad samples, empty, too late */
    c = reb_gen_config_default();
    assert_int_equal(reb_synth_create(&s, &c, p, 8), REB_OK);
    double bg[3] = {0.0, INFINITY, 0.0}, y[10];
    reb_clear_error();
    assert_int_equal(reb_synth_set_background(s, bg, 3), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "sample 1"));
    assert_int_equal(reb_synth_set_background(s, NULL, 0), REB_EINVAL);
    size_t got, gi;
    assert_int_equal(reb_synth_next(s, y, NULL, NULL, 10, NULL, 0, &got, &gi), REB_OK);
    bg[1] = 0.0;
    reb_clear_error();
    assert_int_equal(reb_synth_set_background(s, bg, 3), REB_EINVAL);
    assert_true(strlen(reb_last_error()) > 0);
    reb_synth_destroy(s);
    reb_synth_destroy(NULL);
}

/* Every --format of `rebsim generate` (the real program, REB_CLI) reads back through the io layer
 * to the library's own output: float formats exactly to float32, csv and mat exactly; impacts.csv
 * exactly (%.17g), with the column names. */
static void assert_read_equals(const char *path, double fs_read, const double *ref, size_t n, int to_float,
                               int rate_in_file)
{
    reb_read_options o = reb_read_options_default();
    o.fs_hz = fs_read;
    reb_signal got = {0};
    int rc = reb_signal_read(&got, path, &o);
    if (rc != REB_OK) fail_msg("%s: %s", path, reb_last_error());
    assert_int_equal(got.n, n);
    if (rate_in_file) assert_true(got.fs_hz == FS);
    for (size_t j = 0; j < n; j++) {
        double want = to_float ? (double)(float)ref[j] : ref[j];
        if (got.x[j] != want) fail_msg("%s sample %zu: %.17g, expected %.17g", path, j, got.x[j], want);
    }
    reb_signal_free(&got);
}

static void test_cli_formats_round_trip(void **state)
{
    (void)state;
    const char *cli = getenv("REB_CLI");
    if (!cli || !*cli) {
        print_message("skipped: REB_CLI (path of the rebsim program) is not set\n");
        skip();
    }
    reb_gen_config c = reb_gen_config_default();
    c.duration_s = 0.4;
    c.snr_db = 20.0;
    c.impacts.seed = 7;
    double *pulse = NULL;
    size_t np = 0;
    assert_int_equal(reb_pulse_builtin(c.fs_hz, &pulse, &np), REB_OK);
    run_out r = generate(&c, pulse, np, 0, NULL, 0);
    char *dir = test_mkdtemp("synth_cli");
    assert_non_null(dir);
    static const char *const fmts[] = {"wav", "f32", "csv", "mat"};
    for (size_t f = 0; f < 4; f++) {
        char cmd[8192], path[4200];
        snprintf(cmd, sizeof cmd, "'%s' generate --quiet --duration 0.4 --snr 20 --seed 7 --format %s -o '%s/%s'", cli,
                 fmts[f], dir, fmts[f]);
        if (system(cmd) != 0) fail_msg("failed: %s", cmd);
        const int to_float = f < 2, rate_in_file = f == 0 || f == 3;
        const double fs_read = rate_in_file ? 0.0 : FS;
        const char *const names[] = {"signal", "marker", "speed"};
        const double *refs[] = {r.y, r.marker, r.speed};
        for (size_t k = 0; k < 3; k++) {
            snprintf(path, sizeof path, "%s/%s/%s.%s", dir, fmts[f], names[k], fmts[f]);
            assert_read_equals(path, fs_read, refs[k], r.n, to_float, rate_in_file);
        }
        snprintf(path, sizeof path, "%s/%s/impacts.csv", dir, fmts[f]);
        reb_table t;
        assert_int_equal(reb_table_read(&t, path), REB_OK);
        assert_int_equal(t.n_rows, r.n_imp);
        assert_int_equal(t.n_cols, 6);
        static const char *const cols[] = {"index", "t_s", "start_sample", "period_s", "shaft_hz", "amplitude"};
        for (size_t k = 0; k < 6; k++) assert_string_equal(t.names[k], cols[k]);
        for (size_t i = 0; i < r.n_imp; i++) {
            const double *row = t.data + i * 6;
            const reb_impact *im = &r.imp[i];
            assert_true(row[0] == (double)im->index && row[2] == (double)im->start);
            assert_true(row[1] == im->t_s && row[4] == im->shaft_hz && row[5] == im->amplitude);
            assert_true(row[3] == im->period_s || (isnan(row[3]) && isnan(im->period_s)));
        }
        reb_table_free(&t);
    }
    test_rmtree(dir);
    free(dir);
    run_free(&r);
    free(pulse);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_config),
        cmocka_unit_test(test_paper_reference_case),
        cmocka_unit_test(test_paper_segments_exact),
        cmocka_unit_test(test_overlap_is_sum_of_full_pulses),
        cmocka_unit_test(test_frf_amplitudes),
        cmocka_unit_test(test_builtin_frf_speed_range),
        cmocka_unit_test(test_other_amplitude_laws),
        cmocka_unit_test(test_determinism_and_blocks),
        cmocka_unit_test(test_null_signal_keeps_stream),
        cmocka_unit_test(test_snr),
        cmocka_unit_test(test_speed_output),
        cmocka_unit_test(test_background),
        cmocka_unit_test(test_impact_buffer_limits),
        cmocka_unit_test(test_invalid_config),
        cmocka_unit_test(test_invalid_create),
        cmocka_unit_test(test_create_refuses_overflow),
        cmocka_unit_test(test_cli_formats_round_trip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
