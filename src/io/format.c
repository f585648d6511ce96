/* Shortest round-trip formatting of doubles (reb_format_double, io.h).
 *
 * The digits come from the Schubfach method (R. Giulietti, "The Schubfach way to render doubles",
 * 2020-2022), written here from the paper's description: v = c 2^q lies in a rounding interval R
 * (the reals that round to v); with k = floor(log10 of the interval's width), R is scaled to units
 * of 10^k by one 64 x 126-bit multiplication with round-to-odd (exact for the comparisons needed:
 * the paper's proof), where it is between 1 and 10 units wide. So R holds at most one multiple of
 * ten (then that one is the unique shortest decimal) and always one of floor(v), floor(v) + 1 (the
 * closest of which is the shortest and nearest). The powers of ten are the generated table
 * format_table.h (scripts/gen_format_table.py, which also proves the integer logarithms below).
 * The smallest subnormals (fewer than 3 digits at that scale) take an exact slow path.
 *
 * No Debian package offers this in C: libdouble-conversion and libdragonbox are C++, the Ryu
 * packages are Rust sources.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/io_internal.h"

#include "io/format_table.h"

#define REB__C_MIN ((uint64_t)1 << 52) /* the smallest significand of a normal double */
#define REB__Q_MIN (-1074)             /* the binary exponent of the subnormals */
#define REB__MASK63 (((uint64_t)1 << 63) - 1)

/* floor(q log10 2), floor(q log10 2 + log10 3/4), floor(e log2 10): exact over the ranges used
 * (checked by scripts/gen_format_table.py). floor(x / 2^s) for |x| < 2^61 by an unsigned shift of
 * x + 2^62 (a >> of a negative number is implementation-defined in C). */
static int reb__floor_shift(int64_t x, int s)
{
    const uint64_t bias = (uint64_t)1 << 62;
    return (int)((int64_t)(((uint64_t)x + bias) >> s) - (int64_t)(bias >> s));
}
static int reb__flog10pow2(int q) { return reb__floor_shift((int64_t)q * 661971961083, 41); }
static int reb__flog10threequarterspow2(int q)
{
    return reb__floor_shift((int64_t)q * 661971961083 - 274743187321, 41);
}
static int reb__flog2pow10(int e) { return reb__floor_shift((int64_t)e * 913124641741, 38); }

/* High 64 bits of the 128-bit product a b. */
static uint64_t reb__mulhi(uint64_t a, uint64_t b)
{
#if defined(__SIZEOF_INT128__)
    __extension__ typedef unsigned __int128 reb__u128;
    return (uint64_t)(((reb__u128)a * b) >> 64);
#else
    const uint64_t a0 = a & 0xffffffffu, a1 = a >> 32, b0 = b & 0xffffffffu, b1 = b >> 32;
    const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    const uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu);
    return p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
#endif
}

/* floor(cp g / 2^127) with its lowest bit set when the quotient is not an integer (round to odd),
 * g = g1 2^63 + g0 (g0 < 2^63). */
static uint64_t reb__rop(uint64_t g1, uint64_t g0, uint64_t cp)
{
    const uint64_t x1 = reb__mulhi(g0, cp);
    const uint64_t y0 = g1 * cp, y1 = reb__mulhi(g1, cp);
    const uint64_t z = (y0 >> 1) + x1;
    const uint64_t vbp = y1 + (z >> 63);
    return vbp | (((z & REB__MASK63) + REB__MASK63) >> 63);
}

/* The shortest decimal d 10^e in the rounding interval of c 2^q (nearest to it among the shortest,
 * ties to even d); 0 when the fast method does not apply (fewer than 3 digits at its scale). */
static int reb__shortest(uint64_t c, int q, uint64_t *d, int *e)
{
    const uint64_t out = c & 1; /* odd significand: the interval's ends round away, excluded */
    const uint64_t cb = c << 2, cbr = cb + 2;
    uint64_t cbl;
    int k;
    if (c != REB__C_MIN || q == REB__Q_MIN) {
        cbl = cb - 2;
        k = reb__flog10pow2(q);
    } else { /* a power of two: the gap below is half the gap above */
        cbl = cb - 1;
        k = reb__flog10threequarterspow2(q);
    }
    const int h = q + reb__flog2pow10(-k) + 2; /* 1 .. 4 */
    const uint64_t *g = reb__g[-k - REB__G_E_MIN];
    const uint64_t vb = reb__rop(g[0], g[1], cb << h);
    const uint64_t vbl = reb__rop(g[0], g[1], cbl << h);
    const uint64_t vbr = reb__rop(g[0], g[1], cbr << h);
    /* 4 v, 4 (lower end), 4 (upper end) in units of 10^k, with the round-to-odd bit */
    const uint64_t s = vb >> 2;
    if (s < 100) return 0;
    const uint64_t sp10 = 10 * (s / 10), tp10 = sp10 + 10;
    const int upin = vbl + out <= sp10 << 2, wpin = (tp10 << 2) + out <= vbr;
    if (upin != wpin) { /* a multiple of ten: one digit fewer than any other candidate */
        *d = upin ? sp10 : tp10;
        *e = k;
        return 1;
    }
    const uint64_t t = s + 1;
    const int uin = vbl + out <= s << 2, win = (t << 2) + out <= vbr;
    *e = k;
    if (uin != win) {
        *d = uin ? s : t;
        return 1;
    }
    /* both in: the nearer, ties to even */
    const uint64_t mid = (s + t) << 1;
    *d = (vb < mid || (vb == mid && (s & 1) == 0)) ? s : t;
    return 1;
}

/* The slow exact path: the fewest digits P for which printf's correctly rounded %.{P-1}e reads
 * back to v (the nearest P-digit decimal; the interval is symmetric here). Digits and exponent are
 * taken from the text, whatever the locale's decimal point. */
static void reb__shortest_slow(double v, uint64_t *d, int *e)
{
    char b[40];
    for (int p = 1; p <= 17; p++) {
        snprintf(b, sizeof b, "%.*e", p - 1, v);
        if (strtod(b, NULL) != v && p < 17) continue;
        uint64_t m = 0;
        int nd = 0;
        const char *s = b;
        for (; *s && *s != 'e'; s++)
            if (*s >= '0' && *s <= '9') {
                m = m * 10 + (uint64_t)(*s - '0');
                nd++;
            }
        *d = m;
        *e = atoi(s + 1) - (nd - 1);
        return;
    }
}

static const char reb__digits2[] = "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
                                   "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
                                   "8081828384858687888990919293949596979899";

static const uint64_t reb__pow10[20] = {1u,
                                        10u,
                                        100u,
                                        1000u,
                                        10000u,
                                        100000u,
                                        1000000u,
                                        10000000u,
                                        100000000u,
                                        1000000000u,
                                        10000000000u,
                                        100000000000u,
                                        1000000000000u,
                                        10000000000000u,
                                        100000000000000u,
                                        1000000000000000u,
                                        10000000000000000u,
                                        100000000000000000u,
                                        1000000000000000000u,
                                        10000000000000000000u};

/* Number of decimal digits of d > 0. */
static int reb__ndigits(uint64_t d)
{
#if defined(__GNUC__)
    const int bits = 64 - __builtin_clzll(d);
    int n = (bits * 1233) >> 12; /* floor(bits log10 2): n or n + 1 digits */
    return n + (d >= reb__pow10[n]);
#else
    int n = 1;
    while (n < 20 && d >= reb__pow10[n]) n++;
    return n;
#endif
}

/* The digits of d, right to left, ending just before end (two at a time; 32-bit arithmetic for
 * each block of eight). */
static void reb__digits_rtl(char *end, uint64_t d)
{
    while (d >= 100000000u) {
        uint32_t b = (uint32_t)(d % 100000000u);
        d /= 100000000u;
        for (int k = 0; k < 4; k++) {
            end -= 2;
            memcpy(end, reb__digits2 + 2 * (b % 100u), 2);
            b /= 100u;
        }
    }
    uint32_t a = (uint32_t)d;
    while (a >= 100u) {
        end -= 2;
        memcpy(end, reb__digits2 + 2 * (a % 100u), 2);
        a /= 100u;
    }
    if (a >= 10u) {
        end -= 2;
        memcpy(end, reb__digits2 + 2 * a, 2);
    } else
        *--end = (char)('0' + a);
}

size_t reb_format_double(double v, char *buf)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    char *p = buf;
    const int neg = (int)(bits >> 63);
    const uint64_t frac = bits & ((REB__C_MIN)-1);
    const int bexp = (int)((bits >> 52) & 0x7ff);
    if (bexp == 0x7ff) {
        const char *s = frac ? "nan" : neg ? "-inf" : "inf";
        const size_t n = strlen(s);
        memcpy(buf, s, n + 1);
        return n;
    }
    if (neg) *p++ = '-';
    if (bexp == 0 && frac == 0) {
        *p++ = '0';
        *p = '\0';
        return (size_t)(p - buf);
    }
    uint64_t c = bexp ? frac | REB__C_MIN : frac, d;
    int q = bexp ? bexp - 1075 : REB__Q_MIN, e;
    if (!reb__shortest(c, q, &d, &e)) reb__shortest_slow(fabs(v), &d, &e);
    /* d > 0; only a multiple of ten from the first test has zeros to strip: eight, then one at a time */
    while (d % 100000000u == 0) {
        d /= 100000000u;
        e += 8;
    }
    while (d % 10 == 0) {
        d /= 10;
        e++;
    }
    /* the layout: fixed or scientific, whichever is shorter (fixed on a tie) */
    const int n = reb__ndigits(d);
    const int x = e + n - 1; /* scientific exponent: v = d.ddd x 10^x */
    const int ax = x < 0 ? -x : x;
    const int sci_len = n + (n > 1) + 2 + (ax >= 100 ? 3 : 2);
    const int fix_len = x >= n - 1 ? x + 1 : x >= 0 ? n + 1 : n + 1 - x;
    if (fix_len <= sci_len) {
        if (x >= n - 1) { /* integer: digits then zeros */
            reb__digits_rtl(p + n, d);
            memset(p + n, '0', (size_t)(x + 1 - n));
            p += x + 1;
        } else if (x >= 0) { /* point inside the digits: write them one place right, pull the head back */
            reb__digits_rtl(p + n + 1, d);
            for (int i = 0; i <= x; i++) p[i] = p[i + 1];
            p[x + 1] = '.';
            p += n + 1;
        } else { /* 0.000ddd */
            p[0] = '0';
            p[1] = '.';
            memset(p + 2, '0', (size_t)(-x - 1));
            reb__digits_rtl(p + n + 1 - x, d);
            p += n + 1 - x;
        }
    } else {
        reb__digits_rtl(p + n + 1, d); /* d.ddd: digits one place right, the first pulled back */
        p[0] = p[1];
        if (n > 1) {
            p[1] = '.';
            p += n + 1;
        } else
            p += 1;
        *p++ = 'e';
        *p++ = x < 0 ? '-' : '+';
        if (ax >= 100) {
            *p++ = (char)('0' + ax / 100);
            memcpy(p, reb__digits2 + 2 * (ax % 100), 2);
        } else
            memcpy(p, reb__digits2 + 2 * ax, 2);
        p += 2;
    }
    *p = '\0';
    return (size_t)(p - buf);
}

void reb__csv_put(reb__csvbuf *c, double v, char sep)
{
    if (c->used > sizeof c->b - REB_FORMAT_DOUBLE_MAX - 1) reb__csv_flush(c);
    c->used += reb_format_double(v, c->b + c->used);
    c->b[c->used++] = sep;
}

int reb__csv_flush(reb__csvbuf *c)
{
    if (c->used && !c->err && fwrite(c->b, 1, c->used, c->fp) != c->used) c->err = errno ? errno : EIO;
    c->used = 0;
    return c->err;
}
