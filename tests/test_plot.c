/* Figure layer: PNG/SVG files of the stated size with content, geometry of a rendered line,
 * min/max decimation, several figures and threads, every invalid argument.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot/plot_internal.h"
#include "rebsim/error.h"
#include "rebsim/plot.h"
#include "support/test_util.h"

static const double FS_HZ = 25000.0;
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

static const double PI = 3.14159265358979323846;

static long file_size(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return -1;
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fclose(fp);
    return n;
}

static char *slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *buf = malloc((size_t)len + 1);
    size_t got = fread(buf, 1, (size_t)len, fp);
    fclose(fp);
    buf[got] = '\0';
    *n = got;
    return buf;
}

/* PNG signature, IHDR as first chunk, width and height (big-endian). */
static void assert_png(const char *path, uint32_t w, uint32_t h, long min_bytes)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char head[24];
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    assert_int_equal(fread(head, 1, sizeof head, fp), sizeof head);
    fclose(fp);
    assert_memory_equal(head, sig, 8);
    assert_memory_equal(head + 12, "IHDR", 4);
    uint32_t pw = (uint32_t)head[16] << 24 | (uint32_t)head[17] << 16 | (uint32_t)head[18] << 8 | head[19];
    uint32_t ph = (uint32_t)head[20] << 24 | (uint32_t)head[21] << 16 | (uint32_t)head[22] << 8 | head[23];
    assert_int_equal(pw, w);
    assert_int_equal(ph, h);
    long size = file_size(path);
    if (size < min_bytes) fail_msg("%s: %ld bytes, expected > %ld (blank image?)", path, size, min_bytes);
}

static size_t count_str(const char *s, const char *needle)
{
    size_t n = 0;
    for (const char *p = strstr(s, needle); p; p = strstr(p + 1, needle)) n++;
    return n;
}

static void assert_svg(const char *path, size_t w, size_t h, size_t min_paths)
{
    size_t n;
    char *s = slurp(path, &n);
    assert_non_null(s);
    assert_true(strncmp(s, "<?xml", 5) == 0);
    assert_non_null(strstr(s, "<svg"));
    assert_non_null(strstr(s, "</svg>"));
    char box[64];
    snprintf(box, sizeof box, "viewBox=\"0 0 %zu %zu\"", w, h);
    if (!strstr(s, box)) fail_msg("%s: no %s", path, box);
    size_t paths = count_str(s, "<path");
    if (paths < min_paths) fail_msg("%s: %zu path elements, expected >= %zu", path, paths, min_paths);
    free(s);
}

/* Write f as <name>.png (and <name>.svg when min_paths > 0) into a fresh folder, check both, and
 * remove the folder. */
static void write_checked(const reb_figure *f, const char *name, uint32_t w, uint32_t h, long min_png,
                          size_t min_paths)
{
    char *dir = test_mkdtemp("plot");
    assert_non_null(dir);
    char path[4200];
    snprintf(path, sizeof path, "%s/%s.png", dir, name);
    assert_int_equal(reb_figure_write(f, path, REB_PLOT_PNG), REB_OK);
    assert_png(path, w, h, min_png);
    if (min_paths > 0) {
        snprintf(path, sizeof path, "%s/%s.svg", dir, name);
        assert_int_equal(reb_figure_write(f, path, REB_PLOT_SVG), REB_OK);
        assert_svg(path, w, h, min_paths);
    }
    test_rmtree(dir);
    free(dir);
}

/* A decaying-oscillation signal of 25,000 samples, like one second of the hybrid signal. */
static double *make_signal(size_t n)
{
    double *y = malloc(n * sizeof *y);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS_HZ;
        y[i] = sin(2.0 * PI * 3013.0 * t) * exp(-400.0 * fmod(t, 0.0123)) + 0.02 * sin(1.7 * (double)i);
    }
    return y;
}

static reb_figure *make_demo(size_t w, size_t h)
{
    reb_figure_config c = reb_figure_config_default();
    c.width_px = w;
    c.height_px = h;
    c.title = "Test figure";
    c.caption = "built-in SYNTHETIC pulse";
    reb_figure *f = NULL;
    assert_int_equal(reb_figure_create(&f, &c, 2), REB_OK);
    size_t n = 25000;
    double *y = make_signal(n);
    reb_panel *p = reb_figure_panel(f, 0);
    assert_int_equal(reb_panel_set_labels(p, "Time [s]", "Acceleration [m/s#u2#d]", "Signal"), REB_OK);
    reb_series_opts o = reb_series_opts_default();
    o.label = "signal";
    assert_int_equal(reb_panel_add_series_uniform(p, 0.0, 1.0 / FS_HZ, y, n, &o), REB_OK);
    assert_int_equal(reb_panel_add_hline(p, 0.5, "threshold", REB_COLOR_AUTO), REB_OK);
    assert_int_equal(reb_panel_set_note(p, "82 impacts"), REB_OK);
    p = reb_figure_panel(f, 1);
    assert_int_equal(reb_panel_set_labels(p, "Frequency [Hz]", "Amplitude [dB]", "Spectrum"), REB_OK);
    assert_int_equal(reb_panel_set_yscale(p, REB_SCALE_DB, 1.0, 80.0), REB_OK);
    for (size_t i = 0; i < n; i++) y[i] = 1e-3 / (1.0 + (double)i * 0.01); /* includes no zeros */
    y[0] = 0.0; /* a zero must be clipped to the floor, not break the drawing */
    o.label = "spectrum";
    assert_int_equal(reb_panel_add_series_uniform(p, 0.0, 0.5, y, n, &o), REB_OK);
    assert_int_equal(reb_panel_add_harmonics(p, 81.33, 12, "BPFO", REB_COLOR_AUTO), REB_OK);
    assert_int_equal(reb_panel_set_xlim(p, 0.0, 1000.0), REB_OK);
    free(y);
    return f;
}

static void test_png_and_svg_files(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("plot");
    assert_non_null(dir);
    char png[4200], svg[4200];
    snprintf(png, sizeof png, "%s/demo.png", dir);
    snprintf(svg, sizeof svg, "%s/demo.svg", dir);
    reb_figure *f = make_demo(1100, 650);
    assert_int_equal(reb_figure_write(f, png, REB_PLOT_PNG), REB_OK);
    assert_int_equal(reb_figure_write(f, svg, REB_PLOT_SVG), REB_OK);
    /* A blank 1100x650 white PNG compresses to a few kB; axes, text and 25,000 points give tens. */
    assert_png(png, 1100, 650, 30000);
    assert_svg(svg, 1100, 650, 100);
    /* Same figure, same bytes: rendering is deterministic. */
    uint64_t h1 = test_file_hash(png);
    assert_int_equal(reb_figure_write(f, png, REB_PLOT_PNG), REB_OK);
    assert_true(h1 == test_file_hash(png));
    reb_figure_destroy(f);
    test_rmtree(dir);
    free(dir);
}

/* A log10 axis over four decades with zeros and negative values in the data (clipped to the
 * floor, not dropped), markers and stems, and every legend position render to a valid file. */
static void test_log_axis_and_styles(void **state)
{
    (void)state;
    reb_figure_config c = reb_figure_config_default();
    c.width_px = 900;
    c.height_px = 900;
    c.font_scale = 1.3;
    reb_figure *f = NULL;
    assert_int_equal(reb_figure_create(&f, &c, 4), REB_OK);
    double x[200], y[200];
    for (size_t i = 0; i < 200; i++) {
        x[i] = 1.0 + (double)i;
        y[i] = pow(10.0, 2.0 - 0.025 * (double)i);
    }
    y[10] = 0.0;
    y[20] = -5.0;
    static const reb_series_style st[4] = {REB_STYLE_LINE, REB_STYLE_MARKERS, REB_STYLE_STEMS,
                                           REB_STYLE_LINE_MARKERS};
    static const reb_legend_pos lp[4] = {REB_LEGEND_TOP_LEFT, REB_LEGEND_BOTTOM_RIGHT, REB_LEGEND_BOTTOM_LEFT,
                                         REB_LEGEND_NONE};
    for (size_t k = 0; k < 4; k++) {
        reb_panel *p = reb_figure_panel(f, k);
        assert_int_equal(reb_panel_set_labels(p, "Order [-]", "Amplitude [m/s#u2#d]", "log axis"), REB_OK);
        assert_int_equal(reb_panel_set_yscale(p, REB_SCALE_LOG10, 1.0, 60.0), REB_OK);
        assert_int_equal(reb_panel_set_legend(p, lp[k]), REB_OK);
        reb_series_opts o = reb_series_opts_default();
        o.style = st[k];
        o.label = "decay";
        o.dashed = (int)(k & 1);
        assert_int_equal(reb_panel_add_series(p, x, y, 200, &o), REB_OK);
        assert_int_equal(reb_panel_add_vline(p, 48.8, "BPFO", REB_COLOR_AUTO), REB_OK);
    }
    assert_int_equal(reb_panel_set_ylim(reb_figure_panel(f, 3), 1e-3, 1e3), REB_OK);
    write_checked(f, "log", 900, 900, 20000, 100);
    reb_figure_destroy(f);
}

static int is_blue(const unsigned char *px)
{
    /* palette colour 0 = (31, 119, 180); anti-aliased edges blend with white, so take the core */
    return abs(px[0] - 31) < 40 && abs(px[1] - 119) < 40 && abs(px[2] - 180) < 40 && px[2] > px[0] + 80;
}

/* A one-panel figure of w x h pixels with axis labels; *p its panel. */
static reb_figure *one_panel(size_t w, size_t h, reb_panel **p)
{
    reb_figure_config c = reb_figure_config_default();
    c.width_px = w;
    c.height_px = h;
    reb_figure *f = NULL;
    assert_int_equal(reb_figure_create(&f, &c, 1), REB_OK);
    *p = reb_figure_panel(f, 0);
    assert_int_equal(reb_panel_set_labels(*p, "Time [s]", "Level [V]", NULL), REB_OK);
    return f;
}

/* Geometry: a constant series y = 1 on a fixed y range 0..2 must appear as one horizontal blue line
 * spanning the plot width, in the vertical middle of the axes, and nowhere else. */
static void test_rendered_line_geometry(void **state)
{
    (void)state;
    size_t w = 800, h = 400;
    reb_panel *p = NULL;
    reb_figure *f = one_panel(w, h, &p);
    assert_int_equal(reb_panel_set_ylim(p, 0.0, 2.0), REB_OK);
    double y[3000];
    for (size_t i = 0; i < 3000; i++) y[i] = 1.0;
    reb_series_opts o = reb_series_opts_default();
    o.color = 0;
    o.line_width = 3.0;
    assert_int_equal(reb_panel_add_series_uniform(p, 0.0, 1e-3, y, 3000, &o), REB_OK);
    unsigned char *rgba = malloc(w * h * 4);
    int rc = reb_figure_render_rgba(f, rgba);
    if (rc == REB_EUNSUPPORTED) {
        free(rgba);
        reb_figure_destroy(f);
        printf("skipped: PLplot without memcairo (%s)\n", reb_last_error());
        skip();
    }
    assert_int_equal(rc, REB_OK);
    size_t blue = 0, row_min = h, row_max = 0, col_min = w, col_max = 0, dark = 0;
    double sum = 0.0, sum2 = 0.0;
    for (size_t r = 0; r < h; r++)
        for (size_t k = 0; k < w; k++) {
            const unsigned char *px = rgba + 4 * (r * w + k);
            double v = (px[0] + px[1] + px[2]) / 3.0;
            sum += v;
            sum2 += v * v;
            if (v < 60.0) dark++;
            if (!is_blue(px)) continue;
            blue++;
            if (r < row_min) row_min = r;
            if (r > row_max) row_max = r;
            if (k < col_min) col_min = k;
            if (k > col_max) col_max = k;
        }
    double mean = sum / (double)(w * h), var = sum2 / (double)(w * h) - mean * mean;
    free(rgba);
    reb_figure_destroy(f);
    /* Corners and most of the image are white; axes and text make some dark pixels. */
    assert_true(mean > 200.0);
    assert_true(var > 50.0);
    assert_true(dark > 500);
    /* The line spans most of the width (plot area = width - margins of ~8 + 2 text heights) */
    assert_true(blue > 500);
    assert_true(col_max - col_min > w / 2);
    /* ... and is thin (3 pen widths, anti-aliased) ... */
    assert_true(row_max - row_min <= 6);
    /* ... in the middle of the axes: the axes sit between the top pad and the bottom pad, so the
     * middle row lies within 15 % of the image height of h/2. */
    double mid = 0.5 * (double)(row_min + row_max);
    assert_true(fabs(mid - 0.5 * (double)h) < 0.15 * (double)h);
}

/* f rendered into a new w x h RGBA buffer (caller frees), f destroyed; skips the test when PLplot
 * has no memcairo driver. */
static unsigned char *render_destroy(reb_figure *f, size_t w, size_t h)
{
    unsigned char *rgba = malloc(w * h * 4);
    assert_non_null(rgba);
    int rc = reb_figure_render_rgba(f, rgba);
    reb_figure_destroy(f);
    if (rc == REB_EUNSUPPORTED) {
        free(rgba);
        printf("skipped: PLplot without memcairo (%s)\n", reb_last_error());
        skip();
    }
    assert_int_equal(rc, REB_OK);
    return rgba;
}

/* Topmost blue (palette 0) pixel in the rightmost column holding blue: where a line rising to the
 * right ends (a legend's blue line sample sits left of its text, never in that column); h if none. */
static size_t top_blue_row(const unsigned char *rgba, size_t w, size_t h)
{
    for (size_t k = w; k-- > 0;)
        for (size_t r = 0; r < h; r++)
            if (is_blue(rgba + 4 * (r * w + k))) return r;
    return h;
}

/* Head room for text inside the axes: a line rising to the top right corner, with a legend of two
 * entries at the top right, must end below the legend (about 2.5 x 1.44 text heights of 13 px, plus
 * its offset) instead of running under it; without a legend the same line reaches the axes top. */
static void test_legend_keeps_data_clear(void **state)
{
    (void)state;
    size_t w = 800, h = 400;
    size_t top_row[2];
    for (int with_legend = 0; with_legend < 2; with_legend++) {
        reb_panel *p = NULL;
        reb_figure *f = one_panel(w, h, &p);
        double y[2000], flat[2] = {0.25, 0.25};
        for (size_t i = 0; i < 2000; i++) y[i] = 2.385 * (double)i / 1999.0;
        reb_series_opts o = reb_series_opts_default();
        o.color = 0;
        o.line_width = 3.0;
        o.label = with_legend ? "rising line" : NULL;
        assert_int_equal(reb_panel_add_series_uniform(p, 0.0, 1e-3, y, 2000, &o), REB_OK);
        o.color = 1;
        o.label = with_legend ? "a flat reference" : NULL;
        assert_int_equal(reb_panel_add_series_uniform(p, 0.0, 1.999, flat, 2, &o), REB_OK);
        unsigned char *rgba = render_destroy(f, w, h);
        top_row[with_legend] = top_blue_row(rgba, w, h);
        free(rgba);
    }
    /* two rows of 1.44 x 13 px = 37 px of legend text alone */
    printf("top blue row: %zu without, %zu with the legend\n", top_row[0], top_row[1]);
    assert_true(top_row[1] < h && top_row[1] >= top_row[0] + 37);
}

static void test_decimate_keeps_extremes(void **state)
{
    (void)state;
    size_t n = 100000, cols = 500;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    size_t cap = reb__plot_decimate_cap(n, cols);
    assert_int_equal(cap, 4 * cols + 4);
    double *xo = malloc(cap * sizeof *xo), *yo = malloc(cap * sizeof *yo);
    for (size_t i = 0; i < n; i++) {
        x[i] = (double)i / FS_HZ;
        y[i] = 0.1 * sin(0.37 * (double)i);
    }
    y[31415] = 7.25;  /* an isolated spike (one impact) must survive */
    y[77777] = -3.5;
    y[50000] = NAN;
    size_t m = reb__plot_decimate(x, y, n, x[0], x[n - 1], cols, xo, yo);
    assert_true(m <= 2 * cols);
    assert_true(m >= cols); /* every column has points: a min and usually a max */
    double ymax = -INFINITY, ymin = INFINITY;
    for (size_t i = 0; i < m; i++) {
        if (i) assert_true(xo[i] >= xo[i - 1]);
        if (yo[i] > ymax) ymax = yo[i];
        if (yo[i] < ymin) ymin = yo[i];
    }
    assert_true(ymax == 7.25);
    assert_true(ymin == -3.5);

    /* A zoomed view keeps only visible points plus one neighbour each side. */
    m = reb__plot_decimate(x, y, n, x[1000], x[1099], cols, xo, yo);
    assert_int_equal(m, 102);
    assert_true(xo[0] == x[999] && xo[101] == x[1100]);
    /* Few points: copied unchanged. */
    m = reb__plot_decimate(x, y, 1000, x[0], x[999], cols, xo, yo);
    assert_int_equal(m, 1000);
    assert_memory_equal(yo, y, 1000 * sizeof *y);
    free(x);
    free(y);
    free(xo);
    free(yo);
}

/* Several figures exist at once and are written interleaved; large series render quickly. */
static void test_several_figures(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("plot");
    assert_non_null(dir);
    reb_figure *a = make_demo(900, 500), *b = make_demo(1200, 700);
    char pa[4200], pb[4200];
    snprintf(pa, sizeof pa, "%s/a.png", dir);
    snprintf(pb, sizeof pb, "%s/b.png", dir);
    assert_int_equal(reb_figure_write(a, pa, REB_PLOT_PNG), REB_OK);
    assert_int_equal(reb_figure_write(b, pb, REB_PLOT_PNG), REB_OK);
    assert_int_equal(reb_figure_write(a, pa, REB_PLOT_PNG), REB_OK);
    assert_png(pa, 900, 500, 20000);
    assert_png(pb, 1200, 700, 20000);
    reb_figure_destroy(a);
    reb_figure_destroy(b);
    test_rmtree(dir);
    free(dir);
}

typedef struct {
    char path[4200];
    int rc;
} job;

static void *write_job(void *arg)
{
    job *j = arg;
    reb_figure *f = make_demo(700, 400);
    j->rc = reb_figure_write(f, j->path, REB_PLOT_PNG);
    reb_figure_destroy(f);
    return NULL;
}

/* PLplot is not thread-safe; the module serialises it, so concurrent writes both succeed. */
static void test_threads_serialised(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("plot");
    assert_non_null(dir);
    job jobs[2];
    pthread_t th[2];
    for (int i = 0; i < 2; i++) {
        snprintf(jobs[i].path, sizeof jobs[i].path, "%s/t%d.png", dir, i);
        jobs[i].rc = -100;
        assert_int_equal(pthread_create(&th[i], NULL, write_job, &jobs[i]), 0);
    }
    for (int i = 0; i < 2; i++) {
        pthread_join(th[i], NULL);
        assert_int_equal(jobs[i].rc, REB_OK);
        assert_png(jobs[i].path, 700, 400, 10000);
    }
    assert_true(test_file_hash(jobs[0].path) == test_file_hash(jobs[1].path));
    test_rmtree(dir);
    free(dir);
}

#define EXPECT_ERR(call, code)                                                                      \
    do {                                                                                            \
        reb_clear_error();                                                                          \
        assert_int_equal((call), (code));                                                           \
        assert_true(reb_last_error()[0] != '\0');                                                   \
    } while (0)

/* A colour map: z rising from left to right over 4 x 3 cells with uneven rows; the leftmost cells
 * are viridis' dark violet (68, 1, 84), the rightmost its yellow (253, 231, 37); the colour bar sits
 * right of the axes (yellow at its top, violet at its bottom). Error bars: a vertical red bar of
 * the given span at its x. */
static void test_image_and_errorbars(void **state)
{
    (void)state;
    size_t w = 800, h = 400;
    reb_panel *p = NULL;
    reb_figure *f = one_panel(w, h, &p);
    const double xe[5] = {0.0, 1.0, 2.0, 3.0, 4.0}, ye[4] = {0.0, 1.0, 1.585, 2.0};
    double z[12];
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 4; i++) z[j * 4 + i] = 2.385 * i;
    reb_image_opts io = reb_image_opts_default();
    io.zlabel = "kurtosis [1]";
    assert_int_equal(reb_panel_add_image(p, z, 4, 3, xe, ye, &io), REB_OK);
    EXPECT_ERR(reb_panel_add_image(p, z, 4, 3, xe, ye, &io), REB_EINVAL); /* one per panel */
    unsigned char *rgba = render_destroy(f, w, h);
    /* the middle row of the image: scan for the violet run and the yellow run */
    size_t violet_min = w, yellow_max = 0, row = h / 2;
    for (size_t k = 0; k < w; k++) {
        const unsigned char *px = rgba + 4 * (row * w + k);
        if (abs(px[0] - 68) < 12 && abs(px[1] - 1) < 12 && abs(px[2] - 84) < 12 && k < violet_min) violet_min = k;
        if (abs(px[0] - 253) < 12 && abs(px[1] - 231) < 12 && abs(px[2] - 37) < 12) yellow_max = k;
    }
    printf("image row %zu: violet from column %zu, yellow up to column %zu\n", row, violet_min, yellow_max);
    assert_true(violet_min < w / 3);
    assert_true(yellow_max > w / 2);
    free(rgba);

    /* error bars: the axes span y 0..10; a bar from 2 to 8 at x = 0.5 */
    f = one_panel(w, h, &p);
    assert_int_equal(reb_panel_set_ylim(p, 0.0, 10.0), REB_OK);
    assert_int_equal(reb_panel_set_xlim(p, 0.0, 1.0), REB_OK);
    const double ex = 0.5, lo = 2.0, hi = 8.0;
    assert_int_equal(reb_panel_add_errorbars(p, &ex, &lo, &hi, 1, 3), REB_OK);
    EXPECT_ERR(reb_panel_add_errorbars(p, &ex, &lo, &hi, 0, 3), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_errorbars(p, &ex, &lo, &hi, 1, REB_COLOR_AUTO), REB_EINVAL);
    rgba = render_destroy(f, w, h);
    size_t top = h, bot = 0;
    for (size_t r = 0; r < h; r++)
        for (size_t k = 0; k < w; k++) {
            const unsigned char *px = rgba + 4 * (r * w + k);
            if (px[0] > 180 && px[1] < 90 && px[2] < 90) { /* palette red (214, 39, 40) */
                if (r < top) top = r;
                if (r > bot) bot = r;
            }
        }
    free(rgba);
    /* 6 of the 10 units: 60 % of the axes height, which is most of h (400 px) less the margins */
    printf("error bar rows %zu..%zu\n", top, bot);
    assert_true(bot > top && (double)(bot - top) > 0.35 * (double)h && (double)(bot - top) < 0.6 * (double)h);
}

static void test_invalid_arguments(void **state)
{
    (void)state;
    reb_figure *f = NULL;
    reb_figure_config c = reb_figure_config_default();
    c.width_px = 199;
    EXPECT_ERR(reb_figure_create(&f, &c, 1), REB_EINVAL);
    assert_null(f);
    c = reb_figure_config_default();
    c.height_px = 9000;
    EXPECT_ERR(reb_figure_create(&f, &c, 1), REB_EINVAL);
    c = reb_figure_config_default();
    c.font_scale = NAN;
    EXPECT_ERR(reb_figure_create(&f, &c, 1), REB_EINVAL);
    c = reb_figure_config_default();
    EXPECT_ERR(reb_figure_create(&f, &c, 0), REB_EINVAL);
    EXPECT_ERR(reb_figure_create(&f, &c, 9), REB_EINVAL);
    assert_int_equal(reb_figure_create(&f, &c, 2), REB_OK);
    assert_int_equal(reb_figure_panel_count(f), 2);
    reb_panel *p = reb_figure_panel(f, 1);

    EXPECT_ERR(reb_panel_set_xlim(p, 2.0, 1.0), REB_EINVAL);
    EXPECT_ERR(reb_panel_set_xlim(p, 1.0, 1.0), REB_EINVAL);
    EXPECT_ERR(reb_panel_set_ylim(p, -INFINITY, 1.0), REB_EINVAL);
    assert_int_equal(reb_panel_set_ylim(p, NAN, 1.0), REB_OK); /* one end automatic */
    EXPECT_ERR(reb_panel_set_yscale(p, (reb_axis_scale)7, 1.0, 80.0), REB_EINVAL);
    EXPECT_ERR(reb_panel_set_yscale(p, REB_SCALE_DB, 0.0, 80.0), REB_EINVAL);
    EXPECT_ERR(reb_panel_set_yscale(p, REB_SCALE_DB, 1.0, -3.0), REB_EINVAL);
    EXPECT_ERR(reb_panel_set_legend(p, (reb_legend_pos)42), REB_EINVAL);

    double y[4] = {1.0, 2.0, 3.0, 4.0}, x[4] = {0.0, 1.0, 2.0, 3.0};
    reb_series_opts o = reb_series_opts_default();
    EXPECT_ERR(reb_panel_add_series(p, x, y, 0, &o), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_series_uniform(p, 0.0, 0.0, y, 4, &o), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_series_uniform(p, NAN, 1.0, y, 4, &o), REB_EINVAL);
    o.color = REB_PLOT_NCOLORS;
    EXPECT_ERR(reb_panel_add_series(p, x, y, 4, &o), REB_EINVAL);
    o = reb_series_opts_default();
    o.style = (reb_series_style)9;
    EXPECT_ERR(reb_panel_add_series(p, x, y, 4, &o), REB_EINVAL);
    o = reb_series_opts_default();
    o.line_width = 0.0;
    EXPECT_ERR(reb_panel_add_series(p, x, y, 4, &o), REB_EINVAL);
    o = reb_series_opts_default();
    o.marker_scale = -1.0;
    EXPECT_ERR(reb_panel_add_series(p, x, y, 4, &o), REB_EINVAL);
    o = reb_series_opts_default();
    o.baseline = NAN;
    EXPECT_ERR(reb_panel_add_series(p, x, y, 4, &o), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_vline(p, NAN, "x", REB_COLOR_AUTO), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_vline(p, 1.0, "x", 99), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_hline(p, INFINITY, NULL, REB_COLOR_AUTO), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_harmonics(p, 0.0, 3, "BPFO", REB_COLOR_AUTO), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_harmonics(p, 81.3, 0, "BPFO", REB_COLOR_AUTO), REB_EINVAL);
    EXPECT_ERR(reb_panel_add_harmonics(p, 81.3, 1001, "BPFO", REB_COLOR_AUTO), REB_EINVAL);

    EXPECT_ERR(reb_figure_write(f, "", REB_PLOT_PNG), REB_EINVAL);
    EXPECT_ERR(reb_figure_write(f, "-", REB_PLOT_PNG), REB_EINVAL);
    EXPECT_ERR(reb_figure_write(f, "/tmp/x.png", (reb_plot_format)5), REB_EINVAL);
    EXPECT_ERR(reb_figure_write(f, "/nonexistent-dir-rebsim/x.png", REB_PLOT_PNG), REB_EIO);
    EXPECT_ERR(reb_figure_write(f, "/nonexistent-dir-rebsim/x.svg", REB_PLOT_SVG), REB_EIO);
    /* An empty figure (no series) still renders: axes only. */
    write_checked(f, "empty", 1200, 700, 5000, 0);
    reb_figure_destroy(f);
    reb_figure_destroy(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_and_svg_files),     cmocka_unit_test(test_rendered_line_geometry),
        cmocka_unit_test(test_legend_keeps_data_clear),
        cmocka_unit_test(test_decimate_keeps_extremes), cmocka_unit_test(test_several_figures),
        cmocka_unit_test(test_threads_serialised),   cmocka_unit_test(test_invalid_arguments),
        cmocka_unit_test(test_log_axis_and_styles), cmocka_unit_test(test_image_and_errorbars),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
