/* Base-pulse workshop (Sec. 2.2): hits in a continuous hammer recording, their rating and cut,
 * pre-processing (DC, exponential window, H1 deconvolution) and the resonances of a pulse.
 * The method is described in docs/pulse.md.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/pulse.h"

#include <assert.h>
#include <complex.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* complex.h before fftw3.h: fftw_complex is then the C99 double complex (FFTW manual 4.1.1). */
#include <fftw3.h>

#include "core/error_internal.h"
#include "core/fftw_lock.h"
#include "rebsim/spectrum.h"

reb_hit_config reb_hit_config_default(double fs_hz)
{
    reb_hit_config c;
    c.fs_hz = fs_hz;
    c.full_scale = 0.0;
    c.env_window_s = 0.0005;
    c.threshold_db = 20.0;
    c.jump_db = 6.0;
    c.lookback_s = 0.03;
    c.refractory_s = 0.05;
    c.flat_run = 3;
    c.decay = reb_decay_config_default();
    return c;
}

static int pos_finite(double v) { return isfinite(v) && v > 0.0; }

static int check_hit_config(const reb_hit_config *c)
{
    if (!pos_finite(c->fs_hz)) return reb__error(REB_EINVAL, "hits: fs %g Hz must be finite and > 0", c->fs_hz);
    if (!isfinite(c->full_scale) || c->full_scale < 0.0)
        return reb__error(REB_EINVAL, "hits: full scale %g must be finite and >= 0 (0 = unknown)", c->full_scale);
    if (!pos_finite(c->env_window_s) || !pos_finite(c->threshold_db) || !pos_finite(c->jump_db) ||
        !pos_finite(c->lookback_s))
        return reb__error(REB_EINVAL,
                          "hits: envelope window %g s, threshold %g dB, jump %g dB, lookback %g s must be > 0",
                          c->env_window_s, c->threshold_db, c->jump_db, c->lookback_s);
    if (!isfinite(c->refractory_s) || c->refractory_s < 0.0)
        return reb__error(REB_EINVAL, "hits: refractory time %g s must be >= 0", c->refractory_s);
    if (c->flat_run < 2) return reb__error(REB_EINVAL, "hits: flat-top run %zu must be >= 2", c->flat_run);
    return REB_OK;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Number of distinct values of x[n]; tmp[n] is scratch. */
static size_t count_distinct(const double *x, size_t n, double *tmp)
{
    if (n == 0) return 0;
    memcpy(tmp, x, n * sizeof *tmp);
    qsort(tmp, n, sizeof *tmp, cmp_double);
    size_t d = 1;
    for (size_t i = 1; i < n; i++) d += tmp[i] != tmp[i - 1];
    return d;
}

/* env[i] = RMS of y over the trailing window (i - w, i] (shorter at the start). The running sum is
 * recomputed exactly every 1024 samples so a large hit cannot leave rounding in the quiet gaps. */
static void trailing_rms(const double *y, size_t n, size_t w, double *env)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++) {
        s += y[i] * y[i];
        if (i >= w) s -= y[i - w] * y[i - w];
        if (i % 1024 == 1023) {
            s = 0.0;
            for (size_t j = i + 1 > w ? i + 1 - w : 0; j <= i; j++) s += y[j] * y[j];
        }
        const double len = (double)(i + 1 < w ? i + 1 : w);
        env[i] = sqrt(fmax(s, 0.0) / len);
    }
}

/* Noise floor: 10th percentile of the RMS of consecutive w-sample blocks (the quiet part of a hammer
 * recording is far more than 10 % of it). tmp holds at least n / w values. */
static double noise_floor(const double *y, size_t n, size_t w, double *tmp, double *max_block)
{
    size_t nb = n / w;
    *max_block = 0.0;
    for (size_t b = 0; b < nb; b++) {
        double s = 0.0;
        for (size_t i = b * w; i < (b + 1) * w; i++) s += y[i] * y[i];
        tmp[b] = sqrt(s / (double)w);
        *max_block = fmax(*max_block, tmp[b]);
    }
    qsort(tmp, nb, sizeof *tmp, cmp_double);
    return tmp[nb / 10];
}

/* Clipping rails from the sorted samples s[n]: an ADC driven over its range repeats its extreme
 * code, so the recording's largest (smallest) value piles up: it occurs at least twice and more
 * often than the next value inside. Unclipped float data has a unique maximum; a coarse integer
 * ADC may repeat it, but then the next codes repeat as often and no rail is declared. This
 * catches mild clipping (1.3x over-range clips single samples at several ringing peaks) without
 * a known full scale. Sets rail_hi/lo and their counts (0 = no pile-up). */
static void find_rails(const double *s, size_t n, reb_recording_stats *st)
{
    size_t a = 0;
    while (a < n && s[a] == s[0]) a++;
    size_t b = a;
    while (b < n && s[b] == s[a]) b++;
    st->rail_lo = s[0];
    st->rail_lo_count = a >= 2 && a < n && a > b - a ? a : 0;
    size_t c = n;
    while (c > 0 && s[c - 1] == s[n - 1]) c--;
    size_t d = c;
    while (d > 0 && s[d - 1] == s[c - 1]) d--;
    st->rail_hi = s[n - 1];
    st->rail_hi_count = n - c >= 2 && c > 0 && n - c > c - d ? n - c : 0;
}

/* Rate one hit: peak, flat tops, saturation, decay, distinct values (see reb_hit in pulse.h). */
static int rate_hit(const double *x, const double *y, const reb_hit_config *c,
                    const reb_recording_stats *st, double *tmp, reb_hit *h)
{
    const double noise_rms = st->noise_rms, range = st->range;
    double hi = -INFINITY, lo = INFINITY;
    size_t at_rail = 0;
    for (size_t i = h->onset; i < h->end; i++) {
        hi = fmax(hi, x[i]);
        lo = fmin(lo, x[i]);
        at_rail += (st->rail_hi_count > 0 && x[i] == st->rail_hi) || (st->rail_lo_count > 0 && x[i] == st->rail_lo);
    }
    h->at_rail = at_rail;
    h->peak = fmax(fabs(hi), fabs(lo));
    h->fraction = h->peak / range;
    /* Flat tops: an ADC that clips repeats its extreme code; a run of equal samples elsewhere
     * (a quiet stretch) is not clipping, so only runs at the hit's own max or min count. */
    size_t run = 1, longest = 0;
    for (size_t i = h->onset; i < h->end; i++) {
        run = (i > h->onset && x[i] == x[i - 1]) ? run + 1 : 1;
        if ((x[i] == hi || x[i] == lo) && fabs(x[i]) >= 0.5 * h->peak && run > longest) longest = run;
    }
    h->longest_flat = longest;
    h->saturated = longest >= c->flat_run || at_rail > 0 || (c->full_scale > 0.0 && h->peak >= c->full_scale);

    const size_t len = h->end - h->onset;
    const size_t w = (size_t)llround(c->decay.window_s * c->fs_hz);
    if (len < (w > 0 ? w : 1)) {
        h->decay_s = (double)len / c->fs_hz;
        h->decayed = 0;
    } else {
        int rc = reb_pulse_decay_time(y + h->onset, len, c->fs_hz, noise_rms, &c->decay, &h->decay_s,
                                      &h->decayed);
        if (rc != REB_OK) return reb__error_context(rc, "hit at %.6f s: ", h->onset_s);
    }
    size_t nd = (size_t)llround(h->decay_s * c->fs_hz);
    if (nd > len) nd = len;
    if (nd == 0) nd = 1;
    h->distinct = count_distinct(x + h->onset, nd, tmp);
    return REB_OK;
}

int reb_hits_find(const double *x, size_t n, const reb_hit_config *cfg, reb_hit **hits,
                  size_t *n_hits, reb_recording_stats *stats)
{
    assert(x && cfg && hits && n_hits);
    *hits = NULL;
    *n_hits = 0;
    int rc = check_hit_config(cfg);
    if (rc != REB_OK) return rc;
    const double fs = cfg->fs_hz;
    size_t w = (size_t)llround(cfg->env_window_s * fs);
    if (w < 1) w = 1;
    if (n < 2 * w)
        return reb__error(REB_EINVAL, "hits: recording of %zu samples is shorter than two envelope windows", n);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return reb__error(REB_EINVAL, "hits: sample %zu is not finite", i);

    double *y = reb__malloc_array(n, sizeof *y);
    double *env = reb__malloc_array(n, sizeof *env);
    double *tmp = reb__malloc_array(n, sizeof *tmp);
    size_t *dq = reb__malloc_array(n, sizeof *dq);
    reb_hit *list = NULL;
    size_t count = 0, cap = 0;
    if (!y || !env || !tmp || !dq) {
        rc = REB_ENOMEM;
        goto out;
    }
    /* The median is the DC offset of a recording that is mostly quiet (hits are short). */
    memcpy(tmp, x, n * sizeof *tmp);
    qsort(tmp, n, sizeof *tmp, cmp_double);
    const double dc = n % 2 ? tmp[n / 2] : 0.5 * (tmp[n / 2 - 1] + tmp[n / 2]);
    reb_recording_stats rs;
    memset(&rs, 0, sizeof rs);
    find_rails(tmp, n, &rs);
    /* A rail is an extreme of the hits, far from the quiet level: a recording whose silence is
     * digital zero and whose hits all go one way would otherwise pile up at the silence. */
    const double dev = fmax(rs.rail_hi - dc, dc - rs.rail_lo);
    if (rs.rail_hi - dc < 0.5 * dev) rs.rail_hi_count = 0;
    if (dc - rs.rail_lo < 0.5 * dev) rs.rail_lo_count = 0;
    double xmax = 0.0;
    for (size_t i = 0; i < n; i++) {
        y[i] = x[i] - dc;
        xmax = fmax(xmax, fabs(x[i]));
    }
    double max_block;
    double floor = noise_floor(y, n, w, tmp, &max_block);
    if (max_block <= 0.0) {
        rc = reb__error(REB_ENODATA, "no hit found: the recording is constant");
        goto out;
    }
    /* A noiseless (synthetic) recording has a zero floor: keep the threshold 120 dB under the top. */
    floor = fmax(floor, 1e-6 * max_block);
    const double range = cfg->full_scale > 0.0 ? cfg->full_scale : xmax;
    rs.dc = dc;
    rs.noise_rms = floor;
    rs.range = range;
    trailing_rms(y, n, w, env);

    /* Onset: env above the absolute threshold and jumping above the largest envelope of the last
     * lookback_s (lagged by 2 windows so the rise itself is not its own reference): the ringing
     * of the previous hit only decays (or beats below its earlier maxima), a new hit jumps. */
    const double thr_abs = floor * pow(10.0, cfg->threshold_db / 20.0);
    const double jump = pow(10.0, cfg->jump_db / 20.0);
    const size_t lag = 2 * w;
    const size_t look = (size_t)llround(cfg->lookback_s * fs);
    const size_t refractory = (size_t)llround(cfg->refractory_s * fs);
    /* A hit needs a history to jump out of: the first onset is possible once one full envelope
     * window lies `lag` behind. A recording that starts inside a hit (or its ringing) thus has
     * that hit's full-window envelope as its first reference and reports no hit at t ~ 0; the
     * partial windows before it (RMS of 1, 2, ... samples, possibly at a zero crossing) are never
     * a reference. */
    const size_t first = w - 1 + lag;
    rs.starts_in_hit = n > w - 1 && env[w - 1] >= thr_abs;
    size_t head = 0, tail = 0, next_allowed = first;
    for (size_t i = 0; i < n; i++) {
        if (i >= first) { /* push env[i - lag] (a full window) into the monotonic (decreasing) deque */
            size_t k = i - lag;
            while (tail > head && env[dq[tail - 1]] <= env[k]) tail--;
            dq[tail++] = k;
        }
        while (tail > head && dq[head] + look < i) head++;
        if (i < next_allowed) continue;
        const double ref = tail > head ? env[dq[head]] : 0.0;
        const double thr = fmax(thr_abs, jump * ref);
        if (env[i] < thr) continue;
        size_t j = i + 1 - w;
        while (j < i && fabs(y[j]) < thr) j++;
        if (count == cap) {
            size_t ncap = cap ? 2 * cap : 16;
            reb_hit *nl = reb__realloc_array(list, ncap, sizeof *nl);
            if (!nl) {
                rc = REB_ENOMEM;
                goto out;
            }
            list = nl;
            cap = ncap;
        }
        memset(&list[count], 0, sizeof list[count]);
        list[count].onset = j;
        list[count].onset_s = (double)j / fs;
        count++;
        next_allowed = j + refractory > i + 1 ? j + refractory : i + 1;
    }
    if (count == 0) {
        rc = reb__error(REB_ENODATA, "no hit found: nothing rises %g dB above the noise floor %.3g (threshold_db)",
                        cfg->threshold_db, floor);
        goto out;
    }
    for (size_t k = 0; k < count; k++) {
        list[k].end = k + 1 < count ? list[k + 1].onset : n;
        rc = rate_hit(x, y, cfg, &rs, tmp, &list[k]);
        if (rc != REB_OK) goto out;
    }
    if (stats) *stats = rs;
    *hits = list;
    *n_hits = count;
    list = NULL;
    rc = REB_OK;
out:
    free(list);
    free(dq);
    free(tmp);
    free(env);
    free(y);
    return rc;
}

int reb_hits_choose(const reb_hit *hits, size_t n_hits, size_t *chosen)
{
    assert(chosen && (hits || n_hits == 0));
    if (n_hits == 0) return reb__error(REB_ENODATA, "no hit found");
    size_t best = n_hits;
    for (size_t k = 0; k < n_hits; k++)
        if (!hits[k].saturated && (best == n_hits || hits[k].fraction > hits[best].fraction)) best = k;
    if (best == n_hits)
        return reb__error(REB_ENODATA, "every hit is saturated (%zu of %zu): hit softer or raise the range",
                          n_hits, n_hits);
    *chosen = best;
    return REB_OK;
}

int reb_pulse_cut(const double *x, size_t n, double fs_hz, const reb_hit *h, double dc,
                  double pre_trigger_s, double length_s, double **out, size_t *n_out)
{
    assert(x && h && out && n_out);
    *out = NULL;
    *n_out = 0;
    if (!pos_finite(fs_hz)) return reb__error(REB_EINVAL, "cut: fs %g Hz must be > 0", fs_hz);
    if (!isfinite(pre_trigger_s) || pre_trigger_s < 0.0 || !isfinite(length_s) || length_s < 0.0)
        return reb__error(REB_EINVAL, "cut: pre-trigger %g s and length %g s must be finite and >= 0",
                          pre_trigger_s, length_s);
    if (!isfinite(dc)) return reb__error(REB_EINVAL, "cut: DC offset is not finite");
    if (h->onset >= n || h->end > n || h->end <= h->onset)
        return reb__error(REB_EINVAL, "cut: hit at sample %zu lies outside the recording of %zu", h->onset, n);
    size_t pre = (size_t)llround(pre_trigger_s * fs_hz);
    size_t start = pre > h->onset ? 0 : h->onset - pre;
    size_t len;
    if (length_s > 0.0) {
        len = (size_t)llround(length_s * fs_hz);
        if (len == 0) len = 1;
        if (start + len > n)
            return reb__error(REB_ERANGE,
                              "length_s: the recording holds %.6g s from the pulse start at %.6g s, shorter than "
                              "the requested %.6g s",
                              (double)(n - start) / fs_hz, (double)start / fs_hz, length_s);
        if (start + len > h->end)
            return reb__error(REB_ERANGE, "length_s: a pulse of %.6g s from %.6g s runs into the next hit at %.6g s",
                              length_s, (double)start / fs_hz, (double)h->end / fs_hz);
    } else {
        size_t stop = h->onset + (size_t)llround(h->decay_s * fs_hz);
        if (stop > h->end) stop = h->end;
        len = stop - start;
        if (len == 0) len = 1;
    }
    double *p = reb__malloc_array(len, sizeof *p);
    if (!p) return REB_ENOMEM;
    for (size_t i = 0; i < len; i++) p[i] = x[start + i] - dc;
    *out = p;
    *n_out = len;
    return REB_OK;
}

/* ---------------------------------------------------------------------------------------------- */

double reb_pulse_remove_dc(double *x, size_t n, size_t n_ref)
{
    assert(x || n == 0);
    if (n == 0) return 0.0;
    if (n_ref == 0 || n_ref > n) n_ref = n;
    double s = 0.0;
    for (size_t i = 0; i < n_ref; i++) s += x[i];
    const double m = s / (double)n_ref;
    for (size_t i = 0; i < n; i++) x[i] -= m;
    return m;
}

int reb_pulse_exp_window(double *x, size_t n, size_t from, double end_level)
{
    assert(x);
    if (!(end_level > 0.0 && end_level <= 1.0))
        return reb__error(REB_EINVAL, "exponential window: end level %g must lie in (0, 1]", end_level);
    if (from >= n) return reb__error(REB_EINVAL, "exponential window: start %zu beyond %zu samples", from, n);
    if (n - from < 2) return REB_OK;
    const double k = log(end_level) / (double)(n - 1 - from);
    for (size_t i = from; i < n; i++) x[i] *= exp(k * (double)(i - from));
    return REB_OK;
}

int reb_pulse_h1(const double *force, const double *resp, size_t n, size_t n_hits, double *h,
                 double *coherence)
{
    assert(force && resp && h);
    if (n < 2 || n > INT_MAX) return reb__error(REB_EINVAL, "H1: segment length %zu outside 2 .. INT_MAX", n);
    if (n_hits == 0) return reb__error(REB_EINVAL, "H1: no hit to average");
    for (size_t i = 0; i < n * n_hits; i++)
        if (!isfinite(force[i]) || !isfinite(resp[i]))
            return reb__error(REB_EINVAL, "H1: hit %zu sample %zu is not finite", i / n, i % n);
    const size_t nb = n / 2 + 1;
    int rc = REB_OK;
    double *in = fftw_malloc(n * sizeof *in);
    fftw_complex *spec = fftw_malloc(nb * sizeof *spec);
    double *sff = reb__calloc_array(nb, sizeof *sff);
    double *sxx = reb__calloc_array(nb, sizeof *sxx);
    double complex *sfx = reb__calloc_array(nb, sizeof *sfx);
    double complex *fk = reb__malloc_array(nb, sizeof *fk);
    fftw_plan fwd = NULL, inv = NULL;
    if (!in || !spec || !sff || !sxx || !sfx || !fk) {
        rc = reb__error(REB_ENOMEM, "H1: out of memory for %zu-sample segments", n);
        goto out;
    }
    reb__fftw_lock();
    fwd = fftw_plan_dft_r2c_1d((int)n, in, spec, FFTW_ESTIMATE);
    inv = fftw_plan_dft_c2r_1d((int)n, spec, in, FFTW_ESTIMATE);
    reb__fftw_unlock();
    if (!fwd || !inv) {
        rc = reb__error(REB_EINTERNAL, "H1: FFTW could not plan a %zu-point transform", n);
        goto out;
    }
    /* Averaging over hits (Sec. 2.2): the cross spectrum keeps what is coherent with the force,
     * noise in the response averages out of S_fx. */
    for (size_t k = 0; k < n_hits; k++) {
        memcpy(in, force + k * n, n * sizeof *in);
        fftw_execute(fwd);
        for (size_t b = 0; b < nb; b++) {
            fk[b] = spec[b];
            sff[b] += creal(fk[b] * conj(fk[b]));
        }
        memcpy(in, resp + k * n, n * sizeof *in);
        fftw_execute(fwd);
        for (size_t b = 0; b < nb; b++) {
            const double complex xk = spec[b];
            sfx[b] += conj(fk[b]) * xk;
            sxx[b] += creal(xk * conj(xk));
        }
    }
    double smax = 0.0;
    for (size_t b = 0; b < nb; b++) smax = fmax(smax, sff[b]);
    if (smax <= 0.0) {
        rc = reb__error(REB_ENODATA, "H1: the force is zero in every hit");
        goto out;
    }
    for (size_t b = 0; b < nb; b++) {
        /* Above the hammer's bandwidth S_ff is rounding noise: no estimate there. */
        const double complex H = sff[b] >= 1e-8 * smax ? sfx[b] / sff[b] : 0.0;
        spec[b] = H;
        if (coherence) {
            const double d = sff[b] * sxx[b];
            coherence[b] = d > 0.0 ? creal(sfx[b] * conj(sfx[b])) / d : 0.0;
        }
    }
    fftw_execute(inv); /* unnormalised: divide by n */
    for (size_t i = 0; i < n; i++) h[i] = in[i] / (double)n;
out:
    reb__fftw_lock();
    if (fwd) fftw_destroy_plan(fwd);
    if (inv) fftw_destroy_plan(inv);
    reb__fftw_unlock();
    free(fk);
    free(sfx);
    free(sxx);
    free(sff);
    fftw_free(spec);
    fftw_free(in);
    return rc;
}

/* ---------------------------------------------------------------------------------------------- */

int reb_pulse_resonances(const double *x, size_t n, double fs_hz, double half_width_hz,
                         double floor_db, reb_resonance *out, size_t max_peaks, size_t *n_found)
{
    assert(x && n_found && (out || max_peaks == 0));
    *n_found = 0;
    if (n < 8) return reb__error(REB_EINVAL, "resonances: %zu samples, need at least 8", n);
    if (!pos_finite(fs_hz) || !pos_finite(half_width_hz) || !pos_finite(floor_db))
        return reb__error(REB_EINVAL, "resonances: fs %g Hz, half width %g Hz, floor %g dB must be > 0",
                          fs_hz, half_width_hz, floor_db);
    const size_t nb = reb_spectrum_len(n);
    double *a = reb__malloc_array(nb, sizeof *a);
    if (!a) return REB_ENOMEM;
    int rc = reb_spectrum_amplitude(x, n, REB_WINDOW_NONE, a);
    if (rc != REB_OK) {
        free(a);
        return reb__error_context(rc, "resonances: ");
    }
    const double df = fs_hz / (double)n;
    const double hw = fmax(half_width_hz, 3.0 * df);
    const size_t hb = (size_t)ceil(hw / df);
    /* Below two half-widths the spectrum of a short record is the DC/leakage skirt, not a mode. */
    size_t k0 = 2 * hb;
    double top = 0.0;
    size_t found = 0;
    for (size_t k = k0; k + 1 < nb; k++) {
        size_t lo = k > hb ? k - hb : 0, hi = k + hb < nb ? k + hb : nb - 1, j;
        for (j = lo; j <= hi; j++)
            if (a[j] > a[k] || (a[j] == a[k] && j < k)) break; /* not the (first) maximum here */
        if (j <= hi || a[k] <= 0.0) continue;
        /* Insert in descending order, keeping the max_peaks strongest. */
        size_t pos = found;
        while (pos > 0 && out[pos - 1].amplitude < a[k]) pos--;
        if (pos >= max_peaks) continue;
        size_t last = found < max_peaks ? found : max_peaks - 1;
        memmove(&out[pos + 1], &out[pos], (last - pos) * sizeof *out);
        out[pos].freq_hz = (double)k * df;
        out[pos].amplitude = a[k];
        if (found < max_peaks) found++;
        top = fmax(top, a[k]);
    }
    free(a);
    size_t keep = 0;
    for (size_t i = 0; i < found; i++) {
        out[i].level_db = 20.0 * log10(out[i].amplitude / top);
        if (out[i].level_db >= -floor_db) keep = i + 1;
    }
    *n_found = keep;
    return REB_OK;
}
