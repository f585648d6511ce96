/* rebsim: figures (stacked panels of line, marker and stem series) written as PNG or SVG.
 *
 * A figure is a retained description: panels, labels and copies of the data. Nothing is drawn until
 * reb_figure_write(), which opens a fresh PLplot stream (plmkstrm), renders with PLplot's cairo
 * driver ("pngcairo" or "svgcairo") and closes the stream again (plend1). Any number of figures may
 * exist at once; each write is independent of the others.
 *
 * Look: white background, black axes and text, a light grid, one colour per series from a fixed
 * ten-colour palette, legend inside the panel. Automatic y limits keep the data clear of the text
 * drawn inside the axes (legend, note, labels of vertical lines): the top is raised (or, for a
 * bottom legend on a linear axis, the bottom lowered) only as far as the data under that text
 * needs, each text taking at most half the axes height; a linear axis spans at least 1e-3 of its
 * largest |value| (a constant series gets distinct tick labels). Long lines are decimated at
 * render time to the minimum and maximum of every pixel column (when a series has more than 4
 * points per column over the visible x range), so the envelope of a 25,000+ point signal stays
 * visible and drawing is fast.
 *
 * Threads: PLplot keeps process-global state and is not thread-safe. Every PLplot call of this
 * module runs under one internal mutex, so figures may be written from several threads (they are
 * serialised). A program that calls PLplot itself must not do so while a figure is being written.
 * While it renders, the module installs its own PLplot abort and exit handlers (plsabort, plsexit):
 * a PLplot error becomes REB_EINTERNAL with PLplot's message in reb_last_error(); PLplot never
 * prints and never ends the process through this module.
 *
 * Text: labels are passed to PLplot as they are (UTF-8). PLplot's escape character is '#': "#u" and
 * "#d" raise and lower (m/s#u2#d is m/s squared); write "##" for a literal '#'.
 *
 * Memory: every create/add function copies what it is given; the caller keeps its own arrays.
 * Rendering allocates scratch memory for the transformed and decimated series and frees it.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_PLOT_H
#define REBSIM_PLOT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Output format of reb_figure_write. */
typedef enum { REB_PLOT_PNG = 0, REB_PLOT_SVG } reb_plot_format;

/* Scale of a panel's y axis. */
typedef enum {
    REB_SCALE_LINEAR = 0, /* values as they are */
    REB_SCALE_LOG10,      /* logarithmic axis (decades); values <= 0 are clipped to the floor */
    REB_SCALE_DB          /* 20 log10(|y| / db_ref), linear axis in dB; clipped to max - db_range */
} reb_axis_scale;

/* How a series is drawn. */
typedef enum {
    REB_STYLE_LINE = 0,    /* polyline; non-finite values break the line */
    REB_STYLE_MARKERS,     /* a filled dot at each point */
    REB_STYLE_STEMS,       /* a vertical line from the baseline to each point, with a dot on top */
    REB_STYLE_LINE_MARKERS /* polyline and dots */
} reb_series_style;

/* Where a panel's legend sits (inside the axes). */
typedef enum {
    REB_LEGEND_TOP_RIGHT = 0,
    REB_LEGEND_TOP_LEFT,
    REB_LEGEND_BOTTOM_RIGHT,
    REB_LEGEND_BOTTOM_LEFT,
    REB_LEGEND_NONE
} reb_legend_pos;

/* Palette: colours 0..REB_PLOT_NCOLORS-1 (blue, orange, green, red, purple, brown, pink, grey,
 * olive, cyan); REB_COLOR_AUTO takes the next colour of the panel in turn; REB_COLOR_BLACK. */
#define REB_PLOT_NCOLORS 10
#define REB_COLOR_AUTO (-1)
#define REB_COLOR_BLACK (-2)

typedef struct {
    size_t width_px;   /* image width in pixels, 200..8000; default 1200 */
    size_t height_px;  /* image height in pixels, 150..8000; default 700 */
    double font_scale; /* text size relative to the default (1.0), 0.3..4 */
    const char *title;   /* figure title above all panels, or NULL (copied) */
    const char *caption; /* one line of small text at the bottom left, or NULL (copied) */
} reb_figure_config;

typedef struct {
    reb_series_style style;
    int color;          /* palette index, REB_COLOR_AUTO or REB_COLOR_BLACK */
    double line_width;  /* in pixels-ish PLplot pen widths, > 0; default 1.5 */
    double marker_scale; /* dot size relative to the default, > 0; default 1.0 */
    int dashed;         /* 1 = dashed line */
    double baseline;    /* stems: y value where stems start (in data units); default 0 */
    const char *label;  /* legend text, or NULL for no legend entry (copied) */
} reb_series_opts;

typedef struct reb_figure reb_figure;
typedef struct reb_panel reb_panel; /* owned by its figure */

/* 1200 x 700 pixels, font scale 1, no title, no caption. */
reb_figure_config reb_figure_config_default(void);
/* Line, auto colour, width 1.5, marker scale 1, solid, baseline 0, no label. */
reb_series_opts reb_series_opts_default(void);

/* A figure of n_panels (1..8) panels stacked top to bottom, of equal height.
 * REB_OK, REB_EINVAL (size or font scale out of range, n_panels out of range), REB_ENOMEM. */
int reb_figure_create(reb_figure **out, const reb_figure_config *cfg, size_t n_panels);
void reb_figure_destroy(reb_figure *f); /* accepts NULL */

size_t reb_figure_panel_count(const reb_figure *f);
/* Panel i (0 = top) of the figure; i < panel count (assert). Valid for the figure's life. */
reb_panel *reb_figure_panel(reb_figure *f, size_t i);

/* Axis labels WITH UNITS ("Time [s]") and the panel title; NULL leaves a text empty. Copied.
 * REB_OK or REB_ENOMEM. */
int reb_panel_set_labels(reb_panel *p, const char *xlabel, const char *ylabel, const char *title);
/* Fixed axis ranges in data units (for LOG10/DB y axes, in the transformed unit: decades are given
 * as the plain values, e.g. 1e-3..1; dB as dB). NAN for either end = automatic.
 * REB_OK or REB_EINVAL (min >= max, infinite). */
int reb_panel_set_xlim(reb_panel *p, double xmin, double xmax);
int reb_panel_set_ylim(reb_panel *p, double ymin, double ymax);
/* y-axis scale. db_ref (> 0) is the 0 dB reference for REB_SCALE_DB; db_range (> 0, dB) is how far
 * below the largest value the automatic y range reaches for DB, and in decades x 20 for LOG10
 * (values below are clipped). REB_OK or REB_EINVAL. Default: linear, ref 1, range 100 dB. */
int reb_panel_set_yscale(reb_panel *p, reb_axis_scale scale, double db_ref, double db_range);
/* Legend position. REB_OK or REB_EINVAL (unknown position). */
int reb_panel_set_legend(reb_panel *p, reb_legend_pos pos);
/* Short text (one line) written at the top left inside the axes, e.g. "82 impacts". Copied.
 * REB_OK or REB_ENOMEM. */
int reb_panel_set_note(reb_panel *p, const char *note);

/* Add a series of n points (1 <= n <= 2^31-1). x may be NULL: then x[i] = x0 + i * dx (dx > 0).
 * Non-finite values are allowed and not drawn. Data copied.
 * REB_OK, REB_EINVAL (n = 0 or too large, bad options, dx <= 0 or non-finite x0/dx), REB_ENOMEM. */
int reb_panel_add_series(reb_panel *p, const double *x, const double *y, size_t n,
                         const reb_series_opts *opts);
int reb_panel_add_series_uniform(reb_panel *p, double x0, double dx, const double *y, size_t n,
                                 const reb_series_opts *opts);

/* A dashed vertical line across the panel at x (data units) with a vertical label (or NULL) at the
 * top; color as in reb_series_opts. REB_OK, REB_EINVAL (non-finite x, bad colour), REB_ENOMEM. */
int reb_panel_add_vline(reb_panel *p, double x, const char *label, int color);
/* Vertical lines at k * f0 for k = 1..n_harmonics, labelled "1x NAME", "2x NAME", ... (labels are
 * dropped where lines would be closer than ~18 pixels). f0 > 0, 1 <= n_harmonics <= 1000.
 * REB_OK, REB_EINVAL, REB_ENOMEM. */
int reb_panel_add_harmonics(reb_panel *p, double f0, size_t n_harmonics, const char *name, int color);
/* A dashed horizontal line at y (data units, before any dB/log transform) with a label at the right.
 * Codes as reb_panel_add_vline. */
int reb_panel_add_hline(reb_panel *p, double y, const char *label, int color);

/* Error bars: a vertical bar from ylo[i] to yhi[i] at x[i] with short caps, i < n (1 <= n <= 2^31-1),
 * in the colour of the series it belongs to (palette index or REB_COLOR_BLACK); the bars count for
 * the automatic y range. Non-finite ends are not drawn. Data copied.
 * REB_OK, REB_EINVAL (n, colour), REB_ENOMEM. */
int reb_panel_add_errorbars(reb_panel *p, const double *x, const double *ylo, const double *yhi, size_t n, int color);

/* ---- colour maps ---- */
typedef struct {
    double zmin, zmax;     /* colour range in data units (after zscale); NAN = the data's extremes */
    const char *zlabel;    /* colour-bar label WITH UNITS ("kurtosis [1]"), or NULL (copied) */
    reb_axis_scale zscale; /* REB_SCALE_LINEAR or REB_SCALE_DB: 20 log10(|z| / db_ref), the automatic
                              range reaching db_range below the largest value */
    double db_ref, db_range;
} reb_image_opts;

/* Linear, automatic range, no label, dB reference 1 and range 60 dB. */
reb_image_opts reb_image_opts_default(void);

/* A colour map of nx x ny cells (1 <= nx, ny <= 8192): cell (i, j) covers [x_edges[i], x_edges[i+1]]
 * x [y_edges[j], y_edges[j+1]] (edges strictly increasing, finite) and takes the colour of
 * z[j * nx + i] (rows along y) in a perceptually uniform map (viridis: dark blue low, yellow high),
 * with a colour bar right of the panel. The image lies under the panel's series and lines; its
 * edges count for the automatic x and y ranges. One image per panel. Cells with a non-finite z are
 * drawn at the low end. Data copied.
 * REB_OK, REB_EINVAL (sizes, edges, options, a second image), REB_ENOMEM. */
int reb_panel_add_image(reb_panel *p, const double *z, size_t nx, size_t ny, const double *x_edges,
                        const double *y_edges, const reb_image_opts *opts);

/* Render and write the figure to path (created or truncated) in the given format, at the
 * configured pixel size. The figure is not modified and may be written again.
 * REB_OK, REB_EINVAL (path empty or "-"), REB_EIO (path cannot be opened for writing),
 * REB_EUNSUPPORTED (PLplot has no cairo driver for the format), REB_ENOMEM,
 * REB_EINTERNAL (PLplot reported an error; its message is in reb_last_error()). */
int reb_figure_write(const reb_figure *f, const char *path, reb_plot_format fmt);

/* Render the figure into memory (PLplot "memcairo"): rgba[width_px * height_px * 4] row-major,
 * top row first, bytes R, G, B, A. The caller owns the buffer. Meant for tests and previews.
 * REB_OK, REB_EUNSUPPORTED (no memcairo driver), REB_ENOMEM, REB_EINTERNAL. */
int reb_figure_render_rgba(const reb_figure *f, unsigned char *rgba);

#ifdef __cplusplus
}
#endif
#endif
