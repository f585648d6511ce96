/* Shaft-speed files: rows of (time in s, speed in rpm or Hz), every row checked with its line.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/error_internal.h"
#include "io/io_internal.h"

/* Does name contain word (ASCII, case-insensitive)? */
static int reb__contains_ci(const char *name, const char *word)
{
    for (const char *p = name; *p; p++) {
        size_t k = 0;
        while (word[k] && p[k] && tolower((unsigned char)p[k]) == word[k]) k++;
        if (!word[k]) return 1;
    }
    return 0;
}

/* Unit named by a header cell: 1 rpm, 0 Hz, -1 neither. */
static int reb__header_unit(const char *name)
{
    if (reb__contains_ci(name, "rpm") || reb__contains_ci(name, "rev/min")) return 1;
    if (reb__contains_ci(name, "hz") || reb__contains_ci(name, "rev/s")) return 0;
    return -1;
}

int reb_speed_file_read(const char *path, const char *unit, double **t_s, double **shaft_hz, size_t *n)
{
    assert(path && t_s && shaft_hz && n);
    *t_s = *shaft_hz = NULL;
    *n = 0;
    if (unit && reb__strcasecmp(unit, "rpm") != 0 && reb__strcasecmp(unit, "hz") != 0)
        return reb__error(REB_EINVAL, "speed unit '%s' is not rpm or hz", unit);
    reb_table tab;
    int rc = reb_table_read(&tab, path);
    if (rc != REB_OK) return rc;
    double *t = NULL, *hz = NULL;
    if (tab.n_cols < 2) {
        rc = reb__error(REB_EFORMAT, "%s: needs two columns (time s, speed), found %zu", path, tab.n_cols);
        goto done;
    }
    /* speed in the first later column whose header names rpm or Hz, else the second column */
    size_t col = 1;
    int scale_rpm = -1;
    if (tab.names)
        for (size_t c = 1; c < tab.n_cols && scale_rpm < 0; c++)
            if ((scale_rpm = reb__header_unit(tab.names[c])) >= 0) col = c;
    if (unit) scale_rpm = reb__strcasecmp(unit, "rpm") == 0; /* the caller's unit wins */
    if (scale_rpm < 0) {
        rc = reb__error(REB_EINVAL, "%s: unit unknown: give speed_unit rpm|hz or a header naming rpm or hz", path);
        goto done;
    }
    const char *un = scale_rpm ? "rpm" : "Hz";
    for (size_t r = 0; r < tab.n_rows; r++) {
        const double tr = tab.data[r * tab.n_cols], v = tab.data[r * tab.n_cols + col];
        const size_t line = tab.line[r];
        if (!isfinite(tr)) rc = reb__error(REB_EFORMAT, "%s line %zu: time is not finite", path, line);
        else if (r > 0 && !(tr > tab.data[(r - 1) * tab.n_cols]))
            rc = reb__error(REB_EFORMAT,
                            "%s line %zu: time %.9g s is not after the previous row's %.9g s (times must increase)",
                            path, line, tr, tab.data[(r - 1) * tab.n_cols]);
        else if (isnan(v)) rc = reb__error(REB_EFORMAT, "%s line %zu: speed is NaN", path, line);
        else if (v < 0 || !isfinite(v))
            rc = reb__error(REB_EFORMAT, "%s line %zu: speed %g %s is %s", path, line, v, un,
                            v < 0 ? "negative" : "infinite");
        if (rc) goto done;
    }
    t = reb__malloc_array(tab.n_rows, sizeof *t);
    hz = reb__malloc_array(tab.n_rows, sizeof *hz);
    if (!t || !hz) {
        rc = REB_ENOMEM;
        goto done;
    }
    for (size_t r = 0; r < tab.n_rows; r++) {
        t[r] = tab.data[r * tab.n_cols];
        hz[r] = tab.data[r * tab.n_cols + col] / (scale_rpm ? 60.0 : 1.0);
    }
    *t_s = t;
    *shaft_hz = hz;
    *n = tab.n_rows;
    t = hz = NULL;
done:
    free(t);
    free(hz);
    reb_table_free(&tab);
    return rc;
}
