/* contacts.c - see contacts.h. */
#include <stdlib.h>
#include <string.h>

#include "contacts.h"
#include "fastmath.h"
#include "pair.h"
#include "parallel.h"
#include "status.h"

enum { OBS_ENERGY, OBS_SXX, OBS_SXY, OBS_SYY, OBS_CONTACTS, OBS_COUNT };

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
    const int32_t *start = pk_nlist_start(nl);
    const pk_half *h = pk_nlist_half_(nl);
    const double *x = p->x, *y = p->y, *rad = p->radius;
    double L = box->L, inv_L = 1.0 / L, off = box->offset;
    size_t nchunk = pk_n_chunks(n);
    double *partial = calloc(nchunk * OBS_COUNT, sizeof *partial);
    if (!partial) return PK_ERR_ALLOC;
    /* order bits (fastmath.h): a NaN force stays the maximum */
    int64_t fmax_bits = 0;

    #pragma omp parallel for schedule(static) reduction(max:fmax_bits) if(n >= PK_PARALLEL_MIN)
    for (size_t c = 0; c < nchunk; c++) {
        double acc[OBS_COUNT] = {0};
        size_t end = (c + 1) * PK_CHUNK < n ? (c + 1) * PK_CHUNK : n;
        for (size_t i = c * PK_CHUNK; i < end; i++) {
            double sx = 0.0, sy = 0.0;
            for (int32_t k = start[i]; k < start[i + 1]; k++) {
                int32_t j = pk_half_partner(h, h->slot[k]);
                double dx, dy, fr;
                double ov = pk_pair(x[i], y[i], rad[i], x[j], y[j], rad[j],
                                    L, inv_L, off, &dx, &dy, &fr);
                sx += fr * dx;
                sy += fr * dy;
                if (ov > 0.0) {
                    /* each pair is seen from both disks: half each */
                    acc[OBS_ENERGY] += 0.25 * ov * ov;
                    acc[OBS_SXX] += 0.5 * fr * dx * dx;
                    acc[OBS_SXY] -= 0.5 * fr * dx * dy;
                    acc[OBS_SYY] += 0.5 * fr * dy * dy;
                    acc[OBS_CONTACTS] += 0.5;
                }
            }
            fx[i] = sx;
            fy[i] = sy;
            double f2 = sx * sx + sy * sy;
            const int64_t b2 = pk_order_bits(f2);
            fmax_bits = b2 > fmax_bits ? b2 : fmax_bits;
        }
        memcpy(partial + c * OBS_COUNT, acc, sizeof acc);
    }
    const double fmax2 = pk_from_order_bits(fmax_bits);
    if (obs) {
        double tot[OBS_COUNT] = {0};
        for (size_t c = 0; c < nchunk; c++)
            for (int q = 0; q < OBS_COUNT; q++) tot[q] += partial[c * OBS_COUNT + q];
        double inv_area = inv_L * inv_L;
        obs->energy = tot[OBS_ENERGY];
        obs->sigma_xx = tot[OBS_SXX] * inv_area;
        obs->sigma_xy = tot[OBS_SXY] * inv_area;
        obs->sigma_yy = tot[OBS_SYY] * inv_area;
        obs->n_contacts = (long)(tot[OBS_CONTACTS] + 0.25);
        obs->max_force = sqrt(fmax2);
    }
    free(partial);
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
