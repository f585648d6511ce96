/* rebsim program: generate parameters <-> meta.json, one table for both directions.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "gen_params.h"

#include "cli.h"
#include "rebsim/bearing.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum { P_DOUBLE, P_DOUBLE_OR_NULL, P_U64, P_INT, P_SIZE, P_STR, P_ENUM } ptype;

typedef struct {
    const char *key;
    ptype type;
    size_t offset;
    const char *const *names; /* P_ENUM: names indexed by value, NULL-terminated */
} pfield;

const char *const gen_speed_names[] = {"constant", "sine", "ramp", "random", "file", NULL};
const char *const gen_interp_names[] = {"monotone", "linear", NULL};
const char *const gen_mode_names[] = {"paper", "overlap", NULL};
const char *const gen_amp_names[] = {"frf", "none", "power", NULL};

#define F(key, type, member) {key, type, offsetof(gen_params, member), NULL}
#define E(key, member, names) {key, P_ENUM, offsetof(gen_params, member), names}

/* Order matters only for readability of meta.json. */
static const pfield fields[] = {
    F("fs_hz", P_DOUBLE, cfg.fs_hz),
    F("duration_s", P_DOUBLE, cfg.duration_s),
    E("speed_profile", cfg.speed.kind, gen_speed_names),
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
    F("speed_file", P_STR, speed_path),
    F("speed_unit", P_STR, speed_unit),
    E("speed_interp", cfg.speed.interp, gen_interp_names),
    F("speed_hold_ends", P_INT, cfg.speed.hold_ends),
    F("order", P_DOUBLE, cfg.impacts.order),
    F("bearing", P_STR, bearing),
    F("fault", P_STR, fault),
    F("elements", P_DOUBLE, geom_n),
    F("element_diameter", P_DOUBLE, geom_d),
    F("pitch_diameter", P_DOUBLE, geom_D),
    F("contact_angle_deg", P_DOUBLE, geom_angle_deg),
    F("jitter", P_DOUBLE, cfg.impacts.jitter),
    F("start_phase", P_DOUBLE, cfg.impacts.start_phase),
    F("seed", P_U64, cfg.impacts.seed),
    E("pulse_mode", cfg.mode, gen_mode_names),
    E("amplitude", cfg.amp, gen_amp_names),
    F("amp_power", P_DOUBLE, cfg.amp_power),
    F("load_zone_depth", P_DOUBLE, cfg.load_zone_depth),
    F("cage_mod_depth", P_DOUBLE, cfg.cage_mod_depth),
    F("cage_order", P_DOUBLE, cfg.cage_order),
    F("amp_scatter", P_DOUBLE, cfg.amp_scatter),
    F("snr_db", P_DOUBLE_OR_NULL, cfg.snr_db),
    F("noise_seed", P_U64, cfg.noise_seed),
    F("background_file", P_STR, background_path),
    F("background_gain", P_DOUBLE, cfg.background_gain),
    F("background_fs_hz", P_DOUBLE, background_fs_hz),
    F("pulse_file", P_STR, pulse_path),
    F("pulse_fs_hz", P_DOUBLE, pulse_fs_hz),
    F("pulse_variable", P_STR, pulse_variable),
    F("pulse_start_s", P_DOUBLE, pulse_start_s),
    F("pulse_length_s", P_DOUBLE, pulse_length_s),
    F("pulse_remove_dc", P_INT, pulse_remove_dc),
    F("format", P_STR, format),
    F("block", P_SIZE, block),
    F("plot", P_INT, plot),
};
#undef F
#undef E

#define NFIELDS (sizeof fields / sizeof fields[0])

_Static_assert(sizeof(reb_speed_kind) == sizeof(int) && sizeof(reb_interp) == sizeof(int) &&
                   sizeof(reb_pulse_mode) == sizeof(int) && sizeof(reb_amp_mode) == sizeof(int),
               "enums are stored as int");

void gen_params_set_str(char **field, const char *value)
{
    free(*field);
    *field = value ? strdup(value) : NULL;
}

void gen_params_init(gen_params *p)
{
    memset(p, 0, sizeof *p);
    p->cfg = reb_gen_config_default();
    p->format = strdup("wav");
    p->block = 65536;
}

void gen_params_free(gen_params *p)
{
    json_decref(p->from_inputs);
    p->from_inputs = NULL;
    for (size_t i = 0; i < NFIELDS; i++)
        if (fields[i].type == P_STR) {
            char **s = (char **)((char *)p + fields[i].offset);
            free(*s);
            *s = NULL;
        }
}

static size_t enum_count(const char *const *names)
{
    size_t n = 0;
    while (names[n]) n++;
    return n;
}

json_t *gen_params_to_json(const gen_params *p)
{
    json_t *o = json_object();
    if (!o) return NULL;
    for (size_t i = 0; i < NFIELDS; i++) {
        const pfield *f = &fields[i];
        const char *at = (const char *)p + f->offset;
        json_t *v = NULL;
        double d;
        switch (f->type) {
        case P_DOUBLE: memcpy(&d, at, sizeof d); v = json_real(d); break;
        case P_DOUBLE_OR_NULL:
            memcpy(&d, at, sizeof d);
            v = isnan(d) ? json_null() : json_real(d);
            break;
        case P_U64: {
            uint64_t u;
            memcpy(&u, at, sizeof u);
            /* JSON integers are signed 64-bit in jansson: keep seeds exact as strings above 2^63 */
            char buf[32];
            snprintf(buf, sizeof buf, "%llu", (unsigned long long)u);
            v = u > (uint64_t)INT64_MAX ? json_string(buf) : json_integer((json_int_t)u);
            break;
        }
        case P_INT: {
            int k;
            memcpy(&k, at, sizeof k);
            v = json_integer(k);
            break;
        }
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
            break;
        }
        case P_ENUM: {
            int k;
            memcpy(&k, at, sizeof k);
            v = (k >= 0 && (size_t)k < enum_count(f->names)) ? json_string(f->names[k]) : json_null();
            break;
        }
        }
        if (!v || json_object_set_new(o, f->key, v) != 0) {
            json_decref(o);
            return NULL;
        }
    }
    return o;
}

static int fail(char *err, size_t len, const char *key, const char *why)
{
    snprintf(err, len, "meta.json: parameters.%s: %s", key, why);
    return -1;
}

int gen_params_from_json(gen_params *p, const json_t *meta, char *err, size_t err_len)
{
    const json_t *params = json_object_get(meta, "parameters");
    if (!json_is_object(params)) return fail(err, err_len, "", "missing object 'parameters'");
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)params, key, v) {
        size_t i = 0;
        while (i < NFIELDS && strcmp(fields[i].key, key) != 0) i++;
        if (i == NFIELDS) return fail(err, err_len, key, "unknown key");
        const pfield *f = &fields[i];
        char *at = (char *)p + f->offset;
        switch (f->type) {
        case P_DOUBLE_OR_NULL:
            if (json_is_null(v)) {
                double nan_v = NAN;
                memcpy(at, &nan_v, sizeof nan_v);
                break;
            }
            /* fall through */
        case P_DOUBLE: {
            if (!json_is_number(v)) return fail(err, err_len, key, "must be a number");
            double d = json_number_value(v);
            memcpy(at, &d, sizeof d);
            break;
        }
        case P_U64: {
            uint64_t u;
            if (json_is_integer(v) && json_integer_value(v) >= 0) u = (uint64_t)json_integer_value(v);
            else if (json_is_string(v)) {
                char *end = NULL;
                u = strtoull(json_string_value(v), &end, 10);
                if (!end || *end) return fail(err, err_len, key, "must be a non-negative integer");
            } else return fail(err, err_len, key, "must be a non-negative integer");
            memcpy(at, &u, sizeof u);
            break;
        }
        case P_INT: {
            if (!json_is_integer(v)) return fail(err, err_len, key, "must be an integer");
            int k = (int)json_integer_value(v);
            memcpy(at, &k, sizeof k);
            break;
        }
        case P_SIZE: {
            if (!json_is_integer(v) || json_integer_value(v) <= 0)
                return fail(err, err_len, key, "must be a positive integer");
            size_t z = (size_t)json_integer_value(v);
            memcpy(at, &z, sizeof z);
            break;
        }
        case P_STR: {
            char **s = (char **)(void *)at;
            if (json_is_null(v)) gen_params_set_str(s, NULL);
            else if (json_is_string(v)) gen_params_set_str(s, json_string_value(v));
            else return fail(err, err_len, key, "must be a string or null");
            break;
        }
        case P_ENUM: {
            if (!json_is_string(v)) return fail(err, err_len, key, "must be a string");
            size_t k = 0;
            while (f->names[k] && strcmp(f->names[k], json_string_value(v)) != 0) k++;
            if (!f->names[k]) return fail(err, err_len, key, "unknown value");
            int ki = (int)k;
            memcpy(at, &ki, sizeof ki);
            break;
        }
        }
    }
    return 0;
}

/* One message into err; returns -1. */
static int say(char *err, size_t len, const char *what, const char *detail)
{
    snprintf(err, len, "%s%s%s", what, detail ? ": " : "", detail ? detail : "");
    return -1;
}

int gen_params_resolve_order(gen_params *p, char *err, size_t err_len)
{
    if (!p->bearing && p->geom_n <= 0) {
        if (p->fault) return say(err, err_len, "--fault needs --bearing or a geometry (--elements ...)", NULL);
        return 0;
    }
    if (p->bearing && p->geom_n > 0) return say(err, err_len, "give either --bearing or a geometry, not both", NULL);
    reb_bearing_geometry g;
    if (p->bearing) {
        const reb_bearing_entry *e;
        if (reb_bearing_lookup(p->bearing, &e) != REB_OK) return say(err, err_len, "--bearing", reb_last_error());
        g = e->geometry;
    } else {
        if (p->geom_n != floor(p->geom_n) || !(p->geom_n < 1e9))
            return say(err, err_len, "--elements must be a whole number", NULL);
        g.n_elements = (size_t)p->geom_n;
        g.element_diameter = p->geom_d;
        g.pitch_diameter = p->geom_D;
        g.contact_angle_rad = p->geom_angle_deg * REB_CLI_PI / 180.0;
    }
    reb_fault_kind kind = REB_FAULT_OUTER;
    if (!p->fault) return say(err, err_len, "a bearing needs --fault outer|inner|ball|ball2|cage", NULL);
    int rc = reb_fault_kind_parse(p->fault, &kind);
    if (rc == REB_OK) rc = reb_bearing_order(&g, kind, &p->cfg.impacts.order);
    reb_bearing_orders all;
    if (rc == REB_OK) rc = reb_bearing_orders_compute(&g, &all);
    if (rc != REB_OK) return say(err, err_len, "bearing", reb_last_error()[0] ? reb_last_error() : reb_strerror(rc));
    if (!p->cage_order_given) p->cfg.cage_order = all.ftf;
    return 0;
}
