/* Instantaneous shaft speed from the vibration signal: STFT ridge of a shaft-related component
 * (several harmonics, dynamic programming) refined by phase demodulation around the ridge.
 * Method, formulas and sources: include/rebsim/tacholess.h and docs/runup.md.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/tacholess.h"

#include <assert.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_vector.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"
#include "rebsim/envelope.h"
#include "rebsim/error.h"
#include "rebsim/stft.h"

#define REB__MIN_DECIMATED 16
#define REB__LOG_FLOOR 1e-9 /* of the frame's largest bin: keeps log() finite in empty bins */

struct reb_tacholess {
    reb_tacholess_config cfg; /* automatic fields resolved */
    size_t dec, nd;           /* decimation factor D, decimated length */
    double fa;                /* fs / D */
    reb_envelope *env;        /* ENVELOPE source */
    reb_filter *aa;           /* DIRECT source: anti-alias low-pass at f_max */
    double *work;             /* [n] envelope or filtered record */
    double *sd;               /* [nd] decimated signal */
    reb_stft *stft;
    size_t win, hop, nb, frames;
    double *row;              /* [nb] amplitude of one frame, then its log */
    size_t ns, jmax;          /* candidates, largest step between frames (in candidates) */
    double ds_hz;             /* candidate spacing in Hz (shaft) */
    double *cand_hz;          /* [ns] */
    unsigned *count;          /* [ns] harmonics scored */
    double *pos;              /* [ns * harmonics * 2] fractional bins: harmonic, valley */
    double *pen;              /* [jmax + 1] step penalty */
    double *score, *acc, *acc2; /* [ns] */
    uint16_t *bp;             /* [frames * ns] back-pointers */
    uint16_t *path;           /* [frames] */
    double *ridge;            /* [frames] Hz */
    int have_ridge;
    /* refinement */
    gsl_matrix *wz, *wr;      /* [nd x 3] Cholesky factors of the two smoothers (capture, speed) */
    gsl_matrix *pr, *wk;      /* [nd x 3] the speed smoother's penalty band lambda D'D, and the
                                 weighted system (W + lambda D'D) factored at each pass */
    double bw_z;              /* capture bandwidth in Hz */
    double *r, *theta, *zr, *zi, *num, *den; /* [nd] */
};

reb_tacholess_config reb_tacholess_config_default(double fs_hz, size_t n, double order, double rpm_lo,
                                                  double rpm_hi)
{
    reb_tacholess_config c;
    memset(&c, 0, sizeof c);
    c.fs_hz = fs_hz;
    c.n = n;
    c.order = order;
    c.rpm_lo = rpm_lo;
    c.rpm_hi = rpm_hi;
    c.start_rpm = NAN;
    c.source = REB_TACHOLESS_ENVELOPE;
    const reb_envelope_config e = reb_envelope_config_default(n, fs_hz);
    c.hp_hz = e.hp_hz;
    c.bp_hi_hz = e.bp_hi_hz;
    c.lp_hz = e.lp_hz;
    c.filter_order = e.order;
    c.f_max_hz = 0.0;
    c.harmonics = 10;
    c.window_s = 0.0;
    c.hop_s = 0.0;
    c.n_speeds = 256;
    c.accel_rpm_s = 2000.0;
    c.bandwidth_hz = fmin(3.0, order * rpm_lo / 240.0);
    if (!(c.bandwidth_hz > 0.0)) c.bandwidth_hz = 3.0; /* invalid order/range: create reports it */
    c.iterations = 4;
    c.refine_harmonics = 1;
    return c;
}

/* Demodulation bandwidth, as a fraction of the fundamental at the lowest speed (the harmonic
 * spacing): wide enough to catch the component where the ridge left it, well below the spacing so
 * that the neighbouring harmonics stay out. */
#define REB__CAPTURE 0.3
/* Largest analysis-rate / bandwidth ratio of a smoother (lambda about (ratio / pi)^4 = 8e9). */
#define REB__MAX_RATIO 3000.0

static double f1_lo_of(const reb_tacholess_config *c) { return c->order * c->rpm_lo / 60.0; }

static int finite_pos(double v) { return isfinite(v) && v > 0.0; }

/* Resolve the automatic fields and check every one; REB_OK or REB_EINVAL naming the field. */
static int resolve(reb_tacholess_config *c, size_t *dec)
{
    if (!finite_pos(c->fs_hz)) return reb__error(REB_EINVAL, "tacholess: sample rate %g Hz must be finite and > 0", c->fs_hz);
    if (!finite_pos(c->order)) return reb__error(REB_EINVAL, "tacholess: order %g must be finite and > 0", c->order);
    if (!finite_pos(c->rpm_lo) || !isfinite(c->rpm_hi) || !(c->rpm_hi > c->rpm_lo))
        return reb__error(REB_EINVAL, "tacholess: speed range %g..%g rpm must satisfy 0 < low < high", c->rpm_lo,
                          c->rpm_hi);
    if (!isnan(c->start_rpm) && !(c->start_rpm >= c->rpm_lo && c->start_rpm <= c->rpm_hi))
        return reb__error(REB_EINVAL, "tacholess: start speed %g rpm lies outside the range %g..%g rpm", c->start_rpm,
                          c->rpm_lo, c->rpm_hi);
    if (c->source != REB_TACHOLESS_ENVELOPE && c->source != REB_TACHOLESS_DIRECT)
        return reb__error(REB_EINVAL, "tacholess: unknown source %d", (int)c->source);
    if (c->harmonics < 1 || c->harmonics > 64)
        return reb__error(REB_EINVAL, "tacholess: harmonics %u outside 1..64", c->harmonics);
    if (c->n_speeds < 16 || c->n_speeds > 65535)
        return reb__error(REB_EINVAL, "tacholess: %zu candidate speeds outside 16..65535", c->n_speeds);
    if (!finite_pos(c->accel_rpm_s))
        return reb__error(REB_EINVAL, "tacholess: smoothness %g rpm/s must be finite and > 0", c->accel_rpm_s);
    if (c->iterations < 1 || c->iterations > 20)
        return reb__error(REB_EINVAL, "tacholess: %u refinement iterations outside 1..20", c->iterations);
    if (c->refine_harmonics < 1 || c->refine_harmonics > c->harmonics)
        return reb__error(REB_EINVAL, "tacholess: refinement harmonics %u outside 1..%u (the harmonics)",
                          c->refine_harmonics, c->harmonics);
    const double nyq = 0.5 * c->fs_hz;
    if (c->source == REB_TACHOLESS_ENVELOPE) {
        if (!finite_pos(c->lp_hz) || c->lp_hz >= nyq)
            return reb__error(REB_EINVAL, "tacholess: envelope low-pass %g Hz must lie inside 0..%g Hz (Nyquist)",
                              c->lp_hz, nyq);
        if (c->f_max_hz == 0.0) c->f_max_hz = c->lp_hz;
    } else if (c->f_max_hz == 0.0) {
        c->f_max_hz = fmin(0.45 * c->fs_hz, 1.2 * (double)c->harmonics * c->order * c->rpm_hi / 60.0);
    }
    if (!finite_pos(c->f_max_hz) || c->f_max_hz >= nyq)
        return reb__error(REB_EINVAL, "tacholess: analysed band top %g Hz must lie inside 0..%g Hz (Nyquist)",
                          c->f_max_hz, nyq);
    const double f1_hi = c->order * c->rpm_hi / 60.0, f1_lo = c->order * c->rpm_lo / 60.0;
    if (f1_hi > c->f_max_hz)
        return reb__error(REB_EINVAL,
                          "tacholess: the component (order %g) reaches %g Hz at %g rpm, above the analysed band "
                          "(%g Hz): lower the range or raise the band",
                          c->order, f1_hi, c->rpm_hi, c->f_max_hz);
    if (!(isfinite(c->bandwidth_hz) && c->bandwidth_hz >= 0.0) || c->bandwidth_hz >= 0.5 * f1_lo)
        return reb__error(REB_EINVAL,
                          "tacholess: refinement bandwidth %g Hz must be 0 (off) or below half the harmonic "
                          "spacing at the lowest speed (%g Hz)",
                          c->bandwidth_hz, 0.5 * f1_lo);
    *dec = (size_t)floor(c->fs_hz / (4.0 * c->f_max_hz));
    if (*dec < 1) *dec = 1;
    const double fa = c->fs_hz / (double)*dec;
    if (c->window_s == 0.0) c->window_s = (c->source == REB_TACHOLESS_DIRECT ? 8.0 : 4.0) / f1_lo;
    if (!finite_pos(c->window_s)) return reb__error(REB_EINVAL, "tacholess: window %g s must be > 0", c->window_s);
    const size_t nd = c->n == 0 ? 0 : (c->n - 1) / *dec + 1;
    if (nd < REB__MIN_DECIMATED)
        return reb__error(REB_EINVAL, "tacholess: record of %zu samples is too short (%zu after decimation by %zu, "
                          "at least %d)", c->n, nd, *dec, REB__MIN_DECIMATED);
    if (c->window_s * fa > (double)nd) c->window_s = (double)nd / fa;
    if (c->window_s * fa < REB__MIN_DECIMATED) c->window_s = REB__MIN_DECIMATED / fa;
    if (c->hop_s == 0.0) c->hop_s = c->window_s / 8.0;
    if (!finite_pos(c->hop_s)) return reb__error(REB_EINVAL, "tacholess: hop %g s must be > 0", c->hop_s);
    return REB_OK;
}

static size_t next_pow2(size_t v)
{
    size_t p = 1;
    while (p < v) p <<= 1;
    return p;
}

/* Whittaker-Henderson smoother of order 2 on n samples: y minimises
 *   sum_i (y_i - x_i)^2 + lambda sum_i (y_{i+1} - 2 y_i + y_{i-1})^2,
 * i.e. y = (I + lambda D'D)^-1 x with D the second difference (the smoothness term of the
 * Vold-Kalman filter). Its interior response to a sine of f Hz is 1 / (1 + lambda (2 sin(pi f /
 * fa))^4): lambda = (2 sin(pi fc / fa))^-4 halves the amplitude at fc, and the ends need no
 * extension (the solution continues a straight line there, like a natural spline). The band matrix
 * is factored once (GSL's banded Cholesky, symmetric band format AB(i, j) = A(i + j, i)). */
/* lambda D'D of the second difference in symmetric band format (diagonal not counting the identity). */
static int penalty_band(gsl_matrix **out, size_t n, double fc_hz, double fa_hz)
{
    /* The matrix's condition number is about 16 lambda: keep it far from 1 / DBL_EPSILON, so that
     * the factorisation (pivots >= 1 in exact arithmetic) cannot fail. */
    if (!(fa_hz / fc_hz <= REB__MAX_RATIO))
        return reb__error(REB_EINVAL,
                          "tacholess: a %g Hz smoothing bandwidth is too narrow for the %g Hz analysis rate "
                          "(ratio above %g): raise the bandwidth or lower the analysed band",
                          fc_hz, fa_hz, REB__MAX_RATIO);
    const double g = 2.0 * sin(REB__PI * fc_hz / fa_hz);
    const double lambda = 1.0 / (g * g * g * g);
    gsl_matrix *ab = gsl_matrix_calloc(n, 3);
    if (!ab) return reb__error(REB_ENOMEM, "out of memory (smoother of %zu samples)", n);
    static const double c[3] = {1.0, -2.0, 1.0};
    for (size_t r = 0; r + 2 < n; r++)
        for (size_t a = 0; a < 3; a++)
            for (size_t b = a; b < 3; b++) {
                double *e = gsl_matrix_ptr(ab, r + a, b - a);
                *e += lambda * c[a] * c[b];
            }
    *out = ab;
    return REB_OK;
}

/* The unweighted smoother I + lambda D'D, factored. */
static int smoother_create(gsl_matrix **out, size_t n, double fc_hz, double fa_hz)
{
    int rc = penalty_band(out, n, fc_hz, fa_hz);
    if (rc != REB_OK) return rc;
    for (size_t i = 0; i < n; i++) *gsl_matrix_ptr(*out, i, 0) += 1.0;
    gsl_linalg_cholesky_band_decomp(*out); /* symmetric positive definite by construction */
    return REB_OK;
}

static void smooth(const gsl_matrix *llt, double *y, size_t n)
{
    gsl_vector_view v = gsl_vector_view_array(y, n);
    gsl_linalg_cholesky_band_svx(llt, &v.vector);
}

/* Weighted smoothing: y minimises sum_i w_i (y_i - x_i)^2 + lambda sum (second differences)^2,
 * y = (W + lambda D'D)^-1 W x, in place in y (= x on entry); w[n] >= 0 with mean 1 keeps the
 * bandwidth's meaning where the weights are even. Needs at least two positive weights (the
 * penalty's null space is the straight lines). Factors work (no allocation). */
static void smooth_weighted(const gsl_matrix *pen, gsl_matrix *work, const double *w, double *y, size_t n)
{
    gsl_matrix_memcpy(work, pen);
    for (size_t i = 0; i < n; i++) {
        *gsl_matrix_ptr(work, i, 0) += w[i];
        y[i] *= w[i];
    }
    gsl_linalg_cholesky_band_decomp(work);
    smooth(work, y, n);
}

int reb_tacholess_create(reb_tacholess **out, const reb_tacholess_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    reb_tacholess_config c = *cfg;
    size_t dec = 1;
    int rc = resolve(&c, &dec);
    if (rc != REB_OK) return rc;

    reb_tacholess *t = reb__calloc_array(1, sizeof *t);
    if (!t) return REB_ENOMEM;
    t->dec = dec;
    t->fa = c.fs_hz / (double)dec;
    t->nd = (c.n - 1) / dec + 1;
    t->win = (size_t)lround(c.window_s * t->fa);
    if (t->win > t->nd) t->win = t->nd;
    t->hop = (size_t)lround(c.hop_s * t->fa);
    if (t->hop < 1) t->hop = 1;
    c.window_s = (double)t->win / t->fa; /* as used */
    c.hop_s = (double)t->hop / t->fa;
    t->cfg = c;

    if (c.source == REB_TACHOLESS_ENVELOPE) {
        reb_envelope_config ec = reb_envelope_config_default(c.n, c.fs_hz);
        ec.hp_hz = c.hp_hz;
        ec.bp_hi_hz = c.bp_hi_hz;
        ec.lp_hz = c.lp_hz;
        ec.order = c.filter_order;
        ec.lp_order = c.filter_order;
        if ((rc = reb_envelope_create(&t->env, &ec)) != REB_OK) goto fail;
    } else if ((rc = reb_filter_create(&t->aa, REB_FILTER_LOWPASS, 8, c.f_max_hz, c.fs_hz, c.n)) != REB_OK) {
        goto fail;
    }
    t->work = reb__malloc_array(c.n, sizeof *t->work);
    t->sd = reb__malloc_array(t->nd, sizeof *t->sd);
    if (!t->work || !t->sd) goto oom;

    reb_stft_config sc = reb_stft_config_default(t->fa, t->nd, t->win);
    sc.hop = t->hop;
    sc.nfft = next_pow2(4 * t->win);
    sc.f_hi_hz = 0.5 * t->fa;
    if ((rc = reb_stft_create(&t->stft, &sc)) != REB_OK) goto fail;
    t->nb = reb_stft_bins(t->stft);
    t->frames = reb_stft_frames(t->stft);
    const double df = reb_stft_df_hz(t->stft);

    /* Candidate speeds and, for each, the fractional bins of its harmonics and valleys. */
    t->ns = c.n_speeds;
    const double lo_hz = c.rpm_lo / 60.0, hi_hz = c.rpm_hi / 60.0;
    t->ds_hz = (hi_hz - lo_hz) / (double)(t->ns - 1);
    const double step_rpm = 3.0 * c.accel_rpm_s * c.hop_s;
    t->jmax = (size_t)ceil(step_rpm / (60.0 * t->ds_hz));
    if (t->jmax < 1) t->jmax = 1;
    if (t->jmax > t->ns - 1) t->jmax = t->ns - 1;
    t->row = reb__malloc_array(t->nb, sizeof *t->row);
    t->cand_hz = reb__malloc_array(t->ns, sizeof *t->cand_hz);
    t->count = reb__malloc_array(t->ns, sizeof *t->count);
    t->pos = reb__malloc_array(t->ns * c.harmonics * 2, sizeof *t->pos);
    t->pen = reb__malloc_array(t->jmax + 1, sizeof *t->pen);
    t->score = reb__malloc_array(t->ns, sizeof *t->score);
    t->acc = reb__malloc_array(t->ns, sizeof *t->acc);
    t->acc2 = reb__malloc_array(t->ns, sizeof *t->acc2);
    t->bp = reb__malloc_array(t->frames, t->ns * sizeof *t->bp);
    t->path = reb__malloc_array(t->frames, sizeof *t->path);
    t->ridge = reb__malloc_array(t->frames, sizeof *t->ridge);
    if (!t->row || !t->cand_hz || !t->count || !t->pos || !t->pen || !t->score || !t->acc || !t->acc2 || !t->bp ||
        !t->path || !t->ridge)
        goto oom;
    const double max_bin = (double)(t->nb - 1);
    for (size_t k = 0; k < t->ns; k++) {
        const double ck = lo_hz + (double)k * t->ds_hz;
        t->cand_hz[k] = ck;
        unsigned m = 0;
        for (unsigned h = 1; h <= c.harmonics; h++) {
            const double fh = (double)h * c.order * ck;
            if (fh > c.f_max_hz) break;
            t->pos[(k * c.harmonics + m) * 2] = fmin(fh / df, max_bin);
            t->pos[(k * c.harmonics + m) * 2 + 1] = fmin(((double)h - 0.5) * c.order * ck / df, max_bin);
            m++;
        }
        t->count[k] = m; /* >= 1: the fundamental at rpm_hi lies inside the band (resolve) */
    }
    for (size_t d = 0; d <= t->jmax; d++) {
        const double q = (double)d * t->ds_hz * 60.0 / (c.accel_rpm_s * c.hop_s);
        t->pen[d] = q * q;
    }

    if (c.bandwidth_hz > 0.0) {
        t->bw_z = fmax(c.bandwidth_hz, REB__CAPTURE * f1_lo_of(&c));
        if ((rc = smoother_create(&t->wz, t->nd, t->bw_z, t->fa)) != REB_OK ||
            (rc = smoother_create(&t->wr, t->nd, c.bandwidth_hz, t->fa)) != REB_OK ||
            (rc = penalty_band(&t->pr, t->nd, c.bandwidth_hz, t->fa)) != REB_OK)
            goto fail;
        if (!(t->wk = gsl_matrix_alloc(t->nd, 3))) goto oom;
    }
    t->r = reb__malloc_array(t->nd, sizeof *t->r);
    t->theta = reb__malloc_array(t->nd, sizeof *t->theta);
    t->zr = reb__malloc_array(t->nd, sizeof *t->zr);
    t->zi = reb__malloc_array(t->nd, sizeof *t->zi);
    t->num = reb__malloc_array(t->nd, sizeof *t->num);
    t->den = reb__malloc_array(t->nd, sizeof *t->den);
    if (!t->r || !t->theta || !t->zr || !t->zi || !t->num || !t->den) goto oom;
    *out = t;
    return REB_OK;
oom:
    rc = reb__error(REB_ENOMEM, "out of memory (tacholess speed of %zu samples)", c.n);
fail:
    reb_tacholess_destroy(t);
    return rc;
}

const reb_tacholess_config *reb_tacholess_config_of(const reb_tacholess *t) { return &t->cfg; }

const double *reb_tacholess_ridge(const reb_tacholess *t, size_t *n_frames, double *t0_s, double *dt_s)
{
    if (n_frames) *n_frames = t->have_ridge ? t->frames : 0;
    if (t0_s) *t0_s = reb_stft_time_s(t->stft, 0);
    if (dt_s) *dt_s = reb_stft_dt_s(t->stft);
    return t->have_ridge ? t->ridge : NULL;
}

/* One frame's amplitude spectrum, turned into its log in t->row. */
static int frame_log(reb_tacholess *t, size_t j)
{
    int rc = reb_stft_execute_frames(t->stft, t->sd, j, 1, t->row);
    if (rc != REB_OK) return rc;
    double mx = 0.0;
    for (size_t k = 0; k < t->nb; k++)
        if (t->row[k] > mx) mx = t->row[k];
    const double floor_v = REB__LOG_FLOOR * mx + DBL_MIN;
    for (size_t k = 0; k < t->nb; k++) t->row[k] = log(t->row[k] + floor_v);
    return REB_OK;
}

static double lerp_bin(const double *l, double p)
{
    size_t i = (size_t)p;
    double f = p - (double)i;
    return f > 0.0 ? l[i] + f * (l[i + 1] - l[i]) : l[i];
}

static double cand_score(const reb_tacholess *t, size_t k)
{
    const double *p = t->pos + k * t->cfg.harmonics * 2;
    double s = 0.0;
    for (unsigned m = 0; m < t->count[k]; m++) s += lerp_bin(t->row, p[2 * m]) - lerp_bin(t->row, p[2 * m + 1]);
    return s / sqrt((double)t->count[k]);
}

/* Dynamic programming over frames and candidates, then the sub-grid refinement of each frame. */
/* cfg.cancel: REB_ECANCELED (message set) when it asks to stop, else REB_OK */
static int cancelled(const reb_tacholess *t, const char *before)
{
    if (!t->cfg.cancel || !t->cfg.cancel(t->cfg.cancel_user)) return REB_OK;
    return reb__error(REB_ECANCELED, "tacholess: cancelled before %s (the cancel callback asked to stop)", before);
}

static int ridge_search(reb_tacholess *t, double *mean_score, size_t *at_limit)
{
    const size_t ns = t->ns, J = t->jmax;
    int rc;
    for (size_t j = 0; j < t->frames; j++) {
        if (j % 64 == 0 && (rc = cancelled(t, "the ridge search"))) return rc;
        if ((rc = frame_log(t, j)) != REB_OK) return rc;
        for (size_t k = 0; k < ns; k++) t->score[k] = cand_score(t, k);
        if (j == 0) {
            const double s0 = t->cfg.start_rpm / 60.0;
            const double tol = fmax(2.0 * t->ds_hz, 0.02 * s0);
            for (size_t k = 0; k < ns; k++)
                t->acc[k] = (isnan(s0) || fabs(t->cand_hz[k] - s0) <= tol) ? t->score[k] : -INFINITY;
            continue;
        }
        uint16_t *bp = t->bp + j * ns;
        double best_all = -INFINITY;
        for (size_t k = 0; k < ns; k++) {
            size_t a = k > J ? k - J : 0, b = k + J < ns - 1 ? k + J : ns - 1;
            double best = -INFINITY;
            size_t arg = k;
            for (size_t d = a; d <= b; d++) {
                double v = t->acc[d] - t->pen[d > k ? d - k : k - d];
                if (v > best) best = v, arg = d;
            }
            bp[k] = (uint16_t)arg;
            t->acc2[k] = best + t->score[k];
            if (t->acc2[k] > best_all) best_all = t->acc2[k];
        }
        /* keep the sums near 0 (only differences matter) */
        for (size_t k = 0; k < ns; k++) t->acc[k] = t->acc2[k] - best_all;
    }
    size_t kb = 0;
    for (size_t k = 1; k < ns; k++)
        if (t->acc[k] > t->acc[kb]) kb = k;
    for (size_t j = t->frames; j-- > 0;) {
        t->path[j] = (uint16_t)kb;
        if (j > 0) kb = t->bp[j * ns + kb];
    }
    double sum = 0.0;
    size_t lim = 0;
    for (size_t j = 0; j < t->frames; j++) {
        if ((rc = frame_log(t, j)) != REB_OK) return rc;
        const size_t k = t->path[j];
        const double s0 = cand_score(t, k);
        double off = 0.0;
        if (k > 0 && k + 1 < ns) {
            const double sm = cand_score(t, k - 1), sp = cand_score(t, k + 1), den = sm - 2.0 * s0 + sp;
            if (den < 0.0) off = fmax(-0.5, fmin(0.5, 0.5 * (sm - sp) / den));
        } else {
            lim++;
        }
        t->ridge[j] = t->cand_hz[k] + off * t->ds_hz;
        sum += s0;
    }
    *mean_score = sum / (double)t->frames;
    *at_limit = lim;
    t->have_ridge = 1;
    return REB_OK;
}

/* Least-squares line through y[0..w): value at index `at` (0 or w - 1). */
static double line_value(const double *y, size_t w, size_t at)
{
    const double mi = 0.5 * (double)(w - 1);
    double my = 0.0;
    for (size_t i = 0; i < w; i++) my += y[i];
    my /= (double)w;
    double sxy = 0.0, sxx = 0.0;
    for (size_t i = 0; i < w; i++) {
        const double d = (double)i - mi;
        sxy += d * (y[i] - my);
        sxx += d * d;
    }
    const double b = sxx > 0.0 ? sxy / sxx : 0.0;
    return my + b * ((double)at - mi);
}

/* The ridge on the decimated grid, extended beyond the first and last frame centres by the
 * least-squares line through the nearest (up to 8) frames. */
static void ridge_to_grid(reb_tacholess *t)
{
    const double t0 = reb_stft_time_s(t->stft, 0), dt = reb_stft_dt_s(t->stft);
    const size_t F = t->frames, m = F < 8 ? F : 8;
    /* end lines in frame units: value and slope per frame */
    double v_first = line_value(t->ridge, m, 0), v_last = line_value(t->ridge + F - m, m, m - 1);
    double s_first = 0.0, s_last = 0.0;
    if (m >= 2) {
        s_first = line_value(t->ridge, m, m - 1) - v_first;
        s_first /= (double)(m - 1);
        s_last = v_last - line_value(t->ridge + F - m, m, 0);
        s_last /= (double)(m - 1);
    }
    for (size_t i = 0; i < t->nd; i++) {
        const double u = ((double)i / t->fa - t0) / dt; /* position in frames */
        double v;
        if (u <= 0.0) v = v_first + s_first * u;
        else if (u >= (double)(F - 1)) v = v_last + s_last * (u - (double)(F - 1));
        else {
            size_t j = (size_t)u;
            double f = u - (double)j;
            v = t->ridge[j] + f * (t->ridge[j + 1] - t->ridge[j]);
        }
        t->r[i] = v;
    }
}

static void clamp_range(reb_tacholess *t)
{
    const double lo = t->cfg.rpm_lo / 60.0, hi = t->cfg.rpm_hi / 60.0;
    for (size_t i = 0; i < t->nd; i++) t->r[i] = fmin(hi, fmax(lo, t->r[i]));
}

/* Phase demodulation around the current estimate (header, step 3). */
static int refine(reb_tacholess *t)
{
    const reb_tacholess_config *c = &t->cfg;
    const size_t nd = t->nd;
    smooth(t->wr, t->r, nd);
    clamp_range(t);
    const double top_hz = c->rpm_hi / 60.0 * c->order;
    int rc;
    for (unsigned it = 0; it < c->iterations; it++) {
        if ((rc = cancelled(t, "a refinement pass"))) return rc;
        t->theta[0] = 0.0;
        for (size_t i = 1; i < nd; i++) t->theta[i] = t->theta[i - 1] + 0.5 * (t->r[i - 1] + t->r[i]) / t->fa;
        memset(t->num, 0, nd * sizeof *t->num);
        memset(t->den, 0, nd * sizeof *t->den);
        for (unsigned h = 1; h <= c->refine_harmonics; h++) {
            if (h > 1 && (double)h * top_hz > c->f_max_hz) break;
            const double hk = (double)h * c->order;
            for (size_t i = 0; i < nd; i++) {
                /* theta is in revolutions: fold whole cycles away before the sine and cosine */
                double ph = hk * t->theta[i];
                ph = 2.0 * REB__PI * (ph - floor(ph));
                t->zr[i] = t->sd[i] * cos(ph);
                t->zi[i] = -t->sd[i] * sin(ph);
            }
            smooth(t->wz, t->zr, nd);
            smooth(t->wz, t->zi, nd);
            const double k = t->fa / (2.0 * REB__PI * hk), hh = (double)h * (double)h;
            for (size_t i = 0; i < nd; i++) {
                size_t a = i > 0 ? i - 1 : 0, b = i + 1 < nd ? i + 1 : nd - 1;
                /* arg(z_b conj z_a) / (b - a): the phase increment per sample, no unwrapping */
                const double re = t->zr[b] * t->zr[a] + t->zi[b] * t->zi[a];
                const double im = t->zi[b] * t->zr[a] - t->zr[b] * t->zi[a];
                const double dpsi = atan2(im, re) / (double)(b - a);
                const double wgt = (t->zr[i] * t->zr[i] + t->zi[i] * t->zi[i]) * hh;
                t->num[i] += wgt * dpsi * k;
                t->den[i] += wgt;
            }
        }
        /* r + correction, smoothed with the component's power as weight: where it fades (a weak
         * line, a dropout) its phase says little and the speed is carried over from around it */
        double mean_w = 0.0;
        for (size_t i = 0; i < nd; i++) mean_w += t->den[i];
        mean_w /= (double)nd;
        if (!(mean_w > 0.0)) break; /* no component at all: keep the ridge */
        for (size_t i = 0; i < nd; i++) {
            if (t->den[i] > 0.0) t->r[i] += t->num[i] / t->den[i];
            t->den[i] /= mean_w;
        }
        smooth_weighted(t->pr, t->wk, t->den, t->r, nd);
        clamp_range(t);
    }
    return REB_OK;
}

int reb_tacholess_execute(reb_tacholess *t, const double *x, double *speed_hz, reb_tacholess_report *rep)
{
    assert(t && x && speed_hz);
    const reb_tacholess_config *c = &t->cfg;
    int rc;
    if (c->source == REB_TACHOLESS_ENVELOPE) {
        if ((rc = reb_envelope_execute(t->env, x, t->work)) != REB_OK) return rc;
    } else {
        if ((rc = reb__check_finite(x, c->n, "tacholess input")) != REB_OK) return rc;
        if ((rc = reb_filter_filtfilt(t->aa, x, t->work, c->n)) != REB_OK) return rc;
    }
    if ((rc = cancelled(t, "the decimation"))) return rc;
    for (size_t i = 0; i < t->nd; i++) t->sd[i] = t->work[i * t->dec];

    double mean_score = 0.0;
    size_t at_limit = 0;
    if ((rc = ridge_search(t, &mean_score, &at_limit)) != REB_OK) return rc;
    ridge_to_grid(t);
    if (c->bandwidth_hz > 0.0) {
        if ((rc = refine(t)) != REB_OK) return rc;
    } else {
        clamp_range(t);
    }

    /* back to the signal's grid */
    double sum = 0.0, mn = INFINITY, mx = -INFINITY;
    for (size_t i = 0; i < c->n; i++) {
        const size_t i0 = i / t->dec, rem = i % t->dec;
        double v = t->r[i0];
        if (rem && i0 + 1 < t->nd) v += (double)rem / (double)t->dec * (t->r[i0 + 1] - t->r[i0]);
        speed_hz[i] = v;
        sum += v;
        if (v < mn) mn = v;
        if (v > mx) mx = v;
    }
    if (rep) {
        rep->n_frames = t->frames;
        rep->window_s = c->window_s;
        rep->hop_s = c->hop_s;
        rep->fs_analysis_hz = t->fa;
        rep->f_max_hz = c->f_max_hz;
        rep->bandwidth_hz = c->bandwidth_hz;
        rep->mean_rpm = 60.0 * sum / (double)c->n;
        rep->min_rpm = 60.0 * mn;
        rep->max_rpm = 60.0 * mx;
        rep->ridge_score = mean_score;
        rep->frames_at_limit = at_limit;
        rep->span_lo_s = reb_stft_time_s(t->stft, 0);
        rep->span_hi_s = reb_stft_time_s(t->stft, t->frames - 1);
    }
    return REB_OK;
}

void reb_tacholess_destroy(reb_tacholess *t)
{
    if (!t) return;
    reb_envelope_destroy(t->env);
    reb_filter_destroy(t->aa);
    if (t->wz) gsl_matrix_free(t->wz);
    if (t->wr) gsl_matrix_free(t->wr);
    if (t->pr) gsl_matrix_free(t->pr);
    if (t->wk) gsl_matrix_free(t->wk);
    reb_stft_destroy(t->stft);
    free(t->work);
    free(t->sd);
    free(t->row);
    free(t->cand_hz);
    free(t->count);
    free(t->pos);
    free(t->pen);
    free(t->score);
    free(t->acc);
    free(t->acc2);
    free(t->bp);
    free(t->path);
    free(t->ridge);
    free(t->r);
    free(t->theta);
    free(t->zr);
    free(t->zi);
    free(t->num);
    free(t->den);
    free(t);
}

int reb_tacholess_compare(const double *est_hz, const double *true_hz, size_t n, reb_tacholess_error *out)
{
    assert(est_hz && true_hz && out);
    memset(out, 0, sizeof *out);
    if (n == 0) return reb__error(REB_EINVAL, "speed comparison of 0 samples");
    double mean = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!(est_hz[i] >= 0.0) || !isfinite(est_hz[i]) || !(true_hz[i] >= 0.0) || !isfinite(true_hz[i]))
            return reb__error(REB_EINVAL, "speed comparison: sample %zu is NaN, infinite or negative (%g, %g)", i,
                              est_hz[i], true_hz[i]);
        mean += true_hz[i];
    }
    mean /= (double)n;
    if (!(mean > 0.0)) return reb__error(REB_EINVAL, "speed comparison: the true speed is 0 throughout");
    double s = 0.0, s2 = 0.0, mx = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double d = est_hz[i] - true_hz[i];
        s += d;
        s2 += d * d;
        if (fabs(d) > mx) mx = fabs(d);
    }
    out->rms_pct = 100.0 * sqrt(s2 / (double)n) / mean;
    out->max_pct = 100.0 * mx / mean;
    out->mean_pct = 100.0 * s / (double)n / mean;
    out->mean_true_hz = mean;
    out->n = n;
    return REB_OK;
}
