/* Large work buffers: one mapping each, huge pages advised, populated at once (bigmem.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS, madvise */
#include "core/bigmem.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "core/error_internal.h"
#include "rebsim/error.h"

#define REB__HUGE ((size_t)2 << 20)
#define REB__BIG_MALLOC_MIN ((size_t)4 << 20)

/* Huge pages and population, advised on [p, p + bytes); both are hints (refusals ignored). */
static void reb__big_advise(void *p, size_t bytes)
{
#if defined(MADV_HUGEPAGE)
    (void)madvise(p, bytes, MADV_HUGEPAGE);
#endif
#if defined(MADV_POPULATE_WRITE)
    (void)madvise(p, bytes, MADV_POPULATE_WRITE);
#endif
    (void)p;
    (void)bytes;
}

/* The mapping's start and length, stored just below the aligned block. */
typedef struct {
    void *base;
    size_t len;
} reb__big_head;

void *reb__big_alloc(size_t bytes)
{
    if (bytes == 0 || bytes > SIZE_MAX - 2 * REB__HUGE) {
        reb__error(REB_ENOMEM, "buffer of %zu bytes", bytes);
        return NULL;
    }
    const size_t len = bytes + 2 * REB__HUGE; /* room for the head and the alignment */
    void *base = mmap(NULL, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (base == MAP_FAILED) {
        reb__error(REB_ENOMEM, "out of memory (%zu MB buffer)", bytes >> 20);
        return NULL;
    }
    uintptr_t a = ((uintptr_t)base + sizeof(reb__big_head) + REB__HUGE - 1) & ~(uintptr_t)(REB__HUGE - 1);
    char *p = (char *)base + (a - (uintptr_t)base);
    reb__big_advise(p, bytes);
    reb__big_head h = {base, len};
    memcpy(p - sizeof h, &h, sizeof h);
    return p;
}

void reb__big_free(void *p)
{
    if (!p) return;
    reb__big_head h;
    memcpy(&h, (char *)p - sizeof h, sizeof h);
    munmap(h.base, h.len);
}

void *reb__big_malloc_array(size_t n, size_t size)
{
    /* small blocks, and the overflow of n x size (its message), are reb__malloc_array's */
    if ((size != 0 && n > SIZE_MAX / size) || n * size < REB__BIG_MALLOC_MIN) return reb__malloc_array(n, size);
    const size_t bytes = n * size;
    /* 2 MiB-aligned from malloc's own allocator (free() releases it), so that all of it is huge
     * pages: from 4 MiB on, the 4 KiB-page faults of a plain malloc cost more than the advice */
    void *p = NULL;
    if (posix_memalign(&p, REB__HUGE, bytes) != 0 || !p) {
        reb__error(REB_ENOMEM, "out of memory allocating %zu bytes", bytes);
        return NULL;
    }
    reb__big_advise(p, bytes);
    return p;
}
