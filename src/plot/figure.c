/* rebsim figure layer: the retained figure description (panels, labels, copied series) and the
 * min/max decimation. Drawing with PLplot is in render.c.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/error_internal.h"
#include "rebsim/io.h"
#include "plot/plot_internal.h"

#define REB__MAX_PANELS 8
#define REB__MAX_POINTS ((size_t)INT32_MAX)

reb_figure_config reb_figure_config_default(void)
{
    reb_figure_config c;
    c.width_px = 1200;
    c.height_px = 700;
    c.font_scale = 1.0;
    c.title = NULL;
    c.caption = NULL;
    return c;
}

reb_series_opts reb_series_opts_default(void)
{
    reb_series_opts o;
    o.style = REB_STYLE_LINE;
    o.color = REB_COLOR_AUTO;
    o.line_width = 1.5;
    o.marker_scale = 1.0;
    o.dashed = 0;
    o.baseline = 0.0;
    o.label = NULL;
    return o;
}

/* A copy of s for drawing; NULL stays NULL. *ok is cleared on allocation failure. Malformed UTF-8
 * (a file name of arbitrary bytes in a footer) becomes '?': PLplot refuses it when the figure is
 * rendered ("UTF-8 string is malformed"), late and for the whole figure. */
static char *dup_text(const char *s, int *ok)
{
    if (!s) return NULL;
    size_t n = strlen(s) + 1;
    char *d = reb__malloc_array(n, 1);
    if (!d) {
        *ok = 0;
        return NULL;
    }
    reb_utf8_sanitize(s, d, n);
    return d;
}

/* Replace *dst by a copy of src; REB_OK or REB_ENOMEM (then *dst is unchanged). */
static int set_text(char **dst, const char *src)
{
    int ok = 1;
    char *d = dup_text(src, &ok);
    if (!ok) return REB_ENOMEM;
    free(*dst);
    *dst = d;
    return REB_OK;
}

static int color_valid(int c)
{
    return c == REB_COLOR_AUTO || c == REB_COLOR_BLACK || (c >= 0 && c < REB_PLOT_NCOLORS);
}

int reb_figure_create(reb_figure **out, const reb_figure_config *cfg, size_t n_panels)
{
    assert(out && cfg);
    *out = NULL;
    if (cfg->width_px < 200 || cfg->width_px > 8000 || cfg->height_px < 150 || cfg->height_px > 8000)
        return reb__error(REB_EINVAL, "figure size %zu x %zu pixels outside 200..8000 x 150..8000",
                          cfg->width_px, cfg->height_px);
    if (!(cfg->font_scale >= 0.3 && cfg->font_scale <= 4.0))
        return reb__error(REB_EINVAL, "figure font scale %g outside 0.3..4", cfg->font_scale);
    if (n_panels < 1 || n_panels > REB__MAX_PANELS)
        return reb__error(REB_EINVAL, "figure panel count %zu outside 1..%d", n_panels, REB__MAX_PANELS);

    reb_figure *f = reb__calloc_array(1, sizeof *f);
    if (!f) return REB_ENOMEM;
    int ok = 1;
    f->cfg = *cfg;
    f->title = dup_text(cfg->title, &ok);
    f->caption = dup_text(cfg->caption, &ok);
    f->cfg.title = f->title;
    f->cfg.caption = f->caption;
    f->panels = reb__calloc_array(n_panels, sizeof *f->panels);
    if (!ok || !f->panels) goto fail;
    f->n_panels = n_panels;
    for (size_t i = 0; i < n_panels; i++) {
        reb_panel *p = &f->panels[i];
        p->xmin = p->xmax = p->ymin = p->ymax = NAN;
        p->scale = REB_SCALE_LINEAR;
        p->db_ref = 1.0;
        p->db_range = 100.0;
        p->legend = REB_LEGEND_TOP_RIGHT;
    }
    *out = f;
    return REB_OK;
fail:
    reb_figure_destroy(f);
    return reb__error(REB_ENOMEM, "out of memory creating a figure");
}

void reb_figure_destroy(reb_figure *f)
{
    if (!f) return;
    for (size_t i = 0; i < f->n_panels; i++) {
        reb_panel *p = &f->panels[i];
        free(p->xlabel);
        free(p->ylabel);
        free(p->title);
        free(p->note);
        for (size_t k = 0; k < p->n_series; k++) {
            free(p->series[k].x);
            free(p->series[k].y);
            free(p->series[k].label);
        }
        free(p->series);
        for (size_t k = 0; k < p->n_lines; k++) free(p->lines[k].label);
        free(p->lines);
        for (size_t k = 0; k < p->n_errbars; k++) {
            free(p->errbars[k].x);
            free(p->errbars[k].lo);
            free(p->errbars[k].hi);
        }
        free(p->errbars);
        if (p->image) {
            free(p->image->z);
            free(p->image->xe);
            free(p->image->ye);
            free(p->image->zlabel);
            free(p->image);
        }
    }
    free(f->panels);
    free(f->title);
    free(f->caption);
    free(f);
}

size_t reb_figure_panel_count(const reb_figure *f)
{
    assert(f);
    return f->n_panels;
}

reb_panel *reb_figure_panel(reb_figure *f, size_t i)
{
    assert(f && i < f->n_panels);
    return &f->panels[i];
}

int reb_panel_set_labels(reb_panel *p, const char *xlabel, const char *ylabel, const char *title)
{
    assert(p);
    if (set_text(&p->xlabel, xlabel) || set_text(&p->ylabel, ylabel) || set_text(&p->title, title))
        return reb__error(REB_ENOMEM, "out of memory copying panel labels");
    return REB_OK;
}

int reb_panel_set_note(reb_panel *p, const char *note)
{
    assert(p);
    if (set_text(&p->note, note)) return reb__error(REB_ENOMEM, "out of memory copying a panel note");
    return REB_OK;
}

static int set_lim(const char *axis, double lo, double hi, double *lo_dst, double *hi_dst)
{
    if (isinf(lo) || isinf(hi))
        return reb__error(REB_EINVAL, "panel %s limit is infinite", axis);
    if (!isnan(lo) && !isnan(hi) && !(lo < hi))
        return reb__error(REB_EINVAL, "panel %s limits %g .. %g: minimum must be below maximum", axis, lo, hi);
    *lo_dst = lo;
    *hi_dst = hi;
    return REB_OK;
}

int reb_panel_set_xlim(reb_panel *p, double xmin, double xmax)
{
    assert(p);
    return set_lim("x", xmin, xmax, &p->xmin, &p->xmax);
}

int reb_panel_set_ylim(reb_panel *p, double ymin, double ymax)
{
    assert(p);
    return set_lim("y", ymin, ymax, &p->ymin, &p->ymax);
}

int reb_panel_set_yscale(reb_panel *p, reb_axis_scale scale, double db_ref, double db_range)
{
    assert(p);
    if (scale != REB_SCALE_LINEAR && scale != REB_SCALE_LOG10 && scale != REB_SCALE_DB)
        return reb__error(REB_EINVAL, "unknown y-axis scale %d", (int)scale);
    if (!(db_ref > 0.0) || !isfinite(db_ref))
        return reb__error(REB_EINVAL, "dB reference %g must be finite and > 0", db_ref);
    if (!(db_range > 0.0) || !isfinite(db_range))
        return reb__error(REB_EINVAL, "dB range %g must be finite and > 0", db_range);
    p->scale = scale;
    p->db_ref = db_ref;
    p->db_range = db_range;
    return REB_OK;
}

int reb_panel_set_legend(reb_panel *p, reb_legend_pos pos)
{
    assert(p);
    if ((int)pos < 0 || pos > REB_LEGEND_NONE)
        return reb__error(REB_EINVAL, "unknown legend position %d", (int)pos);
    p->legend = pos;
    return REB_OK;
}

static int add_series(reb_panel *p, const double *x, double x0, double dx, const double *y, size_t n,
                      const reb_series_opts *opts)
{
    assert(p && y && opts);
    if (n == 0 || n > REB__MAX_POINTS)
        return reb__error(REB_EINVAL, "series length %zu outside 1..%zu", n, REB__MAX_POINTS);
    if (!x && (!isfinite(x0) || !isfinite(dx) || !(dx > 0.0)))
        return reb__error(REB_EINVAL, "uniform series x0 %g, dx %g: need finite x0 and dx > 0", x0, dx);
    if ((int)opts->style < 0 || opts->style > REB_STYLE_LINE_MARKERS)
        return reb__error(REB_EINVAL, "unknown series style %d", (int)opts->style);
    if (!color_valid(opts->color)) return reb__error(REB_EINVAL, "series colour %d invalid", opts->color);
    if (!(opts->line_width > 0.0 && opts->line_width <= 50.0))
        return reb__error(REB_EINVAL, "series line width %g outside (0, 50]", opts->line_width);
    if (!(opts->marker_scale > 0.0 && opts->marker_scale <= 20.0))
        return reb__error(REB_EINVAL, "series marker scale %g outside (0, 20]", opts->marker_scale);
    if (!isfinite(opts->baseline)) return reb__error(REB_EINVAL, "series stem baseline is not finite");

    if (p->n_series == p->cap_series) {
        size_t cap = p->cap_series ? 2 * p->cap_series : 4;
        reb__series *s = reb__realloc_array(p->series, cap, sizeof *s);
        if (!s) return REB_ENOMEM;
        p->series = s;
        p->cap_series = cap;
    }
    reb__series s;
    memset(&s, 0, sizeof s);
    int ok = 1;
    s.x = reb__malloc_array(n, sizeof *s.x);
    s.y = reb__malloc_array(n, sizeof *s.y);
    s.label = dup_text(opts->label, &ok);
    if (!s.x || !s.y || !ok) {
        free(s.x);
        free(s.y);
        free(s.label);
        return reb__error(REB_ENOMEM, "out of memory copying a series of %zu points", n);
    }
    memcpy(s.y, y, n * sizeof *s.y);
    if (x)
        memcpy(s.x, x, n * sizeof *s.x);
    else
        for (size_t i = 0; i < n; i++) s.x[i] = x0 + (double)i * dx;
    s.n = n;
    s.opts = *opts;
    s.opts.label = s.label;
    if (opts->color == REB_COLOR_AUTO)
        s.color = (int)(p->next_color++ % REB_PLOT_NCOLORS);
    else
        s.color = opts->color;
    s.monotone = 1;
    for (size_t i = 1; i < n && s.monotone; i++)
        if (!(s.x[i] >= s.x[i - 1])) s.monotone = 0;
    p->series[p->n_series++] = s;
    return REB_OK;
}

int reb_panel_add_series(reb_panel *p, const double *x, const double *y, size_t n,
                         const reb_series_opts *opts)
{
    assert(x);
    return add_series(p, x, 0.0, 1.0, y, n, opts);
}

int reb_panel_add_series_uniform(reb_panel *p, double x0, double dx, const double *y, size_t n,
                                 const reb_series_opts *opts)
{
    return add_series(p, NULL, x0, dx, y, n, opts);
}

static int add_line(reb_panel *p, double v, const char *label, int color, int vertical)
{
    assert(p);
    if (!isfinite(v)) return reb__error(REB_EINVAL, "reference line position is not finite");
    if (!color_valid(color)) return reb__error(REB_EINVAL, "reference line colour %d invalid", color);
    if (p->n_lines == p->cap_lines) {
        size_t cap = p->cap_lines ? 2 * p->cap_lines : 8;
        reb__refline *l = reb__realloc_array(p->lines, cap, sizeof *l);
        if (!l) return REB_ENOMEM;
        p->lines = l;
        p->cap_lines = cap;
    }
    int ok = 1;
    reb__refline l;
    l.v = v;
    l.label = dup_text(label, &ok);
    if (!ok) return reb__error(REB_ENOMEM, "out of memory copying a line label");
    /* Fault-frequency lines default to red so they stand apart from the data colours. */
    l.color = color == REB_COLOR_AUTO ? 3 : color;
    l.vertical = vertical;
    p->lines[p->n_lines++] = l;
    return REB_OK;
}

int reb_panel_add_vline(reb_panel *p, double x, const char *label, int color)
{
    return add_line(p, x, label, color, 1);
}

int reb_panel_add_hline(reb_panel *p, double y, const char *label, int color)
{
    return add_line(p, y, label, color, 0);
}

int reb_panel_add_harmonics(reb_panel *p, double f0, size_t n_harmonics, const char *name, int color)
{
    assert(p);
    if (!(f0 > 0.0) || !isfinite(f0)) return reb__error(REB_EINVAL, "harmonic base %g must be finite and > 0", f0);
    if (n_harmonics < 1 || n_harmonics > 1000)
        return reb__error(REB_EINVAL, "harmonic count %zu outside 1..1000", n_harmonics);
    for (size_t k = 1; k <= n_harmonics; k++) {
        char buf[96];
        if (name)
            (void)snprintf(buf, sizeof buf, "%zux %.80s", k, name);
        int rc = add_line(p, (double)k * f0, name ? buf : NULL, color, 1);
        if (rc) return rc;
    }
    return REB_OK;
}

int reb_panel_add_errorbars(reb_panel *p, const double *x, const double *ylo, const double *yhi, size_t n, int color)
{
    assert(p && x && ylo && yhi);
    if (n == 0 || n > REB__MAX_POINTS) return reb__error(REB_EINVAL, "error bars: count %zu outside 1..%zu", n, REB__MAX_POINTS);
    if (!color_valid(color) || color == REB_COLOR_AUTO)
        return reb__error(REB_EINVAL, "error bars: colour %d invalid (a palette index or black)", color);
    if (p->n_errbars == p->cap_errbars) {
        size_t cap = p->cap_errbars ? 2 * p->cap_errbars : 4;
        reb__errbars *e = reb__realloc_array(p->errbars, cap, sizeof *e);
        if (!e) return REB_ENOMEM;
        p->errbars = e;
        p->cap_errbars = cap;
    }
    reb__errbars e = {reb__malloc_array(n, sizeof(double)), reb__malloc_array(n, sizeof(double)),
                      reb__malloc_array(n, sizeof(double)), n, color};
    if (!e.x || !e.lo || !e.hi) {
        free(e.x);
        free(e.lo);
        free(e.hi);
        return reb__error(REB_ENOMEM, "out of memory copying %zu error bars", n);
    }
    memcpy(e.x, x, n * sizeof *x);
    memcpy(e.lo, ylo, n * sizeof *ylo);
    memcpy(e.hi, yhi, n * sizeof *yhi);
    p->errbars[p->n_errbars++] = e;
    return REB_OK;
}

reb_image_opts reb_image_opts_default(void)
{
    reb_image_opts o;
    o.zmin = o.zmax = NAN;
    o.zlabel = NULL;
    o.zscale = REB_SCALE_LINEAR;
    o.db_ref = 1.0;
    o.db_range = 60.0;
    return o;
}

static int edges_ok(const double *e, size_t n)
{
    for (size_t i = 0; i <= n; i++)
        if (!isfinite(e[i]) || (i > 0 && !(e[i] > e[i - 1]))) return 0;
    return 1;
}

int reb_panel_add_image(reb_panel *p, const double *z, size_t nx, size_t ny, const double *x_edges,
                        const double *y_edges, const reb_image_opts *o)
{
    assert(p && z && x_edges && y_edges && o);
    if (p->image) return reb__error(REB_EINVAL, "image: the panel has one already");
    if (nx < 1 || ny < 1 || nx > 8192 || ny > 8192)
        return reb__error(REB_EINVAL, "image: %zu x %zu cells outside 1..8192 each", nx, ny);
    if (!edges_ok(x_edges, nx) || !edges_ok(y_edges, ny))
        return reb__error(REB_EINVAL, "image: cell edges must be finite and strictly increasing");
    if (o->zscale != REB_SCALE_LINEAR && o->zscale != REB_SCALE_DB)
        return reb__error(REB_EINVAL, "image: colour scale must be linear or dB");
    if (!(o->db_ref > 0.0) || !(o->db_range > 0.0) || (!isnan(o->zmin) && !isnan(o->zmax) && !(o->zmin < o->zmax)))
        return reb__error(REB_EINVAL, "image: dB reference and range must be > 0, zmin < zmax");
    reb__image *im = reb__calloc_array(1, sizeof *im);
    int ok = 1;
    if (im) {
        im->z = reb__malloc_array(nx * ny, sizeof *im->z);
        im->xe = reb__malloc_array(nx + 1, sizeof *im->xe);
        im->ye = reb__malloc_array(ny + 1, sizeof *im->ye);
        im->zlabel = dup_text(o->zlabel, &ok);
    }
    if (!im || !im->z || !im->xe || !im->ye || !ok) {
        if (im) {
            free(im->z);
            free(im->xe);
            free(im->ye);
            free(im->zlabel);
            free(im);
        }
        return reb__error(REB_ENOMEM, "out of memory copying an image of %zu x %zu", nx, ny);
    }
    memcpy(im->z, z, nx * ny * sizeof *z);
    memcpy(im->xe, x_edges, (nx + 1) * sizeof *x_edges);
    memcpy(im->ye, y_edges, (ny + 1) * sizeof *y_edges);
    im->nx = nx;
    im->ny = ny;
    im->opts = *o;
    im->opts.zlabel = im->zlabel;
    p->image = im;
    return REB_OK;
}

size_t reb__plot_decimate_cap(size_t n, size_t n_cols)
{
    size_t cap = 4 * n_cols + 4;
    return n < cap ? n : cap;
}

size_t reb__plot_decimate(const double *x, const double *y, size_t n, double xmin, double xmax,
                          size_t n_cols, double *xo, double *yo)
{
    if (n == 0) return 0;
    /* Visible index range [lo, hi) with one neighbour outside on each side, so clipped lines
     * still reach the axes. x is non-decreasing: binary search would do, a scan is cheap enough. */
    size_t lo = 0, hi = n;
    while (lo < n && x[lo] < xmin) lo++;
    if (lo > 0) lo--;
    while (hi > lo && x[hi - 1] > xmax) hi--;
    if (hi < n) hi++;
    size_t m = hi - lo;
    if (n_cols == 0 || m <= 4 * n_cols) {
        memcpy(xo, x + lo, m * sizeof *xo);
        memcpy(yo, y + lo, m * sizeof *yo);
        return m;
    }
    size_t out = 0;
    double width = (xmax - xmin) / (double)n_cols;
    size_t i = lo;
    /* Points left of xmin (the neighbour) and right of xmax go into the first/last column. */
    for (size_t c = 0; c < n_cols && i < hi; c++) {
        double edge = c + 1 == n_cols ? INFINITY : xmin + (double)(c + 1) * width;
        size_t imin = SIZE_MAX, imax = SIZE_MAX, start = i;
        for (; i < hi && x[i] < edge; i++) {
            if (!isfinite(y[i])) continue;
            if (imin == SIZE_MAX || y[i] < y[imin]) imin = i;
            if (imax == SIZE_MAX || y[i] > y[imax]) imax = i;
        }
        if (i == start) continue; /* empty column */
        if (imin == SIZE_MAX) {
            xo[out] = x[start];
            yo[out++] = NAN;
            continue;
        }
        size_t a = imin < imax ? imin : imax, b = imin < imax ? imax : imin;
        xo[out] = x[a];
        yo[out++] = y[a];
        if (b != a) {
            xo[out] = x[b];
            yo[out++] = y[b];
        }
    }
    return out;
}
