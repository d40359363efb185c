/* skin.c - when a list is stale (the displacement criterion of
 * neighbors.h), the adaptive skin, and pk_nlist_update, which rebuilds a
 * stale list as the run loop would. */
#include <stdint.h>

#include "fastmath_internal.h"
#include "neighbors_internal.h"
#include "parallel_internal.h"
#include "status.h"

void pk_nlist_adapt_skin_(pk_nlist *nl, double dt, int stale)
{
    if (!nl->adaptive || stale != PK_STALE_SKIN) return;
    const double skin = nl->built_skin, lived = nl->time / dt; /* steps on this list */
    double next = lived >= 1.0 ? sqrt(PK_SKIN_COST_RATIO * skin / lived) : 2.0 * skin;
    next = next > 2.0 * skin ? 2.0 * skin : next;
    nl->skin = next < PK_SKIN_MIN ? PK_SKIN_MIN : next > PK_SKIN_MAX ? PK_SKIN_MAX : next;
}

double pk_nlist_strain(const pk_nlist *nl, double offset)
{
    const double L = nl->L_ref;
    double d_off = offset - nl->offset_ref;
    d_off -= L * pk_nearest(d_off / L);
    return d_off / L;
}

int pk_nlist_stale(const pk_nlist *nl, double disp2, double strain, double advection)
{
    const double g = fabs(strain);
    const double stretch = sqrt(1.0 + 0.25 * g * g) + 0.5 * g - 1.0;
    if (!(disp2 == disp2) || g >= 0.25) return PK_STALE_BOUND;
    return 2.0 * sqrt(disp2) + nl->sigma_max * (stretch + advection) >= nl->built_skin
         ? PK_STALE_SKIN : 0;
}

double pk_nlist_time(const pk_nlist *nl) { return nl->time; }
void pk_nlist_advance_(pk_nlist *nl, double dt) { nl->time += dt; }

/* Largest squared displacement since the last build, less a_i = g y_i + T u_i
 * with u_i = A sin(q y_i): the run loop's (dynamics.c) bits for the same flow. */
static double max_displacement2(const pk_nlist *nl, const pk_particles *p, const pk_box *box,
                                double amplitude, double q)
{
    const double L = box->L, inv_L = 1.0 / L, g = pk_nlist_strain(nl, box->offset);
    int64_t m = 0;
    #pragma omp parallel for schedule(static) reduction(max:m)
    for (size_t i = 0; i < p->n; i++) {
        const double yi = p->y[i];
        const double u = amplitude != 0.0 ? pk_kolmogorov_u(amplitude, q, yi) : 0.0;
        const double ax = pk_list_affine_x(g, yi, nl->time, u);
        const int64_t d2 = pk_order_bits(pk_list_displacement2(
            p->x[i], yi, nl->xref[i], nl->yref[i], ax, L, inv_L, nl->offset_ref));
        m = d2 > m ? d2 : m;
    }
    return pk_from_order_bits(m); /* a NaN if any is NaN */
}

int pk_nlist_update(pk_nlist *nl, pk_particles *p, const pk_box *box, double amplitude,
                    double q, double dt, double **extra, int n_extra, int *rebuilt)
{
    if (!nl || !p || !box || !isfinite(amplitude) || !isfinite(q) || !(dt >= 0.0)
        || !isfinite(dt))
        return PK_ERR_ARG;
    int need = !pk_nlist_built_for_(nl, p, box);
    if (!need) {
        const int stale = pk_nlist_stale(nl, max_displacement2(nl, p, box, amplitude, q),
                                         pk_nlist_strain(nl, box->offset),
                                         nl->time * fabs(amplitude * q));
        if (stale && dt > 0.0) pk_nlist_adapt_skin_(nl, dt, stale);
        need = stale != 0;
    }
    return pk_nlist_rebuild_if_(need, nl, p, box, extra, n_extra, rebuilt);
}

