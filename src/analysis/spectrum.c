/* One-sided amplitude spectra and Welch averages (Sec. 3.1: the full-resolution spectrum of the
 * whole signal and of the trimmed base pulse). Scaling: see include/rebsim/spectrum.h.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/spectrum.h"

#include <assert.h>
#include <fftw3.h>
#include <gsl/gsl_statistics_double.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"
#include "core/fftw_lock.h"
#include "core/parallel.h"
#include "rebsim/error.h"

struct reb_spectrum {
    size_t n;
    double fs_hz;
    double sum_w;   /* coherent sum of the window: the amplitude correction */
    double *w;      /* [n] window, NULL for none */
    double *in;     /* [n] fftw_malloc'ed */
    fftw_complex *out; /* [n/2+1] */
    fftw_plan plan;
};

struct reb_welch {
    reb_welch_config cfg;
    double sum_w2;  /* sum of w^2: the PSD normalisation */
    reb_spectrum *seg; /* one segment transform, window inside */
    double *amp;    /* [segment/2+1] scratch */
    double *conv;   /* [segment] a float32 segment as doubles */
};

int reb__check_finite(const double *x, size_t n, const char *what) { return reb__check_finite_range(x, 0, n, what); }

int reb__check_finite_range(const double *x, size_t j0, size_t j1, const char *what)
{
    for (size_t i = j0; i < j1; i++) {
        if (!isfinite(x[i]))
            return reb__error(REB_EINVAL, "%s sample %zu is %s", what, i,
                              isnan(x[i]) ? "NaN" : "infinite");
    }
    return REB_OK;
}

int reb__check_increasing(const double *t, size_t n, const char *what)
{
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(t[i])) return reb__error(REB_EINVAL, "%s %zu is not finite", what, i);
        if (i > 0 && !(t[i] > t[i - 1]))
            return reb__error(REB_EINVAL, "%s %zu (%.9g) does not increase (previous %.9g)", what,
                              i, t[i], t[i - 1]);
    }
    return REB_OK;
}

double reb__median(const double *x, size_t n, double *tmp)
{
    assert(n >= 1);
    memcpy(tmp, x, n * sizeof *tmp);
    /* GSL's quickselect (tmp reordered): the value of a full sort's middle, in O(n) */
    return gsl_stats_median(tmp, 1, n);
}

size_t reb_spectrum_len(size_t n) { return n == 0 ? 0 : n / 2 + 1; }

void reb__onesided_amp(fftw_complex *X, size_t n, double sum_w, double *amp, double *re,
                       double *im)
{
    size_t nb = reb_spectrum_len(n);
    for (size_t k = 0; k < nb; k++) {
        /* DC and (even n) Nyquist have no mirror bin: not doubled. */
        int single = (k == 0) || (n % 2 == 0 && k == n / 2);
        double c = (single ? 1.0 : 2.0) / sum_w;
        double r = c * X[k][0], i = c * X[k][1];
        amp[k] = hypot(r, i);
        if (re) re[k] = r;
        if (im) im[k] = i;
    }
}

double reb__window_value(reb_window kind, size_t i, size_t n)
{
    /* DFT-even (periodic) windows: their coherent gain sum(w)/n is exact for a bin-centred sine. */
    static const double ft[5] = {0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368};
    double ph = 2.0 * REB__PI * (double)i / (double)n;
    if (kind == REB_WINDOW_HANN) return 0.5 - 0.5 * cos(ph);
    if (kind == REB_WINDOW_FLATTOP)
        return ft[0] - ft[1] * cos(ph) + ft[2] * cos(2.0 * ph) - ft[3] * cos(3.0 * ph) + ft[4] * cos(4.0 * ph);
    return 1.0;
}

typedef struct {
    reb_window kind;
    double *buf, *part;
    size_t n;
} reb__winjob;

static int reb__window_block(void *ctx, size_t b, unsigned worker)
{
    (void)worker;
    const reb__winjob *J = ctx;
    const size_t j0 = b * REB__FBLK, j1 = j0 + REB__FBLK < J->n ? j0 + REB__FBLK : J->n;
    double s = 0.0;
    for (size_t i = j0; i < j1; i++) {
        double w = reb__window_value(J->kind, i, J->n);
        J->buf[i] *= w;
        s += w;
    }
    J->part[b] = s;
    return REB_OK;
}

double reb__window_apply(reb_window kind, double *buf, size_t n, double *part, unsigned threads)
{
    if (kind == REB_WINDOW_NONE) return (double)n;
    reb__winjob J = {kind, buf, part, n};
    const size_t nb = (n + REB__FBLK - 1) / REB__FBLK;
    (void)reb__par_for(threads, nb, reb__window_block, &J);
    double s = 0.0;
    for (size_t b = 0; b < nb; b++) s += part[b];
    return s;
}

double reb_window_fill(reb_window kind, double *w, size_t n)
{
    double sum = 0.0;
    for (size_t i = 0; i < n; i++) {
        w[i] = reb__window_value(kind, i, n);
        sum += w[i];
    }
    return sum;
}

reb_spectrum_config reb_spectrum_config_default(size_t n, double fs_hz)
{
    reb_spectrum_config c = {n, fs_hz, REB_WINDOW_NONE};
    return c;
}

int reb_spectrum_create(reb_spectrum **out, const reb_spectrum_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    if (cfg->n == 0 || cfg->n > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "spectrum length %zu is outside 1..%d", cfg->n, INT_MAX);
    if (!isfinite(cfg->fs_hz) || cfg->fs_hz <= 0.0)
        return reb__error(REB_EINVAL, "spectrum sample rate %g Hz must be finite and > 0", cfg->fs_hz);
    if (cfg->window != REB_WINDOW_NONE && cfg->window != REB_WINDOW_HANN &&
        cfg->window != REB_WINDOW_FLATTOP)
        return reb__error(REB_EINVAL, "unknown window kind %d", (int)cfg->window);

    reb_spectrum *s = calloc(1, sizeof *s);
    if (!s) return reb__error(REB_ENOMEM, "out of memory (spectrum object)");
    s->n = cfg->n;
    s->fs_hz = cfg->fs_hz;
    s->sum_w = (double)cfg->n;
    if (cfg->window != REB_WINDOW_NONE) {
        s->w = reb__malloc_array(cfg->n, sizeof *s->w);
        if (!s->w) goto fail_mem;
        s->sum_w = reb_window_fill(cfg->window, s->w, cfg->n);
    }
    s->in = fftw_malloc(cfg->n * sizeof *s->in);
    s->out = fftw_malloc(reb_spectrum_len(cfg->n) * sizeof *s->out);
    if (!s->in || !s->out) goto fail_mem;

    reb__fftw_lock();
    s->plan = fftw_plan_dft_r2c_1d((int)cfg->n, s->in, s->out, FFTW_ESTIMATE);
    reb__fftw_unlock();
    if (!s->plan) {
        reb_spectrum_destroy(s);
        return reb__error(REB_EINTERNAL, "FFTW could not plan a real transform of %zu samples", cfg->n);
    }
    *out = s;
    return REB_OK;

fail_mem:
    reb_spectrum_destroy(s);
    return reb__error(REB_ENOMEM, "out of memory (spectrum of %zu samples)", cfg->n);
}

void reb_spectrum_destroy(reb_spectrum *s)
{
    if (!s) return;
    if (s->plan) {
        reb__fftw_lock();
        fftw_destroy_plan(s->plan);
        reb__fftw_unlock();
    }
    fftw_free(s->out);
    fftw_free(s->in);
    free(s->w);
    free(s);
}

size_t reb_spectrum_n(const reb_spectrum *s) { return s->n; }
double reb_spectrum_df_hz(const reb_spectrum *s) { return s->fs_hz / (double)s->n; }

/* Transform x (windowed) into s->out; unscaled. */
static int reb__spectrum_transform(reb_spectrum *s, const double *x)
{
    int rc = reb__check_finite(x, s->n, "spectrum input");
    if (rc) return rc;
    if (s->w) {
        for (size_t i = 0; i < s->n; i++) s->in[i] = x[i] * s->w[i];
    } else {
        memcpy(s->in, x, s->n * sizeof *x);
    }
    fftw_execute(s->plan);
    return REB_OK;
}

int reb_spectrum_execute_complex(reb_spectrum *s, const double *x, double *amp, double *re,
                                 double *im)
{
    assert(s && x && amp);
    int rc = reb__spectrum_transform(s, x);
    if (rc) return rc;
    reb__onesided_amp(s->out, s->n, s->sum_w, amp, re, im);
    return REB_OK;
}

int reb_spectrum_execute(reb_spectrum *s, const double *x, double *amp)
{
    return reb_spectrum_execute_complex(s, x, amp, NULL, NULL);
}

int reb_spectrum_amplitude(const double *x, size_t n, reb_window window, double *amp)
{
    reb_spectrum_config cfg = reb_spectrum_config_default(n, 1.0);
    cfg.window = window;
    reb_spectrum *s = NULL;
    int rc = reb_spectrum_create(&s, &cfg);
    if (rc) return rc;
    rc = reb_spectrum_execute(s, x, amp);
    reb_spectrum_destroy(s);
    return rc;
}

/* ---- Welch ---- */

reb_welch_config reb_welch_config_default(size_t segment, double fs_hz)
{
    reb_welch_config c = {fs_hz, segment, segment / 2, REB_WINDOW_HANN, REB_WELCH_AMPLITUDE};
    return c;
}

int reb_welch_create(reb_welch **out, const reb_welch_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    if (cfg->overlap >= cfg->segment && cfg->segment > 0)
        return reb__error(REB_EINVAL, "Welch overlap %zu must be smaller than the segment %zu",
                          cfg->overlap, cfg->segment);
    if (cfg->scale != REB_WELCH_AMPLITUDE && cfg->scale != REB_WELCH_PSD)
        return reb__error(REB_EINVAL, "unknown Welch scale %d", (int)cfg->scale);
    reb_welch *w = calloc(1, sizeof *w);
    if (!w) return reb__error(REB_ENOMEM, "out of memory (Welch object)");
    w->cfg = *cfg;
    reb_spectrum_config sc = {cfg->segment, cfg->fs_hz, cfg->window};
    int rc = reb_spectrum_create(&w->seg, &sc);
    if (rc) {
        reb__error_context(rc, "Welch segment: ");
        goto fail;
    }
    w->amp = reb__malloc_array(reb_spectrum_len(cfg->segment), sizeof *w->amp);
    w->conv = reb__malloc_array(cfg->segment, sizeof *w->conv);
    if (!w->amp || !w->conv) {
        rc = REB_ENOMEM;
        goto fail;
    }
    w->sum_w2 = 0.0;
    for (size_t i = 0; i < cfg->segment; i++) {
        double wi = w->seg->w ? w->seg->w[i] : 1.0;
        w->sum_w2 += wi * wi;
    }
    *out = w;
    return REB_OK;
fail:
    reb_welch_destroy(w);
    return rc;
}

void reb_welch_destroy(reb_welch *w)
{
    if (!w) return;
    free(w->amp);
    free(w->conv);
    reb_spectrum_destroy(w->seg);
    free(w);
}

int reb__welch_samples(reb_welch *w, const reb__samples *src, size_t n, double *out, size_t *n_segments)
{
    assert(w && src && out);
    size_t seg = w->cfg.segment, hop = seg - w->cfg.overlap, nb = reb_spectrum_len(seg);
    if (n < seg)
        return reb__error(REB_EINVAL, "Welch: record of %zu samples is shorter than one segment (%zu)",
                          n, seg);
    int rc = src->x ? reb__check_finite(src->x, n, "Welch input") : REB_OK;
    if (rc) return rc;
    size_t m = 0;
    for (size_t k = 0; k < nb; k++) out[k] = 0.0;
    for (size_t start = 0; start + seg <= n; start += hop, m++) {
        const double *x = src->x ? src->x + start : w->conv;
        if (!src->x)
            for (size_t i = 0; i < seg; i++) w->conv[i] = (double)src->xf[start + i];
        rc = reb_spectrum_execute(w->seg, x, w->amp);
        if (rc) return rc;
        for (size_t k = 0; k < nb; k++) out[k] += w->amp[k] * w->amp[k];
    }
    /* amp = c |X| / sum w; PSD = c' |X|^2 / (fs sum w^2) with c' = c (c^2 / c for c = 2, 1). */
    double psd_f = w->seg->sum_w * w->seg->sum_w / (w->cfg.fs_hz * w->sum_w2);
    for (size_t k = 0; k < nb; k++) {
        double p = out[k] / (double)m;
        if (w->cfg.scale == REB_WELCH_AMPLITUDE) {
            out[k] = sqrt(p);
        } else {
            int single = (k == 0) || (seg % 2 == 0 && k == seg / 2);
            out[k] = p * psd_f * (single ? 1.0 : 0.5);
        }
    }
    if (n_segments) *n_segments = m;
    return REB_OK;
}

int reb_welch_execute(reb_welch *w, const double *x, size_t n, double *out, size_t *n_segments)
{
    assert(x);
    reb__samples src = {x, NULL};
    return reb__welch_samples(w, &src, n, out, n_segments);
}
