/* Spectral mask (Sec. 3.1.1): the base pulse trimmed to the mean impact period, its spectrum at
 * the resolution 1 / period, and the numeric comparison with a signal's spectrum.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"
#include "rebsim/error.h"
#include "rebsim/spectrum.h"

static size_t reb__mask_nt(double period_s, double fs_hz)
{
    double v = round(period_s * fs_hz);
    return (v >= 1.0 && v < 4.0e9) ? (size_t)v : 0;
}

size_t reb_mask_len(double period_s, double fs_hz)
{
    if (!(period_s > 0.0) || !(fs_hz > 0.0)) return 0;
    return reb_spectrum_len(reb__mask_nt(period_s, fs_hz));
}

int reb_mask_compute(const double *pulse, size_t n_pulse, double fs_hz, double period_s,
                     double *mask, double *df_hz)
{
    assert(pulse && mask);
    if (n_pulse == 0) return reb__error(REB_EINVAL, "mask: empty base pulse");
    if (!(fs_hz > 0.0) || !isfinite(fs_hz) || !(period_s > 0.0) || !isfinite(period_s))
        return reb__error(REB_EINVAL, "mask: sample rate %g Hz and period %g s must be > 0", fs_hz, period_s);
    size_t nt = reb__mask_nt(period_s, fs_hz);
    if (nt < 2)
        return reb__error(REB_EINVAL, "mask: period %g s is shorter than two samples", period_s);
    int rc = reb__check_finite(pulse, n_pulse, "base pulse");
    if (rc) return rc;
    double *buf = reb__calloc_array(nt, sizeof *buf);
    if (!buf) return REB_ENOMEM;
    /* Sec. 3.1.1: the pulse as it appears in the signal, cut at the next impact. */
    memcpy(buf, pulse, (n_pulse < nt ? n_pulse : nt) * sizeof *buf);
    rc = reb_spectrum_amplitude(buf, nt, REB_WINDOW_NONE, mask);
    free(buf);
    if (rc) return rc;
    if (df_hz) *df_hz = fs_hz / (double)nt;
    return REB_OK;
}

/* The mask bin of fine bin k: round(k df_amp / df_mask) as computed before (round() written out
 * for v >= 0: the fraction v - trunc(v) is exact, half away from zero), n_mask beyond the mask. */
static size_t reb__bin_of(size_t k, double df_amp_hz, double df_mask_hz, size_t n_mask)
{
    const double v = (double)k * df_amp_hz / df_mask_hz;
    if (!(v < (double)n_mask)) return n_mask;
    const size_t j = (size_t)v + (v - (double)(size_t)v >= 0.5);
    return j < n_mask ? j : n_mask;
}

int reb_mask_compare(const double *mask, size_t n_mask, double df_mask_hz, const double *amp,
                     size_t n_amp, double df_amp_hz, const reb_band *bands, size_t n_bands,
                     double floor_db, double *binned, reb_mask_report *rep)
{
    assert(mask && amp && binned && rep && (bands || n_bands == 0));
    memset(rep, 0, sizeof *rep);
    if (!(df_mask_hz > 0.0) || !(df_amp_hz > 0.0))
        return reb__error(REB_EINVAL, "mask comparison: bin spacings %g, %g must be > 0", df_mask_hz, df_amp_hz);
    if (n_bands == 0 && !(floor_db > 0.0))
        return reb__error(REB_EINVAL, "mask comparison: floor %g dB must be > 0", floor_db);
    for (size_t b = 0; b < n_bands; b++)
        if (!(bands[b].lo_hz < bands[b].hi_hz))
            return reb__error(REB_EINVAL, "mask comparison: band %zu (%g..%g Hz) is empty", b,
                              bands[b].lo_hz, bands[b].hi_hz);

    /* Energy of the fine bins summed into the nearest mask bin. */
    for (size_t j = 0; j < n_mask; j++) binned[j] = 0.0;
    /* Fine bin k goes to j = round(k df_amp / df_mask), which grows with k: each mask bin takes one
     * run of fine bins, whose end is found from a guess with a few exact evaluations (reb__bin_of),
     * then summed in a register, in increasing k as before (the same bits, without a division, a
     * libm call and a store-to-load chain through binned[j] per fine bin). */
    size_t k = 0;
    for (size_t j = 0; j < n_mask && k < n_amp; j++) {
        const double guess = ((double)j + 0.5) * (df_mask_hz / df_amp_hz);
        size_t e = guess < (double)n_amp ? (size_t)guess : n_amp;
        if (e < k) e = k;
        while (e > k && reb__bin_of(e - 1, df_amp_hz, df_mask_hz, n_mask) > j) e--;
        while (e < n_amp && reb__bin_of(e, df_amp_hz, df_mask_hz, n_mask) <= j) e++;
        double acc = 0.0;
        for (; k < e; k++) acc += amp[k] * amp[k];
        binned[j] = acc;
    }
    for (size_t j = 0; j < n_mask; j++) binned[j] = sqrt(binned[j]);

    double mmax = 0.0;
    for (size_t j = 1; j < n_mask; j++) mmax = fmax(mmax, mask[j]);
    const double thr = mmax * pow(10.0, -floor_db / 20.0);

    /* Two passes over the compared bins: means, then deviations and correlation. */
    double sd = 0.0, sx = 0.0, sy = 0.0;
    size_t cnt = 0, runs = 0;
    int in_run = 0;
    for (int pass = 0; pass < 2; pass++) {
        double mx = cnt ? sx / (double)cnt : 0.0, my = cnt ? sy / (double)cnt : 0.0;
        double off = cnt ? sd / (double)cnt : 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0, dev = 0.0;
        if (pass == 1 && cnt == 0)
            return reb__error(REB_ENODATA, "mask comparison: no mask bin to compare");
        for (size_t j = 1; j < n_mask; j++) {
            double f = (double)j * df_mask_hz;
            int use = 0;
            if (n_bands) {
                for (size_t b = 0; b < n_bands && !use; b++) use = f >= bands[b].lo_hz && f <= bands[b].hi_hz;
            } else {
                use = mask[j] >= thr;
            }
            use = use && mask[j] > 0.0 && binned[j] > 0.0;
            if (pass == 0) {
                if (use && !in_run) runs++;
                in_run = use;
                if (!use) continue;
                double x = 20.0 * log10(mask[j]), y = 20.0 * log10(binned[j]);
                sx += x;
                sy += y;
                sd += y - x;
                cnt++;
                continue;
            }
            if (!use) continue;
            double x = 20.0 * log10(mask[j]), y = 20.0 * log10(binned[j]), d = y - x;
            sxx += (x - mx) * (x - mx);
            syy += (y - my) * (y - my);
            sxy += (x - mx) * (y - my);
            dev += fabs(d - off);
            rep->max_diff_db = fmax(rep->max_diff_db, fabs(d));
            rep->max_dev_db = fmax(rep->max_dev_db, fabs(d - off));
        }
        if (pass == 1) {
            rep->n_compared = cnt;
            rep->offset_db = off;
            rep->mean_dev_db = dev / (double)cnt;
            rep->corr_db = (cnt >= 2 && sxx > 0.0 && syy > 0.0) ? sxy / sqrt(sxx * syy) : 0.0;
            rep->n_bands_found = n_bands ? n_bands : runs;
        }
    }
    return REB_OK;
}
