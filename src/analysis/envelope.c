/* Envelope analysis (Sec. 3.1.2): zero-phase Butterworth band selection, Hilbert envelope,
 * envelope low-pass, mean removal, envelope spectrum; the fault-line finder.
 * Conventions and filter design: include/rebsim/envelope.h.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/envelope.h"

#include <assert.h>
#include <fftw3.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/bigmem.h"
#include "core/error_internal.h"
#include "core/fftw_lock.h"
#include "core/parallel.h"
#include "analysis/rfft_internal.h"
#include "rebsim/error.h"

/* The recursions' bits (lanes == one span, segments, checkpoints) rest on every a * b + c being
 * rounded twice: no contraction into a fused multiply-add. GCC at -std=c11 does not contract;
 * clang contracts within an expression when the target has FMA (-march), unless told here. */
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

#define REB__MAX_ORDER 16
#define REB__MAX_SEC (REB__MAX_ORDER / 2 + 1)
_Static_assert(REB__MAX_SEC == REB__FSEC, "the checkpoint state holds every section");

struct reb_filter {
    reb_filter_kind kind;
    int order;
    double fc_hz, fs_hz;
    int n_sec;
    double b[REB__MAX_SEC][3]; /* numerator, a0 = 1 */
    double a[REB__MAX_SEC][3]; /* a[s][0] = 1 */
    size_t n_max, pad;
    int even;                  /* 1: even (mirror) extension instead of odd, see reb__filter_set_even */
    double *lead;              /* [pad] the left extension (forward pass) */
    double *tail;              /* [pad] the right extension, then its forward-pass outputs */
    size_t seg, warm;          /* segmented passes (reb__filtfilt_run): segment length, warm-up; seg 0 = off */
    double *save;              /* [segments of n_max x warm] the warm-up samples of each segment */
    int lanes;                 /* segments side by side per work item (1 .. REB__LANES), see reb__seg_run */
};

/* ---- Butterworth design: analog prototype -> prewarp -> bilinear transform ---- */

static void reb__butter_design(reb_filter *f)
{
    const int n = f->order;
    const double k = 2.0 * f->fs_hz;
    const double wc = k * tan(REB__PI * f->fc_hz / f->fs_hz); /* prewarped analog cut-off, rad/s */
    int s = 0;
    for (int i = 0; i < n / 2; i++, s++) {
        /* Conjugate pole pair of the normalised prototype: Re p = cos(pi (2i + n + 1) / (2n)) < 0.
         * Section Wc^2 / (s^2 + q s + Wc^2) (low-pass) or s^2 / (...) (high-pass), q = -2 Re p Wc. */
        double q = -2.0 * cos(REB__PI * (2.0 * i + n + 1.0) / (2.0 * n)) * wc;
        double d0 = k * k + q * k + wc * wc;
        double d1 = 2.0 * (wc * wc - k * k);
        double d2 = k * k - q * k + wc * wc;
        double g = (f->kind == REB_FILTER_LOWPASS ? wc * wc : k * k) / d0;
        double sgn = (f->kind == REB_FILTER_LOWPASS) ? 1.0 : -1.0;
        f->b[s][0] = g;
        f->b[s][1] = 2.0 * sgn * g;
        f->b[s][2] = g;
        f->a[s][0] = 1.0;
        f->a[s][1] = d1 / d0;
        f->a[s][2] = d2 / d0;
    }
    if (n % 2) {
        /* Real pole p = -1: Wc / (s + Wc) or s / (s + Wc). */
        double d0 = k + wc, d1 = wc - k;
        double g = (f->kind == REB_FILTER_LOWPASS ? wc : k) / d0;
        f->b[s][0] = g;
        f->b[s][1] = (f->kind == REB_FILTER_LOWPASS) ? g : -g;
        f->b[s][2] = 0.0;
        f->a[s][0] = 1.0;
        f->a[s][1] = d1 / d0;
        f->a[s][2] = 0.0;
        s++;
    }
    f->n_sec = s;
}

/* One section of the cascade on one sample, direct form II transposed. */
#define REB__SEC_STEP(x, y, b0, b1, b2, a1, a2, z0, z1)                                                    \
    do {                                                                                                   \
        (y) = (b0) * (x) + (z0);                                                                           \
        (z0) = (b1) * (x) - (a1) * (y) + (z1);                                                             \
        (z1) = (b2) * (x) - (a2) * (y);                                                                    \
    } while (0)

/* ---- segmented passes ----
 * A pass of filtfilt is a recursion along the whole record, so one record runs on one thread. A
 * record of 2 REB__FSEG samples or more is therefore cut into segments of REB__FSEG samples (the
 * last one takes the remainder), filtered independently on the threads: each segment's sections
 * start from the states settled to the input `warm` samples before it (as at the record's start)
 * and run over those warm samples first. The states then differ from the one-thread run's by the
 * zero-input response of the filter after `warm` steps, which reb__filter_plan_segments makes
 * smaller than REB__FWARM_TOL of the starting state: far below the rounding of the output (the
 * difference to the unsegmented pass is rounding, test_envelope). The cut depends on the record
 * length only, never on the thread count: the result is the same bits at any thread count. Up to
 * f->lanes (REB__LANES) consecutive segments form one work item and run side by side in lanes
 * (reb__seg_run): the same bits as each alone. One checkpoint block per segment (2^16 samples): a
 * 2.36 M-sample angle record has 36 segments, 9 work items, where 2^18 gave 9 segments in items of
 * 4, 4 and 1 and left one of two threads idle for a third of each pass (4.8 -> 3.7 ms per filtfilt
 * at 2 threads; the warm-up, some 300-2000 samples for the chain's filters, costs 0.5-3 %). */
#define REB__FSEG ((size_t)1 << 16)
#define REB__FWARM_TOL 1e-28

static int reb__filter_plan_segments(reb_filter *f)
{
    f->seg = f->warm = 0;
    if (f->n_max < 2 * REB__FSEG) return REB_OK;
    /* The longest zero-input response over the unit states: each state of each section set to 1,
     * the cascade run on zero input until every state stays below the tolerance for 64 steps. */
    size_t warm = 0;
    const size_t cap = REB__FSEG / 4;
    for (int u = 0; u < 2 * f->n_sec; u++) {
        double z[REB__MAX_SEC][2];
        memset(z, 0, sizeof z);
        z[u / 2][u % 2] = 1.0;
        size_t quiet = 0, k = 0;
        for (; k < cap && quiet < 64; k++) {
            double x = 0.0, big = 0.0;
            for (int s = 0; s < f->n_sec; s++) {
                double y;
                REB__SEC_STEP(x, y, f->b[s][0], f->b[s][1], f->b[s][2], f->a[s][1], f->a[s][2], z[s][0], z[s][1]);
                big = fmax(big, fmax(fabs(z[s][0]), fabs(z[s][1])));
                x = y;
            }
            quiet = big < REB__FWARM_TOL ? quiet + 1 : 0;
        }
        if (quiet < 64) return REB_OK; /* too slow a decay for a warm-up of at most a quarter segment: off */
        if (k > warm) warm = k;
    }
    f->save = reb__malloc_array(f->n_max / REB__FSEG, warm * sizeof *f->save);
    if (!f->save) return REB_ENOMEM;
    f->seg = REB__FSEG;
    f->warm = warm;
    return REB_OK;
}

int reb_filter_create(reb_filter **out, reb_filter_kind kind, int order, double fc_hz, double fs_hz,
                      size_t n_max)
{
    assert(out);
    *out = NULL;
    if (kind != REB_FILTER_LOWPASS && kind != REB_FILTER_HIGHPASS)
        return reb__error(REB_EINVAL, "unknown filter kind %d", (int)kind);
    if (order < 1 || order > REB__MAX_ORDER)
        return reb__error(REB_EINVAL, "filter order %d is outside 1..%d", order, REB__MAX_ORDER);
    if (!isfinite(fs_hz) || fs_hz <= 0.0)
        return reb__error(REB_EINVAL, "filter sample rate %g must be finite and > 0", fs_hz);
    if (!isfinite(fc_hz) || fc_hz <= 0.0 || fc_hz >= 0.5 * fs_hz)
        return reb__error(REB_EINVAL, "filter cut-off %g must lie in (0, Nyquist = %g)", fc_hz,
                          0.5 * fs_hz);
    if (n_max == 0) return reb__error(REB_EINVAL, "filter record length must be >= 1");
    reb_filter *f = calloc(1, sizeof *f);
    if (!f) return reb__error(REB_ENOMEM, "out of memory (filter)");
    f->kind = kind;
    f->order = order;
    f->fc_hz = fc_hz;
    f->fs_hz = fs_hz;
    f->n_max = n_max;
    f->lanes = REB__LANES;
    /* Extension long enough for the start-up transient to die out: four cut-off periods. */
    double p4 = ceil(4.0 * fs_hz / fc_hz);
    f->pad = (size_t)fmax(3.0 * (order + 1), p4);
    f->tail = reb__malloc_array(f->pad, sizeof *f->tail);
    f->lead = reb__malloc_array(f->pad, sizeof *f->lead);
    if (!f->tail || !f->lead) {
        reb_filter_destroy(f);
        return REB_ENOMEM;
    }
    reb__butter_design(f);
    if (reb__filter_plan_segments(f) != REB_OK) {
        reb_filter_destroy(f);
        return REB_ENOMEM;
    }
    *out = f;
    return REB_OK;
}

void reb_filter_destroy(reb_filter *f)
{
    if (!f) return;
    free(f->save);
    free(f->lead);
    free(f->tail);
    free(f);
}

double reb_filter_gain(const reb_filter *f, double f_hz)
{
    double w = 2.0 * REB__PI * f_hz / f->fs_hz, g = 1.0;
    for (int s = 0; s < f->n_sec; s++) {
        /* |b0 + b1 e^-jw + b2 e^-2jw| / |1 + a1 e^-jw + a2 e^-2jw| */
        double nr = f->b[s][0] + f->b[s][1] * cos(w) + f->b[s][2] * cos(2 * w);
        double ni = -f->b[s][1] * sin(w) - f->b[s][2] * sin(2 * w);
        double dr = 1.0 + f->a[s][1] * cos(w) + f->a[s][2] * cos(2 * w);
        double di = -f->a[s][1] * sin(w) - f->a[s][2] * sin(2 * w);
        g *= hypot(nr, ni) / hypot(dr, di);
    }
    return g;
}

/* Steady state of every section for a constant input u (DC gain of a section G = sum b / sum a)
 * into z, so that filtering starts without a step transient. */
static void reb__filter_settle_into(const reb_filter *f, double (*z)[2], double u)
{
    for (int s = 0; s < f->n_sec; s++) {
        double sb = f->b[s][0] + f->b[s][1] + f->b[s][2];
        double sa = 1.0 + f->a[s][1] + f->a[s][2];
        double y = u * sb / sa;
        z[s][1] = f->b[s][2] * u - f->a[s][2] * y;
        z[s][0] = f->b[s][1] * u - f->a[s][1] * y + z[s][1];
        u = y;
    }
}

/* Sections s0 .. s1 - 1 over len samples: the first reads in[] and writes out[], the others work
 * in place on out[] (in == out allowed); backward runs from the last sample to the first. Each
 * section does the arithmetic of a sample-by-sample cascade, in the same order, so the result is
 * the same bits; two sections at a time, the second one sample behind the first, so that their
 * two recursions (each a chain of dependent operations) overlap in the processor. */
static void reb__sec_span(const reb_filter *f, double (*z)[2], int s0, int s1, const double *in, double *out,
                          size_t len, int backward)
{
    if (len == 0) return;
    const ptrdiff_t d = backward ? -1 : 1;
    const size_t first = backward ? len - 1 : 0;
    for (int s = s0; s < s1; s += 2) {
        const double *src = s == s0 ? in : out;
        const double b0 = f->b[s][0], b1 = f->b[s][1], b2 = f->b[s][2], a1 = f->a[s][1], a2 = f->a[s][2];
        double z0 = z[s][0], z1 = z[s][1], y;
        if (s + 1 == s1) {
            for (size_t k = 0, i = first; k < len; k++, i = (size_t)((ptrdiff_t)i + d)) {
                double x = src[i];
                REB__SEC_STEP(x, y, b0, b1, b2, a1, a2, z0, z1);
                out[i] = y;
            }
        } else {
            const double c0 = f->b[s + 1][0], c1 = f->b[s + 1][1], c2 = f->b[s + 1][2];
            const double e1 = f->a[s + 1][1], e2 = f->a[s + 1][2];
            double w0 = z[s + 1][0], w1 = z[s + 1][1], v, prev;
            size_t i = first;
            double x = src[i];
            REB__SEC_STEP(x, prev, b0, b1, b2, a1, a2, z0, z1);
            for (size_t k = 1; k < len; k++) {
                const size_t j = (size_t)((ptrdiff_t)i + d); /* section s on sample j, s + 1 on i */
                x = src[j];
                REB__SEC_STEP(x, y, b0, b1, b2, a1, a2, z0, z1);
                REB__SEC_STEP(prev, v, c0, c1, c2, e1, e2, w0, w1);
                out[i] = v;
                prev = y;
                i = j;
            }
            REB__SEC_STEP(prev, v, c0, c1, c2, e1, e2, w0, w1);
            out[i] = v;
            z[s + 1][0] = w0;
            z[s + 1][1] = w1;
        }
        z[s][0] = z0;
        z[s][1] = z1;
    }
}

/* ---- lanes: the same sections over up to REB__LANES independent spans at once ----
 * One section's recursion is a chain of dependent multiplies and adds (some 16 cycles a sample),
 * so a single span leaves most of the processor idle. Spans that do not depend on each other
 * (segments of a segmented pass, blocks recomputed from their checkpoints) can run side by side:
 * lane l has its own states z[l], input in[l] and output out[l] (in[l] == out[l] allowed), all
 * lanes the same length. Each lane does exactly the arithmetic of reb__sec_span in the same order
 * (the vector operations below are the element-wise IEEE operations of REB__SEC_STEP; no FP
 * contraction: -std=c11 with GCC, the pragma above with clang, and the baseline x86-64 has no FMA
 * anyway), so every lane's output and states
 * are bit for bit those of reb__sec_span on that span alone (test_envelope, test_filter_lanes). */
#if defined(__GNUC__) || defined(__clang__)
typedef double reb__v2 __attribute__((vector_size(16))); /* two lanes in one SSE2 register */

/* Lanes l and l + 1 as register pair P (the states in registers: the chains never pass through
 * memory). REB__PAIR_IN declares P's states of sections s and t, its inputs and outputs. */
#define REB__PAIR_IN(P, l)                                                                                 \
    reb__v2 z0##P = {z[l][s][0], z[l + 1][s][0]}, z1##P = {z[l][s][1], z[l + 1][s][1]};                    \
    reb__v2 w0##P = {z[l][t][0], z[l + 1][t][0]}, w1##P = {z[l][t][1], z[l + 1][t][1]};                    \
    const double *i0##P = s == s0 ? in[l] : out[l], *i1##P = s == s0 ? in[l + 1] : out[l + 1];             \
    double *o0##P = out[l], *o1##P = out[l + 1];
/* Both sections of the sweep on sample i of pair P. */
#define REB__PAIR_TWO(P, l)                                                                                \
    {                                                                                                      \
        const reb__v2 x = {i0##P[i], i1##P[i]};                                                            \
        reb__v2 y, v;                                                                                      \
        REB__SEC_STEP(x, y, b0, b1, b2, a1, a2, z0##P, z1##P);                                             \
        REB__SEC_STEP(y, v, c0, c1, c2, e1, e2, w0##P, w1##P);                                             \
        o0##P[i] = v[0];                                                                                   \
        o1##P[i] = v[1];                                                                                   \
    }
#define REB__PAIR_ONE(P, l)                                                                                \
    {                                                                                                      \
        const reb__v2 x = {i0##P[i], i1##P[i]};                                                            \
        reb__v2 y;                                                                                         \
        REB__SEC_STEP(x, y, b0, b1, b2, a1, a2, z0##P, z1##P);                                             \
        o0##P[i] = y[0];                                                                                   \
        o1##P[i] = y[1];                                                                                   \
    }
#define REB__PAIR_OUT(P, l)                                                                                \
    z[l][s][0] = z0##P[0], z[l + 1][s][0] = z0##P[1], z[l][s][1] = z1##P[0], z[l + 1][s][1] = z1##P[1];    \
    if (t != s)                                                                                            \
        z[l][t][0] = w0##P[0], z[l + 1][t][0] = w0##P[1], z[l][t][1] = w1##P[0], z[l + 1][t][1] = w1##P[1];
#define REB__PAIRS_1(X) X(A, 0)
#define REB__PAIRS_2(X) X(A, 0) X(B, 2)
/* All sections over the lanes of PAIRS, two sections per sweep (on the same sample: the lanes
 * give the overlap). */
#define REB__LANES_BODY(PAIRS)                                                                             \
    const ptrdiff_t d = backward ? -1 : 1;                                                                 \
    const size_t first = backward ? len - 1 : 0;                                                           \
    const int s0 = 0, s1 = f->n_sec;                                                                       \
    for (int s = s0; s < s1; s += 2) {                                                                     \
        const int t = s + 1 < s1 ? s + 1 : s; /* the second section of the sweep (t == s: none) */         \
        const reb__v2 b0 = {f->b[s][0], f->b[s][0]}, b1 = {f->b[s][1], f->b[s][1]};                        \
        const reb__v2 b2 = {f->b[s][2], f->b[s][2]}, a1 = {f->a[s][1], f->a[s][1]};                        \
        const reb__v2 a2 = {f->a[s][2], f->a[s][2]}, c0 = {f->b[t][0], f->b[t][0]};                        \
        const reb__v2 c1 = {f->b[t][1], f->b[t][1]}, c2 = {f->b[t][2], f->b[t][2]};                        \
        const reb__v2 e1 = {f->a[t][1], f->a[t][1]}, e2 = {f->a[t][2], f->a[t][2]};                        \
        PAIRS(REB__PAIR_IN)                                                                                \
        size_t i = first;                                                                                  \
        if (t != s)                                                                                        \
            for (size_t k = 0; k < len; k++, i = (size_t)((ptrdiff_t)i + d)) {                             \
                PAIRS(REB__PAIR_TWO)                                                                       \
            }                                                                                              \
        else                                                                                               \
            for (size_t k = 0; k < len; k++, i = (size_t)((ptrdiff_t)i + d)) {                             \
                PAIRS(REB__PAIR_ONE)                                                                       \
            }                                                                                              \
        PAIRS(REB__PAIR_OUT)                                                                               \
    }

/* All sections over lanes 0, 1 (reb__sec_span_v2) or 0 .. 3 (reb__sec_span_v4); len >= 1. */
static void reb__sec_span_v2(const reb_filter *f, double (*const *z)[2], const double *const *in,
                             double *const *out, size_t len, int backward)
{
    REB__LANES_BODY(REB__PAIRS_1)
}

static void reb__sec_span_v4(const reb_filter *f, double (*const *z)[2], const double *const *in,
                             double *const *out, size_t len, int backward)
{
    REB__LANES_BODY(REB__PAIRS_2)
}
#endif

/* All sections over lanes 0 .. L - 1 (1 <= L <= REB__LANES): as reb__sec_span on each lane alone. */
static void reb__sec_span_lanes(const reb_filter *f, double (*const *z)[2], const double *const *in,
                                double *const *out, size_t len, int backward, int L)
{
    if (len == 0) return;
    int l = 0;
#if defined(__GNUC__) || defined(__clang__)
    if (L == 4) {
        reb__sec_span_v4(f, z, in, out, len, backward);
        return;
    }
    for (; l + 2 <= L; l += 2) reb__sec_span_v2(f, z + l, in + l, out + l, len, backward);
#endif
    for (; l < L; l++) reb__sec_span(f, z[l], 0, f->n_sec, in[l], out[l], len, backward);
}

void reb__filter_span(const reb_filter *f, double (*z)[2], const double *in, double *out, size_t len, int backward)
{
    reb__sec_span(f, z, 0, f->n_sec, in, out, len, backward);
}

void reb__filter_span_lanes(const reb_filter *f, double (*const *z)[2], const double *const *in, double *const *out,
                            size_t len, int backward, int lanes)
{
    assert(lanes >= 1 && lanes <= REB__LANES);
    reb__sec_span_lanes(f, z, in, out, len, backward, lanes);
}

static int reb__filter_check(const reb_filter *f, size_t n)
{
    if (n == 0) return reb__error(REB_EINVAL, "filter: empty record");
    if (n > f->n_max)
        return reb__error(REB_EINVAL, "filter: record of %zu samples exceeds the planned %zu", n,
                          f->n_max);
    return REB_OK;
}

int reb_filter_forward(reb_filter *f, const double *x, double *y, size_t n)
{
    assert(f && x && y);
    int rc = reb__filter_check(f, n);
    if (rc) return rc;
    double z[REB__MAX_SEC][2];
    memset(z, 0, sizeof z);
    reb__sec_span(f, z, 0, f->n_sec, x, y, n, 0);
    return REB_OK;
}

/* ---- zero-phase filtering in passes: sections split over two threads, checkpoints ----
 * One pass of filtfilt runs the sections over a sequence: forward, the left extension (p values),
 * the record and the right extension (whose outputs are kept in f->tail); backward, the tail
 * reversed and the record reversed. The sections of a pass may be split into two groups, the
 * second working on what the first has finished (reb__par_two): each group does its own sections'
 * arithmetic in the same order as one thread would, so the result is the same bits. The record is
 * walked in blocks of ck->blk samples; at each block the states of the sections entering it are
 * stored (forward: before its first sample; backward: before its last), which is all that
 * reb__filtfilt_block needs to recompute that block's output from its input alone. */

typedef struct {
    const reb_filter *f;
    int s0, s1;              /* this group's sections */
    int backward;
    const double *in;        /* the record's input (forward pass, first group), else out */
    double *out;             /* the record */
    size_t n, p, blk;
    double *lead;            /* [p] forward: left extension; backward: the tail (reversed walk) */
    double *trail;           /* [p] forward: right extension (becomes the tail); backward: NULL */
    double u_settle;         /* first input of the sequence: the settled states' input */
    reb__fstate *ck;         /* [blocks] checkpoints of this pass, or NULL */
    reb__progress *done;     /* sequence samples finished by the first group (NULL: one group) */
    reb__progress *wait;     /* the first group's progress this group waits for (NULL: none) */
} reb__pass;

static int reb__pass_run(void *arg)
{
    const reb__pass *P = arg;
    const reb_filter *f = P->f;
    double z[REB__MAX_SEC][2];
    reb__filter_settle_into(f, z, P->u_settle);
    const size_t n = P->n, p = P->p, nb = (n + P->blk - 1) / P->blk;
    /* lead: the left extension in its order, or the tail walked from its end (backward) */
    if (P->wait && reb__progress_wait(P->wait, p) == REB__PROGRESS_ABORTED) return REB_EINTERNAL;
    reb__sec_span(f, z, P->s0, P->s1, P->lead, P->lead, p, P->backward);
    if (P->done) reb__progress_set(P->done, p);
    for (size_t c = 0; c < nb; c++) {
        size_t b = P->backward ? nb - 1 - c : c, j0 = b * P->blk, j1 = j0 + P->blk < n ? j0 + P->blk : n;
        if (P->wait && reb__progress_wait(P->wait, p + n - (P->backward ? j0 : n - j1)) == REB__PROGRESS_ABORTED)
            return REB_EINTERNAL;
        if (P->ck)
            for (int s = P->s0; s < P->s1; s++) memcpy(P->ck[b].z[s], z[s], sizeof z[s]);
        reb__sec_span(f, z, P->s0, P->s1, (P->in ? P->in : P->out) + j0, P->out + j0, j1 - j0, P->backward);
        if (P->done) reb__progress_set(P->done, p + n - (P->backward ? j0 : n - j1));
    }
    if (P->trail) {
        if (P->wait && reb__progress_wait(P->wait, 2 * p + n) == REB__PROGRESS_ABORTED) return REB_EINTERNAL;
        reb__sec_span(f, z, P->s0, P->s1, P->trail, P->trail, p, 0);
        if (P->done) reb__progress_set(P->done, 2 * p + n);
    }
    return REB_OK;
}

/* One pass, on one thread or (threads >= 2, two sections or more) on two. */
static int reb__pass_exec(reb__pass *P, unsigned threads, reb__progress *prog)
{
    const reb_filter *f = P->f;
    if (threads < 2 || f->n_sec < 4 || !prog) {
        P->s0 = 0;
        P->s1 = f->n_sec;
        P->done = P->wait = NULL;
        return reb__pass_run(P);
    }
    reb__pass A = *P, B = *P;
    A.s0 = 0;
    A.s1 = B.s0 = (f->n_sec + 1) / 2;
    B.s1 = f->n_sec;
    B.in = NULL; /* the second group reads what the first wrote */
    A.done = prog;
    A.wait = NULL;
    B.done = NULL;
    B.wait = prog;
    reb__progress_reset(prog);
    return reb__par_two(threads, reb__pass_run, &A, reb__pass_run, &B);
}

/* Segments of a segmented pass (see "segmented passes" above), up to REB__LANES of them per work
 * item, side by side in lanes over their first REB__FSEG samples (blocks of blk, all segments
 * aligned), each lane with its own prologue and epilogue alone. Forward: the left extension
 * (segment 0) or the warm-up samples before the segment, its blocks, then (the last segment) its
 * remaining blocks and the right extension; backward, mirrored: the right extension's outputs and
 * the remaining blocks from the last (the last segment) or the warm-up outputs after the segment,
 * then its blocks from the last. Checkpoints as in reb__pass_run, per segment. */
typedef struct {
    reb_filter *f;
    const double *in;  /* forward: the record's input; backward: the forward outputs (== out) */
    double *out;
    size_t n, p, nseg, blk;
    int backward;
    const reb__ckpt *ck;
    size_t lanes;      /* segments per work item: item g holds segments g lanes .. (g + 1) lanes - 1 */
} reb__segjob;

/* Segment k's blocks j0 .. j1 - 1 (multiples of blk, j1 <= n) alone, in the pass's direction. */
static void reb__seg_blocks(const reb__segjob *J, double (*z)[2], size_t j0, size_t j1)
{
    const reb_filter *f = J->f;
    const size_t blk = J->blk;
    if (!J->backward) {
        for (size_t j = j0; j < j1; j += blk) {
            if (J->ck) memcpy(J->ck->fwd[j / blk].z, z, sizeof J->ck->fwd[0].z);
            reb__sec_span(f, z, 0, f->n_sec, J->in + j, J->out + j, j + blk < j1 ? blk : j1 - j, 0);
        }
        return;
    }
    for (size_t b = (j1 + blk - 1) / blk; b-- > j0 / blk;) {
        const size_t s0 = b * blk;
        if (J->ck) memcpy(J->ck->bwd[b].z, z, sizeof J->ck->bwd[0].z);
        reb__sec_span(f, z, 0, f->n_sec, J->out + s0, J->out + s0, s0 + blk < j1 ? blk : j1 - s0, 1);
    }
}

/* What segment k runs alone before its lanes part (pro = 1) or after it (pro = 0). */
static void reb__seg_alone(const reb__segjob *J, size_t k, double (*z)[2], int pro)
{
    reb_filter *f = J->f;
    const size_t G = f->seg, W = f->warm, end = (k + 1) * G;
    const int last = k + 1 == J->nseg;
    double *w = f->save + k * W;
    if (!J->backward && pro) {
        if (k == 0) {
            reb__filter_settle_into(f, z, J->p ? f->lead[0] : J->in[0]);
            reb__sec_span(f, z, 0, f->n_sec, f->lead, f->lead, J->p, 0);
        } else {
            reb__filter_settle_into(f, z, w[0]);
            reb__sec_span(f, z, 0, f->n_sec, w, w, W, 0);
        }
    } else if (!J->backward && last) {
        reb__seg_blocks(J, z, end, J->n);
        reb__sec_span(f, z, 0, f->n_sec, f->tail, f->tail, J->p, 0);
    } else if (J->backward && pro && last) {
        reb__filter_settle_into(f, z, J->p ? f->tail[J->p - 1] : J->out[J->n - 1]);
        reb__sec_span(f, z, 0, f->n_sec, f->tail, f->tail, J->p, 1);
        reb__seg_blocks(J, z, end, J->n);
    } else if (J->backward && pro) {
        reb__filter_settle_into(f, z, w[W - 1]);
        reb__sec_span(f, z, 0, f->n_sec, w, w, W, 1);
    }
}

static int reb__seg_run(void *ctx, size_t g, unsigned worker)
{
    (void)worker;
    const reb__segjob *J = ctx;
    const reb_filter *f = J->f;
    const size_t G = f->seg, blk = J->blk, nb = G / blk, k0 = g * J->lanes;
    const int L = (int)(k0 + J->lanes <= J->nseg ? J->lanes : J->nseg - k0);
    double z[REB__LANES][REB__MAX_SEC][2], (*zl[REB__LANES])[2];
    const double *in[REB__LANES];
    double *out[REB__LANES];
    memset(z, 0, sizeof z); /* the sections beyond n_sec: defined zeros in the checkpoints */
    for (int l = 0; l < REB__LANES; l++) zl[l] = z[l];
    for (int l = 0; l < L; l++) reb__seg_alone(J, k0 + (size_t)l, z[l], 1);
    for (size_t c = 0; c < nb; c++) {
        const size_t m = J->backward ? nb - 1 - c : c;
        for (int l = 0; l < L; l++) {
            const size_t j = (k0 + (size_t)l) * G + m * blk;
            if (J->ck) memcpy((J->backward ? J->ck->bwd : J->ck->fwd)[j / blk].z, z[l], sizeof z[l]);
            in[l] = J->in + j;
            out[l] = J->out + j;
        }
        reb__sec_span_lanes(f, zl, in, out, blk, J->backward, L);
    }
    for (int l = 0; l < L; l++) reb__seg_alone(J, k0 + (size_t)l, z[l], 0);
    return REB_OK;
}

/* Both passes segmented; the warm-up samples are saved before a pass overwrites them. */
static int reb__filtfilt_segments(reb_filter *f, const double *x, double *y, size_t n, size_t p, unsigned threads,
                                  const reb__ckpt *ck)
{
    const size_t G = f->seg, W = f->warm, nseg = n / G;
    for (size_t k = 1; k < nseg; k++) memcpy(f->save + k * W, x + k * G - W, W * sizeof *x);
    reb__segjob J = {f, x, y, n, p, nseg, ck ? ck->blk : REB__FBLK, 0, ck, (size_t)f->lanes};
    const size_t items = (nseg + J.lanes - 1) / J.lanes;
    int rc = reb__par_for(threads ? threads : 1, items, reb__seg_run, &J);
    if (rc) return rc;
    for (size_t k = 0; k + 1 < nseg; k++) memcpy(f->save + k * W, y + (k + 1) * G, W * sizeof *y);
    J.in = y;
    J.backward = 1;
    return reb__par_for(threads ? threads : 1, items, reb__seg_run, &J);
}

void reb__filter_set_lanes(reb_filter *f, int lanes) { f->lanes = lanes < 1 ? 1 : lanes > REB__LANES ? REB__LANES : lanes; }

void reb__filter_set_segments(reb_filter *f, int on)
{
    if (!on) f->seg = 0;
    else if (f->save) f->seg = REB__FSEG;
}

static int reb__filtfilt(reb_filter *f, const double *x, double *y, size_t n, unsigned threads, const reb__ckpt *ck,
                         int segments)
{
    assert(f && x && y);
    int rc = reb__filter_check(f, n);
    if (rc) return rc;
    if (n == 1) {
        /* A single sample: its own odd extension is a constant. */
        double g = reb_filter_gain(f, 0.0);
        y[0] = x[0] * g * g;
        return REB_OK;
    }
    size_t p = f->pad < n - 1 ? f->pad : n - 1;
    /* Extension sample for the mirror image x[i] of an end value x_end: odd (point-symmetric)
     * 2 x_end - x[i], or even (mirror) x[i]: ext = c x_end + sg x[i]. Both extensions are made
     * before the record is touched (y may alias x). The left extension's outputs are not needed:
     * the backward pass is cut at the record start. */
    const double c = f->even ? 0.0 : 2.0, sg = f->even ? 1.0 : -1.0;
    const double x0 = c * x[0], xn = c * x[n - 1];
    for (size_t i = 0; i < p; i++) f->lead[i] = x0 + sg * x[p - i];
    for (size_t i = 0; i < p; i++) f->tail[i] = xn + sg * x[n - 2 - i];
    if (segments && f->seg && n >= 2 * f->seg && (!ck || f->seg % ck->blk == 0))
        return reb__filtfilt_segments(f, x, y, n, p, threads, ck);
    reb__progress *prog = NULL;
    if (threads >= 2 && f->n_sec >= 4 && n >= REB__FPIPE_MIN && (rc = reb__progress_create(&prog)) != REB_OK)
        return rc;
    const size_t blk = ck ? ck->blk : REB__FBLK;
    reb__pass P = {f, 0, 0, 0, x, y, n, p, blk, f->lead, f->tail, f->lead[0], ck ? ck->fwd : NULL, NULL, NULL};
    if (p == 0) P.u_settle = x[0];
    rc = reb__pass_exec(&P, threads, prog);
    /* Backward pass: right extension (reversed), then the record, in place. */
    if (rc == REB_OK) {
        reb__pass Q = {f, 0, 0, 1, NULL, y, n, p, blk, f->tail, NULL, p ? f->tail[p - 1] : y[n - 1],
                       ck ? ck->bwd : NULL, NULL, NULL};
        rc = reb__pass_exec(&Q, threads, prog);
    }
    reb__progress_destroy(prog);
    return rc;
}

int reb__filtfilt_run(reb_filter *f, const double *x, double *y, size_t n, unsigned threads,
                      const reb__ckpt *ck)
{
    return reb__filtfilt(f, x, y, n, threads, ck, 1);
}

/* One thread: one recursion over the whole record (no segments: they would only change the bits). */
int reb_filter_filtfilt(reb_filter *f, const double *x, double *y, size_t n)
{
    return reb__filtfilt(f, x, y, n, 1, NULL, 0);
}

void reb__filtfilt_blocks(const reb_filter *f, const reb__ckpt *ck, size_t b, double *const *u, size_t len, int lanes)
{
    assert(lanes >= 1 && lanes <= REB__LANES);
    double z[REB__LANES][REB__MAX_SEC][2], (*zl[REB__LANES])[2];
    for (int l = 0; l < REB__LANES; l++) zl[l] = z[l];
    for (int l = 0; l < lanes; l++) memcpy(z[l], ck->fwd[b + (size_t)l].z, sizeof z[l]);
    reb__sec_span_lanes(f, zl, (const double *const *)u, u, len, 0, lanes);
    for (int l = 0; l < lanes; l++) memcpy(z[l], ck->bwd[b + (size_t)l].z, sizeof z[l]);
    reb__sec_span_lanes(f, zl, (const double *const *)u, u, len, 1, lanes);
}

void reb__filtfilt_block(const reb_filter *f, const reb__ckpt *ck, size_t b, double *u, size_t len)
{
    reb__filtfilt_blocks(f, ck, b, &u, len, 1);
}

void reb__filter_set_even(reb_filter *f) { f->even = 1; }

/* ---- envelope ----
 * The chain of envelope.h runs on one record buffer of n + 2 doubles (the caller's) and the
 * record's source, never on a second copy: the band-selected signal x is made in the buffer,
 * transformed in place into its Hilbert transform h (r2c, -j, c2r), and each block of x is then
 * recomputed from the source and the filters' checkpoints (REB__LANES blocks at a time side by side,
 * reb__filtfilt_blocks) to form |x + j h| in place. Memory: 8 bytes per sample for the buffer, plus
 * 4 for the spectrum's amplitudes, instead of the 16 + 4 of a copy of x beside the transform
 * buffer; and REB__LANES blocks of scratch per worker (2 MiB). */

struct reb__envchain {
    reb_envelope_config cfg;
    reb_filter *hp, *bp_lp, *env_lp;
    reb__rfft *fft;
    size_t nblk;
    reb__fstate *ck_mem; /* [4 nblk]: high-pass forward / backward, band-pass forward / backward */
    reb__ckpt ck_hp, ck_bp;
    double *part;        /* [nblk] partial sums (mean, window), combined in block order */
    unsigned workers;
    size_t lanes, slot;  /* blocks per worker at once (reb__env_magnitude), samples of each (<= REB__FBLK) */
    double *scratch;     /* [workers x lanes x slot] those blocks of every worker */
    double *keep;        /* [n] the caller's copy of the band-selected record, or NULL */
};

reb_envelope_config reb_envelope_config_default(size_t n, double fs_hz)
{
    reb_envelope_config c;
    memset(&c, 0, sizeof c);
    c.n = n;
    c.fs_hz = fs_hz;
    c.hp_hz = 2000.0;
    c.bp_hi_hz = 0.0;
    c.order = 4;
    c.lp_hz = 500.0;
    c.lp_order = 4;
    c.kind = REB_ENVELOPE_MAGNITUDE;
    c.remove_mean = 1;
    c.window = REB_WINDOW_NONE;
    return c;
}

static int reb__check_cutoff(const char *name, double f_hz, double fs_hz)
{
    if (!isfinite(f_hz) || f_hz < 0.0)
        return reb__error(REB_EINVAL, "envelope: %s %g Hz must be >= 0 (0 = off)", name, f_hz);
    if (f_hz >= 0.5 * fs_hz)
        return reb__error(REB_EINVAL, "envelope: %s %g Hz is at or above the Nyquist frequency %g Hz",
                          name, f_hz, 0.5 * fs_hz);
    return REB_OK;
}

void reb__envchain_destroy(reb__envchain *e)
{
    if (!e) return;
    reb__rfft_destroy(e->fft);
    free(e->scratch);
    free(e->part);
    free(e->ck_mem);
    reb_filter_destroy(e->env_lp);
    reb_filter_destroy(e->bp_lp);
    reb_filter_destroy(e->hp);
    free(e);
}

int reb__envchain_create(reb__envchain **out, const reb_envelope_config *cfg, unsigned threads, double *keep)
{
    assert(out && cfg);
    *out = NULL;
    const reb_envelope_config *c = cfg;
    int rc;
    if (c->n < 4 || c->n > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "envelope: record length %zu is outside 4..%d", c->n, INT_MAX);
    if (!isfinite(c->fs_hz) || c->fs_hz <= 0.0)
        return reb__error(REB_EINVAL, "envelope: sample rate %g Hz must be finite and > 0", c->fs_hz);
    if ((rc = reb__check_cutoff("high-pass cut-off", c->hp_hz, c->fs_hz)) ||
        (rc = reb__check_cutoff("band-pass upper edge", c->bp_hi_hz, c->fs_hz)) ||
        (rc = reb__check_cutoff("envelope low-pass cut-off", c->lp_hz, c->fs_hz)))
        return rc;
    if (c->bp_hi_hz > 0.0 && c->bp_hi_hz <= c->hp_hz)
        return reb__error(REB_EINVAL, "envelope: band-pass upper edge %g Hz must exceed the high-pass %g Hz",
                          c->bp_hi_hz, c->hp_hz);
    if (c->kind != REB_ENVELOPE_MAGNITUDE && c->kind != REB_ENVELOPE_SQUARED)
        return reb__error(REB_EINVAL, "envelope: unknown kind %d", (int)c->kind);
    if (c->window != REB_WINDOW_NONE && c->window != REB_WINDOW_HANN && c->window != REB_WINDOW_FLATTOP)
        return reb__error(REB_EINVAL, "envelope: unknown window kind %d", (int)c->window);

    reb__envchain *e = calloc(1, sizeof *e);
    if (!e) return reb__error(REB_ENOMEM, "out of memory (envelope)");
    e->cfg = *c;
    e->workers = threads ? threads : 1;
    const size_t n = c->n;
    if (c->hp_hz > 0.0 &&
        (rc = reb_filter_create(&e->hp, REB_FILTER_HIGHPASS, c->order, c->hp_hz, c->fs_hz, n)))
        goto fail;
    if (c->bp_hi_hz > 0.0 &&
        (rc = reb_filter_create(&e->bp_lp, REB_FILTER_LOWPASS, c->order, c->bp_hi_hz, c->fs_hz, n)))
        goto fail;
    if (c->lp_hz > 0.0 &&
        (rc = reb_filter_create(&e->env_lp, REB_FILTER_LOWPASS, c->lp_order, c->lp_hz, c->fs_hz, n)))
        goto fail;
    /* Sec. 3.1.2: the envelope low-pass smooths a non-negative level; its ends are extended by
     * mirroring (see envelope.h), not point-symmetrically. */
    if (e->env_lp) reb__filter_set_even(e->env_lp);
    e->nblk = (n + REB__FBLK - 1) / REB__FBLK;
    rc = REB_ENOMEM;
    e->ck_mem = reb__malloc_array(4 * e->nblk, sizeof *e->ck_mem);
    e->part = reb__malloc_array(e->nblk, sizeof *e->part);
    e->lanes = e->nblk < REB__LANES ? e->nblk : REB__LANES;
    e->slot = n < REB__FBLK ? n : REB__FBLK;
    e->keep = keep;
    if (!keep) e->scratch = reb__big_malloc_array((size_t)e->workers * e->lanes * e->slot, sizeof *e->scratch);
    if (!e->ck_mem || !e->part || (!keep && !e->scratch)) goto fail;
    e->ck_hp = (reb__ckpt){REB__FBLK, e->ck_mem, e->ck_mem + e->nblk};
    e->ck_bp = (reb__ckpt){REB__FBLK, e->ck_mem + 2 * e->nblk, e->ck_mem + 3 * e->nblk};
    if ((rc = reb__rfft_create(&e->fft, n, e->workers))) goto fail;
    *out = e;
    return REB_OK;
fail:
    reb__envchain_destroy(e);
    return rc;
}

size_t reb__envchain_n(const reb__envchain *e) { return e->cfg.n; }
reb__rfft *reb__envchain_rfft(reb__envchain *e) { return e->fft; }

typedef struct {
    reb__envchain *e;
    const reb__source *src;
    double *buf;
    double mean;
    unsigned threads;
} reb__envjob;

static size_t reb__blk_len(size_t n, size_t b) { return b * REB__FBLK + REB__FBLK <= n ? REB__FBLK : n - b * REB__FBLK; }

static int reb__env_fill(void *ctx, size_t b, unsigned worker)
{
    const reb__envjob *J = ctx;
    const size_t j0 = b * REB__FBLK, len = reb__blk_len(J->e->cfg.n, b);
    double *x = J->buf + j0;
    int rc = J->src->fill(J->src->ctx, j0, len, x, worker);
    if (rc) return rc;
    for (size_t i = 0; i < len; i++)
        if (!isfinite(x[i]))
            return reb__error(REB_EINVAL, "envelope input sample %zu is %s", j0 + i, isnan(x[i]) ? "NaN" : "infinite");
    return REB_OK;
}

/* Blocks g REB__LANES .. (g + 1) REB__LANES - 1 of the band-selected signal, recomputed (the
 * full-length ones side by side in lanes, a short last block alone), and the envelope |x + j h| in
 * place. */
static int reb__env_magnitude(void *ctx, size_t g, unsigned worker)
{
    const reb__envjob *J = ctx;
    reb__envchain *e = J->e;
    const size_t n = e->cfg.n, b0 = g * REB__LANES;
    const size_t nb = b0 + REB__LANES <= e->nblk ? REB__LANES : e->nblk - b0;
    double *u[REB__LANES];
    int full = 0;
    for (size_t l = 0; l < nb && e->keep; l++) u[l] = e->keep + (b0 + l) * REB__FBLK;
    for (size_t l = 0; l < nb && !e->keep; l++) {
        const size_t b = b0 + l, len = reb__blk_len(n, b);
        u[l] = e->scratch + ((size_t)worker * e->lanes + l) * e->slot;
        int rc = J->src->fill(J->src->ctx, b * REB__FBLK, len, u[l], worker);
        if (rc) return rc;
        if (len == REB__FBLK) full++;
    }
    reb_filter *const flt[2] = {e->hp, e->bp_lp};
    const reb__ckpt *const ck[2] = {&e->ck_hp, &e->ck_bp};
    for (int i = 0; i < 2 && !e->keep; i++) {
        if (!flt[i]) continue;
        if (full) reb__filtfilt_blocks(flt[i], ck[i], b0, u, REB__FBLK, full);
        if ((size_t)full < nb) reb__filtfilt_block(flt[i], ck[i], b0 + nb - 1, u[nb - 1], reb__blk_len(n, b0 + nb - 1));
    }
    /* c2r returned n H{x} */
    const double inv_n = 1.0 / (double)n;
    const int squared = e->cfg.kind == REB_ENVELOPE_SQUARED;
    for (size_t l = 0; l < nb; l++) {
        const size_t len = reb__blk_len(n, b0 + l);
        double *hb = J->buf + (b0 + l) * REB__FBLK;
        for (size_t i = 0; i < len; i++) {
            double h = hb[i] * inv_n, xr = u[l][i];
            double m2 = xr * xr + h * h;
            hb[i] = squared ? m2 : sqrt(m2);
        }
    }
    return REB_OK;
}

static int reb__env_keep(void *ctx, size_t b, unsigned worker)
{
    (void)worker;
    const reb__envjob *J = ctx;
    const size_t j0 = b * REB__FBLK;
    memcpy(J->e->keep + j0, J->buf + j0, reb__blk_len(J->e->cfg.n, b) * sizeof *J->buf);
    return REB_OK;
}

static int reb__env_sum(void *ctx, size_t b, unsigned worker)
{
    (void)worker;
    const reb__envjob *J = ctx;
    const size_t j0 = b * REB__FBLK, len = reb__blk_len(J->e->cfg.n, b);
    double s = 0.0;
    for (size_t i = 0; i < len; i++) s += J->buf[j0 + i];
    J->e->part[b] = s;
    return REB_OK;
}

static int reb__env_center(void *ctx, size_t b, unsigned worker)
{
    (void)worker;
    const reb__envjob *J = ctx;
    const size_t j0 = b * REB__FBLK, len = reb__blk_len(J->e->cfg.n, b);
    double *x = J->buf + j0;
    if (J->e->cfg.remove_mean)
        for (size_t i = 0; i < len; i++) x[i] -= J->mean;
    /* Only an overflow (|z|^2 beyond the double range) can make it non-finite here. */
    for (size_t i = 0; i < len; i++)
        if (!isfinite(x[i]))
            return reb__error(REB_EINVAL, "envelope sample %zu overflows the double range (input too "
                              "large: |x| of order 1e154 or more)", j0 + i);
    return REB_OK;
}

/* The partial sums of the blocks added in block order: the same value at any thread count. */
static double reb__env_total(const reb__envchain *e)
{
    double s = 0.0;
    for (size_t b = 0; b < e->nblk; b++) s += e->part[b];
    return s;
}

int reb__envchain_run(reb__envchain *e, const reb__source *src, double *buf, double *amp, unsigned threads,
                      const reb__env_hooks *hooks)
{
    assert(e && src && buf);
    const size_t n = e->cfg.n;
    if (threads > e->workers) threads = e->workers;
    if (threads == 0) threads = 1;
    reb__envjob J = {e, src, buf, 0.0, threads};
    int rc = reb__par_for(threads, e->nblk, reb__env_fill, &J);
    if (rc) return rc;
    if (hooks && hooks->on_input && (rc = hooks->on_input(hooks->ctx, buf, n))) return rc;

    /* 1. Band selection, zero phase (Sec. 3.1.2: high-pass 2 kHz removes the low-frequency
     * structural response and keeps the resonances excited by the impacts). */
    if (e->hp && (rc = reb__filtfilt_run(e->hp, buf, buf, n, threads, &e->ck_hp))) return rc;
    if (e->bp_lp && (rc = reb__filtfilt_run(e->bp_lp, buf, buf, n, threads, &e->ck_bp))) return rc;

    /* 2. Hilbert transform by FFT: H{x} = IDFT(-j sgn(k) X_k); DC and Nyquist carry no
     * quadrature part. The inverse returns n H{x}; x is recomputed block by block (or kept). */
    if (e->keep) (void)reb__par_for(threads, e->nblk, reb__env_keep, &J);
    reb__rfft_hilbert_transform(e->fft, buf, threads);
    if ((rc = reb__par_for(threads, (e->nblk + REB__LANES - 1) / REB__LANES, reb__env_magnitude, &J))) return rc;

    /* 3. Envelope low-pass (default 500 Hz: keeps the fault harmonics, drops the carrier residue). */
    if (e->env_lp && (rc = reb__filtfilt_run(e->env_lp, buf, buf, n, threads, NULL))) return rc;

    /* 4. Mean removal: the envelope spectrum shows the modulation, not the envelope's DC. */
    if (e->cfg.remove_mean) {
        (void)reb__par_for(threads, e->nblk, reb__env_sum, &J);
        J.mean = reb__env_total(e) / (double)n;
    }
    if ((rc = reb__par_for(threads, e->nblk, reb__env_center, &J))) return rc;
    if (hooks && hooks->on_envelope && (rc = hooks->on_envelope(hooks->ctx, buf, n))) return rc;
    if (!amp) return REB_OK;

    /* The envelope spectrum, in the scaling of spectrum.h (coherent sum of the window). */
    double sum_w = reb__window_apply(e->cfg.window, buf, n, e->part, threads);
    reb__rfft_forward_amplitude(e->fft, buf, sum_w, amp, threads);
    return REB_OK;
}

/* ---- the public envelope object: the chain on its own buffer, the record copied in ---- */

struct reb_envelope {
    reb__envchain *ch;
    double *buf;  /* [reb__rfft_buflen(n)] */
    double *env;  /* caller's envelope array of the current call, or NULL */
};

static int reb__copy_fill(void *ctx, size_t j0, size_t len, double *out, unsigned worker)
{
    (void)worker;
    memcpy(out, (const double *)ctx + j0, len * sizeof *out);
    return REB_OK;
}

static int reb__copy_envelope(void *ctx, const double *env, size_t n)
{
    reb_envelope *e = ctx;
    if (e->env) memcpy(e->env, env, n * sizeof *env);
    return REB_OK;
}

int reb_envelope_create(reb_envelope **out, const reb_envelope_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    reb_envelope *e = calloc(1, sizeof *e);
    if (!e) return reb__error(REB_ENOMEM, "out of memory (envelope)");
    int rc = reb__envchain_create(&e->ch, cfg, 1, NULL);
    if (rc == REB_OK && !(e->buf = reb__rfft_buf_alloc(cfg->n))) rc = REB_ENOMEM;
    if (rc) {
        reb_envelope_destroy(e);
        return rc;
    }
    *out = e;
    return REB_OK;
}

void reb_envelope_destroy(reb_envelope *e)
{
    if (!e) return;
    reb__envchain_destroy(e->ch);
    reb__rfft_buf_free(e->buf);
    free(e);
}

double reb_envelope_df_hz(const reb_envelope *e) { return e->ch->cfg.fs_hz / (double)e->ch->cfg.n; }

int reb_envelope_execute(reb_envelope *e, const double *x, double *env)
{
    assert(e && x && env);
    return reb_envelope_spectrum(e, x, env, NULL);
}

int reb_envelope_spectrum(reb_envelope *e, const double *x, double *env, double *amp)
{
    assert(e && x);
    reb__source src = {reb__copy_fill, (void *)(uintptr_t)x};
    e->env = env;
    reb__env_hooks hk = {NULL, reb__copy_envelope, e};
    int rc = reb__envchain_run(e->ch, &src, e->buf, amp, 1, &hk);
    e->env = NULL;
    return rc;
}

/* ---- line finder ---- */

reb_line_config reb_line_config_default(void)
{
    reb_line_config c = {3, 0.01, 1.0, 0.5};
    return c;
}

int reb_spectrum_peak(const double *amp, size_t n_bins, double df, double lo, double hi,
                      size_t *bin, double *value)
{
    assert(amp && bin);
    if (!(df > 0.0) || !(lo <= hi))
        return reb__error(REB_EINVAL, "spectrum peak: need df > 0 and lo <= hi (df %g, %g..%g)", df,
                          lo, hi);
    double klo = ceil(fmax(lo, 0.0) / df - 1e-9), khi = floor(hi / df + 1e-9);
    if (khi >= (double)n_bins) khi = (double)n_bins - 1.0;
    if (klo > khi)
        return reb__error(REB_ENODATA, "spectrum peak: no bin between %g and %g", lo, hi);
    size_t best = (size_t)klo;
    for (size_t k = (size_t)klo; k <= (size_t)khi; k++)
        if (amp[k] > amp[best]) best = k;
    *bin = best;
    if (value) *value = amp[best];
    return REB_OK;
}

/* Vertex of the parabola through log-amplitudes of three bins (Gaussian interpolation), in bins. */
static double reb__interp_offset(const double *amp, size_t n_bins, size_t k)
{
    if (k == 0 || k + 1 >= n_bins) return 0.0;
    double a = amp[k - 1], b = amp[k], c = amp[k + 1];
    if (!(a > 0.0 && b > 0.0 && c > 0.0)) return 0.0;
    a = log(a);
    b = log(b);
    c = log(c);
    double d = a - 2.0 * b + c;
    if (!(d < 0.0)) return 0.0;
    double off = 0.5 * (a - c) / d;
    return fmax(-0.5, fmin(0.5, off));
}

int reb_lines_find(const double *amp, size_t n_bins, double df, const double *fault, size_t n_fault,
                   const reb_line_config *cfg, reb_line *lines)
{
    assert(amp && fault && cfg && lines);
    if (!(df > 0.0) || !isfinite(df)) return reb__error(REB_EINVAL, "lines: bin spacing %g must be > 0", df);
    if (cfg->harmonics == 0) return reb__error(REB_EINVAL, "lines: harmonics must be >= 1");
    if (!(cfg->tol_rel >= 0.0) || !(cfg->tol_bins >= 0.0) || !(cfg->band_rel > 0.0))
        return reb__error(REB_EINVAL, "lines: tolerances must be >= 0 and the band > 0");
    for (size_t j = 0; j < n_fault; j++)
        if (!(fault[j] > 0.0) || !isfinite(fault[j]))
            return reb__error(REB_EINVAL, "lines: fault frequency %zu (%g) must be finite and > 0", j,
                              fault[j]);
    double *tmp = reb__malloc_array(n_bins ? n_bins : 1, sizeof *tmp);
    if (!tmp) return REB_ENOMEM;
    for (size_t j = 0; j < n_fault; j++) {
        for (unsigned h = 1; h <= cfg->harmonics; h++) {
            reb_line *l = &lines[j * cfg->harmonics + h - 1];
            memset(l, 0, sizeof *l);
            l->harmonic = h;
            l->f_nominal = h * fault[j];
            l->bin = n_bins;
            double half = fmax(cfg->tol_rel * l->f_nominal, cfg->tol_bins * df);
            size_t k;
            if (reb_spectrum_peak(amp, n_bins, df, l->f_nominal - half, l->f_nominal + half, &k,
                                  &l->amplitude) != REB_OK) {
                reb_clear_error();
                continue;
            }
            l->bin = k;
            l->f_peak = (double)k * df;
            l->f_interp = ((double)k + reb__interp_offset(amp, n_bins, k)) * df;
            double blo = l->f_nominal - cfg->band_rel * fault[j];
            double bhi = l->f_nominal + cfg->band_rel * fault[j];
            double klo = fmax(0.0, ceil(blo / df)), khi = fmin((double)n_bins - 1.0, floor(bhi / df));
            if (khi >= klo) {
                size_t a = (size_t)klo, m = (size_t)khi - a + 1;
                l->median = reb__median(amp + a, m, tmp);
                l->prominence = l->median > 0.0 ? l->amplitude / l->median : 0.0;
            }
        }
    }
    free(tmp);
    return REB_OK;
}
