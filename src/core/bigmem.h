/* Large work buffers (records of millions of samples): mapped at once, backed by transparent huge
 * pages where the kernel offers them, and populated in one call. Private, not installed.
 *
 * Why: on the project machine (a paravirtualised VM) the first write to each 4 KiB page of fresh
 * memory costs some 4-7 ms per MiB, 40-140 times a memset of the same bytes (measured); a region
 * advised MADV_HUGEPAGE and populated with MADV_POPULATE_WRITE costs about 0.1 ms per MiB. Both
 * advices are hints: where they are refused (another kernel, THP off) the memory is faulted in on
 * first use as usual. The contents are zero (fresh anonymous memory).
 *
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_BIGMEM_H
#define REB_BIGMEM_H

#include <stddef.h>

/* bytes (> 0) of memory aligned to 2 MiB, or NULL with the message set. Free with reb__big_free. */
void *reb__big_alloc(size_t bytes);
/* Accepts NULL. */
void reb__big_free(void *p);

/* Several buffers of reb__big_alloc at once (*r[k].p of r[k].bytes > 0 each), populated on up to
 * `threads` threads (reb__par_for, 2 MiB at a time: a bound pool's workers), so that faulting in
 * the fresh memory is spread over the cores instead of one thread's serial part. REB_OK, or
 * REB_ENOMEM with the message set and every *r[k].p NULL. */
typedef struct {
    void **p;
    size_t bytes;
} reb__big_region;
int reb__big_alloc_all(const reb__big_region *r, size_t n, unsigned threads);

/* n x size bytes from malloc (free with free(), so they can be handed to the caller as any array the
 * library returns), or NULL with the message set. A block of 4 MiB or more - a whole record read
 * from a file - is 2 MiB-aligned (posix_memalign), advised MADV_HUGEPAGE and populated at once,
 * the same saving as reb__big_alloc for the memory the io readers fill (a 60 s record's 12 MB
 * inputs were faulted in 4 KiB pages before: some 5 % of the analysis' CPU). */
void *reb__big_malloc_array(size_t n, size_t size);

#endif
