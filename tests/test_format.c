/* reb_format_double: shortest round-trip formatting of doubles. Exact strings for known cases,
 * then seeded samples across the whole exponent range, every small subnormal, the powers of two
 * and ten and their neighbours, and halfway cases: each must read back (strtod) to the same bits,
 * have no fewer digits possible (the correctly rounded %.{n-1}e does not read back) and be no longer
 * than the shortest "%.Pg" that reads back; and a large sample must give the digits of Python's
 * repr() (the oracle, /usr/bin/python3).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <float.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rebsim/io.h"
#include "support/test_util.h"

#define SEED 20260405u

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
}

static double from_bits(uint64_t b)
{
    double v;
    memcpy(&v, &b, sizeof v);
    return v;
}

static uint64_t to_bits(double v)
{
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}

static void expect(double v, const char *want)
{
    char b[REB_FORMAT_DOUBLE_MAX];
    size_t n = reb_format_double(v, b);
    if (strcmp(b, want) != 0 || n != strlen(want)) fail_msg("%.17g: '%s', expected '%s'", v, b, want);
}

static void test_known(void **state)
{
    (void)state;
    expect(0.0, "0");
    expect(-0.0, "-0");
    expect(NAN, "nan");
    expect(INFINITY, "inf");
    expect(-INFINITY, "-inf");
    expect(1.0, "1");
    expect(-2.5, "-2.5");
    expect(0.1, "0.1");
    expect(0.3, "0.3");
    expect(0.1 + 0.2, "0.30000000000000004");
    expect(2.0 / 3.0, "0.6666666666666666");
    expect(1e23, "1e+23");
    expect(1500.0, "1500");
    expect(150000.0, "150000");
    expect(1500000.0, "1500000"); /* a tie of lengths: fixed */
    expect(15000000.0, "1.5e+07");
    expect(123456.0, "123456");
    expect(0.001, "0.001");
    expect(0.0001, "1e-04");
    expect(0.00012, "0.00012");
    expect(1.2345e-7, "1.2345e-07");
    expect(9007199254740992.0, "9007199254740992");
    expect(4.0e15, "4e+15");
    expect(5e-324, "5e-324");
    expect(1e-323, "1e-323");
    expect(DBL_MAX, "1.7976931348623157e+308");
    expect(DBL_MIN, "2.2250738585072014e-308");
    expect(2.2250738585072009e-308, "2.225073858507201e-308"); /* largest subnormal */
    expect(0.0123, "0.0123");
    expect(25000.0, "25000");
    expect(4.88, "4.88");
}

/* One value: round trip, minimal digit count, no longer than any "%.Pg" that reads back (full:
 * every P, else only P = n - 1 and n). Fails the test with the value's bits. */
static void check(double v, int full)
{
    char b[REB_FORMAT_DOUBLE_MAX], g[40];
    size_t len = reb_format_double(v, b);
    double back = strtod(b, NULL);
    if (to_bits(back) != to_bits(v)) fail_msg("bits %016llx: '%s' reads back as %.17g", (unsigned long long)to_bits(v), b, back);
    /* significant digits: the mantissa without sign, point, leading and trailing zeros */
    char m[REB_FORMAT_DOUBLE_MAX];
    size_t k = 0;
    for (const char *p = b; *p && *p != 'e'; p++)
        if (*p >= '0' && *p <= '9' && (k || *p != '0')) m[k++] = *p;
    while (k && m[k - 1] == '0') k--;
    int nd = (int)k;
    if (v == 0) return;
    if (nd < 1 || nd > 17) fail_msg("bits %016llx: '%s' has %d digits", (unsigned long long)to_bits(v), b, nd);
    if (nd > 1) {
        snprintf(g, sizeof g, "%.*e", nd - 2, v);
        if (strtod(g, NULL) == v)
            fail_msg("bits %016llx: '%s' but %d digits '%s' read back too", (unsigned long long)to_bits(v), b,
                     nd - 1, g);
    }
    for (int prec = full ? 1 : nd; prec <= 17; prec++) {
        snprintf(g, sizeof g, "%.*g", prec, v);
        if (strtod(g, NULL) != v) continue;
        if (strlen(g) < len)
            fail_msg("bits %016llx: '%s' is longer than %%.%dg '%s'", (unsigned long long)to_bits(v), b, prec, g);
        break;
    }
}

static FILE *oracle_file(char *path, size_t len, const char *dir)
{
    snprintf(path, len, "%s/values.txt", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    return f;
}

static void emit(FILE *f, double v)
{
    char b[REB_FORMAT_DOUBLE_MAX];
    reb_format_double(v, b);
    fprintf(f, "%016llx %s\n", (unsigned long long)to_bits(v), b);
}

/* Random bit patterns: uniform over the exponents (subnormals and the extremes included). */
static void test_random(void **state)
{
    (void)state;
    uint64_t s = SEED;
    size_t n = 0;
    for (size_t i = 0; i < 1000000; i++) {
        double v = from_bits(splitmix64(&s));
        if (!isfinite(v)) continue;
        check(v, i < 50000);
        n++;
    }
    /* values of everyday size: uniform in [0, 1), and signals of a few g with 17 digits */
    for (size_t i = 0; i < 500000; i++) {
        double u = (double)(splitmix64(&s) >> 11) * 0x1p-53;
        check(u, i < 20000);
        check(20.0 * u - 10.0, 0);
    }
    printf("seed %u: %zu random doubles round-trip, shortest\n", SEED, n);
}

static void test_special_classes(void **state)
{
    (void)state;
    /* every subnormal with a significand below 2^17, and random ones above */
    for (uint64_t c = 1; c < (1u << 17); c++) check(from_bits(c), c < 4096);
    uint64_t s = SEED + 1;
    for (int i = 0; i < 100000; i++) check(from_bits(splitmix64(&s) & ((1ull << 52) - 1)), 0);
    /* powers of two and their neighbours (the irregular interval below 2^q) */
    for (int q = -1074; q <= 1023; q++) {
        double v = ldexp(1.0, q);
        check(v, 1);
        check(nextafter(v, 0), 1);
        check(nextafter(v, INFINITY), 1);
    }
    /* powers of ten and their neighbours */
    char b[32];
    for (int e = -323; e <= 308; e++) {
        snprintf(b, sizeof b, "1e%d", e);
        double v = strtod(b, NULL);
        /* fixed where it is not longer: 0.001 .. 10000 */
        if (e >= -3 && e <= 4)
            snprintf(b, sizeof b, "%.*f", e < 0 ? -e : 0, v);
        else
            snprintf(b, sizeof b, "1e%+03d", e);
        expect(v, b);
        check(nextafter(v, 0), 1);
        check(nextafter(v, INFINITY), 1);
    }
    /* halfway cases: odd m 5^k 2^(k-1) lies exactly between two k-digit neighbours' scale */
    for (int k = 2; k <= 22; k++) {
        double p5 = pow(5.0, k);
        for (int i = 0; i < 2000; i++) {
            uint64_t lim = (uint64_t)(9007199254740992.0 / p5);
            if (lim < 2) break;
            uint64_t m = (splitmix64(&s) % lim) | 1;
            check(ldexp((double)m * p5, k - 1), 1);
        }
    }
    /* integers up to 2^53 and beyond (exact) */
    for (int i = 0; i < 100000; i++) check((double)(splitmix64(&s) >> (i % 64)), 0);
}

/* A locale with a decimal comma must not change the output. */
static void test_locale(void **state)
{
    (void)state;
    if (!setlocale(LC_NUMERIC, "de_DE.UTF-8") && !setlocale(LC_NUMERIC, "fr_FR.UTF-8")) {
        printf("note: no decimal-comma locale installed; checked in the C locale only\n");
    }
    expect(-2.5, "-2.5");
    expect(1.2345e-7, "1.2345e-07");
    setlocale(LC_NUMERIC, "C");
}

/* The oracle: the digits of Python's repr() for a large seeded sample of every class. */
static void test_python_repr(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("format");
    assert_non_null(dir);
    char path[4096];
    FILE *f = oracle_file(path, sizeof path, dir);
    uint64_t s = SEED + 2;
    for (int i = 0; i < 300000; i++) emit(f, from_bits(splitmix64(&s)));
    for (int i = 0; i < 50000; i++) emit(f, (double)(splitmix64(&s) >> 11) * 0x1p-53);
    for (uint64_t c = 1; c < 5000; c++) emit(f, from_bits(c));
    for (int q = -1074; q <= 1023; q++) {
        emit(f, ldexp(1.0, q));
        emit(f, nextafter(ldexp(1.0, q), 0));
    }
    for (int k = 2; k <= 22; k++)
        for (int i = 0; i < 500; i++) {
            uint64_t lim = (uint64_t)(9007199254740992.0 / pow(5.0, k));
            if (lim < 2) break;
            emit(f, ldexp((double)((splitmix64(&s) % lim) | 1) * pow(5.0, k), k - 1));
        }
    assert_int_equal(fclose(f), 0);
    char arg[4200];
    snprintf(arg, sizeof arg, "'%s'", path);
    int rc = test_python("check_repr.py", arg);
    test_rmtree(dir);
    free(dir);
    if (rc == 77) skip();
    assert_int_equal(rc, 0);
}

/* The committed table of powers of ten is what the generator (which also proves the integer
 * logarithms of format.c over the range) writes now. */
static void test_table_current(void **state)
{
    (void)state;
    const char *src = getenv("REB_SRC");
    if (access("/usr/bin/python3", X_OK) != 0 || !src) {
        printf("%s: /usr/bin/python3 or REB_SRC absent\n", test_oracles_required() ? "FAILED" : "skipped");
        if (test_oracles_required()) fail();
        skip();
    }
    char cmd[8400];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 '%s/scripts/gen_format_table.py' | cmp -s - '%s/src/io/format_table.h'",
             src, src);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_known),          cmocka_unit_test(test_random),
        cmocka_unit_test(test_special_classes), cmocka_unit_test(test_locale),
        cmocka_unit_test(test_python_repr),    cmocka_unit_test(test_table_current),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
