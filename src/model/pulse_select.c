/* The base-pulse workshop's two whole procedures (pulse.h): select the pulse from a hammer
 * recording (find, choose, cut, H1, window) and inspect a pulse at several trimmed lengths.
 * Moved from cli/cmd_pulse.c so that the program and the bindings run one code path.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/pulse.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_statistics_double.h>

#include "core/error_internal.h"

/* ---------------------------------------------------------------- select */

reb_pulse_select_config reb_pulse_select_config_default(double fs_hz)
{
    reb_pulse_select_config c;
    memset(&c, 0, sizeof c);
    c.hits = reb_hit_config_default(fs_hz);
    c.adc_bits = 0;
    c.pre_trigger_s = 0.0005;
    c.length_s = 0.0;
    c.keep_dc = 0;
    c.exp_end = 1.0;
    return c;
}

void reb_pulse_selection_free(reb_pulse_selection *s)
{
    if (!s) return;
    free(s->hits);
    free(s->pulse);
    memset(s, 0, sizeof *s);
}

/* The largest positive code of an N-bit ADC, 2^(N-1) - 1, in the unit of the samples (see
 * reb_pulse_select_config.adc_bits). */
static double adc_full_scale(unsigned bits, const double *x, size_t n)
{
    double xmax = 0.0;
    for (size_t i = 0; i < n; i++) xmax = fmax(xmax, fabs(x[i]));
    const double codes = ldexp(1.0, (int)bits - 1);
    return (codes - 1.0) / (xmax <= 1.0 ? codes : 1.0);
}

/* Median of x[n] (GSL's selection on a copy). */
static int median_of(const double *x, size_t n, double *m)
{
    double *t = reb__malloc_array(n, sizeof *t);
    if (!t) return REB_ENOMEM;
    memcpy(t, x, n * sizeof *t);
    *m = gsl_stats_median(t, 1, n);
    free(t);
    return REB_OK;
}

/* H1 impulse response of len samples from every unsaturated hit whose segment holds it (Sec. 2.2
 * alternative: a force-normalised pulse). */
static int h1_pulse(const double *x, const double *force, size_t n, const reb_pulse_select_config *c,
                    const reb_pulse_selection *s, double dc, size_t len, double **h_out, size_t *used)
{
    double fdc = 0.0, *fs = NULL, *xs = NULL, *h = NULL;
    int rc = median_of(force, n, &fdc);
    if (rc != REB_OK) return rc;
    const size_t pre = (size_t)llround(c->pre_trigger_s * c->hits.fs_hz);
    if (!(fs = reb__malloc_array(s->n_hits * len, sizeof *fs)) || !(xs = reb__malloc_array(s->n_hits * len, sizeof *xs)) ||
        !(h = reb__malloc_array(len, sizeof *h))) {
        rc = REB_ENOMEM;
        goto out;
    }
    size_t k = 0;
    for (size_t i = 0; i < s->n_hits; i++) {
        const reb_hit *hit = &s->hits[i];
        const size_t start = hit->onset > pre ? hit->onset - pre : 0;
        if (hit->saturated || start + len > hit->end) continue;
        for (size_t j = 0; j < len; j++) {
            fs[k * len + j] = force[start + j] - fdc;
            xs[k * len + j] = x[start + j] - dc;
        }
        k++;
    }
    if (k == 0) {
        rc = reb__error(REB_ENODATA, "force: no unsaturated hit has %zu samples before the next one", len);
        goto out;
    }
    if ((rc = reb_pulse_h1(fs, xs, len, k, h, NULL)) != REB_OK) goto out;
    *h_out = h;
    h = NULL;
    *used = k;
out:
    free(h);
    free(xs);
    free(fs);
    return rc;
}

int reb_pulse_select(const double *x, size_t n, const double *force, const reb_pulse_select_config *cfg,
                     reb_pulse_selection *out)
{
    assert(x && cfg && out);
    memset(out, 0, sizeof *out);
    const reb_pulse_select_config *c = cfg;
    if (!(isfinite(c->pre_trigger_s) && c->pre_trigger_s >= 0.0))
        return reb__error(REB_EINVAL, "pulse select: pre_trigger_s must be finite and >= 0 (got %g)", c->pre_trigger_s);
    if (!(isfinite(c->length_s) && c->length_s >= 0.0))
        return reb__error(REB_EINVAL, "pulse select: length_s must be finite and >= 0 (got %g)", c->length_s);
    if (!(c->exp_end > 0.0 && c->exp_end <= 1.0))
        return reb__error(REB_EINVAL, "pulse select: exp_end %g must lie in (0, 1]", c->exp_end);
    if (c->adc_bits != 0 && (c->adc_bits < 2 || c->adc_bits > 32))
        return reb__error(REB_EINVAL, "pulse select: adc_bits %u outside 2 .. 32", c->adc_bits);
    if (c->adc_bits && c->hits.full_scale > 0.0)
        return reb__error(REB_EINVAL, "pulse select: give either full_scale or adc_bits, not both");
    reb_hit_config hc = c->hits;
    if (c->adc_bits) hc.full_scale = adc_full_scale(c->adc_bits, x, n);
    int rc = reb_hits_find(x, n, &hc, &out->hits, &out->n_hits, &out->stats);
    if (rc == REB_OK) rc = reb_hits_choose(out->hits, out->n_hits, &out->chosen);
    if (rc != REB_OK) goto fail;
    out->full_scale = hc.full_scale;
    const double fs_hz = hc.fs_hz, dc = c->keep_dc ? 0.0 : out->stats.dc;
    const reb_hit *h = &out->hits[out->chosen];
    rc = reb_pulse_cut(x, n, fs_hz, h, dc, c->pre_trigger_s, c->length_s, &out->pulse, &out->n_pulse);
    if (rc != REB_OK) goto fail;
    if (force) {
        double *hr = NULL;
        rc = h1_pulse(x, force, n, c, out, dc, out->n_pulse, &hr, &out->h1_hits);
        if (rc != REB_OK) goto fail;
        free(out->pulse);
        out->pulse = hr;
    }
    /* The pulse starts `from` samples before the onset (the pre-trigger, clamped at the start). */
    const size_t pre = (size_t)llround(c->pre_trigger_s * fs_hz);
    const size_t from = pre < h->onset ? pre : h->onset;
    out->start_s = (double)(h->onset - from) / fs_hz;
    if (c->exp_end < 1.0) {
        /* The H1 impulse response starts at its sample 0 (causal, no pre-trigger): window it all. */
        rc = reb_pulse_exp_window(out->pulse, out->n_pulse, force || from >= out->n_pulse ? 0 : from, c->exp_end);
        if (rc != REB_OK) goto fail;
    }
    return REB_OK;
fail:
    reb_pulse_selection_free(out);
    return rc;
}

/* ---------------------------------------------------------------- inspect */

static const double reb__inspect_lengths[] = {0.5, 0.2, 0.05, 0.01};

reb_pulse_inspect_config reb_pulse_inspect_config_default(void)
{
    reb_pulse_inspect_config c;
    c.lengths_s = reb__inspect_lengths;
    c.n_lengths = sizeof reb__inspect_lengths / sizeof reb__inspect_lengths[0];
    c.max_peaks = 8;
    c.half_width_hz = 50.0;
    c.floor_db = 30.0;
    c.exp_end = 1.0;
    return c;
}

void reb_pulse_inspection_free(reb_pulse_inspection *r)
{
    if (!r) return;
    for (size_t i = 0; r->trims && i < r->n_trims; i++) {
        free(r->trims[i].x);
        free(r->trims[i].resonances);
        free(r->trims[i].agrees);
    }
    free(r->trims);
    memset(r, 0, sizeof *r);
}

int reb_pulse_inspect(const double *x, size_t n, double fs_hz, const reb_pulse_inspect_config *cfg,
                      reb_pulse_inspection *out)
{
    assert(x && out);
    memset(out, 0, sizeof *out);
    const reb_pulse_inspect_config d = reb_pulse_inspect_config_default();
    const reb_pulse_inspect_config *c = cfg ? cfg : &d;
    if (!(isfinite(fs_hz) && fs_hz > 0.0))
        return reb__error(REB_EINVAL, "pulse inspect: fs_hz must be finite and > 0 (got %g)", fs_hz);
    if (!c->lengths_s || c->n_lengths == 0) return reb__error(REB_EINVAL, "pulse inspect: no lengths given");
    if (c->max_peaks < 1 || c->max_peaks > 1000)
        return reb__error(REB_EINVAL, "pulse inspect: max_peaks %zu outside 1 .. 1000", c->max_peaks);
    if (!(c->exp_end > 0.0 && c->exp_end <= 1.0))
        return reb__error(REB_EINVAL, "pulse inspect: exp_end %g must lie in (0, 1]", c->exp_end);
    for (size_t L = 0; L < c->n_lengths; L++) {
        const double len = c->lengths_s[L];
        if (!(isfinite(len) && len > 0.0))
            return reb__error(REB_EINVAL, "pulse inspect: length %g is not a positive length in s", len);
        if ((size_t)llround(len * fs_hz) > n)
            return reb__error(REB_ERANGE, "the pulse is %.6g s, shorter than the requested length %.6g s",
                              (double)n / fs_hz, len);
        if ((size_t)llround(len * fs_hz) < 2)
            return reb__error(REB_EINVAL, "pulse inspect: length %g s is shorter than two samples", len);
        if (len > c->lengths_s[out->reference]) out->reference = L;
    }
    int rc = REB_OK;
    if (!(out->trims = reb__calloc_array(c->n_lengths, sizeof *out->trims))) return REB_ENOMEM;
    out->n_trims = c->n_lengths;
    for (size_t L = 0; L < c->n_lengths; L++) {
        reb_pulse_trim *t = &out->trims[L];
        t->length_s = c->lengths_s[L];
        t->samples = (size_t)llround(t->length_s * fs_hz);
        t->resolution_hz = fs_hz / (double)t->samples;
        t->max_characteristic_hz = 1.0 / t->length_s;
        if (!(t->x = reb__malloc_array(t->samples, sizeof *t->x)) ||
            !(t->resonances = reb__calloc_array(c->max_peaks, sizeof *t->resonances)) ||
            !(t->agrees = reb__calloc_array(c->max_peaks, sizeof *t->agrees))) {
            rc = REB_ENOMEM;
            goto fail;
        }
        /* Sec. 2.3 trims the pulse from its start; the trimmed part gets its own DC removed. An
         * exponential window (modal-test practice for responses that have not decayed within the
         * record) widens every peak. */
        memcpy(t->x, x, t->samples * sizeof *t->x);
        reb_pulse_remove_dc(t->x, t->samples, 0);
        if (c->exp_end < 1.0 && (rc = reb_pulse_exp_window(t->x, t->samples, 0, c->exp_end)) != REB_OK) goto fail;
        rc = reb_pulse_resonances(t->x, t->samples, fs_hz, c->half_width_hz, c->floor_db, t->resonances, c->max_peaks,
                                  &t->n_resonances);
        if (rc != REB_OK) goto fail;
    }
    const reb_pulse_trim *ref = &out->trims[out->reference];
    for (size_t L = 0; L < out->n_trims; L++) {
        reb_pulse_trim *t = &out->trims[L];
        const double tol = fmax(t->resolution_hz, ref->resolution_hz);
        for (size_t i = 0; i < t->n_resonances; i++) {
            int ok = 0;
            for (size_t j = 0; j < ref->n_resonances; j++)
                ok |= fabs(ref->resonances[j].freq_hz - t->resonances[i].freq_hz) <= tol;
            t->agrees[i] = ok;
            t->n_agree += (size_t)ok;
        }
    }
    return REB_OK;
fail:
    reb_pulse_inspection_free(out);
    return rc;
}
