/* Private: the dataset engine's parallel, resumable runner of chunked work. Not installed.
 *
 * Items 0 .. n_items - 1 are grouped in chunks of `chunk` items (chunk c holds [c M, min((c+1) M,
 * n_items))). For each chunk of the todo list, worker threads compute its items into slots
 * (work: one item into one slot of slot_size bytes, independent of the thread and of the other
 * items, so the results do not depend on the thread count) and the calling thread hands each chunk,
 * in todo order, to write() as soon as all its items are done; a chunk is written by one call, so
 * a writer that publishes one file per chunk atomically makes a killed run resumable: the chunks
 * whose files exist are left out of the todo list of the next run (reb__chunk_dir_*).
 * Users: rebsim dataset (examples -> HDF5 chunk files, run.c) and rebsim evaluate (examples ->
 * detection statistics, evaluate/).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_DATASET_RUNNER_INTERNAL_H
#define REB_DATASET_RUNNER_INTERNAL_H

#include <stddef.h>

typedef struct {
    size_t n_items;          /* all items (the last chunk may be short) */
    size_t chunk;            /* items per chunk, >= 1 */
    const size_t *todo;      /* chunks to make, in the order they are written */
    size_t n_todo;
    size_t threads;          /* worker threads, >= 1 */
    size_t slot_size;        /* bytes per item result */
    void *ctx;
    /* A worker's own state (generator, scratch), made and freed on the calling thread. */
    int (*worker_init)(void *ctx, void **state);
    void (*worker_free)(void *ctx, void *state);
    /* Item i into slot; on failure the slot holds nothing to free. Called from worker threads. */
    int (*work)(void *ctx, void *state, size_t item, void *slot);
    /* Chunk c's m slots in item order; called from the calling thread. The slots are freed after
     * the call (slot_free, may be NULL). */
    int (*write)(void *ctx, size_t chunk, void *slots, size_t m);
    void (*slot_free)(void *ctx, void *slot);
    /* After each chunk: items done of this run's total (may be NULL). */
    void (*progress)(void *user, size_t done, size_t total);
    void *progress_user;
    /* Polled by the calling thread at least every 0.2 s while it waits and before each write;
     * nonzero stops the run with REB_ECANCELED (finished chunks kept). May be NULL. */
    int (*cancel)(void *user);
    void *cancel_user;
} reb__runner;

/* Run it. Returns REB_OK, the first error of a worker or of write (its message kept), REB_ENOMEM,
 * REB_EINTERNAL (a thread could not be started), REB_ECANCELED (cancel). */
int reb__runner_run(const reb__runner *r);

/* Chunk files "<prefix>-NNNNNN<ext>" in dir (written as ".<prefix>-NNNNNN<ext>.tmp-..." and
 * renamed): the number of finished files among chunks [c0, c1), removing the temporaries of those
 * chunks when remove_tmp. Returns REB_OK or REB_EIO (the folder cannot be listed). */
int reb__chunk_dir_scan(const char *dir, const char *prefix, const char *ext, size_t c0, size_t c1,
                        int remove_tmp, size_t *n_finished);

/* The chunks of [c0, c1) whose files "<prefix>-NNNNNN<ext>" are not in dir yet, in order, into
 * todo (room for c1 - c0); *n_done = the items of those that are. n_items, chunk: as the runner's.
 * Returns REB_OK. */
int reb__chunk_dir_todo(const char *dir, const char *prefix, const char *ext, size_t c0, size_t c1,
                        size_t n_items, size_t chunk, size_t *todo, size_t *n_todo, size_t *n_done);

/* dir (created if missing, one level) is locked for a run (shared: reb__ds_lock, which also removes
 * the temporaries of dead runs) and holds a file `name` with exactly `text` (+ a newline), or no
 * such file yet (then it is created atomically with link(2), so that of two runs started together
 * one writes it). *lock_fd holds the lock until reb__dir_unlock (-1 on failure). REB_EINVAL when it
 * holds another text (what names it in the message: "spec.json"), REB_EIO (also: in use by another
 * rebsim run), REB_ENOMEM. */
int reb__dir_identity(const char *dir, const char *name, const char *text, int *lock_fd);

/* The start of a chunked run into dir, shared by the dataset and the evaluation: the folder locked
 * and identified by spec.json holding canonical (reb__dir_identity), the finished chunk files of
 * [c0, c1) counted (their temporaries removed when resume), a folder that already holds some
 * refused unless resume, and the chunks left to do (reb__chunk_dir_todo; todo has room for
 * c1 - c0). *lock_fd as reb__dir_identity's (the caller unlocks it, also after a failure). Returns
 * REB_OK or their codes (REB_EINVAL: chunk files there and no resume). */
int reb__chunk_dir_open(const char *dir, const char *canonical, const char *prefix, const char *ext, size_t c0,
                        size_t c1, size_t n_items, size_t chunk, int resume, size_t *todo, size_t *n_todo,
                        size_t *n_done, int *lock_fd);

#endif
