/* Parallel loops over POSIX threads (src/core/parallel.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "core/parallel.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error_internal.h"
#include "rebsim/error.h"

#define REB__MAX_THREADS 256u
#define REB__MSG 512

unsigned reb__threads_resolve(unsigned requested)
{
    if (requested == 0) {
        long c = sysconf(_SC_NPROCESSORS_ONLN);
        requested = c > 0 ? (unsigned)(c < (long)REB__MAX_THREADS ? c : (long)REB__MAX_THREADS) : 1u;
    }
    return requested < REB__MAX_THREADS ? requested : REB__MAX_THREADS;
}

/* One loop: each worker's share [lo, hi) of the items, the failure state. Guarded by *mu (the
 * loop's own mutex, or the pool's). */
typedef struct {
    int (*fn)(void *, size_t, unsigned);
    void *ctx;
    unsigned threads;
    size_t lo[REB__MAX_THREADS], hi[REB__MAX_THREADS];
    atomic_size_t inflight; /* items taken and not finished (changed under the mutex; the pool's
                               caller watches it without the mutex before it sleeps) */
    size_t fail_item;
    int fail_rc;
    char msg[REB__MSG];
} reb__loop;

static void reb__loop_init(reb__loop *L, unsigned threads, size_t n, int (*fn)(void *, size_t, unsigned), void *ctx)
{
    L->fn = fn;
    L->ctx = ctx;
    L->threads = threads;
    for (unsigned w = 0; w < threads; w++) {
        L->lo[w] = n * w / threads;
        L->hi[w] = n * (w + 1) / threads;
    }
    atomic_init(&L->inflight, 0);
    L->fail_item = 0;
    L->fail_rc = REB_OK;
    L->msg[0] = '\0';
}

/* The next item for worker w (locked): its own share's first, else the last item of the share with
 * the most left. 0 when none is left. */
static int reb__loop_take(reb__loop *L, unsigned w, size_t *item)
{
    if (w >= L->threads) return 0;
    if (L->lo[w] < L->hi[w]) {
        *item = L->lo[w]++;
        return 1;
    }
    unsigned best = w;
    size_t most = 0;
    for (unsigned v = 0; v < L->threads; v++)
        if (L->hi[v] - L->lo[v] > most) {
            most = L->hi[v] - L->lo[v];
            best = v;
        }
    if (!most) return 0;
    *item = --L->hi[best];
    return 1;
}

/* Item i failed with rc (locked): the lowest failure is kept, and no item above it is started. */
static void reb__loop_fail(reb__loop *L, size_t i, int rc)
{
    if (L->fail_rc != REB_OK && i > L->fail_item) return;
    L->fail_rc = rc;
    L->fail_item = i;
    strncpy(L->msg, reb_last_error(), sizeof L->msg - 1);
    L->msg[sizeof L->msg - 1] = '\0';
    for (unsigned v = 0; v < L->threads; v++) {
        if (L->hi[v] > i) L->hi[v] = i;
        if (L->lo[v] > L->hi[v]) L->lo[v] = L->hi[v];
    }
}

/* Worker w runs the loop's items until none is left (entered and left with *mu locked). Returns
 * with inflight counting none of its items. */
static void reb__loop_work(reb__loop *L, pthread_mutex_t *mu, unsigned w)
{
    size_t i;
    while (reb__loop_take(L, w, &i)) {
        L->inflight++;
        pthread_mutex_unlock(mu);
        int rc = L->fn(L->ctx, i, w);
        pthread_mutex_lock(mu);
        L->inflight--;
        if (rc != REB_OK) reb__loop_fail(L, i, rc);
    }
}

static int reb__loop_result(const reb__loop *L)
{
    return L->fail_rc != REB_OK ? reb__error(L->fail_rc, "%s", L->msg) : REB_OK;
}

/* ---- the pool ---- */

struct reb__pool {
    pthread_mutex_t mu;
    pthread_cond_t go;   /* a loop was posted, or quit */
    pthread_cond_t done; /* the last item in flight finished */
    reb__loop loop;      /* the current loop (threads = 0 between loops) */
    int running, quit;
    atomic_ulong posted; /* loops posted (changed under mu; read without it by spinning workers) */
    atomic_int stop;     /* quit, readable without mu */
    unsigned workers;    /* threads started */
    pid_t owner;         /* the process that started them: a forked child has none of them */
    pthread_t th[REB__MAX_THREADS];
};

typedef struct {
    reb__pool *P;
    unsigned worker;
} reb__pool_arg;

static _Thread_local reb__pool *reb__bound;

/* How long a worker that ran out of items watches for the next loop before it sleeps on the
 * condition variable. A run's loops come in quick succession (some 90 in a 60 s analysis, with
 * short serial steps between them): a parked thread costs a futex wake-up and, on a VM, the
 * idle virtual CPU's wake-up at every loop. About 0.1 ms (iterations of a pause). */
#define REB__POOL_SPIN 4000

static inline void reb__cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __asm__ __volatile__("pause");
#endif
}

static void *reb__pool_main(void *arg)
{
    reb__pool_arg a = *(reb__pool_arg *)arg;
    free(arg);
    reb__pool *P = a.P;
    pthread_mutex_lock(&P->mu);
    for (;;) {
        reb__loop_work(&P->loop, &P->mu, a.worker);
        if (P->loop.inflight == 0) pthread_cond_signal(&P->done);
        if (P->quit) break;
        const unsigned long seen = atomic_load_explicit(&P->posted, memory_order_relaxed);
        pthread_mutex_unlock(&P->mu);
        for (int i = 0; i < REB__POOL_SPIN && atomic_load_explicit(&P->posted, memory_order_relaxed) == seen &&
                        !atomic_load_explicit(&P->stop, memory_order_relaxed); i++)
            reb__cpu_relax();
        pthread_mutex_lock(&P->mu);
        if (atomic_load_explicit(&P->posted, memory_order_relaxed) == seen && !P->quit)
            pthread_cond_wait(&P->go, &P->mu);
    }
    pthread_mutex_unlock(&P->mu);
    return NULL;
}

void reb__pool_destroy(reb__pool *P)
{
    if (!P) return;
    if (P->owner != getpid()) { /* a copy in a forked child: no thread to stop or join */
        free(P);
        return;
    }
    pthread_mutex_lock(&P->mu);
    P->quit = 1;
    atomic_store(&P->stop, 1);
    pthread_cond_broadcast(&P->go);
    pthread_mutex_unlock(&P->mu);
    for (unsigned k = 1; k <= P->workers; k++) pthread_join(P->th[k], NULL);
    pthread_cond_destroy(&P->done);
    pthread_cond_destroy(&P->go);
    pthread_mutex_destroy(&P->mu);
    free(P);
}

int reb__pool_create(reb__pool **out, unsigned workers)
{
    *out = NULL;
    if (workers >= REB__MAX_THREADS) workers = REB__MAX_THREADS - 1;
    reb__pool *P = calloc(1, sizeof *P);
    if (!P) return reb__error(REB_ENOMEM, "out of memory (worker pool)");
    atomic_init(&P->posted, 0);
    atomic_init(&P->stop, 0);
    P->owner = getpid();
    atomic_init(&P->loop.inflight, 0);
    if (pthread_mutex_init(&P->mu, NULL) != 0) {
        free(P);
        return reb__error(REB_EINTERNAL, "cannot create a mutex");
    }
    int go = pthread_cond_init(&P->go, NULL) == 0, done = go && pthread_cond_init(&P->done, NULL) == 0;
    if (!done) {
        if (go) pthread_cond_destroy(&P->go);
        pthread_mutex_destroy(&P->mu);
        free(P);
        return reb__error(REB_EINTERNAL, "cannot create a condition variable");
    }
    for (unsigned k = 1; k <= workers; k++) {
        reb__pool_arg *a = malloc(sizeof *a);
        if (!a) break;
        a->P = P;
        a->worker = k;
        if (pthread_create(&P->th[k], NULL, reb__pool_main, a) != 0) {
            free(a);
            break; /* fewer workers: the same results */
        }
        P->workers = k;
    }
    if (!P->workers) {
        reb__pool_destroy(P);
        return reb__error(REB_EINTERNAL, "cannot start a worker thread");
    }
    *out = P;
    return REB_OK;
}

reb__pool *reb__pool_bind(reb__pool *p)
{
    reb__pool *old = reb__bound;
    reb__bound = p;
    return old;
}

static int reb__pool_run(reb__pool *P, unsigned threads, size_t n_items, int (*fn)(void *, size_t, unsigned),
                         void *ctx)
{
    if (threads > P->workers + 1) threads = P->workers + 1;
    pthread_mutex_lock(&P->mu);
    P->running = 1;
    reb__loop_init(&P->loop, threads, n_items, fn, ctx);
    atomic_fetch_add_explicit(&P->posted, 1, memory_order_relaxed);
    pthread_cond_broadcast(&P->go);
    reb__loop_work(&P->loop, &P->mu, 0);
    if (atomic_load(&P->loop.inflight)) { /* the workers' last items: watch briefly, then sleep */
        pthread_mutex_unlock(&P->mu);
        for (int i = 0; i < REB__POOL_SPIN && atomic_load_explicit(&P->loop.inflight, memory_order_relaxed); i++)
            reb__cpu_relax();
        pthread_mutex_lock(&P->mu);
    }
    while (atomic_load(&P->loop.inflight)) pthread_cond_wait(&P->done, &P->mu);
    int rc = reb__loop_result(&P->loop);
    P->loop.threads = 0;
    P->running = 0;
    pthread_mutex_unlock(&P->mu);
    return rc;
}

/* ---- threads started per call ---- */

typedef struct {
    reb__loop *L;
    pthread_mutex_t *mu;
    unsigned worker;
} reb__worker;

static void *reb__worker_main(void *arg)
{
    reb__worker *w = arg;
    pthread_mutex_lock(w->mu);
    reb__loop_work(w->L, w->mu, w->worker);
    pthread_mutex_unlock(w->mu);
    return NULL;
}

int reb__par_for(unsigned threads, size_t n_items, int (*fn)(void *ctx, size_t item, unsigned worker),
                 void *ctx)
{
    if (n_items == 0) return REB_OK;
    if (threads > n_items) threads = (unsigned)n_items;
    if (threads <= 1) {
        for (size_t i = 0; i < n_items; i++) {
            int rc = fn(ctx, i, 0);
            if (rc != REB_OK) return rc;
        }
        return REB_OK;
    }
    if (threads > REB__MAX_THREADS) threads = REB__MAX_THREADS;
    reb__pool *P = reb__bound;
    /* a pool copied into a forked child has no workers there: threads of its own, as without one */
    if (P && !P->running && P->owner == getpid()) return reb__pool_run(P, threads, n_items, fn, ctx);
    reb__loop L;
    pthread_mutex_t mu;
    if (pthread_mutex_init(&mu, NULL) != 0) return reb__error(REB_EINTERNAL, "cannot create a mutex");
    reb__worker w[REB__MAX_THREADS];
    pthread_t th[REB__MAX_THREADS];
    unsigned started = 0;
    pthread_mutex_lock(&mu);
    reb__loop_init(&L, threads, n_items, fn, ctx);
    pthread_mutex_unlock(&mu);
    for (unsigned k = 1; k < threads; k++) {
        w[k] = (reb__worker){&L, &mu, k};
        if (pthread_create(&th[k], NULL, reb__worker_main, &w[k]) != 0) break; /* the shares left are taken */
        started = k;
    }
    pthread_mutex_lock(&mu);
    reb__loop_work(&L, &mu, 0);
    pthread_mutex_unlock(&mu);
    for (unsigned k = 1; k <= started; k++) pthread_join(th[k], NULL);
    int rc = reb__loop_result(&L);
    pthread_mutex_destroy(&mu);
    return rc;
}

typedef struct {
    int (*fn)(void *);
    void *ctx;
    int rc;
    char msg[REB__MSG];
} reb__two;

static void *reb__two_run(void *arg)
{
    reb__two *t = arg;
    t->rc = t->fn(t->ctx);
    if (t->rc != REB_OK) {
        strncpy(t->msg, reb_last_error(), sizeof t->msg - 1);
        t->msg[sizeof t->msg - 1] = '\0';
    }
    return NULL;
}

int reb__par_two(unsigned threads, int (*a)(void *), void *ctx_a, int (*b)(void *), void *ctx_b)
{
    pthread_t th;
    reb__two ta = {a, ctx_a, REB_OK, ""};
    if (threads < 2 || pthread_create(&th, NULL, reb__two_run, &ta) != 0) {
        int rc = a(ctx_a);
        return rc != REB_OK ? rc : b(ctx_b);
    }
    int rb = b(ctx_b);
    pthread_join(th, NULL);
    if (ta.rc != REB_OK) return reb__error(ta.rc, "%s", ta.msg);
    return rb;
}

struct reb__progress {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    size_t value;
    int aborted;
};

int reb__progress_create(reb__progress **out)
{
    *out = NULL;
    reb__progress *p = calloc(1, sizeof *p);
    if (!p) return reb__error(REB_ENOMEM, "out of memory (progress counter)");
    if (pthread_mutex_init(&p->mu, NULL) != 0) {
        free(p);
        return reb__error(REB_EINTERNAL, "cannot create a mutex");
    }
    if (pthread_cond_init(&p->cv, NULL) != 0) {
        pthread_mutex_destroy(&p->mu);
        free(p);
        return reb__error(REB_EINTERNAL, "cannot create a condition variable");
    }
    *out = p;
    return REB_OK;
}

void reb__progress_reset(reb__progress *p)
{
    pthread_mutex_lock(&p->mu);
    p->value = 0;
    p->aborted = 0;
    pthread_mutex_unlock(&p->mu);
}

void reb__progress_set(reb__progress *p, size_t value)
{
    pthread_mutex_lock(&p->mu);
    if (value > p->value) p->value = value;
    pthread_cond_broadcast(&p->cv);
    pthread_mutex_unlock(&p->mu);
}

void reb__progress_abort(reb__progress *p)
{
    pthread_mutex_lock(&p->mu);
    p->aborted = 1;
    pthread_cond_broadcast(&p->cv);
    pthread_mutex_unlock(&p->mu);
}

size_t reb__progress_wait(reb__progress *p, size_t at_least)
{
    pthread_mutex_lock(&p->mu);
    while (!p->aborted && p->value < at_least) pthread_cond_wait(&p->cv, &p->mu);
    size_t v = p->aborted ? REB__PROGRESS_ABORTED : p->value;
    pthread_mutex_unlock(&p->mu);
    return v;
}

void reb__progress_destroy(reb__progress *p)
{
    if (!p) return;
    pthread_cond_destroy(&p->cv);
    pthread_mutex_destroy(&p->mu);
    free(p);
}
