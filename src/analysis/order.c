/* Angular resampling between markers (Sec. 3.2.4), envelope order spectrum (Sec. 3.2.5) and the
 * line sharpness measure. Conventions: include/rebsim/order.h.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/order.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_integration.h>
#include <gsl/gsl_sf_gamma.h>
#include <gsl/gsl_statistics_double.h>

#include "analysis/analysis_internal.h"
#include "analysis/rfft_internal.h"
#include "core/bigmem.h"
#include "core/error_internal.h"
#include "rebsim/error.h"
#include "rebsim/marker.h"

/* The time signal lies on the uniform grid t_i = i / fs, so the interval of an instant is found
 * by one multiplication and the interpolants need only local data: linear and Steffen's monotone
 * cubic nothing stored, the natural cubic spline its second-derivative coefficients, which are
 * solved per window of the record around the instants of one block of angle samples (below).
 * (The values are those of GSL's gsl_interp_linear / _cspline / _steffen on that grid, to
 * rounding: tests/test_order.c compares them; GSL's objects would hold the grid and four or five
 * coefficient arrays of the record's length.) */

/* Margin of a spline window beyond the samples it serves: the coefficients of the natural spline
 * of the whole record and of a window agree where the window's own ends are this far away (the
 * influence of an end decays by 2 - sqrt(3) = 0.268 per sample: 0.268^64 = 3e-37). */
#define REB__SPLINE_MARGIN 64
/* Time samples one window may cover (the scratch per worker); longer blocks are split. */
#define REB__SPAN_MAX ((size_t)1 << 17)

struct reb_resampler {
    reb_resample_config cfg;
    size_t n, m, len;
    double *t_mark;    /* [m] marker times */
    double *slope;     /* [m] dt/dcycle at each marker (cubic map) */
    double *u;         /* [spc] i / spc, the position within a cycle */
    double *work;      /* [n] anti-aliased copy, NULL without anti-alias */
    reb_filter *aa;
    unsigned workers;
    double *scratch;   /* [workers] x 2 (REB__SPAN_MAX + 2 margin + 4): window values, coefficients */
    int own_scratch;   /* scratch allocated here (else the caller's) */
};

struct reb_order_analysis {
    reb_resampler *rs;
    reb__envchain *ch;
    double *buf;       /* the chain's work buffer; receives the angle-domain signal */
    double *angle, *env; /* caller arrays of the current execute, or NULL */
    double spr;        /* samples per shaft revolution */
    double df;         /* order bin */
};

reb_resample_config reb_resample_config_default(double fs_hz, double order)
{
    reb_resample_config c = {fs_hz, order, 64, REB_ORDER_CSPLINE, REB_MAP_LINEAR, 0.0, 8};
    return c;
}

int reb__smooth7(size_t v)
{
    if (v == 0) return 0;
    while (v % 2 == 0) v /= 2;
    while (v % 3 == 0) v /= 3;
    while (v % 5 == 0) v /= 5;
    while (v % 7 == 0) v /= 7;
    return v == 1;
}

size_t reb__smooth7_below(size_t v)
{
    while (v > 1 && !reb__smooth7(v)) v--;
    return v;
}

size_t reb_order_auto_spc(const double *t_s, size_t m, double fs_hz)
{
    assert(t_s || m == 0);
    if (m < 2 || !(fs_hz > 0.0) || !isfinite(fs_hz)) return 0;
    double longest = 0.0;
    for (size_t k = 0; k + 1 < m; k++) {
        double d = t_s[k + 1] - t_s[k];
        if (!(d > 0.0) || !isfinite(d)) return 0;
        longest = fmax(longest, d);
    }
    double want = fmax(8.0, ceil(longest * fs_hz - 1e-9));
    if (!(want < 1e15)) return 0;
    size_t v = (size_t)want;
    while (!reb__smooth7(v)) v++;
    return v;
}

/* Natural cubic spline through y[w] (w >= 3) at unit spacing: on [i, i+1],
 * S(i + u) = y_i + u (b_i + u (c_i + u d_i)), b_i = y_{i+1} - y_i - (c_{i+1} + 2 c_i) / 3,
 * d_i = (c_{i+1} - c_i) / 3, with c_0 = c_{w-1} = 0 and the continuity of S'':
 *   c_{i-1} + 4 c_i + c_{i+1} = 3 (y_{i+1} - 2 y_i + y_{i-1}),  0 < i < w - 1.
 * Thomas algorithm: the eliminated super-diagonal q_i = 1 / (4 - q_{i-1}), q_1 = 1/4, converges
 * to 2 - sqrt(3) (error x 0.072 per step); after REB__QN steps it is that limit to the last bit,
 * so a short table replaces an array of the record's length. c[] holds the forward-eliminated
 * right-hand sides, then the solution. */
#define REB__QN 48
static void reb__cspline_coeffs(const double *y, size_t n, double *c)
{
    double q[REB__QN];
    q[0] = 0.0;
    for (size_t i = 1; i < REB__QN; i++) q[i] = 1.0 / (4.0 - q[i - 1]);
    c[0] = 0.0;
    c[n - 1] = 0.0;
    double d = 0.0;
    for (size_t i = 1; i + 1 < n; i++) {
        d = (3.0 * (y[i + 1] - 2.0 * y[i] + y[i - 1]) - d) * q[i < REB__QN ? i : REB__QN - 1];
        c[i] = d;
    }
    for (size_t i = n - 2; i-- > 1;) c[i] -= q[i < REB__QN ? i : REB__QN - 1] * c[i + 1];
}

/* Steffen's slope at record index i from the window values Y (Y[0] = index a; unit spacing;
 * one-sided "simplest" choice at the record's ends, as GSL):
 * (sgn s_{i-1} + sgn s_i) min(|s_{i-1}|, |s_i|, |s_{i-1} + s_i| / 4), s_i = y_{i+1} - y_i. */
static double reb__steffen_slope(const double *Y, size_t a, size_t n, size_t i)
{
    const double *y = Y + (i - a);
    if (i == 0) return y[1] - y[0];
    if (i == n - 1) return y[0] - y[-1];
    double s0 = y[0] - y[-1], s1 = y[1] - y[0], p = 0.5 * (s0 + s1);
    double m = fmin(fabs(s0), fmin(fabs(s1), 0.5 * fabs(p)));
    return (copysign(1.0, s0) + copysign(1.0, s1)) * m;
}

/* Signal value at record position x in samples, 0 <= x <= n - 1, from the window [a, a + w)
 * holding the values Y and (cspline) the coefficients C; the window holds the samples used. */
static double reb__interp_at(const reb_resampler *r, const double *Y, const double *C, size_t a, double x)
{
    const size_t n = r->n;
    size_t i = (size_t)x;
    if (i >= n - 1) i = n - 2;
    const double u = x - (double)i, y0 = Y[i - a], y1 = Y[i + 1 - a];
    switch (r->cfg.interp) {
    case REB_ORDER_LINEAR:
        return y0 + u * (y1 - y0);
    case REB_ORDER_CSPLINE: {
        const double c0 = C[i - a], c1 = C[i + 1 - a];
        const double b = (y1 - y0) - (c1 + 2.0 * c0) / 3.0, d = (c1 - c0) / 3.0;
        return y0 + u * (b + u * (c0 + u * d));
    }
    case REB_ORDER_STEFFEN: {
        /* Hermite cubic with Steffen's slopes: y0 + u (g0 + u (bb + u aa)). */
        const double g0 = reb__steffen_slope(Y, a, n, i), g1 = reb__steffen_slope(Y, a, n, i + 1);
        const double s = y1 - y0, aa = g0 + g1 - 2.0 * s, bb = 3.0 * s - 2.0 * g0 - g1;
        return y0 + u * (g0 + u * (bb + u * aa));
    }
    }
    return NAN;
}

/* Record position (in samples, clamped to the grid) of angle sample j = k spc + i. */
static double reb__angle_pos(const reb_resampler *r, size_t k, size_t i, double *t_out)
{
    const double t0 = r->t_mark[k], t1 = r->t_mark[k + 1], dtk = t1 - t0;
    double u = r->u[i], t; /* i / spc */
    if (r->cfg.map == REB_MAP_LINEAR) {
        t = t0 + u * dtk;
    } else {
        const double s0 = r->slope[k], s1 = r->slope[k + 1], u2 = u * u, u3 = u2 * u;
        t = (2 * u3 - 3 * u2 + 1) * t0 + (u3 - 2 * u2 + u) * s0 + (-2 * u3 + 3 * u2) * t1 + (u3 - u2) * s1;
    }
    if (t_out) *t_out = t;
    /* Clamp to the grid: a cubic map may overshoot the last marker by rounding. */
    const double x = t * r->cfg.fs_hz, x_max = (double)(r->n - 1);
    return x > x_max ? x_max : x > 0.0 ? x : 0.0;
}

/* Angle samples j0 .. j0 + len - 1 into out: their record positions first (in out), the window of
 * record samples they need (with the spline margin, clipped at the record's ends), its values as
 * doubles and its spline coefficients in the worker's scratch, then the values. A block whose
 * window would exceed the scratch is split in halves; the split depends on (j0, len) only, so the
 * same block gives the same bits whichever worker runs it. */
static void reb__resample_span(const reb_resampler *r, const reb__samples *src, size_t j0, size_t len, double *out,
                               unsigned worker)
{
    const size_t n = r->n, M = REB__SPLINE_MARGIN, spc = r->cfg.samples_per_cycle;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t j = 0, k = j0 / spc, i = j0 % spc; j < len; j++) {
        out[j] = reb__angle_pos(r, k, i, NULL);
        if (out[j] < lo) lo = out[j];
        if (out[j] > hi) hi = out[j];
        if (++i == spc) {
            i = 0;
            k++;
        }
    }
    size_t i_lo = (size_t)lo, i_hi = (size_t)hi + 2; /* interpolation reads i - 1 .. i + 2 */
    size_t a = i_lo > M + 1 ? i_lo - M - 1 : 0, b = i_hi + M + 1 < n ? i_hi + M + 1 : n;
    if (b - a > REB__SPAN_MAX && len > 1) {
        reb__resample_span(r, src, j0, len / 2, out, worker);
        reb__resample_span(r, src, j0 + len / 2, len - len / 2, out + len / 2, worker);
        return;
    }
    double *Y = r->scratch + (size_t)worker * 2 * (REB__SPAN_MAX + 2 * M + 4), *C = Y + REB__SPAN_MAX + 2 * M + 4;
    if (src->x)
        memcpy(Y, src->x + a, (b - a) * sizeof *Y);
    else
        for (size_t i = a; i < b; i++) Y[i - a] = (double)src->xf[i];
    if (r->cfg.interp == REB_ORDER_CSPLINE) reb__cspline_coeffs(Y, b - a, C);
    for (size_t j = 0; j < len; j++) out[j] = reb__interp_at(r, Y, C, a, out[j]);
}

int reb__resampler_fill(const reb_resampler *r, const reb__samples *src, size_t j0, size_t len, double *out,
                        unsigned worker)
{
    reb__samples s = *src;
    if (r->work) s = (reb__samples){r->work, NULL}; /* anti-aliased by reb__resampler_prepare */
    for (size_t k = 0; k < len; k += REB__FBLK)
        reb__resample_span(r, &s, j0 + k, len - k < REB__FBLK ? len - k : REB__FBLK, out + k, worker);
    return REB_OK;
}

int reb__resampler_prepare(reb_resampler *r, const reb__samples *src, unsigned threads)
{
    if (!r->aa) return REB_OK;
    if (src->x) return reb__filtfilt_run(r->aa, src->x, r->work, r->n, threads, NULL);
    for (size_t i = 0; i < r->n; i++) r->work[i] = (double)src->xf[i];
    return reb__filtfilt_run(r->aa, r->work, r->work, r->n, threads, NULL);
}

size_t reb__resampler_scratch_len(unsigned threads)
{
    return (size_t)(threads ? threads : 1) * 2 * (REB__SPAN_MAX + 2 * REB__SPLINE_MARGIN + 4);
}

int reb__resampler_create(reb_resampler **out, const reb_resample_config *cfg, size_t n, const double *t_s,
                          size_t m, unsigned threads, double *scratch)
{
    assert(out && cfg && (t_s || m == 0));
    *out = NULL;
    if (cfg->interp != REB_ORDER_LINEAR && cfg->interp != REB_ORDER_CSPLINE &&
        cfg->interp != REB_ORDER_STEFFEN)
        return reb__error(REB_EINVAL, "resampling: unknown interpolation %d", (int)cfg->interp);
    const size_t n_min = cfg->interp == REB_ORDER_LINEAR ? 2 : 3;
    if (cfg->map != REB_MAP_LINEAR && cfg->map != REB_MAP_CUBIC)
        return reb__error(REB_EINVAL, "resampling: unknown angle map %d", (int)cfg->map);
    if (!(cfg->fs_hz > 0.0) || !isfinite(cfg->fs_hz))
        return reb__error(REB_EINVAL, "resampling: sample rate %g must be > 0", cfg->fs_hz);
    if (!(cfg->order > 0.0) || !isfinite(cfg->order))
        return reb__error(REB_EINVAL, "resampling: order %g must be > 0", cfg->order);
    if (cfg->samples_per_cycle < 2)
        return reb__error(REB_EINVAL, "resampling: %zu samples per cycle (need >= 2)", cfg->samples_per_cycle);
    if (n < n_min)
        return reb__error(REB_EINVAL, "resampling: signal of %zu samples is too short (need %zu)", n,
                          n_min);
    if (m < 2) return reb__error(REB_EINVAL, "resampling: %zu markers given, at least 2 are needed", m);
    int rc = reb__check_increasing(t_s, m, "marker");
    if (rc) return rc;
    double t_end = (double)(n - 1) / cfg->fs_hz;
    if (t_s[0] < 0.0 || t_s[m - 1] > t_end * (1.0 + 1e-12))
        return reb__error(REB_ERANGE, "resampling: markers span %.9g..%.9g s, the signal 0..%.9g s",
                          t_s[0], t_s[m - 1], t_end);
    if ((m - 1) > ((size_t)-1) / cfg->samples_per_cycle)
        return reb__error(REB_ENOMEM, "resampling: output length overflows");
    if (!(cfg->antialias_hz >= 0.0) || !isfinite(cfg->antialias_hz))
        return reb__error(REB_EINVAL, "resampling: anti-alias cut-off %g must be >= 0", cfg->antialias_hz);

    reb_resampler *r = calloc(1, sizeof *r);
    if (!r) return reb__error(REB_ENOMEM, "out of memory (resampler)");
    r->cfg = *cfg;
    r->n = n;
    r->m = m;
    r->len = (m - 1) * cfg->samples_per_cycle;
    r->workers = threads ? threads : 1;
    rc = REB_ENOMEM;
    r->t_mark = reb__malloc_array(m, sizeof *r->t_mark);
    r->slope = reb__malloc_array(m, sizeof *r->slope);
    r->u = reb__malloc_array(cfg->samples_per_cycle, sizeof *r->u);
    r->own_scratch = !scratch;
    r->scratch = scratch ? scratch : reb__big_alloc(reb__resampler_scratch_len(r->workers) * sizeof *r->scratch);
    if (!r->t_mark || !r->slope || !r->u || !r->scratch) goto fail;
    memcpy(r->t_mark, t_s, m * sizeof *t_s);
    for (size_t i = 0; i < cfg->samples_per_cycle; i++) r->u[i] = (double)i / (double)cfg->samples_per_cycle;
    /* Hermite slopes dt/dc: centred inside, second-order one-sided at the ends (linear for m = 2). */
    for (size_t k = 0; k < m; k++) {
        if (m == 2) r->slope[k] = t_s[1] - t_s[0];
        else if (k == 0) r->slope[k] = 0.5 * (-3.0 * t_s[0] + 4.0 * t_s[1] - t_s[2]);
        else if (k == m - 1) r->slope[k] = 0.5 * (3.0 * t_s[m - 1] - 4.0 * t_s[m - 2] + t_s[m - 3]);
        else r->slope[k] = 0.5 * (t_s[k + 1] - t_s[k - 1]);
    }
    if (cfg->antialias_hz > 0.0) {
        if ((rc = reb_filter_create(&r->aa, REB_FILTER_LOWPASS, cfg->antialias_order,
                                    cfg->antialias_hz, cfg->fs_hz, n))) {
            reb__error_context(rc, "anti-alias filter: ");
            goto fail;
        }
        rc = REB_ENOMEM;
        if (!(r->work = reb__big_malloc_array(n, sizeof *r->work))) goto fail;
    }
    *out = r;
    return REB_OK;
fail:
    if (rc == REB_ENOMEM && !reb_last_error()[0]) reb__error(REB_ENOMEM, "out of memory (resampler)");
    reb_resampler_destroy(r);
    return rc;
}

int reb_resampler_create(reb_resampler **out, const reb_resample_config *cfg, size_t n,
                         const double *t_s, size_t m)
{
    return reb__resampler_create(out, cfg, n, t_s, m, 1, NULL);
}

void reb_resampler_destroy(reb_resampler *r)
{
    if (!r) return;
    reb_filter_destroy(r->aa);
    free(r->work);
    if (r->own_scratch) reb__big_free(r->scratch);
    free(r->u);
    free(r->slope);
    free(r->t_mark);
    free(r);
}

size_t reb_resampler_len(const reb_resampler *r) { return r->len; }

int reb_resampler_execute(reb_resampler *r, const double *x, double *y, double *t_out,
                          double *angle_rev)
{
    assert(r && x && y);
    int rc = reb__check_finite(x, r->n, "resampling input");
    if (rc) return rc;
    reb__samples src = {x, NULL};
    if ((rc = reb__resampler_prepare(r, &src, 1))) return rc;
    (void)reb__resampler_fill(r, &src, 0, r->len, y, 0);
    const size_t spc = r->cfg.samples_per_cycle;
    const double per_rev = (double)spc * r->cfg.order;
    for (size_t j = 0; j < r->len && (t_out || angle_rev); j++) {
        if (t_out) (void)reb__angle_pos(r, j / spc, j % spc, &t_out[j]);
        if (angle_rev) angle_rev[j] = (double)j / per_rev;
    }
    return REB_OK;
}

/* ---- envelope order spectrum ---- */

reb_order_config reb_order_config_default(double fs_hz, double order, double shaft_hz)
{
    reb_order_config c;
    c.resample = reb_resample_config_default(fs_hz, order);
    c.shaft_hz = shaft_hz;
    c.env = reb_envelope_config_default(0, 1.0);
    return c;
}

int reb__order_envelope_config(const reb_order_config *cfg, size_t len, reb_envelope_config *ec, double *spr)
{
    if (!(cfg->shaft_hz > 0.0) || !isfinite(cfg->shaft_hz))
        return reb__error(REB_EINVAL, "order analysis: nominal shaft speed %g Hz must be > 0", cfg->shaft_hz);
    /* Sec. 3.2.5: cut-offs in Hz become shaft orders (Hz / nominal shaft speed); the angle-domain
     * "sample rate" is samples per shaft revolution. */
    *spr = (double)cfg->resample.samples_per_cycle * cfg->resample.order;
    *ec = cfg->env;
    ec->n = len;
    ec->fs_hz = *spr;
    ec->hp_hz = cfg->env.hp_hz / cfg->shaft_hz;
    ec->bp_hi_hz = cfg->env.bp_hi_hz / cfg->shaft_hz;
    ec->lp_hz = cfg->env.lp_hz / cfg->shaft_hz;
    return REB_OK;
}

int reb_order_create(reb_order_analysis **out, const reb_order_config *cfg, size_t n,
                     const double *t_s, size_t m)
{
    assert(out && cfg);
    *out = NULL;
    reb_envelope_config ec;
    double spr = 0.0;
    int rc = reb__order_envelope_config(cfg, 1, &ec, &spr);
    if (rc) return rc;
    reb_order_analysis *o = calloc(1, sizeof *o);
    if (!o) return reb__error(REB_ENOMEM, "out of memory (order analysis)");
    if ((rc = reb_resampler_create(&o->rs, &cfg->resample, n, t_s, m))) goto fail;
    size_t len = reb_resampler_len(o->rs);
    (void)reb__order_envelope_config(cfg, len, &ec, &spr);
    o->spr = spr;
    o->df = o->spr / (double)len;
    if ((rc = reb__envchain_create(&o->ch, &ec, 1, NULL))) {
        reb__error_context(rc, "order envelope (cut-offs %g / %g order, %g samples/rev): ", ec.hp_hz,
                           ec.lp_hz, o->spr);
        goto fail;
    }
    if (!(o->buf = reb__rfft_buf_alloc(len))) {
        rc = REB_ENOMEM;
        goto fail;
    }
    *out = o;
    return REB_OK;
fail:
    reb_order_destroy(o);
    return rc;
}

int reb_order_create_from_speed(reb_order_analysis **out, const reb_order_config *cfg,
                                size_t n_signal, const double *speed_hz, size_t n_speed)
{
    assert(out && cfg && speed_hz);
    *out = NULL;
    if (n_speed != n_signal)
        return reb__error(REB_EINVAL, "signal (%zu samples) and speed (%zu samples) have different lengths",
                          n_signal, n_speed);
    reb_recon_config rc = reb_recon_config_default(cfg->resample.fs_hz, cfg->resample.order);
    size_t m = 0;
    int r = reb_markers_reconstruct(&rc, speed_hz, n_speed, NULL, NULL, 0, &m);
    if (r != REB_OK && r != REB_ERANGE) return r;
    double *t = reb__malloc_array(m, sizeof *t);
    if (!t) return REB_ENOMEM;
    r = reb_markers_reconstruct(&rc, speed_hz, n_speed, NULL, t, m, &m);
    if (r == REB_OK) r = reb_order_create(out, cfg, n_signal, t, m);
    free(t);
    return r;
}

void reb_order_destroy(reb_order_analysis *o)
{
    if (!o) return;
    reb__rfft_buf_free(o->buf);
    reb__envchain_destroy(o->ch);
    reb_resampler_destroy(o->rs);
    free(o);
}

size_t reb_order_len(const reb_order_analysis *o) { return reb_resampler_len(o->rs); }
size_t reb_order_spectrum_len(const reb_order_analysis *o) { return reb_spectrum_len(reb_order_len(o)); }
double reb_order_df(const reb_order_analysis *o) { return o->df; }
double reb_order_samples_per_rev(const reb_order_analysis *o) { return o->spr; }
const reb_resampler *reb_order_resampler(const reb_order_analysis *o) { return o->rs; }

typedef struct {
    const reb_resampler *r;
    reb__samples src;
} reb__rs_source;

int reb__resampler_source_fill(void *ctx, size_t j0, size_t len, double *out, unsigned worker)
{
    const reb__rs_source *s = ctx;
    return reb__resampler_fill(s->r, &s->src, j0, len, out, worker);
}

static int reb__order_copy_angle(void *ctx, const double *x, size_t n)
{
    reb_order_analysis *o = ctx;
    if (o->angle) memcpy(o->angle, x, n * sizeof *x);
    return REB_OK;
}

static int reb__order_copy_env(void *ctx, const double *x, size_t n)
{
    reb_order_analysis *o = ctx;
    if (o->env) memcpy(o->env, x, n * sizeof *x);
    return REB_OK;
}

int reb_order_execute(reb_order_analysis *o, const double *x, double *angle, double *env, double *amp)
{
    assert(o && x && amp);
    int rc = reb__check_finite(x, o->rs->n, "resampling input");
    if (rc) return rc;
    reb__rs_source rs = {o->rs, {x, NULL}};
    if ((rc = reb__resampler_prepare(o->rs, &rs.src, 1))) return rc;
    reb__source src = {reb__resampler_source_fill, &rs};
    o->angle = angle;
    o->env = env;
    reb__env_hooks hk = {reb__order_copy_angle, reb__order_copy_env, o};
    rc = reb__envchain_run(o->ch, &src, o->buf, amp, 1, &hk);
    o->angle = o->env = NULL;
    return rc;
}

/* ---- sharpness ---- */

/* Noise alone: M band amplitudes and m flank amplitudes, all Rayleigh of one scale. The floor is
 * the k-th smallest flank amplitude, k = ceil(m / 2) (order.h); its quantile u follows Beta(k,
 * m - k + 1), and a band amplitude exceeds t times it with probability (1 - u)^(t^2). So
 *   P_fa(t) = int_0^1 beta(u; k, m - k + 1) [1 - (1 - (1 - u)^(t^2))^M] du,
 * integrated over the beta density's +/- 12 sigma. */
typedef struct {
    double a, b, t2, M, lnbeta;
} reb__fa_par;

static double reb__fa_integrand(double u, void *par)
{
    const reb__fa_par *q = par;
    const double l1u = log1p(-u);
    const double pdf = exp((q->a - 1.0) * log(u) + (q->b - 1.0) * l1u - q->lnbeta); /* beta(u; a, b) */
    const double tail = exp(q->t2 * l1u);                                        /* (1 - u)^(t^2) */
    const double miss = -expm1(q->M * log1p(-fmin(tail, 1.0 - 1e-300)));          /* 1 - (1 - tail)^M */
    return pdf * miss;
}

static double reb__false_alarm(double t2, size_t M, size_t m, const gsl_integration_glfixed_table *gl)
{
    const size_t k = (m + 1) / 2;
    reb__fa_par q = {(double)k, (double)(m - k + 1), t2, (double)M, 0.0};
    q.lnbeta = gsl_sf_lnbeta(q.a, q.b);
    const double mu = q.a / (q.a + q.b), sd = sqrt(q.a * q.b / ((q.a + q.b) * (q.a + q.b) * (q.a + q.b + 1.0)));
    const double lo = fmax(0.0, mu - 12.0 * sd), hi = fmin(1.0, mu + 12.0 * sd);
    gsl_function f = {reb__fa_integrand, &q};
    return gsl_integration_glfixed(&f, lo, hi, gl);
}

#define REB__FA_NODES 96

/* t with P_fa(t) = p, by bisection on t^2 in [0, 400] (44 steps: to 2e-11) (P_fa falls with t). Fixed-order
 * Gauss-Legendre (REB__FA_NODES nodes: the integrand is smooth over the beta density's span; GSL's adaptive
 * routines could call GSL's process-wide error handler, which aborts). */
static int reb__floor_threshold_compute(size_t M, size_t m, double p, double *t_out)
{
    gsl_integration_glfixed_table *w = gsl_integration_glfixed_table_alloc(REB__FA_NODES);
    if (!w) return reb__error(REB_ENOMEM, "sharpness: out of memory for the floor threshold");
    double lo = 0.0, hi = 400.0;
    for (int it = 0; it < 44; it++) {
        const double mid = 0.5 * (lo + hi);
        if (reb__false_alarm(mid, M, m, w) > p) lo = mid;
        else hi = mid;
    }
    gsl_integration_glfixed_table_free(w);
    *t_out = sqrt(0.5 * (lo + hi));
    return REB_OK;
}

/* The threshold depends on (M, m, p) only, and a spectrum's harmonics mostly share one band width:
 * the last few values are remembered per thread (44 integrals each, some 0.5 ms), which changes no
 * result. */
#define REB__FA_MEMO 8
static _Thread_local struct {
    size_t M, m;
    double p, t;
} reb__fa_memo[REB__FA_MEMO];
static _Thread_local unsigned reb__fa_memo_n, reb__fa_memo_next;

static int reb__floor_threshold(size_t M, size_t m, double p, double *t_out)
{
    for (unsigned i = 0; i < reb__fa_memo_n; i++)
        if (reb__fa_memo[i].M == M && reb__fa_memo[i].m == m && reb__fa_memo[i].p == p) {
            *t_out = reb__fa_memo[i].t;
            return REB_OK;
        }
    int rc = reb__floor_threshold_compute(M, m, p, t_out);
    if (rc == REB_OK) {
        unsigned i = reb__fa_memo_next;
        reb__fa_memo[i].M = M;
        reb__fa_memo[i].m = m;
        reb__fa_memo[i].p = p;
        reb__fa_memo[i].t = *t_out;
        reb__fa_memo_next = (i + 1) % REB__FA_MEMO;
        if (reb__fa_memo_n < REB__FA_MEMO) reb__fa_memo_n++;
    }
    return rc;
}

int reb_sharpness_measure(const double *amp, size_t n_bins, double df, double center,
                          double half_band, double half_peak, reb_sharpness *out)
{
    assert(amp && out);
    memset(out, 0, sizeof *out);
    if (!(df > 0.0) || !(half_band > 0.0) || !(half_peak > 0.0) || !isfinite(center))
        return reb__error(REB_EINVAL, "sharpness: df %g, band %g, peak width %g must be > 0", df,
                          half_band, half_peak);
    size_t k;
    int rc = reb_spectrum_peak(amp, n_bins, df, center - half_band, center + half_band, &k, NULL);
    if (rc) return rc;
    double klo = fmax(0.0, ceil((center - half_band) / df - 1e-9));
    double khi = fmin((double)n_bins - 1.0, floor((center + half_band) / df + 1e-9));
    double e_band = 0.0, e_peak = 0.0, s_band = 0.0;
    size_t cnt = 0;
    double fp = (double)k * df;
    for (size_t i = (size_t)klo; i <= (size_t)khi; i++) {
        double p = amp[i] * amp[i];
        e_band += p;
        s_band += amp[i];
        cnt++;
        if (fabs((double)i * df - fp) <= half_peak * (1.0 + 1e-9)) e_peak += p;
    }
    if (!(e_band > 0.0)) return reb__error(REB_ENODATA, "sharpness: no energy near %g", center);
    out->bin = k;
    out->f_peak = fp;
    out->amplitude = amp[k];
    out->sharpness = e_peak / e_band;
    out->peak_to_mean = amp[k] / (s_band / (double)cnt);
    /* the noise floor: the median over the flanks beside the band (the line's own energy, smeared
     * or not, lies in the band), the whole neighbourhood when the spectrum's end leaves no flank;
     * the threshold of a 1 % false alarm over the band's bins */
    const double half_floor = REB_SHARPNESS_FLOOR_SPAN * half_band;
    const double flo = fmax(1.0, ceil((center - half_floor) / df - 1e-9));
    const double fhi = fmin((double)n_bins - 1.0, floor((center + half_floor) / df + 1e-9));
    const size_t nf = fhi >= flo ? (size_t)(fhi - flo) + 1 : 0;
    double *fl = reb__malloc_array(nf + cnt, sizeof *fl);
    if (!fl) return reb__error(REB_ENOMEM, "sharpness: out of memory for %zu bins", nf + cnt);
    size_t m = 0;
    for (size_t i = (size_t)flo; nf && i <= (size_t)fhi; i++)
        if ((double)i < klo || (double)i > khi) fl[m++] = amp[i];
    if (m == 0) {
        memcpy(fl, amp + (size_t)klo, cnt * sizeof *fl);
        m = cnt;
    }
    /* the lower median, an order statistic (threshold above): GSL's quickselect, the value a full
     * sort puts there in O(m) */
    out->floor = gsl_stats_select(fl, 1, m, (m + 1) / 2 - 1);
    out->floor_bins = m;
    free(fl);
    out->band_bins = cnt;
    if ((rc = reb__floor_threshold(cnt, m, REB_SHARPNESS_FALSE_ALARM, &out->floor_threshold)) != REB_OK) return rc;
    out->above_floor = amp[k] >= out->floor_threshold * out->floor;
    return REB_OK;
}
