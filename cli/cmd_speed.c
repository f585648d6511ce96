/* rebsim speed: the instantaneous shaft speed from the vibration itself (no tacho), with the
 * markers reconstructed from it and, where the true speed is known, its error. The estimate is the
 * library's (tacholess.h); this file parses, reads, writes and draws.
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

#define CMD "speed"

enum { O_HELP = 1, O_OUT, O_TRUE, O_TRUE_UNIT, O_TRUE_RPM, O_QUIET, O_PLOT };

static const cli_opt opts[] = {
    {"help", 0, O_HELP}, {"output", 1, O_OUT}, {"true-speed", 1, O_TRUE}, {"true-speed-unit", 1, O_TRUE_UNIT},
    {"true-rpm", 1, O_TRUE_RPM}, {"quiet", 0, O_QUIET}, {"plot", 0, O_PLOT}, CLI_RUNUP_SIGNAL_OPTS,
    CLI_RUNUP_TACHOLESS_OPTS, {NULL, 0, 0},
};

typedef struct {
    cli_runup_signal s;
    cli_tacholess t;
    const char *outdir, *true_speed;
    double true_rpm;
    int true_in_rpm, quiet, plot;
} args;

static void help(void)
{
    printf("usage: rebsim speed SIGNAL|DIR --rpm-range LO,HI [--order X | --bearing NAME --fault KIND] -o DIR\n\n"
           "The instantaneous shaft speed from the vibration itself, without a tacho: the ridge of a component\n"
           "whose frequency is a known multiple of the shaft speed (--order: the fault order for bearing-fault\n"
           "impacts tracked in the envelope, 1 for a 1x line with --track direct) in the STFT, refined by\n"
           "phase demodulation around it. SIGNAL is a signal file (wav/flac/..., .f32/.f64, .csv/.txt, .mat)\n"
           "or a folder written by 'rebsim generate' (its order, and its speed.wav as the true speed).\n\n");
    cli_runup_signal_help();
    cli_tacholess_help();
    printf("true speed (for the error report; else none):\n"
           "  --true-speed F          shaft speed array of the signal's length and rate [the folder's speed.wav]\n"
           "  --true-speed-unit hz|rpm  unit of --true-speed [hz]\n"
           "  --true-rpm R            a constant true speed, rpm [.mat with --variable X<n>_...: X<n>RPM]\n"
           "output:\n"
           "  -o, --output DIR        output folder (created; files replaced) - required\n"
           "  --quiet                 print nothing on success\n"
           "  --plot                  also plot_speed.png/.svg: the map the speed was tracked in with the\n"
           "                          tracked component, the speed against time (and the truth), its error\n"
           "  -h, --help              this text\n\n"
           "Writes speed.<format> (tables: speed (t_s; speed_hz, speed_rpm, true_hz), ridge (frame times;\n"
           "ridge_hz, ridge_rpm), markers_shaft and markers_order (t_s: the zero crossings of\n"
           "sin(2 pi theta) and sin(2 pi order theta) of the estimated angle, marker.h), every summary number\n"
           "as attributes) and summary.json. Errors are in %% of the mean true speed over the whole record and\n"
           "over the span between the first and last STFT frame centres (the ends are extrapolated).\n");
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
        case O_TRUE: a->true_speed = v; break;
        case O_TRUE_UNIT:
            if (strcmp(v, "hz") == 0) a->true_in_rpm = 0;
            else if (strcmp(v, "rpm") == 0) a->true_in_rpm = 1;
            else return cli_error(CMD, "--true-speed-unit: '%s' is neither hz nor rpm", v), -1;
            break;
        case O_TRUE_RPM:
            if (cli_parse_double(CMD, "true-rpm", v, &a->true_rpm)) return -1;
            if (!(a->true_rpm > 0.0)) return cli_error(CMD, "--true-rpm: %g must be > 0", a->true_rpm), -1;
            break;
        case O_QUIET: a->quiet = 1; break;
        case O_PLOT: a->plot = 1; break;
        default: break;
        }
    }
    if (id < 0 || cli_runup_finish(&p, CMD, &a->s, a->outdir) != 0) return -1;
    return 0;
}

/* A number or a string of the summary (JSON; the result file's attributes are made from it). */
static void put_num(json_t *js, const char *key, double v)
{
    json_object_set_new(js, key, isfinite(v) ? json_real(v) : json_null());
}

static void put_str(json_t *js, const char *key, const char *v) { json_object_set_new(js, key, json_string(v)); }

/* Markers at the zero crossings of sin(2 pi order theta) of the estimated speed (marker.h). */
static int markers_of(const double *speed, size_t n, double fs, double order, double **t, size_t *m)
{
    reb_recon_config rc = reb_recon_config_default(fs, order);
    int r = reb_markers_reconstruct(&rc, speed, n, NULL, NULL, 0, m);
    if (r != REB_OK && r != REB_ERANGE) return r;
    if (!(*t = malloc((*m ? *m : 1) * sizeof **t))) return REB_ENOMEM;
    return reb_markers_reconstruct(&rc, speed, n, NULL, *t, *m, m);
}

/* The file of the true speed: --true-speed, else a folder's speed.wav unless --true-rpm; or NULL. */
static const char *truth_file(const cli_runup_signal *s, const args *a)
{
    if (a->true_speed) return a->true_speed;
    return s->from_folder && isnan(a->true_rpm) ? s->folder_speed : NULL;
}

/* cli_runup_signal.prefetch: the true speed is read with the signal */
static void queue_truth(const cli_runup_signal *s, const void *ctx, cli_prefetch *pf)
{
    cli_prefetch_signal(pf, truth_file(s, ctx), NULL);
}

static int run(args *a)
{
    int status = REB_EXIT_FAIL, rc = REB_OK, prc = 0;
    cli_runup_signal *s = &a->s;
    double *est = NULL, *truth = NULL, *rpm = NULL, *ms = NULL, *mo = NULL;
    size_t n_ms = 0, n_mo = 0;
    reb_tacholess *tl = NULL;
    reb_outset *set = NULL;
    reb_results *res = NULL;
    reb_map *map = NULL;
    json_t *js = json_object();
    cli_plot cp;
    memset(&cp, 0, sizeof cp);

    s->prefetch = queue_truth;
    s->prefetch_ctx = a;
    if (cli_runup_load(CMD, s) != 0) goto done;
    const size_t n = s->sig.n;
    const double fs = s->sig.fs_hz;

    /* the true speed, when known */
    const char *truth_src = truth_file(s, a);
    if (truth_src) {
        if (cli_runup_read_same(CMD, s, truth_src, "true speed", &truth) != 0) goto done;
        if (a->true_in_rpm)
            for (size_t i = 0; i < n; i++) truth[i] /= 60.0;
    } else if (!isnan(a->true_rpm) || !isnan(s->file_rpm)) {
        const double r = !isnan(a->true_rpm) ? a->true_rpm : s->file_rpm;
        truth_src = !isnan(a->true_rpm) ? "--true-rpm" : s->file_rpm_var;
        if (!(truth = malloc(n * sizeof *truth))) goto oom;
        for (size_t i = 0; i < n; i++) truth[i] = r / 60.0;
    }

    /* the estimate */
    if (!(est = malloc(n * sizeof *est)) || !(rpm = malloc(n * sizeof *rpm))) goto oom;
    reb_tacholess_report rep;
    if (cli_tacholess_run(CMD, &a->t, s, s->order, est, &rep, &tl) != 0) goto done;
    for (size_t i = 0; i < n; i++) rpm[i] = 60.0 * est[i];
    const reb_tacholess_config *tc = reb_tacholess_config_of(tl);
    if ((rc = markers_of(est, n, fs, 1.0, &ms, &n_ms)) != REB_OK && rc != REB_ENODATA) {
        cli_lib_error(CMD, "shaft markers", rc);
        goto done;
    }
    if ((rc = markers_of(est, n, fs, s->order, &mo, &n_mo)) != REB_OK && rc != REB_ENODATA) {
        cli_lib_error(CMD, "order markers", rc);
        goto done;
    }
    reb_tacholess_error all, span;
    int have_err = 0;
    if (truth) {
        const size_t i0 = (size_t)ceil(rep.span_lo_s * fs), i1 = (size_t)floor(rep.span_hi_s * fs);
        if ((rc = reb_tacholess_compare(est, truth, n, &all)) != REB_OK ||
            (rc = reb_tacholess_compare(est + i0, truth + i0, i1 >= i0 ? i1 - i0 + 1 : 1, &span)) != REB_OK) {
            cli_lib_error(CMD, "true speed", rc);
            goto done;
        }
        have_err = 1;
    }

    /* the files (SIGINT/SIGTERM: checked after the estimate, before the figure and the commit) */
    if (cli_interrupt_check(CMD)) goto done;
    if ((rc = reb_outset_create(&set, a->outdir)) != REB_OK) {
        cli_lib_error(CMD, "output folder", rc);
        goto done;
    }
    if ((rc = reb_results_create(&res, set, s->format, "speed")) != REB_OK) goto fail_res;
    {
        reb_results_column c[3] = {{"speed_hz", "Hz", est}, {"speed_rpm", "rpm", rpm}, {"true_hz", "Hz", truth}};
        if ((rc = cli_runup_table(res, NULL, "speed", "estimated shaft speed (tacholess)", n, "t_s", "s", NULL, 0.0,
                                  1.0 / fs, truth ? 3 : 2, c)) != REB_OK)
            goto fail_res;
        size_t nf = 0;
        double t0 = 0.0, dt = 0.0;
        const double *ridge = reb_tacholess_ridge(tl, &nf, &t0, &dt);
        double *rr = malloc((nf ? nf : 1) * sizeof *rr);
        if (!rr) goto oom;
        for (size_t j = 0; j < nf; j++) rr[j] = 60.0 * ridge[j];
        reb_results_column cr[2] = {{"ridge_hz", "Hz", ridge}, {"ridge_rpm", "rpm", rr}};
        rc = cli_runup_table(res, NULL, "ridge", "STFT ridge (coarse speed) at the frame centres", nf, "t_s", "s",
                             NULL, t0, dt, 2, cr);
        free(rr);
        if (rc != REB_OK) goto fail_res;
        reb_results_column cm[1] = {{"t_s", "s", ms}};
        if ((rc = cli_runup_table(res, NULL, "markers_shaft", "shaft markers: one per revolution of the estimated "
                                  "angle", n_ms, NULL, NULL, NULL, 0.0, 0.0, 1, cm)) != REB_OK)
            goto fail_res;
        cm[0].x = mo;
        if ((rc = cli_runup_table(res, NULL, "markers_order", "markers at the tracked order: order per revolution",
                                  n_mo, NULL, NULL, NULL, 0.0, 0.0, 1, cm)) != REB_OK)
            goto fail_res;
    }
    put_str(js, "signal", s->sig_path);
    put_num(js, "fs_hz", fs);
    put_num(js, "samples", (double)n);
    put_num(js, "duration_s", (double)n / fs);
    put_num(js, "order", s->order);
    put_str(js, "track", tc->source == REB_TACHOLESS_ENVELOPE ? "envelope" : "direct");
    put_num(js, "rpm_lo", tc->rpm_lo);
    put_num(js, "rpm_hi", tc->rpm_hi);
    put_num(js, "start_rpm", tc->start_rpm);
    put_num(js, "window_s", rep.window_s);
    put_num(js, "hop_s", rep.hop_s);
    put_num(js, "frames", (double)rep.n_frames);
    put_num(js, "analysis_rate_hz", rep.fs_analysis_hz);
    put_num(js, "band_top_hz", rep.f_max_hz);
    put_num(js, "bandwidth_hz", rep.bandwidth_hz);
    put_num(js, "mean_rpm", rep.mean_rpm);
    put_num(js, "min_rpm", rep.min_rpm);
    put_num(js, "max_rpm", rep.max_rpm);
    put_num(js, "ridge_score", rep.ridge_score);
    put_num(js, "frames_at_limit", (double)rep.frames_at_limit);
    put_num(js, "span_lo_s", rep.span_lo_s);
    put_num(js, "span_hi_s", rep.span_hi_s);
    put_num(js, "shaft_markers", (double)n_ms);
    put_num(js, "order_markers", (double)n_mo);
    if (have_err) {
        put_str(js, "true_speed", truth_src);
        put_num(js, "rms_error_pct", all.rms_pct);
        put_num(js, "max_error_pct", all.max_pct);
        put_num(js, "mean_error_pct", all.mean_pct);
        put_num(js, "span_rms_error_pct", span.rms_pct);
        put_num(js, "span_max_error_pct", span.max_pct);
        put_num(js, "true_mean_rpm", 60.0 * all.mean_true_hz);
    }
    /* summary.json, and every number of it as an attribute of the result file */
    if (cli_runup_summary(CMD, set, res, js) != 0) goto done;

    if (a->plot && !cli_interrupt_check(CMD)) {
        /* the map the component was tracked in, computed before drawing: the envelope (or the
         * signal) in frames of the tracking window, up to four harmonics of the component */
        reb_map_config mc = reb_map_config_default(REB_MAP_FREQUENCY, fs, n);
        mc.envelope = tc->source == REB_TACHOLESS_ENVELOPE;
        mc.hp_hz = s->hp_hz;
        mc.bp_hi_hz = s->band_hi_hz;
        mc.lp_hz = s->lp_hz;
        mc.filter_order = s->filter_order;
        mc.window_s = fmin(rep.window_s, (double)n / fs);
        mc.zero_pad = 4;
        mc.f_max_hz = fmin(rep.f_max_hz, 4.5 * s->order * tc->rpm_hi / 60.0);
        mc.cancel = cli_cancel;
        if ((rc = reb_map_create(&map, &mc, NULL)) != REB_OK || (rc = reb_map_execute(map, s->sig.x)) != REB_OK) {
            cli_lib_error(CMD, "map for the figure", rc);
            goto done;
        }
        if (cli_plot_open(&cp, CMD, set, &prc) != 0) goto done;
        char safe[300], tail[400], lab[160];
        cli_plot_text(safe, sizeof safe, s->sig_path);
        snprintf(tail, sizeof tail, "rebsim speed %.300s", safe);
        cli_plot_set_footer(&cp, s->builtin_pulse, NULL, NULL, tail);
        reb_figure *f = cli_plot_figure(&cp, have_err ? 3 : 2, have_err ? 1100 : 800,
                                        "Shaft speed from the vibration (no tacho)");
        if (f) {
            reb_panel *p = reb_figure_panel(f, 0);
            snprintf(lab, sizeof lab, "%s spectrogram (%.3g s frames) with the tracked component, order %.4g",
                     mc.envelope ? "Envelope" : "Signal", mc.window_s, s->order);
            const double *ft = reb_map_frame_time_s(map);
            const size_t nf = reb_map_frames(map);
            cli_panel_map(&cp, p, reb_map_data(map), nf, reb_map_bins(map), ft[0],
                          nf > 1 ? ft[1] - ft[0] : mc.window_s, reb_map_bin0(map), reb_map_bin_step(map), "Time [s]",
                          "Frequency [Hz]", lab, s->builtin_pulse ? "Amplitude [dB re 1 g]" : "Amplitude [dB re 1]");
            for (int h = 1; h <= 4; h++) {
                double *y = malloc(n * sizeof *y);
                if (!y) {
                    cli_plot_oom(&cp);
                    break;
                }
                for (size_t i = 0; i < n; i++) y[i] = (double)h * s->order * est[i];
                snprintf(lab, sizeof lab, "%dx order %.4g x estimated speed", h, s->order);
                reb_series_opts o = cli_plot_opts(h == 1 ? lab : NULL, 3, REB_STYLE_LINE);
                o.dashed = 1;
                cli_plot_ck(&cp, reb_panel_add_series_uniform(p, 0.0, 1.0 / fs, y, n, &o), "series");
                free(y);
            }
            p = reb_figure_panel(f, 1);
            cli_plot_labels(&cp, p, "Time [s]", "Shaft speed [rpm]", "Estimated speed");
            if (truth) {
                double *tr = malloc(n * sizeof *tr);
                if (!tr) cli_plot_oom(&cp);
                for (size_t i = 0; tr && i < n; i++) tr[i] = 60.0 * truth[i];
                if (tr) cli_plot_line(&cp, p, 0.0, 1.0 / fs, tr, n, "true speed", REB_COLOR_BLACK);
                free(tr);
            }
            snprintf(lab, sizeof lab, "tacholess estimate (mean %.1f rpm)", rep.mean_rpm);
            cli_plot_line(&cp, p, 0.0, 1.0 / fs, rpm, n, lab, 0);
            size_t nr = 0;
            double t0 = 0.0, dt = 0.0;
            const double *ridge = reb_tacholess_ridge(tl, &nr, &t0, &dt);
            double *rr = malloc((nr ? nr : 1) * sizeof *rr), *rt = malloc((nr ? nr : 1) * sizeof *rt);
            if (!rr || !rt) cli_plot_oom(&cp);
            for (size_t j = 0; rr && rt && j < nr; j++) {
                rr[j] = 60.0 * ridge[j];
                rt[j] = t0 + (double)j * dt;
            }
            if (rr && rt) cli_plot_xy(&cp, p, rt, rr, nr, "STFT ridge (before refinement)", 1, REB_STYLE_MARKERS);
            free(rr);
            free(rt);
            if (have_err) {
                p = reb_figure_panel(f, 2);
                snprintf(lab, sizeof lab, "Error against the true speed: RMS %.3g %%, max %.3g %% (between the dashed "
                         "lines: RMS %.3g %%)", all.rms_pct, all.max_pct, span.rms_pct);
                cli_plot_labels(&cp, p, "Time [s]", "Error [% of the mean speed]", lab);
                double *e = malloc(n * sizeof *e);
                if (!e) cli_plot_oom(&cp);
                for (size_t i = 0; e && i < n; i++) e[i] = 100.0 * (est[i] - truth[i]) / all.mean_true_hz;
                if (e) cli_plot_line(&cp, p, 0.0, 1.0 / fs, e, n, NULL, 0);
                free(e);
                cli_plot_ck(&cp, reb_panel_add_vline(p, rep.span_lo_s, NULL, REB_COLOR_BLACK), "line");
                cli_plot_ck(&cp, reb_panel_add_vline(p, rep.span_hi_s, NULL, REB_COLOR_BLACK), "line");
                cli_plot_ck(&cp, reb_panel_add_hline(p, 0.0, NULL, REB_COLOR_BLACK), "line");
            }
        }
        cli_plot_save(&cp, f, "plot_speed");
        cli_plot_close(&cp);
        if (prc) goto done;
    }

    if (cli_commit(CMD, set) != 0) goto done;
    if (!a->quiet) {
        printf("rebsim speed: %zu samples at %g Hz, order %.4g tracked in the %s: %.1f rpm mean (%.1f..%.1f)\n", n, fs,
               s->order, tc->source == REB_TACHOLESS_ENVELOPE ? "envelope" : "signal", rep.mean_rpm, rep.min_rpm,
               rep.max_rpm);
        if (have_err)
            printf("rebsim speed: against the true speed (%s): RMS %.3f %%, max %.3f %%; between %.3f and %.3f s: RMS "
                   "%.3f %%, max %.3f %%\n", truth_src, all.rms_pct, all.max_pct, rep.span_lo_s, rep.span_hi_s,
                   span.rms_pct, span.max_pct);
        if (rep.frames_at_limit)
            printf("rebsim speed: note: %zu of %zu frames at the edge of --rpm-range: the speed may lie outside it\n",
                   rep.frames_at_limit, rep.n_frames);
        printf("rebsim speed: results in %s/ (%s, summary.json%s)\n", a->outdir,
               s->format == REB_RESULTS_CSV ? "CSV tables" : reb_results_format_name(s->format),
               a->plot ? ", plot_speed" : "");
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
    reb_map_destroy(map);
    reb_results_destroy(res);
    reb_outset_destroy(set);
    reb_tacholess_destroy(tl);
    cli_runup_signal_free(s);
    free(est);
    free(truth);
    free(rpm);
    free(ms);
    free(mo);
    return status;
}

int cmd_speed(int argc, char **argv)
{
    args a;
    memset(&a, 0, sizeof a);
    cli_runup_signal_init(&a.s);
    cli_tacholess_init(&a.t);
    a.true_rpm = NAN;
    int r = parse(argc, argv, &a);
    if (r != 0) return r > 0 ? REB_EXIT_OK : REB_EXIT_USAGE;
    return run(&a);
}
