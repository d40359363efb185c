/* fastmath.h - a vectorisable sine accurate to ~1e-16 absolute.
 *
 * libm's sin() is a scalar call that blocks vectorisation of the update
 * loop. Here: reduce theta to r in [-pi, pi] by Cody-Waite subtraction of
 * k * 2 pi (2 pi split so k * C1 is exact for |k| < 2^29), fold r into
 * [-pi/2, pi/2] by sin(pi - r) = sin(r), then a degree-21 Taylor polynomial
 * whose truncation error is below 1.3e-18 on that interval. Valid for
 * |theta| < 2^28.
 */
#ifndef PK_FASTMATH_H
#define PK_FASTMATH_H

#include "box.h"

static inline double pk_sin(double theta)
{
    const double inv_two_pi = 0.15915494309189535;
    const double c1 = 6.2831854820251465;          /* 2 pi to 24 bits */
    const double c2 = -1.748455600074497e-07;      /* 2 pi - c1 */
    const double c3 = -1.0687562935444062e-23;     /* 2 pi - c1 - c2 */
    const double pi_hi = 3.141592653589793, pi_lo = 1.2246467991473532e-16;
    double k = pk_nearest(theta * inv_two_pi);
    double r = ((theta - k * c1) - k * c2) - k * c3;
    /* fold into [-pi/2, pi/2] */
    if (r > 0.5 * pi_hi) r = (pi_hi - r) + pi_lo;
    if (r < -0.5 * pi_hi) r = (-pi_hi - r) - pi_lo;
    double r2 = r * r;
    double s = 1.0 / 51090942171709440000.0;       /* 1/21! */
    s = s * r2 - 1.0 / 121645100408832000.0;       /* 1/19! */
    s = s * r2 + 1.0 / 355687428096000.0;          /* 1/17! */
    s = s * r2 - 1.0 / 1307674368000.0;            /* 1/15! */
    s = s * r2 + 1.0 / 6227020800.0;               /* 1/13! */
    s = s * r2 - 1.0 / 39916800.0;                 /* 1/11! */
    s = s * r2 + 1.0 / 362880.0;                   /* 1/9! */
    s = s * r2 - 1.0 / 5040.0;                     /* 1/7! */
    s = s * r2 + 1.0 / 120.0;                      /* 1/5! */
    s = s * r2 - 1.0 / 6.0;                        /* 1/3! */
    return r + r * r2 * s;
}

#endif
