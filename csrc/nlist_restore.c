/* nlist_restore.c - a list's checkpoint: its reference positions out, and a
 * list rebuilt from saved ones (neighbors.h). */
#include <string.h>

#include "neighbors_internal.h"
#include "status.h"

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
    int st = pk_nlist_build_from_(nl, (pk_particles *)p, box, NULL, 0, 0, xref, yref, offset_ref);
    if (!st) nl->time = time;
    return st;
}

