/* rebsim kurtogram: the fast kurtogram of a signal (Antoni 2007, include/rebsim/kurtogram.h) - the
 * map (level x frequency) and the band of largest kurtosis, optionally after cepstral
 * pre-whitening, and the STFT spectral kurtosis; results.FMT + summary.json, --plot the map.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "cli_plot.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/kurtogram.h"
#include "rebsim/prewhiten.h"
#include "rebsim/results.h"

#define CMD "kurtogram"

/* The band selection of `rebsim analyze --band auto` (analysis.h, config.band), for its envelope
 * low-pass (envelope.h's default 500 Hz): bands at least twice as wide, above it, below fs / 2.56
 * (docs/diagnose.md). */
#define DEFAULT_LP_HZ 500.0
#define USABLE_FRACTION (1.0 / 2.56)

enum { O_HELP = 1, O_OUT, O_FS, O_VARIABLE, O_CHANNEL, O_LEVELS, O_MIN_BW, O_LIMITS, O_LP, O_CRITERION, O_PREWHITEN,
       O_STFT, O_FORMAT, O_PLOT, O_QUIET };

static const cli_opt opts[] = {
    {"help", 0, O_HELP},         {"output", 1, O_OUT},     {"fs", 1, O_FS},           {"variable", 1, O_VARIABLE},
    {"channel", 1, O_CHANNEL},   {"levels", 1, O_LEVELS},  {"min-bw", 1, O_MIN_BW},   {"limits", 1, O_LIMITS},
    {"lp", 1, O_LP},             {"criterion", 1, O_CRITERION}, {"prewhiten", 0, O_PREWHITEN}, {"stft", 1, O_STFT},
    {"format", 1, O_FORMAT},     {"plot", 0, O_PLOT},      {"quiet", 0, O_QUIET},     {NULL, 0, 0},
};

static void help(void)
{
    printf("usage: rebsim kurtogram SIGNAL|DIR [--levels N] [--plot] -o OUT\n\n"
           "The fast kurtogram (Antoni, MSSP 21 (2007) 108-124): the kurtosis of the complex envelope in every\n"
           "band of the 1/3-binary filter-bank tree, levels 0, 1, 1.6, 2, ... N (a band at level k is\n"
           "fs / 2^(k+1) wide), and the band where it is largest: where a train of impacts excites a\n"
           "resonance (docs/diagnose.md). SIGNAL: any signal file (see 'rebsim analyze --help'), or a folder\n"
           "written by 'rebsim generate' (its signal.wav).\n\n"
           "options:\n"
           "  --fs HZ            sample rate (raw .f32/.f64, text without time, .mat)\n"
           "  --variable NAME    .mat variable or text column [the only one]\n"
           "  --channel N        audio channel / text column, 0-based [0; required for multi-channel audio]\n"
           "  --levels N         deepest level, 1..16 and at most log2(samples) - 7 [7, or the most allowed]\n"
           "  --criterion C      kurtosis: Antoni's, the kurtosis of each band's complex envelope [default];\n"
           "                     envelope: the kurtosis of each band's squared-envelope spectrum up to --lp\n"
           "                     (a few strong lines; finds resonances that ring longer than the time\n"
           "                     between impacts, where Antoni's criterion reads a tone; the default of\n"
           "                     'rebsim analyze --band auto' and 'rebsim diagnose')\n"
           "  --lp HZ            the envelope low-pass the band is chosen for [%g, 'rebsim analyze's]: it\n"
           "                     sets the defaults of --min-bw (2 x) and --limits (LO), and the envelope\n"
           "                     criterion's range\n"
           "  --min-bw HZ        choose among bands at least this wide [2 x --lp, so that the envelope\n"
           "                     spectrum keeps its band]; 0 = any\n"
           "  --limits LO,HI     ... with edges in LO..HI Hz [--lp,fs/2.56: above the envelope's band, below\n"
           "                     the anti-alias filter's roll-off]; HI 0 = the Nyquist frequency\n"
           "  --prewhiten        cepstral pre-whitening first (Randall & Sawalhi 2011: x -> IFFT(X / |X|))\n"
           "  --stft N           also the STFT spectral kurtosis with Hann frames of N samples, 75 %% overlap\n"
           "  --format F         h5 (default), mat, npy, csv: the arrays (results.F)\n"
           "  --plot             the map with the chosen band (plot_kurtogram.png, .svg)\n"
           "  --quiet            print nothing on success\n"
           "  -o, --output OUT   output folder (created; files replaced) - required\n\n"
           "Writes results.F (table kurtogram: one row per band with level, row, band, lo_hz, hi_hz, fc_hz,\n"
           "kurtosis; with --stft the table spectral_kurtosis) and summary.json (the chosen band, the\n"
           "selection limits, the estimator). One line: the band, its level and kurtosis.\n",
           DEFAULT_LP_HZ);
}

typedef struct {
    const char *input, *out, *variable;
    double fs, lp, min_bw, band_lo, band_hi;
    size_t channel, levels, stft;
    int channel_given, prewhiten, plot, quiet, min_bw_given, limits_given;
    reb_kurtogram_criterion criterion;
    reb_results_format fmt;
} args;

static int is_dir(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

/* The folder's meta.json says whether its pulse is the built-in SYNTHETIC one (-1: unknown). */
static int folder_synthetic(const char *dir)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/meta.json", dir);
    json_t *m = json_load_file(path, 0, NULL);
    if (!m) return -1;
    json_t *v = json_object_get(json_object_get(m, "pulse"), "synthetic");
    int s = json_is_boolean(v) ? json_is_true(v) : -1;
    json_decref(m);
    return s;
}

static int parse(int argc, char **argv, args *a)
{
    memset(a, 0, sizeof *a);
    a->lp = DEFAULT_LP_HZ;
    a->criterion = REB_KURTOGRAM_KURTOSIS;
    a->fmt = REB_RESULTS_H5;
    cli_parser ps;
    cli_parser_init(&ps, argc, argv);
    int id;
    while ((id = cli_next_opt(&ps, CMD, opts)) > 0) {
        const char *v = ps.value;
        switch (id) {
        case O_HELP: help(); return 1;
        case O_OUT: a->out = v; break;
        case O_FS: if (cli_parse_double(CMD, "fs", v, &a->fs)) return -1; break;
        case O_VARIABLE: a->variable = v; break;
        case O_CHANNEL:
            if (cli_parse_size(CMD, "channel", v, &a->channel)) return -1;
            a->channel_given = 1;
            break;
        case O_LEVELS: if (cli_parse_size(CMD, "levels", v, &a->levels)) return -1; break;
        case O_MIN_BW:
            if (cli_parse_double(CMD, "min-bw", v, &a->min_bw)) return -1;
            a->min_bw_given = 1;
            break;
        case O_LIMITS:
            if (cli_parse_limits(CMD, v, &a->band_lo, &a->band_hi)) return -1;
            a->limits_given = 1;
            break;
        case O_LP: if (cli_parse_double(CMD, "lp", v, &a->lp)) return -1; break;
        case O_CRITERION: if (cli_parse_criterion(CMD, v, &a->criterion)) return -1; break;
        case O_PREWHITEN: a->prewhiten = 1; break;
        case O_STFT: if (cli_parse_size(CMD, "stft", v, &a->stft)) return -1; break;
        case O_FORMAT:
            if (reb_results_format_parse(v, &a->fmt)) {
                cli_error(CMD, "--format: %s", reb_last_error());
                return -1;
            }
            break;
        case O_PLOT: a->plot = 1; break;
        case O_QUIET: a->quiet = 1; break;
        default: break;
        }
    }
    if (id < 0) return -1;
    if (ps.n_positional != 1) {
        cli_error(CMD, "give one signal file or folder (see 'rebsim kurtogram --help')");
        return -1;
    }
    a->input = ps.positional[0];
    if (!a->out) {
        cli_error(CMD, "missing -o/--output DIR");
        return -1;
    }
    if (!(a->lp > 0.0)) {
        cli_error(CMD, "--lp: %g Hz must be > 0", a->lp);
        return -1;
    }
    if (!a->min_bw_given) a->min_bw = 2.0 * a->lp;
    if (!a->limits_given) a->band_lo = a->lp;
    if (!(a->min_bw >= 0.0)) {
        cli_error(CMD, "--min-bw: %g Hz must be >= 0", a->min_bw);
        return -1;
    }
    if (a->levels > REB_KURTOGRAM_MAX_LEVELS) {
        cli_error(CMD, "--levels: %zu is outside 1..%u", a->levels, REB_KURTOGRAM_MAX_LEVELS);
        return -1;
    }
    return 0;
}

static void draw(cli_plot *cp, const reb_kurtogram *k, const reb_kurtogram_band *b, const double *sk, size_t nsk,
                 double sk_df, const args *a, double fs)
{
    const reb_kurtogram_config *kc = reb_kurtogram_config_get(k);
    char title[300], ptitle[200], safe[200];
    cli_plot_text(safe, sizeof safe, a->input);
    snprintf(title, sizeof title, "Fast kurtogram of %.150s%s%s", safe, a->prewhiten ? " (pre-whitened)" : "",
             a->criterion == REB_KURTOGRAM_KURTOSIS ? "" : ", envelope-spectrum criterion");
    snprintf(ptitle, sizeof ptitle, "chosen: %.0f..%.0f Hz, level %.2f, kurtosis %.3g (of bands >= %g Hz wide in %g..%g Hz)",
             b->lo_hz, b->hi_hz, b->level, b->kurtosis, kc->min_bw_hz, kc->f_lo_hz, kc->f_hi_hz > 0 ? kc->f_hi_hz : 0.5 * fs);
    reb_figure *f = cli_plot_figure(cp, sk ? 2 : 1, sk ? 1100 : 700, title);
    if (!f) return;
    reb_results_table t;
    reb_results_column cols[REB_KURTOGRAM_TABLE_COLUMNS];
    reb_kurtogram_table(k, &t, cols);
    cli_panel_kurtogram(cp, reb_figure_panel(f, 0), &t, fs, b->row, b->lo_hz, b->hi_hz,
                        a->criterion == REB_KURTOGRAM_KURTOSIS ? "Kurtosis of the complex envelope [1]"
                                                               : "Kurtosis of the squared-envelope spectrum [1]",
                        ptitle);
    if (sk) {
        reb_panel *q = reb_figure_panel(f, 1);
        char st[120];
        snprintf(st, sizeof st, "STFT spectral kurtosis, Hann frames of %zu samples (%.3g Hz bins)", a->stft, sk_df);
        cli_plot_labels(cp, q, "Frequency [Hz]", "Spectral kurtosis [1]", st);
        cli_plot_line(cp, q, 0.0, sk_df, sk, nsk, "SK", 0);
        cli_plot_ck(cp, reb_panel_add_vline(q, b->lo_hz, NULL, 3), "figure line");
        cli_plot_ck(cp, reb_panel_add_vline(q, b->hi_hz, NULL, 3), "figure line");
    }
    cli_plot_save(cp, f, "plot_kurtogram");
}

static json_t *jnum(double v) { return isfinite(v) ? json_real(v) : json_null(); }

int cmd_kurtogram(int argc, char **argv)
{
    args a;
    int pr = parse(argc, argv, &a);
    if (pr) return pr > 0 ? REB_EXIT_OK : REB_EXIT_USAGE;
    char sig_path[4200];
    int synthetic = -1;
    if (is_dir(a.input)) {
        snprintf(sig_path, sizeof sig_path, "%s/signal.wav", a.input);
        synthetic = folder_synthetic(a.input);
    } else {
        snprintf(sig_path, sizeof sig_path, "%s", a.input);
    }
    reb_read_options ro = reb_read_options_default();
    ro.fs_hz = a.fs;
    ro.variable = a.variable;
    ro.channel = a.channel;
    reb_signal sig = {NULL, 0, 0};
    if (cli_read_signal(CMD, "signal", sig_path, &ro, a.channel_given || is_dir(a.input), &sig) != 0) return REB_EXIT_FAIL;
    int code = REB_EXIT_OK, rc = REB_OK;
    const double fs = sig.fs_hz;
    reb_kurtogram *k = NULL;
    reb_prewhiten *pw = NULL;
    reb_sk *skp = NULL;
    double *x = sig.x, *sk = NULL;
    size_t nsk = 0, frames = 0;
    reb_outset *set = NULL;
    reb_results *res = NULL;
    json_t *sum = NULL;
    char *text = NULL;
    unsigned max_lv = reb_kurtogram_max_levels(sig.n);
    reb_kurtogram_config kc = reb_kurtogram_config_default(sig.n, fs);
    kc.levels = a.levels ? (unsigned)a.levels : (max_lv < 7 ? max_lv : 7);
    kc.min_bw_hz = a.min_bw;
    kc.f_lo_hz = a.band_lo;
    kc.f_hi_hz = a.limits_given ? a.band_hi : USABLE_FRACTION * fs;
    kc.criterion = a.criterion;
    kc.es_max_hz = a.lp;
    if (kc.levels == 0) {
        cli_error(CMD, "%s: %zu samples are too few for a kurtogram (at least 256)", sig_path, sig.n);
        code = REB_EXIT_FAIL;
        goto done;
    }
    if (kc.f_hi_hz > 0.5 * fs) kc.f_hi_hz = 0.0;
    if (a.prewhiten) {
        if ((rc = reb_prewhiten_create(&pw, sig.n)) || (rc = reb_prewhiten_execute(pw, x, x))) {
            code = cli_lib_error(CMD, "--prewhiten", rc);
            goto done;
        }
    }
    if ((rc = reb_kurtogram_create(&k, &kc))) {
        code = cli_lib_error(CMD, a.levels ? "--levels" : "kurtogram", rc);
        goto done;
    }
    reb_kurtogram_band b;
    if ((rc = reb_kurtogram_execute(k, x, &b))) {
        code = cli_lib_error(CMD, rc == REB_ENODATA ? "--min-bw/--limits" : sig_path, rc);
        goto done;
    }
    if (a.stft) {
        reb_sk_config sc = reb_sk_config_default(sig.n, fs, a.stft);
        nsk = a.stft / 2 + 1;
        if ((rc = reb_sk_create(&skp, &sc)) || !(sk = malloc(nsk * sizeof *sk)) ||
            (rc = reb_sk_execute(skp, x, sk, &frames))) {
            code = cli_lib_error(CMD, "--stft", rc ? rc : REB_ENOMEM);
            goto done;
        }
    }
    if ((rc = reb_outset_create(&set, a.out)) || (rc = reb_results_create(&res, set, a.fmt, "results"))) {
        code = cli_lib_error(CMD, a.out, rc);
        goto done;
    }
    reb_results_table t;
    reb_results_column cols[REB_KURTOGRAM_TABLE_COLUMNS];
    reb_kurtogram_table(k, &t, cols);
    rc = reb_results_add_table(res, &t);
    if (!rc && sk) {
        reb_results_column c1 = {"spectral_kurtosis", "1", sk};
        reb_results_table st;
        memset(&st, 0, sizeof st);
        st.name = "spectral_kurtosis";
        st.description = "STFT spectral kurtosis <|X|^4> / <|X|^2>^2 - 2 (Antoni 2006), Hann frames, 75 % overlap";
        st.n = nsk;
        st.axis_name = "f_hz";
        st.axis_unit = "Hz";
        st.axis_step = fs / (double)a.stft;
        st.n_columns = 1;
        st.columns = &c1;
        rc = reb_results_add_table(res, &st);
    }
    const char *attr_keys[6] = {"band_lo_hz", "band_hi_hz", "band_fc_hz", "band_bw_hz", "band_level", "band_kurtosis"};
    const double attr_vals[6] = {b.lo_hz, b.hi_hz, b.fc_hz, b.bw_hz, b.level, b.kurtosis};
    for (int i = 0; !rc && i < 6; i++) rc = reb_results_attr_number(res, "", attr_keys[i], attr_vals[i]);
    if (!rc) rc = reb_results_close(res);
    if (rc) {
        code = cli_lib_error(CMD, "results", rc);
        goto done;
    }
    sum = json_pack("{s:s,s:s,s:o,s:I,s:I,s:b,s:{s:o,s:o,s:o},s:{s:o,s:o,s:o,s:o,s:o,s:I,s:I,s:o},s:s}", "input", a.input,
                    "signal", sig_path, "fs_hz", jnum(fs), "samples", (json_int_t)sig.n, "levels", (json_int_t)kc.levels,
                    "prewhitened", a.prewhiten, "selection", "min_bw_hz", jnum(kc.min_bw_hz), "lo_hz", jnum(kc.f_lo_hz),
                    "hi_hz", jnum(kc.f_hi_hz > 0 ? kc.f_hi_hz : 0.5 * fs), "band", "lo_hz", jnum(b.lo_hz), "hi_hz",
                    jnum(b.hi_hz), "fc_hz", jnum(b.fc_hz), "bw_hz", jnum(b.bw_hz), "level", jnum(b.level), "row",
                    (json_int_t)b.row, "index", (json_int_t)b.band, "kurtosis", jnum(b.kurtosis), "kurtosis_definition",
                    a.criterion == REB_KURTOGRAM_KURTOSIS
                        ? "K = <|c - <c>|^4> / <|c - <c>|^2>^2 - 2 of the complex envelope c of each band of the "
                          "1/3-binary tree of the analytic signal (Antoni 2007, Eq. 5; the first 16 samples of each "
                          "band left out); the band chosen is the largest K among the bands within the selection"
                        : "K = (B + 1) / B <q^2> - 2 of the squared envelope's spectrum q (bin powers divided by the "
                          "means of their blocks of B = 32 bins, up to es_max_hz) of each band of the 1/3-binary tree "
                          "(Antoni 2007); 0 for noise on average; the band chosen is the largest K within the selection");
    if (sum) {
        json_object_set_new(sum, "criterion", json_string(a.criterion == REB_KURTOGRAM_KURTOSIS ? "kurtosis" : "envelope"));
        if (a.criterion == REB_KURTOGRAM_ENVELOPE_SPECTRUM) json_object_set_new(sum, "es_max_hz", jnum(kc.es_max_hz));
    }
    if (sum && sk) json_object_set_new(sum, "stft", json_pack("{s:I,s:I}", "window", (json_int_t)a.stft, "frames",
                                                              (json_int_t)frames));
    text = sum ? json_dumps(sum, JSON_INDENT(2) | JSON_REAL_PRECISION(12)) : NULL;
    if (!text || (rc = reb_outset_add_text(set, "summary.json", text))) {
        code = cli_lib_error(CMD, "summary.json", rc ? rc : REB_ENOMEM);
        goto done;
    }
    if (a.plot) {
        cli_plot cp;
        if (cli_plot_open(&cp, CMD, set, &code) == 0) {
            cli_plot_set_footer(&cp, synthetic, NULL, NULL, "rebsim kurtogram");
            draw(&cp, k, &b, sk, nsk, fs / (double)(a.stft ? a.stft : 1), &a, fs);
            cli_plot_close(&cp);
        }
        if (code) goto done;
    }
    if ((rc = reb_outset_commit(set))) {
        code = cli_lib_error(CMD, "commit", rc);
        goto done;
    }
    if (!a.quiet)
        printf("kurtogram: band %.6g..%.6g Hz (level %.2f, centre %.6g Hz, width %.6g Hz), kurtosis %.4g%s; "
               "wrote %s\n", b.lo_hz, b.hi_hz, b.level, b.fc_hz, b.bw_hz, b.kurtosis,
               a.prewhiten ? " (pre-whitened)" : "", a.out);
done:
    free(text);
    json_decref(sum);
    reb_results_destroy(res);
    reb_outset_destroy(set);
    reb_sk_destroy(skp);
    free(sk);
    reb_kurtogram_destroy(k);
    reb_prewhiten_destroy(pw);
    reb_signal_free(&sig);
    return code;
}
