/* contacts.h - harmonic disk contacts: forces, energy, virial stress (public;
 * box.h says which headers are public).
 *
 * Pair force on i from j: f_ij = k (Ri + Rj - r_ij) n_ij for r_ij < Ri + Rj,
 * n_ij = r_ij / |r_ij|, r_ij = r_i - r_j (nearest Lees-Edwards image), k = 1.
 * Energy U = sum_{i<j} (Ri + Rj - r_ij)^2 / 2.
 * Stress (DESIGN.md section 2; area L^2):
 *   sigma_xy = -(1/L^2) sum_{i<j} f_ij,x y_ij   (Cauchy sign, > 0 under gdot > 0)
 *   sigma_xx = +(1/L^2) sum_{i<j} f_ij,x x_ij   (pressure-like, > 0)
 *   sigma_yy = +(1/L^2) sum_{i<j} f_ij,y y_ij   (pressure-like, > 0)
 */
#ifndef PK_CONTACTS_H
#define PK_CONTACTS_H

#include "box.h"
#include "neighbors.h"
#include "particles.h"

typedef struct pk_observables {
    double energy;
    double sigma_xx, sigma_xy, sigma_yy;
    long n_contacts;     /* pairs i<j with r_ij < Ri + Rj */
    double max_force;    /* max_i |F_i| */
} pk_observables;

/* Net contact force on every disk (fx, fy: length p->n, caller-owned) from a
 * list valid for the current positions; obs (may be NULL) gets the
 * observables. Sums are bit-identical for any thread count. */
int pk_contact_forces(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
                      double *fx, double *fy, pk_observables *obs);

/* Per-pair force magnitudes for drawing force chains: for every contact i<j
 * (in tag order of i then list order), writes i, j (storage indices) and
 * the overlap k (Ri+Rj-r). Arrays of capacity cap; *count gets the number
 * of contacts (which may exceed cap: then only cap are written). */
int pk_contact_list(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
                    int32_t *pi, int32_t *pj, double *overlap, size_t cap,
                    size_t *count);

#endif
