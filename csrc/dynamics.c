/* dynamics.c - the overdamped run loop (dynamics.h): the Euler update fused
 * with the force kernel (forces.c), and the list checks of each step. */
#include <float.h>
#include <stdint.h>
#include <string.h>

#include "dynamics.h"
#include "fastmath_internal.h"
#include "forces_internal.h"
#include "pair_internal.h"
#include "parallel_internal.h"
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

/* One fused force + Euler step, with 'update' one of update_of (compiled
 * for its flow, what it stores and whether it checks the displacements):
 * the force kernel's blocks (forces_internal.h), each block's forces
 * followed at once by its updates, while its pair forces are in cache. */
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
        pk_force_share_(n, h, x, y, L, inv_L, off, &s, &e, &head, &tail);
        double sfx[PK_BLOCK], sfy[PK_BLOCK];
        for (size_t b0 = s; b0 < e; b0 += PK_BLOCK) {
            const size_t b1 = b0 + PK_BLOCK < e ? b0 + PK_BLOCK : e;
            const size_t p0 = b0 > head ? b0 : head, pe = b1 < tail ? b1 : tail;
            pk_block_forces_(b0, p0, pe, b1, h, start, x, y, L, inv_L, off, sfx, sfy);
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
 * positions (neighbors_internal.h), and a stale list takes no step.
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
