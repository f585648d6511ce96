/* Text tables (CSV with comma/semicolon/tab, or whitespace columns) and signals read from them.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/error_internal.h"
#include "io/io_internal.h"

#define REB__WS " \t\v\f"

static char *reb__trim_blanks(char *s)
{
    while (*s && strchr(REB__WS, *s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && strchr(REB__WS, s[n - 1]))
        s[--n] = '\0';
    return s;
}

/* A cell: blanks trimmed, then one pair of surrounding double quotes. */
static char *reb__trim(char *s)
{
    s = reb__trim_blanks(s);
    size_t n = strlen(s);
    /* "name" -> name: CSV writers often quote every field */
    if (n >= 2 && s[0] == '"' && s[n - 1] == '"') {
        s[n - 1] = '\0';
        s++;
    }
    return s;
}

/* Split line (modified in place) into cells. delim 0 = runs of blanks. */
static int reb__split(char *line, char delim, char ***cells, size_t *n, size_t *cap)
{
    size_t k = 0;
    char *p = line;
    for (;;) {
        char *cell;
        if (delim == 0) {
            while (*p && strchr(REB__WS, *p))
                p++;
            if (!*p) break;
            cell = p;
            while (*p && !strchr(REB__WS, *p))
                p++;
        } else {
            cell = p;
            while (*p && *p != delim)
                p++;
        }
        int last = *p == '\0';
        if (!last) *p++ = '\0';
        if (k == *cap) {
            size_t nc = *cap ? 2 * *cap : 16;
            char **c = reb__realloc_array(*cells, nc, sizeof *c);
            if (!c) return REB_ENOMEM;
            *cells = c;
            *cap = nc;
        }
        (*cells)[k++] = delim ? reb__trim(cell) : cell;
        if (last) break;
    }
    /* one trailing delimiter ("1,2,") is tolerated */
    if (delim && k > 1 && (*cells)[k - 1][0] == '\0') k--;
    *n = k;
    return REB_OK;
}

static int reb__parse_number(char *s, char delim, double *v)
{
    char *end;
    if (*s == '\0') return 0;
    errno = 0;
    *v = strtod(s, &end);
    if (*end == '\0') return 1; /* overflow gives +-HUGE_VAL = inf, rejected later for signals */
    /* semicolon tables usually come with a decimal comma: 1,25 */
    char *comma = strchr(s, ',');
    if (delim == ';' && comma && !strchr(s, '.') && !strchr(comma + 1, ',')) {
        *comma = '.';
        *v = strtod(s, &end);
        *comma = ',';
        return *end == '\0';
    }
    return 0;
}

/* 1 when the first line of the regular file f (rewound afterwards) holds a NUL byte, found in its
 * first 64 KiB: the table reader would refuse line 1 anyway, but only after reading the whole line
 * (an audio file of zeros without a newline byte: all of it). 0 otherwise, or when f is no regular
 * file (nothing is read from a pipe). */
static int reb__first_line_binary(FILE *f)
{
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) return 0;
    char b[65536];
    const size_t got = fread(b, 1, sizeof b, f);
    const char *nul = memchr(b, '\0', got), *nl = memchr(b, '\n', got);
    rewind(f); /* also clears a read error: the reader meets it again and names it */
    return nul && (!nl || nul < nl);
}

int reb__table_read_lines(reb_table *out, const char *path, size_t **line_of_row, const char *want)
{
    char eb[128];
    assert(out && path);
    memset(out, 0, sizeof *out);
    if (line_of_row) *line_of_row = NULL;
    FILE *f = fopen(path, "r");
    if (!f) return reb__error(REB_EIO, "cannot open '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    if (reb__first_line_binary(f)) {
        fclose(f);
        return reb__error(REB_EFORMAT, "%s line %zu: holds a NUL byte (binary file?)", path, (size_t)1);
    }
    locale_t old_locale = reb__c_locale_begin(); /* "1.5" means 1.5 under any setlocale */

    char *line = NULL, **cells = NULL, **names = NULL;
    size_t line_cap = 0, cells_cap = 0, n_cells = 0, n_cols = 0, n_rows = 0, row_cap = 0;
    size_t line_no = 0, *lines = NULL;
    double *data = NULL;
    int have_first = 0, rc = REB_OK;
    char delim = 0;
    size_t want_col = SIZE_MAX; /* want's column: only its cells are parsed as numbers */
    ssize_t len;
    errno = 0;
    while ((len = getline(&line, &line_cap, f)) >= 0) {
        line_no++;
        char *s = line;
        if (line_no == 1 && (unsigned char)s[0] == 0xEF && (unsigned char)s[1] == 0xBB &&
            (unsigned char)s[2] == 0xBF)
            s += 3;
        if ((size_t)len != strlen(line)) {
            rc = reb__error(REB_EFORMAT, "%s line %zu: holds a NUL byte (binary file?)", path, line_no);
            goto done;
        }
        char *hash = strchr(s, '#');
        if (hash) *hash = '\0';
        s[strcspn(s, "\r\n")] = '\0';
        /* blanks only: quotes belong to the cells ('"t","x"' lost its outer quotes to a whole-line
         * trim and read as the names t" and "x) */
        s = reb__trim_blanks(s);
        if (*s == '\0') continue;
        if (!have_first) delim = strchr(s, ';') ? ';' : strchr(s, ',') ? ',' : strchr(s, '\t') ? '\t' : 0;
        rc = reb__split(s, delim, &cells, &n_cells, &cells_cap);
        if (rc) goto done;
        if (n_cells == 0) continue; /* nothing but blanks between quotes: as a blank line */
        if (!have_first) {
            have_first = 1;
            n_cols = n_cells;
            int numeric = 1;
            double v;
            for (size_t c = 0; c < n_cells && numeric; c++)
                numeric = reb__parse_number(cells[c], delim, &v);
            if (!numeric) {
                names = reb__calloc_array(n_cols, sizeof *names);
                if (!names) {
                    rc = REB_ENOMEM;
                    goto done;
                }
                for (size_t c = 0; c < n_cols; c++)
                    if (!(names[c] = reb__strdup(cells[c]))) {
                        rc = REB_ENOMEM;
                        goto done;
                    }
                for (size_t c = 0; want && c < n_cols && want_col == SIZE_MAX; c++)
                    if (reb__strcasecmp(names[c], want) == 0) want_col = c;
                if (want && want_col == SIZE_MAX) {
                    rc = reb__error(REB_ENODATA, "%s: no column '%s'", path, want);
                    goto done;
                }
                continue;
            }
        }
        if (n_cells != n_cols) {
            rc = reb__error(REB_EFORMAT, "%s line %zu: %zu column%s, expected %zu", path, line_no, n_cells,
                            n_cells == 1 ? "" : "s", n_cols);
            goto done;
        }
        if (want && want_col == SIZE_MAX) { /* a first line of numbers: no header, no names */
            rc = reb__error(REB_ENODATA, "%s: no column '%s' (the table has no header line)", path, want);
            goto done;
        }
        const size_t kept = want ? 1 : n_cols, c0 = want ? want_col : 0;
        if (n_rows == row_cap) {
            size_t nc = row_cap ? 2 * row_cap : 1024;
            double *d = reb__realloc_array(data, nc, kept * sizeof *d);
            size_t *l = reb__realloc_array(lines, nc, sizeof *l);
            if (d) data = d;
            if (l) lines = l;
            if (!d || !l) {
                rc = REB_ENOMEM;
                goto done;
            }
            row_cap = nc;
        }
        for (size_t c = c0; c < c0 + kept; c++)
            if (!reb__parse_number(cells[c], delim, &data[n_rows * kept + (c - c0)])) {
                rc = reb__error(REB_EFORMAT, "%s line %zu, column %zu: '%.40s' is not a number", path,
                                line_no, c + 1, cells[c]);
                goto done;
            }
        lines[n_rows++] = line_no;
    }
    if (ferror(f)) {
        rc = reb__error(REB_EIO, "cannot read '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
        goto done;
    }
    if (n_rows == 0) {
        rc =
            reb__error(REB_ENODATA, "%s: no data rows%s", path, names ? " (only a header)" : " (empty file)");
        goto done;
    }
    if (want) { /* the one column, under its own name */
        char *keep = names[want_col];
        names[want_col] = names[0];
        names[0] = keep;
        for (size_t c = 1; c < n_cols; c++) free(names[c]);
        n_cols = 1;
    }
    out->n_rows = n_rows;
    out->n_cols = n_cols;
    out->data = data;
    out->names = names;
    data = NULL;
    names = NULL;
    if (line_of_row) {
        *line_of_row = lines;
        lines = NULL;
    }
done:
    if (names)
        for (size_t c = 0; c < n_cols; c++)
            free(names[c]);
    free(names);
    free(data);
    free(lines);
    free(cells);
    free(line);
    fclose(f);
    reb__c_locale_end(old_locale);
    return rc;
}

int reb_table_read(reb_table *out, const char *path)
{
    size_t *lines = NULL;
    int rc = reb__table_read_lines(out, path, &lines, NULL);
    if (rc == REB_OK) out->line = lines;
    return rc;
}

int reb_table_read_column(const char *path, const char *name, double **x, size_t *n)
{
    assert(path && name && x && n);
    *x = NULL;
    *n = 0;
    reb_table t;
    int rc = reb__table_read_lines(&t, path, NULL, name);
    if (rc) return rc;
    *x = t.data;
    *n = t.n_rows;
    t.data = NULL;
    reb_table_free(&t);
    return REB_OK;
}

void reb_table_free(reb_table *t)
{
    if (!t) return;
    if (t->names)
        for (size_t c = 0; c < t->n_cols; c++)
            free(t->names[c]);
    free(t->names);
    free(t->data);
    free(t->line);
    memset(t, 0, sizeof *t);
}

int reb_table_column(const reb_table *t, const char *name)
{
    assert(t && name);
    if (!t->names) return -1;
    for (size_t c = 0; c < t->n_cols; c++)
        if (reb__strcasecmp(t->names[c], name) == 0) return (int)c;
    return -1;
}

int reb__uniform_time(const double *t, size_t n, size_t stride, size_t *bad, double *fs_hz)
{
    /* order first, so that a step back is reported as such and not as non-uniform */
    for (size_t r = 0; r < n; r++) {
        *bad = r;
        if (!isfinite(t[r * stride])) return REB__TIME_NOT_FINITE;
        if (r > 0 && !(t[r * stride] > t[(r - 1) * stride])) return REB__TIME_NOT_INCREASING;
    }
    const double dt = (t[(n - 1) * stride] - t[0]) / (double)(n - 1);
    *fs_hz = 1.0 / dt;
    /* a subnormal step (1e-310 s) gives fs = inf, and 0 * inf = NaN sample indices downstream */
    *bad = n - 1;
    if (!(dt >= DBL_MIN) || !isfinite(*fs_hz)) return REB__TIME_BAD_STEP;
    for (size_t r = 1; r < n; r++) {
        *bad = r;
        if (fabs((t[r * stride] - t[(r - 1) * stride]) - dt) > 1e-6 * dt) return REB__TIME_NOT_UNIFORM;
    }
    return REB__TIME_OK;
}

/* A time column as printed by a program: every time within a quarter step of the uniform grid
 * through the first and last time. Times printed with fewer digits than the step needs (%.9f at
 * 48 kHz: 5e-5 of a step) pass; a missing or repeated sample shifts the following times by a whole
 * step (at least half a step off the grid somewhere) and is caught. *off = deviation in steps. */
static int reb__printed_time(const double *t, size_t n, size_t stride, size_t *bad, double *fs_hz, double *off)
{
    *off = 0;
    int why = reb__uniform_time(t, n, stride, bad, fs_hz);
    if (why != REB__TIME_NOT_UNIFORM) return why;
    const double t0 = t[0], dt = 1.0 / *fs_hz;
    for (size_t r = 0; r < n; r++) {
        *bad = r;
        *off = (t[r * stride] - (t0 + (double)r * dt)) / dt;
        if (fabs(*off) > 0.25) return REB__TIME_NOT_UNIFORM;
    }
    return REB__TIME_OK;
}

/* A header name that means time: t, time, timestamp, or those followed by a unit ("t_s", "time [s]"). */
static int reb__is_time_name(const char *name)
{
    static const char *const stems[] = {"timestamp", "time", "t"};
    for (size_t i = 0; i < 3; i++) {
        size_t k = strlen(stems[i]);
        char head[16];
        snprintf(head, sizeof head, "%.*s", (int)k, name);
        if (reb__strcasecmp(head, stems[i]) != 0) continue;
        char c = name[k];
        if (c == '\0' || c == '_' || c == ' ' || c == '[' || c == '(' || c == '/') return 1;
    }
    return 0;
}

static void reb__list_names(const reb_table *t, char *buf, size_t len)
{
    size_t used = 0;
    buf[0] = '\0';
    for (size_t c = 0; c < t->n_cols && used + 1 < len; c++) {
        int k = snprintf(buf + used, len - used, "%s%s", c ? ", " : "", t->names[c]);
        if (k < 0) break;
        used += (size_t)k;
    }
}

int reb__read_text(const char *path, const reb_read_options *opt, double **x, size_t *n, double *fs_hz,
                   reb__read_info *ri)
{
    reb_table t;
    size_t *lines;
    double *y = NULL;
    int rc = reb__table_read_lines(&t, path, &lines, NULL);
    if (rc) return rc;
    const size_t nr = t.n_rows, nc = t.n_cols;
    /* Without a header, two or more columns mean time in the first; with a header its name says. */
    int has_time = nc >= 2 && (!t.names || reb__is_time_name(t.names[0]));
    size_t col;
    if (opt->variable) {
        int c = reb_table_column(&t, opt->variable);
        if (c < 0) {
            char list[200];
            if (t.names) reb__list_names(&t, list, sizeof list);
            rc = reb__error(REB_ENODATA, "%s: no column named '%s' (%s%s)", path, opt->variable,
                            t.names ? "columns: " : "the file has no header line", t.names ? list : "");
            goto done;
        }
        if (c == 0 && has_time) {
            rc = reb__error(REB_EINVAL, "%s: column '%s' is the time column", path, opt->variable);
            goto done;
        }
        col = (size_t)c;
    } else {
        size_t nv = nc - (size_t)has_time;
        if (opt->channel >= nv) {
            rc = reb__error(REB_ERANGE, "%s: value column %zu requested but the file has %zu (0-based%s)",
                            path, opt->channel, nv, has_time ? ", time column not counted" : "");
            goto done;
        }
        col = (size_t)has_time + opt->channel;
    }
    double file_fs = 0;
    if (has_time) {
        if (nr < 2) {
            rc = reb__error(REB_EFORMAT, "%s: a time column needs at least two rows", path);
            goto done;
        }
        size_t bad;
        double off;
        int why = reb__printed_time(t.data, nr, nc, &bad, &file_fs, &off);
        if (why == REB__TIME_NOT_FINITE)
            rc = reb__error(REB_EFORMAT, "%s line %zu: time %g is not finite", path, lines[bad],
                            t.data[bad * nc]);
        else if (why == REB__TIME_NOT_INCREASING)
            rc = reb__error(REB_EFORMAT, "%s line %zu: time %.17g is not after the previous %.17g", path,
                            lines[bad], t.data[bad * nc], t.data[(bad - 1) * nc]);
        else if (why == REB__TIME_BAD_STEP)
            rc = reb__error(REB_EFORMAT,
                            "%s line %zu: time step %.3g s is too small to give a sampling rate (1 / step is "
                            "not a finite number)",
                            path, lines[bad], (t.data[(nr - 1) * nc] - t.data[0]) / (double)(nr - 1));
        else if (why == REB__TIME_NOT_UNIFORM)
            rc = reb__error(REB_EFORMAT,
                            "%s line %zu: time %.9g s lies %.2f steps off the uniform grid of step %.9g s "
                            "(a missing sample or a rate change? samples must be uniform; else drop the time "
                            "column and give --fs)",
                            path, lines[bad], t.data[bad * nc], off, 1.0 / file_fs);
        if (rc) goto done;
    }
    size_t i0, cnt;
    rc = reb__region(path, opt, file_fs, nr, fs_hz, &i0, &cnt, &y);
    if (rc) goto done;
    for (size_t i = 0; i < cnt; i++) {
        y[i] = t.data[(i0 + i) * nc + col];
        if (!isfinite(y[i])) {
            rc = reb__error(REB_EFORMAT, "%s line %zu, column %zu: sample %zu is %s", path, lines[i0 + i],
                            col + 1, i0 + i, isnan(y[i]) ? "NaN" : "infinite");
            goto done;
        }
    }
    *x = y;
    *n = cnt;
    ri->first = i0;
    ri->channels = opt->variable ? 1 : nc - (size_t)has_time; /* a column named is a choice made */
    y = NULL;
done:
    free(y);
    free(lines);
    reb_table_free(&t);
    return rc;
}
