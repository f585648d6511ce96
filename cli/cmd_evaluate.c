/* rebsim evaluate: Monte-Carlo detection curves of diagnostic pipelines on the hybrid model
 * (include/rebsim/evaluate.h, docs/diagnose.md): the run (resumable chunk files, all cores), then
 * Pd and Pfa per grid point (pd_pfa.csv, results.FMT, summary.json) and the figures.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_plot.h"
#include "rebsim/error.h"
#include "rebsim/evaluate.h"
#include "rebsim/io.h"
#include "rebsim/results.h"

#define CMD "evaluate"

enum { O_HELP = 1, O_OUTPUT, O_THREADS, O_RESUME, O_FORMAT, O_QUIET, O_NO_PLOT, O_CHECK };

static const cli_opt opts[] = {
    {"help", 0, O_HELP},     {"output", 1, O_OUTPUT}, {"threads", 1, O_THREADS}, {"resume", 0, O_RESUME},
    {"format", 1, O_FORMAT}, {"quiet", 0, O_QUIET},   {"no-plot", 0, O_NO_PLOT}, {"check", 0, O_CHECK},
    {NULL, 0, 0},
};

static void help(void)
{
    printf("usage: rebsim evaluate SPEC.json -o OUT [--threads N] [--resume] [--format h5|mat|npy|csv]\n"
           "                       [--no-plot] [--quiet]\n"
           "       rebsim evaluate SPEC.json --check\n\n"
           "Monte-Carlo evaluation of detection pipelines on the hybrid model (docs/diagnose.md). For every\n"
           "point of the spec's grid (SNR, speed fluctuation, jitter, fault order, pulse, ...) N faulty and N\n"
           "healthy examples (the same parameters at severity 0: the noise or background alone) are generated\n"
           "and analysed by each pipeline (the library's analysis pipeline: fixed band or the kurtogram's,\n"
           "with or without pre-whitening and order tracking); the detection statistic is the score of the\n"
           "fault's comb, detected when above -log10(alpha). Every number is the same at any thread count.\n\n"
           "options:\n"
           "  -o, --output OUT   output folder (created; its parent must exist)\n"
           "  --threads N        worker threads (default: online CPUs, here %ld)\n"
           "  --resume           continue a killed run: keep the finished chunk files\n"
           "  --format F         h5 (default), mat, npy or csv: the result arrays (results.F)\n"
           "  --no-plot          no figures\n"
           "  --quiet            no progress, no summary lines\n"
           "  --check            parse the spec, print its size, write nothing\n"
           "  -h, --help         this text\n\n"
           "Writes OUT/spec.json and OUT/eval-CCCCCC.csv (one row per example: its scores), then\n"
           "OUT/pd_pfa.csv (Pd and Pfa per grid point and pipeline, their standard errors and 95 %% Wilson\n"
           "intervals), OUT/results.F (per pipeline: detection and roc tables), OUT/summary.json (all of it\n"
           "with the spec and the ROC areas) and the figures evaluate_pd (Pd and Pfa against the first grid\n"
           "parameter, snr_db when in the grid, with Monte-Carlo error bars) and evaluate_roc (ROC curves at\n"
           "the spec's ROC point), each .png and .svg.\n",
           sysconf(_SC_NPROCESSORS_ONLN));
}

/* The grid parameter the curves run along: snr_db when in the grid, else the first; -1 without grid. */

/* Grid points that differ from g only along the axis share g's "combination" (one panel). */
static int same_combo(const reb_eval_results *r, size_t g, size_t h, int axis)
{
    for (size_t k = 0; k < reb_eval_results_n_params(r); k++)
        if ((int)k != axis && reb_eval_results_param(r, g, k) != reb_eval_results_param(r, h, k)) return 0;
    return 1;
}

/* The combination's grid points sorted along the axis into idx (returns their count). */
static size_t combo_points(const reb_eval_results *r, size_t P, size_t g0, int axis, size_t *idx)
{
    size_t m = 0;
    for (size_t g = 0; g < P; g++)
        if (same_combo(r, g0, g, axis)) idx[m++] = g;
    for (size_t i = 1; i < m; i++) /* insertion sort by the axis value */
        for (size_t j = i; j > 0 && axis >= 0 &&
                           reb_eval_results_param(r, idx[j], (size_t)axis) < reb_eval_results_param(r, idx[j - 1], (size_t)axis);
             j--) {
            size_t t = idx[j];
            idx[j] = idx[j - 1];
            idx[j - 1] = t;
        }
    return m;
}

/* "fm_amp_hz 5.5, jitter 0.02" of the non-axis parameters at g. */
static void combo_text(const reb_eval_results *r, size_t g, int axis, char *buf, size_t cap)
{
    size_t len = 0;
    buf[0] = '\0';
    for (size_t k = 0; k < reb_eval_results_n_params(r) && len + 40 < cap; k++)
        if ((int)k != axis)
            len += (size_t)snprintf(buf + len, cap - len, "%s%s %g", len ? ", " : "", reb_eval_results_param_name(r, k),
                                    reb_eval_results_param(r, g, k));
}

static int add_table(reb_results *res, const char *group, const char *name, const char *desc, size_t n,
                     const char *axis, const reb_results_column *cols, size_t nc)
{
    reb_results_table t;
    memset(&t, 0, sizeof t);
    t.group = group;
    t.name = name;
    t.description = desc;
    t.n = n;
    t.axis_name = axis;
    t.axis_unit = axis ? "1" : NULL;
    t.axis_start = 0.0;
    t.axis_step = 1.0;
    t.n_columns = nc;
    t.columns = cols;
    return reb_results_add_table(res, &t);
}

/* The detection table of pipeline k (rows = grid points, or grid points x pipelines with k = -1). */
static int detection_tables(reb_results *res, const reb_eval_spec *s, const reb_eval_results *r, int long_form)
{
    const size_t P = reb_eval_spec_grid_points(s), K = reb_eval_spec_pipelines(s), G = reb_eval_results_n_params(r);
    const size_t rows = long_form ? P * K : P;
    enum { NQ = 14 };
    static const char *const qn[NQ] = {"n_fault", "detected", "pd", "pd_sd", "pd_lo", "pd_hi", "n_healthy",
                                       "false_alarms", "pfa", "pfa_sd", "pfa_lo", "pfa_hi", "score_fault_median",
                                       "score_healthy_median"};
    double *buf = calloc((NQ + G + 2) * rows, sizeof *buf);
    if (!buf) return REB_ENOMEM;
    int rc = REB_OK;
    for (size_t pass = 0; pass < (long_form ? 1 : K) && !rc; pass++) {
        reb_results_column cols[NQ + REB_EVAL_MAX_GRID_PARAMS + 2];
        size_t nc = 0;
        double *col = buf;
        if (long_form) {
            cols[nc++] = (reb_results_column){"grid", "1", col};
            col += rows;
            cols[nc++] = (reb_results_column){"pipeline", "1", col};
            col += rows;
        }
        for (size_t q = 0; q < G; q++) {
            cols[nc++] = (reb_results_column){reb_eval_results_param_name(r, q), "1", col};
            col += rows;
        }
        for (size_t q = 0; q < NQ; q++) {
            cols[nc++] = (reb_results_column){qn[q], "1", col};
            col += rows;
        }
        for (size_t row = 0; row < rows; row++) {
            const size_t g = long_form ? row / K : row, k = long_form ? row % K : pass;
            const reb_eval_cell *c = reb_eval_results_cell(r, g, k);
            const double v[NQ] = {(double)c->n_fault, (double)c->n_detected, c->pd, c->pd_sd, c->pd_lo, c->pd_hi,
                                  (double)c->n_healthy, (double)c->n_false, c->pfa, c->pfa_sd, c->pfa_lo, c->pfa_hi,
                                  c->score_fault_median, c->score_healthy_median};
            size_t at = 0;
            if (long_form) {
                ((double *)cols[at++].x)[row] = (double)g;
                ((double *)cols[at++].x)[row] = (double)k;
            }
            for (size_t q = 0; q < G; q++) ((double *)cols[at++].x)[row] = reb_eval_results_param(r, g, q);
            for (size_t q = 0; q < NQ; q++) ((double *)cols[at++].x)[row] = v[q];
        }
        char group[64];
        snprintf(group, sizeof group, "pipelines/%s", reb_eval_spec_pipeline_name(s, pass));
        rc = long_form ? add_table(res, NULL, "pd_pfa", "Pd and Pfa per grid point and pipeline (pipeline: index "
                                                        "in the spec)", rows, NULL, cols, nc)
                       : add_table(res, group, "detection", "Pd and Pfa per grid point", rows, "grid", cols, nc);
    }
    free(buf);
    return rc;
}

static int roc_tables(reb_results *res, const reb_eval_spec *s, const reb_eval_results *r)
{
    int rc = REB_OK;
    for (size_t k = 0; k < reb_eval_spec_pipelines(s) && !rc; k++) {
        const double *pfa, *pd, *thr;
        double auc;
        size_t n = reb_eval_results_roc(r, k, &pfa, &pd, &thr, &auc);
        reb_results_column cols[3] = {{"pfa", "1", pfa}, {"pd", "1", pd}, {"threshold", "1", thr}};
        char group[64];
        snprintf(group, sizeof group, "pipelines/%s", reb_eval_spec_pipeline_name(s, k));
        rc = add_table(res, group, "roc", "ROC at the spec's ROC grid point (threshold: score > it)", n, NULL, cols, 3);
        if (!rc) rc = reb_results_attr_number(res, group, "auc", auc);
    }
    return rc;
}

/* ---- figures ---- */

static void fig_pd(cli_plot *cp, const reb_eval_spec *s, const reb_eval_results *r, int axis)
{
    const size_t P = reb_eval_spec_grid_points(s), K = reb_eval_spec_pipelines(s);
    size_t *idx = malloc(P * sizeof *idx), *heads = malloc(P * sizeof *heads);
    double *x = malloc(P * sizeof *x), *y = malloc(P * sizeof *y), *lo = malloc(P * sizeof *lo),
           *hi = malloc(P * sizeof *hi);
    if (!idx || !heads || !x || !y || !lo || !hi) {
        cli_plot_oom(cp);
        goto out;
    }
    /* one panel per combination of the other parameters (at most 7), and one for Pfa */
    size_t n_heads = 0;
    for (size_t g = 0; g < P && n_heads < 7; g++) {
        int seen = 0;
        for (size_t h = 0; h < n_heads; h++) seen |= same_combo(r, heads[h], g, axis);
        if (!seen) heads[n_heads++] = g;
    }
    const char *xname = axis >= 0 ? reb_eval_results_param_name(r, (size_t)axis) : "grid point";
    char xlabel[96], title[200], note[160];
    snprintf(xlabel, sizeof xlabel, "%s%s", xname, strcmp(xname, "snr_db") == 0 ? " [dB]" : "");
    snprintf(title, sizeof title, "Detection against %s: %zu faulty and %zu healthy examples per point", xname,
             reb_eval_spec_repetitions(s), reb_eval_spec_repetitions(s));
    reb_figure *f = cli_plot_figure(cp, n_heads + 1, 420 * (n_heads + 1) + 120, title);
    if (!f) goto out;
    snprintf(note, sizeof note, "detected: score > %.3g, alpha %.3g; bars: 95 %% Wilson intervals",
             reb_eval_spec_threshold(s), pow(10.0, -reb_eval_spec_threshold(s)));
    for (size_t h = 0; h <= n_heads; h++) {
        reb_panel *p = reb_figure_panel(f, h);
        char ptitle[400];
        size_t m = combo_points(r, P, h < n_heads ? heads[h] : heads[0], axis, idx);
        if (h < n_heads) {
            char combo[160];
            combo_text(r, heads[h], axis, combo, sizeof combo);
            snprintf(ptitle, sizeof ptitle, "Pd%s%s (%s)", combo[0] ? " at " : "", combo, note);
            cli_plot_labels(cp, p, xlabel, "Pd [1]", ptitle);
        } else {
            cli_plot_labels(cp, p, xlabel, "Pfa [1]", "Pfa of the healthy examples (all other parameters pooled)");
            cli_plot_ck(cp, reb_panel_add_hline(p, pow(10.0, -reb_eval_spec_threshold(s)), "alpha", REB_COLOR_BLACK),
                        "figure line");
        }
        double top = 1.08; /* the Pfa panel zoomed on its small values when they allow */
        if (h == n_heads) {
            top = 0.3;
            for (size_t k = 0; k < K; k++) top = fmax(top, 1.1 * reb_eval_results_cell(r, (size_t)-1, k)->pfa_hi);
            for (size_t g = 0; g < P; g++)
                for (size_t k = 0; k < K; k++) top = fmax(top, 1.05 * reb_eval_results_cell(r, g, k)->pfa_hi);
            top = fmin(top, 1.08);
        }
        cli_plot_ck(cp, reb_panel_set_ylim(p, -0.03 * top, top), "figure limits");
        cli_plot_ck(cp, reb_panel_set_legend(p, h < n_heads ? REB_LEGEND_TOP_LEFT : REB_LEGEND_TOP_RIGHT), "legend");
        const double span = m > 1 && axis >= 0 ? reb_eval_results_param(r, idx[m - 1], (size_t)axis) -
                                                     reb_eval_results_param(r, idx[0], (size_t)axis)
                                               : 1.0;
        for (size_t k = 0; k < K; k++) {
            for (size_t i = 0; i < m; i++) {
                const size_t g = idx[i];
                /* pipelines side by side: 1 % of the axis span apart */
                x[i] = (axis >= 0 ? reb_eval_results_param(r, g, (size_t)axis) : (double)g) +
                       0.01 * span * ((double)k - 0.5 * (double)(K - 1));
                if (h < n_heads) {
                    const reb_eval_cell *c = reb_eval_results_cell(r, g, k);
                    y[i] = c->pd;
                    lo[i] = c->pd_lo;
                    hi[i] = c->pd_hi;
                } else { /* Pfa pooled over the points sharing this axis value */
                    size_t nf = 0, nh = 0;
                    for (size_t g2 = 0; g2 < P; g2++)
                        if (axis < 0 || reb_eval_results_param(r, g2, (size_t)axis) == reb_eval_results_param(r, g, (size_t)axis)) {
                            nf += reb_eval_results_cell(r, g2, k)->n_false;
                            nh += reb_eval_results_cell(r, g2, k)->n_healthy;
                        }
                    double sd;
                    reb_eval_share(nf, nh, &y[i], &sd, &lo[i], &hi[i]);
                }
            }
            cli_plot_xy(cp, p, x, y, m, reb_eval_spec_pipeline_name(s, k), (int)(k % REB_PLOT_NCOLORS),
                        REB_STYLE_LINE_MARKERS);
            cli_plot_ck(cp, reb_panel_add_errorbars(p, x, lo, hi, m, (int)(k % REB_PLOT_NCOLORS)), "error bars");
        }
    }
    cli_plot_save(cp, f, "evaluate_pd");
out:
    free(idx);
    free(heads);
    free(x);
    free(y);
    free(lo);
    free(hi);
}

static void fig_roc(cli_plot *cp, const reb_eval_spec *s, const reb_eval_results *r, int axis)
{
    char title[256], combo[160], label[80];
    const size_t g = reb_eval_results_roc_point(r);
    combo_text(r, g, -1, combo, sizeof combo);
    (void)axis;
    snprintf(title, sizeof title, "ROC at %s (%zu + %zu examples)", combo[0] ? combo : "the grid point",
             reb_eval_spec_repetitions(s), reb_eval_spec_repetitions(s));
    reb_figure *f = cli_plot_figure(cp, 1, 800, title);
    if (!f) return;
    reb_panel *p = reb_figure_panel(f, 0);
    cli_plot_labels(cp, p, "Pfa [1]", "Pd [1]", "Pd against Pfa over every threshold");
    cli_plot_ck(cp, reb_panel_set_xlim(p, -0.02, 1.02), "figure limits");
    cli_plot_ck(cp, reb_panel_set_ylim(p, -0.02, 1.1), "figure limits");
    cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_BOTTOM_RIGHT), "legend");
    const double diag[2] = {0.0, 1.0};
    reb_series_opts o = cli_plot_opts("chance", REB_COLOR_BLACK, REB_STYLE_LINE);
    o.dashed = 1;
    o.line_width = 1.0;
    cli_plot_ck(cp, reb_panel_add_series(p, diag, diag, 2, &o), "figure series");
    for (size_t k = 0; k < reb_eval_spec_pipelines(s); k++) {
        const double *pfa, *pd;
        double auc;
        size_t n = reb_eval_results_roc(r, k, &pfa, &pd, NULL, &auc);
        snprintf(label, sizeof label, "%s (area %.3f)", reb_eval_spec_pipeline_name(s, k), auc);
        cli_plot_xy(cp, p, pfa, pd, n, label, (int)(k % REB_PLOT_NCOLORS), REB_STYLE_LINE);
    }
    cli_plot_save(cp, f, "evaluate_roc");
}

/* ---- summary lines ---- */

static void report(const reb_eval_spec *s, const reb_eval_results *r, int axis)
{
    const size_t P = reb_eval_spec_grid_points(s), K = reb_eval_spec_pipelines(s);
    for (size_t k = 0; k < K; k++) {
        const int ref = reb_eval_spec_reference(s, k);
        const reb_eval_cell *pool = reb_eval_results_cell(r, (size_t)-1, k);
        const double *pfa, *pd;
        double auc;
        reb_eval_results_roc(r, k, &pfa, &pd, NULL, &auc);
        printf("%-20s Pfa %.3f (%zu/%zu, 95 %% up to %.3f)  ROC area %.3f", reb_eval_spec_pipeline_name(s, k), pool->pfa,
               pool->n_false, pool->n_healthy, pool->pfa_hi, auc);
        if (axis >= 0) {
            reb_eval_check c;
            if (reb_eval_results_check(r, k, (size_t)axis, ref >= 0 ? (size_t)ref : (size_t)-1, &c) == REB_OK) {
                printf("  Pd rises with %s: %s", reb_eval_results_param_name(r, (size_t)axis), c.monotone ? "yes" : "NO");
                if (ref >= 0)
                    printf(", vs %s: %s (worst z %+.1f)", reb_eval_spec_pipeline_name(s, (size_t)ref),
                           c.worst_vs_ref_sd <= 2.0 ? "not worse" : "WORSE", c.worst_vs_ref_sd);
            }
        }
        printf("\n");
        if (P <= 12) {
            printf("%-20s Pd:", "");
            for (size_t g = 0; g < P; g++) printf(" %.2f", reb_eval_results_cell(r, g, k)->pd);
            printf("\n");
        }
    }
}

int cmd_evaluate(int argc, char **argv)
{
    cli_parser ps;
    cli_parser_init(&ps, argc, argv);
    const char *out = NULL;
    size_t threads = cli_cores();
    int resume = 0, quiet = 0, plot = 1, check = 0, id;
    reb_results_format fmt = REB_RESULTS_H5;
    while ((id = cli_next_opt(&ps, CMD, opts)) > 0) {
        switch (id) {
        case O_HELP: help(); return REB_EXIT_OK;
        case O_OUTPUT: out = ps.value; break;
        case O_THREADS:
            if (cli_parse_threads(CMD, ps.value, &threads) != 0) return REB_EXIT_USAGE;
            break;
        case O_RESUME: resume = 1; break;
        case O_FORMAT:
            if (reb_results_format_parse(ps.value, &fmt) != REB_OK) {
                cli_error(CMD, "--format: %s", reb_last_error());
                return REB_EXIT_USAGE;
            }
            break;
        case O_QUIET: quiet = 1; break;
        case O_NO_PLOT: plot = 0; break;
        case O_CHECK: check = 1; break;
        default: break;
        }
    }
    if (id < 0) return REB_EXIT_USAGE;
    if (ps.n_positional != 1) {
        cli_error(CMD, "give one spec file (see 'rebsim evaluate --help')");
        return REB_EXIT_USAGE;
    }
    reb_eval_spec *s;
    if (reb_eval_spec_load(&s, ps.positional[0]) != REB_OK) {
        cli_error(CMD, "%s", reb_last_error());
        return REB_EXIT_FAIL;
    }
    int code = REB_EXIT_OK;
    const size_t total = reb_eval_spec_examples(s);
    if (check) {
        printf("%s: %zu repetitions x %zu grid points x 2 (faulty, healthy) = %zu examples, %zu pipeline(s), "
               "threshold %.3g, %zu chunk file(s)\n", ps.positional[0], reb_eval_spec_repetitions(s),
               reb_eval_spec_grid_points(s), total, reb_eval_spec_pipelines(s), reb_eval_spec_threshold(s),
               (total + reb_eval_spec_chunk(s) - 1) / reb_eval_spec_chunk(s));
        goto done;
    }
    if (!out) {
        cli_error(CMD, "missing -o OUT");
        code = REB_EXIT_USAGE;
        goto done;
    }
    cli_progress pg;
    cli_progress_init(&pg, CMD, quiet, "examples");
    const char *ka = getenv("REB_EVAL_TEST_KILL_AFTER");
    if (ka) pg.kill_after = (size_t)strtoul(ka, NULL, 10);
    /* the run's messages name its configuration's fields (evaluate.h), as dataset's do */
    static const cli_field fields[] = {{"resume", "--resume", 1}, {"threads", "--threads", 0}};
    const cli_names names = {fields, 2, 0, {out, ps.positional[0], NULL, NULL}};
    cli_set_names(&names);
    reb_eval_run_config rc = reb_eval_run_config_default(out);
    rc.threads = threads;
    rc.resume = resume;
    rc.progress = cli_progress_cb;
    rc.progress_user = &pg;
    rc.cancel = cli_cancel; /* SIGINT/SIGTERM: stop after the chunk being written */
    size_t before = 0;
    int lrc = reb_eval_run(s, &rc, &before);
    if (lrc == REB_ECANCELED) {
        char named[1024];
        cli_name_options(reb_last_error(), NULL, named, sizeof named);
        cli_error(CMD, "interrupted by %s: %s", cli_signal_name(cli_interrupted()), named);
        code = REB_EXIT_FAIL;
        goto done;
    } else if (lrc != REB_OK) {
        code = cli_lib_error(CMD, "run", lrc);
        goto done;
    }
    reb_eval_results *r;
    if ((lrc = reb_eval_results_load(&r, s, out)) != REB_OK) {
        code = cli_lib_error(CMD, "results", lrc);
        goto done;
    }
    const int axis = reb_eval_results_axis(r);
    reb_outset *set = NULL;
    reb_results *res = NULL, *csv = NULL;
    char *json = NULL;
    reb_clear_error();
    lrc = reb_outset_create(&set, out);
    if (!lrc) lrc = reb_eval_results_json(r, &json);
    if (!lrc) lrc = reb_outset_add_text(set, "summary.json", json);
    if (!lrc) lrc = reb_results_create(&csv, set, REB_RESULTS_CSV, "pd_pfa");
    if (!lrc) lrc = detection_tables(csv, s, r, 1);
    if (!lrc) lrc = reb_results_close(csv);
    if (!lrc) lrc = reb_results_create(&res, set, fmt, "results");
    if (!lrc) lrc = detection_tables(res, s, r, 0);
    if (!lrc) lrc = roc_tables(res, s, r);
    if (!lrc) lrc = reb_results_close(res);
    if (lrc) code = cli_lib_error(CMD, lrc == REB_ENOMEM && !reb_last_error()[0] ? "out of memory" : "results", lrc);
    if (!code && plot) {
        cli_plot cp;
        if (cli_plot_open(&cp, CMD, set, &code) == 0) {
            char tail[200];
            snprintf(tail, sizeof tail, "rebsim evaluate %s", ps.positional[0]);
            cli_plot_set_footer(&cp, reb_eval_spec_synthetic(s) ? 1 : -1, NULL, NULL, tail);
            fig_pd(&cp, s, r, axis);
            fig_roc(&cp, s, r, axis);
            cli_plot_close(&cp);
        }
    }
    if (!code && (lrc = reb_outset_commit(set))) code = cli_lib_error(CMD, "commit", lrc);
    if (!code && !quiet) {
        printf("evaluated %zu examples in %s (%zu already present): threshold %.3g; pooled Pfa, ROC area at grid "
               "point %zu, checks:\n", total, out, before, reb_eval_spec_threshold(s), reb_eval_results_roc_point(r));
        report(s, r, axis);
    }
    free(json);
    reb_results_destroy(res);
    reb_results_destroy(csv);
    reb_outset_destroy(set);
    reb_eval_results_destroy(r);
done:
    reb_eval_spec_destroy(s);
    return code;
}
