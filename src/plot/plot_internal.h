/* Private structures of the figure layer (figure.c: data model, render.c: PLplot). Not installed.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_PLOT_INTERNAL_H
#define REB_PLOT_INTERNAL_H

#include <stddef.h>
#include "rebsim/plot.h"

typedef struct {
    double *x, *y;  /* [n], owned */
    size_t n;
    reb_series_opts opts; /* opts.label points to label below */
    char *label;    /* owned, may be NULL */
    int color;      /* resolved palette index (>= 0) or REB_COLOR_BLACK */
    int monotone;   /* 1 when x is non-decreasing (allows decimation) */
} reb__series;

typedef struct {
    double v;       /* x of a vertical line, y of a horizontal one (data units) */
    char *label;    /* owned, may be NULL */
    int color;
    int vertical;
} reb__refline;

typedef struct {
    double *x, *lo, *hi; /* [n], owned */
    size_t n;
    int color;
} reb__errbars;

typedef struct {
    double *z;           /* [ny][nx], owned */
    double *xe, *ye;     /* [nx + 1], [ny + 1], owned */
    size_t nx, ny;
    reb_image_opts opts; /* opts.zlabel points to zlabel */
    char *zlabel;
} reb__image;

struct reb_panel {
    char *xlabel, *ylabel, *title, *note;
    double xmin, xmax, ymin, ymax; /* NAN = automatic */
    reb_axis_scale scale;
    double db_ref, db_range;
    reb_legend_pos legend;
    reb__series *series;
    size_t n_series, cap_series;
    reb__refline *lines;
    size_t n_lines, cap_lines;
    size_t next_color;
    reb__errbars *errbars;
    size_t n_errbars, cap_errbars;
    reb__image *image;   /* NULL: none */
};

struct reb_figure {
    reb_figure_config cfg; /* title/caption point to the owned copies below */
    char *title, *caption;
    reb_panel *panels;
    size_t n_panels;
};

/* Min/max decimation (see plot.h). x[n] non-decreasing. Keeps the points with x in [xmin, xmax]
 * plus one neighbour on each side; when more than 4 * n_cols points are visible, every one of
 * n_cols equal-width columns is reduced to its minimum and maximum (non-finite values skipped; a
 * column holding only non-finite values gives one NaN, which breaks the line), in index order.
 * xo/yo must hold reb__plot_decimate_cap(n, n_cols) points. Returns the points written. */
size_t reb__plot_decimate(const double *x, const double *y, size_t n, double xmin, double xmax,
                          size_t n_cols, double *xo, double *yo);
/* Output capacity reb__plot_decimate needs: min(n, 4 * n_cols + 4). */
size_t reb__plot_decimate_cap(size_t n, size_t n_cols);

#endif
