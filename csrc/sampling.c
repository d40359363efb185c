/* sampling.c - see sampling.h. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fastmath_internal.h"
#include "forces_internal.h"
#include "neighbors_internal.h"
#include "sampling.h"
#include "simd_internal.h"
#include "status.h"

#define SAMPLE_CHUNK 4096
#if SAMPLE_CHUNK % PK_HALF_BLOCK
#error "sample chunks must be whole blocks of the half list"
#endif
#define PK_PI 3.14159265358979323846
enum { G_SXX, G_SXY, G_SYY, G_ENERGY, G_CONTACTS, G_NQ };

struct pk_sampler {
    size_t n_bins;
    double L, h;
    double *bins;          /* n_bins * PK_BIN_NQ */
    long n_samples;
    double *series;        /* series_cap * PK_SERIES_NQ */
    size_t series_cap, rows, overflow;
    /* per chunk: the bins its disks and contacts reach (chunk_bins) and the
     * offset of its accumulators in chunk_acc, (hi - lo) * PK_BIN_NQ + G_NQ */
    double *chunk_acc;
    size_t chunk_cap;
    struct bin_range *chunk_range;
    size_t *chunk_offset;  /* n_chunks + 1 */
    size_t chunk_slots;
};

int pk_sampler_create(size_t n_bins, double L, size_t series_cap, pk_sampler **out)
{
    if (!out) return PK_ERR_ARG;
    *out = NULL;
    if (n_bins < 1 || n_bins > PK_SAMPLER_MAX_BINS || !(L > 0.0) || !isfinite(L))
        return PK_ERR_ARG;
    /* rows that cannot be counted in bytes cannot be allocated either */
    if (series_cap > SIZE_MAX / (PK_SERIES_NQ * sizeof(double))) return PK_ERR_ALLOC;
    pk_sampler *s = calloc(1, sizeof *s);
    if (!s) return PK_ERR_ALLOC;
    s->n_bins = n_bins;
    s->L = L;
    s->h = L / (double)n_bins;
    s->series_cap = series_cap;
    s->bins = calloc(n_bins * PK_BIN_NQ, sizeof *s->bins);
    s->series = calloc(series_cap > 0 ? series_cap * PK_SERIES_NQ : 1, sizeof *s->series);
    if (!s->bins || !s->series) { pk_sampler_destroy(s); return PK_ERR_ALLOC; }
    *out = s;
    return PK_OK;
}

void pk_sampler_destroy(pk_sampler *s)
{
    if (!s) return;
    free(s->bins); free(s->series); free(s->chunk_acc);
    free(s->chunk_range); free(s->chunk_offset);
    free(s);
}

void pk_sampler_reset(pk_sampler *s)
{
    memset(s->bins, 0, s->n_bins * PK_BIN_NQ * sizeof *s->bins);
    s->n_samples = 0;
    s->rows = s->overflow = 0;
}

void pk_sampler_read(const pk_sampler *s, double *bins, long *n_samples,
                     double *series, size_t *rows, size_t *overflow)
{
    if (bins) memcpy(bins, s->bins, s->n_bins * PK_BIN_NQ * sizeof *bins);
    if (n_samples) *n_samples = s->n_samples;
    if (series) memcpy(series, s->series, s->rows * PK_SERIES_NQ * sizeof *series);
    if (rows) *rows = s->rows;
    if (overflow) *overflow = s->overflow;
}

/* The bins of one sample: width h and its inverse. */
typedef struct bin_grid {
    double h, inv_h;
} bin_grid;

/* floor(v / h), computed as floor(v * (1 / h)), without a libm call (no SSE4.1
 * rounding in the baseline build), in 32 bits so that the loops using it
 * vectorise: truncation toward zero, one less where that rounded up. Exact
 * for |v / h| < 2^31 (adding a whole number before truncating would round
 * instead: with 2^30, values within 2^-22 below an edge would go into the
 * bin above it, and even a small shift moves values one ulp below an edge). */
static inline int32_t floor_index(double v, bin_grid g)
{
    const double s = v * g.inv_h, t = (double)(int32_t)s;
    return (int32_t)(t > s ? t - 1.0 : t);
}

/* A chunk's accumulators hold the bins lo <= k < hi (not wrapped) that its
 * disks and their contact segments reach, ghost bins below 0 and from n_bins
 * up included: the inner loops then index bins without wrapping them, and
 * the bins are folded onto their periodic images when the chunks are summed.
 * A contact's |y_ij| < sigma_max, so the bins of the chunk's lowest and
 * highest centres widened by ceil(sigma_max / h) + 2 suffice (chunk_bins). */
typedef struct bin_range { int32_t lo, hi; } bin_range;

static int32_t ghost_bins(double sigma_max, double inv_h)
{
    return (int32_t)ceil(sigma_max * inv_h) + 2;
}

/* A chunk's accumulators: bin k of the chunk starting at 'chunk'. */
static inline double *bin_at(double *chunk, bin_range r, int32_t k)
{
    return chunk + ((ptrdiff_t)k - r.lo) * PK_BIN_NQ;
}

/* Area of a disk of radius R below height t = tau R above its centre, per
 * R^2 (0 at tau <= -1, pi at tau >= 1): asin tau + tau sqrt(1 - tau^2) + pi/2,
 * with one square root and no division (the arcsine's sqrt and rational
 * function, and sqrt(1 - tau^2), were most of the sample's disk part).
 * With a = |tau|, both halves are polynomials in z in [0, 1/4]:
 *   a < 1/2:  z = a^2,         F = pi/2 + tau G(z),
 *             G = asin(sqrt z) / sqrt z + sqrt(1 - z);
 *   a >= 1/2: z = (1 - a) / 2, the cap beyond a is 2 sqrt(z) z M(z) (from
 *             asin a = pi/2 - 2 asin sqrt z and sqrt(1 - a^2) = 2 sqrt(z (1 - z))),
 *             M = (asin(sqrt z) / sqrt z - (1 - 2 z) sqrt(1 - z)) / z,
 *             F = pi - cap above the centre, cap below it (no cancellation).
 * G and M are their degree-11 Chebyshev interpolants on [0, 1/4], computed
 * at 50 digits (truncation below 4e-17); the result is within 6.5e-16 of
 * the exact area (1.5 units in the last place of pi: the rounding of pi
 * and of the final sums), and small caps within 7e-16 of their own size. */
static const double area_g[12] = {
    2.0, -0.3333333333333511, -0.04999999999663193, -0.017857143106917415,
    -0.008680546021522937, -0.00497180464567741, -0.0031520287203522872, -0.002176278596694781,
    -0.0013711844439742535, -0.0018117577886640646, 0.0006975413057050447, -0.0026317556400044352 };
static const double area_m[12] = {
    2.6666666666666665, -0.8000000000000661, -0.14285714284457604, -0.05555555648747476,
    -0.028409055338948865, -0.016827720443067948, -0.010926237064443926, -0.00768656077333575,
    -0.00488202411874802, -0.006629084637020062, 0.002664528882346271, -0.009767076629004485 };

static inline double area_fraction(double tau)
{
    tau = tau < -1.0 ? -1.0 : tau > 1.0 ? 1.0 : tau;
    const double a = fabs(tau);
    const int small = a < 0.5;
    const double z = small ? a * a : (1.0 - a) * 0.5;
    double c[12];
    for (int k = 0; k < 12; k++) c[k] = small ? area_g[k] : area_m[k];
    /* Estrin's scheme: a short dependency chain */
    const double z2 = z * z, z4 = z2 * z2, z8 = z4 * z4;
    const double poly = ((c[0] + c[1] * z) + z2 * (c[2] + c[3] * z))
                      + z4 * ((c[4] + c[5] * z) + z2 * (c[6] + c[7] * z))
                      + z8 * ((c[8] + c[9] * z) + z2 * (c[10] + c[11] * z));
    const double cap = 2.0 * (sqrt(z) * (z * poly));
    return small ? 0.5 * PK_PI + tau * poly : tau > 0.0 ? PK_PI - cap : cap;
}

static inline double area_below(double t, double R) { return area_fraction(t / R); }

/* The area of a disk split at every bin edge that cuts it (used for disks
 * cut by more than two edges). */
static void add_area_by_edges(double *chunk, bin_range r, bin_grid g, double y,
                              double R)
{
    const int32_t k0 = floor_index(y - R, g), k1 = floor_index(y + R, g);
    double below = 0.0, full = PK_PI; /* cumulative area / R^2 */
    for (int32_t k = k0; k < k1; k++) {
        double cum = area_below((double)(k + 1) * g.h - y, R);
        bin_at(chunk, r, k)[PK_BIN_AREA] += (cum - below) * R * R;
        below = cum;
    }
    bin_at(chunk, r, k1)[PK_BIN_AREA] += (full - below) * R * R;
}

#define DISK_BATCH 256

/* Per disk of a batch: its bin kc, the bin k0 of its bottom and the number of
 * edges cutting it, and its area below (a0) and above (a1) the first edge;
 * for the disks cut by two edges (listed in two[0 .. m2)), their areas
 * between (s1) and above (s2) the two, replacing a1. Each computed in a
 * vector loop (more edges: scalar, add_area_by_edges). */
typedef struct disk_batch {
    double c1[DISK_BATCH], a0[DISK_BATCH], a1[DISK_BATCH];
    double s1[DISK_BATCH + 1], s2[DISK_BATCH + 1];
    int32_t kc[DISK_BATCH], k0[DISK_BATCH], edges[DISK_BATCH], two[DISK_BATCH];
} disk_batch;

static PK_SIMD_CLONES void first_edge(disk_batch *restrict b, size_t m,
                                      const double *restrict y, const double *restrict rad,
                                      bin_grid g)
{
    for (size_t t = 0; t < m; t++) {
        const double yi = y[t], R = rad[t];
        const int32_t k0 = floor_index(yi - R, g), k1 = floor_index(yi + R, g);
        b->c1[t] = ((double)(k0 + 1) * g.h - yi) / R;  /* tau, until the loop below */
        b->kc[t] = floor_index(yi, g);
        b->k0[t] = k0;
        b->edges[t] = k1 - k0;
    }
    /* the areas in a loop of their own: in the one above, the polynomials'
     * blends ran out of registers (3-4% of a sample) */
    for (size_t t = 0; t < m; t++) {
        const double R2 = rad[t] * rad[t], c1 = area_fraction(b->c1[t]);
        b->c1[t] = c1;
        b->a0[t] = c1 * R2;
        b->a1[t] = (PK_PI - c1) * R2;
    }
}

static PK_SIMD_CLONES void second_edge(disk_batch *restrict b, size_t m2,
                                       const double *restrict y, const double *restrict rad,
                                       bin_grid g)
{
    for (size_t u = 0; u < m2; u++) {
        const int32_t t = b->two[u];
        const double yi = y[t], R = rad[t], R2 = R * R;
        const double c2 = area_fraction(((double)(b->k0[t] + 2) * g.h - yi) / R);
        b->s1[u] = (c2 - b->c1[t]) * R2;
        b->s2[u] = (PK_PI - c2) * R2;
    }
}

/* Count, v_x, contact force F_x and area of disks i0 .. i1 into their bins;
 * 1 if a disk reaches beyond the ghost bins (radii larger than the list's,
 * positions outside the box: nothing is written for it), else 0. */
static int add_disks(double *chunk, bin_range r, bin_grid g, const pk_particles *p,
                     const double *vx, const double *force_x, size_t i0, size_t i1,
                     disk_batch *b)
{
    for (size_t d0 = i0; d0 < i1; d0 += DISK_BATCH) {
        const size_t m = d0 + DISK_BATCH < i1 ? DISK_BATCH : i1 - d0;
        first_edge(b, m, p->y + d0, p->radius + d0, g);
        size_t m2 = 0;
        for (size_t t = 0; t < m; t++) {
            b->two[m2] = (int32_t)t;
            m2 += b->edges[t] == 2;
        }
        second_edge(b, m2, p->y + d0, p->radius + d0, g);
        size_t u = 0;
        for (size_t t = 0; t < m; t++) {
            const int32_t k0 = b->k0[t], edges = b->edges[t];
            if (k0 < r.lo || k0 + (edges > 2 ? edges : 2) >= r.hi) return 1;
            double *a = bin_at(chunk, r, b->kc[t]);
            a[PK_BIN_COUNT] += 1.0;
            a[PK_BIN_VX] += vx[d0 + t];
            a[PK_BIN_FX] += force_x[d0 + t];
            if (edges > 2) {
                add_area_by_edges(chunk, r, g, p->y[d0 + t], p->radius[d0 + t]);
                continue;
            }
            /* without branches on the edge count: zeros where there is no
             * second edge (s1[m2], s2[m2] exist and are not used) */
            const int two = edges == 2;
            double *a0 = bin_at(chunk, r, k0) + PK_BIN_AREA;
            a0[0] += b->a0[t];
            a0[PK_BIN_NQ] += two ? b->s1[u] : b->a1[t];
            a0[2 * PK_BIN_NQ] += two ? b->s2[u] : 0.0;
            u += (size_t)two;
        }
    }
    return 0;
}

#define PAIR_BATCH 256

/* The geometry of a batch of pairs in contact, one array per quantity, so
 * that the loop computing it vectorises; then the (scalar) bin additions. */
typedef struct pair_batch {
    double cxx[PAIR_BATCH], cxy[PAIR_BATCH], cyy[PAIR_BATCH], mop[PAIR_BATCH];
    double f0[PAIR_BATCH], lo[PAIR_BATCH], hi[PAIR_BATCH], energy[PAIR_BATCH];
    double fx[PAIR_BATCH], fy[PAIR_BATCH];
    int32_t i[PAIR_BATCH], j[PAIR_BATCH], k0[PAIR_BATCH], k1[PAIR_BATCH];
} pair_batch;

/* For the m pairs (b->i, b->j)[0 .. m) with forces (b->fx, b->fy): the stress (cxx, cxy,
 * cyy) = (f_x dx, -f_x dy, f_y dy), the segment y_j = y_i - dy .. y_i as
 * lo .. hi in bins k0 .. k1 (not wrapped), f0 = the fraction of the segment
 * below the first edge, and the force -f_x sgn(dy) on the edges inside it. */
static PK_SIMD_CLONES void pair_geometry(pair_batch *restrict b, size_t m,
                                         const pk_particles *p,
                                         const pk_box *box, bin_grid g)
{
    const double L = box->L, inv_L = 1.0 / L, off = box->offset;
    const double *restrict x = p->x, *restrict y = p->y;
    #pragma omp simd simdlen(8)
    for (size_t t = 0; t < m; t++) {
        const int32_t i = b->i[t], j = b->j[t];
        double dx = x[i] - x[j], dy = y[i] - y[j];
        pk_min_image(&dx, &dy, L, inv_L, off);
        const double fx = b->fx[t], fy = b->fy[t];
        const double yi = y[i], yj = yi - dy;
        const double lo = yi < yj ? yi : yj, hi = yi < yj ? yj : yi;
        const int32_t k0 = floor_index(lo, g), k1 = floor_index(hi, g);
        const double edge = (double)(k0 + 1) * g.h, top = edge < hi ? edge : hi;
        const double len = hi - lo;
        b->f0[t] = len > 0.0 ? (top - lo) / (len > 0.0 ? len : 1.0) : 1.0;
        b->cxx[t] = fx * dx;
        b->cxy[t] = -fx * dy;
        b->cyy[t] = fy * dy;
        b->mop[t] = dy > 0.0 ? -fx : fx;
        b->energy[t] = 0.5 * (fx * fx + fy * fy); /* unit stiffness: |f| = overlap */
        b->lo[t] = lo;
        b->hi[t] = hi;
        b->k0[t] = k0;
        b->k1[t] = k1;
    }
}

/* The pairs owned by disks i0 .. i1, from the list's pair forces: per batch,
 * the pairs in contact (non-zero force) are picked without branches, their
 * geometry computed in one vector loop, and their stress split along the
 * segment between the bins it crosses (Irving-Kirkwood) and their force
 * added on the bin edges inside it (method of planes). sums: the chunk's
 * global sums. 1 if a contact's segment reaches beyond the ghost bins, else 0. */
static int add_pairs(double *chunk, bin_range r, double *sums, bin_grid g,
                      const pk_half *half, const pk_particles *p, const pk_box *box,
                      size_t i0, size_t i1, pair_batch *b)
{
    const double *restrict fxy = half->fxy;
    double sxx = 0.0, sxy = 0.0, syy = 0.0, energy = 0.0, contacts = 0.0;
    /* i0 is a block edge: SAMPLE_CHUNK is a multiple of PK_HALF_BLOCK */
    for (size_t base = i0; base < i1; base += PK_HALF_BLOCK) {
        const size_t bend = base + PK_HALF_BLOCK < i1 ? base + PK_HALF_BLOCK : i1;
        for (size_t e0 = (size_t)half->ustart[base], e1 = (size_t)half->ustart[bend]; e0 < e1;
             e0 += PAIR_BATCH) {
            const size_t end = e0 + PAIR_BATCH < e1 ? e0 + PAIR_BATCH : e1;
            size_t m = 0;
            for (size_t e = e0; e < end; e++) {
                /* in contact: a force component other than +-0 (integer test) */
                uint64_t fx, fy;
                memcpy(&fx, fxy + 2 * e, sizeof fx);
                memcpy(&fy, fxy + 2 * e + 1, sizeof fy);
                /* copied here, where the loads are contiguous: gathers in
                 * pair_geometry cost more on this Zen (2% of a sample); the
                 * owner too, as a byte gather would keep pair_geometry scalar */
                memcpy(&b->fx[m], &fx, sizeof fx);
                memcpy(&b->fy[m], &fy, sizeof fy);
                b->j[m] = half->uj[e];
                b->i[m] = (int32_t)base + half->ui[e];
                m += ((fx | fy) << 1) != 0;
            }
            pair_geometry(b, m, p, box, g);
            for (size_t t = 0; t < m; t++) {
                const double cxx = b->cxx[t], cxy = b->cxy[t], cyy = b->cyy[t];
                const int32_t k0 = b->k0[t], k1 = b->k1[t];
                if (k0 < r.lo || k1 >= r.hi) return 1;
                if (k1 - k0 <= 1) {
                    /* at most one edge crossed (always when h exceeds the largest
                     * contact distance): the fractions sum to exactly 1 */
                    const double f0 = b->f0[t], f1 = 1.0 - f0;
                    double *a0 = bin_at(chunk, r, k0), *a1 = bin_at(chunk, r, k1);
                    a0[PK_BIN_SXX] += f0 * cxx; a0[PK_BIN_SXY] += f0 * cxy; a0[PK_BIN_SYY] += f0 * cyy;
                    a1[PK_BIN_SXX] += f1 * cxx; a1[PK_BIN_SXY] += f1 * cxy; a1[PK_BIN_SYY] += f1 * cyy;
                    a1[PK_BIN_MOP] += k1 > k0 ? b->mop[t] : 0.0;
                } else {
                    const double lo = b->lo[t], hi = b->hi[t], inv_len = 1.0 / (hi - lo);
                    for (int32_t k = k0; k <= k1; k++) {
                        double top = (k + 1) * g.h < hi ? (k + 1) * g.h : hi;
                        double bottom = k * g.h > lo ? k * g.h : lo;
                        double frac = (top - bottom) * inv_len;
                        double *a = bin_at(chunk, r, k);
                        a[PK_BIN_SXX] += frac * cxx; a[PK_BIN_SXY] += frac * cxy;
                        a[PK_BIN_SYY] += frac * cyy;
                        if (k > k0) a[PK_BIN_MOP] += b->mop[t];
                    }
                }
                sxx += cxx;
                sxy += cxy;
                syy += cyy;
                energy += b->energy[t];
                contacts += 1.0;
            }
        }
    }
    sums[G_SXX] += sxx; sums[G_SXY] += sxy; sums[G_SYY] += syy;
    sums[G_ENERGY] += energy; sums[G_CONTACTS] += contacts;
    return 0;
}

/* The bins the disks i0 .. i1 (i0 < i1) and their contact segments reach: from
 * the bin of their lowest centre to that of their highest, widened by the
 * ghosts, within the box's padded range -ghost .. n_bins + ghost. Storage
 * follows the cells along y, so a chunk holds a band of the box; disks that
 * crossed y = 0 or L since the list was built stretch it to the whole box. */
static bin_range chunk_bins(const double *restrict y, size_t i0, size_t i1, bin_grid g,
                            int32_t ghost, int32_t n_bins)
{
    double lo = y[i0], hi = y[i0];
    for (size_t i = i0 + 1; i < i1; i++) {
        lo = y[i] < lo ? y[i] : lo;
        hi = y[i] > hi ? y[i] : hi;
    }
    bin_range r = { -ghost, n_bins + ghost };
    /* a NaN or a position outside [0, L) (refused by the checks): all of it */
    if (!(lo >= 0.0 && hi * g.inv_h < (double)n_bins + 1.0)) return r;
    const int32_t k_lo = floor_index(lo, g) - ghost, k_hi = floor_index(hi, g) + 1 + ghost;
    r.lo = k_lo > r.lo ? k_lo : r.lo;
    r.hi = k_hi < r.hi ? k_hi : r.hi;
    return r;
}

int pk_sampler_accumulate(void *ctx, long step, const pk_particles *p, const pk_box *box,
                          const pk_nlist *nl, const double *vx, const double *force_x)
{
    pk_sampler *s = ctx;
    if (!s || !p || !box || !nl || (p->n && (!vx || !force_x))) return PK_ERR_ARG;
    if (box->L != s->L) return PK_ERR_ARG;
    const double inv_h = 1.0 / s->h;
    const int32_t ghost = ghost_bins(pk_nlist_sigma_max(nl), inv_h);
    const bin_grid g = { s->h, inv_h };
    const size_t n = p->n, nb = s->n_bins;
    const size_t nchunk = (n + SAMPLE_CHUNK - 1) / SAMPLE_CHUNK;
    if (nchunk + 1 > s->chunk_slots) {
        bin_range *r = realloc(s->chunk_range, (nchunk + 1) * sizeof *r);
        if (r) s->chunk_range = r;
        size_t *o = realloc(s->chunk_offset, (nchunk + 1) * sizeof *o);
        if (o) s->chunk_offset = o;
        if (!r || !o) return PK_ERR_ALLOC;
        s->chunk_slots = nchunk + 1;
    }
    bin_range *range = s->chunk_range;
    size_t *offset = s->chunk_offset;
    #pragma omp parallel for schedule(static) if(nchunk > 1)
    for (size_t c = 0; c < nchunk; c++) {
        const size_t i0 = c * SAMPLE_CHUNK, i1 = i0 + SAMPLE_CHUNK < n ? i0 + SAMPLE_CHUNK : n;
        range[c] = chunk_bins(p->y, i0, i1, g, ghost, (int32_t)nb);
    }
    offset[0] = 0;
    for (size_t c = 0; c < nchunk; c++)
        offset[c + 1] = offset[c] + (size_t)(range[c].hi - range[c].lo) * PK_BIN_NQ + G_NQ;
    if (offset[nchunk] > s->chunk_cap) {
        double *q = realloc(s->chunk_acc, offset[nchunk] * sizeof *q);
        if (!q) return PK_ERR_ALLOC;
        s->chunk_acc = q;
        s->chunk_cap = offset[nchunk];
    }
    /* each pair once: the half list, with the forces the step computed */
    const pk_half *half = pk_nlist_half_(nl);

    int beyond = 0;
    /* static: as in the step, each thread takes a contiguous share of the
     * disks, so it samples those whose data the step just left in its cache
     * (dynamic scheduling cost 2-3% of the run at two threads) */
    #pragma omp parallel for schedule(static) reduction(|:beyond) if(nchunk > 1)
    for (size_t c = 0; c < nchunk; c++) {
        pair_batch b;   /* ~40 KB of stack per thread */
        disk_batch db;
        const bin_range r = range[c];
        double *chunk = s->chunk_acc + offset[c];
        double *sums = chunk + (size_t)(r.hi - r.lo) * PK_BIN_NQ;
        memset(chunk, 0, (offset[c + 1] - offset[c]) * sizeof *chunk);
        size_t i0 = c * SAMPLE_CHUNK, i1 = (c + 1) * SAMPLE_CHUNK < n ? (c + 1) * SAMPLE_CHUNK : n;
        beyond |= add_disks(chunk, r, g, p, vx, force_x, i0, i1, &db)
               || add_pairs(chunk, r, sums, g, half, p, box, i0, i1, &b);
    }
    /* the list's sigma_max bounds what a consistent state reaches */
    if (beyond) return PK_ERR_ARG;
    double glob[G_NQ] = {0};
    for (size_t c = 0; c < nchunk; c++) {
        const bin_range r = range[c];
        const double *chunk = s->chunk_acc + offset[c];
        /* bin r.lo + k, wrapped (r.lo >= -ghost > -n_bins - ghost) */
        size_t into = (size_t)(((ptrdiff_t)r.lo % (ptrdiff_t)nb + (ptrdiff_t)nb) % (ptrdiff_t)nb);
        const size_t used = (size_t)(r.hi - r.lo);
        for (size_t k = 0; k < used; k++) {
            for (int q = 0; q < PK_BIN_NQ; q++)
                s->bins[into * PK_BIN_NQ + q] += chunk[k * PK_BIN_NQ + q];
            into = into + 1 == nb ? 0 : into + 1;
        }
        for (int q = 0; q < G_NQ; q++) glob[q] += chunk[used * PK_BIN_NQ + q];
    }
    s->n_samples++;
    if (s->rows < s->series_cap) {
        double *row = s->series + s->rows * PK_SERIES_NQ;
        double inv_area = 1.0 / (box->L * box->L);
        row[PK_SERIES_STEP] = (double)step;
        row[PK_SERIES_SXX] = glob[G_SXX] * inv_area;
        row[PK_SERIES_SXY] = glob[G_SXY] * inv_area;
        row[PK_SERIES_SYY] = glob[G_SYY] * inv_area;
        row[PK_SERIES_ENERGY] = glob[G_ENERGY];
        row[PK_SERIES_CONTACTS] = glob[G_CONTACTS];
        s->rows++;
    } else {
        s->overflow++;
    }
    return PK_OK;
}

int pk_sampler_sample(pk_sampler *s, long step, const pk_particles *p, const pk_box *box,
                      const pk_nlist *nl, const double *vx, double *force_x, double *force_y)
{
    if (!s || !p || !box || !nl || (p->n && (!vx || !force_x || !force_y))) return PK_ERR_ARG;
    if (p->n == 0) return PK_OK;
    int st = pk_forces_(p, box, nl, force_x, force_y);
    return st ? st : pk_sampler_accumulate(s, step, p, box, nl, vx, force_x);
}
