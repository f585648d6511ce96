/* rebsim program: the figures shared by `rebsim paper` and the --plot option of `rebsim generate`,
 * `rebsim analyze` and `rebsim pulse`, in one house style: white page, labelled axes with units,
 * legends, fault lines and their harmonics marked on spectra, and a footer naming where the base
 * pulse came from (SYNTHETIC for the built-in stand-in).
 *
 * Figures join the command's output set (reb_outset): each is rendered by PLplot to a scratch file
 * in the set's folder, read back and added with reb_outset_add_bytes, so the figures appear with
 * the command's other files or, on any failure, none of them does.
 *
 * Errors: every helper records the first failure in *cp->rc (REB_EXIT_FAIL, after printing one
 * "rebsim <cmd>: error: ..." line) and does nothing more once it is set; the caller checks *rc.
 * Helpers that return a figure return NULL on failure (or when *rc is already set).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_CLI_PLOT_H
#define REB_CLI_PLOT_H

#include <stddef.h>

#include "rebsim/impacts.h"
#include "rebsim/io.h"
#include "rebsim/plot.h"
#include "rebsim/results.h"
#include "rebsim/pulse.h"

typedef struct {
    const char *cmd;    /* command name for error lines */
    reb_outset *set;    /* the command's output set (borrowed) */
    int *rc;            /* the caller's status: 0, or REB_EXIT_FAIL once a failure was printed */
    char scratch[4200]; /* render file in the set's folder */
    int have_scratch;
    char footer[400];   /* caption line of every figure */
    size_t n_figs;      /* figures written (PNG + SVG each) */
} cli_plot;

/* Start drawing into set: creates the hidden scratch file <dir>/.rebsim-plot.tmp-<pid>-XXXXXX (removed by
 * cli_plot_close; left by a SIGKILL, the next output set in the folder removes it). Returns 0, or
 * REB_EXIT_FAIL (printed; *rc set). cli_plot_close must be called before the set is committed or
 * destroyed (it removes the scratch file, so a folder the set created can be removed again). */
int cli_plot_open(cli_plot *cp, const char *cmd, reb_outset *set, int *rc);
void cli_plot_close(cli_plot *cp);

/* Footer of every figure: "Base pulse: built-in SYNTHETIC stand-in (not a measurement) | TAIL"
 * when synthetic is 1; "Base pulse: SOURCE PATH | TAIL" when path is given; else "TAIL". */
void cli_plot_set_footer(cli_plot *cp, int synthetic, const char *source, const char *path, const char *tail);

/* 1 when x[n] at fs_hz is the built-in SYNTHETIC pulse (as `rebsim pulse builtin` writes it, to
 * float32 precision), so a figure of it can say so; else 0 (also without memory). */
int cli_plot_is_builtin(const double *x, size_t n, double fs_hz);

/* Copy text for a figure: '#' is PLplot's escape character (plot.h), so a literal one is doubled. */
void cli_plot_text(char *dst, size_t cap, const char *src);

/* Record a failed library call (first one wins); returns *cp->rc. */
int cli_plot_fail(cli_plot *cp, const char *what, int code);
/* cli_plot_fail when code < 0. */
void cli_plot_ck(cli_plot *cp, int code, const char *what);
/* Record an allocation failure. */
void cli_plot_oom(cli_plot *cp);

/* A figure of n_panels stacked panels, 1200 x height_px pixels, with the footer as caption. */
reb_figure *cli_plot_figure(cli_plot *cp, size_t n_panels, size_t height_px, const char *title);
/* Write f as NAME.png and NAME.svg into the set and destroy f (also when f is NULL or *rc is set:
 * then nothing is written; after SIGINT/SIGTERM nothing is drawn, the "interrupted" line is
 * printed and *rc set). Returns 0 when both files were added, else -1. */
int cli_plot_save(cli_plot *cp, reb_figure *f, const char *name);

/* Series defaults with a label, palette colour (or REB_COLOR_AUTO/BLACK) and style. */
reb_series_opts cli_plot_opts(const char *label, int color, reb_series_style style);
void cli_plot_labels(cli_plot *cp, reb_panel *p, const char *xlabel, const char *ylabel, const char *title);
/* y[i] at x0 + i dx. */
void cli_plot_line(cli_plot *cp, reb_panel *p, double x0, double dx, const double *y, size_t n, const char *label,
                   int color);
void cli_plot_xy(cli_plot *cp, reb_panel *p, const double *x, const double *y, size_t n, const char *label,
                 int color, reb_series_style style);

/* A uniformly sampled series: y[i] at x0 + i dx (borrowed). */
typedef struct {
    const double *y;
    size_t n;
    double x0, dx;
} cli_series;

/* Reduces a long stream to a plottable series in bounded memory: up to 2^17 samples are kept as
 * they are; longer streams keep the minimum and maximum of each of about 2^15 buckets (drawn as a
 * zig-zag at half the bucket spacing: the envelope of the signal, which is what a 1200-pixel wide
 * figure shows). The first head_n samples are also kept in full, for zoomed panels. */
typedef struct {
    double *y, *head;
    size_t n, cap, bucket, fill, n_head, head_cap;
    double lo, hi, fs_hz;
} cli_reducer;

/* n_total: samples that will be pushed (sizes the buckets); fs_hz > 0. Returns 0 or -1 (no memory). */
int cli_reducer_init(cli_reducer *r, size_t n_total, double fs_hz, size_t head_n);
void cli_reducer_push(cli_reducer *r, const double *x, size_t n);
/* The overview (after the last push; flushes a partial bucket) and the full-rate head. */
cli_series cli_reducer_series(cli_reducer *r);
cli_series cli_reducer_head(const cli_reducer *r);
void cli_reducer_free(cli_reducer *r);

/* ---- figures and panels shared by several commands (paper figure numbers) ---- */

/* Shaft speed in rpm with its mean (Fig. 9); mean_hz NAN = the series' mean. */
void cli_panel_speed(cli_plot *cp, reb_panel *p, const cli_series *speed_hz, double mean_hz);
/* order x shaft speed and 1 / impact interval (Fig. 10). */
void cli_panel_impact_rate(cli_plot *cp, reb_panel *p, const cli_series *speed_hz, double order, double jitter,
                           const reb_impact *imp, size_t m);
/* FRF over the speed range [lo_hz, hi_hz] with each impact's interpolated value (Fig. 12 top; the
 * impacts are drawn only when with_impacts), and the amplitude factors a_i over time (bottom). */
void cli_panel_frf(cli_plot *cp, reb_panel *p, const double *frf, size_t bins, double df_hz, double lo_hz,
                   double hi_hz, double mean_hz, const reb_impact *imp, size_t m, int with_impacts,
                   const char *ylabel);
void cli_panel_amplitudes(cli_plot *cp, reb_panel *p, const reb_impact *imp, size_t m, const char *title);
/* Signal and shaft speed in rpm (Fig. 13). */
reb_figure *cli_fig_signal_speed(cli_plot *cp, const char *title, const cli_series *sig, const cli_series *speed_hz,
                                 size_t n_impacts, const char *ylabel);
/* Signal (top) and its first zoom_s seconds (bottom, from zoom) with marker stems at t[m] (Figs. 16, 18). */
reb_figure *cli_fig_markers_over(cli_plot *cp, const char *title, const cli_series *sig, const cli_series *zoom,
                                 const double *t, size_t m, const char *mlabel, double zoom_s, const char *ylabel);
/* One-sided amplitude spectrum on a dB axis (Figs. 6, 14). */
void cli_panel_spectrum(cli_plot *cp, reb_panel *p, const double *amp, size_t nb, double df_hz, const char *label,
                        const char *title, const char *ylabel, reb_series_style style);
/* Envelope (top) and envelope spectrum up to xmax_hz with n_harm harmonics of f_fault_hz marked, and
 * any further ones in view (bottom; none when f_fault_hz is not finite) (Fig. 15). A record longer
 * than CLI_ENV_ZOOM_MIN_S s with a fault frequency and at least 4 x CLI_ENV_ZOOM_PERIODS fault
 * periods gets a middle panel: the envelope over CLI_ENV_ZOOM_PERIODS fault periods from the
 * record's middle (a 10 s record otherwise draws as a solid block). */
#define CLI_ENV_ZOOM_MIN_S 2.0
#define CLI_ENV_ZOOM_PERIODS 5
reb_figure *cli_fig_envelope(cli_plot *cp, const char *title, const char *env_title, const double *env, size_t n,
                             double fs_hz, const double *eamp, size_t nb, double df_hz, double f_fault_hz,
                             size_t n_harm, const char *fault_name, double xmax_hz, const char *yl_env,
                             const char *yl_amp);
/* The true speed (black, when speed_hz is given) and the speed from marker sets (Fig. 19): call
 * cli_panel_marker_speed once, then cli_series_marker_speed for each set (k = 0, 1, ...). */
void cli_panel_marker_speed(cli_plot *cp, reb_panel *p, const double *speed_hz, size_t n, double fs_hz);
void cli_series_marker_speed(cli_plot *cp, reb_panel *p, const double *mid_s, const double *hz, size_t m,
                             const char *label, size_t k);
/* Envelope order spectrum up to xmax orders with n_harm harmonics of the fault order marked, and any
 * further ones in view (Fig. 21). */
void cli_panel_order_spectrum(cli_plot *cp, reb_panel *p, const double *amp, size_t nb, double df_order,
                              double fault_order, size_t n_harm, const char *fault_name, double xmax,
                              const char *title, int color, const char *ylabel);
/* A colour map (spectrogram, rpm-frequency or rpm-order map) in dB, 60 dB of range: cell (i, j) =
 * z[i * ny + j] (frames x bins, as maps.h gives them) centred at (x0 + i dx, y0 + j dy), with a
 * colour bar labelled bar_label. Maps larger than CLI_MAP_MAX_X x CLI_MAP_MAX_Y cells are reduced
 * to the largest value of blocks of cells; NaN cells (no data) are drawn at the low end
 * (plot.h). */
#define CLI_MAP_MAX_X 1100
#define CLI_MAP_MAX_Y 600
void cli_panel_map(cli_plot *cp, reb_panel *p, const double *z, size_t nx, size_t ny, double x0, double dx, double y0,
                   double dy, const char *xlabel, const char *ylabel, const char *title, const char *bar_label);
/* Hits of a recording x[n] with the chosen one and the saturated ones marked (top) and the chosen
 * hit cut[n_cut], cut from cut_start_s in the recording, with the legend cut_label (bottom) (Fig. 3).
 * what: title of the top panel (escaped here). */
reb_figure *cli_fig_hits(cli_plot *cp, const char *title, const char *what, const double *x, size_t n, double fs_hz,
                         const reb_hit *hits, size_t nh, size_t chosen, const double *cut, size_t n_cut,
                         double cut_start_s, const char *cut_label, const char *ylabel);
/* The ADC's range +/- full_scale (sample units) as dashed lines over the recording of a
 * cli_fig_hits figure, so a saturated hit is seen to reach it; nothing when full_scale <= 0. */
void cli_hits_full_scale(cli_plot *cp, reb_figure *f, double full_scale);
/* Decay of a pulse (Fig. 4): RMS envelope in dB over the windows of dc, the threshold and the decay
 * time, which is computed here (reb_pulse_decay_time) and returned in *decay_s / *decayed.
 * Returns the figure, or NULL (also when the pulse is shorter than one window: *rc then stays 0). */
reb_figure *cli_fig_decay(cli_plot *cp, const char *title, const double *pulse, size_t n, double fs_hz,
                          double noise_rms, const char *ylabel, double *decay_s, int *decayed);

/* A kurtogram map (the table "kurtogram" of reb_kurtogram_table: level, row, band, lo_hz, hi_hz,
 * fc_hz, kurtosis per band) as an image level x frequency on panel p, each row's cells reaching
 * half way to its neighbours' levels, with the band of row chosen_row from lo_hz to hi_hz outlined;
 * zlabel names the criterion. */
void cli_panel_kurtogram(cli_plot *cp, reb_panel *p, const reb_results_table *t, double fs_hz, size_t chosen_row,
                         double lo_hz, double hi_hz, const char *zlabel, const char *title);

#endif
