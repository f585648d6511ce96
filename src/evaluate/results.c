/* Evaluation: the aggregate of the chunk files - Pd and Pfa with their Monte-Carlo errors, ROC
 * curves and their area, the checks, the JSON summary (include/rebsim/evaluate.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "evaluate/evaluate_internal.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/kurtogram.h"

#define Z95 1.959963984540054

struct reb_eval_results {
    const reb_eval_spec *s;
    size_t P, N, K;
    double *scores;        /* [K][2][P][N] */
    double *param;         /* [P][n_grid] */
    reb_eval_cell *cells;  /* [(P + 1) K]: grid points, then pooled */
    double *roc_pfa, *roc_pd, *roc_thr; /* [K][2N + 1] */
    size_t *roc_n;         /* [K] */
    double *auc;           /* [K] */
};

static double *score_at(const reb_eval_results *r, size_t k, int c, size_t g)
{
    return r->scores + ((k * 2 + (size_t)c) * r->P + g) * r->N;
}

void reb_eval_share(size_t x, size_t n, double *p, double *sd, double *lo, double *hi)
{
    const double nn = (double)n, ph = nn > 0 ? (double)x / nn : NAN, z2 = Z95 * Z95;
    *p = ph;
    *sd = nn > 0 ? sqrt(ph * (1.0 - ph) / nn) : NAN;
    const double den = 1.0 + z2 / nn, centre = (ph + z2 / (2.0 * nn)) / den;
    const double half = Z95 / den * sqrt(ph * (1.0 - ph) / nn + z2 / (4.0 * nn * nn));
    *lo = fmax(0.0, centre - half);
    *hi = fmin(1.0, centre + half);
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median_of(const double *x, size_t n, double *tmp)
{
    memcpy(tmp, x, n * sizeof *x);
    qsort(tmp, n, sizeof *tmp, cmp_d);
    return (n % 2) ? tmp[n / 2] : 0.5 * (tmp[n / 2 - 1] + tmp[n / 2]);
}

/* The cell of scores f[nf] (faulty) and h[nh] (healthy) at threshold thr. */
static void cell_of(const double *f, size_t nf, const double *h, size_t nh, double thr, double *tmp, reb_eval_cell *c)
{
    memset(c, 0, sizeof *c);
    c->n_fault = nf;
    c->n_healthy = nh;
    for (size_t i = 0; i < nf; i++) c->n_detected += f[i] > thr;
    for (size_t i = 0; i < nh; i++) c->n_false += h[i] > thr;
    reb_eval_share(c->n_detected, nf, &c->pd, &c->pd_sd, &c->pd_lo, &c->pd_hi);
    reb_eval_share(c->n_false, nh, &c->pfa, &c->pfa_sd, &c->pfa_lo, &c->pfa_hi);
    c->score_fault_median = median_of(f, nf, tmp);
    c->score_healthy_median = median_of(h, nh, tmp);
}

/* ROC of f[n], h[n]: thresholds at -inf and at every distinct score; AUC = P(f > h) + P(f = h) / 2. */
static void roc_of(const double *f, const double *h, size_t n, double *tmp, double *pfa, double *pd, double *thr,
                   size_t *n_pts, double *auc)
{
    memcpy(tmp, f, n * sizeof *f);
    memcpy(tmp + n, h, n * sizeof *h);
    qsort(tmp, 2 * n, sizeof *tmp, cmp_d);
    size_t m = 0;
    thr[m] = -INFINITY;
    pfa[m] = pd[m] = 1.0;
    m++;
    for (size_t i = 0; i < 2 * n; i++) {
        if (i > 0 && tmp[i] == tmp[i - 1]) continue;
        size_t df = 0, dh = 0;
        for (size_t j = 0; j < n; j++) {
            df += f[j] > tmp[i];
            dh += h[j] > tmp[i];
        }
        thr[m] = tmp[i];
        pd[m] = (double)df / (double)n;
        pfa[m] = (double)dh / (double)n;
        m++;
    }
    *n_pts = m;
    double u = 0.0;
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) u += f[i] > h[j] ? 1.0 : (f[i] == h[j] ? 0.5 : 0.0);
    *auc = u / ((double)n * (double)n);
}

/* One chunk file: its rows into the score table. */
static int read_chunk(reb_eval_results *r, const char *dir, size_t c)
{
    const reb_eval_spec *s = r->s;
    char name[64], path[4200];
    reb__eval_chunk_name(name, sizeof name, c);
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (access(path, F_OK) != 0) return reb__error(REB_ENODATA, "'%s' is missing: the run is not complete (run again with resume)", path);
    reb_table t;
    int rc = reb_table_read(&t, path);
    if (rc) return rc;
    const size_t M = s->chunk, total = 2 * r->N * r->P, a = c * M, b = a + M < total ? a + M : total;
    const size_t cols = 5 + 5 * r->K;
    if (!t.names || t.n_cols != cols || t.n_rows != b - a) {
        reb_table_free(&t);
        return reb__error(REB_EFORMAT, "'%s': %zu rows of %zu columns, expected %zu of %zu (another spec?)", path,
                          t.n_rows, t.n_cols, b - a, cols);
    }
    for (size_t k = 0; k < r->K && !rc; k++) {
        char want[64];
        snprintf(want, sizeof want, "%s_score", s->pipes[k].name);
        if (strcmp(t.names[5 + 5 * k], want) != 0)
            rc = reb__error(REB_EFORMAT, "'%s': column %zu is '%s', expected '%s'", path, 5 + 5 * k,
                            t.names[5 + 5 * k], want);
    }
    for (size_t i = 0; i < t.n_rows && !rc; i++) {
        const double *row = t.data + i * cols;
        const size_t ex = a + i, np = r->N * r->P, cls = ex / np, j = ex % np, g = j % r->P, rep = j / r->P;
        if (row[0] != (double)ex || row[1] != (double)cls || row[2] != (double)g || row[3] != (double)rep) {
            rc = reb__error(REB_EFORMAT, "'%s' line %zu: example %g class %g grid %g repetition %g, expected %zu %zu %zu %zu",
                            path, t.line[i], row[0], row[1], row[2], row[3], ex, cls, g, rep);
            break;
        }
        for (size_t k = 0; k < r->K; k++) score_at(r, k, (int)cls, g)[rep] = row[5 + 5 * k];
    }
    reb_table_free(&t);
    return rc;
}

int reb_eval_results_load(reb_eval_results **out, const reb_eval_spec *s, const char *out_dir)
{
    *out = NULL;
    reb_eval_results *r = calloc(1, sizeof *r);
    if (!r) return reb__error(REB_ENOMEM, "out of memory");
    r->s = s;
    r->P = s->grid_points;
    r->N = s->reps;
    r->K = s->n_pipes;
    const size_t P = r->P, N = r->N, K = r->K, G = s->n_grid ? s->n_grid : 1;
    int rc = REB_ENOMEM;
    r->scores = reb__calloc_array(K * 2 * P, N * sizeof(double));
    r->param = reb__calloc_array(P, G * sizeof(double));
    r->cells = reb__calloc_array((P + 1) * K, sizeof *r->cells);
    r->roc_pfa = reb__calloc_array(K, (2 * N + 1) * sizeof(double));
    r->roc_pd = reb__calloc_array(K, (2 * N + 1) * sizeof(double));
    r->roc_thr = reb__calloc_array(K, (2 * N + 1) * sizeof(double));
    r->roc_n = reb__calloc_array(K, sizeof *r->roc_n);
    r->auc = reb__calloc_array(K, sizeof *r->auc);
    double *tmp = reb__malloc_array(2 * P * N, sizeof(double));
    if (!r->scores || !r->param || !r->cells || !r->roc_pfa || !r->roc_pd || !r->roc_thr || !r->roc_n || !r->auc || !tmp)
        goto fail;
    rc = REB_OK;
    for (size_t g = 0; g < P && !rc; g++) {
        reb_ds_params q;
        rc = reb_dataset_example_params(s->ds, g, &q);
        for (size_t k = 0; k < s->n_grid; k++) r->param[g * G + k] = reb__eval_param_value(&q, s->grid_param[k]);
    }
    const size_t n_chunks = (2 * N * P + s->chunk - 1) / s->chunk;
    for (size_t c = 0; c < n_chunks && !rc; c++) rc = read_chunk(r, out_dir, c);
    if (rc) goto fail;
    double *pf = reb__malloc_array(P * N, sizeof(double)), *ph = reb__malloc_array(P * N, sizeof(double));
    if (!pf || !ph) {
        free(pf);
        free(ph);
        rc = REB_ENOMEM;
        goto fail;
    }
    for (size_t k = 0; k < K; k++) {
        for (size_t g = 0; g < P; g++) {
            cell_of(score_at(r, k, 0, g), N, score_at(r, k, 1, g), N, s->threshold, tmp, &r->cells[g * K + k]);
            memcpy(pf + g * N, score_at(r, k, 0, g), N * sizeof(double));
            memcpy(ph + g * N, score_at(r, k, 1, g), N * sizeof(double));
        }
        cell_of(pf, P * N, ph, P * N, s->threshold, tmp, &r->cells[P * K + k]);
        roc_of(score_at(r, k, 0, s->roc_point), score_at(r, k, 1, s->roc_point), N, tmp, r->roc_pfa + k * (2 * N + 1),
               r->roc_pd + k * (2 * N + 1), r->roc_thr + k * (2 * N + 1), &r->roc_n[k], &r->auc[k]);
    }
    free(pf);
    free(ph);
    free(tmp);
    *out = r;
    return REB_OK;
fail:
    free(tmp);
    reb_eval_results_destroy(r);
    return rc;
}

void reb_eval_results_destroy(reb_eval_results *r)
{
    if (!r) return;
    free(r->scores);
    free(r->param);
    free(r->cells);
    free(r->roc_pfa);
    free(r->roc_pd);
    free(r->roc_thr);
    free(r->roc_n);
    free(r->auc);
    free(r);
}

size_t reb_eval_results_n_params(const reb_eval_results *r) { return r->s->n_grid; }
const char *reb_eval_results_param_name(const reb_eval_results *r, size_t k)
{
    return k < r->s->n_grid ? reb__ds_param_name(r->s->grid_param[k]) : NULL;
}
double reb_eval_results_param(const reb_eval_results *r, size_t g, size_t k)
{
    return (g < r->P && k < r->s->n_grid) ? r->param[g * r->s->n_grid + k] : NAN;
}
int reb_eval_results_param_index(const reb_eval_results *r, const char *name)
{
    for (size_t k = 0; k < r->s->n_grid; k++)
        if (strcmp(reb__ds_param_name(r->s->grid_param[k]), name) == 0) return (int)k;
    return -1;
}
const reb_eval_cell *reb_eval_results_cell(const reb_eval_results *r, size_t g, size_t k)
{
    if (k >= r->K) return NULL;
    if (g == (size_t)-1) return &r->cells[r->P * r->K + k];
    return g < r->P ? &r->cells[g * r->K + k] : NULL;
}
const double *reb_eval_results_scores(const reb_eval_results *r, size_t g, size_t k, int c)
{
    return (g < r->P && k < r->K && (c == 0 || c == 1)) ? score_at(r, k, c, g) : NULL;
}
size_t reb_eval_results_roc(const reb_eval_results *r, size_t k, const double **pfa, const double **pd,
                            const double **thr, double *auc)
{
    if (k >= r->K) return 0;
    const size_t off = k * (2 * r->N + 1);
    if (pfa) *pfa = r->roc_pfa + off;
    if (pd) *pd = r->roc_pd + off;
    if (thr) *thr = r->roc_thr + off;
    if (auc) *auc = r->auc[k];
    return r->roc_n[k];
}
size_t reb_eval_results_roc_point(const reb_eval_results *r) { return r->s->roc_point; }
int reb_eval_results_axis(const reb_eval_results *r)
{
    int k = reb_eval_results_param_index(r, "snr_db");
    if (k >= 0) return k;
    return r->s->n_grid ? 0 : -1;
}

/* Grid points g and g2 differ only in parameter `axis`. */
static int same_but(const reb_eval_results *r, size_t g, size_t g2, size_t axis)
{
    const size_t G = r->s->n_grid;
    for (size_t k = 0; k < G; k++)
        if (k != axis && r->param[g * G + k] != r->param[g2 * G + k]) return 0;
    return 1;
}

/* The two-proportion z statistic of a - b, both of N trials (evaluate.h). */
static double z_diff(double a, double b, size_t N)
{
    const double p = 0.5 * (a + b), v = p * (1.0 - p) * 2.0 / (double)N;
    return v > 0.0 ? (a - b) / sqrt(v) : 0.0;
}

int reb_eval_results_check(const reb_eval_results *r, size_t k, size_t axis, size_t ref, reb_eval_check *c)
{
    if (k >= r->K || (ref != (size_t)-1 && ref >= r->K) || (r->s->n_grid && axis >= r->s->n_grid))
        return reb__error(REB_EINVAL, "evaluate check: pipeline %zu, axis %zu or reference %zu out of range", k, axis, ref);
    const size_t G = r->s->n_grid;
    c->monotone = 1;
    c->worst_drop_sd = -INFINITY;
    c->worst_vs_ref_sd = ref == (size_t)-1 || ref == k ? NAN : -INFINITY;
    for (size_t g = 0; g < r->P; g++) {
        const reb_eval_cell *a = &r->cells[g * r->K + k];
        if (!isnan(c->worst_vs_ref_sd))
            c->worst_vs_ref_sd = fmax(c->worst_vs_ref_sd, z_diff(r->cells[g * r->K + ref].pd, a->pd, r->N));
        if (!G) continue;
        /* the next larger value of the axis with the other parameters held */
        size_t next = r->P;
        for (size_t g2 = 0; g2 < r->P; g2++)
            if (g2 != g && same_but(r, g, g2, axis) && r->param[g2 * G + axis] > r->param[g * G + axis] &&
                (next == r->P || r->param[g2 * G + axis] < r->param[next * G + axis]))
                next = g2;
        if (next == r->P) continue;
        const double drop = z_diff(a->pd, r->cells[next * r->K + k].pd, r->N);
        c->worst_drop_sd = fmax(c->worst_drop_sd, drop);
        if (drop > 2.0) c->monotone = 0;
    }
    return REB_OK;
}

static json_t *num(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static json_t *cell_json(const reb_eval_cell *c)
{
    return json_pack("{s:I,s:I,s:o,s:o,s:o,s:o,s:I,s:I,s:o,s:o,s:o,s:o,s:o,s:o}", "n_fault", (json_int_t)c->n_fault,
                     "detected", (json_int_t)c->n_detected, "pd", num(c->pd), "pd_sd", num(c->pd_sd), "pd_lo",
                     num(c->pd_lo), "pd_hi", num(c->pd_hi), "n_healthy", (json_int_t)c->n_healthy, "false_alarms",
                     (json_int_t)c->n_false, "pfa", num(c->pfa), "pfa_sd", num(c->pfa_sd), "pfa_lo", num(c->pfa_lo),
                     "pfa_hi", num(c->pfa_hi), "score_fault_median", num(c->score_fault_median),
                     "score_healthy_median", num(c->score_healthy_median));
}

int reb_eval_results_json(const reb_eval_results *r, char **out)
{
    *out = NULL;
    const reb_eval_spec *s = r->s;
    /* every container is attached to root as soon as it is made: root alone is freed on failure */
    json_t *root = json_object(), *names = json_array(), *pipes = json_array(), *grid = json_array();
    if (!root || !names || !pipes || !grid || json_object_set_new(root, "spec", json_loads(s->canonical, 0, NULL))) {
        json_decref(names);
        json_decref(pipes);
        json_decref(grid);
        goto oom;
    }
    json_object_set_new(root, "grid_parameters", names);
    json_object_set_new(root, "pipelines", pipes);
    json_object_set_new(root, "grid", grid);
    json_object_set_new(root, "threshold", num(s->threshold));
    json_object_set_new(root, "alpha", num(s->alpha));
    json_object_set_new(root, "repetitions", json_integer((json_int_t)r->N));
    json_object_set_new(root, "grid_points", json_integer((json_int_t)r->P));
    json_object_set_new(root, "checks_definition",
                        json_string("along the axis (snr_db, else the first grid parameter), the others held: monotone = "
                                    "Pd never falls by more than z = 2 from one value to the next; not_worse = Pd(reference) "
                                    "- Pd never exceeds z = 2; z = the two-proportion statistic with the pooled rate"));
    json_object_set_new(root, "statistic",
                        json_string("score of the fault's comb (diagnose.h): -log10 of its false-alarm probability; "
                                    "detected when score > threshold = -log10(alpha)"));
    for (size_t k = 0; k < s->n_grid; k++) json_array_append_new(names, json_string(reb_eval_results_param_name(r, k)));
    for (size_t k = 0; k < r->K; k++) {
        const reb__eval_pipeline *p = &s->pipes[k];
        json_t *pj = json_pack("{s:s,s:s,s:s,s:o,s:o,s:o,s:b,s:b,s:o}", "name", p->name, "band", p->band_auto ? "auto" : "fixed",
                               "criterion", !p->band_auto ? "" : p->criterion == REB_KURTOGRAM_KURTOSIS ? "kurtosis" : "envelope",
                               "hp_hz", num(p->band_auto ? NAN : p->hp_hz), "bp_hi_hz", num(p->band_auto ? NAN : p->bp_hi_hz),
                               "lp_hz", num(p->lp_hz), "prewhiten", p->prewhiten, "order_tracking", p->order_tracking,
                               "pooled", cell_json(&r->cells[r->P * r->K + k]));
        const double *fa, *da, *ta;
        double auc;
        size_t n = reb_eval_results_roc(r, k, &fa, &da, &ta, &auc);
        json_t *roc = json_pack("{s:I,s:o,s:[],s:[],s:[]}", "grid", (json_int_t)s->roc_point, "auc", num(auc), "pfa",
                                "pd", "threshold");
        if (!pj || !roc) {
            json_decref(pj);
            json_decref(roc);
            goto oom;
        }
        for (size_t i = 0; i < n; i++) {
            json_array_append_new(json_object_get(roc, "pfa"), num(fa[i]));
            json_array_append_new(json_object_get(roc, "pd"), num(da[i]));
            json_array_append_new(json_object_get(roc, "threshold"), num(ta[i]));
        }
        json_object_set_new(pj, "roc", roc);
        const int ref = s->pipes[k].ref, axis = reb_eval_results_axis(r);
        json_object_set_new(pj, "reference", ref >= 0 ? json_string(s->pipes[ref].name) : json_null());
        reb_eval_check ck;
        if (axis >= 0 && reb_eval_results_check(r, k, (size_t)axis, ref >= 0 ? (size_t)ref : (size_t)-1, &ck) == REB_OK) {
            json_t *cj = json_pack("{s:s,s:b,s:o,s:o,s:o}", "axis", reb_eval_results_param_name(r, (size_t)axis),
                                   "monotone", ck.monotone, "worst_drop_z", num(ck.worst_drop_sd), "worst_vs_reference_z",
                                   num(ck.worst_vs_ref_sd), "not_worse",
                                   isnan(ck.worst_vs_ref_sd) ? json_null() : json_boolean(ck.worst_vs_ref_sd <= 2.0));
            if (!cj) goto oom;
            json_object_set_new(pj, "checks", cj);
        }
        json_array_append_new(pipes, pj);
    }
    for (size_t g = 0; g < r->P; g++) {
        json_t *gj = json_object(), *vals = json_object(), *cells = json_object();
        if (!gj || !vals || !cells) {
            json_decref(gj);
            json_decref(vals);
            json_decref(cells);
            goto oom;
        }
        json_object_set_new(gj, "grid", json_integer((json_int_t)g));
        for (size_t k = 0; k < s->n_grid; k++)
            json_object_set_new(vals, reb_eval_results_param_name(r, k), num(r->param[g * s->n_grid + k]));
        json_object_set_new(gj, "parameters", vals);
        for (size_t k = 0; k < r->K; k++) json_object_set_new(cells, s->pipes[k].name, cell_json(&r->cells[g * r->K + k]));
        json_object_set_new(gj, "pipelines", cells);
        json_array_append_new(grid, gj);
    }
    char *text = json_dumps(root, JSON_INDENT(2) | JSON_REAL_PRECISION(12));
    json_decref(root);
    if (!text) return reb__error(REB_ENOMEM, "out of memory");
    size_t len = strlen(text);
    char *t2 = realloc(text, len + 2);
    if (!t2) {
        free(text);
        return reb__error(REB_ENOMEM, "out of memory");
    }
    t2[len] = '\n';
    t2[len + 1] = '\0';
    *out = t2;
    return REB_OK;
oom:
    json_decref(root);
    return reb__error(REB_ENOMEM, "out of memory");
}
