/* box_internal.h - minimum image and wraps of the box (box.h); core-internal.
 *
 * pk_min_image turns r_i - r_j into the separation to the nearest image of j.
 * It is a pure function of the wrapped coordinates, so a pair's separation does
 * not depend on when or how the neighbour list was built: this is what makes
 * runs bit-reproducible across thread counts, rebuild times and restarts.
 */
#ifndef PK_BOX_INTERNAL_H
#define PK_BOX_INTERNAL_H

#include <math.h>

#include "box.h"

/* Round to the nearest integer (ties to even) for |v| < 2^51 without libm:
 * SSE2 has no rounding instruction and this form vectorises. Relies on the
 * compiler not reassociating floating point (no -ffast-math). */
static inline double pk_nearest(double v)
{
    const double magic = 6755399441055744.0; /* 1.5 * 2^52 */
    return (v + magic) - magic;
}

/* In: raw separation (dx, dy) = r_i - r_j of wrapped positions.
 * Out: separation to the nearest Lees-Edwards image. */
static inline void pk_min_image(double *dx, double *dy, double L, double inv_L,
                                double offset)
{
    double iy = pk_nearest(*dy * inv_L);
    *dy -= iy * L;
    double sx = *dx - iy * offset;
    *dx = sx - L * pk_nearest(sx * inv_L);
}

/* Wrap a position back into the box after a displacement of less than L.
 * Crossing the top or bottom edge shifts x by the Lees-Edwards offset; x may
 * then be up to 1.5 L out. Selects, not branches, so update loops vectorise;
 * the order matters for -tiny + L == L, which the second x test maps to 0. */
static inline void pk_wrap(double *x, double *y, double L, double offset)
{
    double xo = *x, yo = *y;
    const int below = yo < 0.0;
    yo = below ? yo + L : yo;
    xo = below ? xo + offset : xo;
    const int above = yo >= L;
    yo = above ? yo - L : yo;
    xo = above ? xo - offset : xo;
    xo = xo < 0.0 ? xo + L : xo;
    xo = xo < 0.0 ? xo + L : xo;
    xo = xo >= L ? xo - L : xo;
    xo = xo >= L ? xo - L : xo;
    *x = xo;
    *y = yo;
}

/* Move a disk from (x, y) by (dx, dy) into the box: (*xo, *yo). */
static inline void pk_move(double x, double y, double dx, double dy, double L,
                           double offset, double *xo, double *yo)
{
    double xn = x + dx, yn = y + dy;
    pk_wrap(&xn, &yn, L, offset);
    *xo = xn;
    *yo = yn;
}

#endif
