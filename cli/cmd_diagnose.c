/* rebsim diagnose: which fault a record shows - the analysis of `rebsim analyze` (the library's
 * pipeline, analysis.h) with the band chosen by the kurtogram and the fault-class evidence of a
 * bearing (diagnose.h) in the envelope spectrum and in each envelope order spectrum; the verdict
 * and the spectrum it is read from are the library's (report.verdict, summary.json "diagnosis").
 * This file holds the command's options, help, the one human line and the figures; reading,
 * running and writing are cmd_analyze.c's (analyze.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analyze.h"
#include "cli.h"
#include "cli_plot.h"
#include "rebsim/diagnose.h"
#include "rebsim/error.h"

#define CMD "diagnose"

static const cli_opt opts[] = {
    {"help", 0, O_HELP}, {"output", 1, O_OUT}, {"fs", 1, O_FS}, {"variable", 1, O_VARIABLE},
    {"channel", 1, O_CHANNEL}, {"rpm", 1, O_RPM}, {"tacho", 1, O_TACHO}, {"tacho-threshold", 1, O_TACHO_THR},
    {"tacho-hysteresis", 1, O_TACHO_HYST}, {"tacho-ppr", 1, O_TACHO_PPR}, {"tacho-falling", 0, O_TACHO_FALL},
    {"markers", 1, O_MARKERS}, {"marker-order", 1, O_MARKER_ORDER}, {"speed", 1, O_SPEED},
    {"speed-unit", 1, O_SPEED_UNIT}, {"bearing", 1, O_BEARING}, {"elements", 1, O_ELEMENTS},
    {"element-diameter", 1, O_ELEM_D}, {"pitch-diameter", 1, O_PITCH_D}, {"contact-angle", 1, O_ANGLE},
    {"band", 1, O_BAND}, {"criterion", 1, O_CRITERION}, {"levels", 1, O_LEVELS}, {"min-bw", 1, O_MIN_BW},
    {"limits", 1, O_LIMITS}, {"hp", 1, O_HP}, {"band-hi", 1, O_BAND_HI}, {"lp", 1, O_LP},
    {"prewhiten", 0, O_PREWHITEN}, {"alpha", 1, O_ALPHA}, {"slip", 1, O_SLIP},
    {"harmonics", 1, O_COMB_HARMONICS}, {"sidebands", 1, O_SIDEBANDS}, {"format", 1, O_FORMAT},
    {"threads", 1, O_THREADS}, {"plot", 0, O_PLOT}, {"quiet", 0, O_QUIET}, {NULL, 0, 0},
};

static void help(void)
{
    const reb_pipeline_config c = reb_pipeline_config_default(1.0);
    const reb_diag_config d = reb_diag_config_default(1.0);
    printf(
        "usage: rebsim diagnose SIGNAL (--rpm R | --tacho F | --markers F | --speed F)\n"
        "                       (--bearing NAME | --elements N --element-diameter D --pitch-diameter P) -o DIR\n"
        "       rebsim diagnose FOLDER -o DIR     (a folder of 'rebsim generate': its speed and bearing)\n\n"
        "Which fault the record shows (docs/diagnose.md): the envelope of the band the fast kurtogram\n"
        "chooses, and in its envelope spectrum (and each envelope order spectrum) the evidence of each fault\n"
        "class of the bearing - a comb of lines h f1 (1 + slip) + s f_mod against the spectrum's median\n"
        "floor, scored as -log10 of its false-alarm probability:\n"
        "  outer race       BPFO x shaft, harmonics\n"
        "  inner race       BPFI x shaft, harmonics with shaft-rate sidebands\n"
        "  rolling element  BSF x shaft (2 x BSF at h = 2), harmonics with cage-rate sidebands, and FTF\n"
        "  cage             FTF x shaft, harmonics\n"
        "The verdict is the class of the largest score above -log10(alpha / classes tested), else 'no\n"
        "fault found'; it is read from the primary spectrum: the order spectrum of the tacho markers, else\n"
        "of the pre-generated markers, else of the markers from --speed, else (a constant --rpm) the\n"
        "envelope spectrum in Hz. SIGNAL: any file 'rebsim analyze' reads (a CWRU .mat: --variable\n"
        "X<n>_DE_time, the rpm then from X<n>RPM).\n\n"
        "input and speed:\n"
        "  --fs HZ --variable NAME --channel N   as 'rebsim analyze'\n"
        "  --rpm R                 constant shaft speed in rev/min\n"
        "  --tacho F               tacho pulse train (same rate and length as SIGNAL)\n"
        "  --tacho-threshold V --tacho-hysteresis V --tacho-ppr N [%u] --tacho-falling   its trigger\n"
        "  --markers F             pre-generated markers (array or CSV with t_s), --marker-order X cycles\n"
        "                          per shaft revolution (needed)\n"
        "  --speed F               shaft speed array (same rate and length), --speed-unit hz|rpm [hz]\n"
        "bearing (one of):\n"
        "  --bearing NAME          catalogue bearing (see 'rebsim bearing --list') [a folder's]\n"
        "  --elements N --element-diameter D --pitch-diameter P [--contact-angle DEG]   a geometry\n"
        "band (docs/diagnose.md):\n"
        "  --band auto|fixed       auto: the fast kurtogram's band [auto]; fixed: --hp .. --band-hi\n"
        "  --criterion C           auto's: envelope (the kurtosis of each band's squared-envelope spectrum)\n"
        "                          [default] or kurtosis (Antoni's, of the complex envelope)\n"
        "  --levels N              kurtogram levels [7, or the most the record allows]\n"
        "  --min-bw HZ             auto among bands at least this wide [2 x --lp]\n"
        "  --limits LO,HI          ... with edges in LO..HI Hz [--lp,fs/2.56]; HI 0 = the Nyquist frequency\n"
        "  --hp HZ --band-hi HZ    the fixed band [%g, %g = none]\n"
        "  --lp HZ                 envelope low-pass [%g]; the classes are read up to 0.8 x it\n"
        "  --prewhiten             cepstral pre-whitening first (Randall & Sawalhi 2011)\n"
        "detector:\n"
        "  --alpha A               probability that noise alone gets any verdict, 0 < A < 1 [%g]\n"
        "  --slip REL              largest relative slip of the lines, 0 <= REL < 0.2 [%g]\n"
        "  --harmonics N           harmonics per comb, 1..%u [%u]\n"
        "  --sidebands N           sidebands each side (inner, rolling element), 0..%u [%u]\n"
        "output:\n"
        "  -o, --output DIR        output folder (created; files replaced) - required\n"
        "  --format h5|mat|npy|csv result files [h5], the tables of 'rebsim analyze' (and kurtogram)\n"
        "  --threads N             threads, 0 = every core [0]\n"
        "  --plot                  plot_diagnosis (the primary spectrum, one panel per class with its comb\n"
        "                          at the best slip) and, with --band auto, plot_kurtogram (the map)\n"
        "  --quiet                 print nothing on success\n"
        "  -h, --help              this text\n\n"
        "summary.json holds everything 'rebsim analyze' writes (envelope.diagnosis, marker_sets.S.diagnosis)\n"
        "and \"diagnosis\": the primary spectrum's verdict, threshold, the scores of the classes and their\n"
        "lines. One line on stdout: the verdict, its score and the others'.\n",
        c.tacho.pulses_per_rev, c.envelope.hp_hz, c.envelope.bp_hi_hz, c.envelope.lp_hz, d.alpha, d.tol_rel,
        REB_DIAG_MAX_HARMONICS, d.harmonics, REB_DIAG_MAX_SIDEBANDS, d.sidebands);
}

int diagnose_check_args(const args *a)
{
    const reb_diag_config *d = &a->cfg.diagnose.cfg;
    if (!(d->alpha > 0.0 && d->alpha < 1.0)) {
        cli_error(CMD, "--alpha: %g must be in (0, 1)", d->alpha);
        return -1;
    }
    if (!(d->tol_rel >= 0.0 && d->tol_rel < 0.2)) {
        cli_error(CMD, "--slip: %g must be in [0, 0.2)", d->tol_rel);
        return -1;
    }
    if (d->harmonics < 1 || d->harmonics > REB_DIAG_MAX_HARMONICS) {
        cli_error(CMD, "--harmonics: %u is outside 1..%u", d->harmonics, REB_DIAG_MAX_HARMONICS);
        return -1;
    }
    if (d->sidebands > REB_DIAG_MAX_SIDEBANDS) {
        cli_error(CMD, "--sidebands: %u is outside 0..%u", d->sidebands, REB_DIAG_MAX_SIDEBANDS);
        return -1;
    }
    const int geom = a->geom_n != 0.0 || a->geom_d != 0.0 || a->geom_D != 0.0 || a->geom_angle_deg != 0.0;
    if (geom && a->bearing) {
        cli_error(CMD, "give either --bearing or a geometry (--elements ...), not both");
        return -1;
    }
    if (geom && !(a->geom_n > 0.0 && a->geom_d > 0.0 && a->geom_D > 0.0)) {
        cli_error(CMD, "a geometry needs --elements, --element-diameter and --pitch-diameter (all > 0)");
        return -1;
    }
    if (geom && a->geom_n != floor(a->geom_n)) {
        cli_error(CMD, "--elements: %g is not a whole number", a->geom_n);
        return -1;
    }
    return 0;
}

int diagnose_prepare(args *a)
{
    reb_pipeline_config *c = &a->cfg;
    c->diagnose.enable = 1;
    if (!a->band_given) c->band.select = REB_PIPELINE_BAND_KURTOGRAM;
    reb_bearing_geometry g;
    const char *name = a->bearing ? a->bearing : a->geom_n > 0.0 ? NULL : a->folder_bearing[0] ? a->folder_bearing : NULL;
    const double *geo = a->geom_n > 0.0 ? (const double[4]){a->geom_n, a->geom_d, a->geom_D, a->geom_angle_deg}
                        : !name && a->folder_geom[0] > 0.0 ? a->folder_geom : NULL;
    if (name) {
        const reb_bearing_entry *e = NULL;
        if (reb_bearing_lookup(name, &e) != REB_OK) return cli_lib_error(CMD, "--bearing", REB_ENODATA), -1;
        g = e->geometry;
        snprintf(a->bearing_name, sizeof a->bearing_name, "%s", e->name);
    } else if (geo) {
        g.n_elements = (size_t)geo[0];
        g.element_diameter = geo[1];
        g.pitch_diameter = geo[2];
        g.contact_angle_rad = geo[3] * REB_CLI_PI / 180.0;
        if (reb_bearing_validate(&g) != REB_OK) return cli_lib_error(CMD, "bearing geometry", REB_EINVAL), -1;
        snprintf(a->bearing_name, sizeof a->bearing_name, "geometry: %zu elements, d = %g, D = %g, %g deg",
                 g.n_elements, g.element_diameter, g.pitch_diameter, geo[3]);
    } else {
        cli_error(CMD, "no bearing: give --bearing NAME (see 'rebsim bearing --list') or --elements, "
                       "--element-diameter and --pitch-diameter");
        return -1;
    }
    c->diagnose.has_bearing = 1;
    c->diagnose.bearing = g;
    return 0;
}

/* "in the envelope spectrum" / "in the envelope order spectrum of the tacho markers" */
static void spectrum_text(char *buf, size_t cap, const reb_pipeline_set *S)
{
    if (S) snprintf(buf, cap, "in the envelope order spectrum of the %s markers", S->label);
    else snprintf(buf, cap, "in the envelope spectrum");
}

int diagnose_line(const reb_pipeline *p, char **line)
{
    *line = NULL;
    const reb_pipeline_report *R = reb_pipeline_report_get(p);
    if (!R->verdict) {
        const char *why = "no spectrum was diagnosed";
        for (size_t i = 0; i < R->n_notes; i++)
            if (strncmp(R->notes[i], "diagnosis skipped", 17) == 0) why = R->notes[i];
        cli_error(CMD, "no diagnosis: %s", why);
        return -1;
    }
    const reb_diag_report *C = &R->verdict->classes;
    char where[96], others[400] = "", band[160];
    spectrum_text(where, sizeof where, R->verdict_set);
    size_t len = 0;
    for (int k = 0; k < REB_DIAG_NCLASSES; k++) {
        if (k == C->verdict || len + 60 >= sizeof others) continue;
        char v[32];
        if (C->tested[k]) snprintf(v, sizeof v, "%.3g", C->cls[k].score);
        else snprintf(v, sizeof v, "untested");
        len += (size_t)snprintf(others + len, sizeof others - len, "%s%s %s", len ? ", " : "", reb_diag_class_label(k), v);
    }
    if (R->band.kurtogram)
        snprintf(band, sizeof band, "band %.0f..%.0f Hz (kurtogram, %s criterion)", R->band.chosen.lo_hz,
                 R->band.chosen.hi_hz, R->band.criterion == REB_KURTOGRAM_KURTOSIS ? "kurtosis" : "envelope");
    else
        snprintf(band, sizeof band, "band %.0f..%.0f Hz (fixed)", R->envelope.hp_hz,
                 R->envelope.bp_hi_hz > 0.0 ? R->envelope.bp_hi_hz : 0.5 * R->fs_hz);
    char text[1024];
    if (C->verdict != REB_DIAG_NONE)
        snprintf(text, sizeof text, "rebsim diagnose: %s: score %.3g > threshold %.3g (%s) %s; %s%s, shaft %.4g Hz (%s)",
                 reb_diag_class_label(C->verdict), C->cls[C->verdict].score, C->threshold, others, where, band,
                 R->prewhitened ? ", pre-whitened" : "", R->mean_shaft_hz, R->mean_shaft_source);
    else
        snprintf(text, sizeof text, "rebsim diagnose: no fault found: every score <= threshold %.3g (%s) %s; %s%s, "
                                    "shaft %.4g Hz (%s)",
                 C->threshold, others, where, band, R->prewhitened ? ", pre-whitened" : "", R->mean_shaft_hz,
                 R->mean_shaft_source);
    if (!(*line = strdup(text))) {
        cli_error(CMD, "out of memory");
        return -1;
    }
    return 0;
}

/* One panel: the spectrum up to xmax with the class's comb at its best slip (harmonics solid
 * colour, sidebands grey) and the bins found marked. */
static void comb_panel(cli_plot *cp, reb_panel *pn, const reb_results_table *t, double xmax, int k,
                       const reb_diag_report *C, const char *unit, double shaft)
{
    const reb_diag_comb_result *r = &C->cls[k];
    const reb_diag_comb *cb = &C->comb[k];
    char title[300], xl[64];
    const char *sym[REB_DIAG_NCLASSES] = {"BPFO", "BPFI", "BSF", "FTF"};
    if (strcmp(unit, "Hz") == 0)
        snprintf(title, sizeof title, "%s: %s = %.4g Hz (%.4g x shaft), %s", reb_diag_class_label(k), sym[k], cb->f1,
                 cb->f1 / shaft, C->tested[k] ? "" : "not tested (fewer than 2 usable lines)");
    else
        snprintf(title, sizeof title, "%s: %s = %.4g x shaft, %s", reb_diag_class_label(k), sym[k], cb->f1,
                 C->tested[k] ? "" : "not tested (fewer than 2 usable lines)");
    if (C->tested[k]) {
        size_t l = strlen(title);
        snprintf(title + l, sizeof title - l, "score %.3g%s, slip %+.2f %%", r->score,
                 k == C->verdict ? " > threshold: the verdict" : r->score > C->threshold ? " > threshold" : "",
                 100.0 * r->slip);
    }
    snprintf(xl, sizeof xl, "%s", strcmp(unit, "Hz") == 0 ? "Frequency [Hz]" : "Shaft order [1]");
    cli_plot_labels(cp, pn, xl, "Amplitude", title);
    size_t nb = t->n;
    const double last = (double)(nb - 1) * t->axis_step;
    if (xmax > last) xmax = last;
    size_t m = (size_t)(xmax / t->axis_step) + 1;
    if (m > nb) m = nb;
    cli_plot_line(cp, pn, t->axis_start, t->axis_step, t->columns[0].x, m, "spectrum", REB_COLOR_BLACK);
    cli_plot_ck(cp, reb_panel_set_xlim(pn, 0.0, xmax), "figure limits");
    double fx[REB_DIAG_MAX_LINES], fy[REB_DIAG_MAX_LINES];
    size_t nf = 0;
    for (size_t i = 0; i < r->n_lines; i++) {
        const reb_diag_line *L = &r->lines[i];
        if (!(L->position <= xmax)) continue;
        cli_plot_ck(cp, reb_panel_add_vline(pn, L->position, NULL, L->sideband ? 7 : k), "figure line");
        fx[nf] = L->f_found;
        fy[nf++] = L->amplitude;
    }
    if (nf) {
        reb_series_opts o = cli_plot_opts("line found (largest bin of its slip cell)", k, REB_STYLE_MARKERS);
        cli_plot_ck(cp, reb_panel_add_series(pn, fx, fy, nf, &o), "figure series");
        cli_plot_ck(cp, reb_panel_set_legend(pn, REB_LEGEND_TOP_RIGHT), "legend");
    }
}

void diagnose_draw(const args *a, cli_plot *cp, const reb_pipeline *p)
{
    const reb_pipeline_report *R = reb_pipeline_report_get(p);
    const reb_pipeline_set *S = R->verdict_set;
    const reb_pipeline_diagnosis *D = R->verdict;
    char group[64] = "", where[96], title[512], safe[200];
    if (S) snprintf(group, sizeof group, "marker_sets/%s", S->label);
    const reb_results_table *t = reb_pipeline_table_find(p, S ? group : NULL, S ? "order_spectrum" : "envelope_spectrum");
    if (!t || !D) return;
    const reb_diag_report *C = &D->classes;
    const char *unit = S ? "order" : "Hz";
    const double shaft = S ? 1.0 : R->mean_shaft_hz;
    /* the range the classes were read in: up to the highest member any class used */
    double xmax = 0.0;
    for (int k = 0; k < REB_DIAG_NCLASSES; k++)
        for (size_t i = 0; i < C->cls[k].n_lines; i++) xmax = fmax(xmax, C->cls[k].lines[i].position);
    xmax = xmax > 0.0 ? 1.08 * xmax : (double)(t->n - 1) * t->axis_step;
    spectrum_text(where, sizeof where, S);
    cli_plot_text(safe, sizeof safe, a->input);
    snprintf(title, sizeof title, "%s: %s (threshold %.3g) %s", safe,
             C->verdict == REB_DIAG_NONE ? "no fault found" : reb_diag_class_label(C->verdict), C->threshold, where);
    reb_figure *f = cli_plot_figure(cp, REB_DIAG_NCLASSES, 1500, title);
    if (f) {
        for (int k = 0; k < REB_DIAG_NCLASSES; k++) comb_panel(cp, reb_figure_panel(f, (size_t)k), t, xmax, k, C, unit, shaft);
        cli_plot_save(cp, f, "plot_diagnosis");
    }
    const reb_results_table *kt = reb_pipeline_table_find(p, NULL, "kurtogram");
    if (R->band.kurtogram && kt) {
        const reb_kurtogram_band *b = &R->band.chosen;
        snprintf(title, sizeof title, "Fast kurtogram of %s%s", safe, R->prewhitened ? " (pre-whitened)" : "");
        char pt[200];
        snprintf(pt, sizeof pt, "chosen: %.0f..%.0f Hz, level %.2f, %s %.3g (bands >= %g Hz wide in %g..%g Hz)",
                 b->lo_hz, b->hi_hz, b->level, R->band.criterion == REB_KURTOGRAM_KURTOSIS ? "kurtosis" : "criterion",
                 b->kurtosis, R->band.min_bw_hz, R->band.f_lo_hz, R->band.f_hi_hz > 0 ? R->band.f_hi_hz : 0.5 * R->fs_hz);
        reb_figure *fk = cli_plot_figure(cp, 1, 700, title);
        if (fk) {
            cli_panel_kurtogram(cp, reb_figure_panel(fk, 0), kt, R->fs_hz, b->row, b->lo_hz, b->hi_hz,
                                R->band.criterion == REB_KURTOGRAM_KURTOSIS ? "Kurtosis of the complex envelope [1]"
                                                                            : "Kurtosis of the squared-envelope spectrum [1]",
                                pt);
            cli_plot_save(cp, fk, "plot_kurtogram");
        }
    }
}

int cmd_diagnose(int argc, char **argv)
{
    args a;
    analyze_defaults(&a, CMD, 1, opts, help);
    int r = analyze_parse(argc, argv, &a);
    int status = r > 0 ? REB_EXIT_OK : r < 0 ? REB_EXIT_USAGE : analyze_run(&a);
    analyze_free(&a);
    return status;
}
