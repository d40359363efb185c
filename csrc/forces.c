/* forces.c - the force kernel: each disk's net contact force from the half
 * list, each pair computed once (pk_pair) by its owner; see
 * forces_internal.h. The run loop (dynamics.c), FIRE (fire.c), the contact
 * observables (contacts.c) and the sampler all take their forces from here. */
#include <stdint.h>
#include <string.h>

#include "forces_internal.h"
#include "pair_internal.h"
#include "parallel_internal.h"
#include "status.h"

#define PK_BLOCK PK_HALF_BLOCK

/* two-lane vectors (GCC/Clang vector extensions; SSE2 registers on x86-64) */
typedef double pk_v2d __attribute__((vector_size(16)));
typedef unsigned long long pk_v2u __attribute__((vector_size(16)));

/* Forces of the pairs owned by disks i0 .. i1 (within one block starting at
 * base) on their owners, into fxy. */
static inline __attribute__((always_inline)) void
block_pairs(size_t base, size_t i0, size_t i1, const pk_half *h, const double *restrict x,
            const double *restrict y, double L, double inv_L, double off)
{
    const uint8_t *restrict ui = h->ui;
    const int32_t *restrict uj = h->uj;
    const double *restrict usig = h->usig;
    double *restrict fxy = h->fxy;
    const int32_t b = (int32_t)base;
    /* one loop: gcc vectorises it, gathering x[j], y[j] element by element
     * (faster on this Zen machine than a separate gather loop);
     * (Ri + Rj) + 0 == Ri + Rj, so these are pk_pair's bits on the radii */
    const size_t e0 = (size_t)h->ustart[i0], e1 = (size_t)h->ustart[i1];
    /* eight pairs per vector iteration, as for 32-bit indices: the one-byte
     * ui would otherwise make gcc unroll to 32 and spill registers */
    #pragma omp simd simdlen(8)
    for (size_t e = e0; e < e1; e++) {
        const int32_t i = b + ui[e], j = uj[e];
        double dx, dy, fr;
        pk_pair(x[i], y[i], usig[e], x[j], y[j], 0.0, L, inv_L, off, &dx, &dy, &fr);
        fxy[2 * e] = fr * dx;
        fxy[2 * e + 1] = fr * dy;
    }
}

PK_SIMD_CLONES __attribute__((noinline)) void
pk_block_forces_(size_t b0, size_t p0, size_t pe, size_t b1, const pk_half *h,
                 const int32_t *restrict start, const double *restrict x,
                 const double *restrict y, double L, double inv_L, double off,
                 double *restrict sfx, double *restrict sfy)
{
    const int32_t *restrict rperm = h->rperm;
    const uint32_t *restrict slot = h->slot;
    const char *restrict fxy = (const char *)h->fxy;
    /* a negated slot flips the sign bits of the owner's force: exactly -f;
     * sign + 2 * (sl & PK_SLOT_NEGATED) is its mask */
    static const pk_v2u sign[2] = { { 0, 0 }, { 1ULL << 63, 1ULL << 63 } };
    if (p0 < pe)
        block_pairs(b0, p0, pe, h, x, y, L, inv_L, off);
    /* b0 is a multiple of PK_BLOCK: rows in order of length (pk_half) */
    for (size_t r = b0; r < b1; r++) {
        const size_t i = (size_t)rperm[r];
        /* (f_x, f_y) in the two lanes: each lane adds in the scalar order */
        pk_v2d f = { 0.0, 0.0 };
        for (int32_t k = start[i]; k < start[i + 1]; k++) {
            const uint32_t sl = slot[k];
            pk_v2d v;
            pk_v2u m;
            memcpy(&v, fxy + (sl & ~15u), sizeof v);
            memcpy(&m, (const char *)sign + 2 * (sl & PK_SLOT_NEGATED), sizeof m);
            f += (pk_v2d)((pk_v2u)v ^ m);
        }
        sfx[i - b0] = f[0];
        sfy[i - b0] = f[1];
    }
}

/* Forces of the pairs owned by disks i0 .. i1 (any range). */
static PK_SIMD_CLONES __attribute__((noinline)) void
pairs_only(size_t i0, size_t i1, const pk_half *h, const double *restrict x,
           const double *restrict y, double L, double inv_L, double off)
{
    for (size_t b0 = i0 - i0 % PK_BLOCK; b0 < i1; b0 += PK_BLOCK) {
        const size_t lo = b0 > i0 ? b0 : i0, hi = b0 + PK_BLOCK < i1 ? b0 + PK_BLOCK : i1;
        block_pairs(b0, lo, hi, h, x, y, L, inv_L, off);
    }
}

/* Which pairs of a thread's range go before the barrier (forces_internal.h):
 * rows only read pairs owned by their own or earlier disks, so the pairs that
 * another thread's rows read are those owned here with a partner >= e: the
 * first blocks' (they meet the last disks across the periodic edge; head ends
 * after the last such block in the first half of the range) and those of the
 * tail (from the first block after head with a partner reaching e). */
void pk_force_share_(size_t n, const pk_half *h, const double *x, const double *y,
                     double L, double inv_L, double off, size_t *s_out, size_t *e_out,
                     size_t *head_out, size_t *tail_out)
{
    size_t blo, bhi;
    const size_t nt = pk_thread_share((n + PK_BLOCK - 1) / PK_BLOCK, &blo, &bhi);
    const size_t s = blo * PK_BLOCK, e0 = bhi * PK_BLOCK;
    const size_t e = e0 < n ? e0 : n;
    size_t head = s < e ? s : e, tail = e;
    if (nt > 1) {
        /* block by block (pmax is per block; head, tail: block edges or e) */
        const size_t mid = head + (e - head) / 2;
        for (size_t b0 = head; b0 < mid; b0 += PK_BLOCK)
            if ((size_t)h->pmax[b0 / PK_BLOCK] >= e) head = b0 + PK_BLOCK < e ? b0 + PK_BLOCK : e;
        for (size_t b0 = head; b0 < e; b0 += PK_BLOCK)
            if ((size_t)h->pmax[b0 / PK_BLOCK] >= e) { tail = b0; break; }
        const size_t s0 = s < e ? s : e;
        pairs_only(s0, head, h, x, y, L, inv_L, off);
        pairs_only(tail, e, h, x, y, L, inv_L, off);
        #pragma omp barrier
    }
    *s_out = s;
    *e_out = e;
    *head_out = head;
    *tail_out = tail;
}

int pk_forces_(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
               double *fx, double *fy)
{
    const size_t n = p->n;
    if (n == 0) return PK_OK;
    const pk_half *h = pk_nlist_half_(nl);
    const int32_t *start = pk_nlist_start(nl);
    const double *x = p->x, *y = p->y;
    const double L = box->L, inv_L = 1.0 / L, off = box->offset;
    #pragma omp parallel if(n >= PK_PARALLEL_MIN)
    {
        size_t s, e, head, tail;
        pk_force_share_(n, h, x, y, L, inv_L, off, &s, &e, &head, &tail);
        for (size_t b0 = s; b0 < e; b0 += PK_BLOCK) {
            const size_t b1 = b0 + PK_BLOCK < e ? b0 + PK_BLOCK : e;
            const size_t p0 = b0 > head ? b0 : head, pe = b1 < tail ? b1 : tail;
            pk_block_forces_(b0, p0, pe, b1, h, start, x, y, L, inv_L, off, fx + b0, fy + b0);
        }
    }
    return PK_OK;
}

