/* rebsim program: the analysis pipeline's tables into result files, its summary as attributes, and
 * its messages with the program's option names.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "cli.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rebsim/error.h"

int cli_results_emit(void *ctx, const reb_results_table *t)
{
    cli_results *c = ctx;
    for (size_t i = 0; c->skip && c->skip[i]; i++)
        if (strcmp(t->name, c->skip[i]) == 0) return REB_OK;
    return reb_results_add_table(c->res, t);
}

/* Members of the JSON object o as attributes of the group path: numbers and booleans as numbers,
 * strings as strings, objects as sub-groups, arrays of objects as sub-groups "<key>/h<harmonic>"
 * (or "<key>/i<index>" without a harmonic), arrays of strings joined by "; ". */
static int attrs_of(reb_results *res, const char *path, json_t *o)
{
    const char *key;
    json_t *v;
    int rc = REB_OK;
    json_object_foreach(o, key, v)
    {
        char sub[1024];
        snprintf(sub, sizeof sub, "%s%s%s", path, path[0] ? "/" : "", key);
        if (json_is_number(v)) rc = reb_results_attr_number(res, path, key, json_number_value(v));
        else if (json_is_boolean(v)) rc = reb_results_attr_number(res, path, key, json_is_true(v) ? 1.0 : 0.0);
        else if (json_is_null(v)) rc = reb_results_attr_number(res, path, key, NAN);
        else if (json_is_string(v)) rc = reb_results_attr_string(res, path, key, json_string_value(v));
        else if (json_is_object(v)) rc = attrs_of(res, sub, v);
        else if (json_is_array(v)) {
            size_t i;
            json_t *e;
            char joined[4096] = "";
            json_array_foreach(v, i, e)
            {
                if (json_is_object(e)) {
                    char el[1100];
                    json_t *h = json_object_get(e, "harmonic");
                    if (json_is_integer(h)) snprintf(el, sizeof el, "%s/h%lld", sub, (long long)json_integer_value(h));
                    else snprintf(el, sizeof el, "%s/i%zu", sub, i);
                    rc = attrs_of(res, el, e);
                } else if (json_is_string(e)) {
                    size_t l = strlen(joined);
                    snprintf(joined + l, sizeof joined - l, "%s%s", l ? "; " : "", json_string_value(e));
                }
                if (rc) break;
            }
            if (!rc && joined[0]) rc = reb_results_attr_string(res, path, key, joined);
        }
        if (rc) break;
    }
    return rc;
}

int cli_results_summary_attrs(reb_results *res, const char *summary_json)
{
    json_error_t err;
    json_t *js = json_loads(summary_json, 0, &err);
    if (!js) return REB_EINVAL;
    int rc = attrs_of(res, "", js);
    json_decref(js);
    return rc;
}

int cli_pipeline_error(const char *cmd, const char *what, int code)
{
    if (code == REB_ECANCELED && cli_interrupt_check(cmd)) return REB_EXIT_FAIL;
    const char *msg = reb_last_error();
    if (!msg[0]) msg = reb_strerror(code);
    char named[1024];
    cli_name_options(msg, NULL, named, sizeof named);
    /* a field of the configuration opened the message ("envelope.hp_hz: ..."): it now opens with
     * the option, which says what it is about */
    if (named[0] == '-' && named[1] == '-') cli_error(cmd, "%s", named);
    else cli_error(cmd, "%s: %s", what, named);
    return REB_EXIT_FAIL;
}
