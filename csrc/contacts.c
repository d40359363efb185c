/* contacts.c - see contacts.h: the forces are the force kernel's
 * (forces.c), the observables each pair's once from the pair kernel. */
#include <stdlib.h>
#include <string.h>

#include "contacts_internal.h"
#include "fastmath_internal.h"
#include "forces_internal.h"
#include "pair_internal.h"
#include "parallel_internal.h"
#include "status.h"

enum { OBS_ENERGY, OBS_SXX, OBS_SXY, OBS_SYY, OBS_CONTACTS, OBS_COUNT };

int pk_contact_observables_(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
                            pk_observables *obs)
{
    const size_t n = p->n, nchunk = pk_n_chunks(n);
    const pk_half *h = pk_nlist_half_(nl);
    const double *x = p->x, *y = p->y;
    const double L = box->L, inv_L = 1.0 / L, off = box->offset;
    double *partial = calloc(nchunk * OBS_COUNT + 1, sizeof *partial);
    if (!partial) return PK_ERR_ALLOC;
    #pragma omp parallel for schedule(static) if(n >= PK_PARALLEL_MIN)
    for (size_t c = 0; c < nchunk; c++) {
        double acc[OBS_COUNT] = {0};
        const size_t c0 = c * PK_CHUNK, c1 = c0 + PK_CHUNK < n ? c0 + PK_CHUNK : n;
        /* PK_CHUNK is a multiple of PK_HALF_BLOCK: the chunk's owners by block */
        for (size_t b0 = c0; b0 < c1; b0 += PK_HALF_BLOCK) {
            const size_t b1 = b0 + PK_HALF_BLOCK < c1 ? b0 + PK_HALF_BLOCK : c1;
            for (int32_t e = h->ustart[b0]; e < h->ustart[b1]; e++) {
                const size_t i = b0 + h->ui[e], j = (size_t)h->uj[e];
                double dx, dy, fr;
                const double ov = pk_pair(x[i], y[i], h->usig[e], x[j], y[j], 0.0, L, inv_L,
                                          off, &dx, &dy, &fr);
                if (ov > 0.0) {
                    acc[OBS_ENERGY] += 0.5 * ov * ov;
                    acc[OBS_SXX] += fr * dx * dx;
                    acc[OBS_SXY] -= fr * dx * dy;
                    acc[OBS_SYY] += fr * dy * dy;
                    acc[OBS_CONTACTS] += 1.0;
                }
            }
        }
        memcpy(partial + c * OBS_COUNT, acc, sizeof acc);
    }
    double tot[OBS_COUNT] = {0};
    for (size_t c = 0; c < nchunk; c++)
        for (int q = 0; q < OBS_COUNT; q++) tot[q] += partial[c * OBS_COUNT + q];
    free(partial);
    const double inv_area = inv_L * inv_L;
    obs->energy = tot[OBS_ENERGY];
    obs->sigma_xx = tot[OBS_SXX] * inv_area;
    obs->sigma_xy = tot[OBS_SXY] * inv_area;
    obs->sigma_yy = tot[OBS_SYY] * inv_area;
    obs->n_contacts = (long)tot[OBS_CONTACTS];
    return PK_OK;
}

/* max_i |F_i|^2 (a NaN if any force is NaN: order bits, fastmath_internal.h) */
static double max_force2(size_t n, const double *fx, const double *fy)
{
    int64_t m = 0;
    #pragma omp parallel for schedule(static) reduction(max:m) if(n >= PK_PARALLEL_MIN)
    for (size_t i = 0; i < n; i++) {
        const int64_t b = pk_order_bits(fx[i] * fx[i] + fy[i] * fy[i]);
        m = b > m ? b : m;
    }
    return pk_from_order_bits(m);
}

int pk_contact_forces(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
                      double *fx, double *fy, pk_observables *obs)
{
    if (!p || !box || !nl || (p->n > 0 && (!fx || !fy))) return PK_ERR_ARG;
    size_t n = p->n;
    if (n == 0) {
        if (obs) memset(obs, 0, sizeof *obs);
        return PK_OK;
    }
    if (!pk_nlist_start(nl)) return PK_ERR_ARG; /* the list was never built */
    int st = pk_forces_(p, box, nl, fx, fy);
    if (st) return st;
    if (obs && (st = pk_contact_observables_(p, box, nl, obs))) return st;
    const double fmax2 = max_force2(n, fx, fy);
    if (obs) obs->max_force = sqrt(fmax2);
    if (!(fmax2 == fmax2) || isinf(fmax2)) return PK_ERR_NONFINITE;
    return PK_OK;
}

int pk_contact_list(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
                    int32_t *pi, int32_t *pj, double *overlap, size_t cap,
                    size_t *count)
{
    if (!p || !box || !nl || !count) return PK_ERR_ARG;
    size_t m = 0;
    if (p->n > 0) {
        const int32_t *start = pk_nlist_start(nl);
        const pk_half *h = pk_nlist_half_(nl);
        double L = box->L, inv_L = 1.0 / L;
        for (size_t i = 0; i < p->n; i++) {
            for (int32_t k = start[i]; k < start[i + 1]; k++) {
                int32_t j = pk_half_partner(h, h->slot[k]);
                if (p->tag[j] < p->tag[i]) continue;
                double dx, dy, fr;
                double ov = pk_pair(p->x[i], p->y[i], p->radius[i], p->x[j], p->y[j],
                                    p->radius[j], L, inv_L, box->offset, &dx, &dy, &fr);
                if (ov <= 0.0) continue;
                if (m < cap) { pi[m] = (int32_t)i; pj[m] = j; overlap[m] = ov; }
                m++;
            }
        }
    }
    *count = m;
    return PK_OK;
}
