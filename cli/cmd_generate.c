/* rebsim generate: the hybrid signal with its ground truth (Sec. 2 of Jablonski 2022).
 *
 * Streams the signal in blocks, so any duration runs in bounded memory, into an output set that
 * is renamed into place only when every file is complete (a failure leaves no partial file).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "cli.h"
#include "cli_plot.h"
#include "rebsim/genjob.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"
#include "rebsim/rebsim.h"

#define CMD "generate"

static void help(void)
{
    const reb_gen_config d = reb_gen_config_default();
    const reb_speed_config *sp = &d.speed;
    printf("usage: rebsim generate [options] -o DIR\n"
           "       rebsim generate --from DIR/meta.json [options] -o DIR\n"
           "\n"
           "Make a hybrid bearing-fault signal (Jablonski 2022, Sec. 2) with its ground truth:\n"
           "DIR/signal.EXT, DIR/marker.EXT (1 at each pulse start), DIR/speed.EXT (shaft speed, Hz),\n"
           "DIR/impacts.csv (index, t_s, start_sample, period_s, shaft_hz, amplitude), DIR/meta.json.\n"
           "Defaults are the paper's reference case. Files appear only when all are complete.\n"
           "\n"
           "output:\n"
           "  -o, --output DIR        output folder (created if missing; required)\n"
           "  --format F              wav (32-bit float), f32 (raw little-endian), csv or mat [wav]\n"
           "  --from FILE             take every parameter from a meta.json written earlier (options\n"
           "                          given with it override it); same parameters give the same bytes.\n"
           "                          Its input files (pulse, speed, background) must be unchanged:\n"
           "                          their SHA-256 is recorded in meta.json and compared (paths\n"
           "                          as recorded: relative ones from the current folder)\n"
           "  --block N               streaming block in samples, 1 .. 4194304 [65536]\n"
           "  --quiet                 print nothing on success\n"
           "  --plot                  also draw the results as PNG and SVG into DIR (see below)\n");
    printf("signal:\n"
           "  --fs HZ                 output sampling rate in Hz [%g] (built-in pulse: 1600 .. 1e6 Hz)\n"
           "  --duration S            length in s [%g]\n"
           "base pulse:\n"
           "  --pulse FILE            measured impulse response: any libsndfile format, .f32/.f64 raw\n"
           "                          (needs --pulse-fs), .csv/.txt (one column, or time and value), or\n"
           "                          .mat (--pulse-variable); resampled to --fs when the rates differ.\n"
           "                          Default: the built-in SYNTHETIC stand-in pulse (labelled so)\n"
           "  --pulse-fs HZ           rate of a headerless or one-column pulse file\n"
           "  --pulse-variable NAME   variable in a .mat pulse file\n"
           "  --pulse-start S         cut: start of the region in s [0]\n"
           "  --pulse-length S        cut: length of the region in s, 0 = to the end [0]\n"
           "  --pulse-remove-dc       subtract the mean of the pulse\n",
           d.fs_hz, d.duration_s);
    printf("speed profile (shaft):\n"
           "  --speed KIND            constant, sine, ramp, random or file [sine]\n"
           "  --rpm R | --shaft-hz F  nominal (constant, sine) or mean (random) speed [%g rpm]\n"
           "  --fm-amp HZ             sine: FM amplitude in Hz, the paper's FM_factor [%g]\n"
           "  --fm-rate HZ            sine: modulation rate in Hz, <= --fs / 2 [%g]\n"
           "  --fm-phase DEG          sine: modulation phase at t = 0 in degrees [0]\n"
           "  --start-rpm R           ramp: speed before the ramp in rpm [%g]\n"
           "  --end-rpm R             ramp: speed after the ramp in rpm [%g]\n"
           "  --ramp-start S          ramp: time the ramp begins in s [%g]\n"
           "  --ramp-length S         ramp: ramp length in s, 0 = to the end [%g]\n"
           "  --min-rpm R             random: lowest speed in rpm [%g]\n"
           "  --max-rpm R             random: highest speed in rpm [%g]\n"
           "  --bandwidth HZ          random: highest frequency of the fluctuation in Hz, <= --fs / 2 [%g]\n"
           "  --speed-seed N          random: seed [%llu]\n"
           "  --speed-file FILE       file: rows of (time s, speed); implies --speed file\n"
           "  --speed-unit U          file: rpm or hz; default from a header naming rpm or hz\n"
           "  --interp M              file: monotone (cubic, no overshoot) or linear [monotone]\n"
           "  --hold-ends             file: hold the end values outside the file's time span\n"
           "                          (default: an error)\n",
           sp->shaft_hz * 60.0, sp->fm_amp_hz, sp->fm_rate_hz, sp->start_hz * 60.0, sp->end_hz * 60.0,
           sp->ramp_start_s, sp->ramp_s, sp->random_min_hz * 60.0, sp->random_max_hz * 60.0,
           sp->random_bw_hz, (unsigned long long)sp->random_seed);
    printf("fault:\n"
           "  --order X               characteristic order, impacts per shaft revolution [%g];\n"
           "                          X x the highest shaft speed must be <= --fs / 2 (two samples an impact)\n"
           "  --bearing NAME          catalogue bearing (see 'rebsim bearing --list'), with --fault\n"
           "  --elements N --element-diameter D --pitch-diameter P [--contact-angle DEG]\n"
           "                          bearing geometry (any length unit; angle in degrees [0]), with --fault\n"
           "  --fault KIND            outer (BPFO), inner (BPFI), ball (BSF), ball2 (2xBSF), cage (FTF)\n"
           "  --jitter SIGMA          relative std of each impact interval, 0 <= SIGMA < 1 [%g]\n"
           "  --start-phase P         fraction of an interval before the first impact, 0 <= P < 1 [%g]\n"
           "  --seed N                seed of the jitter [%llu]\n",
           d.impacts.order, d.impacts.jitter, d.impacts.start_phase, (unsigned long long)d.impacts.seed);
    printf("model:\n"
           "  --mode M                paper (pulse trimmed to its period) or overlap (full decay) [paper]\n"
           "  --amplitude A           frf (FRF at the shaft speed, 1 at the mean speed), none, power [frf]\n"
           "  --amp-power K           power: amplitude (f / f_mean)^K, -20 <= K <= 20 [%g]\n"
           "  --load-zone D           inner race: load-zone modulation depth by shaft angle, 0..1 [%g]\n"
           "  --cage-mod D            rolling element: modulation depth at cage rate, 0..1 [%g]\n"
           "  --cage-order X          cage order for --cage-mod [FTF of the bearing, else %g]\n"
           "  --amp-scatter S         relative std of random amplitude scatter, 0 .. 100 [%g]\n"
           "  --snr DB                add Gaussian noise at this SNR in dB, -200 .. 400 [none]\n"
           "  --noise-seed N          seed of noise and amplitude scatter [%llu]\n"
           "  --background FILE       add a recorded background signal (any readable format,\n"
           "                          resampled to --fs, repeated when shorter)\n"
           "  --background-fs HZ      rate of a headerless or one-column background file\n"
           "  --background-gain G     gain of the background, |G| <= 1e9 [%g]\n",
           d.amp_power, d.load_zone_depth, d.cage_mod_depth, d.cage_order, d.amp_scatter,
           (unsigned long long)d.noise_seed, d.background_gain);
    printf("figures (--plot), each as .png and .svg (1200 px wide), footer naming the base pulse\n"
           "(SYNTHETIC for the built-in one):\n"
           "  plot_signal             signal and shaft speed\n"
           "  plot_marker             phase marker over the signal, whole and first 0.1 s\n"
           "  plot_speed              shaft speed profile (rpm) and impact frequency (Hz)\n"
           "  plot_frf                FRF over the speed range and the impact amplitudes used\n");
}

enum {
    O_HELP = 1, O_OUTPUT, O_FORMAT, O_FROM, O_BLOCK, O_QUIET, O_FS, O_DURATION, O_PULSE, O_PULSE_FS,
    O_PULSE_VAR, O_PULSE_START, O_PULSE_LEN, O_PULSE_DC, O_SPEED, O_RPM, O_SHAFT_HZ, O_FM_AMP,
    O_FM_RATE, O_FM_PHASE, O_START_RPM, O_END_RPM, O_RAMP_START, O_RAMP_LEN, O_MIN_RPM, O_MAX_RPM,
    O_BANDWIDTH, O_SPEED_SEED, O_SPEED_FILE, O_SPEED_UNIT, O_INTERP, O_HOLD, O_ORDER, O_BEARING,
    O_ELEMENTS, O_ELEM_D, O_PITCH_D, O_ANGLE, O_FAULT, O_JITTER, O_START_PHASE, O_SEED, O_MODE,
    O_AMPLITUDE, O_AMP_POWER, O_LOAD_ZONE, O_CAGE_MOD, O_CAGE_ORDER, O_AMP_SCATTER, O_SNR,
    O_NOISE_SEED, O_BACKGROUND, O_BG_GAIN, O_PLOT, O_BG_FS
};

static const cli_opt opts[] = {
    {"help", 0, O_HELP}, {"output", 1, O_OUTPUT}, {"format", 1, O_FORMAT}, {"from", 1, O_FROM},
    {"block", 1, O_BLOCK}, {"quiet", 0, O_QUIET}, {"fs", 1, O_FS}, {"duration", 1, O_DURATION},
    {"pulse", 1, O_PULSE}, {"pulse-fs", 1, O_PULSE_FS}, {"pulse-variable", 1, O_PULSE_VAR},
    {"pulse-start", 1, O_PULSE_START}, {"pulse-length", 1, O_PULSE_LEN},
    {"pulse-remove-dc", 0, O_PULSE_DC}, {"speed", 1, O_SPEED}, {"rpm", 1, O_RPM},
    {"shaft-hz", 1, O_SHAFT_HZ}, {"fm-amp", 1, O_FM_AMP}, {"fm-rate", 1, O_FM_RATE},
    {"fm-phase", 1, O_FM_PHASE}, {"start-rpm", 1, O_START_RPM}, {"end-rpm", 1, O_END_RPM},
    {"ramp-start", 1, O_RAMP_START}, {"ramp-length", 1, O_RAMP_LEN}, {"min-rpm", 1, O_MIN_RPM},
    {"max-rpm", 1, O_MAX_RPM}, {"bandwidth", 1, O_BANDWIDTH}, {"speed-seed", 1, O_SPEED_SEED},
    {"speed-file", 1, O_SPEED_FILE}, {"speed-unit", 1, O_SPEED_UNIT}, {"interp", 1, O_INTERP},
    {"hold-ends", 0, O_HOLD}, {"order", 1, O_ORDER}, {"bearing", 1, O_BEARING},
    {"elements", 1, O_ELEMENTS}, {"element-diameter", 1, O_ELEM_D},
    {"pitch-diameter", 1, O_PITCH_D}, {"contact-angle", 1, O_ANGLE}, {"fault", 1, O_FAULT},
    {"jitter", 1, O_JITTER}, {"start-phase", 1, O_START_PHASE}, {"seed", 1, O_SEED},
    {"mode", 1, O_MODE}, {"amplitude", 1, O_AMPLITUDE}, {"amp-power", 1, O_AMP_POWER},
    {"load-zone", 1, O_LOAD_ZONE}, {"cage-mod", 1, O_CAGE_MOD}, {"cage-order", 1, O_CAGE_ORDER},
    {"amp-scatter", 1, O_AMP_SCATTER}, {"snr", 1, O_SNR}, {"noise-seed", 1, O_NOISE_SEED},
    {"background", 1, O_BACKGROUND}, {"background-gain", 1, O_BG_GAIN}, {"plot", 0, O_PLOT},
    {"background-fs", 1, O_BG_FS}, {NULL, 0, 0},
};

/* Pick a name out of a list: 0 with *out set, -1 (message printed) if unknown. */
static int pick(const char *opt, const char *v, const char *const *names, int *out)
{
    for (int k = 0; names[k]; k++)
        if (strcmp(names[k], v) == 0) {
            *out = k;
            return 0;
        }
    cli_error(CMD, "--%s: unknown value '%s'", opt, v);
    return -1;
}

static int load_from(reb_genjob_params *p, const char *path)
{
    int rc = reb_genjob_params_load_meta(p, path);
    if (rc != REB_OK) cli_error(CMD, "--from %s", reb_last_error());
    return rc == REB_OK ? 0 : -1;
}

/* Names of the enumerated values, indexed by value, NULL-terminated: the same words as in
 * meta.json (genjob.h). */
static const char *const speed_names[] = {"constant", "sine", "ramp", "random", "file", NULL};
static const char *const interp_names[] = {"monotone", "linear", NULL};
static const char *const mode_names[] = {"paper", "overlap", NULL};
static const char *const amp_names[] = {"frf", "none", "power", NULL};

/* Set a string parameter; an input file named on the command line replaces the one of --from
 * (key: its "inputs" record, NULL for none), so its checksum is not compared. 0 or -1 (printed). */
static int set_str(reb_genjob_params *p, char **field, const char *value, const char *input_key)
{
    if (reb_genjob_params_set_str(field, value) != REB_OK ||
        (input_key && reb_genjob_params_forget_input(p, input_key) != REB_OK)) {
        cli_error(CMD, "out of memory");
        return -1;
    }
    return 0;
}

/* Parse the options into p. Returns 0, 1 for --help, -1 on error (message printed). */
static int parse(int argc, char **argv, reb_genjob_params *p, const char **outdir, int *quiet, int *plot)
{
    cli_parser ps;
    int id;
    /* --from first, so that the other options override what it holds */
    cli_parser_init(&ps, argc, argv);
    while ((id = cli_next_opt(&ps, CMD, opts)) > 0)
        if (id == O_FROM && load_from(p, ps.value) != 0) return -1;
    if (id < 0) return -1;
    if (ps.n_positional > 0) {
        cli_error(CMD, "unexpected argument '%s' (see 'rebsim generate --help')", ps.positional[0]);
        return -1;
    }
    cli_parser_init(&ps, argc, argv);
    reb_speed_config *sp = &p->cfg.speed;
    double v = 0;
    int k = 0;
    while ((id = cli_next_opt(&ps, CMD, opts)) > 0) {
        const char *a = ps.value;
        const char *name = NULL;
        for (const cli_opt *o = opts; o->name; o++)
            if (o->id == id) name = o->name;
        /* numeric options share one parse */
        int numeric = !(id == O_HELP || id == O_OUTPUT || id == O_FORMAT || id == O_FROM ||
                        id == O_QUIET || id == O_PULSE || id == O_PULSE_VAR || id == O_PULSE_DC ||
                        id == O_SPEED || id == O_SPEED_FILE || id == O_SPEED_UNIT ||
                        id == O_INTERP || id == O_HOLD || id == O_BEARING || id == O_FAULT ||
                        id == O_MODE || id == O_AMPLITUDE || id == O_BACKGROUND || id == O_BLOCK ||
                        id == O_SEED || id == O_SPEED_SEED || id == O_NOISE_SEED || id == O_PLOT);
        if (numeric && cli_parse_double(CMD, name, a, &v) != 0) return -1;
        switch (id) {
        case O_HELP: return 1;
        case O_OUTPUT: *outdir = a; break;
        case O_FORMAT:
            if (reb_out_format_parse(a, &p->format) != REB_OK) {
                cli_error(CMD, "--format: '%s' is not wav, f32, csv or mat", a);
                return -1;
            }
            break;
        case O_FROM: break;
        case O_BLOCK:
            if (cli_parse_size(CMD, name, a, &p->block) != 0) return -1; /* range: genjob validate */
            break;
        case O_QUIET: *quiet = 1; break;
        case O_PLOT: *plot = 1; break;
        case O_FS: p->cfg.fs_hz = v; break;
        case O_DURATION: p->cfg.duration_s = v; break;
        case O_PULSE:
            if (set_str(p, &p->pulse_file, a, "pulse_file") != 0) return -1;
            break;
        case O_PULSE_FS: p->pulse_fs_hz = v; break;
        case O_PULSE_VAR:
            if (set_str(p, &p->pulse_variable, a, NULL) != 0) return -1;
            break;
        case O_PULSE_START: p->pulse_start_s = v; break;
        case O_PULSE_LEN: p->pulse_length_s = v; break;
        case O_PULSE_DC: p->pulse_remove_dc = 1; break;
        case O_SPEED:
            if (pick(name, a, speed_names, &k) != 0) return -1;
            sp->kind = (reb_speed_kind)k;
            break;
        case O_RPM: sp->shaft_hz = v / 60.0; break;
        case O_SHAFT_HZ: sp->shaft_hz = v; break;
        case O_FM_AMP: sp->fm_amp_hz = v; break;
        case O_FM_RATE: sp->fm_rate_hz = v; break;
        case O_FM_PHASE: sp->fm_phase_rad = v * REB_CLI_PI / 180.0; break;
        case O_START_RPM: sp->start_hz = v / 60.0; break;
        case O_END_RPM: sp->end_hz = v / 60.0; break;
        case O_RAMP_START: sp->ramp_start_s = v; break;
        case O_RAMP_LEN: sp->ramp_s = v; break;
        case O_MIN_RPM: sp->random_min_hz = v / 60.0; break;
        case O_MAX_RPM: sp->random_max_hz = v / 60.0; break;
        case O_BANDWIDTH: sp->random_bw_hz = v; break;
        case O_SPEED_SEED:
            if (cli_parse_u64(CMD, name, a, &sp->random_seed) != 0) return -1;
            break;
        case O_SPEED_FILE:
            if (set_str(p, &p->speed_file, a, "speed_file") != 0) return -1;
            sp->kind = REB_SPEED_TABLE;
            break;
        case O_SPEED_UNIT:
            if (strcmp(a, "rpm") != 0 && strcmp(a, "hz") != 0) {
                cli_error(CMD, "--speed-unit: '%s' is not rpm or hz", a);
                return -1;
            }
            if (set_str(p, &p->speed_unit, a, NULL) != 0) return -1;
            break;
        case O_INTERP:
            if (pick(name, a, interp_names, &k) != 0) return -1;
            sp->interp = (reb_interp)k;
            break;
        case O_HOLD: sp->hold_ends = 1; break;
        case O_ORDER: p->cfg.impacts.order = v; break;
        case O_BEARING:
            if (set_str(p, &p->bearing, a, NULL) != 0) return -1;
            break;
        case O_ELEMENTS: p->elements = v; break;
        case O_ELEM_D: p->element_diameter = v; break;
        case O_PITCH_D: p->pitch_diameter = v; break;
        case O_ANGLE: p->contact_angle_deg = v; break;
        case O_FAULT:
            if (set_str(p, &p->fault, a, NULL) != 0) return -1;
            break;
        case O_JITTER: p->cfg.impacts.jitter = v; break;
        case O_START_PHASE: p->cfg.impacts.start_phase = v; break;
        case O_SEED:
            if (cli_parse_u64(CMD, name, a, &p->cfg.impacts.seed) != 0) return -1;
            break;
        case O_MODE:
            if (pick(name, a, mode_names, &k) != 0) return -1;
            p->cfg.mode = (reb_pulse_mode)k;
            break;
        case O_AMPLITUDE:
            if (pick(name, a, amp_names, &k) != 0) return -1;
            p->cfg.amp = (reb_amp_mode)k;
            break;
        case O_AMP_POWER: p->cfg.amp_power = v; break;
        case O_LOAD_ZONE: p->cfg.load_zone_depth = v; break;
        case O_CAGE_MOD: p->cfg.cage_mod_depth = v; break;
        case O_CAGE_ORDER:
            p->cfg.cage_order = v;
            p->cage_order_given = 1;
            break;
        case O_AMP_SCATTER: p->cfg.amp_scatter = v; break;
        case O_SNR: p->cfg.snr_db = v; break;
        case O_NOISE_SEED:
            if (cli_parse_u64(CMD, name, a, &p->cfg.noise_seed) != 0) return -1;
            break;
        case O_BACKGROUND:
            if (set_str(p, &p->background_file, a, "background_file") != 0) return -1;
            break;
        case O_BG_GAIN: p->cfg.background_gain = v; break;
        case O_BG_FS: p->background_fs_hz = v; break;
        default: break;
        }
    }
    return id < 0 ? -1 : 0;
}

typedef struct {
    double *signal, *marker, *speed;
    reb_impact *impacts;
} blocks;

static void blocks_free(blocks *b)
{
    free(b->signal);
    free(b->marker);
    free(b->speed);
    free(b->impacts);
}

/* --plot: what the figures need, gathered while streaming in bounded memory (cli_plot.h): the
 * signal and speed reduced to a plottable series, the first 0.1 s in full, the first impacts. */
#define GEN_PLOT_ZOOM_S 0.1
#define GEN_PLOT_MAX_IMPACTS ((size_t)100000)

typedef struct {
    cli_reducer sig, speed;
    reb_impact *imp;
    size_t n_imp;
} gen_plot;

static int gen_plot_init(gen_plot *g, size_t n_total, double fs_hz)
{
    memset(g, 0, sizeof *g);
    size_t head = (size_t)lround(GEN_PLOT_ZOOM_S * fs_hz);
    size_t cap = n_total < GEN_PLOT_MAX_IMPACTS ? n_total + 1 : GEN_PLOT_MAX_IMPACTS;
    if (cli_reducer_init(&g->sig, n_total, fs_hz, head) != 0 || cli_reducer_init(&g->speed, n_total, fs_hz, 0) != 0 ||
        !(g->imp = malloc(cap * sizeof *g->imp))) {
        cli_error(CMD, "out of memory for the figures");
        return -1;
    }
    return 0;
}

static void gen_plot_free(gen_plot *g)
{
    cli_reducer_free(&g->sig);
    cli_reducer_free(&g->speed);
    free(g->imp);
    g->imp = NULL;
}

static void gen_plot_block(gen_plot *g, const double *sig, const double *speed, size_t n, const reb_impact *imp,
                           size_t ni)
{
    cli_reducer_push(&g->sig, sig, n);
    cli_reducer_push(&g->speed, speed, n);
    for (size_t i = 0; i < ni && g->n_imp < GEN_PLOT_MAX_IMPACTS; i++) g->imp[g->n_imp++] = imp[i];
}

/* The figures of --plot into the output set (Figs. 9-10, 12, 13 and 16 of the paper). 0 or -1. */
static int gen_plot_draw(gen_plot *g, reb_outset *set, const reb_genjob_params *p, const reb_synth *s)
{
    int rc = 0;
    cli_plot cp;
    if (cli_plot_open(&cp, CMD, set, &rc) != 0) return -1;
    char tail[96];
    snprintf(tail, sizeof tail, "rebsim generate, seed %llu", (unsigned long long)p->cfg.impacts.seed);
    cli_plot_set_footer(&cp, p->pulse_file ? 0 : 1, "file", p->pulse_file, tail);
    const char *yl = p->pulse_file ? "Response [unit of the pulse file]" : "Acceleration [g]";
    const double fs = p->cfg.fs_hz, mean_hz = reb_speed_mean_hz(reb_synth_speed(s));
    cli_series sig = cli_reducer_series(&g->sig), speed = cli_reducer_series(&g->speed), zoom = cli_reducer_head(&g->sig);
    const size_t m = g->n_imp;

    reb_figure *f = cli_fig_signal_speed(&cp, "Hybrid signal and shaft speed", &sig, &speed, m, yl);
    cli_plot_save(&cp, f, "plot_signal");

    double *t = malloc((m ? m : 1) * sizeof *t);
    if (!t) cli_plot_oom(&cp);
    for (size_t k = 0; t && k < m; k++) t[k] = (double)g->imp[k].start / fs;
    f = t ? cli_fig_markers_over(&cp, "Phase marker over the signal", &sig, &zoom, t, m, "phase marker (pulse starts)",
                                 GEN_PLOT_ZOOM_S, yl)
          : NULL;
    cli_plot_save(&cp, f, "plot_marker");
    free(t);

    f = cli_plot_figure(&cp, 2, 950, "Shaft speed profile and impact frequency");
    if (f) {
        cli_panel_speed(&cp, reb_figure_panel(f, 0), &speed, mean_hz);
        cli_panel_impact_rate(&cp, reb_figure_panel(f, 1), &speed, p->cfg.impacts.order, p->cfg.impacts.jitter, g->imp,
                              m);
    }
    cli_plot_save(&cp, f, "plot_speed");

    size_t bins = 0;
    double df = 0.0, lo = INFINITY, hi = -INFINITY;
    const double *frf = reb_synth_frf(s, &bins, &df);
    for (size_t i = 0; i < speed.n; i++) {
        lo = fmin(lo, speed.y[i]);
        hi = fmax(hi, speed.y[i]);
    }
    static const char *const laws[] = {"impact amplitudes H(f_i) / H(f_mean) (--amplitude frf)",
                                       "impact amplitudes (--amplitude none: the FRF is not used)",
                                       "impact amplitudes (f_i / f_mean)^K (--amplitude power: the FRF is not used)"};
    char yl_frf[96];
    snprintf(yl_frf, sizeof yl_frf, "|H(f)| of the base pulse [%s]", p->pulse_file ? "unit of the file" : "g");
    f = cli_plot_figure(&cp, 2, 950, "FRF over the speed range and the impact amplitudes");
    if (f) {
        cli_panel_frf(&cp, reb_figure_panel(f, 0), frf, bins, df, lo, hi, mean_hz, g->imp, m,
                      p->cfg.amp == REB_AMP_FRF, yl_frf);
        cli_panel_amplitudes(&cp, reb_figure_panel(f, 1), g->imp, m, laws[(int)p->cfg.amp % 3]);
    }
    cli_plot_save(&cp, f, "plot_frf");
    cli_plot_close(&cp);
    return rc ? -1 : 0;
}

/* Stream the job into the output set (and into gp when figures are wanted). Returns 0 or -1
 * (message printed). */
static int stream(reb_genjob *job, reb_outset *set, gen_plot *gp)
{
    const reb_genjob_params *p = reb_genjob_params_of(job);
    const char *ext = reb_out_format_ext(p->format);
    char fsig[64], fmark[64], fspeed[64];
    snprintf(fsig, sizeof fsig, "signal%s", ext);
    snprintf(fmark, sizeof fmark, "marker%s", ext);
    snprintf(fspeed, sizeof fspeed, "speed%s", ext);
    reb_writer *wsig, *wmark, *wspeed;
    FILE *fimp;
    int rc = reb_outset_add_writer(set, &wsig, fsig, p->format, "signal", p->cfg.fs_hz, 1);
    if (rc == REB_OK) rc = reb_outset_add_writer(set, &wmark, fmark, p->format, "marker", p->cfg.fs_hz, 1);
    if (rc == REB_OK) rc = reb_outset_add_writer(set, &wspeed, fspeed, p->format, "shaft_hz", p->cfg.fs_hz, 1);
    if (rc == REB_OK) rc = reb_outset_add_text_stream(set, &fimp, "impacts.csv");
    if (rc != REB_OK) return cli_lib_error(CMD, "output", rc), -1;

    blocks b = {0}; /* the block is bounded (REB_GENJOB_BLOCK_MAX), so block * size cannot overflow */
    b.signal = calloc(p->block, sizeof *b.signal);
    b.marker = calloc(p->block, sizeof *b.marker);
    b.speed = calloc(p->block, sizeof *b.speed);
    b.impacts = calloc(p->block, sizeof *b.impacts);
    if (!b.signal || !b.marker || !b.speed || !b.impacts) {
        blocks_free(&b);
        cli_error(CMD, "out of memory for a block of %zu samples", p->block);
        return -1;
    }
    fprintf(fimp, "index,t_s,start_sample,period_s,shaft_hz,amplitude\n");
    for (;;) {
        size_t n = 0, ni = 0;
        if (cli_interrupted()) {
            rc = REB_ECANCELED; /* SIGINT/SIGTERM: stop here, the output set removes the temporaries */
            break;
        }
        rc = reb_genjob_next(job, b.signal, b.marker, b.speed, p->block, b.impacts, p->block, &n, &ni);
        if (rc != REB_OK || n == 0) break;
        rc = reb_writer_write(wsig, b.signal, n);
        if (rc == REB_OK) rc = reb_writer_write(wmark, b.marker, n);
        if (rc == REB_OK) rc = reb_writer_write(wspeed, b.speed, n);
        if (rc != REB_OK) break;
        if (gp) gen_plot_block(gp, b.signal, b.speed, n, b.impacts, ni);
        for (size_t i = 0; i < ni; i++) {
            const reb_impact *im = &b.impacts[i];
            char t_s[REB_FORMAT_DOUBLE_MAX], per[REB_FORMAT_DOUBLE_MAX], hz[REB_FORMAT_DOUBLE_MAX],
                amp[REB_FORMAT_DOUBLE_MAX]; /* shortest round-trip text (io.h) */
            reb_format_double(im->t_s, t_s);
            reb_format_double(im->period_s, per);
            reb_format_double(im->shaft_hz, hz);
            reb_format_double(im->amplitude, amp);
            fprintf(fimp, "%zu,%s,%zu,%s,%s,%s\n", im->index, t_s, im->start, per, hz, amp);
        }
    }
    blocks_free(&b);
    if (rc == REB_ERANGE) {
        /* reb_synth_next: more impacts on one sample than the impact buffer (--block) holds */
        cli_error(CMD, "more than %zu impacts fall on one sample: the impact rate (--order %g x shaft speed) is "
                  "far above --fs %g Hz", p->block, p->cfg.impacts.order, p->cfg.fs_hz);
        return -1;
    }
    if (rc == REB_ECANCELED && cli_interrupt_check(CMD)) return -1;
    if (rc != REB_OK) return cli_lib_error(CMD, "generation", rc), -1;
    return 0;
}

/* The library names parameters by their meta.json keys (fs_hz, pulse_file, ...); a user typed
 * options (cli_names, cli.h). Validation messages open with a key, so there every key, also a
 * single word ("jitter", "seed"), is replaced; in the others only the keys that hold an underscore,
 * and "order". The paths the user gave and quoted names are never rewritten. */
static const cli_field gen_fields[] = {
    {"fs_hz", "--fs", 0}, {"duration_s", "--duration", 0}, {"jitter", "--jitter", 0},
    {"start_phase", "--start-phase", 0}, {"cage_order", "--cage-order", 0}, {"order", "--order", 1},
    {"fm_amp_hz", "--fm-amp", 0}, {"fm_rate_hz", "--fm-rate", 0}, {"fm_phase_rad", "--fm-phase", 0},
    {"ramp_start_s", "--ramp-start", 0}, {"ramp_s", "--ramp-length", 0}, {"random_bw_hz", "--bandwidth", 0},
    {"random_seed", "--speed-seed", 0}, {"amp_power", "--amp-power", 0}, {"amp_scatter", "--amp-scatter", 0},
    {"snr_db", "--snr", 0}, {"noise_seed", "--noise-seed", 0}, {"background_gain", "--background-gain", 0},
    {"load_zone_depth", "--load-zone", 0}, {"cage_mod_depth", "--cage-mod", 0}, {"speed_profile", "--speed", 0},
    {"speed_file", "--speed-file", 0}, {"speed_unit", "--speed-unit", 0}, {"speed_interp", "--interp", 0},
    {"speed_hold_ends", "--hold-ends", 0}, {"hold_ends", "--hold-ends", 0}, {"pulse_file", "--pulse", 0},
    {"pulse_fs_hz", "--pulse-fs", 0}, {"pulse_variable", "--pulse-variable", 0},
    {"pulse_start_s", "--pulse-start", 0}, {"pulse_length_s", "--pulse-length", 0},
    {"pulse_remove_dc", "--pulse-remove-dc", 0}, {"background_file", "--background", 0},
    {"background_fs_hz", "--background-fs", 0},
    {"bearing", "--bearing", 0}, {"fault", "--fault", 0}, {"elements", "--elements", 0},
    {"element_diameter", "--element-diameter", 0}, {"pitch_diameter", "--pitch-diameter", 0},
    {"contact_angle_deg", "--contact-angle", 0}, {"block", "--block", 0}, {"seed", "--seed", 0},
    {"shaft_hz", "--rpm", 0}, {"ramp_start_hz", "--start-rpm", 0}, {"ramp_end_hz", "--end-rpm", 0},
    {"random_max_hz", "--max-rpm", 0}, {"random_min_hz", "--min-rpm", 0},
};

static void print_with_options(const char *msg, const reb_genjob_params *p, int all_words)
{
    const cli_names names = {gen_fields, sizeof gen_fields / sizeof gen_fields[0], all_words,
                             {p->pulse_file, p->speed_file, p->background_file, NULL}};
    cli_error_named(CMD, msg, &names);
}

/* meta.json of a finished job, newly allocated (NULL: message printed). */
static char *meta_text(const reb_genjob *job)
{
    size_t len = 0;
    int rc = reb_genjob_meta_json(job, NULL, 0, &len);
    char *text = rc == REB_ERANGE ? malloc(len + 1) : NULL;
    if (text && (rc = reb_genjob_meta_json(job, text, len + 1, &len)) == REB_OK) return text;
    free(text);
    cli_lib_error(CMD, "meta.json", rc == REB_OK || rc == REB_ERANGE ? REB_ENOMEM : rc);
    return NULL;
}

static int run(const reb_genjob_params *given, const char *outdir, int quiet, int plot)
{
    int status = REB_EXIT_FAIL;
    reb_genjob *job = NULL;
    reb_outset *set = NULL;
    char *text = NULL;
    gen_plot gp;
    memset(&gp, 0, sizeof gp);

    /* parameters first (no file read), then the inputs and the generator */
    int rc = reb_genjob_params_validate(given);
    if (rc != REB_OK) {
        print_with_options(reb_last_error(), given, 1);
        goto done;
    }
    rc = reb_genjob_create(&job, given, NULL);
    if (rc != REB_OK) {
        print_with_options(reb_last_error(), given, 0);
        goto done;
    }
    const reb_genjob_params *p = reb_genjob_params_of(job);
    const reb_synth *s = reb_genjob_synth(job);
    /* refuse a length the format cannot hold before generating anything (WAV, MAT: 32-bit sizes) */
    const size_t max = reb_out_format_max_frames(p->format, 1);
    if (reb_synth_length(s) > max) {
        cli_error(CMD, "--format %s holds at most %zu samples per file (%.0f s at %g Hz), not %zu: use --format f32 "
                  "or csv for longer signals", reb_out_format_ext(p->format) + 1, max, (double)max / p->cfg.fs_hz,
                  p->cfg.fs_hz, reb_synth_length(s));
        goto done;
    }
    rc = reb_outset_create(&set, outdir);
    if (rc != REB_OK) {
        cli_lib_error(CMD, "output folder", rc);
        goto done;
    }
    if (plot && gen_plot_init(&gp, reb_synth_length(s), p->cfg.fs_hz) != 0) goto done;
    if (stream(job, set, plot ? &gp : NULL) != 0) goto done;
    if (!(text = meta_text(job))) goto done;
    rc = reb_outset_add_text(set, "meta.json", text);
    if (rc == REB_OK && plot && gen_plot_draw(&gp, set, p, s) != 0) goto done;
    if (rc != REB_OK) {
        cli_lib_error(CMD, "output", rc);
        goto done;
    }
    if (cli_commit(CMD, set) != 0) goto done;
    if (!quiet) {
        const double mean_period = reb_genjob_impacts(job) > 1 ? reb_genjob_mean_period_s(job) : 0.0;
        const char *ext = reb_out_format_ext(p->format);
        printf("rebsim generate: %zu samples at %g Hz, %zu impacts, mean period %.5f s%s\n", reb_synth_length(s),
               p->cfg.fs_hz, reb_genjob_impacts(job), isfinite(mean_period) ? mean_period : 0.0,
               reb_genjob_pulse_synthetic(job) ? " (built-in SYNTHETIC pulse)" : "");
        printf("rebsim generate: wrote %s/{signal,marker,speed}%s, impacts.csv, meta.json%s\n", outdir, ext,
               plot ? ", plot_{signal,marker,speed,frf}.{png,svg}" : "");
    }
    status = REB_EXIT_OK;
done:
    free(text);
    gen_plot_free(&gp);
    reb_outset_destroy(set);
    reb_genjob_destroy(job);
    return status;
}

int cmd_generate(int argc, char **argv)
{
    reb_genjob_params p;
    reb_genjob_params_init(&p);
    const char *outdir = NULL;
    int quiet = 0, plot = 0;
    int rc = parse(argc, argv, &p, &outdir, &quiet, &plot);
    /* --plot is recorded, so that --from reproduces the figures too (they are deterministic) */
    plot = p.plot = plot || p.plot;
    int status;
    if (rc == 1) {
        help();
        status = REB_EXIT_OK;
    } else if (rc != 0) status = REB_EXIT_USAGE;
    else if (!outdir) {
        cli_error(CMD, "missing -o DIR (see 'rebsim generate --help')");
        status = REB_EXIT_USAGE;
    } else status = run(&p, outdir, quiet, plot);
    reb_genjob_params_free(&p);
    return status;
}
