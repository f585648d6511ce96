/* rebsim pulse: the base-pulse workshop (Sec. 2.2): select a hit from a hammer recording, inspect
 * the resonances of a pulse at several trimmed lengths, write the built-in synthetic pulse.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include <string.h>

#include <gsl/gsl_statistics_double.h>

#include "cli.h"
#include "cli_plot.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"
#include "rebsim/spectrum.h"
#include "rebsim/synth.h"

#define CMD "pulse"

#define INSPECT_PLOT_MAX 8 /* inspect --plot: at most this many panels */

/* builtin: the rate of the paper's reference case (reb_gen_config_default, the default of rebsim
 * generate), so the written pulse fits a default generate run. */
static double builtin_fs_default(void) { return reb_gen_config_default().fs_hz; }

static void help(void)
{
    /* select: the onset detector's defaults of reb_hit_config_default (pulse.h) */
    const reb_pulse_select_config sc = reb_pulse_select_config_default(1.0);
    const reb_hit_config hc = sc.hits;
    const reb_pulse_inspect_config ic = reb_pulse_inspect_config_default();
    char lengths[128] = "";
    for (size_t i = 0, k = 0; i < ic.n_lengths && k < sizeof lengths; i++)
        k += (size_t)snprintf(lengths + k, sizeof lengths - k, "%s%g", i ? "," : "", ic.lengths_s[i]);
    printf(
        "usage: rebsim pulse select RECORDING [options] [-o PULSE]\n"
        "       rebsim pulse inspect PULSE [options]\n"
        "       rebsim pulse builtin [--fs HZ] [-o PULSE]\n\n"
        "select: find every hammer hit in a continuous recording, rate it (peak, fraction of the\n"
        "range, saturation, distinct values, decay time) and cut the largest unsaturated one.\n"
        "  RECORDING                 signal file (wav/flac/..., .f32/.f64 raw, .csv/.txt, .mat)\n"
        "  --fs HZ                   sample rate in Hz (required for raw and time-less text; default: from the file)\n"
        "  --channel N               channel / column / .npy row, 0-based (default 0; required when the file\n"
        "                            holds several: an impact test's .npy rows time, force, response)\n"
        "  --variable NAME           .mat variable or text column name (default: the only one)\n"
        "  --full-scale V            ADC range +/-V in the unit of the samples (default: unknown,\n"
        "                            fraction relative to the largest |x|, saturation by flat tops)\n"
        "  --adc-bits N              samples are N-bit ADC codes (2..32): raw codes, or integer PCM\n"
        "                            audio (read normalised to [-1, 1)); saturated at the positive\n"
        "                            rail 2^(N-1) - 1 (normalised (2^(N-1) - 1) / 2^(N-1)) or beyond\n"
        "  --threshold-db DB         onset: envelope above the noise floor by DB (default %g)\n"
        "  --refractory S            dead time after an onset in s (default %g)\n"
        "  --pre-trigger S           keep S seconds before the onset (default %g; 0 cuts it)\n"
        "  --length S                pulse length in s (default: to the hit's decay time)\n"
        "  --keep-dc                 do not subtract the recording's median (default: subtract)\n"
        "  --exp-window END          exponential window from the onset down to END at the last\n"
        "                            sample, 0 < END <= 1 (default: none)\n"
        "  --force FILE              force channel (same rate and length): write the H1 impulse\n"
        "                            response (S_fx / S_ff averaged over every unsaturated hit)\n"
        "  -o, --output PULSE        write the pulse (.wav 32-bit float, .f32, .csv, .mat; atomic)\n"
        "  --plot                    with -o: also draw STEM_hits (the recording, every hit marked,\n"
        "                            saturated ones flagged, the chosen one and its cut) and STEM_decay\n"
        "                            (RMS envelope of the hit up to the next, threshold, decay time),\n"
        "                            .png and .svg beside PULSE (STEM: its name without extension); all or none\n"
        "  --json                    print the report as JSON\n"
        "A chosen hit that uses less than half of the range, or has not decayed by the next hit or the\n"
        "end of the recording, is a 'warning:' line on stderr (and in --json's \"warnings\").\n\n",
        hc.threshold_db, hc.refractory_s, sc.pre_trigger_s);
    printf(
        "inspect: one-sided amplitude spectrum of the pulse trimmed to each length (resolution\n"
        "1/length), its dominant resonances, their agreement with the longest length (within the\n"
        "coarser resolution) and the highest characteristic frequency each length supports (1/length).\n"
        "  PULSE                     pulse file (as RECORDING above; --fs, --channel, --variable)\n"
        "  --lengths L1,L2,...       lengths in s (default %s)\n"
        "  --peaks N                 resonances per length (default %zu)\n"
        "  --half-width HZ           a resonance is the largest bin within +/-HZ (default %g)\n"
        "  --floor-db DB             ignore peaks more than DB below the strongest (default %g)\n"
        "  --exp-window END          multiply each trimmed length (after its DC removal) by an\n"
        "                            exponential from 1 at its first sample to END at its last,\n"
        "                            0 < END <= 1 (default: none; the same window as select's)\n"
        "  --plot DIR                also draw the trimmed pulses' spectra (dB, one panel per length,\n"
        "                            at most %d) with the resonances found marked: DIR/plot_trimmed_spectra\n"
        "                            .png and .svg (DIR created if missing; nothing written on failure)\n"
        "  --json                    print JSON\n\n"
        "builtin: the synthetic stand-in pulse (NOT a measurement; see docs/pulse.md).\n"
        "  --fs HZ                   sample rate in Hz (default %g)\n"
        "  -o, --output PULSE        write it (.wav, .f32, .csv, .mat)\n\n"
        "Bad input (no hit found, every hit saturated, a recording shorter than the requested\n"
        "length) prints one line 'rebsim pulse: error: ...' and exits with a non-zero status.\n",
        lengths, ic.max_peaks, ic.half_width_hz, ic.floor_db, INSPECT_PLOT_MAX, builtin_fs_default());
}

/* Print s as a JSON string literal (file names may hold quotes, backslashes, control bytes). */
static void json_string(const char *s)
{
    putchar('"');
    for (const unsigned char *c = (const unsigned char *)s; *c; c++) {
        if (*c == '"' || *c == '\\') printf("\\%c", *c);
        else if (*c < 0x20) printf("\\u%04x", *c);
        else putchar(*c);
    }
    putchar('"');
}

/* --json prints file names as JSON strings, which must be UTF-8: a name of other bytes is refused
 * before any work (it would make the report unreadable JSON). 0, or -1 with the message printed. */
static int json_name_ok(int json, const char *what, const char *name)
{
    if (!json || !name || reb_utf8_valid(name, NULL)) return 0;
    cli_error(CMD, "--json: the %s file name is not valid UTF-8, which JSON strings must be: rename the file or "
              "give it through a link with a UTF-8 name", what);
    return -1;
}

/* ---- shared: reading a signal file */

typedef struct {
    double fs_hz;
    size_t channel;
    const char *variable;
    int channel_given;
} read_args;

static int read_signal(const char *path, const read_args *a, reb_signal *s)
{
    reb_read_options o = reb_read_options_default();
    o.fs_hz = a->fs_hz;
    o.channel = a->channel;
    o.variable = a->variable;
    return cli_read_signal(CMD, "cannot read signal", path, &o, a->channel_given, s) ? REB_EXIT_FAIL : REB_EXIT_OK;
}

/* The library's fields (pulse.h, io.h) and the options that set them (cli_set_names). */
static const cli_field pulse_fields[] = {
    {"reb_read_options.fs_hz", "--fs", 0}, {"reb_read_options.variable", "--variable", 0},
    {"reb_read_options.channel", "--channel", 0}, {"fs_hz", "--fs", 0}, {"pre_trigger_s", "--pre-trigger", 0},
    {"length_s", "--length", 0}, {"exp_end", "--exp-window", 0}, {"adc_bits", "--adc-bits", 0},
    {"full_scale", "--full-scale", 0}, {"threshold_db", "--threshold-db", 0}, {"refractory_s", "--refractory", 0},
    {"lengths_s", "--lengths", 0}, {"max_peaks", "--peaks", 0}, {"half_width_hz", "--half-width", 0},
    {"floor_db", "--floor-db", 0},
};

static void set_names(cli_names *names, const char *in, const char *out, const char *force)
{
    const cli_names n = {pulse_fields, sizeof pulse_fields / sizeof pulse_fields[0], 0, {in, out, force, NULL}};
    *names = n;
    cli_set_names(names);
}

static int write_pulse(const char *path, const char *name, const double *x, size_t n, double fs_hz)
{
    reb_out_format f;
    int rc = reb_out_format_from_path(path, &f);
    if (rc == REB_OK) rc = reb_signal_write(path, f, name, x, n, fs_hz);
    if (rc != REB_OK) return cli_lib_error(CMD, "cannot write pulse", rc);
    return REB_EXIT_OK;
}

/* ---- select */

enum {
    S_HELP = 1, S_FS, S_CHANNEL, S_VARIABLE, S_FULL, S_BITS, S_THR, S_REFR, S_PRE, S_LEN, S_KEEPDC,
    S_EXP, S_FORCE, S_OUT, S_JSON, S_PLOT
};

static const cli_opt select_opts[] = {
    {"help", 0, S_HELP},         {"fs", 1, S_FS},          {"channel", 1, S_CHANNEL},
    {"variable", 1, S_VARIABLE}, {"full-scale", 1, S_FULL}, {"adc-bits", 1, S_BITS},
    {"threshold-db", 1, S_THR},  {"refractory", 1, S_REFR}, {"pre-trigger", 1, S_PRE},
    {"length", 1, S_LEN},        {"keep-dc", 0, S_KEEPDC},  {"exp-window", 1, S_EXP},
    {"force", 1, S_FORCE},       {"output", 1, S_OUT},      {"json", 0, S_JSON},
    {"plot", 0, S_PLOT},         {NULL, 0, 0},
};

typedef struct {
    read_args in;
    double full_scale, threshold_db, refractory_s, pre_s, length_s, exp_end;
    int have_full_scale, keep_dc, json;
    size_t adc_bits;
    const char *force, *out;
    int plot;
} select_args;

static void print_hits(const char *path, const reb_signal *s, const reb_recording_stats *st,
                       const select_args *a, const reb_hit *h, size_t nh, size_t chosen)
{
    if (a->json) {
        printf("{\n  \"recording\": ");
        json_string(path);
        printf(",\n  \"fs_hz\": %.9g,\n  \"duration_s\": %.9g,\n  \"dc\": %.9g,\n"
               "  \"noise_rms\": %.9g,\n  \"range\": %.9g,\n  \"range_known\": %s,\n"
               "  \"rail_hi\": %.9g,\n  \"rail_hi_count\": %zu,\n  \"rail_lo\": %.9g,\n  \"rail_lo_count\": %zu,\n"
               "  \"starts_in_hit\": %s,\n  \"hits\": [\n",
               s->fs_hz, (double)s->n / s->fs_hz, st->dc, st->noise_rms, st->range,
               a->full_scale > 0.0 ? "true" : "false", st->rail_hi, st->rail_hi_count, st->rail_lo,
               st->rail_lo_count, st->starts_in_hit ? "true" : "false");
        for (size_t k = 0; k < nh; k++)
            printf("    {\"index\": %zu, \"onset_s\": %.6f, \"peak\": %.9g, \"fraction\": %.6f, "
                   "\"saturated\": %s, \"longest_flat\": %zu, \"at_rail\": %zu, \"distinct\": %zu, "
                   "\"decay_s\": %.6f, \"decayed\": %s, \"chosen\": %s}%s\n",
                   k + 1, h[k].onset_s, h[k].peak, h[k].fraction, h[k].saturated ? "true" : "false",
                   h[k].longest_flat, h[k].at_rail, h[k].distinct, h[k].decay_s, h[k].decayed ? "true" : "false",
                   k == chosen ? "true" : "false", k + 1 < nh ? "," : "");
        printf("  ],\n  \"chosen\": %zu", chosen < nh ? chosen + 1 : 0);
        return; /* closed by the caller (output fields) */
    }
    printf("recording: %s, %.9g Hz, %.6g s, DC %.6g, noise floor %.6g RMS, range %.6g (%s)\n", path,
           s->fs_hz, (double)s->n / s->fs_hz, st->dc, st->noise_rms, st->range,
           a->full_scale > 0.0 ? "full scale" : "largest |x|; saturation by rails and flat tops only");
    if (st->rail_hi_count || st->rail_lo_count)
        printf("clipping rails: %zu samples at %.9g, %zu at %.9g (the extreme value piles up)\n",
               st->rail_hi_count, st->rail_hi, st->rail_lo_count, st->rail_lo);
    if (st->starts_in_hit)
        printf("note: the recording starts inside a hit (or its ringing); that partial hit is not reported\n");
    printf("%-4s %-11s %-12s %-9s %-9s %-5s %-9s %-10s %s\n", "hit", "onset_s", "peak", "fraction",
           "saturated", "flat", "distinct", "decay_s", "chosen");
    for (size_t k = 0; k < nh; k++)
        printf("%-4zu %-11.5f %-12.6g %-9.4f %-9s %-5zu %-9zu %-10.4f%s %s\n", k + 1, h[k].onset_s,
               h[k].peak, h[k].fraction, h[k].saturated ? "yes" : "no", h[k].longest_flat, h[k].distinct,
               h[k].decay_s, h[k].decayed ? "" : "+", k == chosen ? "*" : "");
    for (size_t k = 0; k < nh; k++)
        if (!h[k].decayed) {
            printf("(decay_s +: still above the decay threshold where the next hit or the recording starts)\n");
            break;
        }
}

/* --plot: the pulse and its figures (Figs. 3-4 of the paper) in one output set in the folder of
 * a->out, the figures named after the pulse file; nothing appears unless everything does. */
static int write_pulse_plot(const char *path, const select_args *a, const reb_signal *s,
                            const reb_recording_stats *st, const reb_hit *hits, size_t nh, size_t chosen,
                            const double *pulse, size_t np, double start_s)
{
    char dir[4096], stem[256], name[300];
    const char *slash = strrchr(a->out, '/'), *base = slash ? slash + 1 : a->out;
    if (!slash) snprintf(dir, sizeof dir, ".");
    else if (slash == a->out) snprintf(dir, sizeof dir, "/");
    else snprintf(dir, sizeof dir, "%.*s", (int)(slash - a->out), a->out);
    const char *dot = strrchr(base, '.');
    snprintf(stem, sizeof stem, "%.*s", (int)(dot && dot > base ? dot - base : (ptrdiff_t)strlen(base)), base);
    reb_out_format f;
    reb_outset *set = NULL;
    reb_writer *w = NULL;
    int rc = reb_out_format_from_path(a->out, &f);
    if (rc == REB_OK) rc = reb_outset_create(&set, dir);
    if (rc == REB_OK) rc = reb_outset_add_writer(set, &w, base, f, "pulse", s->fs_hz, 1);
    if (rc == REB_OK) rc = reb_writer_write(w, pulse, np);
    if (rc != REB_OK) {
        reb_outset_destroy(set);
        return cli_lib_error(CMD, "cannot write pulse", rc);
    }
    int ex = REB_EXIT_OK;
    cli_plot cp;
    if (cli_plot_open(&cp, CMD, set, &ex) == 0) {
        cli_plot_set_footer(&cp, 0, "chosen hit of", path, "rebsim pulse select");
        const char *cut = a->force ? "H1 impulse response" : a->keep_dc ? "chosen hit" : "chosen hit, DC removed";
        reb_figure *fig = cli_fig_hits(&cp, "Hits of the recording and the chosen one", path, s->x, s->n, s->fs_hz,
                                       hits, nh, chosen, pulse, np, start_s, cut, "Signal [unit of the recording]");
        cli_hits_full_scale(&cp, fig, a->full_scale);
        snprintf(name, sizeof name, "%s_hits", stem);
        cli_plot_save(&cp, fig, name);
        double decay = 0.0;
        int decayed = 0;
        /* A hit is cut at its decay time by default, so the cut alone always ends "not decayed":
         * draw the hit in the recording from the cut's start to the next hit (or the end), as the
         * hit table measures it, and say where the cut ends. The H1 response has no such context. */
        const size_t pre = (size_t)llround(a->pre_s * s->fs_hz), on = hits[chosen].onset;
        const size_t s0 = on - (pre < on ? pre : on), s1 = chosen + 1 < nh ? hits[chosen + 1].onset : s->n;
        double *seg = a->force ? NULL : malloc((s1 - s0) * sizeof *seg);
        const double dc = a->keep_dc ? 0.0 : st->dc;
        if (seg)
            for (size_t i = s0; i < s1; i++) seg[i - s0] = s->x[i] - dc;
        char dtitle[160];
        snprintf(dtitle, sizeof dtitle, seg ? "Decay of the chosen hit in the recording (the pulse is cut at %.3f s)"
                                            : "Decay of the pulse (%.3f s)",
                 (double)np / s->fs_hz);
        fig = cli_fig_decay(&cp, dtitle, seg ? seg : pulse, seg ? s1 - s0 : np, s->fs_hz,
                            a->force ? 0.0 : st->noise_rms, "RMS envelope [dB re 1 unit] (10 ms windows)", &decay,
                            &decayed);
        free(seg);
        snprintf(name, sizeof name, "%s_decay", stem);
        if (!fig && !ex) {
            cli_error(CMD, "--plot: the pulse (%zu samples) is shorter than the 10 ms decay window", np);
            ex = REB_EXIT_FAIL;
        }
        cli_plot_save(&cp, fig, name);
    }
    cli_plot_close(&cp);
    if (ex == REB_EXIT_OK && cli_interrupt_check(CMD)) ex = REB_EXIT_FAIL; /* SIGINT/SIGTERM: nothing committed */
    if (ex == REB_EXIT_OK && (rc = reb_outset_commit(set)) != REB_OK) ex = cli_lib_error(CMD, "cannot write pulse", rc);
    reb_outset_destroy(set);
    return ex;
}

static int run_select(const char *path, const select_args *a)
{
    reb_signal s = {NULL, 0, 0}, force = {NULL, 0, 0};
    reb_pulse_selection sel;
    memset(&sel, 0, sizeof sel);
    int ex = read_signal(path, &a->in, &s);
    if (ex != REB_EXIT_OK) return ex;
    if (a->force && (ex = read_signal(a->force, &a->in, &force)) != REB_EXIT_OK) goto out;
    ex = REB_EXIT_FAIL;
    if (a->force && (force.n != s.n || force.fs_hz != s.fs_hz)) {
        cli_error(CMD, "--force %s: %zu samples at %g Hz, the recording has %zu at %g Hz", a->force, force.n,
                  force.fs_hz, s.n, s.fs_hz);
        goto out;
    }
    reb_pulse_select_config c = reb_pulse_select_config_default(s.fs_hz);
    c.hits.full_scale = a->full_scale;
    c.hits.threshold_db = a->threshold_db;
    c.hits.refractory_s = a->refractory_s;
    c.adc_bits = (unsigned)a->adc_bits;
    c.pre_trigger_s = a->pre_s;
    c.length_s = a->length_s;
    c.keep_dc = a->keep_dc;
    c.exp_end = a->exp_end;
    int rc = reb_pulse_select(s.x, s.n, a->force ? force.x : NULL, &c, &sel);
    if (rc != REB_OK) {
        ex = cli_lib_error(CMD, path, rc);
        goto out;
    }
    select_args shown = *a; /* with --adc-bits, the range it gives */
    shown.full_scale = sel.full_scale;
    if (a->out) {
        ex = a->plot ? write_pulse_plot(path, &shown, &s, &sel.stats, sel.hits, sel.n_hits, sel.chosen, sel.pulse,
                                        sel.n_pulse, sel.start_s)
                     : write_pulse(a->out, "pulse", sel.pulse, sel.n_pulse, s.fs_hz);
        if (ex != REB_EXIT_OK) goto out;
    }
    print_hits(path, &s, &sel.stats, &shown, sel.hits, sel.n_hits, sel.chosen);
    const reb_hit *h = &sel.hits[sel.chosen];
    char warn[CLI_PULSE_WARNINGS_MAX][400];
    const size_t n_warn = cli_pulse_warnings(&sel, s.fs_hz, warn);
    for (size_t k = 0; k < n_warn; k++) fprintf(stderr, "rebsim %s: warning: %s\n", CMD, warn[k]);
    if (a->json) {
        printf(",\n  \"warnings\": [");
        for (size_t k = 0; k < n_warn; k++) {
            printf("%s", k ? ", " : "");
            json_string(warn[k]);
        }
        printf("],\n  \"pulse_start_s\": %.6f,\n  \"pulse_samples\": %zu,\n  \"pulse_s\": %.6f,\n"
               "  \"h1_hits\": %zu,\n  \"output\": ",
               sel.start_s, sel.n_pulse, (double)sel.n_pulse / s.fs_hz, sel.h1_hits);
        if (a->out) json_string(a->out);
        else printf("null");
        printf("\n}\n");
    } else {
        printf("chosen: hit %zu at %.5f s, %.1f %% of the range\n", sel.chosen + 1, h->onset_s, 100.0 * h->fraction);
        if (a->force)
            printf("pulse: H1 impulse response averaged over %zu hits (response per unit force sample)\n", sel.h1_hits);
        if (a->out) {
            printf("wrote %s: %zu samples (%.6g s) from %.5f s\n", a->out, sel.n_pulse, (double)sel.n_pulse / s.fs_hz,
                   sel.start_s);
            const char *sl = strrchr(a->out, '/'), *dot = strrchr(a->out, '.');
            int stem = (int)(dot && dot > (sl ? sl + 1 : a->out) ? dot - a->out : (ptrdiff_t)strlen(a->out));
            if (a->plot) printf("wrote %.*s_hits.png and %.*s_decay.png (and .svg)\n", stem, a->out, stem, a->out);
        }
    }
    ex = REB_EXIT_OK;
out:
    reb_pulse_selection_free(&sel);
    reb_signal_free(&force);
    reb_signal_free(&s);
    return ex;
}

static int cmd_select(int argc, char **argv)
{
    select_args a;
    memset(&a, 0, sizeof a);
    /* The onset detector's defaults (pulse.h); run_select hands them back to reb_hits_find. */
    const reb_pulse_select_config sc = reb_pulse_select_config_default(1.0);
    a.full_scale = sc.hits.full_scale;
    a.threshold_db = sc.hits.threshold_db;
    a.refractory_s = sc.hits.refractory_s;
    a.pre_s = sc.pre_trigger_s;
    a.length_s = sc.length_s;
    a.keep_dc = sc.keep_dc;
    a.exp_end = sc.exp_end;
    cli_parser p;
    int id;
    double v;
    cli_parser_init(&p, argc, argv);
    while ((id = cli_next_opt(&p, CMD, select_opts)) != 0) {
        if (id < 0) return REB_EXIT_USAGE;
        const char *name = NULL;
        for (const cli_opt *o = select_opts; o->name; o++)
            if (o->id == id) name = o->name;
        switch (id) {
        case S_HELP: help(); return REB_EXIT_OK;
        case S_CHANNEL:
            if (cli_parse_size(CMD, name, p.value, &a.in.channel) != 0) return REB_EXIT_USAGE;
            a.in.channel_given = 1;
            break;
        case S_BITS:
            if (cli_parse_size(CMD, name, p.value, &a.adc_bits) != 0) return REB_EXIT_USAGE;
            if (a.adc_bits < 2 || a.adc_bits > 32) {
                cli_error(CMD, "--adc-bits %zu outside 2 .. 32", a.adc_bits);
                return REB_EXIT_USAGE;
            }
            break;
        case S_VARIABLE: a.in.variable = p.value; break;
        case S_FORCE: a.force = p.value; break;
        case S_OUT: a.out = p.value; break;
        case S_KEEPDC: a.keep_dc = 1; break;
        case S_JSON: a.json = 1; break;
        case S_PLOT: a.plot = 1; break;
        default:
            if (cli_parse_double(CMD, name, p.value, &v) != 0) return REB_EXIT_USAGE;
            if ((id == S_FS || id == S_FULL || id == S_THR) && !(v > 0.0)) {
                cli_error(CMD, "--%s must be > 0 (got %g)", name, v);
                return REB_EXIT_USAGE;
            }
            if ((id == S_REFR || id == S_PRE || id == S_LEN) && v < 0.0) {
                cli_error(CMD, "--%s must be >= 0 (got %g)", name, v);
                return REB_EXIT_USAGE;
            }
            if (id == S_EXP && !(v > 0.0 && v <= 1.0)) {
                cli_error(CMD, "--exp-window %g must lie in (0, 1]", v);
                return REB_EXIT_USAGE;
            }
            if (id == S_FS) a.in.fs_hz = v;
            else if (id == S_FULL) { a.full_scale = v; a.have_full_scale = 1; }
            else if (id == S_THR) a.threshold_db = v;
            else if (id == S_REFR) a.refractory_s = v;
            else if (id == S_PRE) a.pre_s = v;
            else if (id == S_LEN) a.length_s = v;
            else a.exp_end = v;
            break;
        }
    }
    if (p.n_positional != 2) {
        cli_error(CMD, "select needs exactly one RECORDING (see 'rebsim pulse --help')");
        return REB_EXIT_USAGE;
    }
    if (a.have_full_scale && a.adc_bits) {
        cli_error(CMD, "give either --full-scale or --adc-bits, not both");
        return REB_EXIT_USAGE;
    }
    if (a.plot && !a.out) {
        cli_error(CMD, "--plot needs -o PULSE: the figures are written beside it");
        return REB_EXIT_USAGE;
    }
    if (json_name_ok(a.json, "recording", p.positional[1]) || json_name_ok(a.json, "output", a.out))
        return REB_EXIT_USAGE;
    cli_names names;
    set_names(&names, p.positional[1], a.out, a.force);
    return run_select(p.positional[1], &a);
}

/* ---- inspect */

enum { I_HELP = 1, I_FS, I_CHANNEL, I_VARIABLE, I_LENGTHS, I_PEAKS, I_HW, I_FLOOR, I_JSON, I_PLOT, I_EXP };

static const cli_opt inspect_opts[] = {
    {"help", 0, I_HELP},         {"fs", 1, I_FS},         {"channel", 1, I_CHANNEL},
    {"variable", 1, I_VARIABLE}, {"lengths", 1, I_LENGTHS}, {"peaks", 1, I_PEAKS},
    {"half-width", 1, I_HW},     {"floor-db", 1, I_FLOOR}, {"json", 0, I_JSON},
    {"plot", 1, I_PLOT},         {"exp-window", 1, I_EXP},  {NULL, 0, 0},
};

/* --plot DIR: one panel per trimmed length (Fig. 6 of the paper) with its resonances marked. */

static void inspect_panel(cli_plot *cp, reb_figure *f, size_t L, const double *x, size_t m, double fs_hz,
                          double length_s, const reb_resonance *res, size_t nf, double *amp)
{
    if (!f || *cp->rc) return;
    int rc = reb_spectrum_amplitude(x, m, REB_WINDOW_NONE, amp);
    if (rc != REB_OK) {
        cli_plot_fail(cp, "spectrum of a trimmed pulse", rc);
        return;
    }
    char title[160], lab[64];
    snprintf(title, sizeof title, "trimmed to %g s: resolution %.3g Hz, %zu resonances marked (in Hz)", length_s,
             fs_hz / (double)m, nf);
    snprintf(lab, sizeof lab, "%.3g Hz bins", fs_hz / (double)m);
    reb_panel *p = reb_figure_panel(f, L);
    cli_panel_spectrum(cp, p, amp, m / 2 + 1, fs_hz / (double)m, lab, title, "Amplitude [dB re 1 unit]",
                       m < 1000 ? REB_STYLE_LINE_MARKERS : REB_STYLE_LINE);
    cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_NONE), "legend"); /* the title gives the bins */
    for (size_t i = 0; i < nf; i++) {
        snprintf(lab, sizeof lab, "%.0f", res[i].freq_hz);
        cli_plot_ck(cp, reb_panel_add_vline(p, res[i].freq_hz, lab, 3), "line");
    }
}

static int run_inspect(const char *path, const read_args *in, const reb_pulse_inspect_config *ic, int json,
                       const char *plot_dir)
{
    reb_signal s = {NULL, 0, 0};
    int ex = read_signal(path, in, &s);
    if (ex != REB_EXIT_OK) return ex;
    ex = REB_EXIT_FAIL;
    reb_pulse_inspection r;
    memset(&r, 0, sizeof r);
    double *amp = malloc((s.n / 2 + 1) * sizeof *amp);
    reb_outset *set = NULL;
    reb_figure *fig = NULL;
    cli_plot cp;
    int prc = 0;
    cp.have_scratch = 0;
    if (!amp) {
        cli_error(CMD, "out of memory");
        goto out;
    }
    int rc = reb_pulse_inspect(s.x, s.n, s.fs_hz, ic, &r);
    if (rc != REB_OK) {
        ex = cli_lib_error(CMD, path, rc);
        goto out;
    }
    if (plot_dir) {
        rc = reb_outset_create(&set, plot_dir);
        if (rc != REB_OK) {
            ex = cli_lib_error(CMD, "--plot", rc);
            goto out;
        }
        if (cli_plot_open(&cp, CMD, set, &prc) != 0) goto out;
        cli_plot_set_footer(&cp, cli_plot_is_builtin(s.x, s.n, s.fs_hz), "file", path, "rebsim pulse inspect");
        fig = cli_plot_figure(&cp, r.n_trims, 200 + 225 * r.n_trims,
                              "Amplitude spectra of the trimmed pulses and their resonances");
        if (prc) goto out;
        for (size_t L = 0; L < r.n_trims; L++) {
            const reb_pulse_trim *t = &r.trims[L];
            inspect_panel(&cp, fig, L, t->x, t->samples, s.fs_hz, t->length_s, t->resonances, t->n_resonances, amp);
        }
        cli_plot_save(&cp, fig, "plot_trimmed_spectra");
        fig = NULL;
        cli_plot_close(&cp);
        if (!prc && cli_interrupt_check(CMD)) prc = REB_EXIT_FAIL; /* SIGINT/SIGTERM: nothing committed */
        rc = prc ? REB_OK : reb_outset_commit(set);
        if (prc || rc != REB_OK) {
            if (!prc) cli_lib_error(CMD, "--plot", rc);
            goto out;
        }
    }
    const size_t ref = r.reference;
    if (json) {
        printf("{\n  \"pulse\": ");
        json_string(path);
        printf(",\n  \"fs_hz\": %.9g,\n  \"reference_length_s\": %.6g,\n  \"exp_window\": %.9g,\n"
               "  \"lengths\": [\n", s.fs_hz, r.trims[ref].length_s, ic->exp_end);
    }
    else printf("pulse: %s, %.9g Hz, %.6g s; agreement against the %.6g s spectrum%s\n", path, s.fs_hz,
                (double)s.n / s.fs_hz, r.trims[ref].length_s, ic->exp_end < 1.0 ? "; exponential window" : "");
    for (size_t L = 0; L < r.n_trims; L++) {
        const reb_pulse_trim *t = &r.trims[L];
        const double tol = fmax(t->resolution_hz, r.trims[ref].resolution_hz);
        if (json)
            printf("    {\"length_s\": %.6g, \"samples\": %zu, \"resolution_hz\": %.6g, "
                   "\"max_characteristic_hz\": %.6g, \"resonances\": [",
                   t->length_s, t->samples, t->resolution_hz, t->max_characteristic_hz);
        else
            printf("\nlength %.6g s: %zu samples, resolution %.6g Hz, highest characteristic frequency "
                   "%.6g Hz (1/length)\n  %-10s %-9s %s\n",
                   t->length_s, t->samples, t->resolution_hz, t->max_characteristic_hz, "freq_hz", "level_db", "agrees");
        for (size_t i = 0; i < t->n_resonances; i++) {
            const reb_resonance *q = &t->resonances[i];
            if (json)
                printf("%s{\"freq_hz\": %.6g, \"level_db\": %.3f, \"amplitude\": %.9g, \"agrees\": %s}",
                       i ? ", " : "", q->freq_hz, q->level_db, q->amplitude, t->agrees[i] ? "true" : "false");
            else
                printf("  %-10.1f %-9.2f %s\n", q->freq_hz, q->level_db,
                       L == ref ? "(reference)" : t->agrees[i] ? "yes" : "no");
        }
        if (json) printf("], \"agree\": %zu}%s\n", t->n_agree, L + 1 < r.n_trims ? "," : "");
        else if (L != ref) printf("  %zu of %zu agree within %.6g Hz\n", t->n_agree, t->n_resonances, tol);
    }
    if (json) printf("  ]\n}\n");
    else if (plot_dir) printf("\nwrote %s/plot_trimmed_spectra.png and .svg\n", plot_dir);
    ex = REB_EXIT_OK;
out:
    reb_figure_destroy(fig);
    cli_plot_close(&cp);
    reb_outset_destroy(set);
    reb_pulse_inspection_free(&r);
    free(amp);
    reb_signal_free(&s);
    return ex;
}

static int cmd_inspect(int argc, char **argv)
{
    read_args in = {0.0, 0, NULL, 0};
    double *lengths = NULL, v;
    reb_pulse_inspect_config ic = reb_pulse_inspect_config_default();
    size_t nl = 0, max_peaks = ic.max_peaks;
    double hw = ic.half_width_hz, floor_db = ic.floor_db, exp_end = ic.exp_end;
    int json = 0, id, ex = REB_EXIT_USAGE;
    const char *plot_dir = NULL;
    cli_parser p;
    cli_parser_init(&p, argc, argv);
    while ((id = cli_next_opt(&p, CMD, inspect_opts)) != 0) {
        if (id < 0) goto out;
        switch (id) {
        case I_HELP: help(); ex = REB_EXIT_OK; goto out;
        case I_CHANNEL:
            if (cli_parse_size(CMD, "channel", p.value, &in.channel) != 0) goto out;
            in.channel_given = 1;
            break;
        case I_VARIABLE: in.variable = p.value; break;
        case I_JSON: json = 1; break;
        case I_PLOT: plot_dir = p.value; break;
        case I_PEAKS:
            if (cli_parse_size(CMD, "peaks", p.value, &max_peaks) != 0) goto out;
            if (max_peaks < 1 || max_peaks > 1000) {
                cli_error(CMD, "--peaks %zu outside 1 .. 1000", max_peaks);
                goto out;
            }
            break;
        case I_LENGTHS:
            free(lengths);
            lengths = NULL;
            if (cli_parse_list(CMD, "lengths", p.value, &lengths, &nl) != 0) goto out;
            for (size_t i = 0; i < nl; i++)
                if (!(lengths[i] > 0.0)) {
                    cli_error(CMD, "--lengths: %g is not a positive length in s", lengths[i]);
                    goto out;
                }
            break;
        default: {
            const char *name = id == I_FS ? "fs" : id == I_HW ? "half-width" : id == I_EXP ? "exp-window" : "floor-db";
            if (cli_parse_double(CMD, name, p.value, &v) != 0) goto out;
            if (!(v > 0.0) || (id == I_EXP && v > 1.0)) {
                cli_error(CMD, "--%s must be %s (got %g)", name, id == I_EXP ? "in (0, 1]" : "> 0", v);
                goto out;
            }
            if (id == I_FS) in.fs_hz = v;
            else if (id == I_HW) hw = v;
            else if (id == I_EXP) exp_end = v;
            else floor_db = v;
            break;
        }
        }
    }
    if (p.n_positional != 2) {
        cli_error(CMD, "inspect needs exactly one PULSE file (see 'rebsim pulse --help')");
        goto out;
    }
    if (plot_dir && lengths && nl > INSPECT_PLOT_MAX) {
        cli_error(CMD, "--plot draws at most %d lengths (got %zu)", INSPECT_PLOT_MAX, nl);
        goto out;
    }
    if (json_name_ok(json, "pulse", p.positional[1])) goto out;
    if (lengths) {
        ic.lengths_s = lengths;
        ic.n_lengths = nl;
    }
    ic.max_peaks = max_peaks;
    ic.half_width_hz = hw;
    ic.floor_db = floor_db;
    ic.exp_end = exp_end;
    cli_names names;
    set_names(&names, p.positional[1], plot_dir, NULL);
    ex = run_inspect(p.positional[1], &in, &ic, json, plot_dir);
out:
    free(lengths);
    return ex;
}

/* ---- builtin */

enum { B_HELP = 1, B_FS, B_OUT };
static const cli_opt builtin_opts[] = {
    {"help", 0, B_HELP}, {"fs", 1, B_FS}, {"output", 1, B_OUT}, {NULL, 0, 0},
};

static int cmd_builtin(int argc, char **argv)
{
    double fs = builtin_fs_default(), *x = NULL, decay = 0.0;
    const char *out = NULL;
    size_t n = 0;
    int id;
    cli_parser p;
    cli_parser_init(&p, argc, argv);
    while ((id = cli_next_opt(&p, CMD, builtin_opts)) != 0) {
        if (id < 0) return REB_EXIT_USAGE;
        if (id == B_HELP) {
            help();
            return REB_EXIT_OK;
        }
        if (id == B_OUT) out = p.value;
        else if (cli_parse_double(CMD, "fs", p.value, &fs) != 0) return REB_EXIT_USAGE;
    }
    if (p.n_positional != 1) {
        cli_error(CMD, "builtin takes no file argument (use -o FILE)");
        return REB_EXIT_USAGE;
    }
    int rc = reb_pulse_builtin(fs, &x, &n);
    if (rc != REB_OK) return cli_lib_error(CMD, "--fs", rc);
    int ex = REB_EXIT_OK;
    double peak = 0.0;
    for (size_t i = 0; i < n; i++) peak = fmax(peak, fabs(x[i]));
    rc = reb_pulse_decay_time(x, n, fs, 0.0, NULL, &decay, NULL);
    if (rc != REB_OK) ex = cli_lib_error(CMD, "decay time", rc);
    else if (out) {
        /* A WAV keeps the SYNTHETIC label as its title; MAT/CSV need a short variable name. */
        reb_out_format f = REB_OUT_WAV;
        const int wav = reb_out_format_from_path(out, &f) == REB_OK && f == REB_OUT_WAV;
        ex = write_pulse(out, wav ? reb_pulse_builtin_label() : "pulse", x, n, fs);
    }
    if (ex == REB_EXIT_OK) {
        printf("%s\n%zu samples at %.9g Hz (%.6g s), peak %.4f g, decay time %.4f s\n", reb_pulse_builtin_label(),
               n, fs, (double)n / fs, peak, decay);
        if (out) printf("wrote %s\n", out);
    }
    free(x);
    return ex;
}

int cmd_pulse(int argc, char **argv)
{
    if (argc < 2) {
        cli_error(CMD, "missing subcommand: select, inspect or builtin (see 'rebsim pulse --help')");
        return REB_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        help();
        return REB_EXIT_OK;
    }
    if (strcmp(argv[1], "select") == 0) return cmd_select(argc, argv);
    if (strcmp(argv[1], "inspect") == 0) return cmd_inspect(argc, argv);
    if (strcmp(argv[1], "builtin") == 0) return cmd_builtin(argc, argv);
    cli_error(CMD, "unknown subcommand '%s' (select, inspect, builtin)", argv[1]);
    return REB_EXIT_USAGE;
}
