/* dynamics.c - see dynamics.h. */
#include <float.h>
#include <stdint.h>
#include <string.h>

#include "dynamics.h"
#include "fastmath.h"
#include "pair.h"
#include "parallel.h"
#include "status.h"
typedef struct step_out {
    double disp2;  /* max squared displacement since the list build, less a_i,
                      of the positions the step started from (when checked) */
    double step2;  /* max squared non-affine move dt^2 |F|^2 of the step (NaN if
                      any is NaN) */
    int stale;     /* pk_nlist_stale's verdict for those positions (dispatch) */
} step_out;

/* What the list's staleness check takes off each disk's displacement since
 * the build (neighbors.h): a_i = strain y_i (non-zero whenever the offset
 * moved since, whatever the flow now), plus time u(y_i) under Kolmogorov
 * flow; and the offset the reference positions were taken at. */
typedef struct list_frame {
    double strain, time, offset_ref;
} list_frame;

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

/* What a step stores besides the new positions (the last step of a run and
 * sample steps): the velocities, and for a sampler each disk's contact force
 * F_x as well (it bins the drag from it). */
enum { STORE_NONE, STORE_VELOCITY, STORE_VELOCITY_FORCE };

/* The Euler update of disks b0 .. b1 (kept out of the OpenMP region so that
 * gcc vectorises it); max2[0], max2[1] are raised to the order bits of the
 * largest squared non-affine step and (when CHECK) of the largest squared
 * displacement since the list build less a_i, of the positions before the
 * step: the check that the list was valid for the forces just computed. */
static inline __attribute__((always_inline)) void
update_block(size_t b0, size_t b1, const double *restrict x, const double *restrict y,
             const double *restrict xref, const double *restrict yref,
             const double *restrict sfx, const double *restrict sfy,
             double *restrict xn, double *restrict yn, double *restrict vxo,
             double *restrict vyo, double *restrict fxo, int64_t *restrict max2,
             double L, double off_next, list_frame lf, double dt, double A, double q,
             double rate, const int FLOW, const int STORE, const int CHECK)
{
    const double inv_L = 1.0 / L;
    int64_t m_step = max2[0], m_disp = max2[1];
    /* the sine in a loop of its own: its long dependency chain then overlaps
     * across disks instead of stalling the update */
    double ub[PK_BLOCK];
    if (FLOW == PK_FLOW_KOLMOGOROV)
        for (size_t i = b0; i < b1; i++) ub[i - b0] = pk_kolmogorov_u(A, q, y[i]);
    for (size_t i = b0; i < b1; i++) {
        const double xi = x[i], yi = y[i];
        const double u = FLOW == PK_FLOW_KOLMOGOROV ? ub[i - b0]
                       : FLOW == PK_FLOW_SHEAR ? rate * yi : 0.0;
        const double vx = u + sfx[i - b0], vy = sfy[i - b0];
        if (STORE >= STORE_VELOCITY) { vxo[i] = vx; vyo[i] = vy; }
        if (STORE == STORE_VELOCITY_FORCE) fxo[i] = sfx[i - b0];
        /* only the non-affine part F/eta can carry a disk through a contact */
        const double fx = sfx[i - b0], fy = sfy[i - b0];
        const int64_t s2 = pk_order_bits(dt * dt * (fx * fx + fy * fy));
        pk_move(xi, yi, dt * vx, dt * vy, L, off_next, &xn[i], &yn[i]);
        m_step = s2 > m_step ? s2 : m_step;
        if (CHECK) {
            const double ax = pk_list_affine_x(lf.strain, yi, lf.time,
                                               FLOW == PK_FLOW_KOLMOGOROV ? u : 0.0);
            const int64_t d2 = pk_order_bits(pk_list_displacement2(
                xi, yi, xref[i], yref[i], ax, L, inv_L, lf.offset_ref));
            m_disp = d2 > m_disp ? d2 : m_disp;
        }
    }
    max2[0] = m_step;
    max2[1] = m_disp;
}

#define UPDATE_ARGS size_t b0, size_t b1, const double *restrict x,                 \
    const double *restrict y, const double *restrict xref, const double *restrict yref, \
    const double *restrict sfx, const double *restrict sfy, double *restrict xn,    \
    double *restrict yn, double *restrict vxo, double *restrict vyo,                \
    double *restrict fxo, int64_t *restrict max2, double L, double off_next,       \
    list_frame lf, double dt, double A, double q, double rate
#define DEFINE_UPDATE(F, S, C)                                                       \
    static PK_SIMD_CLONES __attribute__((noinline)) void                            \
    update_##F##_##S##_##C(UPDATE_ARGS)                                              \
    {                                                                                \
        update_block(b0, b1, x, y, xref, yref, sfx, sfy, xn, yn, vxo, vyo, fxo,      \
                     max2, L, off_next, lf, dt, A, q, rate, F, S, C);                \
    }
#define DEFINE_UPDATES_OF(F, S) DEFINE_UPDATE(F, S, 0) DEFINE_UPDATE(F, S, 1)
#define DEFINE_UPDATES(F) DEFINE_UPDATES_OF(F, 0) DEFINE_UPDATES_OF(F, 1) DEFINE_UPDATES_OF(F, 2)
DEFINE_UPDATES(0) DEFINE_UPDATES(1) DEFINE_UPDATES(2)
#define UPDATES_OF(F, S) { update_##F##_##S##_0, update_##F##_##S##_1 }
#define UPDATES(F) { UPDATES_OF(F, 0), UPDATES_OF(F, 1), UPDATES_OF(F, 2) }
typedef void (*update_fn)(UPDATE_ARGS);
/* [flow kind][store][check] */
static const update_fn update_of[3][3][2] = { UPDATES(0), UPDATES(1), UPDATES(2) };

/* Pair forces owned by disks p0 .. pe, then the force sums of disks b0 .. b1
 * into sfx, sfy. */
static PK_SIMD_CLONES __attribute__((noinline)) void
block_forces(size_t b0, size_t p0, size_t pe, size_t b1, const pk_half *h,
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

/* Inside a parallel region: this thread's range [s, e) of whole blocks
 * (pk_half's rperm is per block), split as [s, head) [head, tail) [tail, e).
 * Rows only read pairs owned by their own or earlier disks, so the pairs that
 * another thread's rows read are those owned here with a partner >= e: the
 * first blocks' (they meet the last disks across the periodic edge; head ends
 * after the last such block in the first half of the range) and those of the
 * tail (from the first block after head with a partner reaching e).
 * Both are computed before a barrier; the middle's pairs go block by block. */
static inline void thread_range(size_t n, const pk_half *h, const double *x,
                                const double *y, double L, double inv_L, double off,
                                size_t *s_out, size_t *e_out, size_t *head_out,
                                size_t *tail_out)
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

int pk_half_forces_(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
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
        thread_range(n, h, x, y, L, inv_L, off, &s, &e, &head, &tail);
        for (size_t b0 = s; b0 < e; b0 += PK_BLOCK) {
            const size_t b1 = b0 + PK_BLOCK < e ? b0 + PK_BLOCK : e;
            const size_t p0 = b0 > head ? b0 : head, pe = b1 < tail ? b1 : tail;
            block_forces(b0, p0, pe, b1, h, start, x, y, L, inv_L, off, fx + b0, fy + b0);
        }
    }
    return PK_OK;
}

/* One fused force + Euler step, with 'update' one of update_of (compiled
 * for its flow, what it stores and whether it checks the displacements).
 *
 * Each thread takes a contiguous range [s, e) of disks. Pairs are computed
 * once (by the owner, the smaller storage index) into h->fxy; each disk's
 * force is then the sum of its row's slots in the list (tag) order, which
 * gives exactly the bits of the full-list sum. Within a range the work goes
 * block by block (pairs owned by the block, then the block's sums and
 * updates: its rows only need pairs owned by this or earlier blocks), so the
 * pair forces are still in cache when summed. Pairs owned by disks of the
 * range's tail that reach beyond e are computed first, before a barrier,
 * so that the next range can read them. */
static step_out
fused_step(const pk_particles *p, const pk_half *h, const double *restrict xref,
           const double *restrict yref, const int32_t *restrict start,
           double *restrict xn, double *restrict yn,
           double *restrict vxo, double *restrict vyo, double *restrict fxo, double L,
           double off, double off_next, list_frame lf, double dt, const pk_flow *flow,
           update_fn update)
{
    const double *restrict x = p->x, *restrict y = p->y;
    const double inv_L = 1.0 / L, A = flow->amplitude, q = flow->q, rate = flow->rate;
    const size_t n = p->n;
    int64_t disp2 = 0, step2 = 0;
    #pragma omp parallel reduction(max:disp2, step2) if(n >= PK_PARALLEL_MIN)
    {
        size_t s, e, head, tail;
        thread_range(n, h, x, y, L, inv_L, off, &s, &e, &head, &tail);
        double sfx[PK_BLOCK], sfy[PK_BLOCK];
        for (size_t b0 = s; b0 < e; b0 += PK_BLOCK) {
            const size_t b1 = b0 + PK_BLOCK < e ? b0 + PK_BLOCK : e;
            const size_t p0 = b0 > head ? b0 : head, pe = b1 < tail ? b1 : tail;
            block_forces(b0, p0, pe, b1, h, start, x, y, L, inv_L, off, sfx, sfy);
            int64_t max2[2] = { step2, disp2 };
            update(b0, b1, x, y, xref, yref, sfx, sfy, xn, yn, vxo, vyo, fxo, max2, L,
                   off_next, lf, dt, A, q, rate);
            step2 = max2[0];
            disp2 = max2[1];
        }
    }
    step_out out = { pk_from_order_bits(disp2), pk_from_order_bits(step2), 0 };
    return out;
}

/* One step from p (in box, on list nl) into (xn, yn), storing what 'store'
 * says into vx, vy, fx; o.stale is pk_nlist_stale's verdict for p's
 * positions (neighbors.h), and a stale list takes no step.
 *
 * *bound >= the largest displacement less a_i of p's positions (INFINITY:
 * unknown). The displacements are computed only when the bound cannot show
 * the list fresh, and *bound is advanced to one for the new positions: the
 * change of d - a in a step is dt F_x less the x-parts of a's change, g dt
 * F_y from the sheared frame (plus rate dt^2 F_y as g grows) and (T + dt)
 * (u(y') - u(y)), at most (T + dt) |u'| dt |F_y|, from the advection; so it
 * is at most dt |F| (1 + |g| + rate dt + (T + dt) |u'|). The relative and
 * absolute margins cover the rounding of the computed displacements and of
 * the position updates. */
static step_out dispatch(const pk_particles *p, const pk_box *box, pk_nlist *nl,
                         double *xn, double *yn, double *vx, double *vy, double *fx,
                         double off_next, double dt, const pk_flow *flow, int store,
                         double *bound)
{
    const double L = box->L, off = box->offset;
    const list_frame lf = { pk_nlist_strain(nl, off), pk_nlist_time(nl),
                            pk_nlist_offset_ref_(nl) };
    /* the bound on |u'| of the flow's a_i = T u(y_i) */
    const double gradient = flow->kind == PK_FLOW_KOLMOGOROV
                          ? fabs(flow->amplitude * flow->q) : 0.0;
    const double advection = lf.time * gradient;
    /* stale whatever the displacements: the strain bound, or the flow's
     * terms alone reach the skin */
    step_out o = { 0.0, 0.0, pk_nlist_stale(nl, 0.0, lf.strain, advection) };
    if (o.stale) return o;
    const int check = pk_nlist_stale(nl, *bound * *bound, lf.strain, advection) != 0;
    o = fused_step(p, pk_nlist_half_(nl), pk_nlist_xref_(nl), pk_nlist_yref_(nl),
                   pk_nlist_start(nl), xn, yn, vx, vy, fx, L, off, off_next, lf, dt, flow,
                   update_of[flow->kind][store][check]);
    if (check && (o.stale = pk_nlist_stale(nl, o.disp2, lf.strain, advection))) return o;
    const double rate = flow->kind == PK_FLOW_SHEAR ? fabs(flow->rate) : 0.0;
    const double c = 1.0 + fabs(lf.strain) + rate * dt + (lf.time + dt) * gradient;
    *bound = (check ? sqrt(o.disp2) : *bound)
           + c * sqrt(o.step2) * (1.0 + 1e-9) + 16.0 * DBL_EPSILON * L;
    return o;
}

int pk_overdamped_run(pk_particles *p, pk_box *box, pk_nlist *nl,
                      const pk_flow *flow, pk_run_io *io)
{
    if (!p || !box || !nl || !flow || !io) return PK_ERR_ARG;
    io->steps_done = 0;
    io->worst_step = 0.0;
    if (!(io->dt > 0.0) || io->steps < 0 || !(io->max_step > 0.0) || io->every < 0)
        return PK_ERR_ARG;
    if (flow->kind != PK_FLOW_NONE && flow->kind != PK_FLOW_KOLMOGOROV
        && flow->kind != PK_FLOW_SHEAR)
        return PK_ERR_ARG;
    /* the list reads the strain since its build off the wrapped offset */
    if (flow->kind == PK_FLOW_SHEAR && !(fabs(flow->rate) * io->dt <= 0.25))
        return PK_ERR_ARG;
    if (p->n == 0 || io->steps == 0) return PK_OK;
    if (!io->xbuf || !io->ybuf || !io->vx || !io->vy) return PK_ERR_ARG;
    if (io->sample && io->every > 0 && !io->force_x) return PK_ERR_ARG;

    double *const x_home = p->x, *const y_home = p->y;
    double *xb = io->xbuf, *yb = io->ybuf;
    double *extra[2] = { io->vx, io->vy };
    const double L = box->L, dt = io->dt;
    const double shift_per_step = flow->kind == PK_FLOW_SHEAR ? flow->rate * L * dt : 0.0;
    const double max_step2 = io->max_step * io->max_step;
    int st = PK_OK;

    /* a list for this n and L; whether it still holds every pair that can
     * touch is checked by each step, for the positions it starts from */
    if ((st = pk_nlist_ensure(nl, p, box, extra, 2, NULL))) goto done;
    /* >= the largest displacement less a_i of the positions a step starts
     * from (dispatch; unknown for those this run was given): while it shows
     * the list fresh, the steps skip computing the displacements; the list
     * is still rebuilt at exactly the steps where they would show it stale */
    double bound = INFINITY;

    for (long s = 0; s < io->steps; s++) {
        long global = io->step0 + s;
        int sample = io->sample && io->every > 0 && global % io->every == 0;
        int store = sample ? STORE_VELOCITY_FORCE
                  : s == io->steps - 1 ? STORE_VELOCITY : STORE_NONE;
        double off_next = box->offset + shift_per_step;
        if (off_next >= 0.5 * L) off_next -= L;
        if (off_next < -0.5 * L) off_next += L;  /* negative rates */
        step_out o = dispatch(p, box, nl, xb, yb, io->vx, io->vy, io->force_x, off_next, dt,
                              flow, store, &bound);
        /* a stale list: the step is taken again on a new one (it wrote
         * nothing that the new step does not overwrite) */
        if (o.stale) {
            pk_nlist_adapt_skin_(nl, dt, o.stale);
            if ((st = pk_nlist_build(nl, p, box, extra, 2))) goto done;
            bound = 0.0; /* the reference positions are these */
            o = dispatch(p, box, nl, xb, yb, io->vx, io->vy, io->force_x, off_next, dt, flow,
                         store, &bound);
        }
        if (!(o.step2 <= max_step2)) {
            io->worst_step = sqrt(o.step2);
            st = o.step2 == o.step2 && !isinf(o.step2) ? PK_ERR_STEP_TOO_LARGE
                                                        : PK_ERR_NONFINITE;
            goto done;
        }
        if (sample && (st = io->sample(io->sample_ctx, global, p, box, nl, io->vx,
                                       io->force_x)))
            goto done;
        double *t;
        t = p->x; p->x = xb; xb = t;
        t = p->y; p->y = yb; yb = t;
        box->offset = off_next;
        io->steps_done++;
        pk_nlist_advance_(nl, dt);
    }
done:
    if (p->x != x_home) {
        memcpy(x_home, p->x, p->n * sizeof *x_home);
        memcpy(y_home, p->y, p->n * sizeof *y_home);
        p->x = x_home;
        p->y = y_home;
    }
    return st;
}
