/* fire.c - see fire.h. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "contacts_internal.h"
#include "fastmath_internal.h"
#include "fire.h"
#include "forces_internal.h"
#include "parallel_internal.h"
#include "simd_internal.h"
#include "status.h"

/* dt_max = 0.5 rather than 1.0: for these harmonic disks (k = m = 1) steps
 * near 1 are at the edge of the semi-implicit Euler stability limit and
 * FIRE keeps resetting; 0.5 converges to 1e-12 in 6-15x fewer steps from
 * random packings at phi = 0.82 - 0.90. */
pk_fire_params pk_fire_default_params(void)
{
    pk_fire_params prm = {
        .ftol = 1e-12, .max_steps = 1000000, .dt_init = 0.1, .dt_max = 0.5,
        .dt_min = 2e-3, .n_min = 5, .f_inc = 1.1, .f_dec = 0.5, .alpha0 = 0.1,
        .f_alpha = 0.99, .n_negative_max = 2000, .initial_delay = 1,
    };
    return prm;
}

static int valid(const pk_fire_params *q)
{
    return q->ftol > 0.0 && q->max_steps >= 0 && q->dt_init > 0.0
        && q->dt_max >= q->dt_init && q->dt_min > 0.0 && q->dt_min <= q->dt_init
        && q->n_min >= 0 && q->f_inc > 1.0 && q->f_dec > 0.0 && q->f_dec < 1.0
        && q->alpha0 > 0.0 && q->alpha0 < 1.0 && q->f_alpha > 0.0
        && q->f_alpha <= 1.0 && q->n_negative_max > 0;
}

/* P = F.v, |F|^2, |v|^2 and max_i |F_i|^2 in fixed-chunk order. */
static void powers(size_t n, const double *vx, const double *vy, const double *fx,
                   const double *fy, double out[4], double *partial)
{
    size_t nchunk = pk_n_chunks(n);
    /* order bits (fastmath_internal.h): a NaN force stays the maximum */
    int64_t fmax_bits = 0;
    #pragma omp parallel for schedule(static) reduction(max:fmax_bits) if(n >= PK_PARALLEL_MIN)
    for (size_t c = 0; c < nchunk; c++) {
        double a = 0.0, b = 0.0, d = 0.0;
        size_t end = (c + 1) * PK_CHUNK < n ? (c + 1) * PK_CHUNK : n;
        for (size_t i = c * PK_CHUNK; i < end; i++) {
            double f2 = fx[i] * fx[i] + fy[i] * fy[i];
            a += fx[i] * vx[i] + fy[i] * vy[i];
            b += f2;
            d += vx[i] * vx[i] + vy[i] * vy[i];
            const int64_t b2 = pk_order_bits(f2);
            fmax_bits = b2 > fmax_bits ? b2 : fmax_bits;
        }
        partial[3 * c] = a; partial[3 * c + 1] = b; partial[3 * c + 2] = d;
    }
    out[0] = out[1] = out[2] = 0.0;
    for (size_t c = 0; c < nchunk; c++)
        for (int k = 0; k < 3; k++) out[k] += partial[3 * c + k];
    out[3] = pk_from_order_bits(fmax_bits);
}

/* v += dt F and, per chunk, sum |v|^2 (the same chunks and order as powers). */
static double kick(size_t n, double dt, double *restrict vx, double *restrict vy,
                   const double *restrict fx, const double *restrict fy,
                   double *restrict partial)
{
    size_t nchunk = pk_n_chunks(n);
    #pragma omp parallel for schedule(static) if(n >= PK_PARALLEL_MIN)
    for (size_t c = 0; c < nchunk; c++) {
        double d = 0.0;
        size_t end = (c + 1) * PK_CHUNK < n ? (c + 1) * PK_CHUNK : n;
        for (size_t i = c * PK_CHUNK; i < end; i++) {
            const double a = vx[i] + dt * fx[i], b = vy[i] + dt * fy[i];
            vx[i] = a;
            vy[i] = b;
            d += a * a + b * b;
        }
        partial[c] = d;
    }
    double out = 0.0;
    for (size_t c = 0; c < nchunk; c++) out += partial[c];
    return out;
}

/* FIRE mixing and the position update, wrapped; returns the order bits
 * (fastmath_internal.h) of the largest squared displacement since the list build, as
 * pk_nlist_update would find it with no flow (a_i = g y_i). */
static PK_SIMD_CLONES __attribute__((noinline)) int64_t
mix_move_range(size_t i0, size_t i1, double alpha, double mix, double dt, double L,
               double off, double strain, double off_ref, double *restrict x,
               double *restrict y,
               double *restrict vx, double *restrict vy, const double *restrict fx,
               const double *restrict fy, const double *restrict xref,
               const double *restrict yref)
{
    const double inv_L = 1.0 / L;
    int64_t m = 0;
    for (size_t i = i0; i < i1; i++) {
        const double a = (1.0 - alpha) * vx[i] + mix * fx[i];
        const double b = (1.0 - alpha) * vy[i] + mix * fy[i];
        vx[i] = a;
        vy[i] = b;
        pk_move(x[i], y[i], dt * a, dt * b, L, off, &x[i], &y[i]);
        const int64_t d2 = pk_order_bits(pk_list_displacement2(
            x[i], y[i], xref[i], yref[i], pk_list_affine_x(strain, y[i], 0.0, 0.0), L, inv_L,
            off_ref));
        m = d2 > m ? d2 : m;
    }
    return m;
}

static double mix_move(pk_particles *p, const pk_box *box, pk_nlist *nl, double alpha,
                       double mix, double dt, double *vx, double *vy,
                       const double *fx, const double *fy)
{
    const size_t n = p->n;
    const double *xref = pk_nlist_xref_(nl), *yref = pk_nlist_yref_(nl);
    int64_t m = 0;
    #pragma omp parallel reduction(max:m) if(n >= PK_PARALLEL_MIN)
    {
        size_t lo, hi;
        pk_thread_share(n, &lo, &hi);
        const int64_t r = mix_move_range(lo, hi, alpha, mix, dt, box->L, box->offset,
                                         pk_nlist_strain(nl, box->offset),
                                         pk_nlist_offset_ref_(nl), p->x, p->y, vx, vy, fx,
                                         fy, xref, yref);
        m = r > m ? r : m;
    }
    return pk_from_order_bits(m);
}

int pk_fire_minimize(pk_particles *p, const pk_box *box, pk_nlist *nl,
                     const pk_fire_params *prm, double *work, pk_fire_report *rep)
{
    if (!p || !box || !nl || !prm || !rep || (p->n > 0 && !work)) return PK_ERR_ARG;
    if (!valid(prm)) return PK_ERR_ARG;
    memset(rep, 0, sizeof *rep);
    size_t n = p->n;
    if (n == 0) { rep->converged = 1; return PK_OK; }
    double *vx = work, *vy = work + n, *fx = work + 2 * n, *fy = work + 3 * n;
    double *extra[4] = { vx, vy, fx, fy };
    double *partial = malloc(3 * pk_n_chunks(n) * sizeof *partial);
    if (!partial) return PK_ERR_ALLOC;
    memset(vx, 0, 2 * n * sizeof *vx);
    const double L = box->L;
    double dt = prm->dt_init, alpha = prm->alpha0;
    long n_pos = 0, n_neg = 0;
    int rebuilt, st;
    pk_observables obs;
    if ((st = pk_nlist_update(nl, p, box, 0.0, 0.0, 0.0, extra, 4, &rebuilt))) goto done;
    rep->rebuilds += rebuilt;
    if ((st = pk_forces_(p, box, nl, fx, fy))) goto done;

    for (long step = 0;; step++) {
        double pw[4];
        powers(n, vx, vy, fx, fy, pw, partial);
        if (!(pw[1] <= DBL_MAX) || !(pw[3] <= DBL_MAX)) { st = PK_ERR_NONFINITE; goto done; }
        rep->max_force = sqrt(pw[3]);
        if (rep->max_force < prm->ftol) { rep->converged = 1; break; }
        if (step >= prm->max_steps) break;
        if (pw[0] > 0.0) {
            n_pos++;
            n_neg = 0;
            if (n_pos > prm->n_min) {
                dt = dt * prm->f_inc < prm->dt_max ? dt * prm->f_inc : prm->dt_max;
                alpha *= prm->f_alpha;
            }
        } else {
            n_pos = 0;
            if (++n_neg > prm->n_negative_max) break;
            if (!(prm->initial_delay && step < prm->n_min)) {
                if (dt * prm->f_dec >= prm->dt_min) dt *= prm->f_dec;
                alpha = prm->alpha0;
            }
            /* step back half a step and stop */
            for (size_t i = 0; i < n; i++) {
                p->x[i] -= 0.5 * dt * vx[i];
                p->y[i] -= 0.5 * dt * vy[i];
                vx[i] = vy[i] = 0.0;
                pk_wrap(&p->x[i], &p->y[i], L, box->offset);
            }
        }
        /* semi-implicit Euler with FIRE mixing; |v| after the kick */
        const double v2 = kick(n, dt, vx, vy, fx, fy, partial);
        double mix = pw[1] > 0.0 ? alpha * sqrt(v2 / pw[1]) : 0.0;
        /* the move also finds the largest displacement since the list build;
         * rebuild exactly when pk_nlist_update would */
        const double d2 = mix_move(p, box, nl, alpha, mix, dt, vx, vy, fx, fy);
        if (pk_nlist_stale(nl, d2, pk_nlist_strain(nl, box->offset), 0.0)) {
            if ((st = pk_nlist_build(nl, p, box, extra, 4))) goto done;
            rep->rebuilds++;
        }
        if ((st = pk_forces_(p, box, nl, fx, fy))) goto done;
        rep->steps = step + 1;
    }
    /* the energy at the returned state, whose pair forces the list holds */
    if ((st = pk_contact_observables_(p, box, nl, &obs))) goto done;
    rep->energy = obs.energy;
done:
    free(partial);
    return st;
}
