/* sampling.h - bin accumulators along y, filled during a run (public;
 * box.h says which headers are public).
 *
 * The box is cut into n_bins slabs of width h = L / n_bins along y; bin k is
 * [k h, (k+1) h). Every sample adds, per bin:
 *   COUNT  number of disk centres in the bin
 *   VX     sum of v_x of those disks
 *   FX     sum of their net contact forces F_x = eta (v_x - u(y_i)): the drag
 *   AREA   disk area inside the bin (exact circular segments; a disk spans
 *          several bins and wraps around y = 0 / L)
 *   SXX, SXY, SYY  virial stress times the bin area L h (DESIGN.md signs):
 *          each pair's contribution is split along its segment r_j -> r_i
 *          between the bins it crosses, in proportion to the y-extent in each
 *          (Irving-Kirkwood), so summing over bins gives the global virial
 *   MOP    method of planes at the lower edge y = k h of bin k: L sigma_xy(k h)
 *          = -sum over pairs whose segment crosses the plane of f_ij,x sgn(y_ij)
 * and the global observables of the sample to a time series.
 *
 * Identity for one configuration: MOP[k+1] - MOP[k] = FX[k], the slab
 * momentum balance, to rounding (FX and MOP sum the same pair forces, FX per
 * disk and MOP per plane).
 * Sums are taken in fixed chunks of disks, so results do not depend on the
 * thread count.
 */
#ifndef PK_SAMPLING_H
#define PK_SAMPLING_H

#include <stddef.h>

#include "box.h"
#include "neighbors.h"
#include "particles.h"

enum pk_bin_quantity {
    PK_BIN_COUNT, PK_BIN_VX, PK_BIN_FX, PK_BIN_AREA,
    PK_BIN_SXX, PK_BIN_SXY, PK_BIN_SYY, PK_BIN_MOP,
    PK_BIN_NQ
};

enum pk_series_quantity {
    PK_SERIES_STEP, PK_SERIES_SXX, PK_SERIES_SXY, PK_SERIES_SYY,
    PK_SERIES_ENERGY, PK_SERIES_CONTACTS, PK_SERIES_NQ
};

typedef struct pk_sampler pk_sampler;

/* A sampler with 1 <= n_bins <= PK_SAMPLER_MAX_BINS bins for a box of
 * length L > 0 (finite) and room for series_cap >= 0 rows of PK_SERIES_NQ
 * values, into *out. Returns PK_ERR_ARG for bins or L out of range (or a
 * NULL out), PK_ERR_ALLOC when the bins and rows, (n_bins PK_BIN_NQ +
 * series_cap PK_SERIES_NQ) doubles, cannot be allocated; *out is then NULL.
 * Destroy with pk_sampler_destroy (NULL is allowed). */
#define PK_SAMPLER_MAX_BINS (1u << 29)
int pk_sampler_create(size_t n_bins, double L, size_t series_cap, pk_sampler **out);
void pk_sampler_destroy(pk_sampler *s);

/* A pk_sample_fn (ctx is the pk_sampler): one sample of p's positions, the
 * list (valid for them, with their pair forces), and the velocities v_x and
 * contact forces F_x of the same step; 'step' labels its series row. */
int pk_sampler_accumulate(void *ctx, long step, const pk_particles *p, const pk_box *box,
                          const pk_nlist *nl, const double *vx, const double *force_x);

/* One sample of a configuration outside a run, with the velocities v_x
 * given for it: its contact forces are computed into force_x, force_y
 * (scratch, length p->n) from the list (valid for p's positions), then
 * accumulated as pk_sampler_accumulate. n = 0 adds no sample. */
int pk_sampler_sample(pk_sampler *s, long step, const pk_particles *p, const pk_box *box,
                      const pk_nlist *nl, const double *vx, double *force_x, double *force_y);

/* Copy out the accumulated bins (n_bins * PK_BIN_NQ, bin-major), the number
 * of samples, and the series rows (*rows <= series_cap; *overflow counts rows
 * that did not fit). */
void pk_sampler_read(const pk_sampler *s, double *bins, long *n_samples,
                     double *series, size_t *rows, size_t *overflow);
/* Zero bins and series. */
void pk_sampler_reset(pk_sampler *s);

#endif
