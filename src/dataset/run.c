/* Dataset: the parallel run of one shard (worker threads generate, the calling thread writes).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <dirent.h>
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "dataset/generate_internal.h"
#include "dataset/h5_internal.h"
#include "rebsim/error.h"
#include "io/io_internal.h"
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

/* Create OUT (one level), lock it for the run, and make sure it holds this spec. The lock is shared
 * (the shards of one dataset write into OUT together; an output set's exclusive lock excludes them)
 * and taken exclusive first when no other run holds it, to remove temporaries of dead runs.
 * spec.json is created with link(2), which never replaces: of two runs with different specs
 * started together, exactly one writes it and the other finds a different spec and is refused. */
static int prepare_dir(const reb_dataset_spec *spec, const char *dir, int *lock_fd)
{
    struct stat st;
    *lock_fd = -1;
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return reb__error(REB_EIO, "cannot create folder '%s': %s", dir, strerror(errno));
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) return reb__error(REB_EIO, "'%s' is not a folder", dir);
    int rc = reb__ds_lock(dir, 0, lock_fd);
    if (rc) return rc;
    char path[4096];
    snprintf(path, sizeof path, "%s/spec.json", dir);
    if (access(path, F_OK) != 0) {
        size_t n = strlen(spec->canonical);
        char *text = malloc(n + 2);
        if (!text) return reb__error(REB_ENOMEM, "out of memory");
        memcpy(text, spec->canonical, n);
        text[n] = '\n';
        int created = 0;
        rc = reb__file_write_new(path, text, n + 1, &created);
        free(text);
        if (rc || created) return rc;
    }
    char *old;
    rc = reb__ds_read_file(path, "dataset file", &old);
    if (rc != REB_OK) return rc;
    size_t n = strlen(old);
    while (n && (old[n - 1] == '\n')) old[--n] = '\0';
    int same = strcmp(old, spec->canonical) == 0;
    free(old);
    if (!same) return reb__error(REB_EINVAL, "'%s' holds a dataset of a different spec (spec.json differs)", dir);
    return REB_OK;
}

/* Chunk number of "data-NNNNNN.h5" (tmp = 0) or ".data-NNNNNN.h5.tmp-..." (tmp = 1); -1 otherwise. */
static long chunk_of(const char *name, int *tmp)
{
    *tmp = name[0] == '.';
    const char *p = name + (*tmp ? 1 : 0);
    if (strncmp(p, "data-", 5) != 0) return -1;
    char *end;
    long c = strtol(p + 5, &end, 10);
    if (end == p + 5 || strncmp(end, ".h5", 3) != 0) return -1;
    if (*tmp ? strncmp(end + 3, ".tmp-", 5) != 0 : end[3] != '\0') return -1;
    return c;
}

/* Remove temporaries of a killed run in [c0, c1); count finished chunk files there. */
static int scan_dir(const char *dir, size_t c0, size_t c1, int remove_tmp, size_t *n_finished)
{
    *n_finished = 0;
    DIR *d = opendir(dir);
    if (!d) return reb__error(REB_EIO, "cannot list '%s': %s", dir, strerror(errno));
    struct dirent *e;
    char path[4096];
    while ((e = readdir(d))) {
        int tmp;
        long c = chunk_of(e->d_name, &tmp);
        if (c < 0 || (size_t)c < c0 || (size_t)c >= c1) continue;
        if (!tmp) {
            (*n_finished)++;
        } else if (remove_tmp) {
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            unlink(path);
        }
    }
    closedir(d);
    return REB_OK;
}

typedef struct {
    const reb_dataset_spec *spec;
    const size_t *todo_chunk; /* chunks to make, in order; position p is example
                                 todo_chunk[p / M] * M + p % M (only the dataset's last chunk can
                                 be short, and it comes last) */
    size_t chunk;             /* M */
    size_t n_todo;
    size_t window;            /* slots; workers stay < written + window */
    reb_ds_example *slot;
    reb__ds_zrow *zslot;      /* the examples' compressed rows (see h5_internal.h) */
    unsigned char *ready;
    size_t next;              /* next position to generate */
    size_t written;           /* positions handed to the writer */
    int stop;
    int err;
    char msg[512];
    pthread_mutex_t mu;
    pthread_cond_t work, done;
} pipeline;

typedef struct {
    pipeline *pl;
    reb_ds_generator *gen;
} worker_arg;

static void set_error(pipeline *pl, int rc)
{
    if (!pl->err) {
        pl->err = rc;
        snprintf(pl->msg, sizeof pl->msg, "%s", reb_last_error());
    }
    pl->stop = 1;
    pthread_cond_broadcast(&pl->work);
    pthread_cond_broadcast(&pl->done);
}

static void *worker(void *argp)
{
    worker_arg *a = argp;
    pipeline *pl = a->pl;
    for (;;) {
        pthread_mutex_lock(&pl->mu);
        while (!pl->stop && pl->next < pl->n_todo && pl->next >= pl->written + pl->window)
            pthread_cond_wait(&pl->work, &pl->mu);
        if (pl->stop || pl->next >= pl->n_todo) {
            pthread_mutex_unlock(&pl->mu);
            return NULL;
        }
        size_t p = pl->next++;
        pthread_mutex_unlock(&pl->mu);
        reb_ds_example ex;
        size_t i = pl->todo_chunk[p / pl->chunk] * pl->chunk + p % pl->chunk;
        reb__ds_zrow z;
        int rc = reb_ds_generate(a->gen, i, &ex);
        if (!rc && (rc = reb__ds_zrow_make(pl->spec, &ex, &z))) reb_ds_example_free(&ex);
        pthread_mutex_lock(&pl->mu);
        if (rc) {
            set_error(pl, rc);
        } else {
            pl->slot[p % pl->window] = ex;
            pl->zslot[p % pl->window] = z;
            pl->ready[p % pl->window] = 1;
            pthread_cond_signal(&pl->done);
        }
        pthread_mutex_unlock(&pl->mu);
    }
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
    size_t c0, c1, finished;
    reb_dataset_shard_range(spec, cfg->shard_index, cfg->shard_count, &c0, &c1);
    size_t M = spec->chunk, n = spec->count;
    /* Every bookkeeping array before the folder is touched: a count or chunk size too large for
     * memory fails here with nothing written. */
    const size_t window = M + 2 * cfg->threads; /* the next chunk fills while the writer holds this one */
    if (!reb__ds_fits(c1 - c0, sizeof(size_t)) || !reb__ds_fits(window, sizeof(reb_ds_example) + sizeof(reb__ds_zrow) + 1))
        return reb__error(REB_ENOMEM, "out of memory for %zu chunk(s) of %zu example(s) in flight", c1 - c0, window);
    size_t *todo_chunk = reb__malloc_array(c1 > c0 ? c1 - c0 : 1, sizeof(size_t));
    reb_ds_example *slot = reb__calloc_array(window, sizeof *slot);
    reb__ds_zrow *zslot = reb__calloc_array(window, sizeof *zslot);
    unsigned char *ready = reb__calloc_array(window, 1);
    reb_ds_example *batch = reb__calloc_array(M, sizeof *batch);
    reb__ds_zrow *zbatch = reb__calloc_array(M, sizeof *zbatch);
    if (!todo_chunk || !slot || !zslot || !ready || !batch || !zbatch)
        rc = reb__error(REB_ENOMEM, "out of memory for %zu chunk(s) of %zu example(s) in flight", c1 - c0, window);
    int lock_fd = -1;
    if (!rc) rc = prepare_dir(spec, cfg->out_dir, &lock_fd);
    if (!rc) rc = scan_dir(cfg->out_dir, c0, c1, cfg->resume, &finished);
    if (!rc && finished && !cfg->resume)
        rc = reb__error(REB_EINVAL, "'%s' already holds %zu chunk file(s) of this shard: run again with resume",
                        cfg->out_dir, finished);
    if (rc) {
        reb__dir_unlock(lock_fd);
        free(todo_chunk);
        free(slot);
        free(zslot);
        free(ready);
        free(batch);
        free(zbatch);
        return rc;
    }

    size_t n_chunks = 0, n_todo = 0, before = 0;
    char path[4096], name[64];
    for (size_t c = c0; c < c1; c++) {
        size_t a = c * M, b = a + M < n ? a + M : n;
        reb__ds_chunk_name(name, sizeof name, c);
        snprintf(path, sizeof path, "%s/%s", cfg->out_dir, name);
        if (access(path, F_OK) == 0) { /* a chunk file exists only once complete (renamed) */
            before += b - a;
            continue;
        }
        todo_chunk[n_chunks++] = c;
        n_todo += b - a;
    }
    if (n_done_before) *n_done_before = before;

    pipeline pl;
    memset(&pl, 0, sizeof pl);
    pl.spec = spec;
    pl.todo_chunk = todo_chunk;
    pl.chunk = M;
    pl.n_todo = n_todo;
    pl.window = window;
    pl.slot = slot;
    pl.zslot = zslot;
    pl.ready = ready;
    pthread_t *tid = reb__calloc_array(cfg->threads, sizeof *tid);
    worker_arg *args = reb__calloc_array(cfg->threads, sizeof *args);
    size_t started = 0;
    rc = (!tid || !args) ? REB_ENOMEM : REB_OK;
    pthread_mutex_init(&pl.mu, NULL);
    pthread_cond_init(&pl.work, NULL);
    pthread_cond_init(&pl.done, NULL);
    for (size_t t = 0; !rc && t < cfg->threads && t < (n_todo ? n_todo : 1); t++) {
        args[t].pl = &pl;
        if ((rc = reb_ds_generator_create(&args[t].gen, spec))) break;
        if (pthread_create(&tid[t], NULL, worker, &args[t]) != 0) {
            rc = reb__error(REB_EINTERNAL, "cannot start worker thread %zu", t);
            break;
        }
        started++;
    }
    if (rc) {
        pthread_mutex_lock(&pl.mu);
        set_error(&pl, rc);
        pthread_mutex_unlock(&pl.mu);
    }

    /* The writer: chunks in order, each written as soon as all its examples are generated. */
    size_t pos = 0, done = 0;
    for (size_t t = 0; !rc && t < n_chunks; t++) {
        size_t c = todo_chunk[t];
        size_t a = c * M, b = a + M < n ? a + M : n, m = b - a;
        pthread_mutex_lock(&pl.mu);
        for (size_t k = 0; k < m; k++) {
            while (!pl.stop && !pl.ready[(pos + k) % pl.window]) {
                /* a bounded wait, so that a cancel request is seen while long examples generate */
                if (cfg->cancel && cfg->cancel(cfg->cancel_user)) {
                    set_error(&pl, reb__error(REB_ECANCELED, "cancelled after %zu of %zu example(s) of this run "
                                              "(finished chunk files are kept: continue with resume)",
                                              done, n_todo));
                    break;
                }
                struct timespec until;
                clock_gettime(CLOCK_REALTIME, &until);
                until.tv_nsec += 200000000L;
                if (until.tv_nsec >= 1000000000L) until.tv_sec++, until.tv_nsec -= 1000000000L;
                pthread_cond_timedwait(&pl.done, &pl.mu, &until);
            }
            if (pl.stop) break;
        }
        if (pl.stop) {
            pthread_mutex_unlock(&pl.mu);
            break;
        }
        for (size_t k = 0; k < m; k++) {
            batch[k] = pl.slot[(pos + k) % pl.window];
            zbatch[k] = pl.zslot[(pos + k) % pl.window];
            pl.ready[(pos + k) % pl.window] = 0;
        }
        pos += m;
        pl.written = pos;
        pthread_cond_broadcast(&pl.work);
        pthread_mutex_unlock(&pl.mu);
        reb__ds_chunk_name(name, sizeof name, c);
        int wrc = cfg->cancel && cfg->cancel(cfg->cancel_user)
                      ? reb__error(REB_ECANCELED, "cancelled after %zu of %zu example(s) of this run (finished "
                                   "chunk files are kept: continue with resume)", done, n_todo)
                      : reb__ds_write_file(spec, cfg->out_dir, name, batch, zbatch, m, c);
        for (size_t k = 0; k < m; k++) {
            reb_ds_example_free(&batch[k]);
            reb__ds_zrow_free(&zbatch[k]);
        }
        if (wrc) {
            pthread_mutex_lock(&pl.mu);
            set_error(&pl, wrc);
            pthread_mutex_unlock(&pl.mu);
            break;
        }
        done += m;
        if (cfg->progress) cfg->progress(cfg->progress_user, done, n_todo);
    }
    pthread_mutex_lock(&pl.mu);
    pl.stop = 1;
    pthread_cond_broadcast(&pl.work);
    pthread_mutex_unlock(&pl.mu);
    for (size_t t = 0; t < started; t++) pthread_join(tid[t], NULL);
    for (size_t t = 0; args && t < cfg->threads; t++) reb_ds_generator_destroy(args[t].gen);
    for (size_t k = 0; pl.slot && pl.zslot && pl.ready && k < pl.window; k++)
        if (pl.ready[k]) {
            reb_ds_example_free(&pl.slot[k]);
            reb__ds_zrow_free(&pl.zslot[k]);
        }
    if (!rc && pl.err) rc = reb__error(pl.err, "%s", pl.msg);
    pthread_cond_destroy(&pl.work);
    pthread_cond_destroy(&pl.done);
    pthread_mutex_destroy(&pl.mu);
    free(pl.slot);
    free(pl.zslot);
    free(pl.ready);
    free(batch);
    free(zbatch);
    free(tid);
    free(args);
    free(todo_chunk);
    reb__dir_unlock(lock_fd);
    return rc;
}
