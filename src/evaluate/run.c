/* Evaluation: the run on the dataset engine's runner - workers generate an example and analyse it
 * with every pipeline, the calling thread writes whole chunk files of statistics (evaluate.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "dataset/generate_internal.h"
#include "dataset/runner_internal.h"
#include "evaluate/evaluate_internal.h"
#include "io/io_internal.h"
#include "rebsim/error.h"
#include "rebsim/io.h"

reb_eval_run_config reb_eval_run_config_default(const char *out_dir)
{
    reb_eval_run_config c;
    memset(&c, 0, sizeof c);
    c.out_dir = out_dir;
    c.threads = 1;
    return c;
}

/* A slot: one example's statistics. */
typedef struct {
    uint64_t seed;
    reb__eval_stat st[REB_EVAL_MAX_PIPELINES];
} eval_slot;

typedef struct {
    const reb_eval_spec *s;
    const char *dir;
} eval_ctx;

static int eval_worker_init(void *ctx, void **state)
{
    return reb__eval_worker_create((reb__eval_worker **)state, ((eval_ctx *)ctx)->s);
}

static void eval_worker_free(void *ctx, void *state)
{
    (void)ctx;
    reb__eval_worker_destroy(state);
}

static int eval_work(void *ctx, void *state, size_t i, void *slot)
{
    eval_slot *e = slot;
    return reb__eval_example(state, ((eval_ctx *)ctx)->s, i, &e->seed, e->st);
}

/* One chunk file: a header, one row per example (values by reb_format_double), published
 * atomically. */
static int eval_write(void *ctx, size_t c, void *slots, size_t m)
{
    const eval_ctx *x = ctx;
    const reb_eval_spec *s = x->s;
    const eval_slot *e = slots;
    const size_t np = s->reps * s->grid_points, first = c * s->chunk;
    size_t cap = 256 + s->n_pipes * 200 + m * (64 + s->n_pipes * 5 * (REB_FORMAT_DOUBLE_MAX + 1));
    char *text = malloc(cap);
    if (!text) return reb__error(REB_ENOMEM, "out of memory (chunk %zu)", c);
    size_t len = (size_t)snprintf(text, cap, "example,class,grid,repetition,seed");
    for (size_t k = 0; k < s->n_pipes; k++) {
        const char *nm = s->pipes[k].name;
        len += (size_t)snprintf(text + len, cap - len, ",%s_score,%s_slip,%s_band_lo_hz,%s_band_hi_hz,%s_kurtosis", nm,
                                nm, nm, nm, nm);
    }
    text[len++] = '\n';
    for (size_t r = 0; r < m; r++) {
        const size_t ex = first + r, j = ex % np;
        len += (size_t)snprintf(text + len, cap - len, "%zu,%zu,%zu,%zu,%llu", ex, ex / np, j % s->grid_points,
                                j / s->grid_points, (unsigned long long)e[r].seed);
        for (size_t k = 0; k < s->n_pipes; k++) {
            const reb__eval_stat *st = &e[r].st[k];
            const double v[5] = {st->score, st->slip, st->band_lo_hz, st->band_hi_hz, st->kurtosis};
            for (int q = 0; q < 5; q++) {
                text[len++] = ',';
                len += reb_format_double(v[q], text + len);
            }
        }
        text[len++] = '\n';
    }
    char name[64], path[4200];
    reb__eval_chunk_name(name, sizeof name, c);
    snprintf(path, sizeof path, "%s/%s", x->dir, name);
    int rc = reb_file_write_atomic(path, text, len);
    free(text);
    return rc;
}

int reb_eval_run(const reb_eval_spec *s, const reb_eval_run_config *cfg, size_t *n_done_before)
{
    if (n_done_before) *n_done_before = 0;
    if (!cfg->out_dir || !cfg->out_dir[0]) return reb__error(REB_EINVAL, "output folder: empty name");
    if (cfg->threads < 1 || cfg->threads > 4096) return reb__error(REB_EINVAL, "threads: must be 1..4096");
    const size_t total = reb_eval_spec_examples(s), M = s->chunk, n_chunks = (total + M - 1) / M;
    /* A spec that cannot run writes nothing: the first example of each class, generated and
     * analysed by every pipeline, on this thread. */
    int rc = reb__ds_precheck(s->ds);
    reb__eval_worker *w = NULL;
    if (!rc) rc = reb__eval_worker_create(&w, s);
    for (int cls = 0; !rc && cls < 2; cls++) {
        uint64_t seed;
        reb__eval_stat st[REB_EVAL_MAX_PIPELINES];
        rc = reb__eval_example(w, s, (size_t)cls * (total / 2), &seed, st);
    }
    reb__eval_worker_destroy(w);
    if (rc) return rc;
    size_t *todo = reb__malloc_array(n_chunks ? n_chunks : 1, sizeof *todo);
    if (!todo) return REB_ENOMEM;
    size_t n_todo = 0, before = 0;
    int lock_fd = -1; /* the folder's lock for the run (reb__dir_identity) */
    rc = reb__chunk_dir_open(cfg->out_dir, s->canonical, "eval", ".csv", 0, n_chunks, total, M, cfg->resume, todo,
                             &n_todo, &before, &lock_fd);
    if (n_done_before) *n_done_before = before;
    if (!rc) {
        eval_ctx x = {s, cfg->out_dir};
        reb__runner r;
        memset(&r, 0, sizeof r);
        r.n_items = total;
        r.chunk = M;
        r.todo = todo;
        r.n_todo = n_todo;
        r.threads = cfg->threads;
        r.slot_size = sizeof(eval_slot);
        r.ctx = &x;
        r.worker_init = eval_worker_init;
        r.worker_free = eval_worker_free;
        r.work = eval_work;
        r.write = eval_write;
        r.progress = cfg->progress;
        r.progress_user = cfg->progress_user;
        r.cancel = cfg->cancel;
        r.cancel_user = cfg->cancel_user;
        rc = reb__runner_run(&r);
    }
    free(todo);
    reb__dir_unlock(lock_fd);
    return rc;
}
