/* fastmath_internal.h - a vectorisable sine accurate to ~1e-16 absolute, and
 * vectorisable maxima; core-internal.
 *
 * libm's sin() is a scalar call that blocks vectorisation of the loops
 * using it. pk_sin: reduce theta to r in [-pi, pi] by Cody-Waite subtraction
 * of k * 2 pi (2 pi split so k * C1 is exact for |k| < 2^29), fold r into
 * [-pi/2, pi/2] by sin(pi - r) = sin(r), then a degree-21 Taylor polynomial
 * whose truncation error is below 1.3e-18 on that interval. Valid for
 * |theta| < 2^28.
 */
#ifndef PK_FASTMATH_INTERNAL_H
#define PK_FASTMATH_INTERNAL_H

#include <stdint.h>
#include <string.h>

#include "box_internal.h"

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
    /* (sin r - r) / r^3 as a polynomial in z = r^2, evaluated by Estrin's
     * scheme: a dependency chain of 5 multiply-adds instead of Horner's 10,
     * so the loops calling this are not bound by latency */
    const double z = r * r, z2 = z * z, z4 = z2 * z2, z8 = z4 * z4;
    const double a0 = -1.0 / 6.0 + z * (1.0 / 120.0);                  /* 1/3!, 1/5! */
    const double a1 = -1.0 / 5040.0 + z * (1.0 / 362880.0);            /* 1/7!, 1/9! */
    const double a2 = -1.0 / 39916800.0 + z * (1.0 / 6227020800.0);    /* 1/11!, 1/13! */
    const double a3 = -1.0 / 1307674368000.0 + z * (1.0 / 355687428096000.0);
    const double a4 = -1.0 / 121645100408832000.0 + z * (1.0 / 51090942171709440000.0);
    const double s = (a0 + z2 * a1) + z4 * (a2 + z2 * a3) + z8 * a4;
    return r + r * z * s;
}

/* The Kolmogorov flow u(y) = A sin(q y), spelled once: the run loop's steps
 * (dynamics.c) and pk_nlist_update's list check (skin.c) must agree on
 * it bit for bit, or a look between runs rebuilds a list a run would keep. */
static inline double pk_kolmogorov_u(double amplitude, double q, double y)
{
    return amplitude * pk_sin(q * y);
}

/* Maxima of non-negative doubles as integer maxima of their bits with the
 * sign cleared: the order is that of the values, NaNs rank above +inf (so
 * one NaN makes the maximum a NaN), and unlike IEEE max reductions gcc
 * vectorises it. */
static inline int64_t pk_order_bits(double v)
{
    int64_t b;
    memcpy(&b, &v, sizeof b);
    return b & INT64_MAX;
}

static inline double pk_from_order_bits(int64_t b)
{
    double v;
    memcpy(&v, &b, sizeof v);
    return v;
}

#endif
