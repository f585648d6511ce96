/* Short-time Fourier transform with the one-sided scaling of spectrum.h (include/rebsim/stft.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/stft.h"

#include <assert.h>
#include <fftw3.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"
#include "core/fftw_lock.h"
#include "rebsim/error.h"

struct reb_stft {
    reb_stft_config cfg;
    size_t n_frames, k_lo, k_hi;
    double sum_w, sum_w2;
    double *w;          /* [window_len] */
    double *in;         /* [nfft] fftw_malloc'ed; the zero tail stays zero */
    fftw_complex *out;  /* [nfft/2+1] */
    fftw_plan plan;
};

reb_stft_config reb_stft_config_default(double fs_hz, size_t n, size_t window_len)
{
    reb_stft_config c;
    c.fs_hz = fs_hz;
    c.n = n;
    c.window_len = window_len;
    c.hop = window_len / 4 > 0 ? window_len / 4 : 1;
    c.nfft = window_len;
    c.window = REB_WINDOW_HANN;
    c.scale = REB_STFT_AMPLITUDE;
    c.f_lo_hz = 0.0;
    c.f_hi_hz = 0.5 * fs_hz;
    return c;
}

int reb_stft_create(reb_stft **out, const reb_stft_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    reb_stft_config c = *cfg;
    if (c.nfft == 0) c.nfft = c.window_len;
    if (!(isfinite(c.fs_hz) && c.fs_hz > 0.0))
        return reb__error(REB_EINVAL, "STFT sample rate %g Hz must be finite and > 0", c.fs_hz);
    if (c.window_len < 2 || c.window_len > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "STFT window of %zu samples is outside 2..%d", c.window_len, INT_MAX);
    if (c.n < c.window_len)
        return reb__error(REB_EINVAL, "STFT record of %zu samples is shorter than its window (%zu samples)", c.n,
                          c.window_len);
    if (c.hop < 1) return reb__error(REB_EINVAL, "STFT hop must be at least 1 sample");
    if (c.nfft < c.window_len || c.nfft > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "STFT transform length %zu is outside %zu (the window) .. %d", c.nfft,
                          c.window_len, INT_MAX);
    if (c.window != REB_WINDOW_NONE && c.window != REB_WINDOW_HANN && c.window != REB_WINDOW_FLATTOP)
        return reb__error(REB_EINVAL, "unknown STFT window kind %d", (int)c.window);
    if (c.scale != REB_STFT_AMPLITUDE && c.scale != REB_STFT_PSD)
        return reb__error(REB_EINVAL, "unknown STFT scale %d", (int)c.scale);
    if (isnan(c.f_lo_hz) || isnan(c.f_hi_hz) || c.f_lo_hz > c.f_hi_hz)
        return reb__error(REB_EINVAL, "STFT band %g..%g Hz is not a range", c.f_lo_hz, c.f_hi_hz);
    const double df = c.fs_hz / (double)c.nfft;
    const size_t k_max = c.nfft / 2;
    size_t k_lo = c.f_lo_hz <= 0.0 ? 0 : (size_t)ceil(c.f_lo_hz / df - 1e-9);
    size_t k_hi = c.f_hi_hz >= (double)k_max * df ? k_max : (size_t)floor(c.f_hi_hz / df + 1e-9);
    if (c.f_hi_hz < 0.0 || k_lo > k_hi || k_lo > k_max)
        return reb__error(REB_EINVAL, "STFT band %g..%g Hz holds no bin (spacing %g Hz)", c.f_lo_hz, c.f_hi_hz, df);

    reb_stft *s = reb__calloc_array(1, sizeof *s);
    if (!s) return REB_ENOMEM;
    s->cfg = c;
    s->n_frames = (c.n - c.window_len) / c.hop + 1;
    s->k_lo = k_lo;
    s->k_hi = k_hi;
    s->w = reb__malloc_array(c.window_len, sizeof *s->w);
    s->in = fftw_malloc(c.nfft * sizeof *s->in);
    s->out = fftw_malloc((k_max + 1) * sizeof *s->out);
    if (!s->w || !s->in || !s->out) {
        reb_stft_destroy(s);
        return reb__error(REB_ENOMEM, "out of memory (STFT of %zu points)", c.nfft);
    }
    s->sum_w = reb_window_fill(c.window, s->w, c.window_len);
    for (size_t i = 0; i < c.window_len; i++) s->sum_w2 += s->w[i] * s->w[i];
    memset(s->in, 0, c.nfft * sizeof *s->in);
    reb__fftw_lock();
    s->plan = fftw_plan_dft_r2c_1d((int)c.nfft, s->in, s->out, FFTW_ESTIMATE);
    reb__fftw_unlock();
    if (!s->plan) {
        reb_stft_destroy(s);
        return reb__error(REB_EINTERNAL, "FFTW could not plan an STFT of %zu points", c.nfft);
    }
    *out = s;
    return REB_OK;
}

size_t reb_stft_frames(const reb_stft *s) { return s->n_frames; }
size_t reb_stft_bins(const reb_stft *s) { return s->k_hi - s->k_lo + 1; }
size_t reb_stft_first_bin(const reb_stft *s) { return s->k_lo; }
double reb_stft_df_hz(const reb_stft *s) { return s->cfg.fs_hz / (double)s->cfg.nfft; }
double reb_stft_f0_hz(const reb_stft *s) { return (double)s->k_lo * reb_stft_df_hz(s); }
double reb_stft_dt_s(const reb_stft *s) { return (double)s->cfg.hop / s->cfg.fs_hz; }
const reb_stft_config *reb_stft_config_of(const reb_stft *s) { return &s->cfg; }

double reb_stft_time_s(const reb_stft *s, size_t j)
{
    return ((double)j * (double)s->cfg.hop + 0.5 * (double)s->cfg.window_len) / s->cfg.fs_hz;
}

double reb_stft_enbw(const reb_stft *s)
{
    return (double)s->cfg.window_len * s->sum_w2 / (s->sum_w * s->sum_w);
}

int reb_stft_execute_frames(reb_stft *s, const double *x, size_t j0, size_t n_frames, double *out)
{
    assert(s && x && (out || n_frames == 0));
    if (j0 > s->n_frames || n_frames > s->n_frames - j0)
        return reb__error(REB_EINVAL, "STFT frames %zu..%zu requested, the record has %zu", j0, j0 + n_frames,
                          s->n_frames);
    const reb_stft_config *c = &s->cfg;
    const size_t nb = reb_stft_bins(s), k_nyq = c->nfft % 2 == 0 ? c->nfft / 2 : (size_t)-1;
    const double a_scale = 1.0 / s->sum_w, p_scale = 1.0 / (c->fs_hz * s->sum_w2);
    /* every sample of the frames once (overlapping frames share them) */
    if (n_frames) {
        const size_t i0 = j0 * c->hop, i1 = (j0 + n_frames - 1) * c->hop + c->window_len;
        for (size_t i = i0; i < i1; i++)
            if (!isfinite(x[i]))
                return reb__error(REB_EINVAL, "STFT input sample %zu is %s", i, isnan(x[i]) ? "NaN" : "infinite");
    }
    for (size_t f = 0; f < n_frames; f++) {
        const double *xf = x + (j0 + f) * c->hop;
        for (size_t i = 0; i < c->window_len; i++) s->in[i] = s->w[i] * xf[i];
        fftw_execute(s->plan);
        double *row = out + f * nb;
        for (size_t b = 0; b < nb; b++) {
            const size_t k = s->k_lo + b;
            /* DC and (even nfft) Nyquist have no mirror bin: not doubled. */
            const double ck = (k == 0 || k == k_nyq) ? 1.0 : 2.0;
            const double re = s->out[k][0], im = s->out[k][1], p2 = re * re + im * im;
            /* sqrt of the sum of squares (within an ulp of hypot, much faster); hypot only where the
             * squares could overflow */
            const double mag = p2 < 1e300 ? sqrt(p2) : hypot(re, im);
            row[b] = c->scale == REB_STFT_AMPLITUDE ? ck * a_scale * mag : ck * p_scale * p2;
        }
    }
    return REB_OK;
}

int reb_stft_execute(reb_stft *s, const double *x, double *out)
{
    return reb_stft_execute_frames(s, x, 0, s->n_frames, out);
}

void reb_stft_destroy(reb_stft *s)
{
    if (!s) return;
    if (s->plan) {
        reb__fftw_lock();
        fftw_destroy_plan(s->plan);
        reb__fftw_unlock();
    }
    fftw_free(s->in);
    fftw_free(s->out);
    free(s->w);
    free(s);
}
