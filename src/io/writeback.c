/* Early writeback of output files: see io_internal.h (reb__writeback_start).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#if defined(__linux__)
#define _GNU_SOURCE /* sync_file_range(2); nothing else of this file depends on it */
#endif
#include <fcntl.h>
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
