/* neighbors.c - the list's life: create, build (the steps in cells.c,
 * full_list.c, half_list.c), accessors; see neighbors.h for the contract. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "neighbors_internal.h"
#include "parallel_internal.h"
#include "status.h"

int pk_nlist_create(double skin, int adaptive, pk_nlist **out)
{
    if (!out) return PK_ERR_ARG;
    *out = NULL;
    if (!(skin > 0.0) || !isfinite(skin)) return PK_ERR_ARG;
    pk_nlist *nl = calloc(1, sizeof *nl);
    if (!nl) return PK_ERR_ALLOC;
    nl->skin = skin;
    nl->adaptive = adaptive != 0;
    *out = nl;
    return PK_OK;
}

void pk_nlist_destroy(pk_nlist *nl)
{
    if (!nl) return;
    free(nl->start); free(nl->nbr); free(nl->xref); free(nl->yref);
    free(nl->cell_start);
    free(nl->h_ustart); free(nl->h_ui); free(nl->h_uj);
    free(nl->h_pmax); free(nl->h_rperm); free(nl->h_usig); free(nl->h_fxy);
    free(nl);
}

const int32_t *pk_nlist_start(const pk_nlist *nl) { return nl->start; }
double pk_nlist_built_skin(const pk_nlist *nl) { return nl->built_skin; }
double pk_nlist_sigma_max(const pk_nlist *nl) { return nl->sigma_max; }
long pk_nlist_builds(const pk_nlist *nl) { return nl->builds; }
size_t pk_nlist_size(const pk_nlist *nl) { return nl->built ? (size_t)nl->start[nl->n] : 0; }
size_t pk_nlist_failed_bytes(const pk_nlist *nl) { return nl->failed_bytes; }
size_t pk_nlist_cells(const pk_nlist *nl) { return nl->built ? (size_t)nl->ncx * (size_t)nl->ncy : 0; }

size_t pk_nlist_bytes(const pk_nlist *nl)
{
    /* a capacity counts once its arrays exist (each is allocated with it) */
    const size_t disks = nl->start ? nl->disk_cap : 0, half_disks = nl->h_ustart ? nl->h_ncap : 0;
    const size_t pairs = nl->nbr ? nl->nbr_cap : 0, half_pairs = nl->h_ui ? nl->h_cap : 0;
    return sizeof *nl
         + nl->cell_cap * sizeof(int32_t)                                  /* cell_start */
         + disks * (sizeof(int32_t) + 2 * sizeof(double))                  /* start, xref, yref */
         + pairs * sizeof(int32_t)                                         /* nbr */
         + half_disks * (2 * sizeof(int32_t))                              /* h_ustart, h_rperm */
         + (half_disks / PK_HALF_BLOCK + 1) * sizeof(int32_t)              /* h_pmax */
         + half_pairs * (sizeof(uint8_t) + sizeof(int32_t) + 3 * sizeof(double)); /* ui, uj, usig, fxy */
}

int pk_nlist_grow_(pk_nlist *nl, void **q, size_t count, size_t size)
{
    count = count > 0 ? count : 1;
    if (count > SIZE_MAX / size) { nl->failed_bytes = SIZE_MAX; return PK_ERR_ALLOC; }
    void *r = realloc(*q, count * size);
    if (!r) { nl->failed_bytes = count * size; return PK_ERR_ALLOC; }
    *q = r;
    return PK_OK;
}

static int reserve(pk_nlist *nl, size_t n)
{
    if (n <= nl->disk_cap && nl->start) return PK_OK;
    const size_t cap = n > 0 ? n : 1;
    if (pk_nlist_grow_(nl, (void **)&nl->start, cap + 1, sizeof(int32_t))
        || pk_nlist_grow_(nl, (void **)&nl->xref, cap, sizeof(double))
        || pk_nlist_grow_(nl, (void **)&nl->yref, cap, sizeof(double)))
        return PK_ERR_ALLOC;
    nl->disk_cap = cap;
    return PK_OK;
}

static int check_particles(const pk_particles *p, const pk_box *box, double *max_radius)
{
    double rmax = 0.0;
    int finite = 1;
    #pragma omp parallel for schedule(static) reduction(max:rmax) reduction(&:finite)
    for (size_t i = 0; i < p->n; i++) {
        if (!isfinite(p->x[i]) || !isfinite(p->y[i])) finite = 0;
        if (p->radius[i] > rmax) rmax = p->radius[i];
    }
    if (!finite) return PK_ERR_NONFINITE;
    if (p->n > 0 && !(box->L > 4.0 * rmax)) return PK_ERR_BOX_TOO_SMALL;
    /* the cell scan and the wraps assume it (box.h) */
    if (!(box->offset >= -0.5 * box->L && box->offset < 0.5 * box->L)) return PK_ERR_ARG;
    *max_radius = rmax;
    return PK_OK;
}

/* build() with its scratch allocated */
static int build_with(pk_nlist *nl, pk_particles *p, const pk_box *box,
                      double **extra, int n_extra, int reorder,
                      const double *xs, const double *ys, double offset_ref)
{
    /* whatever fails below leaves the list half rebuilt (p reordered, the
     * references overwritten): unusable until a build succeeds */
    nl->built = 0;
    double rmax;
    int st = check_particles(p, box, &rmax);
    if (st) return st;
    if ((st = reserve(nl, p->n))) return st;
    pk_cells_setup_(nl, box, p->n, rmax);
    if (!xs) { xs = p->x; ys = p->y; }
    if (p->n == 0) nl->ncx = nl->ncy = 0; /* nothing to sort; arrays may be NULL */
    if (nl->ncx > 0) {
        if ((st = pk_cells_bin_(nl, p, xs, ys))) return st;
        if (reorder) pk_cells_reorder_(nl, p, extra, n_extra);
    }
    if (p->n > 0) {
        memcpy(nl->xref, xs, p->n * sizeof(double));
        memcpy(nl->yref, ys, p->n * sizeof(double));
    }
    pk_box ref_box = { box->L, offset_ref };
    if ((st = pk_full_list_fill_(nl, p, &ref_box, nl->xref, nl->yref, rmax))) return st;
    if ((st = pk_half_list_build_(nl, p))) return st;
    nl->offset_ref = offset_ref;
    nl->L_ref = box->L;
    nl->sigma_max = 2.0 * rmax;
    nl->built_skin = nl->skin;
    nl->time = 0.0;
    nl->n = p->n;
    nl->built = 1;
    nl->builds++;
    return PK_OK;
}

int pk_nlist_build_from_(pk_nlist *nl, pk_particles *p, const pk_box *box,
                         double **extra, int n_extra, int reorder,
                         const double *xs, const double *ys, double offset_ref)
{
    nl->failed_bytes = 0; /* what a failure of this build needed */
    const size_t n = p->n > 0 ? p->n : 1, per_disk = sizeof(double) + 3 * sizeof(int32_t);
    if (n > SIZE_MAX / per_disk) { nl->failed_bytes = SIZE_MAX; return PK_ERR_ALLOC; }
    double *work = malloc(n * per_disk);
    if (!work) { nl->failed_bytes = n * per_disk; return PK_ERR_ALLOC; }
    nl->scratch = work;
    nl->cell_of = (int32_t *)(work + n);
    nl->order = nl->cell_of + n;
    nl->inverse = nl->order + n;
    int st = build_with(nl, p, box, extra, n_extra, reorder, xs, ys, offset_ref);
    free(work);
#if defined(__GLIBC__)
    /* glibc would keep the freed scratch resident (20 B/disk, with the
     * row buffers of pk_full_list_fill_) once its mmap threshold has grown past it */
    malloc_trim(0);
#endif
    nl->scratch = NULL;
    nl->cell_of = nl->order = nl->inverse = NULL;
    return st;
}

int pk_nlist_build(pk_nlist *nl, pk_particles *p, const pk_box *box,
                   double **extra, int n_extra)
{
    if (!nl || !p || !box || n_extra < 0 || n_extra > 8) return PK_ERR_ARG;
    return pk_nlist_build_from_(nl, p, box, extra, n_extra, 1, NULL, NULL, box->offset);
}

int pk_nlist_built_for_(const pk_nlist *nl, const pk_particles *p, const pk_box *box)
{
    return nl->built && nl->n == p->n && nl->L_ref == box->L;
}

int pk_nlist_rebuild_if_(int need, pk_nlist *nl, pk_particles *p, const pk_box *box,
                         double **extra, int n_extra, int *rebuilt)
{
    if (rebuilt) *rebuilt = need;
    return need ? pk_nlist_build(nl, p, box, extra, n_extra) : PK_OK;
}

int pk_nlist_ensure(pk_nlist *nl, pk_particles *p, const pk_box *box,
                    double **extra, int n_extra, int *rebuilt)
{
    if (!nl || !p || !box) return PK_ERR_ARG;
    return pk_nlist_rebuild_if_(!pk_nlist_built_for_(nl, p, box), nl, p, box, extra, n_extra,
                                rebuilt);
}


double *pk_nlist_xref_(pk_nlist *nl) { return nl->xref; }
double *pk_nlist_yref_(pk_nlist *nl) { return nl->yref; }
double pk_nlist_offset_ref_(const pk_nlist *nl) { return nl->offset_ref; }
