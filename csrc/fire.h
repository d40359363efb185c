/* fire.h (public) - FIRE 2.0 energy minimisation (Guenole et al., Comput. Mater. Sci.
 * 173, 109584 (2020)) with the semi-implicit Euler integrator, unit masses,
 * and the classic parameters of Bitzek et al., PRL 97, 170201 (2006) as
 * defaults. Converged when max_i |F_i| < ftol.
 */
#ifndef PK_FIRE_H
#define PK_FIRE_H

#include "box.h"
#include "neighbors.h"
#include "particles.h"

typedef struct pk_fire_params {
    double ftol;          /* > 0: convergence on the max per-disk force */
    long max_steps;       /* >= 0 */
    double dt_init;       /* initial time step, > 0 */
    double dt_max;        /* >= dt_init */
    double dt_min;        /* in (0, dt_init] */
    long n_min;           /* steps with P > 0 before dt grows (N_delay) */
    double f_inc;         /* > 1 */
    double f_dec;         /* in (0, 1) */
    double alpha0;        /* in (0, 1) */
    double f_alpha;       /* in (0, 1] */
    long n_negative_max;  /* give up after this many consecutive P <= 0 */
    int initial_delay;    /* no dt decrease during the first n_min steps */
} pk_fire_params;

typedef struct pk_fire_report {
    int converged;        /* 1 when max force < ftol */
    long steps;           /* FIRE iterations done */
    double max_force;     /* at the returned state */
    double energy;        /* at the returned state */
    long rebuilds;        /* neighbour-list rebuilds */
} pk_fire_report;

/* The defaults listed in fire.h's header comment. */
pk_fire_params pk_fire_default_params(void);

/* Relax p in place (positions change, disks may be reordered along with
 * nothing else). work: 4 * p->n doubles, caller-owned.
 * Returns PK_ERR_ARG for parameters out of range, PK_ERR_NONFINITE on
 * divergence; non-convergence within max_steps is not an error: check
 * report->converged. */
int pk_fire_minimize(pk_particles *p, const pk_box *box, pk_nlist *nl,
                     const pk_fire_params *prm, double *work, pk_fire_report *report);

#endif
