/* Parallel loops over POSIX threads (src/core/parallel.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "core/parallel.h"

#include <pthread.h>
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

typedef struct {
    pthread_mutex_t mu;
    int (*fn)(void *, size_t, unsigned);
    void *ctx;
    size_t n, next, fail_item;
    int fail_rc;
    char msg[REB__MSG];
} reb__loop;

typedef struct {
    reb__loop *L;
    unsigned worker;
} reb__worker;

static void *reb__loop_run(void *arg)
{
    reb__worker *w = arg;
    reb__loop *L = w->L;
    for (;;) {
        pthread_mutex_lock(&L->mu);
        /* no item above a failed one is started */
        size_t i = L->next;
        int stop = i >= L->n || (L->fail_rc != REB_OK && i > L->fail_item);
        if (!stop) L->next++;
        pthread_mutex_unlock(&L->mu);
        if (stop) break;
        int rc = L->fn(L->ctx, i, w->worker);
        if (rc != REB_OK) {
            pthread_mutex_lock(&L->mu);
            if (L->fail_rc == REB_OK || i < L->fail_item) {
                L->fail_rc = rc;
                L->fail_item = i;
                strncpy(L->msg, reb_last_error(), sizeof L->msg - 1);
                L->msg[sizeof L->msg - 1] = '\0';
            }
            pthread_mutex_unlock(&L->mu);
        }
    }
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
    reb__loop L;
    memset(&L, 0, sizeof L);
    if (pthread_mutex_init(&L.mu, NULL) != 0) return reb__error(REB_EINTERNAL, "cannot create a mutex");
    L.fn = fn;
    L.ctx = ctx;
    L.n = n_items;
    reb__worker w[REB__MAX_THREADS];
    pthread_t th[REB__MAX_THREADS];
    unsigned started = 0;
    for (unsigned k = 1; k < threads; k++) {
        w[k].L = &L;
        w[k].worker = k;
        if (pthread_create(&th[k], NULL, reb__loop_run, &w[k]) != 0) break; /* fewer workers: same result */
        started = k;
    }
    w[0].L = &L;
    w[0].worker = 0;
    reb__loop_run(&w[0]);
    for (unsigned k = 1; k <= started; k++) pthread_join(th[k], NULL);
    pthread_mutex_destroy(&L.mu);
    if (L.fail_rc != REB_OK) return reb__error(L.fail_rc, "%s", L.msg);
    return REB_OK;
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
