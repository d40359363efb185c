/* neighbors_internal.h - the neighbour list's inside (neighbors.h): its
 * struct, the half list the force kernel reads, the staleness test, and the
 * functions the list's files (neighbors.h lists them) share; core-internal.
 */
#ifndef PK_NEIGHBORS_INTERNAL_H
#define PK_NEIGHBORS_INTERNAL_H

#include <stdint.h>

#include "box_internal.h"
#include "neighbors.h"

/* The half list derived from the full list at every build.
 * Pair e is owned by the disk with the smaller storage index i < uj[e]; the
 * pairs owned by disk i are ustart[i] .. ustart[i+1], in row order, and
 * ui[e] = i % PK_HALF_BLOCK is the owner's place in its block of disks (one
 * byte: kernels walk the pairs block by block).
 * Kernels write the owner's force of pair e to fxy[2e], fxy[2e+1]. The full
 * list is stored as slots: entry k of row i is the byte offset 16 e of its
 * pair's force in fxy, plus 8 when the partner owns the pair and row i must
 * take the force negated (the minimum image is exactly antisymmetric). So
 * summing the slot forces along row i reproduces the full-list sum bit for
 * bit; a row's partners are pk_half_partner. pmax[b]: the largest index
 * among the disks of block b (i / PK_HALF_BLOCK) and their partners; rperm:
 * below. */
#define PK_HALF_BLOCK 256
typedef struct pk_half {
    size_t nh;
    size_t n;
    const int32_t *ustart, *uj, *pmax;
    const uint8_t *ui;
    const uint32_t *slot;
    /* the disks of each block of PK_HALF_BLOCK (i / PK_HALF_BLOCK) sorted by
     * row length: summing rows in this order keeps loop exits predictable */
    const int32_t *rperm;
    const double *usig;
    double *fxy; /* 2 nh: kernel scratch */
} pk_half;

#define PK_SLOT_NEGATED 8u

/* The owner of pair e (a binary search over the blocks: not for hot loops). */
static inline int32_t pk_half_owner(const pk_half *h, size_t e)
{
    size_t lo = 0, hi = (h->n + PK_HALF_BLOCK - 1) / PK_HALF_BLOCK; /* blocks */
    while (hi - lo > 1) {
        const size_t mid = (lo + hi) / 2;
        if ((size_t)h->ustart[mid * PK_HALF_BLOCK] <= e) lo = mid; else hi = mid;
    }
    return (int32_t)(lo * PK_HALF_BLOCK + h->ui[e]);
}

/* The partner of the disk whose row holds slot sl. */
static inline int32_t pk_half_partner(const pk_half *h, uint32_t sl)
{
    return sl & PK_SLOT_NEGATED ? pk_half_owner(h, sl >> 4) : h->uj[sl >> 4];
}

struct pk_nlist {
    double skin;         /* of the next build */
    int adaptive;        /* the run loop picks the skin at each rebuild */
    double built_skin;   /* of the last build: what staleness is judged by */
    size_t n;            /* disks at the last build; 0 and !built: never built */
    int built;
    long builds;
    size_t failed_bytes; /* the last allocation that failed */
    int32_t *start;      /* n + 1 */
    int32_t *nbr;        /* the rows: partners while building, then slots */
    size_t nbr_cap;
    double *xref, *yref; /* positions at the last build */
    double offset_ref;
    double L_ref;
    double sigma_max;    /* largest Ri + Rj at the last build */
    double time;         /* since the last build (pk_nlist_advance_) */
    /* cell list (cells.c) */
    int ncx, ncy;        /* 0: all-pairs build */
    double inv_cs_x, inv_cs_y;
    int32_t *cell_start; /* ncx * ncy + 1 */
    size_t cell_cap;
    size_t disk_cap;     /* capacity of start, xref, yref */
    /* per-disk scratch, n each, only during a build (one allocation, released
     * after it so that it is not resident between builds) */
    int32_t *cell_of, *order, *inverse;
    double *scratch;
    /* half list (half_list.c, pk_half) */
    pk_half half;
    int32_t *h_ustart, *h_uj, *h_pmax, *h_rperm;
    uint8_t *h_ui;
    double *h_usig, *h_fxy;
    size_t h_cap, h_ncap;
};

/* Build from scratch: reorders p (and the n_extra arrays in extra, each of
 * length p->n) along the cell order, then builds the list. Errors as
 * pk_nlist_update's. pk_nlist_ensure builds only if the list was never built
 * or was built for another n or L (*rebuilt as in pk_nlist_update). */
int pk_nlist_build(pk_nlist *nl, pk_particles *p, const pk_box *box,
                   double **extra, int n_extra);
int pk_nlist_ensure(pk_nlist *nl, pk_particles *p, const pk_box *box,
                    double **extra, int n_extra, int *rebuilt);
/* A build from the reference positions (xs, ys) at Lees-Edwards offset
 * offset_ref; NULL xs means the current positions, which are then reordered
 * along the cells when 'reorder' is set (nlist_restore.c passes saved ones). */
int pk_nlist_build_from_(pk_nlist *nl, pk_particles *p, const pk_box *box,
                         double **extra, int n_extra, int reorder,
                         const double *xs, const double *ys, double offset_ref);
/* Whether the list was built for p's n and box's L; build when need is set
 * (*rebuilt = need, when not NULL). */
int pk_nlist_built_for_(const pk_nlist *nl, const pk_particles *p, const pk_box *box);
int pk_nlist_rebuild_if_(int need, pk_nlist *nl, pk_particles *p, const pk_box *box,
                         double **extra, int n_extra, int *rebuilt);

/* The strain g since the last build at the box offset 'offset'; whether the
 * list is stale with largest squared displacement disp2 (less a_i), strain
 * g and advection bound T G (0 unless a_i includes T u(y_i)): the criteria
 * above, 0 when fresh, PK_STALE_SKIN when a pair could have closed the
 * skin, PK_STALE_BOUND at |g| >= 1/4 or a NaN disp2. The time since the
 * build, T, is advanced by the run loop and kept across runs and
 * checkpoints. */
enum { PK_STALE_SKIN = 1, PK_STALE_BOUND = 2 };
double pk_nlist_strain(const pk_nlist *nl, double offset);
int pk_nlist_stale(const pk_nlist *nl, double disp2, double strain, double advection);
double pk_nlist_time(const pk_nlist *nl);
void pk_nlist_advance_(pk_nlist *nl, double dt);

void pk_nlist_adapt_skin_(pk_nlist *nl, double dt, int stale);

/* Read access for the force kernels: the row of disk i is
 * start[i] .. start[i+1] (see pk_half for what each entry holds). */
const int32_t *pk_nlist_start(const pk_nlist *nl);
/* The largest Ri + Rj at the last build. */
double pk_nlist_sigma_max(const pk_nlist *nl);
const pk_half *pk_nlist_half_(const pk_nlist *nl);
/* The reference positions and offset of the last build (length n), for the
 * fused kernels' staleness checks; read-only in spirit. */
double *pk_nlist_xref_(pk_nlist *nl);
double *pk_nlist_yref_(pk_nlist *nl);
double pk_nlist_offset_ref_(const pk_nlist *nl);

/* realloc *q to count elements of size bytes (at least one), recording the
 * bytes in nl->failed_bytes when it fails: PK_OK or PK_ERR_ALLOC. */
int pk_nlist_grow_(pk_nlist *nl, void **q, size_t count, size_t size);

/* The build's steps: the cell grid of n disks for cutoff 2 max_radius + skin
 * (ncx = 0: too few cells, all pairs; at most O(n) cells, cells.c), the disks sorted into cells by (xs, ys) and
 * stored in that order (cells.c); the full rows (full_list.c); the half list
 * (half_list.c). */
void pk_cells_setup_(pk_nlist *nl, const pk_box *box, size_t n, double max_radius);
int pk_cells_bin_(pk_nlist *nl, const pk_particles *p, const double *xs, const double *ys);
void pk_cells_reorder_(pk_nlist *nl, pk_particles *p, double **extra, int n_extra);
int pk_full_list_fill_(pk_nlist *nl, const pk_particles *p, const pk_box *box,
                       const double *xs, const double *ys, double max_radius);
int pk_half_list_build_(pk_nlist *nl, const pk_particles *p);

static inline int pk_cell_index(double v, double inv_cs, int nc)
{
    int c = (int)(v * inv_cs);
    if (c < 0) c = 0;
    if (c >= nc) c = nc - 1;
    return c;
}

static inline int pk_wrap_index(int c, int nc)
{
    c %= nc;
    return c < 0 ? c + nc : c;
}

/* The displacement along x that the neighbour list attributes to the flow
 * (neighbors.h): a_i = g y_i + T u_i, with u_i = u(y_i) under Kolmogorov
 * flow as the step computes it, 0 under any other. The run loop, FIRE and
 * pk_nlist_update all take it from here, so they judge a list in the same
 * bits. */
static inline double pk_list_affine_x(double strain, double y, double time, double u)
{
    return strain * y + time * u;
}

/* How far a disk at (x, y) is from (xr, yr), its position at the last list
 * build (Lees-Edwards offset offset_ref then), once the displacement ax
 * along x that the list attributes to the flow is taken off: the squared
 * minimum image of (x - xr - ax, y - yr) (neighbors.h says which ax). */
static inline double pk_list_displacement2(double x, double y, double xr, double yr,
                                           double ax, double L, double inv_L,
                                           double offset_ref)
{
    double ddx = (x - xr) - ax, ddy = y - yr;
    pk_min_image(&ddx, &ddy, L, inv_L, offset_ref);
    return ddx * ddx + ddy * ddy;
}

#endif
