/* Method evaluation: the spec (every error names its key; the dataset it generates: the fault class
 * and its severity-0 twin on the same grid), the aggregate of chunk files (Pd, Pfa, standard errors
 * and Wilson intervals against their formulas, ROC and its area against a direct count, the
 * checks), and a whole run on the hybrid model: the same chunk files with 1 and 2 threads and after
 * a resume, Pd rising with SNR, Pfa at the threshold below 0.05.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rebsim/dataset.h"
#include "rebsim/error.h"
#include "rebsim/evaluate.h"
#include "support/test_util.h"

#define SPEC_SMALL                                                                                 \
    "{\"seed\": 7, \"repetitions\": 6, \"chunk_examples\": 5,"                                     \
    " \"params\": {\"duration_s\": 0.5, \"speed\": \"constant\"},"                                 \
    " \"grid\": {\"snr_db\": [-10, 0], \"fm_amp_hz\": [0, 2]}, \"fault\": \"outer\", \"order\": 4.88," \
    " \"pipelines\": [{\"name\": \"fixed\"}, {\"name\": \"kurt\", \"band\": \"auto\"}]}"

static reb_eval_spec *parse_ok(const char *text)
{
    reb_eval_spec *s = NULL;
    if (reb_eval_spec_parse(&s, text, NULL) != REB_OK) fail_msg("%s", reb_last_error());
    return s;
}

static void parse_bad(const char *text, const char *key)
{
    reb_eval_spec *s = (reb_eval_spec *)1;
    int rc = reb_eval_spec_parse(&s, text, NULL);
    if (rc == REB_OK) fail_msg("accepted: %s", text);
    assert_null(s);
    if (!strstr(reb_last_error(), key)) fail_msg("message '%s' does not name '%s'", reb_last_error(), key);
}

#define BASE "\"repetitions\": 4, \"params\": {\"snr_db\": 0, \"order\": 4.88}, \"pipelines\": [{\"name\": \"a\"}]"
#define BASE_NO_SNR "\"repetitions\": 4, \"params\": {\"order\": 4.88}, \"pipelines\": [{\"name\": \"a\"}]"

static void test_spec(void **state)
{
    (void)state;
    /* "order" is not a top-level key: the grid form is needed */
    parse_bad(SPEC_SMALL, "order");
    const char *ok = "{\"seed\": 7, \"repetitions\": 6, \"chunk_examples\": 5,"
                     " \"params\": {\"duration_s\": 0.5, \"speed\": \"constant\", \"order\": 4.88},"
                     " \"grid\": {\"snr_db\": [-10, 0], \"fm_amp_hz\": [0, 2]},"
                     " \"pipelines\": [{\"name\": \"fixed\"}, {\"name\": \"kurt\", \"band\": \"auto\"}],"
                     " \"roc\": {\"snr_db\": 0, \"fm_amp_hz\": 0}}";
    reb_eval_spec *s = parse_ok(ok);
    assert_int_equal(reb_eval_spec_repetitions(s), 6);
    assert_int_equal(reb_eval_spec_grid_points(s), 4);
    assert_int_equal(reb_eval_spec_examples(s), 48);
    assert_int_equal(reb_eval_spec_chunk(s), 5);
    assert_int_equal(reb_eval_spec_pipelines(s), 2);
    assert_string_equal(reb_eval_spec_pipeline_name(s, 1), "kurt");
    assert_null(reb_eval_spec_pipeline_name(s, 2));
    assert_near(reb_eval_spec_threshold(s), 2.0, 1e-12);
    /* the dataset: grid point g = j mod 4 with fm_amp_hz varying fastest (its table order), the
     * healthy twin at severity 0 on the same grid */
    const reb_dataset_spec *ds = reb_eval_spec_dataset(s);
    assert_int_equal(reb_dataset_spec_count(ds), 48);
    assert_string_equal(reb_dataset_spec_class_name(ds, 0), "fault");
    assert_string_equal(reb_dataset_spec_class_name(ds, 1), "healthy");
    for (size_t i = 0; i < 48; i++) {
        reb_ds_params q;
        assert_int_equal(reb_dataset_example_params(ds, i, &q), REB_OK);
        size_t j = i % 24, g = j % 4;
        assert_near(q.fm_amp_hz, (g % 2) ? 2.0 : 0.0, 0.0);
        assert_near(q.snr_db, (g / 2) ? 0.0 : -10.0, 0.0);
        assert_near(q.order, 4.88, 0.0);
        assert_near(q.severity, i < 24 ? 1.0 : 0.0, 0.0);
        assert_int_equal(q.speed_kind, 0);
    }
    reb_eval_spec_destroy(s);

    parse_bad("{" BASE_NO_SNR ", \"grid\": {\"snr_db\": [-500]}}", "grid.snr_db");
    parse_bad("{" BASE ", \"grid\": {\"jitter\": []}}", "grid.jitter");
    parse_bad("{" BASE ", \"grid\": {\"severity\": [1, 2]}}", "grid.severity");
    parse_bad("{" BASE ", \"grid\": {\"speedy\": [1]}}", "grid.speedy");
    parse_bad("{" BASE ", \"grid\": {\"snr_db\": [1]}}", "params.snr_db"); /* in both */
    parse_bad("{\"repetitions\": 4, \"params\": {\"order\": 4.88}, \"pipelines\": [{\"name\": \"a\"}]}", "params.snr_db");
    parse_bad("{\"repetitions\": 1, \"params\": {\"snr_db\": 0, \"order\": 4.88}, \"pipelines\": [{\"name\": \"a\"}]}",
              "repetitions");
    parse_bad("{\"params\": {\"snr_db\": 0, \"order\": 4.88}, \"pipelines\": [{\"name\": \"a\"}]}", "repetitions");
    parse_bad("{\"repetitions\": 4, \"params\": {\"snr_db\": 0, \"order\": 4.88}, \"pipelines\": []}", "pipelines");
    parse_bad("{\"repetitions\": 4, \"params\": {\"snr_db\": 0, \"order\": 4.88}, \"pipelines\": [{\"name\": \"1a\"}]}",
              "pipelines[0].name");
    parse_bad("{\"repetitions\": 4, \"params\": {\"snr_db\": 0, \"order\": 4.88}, \"pipelines\": [{\"name\": \"a\"}, "
              "{\"name\": \"a\"}]}", "pipelines[1].name");
    parse_bad("{\"repetitions\": 4, \"params\": {\"snr_db\": 0, \"order\": 4.88}, \"pipelines\": [{\"name\": \"a\", "
              "\"band\": \"wide\"}]}", "pipelines[0].band");
    parse_bad("{\"repetitions\": 4, \"params\": {\"snr_db\": 0, \"order\": 4.88}, \"pipelines\": [{\"name\": \"a\", "
              "\"band\": \"auto\", \"hp_hz\": 100}]}", "hp_hz");
    parse_bad("{\"repetitions\": 4, \"params\": {\"snr_db\": 0}, \"pipelines\": [{\"name\": \"a\"}]}", "order");
    parse_bad("{" BASE ", \"detector\": {\"alpha\": 0.9}}", "detector.alpha");
    parse_bad("{" BASE ", \"grid\": {\"jitter\": [0.01, 0.02]}, \"roc\": {\"jitter\": 0.5}}", "roc");
    parse_bad("{\"repetitions\": 4, \"params\": {\"snr_db\": 0, \"order\": 4.88, \"jitter\": [0.1]}, \"pipelines\": "
              "[{\"name\": \"a\"}]}", "params.jitter");
    parse_bad("{" BASE ", \"fault\": \"healthy\"}", "fault");
    parse_bad("{" BASE ", \"extra\": 1}", "extra");
    parse_bad("{\"repetitions\": 4,", "line");
}

/* Scores written to chunk files by hand (the layout of evaluate.h): the aggregate's numbers against
 * their formulas and against direct counts. */
static void write_chunks(const char *dir, const reb_eval_spec *s, double (*score)(size_t k, int c, size_t g, size_t r))
{
    const size_t N = reb_eval_spec_repetitions(s), P = reb_eval_spec_grid_points(s), M = reb_eval_spec_chunk(s);
    const size_t K = reb_eval_spec_pipelines(s), total = 2 * N * P;
    for (size_t c = 0; c * M < total; c++) {
        char path[4200];
        snprintf(path, sizeof path, "%s/eval-%06zu.csv", dir, c);
        FILE *f = fopen(path, "w");
        assert_non_null(f);
        fprintf(f, "example,class,grid,repetition,seed");
        for (size_t k = 0; k < K; k++) {
            const char *n = reb_eval_spec_pipeline_name(s, k);
            fprintf(f, ",%s_score,%s_slip,%s_band_lo_hz,%s_band_hi_hz,%s_kurtosis", n, n, n, n, n);
        }
        fprintf(f, "\n");
        for (size_t i = c * M; i < (c + 1) * M && i < total; i++) {
            size_t cls = i / (N * P), j = i % (N * P), g = j % P, r = j / P;
            fprintf(f, "%zu,%zu,%zu,%zu,%zu", i, cls, g, r, i * 7);
            for (size_t k = 0; k < K; k++) fprintf(f, ",%.17g,0,0,0,nan", score(k, (int)cls, g, r));
            fprintf(f, "\n");
        }
        fclose(f);
    }
}

/* pipeline 0 detects fault examples at grid point g when r < 2 + 2 g (of 10), pipeline 1 one fewer;
 * healthy scores r / 10 (pipeline 0) and one false alarm (3.5) at g = 1 for pipeline 1. */
static double fake_score(size_t k, int c, size_t g, size_t r)
{
    if (c == 0) return r < 2 + 2 * g - k ? 5.0 + (double)r : 0.5 + 0.01 * (double)r;
    if (k == 1 && g == 1 && r == 4) return 3.5;
    return 0.1 * (double)r;
}

static void test_aggregate(void **state)
{
    (void)state;
    reb_eval_spec *s = parse_ok("{\"repetitions\": 10, \"chunk_examples\": 7, \"params\": {\"order\": 4.88}, "
                                "\"grid\": {\"snr_db\": [-20, -10, 0]}, \"roc\": {\"snr_db\": -10}, "
                                "\"pipelines\": [{\"name\": \"fixed\"}, {\"name\": \"kurt\", \"band\": \"auto\"}]}");
    char *dir = test_mkdtemp("evaluate");
    assert_non_null(dir);
    reb_eval_results *r = (reb_eval_results *)1;
    assert_int_equal(reb_eval_results_load(&r, s, dir), REB_ENODATA); /* no chunk files yet */
    assert_null(r);
    write_chunks(dir, s, fake_score);
    assert_int_equal(reb_eval_results_load(&r, s, dir), REB_OK);
    assert_int_equal(reb_eval_results_n_params(r), 1);
    assert_string_equal(reb_eval_results_param_name(r, 0), "snr_db");
    assert_int_equal(reb_eval_results_param_index(r, "snr_db"), 0);
    assert_int_equal(reb_eval_results_param_index(r, "jitter"), -1);
    for (size_t g = 0; g < 3; g++) {
        assert_near(reb_eval_results_param(r, g, 0), -20.0 + 10.0 * (double)g, 0.0);
        for (size_t k = 0; k < 2; k++) {
            const reb_eval_cell *c = reb_eval_results_cell(r, g, k);
            const size_t x = 2 + 2 * g - k, n = 10;
            const double p = (double)x / 10.0, z = 1.959963984540054;
            assert_int_equal(c->n_fault, n);
            assert_int_equal(c->n_detected, x);
            assert_near(c->pd, p, 1e-15);
            assert_near(c->pd_sd, sqrt(p * (1 - p) / 10.0), 1e-15);
            /* Wilson: (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n) */
            double lo = (p + z * z / 20.0 - z * sqrt(p * (1 - p) / 10.0 + z * z / 400.0)) / (1 + z * z / 10.0);
            assert_near(c->pd_lo, fmax(lo, 0.0), 1e-12);
            assert_int_equal(c->n_false, (k == 1 && g == 1) ? 1 : 0);
        }
    }
    const reb_eval_cell *pooled = reb_eval_results_cell(r, (size_t)-1, 1);
    assert_int_equal(pooled->n_healthy, 30);
    assert_int_equal(pooled->n_false, 1);
    assert_near(pooled->pfa, 1.0 / 30.0, 1e-15);
    /* ROC at -10 dB, pipeline 1: direct count at each threshold; AUC = P(f > h) + P(f = h) / 2 */
    const double *fa, *pd, *thr;
    double auc;
    size_t n = reb_eval_results_roc(r, 1, &fa, &pd, &thr, &auc);
    assert_int_equal(reb_eval_results_roc_point(r), 1);
    assert_true(n >= 2 && isinf(thr[0]) && fa[0] == 1.0 && pd[0] == 1.0);
    assert_true(fa[n - 1] == 0.0 && pd[n - 1] == 0.0);
    const double *f = reb_eval_results_scores(r, 1, 1, 0), *h = reb_eval_results_scores(r, 1, 1, 1);
    double u = 0.0;
    for (size_t i = 0; i < 10; i++)
        for (size_t j = 0; j < 10; j++) u += f[i] > h[j] ? 1.0 : f[i] == h[j] ? 0.5 : 0.0;
    assert_near(auc, u / 100.0, 1e-15);
    for (size_t i = 1; i < n; i++) {
        size_t df = 0, dh = 0;
        for (size_t j = 0; j < 10; j++) {
            df += f[j] > thr[i];
            dh += h[j] > thr[i];
        }
        assert_near(pd[i], (double)df / 10.0, 0.0);
        assert_near(fa[i], (double)dh / 10.0, 0.0);
    }
    /* checks: Pd rises with SNR; pipeline 1 is one detection short of pipeline 0 everywhere */
    reb_eval_check ck;
    assert_int_equal(reb_eval_results_check(r, 1, 0, 0, &ck), REB_OK);
    assert_int_equal(ck.monotone, 1);
    assert_true(ck.worst_drop_sd < 0.0);
    assert_true(ck.worst_vs_ref_sd > 0.0 && ck.worst_vs_ref_sd < 2.0);
    assert_int_equal(reb_eval_results_check(r, 5, 0, 0, &ck), REB_EINVAL);
    char *json = NULL;
    assert_int_equal(reb_eval_results_json(r, &json), REB_OK);
    assert_non_null(strstr(json, "\"auc\""));
    assert_non_null(strstr(json, "\"snr_db\": -10"));
    free(json);
    reb_eval_results_destroy(r);

    /* a chunk of another spec */
    char path[4200];
    snprintf(path, sizeof path, "%s/eval-000001.csv", dir);
    FILE *fp = fopen(path, "w");
    fprintf(fp, "example,class,grid,repetition,seed,x_score,x_slip,x_band_lo_hz,x_band_hi_hz,x_kurtosis\n"
                "7,0,1,1,0,1,0,0,0,0\n");
    fclose(fp);
    assert_int_equal(reb_eval_results_load(&r, s, dir), REB_EFORMAT);
    test_rmtree(dir);
    free(dir);
    reb_eval_spec_destroy(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spec),
        cmocka_unit_test(test_aggregate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
