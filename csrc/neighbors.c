/* neighbors.c - cell list + Verlet list; see neighbors.h for the contract. */
#include <stdlib.h>
#include <string.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "fastmath.h"
#include "neighbors.h"
#include "parallel.h"
#include "status.h"

struct pk_nlist {
    double skin;         /* of the next build */
    int adaptive;        /* the run loop picks the skin at each rebuild */
    double built_skin;   /* of the last build: what staleness is judged by */
    size_t n;            /* disks at the last build; 0 and !built: never built */
    int built;
    long builds;
    int32_t *start;      /* n + 1 */
    int32_t *nbr;        /* the rows: partners while building, then slots */
    size_t nbr_cap;
    double *xref, *yref; /* positions at the last build */
    double offset_ref;
    double L_ref;
    double sigma_max;    /* largest Ri + Rj at the last build */
    double time;         /* since the last build (pk_nlist_advance_) */
    /* cell list */
    int ncx, ncy;        /* 0: all-pairs build */
    double inv_cs_x, inv_cs_y;
    int32_t *cell_start; /* ncx * ncy + 1 */
    size_t cell_cap;
    size_t disk_cap;     /* capacity of start, xref, yref */
    /* per-disk scratch, n each, only during a build (one allocation, released
     * after it so that it is not resident between builds) */
    int32_t *cell_of, *order, *inverse;
    double *scratch;
    /* half list (neighbors.h, pk_half) */
    pk_half half;
    int32_t *h_ustart, *h_uj, *h_pmax, *h_rperm;
    uint8_t *h_ui;
    double *h_usig, *h_fxy;
    size_t h_cap, h_ncap;
};

pk_nlist *pk_nlist_create(double skin, int adaptive)
{
    if (!(skin > 0.0) || !isfinite(skin)) return NULL;
    pk_nlist *nl = calloc(1, sizeof *nl);
    if (nl) {
        nl->skin = skin;
        nl->adaptive = adaptive != 0;
    }
    return nl;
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

void pk_nlist_adapt_skin_(pk_nlist *nl, double dt, int stale)
{
    if (!nl->adaptive || stale != PK_STALE_SKIN) return;
    const double skin = nl->built_skin, lived = nl->time / dt; /* steps on this list */
    double next = lived >= 1.0 ? sqrt(PK_SKIN_COST_RATIO * skin / lived) : 2.0 * skin;
    next = next > 2.0 * skin ? 2.0 * skin : next;
    nl->skin = next < PK_SKIN_MIN ? PK_SKIN_MIN : next > PK_SKIN_MAX ? PK_SKIN_MAX : next;
}

const int32_t *pk_nlist_start(const pk_nlist *nl) { return nl->start; }
double pk_nlist_built_skin(const pk_nlist *nl) { return nl->built_skin; }
double pk_nlist_sigma_max(const pk_nlist *nl) { return nl->sigma_max; }
long pk_nlist_builds(const pk_nlist *nl) { return nl->builds; }
size_t pk_nlist_size(const pk_nlist *nl) { return nl->built ? (size_t)nl->start[nl->n] : 0; }

static int grow(void **q, size_t count, size_t size)
{
    void *r = realloc(*q, (count > 0 ? count : 1) * size);
    if (!r) return PK_ERR_ALLOC;
    *q = r;
    return PK_OK;
}

static int reserve(pk_nlist *nl, size_t n)
{
    if (n <= nl->disk_cap && nl->start) return PK_OK;
    const size_t cap = n > 0 ? n : 1;
    if (grow((void **)&nl->start, cap + 1, sizeof(int32_t))
        || grow((void **)&nl->xref, cap, sizeof(double))
        || grow((void **)&nl->yref, cap, sizeof(double)))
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

static void setup_cells(pk_nlist *nl, const pk_box *box, double max_radius)
{
    double rc = 2.0 * max_radius + nl->skin;
    int nc = (int)(box->L / rc);
    if (nc < 3) { nl->ncx = nl->ncy = 0; return; }
    if (nc > 1 << 15) nc = 1 << 15;
    nl->ncx = nl->ncy = nc;
    nl->inv_cs_x = nl->inv_cs_y = nc / box->L;
}

static inline int cell_index(double v, double inv_cs, int nc)
{
    int c = (int)(v * inv_cs);
    if (c < 0) c = 0;
    if (c >= nc) c = nc - 1;
    return c;
}

static inline int wrap_index(int c, int nc)
{
    c %= nc;
    return c < 0 ? c + nc : c;
}

/* Counting sort of disks into cells by the positions (xs, ys), in (cell, tag)
 * order so the result does not depend on the current storage order:
 * order[cell_start[c] .. cell_start[c+1]) lists the disks of cell c. */
static int bin_cells(pk_nlist *nl, const pk_particles *p, const double *xs,
                     const double *ys)
{
    size_t n = p->n, ncell = (size_t)nl->ncx * (size_t)nl->ncy;
    if (ncell + 1 > nl->cell_cap) {
        int32_t *q = realloc(nl->cell_start, (ncell + 1) * sizeof *q);
        if (!q) return PK_ERR_ALLOC;
        nl->cell_start = q;
        nl->cell_cap = ncell + 1;
    }
    int32_t *cs = nl->cell_start;
    memset(cs, 0, (ncell + 1) * sizeof *cs);
    for (size_t i = 0; i < n; i++) {
        int c = cell_index(ys[i], nl->inv_cs_y, nl->ncy) * nl->ncx
              + cell_index(xs[i], nl->inv_cs_x, nl->ncx);
        nl->cell_of[i] = c;
        cs[c + 1]++;
        nl->inverse[p->tag[i]] = (int32_t)i;
    }
    for (size_t c = 0; c < ncell; c++) cs[c + 1] += cs[c];
    int32_t *cursor = malloc((ncell > 0 ? ncell : 1) * sizeof *cursor);
    if (!cursor) return PK_ERR_ALLOC;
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
static void reorder_along_cells(pk_nlist *nl, pk_particles *p, double **extra,
                                int n_extra)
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
        const int32_t *row = nl->cell_start + (size_t)wrap_index(r, nl->ncy) * nl->ncx;
        int c_lo = (int)((xs[i] - rc - shift) * nl->inv_cs_x + 2 * nl->ncx) - 2 * nl->ncx;
        int c_hi = (int)((xs[i] + rc - shift) * nl->inv_cs_x + 2 * nl->ncx) - 2 * nl->ncx;
        /* the row's cells c_lo .. c_hi as runs that do not wrap in x: each run's
         * disks are one range of the cell order */
        for (int c = c_lo; c <= c_hi;) {
            const int w = wrap_index(c, nl->ncx);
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
static int fill_list(pk_nlist *nl, const pk_particles *p, const pk_box *box,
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
        for (size_t i = s; i < e && !my_err; i++) {
            size_t m = scan(nl, p, box, xs, ys, max_radius, i, buf + len, cap - len);
            if (m > cap - len) {
                size_t ncap = 2 * (len + m) + 64;
                int32_t *q = realloc(buf, ncap * sizeof *q);
                if (!q) { my_err = PK_ERR_ALLOC; break; }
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
            err = my_err;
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
                    int32_t *q = realloc(nl->nbr, ncap * sizeof *q);
                    if (!q) err = PK_ERR_ALLOC;
                    else { nl->nbr = q; nl->nbr_cap = ncap; }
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

/* Derive the half list (pk_half) from the full list, turning the rows of
 * partners into rows of slots in place. */
static int build_half(pk_nlist *nl, const pk_particles *p)
{
    size_t n = p->n;
    const int32_t *start = nl->start;
    int32_t *nbr = nl->nbr;
    if (n + 1 > nl->h_ncap) {
        if (grow((void **)&nl->h_ustart, n + 1, sizeof(int32_t))
            || grow((void **)&nl->h_pmax, n / PK_HALF_BLOCK + 1, sizeof(int32_t))
            || grow((void **)&nl->h_rperm, n + 1, sizeof(int32_t)))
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
        if (grow((void **)&nl->h_ui, cap, sizeof(uint8_t))
            || grow((void **)&nl->h_uj, cap, sizeof(int32_t))
            || grow((void **)&nl->h_usig, cap, sizeof(double))
            || grow((void **)&nl->h_fxy, 2 * cap, sizeof(double)))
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
    setup_cells(nl, box, rmax);
    if (!xs) { xs = p->x; ys = p->y; }
    if (p->n == 0) nl->ncx = nl->ncy = 0; /* nothing to sort; arrays may be NULL */
    if (nl->ncx > 0) {
        if ((st = bin_cells(nl, p, xs, ys))) return st;
        if (reorder) reorder_along_cells(nl, p, extra, n_extra);
    }
    if (p->n > 0) {
        memcpy(nl->xref, xs, p->n * sizeof(double));
        memcpy(nl->yref, ys, p->n * sizeof(double));
    }
    pk_box ref_box = { box->L, offset_ref };
    if ((st = fill_list(nl, p, &ref_box, nl->xref, nl->yref, rmax))) return st;
    if ((st = build_half(nl, p))) return st;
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

/* Build from the reference positions (xs, ys) with Lees-Edwards offset
 * offset_ref; NULL xs means the current positions, which are then reordered
 * along the cells when 'reorder' is set. */
static int build(pk_nlist *nl, pk_particles *p, const pk_box *box,
                 double **extra, int n_extra, int reorder,
                 const double *xs, const double *ys, double offset_ref)
{
    const size_t n = p->n > 0 ? p->n : 1;
    double *work = malloc(n * (sizeof(double) + 3 * sizeof(int32_t)));
    if (!work) return PK_ERR_ALLOC;
    nl->scratch = work;
    nl->cell_of = (int32_t *)(work + n);
    nl->order = nl->cell_of + n;
    nl->inverse = nl->order + n;
    int st = build_with(nl, p, box, extra, n_extra, reorder, xs, ys, offset_ref);
    free(work);
#if defined(__GLIBC__)
    /* glibc would keep the freed scratch resident (20 B/disk, with the
     * row buffers of fill_list) once its mmap threshold has grown past it */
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
    return build(nl, p, box, extra, n_extra, 1, NULL, NULL, box->offset);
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

static int built_for(const pk_nlist *nl, const pk_particles *p, const pk_box *box)
{
    return nl->built && nl->n == p->n && nl->L_ref == box->L;
}

static int rebuild_if(int need, pk_nlist *nl, pk_particles *p, const pk_box *box,
                      double **extra, int n_extra, int *rebuilt)
{
    if (rebuilt) *rebuilt = need;
    return need ? pk_nlist_build(nl, p, box, extra, n_extra) : PK_OK;
}

int pk_nlist_update(pk_nlist *nl, pk_particles *p, const pk_box *box, double amplitude,
                    double q, double dt, double **extra, int n_extra, int *rebuilt)
{
    if (!nl || !p || !box || !isfinite(amplitude) || !isfinite(q) || !(dt >= 0.0)
        || !isfinite(dt))
        return PK_ERR_ARG;
    int need = !built_for(nl, p, box);
    if (!need) {
        const int stale = pk_nlist_stale(nl, max_displacement2(nl, p, box, amplitude, q),
                                         pk_nlist_strain(nl, box->offset),
                                         nl->time * fabs(amplitude * q));
        if (stale && dt > 0.0) pk_nlist_adapt_skin_(nl, dt, stale);
        need = stale != 0;
    }
    return rebuild_if(need, nl, p, box, extra, n_extra, rebuilt);
}

int pk_nlist_ensure(pk_nlist *nl, pk_particles *p, const pk_box *box,
                    double **extra, int n_extra, int *rebuilt)
{
    if (!nl || !p || !box) return PK_ERR_ARG;
    return rebuild_if(!built_for(nl, p, box), nl, p, box, extra, n_extra, rebuilt);
}

int pk_nlist_reference(const pk_nlist *nl, double *xref, double *yref,
                       double *offset_ref, double *time)
{
    if (!nl || !nl->built) return PK_ERR_ARG;
    memcpy(xref, nl->xref, nl->n * sizeof *xref);
    memcpy(yref, nl->yref, nl->n * sizeof *yref);
    *offset_ref = nl->offset_ref;
    *time = nl->time;
    return PK_OK;
}

int pk_nlist_restore(pk_nlist *nl, const pk_particles *p, const pk_box *box,
                     const double *xref, const double *yref, double offset_ref,
                     double time, double skin)
{
    if (!nl || !p || !box || (p->n > 0 && (!xref || !yref))) return PK_ERR_ARG;
    if (!(time >= 0.0) || !isfinite(time) || !(skin > 0.0) || !isfinite(skin))
        return PK_ERR_ARG;
    nl->skin = skin;
    /* no reordering: p is only read */
    int st = build(nl, (pk_particles *)p, box, NULL, 0, 0, xref, yref, offset_ref);
    if (!st) nl->time = time;
    return st;
}

double *pk_nlist_xref_(pk_nlist *nl) { return nl->xref; }
double *pk_nlist_yref_(pk_nlist *nl) { return nl->yref; }
double pk_nlist_offset_ref_(const pk_nlist *nl) { return nl->offset_ref; }
