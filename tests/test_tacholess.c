/* Tacholess speed: against the generator's true speed on the sine-FM reference case and on
 * 600 -> 1800 rpm run-ups (built-in SYNTHETIC and a measured pulse cut from the impact-pyfrf
 * hits), the envelope order spectrum from it (BPFO within one order bin), a shaft line in a raw
 * signal, CWRU 130 against its recorded rpm, determinism, and every invalid parameter.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/marker.h"
#include "rebsim/order.h"
#include "rebsim/pulse.h"
#include "rebsim/synth.h"
#include "rebsim/tacholess.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846
#define BPFO 4.88

typedef struct {
    double *x, *speed;
    size_t n;
    double fs;
} gen_t;

/* The generator's signal and true speed for a config (pulse at cfg->fs_hz). */
static gen_t generate(const reb_gen_config *cfg, const double *pulse, size_t np)
{
    gen_t g = {NULL, NULL, 0, cfg->fs_hz};
    reb_synth *s = NULL;
    assert_int_equal(reb_synth_create(&s, cfg, pulse, np), REB_OK);
    g.n = reb_synth_length(s);
    g.x = test_calloc_d(g.n);
    g.speed = test_calloc_d(g.n);
    size_t ni = 0;
    assert_int_equal(reb_synth_run(s, g.x, NULL, g.speed, NULL, 0, &ni), REB_OK);
    reb_synth_destroy(s);
    return g;
}

static reb_gen_config ramp_config(double duration_s, uint64_t seed)
{
    reb_gen_config c = reb_gen_config_default();
    c.duration_s = duration_s;
    c.speed.kind = REB_SPEED_RAMP;
    c.speed.start_hz = 600.0 / 60.0;
    c.speed.end_hz = 1800.0 / 60.0;
    c.speed.ramp_start_s = 0.0;
    c.speed.ramp_s = 0.0; /* to the end */
    c.impacts.seed = seed;
    return c;
}

/* Track BPFO in the envelope within rpm_lo..rpm_hi; check the error against the true speed (whole
 * record and the span between the first and last STFT frame centres), then the envelope order
 * spectrum from shaft markers reconstructed from the estimate: its peak near BPFO must lie
 * within one order bin of it. Returns the whole-record RMS error in %. */
static double check_case(const char *what, const gen_t *g, double rpm_lo, double rpm_hi)
{
    reb_tacholess_config c = reb_tacholess_config_default(g->fs, g->n, BPFO, rpm_lo, rpm_hi);
    reb_tacholess *t = NULL;
    assert_int_equal(reb_tacholess_create(&t, &c), REB_OK);
    double *est = test_calloc_d(g->n);
    reb_tacholess_report rep;
    assert_int_equal(reb_tacholess_execute(t, g->x, est, &rep), REB_OK);
    reb_tacholess_error all, span;
    assert_int_equal(reb_tacholess_compare(est, g->speed, g->n, &all), REB_OK);
    const size_t i0 = (size_t)ceil(rep.span_lo_s * g->fs), i1 = (size_t)floor(rep.span_hi_s * g->fs);
    assert_int_equal(reb_tacholess_compare(est + i0, g->speed + i0, i1 - i0 + 1, &span), REB_OK);
    printf("%s: RMS %.3f %% max %.3f %% (span %.3f..%.3f s: RMS %.3f %% max %.3f %%), mean %.1f rpm, score %.2f\n",
           what, all.rms_pct, all.max_pct, rep.span_lo_s, rep.span_hi_s, span.rms_pct, span.max_pct, rep.mean_rpm,
           rep.ridge_score);
    assert_true(all.rms_pct < 1.0);
    assert_true(span.rms_pct < 1.0);
    assert_int_equal(rep.frames_at_limit, 0);

    /* Sec. 3.2: shaft markers from the tacholess speed, envelope order spectrum. */
    reb_order_config oc = reb_order_config_default(g->fs, 1.0, rep.mean_rpm / 60.0);
    reb_recon_config rc = reb_recon_config_default(g->fs, 1.0);
    size_t m = 0;
    int r = reb_markers_reconstruct(&rc, est, g->n, NULL, NULL, 0, &m);
    assert_true(r == REB_ERANGE || r == REB_OK);
    double *tm = test_calloc_d(m);
    assert_int_equal(reb_markers_reconstruct(&rc, est, g->n, NULL, tm, m, &m), REB_OK);
    oc.resample.samples_per_cycle = reb_order_auto_spc(tm, m, g->fs);
    reb_order_analysis *o = NULL;
    assert_int_equal(reb_order_create(&o, &oc, g->n, tm, m), REB_OK);
    const size_t nb = reb_order_spectrum_len(o);
    double *amp = test_calloc_d(nb);
    assert_int_equal(reb_order_execute(o, g->x, NULL, NULL, amp), REB_OK);
    const double df = reb_order_df(o);
    size_t k = 0;
    assert_int_equal(reb_spectrum_peak(amp, nb, df, BPFO - 0.25, BPFO + 0.25, &k, NULL), REB_OK);
    printf("%s: envelope order spectrum peak at %.4f (bin %.4f order), BPFO %.2f\n", what, (double)k * df, df, BPFO);
    assert_true(fabs((double)k * df - BPFO) <= df);
    free(amp);
    free(tm);
    reb_order_destroy(o);
    free(est);
    reb_tacholess_destroy(t);
    return all.rms_pct;
}

static void free_gen(gen_t *g)
{
    free(g->x);
    free(g->speed);
}

static void run_cases(const char *label, const double *pulse, size_t np)
{
    char what[128];
    reb_gen_config ref = reb_gen_config_default(); /* the paper's sine FM, seed 1 */
    gen_t g = generate(&ref, pulse, np);
    snprintf(what, sizeof what, "%s, sine FM reference case (1 s)", label);
    check_case(what, &g, 500.0, 1500.0);
    free_gen(&g);
    const double durations[2] = {1.0, 10.0};
    for (int d = 0; d < 2; d++) {
        reb_gen_config rc = ramp_config(durations[d], 1);
        g = generate(&rc, pulse, np);
        snprintf(what, sizeof what, "%s, ramp 600 -> 1800 rpm in %g s", label, durations[d]);
        check_case(what, &g, 500.0, 2000.0);
        free_gen(&g);
    }
}

static void test_builtin_pulse(void **state)
{
    (void)state;
    double *pulse = NULL;
    size_t np = 0;
    assert_int_equal(reb_pulse_builtin(25000.0, &pulse, &np), REB_OK);
    run_cases("built-in SYNTHETIC pulse", pulse, np);
    free(pulse);
}

/* The measured pulse as `rebsim pulse select` cuts it: the best unsaturated hit of the five
 * impact-pyfrf responses (full scale 520), pre-trigger 0.5 ms, to its decay; resampled to 25 kHz. */
static void test_measured_pulse(void **state)
{
    (void)state;
    char buf[4096];
    const char *dir = test_data_path(buf, sizeof buf, "impact-pyfrf");
    if (!dir) skip();
    const size_t per = 25600;
    double *rec = test_calloc_d(5 * per);
    for (int k = 0; k < 5; k++) {
        char path[4200];
        snprintf(path, sizeof path, "%s/impact%d_resp.f32", dir, k + 1);
        reb_read_options o = reb_read_options_default();
        o.fs_hz = 25600.0;
        reb_signal s;
        assert_int_equal(reb_signal_read(&s, path, &o), REB_OK);
        assert_int_equal(s.n, per);
        memcpy(rec + (size_t)k * per, s.x, per * sizeof *rec);
        reb_signal_free(&s);
    }
    reb_hit_config hc = reb_hit_config_default(25600.0);
    hc.full_scale = 520.0;
    reb_hit *hits = NULL;
    size_t nh = 0, chosen = 0;
    reb_recording_stats st;
    assert_int_equal(reb_hits_find(rec, 5 * per, &hc, &hits, &nh, &st), REB_OK);
    assert_int_equal(reb_hits_choose(hits, nh, &chosen), REB_OK);
    double *cut = NULL, *pulse = NULL;
    size_t nc = 0, np = 0;
    assert_int_equal(reb_pulse_cut(rec, 5 * per, 25600.0, &hits[chosen], st.dc, 0.0005, 0.0, &cut, &nc), REB_OK);
    assert_int_equal(reb_resample(cut, nc, 25600.0, 25000.0, &pulse, &np), REB_OK);
    printf("measured pulse: hit %zu of %zu at %.4f s, %zu samples at 25 kHz\n", chosen + 1, nh, hits[chosen].onset_s,
           np);
    run_cases("measured pulse (impact-pyfrf)", pulse, np);
    free(pulse);
    free(cut);
    free(hits);
    free(rec);
}

/* A shaft line and two harmonics in noise, no envelope: the DIRECT source tracks a 10 -> 30 Hz
 * run-up in 8 s (the analytic phase, theta = 10 t + 1.25 t^2). */
static void test_direct_shaft_line(void **state)
{
    (void)state;
    const double fs = 5000.0, T = 8.0;
    const size_t n = (size_t)(fs * T);
    double *x = test_calloc_d(n), *truth = test_calloc_d(n), *est = test_calloc_d(n);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 3);
    for (size_t i = 0; i < n; i++) {
        const double t = (double)i / fs, th = 10.0 * t + 1.25 * t * t;
        truth[i] = 10.0 + 2.5 * t;
        x[i] = sin(2.0 * PI * th) + 0.6 * sin(2.0 * PI * 2.0 * th + 1.0) + 0.3 * sin(2.0 * PI * 3.0 * th) +
               gsl_ran_gaussian(r, 1.0) + 0.8 * sin(2.0 * PI * 1234.5 * t);
    }
    gsl_rng_free(r);
    reb_tacholess_config c = reb_tacholess_config_default(fs, n, 1.0, 300.0, 2400.0);
    c.source = REB_TACHOLESS_DIRECT;
    reb_tacholess *t = NULL;
    assert_int_equal(reb_tacholess_create(&t, &c), REB_OK);
    reb_tacholess_report rep;
    assert_int_equal(reb_tacholess_execute(t, x, est, &rep), REB_OK);
    reb_tacholess_error e, es;
    assert_int_equal(reb_tacholess_compare(est, truth, n, &e), REB_OK);
    const size_t i0 = (size_t)ceil(rep.span_lo_s * fs), i1 = (size_t)floor(rep.span_hi_s * fs);
    assert_int_equal(reb_tacholess_compare(est + i0, truth + i0, i1 - i0 + 1, &es), REB_OK);
    printf("direct shaft line 600 -> 1800 rpm: RMS %.3f %% max %.3f %%, span %.2f..%.2f s: RMS %.4f %% max %.4f %% "
           "(band %g Hz, rate %g Hz, window %.3f s, bandwidth %g Hz)\n",
           e.rms_pct, e.max_pct, rep.span_lo_s, rep.span_hi_s, es.rms_pct, es.max_pct, rep.f_max_hz,
           rep.fs_analysis_hz, rep.window_s, rep.bandwidth_hz);
    /* noise: 1 RMS against a line of 1, i.e. about 0.03 rad of phase noise in the 1.25 Hz band,
     * 0.04 Hz of speed noise (0.2 % of 20 Hz); the ends extrapolate from one side */
    assert_true(es.rms_pct < 0.2);
    assert_true(e.rms_pct < 0.5);
    /* the ridge alone (no refinement) with a 0.5 s window (the line sweeps 1.25 Hz in it) stays
     * within one STFT bin, 1 / window, of the truth in every frame */
    reb_tacholess_destroy(t);
    c.bandwidth_hz = 0.0;
    c.window_s = 0.5;
    assert_int_equal(reb_tacholess_create(&t, &c), REB_OK);
    assert_null(reb_tacholess_ridge(t, NULL, NULL, NULL));
    assert_int_equal(reb_tacholess_execute(t, x, est, &rep), REB_OK);
    size_t nf = 0;
    double t0 = 0.0, dt = 0.0;
    const double *ridge = reb_tacholess_ridge(t, &nf, &t0, &dt);
    assert_non_null(ridge);
    assert_int_equal(nf, rep.n_frames);
    double worst = 0.0;
    for (size_t j = 0; j < nf; j++) worst = fmax(worst, fabs(ridge[j] - (10.0 + 2.5 * (t0 + (double)j * dt))));
    printf("ridge only: worst of %zu frames %.3f Hz off (STFT bin %.3f Hz)\n", nf, worst, 1.0 / rep.window_s);
    assert_true(worst < 1.0 / rep.window_s);
    reb_tacholess_destroy(t);
    free(x);
    free(truth);
    free(est);
}

/* CWRU 130 (outer race, 12 kHz, constant speed): the BPFO impacts in the envelope give the speed
 * within 1 % of the recorded X130RPM, everywhere in the record. */
static void test_cwru_130(void **state)
{
    (void)state;
    char buf[4096];
    const char *path = test_data_path(buf, sizeof buf, "cwru/130.mat");
    if (!path) skip();
    reb_read_options o = reb_read_options_default();
    o.fs_hz = 12000.0;
    o.variable = "X130_DE_time";
    reb_signal s, rpm;
    assert_int_equal(reb_signal_read(&s, path, &o), REB_OK);
    o.variable = "X130RPM";
    assert_int_equal(reb_signal_read(&rpm, path, &o), REB_OK);
    const double rec_rpm = rpm.x[0];
    reb_tacholess_config c = reb_tacholess_config_default(s.fs_hz, s.n, 3.5848, 1000.0, 2500.0);
    reb_tacholess *t = NULL;
    assert_int_equal(reb_tacholess_create(&t, &c), REB_OK);
    double *est = test_calloc_d(s.n), *truth = test_calloc_d(s.n);
    reb_tacholess_report rep;
    assert_int_equal(reb_tacholess_execute(t, s.x, est, &rep), REB_OK);
    for (size_t i = 0; i < s.n; i++) truth[i] = rec_rpm / 60.0;
    reb_tacholess_error e;
    assert_int_equal(reb_tacholess_compare(est, truth, s.n, &e), REB_OK);
    printf("CWRU 130: mean %.1f rpm against %.0f rpm recorded: mean %+.3f %%, RMS %.3f %%, max %.3f %%\n", rep.mean_rpm,
           rec_rpm, e.mean_pct, e.rms_pct, e.max_pct);
    assert_true(fabs(e.mean_pct) < 1.0);
    assert_true(e.max_pct < 1.0);
    reb_tacholess_destroy(t);
    free(est);
    free(truth);
    reb_signal_free(&s);
    reb_signal_free(&rpm);
}

/* Same input, same output, bit for bit (also after cancelled runs); a start speed pins the first frame. */
static void test_determinism_and_start(void **state)
{
    (void)state;
    double *pulse = NULL;
    size_t np = 0;
    assert_int_equal(reb_pulse_builtin(25000.0, &pulse, &np), REB_OK);
    reb_gen_config rc = ramp_config(2.0, 4);
    gen_t g = generate(&rc, pulse, np);
    reb_tacholess_config c = reb_tacholess_config_default(g.fs, g.n, BPFO, 500.0, 2000.0);
    double *a = test_calloc_d(g.n), *b = test_calloc_d(g.n);
    for (int k = 0; k < 2; k++) {
        reb_tacholess *t = NULL;
        assert_int_equal(reb_tacholess_create(&t, &c), REB_OK);
        assert_int_equal(reb_tacholess_execute(t, g.x, k ? b : a, NULL), REB_OK);
        reb_tacholess_destroy(t);
    }
    assert_memory_equal(a, b, g.n * sizeof *a);
    /* cancellation: polled after the envelope, every 64 frames and before each refinement pass;
     * "stop" at any poll returns REB_ECANCELED there, and the next execute of the same object
     * gives the estimate above bit for bit */
    test_cancel cs = {0, 0, 0};
    c.cancel = test_cancel_poll;
    c.cancel_user = &cs;
    reb_tacholess *tc = NULL;
    assert_int_equal(reb_tacholess_create(&tc, &c), REB_OK);
    reb_tacholess_report rep;
    assert_int_equal(reb_tacholess_execute(tc, g.x, b, &rep), REB_OK);
    const int polls = cs.polls;
    assert_int_equal(polls, 1 + (int)((rep.n_frames + 63) / 64) + (int)c.iterations);
    for (int k = 1; k <= polls; k++) {
        cs = (test_cancel){0, k, 0};
        test_cancel_expect(reb_tacholess_execute(tc, g.x, b, NULL), &cs, k);
    }
    cs = (test_cancel){0, 0, 0};
    memset(b, 0, g.n * sizeof *b);
    assert_int_equal(reb_tacholess_execute(tc, g.x, b, NULL), REB_OK);
    assert_memory_equal(a, b, g.n * sizeof *a);
    reb_tacholess_destroy(tc);
    c.cancel = NULL;
    /* a start speed far from the truth (600 rpm) forces the ridge's first frame near it */
    c.start_rpm = 1500.0;
    c.bandwidth_hz = 0.0;
    reb_tacholess *t = NULL;
    assert_int_equal(reb_tacholess_create(&t, &c), REB_OK);
    assert_int_equal(reb_tacholess_execute(t, g.x, a, NULL), REB_OK);
    size_t nf = 0;
    const double *ridge = reb_tacholess_ridge(t, &nf, NULL, NULL);
    assert_true(fabs(60.0 * ridge[0] - 1500.0) <= 0.02 * 1500.0 + 2.0 * 1500.0 / 255.0);
    reb_tacholess_destroy(t);
    free(a);
    free(b);
    free_gen(&g);
    free(pulse);
}

static void test_invalid(void **state)
{
    (void)state;
    const reb_tacholess_config good = reb_tacholess_config_default(25000.0, 25000, BPFO, 500.0, 1500.0);
    reb_tacholess_config c;
    reb_tacholess *t = NULL;
#define BAD(stmt) assert_config_einval(reb_tacholess_create, t, c, good, stmt)
    BAD(c.fs_hz = -1.0);
    BAD(c.order = 0.0);
    BAD(c.order = NAN);
    BAD(c.rpm_lo = 0.0);
    BAD(c.rpm_hi = 400.0);
    BAD(c.rpm_hi = INFINITY);
    BAD(c.start_rpm = 1600.0);
    BAD(c.source = (reb_tacholess_source)5);
    BAD(c.harmonics = 0);
    BAD(c.harmonics = 65);
    BAD(c.n_speeds = 8);
    BAD(c.accel_rpm_s = 0.0);
    BAD(c.iterations = 0);
    BAD(c.refine_harmonics = 11);
    BAD(c.lp_hz = 0.0);
    BAD(c.lp_hz = 13000.0);
    BAD(c.f_max_hz = 12500.0);
    BAD(c.f_max_hz = 100.0);                   /* BPFO at 1500 rpm is 122 Hz */
    BAD(c.bandwidth_hz = 25.0);                /* half the spacing at 500 rpm: 20.3 Hz */
    BAD(c.bandwidth_hz = -1.0);
    BAD(c.bandwidth_hz = 0.5);                 /* fa 2083 Hz / 0.5 Hz above the smoother's limit */
    BAD(c.window_s = -0.1);
    BAD(c.n = 100);                            /* 5 samples after decimation */
#undef BAD
    assert_int_equal(reb_tacholess_create(&t, &good), REB_OK);
    double *x = test_calloc_d(25000), *v = test_calloc_d(25000);
    x[1234] = NAN;
    assert_int_equal(reb_tacholess_execute(t, x, v, NULL), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "1234"));
    reb_tacholess_destroy(t);
    reb_tacholess_destroy(NULL);
    reb_tacholess_error e;
    assert_int_equal(reb_tacholess_compare(x, v, 0, &e), REB_EINVAL);
    assert_int_equal(reb_tacholess_compare(v, v, 100, &e), REB_EINVAL); /* true speed all 0 */
    v[3] = -1.0;
    x[1234] = 1.0;
    assert_int_equal(reb_tacholess_compare(x, v, 100, &e), REB_EINVAL);
    free(x);
    free(v);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_invalid),
        cmocka_unit_test(test_direct_shaft_line),
        cmocka_unit_test(test_builtin_pulse),
        cmocka_unit_test(test_measured_pulse),
        cmocka_unit_test(test_cwru_130),
        cmocka_unit_test(test_determinism_and_start),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
