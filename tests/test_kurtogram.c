/* Fast kurtogram and STFT spectral kurtosis: the estimator's exact values (a tone has K = -1,
 * Gaussian noise K = 0 within its sampling error), the worked case of Antoni 2007 Sec. 5 (an
 * impulse train exciting one resonance, plus a tone and a stationary noise band elsewhere: the
 * chosen band contains the resonance), the generated hybrid signal (the band holds the built-in
 * pulse's dominant resonance), an independent numpy/scipy computation of the same filter bank,
 * selection limits, the grid for images, invalid arguments.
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
#include "rebsim/kurtogram.h"
#include "rebsim/pulse.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846
#define SEED 2385u

static reb_kurtogram *make(size_t n, double fs, unsigned levels)
{
    reb_kurtogram_config c = reb_kurtogram_config_default(n, fs);
    c.levels = levels;
    reb_kurtogram *k = NULL;
    if (reb_kurtogram_create(&k, &c) != REB_OK) fail_msg("create: %s", reb_last_error());
    return k;
}

static void add_noise(double *x, size_t n, double sigma, unsigned long seed)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, seed);
    for (size_t i = 0; i < n; i++) x[i] += gsl_ran_gaussian(r, sigma);
    gsl_rng_free(r);
}

/* A resonance at fr_hz (decay time tau_s) struck at times spaced by period_s with relative jitter,
 * amplitude a: Antoni 2007 Sec. 5's synthetic fault signal. */
static void add_impacts(double *x, size_t n, double fs, double fr_hz, double tau_s, double period_s,
                        double jitter, double a, unsigned long seed)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, seed);
    const size_t len = (size_t)(8.0 * tau_s * fs);
    for (double t = 0.37 * period_s; t < (double)n / fs; t += period_s * (1.0 + jitter * gsl_ran_gaussian(r, 1.0))) {
        size_t i0 = (size_t)ceil(t * fs);
        for (size_t i = i0; i < i0 + len && i < n; i++) {
            double u = (double)i / fs - t;
            x[i] += a * exp(-u / tau_s) * sin(2.0 * PI * fr_hz * u);
        }
    }
    gsl_rng_free(r);
}

static void test_levels_limit(void **state)
{
    (void)state;
    assert_int_equal(reb_kurtogram_max_levels(255), 0);
    assert_int_equal(reb_kurtogram_max_levels(256), 1);
    assert_int_equal(reb_kurtogram_max_levels(480000), 11); /* 10 s at 48 kHz: log2 = 18.87 */
    assert_int_equal(reb_kurtogram_max_levels((size_t)1 << 30), REB_KURTOGRAM_MAX_LEVELS);
}

/* Row layout: levels 0, 1, 1.585, 2, ..., L; bands 2^k or 3 2^j; edges tile [0, fs/2). */
static void test_layout(void **state)
{
    (void)state;
    const size_t n = 1u << 14;
    const double fs = 12000.0;
    reb_kurtogram *k = make(n, fs, 5);
    double *x = test_calloc_d(n);
    add_noise(x, n, 1.0, SEED);
    assert_int_equal(reb_kurtogram_execute(k, x, NULL), REB_OK);
    assert_int_equal(reb_kurtogram_rows(k), 10);
    const double lv[10] = {0, 1, log2(3.0), 2, 1 + log2(3.0), 3, 2 + log2(3.0), 4, 3 + log2(3.0), 5};
    const size_t nb[10] = {1, 2, 3, 4, 6, 8, 12, 16, 24, 32};
    for (size_t r = 0; r < 10; r++) {
        assert_near(reb_kurtogram_row_level(k, r), lv[r], 1e-12);
        assert_int_equal(reb_kurtogram_row_bands(k, r), nb[r]);
        reb_kurtogram_band b;
        for (size_t j = 0; j < nb[r]; j++) {
            assert_int_equal(reb_kurtogram_band_get(k, r, j, &b), REB_OK);
            assert_near(b.bw_hz, fs / 2.0 / (double)nb[r], 1e-9);
            assert_near(b.lo_hz, (double)j * b.bw_hz, 1e-9);
            assert_near(b.fc_hz, b.lo_hz + 0.5 * b.bw_hz, 1e-9);
            assert_near(b.level, log2(fs / b.bw_hz) - 1.0, 1e-9); /* bw = fs 2^-(level+1) */
            assert_true(b.kurtosis == reb_kurtogram_row(k, r)[j]);
        }
        assert_int_equal(reb_kurtogram_band_get(k, r, nb[r], &b), REB_ERANGE);
    }
    /* The results table: one row per band, row order then band order. */
    reb_results_table t;
    reb_results_column tc[REB_KURTOGRAM_TABLE_COLUMNS];
    reb_kurtogram_table(k, &t, tc);
    assert_string_equal(t.name, "kurtogram");
    assert_int_equal(t.n_columns, 7);
    assert_int_equal(t.n, 1 + 2 + 3 + 4 + 6 + 8 + 12 + 16 + 24 + 32);
    assert_string_equal(tc[6].name, "kurtosis");
    for (size_t r = 0, at = 0; r < 10; r++)
        for (size_t j = 0; j < nb[r]; j++, at++) {
            assert_true(tc[0].x[at] == reb_kurtogram_row_level(k, r) && tc[1].x[at] == (double)r);
            assert_true(tc[2].x[at] == (double)j && tc[6].x[at] == reb_kurtogram_row(k, r)[j]);
            assert_near(tc[4].x[at] - tc[3].x[at], fs / 2.0 / (double)nb[r], 1e-9);
        }
    /* The image grid repeats each band over its share of the 3 2^L columns. */
    size_t cols = reb_kurtogram_grid_cols(k);
    assert_int_equal(cols, 96);
    double *g = test_calloc_d(10 * cols);
    reb_kurtogram_grid(k, g);
    for (size_t r = 0; r < 10; r++)
        for (size_t c = 0; c < cols; c++) assert_true(g[r * cols + c] == reb_kurtogram_row(k, r)[c * nb[r] / cols]);
    free(g);
    free(x);
    reb_kurtogram_destroy(k);
}

/* A tone has a complex envelope of constant modulus: K = <p^2>/<p>^2 - 2 = -1 in every band it
 * reaches (filters only scale it). The deepest bands still carry a little of the cascaded filters'
 * start-up beyond the 16 skipped samples, so only levels <= 3 are held to 1e-3. */
static void test_tone(void **state)
{
    (void)state;
    const size_t n = 1u << 15;
    const double fs = 10000.0;
    double *x = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) x[i] = 2.385 * cos(2.0 * PI * 1737.0 * (double)i / fs + 0.4);
    reb_kurtogram *k = make(n, fs, 6);
    reb_kurtogram_band best;
    assert_int_equal(reb_kurtogram_execute(k, x, &best), REB_OK);
    for (size_t r = 0; r < reb_kurtogram_rows(k); r++) {
        if (reb_kurtogram_row_level(k, r) > 3.0 + 1e-9) continue;
        for (size_t j = 0; j < reb_kurtogram_row_bands(k, r); j++) {
            reb_kurtogram_band b;
            reb_kurtogram_band_get(k, r, j, &b);
            if (b.lo_hz <= 1737.0 && 1737.0 < b.hi_hz) assert_near(b.kurtosis, -1.0, 1e-3);
        }
    }
    free(x);
    reb_kurtogram_destroy(k);
}

/* White Gaussian noise: every cell is 0 within its sampling error. For complex Gaussian c, p = |c|^2
 * is exponential and the delta method gives var(K) = 4 / m for m independent samples; a node of m
 * samples occupying half of its complex band holds about m / 2 independent ones, so the std is
 * about 2 sqrt(2 / m), and no cell of the 2L rows may pass 5 of them (chance about 1e-5). */
static void test_noise(void **state)
{
    (void)state;
    const size_t n = 1u << 17;
    const double fs = 20000.0;
    double *x = test_calloc_d(n);
    add_noise(x, n, 0.7, SEED + 1);
    reb_kurtogram *k = make(n, fs, 7);
    assert_int_equal(reb_kurtogram_execute(k, x, NULL), REB_OK);
    double worst = 0.0;
    for (size_t r = 0; r < reb_kurtogram_rows(k); r++) {
        size_t nb = reb_kurtogram_row_bands(k, r);
        double m = (double)n / (double)nb; /* a node of nb bands' row runs at 2 bw: n / nb samples */
        double sd = 2.0 * sqrt(2.0 / m);
        for (size_t j = 0; j < nb; j++) {
            double z = fabs(reb_kurtogram_row(k, r)[j]) / sd;
            if (z > worst) worst = z;
            if (z > 5.0) fail_msg("row %zu band %zu: K = %g, %.1f sd of 0", r, j, reb_kurtogram_row(k, r)[j], z);
        }
    }
    print_message("white noise: largest |K| = %.2f sampling sd\n", worst);
    free(x);
    reb_kurtogram_destroy(k);
}

/* The envelope-spectrum criterion on white noise: 0 within its sampling error (the same estimator
 * on the m/2 exponential bin powers of the squared envelope's spectrum: sd 2 / sqrt(m/2)), 5 sd. */
static void test_envspec_noise(void **state)
{
    (void)state;
    const size_t n = 1u << 16;
    double *x = test_calloc_d(n);
    add_noise(x, n, 1.3, SEED + 13);
    reb_kurtogram_config c = reb_kurtogram_config_default(n, 20000.0);
    c.levels = 6;
    c.criterion = REB_KURTOGRAM_ENVELOPE_SPECTRUM;
    reb_kurtogram *k;
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
    assert_int_equal(reb_kurtogram_execute(k, x, NULL), REB_OK);
    double worst = 0.0;
    for (size_t r = 0; r < reb_kurtogram_rows(k); r++) {
        const double m = (double)n / (double)reb_kurtogram_row_bands(k, r) - 16.0, sd = 2.0 / sqrt(m / 2.0);
        for (size_t j = 0; j < reb_kurtogram_row_bands(k, r); j++) {
            double z = fabs(reb_kurtogram_row(k, r)[j]) / sd;
            worst = fmax(worst, z);
            if (z > 5.0) fail_msg("row %zu band %zu: K_es = %g, %.1f sd of 0", r, j, reb_kurtogram_row(k, r)[j], z);
        }
    }
    print_message("envelope-spectrum criterion on white noise: largest %.2f sampling sd\n", worst);
    reb_kurtogram_destroy(k);
    free(x);
}

/* Antoni 2007 Sec. 5: a resonance at 6300 Hz (decay 1 ms) struck every 12.3 ms with 2 % jitter,
 * buried in white noise; a strong tone at 1000 Hz and a stationary noise band at 2500 Hz far
 * stronger than the impacts. The chosen band contains the resonance and is narrower than the whole
 * band; the tone's and the noise band's cells stay near -1 and 0. */
static void test_worked_case(void **state)
{
    (void)state;
    const size_t n = 1u << 17;
    const double fs = 20000.0;
    double *x = test_calloc_d(n), *band = test_calloc_d(n);
    add_impacts(x, n, fs, 6300.0, 0.001, 0.0123, 0.02, 1.0, SEED + 2);
    double p_imp = 0.0;
    for (size_t i = 0; i < n; i++) p_imp += x[i] * x[i];
    p_imp /= (double)n;
    /* stationary band at 2500 Hz: white noise through a narrow resonance of the same kind */
    add_noise(band, n, 1.0, SEED + 3);
    double y1 = 0, y2 = 0, ms = 0;
    const double rr = exp(-1.0 / (0.001 * fs)), th = 2.0 * PI * 2500.0 / fs;
    for (size_t i = 0; i < n; i++) {
        double y = band[i] + 2.0 * rr * cos(th) * y1 - rr * rr * y2;
        y2 = y1;
        y1 = y;
        band[i] = y;
        ms += y * y;
    }
    const double g_band = sqrt(10.0 * p_imp / (ms / (double)n)); /* 10 dB above the impacts */
    for (size_t i = 0; i < n; i++)
        x[i] += g_band * band[i] + 3.0 * sqrt(p_imp) * cos(2.0 * PI * 1000.0 * (double)i / fs);
    add_noise(x, n, sqrt(p_imp), SEED + 4); /* white noise at 0 dB SNR */
    reb_kurtogram *k = make(n, fs, 7);
    reb_kurtogram_band best;
    assert_int_equal(reb_kurtogram_execute(k, x, &best), REB_OK);
    print_message("worked case: band %.0f..%.0f Hz (level %.2f), K = %.2f\n", best.lo_hz, best.hi_hz,
                  best.level, best.kurtosis);
    assert_true(best.lo_hz <= 6300.0 && 6300.0 < best.hi_hz);
    assert_true(best.level > 0.0);
    assert_true(best.kurtosis > 1.0);
    free(x);
    free(band);
    reb_kurtogram_destroy(k);
}

/* The hybrid signal with the built-in SYNTHETIC pulse, noise at 0 dB SNR: the chosen band holds one
 * of the pulse's dominant resonances (spectral peaks within 10 dB of the strongest: 1.85 and
 * 6.3 kHz), with and without the 1 kHz minimum width that `analyze --band auto` uses. The shaft
 * turns at 100 rpm, so the impacts (BPFO 4.88: every 123 ms) come after the modes have decayed
 * (22 ms at 6.3 kHz, 68 ms at 1.85 kHz). At the paper's 1000 rpm (12.3 ms) the resonances ring
 * almost continuously and the most impulsive band lies beside them, where each impact's onset
 * outweighs the ringing (docs/diagnose.md). */
static void test_generated(void **state)
{
    (void)state;
    reb_gen_config g = reb_gen_config_default();
    g.duration_s = 4.0;
    g.speed.kind = REB_SPEED_CONSTANT;
    g.speed.shaft_hz = 100.0 / 60.0;
    g.snr_db = 0.0;
    double *pulse;
    size_t np;
    assert_int_equal(reb_pulse_builtin(g.fs_hz, &pulse, &np), REB_OK);
    reb_resonance res[8];
    size_t nres = 0;
    assert_int_equal(reb_pulse_resonances(pulse, np, g.fs_hz, 50.0, 10.0, res, 8, &nres), REB_OK);
    assert_true(nres >= 1);
    reb_synth *s;
    assert_int_equal(reb_synth_create(&s, &g, pulse, np), REB_OK);
    size_t n = reb_synth_length(s), n_imp = 0;
    double *x = test_calloc_d(n);
    int rc = reb_synth_run(s, x, NULL, NULL, NULL, 0, &n_imp);
    assert_true(rc == REB_OK || rc == REB_ERANGE); /* ERANGE: impacts not asked for */
    for (int pass = 0; pass < 2; pass++) {
        reb_kurtogram_config c = reb_kurtogram_config_default(n, g.fs_hz);
        c.levels = 6;
        c.min_bw_hz = pass ? 1000.0 : 0.0;
        reb_kurtogram *k;
        assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
        reb_kurtogram_band best;
        assert_int_equal(reb_kurtogram_execute(k, x, &best), REB_OK);
        size_t hit = nres;
        for (size_t j = 0; j < nres; j++)
            if (best.lo_hz <= res[j].freq_hz && res[j].freq_hz < best.hi_hz) hit = j;
        print_message("generated (SYNTHETIC pulse, 100 rpm, min width %.0f Hz): band %.0f..%.0f Hz, "
                      "K = %.2f, holds the resonance at %.0f Hz (%.1f dB)\n", c.min_bw_hz, best.lo_hz,
                      best.hi_hz, best.kurtosis, hit < nres ? res[hit].freq_hz : NAN,
                      hit < nres ? res[hit].level_db : NAN);
        assert_true(hit < nres);
        reb_kurtogram_destroy(k);
    }
    reb_synth_destroy(s);
    free(x);
    free(pulse);
}

/* The paper's 1000 rpm (impacts every 12.3 ms, while the SYNTHETIC pulse's modes ring for 22-68 ms):
 * the resonance bands' envelopes are sawtooths that hardly leave their mean, so Antoni's criterion
 * finds nothing there (printed), while the envelope-spectrum criterion chooses the band of the
 * 6.3 kHz resonance (asserted), with the 1 kHz width, above 500 Hz and below fs / 2.56. */
static void test_generated_paper_speed(void **state)
{
    (void)state;
    reb_gen_config g = reb_gen_config_default();
    g.speed.kind = REB_SPEED_CONSTANT;
    g.snr_db = 0.0;
    double *pulse;
    size_t np, n_imp;
    assert_int_equal(reb_pulse_builtin(g.fs_hz, &pulse, &np), REB_OK);
    reb_synth *s;
    assert_int_equal(reb_synth_create(&s, &g, pulse, np), REB_OK);
    const size_t n = reb_synth_length(s);
    double *x = test_calloc_d(n);
    int rc = reb_synth_run(s, x, NULL, NULL, NULL, 0, &n_imp);
    assert_true(rc == REB_OK || rc == REB_ERANGE);
    for (int crit = 0; crit < 2; crit++) {
        reb_kurtogram_config c = reb_kurtogram_config_default(n, g.fs_hz);
        c.levels = 6;
        c.min_bw_hz = 1000.0;
        c.f_lo_hz = 500.0;
        c.f_hi_hz = g.fs_hz / 2.56;
        c.criterion = crit ? REB_KURTOGRAM_ENVELOPE_SPECTRUM : REB_KURTOGRAM_KURTOSIS;
        reb_kurtogram *k;
        reb_kurtogram_band b;
        assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
        assert_int_equal(reb_kurtogram_execute(k, x, &b), REB_OK);
        print_message("paper speed, 0 dB, %s criterion: %.0f..%.0f Hz, value %.2f\n", crit ? "envelope-spectrum" : "kurtosis",
                      b.lo_hz, b.hi_hz, b.kurtosis);
        if (crit) assert_true(b.lo_hz <= 6300.0 && 6300.0 < b.hi_hz);
        reb_kurtogram_destroy(k);
    }
    reb_synth_destroy(s);
    free(x);
    free(pulse);
}

/* The independent numpy/scipy computation of the same filter bank (tests/support/kurtogram_check.py)
 * on a record with impacts, a tone and noise: every cell within 1e-9, with both criteria. */
static void test_oracle(void **state)
{
    (void)state;
    const size_t n = 1u << 14;
    const double fs = 12000.0;
    const unsigned L = 5;
    double *x = test_calloc_d(n);
    add_impacts(x, n, fs, 3100.0, 0.0015, 0.0097, 0.02, 1.0, SEED + 5);
    for (size_t i = 0; i < n; i++) x[i] += 0.8 * cos(2.0 * PI * 440.0 * (double)i / fs) + 0.25;
    add_noise(x, n, 0.3, SEED + 6);
    char *dir = test_mkdtemp("kurtogram");
    assert_non_null(dir);
    char px[4200], pm[4200], arg[8600];
    snprintf(px, sizeof px, "%s/x.f64", dir);
    snprintf(pm, sizeof pm, "%s/map.f64", dir);
    FILE *f = fopen(px, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(x, sizeof *x, n, f), n);
    fclose(f);
    int rc = 0;
    for (int crit = 0; crit < 2 && rc == 0; crit++) {
        reb_kurtogram_config c = reb_kurtogram_config_default(n, fs);
        c.levels = L;
        c.criterion = crit ? REB_KURTOGRAM_ENVELOPE_SPECTRUM : REB_KURTOGRAM_KURTOSIS;
        reb_kurtogram *k;
        assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
        assert_int_equal(reb_kurtogram_execute(k, x, NULL), REB_OK);
        f = fopen(pm, "wb");
        assert_non_null(f);
        for (size_t r = 0; r < reb_kurtogram_rows(k); r++) {
            size_t nb = reb_kurtogram_row_bands(k, r);
            assert_int_equal(fwrite(reb_kurtogram_row(k, r), sizeof(double), nb, f), nb);
        }
        fclose(f);
        reb_kurtogram_destroy(k);
        snprintf(arg, sizeof arg, "'%s' '%s' %u %s", px, pm, L, crit ? "envelope" : "kurtosis");
        rc = test_python("kurtogram_check.py", arg);
    }
    test_rmtree(dir);
    free(dir);
    free(x);
    if (rc == 77) skip();
    assert_int_equal(rc, 0);
}

/* Selection limits: min_bw_hz and the frequency range restrict the choice; none left -> ENODATA. */
static void test_selection(void **state)
{
    (void)state;
    const size_t n = 1u << 16;
    const double fs = 20000.0;
    double *x = test_calloc_d(n);
    add_impacts(x, n, fs, 6300.0, 0.0005, 0.011, 0.02, 1.0, SEED + 7);
    add_impacts(x, n, fs, 2200.0, 0.0005, 0.017, 0.02, 0.5, SEED + 8);
    add_noise(x, n, 0.05, SEED + 9);
    reb_kurtogram_config c = reb_kurtogram_config_default(n, fs);
    c.levels = 6;
    reb_kurtogram *k;
    reb_kurtogram_band b;
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
    assert_int_equal(reb_kurtogram_execute(k, x, &b), REB_OK);
    const double k_free = b.kurtosis;
    reb_kurtogram_destroy(k);

    c.min_bw_hz = 2000.0;
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
    assert_int_equal(reb_kurtogram_execute(k, x, &b), REB_OK);
    assert_true(b.bw_hz >= 2000.0 - 1e-9 && b.kurtosis <= k_free);
    reb_kurtogram_destroy(k);

    c.min_bw_hz = 0.0;
    c.f_hi_hz = 4000.0; /* the weaker resonance only */
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
    assert_int_equal(reb_kurtogram_execute(k, x, &b), REB_OK);
    assert_true(b.hi_hz <= 4000.0 + 1e-9);
    assert_true(b.lo_hz <= 2200.0 && 2200.0 < b.hi_hz);
    reb_kurtogram_destroy(k);

    c.f_lo_hz = 3000.0;
    c.f_hi_hz = 3100.0; /* narrower than the narrowest band */
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
    assert_int_equal(reb_kurtogram_execute(k, x, &b), REB_ENODATA);
    assert_true(strlen(reb_last_error()) > 0);
    reb_kurtogram_destroy(k);
    free(x);
}

static void test_errors(void **state)
{
    (void)state;
    reb_kurtogram *k = (reb_kurtogram *)1;
    reb_kurtogram_config c = reb_kurtogram_config_default(4096, 1000.0);
    c.levels = 5; /* needs 2^12 = 4096: fine */
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_OK);
    double *x = test_calloc_d(4096);
    x[17] = NAN;
    assert_int_equal(reb_kurtogram_execute(k, x, NULL), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "17"));
    reb_kurtogram_destroy(k);
    free(x);
    c.levels = 6; /* needs 8192 */
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_EINVAL);
    assert_null(k);
    assert_non_null(strstr(reb_last_error(), "at most 5 levels"));
    c.levels = 0;
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_EINVAL);
    c = reb_kurtogram_config_default(4096, NAN);
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_EINVAL);
    c = reb_kurtogram_config_default(4096, 1000.0);
    c.levels = 2;
    c.min_bw_hz = -1.0;
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_EINVAL);
    c.min_bw_hz = 0.0;
    c.f_lo_hz = 300.0;
    c.f_hi_hz = 200.0;
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_EINVAL);
    c.f_lo_hz = c.f_hi_hz = 0.0;
    c.criterion = (reb_kurtogram_criterion)5;
    assert_int_equal(reb_kurtogram_create(&k, &c), REB_EINVAL);
    reb_kurtogram_destroy(NULL);

    reb_sk *s = (reb_sk *)1;
    reb_sk_config sc = reb_sk_config_default(100, 1000.0, 128);
    assert_int_equal(reb_sk_create(&s, &sc), REB_EINVAL); /* record shorter than the window */
    assert_null(s);
    sc = reb_sk_config_default(1000, 1000.0, 2);
    assert_int_equal(reb_sk_create(&s, &sc), REB_EINVAL);
    sc = reb_sk_config_default(1000, 1000.0, 64);
    sc.hop = 65;
    assert_int_equal(reb_sk_create(&s, &sc), REB_EINVAL);
    reb_sk_destroy(NULL);
}

/* STFT spectral kurtosis: Gaussian noise 0 inside (1 at DC and Nyquist, where X is real), a tone -1
 * on its bin, and the impulsive resonance the largest value of the spectrum. */
static void test_sk(void **state)
{
    (void)state;
    const size_t n = 1u << 17, w = 256;
    const double fs = 20000.0;
    double *x = test_calloc_d(n), *sk = test_calloc_d(w / 2 + 1);
    add_noise(x, n, 1.0, SEED + 10);
    reb_sk_config c = reb_sk_config_default(n, fs, w);
    reb_sk *s;
    assert_int_equal(reb_sk_create(&s, &c), REB_OK);
    size_t frames = 0;
    assert_int_equal(reb_sk_execute(s, x, sk, &frames), REB_OK);
    assert_int_equal(frames, 1 + (n - w) / (w / 4));
    /* frames overlap by 75 %: about frames / 2 independent ones; sd of K about 2 / sqrt(frames / 2) */
    const double sd = 2.0 / sqrt((double)frames / 2.0);
    for (size_t j = 2; j + 2 < w / 2 + 1; j++)
        if (fabs(sk[j]) > 5.0 * sd) fail_msg("noise: SK[%zu] = %g (sd %g)", j, sk[j], sd);
    assert_near(sk[0], 1.0, 5.0 * sqrt(2.0) * sd);
    assert_near(sk[w / 2], 1.0, 5.0 * sqrt(2.0) * sd);

    memset(x, 0, n * sizeof *x);
    for (size_t i = 0; i < n; i++) x[i] = cos(2.0 * PI * 40.0 * fs / (double)w * (double)i / fs);
    assert_int_equal(reb_sk_execute(s, x, sk, NULL), REB_OK);
    assert_near(sk[40], -1.0, 1e-9);

    reb_sk_destroy(s);

    /* Impacts 12.3 ms apart: frames must be shorter than that to see them as transients (64
     * samples = 3.2 ms, bins of 312.5 Hz). */
    const size_t w2 = 64;
    c = reb_sk_config_default(n, fs, w2);
    assert_int_equal(reb_sk_create(&s, &c), REB_OK);
    memset(x, 0, n * sizeof *x);
    add_impacts(x, n, fs, 6300.0, 0.001, 0.0123, 0.02, 1.0, SEED + 11);
    add_noise(x, n, 0.1, SEED + 12);
    assert_int_equal(reb_sk_execute(s, x, sk, NULL), REB_OK);
    size_t top = 1;
    for (size_t j = 1; j < w2 / 2; j++)
        if (sk[j] > sk[top]) top = j;
    double f_top = (double)top * fs / (double)w2;
    print_message("STFT SK: largest %.2f at %.0f Hz (resonance 6300 Hz)\n", sk[top], f_top);
    assert_true(fabs(f_top - 6300.0) <= 2.0 * fs / (double)w2); /* the Hann main lobe: +/- 2 bins */
    reb_sk_destroy(s);
    free(x);
    free(sk);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_levels_limit), cmocka_unit_test(test_layout),
        cmocka_unit_test(test_tone),         cmocka_unit_test(test_noise),
        cmocka_unit_test(test_worked_case),  cmocka_unit_test(test_generated),
        cmocka_unit_test(test_oracle),       cmocka_unit_test(test_selection),
        cmocka_unit_test(test_envspec_noise), cmocka_unit_test(test_generated_paper_speed),
        cmocka_unit_test(test_errors),       cmocka_unit_test(test_sk),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
