/* forces_internal.h - the force kernel (forces.c); core-internal.
 *
 * Each thread takes a contiguous range [s, e) of whole blocks of
 * PK_HALF_BLOCK disks. Pairs are computed once (by the owner, the smaller
 * storage index) into the half list's fxy; each disk's force is then the sum
 * of its row's slots in the list (tag) order, which gives exactly the bits of
 * the full-list sum. Within a range the work goes block by block (pairs
 * owned by the block, then the block's sums: its rows only need pairs owned
 * by this or earlier blocks), so the pair forces are still in cache when
 * summed. Pairs of the range that other threads' rows read are computed
 * first, before a barrier (pk_force_share_).
 */
#ifndef PK_FORCES_INTERNAL_H
#define PK_FORCES_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "neighbors_internal.h"
#include "particles.h"

/* Inside a parallel region (every thread calls it): this thread's range
 * [*s, *e) of whole blocks, split as [s, head) [head, tail) [tail, e); the
 * pairs owned by [s, head) and [tail, e) are computed into fxy before a
 * barrier, those of [head, tail) are left to pk_block_forces_, block by
 * block. */
void pk_force_share_(size_t n, const pk_half *h, const double *x, const double *y,
                     double L, double inv_L, double off, size_t *s, size_t *e,
                     size_t *head, size_t *tail);

/* Pair forces owned by disks p0 .. pe (within the block b0 .. b1; p0 >= pe:
 * none), then the force sums of disks b0 .. b1 into sfx[i - b0], sfy[i - b0].
 * Compiled as PK_SIMD_CLONES (forces.c): the name is the ifunc the loader
 * resolves, so this declaration carries no clone attribute. */
void pk_block_forces_(size_t b0, size_t p0, size_t pe, size_t b1, const pk_half *h,
                      const int32_t *restrict start, const double *restrict x,
                      const double *restrict y, double L, double inv_L, double off,
                      double *restrict sfx, double *restrict sfy);

/* The net contact force on every disk (fx, fy: length p->n) from the half
 * list of a list valid for the current positions, in parallel; the pair
 * forces (pk_half fxy) are left as a run step leaves them for its sampler
 * and for the contact observables. */
int pk_forces_(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
               double *fx, double *fy);

#endif
