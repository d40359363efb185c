/* dynamics.h - overdamped ("reservoir drag") dynamics under an imposed flow (public;
 * box.h says which headers are public).
 *
 *   v_i = u(r_i) + F_i / eta,   r_i(t + dt) = r_i(t) + dt v_i   (eta = 1)
 *
 * Flows: none; Kolmogorov u = (A sin(q y), 0); simple shear u = (gdot y, 0)
 * with Lees-Edwards images whose offset advances by gdot L dt per step.
 * Force evaluation and update are fused in one pass over the disks, reading
 * the old positions and writing the new ones into a second buffer, so every
 * disk's update is independent of the thread count.
 */
#ifndef PK_DYNAMICS_H
#define PK_DYNAMICS_H

#include "box.h"
#include "neighbors.h"
#include "particles.h"

typedef enum pk_flow_kind {
    PK_FLOW_NONE = 0,
    PK_FLOW_KOLMOGOROV = 1,
    PK_FLOW_SHEAR = 2
} pk_flow_kind;

typedef struct pk_flow {
    pk_flow_kind kind;
    double amplitude;   /* Kolmogorov A >= 0 */
    double q;           /* Kolmogorov wave number 2 pi n / L */
    double rate;        /* shear rate gdot >= 0, gdot dt <= 1/4 (neighbors.h) */
} pk_flow;

/* Called on the steps whose global index 'step' is a multiple of 'every',
 * with the state *before* that step's update, the step's velocities v_x and
 * each disk's net contact force F_x (storage order), and the list's pair
 * forces (pk_half fxy) of that state; a non-zero return stops the run and is
 * passed on. */
typedef int (*pk_sample_fn)(void *ctx, long step, const pk_particles *p, const pk_box *box,
                            const pk_nlist *nl, const double *vx, const double *force_x);

typedef struct pk_run_io {
    /* in */
    double dt;              /* > 0 */
    long steps;             /* >= 0 */
    double max_step;        /* largest allowed displacement of a disk in one step */
    long step0;             /* global index of the first step (for sampling) */
    long every;             /* sample when (step0 + s) % every == 0; 0: never */
    pk_sample_fn sample;    /* may be NULL */
    void *sample_ctx;
    double *xbuf, *ybuf;    /* scratch, length n */
    double *vx, *vy;        /* out: velocities of the last step, length n */
    double *force_x;        /* scratch for the sampler, length n; needed with 'sample' */
    /* out */
    long steps_done;        /* (rebuilds: pk_nlist_builds before and after) */
    double worst_step;      /* largest displacement seen in the failing step */
} pk_run_io;

/* Advance io->steps steps. box->offset advances under shear. The neighbour
 * list is kept valid (rebuilt on demand; rebuilds reorder p, vx and vy, and
 * take the skin the list's adaptive rule picks, if it has one).
 * On PK_ERR_STEP_TOO_LARGE / PK_ERR_NONFINITE, p holds the last good state
 * and io->steps_done the steps completed. */
int pk_overdamped_run(pk_particles *p, pk_box *box, pk_nlist *nl,
                      const pk_flow *flow, pk_run_io *io);

#endif
