/* particles.h - the disk arrays the core works on (structure of arrays) (public;
 * box.h says which headers are public).
 *
 * All arrays are owned by the caller and have length n. The core keeps no
 * pointer to them after a call returns. The neighbour-list build reorders
 * disks along the cell order for cache locality and permutes every array
 * here (and the extra arrays it is given) accordingly; tag[i] is the
 * caller's original index of the disk now stored at i.
 */
#ifndef PK_PARTICLES_H
#define PK_PARTICLES_H

#include <stddef.h>
#include <stdint.h>

typedef struct pk_particles {
    size_t n;
    double *x, *y;     /* positions, wrapped into [0, L) */
    double *radius;    /* > 0 */
    int32_t *tag;      /* a permutation of 0 .. n-1 */
} pk_particles;

#endif
