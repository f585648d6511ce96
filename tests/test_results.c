/* Result files (results.h): tables of every shape (uniform and explicit axes, no axis, one and
 * several columns, nested groups, empty tables, NaN/Inf/-0/subnormal values) in every format, read
 * back by Debian's python3-h5py, scipy.io.loadmat and numpy.load and compared bit for bit with the
 * arrays in memory (tests/support/results_check.py); the MAT v7.3 switch; bad names, duplicates,
 * disk errors (folder gone, file size limit), nothing published on failure, HDF5's error printing
 * restored.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <hdf5.h>
#include <jansson.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/io_internal.h"
#include "io/results_internal.h"
#include "rebsim/io.h"
#include "rebsim/results.h"
#include "support/test_util.h"

#define N_SPEC 1000
#define N_ORDER 300
#define N_MARK 17

/* The fixture's arrays: deterministic values with entropy, and the awkward ones. */
typedef struct {
    double amp[N_SPEC], mask[N_SPEC], sig[N_SPEC], avg[N_SPEC];
    double order[N_ORDER], oamp[N_ORDER], ophase[N_ORDER], bamp[N_ORDER];
    double t_mark[N_MARK];
    double odd[12];
} arrays;

static void fill(arrays *a)
{
    uint64_t s = 0x5eed;
    for (size_t i = 0; i < N_SPEC; i++) {
        s = s * 6364136223846793005u + 1442695040888963407u;
        a->amp[i] = (double)(s >> 11) * 0x1p-53 * 3.7 / (1.0 + (double)i);
        a->mask[i] = exp(-(double)i / 97.0) * 2.385;
        a->sig[i] = sin(0.0123 * (double)i) * 1e-3;
        a->avg[i] = (double)i / 7.0;
    }
    a->amp[5] = NAN;
    a->amp[6] = INFINITY;
    a->amp[7] = -INFINITY;
    a->amp[8] = -0.0;
    for (size_t i = 0; i < N_ORDER; i++) {
        a->order[i] = 0.0125 * (double)i + 1e-3 * sin((double)i); /* explicit, not uniform */
        a->oamp[i] = 1.0 / (1.0 + fabs(a->order[i] - 4.88));
        a->ophase[i] = cos((double)i) * 3.14159;
        a->bamp[i] = a->oamp[i] * 0.731;
    }
    for (size_t i = 0; i < N_MARK; i++) a->t_mark[i] = 0.0613 * (double)i + 1e-4 * (double)(i * i);
    const double odd[12] = {5e-324, 2.2250738585072009e-308, DBL_MIN, DBL_MAX, -DBL_MAX, 0.1, 1.0 / 3.0,
                            -0.0, 1e23, NAN, 9007199254740993.0, 123456789.0};
    memcpy(a->odd, odd, sizeof odd);
}

/* The tables the round trip writes; cols point into a. */
typedef struct {
    reb_results_column spec[1], mask[3], marks[1], ord[2], bord[1], empty[2], odd[1];
    reb_results_table t[7];
} tables;

static void make_tables(tables *tb, const arrays *a)
{
    memset(tb, 0, sizeof *tb);
    tb->spec[0] = (reb_results_column){"amplitude", "g", a->amp};
    tb->mask[0] = (reb_results_column){"mask", "g", a->mask};
    tb->mask[1] = (reb_results_column){"signal_binned", "g", a->sig};
    tb->mask[2] = (reb_results_column){"average", "1", a->avg};
    tb->marks[0] = (reb_results_column){"t_s", "s", a->t_mark};
    tb->ord[0] = (reb_results_column){"amplitude", "g", a->oamp};
    tb->ord[1] = (reb_results_column){"phase_rad", "rad", a->ophase};
    tb->bord[0] = (reb_results_column){"amplitude", "g", a->bamp};
    tb->empty[0] = (reb_results_column){"a", "1", NULL};
    tb->empty[1] = (reb_results_column){"b", "1", NULL};
    tb->odd[0] = (reb_results_column){"value", "1", a->odd};
    tb->t[0] = (reb_results_table){NULL, "spectrum", "one-sided amplitude spectrum", N_SPEC, "f_hz", "Hz", NULL,
                                   0.0, 0.5, 1, tb->spec};
    tb->t[1] = (reb_results_table){"", "mask", NULL, N_SPEC, "f_hz", "Hz", NULL, 12.5, 82.0, 3, tb->mask};
    tb->t[2] = (reb_results_table){"marker_sets/shaft", "markers", "marker times", N_MARK, NULL, NULL, NULL,
                                   0, 0, 1, tb->marks};
    tb->t[3] = (reb_results_table){"marker_sets/shaft", "order_spectrum", "envelope order spectrum",
                                   N_ORDER, "order", "order", a->order, 0, 0, 2, tb->ord};
    tb->t[4] = (reb_results_table){"marker_sets/bearing", "order_spectrum", NULL, N_ORDER, "order", "order",
                                   NULL, 0.0, 0.0125, 1, tb->bord};
    tb->t[5] = (reb_results_table){"deep/a/b", "empty", "no rows", 0, "t_s", "s", NULL, 0, 1e-3, 2, tb->empty};
    tb->t[6] = (reb_results_table){"extremes", "odd", "awkward doubles", 12, NULL, NULL, NULL, 0, 0, 1, tb->odd};
}

static int write_raw(const char *dir, const char *name, const double *x, size_t n)
{
    char p[4096];
    int len = snprintf(p, sizeof p, "%s/%s.f64", dir, name);
    if (len < 0 || (size_t)len >= sizeof p) return -1;
    FILE *f = fopen(p, "wb");
    if (!f) return -1;
    size_t w = n ? fwrite(x, sizeof *x, n, f) : 0;
    return fclose(f) == 0 && w == n ? 0 : -1;
}

/* expected.json for results_check.py: the tables with raw copies of every array. */
static json_t *describe(const tables *tb, size_t nt, const char *raw_dir)
{
    json_t *list = json_array();
    char key[256];
    for (size_t i = 0; i < nt; i++) {
        const reb_results_table *t = &tb->t[i];
        json_t *jt = json_object(), *cols = json_array();
        json_object_set_new(jt, "group", json_string(t->group ? t->group : ""));
        json_object_set_new(jt, "name", json_string(t->name));
        json_object_set_new(jt, "description", t->description ? json_string(t->description) : json_null());
        json_object_set_new(jt, "n", json_integer((json_int_t)t->n));
        if (t->axis_name) {
            json_object_set_new(jt, "axis_name", json_string(t->axis_name));
            json_object_set_new(jt, "axis_unit", json_string(t->axis_unit));
            snprintf(key, sizeof key, "t%zu_axis", i);
            if (t->axis) {
                assert_int_equal(write_raw(raw_dir, key, t->axis, t->n), 0);
                json_object_set_new(jt, "axis_raw", json_string(key));
            } else {
                double ax[N_SPEC];
                for (size_t k = 0; k < t->n; k++) ax[k] = t->axis_start + (double)k * t->axis_step;
                assert_int_equal(write_raw(raw_dir, key, ax, t->n), 0);
                json_object_set_new(jt, "axis_raw", json_string(key));
                json_object_set_new(jt, "axis_start", json_real(t->axis_start));
                json_object_set_new(jt, "axis_step", json_real(t->axis_step));
            }
        }
        for (size_t c = 0; c < t->n_columns; c++) {
            snprintf(key, sizeof key, "t%zu_c%zu", i, c);
            assert_int_equal(write_raw(raw_dir, key, t->columns[c].x, t->n), 0);
            json_t *jc = json_object();
            json_object_set_new(jc, "name", json_string(t->columns[c].name));
            json_object_set_new(jc, "unit", json_string(t->columns[c].unit));
            json_object_set_new(jc, "raw", json_string(key));
            json_array_append_new(cols, jc);
        }
        json_object_set_new(jt, "columns", cols);
        json_array_append_new(list, jt);
    }
    return list;
}

static void add_attrs(reb_results *r)
{
    assert_int_equal(reb_results_attr_number(r, "", "n_impacts", 82), REB_OK);
    assert_int_equal(reb_results_attr_string(r, NULL, "pulse", "built-in SYNTHETIC pulse"), REB_OK);
    assert_int_equal(reb_results_attr_number(r, "marker_sets/shaft", "peak_order", 4.8812345678901234), REB_OK);
    assert_int_equal(reb_results_attr_number(r, "marker_sets/shaft", "sharpness", NAN), REB_OK);
    assert_int_equal(reb_results_attr_number(r, "marker_sets/shaft", "sharpness", 0.731), REB_OK); /* replaced */
    assert_int_equal(reb_results_attr_number(r, "marker_sets/bearing", "timing_error_s", NAN), REB_OK);
    assert_int_equal(reb_results_attr_number(r, "marker_sets/bearing", "upper", -INFINITY), REB_OK);
}

/* Names in dir that start with '.' (temporaries). */
static size_t hidden_files(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (e->d_name[0] == '.' && strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
    closedir(d);
    return n;
}

static void write_set(const char *dir, reb_results_format f, const tables *tb, size_t *n_files)
{
    reb_outset *set;
    reb_results *r;
    assert_int_equal(reb_outset_create(&set, dir), REB_OK);
    assert_int_equal(reb_outset_add_text(set, "summary.json", "{}\n"), REB_OK);
    int rc = reb_results_create(&r, set, f, "results");
    if (rc) fail_msg("%s: %s", reb_results_format_name(f), reb_last_error());
    for (size_t i = 0; i < 7; i++) {
        rc = reb_results_add_table(r, &tb->t[i]);
        if (rc) fail_msg("%s table %zu: %s", reb_results_format_name(f), i, reb_last_error());
    }
    add_attrs(r);
    /* the set refuses to publish before close */
    if (f == REB_RESULTS_H5 || f == REB_RESULTS_MAT) {
        reb_outset *s2;
        reb_results *r2;
        char d2[4400];
        snprintf(d2, sizeof d2, "%s-unclosed", dir);
        assert_int_equal(reb_outset_create(&s2, d2), REB_OK);
        assert_int_equal(reb_results_create(&r2, s2, f, "results"), REB_OK);
        assert_int_equal(reb_results_add_table(r2, &tb->t[0]), REB_OK);
        assert_int_equal(reb_outset_commit(s2), REB_EINVAL);
        assert_non_null(strstr(reb_last_error(), "not finished"));
        reb_results_destroy(r2);
        reb_outset_destroy(s2);
        struct stat st;
        assert_int_not_equal(stat(d2, &st), 0); /* nothing published, the folder removed again */
    }
    rc = reb_results_close(r);
    if (rc) fail_msg("%s close: %s", reb_results_format_name(f), reb_last_error());
    assert_int_equal(reb_results_close(r), REB_EINVAL);
    assert_int_equal(reb_results_add_table(r, &tb->t[0]), REB_EINVAL);
    const char *files = reb_results_files(r);
    size_t nf = 0;
    for (const char *p = files; *p; p++) nf += *p == '\n';
    *n_files = nf;
    assert_int_equal(reb_outset_commit(set), REB_OK);
    reb_results_destroy(r);
    reb_outset_destroy(set);
    assert_int_equal(test_dir_count(dir), nf + 1);
    assert_int_equal(hidden_files(dir), 0);
}

/* A scratch folder with raw/ for the expected arrays, and the fixture's arrays and tables. */
typedef struct {
    char *dir;
    char raw[4200];
    arrays *a;
    tables *tb;
} fixture;

static void fixture_begin(fixture *fx, const char *tag)
{
    fx->dir = test_mkdtemp(tag);
    assert_non_null(fx->dir);
    fx->a = malloc(sizeof *fx->a);
    fx->tb = malloc(sizeof *fx->tb);
    assert_non_null(fx->a);
    assert_non_null(fx->tb);
    fill(fx->a);
    make_tables(fx->tb, fx->a);
    snprintf(fx->raw, sizeof fx->raw, "%s/raw", fx->dir);
    assert_int_equal(mkdir(fx->raw, 0777), 0);
}

/* expected.json for the nt tables of tb (formats: JSON list or NULL = all four), the Python oracle,
 * then the scratch folder removed; skips when the oracle cannot run. */
static void fixture_check(fixture *fx, const tables *tb, size_t nt, json_t *formats)
{
    char path[4300], arg[4400];
    json_t *doc = json_object();
    json_object_set_new(doc, "dir", json_string(fx->dir));
    json_object_set_new(doc, "raw", json_string(fx->raw));
    if (formats) json_object_set_new(doc, "formats", formats);
    json_object_set_new(doc, "tables", describe(tb, nt, fx->raw));
    snprintf(path, sizeof path, "%s/expected.json", fx->dir);
    assert_int_equal(json_dump_file(doc, path, JSON_INDENT(1) | JSON_REAL_PRECISION(17)), 0);
    json_decref(doc);
    snprintf(arg, sizeof arg, "'%s'", path);
    int rc = test_python("results_check.py", arg);
    test_rmtree(fx->dir);
    free(fx->dir);
    free(fx->a);
    free(fx->tb);
    if (rc == 77) skip();
    assert_int_equal(rc, 0);
}

/* Every format, then the Python oracle on all of them. */
static void test_round_trip(void **state)
{
    (void)state;
    fixture fx;
    fixture_begin(&fx, "results");
    char sub[4300];
    const char *dir = fx.dir;
    const size_t want_files[4] = {1, 1, 12 + 1, 7}; /* h5, mat, npy (+ index), csv */
    for (int f = 0; f < 4; f++) {
        size_t nf;
        snprintf(sub, sizeof sub, "%s/%s", dir, reb_results_format_name((reb_results_format)f));
        write_set(sub, (reb_results_format)f, fx.tb, &nf);
        assert_int_equal(nf, want_files[f]);
    }
    /* CSV: today's layout, exactly, for a small table */
    snprintf(sub, sizeof sub, "%s/csv/markers_shaft.csv", dir);
    FILE *fp = fopen(sub, "r");
    assert_non_null(fp);
    char line[256];
    assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "t_s\n");
    assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "0\n");
    assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "0.0614\n");
    fclose(fp);
    snprintf(sub, sizeof sub, "%s/csv/spectrum.csv", dir);
    fp = fopen(sub, "r");
    assert_non_null(fp);
    assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "f_hz,amplitude\n");
    for (int i = 0; i < 7; i++) assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "3,inf\n"); /* row 6 */
    fclose(fp);

    fixture_check(&fx, fx.tb, 7, NULL);
}

/* MAT: a table beyond the level-5 limit (made small here) turns the file into v7.3, earlier
 * tables copied; checked with h5py. */
static void test_mat73(void **state)
{
    (void)state;
    fixture fx;
    fixture_begin(&fx, "results73");
    const tables *tb = fx.tb;
    char sub[4300];
    snprintf(sub, sizeof sub, "%s/mat73", fx.dir);
    reb_outset *set;
    reb_results *r;
    assert_int_equal(reb_outset_create(&set, sub), REB_OK);
    assert_int_equal(reb_results_create(&r, set, REB_RESULTS_MAT, "results"), REB_OK);
    reb__results_set_mat_limit(r, 65536 + 4000); /* the 300-row tables fit, the 1000-row ones do not */
    const int order[3] = {3, 4, 0};              /* small, small, large */
    reb_results_table t3[3];
    for (int i = 0; i < 3; i++) {
        t3[i] = tb->t[order[i]];
        if (reb_results_add_table(r, &t3[i]) != REB_OK) fail_msg("%s", reb_last_error());
    }
    add_attrs(r);
    if (reb_results_close(r) != REB_OK) fail_msg("%s", reb_last_error());
    assert_int_equal(reb_outset_commit(set), REB_OK);
    reb_results_destroy(r);
    reb_outset_destroy(set);
    assert_int_equal(hidden_files(sub), 0);
    assert_int_equal(test_dir_count(sub), 1);
    tables tb3 = *tb;
    for (int i = 0; i < 3; i++) tb3.t[i] = t3[i];
    fixture_check(&fx, &tb3, 3, json_pack("[s]", "mat73"));
}

static void expect_einval(reb_results *r, const reb_results_table *t, const char *what)
{
    int rc = reb_results_add_table(r, t);
    if (rc != REB_EINVAL) fail_msg("%s: %d, expected REB_EINVAL", what, rc);
    if (!reb_last_error()[0]) fail_msg("%s: no message", what);
    if (strchr(reb_last_error(), '\n')) fail_msg("%s: message has a line break", what);
}

static void test_bad_input(void **state)
{
    (void)state;
    reb_results_format f;
    assert_int_equal(reb_results_format_parse("HDF5", &f), REB_OK);
    assert_int_equal(f, REB_RESULTS_H5);
    assert_int_equal(reb_results_format_parse("Mat", &f), REB_OK);
    assert_int_equal(f, REB_RESULTS_MAT);
    assert_int_equal(reb_results_format_parse("xlsx", &f), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "h5, mat, npy, csv"));
    assert_string_equal(reb_results_format_name(REB_RESULTS_NPY), "npy");
    char *dir = test_mkdtemp("resultsbad");
    assert_non_null(dir);
    double x[3] = {1, 2, 3};
    for (int fi = 0; fi < 4; fi++) {
        char sub[4200];
        snprintf(sub, sizeof sub, "%s/%d", dir, fi);
        reb_outset *set;
        reb_results *r;
        assert_int_equal(reb_outset_create(&set, sub), REB_OK);
        assert_int_equal(reb_results_create(&r, set, (reb_results_format)fi, "bad/stem"), REB_EINVAL);
        assert_int_equal(reb_results_create(&r, set, (reb_results_format)fi, ".hidden"), REB_EINVAL);
        assert_int_equal(reb_results_create(&r, set, (reb_results_format)fi, "res"), REB_OK);
        reb_results_column c = {"amplitude", "g", x}, c2[2] = {{"a", "g", x}, {"a", "g", x}};
        reb_results_table good = {NULL, "spectrum", NULL, 3, "f_hz", "Hz", NULL, 0, 1, 1, &c}, t;
        t = good, t.name = "1abc";
        expect_einval(r, &t, "name starting with a digit");
        t = good, t.name = NULL;
        expect_einval(r, &t, "NULL name");
        t = good, t.group = "a//b";
        expect_einval(r, &t, "empty group component");
        t = good, t.group = "a/b c";
        expect_einval(r, &t, "blank in group");
        t = good, t.name = "a234567890123456789012345678901234567890123456789012345678901234";
        expect_einval(r, &t, "64-character name");
        t = good, t.description = "two\nlines";
        expect_einval(r, &t, "line break in description");
        t = good, t.n_columns = 0;
        expect_einval(r, &t, "no columns");
        t = good, t.columns = c2, t.n_columns = 2;
        expect_einval(r, &t, "duplicate column");
        reb_results_column cax = {"f_hz", "Hz", x};
        t = good, t.columns = &cax;
        expect_einval(r, &t, "column named like the axis");
        reb_results_column cu = {"amplitude", NULL, x};
        t = good, t.columns = &cu;
        expect_einval(r, &t, "NULL unit");
        reb_results_column cn = {"amplitude", "g", NULL};
        t = good, t.columns = &cn;
        expect_einval(r, &t, "NULL values");
        t = good, t.axis_step = NAN;
        expect_einval(r, &t, "NaN axis step");
        t = good, t.axis_unit = NULL;
        expect_einval(r, &t, "axis without unit");
        t = good, t.axis_name = "f hz";
        expect_einval(r, &t, "blank in axis name");
        if (fi == REB_RESULTS_MAT) {
            t = good, t.name = "summary";
            expect_einval(r, &t, "MAT table named summary");
            reb_results_column cr = {"units", "1", x};
            t = good, t.columns = &cr;
            expect_einval(r, &t, "MAT column named units");
            reb_results_column cs = {"f_hz_step", "1", x};
            t = good, t.columns = &cs;
            expect_einval(r, &t, "MAT column clashing with the axis step");
            t = good, t.name = "a23456789012345678901234567890123456789012345678901234567890", t.group = "abcd";
            expect_einval(r, &t, "MAT flat name over 63");
        }
        /* duplicates: the same (group, name) everywhere; the same flat name except in H5 */
        assert_int_equal(reb_results_add_table(r, &good), REB_OK);
        expect_einval(r, &good, "duplicate table");
        t = good, t.group = "x/y", t.name = "spectrum";
        assert_int_equal(reb_results_add_table(r, &t), REB_OK);
        t = good, t.group = "z/y", t.name = "spectrum";
        if (fi == REB_RESULTS_H5)
            assert_int_equal(reb_results_add_table(r, &t), REB_OK);
        else
            expect_einval(r, &t, "duplicate flat name");
        /* attributes */
        assert_int_equal(reb_results_attr_number(r, "", "2x", 1), REB_EINVAL);
        assert_int_equal(reb_results_attr_number(r, "a b", "x", 1), REB_EINVAL);
        assert_int_equal(reb_results_attr_string(r, "", "s", "tab\there"), REB_EINVAL);
        assert_int_equal(reb_results_attr_number(r, "g", "k", 1), REB_OK);
        assert_int_equal(reb_results_attr_number(r, "", "g", 1), REB_EINVAL); /* g is a group */
        assert_int_equal(reb_results_attr_number(r, "g/k", "v", 1), REB_EINVAL); /* k is a value */
        /* still usable after every refusal */
        assert_int_equal(reb_results_close(r), REB_OK);
        assert_int_equal(reb_outset_commit(set), REB_OK);
        reb_results_destroy(r);
        reb_outset_destroy(set);
    }
    test_rmtree(dir);
    free(dir);
}

/* Disk errors: a folder that disappears, a file size limit (works as root too: RLIMIT_FSIZE); the
 * error is a one-line REB_EIO, later calls repeat it, nothing is published. */
static void test_disk_errors(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("resultsio");
    assert_non_null(dir);
    static double big[200000];
    for (size_t i = 0; i < 200000; i++) big[i] = sin((double)i) * 1.2345678901234;
    reb_results_column c = {"x", "1", big};
    reb_results_table t = {NULL, "signal", NULL, 200000, "t_s", "s", NULL, 0, 4e-5, 1, &c};
    struct rlimit old;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    void (*old_sig)(int) = signal(SIGXFSZ, SIG_IGN);
    for (int fi = 0; fi < 4; fi++) {
        char sub[4200];
        reb_outset *set;
        reb_results *r;
        /* the folder removed under the set */
        snprintf(sub, sizeof sub, "%s/gone%d", dir, fi);
        assert_int_equal(reb_outset_create(&set, sub), REB_OK);
        assert_int_equal(rmdir(sub), 0);
        int rc = reb_results_create(&r, set, (reb_results_format)fi, "res");
        if (rc == REB_OK) {
            rc = reb_results_add_table(r, &t);
            if (rc == REB_OK) rc = reb_results_close(r);
            reb_results_destroy(r);
        }
        assert_int_equal(rc, REB_EIO);
        assert_null(strchr(reb_last_error(), '\n'));
        reb_outset_destroy(set);
        /* a file size limit of 64 KiB: the 1.6 MB table cannot be written */
        snprintf(sub, sizeof sub, "%s/full%d", dir, fi);
        assert_int_equal(reb_outset_create(&set, sub), REB_OK);
        assert_int_equal(reb_outset_add_text(set, "summary.json", "{}\n"), REB_OK);
        assert_int_equal(reb_results_create(&r, set, (reb_results_format)fi, "res"), REB_OK);
        struct rlimit lim = old;
        lim.rlim_cur = 65536;
        assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
        rc = reb_results_add_table(r, &t);
        if (rc == REB_OK) rc = reb_results_close(r);
        assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
        if (rc != REB_EIO) fail_msg("%s: %d (%s), expected REB_EIO", reb_results_format_name((reb_results_format)fi), rc,
                                    reb_last_error());
        assert_null(strchr(reb_last_error(), '\n'));
        printf("%s: %s\n", reb_results_format_name((reb_results_format)fi), reb_last_error());
        assert_int_equal(reb_results_close(r), REB_EIO); /* the failure is repeated */
        assert_int_not_equal(reb_outset_commit(set), REB_OK);
        reb_results_destroy(r);
        reb_outset_destroy(set);
        struct stat st;
        assert_int_not_equal(stat(sub, &st), 0); /* nothing published: the folder it made is gone */
    }
    signal(SIGXFSZ, old_sig);
    test_rmtree(dir);
    free(dir);
}

/* The large datasets of results.h5 are written directly (io_internal.h: reb__direct_pwrite), not
 * through H5Dwrite: what HDF5 reads back is every value, bit for bit, also with a length that is
 * no whole number of blocks, with an explicit axis, beside small tables written by HDF5. */
static void test_h5_direct(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("resultsdio");
    assert_non_null(dir);
    const size_t n = 1234567; /* 9.4 MiB: more than one bounce chunk, a partial last block */
    double *x = malloc(n * sizeof *x), *ax = malloc(n * sizeof *ax), *back = malloc(n * sizeof *back);
    assert_non_null(x);
    assert_non_null(ax);
    assert_non_null(back);
    for (size_t i = 0; i < n; i++) {
        x[i] = sin(0.001 * (double)i) * 1.2345678901234 + 1e-300 * (double)(i % 7);
        ax[i] = 0.5 * (double)i + 1e-9 * cos((double)i);
    }
    x[17] = NAN;
    x[n - 1] = -INFINITY;
    double small[3] = {1, 2, 3};
    reb_results_column c = {"x", "V", x}, cs = {"s", "1", small};
    reb_results_table big = {"g", "big", NULL, n, "t_s", "s", ax, 0, 0, 1, &c};
    reb_results_table tiny = {NULL, "tiny", NULL, 3, NULL, NULL, NULL, 0, 0, 1, &cs};
    reb_results_table big2 = {"g", "big2", NULL, n - 1, "t_s", "s", NULL, 0, 4e-5, 1, &c};
    reb_outset *set;
    reb_results *r;
    assert_int_equal(reb_outset_create(&set, dir), REB_OK);
    assert_int_equal(reb_results_create(&r, set, REB_RESULTS_H5, "res"), REB_OK);
    assert_int_equal(reb_results_add_table(r, &big), REB_OK);
    assert_int_equal(reb_results_add_table(r, &tiny), REB_OK);
    assert_int_equal(reb_results_add_table(r, &big2), REB_OK);
    assert_int_equal(reb_results_close(r), REB_OK);
    reb_results_destroy(r);
    assert_int_equal(reb_outset_commit(set), REB_OK);
    reb_outset_destroy(set);
    char path[4200];
    snprintf(path, sizeof path, "%s/res.h5", dir);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    const char *names[] = {"g/big/x", "g/big/t_s", "g/big2/x", "tiny/s"};
    const double *want[] = {x, ax, x, small};
    const size_t len[] = {n, n, n - 1, 3};
    for (int k = 0; k < 4; k++) {
        hid_t d = H5Dopen2(f, names[k], H5P_DEFAULT);
        assert_true(d >= 0);
        hid_t sp = H5Dget_space(d);
        hsize_t dim = 0;
        assert_int_equal(H5Sget_simple_extent_dims(sp, &dim, NULL), 1);
        assert_int_equal(dim, len[k]);
        assert_true(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, back) >= 0);
        assert_memory_equal(back, want[k], len[k] * sizeof *back);
        /* contiguous at an aligned offset: the condition of the direct path (which wrote these values) */
        if (len[k] > 1000) assert_int_equal(H5Dget_offset(d) % 4096, 0);
        H5Sclose(sp);
        H5Dclose(d);
    }
    H5Fclose(f);
    free(x);
    free(ax);
    free(back);
    test_rmtree(dir);
    free(dir);
}

/* reb__direct_pwrite itself: the bytes at an aligned and at an unaligned offset, arrays larger
 * than the ring (the caller waits for free slots), the data buffer reused at once; and a direct
 * write the kernel refuses (slots off their alignment: EINVAL) goes on through the page cache
 * with the same bytes and stops using direct writes. */
static void test_direct_pwrite(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("dpwrite");
    assert_non_null(dir);
    char path[4200];
    snprintf(path, sizeof path, "%s/f", dir);
    int fd = open(path, O_RDWR | O_CREAT | O_TRUNC, 0644);
    assert_true(fd >= 0);
    const size_t n = 9 * REB__DIRECT_CHUNK + 3 * REB__DIRECT_ALIGN + 77; /* far more than the ring */
    unsigned char *data = malloc(n), *back = malloc(n);
    assert_non_null(data);
    assert_non_null(back);
    for (int pass = 0; pass < 2; pass++) {
        reb__direct *d = NULL;
        int e = reb__direct_create(&d, path);
        if (e) { /* no O_DIRECT here: what results.c does then is plain HDF5 */
            printf("note: no O_DIRECT on this file system (errno %d)\n", e);
            break;
        }
        if (pass == 1) reb__direct_test_skew(d, 1);
        const off_t off[2] = {(off_t)(4 * REB__DIRECT_ALIGN), (off_t)(4 * REB__DIRECT_ALIGN) + 100 + (off_t)n};
        for (int k = 0; k < 2; k++) {
            for (size_t i = 0; i < n; i++) data[i] = (unsigned char)((i + (size_t)k) * 2654435761u >> 13);
            assert_int_equal(reb__direct_pwrite(d, data, n, off[k]), 0);
            memset(data, 0xAB, n); /* the caller's buffer is free on return */
        }
        assert_int_equal(reb__direct_drain(d), 0);
        /* misaligned memory is refused by block devices (ext4 here); tmpfs takes any alignment, so
         * there the fallback is not exercised (the bytes are checked either way) */
        if (pass == 0) assert_int_equal(reb__direct_uses_odirect(d), 1);
        else if (reb__direct_uses_odirect(d))
            printf("note: this file system took misaligned direct writes: the fallback was not exercised\n");
        assert_int_equal(reb__direct_destroy(d), 0);
        for (int k = 0; k < 2; k++) {
            assert_int_equal(pread(fd, back, n, off[k]), (ssize_t)n);
            for (size_t i = 0; i < n; i++)
                if (back[i] != (unsigned char)((i + (size_t)k) * 2654435761u >> 13))
                    fail_msg("pass %d, write %d: byte %zu differs", pass, k, i);
        }
    }
    close(fd);
    free(data);
    free(back);
    test_rmtree(dir);
    free(dir);
}

/* HDF5's automatic error printing: off during our calls, the caller's setting afterwards. */
static herr_t my_printer(hid_t stack, void *data)
{
    (void)stack;
    (*(int *)data)++;
    return 0;
}

static void test_h5_error_printing(void **state)
{
    (void)state;
    int calls = 0;
    H5Eset_auto2(H5E_DEFAULT, my_printer, &calls);
    char *dir = test_mkdtemp("resultsh5");
    assert_non_null(dir);
    reb_outset *set;
    reb_results *r;
    assert_int_equal(reb_outset_create(&set, dir), REB_OK);
    assert_int_equal(reb_results_create(&r, set, REB_RESULTS_H5, "res"), REB_OK);
    double x[2] = {1, 2};
    reb_results_column c = {"x", "1", x};
    reb_results_table t = {"g", "t", NULL, 2, NULL, NULL, NULL, 0, 0, 1, &c};
    assert_int_equal(reb_results_add_table(r, &t), REB_OK);
    assert_int_equal(reb_results_attr_number(r, "g/t", "k", 1.5), REB_OK);
    assert_int_equal(reb_results_close(r), REB_OK);
    reb_results_destroy(r);
    reb_outset_destroy(set);
    H5E_auto2_t fn;
    void *data;
    H5Eget_auto2(H5E_DEFAULT, &fn, &data);
    assert_true(fn == my_printer && data == &calls);
    assert_int_equal(calls, 0); /* HDF5 printed nothing through it meanwhile */
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    test_rmtree(dir);
    free(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip), cmocka_unit_test(test_mat73),
        cmocka_unit_test(test_bad_input),  cmocka_unit_test(test_disk_errors),
        cmocka_unit_test(test_h5_error_printing), cmocka_unit_test(test_h5_direct),
        cmocka_unit_test(test_direct_pwrite),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
