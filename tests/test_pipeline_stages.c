/* The pipeline's band selection, pre-whitening and diagnosis stages (analysis.h, docs/diagnose.md):
 * the kurtogram's band on generated signals holds the SYNTHETIC pulse's 6.3 kHz resonance (at the
 * paper's 1000 rpm with the default envelope-spectrum criterion, at 100 rpm with Antoni's), the band is
 * what the envelope used and the table "kurtogram" is emitted; pre-whitening makes the fault the
 * strongest envelope line under strong shaft harmonics; the diagnosis of CWRU 130 (outer race) in
 * the envelope spectrum, and of a generated outer-race fault under 66 % speed fluctuation in the
 * order spectrum of the shaft markers (smeared away in the Hz spectrum); the same summary at 1 and
 * 2 threads; invalid fields named.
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

#include "rebsim/analysis.h"
#include "rebsim/core.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846

/* A generated signal with the built-in SYNTHETIC pulse; speed[] its shaft speed (may be NULL). */
static double *generate(const reb_gen_config *g, size_t *n, double **speed)
{
    double *pulse;
    size_t np, n_imp;
    assert_int_equal(reb_pulse_builtin(g->fs_hz, &pulse, &np), REB_OK);
    reb_synth *s;
    if (reb_synth_create(&s, g, pulse, np) != REB_OK) fail_msg("synth: %s", reb_last_error());
    *n = reb_synth_length(s);
    double *x = test_calloc_d(*n);
    if (speed) *speed = test_calloc_d(*n);
    int rc = reb_synth_run(s, x, NULL, speed ? *speed : NULL, NULL, 0, &n_imp);
    assert_true(rc == REB_OK || rc == REB_ERANGE);
    reb_synth_destroy(s);
    free(pulse);
    return x;
}

/* A pipeline of c run on x[n] with a constant speed (rpm, NaN = none) or a speed array (may be
 * NULL); fails the test on an error. */
static reb_pipeline *run_on(const reb_pipeline_config *c, const double *x, size_t n, double rpm, const double *speed)
{
    reb_pipeline *p;
    if (reb_pipeline_create(&p, c) != REB_OK) fail_msg("create: %s", reb_last_error());
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = x;
    in.n = n;
    in.rpm = rpm;
    in.speed_hz = speed;
    if (reb_pipeline_run(p, &in) != REB_OK) fail_msg("run: %s", reb_last_error());
    return p;
}

static int count_tables(void *ctx, const reb_results_table *t)
{
    if (strcmp(t->name, "kurtogram") == 0) ++*(int *)ctx;
    return REB_OK;
}

static void band_case(double rpm, reb_kurtogram_criterion crit, int expect_hit)
{
    reb_gen_config g = reb_gen_config_default();
    g.duration_s = rpm < 500.0 ? 4.0 : 1.0;
    g.speed.kind = REB_SPEED_CONSTANT;
    g.speed.shaft_hz = rpm / 60.0;
    g.snr_db = 0.0;
    size_t n;
    double *x = generate(&g, &n, NULL);
    reb_pipeline_config c = reb_pipeline_config_default(g.fs_hz);
    c.band.select = REB_PIPELINE_BAND_KURTOGRAM;
    c.band.criterion = crit;
    c.arrays = 0;
    int n_kurt = 0;
    c.emit = count_tables;
    c.emit_ctx = &n_kurt;
    reb_pipeline *p = run_on(&c, x, n, rpm, NULL);
    const reb_pipeline_report *R = reb_pipeline_report_get(p);
    const reb_kurtogram_band *b = &R->band.chosen;
    print_message("%g rpm, %s criterion: band %.0f..%.0f Hz (level %.2f, value %.2f); envelope %g..%g Hz\n", rpm,
                  crit == REB_KURTOGRAM_KURTOSIS ? "kurtosis" : "envelope-spectrum", b->lo_hz, b->hi_hz, b->level,
                  b->kurtosis, R->envelope.hp_hz, R->envelope.bp_hi_hz);
    assert_int_equal(R->band.kurtogram, 1);
    assert_int_equal(n_kurt, 1);
    assert_true(b->bw_hz >= 2.0 * c.envelope.lp_hz - 1e-9 && b->lo_hz >= c.envelope.lp_hz - 1e-9);
    assert_true(b->hi_hz <= g.fs_hz / 2.56 + 1e-9);
    assert_near(R->envelope.hp_hz, b->lo_hz, 0.0);
    assert_near(R->envelope.bp_hi_hz, b->hi_hz, 0.0);
    if (expect_hit) assert_true(b->lo_hz <= 6300.0 && 6300.0 < b->hi_hz);
    reb_pipeline_destroy(p);
    free(x);
}

static void test_band_generated(void **state)
{
    (void)state;
    /* the paper's 1000 rpm with the default (envelope-spectrum) criterion; Antoni's misses it there
     * (kurtogram.h: the modes ring longer than the impact period), printed */
    band_case(1000.0, REB_KURTOGRAM_ENVELOPE_SPECTRUM, 1);
    band_case(1000.0, REB_KURTOGRAM_KURTOSIS, 0);
    /* at 100 rpm the modes decay between impacts: Antoni's criterion finds the resonance; the
     * envelope-spectrum one a band of equally plain lines beside it, printed */
    band_case(100.0, REB_KURTOGRAM_KURTOSIS, 1);
    band_case(100.0, REB_KURTOGRAM_ENVELOPE_SPECTRUM, 0);
}

/* Shaft harmonics 1x..12x at 29.93 Hz, each 30 x the fault signal's RMS, impacts at BPFO exciting
 * 3 kHz, noise (as test_prewhiten): the pipeline's full-band envelope shows 1x shaft strongest,
 * with prewhiten = 1 BPFO; the spectrum table stays the record's. */
static void test_prewhiten_stage(void **state)
{
    (void)state;
    const double fs = 12000.0, fr = 29.93, bpfo = 3.5848 * fr;
    const size_t n = 120000;
    double *x = test_calloc_d(n);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 2385);
    for (double t = 0.001; t < (double)n / fs; t += (1.0 + 0.01 * gsl_ran_gaussian(r, 1.0)) / bpfo) {
        size_t i0 = (size_t)ceil(t * fs);
        for (size_t i = i0; i < i0 + 60 && i < n; i++)
            x[i] += exp(-((double)i / fs - t) / 0.0008) * sin(2.0 * PI * 3000.0 * ((double)i / fs - t));
    }
    double ms = 0.0;
    for (size_t i = 0; i < n; i++) ms += x[i] * x[i];
    const double a = 30.0 * sqrt(2.0 * ms / (double)n);
    for (size_t i = 0; i < n; i++) {
        for (int h = 1; h <= 12; h++) x[i] += a * cos(2.0 * PI * h * fr * (double)i / fs + 0.7 * h);
        x[i] += gsl_ran_gaussian(r, 0.2 * sqrt(ms / (double)n));
    }
    gsl_rng_free(r);
    double strongest[2];
    for (int pw = 0; pw < 2; pw++) {
        reb_pipeline_config c = reb_pipeline_config_default(fs);
        c.envelope.hp_hz = 0.0;
        c.prewhiten = pw;
        c.arrays = 0;
        c.retain = 1;
        c.fft_exact = 1;
        reb_pipeline *p = run_on(&c, x, n, NAN, NULL);
        const reb_pipeline_report *R = reb_pipeline_report_get(p);
        assert_int_equal(R->prewhitened, pw);
        strongest[pw] = R->envelope.strongest_hz;
        /* the spectrum is the record's: its largest line is the 1x..12x shaft harmonics', a */
        const reb_results_table *sp = reb_pipeline_table_find(p, NULL, "spectrum");
        double top = 0.0;
        for (size_t k = 0; k < sp->n; k++) top = fmax(top, sp->columns[0].x[k]);
        assert_true(top > 0.5 * a);
        reb_pipeline_destroy(p);
    }
    print_message("strongest envelope line: %.2f Hz raw, %.2f Hz pre-whitened (shaft %.2f, BPFO %.2f Hz)\n",
                  strongest[0], strongest[1], fr, bpfo);
    assert_true(fabs(strongest[0] / fr - round(strongest[0] / fr)) < 0.01);
    assert_true(fabs(strongest[1] - bpfo) <= 0.01 * bpfo);
    free(x);
}

/* CWRU 130 (outer race, 12 kHz, drive end, 1796 rpm) through the pipeline with the diagnosis: outer
 * race in the envelope spectrum, with the fixed band and with the kurtogram's. */
static void test_diagnose_cwru(void **state)
{
    (void)state;
    char buf[1024];
    const char *path = test_data_path(buf, sizeof buf, "cwru/130.mat");
    if (!path) {
        print_message("skipped: cwru/130.mat not found\n");
        skip();
    }
    reb_read_options ro = reb_read_options_default();
    ro.fs_hz = 12000.0;
    ro.variable = "X130_DE_time";
    reb_signal sig;
    assert_int_equal(reb_signal_read(&sig, path, &ro), REB_OK);
    const reb_bearing_entry *e;
    assert_int_equal(reb_bearing_lookup("6205", &e), REB_OK);
    for (int band = 0; band < 2; band++) {
        reb_pipeline_config c = reb_pipeline_config_default(sig.fs_hz);
        c.band.select = band ? REB_PIPELINE_BAND_KURTOGRAM : REB_PIPELINE_BAND_FIXED;
        c.diagnose.enable = 1;
        c.diagnose.has_bearing = 1;
        c.diagnose.bearing = e->geometry;
        c.arrays = 0;
        reb_pipeline *p = run_on(&c, sig.x, sig.n, 1796.0, NULL);
        const reb_pipeline_report *R = reb_pipeline_report_get(p);
        assert_true(R->diagnosis.done && R->diagnosis.has_classes);
        const reb_diag_report *D = &R->diagnosis.classes;
        print_message("CWRU 130, %s band %g..%g Hz: outer %.1f inner %.1f ball %.1f cage %.1f -> %s\n",
                      band ? "kurtogram" : "fixed", R->envelope.hp_hz, R->envelope.bp_hi_hz, D->cls[0].score,
                      D->cls[1].score, D->cls[2].score, D->cls[3].score, reb_diag_class_label(D->verdict));
        assert_int_equal(D->verdict, REB_DIAG_OUTER);
        /* a constant rpm: the verdict is the envelope spectrum's (in Hz) */
        assert_ptr_equal(R->verdict, &R->diagnosis);
        assert_null(R->verdict_set);
        char *js = NULL;
        assert_int_equal(reb_pipeline_summary_json(p, NULL, &js), REB_OK);
        assert_non_null(strstr(js, "\"verdict\": \"outer\""));
        assert_non_null(strstr(js, "\"diagnosis\": {\n    \"spectrum\": \"envelope\",\n    \"axis\": \"Hz\""));
        assert_non_null(strstr(js, "\"selection\": \"" ));
        reb_free(js);
        reb_pipeline_destroy(p);
    }
    reb_signal_free(&sig);
}

/* The paper's speed profile (1000 rpm +- 5.5 Hz at 1 Hz: 66 % fluctuation), an outer-race fault at
 * the paper's BPFO 4.88, 4 s at 0 dB: the fault's comb scores above its threshold in the envelope
 * order spectrum of the shaft markers reconstructed from the speed, not in the smeared Hz spectrum.
 * The whole summary is the same at 1 and 2 threads, with every stage on; with a bearing's classes
 * the verdict is read from that order spectrum (report.verdict). */
static void test_diagnose_orders(void **state)
{
    (void)state;
    reb_gen_config g = reb_gen_config_default();
    g.duration_s = 4.0;
    g.snr_db = 0.0;
    size_t n;
    double *speed = NULL;
    double *x = generate(&g, &n, &speed);
    const reb_bearing_entry *e;
    assert_int_equal(reb_bearing_lookup("6205", &e), REB_OK);
    char *js[2] = {NULL, NULL};
    for (unsigned th = 1; th <= 2; th++) {
        reb_pipeline_config c = reb_pipeline_config_default(g.fs_hz);
        c.fault.order = 4.88;
        c.diagnose.enable = 1;
        c.diagnose.has_bearing = 1; /* the classes too: their verdict is read from the shaft set */
        c.diagnose.bearing = e->geometry;
        c.band.select = REB_PIPELINE_BAND_KURTOGRAM;
        c.prewhiten = 1;
        c.threads = th;
        c.arrays = 0;
        reb_pipeline *p = run_on(&c, x, n, NAN, speed);
        const reb_pipeline_report *R = reb_pipeline_report_get(p);
        const reb_pipeline_diagnosis *shaft = NULL;
        for (size_t k = 0; k < R->n_sets; k++)
            if (R->sets[k].kind == REB_SET_SHAFT) shaft = R->sets[k].diagnosis;
        assert_non_null(shaft);
        assert_true(R->diagnosis.has_fault_comb && shaft->has_fault_comb);
        if (th == 1)
            print_message("66 %% speed fluctuation, 0 dB: fault comb score %.1f in Hz, %.1f in shaft orders (threshold %.1f)\n",
                          R->diagnosis.fault.score, shaft->fault.score, shaft->fault_threshold);
        assert_true(shaft->fault_detected);
        assert_true(shaft->fault.score > R->diagnosis.fault.score);
        /* a speed array: the verdict is the shaft markers' order spectrum's */
        assert_true(R->verdict_set && R->verdict_set->kind == REB_SET_SHAFT && R->verdict == shaft);
        assert_int_equal(reb_pipeline_summary_json(p, NULL, &js[th - 1]), REB_OK);
        assert_non_null(strstr(js[th - 1], "\"diagnosis\": {\n    \"spectrum\": \"shaft\",\n    \"axis\": \"order\""));
        reb_pipeline_destroy(p);
    }
    assert_string_equal(js[0], js[1]);
    reb_free(js[0]);
    reb_free(js[1]);
    free(x);
    free(speed);
}

static void expect_field(reb_pipeline_config c, const char *field)
{
    reb_pipeline *p = (reb_pipeline *)1;
    assert_int_equal(reb_pipeline_create(&p, &c), REB_EINVAL);
    assert_null(p);
    if (!strstr(reb_last_error(), field)) fail_msg("'%s' does not name %s", reb_last_error(), field);
}

static void test_invalid(void **state)
{
    (void)state;
    const reb_pipeline_config d = reb_pipeline_config_default(25000.0);
    reb_pipeline_config c = d;
    c.band.select = 3;
    expect_field(c, "band.select");
    c = d;
    c.band.criterion = (reb_kurtogram_criterion)9;
    expect_field(c, "band.criterion");
    c = d;
    c.band.min_bw_hz = -1.0;
    expect_field(c, "band.min_bw_hz");
    c = d;
    c.band.levels = 17;
    expect_field(c, "band.levels");
    c = d;
    c.band.max_samples = 100;
    expect_field(c, "band.max_samples");
    c = d;
    c.prewhiten = 2;
    expect_field(c, "prewhiten");
    c = d;
    c.diagnose.enable = 1;
    c.diagnose.cfg.alpha = 2.0;
    expect_field(c, "diagnose.cfg");
    c = d;
    c.diagnose.has_bearing = 1;
    expect_field(c, "diagnose.bearing"); /* all-zero geometry */
    c = d;
    c.order.track = 5;
    expect_field(c, "order.track");
    /* too few samples for a kurtogram: named at run time */
    c = d;
    c.band.select = REB_PIPELINE_BAND_KURTOGRAM;
    reb_pipeline *p;
    assert_int_equal(reb_pipeline_create(&p, &c), REB_OK);
    double x[100];
    for (int i = 0; i < 100; i++) x[i] = sin(0.3 * i);
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = x;
    in.n = 100;
    assert_int_equal(reb_pipeline_run(p, &in), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "band"));
    reb_pipeline_destroy(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_band_generated), cmocka_unit_test(test_prewhiten_stage),
        cmocka_unit_test(test_diagnose_cwru),  cmocka_unit_test(test_diagnose_orders),
        cmocka_unit_test(test_invalid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
