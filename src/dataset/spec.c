/* Dataset spec: JSON parsing, validation and the deterministic draw of example parameters.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "rebsim/bearing.h"
#include "rebsim/error.h"

typedef enum { PT_NUM = 0, PT_ENUM, PT_INT } ptype;

typedef struct {
    const char *name;
    ptype type;
    double lo, hi;
    int lo_open, hi_open;  /* 1: the bound itself is excluded */
    double def;
    const char *const *names; /* PT_ENUM: value names, NULL-terminated, index = value */
} pdesc;

static const char *const speed_names[] = {"constant", "sine", "ramp", "random", NULL};
static const char *const mode_names[] = {"paper", "overlap", NULL};
static const char *const amp_names[] = {"frf", "none", NULL};

/* Ranges are the generator's valid ranges (synth.h, speed.h, impacts.h), checked at parse time so
 * that a spec error names its key instead of failing at example 7,312. */
static const pdesc params[REB__P_COUNT] = {
    [REB__P_FS_HZ] = {"fs_hz", PT_NUM, 0, 1e7, 1, 0, 25000, NULL},
    [REB__P_DURATION_S] = {"duration_s", PT_NUM, 0, 1e6, 1, 0, 1, NULL},
    [REB__P_SPEED] = {"speed", PT_ENUM, 0, 3, 0, 0, 1, speed_names},
    [REB__P_SHAFT_HZ] = {"shaft_hz", PT_NUM, 0, 1e4, 1, 0, 1000.0 / 60.0, NULL},
    [REB__P_FM_AMP_HZ] = {"fm_amp_hz", PT_NUM, 0, 1e4, 0, 0, 5.5, NULL},
    [REB__P_FM_RATE_HZ] = {"fm_rate_hz", PT_NUM, 0, 1e4, 0, 0, 1, NULL},
    [REB__P_FM_PHASE_RAD] = {"fm_phase_rad", PT_NUM, -1e3, 1e3, 0, 0, 0, NULL},
    [REB__P_END_HZ] = {"end_hz", PT_NUM, 0, 1e4, 0, 0, 20, NULL},
    [REB__P_RANDOM_SPREAD_HZ] = {"random_spread_hz", PT_NUM, 0, 1e4, 0, 0, 2, NULL},
    [REB__P_RANDOM_BW_HZ] = {"random_bw_hz", PT_NUM, 0, 1e4, 1, 0, 1, NULL},
    [REB__P_ORDER] = {"order", PT_NUM, 0, 1e4, 1, 0, NAN, NULL},
    [REB__P_JITTER] = {"jitter", PT_NUM, 0, 1, 0, 1, 0.02, NULL},
    [REB__P_START_PHASE] = {"start_phase", PT_NUM, 0, 1, 0, 1, 0, NULL},
    [REB__P_SNR_DB] = {"snr_db", PT_NUM, -200, 400, 0, 0, NAN, NULL},
    [REB__P_SEVERITY] = {"severity", PT_NUM, 0, 1e9, 0, 0, 1, NULL},
    [REB__P_AMP_SCATTER] = {"amp_scatter", PT_NUM, 0, 100, 0, 0, 0, NULL},
    [REB__P_LOAD_ZONE_DEPTH] = {"load_zone_depth", PT_NUM, 0, 1, 0, 0, 0, NULL},
    [REB__P_PULSE] = {"pulse", PT_INT, 0, 1e6, 0, 0, 0, NULL},
    [REB__P_PULSE_MODE] = {"pulse_mode", PT_ENUM, 0, 1, 0, 0, 0, mode_names},
    [REB__P_AMP_MODE] = {"amp_mode", PT_ENUM, 0, 1, 0, 0, 0, amp_names},
    [REB__P_BACKGROUND_GAIN] = {"background_gain", PT_NUM, 0, 1e9, 0, 0, 1, NULL},
};

const char *reb__ds_param_name(int p) { return (p >= 0 && p < REB__P_COUNT) ? params[p].name : NULL; }
const char *reb__ds_speed_name(int k) { return (k >= 0 && k < 4) ? speed_names[k] : "?"; }
const char *reb__ds_pulse_mode_name(int m) { return (m >= 0 && m < 2) ? mode_names[m] : "?"; }
const char *reb__ds_amp_mode_name(int m) { return (m >= 0 && m < 2) ? amp_names[m] : "?"; }

const char *reb__ds_fault_name(int fault)
{
    if (fault == REB_DS_HEALTHY) return "healthy";
    const char *s = reb_fault_kind_name((reb_fault_kind)fault);
    return s ? s : "?";
}

uint64_t reb_splitmix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

uint64_t reb_dataset_example_seed(uint64_t master_seed, uint64_t i)
{
    return reb_splitmix64(master_seed ^ reb_splitmix64(i));
}

uint64_t reb_dataset_checksum(const float *x, size_t n)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, &x[i], 4);
        /* Little-endian byte order whatever the host: the checksum is a property of the data. */
        for (int b = 0; b < 4; b++) {
            h ^= (u >> (8 * b)) & 0xffu;
            h *= 0x100000001b3ULL;
        }
    }
    return h;
}

/* ---------------------------------------------------------------------------------------------
 * Parsing helpers. path: the JSON location used in messages ("classes[2].params.jitter").
 * ------------------------------------------------------------------------------------------ */

static int fail(const char *path, const char *reason)
{
    return reb__error(REB_EINVAL, "spec: %s: %s", path, reason);
}

int reb__ds_check_keys(const json_t *obj, const char *path, const char *const *allowed)
{
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)obj, key, v) {
        int ok = 0;
        for (const char *const *a = allowed; *a; a++)
            if (strcmp(*a, key) == 0) ok = 1;
        if (!ok) {
            if (path[0])
                return reb__error(REB_EINVAL, "spec: %s.%s: unknown key", path, key);
            return reb__error(REB_EINVAL, "spec: %s: unknown key", key);
        }
    }
    return REB_OK;
}

/* Key path for messages ("classes[2].examples"); a path longer than buf is cut, which only
 * shortens a message. */
static void join(char *buf, size_t len, const char *path, const char *key)
{
    int n = path[0] ? snprintf(buf, len, "%s.%s", path, key) : snprintf(buf, len, "%s", key);
    if (n < 0) buf[0] = '\0';
}

/* A number within the parameter's range. */
static int check_range(const pdesc *d, double v, const char *path)
{
    char why[160];
    if (!isfinite(v)) return fail(path, "must be a finite number");
    int below = d->lo_open ? !(v > d->lo) : !(v >= d->lo);
    int above = d->hi_open ? !(v < d->hi) : !(v <= d->hi);
    if (below || above) {
        snprintf(why, sizeof why, "%.17g is outside %c%g, %g%c", v, d->lo_open ? '(' : '[', d->lo,
                 d->hi, d->hi_open ? ')' : ']');
        return fail(path, why);
    }
    return REB_OK;
}

/* One value of a parameter (element of a fixed/grid/choice). */
static int scalar_value(const pdesc *d, const json_t *j, const char *path, double *out)
{
    if (d->type == PT_ENUM) {
        if (!json_is_string(j)) return fail(path, "must be a name");
        const char *s = json_string_value(j);
        for (size_t k = 0; d->names[k]; k++)
            if (strcmp(d->names[k], s) == 0) {
                *out = (double)k;
                return REB_OK;
            }
        char why[160];
        size_t o = (size_t)snprintf(why, sizeof why, "unknown value '%s' (one of", s);
        for (size_t k = 0; d->names[k] && o < sizeof why; k++)
            o += (size_t)snprintf(why + o, sizeof why - o, " %s", d->names[k]);
        if (o < sizeof why) snprintf(why + o, sizeof why - o, ")");
        return fail(path, why);
    }
    if (d->type == PT_INT) {
        if (!json_is_integer(j)) return fail(path, "must be an integer");
        *out = (double)json_integer_value(j);
        return check_range(d, *out, path);
    }
    if (json_is_null(j) && d == &params[REB__P_SNR_DB]) { /* null = no noise */
        *out = NAN;
        return REB_OK;
    }
    if (!json_is_number(j)) return fail(path, "must be a number");
    *out = json_number_value(j);
    return check_range(d, *out, path);
}

static int value_list(const pdesc *d, const json_t *arr, const char *path, reb__pval *pv)
{
    char sub[256];
    size_t n = json_array_size(arr);
    if (n == 0) return fail(path, "empty list");
    pv->values = reb__malloc_array(n, sizeof(double));
    if (!pv->values) return REB_ENOMEM;
    pv->n = n;
    for (size_t k = 0; k < n; k++) {
        snprintf(sub, sizeof sub, "%s[%zu]", path, k);
        int rc = scalar_value(d, json_array_get(arr, k), sub, &pv->values[k]);
        if (rc) return rc;
    }
    return REB_OK;
}

static int number_field(const json_t *obj, const char *key, const char *path, double *out)
{
    char sub[256];
    join(sub, sizeof sub, path, key);
    json_t *v = json_object_get(obj, key);
    if (!v) return fail(sub, "required");
    if (!json_is_number(v) || !isfinite(json_number_value(v))) return fail(sub, "must be a finite number");
    *out = json_number_value(v);
    return REB_OK;
}

/* A parameter: value | [grid] | {"grid": [...]} | {"choice": [...]} | {"uniform": [a, b]} |
 * {"normal": {"mean": m, "std": s, "min": a, "max": b}}. */
static int parse_pval(int p, const json_t *j, const char *path, reb__pval *pv)
{
    const pdesc *d = &params[p];
    char sub[256];
    int rc;
    free(pv->values);
    memset(pv, 0, sizeof *pv);
    if (json_is_array(j)) {
        pv->kind = REB__V_GRID;
        return value_list(d, j, path, pv);
    }
    if (!json_is_object(j)) {
        pv->kind = REB__V_FIXED;
        return scalar_value(d, j, path, &pv->a);
    }
    if (json_object_size(j) != 1)
        return fail(path, "give exactly one of grid, choice, uniform, normal");
    static const char *const forms[] = {"grid", "choice", "uniform", "normal", NULL};
    if ((rc = reb__ds_check_keys(j, path, forms))) return rc;
    const json_t *v;
    if ((v = json_object_get(j, "grid")) || (v = json_object_get(j, "choice"))) {
        int grid = json_object_get(j, "grid") != NULL;
        join(sub, sizeof sub, path, grid ? "grid" : "choice");
        if (!json_is_array(v)) return fail(sub, "must be a list");
        pv->kind = grid ? REB__V_GRID : REB__V_CHOICE;
        return value_list(d, v, sub, pv);
    }
    if (d->type != PT_NUM) return fail(path, "only a value, a grid or a choice for this parameter");
    if ((v = json_object_get(j, "uniform"))) {
        join(sub, sizeof sub, path, "uniform");
        if (!json_is_array(v) || json_array_size(v) != 2) return fail(sub, "must be [min, max]");
        pv->kind = REB__V_UNIFORM;
        char e[280];
        snprintf(e, sizeof e, "%s[0]", sub);
        if ((rc = scalar_value(d, json_array_get(v, 0), e, &pv->a))) return rc;
        snprintf(e, sizeof e, "%s[1]", sub);
        if ((rc = scalar_value(d, json_array_get(v, 1), e, &pv->b))) return rc;
        if (!(pv->b > pv->a)) return fail(sub, "max must be > min");
        return REB_OK;
    }
    v = json_object_get(j, "normal");
    join(sub, sizeof sub, path, "normal");
    if (!json_is_object(v)) return fail(sub, "must be {\"mean\", \"std\", \"min\", \"max\"}");
    static const char *const nkeys[] = {"mean", "std", "min", "max", NULL};
    if ((rc = reb__ds_check_keys(v, sub, nkeys))) return rc;
    pv->kind = REB__V_NORMAL;
    if ((rc = number_field(v, "mean", sub, &pv->mean)) || (rc = number_field(v, "std", sub, &pv->std)) ||
        (rc = number_field(v, "min", sub, &pv->a)) || (rc = number_field(v, "max", sub, &pv->b)))
        return rc;
    char e[280];
    snprintf(e, sizeof e, "%s.std", sub);
    if (!(pv->std > 0)) return fail(e, "must be > 0");
    snprintf(e, sizeof e, "%s.min", sub);
    if ((rc = check_range(d, pv->a, e))) return rc;
    snprintf(e, sizeof e, "%s.max", sub);
    if ((rc = check_range(d, pv->b, e))) return rc;
    if (!(pv->b > pv->a)) return fail(sub, "max must be > min");
    /* Truncation to [min, max] is sampled by inverting the CDF; a range that holds (numerically)
     * no probability cannot be sampled. */
    double pa = gsl_cdf_ugaussian_P((pv->a - pv->mean) / pv->std);
    double pb = gsl_cdf_ugaussian_P((pv->b - pv->mean) / pv->std);
    double qa = gsl_cdf_ugaussian_Q((pv->a - pv->mean) / pv->std);
    double qb = gsl_cdf_ugaussian_Q((pv->b - pv->mean) / pv->std);
    if (!(pb - pa > 1e-12) && !(qa - qb > 1e-12))
        return fail(sub, "[min, max] holds no probability (more than 7 std from the mean)");
    return REB_OK;
}

static void pval_free(reb__pval *pv)
{
    free(pv->values);
    memset(pv, 0, sizeof *pv);
}

static int pval_copy(reb__pval *dst, const reb__pval *src)
{
    pval_free(dst);
    *dst = *src;
    dst->values = NULL;
    if (src->n) {
        dst->values = reb__malloc_array(src->n, sizeof(double));
        if (!dst->values) return REB_ENOMEM;
        memcpy(dst->values, src->values, src->n * sizeof(double));
    }
    return REB_OK;
}

/* Parse a "params" object into pv[] (only the keys present). */
static int parse_params(const json_t *obj, const char *path, reb__pval *pv, int *given)
{
    char sub[256];
    if (!json_is_object(obj)) return fail(path, "must be an object");
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)obj, key, v) {
        int p = -1;
        for (int k = 0; k < REB__P_COUNT; k++)
            if (strcmp(params[k].name, key) == 0) p = k;
        join(sub, sizeof sub, path, key);
        if (p < 0) return fail(sub, "unknown key");
        int rc = parse_pval(p, v, sub, &pv[p]);
        if (rc) return rc;
        given[p] = 1;
    }
    return REB_OK;
}

static int parse_fault(const json_t *j, const char *path, int *fault)
{
    if (!json_is_string(j)) return fail(path, "must be a name (healthy, outer, inner, ball, ball2, cage)");
    const char *s = json_string_value(j);
    if (strcmp(s, "healthy") == 0) {
        *fault = REB_DS_HEALTHY;
        return REB_OK;
    }
    reb_fault_kind k;
    if (reb_fault_kind_parse(s, &k) != REB_OK) {
        char why[160];
        snprintf(why, sizeof why, "unknown fault '%s' (healthy, outer, inner, ball, ball2, cage)", s);
        return fail(path, why);
    }
    *fault = (int)k;
    return REB_OK;
}

/* Order of a faulty class from its bearing: a catalogue name, or a geometry object
 * {"elements", "element_diameter", "pitch_diameter", "contact_angle_deg"} (bearing.h). */
static int order_from_bearing(const json_t *bearing, int fault, const char *path, double *order)
{
    reb_bearing_geometry geo;
    int rc;
    if (json_is_object(bearing)) {
        static const char *const keys[] = {"elements", "element_diameter", "pitch_diameter",
                                           "contact_angle_deg", NULL};
        if ((rc = reb__ds_check_keys(bearing, path, keys))) return rc;
        char sub[256];
        join(sub, sizeof sub, path, "elements");
        const json_t *ne = json_object_get(bearing, "elements");
        if (!json_is_integer(ne) || json_integer_value(ne) < 1) return fail(sub, "must be an integer >= 1");
        geo.n_elements = (size_t)json_integer_value(ne);
        double deg = 0;
        if ((rc = number_field(bearing, "element_diameter", path, &geo.element_diameter)) ||
            (rc = number_field(bearing, "pitch_diameter", path, &geo.pitch_diameter)))
            return rc;
        if (json_object_get(bearing, "contact_angle_deg") &&
            (rc = number_field(bearing, "contact_angle_deg", path, &deg)))
            return rc;
        geo.contact_angle_rad = deg * 3.14159265358979323846 / 180.0;
        if (reb_bearing_validate(&geo) != REB_OK) {
            char why[200];
            snprintf(why, sizeof why, "invalid geometry (%s)", reb_last_error());
            return fail(path, why);
        }
    } else if (json_is_string(bearing)) {
        const reb_bearing_entry *e;
        if (reb_bearing_lookup(json_string_value(bearing), &e) != REB_OK) {
            char why[200];
            snprintf(why, sizeof why, "unknown bearing '%s'", json_string_value(bearing));
            return fail(path, why);
        }
        geo = e->geometry;
    } else {
        return fail(path, "must be a catalogue name (see 'rebsim bearing --list') or a geometry object");
    }
    if (reb_bearing_order(&geo, (reb_fault_kind)fault, order) != REB_OK) return fail(path, "no order for this fault");
    return REB_OK;
}

static int size_field(const json_t *j, const char *path, size_t min, size_t *out)
{
    char why[64];
    if (!json_is_integer(j)) return fail(path, "must be an integer");
    json_int_t v = json_integer_value(j);
    if (v < (json_int_t)min) {
        snprintf(why, sizeof why, "must be >= %zu", min);
        return fail(path, min == 1 ? "must be > 0" : why);
    }
    *out = (size_t)v;
    return REB_OK;
}

/* One signal source at path sub: "name" (built-in), {"builtin": name} or {"file": path, "fs_hz": r}.
 * file_only: the background, which must be a recording. */
static int parse_source(const json_t *e, const char *sub, const char *base_dir, int file_only,
                        reb__pulse_src *ps)
{
    const char *name = NULL;
    if (json_is_string(e) && !file_only) {
        ps->builtin = 1;
        name = json_string_value(e);
    } else if (json_is_object(e)) {
        static const char *const keys[] = {"builtin", "file", "fs_hz", NULL};
        static const char *const fkeys[] = {"file", "fs_hz", NULL};
        int rc = reb__ds_check_keys(e, sub, file_only ? fkeys : keys);
        if (rc) return rc;
        const json_t *b = json_object_get(e, "builtin"), *f = json_object_get(e, "file");
        if ((b != NULL) == (f != NULL)) return fail(sub, file_only ? "needs \"file\"" : "give exactly one of builtin, file");
        const json_t *v = b ? b : f;
        if (!json_is_string(v) || !json_string_value(v)[0])
            return fail(sub, "builtin/file must be a non-empty string");
        ps->builtin = b != NULL;
        name = json_string_value(v);
        const json_t *fs = json_object_get(e, "fs_hz");
        if (fs) {
            if (!json_is_number(fs) || !(json_number_value(fs) > 0)) {
                char e2[280];
                snprintf(e2, sizeof e2, "%s.fs_hz", sub);
                return fail(e2, "must be > 0");
            }
            ps->fs_hz = json_number_value(fs);
        }
    } else {
        return fail(sub, file_only ? "must be {\"file\": path}" : "must be a built-in name or {\"file\": path}");
    }
    size_t need = strlen(name) + (base_dir ? strlen(base_dir) : 0) + 2;
    ps->name = malloc(need);
    if (!ps->name) return reb__error(REB_ENOMEM, "out of memory");
    if (!ps->builtin && name[0] != '/' && base_dir && base_dir[0])
        snprintf(ps->name, need, "%s/%s", base_dir, name);
    else
        snprintf(ps->name, need, "%s", name);
    return REB_OK;
}

static int parse_pulses(reb_dataset_spec *s, const json_t *arr, const char *base_dir)
{
    char sub[256];
    if (!json_is_array(arr)) return fail("pulses", "must be a list");
    size_t n = json_array_size(arr);
    if (n == 0) return fail("pulses", "empty list");
    s->pulses = reb__calloc_array(n, sizeof *s->pulses);
    if (!s->pulses) return REB_ENOMEM;
    s->n_pulses = n;
    for (size_t k = 0; k < n; k++) {
        snprintf(sub, sizeof sub, "pulses[%zu]", k);
        int rc = parse_source(json_array_get(arr, k), sub, base_dir, 0, &s->pulses[k]);
        if (rc) return rc;
    }
    return REB_OK;
}

/* Resolve the parameters of class c: defaults < spec params < class params (< class order). */
static int parse_class(reb_dataset_spec *s, size_t c, const json_t *cj, const reb__pval *global,
                       const int *global_given, const json_t *spec_bearing, const char *path)
{
    reb__class *cl = &s->classes[c];
    char sub[256];
    int rc;
    static const char *const keys[] = {"name", "fault", "examples", "bearing", "order", "params",
                                       "comment", NULL};
    if (!json_is_object(cj)) return fail(path, "must be an object");
    if ((rc = reb__ds_check_keys(cj, path, keys))) return rc;

    const json_t *v = json_object_get(cj, "fault");
    join(sub, sizeof sub, path, "fault");
    if (!v) return fail(sub, "required");
    if ((rc = parse_fault(v, sub, &cl->fault))) return rc;

    v = json_object_get(cj, "name");
    join(sub, sizeof sub, path, "name");
    if (v) {
        if (!json_is_string(v) || !json_string_value(v)[0] || strlen(json_string_value(v)) >= sizeof cl->name)
            return fail(sub, "must be a non-empty string of at most 31 characters");
        if (strchr(json_string_value(v), ',') || strchr(json_string_value(v), '"'))
            return fail(sub, "must not contain ',' or '\"'");
        snprintf(cl->name, sizeof cl->name, "%s", json_string_value(v));
    } else {
        snprintf(cl->name, sizeof cl->name, "%s", reb__ds_fault_name(cl->fault));
    }
    for (size_t k = 0; k < c; k++)
        if (strcmp(s->classes[k].name, cl->name) == 0) return fail(sub, "duplicate class name");

    if (!s->is_rtf) {
        v = json_object_get(cj, "examples");
        join(sub, sizeof sub, path, "examples");
        if (!v) return fail(sub, "required");
        if ((rc = size_field(v, sub, 1, &cl->examples))) return rc;
    } else {
        cl->examples = 1;
    }

    int given[REB__P_COUNT] = {0};
    for (int p = 0; p < REB__P_COUNT; p++) {
        if (global_given[p]) {
            if ((rc = pval_copy(&cl->p[p], &global[p]))) return rc;
        } else {
            cl->p[p].kind = REB__V_FIXED;
            cl->p[p].a = params[p].def;
        }
    }
    v = json_object_get(cj, "params");
    join(sub, sizeof sub, path, "params");
    if (v && (rc = parse_params(v, sub, cl->p, given))) return rc;
    v = json_object_get(cj, "order");
    if (v) {
        join(sub, sizeof sub, path, "order");
        if (given[REB__P_ORDER]) return fail(sub, "given twice (also in params)");
        if ((rc = parse_pval(REB__P_ORDER, v, sub, &cl->p[REB__P_ORDER]))) return rc;
        given[REB__P_ORDER] = 1;
    }
    if (cl->fault == REB_DS_HEALTHY) {
        /* No impacts: the order is irrelevant; fix it so the table stays meaningful. */
        pval_free(&cl->p[REB__P_ORDER]);
        cl->p[REB__P_ORDER].a = NAN;
    } else if (!given[REB__P_ORDER] && !global_given[REB__P_ORDER]) {
        const json_t *b = json_object_get(cj, "bearing");
        if (b) {
            join(sub, sizeof sub, path, "bearing");
        } else if (spec_bearing) {
            b = spec_bearing;
            snprintf(sub, sizeof sub, "bearing");
        } else {
            join(sub, sizeof sub, path, "order");
            return fail(sub, "needed: give \"order\" or \"bearing\" (class or spec)");
        }
        pval_free(&cl->p[REB__P_ORDER]);
        if ((rc = order_from_bearing(b, cl->fault, sub, &cl->p[REB__P_ORDER].a))) return rc;
    }

    /* Pulse indices must name a pulse of the spec. */
    const reb__pval *pp = &cl->p[REB__P_PULSE];
    for (size_t k = 0; k < (pp->n ? pp->n : 1); k++) {
        double idx = pp->n ? pp->values[k] : pp->a;
        if (idx >= (double)s->n_pulses) {
            join(sub, sizeof sub, path, "params.pulse");
            char why[96];
            snprintf(why, sizeof why, "index %g but the spec has %zu pulse(s)", idx, s->n_pulses);
            return fail(sub, why);
        }
    }
    cl->grid_points = 1;
    for (int p = 0; p < REB__P_COUNT; p++)
        if (cl->p[p].kind == REB__V_GRID) {
            if (cl->grid_points > ((size_t)-1) / cl->p[p].n) return fail(path, "grid too large");
            cl->grid_points *= cl->p[p].n;
        }
    return REB_OK;
}

static int parse_rtf(reb_dataset_spec *s, const json_t *r)
{
    static const char *const keys[] = {"duration_s", "block_s", "window_s", "law", "onset_s",
                                       "severity_start", "severity_end", "steps", "comment", NULL};
    int rc;
    reb__rtf *t = &s->rtf;
    if ((rc = reb__ds_check_keys(r, "run_to_failure", keys))) return rc;
    if ((rc = number_field(r, "duration_s", "run_to_failure", &t->duration_s))) return rc;
    if (!(t->duration_s > 0)) return fail("run_to_failure.duration_s", "must be > 0");
    t->block_s = 1;
    t->window_s = 1;
    t->severity_start = 0.1;
    t->severity_end = 1;
    const char *opt[] = {"block_s", "window_s", "onset_s", "severity_start", "severity_end"};
    double *dst[] = {&t->block_s, &t->window_s, &t->onset_s, &t->severity_start, &t->severity_end};
    for (size_t k = 0; k < 5; k++)
        if (json_object_get(r, opt[k]) && (rc = number_field(r, opt[k], "run_to_failure", dst[k])))
            return rc;
    if (!(t->block_s > 0)) return fail("run_to_failure.block_s", "must be > 0");
    if (!(t->window_s > 0)) return fail("run_to_failure.window_s", "must be > 0");
    if (!(t->onset_s >= 0 && t->onset_s < t->duration_s))
        return fail("run_to_failure.onset_s", "must lie in [0, duration_s)");
    if (!(t->severity_start >= 0)) return fail("run_to_failure.severity_start", "must be >= 0");
    if (!(t->severity_end >= 0)) return fail("run_to_failure.severity_end", "must be >= 0");
    t->failure_s = t->duration_s;
    const json_t *law = json_object_get(r, "law");
    t->law = REB__LAW_LINEAR;
    if (law) {
        const char *ls = json_is_string(law) ? json_string_value(law) : "";
        if (strcmp(ls, "linear") == 0) t->law = REB__LAW_LINEAR;
        else if (strcmp(ls, "exponential") == 0) t->law = REB__LAW_EXPONENTIAL;
        else if (strcmp(ls, "step") == 0) t->law = REB__LAW_STEP;
        else return fail("run_to_failure.law", "must be linear, exponential or step");
    }
    if (t->law == REB__LAW_EXPONENTIAL && !(t->severity_start > 0))
        return fail("run_to_failure.severity_start", "must be > 0 for the exponential law");
    const json_t *st = json_object_get(r, "steps");
    if (t->law == REB__LAW_STEP) {
        if (!json_is_array(st) || json_array_size(st) == 0)
            return fail("run_to_failure.steps", "the step law needs a non-empty list of [t_s, severity]");
        t->n_steps = json_array_size(st);
        t->step_t_s = reb__malloc_array(t->n_steps, sizeof(double));
        t->step_level = reb__malloc_array(t->n_steps, sizeof(double));
        if (!t->step_t_s || !t->step_level) return REB_ENOMEM;
        for (size_t k = 0; k < t->n_steps; k++) {
            char sub[64];
            snprintf(sub, sizeof sub, "run_to_failure.steps[%zu]", k);
            const json_t *e = json_array_get(st, k);
            if (!json_is_array(e) || json_array_size(e) != 2 || !json_is_number(json_array_get(e, 0)) ||
                !json_is_number(json_array_get(e, 1)))
                return fail(sub, "must be [t_s, severity]");
            t->step_t_s[k] = json_number_value(json_array_get(e, 0));
            t->step_level[k] = json_number_value(json_array_get(e, 1));
            if (!(t->step_t_s[k] >= 0 && t->step_t_s[k] <= t->duration_s))
                return fail(sub, "t_s must lie in [0, duration_s]");
            if (k > 0 && !(t->step_t_s[k] > t->step_t_s[k - 1])) return fail(sub, "times must increase");
            if (!(t->step_level[k] >= 0)) return fail(sub, "severity must be >= 0");
        }
    } else if (st) {
        return fail("run_to_failure.steps", "only for the step law");
    }
    return REB_OK;
}

static int parse_root(reb_dataset_spec *s, const json_t *root, const char *base_dir)
{
    static const char *const keys[] = {"seed", "chunk_examples", "pulses", "background", "params",
                                       "bearing", "classes", "run_to_failure", "comment", NULL};
    int rc;
    if (!json_is_object(root)) return fail("(top level)", "must be an object");
    if ((rc = reb__ds_check_keys(root, "", keys))) return rc;

    const json_t *v = json_object_get(root, "seed");
    s->seed = 1;
    if (v) {
        if (!json_is_integer(v) || json_integer_value(v) < 0) return fail("seed", "must be an integer >= 0");
        s->seed = (uint64_t)json_integer_value(v);
    }
    s->chunk = 64;
    v = json_object_get(root, "chunk_examples");
    if (v && (rc = size_field(v, "chunk_examples", 1, &s->chunk))) return rc;

    v = json_object_get(root, "pulses");
    if (v) {
        if ((rc = parse_pulses(s, v, base_dir))) return rc;
    } else {
        json_t *def = json_pack("[s]", "synthetic");
        if (!def) return reb__error(REB_ENOMEM, "out of memory");
        rc = parse_pulses(s, def, base_dir);
        json_decref(def);
        if (rc) return rc;
    }

    v = json_object_get(root, "background");
    if (v && !json_is_null(v)) {
        if ((rc = parse_source(v, "background", base_dir, 1, &s->background))) return rc;
        s->has_background = 1;
    }

    reb__pval global[REB__P_COUNT];
    int given[REB__P_COUNT] = {0};
    memset(global, 0, sizeof global);
    v = json_object_get(root, "params");
    rc = v ? parse_params(v, "params", global, given) : REB_OK;

    const json_t *classes = json_object_get(root, "classes");
    const json_t *rtf = json_object_get(root, "run_to_failure");
    const json_t *bearing = json_object_get(root, "bearing");
    if (!rc && (classes != NULL) == (rtf != NULL))
        rc = fail("classes", "give exactly one of classes, run_to_failure");
    if (!rc && rtf) {
        /* Run to failure: one fault class, described inside run_to_failure's sibling keys. */
        if (!json_is_object(rtf)) {
            rc = fail("run_to_failure", "must be an object");
        } else {
            s->is_rtf = 1;
            json_t *cls = json_object();
            json_t *rtf_rest = json_object();
            const char *key;
            json_t *x;
            json_object_foreach((json_t *)rtf, key, x) {
                if (!strcmp(key, "fault") || !strcmp(key, "bearing") || !strcmp(key, "order") ||
                    !strcmp(key, "params") || !strcmp(key, "name"))
                    json_object_set(cls, key, x);
                else
                    json_object_set(rtf_rest, key, x);
            }
            rc = parse_rtf(s, rtf_rest);
            if (!rc) {
                s->classes = reb__calloc_array(1, sizeof *s->classes);
                if (!s->classes) rc = REB_ENOMEM;
            }
            if (!rc) {
                s->n_classes = 1;
                rc = parse_class(s, 0, cls, global, given, bearing, "run_to_failure");
            }
            if (!rc && s->classes[0].fault == REB_DS_HEALTHY)
                rc = fail("run_to_failure.fault", "must be a fault, not healthy");
            for (int p = 0; !rc && p < REB__P_COUNT; p++)
                if (s->classes[0].p[p].kind != REB__V_FIXED && p != REB__P_DURATION_S) {
                    char sub[96];
                    snprintf(sub, sizeof sub, "run_to_failure.params.%s", params[p].name);
                    rc = fail(sub, "must be a fixed value in a run to failure");
                }
            json_decref(cls);
            json_decref(rtf_rest);
        }
    } else if (!rc) {
        if (!json_is_array(classes)) rc = fail("classes", "must be a list");
        else if (json_array_size(classes) == 0) rc = fail("classes", "empty list");
        if (!rc) {
            s->n_classes = json_array_size(classes);
            s->classes = reb__calloc_array(s->n_classes, sizeof *s->classes);
            if (!s->classes) rc = REB_ENOMEM;
        }
        for (size_t c = 0; !rc && c < s->n_classes; c++) {
            char path[64];
            snprintf(path, sizeof path, "classes[%zu]", c);
            rc = parse_class(s, c, json_array_get(classes, c), global, given, bearing, path);
            if (!rc) {
                s->classes[c].first = s->count;
                s->count += s->classes[c].examples;
            }
        }
    }
    for (int p = 0; p < REB__P_COUNT; p++) pval_free(&global[p]);
    if (rc) return rc;

    /* Fixed length when rate and duration are fixed and equal in every class. */
    s->fixed_length = 1;
    for (size_t c = 0; c < s->n_classes; c++) {
        const reb__class *cl = &s->classes[c];
        if (cl->p[REB__P_FS_HZ].kind != REB__V_FIXED || cl->p[REB__P_DURATION_S].kind != REB__V_FIXED ||
            cl->p[REB__P_FS_HZ].a != s->classes[0].p[REB__P_FS_HZ].a ||
            cl->p[REB__P_DURATION_S].a != s->classes[0].p[REB__P_DURATION_S].a)
            s->fixed_length = 0;
    }
    if (s->fixed_length) {
        double n = round(s->classes[0].p[REB__P_DURATION_S].a * s->classes[0].p[REB__P_FS_HZ].a);
        if (!(n >= 1)) return fail("params.duration_s", "gives less than one sample");
        s->n_samples_fixed = (size_t)n;
    }
    return REB_OK;
}

int reb_dataset_spec_parse(reb_dataset_spec **out, const char *json_text, const char *base_dir)
{
    *out = NULL;
    json_error_t jerr;
    json_t *root = json_loads(json_text, JSON_REJECT_DUPLICATES, &jerr);
    if (!root)
        return reb__error(REB_EFORMAT, "spec: line %d column %d: %s", jerr.line, jerr.column, jerr.text);
    reb_dataset_spec *s = calloc(1, sizeof *s);
    int rc = s ? parse_root(s, root, base_dir) : reb__error(REB_ENOMEM, "out of memory");
    if (!rc) {
        s->canonical = json_dumps(root, JSON_SORT_KEYS | JSON_COMPACT);
        if (!s->canonical) rc = reb__error(REB_ENOMEM, "out of memory");
    }
    json_decref(root);
    if (rc) {
        reb_dataset_spec_destroy(s);
        return rc;
    }
    *out = s;
    return REB_OK;
}

int reb__ds_read_file(const char *path, const char *what, char **text)
{
    *text = NULL;
    FILE *f = fopen(path, "rb");
    if (!f) return reb__error(REB_EIO, "cannot open %s '%s'", what, path);
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        size_t k = fread(buf + n, 1, cap - n - 1, f);
        n += k;
        if (n + 1 < cap) break;
        char *nb = realloc(buf, cap * 2);
        if (!nb) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = nb;
        cap *= 2;
    }
    int err = ferror(f);
    fclose(f);
    if (!buf) return reb__error(REB_ENOMEM, "out of memory reading '%s'", path);
    if (err) {
        free(buf);
        return reb__error(REB_EIO, "cannot read %s '%s'", what, path);
    }
    buf[n] = '\0';
    *text = buf;
    return REB_OK;
}

int reb_dataset_spec_load(reb_dataset_spec **out, const char *path)
{
    *out = NULL;
    char *buf;
    int rc = reb__ds_read_file(path, "spec", &buf);
    if (rc != REB_OK) return rc;
    /* Relative pulse files are relative to the spec's folder. */
    char *dir = malloc(strlen(path) + 2);
    if (!dir) {
        free(buf);
        return reb__error(REB_ENOMEM, "out of memory");
    }
    strcpy(dir, path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else strcpy(dir, ".");
    rc = reb_dataset_spec_parse(out, buf, dir);
    free(dir);
    free(buf);
    return rc;
}

void reb_dataset_spec_destroy(reb_dataset_spec *s)
{
    if (!s) return;
    for (size_t c = 0; c < s->n_classes; c++)
        for (int p = 0; p < REB__P_COUNT; p++) pval_free(&s->classes[c].p[p]);
    free(s->classes);
    for (size_t k = 0; k < s->n_pulses; k++) free(s->pulses[k].name);
    free(s->pulses);
    free(s->background.name);
    free(s->rtf.step_t_s);
    free(s->rtf.step_level);
    free(s->canonical);
    free(s);
}

size_t reb_dataset_spec_count(const reb_dataset_spec *s) { return s->is_rtf ? 0 : s->count; }
size_t reb_dataset_spec_chunk(const reb_dataset_spec *s) { return s->chunk; }
size_t reb_dataset_spec_n_chunks(const reb_dataset_spec *s)
{
    return s->is_rtf ? 0 : (s->count + s->chunk - 1) / s->chunk;
}
size_t reb_dataset_spec_n_classes(const reb_dataset_spec *s) { return s->n_classes; }
const char *reb_dataset_spec_class_name(const reb_dataset_spec *s, size_t i)
{
    return i < s->n_classes ? s->classes[i].name : NULL;
}
int reb_dataset_spec_is_rtf(const reb_dataset_spec *s) { return s->is_rtf; }
const char *reb_dataset_spec_canonical(const reb_dataset_spec *s) { return s->canonical; }

/* ---------------------------------------------------------------------------------------------
 * Drawing the parameters of one example
 * ------------------------------------------------------------------------------------------ */

static double draw(const reb__pval *pv, gsl_rng *r, size_t *grid_rest)
{
    switch (pv->kind) {
    case REB__V_FIXED: return pv->a;
    case REB__V_GRID: {
        size_t k = *grid_rest % pv->n;
        *grid_rest /= pv->n;
        return pv->values[k];
    }
    case REB__V_CHOICE: return pv->values[gsl_rng_uniform_int(r, (unsigned long)pv->n)];
    case REB__V_UNIFORM: return pv->a + (pv->b - pv->a) * gsl_rng_uniform(r);
    case REB__V_NORMAL: {
        /* Truncated normal by inverse CDF: one uniform per draw, no rejection loop. */
        double za = (pv->a - pv->mean) / pv->std, zb = (pv->b - pv->mean) / pv->std;
        double u = gsl_rng_uniform_pos(r);
        double x;
        if (za > 0) { /* both in the upper tail: use Q for precision */
            double qa = gsl_cdf_ugaussian_Q(za), qb = gsl_cdf_ugaussian_Q(zb);
            x = gsl_cdf_ugaussian_Qinv(qa + u * (qb - qa));
        } else {
            double pa = gsl_cdf_ugaussian_P(za), pb = gsl_cdf_ugaussian_P(zb);
            x = gsl_cdf_ugaussian_Pinv(pa + u * (pb - pa));
        }
        x = pv->mean + pv->std * x;
        return x < pv->a ? pv->a : (x > pv->b ? pv->b : x);
    }
    }
    return NAN;
}

int reb__ds_params_draw(const reb_dataset_spec *s, size_t c, size_t j, uint64_t seed, reb_ds_params *o)
{
    const reb__class *cl = &s->classes[c];
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    if (!r) return reb__error(REB_ENOMEM, "out of memory");
    gsl_rng_set(r, (unsigned long)(seed & 0xffffffffu));
    /* Every parameter draws in the fixed enum order, whether random or not, so the draw of one
     * parameter never depends on how another is given. */
    double v[REB__P_COUNT];
    size_t grid_rest = j % cl->grid_points;
    for (int p = 0; p < REB__P_COUNT; p++) v[p] = draw(&cl->p[p], r, &grid_rest);
    gsl_rng_free(r);
    memset(o, 0, sizeof *o);
    o->seed = seed;
    o->class_index = c;
    o->fault = cl->fault;
    o->fs_hz = v[REB__P_FS_HZ];
    o->duration_s = s->is_rtf ? s->rtf.duration_s : v[REB__P_DURATION_S];
    o->speed_kind = (int)v[REB__P_SPEED];
    o->shaft_hz = v[REB__P_SHAFT_HZ];
    o->fm_amp_hz = v[REB__P_FM_AMP_HZ];
    o->fm_rate_hz = v[REB__P_FM_RATE_HZ];
    o->fm_phase_rad = v[REB__P_FM_PHASE_RAD];
    o->end_hz = v[REB__P_END_HZ];
    o->random_spread_hz = v[REB__P_RANDOM_SPREAD_HZ];
    o->random_bw_hz = v[REB__P_RANDOM_BW_HZ];
    o->order = v[REB__P_ORDER];
    o->jitter = v[REB__P_JITTER];
    o->start_phase = v[REB__P_START_PHASE];
    o->snr_db = v[REB__P_SNR_DB];
    o->severity = v[REB__P_SEVERITY];
    o->amp_scatter = v[REB__P_AMP_SCATTER];
    o->load_zone_depth = v[REB__P_LOAD_ZONE_DEPTH];
    o->pulse_index = (size_t)v[REB__P_PULSE];
    o->pulse_mode = (int)v[REB__P_PULSE_MODE];
    o->amp_mode = (int)v[REB__P_AMP_MODE];
    o->background_gain = s->has_background ? v[REB__P_BACKGROUND_GAIN] : 0.0;
    double n = round(o->duration_s * o->fs_hz);
    if (!(n >= 1))
        return reb__error(REB_EINVAL, "example %zu: duration_s * fs_hz gives no sample", cl->first + j);
    o->n_samples = (size_t)n;
    return REB_OK;
}

int reb_dataset_example_params(const reb_dataset_spec *s, size_t i, reb_ds_params *out)
{
    if (s->is_rtf) {
        if (i != 0) return reb__error(REB_ERANGE, "a run to failure has one signal (index 0)");
        int rc = reb__ds_params_draw(s, 0, 0, reb_dataset_example_seed(s->seed, 0), out);
        return rc;
    }
    if (i >= s->count)
        return reb__error(REB_ERANGE, "example %zu: the spec has %zu examples", i, s->count);
    size_t c = 0;
    while (i >= s->classes[c].first + s->classes[c].examples) c++;
    int rc = reb__ds_params_draw(s, c, i - s->classes[c].first, reb_dataset_example_seed(s->seed, i), out);
    out->example = i;
    return rc;
}

void reb__ds_chunk_name(char *buf, size_t len, size_t chunk) { snprintf(buf, len, "data-%06zu.h5", chunk); }
