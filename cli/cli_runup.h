/* rebsim program: what `rebsim speed` and `rebsim map` share: the signal (a file or a generate
 * folder) with its fault order, the envelope band, the tacholess speed options, the speed sources of
 * a map, and the result-file format. Only parsing, reading and printing; the numbers come from the
 * library (tacholess.h, maps.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_CLI_RUNUP_H
#define REB_CLI_RUNUP_H

#include <stddef.h>

#include "cli.h"
#include "rebsim/io.h"
#include "rebsim/results.h"
#include "rebsim/tacholess.h"

/* Option ids of the shared options (above any command's own). */
enum {
    CLI_RU_FS = 1000, CLI_RU_VARIABLE, CLI_RU_CHANNEL, CLI_RU_ORDER, CLI_RU_BEARING, CLI_RU_FAULT, CLI_RU_HP,
    CLI_RU_BAND_HI, CLI_RU_LP, CLI_RU_FORDER, CLI_RU_FORMAT,
    CLI_TL_RANGE, CLI_TL_START, CLI_TL_SOURCE, CLI_TL_HARMONICS, CLI_TL_WINDOW, CLI_TL_HOP, CLI_TL_SPEEDS,
    CLI_TL_ACCEL, CLI_TL_BANDWIDTH, CLI_TL_ITER, CLI_TL_RHARM
};

/* The shared entries of a command's option table (cli_opt rows, no terminator). */
#define CLI_RUNUP_SIGNAL_OPTS                                                                                          \
    {"fs", 1, CLI_RU_FS}, {"variable", 1, CLI_RU_VARIABLE}, {"channel", 1, CLI_RU_CHANNEL},                            \
        {"order", 1, CLI_RU_ORDER}, {"bearing", 1, CLI_RU_BEARING}, {"fault", 1, CLI_RU_FAULT}, {"hp", 1, CLI_RU_HP}, \
        {"band-hi", 1, CLI_RU_BAND_HI}, {"lp", 1, CLI_RU_LP}, {"filter-order", 1, CLI_RU_FORDER},                     \
        {"format", 1, CLI_RU_FORMAT}
#define CLI_RUNUP_TACHOLESS_OPTS                                                                                       \
    {"rpm-range", 1, CLI_TL_RANGE}, {"start-rpm", 1, CLI_TL_START}, {"track", 1, CLI_TL_SOURCE},                       \
        {"track-harmonics", 1, CLI_TL_HARMONICS}, {"track-window", 1, CLI_TL_WINDOW}, {"track-hop", 1, CLI_TL_HOP},  \
        {"track-speeds", 1, CLI_TL_SPEEDS}, {"track-accel", 1, CLI_TL_ACCEL}, {"bandwidth", 1, CLI_TL_BANDWIDTH},    \
        {"iterations", 1, CLI_TL_ITER}, {"refine-harmonics", 1, CLI_TL_RHARM}

/* The signal, its fault order and the envelope band. */
typedef struct cli_runup_signal cli_runup_signal;
struct cli_runup_signal {
    /* options */
    const char *input, *variable, *bearing, *fault;
    double fs_hz, order;      /* --fs (0 = from the file), --order (NaN = none) */
    size_t channel;
    int channel_given;
    double hp_hz, band_hi_hz, lp_hz; /* envelope band (envelope.h defaults) */
    int filter_order;
    reb_results_format format;
    /* after cli_runup_load */
    reb_signal sig;
    const char *sig_path;     /* the signal file read */
    char sig_file[4096];      /* its path when from a folder */
    int from_folder, builtin_pulse; /* a generate folder; its pulse is the built-in SYNTHETIC one */
    char folder_speed[4096], folder_marker[4096]; /* the folder's speed.wav and marker.wav */
    double file_rpm;          /* a CWRU-style .mat file's X<n>RPM next to X<n>_..., else NaN */
    char file_rpm_var[64];
    const char *fault_label;  /* BPFO, BPFI, BSF, 2xBSF, FTF, or "fault order" */
    /* set by the command before cli_runup_load (NULL: none): queues on pf the other files it is
     * going to read (cli_prefetch_signal, cli_prefetch_times; cli.h), called once the folder's paths
     * are known; they are read on two threads with the signal and handed over to
     * cli_runup_read_same and cli_read_times (freed by cli_runup_signal_free when not taken) */
    void (*prefetch)(const cli_runup_signal *s, const void *ctx, cli_prefetch *pf);
    const void *prefetch_ctx;
    cli_prefetch pf;
};

/* Defaults (envelope band of envelope.h, h5 results, order NaN). */
void cli_runup_signal_init(cli_runup_signal *s);
/* Handle a shared signal option: 1 handled, 0 not one of them, -1 bad value (printed). */
int cli_runup_signal_option(cli_runup_signal *s, const char *cmd, int id, const char *v);
/* Read the signal (file or generate folder: signal, speed, marker paths and the order from
 * meta.json, options given win), and what s->prefetch queues ahead of the command's own reads, the
 * order from --bearing/--fault, a CWRU rpm variable. 0 or -1 (printed). */
int cli_runup_load(const char *cmd, cli_runup_signal *s);
void cli_runup_signal_free(cli_runup_signal *s);
/* A second array of the signal's length from path (speed, marker, tacho), rate checked: 0, or -1
 * (printed). *out malloc'ed. */
int cli_runup_read_same(const char *cmd, const cli_runup_signal *s, const char *path, const char *what, double **out);
/* Help lines of the shared signal options. */
void cli_runup_signal_help(void);

/* The tacholess speed options. */
typedef struct {
    int have_range;
    reb_tacholess_config c;   /* fields given on the command line; fs, n, order, band set at run */
} cli_tacholess;

void cli_tacholess_init(cli_tacholess *t);
int cli_tacholess_option(cli_tacholess *t, const char *cmd, int id, const char *v);
/* Estimate the speed of s with the tracked order `order` (cycles per revolution of the component):
 * speed_hz[s->sig.n]. *keep (may be NULL) receives the object (for its ridge; the caller destroys
 * it). 0 or -1 (printed, naming the options). */
int cli_tacholess_run(const char *cmd, const cli_tacholess *t, const cli_runup_signal *s, double order,
                      double *speed_hz, reb_tacholess_report *rep, reb_tacholess **keep);
/* Help lines of the tacholess options, with the library's defaults. */
void cli_tacholess_help(void);

/* The library configuration of the options for a record of n samples at fs_hz, tracking `order`
 * (> 0, or 0: the caller's library fills it in, e.g. the pipeline's fault order), the envelope band
 * given; its cancel callback is cli_cancel (SIGINT/SIGTERM). 0, or -1 (printed: --rpm-range
 * missing). */
int cli_tacholess_config(const char *cmd, const cli_tacholess *t, double fs_hz, size_t n, double order, double hp_hz,
                         double band_hi_hz, double lp_hz, int filter_order, reb_tacholess_config *out);
/* The option behind a message of the tacholess module ("tacholess: harmonics 0 ..." ->
 * "--track-harmonics"), or NULL. */
const char *cli_tacholess_option_of(const char *msg);

/* cli_next_opt that handles the shared signal and tacholess options itself: returns the id of the
 * next other option (its value in p->value), 0 at the end, -1 on error (printed). */
int cli_runup_next(cli_parser *p, const char *cmd, const cli_opt *opts, cli_runup_signal *s, cli_tacholess *t);
/* After the options: exactly one SIGNAL (into s->input) and an output folder. 0 or -1 (printed). */
int cli_runup_finish(const cli_parser *p, const char *cmd, cli_runup_signal *s, const char *outdir);

/* summary.json (indent 2, 12 digits, a final newline) into the output set, and every number and
 * string of it as attributes of res (cli_results_summary_attrs: objects as groups), which is then
 * closed. 0, or -1 (printed). */
typedef struct json_t json_t;
int cli_runup_summary(const char *cmd, reb_outset *set, reb_results *res, json_t *js);

/* One-table helper: a table of n rows with a uniform or explicit axis and up to 6 columns. */
int cli_runup_table(reb_results *r, const char *group, const char *name, const char *description, size_t n,
                    const char *axis_name, const char *axis_unit, const double *axis, double axis_start,
                    double axis_step, size_t n_cols, const reb_results_column *cols);

#endif
