/* Evaluation spec: JSON parsing, validation, and the dataset spec that generates its examples
 * (include/rebsim/evaluate.h; keys in docs/diagnose.md).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <ctype.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "evaluate/evaluate_internal.h"
#include "rebsim/envelope.h"
#include "rebsim/error.h"
#include "rebsim/kurtogram.h"

#define MAX_REPETITIONS 1000000

static int fail(const char *path, const char *reason) { return reb__error(REB_EINVAL, "spec: %s: %s", path, reason); }

static int dataset_param(const char *name)
{
    for (int p = 0; p < REB__P_COUNT; p++)
        if (strcmp(reb__ds_param_name(p), name) == 0) return p;
    return -1;
}

double reb__eval_param_value(const reb_ds_params *q, int p)
{
    switch (p) {
    case REB__P_FS_HZ: return q->fs_hz;
    case REB__P_DURATION_S: return q->duration_s;
    case REB__P_SPEED: return q->speed_kind;
    case REB__P_SHAFT_HZ: return q->shaft_hz;
    case REB__P_FM_AMP_HZ: return q->fm_amp_hz;
    case REB__P_FM_RATE_HZ: return q->fm_rate_hz;
    case REB__P_FM_PHASE_RAD: return q->fm_phase_rad;
    case REB__P_END_HZ: return q->end_hz;
    case REB__P_RANDOM_SPREAD_HZ: return q->random_spread_hz;
    case REB__P_RANDOM_BW_HZ: return q->random_bw_hz;
    case REB__P_ORDER: return q->order;
    case REB__P_JITTER: return q->jitter;
    case REB__P_START_PHASE: return q->start_phase;
    case REB__P_SNR_DB: return q->snr_db;
    case REB__P_SEVERITY: return q->severity;
    case REB__P_AMP_SCATTER: return q->amp_scatter;
    case REB__P_LOAD_ZONE_DEPTH: return q->load_zone_depth;
    case REB__P_PULSE: return (double)q->pulse_index;
    case REB__P_PULSE_MODE: return q->pulse_mode;
    case REB__P_AMP_MODE: return q->amp_mode;
    case REB__P_BACKGROUND_GAIN: return q->background_gain;
    default: return NAN;
    }
}

void reb__eval_chunk_name(char *buf, size_t len, size_t chunk) { snprintf(buf, len, "eval-%06zu.csv", chunk); }

static int number_in(const json_t *v, const char *path, double lo, double hi, double *out)
{
    if (!json_is_number(v)) return fail(path, "must be a number");
    double x = json_number_value(v);
    if (!(x >= lo && x <= hi)) {
        char why[96];
        snprintf(why, sizeof why, "%g is outside [%g, %g]", x, lo, hi);
        return fail(path, why);
    }
    *out = x;
    return REB_OK;
}

static int count_in(const json_t *v, const char *path, double lo, double hi, size_t *out)
{
    double x = 0.0;
    if (!json_is_integer(v)) return fail(path, "must be an integer");
    int rc = number_in(v, path, lo, hi, &x);
    if (!rc) *out = (size_t)x;
    return rc;
}

static int parse_pipeline(const json_t *j, size_t k, reb__eval_pipeline *p)
{
    static const char *const keys[] = {"name", "band", "criterion", "hp_hz", "bp_hi_hz", "lp_hz", "prewhiten",
                                       "order_tracking", "levels", "reference", "comment", NULL};
    char path[64], sub[96];
    snprintf(path, sizeof path, "pipelines[%zu]", k);
    if (!json_is_object(j)) return fail(path, "must be an object");
    int rc = reb__ds_check_keys(j, path, keys);
    if (rc) return rc;
    const json_t *v = json_object_get(j, "name");
    snprintf(sub, sizeof sub, "%s.name", path);
    if (!json_is_string(v)) return fail(sub, "needed: a name (letter, then letters, digits, '_')");
    const char *name = json_string_value(v);
    size_t len = strlen(name);
    int ok = len >= 1 && len < sizeof p->name && isalpha((unsigned char)name[0]);
    for (size_t i = 0; ok && i < len; i++) ok = isalnum((unsigned char)name[i]) || name[i] == '_';
    if (!ok) return fail(sub, "must be a letter, then letters, digits or '_', at most 31");
    snprintf(p->name, sizeof p->name, "%s", name);
    const reb_envelope_config ec = reb_envelope_config_default(0, 1.0);
    p->hp_hz = ec.hp_hz;
    p->bp_hi_hz = ec.bp_hi_hz;
    p->lp_hz = ec.lp_hz;
    v = json_object_get(j, "band");
    snprintf(sub, sizeof sub, "%s.band", path);
    if (v) {
        const char *b = json_is_string(v) ? json_string_value(v) : "";
        if (strcmp(b, "auto") == 0) p->band_auto = 1;
        else if (strcmp(b, "fixed") != 0) return fail(sub, "must be \"fixed\" or \"auto\" (the kurtogram's)");
    }
    const char *fk[] = {"hp_hz", "bp_hi_hz", "lp_hz"};
    double *fd[] = {&p->hp_hz, &p->bp_hi_hz, &p->lp_hz};
    for (int i = 0; i < 3; i++) {
        v = json_object_get(j, fk[i]);
        snprintf(sub, sizeof sub, "%s.%s", path, fk[i]);
        if (v && (rc = number_in(v, sub, 0.0, 1e7, fd[i]))) return rc;
    }
    p->criterion = REB_KURTOGRAM_ENVELOPE_SPECTRUM;
    v = json_object_get(j, "criterion");
    snprintf(sub, sizeof sub, "%s.criterion", path);
    if (v) {
        const char *cr = json_is_string(v) ? json_string_value(v) : "";
        if (strcmp(cr, "kurtosis") == 0) p->criterion = REB_KURTOGRAM_KURTOSIS;
        else if (strcmp(cr, "envelope") != 0) return fail(sub, "must be \"envelope\" (the envelope spectrum's kurtosis) or \"kurtosis\" (Antoni's)");
        if (!p->band_auto) return fail(sub, "only with \"band\": \"auto\"");
    }
    if (p->band_auto && (json_object_get(j, "hp_hz") || json_object_get(j, "bp_hi_hz")))
        return fail(path, "hp_hz and bp_hi_hz are for a fixed band (the kurtogram chooses the band)");
    const char *bk[] = {"prewhiten", "order_tracking"};
    int *bd[] = {&p->prewhiten, &p->order_tracking};
    for (int i = 0; i < 2; i++) {
        v = json_object_get(j, bk[i]);
        snprintf(sub, sizeof sub, "%s.%s", path, bk[i]);
        if (v && !json_is_boolean(v)) return fail(sub, "must be true or false");
        *bd[i] = v && json_is_true(v);
    }
    v = json_object_get(j, "levels");
    snprintf(sub, sizeof sub, "%s.levels", path);
    size_t lv = 0;
    if (v && (rc = count_in(v, sub, 1, REB_KURTOGRAM_MAX_LEVELS, &lv))) return rc;
    p->levels = (unsigned)lv;
    v = json_object_get(j, "reference");
    snprintf(sub, sizeof sub, "%s.reference", path);
    if (v && (!json_is_string(v) || !json_string_value(v)[0] || strlen(json_string_value(v)) >= sizeof p->reference))
        return fail(sub, "must be the name of another pipeline, or \"none\"");
    if (v) snprintf(p->reference, sizeof p->reference, "%s", json_string_value(v));
    return REB_OK;
}

/* The reference of pipeline k (evaluate.h, reb_eval_spec_reference): the named one, or by default
 * for a kurtogram band the fixed-band pipeline of the same pre-whitening and order tracking (else
 * the one without pre-whitening), for a pre-whitened fixed band the plain fixed band of the same
 * order tracking; -1 = none. */
static int resolve_reference(reb_eval_spec *s, size_t k)
{
    reb__eval_pipeline *p = &s->pipes[k];
    char sub[64];
    snprintf(sub, sizeof sub, "pipelines[%zu].reference", k);
    p->ref = -1;
    if (strcmp(p->reference, "none") == 0) return REB_OK;
    if (p->reference[0]) {
        for (size_t i = 0; i < s->n_pipes; i++)
            if (strcmp(s->pipes[i].name, p->reference) == 0) p->ref = (int)i;
        if (p->ref < 0) return fail(sub, "names no pipeline of the spec");
        if ((size_t)p->ref == k) return fail(sub, "names the pipeline itself");
        return REB_OK;
    }
    if (!p->band_auto && !p->prewhiten) return REB_OK;
    for (int pass = 0; pass < 2 && p->ref < 0; pass++) {
        const int pw = pass == 0 && p->band_auto ? p->prewhiten : 0;
        for (size_t i = 0; i < s->n_pipes && p->ref < 0; i++) {
            const reb__eval_pipeline *q = &s->pipes[i];
            if (i != k && !q->band_auto && q->prewhiten == pw && q->order_tracking == p->order_tracking) p->ref = (int)i;
        }
    }
    return REB_OK;
}

/* A dataset spec error about a class's params is about the grid: name it so. */
static int dataset_error(int rc)
{
    const char *m = reb_last_error();
    const char *pats[] = {"classes[0].params.", "classes[1].params."};
    for (int i = 0; i < 2; i++) {
        const char *at = strstr(m, pats[i]);
        if (at) {
            char buf[1024];
            snprintf(buf, sizeof buf, "%.*sgrid.%s", (int)(at - m), m, at + strlen(pats[i]));
            return reb__error(rc, "%s", buf);
        }
    }
    return rc;
}

static int parse_root(reb_eval_spec *s, json_t *root, const char *base_dir)
{
    static const char *const keys[] = {"seed", "repetitions", "chunk_examples", "pulses", "background", "bearing",
                                       "fault", "params", "grid", "pipelines", "detector", "roc", "comment", NULL};
    int rc;
    if (!json_is_object(root)) return fail("(top level)", "must be an object");
    if ((rc = reb__ds_check_keys(root, "", keys))) return rc;
    const json_t *v = json_object_get(root, "repetitions");
    if (!v) return fail("repetitions", "needed: the repetitions per grid point (>= 2)");
    if ((rc = count_in(v, "repetitions", 2, MAX_REPETITIONS, &s->reps))) return rc;
    s->chunk = 16;
    v = json_object_get(root, "chunk_examples");
    if (v && (rc = count_in(v, "chunk_examples", 1, 1e6, &s->chunk))) return rc;

    /* grid: dataset parameters, each a non-empty list */
    const json_t *grid = json_object_get(root, "grid");
    if (grid && !json_is_object(grid)) return fail("grid", "must be an object of parameter: [values]");
    const json_t *params = json_object_get(root, "params");
    if (params && !json_is_object(params)) return fail("params", "must be an object");
    int in_grid[REB__P_COUNT] = {0};
    const char *key;
    json_t *x;
    char sub[128];
    if (grid) {
        json_object_foreach((json_t *)grid, key, x) {
            snprintf(sub, sizeof sub, "grid.%s", key);
            int p = dataset_param(key);
            if (p < 0) return fail(sub, "not a model parameter (docs/dataset.md)");
            if (p == REB__P_SEVERITY) return fail(sub, "severity is fixed (the healthy examples are severity 0): give it in params");
            if (!json_is_array(x) || json_array_size(x) == 0) return fail(sub, "must be a non-empty list of values");
            in_grid[p] = 1;
        }
    }
    if (params) {
        json_object_foreach((json_t *)params, key, x) {
            snprintf(sub, sizeof sub, "params.%s", key);
            int p = dataset_param(key);
            if (p >= 0 && in_grid[p]) return fail(sub, "also in grid");
            if (json_is_array(x) || (json_is_object(x) && json_object_get(x, "grid")))
                return fail(sub, "a grid belongs in the grid key");
        }
    }
    s->n_grid = 0;
    for (int p = 0; p < REB__P_COUNT; p++)
        if (in_grid[p]) {
            if (s->n_grid == REB_EVAL_MAX_GRID_PARAMS) return fail("grid", "at most 8 parameters");
            s->grid_param[s->n_grid++] = p;
        }

    /* the fault's order: the params' (or the grid's), else the bearing's */
    if (!json_object_get(root, "bearing") && !(params && json_object_get(params, "order")) &&
        !(grid && json_object_get(grid, "order")))
        return fail("params.order", "needed: the fault's order (events per shaft revolution), or a \"bearing\"");

    /* the dataset: "fault" and its severity-0 twin "healthy", the grid in each class's params */
    v = json_object_get(root, "fault");
    const char *fault = "outer";
    if (v) {
        if (!json_is_string(v)) return fail("fault", "must be a fault name (outer, inner, ball, ball2, cage)");
        fault = json_string_value(v);
        if (strcmp(fault, "healthy") == 0) return fail("fault", "must be a fault (the healthy examples are made too)");
    }
    json_t *ds = json_object();
    json_t *classes = json_array();
    json_t *cf = json_object(), *ch = json_object();
    json_t *gf = grid ? json_deep_copy(grid) : json_object();
    json_t *gh = grid ? json_deep_copy(grid) : json_object();
    if (!ds || !classes || !cf || !ch || !gf || !gh) {
        json_decref(ds);
        json_decref(classes);
        json_decref(cf);
        json_decref(ch);
        json_decref(gf);
        json_decref(gh);
        return reb__error(REB_ENOMEM, "out of memory");
    }
    json_object_set_new(ds, "seed", json_integer(1));
    v = json_object_get(root, "seed");
    if (v) json_object_set(ds, "seed", (json_t *)v);
    json_object_set_new(ds, "chunk_examples", json_integer((json_int_t)s->chunk));
    const char *pass[] = {"pulses", "background", "bearing", "params"};
    for (int i = 0; i < 4; i++)
        if ((v = json_object_get(root, pass[i]))) json_object_set(ds, pass[i], (json_t *)v);
    json_object_set_new(gh, "severity", json_real(0.0));
    json_object_set_new(cf, "name", json_string("fault"));
    json_object_set_new(cf, "fault", json_string(fault));
    json_object_set_new(cf, "params", gf);
    json_object_set_new(ch, "name", json_string("healthy"));
    json_object_set_new(ch, "fault", json_string(fault));
    json_object_set_new(ch, "params", gh);
    json_array_append_new(classes, cf);
    json_array_append_new(classes, ch);
    json_object_set_new(ds, "classes", classes);
    /* examples: N P per class, P known only once parsed: parse with 1 example first */
    json_object_set_new(cf, "examples", json_integer(1));
    json_object_set_new(ch, "examples", json_integer(1));
    char *text = json_dumps(ds, JSON_COMPACT);
    reb_dataset_spec *probe = NULL;
    rc = text ? reb_dataset_spec_parse(&probe, text, base_dir) : reb__error(REB_ENOMEM, "out of memory");
    free(text);
    if (rc) {
        json_decref(ds);
        return dataset_error(rc);
    }
    s->grid_points = probe->classes[0].grid_points;
    reb_dataset_spec_destroy(probe);
    if (s->grid_points > MAX_REPETITIONS * 100 / s->reps) {
        json_decref(ds);
        return fail("grid", "too many grid points x repetitions");
    }
    json_object_set_new(cf, "examples", json_integer((json_int_t)(s->reps * s->grid_points)));
    json_object_set_new(ch, "examples", json_integer((json_int_t)(s->reps * s->grid_points)));
    text = json_dumps(ds, JSON_COMPACT);
    json_decref(ds);
    rc = text ? reb_dataset_spec_parse(&s->ds, text, base_dir) : reb__error(REB_ENOMEM, "out of memory");
    free(text);
    if (rc) return dataset_error(rc);

    /* every grid point must have noise or a background: a healthy example of neither is all zeros */
    for (size_t g = 0; g < s->grid_points; g++) {
        reb_ds_params q;
        if ((rc = reb_dataset_example_params(s->ds, g, &q))) return rc;
        if (!isfinite(q.snr_db) && !(s->ds->has_background && q.background_gain > 0.0))
            return fail("params.snr_db", "needed at every grid point (or a background): without noise a healthy "
                                         "example is all zeros");
    }

    /* pipelines */
    const json_t *pl = json_object_get(root, "pipelines");
    if (!pl) return fail("pipelines", "needed: a list of detection pipelines");
    if (!json_is_array(pl) || json_array_size(pl) == 0 || json_array_size(pl) > REB_EVAL_MAX_PIPELINES)
        return fail("pipelines", "must be a list of 1..8 pipelines");
    s->n_pipes = json_array_size(pl);
    for (size_t k = 0; k < s->n_pipes; k++) {
        if ((rc = parse_pipeline(json_array_get(pl, k), k, &s->pipes[k]))) return rc;
        for (size_t i = 0; i < k; i++)
            if (strcmp(s->pipes[i].name, s->pipes[k].name) == 0) {
                snprintf(sub, sizeof sub, "pipelines[%zu].name", k);
                return fail(sub, "used twice");
            }
    }
    for (size_t k = 0; k < s->n_pipes; k++)
        if ((rc = resolve_reference(s, k))) return rc;

    /* detector */
    s->harmonics = 5;
    s->tol_rel = 0.02;
    s->alpha = 0.01;
    const json_t *det = json_object_get(root, "detector");
    if (det) {
        static const char *const dkeys[] = {"harmonics", "tol_rel", "alpha", "comment", NULL};
        if (!json_is_object(det)) return fail("detector", "must be an object");
        if ((rc = reb__ds_check_keys(det, "detector", dkeys))) return rc;
        size_t h = s->harmonics;
        if ((v = json_object_get(det, "harmonics")) && (rc = count_in(v, "detector.harmonics", 2, 12, &h))) return rc;
        s->harmonics = (unsigned)h;
        if ((v = json_object_get(det, "tol_rel")) && (rc = number_in(v, "detector.tol_rel", 0.0, 0.19, &s->tol_rel)))
            return rc;
        if ((v = json_object_get(det, "alpha")) && (rc = number_in(v, "detector.alpha", 1e-12, 0.5, &s->alpha)))
            return rc;
    }
    s->threshold = -log10(s->alpha);

    /* the ROC grid point */
    s->roc_point = s->grid_points / 2;
    const json_t *roc = json_object_get(root, "roc");
    if (roc) {
        if (!json_is_object(roc)) return fail("roc", "must be an object of grid parameter: value");
        double want[REB__P_COUNT];
        int given[REB__P_COUNT] = {0};
        json_object_foreach((json_t *)roc, key, x) {
            snprintf(sub, sizeof sub, "roc.%s", key);
            int p = dataset_param(key);
            if (p < 0 || !in_grid[p]) return fail(sub, "not a grid parameter");
            if (!json_is_number(x)) return fail(sub, "must be one of the grid's values");
            want[p] = json_number_value(x);
            given[p] = 1;
        }
        size_t found = s->grid_points;
        for (size_t g = 0; g < s->grid_points && found == s->grid_points; g++) {
            reb_ds_params q;
            reb_dataset_example_params(s->ds, g, &q);
            int match = 1;
            for (int p = 0; p < REB__P_COUNT; p++)
                if (given[p] && fabs(reb__eval_param_value(&q, p) - want[p]) > 1e-9 * fmax(1.0, fabs(want[p]))) match = 0;
            if (match) found = g;
        }
        if (found == s->grid_points) return fail("roc", "no grid point has these values");
        s->roc_point = found;
    }
    return REB_OK;
}

int reb_eval_spec_parse(reb_eval_spec **out, const char *json_text, const char *base_dir)
{
    *out = NULL;
    json_error_t jerr;
    json_t *root = json_loads(json_text, JSON_REJECT_DUPLICATES, &jerr);
    if (!root) return reb__error(REB_EFORMAT, "spec: line %d column %d: %s", jerr.line, jerr.column, jerr.text);
    reb_eval_spec *s = calloc(1, sizeof *s);
    int rc = s ? parse_root(s, root, base_dir) : reb__error(REB_ENOMEM, "out of memory");
    if (!rc && !(s->canonical = json_dumps(root, JSON_SORT_KEYS | JSON_COMPACT)))
        rc = reb__error(REB_ENOMEM, "out of memory");
    json_decref(root);
    if (rc) {
        reb_eval_spec_destroy(s);
        return rc;
    }
    *out = s;
    return REB_OK;
}

int reb_eval_spec_load(reb_eval_spec **out, const char *path)
{
    *out = NULL;
    char *text;
    int rc = reb__ds_read_file(path, "spec", &text);
    if (rc) return rc;
    /* relative file names in the spec are relative to its folder */
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    rc = reb_eval_spec_parse(out, text, dir);
    free(text);
    return rc;
}

void reb_eval_spec_destroy(reb_eval_spec *s)
{
    if (!s) return;
    reb_dataset_spec_destroy(s->ds);
    free(s->canonical);
    free(s);
}

size_t reb_eval_spec_repetitions(const reb_eval_spec *s) { return s->reps; }
size_t reb_eval_spec_grid_points(const reb_eval_spec *s) { return s->grid_points; }
size_t reb_eval_spec_examples(const reb_eval_spec *s) { return 2 * s->reps * s->grid_points; }
size_t reb_eval_spec_chunk(const reb_eval_spec *s) { return s->chunk; }
size_t reb_eval_spec_pipelines(const reb_eval_spec *s) { return s->n_pipes; }
const char *reb_eval_spec_pipeline_name(const reb_eval_spec *s, size_t k)
{
    return k < s->n_pipes ? s->pipes[k].name : NULL;
}
double reb_eval_spec_threshold(const reb_eval_spec *s) { return s->threshold; }
int reb_eval_spec_reference(const reb_eval_spec *s, size_t k) { return k < s->n_pipes ? s->pipes[k].ref : -1; }
const char *reb_eval_spec_canonical(const reb_eval_spec *s) { return s->canonical; }
const reb_dataset_spec *reb_eval_spec_dataset(const reb_eval_spec *s) { return s->ds; }

int reb_eval_spec_synthetic(const reb_eval_spec *s)
{
    for (size_t k = 0; k < s->ds->n_pulses; k++)
        if (s->ds->pulses[k].builtin) return 1;
    return 0;
}
