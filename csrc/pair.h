/* pair.h - the harmonic pair kernel shared by forces, dynamics and samplers. */
#ifndef PK_PAIR_H
#define PK_PAIR_H

#include "box.h"

/* Core-internal: hot loops are compiled twice, for AVX2 and for the baseline,
 * and picked at load time (ifunc). Both give the same bits: the build keeps
 * floating-point contraction off (-std=c99 / -ffp-contract=off), and the
 * SIMD loops do each disk's and pair's arithmetic in the scalar order. */
#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && defined(__has_attribute)
#if __has_attribute(target_clones) && !defined(PK_NO_CLONES)
#define PK_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef PK_SIMD_CLONES
#define PK_SIMD_CLONES
#endif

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
