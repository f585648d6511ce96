/* rebsim program: the signal, envelope band and tacholess options shared by `rebsim speed` and
 * `rebsim map` (cli_runup.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "cli_runup.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "rebsim/bearing.h"
#include "rebsim/envelope.h"
#include "rebsim/error.h"

void cli_runup_signal_init(cli_runup_signal *s)
{
    memset(s, 0, sizeof *s);
    s->order = NAN;
    s->file_rpm = NAN;
    const reb_envelope_config e = reb_envelope_config_default(0, 1.0);
    s->hp_hz = e.hp_hz;
    s->band_hi_hz = e.bp_hi_hz;
    s->lp_hz = e.lp_hz;
    s->filter_order = e.order;
    s->format = REB_RESULTS_H5;
    s->fault_label = "fault order";
}

int cli_runup_signal_option(cli_runup_signal *s, const char *cmd, int id, const char *v)
{
    size_t k = 0;
    switch (id) {
    case CLI_RU_FS: return cli_parse_double(cmd, "fs", v, &s->fs_hz) ? -1 : 1;
    case CLI_RU_VARIABLE: s->variable = v; return 1;
    case CLI_RU_CHANNEL:
        s->channel_given = 1;
        return cli_parse_size(cmd, "channel", v, &s->channel) ? -1 : 1;
    case CLI_RU_ORDER:
        if (cli_parse_double(cmd, "order", v, &s->order)) return -1;
        if (!(s->order > 0.0)) {
            cli_error(cmd, "--order: %g must be > 0 (cycles of the component per shaft revolution)", s->order);
            return -1;
        }
        return 1;
    case CLI_RU_BEARING: s->bearing = v; return 1;
    case CLI_RU_FAULT: s->fault = v; return 1;
    case CLI_RU_HP: return cli_parse_double(cmd, "hp", v, &s->hp_hz) ? -1 : 1;
    case CLI_RU_BAND_HI: return cli_parse_double(cmd, "band-hi", v, &s->band_hi_hz) ? -1 : 1;
    case CLI_RU_LP: return cli_parse_double(cmd, "lp", v, &s->lp_hz) ? -1 : 1;
    case CLI_RU_FORDER:
        if (cli_parse_size(cmd, "filter-order", v, &k)) return -1;
        if (k < 1 || k > 16) {
            cli_error(cmd, "--filter-order: %zu outside 1..16", k);
            return -1;
        }
        s->filter_order = (int)k;
        return 1;
    case CLI_RU_FORMAT:
        if (reb_results_format_parse(v, &s->format) != REB_OK) {
            cli_error(cmd, "--format: %s", reb_last_error());
            return -1;
        }
        return 1;
    default: return 0;
    }
}

void cli_runup_signal_help(void)
{
    cli_runup_signal d;
    cli_runup_signal_init(&d);
    printf("input:\n"
           "  --fs HZ                 sample rate in Hz (needed for .f32/.f64, text without time, .mat)\n"
           "  --variable NAME         .mat variable or text column of the signal [the only one]\n"
           "  --channel N             audio channel / text column, 0-based [0; required for multi-channel audio]\n"
           "  --order X               characteristic (fault) order, events per shaft revolution [folder's]\n"
           "  --bearing NAME --fault KIND  the order from the catalogue ('rebsim bearing --list'); KIND outer,\n"
           "                          inner, ball, ball2, cage\n"
           "envelope band (zero-phase Butterworth, as rebsim analyze):\n"
           "  --hp HZ                 high-pass before the envelope, 0 = none [%g]\n"
           "  --band-hi HZ            upper band edge, 0 = none [%g]\n"
           "  --lp HZ                 envelope low-pass [%g]\n"
           "  --filter-order N        Butterworth order per pass, 1..16 [%d]\n"
           "  --format h5|mat|npy|csv result files: one HDF5 file, one MAT file, one .npy per column, or\n"
           "                          CSV tables [%s]\n",
           d.hp_hz, d.band_hi_hz, d.lp_hz, d.filter_order, reb_results_format_name(d.format));
}

static int is_dir(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

/* A generate folder: its signal, speed and marker files, order, fault and pulse. */
static int load_folder(const char *cmd, cli_runup_signal *s, char *sig_path, size_t cap)
{
    cli_folder f;
    if (cli_folder_load(cmd, s->input, &f) != 0) return -1;
    snprintf(sig_path, cap, "%s", f.signal);
    memcpy(s->folder_speed, f.speed, sizeof s->folder_speed);
    memcpy(s->folder_marker, f.marker, sizeof s->folder_marker);
    if (isnan(s->order) && !s->bearing) s->order = f.order;
    if (!s->fault && f.fault[0]) s->fault_label = cli_fault_line_name(f.fault, "fault order");
    s->builtin_pulse = f.builtin_pulse;
    s->from_folder = 1;
    return 0;
}

int cli_runup_load(const char *cmd, cli_runup_signal *s)
{
    char *path = s->sig_file;
    const size_t cap = sizeof s->sig_file;
    if (!s->input) {
        cli_error(cmd, "no SIGNAL given (a signal file or a folder of 'rebsim generate'; see 'rebsim %s --help')", cmd);
        return -1;
    }
    if (is_dir(s->input) && load_folder(cmd, s, path, cap) != 0) return -1;
    s->sig_path = s->from_folder ? path : s->input;
    reb_read_options ro = reb_read_options_default();
    ro.fs_hz = s->fs_hz;
    ro.variable = s->variable;
    ro.channel = s->channel;
    cli_prefetch_signal(&s->pf, s->sig_path, &ro);
    if (s->prefetch) s->prefetch(s, s->prefetch_ctx, &s->pf);
    cli_prefetch_run(&s->pf);
    if (cli_read_signal(cmd, "signal", s->sig_path, &ro, s->channel_given || s->from_folder, &s->sig) != 0) return -1;
    int rc;
    if (s->bearing || s->fault) {
        const reb_bearing_entry *e = NULL;
        reb_fault_kind kind;
        if (!s->bearing || !s->fault) {
            cli_error(cmd, "--bearing and --fault go together (the order of a fault of a catalogue bearing)");
            return -1;
        }
        if ((rc = reb_bearing_lookup(s->bearing, &e)) != REB_OK || (rc = reb_fault_kind_parse(s->fault, &kind)) != REB_OK ||
            (rc = reb_bearing_order(&e->geometry, kind, &s->order)) != REB_OK)
            return cli_lib_error(cmd, "--bearing/--fault", rc), -1;
        s->fault_label = cli_fault_line_name(s->fault, "fault order");
    }
    /* a CWRU-style .mat file stores the rpm next to the signal (X130_DE_time, X130RPM) */
    const char *v = s->variable;
    if (!s->from_folder && v && reb_file_kind_from_path(s->sig_path) == REB_FILE_MAT && v[0] == 'X') {
        size_t d = 1;
        while (v[d] >= '0' && v[d] <= '9') d++;
        if (d > 1 && v[d] == '_' && d < 32) {
            snprintf(s->file_rpm_var, sizeof s->file_rpm_var, "%.*sRPM", (int)d, v);
            reb_read_options rr = reb_read_options_default();
            rr.fs_hz = 1.0;
            rr.variable = s->file_rpm_var;
            reb_signal aux = {0};
            if (reb_signal_read(&aux, s->sig_path, &rr) == REB_OK && aux.n == 1 && aux.x[0] > 0.0) s->file_rpm = aux.x[0];
            else s->file_rpm_var[0] = '\0';
            reb_signal_free(&aux);
            reb_clear_error();
        }
    }
    return 0;
}

void cli_runup_signal_free(cli_runup_signal *s)
{
    reb_signal_free(&s->sig);
    cli_prefetch_free(&s->pf);
}

int cli_runup_read_same(const char *cmd, const cli_runup_signal *s, const char *path, const char *what, double **out)
{
    reb_read_options o = reb_read_options_default();
    o.fs_hz = s->sig.fs_hz;
    reb_signal a = {0};
    int rc = cli_signal_read(&a, path, &o, NULL);
    if (rc != REB_OK) return cli_lib_error(cmd, what, rc), -1;
    if (a.n != s->sig.n || fabs(a.fs_hz - s->sig.fs_hz) > 1e-6 * s->sig.fs_hz) {
        cli_error(cmd, "%s %s has %zu samples at %g Hz, the signal %zu at %g Hz (they must match)", what, path, a.n,
                  a.fs_hz, s->sig.n, s->sig.fs_hz);
        reb_signal_free(&a);
        return -1;
    }
    *out = a.x;
    return 0;
}

/* ---- tacholess speed ---- */

void cli_tacholess_init(cli_tacholess *t)
{
    memset(t, 0, sizeof *t);
    t->c = reb_tacholess_config_default(1.0, 0, 1.0, 1.0, 2.0);
    t->c.bandwidth_hz = NAN; /* the library's default for the order and range, unless given */
}

int cli_tacholess_option(cli_tacholess *t, const char *cmd, int id, const char *v)
{
    reb_tacholess_config *c = &t->c;
    size_t k = 0;
    double *list = NULL;
    size_t nl = 0;
    switch (id) {
    case CLI_TL_RANGE:
        if (cli_parse_list(cmd, "rpm-range", v, &list, &nl)) return -1;
        if (nl != 2 || !(list[0] > 0.0) || !(list[1] > list[0])) {
            cli_error(cmd, "--rpm-range: '%s' must be LO,HI in rpm with 0 < LO < HI", v);
            free(list);
            return -1;
        }
        c->rpm_lo = list[0];
        c->rpm_hi = list[1];
        t->have_range = 1;
        free(list);
        return 1;
    case CLI_TL_START: return cli_parse_double(cmd, "start-rpm", v, &c->start_rpm) ? -1 : 1;
    case CLI_TL_SOURCE:
        if (strcmp(v, "envelope") == 0) c->source = REB_TACHOLESS_ENVELOPE;
        else if (strcmp(v, "direct") == 0) c->source = REB_TACHOLESS_DIRECT;
        else {
            cli_error(cmd, "--track: '%s' is neither envelope nor direct", v);
            return -1;
        }
        return 1;
    case CLI_TL_HARMONICS:
        if (cli_parse_size(cmd, "track-harmonics", v, &k)) return -1;
        c->harmonics = k > 1000 ? 1000u : (unsigned)k;
        return 1;
    case CLI_TL_WINDOW: return cli_parse_double(cmd, "track-window", v, &c->window_s) ? -1 : 1;
    case CLI_TL_HOP: return cli_parse_double(cmd, "track-hop", v, &c->hop_s) ? -1 : 1;
    case CLI_TL_SPEEDS: return cli_parse_size(cmd, "track-speeds", v, &c->n_speeds) ? -1 : 1;
    case CLI_TL_ACCEL: return cli_parse_double(cmd, "track-accel", v, &c->accel_rpm_s) ? -1 : 1;
    case CLI_TL_BANDWIDTH: return cli_parse_double(cmd, "bandwidth", v, &c->bandwidth_hz) ? -1 : 1;
    case CLI_TL_ITER:
        if (cli_parse_size(cmd, "iterations", v, &k)) return -1;
        c->iterations = k > 1000 ? 1000u : (unsigned)k;
        return 1;
    case CLI_TL_RHARM:
        if (cli_parse_size(cmd, "refine-harmonics", v, &k)) return -1;
        c->refine_harmonics = k > 1000 ? 1000u : (unsigned)k;
        return 1;
    default: return 0;
    }
}

/* The library's messages name its fields ("tacholess: harmonics 0 outside 1..64"); the options
 * that set them are listed in --help, so the message is passed on with the option added. */
const char *cli_tacholess_option_of(const char *msg)
{
    static const char *const map[][2] = {
        /* the more specific phrases first */
        {"refinement harmonics", "--refine-harmonics"}, {"refinement bandwidth", "--bandwidth"},
        {"smoothing bandwidth", "--bandwidth"},         {"refinement iterations", "--iterations"},
        {"the component", "--rpm-range or --lp"},       {"candidate speeds", "--track-speeds"},
        {"speed range", "--rpm-range"},                 {"start speed", "--start-rpm"},
        {"harmonics", "--track-harmonics"},             {"smoothness", "--track-accel"},
        {"envelope low-pass", "--lp"},                  {"analysed band", "--lp"},
        {"record of", "the signal's length"},           {"window", "--track-window"},
        {"hop", "--track-hop"},                         {"order", "--order"},
    };
    if (strstr(msg, "cancelled")) return NULL; /* REB_ECANCELED: no option to blame */
    for (size_t i = 0; i < sizeof map / sizeof *map; i++)
        if (strstr(msg, map[i][0])) return map[i][1];
    return NULL;
}

int cli_tacholess_config(const char *cmd, const cli_tacholess *t, double fs_hz, size_t n, double order, double hp_hz,
                         double band_hi_hz, double lp_hz, int filter_order, reb_tacholess_config *out)
{
    if (!t->have_range) {
        cli_error(cmd, "--rpm-range LO,HI is needed: the shaft speeds (rpm) to search");
        return -1;
    }
    /* the library's bandwidth default depends on the order and the range */
    const double o = order > 0.0 ? order : 1.0;
    reb_tacholess_config d = reb_tacholess_config_default(fs_hz, n, o, t->c.rpm_lo, t->c.rpm_hi);
    *out = t->c;
    out->fs_hz = fs_hz;
    out->n = n;
    out->order = order;
    out->hp_hz = hp_hz;
    out->bp_hi_hz = band_hi_hz;
    out->lp_hz = lp_hz;
    out->filter_order = filter_order;
    if (isnan(out->bandwidth_hz)) out->bandwidth_hz = d.bandwidth_hz;
    out->cancel = cli_cancel; /* SIGINT/SIGTERM: the estimator stops within 64 frames */
    out->cancel_user = NULL;
    return 0;
}

int cli_tacholess_run(const char *cmd, const cli_tacholess *t, const cli_runup_signal *s, double order,
                      double *speed_hz, reb_tacholess_report *rep, reb_tacholess **keep)
{
    if (!t->have_range) {
        cli_error(cmd, "--rpm-range LO,HI is needed: the shaft speeds (rpm) to search");
        return -1;
    }
    if (!(order > 0.0)) {
        cli_error(cmd, "--order X (or --bearing/--fault, or a generate folder) is needed: the order of the tracked "
                       "component (e.g. BPFO 4.88 in the envelope, 1 for the 1x shaft line with --track direct)");
        return -1;
    }
    reb_tacholess_config c;
    if (cli_tacholess_config(cmd, t, s->sig.fs_hz, s->sig.n, order, s->hp_hz, s->band_hi_hz, s->lp_hz,
                             s->filter_order, &c) != 0)
        return -1;
    reb_tacholess *o = NULL;
    int rc = reb_tacholess_create(&o, &c);
    if (rc == REB_OK) rc = reb_tacholess_execute(o, s->sig.x, speed_hz, rep);
    if (rc != REB_OK) {
        const char *msg = reb_last_error(), *opt = cli_tacholess_option_of(msg);
        if (opt) cli_error(cmd, "%s (%s)", msg[0] ? msg : reb_strerror(rc), opt);
        else cli_lib_error(cmd, "tacholess speed", rc);
        reb_tacholess_destroy(o);
        return -1;
    }
    if (keep) *keep = o;
    else reb_tacholess_destroy(o);
    return 0;
}

void cli_tacholess_help(void)
{
    const reb_tacholess_config d = reb_tacholess_config_default(25000.0, 0, 4.88, 500.0, 1500.0);
    printf("tacholess speed (library tacholess.h: STFT ridge of the component over its harmonics, dynamic\n"
           "programming, then phase demodulation around it; docs/runup.md):\n"
           "  --rpm-range LO,HI       shaft speeds to search, rpm (required)\n"
           "  --start-rpm R           speed at the start of the record, rpm [free]\n"
           "  --track envelope|direct track the component (--order) in the envelope (bearing-fault impacts:\n"
           "                          the hybrid model has no shaft line) or in the signal as given (a 1x\n"
           "                          shaft line, --order 1) [envelope]\n"
           "  --track-harmonics N     harmonics of the component scored in the ridge search, 1..64 [%u]\n"
           "  --track-window S        STFT window, s [4 periods of the slowest fundamental (8 with --track\n"
           "                          direct)]\n"
           "  --track-hop S           STFT hop, s [window / 8]\n"
           "  --track-speeds N        candidate speeds over the range, 16..65535 [%zu]\n"
           "  --track-accel RPM/S     ridge smoothness: a speed change at this rate costs one unit of\n"
           "                          evidence per frame [%g]\n"
           "  --bandwidth HZ          refinement bandwidth, Hz; 0 = the ridge only [min(3, order x LO / 240)]\n"
           "  --iterations N          refinement passes, 1..20 [%u]\n"
           "  --refine-harmonics N    harmonics used by the refinement [%u]\n",
           d.harmonics, d.n_speeds, d.accel_rpm_s, d.iterations, d.refine_harmonics);
}

int cli_runup_next(cli_parser *p, const char *cmd, const cli_opt *opts, cli_runup_signal *s, cli_tacholess *t)
{
    int id;
    while ((id = cli_next_opt(p, cmd, opts)) > 0) {
        int r = cli_runup_signal_option(s, cmd, id, p->value);
        if (r == 0) r = cli_tacholess_option(t, cmd, id, p->value);
        if (r < 0) return -1;
        if (r == 0) return id;
    }
    return id;
}

int cli_runup_finish(const cli_parser *p, const char *cmd, cli_runup_signal *s, const char *outdir)
{
    if (p->n_positional != 1) {
        if (p->n_positional) cli_error(cmd, "one SIGNAL only");
        else cli_error(cmd, "no SIGNAL given (see 'rebsim %s --help')", cmd);
        return -1;
    }
    s->input = p->positional[0];
    if (!outdir) return cli_error(cmd, "-o/--output DIR is required"), -1;
    return 0;
}

int cli_runup_summary(const char *cmd, reb_outset *set, reb_results *res, json_t *js)
{
    char *text = json_dumps(js, JSON_INDENT(2) | JSON_REAL_PRECISION(12));
    size_t len = text ? strlen(text) : 0;
    char *nl = text ? realloc(text, len + 2) : NULL;
    if (!nl) {
        free(text);
        cli_error(cmd, "out of memory");
        return -1;
    }
    memcpy(nl + len, "\n", 2);
    int rc = cli_results_summary_attrs(res, nl);
    if (rc == REB_OK) rc = reb_results_close(res);
    if (rc != REB_OK) {
        free(nl);
        return cli_lib_error(cmd, "results", rc), -1;
    }
    rc = reb_outset_add_text(set, "summary.json", nl);
    free(nl);
    return rc == REB_OK ? 0 : (cli_lib_error(cmd, "summary.json", rc), -1);
}

int cli_runup_table(reb_results *r, const char *group, const char *name, const char *description, size_t n,
                    const char *axis_name, const char *axis_unit, const double *axis, double axis_start,
                    double axis_step, size_t n_cols, const reb_results_column *cols)
{
    reb_results_table t;
    memset(&t, 0, sizeof t);
    t.group = group;
    t.name = name;
    t.description = description;
    t.n = n;
    t.axis_name = axis_name;
    t.axis_unit = axis_unit;
    t.axis = axis;
    t.axis_start = axis_start;
    t.axis_step = axis_step;
    t.n_columns = n_cols;
    t.columns = cols;
    return reb_results_add_table(r, &t);
}
