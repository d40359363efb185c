/* box.h - periodic square box with Lees-Edwards images (public).
 *
 * Headers: the public ones (status.h, box.h, particles.h, parallel.h,
 * neighbors.h, contacts.h, dynamics.h, fire.h, sampling.h) are what
 * pykolm/_ccore.pxd declares; a header named *_internal.h is for the core's
 * own files only, and a function whose name ends in '_' is core-internal.
 *
 * The box is [0, L) x [0, L). The image of a point (x, y) one box up is
 * (x + offset, y + L): under simple shear at rate gdot the offset advances by
 * gdot * L * dt per step and is kept wrapped in [-L/2, L/2). With offset = 0
 * this is an ordinary periodic box. The minimum image and the wraps are in
 * box_internal.h.
 */
#ifndef PK_BOX_H
#define PK_BOX_H

typedef struct pk_box {
    double L;       /* box length, > 0 */
    double offset;  /* Lees-Edwards offset of the image above, in [-L/2, L/2) */
} pk_box;

#endif
