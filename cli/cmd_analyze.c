/* rebsim analyze: the analysis side of the hybrid model (Sec. 3 of Jablonski 2022) on a signal file
 * or on a folder written by `rebsim generate`. This file parses the options, reads the inputs,
 * runs the library's pipeline (include/rebsim/analysis.h), writes its tables into result files
 * (results.h: HDF5 by default, MAT, NPY or CSV) and summary.json, and draws; all files are
 * committed together (nothing partial on failure).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "analyze.h"
#include "cli.h"
#include "cli_plot.h"
#include "cli_runup.h"
#include "rebsim/analysis.h"
#include "rebsim/bearing.h"
#include "rebsim/core.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"
#include "rebsim/results.h"

/* The command the messages name: "analyze", or "diagnose" when that command runs this code. */
static const char *g_cmd = "analyze";
#define CMD g_cmd

static const cli_opt opts[] = {
    {"help", 0, O_HELP}, {"output", 1, O_OUT}, {"markers", 1, O_MARKERS},
    {"marker-order", 1, O_MARKER_ORDER}, {"tacho", 1, O_TACHO}, {"tacho-threshold", 1, O_TACHO_THR},
    {"tacho-hysteresis", 1, O_TACHO_HYST}, {"tacho-ppr", 1, O_TACHO_PPR},
    {"tacho-falling", 0, O_TACHO_FALL}, {"speed", 1, O_SPEED}, {"speed-unit", 1, O_SPEED_UNIT},
    {"rpm", 1, O_RPM}, {"order", 1, O_ORDER}, {"bearing", 1, O_BEARING}, {"fault", 1, O_FAULT},
    {"fs", 1, O_FS}, {"variable", 1, O_VARIABLE}, {"channel", 1, O_CHANNEL},
    {"impacts", 1, O_IMPACTS}, {"pulse", 1, O_PULSE}, {"bands", 1, O_BANDS},
    {"mask-floor", 1, O_FLOOR}, {"hp", 1, O_HP}, {"lp", 1, O_LP}, {"band-hi", 1, O_BAND_HI},
    {"filter-order", 1, O_FORDER}, {"squared", 0, O_SQUARED}, {"window", 1, O_WINDOW},
    {"spc", 1, O_SPC}, {"interp", 1, O_INTERP}, {"map", 1, O_MAP}, {"antialias", 1, O_ANTIALIAS},
    {"harmonics", 1, O_HARMONICS}, {"tol", 1, O_TOL}, {"quiet", 0, O_QUIET}, {"brief", 0, O_BRIEF},
    {"plot", 0, O_PLOT}, {"welch", 1, O_WELCH}, {"format", 1, O_FORMAT}, {"threads", 1, O_THREADS},
    {"fft-exact", 0, O_FFT_EXACT}, {"speed-from-vibration", 0, O_VIBRATION}, {"track-order", 1, O_TRACK_ORDER},
    CLI_RUNUP_TACHOLESS_OPTS, {"band", 1, O_BAND}, {"criterion", 1, O_CRITERION}, {"levels", 1, O_LEVELS},
    {"min-bw", 1, O_MIN_BW}, {"limits", 1, O_LIMITS}, {"prewhiten", 0, O_PREWHITEN}, {NULL, 0, 0},
};

/* The pipeline's configuration fields, the read options, and the options that set them (every
 * library message names the option: cli_set_names). */
static const cli_field fields[] = {
    {"spectrum.window", "--window", 0}, {"spectrum.welch_segment", "--welch", 0}, {"mask.bands", "--bands", 0},
    {"mask.floor_db", "--mask-floor", 0}, {"envelope.hp_hz", "--hp", 0}, {"envelope.bp_hi_hz", "--band-hi", 0},
    {"envelope.lp_hz", "--lp", 0}, {"envelope.order", "--filter-order", 0}, {"envelope.lp_order", "--filter-order", 0},
    {"fault.order", "--order", 0}, {"fault.bearing", "--bearing", 0}, {"fault.harmonics", "--harmonics", 0},
    {"fault.tol_rel", "--tol", 0}, {"tacho.threshold", "--tacho-threshold", 0},
    {"tacho.hysteresis", "--tacho-hysteresis", 0}, {"tacho.pulses_per_rev", "--tacho-ppr", 0},
    {"order.samples_per_cycle", "--spc", 0}, {"order.antialias_hz", "--antialias", 0}, {"threads", "--threads", 1},
    {"fs_hz", "--fs", 0}, {"input.marker_order", "--marker-order", 0}, {"input.rpm", "--rpm", 0},
    {"input.marker_array", "--markers", 0}, {"input.tacho", "--tacho", 0}, {"input.speed_hz", "--speed", 0},
    {"reb_read_options.fs_hz", "--fs", 0}, {"reb_read_options.variable", "--variable", 0},
    {"reb_read_options.channel", "--channel", 0}, {"band.levels", "--levels", 0}, {"band.min_bw_hz", "--min-bw", 0},
    {"band.f_lo_hz", "--limits", 0}, {"band.f_hi_hz", "--limits", 0}, {"band.select", "--band", 0},
    {"band", "--band auto", 0}, {"diagnose.bearing", "the bearing geometry", 0},
};


/* Option values in the order of the enums they parse into (reb_window, reb_order_interp,
 * reb_angle_map; --speed-unit: args.speed_rpm). */
static const char *const windows[] = {"none", "hann", "flattop"};
static const char *const interps[] = {"linear", "cspline", "steffen"};
static const char *const maps[] = {"linear", "cubic"};
static const char *const units[] = {"hz", "rpm"};

static void help(void);

/* The defaults of every option are the library's (reb_pipeline_config_default), so the command,
 * its --help and the library cannot disagree. */
void analyze_defaults(args *a, const char *cmd, int diagnose, const cli_opt *table, void (*help_fn)(void))
{
    memset(a, 0, sizeof *a);
    a->cmd = cmd;
    a->diagnose = diagnose;
    a->opts = table;
    a->help = help_fn;
    a->rpm = a->order = a->marker_order = a->track_order = NAN;
    a->cfg = reb_pipeline_config_default(1.0);
    cli_tacholess_init(&a->tl);
    a->format = REB_RESULTS_H5;
    g_cmd = cmd;
}

static void help(void)
{
    args d;
    analyze_defaults(&d, "analyze", 0, opts, help);
    const reb_pipeline_config *c = &d.cfg;
    printf(
        "usage: rebsim analyze SIGNAL [--markers F | --tacho F | --speed F | --rpm R]\n"
        "                      [--order X | --bearing NAME --fault KIND] [--fs HZ] [--variable NAME] -o DIR\n\n"
        "Analysis of Sec. 3 of Jablonski 2022. SIGNAL is a signal file (wav/flac/..., .f32/.f64, .csv/.txt,\n"
        ".mat, .npy) or a folder written by 'rebsim generate': then signal, marker, speed, impacts.csv, the\n"
        "order and the base pulse are taken from its meta.json (options given explicitly win).\n\n"
        "input:\n"
        "  --fs HZ                 sample rate in Hz (needed for .f32/.f64, text without time, .mat)\n"
        "  --variable NAME         .mat variable or text column of the signal [the only one]\n"
        "  --channel N             audio channel / text column / .npy row / .mat column, 0-based [0; required\n"
        "                          when the file holds several]\n"
        "speed information (at most one of --markers/--tacho/--speed/--rpm, plus the folder's):\n"
        "  --markers F             pre-generated markers: an array file (1.0 at each pulse start, same\n"
        "                          rate and length as SIGNAL) or a CSV with a column t_s (times in s)\n"
        "  --marker-order X        marker cycles per shaft revolution of --markers [the fault order]\n"
        "  --tacho F               tacho pulse train (same rate and length as SIGNAL)\n"
        "  --tacho-threshold V     trigger level in the tacho's unit [(min + max) / 2]\n"
        "  --tacho-hysteresis V    re-arm distance below the threshold [(max - min) / 10]\n"
        "  --tacho-ppr N           tacho pulses per revolution [%u]\n"
        "  --tacho-falling         trigger on the falling slope [rising]\n"
        "  --speed F               shaft speed array (same rate and length): markers are reconstructed\n"
        "                          (Formula 3: shaft, Formula 4: bearing rate) and compared with it\n"
        "  --speed-unit hz|rpm     unit of --speed [hz]\n"
        "  --rpm R                 constant shaft speed in rev/min [.mat with --variable X<n>_...: X<n>RPM]\n"
        "  --impacts F             CSV with a column t_s of true impact times (timing errors) [folder's]\n"
        "  --speed-from-vibration  also the speed estimated from the signal itself, no tacho (marker sets\n"
        "                          vibration_shaft, vibration_bearing; options below; needs --rpm-range).\n"
        "                          A folder's speed.wav and marker.wav are then the ground truth only (the\n"
        "                          errors), not marker sets, unless given with --speed or --markers\n"
        "  --track-order X         order of the tracked component [the fault order]\n"
        "  Without any of them only the spectrum, the mask and the envelope are made (said on stderr);\n"
        "  a fault order then needs one of them.\n"
        "fault:\n"
        "  --order X               characteristic order, events per shaft revolution [folder's]\n"
        "  --bearing NAME          catalogue bearing (see 'rebsim bearing --list'), with --fault\n"
        "  --fault KIND            outer | inner | ball | ball2 | cage\n"
        "  --harmonics N           fault harmonics reported, 1..1000 [%u]\n"
        "  --tol REL               line search half-width, relative to the line, 0 <= REL < 0.5 [%g]\n"
        "envelope (Sec. 3.1.2; zero-phase Butterworth, each filter run forward and backward): the\n"
        "envelope is |x + j H{x}| of the filtered signal (Hilbert transform by FFT), low-passed, its mean\n"
        "removed; the envelope spectrum uses the spectrum's scaling (a component m cos 2 pi f t reads m):\n"
        "  --hp HZ                 high-pass cut-off in Hz, 0 = none [%g]\n"
        "  --band-hi HZ            upper band edge in Hz (band-pass), 0 = none [%g]\n"
        "  --lp HZ                 envelope low-pass cut-off in Hz, 0 = none [%g]\n"
        "  --filter-order N        Butterworth order per pass, 1..16 [%d]\n"
        "  --squared               squared envelope instead of |analytic signal|\n"
        "  --window none|hann|flattop  window of every spectrum, amplitude-corrected [%s]\n"
        "  --welch N               also the averaged (Welch) amplitude spectrum of the signal: N-sample\n"
        "                          segments (2^a 3^b 5^c 7^d), 50 %% overlap, Hann window (or --window's),\n"
        "                          table spectrum_welch; a sine on a bin reads its amplitude [off]\n",
        c->tacho.pulses_per_rev, c->fault.lines.harmonics, c->fault.lines.tol_rel, c->envelope.hp_hz,
        c->envelope.bp_hi_hz, c->envelope.lp_hz, c->envelope.order, windows[c->spectrum.window]);
    printf("band selection and pre-whitening (docs/diagnose.md):\n"
           "  --band fixed|auto       fixed: --hp .. --band-hi [fixed]; auto: the band the fast kurtogram (the\n"
           "                          1/3-binary tree of Antoni 2007) chooses on the record; the envelope and the\n"
           "                          order tracking demodulate it (summary.json: band; table kurtogram)\n"
           "  --criterion C           --band auto's: envelope = the kurtosis of each band's squared-envelope\n"
           "                          spectrum up to --lp [default: finds resonances that ring longer than the\n"
           "                          time between impacts]; kurtosis = Antoni's, of the complex envelope\n"
           "  --levels N              kurtogram levels, 1..16 [7, or the most the record allows]\n"
           "  --min-bw HZ             --band auto among bands at least this wide [2 x --lp]\n"
           "  --limits LO,HI          ... with edges in LO..HI Hz [--lp,fs/2.56]; HI 0 = the Nyquist frequency\n"
           "  --prewhiten             cepstral pre-whitening (Randall & Sawalhi 2011: x -> IFFT(X / |X|)) of the\n"
           "                          record before the band selection, the envelope and the order tracking (the\n"
           "                          spectrum and the mask stay the record's)\n");
    printf(
        "spectral mask (Sec. 3.1.1):\n"
        "  --pulse F               base pulse at the signal's rate [the folder's: built-in, or the file\n"
        "                          generate --pulse used, checked by its SHA-256]\n"
        "  --bands LO,HI[,LO,HI..] resonance bands in Hz compared, 0 <= LO < HI <= fs/2 [found: within\n"
        "                          --mask-floor of the max]\n"
        "  --mask-floor DB         level below the mask maximum that ends a found band, dB [%g]\n"
        "order tracking (Sec. 3.2.4-3.2.5):\n"
        "  --spc N                 angle samples per marker cycle, 2^a 3^b 5^c 7^d [auto: the smallest such\n"
        "                          number >= the longest cycle's sample count]\n"
        "  --interp linear|cspline|steffen  signal interpolation [%s]\n"
        "  --map linear|cubic      time-angle map between markers [%s%s]\n"
        "  --antialias HZ          low-pass before resampling in Hz, 0 = none [%g]\n"
        "  --fft-exact             keep every sample and marker cycle [off: the time record is cut to its\n"
        "                          largest even 2^a 3^b 5^c 7^d length, an angle record to the largest such\n"
        "                          number of whole cycles, so that every transform is fast; summary.json\n"
        "                          states samples_used, cycles_used and the lengths planned]\n"
        "output:\n"
        "  -o, --output DIR        output folder (created; files replaced) - required\n"
        "  --format h5|mat|npy|csv result files [h5]: h5 = results.h5 (HDF5: a group per table, a dataset\n"
        "                          per column with its unit, the axis, the summary numbers as attributes);\n"
        "                          mat = results.mat (MATLAB v5, a struct per table, scipy.io.loadmat);\n"
        "                          npy = one .npy per column and results_index.json; csv = one .csv per\n"
        "                          table (spectrum.csv, ..., order_spectrum_shaft.csv)\n"
        "  --brief                 leave out the long time/angle-domain tables (envelope, order_signal)\n"
        "  --threads N             threads, 0 = every core [0]; the results do not depend on it\n"
        "  --quiet                 print nothing on success\n"
        "  --plot                  also draw the results as PNG and SVG into DIR (see below)\n"
        "  -h, --help              this text\n\n"
        "Tables (CSV file names in brackets): spectrum, spectrum_welch (with --welch), mask (with a pulse),\n"
        "envelope, envelope_spectrum, tacholess/speed and tacholess/ridge (with --speed-from-vibration),\n"
        "and per marker set S (pregenerated, tacho, shaft, bearing, vibration_shaft, vibration_bearing) in the\n"
        "group marker_sets/S: markers [markers_S], speed [speed_S], order_signal [order_signal_S],\n"
        "order_spectrum [order_spectrum_S]; plus summary.json (peaks, lines, prominence, sharpness -\n"
        "defined in its field sharpness_definition - errors, the lengths planned, notes).\n",
        c->mask.floor_db, interps[c->order.interp], maps[c->order.map], c->order.map == REB_MAP_LINEAR ? ", the paper's" : "",
        c->order.antialias_hz);
    cli_tacholess_help();
    printf(
        "With --plot, also (each .png and .svg, 1200 px wide; footer: SYNTHETIC when the folder's pulse\n"
        "is the built-in one): plot_spectrum (spectrum in dB, with the mask when computed),\n"
        "plot_envelope (envelope and envelope spectrum, fault frequency and --harmonics marked), and\n"
        "with marker sets plot_marker_speed (speed from each set, against the true speed when known)\n"
        "and plot_order_spectra (envelope order spectrum per set, fault order and harmonics marked).\n"
        "--plot keeps the tables in memory until the figures are drawn.\n");
}

/* ---- small helpers ---- */

static int is_dir(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

static int read_same(const char *path, const char *what, size_t n, double fs_hz, reb_signal *out)
{
    reb_read_options o = reb_read_options_default();
    o.fs_hz = fs_hz;
    int rc = cli_signal_read(out, path, &o, NULL);
    if (rc != REB_OK) return cli_lib_error(CMD, what, rc), -1;
    if (out->n != n) {
        cli_error(CMD, "%s %s has %zu samples, the signal %zu (they must have the same length)", what, path, out->n, n);
        return -1;
    }
    return 0;
}

static int parse_choice(const char *opt, const char *v, const char *const *names, int n, int *out)
{
    for (int i = 0; i < n; i++)
        if (strcmp(v, names[i]) == 0) {
            *out = i;
            return 0;
        }
    cli_error(CMD, "--%s: unknown value '%s'", opt, v);
    return -1;
}

/* ---- the generate folder ---- */

static int load_folder(args *a)
{
    cli_folder f;
    if (cli_folder_load(CMD, a->input, &f) != 0) return -1;
    memcpy(a->sig_path, f.signal, sizeof a->sig_path);
    memcpy(a->mk_path, f.marker, sizeof a->mk_path);
    memcpy(a->sp_path, f.speed, sizeof a->sp_path);
    memcpy(a->imp_path, f.impacts, sizeof a->imp_path);
    if (isnan(a->order) && !a->bearing) a->order = f.order;
    /* diagnose: --bearing names the classes to test, not the fault; the folder's pre-generated
     * markers still mark its impacts, one cycle per fault period */
    if (a->diagnose && isnan(a->marker_order)) a->marker_order = f.order;
    a->builtin_pulse = f.builtin_pulse;
    if (f.file_pulse) {
        memcpy(a->fp_path, f.pulse_path, sizeof a->fp_path);
        memcpy(a->fp_sha, f.pulse_sha, sizeof a->fp_sha);
        memcpy(a->fp_variable, f.pulse_variable, sizeof a->fp_variable);
        a->fp_fs = f.pulse_fs;
        a->fp_start = f.pulse_start;
        a->fp_length = f.pulse_length;
        a->fp_dc = f.pulse_dc;
        a->folder_pulse = 1;
    }
    memcpy(a->folder_bearing, f.bearing, sizeof a->folder_bearing);
    memcpy(a->folder_geom, f.geometry, sizeof a->folder_geom);
    a->from_folder = 1;
    return 0;
}

/* The built-in pulse (sums of damped modes over its 0.5 s: some 5 ms on the cores) made on its own
 * thread while the output files are created; taken with pulse_wait before the analysis. */
typedef struct {
    double fs;
    reb_signal out;
    int rc;
    char msg[512];
    pthread_t thread;
    int started;
} pulse_job;

static void *pulse_main(void *arg)
{
    pulse_job *j = arg;
    j->rc = reb_pulse_builtin(j->fs, &j->out.x, &j->out.n);
    j->out.fs_hz = j->fs;
    if (j->rc != REB_OK) snprintf(j->msg, sizeof j->msg, "%s", reb_last_error());
    return NULL;
}

/* The pulse of job into *pulse (once): 0, or -1 with the message printed. Joins the thread. */
static int pulse_wait(pulse_job *j, reb_signal *pulse)
{
    if (!j->started) return 0;
    pthread_join(j->thread, NULL);
    j->started = 0;
    if (j->rc != REB_OK) {
        cli_error(CMD, "built-in pulse: %s", j->msg[0] ? j->msg : reb_strerror(j->rc));
        return -1;
    }
    *pulse = j->out;
    memset(&j->out, 0, sizeof j->out);
    return 0;
}

/* A failed run's job: joined and freed, its failure not reported (another one was). */
static void pulse_discard(pulse_job *j)
{
    if (j->started) pthread_join(j->thread, NULL);
    j->started = 0;
    reb_signal_free(&j->out);
}

/* The base pulse of the mask: --pulse, else the folder's built-in or recorded one. Returns 0 (pulse
 * may be empty: no mask), -1 on error (printed). The built-in pulse is made by async's thread when
 * it starts (pulse_wait then gives it, or its error). */
static int load_pulse(const args *a, double fs, reb_signal *pulse, pulse_job *async)
{
    if (a->pulse) {
        reb_read_options po = reb_read_options_default();
        po.fs_hz = a->fs_hz > 0.0 ? a->fs_hz : 0.0;
        int rc = reb_signal_read(pulse, a->pulse, &po);
        if (rc != REB_OK) return cli_lib_error(CMD, "--pulse", rc), -1;
        if (fabs(pulse->fs_hz - fs) > 1e-6 * fs) {
            cli_error(CMD, "--pulse %s is at %g Hz, the signal at %g Hz", a->pulse, pulse->fs_hz, fs);
            return -1;
        }
        return 0;
    }
    if (a->builtin_pulse) {
        async->fs = fs; /* on its own thread when one starts, else here */
        if ((async->started = cli_thread_start(&async->thread, pulse_main, async))) return 0;
        int rc = reb_pulse_builtin(fs, &pulse->x, &pulse->n);
        if (rc != REB_OK) return cli_lib_error(CMD, "built-in pulse", rc), -1;
        pulse->fs_hz = fs;
        return 0;
    }
    if (!a->folder_pulse) return 0;
    /* the recorded pulse: refused for the mask when it is gone or changed (the signal was made
     * from other samples), with a warning; the rest of the analysis goes on */
    char sha[65];
    if (reb_file_sha256(a->fp_path, sha, NULL) != REB_OK) {
        fprintf(stderr, "rebsim %s: warning: the folder's base pulse %s cannot be read (%s): no spectral mask; give "
                        "--pulse FILE\n", CMD, a->fp_path, reb_last_error());
        return 0;
    }
    if (a->fp_sha[0] && strcmp(sha, a->fp_sha) != 0) {
        fprintf(stderr, "rebsim %s: warning: the folder's base pulse %s has changed since generate (SHA-256 %.12s..., "
                        "recorded %.12s...): no spectral mask; give --pulse FILE to use a pulse anyway\n",
                CMD, a->fp_path, sha, a->fp_sha);
        return 0;
    }
    reb_read_options po = reb_read_options_default();
    po.fs_hz = a->fp_fs > 0.0 ? a->fp_fs : 0.0;
    po.variable = a->fp_variable[0] ? a->fp_variable : NULL;
    po.start_s = a->fp_start > 0.0 ? a->fp_start : 0.0;
    po.length_s = a->fp_length > 0.0 ? a->fp_length : 0.0;
    po.remove_dc = a->fp_dc;
    po.resample_to_hz = fs;
    int rc = reb_signal_read(pulse, a->fp_path, &po);
    if (rc != REB_OK) return cli_lib_error(CMD, "the folder's base pulse", rc), -1;
    return 0;
}

/* ---- argument parsing ---- */

int analyze_parse(int argc, char **argv, args *a)
{
    cli_parser p;
    int id, k;
    reb_pipeline_config *c = &a->cfg;
    const cli_opt *opts_ = a->opts;
    cli_parser_init(&p, argc, argv);
    while ((id = cli_next_opt(&p, CMD, opts_)) != 0) {
        if (id < 0) return -1;
        const char *v = p.value;
        double d = 0.0;
        size_t z = 0;
        int r = cli_tacholess_option(&a->tl, CMD, id, v);
        if (r < 0) return -1;
        if (r > 0) continue;
        switch (id) {
        case O_HELP: a->help(); return 1;
        case O_VIBRATION: a->vibration = 1; break;
        case O_TRACK_ORDER:
            if (cli_parse_double(CMD, "track-order", v, &a->track_order)) return -1;
            if (!(a->track_order > 0.0)) return cli_error(CMD, "--track-order: %g must be > 0", a->track_order), -1;
            break;
        case O_OUT: a->outdir = v; break;
        case O_MARKERS: a->markers = v; break;
        case O_TACHO: a->tacho = v; break;
        case O_SPEED: a->speed = v; break;
        case O_IMPACTS: a->impacts = v; break;
        case O_PULSE: a->pulse = v; break;
        case O_VARIABLE: a->variable = v; break;
        case O_BEARING: a->bearing = v; break;
        case O_FAULT: a->fault = v; break;
        case O_TACHO_FALL: c->tacho.falling = 1; break;
        case O_SQUARED: c->envelope.kind = REB_ENVELOPE_SQUARED; break;
        case O_QUIET: a->quiet = 1; break;
        case O_BRIEF: a->brief = 1; break;
        case O_PLOT: a->plot = 1; break;
        case O_FFT_EXACT: c->fft_exact = 1; break;
        case O_PREWHITEN: c->prewhiten = 1; break;
        case O_BAND:
            if (strcmp(v, "auto") == 0) c->band.select = REB_PIPELINE_BAND_KURTOGRAM;
            else if (strcmp(v, "fixed") == 0) c->band.select = REB_PIPELINE_BAND_FIXED;
            else {
                cli_error(CMD, "--band: '%s' is neither fixed nor auto (the kurtogram's)", v);
                return -1;
            }
            a->band_given = 1;
            break;
        case O_CRITERION:
            if (cli_parse_criterion(CMD, v, &c->band.criterion) != 0) return -1;
            break;
        case O_LIMITS:
            if (cli_parse_limits(CMD, v, &c->band.f_lo_hz, &c->band.f_hi_hz) != 0) return -1;
            break;
        case O_FORMAT:
            if (reb_results_format_parse(v, &a->format) != REB_OK) {
                cli_error(CMD, "--format: %s", reb_last_error());
                return -1;
            }
            break;
        case O_BANDS:
            free(a->bands);
            a->bands = NULL;
            if (cli_parse_list(CMD, "bands", v, &a->bands, &a->n_bands) != 0) return -1;
            if (a->n_bands % 2) {
                cli_error(CMD, "--bands: give LO,HI pairs (got %zu values)", a->n_bands);
                return -1;
            }
            if (a->n_bands / 2 > REB_PIPELINE_MAX_BANDS) {
                cli_error(CMD, "--bands: at most %d bands", REB_PIPELINE_MAX_BANDS);
                return -1;
            }
            c->mask.n_bands = a->n_bands / 2;
            for (size_t b = 0; b < c->mask.n_bands; b++) {
                c->mask.bands[b].lo_hz = a->bands[2 * b];
                c->mask.bands[b].hi_hz = a->bands[2 * b + 1];
            }
            break;
        case O_WINDOW:
            if (parse_choice("window", v, windows, 3, &k) != 0) return -1;
            c->spectrum.window = (reb_window)k;
            break;
        case O_INTERP:
            if (parse_choice("interp", v, interps, 3, &k) != 0) return -1;
            c->order.interp = (reb_order_interp)k;
            break;
        case O_MAP:
            if (parse_choice("map", v, maps, 2, &k) != 0) return -1;
            c->order.map = (reb_angle_map)k;
            break;
        case O_SPEED_UNIT:
            if (parse_choice("speed-unit", v, units, 2, &k) != 0) return -1;
            a->speed_rpm = k;
            break;
        case O_TACHO_PPR:
        case O_SPC:
        case O_CHANNEL:
        case O_HARMONICS:
        case O_WELCH:
        case O_LEVELS:
        case O_COMB_HARMONICS:
        case O_SIDEBANDS:
        case O_THREADS: {
            const cli_opt *o = opts_;
            while (o->name && o->id != id) o++;
            if (cli_parse_size(CMD, o->name, v, &z) != 0) return -1;
            /* range checks are the library's (messages name the option); keep the value intact */
            unsigned u = z > 0xFFFFFFFFu ? 0xFFFFFFFFu : (unsigned)z;
            if (id == O_TACHO_PPR) c->tacho.pulses_per_rev = u;
            else if (id == O_SPC) c->order.samples_per_cycle = z;
            else if (id == O_HARMONICS) c->fault.lines.harmonics = u;
            else if (id == O_WELCH) c->spectrum.welch_segment = z;
            else if (id == O_THREADS) c->threads = u;
            else if (id == O_LEVELS) c->band.levels = u;
            else if (id == O_COMB_HARMONICS) c->diagnose.cfg.harmonics = u;
            else if (id == O_SIDEBANDS) c->diagnose.cfg.sidebands = u;
            else {
                a->channel = z;
                a->channel_given = 1;
            }
            break;
        }
        default: {
            const cli_opt *o = opts_;
            while (o->name && o->id != id) o++;
            if (cli_parse_double(CMD, o->name, v, &d) != 0) return -1;
            switch (id) {
            case O_MARKER_ORDER: a->marker_order = d; break;
            case O_TACHO_THR: c->tacho.threshold = d; break;
            case O_TACHO_HYST: c->tacho.hysteresis = d; break;
            case O_RPM: a->rpm = d; break;
            case O_ORDER: a->order = d; break;
            case O_FS:
                if (!(d > 0.0)) {
                    cli_error(CMD, "--fs must be > 0 Hz (got %g)", d);
                    return -1;
                }
                a->fs_hz = d;
                break;
            case O_FLOOR: c->mask.floor_db = d; break;
            case O_HP: c->envelope.hp_hz = d; break;
            case O_LP: c->envelope.lp_hz = d; break;
            case O_BAND_HI: c->envelope.bp_hi_hz = d; break;
            case O_ANTIALIAS: c->order.antialias_hz = d; break;
            case O_TOL: c->fault.lines.tol_rel = d; break;
            case O_MIN_BW: c->band.min_bw_hz = d; break;
            case O_ELEMENTS: a->geom_n = d; break;
            case O_ELEM_D: a->geom_d = d; break;
            case O_PITCH_D: a->geom_D = d; break;
            case O_ANGLE: a->geom_angle_deg = d; break;
            case O_ALPHA: c->diagnose.cfg.alpha = d; break;
            case O_SLIP: c->diagnose.cfg.tol_rel = d; break;
            case O_FORDER:
                if (d != floor(d) || d < 1 || d > 16) {
                    cli_error(CMD, "--filter-order: %g is not an integer in 1..16", d);
                    return -1;
                }
                c->envelope.order = c->envelope.lp_order = (int)d;
                break;
            default: break;
            }
        }
        }
    }
    if (p.n_positional != 1) {
        cli_error(CMD, "one SIGNAL (file or generate folder) expected, got %d (see 'rebsim %s --help')",
                  p.n_positional, CMD);
        return -1;
    }
    a->input = p.positional[0];
    if (!a->outdir) {
        cli_error(CMD, "-o DIR is required");
        return -1;
    }
    int sources = (a->markers != NULL) + (a->tacho != NULL) + (a->speed != NULL) + !isnan(a->rpm);
    if (sources > 1) {
        cli_error(CMD, "give at most one of --markers, --tacho, --speed, --rpm");
        return -1;
    }
    if (!isnan(a->rpm) && !(a->rpm > 0.0)) {
        cli_error(CMD, "--rpm must be > 0 (got %g)", a->rpm);
        return -1;
    }
    if (!isnan(a->order) && (a->bearing || a->fault)) {
        cli_error(CMD, "give either --order or --bearing/--fault, not both");
        return -1;
    }
    if (!a->diagnose && (a->bearing != NULL) != (a->fault != NULL)) {
        cli_error(CMD, "--bearing and --fault go together");
        return -1;
    }
    if (a->diagnose && diagnose_check_args(a) != 0) return -1;
    if (!isnan(a->order) && !(a->order > 0.0)) {
        cli_error(CMD, "--order must be > 0 (got %g)", a->order);
        return -1;
    }
    return 0;
}

/* ---- the analysis ---- */

/* Input arrays the pipeline no longer needs (speed, tacho, marker array) are freed at once; the
 * true speed is kept for the figures. */
typedef struct {
    reb_signal *owned[3];
    const double *keep;
} releaser;

static void release(void *ctx, const double *array)
{
    releaser *r = ctx;
    if (array == r->keep) return;
    for (int i = 0; i < 3; i++)
        if (r->owned[i] && r->owned[i]->x == array) reb_signal_free(r->owned[i]);
}

static void progress(void *ctx, double fraction, const char *stage)
{
    (void)ctx;
    fprintf(stderr, "rebsim %s: %3.0f %% (%s)\n", CMD, 100.0 * fraction, stage);
}

/* Figures from the retained tables (Figs. 14, 15, 19, 21 of the paper, for any record). */
static int draw(const args *a, reb_outset *set, const reb_pipeline *p, const char *sig_path, const double *true_hz,
                size_t n, double fs)
{
    const reb_pipeline_report *R = reb_pipeline_report_get(p);
    const reb_results_table *sp = reb_pipeline_table_find(p, NULL, "spectrum");
    const reb_results_table *mk = reb_pipeline_table_find(p, NULL, "mask");
    const reb_results_table *ev = reb_pipeline_table_find(p, NULL, "envelope");
    const reb_results_table *es = reb_pipeline_table_find(p, NULL, "envelope_spectrum");
    int prc = 0;
    cli_plot cp;
    if (a->diagnose) {
        if (cli_plot_open(&cp, CMD, set, &prc) != 0) return -1;
        char dsafe[300], dtail[400];
        cli_plot_text(dsafe, sizeof dsafe, sig_path);
        snprintf(dtail, sizeof dtail, "rebsim diagnose %.300s", dsafe);
        cli_plot_set_footer(&cp, a->builtin_pulse && !a->pulse, "file", NULL, dtail);
        diagnose_draw(a, &cp, p);
        cli_plot_close(&cp);
        return prc ? -1 : 0;
    }
    if (!sp || !ev || !es || cli_plot_open(&cp, CMD, set, &prc) != 0) return -1;
    char safe[300], tail[400], yl_db[64], yl_amp[64], yl_env[64], lab[160];
    cli_plot_text(safe, sizeof safe, sig_path);
    snprintf(tail, sizeof tail, "rebsim analyze %.300s", safe);
    cli_plot_set_footer(&cp, a->builtin_pulse && !a->pulse, "file", a->pulse ? a->pulse : a->folder_pulse ? a->fp_path : NULL,
                        tail);
    const char *u = a->builtin_pulse && !a->pulse ? "g" : "unit of the signal";
    snprintf(yl_db, sizeof yl_db, "Amplitude [dB re 1 %s]", u);
    snprintf(yl_amp, sizeof yl_amp, "Amplitude [%s]", u);
    snprintf(yl_env, sizeof yl_env, "Envelope [%s]", u);
    const char *fname = cli_fault_line_name(a->fault, "fault");
    const size_t H = a->cfg.fault.lines.harmonics;
    reb_figure *f = cli_plot_figure(&cp, 1, 650, mk ? "Amplitude spectrum and the single-pulse mask" : "Amplitude spectrum");
    if (f) {
        reb_panel *pn = reb_figure_panel(f, 0);
        snprintf(lab, sizeof lab, "signal (%.3g Hz bins)", sp->axis_step);
        cli_panel_spectrum(&cp, pn, sp->columns[0].x, sp->n, sp->axis_step, lab,
                           mk ? "with the mask of one pulse of the mean period" : "no mask (no pulse given)", yl_db,
                           REB_STYLE_LINE);
        if (mk) {
            snprintf(lab, sizeof lab, "mask: pulse trimmed to the mean period (%.1f Hz bins)", mk->axis_step);
            reb_series_opts o = cli_plot_opts(lab, 3, REB_STYLE_LINE_MARKERS);
            o.marker_scale = 0.7;
            cli_plot_ck(&cp, reb_panel_add_series_uniform(pn, 0.0, mk->axis_step, mk->columns[0].x, mk->n, &o), "series");
            o = cli_plot_opts("signal binned to the mask's bins", 1, REB_STYLE_LINE);
            o.dashed = 1;
            cli_plot_ck(&cp, reb_panel_add_series_uniform(pn, 0.0, mk->axis_step, mk->columns[1].x, mk->n, &o), "series");
        }
    }
    cli_plot_save(&cp, f, "plot_spectrum");
    const double lp = a->cfg.envelope.lp_hz, fault_hz = R->fault_hz;
    double xmax = lp > 0.0 ? lp : 0.5 * fs;
    if (isfinite(fault_hz) && fault_hz > 0.0) xmax = ((double)H + 1.5) * fault_hz;
    if (xmax > 0.5 * fs) xmax = 0.5 * fs;
    char env_title[160];
    snprintf(env_title, sizeof env_title, "%s (high-pass %g Hz%s, low-pass %g Hz, mean removed)",
             R->envelope.squared ? "squared envelope" : "envelope", R->envelope.hp_hz,
             R->envelope.bp_hi_hz > 0.0 ? ", band-pass" : "", lp);
    f = cli_fig_envelope(&cp, "Envelope and envelope spectrum", env_title, ev->columns[0].x, ev->n, fs, es->columns[0].x,
                         es->n, es->axis_step, fault_hz, H, fname, xmax, yl_env, yl_amp);
    cli_plot_save(&cp, f, "plot_envelope");
    if (R->n_sets) {
        reb_figure *fs_ = cli_plot_figure(&cp, 1, 650, "Shaft speed from the marker sets");
        reb_figure *fo = cli_plot_figure(&cp, R->n_sets, 200 + 300 * R->n_sets, "Envelope order spectra of the marker sets");
        if (fs_) cli_panel_marker_speed(&cp, reb_figure_panel(fs_, 0), true_hz, n, fs);
        for (size_t k = 0; k < R->n_sets; k++) {
            const reb_pipeline_set *S = &R->sets[k];
            char group[64];
            snprintf(group, sizeof group, "marker_sets/%s", S->label);
            const reb_results_table *ts = reb_pipeline_table_find(p, group, "speed");
            const reb_results_table *to = reb_pipeline_table_find(p, group, "order_spectrum");
            if (S->has_speed_error)
                snprintf(lab, sizeof lab, "%s markers (%zu, RMS error %.3f Hz)", S->label, S->markers, S->speed_rms_error_hz);
            else
                snprintf(lab, sizeof lab, "%s markers (%zu, order %.4g)", S->label, S->markers, S->marker_order);
            if (fs_ && ts) cli_series_marker_speed(&cp, reb_figure_panel(fs_, 0), ts->axis, ts->columns[0].x, ts->n, lab, k);
            if (!fo || !to) continue;
            double xo = isnan(R->fault_order) ? 25.0 : ((double)H + 1.5) * R->fault_order;
            if (xo > (double)(to->n - 1) * to->axis_step) xo = (double)(to->n - 1) * to->axis_step;
            snprintf(lab, sizeof lab, "%s markers (marker order %.4g): %zu samples per cycle, %.3g order bins", S->label,
                     S->marker_order, S->samples_per_cycle, to->axis_step);
            cli_panel_order_spectrum(&cp, reb_figure_panel(fo, k), to->columns[0].x, to->n, to->axis_step, R->fault_order,
                                     H, fname, xo, lab, (int)k, yl_amp);
        }
        cli_plot_save(&cp, fs_, "plot_marker_speed");
        cli_plot_save(&cp, fo, "plot_order_spectra");
    }
    cli_plot_close(&cp);
    return prc ? -1 : 0;
}

int analyze_run(args *a)
{
    int status = REB_EXIT_FAIL, rc;
    reb_signal sig = {0}, speed = {0}, mkarr = {0}, tacho = {0}, pulse = {0}, aux = {0};
    double *mtimes = NULL, *imp = NULL;
    size_t n_mtimes = 0, n_imp = 0;
    reb_outset *set = NULL;
    reb_results *res = NULL;
    reb_pipeline *pl = NULL;
    char *summary = NULL, *input_json = NULL, *line = NULL;
    json_t *jin = json_object();
    cli_prefetch pf;
    cli_prefetch_init(&pf);
    pulse_job pj; /* the built-in pulse on its own thread */
    memset(&pj, 0, sizeof pj);
    /* every library message names the option (cli_set_names; reset before returning) */
    const cli_names names = {fields, sizeof fields / sizeof fields[0], 0, {a->input, a->outdir, a->pulse, a->speed}};
    cli_set_names(&names);

    if (is_dir(a->input) && load_folder(a) != 0) goto done;
    const char *sig_path = a->from_folder ? a->sig_path : a->input;
    reb_read_options ro = reb_read_options_default();
    ro.fs_hz = a->fs_hz;
    ro.variable = a->variable;
    ro.channel = a->channel;
    /* The files read below: a speed file (also the truth; a folder's when no --rpm: the rpm of a
     * CWRU-style .mat file below is looked for only outside a folder), pre-generated or tacho
     * markers (with --speed-from-vibration a folder's speed.wav is the truth only and its
     * marker.wav not used), the true impact times. They are independent: read ahead on two threads,
     * then taken in this order with the checks and messages of reading them one after the other. */
    const char *speed_path = a->speed ? a->speed : (a->from_folder && isnan(a->rpm) ? a->sp_path : NULL);
    const char *mk_path = a->markers ? a->markers : (a->from_folder && !a->tacho && !a->vibration ? a->mk_path : NULL);
    const char *imp_path = a->impacts ? a->impacts : (a->from_folder ? a->imp_path : NULL);
    cli_prefetch_signal(&pf, sig_path, &ro);
    cli_prefetch_signal(&pf, speed_path, NULL);
    if (mk_path) cli_prefetch_times(&pf, mk_path, 1);
    else cli_prefetch_signal(&pf, a->tacho, NULL);
    cli_prefetch_times(&pf, imp_path, 0);
    cli_prefetch_run(&pf);
    if (cli_read_signal(CMD, "signal", sig_path, &ro, a->channel_given || a->from_folder, &sig) != 0) goto done;
    const size_t n = sig.n;
    const double fs = sig.fs_hz;
    if (n < 4) {
        cli_error(CMD, "signal %s has %zu samples (need >= 4)", sig_path, n);
        goto done;
    }
    reb_pipeline_config *c = &a->cfg;
    c->fs_hz = fs;
    c->fault.order = a->order;
    if (a->diagnose && diagnose_prepare(a) != 0) goto done;
    if (a->bearing && !a->diagnose) {
        const reb_bearing_entry *e = NULL;
        if ((rc = reb_bearing_lookup(a->bearing, &e)) != REB_OK || (rc = reb_fault_kind_parse(a->fault, &c->fault.kind)) != REB_OK) {
            cli_lib_error(CMD, "bearing", rc);
            goto done;
        }
        c->fault.has_bearing = 1;
        c->fault.bearing = e->geometry;
    }

    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = sig.x;
    in.n = n;
    in.unit = a->builtin_pulse && !a->pulse ? "g" : "";
    json_object_set_new(jin, "signal", json_string(sig_path));

    /* A CWRU-style .mat file stores the rpm next to the signal (X130_DE_time, X130RPM): use it when
     * no speed source is given. */
    double rpm = a->rpm;
    char rpm_var[64] = "";
    if (isnan(rpm) && !a->speed && !a->markers && !a->tacho && !a->from_folder && a->variable &&
        reb_file_kind_from_path(sig_path) == REB_FILE_MAT && a->variable[0] == 'X') {
        size_t d = 1;
        while (a->variable[d] >= '0' && a->variable[d] <= '9') d++;
        if (d > 1 && a->variable[d] == '_' && d < 32) {
            snprintf(rpm_var, sizeof rpm_var, "%.*sRPM", (int)d, a->variable);
            reb_read_options rr = reb_read_options_default();
            rr.fs_hz = 1.0;
            rr.variable = rpm_var;
            if (reb_signal_read(&aux, sig_path, &rr) == REB_OK && aux.n == 1 && aux.x[0] > 0.0) rpm = aux.x[0];
            else rpm_var[0] = '\0';
            reb_signal_free(&aux);
            reb_clear_error();
        }
    }
    in.rpm = rpm;
    if (!isnan(rpm)) json_object_set_new(jin, "rpm_source", json_string(rpm_var[0] ? rpm_var : "--rpm"));

    /* Speed information (speed_path, mk_path above) */
    if (speed_path) {
        if (read_same(speed_path, "speed", n, fs, &speed) != 0) goto done;
        if (a->speed_rpm)
            for (size_t i = 0; i < n; i++) speed.x[i] /= 60.0;
        in.true_speed_hz = speed.x;
        if (a->speed || !a->vibration) in.speed_hz = speed.x;
    }
    reb_tacholess_config tlc;
    if (a->vibration) {
        double q = a->track_order;
        if (isnan(q)) q = a->order;
        if (isnan(q) && a->bearing) {
            const reb_bearing_entry *e = NULL;
            reb_fault_kind k;
            if (reb_bearing_lookup(a->bearing, &e) == REB_OK && reb_fault_kind_parse(a->fault, &k) == REB_OK)
                (void)reb_bearing_order(&e->geometry, k, &q);
        }
        if (!(q > 0.0)) {
            cli_error(CMD, "--speed-from-vibration: give the order of the tracked component (--order, --bearing/--fault "
                           "or --track-order)");
            goto done;
        }
        const reb_envelope_config *E = &c->envelope;
        if (cli_tacholess_config(CMD, &a->tl, fs, n, q, E->hp_hz, E->bp_hi_hz, E->lp_hz, E->order, &tlc) != 0) goto done;
        in.tacholess = &tlc;
        json_object_set_new(jin, "speed_from_vibration", json_true());
    }
    if (mk_path) {
        int r = cli_read_times(CMD, mk_path, &mtimes, &n_mtimes);
        if (r < 0) goto done;
        if (r > 0 && read_same(mk_path, a->markers ? "--markers" : "marker file", n, fs, &mkarr) != 0) goto done;
        in.marker_times_s = mtimes;
        in.n_marker_times = n_mtimes;
        in.marker_array = mkarr.x;
        in.marker_order = a->marker_order;
        if (isnan(a->marker_order) && isnan(a->order) && !a->bearing) {
            cli_error(CMD, "--markers: give --marker-order (or --order) to say what one marker cycle is");
            goto done;
        }
    } else if (a->tacho) {
        if (read_same(a->tacho, "tacho", n, fs, &tacho) != 0) goto done;
        in.tacho = tacho.x;
    }
    const int have_speed = speed_path || mk_path || a->tacho || !isnan(rpm) || a->vibration;
    if (!have_speed && a->diagnose) {
        cli_error(CMD, "the fault frequencies need the shaft speed: give --rpm, --tacho, --markers or --speed (a "
                       "CWRU .mat file with --variable X<n>_DE_time reads its X<n>RPM)");
        goto done;
    }
    if (!have_speed && (!isnan(a->order) || a->bearing)) {
        cli_error(CMD, "%s needs speed information to give a fault frequency: add --markers, --tacho, --speed or --rpm",
                  a->bearing ? "--bearing/--fault" : "--order");
        goto done;
    }
    if (imp_path) {
        int r = cli_read_times(CMD, imp_path, &imp, &n_imp);
        if (r != 0 && a->impacts) {
            cli_error(CMD, "--impacts %s: no readable t_s column", imp_path);
            goto done;
        }
        in.impact_times_s = imp;
        in.n_impacts = r == 0 ? n_imp : 0;
    }
    if (load_pulse(a, fs, &pulse, &pj) != 0) goto done;
    releaser rel = {{&speed, &mkarr, &tacho}, a->plot ? in.true_speed_hz : NULL};
    in.release = release;
    in.release_ctx = &rel;

    if (cli_interrupt_check(CMD)) goto done; /* SIGINT/SIGTERM while reading */
    if ((rc = reb_outset_create(&set, a->outdir)) != REB_OK) {
        cli_lib_error(CMD, "output folder", rc);
        goto done;
    }
    if ((rc = reb_results_create(&res, set, a->format, "results")) != REB_OK) {
        cli_lib_error(CMD, "result file", rc);
        goto done;
    }
    (void)reb_results_expect(res, n * sizeof(double)); /* the envelope's n rows (angle records: more) */
    static const char *const brief_skip[] = {"envelope", "order_signal", NULL};
    cli_results cr = {res, a->brief ? brief_skip : NULL};
    c->emit = cli_results_emit;
    c->emit_ctx = &cr;
    c->retain = a->plot;
    c->arrays = a->brief && !a->plot ? 0u : a->brief ? (unsigned)REB_PIPELINE_ENVELOPE : (unsigned)REB_PIPELINE_ARRAYS_DEFAULT;
    if (!a->quiet && (double)n / fs > 60.0) c->progress = progress;
    c->cancel = cli_cancel; /* SIGINT/SIGTERM: stop at the next stage */
    if ((rc = reb_pipeline_create(&pl, c)) == REB_OK && pulse_wait(&pj, &pulse) != 0) goto done;
    in.pulse = pulse.x;
    in.n_pulse = pulse.n;
    if (rc != REB_OK || (rc = reb_pipeline_run(pl, &in)) != REB_OK) {
        const char *msg = reb_last_error(), *tl = "input.tacholess: ";
        const char *opt = strncmp(msg, tl, strlen(tl)) == 0 ? cli_tacholess_option_of(msg + strlen(tl)) : NULL;
        if (opt) cli_error(CMD, "%s (%s)", msg + strlen(tl), opt);
        else cli_pipeline_error(CMD, "analysis", rc);
        goto done;
    }
    const reb_pipeline_report *R = reb_pipeline_report_get(pl);
    /* diagnose: the notes (what the analysis skipped) are in summary.json; the verdict is the line */
    for (size_t i = 0; i < R->n_notes && !a->diagnose; i++) fprintf(stderr, "rebsim %s: note: %s\n", CMD, R->notes[i]);
    if (a->bearing_name[0]) json_object_set_new(jin, "bearing", json_string(a->bearing_name));
    /* diagnose: the verdict is the library's (summary.json "diagnosis"); its human line too */
    if (a->diagnose) {
        if (diagnose_line(pl, &line) != 0) goto done;
        json_object_set_new(jin, "verdict_line", json_string(line));
    }
    if (!(input_json = json_dumps(jin, 0)) || (rc = reb_pipeline_summary_json(pl, input_json, &summary)) != REB_OK) {
        cli_error(CMD, "out of memory");
        goto done;
    }
    if ((rc = cli_results_summary_attrs(res, summary)) != REB_OK || (rc = reb_results_close(res)) != REB_OK) {
        cli_lib_error(CMD, "result file", rc);
        goto done;
    }
    if ((rc = reb_outset_add_text(set, "summary.json", summary)) != REB_OK) {
        cli_lib_error(CMD, "summary.json", rc);
        goto done;
    }
    if (a->plot && draw(a, set, pl, sig_path, in.true_speed_hz, n, fs) != 0) goto done;
    if (cli_commit(CMD, set) != 0) goto done;
    if (!a->quiet && line) printf("%s\n", line);
    else if (!a->quiet)
        printf("rebsim analyze: %zu samples at %g Hz analysed; results in %s/ (%s, summary.json)\n", n, fs, a->outdir,
               a->format == REB_RESULTS_CSV ? "CSV files" : a->format == REB_RESULTS_NPY ? "NPY files" :
               a->format == REB_RESULTS_MAT ? "results.mat" : "results.h5");
    status = REB_EXIT_OK;
done:
    pulse_discard(&pj);
    reb_free(summary);
    free(input_json);
    free(line);
    json_decref(jin);
    reb_pipeline_destroy(pl);
    reb_results_destroy(res);
    reb_outset_destroy(set);
    reb_signal_free(&sig);
    reb_signal_free(&speed);
    reb_signal_free(&mkarr);
    reb_signal_free(&tacho);
    reb_signal_free(&pulse);
    free(mtimes);
    free(imp);
    cli_prefetch_free(&pf);
    cli_set_names(NULL);
    return status;
}

void analyze_free(args *a)
{
    free(a->bands);
    a->bands = NULL;
}

int cmd_analyze(int argc, char **argv)
{
    args a;
    analyze_defaults(&a, "analyze", 0, opts, help);
    int r = analyze_parse(argc, argv, &a);
    int status = r > 0 ? REB_EXIT_OK : r < 0 ? REB_EXIT_USAGE : analyze_run(&a);
    analyze_free(&a);
    return status;
}
