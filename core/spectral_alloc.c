/*
 * spectral_alloc.c — the large working arrays of the spectral stage (Krylov basis, its
 * float copy, block-solve workspace): 2 MB-aligned, with transparent huge pages
 * requested.
 *
 * Why: a 50k-vertex solve touches ~300 MB of fresh memory, and the orthogonalisation and
 * the supernodal solves walk it with little reuse. With 4 kB pages the kernel takes
 * ~75,000 page faults for it (about a tenth of the CPU time, measured with perf) and the
 * TLB misses on every scattered row; 2 MB pages remove nearly all of both. madvise is
 * only a hint: where huge pages are unavailable nothing changes but the speed.
 */
#include "spectral.h"

#include <stdlib.h>
#include <sys/mman.h>

#define HUGE_PAGE ((size_t)2 << 20)

void *swkdd_alloc_big(size_t n, size_t size)
{
    if (size && n > (size_t)-1 / size)
        return NULL;
    size_t bytes = n * size > 0 ? n * size : 1;
    if (bytes < 2 * HUGE_PAGE)
        return aligned_alloc(64, (bytes + 63) / 64 * 64);
    void *p = NULL;
    if (posix_memalign(&p, HUGE_PAGE, bytes) != 0)
        return NULL;
#ifdef MADV_HUGEPAGE
    madvise(p, bytes / HUGE_PAGE * HUGE_PAGE, MADV_HUGEPAGE);
#endif
    return p;
}
