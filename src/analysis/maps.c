/* Run-up maps: spectrogram / rpm-frequency map, rpm-order map from the angle-domain signal, of the
 * signal or its envelope, binned on an rpm grid, and order tracks. Conventions:
 * include/rebsim/maps.h, docs/runup.md.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/maps.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"
#include "rebsim/envelope.h"
#include "rebsim/error.h"
#include "rebsim/marker.h"
#include "rebsim/order.h"
#include "rebsim/stft.h"

struct reb_map {
    reb_map_config cfg;      /* automatic fields resolved */
    reb_envelope *env;
    double *work;            /* [n] the envelope (envelope maps) */
    reb_resampler *rs;       /* ORDER maps */
    double *angle;           /* [n_angle] angle-domain signal */
    size_t n_angle;
    double spr;              /* ORDER: angle samples per revolution (spc x marker order) */
    reb_stft *stft;
    size_t frames, bins;
    double bin0, step, enbw;
    double *data;            /* [frames x bins] */
    double *t_frame, *rpm_frame; /* [frames] */
};

reb_map_config reb_map_config_default(reb_map_domain domain, double fs_hz, size_t n)
{
    reb_map_config c;
    memset(&c, 0, sizeof c);
    c.domain = domain;
    c.fs_hz = fs_hz;
    c.n = n;
    c.envelope = 0;
    const reb_envelope_config e = reb_envelope_config_default(n, fs_hz);
    c.hp_hz = e.hp_hz;
    c.bp_hi_hz = e.bp_hi_hz;
    c.lp_hz = e.lp_hz;
    c.filter_order = e.order;
    c.window = REB_WINDOW_HANN;
    c.window_s = 0.1;
    c.window_rev = 8.0;
    c.overlap = 0.75;
    c.zero_pad = 1;
    c.f_max_hz = 0.0;
    c.order_max = 0.0;
    c.samples_per_rev = 0;
    return c;
}

static int check_common(const reb_map_config *c)
{
    if (c->domain != REB_MAP_FREQUENCY && c->domain != REB_MAP_ORDER)
        return reb__error(REB_EINVAL, "map: unknown domain %d", (int)c->domain);
    if (!(isfinite(c->fs_hz) && c->fs_hz > 0.0))
        return reb__error(REB_EINVAL, "map: sample rate %g Hz must be finite and > 0", c->fs_hz);
    if (c->n < 4) return reb__error(REB_EINVAL, "map: record of %zu samples is too short", c->n);
    if (!(c->overlap >= 0.0 && c->overlap < 1.0))
        return reb__error(REB_EINVAL, "map: overlap %g must lie in [0, 1)", c->overlap);
    if (c->zero_pad < 1 || c->zero_pad > 16)
        return reb__error(REB_EINVAL, "map: zero-padding factor %u outside 1..16", c->zero_pad);
    if (c->envelope != 0 && c->envelope != 1) return reb__error(REB_EINVAL, "map: envelope must be 0 or 1");
    return REB_OK;
}

/* The envelope object and buffer (envelope maps only). */
static int make_envelope(reb_map *m)
{
    if (!m->cfg.envelope) return REB_OK;
    reb_envelope_config ec = reb_envelope_config_default(m->cfg.n, m->cfg.fs_hz);
    ec.hp_hz = m->cfg.hp_hz;
    ec.bp_hi_hz = m->cfg.bp_hi_hz;
    ec.lp_hz = m->cfg.lp_hz;
    ec.order = m->cfg.filter_order;
    ec.lp_order = m->cfg.filter_order;
    int rc = reb_envelope_create(&m->env, &ec);
    if (rc != REB_OK) return reb__error_context(rc, "map envelope: ");
    if (!(m->work = reb__malloc_array(m->cfg.n, sizeof *m->work))) return REB_ENOMEM;
    return REB_OK;
}

/* STFT of `len` samples at rate `rate` (Hz, or samples per revolution), frames of `win` samples,
 * bins up to `top`; the map and frame arrays. */
static int make_frames(reb_map *m, double rate, size_t len, size_t win, double top)
{
    const reb_map_config *c = &m->cfg;
    if (win < 2 || win > len)
        return reb__error(REB_EINVAL, "map: a frame of %zu samples does not fit a record of %zu (at least 2, at most "
                          "the record)", win, len);
    reb_stft_config sc = reb_stft_config_default(rate, len, win);
    size_t hop = (size_t)lround((1.0 - c->overlap) * (double)win);
    sc.hop = hop < 1 ? 1 : hop;
    sc.nfft = (size_t)c->zero_pad * win;
    sc.window = c->window;
    sc.f_hi_hz = top;
    int rc = reb_stft_create(&m->stft, &sc);
    if (rc != REB_OK) return reb__error_context(rc, "map: ");
    m->frames = reb_stft_frames(m->stft);
    m->bins = reb_stft_bins(m->stft);
    m->bin0 = reb_stft_f0_hz(m->stft);
    m->step = reb_stft_df_hz(m->stft);
    m->enbw = reb_stft_enbw(m->stft);
    m->data = reb__malloc_array(m->frames, m->bins * sizeof *m->data);
    m->t_frame = reb__malloc_array(m->frames, sizeof *m->t_frame);
    m->rpm_frame = reb__malloc_array(m->frames, sizeof *m->rpm_frame);
    if (!m->data || !m->t_frame || !m->rpm_frame)
        return reb__error(REB_ENOMEM, "out of memory (map of %zu x %zu)", m->frames, m->bins);
    return REB_OK;
}

static int check_speed(const double *speed_hz, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!(speed_hz[i] >= 0.0) || !isfinite(speed_hz[i]))
            return reb__error(REB_EINVAL, "map: shaft speed sample %zu is %g (must be finite, >= 0)", i, speed_hz[i]);
    return REB_OK;
}

static int create_frequency(reb_map *m, const double *speed_hz)
{
    reb_map_config *c = &m->cfg;
    if (!(isfinite(c->window_s) && c->window_s > 0.0))
        return reb__error(REB_EINVAL, "map: window %g s must be > 0", c->window_s);
    if (c->f_max_hz == 0.0) c->f_max_hz = (c->envelope && c->lp_hz > 0.0) ? c->lp_hz : 0.5 * c->fs_hz;
    if (!(c->f_max_hz > 0.0)) return reb__error(REB_EINVAL, "map: top frequency %g Hz must be > 0", c->f_max_hz);
    int rc;
    if (speed_hz && (rc = check_speed(speed_hz, c->n)) != REB_OK) return rc;
    const size_t win = (size_t)lround(c->window_s * c->fs_hz);
    if ((rc = make_frames(m, c->fs_hz, c->n, win, c->f_max_hz)) != REB_OK) return rc;
    const size_t hop = reb_stft_config_of(m->stft)->hop;
    for (size_t j = 0; j < m->frames; j++) {
        m->t_frame[j] = reb_stft_time_s(m->stft, j);
        double s = 0.0;
        if (speed_hz)
            for (size_t i = 0; i < win; i++) s += speed_hz[j * hop + i];
        m->rpm_frame[j] = speed_hz ? 60.0 * s / (double)win : NAN;
    }
    return REB_OK;
}

/* ORDER maps: resampler at the markers, the angle record, frame times and rpm. */
static int create_order(reb_map *m, const double *t_s, size_t nm, double marker_order)
{
    reb_map_config *c = &m->cfg;
    int rc;
    if (!(isfinite(c->window_rev) && c->window_rev > 0.0))
        return reb__error(REB_EINVAL, "map: window of %g revolutions must be > 0", c->window_rev);
    if (!(isfinite(marker_order) && marker_order > 0.0))
        return reb__error(REB_EINVAL, "map: marker order %g must be finite and > 0", marker_order);
    if (nm < 2) return reb__error(REB_EINVAL, "map: %zu markers: an order map needs at least 2", nm);
    size_t spc; /* angle samples per marker cycle */
    if (c->samples_per_rev == 0) {
        spc = reb_order_auto_spc(t_s, nm, c->fs_hz);
        if (spc == 0) return reb__error(REB_EINVAL, "map: markers do not increase");
    } else {
        if (c->samples_per_rev < 4) return reb__error(REB_EINVAL, "map: %zu samples per revolution (at least 4)",
                                                      c->samples_per_rev);
        spc = (size_t)lround((double)c->samples_per_rev / marker_order);
        if (spc < 2) spc = 2;
    }
    m->spr = (double)spc * marker_order;
    c->samples_per_rev = (size_t)lround(m->spr);
    reb_resample_config rc0 = reb_resample_config_default(c->fs_hz, marker_order);
    rc0.samples_per_cycle = spc;
    rc0.map = REB_MAP_CUBIC;
    rc0.interp = REB_ORDER_CSPLINE;
    if ((rc = reb_resampler_create(&m->rs, &rc0, c->n, t_s, nm)) != REB_OK) return reb__error_context(rc, "map: ");
    m->n_angle = reb_resampler_len(m->rs);
    m->angle = reb__malloc_array(m->n_angle, sizeof *m->angle);
    double *t_out = reb__malloc_array(m->n_angle, sizeof *t_out);
    double *zero = reb__calloc_array(c->n, sizeof *zero);
    if (!m->angle || !t_out || !zero) {
        free(t_out);
        free(zero);
        return reb__error(REB_ENOMEM, "out of memory (order map of %zu angle samples)", m->n_angle);
    }
    /* the times of the angle samples (the signal itself is not needed for them) */
    rc = reb_resampler_execute(m->rs, zero, m->angle, t_out, NULL);
    free(zero);
    if (rc == REB_OK) {
        double mean_hz = (double)(nm - 1) / marker_order / (t_s[nm - 1] - t_s[0]);
        if (c->order_max == 0.0) c->order_max = (c->envelope && c->lp_hz > 0.0) ? c->lp_hz / mean_hz : 0.5 * m->spr;
        if (!(c->order_max > 0.0)) rc = reb__error(REB_EINVAL, "map: top order %g must be > 0", c->order_max);
    }
    const size_t win = (size_t)lround(c->window_rev * m->spr);
    if (rc == REB_OK && win > m->n_angle)
        rc = reb__error(REB_EINVAL, "map: a frame of %g revolutions is longer than the %g revolutions between the "
                        "first and last marker", c->window_rev, (double)m->n_angle / m->spr);
    if (rc == REB_OK) rc = make_frames(m, m->spr, m->n_angle, win, c->order_max);
    if (rc == REB_OK) {
        const size_t hop = reb_stft_config_of(m->stft)->hop;
        for (size_t j = 0; j < m->frames; j++) {
            const size_t a = j * hop, b = a + win - 1;
            m->t_frame[j] = 0.5 * (t_out[a + win / 2] + t_out[a + (win - 1) / 2]);
            m->rpm_frame[j] = 60.0 * ((double)(win - 1) / m->spr) / (t_out[b] - t_out[a]);
        }
    }
    free(t_out);
    return rc;
}

static int finish(reb_map **out, reb_map *m, int rc)
{
    if (rc != REB_OK) {
        reb_map_destroy(m);
        return rc;
    }
    *out = m;
    return REB_OK;
}

int reb_map_create(reb_map **out, const reb_map_config *cfg, const double *speed_hz)
{
    assert(out && cfg);
    *out = NULL;
    int rc = check_common(cfg);
    if (rc != REB_OK) return rc;
    if (cfg->domain == REB_MAP_ORDER) {
        if (!speed_hz) return reb__error(REB_EINVAL, "map: an order map needs the shaft speed (or markers)");
        if ((rc = check_speed(speed_hz, cfg->n)) != REB_OK) return rc;
        reb_recon_config rcfg = reb_recon_config_default(cfg->fs_hz, 1.0);
        size_t nm = 0;
        rc = reb_markers_reconstruct(&rcfg, speed_hz, cfg->n, NULL, NULL, 0, &nm);
        if (rc != REB_OK && rc != REB_ERANGE)
            return rc == REB_ENODATA ? reb__error(REB_EINVAL, "map: the shaft makes less than one revolution") : rc;
        double *t = reb__malloc_array(nm, sizeof *t);
        if (!t) return REB_ENOMEM;
        rc = reb_markers_reconstruct(&rcfg, speed_hz, cfg->n, NULL, t, nm, &nm);
        if (rc == REB_OK) rc = reb_map_create_markers(out, cfg, t, nm, 1.0);
        free(t);
        return rc;
    }
    reb_map *m = reb__calloc_array(1, sizeof *m);
    if (!m) return REB_ENOMEM;
    m->cfg = *cfg;
    rc = make_envelope(m);
    if (rc == REB_OK) rc = create_frequency(m, speed_hz);
    return finish(out, m, rc);
}

int reb_map_create_markers(reb_map **out, const reb_map_config *cfg, const double *t_s, size_t nm,
                           double marker_order)
{
    assert(out && cfg && (t_s || nm == 0));
    *out = NULL;
    int rc = check_common(cfg);
    if (rc != REB_OK) return rc;
    if (cfg->domain != REB_MAP_ORDER) return reb__error(REB_EINVAL, "map: markers are for order maps");
    reb_map *m = reb__calloc_array(1, sizeof *m);
    if (!m) return REB_ENOMEM;
    m->cfg = *cfg;
    rc = make_envelope(m);
    if (rc == REB_OK) rc = create_order(m, t_s, nm, marker_order);
    return finish(out, m, rc);
}

/* cfg.cancel: REB_ECANCELED (message set) when it asks to stop, else REB_OK */
static int reb__map_cancelled(const reb_map *m, const char *before)
{
    if (!m->cfg.cancel || !m->cfg.cancel(m->cfg.cancel_user)) return REB_OK;
    return reb__error(REB_ECANCELED, "map: cancelled before %s (the cancel callback asked to stop)", before);
}

int reb_map_execute(reb_map *m, const double *x)
{
    assert(m && x);
    int rc;
    const double *src = x;
    if (m->env) {
        if ((rc = reb__map_cancelled(m, "the envelope")) || (rc = reb_envelope_execute(m->env, x, m->work)) != REB_OK)
            return rc;
        src = m->work;
    }
    if (m->rs) {
        if ((rc = reb__map_cancelled(m, "the angular resampling")) ||
            (rc = reb_resampler_execute(m->rs, src, m->angle, NULL, NULL)) != REB_OK)
            return rc;
        src = m->angle;
    }
    if ((rc = reb__map_cancelled(m, "the frames"))) return rc;
    return reb_stft_execute(m->stft, src, m->data);
}

size_t reb_map_frames(const reb_map *m) { return m->frames; }
size_t reb_map_bins(const reb_map *m) { return m->bins; }
double reb_map_bin0(const reb_map *m) { return m->bin0; }
double reb_map_bin_step(const reb_map *m) { return m->step; }
const double *reb_map_data(const reb_map *m) { return m->data; }
const double *reb_map_frame_time_s(const reb_map *m) { return m->t_frame; }
const double *reb_map_frame_rpm(const reb_map *m) { return m->rpm_frame; }
double reb_map_enbw(const reb_map *m) { return m->enbw; }
size_t reb_map_samples_per_rev(const reb_map *m) { return m->rs ? m->cfg.samples_per_rev : 0; }
const reb_map_config *reb_map_config_of(const reb_map *m) { return &m->cfg; }

int reb_map_rpm_bins(const reb_map *m, double rpm_lo, double rpm_step, size_t n_rpm, double *out, size_t *count)
{
    assert(m && out);
    if (!(isfinite(rpm_lo) && isfinite(rpm_step) && rpm_step > 0.0) || n_rpm == 0)
        return reb__error(REB_EINVAL, "map rpm grid: start %g rpm, step %g rpm, %zu bins", rpm_lo, rpm_step, n_rpm);
    if (m->frames && isnan(m->rpm_frame[0])) return reb__error(REB_EINVAL, "map rpm grid: the map has no shaft speed");
    const size_t nb = m->bins;
    memset(out, 0, n_rpm * nb * sizeof *out);
    for (size_t r = 0; r < n_rpm; r++) {
        size_t k = 0;
        double *row = out + r * nb;
        for (size_t j = 0; j < m->frames; j++) {
            const double u = (m->rpm_frame[j] - rpm_lo) / rpm_step;
            if (!(u >= (double)r - 0.5 && u < (double)r + 0.5)) continue;
            const double *v = m->data + j * nb;
            for (size_t b = 0; b < nb; b++) row[b] += v[b] * v[b];
            k++;
        }
        for (size_t b = 0; b < nb; b++) row[b] = k ? sqrt(row[b] / (double)k) : NAN;
        if (count) count[r] = k;
    }
    return REB_OK;
}

int reb_map_track(const reb_map *m, double order, size_t half_width, double *amp)
{
    assert(m && amp);
    if (!(isfinite(order) && order > 0.0)) return reb__error(REB_EINVAL, "order track: order %g must be > 0", order);
    const int freq = m->cfg.domain == REB_MAP_FREQUENCY;
    if (freq && m->frames && isnan(m->rpm_frame[0]))
        return reb__error(REB_EINVAL, "order track: a frequency map needs the shaft speed");
    if (half_width == 0) {
        const size_t lobe = m->cfg.window == REB_WINDOW_NONE ? 1 : m->cfg.window == REB_WINDOW_HANN ? 2 : 5;
        half_width = (lobe + 1) * m->cfg.zero_pad;
    }
    const double norm = m->enbw * (double)m->cfg.zero_pad;
    for (size_t j = 0; j < m->frames; j++) {
        const double pos = freq ? order * m->rpm_frame[j] / 60.0 : order;
        const double u = (pos - m->bin0) / m->step;
        if (!(u >= -0.5 && u <= (double)m->bins - 0.5)) {
            amp[j] = NAN;
            continue;
        }
        const size_t c = (size_t)lround(u), a = c > half_width ? c - half_width : 0;
        const size_t b = c + half_width < m->bins ? c + half_width : m->bins - 1;
        const double *v = m->data + j * m->bins;
        double s = 0.0;
        for (size_t k = a; k <= b; k++) s += v[k] * v[k];
        amp[j] = sqrt(s / norm);
    }
    return REB_OK;
}

void reb_map_destroy(reb_map *m)
{
    if (!m) return;
    reb_envelope_destroy(m->env);
    reb_resampler_destroy(m->rs);
    reb_stft_destroy(m->stft);
    free(m->work);
    free(m->angle);
    free(m->data);
    free(m->t_frame);
    free(m->rpm_frame);
    free(m);
}
