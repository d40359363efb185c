/* half_list.c - the half list (neighbors_internal.h, pk_half) derived from
 * the full rows at every build: what the force kernel (forces.c) reads. */
#include <stdint.h>

#include "neighbors_internal.h"
#include "status.h"

/* Derive the half list (pk_half) from the full list, turning the rows of
 * partners into rows of slots in place. */
int pk_half_list_build_(pk_nlist *nl, const pk_particles *p)
{
    size_t n = p->n;
    const int32_t *start = nl->start;
    int32_t *nbr = nl->nbr;
    if (n + 1 > nl->h_ncap) {
        if (pk_nlist_grow_(nl, (void **)&nl->h_ustart, n + 1, sizeof(int32_t))
            || pk_nlist_grow_(nl, (void **)&nl->h_pmax, n / PK_HALF_BLOCK + 1, sizeof(int32_t))
            || pk_nlist_grow_(nl, (void **)&nl->h_rperm, n + 1, sizeof(int32_t)))
            return PK_ERR_ALLOC;
        nl->h_ncap = n + 1;
    }
    int32_t *ustart = nl->h_ustart, *pmax = nl->h_pmax;
    ustart[0] = 0;
    #pragma omp parallel for schedule(static)
    for (size_t b0 = 0; b0 < n; b0 += PK_HALF_BLOCK) {
        const size_t b1 = b0 + PK_HALF_BLOCK < n ? b0 + PK_HALF_BLOCK : n;
        int32_t m = (int32_t)(b1 - 1);
        for (size_t i = b0; i < b1; i++) {
            int32_t c = 0;
            for (int32_t k = start[i]; k < start[i + 1]; k++) {
                c += nbr[k] > (int32_t)i;
                if (nbr[k] > m) m = nbr[k];
            }
            ustart[i + 1] = c;
        }
        pmax[b0 / PK_HALF_BLOCK] = m;
    }
    for (size_t i = 0; i < n; i++) ustart[i + 1] += ustart[i];
    size_t nh = (size_t)ustart[n];
    if (nh > (UINT32_MAX - PK_SLOT_NEGATED) / 16) return PK_ERR_TOO_MANY_PAIRS;
    if (nh > nl->h_cap || !nl->h_ui) {
        size_t cap = nh + nh / 4 + 16;
        if (pk_nlist_grow_(nl, (void **)&nl->h_ui, cap, sizeof(uint8_t))
            || pk_nlist_grow_(nl, (void **)&nl->h_uj, cap, sizeof(int32_t))
            || pk_nlist_grow_(nl, (void **)&nl->h_usig, cap, sizeof(double))
            || pk_nlist_grow_(nl, (void **)&nl->h_fxy, 2 * cap, sizeof(double)))
            return PK_ERR_ALLOC;
        nl->h_cap = cap;
    }
    uint8_t *ui = nl->h_ui;
    int32_t *uj = nl->h_uj;
    double *usig = nl->h_usig;
    const double *rad = p->radius;
    #pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; i++) {
        int32_t e = ustart[i];
        for (int32_t k = start[i]; k < start[i + 1]; k++) {
            int32_t j = nbr[k];
            if (j > (int32_t)i) {
                ui[e] = (uint8_t)(i % PK_HALF_BLOCK);
                uj[e] = j;
                usig[e] = rad[i] + rad[j];
                e++;
            }
        }
    }
    /* a row only reads its own partners and the owned pairs (uj), so each
     * row can be overwritten with its slots in parallel */
    uint32_t *slot = (uint32_t *)nbr;
    int asym = 0;
    #pragma omp parallel for schedule(static) reduction(|:asym)
    for (size_t i = 0; i < n; i++) {
        int32_t e = ustart[i];
        for (int32_t k = start[i]; k < start[i + 1]; k++) {
            int32_t j = nbr[k];
            if (j > (int32_t)i) {
                slot[k] = 16u * (uint32_t)e++;
            } else {
                /* the pair is owned by j: its index among j's owned pairs */
                int32_t ej = ustart[j];
                while (ej < ustart[j + 1] && uj[ej] != (int32_t)i) ej++;
                if (ej == ustart[j + 1]) asym = 1; /* cannot happen: the list is symmetric */
                slot[k] = 16u * (uint32_t)ej + PK_SLOT_NEGATED;
            }
        }
    }
    if (asym) return PK_ERR_ARG;
    int32_t *rperm = nl->h_rperm;
    #pragma omp parallel for schedule(static)
    for (size_t b0 = 0; b0 < n; b0 += PK_HALF_BLOCK) {
        size_t b1 = b0 + PK_HALF_BLOCK < n ? b0 + PK_HALF_BLOCK : n;
        /* counting sort by row length, lengths >= 31 in one class */
        int32_t count[33] = {0};
        for (size_t i = b0; i < b1; i++) {
            int32_t len = start[i + 1] - start[i];
            count[(len < 31 ? len : 31) + 1]++;
        }
        for (int c = 0; c < 32; c++) count[c + 1] += count[c];
        for (size_t i = b0; i < b1; i++) {
            int32_t len = start[i + 1] - start[i];
            rperm[b0 + (size_t)count[len < 31 ? len : 31]++] = (int32_t)i;
        }
    }
    nl->half.rperm = rperm;
    nl->half.nh = nh;
    nl->half.n = n;
    nl->half.ustart = ustart; nl->half.ui = ui; nl->half.uj = uj;
    nl->half.slot = slot; nl->half.pmax = pmax; nl->half.usig = usig;
    nl->half.fxy = nl->h_fxy;
    return PK_OK;
}

const pk_half *pk_nlist_half_(const pk_nlist *nl) { return &nl->half; }

