/* rebsim program: shared helpers of the subcommands. Only cli/ prints and chooses exit codes.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_CLI_H
#define REB_CLI_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#include "rebsim/io.h"
#include "rebsim/kurtogram.h"
#include "rebsim/pulse.h"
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
int cmd_kurtogram(int argc, char **argv);
int cmd_evaluate(int argc, char **argv);
int cmd_diagnose(int argc, char **argv);
int cmd_speed(int argc, char **argv);
int cmd_map(int argc, char **argv);

/* ---- library messages name configuration fields; the user typed options ----
 * The library names what a message is about by the configuration field or parameter key that sets
 * it ("envelope.hp_hz: ...", "(set hold_ends)", "choose one with reb_read_options.variable"); it
 * never names a program's option. Each command states once which option sets which field
 * (cli_set_names), and every library message it prints (cli_lib_error, cli_pipeline_error,
 * cli_error_named) names the option instead. */
typedef struct {
    const char *field;  /* as the library writes it: an identifier, dotted for nested fields */
    const char *option; /* what replaces it ("--hp") */
    int any_word;       /* 1: a single-word field (no '_' or '.') is replaced wherever it is a whole
                           word; 0: only with cli_names.all_words (words such as "order" or
                           "channel" are also plain English) */
} cli_field;

typedef struct {
    const cli_field *fields;
    size_t n_fields;
    int all_words;        /* 1: every field is replaced wherever it is a whole word */
    const char *keep[4];  /* text kept as it is wherever it appears (the paths the user gave) */
} cli_names;

/* The command's names (borrowed; NULL = none): from now on every library message printed names
 * the options. Called once, after parsing, by a command. */
void cli_set_names(const cli_names *names);
/* msg with every field of names (NULL: the command's) replaced by its option, into dst[cap]: a field
 * matches a whole identifier (letters, digits, '_', and '.' between them) outside a quoted '...'
 * and outside the keep texts; fields with '_' or '.' anywhere, single words as any_word/all_words say, and
 * a single word that opens the message as its key ("band: ...") always. */
void cli_name_options(const char *msg, const cli_names *names, char *dst, size_t cap);
/* cli_error of msg after cli_name_options (NULL names: the command's). */
void cli_error_named(const char *cmd, const char *msg, const cli_names *names);

/* Print "rebsim <cmd>: error: <message>" on one line to stderr. */
void cli_error(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Print the library's last error for a failed call: "rebsim <cmd>: error: <what>: <detail>", the
 * detail naming the command's options (cli_set_names). Returns REB_EXIT_FAIL. */
int cli_lib_error(const char *cmd, const char *what, int code);

/* Read a signal file (reb_signal_read_channels with o) for cmd. A file of several channels (audio
 * channels, text value columns, .npy rows after a time row, .mat matrix columns) is refused unless
 * channel_given (the user chose one with --channel; a text column named with --variable is a choice
 * made): channel 0 would be taken silently (the force row of an impact test, the fan end of a
 * drive-end recording). what: the message's context ("signal"). 0, or -1 after printing one line
 * naming the option (out is then empty). */
int cli_read_signal(const char *cmd, const char *what, const char *path, const reb_read_options *o, int channel_given,
                    reb_signal *out);

/* Times from a CSV with a t_s column (marker or impact times: impacts.csv, markers.csv) into *t
 * (malloc'ed, *m of them). 1 if the file is no table with such a column (an array file then: the
 * caller reads it as a signal), 0, or -1 after printing one line for cmd. */
int cli_read_times(const char *cmd, const char *path, double **t, size_t *m);

/* reb_signal_read_channels (n_channels may be NULL), or the same file read ahead by the current
 * cli_prefetch. Prints nothing. */
int cli_signal_read(reb_signal *out, const char *path, const reb_read_options *o, size_t *n_channels);

/* ---- the input files of a command read ahead on two threads (cli_prefetch.c) ----
 * A command queues the files it is going to read (its signal, the speed, marker and impact files of
 * a generate folder), cli_prefetch_run reads them on the calling thread and one more, and the
 * command then goes through its reads in its own order as before: cli_read_signal, cli_signal_read
 * and cli_read_times hand over a file read ahead when it was read with the same options, and read it
 * themselves otherwise. A read ahead that failed is not handed over: the command's own read fails
 * again, in its place, with its one-line message (so the checks, their order and every message are
 * those of the sequential run; the library's messages are thread-local). Only audio files
 * (libsndfile: its handles are independent) and t_s tables, regular files only, are read ahead;
 * other kinds (MATLAB via libmatio and HDF5, .npy, raw, text arrays), pipes and devices are read in
 * turn by the command. Results are those of
 * the sequential reads, bit for bit. */
#define CLI_PREFETCH_MAX 8
typedef struct {
    const char *path;   /* borrowed */
    int want_times;     /* a t_s table (cli_read_times) */
    int want_signal;    /* the file as a signal (after want_times: only when it is no t_s table) */
    int fs_from_file;   /* read at the file's rate: a later read at a given rate takes it if they agree */
    reb_read_options o;
    /* results */
    int times_rc, rc, have_signal;
    double *t;
    size_t m, nch;
    reb_signal sig;
} cli_prefetch_item;

typedef struct {
    cli_prefetch_item item[CLI_PREFETCH_MAX];
    size_t n;
} cli_prefetch;

void cli_prefetch_init(cli_prefetch *p);
/* Queue path as a signal read with o (NULL: the defaults; o->fs_hz 0: at the file's rate, checked
 * when taken; the string o->variable is borrowed). path NULL, a kind other than audio, no regular
 * file, or a full queue: nothing queued (the command reads it itself). */
void cli_prefetch_signal(cli_prefetch *p, const char *path, const reb_read_options *o);
/* Queue path as a t_s table and, when signal_too and it is none, as a signal at the file's rate. */
void cli_prefetch_times(cli_prefetch *p, const char *path, int signal_too);
/* Read what is queued (two threads; one when a thread cannot be started) and make p the current
 * prefetch of cli_read_signal, cli_signal_read and cli_read_times. Cannot fail (a failed read is
 * redone by the command). */
void cli_prefetch_run(cli_prefetch *p);
/* Free what was not handed over; p is no longer current. Accepts a p never run. */
void cli_prefetch_free(cli_prefetch *p);

/* The warnings of a pulse selection (REB_PULSE_WARN_*, pulse.h) as sentences, one per flag set, into
 * text[k] (at most CLI_PULSE_WARNINGS_MAX); fs_hz: the recording's rate. Returns how many. */
#define CLI_PULSE_WARNINGS_MAX 2
size_t cli_pulse_warnings(const reb_pulse_selection *s, double fs_hz, char text[][400]);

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
/* pthread_create(th, fn, arg) with SIGINT and SIGTERM blocked in the new thread, so that they go to
 * the main thread (whose handler records them). 1 when the thread started, else 0. */
int cli_thread_start(pthread_t *th, void *(*fn)(void *), void *arg);

/* What a folder written by `rebsim generate` holds, read from its meta.json. */
typedef struct {
    char signal[4096], marker[4096], speed[4096], impacts[4096]; /* the files' paths */
    double order;           /* parameters.order, NaN when absent */
    char fault[16];         /* parameters.fault ("outer", ...), "" when none */
    char bearing[128];      /* parameters.bearing (a catalogue name), "" when none */
    double geometry[4];     /* parameters.elements, element_diameter, pitch_diameter,
                               contact_angle_deg; 0 when absent */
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
/* --threads of the runners (dataset, evaluate): 1..4096 worker threads. */
int cli_parse_threads(const char *cmd, const char *s, size_t *out);
/* The default worker count: the cores online (at least 1). */
size_t cli_cores(void);
/* Comma-separated list of doubles; *out malloc'ed. */
int cli_parse_list(const char *cmd, const char *opt, const char *s, double **out, size_t *n);

/* --criterion of the kurtogram's band selection: "kurtosis" (Antoni's) or "envelope" (the
 * envelope spectrum's kurtosis). 0, or -1 (printed). */
int cli_parse_criterion(const char *cmd, const char *s, reb_kurtogram_criterion *out);
/* --limits LO,HI of the band selection: two numbers, 0 <= LO, HI = 0 (the Nyquist frequency) or
 * HI > LO. 0, or -1 (printed). */
int cli_parse_limits(const char *cmd, const char *s, double *lo, double *hi);

/* Progress of a long run on stderr: a bar with rate and ETA on a terminal, a plain line every 2 s
 * otherwise ("rebsim CMD: PREFIX done/total WHAT (..%), rate, ETA"), nothing when quiet.
 * kill_after (test hook, 0 = off): raise SIGKILL once done reaches it. */
typedef struct {
    const char *cmd;
    int quiet, tty;
    double t0, last;
    const char *what;   /* "examples", "samples" */
    const char *prefix; /* "" or "rank 1: " */
    size_t kill_after;
} cli_progress;

void cli_progress_init(cli_progress *p, const char *cmd, int quiet, const char *what);
/* A reb_ds_progress_fn: user is the cli_progress. */
void cli_progress_cb(void *user, size_t done, size_t total);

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

/* Print the library's last error naming the command's options (cli_set_names); a message that
 * opens with a configuration field ("envelope.hp_hz: ...", now "--hp: ...") is printed as it is,
 * any other is prefixed by what. Returns REB_EXIT_FAIL. */
int cli_pipeline_error(const char *cmd, const char *what, int code);

#endif
