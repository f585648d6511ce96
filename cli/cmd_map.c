/* rebsim map: the views of a run-up or coast-down: the spectrogram (time x frequency), the
 * rpm-frequency map and the rpm-order map, of the signal and of its envelope, and order tracks
 * (amplitude of chosen orders against rpm). The maps are the library's (maps.h); the speed comes
 * from --rpm, --speed, --tacho, --markers, the vibration itself (tacholess.h) or a generate folder.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_plot.h"
#include "cli_runup.h"
#include "rebsim/error.h"
#include "rebsim/maps.h"
#include "rebsim/marker.h"
#include "rebsim/results.h"
#include "rebsim/tacholess.h"

#define CMD "map"
#define MAX_TRACKS 16

enum {
    O_HELP = 1, O_OUT, O_RPM, O_SPEED, O_SPEED_UNIT, O_TACHO, O_TACHO_THR, O_TACHO_HYST, O_TACHO_PPR, O_TACHO_FALL,
    O_MARKERS, O_MARKER_ORDER, O_VIBRATION, O_MAPS, O_FRAME, O_ENV_FRAME, O_FRAME_REV, O_OVERLAP, O_ZERO_PAD, O_WINDOW, O_FMAX,
    O_ORDER_MAX, O_SPR, O_RPM_STEP, O_ORDERS, O_QUIET, O_PLOT
};

static const cli_opt opts[] = {
    {"help", 0, O_HELP}, {"output", 1, O_OUT}, {"rpm", 1, O_RPM}, {"speed", 1, O_SPEED},
    {"speed-unit", 1, O_SPEED_UNIT}, {"tacho", 1, O_TACHO}, {"tacho-threshold", 1, O_TACHO_THR},
    {"tacho-hysteresis", 1, O_TACHO_HYST}, {"tacho-ppr", 1, O_TACHO_PPR}, {"tacho-falling", 0, O_TACHO_FALL},
    {"markers", 1, O_MARKERS}, {"marker-order", 1, O_MARKER_ORDER}, {"speed-from-vibration", 0, O_VIBRATION},
    {"maps", 1, O_MAPS}, {"frame", 1, O_FRAME}, {"env-frame", 1, O_ENV_FRAME}, {"frame-rev", 1, O_FRAME_REV}, {"overlap", 1, O_OVERLAP},
    {"zero-pad", 1, O_ZERO_PAD}, {"window", 1, O_WINDOW}, {"fmax", 1, O_FMAX}, {"order-max", 1, O_ORDER_MAX},
    {"spr", 1, O_SPR}, {"rpm-step", 1, O_RPM_STEP}, {"orders", 1, O_ORDERS}, {"quiet", 0, O_QUIET},
    {"plot", 0, O_PLOT}, CLI_RUNUP_SIGNAL_OPTS, CLI_RUNUP_TACHOLESS_OPTS, {NULL, 0, 0},
};

/* The four maps: signal or envelope, frames in time or in angle. */
enum { M_FREQ = 0, M_ORDER, M_ENV_FREQ, M_ENV_ORDER, N_MAPS };
static const char *const map_names[N_MAPS] = {"frequency", "order", "envelope-frequency", "envelope-order"};
static const char *const map_groups[N_MAPS] = {"signal/frequency", "signal/order", "envelope/frequency",
                                                "envelope/order"};
static const char *const windows[] = {"none", "hann", "flattop"};

typedef struct {
    cli_runup_signal s;
    cli_tacholess t;
    const char *outdir, *speed, *tacho, *markers;
    double rpm, marker_order, tacho_thr, tacho_hyst, frame_s, env_frame_s, frame_rev, overlap, fmax, order_max, rpm_step;
    size_t tacho_ppr, zero_pad, spr;
    int speed_rpm, tacho_falling, vibration, quiet, plot, want[N_MAPS];
    reb_window window;
    double *orders;
    size_t n_orders;
} args;

static void set_defaults(args *a)
{
    memset(a, 0, sizeof *a);
    cli_runup_signal_init(&a->s);
    cli_tacholess_init(&a->t);
    const reb_map_config d = reb_map_config_default(REB_MAP_FREQUENCY, 1.0, 0);
    a->rpm = a->marker_order = a->tacho_thr = a->tacho_hyst = NAN;
    a->frame_s = d.window_s;
    a->env_frame_s = 0.25; /* 4 Hz bins: envelope lines of tens of Hz need a finer grid than the signal's */
    a->frame_rev = d.window_rev;
    a->overlap = d.overlap;
    a->zero_pad = d.zero_pad;
    a->window = d.window;
    a->order_max = 50.0;
    a->tacho_ppr = 1;
    for (int k = 0; k < N_MAPS; k++) a->want[k] = 1;
}

static void help(void)
{
    args d;
    set_defaults(&d);
    printf("usage: rebsim map SIGNAL|DIR [--rpm R | --speed F | --tacho F | --markers F | --speed-from-vibration]\n"
           "                  [--order X | --bearing NAME --fault KIND] -o DIR\n\n"
           "Views of a run-up or coast-down (library maps.h): the spectrogram (time x frequency), the\n"
           "rpm-frequency map (its frames on an rpm grid) and the rpm-order map (frames of the signal resampled\n"
           "to the shaft angle, on the rpm grid), of the signal and of its envelope (where a bearing fault's\n"
           "impacts show: a line at its order), and order tracks (the amplitude of chosen orders against rpm).\n"
           "Amplitudes: one-sided, a sine on a bin reads its amplitude (RMS = amplitude / sqrt 2), window's\n"
           "coherent gain corrected. SIGNAL is a signal file or a folder written by 'rebsim generate' (its\n"
           "speed.wav and order are used unless a source is given).\n\n");
    cli_runup_signal_help();
    printf("speed (one of; a generate folder gives its speed.wav):\n"
           "  --rpm R                 constant shaft speed, rpm [.mat with --variable X<n>_...: X<n>RPM]\n"
           "  --speed F               shaft speed array of the signal's length and rate\n"
           "  --speed-unit hz|rpm     unit of --speed [hz]\n"
           "  --tacho F               tacho pulse train (same length and rate): once-per-revolution markers\n"
           "  --tacho-threshold V, --tacho-hysteresis V  [(min + max) / 2, (max - min) / 10]\n"
           "  --tacho-ppr N           tacho pulses per revolution [%zu]\n"
           "  --tacho-falling         trigger on the falling slope\n"
           "  --markers F             marker array (1.0 at each marker) or CSV with a t_s column\n"
           "  --marker-order X        marker cycles per revolution of --markers [the fault order]\n"
           "  --speed-from-vibration  the tacholess speed (options below; needs --rpm-range)\n",
           d.tacho_ppr);
    cli_tacholess_help();
    printf("maps:\n"
           "  --maps LIST             of frequency, order, envelope-frequency, envelope-order [all]\n"
           "  --frame S               frame of the signal's frequency maps, s (bin 1 / S Hz) [%g]\n"
           "  --env-frame S           frame of the envelope's frequency maps, s [%g]\n"
           "  --frame-rev R           frame of the order maps, revolutions (bin 1 / R order) [%g]\n"
           "  --overlap F             share of a frame overlapping the next, 0..<1 [%g]\n"
           "  --zero-pad N            transform length / frame length, 1..16 [%zu]\n"
           "  --window none|hann|flattop  frame window, amplitude-corrected [%s]\n"
           "  --fmax HZ               top of the signal's frequency maps [fs / 2]; the envelope's: --lp\n"
           "  --order-max X           top of the signal's order maps [%g]; the envelope's: --lp / mean speed\n"
           "  --spr N                 angle samples per revolution [auto: never coarser than the time grid]\n"
           "  --rpm-step R            rpm grid step [auto: about 1/60 of the speed range, 1-2-5 steps]\n"
           "  --orders LIST           order tracks [1,2 and 1-3 x the fault order when known]\n"
           "output:\n"
           "  -o, --output DIR        output folder (created; files replaced) - required\n"
           "  --quiet                 print nothing on success\n"
           "  --plot                  also plot_spectrogram, plot_rpm_frequency, plot_rpm_order,\n"
           "                          plot_order_tracks (.png, .svg): colour maps in dB with a colour bar, the\n"
           "                          tracked orders overlaid\n"
           "  -h, --help              this text\n\n"
           "Writes maps.<format>: per map a group (signal/frequency, signal/order, envelope/frequency,\n"
           "envelope/order) with the tables frames (frame times t_s, rpm), map (the frames x bins values in\n"
           "one column, frame after frame), rpm_bins (the rpm grid, frames per bin) and rpm_map (rpm bins x\n"
           "bins, NaN where no frame), attributes frames_count, bins, bin0, bin_step, bin_unit; order_tracks/signal\n"
           "and order_tracks/envelope (frame times; rpm, order_<x> per tracked order); and summary.json.\n",
           d.frame_s, d.env_frame_s, d.frame_rev, d.overlap, d.zero_pad, windows[d.window], d.order_max);
}

static int parse_maps(const char *v, args *a)
{
    for (int k = 0; k < N_MAPS; k++) a->want[k] = 0;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", v);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        int k = 0;
        while (k < N_MAPS && strcmp(tok, map_names[k]) != 0) k++;
        if (k == N_MAPS) {
            cli_error(CMD, "--maps: unknown map '%s' (frequency, order, envelope-frequency, envelope-order)", tok);
            return -1;
        }
        a->want[k] = 1;
    }
    return 0;
}

/* 1 = help printed, 0 = run, -1 = error (printed). */
static int parse(int argc, char **argv, args *a)
{
    cli_parser p;
    cli_parser_init(&p, argc, argv);
    int id;
    while ((id = cli_runup_next(&p, CMD, opts, &a->s, &a->t)) > 0) {
        const char *v = p.value;
        switch (id) {
        case O_HELP: help(); return 1;
        case O_OUT: a->outdir = v; break;
        case O_RPM:
            if (cli_parse_double(CMD, "rpm", v, &a->rpm)) return -1;
            if (!(a->rpm > 0.0)) return cli_error(CMD, "--rpm: %g must be > 0", a->rpm), -1;
            break;
        case O_SPEED: a->speed = v; break;
        case O_SPEED_UNIT:
            if (strcmp(v, "hz") == 0) a->speed_rpm = 0;
            else if (strcmp(v, "rpm") == 0) a->speed_rpm = 1;
            else return cli_error(CMD, "--speed-unit: '%s' is neither hz nor rpm", v), -1;
            break;
        case O_TACHO: a->tacho = v; break;
        case O_TACHO_THR: if (cli_parse_double(CMD, "tacho-threshold", v, &a->tacho_thr)) return -1; break;
        case O_TACHO_HYST: if (cli_parse_double(CMD, "tacho-hysteresis", v, &a->tacho_hyst)) return -1; break;
        case O_TACHO_PPR:
            if (cli_parse_size(CMD, "tacho-ppr", v, &a->tacho_ppr)) return -1;
            if (a->tacho_ppr < 1 || a->tacho_ppr > 100000) return cli_error(CMD, "--tacho-ppr: %zu outside 1..100000", a->tacho_ppr), -1;
            break;
        case O_TACHO_FALL: a->tacho_falling = 1; break;
        case O_MARKERS: a->markers = v; break;
        case O_MARKER_ORDER:
            if (cli_parse_double(CMD, "marker-order", v, &a->marker_order)) return -1;
            if (!(a->marker_order > 0.0)) return cli_error(CMD, "--marker-order: %g must be > 0", a->marker_order), -1;
            break;
        case O_VIBRATION: a->vibration = 1; break;
        case O_MAPS: if (parse_maps(v, a)) return -1; break;
        case O_FRAME: if (cli_parse_double(CMD, "frame", v, &a->frame_s)) return -1; break;
        case O_ENV_FRAME: if (cli_parse_double(CMD, "env-frame", v, &a->env_frame_s)) return -1; break;
        case O_FRAME_REV: if (cli_parse_double(CMD, "frame-rev", v, &a->frame_rev)) return -1; break;
        case O_OVERLAP: if (cli_parse_double(CMD, "overlap", v, &a->overlap)) return -1; break;
        case O_ZERO_PAD: if (cli_parse_size(CMD, "zero-pad", v, &a->zero_pad)) return -1; break;
        case O_WINDOW: {
            int k = 0;
            while (k < 3 && strcmp(v, windows[k]) != 0) k++;
            if (k == 3) return cli_error(CMD, "--window: '%s' is none, hann or flattop", v), -1;
            a->window = (reb_window)k;
            break;
        }
        case O_FMAX: if (cli_parse_double(CMD, "fmax", v, &a->fmax)) return -1; break;
        case O_ORDER_MAX: if (cli_parse_double(CMD, "order-max", v, &a->order_max)) return -1; break;
        case O_SPR: if (cli_parse_size(CMD, "spr", v, &a->spr)) return -1; break;
        case O_RPM_STEP:
            if (cli_parse_double(CMD, "rpm-step", v, &a->rpm_step)) return -1;
            if (!(a->rpm_step > 0.0)) return cli_error(CMD, "--rpm-step: %g must be > 0", a->rpm_step), -1;
            break;
        case O_ORDERS:
            free(a->orders);
            a->orders = NULL;
            if (cli_parse_list(CMD, "orders", v, &a->orders, &a->n_orders)) return -1;
            if (a->n_orders > MAX_TRACKS) return cli_error(CMD, "--orders: at most %d orders", MAX_TRACKS), -1;
            for (size_t i = 0; i < a->n_orders; i++)
                if (!(a->orders[i] > 0.0)) return cli_error(CMD, "--orders: %g must be > 0", a->orders[i]), -1;
            break;
        case O_QUIET: a->quiet = 1; break;
        case O_PLOT: a->plot = 1; break;
        default: break;
        }
    }
    if (id < 0 || cli_runup_finish(&p, CMD, &a->s, a->outdir) != 0) return -1;
    const int n_src = !isnan(a->rpm) + (a->speed != NULL) + (a->tacho != NULL) + (a->markers != NULL) + a->vibration;
    if (n_src > 1) {
        cli_error(CMD, "give one speed source of --rpm, --speed, --tacho, --markers, --speed-from-vibration");
        return -1;
    }
    return 0;
}

/* ---- speed ---- */

/* The speed information: a speed array [n] (all sources; from markers by interpolating their
 * interval speeds) and, for markers and tachos, the markers themselves (order maps use them). */
typedef struct {
    double *speed_hz;
    double *t;           /* markers, or NULL */
    size_t m;
    double marker_order;
    const char *source;  /* for the summary */
    reb_tacholess_report tl;
    int tacholess;
} speed_info;

/* The speed file of get_speed's last source: --speed, else a folder's speed.wav, or NULL. */
static const char *speed_file(const args *a)
{
    return a->speed ? a->speed : (a->s.from_folder ? a->s.folder_speed : NULL);
}

/* cli_runup_signal.prefetch: the file get_speed is going to read (--markers, --tacho, or the speed
 * file when no other source comes first), read with the signal */
static void queue_speed(const cli_runup_signal *s, const void *ctx, cli_prefetch *pf)
{
    const args *a = ctx;
    (void)s;
    if (a->markers) cli_prefetch_times(pf, a->markers, 1);
    else if (a->tacho) cli_prefetch_signal(pf, a->tacho, NULL);
    else if (!a->vibration && isnan(a->rpm)) cli_prefetch_signal(pf, speed_file(a), NULL);
}

static int get_speed(args *a, speed_info *sp)
{
    cli_runup_signal *s = &a->s;
    const size_t n = s->sig.n;
    const double fs = s->sig.fs_hz;
    int rc;
    memset(sp, 0, sizeof *sp);
    if (!(sp->speed_hz = malloc(n * sizeof *sp->speed_hz))) return cli_error(CMD, "out of memory"), -1;
    double *arr = NULL;
    if (a->markers || a->tacho) {
        if (a->markers) {
            sp->source = a->markers;
            sp->marker_order = !isnan(a->marker_order) ? a->marker_order : s->order;
            if (!(sp->marker_order > 0.0)) {
                cli_error(CMD, "--markers: give --marker-order (or --order) to say what one marker cycle is");
                return -1;
            }
            int r = cli_read_times(CMD, a->markers, &sp->t, &sp->m);
            if (r < 0) return -1;
            if (r > 0) {
                if (cli_runup_read_same(CMD, s, a->markers, "marker file", &arr) != 0) return -1;
                if (!(sp->t = malloc(n * sizeof *sp->t))) return free(arr), cli_error(CMD, "out of memory"), -1;
                rc = reb_markers_from_array(arr, n, fs, sp->t, n, &sp->m);
                free(arr);
                if (rc != REB_OK) return cli_lib_error(CMD, "--markers", rc), -1;
            }
        } else {
            sp->source = a->tacho;
            sp->marker_order = 1.0;
            if (cli_runup_read_same(CMD, s, a->tacho, "tacho", &arr) != 0) return -1;
            double lo = arr[0], hi = arr[0];
            for (size_t i = 0; i < n; i++) lo = fmin(lo, arr[i]), hi = fmax(hi, arr[i]);
            reb_tacho_config tc = reb_tacho_config_default(fs);
            tc.threshold = isnan(a->tacho_thr) ? 0.5 * (lo + hi) : a->tacho_thr;
            tc.hysteresis = isnan(a->tacho_hyst) ? 0.1 * (hi - lo) : a->tacho_hyst;
            tc.falling = a->tacho_falling;
            tc.pulses_per_rev = (unsigned)a->tacho_ppr;
            if (!(sp->t = malloc(n * sizeof *sp->t))) return free(arr), cli_error(CMD, "out of memory"), -1;
            rc = reb_markers_from_tacho(&tc, arr, n, sp->t, n, &sp->m);
            free(arr);
            if (rc != REB_OK) return cli_lib_error(CMD, "--tacho", rc), -1;
        }
        if ((rc = reb_marker_speed_grid(sp->t, sp->m, sp->marker_order, fs, n, sp->speed_hz)) != REB_OK)
            return cli_lib_error(CMD, sp->source, rc), -1;
        return 0;
    }
    if (a->vibration) {
        sp->source = "tacholess";
        sp->tacholess = 1;
        return cli_tacholess_run(CMD, &a->t, s, s->order, sp->speed_hz, &sp->tl, NULL);
    }
    const double rpm = !isnan(a->rpm) ? a->rpm : (!a->speed && !s->from_folder ? s->file_rpm : NAN);
    if (!isnan(rpm)) {
        sp->source = !isnan(a->rpm) ? "--rpm" : s->file_rpm_var;
        for (size_t i = 0; i < n; i++) sp->speed_hz[i] = rpm / 60.0;
        return 0;
    }
    const char *path = speed_file(a);
    if (!path) {
        cli_error(CMD, "no speed: give --rpm, --speed, --tacho, --markers or --speed-from-vibration (or a generate "
                       "folder)");
        return -1;
    }
    sp->source = path;
    free(sp->speed_hz);
    sp->speed_hz = NULL;
    if (cli_runup_read_same(CMD, s, path, "speed", &sp->speed_hz) != 0) return -1;
    if (a->speed_rpm)
        for (size_t i = 0; i < n; i++) sp->speed_hz[i] /= 60.0;
    return 0;
}

/* ---- the maps ---- */

typedef struct {
    reb_map *m;
    double rpm_lo, rpm_step;
    size_t n_rpm;
    double *rpm_map;   /* [n_rpm x bins] */
    size_t *count;     /* [n_rpm] */
    double *tracks;    /* [n_orders x frames] (order maps) */
} map_out;

/* A 1-2-5 step of about span / 60, at least 1 rpm. */
static double nice_step(double span)
{
    double raw = span / 60.0;
    if (!(raw > 1.0)) return 1.0;
    double p = pow(10.0, floor(log10(raw))), q = raw / p;
    return (q < 1.5 ? 1.0 : q < 3.5 ? 2.0 : q < 7.5 ? 5.0 : 10.0) * p;
}

static int make_map(args *a, const speed_info *sp, int k, map_out *o)
{
    cli_runup_signal *s = &a->s;
    const int order = k == M_ORDER || k == M_ENV_ORDER, env = k >= M_ENV_FREQ;
    reb_map_config c = reb_map_config_default(order ? REB_MAP_ORDER : REB_MAP_FREQUENCY, s->sig.fs_hz, s->sig.n);
    c.envelope = env;
    c.hp_hz = s->hp_hz;
    c.bp_hi_hz = s->band_hi_hz;
    c.lp_hz = s->lp_hz;
    c.filter_order = s->filter_order;
    c.window = a->window;
    c.window_s = env ? a->env_frame_s : a->frame_s;
    c.window_rev = a->frame_rev;
    c.overlap = a->overlap;
    c.zero_pad = a->zero_pad > 16 ? 17u : (unsigned)a->zero_pad;
    c.f_max_hz = env ? 0.0 : a->fmax;
    c.order_max = env ? 0.0 : a->order_max;
    c.samples_per_rev = a->spr;
    c.cancel = cli_cancel; /* SIGINT/SIGTERM: stop before the next step */
    int rc = order && sp->t ? reb_map_create_markers(&o->m, &c, sp->t, sp->m, sp->marker_order)
                            : reb_map_create(&o->m, &c, sp->speed_hz);
    if (rc == REB_OK) rc = reb_map_execute(o->m, s->sig.x);
    if (rc != REB_OK) {
        /* name the option behind the library's field */
        const char *msg = reb_last_error(), *opt = NULL;
        if (strncmp(msg, "map: ", 5) == 0) msg += 5;
        else if (strncmp(msg, "map envelope: ", 14) == 0) msg += 14;
        if (strstr(msg, "overlap")) opt = "--overlap";
        else if (strstr(msg, "zero-padding")) opt = "--zero-pad";
        else if (strstr(msg, "samples per revolution")) opt = "--spr";
        else if (strstr(msg, "top frequency")) opt = "--fmax";
        else if (strstr(msg, "top order")) opt = "--order-max";
        else if (strstr(msg, "frame") || strstr(msg, "window")) opt = order ? "--frame-rev" : env ? "--env-frame" : "--frame";
        else if (strstr(msg, "envelope")) opt = "--hp, --band-hi, --lp";
        if (opt && rc != REB_ECANCELED) cli_error(CMD, "%s map: %s (%s)", map_names[k], msg[0] ? msg : reb_strerror(rc), opt);
        else cli_lib_error(CMD, map_names[k], rc); /* REB_ECANCELED: the "interrupted" line */
        return -1;
    }
    const size_t nf = reb_map_frames(o->m), nb = reb_map_bins(o->m);
    const double *fr = reb_map_frame_rpm(o->m);
    double lo = INFINITY, hi = -INFINITY;
    for (size_t j = 0; j < nf; j++) lo = fmin(lo, fr[j]), hi = fmax(hi, fr[j]);
    o->rpm_step = a->rpm_step > 0.0 ? a->rpm_step : nice_step(hi - lo);
    o->rpm_lo = floor(lo / o->rpm_step) * o->rpm_step;
    o->n_rpm = (size_t)floor((hi - o->rpm_lo) / o->rpm_step + 0.5) + 1;
    if (o->n_rpm > 100000) return cli_error(CMD, "--rpm-step %g gives %zu rpm bins (at most 100000)", o->rpm_step, o->n_rpm), -1;
    o->rpm_map = malloc(o->n_rpm * nb * sizeof *o->rpm_map);
    o->count = malloc(o->n_rpm * sizeof *o->count);
    if (!o->rpm_map || !o->count) return cli_error(CMD, "out of memory"), -1;
    if ((rc = reb_map_rpm_bins(o->m, o->rpm_lo, o->rpm_step, o->n_rpm, o->rpm_map, o->count)) != REB_OK)
        return cli_lib_error(CMD, map_names[k], rc), -1;
    if (order && a->n_orders) {
        if (!(o->tracks = malloc(a->n_orders * (nf ? nf : 1) * sizeof *o->tracks))) return cli_error(CMD, "out of memory"), -1;
        for (size_t i = 0; i < a->n_orders; i++)
            if ((rc = reb_map_track(o->m, a->orders[i], 0, o->tracks + i * nf)) != REB_OK)
                return cli_lib_error(CMD, "order track", rc), -1;
    }
    return 0;
}

static void free_map(map_out *o)
{
    reb_map_destroy(o->m);
    free(o->rpm_map);
    free(o->count);
    free(o->tracks);
    memset(o, 0, sizeof *o);
}

/* Column name of an order track: order_4_88 for 4.88 (a result-file name: letters, digits, '_'). */
static void track_name(char *dst, size_t cap, double order)
{
    char num[32];
    snprintf(num, sizeof num, "%.6g", order);
    for (char *c = num; *c; c++)
        if (*c == '.') *c = '_';
        else if (*c == '+' || *c == '-') *c = 'x';
    snprintf(dst, cap, "order_%s", num);
}

static int write_map(reb_results *r, const args *a, int k, const map_out *o, const char *unit)
{
    const reb_map *m = o->m;
    const size_t nf = reb_map_frames(m), nb = reb_map_bins(m);
    const char *g = map_groups[k];
    const int order = k == M_ORDER || k == M_ENV_ORDER;
    int rc;
    double *counts = malloc(o->n_rpm * sizeof *counts);
    if (!counts) return REB_ENOMEM;
    for (size_t i = 0; i < o->n_rpm; i++) counts[i] = (double)o->count[i];
    reb_results_column cf[1] = {{"rpm", "rpm", reb_map_frame_rpm(m)}};
    reb_results_column cm[1] = {{"amplitude", unit, reb_map_data(m)}};
    reb_results_column cb[1] = {{"frames", "1", counts}};
    reb_results_column cr[1] = {{"amplitude", unit, o->rpm_map}};
    if ((rc = cli_runup_table(r, g, "frames", "frame centre times and shaft speeds", nf, "t_s", "s",
                              reb_map_frame_time_s(m), 0.0, 0.0, 1, cf)) == REB_OK &&
        (rc = cli_runup_table(r, g, "map", "frames x bins, frame after frame (reshape to [frames, bins])", nf * nb,
                              NULL, NULL, NULL, 0.0, 0.0, 1, cm)) == REB_OK &&
        (rc = cli_runup_table(r, g, "rpm_bins", "the rpm grid: bin centres and the frames averaged in each", o->n_rpm,
                              "rpm", "rpm", NULL, o->rpm_lo, o->rpm_step, 1, cb)) == REB_OK &&
        (rc = cli_runup_table(r, g, "rpm_map", "rpm bins x bins (RMS of the frames in each rpm bin; NaN: none)",
                              o->n_rpm * nb, NULL, NULL, NULL, 0.0, 0.0, 1, cr)) == REB_OK) {
        /* the group's attributes come from the summary (run) */
    }
    free(counts);
    if (rc != REB_OK || !order || !a->n_orders) return rc;
    reb_results_column ct[MAX_TRACKS + 1];
    char names[MAX_TRACKS][40];
    ct[0] = cf[0];
    for (size_t i = 0; i < a->n_orders; i++) {
        track_name(names[i], sizeof names[i], a->orders[i]);
        ct[i + 1].name = names[i];
        ct[i + 1].unit = unit;
        ct[i + 1].x = o->tracks + i * nf;
    }
    return cli_runup_table(r, "order_tracks", k == M_ORDER ? "signal" : "envelope",
                           "amplitude of each order per frame (energy over the main lobe / ENBW)", nf, "t_s", "s",
                           reb_map_frame_time_s(m), 0.0, 0.0, a->n_orders + 1, ct);
}

/* ---- figures ---- */

static void overlay_orders(cli_plot *cp, reb_panel *p, const args *a, int order_axis, double x0, double x1)
{
    for (size_t i = 0; i < a->n_orders; i++) {
        char lab[64];
        const double q = a->orders[i];
        if (fabs(q - a->s.order) < 1e-9 * q) snprintf(lab, sizeof lab, "%s %.4g", a->s.fault_label, q);
        else snprintf(lab, sizeof lab, "order %.4g", q);
        if (order_axis) {
            cli_plot_ck(cp, reb_panel_add_hline(p, q, lab, 3), "line");
        } else { /* f = order x rpm / 60: a straight line through the origin */
            const double xs[2] = {x0, x1}, ys[2] = {q * x0 / 60.0, q * x1 / 60.0};
            reb_series_opts o = cli_plot_opts(lab, (int)(i % 10), REB_STYLE_LINE);
            o.dashed = 1;
            cli_plot_ck(cp, reb_panel_add_series(p, xs, ys, 2, &o), "series");
        }
    }
}

static void rpm_panel(cli_plot *cp, reb_panel *p, const args *a, const map_out *o, int k, const char *bar)
{
    const int order = k == M_ORDER || k == M_ENV_ORDER;
    char title[200];
    snprintf(title, sizeof title, "%s rpm-%s map (frames of %g %s, %s window; RMS over %g rpm bins)",
             k >= M_ENV_FREQ ? "Envelope" : "Signal", order ? "order" : "frequency",
             order ? a->frame_rev : (k == M_ENV_FREQ ? a->env_frame_s : a->frame_s),
             order ? "rev" : "s", windows[a->window], o->rpm_step);
    cli_panel_map(cp, p, o->rpm_map, o->n_rpm, reb_map_bins(o->m), o->rpm_lo, o->rpm_step, reb_map_bin0(o->m),
                  reb_map_bin_step(o->m), "Shaft speed [rpm]", order ? "Order [per revolution]" : "Frequency [Hz]",
                  title, bar);
    overlay_orders(cp, p, a, order, o->rpm_lo - 0.5 * o->rpm_step, o->rpm_lo + ((double)o->n_rpm - 0.5) * o->rpm_step);
}

static void draw(cli_plot *cp, const args *a, map_out *mo, const speed_info *sp)
{
    const char *bar = a->s.builtin_pulse ? "Amplitude [dB re 1 g]" : "Amplitude [dB re 1]";
    const int pairs[3][2] = {{M_FREQ, M_ENV_FREQ}, {M_FREQ, M_ENV_FREQ}, {M_ORDER, M_ENV_ORDER}};
    const char *names[3] = {"plot_spectrogram", "plot_rpm_frequency", "plot_rpm_order"};
    const char *titles[3] = {"Spectrograms of the signal and of its envelope", "rpm-frequency maps",
                             "rpm-order maps (the signal resampled to the shaft angle)"};
    for (int f = 0; f < 3; f++) {
        size_t np = (size_t)(a->want[pairs[f][0]] + a->want[pairs[f][1]]);
        if (!np) continue;
        reb_figure *fig = cli_plot_figure(cp, np, np == 2 ? 1100 : 650, titles[f]);
        size_t pi = 0;
        for (int h = 0; fig && h < 2; h++) {
            const int k = pairs[f][h];
            if (!a->want[k]) continue;
            reb_panel *p = reb_figure_panel(fig, pi++);
            if (f == 0) {
                const reb_map *m = mo[k].m;
                const size_t nf = reb_map_frames(m);
                const double *t = reb_map_frame_time_s(m);
                char title[200];
                snprintf(title, sizeof title, "%s spectrogram (frames of %g s, %s window), orders x the speed (%s)",
                         k == M_ENV_FREQ ? "Envelope" : "Signal", k == M_ENV_FREQ ? a->env_frame_s : a->frame_s,
                         windows[a->window], sp->source);
                cli_panel_map(cp, p, reb_map_data(m), nf, reb_map_bins(m), t[0], nf > 1 ? t[1] - t[0] : 1.0,
                              reb_map_bin0(m), reb_map_bin_step(m), "Time [s]", "Frequency [Hz]", title, bar);
                const size_t n = a->s.sig.n;
                double *y = malloc(n * sizeof *y);
                for (size_t i = 0; y && i < a->n_orders; i++) {
                    for (size_t j = 0; j < n; j++) y[j] = a->orders[i] * sp->speed_hz[j];
                    char lab[64];
                    if (fabs(a->orders[i] - a->s.order) < 1e-9 * a->orders[i])
                        snprintf(lab, sizeof lab, "%s %.4g", a->s.fault_label, a->orders[i]);
                    else
                        snprintf(lab, sizeof lab, "order %.4g", a->orders[i]);
                    reb_series_opts o = cli_plot_opts(lab, (int)(i % 10), REB_STYLE_LINE);
                    o.dashed = 1;
                    cli_plot_ck(cp, reb_panel_add_series_uniform(p, 0.0, 1.0 / a->s.sig.fs_hz, y, n, &o), "series");
                }
                if (!y) cli_plot_oom(cp);
                free(y);
            } else {
                rpm_panel(cp, p, a, &mo[k], k, bar);
            }
        }
        cli_plot_save(cp, fig, names[f]);
    }
    /* order tracks against rpm, one panel per order map */
    size_t np = (size_t)((a->want[M_ORDER] && a->n_orders) + (a->want[M_ENV_ORDER] && a->n_orders));
    if (!np) return;
    reb_figure *fig = cli_plot_figure(cp, np, np == 2 ? 1000 : 600, "Order tracks");
    size_t pi = 0;
    for (int k = M_ORDER; fig && k <= M_ENV_ORDER; k += 2) {
        if (!a->want[k]) continue;
        reb_panel *p = reb_figure_panel(fig, pi++);
        char title[160];
        snprintf(title, sizeof title, "%s order tracks (frames of %g rev, %s window; amplitude over the main lobe)",
                 k == M_ENV_ORDER ? "Envelope" : "Signal", a->frame_rev, windows[a->window]);
        cli_plot_labels(cp, p, "Shaft speed [rpm]", a->s.builtin_pulse ? "Amplitude [g]" : "Amplitude", title);
        const size_t nf = reb_map_frames(mo[k].m);
        for (size_t i = 0; i < a->n_orders; i++) {
            char lab[64];
            if (fabs(a->orders[i] - a->s.order) < 1e-9 * a->orders[i])
                snprintf(lab, sizeof lab, "%s %.4g", a->s.fault_label, a->orders[i]);
            else
                snprintf(lab, sizeof lab, "order %.4g", a->orders[i]);
            cli_plot_xy(cp, p, reb_map_frame_rpm(mo[k].m), mo[k].tracks + i * nf, nf, lab, (int)(i % 10),
                        REB_STYLE_LINE_MARKERS);
        }
    }
    cli_plot_save(cp, fig, "plot_order_tracks");
}

static int run(args *a)
{
    int status = REB_EXIT_FAIL, rc = REB_OK, prc = 0;
    cli_runup_signal *s = &a->s;
    speed_info sp;
    memset(&sp, 0, sizeof sp);
    map_out mo[N_MAPS];
    memset(mo, 0, sizeof mo);
    reb_outset *set = NULL;
    reb_results *res = NULL;
    json_t *js = json_object();
    cli_plot cp;
    memset(&cp, 0, sizeof cp);

    s->prefetch = queue_speed;
    s->prefetch_ctx = a;
    if (cli_runup_load(CMD, s) != 0) goto done;
    if (get_speed(a, &sp) != 0) goto done;
    if (!a->orders) { /* 1x, 2x and the fault order's first three harmonics */
        a->orders = malloc(5 * sizeof *a->orders);
        if (!a->orders) goto oom;
        a->orders[a->n_orders++] = 1.0;
        a->orders[a->n_orders++] = 2.0;
        for (int h = 1; h <= 3 && s->order > 0.0; h++) a->orders[a->n_orders++] = h * s->order;
    }
    for (int k = 0; k < N_MAPS; k++) /* SIGINT/SIGTERM: checked before each map and each file */
        if (cli_interrupt_check(CMD) || (a->want[k] && make_map(a, &sp, k, &mo[k]) != 0)) goto done;

    if ((rc = reb_outset_create(&set, a->outdir)) != REB_OK) {
        cli_lib_error(CMD, "output folder", rc);
        goto done;
    }
    if ((rc = reb_results_create(&res, set, s->format, "maps")) != REB_OK) goto fail_res;
    const char *unit = s->builtin_pulse ? "g" : "1";
    for (int k = 0; k < N_MAPS; k++) {
        if (cli_interrupt_check(CMD)) goto done;
        if (a->want[k] && (rc = write_map(res, a, k, &mo[k], unit)) != REB_OK) goto fail_res;
    }
    json_object_set_new(js, "signal_file", json_string(s->sig_path));
    json_object_set_new(js, "fs_hz", json_real(s->sig.fs_hz));
    json_object_set_new(js, "samples", json_integer((json_int_t)s->sig.n));
    json_object_set_new(js, "speed_source", json_string(sp.source));
    json_object_set_new(js, "fault_order", isfinite(s->order) ? json_real(s->order) : json_null());
    if (sp.tacholess) {
        json_object_set_new(js, "tacholess_mean_rpm", json_real(sp.tl.mean_rpm));
        json_object_set_new(js, "tacholess_ridge_score", json_real(sp.tl.ridge_score));
    }
    /* per map, under the group of its tables ("signal" then "frequency"): its attributes too */
    for (int k = 0; k < N_MAPS; k++) {
        if (!a->want[k]) continue;
        const int order = k == M_ORDER || k == M_ENV_ORDER;
        const reb_map *m = mo[k].m;
        json_t *e = json_object();
        json_object_set_new(e, "frames_count", json_integer((json_int_t)reb_map_frames(m)));
        json_object_set_new(e, "bins", json_integer((json_int_t)reb_map_bins(m)));
        json_object_set_new(e, "bin0", json_real(reb_map_bin0(m)));
        json_object_set_new(e, "bin_step", json_real(reb_map_bin_step(m)));
        json_object_set_new(e, "bin_unit", json_string(order ? "order" : "Hz"));
        json_object_set_new(e, "enbw_bins", json_real(reb_map_enbw(m)));
        json_object_set_new(e, "rpm_lo", json_real(mo[k].rpm_lo));
        json_object_set_new(e, "rpm_step", json_real(mo[k].rpm_step));
        json_object_set_new(e, "rpm_grid_bins", json_integer((json_int_t)mo[k].n_rpm));
        if (order) json_object_set_new(e, "samples_per_rev", json_integer((json_int_t)reb_map_samples_per_rev(m)));
        const char *top = k >= M_ENV_FREQ ? "envelope" : "signal";
        json_t *g = json_object_get(js, top);
        if (!g) json_object_set_new(js, top, g = json_object());
        json_object_set_new(g, order ? "order" : "frequency", e);
    }
    json_t *jo = json_array();
    for (size_t i = 0; i < a->n_orders; i++) json_array_append_new(jo, json_real(a->orders[i]));
    json_object_set_new(js, "track_orders", jo);
    /* summary.json, and every number of it as an attribute of the result file */
    if (cli_runup_summary(CMD, set, res, js) != 0) goto done;

    if (a->plot) {
        if (cli_plot_open(&cp, CMD, set, &prc) != 0) goto done;
        char safe[300], tail[400];
        cli_plot_text(safe, sizeof safe, s->sig_path);
        snprintf(tail, sizeof tail, "rebsim map %.300s", safe);
        cli_plot_set_footer(&cp, s->builtin_pulse, NULL, NULL, tail);
        draw(&cp, a, mo, &sp);
        cli_plot_close(&cp);
        if (prc) goto done;
    }
    if (cli_commit(CMD, set) != 0) goto done;
    if (!a->quiet) {
        printf("rebsim map: %zu samples at %g Hz, speed from %s", s->sig.n, s->sig.fs_hz, sp.source);
        if (sp.tacholess) printf(" (mean %.1f rpm)", sp.tl.mean_rpm);
        printf("\n");
        for (int k = 0; k < N_MAPS; k++)
            if (a->want[k])
                printf("rebsim map: %-18s %zu frames x %zu bins of %.4g %s, %zu rpm bins of %g rpm\n", map_names[k],
                       reb_map_frames(mo[k].m), reb_map_bins(mo[k].m), reb_map_bin_step(mo[k].m),
                       k == M_ORDER || k == M_ENV_ORDER ? "order" : "Hz", mo[k].n_rpm, mo[k].rpm_step);
        printf("rebsim map: results in %s/ (maps %s, summary.json%s)\n", a->outdir, reb_results_format_name(s->format),
               a->plot ? ", figures" : "");
    }
    status = REB_EXIT_OK;
    goto done;
fail_res:
    cli_lib_error(CMD, "results", rc);
    goto done;
oom:
    cli_error(CMD, "out of memory");
done:
    cli_plot_close(&cp);
    json_decref(js);
    reb_results_destroy(res);
    reb_outset_destroy(set);
    for (int k = 0; k < N_MAPS; k++) free_map(&mo[k]);
    free(sp.speed_hz);
    free(sp.t);
    cli_runup_signal_free(s);
    return status;
}

int cmd_map(int argc, char **argv)
{
    args a;
    set_defaults(&a);
    int r = parse(argc, argv, &a);
    int status = r != 0 ? (r > 0 ? REB_EXIT_OK : REB_EXIT_USAGE) : run(&a);
    free(a.orders);
    return status;
}
