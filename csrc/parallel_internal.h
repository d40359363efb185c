/* parallel_internal.h - OpenMP helpers with a serial fallback; core-internal.
 *
 * Sums over disks are taken in fixed chunks of PK_CHUNK disks whose partial
 * sums are added in chunk order, so a reduction gives the same bits for any
 * thread count.
 */
#ifndef PK_PARALLEL_INTERNAL_H
#define PK_PARALLEL_INTERNAL_H

#include <stddef.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "parallel.h"

#define PK_CHUNK 1024

/* Smaller systems run their loops on one thread: a fork/join costs more than
 * the work, and on a machine whose cores are shared a descheduled thread
 * would stall every step. Results do not depend on it (see above). */
#define PK_PARALLEL_MIN 4096

static inline size_t pk_n_chunks(size_t n) { return (n + PK_CHUNK - 1) / PK_CHUNK; }

/* Inside a parallel region: this thread's contiguous share [*lo, *hi) of
 * 0 .. n, the shares in thread order (all of it without OpenMP); returns
 * the number of threads. */
static inline size_t pk_thread_share(size_t n, size_t *lo, size_t *hi)
{
#ifdef _OPENMP
    const size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
#else
    const size_t nt = 1, t = 0;
#endif
    *lo = n * t / nt;
    *hi = n * (t + 1) / nt;
    return nt;
}

#endif
