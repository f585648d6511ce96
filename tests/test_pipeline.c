/* The Sec. 3 chain as one object (include/rebsim/analysis.h): the paper's reference case (82
 * impacts, 16 / ~81 markers, the order line at 4.88 with pre-generated markers, the sharpness
 * ordering of the paper, the mask), the tables against the modules run alone, FFT-friendly lengths
 * (the factorisation of every length planned), the same bits at 1 and 2 threads and for float32
 * input, real CWRU records (outer race 130: BPFO, inner race 105: BPFI; skipped without the shared
 * data), the callbacks, and every invalid field named in its message.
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

#include "rebsim/analysis.h"
#include "rebsim/core.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

#define FS 25000.0
#define BPFO_6205 3.5848
#define BPFI_6205 5.4152

/* ---- a generated record (the paper's reference case, or longer) ---- */

typedef struct {
    double *x, *marker, *speed, *imp_t, *pulse;
    size_t n, n_imp, n_pulse;
} gen;

static void generate(double duration_s, gen *g)
{
    reb_gen_config cfg = reb_gen_config_default();
    cfg.duration_s = duration_s;
    memset(g, 0, sizeof *g);
    assert_int_equal(reb_pulse_builtin(cfg.fs_hz, &g->pulse, &g->n_pulse), REB_OK);
    reb_synth *s = NULL;
    if (reb_synth_create(&s, &cfg, g->pulse, g->n_pulse) != REB_OK) fail_msg("synth: %s", reb_last_error());
    g->n = reb_synth_length(s);
    g->x = test_calloc_d(g->n);
    g->marker = test_calloc_d(g->n);
    g->speed = test_calloc_d(g->n);
    size_t cap = (size_t)(duration_s * 120.0) + 16;
    reb_impact *imp = calloc(cap, sizeof *imp);
    assert_non_null(imp);
    assert_int_equal(reb_synth_run(s, g->x, g->marker, g->speed, imp, cap, &g->n_imp), REB_OK);
    g->imp_t = test_calloc_d(g->n_imp);
    for (size_t i = 0; i < g->n_imp; i++) g->imp_t[i] = imp[i].t_s;
    free(imp);
    reb_synth_destroy(s);
}

static void gen_free(gen *g)
{
    free(g->x);
    free(g->marker);
    free(g->speed);
    free(g->imp_t);
    free(g->pulse);
}

/* The input of a generate folder: signal, marker, speed (also the truth), impacts, pulse. */
static reb_pipeline_input folder_input(const gen *g)
{
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = g->x;
    in.n = g->n;
    in.unit = "g";
    in.marker_array = g->marker;
    in.speed_hz = in.true_speed_hz = g->speed;
    in.impact_times_s = g->imp_t;
    in.n_impacts = g->n_imp;
    in.pulse = g->pulse;
    in.n_pulse = g->n_pulse;
    return in;
}

static reb_pipeline *run_ok(const reb_pipeline_config *cfg, const reb_pipeline_input *in)
{
    reb_pipeline *p = NULL;
    if (reb_pipeline_create(&p, cfg) != REB_OK) fail_msg("create: %s", reb_last_error());
    if (reb_pipeline_run(p, in) != REB_OK) fail_msg("run: %s", reb_last_error());
    return p;
}

static const reb_pipeline_set *set_of(const reb_pipeline_report *R, reb_pipeline_set_kind k)
{
    for (size_t i = 0; i < R->n_sets; i++)
        if (R->sets[i].kind == k) return &R->sets[i];
    fail_msg("no marker set %d", (int)k);
    return NULL;
}

/* ---- the paper's reference case ---- */

static void test_reference_case(void **state)
{
    (void)state;
    gen g;
    generate(1.0, &g);
    reb_pipeline_config cfg = reb_pipeline_config_default(FS);
    cfg.fault.order = 4.88;
    cfg.retain = 1;
    reb_pipeline_input in = folder_input(&g);
    reb_pipeline *p = run_ok(&cfg, &in);
    const reb_pipeline_report *R = reb_pipeline_report_get(p);
    assert_int_equal(R->samples, 25000);
    assert_int_equal(R->samples_used, 25000); /* 2^3 5^5: no cut */
    assert_int_equal(g.n_imp, 82);
    assert_near(R->mean_shaft_hz, 1000.0 / 60.0, 2e-3); /* sine FM averages out over 1 s */
    assert_string_equal(R->mean_shaft_source, "speed");
    assert_near(R->fault_hz, 4.88 * R->mean_shaft_hz, 1e-12);
    assert_int_equal(R->n_sets, 3);
    const reb_pipeline_set *pre = set_of(R, REB_SET_PREGENERATED), *sh = set_of(R, REB_SET_SHAFT),
                           *be = set_of(R, REB_SET_BEARING);
    /* the paper: 82 impacts, 16 shaft markers, 80 bearing-rate (81 zero crossings of sin(2 pi 4.88
     * theta) below 4.88 x 16.67 = 81.3) */
    assert_int_equal(pre->markers, 82);
    assert_int_equal(sh->markers, 16);
    assert_int_equal(be->markers, 81);
    /* pre-generated markers are the impact starts rounded to the sample: within half a sample */
    assert_int_equal(pre->timing_compared, 82);
    assert_true(pre->timing_max_error_s <= 0.5 / FS + 1e-12);
    /* bearing markers follow the true speed closely (Fig. 19), shaft markers less */
    assert_true(be->speed_rms_error_hz < 0.01 && sh->speed_rms_error_hz > 10.0 * be->speed_rms_error_hz);
    /* whole cycles, 7-smooth: 81 = 3^4, 15, 80 cycles are kept */
    assert_int_equal(pre->cycles_used, 81);
    assert_int_equal(sh->cycles_used, 15);
    assert_int_equal(be->cycles_used, 80);
    /* the order line at 4.88 with pre-generated markers, on a bin (81 cycles of 1/4.88 rev) */
    assert_true(pre->n_fault_orders == 5 && sh->n_fault_orders == 5 && be->n_fault_orders == 5); /* 1x-5x */
    assert_near(pre->fault_orders[0].peak, 4.88, 1e-9);
    assert_near(pre->order_bin, 4.88 / 81.0, 1e-12);
    for (size_t k = 0; k < R->n_sets; k++) assert_true(fabs(R->sets[k].fault_orders[0].peak - 4.88) <= R->sets[k].order_bin);
    /* the paper's conclusion (Sec. 3.2.5), harmonic by harmonic: every order-tracked fundamental
     * is sharper than the Hz envelope spectrum's; with pre-generated markers every harmonic 1x-5x
     * keeps the sharpness the FRF amplitude law leaves it (0.94-0.95: its sidebands, test_order
     * test_generated_frf_sidebands), while the reconstructed markers smear more with each
     * harmonic: their mean over 3x-5x lies 0.15 or more below the pre-generated one (0.2-0.6 over
     * seeds 1-5 in test_order). Every line is above the band's noise floor. */
    const double s_hz = R->envelope.lines[0].sharpness;
    double hi[3] = {0, 0, 0};
    const reb_pipeline_set *S3[3] = {pre, sh, be};
    for (size_t k = 0; k < 3; k++) {
        print_message("sharpness %-12s:", S3[k]->label);
        for (size_t h = 0; h < 5; h++) {
            const reb_pipeline_line *L = &S3[k]->fault_orders[h];
            print_message(" %zux %.3f", h + 1, L->sharpness);
            assert_true(L->above_floor && L->peak_amplitude >= L->floor_threshold * L->noise_floor);
            if (h >= 2) hi[k] += L->sharpness / 3.0;
        }
        print_message("  (3x-5x mean %.3f)\n", hi[k]);
        assert_true(S3[k]->fault_orders[0].sharpness > s_hz + 0.2);
    }
    const reb_pipeline_line *E = &R->envelope.lines[0];
    print_message("Hz envelope 1x %.4f, peak %.3g = %.2f x floor (threshold %.2f)\n", s_hz, E->peak_amplitude,
                  E->peak_amplitude / E->noise_floor, E->floor_threshold);
    for (size_t h = 0; h < 5; h++) assert_true(pre->fault_orders[h].sharpness > 0.92);
    assert_true(hi[1] < hi[0] - 0.15 && hi[2] < hi[0] - 0.15);
    /* in the Hz envelope spectrum the 66 % speed fluctuation spreads the fault line over +/- 27 Hz,
     * beyond the +/- 4.2 Hz band, and its flanks: no line stands above the floor there (the
     * paper's point: order tracking is needed); flagged, without a note (analysis.h) */
    assert_false(E->above_floor);
    for (size_t i = 0; i < R->n_notes; i++) assert_null(strstr(R->notes[i], "no fault line"));
    /* Sec. 3.1.1: mean period 0.0123 s, mask at fs / round(T fs) = 25000 / 307 Hz */
    assert_true(R->has_mask);
    assert_string_equal(R->mask_period_source, "impacts");
    assert_near(R->mask_period_s, 0.0123, 5e-5);
    assert_int_equal(R->mask_samples, 307);
    assert_near(R->mask_resolution_hz, 25000.0 / 307.0, 1e-9);
    assert_true(R->mask.corr_db > 0.9);
    /* the tables: names, units, axes */
    const reb_results_table *sp = reb_pipeline_table_find(p, NULL, "spectrum");
    assert_non_null(sp);
    assert_int_equal(sp->n, 12501);
    assert_near(sp->axis_step, 1.0, 1e-15);
    assert_string_equal(sp->axis_unit, "Hz");
    assert_string_equal(sp->columns[0].unit, "g");
    const char *const top[] = {"mask", "envelope", "envelope_spectrum"};
    for (size_t i = 0; i < 3; i++) assert_non_null(reb_pipeline_table_find(p, NULL, top[i]));
    const char *const per_set[] = {"markers", "speed", "order_signal", "order_spectrum"};
    for (size_t k = 0; k < R->n_sets; k++) {
        char group[64];
        snprintf(group, sizeof group, "marker_sets/%s", R->sets[k].label);
        for (size_t i = 0; i < 4; i++)
            if (!reb_pipeline_table_find(p, group, per_set[i])) fail_msg("no table %s/%s", group, per_set[i]);
    }
    const reb_results_table *os = reb_pipeline_table_find(p, "marker_sets/pregenerated", "order_signal");
    assert_int_equal(os->n, pre->angle_samples);
    assert_near(os->axis_step, 1.0 / ((double)pre->samples_per_cycle * 4.88), 1e-15);
    /* the modules alone give the same arrays: the envelope bit for bit (one code path), the
     * spectrum as reb_spectrum to rounding (out-of-place plan), the pre-generated order spectrum
     * bit for bit */
    reb_envelope_config ec = reb_envelope_config_default(g.n, FS);
    reb_envelope *e = NULL;
    double *env = test_calloc_d(g.n), *amp = test_calloc_d(g.n / 2 + 1);
    assert_int_equal(reb_envelope_create(&e, &ec), REB_OK);
    assert_int_equal(reb_envelope_spectrum(e, g.x, env, amp), REB_OK);
    assert_memory_equal(env, reb_pipeline_table_find(p, NULL, "envelope")->columns[0].x, g.n * sizeof *env);
    assert_memory_equal(amp, reb_pipeline_table_find(p, NULL, "envelope_spectrum")->columns[0].x,
                        (g.n / 2 + 1) * sizeof *amp);
    reb_envelope_destroy(e);
    assert_int_equal(reb_spectrum_amplitude(g.x, g.n, REB_WINDOW_NONE, amp), REB_OK);
    for (size_t k = 0; k < sp->n; k++) assert_near(sp->columns[0].x[k], amp[k], 1e-12 * (1.0 + amp[k]));
    const reb_results_table *mk = reb_pipeline_table_find(p, "marker_sets/pregenerated", "markers");
    reb_order_config oc = reb_order_config_default(FS, 4.88, R->mean_shaft_hz);
    oc.resample.samples_per_cycle = pre->samples_per_cycle;
    reb_order_analysis *o = NULL;
    assert_int_equal(reb_order_create(&o, &oc, g.n, mk->columns[0].x, mk->n), REB_OK);
    double *oamp = test_calloc_d(reb_order_spectrum_len(o));
    assert_int_equal(reb_order_execute(o, g.x, NULL, NULL, oamp), REB_OK);
    const reb_results_table *ospec = reb_pipeline_table_find(p, "marker_sets/pregenerated", "order_spectrum");
    assert_int_equal(ospec->n, reb_order_spectrum_len(o));
    assert_memory_equal(oamp, ospec->columns[0].x, ospec->n * sizeof *oamp);
    reb_order_destroy(o);
    free(oamp);
    free(env);
    free(amp);
    reb_pipeline_destroy(p);
    gen_free(&g);
}

/* ---- FFT-friendly lengths ---- */

static size_t largest_prime_factor(size_t n)
{
    size_t best = 1;
    for (size_t q = 2; q * q <= n; q++)
        while (n % q == 0) {
            best = q;
            n /= q;
        }
    return n > 1 ? n : best;
}

/* A 4 s record cut to 99997 samples (a prime) with pre-generated and reconstructed markers: every
 * length the chain planned (but the mask's: its length is the mean impact period) has no prime
 * factor above 7; the record and the cycles are cut as analysis.h says; fft_exact keeps them. */
static void test_fft_lengths(void **state)
{
    (void)state;
    gen g;
    generate(4.0, &g);
    const size_t n = 99997;
    reb_pipeline_config cfg = reb_pipeline_config_default(FS);
    cfg.fault.order = 4.88;
    reb_pipeline_input in = folder_input(&g);
    in.n = n;
    in.n_impacts = 0;
    while (in.n_impacts < g.n_imp && g.imp_t[in.n_impacts] < (double)(n - 1) / FS) in.n_impacts++;
    for (int exact = 0; exact < 2; exact++) {
        cfg.fft_exact = exact;
        reb_pipeline *p = run_ok(&cfg, &in);
        const reb_pipeline_report *R = reb_pipeline_report_get(p);
        assert_true(R->n_transforms >= 5);
        if (!exact) {
            assert_int_equal(R->samples_used, 98784); /* 2^5 3^2 7^3: the largest even 7-smooth <= n */
            for (size_t i = 0; i < R->n_transforms; i++) {
                const reb_pipeline_transform *t = &R->transforms[i];
                size_t q = largest_prime_factor(t->n);
                print_message("%-28s %8zu: largest prime factor %zu\n", t->what, t->n, q);
                if (strcmp(t->what, "mask") != 0 && q > 7) fail_msg("%s: %zu has the prime factor %zu", t->what, t->n, q);
            }
            for (size_t k = 0; k < R->n_sets; k++) {
                const reb_pipeline_set *S = &R->sets[k];
                assert_true(largest_prime_factor(S->cycles_used) <= 7 && S->cycles_used <= S->cycles);
                assert_true(S->cycles_used >= S->cycles - S->cycles / 20); /* a few cycles at most */
                assert_int_equal(S->angle_samples, S->cycles_used * S->samples_per_cycle);
                assert_near(S->order_bin, S->marker_order / (double)S->cycles_used, 1e-12);
            }
            /* pre-generated markers: the fault order still on a bin */
            const reb_pipeline_set *pre = set_of(R, REB_SET_PREGENERATED);
            assert_near(pre->fault_orders[0].peak, 4.88, 1e-9);
        } else {
            assert_int_equal(R->samples_used, n);
            for (size_t k = 0; k < R->n_sets; k++) assert_int_equal(R->sets[k].cycles_used, R->sets[k].cycles);
        }
        assert_near(R->bin_hz, FS / (double)R->samples_used, 1e-15);
        reb_pipeline_destroy(p);
    }
    gen_free(&g);
}

/* ---- determinism: 1 and 2 threads, double and float32 ---- */

static void assert_same_tables(const reb_pipeline *a, const reb_pipeline *b)
{
    assert_int_equal(reb_pipeline_table_count(a), reb_pipeline_table_count(b));
    for (size_t i = 0; i < reb_pipeline_table_count(a); i++) {
        const reb_results_table *s = reb_pipeline_table(a, i), *t = reb_pipeline_table(b, i);
        assert_string_equal(s->name, t->name);
        assert_int_equal(s->n, t->n);
        for (size_t c = 0; c < s->n_columns; c++)
            if (memcmp(s->columns[c].x, t->columns[c].x, s->n * sizeof(double)) != 0)
                fail_msg("table %s/%s column %s differs", s->group ? s->group : "", s->name, s->columns[c].name);
    }
    char *ja = NULL, *jb = NULL;
    assert_int_equal(reb_pipeline_summary_json(a, NULL, &ja), REB_OK);
    assert_int_equal(reb_pipeline_summary_json(b, NULL, &jb), REB_OK);
    assert_string_equal(ja, jb);
    reb_free(ja);
    reb_free(jb);
}

/* 20 s (500000 samples, the four-step transform, filter sections on two threads, many blocks): the
 * same tables and summary at 1 and 2 threads, bit for bit; and float32 input gives the results of
 * the same values as doubles. */
static void test_threads_and_float(void **state)
{
    (void)state;
    gen g;
    generate(20.0, &g);
    for (size_t i = 0; i < g.n; i++) g.x[i] = (double)(float)g.x[i]; /* as a float32 WAV holds it */
    reb_pipeline_config cfg = reb_pipeline_config_default(FS);
    cfg.fault.order = 4.88;
    cfg.retain = 1;
    reb_pipeline_input in = folder_input(&g);
    cfg.threads = 1;
    reb_pipeline *p1 = run_ok(&cfg, &in);
    cfg.threads = 2;
    reb_pipeline *p2 = run_ok(&cfg, &in);
    assert_same_tables(p1, p2);
    /* the marker stage (blocks on both threads): every report number bit for bit, not only as printed */
    const reb_pipeline_report *R1 = reb_pipeline_report_get(p1), *R2 = reb_pipeline_report_get(p2);
    assert_true(R1->mean_shaft_hz == R2->mean_shaft_hz);
    assert_int_equal(R1->n_sets, 3);
    for (size_t k = 0; k < R1->n_sets; k++) {
        const reb_pipeline_set *a = &R1->sets[k], *b = &R2->sets[k];
        assert_int_equal(a->markers, b->markers);
        assert_true(a->has_speed_error && b->has_speed_error);
        assert_true(a->speed_rms_error_hz == b->speed_rms_error_hz && a->speed_max_error_hz == b->speed_max_error_hz);
        assert_true(a->timing_mean_error_s == b->timing_mean_error_s && a->timing_rms_error_s == b->timing_rms_error_s);
        assert_int_equal(a->timing_compared, b->timing_compared);
    }
    float *xf = malloc(g.n * sizeof *xf);
    assert_non_null(xf);
    for (size_t i = 0; i < g.n; i++) xf[i] = (float)g.x[i];
    in.x = NULL;
    in.x_f32 = xf;
    reb_pipeline *p3 = run_ok(&cfg, &in);
    assert_same_tables(p1, p3);
    const reb_pipeline_report *R = reb_pipeline_report_get(p2);
    assert_true(R->transforms[0].factor1 > 0); /* the record went through the four-step path */
    assert_near(set_of(R, REB_SET_PREGENERATED)->fault_orders[0].peak, 4.88, 1e-9);
    free(xf);
    reb_pipeline_destroy(p1);
    reb_pipeline_destroy(p2);
    reb_pipeline_destroy(p3);
    gen_free(&g);
}

/* ---- CWRU records (shared data) ---- */

static int read_cwru(int record, reb_signal *sig, double *rpm)
{
    char rel[64], buf[1024], var[32];
    snprintf(rel, sizeof rel, "cwru/%d.mat", record);
    const char *path = test_data_path(buf, sizeof buf, rel);
    if (!path) return 0;
    reb_read_options ro = reb_read_options_default();
    ro.fs_hz = 12000.0;
    snprintf(var, sizeof var, "X%03d_DE_time", record);
    ro.variable = var;
    if (reb_signal_read(sig, path, &ro) != REB_OK) fail_msg("%s: %s", path, reb_last_error());
    snprintf(var, sizeof var, "X%03dRPM", record);
    reb_read_options rr = reb_read_options_default();
    rr.fs_hz = 1.0;
    rr.variable = var;
    reb_signal r;
    if (reb_signal_read(&r, path, &rr) != REB_OK || r.n != 1) fail_msg("%s: %s", path, reb_last_error());
    *rpm = r.x[0];
    reb_signal_free(&r);
    return 1;
}

/* The chain as rebsim analyze runs it on CWRU 130 (outer race) and 105 (inner race): the strongest
 * envelope line and the first fault line at the catalogue frequency within 0.5 % (slip: the
 * measured lines lie about 0.3 % from it), far above the band's median, and the order spectra of
 * the constant-speed markers peak at the fault order within two bins. */
static void test_cwru(void **state)
{
    (void)state;
    const int records[2] = {130, 105};
    const double orders[2] = {BPFO_6205, BPFI_6205};
    for (int c = 0; c < 2; c++) {
        reb_signal sig;
        double rpm = 0.0;
        if (!read_cwru(records[c], &sig, &rpm)) {
            print_message("skipped: cwru/%d.mat not found (set REB_DATA_DIR to the shared data folder)\n", records[c]);
            skip();
        }
        const reb_bearing_entry *b = NULL;
        assert_int_equal(reb_bearing_lookup("6205", &b), REB_OK);
        reb_pipeline_config cfg = reb_pipeline_config_default(sig.fs_hz);
        cfg.fault.has_bearing = 1;
        cfg.fault.bearing = b->geometry;
        cfg.fault.kind = c == 0 ? REB_FAULT_OUTER : REB_FAULT_INNER;
        reb_pipeline_input in;
        reb_pipeline_input_init(&in);
        in.x = sig.x;
        in.n = sig.n;
        in.rpm = rpm;
        reb_pipeline *p = run_ok(&cfg, &in);
        const reb_pipeline_report *R = reb_pipeline_report_get(p);
        const double expect = orders[c] * rpm / 60.0;
        print_message("CWRU %d: fault %.3f Hz, strongest %.3f Hz, line %.3f Hz prominence %.0f, %zu of %zu samples\n",
                      records[c], expect, R->envelope.strongest_hz, R->envelope.lines[0].peak,
                      R->envelope.lines[0].prominence, R->samples_used, R->samples);
        assert_near(R->fault_order, orders[c], 1e-3);
        assert_true(fabs(R->envelope.strongest_hz / expect - 1.0) < 0.005);
        assert_true(fabs(R->envelope.lines[0].peak / expect - 1.0) < 0.005);
        assert_true(R->envelope.lines[0].prominence > 100.0);
        /* a real fault line at constant speed stands above the noise floor, in Hz and in orders */
        print_message("  envelope 1x %.1f x floor (threshold %.2f); order 1x of %s %.1f x floor\n",
                      R->envelope.lines[0].peak_amplitude / R->envelope.lines[0].noise_floor,
                      R->envelope.lines[0].floor_threshold, R->sets[0].label,
                      R->sets[0].fault_orders[0].peak_amplitude / R->sets[0].fault_orders[0].noise_floor);
        assert_true(R->envelope.lines[0].above_floor);
        for (size_t k = 0; k < R->n_sets; k++) assert_true(R->sets[k].fault_orders[0].above_floor);
        assert_true(R->samples - R->samples_used < R->samples / 200); /* at most 0.5 % cut */
        assert_int_equal(R->n_sets, 2);
        for (size_t k = 0; k < R->n_sets; k++) {
            const reb_pipeline_set *S = &R->sets[k];
            assert_true(fabs(S->fault_orders[0].peak - orders[c]) <= 2.0 * S->order_bin + 0.005 * orders[c]);
            assert_true(S->fault_orders[0].sharpness > 0.5);
        }
        reb_pipeline_destroy(p);
        reb_signal_free(&sig);
    }
}

/* ---- callbacks, notes, other sources ---- */

typedef struct {
    char names[64][48];
    size_t n;
    int fail_at;     /* emit returns an error at this table, -1 = never */
    int released;
    double last_fraction;
    int progress_calls;
} cb_state;

static int emit_cb(void *ctx, const reb_results_table *t)
{
    cb_state *s = ctx;
    if (s->n < 64) snprintf(s->names[s->n], sizeof s->names[0], "%s%s%s", t->group ? t->group : "", t->group ? "/" : "", t->name);
    if ((int)s->n++ == s->fail_at) return REB_EIO;
    return REB_OK;
}

static void release_cb(void *ctx, const double *a)
{
    (void)a;
    ((cb_state *)ctx)->released++;
}

static void progress_cb(void *ctx, double f, const char *stage)
{
    cb_state *s = ctx;
    assert_non_null(stage);
    assert_true(f >= s->last_fraction - 1e-12 && f <= 1.0);
    s->last_fraction = f;
    s->progress_calls++;
}

static void test_callbacks(void **state)
{
    (void)state;
    gen g;
    generate(1.0, &g);
    cb_state cs;
    memset(&cs, 0, sizeof cs);
    cs.fail_at = -1;
    reb_pipeline_config cfg = reb_pipeline_config_default(FS);
    cfg.fault.order = 4.88;
    cfg.emit = emit_cb;
    cfg.emit_ctx = &cs;
    cfg.progress = progress_cb;
    cfg.progress_ctx = &cs;
    reb_pipeline_input in = folder_input(&g);
    in.release = release_cb;
    in.release_ctx = &cs;
    reb_pipeline *p = run_ok(&cfg, &in);
    /* the fixed order: marker sets first, then the record's tables, then each set's order tracking */
    const char *const want[] = {"marker_sets/pregenerated/markers", "marker_sets/pregenerated/speed",
                                "marker_sets/shaft/markers", "marker_sets/shaft/speed",
                                "marker_sets/bearing/markers", "marker_sets/bearing/speed",
                                "spectrum", "mask", "envelope", "envelope_spectrum",
                                "marker_sets/pregenerated/order_signal", "marker_sets/pregenerated/order_spectrum",
                                "marker_sets/shaft/order_signal", "marker_sets/shaft/order_spectrum",
                                "marker_sets/bearing/order_signal", "marker_sets/bearing/order_spectrum"};
    assert_int_equal(cs.n, sizeof want / sizeof *want);
    for (size_t i = 0; i < cs.n; i++) assert_string_equal(cs.names[i], want[i]);
    assert_int_equal(cs.released, 2); /* speed_hz (= true_speed_hz, once) and marker_array */
    assert_near(cs.last_fraction, 1.0, 1e-12);
    assert_true(cs.progress_calls >= 5);
    assert_int_equal(reb_pipeline_table_count(p), 0); /* not retained */
    /* the summary: the caller's members first, every key of rebsim analyze */
    char *js = NULL;
    assert_int_equal(reb_pipeline_summary_json(p, "{\"signal\": \"x.wav\"}", &js), REB_OK);
    const char *head = "{\n  \"signal\": \"x.wav\",\n  \"fs_hz\"";
    assert_true(strncmp(js, head, strlen(head)) == 0);
    const char *const keys[] = {"\"samples_used\"", "\"mean_shaft_hz\"", "\"fault_hz\"", "\"sharpness_definition\"",
                                "\"fault_lines\"", "\"prominence\"", "\"correlation_db\"", "\"timing_max_error_s\"",
                                "\"order_bin\"", "\"cycles_used\"", "\"transforms\"", "\"factors\"", "\"notes\""};
    for (size_t i = 0; i < sizeof keys / sizeof *keys; i++)
        if (!strstr(js, keys[i])) fail_msg("summary lacks %s", keys[i]);
    assert_int_equal(js[strlen(js) - 1], '\n');
    reb_free(js);
    assert_int_equal(reb_pipeline_summary_json(p, "[1]", &js), REB_EINVAL);
    assert_null(js);
    /* an emit failure stops the run with its code, and the report is empty */
    memset(&cs, 0, sizeof cs);
    cs.fail_at = 7;
    assert_int_equal(reb_pipeline_run(p, &in), REB_EIO);
    assert_int_equal(cs.n, 8);
    assert_int_equal(reb_pipeline_report_get(p)->n_sets, 0);
    reb_pipeline_destroy(p);
    gen_free(&g);
}

/* Cancellation: cfg.cancel is polled between the stages and before each table; a nonzero answer
 * at any poll stops the run there with REB_ECANCELED (message set, no further poll, no further
 * table, the report and the retained tables empty), and the next run of the same object gives the
 * tables of a fresh object bit for bit. */
static int count_cb(void *ctx, const reb_results_table *t)
{
    (void)t;
    ((test_cancel *)ctx)->tables++;
    return REB_OK;
}

static void test_cancellation(void **state)
{
    (void)state;
    gen g;
    generate(1.0, &g);
    reb_pipeline_input in = folder_input(&g);
    test_cancel cs = {0, 0, 0};
    reb_pipeline_config cfg = reb_pipeline_config_default(FS);
    cfg.fault.order = 4.88;
    cfg.retain = 1;
    assert_null(cfg.cancel); /* the default: never cancelled */
    reb_pipeline *fresh = run_ok(&cfg, &in);
    cfg.emit = count_cb;
    cfg.emit_ctx = &cs;
    cfg.cancel = test_cancel_poll;
    cfg.cancel_user = &cs;
    reb_pipeline *p = run_ok(&cfg, &in);
    const int polls = cs.polls;
    const size_t tables = cs.tables;
    assert_int_equal(tables, reb_pipeline_table_count(fresh));
    /* one poll before each table, and before the marker sets, the record and each order set */
    assert_int_equal(polls, (int)tables + 2 + (int)reb_pipeline_report_get(fresh)->n_sets);
    for (int k = 1; k <= polls; k++) {
        cs = (test_cancel){0, k, 0};
        test_cancel_expect(reb_pipeline_run(p, &in), &cs, k);
        assert_true(cs.tables < tables);
        assert_int_equal(reb_pipeline_report_get(p)->n_sets, 0);
        assert_int_equal(reb_pipeline_table_count(p), 0);
    }
    /* the last poll comes before the last table: all but that one were emitted */
    assert_int_equal(cs.tables, tables - 1);
    cs = (test_cancel){0, 0, 0};
    assert_int_equal(reb_pipeline_run(p, &in), REB_OK);
    assert_int_equal(cs.tables, tables);
    assert_same_tables(p, fresh);
    reb_pipeline_destroy(p);
    reb_pipeline_destroy(fresh);
    gen_free(&g);
}

/* Without speed information: spectrum, mask (given a period) and envelope only, said in notes; a
 * constant speed gives exact shaft and bearing markers; a tacho gives one marker per revolution. */
static void test_sources_and_notes(void **state)
{
    (void)state;
    gen g;
    generate(1.0, &g);
    reb_pipeline_config cfg = reb_pipeline_config_default(FS);
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = g.x;
    in.n = g.n;
    reb_pipeline *p = run_ok(&cfg, &in);
    const reb_pipeline_report *R = reb_pipeline_report_get(p);
    assert_int_equal(R->n_sets, 0);
    assert_true(isnan(R->mean_shaft_hz) && isnan(R->fault_hz));
    int said_order = 0, said_speed = 0;
    for (size_t i = 0; i < R->n_notes; i++) {
        said_order |= strstr(R->notes[i], "fault lines skipped: no fault order") != NULL;
        said_speed |= strstr(R->notes[i], "order tracking skipped: no speed information") != NULL;
    }
    assert_true(said_order && said_speed);
    reb_pipeline_destroy(p);

    /* constant 1000 rpm, order 4.88: markers at k / (order f) */
    cfg.fault.order = 4.88;
    in.rpm = 1000.0;
    p = run_ok(&cfg, &in);
    R = reb_pipeline_report_get(p);
    assert_string_equal(R->mean_shaft_source, "rpm");
    assert_near(R->mean_shaft_hz, 1000.0 / 60.0, 1e-12);
    assert_int_equal(set_of(R, REB_SET_SHAFT)->markers, 16);     /* 16.67 revolutions */
    assert_int_equal(set_of(R, REB_SET_BEARING)->markers, 81);   /* 81.3 fault periods */
    assert_near(set_of(R, REB_SET_SHAFT)->mean_shaft_hz, 1000.0 / 60.0, 1e-9);
    reb_pipeline_destroy(p);

    /* a tacho of one 20 % pulse per revolution at 1000 rpm, 0..5 V: threshold from its range */
    double *tacho = test_calloc_d(g.n);
    for (size_t i = 0; i < g.n; i++) {
        double a = (double)i / FS * 1000.0 / 60.0;
        tacho[i] = a - floor(a) < 0.2 ? 5.0 : 0.0;
    }
    in.rpm = NAN;
    in.tacho = tacho;
    p = run_ok(&cfg, &in);
    R = reb_pipeline_report_get(p);
    assert_int_equal(R->n_sets, 1);
    assert_int_equal(R->sets[0].markers, 16);
    assert_near(R->mean_shaft_hz, 1000.0 / 60.0, 1e-6);
    assert_string_equal(R->mean_shaft_source, "tacho markers");
    reb_pipeline_destroy(p);
    free(tacho);
    gen_free(&g);
}

/* ---- the noise floor (issue 10 item 7): a peak that is not a line is flagged ---- */

/* The reference case's signal replaced by Gaussian noise of the same RMS (seeded): every marker
 * set's fault-order "peak" is then a noise maximum. Over seeds 1-20 the flag must be 0 for most
 * fundamentals (a noise maximum exceeds the threshold with probability 0.01 per band, so at most
 * a few of the 60 may pass) and each such fundamental gets its note; the generated signal's lines
 * are all above the floor (test_reference_case). */
static void test_noise_floor_flag(void **state)
{
    (void)state;
    gen g;
    generate(1.0, &g);
    double rms = 0.0;
    for (size_t i = 0; i < g.n; i++) rms += g.x[i] * g.x[i];
    rms = sqrt(rms / (double)g.n);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    assert_non_null(r);
    size_t above = 0, flagged = 0, noted = 0;
    for (unsigned long seed = 1; seed <= 20; seed++) {
        gsl_rng_set(r, seed);
        for (size_t i = 0; i < g.n; i++) g.x[i] = gsl_ran_gaussian(r, rms);
        reb_pipeline_config cfg = reb_pipeline_config_default(FS);
        cfg.fault.order = 4.88;
        reb_pipeline_input in = folder_input(&g);
        in.pulse = NULL;
        reb_pipeline *p = run_ok(&cfg, &in);
        const reb_pipeline_report *R = reb_pipeline_report_get(p);
        for (size_t k = 0; k < R->n_sets; k++) {
            const reb_pipeline_line *L = &R->sets[k].fault_orders[0];
            assert_true(L->noise_floor > 0.0 && L->floor_threshold > 3.0 && L->floor_threshold < 4.5);
            assert_int_equal(L->above_floor, L->peak_amplitude >= L->floor_threshold * L->noise_floor);
            if (L->above_floor) {
                above++;
                continue;
            }
            flagged++;
            char want[64];
            snprintf(want, sizeof want, "%s markers: no fault line at 1x", R->sets[k].label);
            for (size_t i = 0; i < R->n_notes; i++) noted += strstr(R->notes[i], want) != NULL;
        }
        reb_pipeline_destroy(p);
    }
    gsl_rng_free(r);
    print_message("noise only: %zu of %zu fundamentals flagged, %zu above the floor, %zu noted\n", flagged,
                  above + flagged, above, noted);
    assert_int_equal(above + flagged, 60);
    assert_true(above <= 4);
    assert_int_equal(noted, flagged);
    gen_free(&g);
}

/* ---- invalid fields: each refused, the message opens with the field ---- */

static void expect_config(const reb_pipeline_config *c, const char *field)
{
    reb_pipeline *p = (reb_pipeline *)1;
    assert_int_equal(reb_pipeline_create(&p, c), REB_EINVAL);
    assert_null(p);
    if (strncmp(reb_last_error(), field, strlen(field)) != 0) fail_msg("'%s' does not name %s", reb_last_error(), field);
}

static void expect_input(const reb_pipeline_config *c, const reb_pipeline_input *in, const char *start)
{
    reb_pipeline *p = NULL;
    assert_int_equal(reb_pipeline_create(&p, c), REB_OK);
    assert_int_equal(reb_pipeline_run(p, in), REB_EINVAL);
    if (!strstr(reb_last_error(), start)) fail_msg("'%s' does not say '%s'", reb_last_error(), start);
    reb_pipeline_destroy(p);
}

static void test_invalid(void **state)
{
    (void)state;
    const reb_pipeline_config d = reb_pipeline_config_default(FS);
    reb_pipeline_config c = d;
    c.struct_size = sizeof c - 8;
    expect_config(&c, "config.struct_size:");
    c = d;
    c.fs_hz = 0.0;
    expect_config(&c, "fs_hz:");
    c = d;
    c.mask.n_bands = 1;
    c.mask.bands[0] = (reb_band){-1.0, 5000.0}; /* issue 14 item 9: --bands -1,5000 */
    expect_config(&c, "mask.bands:");
    c.mask.bands[0] = (reb_band){1000.0, 20000.0};
    expect_config(&c, "mask.bands:");
    c = d;
    c.fault.lines.tol_rel = 1e308; /* --tol 1e308 */
    expect_config(&c, "fault.tol_rel:");
    c = d;
    c.envelope.hp_hz = 12500.0;
    expect_config(&c, "envelope.hp_hz:");
    c = d;
    c.envelope.bp_hi_hz = 1000.0;
    expect_config(&c, "envelope.bp_hi_hz:");
    c = d;
    c.order.samples_per_cycle = 331;
    expect_config(&c, "order.samples_per_cycle:");
    c.fft_exact = 1;
    reb_pipeline *p = NULL;
    assert_int_equal(reb_pipeline_create(&p, &c), REB_OK); /* any length with fft_exact */
    reb_pipeline_destroy(p);
    c = d;
    c.spectrum.welch_segment = 997;
    expect_config(&c, "spectrum.welch_segment:");
    c = d;
    c.fault.order = 4.88;
    c.fault.has_bearing = 1;
    expect_config(&c, "fault.order:");
    c = d;
    c.fault.lines.harmonics = 0;
    expect_config(&c, "fault.harmonics:");
    c = d;
    c.threads = 1000;
    expect_config(&c, "threads:");

    double x[64], speed[64];
    for (int i = 0; i < 64; i++) {
        x[i] = sin(0.3 * i);
        speed[i] = 10.0;
    }
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    expect_input(&d, &in, "input.x:"); /* no signal */
    in.x = x;
    in.n = 3;
    expect_input(&d, &in, "input.n:");
    in.n = 64;
    in.struct_size = 8;
    expect_input(&d, &in, "input.struct_size:");
    reb_pipeline_input_init(&in);
    in.x = x;
    in.n = 64;
    in.speed_hz = speed;
    in.rpm = 600.0;
    expect_input(&d, &in, "input.rpm:");
    in.speed_hz = NULL;
    in.rpm = -5.0;
    expect_input(&d, &in, "input.rpm:");
    in.rpm = NAN;
    c = d;
    c.fault.order = 4.88; /* a fault order but no speed information */
    expect_input(&c, &in, "fault.order: a fault order needs speed information");
    in.marker_array = speed; /* markers of unknown order */
    expect_input(&d, &in, "input.marker_order:");
    in.marker_array = NULL;
    x[7] = NAN;
    expect_input(&d, &in, "signal sample 7 is NaN");
}

/* ---- the speed from the vibration (tacholess.h) as a marker source ---- */

/* The reference case with no speed information but the signal itself: the tacholess speed gives
 * the marker sets vibration_shaft and vibration_bearing, within 1 % RMS of the true speed (given as
 * truth only), their envelope order spectra peak at BPFO within one order bin, the mean shaft speed
 * comes from it, its tables are made, and float32 input gives the same numbers. */
static void test_tacholess_source(void **state)
{
    (void)state;
    gen g;
    generate(1.0, &g);
    for (size_t i = 0; i < g.n; i++) g.x[i] = (double)(float)g.x[i];
    reb_pipeline_config cfg = reb_pipeline_config_default(FS);
    cfg.fault.order = 4.88;
    cfg.retain = 1;
    reb_tacholess_config tc = reb_tacholess_config_default(FS, 0, 0.0, 500.0, 1500.0);
    tc.bandwidth_hz = reb_tacholess_config_default(FS, 0, 4.88, 500.0, 1500.0).bandwidth_hz;
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = g.x;
    in.n = g.n;
    in.tacholess = &tc; /* order 0: the fault order */
    in.true_speed_hz = g.speed;
    in.impact_times_s = g.imp_t;
    in.n_impacts = g.n_imp;
    reb_pipeline *p = run_ok(&cfg, &in);
    const reb_pipeline_report *R = reb_pipeline_report_get(p);
    assert_true(R->has_tacholess && R->tacholess_has_error);
    assert_near(R->tacholess_order, 4.88, 0.0);
    printf("tacholess source: RMS %.3f %%, max %.3f %%, mean %.1f rpm; sets %zu\n", R->tacholess_error.rms_pct,
           R->tacholess_error.max_pct, R->tacholess.mean_rpm, R->n_sets);
    assert_true(R->tacholess_error.rms_pct < 1.0);
    assert_int_equal(R->n_sets, 2);
    assert_string_equal(R->mean_shaft_source, "vibration");
    assert_near(R->mean_shaft_hz, R->tacholess.mean_rpm / 60.0, 1e-9 * R->mean_shaft_hz);
    const reb_pipeline_set *sh = set_of(R, REB_SET_VIBRATION_SHAFT), *be = set_of(R, REB_SET_VIBRATION_BEARING);
    assert_string_equal(sh->label, "vibration_shaft");
    assert_int_equal(sh->markers, 16);
    assert_true(be->markers >= 79 && be->markers <= 82);
    for (int k = 0; k < 2; k++) {
        const reb_pipeline_set *S = k ? be : sh;
        assert_true(S->tracked && S->has_speed_error);
        printf("  %s: peak %.4f (bin %.4f), speed RMS error %.3f Hz\n", S->label, S->fault_orders[0].peak,
               S->order_bin, S->speed_rms_error_hz);
        assert_true(fabs(S->fault_orders[0].peak - 4.88) <= S->order_bin);
    }
    assert_true(be->timing_compared > 70); /* bearing-rate markers against the impacts */
    const reb_results_table *ts = reb_pipeline_table_find(p, "tacholess", "speed");
    const reb_results_table *tr = reb_pipeline_table_find(p, "tacholess", "ridge");
    assert_non_null(ts);
    assert_non_null(tr);
    assert_int_equal(ts->n, g.n);
    assert_int_equal(tr->n, R->tacholess.n_frames);
    assert_near(tr->axis_start, R->tacholess.span_lo_s, 1e-12);
    char *js = NULL;
    assert_int_equal(reb_pipeline_summary_json(p, NULL, &js), REB_OK);
    assert_non_null(strstr(js, "\"tacholess\""));
    assert_non_null(strstr(js, "\"vibration_bearing\""));
    reb_free(js);
    float *xf = malloc(g.n * sizeof *xf);
    assert_non_null(xf);
    for (size_t i = 0; i < g.n; i++) xf[i] = (float)g.x[i];
    in.x = NULL;
    in.x_f32 = xf;
    reb_pipeline *p2 = run_ok(&cfg, &in);
    assert_same_tables(p, p2);
    /* no order anywhere: refused, naming the input field */
    in.x = g.x;
    in.x_f32 = NULL;
    cfg.fault.order = NAN;
    expect_input(&cfg, &in, "input.tacholess");
    free(xf);
    reb_pipeline_destroy(p);
    reb_pipeline_destroy(p2);
    gen_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reference_case), cmocka_unit_test(test_fft_lengths),
        cmocka_unit_test(test_threads_and_float), cmocka_unit_test(test_cwru),
        cmocka_unit_test(test_callbacks), cmocka_unit_test(test_sources_and_notes),
        cmocka_unit_test(test_invalid),        cmocka_unit_test(test_tacholess_source),
        cmocka_unit_test(test_noise_floor_flag),
        cmocka_unit_test(test_cancellation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
