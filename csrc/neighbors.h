/* neighbors.h - cell list + Verlet list with a skin (public part).
 *
 * A full list (every pair stored for both disks) in CSR form: the neighbours
 * of disk i are nbr[start[i] .. start[i+1]). Each disk's neighbours are
 * sorted by tag, so a disk's force is summed in an order that depends on the
 * configuration only, never on the thread count or on when the list was
 * built (pairs beyond the cutoff contribute an exact +0).
 *
 * The list holds every pair with |r_ij| < Ri + Rj + skin at build time. How
 * long it stays valid: each disk's displacement since the build, d_i, is
 * taken less a displacement a_i along x that the flow accounts for, and the
 * list is stale once a pair could have closed the skin (sigma_max = the
 * largest Ri + Rj):
 *
 * - A moved Lees-Edwards offset (simple shear, or any earlier shear since
 *   the build): a_i = g y_i with g = (change of the offset) / L, the frame
 *   sheared with the box, where the images stand still. A pair's separation
 *   is M r~ with M = [[1, g], [0, 1]] and |M r~| >= s_min(g) |r~|, so no pair
 *   is missed while 2 max |d_i - a_i| + sigma_max (1 / s_min(g) - 1) < skin,
 *   1 / s_min = sqrt(1 + g^2/4) + |g|/2; and |g| < 1/4 keeps g unambiguous
 *   from the wrapped offset (with at most 1/4 of strain per step, g stays
 *   below 1/2 between two checks).
 * - A flow u(y) along x with |u'| <= G (Kolmogorov: G = A q): a_i also
 *   holds T u(y_i), T the time since the build. In the sheared frame r~_ij -
 *   r~_ij(0) = (d_i - a_i) - (d_j - a_j) + T (u(y_i) - u(y_j)), the last term
 *   at most T G |r_ij|, so no pair is missed while 2 max |d_i - a_i| +
 *   sigma_max (1 / s_min(g) - 1 + T G) < skin.
 * - No flow and no moved offset: the usual 2 max |d_i| < skin.
 *
 * The bounds hold for any history of the flow (a_i is only a choice), so T
 * needs no exactness, only reproducibility. The run loop (dynamics.c) checks
 * with its flow's a_i, and pk_nlist_update with the Kolmogorov flow it is
 * given, in the same bits: a list the next run would keep is kept.
 * Boxes with fewer than 3 x 3 cells use an all-pairs build (exact; O(n^2)),
 * which lists a pair when any Lees-Edwards row image is within reach.
 *
 * The code: neighbors.c (create, build, accessors), cells.c (the cell grid
 * and the cell-order storage), full_list.c (the Verlet rows), half_list.c
 * (the half list the force kernel reads), skin.c (staleness, the adaptive
 * skin, pk_nlist_update), nlist_restore.c (checkpoints); the declarations
 * they share are in neighbors_internal.h.
 */
#ifndef PK_NEIGHBORS_H
#define PK_NEIGHBORS_H

#include <stddef.h>

#include "box.h"
#include "particles.h"

typedef struct pk_nlist pk_nlist;

/* Create an empty list with skin > 0 (finite), adapted by the run loop when
 * adaptive != 0 (below), into *out. Returns PK_ERR_ARG for a bad skin or a
 * NULL out, PK_ERR_ALLOC when the struct cannot be allocated (*out is then
 * NULL). Destroy with pk_nlist_destroy (NULL is allowed). */
int pk_nlist_create(double skin, int adaptive, pk_nlist **out);
void pk_nlist_destroy(pk_nlist *nl);

/* The adaptive skin: before rebuilding a stale list the run loop sets
 *   skin' = sqrt(PK_SKIN_COST_RATIO * skin / steps),
 * steps = the steps the stale list lived, at most 2 skin, within
 * [PK_SKIN_MIN, PK_SKIN_MAX]. Why: a list whose criterion grows by v per
 * step lives skin / v steps, so a step costs about p0 + beta skin (its
 * pairs) + b v / skin (its share of a build), least at skin = sqrt((b /
 * beta) v); v is read off the stale list as skin / steps. b / beta =
 * PK_SKIN_COST_RATIO was measured (benchmarks/RESULTS.md: a build costs ~13
 * steps, and each d0 of skin ~0.6 of a step). The trajectory never depends
 * on the skin (the forces are the list's only use); the skins taken depend on
 * the trajectory alone, so runs, and resumed runs, rebuild at the same steps.
 * A stale list's verdict (skin.c): a list ended by the strain bound
 * |g| = 1/4 (or a NaN) says nothing about the skin, which is then kept.
 * The run loop adapts, and pk_nlist_update as it would when told the run's
 * time step; pk_nlist_ensure builds with the skin as it is. */
#define PK_SKIN_COST_RATIO 22.0
#define PK_SKIN_MIN 0.03
#define PK_SKIN_MAX 1.0

/* Rebuild if the skin criterion is violated, or if the list was never built
 * or was built for another n or L. A build reorders p (and the n_extra <= 8
 * arrays in extra, each of length p->n) along the cell order.
 * *rebuilt is set to 1 when a rebuild happened (it may be NULL). The
 * criterion is the run loop's for the runs the list serves: a_i = g y_i +
 * T A sin(q y_i), with A and q those of their Kolmogorov flow (0 and 0 for
 * any other flow), and with their time step dt > 0 an adaptive skin is
 * adapted before the rebuild as the run loop would; so looking at a run's
 * contacts between two of its parts changes no rebuild. dt = 0: no runs
 * (the skin as it is).
 * Errors: PK_ERR_ARG (non-finite A or q, dt < 0), PK_ERR_BOX_TOO_SMALL when
 * L <= 2 * (2 * max radius), PK_ERR_NONFINITE for a non-finite position,
 * PK_ERR_ALLOC (pk_nlist_failed_bytes says how much), PK_ERR_TOO_MANY_PAIRS. */
int pk_nlist_update(pk_nlist *nl, pk_particles *p, const pk_box *box, double amplitude,
                    double q, double dt, double **extra, int n_extra, int *rebuilt);

/* The skin the list was built with (its staleness is judged by that one). */
double pk_nlist_built_skin(const pk_nlist *nl);
long pk_nlist_builds(const pk_nlist *nl);
/* Total stored (directed) pairs. */
size_t pk_nlist_size(const pk_nlist *nl);
/* The size in bytes of the last allocation that failed (0 if none did). */
size_t pk_nlist_failed_bytes(const pk_nlist *nl);
/* The cells of the last build's grid (0: never built, or an all-pairs
 * build): at most max(4 n, 1024), so a dilute box costs O(n). */
size_t pk_nlist_cells(const pk_nlist *nl);
/* The bytes the list holds between builds (its arrays, cell grid included). */
size_t pk_nlist_bytes(const pk_nlist *nl);

/* Checkpoint support (nlist_restore.c): the reference positions and offset
 * of the last build and the time since (and pk_nlist_built_skin).
 * pk_nlist_restore rebuilds the list from saved reference positions with the
 * saved skin, without reordering, so a restarted run rebuilds at the same
 * steps as the original. xref, yref have length p->n. */
int pk_nlist_reference(const pk_nlist *nl, double *xref, double *yref,
                       double *offset_ref, double *time);
int pk_nlist_restore(pk_nlist *nl, const pk_particles *p, const pk_box *box,
                     const double *xref, const double *yref, double offset_ref,
                     double time, double skin);

#endif
