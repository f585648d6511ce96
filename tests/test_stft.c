/* Short-time Fourier transform: the one-sided scaling of spectrum.h in every frame, Parseval of
 * the PSD scale, frame times and kept bins, scipy.signal.stft / spectrogram as an oracle, errors.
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
#include "rebsim/stft.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846

/* A sine of amplitude 2.385 on bin 37 of a 512-point frame reads 2.385 in every frame, with every
 * window (the coherent gain is corrected), and its neighbours two bins away read ~0 with Hann. */
static void test_sine_on_bin(void **state)
{
    (void)state;
    const double fs = 8192.0, a = 2.385;
    const size_t n = 8192, w = 512;
    double *x = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) x[i] = a * sin(2.0 * PI * 37.0 * fs / (double)w * (double)i / fs + 0.3);
    const reb_window wins[3] = {REB_WINDOW_NONE, REB_WINDOW_HANN, REB_WINDOW_FLATTOP};
    for (int k = 0; k < 3; k++) {
        reb_stft_config c = reb_stft_config_default(fs, n, w);
        c.window = wins[k];
        reb_stft *s = NULL;
        assert_int_equal(reb_stft_create(&s, &c), REB_OK);
        const size_t nf = reb_stft_frames(s), nb = reb_stft_bins(s);
        assert_int_equal(nf, (n - w) / (w / 4) + 1);
        assert_int_equal(nb, w / 2 + 1);
        double *out = test_calloc_d(nf * nb);
        assert_int_equal(reb_stft_execute(s, x, out), REB_OK);
        for (size_t j = 0; j < nf; j++) {
            assert_near(out[j * nb + 37], a, 1e-12 * a);
            if (wins[k] == REB_WINDOW_HANN) assert_true(out[j * nb + 39] < 1e-12 * a);
        }
        free(out);
        reb_stft_destroy(s);
    }
    free(x);
}

/* PSD scale: the sum of a frame's bins times fs / nfft is the mean square of the windowed frame,
 * sum (w x)^2 / sum w^2 (Parseval), for even and odd transform lengths with zero-padding. */
static void test_psd_parseval(void **state)
{
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 7);
    const size_t n = 5000;
    double *x = test_calloc_d(n), *w = test_calloc_d(4096);
    for (size_t i = 0; i < n; i++) x[i] = gsl_ran_gaussian(r, 1.7) + 0.4;
    const size_t lens[2][2] = {{300, 300}, {301, 1031}}; /* window, nfft */
    for (int k = 0; k < 2; k++) {
        reb_stft_config c = reb_stft_config_default(1000.0, n, lens[k][0]);
        c.nfft = lens[k][1];
        c.hop = 97;
        c.scale = REB_STFT_PSD;
        reb_stft *s = NULL;
        assert_int_equal(reb_stft_create(&s, &c), REB_OK);
        const size_t nf = reb_stft_frames(s), nb = reb_stft_bins(s);
        double *out = test_calloc_d(nf * nb);
        assert_int_equal(reb_stft_execute(s, x, out), REB_OK);
        reb_window_fill(REB_WINDOW_HANN, w, c.window_len);
        for (size_t j = 0; j < nf; j += 7) {
            double sum = 0.0, ms = 0.0, w2 = 0.0;
            for (size_t b = 0; b < nb; b++) sum += out[j * nb + b];
            sum *= reb_stft_df_hz(s);
            for (size_t i = 0; i < c.window_len; i++) {
                const double v = w[i] * x[j * c.hop + i];
                ms += v * v;
                w2 += w[i] * w[i];
            }
            assert_near(sum, ms / w2, 1e-10 * ms / w2);
        }
        assert_near(reb_stft_enbw(s), 1.5, 1e-9); /* Hann: n sum w^2 / (sum w)^2 */
        free(out);
        reb_stft_destroy(s);
    }
    gsl_rng_free(r);
    free(x);
    free(w);
}

/* Frame times are the frame centres; a band keeps the bins inside it; frames computed in blocks
 * equal those of one call. */
static void test_frames_and_band(void **state)
{
    (void)state;
    const double fs = 1000.0;
    const size_t n = 3000;
    double *x = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) x[i] = cos(2.0 * PI * 123.0 * (double)i / fs) + 0.01 * (double)(i % 17);
    reb_stft_config c = reb_stft_config_default(fs, n, 250);
    c.hop = 100;
    c.nfft = 500;
    c.f_lo_hz = 100.0;
    c.f_hi_hz = 150.5;
    reb_stft *s = NULL;
    assert_int_equal(reb_stft_create(&s, &c), REB_OK);
    assert_int_equal(reb_stft_frames(s), 28);
    assert_near(reb_stft_time_s(s, 0), 0.125, 1e-15);
    assert_near(reb_stft_time_s(s, 27), 2.825, 1e-12);
    assert_near(reb_stft_dt_s(s), 0.1, 1e-15);
    assert_int_equal(reb_stft_first_bin(s), 50); /* 100 Hz / 2 Hz */
    assert_int_equal(reb_stft_bins(s), 26);      /* 100..150 Hz */
    assert_near(reb_stft_f0_hz(s), 100.0, 1e-12);
    const size_t nf = 28, nb = 26;
    double *all = test_calloc_d(nf * nb), *part = test_calloc_d(nf * nb);
    assert_int_equal(reb_stft_execute(s, x, all), REB_OK);
    assert_int_equal(reb_stft_execute_frames(s, x, 0, 10, part), REB_OK);
    assert_int_equal(reb_stft_execute_frames(s, x, 10, 18, part + 10 * nb), REB_OK);
    assert_memory_equal(all, part, nf * nb * sizeof *all);
    /* the 123 Hz line sits on bin 61.5 of 2 Hz bins: the largest kept bins are 61 and 62 */
    size_t kmax = 0;
    for (size_t b = 1; b < nb; b++)
        if (all[5 * nb + b] > all[5 * nb + kmax]) kmax = b;
    assert_true(kmax + 50 == 61 || kmax + 50 == 62);
    assert_int_equal(reb_stft_execute_frames(s, x, 20, 9, part), REB_EINVAL);
    free(all);
    free(part);
    reb_stft_destroy(s);
    free(x);
}

/* scipy.signal.stft (amplitude: c_k |Zxx|) and scipy.signal.spectrogram (PSD) on the same record. */
static void run_scipy(reb_window win, reb_stft_scale scale, size_t w, size_t hop, size_t nfft, double f_lo,
                      double f_hi)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 11);
    const double fs = 2500.0;
    const size_t n = 7001;
    double *x = test_calloc_d(n);
    for (size_t i = 0; i < n; i++) {
        const double t = (double)i / fs;
        x[i] = 1.3 * sin(2.0 * PI * (50.0 * t + 40.0 * t * t)) + gsl_ran_gaussian(r, 0.3);
    }
    gsl_rng_free(r);
    reb_stft_config c = reb_stft_config_default(fs, n, w);
    c.window = win;
    c.scale = scale;
    c.hop = hop;
    c.nfft = nfft;
    c.f_lo_hz = f_lo;
    c.f_hi_hz = f_hi;
    reb_stft *s = NULL;
    assert_int_equal(reb_stft_create(&s, &c), REB_OK);
    const size_t nf = reb_stft_frames(s), nb = reb_stft_bins(s);
    double *out = test_calloc_d(nf * nb);
    assert_int_equal(reb_stft_execute(s, x, out), REB_OK);
    char *dir = test_mkdtemp("stft");
    assert_non_null(dir);
    char path[4200];
    test_write_f64(dir, "x.f64", x, n);
    test_write_f64(dir, "out.f64", out, nf * nb);
    snprintf(path, sizeof path, "%s/params.json", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    static const char *wn[] = {"none", "hann", "flattop"};
    fprintf(f, "{\"fs_hz\": %.17g, \"window_len\": %zu, \"hop\": %zu, \"nfft\": %zu, \"window\": \"%s\", "
               "\"scale\": \"%s\", \"first_bin\": %zu, \"bins\": %zu, \"frames\": %zu}\n",
            fs, w, hop, nfft, wn[win], scale == REB_STFT_AMPLITUDE ? "amplitude" : "psd", reb_stft_first_bin(s), nb,
            nf);
    fclose(f);
    char arg[4300];
    snprintf(arg, sizeof arg, "'%s'", dir);
    int rc = test_python("stft_check.py", arg);
    test_rmtree(dir);
    free(dir);
    free(out);
    free(x);
    reb_stft_destroy(s);
    if (rc == 77) skip();
    assert_int_equal(rc, 0);
}

static void test_scipy_amplitude(void **state)
{
    (void)state;
    run_scipy(REB_WINDOW_HANN, REB_STFT_AMPLITUDE, 256, 64, 1024, 0.0, 1250.0);
    run_scipy(REB_WINDOW_NONE, REB_STFT_AMPLITUDE, 255, 100, 255, 0.0, 1250.0);
    run_scipy(REB_WINDOW_FLATTOP, REB_STFT_AMPLITUDE, 400, 133, 512, 100.0, 700.0);
}

static void test_scipy_psd(void **state)
{
    (void)state;
    run_scipy(REB_WINDOW_HANN, REB_STFT_PSD, 300, 75, 300, 0.0, 1250.0);
}

static void test_invalid(void **state)
{
    (void)state;
    reb_stft *s = (reb_stft *)1;
    reb_stft_config good = reb_stft_config_default(1000.0, 1000, 100), c;
#define BAD(stmt) assert_config_einval(reb_stft_create, s, c, good, stmt)
    BAD(c.fs_hz = 0.0);
    BAD(c.fs_hz = NAN);
    BAD(c.window_len = 1);
    BAD(c.n = 99);
    BAD(c.hop = 0);
    BAD(c.nfft = 50);
    BAD(c.window = (reb_window)7);
    BAD(c.scale = (reb_stft_scale)3);
    BAD((c.f_lo_hz = 300.0, c.f_hi_hz = 200.0));
    BAD((c.f_lo_hz = 601.0, c.f_hi_hz = 700.0));
    BAD(c.f_lo_hz = NAN);
#undef BAD
    assert_int_equal(reb_stft_create(&s, &good), REB_OK);
    double x[1000] = {0}, out[37 * 51];
    assert_int_equal(reb_stft_frames(s) * reb_stft_bins(s), 37 * 51);
    x[555] = NAN;
    assert_int_equal(reb_stft_execute(s, x, out), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "555"));
    reb_stft_destroy(s);
    reb_stft_destroy(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sine_on_bin),
        cmocka_unit_test(test_psd_parseval),
        cmocka_unit_test(test_frames_and_band),
        cmocka_unit_test(test_scipy_amplitude),
        cmocka_unit_test(test_scipy_psd),
        cmocka_unit_test(test_invalid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
