/* Dataset: the parallel run of one shard on the engine's runner (runner_internal.h): worker threads
 * generate and compress examples, the calling thread writes the HDF5 chunk files.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "dataset/generate_internal.h"
#include "dataset/h5_internal.h"
#include "dataset/runner_internal.h"
#include "io/io_internal.h"
#include "rebsim/error.h"
#include "rebsim/io.h"

reb_dataset_run_config reb_dataset_run_config_default(const char *out_dir)
{
    reb_dataset_run_config c;
    memset(&c, 0, sizeof c);
    c.out_dir = out_dir;
    c.threads = 1;
    c.shard_index = 0;
    c.shard_count = 1;
    return c;
}

void reb_dataset_shard_range(const reb_dataset_spec *spec, size_t k, size_t n, size_t *c0, size_t *c1)
{
    size_t nc = reb_dataset_spec_n_chunks(spec);
    /* Contiguous ranges of whole chunks; the chunk files do not depend on the shard count. */
    *c0 = k * nc / n;
    *c1 = (k + 1) * nc / n;
}

/* A dataset item: the example and its compressed row. */
typedef struct {
    reb_ds_example ex;
    reb__ds_zrow z;
} ds_slot;

typedef struct {
    const reb_dataset_spec *spec;
    const char *dir;
    reb_ds_example *batch; /* [M] */
    reb__ds_zrow *zbatch;  /* [M] */
} ds_ctx;

static int ds_worker_init(void *ctx, void **state)
{
    return reb_ds_generator_create((reb_ds_generator **)state, ((ds_ctx *)ctx)->spec);
}

static void ds_worker_free(void *ctx, void *state)
{
    (void)ctx;
    reb_ds_generator_destroy(state);
}

static int ds_work(void *ctx, void *state, size_t i, void *slot)
{
    ds_slot *s = slot;
    int rc = reb_ds_generate(state, i, &s->ex);
    if (!rc && (rc = reb__ds_zrow_make(((ds_ctx *)ctx)->spec, &s->ex, &s->z))) reb_ds_example_free(&s->ex);
    return rc;
}

static int ds_write(void *ctx, size_t c, void *slots, size_t m)
{
    ds_ctx *x = ctx;
    ds_slot *s = slots;
    for (size_t k = 0; k < m; k++) {
        x->batch[k] = s[k].ex;
        x->zbatch[k] = s[k].z;
    }
    char name[64];
    reb__ds_chunk_name(name, sizeof name, c);
    return reb__ds_write_file(x->spec, x->dir, name, x->batch, x->zbatch, m, c);
}

static void ds_slot_free(void *ctx, void *slot)
{
    (void)ctx;
    ds_slot *s = slot;
    reb_ds_example_free(&s->ex);
    reb__ds_zrow_free(&s->z);
}

int reb_dataset_run(const reb_dataset_spec *spec, const reb_dataset_run_config *cfg, size_t *n_done_before)
{
    if (n_done_before) *n_done_before = 0;
    if (spec->is_rtf) return reb__error(REB_EINVAL, "a run-to-failure spec is run with reb_dataset_rtf_run");
    if (!cfg->out_dir || !cfg->out_dir[0]) return reb__error(REB_EINVAL, "output folder: empty name");
    if (cfg->threads < 1 || cfg->threads > 4096) return reb__error(REB_EINVAL, "threads: must be 1..4096");
    if (cfg->shard_count < 1 || cfg->shard_index >= cfg->shard_count)
        return reb__error(REB_EINVAL, "shard %zu of %zu: must be 1..N", cfg->shard_index + 1, cfg->shard_count);
    int rc = reb__ds_precheck(spec); /* a spec that cannot run writes nothing */
    if (rc) return rc;
    size_t c0, c1;
    reb_dataset_shard_range(spec, cfg->shard_index, cfg->shard_count, &c0, &c1);
    size_t M = spec->chunk, n = spec->count;
    /* Every bookkeeping array before the folder is touched: a count or chunk size too large for
     * memory fails here with nothing written. */
    const size_t window = M + 2 * cfg->threads;
    if (!reb__ds_fits(c1 - c0, sizeof(size_t)) || !reb__ds_fits(window, sizeof(ds_slot) + 1))
        return reb__error(REB_ENOMEM, "out of memory for %zu chunk(s) of %zu example(s) in flight", c1 - c0, window);
    size_t *todo = reb__malloc_array(c1 > c0 ? c1 - c0 : 1, sizeof(size_t));
    ds_ctx x = {spec, cfg->out_dir, reb__calloc_array(M, sizeof(reb_ds_example)),
                reb__calloc_array(M, sizeof(reb__ds_zrow))};
    if (!todo || !x.batch || !x.zbatch)
        rc = reb__error(REB_ENOMEM, "out of memory for %zu chunk(s) of %zu example(s) in flight", c1 - c0, window);
    int lock_fd = -1; /* the folder's lock for the run (reb__dir_identity) */
    size_t n_todo = 0, before = 0;
    if (!rc)
        rc = reb__chunk_dir_open(cfg->out_dir, spec->canonical, "data", ".h5", c0, c1, n, M, cfg->resume, todo, &n_todo,
                                 &before, &lock_fd);
    if (n_done_before) *n_done_before = before;
    if (!rc) {
        reb__runner r;
        memset(&r, 0, sizeof r);
        r.n_items = n;
        r.chunk = M;
        r.todo = todo;
        r.n_todo = n_todo;
        r.threads = cfg->threads;
        r.slot_size = sizeof(ds_slot);
        r.ctx = &x;
        r.worker_init = ds_worker_init;
        r.worker_free = ds_worker_free;
        r.work = ds_work;
        r.write = ds_write;
        r.slot_free = ds_slot_free;
        r.progress = cfg->progress;
        r.progress_user = cfg->progress_user;
        r.cancel = cfg->cancel;
        r.cancel_user = cfg->cancel_user;
        rc = reb__runner_run(&r);
    }
    free(todo);
    free(x.batch);
    free(x.zbatch);
    reb__dir_unlock(lock_fd);
    return rc;
}
