/* cells.c - the cell grid of a list build: disks sorted into cells, and
 * stored in cell order for locality (neighbors.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "neighbors_internal.h"
#include "status.h"

/* Cells a side: as many as fit cells of the cutoff's size, at most
 * sqrt(max(PK_CELLS_PER_DISK n, PK_CELLS_MIN)) so that a dilute box costs
 * O(n) memory and time, not (L / cutoff)^2 (cells larger than the cutoff
 * still hold every pair within it in the 3 x 3 block around a disk's cell);
 * a dense box (fewer cells than that) keeps the cutoff's grid. Computed in
 * doubles: L / rc can exceed an int. */
#define PK_CELLS_PER_DISK 4.0
#define PK_CELLS_MIN 1024.0
#define PK_CELLS_SIDE_MAX (1 << 15)

void pk_cells_setup_(pk_nlist *nl, const pk_box *box, size_t n, double max_radius)
{
    double rc = 2.0 * max_radius + nl->skin;
    double side = floor(box->L / rc);
    double cap = floor(sqrt(fmax(PK_CELLS_PER_DISK * (double)n, PK_CELLS_MIN)));
    side = fmin(fmin(side, cap), PK_CELLS_SIDE_MAX);
    if (!(side >= 3.0)) { nl->ncx = nl->ncy = 0; return; }
    int nc = (int)side;
    nl->ncx = nl->ncy = nc;
    nl->inv_cs_x = nl->inv_cs_y = nc / box->L;
}

/* Counting sort of disks into cells by the positions (xs, ys), in (cell, tag)
 * order so the result does not depend on the current storage order:
 * order[cell_start[c] .. cell_start[c+1]) lists the disks of cell c. */
int pk_cells_bin_(pk_nlist *nl, const pk_particles *p, const double *xs,
                  const double *ys)
{
    size_t n = p->n, ncell = (size_t)nl->ncx * (size_t)nl->ncy;
    if (ncell + 1 > nl->cell_cap) {
        if (pk_nlist_grow_(nl, (void **)&nl->cell_start, ncell + 1, sizeof(int32_t)))
            return PK_ERR_ALLOC;
        nl->cell_cap = ncell + 1;
    }
    int32_t *cs = nl->cell_start;
    memset(cs, 0, (ncell + 1) * sizeof *cs);
    for (size_t i = 0; i < n; i++) {
        int c = pk_cell_index(ys[i], nl->inv_cs_y, nl->ncy) * nl->ncx
              + pk_cell_index(xs[i], nl->inv_cs_x, nl->ncx);
        nl->cell_of[i] = c;
        cs[c + 1]++;
        nl->inverse[p->tag[i]] = (int32_t)i;
    }
    for (size_t c = 0; c < ncell; c++) cs[c + 1] += cs[c];
    int32_t *cursor = NULL;
    if (pk_nlist_grow_(nl, (void **)&cursor, ncell, sizeof *cursor)) return PK_ERR_ALLOC;
    memcpy(cursor, cs, ncell * sizeof *cursor);
    for (size_t t = 0; t < n; t++) {
        int32_t i = nl->inverse[t];
        nl->order[cursor[nl->cell_of[i]]++] = i;
    }
    free(cursor);
    return PK_OK;
}

/* Store disks in cell order: apply 'order' to every array; order becomes the
 * identity. */
void pk_cells_reorder_(pk_nlist *nl, pk_particles *p, double **extra, int n_extra)
{
    size_t n = p->n;
    double *arrays[3 + 8];
    int na = 0;
    arrays[na++] = p->x; arrays[na++] = p->y; arrays[na++] = p->radius;
    for (int e = 0; e < n_extra; e++) arrays[na++] = extra[e];
    for (int a = 0; a < na; a++) {
        double *v = arrays[a];
        #pragma omp parallel for schedule(static)
        for (size_t k = 0; k < n; k++) nl->scratch[k] = v[nl->order[k]];
        memcpy(v, nl->scratch, n * sizeof *v);
    }
    int32_t *tags = nl->inverse; /* the tag -> index map is no longer needed */
    for (size_t k = 0; k < n; k++) tags[k] = p->tag[nl->order[k]];
    memcpy(p->tag, tags, n * sizeof *tags);
    for (size_t k = 0; k < n; k++) nl->order[k] = (int32_t)k;
}

