/* Parallel loops for the analysis (pipeline, envelope, order tracking) on POSIX threads: those of
 * a worker pool bound to the calling thread (reb__pool below: a pipeline run binds its own), else
 * threads started per call. Private, not installed.
 *
 * Determinism: the work of item i may depend only on i and the shared inputs, never on the worker
 * that runs it or on the order in which items finish; then the result is the same at any thread
 * count. A failure is reported for the lowest failing item: items are handed out in increasing
 * order and no item above a failed one is started, so every lower item has run.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_PARALLEL_H
#define REB_PARALLEL_H

#include <stddef.h>

/* Threads to use for a request: requested >= 1 as given (at most 256), 0 = the online cores. */
unsigned reb__threads_resolve(unsigned requested);

/* Run fn(ctx, item, worker) for item = 0 .. n_items - 1 on up to `threads` threads (the calling
 * thread is worker 0; worker < threads). fn returns REB_OK or a negative code with the thread's
 * message set. Returns REB_OK, the code of the lowest failing item (its message is copied to the
 * calling thread), or REB_EINTERNAL when no thread could be started (then everything runs on the
 * calling thread instead, so this happens only through fn).
 * Scheduling: worker w first takes the items of its own contiguous share, w n / T .. (w + 1) n / T
 * - 1 for T threads, in increasing order, then takes the last remaining items of the others'
 * shares. A block of a record that one loop's item w works on is then, in the next loop over the
 * same blocks, mostly worked on by the same worker again, whose core still caches it (measured at
 * a 60 s record: 15 % less CPU than items handed out in one shared increasing order). */
int reb__par_for(unsigned threads, size_t n_items, int (*fn)(void *ctx, size_t item, unsigned worker),
                 void *ctx);

/* A pool of worker threads started once and parked between loops, so that the many short loops
 * of a run neither start threads nor lose the cores' caches to new ones. reb__pool_bind makes
 * reb__par_for calls on the calling thread use it (workers 1 .. `workers` are its threads); a loop
 * started while the pool runs another one (a loop inside an item) starts its own threads as
 * without a pool. The binding is thread-local: bind for the duration of a run, then restore the
 * previous binding that reb__pool_bind returned. In a child forked after the pool was made (the
 * pipeline object copied, e.g. by Python's multiprocessing), the pool has no threads: loops start
 * their own there, and destroying it only frees it. */
typedef struct reb__pool reb__pool;
/* REB_OK, REB_ENOMEM or REB_EINTERNAL (no thread could be started). workers >= 1. */
int reb__pool_create(reb__pool **out, unsigned workers);
/* Stops and joins the threads; the pool must not be running a loop. Accepts NULL. */
void reb__pool_destroy(reb__pool *p);
/* Binds p (NULL = none) to the calling thread; returns the previous binding. */
reb__pool *reb__pool_bind(reb__pool *p);

/* Run a(ctx_a) and b(ctx_b) at the same time on two threads (threads >= 2), else a then b on the
 * calling thread. b may wait for progress of a (reb__progress below), never the other way round, so
 * that the sequential order is always valid. Returns the code of a if it failed, else that of b. */
int reb__par_two(unsigned threads, int (*a)(void *), void *ctx_a, int (*b)(void *), void *ctx_b);

/* A monotone counter one thread advances and another waits on (e.g. samples done by a filter
 * stage that the next stage consumes). The producer calls reb__progress_abort when it fails, so
 * that the consumer stops waiting. */
typedef struct reb__progress reb__progress;
int reb__progress_create(reb__progress **out);             /* REB_OK or REB_ENOMEM/REB_EINTERNAL */
void reb__progress_reset(reb__progress *p);                /* value 0, not aborted */
void reb__progress_set(reb__progress *p, size_t value);    /* value never decreases */
void reb__progress_abort(reb__progress *p);
/* Wait until the value is >= at_least; returns the value, or REB__PROGRESS_ABORTED. */
size_t reb__progress_wait(reb__progress *p, size_t at_least);
void reb__progress_destroy(reb__progress *p);              /* accepts NULL */
#define REB__PROGRESS_ABORTED ((size_t)-1)

#endif
