/* pair_internal.h - the harmonic pair kernel, the one place a pair force is
 * computed (forces.c, contacts.c); core-internal. */
#ifndef PK_PAIR_INTERNAL_H
#define PK_PAIR_INTERNAL_H

#include "box_internal.h"
#include "simd_internal.h"

/* Separation (dx, dy) = r_i - r_j to the nearest image and the force factor
 * fr = k (Ri + Rj - r) / r for overlapping pairs, 0 otherwise, so that
 * f_ij = fr * (dx, dy). Returns the overlap (<= 0 when not in contact). */
static inline double pk_pair(double xi, double yi, double ri, double xj,
                             double yj, double rj, double L, double inv_L,
                             double offset, double *dx, double *dy, double *fr)
{
    *dx = xi - xj;
    *dy = yi - yj;
    pk_min_image(dx, dy, L, inv_L, offset);
    /* branch-free: whether a listed pair touches is unpredictable, and a
     * mispredicted branch costs more than the sqrt and division. touching is
     * a select on doubles (not an int conversion) so that the loops calling
     * this vectorise with one division per pair. */
    double r = sqrt(*dx * *dx + *dy * *dy);
    double overlap = (ri + rj) - r;
    double touching = (overlap > 0.0) & (r > 0.0) ? 1.0 : 0.0;
    *fr = touching * (overlap / (r + (1.0 - touching)));
    return overlap;
}

#endif
