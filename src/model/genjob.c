/* A generation job: parameters <-> meta.json, inputs, the generator and its record (genjob.h).
 * The parameter table and the meta.json layout came from cli/gen_params.c and cli/cmd_generate.c,
 * so that the program and the bindings run one code path.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/genjob.h"

#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "core/error_internal.h"
#include "io/io_internal.h"
#include "rebsim/bearing.h"
#include "rebsim/pulse.h"
#include "rebsim/rebsim.h"

#define REB__PI 3.14159265358979323846

/* ---------------------------------------------------------------- the parameter table */

typedef enum { P_DOUBLE, P_DOUBLE_OR_NULL, P_U64, P_INT, P_SIZE, P_STR, P_ENUM, P_FORMAT } ptype;

typedef struct {
    const char *key;
    ptype type;
    size_t offset;
    const char *const *names; /* P_ENUM: names indexed by value, NULL-terminated */
} pfield;

static const char *const speed_names[] = {"constant", "sine", "ramp", "random", "file", NULL};
static const char *const interp_names[] = {"monotone", "linear", NULL};
static const char *const mode_names[] = {"paper", "overlap", NULL};
static const char *const amp_names[] = {"frf", "none", "power", NULL};

#define F(key, type, member) {key, type, offsetof(reb_genjob_params, member), NULL}
#define E(key, member, names) {key, P_ENUM, offsetof(reb_genjob_params, member), names}

/* The order is the order of meta.json's "parameters". */
static const pfield fields[] = {
    F("fs_hz", P_DOUBLE, cfg.fs_hz),
    F("duration_s", P_DOUBLE, cfg.duration_s),
    E("speed_profile", cfg.speed.kind, speed_names),
    F("shaft_hz", P_DOUBLE, cfg.speed.shaft_hz),
    F("fm_amp_hz", P_DOUBLE, cfg.speed.fm_amp_hz),
    F("fm_rate_hz", P_DOUBLE, cfg.speed.fm_rate_hz),
    F("fm_phase_rad", P_DOUBLE, cfg.speed.fm_phase_rad),
    F("ramp_start_hz", P_DOUBLE, cfg.speed.start_hz),
    F("ramp_end_hz", P_DOUBLE, cfg.speed.end_hz),
    F("ramp_start_s", P_DOUBLE, cfg.speed.ramp_start_s),
    F("ramp_s", P_DOUBLE, cfg.speed.ramp_s),
    F("random_min_hz", P_DOUBLE, cfg.speed.random_min_hz),
    F("random_max_hz", P_DOUBLE, cfg.speed.random_max_hz),
    F("random_bw_hz", P_DOUBLE, cfg.speed.random_bw_hz),
    F("random_seed", P_U64, cfg.speed.random_seed),
    F("speed_file", P_STR, speed_file),
    F("speed_unit", P_STR, speed_unit),
    E("speed_interp", cfg.speed.interp, interp_names),
    F("speed_hold_ends", P_INT, cfg.speed.hold_ends),
    F("order", P_DOUBLE, cfg.impacts.order),
    F("bearing", P_STR, bearing),
    F("fault", P_STR, fault),
    F("elements", P_DOUBLE, elements),
    F("element_diameter", P_DOUBLE, element_diameter),
    F("pitch_diameter", P_DOUBLE, pitch_diameter),
    F("contact_angle_deg", P_DOUBLE, contact_angle_deg),
    F("jitter", P_DOUBLE, cfg.impacts.jitter),
    F("start_phase", P_DOUBLE, cfg.impacts.start_phase),
    F("seed", P_U64, cfg.impacts.seed),
    E("pulse_mode", cfg.mode, mode_names),
    E("amplitude", cfg.amp, amp_names),
    F("amp_power", P_DOUBLE, cfg.amp_power),
    F("load_zone_depth", P_DOUBLE, cfg.load_zone_depth),
    F("cage_mod_depth", P_DOUBLE, cfg.cage_mod_depth),
    F("cage_order", P_DOUBLE, cfg.cage_order),
    F("amp_scatter", P_DOUBLE, cfg.amp_scatter),
    F("snr_db", P_DOUBLE_OR_NULL, cfg.snr_db),
    F("noise_seed", P_U64, cfg.noise_seed),
    F("background_file", P_STR, background_file),
    F("background_gain", P_DOUBLE, cfg.background_gain),
    F("background_fs_hz", P_DOUBLE, background_fs_hz),
    F("pulse_file", P_STR, pulse_file),
    F("pulse_fs_hz", P_DOUBLE, pulse_fs_hz),
    F("pulse_variable", P_STR, pulse_variable),
    F("pulse_start_s", P_DOUBLE, pulse_start_s),
    F("pulse_length_s", P_DOUBLE, pulse_length_s),
    F("pulse_remove_dc", P_INT, pulse_remove_dc),
    {"format", P_FORMAT, offsetof(reb_genjob_params, format), NULL},
    F("block", P_SIZE, block),
    F("plot", P_INT, plot),
};
#undef F
#undef E

#define NFIELDS (sizeof fields / sizeof fields[0])

_Static_assert(sizeof(reb_speed_kind) == sizeof(int) && sizeof(reb_interp) == sizeof(int) &&
                   sizeof(reb_pulse_mode) == sizeof(int) && sizeof(reb_amp_mode) == sizeof(int) &&
                   sizeof(reb_out_format) == sizeof(int),
               "enums are stored as int");

static size_t enum_count(const char *const *names)
{
    size_t n = 0;
    while (names[n]) n++;
    return n;
}

/* "wav" for REB_OUT_WAV: the extension without its dot. */
static const char *format_name(reb_out_format f) { return reb_out_format_ext(f) + 1; }

void reb_genjob_params_init(reb_genjob_params *p)
{
    assert(p);
    memset(p, 0, sizeof *p);
    p->cfg = reb_gen_config_default();
    p->format = REB_OUT_WAV;
    p->block = 65536;
}

void reb_genjob_params_free(reb_genjob_params *p)
{
    if (!p) return;
    for (size_t i = 0; i < NFIELDS; i++)
        if (fields[i].type == P_STR) {
            char **s = (char **)(void *)((char *)p + fields[i].offset);
            free(*s);
        }
    free(p->from_inputs);
    reb_genjob_params_init(p);
}

int reb_genjob_params_set_str(char **field, const char *value)
{
    assert(field);
    char *c = NULL;
    if (value && !(c = reb__strdup(value))) return REB_ENOMEM;
    free(*field);
    *field = c;
    return REB_OK;
}

int reb_genjob_params_create(reb_genjob_params **out)
{
    assert(out);
    *out = malloc(sizeof **out);
    if (!*out) return reb__error(REB_ENOMEM, "genjob: out of memory for the parameters");
    reb_genjob_params_init(*out);
    return REB_OK;
}

void reb_genjob_params_destroy(reb_genjob_params *p)
{
    if (!p) return;
    reb_genjob_params_free(p);
    free(p);
}

/* A deep copy of src into dst (dst's old content is not freed). */
static int params_copy(reb_genjob_params *dst, const reb_genjob_params *src)
{
    *dst = *src;
    for (size_t i = 0; i < NFIELDS; i++)
        if (fields[i].type == P_STR) *(char **)(void *)((char *)dst + fields[i].offset) = NULL;
    dst->from_inputs = NULL;
    for (size_t i = 0; i < NFIELDS; i++)
        if (fields[i].type == P_STR) {
            const char *s = *(char *const *)(const void *)((const char *)src + fields[i].offset);
            if (reb_genjob_params_set_str((char **)(void *)((char *)dst + fields[i].offset), s) != REB_OK) {
                reb_genjob_params_free(dst);
                return REB_ENOMEM;
            }
        }
    if (reb_genjob_params_set_str(&dst->from_inputs, src->from_inputs) != REB_OK) {
        reb_genjob_params_free(dst);
        return REB_ENOMEM;
    }
    return REB_OK;
}

/* ---------------------------------------------------------------- JSON in and out */

/* p's parameters as a jansson object; NULL with the error set (a string that is not UTF-8). */
static json_t *params_to_json(const reb_genjob_params *p)
{
    json_t *o = json_object();
    if (!o) return reb__error(REB_ENOMEM, "genjob: out of memory"), NULL;
    for (size_t i = 0; i < NFIELDS; i++) {
        const pfield *f = &fields[i];
        const char *at = (const char *)p + f->offset;
        json_t *v = NULL;
        double d;
        int k;
        switch (f->type) {
        case P_DOUBLE: memcpy(&d, at, sizeof d); v = json_real(d); break;
        case P_DOUBLE_OR_NULL:
            memcpy(&d, at, sizeof d);
            v = isnan(d) ? json_null() : json_real(d);
            break;
        case P_U64: {
            uint64_t u;
            memcpy(&u, at, sizeof u);
            /* JSON integers are signed 64-bit in jansson: seeds above 2^63 stay exact as strings */
            char buf[32];
            snprintf(buf, sizeof buf, "%llu", (unsigned long long)u);
            v = u > (uint64_t)INT64_MAX ? json_string(buf) : json_integer((json_int_t)u);
            break;
        }
        case P_INT: memcpy(&k, at, sizeof k); v = json_integer(k); break;
        case P_SIZE: {
            size_t z;
            memcpy(&z, at, sizeof z);
            v = json_integer((json_int_t)z);
            break;
        }
        case P_STR: {
            const char *s;
            memcpy(&s, at, sizeof s);
            v = s ? json_string(s) : json_null();
            if (!v && s) {
                json_decref(o);
                return reb__error(REB_EINVAL, "parameters.%s: not valid UTF-8 text (meta.json holds UTF-8 only)",
                                  f->key),
                       NULL;
            }
            break;
        }
        case P_ENUM:
            memcpy(&k, at, sizeof k);
            v = (k >= 0 && (size_t)k < enum_count(f->names)) ? json_string(f->names[k]) : json_null();
            break;
        case P_FORMAT:
            memcpy(&k, at, sizeof k);
            v = (k >= REB_OUT_WAV && k <= REB_OUT_MAT) ? json_string(format_name((reb_out_format)k)) : json_null();
            break;
        }
        if (!v || json_object_set_new(o, f->key, v) != 0) {
            json_decref(o);
            return reb__error(REB_ENOMEM, "genjob: out of memory"), NULL;
        }
    }
    return o;
}

static int bad_key(const char *where, const char *key, const char *why)
{
    return reb__error(REB_EINVAL, "%s%sparameters.%s: %s", where ? where : "", where ? ": " : "", key, why);
}

/* Set p from a "parameters" object; where = file name for messages (or NULL). */
static int params_from_json(reb_genjob_params *p, const json_t *params, const char *where)
{
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)params, key, v) {
        size_t i = 0;
        while (i < NFIELDS && strcmp(fields[i].key, key) != 0) i++;
        if (i == NFIELDS) return bad_key(where, key, "unknown key");
        const pfield *f = &fields[i];
        char *at = (char *)p + f->offset;
        switch (f->type) {
        case P_DOUBLE_OR_NULL:
            if (json_is_null(v)) {
                const double nan_v = NAN;
                memcpy(at, &nan_v, sizeof nan_v);
                break;
            }
            /* fall through */
        case P_DOUBLE: {
            if (!json_is_number(v)) return bad_key(where, key, "must be a number");
            const double d = json_number_value(v);
            memcpy(at, &d, sizeof d);
            break;
        }
        case P_U64: {
            uint64_t u;
            if (json_is_integer(v) && json_integer_value(v) >= 0) u = (uint64_t)json_integer_value(v);
            else if (json_is_string(v)) {
                const char *s = json_string_value(v);
                char *end = NULL;
                u = strtoull(s, &end, 10);
                if (!*s || *s == '-' || !end || *end) return bad_key(where, key, "must be a non-negative integer");
            } else return bad_key(where, key, "must be a non-negative integer");
            memcpy(at, &u, sizeof u);
            break;
        }
        case P_INT: {
            if (!json_is_integer(v) || json_integer_value(v) < INT32_MIN || json_integer_value(v) > INT32_MAX)
                return bad_key(where, key, "must be an integer");
            const int k = (int)json_integer_value(v);
            memcpy(at, &k, sizeof k);
            break;
        }
        case P_SIZE: {
            if (!json_is_integer(v) || json_integer_value(v) <= 0)
                return bad_key(where, key, "must be a positive integer");
            const size_t z = (size_t)json_integer_value(v);
            memcpy(at, &z, sizeof z);
            break;
        }
        case P_STR: {
            char **s = (char **)(void *)at;
            if (!json_is_null(v) && !json_is_string(v)) return bad_key(where, key, "must be a string or null");
            if (reb_genjob_params_set_str(s, json_is_null(v) ? NULL : json_string_value(v)) != REB_OK)
                return REB_ENOMEM;
            break;
        }
        case P_ENUM: {
            if (!json_is_string(v)) return bad_key(where, key, "must be a string");
            size_t k = 0;
            while (f->names[k] && strcmp(f->names[k], json_string_value(v)) != 0) k++;
            if (!f->names[k]) return bad_key(where, key, "unknown value");
            const int ki = (int)k;
            memcpy(at, &ki, sizeof ki);
            break;
        }
        case P_FORMAT: {
            reb_out_format fmt;
            if (!json_is_string(v)) return bad_key(where, key, "must be a string");
            if (reb_out_format_parse(json_string_value(v), &fmt) != REB_OK)
                return bad_key(where, key, "unknown value (wav, f32, csv, mat)");
            memcpy(at, &fmt, sizeof fmt);
            break;
        }
        }
        if (strcmp(key, "cage_order") == 0) p->cage_order_given = 1;
    }
    return REB_OK;
}

int reb_genjob_params_set_json(reb_genjob_params *p, const char *json_text)
{
    assert(p && json_text);
    json_error_t jerr;
    json_t *o = json_loads(json_text, 0, &jerr);
    if (!o) return reb__error(REB_EFORMAT, "parameters: %s (line %d)", jerr.text, jerr.line);
    int rc = json_is_object(o) ? params_from_json(p, o, NULL)
                               : reb__error(REB_EFORMAT, "parameters: not a JSON object");
    json_decref(o);
    return rc;
}

int reb_genjob_params_load_meta(reb_genjob_params *p, const char *path)
{
    assert(p && path);
    json_error_t jerr;
    json_t *meta = json_load_file(path, 0, &jerr);
    if (!meta) {
        const int code = strstr(jerr.text, "unable to open") ? REB_EIO : REB_EFORMAT;
        if (jerr.line > 0) return reb__error(code, "%s: %s (line %d)", path, jerr.text, jerr.line);
        return reb__error(code, "%s: %s", path, jerr.text);
    }
    int rc = REB_OK;
    const json_t *params = json_object_get(meta, "parameters");
    if (!json_is_object(params)) rc = reb__error(REB_EINVAL, "%s: parameters: missing object 'parameters'", path);
    else rc = params_from_json(p, params, path);
    p->cage_order_given = 0; /* a bearing named again gives its own FTF */
    json_t *inputs = json_object_get(meta, "inputs");
    char *text = NULL;
    if (rc == REB_OK && json_is_object(inputs) && !(text = json_dumps(inputs, JSON_COMPACT)))
        rc = reb__error(REB_ENOMEM, "%s: out of memory", path);
    if (rc == REB_OK) {
        free(p->from_inputs);
        p->from_inputs = text;
    }
    json_decref(meta);
    return rc;
}

int reb_genjob_params_forget_input(reb_genjob_params *p, const char *key)
{
    assert(p && key);
    if (!p->from_inputs) return REB_OK;
    json_t *o = json_loads(p->from_inputs, 0, NULL);
    if (!o) return reb__error(REB_ENOMEM, "genjob: out of memory");
    json_object_del(o, key);
    char *text = json_dumps(o, JSON_COMPACT);
    json_decref(o);
    if (!text) return reb__error(REB_ENOMEM, "genjob: out of memory");
    free(p->from_inputs);
    p->from_inputs = text;
    return REB_OK;
}

/* text (malloc'ed by jansson) into buf[cap]; frees text. */
static int give_text(char *text, int final_newline, char *buf, size_t cap, size_t *len)
{
    if (!text) return reb__error(REB_ENOMEM, "genjob: out of memory for the JSON text");
    const size_t n = strlen(text) + (final_newline ? 1 : 0);
    *len = n;
    int rc = REB_OK;
    if (cap <= n) rc = reb__error(REB_ERANGE, "genjob: the JSON text needs %zu bytes, the buffer holds %zu", n + 1, cap);
    else {
        memcpy(buf, text, strlen(text));
        if (final_newline) buf[n - 1] = '\n';
        buf[n] = '\0';
    }
    free(text);
    return rc;
}

int reb_genjob_params_json(const reb_genjob_params *p, char *buf, size_t cap, size_t *len)
{
    assert(p && len && (buf || cap == 0));
    *len = 0;
    json_t *o = params_to_json(p);
    if (!o) return reb_last_error()[0] && strstr(reb_last_error(), "UTF-8") ? REB_EINVAL : REB_ENOMEM;
    char *text = json_dumps(o, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
    json_decref(o);
    return give_text(text, 0, buf, cap, len);
}

/* ---------------------------------------------------------------- validation */

/* The characteristic order (and cage order, unless given) from the bearing or geometry and fault
 * into p->cfg. */
static int resolve_order(reb_genjob_params *p)
{
    if (!p->bearing && p->elements <= 0) {
        if (p->fault) return reb__error(REB_EINVAL, "fault needs bearing or a geometry (elements, element_diameter, pitch_diameter)");
        return REB_OK;
    }
    if (p->bearing && p->elements > 0) return reb__error(REB_EINVAL, "give either bearing or a geometry (elements ...), not both");
    reb_bearing_geometry g;
    if (p->bearing) {
        const reb_bearing_entry *e;
        int rc = reb_bearing_lookup(p->bearing, &e);
        if (rc != REB_OK) return rc;
        g = e->geometry;
    } else {
        if (p->elements != floor(p->elements) || !(p->elements < 1e9))
            return reb__error(REB_EINVAL, "elements must be a whole number (got %g)", p->elements);
        g.n_elements = (size_t)p->elements;
        g.element_diameter = p->element_diameter;
        g.pitch_diameter = p->pitch_diameter;
        g.contact_angle_rad = p->contact_angle_deg * REB__PI / 180.0;
    }
    if (!p->fault) return reb__error(REB_EINVAL, "bearing needs fault outer|inner|ball|ball2|cage");
    reb_fault_kind kind = REB_FAULT_OUTER;
    reb_bearing_orders all;
    int rc = reb_fault_kind_parse(p->fault, &kind);
    if (rc != REB_OK) return rc;
    rc = reb_bearing_orders_compute(&g, &all);
    if (rc == REB_OK) rc = reb_bearing_order(&g, kind, &p->cfg.impacts.order);
    if (rc != REB_OK) {
        const char *m = reb_last_error();
        char detail[400];
        snprintf(detail, sizeof detail, "%s", strncmp(m, "bearing: ", 9) == 0 ? m + 9 : m);
        return reb__error(rc, "geometry (elements, element_diameter, pitch_diameter, contact_angle_deg): %s", detail);
    }
    if (!p->cage_order_given) p->cfg.cage_order = all.ftf;
    return REB_OK;
}

/* Every impact interval at least two samples: order x the highest shaft speed <= fs / 2, in terms of
 * the keys that set that speed (reb_gen_config_validate checks the same bound in the generator's
 * field names; this message is the one a program maps to its options). rows: what gives a
 * table's speed ("the speed file", "the speed rows"). */
static int impact_rate(const reb_genjob_params *q, const reb_speed_config *sp, const char *rows)
{
    const double order = q->cfg.impacts.order, fs = q->cfg.fs_hz, fmax = reb_speed_config_max_hz(sp);
    if (!(isfinite(order) && order > 0 && isfinite(fmax) && fs > 0) || order * fmax <= 0.5 * fs) return REB_OK;
    static const char *const set_by[] = {"shaft_hz", "shaft_hz + fm_amp_hz", "ramp_start_hz/ramp_end_hz",
                                         "random_max_hz", NULL};
    const int k = (int)sp->kind;
    return reb__error(REB_EINVAL,
                      "order %g x the highest shaft speed %g rpm (%s) = %g impacts/s is above fs_hz / 2 = %g Hz: "
                      "every impact interval must span at least two samples",
                      order, fmax * 60.0, k >= 0 && k < 4 ? set_by[k] : rows, order * fmax, 0.5 * fs);
}

/* meta.json records the run as JSON, whose strings are UTF-8: a string of other bytes is refused
 * before anything is done (jansson cannot hold it), with the bad bytes shown as \xNN. */
static int utf8_strings(const reb_genjob_params *q)
{
    for (size_t i = 0; i < NFIELDS; i++) {
        if (fields[i].type != P_STR) continue;
        const char *v = *(char *const *)(const void *)((const char *)q + fields[i].offset);
        size_t at = 0;
        if (!v || reb_utf8_valid(v, &at)) continue;
        char shown[400];
        size_t k = 0;
        for (const unsigned char *c = (const unsigned char *)v; *c && k + 5 < sizeof shown; c++)
            k += (size_t)snprintf(shown + k, sizeof shown - k, *c >= 0x20 && *c < 0x7F ? "%c" : "\\x%02x", *c);
        return reb__error(REB_EINVAL,
                          "%s '%s': not valid UTF-8 (byte %zu); meta.json records it as JSON text, which must be UTF-8: "
                          "rename the file, or give it through a link with a UTF-8 name",
                          fields[i].key, shown, at);
    }
    return REB_OK;
}

/* The checks of reb_genjob_params_validate on q, a copy that may be changed (resolved). */
static int validate_copy(reb_genjob_params *q)
{
    int rc = utf8_strings(q);
    if (rc != REB_OK) return rc;
    /* from the program's options or a meta.json alike: 2^61 samples overflowed a block allocation */
    if (q->block < 1 || q->block > REB_GENJOB_BLOCK_MAX)
        return reb__error(REB_EINVAL, "block %zu: must be 1 .. %zu samples", q->block, REB_GENJOB_BLOCK_MAX);
    if ((rc = resolve_order(q)) != REB_OK) return rc;
    if (q->speed_unit && reb__strcasecmp(q->speed_unit, "rpm") != 0 && reb__strcasecmp(q->speed_unit, "hz") != 0)
        return reb__error(REB_EINVAL, "speed_unit '%s' is not rpm or hz", q->speed_unit);
    if (!q->pulse_file && (q->pulse_start_s != 0 || q->pulse_length_s != 0 || q->pulse_remove_dc ||
                           q->pulse_fs_hz != 0 || q->pulse_variable))
        return reb__error(REB_EINVAL, "pulse_start_s, pulse_length_s, pulse_remove_dc, pulse_fs_hz and pulse_variable "
                          "need pulse_file (the built-in pulse is used)");
    if (!(q->pulse_fs_hz >= 0) || !isfinite(q->pulse_fs_hz))
        return reb__error(REB_EINVAL, "pulse_fs_hz must be finite and >= 0 (0 = from the file; got %g)", q->pulse_fs_hz);
    if (!(q->background_fs_hz >= 0) || !isfinite(q->background_fs_hz))
        return reb__error(REB_EINVAL, "background_fs_hz must be finite and >= 0 (0 = from the file; got %g)",
                          q->background_fs_hz);
    if ((int)q->format < REB_OUT_WAV || (int)q->format > REB_OUT_MAT)
        return reb__error(REB_EINVAL, "format: unknown output format %d", (int)q->format);
    if (q->cfg.speed.kind != REB_SPEED_TABLE && (rc = impact_rate(q, &q->cfg.speed, NULL)) != REB_OK) return rc;
    if (q->cfg.speed.kind == REB_SPEED_TABLE) {
        /* the rows are read (or given) by reb_genjob_create, which checks them: check the rest with
         * a constant stand-in */
        q->cfg.speed.kind = REB_SPEED_CONSTANT;
        q->cfg.speed.shaft_hz = 1.0;
    }
    if ((rc = reb_gen_config_validate(&q->cfg)) != REB_OK) return rc;
    json_t *o = params_to_json(q); /* every string can go into meta.json */
    if (!o) return strstr(reb_last_error(), "UTF-8") ? REB_EINVAL : REB_ENOMEM;
    json_decref(o);
    return REB_OK;
}

int reb_genjob_params_validate(const reb_genjob_params *p)
{
    assert(p);
    reb_genjob_params q = *p; /* shallow: validate_copy changes only numbers */
    return validate_copy(&q);
}

/* ---------------------------------------------------------------- the job */

typedef enum { PULSE_BUILTIN = 0, PULSE_FILE, PULSE_ARRAY } pulse_source;

struct reb_genjob {
    reb_genjob_params p;     /* resolved copy */
    json_t *inputs;          /* the "inputs" record */
    double *pulse;           /* at cfg.fs_hz */
    size_t n_pulse;
    pulse_source source;
    int synthetic;
    double *tab_t, *tab_hz;
    size_t tab_n;
    reb_synth *synth;
    size_t pos, n_impacts, n_periods;
    double sum_period;
};

reb_genjob_inputs reb_genjob_inputs_default(void)
{
    reb_genjob_inputs in;
    memset(&in, 0, sizeof in);
    in.pulse = in.speed_t_s = in.speed_hz = in.background = NULL;
    return in;
}

/* SHA-256 of n doubles as little-endian float64 bytes (a .f64 file's), whatever the host. */
static int sha256_f64(const double *x, size_t n, char hex[65])
{
    const uint16_t one = 1;
    unsigned char lead;
    memcpy(&lead, &one, 1);
    if (lead == 1) { /* little-endian host: the bytes as they are */
        reb_sha256(x, n * sizeof *x, hex);
        return REB_OK;
    }
    unsigned char *b = reb__malloc_array(n, sizeof *x);
    if (!b) return REB_ENOMEM;
    for (size_t i = 0; i < n; i++) {
        unsigned char v[sizeof(double)];
        memcpy(v, &x[i], sizeof v);
        for (size_t k = 0; k < sizeof v; k++) b[i * sizeof v + k] = v[sizeof v - 1 - k];
    }
    reb_sha256(b, n * sizeof *x, hex);
    free(b);
    return REB_OK;
}

/* Record an input file (path, bytes, SHA-256) in j->inputs[key]; when reproducing, the file must
 * still be the one meta.json recorded (same parameters with another file would not give the same
 * output). */
static int record_file(reb_genjob *j, const json_t *was_all, const char *key, const char *what, const char *path)
{
    char hex[65];
    uint64_t n = 0;
    int rc = reb_file_sha256(path, hex, &n);
    if (rc != REB_OK) return reb__error_context(rc, "%s: ", what);
    const json_t *was = was_all ? json_object_get(was_all, key) : NULL;
    const char *was_hex = json_string_value(json_object_get(was, "sha256"));
    if (was && (!was_hex || strcmp(was_hex, hex) != 0))
        return reb__error(REB_EINVAL,
                          "%s '%s' has changed since meta.json was written (sha256 %.12s..., now %.12s..., %llu bytes): "
                          "restore it, or give %s again to use the new file",
                          what, path, was_hex ? was_hex : "missing", hex, (unsigned long long)n, key);
    json_t *o = json_object();
    json_t *jp = json_string(path);
    if (!o || !jp || json_object_set_new(o, "path", jp) != 0 ||
        json_object_set_new(o, "bytes", json_integer((json_int_t)n)) != 0 ||
        json_object_set_new(o, "sha256", json_string(hex)) != 0 || json_object_set_new(j->inputs, key, o) != 0)
        return reb__error(REB_ENOMEM, "genjob: out of memory");
    return REB_OK;
}

/* Record samples given as arrays: their count and the SHA-256 of x[n] followed by y[n] (y may be
 * NULL), as little-endian float64 bytes. */
static int record_array(reb_genjob *j, const char *key, const double *x, const double *y, size_t n)
{
    char hex[65];
    int rc;
    if (!y) rc = sha256_f64(x, n, hex);
    else {
        double *xy = reb__malloc_array(n ? 2 * n : 1, sizeof *xy);
        if (!xy || n > SIZE_MAX / 2) {
            free(xy);
            return REB_ENOMEM;
        }
        memcpy(xy, x, n * sizeof *xy);
        memcpy(xy + n, y, n * sizeof *xy);
        rc = sha256_f64(xy, 2 * n, hex);
        free(xy);
    }
    if (rc != REB_OK) return rc;
    json_t *o = json_object();
    if (!o || json_object_set_new(o, y ? "rows" : "samples", json_integer((json_int_t)n)) != 0 ||
        json_object_set_new(o, "sha256", json_string(hex)) != 0 || json_object_set_new(j->inputs, key, o) != 0)
        return reb__error(REB_ENOMEM, "genjob: out of memory");
    return REB_OK;
}

/* A reader's message with its "--fs" hint named by the key of this input (pulse_fs_hz, ...). */
static int reader_error(int rc, const char *what, const char *fs_key)
{
    char m[512];
    snprintf(m, sizeof m, "%s", reb_last_error());
    char *at = strstr(m, "--fs");
    if (at) {
        char tail[512];
        snprintf(tail, sizeof tail, "%s", at + 4);
        snprintf(at, sizeof m - (size_t)(at - m), "%s%s", fs_key, tail);
    }
    return reb__error(rc, "%s: %s", what, m[0] ? m : reb_strerror(rc));
}

/* Samples at rate fs_in (0 = fs) into a new array at fs. */
static int samples_at(const double *x, size_t n, double fs_in, double fs, double **out, size_t *n_out)
{
    if (fs_in == 0.0 || fs_in == fs) {
        *out = reb__malloc_array(n ? n : 1, sizeof **out);
        if (!*out) return REB_ENOMEM;
        if (n) memcpy(*out, x, n * sizeof **out);
        *n_out = n;
        return REB_OK;
    }
    return reb_resample(x, n, fs_in, fs, out, n_out);
}

static int read_pulse(reb_genjob *j, const reb_genjob_inputs *in)
{
    const double fs = j->p.cfg.fs_hz;
    int rc;
    if (in->pulse) {
        j->source = PULSE_ARRAY;
        j->synthetic = in->pulse_synthetic != 0;
        if (!(in->pulse_fs_hz >= 0) || !isfinite(in->pulse_fs_hz))
            return reb__error(REB_EINVAL, "pulse: rate of the samples must be finite and >= 0 (got %g)", in->pulse_fs_hz);
        if (in->n_pulse == 0) return reb__error(REB_EINVAL, "pulse: no samples given");
        rc = samples_at(in->pulse, in->n_pulse, in->pulse_fs_hz, fs, &j->pulse, &j->n_pulse);
        return rc == REB_OK ? rc : reb__error_context(rc, "pulse: ");
    }
    if (!j->p.pulse_file) {
        j->source = PULSE_BUILTIN;
        j->synthetic = 1;
        rc = reb_pulse_builtin(fs, &j->pulse, &j->n_pulse);
        return rc == REB_OK ? rc : reb__error_context(rc, "fs_hz: ");
    }
    j->source = PULSE_FILE;
    reb_read_options o = reb_read_options_default();
    o.fs_hz = j->p.pulse_fs_hz;
    o.variable = j->p.pulse_variable;
    o.start_s = j->p.pulse_start_s;
    o.length_s = j->p.pulse_length_s;
    o.remove_dc = j->p.pulse_remove_dc;
    o.resample_to_hz = fs;
    reb_signal s;
    rc = reb_signal_read(&s, j->p.pulse_file, &o);
    if (rc != REB_OK) return reader_error(rc, "pulse", "pulse_fs_hz");
    j->pulse = s.x;
    j->n_pulse = s.n;
    return REB_OK;
}

static int add_background(reb_genjob *j, const reb_genjob_inputs *in)
{
    const double fs = j->p.cfg.fs_hz;
    double *bg = NULL;
    size_t n = 0;
    int rc;
    if (in->background) {
        if (!(in->background_fs_hz >= 0) || !isfinite(in->background_fs_hz))
            return reb__error(REB_EINVAL, "background: rate of the samples must be finite and >= 0 (got %g)",
                              in->background_fs_hz);
        rc = samples_at(in->background, in->n_background, in->background_fs_hz, fs, &bg, &n);
        if (rc != REB_OK) return reb__error_context(rc, "background: ");
    } else if (j->p.background_file) {
        reb_read_options o = reb_read_options_default();
        o.fs_hz = j->p.background_fs_hz;
        o.resample_to_hz = fs;
        reb_signal s;
        rc = reb_signal_read(&s, j->p.background_file, &o);
        if (rc != REB_OK) return reader_error(rc, "background", "background_fs_hz");
        bg = s.x;
        n = s.n;
    } else return REB_OK;
    rc = reb_synth_set_background(j->synth, bg, n);
    free(bg);
    return rc == REB_OK ? rc : reb__error_context(rc, "background: ");
}

void reb_genjob_destroy(reb_genjob *j)
{
    if (!j) return;
    reb_synth_destroy(j->synth);
    free(j->pulse);
    free(j->tab_t);
    free(j->tab_hz);
    json_decref(j->inputs);
    reb_genjob_params_free(&j->p);
    free(j);
}

int reb_genjob_create(reb_genjob **out, const reb_genjob_params *p, const reb_genjob_inputs *in_opt)
{
    assert(out && p);
    *out = NULL;
    const reb_genjob_inputs none = reb_genjob_inputs_default();
    const reb_genjob_inputs *in = in_opt ? in_opt : &none;
    int rc = reb_genjob_params_validate(p);
    if (rc != REB_OK) return rc;
    reb_genjob *j = calloc(1, sizeof *j);
    if (!j) return reb__error(REB_ENOMEM, "genjob: out of memory");
    json_t *was = NULL;
    if ((rc = params_copy(&j->p, p)) != REB_OK) {
        free(j);
        return reb__error(REB_ENOMEM, "genjob: out of memory");
    }
    if ((rc = resolve_order(&j->p)) != REB_OK) goto fail;
    if (!(j->inputs = json_object())) {
        rc = reb__error(REB_ENOMEM, "genjob: out of memory");
        goto fail;
    }
    if (p->from_inputs && !(was = json_loads(p->from_inputs, 0, NULL))) {
        rc = reb__error(REB_EINVAL, "genjob: the recorded inputs are not a JSON object");
        goto fail;
    }
    const int table = j->p.cfg.speed.kind == REB_SPEED_TABLE;
    /* inputs, in meta.json's order: pulse, speed, background */
    if (in->pulse && j->p.pulse_file) rc = reb__error(REB_EINVAL, "pulse: give either pulse_file or pulse samples, not both");
    else if (in->pulse) rc = record_array(j, "pulse_array", in->pulse, NULL, in->n_pulse);
    else if (j->p.pulse_file) rc = record_file(j, was, "pulse_file", "pulse file", j->p.pulse_file);
    if (rc != REB_OK) goto fail;
    if (in->speed_t_s && !table) rc = reb__error(REB_EINVAL, "speed file: speed rows need speed_profile file");
    else if (table && in->speed_t_s && j->p.speed_file)
        rc = reb__error(REB_EINVAL, "speed file: give either speed_file or speed rows, not both");
    else if (table && in->speed_t_s) {
        if (!in->speed_hz) rc = reb__error(REB_EINVAL, "speed file: speed rows without their speeds");
        else rc = record_array(j, "speed_array", in->speed_t_s, in->speed_hz, in->speed_n);
    } else if (table && j->p.speed_file) rc = record_file(j, was, "speed_file", "speed file", j->p.speed_file);
    else if (table) rc = reb__error(REB_EINVAL, "speed_profile file needs speed_file (rows of time s, speed)");
    if (rc != REB_OK) goto fail;
    if (in->background && j->p.background_file)
        rc = reb__error(REB_EINVAL, "background: give either background_file or background samples, not both");
    else if (in->background) rc = record_array(j, "background_array", in->background, NULL, in->n_background);
    else if (j->p.background_file) rc = record_file(j, was, "background_file", "background file", j->p.background_file);
    if (rc != REB_OK) goto fail;

    if (table && in->speed_t_s) {
        j->tab_t = reb__malloc_array(in->speed_n ? in->speed_n : 1, sizeof *j->tab_t);
        j->tab_hz = reb__malloc_array(in->speed_n ? in->speed_n : 1, sizeof *j->tab_hz);
        if (!j->tab_t || !j->tab_hz) {
            rc = REB_ENOMEM;
            goto fail;
        }
        memcpy(j->tab_t, in->speed_t_s, in->speed_n * sizeof *j->tab_t);
        memcpy(j->tab_hz, in->speed_hz, in->speed_n * sizeof *j->tab_hz);
        j->tab_n = in->speed_n;
    } else if (table) {
        rc = reb_speed_file_read(j->p.speed_file, j->p.speed_unit, &j->tab_t, &j->tab_hz, &j->tab_n);
        if (rc != REB_OK) {
            reb__error_context(rc, "speed file: ");
            goto fail;
        }
    }
    j->p.cfg.speed.table_t_s = j->tab_t;
    j->p.cfg.speed.table_hz = j->tab_hz;
    j->p.cfg.speed.table_n = j->tab_n;
    if (table && (rc = impact_rate(&j->p, &j->p.cfg.speed, in->speed_t_s ? "the speed rows" : "the speed file")) != REB_OK)
        goto fail;
    if (table && (rc = reb_gen_config_validate(&j->p.cfg)) != REB_OK) {
        reb__error_context(rc, "speed file: ");
        goto fail;
    }
    if ((rc = read_pulse(j, in)) != REB_OK) goto fail;
    if ((rc = reb_synth_create(&j->synth, &j->p.cfg, j->pulse, j->n_pulse)) != REB_OK) {
        reb__error_context(rc, j->source == PULSE_FILE ? "pulse file: " : j->source == PULSE_BUILTIN ? "built-in pulse: "
                                                                                               : "pulse: ");
        goto fail;
    }
    if ((rc = add_background(j, in)) != REB_OK) goto fail;
    json_decref(was);
    *out = j;
    return REB_OK;
fail:
    json_decref(was);
    reb_genjob_destroy(j);
    return rc;
}

const reb_genjob_params *reb_genjob_params_of(const reb_genjob *j) { return &j->p; }
const reb_synth *reb_genjob_synth(const reb_genjob *j) { return j->synth; }
size_t reb_genjob_length(const reb_genjob *j) { return reb_synth_length(j->synth); }
int reb_genjob_pulse_synthetic(const reb_genjob *j) { return j->synthetic; }

const double *reb_genjob_pulse(const reb_genjob *j, size_t *n)
{
    if (n) *n = j->n_pulse;
    return j->pulse;
}

int reb_genjob_next(reb_genjob *j, double *signal, double *marker, double *speed_hz, size_t n_max,
                    reb_impact *impacts, size_t n_impacts_max, size_t *n_out, size_t *n_impacts_out)
{
    assert(j && n_out && n_impacts_out);
    int rc = reb_synth_next(j->synth, signal, marker, speed_hz, n_max, impacts, n_impacts_max, n_out, n_impacts_out);
    if (rc != REB_OK) return rc;
    j->pos += *n_out;
    j->n_impacts += *n_impacts_out;
    /* the last impact's period is NaN when the profile ends before the next one */
    for (size_t i = 0; impacts && i < *n_impacts_out; i++)
        if (isfinite(impacts[i].period_s)) {
            j->sum_period += impacts[i].period_s;
            j->n_periods++;
        }
    return REB_OK;
}

size_t reb_genjob_impacts(const reb_genjob *j) { return j->n_impacts; }
double reb_genjob_mean_period_s(const reb_genjob *j)
{
    return j->n_periods ? j->sum_period / (double)j->n_periods : NAN;
}

static json_t *pulse_provenance(const reb_genjob *j)
{
    json_t *o = json_object();
    if (!o) return NULL;
    double peak = 0;
    for (size_t i = 0; i < j->n_pulse; i++) peak = fmax(peak, fabs(j->pulse[i]));
    static const char *const sources[] = {"builtin", "file", "array"};
    json_object_set_new(o, "source", json_string(sources[j->source]));
    json_object_set_new(o, "synthetic", json_boolean(j->synthetic));
    if (j->synthetic) json_object_set_new(o, "label", json_string(reb_pulse_builtin_label()));
    if (j->source == PULSE_FILE) json_object_set_new(o, "path", json_string(j->p.pulse_file));
    json_object_set_new(o, "samples", json_integer((json_int_t)j->n_pulse));
    json_object_set_new(o, "length_s", json_real((double)j->n_pulse / j->p.cfg.fs_hz));
    json_object_set_new(o, "peak", json_real(peak));
    return o;
}

int reb_genjob_meta_json(const reb_genjob *j, char *buf, size_t cap, size_t *len)
{
    assert(j && len && (buf || cap == 0));
    *len = 0;
    if (j->pos < reb_synth_length(j->synth))
        return reb__error(REB_EINVAL, "genjob: meta.json needs the whole stream (%zu of %zu samples made)", j->pos,
                          reb_synth_length(j->synth));
    json_t *meta = json_object(), *params = params_to_json(&j->p), *summary = json_object(), *files = json_object();
    json_t *inputs = json_deep_copy(j->inputs), *pulse = pulse_provenance(j);
    if (!meta || !params || !summary || !files || !inputs || !pulse) {
        json_decref(meta);
        json_decref(params);
        json_decref(summary);
        json_decref(files);
        json_decref(inputs);
        json_decref(pulse);
        return reb__error(REB_ENOMEM, "genjob: out of memory for meta.json");
    }
    json_object_set_new(meta, "rebsim_version", json_string(reb_version()));
    json_object_set_new(meta, "model", json_string("hybrid model, Jablonski 2022, Energies 15(13) 4819"));
    json_object_set_new(meta, "parameters", params);
    json_object_set_new(meta, "pulse", pulse);
    json_object_set_new(meta, "inputs", inputs);
    json_object_set_new(summary, "samples", json_integer((json_int_t)reb_synth_length(j->synth)));
    json_object_set_new(summary, "impacts", json_integer((json_int_t)j->n_impacts));
    /* null when no impact has a known period (fewer than two impacts) */
    json_object_set_new(summary, "mean_period_s", j->n_periods ? json_real(reb_genjob_mean_period_s(j)) : json_null());
    json_object_set_new(summary, "mean_shaft_hz", json_real(reb_speed_mean_hz(reb_synth_speed(j->synth))));
    json_object_set_new(meta, "summary", summary);
    const char *ext = reb_out_format_ext(j->p.format);
    static const char *const stems[] = {"signal", "marker", "speed"};
    for (size_t k = 0; k < 3; k++) {
        char name[64];
        snprintf(name, sizeof name, "%s%s", stems[k], ext);
        json_object_set_new(files, stems[k], json_string(name));
    }
    json_object_set_new(files, "impacts", json_string("impacts.csv"));
    json_object_set_new(meta, "files", files);
    char *text = json_dumps(meta, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
    json_decref(meta);
    return give_text(text, 1, buf, cap, len);
}
