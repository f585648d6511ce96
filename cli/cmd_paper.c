/* rebsim paper: reproduce the case study of Jablonski 2022 ("Hybrid Model of Rolling-Element
 * Bearing Vibration Signal", Energies 15, 4819) end to end: every stage of the method, the paper's
 * figures as PNG and SVG, and a report (report.md, report.html) with the key numbers beside the
 * paper's. Every number is computed first (the pulse workshop, the generator, and the library's
 * analysis pipeline, as rebsim analyze runs it: summary.json), then the figures are drawn from
 * those results. All files of one run are committed together through an output set (all or
 * nothing).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "cli.h"
#include "cli_plot.h"
#include "rebsim/analysis.h"
#include "rebsim/core.h"
#include "rebsim/error.h"
#include "rebsim/impacts.h"
#include "rebsim/io.h"
#include "rebsim/plot.h"
#include "rebsim/pulse.h"
#include "rebsim/spectrum.h"
#include "rebsim/speed.h"
#include "rebsim/synth.h"

#define CMD "paper"

#if defined(__SANITIZE_ADDRESS__)
/* LeakSanitizer: fontconfig (loaded by PLplot's cairo driver through pango) keeps its font
 * configuration in process-global caches that it never frees; those are not rebsim's leaks.
 * LSan reads this hook from the executable (sanitizer interface, see lsan_interface.h). */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libfontconfig.so\n";
}
#endif

/* ---- growing text buffer ------------------------------------------------------------------- */

typedef struct {
    char *s;
    size_t len, cap;
    int failed;
} sbuf;

static void sb_vprintf(sbuf *b, const char *fmt, va_list ap)
{
    if (b->failed) return;
    va_list ap2;
    va_copy(ap2, ap);
    int need = vsnprintf(NULL, 0, fmt, ap2);
    va_end(ap2);
    if (need < 0) {
        b->failed = 1;
        return;
    }
    if (b->len + (size_t)need + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->len + (size_t)need + 1) cap *= 2;
        char *s = realloc(b->s, cap);
        if (!s) {
            b->failed = 1;
            return;
        }
        b->s = s;
        b->cap = cap;
    }
    (void)vsnprintf(b->s + b->len, b->cap - b->len, fmt, ap);
    b->len += (size_t)need;
}

static void sb_printf(sbuf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void sb_printf(sbuf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    sb_vprintf(b, fmt, ap);
    va_end(ap);
}

/* Text with the HTML specials escaped. */
static void sb_html(sbuf *b, const char *s)
{
    for (; *s; s++) {
        if (*s == '<') sb_printf(b, "&lt;");
        else if (*s == '>') sb_printf(b, "&gt;");
        else if (*s == '&') sb_printf(b, "&amp;");
        else sb_printf(b, "%c", *s);
    }
}

/* ---- parameters and results ------------------------------------------------------------------ */

typedef struct {
    double fs_hz;
    double duration_s;
    reb_speed_config speed;
    double order;      /* BPFO of the paper's case, impacts per revolution */
    double jitter;     /* relative std of each impact interval */
    uint64_t seed;
    const char *pulse_path;
    const char *recording_path;
    double fs_in_hz;   /* rate of a raw pulse/recording file; 0 = from the file */
    size_t channel;    /* channel of a multi-channel pulse or recording (--channel) */
    int channel_given;
    const char *variable; /* .mat variable or text column (--variable) */
} params;

#define PAPER_H 5 /* harmonics of the fault order reported: the smearing grows with h (Sec. 3.2.5) */

/* The report's numbers: the generator's (impacts, speed), the pulse workshop's (hits, decay) and
 * the analysis pipeline's (everything of Sec. 3), all computed before the first figure. */
typedef struct {
    size_t n_impacts;
    double mean_period_s;
    double mask_resolution_hz;
    double speed_min_hz, speed_max_hz, speed_mean_hz, fluctuation_pct;
    double decay_s;
    int decayed;
    size_t n_shaft_markers, n_bearing_markers, n_pregen_markers;
    double err_rms_hz[3];
    int have_err;
    double peak_order[3], sharpness[3]; /* envelope order spectra: pre-generated, shaft, bearing-rate */
    int above_floor[3];                 /* the 1x peak stands above the band's noise floor */
    double sharp_h[3][PAPER_H];         /* sharpness of the fault order's harmonics 1x-5x, per set */
    int above_h[3][PAPER_H];
    size_t n_h[3];
    int have_order;
    double amp_min, amp_max;            /* the FRF amplitude law over the impacts (Fig. 12) */
    double amp_at_min, amp_at_max;      /* H(f) / H(f_mean) at the lowest and highest speed */
    double hz_peak_order, hz_sharpness; /* the envelope spectrum in Hz, read in shaft orders */
    int have_hz_sharp, hz_above_floor;
    size_t n_hits, chosen_hit;
    int have_hits;
} numbers;

typedef struct {
    size_t n;
    double *sig, *sig_const, *marker, *speed_hz;
    reb_impact *imp;
    size_t n_imp;
    const double *frf;
    size_t frf_bins;
    double frf_df;
} hybrid;

/* The data of every figure, computed (with the numbers) before any is drawn. */
typedef struct {
    double *pulse;
    size_t n_pulse;
    /* Fig. 3: the hit recording (measured, at its own rate rec_fs, or simulated from the built-in
     * pulse), its hits and the chosen one cut by reb_pulse_select, as rebsim pulse select cuts it
     * (with a measured recording, resampled to the run's rate, the base pulse) */
    double *rec;
    size_t n_rec;
    double rec_fs;
    double rec_full_scale;
    char rec_what[400];
    int rec_gives_pulse;
    reb_pulse_selection sel;
    /* Fig. 4: the chosen hit in the recording from the cut's start up to the next hit (DC removed,
     * at rec_fs), or the pulse (at the run's rate) */
    double *decay_rec;
    size_t decay_rec_n;
    double decay_noise_rms;
    /* Fig. 6: spectra of the pulse trimmed to 0.5, 0.2, 0.05, 0.01 s */
    double *trim_amp[4];
    size_t trim_n[4];
    /* Figs. 9-13: the generator */
    reb_speed *sp;
    reb_synth *syn;
    hybrid h;
    double t_first_rev; /* end of the first shaft revolution (Fig. 17) */
    /* Figs. 14-21: the analysis of the hybrid signal, tables retained */
    reb_pipeline *pl;
    double *imp_t;
} data;

typedef struct {
    const params *pa;
    reb_outset *set;
    cli_plot plot;      /* figures into the output set (cli_plot.h) */
    int rc;             /* first failure: REB_EXIT_FAIL after printing */
    sbuf figs_md, figs_html;
    sbuf missing;       /* "fig N (reason)" list */
    int synthetic;      /* 1 = built-in synthetic pulse */
    char provenance[1024];
    /* y-axis labels: "g" for the built-in pulse, the file's own unit otherwise */
    char yl_acc[64], yl_db[64], yl_rms[80], yl_frf[80], yl_env[64], yl_amp[64];
    numbers num;
    char warn[CLI_PULSE_WARNINGS_MAX][400]; /* the base pulse's warnings (stderr and the report) */
    size_t n_warn;
} paper;

/* The three marker sets of the paper, in the order of numbers' arrays. */
static const char *const set_label[3] = {"pregenerated", "shaft", "bearing"};
static const char *const set_name[3] = {"pre-generated markers", "shaft markers", "bearing-rate markers"};

static int fail_lib(paper *P, const char *what, int code)
{
    return cli_plot_fail(&P->plot, what, code);
}

static int fail_oom(paper *P)
{
    cli_error(CMD, "out of memory");
    return P->rc = REB_EXIT_FAIL;
}

static void set_units(paper *P, const char *u)
{
    snprintf(P->yl_acc, sizeof P->yl_acc, "%s [%s]", P->synthetic ? "Acceleration" : "Response", u);
    snprintf(P->yl_db, sizeof P->yl_db, "Amplitude [dB re 1 %s]", u);
    snprintf(P->yl_rms, sizeof P->yl_rms, "RMS envelope [dB re 1 %s] (10 ms windows)", u);
    snprintf(P->yl_frf, sizeof P->yl_frf, "|H(f)| of the base pulse [%s]", u);
    snprintf(P->yl_env, sizeof P->yl_env, "Envelope [%s]", u);
    snprintf(P->yl_amp, sizeof P->yl_amp, "Amplitude [%s]", u);
}

static void note_missing(paper *P, int fig, const char *reason)
{
    sb_printf(&P->missing, "- Figure %d: not produced (%s)\n", fig, reason);
}

/* A retained table of the analysis: top level (set NULL) or of a marker set. */
static const reb_results_table *tab(const data *D, const char *set, const char *name)
{
    char group[64];
    snprintf(group, sizeof group, "marker_sets/%s", set ? set : "");
    return reb_pipeline_table_find(D->pl, set ? group : NULL, name);
}

/* ==== stage 1: the numbers ===================================================================== */

/* ---- the base pulse and the hit recording (Sec. 2.2, Fig. 3) ---- */

/* A hit recording made from the built-in pulse, for Fig. 3 when no measured recording is given:
 * four hits at 0.3, 1.1, 1.9, 2.7 s scaled 0.55, 1.25, 0.8 and 1.04 (the built-in peak is 50 g),
 * clipped at the +/- 55 g ADC range (so the second one saturates), on 1 mg RMS Gaussian noise. */
static double *simulated_recording(const double *pulse, size_t n_pulse, double fs, uint64_t seed, size_t *n)
{
    static const double at_s[4] = {0.3, 1.1, 1.9, 2.7}, scale[4] = {0.55, 1.25, 0.8, 1.04};
    size_t len = (size_t)lround(3.4 * fs);
    double *x = malloc(len * sizeof *x);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    if (!x || !r) {
        free(x);
        if (r) gsl_rng_free(r);
        return NULL;
    }
    gsl_rng_set(r, (unsigned long)(seed ^ 0x5DEECE66DULL));
    for (size_t i = 0; i < len; i++) x[i] = gsl_ran_gaussian_ziggurat(r, 0.001);
    gsl_rng_free(r);
    for (size_t k = 0; k < 4; k++) {
        size_t s0 = (size_t)lround(at_s[k] * fs);
        for (size_t i = 0; i < n_pulse && s0 + i < len; i++) x[s0 + i] += scale[k] * pulse[i];
    }
    for (size_t i = 0; i < len; i++) {
        if (x[i] > REB_PULSE_BUILTIN_FULL_SCALE_G) x[i] = REB_PULSE_BUILTIN_FULL_SCALE_G;
        if (x[i] < -REB_PULSE_BUILTIN_FULL_SCALE_G) x[i] = -REB_PULSE_BUILTIN_FULL_SCALE_G;
    }
    *n = len;
    return x;
}

/* Find, rate and choose the hits of D->rec (at D->rec_fs) and cut the chosen one: reb_pulse_select
 * with its defaults, the very procedure of rebsim pulse select (0.5 ms pre-trigger, to the decay, DC
 * removed). With rec_gives_pulse the cut, resampled to the run's rate fs, is the base pulse (the
 * same samples as `rebsim pulse select REC -o P.mat` read back by --pulse P.mat) and Fig. 4
 * measures the decay on the hit in the recording. */
static int select_hit(paper *P, data *D, double fs)
{
    reb_pulse_select_config sc = reb_pulse_select_config_default(D->rec_fs);
    sc.hits.full_scale = D->rec_full_scale;
    int rc = reb_pulse_select(D->rec, D->n_rec, NULL, &sc, &D->sel);
    if (rc) return fail_lib(P, "selecting the hit", rc);
    const reb_pulse_selection *s = &D->sel;
    P->num.n_hits = s->n_hits;
    P->num.chosen_hit = s->chosen;
    P->num.have_hits = 1;
    if (!D->rec_gives_pulse) return 0;
    if ((rc = reb_resample(s->pulse, s->n_pulse, D->rec_fs, fs, &D->pulse, &D->n_pulse)))
        return fail_lib(P, "resampling the chosen hit", rc);
    P->n_warn = cli_pulse_warnings(s, D->rec_fs, P->warn);
    const size_t s0 = (size_t)llround(s->start_s * D->rec_fs);
    const size_t s1 = s->chosen + 1 < s->n_hits ? s->hits[s->chosen + 1].onset : D->n_rec;
    D->decay_rec = s1 > s0 ? malloc((s1 - s0) * sizeof *D->decay_rec) : NULL;
    if (D->decay_rec) { /* without memory, Fig. 4 falls back to the cut pulse */
        for (size_t i = s0; i < s1; i++) D->decay_rec[i - s0] = D->rec[i] - s->stats.dc;
        D->decay_rec_n = s1 - s0;
        D->decay_noise_rms = s->stats.noise_rms;
    }
    return 0;
}

static int read_input(paper *P, const params *pa, const char *path, reb_signal *sig)
{
    reb_read_options ro = reb_read_options_default();
    ro.fs_hz = pa->fs_in_hz;
    ro.channel = pa->channel;
    ro.variable = pa->variable;
    if (cli_read_signal(CMD, "input file", path, &ro, pa->channel_given, sig) != 0) P->rc = REB_EXIT_FAIL;
    return P->rc;
}

/* The base pulse: a file (--pulse, resampled to the run's rate), the chosen hit of a recording
 * (--recording: cut at the recording's rate, then resampled) or the built-in SYNTHETIC pulse; the
 * hit recording of Fig. 3, measured or simulated with the built-in pulse. */
static int compute_pulse(paper *P, const params *pa, data *D)
{
    char tail[64];
    snprintf(tail, sizeof tail, "rebsim paper, seed %llu", (unsigned long long)pa->seed);
    if (pa->pulse_path || pa->recording_path) {
        const char *path = pa->pulse_path ? pa->pulse_path : pa->recording_path;
        reb_signal sig = {NULL, 0, 0.0};
        if (read_input(P, pa, path, &sig)) return P->rc;
        P->synthetic = 0;
        set_units(P, "unit of the file");
        cli_plot_set_footer(&P->plot, 0, pa->pulse_path ? "file" : "chosen hit of", path, tail);
        char chan[64] = "";
        if (pa->channel_given) snprintf(chan, sizeof chan, ", channel %zu", pa->channel);
        if (pa->pulse_path) {
            int rc = reb_resample(sig.x, sig.n, sig.fs_hz, pa->fs_hz, &D->pulse, &D->n_pulse);
            snprintf(P->provenance, sizeof P->provenance, "read from the file %s%s%s%s (%g Hz, used as given%s)", path,
                     chan, pa->variable ? ", variable " : "", pa->variable ? pa->variable : "", sig.fs_hz,
                     sig.fs_hz != pa->fs_hz ? ", resampled to the run's rate" : "");
            reb_signal_free(&sig);
            if (rc) return fail_lib(P, "resampling the pulse", rc);
            note_missing(P, 3, "the pulse was given directly with --pulse: no hit recording");
            return 0;
        }
        D->rec = sig.x;
        D->n_rec = sig.n;
        D->rec_fs = sig.fs_hz;
        D->rec_full_scale = 0.0;
        D->rec_gives_pulse = 1;
        snprintf(D->rec_what, sizeof D->rec_what, "hit recording %.300s%s", path, chan);
        if (select_hit(P, D, pa->fs_hz)) return P->rc;
        snprintf(P->provenance, sizeof P->provenance,
                 "measured: hit %zu of %zu chosen from the recording %s%s%s%s (%g Hz), cut by reb_pulse_select as "
                 "rebsim pulse select cuts it (%g ms before its onset to its decay, DC removed)%s",
                 P->num.chosen_hit + 1, P->num.n_hits, path, chan, pa->variable ? ", variable " : "",
                 pa->variable ? pa->variable : "", D->rec_fs, 1e3 * reb_pulse_select_config_default(1.0).pre_trigger_s,
                 D->rec_fs != pa->fs_hz ? ", then resampled to the run's rate" : "");
        return 0;
    }
    int rc = reb_pulse_builtin(pa->fs_hz, &D->pulse, &D->n_pulse);
    if (rc) return fail_lib(P, "built-in pulse", rc);
    P->synthetic = 1;
    set_units(P, "g");
    snprintf(P->provenance, sizeof P->provenance, "built-in SYNTHETIC pulse - %s", reb_pulse_builtin_label());
    cli_plot_set_footer(&P->plot, 1, NULL, NULL, tail);
    if (!(D->rec = simulated_recording(D->pulse, D->n_pulse, pa->fs_hz, pa->seed, &D->n_rec))) return fail_oom(P);
    D->rec_fs = pa->fs_hz;
    D->rec_full_scale = REB_PULSE_BUILTIN_FULL_SCALE_G;
    snprintf(D->rec_what, sizeof D->rec_what, "SIMULATED recording (built-in SYNTHETIC pulse)");
    return select_hit(P, D, pa->fs_hz);
}

/* base_pulse.mat: the base pulse of the run at the run's rate, every double as used (MATLAB v5,
 * with fs_hz), so that `rebsim generate --pulse DIR/base_pulse.mat` and any other route can take
 * the very same samples; the built-in one is named synthetic_pulse. */
static int write_base_pulse(paper *P, const data *D, double fs)
{
    reb_writer *w = NULL;
    int rc = reb_outset_add_writer(P->set, &w, "base_pulse.mat", REB_OUT_MAT, P->synthetic ? "synthetic_pulse" : "pulse",
                                   fs, 1);
    if (!rc) rc = reb_writer_write(w, D->pulse, D->n_pulse);
    return rc ? fail_lib(P, "base_pulse.mat", rc) : 0;
}

/* The decay time (Fig. 4) and the spectra of the trimmed pulses (Fig. 6). */
static int compute_pulse_numbers(paper *P, data *D, double fs)
{
    static const double len_s[4] = {0.5, 0.2, 0.05, 0.01};
    reb_decay_config dc = reb_decay_config_default();
    const double *x = D->decay_rec ? D->decay_rec : D->pulse;
    size_t n = D->decay_rec ? D->decay_rec_n : D->n_pulse;
    double noise = D->decay_rec ? D->decay_noise_rms : P->synthetic ? 0.001 : 0.0; /* built-in: 1 mg RMS noise */
    D->decay_noise_rms = noise;
    int rc = reb_pulse_decay_time(x, n, D->decay_rec ? D->rec_fs : fs, noise, &dc, &P->num.decay_s, &P->num.decayed);
    if (rc) return fail_lib(P, "decay time of the pulse", rc);
    for (size_t k = 0; k < 4; k++) {
        size_t m = (size_t)lround(len_s[k] * fs);
        if (m > D->n_pulse) m = D->n_pulse;
        D->trim_n[k] = m;
        if (!(D->trim_amp[k] = malloc((m / 2 + 1) * sizeof *D->trim_amp[k]))) return fail_oom(P);
        if ((rc = reb_spectrum_amplitude(D->pulse, m, REB_WINDOW_NONE, D->trim_amp[k])))
            return fail_lib(P, "spectrum of a trimmed pulse", rc);
    }
    return 0;
}

/* ---- the generator (Sec. 2.3-2.4) ---- */

static reb_gen_config gen_config(const params *pa, reb_amp_mode amp)
{
    reb_gen_config g = reb_gen_config_default();
    g.fs_hz = pa->fs_hz;
    g.duration_s = pa->duration_s;
    g.speed = pa->speed;
    g.impacts.order = pa->order;
    g.impacts.jitter = pa->jitter;
    g.impacts.start_phase = 0.0;
    g.impacts.seed = pa->seed;
    g.amp = amp;
    return g;
}

/* The generator twice: constant amplitude (Fig. 11) and the FRF amplitude law (the hybrid
 * signal); the speed's range and the impacts' count and mean period. */
static int compute_generate(paper *P, const params *pa, data *D)
{
    hybrid *h = &D->h;
    int rc = reb_speed_create(&D->sp, &pa->speed, pa->duration_s);
    if (rc) return fail_lib(P, "speed profile", rc);
    reb_gen_config g1 = gen_config(pa, REB_AMP_NONE), g2 = gen_config(pa, REB_AMP_FRF);
    reb_synth *s1 = NULL;
    if ((rc = reb_synth_create(&s1, &g1, D->pulse, D->n_pulse))) return fail_lib(P, "generator (constant amplitude)", rc);
    if ((rc = reb_synth_create(&D->syn, &g2, D->pulse, D->n_pulse))) {
        reb_synth_destroy(s1);
        return fail_lib(P, "generator", rc);
    }
    h->n = reb_synth_length(D->syn);
    size_t cap = h->n + 1;
    h->sig = malloc(h->n * sizeof *h->sig);
    h->sig_const = malloc(h->n * sizeof *h->sig_const);
    h->marker = malloc(h->n * sizeof *h->marker);
    h->speed_hz = malloc(h->n * sizeof *h->speed_hz);
    h->imp = malloc(cap * sizeof *h->imp);
    if (!h->sig || !h->sig_const || !h->marker || !h->speed_hz || !h->imp) {
        reb_synth_destroy(s1);
        return fail_oom(P);
    }
    size_t dummy = 0;
    rc = reb_synth_run(s1, h->sig_const, NULL, NULL, NULL, 0, &dummy);
    reb_synth_destroy(s1);
    if (rc) return fail_lib(P, "generating (constant amplitude)", rc);
    if ((rc = reb_synth_run(D->syn, h->sig, h->marker, h->speed_hz, h->imp, cap, &h->n_imp)))
        return fail_lib(P, "generating the hybrid signal", rc);
    h->frf = reb_synth_frf(D->syn, &h->frf_bins, &h->frf_df);
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < h->n; i++) {
        lo = fmin(lo, h->speed_hz[i]);
        hi = fmax(hi, h->speed_hz[i]);
    }
    numbers *u = &P->num;
    u->speed_min_hz = lo;
    u->speed_max_hz = hi;
    u->speed_mean_hz = reb_speed_mean_hz(D->sp);
    u->fluctuation_pct = 100.0 * (hi - lo) / u->speed_mean_hz;
    size_t m = h->n_imp;
    u->n_impacts = m;
    u->mean_period_s = m > 1 ? (h->imp[m - 1].t_s - h->imp[0].t_s) / (double)(m - 1) : NAN;
    u->amp_min = INFINITY;
    u->amp_max = -INFINITY;
    for (size_t i = 0; i < m; i++) {
        u->amp_min = fmin(u->amp_min, h->imp[i].amplitude);
        u->amp_max = fmax(u->amp_max, h->imp[i].amplitude);
    }
    u->amp_at_min = reb_synth_amplitude_at(D->syn, lo);
    u->amp_at_max = reb_synth_amplitude_at(D->syn, hi);
    if ((rc = reb_speed_time_at_angle(D->sp, 1.0, 0.0, &D->t_first_rev))) return fail_lib(P, "first revolution", rc);
    return 0;
}

/* ---- the analysis (Sec. 3): the library's pipeline, as rebsim analyze runs it ---- */

static int compute_analysis(paper *P, const params *pa, data *D)
{
    const hybrid *h = &D->h;
    reb_pipeline_config cfg = reb_pipeline_config_default(pa->fs_hz);
    cfg.fault.order = pa->order;
    cfg.retain = 1; /* the figures are drawn from the tables */
    cfg.cancel = cli_cancel; /* SIGINT/SIGTERM: stop at the next stage */
    cfg.arrays = REB_PIPELINE_ENVELOPE | REB_PIPELINE_ORDER_SIGNAL | REB_PIPELINE_MARKER_WAVE;
    if (!(D->imp_t = malloc((h->n_imp ? h->n_imp : 1) * sizeof *D->imp_t))) return fail_oom(P);
    for (size_t i = 0; i < h->n_imp; i++) D->imp_t[i] = h->imp[i].t_s;
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = h->sig;
    in.n = h->n;
    in.unit = P->synthetic ? "g" : "";
    in.marker_array = h->marker;            /* Sec. 3.2.1: the generator's phase marker */
    in.speed_hz = in.true_speed_hz = h->speed_hz; /* Formulas 3 and 4, and the truth of Fig. 19 */
    in.impact_times_s = D->imp_t;
    in.n_impacts = h->n_imp;
    in.pulse = D->pulse;
    in.n_pulse = D->n_pulse;
    int rc = reb_pipeline_create(&D->pl, &cfg);
    if (!rc) rc = reb_pipeline_run(D->pl, &in);
    if (rc) return fail_lib(P, "analysis", rc);
    const reb_pipeline_report *R = reb_pipeline_report_get(D->pl);
    numbers *u = &P->num;
    u->mask_resolution_hz = R->has_mask ? R->mask_resolution_hz : NAN;
    for (size_t k = 0; k < R->n_sets; k++) {
        const reb_pipeline_set *S = &R->sets[k];
        int j = S->kind == REB_SET_PREGENERATED ? 0 : S->kind == REB_SET_SHAFT ? 1 : S->kind == REB_SET_BEARING ? 2 : -1;
        if (j < 0) continue;
        size_t *cnt[3] = {&u->n_pregen_markers, &u->n_shaft_markers, &u->n_bearing_markers};
        *cnt[j] = S->markers;
        if (S->has_speed_error) {
            u->err_rms_hz[j] = S->speed_rms_error_hz;
            u->have_err = 1;
        }
        if (S->n_fault_orders) {
            u->peak_order[j] = S->fault_orders[0].peak;
            u->sharpness[j] = S->fault_orders[0].sharpness;
            u->above_floor[j] = S->fault_orders[0].above_floor;
            u->n_h[j] = S->n_fault_orders < PAPER_H ? S->n_fault_orders : PAPER_H;
            for (size_t hh = 0; hh < u->n_h[j]; hh++) {
                u->sharp_h[j][hh] = S->fault_orders[hh].sharpness;
                u->above_h[j][hh] = S->fault_orders[hh].above_floor;
            }
            u->have_order = 1;
        }
    }
    /* the Hz envelope spectrum's fundamental, read in shaft orders */
    if (R->envelope.n_lines && isfinite(R->envelope.lines[0].sharpness)) {
        u->hz_peak_order = R->envelope.lines[0].sharpness_peak / R->mean_shaft_hz;
        u->hz_sharpness = R->envelope.lines[0].sharpness;
        u->have_hz_sharp = 1;
        u->hz_above_floor = R->envelope.lines[0].above_floor;
    }
    char *summary = NULL;
    if ((rc = reb_pipeline_summary_json(D->pl, "{\"signal\": \"the hybrid signal of rebsim paper\"}", &summary)) ||
        (rc = reb_outset_add_text(P->set, "summary.json", summary))) {
        reb_free(summary);
        return fail_lib(P, "summary.json", rc);
    }
    reb_free(summary);
    return 0;
}

static void data_free(data *D)
{
    free(D->pulse);
    free(D->rec);
    reb_pulse_selection_free(&D->sel);
    free(D->decay_rec);
    for (size_t k = 0; k < 4; k++) free(D->trim_amp[k]);
    reb_synth_destroy(D->syn);
    reb_speed_destroy(D->sp);
    free(D->h.sig);
    free(D->h.sig_const);
    free(D->h.marker);
    free(D->h.speed_hz);
    free(D->h.imp);
    reb_pipeline_destroy(D->pl);
    free(D->imp_t);
}

/* ==== stage 2: the figures ===================================================================== */

/* Write figure `num` as <name>.png and <name>.svg, list it in the report, destroy it. */
static void save_fig(paper *P, reb_figure *f, int num, const char *name, const char *caption)
{
    if (cli_plot_save(&P->plot, f, name) != 0) return;
    char png[256], svg[256];
    snprintf(png, sizeof png, "%s.png", name);
    snprintf(svg, sizeof svg, "%s.svg", name);
    sb_printf(&P->figs_md, "### Figure %d\n\n![Figure %d](%s)\n\n%s ([SVG](%s))\n\n", num, num, png, caption, svg);
    sb_printf(&P->figs_html, "<figure id=\"fig%d\"><img src=\"%s\" alt=\"Figure %d\" width=\"1200\">\n"
                             "<figcaption><b>Figure %d.</b> ", num, png, num, num);
    sb_html(&P->figs_html, caption);
    sb_printf(&P->figs_html, " (<a href=\"%s\">SVG</a>)</figcaption></figure>\n", svg);
}

static void fig_hits(paper *P, const data *D)
{
    if (!D->rec) return;
    const reb_pulse_selection *s = &D->sel;
    reb_figure *f = cli_fig_hits(&P->plot, "Fig. 3 - Hits of the recording and the chosen one", D->rec_what, D->rec,
                                 D->n_rec, D->rec_fs, s->hits, s->n_hits, s->chosen, s->pulse, s->n_pulse, s->start_s,
                                 "chosen hit, DC removed", P->yl_acc);
    cli_hits_full_scale(&P->plot, f, D->rec_full_scale);
    char cap[900];
    snprintf(cap, sizeof cap,
             "%s: %zu hits found (onset where the envelope jumps above the noise floor and the lagged "
             "maximum); hit %zu is chosen as the one covering the largest part of the range without "
             "saturating.%s",
             D->rec_what, s->n_hits, P->num.chosen_hit + 1,
             D->rec_gives_pulse ? " The cut hit is the base pulse of this run."
                                : " This recording is SIMULATED from the built-in SYNTHETIC pulse (four scaled copies on "
                                  "1 mg noise, clipped at the +/- 55 g ADC range) to show the selection; the base "
                                  "pulse of the run is the built-in pulse itself.");
    save_fig(P, f, 3, "fig03_hits", cap);
}

static void fig_decay(paper *P, const data *D, double fs_run)
{
    const double fs = D->decay_rec ? D->rec_fs : fs_run;
    reb_decay_config dc = reb_decay_config_default();
    char title[160];
    if (D->decay_rec) {
        /* the pulse is cut at the decay measured in the recording, so the cut alone ends at its
         * threshold: show the hit as the recording has it, against the recording's noise */
        snprintf(title, sizeof title, "Fig. 4 - Decay of the chosen hit (the base pulse is cut at %.3f s)",
                 (double)D->sel.n_pulse / fs);
    } else {
        snprintf(title, sizeof title, "Fig. 4 - Decay of the base pulse");
    }
    double decay_s = 0.0; /* the figure's own reading of the same function: the report's number */
    int decayed = 0;
    reb_figure *f = cli_fig_decay(&P->plot, title, D->decay_rec ? D->decay_rec : D->pulse,
                                  D->decay_rec ? D->decay_rec_n : D->n_pulse, fs, D->decay_noise_rms, P->yl_rms, &decay_s,
                                  &decayed);
    char cap[512];
    snprintf(cap, sizeof cap,
             "Decay of the %s: RMS envelope over 10 ms windows in dB; the decay time "
             "(%.3f s%s) is where the envelope falls for good below max - %g dB or %g x the noise RMS.",
             D->decay_rec ? "chosen hit in the recording (to the next hit or the end)" : "base pulse", P->num.decay_s,
             P->num.decayed ? "" : ", not decayed within the record", dc.drop_db, dc.noise_factor);
    save_fig(P, f, 4, "fig04_decay", cap);
}

static void fig_trimmed(paper *P, const data *D, double fs)
{
    static const double len_s[4] = {0.5, 0.2, 0.05, 0.01};
    reb_figure *f5 = cli_plot_figure(&P->plot, 4, 1100, "Fig. 5 - The base pulse trimmed to 0.5, 0.2, 0.05 and 0.01 s");
    reb_figure *f6 = cli_plot_figure(&P->plot, 4, 1100, "Fig. 6 - Amplitude spectra of the trimmed pulses");
    /* one dB axis for the four panels (the largest bin of them all, 100 dB down), so that the level
     * change with the length reads off the axis instead of each panel scaling itself */
    double top = 0.0;
    for (size_t k = 0; k < 4; k++)
        for (size_t i = 0; i < D->trim_n[k] / 2 + 1; i++) top = fmax(top, fabs(D->trim_amp[k][i]));
    const double top_db = top > 0.0 ? 20.0 * log10(top) : 0.0;
    for (size_t k = 0; k < 4 && f5 && f6 && !P->rc; k++) {
        size_t m = D->trim_n[k];
        char title[128], lab[64];
        snprintf(title, sizeof title, "trimmed to %g s (%zu samples)", len_s[k], m);
        reb_panel *p = reb_figure_panel(f5, k);
        cli_plot_labels(&P->plot, p, "Time [s]", P->yl_acc, title);
        cli_plot_line(&P->plot, p, 0.0, 1.0 / fs, D->pulse, m, NULL, 0);
        snprintf(title, sizeof title, "%g s: resolution %g Hz", len_s[k], fs / (double)m);
        snprintf(lab, sizeof lab, "%g Hz bins", fs / (double)m);
        cli_panel_spectrum(&P->plot, reb_figure_panel(f6, k), D->trim_amp[k], m / 2 + 1, fs / (double)m, lab, title,
                           P->yl_db, m < 1000 ? REB_STYLE_LINE_MARKERS : REB_STYLE_LINE);
        if (top > 0.0) cli_plot_ck(&P->plot, reb_panel_set_ylim(reb_figure_panel(f6, k), top_db - 100.0, top_db + 5.0), "ylim");
    }
    save_fig(P, f5, 5, "fig05_trimmed",
             "The base pulse trimmed to 0.5, 0.2, 0.05 and 0.01 s (Sec. 2.3: a pulse is trimmed to its "
             "impact period).");
    save_fig(P, f6, 6, "fig06_trimmed_spectra",
             "One-sided amplitude spectra (no window) of the trimmed pulses, on one dB axis: the resolution fs/n "
             "coarsens from 2 Hz to 100 Hz as the pulse gets shorter, and the level rises (the one-sided "
             "amplitude 2|X|/n of a decaying pulse grows as n shrinks to its ringing time).");
}

static void fig_pulse(paper *P, const data *D, double fs)
{
    const double *pulse = D->pulse;
    size_t n = D->n_pulse;
    reb_figure *f = cli_plot_figure(&P->plot, 1, 600, "Fig. 7 - The base pulse");
    if (f) {
        reb_panel *p = reb_figure_panel(f, 0);
        cli_plot_labels(&P->plot, p, "Time [s]", P->yl_acc, NULL);
        cli_plot_line(&P->plot, p, 0.0, 1.0 / fs, pulse, n, P->synthetic ? "built-in SYNTHETIC pulse" : "base pulse", 0);
    }
    char cap[1600];
    snprintf(cap, sizeof cap, "The base pulse, %zu samples at %g Hz (%.3f s). %s", n, fs, (double)n / fs,
             P->provenance);
    save_fig(P, f, 7, "fig07_pulse", cap);
    f = cli_plot_figure(&P->plot, 1, 600, "Fig. 8 - The base pulse, first 20 ms");
    if (f) {
        reb_panel *p = reb_figure_panel(f, 0);
        cli_plot_labels(&P->plot, p, "Time [s]", P->yl_acc, NULL);
        size_t m = (size_t)lround(0.02 * fs);
        if (m > n) m = n;
        reb_series_opts o = cli_plot_opts("samples", 0, REB_STYLE_LINE_MARKERS);
        o.marker_scale = 0.5;
        cli_plot_ck(&P->plot, reb_panel_add_series_uniform(p, 0.0, 1.0 / fs, pulse, m, &o), "series");
    }
    save_fig(P, f, 8, "fig08_pulse_zoom", "The first 20 ms of the base pulse, every sample marked.");
}

static void fig_speed(paper *P, const data *D, double fs)
{
    reb_figure *f = cli_plot_figure(&P->plot, 1, 600, "Fig. 9 - Shaft speed profile");
    cli_series s = {D->h.speed_hz, D->h.n, 0.0, 1.0 / fs};
    if (f) cli_panel_speed(&P->plot, reb_figure_panel(f, 0), &s, P->num.speed_mean_hz);
    char cap[512];
    snprintf(cap, sizeof cap,
             "Shaft speed: %g rpm with sinusoidal FM of +/- %g Hz at %g Hz, from %.1f to %.1f rpm "
             "(fluctuation (max - min) / mean = %.1f %%).",
             60.0 * P->pa->speed.shaft_hz, P->pa->speed.fm_amp_hz, P->pa->speed.fm_rate_hz, 60.0 * P->num.speed_min_hz,
             60.0 * P->num.speed_max_hz, P->num.fluctuation_pct);
    save_fig(P, f, 9, "fig09_speed", cap);
}

static void fig_impact_rate(paper *P, const data *D, double fs)
{
    const hybrid *h = &D->h;
    size_t m = h->n_imp;
    reb_figure *f = m > 1 ? cli_plot_figure(&P->plot, 1, 600, "Fig. 10 - Instantaneous impact frequency") : NULL;
    cli_series s = {h->speed_hz, h->n, 0.0, 1.0 / fs};
    if (f) cli_panel_impact_rate(&P->plot, reb_figure_panel(f, 0), &s, P->pa->order, P->pa->jitter, h->imp, m);
    char cap[512];
    snprintf(cap, sizeof cap,
             "Instantaneous impact frequency: the characteristic order %g times the shaft speed, and the "
             "reciprocal of each of the %zu generated impact intervals (jitter %g %%, seed %llu).",
             P->pa->order, m, 100.0 * P->pa->jitter, (unsigned long long)P->pa->seed);
    save_fig(P, f, 10, "fig10_impact_rate", cap);
}

static void fig_variable_period(paper *P, const data *D, double fs)
{
    const hybrid *h = &D->h;
    reb_figure *f = cli_plot_figure(&P->plot, 2, 900, "Fig. 11 - Pulses of variable period at constant amplitude");
    if (f) {
        reb_panel *p = reb_figure_panel(f, 0);
        cli_plot_labels(&P->plot, p, "Time [s]", P->yl_acc, "whole signal (amplitude law off)");
        cli_plot_line(&P->plot, p, 0.0, 1.0 / fs, h->sig_const, h->n, NULL, 0);
        p = reb_figure_panel(f, 1);
        cli_plot_labels(&P->plot, p, "Time [s]", P->yl_acc, "first 0.1 s: each pulse trimmed to its own period");
        cli_plot_ck(&P->plot, reb_panel_set_xlim(p, 0.0, 0.1), "xlim");
        cli_plot_line(&P->plot, p, 0.0, 1.0 / fs, h->sig_const, h->n, NULL, 0);
    }
    save_fig(P, f, 11, "fig11_variable_period",
             "The base pulse repeated at every impact and trimmed to the time until the next impact "
             "(Sec. 2.3), all at the same amplitude (REB_AMP_NONE).");
}

static void fig_frf(paper *P, const data *D)
{
    const hybrid *h = &D->h;
    reb_figure *f = cli_plot_figure(&P->plot, 2, 950, "Fig. 12 - FRF over the speed range and the impact amplitudes");
    if (f) {
        cli_panel_frf(&P->plot, reb_figure_panel(f, 0), h->frf, h->frf_bins, h->frf_df, P->num.speed_min_hz,
                      P->num.speed_max_hz, P->num.speed_mean_hz, h->imp, h->n_imp, 1, P->yl_frf);
        cli_panel_amplitudes(&P->plot, reb_figure_panel(f, 1), h->imp, h->n_imp, "impact amplitudes H(f_i) / H(f_mean)");
    }
    save_fig(P, f, 12, "fig12_frf",
             "Amplitude law (Sec. 2.4): the one-sided amplitude spectrum of the full base pulse, read as an FRF, "
             "is interpolated at the shaft speed of each impact; the amplitude of pulse i is H(f_i) / H(f_mean).");
}

static void fig_signal(paper *P, const data *D, double fs)
{
    const hybrid *h = &D->h;
    cli_series sig = {h->sig, h->n, 0.0, 1.0 / fs}, speed = {h->speed_hz, h->n, 0.0, 1.0 / fs};
    reb_figure *f = cli_fig_signal_speed(&P->plot, "Fig. 13 - The hybrid signal and the shaft speed", &sig, &speed,
                                         h->n_imp, P->yl_acc);
    save_fig(P, f, 13, "fig13_signal",
             "The hybrid signal: variable-period pulses scaled by the FRF amplitude law, with the shaft speed "
             "that drives them.");
}

static void fig_spectrum(paper *P, const data *D)
{
    const reb_results_table *sp = tab(D, NULL, "spectrum"), *mk = tab(D, NULL, "mask");
    if (!sp || !mk) {
        note_missing(P, 14, "no spectral mask");
        return;
    }
    const double df = sp->axis_step, df_mask = mk->axis_step;
    const size_t nm = mk->n;
    const reb_pipeline_report *R = reb_pipeline_report_get(D->pl);
    /* A line of the impact train smeared by the FM over the df_mask / df bins between its
     * neighbours keeps its power: per-bin amplitude sqrt(df / df_mask) of the line's. */
    double smear = sqrt(df / df_mask);
    double *mask_c = malloc(nm * sizeof *mask_c);
    if (!mask_c) {
        fail_oom(P);
        return;
    }
    for (size_t k = 0; k < nm; k++) mask_c[k] = smear * mk->columns[0].x[k];
    /* the zoom: the pulse's dominant resonance as the mask sees it (the library's mask_peak_*), its
     * -10 dB extent widened twice on each side, at least +/- 10 mask bins */
    const double ext = R->mask_peak_hi_hz - R->mask_peak_lo_hz, half = fmax(1.5 * ext + df_mask, 10.0 * df_mask);
    const double z0 = fmax(0.0, R->mask_peak_hz - half), z1 = fmin(0.5 * P->pa->fs_hz, R->mask_peak_hz + half);
    char ztitle[160];
    snprintf(ztitle, sizeof ztitle, "around the dominant resonance, %.0f Hz (the mask's largest bin; series as above)",
             R->mask_peak_hz);
    reb_figure *f = cli_plot_figure(&P->plot, 2, 950, "Fig. 14 - Full-resolution spectrum and the single-pulse mask");
    if (f) {
        char lab[128], lab2[128];
        snprintf(lab, sizeof lab, "mask: one pulse of the mean period (%zu samples, %.1f Hz bins)", R->mask_samples, df_mask);
        snprintf(lab2, sizeof lab2, "mask x %.3f: its power spread over %.1f bins of %g Hz", smear, df_mask / df, df);
        for (size_t k = 0; k < 2; k++) {
            reb_panel *p = reb_figure_panel(f, k);
            cli_panel_spectrum(&P->plot, p, sp->columns[0].x, sp->n, df, "hybrid signal",
                               k == 0 ? "whole band, 1 Hz bins (no window)" : ztitle,
                               P->yl_db, REB_STYLE_LINE);
            reb_series_opts o = cli_plot_opts(lab, 3, REB_STYLE_LINE_MARKERS);
            o.marker_scale = 0.7;
            cli_plot_ck(&P->plot, reb_panel_add_series_uniform(p, 0.0, df_mask, mk->columns[0].x, nm, &o), "series");
            o = cli_plot_opts(lab2, 1, REB_STYLE_LINE);
            o.dashed = 1;
            cli_plot_ck(&P->plot, reb_panel_add_series_uniform(p, 0.0, df_mask, mask_c, nm, &o), "series");
            if (k == 1) cli_plot_ck(&P->plot, reb_panel_set_xlim(p, z0, z1), "xlim");
            /* the zoom's legend would sit on the resonance it zooms into; the top one serves both */
            if (k == 1) cli_plot_ck(&P->plot, reb_panel_set_legend(p, REB_LEGEND_NONE), "legend");
        }
    }
    free(mask_c);
    char cap[900];
    snprintf(cap, sizeof cap,
             "One-sided amplitude spectrum of the whole hybrid signal at full resolution (%g Hz) with the mask of "
             "a single pulse trimmed to the mean impact period (resolution %.1f Hz). A strictly periodic train "
             "would put lines on the mask at multiples of %.1f Hz; the speed fluctuation smears them into a "
             "continuum that follows the mask shape at the level of the same power spread over the bins "
             "between lines (dashed). The lower panel zooms on the pulse's dominant resonance, the mask's largest "
             "bin at %.0f Hz: %.0f to %.0f Hz.",
             df, df_mask, df_mask, R->mask_peak_hz, z0, z1);
    save_fig(P, f, 14, "fig14_spectrum_mask", cap);
}

static void fig_envelope(paper *P, const data *D, double fs)
{
    const reb_results_table *ev = tab(D, NULL, "envelope"), *es = tab(D, NULL, "envelope_spectrum");
    if (!ev || !es) return;
    const reb_pipeline_report *R = reb_pipeline_report_get(D->pl);
    reb_figure *f = cli_fig_envelope(&P->plot, "Fig. 15 - Envelope and envelope spectrum",
                                     "envelope (2 kHz high-pass, Hilbert, 500 Hz low-pass, mean removed)", ev->columns[0].x,
                                     ev->n, fs, es->columns[0].x, es->n, es->axis_step, R->fault_hz, 6, "BPFO", 500.0,
                                     P->yl_env, P->yl_amp);
    char cap[600];
    snprintf(cap, sizeof cap,
             "Envelope analysis (Sec. 3.1.2) of the hybrid signal. The fault lines at multiples of the mean "
             "BPFO, %.2f Hz (order %g x %.3f Hz), are smeared by the speed fluctuation.",
             R->fault_hz, R->fault_order, R->mean_shaft_hz);
    save_fig(P, f, 15, "fig15_envelope", cap);
}

/* Signal with marker stems: the markers of a set drawn as stems of the signal's peak height. */
static void fig_markers_over(paper *P, const data *D, double fs, const char *set, int num, const char *name,
                             const char *title, const char *mlabel, const char *cap, double zoom_s)
{
    const reb_results_table *t = tab(D, set, "markers");
    if (!t) return;
    cli_series sig = {D->h.sig, D->h.n, 0.0, 1.0 / fs};
    reb_figure *f = cli_fig_markers_over(&P->plot, title, &sig, &sig, t->columns[0].x, t->n, mlabel, zoom_s, P->yl_acc);
    save_fig(P, f, num, name, cap);
}

static void fig_marker_recovery(paper *P, const data *D, double fs)
{
    const double t1 = D->t_first_rev * 1.08; /* a little past the first revolution, so its closing marker shows */
    size_t m1 = (size_t)ceil(t1 * fs) + 1;
    if (m1 > D->h.n) m1 = D->h.n;
    reb_figure *f = cli_plot_figure(&P->plot, 2, 900, "Fig. 17 - Marker recovery from the speed: first shaft revolution");
    const double orders[2] = {1.0, P->pa->order};
    size_t counts[2] = {0, 0};
    double zeros[512];
    for (size_t i = 0; i < 512; i++) zeros[i] = 0.0;
    for (size_t k = 0; k < 2 && f; k++) {
        const reb_results_table *w = tab(D, set_label[1 + k], "marker_wave"), *mk = tab(D, set_label[1 + k], "markers");
        if (!w || !mk) continue;
        counts[k] = mk->n;
        reb_panel *p = reb_figure_panel(f, k);
        char title[160], lab[96];
        if (k == 0)
            snprintf(title, sizeof title, "sin(2 pi theta(t)): %s (Formula 3)", set_name[1]);
        else
            snprintf(title, sizeof title, "sin(2 pi %g theta(t)): %s (Formula 4)", orders[1], set_name[2]);
        cli_plot_labels(&P->plot, p, "Time [s]", "Marker sinusoid [-]", title);
        cli_plot_ck(&P->plot, reb_panel_set_xlim(p, 0.0, t1), "xlim");
        cli_plot_line(&P->plot, p, 0.0, 1.0 / fs, w->columns[0].x, m1, "sinusoid of the integrated speed", 0);
        size_t c = 0;
        const double *t = mk->columns[0].x;
        while (c < mk->n && c < 512 && t[c] <= t1) c++;
        snprintf(lab, sizeof lab, "negative-to-positive crossings (%zu in 1 s)", mk->n);
        if (c) cli_plot_xy(&P->plot, p, t, zeros, c, lab, 3, REB_STYLE_MARKERS);
        cli_plot_ck(&P->plot, reb_panel_set_legend(p, REB_LEGEND_BOTTOM_RIGHT), "legend");
    }
    char cap[512];
    snprintf(cap, sizeof cap,
             "Marker recovery (Sec. 3.2.2-3.2.3): the speed is integrated to the shaft angle theta(t) and "
             "the markers are the negative-to-positive zero crossings of sin(2 pi order theta), shown over "
             "the first revolution (%.4f s) and a little beyond; order 1 gives shaft markers (%zu in 1 s), order %g "
             "bearing-rate markers (%zu).",
             D->t_first_rev, counts[0], orders[1], counts[1]);
    save_fig(P, f, 17, "fig17_marker_recovery", cap);
}

static void fig_marker_speed(paper *P, const data *D, double fs)
{
    reb_figure *f = cli_plot_figure(&P->plot, 1, 650, "Fig. 19 - Shaft speed from the three marker sets");
    if (f) {
        reb_panel *p = reb_figure_panel(f, 0);
        cli_panel_marker_speed(&P->plot, p, D->h.speed_hz, D->h.n, fs);
        for (size_t k = 0; k < 3 && !P->rc; k++) {
            const reb_results_table *t = tab(D, set_label[k], "speed"), *mk = tab(D, set_label[k], "markers");
            if (!t || !mk) continue;
            char lab[128];
            snprintf(lab, sizeof lab, "%s (%zu markers, RMS error %.3f Hz)", set_name[k], mk->n, P->num.err_rms_hz[k]);
            cli_series_marker_speed(&P->plot, p, t->axis, t->columns[0].x, t->n, lab, k);
        }
    }
    save_fig(P, f, 19, "fig19_marker_speed",
             "Instantaneous shaft speed from each marker set (one value per marker interval, at its midpoint: "
             "1/order revolution over the interval) against the true speed.");
}

/* The sharpness of set j's harmonics 1x-5x joined by sep, a "*" after a peak that is not above its
 * band's noise floor; the mean over 3x-5x in *hi (NaN with fewer harmonics). */
static void harmonics_text(const numbers *u, int j, const char *sep, char *buf, size_t cap, double *hi)
{
    size_t k = 0;
    buf[0] = '\0';
    double sum = 0.0;
    for (size_t h = 0; h < u->n_h[j] && k < cap; h++) {
        int w = snprintf(buf + k, cap - k, "%s%.3f%s", h ? sep : "", u->sharp_h[j][h], u->above_h[j][h] ? "" : "*");
        if (w < 0) break;
        k += (size_t)w;
        if (h >= 2) sum += u->sharp_h[j][h];
    }
    *hi = u->n_h[j] >= 5 ? sum / 3.0 : NAN;
}

/* "4.880 / 0.942", or the flag of a 1x peak that is not above the noise floor */
static void order_peak_text(const numbers *u, int j, char *buf, size_t cap)
{
    if (u->above_floor[j]) snprintf(buf, cap, "%.3f / %.3f", u->peak_order[j], u->sharpness[j]);
    else snprintf(buf, cap, "no line above the noise floor (largest bin at %.3f, sharpness %.3f of noise)",
                  u->peak_order[j], u->sharpness[j]);
}

static void fig_order(paper *P, const data *D)
{
    reb_figure *f20 = cli_plot_figure(&P->plot, 3, 1100, "Fig. 20 - Angle-domain signal (computed order tracking)");
    reb_figure *f21 = cli_plot_figure(&P->plot, 3, 1100, "Fig. 21 - Envelope order spectra from the three marker sets");
    const double orders[3] = {P->pa->order, 1.0, P->pa->order};
    for (size_t k = 0; k < 3 && f20 && f21 && !P->rc; k++) {
        const reb_results_table *sig = tab(D, set_label[k], "order_signal"), *sp = tab(D, set_label[k], "order_spectrum");
        if (!sig || !sp) continue;
        const double spr = 1.0 / sig->axis_step;
        char title[200];
        snprintf(title, sizeof title, "%s (order %g): %zu samples, %.1f samples per revolution", set_name[k], orders[k],
                 sig->n, spr);
        reb_panel *p = reb_figure_panel(f20, k);
        cli_plot_labels(&P->plot, p, "Shaft angle from the first marker [rev]", P->yl_acc, title);
        cli_plot_line(&P->plot, p, 0.0, sig->axis_step, sig->columns[0].x, sig->n, NULL, (int)k);
        char sh[64];
        double hi;
        harmonics_text(&P->num, (int)k, "/", sh, sizeof sh, &hi);
        if (P->num.above_floor[k])
            snprintf(title, sizeof title, "%s: peak at order %.3f; sharpness 1x-5x %s", set_name[k], P->num.peak_order[k], sh);
        else
            snprintf(title, sizeof title, "%s: no line above the noise floor at 1x; sharpness 1x-5x %s", set_name[k], sh);
        cli_panel_order_spectrum(&P->plot, reb_figure_panel(f21, k), sp->columns[0].x, sp->n, sp->axis_step, P->pa->order,
                                 5, "BPFO", 25.0, title, (int)k, P->yl_amp);
    }
    save_fig(P, f20, 20, "fig20_angle_domain",
             "The hybrid signal resampled at equal shaft-angle steps between the markers of each set (linear "
             "time-angle map within a marker interval, cubic spline interpolation of the signal), on an axis "
             "of shaft revolutions.");
    save_fig(P, f21, 21, "fig21_order_spectra",
             "Envelope order spectra of the angle-domain signals (envelope cut-offs converted to orders by the "
             "mean shaft speed). Sharpness of each harmonic h = 1..5 = share of the line's energy in its peak "
             "bin +/- one bin within +/- 0.25 order of h x BPFO (* = peak not above the band's noise floor): the "
             "reconstructed markers' lines smear more with each harmonic.");
}

/* ---- report --------------------------------------------------------------------------------------- */

/* One row per marker set of the per-harmonic table: name, 1x-5x, mean 3x-5x, the paper's word. */
static void harmonics_rows(sbuf *b, const numbers *u, const char *const nm[3], const char *row_fmt)
{
    for (int k = 0; k < 3; k++) {
        char t[160];
        double hi;
        harmonics_text(u, k, " / ", t, sizeof t, &hi);
        sb_printf(b, row_fmt, nm[k], t, hi, k == 0 ? "sharp" : "clearly smeared");
    }
}

static void write_report(paper *P, const params *pa)
{
    const numbers *u = &P->num;
    sbuf md = {0}, html = {0};
    sb_printf(&md, "# rebsim paper: the case study of Jablonski 2022, reproduced\n\n");
    sb_printf(&md, "Hybrid model of rolling-element bearing vibration (Jablonski, Energies 2022, 15, 4819), "
                   "reference case run end to end by `rebsim paper` (rebsim %s).\n\n", reb_version());
    sb_printf(&md, "**Base pulse: %s**\n\n", P->provenance);
    if (P->n_warn) {
        sb_printf(&md, "## WARNING: a poor base pulse\n\n");
        for (size_t k = 0; k < P->n_warn; k++) sb_printf(&md, "- **%s**\n", P->warn[k]);
        sb_printf(&md, "\nEvery number below is computed with this pulse.\n\n");
    }
    sb_printf(&md, "## Key numbers\n\n| quantity | this run | paper |\n|---|---|---|\n");
    sb_printf(&md, "| impacts in %g s | %zu | 82 |\n", pa->duration_s, u->n_impacts);
    sb_printf(&md, "| mean impact period | %.5f s | 0.0123 s |\n", u->mean_period_s);
    sb_printf(&md, "| single-pulse mask resolution (1 / mean period) | %.1f Hz | 82 Hz |\n", u->mask_resolution_hz);
    sb_printf(&md, "| speed fluctuation, (max - min) / mean | %.1f %% | 60 %% |\n", u->fluctuation_pct);
    sb_printf(&md, "| shaft speed range | %.2f .. %.2f Hz (mean %.3f Hz) | 1000 rpm +/- 5.5 Hz |\n",
              u->speed_min_hz, u->speed_max_hz, u->speed_mean_hz);
    sb_printf(&md, "| FRF amplitude law H(f_i) / H(f_mean) over the impacts (Fig. 12) | %.3f .. %.3f (%.3f at %.2f Hz, "
                   "%.3f at %.2f Hz) | varies with the speed |\n",
              u->amp_min, u->amp_max, u->amp_at_min, u->speed_min_hz, u->amp_at_max, u->speed_max_hz);
    sb_printf(&md, "| shaft markers (order 1) | %zu | 16 |\n", u->n_shaft_markers);
    sb_printf(&md, "| bearing-rate markers (order %g) | %zu | 80 |\n", pa->order, u->n_bearing_markers);
    sb_printf(&md, "| pre-generated markers (one per pulse) | %zu | - |\n", u->n_pregen_markers);
    sb_printf(&md, "| base pulse decay time | %.3f s%s | - |\n", u->decay_s, u->decayed ? "" : " (not decayed)");
    if (u->have_err)
        sb_printf(&md, "| speed RMS error from markers: pre-generated / shaft / bearing-rate | %.3f / %.3f / %.3f Hz | - |\n",
                  u->err_rms_hz[0], u->err_rms_hz[1], u->err_rms_hz[2]);
    static const char *nm[3] = {"pre-generated", "shaft", "bearing-rate"};
    if (u->have_order) {
        for (size_t k = 0; k < 3; k++) {
            char t[160];
            order_peak_text(u, (int)k, t, sizeof t);
            sb_printf(&md, "| envelope order spectrum, %s markers: peak order / sharpness at 1x | %s | 4.88 / sharp line |\n",
                      nm[k], t);
        }
    }
    if (u->have_hz_sharp)
        sb_printf(&md, "| envelope spectrum in Hz (no order tracking), read in orders: peak / sharpness | %.3f / %.3f%s | smeared |\n",
                  u->hz_peak_order, u->hz_sharpness,
                  u->hz_above_floor ? "" : " (no line above the noise floor: the speed fluctuation spreads it into its flanks)");
    if (u->have_hits)
        sb_printf(&md, "| hits found / chosen (Fig. 3) | %zu / hit %zu | - |\n", u->n_hits, u->chosen_hit + 1);
    if (u->have_order) {
        sb_printf(&md, "\n## Sharpness per harmonic of BPFO (Fig. 21)\n\n| markers | 1x / 2x / 3x / 4x / 5x | mean 3x-5x "
                       "| paper |\n|---|---|---|---|\n");
        harmonics_rows(&md, u, nm, "| %s | %s | %.3f | %s |\n");
        sb_printf(&md, "\nThe reconstructed markers' timing errors shift the n-th harmonic n times as far, so their "
                       "lines smear more with each harmonic, while the pre-generated markers keep every harmonic at "
                       "the sharpness the FRF amplitude law leaves a line (its sidebands: about 0.95). A `*` marks a "
                       "peak that is not above its band's noise floor (summary.json: `above_floor`).\n");
    }
    sb_printf(&md, "\nSharpness: share of the spectral energy within +/- 0.25 order of h x BPFO that lies in the "
                   "peak bin +/- one bin (1 = a clean line); it compares a line with the record's resolution, so on "
                   "long records a line whose phase wanders (the impact jitter) reads lower with the same markers "
                   "(docs/analysis.md). The paper's 60 %% speed fluctuation corresponds to "
                   "+/- 5.5 Hz around 16.67 Hz, i.e. (max - min) / mean = 11 / 16.67 = 66 %%; the paper rounds "
                   "or uses another definition. Bearing-rate markers: the zero crossings of sin(2 pi 4.88 theta) "
                   "in 1 s are the integers below 4.88 x 16.67 = 81.3, i.e. 81 (the paper reports 80). The analysis "
                   "numbers are those of the library's pipeline (the same as `rebsim analyze`); its whole summary "
                   "is in summary.json.\n");
    sb_printf(&md, "\nMachine-readable: `impacts=%zu mean_period_s=%.6f mask_resolution_hz=%.3f "
                   "fluctuation_pct=%.3f shaft_markers=%zu bearing_markers=%zu pregen_markers=%zu "
                   "peak_order=%.4f,%.4f,%.4f sharpness=%.4f,%.4f,%.4f hz_sharpness=%.4f hits=%zu chosen_hit=%zu "
                   "amp_min=%.4f amp_max=%.4f",
              u->n_impacts, u->mean_period_s, u->mask_resolution_hz, u->fluctuation_pct, u->n_shaft_markers,
              u->n_bearing_markers, u->n_pregen_markers, u->peak_order[0], u->peak_order[1], u->peak_order[2],
              u->sharpness[0], u->sharpness[1], u->sharpness[2], u->hz_sharpness, u->n_hits, u->chosen_hit + 1,
              u->amp_min, u->amp_max);
    static const char *key[3] = {"pregenerated", "shaft", "bearing"};
    for (int k = 0; k < 3; k++) {
        sb_printf(&md, " sharpness_h_%s=", key[k]);
        for (size_t h = 0; h < u->n_h[k]; h++) sb_printf(&md, "%s%.4f", h ? "," : "", u->sharp_h[k][h]);
        sb_printf(&md, " above_floor_%s=", key[k]);
        for (size_t h = 0; h < u->n_h[k]; h++) sb_printf(&md, "%s%d", h ? "," : "", u->above_h[k][h]);
    }
    sb_printf(&md, "`\n\n");
    sb_printf(&md, "## Parameters\n\n");
    sb_printf(&md, "- sampling rate %g Hz, duration %g s\n", pa->fs_hz, pa->duration_s);
    sb_printf(&md, "- shaft speed %g Hz (%g rpm), sinusoidal FM +/- %g Hz at %g Hz, phase %g rad\n",
              pa->speed.shaft_hz, 60.0 * pa->speed.shaft_hz, pa->speed.fm_amp_hz, pa->speed.fm_rate_hz,
              pa->speed.fm_phase_rad);
    sb_printf(&md, "- characteristic order (BPFO) %g, impact jitter %g %% (relative std of each interval), "
                   "first impact at t = 0\n", pa->order, 100.0 * pa->jitter);
    sb_printf(&md, "- seed %llu (impact jitter)\n", (unsigned long long)pa->seed);
    sb_printf(&md, "- envelope: 2000 Hz high-pass, 500 Hz envelope low-pass, Butterworth order 4, zero phase\n");
    sb_printf(&md, "- markers: phase 0, exact crossing times of the piecewise-linear speed\n");
    if (pa->pulse_path) sb_printf(&md, "- pulse file: `%s`\n", pa->pulse_path);
    if (pa->recording_path) sb_printf(&md, "- hit recording: `%s`\n", pa->recording_path);
    sb_printf(&md, "\n## Figures\n\n%s", P->figs_md.s ? P->figs_md.s : "");
    if (P->missing.len) sb_printf(&md, "## Figures not produced\n\n%s\n", P->missing.s);

    sb_printf(&html, "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>rebsim paper</title>\n"
                     "<style>body{font-family:sans-serif;max-width:1240px;margin:auto}img{max-width:100%%}"
                     "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px}"
                     "figure{margin:2em 0}</style></head><body>\n");
    sb_printf(&html, "<h1>rebsim paper: the case study of Jablonski 2022, reproduced</h1>\n<p><b>Base pulse: ");
    sb_html(&html, P->provenance);
    sb_printf(&html, "</b></p>\n");
    if (P->n_warn) {
        sb_printf(&html, "<div style=\"border:3px solid #c00;padding:0 1em;color:#900\"><h2>WARNING: a poor base "
                         "pulse</h2><ul>\n");
        for (size_t k = 0; k < P->n_warn; k++) {
            sb_printf(&html, "<li><b>");
            sb_html(&html, P->warn[k]);
            sb_printf(&html, "</b></li>\n");
        }
        sb_printf(&html, "</ul><p>Every number below is computed with this pulse.</p></div>\n");
    }
    sb_printf(&html, "<h2>Key numbers</h2>\n<table><tr><th>quantity</th><th>this run</th><th>paper</th></tr>\n");
    sb_printf(&html, "<tr><td>impacts</td><td>%zu</td><td>82</td></tr>\n", u->n_impacts);
    sb_printf(&html, "<tr><td>mean impact period</td><td>%.5f s</td><td>0.0123 s</td></tr>\n", u->mean_period_s);
    sb_printf(&html, "<tr><td>single-pulse mask resolution</td><td>%.1f Hz</td><td>82 Hz</td></tr>\n",
              u->mask_resolution_hz);
    sb_printf(&html, "<tr><td>speed fluctuation (max - min) / mean</td><td>%.1f %%</td><td>60 %%</td></tr>\n",
              u->fluctuation_pct);
    sb_printf(&html, "<tr><td>shaft markers</td><td>%zu</td><td>16</td></tr>\n", u->n_shaft_markers);
    sb_printf(&html, "<tr><td>bearing-rate markers</td><td>%zu</td><td>80</td></tr>\n", u->n_bearing_markers);
    sb_printf(&html, "<tr><td>pre-generated markers</td><td>%zu</td><td>-</td></tr>\n", u->n_pregen_markers);
    sb_printf(&html, "<tr><td>FRF amplitude law over the impacts (Fig. 12)</td><td>%.3f .. %.3f</td><td>varies</td></tr>\n",
              u->amp_min, u->amp_max);
    if (u->have_order) {
        for (size_t k = 0; k < 3; k++) {
            char t[160];
            order_peak_text(u, (int)k, t, sizeof t);
            sb_printf(&html, "<tr><td>envelope order spectrum, %s markers: peak order / sharpness at 1x</td><td>%s</td>"
                             "<td>4.88 / sharp line</td></tr>\n", nm[k], t);
        }
    }
    sb_printf(&html, "</table>\n");
    if (u->have_order) {
        sb_printf(&html, "<h2>Sharpness per harmonic of BPFO (Fig. 21)</h2>\n<table><tr><th>markers</th><th>1x / 2x / 3x / "
                         "4x / 5x</th><th>mean 3x-5x</th><th>paper</th></tr>\n");
        harmonics_rows(&html, u, nm, "<tr><td>%s</td><td>%s</td><td>%.3f</td><td>%s</td></tr>\n");
        sb_printf(&html, "</table>\n<p>The reconstructed markers' lines smear more with each harmonic; the "
                         "pre-generated markers keep every harmonic at the sharpness the FRF amplitude law leaves "
                         "(about 0.95). * = not above its band's noise floor.</p>\n");
    }
    sb_printf(&html, "<p>Parameters and details: see <a href=\"report.md\">report.md</a>; the analysis "
                     "summary: <a href=\"summary.json\">summary.json</a>.</p>\n");
    sb_printf(&html, "<h2>Figures</h2>\n%s", P->figs_html.s ? P->figs_html.s : "");
    if (P->missing.len) {
        sb_printf(&html, "<h2>Figures not produced</h2>\n<pre>");
        sb_html(&html, P->missing.s);
        sb_printf(&html, "</pre>\n");
    }
    sb_printf(&html, "</body></html>\n");
    if (md.failed || html.failed) {
        cli_error(CMD, "out of memory writing the report");
        P->rc = REB_EXIT_FAIL;
    } else {
        int rc = reb_outset_add_text(P->set, "report.md", md.s);
        if (!rc) rc = reb_outset_add_text(P->set, "report.html", html.s);
        if (rc) fail_lib(P, "report", rc);
    }
    free(md.s);
    free(html.s);
}

/* ---- the run: every number first, then every figure, then the report ----------------------------- */

/* SIGINT/SIGTERM received: the "interrupted" line printed, P->rc set */
static int stopped(paper *P)
{
    if (!P->rc && cli_interrupt_check(CMD)) P->rc = REB_EXIT_FAIL;
    return P->rc;
}

static void run(paper *P, const params *pa)
{
    const double fs = pa->fs_hz;
    data D;
    memset(&D, 0, sizeof D);
    /* SIGINT/SIGTERM: checked between the stages (the analysis polls it too) and before each figure */
    if (compute_pulse(P, pa, &D)) goto out;
    for (size_t k = 0; k < P->n_warn; k++) fprintf(stderr, "rebsim %s: warning: base pulse: %s\n", CMD, P->warn[k]);
    if (stopped(P) || write_base_pulse(P, &D, fs) || compute_pulse_numbers(P, &D, fs) || compute_generate(P, pa, &D) ||
        stopped(P) || compute_analysis(P, pa, &D))
        goto out;

    fig_hits(P, &D);
    fig_decay(P, &D, fs);
    fig_trimmed(P, &D, fs);
    fig_pulse(P, &D, fs);
    fig_speed(P, &D, fs);
    fig_impact_rate(P, &D, fs);
    fig_variable_period(P, &D, fs);
    fig_frf(P, &D);
    fig_signal(P, &D, fs);
    fig_spectrum(P, &D);
    fig_envelope(P, &D, fs);
    fig_markers_over(P, &D, fs, set_label[0], 16, "fig16_phase_marker", "Fig. 16 - The generator's phase marker over the signal",
                     "phase marker (pulse starts)",
                     "The phase marker written by the generator (Sec. 3.2.1): one marker at the first sample of "
                     "every pulse.",
                     0.1);
    fig_marker_recovery(P, &D, fs);
    fig_markers_over(P, &D, fs, set_label[1], 18, "fig18_shaft_marker",
                     "Fig. 18 - Reconstructed shaft marker over the signal", "shaft marker (once per revolution)",
                     "The shaft marker reconstructed from the speed (Formula 3): one marker per shaft revolution, "
                     "drawn over the hybrid signal.",
                     0.25);
    fig_marker_speed(P, &D, fs);
    fig_order(P, &D);
    if (!stopped(P)) write_report(P, pa);
out:
    data_free(&D);
}

/* ---- command line --------------------------------------------------------------------------------- */

enum { O_HELP = 1, O_OUTPUT, O_PULSE, O_RECORDING, O_SEED, O_FS_IN, O_CHANNEL, O_VARIABLE };

static const cli_opt opts[] = {
    {"help", 0, O_HELP},       {"output", 1, O_OUTPUT}, {"pulse", 1, O_PULSE},
    {"recording", 1, O_RECORDING}, {"seed", 1, O_SEED}, {"fs-in", 1, O_FS_IN},
    {"channel", 1, O_CHANNEL}, {"variable", 1, O_VARIABLE}, {NULL, 0, 0},
};

/* The library's fields and this command's options (cli_set_names). */
static const cli_field paper_fields[] = {
    {"reb_read_options.fs_hz", "--fs-in", 0},
    {"reb_read_options.variable", "--variable", 0},
    {"reb_read_options.channel", "--channel", 0},
};

static void help(void)
{
    printf("usage: rebsim paper -o DIR [--pulse FILE | --recording FILE] [--fs-in HZ] [--channel N]\n"
           "                    [--variable NAME] [--seed N]\n\n"
           "Reproduce the case study of Jablonski 2022 (Energies 15, 4819) end to end: 25 kHz, 1 s,\n"
           "1000 rpm with +/- 5.5 Hz sinusoidal FM at 1 Hz, outer-race fault (BPFO 4.88), 2 %% jitter.\n"
           "Writes the paper's figures (figNN_*.png and .svg), report.md and report.html with the key\n"
           "numbers beside the paper's, summary.json (the analysis pipeline's summary) and base_pulse.mat\n"
           "(the base pulse as used, 25 kHz doubles). All files appear together or not at all.\n\n"
           "options:\n"
           "  -o, --output DIR    output folder (created if missing; its parent must exist; required)\n"
           "  --pulse FILE        base pulse file (audio, .f32/.f64, .csv, .mat, .npy), resampled to 25 kHz;\n"
           "                      default: the built-in SYNTHETIC stand-in pulse (not a measurement)\n"
           "  --recording FILE    hammer-hit recording: the best non-saturated hit, cut as 'rebsim pulse\n"
           "                      select' cuts it (at the recording's rate, then resampled to 25 kHz),\n"
           "                      becomes the pulse; a weak or undecayed hit is a warning (stderr, report)\n"
           "  --fs-in HZ          sampling rate of a raw .f32/.f64 pulse or recording (default: from file)\n"
           "  --channel N         channel of the pulse or recording, 0-based (audio channel, text value\n"
           "                      column, .npy row after a time row, .mat matrix column); required when\n"
           "                      the file holds several (an impact test's .npy: force, response)\n"
           "  --variable NAME     .mat variable or text column by name (default: the only one)\n"
           "  --seed N            seed of the impact jitter (default 1)\n"
           "  -h, --help          this text\n");
}

int cmd_paper(int argc, char **argv)
{
    params pa;
    memset(&pa, 0, sizeof pa);
    pa.fs_hz = 25000.0;
    pa.duration_s = 1.0;
    pa.speed = reb_speed_config_default();
    pa.order = 4.88;
    pa.jitter = 0.02;
    pa.seed = 1;
    const char *out_dir = NULL;

    cli_parser p;
    int id;
    cli_parser_init(&p, argc, argv);
    while ((id = cli_next_opt(&p, CMD, opts)) != 0) {
        switch (id) {
        case -1: return REB_EXIT_USAGE;
        case O_HELP: help(); return REB_EXIT_OK;
        case O_OUTPUT: out_dir = p.value; break;
        case O_PULSE: pa.pulse_path = p.value; break;
        case O_RECORDING: pa.recording_path = p.value; break;
        case O_SEED:
            if (cli_parse_u64(CMD, "seed", p.value, &pa.seed)) return REB_EXIT_USAGE;
            break;
        case O_CHANNEL:
            if (cli_parse_size(CMD, "channel", p.value, &pa.channel)) return REB_EXIT_USAGE;
            pa.channel_given = 1;
            break;
        case O_VARIABLE: pa.variable = p.value; break;
        case O_FS_IN:
            if (cli_parse_double(CMD, "fs-in", p.value, &pa.fs_in_hz)) return REB_EXIT_USAGE;
            if (!(pa.fs_in_hz > 0.0)) {
                cli_error(CMD, "--fs-in: %g Hz must be > 0", pa.fs_in_hz);
                return REB_EXIT_USAGE;
            }
            break;
        default: break;
        }
    }
    if (p.n_positional > 0) {
        cli_error(CMD, "unexpected argument '%s' (see 'rebsim paper --help')", p.positional[0]);
        return REB_EXIT_USAGE;
    }
    if (!out_dir) {
        cli_error(CMD, "an output folder is required: -o DIR");
        return REB_EXIT_USAGE;
    }
    if (pa.pulse_path && pa.recording_path) {
        cli_error(CMD, "--pulse and --recording exclude each other");
        return REB_EXIT_USAGE;
    }
    if ((pa.channel_given || pa.variable || pa.fs_in_hz > 0.0) && !pa.pulse_path && !pa.recording_path) {
        cli_error(CMD, "--%s applies to --pulse or --recording (the built-in pulse has no file)",
                  pa.channel_given ? "channel" : pa.variable ? "variable" : "fs-in");
        return REB_EXIT_USAGE;
    }
    const cli_names names = {paper_fields, sizeof paper_fields / sizeof paper_fields[0], 0,
                             {pa.pulse_path, pa.recording_path, out_dir, NULL}};
    cli_set_names(&names);

    paper P;
    memset(&P, 0, sizeof P);
    P.pa = &pa;
    int rc = reb_outset_create(&P.set, out_dir);
    if (rc) return cli_lib_error(CMD, out_dir, rc);
    if (cli_plot_open(&P.plot, CMD, P.set, &P.rc) == 0) run(&P, &pa);
    cli_plot_close(&P.plot);
    if (!P.rc && cli_interrupt_check(CMD)) P.rc = REB_EXIT_FAIL; /* nothing of the run committed */
    if (!P.rc) {
        rc = reb_outset_commit(P.set);
        if (rc) P.rc = cli_lib_error(CMD, "committing the output files", rc);
    }
    reb_outset_destroy(P.set);
    if (!P.rc)
        printf("rebsim paper: %zu figures (PNG + SVG) and report.md/report.html in %s\n"
               "base pulse: %s\n%s",
               P.plot.n_figs, out_dir, P.provenance, P.missing.len ? P.missing.s : "");
    free(P.figs_md.s);
    free(P.figs_html.s);
    free(P.missing.s);
    return P.rc ? P.rc : REB_EXIT_OK;
}
