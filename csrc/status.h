/* status.h - status codes returned by every pykolm core function (public;
 * box.h says which headers are public).
 *
 * 0 is success; errors are negative. The core never prints, exits or aborts:
 * the Python layer maps these codes to exceptions in one place
 * (pykolm/_core.pyx: raise_on_status).
 */
#ifndef PK_STATUS_H
#define PK_STATUS_H

enum pk_status {
    PK_OK = 0,
    PK_ERR_ALLOC = -1,       /* memory allocation failed */
    PK_ERR_ARG = -2,         /* an argument is out of its documented range */
    PK_ERR_BOX_TOO_SMALL = -3, /* L <= 2 * max(Ri + Rj): minimum image is ambiguous */
    PK_ERR_NONFINITE = -4,   /* a position or force became NaN or infinite */
    PK_ERR_STEP_TOO_LARGE = -5, /* a disk moved further than the allowed step in one step */
    PK_ERR_TOO_MANY_PAIRS = -6  /* over 2^31 list entries or 2^28 pairs (32-bit slots) */
};

#endif
