/* parallel.h - the core's OpenMP thread count (public; the helpers its loops
 * use are in parallel_internal.h). */
#ifndef PK_PARALLEL_H
#define PK_PARALLEL_H

/* Set / get the number of OpenMP threads used by the core (1 without OpenMP). */
void pk_set_num_threads(int n);
int pk_get_num_threads(void);
/* 1 when the core was compiled with OpenMP. */
int pk_have_openmp(void);

#endif
