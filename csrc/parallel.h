/* parallel.h - OpenMP helpers with a serial fallback.
 *
 * Sums over disks are taken in fixed chunks of PK_CHUNK disks whose partial
 * sums are added in chunk order, so a reduction gives the same bits for any
 * thread count.
 */
#ifndef PK_PARALLEL_H
#define PK_PARALLEL_H

#include <stddef.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#define PK_CHUNK 1024

/* Smaller systems run their loops on one thread: a fork/join costs more than
 * the work, and on a machine whose cores are shared a descheduled thread
 * would stall every step. Results do not depend on it (see above). */
#define PK_PARALLEL_MIN 4096

static inline size_t pk_n_chunks(size_t n) { return (n + PK_CHUNK - 1) / PK_CHUNK; }

/* Set / get the number of OpenMP threads used by the core (1 without OpenMP). */
void pk_set_num_threads(int n);
int pk_get_num_threads(void);
/* 1 when the core was compiled with OpenMP. */
int pk_have_openmp(void);

#endif
