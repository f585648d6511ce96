/* Writeback control and direct writes of large outputs: see io_internal.h.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#if defined(__linux__)
#define _GNU_SOURCE /* sync_file_range(2), O_DIRECT; nothing else of this file depends on it */
#endif
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io/io_internal.h"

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

int reb__direct_open(const char *path)
{
#if defined(O_DIRECT)
    return open(path, O_WRONLY | O_DIRECT);
#else
    (void)path;
    errno = EINVAL;
    return -1;
#endif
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

int reb__direct_pwrite(reb__direct *d, const void *data, size_t n, off_t off)
{
    const unsigned char *p = data;
    /* whole blocks through the bounce buffer without the page cache; the rest, or everything once
     * the file system refused a direct write, through the page cache */
    size_t whole = d->dfd >= 0 && off % (off_t)REB__DIRECT_ALIGN == 0 ? n / REB__DIRECT_ALIGN * REB__DIRECT_ALIGN : 0;
    size_t done = 0;
    while (done < whole) {
        size_t k = whole - done < REB__DIRECT_CHUNK ? whole - done : REB__DIRECT_CHUNK;
        memcpy(d->bounce, p + done, k);
        if (reb__pwrite_all(d->dfd, d->bounce, k, off + (off_t)done) != 0) {
            if (errno != EINVAL) return errno;
            /* this file system takes no direct writes (or not at this alignment): stop using them */
            close(d->dfd);
            d->dfd = -1;
            break;
        }
        done += k;
    }
    return reb__pwrite_all(d->fd, p + done, n - done, off + (off_t)done) != 0 ? errno : 0;
}

int reb__direct_close(reb__direct *d)
{
    int err = 0;
    if (d->dfd >= 0 && close(d->dfd) != 0) err = errno;
    if (d->fd >= 0 && close(d->fd) != 0 && !err) err = errno;
    free(d->bounce);
    d->dfd = d->fd = -1;
    d->bounce = NULL;
    return err;
}
