/* pair.h - the harmonic pair kernel shared by forces, dynamics and samplers. */
#ifndef PK_PAIR_H
#define PK_PAIR_H

#include "box.h"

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
    double r2 = *dx * *dx + *dy * *dy, s = ri + rj;
    double overlap = -1.0, f = 0.0;
    if (r2 < s * s && r2 > 0.0) {
        double r = sqrt(r2);
        overlap = s - r;
        f = overlap / r;
    }
    *fr = f;
    return overlap;
}

#endif
