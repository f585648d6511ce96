/* Large work buffers: one mapping each, huge pages advised, populated at once (bigmem.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS, madvise */
#include "core/bigmem.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "core/error_internal.h"
#include "core/parallel.h"
#include "rebsim/error.h"

#define REB__HUGE ((size_t)2 << 20)
#define REB__BIG_MALLOC_MIN ((size_t)4 << 20)

/* Population (faulting in, zeroed) of [p, p + bytes): a hint (a refusal is ignored). */
static void reb__big_populate(void *p, size_t bytes)
{
#if defined(MADV_POPULATE_WRITE)
    (void)madvise(p, bytes, MADV_POPULATE_WRITE);
#endif
    (void)p;
    (void)bytes;
}

/* Huge pages advised on [p, p + bytes), and populated unless lazy; both are hints. */
static void reb__big_advise_lazy(void *p, size_t bytes, int lazy)
{
#if defined(MADV_HUGEPAGE)
    (void)madvise(p, bytes, MADV_HUGEPAGE);
#endif
    if (!lazy) reb__big_populate(p, bytes);
}

static void reb__big_advise(void *p, size_t bytes) { reb__big_advise_lazy(p, bytes, 0); }

/* The mapping's start and length, stored just below the aligned block. */
typedef struct {
    void *base;
    size_t len;
} reb__big_head;

static void *reb__big_map(size_t bytes, int lazy)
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
    reb__big_advise_lazy(p, bytes, lazy);
    reb__big_head h = {base, len};
    memcpy(p - sizeof h, &h, sizeof h);
    return p;
}

void *reb__big_alloc(size_t bytes) { return reb__big_map(bytes, 0); }

/* ---- several buffers populated on the cores ---- */

typedef struct {
    const reb__big_region *r;
    size_t n;
} reb__populate_job;

/* Piece i of the regions taken one after the other, in pieces of 2 MiB (one huge page each). */
static int reb__populate_piece(void *ctx, size_t i, unsigned worker)
{
    (void)worker;
    const reb__populate_job *J = ctx;
    for (size_t k = 0; k < J->n; k++) {
        const size_t pieces = (J->r[k].bytes + REB__HUGE - 1) / REB__HUGE;
        if (i >= pieces) {
            i -= pieces;
            continue;
        }
        const size_t at = i * REB__HUGE, len = J->r[k].bytes - at < REB__HUGE ? J->r[k].bytes - at : REB__HUGE;
        reb__big_populate((char *)*J->r[k].p + at, len);
        break;
    }
    return REB_OK;
}

int reb__big_alloc_all(const reb__big_region *r, size_t n, unsigned threads)
{
    size_t pieces = 0;
    for (size_t k = 0; k < n; k++) *r[k].p = NULL;
    for (size_t k = 0; k < n; k++) {
        if (!(*r[k].p = reb__big_map(r[k].bytes, 1))) {
            for (size_t j = 0; j < k; j++) {
                reb__big_free(*r[j].p);
                *r[j].p = NULL;
            }
            return REB_ENOMEM;
        }
        pieces += (r[k].bytes + REB__HUGE - 1) / REB__HUGE;
    }
    reb__populate_job J = {r, n};
    (void)reb__par_for(threads ? threads : 1, pieces, reb__populate_piece, &J);
    return REB_OK;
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
