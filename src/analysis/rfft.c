/* Real transforms of the analysis chain: four-step on FFTW sub-transforms, or FFTW r2c / c2r.
 * Design and conventions: src/analysis/rfft_internal.h.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "analysis/rfft_internal.h"

#include <assert.h>
#include <fftw3.h>
#include <limits.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/bigmem.h"
#include "core/error_internal.h"
#include "core/fftw_lock.h"
#include "core/parallel.h"
#include "rebsim/error.h"

/* Below this length one FFTW plan pair is cheap (milliseconds, < 1 MB) and used as it is. */
#define REB__FOURSTEP_MIN ((size_t)1 << 18)
/* Columns longer than this are gathered into a scratch per worker before FFTW transforms them
 * (reb__rfft.gather); shorter ones FFTW transforms where they lie. */
#define REB__STRIDED_MAX_N2 ((size_t)4096)
/* Rows of at most this many points take the forward split straight to the amplitudes
 * (reb__rfft_forward_amplitude); longer ones store the spectrum and read it out in tiles. */
#define REB__FUSED_AMP_MAX_N1 ((size_t)4096)
/* Rows per parallel item, and the tile of the transposed amplitude read-out. */
#define REB__ROWS_PER_ITEM 16
#define REB__TILE 64

struct reb__rfft {
    size_t n, M;            /* real length; M = n / 2 complex points (four-step) */
    int fourstep;
    fftw_plan r2c, c2r;     /* FFTW path: in place on a (n + 2)-double buffer */
    size_t N1, N2, B;       /* four-step: M = N1 x N2; B columns per block (divides N1) */
    int gather;             /* columns gathered (N2 > REB__STRIDED_MAX_N2), else transformed in place */
    fftw_plan colf, colb;   /* length N2, B columns: in place in the record (stride N1, distance 1),
                               or gathered, interleaved in a scratch (stride B, distance 1) */
    fftw_plan rowf, rowb;   /* length N1, one contiguous row */
    unsigned shift;         /* twiddle tables of W = exp(-2 pi j e / n), e < n: hi[e >> shift] lo[e & mask] */
    size_t mask;
    double *tw_hi, *tw_lo;  /* complex */
    unsigned workers;
    fftw_complex **scratch; /* gather: [workers] B x N2 each, else NULL */
};

size_t reb__rfft_buflen(size_t n) { return 2 * (n / 2 + 1); }

double *reb__rfft_buf_alloc(size_t n)
{
    size_t len = reb__rfft_buflen(n);
    if (len > SIZE_MAX / sizeof(double)) {
        reb__error(REB_ENOMEM, "transform buffer of %zu samples overflows", n);
        return NULL;
    }
    /* 2 MiB aligned (FFTW wants 16 or 32 bytes), huge pages, populated at once (bigmem.h) */
    double *b = reb__big_alloc(len * sizeof *b);
    if (!b) reb__error(REB_ENOMEM, "out of memory (transform buffer of %zu samples, %zu MB)", n, (len * 8) >> 20);
    return b;
}

void reb__rfft_buf_free(double *b) { reb__big_free(b); }

/* exp(-2 pi j m / n) for 0 <= m < n, accurate to about 1 ulp: the angle is reduced to the first
 * octant in integers (8 m against n), where sin and cos are evaluated; symmetries give the rest. */
static void reb__cexp_minus(size_t m, size_t n, double *re, double *im)
{
    /* work in units of n / 8: compare 8 m with multiples of n without rounding */
    unsigned long long a = 8ull * (unsigned long long)m, N = (unsigned long long)n;
    unsigned oct = 0;
    if (a > 4 * N) { a = 8 * N - a; oct |= 4; }     /* theta -> 2 pi - theta: s -> -s */
    if (a > 2 * N) { a = a - 2 * N; oct |= 2; }     /* theta -> theta - pi/2 */
    if (a > N) { a = 2 * N - a; oct |= 1; }         /* theta -> pi/2 - theta: swap */
    double th = (2.0 * REB__PI / 8.0) * (double)a / (double)N;
    double c = cos(th), s = sin(th), t;
    if (oct & 1) { t = c; c = s; s = t; }
    if (oct & 2) { t = c; c = -s; s = t; }
    if (oct & 4) s = -s;
    *re = c;   /* exp(+j theta) = c + j s, the conjugate is asked for */
    *im = -s;
}

static inline void reb__tw(const reb__rfft *t, size_t e, double *re, double *im)
{
    const double *h = t->tw_hi + 2 * (e >> t->shift), *l = t->tw_lo + 2 * (e & t->mask);
    *re = h[0] * l[0] - h[1] * l[1];
    *im = h[0] * l[1] + h[1] * l[0];
}

/* The factor of m nearest sqrt(m) from below, and B: the largest divisor of N1 not above 32. */
static size_t reb__factor(size_t m)
{
    size_t best = 1;
    for (size_t d = 1; d <= m / d; d++)
        if (m % d == 0) best = d;
    return best;
}

void reb__rfft_destroy(reb__rfft *t)
{
    if (!t) return;
    reb__fftw_lock();
    fftw_plan *p[6] = {&t->r2c, &t->c2r, &t->colf, &t->colb, &t->rowf, &t->rowb};
    for (int i = 0; i < 6; i++)
        if (*p[i]) fftw_destroy_plan(*p[i]);
    reb__fftw_unlock();
    if (t->scratch)
        for (unsigned w = 0; w < t->workers; w++) fftw_free(t->scratch[w]);
    free(t->scratch);
    free(t->tw_hi);
    free(t->tw_lo);
    free(t);
}

int reb__rfft_create(reb__rfft **out, size_t n, unsigned threads) { return reb__rfft_create_path(out, n, threads, -1); }

int reb__rfft_create_path(reb__rfft **out, size_t n, unsigned threads, int gather)
{
    assert(out);
    *out = NULL;
    if (n < 2) return reb__error(REB_EINVAL, "transform length %zu must be >= 2", n);
    reb__rfft *t = calloc(1, sizeof *t);
    if (!t) return reb__error(REB_ENOMEM, "out of memory (transform plan)");
    t->n = n;
    t->workers = threads ? threads : 1;
    int rc = REB_ENOMEM;
    size_t M = n / 2, N1 = n % 2 == 0 && n >= REB__FOURSTEP_MIN ? reb__factor(M) : 1;
    /* balanced enough that both sub-transforms stay short (else one FFTW plan of n) */
    if (N1 >= 64 && M / N1 <= 64 * N1 && M <= (size_t)INT_MAX) {
        t->fourstep = 1;
        t->M = M;
        t->N1 = N1;
        t->N2 = M / N1;
        t->B = 1;
        for (size_t b = 32; b >= 1; b--)
            if (N1 % b == 0) {
                t->B = b;
                break;
            }
        unsigned s = 0;
        while (((size_t)1 << (2 * s)) < n) s++; /* L = 2^s >= sqrt(n) */
        t->shift = s;
        t->mask = ((size_t)1 << s) - 1;
        size_t nhi = (n >> s) + 1, nlo = (size_t)1 << s;
        t->tw_hi = reb__malloc_array(2 * nhi, sizeof *t->tw_hi);
        t->tw_lo = reb__malloc_array(2 * nlo, sizeof *t->tw_lo);
        if (!t->tw_hi || !t->tw_lo) goto fail;
        for (size_t a = 0; a < nhi; a++) reb__cexp_minus((a << s) % n, n, &t->tw_hi[2 * a], &t->tw_hi[2 * a + 1]);
        for (size_t b = 0; b < nlo; b++) reb__cexp_minus(b % n, n, &t->tw_lo[2 * b], &t->tw_lo[2 * b + 1]);
        int n2 = (int)t->N2, n1 = (int)t->N1, B = (int)t->B;
        /* The columns: B at a time where they lie, FFTW buffering the strided transforms itself (one
         * copy in and out: measured 1.6-2x faster than gathering them into an interleaved scratch
         * first, at 2.2-23.6 M points); but columns of more than REB__STRIDED_MAX_N2 points
         * (records of about 40 min and more at 25 kHz) are gathered, as FFTW's buffered strided
         * transforms then run 1.5-3x slower (N2 = 5000 .. 8748: B columns of a row are no longer
         * in cache when FFTW's next batch of them comes). The same bits either way. */
        t->gather = gather < 0 ? t->N2 > REB__STRIDED_MAX_N2 : gather;
        if (t->gather) {
            if (!(t->scratch = calloc(t->workers, sizeof *t->scratch))) goto fail;
            for (unsigned w = 0; w < t->workers; w++)
                if (!(t->scratch[w] = fftw_malloc(t->B * t->N2 * sizeof(fftw_complex)))) goto fail;
        }
        /* planning only (FFTW_ESTIMATE touches no array): never written, so never faulted in */
        fftw_complex *rec = fftw_malloc(M * sizeof *rec);
        if (!rec) goto fail;
        fftw_complex *cp = t->gather ? t->scratch[0] : rec;
        const int cs = t->gather ? B : n1;
        reb__fftw_lock();
        t->colf = fftw_plan_many_dft(1, &n2, B, cp, NULL, cs, 1, cp, NULL, cs, 1, FFTW_FORWARD, FFTW_ESTIMATE);
        t->colb = fftw_plan_many_dft(1, &n2, B, cp, NULL, cs, 1, cp, NULL, cs, 1, FFTW_BACKWARD, FFTW_ESTIMATE);
        t->rowf = fftw_plan_dft_1d(n1, rec, rec, FFTW_FORWARD, FFTW_ESTIMATE);
        t->rowb = fftw_plan_dft_1d(n1, rec, rec, FFTW_BACKWARD, FFTW_ESTIMATE);
        reb__fftw_unlock();
        fftw_free(rec);
        if (!t->colf || !t->colb || !t->rowf || !t->rowb) {
            rc = reb__error(REB_EINTERNAL, "FFTW could not plan the sub-transforms %zu x %zu of %zu samples", t->N1,
                            t->N2, n);
            goto fail;
        }
    } else {
        if (n > (size_t)INT_MAX) {
            rc = reb__error(REB_EINVAL, "transform length %zu exceeds %d", n, INT_MAX);
            goto fail;
        }
        /* FFTW_ESTIMATE does not touch the arrays: plan on a buffer that is never used, execute on
         * the caller's (the same alignment for FFTW's SIMD: both 16-byte aligned or more). */
        double *tmp = fftw_malloc(reb__rfft_buflen(n) * sizeof *tmp);
        if (!tmp) goto fail;
        reb__fftw_lock();
        t->r2c = fftw_plan_dft_r2c_1d((int)n, tmp, (fftw_complex *)tmp, FFTW_ESTIMATE);
        t->c2r = fftw_plan_dft_c2r_1d((int)n, (fftw_complex *)tmp, tmp, FFTW_ESTIMATE);
        reb__fftw_unlock();
        fftw_free(tmp);
        if (!t->r2c || !t->c2r) {
            rc = reb__error(REB_EINTERNAL, "FFTW could not plan a real transform of %zu samples", n);
            goto fail;
        }
    }
    *out = t;
    return REB_OK;
fail:
    if (rc == REB_ENOMEM) reb__error(REB_ENOMEM, "out of memory (transform plan of %zu samples)", n);
    reb__rfft_destroy(t);
    return rc;
}

size_t reb__rfft_n(const reb__rfft *t) { return t->n; }

int reb__rfft_fourstep(const reb__rfft *t, size_t *n1, size_t *n2)
{
    if (n1) *n1 = t->N1;
    if (n2) *n2 = t->N2;
    return t->fourstep;
}

/* ---- four-step complex DFT of M = N1 x N2 points, in place ---- */

typedef struct {
    reb__rfft *t;
    fftw_complex *D;
    int inverse;
} reb__fs_job;

/* Columns c0 .. c0 + B - 1 transformed along n2: in place (FFTW buffers them), or gathered into
 * the worker's scratch (interleaved), transformed there and scattered back. */
static int reb__fs_columns(void *ctx, size_t item, unsigned worker)
{
    const reb__fs_job *j = ctx;
    const reb__rfft *t = j->t;
    const fftw_plan plan = j->inverse ? t->colb : t->colf;
    fftw_complex *D = j->D + item * t->B;
    if (!t->gather) {
        fftw_execute_dft(plan, D, D);
        return REB_OK;
    }
    const size_t N1 = t->N1, N2 = t->N2, B = t->B;
    fftw_complex *S = t->scratch[worker];
    for (size_t r = 0; r < N2; r++) memcpy(S + B * r, D + N1 * r, B * sizeof *S);
    fftw_execute_dft(plan, S, S);
    for (size_t r = 0; r < N2; r++) memcpy(D + N1 * r, S + B * r, B * sizeof *S);
    return REB_OK;
}

/* Row r (k2 = r) times the twiddles W_M^(n1 r), n1 = 0 .. N1 - 1 (conjugate for the inverse):
 * applied before the forward row transform and after the inverse one, while the row is in cache.
 * The twiddles of a run of columns first (table look-ups), then the products in a loop the
 * compiler vectorises. */
static void reb__fs_twiddle(const reb__rfft *t, fftw_complex *row, size_t r, int inverse)
{
    enum { RUN = 64 };
    const size_t N1 = t->N1, M = t->M;
    const double sg = inverse ? -1.0 : 1.0;
    double wr[RUN], wi[RUN];
    size_t e = 0; /* n1 r mod M */
    for (size_t c0 = 0; c0 < N1; c0 += RUN) {
        const size_t len = N1 - c0 < RUN ? N1 - c0 : RUN;
        for (size_t c = 0; c < len; c++) {
            reb__tw(t, 2 * e, &wr[c], &wi[c]); /* W_M^e = W_n^(2e) */
            wi[c] *= sg;
            e += r;
            if (e >= M) e -= M;
        }
        double *z = row[c0];
        for (size_t c = 0; c < len; c++) {
            const double zr = z[2 * c] * wr[c] - z[2 * c + 1] * wi[c], zi = z[2 * c] * wi[c] + z[2 * c + 1] * wr[c];
            z[2 * c] = zr;
            z[2 * c + 1] = zi;
        }
    }
}

static int reb__fs_rows(void *ctx, size_t item, unsigned worker)
{
    (void)worker;
    const reb__fs_job *j = ctx;
    reb__rfft *t = j->t;
    size_t r1 = (item + 1) * REB__ROWS_PER_ITEM;
    if (r1 > t->N2) r1 = t->N2;
    for (size_t r = item * REB__ROWS_PER_ITEM; r < r1; r++) {
        fftw_complex *row = j->D + t->N1 * r;
        if (!j->inverse) reb__fs_twiddle(t, row, r, 0);
        fftw_execute_dft(j->inverse ? t->rowb : t->rowf, row, row);
        if (j->inverse) reb__fs_twiddle(t, row, r, 1);
    }
    return REB_OK;
}

static size_t reb__row_items(const reb__rfft *t) { return (t->N2 + REB__ROWS_PER_ITEM - 1) / REB__ROWS_PER_ITEM; }

/* ---- split between the complex DFT of z_m = x_2m + j x_2m+1 and the real spectrum ---- */

/* |c (re + j im)|: sqrt of the sum of squares (within 1 ulp of hypot, some 10 times faster), hypot
 * where the squares could under- or overflow. */
static inline double reb__amp_of(double re, double im, double c)
{
    const double r = c * re, i = c * im, s = r * r + i * i;
    return s > 0x1p-1000 && s < 0x1p1000 ? sqrt(s) : hypot(r, i);
}

/* Complex position of bin k < M in the transposed layout. */
static inline size_t reb__pos(const reb__rfft *t, size_t k) { return k / t->N2 + t->N1 * (k % t->N2); }

/* One pair (k, M - k), 0 < k < M, at positions pk, pm (equal when k = M/2).
 * Forward: E = (Z_k + conj Z_M-k) / 2, O = -j (Z_k - conj Z_M-k) / 2, X_k = E + W^k O,
 * X_M-k = conj(E - W^k O). Inverse (twice the exact inverse, so that the complex inverse DFT gives
 * n x): E2 = X_k + conj X_M-k, O2 = conj(W^k) (X_k - conj X_M-k), Z_k = E2 + j O2,
 * Z_M-k = conj(E2) + j conj(O2). */
typedef struct {
    double kr, ki, mr, mi; /* X_k, X_M-k (the latter meaningless when pm == pk) */
    double wr, wi;         /* W^k */
} reb__pair;

/* The forward split of the pair, in registers (the callers below store it, take it on through the
 * Hilbert transform, or straight to its amplitudes: the same operations, the same bits). */
static inline reb__pair reb__split_fwd(const reb__rfft *t, fftw_complex *D, size_t k, size_t pk, size_t pm)
{
    const double ar = D[pk][0], ai = D[pk][1], br = D[pm][0], bi = D[pm][1];
    reb__pair q;
    reb__tw(t, k, &q.wr, &q.wi);
    const double er = 0.5 * (ar + br), ei = 0.5 * (ai - bi);
    const double dr = 0.5 * (ar - br), di = 0.5 * (ai + bi); /* (Z_k - conj Z_M-k) / 2 */
    const double or_ = di, oi = -dr;                         /* O = -j d */
    const double tr = q.wr * or_ - q.wi * oi, ti = q.wr * oi + q.wi * or_;
    q.kr = er + tr;
    q.ki = ei + ti;
    q.mr = er - tr;
    q.mi = -(ei - ti);
    return q;
}

/* The inverse split of the pair A = X_k, B = X_M-k into positions pk, pm. */
static inline void reb__split_inv(fftw_complex *D, size_t pk, size_t pm, double Ar, double Ai, double Br, double Bi,
                                  double wr, double wi)
{
    const double Er = Ar + Br, Ei = Ai - Bi;                    /* E2 */
    const double Dr = Ar - Br, Di = Ai + Bi;                    /* X_k - conj X_M-k */
    const double Or = wr * Dr + wi * Di, Oi = wr * Di - wi * Dr; /* conj(W) d */
    D[pk][0] = Er - Oi;                                         /* E2 + j O2 */
    D[pk][1] = Ei + Or;
    if (pm != pk) {
        D[pm][0] = Er + Oi; /* conj(E2) + j conj(O2) */
        D[pm][1] = -Ei + Or;
    }
}

static inline void reb__split_pair(const reb__rfft *t, fftw_complex *D, size_t k, size_t pk, size_t pm, int inverse)
{
    if (!inverse) {
        const reb__pair q = reb__split_fwd(t, D, k, pk, pm);
        D[pk][0] = q.kr;
        D[pk][1] = q.ki;
        if (pm != pk) {
            D[pm][0] = q.mr;
            D[pm][1] = q.mi;
        }
        return;
    }
    double wr, wi;
    reb__tw(t, k, &wr, &wi);
    reb__split_inv(D, pk, pm, D[pk][0], D[pk][1], D[pm][0], D[pm][1], wr, wi);
}

/* The pair (k, M - k) taken through the forward split, X <- -j X at both bins (the Hilbert
 * transform: neither is DC or Nyquist) and the inverse split, in registers: the operations of
 * reb__split_pair forward, reb__rfft_hilbert and reb__split_pair inverse in the same order, so the
 * same bits as the three passes, in one pass over the spectrum instead of three
 * (test_hilbert_transform_fused keeps the two in step, bit for bit). */
static inline void reb__split_pair_hilbert(const reb__rfft *t, fftw_complex *D, size_t k, size_t pk, size_t pm)
{
    const reb__pair q = reb__split_fwd(t, D, k, pk, pm);
    /* -j (re + j im) = im - j re, at k and (a distinct bin) at M - k */
    const double Ar = q.ki, Ai = -q.kr;
    const double Br = pm != pk ? q.mi : Ar, Bi = pm != pk ? -q.mr : Ai;
    reb__split_inv(D, pk, pm, Ar, Ai, Br, Bi, q.wr, q.wi);
}

/* The pair (k, M - k) through the forward split and straight to the one-sided amplitudes
 * c |X_k|, c |X_M-k| (natural order): the operations of reb__split_pair forward and
 * reb__rfft_amplitude, the same bits, without storing the spectrum and reading it back. */
static inline void reb__split_pair_amp(const reb__rfft *t, fftw_complex *D, size_t k, size_t pk, size_t pm,
                                       double c, double *amp)
{
    const reb__pair q = reb__split_fwd(t, D, k, pk, pm);
    amp[k] = reb__amp_of(q.kr, q.ki, c);
    if (pm != pk) amp[t->M - k] = reb__amp_of(q.mr, q.mi, c);
}

/* What a pass over the row pairs does with each pair (reb__split_job.mode). */
enum {
    REB__SPLIT_FWD,     /* the forward split, stored */
    REB__SPLIT_INV,     /* the inverse split, stored */
    REB__SPLIT_HILBERT, /* forward, -j, inverse in one pass (reb__split_pair_hilbert) */
    REB__SPLIT_AMP      /* forward, to the amplitudes (reb__split_pair_amp); the spectrum not stored */
};

typedef struct {
    reb__rfft *t;
    fftw_complex *D;
    int mode;
    double *amp;    /* REB__SPLIT_AMP: the one-sided amplitudes, natural order */
    double s1, s2;  /* REB__SPLIT_AMP: 1 / sum_w at DC and Nyquist, 2 / sum_w elsewhere */
} reb__split_job;

static inline void reb__split_one(const reb__split_job *j, size_t k, size_t pk, size_t pm)
{
    switch (j->mode) {
    case REB__SPLIT_HILBERT: reb__split_pair_hilbert(j->t, j->D, k, pk, pm); break;
    case REB__SPLIT_AMP: reb__split_pair_amp(j->t, j->D, k, pk, pm, j->s2, j->amp); break;
    default: reb__split_pair(j->t, j->D, k, pk, pm, j->mode == REB__SPLIT_INV);
    }
}

/* Row pair (r, N2 - r) for item r in 1 .. floor(N2/2); row 0 (item 0) pairs with itself. */
static int reb__split_rows(void *ctx, size_t r, unsigned worker)
{
    (void)worker;
    const reb__split_job *j = ctx;
    const reb__rfft *t = j->t;
    const size_t N1 = t->N1, N2 = t->N2, M = t->M;
    fftw_complex *D = j->D;
    if (r > 0) {
        /* k = k1 N2 + r: partner (N1 - 1 - k1) N2 + (N2 - r) */
        const size_t rp = N2 - r;
        const size_t k1_end = rp == r ? (N1 + 1) / 2 : N1; /* a row paired with itself: each pair once */
        for (size_t k1 = 0; k1 < k1_end; k1++) reb__split_one(j, k1 * N2 + r, k1 + N1 * r, (N1 - 1 - k1) + N1 * rp);
        return REB_OK;
    }
    /* k = k1 N2 (row 0): partner M - k = (N1 - k1) N2 at position N1 - k1 */
    for (size_t k1 = 1; k1 <= N1 / 2; k1++) reb__split_one(j, k1 * N2, k1, N1 - k1);
    /* k = 0 with the Nyquist bin in the extra slot M */
    const double zr = D[0][0], zi = D[0][1];
    switch (j->mode) {
    case REB__SPLIT_FWD:
        D[0][0] = zr + zi;
        D[0][1] = 0.0;
        D[M][0] = zr - zi;
        D[M][1] = 0.0;
        break;
    case REB__SPLIT_INV: { /* the imaginary parts of DC and Nyquist are ignored, as c2r */
        const double b = D[M][0];
        D[0][0] = zr + b;
        D[0][1] = zr - b;
        break;
    }
    case REB__SPLIT_HILBERT: /* zeroes both; the inverse split of two zeros gives DC 0 + 0, 0 - 0 */
        D[0][0] = D[0][1] = D[M][0] = D[M][1] = 0.0;
        break;
    default: /* REB__SPLIT_AMP */
        j->amp[0] = reb__amp_of(zr + zi, 0.0, j->s1);
        j->amp[M] = reb__amp_of(zr - zi, 0.0, j->s1);
    }
    return REB_OK;
}

static void reb__split(const reb__split_job *j, unsigned threads)
{
    (void)reb__par_for(threads, j->t->N2 / 2 + 1, reb__split_rows, (void *)j);
}

void reb__rfft_forward(reb__rfft *t, double *buf, unsigned threads)
{
    if (!t->fourstep) {
        fftw_execute_dft_r2c(t->r2c, buf, (fftw_complex *)buf);
        return;
    }
    if (threads > t->workers) threads = t->workers;
    reb__fs_job j = {t, (fftw_complex *)buf, 0};
    (void)reb__par_for(threads, t->N1 / t->B, reb__fs_columns, &j);
    (void)reb__par_for(threads, reb__row_items(t), reb__fs_rows, &j);
    reb__split(&(reb__split_job){t, j.D, REB__SPLIT_FWD, NULL, 0.0, 0.0}, threads);
}

void reb__rfft_forward_amplitude(reb__rfft *t, double *buf, double sum_w, double *amp, unsigned threads)
{
    /* A row pair writes its amplitudes N2 apart, one cache line per bin, and the next row pair
     * the neighbouring bins of the same lines: with rows of up to 4096 points those lines stay in
     * the core's cache (60 s: 12.4 -> 11.1 ms at 2.36 M points; 10 min: equal), beyond they do
     * not (1 h, N1 = 8100: 1097 -> 1170 ms), and the tiled read-out is used. */
    if (!t->fourstep || t->N1 > REB__FUSED_AMP_MAX_N1) {
        reb__rfft_forward(t, buf, threads);
        reb__rfft_amplitude(t, buf, sum_w, amp, threads);
        return;
    }
    if (threads > t->workers) threads = t->workers;
    reb__fs_job j = {t, (fftw_complex *)buf, 0};
    (void)reb__par_for(threads, t->N1 / t->B, reb__fs_columns, &j);
    (void)reb__par_for(threads, reb__row_items(t), reb__fs_rows, &j);
    /* the factors as reb__rfft_amplitude: (1 or 2) / sum_w */
    reb__split(&(reb__split_job){t, j.D, REB__SPLIT_AMP, amp, 1.0 / sum_w, 2.0 / sum_w}, threads);
}

void reb__rfft_inverse(reb__rfft *t, double *buf, unsigned threads)
{
    if (!t->fourstep) {
        fftw_execute_dft_c2r(t->c2r, (fftw_complex *)buf, buf);
        return;
    }
    if (threads > t->workers) threads = t->workers;
    reb__fs_job j = {t, (fftw_complex *)buf, 1};
    reb__split(&(reb__split_job){t, j.D, REB__SPLIT_INV, NULL, 0.0, 0.0}, threads);
    (void)reb__par_for(threads, reb__row_items(t), reb__fs_rows, &j);
    (void)reb__par_for(threads, t->N1 / t->B, reb__fs_columns, &j);
}

void reb__rfft_hilbert_transform(reb__rfft *t, double *buf, unsigned threads)
{
    if (!t->fourstep) {
        reb__rfft_forward(t, buf, threads);
        reb__rfft_hilbert(t, buf, threads);
        reb__rfft_inverse(t, buf, threads);
        return;
    }
    if (threads > t->workers) threads = t->workers;
    reb__fs_job f = {t, (fftw_complex *)buf, 0}, b = {t, (fftw_complex *)buf, 1};
    (void)reb__par_for(threads, t->N1 / t->B, reb__fs_columns, &f);
    (void)reb__par_for(threads, reb__row_items(t), reb__fs_rows, &f);
    reb__split(&(reb__split_job){t, f.D, REB__SPLIT_HILBERT, NULL, 0.0, 0.0}, threads);
    (void)reb__par_for(threads, reb__row_items(t), reb__fs_rows, &b);
    (void)reb__par_for(threads, t->N1 / t->B, reb__fs_columns, &b);
}

/* ---- operations on the spectrum ---- */

typedef struct {
    reb__rfft *t;
    double *buf;
    const double *cbuf;
    double *amp;
    double scale;
    size_t n_items, per_item;
} reb__spec_job;

static int reb__hilbert_part(void *ctx, size_t item, unsigned worker)
{
    (void)worker;
    const reb__spec_job *j = ctx;
    size_t nc = reb__rfft_buflen(j->t->n) / 2, p0 = item * j->per_item, p1 = p0 + j->per_item;
    if (p1 > nc) p1 = nc;
    for (size_t p = p0; p < p1; p++) {
        double re = j->buf[2 * p], im = j->buf[2 * p + 1];
        j->buf[2 * p] = im; /* -j (re + j im) = im - j re */
        j->buf[2 * p + 1] = -re;
    }
    return REB_OK;
}

void reb__rfft_hilbert(reb__rfft *t, double *buf, unsigned threads)
{
    /* Every complex position except DC (position 0 in both layouts) and the last one (the Nyquist
     * bin for even n; for odd n the last position is an ordinary bin) is rotated. */
    size_t nc = reb__rfft_buflen(t->n) / 2;
    reb__spec_job j = {t, buf, NULL, NULL, 0.0, 0, 1 << 16};
    j.n_items = (nc + j.per_item - 1) / j.per_item;
    (void)reb__par_for(threads, j.n_items, reb__hilbert_part, &j);
    buf[0] = buf[1] = 0.0;
    if (t->n % 2 == 0) buf[2 * (nc - 1)] = buf[2 * (nc - 1) + 1] = 0.0;
}

size_t reb__rfft_unit(reb__rfft *t, double *buf)
{
    /* layout-free, as the Hilbert transform: every complex position but DC and (n even) Nyquist */
    const size_t nc = reb__rfft_buflen(t->n) / 2, last = t->n % 2 == 0 ? nc - 1 : nc;
    size_t m = 0;
    buf[0] = buf[1] = 0.0;
    for (size_t p = 1; p < last; p++) {
        double *z = buf + 2 * p, a = hypot(z[0], z[1]);
        if (!(a > 0.0)) {
            z[0] = z[1] = 0.0;
            continue;
        }
        z[0] /= a;
        z[1] /= a;
        m += 2;
    }
    if (last < nc) buf[2 * last] = buf[2 * last + 1] = 0.0;
    return m;
}

void reb__rfft_bin(const reb__rfft *t, const double *buf, size_t k, double *re, double *im)
{
    size_t p = (!t->fourstep || k == t->M) ? k : reb__pos(t, k);
    *re = buf[2 * p];
    *im = buf[2 * p + 1];
}

/* Tile item: k1 in [a, a + T), k2 in [b, b + T) of the transposed layout, written in natural order. */
static int reb__amp_tile(void *ctx, size_t item, unsigned worker)
{
    (void)worker;
    const reb__spec_job *j = ctx;
    const reb__rfft *t = j->t;
    const size_t N1 = t->N1, N2 = t->N2, nt2 = (N2 + REB__TILE - 1) / REB__TILE;
    const size_t a = (item / nt2) * REB__TILE, b = (item % nt2) * REB__TILE;
    const size_t a1 = a + REB__TILE < N1 ? a + REB__TILE : N1, b1 = b + REB__TILE < N2 ? b + REB__TILE : N2;
    const double c2 = j->scale;
    for (size_t k1 = a; k1 < a1; k1++)
        for (size_t k2 = b; k2 < b1; k2++) {
            const double *z = j->cbuf + 2 * (k1 + N1 * k2);
            j->amp[k2 + N2 * k1] = reb__amp_of(z[0], z[1], c2);
        }
    return REB_OK;
}

void reb__rfft_amplitude(reb__rfft *t, const double *buf, double sum_w, double *amp, unsigned threads)
{
    /* the factors as spectrum.c computes them: (1 or 2) / sum_w */
    const double s1 = 1.0 / sum_w, s2 = 2.0 / sum_w;
    const size_t n = t->n, nb = n / 2 + 1;
    if (!t->fourstep) {
        for (size_t k = 0; k < nb; k++) {
            /* DC and (even n) Nyquist have no mirror bin: not doubled (spectrum.h) */
            int single = (k == 0) || (n % 2 == 0 && k == n / 2);
            amp[k] = reb__amp_of(buf[2 * k], buf[2 * k + 1], single ? s1 : s2);
        }
        return;
    }
    reb__spec_job j = {t, NULL, buf, amp, s2, 0, 0};
    size_t nt1 = (t->N1 + REB__TILE - 1) / REB__TILE, nt2 = (t->N2 + REB__TILE - 1) / REB__TILE;
    (void)reb__par_for(threads, nt1 * nt2, reb__amp_tile, &j);
    amp[0] = reb__amp_of(buf[0], buf[1], s1);
    amp[t->M] = reb__amp_of(buf[2 * t->M], buf[2 * t->M + 1], s1);
}
