/* The dataset engine's runner: worker threads compute the items of chunks into slots, the calling
 * thread writes whole chunks in order (runner_internal.h); chunk-folder bookkeeping for resuming.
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
#include "dataset/h5_internal.h"
#include "dataset/runner_internal.h"
#include "io/io_internal.h"
#include "rebsim/error.h"
#include "rebsim/io.h"

/* The lock is shared (the shards of one dataset write into OUT together; an output set's exclusive
 * lock excludes them) and taken exclusive first when no other run holds it, to remove temporaries of
 * dead runs (reb__ds_lock). The file is created with link(2), which never replaces: of two runs with
 * different specs started together, exactly one writes it and the other finds a different text and
 * is refused. */
int reb__dir_identity(const char *dir, const char *name, const char *text, int *lock_fd)
{
    struct stat st;
    *lock_fd = -1;
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return reb__error(REB_EIO, "cannot create folder '%s': %s", dir, strerror(errno));
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) return reb__error(REB_EIO, "'%s' is not a folder", dir);
    int rc = reb__ds_lock(dir, 0, lock_fd);
    if (rc) return rc;
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (access(path, F_OK) != 0) {
        size_t n = strlen(text);
        char *t = malloc(n + 2);
        if (!t) rc = reb__error(REB_ENOMEM, "out of memory");
        int created = 0;
        if (!rc) {
            memcpy(t, text, n);
            t[n] = '\n';
            rc = reb__file_write_new(path, t, n + 1, &created);
        }
        free(t);
        if (rc || created) goto out;
    }
    char *old;
    if ((rc = reb__ds_read_file(path, "dataset file", &old)) != REB_OK) goto out;
    size_t n = strlen(old);
    while (n && (old[n - 1] == '\n')) old[--n] = '\0';
    int same = strcmp(old, text) == 0;
    free(old);
    if (!same) rc = reb__error(REB_EINVAL, "'%s' holds the output of a different spec (%s differs)", dir, name);
out:
    if (rc) {
        reb__dir_unlock(*lock_fd);
        *lock_fd = -1;
    }
    return rc;
}

/* Chunk number of "<prefix>-NNNNNN<ext>" (tmp = 0) or ".<prefix>-NNNNNN<ext>.tmp-..." (tmp = 1);
 * -1 otherwise. */
static long chunk_of(const char *name, const char *prefix, const char *ext, int *tmp)
{
    *tmp = name[0] == '.';
    const char *p = name + (*tmp ? 1 : 0);
    const size_t lp = strlen(prefix), le = strlen(ext);
    if (strncmp(p, prefix, lp) != 0 || p[lp] != '-') return -1;
    p += lp + 1;
    char *end;
    long c = strtol(p, &end, 10);
    if (end == p || c < 0 || strncmp(end, ext, le) != 0) return -1;
    if (*tmp ? strncmp(end + le, ".tmp-", 5) != 0 : end[le] != '\0') return -1;
    return c;
}

int reb__chunk_dir_scan(const char *dir, const char *prefix, const char *ext, size_t c0, size_t c1,
                        int remove_tmp, size_t *n_finished)
{
    *n_finished = 0;
    DIR *d = opendir(dir);
    if (!d) return reb__error(REB_EIO, "cannot list '%s': %s", dir, strerror(errno));
    struct dirent *e;
    char path[4096];
    while ((e = readdir(d))) {
        int tmp;
        long c = chunk_of(e->d_name, prefix, ext, &tmp);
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

int reb__chunk_dir_todo(const char *dir, const char *prefix, const char *ext, size_t c0, size_t c1,
                        size_t n_items, size_t chunk, size_t *todo, size_t *n_todo, size_t *n_done)
{
    char path[4200];
    *n_todo = 0;
    *n_done = 0;
    for (size_t c = c0; c < c1; c++) {
        const size_t a = c * chunk, b = a + chunk < n_items ? a + chunk : n_items;
        snprintf(path, sizeof path, "%s/%s-%06zu%s", dir, prefix, c, ext);
        if (access(path, F_OK) == 0) { /* a chunk file exists only once complete (renamed) */
            *n_done += b - a;
            continue;
        }
        todo[(*n_todo)++] = c;
    }
    return REB_OK;
}

int reb__chunk_dir_open(const char *dir, const char *canonical, const char *prefix, const char *ext, size_t c0,
                        size_t c1, size_t n_items, size_t chunk, int resume, size_t *todo, size_t *n_todo,
                        size_t *n_done, int *lock_fd)
{
    size_t finished = 0;
    *n_todo = *n_done = 0;
    int rc = reb__dir_identity(dir, "spec.json", canonical, lock_fd);
    if (!rc) rc = reb__chunk_dir_scan(dir, prefix, ext, c0, c1, resume, &finished);
    if (!rc && finished && !resume)
        rc = reb__error(REB_EINVAL, "'%s' already holds %zu chunk file(s) of this run: run again with resume", dir,
                        finished);
    if (!rc) rc = reb__chunk_dir_todo(dir, prefix, ext, c0, c1, n_items, chunk, todo, n_todo, n_done);
    return rc;
}

typedef struct {
    const reb__runner *r;
    size_t window;            /* slots; workers stay < written + window */
    unsigned char *slot;      /* window x slot_size */
    unsigned char *ready;
    size_t next;              /* next position to compute (position p = item of todo[p / M], p % M) */
    size_t n_pos;             /* positions in all */
    size_t written;           /* positions handed to the writer */
    int stop;
    int err;
    char msg[512];
    pthread_mutex_t mu;
    pthread_cond_t work, done;
} shared;

typedef struct {
    shared *sh;
    void *state;
} worker_arg;

static void *slot_at(shared *sh, size_t pos) { return sh->slot + (pos % sh->window) * sh->r->slot_size; }

static void set_error(shared *sh, int rc)
{
    if (!sh->err) {
        sh->err = rc;
        snprintf(sh->msg, sizeof sh->msg, "%s", reb_last_error());
    }
    sh->stop = 1;
    pthread_cond_broadcast(&sh->work);
    pthread_cond_broadcast(&sh->done);
}

static void *worker(void *argp)
{
    worker_arg *a = argp;
    shared *sh = a->sh;
    const reb__runner *r = sh->r;
    for (;;) {
        pthread_mutex_lock(&sh->mu);
        while (!sh->stop && sh->next < sh->n_pos && sh->next >= sh->written + sh->window)
            pthread_cond_wait(&sh->work, &sh->mu);
        if (sh->stop || sh->next >= sh->n_pos) {
            pthread_mutex_unlock(&sh->mu);
            return NULL;
        }
        size_t p = sh->next++;
        pthread_mutex_unlock(&sh->mu);
        /* Only this thread touches the slot of p until it is marked ready. */
        size_t item = r->todo[p / r->chunk] * r->chunk + p % r->chunk;
        int rc = r->work(r->ctx, a->state, item, slot_at(sh, p));
        pthread_mutex_lock(&sh->mu);
        if (rc) {
            set_error(sh, rc);
        } else {
            sh->ready[p % sh->window] = 1;
            pthread_cond_signal(&sh->done);
        }
        pthread_mutex_unlock(&sh->mu);
    }
}

static int cancelled(size_t done, size_t total)
{
    return reb__error(REB_ECANCELED, "cancelled after %zu of %zu example(s) of this run (finished chunk files are "
                                     "kept: continue with resume)", done, total);
}

int reb__runner_run(const reb__runner *r)
{
    const size_t M = r->chunk, n = r->n_items;
    /* Positions: the todo chunks' items back to back (only the last chunk of all can be short). */
    size_t n_pos = 0;
    for (size_t t = 0; t < r->n_todo; t++) {
        size_t a = r->todo[t] * M, b = a + M < n ? a + M : n;
        n_pos += b - a;
    }
    shared sh;
    memset(&sh, 0, sizeof sh);
    sh.r = r;
    sh.window = M + 2 * r->threads; /* the next chunk fills while the writer holds this one */
    sh.n_pos = n_pos;
    sh.slot = reb__calloc_array(sh.window, r->slot_size);
    sh.ready = reb__calloc_array(sh.window, 1);
    unsigned char *batch = reb__calloc_array(M, r->slot_size);
    pthread_t *tid = reb__calloc_array(r->threads, sizeof *tid);
    worker_arg *args = reb__calloc_array(r->threads, sizeof *args);
    if (!sh.slot || !sh.ready || !batch || !tid || !args) {
        free(sh.slot);
        free(sh.ready);
        free(batch);
        free(tid);
        free(args);
        return reb__error(REB_ENOMEM, "out of memory for %zu item(s) in flight", sh.window);
    }
    pthread_mutex_init(&sh.mu, NULL);
    pthread_cond_init(&sh.work, NULL);
    pthread_cond_init(&sh.done, NULL);
    size_t started = 0, inited = 0;
    int rc = REB_OK;
    for (size_t t = 0; t < r->threads && t < (n_pos ? n_pos : 1); t++) {
        args[t].sh = &sh;
        if (r->worker_init && (rc = r->worker_init(r->ctx, &args[t].state))) break;
        inited++;
        if (pthread_create(&tid[t], NULL, worker, &args[t]) != 0) {
            rc = reb__error(REB_EINTERNAL, "cannot start worker thread %zu", t);
            break;
        }
        started++;
    }
    if (rc) {
        pthread_mutex_lock(&sh.mu);
        set_error(&sh, rc);
        pthread_mutex_unlock(&sh.mu);
    }

    /* The writer: chunks in todo order, each as soon as all its items are computed. */
    size_t pos = 0, done = 0;
    for (size_t t = 0; !rc && t < r->n_todo; t++) {
        const size_t c = r->todo[t], a = c * M, b = a + M < n ? a + M : n, m = b - a;
        pthread_mutex_lock(&sh.mu);
        for (size_t k = 0; k < m; k++) {
            while (!sh.stop && !sh.ready[(pos + k) % sh.window]) {
                /* a bounded wait, so that a cancel request is seen while long items compute */
                if (r->cancel && r->cancel(r->cancel_user)) {
                    set_error(&sh, cancelled(done, n_pos));
                    break;
                }
                struct timespec until;
                clock_gettime(CLOCK_REALTIME, &until);
                until.tv_nsec += 200000000L;
                if (until.tv_nsec >= 1000000000L) until.tv_sec++, until.tv_nsec -= 1000000000L;
                pthread_cond_timedwait(&sh.done, &sh.mu, &until);
            }
            if (sh.stop) break;
        }
        if (sh.stop) {
            pthread_mutex_unlock(&sh.mu);
            break;
        }
        for (size_t k = 0; k < m; k++) {
            memcpy(batch + k * r->slot_size, slot_at(&sh, pos + k), r->slot_size);
            sh.ready[(pos + k) % sh.window] = 0;
        }
        pos += m;
        sh.written = pos;
        pthread_cond_broadcast(&sh.work);
        pthread_mutex_unlock(&sh.mu);
        int wrc = r->cancel && r->cancel(r->cancel_user) ? cancelled(done, n_pos) : r->write(r->ctx, c, batch, m);
        if (r->slot_free)
            for (size_t k = 0; k < m; k++) r->slot_free(r->ctx, batch + k * r->slot_size);
        if (wrc) {
            pthread_mutex_lock(&sh.mu);
            set_error(&sh, wrc);
            pthread_mutex_unlock(&sh.mu);
            break;
        }
        done += m;
        if (r->progress) r->progress(r->progress_user, done, n_pos);
    }
    pthread_mutex_lock(&sh.mu);
    sh.stop = 1;
    pthread_cond_broadcast(&sh.work);
    pthread_mutex_unlock(&sh.mu);
    for (size_t t = 0; t < started; t++) pthread_join(tid[t], NULL);
    for (size_t t = 0; t < inited; t++)
        if (r->worker_free) r->worker_free(r->ctx, args[t].state);
    if (r->slot_free)
        for (size_t k = 0; k < sh.window; k++)
            if (sh.ready[k]) r->slot_free(r->ctx, sh.slot + k * r->slot_size);
    if (!rc && sh.err) rc = reb__error(sh.err, "%s", sh.msg);
    pthread_cond_destroy(&sh.work);
    pthread_cond_destroy(&sh.done);
    pthread_mutex_destroy(&sh.mu);
    free(sh.slot);
    free(sh.ready);
    free(batch);
    free(tid);
    free(args);
    return rc;
}
