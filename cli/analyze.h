/* Private to cli/: what `rebsim analyze` (cmd_analyze.c) and `rebsim diagnose` (cmd_diagnose.c)
 * share - the option ids, the parsed arguments, the parser (one per command's option table), the
 * run (read the inputs, run the library's pipeline, write results and summary.json, draw), and the
 * diagnosis hooks the run calls in diagnose mode.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_CLI_ANALYZE_H
#define REB_CLI_ANALYZE_H

#include <jansson.h>
#include <stddef.h>

#include "cli.h"
#include "cli_plot.h"
#include "cli_runup.h"
#include "rebsim/analysis.h"
#include "rebsim/bearing.h"
#include "rebsim/results.h"

/* Option ids: a command's table maps its names to these (diagnose's --harmonics is the comb's,
 * analyze's the reported lines'). */
enum {
    O_HELP = 1, O_OUT, O_MARKERS, O_MARKER_ORDER, O_TACHO, O_TACHO_THR, O_TACHO_HYST, O_TACHO_PPR,
    O_TACHO_FALL, O_SPEED, O_SPEED_UNIT, O_RPM, O_ORDER, O_BEARING, O_FAULT, O_FS, O_VARIABLE,
    O_CHANNEL, O_IMPACTS, O_PULSE, O_BANDS, O_FLOOR, O_HP, O_LP, O_BAND_HI, O_FORDER, O_SQUARED,
    O_WINDOW, O_SPC, O_INTERP, O_MAP, O_ANTIALIAS, O_HARMONICS, O_TOL, O_QUIET, O_BRIEF, O_PLOT, O_WELCH,
    O_FORMAT, O_THREADS, O_FFT_EXACT, O_VIBRATION, O_TRACK_ORDER,
    /* band selection and pre-whitening (analyze and diagnose) */
    O_BAND, O_CRITERION, O_LEVELS, O_MIN_BW, O_LIMITS, O_PREWHITEN,
    /* diagnose */
    O_ELEMENTS, O_ELEM_D, O_PITCH_D, O_ANGLE, O_ALPHA, O_SLIP, O_COMB_HARMONICS, O_SIDEBANDS
};

typedef struct {
    const char *cmd;         /* "analyze" or "diagnose" (messages) */
    int diagnose;            /* 1: rebsim diagnose */
    const cli_opt *opts;     /* the command's option table */
    void (*help)(void);
    const char *input, *outdir, *markers, *tacho, *speed, *impacts, *pulse, *variable, *bearing, *fault;
    double rpm, order, fs_hz, marker_order, track_order;
    int quiet, brief, plot, speed_rpm, channel_given, vibration;
    cli_tacholess tl;        /* --speed-from-vibration and its options (analyze) */
    size_t channel;
    double *bands;
    size_t n_bands;
    /* diagnose: a geometry given by options (n_elements > 0), or the folder's */
    double geom_n, geom_d, geom_D, geom_angle_deg;
    int band_given;          /* --band given (diagnose defaults to auto) */
    reb_pipeline_config cfg; /* every analysis option lands here */
    reb_results_format format;
    /* from a generate folder */
    int from_folder, builtin_pulse, folder_pulse;
    char sig_path[4096], mk_path[4096], sp_path[4096], imp_path[4096];
    char fp_path[4096], fp_sha[65], fp_variable[256];
    double fp_fs, fp_start, fp_length;
    int fp_dc;
    char folder_bearing[128];  /* the folder's catalogue bearing, or "" (cli_folder.bearing) */
    double folder_geom[4];     /* the folder's geometry (cli_folder.geometry); n 0 = none */
    /* the bearing of the diagnosis, once resolved */
    char bearing_name[160];
} args;

/* Defaults (the library's) for command cmd with its table and help. */
void analyze_defaults(args *a, const char *cmd, int diagnose, const cli_opt *opts, void (*help)(void));
/* Parse argv into a. 0, 1 (--help printed), -1 (error printed). */
int analyze_parse(int argc, char **argv, args *a);
/* Run. Returns a REB_EXIT_* code (messages printed). */
int analyze_run(args *a);
void analyze_free(args *a);

/* ---- diagnose mode (cmd_diagnose.c) ---- */

/* After parsing: the diagnose options' ranges (messages name the option). 0, or -1 (printed). */
int diagnose_check_args(const args *a);
/* Before the pipeline is made: the bearing (options, else the folder's) into a->cfg.diagnose.
 * 0, or -1 (printed). */
int diagnose_prepare(args *a);
/* After the run: the verdict of the library's (report.verdict, summary.json "diagnosis") as one
 * human line in *line (malloc'ed). 0, or -1 (printed: no diagnosis). */
int diagnose_line(const reb_pipeline *p, char **line);
/* The figures of a diagnosis: plot_diagnosis (the primary spectrum with each class's comb) and,
 * when the kurtogram chose the band, plot_kurtogram. */
void diagnose_draw(const args *a, cli_plot *cp, const reb_pipeline *p);

#endif
