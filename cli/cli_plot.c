/* rebsim program: figures shared by `rebsim paper` and the --plot option of generate, analyze and
 * pulse (see cli_plot.h). Figure numbers in the comments are those of Jablonski 2022.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "cli_plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "rebsim/error.h"

/* ---- context, saving -------------------------------------------------------------------------- */

int cli_plot_open(cli_plot *cp, const char *cmd, reb_outset *set, int *rc)
{
    memset(cp, 0, sizeof *cp);
    cp->cmd = cmd;
    cp->set = set;
    cp->rc = rc;
    /* PLplot writes to a path, the output set takes content: a scratch file in the output folder
     * (same file system, known writable) joins the two. Named like the set's temporaries
     * (".<name>.tmp-<pid>-XXXXXX"), so that the next run into the folder removes it when a SIGKILL
     * left it behind. */
    snprintf(cp->scratch, sizeof cp->scratch, "%s/.rebsim-plot.tmp-%ld-XXXXXX", reb_outset_dir(set), (long)getpid());
    int fd = mkstemp(cp->scratch);
    if (fd < 0) {
        cli_error(cmd, "%s: cannot create a scratch file for the figures", reb_outset_dir(set));
        return *rc = REB_EXIT_FAIL;
    }
    close(fd);
    cp->have_scratch = 1;
    return 0;
}

void cli_plot_close(cli_plot *cp)
{
    if (cp->have_scratch) unlink(cp->scratch);
    cp->have_scratch = 0;
}

void cli_plot_text(char *dst, size_t cap, const char *src)
{
    size_t k = 0;
    for (; *src && k + 2 < cap; src++) {
        if (*src == '#') dst[k++] = '#';
        dst[k++] = *src;
    }
    dst[k] = '\0';
}

void cli_plot_set_footer(cli_plot *cp, int synthetic, const char *source, const char *path, const char *tail)
{
    char safe[200];
    if (synthetic == 1) {
        snprintf(cp->footer, sizeof cp->footer, "Base pulse: built-in SYNTHETIC stand-in (not a measurement) | %s",
                 tail);
    } else if (path) {
        cli_plot_text(safe, sizeof safe, path);
        snprintf(cp->footer, sizeof cp->footer, "Base pulse: %s %.160s | %s", source ? source : "file", safe, tail);
    } else {
        snprintf(cp->footer, sizeof cp->footer, "%s", tail);
    }
}

int cli_plot_is_builtin(const double *x, size_t n, double fs_hz)
{
    if (!(fs_hz > 0.0) || n == 0 || n != reb_pulse_builtin_length(fs_hz)) return 0;
    double *b = malloc(n * sizeof *b);
    int same = b && reb_pulse_builtin_fill(fs_hz, b, n) == REB_OK;
    double peak = 0.0;
    for (size_t i = 0; same && i < n; i++) peak = fmax(peak, fabs(b[i]));
    /* a file holds it as float32 at best: agree within a few float32 steps of the peak */
    for (size_t i = 0; same && i < n; i++) same = fabs(x[i] - b[i]) <= 1e-6 * peak;
    free(b);
    return same;
}

int cli_plot_fail(cli_plot *cp, const char *what, int code)
{
    if (!*cp->rc) *cp->rc = cli_lib_error(cp->cmd, what, code);
    return *cp->rc;
}

void cli_plot_ck(cli_plot *cp, int code, const char *what)
{
    if (code < 0) cli_plot_fail(cp, what, code);
}

void cli_plot_oom(cli_plot *cp)
{
    if (!*cp->rc) {
        cli_error(cp->cmd, "out of memory drawing the figures");
        *cp->rc = REB_EXIT_FAIL;
    }
}

reb_figure *cli_plot_figure(cli_plot *cp, size_t n_panels, size_t height_px, const char *title)
{
    if (*cp->rc) return NULL;
    reb_figure_config c = reb_figure_config_default();
    c.height_px = height_px;
    c.title = title;
    c.caption = cp->footer[0] ? cp->footer : NULL;
    reb_figure *f = NULL;
    cli_plot_ck(cp, reb_figure_create(&f, &c, n_panels), "figure");
    return f;
}

static char *slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len + 65536 > cap) {
            size_t nc = cap ? 2 * cap : 262144;
            char *b = realloc(buf, nc);
            if (!b) {
                free(buf);
                fclose(fp);
                return NULL;
            }
            buf = b;
            cap = nc;
        }
        size_t got = fread(buf + len, 1, 65536, fp);
        len += got;
        if (got < 65536) break;
    }
    int err = ferror(fp);
    fclose(fp);
    if (err) {
        free(buf);
        return NULL;
    }
    *n = len;
    return buf;
}

/* Render one format to the scratch file and hand its bytes to the output set. */
static int put_format(cli_plot *cp, const reb_figure *f, const char *file, reb_plot_format fmt)
{
    int rc = reb_figure_write(f, cp->scratch, fmt);
    if (rc) return cli_plot_fail(cp, file, rc);
    size_t n = 0;
    char *data = slurp(cp->scratch, &n);
    if (!data) {
        cli_error(cp->cmd, "%s: cannot read back the rendered figure", file);
        return *cp->rc = REB_EXIT_FAIL;
    }
    rc = reb_outset_add_bytes(cp->set, file, data, n);
    free(data);
    if (rc) return cli_plot_fail(cp, file, rc);
    return 0;
}

int cli_plot_save(cli_plot *cp, reb_figure *f, const char *name)
{
    int ok = 0;
    /* SIGINT/SIGTERM: draw no more figures; the command stops at its commit (cli_commit) */
    if (!*cp->rc && cli_interrupt_check(cp->cmd)) *cp->rc = REB_EXIT_FAIL;
    if (!*cp->rc && f && cp->have_scratch) {
        char png[256], svg[256];
        snprintf(png, sizeof png, "%s.png", name);
        snprintf(svg, sizeof svg, "%s.svg", name);
        ok = !put_format(cp, f, png, REB_PLOT_PNG) && !put_format(cp, f, svg, REB_PLOT_SVG);
        if (ok) cp->n_figs++;
    }
    reb_figure_destroy(f);
    return ok ? 0 : -1;
}

void cli_panel_map(cli_plot *cp, reb_panel *p, const double *z, size_t nx, size_t ny, double x0, double dx, double y0,
                   double dy, const char *xlabel, const char *ylabel, const char *title, const char *bar_label)
{
    if (*cp->rc) return;
    cli_plot_labels(cp, p, xlabel, ylabel, title);
    /* At most one cell per pixel of a 1200-px figure: blocks of cells become their largest value
     * (a one-cell ridge stays visible, as the line decimation keeps extremes); NaN (an rpm bin
     * without frames) is left out of a block, and a block of NaN only stays NaN. The result is laid
     * out as plot.h wants it, rows along y. */
    const size_t fx = nx > CLI_MAP_MAX_X ? (nx + CLI_MAP_MAX_X - 1) / CLI_MAP_MAX_X : 1;
    const size_t fy = ny > CLI_MAP_MAX_Y ? (ny + CLI_MAP_MAX_Y - 1) / CLI_MAP_MAX_Y : 1;
    const size_t mx = (nx + fx - 1) / fx, my = (ny + fy - 1) / fy;
    double *img = malloc(mx * my * sizeof *img), *xe = malloc((mx + 1) * sizeof *xe), *ye = malloc((my + 1) * sizeof *ye);
    if (!img || !xe || !ye) {
        free(img);
        free(xe);
        free(ye);
        cli_plot_oom(cp);
        return;
    }
    for (size_t a = 0; a < mx; a++)
        for (size_t b = 0; b < my; b++) {
            double v = NAN;
            for (size_t i = a * fx; i < (a + 1) * fx && i < nx; i++)
                for (size_t j = b * fy; j < (b + 1) * fy && j < ny; j++) {
                    const double u = z[i * ny + j];
                    if (!isnan(u) && (isnan(v) || u > v)) v = u;
                }
            img[b * mx + a] = v;
        }
    for (size_t a = 0; a <= mx; a++) xe[a] = x0 - 0.5 * dx + (double)(a < mx ? a * fx : nx) * dx;
    for (size_t b = 0; b <= my; b++) ye[b] = y0 - 0.5 * dy + (double)(b < my ? b * fy : ny) * dy;
    reb_image_opts o = reb_image_opts_default();
    o.zscale = REB_SCALE_DB;
    o.zlabel = bar_label;
    cli_plot_ck(cp, reb_panel_add_image(p, img, mx, my, xe, ye, &o), "map");
    cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_TOP_LEFT), "legend");
    free(img);
    free(xe);
    free(ye);
}

/* ---- series ------------------------------------------------------------------------------------- */

reb_series_opts cli_plot_opts(const char *label, int color, reb_series_style style)
{
    reb_series_opts o = reb_series_opts_default();
    o.label = label;
    o.color = color;
    o.style = style;
    return o;
}

void cli_plot_labels(cli_plot *cp, reb_panel *p, const char *xlabel, const char *ylabel, const char *title)
{
    cli_plot_ck(cp, reb_panel_set_labels(p, xlabel, ylabel, title), "figure labels");
}

void cli_plot_line(cli_plot *cp, reb_panel *p, double x0, double dx, const double *y, size_t n, const char *label,
                   int color)
{
    if (n == 0) return;
    reb_series_opts o = cli_plot_opts(label, color, REB_STYLE_LINE);
    cli_plot_ck(cp, reb_panel_add_series_uniform(p, x0, dx, y, n, &o), "figure series");
}

void cli_plot_xy(cli_plot *cp, reb_panel *p, const double *x, const double *y, size_t n, const char *label,
                 int color, reb_series_style style)
{
    if (n == 0) return;
    reb_series_opts o = cli_plot_opts(label, color, style);
    cli_plot_ck(cp, reb_panel_add_series(p, x, y, n, &o), "figure series");
}

static void series_line(cli_plot *cp, reb_panel *p, const cli_series *s, const char *label, int color)
{
    cli_plot_line(cp, p, s->x0, s->dx, s->y, s->n, label, color);
}

/* ---- reducer ------------------------------------------------------------------------------------ */

int cli_reducer_init(cli_reducer *r, size_t n_total, double fs_hz, size_t head_n)
{
    memset(r, 0, sizeof *r);
    r->fs_hz = fs_hz;
    const size_t keep = (size_t)1 << 17, buckets = (size_t)1 << 15;
    r->bucket = n_total <= keep ? 1 : (n_total + buckets - 1) / buckets;
    r->cap = r->bucket == 1 ? (n_total ? n_total : 1) : 2 * (n_total / r->bucket + 1);
    r->head_cap = head_n < n_total ? head_n : n_total;
    r->y = malloc(r->cap * sizeof *r->y);
    r->head = malloc((r->head_cap ? r->head_cap : 1) * sizeof *r->head);
    if (!r->y || !r->head) {
        cli_reducer_free(r);
        return -1;
    }
    return 0;
}

static void reducer_flush(cli_reducer *r)
{
    if (r->fill && r->n + 2 <= r->cap) {
        r->y[r->n++] = r->lo;
        r->y[r->n++] = r->hi;
    }
    r->fill = 0;
}

void cli_reducer_push(cli_reducer *r, const double *x, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (r->n_head < r->head_cap) r->head[r->n_head++] = x[i];
        if (r->bucket == 1) {
            if (r->n < r->cap) r->y[r->n++] = x[i];
            continue;
        }
        if (r->fill == 0 || x[i] < r->lo) r->lo = x[i];
        if (r->fill == 0 || x[i] > r->hi) r->hi = x[i];
        if (++r->fill == r->bucket) reducer_flush(r);
    }
}

cli_series cli_reducer_series(cli_reducer *r)
{
    if (r->bucket > 1) reducer_flush(r);
    cli_series s = {r->y, r->n, 0.0, (double)r->bucket / (r->bucket == 1 ? 1.0 : 2.0) / r->fs_hz};
    return s;
}

cli_series cli_reducer_head(const cli_reducer *r)
{
    cli_series s = {r->head, r->n_head, 0.0, 1.0 / r->fs_hz};
    return s;
}

void cli_reducer_free(cli_reducer *r)
{
    free(r->y);
    free(r->head);
    r->y = r->head = NULL;
    r->n = r->n_head = 0;
}

/* ---- speed, impacts, amplitude law (Sec. 2.3-2.4, Figs. 9, 10, 12, 13) -------------------------- */

/* A dashed horizontal reference at y over [x0, x1], named in the legend: a label written on the
 * line itself would lie on the data wherever the data crosses it near the panel's edge. */
static void legend_hline(cli_plot *cp, reb_panel *p, double x0, double x1, double y, const char *label)
{
    const double xs[2] = {x0, x1}, ys[2] = {y, y};
    reb_series_opts o = cli_plot_opts(label, 7, REB_STYLE_LINE);
    o.dashed = 1;
    o.line_width = 1.2;
    cli_plot_ck(cp, reb_panel_add_series(p, xs, ys, 2, &o), "line");
}

void cli_panel_speed(cli_plot *cp, reb_panel *p, const cli_series *speed_hz, double mean_hz)
{
    double *rpm = malloc((speed_hz->n ? speed_hz->n : 1) * sizeof *rpm);
    if (!rpm) {
        cli_plot_oom(cp);
        return;
    }
    double lo = INFINITY, hi = -INFINITY, sum = 0.0;
    for (size_t i = 0; i < speed_hz->n; i++) {
        rpm[i] = 60.0 * speed_hz->y[i];
        lo = fmin(lo, speed_hz->y[i]);
        hi = fmax(hi, speed_hz->y[i]);
        sum += speed_hz->y[i];
    }
    if (isnan(mean_hz)) mean_hz = sum / (double)(speed_hz->n ? speed_hz->n : 1);
    cli_plot_labels(cp, p, "Time [s]", "Shaft speed [rpm]", NULL);
    cli_plot_line(cp, p, speed_hz->x0, speed_hz->dx, rpm, speed_hz->n, "shaft speed", 0);
    char lab[96];
    snprintf(lab, sizeof lab, "mean %.1f rpm", 60.0 * mean_hz);
    if (speed_hz->n)
        legend_hline(cp, p, speed_hz->x0, speed_hz->x0 + (double)(speed_hz->n - 1) * speed_hz->dx, 60.0 * mean_hz,
                     lab);
    snprintf(lab, sizeof lab, "(max - min) / mean = %.1f %%", 100.0 * (hi - lo) / mean_hz);
    cli_plot_ck(cp, reb_panel_set_note(p, lab), "note");
    free(rpm);
}

void cli_panel_impact_rate(cli_plot *cp, reb_panel *p, const cli_series *speed_hz, double order, double jitter,
                           const reb_impact *imp, size_t m)
{
    double *fi = malloc((speed_hz->n ? speed_hz->n : 1) * sizeof *fi);
    double *mid = malloc((m ? m : 1) * sizeof *mid), *rate = malloc((m ? m : 1) * sizeof *rate);
    if (!fi || !mid || !rate) {
        cli_plot_oom(cp);
    } else {
        for (size_t i = 0; i < speed_hz->n; i++) fi[i] = order * speed_hz->y[i];
        for (size_t k = 0; k + 1 < m; k++) {
            mid[k] = 0.5 * (imp[k].t_s + imp[k + 1].t_s);
            rate[k] = 1.0 / (imp[k + 1].t_s - imp[k].t_s);
        }
        cli_plot_labels(cp, p, "Time [s]", "Impact frequency [Hz]", NULL);
        char lab[96];
        snprintf(lab, sizeof lab, "order %.4g x shaft speed", order);
        cli_plot_line(cp, p, speed_hz->x0, speed_hz->dx, fi, speed_hz->n, lab, 0);
        snprintf(lab, sizeof lab, "1 / impact interval (%g %% jitter)", 100.0 * jitter);
        if (m > 1) cli_plot_xy(cp, p, mid, rate, m - 1, lab, 1, REB_STYLE_MARKERS);
        double mean_period = m > 1 ? (imp[m - 1].t_s - imp[0].t_s) / (double)(m - 1) : NAN;
        snprintf(lab, sizeof lab, "%zu impacts, mean period %.5f s", m, mean_period);
        cli_plot_ck(cp, reb_panel_set_note(p, lab), "note");
    }
    free(fi);
    free(mid);
    free(rate);
}

void cli_panel_frf(cli_plot *cp, reb_panel *p, const double *frf, size_t bins, double df_hz, double lo_hz,
                   double hi_hz, double mean_hz, const reb_impact *imp, size_t m, int with_impacts,
                   const char *ylabel)
{
    size_t k1 = (size_t)ceil(1.5 * hi_hz / df_hz) + 1;
    if (k1 > bins) k1 = bins;
    size_t k0 = (size_t)floor(0.5 * lo_hz / df_hz);
    if (k0 >= k1) k0 = 0;
    cli_plot_labels(cp, p, "Frequency = shaft speed [Hz]", ylabel,
                    "FRF characteristic (amplitude spectrum of the full base pulse) over the speed range");
    reb_series_opts o = cli_plot_opts("FRF bins", 0, REB_STYLE_LINE_MARKERS);
    cli_plot_ck(cp, reb_panel_add_series_uniform(p, (double)k0 * df_hz, df_hz, frf + k0, k1 - k0, &o), "series");
    if (with_impacts && m > 0) {
        /* H at the mean speed: the amplitude law is a_i = H(f_i) / H(f_mean) (synth.h). */
        double fm = mean_hz / df_hz, hmean = 0.0;
        size_t k = (size_t)floor(fm);
        if (k + 1 < bins) hmean = (1.0 - (fm - (double)k)) * frf[k] + (fm - (double)k) * frf[k + 1];
        double *x = malloc(m * sizeof *x), *y = malloc(m * sizeof *y);
        if (!x || !y) {
            cli_plot_oom(cp);
        } else {
            for (size_t i = 0; i < m; i++) {
                x[i] = imp[i].shaft_hz;
                y[i] = imp[i].amplitude * hmean;
            }
            cli_plot_xy(cp, p, x, y, m, "interpolated at each impact's shaft speed", 3, REB_STYLE_MARKERS);
        }
        free(x);
        free(y);
    }
    if (hi_hz - lo_hz > 1e-6 * hi_hz) {
        cli_plot_ck(cp, reb_panel_add_vline(p, lo_hz, "slowest", 7), "line");
        cli_plot_ck(cp, reb_panel_add_vline(p, hi_hz, "fastest", 7), "line");
    } else { /* one line, or the second label would be dropped as overlapping */
        cli_plot_ck(cp, reb_panel_add_vline(p, lo_hz, "constant speed", 7), "line");
    }
    cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_BOTTOM_RIGHT), "legend");
}

void cli_panel_amplitudes(cli_plot *cp, reb_panel *p, const reb_impact *imp, size_t m, const char *title)
{
    double *t = malloc((m ? m : 1) * sizeof *t), *a = malloc((m ? m : 1) * sizeof *a);
    if (!t || !a) {
        cli_plot_oom(cp);
    } else {
        double amin = INFINITY, amax = -INFINITY;
        for (size_t i = 0; i < m; i++) {
            t[i] = imp[i].t_s;
            a[i] = imp[i].amplitude;
            amin = fmin(amin, a[i]);
            amax = fmax(amax, a[i]);
        }
        cli_plot_labels(cp, p, "Time [s]", "Amplitude factor a_i [-]", title);
        cli_plot_xy(cp, p, t, a, m, "a_i", 3, REB_STYLE_LINE_MARKERS);
        char note[96];
        snprintf(note, sizeof note, "a_i from %.4f to %.4f", amin, amax);
        cli_plot_ck(cp, reb_panel_set_note(p, note), "note");
    }
    free(t);
    free(a);
}

reb_figure *cli_fig_signal_speed(cli_plot *cp, const char *title, const cli_series *sig, const cli_series *speed_hz,
                                 size_t n_impacts, const char *ylabel)
{
    reb_figure *f = cli_plot_figure(cp, 2, 900, title);
    double *rpm = malloc((speed_hz->n ? speed_hz->n : 1) * sizeof *rpm);
    if (f && rpm) {
        for (size_t i = 0; i < speed_hz->n; i++) rpm[i] = 60.0 * speed_hz->y[i];
        reb_panel *p = reb_figure_panel(f, 0);
        cli_plot_labels(cp, p, "Time [s]", ylabel, "hybrid signal");
        series_line(cp, p, sig, NULL, 0);
        char note[64];
        snprintf(note, sizeof note, "%zu impacts", n_impacts);
        cli_plot_ck(cp, reb_panel_set_note(p, note), "note");
        p = reb_figure_panel(f, 1);
        cli_plot_labels(cp, p, "Time [s]", "Shaft speed [rpm]", "shaft speed");
        cli_plot_line(cp, p, speed_hz->x0, speed_hz->dx, rpm, speed_hz->n, NULL, 1);
    } else if (f) {
        cli_plot_oom(cp);
    }
    free(rpm);
    return f;
}

reb_figure *cli_fig_markers_over(cli_plot *cp, const char *title, const cli_series *sig, const cli_series *zoom,
                                 const double *t, size_t m, const char *mlabel, double zoom_s, const char *ylabel)
{
    double peak = 0.0;
    for (size_t i = 0; i < sig->n; i++) peak = fmax(peak, fabs(sig->y[i]));
    double *hgt = malloc((m ? m : 1) * sizeof *hgt);
    reb_figure *f = hgt ? cli_plot_figure(cp, 2, 900, title) : NULL;
    if (!hgt) cli_plot_oom(cp);
    if (f) {
        for (size_t k = 0; k < m; k++) hgt[k] = peak;
        for (size_t k = 0; k < 2; k++) {
            reb_panel *p = reb_figure_panel(f, k);
            char sub[200];
            /* More stems than about one per 3 pixels would paint the whole panel black. */
            const int dense = k == 0 && m > 400;
            if (k == 0)
                snprintf(sub, sizeof sub, "hybrid signal (blue), %s as black stems: %zu markers%s", mlabel, m,
                         dense ? " (too dense to draw here)" : "");
            else
                snprintf(sub, sizeof sub, "first %g s", zoom_s);
            cli_plot_labels(cp, p, "Time [s]", ylabel, sub);
            series_line(cp, p, k == 0 ? sig : zoom, "hybrid signal", 0);
            size_t shown = m; /* the zoom gets the stems in its range only (t is increasing) */
            if (k == 1)
                while (shown > 0 && t[shown - 1] > zoom_s) shown--;
            if (shown && !dense) {
                reb_series_opts o = cli_plot_opts(mlabel, REB_COLOR_BLACK, REB_STYLE_STEMS);
                o.line_width = 2.0;
                o.marker_scale = 0.8;
                cli_plot_ck(cp, reb_panel_add_series(p, t, hgt, shown, &o), "series");
            }
            cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_NONE), "legend");
            if (k == 1) cli_plot_ck(cp, reb_panel_set_xlim(p, 0.0, zoom_s), "xlim");
        }
    }
    free(hgt);
    return f;
}

/* ---- spectra (Sec. 3.1, Figs. 6, 14, 15) --------------------------------------------------------- */

/* Harmonics of f0 to mark on a spectrum drawn up to xmax: at least n_harm, and every one in view, so
 * no fault harmonic shows up unmarked (a reader would take it for something else). */
static size_t harmonics_in_view(double f0, size_t n_harm, double xmax)
{
    double k = floor(xmax / f0 * (1.0 + 1e-12));
    if (k > 1000.0) k = 1000.0;
    return k > (double)n_harm ? (size_t)k : n_harm;
}

void cli_panel_spectrum(cli_plot *cp, reb_panel *p, const double *amp, size_t nb, double df_hz, const char *label,
                        const char *title, const char *ylabel, reb_series_style style)
{
    cli_plot_labels(cp, p, "Frequency [Hz]", ylabel, title);
    cli_plot_ck(cp, reb_panel_set_yscale(p, REB_SCALE_DB, 1.0, 100.0), "scale");
    reb_series_opts o = cli_plot_opts(label, 0, style);
    o.marker_scale = 0.6;
    cli_plot_ck(cp, reb_panel_add_series_uniform(p, 0.0, df_hz, amp, nb, &o), "series");
}

reb_figure *cli_fig_envelope(cli_plot *cp, const char *title, const char *env_title, const double *env, size_t n,
                             double fs_hz, const double *eamp, size_t nb, double df_hz, double f_fault_hz,
                             size_t n_harm, const char *fault_name, double xmax_hz, const char *yl_env,
                             const char *yl_amp)
{
    /* a record of many fault periods draws as a solid block: a zoom on CLI_ENV_ZOOM_PERIODS of them,
     * from the record's middle (clear of the filters' ends), shows the impacts one by one */
    const double dur_s = (double)n / fs_hz;
    const int zoom = isfinite(f_fault_hz) && f_fault_hz > 0.0 && dur_s > CLI_ENV_ZOOM_MIN_S &&
                     dur_s * f_fault_hz > 4.0 * CLI_ENV_ZOOM_PERIODS;
    reb_figure *f = cli_plot_figure(cp, zoom ? 3 : 2, zoom ? 1300 : 950, title);
    if (f) {
        reb_panel *p = reb_figure_panel(f, 0);
        cli_plot_labels(cp, p, "Time [s]", yl_env, env_title);
        cli_plot_line(cp, p, 0.0, 1.0 / fs_hz, env, n, NULL, 0);
        if (zoom) {
            const double t0 = 0.5 * dur_s, t1 = t0 + CLI_ENV_ZOOM_PERIODS / f_fault_hz;
            const size_t i0 = (size_t)(t0 * fs_hz), i1 = (size_t)fmin((double)n, ceil(t1 * fs_hz) + 1.0);
            char zt[160];
            snprintf(zt, sizeof zt, "zoom: %d %s periods (1 / %.4g Hz) from %.3f s", CLI_ENV_ZOOM_PERIODS, fault_name,
                     f_fault_hz, t0);
            p = reb_figure_panel(f, 1);
            cli_plot_labels(cp, p, "Time [s]", yl_env, zt);
            cli_plot_line(cp, p, (double)i0 / fs_hz, 1.0 / fs_hz, env + i0, i1 - i0, NULL, 0);
        }
        p = reb_figure_panel(f, zoom ? 2 : 1);
        char sub[96];
        snprintf(sub, sizeof sub, "envelope spectrum (%.3g Hz bins)", df_hz);
        cli_plot_labels(cp, p, "Frequency [Hz]", yl_amp, sub);
        cli_plot_ck(cp, reb_panel_set_xlim(p, 0.0, xmax_hz), "xlim");
        cli_plot_line(cp, p, 0.0, df_hz, eamp, nb, NULL, 0);
        if (isfinite(f_fault_hz) && f_fault_hz > 0.0 && n_harm > 0)
            cli_plot_ck(cp, reb_panel_add_harmonics(p, f_fault_hz, harmonics_in_view(f_fault_hz, n_harm, xmax_hz),
                                                    fault_name, 3),
                        "lines");
    }
    return f;
}

/* ---- markers and order spectra (Sec. 3.2, Figs. 19, 21) ------------------------------------------ */

void cli_panel_marker_speed(cli_plot *cp, reb_panel *p, const double *speed_hz, size_t n, double fs_hz)
{
    cli_plot_labels(cp, p, "Time [s]", "Shaft speed [Hz]", NULL);
    if (speed_hz) cli_plot_line(cp, p, 0.0, 1.0 / fs_hz, speed_hz, n, "true speed", REB_COLOR_BLACK);
    cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_BOTTOM_LEFT), "legend");
}

void cli_series_marker_speed(cli_plot *cp, reb_panel *p, const double *mid_s, const double *hz, size_t m,
                             const char *label, size_t k)
{
    static const reb_series_style styles[3] = {REB_STYLE_MARKERS, REB_STYLE_LINE_MARKERS, REB_STYLE_LINE_MARKERS};
    if (m == 0) return;
    reb_series_opts o = cli_plot_opts(label, (int)(k % REB_PLOT_NCOLORS), styles[k % 3]);
    o.marker_scale = 0.7;
    cli_plot_ck(cp, reb_panel_add_series(p, mid_s, hz, m, &o), "series");
}

void cli_panel_order_spectrum(cli_plot *cp, reb_panel *p, const double *amp, size_t nb, double df_order,
                              double fault_order, size_t n_harm, const char *fault_name, double xmax,
                              const char *title, int color, const char *ylabel)
{
    cli_plot_labels(cp, p, "Order [shaft orders]", ylabel, title);
    cli_plot_ck(cp, reb_panel_set_xlim(p, 0.0, xmax), "xlim");
    cli_plot_line(cp, p, 0.0, df_order, amp, nb, NULL, color);
    if (isfinite(fault_order) && fault_order > 0.0 && n_harm > 0)
        cli_plot_ck(cp, reb_panel_add_harmonics(p, fault_order, harmonics_in_view(fault_order, n_harm, xmax),
                                                fault_name, 3),
                    "lines");
}

/* ---- the base pulse (Sec. 2.2, Figs. 3-4) ---------------------------------------------------------- */

reb_figure *cli_fig_hits(cli_plot *cp, const char *title, const char *what, const double *x, size_t n, double fs_hz,
                         const reb_hit *hits, size_t nh, size_t chosen, const double *cut, size_t n_cut,
                         double cut_start_s, const char *cut_label, const char *ylabel)
{
    reb_figure *f = cli_plot_figure(cp, 2, 950, title);
    if (!f) return NULL;
    reb_panel *p = reb_figure_panel(f, 0);
    char safe[420], note[1400];
    size_t len = 0;
    cli_plot_text(safe, sizeof safe, what);
    cli_plot_line(cp, p, 0.0, 1.0 / fs_hz, x, n, "recording", 0);
    note[0] = '\0';
    /* Each onset is a line labelled with the hit's number only: a label is written down the line
     * from the top, and the axis is raised to keep it clear of the data, so a long label over a
     * hit's peak (the first hit of a record starts at its first samples) would double the axis.
     * The title says what each number is; the chosen hit is green, saturated ones red. */
    for (size_t k = 0; k < nh; k++) {
        char lab[32];
        snprintf(lab, sizeof lab, "%zu", k + 1);
        cli_plot_ck(cp, reb_panel_add_vline(p, hits[k].onset_s, lab, k == chosen ? 2 : hits[k].saturated ? 3 : 7), "line");
        if (len + 64 < sizeof note)
            len += (size_t)snprintf(note + len, sizeof note - len, "%s%zu: %.0f %%%s", k ? ", " : "range used: ",
                                    k + 1, 100.0 * hits[k].fraction,
                                    hits[k].saturated ? " (saturated)" : k == chosen ? " (chosen)" : "");
    }
    if (len + 8 < sizeof note) snprintf(note + len, sizeof note - len, " - %s", safe);
    cli_plot_labels(cp, p, "Time [s]", ylabel, nh ? note : safe);
    cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_NONE), "legend");
    p = reb_figure_panel(f, 1);
    char sub[160];
    snprintf(sub, sizeof sub, "chosen hit %zu (onset %.4f s), cut from %.4f s (%.3f s long)", chosen + 1,
             hits[chosen].onset_s, cut_start_s, (double)n_cut / fs_hz);
    cli_plot_labels(cp, p, "Time from the start of the cut [s]", ylabel, sub);
    cli_plot_line(cp, p, 0.0, 1.0 / fs_hz, cut, n_cut, cut_label, 2);
    return f;
}

void cli_hits_full_scale(cli_plot *cp, reb_figure *f, double full_scale)
{
    if (!f || *cp->rc || !(full_scale > 0.0) || !isfinite(full_scale)) return;
    reb_panel *p = reb_figure_panel(f, 0);
    char lab[96];
    snprintf(lab, sizeof lab, "ADC full scale +/- %g", full_scale);
    cli_plot_ck(cp, reb_panel_add_hline(p, full_scale, lab, 7), "line");
    cli_plot_ck(cp, reb_panel_add_hline(p, -full_scale, NULL, 7), "line");
}

/* RMS over windows of w samples, placed at the window centre: the envelope the decay time is
 * defined on (pulse.h). env[j] for j <= n - w. */
static void window_rms(const double *x, size_t n, size_t w, double *env)
{
    double acc = 0.0;
    for (size_t i = 0; i < w; i++) acc += x[i] * x[i];
    for (size_t j = 0; j + w <= n; j++) {
        env[j] = sqrt((acc > 0.0 ? acc : 0.0) / (double)w);
        if (j + w < n) acc += x[j + w] * x[j + w] - x[j] * x[j];
    }
}

reb_figure *cli_fig_decay(cli_plot *cp, const char *title, const double *pulse, size_t n, double fs_hz,
                          double noise_rms, const char *ylabel, double *decay_s, int *decayed)
{
    reb_decay_config dc = reb_decay_config_default();
    *decay_s = 0.0;
    *decayed = 0;
    if (*cp->rc) return NULL;
    int rc = reb_pulse_decay_time(pulse, n, fs_hz, noise_rms, &dc, decay_s, decayed);
    if (rc) {
        cli_plot_fail(cp, "decay time of the pulse", rc);
        return NULL;
    }
    size_t w = (size_t)lround(dc.window_s * fs_hz);
    if (w < 1 || w > n) return NULL;
    size_t m = n - w + 1;
    double *env = malloc(m * sizeof *env);
    if (!env) {
        cli_plot_oom(cp);
        return NULL;
    }
    window_rms(pulse, n, w, env);
    double emax = 0.0;
    for (size_t j = 0; j < m; j++) emax = fmax(emax, env[j]);
    double thr = emax * pow(10.0, -dc.drop_db / 20.0);
    if (dc.noise_factor * noise_rms > thr) thr = dc.noise_factor * noise_rms;
    reb_figure *f = cli_plot_figure(cp, 1, 600, title);
    if (f) {
        reb_panel *p = reb_figure_panel(f, 0);
        cli_plot_labels(cp, p, "Time [s]", ylabel, NULL);
        cli_plot_ck(cp, reb_panel_set_yscale(p, REB_SCALE_DB, 1.0, 90.0), "scale");
        /* room right of a decay at the very end (a pulse cut to its decay), so its line shows */
        cli_plot_ck(cp, reb_panel_set_xlim(p, 0.0, fmax((double)n / fs_hz, 1.04 * *decay_s)), "xlim");
        cli_plot_line(cp, p, 0.5 * (double)w / fs_hz, 1.0 / fs_hz, env, m, "RMS envelope", 0);
        char lab[128];
        snprintf(lab, sizeof lab, "threshold (-%g dB or %g x noise)", dc.drop_db, dc.noise_factor);
        legend_hline(cp, p, 0.0, fmax((double)n / fs_hz, 1.04 * *decay_s), thr, lab);
        snprintf(lab, sizeof lab, "decay time %.3f s%s", *decay_s, *decayed ? "" : " (not decayed)");
        cli_plot_ck(cp, reb_panel_add_vline(p, *decay_s, lab, 3), "line");
        cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_BOTTOM_LEFT), "legend");
    }
    free(env);
    return f;
}

void cli_panel_kurtogram(cli_plot *cp, reb_panel *p, const reb_results_table *t, double fs_hz, size_t chosen_row,
                         double lo_hz, double hi_hz, const char *zlabel, const char *title)
{
    if (t->n_columns < 7 || t->n == 0) return;
    const double *level = t->columns[0].x, *row = t->columns[1].x, *k = t->columns[6].x;
    const size_t R = (size_t)row[t->n - 1] + 1;
    size_t last = 0; /* bands of the deepest (binary) row */
    for (size_t i = 0; i < t->n; i++) last += (size_t)row[i] == R - 1;
    const size_t C = 3 * last;
    size_t *start = malloc((R + 1) * sizeof *start);
    double *g = malloc(R * C * sizeof *g), *xe = malloc((C + 1) * sizeof *xe), *ye = malloc((R + 1) * sizeof *ye),
           *lv = malloc(R * sizeof *lv);
    if (!start || !g || !xe || !ye || !lv) {
        cli_plot_oom(cp);
        goto out;
    }
    /* rows in table order: start[r] = the first band of row r */
    for (size_t i = 0, r = 0; i < t->n; i++)
        if (i == 0 || row[i] != row[i - 1]) {
            start[r] = i;
            lv[r++] = level[i];
        }
    start[R] = t->n;
    for (size_t r = 0; r < R; r++) {
        const size_t nb = start[r + 1] - start[r];
        for (size_t c = 0; c < C; c++) g[r * C + c] = k[start[r] + ((2 * c + 1) * nb) / (2 * C)];
    }
    for (size_t c = 0; c <= C; c++) xe[c] = (double)c * 0.5 * fs_hz / (double)C;
    for (size_t r = 0; r <= R; r++)
        ye[r] = r == 0 ? lv[0] - 0.25 : r == R ? lv[R - 1] + 0.25 : 0.5 * (lv[r - 1] + lv[r]);
    cli_plot_labels(cp, p, "Frequency [Hz]", "Level k (band width fs / 2^(k+1))", title);
    reb_image_opts io = reb_image_opts_default();
    io.zlabel = zlabel;
    cli_plot_ck(cp, reb_panel_add_image(p, g, C, R, xe, ye, &io), "figure image");
    if (chosen_row < R) {
        const double y0 = ye[chosen_row], y1 = ye[chosen_row + 1];
        const double x[5] = {lo_hz, hi_hz, hi_hz, lo_hz, lo_hz}, y[5] = {y0, y0, y1, y1, y0};
        reb_series_opts o = cli_plot_opts("chosen band", 3, REB_STYLE_LINE);
        o.line_width = 2.5;
        cli_plot_ck(cp, reb_panel_add_series(p, x, y, 5, &o), "figure series");
        cli_plot_ck(cp, reb_panel_set_legend(p, REB_LEGEND_TOP_LEFT), "legend");
    }
out:
    free(start);
    free(g);
    free(xe);
    free(ye);
    free(lv);
}
