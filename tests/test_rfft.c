/* The analysis chain's real transform engine (src/analysis/rfft.c): forward and inverse against
 * FFTW's own r2c on the same data, on both paths (FFTW plans; four-step for large even lengths),
 * the Hilbert multiply, the one-sided amplitude read-out against reb_spectrum, and the same bits at
 * 1 and 2 threads.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/rfft_internal.h"
#include "rebsim/error.h"
#include "rebsim/spectrum.h"
#include "support/test_util.h"

#define PI 3.14159265358979323846

/* FFTW paths (odd, even, prime; below the four-step size) and four-step lengths: 2^18
 * (M = 256 x 512), 300000 (M = 375 x 400), 2 x 3^4 x 5^3 x 7^2 = 992250 (M = 675 x 735), one
 * with an odd column count, and two whose columns are longer than 4096 points, so gathered into
 * the scratch before FFTW transforms them (M = 67 x 4099 with B = 1, 96 x 4111 with B = 32; prime
 * column lengths). */
static const size_t lengths[] = {2,      7,      1000,   999, 997, 38880, 262144, 300000, 992250, 2 * 81 * 3125,
                                 549266, 789312};

static double *signal_of(size_t n, unsigned seed)
{
    double *x = test_calloc_d(reb__rfft_buflen(n));
    uint64_t s = 0x9E3779B97F4A7C15ull * (seed + 1);
    for (size_t i = 0; i < n; i++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        x[i] = sin(0.0137 * (double)i) + 0.5 * cos(2.385 * (double)i) + (double)(s >> 11) / 9007199254740992.0 - 0.5;
    }
    return x;
}

/* FFTW's out-of-place r2c of the same record: the reference spectrum [n/2 + 1]. */
static fftw_complex *reference(const double *x, size_t n)
{
    double *in = fftw_malloc(n * sizeof *in);
    fftw_complex *out = fftw_malloc((n / 2 + 1) * sizeof *out);
    assert_non_null(in);
    assert_non_null(out);
    fftw_plan p = fftw_plan_dft_r2c_1d((int)n, in, out, FFTW_ESTIMATE);
    memcpy(in, x, n * sizeof *in);
    fftw_execute(p);
    fftw_destroy_plan(p);
    fftw_free(in);
    return out;
}

static void test_forward_inverse(void **state)
{
    (void)state;
    for (size_t li = 0; li < sizeof lengths / sizeof *lengths; li++) {
        const size_t n = lengths[li], nb = n / 2 + 1;
        double *x = signal_of(n, (unsigned)li), *buf = reb__rfft_buf_alloc(n);
        fftw_complex *ref = reference(x, n);
        reb__rfft *t = NULL;
        assert_int_equal(reb__rfft_create(&t, n, 2), REB_OK);
        size_t n1 = 0, n2 = 0;
        assert_int_equal(reb__rfft_fourstep(t, &n1, &n2), n >= 262144);
        if (n == 549266 || n == 789312) assert_true(n2 > 4096); /* the gathered columns */
        memcpy(buf, x, n * sizeof *x);
        reb__rfft_forward(t, buf, 2);
        /* the error of an FFT grows like log n: relative to the largest bin, 1e-13 is some 500 ulp */
        double big = 0.0, err = 0.0;
        for (size_t k = 0; k < nb; k++) big = fmax(big, hypot(ref[k][0], ref[k][1]));
        for (size_t k = 0; k < nb; k++) {
            double re, im;
            reb__rfft_bin(t, buf, k, &re, &im);
            err = fmax(err, hypot(re - ref[k][0], im - ref[k][1]));
        }
        if (!(err <= 1e-13 * big)) fail_msg("n = %zu: forward error %g of %g", n, err, big);
        reb__rfft_inverse(t, buf, 2);
        double e2 = 0.0, xmax = 0.0;
        for (size_t i = 0; i < n; i++) {
            e2 = fmax(e2, fabs(buf[i] / (double)n - x[i]));
            xmax = fmax(xmax, fabs(x[i]));
        }
        if (!(e2 <= 1e-13 * xmax)) fail_msg("n = %zu: round trip error %g", n, e2);
        reb__rfft_destroy(t);
        fftw_free(ref);
        reb__rfft_buf_free(buf);
        free(x);
    }
}

/* The Hilbert multiply: a cosine on a bin becomes the sine (H{cos} = sin), DC and Nyquist vanish. */
static void test_hilbert(void **state)
{
    (void)state;
    for (size_t li = 2; li < sizeof lengths / sizeof *lengths; li++) {
        const size_t n = lengths[li], k0 = n / 5 + 3;
        double *buf = reb__rfft_buf_alloc(n);
        for (size_t i = 0; i < n; i++)
            buf[i] = 0.7 + 2.385 * cos(2.0 * PI * (double)((k0 * i) % n) / (double)n) + (i % 2 ? 0.25 : -0.25);
        reb__rfft *t = NULL;
        assert_int_equal(reb__rfft_create(&t, n, 2), REB_OK);
        reb__rfft_forward(t, buf, 2);
        reb__rfft_hilbert(t, buf, 2);
        reb__rfft_inverse(t, buf, 2);
        double err = 0.0;
        /* exact phases (k0 i mod n), so that the reference is exact to rounding;
         * the alternating +/- 0.25 is the Nyquist line of even n; for odd n it is no pure line */
        for (size_t i = 0; i < n && n % 2 == 0; i++)
            err = fmax(err, fabs(buf[i] / (double)n - 2.385 * sin(2.0 * PI * (double)((k0 * i) % n) / (double)n)));
        if (!(err < 1e-12)) fail_msg("n = %zu: Hilbert error %g", n, err);
        reb__rfft_destroy(t);
        reb__rfft_buf_free(buf);
    }
}

/* The Hilbert transform in one call (reb__rfft_hilbert_transform: on the four-step path the split,
 * the rotation and the inverse split in one pass) gives the bits of the three calls, on every path
 * and at 1 and 2 threads. */
static void test_hilbert_transform_fused(void **state)
{
    (void)state;
    for (size_t li = 0; li < sizeof lengths / sizeof *lengths; li++) {
        const size_t n = lengths[li];
        double *x = signal_of(n, (unsigned)li + 5), *b3 = reb__rfft_buf_alloc(n), *b1 = reb__rfft_buf_alloc(n);
        reb__rfft *t = NULL;
        assert_int_equal(reb__rfft_create(&t, n, 2), REB_OK);
        for (unsigned threads = 1; threads <= 2; threads++) {
            memcpy(b3, x, n * sizeof *x);
            memcpy(b1, x, n * sizeof *x);
            reb__rfft_forward(t, b3, threads);
            reb__rfft_hilbert(t, b3, threads);
            reb__rfft_inverse(t, b3, threads);
            reb__rfft_hilbert_transform(t, b1, threads);
            if (memcmp(b1, b3, n * sizeof *b1) != 0) fail_msg("n = %zu, %u threads: fused Hilbert differs", n, threads);
        }
        reb__rfft_destroy(t);
        reb__rfft_buf_free(b3);
        reb__rfft_buf_free(b1);
        free(x);
    }
}

/* The forward transform taken straight to the amplitudes (the four-step's split and the amplitude
 * read-out in one pass): the same bits as the forward transform and reb__rfft_amplitude, on one and
 * two threads, every length (four-step and FFTW paths). */
static void test_forward_amplitude_fused(void **state)
{
    (void)state;
    for (size_t li = 0; li < sizeof lengths / sizeof *lengths; li++) {
        const size_t n = lengths[li], nb = n / 2 + 1;
        double *x = signal_of(n, (unsigned)li + 11), *buf = reb__rfft_buf_alloc(n), *a2 = test_calloc_d(nb),
               *a1 = test_calloc_d(nb);
        reb__rfft *t = NULL;
        assert_int_equal(reb__rfft_create(&t, n, 2), REB_OK);
        for (unsigned threads = 1; threads <= 2; threads++) {
            memcpy(buf, x, n * sizeof *x);
            reb__rfft_forward(t, buf, threads);
            reb__rfft_amplitude(t, buf, 0.37 * (double)n, a2, threads);
            memcpy(buf, x, n * sizeof *x);
            reb__rfft_forward_amplitude(t, buf, 0.37 * (double)n, a1, threads);
            if (memcmp(a1, a2, nb * sizeof *a1) != 0) fail_msg("n = %zu, %u threads: fused amplitudes differ", n, threads);
        }
        reb__rfft_destroy(t);
        reb__rfft_buf_free(buf);
        free(a1);
        free(a2);
        free(x);
    }
}

/* Amplitudes in natural order, as reb_spectrum computes them (same scaling, to rounding). */
static void test_amplitude(void **state)
{
    (void)state;
    for (size_t li = 0; li < sizeof lengths / sizeof *lengths; li++) {
        const size_t n = lengths[li], nb = n / 2 + 1;
        double *x = signal_of(n, 7), *buf = reb__rfft_buf_alloc(n), *a = test_calloc_d(nb), *r = test_calloc_d(nb);
        reb__rfft *t = NULL;
        assert_int_equal(reb__rfft_create(&t, n, 1), REB_OK);
        memcpy(buf, x, n * sizeof *x);
        reb__rfft_forward(t, buf, 1);
        reb__rfft_amplitude(t, buf, (double)n, a, 1);
        assert_int_equal(reb_spectrum_amplitude(x, n, REB_WINDOW_NONE, r), REB_OK);
        double big = 0.0, err = 0.0;
        for (size_t k = 0; k < nb; k++) {
            big = fmax(big, r[k]);
            err = fmax(err, fabs(a[k] - r[k]));
        }
        if (!(err <= 1e-13 * big)) fail_msg("n = %zu: amplitude error %g of %g", n, err, big);
        reb__rfft_destroy(t);
        reb__rfft_buf_free(buf);
        free(x);
        free(a);
        free(r);
    }
}

/* The decomposition depends on n only: 1 and 2 threads give the same bits. */
/* The four-step's two column paths, gathered into the scratch and transformed in place, give the
 * same bits (forward, Hilbert, inverse, fused amplitudes), at every four-step length of the list:
 * which one a length takes is only a matter of speed. */
static void test_column_paths_bit_identical(void **state)
{
    (void)state;
    for (size_t li = 0; li < sizeof lengths / sizeof *lengths; li++) {
        const size_t n = lengths[li], nb = n / 2 + 1;
        reb__rfft *tg = NULL, *ts = NULL;
        assert_int_equal(reb__rfft_create_path(&tg, n, 2, 1), REB_OK);
        assert_int_equal(reb__rfft_create_path(&ts, n, 2, 0), REB_OK);
        if (!reb__rfft_fourstep(tg, NULL, NULL)) {
            reb__rfft_destroy(tg);
            reb__rfft_destroy(ts);
            continue;
        }
        double *x = signal_of(n, (unsigned)li + 17), *bg = reb__rfft_buf_alloc(n), *bs = reb__rfft_buf_alloc(n);
        double *ag = test_calloc_d(nb), *as = test_calloc_d(nb);
        memcpy(bg, x, n * sizeof *x);
        memcpy(bs, x, n * sizeof *x);
        reb__rfft_forward(tg, bg, 2);
        reb__rfft_forward(ts, bs, 2);
        if (memcmp(bg, bs, reb__rfft_buflen(n) * sizeof *bg) != 0) fail_msg("n = %zu: forward paths differ", n);
        reb__rfft_inverse(tg, bg, 2);
        reb__rfft_inverse(ts, bs, 2);
        if (memcmp(bg, bs, n * sizeof *bg) != 0) fail_msg("n = %zu: inverse paths differ", n);
        reb__rfft_hilbert_transform(tg, bg, 2);
        reb__rfft_hilbert_transform(ts, bs, 2);
        if (memcmp(bg, bs, n * sizeof *bg) != 0) fail_msg("n = %zu: Hilbert paths differ", n);
        reb__rfft_forward_amplitude(tg, bg, 1.0, ag, 2);
        reb__rfft_forward_amplitude(ts, bs, 1.0, as, 2);
        if (memcmp(ag, as, nb * sizeof *ag) != 0) fail_msg("n = %zu: amplitude paths differ", n);
        reb__rfft_destroy(tg);
        reb__rfft_destroy(ts);
        reb__rfft_buf_free(bg);
        reb__rfft_buf_free(bs);
        free(ag);
        free(as);
        free(x);
    }
}

static void test_threads_bit_identical(void **state)
{
    (void)state;
    const size_t n = 992250, nb = n / 2 + 1;
    double *x = signal_of(n, 3), *b1 = reb__rfft_buf_alloc(n), *b2 = reb__rfft_buf_alloc(n);
    double *a1 = test_calloc_d(nb), *a2 = test_calloc_d(nb);
    reb__rfft *t = NULL;
    assert_int_equal(reb__rfft_create(&t, n, 2), REB_OK);
    memcpy(b1, x, n * sizeof *x);
    memcpy(b2, x, n * sizeof *x);
    reb__rfft_forward(t, b1, 1);
    reb__rfft_forward(t, b2, 2);
    assert_memory_equal(b1, b2, reb__rfft_buflen(n) * sizeof *b1);
    reb__rfft_amplitude(t, b1, 1.0, a1, 1);
    reb__rfft_amplitude(t, b2, 1.0, a2, 2);
    assert_memory_equal(a1, a2, nb * sizeof *a1);
    reb__rfft_hilbert(t, b1, 1);
    reb__rfft_hilbert(t, b2, 2);
    reb__rfft_inverse(t, b1, 1);
    reb__rfft_inverse(t, b2, 2);
    assert_memory_equal(b1, b2, n * sizeof *b1);
    reb__rfft_destroy(t);
    reb__rfft_buf_free(b1);
    reb__rfft_buf_free(b2);
    free(x);
    free(a1);
    free(a2);
}

static void test_invalid(void **state)
{
    (void)state;
    reb__rfft *t = (reb__rfft *)1;
    assert_int_equal(reb__rfft_create(&t, 1, 1), REB_EINVAL);
    assert_null(t);
    assert_true(reb_last_error()[0] != '\0');
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_forward_inverse),
        cmocka_unit_test(test_hilbert),
        cmocka_unit_test(test_hilbert_transform_fused),
        cmocka_unit_test(test_forward_amplitude_fused),
        cmocka_unit_test(test_amplitude),
        cmocka_unit_test(test_column_paths_bit_identical),
        cmocka_unit_test(test_threads_bit_identical),
        cmocka_unit_test(test_invalid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
