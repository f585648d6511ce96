/* Writeback control and direct writes of large outputs: see io_internal.h.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#if defined(__linux__)
#define _GNU_SOURCE /* sync_file_range(2), O_DIRECT; nothing else of this file depends on it */
#endif
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/bigmem.h"
#include "core/parallel.h"
#include "io/io_internal.h"
#include "rebsim/error.h"

void reb__writeback_start(int fd)
{
#if defined(__linux__) && defined(SYNC_FILE_RANGE_WRITE)
    /* start writing every dirty page of fd now, without waiting for any of it; a failure changes
     * nothing (the fsync at commit reports real write errors) */
    if (fd >= 0) (void)sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);
#else
    (void)fd;
#endif
}

void reb__writeback_path(const char *path)
{
    int fd = path ? open(path, O_RDONLY) : -1;
    if (fd < 0) return;
    reb__writeback_start(fd);
    close(fd);
}

/* pwrite all n bytes at off (retrying short writes); 0 or -1 with errno. */
static int reb__pwrite_all(int fd, const unsigned char *p, size_t n, off_t off)
{
    while (n > 0) {
        ssize_t k = pwrite(fd, p, n, off);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) {
            if (k == 0) errno = EIO;
            return -1;
        }
        p += k;
        n -= (size_t)k;
        off += (off_t)k;
    }
    return 0;
}

/* ---- the writer thread ----
 * A ring of REB__DIRECT_SLOTS chunks: the caller copies each chunk of an array into a free slot and
 * queues it; the thread writes the queued slots in order (O_DIRECT, or through the page cache once
 * the file system refused a direct write) and frees them. The caller waits only for a free slot,
 * so an array of up to the ring's size is handed over at memcpy speed while the disk works on it
 * during the computation that follows. The first failure is kept and reported by the next write,
 * the drain or the close. */
#define REB__DIRECT_SLOTS 3
/* Bytes written after which an idle writer thread makes them durable (fdatasync). */
#define REB__DIRECT_FLUSH ((size_t)4 << 20)

struct reb__direct {
    int dfd, fd;
    unsigned char *ring;         /* REB__DIRECT_SLOTS x REB__DIRECT_CHUNK, 2 MiB aligned */
    size_t len[REB__DIRECT_SLOTS];
    off_t off[REB__DIRECT_SLOTS];
    size_t head, count;          /* next slot to write; slots queued */
    int err;                     /* first errno of a failed write, 0 */
    size_t unflushed;            /* bytes written since the last fdatasync */
    int stop;
    pthread_t thread;
    int started;
    int ready;                   /* the thread has made the ring (ring NULL: it could not) */
    size_t skew;                 /* tests only: slots this many bytes off their alignment */
    pthread_mutex_t mu;
    pthread_cond_t cv;
};

static void *reb__direct_main(void *arg)
{
    reb__direct *d = arg;
    /* the ring's fresh pages are faulted in here, on this thread, while the caller goes on */
    unsigned char *ring = reb__big_alloc(REB__DIRECT_SLOTS * REB__DIRECT_CHUNK + REB__DIRECT_ALIGN);
    pthread_mutex_lock(&d->mu);
    d->ring = ring;
    d->ready = 1;
    pthread_cond_broadcast(&d->cv);
    for (;;) {
        while (d->count == 0 && !d->stop) pthread_cond_wait(&d->cv, &d->mu);
        if (d->count == 0) break;
        const size_t s = d->head, len = d->len[s];
        const off_t off = d->off[s];
        const int dfd = d->dfd, fd = d->fd, failed = d->err != 0;
        pthread_mutex_unlock(&d->mu);
        const unsigned char *p = d->ring + s * REB__DIRECT_CHUNK + d->skew;
        int e = 0, refused = 0;
        if (!failed) {
            if (dfd >= 0 && reb__pwrite_all(dfd, p, len, off) != 0) {
                e = errno;
                /* this file system takes no direct writes (or not at this alignment): the page cache */
                if (e == EINVAL) refused = 1, e = 0;
            }
            if ((dfd < 0 || refused) && reb__pwrite_all(fd, p, len, off) != 0) e = errno;
        }
        pthread_mutex_lock(&d->mu);
        if (refused && d->dfd >= 0) {
            close(d->dfd);
            d->dfd = -1;
        }
        if (e && !d->err) d->err = e;
        d->head = (d->head + 1) % REB__DIRECT_SLOTS;
        d->count--;
        if (!e) d->unflushed += len;
        pthread_cond_broadcast(&d->cv);
        /* nothing queued: while the caller computes, make what is written durable (the virtual
         * disk's flush), so that the commit's fsync finds little left; the fsync stays the guarantee */
        if (d->count == 0 && !d->stop && d->unflushed >= REB__DIRECT_FLUSH && !d->err) {
            d->unflushed = 0;
            pthread_mutex_unlock(&d->mu);
            (void)fdatasync(fd);
            pthread_mutex_lock(&d->mu);
        }
    }
    pthread_mutex_unlock(&d->mu);
    return NULL;
}

int reb__direct_create(reb__direct **out, const char *path)
{
    *out = NULL;
#if defined(O_DIRECT)
    reb__direct *d = calloc(1, sizeof *d);
    if (!d) return ENOMEM;
    d->dfd = open(path, O_WRONLY | O_DIRECT);
    if (d->dfd < 0) {
        int e = errno;
        free(d);
        return e ? e : EINVAL;
    }
    d->fd = open(path, O_WRONLY);
    if (d->fd < 0) {
        int e = errno;
        close(d->dfd);
        free(d);
        return e;
    }
    pthread_mutex_init(&d->mu, NULL);
    pthread_cond_init(&d->cv, NULL);
    *out = d;
    return 0;
#else
    (void)path;
    return EINVAL;
#endif
}

/* The thread, which makes the ring: at reb__direct_prepare or at the first direct write (small
 * results never need them). 0, or the errno of pthread_create. */
static int reb__direct_start(reb__direct *d)
{
    if (d->started) return 0;
    int e = pthread_create(&d->thread, NULL, reb__direct_main, d);
    if (e) return e;
    d->started = 1;
    return 0;
}

void reb__direct_prepare(reb__direct *d) { (void)reb__direct_start(d); }

/* Waits until the thread has made the ring; 1 when there is one. */
static int reb__direct_ring(reb__direct *d)
{
    pthread_mutex_lock(&d->mu);
    while (!d->ready) pthread_cond_wait(&d->cv, &d->mu);
    int have = d->ring != NULL;
    pthread_mutex_unlock(&d->mu);
    return have;
}

/* A chunk copied into its ring slot in pieces of 1 MiB on the cores (the pipeline's worker pool
 * when one is bound): one core's memcpy of a 19 MB table was some 4 ms of the caller's thread. */
#define REB__COPY_PIECE ((size_t)1 << 20)
typedef struct {
    unsigned char *to;
    const unsigned char *from;
    size_t n;
} reb__copy_job;

static int reb__copy_piece(void *ctx, size_t i, unsigned worker)
{
    (void)worker;
    const reb__copy_job *J = ctx;
    const size_t at = i * REB__COPY_PIECE, len = J->n - at < REB__COPY_PIECE ? J->n - at : REB__COPY_PIECE;
    memcpy(J->to + at, J->from + at, len);
    return REB_OK;
}

int reb__direct_pwrite(reb__direct *d, const void *data, size_t n, off_t off)
{
    const unsigned char *p = data;
    int e = 0;
    pthread_mutex_lock(&d->mu);
    const int direct = d->dfd >= 0 && !d->err;
    e = d->err;
    pthread_mutex_unlock(&d->mu);
    if (e) return e;
    /* whole blocks through the ring; the rest through the page cache here */
    size_t whole = direct && off % (off_t)REB__DIRECT_ALIGN == 0 ? n / REB__DIRECT_ALIGN * REB__DIRECT_ALIGN : 0;
    if (whole && (reb__direct_start(d) != 0 || !reb__direct_ring(d))) whole = 0; /* no ring: the page cache */
    for (size_t done = 0; done < whole;) {
        const size_t k = whole - done < REB__DIRECT_CHUNK ? whole - done : REB__DIRECT_CHUNK;
        pthread_mutex_lock(&d->mu);
        while (d->count == REB__DIRECT_SLOTS && !d->err) pthread_cond_wait(&d->cv, &d->mu);
        e = d->err;
        const size_t s = (d->head + d->count) % REB__DIRECT_SLOTS;
        pthread_mutex_unlock(&d->mu);
        if (e) return e;
        reb__copy_job cj = {d->ring + s * REB__DIRECT_CHUNK + d->skew, p + done, k}; /* the slot is ours until queued */
        const unsigned threads = reb__threads_resolve(0);
        (void)reb__par_for(threads < 4 ? threads : 4, (k + REB__COPY_PIECE - 1) / REB__COPY_PIECE, reb__copy_piece, &cj);
        pthread_mutex_lock(&d->mu);
        d->len[s] = k;
        d->off[s] = off + (off_t)done;
        d->count++;
        pthread_cond_broadcast(&d->cv);
        pthread_mutex_unlock(&d->mu);
        done += k;
    }
    if (reb__pwrite_all(d->fd, p + whole, n - whole, off + (off_t)whole) != 0) return errno;
    return 0;
}

int reb__direct_drain(reb__direct *d)
{
    if (!d) return 0;
    pthread_mutex_lock(&d->mu);
    while (d->count > 0) pthread_cond_wait(&d->cv, &d->mu);
    int e = d->err;
    pthread_mutex_unlock(&d->mu);
    return e;
}

void reb__direct_test_skew(reb__direct *d, size_t bytes) { d->skew = bytes < REB__DIRECT_ALIGN ? bytes : 0; }

int reb__direct_uses_odirect(reb__direct *d)
{
    pthread_mutex_lock(&d->mu);
    int on = d->dfd >= 0;
    pthread_mutex_unlock(&d->mu);
    return on;
}

int reb__direct_destroy(reb__direct *d)
{
    if (!d) return 0;
    int err = 0;
    if (d->started) {
        pthread_mutex_lock(&d->mu);
        d->stop = 1;
        pthread_cond_broadcast(&d->cv);
        pthread_mutex_unlock(&d->mu);
        pthread_join(d->thread, NULL); /* it writes what is queued first */
    }
    err = d->err;
    if (d->dfd >= 0 && close(d->dfd) != 0 && !err) err = errno;
    if (d->fd >= 0 && close(d->fd) != 0 && !err) err = errno;
    reb__big_free(d->ring);
    pthread_cond_destroy(&d->cv);
    pthread_mutex_destroy(&d->mu);
    free(d);
    return err;
}
