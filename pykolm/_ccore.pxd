# Declarations of the C core's public headers (csrc/*.h that are not
# *_internal.h). Contract: see each header.
from libc.stdint cimport int32_t

cdef extern from "status.h" nogil:
    enum pk_status:
        PK_OK
        PK_ERR_ALLOC
        PK_ERR_ARG
        PK_ERR_BOX_TOO_SMALL
        PK_ERR_NONFINITE
        PK_ERR_STEP_TOO_LARGE
        PK_ERR_TOO_MANY_PAIRS

cdef extern from "parallel.h" nogil:
    void pk_set_num_threads(int n)
    int pk_get_num_threads()
    int pk_have_openmp()

cdef extern from "box.h" nogil:
    ctypedef struct pk_box:
        double L
        double offset

cdef extern from "particles.h" nogil:
    ctypedef struct pk_particles:
        size_t n
        double *x
        double *y
        double *radius
        int32_t *tag

cdef extern from "neighbors.h" nogil:
    ctypedef struct pk_nlist:
        pass
    int pk_nlist_create(double skin, int adaptive, pk_nlist **out)
    void pk_nlist_destroy(pk_nlist *nl)
    double pk_nlist_built_skin(const pk_nlist *nl)
    double PK_SKIN_COST_RATIO, PK_SKIN_MIN, PK_SKIN_MAX
    int pk_nlist_update(pk_nlist *nl, pk_particles *p, const pk_box *box,
                        double amplitude, double q, double dt, double **extra,
                        int n_extra, int *rebuilt)
    long pk_nlist_builds(const pk_nlist *nl)
    size_t pk_nlist_size(const pk_nlist *nl)
    size_t pk_nlist_failed_bytes(const pk_nlist *nl)
    size_t pk_nlist_cells(const pk_nlist *nl)
    size_t pk_nlist_bytes(const pk_nlist *nl)
    int pk_nlist_reference(const pk_nlist *nl, double *xref, double *yref,
                           double *offset_ref, double *time)
    int pk_nlist_restore(pk_nlist *nl, const pk_particles *p, const pk_box *box,
                         const double *xref, const double *yref, double offset_ref,
                         double time, double skin)

cdef extern from "contacts.h" nogil:
    ctypedef struct pk_observables:
        double energy
        double sigma_xx
        double sigma_xy
        double sigma_yy
        long n_contacts
        double max_force
    int pk_contact_forces(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
                          double *fx, double *fy, pk_observables *obs)
    int pk_contact_list(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
                        int32_t *pi, int32_t *pj, double *overlap, size_t cap,
                        size_t *count)

cdef extern from "dynamics.h" nogil:
    ctypedef enum pk_flow_kind:
        PK_FLOW_NONE
        PK_FLOW_KOLMOGOROV
        PK_FLOW_SHEAR
    ctypedef struct pk_flow:
        pk_flow_kind kind
        double amplitude
        double q
        double rate
    ctypedef int (*pk_sample_fn)(void *ctx, long step, const pk_particles *p, const pk_box *box,
                                 const pk_nlist *nl, const double *vx, const double *force_x)
    ctypedef struct pk_run_io:
        double dt
        long steps
        double max_step
        long step0
        long every
        pk_sample_fn sample
        void *sample_ctx
        double *xbuf
        double *ybuf
        double *vx
        double *vy
        double *force_x
        long steps_done
        double worst_step
    int pk_overdamped_run(pk_particles *p, pk_box *box, pk_nlist *nl,
                          const pk_flow *flow, pk_run_io *io)

cdef extern from "fire.h" nogil:
    ctypedef struct pk_fire_params:
        double ftol
        long max_steps
        double dt_init
        double dt_max
        double dt_min
        long n_min
        double f_inc
        double f_dec
        double alpha0
        double f_alpha
        long n_negative_max
        int initial_delay
    ctypedef struct pk_fire_report:
        int converged
        long steps
        double max_force
        double energy
        long rebuilds
    pk_fire_params pk_fire_default_params()
    int pk_fire_minimize(pk_particles *p, const pk_box *box, pk_nlist *nl,
                         const pk_fire_params *prm, double *work, pk_fire_report *report)

cdef extern from "sampling.h" nogil:
    enum pk_bin_quantity:
        PK_BIN_COUNT
        PK_BIN_VX
        PK_BIN_FX
        PK_BIN_AREA
        PK_BIN_SXX
        PK_BIN_SXY
        PK_BIN_SYY
        PK_BIN_MOP
        PK_BIN_NQ
    enum pk_series_quantity:
        PK_SERIES_NQ
    ctypedef struct pk_sampler:
        pass
    size_t PK_SAMPLER_MAX_BINS
    int pk_sampler_create(size_t n_bins, double L, size_t series_cap, pk_sampler **out)
    void pk_sampler_destroy(pk_sampler *s)
    int pk_sampler_accumulate(void *ctx, long step, const pk_particles *p, const pk_box *box,
                              const pk_nlist *nl, const double *vx, const double *force_x)
    int pk_sampler_sample(pk_sampler *s, long step, const pk_particles *p, const pk_box *box,
                          const pk_nlist *nl, const double *vx, double *force_x,
                          double *force_y)
    void pk_sampler_read(const pk_sampler *s, double *bins, long *n_samples,
                         double *series, size_t *rows, size_t *overflow)
    void pk_sampler_reset(pk_sampler *s)
