/* Phase markers (Sec. 3.2.1-3.2.3): pre-generated, reconstructed from the speed (Formulas 3 and 4),
 * from a tacho; instantaneous speed from markers; comparison with ground truth (Fig. 19).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/marker.h"

#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"
#include "core/parallel.h"
#include "rebsim/error.h"

/* Append t to the output if room is left; counts always. */
static void reb__push(double *t_s, size_t cap, size_t *count, double t)
{
    if (*count < cap) t_s[*count] = t;
    (*count)++;
}

static int reb__finish(size_t count, size_t cap, size_t *n_out, const char *what)
{
    *n_out = count;
    if (count == 0) return reb__error(REB_ENODATA, "%s: no marker found", what);
    if (count > cap)
        return reb__error(REB_ERANGE, "%s: %zu markers found, room for %zu", what, count, cap);
    return REB_OK;
}

/* Block b of a record of n samples: j0 .. j1 - 1. */
static void reb__block_range(size_t b, size_t n, size_t *j0, size_t *j1)
{
    *j0 = b * REB__FBLK;
    *j1 = n - *j0 > REB__FBLK ? *j0 + REB__FBLK : n;
}

/* Markers of marker[j0 .. j1 - 1] pushed into t_s (room cap, *count counts all); with check, the
 * first non-finite sample is an error. */
static int reb__array_block(const double *marker, size_t j0, size_t j1, double fs_hz, int check, double *t_s,
                            size_t cap, size_t *count)
{
    int rc = check ? reb__check_finite_range(marker, j0, j1, "marker array") : REB_OK;
    if (rc) return rc;
    for (size_t i = j0; i < j1; i++)
        if (marker[i] >= 0.5) reb__push(t_s, cap, count, (double)i / fs_hz);
    return REB_OK;
}

static int reb__check_fs(double fs_hz, const char *what)
{
    if (!(fs_hz > 0.0) || !isfinite(fs_hz)) return reb__error(REB_EINVAL, "%s: sample rate %g must be > 0", what, fs_hz);
    return REB_OK;
}

int reb_markers_from_array(const double *marker, size_t n, double fs_hz, double *t_s, size_t cap,
                           size_t *n_out)
{
    assert(marker && n_out && (t_s || cap == 0));
    *n_out = 0;
    int rc = reb__check_fs(fs_hz, "markers");
    if (rc) return rc;
    size_t count = 0;
    if ((rc = reb__array_block(marker, 0, n, fs_hz, 1, t_s, cap, &count))) return rc;
    return reb__finish(count, cap, n_out, "marker array");
}

typedef struct {
    const double *marker;
    size_t n;
    double fs_hz;
    size_t *count, *off;
    double *t;
} reb__array_job;

/* Pass 1 (t == NULL): check and count block b; pass 2: write its markers at off[b]. */
static int reb__array_job_run(void *ctx, size_t b, unsigned worker)
{
    (void)worker;
    const reb__array_job *J = ctx;
    size_t j0, j1, k = 0;
    reb__block_range(b, J->n, &j0, &j1);
    if (!J->t) {
        J->count[b] = 0;
        return reb__array_block(J->marker, j0, j1, J->fs_hz, 1, NULL, 0, &J->count[b]);
    }
    return reb__array_block(J->marker, j0, j1, J->fs_hz, 0, J->t + J->off[b], J->count[b], &k);
}

int reb__markers_from_array_mt(const double *marker, size_t n, double fs_hz, unsigned threads, double **t_s,
                               size_t *n_out)
{
    assert(marker && t_s && n_out);
    *t_s = NULL;
    *n_out = 0;
    int rc = reb__check_fs(fs_hz, "markers");
    if (rc) return rc;
    const size_t nb = reb__nblocks(n);
    reb__array_job J = {marker, n, fs_hz, reb__malloc_array(nb ? nb : 1, sizeof(size_t)),
                        reb__malloc_array(nb ? nb : 1, sizeof(size_t)), NULL};
    rc = J.count && J.off ? reb__par_for(threads, nb, reb__array_job_run, &J) : REB_ENOMEM;
    size_t m = 0;
    for (size_t b = 0; rc == REB_OK && b < nb; b++) {
        J.off[b] = m;
        m += J.count[b];
    }
    if (rc == REB_OK) rc = reb__finish(m, m, n_out, "marker array");
    if (rc == REB_OK && !(J.t = reb__malloc_array(m, sizeof *J.t))) rc = REB_ENOMEM;
    if (rc == REB_OK) rc = reb__par_for(threads, nb, reb__array_job_run, &J);
    free(J.count);
    free(J.off);
    if (rc != REB_OK) {
        free(J.t);
        *n_out = 0;
        return rc; /* the message is set (reb__malloc_array sets one too) */
    }
    *t_s = J.t;
    return REB_OK;
}

reb_recon_config reb_recon_config_default(double fs_hz, double order)
{
    reb_recon_config c = {fs_hz, order, 0.0, REB_REFINE_EXACT};
    return c;
}

void reb_speed_integrate(const double *speed_hz, size_t n, double fs_hz, double *theta_rev)
{
    if (n == 0) return;
    double acc = 0.0, h = 0.5 / fs_hz;
    theta_rev[0] = 0.0;
    for (size_t i = 1; i < n; i++) {
        acc += h * (speed_hz[i - 1] + speed_hz[i]);
        theta_rev[i] = acc;
    }
}

/* Time offset tau in [0, dt] at which the angle phi0 + order (f0 tau + (f1 - f0) tau^2 / (2 dt))
 * reaches target: the exact crossing of the piecewise-linear speed's integral (Sec. 3.2.2). */
static double reb__solve_tau(double phi0, double target, double order, double f0, double f1, double dt)
{
    double a = order * (f1 - f0) / (2.0 * dt), b = order * f0, c = phi0 - target; /* a t^2 + b t + c */
    double tau;
    if (fabs(a) * dt < 1e-12 * (fabs(b) + 1e-300)) {
        tau = b > 0.0 ? -c / b : 0.0;
    } else {
        /* Numerically stable root of a quadratic with the sign chosen for the root in [0, dt]. */
        double disc = b * b - 4.0 * a * c;
        if (disc < 0.0) disc = 0.0;
        double q = -0.5 * (b + (b >= 0.0 ? 1.0 : -1.0) * sqrt(disc));
        double r1 = q / a, r2 = (q != 0.0) ? c / q : r1;
        tau = (r1 >= -1e-12 * dt && r1 <= dt * (1.0 + 1e-12)) ? r1 : r2;
    }
    return fmin(dt, fmax(0.0, tau));
}

static int reb__check_recon(const reb_recon_config *cfg, size_t n)
{
    int rc = reb__check_fs(cfg->fs_hz, "reconstruction");
    if (rc) return rc;
    if (!(cfg->order > 0.0) || !isfinite(cfg->order))
        return reb__error(REB_EINVAL, "reconstruction: order %g must be > 0", cfg->order);
    if (!(cfg->phase >= 0.0 && cfg->phase < 1.0))
        return reb__error(REB_EINVAL, "reconstruction: phase %g must lie in [0, 1)", cfg->phase);
    if (cfg->refine != REB_REFINE_NONE && cfg->refine != REB_REFINE_LINEAR &&
        cfg->refine != REB_REFINE_EXACT)
        return reb__error(REB_EINVAL, "reconstruction: unknown refinement %d", (int)cfg->refine);
    if (n < 2) return reb__error(REB_EINVAL, "reconstruction: speed array of %zu samples (need >= 2)", n);
    return REB_OK;
}

/* The increment of the cycle count per sample is c (speed[i - 1] + speed[i]), c = order / (2 fs),
 * written as the one-thread reconstruction always wrote it. */
static double reb__recon_c(const reb_recon_config *cfg)
{
    const double dt = 1.0 / cfg->fs_hz, h = 0.5 * dt;
    return cfg->order * h;
}

/* Formulas 3/4 on the samples i = max(j0, 1) .. j1 - 1: s = sin(2 pi phi), phi the cycle count
 * (the cumulative trapezoid of order x speed / fs, minus the phase), phi0 its value at sample
 * max(j0, 1) - 1, then phi_i = phi_{i-1} + c (speed[i - 1] + speed[i]): the recurrence of the whole
 * record, so that a block started from the exact phi0 (reb__speed_scan) gives the markers of the
 * one-pass scan, bit for bit. Markers are pushed into t_s (room cap, *count counts all); wave[i]
 * (may be NULL) receives s.
 *
 * Without the wave, s is evaluated only where the test s[i-1] < 0 <= s[i] can hold: where phi
 * passes an integer, or either value lies within 1e-6 cycle of an integer or a half-integer (where
 * the sign of the computed sine could differ from that of the exact one: its argument is off by
 * some 1e-15 phi, far below 1e-6). Elsewhere phi[i-1] <= phi[i] lie in one half of one cycle (the
 * sine keeps its sign) or pass from the positive half to the negative one (never the crossing asked
 * for), so the markers are those of evaluating every sample, bit for bit, at a fraction of the cost. */
static void reb__recon_block(const reb_recon_config *cfg, const double *speed_hz, size_t j0, size_t j1, double phi0,
                             double *wave, double *t_s, size_t cap, size_t *count)
{
    const double dt = 1.0 / cfg->fs_hz, c = reb__recon_c(cfg);
    double phi_prev = phi0, s_prev = 0.0;
    int prev_known = 0;
    if (wave) {
        s_prev = sin(2.0 * REB__PI * phi_prev);
        prev_known = 1;
        if (j0 == 0) wave[0] = s_prev;
    }
    /* the integer part of phi_prev, kept up to date without a floor() per sample (phi never
     * decreases: the speed is >= 0) */
    double k_prev = floor(phi_prev);
    for (size_t i = j0 > 0 ? j0 : 1; i < j1; i++) {
        const double phi = phi_prev + c * (speed_hz[i - 1] + speed_hz[i]);
        if (!wave) {
            const double a = phi - k_prev, b = phi_prev - k_prev;
            int near = b < 1e-6 || b > 1.0 - 1e-6 || fabs(b - 0.5) < 1e-6 || a > 1.0 - 1e-6 || fabs(a - 0.5) < 1e-6;
            if (a < 1.0 && !near) { /* same cycle, away from the critical values */
                phi_prev = phi;
                prev_known = 0;
                continue;
            }
            if (!prev_known) s_prev = sin(2.0 * REB__PI * phi_prev);
        }
        double s = sin(2.0 * REB__PI * phi);
        if (wave) wave[i] = s;
        if (s_prev < 0.0 && s >= 0.0) {
            double t;
            if (cfg->refine == REB_REFINE_NONE) {
                t = (double)i * dt;
            } else if (cfg->refine == REB_REFINE_LINEAR) {
                t = ((double)(i - 1) + s_prev / (s_prev - s)) * dt;
            } else {
                /* The crossing is at the integer cycle count k in (phi_prev, phi]. */
                double k = floor(phi);
                t = (double)(i - 1) * dt +
                    reb__solve_tau(phi_prev, k, cfg->order, speed_hz[i - 1], speed_hz[i], dt);
            }
            reb__push(t_s, cap, count, t);
        }
        phi_prev = phi;
        s_prev = s;
        prev_known = 1;
        if (phi - k_prev >= 1.0) k_prev = floor(phi);
    }
}

static int reb__bad_speed(const double *v, size_t i)
{
    return reb__error(REB_EINVAL, "speed sample %zu is %g (must be finite and >= 0)", i, v[i]);
}

int reb_markers_reconstruct(const reb_recon_config *cfg, const double *speed_hz, size_t n,
                            double *wave, double *t_s, size_t cap, size_t *n_out)
{
    assert(cfg && speed_hz && n_out && (t_s || cap == 0));
    *n_out = 0;
    int rc = reb__check_recon(cfg, n);
    if (rc) return rc;
    for (size_t i = 0; i < n; i++)
        if (!(speed_hz[i] >= 0.0) || !isfinite(speed_hz[i])) return reb__bad_speed(speed_hz, i);
    size_t count = 0;
    reb__recon_block(cfg, speed_hz, 0, n, -cfg->phase, wave, t_s, cap, &count);
    return reb__finish(count, cap, n_out, "reconstruction");
}

/* ---- the same on several threads, block by block ---- */

int reb__speed_scan(const double *speed_hz, size_t n, const reb_recon_config *cfg, size_t n_cfg, double *phi0,
                    double *sum_hz)
{
    assert(speed_hz && (cfg || n_cfg == 0) && (phi0 || n_cfg == 0) && n_cfg <= 2 && sum_hz);
    *sum_hz = 0.0;
    for (size_t k = 0; k < n_cfg; k++) {
        int rc = reb__check_recon(&cfg[k], n);
        if (rc) return rc;
    }
    const size_t nb = reb__nblocks(n);
    /* the recurrences of reb__recon_block, side by side (independent chains: one pass costs about
     * what one chain does) */
    double c[2] = {0.0, 0.0}, phi[2] = {0.0, 0.0}, sum = 0.0;
    for (size_t k = 0; k < n_cfg; k++) {
        c[k] = reb__recon_c(&cfg[k]);
        phi[k] = -cfg[k].phase;
    }
    for (size_t b = 0; b < nb; b++) {
        size_t j0, j1;
        reb__block_range(b, n, &j0, &j1);
        for (size_t k = 0; k < n_cfg; k++) phi0[k * (nb + 1) + b] = phi[k];
        for (size_t i = j0; i < j1; i++) {
            const double v = speed_hz[i];
            if (!(v >= 0.0) || !isfinite(v)) return reb__bad_speed(speed_hz, i);
            sum += v;
            if (i == 0) continue;
            const double pair = speed_hz[i - 1] + v;
            phi[0] = phi[0] + c[0] * pair;
            phi[1] = phi[1] + c[1] * pair;
        }
    }
    for (size_t k = 0; k < n_cfg; k++) phi0[k * (nb + 1) + nb] = phi[k];
    *sum_hz = sum;
    return REB_OK;
}

typedef struct {
    const reb_recon_config *cfg;
    const double *v;
    size_t n;
    const double *phi0;
    double *wave, *t;
    const size_t *off, *cap;
    size_t *count;
} reb__recon_job;

static int reb__recon_job_run(void *ctx, size_t b, unsigned worker)
{
    (void)worker;
    const reb__recon_job *J = ctx;
    size_t j0, j1;
    reb__block_range(b, J->n, &j0, &j1);
    J->count[b] = 0;
    reb__recon_block(J->cfg, J->v, j0, j1, J->phi0[b], J->wave, J->t + J->off[b], J->cap[b], &J->count[b]);
    return REB_OK;
}

int reb__markers_reconstruct_mt(const reb_recon_config *cfg, const double *speed_hz, size_t n, const double *phi0,
                                double *wave, unsigned threads, double **t_s, size_t *n_out)
{
    assert(cfg && speed_hz && phi0 && t_s && n_out);
    *t_s = NULL;
    *n_out = 0;
    int rc = reb__check_recon(cfg, n);
    if (rc) return rc;
    const size_t nb = reb__nblocks(n);
    /* per block: room for its markers (the integers its cycle count passes, plus slack), where they
     * go in the scratch, how many it found */
    size_t *off = reb__malloc_array(nb, sizeof *off), *cap = reb__malloc_array(nb, sizeof *cap);
    size_t *count = reb__malloc_array(nb, sizeof *count);
    double *scratch = NULL, *t = NULL;
    rc = off && cap && count ? REB_OK : REB_ENOMEM;
    for (int pass = 0; rc == REB_OK && pass < 2; pass++) {
        size_t total = 0;
        if (pass == 0) {
            double bound = floor(phi0[nb]) - floor(phi0[0]) + 2.0 * (double)nb;
            for (size_t b = 0; b < nb; b++)
                cap[b] = bound < 1e9 ? (size_t)(floor(phi0[b + 1]) - floor(phi0[b])) + 2 : 0; /* 0: count first */
        } else {
            int short_of_room = 0;
            for (size_t b = 0; b < nb; b++) short_of_room |= count[b] > cap[b];
            if (!short_of_room) break;
            memcpy(cap, count, nb * sizeof *cap); /* exact room this time */
        }
        for (size_t b = 0; b < nb; b++) {
            off[b] = total;
            total += cap[b];
        }
        free(scratch);
        if (!(scratch = reb__malloc_array(total ? total : 1, sizeof *scratch))) {
            rc = REB_ENOMEM;
            break;
        }
        reb__recon_job J = {cfg, speed_hz, n, phi0, wave, scratch, off, cap, count};
        rc = reb__par_for(threads, nb, reb__recon_job_run, &J);
    }
    size_t m = 0;
    for (size_t b = 0; rc == REB_OK && b < nb; b++) m += count[b];
    if (rc == REB_OK && !(t = reb__malloc_array(m ? m : 1, sizeof *t))) rc = REB_ENOMEM;
    for (size_t b = 0, k = 0; rc == REB_OK && b < nb; k += count[b], b++)
        memcpy(t + k, scratch + off[b], count[b] * sizeof *t);
    free(off);
    free(cap);
    free(count);
    free(scratch);
    if (rc == REB_OK) rc = reb__finish(m, m, n_out, "reconstruction");
    if (rc != REB_OK) {
        free(t);
        return rc;
    }
    *t_s = t;
    return REB_OK;
}

reb_tacho_config reb_tacho_config_default(double fs_hz)
{
    reb_tacho_config c = {fs_hz, 0.5, 0.1, 0, 1};
    return c;
}

int reb_markers_from_tacho(const reb_tacho_config *cfg, const double *x, size_t n, double *t_s,
                           size_t cap, size_t *n_out)
{
    assert(cfg && x && n_out && (t_s || cap == 0));
    *n_out = 0;
    int rc = reb__check_fs(cfg->fs_hz, "tacho");
    if (rc) return rc;
    if (!isfinite(cfg->threshold) || !(cfg->hysteresis >= 0.0) || !isfinite(cfg->hysteresis))
        return reb__error(REB_EINVAL, "tacho: threshold %g and hysteresis %g must be finite, hysteresis >= 0",
                          cfg->threshold, cfg->hysteresis);
    if (cfg->pulses_per_rev < 1) return reb__error(REB_EINVAL, "tacho: pulses per revolution must be >= 1");
    if ((rc = reb__check_finite(x, n, "tacho"))) return rc;
    /* Work on the rising slope of sgn * x so one loop serves both slopes. */
    const double sgn = cfg->falling ? -1.0 : 1.0, thr = sgn * cfg->threshold;
    const double rearm = thr - cfg->hysteresis;
    int armed = n > 0 && sgn * x[0] < thr;
    size_t count = 0, pulse = 0;
    for (size_t i = 1; i < n; i++) {
        double a = sgn * x[i - 1], b = sgn * x[i];
        if (!armed) {
            if (b < rearm || (cfg->hysteresis == 0.0 && b < thr)) armed = 1;
            continue;
        }
        if (a < thr && b >= thr) {
            if (pulse % cfg->pulses_per_rev == 0)
                reb__push(t_s, cap, &count, ((double)(i - 1) + (thr - a) / (b - a)) / cfg->fs_hz);
            pulse++;
            armed = 0;
        }
    }
    return reb__finish(count, cap, n_out, "tacho");
}

static int reb__check_markers(const double *t_s, size_t m, double order)
{
    if (m < 2) return reb__error(REB_EINVAL, "markers: %zu given, at least 2 are needed", m);
    if (!(order > 0.0) || !isfinite(order))
        return reb__error(REB_EINVAL, "markers: order %g must be > 0", order);
    return reb__check_increasing(t_s, m, "marker");
}

int reb_marker_speed(const double *t_s, size_t m, double order, double *mid_s, double *hz)
{
    assert(t_s && mid_s && hz);
    int rc = reb__check_markers(t_s, m, order);
    if (rc) return rc;
    for (size_t i = 0; i + 1 < m; i++) {
        mid_s[i] = 0.5 * (t_s[i] + t_s[i + 1]);
        hz[i] = 1.0 / (order * (t_s[i + 1] - t_s[i]));
    }
    return REB_OK;
}

/* Marker speed at times t that only increase: held before the first and after the last midpoint,
 * linear between. j is the interval index, jc the one whose midpoints and speeds are cached. */
typedef struct {
    size_t j, jc;
    double ma, mb, ha, hb;
} reb__mcursor;

/* A cursor for times from t on: j the first interval whose right midpoint is not below t (or
 * m - 2), found by bisection; the value at every later t is that of a cursor started at j = 0. */
static reb__mcursor reb__mcursor_at(const double *t_s, size_t m, double t)
{
    size_t lo = 0, hi = m - 2;
    while (lo < hi) {
        size_t k = lo + (hi - lo) / 2;
        if (0.5 * (t_s[k + 1] + t_s[k + 2]) < t)
            lo = k + 1;
        else
            hi = k;
    }
    reb__mcursor c = {lo, SIZE_MAX, 0.0, 0.0, 0.0, 0.0};
    return c;
}

static double reb__mcursor_speed(reb__mcursor *c, const double *t_s, size_t m, double order, double t)
{
    double mid0 = 0.5 * (t_s[0] + t_s[1]);
    if (m == 2 || t <= mid0) return 1.0 / (order * (t_s[1] - t_s[0]));
    while (c->j + 2 < m && 0.5 * (t_s[c->j + 1] + t_s[c->j + 2]) < t) c->j++;
    if (c->j + 2 >= m) return 1.0 / (order * (t_s[m - 1] - t_s[m - 2]));
    if (c->j != c->jc) {
        const double *p = t_s + c->j;
        c->ma = 0.5 * (p[0] + p[1]);
        c->mb = 0.5 * (p[1] + p[2]);
        c->ha = 1.0 / (order * (p[1] - p[0]));
        c->hb = 1.0 / (order * (p[2] - p[1]));
        c->jc = c->j;
    }
    return c->ha + (t - c->ma) / (c->mb - c->ma) * (c->hb - c->ha);
}

int reb_marker_speed_grid(const double *t_s, size_t m, double order, double fs_hz, size_t n,
                          double *speed_hz)
{
    assert(t_s && speed_hz);
    int rc = reb__check_markers(t_s, m, order);
    if (rc) return rc;
    if ((rc = reb__check_fs(fs_hz, "marker speed"))) return rc;
    reb__mcursor c = reb__mcursor_at(t_s, m, 0.0);
    for (size_t i = 0; i < n; i++) speed_hz[i] = reb__mcursor_speed(&c, t_s, m, order, (double)i / fs_hz);
    return REB_OK;
}

/* The speed comparison of one block of samples: its sum of squared errors, maximum, count. */
typedef struct {
    double s2, max_hz;
    size_t count;
} reb__cmp_part;

typedef struct {
    const double *t_s;
    size_t m;
    double order;
    const double *true_hz;
    size_t n;
    double fs_hz;
    reb__cmp_part *part;
} reb__cmp_job;

/* Samples per run of the comparison's vectorised part. */
#define REB__CMP_RUN 256

/* The marker speed interpolated between midpoints, compared sample by sample where it is an
 * interpolation (between the first and the last midpoint), not an extrapolation. Each sample's
 * error is what reb__mcursor_speed gives at t = i / fs_hz, to the bit; the samples of one marker
 * interval are taken together: their errors in a loop without branches (which the compiler
 * vectorises: two divisions per sample), then added up in sample order. */
static int reb__cmp_block(const reb__cmp_job *J, size_t b, reb__cmp_part *P)
{
    size_t j0, j1;
    reb__block_range(b, J->n, &j0, &j1);
    int rc = reb__check_finite_range(J->true_hz, j0, j1, "true speed");
    if (rc) return rc;
    const double *t_s = J->t_s, *tru = J->true_hz, fs = J->fs_hz;
    const size_t m = J->m;
    const double first = 0.5 * (t_s[0] + t_s[1]), last = 0.5 * (t_s[m - 2] + t_s[m - 1]);
    reb__mcursor c = reb__mcursor_at(t_s, m, (double)j0 / fs);
    reb__cmp_part q = {0.0, 0.0, 0};
    double e[REB__CMP_RUN];
    size_t i = j0;
    while (i < j1 && (double)i / fs < first) i++;
    while (i < j1) {
        const double t = (double)i / fs;
        if (t > last) break; /* t only increases */
        if (m == 2) { /* one interval: its speed, constant */
            e[0] = fabs(reb__mcursor_speed(&c, t_s, m, J->order, t) - tru[i]);
            q.s2 += e[0] * e[0];
            if (e[0] > q.max_hz) q.max_hz = e[0];
            q.count++;
            i++;
            continue;
        }
        /* the interval of t as reb__mcursor_speed finds it (first <= t <= last: an interpolation;
         * at t = first its formula gives the first interval's speed, as the constant branch) */
        while (c.j + 2 < m && 0.5 * (t_s[c.j + 1] + t_s[c.j + 2]) < t) c.j++;
        const double *p = t_s + c.j;
        const double ma = 0.5 * (p[0] + p[1]), mb = 0.5 * (p[1] + p[2]);
        const double ha = 1.0 / (J->order * (p[1] - p[0])), hb = 1.0 / (J->order * (p[2] - p[1]));
        const double den = mb - ma, dh = hb - ha;
        /* its samples: i .. end - 1, those with i / fs <= mb (a prefix: i / fs increases with i) */
        const double est = mb * fs;
        size_t end = est >= (double)j1 ? j1 : est > (double)(i + 1) ? (size_t)est : i + 1;
        while (end > i + 1 && (double)(end - 1) / fs > mb) end--;
        while (end < j1 && (double)end / fs <= mb) end++;
        for (size_t k0 = i; k0 < end; k0 += REB__CMP_RUN) {
            const int len = (int)(end - k0 < REB__CMP_RUN ? end - k0 : REB__CMP_RUN);
            const double base = (double)k0, *tk = tru + k0; /* base + (double)k: exact, (double)(k0 + k) */
            for (int k = 0; k < len; k++) e[k] = fabs(ha + ((base + (double)k) / fs - ma) / den * dh - tk[k]);
            for (int k = 0; k < len; k++) {
                q.s2 += e[k] * e[k];
                if (e[k] > q.max_hz) q.max_hz = e[k]; /* fmax for finite values, without its call */
            }
            q.count += (size_t)len;
        }
        i = end;
    }
    *P = q;
    return REB_OK;
}

static int reb__cmp_job_run(void *ctx, size_t b, unsigned worker)
{
    (void)worker;
    const reb__cmp_job *J = ctx;
    return reb__cmp_block(J, b, &J->part[b]);
}

int reb_markers_compare(const double *t_s, size_t m, double order, const double *true_hz, size_t n,
                        double fs_hz, const double *ref_s, size_t n_ref, reb_marker_compare *out)
{
    return reb__markers_compare_mt(t_s, m, order, true_hz, n, fs_hz, ref_s, n_ref, 1, out);
}

int reb__markers_compare_mt(const double *t_s, size_t m, double order, const double *true_hz, size_t n,
                            double fs_hz, const double *ref_s, size_t n_ref, unsigned threads, reb_marker_compare *out)
{
    assert(t_s && true_hz && out && (ref_s || n_ref == 0));
    memset(out, 0, sizeof *out);
    int rc = reb__check_markers(t_s, m, order);
    if (rc) return rc;
    if ((rc = reb__check_fs(fs_hz, "marker comparison"))) return rc;
    if ((rc = reb__check_finite(ref_s, n_ref, "reference time"))) return rc;

    /* Speed, block by block; the blocks' sums added in block order (the same bits at any thread
     * count; one thread allocates nothing). */
    const size_t nb = reb__nblocks(n);
    reb__cmp_job J = {t_s, m, order, true_hz, n, fs_hz, NULL};
    if (threads > 1 && nb > 1 && !(J.part = reb__malloc_array(nb, sizeof *J.part))) return REB_ENOMEM;
    if (J.part) rc = reb__par_for(threads, nb, reb__cmp_job_run, &J);
    double s2 = 0.0;
    for (size_t b = 0; rc == REB_OK && b < nb; b++) {
        reb__cmp_part q;
        if (J.part)
            q = J.part[b];
        else if ((rc = reb__cmp_block(&J, b, &q)))
            break;
        s2 += q.s2;
        out->speed_max_hz = fmax(out->speed_max_hz, q.max_hz);
        out->n_speed += q.count;
    }
    free(J.part);
    if (rc) {
        memset(out, 0, sizeof *out);
        return rc;
    }
    if (out->n_speed) out->speed_rms_hz = sqrt(s2 / (double)out->n_speed);

    /* Timing: nearest marker to each reference time inside the marker span. */
    size_t k = 0;
    double sum = 0.0, sq = 0.0;
    for (size_t r = 0; r < n_ref; r++) {
        double tr = ref_s[r];
        if (tr < t_s[0] - 0.5 * (t_s[1] - t_s[0]) || tr > t_s[m - 1] + 0.5 * (t_s[m - 1] - t_s[m - 2]))
            continue;
        while (k + 1 < m && fabs(t_s[k + 1] - tr) <= fabs(t_s[k] - tr)) k++;
        double e = t_s[k] - tr;
        sum += e;
        sq += e * e;
        out->timing_max_s = fmax(out->timing_max_s, fabs(e));
        out->n_timing++;
    }
    if (out->n_timing) {
        out->timing_mean_s = sum / (double)out->n_timing;
        out->timing_rms_s = sqrt(sq / (double)out->n_timing);
    }
    return REB_OK;
}
