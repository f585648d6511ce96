/* rebsim figure layer: drawing a figure with PLplot's cairo drivers (pngcairo, svgcairo, memcairo).
 *
 * PLplot is process-global and not thread-safe, and on fatal errors it prints and calls exit().
 * Hence the only process-wide mutable statics of the library live here (the others are per
 * thread: error messages, a pool binding, a cache), all under one mutex: the abort/exit handlers
 * record PLplot's message, and the exit handler longjmps back to the render call so the process
 * never ends inside PLplot. plsError() makes plabort() store its text instead of printing.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <plplot.h>

#include "core/error_internal.h"
#include "plot/plot_internal.h"

/* PLplot is loaded at the first figure (dlopen of its soname, found at build time), not when a
 * program starts: its library and the ten it needs (freetype, qhull, shapelib, ...) were loaded and
 * relocated by every run of every command, figures or not (rebsim --version 17.8 -> 14.5 ms). The
 * calls below go through this table of PLplot's own functions (their prototypes from plplot.h),
 * filled under the render lock; a PLplot that cannot be loaded is REB_EUNSUPPORTED for the figure. */
#define REB__PL_FUNCS(X) X(c_pladv) X(c_plbox) X(c_plcol0) X(c_plcolorbar) X(c_plend1) X(c_plerry) \
    X(c_plgspa) X(c_plimagefr) X(c_plinit) X(c_pljoin) X(c_pllegend) X(c_plline) X(c_pllsty) X(c_plmkstrm) \
    X(c_plmtex) X(c_plptex) X(c_plschr) X(c_plscmap0) X(c_plscmap1l) X(c_plscmap1n) X(c_plscolbg) \
    X(c_plsdev) X(c_plsfnam) X(c_plsmema) X(c_plspage) X(c_plstring) X(c_plsxax) X(c_plsyax) X(c_plvpor) \
    X(c_plwidth) X(c_plwind) X(plgDevs) X(plsError) X(plsexit) X(plsabort) X(pltr2)
static struct {
#define REB__PL_MEMBER(f) __typeof__(&f) f;
    REB__PL_FUNCS(REB__PL_MEMBER)
#undef REB__PL_MEMBER
} reb__pl;
static int g_pl_loaded;

/* Fill reb__pl (under g_lock): REB_OK, or REB_EUNSUPPORTED with the loader's message. */
static int pl_load(void)
{
    if (g_pl_loaded) return REB_OK;
    void *h = dlopen(REB_PLPLOT_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!h) return reb__error(REB_EUNSUPPORTED, "cannot load PLplot (%s): %s", REB_PLPLOT_SONAME, dlerror());
    /* never closed: PLplot keeps process-wide state, and its drivers stay loaded */
#define REB__PL_SYM(f)                                                                                     \
    if (!(*(void **)&reb__pl.f = dlsym(h, #f)))                                                            \
        return reb__error(REB_EUNSUPPORTED, "PLplot (%s) has no function %s", REB_PLPLOT_SONAME, #f);
    REB__PL_FUNCS(REB__PL_SYM)
#undef REB__PL_SYM
    g_pl_loaded = 1;
    return REB_OK;
}

/* The calls below are PLplot's through the table. */
#undef pladv
#define pladv reb__pl.c_pladv
#undef plbox
#define plbox reb__pl.c_plbox
#undef plcol0
#define plcol0 reb__pl.c_plcol0
#undef plcolorbar
#define plcolorbar reb__pl.c_plcolorbar
#undef plend1
#define plend1 reb__pl.c_plend1
#undef plerry
#define plerry reb__pl.c_plerry
#undef plgspa
#define plgspa reb__pl.c_plgspa
#undef plimagefr
#define plimagefr reb__pl.c_plimagefr
#undef plinit
#define plinit reb__pl.c_plinit
#undef pljoin
#define pljoin reb__pl.c_pljoin
#undef pllegend
#define pllegend reb__pl.c_pllegend
#undef plline
#define plline reb__pl.c_plline
#undef pllsty
#define pllsty reb__pl.c_pllsty
#undef plmkstrm
#define plmkstrm reb__pl.c_plmkstrm
#undef plmtex
#define plmtex reb__pl.c_plmtex
#undef plptex
#define plptex reb__pl.c_plptex
#undef plschr
#define plschr reb__pl.c_plschr
#undef plscmap0
#define plscmap0 reb__pl.c_plscmap0
#undef plscmap1l
#define plscmap1l reb__pl.c_plscmap1l
#undef plscmap1n
#define plscmap1n reb__pl.c_plscmap1n
#undef plscolbg
#define plscolbg reb__pl.c_plscolbg
#undef plsdev
#define plsdev reb__pl.c_plsdev
#undef plsfnam
#define plsfnam reb__pl.c_plsfnam
#undef plsmema
#define plsmema reb__pl.c_plsmema
#undef plspage
#define plspage reb__pl.c_plspage
#undef plstring
#define plstring reb__pl.c_plstring
#undef plsxax
#define plsxax reb__pl.c_plsxax
#undef plsyax
#define plsyax reb__pl.c_plsyax
#undef plvpor
#define plvpor reb__pl.c_plvpor
#undef plwidth
#define plwidth reb__pl.c_plwidth
#undef plwind
#define plwind reb__pl.c_plwind
#define plgDevs reb__pl.plgDevs
#define plsError reb__pl.plsError
#define plsexit reb__pl.plsexit
#define plsabort reb__pl.plsabort
#define pltr2 reb__pl.pltr2

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static jmp_buf g_jmp;
static int g_failed;
static char g_msg[256];
static PLINT g_errcode;
static char g_errmsg[4096]; /* plabort() sprintf/strcats into it without a bound: keep it big */

static void record(PLCHAR_VECTOR m)
{
    if (g_failed) return; /* keep the first message: later ones are consequences */
    g_failed = 1;
    (void)snprintf(g_msg, sizeof g_msg, "%s", m ? m : "unknown error");
}

static void on_plabort(PLCHAR_VECTOR m)
{
    record(m);
}

static int on_plexit(PLCHAR_VECTOR m)
{
    record(m);
    longjmp(g_jmp, 1);
}

/* Colour map 0: 0 background (white), 1 axes and text (black), 2..11 the series palette
 * (matplotlib's "tab10", readable on white and distinct in print), 12 grid grey. */
static const PLINT PAL_R[16] = {255, 0, 31, 255, 44, 214, 148, 140, 227, 127, 188, 23, 222, 150, 0, 0};
static const PLINT PAL_G[16] = {255, 0, 119, 127, 160, 39, 103, 86, 119, 127, 189, 190, 222, 150, 0, 0};
static const PLINT PAL_B[16] = {255, 0, 180, 14, 44, 40, 189, 75, 194, 127, 34, 207, 222, 150, 0, 0};
enum { COL_BG = 0, COL_FG = 1, COL_GRID = 12 };

static PLINT col_index(int c)
{
    return c >= 0 ? (PLINT)(2 + c) : COL_FG;
}

/* Scratch buffers, allocated before the guarded part so a longjmp cannot leak them. */
typedef struct {
    double *ty;       /* transformed y of one series */
    double *dx, *dy;  /* decimated points (at least 2) */
    double *img, *gx, *gy;                /* the largest image's values and corners */
    double **img_rows, **gx_rows, **gy_rows;
} scratch;

typedef struct {
    reb_axis_scale scale;
    double ref;
    double floor_t;   /* transformed values below are drawn at the floor */
} ytf;

static double tf_raw(const ytf *t, double y)
{
    switch (t->scale) {
    case REB_SCALE_LOG10:
        return y > 0.0 ? log10(y) : -INFINITY;
    case REB_SCALE_DB: {
        double a = fabs(y) / t->ref;
        return a > 0.0 ? 20.0 * log10(a) : (isnan(a) ? NAN : -INFINITY);
    }
    default:
        return y;
    }
}

static double tf(const ytf *t, double y)
{
    double v = tf_raw(t, y);
    if (t->scale != REB_SCALE_LINEAR && (v < t->floor_t || v == -INFINITY)) v = t->floor_t;
    return v;
}

static int style_has_line(reb_series_style s)
{
    return s == REB_STYLE_LINE || s == REB_STYLE_LINE_MARKERS;
}

/* Approximate drawn length in pixels of a vertical-line label (0.72 text heights, DejaVu Sans
 * averages about 0.8 of the text height per character), plus a small gap. */
static double label_px(const char *s, double ch)
{
    return (double)strlen(s) * 0.58 * ch + 0.8 * ch;
}

/* Characters of a UTF-8 text (continuation bytes not counted). */
static size_t text_chars(const char *s)
{
    size_t n = 0;
    for (; *s; s++)
        if (((unsigned char)*s & 0xC0) != 0x80) n++;
    return n;
}

/* Vertical-line labels closer than this to the previous drawn one are dropped (they would overlap). */
#define LABEL_GAP_PX 18.0

/* Legend geometry in pixels as pllegend draws it with the arguments of draw_legend (text scale 0.8,
 * spacing 1.8 text heights, line sample 0.05 of the axes width, offsets 0.01 / 0.02 of the axes):
 * measured on the rendered figures, DejaVu Sans at 0.8 scale averages 0.68 text heights a character. */
static size_t legend_rows(const reb_panel *p, size_t *max_chars)
{
    size_t rows = 0, w = 0;
    for (size_t k = 0; k < p->n_series && rows < 16; k++)
        if (p->series[k].label) {
            size_t c = text_chars(p->series[k].label);
            if (c > w) w = c;
            rows++;
        }
    *max_chars = w;
    return p->legend == REB_LEGEND_NONE ? 0 : rows;
}

/* A region of the axes (pixels from the left edge; depth from the top or bottom edge) where text is
 * drawn over the data: the data inside its columns must stay clear of it. */
typedef struct {
    double px0, px1, depth_px;
    int bottom;
} keepout;

enum { MAX_KEEPOUT = 80 };

/* Largest (top) or smallest (bottom) transformed value drawn in the columns [xl, xr]: points inside,
 * and for lines the segments crossing the columns (their value at the column edges). */
static void span_extremes(const reb_panel *p, const ytf *t, double xl, double xr, double *lo, double *hi)
{
    for (size_t k = 0; k < p->n_errbars; k++) {
        const reb__errbars *e = &p->errbars[k];
        for (size_t i = 0; i < e->n; i++) {
            if (!(e->x[i] >= xl && e->x[i] <= xr)) continue;
            const double a = tf_raw(t, e->lo[i]), b = tf_raw(t, e->hi[i]);
            if (isfinite(a) && a < *lo) *lo = a;
            if (isfinite(b) && b > *hi) *hi = b;
        }
    }
    for (size_t k = 0; k < p->n_series; k++) {
        const reb__series *s = &p->series[k];
        size_t i0 = 0;
        if (s->monotone) { /* first point at or right of xl, minus one for the segment into it */
            size_t a = 0, b = s->n;
            while (a < b) {
                size_t m = a + (b - a) / 2;
                if (s->x[m] < xl) a = m + 1;
                else b = m;
            }
            i0 = a > 0 ? a - 1 : 0;
        }
        int line = style_has_line(s->opts.style);
        for (size_t i = i0; i < s->n; i++) {
            double x = s->x[i];
            if (s->monotone && x > xr && (!line || i == 0 || s->x[i - 1] > xr)) break;
            double y = tf_raw(t, s->y[i]);
            if (x >= xl && x <= xr && isfinite(y)) {
                if (y < *lo) *lo = y;
                if (y > *hi) *hi = y;
                if (s->opts.style == REB_STYLE_STEMS && t->scale == REB_SCALE_LINEAR) {
                    if (s->opts.baseline < *lo) *lo = s->opts.baseline;
                    if (s->opts.baseline > *hi) *hi = s->opts.baseline;
                }
            }
            if (!line || i + 1 >= s->n) continue;
            double xn = s->x[i + 1], yn = tf_raw(t, s->y[i + 1]);
            if (!isfinite(y) || !isfinite(yn) || !isfinite(x) || !isfinite(xn)) continue;
            double ax = fmin(x, xn), bx = fmax(x, xn);
            if (bx < xl || ax > xr || !(bx > ax)) continue;
            const double edges[2] = {xl, xr};
            for (int e = 0; e < 2; e++)
                if (edges[e] > ax && edges[e] < bx) {
                    double v = y + (yn - y) * (edges[e] - x) / (xn - x);
                    if (v < *lo) *lo = v;
                    if (v > *hi) *hi = v;
                }
        }
    }
}

/* Keep-out regions of a panel. The labels of vertical lines go right of their lines, or all of
 * them left (left[j] = 1 for the j-th drawn label) when the data there is clearly lower, as before
 * the onsets of hits, and no label would leave the axes; one side for the whole panel, so a row of
 * harmonics reads alike. yr is the data's y range (transformed). */
static size_t panel_keepouts(const reb_panel *p, const ytf *t, double xa, double xb, double yr, double w_px,
                             double h_px, double ch, keepout *ko, unsigned char *left)
{
    size_t n = 0;
    double px_per_x = w_px / (xb - xa), x_per_px = 1.0 / px_per_x, last_px = -1e9;
    double hi_r = -INFINITY, hi_l = -INFINITY;
    int can_left = 1;
    for (size_t k = 0; k < p->n_lines && n + 2 < MAX_KEEPOUT; k++) {
        const reb__refline *l = &p->lines[k];
        if (!l->vertical || !l->label || !(l->v >= xa && l->v <= xb)) continue;
        double px = (l->v - xa) * px_per_x;
        if (fabs(px - last_px) < LABEL_GAP_PX) continue; /* same rule as draw_panel */
        last_px = px;
        ko[n++] = (keepout){px - 0.2 * ch, px + 1.3 * ch, 0.02 * h_px + label_px(l->label, ch), 0};
        if (px - 1.4 * ch <= 0.0) can_left = 0;
        double lo = INFINITY;
        span_extremes(p, t, xa + (px - 0.2 * ch) * x_per_px, xa + (px + 1.3 * ch) * x_per_px, &lo, &hi_r);
        span_extremes(p, t, xa + (px - 1.4 * ch) * x_per_px, xa + (px - 0.1 * ch) * x_per_px, &lo, &hi_l);
    }
    if (n > 0 && can_left && hi_l < hi_r - 0.1 * yr)
        for (size_t j = 0; j < n; j++) {
            double px = ko[j].px0 + 0.2 * ch;
            ko[j].px0 = px - 1.4 * ch;
            ko[j].px1 = px - 0.1 * ch;
            left[j] = 1;
        }
    size_t chars = 0, rows = legend_rows(p, &chars);
    int leg_left = p->legend == REB_LEGEND_TOP_LEFT || p->legend == REB_LEGEND_BOTTOM_LEFT;
    if (rows > 0) {
        double lw = 0.05 * w_px + 2.0 * ch + (double)chars * 0.68 * ch;
        double lh = ((double)rows + 0.5) * 1.44 * ch;
        double x0 = leg_left ? 0.01 * w_px : w_px - 0.01 * w_px - lw;
        int bottom = p->legend == REB_LEGEND_BOTTOM_LEFT || p->legend == REB_LEGEND_BOTTOM_RIGHT;
        ko[n++] = (keepout){x0 - 0.5 * ch, x0 + lw + 0.5 * ch, 0.02 * h_px + lh + 0.6 * ch, bottom};
    }
    if (p->note) {
        double nw = (double)text_chars(p->note) * 0.62 * ch + 0.5 * ch;
        double x0 = p->legend == REB_LEGEND_TOP_LEFT ? 0.985 * w_px - nw : 0.015 * w_px;
        /* baseline 1.6 text heights down, descent, a dot; sideways half a text height for a dot */
        ko[n++] = (keepout){x0 - 0.5 * ch, x0 + nw + 0.5 * ch, 2.8 * ch, 0};
    }
    return n;
}

/* Axis ranges of a panel: explicit limits where given, else the finite data (with margins). With
 * automatic limits, room is made for the text drawn inside the axes (labels of vertical lines, the
 * legend, the note): the data in the columns under such text is kept clear of it, by raising the
 * top (or lowering the bottom, for a bottom legend on a linear axis) as far as needed, each text
 * taking at most half the axes height. A linear axis spans at least 1e-3 of its largest value, so
 * a constant series (a steady speed) shows distinct tick labels rather than float noise. */
static void panel_ranges(const reb_panel *p, ytf *t, double plot_w_px, double plot_h_px, double ch, double *x0,
                         double *x1, double *y0, double *y1, unsigned char *label_left)
{
    double xa = INFINITY, xb = -INFINITY;
    int only_points = 1;
    for (size_t k = 0; k < p->n_series; k++) {
        const reb__series *s = &p->series[k];
        if (style_has_line(s->opts.style)) only_points = 0;
        for (size_t i = 0; i < s->n; i++)
            if (isfinite(s->x[i]) && isfinite(s->y[i])) {
                if (s->x[i] < xa) xa = s->x[i];
                if (s->x[i] > xb) xb = s->x[i];
            }
    }
    if (p->n_series == 0)
        for (size_t k = 0; k < p->n_lines; k++)
            if (p->lines[k].vertical) {
                if (p->lines[k].v < xa) xa = p->lines[k].v;
                if (p->lines[k].v > xb) xb = p->lines[k].v;
            }
    if (!(xa <= xb)) xa = 0.0, xb = 1.0;
    if (p->image) { /* an image spans its cells exactly */
        xa = p->image->xe[0];
        xb = p->image->xe[p->image->nx];
        only_points = 0;
    }
    if (only_points && p->n_series > 0) {
        double m = 0.03 * (xb - xa);
        xa -= m;
        xb += m;
    }
    if (!isnan(p->xmin)) xa = p->xmin;
    if (!isnan(p->xmax)) xb = p->xmax;
    if (!(xa < xb)) {
        double m = fabs(xa) > 0.0 ? 0.05 * fabs(xa) : 0.5;
        xa -= m;
        xb += m;
    }

    t->scale = p->scale;
    t->ref = p->db_ref;
    t->floor_t = -INFINITY;
    double ya = INFINITY, yb = -INFINITY;
    for (size_t k = 0; k < p->n_series; k++) {
        const reb__series *s = &p->series[k];
        for (size_t i = 0; i < s->n; i++) {
            if (!(s->x[i] >= xa && s->x[i] <= xb)) continue;
            double v = tf_raw(t, s->y[i]);
            if (!isfinite(v)) continue;
            if (v < ya) ya = v;
            if (v > yb) yb = v;
        }
        if (s->opts.style == REB_STYLE_STEMS && p->scale == REB_SCALE_LINEAR) {
            if (s->opts.baseline < ya) ya = s->opts.baseline;
            if (s->opts.baseline > yb) yb = s->opts.baseline;
        }
    }
    for (size_t k = 0; k < p->n_lines; k++)
        if (!p->lines[k].vertical) {
            double v = tf_raw(t, p->lines[k].v);
            if (!isfinite(v)) continue;
            if (v < ya) ya = v;
            if (v > yb) yb = v;
        }
    for (size_t k = 0; k < p->n_errbars; k++) {
        const reb__errbars *e = &p->errbars[k];
        for (size_t i = 0; i < e->n; i++) {
            if (!(e->x[i] >= xa && e->x[i] <= xb)) continue;
            const double a = tf_raw(t, e->lo[i]), b = tf_raw(t, e->hi[i]);
            if (isfinite(a) && a < ya) ya = a;
            if (isfinite(b) && b > yb) yb = b;
        }
    }
    if (!(ya <= yb)) ya = 0.0, yb = 1.0;
    if (p->image) { /* exactly the image's rows */
        *x0 = isnan(p->xmin) ? xa : p->xmin;
        *x1 = isnan(p->xmax) ? xb : p->xmax;
        *y0 = isnan(p->ymin) ? p->image->ye[0] : p->ymin;
        *y1 = isnan(p->ymax) ? p->image->ye[p->image->ny] : p->ymax;
        t->floor_t = *y0;
        return;
    }
    if (p->scale == REB_SCALE_LINEAR) {
        double big = fmax(fabs(ya), fabs(yb)), need = 1e-3 * big;
        if (yb - ya < need) {
            double c = 0.5 * (ya + yb);
            ya = c - 0.5 * need;
            yb = c + 0.5 * need;
        }
    }
    int clipped = 0;
    if (p->scale != REB_SCALE_LINEAR) {
        double range = p->scale == REB_SCALE_DB ? p->db_range : p->db_range / 20.0;
        if (ya < yb - range) ya = yb - range, clipped = 1;
    }
    double m = 0.05 * (yb - ya);
    if (!(m > 0.0)) m = fabs(yb) > 0.0 ? 0.05 * fabs(yb) : 0.5;
    if (p->scale == REB_SCALE_LINEAR || !clipped) ya -= m; /* a clipped floor is the data's edge */
    yb += m;

    if (isnan(p->ymax) || isnan(p->ymin)) {
        keepout ko[MAX_KEEPOUT];
        size_t nk = panel_keepouts(p, t, xa, xb, yb - ya, plot_w_px, plot_h_px, ch, ko, label_left);
        double x_per_px = (xb - xa) / plot_w_px;
        double top_in[MAX_KEEPOUT], bot_in[MAX_KEEPOUT];
        for (size_t k = 0; k < nk; k++) {
            top_in[k] = -INFINITY;
            bot_in[k] = INFINITY;
            span_extremes(p, t, xa + ko[k].px0 * x_per_px, xa + ko[k].px1 * x_per_px, &bot_in[k], &top_in[k]);
        }
        /* Raising the top and lowering the bottom each tighten the other's condition: a few rounds. */
        for (int round = 0; round < 3; round++)
            for (size_t k = 0; k < nk; k++) {
                double f = fmin(ko[k].depth_px / plot_h_px, 0.5);
                if (!ko[k].bottom && isnan(p->ymax) && isfinite(top_in[k])) {
                    /* (yb - v) / (yb - ya) >= f */
                    double need = (top_in[k] - f * ya) / (1.0 - f);
                    if (need > yb) yb = need;
                } else if (ko[k].bottom && isnan(p->ymin) && p->scale == REB_SCALE_LINEAR && isfinite(bot_in[k])) {
                    double need = (bot_in[k] - f * yb) / (1.0 - f);
                    if (need < ya) ya = need;
                }
            }
    }
    /* Explicit limits: LOG10 limits are plain values, DB limits are dB. */
    if (!isnan(p->ymin)) ya = p->scale == REB_SCALE_LOG10 ? log10(p->ymin) : p->ymin;
    if (!isnan(p->ymax)) yb = p->scale == REB_SCALE_LOG10 ? log10(p->ymax) : p->ymax;
    if (!(ya < yb)) {
        ya -= 0.5;
        yb += 0.5;
    }
    t->floor_t = ya;
    *x0 = xa;
    *x1 = xb;
    *y0 = ya;
    *y1 = yb;
}

/* Polyline through the finite points; non-finite values break it into runs. */
static void draw_runs(const double *x, const double *y, size_t n)
{
    size_t i = 0;
    while (i < n) {
        while (i < n && !(isfinite(x[i]) && isfinite(y[i]))) i++;
        size_t a = i;
        while (i < n && isfinite(x[i]) && isfinite(y[i])) i++;
        if (i - a >= 2) plline((PLINT)(i - a), x + a, y + a);
    }
}

static const char *DOT = "\xe2\x97\x8f"; /* U+25CF black circle */

static void draw_markers(const double *x, const double *y, size_t n, double x0, double x1, double y0,
                         double y1)
{
    for (size_t i = 0; i < n; i++)
        if (x[i] >= x0 && x[i] <= x1 && y[i] >= y0 && y[i] <= y1) plstring(1, x + i, y + i, DOT);
}

static void draw_series(const reb__series *s, const ytf *t, size_t plot_w_px, double x0, double x1,
                        double y0, double y1, scratch *sc)
{
    for (size_t i = 0; i < s->n; i++) sc->ty[i] = tf(t, s->y[i]);
    plcol0(col_index(s->color));
    plwidth(s->opts.line_width);
    pllsty(s->opts.dashed ? 2 : 1);
    int many = 0;
    if (style_has_line(s->opts.style)) {
        if (s->monotone) {
            size_t m = reb__plot_decimate(s->x, sc->ty, s->n, x0, x1, plot_w_px, sc->dx, sc->dy);
            many = m < s->n && s->n > 4 * plot_w_px;
            draw_runs(sc->dx, sc->dy, m);
        } else {
            draw_runs(s->x, sc->ty, s->n);
        }
    }
    pllsty(1);
    if (s->opts.style == REB_STYLE_STEMS) {
        double b = tf(t, s->opts.baseline);
        if (b < y0) b = y0;
        if (b > y1) b = y1;
        for (size_t i = 0; i < s->n; i++)
            if (s->x[i] >= x0 && s->x[i] <= x1 && isfinite(sc->ty[i])) pljoin(s->x[i], b, s->x[i], sc->ty[i]);
    }
    if (s->opts.style == REB_STYLE_MARKERS || s->opts.style == REB_STYLE_STEMS ||
        (s->opts.style == REB_STYLE_LINE_MARKERS && !many)) {
        plschr(0.0, 0.55 * s->opts.marker_scale);
        draw_markers(s->x, sc->ty, s->n, x0, x1, y0, y1);
        plschr(0.0, 1.0);
    }
}

static void draw_legend(const reb_panel *p)
{
    enum { MAXL = 16 };
    PLINT opt[MAXL], tcol[MAXL], lcol[MAXL], lsty[MAXL], scol[MAXL], snum[MAXL], bcol[MAXL], bpat[MAXL];
    PLFLT lw[MAXL], ssc[MAXL], bsc[MAXL], blw[MAXL];
    const char *text[MAXL], *sym[MAXL];
    PLINT n = 0;
    for (size_t k = 0; k < p->n_series && n < MAXL; k++) {
        const reb__series *s = &p->series[k];
        if (!s->label) continue;
        opt[n] = 0;
        if (style_has_line(s->opts.style)) opt[n] |= PL_LEGEND_LINE;
        if (s->opts.style != REB_STYLE_LINE) opt[n] |= PL_LEGEND_SYMBOL;
        tcol[n] = COL_FG;
        text[n] = s->label;
        lcol[n] = scol[n] = bcol[n] = col_index(s->color);
        lsty[n] = s->opts.dashed ? 2 : 1;
        lw[n] = s->opts.line_width > 3.0 ? s->opts.line_width : 3.0;
        ssc[n] = 0.55 * s->opts.marker_scale;
        snum[n] = 1;
        sym[n] = DOT;
        bpat[n] = 0;
        bsc[n] = 1.0;
        blw[n] = 1.0;
        n++;
    }
    if (n == 0 || p->legend == REB_LEGEND_NONE) return;
    PLINT pos = PL_POSITION_INSIDE | PL_POSITION_VIEWPORT;
    switch (p->legend) {
    case REB_LEGEND_TOP_LEFT: pos |= PL_POSITION_TOP | PL_POSITION_LEFT; break;
    case REB_LEGEND_BOTTOM_RIGHT: pos |= PL_POSITION_BOTTOM | PL_POSITION_RIGHT; break;
    case REB_LEGEND_BOTTOM_LEFT: pos |= PL_POSITION_BOTTOM | PL_POSITION_LEFT; break;
    default: pos |= PL_POSITION_TOP | PL_POSITION_RIGHT; break;
    }
    PLFLT w, h;
    plschr(0.0, 1.0);
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, pos, 0.01, 0.02, 0.05, COL_BG, COL_FG,
             1, n, 1, n, opt, 0.8, 0.8, 1.8, 0.0, tcol, text, bcol, bpat, bsc, blw, lcol, lsty, lw, scol, ssc,
             snum, sym);
}

static void draw_errbars(const reb__errbars *e, const ytf *t, double x0, double x1, scratch *sc)
{
    plcol0(col_index(e->color));
    plwidth(1.2);
    pllsty(1);
    for (size_t i = 0; i < e->n; i++) {
        const double a = tf(t, e->lo[i]), b = tf(t, e->hi[i]);
        if (!(e->x[i] >= x0 && e->x[i] <= x1) || !isfinite(a) || !isfinite(b)) continue;
        sc->dx[0] = e->x[i];
        sc->dy[0] = a;
        sc->dy[1] = b;
        plerry(1, sc->dx, sc->dy, sc->dy + 1);
    }
}

/* Colour values of an image (after its scale) and their range [*lo, *hi]. */
static double image_value(const reb__image *im, double z)
{
    if (im->opts.zscale == REB_SCALE_DB) {
        double a = fabs(z) / im->opts.db_ref;
        return a > 0.0 ? 20.0 * log10(a) : -INFINITY;
    }
    return z;
}

/* Cells as PLplot's image with corner coordinates (pltr2), viridis colour map 1. */
static void draw_image(const reb__image *im, scratch *sc, double *zlo, double *zhi)
{
    double lo = INFINITY, hi = -INFINITY;
    for (size_t k = 0; k < im->nx * im->ny; k++) {
        double v = image_value(im, im->z[k]);
        if (!isfinite(v)) continue;
        lo = fmin(lo, v);
        hi = fmax(hi, v);
    }
    if (im->opts.zscale == REB_SCALE_DB && hi - lo > im->opts.db_range) lo = hi - im->opts.db_range;
    if (!isnan(im->opts.zmin)) lo = im->opts.zmin;
    if (!isnan(im->opts.zmax)) hi = im->opts.zmax;
    if (!(lo < hi)) {
        lo = isfinite(lo) ? lo - 0.5 : 0.0;
        hi = lo + 1.0;
    }
    *zlo = lo;
    *zhi = hi;
    const size_t nx = im->nx, ny = im->ny;
    /* sc->img: nx x ny values, row pointers; sc->gx/gy: the (nx+1) x (ny+1) corners */
    for (size_t i = 0; i < nx; i++) {
        sc->img_rows[i] = sc->img + i * ny;
        for (size_t j = 0; j < ny; j++) {
            double v = image_value(im, im->z[j * nx + i]);
            sc->img[i * ny + j] = isfinite(v) ? fmin(fmax(v, lo), hi) : lo;
        }
    }
    for (size_t i = 0; i <= nx; i++) {
        sc->gx_rows[i] = sc->gx + i * (ny + 1);
        sc->gy_rows[i] = sc->gy + i * (ny + 1);
        for (size_t j = 0; j <= ny; j++) {
            sc->gx[i * (ny + 1) + j] = im->xe[i];
            sc->gy[i * (ny + 1) + j] = im->ye[j];
        }
    }
    PLcGrid2 grid = {sc->gx_rows, sc->gy_rows, NULL, (PLINT)(nx + 1), (PLINT)(ny + 1)};
    plimagefr((PLFLT_MATRIX)sc->img_rows, (PLINT)nx, (PLINT)ny, im->xe[0], im->xe[nx], im->ye[0], im->ye[ny], lo,
              hi, lo, hi, pltr2, &grid);
}

static void draw_colorbar(const reb__image *im, double lo, double hi)
{
    PLFLT w, h;
    const char *axis_opts[] = {"bcvtm"};
    const char *labels[] = {im->zlabel ? im->zlabel : ""};
    /* an image of the colour map, not PL_COLORBAR_GRADIENT: PLplot's cairo driver never frees the
     * gradient pattern it makes for that (LeakSanitizer) */
    enum { NV = 256 };
    PLINT label_opts[] = {PL_COLORBAR_LABEL_RIGHT}, n_values[] = {NV}, sub_ticks[] = {0};
    PLFLT ticks[] = {0.0}, vals[NV];
    for (int i = 0; i < NV; i++) vals[i] = lo + (hi - lo) * (double)i / (NV - 1);
    const PLFLT *values[] = {vals};
    plcol0(COL_FG);
    plschr(0.0, 0.85);
    plcolorbar(&w, &h, PL_COLORBAR_IMAGE, PL_POSITION_RIGHT | PL_POSITION_OUTSIDE | PL_POSITION_VIEWPORT, 0.015,
               0.0, 0.018, 1.0, COL_BG, COL_FG, 1, 0.0, 0.0, 0, 0.0, 1, label_opts, labels, 1, axis_opts, ticks,
               sub_ticks, n_values, values);
    plschr(0.0, 1.0);
}

static void draw_panel(const reb_panel *p, size_t plot_w_px, double plot_h_px, double ch, scratch *sc)
{
    ytf t;
    double x0, x1, y0, y1;
    unsigned char label_left[MAX_KEEPOUT] = {0};
    panel_ranges(p, &t, (double)plot_w_px, plot_h_px, ch, &x0, &x1, &y0, &y1, label_left);
    plwind(x0, x1, y0, y1);
    const char *ylog = p->scale == REB_SCALE_LOG10 ? "gl" : "g";

    double zlo = 0.0, zhi = 1.0;
    if (p->image) {
        draw_image(p->image, sc, &zlo, &zhi);
    } else {
        plcol0(COL_GRID);
        plwidth(0.8);
        pllsty(1);
        plbox("g", 0.0, 0, ylog, 0.0, 0);
    }

    /* Reference lines under the data, their labels over it. */
    plwidth(1.2);
    for (size_t k = 0; k < p->n_lines; k++) {
        const reb__refline *l = &p->lines[k];
        plcol0(col_index(l->color));
        pllsty(2);
        if (l->vertical && l->v >= x0 && l->v <= x1) pljoin(l->v, y0, l->v, y1);
        if (!l->vertical) {
            double v = tf(&t, l->v);
            if (v >= y0 && v <= y1) pljoin(x0, v, x1, v);
        }
    }
    pllsty(1);

    for (size_t k = 0; k < p->n_series; k++) draw_series(&p->series[k], &t, plot_w_px, x0, x1, y0, y1, sc);
    for (size_t k = 0; k < p->n_errbars; k++) draw_errbars(&p->errbars[k], &t, x0, x1, sc);

    plcol0(COL_FG);
    plwidth(1.0);
    pllsty(1);
    plsxax(6, 0);
    plsyax(6, 0);
    plbox("bcnst", 0.0, 0, p->scale == REB_SCALE_LOG10 ? "bcnstvl" : "bcnstv", 0.0, 0);
    if (p->xlabel) plmtex("b", 3.0, 0.5, 0.5, p->xlabel);
    if (p->ylabel) plmtex("l", 6.2, 0.5, 0.5, p->ylabel);
    if (p->title) plmtex("t", 1.0, 0.5, 0.5, p->title);
    if (p->image) draw_colorbar(p->image, zlo, zhi);

    plschr(0.0, 0.72);
    double last_px = -1e9, px_per_x = (double)plot_w_px / (x1 - x0);
    size_t drawn = 0;
    for (size_t k = 0; k < p->n_lines; k++) {
        const reb__refline *l = &p->lines[k];
        if (!l->label) continue;
        plcol0(col_index(l->color));
        if (l->vertical) {
            if (!(l->v >= x0 && l->v <= x1)) continue;
            double px = (l->v - x0) * px_per_x;
            if (fabs(px - last_px) < LABEL_GAP_PX) continue; /* labels would overlap */
            last_px = px;
            /* beside its line (the side panel_ranges chose), clear of the tick marks when the line
             * hugs the left axis */
            const int on_left = drawn < MAX_KEEPOUT && label_left[drawn];
            drawn++;
            double lx = on_left ? l->v - 0.004 * (x1 - x0) - 0.75 * ch / px_per_x
                                : fmax(l->v + 0.004 * (x1 - x0), x0 + 0.9 * ch / px_per_x);
            plptex(lx, y1 - 0.02 * (y1 - y0), 0.0, 1.0, 1.0, l->label);
        } else {
            double v = tf(&t, l->v);
            /* above its line, or below it when a line near the top leaves no room for the text */
            double y_per_px = (y1 - y0) / plot_h_px, off = (0.55 * ch + 2.0) * y_per_px, ly = v + off;
            if (ly + 1.2 * ch * y_per_px > y1) ly = v - off;
            if (v >= y0 && v <= y1) plptex(x1 - 0.01 * (x1 - x0), ly, 1.0, 0.0, 1.0, l->label);
        }
    }
    plschr(0.0, 1.0);
    if (p->note) {
        plcol0(COL_FG);
        if (p->legend == REB_LEGEND_TOP_LEFT)
            plmtex("t", -1.6, 0.985, 1.0, p->note);
        else
            plmtex("t", -1.6, 0.015, 0.0, p->note);
    }
    draw_legend(p);
}

/* Layout in pixels, scaled by the text height ch (pixels): PLplot sizes text in mm of a page
 * whose mm-per-pixel depends on the image size, so the text height is set from the page size to
 * keep text the same number of pixels in every figure ("readable at 100 % zoom"). */
static void draw_figure(const reb_figure *f, scratch *sc)
{
    double W = (double)f->cfg.width_px, H = (double)f->cfg.height_px;
    double ch = 13.0 * f->cfg.font_scale;
    pladv(0);
    PLFLT sx0, sx1, sy0, sy1;
    plgspa(&sx0, &sx1, &sy0, &sy1);
    double mm_per_px = (sx1 - sx0) / W;
    plschr(ch * mm_per_px, 1.0);
    double top = f->title ? 3.6 * ch : 0.8 * ch, bottom = f->caption ? 2.4 * ch : 0.4 * ch;
    double left = 8.0 * ch, right = 2.0 * ch;
    for (size_t k = 0; k < f->n_panels; k++)
        if (f->panels[k].image) right = 9.0 * ch; /* the colour bar and its labels */
    double slot = (H - top - bottom) / (double)f->n_panels;
    size_t plot_w_px = (size_t)(W - left - right);
    for (size_t k = 0; k < f->n_panels; k++) {
        const reb_panel *p = &f->panels[k];
        double pad_top = p->title ? 2.6 * ch : 1.0 * ch, pad_bot = 4.6 * ch;
        double ya = top + (double)k * slot + pad_top, yb = top + (double)(k + 1) * slot - pad_bot;
        if (yb <= ya + 10.0) yb = ya + 10.0;
        plvpor(left / W, 1.0 - right / W, 1.0 - yb / H, 1.0 - ya / H);
        draw_panel(p, plot_w_px, yb - ya, ch, sc);
    }
    plvpor(0.0, 1.0, 0.0, 1.0);
    plwind(0.0, 1.0, 0.0, 1.0);
    plcol0(COL_FG);
    if (f->title) {
        plschr(0.0, 1.3);
        plptex(0.5, 1.0 - 0.6 * top / H, 1.0, 0.0, 0.5, f->title);
    }
    if (f->caption) {
        plschr(0.0, 0.85);
        plptex(0.6 * ch / W, 0.45 * bottom / H, 1.0, 0.0, 0.0, f->caption);
    }
    plschr(0.0, 1.0);
}

/* Is a PLplot device compiled in and loadable? Looked up each time: cheap next to rendering. */
static int have_device(const char *name)
{
    enum { CAP = 256 };
    const char *menu[CAP], *names[CAP];
    const char **pm = menu, **pn = names;
    int n = CAP;
    plgDevs(&pm, &pn, &n);
    for (int i = 0; i < n && i < CAP; i++)
        if (pn[i] && strcmp(pn[i], name) == 0) return 1;
    return 0;
}

static void scratch_free(scratch *sc)
{
    free(sc->ty);
    free(sc->dx);
    free(sc->dy);
    free(sc->img);
    free(sc->gx);
    free(sc->gy);
    free(sc->img_rows);
    free(sc->gx_rows);
    free(sc->gy_rows);
}

/* Colour map 1: viridis (matplotlib), by 9 of its colours. */
static void set_viridis(void)
{
    static const PLFLT pos[9] = {0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0};
    static const PLFLT r[9] = {68, 71, 59, 44, 33, 39, 92, 170, 253}, g[9] = {1, 44, 81, 113, 144, 173, 200, 220, 231},
                       b[9] = {84, 122, 139, 142, 141, 129, 99, 50, 37};
    PLFLT rr[9], gg[9], bb[9];
    for (int i = 0; i < 9; i++) {
        rr[i] = r[i] / 255.0;
        gg[i] = g[i] / 255.0;
        bb[i] = b[i] / 255.0;
    }
    plscmap1n(256);
    plscmap1l(1, 9, pos, rr, gg, bb, NULL);
}

static int render(const reb_figure *f, const char *dev, const char *path, unsigned char *rgba)
{
    size_t max_n = 1, cap = 1, cols = f->cfg.width_px;
    for (size_t k = 0; k < f->n_panels; k++)
        for (size_t j = 0; j < f->panels[k].n_series; j++) {
            size_t n = f->panels[k].series[j].n;
            if (n > max_n) max_n = n;
            size_t c = reb__plot_decimate_cap(n, cols);
            if (c > cap) cap = c;
        }
    size_t img_nx = 1, img_ny = 1;
    for (size_t k = 0; k < f->n_panels; k++)
        if (f->panels[k].image) {
            img_nx = f->panels[k].image->nx > img_nx ? f->panels[k].image->nx : img_nx;
            img_ny = f->panels[k].image->ny > img_ny ? f->panels[k].image->ny : img_ny;
        }
    scratch sc;
    sc.ty = reb__malloc_array(max_n, sizeof *sc.ty);
    sc.dx = reb__malloc_array(cap + 2, sizeof *sc.dx);
    sc.dy = reb__malloc_array(cap + 2, sizeof *sc.dy);
    sc.img = reb__malloc_array(img_nx * img_ny, sizeof *sc.img);
    sc.gx = reb__malloc_array((img_nx + 1) * (img_ny + 1), sizeof *sc.gx);
    sc.gy = reb__malloc_array((img_nx + 1) * (img_ny + 1), sizeof *sc.gy);
    sc.img_rows = reb__malloc_array(img_nx, sizeof *sc.img_rows);
    sc.gx_rows = reb__malloc_array(img_nx + 1, sizeof *sc.gx_rows);
    sc.gy_rows = reb__malloc_array(img_nx + 1, sizeof *sc.gy_rows);
    if (!sc.ty || !sc.dx || !sc.dy || !sc.img || !sc.gx || !sc.gy || !sc.img_rows || !sc.gx_rows || !sc.gy_rows) {
        scratch_free(&sc);
        return reb__error(REB_ENOMEM, "out of memory rendering a figure");
    }

    pthread_mutex_lock(&g_lock);
    int rc = pl_load();
    if (rc != REB_OK) goto out;
    if (!have_device(dev)) {
        rc = reb__error(REB_EUNSUPPORTED, "PLplot has no '%s' device (install its cairo driver)", dev);
        goto out;
    }
    if (path) {
        /* PLplot retries a failed fopen, prints and finally exits: find out first. */
        FILE *fp = fopen(path, "wb");
        if (!fp) {
            rc = reb__error(REB_EIO, "cannot open '%s' for writing", path);
            goto out;
        }
        fclose(fp);
    }
    g_failed = 0;
    g_msg[0] = '\0';
    g_errcode = 0;
    g_errmsg[0] = '\0';
    plsexit(on_plexit);
    plsabort(on_plabort);
    PLINT strm = -1;
    plmkstrm(&strm);
    if (strm < 0) {
        rc = reb__error(REB_EINTERNAL, "PLplot: no free plot stream");
        goto out;
    }
    if (setjmp(g_jmp) == 0) {
        plsError(&g_errcode, g_errmsg);
        plsdev(dev);
        if (path) plsfnam(path);
        plspage(0.0, 0.0, (PLINT)f->cfg.width_px, (PLINT)f->cfg.height_px, 0, 0);
        plscmap0(PAL_R, PAL_G, PAL_B, 16);
        plscolbg(255, 255, 255);
        if (rgba) plsmema((PLINT)f->cfg.width_px, (PLINT)f->cfg.height_px, rgba);
        plinit();
        set_viridis();
        if (!g_failed && !g_errcode) draw_figure(f, &sc);
        plend1();
    } else {
        /* plexit() was called: the stream is in an unknown state; leave it (PLplot would have
         * ended the process). */
        g_failed = 1;
    }
    if (g_failed || g_errcode)
        rc = reb__error(REB_EINTERNAL, "PLplot: %s", g_msg[0] ? g_msg : "error while drawing");
out:
    pthread_mutex_unlock(&g_lock);
    scratch_free(&sc);
    return rc;
}

int reb_figure_write(const reb_figure *f, const char *path, reb_plot_format fmt)
{
    assert(f && path);
    if (path[0] == '\0' || strcmp(path, "-") == 0)
        return reb__error(REB_EINVAL, "figure write: path '%s' is not a file name", path);
    if (fmt != REB_PLOT_PNG && fmt != REB_PLOT_SVG)
        return reb__error(REB_EINVAL, "figure write: unknown format %d", (int)fmt);
    return render(f, fmt == REB_PLOT_PNG ? "pngcairo" : "svgcairo", path, NULL);
}

int reb_figure_render_rgba(const reb_figure *f, unsigned char *rgba)
{
    assert(f && rgba);
    /* memcairo draws over the buffer's content: start from the white background. */
    memset(rgba, 255, f->cfg.width_px * f->cfg.height_px * 4);
    return render(f, "memcairo", NULL, rgba);
}
