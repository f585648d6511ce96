/* Instantaneous shaft-speed profiles and their exact angle (Jablonski 2022, Sec. 2.3, generalised FM).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/speed.h"

#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>

#include <gsl/gsl_interp.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "core/error_internal.h"
#include "model/model_internal.h"

#define REB__TWO_PI 6.283185307179586476925286766559
/* Random family: number of random-phase sinusoids (enough for a Gaussian-looking sum, cheap per sample). */
#define REB__RANDOM_COMPONENTS 64
/* Random family: grid used to locate the extremes of the sum (points per period of the bandwidth, cap). */
#define REB__RANDOM_GRID_PER_PERIOD 40.0
#define REB__RANDOM_GRID_MAX 1000000.0

struct reb_speed {
    reb_speed_kind kind;
    double duration_s;
    double mean_hz;
    double domain_end_s;
    /* constant / sine: f = f0 + amp sin(w t + phase) */
    double f0, amp, w, phase, cos_phase;
    /* ramp: f1 until t0, linear to f2 at t1, then f2 */
    double f1, f2, t0, t1, slope;
    /* random: f = f0 + sum_j ra[j] sin(rw[j] t + rph[j]); ra already scaled */
    size_t n_comp;
    double ra[REB__RANDOM_COMPONENTS], rw[REB__RANDOM_COMPONENTS], rph[REB__RANDOM_COMPONENTS];
    /* table */
    size_t n;
    double *tt, *vv, *cum; /* cum[i] = integral of the interpolant from tt[0] to tt[i] */
    gsl_interp *interp;
    int hold;
    double p0; /* primitive at t = 0 (angle is measured from t = 0) */
};

reb_speed_config reb_speed_config_default(void)
{
    reb_speed_config c = {0};
    c.kind = REB_SPEED_SINE;
    c.shaft_hz = 1000.0 / 60.0;
    c.fm_amp_hz = 5.5;
    c.fm_rate_hz = 1.0;
    c.fm_phase_rad = 0.0;
    c.start_hz = 1000.0 / 60.0;
    c.end_hz = 1000.0 / 60.0;
    c.ramp_start_s = 0.0;
    c.ramp_s = 0.0;
    c.random_min_hz = 1000.0 / 60.0 - 5.5;
    c.random_max_hz = 1000.0 / 60.0 + 5.5;
    c.random_bw_hz = 2.0;
    c.random_seed = 1;
    c.table_t_s = NULL;
    c.table_hz = NULL;
    c.table_n = 0;
    c.interp = REB_INTERP_MONOTONE;
    c.hold_ends = 0;
    return c;
}

static int check_speed_value(const char *name, double v)
{
    if (!isfinite(v) || v < 0.0)
        return reb__error(REB_EINVAL, "speed profile: %s must be finite and >= 0 Hz (got %g)", name, v);
    return REB_OK;
}

int reb__speed_config_check(const reb_speed_config *cfg, double duration_s)
{
    assert(cfg);
    int rc;
    if (!isfinite(duration_s) || duration_s <= 0.0)
        return reb__error(REB_EINVAL, "speed profile: duration_s must be > 0 (got %g)", duration_s);
    switch (cfg->kind) {
    case REB_SPEED_CONSTANT:
        return check_speed_value("shaft_hz", cfg->shaft_hz);
    case REB_SPEED_SINE:
        if ((rc = check_speed_value("shaft_hz", cfg->shaft_hz)) != REB_OK) return rc;
        if (!isfinite(cfg->fm_amp_hz) || cfg->fm_amp_hz < 0.0)
            return reb__error(REB_EINVAL, "speed profile: fm_amp_hz must be finite and >= 0 (got %g)",
                              cfg->fm_amp_hz);
        if (cfg->fm_amp_hz > cfg->shaft_hz)
            return reb__error(REB_EINVAL,
                              "speed profile: fm_amp_hz (%g) exceeds shaft_hz (%g): the speed would go negative",
                              cfg->fm_amp_hz, cfg->shaft_hz);
        if (!isfinite(cfg->fm_rate_hz) || cfg->fm_rate_hz <= 0.0)
            return reb__error(REB_EINVAL, "speed profile: fm_rate_hz must be finite and > 0 (got %g)",
                              cfg->fm_rate_hz);
        if (!isfinite(cfg->fm_phase_rad))
            return reb__error(REB_EINVAL, "speed profile: fm_phase_rad must be finite (got %g)",
                              cfg->fm_phase_rad);
        return REB_OK;
    case REB_SPEED_RAMP:
        if ((rc = check_speed_value("start_hz", cfg->start_hz)) != REB_OK) return rc;
        if ((rc = check_speed_value("end_hz", cfg->end_hz)) != REB_OK) return rc;
        if (!isfinite(cfg->ramp_start_s) || cfg->ramp_start_s < 0.0)
            return reb__error(REB_EINVAL, "speed profile: ramp_start_s must be finite and >= 0 (got %g)",
                              cfg->ramp_start_s);
        if (!isfinite(cfg->ramp_s) || cfg->ramp_s < 0.0)
            return reb__error(REB_EINVAL, "speed profile: ramp_s must be finite and >= 0 (got %g)",
                              cfg->ramp_s);
        if (cfg->ramp_s == 0.0 && cfg->ramp_start_s >= duration_s)
            return reb__error(REB_EINVAL,
                              "speed profile: ramp_start_s (%g) must be < duration (%g s) when ramp_s is 0",
                              cfg->ramp_start_s, duration_s);
        return REB_OK;
    case REB_SPEED_RANDOM:
        if ((rc = check_speed_value("shaft_hz", cfg->shaft_hz)) != REB_OK) return rc;
        if ((rc = check_speed_value("random_min_hz", cfg->random_min_hz)) != REB_OK) return rc;
        if (!isfinite(cfg->random_max_hz))
            return reb__error(REB_EINVAL, "speed profile: random_max_hz must be finite (got %g)",
                              cfg->random_max_hz);
        if (!(cfg->random_min_hz <= cfg->shaft_hz && cfg->shaft_hz <= cfg->random_max_hz))
            return reb__error(REB_EINVAL,
                              "speed profile: need random_min_hz <= shaft_hz <= random_max_hz (got %g, %g, %g)",
                              cfg->random_min_hz, cfg->shaft_hz, cfg->random_max_hz);
        if (!isfinite(cfg->random_bw_hz) || cfg->random_bw_hz <= 0.0)
            return reb__error(REB_EINVAL, "speed profile: random_bw_hz must be finite and > 0 (got %g)",
                              cfg->random_bw_hz);
        return REB_OK;
    case REB_SPEED_TABLE: {
        if (cfg->table_n < 2)
            return reb__error(REB_EINVAL, "speed table: needs at least 2 rows (got %zu)", cfg->table_n);
        if (!cfg->table_t_s || !cfg->table_hz)
            return reb__error(REB_EINVAL, "speed table: table_t_s and table_hz must not be NULL");
        if (cfg->interp != REB_INTERP_MONOTONE && cfg->interp != REB_INTERP_LINEAR)
            return reb__error(REB_EINVAL, "speed table: unknown interp %d", (int)cfg->interp);
        const double *t = cfg->table_t_s, *v = cfg->table_hz;
        for (size_t i = 0; i < cfg->table_n; i++) {
            if (!isfinite(t[i]))
                return reb__error(REB_EINVAL, "speed table row %zu (0-based): time is not finite (%g)", i, t[i]);
            if (isnan(v[i]))
                return reb__error(REB_EINVAL, "speed table row %zu (0-based): speed is NaN", i);
            if (!isfinite(v[i]) || v[i] < 0.0)
                return reb__error(REB_EINVAL, "speed table row %zu (0-based): speed %g Hz is negative or infinite", i,
                                  v[i]);
            if (i > 0 && !(t[i] > t[i - 1]))
                return reb__error(REB_EINVAL,
                                  "speed table row %zu (0-based): time %g s is not after the previous row (%g s)", i,
                                  t[i], t[i - 1]);
        }
        if (!cfg->hold_ends && (t[0] > 0.0 || t[cfg->table_n - 1] < duration_s))
            return reb__error(REB_ERANGE,
                              "speed table spans [%g, %g] s but the signal needs [0, %g] s (set hold_ends)",
                              t[0], t[cfg->table_n - 1], duration_s);
        return REB_OK;
    }
    default:
        return reb__error(REB_EINVAL, "speed profile: unknown kind %d", (int)cfg->kind);
    }
}

/* ---- table: primitive of the interpolant, measured from the first row, with held ends */

static double table_clamp(const reb_speed *s, double t)
{
    if (t < s->tt[0]) return s->tt[0];
    if (t > s->tt[s->n - 1]) return s->tt[s->n - 1];
    return t;
}

static double table_hz(const reb_speed *s, double t)
{
    if (t <= s->tt[0]) return s->vv[0];
    if (t >= s->tt[s->n - 1]) return s->vv[s->n - 1];
    return gsl_interp_eval(s->interp, s->tt, s->vv, t, NULL);
}

static double table_primitive(const reb_speed *s, double t)
{
    const size_t last = s->n - 1;
    if (t <= s->tt[0]) return s->hold ? s->vv[0] * (t - s->tt[0]) : 0.0;
    if (t >= s->tt[last]) return s->cum[last] + (s->hold ? s->vv[last] * (t - s->tt[last]) : 0.0);
    size_t i = gsl_interp_bsearch(s->tt, t, 0, last);
    return s->cum[i] + gsl_interp_eval_integ(s->interp, s->tt, s->vv, s->tt[i], t, NULL);
}

/* ---- evaluation */

static double random_g(const reb_speed *s, double t)
{
    double g = 0.0;
    for (size_t j = 0; j < s->n_comp; j++) g += s->ra[j] * sin(s->rw[j] * t + s->rph[j]);
    return g;
}

double reb_speed_hz(const reb_speed *s, double t_s)
{
    assert(s);
    switch (s->kind) {
    case REB_SPEED_CONSTANT: return s->f0;
    case REB_SPEED_SINE: return s->f0 + s->amp * sin(s->w * t_s + s->phase);
    case REB_SPEED_RAMP:
        if (t_s <= s->t0) return s->f1;
        if (t_s >= s->t1) return s->f2;
        return s->f1 + s->slope * (t_s - s->t0);
    case REB_SPEED_RANDOM: return s->f0 + random_g(s, t_s);
    case REB_SPEED_TABLE: return table_hz(s, s->hold ? t_s : table_clamp(s, t_s));
    }
    return NAN;
}

double reb_speed_angle_rev(const reb_speed *s, double t_s)
{
    assert(s);
    switch (s->kind) {
    case REB_SPEED_CONSTANT: return s->f0 * t_s;
    case REB_SPEED_SINE:
        /* integral of f0 + A sin(w u + phi) from 0 to t */
        return s->f0 * t_s + (s->amp / s->w) * (s->cos_phase - cos(s->w * t_s + s->phase));
    case REB_SPEED_RAMP: {
        if (t_s <= s->t0) return s->f1 * t_s;
        double d = (t_s < s->t1 ? t_s : s->t1) - s->t0;
        double a = s->f1 * s->t0 + s->f1 * d + 0.5 * s->slope * d * d;
        return t_s > s->t1 ? a + s->f2 * (t_s - s->t1) : a;
    }
    case REB_SPEED_RANDOM: {
        double a = s->f0 * t_s;
        for (size_t j = 0; j < s->n_comp; j++)
            a += (s->ra[j] / s->rw[j]) * (cos(s->rph[j]) - cos(s->rw[j] * t_s + s->rph[j]));
        return a;
    }
    case REB_SPEED_TABLE:
        return table_primitive(s, s->hold ? t_s : table_clamp(s, t_s)) - s->p0;
    }
    return NAN;
}

double reb_speed_config_max_hz(const reb_speed_config *c)
{
    assert(c);
    switch (c->kind) {
    case REB_SPEED_CONSTANT: return c->shaft_hz;
    case REB_SPEED_SINE: return c->shaft_hz + fabs(c->fm_amp_hz);
    case REB_SPEED_RAMP: return fmax(c->start_hz, c->end_hz);
    case REB_SPEED_RANDOM: return c->random_max_hz;
    case REB_SPEED_TABLE: {
        double m = 0.0;
        for (size_t i = 0; c->table_hz && i < c->table_n; i++) m = fmax(m, c->table_hz[i]);
        return m;
    }
    }
    return 0.0;
}

double reb_speed_config_min_hz(const reb_speed_config *c)
{
    assert(c);
    switch (c->kind) {
    case REB_SPEED_CONSTANT: return c->shaft_hz;
    case REB_SPEED_SINE: return fmax(0.0, c->shaft_hz - fabs(c->fm_amp_hz));
    case REB_SPEED_RAMP: return fmin(c->start_hz, c->end_hz);
    case REB_SPEED_RANDOM: return c->random_min_hz;
    case REB_SPEED_TABLE: {
        double m = INFINITY;
        for (size_t i = 0; c->table_hz && i < c->table_n; i++) m = fmin(m, c->table_hz[i]);
        return isfinite(m) ? m : 0.0;
    }
    }
    return 0.0;
}

double reb_speed_mean_hz(const reb_speed *s)
{
    assert(s);
    return s->mean_hz;
}

double reb_speed_duration_s(const reb_speed *s)
{
    assert(s);
    return s->duration_s;
}

double reb__speed_domain_end(const reb_speed *s)
{
    assert(s);
    return s->domain_end_s;
}

void reb_speed_sample(const reb_speed *s, double t0_s, double fs_hz, double *speed_hz, size_t n)
{
    assert(s && (speed_hz || n == 0) && fs_hz > 0.0);
    for (size_t i = 0; i < n; i++) speed_hz[i] = reb_speed_hz(s, t0_s + (double)i / fs_hz);
}

/* Random family, sampled: 64 sines per sample are expensive, so each component is evaluated
 * exactly at every REB__RANDOM_CHUNK-th absolute sample and advanced by a rotation recurrence
 * in between (drift below 256 ulp of each component). A value depends only on its absolute index
 * (the recurrence always starts at the anchor), never on where a block starts. */
#define REB__RANDOM_CHUNK 256
static void random_sample_index(const reb_speed *s, size_t i0, double fs_hz, double *out, size_t n)
{
    const size_t m = s->n_comp;
    double rc[REB__RANDOM_COMPONENTS], rs[REB__RANDOM_COMPONENTS];
    double sn[REB__RANDOM_COMPONENTS], cs[REB__RANDOM_COMPONENTS];
    for (size_t j = 0; j < m; j++) {
        rc[j] = cos(s->rw[j] / fs_hz);
        rs[j] = sin(s->rw[j] / fs_hz);
    }
    size_t i = 0;
    while (i < n) {
        const size_t a = i0 + i, b = a - a % REB__RANDOM_CHUNK, skip = a - b;
        const size_t len = REB__RANDOM_CHUNK - skip < n - i ? REB__RANDOM_CHUNK - skip : n - i;
        const double tb = (double)b / fs_hz;
        for (size_t j = 0; j < m; j++) {
            double arg = s->rw[j] * tb + s->rph[j];
            sn[j] = sin(arg);
            cs[j] = cos(arg);
        }
        for (size_t k = 0; k < skip + len; k++) {
            if (k >= skip) {
                double g = 0.0;
                for (size_t j = 0; j < m; j++) g += s->ra[j] * sn[j];
                out[i + k - skip] = s->f0 + g;
            }
            for (size_t j = 0; j < m; j++) {
                double sj = sn[j] * rc[j] + cs[j] * rs[j];
                cs[j] = cs[j] * rc[j] - sn[j] * rs[j];
                sn[j] = sj;
            }
        }
        i += len;
    }
}

void reb__speed_sample_index(const reb_speed *s, size_t i0, double fs_hz, double *out, size_t n)
{
    assert(s && (out || n == 0) && fs_hz > 0.0);
    if (s->kind == REB_SPEED_SINE) {
        /* the hot path of the default case: inline the sine */
        const double f0 = s->f0, amp = s->amp, w = s->w, ph = s->phase;
        for (size_t i = 0; i < n; i++) out[i] = f0 + amp * sin(w * ((double)(i0 + i) / fs_hz) + ph);
        return;
    }
    if (s->kind == REB_SPEED_CONSTANT) {
        for (size_t i = 0; i < n; i++) out[i] = s->f0;
        return;
    }
    if (s->kind == REB_SPEED_RANDOM) {
        random_sample_index(s, i0, fs_hz, out, n);
        return;
    }
    for (size_t i = 0; i < n; i++) out[i] = reb_speed_hz(s, (double)(i0 + i) / fs_hz);
}

/* ---- threshold crossing of the monotone angle (safeguarded Halley/Newton) */

void reb__speed_eval(const reb_speed *s, double t_s, reb__speed_point *p)
{
    p->t_s = t_s;
    if (s->kind == REB_SPEED_SINE) {
        /* one sincos gives angle, speed and its derivative: the hot path of the impacts */
        double arg = s->w * t_s + s->phase, sn = sin(arg), cs = cos(arg);
        p->angle_rev = s->f0 * t_s + (s->amp / s->w) * (s->cos_phase - cs);
        p->hz = s->f0 + s->amp * sn;
        p->dhz = s->amp * s->w * cs;
        return;
    }
    p->angle_rev = reb_speed_angle_rev(s, t_s);
    p->hz = reb_speed_hz(s, t_s);
    p->dhz = 0.0;
}

/* Earliest t in [from->t_s, t_max] with angle(t) >= target. Halley's method (Newton's where the
 * speed derivative is not available) on g(t) = angle(t) - target (g' = speed >= 0, g'' = its
 * derivative) inside a bracket [lo, hi] with g(lo) < 0 <= g(hi); a step leaving the bracket is
 * replaced by bisection (or, while g(hi) is unverified, by a probe of t_max).
 * Termination, so that the result is within the tolerance of the root and never before it:
 *  - sine family: |speed'| <= A w bounds the distance to the root from a point x by
 *    |g(x)| / (f(x) - A w tol) (mean value theorem); once that is below tol/4 the root is certified
 *    and x (g >= 0) or x + 2 |g|/f (g < 0) is returned without another evaluation;
 *  - otherwise a probe just across the root closes the bracket to the tolerance.
 * About 2-3 evaluations per impact interval of the sine profile.
 * Sets no error message (the impact iterator uses REB_ERANGE as its normal end). */
static int crossing(const reb_speed *s, double target, const reb__speed_point *from, double t_max_s,
                    double *t_s)
{
    if (isnan(target) || isnan(from->t_s)) return REB_EINVAL;
    const double dbound = s->kind == REB_SPEED_SINE ? fabs(s->amp * s->w) : NAN;
    double lo = from->t_s, hi = t_max_s, x = lo, gx = from->angle_rev - target, fx = from->hz, fd = from->dhz;
    if (gx >= 0.0) {
        *t_s = lo;
        return REB_OK;
    }
    int hi_known = 0; /* g(hi) >= 0 verified */
    for (int it = 0; it < 300; it++) {
        const double tol = fmax(1e-12, 8.0 * DBL_EPSILON * fabs(x));
        if (hi_known && hi - lo <= tol) break;
        if (fx > dbound * tol) { /* false for NaN: families without a derivative bound */
            double dist = fabs(gx) / (fx - dbound * tol);
            if (dist < 0.25 * tol) {
                double r = gx >= 0.0 ? x : x + 2.0 * dist;
                *t_s = hi_known && r > hi ? hi : r;
                return REB_OK;
            }
        }
        double xn = NAN;
        if (fx > 0.0) {
            double den = 2.0 * fx * fx - gx * fd;
            xn = den > fx * fx ? x - 2.0 * gx * fx / den : x - gx / fx; /* Halley unless it degenerates */
        }
        if (!(xn > lo && xn < hi)) {
            xn = hi_known ? 0.5 * (lo + hi) : hi;
        } else if (fabs(xn - x) < 0.5 * tol) {
            xn = gx < 0.0 ? xn + 0.5 * tol : xn - 0.5 * tol;
            if (!(xn > lo && xn < hi)) xn = hi_known ? 0.5 * (lo + hi) : hi;
        }
        reb__speed_point p;
        reb__speed_eval(s, xn, &p);
        x = xn;
        gx = p.angle_rev - target;
        fx = p.hz;
        fd = p.dhz;
        if (gx < 0.0) {
            if (x >= t_max_s) return REB_ERANGE;
            lo = x;
        } else {
            hi = x;
            hi_known = 1;
        }
    }
    if (!hi_known) return REB_ERANGE; /* only when t_max is not after t_from */
    *t_s = hi;
    return REB_OK;
}

int reb__speed_crossing(const reb_speed *s, double angle_rev, const reb__speed_point *from, double t_max_s,
                        double *t_s)
{
    assert(s && from && t_s);
    return crossing(s, angle_rev, from, t_max_s, t_s);
}

int reb_speed_time_at_angle(const reb_speed *s, double angle_rev, double t_from_s, double *t_s)
{
    assert(s && t_s);
    reb__speed_point from;
    reb__speed_eval(s, t_from_s, &from);
    int rc = crossing(s, angle_rev, &from, s->duration_s, t_s);
    if (rc == REB_EINVAL) return reb__error(rc, "speed crossing: angle_rev or t_from_s is NaN");
    if (rc == REB_ERANGE)
        return reb__error(rc, "shaft does not reach %.17g rev between %g s and the end (%g s)", angle_rev, t_from_s,
                          s->duration_s);
    return rc;
}

/* ---- construction */

static int build_random(reb_speed *s, const reb_speed_config *cfg)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    if (!r) return reb__error(REB_ENOMEM, "speed profile: cannot allocate the random generator");
    gsl_rng_set(r, (unsigned long)cfg->random_seed);
    const size_t m = REB__RANDOM_COMPONENTS;
    double bound2 = 0.0; /* bound of |g''| */
    for (size_t j = 0; j < m; j++) {
        s->rw[j] = REB__TWO_PI * cfg->random_bw_hz * gsl_rng_uniform_pos(r);
        s->ra[j] = gsl_ran_gaussian(r, 1.0) / sqrt((double)m);
        s->rph[j] = REB__TWO_PI * gsl_rng_uniform(r);
        bound2 += fabs(s->ra[j]) * s->rw[j] * s->rw[j];
    }
    gsl_rng_free(r);
    s->n_comp = m;
    /* Extremes on a grid, widened by the interpolation bound h^2/8 max|g''|, so the scaled speed is
     * guaranteed to stay inside [min, max] over [0, duration]. */
    double npts = fmin(REB__RANDOM_GRID_MAX, ceil(s->duration_s * cfg->random_bw_hz * REB__RANDOM_GRID_PER_PERIOD) + 2.0);
    size_t ng = (size_t)npts;
    double h = s->duration_s / (double)(ng - 1);
    double gmax = -INFINITY, gmin = INFINITY;
    for (size_t i = 0; i < ng; i++) {
        double g = random_g(s, (double)i * h);
        if (g > gmax) gmax = g;
        if (g < gmin) gmin = g;
    }
    double slack = h * h / 8.0 * bound2;
    gmax += slack;
    gmin -= slack;
    double c = INFINITY;
    if (gmax > 0.0) c = fmin(c, (cfg->random_max_hz - cfg->shaft_hz) / gmax);
    if (gmin < 0.0) c = fmin(c, (cfg->shaft_hz - cfg->random_min_hz) / -gmin);
    if (!isfinite(c)) c = 0.0;
    for (size_t j = 0; j < m; j++) s->ra[j] *= c;
    s->f0 = cfg->shaft_hz;
    return REB_OK;
}

static int build_table(reb_speed *s, const reb_speed_config *cfg)
{
    s->n = cfg->table_n;
    s->hold = cfg->hold_ends ? 1 : 0;
    s->tt = reb__malloc_array(s->n, sizeof *s->tt);
    s->vv = reb__malloc_array(s->n, sizeof *s->vv);
    s->cum = reb__malloc_array(s->n, sizeof *s->cum);
    if (!s->tt || !s->vv || !s->cum) return REB_ENOMEM;
    for (size_t i = 0; i < s->n; i++) {
        s->tt[i] = cfg->table_t_s[i];
        s->vv[i] = cfg->table_hz[i];
    }
    /* Steffen needs 3 rows; with 2 rows the monotone cubic through them is the straight line. */
    const gsl_interp_type *type =
        (cfg->interp == REB_INTERP_MONOTONE && s->n >= 3) ? gsl_interp_steffen : gsl_interp_linear;
    s->interp = gsl_interp_alloc(type, s->n);
    if (!s->interp) return reb__error(REB_ENOMEM, "speed table: cannot allocate the interpolator");
    if (gsl_interp_init(s->interp, s->tt, s->vv, s->n) != 0)
        return reb__error(REB_EINTERNAL, "speed table: GSL interpolator initialisation failed");
    s->cum[0] = 0.0;
    for (size_t i = 1; i < s->n; i++)
        s->cum[i] = s->cum[i - 1] +
                    gsl_interp_eval_integ(s->interp, s->tt, s->vv, s->tt[i - 1], s->tt[i], NULL);
    s->p0 = table_primitive(s, 0.0);
    return REB_OK;
}

int reb_speed_create(reb_speed **out, const reb_speed_config *cfg, double duration_s)
{
    assert(out && cfg);
    *out = NULL;
    int rc = reb__speed_config_check(cfg, duration_s);
    if (rc != REB_OK) return rc;
    reb_speed *s = calloc(1, sizeof *s);
    if (!s) return reb__error(REB_ENOMEM, "speed profile: out of memory");
    s->kind = cfg->kind;
    s->duration_s = duration_s;
    /* The analytic families are defined past the end; a horizon bounds the search for the impact
     * after the last one (a stopped shaft would otherwise be searched forever). */
    s->domain_end_s = duration_s + fmax(duration_s, 1.0);
    switch (cfg->kind) {
    case REB_SPEED_CONSTANT: s->f0 = cfg->shaft_hz; break;
    case REB_SPEED_SINE:
        s->f0 = cfg->shaft_hz;
        s->amp = cfg->fm_amp_hz;
        s->w = REB__TWO_PI * cfg->fm_rate_hz;
        s->phase = cfg->fm_phase_rad;
        s->cos_phase = cos(s->phase);
        break;
    case REB_SPEED_RAMP:
        s->f1 = cfg->start_hz;
        s->f2 = cfg->end_hz;
        s->t0 = cfg->ramp_start_s;
        s->t1 = cfg->ramp_s > 0.0 ? cfg->ramp_start_s + cfg->ramp_s : duration_s;
        s->slope = (s->f2 - s->f1) / (s->t1 - s->t0);
        break;
    case REB_SPEED_RANDOM:
        rc = build_random(s, cfg);
        s->domain_end_s = duration_s; /* the bound on [min, max] holds on [0, duration] only */
        break;
    case REB_SPEED_TABLE:
        rc = build_table(s, cfg);
        if (rc == REB_OK && !s->hold) s->domain_end_s = s->tt[s->n - 1];
        break;
    }
    if (rc != REB_OK) goto fail;
    s->mean_hz = reb_speed_angle_rev(s, duration_s) / duration_s;
    *out = s;
    return REB_OK;
fail:
    reb_speed_destroy(s);
    return rc;
}

void reb_speed_destroy(reb_speed *s)
{
    if (!s) return;
    if (s->interp) gsl_interp_free(s->interp);
    free(s->cum);
    free(s->vv);
    free(s->tt);
    free(s);
}
