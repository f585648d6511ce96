/* Reading a record: reb_signal_read of a mono float32 WAV (what `rebsim generate` writes: signal,
 * speed and marker of a folder), against two limits measured in the same run:
 *   - a memcpy of the bytes the read returns (n doubles) between two buffers already in memory: the
 *     samples have to be moved once anyway;
 *   - libsndfile alone: sf_readf_double of the whole file into a buffer already in memory (the
 *     decoding the reader cannot avoid).
 * The file is written to $TMPDIR (default /tmp) and read once before timing, so that every run reads
 * it from the page cache: the disk is not timed. Each figure is the best of 3 (the machine is
 * shared). The read includes the allocation and first touch of its fresh result (what a program
 * pays). Not a test; `make bench` runs it.
 * usage: bench_read [seconds at 25 kHz, default 600]
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <sndfile.h>

#include "bench_util.h"
#include "rebsim/error.h"
#include "rebsim/io.h"

#define REPS 3
#define FS_HZ 25000

static int write_wav(const char *path, size_t n)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    info.samplerate = FS_HZ;
    info.channels = 1;
    info.format = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    if (!sf) return -1;
    float buf[4096];
    unsigned s = 12345u;
    for (size_t k = 0; k < n;) {
        size_t m = n - k < 4096 ? n - k : 4096;
        for (size_t j = 0; j < m; j++) {
            s = s * 1103515245u + 12345u;
            buf[j] = (float)((double)(s >> 8) / 16777216.0 - 0.5);
        }
        if (sf_writef_float(sf, buf, (sf_count_t)m) != (sf_count_t)m) {
            sf_close(sf);
            return -1;
        }
        k += m;
    }
    return sf_close(sf) == 0 ? 0 : -1;
}

/* wall seconds of one reb_signal_read; the samples' checksum in *sum (keeps the work observable) */
static double t_read(const char *path, size_t n, double *sum)
{
    reb_signal s;
    double t0 = now_s();
    int rc = reb_signal_read(&s, path, NULL);
    double t = now_s() - t0;
    if (rc != REB_OK || s.n != n) {
        fprintf(stderr, "bench_read: %s\n", rc != REB_OK ? reb_last_error() : "wrong length");
        exit(1);
    }
    *sum = s.x[0] + s.x[n / 2] + s.x[n - 1];
    reb_signal_free(&s);
    return t;
}

static double t_sndfile(const char *path, double *dst, size_t n)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    double t0 = now_s();
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    if (!sf || sf_readf_double(sf, dst, (sf_count_t)n) != (sf_count_t)n) {
        fprintf(stderr, "bench_read: libsndfile: %s\n", sf_strerror(sf));
        exit(1);
    }
    sf_close(sf);
    return now_s() - t0;
}

static double t_memcpy(double *dst, const double *src, size_t n)
{
    double t0 = now_s();
    memcpy(dst, src, n * sizeof *dst);
    volatile double sink = dst[n / 2];
    (void)sink;
    return now_s() - t0;
}

int main(int argc, char **argv)
{
    double seconds = argc > 1 ? atof(argv[1]) : 600.0;
    if (!(seconds > 0.0 && seconds <= 7200.0)) {
        fprintf(stderr, "usage: bench_read [seconds, 0 < s <= 7200]\n");
        return 2;
    }
    const size_t n = (size_t)(seconds * FS_HZ);
    const char *tmpdir = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
    char path[4096];
    snprintf(path, sizeof path, "%s/bench_read_%ld.wav", tmpdir, (long)getpid());
    double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
    if (!a || !b || write_wav(path, n) != 0) {
        fprintf(stderr, "bench_read: cannot write %s or allocate\n", path);
        return 1;
    }
    memset(a, 0, n * sizeof *a);
    memset(b, 1, n * sizeof *b);
    double sum = 0.0, s;
    (void)t_read(path, n, &s); /* into the page cache */
    double tr = 1e30, ts = 1e30, tm = 1e30;
    for (int r = 0; r < REPS; r++) {
        double t = t_read(path, n, &s);
        sum += s;
        if (t < tr) tr = t;
        if ((t = t_sndfile(path, a, n)) < ts) ts = t;
        if ((t = t_memcpy(b, a, n)) < tm) tm = t;
    }
    unlink(path);
    printf("read %zu float32 samples (%.0f s at 25 kHz, %.1f MiB of doubles), best of %d (checksum %.6g):\n", n, seconds,
           (double)(n * sizeof(double)) / 1048576.0, REPS, sum + a[n / 3] + b[n / 4]);
    printf("reb_signal_read %.4f s; libsndfile sf_readf_double into memory in place %.4f s; memcpy of the doubles "
           "%.4f s\n", tr, ts, tm);
    printf("ratios: read / memcpy = %.2f, read / libsndfile = %.2f\n", tr / tm, tr / ts);
    free(a);
    free(b);
    return 0;
}
