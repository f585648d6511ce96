/* Phase markers (Sec. 3.2.1-3.2.3): pre-generated, reconstructed from the speed (Formulas 3 and 4),
 * from a tacho; instantaneous speed from markers; comparison with ground truth (Fig. 19).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/marker.h"

#include <assert.h>
#include <math.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"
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

int reb_markers_from_array(const double *marker, size_t n, double fs_hz, double *t_s, size_t cap,
                           size_t *n_out)
{
    assert(marker && n_out && (t_s || cap == 0));
    *n_out = 0;
    if (!(fs_hz > 0.0) || !isfinite(fs_hz))
        return reb__error(REB_EINVAL, "markers: sample rate %g must be > 0", fs_hz);
    int rc = reb__check_finite(marker, n, "marker array");
    if (rc) return rc;
    size_t count = 0;
    for (size_t i = 0; i < n; i++)
        if (marker[i] >= 0.5) reb__push(t_s, cap, &count, (double)i / fs_hz);
    return reb__finish(count, cap, n_out, "marker array");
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

int reb_markers_reconstruct(const reb_recon_config *cfg, const double *speed_hz, size_t n,
                            double *wave, double *t_s, size_t cap, size_t *n_out)
{
    assert(cfg && speed_hz && n_out && (t_s || cap == 0));
    *n_out = 0;
    if (!(cfg->fs_hz > 0.0) || !isfinite(cfg->fs_hz))
        return reb__error(REB_EINVAL, "reconstruction: sample rate %g must be > 0", cfg->fs_hz);
    if (!(cfg->order > 0.0) || !isfinite(cfg->order))
        return reb__error(REB_EINVAL, "reconstruction: order %g must be > 0", cfg->order);
    if (!(cfg->phase >= 0.0 && cfg->phase < 1.0))
        return reb__error(REB_EINVAL, "reconstruction: phase %g must lie in [0, 1)", cfg->phase);
    if (cfg->refine != REB_REFINE_NONE && cfg->refine != REB_REFINE_LINEAR &&
        cfg->refine != REB_REFINE_EXACT)
        return reb__error(REB_EINVAL, "reconstruction: unknown refinement %d", (int)cfg->refine);
    if (n < 2) return reb__error(REB_EINVAL, "reconstruction: speed array of %zu samples (need >= 2)", n);
    for (size_t i = 0; i < n; i++)
        if (!(speed_hz[i] >= 0.0) || !isfinite(speed_hz[i]))
            return reb__error(REB_EINVAL, "speed sample %zu is %g (must be finite and >= 0)", i,
                              speed_hz[i]);
    const double dt = 1.0 / cfg->fs_hz, h = 0.5 * dt;
    /* Formulas 3/4: s = sin(2 pi order theta), theta the integrated speed (cumulative trapezoid).
     * Without the wave, s is evaluated only where the test s[i-1] < 0 <= s[i] can hold: where the
     * cycle count phi passes an integer, or either value lies within 1e-6 cycle of an integer or a
     * half-integer (where the sign of the computed sine could differ from that of the exact one:
     * its argument is off by some 1e-15 phi, far below 1e-6). Elsewhere phi[i-1] <= phi[i] lie in
     * one half of one cycle (the sine keeps its sign) or pass from the positive half to the
     * negative one (never the crossing asked for), so the markers are those of evaluating every
     * sample, bit for bit, at a fraction of the cost. */
    double phi_prev = -cfg->phase, s_prev = sin(2.0 * REB__PI * phi_prev);
    int prev_known = 1;
    if (wave) wave[0] = s_prev;
    size_t count = 0;
    /* the integer part of phi_prev, kept up to date without a floor() per sample (phi never
     * decreases: the speed is >= 0) */
    double k_prev = floor(phi_prev);
    for (size_t i = 1; i < n; i++) {
        double phi = phi_prev + cfg->order * h * (speed_hz[i - 1] + speed_hz[i]);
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
            reb__push(t_s, cap, &count, t);
        }
        phi_prev = phi;
        s_prev = s;
        prev_known = 1;
        if (phi - k_prev >= 1.0) k_prev = floor(phi);
    }
    return reb__finish(count, cap, n_out, "reconstruction");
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
    if (!(cfg->fs_hz > 0.0) || !isfinite(cfg->fs_hz))
        return reb__error(REB_EINVAL, "tacho: sample rate %g must be > 0", cfg->fs_hz);
    if (!isfinite(cfg->threshold) || !(cfg->hysteresis >= 0.0) || !isfinite(cfg->hysteresis))
        return reb__error(REB_EINVAL, "tacho: threshold %g and hysteresis %g must be finite, hysteresis >= 0",
                          cfg->threshold, cfg->hysteresis);
    if (cfg->pulses_per_rev < 1) return reb__error(REB_EINVAL, "tacho: pulses per revolution must be >= 1");
    int rc = reb__check_finite(x, n, "tacho");
    if (rc) return rc;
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

/* Marker speed at time t: hold before the first and after the last midpoint, linear between.
 * *j is a cursor (interval index) that only moves forward, for monotone t. */
static double reb__marker_speed_at(const double *t_s, size_t m, double order, double t, size_t *j)
{
    double mid0 = 0.5 * (t_s[0] + t_s[1]);
    if (m == 2 || t <= mid0) return 1.0 / (order * (t_s[1] - t_s[0]));
    while (*j + 2 < m && 0.5 * (t_s[*j + 1] + t_s[*j + 2]) < t) (*j)++;
    if (*j + 2 >= m) return 1.0 / (order * (t_s[m - 1] - t_s[m - 2]));
    const double *p = t_s + *j;
    double ma = 0.5 * (p[0] + p[1]), mb = 0.5 * (p[1] + p[2]);
    double ha = 1.0 / (order * (p[1] - p[0])), hb = 1.0 / (order * (p[2] - p[1]));
    return ha + (t - ma) / (mb - ma) * (hb - ha);
}

int reb_marker_speed_grid(const double *t_s, size_t m, double order, double fs_hz, size_t n,
                          double *speed_hz)
{
    assert(t_s && speed_hz);
    int rc = reb__check_markers(t_s, m, order);
    if (rc) return rc;
    if (!(fs_hz > 0.0) || !isfinite(fs_hz))
        return reb__error(REB_EINVAL, "marker speed: sample rate %g must be > 0", fs_hz);
    size_t j = 0;
    for (size_t i = 0; i < n; i++) speed_hz[i] = reb__marker_speed_at(t_s, m, order, (double)i / fs_hz, &j);
    return REB_OK;
}

int reb_markers_compare(const double *t_s, size_t m, double order, const double *true_hz, size_t n,
                        double fs_hz, const double *ref_s, size_t n_ref, reb_marker_compare *out)
{
    assert(t_s && true_hz && out && (ref_s || n_ref == 0));
    memset(out, 0, sizeof *out);
    int rc = reb__check_markers(t_s, m, order);
    if (rc) return rc;
    if (!(fs_hz > 0.0) || !isfinite(fs_hz))
        return reb__error(REB_EINVAL, "marker comparison: sample rate %g must be > 0", fs_hz);
    if ((rc = reb__check_finite(true_hz, n, "true speed"))) return rc;
    if ((rc = reb__check_finite(ref_s, n_ref, "reference time"))) return rc;

    /* Speed: the marker speed interpolated between midpoints, compared sample by sample where it
     * is an interpolation (between the first and the last midpoint), not an extrapolation. */
    double first = 0.5 * (t_s[0] + t_s[1]), last = 0.5 * (t_s[m - 2] + t_s[m - 1]);
    size_t j = 0;
    double s2 = 0.0;
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / fs_hz;
        if (t < first || t > last) continue;
        double v = reb__marker_speed_at(t_s, m, order, t, &j);
        double e = v - true_hz[i];
        s2 += e * e;
        out->speed_max_hz = fmax(out->speed_max_hz, fabs(e));
        out->n_speed++;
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
