/* rebsim program: shared helpers of the subcommands. Only cli/ prints and chooses exit codes.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_CLI_H
#define REB_CLI_H

#include <stddef.h>
#include <stdint.h>

#include "rebsim/io.h"
#include "rebsim/results.h"

#define REB_CLI_PI 3.14159265358979323846

/* Exit codes of the program. */
enum { REB_EXIT_OK = 0, REB_EXIT_FAIL = 1, REB_EXIT_USAGE = 2 };

int cmd_generate(int argc, char **argv);
int cmd_bearing(int argc, char **argv);
int cmd_analyze(int argc, char **argv);
int cmd_pulse(int argc, char **argv);
int cmd_dataset(int argc, char **argv);
int cmd_paper(int argc, char **argv);
int cmd_speed(int argc, char **argv);
int cmd_map(int argc, char **argv);

/* Print "rebsim <cmd>: error: <message>" on one line to stderr. */
void cli_error(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Print the library's last error for a failed call: "rebsim <cmd>: error: <what>: <detail>". */
int cli_lib_error(const char *cmd, const char *what, int code);

/* An audio file read without --channel must have one channel: with several, the first would be
 * taken silently (a DE/FE recording analysed on the wrong sensor). path was just read with o
 * (channel 0); reb_signal_check_mono finds out. 0 when mono or not audio, else -1 (printed,
 * naming --channel). */
int cli_check_mono(const char *cmd, const char *path, const reb_read_options *o);

/* SIGINT and SIGTERM for the commands that poll for them (every command that writes files:
 * generate, analyze, speed, map, pulse, paper, dataset): the handler only records the signal, so
 * that the command stops at the next block, stage, figure or file and unwinds normally (its output
 * set removes every temporary, nothing is committed); a second signal ends the program at once.
 * cli_interrupted() is the signal received (0 = none), also as a reb_cancel_fn (cli_cancel) for the
 * library's long calls. cli_interrupt_check(cmd): 0 when no signal came, else 1 after printing, once
 * per run, "rebsim <cmd>: error: interrupted by SIGINT: nothing written (the temporaries are
 * removed)". cli_lib_error() with REB_ECANCELED prints that line. cli_commit(cmd, set): the last
 * check, then reb_outset_commit; 0, or -1 (printed). cli_interrupt_finish() (at the end of main)
 * ends the program by the signal received, after the cleanup, so that the parent sees how it ended
 * (exit status 128 + signal in a shell). */
void cli_interrupt_install(void);
int cli_interrupted(void);
int cli_cancel(void *unused);
int cli_interrupt_check(const char *cmd);
int cli_commit(const char *cmd, reb_outset *set);
const char *cli_signal_name(int sig);
void cli_interrupt_finish(void);

/* What a folder written by `rebsim generate` holds, read from its meta.json. */
typedef struct {
    char signal[4096], marker[4096], speed[4096], impacts[4096]; /* the files' paths */
    double order;           /* parameters.order, NaN when absent */
    char fault[16];         /* parameters.fault ("outer", ...), "" when none */
    int builtin_pulse;      /* the base pulse was the built-in SYNTHETIC one */
    int file_pulse;         /* generate --pulse FILE: the file as the generator read it */
    char pulse_path[4096], pulse_sha[65], pulse_variable[256];
    double pulse_fs, pulse_start, pulse_length;
    int pulse_dc;
} cli_folder;

/* Read dir/meta.json into f. 0, or -1 ("DIR: not a generate folder (...)" printed). */
int cli_folder_load(const char *cmd, const char *dir, cli_folder *f);

/* The usual name of a fault kind's characteristic frequency, for lines on spectra and maps:
 * "outer" -> "BPFO", "inner" -> "BPFI", "ball" -> "BSF", "ball2" -> "2xBSF", "cage" -> "FTF";
 * otherwise (also NULL) other. */
const char *cli_fault_line_name(const char *kind, const char *other);

/* Strict number parsing: the whole string must be a finite number. 0 on success, -1 on error
 * (message printed, naming the option). */
int cli_parse_double(const char *cmd, const char *opt, const char *s, double *out);
int cli_parse_size(const char *cmd, const char *opt, const char *s, size_t *out);
int cli_parse_u64(const char *cmd, const char *opt, const char *s, uint64_t *out);
/* Comma-separated list of doubles; *out malloc'ed. */
int cli_parse_list(const char *cmd, const char *opt, const char *s, double **out, size_t *n);

/* Option table for a small getopt_long-free parser: "--name value" and "--name=value". */
typedef struct {
    const char *name;   /* without the leading "--" */
    int has_arg;        /* 1 = takes a value */
    int id;             /* returned by cli_next_opt */
} cli_opt;

typedef struct {
    int argc;
    char **argv;
    int i;              /* next argument */
    const char *value;  /* value of the last option */
    const char *positional[8];
    int n_positional;
} cli_parser;

void cli_parser_init(cli_parser *p, int argc, char **argv);
/* Returns an option id, 0 at the end, -1 on error (message printed). Positional arguments are
 * collected in p->positional. "-o" is accepted as an alias of "--output", "-h" of "--help". */
int cli_next_opt(cli_parser *p, const char *cmd, const cli_opt *opts);


/* ---- the analysis pipeline's output (cli_results.c) ---- */

/* An emit callback of reb_pipeline_config writing each table into res, except those named in skip
 * (a NULL-terminated list, or NULL). */
typedef struct {
    reb_results *res;
    const char *const *skip;
} cli_results;
int cli_results_emit(void *ctx, const reb_results_table *t);

/* Every number and string of the summary JSON as attributes of res (objects as groups, the
 * elements of an array of objects as groups h<harmonic> or i<index>). Returns the codes of
 * reb_results_attr_*, REB_EINVAL for text that is not JSON. */
int cli_results_summary_attrs(reb_results *res, const char *summary_json);

/* Print the library's last error; a message opening with a configuration field named in
 * fields[i][0] ("envelope.hp_hz: ...") names the option fields[i][1] instead ("--hp: ..."), any
 * other is prefixed by what. Returns REB_EXIT_FAIL. */
int cli_pipeline_error(const char *cmd, const char *what, int code, const char *const (*fields)[2], size_t n_fields);

#endif
