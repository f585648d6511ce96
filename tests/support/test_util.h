/* Shared helpers of the unit tests (cmocka). */
#ifndef REB_TEST_UTIL_H
#define REB_TEST_UTIL_H

#include <stddef.h>
#include <stdint.h>

#include "rebsim/speed.h"

/* Directory of the shared real recordings (REB_DATA_DIR, else ../shared/data); NULL when absent. */
const char *test_data_dir(void);
/* Path of a file in the shared data folder, or NULL (with a "skipped: ..." message printed) when absent.
 * The returned string is static per call site buffer: copy it if needed. */
const char *test_data_path(char *buf, size_t len, const char *rel);
/* A fresh empty temporary directory for this test; removed by test_rmtree. */
char *test_mkdtemp(const char *tag);
void test_rmtree(const char *dir);
/* FNV-1a 64-bit hash of a file's bytes (0 if unreadable). */
uint64_t test_file_hash(const char *path);
/* Count the entries of a directory (files and folders, not . and ..). */
size_t test_dir_count(const char *dir);
/* n zeroed doubles (caller frees with free()); fails the running test when the allocation fails. */
double *test_calloc_d(size_t n);

/* Write x[n] as raw little-endian float64 to dir/name (fails the running test on error). */
void test_write_f64(const char *dir, const char *name, const double *x, size_t n);

/* Run /usr/bin/python3 on the script tests/support/<script> (from the source tree, REB_SRC) with
 * the given argument string (already quoted for the shell). Returns the script's exit status: 0
 * passed, 77 skipped (the script prints why: python3 or a module missing), else failed; 77 too when
 * /usr/bin/python3 itself is absent (message printed). */
int test_python(const char *script, const char *args);

/* 1 when REB_REQUIRE_ORACLES=1 (make test: the oracles are installed, so a missing one fails the
 * test instead of skipping it; tests/support/oracle_skip.py). */
int test_oracles_required(void);

/* Cancellation tests (reb_cancel_fn): test_cancel_poll(c) counts the polls in c->polls and answers
 * "stop" at poll c->stop_at (1-based; 0 = never); tables is free for the test (tables emitted).
 * test_cancel_expect(rc, c, k): the call stopped at poll k returned REB_ECANCELED, its message says
 * "cancelled", and no poll came after it. */
typedef struct {
    int polls, stop_at;
    size_t tables;
} test_cancel;
int test_cancel_poll(void *ctx);
void test_cancel_expect(int rc, const test_cancel *c, int k);

/* A table speed profile over rows (t[i] s, v[i] Hz), i < n (arrays borrowed). */
reb_speed_config test_table_config(const double *t, const double *v, size_t n, reb_interp interp);

/* assert |a - b| <= tol for doubles, printing both values (cmocka's float asserts work in float).
 * Needs <cmocka.h> and <math.h> included before this header. */
#define assert_near(a, b, tol)                                                                     \
    do {                                                                                           \
        double a_ = (a), b_ = (b);                                                                 \
        if (!(fabs(a_ - b_) <= (tol)))                                                             \
            fail_msg("%s = %.17g, expected %.17g (tol %g)", #a, a_, b_, (double)(tol));            \
    } while (0)

/* cfg = good, then stmt, and create(&obj, &cfg) must fail with REB_EINVAL, leave obj NULL and
 * say why in reb_last_error(). Needs <cmocka.h>, <string.h> and rebsim/error.h. */
#define assert_config_einval(create, obj, cfg, good, stmt)                                        \
    do {                                                                                           \
        (cfg) = (good);                                                                            \
        stmt;                                                                                      \
        (obj) = (void *)&(cfg);                                                                    \
        assert_int_equal(create(&(obj), &(cfg)), REB_EINVAL);                                      \
        assert_null(obj);                                                                          \
        assert_true(strlen(reb_last_error()) > 10);                                                \
    } while (0)

#endif
