/*
 * spectral_alloc.c — the large working arrays of the spectral stage (Krylov basis,
 * block-solve workspace): 64-byte aligned (whole cache lines, aligned vector loads).
 *
 * Transparent huge pages were tried (posix_memalign to 2 MB + madvise(MADV_HUGEPAGE)):
 * faulting in 200 MB then takes 33 ms instead of ~95 ms, but whenever the kernel has no
 * free huge page it compacts memory synchronously first, and the same 200 MB took 500 ms.
 * A daemon that fragments memory over days would hit that often, so plain pages it is:
 * slower on average, never that slow.
 */
#include "spectral.h"

#include <stdlib.h>

void *swkdd_alloc_big(size_t n, size_t size)
{
    if (size && n > (size_t)-1 / size)
        return NULL;
    size_t bytes = n * size > 0 ? n * size : 1;
    if (bytes > (size_t)-1 - 63)
        return NULL;
    return aligned_alloc(64, (bytes + 63) / 64 * 64);
}
