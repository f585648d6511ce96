/* CSV text of doubles: fprintf("%.17g") (what the CSV writers used before) against
 * reb_format_double (shortest round-trip text) through the writers' 16 KiB buffer, both to
 * /dev/null so that no disk is timed, against a memcpy of the same text bytes (the limit: the
 * bytes have to be moved once anyway), measured in the same run; plus the whole reb_writer CSV
 * path to a file in $TMPDIR (default /tmp: includes the disk or page cache and the fsync). Two data
 * sets: full-precision random values (17 significant digits, the worst case for both) and a
 * uniform frequency axis i * 0.25 (short values). Best of 3. Not a test; `make bench` runs it.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "io/io_internal.h"
#include "rebsim/io.h"

#define N 4000000
#define REPS 3

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double t_printf(FILE *fp, const double *x, size_t n)
{
    double t0 = now_s();
    for (size_t i = 0; i < n; i++) fprintf(fp, "%.17g\n", x[i]);
    fflush(fp);
    return now_s() - t0;
}

static double t_shortest(FILE *fp, const double *x, size_t n)
{
    double t0 = now_s();
    reb__csvbuf cb = {.fp = fp};
    for (size_t i = 0; i < n; i++) reb__csv_put(&cb, x[i], '\n');
    reb__csv_flush(&cb);
    fflush(fp);
    return now_s() - t0 + (cb.err ? 1e9 : 0);
}

/* The text of x as the new formatter writes it, and its length. */
static char *text_of(const double *x, size_t n, size_t *len)
{
    char *t = malloc(n * (REB_FORMAT_DOUBLE_MAX + 1));
    size_t k = 0;
    if (!t) return NULL;
    for (size_t i = 0; i < n; i++) {
        k += reb_format_double(x[i], t + k);
        t[k++] = '\n';
    }
    *len = k;
    return t;
}

static double t_memcpy(char *dst, const char *src, size_t len)
{
    double t0 = now_s();
    memcpy(dst, src, len);
    volatile char sink = dst[len / 2];
    (void)sink;
    return now_s() - t0;
}

static double t_writer(const char *path, const double *x, size_t n)
{
    double t0 = now_s();
    reb_writer *w;
    int rc = reb_writer_create(&w, path, REB_OUT_CSV, "x", 1.0, 1);
    if (rc == REB_OK) rc = reb_writer_write(w, x, n);
    if (rc == REB_OK) rc = reb_writer_commit(w);
    if (rc == REB_OK) reb_writer_destroy(w);
    double t = now_s() - t0;
    if (rc != REB_OK) {
        fprintf(stderr, "writer: %s\n", reb_last_error());
        return -1;
    }
    return t;
}

int main(void)
{
    double *x = malloc(N * sizeof *x);
    char *dst = malloc((size_t)N * (REB_FORMAT_DOUBLE_MAX + 1));
    FILE *null = fopen("/dev/null", "w");
    if (!x || !dst || !null) return 1;
    const char *tmpdir = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
    char path[4096];
    snprintf(path, sizeof path, "%s/bench_csv_%d.csv", tmpdir, (int)getpid());
    printf("%d doubles per set, best of %d; printf and shortest to /dev/null, memcpy of the shortest text\n", N,
           REPS);
    for (int set = 0; set < 2; set++) {
        uint64_t s = 12345;
        for (size_t i = 0; i < N; i++) {
            s = s * 6364136223846793005u + 1442695040888963407u;
            x[i] = set == 0 ? ((double)(s >> 11) * 0x1p-53 * 20.0 - 10.0) * 1e-3 : (double)i * 0.25;
        }
        size_t len = 0;
        char *text = text_of(x, N, &len);
        if (!text) return 1;
        double bp = 1e9, bs = 1e9, bm = 1e9, bw = 1e9;
        for (int r = 0; r < REPS; r++) {
            double a = t_printf(null, x, N), b = t_shortest(null, x, N), c = t_memcpy(dst, text, len);
            double d = t_writer(path, x, N);
            if (d < 0) return 1;
            bp = a < bp ? a : bp;
            bs = b < bs ? b : bs;
            bm = c < bm ? c : bm;
            bw = d < bw ? d : bw;
        }
        unlink(path);
        printf("%s: %.1f bytes/value; %%.17g %.1f ns/value (%.0fx memcpy), shortest %.1f ns/value (%.0fx memcpy), "
               "%.1fx faster; reb_writer CSV to %s %.1f ns/value (%.0f MB/s)\n",
               set == 0 ? "random 17-digit values" : "axis i * 0.25", (double)len / N, 1e9 * bp / N, bp / bm,
               1e9 * bs / N, bs / bm, bp / bs, tmpdir, 1e9 * bw / N, (double)len / bw / 1e6);
        free(text);
    }
    fclose(null);
    free(x);
    free(dst);
    return 0;
}
