/* dynamics.c - see dynamics.h. */
#include <string.h>

#include "dynamics.h"
#include "fastmath.h"
#include "pair.h"
#include "parallel.h"
#include "status.h"

double pk_flow_ux(const pk_flow *flow, double y)
{
    switch (flow->kind) {
    case PK_FLOW_KOLMOGOROV: return flow->amplitude * pk_sin(flow->q * y);
    case PK_FLOW_SHEAR: return flow->rate * y;
    default: return 0.0;
    }
}

typedef struct step_out {
    double disp2;  /* max squared displacement since the list was built */
    double step2;  /* max squared displacement in this step (NaN-propagating) */
} step_out;

/* One fused force + Euler step. FLOW and STORE_V are compile-time constants
 * at each call site, so the compiler emits a specialised loop for each. */
static inline __attribute__((always_inline)) step_out
fused_step(const pk_particles *p, const double *restrict xref,
           const double *restrict yref, const int32_t *restrict start,
           const int32_t *restrict nbr, double *restrict xn, double *restrict yn,
           double *restrict vxo, double *restrict vyo, double L, double off,
           double off_next, double dt, const pk_flow *flow, const int FLOW,
           const int STORE_V)
{
    const double *restrict x = p->x, *restrict y = p->y, *restrict rad = p->radius;
    const double inv_L = 1.0 / L, A = flow->amplitude, q = flow->q, rate = flow->rate;
    const size_t n = p->n;
    double disp2 = 0.0, step2 = 0.0;
    #pragma omp parallel for schedule(static) reduction(max:disp2, step2)
    for (size_t i = 0; i < n; i++) {
        const double xi = x[i], yi = y[i], ri = rad[i];
        double fx = 0.0, fy = 0.0;
        for (int32_t k = start[i]; k < start[i + 1]; k++) {
            const int32_t j = nbr[k];
            double dx, dy, fr;
            pk_pair(xi, yi, ri, x[j], y[j], rad[j], L, inv_L, off, &dx, &dy, &fr);
            fx += fr * dx;
            fy += fr * dy;
        }
        double u = FLOW == PK_FLOW_KOLMOGOROV ? A * pk_sin(q * yi)
                 : FLOW == PK_FLOW_SHEAR ? rate * yi : 0.0;
        double vx = u + fx, vy = fy;
        if (STORE_V) { vxo[i] = vx; vyo[i] = vy; }
        /* only the non-affine part F/eta can carry a disk through a contact */
        double s2 = dt * dt * (fx * fx + fy * fy);
        if (!(s2 <= step2)) step2 = s2;
        double xo = xi + dt * vx, yo = yi + dt * vy;
        pk_wrap(&xo, &yo, L, off_next);
        xn[i] = xo;
        yn[i] = yo;
        double ddx = xo - xref[i], ddy = yo - yref[i];
        pk_min_image(&ddx, &ddy, L, inv_L, off_next);
        double d2 = ddx * ddx + ddy * ddy;
        if (d2 > disp2) disp2 = d2;
    }
    step_out out = { disp2, step2 };
    return out;
}

static step_out dispatch(const pk_particles *p, const pk_nlist *nl, double *xref,
                         double *yref, double *xn, double *yn, double *vx, double *vy,
                         double L, double off, double off_next, double dt,
                         const pk_flow *flow, int store_v)
{
    const int32_t *start = pk_nlist_start(nl), *nbr = pk_nlist_neighbors(nl);
#define CALL(F, S) fused_step(p, xref, yref, start, nbr, xn, yn, vx, vy, L, off, \
                              off_next, dt, flow, F, S)
    switch (flow->kind) {
    case PK_FLOW_KOLMOGOROV:
        return store_v ? CALL(PK_FLOW_KOLMOGOROV, 1) : CALL(PK_FLOW_KOLMOGOROV, 0);
    case PK_FLOW_SHEAR:
        return store_v ? CALL(PK_FLOW_SHEAR, 1) : CALL(PK_FLOW_SHEAR, 0);
    default:
        return store_v ? CALL(PK_FLOW_NONE, 1) : CALL(PK_FLOW_NONE, 0);
    }
#undef CALL
}

int pk_overdamped_run(pk_particles *p, pk_box *box, pk_nlist *nl,
                      const pk_flow *flow, pk_run_io *io)
{
    if (!p || !box || !nl || !flow || !io) return PK_ERR_ARG;
    io->steps_done = 0;
    io->rebuilds = 0;
    io->worst_step = 0.0;
    if (!(io->dt > 0.0) || io->steps < 0 || !(io->max_step > 0.0) || io->every < 0)
        return PK_ERR_ARG;
    if (p->n == 0 || io->steps == 0) return PK_OK;
    if (!io->xbuf || !io->ybuf || !io->vx || !io->vy) return PK_ERR_ARG;

    double *const x_home = p->x, *const y_home = p->y;
    double *xb = io->xbuf, *yb = io->ybuf;
    double *extra[2] = { io->vx, io->vy };
    const double L = box->L, dt = io->dt, skin = pk_nlist_skin(nl);
    const double shift_per_step = flow->kind == PK_FLOW_SHEAR ? flow->rate * L * dt : 0.0;
    const double max_step2 = io->max_step * io->max_step;
    int rebuilt, need_rebuild = 0, st = PK_OK;

    /* the list may be stale on entry (new state, changed offset) */
    if ((st = pk_nlist_update(nl, p, box, extra, 2, &rebuilt))) goto done;
    io->rebuilds += rebuilt;

    for (long s = 0; s < io->steps; s++) {
        if (need_rebuild) {
            if ((st = pk_nlist_build(nl, p, box, extra, 2))) goto done;
            io->rebuilds++;
        }
        long global = io->step0 + s;
        int sample = io->sample && io->every > 0 && global % io->every == 0;
        int store_v = sample || s == io->steps - 1;
        double off_next = box->offset + shift_per_step;
        if (off_next >= 0.5 * L) off_next -= L;
        step_out o = dispatch(p, nl, pk_nlist_xref_(nl), pk_nlist_yref_(nl), xb, yb,
                              io->vx, io->vy, L, box->offset, off_next, dt, flow, store_v);
        if (!(o.step2 <= max_step2)) {
            io->worst_step = sqrt(o.step2);
            st = o.step2 == o.step2 && !isinf(o.step2) ? PK_ERR_STEP_TOO_LARGE
                                                        : PK_ERR_NONFINITE;
            goto done;
        }
        if (sample && (st = io->sample(io->sample_ctx, p, box, nl, io->vx, io->vy)))
            goto done;
        double *t;
        t = p->x; p->x = xb; xb = t;
        t = p->y; p->y = yb; yb = t;
        box->offset = off_next;
        io->steps_done++;
        double d_off = off_next - pk_nlist_offset_ref_(nl);
        d_off -= L * pk_nearest(d_off / L);
        need_rebuild = 2.0 * sqrt(o.disp2) + fabs(d_off) >= skin;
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
