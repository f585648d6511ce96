/* The analysis of Sec. 3 of Jablonski 2022 as one object: marker sets, spectrum and mask,
 * envelope and fault lines, order tracking per marker set, the report and its JSON summary.
 * Contract and the decisions made here: include/rebsim/analysis.h.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/analysis.h"

#include <assert.h>
#include <jansson.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "analysis/rfft_internal.h"
#include "core/bigmem.h"
#include "core/error_internal.h"
#include "core/parallel.h"
#include "rebsim/core.h"

#define REB__NSET 6
#define REB__NOTES 16
#define REB__NTRANSFORM 8
#define REB__MAX_HARMONICS 1000u
#define REB__MAX_SPC ((size_t)1 << 20)

static const char *const reb__set_labels[REB__NSET] = {"pregenerated", "tacho",           "shaft",
                                                       "bearing",      "vibration_shaft", "vibration_bearing"};

/* A retained table: its descriptor and everything it points to, in two allocations. */
typedef struct {
    reb_results_table t;
    reb_results_column *cols;
    char *text;
    double *data;
} reb__kept;

struct reb_pipeline {
    reb_pipeline_config cfg;
    unsigned threads;
    reb__pool *pool; /* threads - 1 workers for every parallel loop of a run, or NULL */
    reb_pipeline_report rep;
    /* report storage */
    reb_pipeline_line *env_lines;
    reb_pipeline_set sets[REB__NSET];
    reb_pipeline_line *set_lines[REB__NSET];
    reb_pipeline_transform tr[REB__NTRANSFORM];
    char note_text[REB__NOTES][320];
    const char *notes[REB__NOTES];
    char unit[64];
    /* marker sets of the run: times and marker order */
    double *mk[REB__NSET];
    size_t mk_n[REB__NSET];
    double mk_order[REB__NSET];
    int mk_have[REB__NSET];
    /* retained tables */
    reb__kept *kept;
    size_t n_kept, cap_kept;
    /* work memory, kept from run to run */
    double *buf;
    size_t buf_samples;
    double *amp;
    double *keep;             /* [buf_samples] the band-selected record kept by the envelope chain, or NULL */
    double *rs_scratch;       /* the marker sets' resampler scratch (reb__resampler_scratch_len), or NULL */
    /* progress */
    double work_total, work_done;
    /* band selection, pre-whitening, diagnosis */
    reb_envelope_config env;  /* the run's envelope: cfg.envelope with the chosen band */
    float *white;             /* [white_cap] the pre-whitened record */
    size_t white_cap;
    reb_pipeline_diagnosis set_diag[REB__NSET];
};

/* ---- configuration ---- */

reb_pipeline_config reb_pipeline_config_default(double fs_hz)
{
    reb_pipeline_config c;
    memset(&c, 0, sizeof c);
    c.struct_size = sizeof c;
    c.fs_hz = fs_hz;
    c.spectrum.window = REB_WINDOW_NONE;
    c.mask.period_s = NAN;
    c.mask.floor_db = 20.0;
    c.envelope = reb_envelope_config_default(0, fs_hz);
    c.fault.order = NAN;
    c.fault.kind = REB_FAULT_OUTER;
    c.fault.lines = reb_line_config_default();
    c.fault.lines.harmonics = 5; /* 1x-5x: the smearing of reconstructed markers grows with h (Sec. 3.2.5) */
    c.tacho.threshold = NAN;
    c.tacho.hysteresis = NAN;
    c.tacho.pulses_per_rev = reb_tacho_config_default(fs_hz).pulses_per_rev;
    const reb_resample_config rs = reb_resample_config_default(fs_hz, 1.0);
    c.order.interp = rs.interp;
    c.order.map = rs.map;
    c.order.antialias_hz = rs.antialias_hz;
    c.order.antialias_order = rs.antialias_order;
    c.order.sharpness_band_order = 0.25;
    c.order.track = 1;
    c.band.select = REB_PIPELINE_BAND_FIXED;
    c.band.criterion = REB_KURTOGRAM_ENVELOPE_SPECTRUM;
    c.band.min_bw_hz = c.band.f_lo_hz = c.band.f_hi_hz = NAN;
    c.diagnose.cfg = reb_diag_config_default(1.0);
    c.arrays = REB_PIPELINE_ARRAYS_DEFAULT;
    return c;
}

void reb_pipeline_input_init(reb_pipeline_input *in)
{
    assert(in);
    memset(in, 0, sizeof *in);
    in->struct_size = sizeof *in;
    in->marker_order = NAN;
    in->rpm = NAN;
}

/* A cut-off of the envelope in Hz: 0 (off) or inside (0, Nyquist). */
static int reb__check_cut(const char *field, double f, double nyq, int zero_ok)
{
    if (!isfinite(f) || f < 0.0 || (!zero_ok && f == 0.0))
        return reb__error(REB_EINVAL, "%s: %g Hz must be %s", field, f, zero_ok ? ">= 0 (0 = off)" : "> 0");
    if (f >= nyq)
        return reb__error(REB_EINVAL, "%s: %g Hz is at or above the Nyquist frequency %g Hz", field, f, nyq);
    return REB_OK;
}

static int reb__check_order(const char *field, int v)
{
    if (v < 1 || v > 16) return reb__error(REB_EINVAL, "%s: %d is outside 1..16", field, v);
    return REB_OK;
}

/* The band selection, pre-whitening and diagnosis fields (docs/diagnose.md). */
static int reb__check_stages(const reb_pipeline_config *c)
{
    const reb_pipeline_config *k = c;
    if (k->band.select != REB_PIPELINE_BAND_FIXED && k->band.select != REB_PIPELINE_BAND_KURTOGRAM)
        return reb__error(REB_EINVAL, "band.select: %d must be REB_PIPELINE_BAND_FIXED or _KURTOGRAM", k->band.select);
    if (k->band.criterion != REB_KURTOGRAM_KURTOSIS && k->band.criterion != REB_KURTOGRAM_ENVELOPE_SPECTRUM)
        return reb__error(REB_EINVAL, "band.criterion: unknown criterion %d", (int)k->band.criterion);
    if (k->band.levels > REB_KURTOGRAM_MAX_LEVELS)
        return reb__error(REB_EINVAL, "band.levels: %u is outside 0..%u", k->band.levels, REB_KURTOGRAM_MAX_LEVELS);
    const double lim[3] = {k->band.min_bw_hz, k->band.f_lo_hz, k->band.f_hi_hz};
    static const char *const lname[3] = {"band.min_bw_hz", "band.f_lo_hz", "band.f_hi_hz"};
    for (int i = 0; i < 3; i++)
        if (!isnan(lim[i]) && !(isfinite(lim[i]) && lim[i] >= 0.0))
            return reb__error(REB_EINVAL, "%s: %g Hz must be >= 0 (NaN = the default)", lname[i], lim[i]);
    if (k->band.max_samples && k->band.max_samples < 256)
        return reb__error(REB_EINVAL, "band.max_samples: %zu must be 0 (2^21) or >= 256", k->band.max_samples);
    if (k->prewhiten != 0 && k->prewhiten != 1) return reb__error(REB_EINVAL, "prewhiten: %d must be 0 or 1", k->prewhiten);
    if (k->diagnose.enable != 0 && k->diagnose.enable != 1)
        return reb__error(REB_EINVAL, "diagnose.enable: %d must be 0 or 1", k->diagnose.enable);
    if (k->diagnose.has_bearing != 0 && k->diagnose.has_bearing != 1)
        return reb__error(REB_EINVAL, "diagnose.has_bearing: %d must be 0 or 1", k->diagnose.has_bearing);
    if (k->diagnose.has_bearing) {
        int rc = reb_bearing_validate(&k->diagnose.bearing);
        if (rc) return reb__error_context(rc, "diagnose.bearing: ");
    }
    if (k->diagnose.enable) {
        /* every field but the ones the pipeline sets, through the module's own check */
        reb_diag_config d = k->diagnose.cfg;
        d.shaft_rate = 1.0;
        d.f_min = d.f_max = 0.0;
        reb_diag *probe = NULL;
        int rc = reb_diag_create(&probe, 64, 1.0, &d);
        reb_diag_destroy(probe);
        if (rc) return reb__error_context(rc, "diagnose.cfg: ");
        if (!(isfinite(k->diagnose.cfg.f_min) && k->diagnose.cfg.f_min >= 0.0) ||
            !(isfinite(k->diagnose.cfg.f_max) && k->diagnose.cfg.f_max >= 0.0))
            return reb__error(REB_EINVAL, "diagnose.cfg.f_min, f_max: must be finite and >= 0 (f_max 0 = 0.8 x lp_hz)");
    }
    return REB_OK;
}

static int reb__check_config(const reb_pipeline_config *c)
{
    int rc;
    if (c->struct_size != sizeof *c)
        return reb__error(REB_EINVAL, "config.struct_size: %zu bytes, this library's reb_pipeline_config has %zu "
                          "(built against another analysis.h? start from reb_pipeline_config_default)",
                          c->struct_size, sizeof *c);
    if (!isfinite(c->fs_hz) || !(c->fs_hz > 0.0))
        return reb__error(REB_EINVAL, "fs_hz: %g Hz must be finite and > 0", c->fs_hz);
    const double nyq = 0.5 * c->fs_hz;
    if (c->spectrum.window != REB_WINDOW_NONE && c->spectrum.window != REB_WINDOW_HANN &&
        c->spectrum.window != REB_WINDOW_FLATTOP)
        return reb__error(REB_EINVAL, "spectrum.window: unknown window %d", (int)c->spectrum.window);
    if (c->spectrum.welch_segment == 1 || c->spectrum.welch_segment > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "spectrum.welch_segment: %zu samples must be 0 (off) or 2..%d",
                          c->spectrum.welch_segment, INT_MAX);
    if (c->spectrum.welch_segment && !c->fft_exact && !reb__smooth7(c->spectrum.welch_segment))
        return reb__error(REB_EINVAL, "spectrum.welch_segment: %zu samples has a prime factor above 7 (an FFT-friendly "
                          "length is 2^a 3^b 5^c 7^d, e.g. %zu)", c->spectrum.welch_segment,
                          reb__smooth7_below(c->spectrum.welch_segment));
    if (!isnan(c->mask.period_s) && !(isfinite(c->mask.period_s) && c->mask.period_s > 0.0))
        return reb__error(REB_EINVAL, "mask.period_s: %g s must be > 0 (NaN = from the impacts)", c->mask.period_s);
    if (c->mask.n_bands > REB_PIPELINE_MAX_BANDS)
        return reb__error(REB_EINVAL, "mask.bands: %zu bands, at most %d", c->mask.n_bands, REB_PIPELINE_MAX_BANDS);
    for (size_t b = 0; b < c->mask.n_bands; b++) {
        double lo = c->mask.bands[b].lo_hz, hi = c->mask.bands[b].hi_hz;
        if (!isfinite(lo) || !isfinite(hi) || !(lo >= 0.0) || !(lo < hi) || !(hi <= nyq))
            return reb__error(REB_EINVAL, "mask.bands: band %zu (%g..%g Hz) must satisfy 0 <= low < high <= %g Hz "
                              "(the Nyquist frequency)", b + 1, lo, hi, nyq);
    }
    if (!(c->mask.floor_db > 0.0 && c->mask.floor_db <= 300.0))
        return reb__error(REB_EINVAL, "mask.floor_db: %g dB must lie in (0, 300]", c->mask.floor_db);
    const reb_envelope_config *e = &c->envelope;
    if ((rc = reb__check_cut("envelope.hp_hz", e->hp_hz, nyq, 1)) ||
        (rc = reb__check_cut("envelope.bp_hi_hz", e->bp_hi_hz, nyq, 1)) ||
        (rc = reb__check_cut("envelope.lp_hz", e->lp_hz, nyq, 1)))
        return rc;
    if (e->bp_hi_hz > 0.0 && e->bp_hi_hz <= e->hp_hz)
        return reb__error(REB_EINVAL, "envelope.bp_hi_hz: the upper band edge %g Hz must exceed the high-pass %g Hz",
                          e->bp_hi_hz, e->hp_hz);
    if ((rc = reb__check_order("envelope.order", e->order)) || (rc = reb__check_order("envelope.lp_order", e->lp_order)))
        return rc;
    if (e->kind != REB_ENVELOPE_MAGNITUDE && e->kind != REB_ENVELOPE_SQUARED)
        return reb__error(REB_EINVAL, "envelope.kind: unknown kind %d", (int)e->kind);
    if (!isnan(c->fault.order) && !(isfinite(c->fault.order) && c->fault.order > 0.0 && c->fault.order <= 1e6))
        return reb__error(REB_EINVAL, "fault.order: %g must lie in (0, 1e6] (NaN = none)", c->fault.order);
    if (c->fault.has_bearing) {
        if (!isnan(c->fault.order))
            return reb__error(REB_EINVAL, "fault.order: give either an order or a bearing with a fault kind, not both");
        if ((rc = reb_bearing_validate(&c->fault.bearing))) return reb__error_context(rc, "fault.bearing: ");
        if ((unsigned)c->fault.kind >= (unsigned)REB_FAULT_COUNT)
            return reb__error(REB_EINVAL, "fault.kind: unknown fault kind %d", (int)c->fault.kind);
    }
    const reb_line_config *l = &c->fault.lines;
    if (l->harmonics < 1 || l->harmonics > REB__MAX_HARMONICS)
        return reb__error(REB_EINVAL, "fault.harmonics: %u is outside 1..%u", l->harmonics, REB__MAX_HARMONICS);
    if (!(l->tol_rel >= 0.0 && l->tol_rel < 0.5))
        return reb__error(REB_EINVAL, "fault.tol_rel: %g must lie in [0, 0.5) (a search half-width relative to the "
                          "line)", l->tol_rel);
    if (!(l->tol_bins >= 0.0 && l->tol_bins <= 1000.0))
        return reb__error(REB_EINVAL, "fault.tol_bins: %g must lie in [0, 1000]", l->tol_bins);
    if (!(l->band_rel > 0.0 && l->band_rel <= 10.0))
        return reb__error(REB_EINVAL, "fault.band_rel: %g must lie in (0, 10]", l->band_rel);
    if (!isnan(c->tacho.threshold) && !isfinite(c->tacho.threshold))
        return reb__error(REB_EINVAL, "tacho.threshold: %g must be finite (NaN = from the tacho's range)",
                          c->tacho.threshold);
    if (!isnan(c->tacho.hysteresis) && !(isfinite(c->tacho.hysteresis) && c->tacho.hysteresis >= 0.0))
        return reb__error(REB_EINVAL, "tacho.hysteresis: %g must be finite and >= 0 (NaN = from the tacho's range)",
                          c->tacho.hysteresis);
    if (c->tacho.pulses_per_rev < 1 || c->tacho.pulses_per_rev > 100000)
        return reb__error(REB_EINVAL, "tacho.pulses_per_rev: %u is outside 1..100000", c->tacho.pulses_per_rev);
    const size_t spc = c->order.samples_per_cycle;
    if (spc == 1 || spc > REB__MAX_SPC)
        return reb__error(REB_EINVAL, "order.samples_per_cycle: %zu must be 0 (automatic) or 2..%zu", spc, REB__MAX_SPC);
    if (spc && !c->fft_exact && !reb__smooth7(spc))
        return reb__error(REB_EINVAL, "order.samples_per_cycle: %zu has a prime factor above 7 (an FFT-friendly "
                          "value is 2^a 3^b 5^c 7^d, e.g. %zu)", spc, reb__smooth7_below(spc));
    if (c->order.interp != REB_ORDER_LINEAR && c->order.interp != REB_ORDER_CSPLINE &&
        c->order.interp != REB_ORDER_STEFFEN)
        return reb__error(REB_EINVAL, "order.interp: unknown interpolation %d", (int)c->order.interp);
    if (c->order.map != REB_MAP_LINEAR && c->order.map != REB_MAP_CUBIC)
        return reb__error(REB_EINVAL, "order.map: unknown map %d", (int)c->order.map);
    if ((rc = reb__check_cut("order.antialias_hz", c->order.antialias_hz, nyq, 1)) ||
        (rc = reb__check_order("order.antialias_order", c->order.antialias_order)))
        return rc;
    if (!(c->order.sharpness_band_order > 0.0 && c->order.sharpness_band_order <= 10.0))
        return reb__error(REB_EINVAL, "order.sharpness_band_order: %g must lie in (0, 10]", c->order.sharpness_band_order);
    if (c->fft_exact != 0 && c->fft_exact != 1) return reb__error(REB_EINVAL, "fft_exact: %d must be 0 or 1", c->fft_exact);
    if (c->threads > 256) return reb__error(REB_EINVAL, "threads: %u is outside 0..256", c->threads);
    if (c->retain != 0 && c->retain != 1) return reb__error(REB_EINVAL, "retain: %d must be 0 or 1", c->retain);
    if (c->arrays & ~(unsigned)(REB_PIPELINE_ENVELOPE | REB_PIPELINE_ORDER_SIGNAL | REB_PIPELINE_MARKER_WAVE))
        return reb__error(REB_EINVAL, "arrays: unknown flags 0x%x", c->arrays);
    if (c->order.track != 0 && c->order.track != 1)
        return reb__error(REB_EINVAL, "order.track: %d must be 0 or 1", c->order.track);
    if ((rc = reb__check_stages(c))) return rc;
    return REB_OK;
}

int reb_pipeline_create(reb_pipeline **out, const reb_pipeline_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    int rc = reb__check_config(cfg);
    if (rc) return rc;
    reb_pipeline *p = calloc(1, sizeof *p);
    if (!p) return reb__error(REB_ENOMEM, "out of memory (pipeline)");
    p->cfg = *cfg;
    p->threads = reb__threads_resolve(cfg->threads);
    /* Without the pool every loop starts its own threads: slower, the same results. */
    if (p->threads > 1 && reb__pool_create(&p->pool, p->threads - 1) != REB_OK) reb_clear_error();
    *out = p;
    return REB_OK;
}

/* ---- tables: emitted and/or retained ---- */

static void reb__kept_free(reb__kept *k)
{
    free(k->cols);
    free(k->text);
    free(k->data);
}

/* A deep copy of t appended to the retained tables. */
static int reb__keep(reb_pipeline *p, const reb_results_table *t)
{
    if (p->n_kept == p->cap_kept) {
        size_t cap = p->cap_kept ? 2 * p->cap_kept : 16;
        reb__kept *k = reb__realloc_array(p->kept, cap, sizeof *k);
        if (!k) return REB_ENOMEM;
        p->kept = k;
        p->cap_kept = cap;
    }
    reb__kept *k = &p->kept[p->n_kept];
    memset(k, 0, sizeof *k);
    const char *s[5] = {t->group, t->name, t->description, t->axis_name, t->axis_unit};
    size_t len = 0;
    for (int i = 0; i < 5; i++) len += s[i] ? strlen(s[i]) + 1 : 0;
    for (size_t c = 0; c < t->n_columns; c++) len += strlen(t->columns[c].name) + strlen(t->columns[c].unit) + 2;
    const size_t ncol = t->n_columns + (t->axis ? 1 : 0);
    k->cols = reb__malloc_array(t->n_columns ? t->n_columns : 1, sizeof *k->cols);
    k->text = malloc(len + 1);
    k->data = reb__malloc_array(t->n > 0 && ncol > 0 ? t->n * ncol : 1, sizeof *k->data);
    if (!k->cols || !k->text || !k->data) {
        reb__kept_free(k);
        return reb__error(REB_ENOMEM, "out of memory (retained table %s, %zu rows)", t->name, t->n);
    }
    char *w = k->text;
    const char *d[5];
    for (int i = 0; i < 5; i++) {
        d[i] = NULL;
        if (!s[i]) continue;
        d[i] = strcpy(w, s[i]);
        w += strlen(s[i]) + 1;
    }
    k->t = *t;
    k->t.group = d[0];
    k->t.name = d[1];
    k->t.description = d[2];
    k->t.axis_name = d[3];
    k->t.axis_unit = d[4];
    for (size_t c = 0; c < t->n_columns; c++) {
        k->cols[c].name = strcpy(w, t->columns[c].name);
        w += strlen(t->columns[c].name) + 1;
        k->cols[c].unit = strcpy(w, t->columns[c].unit);
        w += strlen(t->columns[c].unit) + 1;
        k->cols[c].x = k->data + c * t->n;
        if (t->n) memcpy(k->data + c * t->n, t->columns[c].x, t->n * sizeof *k->data);
    }
    k->t.columns = k->cols;
    if (t->axis) {
        double *a = k->data + t->n_columns * t->n;
        if (t->n) memcpy(a, t->axis, t->n * sizeof *a);
        k->t.axis = a;
    }
    p->n_kept++;
    return REB_OK;
}

/* cfg.cancel, polled between stages and before each table: REB_ECANCELED with the message set */
static int reb__cancelled(const reb_pipeline *p, const char *before)
{
    if (!p->cfg.cancel || !p->cfg.cancel(p->cfg.cancel_user)) return REB_OK;
    return reb__error(REB_ECANCELED, "analysis cancelled before %s (the cancel callback asked to stop)", before);
}

static int reb__table(reb_pipeline *p, const reb_results_table *t)
{
    int rc;
    if ((rc = reb__cancelled(p, t->name))) return rc;
    if (p->cfg.retain && (rc = reb__keep(p, t))) return rc;
    if (p->cfg.emit && (rc = p->cfg.emit(p->cfg.emit_ctx, t)) != REB_OK) {
        if (!reb_last_error()[0]) reb__error(rc, "table %s: the emit callback failed", t->name);
        return rc;
    }
    return REB_OK;
}

/* A table of one column on a uniform axis, or on an explicit axis (axis != NULL), or without an
 * axis (axis_name NULL). */
static int reb__table1(reb_pipeline *p, const char *group, const char *name, const char *desc, size_t n,
                       const char *axis_name, const char *axis_unit, const double *axis, double step,
                       const char *col, const char *unit, const double *x)
{
    reb_results_column c = {col, unit, x};
    reb_results_table t = {group, name, desc, n, axis_name, axis_unit, axis, 0.0, step, 1, &c};
    return reb__table(p, &t);
}

size_t reb_pipeline_table_count(const reb_pipeline *p) { return p->n_kept; }

const reb_results_table *reb_pipeline_table(const reb_pipeline *p, size_t i)
{
    return i < p->n_kept ? &p->kept[i].t : NULL;
}

const reb_results_table *reb_pipeline_table_find(const reb_pipeline *p, const char *group, const char *name)
{
    const char *g = group ? group : "";
    for (size_t i = 0; i < p->n_kept; i++) {
        const reb_results_table *t = &p->kept[i].t;
        if (strcmp(t->group ? t->group : "", g) == 0 && strcmp(t->name, name) == 0) return t;
    }
    return NULL;
}

/* ---- run state ---- */

static void reb__reset(reb_pipeline *p)
{
    free(p->env_lines);
    p->env_lines = NULL;
    for (int s = 0; s < REB__NSET; s++) {
        free(p->set_lines[s]);
        p->set_lines[s] = NULL;
        free(p->mk[s]);
        p->mk[s] = NULL;
        p->mk_n[s] = 0;
        p->mk_have[s] = 0;
    }
    for (size_t i = 0; i < p->n_kept; i++) reb__kept_free(&p->kept[i]);
    p->n_kept = 0;
    memset(&p->rep, 0, sizeof p->rep);
    memset(p->sets, 0, sizeof p->sets);
    memset(p->set_diag, 0, sizeof p->set_diag);
    p->rep.fault_order = p->rep.mean_shaft_hz = p->rep.fault_hz = p->rep.rpm = NAN;
    p->rep.mean_shaft_source = "";
    p->rep.mask_period_source = "";
    p->rep.notes = p->notes;
    p->rep.transforms = p->tr;
    p->rep.sets = p->sets;
    p->work_done = p->work_total = 0.0;
}

static void reb__note(reb_pipeline *p, const char *text)
{
    if (p->rep.n_notes >= REB__NOTES) return;
    snprintf(p->note_text[p->rep.n_notes], sizeof p->note_text[0], "%s", text);
    p->notes[p->rep.n_notes] = p->note_text[p->rep.n_notes];
    p->rep.n_notes++;
}

static void reb__transform(reb_pipeline *p, const char *what, size_t n, const reb__rfft *t)
{
    if (p->rep.n_transforms >= REB__NTRANSFORM) return;
    reb_pipeline_transform *r = &p->tr[p->rep.n_transforms++];
    r->what = what;
    r->n = n;
    r->factor1 = r->factor2 = 0;
    if (t) (void)reb__rfft_fourstep(t, &r->factor1, &r->factor2);
}

static void reb__advance(reb_pipeline *p, double units, const char *stage)
{
    p->work_done += units;
    if (!p->cfg.progress) return;
    double f = p->work_total > 0.0 ? p->work_done / p->work_total : 1.0;
    p->cfg.progress(p->cfg.progress_ctx, f < 1.0 ? f : 1.0, stage);
}

/* Records of up to this many bytes keep a copy of their band-selected samples for the envelope
 * (the keep buffer of reb__envchain_create) instead of resampling and filtering them a second time
 * (a 60 s record's angle records: 2.4 M samples, a 19 MB copy). Longer records recompute, so that
 * memory stays within the per-sample bound (analysis.h). */
#define REB__KEEP_MAX_BYTES ((size_t)32 << 20)

/* The work buffer of L samples and the amplitudes of its spectrum (and the kept record), grown
 * when needed. */
static int reb__work(reb_pipeline *p, size_t L)
{
    if (p->buf && p->buf_samples >= L) return REB_OK;
    reb__rfft_buf_free(p->buf);
    reb__big_free(p->amp);
    reb__big_free(p->keep);
    p->buf_samples = 0;
    p->amp = NULL;
    p->keep = NULL;
    /* faulted in on the pool's threads (some 45 MB at 60 s: 1-4 ms per fresh MiB on this VM) */
    void *buf = NULL, *amp = NULL, *keep = NULL;
    reb__big_region r[3] = {{&buf, reb__rfft_buflen(L) * sizeof *p->buf}, {&amp, (L / 2 + 1) * sizeof *p->amp},
                            {&keep, L * sizeof *p->keep}};
    /* without the kept record (too long, or no memory for it) it is recomputed: the same results */
    const int want_keep = L <= REB__KEEP_MAX_BYTES / sizeof *p->keep;
    if (!want_keep || reb__big_alloc_all(r, 3, p->threads) != REB_OK) {
        reb_clear_error();
        if (reb__big_alloc_all(r, 2, p->threads) != REB_OK)
            return reb__error(REB_ENOMEM, "out of memory (work buffers of %zu samples, %zu MB)", L,
                              (r[0].bytes + r[1].bytes) >> 20);
    }
    p->buf = buf;
    p->amp = amp;
    p->keep = keep;
    p->buf_samples = L;
    return REB_OK;
}

/* ---- the signal as a record source ---- */

typedef struct {
    reb__samples s;
} reb__sigsrc;

static int reb__signal_fill(void *ctx, size_t j0, size_t len, double *out, unsigned worker)
{
    (void)worker;
    const reb__sigsrc *S = ctx;
    if (S->s.x)
        memcpy(out, S->s.x + j0, len * sizeof *out);
    else
        for (size_t i = 0; i < len; i++) out[i] = (double)S->s.xf[j0 + i];
    return REB_OK;
}

typedef struct {
    reb__sigsrc *src;
    double *buf;
    size_t n;
} reb__fill_job;

static int reb__fill_block(void *ctx, size_t b, unsigned worker)
{
    const reb__fill_job *J = ctx;
    const size_t j = b * REB__FBLK;
    return reb__signal_fill(J->src, j, J->n - j < REB__FBLK ? J->n - j : REB__FBLK, J->buf + j, worker);
}

/* The first n samples of the signal S into buf (doubles), block by block on the pool's threads. */
static void reb__fill_record(const reb_pipeline *p, reb__sigsrc *S, size_t n, double *buf)
{
    reb__fill_job J = {S, buf, n};
    (void)reb__par_for(p->threads, (n + REB__FBLK - 1) / REB__FBLK, reb__fill_block, &J);
}

typedef struct {
    reb__samples s;
    size_t n;
} reb__finjob;

static int reb__finite_block(void *ctx, size_t b, unsigned worker)
{
    (void)worker;
    const reb__finjob *J = ctx;
    const size_t j0 = b * REB__FBLK, j1 = j0 + REB__FBLK < J->n ? j0 + REB__FBLK : J->n;
    for (size_t i = j0; i < j1; i++) {
        double v = J->s.x ? J->s.x[i] : (double)J->s.xf[i];
        if (!isfinite(v)) return reb__error(REB_EINVAL, "signal sample %zu is %s", i, isnan(v) ? "NaN" : "infinite");
    }
    return REB_OK;
}

/* ---- step 1: marker sets ---- */

/* Count, then fill, markers from a function of (t_s, cap, n_out). */
typedef int (*reb__marker_fn)(void *ctx, double *t_s, size_t cap, size_t *n_out);

static int reb__markers_by(reb__marker_fn fn, void *ctx, double **t, size_t *m)
{
    size_t cnt = 0;
    int rc = fn(ctx, NULL, 0, &cnt);
    if (rc != REB_OK && rc != REB_ERANGE) return rc;
    if (!(*t = reb__malloc_array(cnt ? cnt : 1, sizeof **t))) return REB_ENOMEM;
    return fn(ctx, *t, cnt, m);
}

typedef struct {
    const reb_pipeline_input *in;
    reb_tacho_config tc;
} reb__mk_ctx;

static int reb__mk_tacho(void *ctx, double *t, size_t cap, size_t *n)
{
    const reb__mk_ctx *c = ctx;
    int rc = reb_markers_from_tacho(&c->tc, c->in->tacho, c->in->n, t, cap, n);
    return rc && rc != REB_ERANGE ? reb__error_context(rc, "input.tacho: ") : rc;
}

/* A speed array checked, its sum and the cycle counts entering each block (*phi0 malloc'ed, for
 * order 1 and, when it is a number, the fault order: reb__speed_scan). */
static int reb__mk_speed(const reb_pipeline *p, const double *v, size_t n, const double orders[2], const char *field,
                         double **phi0, double *sum_hz)
{
    const size_t nb1 = reb__nblocks(n) + 1;
    const reb_recon_config cfg[2] = {reb_recon_config_default(p->cfg.fs_hz, orders[0]),
                                     reb_recon_config_default(p->cfg.fs_hz, isnan(orders[1]) ? 1.0 : orders[1])};
    if (!(*phi0 = reb__malloc_array(2 * nb1, sizeof **phi0))) return REB_ENOMEM;
    int rc = reb__speed_scan(v, n, cfg, isnan(orders[1]) ? 1 : 2, *phi0, sum_hz);
    return rc ? reb__error_context(rc, "%s: ", field) : REB_OK;
}

/* Markers reconstructed from v (Formula 3 or 4) into set k, with the marker sinusoid as a table
 * when wave_group is not NULL and the arrays ask for it. */
static int reb__mk_recon(reb_pipeline *p, int k, const double *v, size_t n, const double *phi0, double order,
                         const char *field, const char *wave_group, int formula)
{
    const reb_recon_config rc_cfg = reb_recon_config_default(p->cfg.fs_hz, order);
    double *wave = NULL;
    if (wave_group && (p->cfg.arrays & REB_PIPELINE_MARKER_WAVE) && !(wave = reb__big_malloc_array(n, sizeof *wave)))
        return REB_ENOMEM;
    int rc = reb__markers_reconstruct_mt(&rc_cfg, v, n, phi0, wave, p->threads, &p->mk[k], &p->mk_n[k]);
    if (rc) rc = reb__error_context(rc, "%s: ", field);
    if (rc == REB_OK && wave) {
        char desc[96];
        snprintf(desc, sizeof desc, "sin(2 pi %g theta(t)): the marker sinusoid (Formula %d)", order, formula);
        rc = reb__table1(p, wave_group, "marker_wave", desc, n, "t_s", "s", NULL, 1.0 / p->cfg.fs_hz, "value", "1", wave);
    }
    free(wave);
    if (rc) return rc;
    p->mk_order[k] = order;
    p->mk_have[k] = 1;
    return REB_OK;
}

/* Markers of a constant speed f: order theta = k at t = k / (order f), 0 < t <= (n - 1) / fs. */
static int reb__mk_constant(double f_hz, double order, size_t n, double fs_hz, double **t, size_t *m)
{
    const double t_end = (double)(n - 1) / fs_hz, per = 1.0 / (order * f_hz);
    double cnt = floor(t_end / per);
    if (!(cnt < 1e9)) return reb__error(REB_EINVAL, "input.rpm: %.6g markers in the record are too many", cnt);
    size_t k_max = (size_t)cnt;
    while (k_max > 0 && (double)k_max * per > t_end) k_max--;
    if (!(*t = reb__malloc_array(k_max ? k_max : 1, sizeof **t))) return REB_ENOMEM;
    for (size_t k = 1; k <= k_max; k++) (*t)[k - 1] = (double)k * per;
    *m = k_max;
    return REB_OK;
}

/* The shaft speed from the signal itself (input.tacholess): *speed (n, malloc'ed) on success, the
 * tables "tacholess/speed" and "tacholess/ridge", the report and, with a true speed, its error. */
static int reb__step_tacholess(reb_pipeline *p, const reb_pipeline_input *in, double **speed)
{
    reb_pipeline_report *R = &p->rep;
    const double fs = p->cfg.fs_hz;
    reb_tacholess_config tc = *in->tacholess;
    if (!tc.cancel) tc.cancel = p->cfg.cancel, tc.cancel_user = p->cfg.cancel_user; /* the run's own */
    tc.fs_hz = fs;
    tc.n = in->n;
    if (!(tc.order > 0.0)) tc.order = R->fault_order;
    if (!(tc.order > 0.0))
        return reb__error(REB_EINVAL, "input.tacholess: the order of the tracked component is not given and there "
                          "is no fault order");
    double *x = (double *)in->x, *own = NULL, *v = reb__big_malloc_array(in->n, sizeof *v);
    if (!v) return REB_ENOMEM;
    if (!x) { /* float32 signal: the estimator reads doubles */
        if (!(own = reb__big_malloc_array(in->n, sizeof *own))) return free(v), REB_ENOMEM;
        for (size_t i = 0; i < in->n; i++) own[i] = (double)in->x_f32[i];
        x = own;
    }
    reb_tacholess *t = NULL;
    int rc = reb_tacholess_create(&t, &tc);
    if (rc == REB_OK) rc = reb_tacholess_execute(t, x, v, &R->tacholess);
    free(own);
    if (rc == REB_OK)
        rc = reb__table1(p, "tacholess", "speed", "shaft speed estimated from the signal (tacholess.h)", in->n, "t_s",
                         "s", NULL, 1.0 / fs, "speed_hz", "Hz", v);
    if (rc == REB_OK) {
        size_t nf = 0;
        double t0 = 0.0, dt = 0.0;
        const double *ridge = reb_tacholess_ridge(t, &nf, &t0, &dt);
        reb_results_column col = {"ridge_hz", "Hz", ridge};
        reb_results_table tb = {"tacholess", "ridge", "STFT ridge (the coarse speed) at the frame centres", nf, "t_s",
                                "s", NULL, t0, dt, 1, &col};
        rc = reb__table(p, &tb);
    }
    reb_tacholess_destroy(t);
    if (rc == REB_OK && in->true_speed_hz) {
        const size_t i0 = (size_t)ceil(R->tacholess.span_lo_s * fs), i1 = (size_t)floor(R->tacholess.span_hi_s * fs);
        rc = reb_tacholess_compare(v, in->true_speed_hz, in->n, &R->tacholess_error);
        if (rc == REB_OK)
            rc = reb_tacholess_compare(v + i0, in->true_speed_hz + i0, i1 >= i0 && i1 < in->n ? i1 - i0 + 1 : 1,
                                       &R->tacholess_span_error);
        R->tacholess_has_error = rc == REB_OK;
    }
    if (rc) {
        free(v);
        return reb__error_context(rc, "input.tacholess: ");
    }
    R->has_tacholess = 1;
    R->tacholess_order = tc.order;
    *speed = v;
    return REB_OK;
}

/* The marker sets of in (step 1): times, speed tables, comparisons with the truth, mean speed. */
static int reb__step_markers(reb_pipeline *p, const reb_pipeline_input *in)
{
    const double fs = p->cfg.fs_hz, order = p->rep.fault_order;
    reb_pipeline_report *R = &p->rep;
    reb__mk_ctx c = {in, reb_tacho_config_default(fs)};
    int rc;
    if (in->marker_times_s || in->marker_array) {
        double mo = !isnan(in->marker_order) ? in->marker_order : order;
        if (isnan(mo))
            return reb__error(REB_EINVAL, "input.marker_order: give the marker order (marker cycles per shaft "
                              "revolution) of the pre-generated markers, or a fault order");
        if (in->marker_times_s) {
            if (!(p->mk[0] = reb__malloc_array(in->n_marker_times, sizeof *p->mk[0]))) return REB_ENOMEM;
            memcpy(p->mk[0], in->marker_times_s, in->n_marker_times * sizeof *p->mk[0]);
            p->mk_n[0] = in->n_marker_times;
            if ((rc = reb__check_increasing(p->mk[0], p->mk_n[0], "pre-generated marker"))) return rc;
        } else if ((rc = reb__markers_from_array_mt(in->marker_array, in->n, fs, p->threads, &p->mk[0],
                                                    &p->mk_n[0]))) {
            return reb__error_context(rc, "input.marker_array: ");
        }
        p->mk_order[0] = mo;
        p->mk_have[0] = 1;
    }
    if (in->tacho) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t i = 0; i < in->n; i++) {
            lo = fmin(lo, in->tacho[i]);
            hi = fmax(hi, in->tacho[i]);
        }
        c.tc.threshold = isnan(p->cfg.tacho.threshold) ? 0.5 * (lo + hi) : p->cfg.tacho.threshold;
        c.tc.hysteresis = isnan(p->cfg.tacho.hysteresis) ? 0.1 * (hi - lo) : p->cfg.tacho.hysteresis;
        c.tc.falling = p->cfg.tacho.falling;
        c.tc.pulses_per_rev = p->cfg.tacho.pulses_per_rev;
        if ((rc = reb__markers_by(reb__mk_tacho, &c, &p->mk[1], &p->mk_n[1]))) return rc;
        p->mk_order[1] = 1.0;
        p->mk_have[1] = 1;
    }
    /* The speed from the vibration (tacholess.h), its tables and its error. */
    double *tl_speed = NULL, *phi0 = NULL;
    if (in->tacholess && (rc = reb__step_tacholess(p, in, &tl_speed))) return rc;

    /* Formula 3 (order 1) and Formula 4 (the fault order), from a speed array or a constant speed;
     * the same two from the speed from the vibration. */
    const double orders[2] = {1.0, order};
    const size_t nb1 = reb__nblocks(in->n) + 1;
    double speed_sum = 0.0, tl_sum = 0.0;
    rc = REB_OK;
    if (in->speed_hz) rc = reb__mk_speed(p, in->speed_hz, in->n, orders, "input.speed_hz", &phi0, &speed_sum);
    for (int s = 0; rc == REB_OK && s < 2 && (in->speed_hz || !isnan(in->rpm)); s++) {
        if (isnan(orders[s])) {
            reb__note(p, "bearing-rate markers (Formula 4) skipped: no fault order");
        } else if (in->speed_hz) {
            rc = reb__mk_recon(p, 2 + s, in->speed_hz, in->n, phi0 + (size_t)s * nb1, orders[s], "input.speed_hz",
                               s ? "marker_sets/bearing" : "marker_sets/shaft", s ? 4 : 3);
        } else if ((rc = reb__mk_constant(in->rpm / 60.0, orders[s], in->n, fs, &p->mk[2 + s], &p->mk_n[2 + s])) ==
                   REB_OK) {
            p->mk_order[2 + s] = orders[s];
            p->mk_have[2 + s] = 1;
        }
    }
    free(phi0);
    phi0 = NULL;
    if (rc == REB_OK && tl_speed) rc = reb__mk_speed(p, tl_speed, in->n, orders, "tacholess speed", &phi0, &tl_sum);
    for (int s = 0; rc == REB_OK && s < 2 && tl_speed; s++) {
        if (isnan(orders[s]))
            reb__note(p, "bearing-rate markers from the vibration's speed skipped: no fault order");
        else
            rc = reb__mk_recon(p, 4 + s, tl_speed, in->n, phi0 + (size_t)s * nb1, orders[s], "tacholess speed", NULL,
                               s ? 4 : 3);
    }
    free(phi0);
    free(tl_speed);
    if (rc) return rc;

    /* The mean shaft speed: the speed array, the constant speed, the speed from the vibration, else
     * the markers. */
    if (in->speed_hz) {
        R->mean_shaft_hz = speed_sum / (double)in->n;
        R->mean_shaft_source = "speed";
    } else if (!isnan(in->rpm)) {
        R->mean_shaft_hz = in->rpm / 60.0;
        R->mean_shaft_source = "rpm";
    } else if (R->has_tacholess) {
        R->mean_shaft_hz = tl_sum / (double)in->n;
        R->mean_shaft_source = "vibration";
    }
    for (int s = 0; s < 2 && isnan(R->mean_shaft_hz); s++) {
        if (!p->mk_have[s] || p->mk_n[s] < 2) continue;
        const double *t = p->mk[s];
        size_t m = p->mk_n[s];
        if (!(t[m - 1] > t[0])) return reb__error(REB_EINVAL, "%s markers do not increase", reb__set_labels[s]);
        R->mean_shaft_hz = (double)(m - 1) / p->mk_order[s] / (t[m - 1] - t[0]);
        R->mean_shaft_source = s ? "tacho markers" : "pregenerated markers";
    }

    /* Per set: the speed from the markers (Fig. 19) and the errors against the truth. */
    for (int s = 0; s < REB__NSET; s++) {
        if (!p->mk_have[s]) continue;
        reb_pipeline_set *S = &p->sets[R->n_sets++];
        const double *t = p->mk[s];
        const size_t m = p->mk_n[s];
        const double mo = p->mk_order[s];
        S->kind = (reb_pipeline_set_kind)s;
        S->label = reb__set_labels[s];
        S->markers = m;
        S->marker_order = mo;
        S->mean_shaft_hz = NAN;
        if (m < 2) return reb__error(REB_EINVAL, "%s markers: %zu found, at least 2 are needed", S->label, m);
        double *mid = reb__malloc_array(m - 1, sizeof *mid), *hz = reb__malloc_array(m - 1, sizeof *hz);
        rc = mid && hz ? reb_marker_speed(t, m, mo, mid, hz) : REB_ENOMEM;
        char group[64];
        snprintf(group, sizeof group, "marker_sets/%s", S->label);
        if (rc == REB_OK)
            rc = reb__table1(p, group, "markers", "marker times", m, NULL, NULL, NULL, 0.0, "t_s", "s", t);
        if (rc == REB_OK)
            rc = reb__table1(p, group, "speed", "shaft speed from the markers: 1 / (order interval) at each "
                             "interval's midpoint", m - 1, "t_s", "s", mid, 0.0, "shaft_hz", "Hz", hz);
        free(mid);
        free(hz);
        if (rc) return rc == REB_ENOMEM && !reb_last_error()[0] ? reb__error(rc, "out of memory") : rc;
        S->mean_shaft_hz = (double)(m - 1) / mo / (t[m - 1] - t[0]);
        if (in->true_speed_hz) {
            reb_marker_compare cmp;
            int same = !isnan(order) && fabs(mo - order) < 1e-9 * order;
            if ((rc = reb__markers_compare_mt(t, m, mo, in->true_speed_hz, in->n, fs, same ? in->impact_times_s : NULL,
                                              same ? in->n_impacts : 0, p->threads, &cmp)))
                return reb__error_context(rc, "%s markers: ", S->label);
            S->has_speed_error = 1;
            S->speed_rms_error_hz = cmp.speed_rms_hz;
            S->speed_max_error_hz = cmp.speed_max_hz;
            S->timing_compared = cmp.n_timing;
            S->timing_mean_error_s = cmp.timing_mean_s;
            S->timing_rms_error_s = cmp.timing_rms_s;
            S->timing_max_error_s = cmp.timing_max_s;
        }
    }
    return REB_OK;
}

/* ---- fault-class evidence (docs/diagnose.md) ---- */

/* The class of a fault kind (ball2, 2 x BSF, is the rolling-element class). */
static int reb__class_of(reb_fault_kind k)
{
    switch (k) {
    case REB_FAULT_OUTER: return REB_DIAG_OUTER;
    case REB_FAULT_INNER: return REB_DIAG_INNER;
    case REB_FAULT_CAGE: return REB_DIAG_CAGE;
    default: return REB_DIAG_BALL;
    }
}

/* Diagnosis of amp[nb] (bin df, axis units in which the shaft rate is shaft_rate; fault_axis: the
 * fault frequency in those units, NaN = none): the classes of the bearing and the fault's comb. A
 * spectrum too short for the usable range is noted and left undiagnosed. */
static int reb__diagnose(reb_pipeline *p, const double *amp, size_t nb, double df, double shaft_rate,
                         double fault_axis, double f_max, reb_pipeline_diagnosis *D)
{
    memset(D, 0, sizeof *D);
    if (!p->cfg.diagnose.enable) return REB_OK;
    if (!(isfinite(shaft_rate) && shaft_rate > 0.0)) {
        reb__note(p, "diagnosis skipped: no shaft speed (markers, a tacho, a speed array or an rpm)");
        return REB_OK;
    }
    reb_diag_config c = p->cfg.diagnose.cfg;
    c.shaft_rate = shaft_rate;
    if (c.f_max == 0.0) c.f_max = f_max;
    reb_diag *d = NULL;
    int rc = reb_diag_create(&d, nb, df, &c);
    if (rc == REB_EINVAL && strstr(reb_last_error(), "usable range")) {
        reb__note(p, "diagnosis skipped: the spectrum holds too few bins below the usable limit");
        reb_clear_error();
        return REB_OK;
    }
    if (rc) return rc;
    const reb_pipeline_config *k = &p->cfg;
    if (k->diagnose.has_bearing || k->fault.has_bearing) {
        reb_bearing_orders o;
        const reb_bearing_geometry *g = k->diagnose.has_bearing ? &k->diagnose.bearing : &k->fault.bearing;
        if (!(rc = reb_bearing_orders_compute(g, &o)) && !(rc = reb_diag_execute(d, amp, &o, &D->classes)))
            D->has_classes = 1;
    }
    if (!rc && isfinite(fault_axis) && fault_axis > 0.0) {
        /* the class comb of the fault's kind, when the classes are those of the fault's bearing */
        const int same = k->fault.has_bearing && (!k->diagnose.has_bearing ||
                                                  memcmp(&k->diagnose.bearing, &k->fault.bearing, sizeof k->fault.bearing) == 0);
        if (D->has_classes && same) {
            D->fault_comb = D->classes.comb[reb__class_of(k->fault.kind)];
        } else {
            D->fault_comb = (reb_diag_comb){fault_axis, c.harmonics, 0.0, 0, 0};
        }
        if (!(rc = reb_diag_comb_score(d, amp, &D->fault_comb, &D->fault))) {
            D->has_fault_comb = 1;
            D->fault_threshold = -log10(c.alpha);
            D->fault_detected = D->fault.score > D->fault_threshold;
        }
    }
    reb_diag_destroy(d);
    if (!rc) D->done = 1;
    return rc;
}

/* ---- pre-whitening and band selection, before the envelope ---- */

/* The pre-whitened record (a float32 copy of n' samples) in *esig, and/or the envelope's band from
 * the kurtogram of the envelope's record; p->env is the envelope of the run either way. */
static int reb__step_band(reb_pipeline *p, const reb__samples *sig, reb__samples *esig)
{
    reb_pipeline_report *R = &p->rep;
    const size_t n1 = R->samples_used, nw = R->samples;
    const double fs = p->cfg.fs_hz;
    int rc = REB_OK;
    p->env = p->cfg.envelope;
    *esig = *sig;
    if (p->cfg.prewhiten) {
        /* the whole record (the order tracking reads up to its last marker), in the work buffer,
         * which reb__run sized for it */
        if (p->white_cap < nw) {
            reb__big_free(p->white);
            p->white_cap = 0;
            if (!(p->white = reb__big_alloc(nw * sizeof *p->white))) return REB_ENOMEM;
            p->white_cap = nw;
        }
        reb__rfft *t = NULL;
        if ((rc = reb__rfft_create(&t, nw, p->threads))) return rc;
        reb__sigsrc S = {*sig};
        reb__fill_record(p, &S, nw, p->buf);
        rc = reb__prewhiten_buf(t, p->buf, p->threads);
        reb__rfft_destroy(t);
        if (rc) return rc;
        for (size_t i = 0; i < nw; i++) p->white[i] = (float)p->buf[i];
        esig->x = NULL;
        esig->xf = p->white;
        R->prewhitened = 1;
        reb__advance(p, (double)nw, "pre-whitening");
    }
    if (p->cfg.band.select != REB_PIPELINE_BAND_KURTOGRAM) return REB_OK;
    const size_t cap = p->cfg.band.max_samples ? p->cfg.band.max_samples : (size_t)1 << 21;
    const size_t m = n1 < cap ? n1 : cap;
    const unsigned most = reb_kurtogram_max_levels(m);
    if (most == 0) return reb__error(REB_EINVAL, "band.select: %zu samples are too few for a kurtogram (at least 256)", m);
    reb_kurtogram_config kc = reb_kurtogram_config_default(m, fs);
    kc.levels = p->cfg.band.levels ? p->cfg.band.levels : (most < 7 ? most : 7);
    kc.criterion = p->cfg.band.criterion;
    const double lp = p->cfg.envelope.lp_hz;
    kc.min_bw_hz = isnan(p->cfg.band.min_bw_hz) ? 2.0 * lp : p->cfg.band.min_bw_hz;
    kc.f_lo_hz = isnan(p->cfg.band.f_lo_hz) ? lp : p->cfg.band.f_lo_hz;
    kc.f_hi_hz = isnan(p->cfg.band.f_hi_hz) ? fs / 2.56 : p->cfg.band.f_hi_hz;
    kc.es_max_hz = lp;
    reb_kurtogram *k = NULL;
    if ((rc = reb_kurtogram_create(&k, &kc))) return reb__error_context(rc, "band: ");
    reb__sigsrc S = {*esig};
    reb__fill_record(p, &S, m, p->buf);
    reb_kurtogram_band b;
    rc = reb_kurtogram_execute(k, p->buf, &b);
    if (rc == REB_OK) {
        reb_results_table t;
        reb_results_column cols[REB_KURTOGRAM_TABLE_COLUMNS];
        reb_kurtogram_table(k, &t, cols);
        rc = reb__table(p, &t);
    }
    reb_kurtogram_destroy(k);
    if (rc) return rc == REB_ENODATA ? reb__error_context(rc, "band: ") : rc;
    R->band.kurtogram = 1;
    R->band.criterion = kc.criterion;
    R->band.levels = kc.levels;
    R->band.samples = m;
    R->band.min_bw_hz = kc.min_bw_hz;
    R->band.f_lo_hz = kc.f_lo_hz;
    R->band.f_hi_hz = kc.f_hi_hz;
    R->band.chosen = b;
    /* an edge at DC or Nyquist is no filter */
    p->env.hp_hz = b.lo_hz > 0.0 ? b.lo_hz : 0.0;
    p->env.bp_hi_hz = b.hi_hz < 0.5 * fs * (1.0 - 1e-9) ? b.hi_hz : 0.0;
    if (p->env.lp_hz > 0.0 && p->env.lp_hz >= 0.5 * fs) p->env.lp_hz = 0.0;
    reb__advance(p, (double)m, "band selection");
    return REB_OK;
}

/* ---- step 2-3: the time record ---- */

/* The mask's dominant resonance (report fields mask_peak_*): the largest bin above DC and the
 * contiguous bins around it within 10 dB of it. */
static void reb__mask_peak(const double *mask, size_t nm, double dfm, reb_pipeline_report *R)
{
    size_t k = nm > 1 ? 1 : 0, lo, hi;
    for (size_t i = 1; i < nm; i++)
        if (mask[i] > mask[k]) k = i;
    const double thr = mask[k] * pow(10.0, -10.0 / 20.0);
    for (lo = k; lo > 1 && mask[lo - 1] >= thr; lo--) {}
    for (hi = k; hi + 1 < nm && mask[hi + 1] >= thr; hi++) {}
    R->mask_peak_hz = (double)k * dfm;
    R->mask_peak_lo_hz = (double)lo * dfm;
    R->mask_peak_hi_hz = (double)hi * dfm;
}

/* A line's sharpness numbers from a measurement (order.h). */
static void reb__line_sharpness(reb_pipeline_line *L, const reb_sharpness *sh)
{
    L->sharpness = sh->sharpness;
    L->sharpness_peak = sh->f_peak;
    L->peak_to_mean = sh->peak_to_mean;
    L->noise_floor = sh->floor;
    L->floor_threshold = sh->floor_threshold;
    L->above_floor = sh->above_floor;
}

/* Item of the notes: the fundamental of a marker set's envelope order spectrum (what: "shaft
 * markers") whose largest bin near the fault order is not above the band's noise floor. */
static void reb__floor_note(reb_pipeline *p, const char *what, const reb_pipeline_line *L, const char *unit)
{
    if (!L || L->above_floor || !isfinite(L->sharpness)) return;
    char t[sizeof p->note_text[0]];
    snprintf(t, sizeof t,
             "%s: no fault line at 1x: the largest bin near %.4g %s (at %.4g %s) is %.3g x the noise floor (flanks' "
             "median), below the threshold %.3g; its peak and sharpness describe noise",
             what, L->nominal, unit, L->sharpness_peak, unit,
             L->noise_floor > 0.0 ? L->peak_amplitude / L->noise_floor : INFINITY, L->floor_threshold);
    reb__note(p, t);
}

/* Fault lines of an envelope spectrum amp[nb] (bin df Hz), each with its sharpness. */
static int reb__lines(reb_pipeline *p, const double *amp, size_t nb, double df)
{
    reb_pipeline_report *R = &p->rep;
    const reb_line_config *lc = &p->cfg.fault.lines;
    reb_line *ln = calloc(lc->harmonics, sizeof *ln);
    if (!(p->env_lines = calloc(lc->harmonics, sizeof *p->env_lines)) || !ln) {
        free(ln);
        return reb__error(REB_ENOMEM, "out of memory (fault lines)");
    }
    int rc = reb_lines_find(amp, nb, df, &R->fault_hz, 1, lc, ln);
    if (rc) {
        free(ln);
        return reb__error_context(rc, "fault lines: ");
    }
    for (size_t h = 0; h < lc->harmonics; h++) {
        if (ln[h].bin >= nb) break; /* beyond the spectrum: the rest too */
        reb_pipeline_line *L = &p->env_lines[R->envelope.n_lines++];
        L->harmonic = ln[h].harmonic;
        L->nominal = ln[h].f_nominal;
        L->found = 1;
        L->peak = ln[h].f_peak;
        L->interpolated = ln[h].f_interp;
        L->amplitude = ln[h].amplitude;
        L->prominence = ln[h].prominence;
        L->sharpness = L->sharpness_peak = L->peak_to_mean = L->noise_floor = L->floor_threshold = NAN;
        L->peak_amplitude = NAN;
        L->above_floor = 0;
        reb_sharpness sh;
        rc = reb_sharpness_measure(amp, nb, df, L->nominal, p->cfg.order.sharpness_band_order * R->mean_shaft_hz, df, &sh);
        if (rc == REB_ENOMEM) break;
        if (rc == REB_OK) {
            reb__line_sharpness(L, &sh);
            L->peak_amplitude = sh.amplitude;
        } else {
            reb_clear_error();
            rc = REB_OK;
        }
    }
    free(ln);
    if (rc) return rc;
    /* no note for the Hz spectrum: under a fluctuating speed its fundamental is rarely above the
     * floor (that is why orders are tracked); above_floor says it */
    R->envelope.lines = p->env_lines;
    return REB_OK;
}

typedef struct {
    reb_pipeline *p;
    const char *group;
    double step;
} reb__hookctx;

static int reb__emit_envelope(void *ctx, const double *env, size_t n)
{
    const reb__hookctx *h = ctx;
    if (!(h->p->cfg.arrays & REB_PIPELINE_ENVELOPE)) return REB_OK;
    return reb__table1(h->p, NULL, "envelope", "envelope: band-selected, |analytic signal|, low-passed, mean removed",
                       n, "t_s", "s", NULL, h->step, "envelope", h->p->unit, env);
}

static int reb__emit_order_signal(void *ctx, const double *x, size_t n)
{
    const reb__hookctx *h = ctx;
    if (!(h->p->cfg.arrays & REB_PIPELINE_ORDER_SIGNAL)) return REB_OK;
    return reb__table1(h->p, h->group, "order_signal", "the signal at equal shaft-angle steps (angle from the first "
                       "marker)", n, "angle_rev", "rev", NULL, h->step, "value", h->p->unit, x);
}

static int reb__step_time(reb_pipeline *p, const reb_pipeline_input *in, reb__envchain *ch, const reb__samples *sig,
                          const reb__samples *esig)
{
    reb_pipeline_report *R = &p->rep;
    const size_t n1 = R->samples_used, nb = n1 / 2 + 1;
    const double fs = p->cfg.fs_hz, df = fs / (double)n1;
    reb__rfft *ft = reb__envchain_rfft(ch);
    reb__sigsrc S = {*sig};
    int rc;
    /* Sec. 3.1: the full-resolution spectrum, in the work buffer */
    reb__fill_record(p, &S, n1, p->buf);
    double sum_w = reb__window_apply(p->cfg.spectrum.window, p->buf, n1, p->amp, p->threads);
    reb__rfft_forward_amplitude(ft, p->buf, sum_w, p->amp, p->threads);
    if ((rc = reb__table1(p, NULL, "spectrum", "one-sided amplitude spectrum of the record", nb, "f_hz", "Hz", NULL, df,
                          "amplitude", p->unit, p->amp)))
        return rc;
    reb__advance(p, (double)n1, "spectrum");

    /* Sec. 3.1.1: the spectral mask of the base pulse trimmed to the mean impact period */
    if (in->pulse) {
        double period = p->cfg.mask.period_s;
        R->mask_period_source = "given";
        if (isnan(period) && in->n_impacts >= 2) {
            period = (in->impact_times_s[in->n_impacts - 1] - in->impact_times_s[0]) / (double)(in->n_impacts - 1);
            R->mask_period_source = "impacts";
        } else if (isnan(period) && isfinite(R->fault_hz) && R->fault_hz > 0.0) {
            period = 1.0 / R->fault_hz;
            R->mask_period_source = "fault frequency";
        }
        if (isnan(period)) {
            reb__note(p, "spectral mask skipped: no impact period (true impacts or a fault frequency)");
            R->mask_period_source = "";
        } else {
            size_t nm = reb_mask_len(period, fs);
            double dfm = 0.0;
            double *mask = reb__malloc_array(nm ? nm : 1, sizeof *mask), *binned = reb__malloc_array(nm ? nm : 1, sizeof *binned);
            rc = mask && binned ? reb_mask_compute(in->pulse, in->n_pulse, fs, period, mask, &dfm) : REB_ENOMEM;
            if (rc == REB_OK)
                rc = reb_mask_compare(mask, nm, dfm, p->amp, nb, df, p->cfg.mask.bands, p->cfg.mask.n_bands,
                                      p->cfg.mask.floor_db, binned, &R->mask);
            if (rc == REB_OK) {
                reb_results_column c[2] = {{"mask", p->unit, mask}, {"signal_binned", p->unit, binned}};
                reb_results_table t = {NULL, "mask", "spectrum of the base pulse trimmed to the mean impact period, and "
                                       "the signal's spectrum summed into its bins", nm, "f_hz", "Hz", NULL, 0.0, dfm, 2, c};
                rc = reb__table(p, &t);
            }
            if (rc == REB_OK) reb__mask_peak(mask, nm, dfm, R);
            free(mask);
            free(binned);
            if (rc) return rc == REB_ENOMEM && !reb_last_error()[0] ? reb__error(rc, "out of memory (mask)")
                                                                   : reb__error_context(rc, "spectral mask: ");
            R->has_mask = 1;
            R->mask_period_s = period;
            R->mask_resolution_hz = dfm;
            R->mask_samples = (size_t)llround(period * fs);
            reb__transform(p, "mask", R->mask_samples, NULL);
        }
    } else {
        reb__note(p, "spectral mask skipped: no base pulse");
    }

    if (p->cfg.spectrum.welch_segment) {
        size_t seg = p->cfg.spectrum.welch_segment, nw = seg / 2 + 1, segs = 0;
        if (seg > in->n)
            return reb__error(REB_EINVAL, "spectrum.welch_segment: %zu samples is longer than the record (%zu)", seg, in->n);
        reb_welch_config wc = reb_welch_config_default(seg, fs);
        if (p->cfg.spectrum.window != REB_WINDOW_NONE) wc.window = p->cfg.spectrum.window;
        reb_welch *w = NULL;
        double *wamp = reb__malloc_array(nw, sizeof *wamp);
        rc = wamp ? reb_welch_create(&w, &wc) : REB_ENOMEM;
        if (rc == REB_OK) rc = reb__welch_samples(w, sig, in->n, wamp, &segs);
        reb_welch_destroy(w);
        if (rc == REB_OK)
            rc = reb__table1(p, NULL, "spectrum_welch", "Welch average of amplitude spectra (50 % overlap)", nw, "f_hz",
                             "Hz", NULL, fs / (double)seg, "amplitude", p->unit, wamp);
        free(wamp);
        if (rc) return rc;
        R->has_welch = 1;
        R->welch_segment = seg;
        R->welch_segments = segs;
        R->welch_bin_hz = fs / (double)seg;
        reb__transform(p, "welch segment", seg, NULL);
    }

    /* Sec. 3.1.2: envelope, envelope spectrum, fault lines (of the pre-whitened record with
     * prewhiten = 1) */
    reb__hookctx hk = {p, NULL, 1.0 / fs};
    reb__env_hooks hooks = {NULL, reb__emit_envelope, &hk};
    reb__sigsrc ES = {*esig};
    reb__source src = {reb__signal_fill, &ES};
    if ((rc = reb__envchain_run(ch, &src, p->buf, p->amp, p->threads, &hooks))) return rc;
    if ((rc = reb__table1(p, NULL, "envelope_spectrum", "one-sided amplitude spectrum of the envelope", nb, "f_hz", "Hz",
                          NULL, df, "amplitude", p->unit, p->amp)))
        return rc;
    double hi = p->cfg.envelope.lp_hz > 0.0 ? p->cfg.envelope.lp_hz : 0.5 * fs;
    size_t k;
    double v;
    if (reb_spectrum_peak(p->amp, nb, df, 2.0 * df, hi, &k, &v) == REB_OK) {
        R->envelope.has_strongest = 1;
        R->envelope.strongest_hz = (double)k * df;
        R->envelope.strongest_amplitude = v;
    } else {
        reb_clear_error();
    }
    if (isfinite(R->fault_hz) && R->fault_hz > 0.0 && (rc = reb__lines(p, p->amp, nb, df))) return rc;
    const double lp = p->env.lp_hz > 0.0 ? p->env.lp_hz : 0.5 * fs;
    if ((rc = reb__diagnose(p, p->amp, nb, df, R->mean_shaft_hz, R->fault_hz, 0.8 * lp, &R->diagnosis)))
        return reb__error_context(rc, "diagnosis of the envelope spectrum: ");
    reb__advance(p, 4.0 * (double)n1, "envelope");
    return REB_OK;
}

/* ---- step 4: order tracking per marker set ---- */

static int reb__step_set(reb_pipeline *p, reb_pipeline_set *S, const reb__samples *sig, size_t n)
{
    /* sig: the record the order tracking resamples (the pre-whitened one with prewhiten = 1) */
    const reb_pipeline_report *R = &p->rep;
    const int s = (int)S->kind;
    const double *t = p->mk[s];
    const size_t m_used = S->cycles_used + 1;
    char group[64], stage[96];
    snprintf(group, sizeof group, "marker_sets/%s", S->label);
    snprintf(stage, sizeof stage, "order tracking: %s markers", S->label);
    reb_order_config oc = reb_order_config_default(p->cfg.fs_hz, S->marker_order, R->mean_shaft_hz);
    oc.resample.samples_per_cycle = S->samples_per_cycle;
    oc.resample.interp = p->cfg.order.interp;
    oc.resample.map = p->cfg.order.map;
    oc.resample.antialias_hz = p->cfg.order.antialias_hz;
    oc.resample.antialias_order = p->cfg.order.antialias_order;
    oc.env = p->env;
    oc.env.window = p->cfg.spectrum.window;
    reb_resampler *rs = NULL;
    reb__envchain *ch = NULL;
    reb_envelope_config ec;
    double spr;
    /* one scratch for every set's resampler (made once: fresh memory is costly to fault in) */
    if (!p->rs_scratch && !(p->rs_scratch = reb__big_alloc(reb__resampler_scratch_len(p->threads) * sizeof(double))))
        return reb__error_context(REB_ENOMEM, "%s order tracking: ", S->label);
    int rc = reb__resampler_create(&rs, &oc.resample, n, t, m_used, p->threads, p->rs_scratch);
    if (rc == REB_OK) rc = reb__order_envelope_config(&oc, S->angle_samples, &ec, &spr);
    if (rc == REB_OK && (rc = reb__envchain_create(&ch, &ec, p->threads, p->keep)))
        reb__error_context(rc, "order envelope (cut-offs %g / %g order, %g samples/rev): ", ec.hp_hz, ec.lp_hz, spr);
    if (rc == REB_OK) rc = reb__resampler_prepare(rs, sig, p->threads);
    if (rc == REB_OK) {
        reb__transform(p, s == 0 ? "angle record: pregenerated" : s == 1 ? "angle record: tacho"
                          : s == 2 ? "angle record: shaft" : "angle record: bearing", S->angle_samples,
                       reb__envchain_rfft(ch));
        struct {
            const reb_resampler *r;
            reb__samples src;
        } rsrc = {rs, *sig};
        reb__source src = {reb__resampler_source_fill, &rsrc};
        reb__hookctx hk = {p, group, 1.0 / spr};
        reb__env_hooks hooks = {reb__emit_order_signal, NULL, &hk};
        rc = reb__envchain_run(ch, &src, p->buf, p->amp, p->threads, &hooks);
    }
    const size_t nb = S->angle_samples / 2 + 1;
    const double df = spr / (double)S->angle_samples;
    if (rc == REB_OK)
        rc = reb__table1(p, group, "order_spectrum", "envelope order spectrum (axis in shaft orders)", nb, "order",
                         "order", NULL, df, "amplitude", p->unit, p->amp);
    reb__envchain_destroy(ch);
    reb_resampler_destroy(rs);
    if (rc) return reb__error_context(rc, "%s order tracking: ", S->label);
    S->order_bin = df;
    S->tracked = 1;
    if (!isnan(R->fault_order)) {
        const unsigned H = p->cfg.fault.lines.harmonics;
        if (!(p->set_lines[s] = calloc(H, sizeof *p->set_lines[s]))) return reb__error(REB_ENOMEM, "out of memory");
        for (unsigned h = 1; h <= H; h++) {
            reb_sharpness sh;
            double c = (double)h * R->fault_order;
            int mrc = reb_sharpness_measure(p->amp, nb, df, c, p->cfg.order.sharpness_band_order, df, &sh);
            if (mrc == REB_ENOMEM) return reb__error_context(mrc, "%s order tracking: ", S->label);
            if (mrc != REB_OK) {
                reb_clear_error();
                break;
            }
            reb_pipeline_line *L = &p->set_lines[s][S->n_fault_orders++];
            L->harmonic = h;
            L->nominal = c;
            L->found = 1;
            L->peak = L->interpolated = sh.f_peak;
            L->amplitude = L->peak_amplitude = sh.amplitude;
            L->prominence = NAN;
            reb__line_sharpness(L, &sh);
        }
        S->fault_orders = p->set_lines[s];
        char what[64];
        snprintf(what, sizeof what, "%s markers", S->label);
        if (S->n_fault_orders) reb__floor_note(p, what, &S->fault_orders[0], "order");
    }
    const double lp = p->env.lp_hz > 0.0 ? p->env.lp_hz : 0.5 * p->cfg.fs_hz;
    if ((rc = reb__diagnose(p, p->amp, nb, df, 1.0, R->fault_order, 0.8 * lp / R->mean_shaft_hz, &p->set_diag[s])))
        return reb__error_context(rc, "diagnosis of the %s order spectrum: ", S->label);
    S->diagnosis = &p->set_diag[s];
    reb__advance(p, 4.0 * (double)S->angle_samples, stage);
    return REB_OK;
}

/* ---- the run ---- */

static int reb__check_input(const reb_pipeline *p, const reb_pipeline_input *in)
{
    if (in->struct_size != sizeof *in)
        return reb__error(REB_EINVAL, "input.struct_size: %zu bytes, this library's reb_pipeline_input has %zu "
                          "(start from reb_pipeline_input_init)", in->struct_size, sizeof *in);
    if ((in->x != NULL) == (in->x_f32 != NULL))
        return reb__error(REB_EINVAL, "input.x: give the signal as doubles (x) or as float32 (x_f32), one of the two");
    if (in->n < 4) return reb__error(REB_EINVAL, "input.n: the signal has %zu samples (need >= 4)", in->n);
    if (in->marker_times_s && in->marker_array)
        return reb__error(REB_EINVAL, "input.marker_times_s: give pre-generated markers as times or as an array, not both");
    if (in->marker_times_s && in->n_marker_times == 0)
        return reb__error(REB_EINVAL, "input.n_marker_times: no pre-generated marker given");
    if (in->speed_hz && !isnan(in->rpm))
        return reb__error(REB_EINVAL, "input.rpm: give a speed array or a constant speed, not both");
    if (!isnan(in->rpm) && !(isfinite(in->rpm) && in->rpm > 0.0 && in->rpm <= 1e7))
        return reb__error(REB_EINVAL, "input.rpm: %g rpm must lie in (0, 1e7]", in->rpm);
    if (!isnan(in->marker_order) && !(isfinite(in->marker_order) && in->marker_order > 0.0 && in->marker_order <= 1e6))
        return reb__error(REB_EINVAL, "input.marker_order: %g must lie in (0, 1e6] (NaN = the fault order)",
                          in->marker_order);
    if (in->pulse && in->n_pulse == 0) return reb__error(REB_EINVAL, "input.n_pulse: the base pulse is empty");
    if (in->n_impacts && !in->impact_times_s) return reb__error(REB_EINVAL, "input.impact_times_s: missing");
    for (size_t i = 0; i < in->n_impacts; i++)
        if (!isfinite(in->impact_times_s[i]))
            return reb__error(REB_EINVAL, "input.impact_times_s: impact %zu is not finite", i);
    (void)p;
    return REB_OK;
}

/* Release each input array the run no longer needs, once. */
static void reb__release(const reb_pipeline_input *in)
{
    if (!in->release) return;
    const double *a[4] = {in->speed_hz, in->tacho, in->marker_array, in->true_speed_hz};
    for (int i = 0; i < 4; i++) {
        int seen = !a[i];
        for (int j = 0; j < i && !seen; j++) seen = a[j] == a[i];
        if (!seen) in->release(in->release_ctx, a[i]);
    }
}

/* The spectrum the verdict is read from (analysis.h, report.verdict): the order spectra follow a
 * varying speed, so a tracked set's wins over the envelope spectrum in Hz - the tacho's, then the
 * pre-generated markers', then the shaft markers of a speed array (not those of a constant rpm,
 * whose order spectrum is the Hz one rescaled), then those of the speed from the vibration. */
static void reb__verdict(reb_pipeline *p)
{
    reb_pipeline_report *R = &p->rep;
    static const reb_pipeline_set_kind pref[4] = {REB_SET_TACHO, REB_SET_PREGENERATED, REB_SET_SHAFT,
                                                  REB_SET_VIBRATION_SHAFT};
    const int speed_array = strcmp(R->mean_shaft_source, "speed") == 0;
    for (int i = 0; i < 4; i++)
        for (size_t k = 0; k < R->n_sets; k++) {
            const reb_pipeline_set *S = &p->sets[k];
            if (S->kind != pref[i] || (S->kind == REB_SET_SHAFT && !speed_array)) continue;
            if (S->tracked && S->diagnosis && S->diagnosis->done && S->diagnosis->has_classes) {
                R->verdict = S->diagnosis;
                R->verdict_set = S;
                return;
            }
        }
    if (R->diagnosis.done && R->diagnosis.has_classes) R->verdict = &R->diagnosis;
}

static int reb__run(reb_pipeline *p, const reb_pipeline_input *in)
{
    reb_pipeline_report *R = &p->rep;
    const double fs = p->cfg.fs_hz;
    int rc = reb__check_input(p, in);
    if (rc) return rc;
    snprintf(p->unit, sizeof p->unit, "%s", in->unit ? in->unit : "");
    const reb__samples sig = {in->x, in->x_f32};
    reb__finjob fj = {sig, in->n};
    if ((rc = reb__par_for(p->threads, (in->n + REB__FBLK - 1) / REB__FBLK, reb__finite_block, &fj))) return rc;

    R->fs_hz = fs;
    R->samples = in->n;
    R->duration_s = (double)in->n / fs;
    R->rpm = in->rpm;
    R->fault_order = p->cfg.fault.order;
    if (p->cfg.fault.has_bearing &&
        (rc = reb_bearing_order(&p->cfg.fault.bearing, p->cfg.fault.kind, &R->fault_order)))
        return reb__error_context(rc, "fault.bearing: ");
    const int have_speed =
        in->marker_times_s || in->marker_array || in->tacho || in->speed_hz || !isnan(in->rpm) || in->tacholess;
    if (!isnan(R->fault_order) && !have_speed)
        return reb__error(REB_EINVAL, "fault.order: a fault order needs speed information (markers, a tacho, a speed "
                          "array or an rpm) to give a fault frequency");
    /* FFT-friendly time record: its first n' samples */
    R->samples_used = p->cfg.fft_exact ? in->n : reb__smooth7_below(in->n);
    while (!p->cfg.fft_exact && R->samples_used % 2) R->samples_used = reb__smooth7_below(R->samples_used - 1);
    R->bin_hz = fs / (double)R->samples_used;
    const reb_envelope_config *E = &p->cfg.envelope;
    R->envelope.hp_hz = E->hp_hz;
    R->envelope.bp_hi_hz = E->bp_hi_hz;
    R->envelope.lp_hz = E->lp_hz;
    R->envelope.filter_order = E->order;
    R->envelope.lp_order = E->lp_order;
    R->envelope.squared = E->kind == REB_ENVELOPE_SQUARED;
    size_t L = R->samples_used;

    if ((rc = reb__cancelled(p, "the marker sets")) || (rc = reb__step_markers(p, in))) return rc;
    reb__release(in);
    R->fault_hz = R->fault_order * R->mean_shaft_hz;
    if (isnan(R->fault_order)) reb__note(p, "fault lines skipped: no fault order (give one, or a bearing and a fault kind)");
    if (!have_speed) reb__note(p, "order tracking skipped: no speed information (markers, a tacho, a speed array or an rpm)");

    /* Plan every set's angle-domain record: whole cycles, c' <= m - 1 of them, 7-smooth */
    for (size_t k = 0; k < R->n_sets; k++) {
        reb_pipeline_set *S = &p->sets[k];
        S->cycles = S->markers - 1;
        S->cycles_used = p->cfg.fft_exact ? S->cycles : reb__smooth7_below(S->cycles);
        size_t spc = p->cfg.order.samples_per_cycle;
        if (!spc) spc = reb_order_auto_spc(p->mk[S->kind], S->cycles_used + 1, fs);
        if (!spc) spc = 8;
        S->samples_per_cycle = spc;
        if (S->cycles_used > SIZE_MAX / spc) return reb__error(REB_ENOMEM, "%s markers: angle record overflows", S->label);
        S->angle_samples = S->cycles_used * spc;
        S->revolutions = (double)S->cycles_used / S->marker_order;
        if (S->angle_samples > L) L = S->angle_samples;
    }
    if (p->cfg.prewhiten && in->n > L) L = in->n; /* the whole record is whitened in the work buffer */
    if ((rc = reb__work(p, L))) return rc;
    p->work_total = p->work_done = 0.0;
    p->work_total = 5.0 * (double)R->samples_used;
    if (p->cfg.prewhiten) p->work_total += (double)in->n;
    if (p->cfg.band.select == REB_PIPELINE_BAND_KURTOGRAM) {
        const size_t cap = p->cfg.band.max_samples ? p->cfg.band.max_samples : (size_t)1 << 21;
        p->work_total += (double)(R->samples_used < cap ? R->samples_used : cap);
    }
    for (size_t k = 0; k < R->n_sets && p->cfg.order.track; k++) p->work_total += 4.0 * (double)p->sets[k].angle_samples;
    reb__advance(p, 0.0, "marker sets");

    reb__samples esig;
    if ((rc = reb__step_band(p, &sig, &esig))) return rc;
    const reb_envelope_config *E2 = &p->env;
    R->envelope.hp_hz = E2->hp_hz;
    R->envelope.bp_hi_hz = E2->bp_hi_hz;
    R->envelope.lp_hz = E2->lp_hz;
    reb_envelope_config ec = p->env;
    ec.n = R->samples_used;
    ec.fs_hz = fs;
    ec.window = p->cfg.spectrum.window;
    reb__envchain *ch = NULL;
    if ((rc = reb__cancelled(p, "the record spectrum"))) return rc;
    if ((rc = reb__envchain_create(&ch, &ec, p->threads, p->keep))) return rc;
    reb__transform(p, "record", R->samples_used, reb__envchain_rfft(ch));
    rc = reb__step_time(p, in, ch, &sig, &esig);
    reb__envchain_destroy(ch);
    if (rc) return rc;
    if (!p->cfg.order.track && R->n_sets) reb__note(p, "order tracking skipped: order.track = 0");
    for (size_t k = 0; k < R->n_sets && isfinite(R->mean_shaft_hz) && p->cfg.order.track; k++)
        if ((rc = reb__cancelled(p, "order tracking")) || (rc = reb__step_set(p, &p->sets[k], &esig, in->n))) return rc;
    reb__verdict(p);
    return REB_OK;
}

int reb_pipeline_run(reb_pipeline *p, const reb_pipeline_input *in)
{
    assert(p && in);
    reb__reset(p);
    reb__pool *bound = reb__pool_bind(p->pool);
    int rc = reb__run(p, in);
    reb__pool_bind(bound);
    if (rc) {
        char msg[512];
        snprintf(msg, sizeof msg, "%s", reb_last_error());
        reb__reset(p);
        reb__error(rc, "%s", msg[0] ? msg : reb_strerror(rc));
    }
    return rc;
}

const reb_pipeline_report *reb_pipeline_report_get(const reb_pipeline *p) { return &p->rep; }

void reb_pipeline_destroy(reb_pipeline *p)
{
    if (!p) return;
    reb__reset(p);
    reb__pool_destroy(p->pool);
    free(p->kept);
    reb__rfft_buf_free(p->buf);
    reb__big_free(p->amp);
    reb__big_free(p->keep);
    reb__big_free(p->rs_scratch);
    reb__big_free(p->white);
    free(p);
}

/* ---- the summary as JSON ---- */

static json_t *reb__jnum(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static void reb__jset(json_t *o, const char *k, json_t *v) { json_object_set_new(o, k, v); }

/* "2^5 x 3^2 x 7" */
static void reb__factors(size_t n, char *buf, size_t cap)
{
    size_t k = 0;
    buf[0] = '\0';
    for (size_t p = 2; n > 1 && k + 1 < cap; p++) {
        if (p * p > n) p = n;
        unsigned e = 0;
        while (n % p == 0) {
            n /= p;
            e++;
        }
        if (!e) continue;
        int w = e > 1 ? snprintf(buf + k, cap - k, "%s%zu^%u", k ? " x " : "", p, e)
                      : snprintf(buf + k, cap - k, "%s%zu", k ? " x " : "", p);
        if (w < 0 || (size_t)w >= cap - k) break;
        k += (size_t)w;
    }
}

static json_t *reb__jlines(const reb_pipeline_line *L, size_t n, int hz)
{
    json_t *a = json_array();
    for (size_t i = 0; i < n; i++) {
        json_t *e = json_object();
        reb__jset(e, "harmonic", json_integer((json_int_t)L[i].harmonic));
        if (hz) {
            reb__jset(e, "nominal_hz", reb__jnum(L[i].nominal));
            reb__jset(e, "peak_hz", reb__jnum(L[i].peak));
            reb__jset(e, "interpolated_hz", reb__jnum(L[i].interpolated));
            reb__jset(e, "amplitude", reb__jnum(L[i].amplitude));
            reb__jset(e, "prominence", reb__jnum(L[i].prominence));
            reb__jset(e, "sharpness", reb__jnum(L[i].sharpness));
            reb__jset(e, "sharpness_peak_hz", reb__jnum(L[i].sharpness_peak));
        } else {
            reb__jset(e, "nominal_order", reb__jnum(L[i].nominal));
            reb__jset(e, "peak_order", reb__jnum(L[i].peak));
            reb__jset(e, "amplitude", reb__jnum(L[i].amplitude));
            reb__jset(e, "sharpness", reb__jnum(L[i].sharpness));
            reb__jset(e, "peak_to_mean", reb__jnum(L[i].peak_to_mean));
        }
        reb__jset(e, "noise_floor", reb__jnum(L[i].noise_floor));
        reb__jset(e, "floor_threshold", reb__jnum(L[i].floor_threshold));
        reb__jset(e, "above_floor", json_boolean(L[i].above_floor));
        json_array_append_new(a, e);
    }
    return a;
}

static json_t *reb__jcomb(const reb_diag_comb *c, const reb_diag_comb_result *r, int hz)
{
    json_t *o = json_object();
    reb__jset(o, hz ? "f1_hz" : "f1_order", reb__jnum(c->f1));
    reb__jset(o, "harmonics", json_integer(c->harmonics));
    if (c->sidebands) {
        reb__jset(o, hz ? "sideband_spacing_hz" : "sideband_spacing_order", reb__jnum(c->f_mod));
        reb__jset(o, "sidebands", json_integer(c->sidebands));
    }
    reb__jset(o, "score", reb__jnum(r->score));
    reb__jset(o, "slip", reb__jnum(r->slip));
    reb__jset(o, "statistic", reb__jnum(r->statistic));
    reb__jset(o, "members", json_integer((json_int_t)r->n_members));
    reb__jset(o, "slip_cells", json_integer((json_int_t)r->n_slips));
    json_t *a = json_array();
    for (size_t i = 0; i < r->n_lines; i++) {
        const reb_diag_line *l = &r->lines[i];
        json_t *e = json_object();
        reb__jset(e, "harmonic", json_integer(l->harmonic));
        reb__jset(e, "sideband", json_integer(l->sideband));
        reb__jset(e, hz ? "position_hz" : "position_order", reb__jnum(l->position));
        reb__jset(e, hz ? "found_hz" : "found_order", reb__jnum(l->f_found));
        reb__jset(e, "amplitude", reb__jnum(l->amplitude));
        reb__jset(e, "floor", reb__jnum(l->floor));
        reb__jset(e, "ratio", reb__jnum(l->ratio));
        reb__jset(e, "log10_p", reb__jnum(l->log10_p));
        json_array_append_new(a, e);
    }
    reb__jset(o, "lines", a);
    return o;
}

/* The diagnosis of one spectrum (diagnose.h). */
static json_t *reb__jdiag(const reb_pipeline *p, const reb_pipeline_diagnosis *D, int hz)
{
    json_t *o = json_object();
    reb__jset(o, "alpha", reb__jnum(p->cfg.diagnose.cfg.alpha));
    if (D->has_classes) {
        const reb_diag_report *C = &D->classes;
        reb__jset(o, "verdict", json_string(reb_diag_class_name(C->verdict)));
        reb__jset(o, "verdict_label", json_string(reb_diag_class_label(C->verdict)));
        reb__jset(o, "threshold", reb__jnum(C->threshold));
        json_t *cl = json_object();
        for (int k = 0; k < REB_DIAG_NCLASSES; k++) {
            json_t *c = reb__jcomb(&C->comb[k], &C->cls[k], hz);
            reb__jset(c, "tested", json_boolean(C->tested[k]));
            reb__jset(cl, reb_diag_class_name(k), c);
        }
        reb__jset(o, "classes", cl);
    }
    if (D->has_fault_comb) {
        json_t *f = reb__jcomb(&D->fault_comb, &D->fault, hz);
        reb__jset(f, "threshold", reb__jnum(D->fault_threshold));
        reb__jset(f, "detected", json_boolean(D->fault_detected));
        reb__jset(o, "fault_comb", f);
    }
    reb__jset(o, "score_definition",
              json_string("score = -log10 P, P = min(1, N_cells Q_M(T)): T the comb's line evidence (-ln p per member: "
                          "the largest bin of its slip cell against its median floor, Rayleigh noise model) without "
                          "its strongest line, Q_M its exact null, N_cells the slip cells searched (docs/diagnose.md); "
                          "verdict: the largest class score above -log10(alpha / classes tested)"));
    return o;
}

static json_t *reb__summary(const reb_pipeline *p, json_t *js)
{
    const reb_pipeline_report *R = &p->rep;
    reb__jset(js, "fs_hz", reb__jnum(R->fs_hz));
    reb__jset(js, "samples", json_integer((json_int_t)R->samples));
    reb__jset(js, "samples_used", json_integer((json_int_t)R->samples_used));
    reb__jset(js, "duration_s", reb__jnum(R->duration_s));
    reb__jset(js, "fault_order", reb__jnum(R->fault_order));
    reb__jset(js, "mean_shaft_hz", reb__jnum(R->mean_shaft_hz));
    reb__jset(js, "mean_shaft_source", json_string(R->mean_shaft_source));
    if (!isnan(R->rpm)) reb__jset(js, "rpm", reb__jnum(R->rpm));
    reb__jset(js, "fault_hz", reb__jnum(R->fault_hz));
    char def[1024];
    double b = p->cfg.order.sharpness_band_order;
    snprintf(def, sizeof def,
             "sum of amplitude^2 over the bins within one bin of the line (the largest bin within +/- %g order of h x "
             "fault order; envelope spectrum: +/- %g x mean shaft speed of h x fault frequency), divided by that sum "
             "over the whole +/- %g band; 1 = all energy in the line. It is the share within one bin, and a bin is "
             "1 / record length: a line whose phase wanders against the markers (impact jitter) reads lower as the "
             "record grows with the markers unchanged. noise_floor = median amplitude over the band; above_floor = "
             "the largest bin is at least floor_threshold x noise_floor (a noise maximum exceeds it with probability "
             "0.01); when false, peak and sharpness describe noise, not a line", b, b, b);
    reb__jset(js, "sharpness_definition", json_string(def));
    if (R->has_welch) {
        json_t *w = json_object();
        reb__jset(w, "segment", json_integer((json_int_t)R->welch_segment));
        reb__jset(w, "segments", json_integer((json_int_t)R->welch_segments));
        reb__jset(w, "bin_hz", reb__jnum(R->welch_bin_hz));
        reb__jset(js, "welch", w);
    }
    json_t *e = json_object();
    reb__jset(e, "hp_hz", reb__jnum(R->envelope.hp_hz));
    reb__jset(e, "band_hi_hz", reb__jnum(R->envelope.bp_hi_hz));
    reb__jset(e, "lp_hz", reb__jnum(R->envelope.lp_hz));
    reb__jset(e, "filter_order", json_integer(R->envelope.filter_order));
    reb__jset(e, "squared", json_boolean(R->envelope.squared));
    reb__jset(e, "bin_hz", reb__jnum(R->bin_hz));
    if (R->envelope.has_strongest) {
        reb__jset(e, "strongest_hz", reb__jnum(R->envelope.strongest_hz));
        reb__jset(e, "strongest_amplitude", reb__jnum(R->envelope.strongest_amplitude));
    }
    if (isfinite(R->fault_hz)) reb__jset(e, "fault_lines", reb__jlines(R->envelope.lines, R->envelope.n_lines, 1));
    if (R->diagnosis.done) reb__jset(e, "diagnosis", reb__jdiag(p, &R->diagnosis, 1));
    reb__jset(js, "envelope", e);
    json_t *bd = json_object();
    reb__jset(bd, "selection", json_string(R->band.kurtogram ? "kurtogram" : "fixed"));
    reb__jset(bd, "lo_hz", reb__jnum(R->envelope.hp_hz));
    reb__jset(bd, "hi_hz", reb__jnum(R->envelope.bp_hi_hz > 0.0 ? R->envelope.bp_hi_hz : 0.5 * R->fs_hz));
    if (R->band.kurtogram) {
        const reb_kurtogram_band *kb = &R->band.chosen;
        reb__jset(bd, "criterion", json_string(R->band.criterion == REB_KURTOGRAM_KURTOSIS ? "kurtosis" : "envelope"));
        reb__jset(bd, "levels", json_integer(R->band.levels));
        reb__jset(bd, "samples", json_integer((json_int_t)R->band.samples));
        reb__jset(bd, "min_bw_hz", reb__jnum(R->band.min_bw_hz));
        reb__jset(bd, "lo_limit_hz", reb__jnum(R->band.f_lo_hz));
        reb__jset(bd, "hi_limit_hz", reb__jnum(R->band.f_hi_hz > 0.0 ? R->band.f_hi_hz : 0.5 * R->fs_hz));
        reb__jset(bd, "fc_hz", reb__jnum(kb->fc_hz));
        reb__jset(bd, "bw_hz", reb__jnum(kb->bw_hz));
        reb__jset(bd, "level", reb__jnum(kb->level));
        reb__jset(bd, "value", reb__jnum(kb->kurtosis));
        reb__jset(bd, "definition",
                  json_string(R->band.criterion == REB_KURTOGRAM_KURTOSIS
                                  ? "fast kurtogram (Antoni 2007): kurtosis of the complex envelope of each band of the "
                                    "1/3-binary tree; the largest within the limits"
                                  : "fast kurtogram tree (Antoni 2007) with the envelope-spectrum criterion (the kurtosis "
                                    "of the squared envelope's spectrum up to lp_hz, block-normalised; 0 for noise): "
                                    "the largest within the limits"));
    }
    reb__jset(js, "band", bd);
    reb__jset(js, "prewhitened", json_boolean(R->prewhitened));
    if (R->has_mask) {
        json_t *m = json_object();
        reb__jset(m, "period_s", reb__jnum(R->mask_period_s));
        reb__jset(m, "period_source", json_string(R->mask_period_source));
        reb__jset(m, "samples", json_integer((json_int_t)R->mask_samples));
        reb__jset(m, "resolution_hz", reb__jnum(R->mask_resolution_hz));
        reb__jset(m, "peak_hz", reb__jnum(R->mask_peak_hz));
        json_t *pb = json_array();
        json_array_append_new(pb, reb__jnum(R->mask_peak_lo_hz));
        json_array_append_new(pb, reb__jnum(R->mask_peak_hi_hz));
        reb__jset(m, "peak_band_hz", pb);
        reb__jset(m, "bins_compared", json_integer((json_int_t)R->mask.n_compared));
        reb__jset(m, "bands", json_integer((json_int_t)R->mask.n_bands_found));
        reb__jset(m, "offset_db", reb__jnum(R->mask.offset_db));
        reb__jset(m, "mean_deviation_db", reb__jnum(R->mask.mean_dev_db));
        reb__jset(m, "max_deviation_db", reb__jnum(R->mask.max_dev_db));
        reb__jset(m, "max_difference_db", reb__jnum(R->mask.max_diff_db));
        reb__jset(m, "correlation_db", reb__jnum(R->mask.corr_db));
        reb__jset(js, "mask", m);
    }
    if (R->has_tacholess) {
        const reb_tacholess_report *T = &R->tacholess;
        json_t *o = json_object();
        reb__jset(o, "order", reb__jnum(R->tacholess_order));
        reb__jset(o, "window_s", reb__jnum(T->window_s));
        reb__jset(o, "hop_s", reb__jnum(T->hop_s));
        reb__jset(o, "frames", json_integer((json_int_t)T->n_frames));
        reb__jset(o, "analysis_rate_hz", reb__jnum(T->fs_analysis_hz));
        reb__jset(o, "band_top_hz", reb__jnum(T->f_max_hz));
        reb__jset(o, "bandwidth_hz", reb__jnum(T->bandwidth_hz));
        reb__jset(o, "mean_rpm", reb__jnum(T->mean_rpm));
        reb__jset(o, "min_rpm", reb__jnum(T->min_rpm));
        reb__jset(o, "max_rpm", reb__jnum(T->max_rpm));
        reb__jset(o, "ridge_score", reb__jnum(T->ridge_score));
        reb__jset(o, "frames_at_limit", json_integer((json_int_t)T->frames_at_limit));
        reb__jset(o, "span_lo_s", reb__jnum(T->span_lo_s));
        reb__jset(o, "span_hi_s", reb__jnum(T->span_hi_s));
        if (R->tacholess_has_error) {
            reb__jset(o, "rms_error_pct", reb__jnum(R->tacholess_error.rms_pct));
            reb__jset(o, "max_error_pct", reb__jnum(R->tacholess_error.max_pct));
            reb__jset(o, "mean_error_pct", reb__jnum(R->tacholess_error.mean_pct));
            reb__jset(o, "span_rms_error_pct", reb__jnum(R->tacholess_span_error.rms_pct));
            reb__jset(o, "span_max_error_pct", reb__jnum(R->tacholess_span_error.max_pct));
        }
        reb__jset(js, "tacholess", o);
    }
    json_t *sets = json_object();
    for (size_t k = 0; k < R->n_sets; k++) {
        const reb_pipeline_set *S = &R->sets[k];
        json_t *o = json_object();
        reb__jset(o, "markers", json_integer((json_int_t)S->markers));
        reb__jset(o, "marker_order", reb__jnum(S->marker_order));
        reb__jset(o, "mean_shaft_hz", reb__jnum(S->mean_shaft_hz));
        if (S->has_speed_error) {
            reb__jset(o, "speed_rms_error_hz", reb__jnum(S->speed_rms_error_hz));
            reb__jset(o, "speed_max_error_hz", reb__jnum(S->speed_max_error_hz));
            if (S->timing_compared) {
                reb__jset(o, "timing_mean_error_s", reb__jnum(S->timing_mean_error_s));
                reb__jset(o, "timing_rms_error_s", reb__jnum(S->timing_rms_error_s));
                reb__jset(o, "timing_max_error_s", reb__jnum(S->timing_max_error_s));
                reb__jset(o, "timing_compared", json_integer((json_int_t)S->timing_compared));
            }
        }
        if (S->tracked) {
            reb__jset(o, "samples_per_cycle", json_integer((json_int_t)S->samples_per_cycle));
            reb__jset(o, "cycles", json_integer((json_int_t)S->cycles));
            reb__jset(o, "cycles_used", json_integer((json_int_t)S->cycles_used));
            reb__jset(o, "angle_samples", json_integer((json_int_t)S->angle_samples));
            reb__jset(o, "revolutions", reb__jnum(S->revolutions));
            reb__jset(o, "order_bin", reb__jnum(S->order_bin));
            if (!isnan(R->fault_order)) reb__jset(o, "fault_orders", reb__jlines(S->fault_orders, S->n_fault_orders, 0));
            if (S->diagnosis && S->diagnosis->done) reb__jset(o, "diagnosis", reb__jdiag(p, S->diagnosis, 0));
        }
        reb__jset(sets, S->label, o);
    }
    reb__jset(js, "marker_sets", sets);
    if (R->verdict) {
        /* the verdict's spectrum (report.verdict), its scores at a glance, then all of its numbers */
        const reb_diag_report *C = &R->verdict->classes;
        json_t *d = json_object(), *sc = json_object();
        reb__jset(d, "spectrum", json_string(R->verdict_set ? R->verdict_set->label : "envelope"));
        reb__jset(d, "axis", json_string(R->verdict_set ? "order" : "Hz"));
        reb__jset(d, "shaft_hz", reb__jnum(R->mean_shaft_hz));
        reb__jset(d, "verdict", json_string(reb_diag_class_name(C->verdict)));
        reb__jset(d, "verdict_label", json_string(reb_diag_class_label(C->verdict)));
        reb__jset(d, "threshold", reb__jnum(C->threshold));
        for (int k = 0; k < REB_DIAG_NCLASSES; k++)
            reb__jset(sc, reb_diag_class_name(k), C->tested[k] ? reb__jnum(C->cls[k].score) : json_null());
        reb__jset(d, "scores", sc);
        json_t *all = reb__jdiag(p, R->verdict, R->verdict_set == NULL);
        json_object_update_missing(d, all);
        json_decref(all);
        reb__jset(js, "diagnosis", d);
    }
    json_t *tr = json_array();
    for (size_t i = 0; i < R->n_transforms; i++) {
        char f[128];
        reb__factors(R->transforms[i].n, f, sizeof f);
        json_t *o = json_object();
        reb__jset(o, "what", json_string(R->transforms[i].what));
        reb__jset(o, "n", json_integer((json_int_t)R->transforms[i].n));
        reb__jset(o, "factors", json_string(f));
        json_array_append_new(tr, o);
    }
    reb__jset(js, "transforms", tr);
    json_t *notes = json_array();
    for (size_t i = 0; i < R->n_notes; i++) json_array_append_new(notes, json_string(R->notes[i]));
    reb__jset(js, "notes", notes);
    reb__jset(js, "rebsim_version", json_string(reb_version()));
    return js;
}

int reb_pipeline_summary_json(const reb_pipeline *p, const char *input_json, char **out)
{
    assert(p && out);
    *out = NULL;
    json_t *js = NULL;
    if (input_json) {
        json_error_t err;
        js = json_loads(input_json, 0, &err);
        if (!js || !json_is_object(js)) {
            json_decref(js);
            return reb__error(REB_EINVAL, "summary: the input description is not a JSON object (%s)", err.text);
        }
    } else if (!(js = json_object())) {
        return reb__error(REB_ENOMEM, "out of memory (summary)");
    }
    reb__summary(p, js);
    char *text = json_dumps(js, JSON_INDENT(2) | JSON_REAL_PRECISION(12) | JSON_PRESERVE_ORDER);
    json_decref(js);
    if (!text) return reb__error(REB_ENOMEM, "out of memory (summary)");
    size_t len = strlen(text);
    char *s = malloc(len + 2);
    if (!s) {
        free(text);
        return reb__error(REB_ENOMEM, "out of memory (summary)");
    }
    memcpy(s, text, len);
    memcpy(s + len, "\n", 2);
    free(text); /* jansson's allocator is malloc: its text is freed here, ours by reb_free */
    *out = s;
    return REB_OK;
}
