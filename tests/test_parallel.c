/* The parallel loops (src/core/parallel.c): every item runs exactly once at any thread count, with
 * threads started per call and on a bound worker pool (also one with fewer workers than asked, and
 * a loop inside an item, which starts its own threads); a failure is the lowest failing item's,
 * with its message, and every item below it has run; the binding is restored; a pool copied into a
 * forked child (which has none of its threads) neither hangs a loop nor its destruction.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/error_internal.h"
#include "core/parallel.h"
#include "rebsim/error.h"

#define NMAX 5000

typedef struct {
    atomic_int runs[NMAX];
    atomic_uint max_worker;
    unsigned threads;
    size_t fail_a, fail_b; /* items that fail (SIZE_MAX: none) */
    int nested;            /* each item also runs a loop of 7 items on 2 threads */
    atomic_int inner[NMAX];
} job;

static int inner_item(void *ctx, size_t i, unsigned worker)
{
    (void)worker;
    atomic_int *count = ctx;
    atomic_fetch_add(&count[i % 7 == 0 ? 0 : 1], 1);
    return REB_OK;
}

static int item(void *ctx, size_t i, unsigned worker)
{
    job *J = ctx;
    atomic_fetch_add(&J->runs[i], 1);
    unsigned m = atomic_load(&J->max_worker);
    while (worker > m && !atomic_compare_exchange_weak(&J->max_worker, &m, worker)) {
    }
    /* some work, uneven over the items, so that shares finish at different times */
    volatile double s = 0.0;
    for (size_t k = 0; k < (i % 13) * 200; k++) s += (double)k;
    if (J->nested) {
        atomic_int c[2] = {0, 0};
        int rc = reb__par_for(2, 7, inner_item, c);
        if (rc != REB_OK || atomic_load(&c[0]) != 1 || atomic_load(&c[1]) != 6) return reb__error(REB_EINTERNAL, "inner");
        atomic_fetch_add(&J->inner[i], 1);
    }
    if (i == J->fail_a || i == J->fail_b) return reb__error(i == J->fail_a ? REB_EINVAL : REB_ERANGE, "item %zu failed", i);
    return REB_OK;
}

static void run_all(unsigned threads, size_t n, int nested)
{
    static job J;
    memset(&J, 0, sizeof J);
    J.threads = threads;
    J.fail_a = J.fail_b = SIZE_MAX;
    J.nested = nested;
    assert_int_equal(reb__par_for(threads, n, item, &J), REB_OK);
    for (size_t i = 0; i < n; i++) {
        assert_int_equal(atomic_load(&J.runs[i]), 1);
        if (nested) assert_int_equal(atomic_load(&J.inner[i]), 1);
    }
    if (n) assert_true(atomic_load(&J.max_worker) < threads);
}

static void run_failing(unsigned threads, size_t n, size_t a, size_t b)
{
    static job J;
    memset(&J, 0, sizeof J);
    J.threads = threads;
    J.fail_a = a;
    J.fail_b = b;
    reb_clear_error();
    int rc = reb__par_for(threads, n, item, &J);
    const size_t low = a < b ? a : b;
    assert_int_equal(rc, low == a ? REB_EINVAL : REB_ERANGE);
    char want[64];
    snprintf(want, sizeof want, "item %zu failed", low);
    assert_string_equal(reb_last_error(), want);
    for (size_t i = 0; i <= low; i++) assert_int_equal(atomic_load(&J.runs[i]), 1);
    for (size_t i = low + 1; i < n; i++) assert_true(atomic_load(&J.runs[i]) <= 1);
}

static const size_t counts[] = {0, 1, 2, 3, 7, 100, 1001, NMAX};
static const unsigned thread_counts[] = {1, 2, 3, 4, 8};

static void each_case(int nested)
{
    for (size_t c = 0; c < sizeof counts / sizeof *counts; c++)
        for (size_t t = 0; t < sizeof thread_counts / sizeof *thread_counts; t++)
            run_all(thread_counts[t], counts[c], nested && counts[c] <= 1001);
    for (size_t t = 0; t < sizeof thread_counts / sizeof *thread_counts; t++) {
        run_failing(thread_counts[t], 1000, 600, 37);
        run_failing(thread_counts[t], 1000, 999, 998);
        run_failing(thread_counts[t], 1000, 0, SIZE_MAX);
        run_failing(thread_counts[t], 3, 2, SIZE_MAX);
    }
}

static void test_threads_per_call(void **state)
{
    (void)state;
    assert_null(reb__pool_bind(NULL));
    each_case(0);
    each_case(1);
}

static void test_pool(void **state)
{
    (void)state;
    const unsigned workers[] = {1, 3, 7};
    for (size_t w = 0; w < sizeof workers / sizeof *workers; w++) {
        reb__pool *P = NULL;
        assert_int_equal(reb__pool_create(&P, workers[w]), REB_OK);
        assert_null(reb__pool_bind(P));
        each_case(0);
        each_case(1); /* the inner loops find the pool running: threads of their own */
        assert_ptr_equal(reb__pool_bind(NULL), P);
        reb__pool_destroy(P);
    }
    reb__pool_destroy(NULL);
}

/* Two pools bound on the same thread one after the other: the previous binding comes back. */
static void test_bind_restores(void **state)
{
    (void)state;
    reb__pool *a = NULL, *b = NULL;
    assert_int_equal(reb__pool_create(&a, 1), REB_OK);
    assert_int_equal(reb__pool_create(&b, 2), REB_OK);
    assert_null(reb__pool_bind(a));
    assert_ptr_equal(reb__pool_bind(b), a);
    run_all(3, 500, 0);
    assert_ptr_equal(reb__pool_bind(a), b);
    run_all(2, 500, 0);
    assert_ptr_equal(reb__pool_bind(NULL), a);
    reb__pool_destroy(b);
    reb__pool_destroy(a);
}

/* The child runs loops on the bound copy and destroys it under a 20 s alarm: a hang would end it
 * with SIGALRM, which the parent sees. */
static void test_pool_after_fork(void **state)
{
    (void)state;
    reb__pool *P = NULL;
    assert_int_equal(reb__pool_create(&P, 1), REB_OK);
    assert_null(reb__pool_bind(P));
    run_all(2, 1000, 0); /* the parent's threads are running */
    fflush(NULL);
    pid_t c = fork();
    assert_true(c >= 0);
    if (c == 0) {
        alarm(20);
        static job J;
        memset(&J, 0, sizeof J);
        J.fail_a = J.fail_b = SIZE_MAX;
        int ok = reb__par_for(2, 1000, item, &J) == REB_OK;
        for (size_t i = 0; i < 1000 && ok; i++) ok = atomic_load(&J.runs[i]) == 1;
        reb__pool_bind(NULL);
        reb__pool_destroy(P);
        _exit(ok ? 0 : 1);
    }
    int st = 0;
    assert_int_equal(waitpid(c, &st, 0), c);
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 0);
    run_all(2, 1000, 0); /* the parent's pool still works */
    assert_ptr_equal(reb__pool_bind(NULL), P);
    reb__pool_destroy(P);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_threads_per_call),
        cmocka_unit_test(test_pool),
        cmocka_unit_test(test_bind_restores),
        cmocka_unit_test(test_pool_after_fork),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
