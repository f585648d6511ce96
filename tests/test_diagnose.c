/* Fault-class evidence: the exact null of the comb statistic against Monte Carlo, the false-alarm
 * rate on healthy model signals (Gaussian noise, and noise with strong shaft harmonics) through the
 * real envelope chain, comb detection with a slip, the leave-the-strongest-out rule, the verdict on
 * hybrid-model signals of every class, and the CWRU records (../shared/data/cwru): 130 and 135 outer
 * race, 105 and 109 inner race, 97 (normal) no fault found, each with the fixed band, the
 * kurtogram's band and pre-whitening + kurtogram; 118 (ball) reported, not asserted.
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

#include "rebsim/bearing.h"
#include "rebsim/diagnose.h"
#include "rebsim/envelope.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/kurtogram.h"
#include "rebsim/prewhiten.h"
#include "rebsim/pulse.h"
#include "rebsim/spectrum.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846
#define SEED 2385u

static reb_bearing_orders orders_6205(void)
{
    const reb_bearing_entry *e;
    reb_bearing_orders o;
    assert_int_equal(reb_bearing_lookup("6205", &e), REB_OK);
    assert_int_equal(reb_bearing_orders_compute(&e->geometry, &o), REB_OK);
    return o;
}

/* Step 5's survival function against 400 000 draws of (sum - max) of m Exp(1), at the 10, 1 and
 * 0.1 % quantiles: within 4 binomial standard deviations; the exponential tail joins the series. */
static void test_null_exact(void **state)
{
    (void)state;
    const size_t draws = 400000, ms[] = {2, 3, 5, 13};
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, SEED);
    double *s = test_calloc_d(draws);
    for (size_t mi = 0; mi < 4; mi++) {
        const size_t m = ms[mi];
        for (size_t i = 0; i < draws; i++) {
            double sum = 0.0, top = 0.0;
            for (size_t j = 0; j < m; j++) {
                double e = gsl_ran_exponential(r, 1.0);
                sum += e;
                top = fmax(top, e);
            }
            s[i] = sum - top;
        }
        const double ts[] = {0.5 * (double)m, (double)m + 2.0, (double)m + 6.0};
        for (int q = 0; q < 3; q++) {
            size_t above = 0;
            for (size_t i = 0; i < draws; i++) above += s[i] > ts[q];
            double emp = (double)above / (double)draws, ex = exp(reb_diag_log_sf(ts[q], m));
            double sd = sqrt(ex * (1.0 - ex) / (double)draws);
            if (fabs(emp - ex) > 4.0 * sd + 1e-12)
                fail_msg("m %zu, T %g: Monte Carlo %.6f, exact %.6f (sd %.2g)", m, ts[q], emp, ex, sd);
        }
        /* the tail formula continues the series at T = 2000 with slope -m / (m - 1) */
        double a = reb_diag_log_sf(1999.5, m), b = reb_diag_log_sf(2000.5, m);
        assert_near(b - a, -(double)m / (double)(m - 1), 1e-3);
    }
    assert_true(reb_diag_log_sf(3.0, 1) == 0.0);
    assert_true(reb_diag_log_sf(-1.0, 5) == 0.0);
    free(s);
    gsl_rng_free(r);
}

/* Rayleigh "envelope spectrum" of noise: bins with amplitude sigma sqrt(-2 ln u). */
static void rayleigh(double *amp, size_t n, gsl_rng *r)
{
    for (size_t k = 0; k < n; k++) amp[k] = gsl_ran_rayleigh(r, 1.0);
}

/* A comb of 5 harmonics at 81.33 Hz (the paper's BPFO 4.88 at 1000 rpm) with a slip of +0.7 %, each
 * line 4 times the median, in Rayleigh noise: detected far above the 1 % threshold, the slip found
 * within its cell (3 bins of the top member: the centre is at most 1.5 bins of it, plus rounding,
 * off); a single line 50 times the median alone scores nothing; a second line brings the evidence
 * back. */
static void test_comb(void **state)
{
    (void)state;
    const size_t n = 12501;
    const double df = 0.5, fr = 1000.0 / 60.0, f1 = 4.88 * fr;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, SEED + 1);
    double *amp = test_calloc_d(n);
    reb_diag_config c = reb_diag_config_default(fr);
    reb_diag *d;
    assert_int_equal(reb_diag_create(&d, n, df, &c), REB_OK);
    reb_diag_comb comb = {f1, 5, 0.0, 0, 0};
    reb_diag_comb_result res;

    rayleigh(amp, n, r);
    for (unsigned h = 1; h <= 5; h++) amp[(size_t)lround(h * f1 * 1.007 / df)] = 4.0 * 1.1774;
    assert_int_equal(reb_diag_comb_score(d, amp, &comb, &res), REB_OK);
    print_message("planted comb: score %.1f, slip %.4f (true 0.007), M %zu, %zu slip cells\n", res.score, res.slip,
                  res.n_members, res.n_slips);
    assert_int_equal(res.n_members, 5);
    assert_true(res.score > 6.0);
    assert_true(fabs(res.slip - 0.007) <= 2.0 * df / (5.0 * f1) + 1e-12);
    for (size_t i = 0; i < res.n_lines; i++) assert_true(res.lines[i].ratio > 3.0);

    rayleigh(amp, n, r);
    amp[(size_t)lround(2.0 * f1 / df)] = 50.0 * 1.1774;
    assert_int_equal(reb_diag_comb_score(d, amp, &comb, &res), REB_OK);
    print_message("one line 50x the floor: score %.2f\n", res.score);
    assert_true(res.score < 1.0);
    amp[(size_t)lround(3.0 * f1 / df)] = 6.0 * 1.1774;
    assert_int_equal(reb_diag_comb_score(d, amp, &comb, &res), REB_OK);
    print_message("  and a second one 6x: score %.2f\n", res.score);
    assert_true(res.score > 3.0);
    reb_diag_destroy(d);
    free(amp);
    gsl_rng_free(r);
}

/* Lines at every shaft harmonic, 100 times the floor, do not feed the cage comb (FTF x 5 = 1.99
 * shaft orders) nor any other: the mask takes them out. */
static void test_shaft_mask(void **state)
{
    (void)state;
    const size_t n = 8001;
    const double df = 0.1, fr = 29.93;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, SEED + 2);
    double *amp = test_calloc_d(n);
    rayleigh(amp, n, r);
    for (double f = fr; f < (double)n * df; f += fr) amp[(size_t)lround(f / df)] = 100.0;
    reb_diag_config c = reb_diag_config_default(fr);
    c.harmonics = 8;
    reb_diag *d;
    assert_int_equal(reb_diag_create(&d, n, df, &c), REB_OK);
    reb_diag_report rep;
    reb_bearing_orders o = orders_6205();
    assert_int_equal(reb_diag_execute(d, amp, &o, &rep), REB_OK);
    for (int k = 0; k < REB_DIAG_NCLASSES; k++)
        print_message("shaft lines only: %s %.2f (M %zu)\n", reb_diag_class_name(k), rep.cls[k].score,
                      rep.cls[k].n_members);
    assert_int_equal(rep.verdict, REB_DIAG_NONE);
    reb_diag_destroy(d);
    free(amp);
    gsl_rng_free(r);
}

/* Envelope spectrum (the library's default chain: 2 kHz high-pass, 500 Hz low-pass) of x. */
static void env_spectrum(const double *x, size_t n, double fs, double hp, double hi, double *amp)
{
    reb_envelope_config ec = reb_envelope_config_default(n, fs);
    ec.hp_hz = hp;
    ec.bp_hi_hz = hi;
    reb_envelope *e;
    if (reb_envelope_create(&e, &ec) != REB_OK) fail_msg("envelope: %s", reb_last_error());
    assert_int_equal(reb_envelope_spectrum(e, x, NULL, amp), REB_OK);
    reb_envelope_destroy(e);
}

/* Healthy model signals through the real chain (envelope, spectrum, four classes of an SKF 6205):
 * 600 records of Gaussian noise and 300 of noise under shaft harmonics 1x..10x at 20 times its RMS
 * (imbalance, misalignment). The nominal false-alarm probability of a verdict is alpha = 1 %; the
 * measured rate must not exceed it beyond 3 binomial standard deviations, and the one-class score
 * must exceed 1 (nominal 10 %) no more often than 10 % (+3 sd). */
static void test_false_alarms(void **state)
{
    (void)state;
    const double fs = 25000.0, fr = 1500.0 / 60.0;
    const size_t n = 25000, nb = reb_spectrum_len(n), n_noise = 600, n_shaft = 300;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, SEED + 3);
    double *x = test_calloc_d(n), *amp = test_calloc_d(nb);
    reb_diag_config c = reb_diag_config_default(fr);
    c.f_max = 400.0;
    reb_diag *d;
    assert_int_equal(reb_diag_create(&d, nb, fs / (double)n, &c), REB_OK);
    reb_bearing_orders o = orders_6205();
    size_t alarms[2] = {0, 0}, above1[2] = {0, 0}, classes_above1[2] = {0, 0};
    for (size_t t = 0; t < n_noise + n_shaft; t++) {
        const int sh = t >= n_noise;
        for (size_t i = 0; i < n; i++) x[i] = gsl_ran_gaussian(r, 1.0);
        if (sh)
            for (int h = 1; h <= 10; h++) {
                double ph = 2.0 * PI * gsl_rng_uniform(r);
                for (size_t i = 0; i < n; i++) x[i] += 20.0 * sqrt(2.0) / h * cos(2.0 * PI * h * fr * (double)i / fs + ph);
            }
        env_spectrum(x, n, fs, 2000.0, 0.0, amp);
        reb_diag_report rep;
        assert_int_equal(reb_diag_execute(d, amp, &o, &rep), REB_OK);
        alarms[sh] += rep.verdict != REB_DIAG_NONE;
        above1[sh] += rep.cls[REB_DIAG_OUTER].score > 1.0;
        for (int k = 0; k < REB_DIAG_NCLASSES; k++) classes_above1[sh] += rep.cls[k].score > 1.0;
    }
    const size_t cnt[2] = {n_noise, n_shaft};
    for (int sh = 0; sh < 2; sh++) {
        double pfa = (double)alarms[sh] / (double)cnt[sh], p1 = (double)above1[sh] / (double)cnt[sh];
        double pc = (double)classes_above1[sh] / (4.0 * (double)cnt[sh]);
        print_message("%s: %zu records, false verdicts %.4f (nominal <= 0.01), outer score > 1: %.4f, any "
                      "class > 1: %.4f per class (nominal <= 0.1)\n", sh ? "noise + shaft harmonics" : "Gaussian noise",
                      cnt[sh], pfa, p1, pc);
        assert_true(pfa <= 0.01 + 3.0 * sqrt(0.01 * 0.99 / (double)cnt[sh]));
        assert_true(p1 <= 0.1 + 3.0 * sqrt(0.1 * 0.9 / (double)cnt[sh]));
    }
    reb_diag_destroy(d);
    free(x);
    free(amp);
    gsl_rng_free(r);
}

/* Hybrid-model signals of every class (SKF 6205 orders, 1500 rpm, built-in SYNTHETIC pulse, noise
 * at 5 dB SNR): outer (impacts at BPFO), inner (BPFI, load-zone modulation at the shaft rate:
 * sidebands), rolling element (2 x BSF, cage modulation at FTF), cage (FTF); and the same noise
 * alone. Each gets its own class, the noise "no fault found". */
static void test_model_classes(void **state)
{
    (void)state;
    const reb_bearing_orders o = orders_6205();
    const double fr = 25.0;
    const struct {
        double order, lz, cage;
        int expect;
    } cases[] = {
        {o.bpfo, 0.0, 0.0, REB_DIAG_OUTER}, {o.bpfi, 0.8, 0.0, REB_DIAG_INNER},
        {o.bsf2, 0.0, 0.8, REB_DIAG_BALL},  {o.ftf, 0.0, 0.0, REB_DIAG_CAGE},
        {o.bpfo, 0.0, 0.0, REB_DIAG_NONE},
    };
    reb_gen_config g = reb_gen_config_default();
    g.duration_s = 4.0;
    g.speed.kind = REB_SPEED_CONSTANT;
    g.speed.shaft_hz = fr;
    g.snr_db = 5.0;
    double *pulse;
    size_t np;
    assert_int_equal(reb_pulse_builtin(g.fs_hz, &pulse, &np), REB_OK);
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        g.impacts.order = cases[i].order;
        g.load_zone_depth = cases[i].lz;
        g.cage_mod_depth = cases[i].cage;
        g.cage_order = o.ftf;
        reb_synth *s;
        assert_int_equal(reb_synth_create(&s, &g, pulse, np), REB_OK);
        const size_t n = reb_synth_length(s), nb = reb_spectrum_len(n);
        double *x = test_calloc_d(n), *amp = test_calloc_d(nb);
        size_t n_imp;
        int rc = reb_synth_run(s, x, NULL, NULL, NULL, 0, &n_imp);
        assert_true(rc == REB_OK || rc == REB_ERANGE);
        if (cases[i].expect == REB_DIAG_NONE) {
            /* the same noise power without the impacts */
            const double sd = sqrt(reb_synth_noise_power(s));
            gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
            gsl_rng_set(r, SEED + 4);
            for (size_t j = 0; j < n; j++) x[j] = gsl_ran_gaussian(r, sd);
            gsl_rng_free(r);
        }
        env_spectrum(x, n, g.fs_hz, 2000.0, 0.0, amp);
        reb_diag_config c = reb_diag_config_default(fr);
        c.f_max = 400.0;
        reb_diag *d;
        assert_int_equal(reb_diag_create(&d, nb, g.fs_hz / (double)n, &c), REB_OK);
        reb_diag_report rep;
        assert_int_equal(reb_diag_execute(d, amp, &o, &rep), REB_OK);
        print_message("model %-5s (order %.4f): outer %.1f inner %.1f ball %.1f cage %.1f, threshold %.2f -> %s\n",
                      reb_diag_class_name(cases[i].expect), cases[i].order, rep.cls[0].score, rep.cls[1].score,
                      rep.cls[2].score, rep.cls[3].score, rep.threshold, reb_diag_class_label(rep.verdict));
        assert_int_equal(rep.verdict, cases[i].expect);
        reb_diag_destroy(d);
        reb_synth_destroy(s);
        free(x);
        free(amp);
    }
    free(pulse);
}

/* ---- CWRU ---- */

typedef struct {
    int record;
    double fs_hz;
    int expect; /* REB_DIAG_* or -2: report only */
} cwru_case;

enum { CH_FIXED = 0, CH_KURTOGRAM, CH_PREWHITEN_KURTOGRAM, CH_COUNT };
static const char *const chain_name[CH_COUNT] = {"fixed 2 kHz high-pass", "kurtogram band", "pre-whitened + kurtogram"};

/* One chain on a record: band selection (kurtogram: bands at least 2 x the 500 Hz envelope low-pass
 * wide and above it), envelope spectrum, the classes up to 0.8 x 500 Hz. */
static int diagnose_chain(const double *x0, size_t n, double fs, double fr, int chain, reb_diag_report *rep,
                          double *lo, double *hi)
{
    double *x = test_calloc_d(n), *amp = test_calloc_d(reb_spectrum_len(n));
    memcpy(x, x0, n * sizeof *x);
    const double lp = 500.0;
    *lo = 2000.0;
    *hi = 0.0;
    if (chain == CH_PREWHITEN_KURTOGRAM) {
        reb_prewhiten *p;
        assert_int_equal(reb_prewhiten_create(&p, n), REB_OK);
        assert_int_equal(reb_prewhiten_execute(p, x, x), REB_OK);
        reb_prewhiten_destroy(p);
    }
    if (chain != CH_FIXED) {
        reb_kurtogram_config kc = reb_kurtogram_config_default(n, fs);
        kc.levels = reb_kurtogram_max_levels(n) < 7 ? reb_kurtogram_max_levels(n) : 7;
        kc.min_bw_hz = 2.0 * lp;
        kc.f_lo_hz = lp;
        kc.f_hi_hz = fs / 2.56;
        reb_kurtogram *k;
        reb_kurtogram_band b;
        assert_int_equal(reb_kurtogram_create(&k, &kc), REB_OK);
        assert_int_equal(reb_kurtogram_execute(k, x, &b), REB_OK);
        reb_kurtogram_destroy(k);
        *lo = b.lo_hz;
        *hi = b.hi_hz < 0.5 * fs - 1e-6 ? b.hi_hz : 0.0;
    }
    env_spectrum(x, n, fs, *lo, *hi, amp);
    reb_diag_config c = reb_diag_config_default(fr);
    c.f_max = 0.8 * lp;
    reb_diag *d;
    assert_int_equal(reb_diag_create(&d, reb_spectrum_len(n), fs / (double)n, &c), REB_OK);
    reb_bearing_orders o = orders_6205();
    assert_int_equal(reb_diag_execute(d, amp, &o, rep), REB_OK);
    reb_diag_destroy(d);
    free(x);
    free(amp);
    return rep->verdict;
}

static void test_cwru(void **state)
{
    (void)state;
    /* channel: the drive-end accelerometer X<n>_DE_time; rpm: X<n>RPM (PROVENANCE.md) */
    static const cwru_case cases[] = {
        {130, 12000.0, REB_DIAG_OUTER}, {135, 48000.0, REB_DIAG_OUTER}, {105, 12000.0, REB_DIAG_INNER},
        {109, 48000.0, REB_DIAG_INNER}, {97, 48000.0, REB_DIAG_NONE},   {118, 12000.0, -2},
    };
    char buf[1024], rel[64], var[32];
    if (!test_data_path(buf, sizeof buf, "cwru/130.mat")) {
        print_message("skipped: cwru/ not found (set REB_DATA_DIR to the shared data folder)\n");
        skip();
    }
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        const cwru_case *cc = &cases[i];
        snprintf(rel, sizeof rel, "cwru/%d.mat", cc->record);
        const char *path = test_data_path(buf, sizeof buf, rel);
        if (!path) fail_msg("%s missing", rel);
        reb_read_options ro = reb_read_options_default();
        ro.fs_hz = cc->fs_hz;
        snprintf(var, sizeof var, "X%03d_DE_time", cc->record);
        ro.variable = var;
        reb_signal sig, rpm;
        if (reb_signal_read(&sig, path, &ro) != REB_OK) fail_msg("%s: %s", path, reb_last_error());
        snprintf(var, sizeof var, "X%03dRPM", cc->record);
        reb_read_options rr = reb_read_options_default();
        rr.fs_hz = 1.0;
        rr.variable = var;
        if (reb_signal_read(&rpm, path, &rr) != REB_OK || rpm.n != 1) fail_msg("%s: %s", var, reb_last_error());
        const double fr = rpm.x[0] / 60.0;
        for (int ch = 0; ch < CH_COUNT; ch++) {
            reb_diag_report rep;
            double lo, hi;
            int v = diagnose_chain(sig.x, sig.n, cc->fs_hz, fr, ch, &rep, &lo, &hi);
            print_message("CWRU %3d (%s, %.0f rpm), %s %.0f..%.0f Hz: outer %.1f inner %.1f ball %.1f cage %.1f "
                          "(threshold %.2f) -> %s\n", cc->record, cc->expect == -2 ? "ball, hard case" :
                          reb_diag_class_label(cc->expect), rpm.x[0], chain_name[ch], lo, hi ? hi : 0.5 * cc->fs_hz,
                          rep.cls[0].score, rep.cls[1].score, rep.cls[2].score, rep.cls[3].score, rep.threshold,
                          reb_diag_class_label(v));
            if (cc->expect != -2 && v != cc->expect)
                fail_msg("CWRU %d with the %s: %s, expected %s", cc->record, chain_name[ch], reb_diag_class_label(v),
                         reb_diag_class_label(cc->expect));
        }
        reb_signal_free(&sig);
        reb_signal_free(&rpm);
    }
}

static void test_errors(void **state)
{
    (void)state;
    reb_diag *d = (reb_diag *)1;
    reb_diag_config c = reb_diag_config_default(10.0);
    assert_int_equal(reb_diag_create(&d, 4, 1.0, &c), REB_EINVAL);
    assert_null(d);
    assert_int_equal(reb_diag_create(&d, 100, 0.0, &c), REB_EINVAL);
    c.shaft_rate = NAN;
    assert_int_equal(reb_diag_create(&d, 100, 1.0, &c), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "shaft rate"));
    c = reb_diag_config_default(10.0);
    c.alpha = 1.0;
    assert_int_equal(reb_diag_create(&d, 100, 1.0, &c), REB_EINVAL);
    c = reb_diag_config_default(10.0);
    c.harmonics = REB_DIAG_MAX_HARMONICS + 1;
    assert_int_equal(reb_diag_create(&d, 100, 1.0, &c), REB_EINVAL);
    c = reb_diag_config_default(10.0);
    c.f_min = 50.0;
    c.f_max = 40.0;
    assert_int_equal(reb_diag_create(&d, 100, 1.0, &c), REB_EINVAL);
    c = reb_diag_config_default(10.0);
    assert_int_equal(reb_diag_create(&d, 100, 1.0, &c), REB_OK);
    double amp[100];
    for (int i = 0; i < 100; i++) amp[i] = 1.0;
    reb_diag_comb comb = {0.0, 3, 0.0, 0, 0};
    reb_diag_comb_result res;
    assert_int_equal(reb_diag_comb_score(d, amp, &comb, &res), REB_EINVAL);
    comb.f1 = 12.0;
    comb.sidebands = 1;
    assert_int_equal(reb_diag_comb_score(d, amp, &comb, &res), REB_EINVAL); /* no spacing */
    comb.sidebands = 0;
    amp[37] = -1.0;
    assert_int_equal(reb_diag_comb_score(d, amp, &comb, &res), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "37"));
    amp[37] = 1.0;
    reb_bearing_orders o = {0.4, 3.5, 5.4, 2.3, NAN};
    reb_diag_report rep;
    assert_int_equal(reb_diag_execute(d, amp, &o, &rep), REB_OK); /* bsf2 is not used */
    o.bpfi = -1.0;
    assert_int_equal(reb_diag_execute(d, amp, &o, &rep), REB_EINVAL);
    reb_diag_destroy(d);
    reb_diag_destroy(NULL);
    assert_string_equal(reb_diag_class_name(REB_DIAG_NONE), "none");
    assert_string_equal(reb_diag_class_label(REB_DIAG_BALL), "rolling element");
    assert_null(reb_diag_class_name(7));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_null_exact),   cmocka_unit_test(test_comb),
        cmocka_unit_test(test_shaft_mask),   cmocka_unit_test(test_false_alarms),
        cmocka_unit_test(test_model_classes), cmocka_unit_test(test_cwru),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
