/* full_list.c - the Verlet rows of a list build: every pair within
 * Ri + Rj + skin, stored for both disks, each row sorted by tag
 * (neighbors.h). */
#include <stdlib.h>
#include <string.h>

#include "neighbors_internal.h"
#include "parallel_internal.h"
#include "status.h"

/* Whether disk j is within Ri + Rj + skin of disk i, at the image of j in
 * the row pk_min_image picks (nearest row, then nearest x) or up to 'rows'
 * rows above and below it. rows = 0 serves the cell build (its cutoff is at
 * most L/3). In a box of fewer than 3 cells the cutoff can exceed L/2, and
 * with a Lees-Edwards offset the image within reach need not be the one
 * pk_min_image picks: the all-pairs build tries rows = 1. (Contacts are
 * shorter than L/2, so the forces' minimum image is right for them.) */
static inline int within(const pk_particles *p, const pk_box *box, double inv_L,
                         double skin, size_t i, size_t j, const double *xs,
                         const double *ys, const int rows)
{
    const double L = box->L, s = p->radius[i] + p->radius[j] + skin;
    const double dx0 = xs[i] - xs[j], dy0 = ys[i] - ys[j];
    const double row = pk_nearest(dy0 * inv_L);
    int in = 0;
    for (int k = -rows; k <= rows; k++) {
        const double iy = row + k, dy = dy0 - iy * L, sx = dx0 - iy * box->offset;
        const double dx = sx - L * pk_nearest(sx * inv_L);
        in |= dx * dx + dy * dy < s * s;
    }
    return in;
}

/* Append each candidate j of disk i that is within reach to out (the first
 * cap of them; the count returned counts them all): stored without a branch on whether
 * it is within (unpredictable), so a candidate out of reach is overwritten
 * by the next one. */
static inline size_t append_within(const pk_particles *p, const pk_box *box, double inv_L,
                                   double skin, size_t i, size_t j, const double *xs,
                                   const double *ys, const int rows, int32_t *out,
                                   size_t cap, size_t count)
{
    if (count < cap) out[count] = (int32_t)j;
    return count + (j != i && within(p, box, inv_L, skin, i, j, xs, ys, rows));
}

/* Candidates of disk i from positions (xs, ys); the first cap of them are
 * written to out. Returns the count. */
static size_t scan(const pk_nlist *nl, const pk_particles *p, const pk_box *box,
                   const double *xs, const double *ys, double max_radius,
                   size_t i, int32_t *out, size_t cap)
{
    double L = box->L, inv_L = 1.0 / L, skin = nl->skin;
    size_t count = 0;
    if (nl->ncx == 0) {
        for (size_t j = 0; j < p->n; j++)
            count = append_within(p, box, inv_L, skin, i, j, xs, ys, 1, out, cap, count);
        return count;
    }
    double rc = 2.0 * max_radius + skin;
    int r_lo = (int)((ys[i] - rc) * nl->inv_cs_y + nl->ncy) - nl->ncy;
    int r_hi = (int)((ys[i] + rc) * nl->inv_cs_y + nl->ncy) - nl->ncy;
    for (int r = r_lo; r <= r_hi; r++) {
        /* rows across the bottom (top) edge hold images shifted by -offset (+offset) */
        double shift = r < 0 ? -box->offset : (r >= nl->ncy ? box->offset : 0.0);
        const int32_t *row = nl->cell_start + (size_t)pk_wrap_index(r, nl->ncy) * nl->ncx;
        int c_lo = (int)((xs[i] - rc - shift) * nl->inv_cs_x + 2 * nl->ncx) - 2 * nl->ncx;
        int c_hi = (int)((xs[i] + rc - shift) * nl->inv_cs_x + 2 * nl->ncx) - 2 * nl->ncx;
        /* the row's cells c_lo .. c_hi as runs that do not wrap in x: each run's
         * disks are one range of the cell order */
        for (int c = c_lo; c <= c_hi;) {
            const int w = pk_wrap_index(c, nl->ncx);
            const int run = c_hi - c + 1 < nl->ncx - w ? c_hi - c + 1 : nl->ncx - w;
            for (int32_t k = row[w]; k < row[w + run]; k++)
                count = append_within(p, box, inv_L, skin, i, (size_t)nl->order[k], xs, ys,
                                      0, out, cap, count);
            c += run;
        }
    }
    return count;
}

/* One scan per disk: each thread collects the rows of its contiguous range of
 * disks in a buffer of its own, then copies them into place. */
int pk_full_list_fill_(pk_nlist *nl, const pk_particles *p, const pk_box *box,
                       const double *xs, const double *ys, double max_radius)
{
    size_t n = p->n;
    int err = PK_OK;
    nl->start[0] = 0;
    #pragma omp parallel
    {
        size_t s, e;
        pk_thread_share(n, &s, &e);
        size_t cap = (e - s) * 12 + 64, len = 0;
        int32_t *buf = malloc(cap * sizeof *buf);
        int my_err = buf ? PK_OK : PK_ERR_ALLOC;
        size_t my_failed = buf ? 0 : cap * sizeof *buf;
        for (size_t i = s; i < e && !my_err; i++) {
            size_t m = scan(nl, p, box, xs, ys, max_radius, i, buf + len, cap - len);
            if (m > cap - len) {
                size_t ncap = 2 * (len + m) + 64;
                int32_t *q = realloc(buf, ncap * sizeof *q);
                if (!q) { my_err = PK_ERR_ALLOC; my_failed = ncap * sizeof *q; break; }
                buf = q;
                cap = ncap;
                m = scan(nl, p, box, xs, ys, max_radius, i, buf + len, cap - len);
            }
            nl->start[i + 1] = (int32_t)(m < (size_t)INT32_MAX ? m : (size_t)INT32_MAX);
            len += m;
            if (len > (size_t)INT32_MAX) my_err = PK_ERR_TOO_MANY_PAIRS;
        }
        if (my_err) {
            #pragma omp critical
            {
                err = my_err;
                if (my_failed) nl->failed_bytes = my_failed;
            }
        }
        #pragma omp barrier
        #pragma omp single
        {
            if (!err) {
                size_t total = 0;
                for (size_t i = 0; i < n; i++) {
                    total += (size_t)nl->start[i + 1];
                    if (total > (size_t)INT32_MAX) { err = PK_ERR_TOO_MANY_PAIRS; break; }
                    nl->start[i + 1] = (int32_t)total;
                }
                if (!err && (total > nl->nbr_cap || !nl->nbr)) {
                    size_t ncap = total + total / 4 + 16;
                    if (pk_nlist_grow_(nl, (void **)&nl->nbr, ncap, sizeof(int32_t)))
                        err = PK_ERR_ALLOC;
                    else nl->nbr_cap = ncap;
                }
            }
        }
        if (!err) {
            memcpy(nl->nbr + nl->start[s], buf, len * sizeof *buf);
            const int32_t *tag = p->tag;
            for (size_t i = s; i < e; i++) {
                int32_t *row = nl->nbr + nl->start[i];
                size_t m = (size_t)(nl->start[i + 1] - nl->start[i]);
                /* insertion sort by tag: rows are short */
                for (size_t a = 1; a < m; a++) {
                    int32_t v = row[a];
                    size_t b = a;
                    while (b > 0 && tag[row[b - 1]] > tag[v]) { row[b] = row[b - 1]; b--; }
                    row[b] = v;
                }
            }
        }
        free(buf);
    }
    return err;
}

