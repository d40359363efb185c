# cython: language_level=3
"""Cython wrapper of the C core (csrc/). Private: use the pykolm API.

numpy owns every particle array; the C core gets pointers for the duration
of a call only. `Engine` keeps disks in the core's storage order (sorted
along the cell list at each rebuild); `tag` maps storage to user order.
"""
import os
import warnings

import numpy as np
cimport numpy as cnp
from libc.stdint cimport int32_t

from pykolm._ccore cimport *
from pykolm import _validate

cnp.import_array()

FLOW_NONE = PK_FLOW_NONE
FLOW_KOLMOGOROV = PK_FLOW_KOLMOGOROV
FLOW_SHEAR = PK_FLOW_SHEAR
# the statuses a step's size or a blow-up returns (a smaller dt is the remedy)
STEP_STATUSES = frozenset((PK_ERR_STEP_TOO_LARGE, PK_ERR_NONFINITE))
# the adaptive skin's rule (csrc/neighbors.h)
SKIN_COST_RATIO = PK_SKIN_COST_RATIO
SKIN_MIN = PK_SKIN_MIN
SKIN_MAX = PK_SKIN_MAX


class StepTooLargeError(RuntimeError):
    """A disk moved further in one step than the integrator allows."""


class BoxTooSmallError(ValueError):
    """The box cannot hold the minimum-image convention for these disks."""


def raise_on_status(int status, str context="", str step_detail="", str arg_detail="",
                    n=None, nbytes=None, box=None):
    """Map a C status code to a Python exception (the only place that does).
    `step_detail` (what happened, what to change) is appended to the message
    of a step too large or a blow-up (STEP_STATUSES) only, `arg_detail` (the
    argument and what is accepted) to that of an argument out of range only;
    an out-of-memory error names the disks `n` and the bytes `nbytes` that
    the failed request needed, and a box too small its (L, largest Ri + Rj)
    `box`, where the caller knows them."""
    if status == PK_OK:
        return
    detail = step_detail if status in STEP_STATUSES else ""
    where = (f" in {context}" if context else "") + (f": {detail}" if detail else "")
    if status == PK_ERR_ALLOC:
        raise MemoryError(f"out of memory{where}{_request(n, nbytes)}")
    if status == PK_ERR_ARG:
        raise ValueError(f"pykolm core{where}: an argument is out of range"
                         + (f" ({arg_detail})" if arg_detail else ""))
    if status == PK_ERR_BOX_TOO_SMALL:
        sizes = "" if box is None else f" (L={box[0]:.6g}, 2 * (largest Ri + Rj) = {2 * box[1]:.6g})"
        raise BoxTooSmallError(
            f"box too small{where}: L must exceed 2 * (largest Ri + Rj) for the "
            f"minimum-image convention{sizes}; use more disks or a lower phi")
    if status == PK_ERR_NONFINITE:
        raise FloatingPointError(f"non-finite position or force{where}")
    if status == PK_ERR_STEP_TOO_LARGE:
        raise StepTooLargeError(f"a disk moved too far in one step{where}")
    if status == PK_ERR_TOO_MANY_PAIRS:
        raise MemoryError(f"neighbour list exceeds its 32-bit indices (2^31 entries, 2^28 pairs){where}"
                          f"{_request(n, None)}")
    raise RuntimeError(f"pykolm core{where}: unknown status {status}")


# the core's failed-bytes count when a request's size did not fit in size_t
SIZE_MAX = (1 << 64) - 1


def _request(n, nbytes):
    """' (N = n, needs nbytes bytes)' with the parts that are known."""
    parts = [] if n is None else [f"N = {n}"]
    if nbytes == SIZE_MAX:
        parts.append("needs more than 2^64 bytes")
    elif nbytes:
        parts.append(f"needs {nbytes} bytes = {nbytes / 2 ** 30:.3g} GiB")
    return f" ({', '.join(parts)})" if parts else ""


def available_cores():
    """The cores this process may run on (its CPU affinity where the system
    has one, else os.cpu_count())."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def set_num_threads(n):
    """Set the number of OpenMP threads of the core (1 <= n <= 65536).

    More threads than available_cores() is allowed but warned about
    (RuntimeWarning): threads beyond the cores take turns on them and each
    step waits for the slowest (290x slower at 1000 threads on 2 cores)."""
    n = _validate.positive_int("n_threads", n, maximum=_validate.MAX_THREADS)
    cores = available_cores()
    if n > cores:
        warnings.warn(f"n_threads={n} exceeds the {cores} cores available to this process: "
                      "the extra threads take turns on them and make every step slower; "
                      f"expected n_threads <= {cores}", RuntimeWarning)
    pk_set_num_threads(n)


def get_num_threads():
    """Number of OpenMP threads the core uses (1 in a serial build)."""
    return pk_get_num_threads()


def have_openmp():
    """True when the core was built with OpenMP."""
    return bool(pk_have_openmp())


cdef pk_fire_params fire_params_from(dict params):
    # Cython converts a dict with exactly the struct's field names
    cdef pk_fire_params prm = {k: params[k] for k in FIRE_PARAM_NAMES}
    return prm


FIRE_PARAM_NAMES = ("ftol", "max_steps", "dt_init", "dt_max", "dt_min", "n_min", "f_inc",
                    "f_dec", "alpha0", "f_alpha", "n_negative_max", "initial_delay")


def fire_default_params():
    """The C core's FIRE defaults as a dict."""
    cdef pk_fire_params p = pk_fire_default_params()
    d = dict(p)
    d["initial_delay"] = bool(d["initial_delay"])
    return d


# bytes per disk of an Engine's arrays: x, y, radius, vx, vy, two step
# buffers (float64) and the tags (int32)
ENGINE_BYTES_PER_DISK = 7 * 8 + 4
# tags are 32-bit (csrc/particles.h)
MAX_DISKS = 2 ** 31 - 1


def _disk_array(name, value, n, dtype=np.float64):
    """`value` as a new contiguous array of n entries of dtype: the shape the
    core reads n entries from (no value checks: those are the core's, or the
    caller's)."""
    a = np.asarray(value, dtype=dtype)
    if a.shape != (n,):
        raise ValueError(f"{name} has shape {a.shape}: expected ({n},), one entry per disk")
    return np.ascontiguousarray(a).copy()


def _read_only(a):
    v = a.view()
    v.flags.writeable = False
    return v


cdef class Engine:
    """Disks in storage order + neighbour list + scratch buffers.

    The arrays x, y, radius, tag, vx, vy are read-only views: the core holds
    n entries of each, so only the constructor, restore(), set_positions() and
    the vx, vy setters put values in, each checking the shapes."""
    cdef pk_nlist *nl
    cdef pk_particles p
    cdef pk_box box
    cdef object _x, _y, _radius, _tag, _vx, _vy, xbuf, ybuf
    # the runs the list serves (set_run): update_list judges the list as
    # their steps would
    cdef readonly double advection_amplitude, advection_q, run_dt

    def __cinit__(self, positions, radii, double L, double offset, double skin,
                  bint adaptive=False):
        raise_on_status(pk_nlist_create(skin, adaptive, &self.nl), "the neighbour list",
                        arg_detail=f"skin={skin!r}: expected a finite number > 0")

    def __init__(self, positions, radii, double L, double offset, double skin,
                 bint adaptive=False):
        """positions (n, 2) and radii (n,) in [0, L) x [0, L) with the
        Lees-Edwards offset in [-L/2, L/2): a State's (pykolm.engine.core.make_engine);
        values the core cannot use are refused by its first list build."""
        pos = np.asarray(positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 2:
            raise ValueError(f"positions has shape {pos.shape}: expected (N, 2)")
        n = pos.shape[0]
        if n > MAX_DISKS:
            raise ValueError(f"N={n} is invalid: expected at most {MAX_DISKS} disks (32-bit tags)")
        if not (L > 0.0 and np.isfinite(L)):
            raise ValueError(f"L={L!r} is invalid: expected a finite number > 0")
        try:
            self._x = _disk_array("positions[:, 0]", pos[:, 0], n)
            self._y = _disk_array("positions[:, 1]", pos[:, 1], n)
            self._radius = _disk_array("radii", radii, n)
            self._tag = np.arange(n, dtype=np.int32)
            self._vx = np.zeros(n)
            self._vy = np.zeros(n)
            self.xbuf = np.empty(n)
            self.ybuf = np.empty(n)
        except MemoryError:
            raise_on_status(PK_ERR_ALLOC, "the engine", n=n, nbytes=n * ENGINE_BYTES_PER_DISK)
        self.box.L = L
        self.box.offset = offset

    def __dealloc__(self):
        pk_nlist_destroy(self.nl)

    cdef void bind(self):
        cdef double[::1] x = self._x, y = self._y, r = self._radius
        cdef int32_t[::1] t = self._tag
        self.p.n = x.shape[0]
        self.p.x = &x[0] if x.shape[0] else NULL
        self.p.y = &y[0] if y.shape[0] else NULL
        self.p.radius = &r[0] if r.shape[0] else NULL
        self.p.tag = &t[0] if t.shape[0] else NULL

    cdef int raise_for(self, int status, str context, str arg_detail="") except -1:
        """raise_on_status with this engine's N, the list's failed request and
        its box."""
        if status == PK_OK:
            return 0
        box = (self.box.L, 2 * float(self._radius.max())) if self.n else None
        raise_on_status(status, context, arg_detail=arg_detail, n=self.n,
                        nbytes=pk_nlist_failed_bytes(self.nl), box=box)
        return 0

    @property
    def x(self):
        return _read_only(self._x)

    @property
    def y(self):
        return _read_only(self._y)

    @property
    def radius(self):
        return _read_only(self._radius)

    @property
    def tag(self):
        """tag[i]: the user index of the disk stored at i."""
        return _read_only(self._tag)

    @property
    def vx(self):
        """v_x of the last step's velocities (storage order)."""
        return _read_only(self._vx)

    @vx.setter
    def vx(self, value):
        self._vx[:] = _disk_array("vx", value, self.n)

    @property
    def vy(self):
        return _read_only(self._vy)

    @vy.setter
    def vy(self, value):
        self._vy[:] = _disk_array("vy", value, self.n)

    def set_positions(self, x, y):
        """Move the disks to (x, y) (storage order; finite, in [0, L)); the
        list is judged against them at the next look."""
        x, y = _disk_array("x", x, self.n), _disk_array("y", y, self.n)
        for name, v in (("x", x), ("y", y)):
            inside = np.isfinite(v) & (v >= 0.0) & (v < self.box.L)
            if not np.all(inside):
                i = int(np.argmin(inside))
                raise ValueError(f"{name}[{i}]={float(v[i])!r} is not accepted: expected a "
                                 f"finite number in [0, L={self.box.L!r})")
        self._x[:] = x
        self._y[:] = y

    @property
    def n(self):
        return self._x.shape[0]

    @property
    def L(self):
        return self.box.L

    @property
    def offset(self):
        return self.box.offset

    @offset.setter
    def offset(self, double value):
        """Set the Lees-Edwards offset, wrapped into [-L/2, L/2) (offsets L apart
        are the same images)."""
        from .engine.state import wrap_offset
        self.box.offset = wrap_offset(_validate.real("offset", value), self.box.L)

    @property
    def builds(self):
        return pk_nlist_builds(self.nl)

    @property
    def list_size(self):
        return pk_nlist_size(self.nl)

    @property
    def list_skin(self):
        """The skin the current list was built with."""
        return pk_nlist_built_skin(self.nl)

    @property
    def cells(self):
        """Cells of the last build's grid (0: not built, or all pairs); at
        most max(4 N, 1024)."""
        return pk_nlist_cells(self.nl)

    @property
    def list_bytes(self):
        """Bytes the neighbour list holds between builds (cell grid included)."""
        return pk_nlist_bytes(self.nl)

    def set_run(self, int flow_kind, double amplitude, double q, double dt):
        """The flow and time step of the runs the list serves (run() sets its
        own): update_list then judges the list as their next step would (the
        Kolmogorov advection since the build taken off the displacements, an
        adaptive skin adapted before a rebuild), so that looking at contacts
        between two runs changes none of their rebuilds."""
        self.use_run(flow_kind, _validate.real("amplitude", amplitude),
                     _validate.real("q", q), _validate.real("dt", dt, low=0.0))

    cdef void use_run(self, int flow_kind, double amplitude, double q, double dt):
        """set_run for values already checked (run()'s, which the core checks)."""
        kolmogorov = flow_kind == PK_FLOW_KOLMOGOROV
        self.advection_amplitude = amplitude if kolmogorov else 0.0
        self.advection_q = q if kolmogorov else 0.0
        self.run_dt = dt

    def update_list(self):
        """Rebuild the neighbour list if the skin criterion (for the runs of
        set_run) requires it."""
        cdef double[::1] vx = self._vx, vy = self._vy
        cdef double *extra[2]
        cdef int rebuilt = 0, st
        self.bind()
        if self.p.n:
            extra[0] = &vx[0]
            extra[1] = &vy[0]
        with nogil:
            st = pk_nlist_update(self.nl, &self.p, &self.box, self.advection_amplitude,
                                 self.advection_q, self.run_dt, extra, 2 if self.p.n else 0,
                                 &rebuilt)
        self.raise_for(st, "the neighbour-list build")
        return bool(rebuilt)

    def forces(self):
        """(fx, fy, observables) in storage order for the current positions."""
        self.update_list()
        cdef size_t n = self.n
        fx = np.zeros(max(n, 1))
        fy = np.zeros(max(n, 1))
        cdef double[::1] fxv = fx, fyv = fy
        cdef pk_observables obs
        cdef int st
        with nogil:
            st = pk_contact_forces(&self.p, &self.box, self.nl, &fxv[0], &fyv[0], &obs)
        fx, fy = fx[:n], fy[:n]
        self.raise_for(st, "the force evaluation")
        return fx, fy, dict(energy=obs.energy, sigma_xx=obs.sigma_xx,
                            sigma_xy=obs.sigma_xy, sigma_yy=obs.sigma_yy,
                            n_contacts=obs.n_contacts, max_force=obs.max_force)

    def contacts(self):
        """(i, j, overlap) of every contact, storage indices, i before j by tag."""
        self.update_list()
        cdef size_t count = 0, cap = self.list_size // 2 + 1
        pi = np.empty(cap, dtype=np.int32)
        pj = np.empty(cap, dtype=np.int32)
        ov = np.empty(cap)
        cdef int32_t[::1] piv = pi, pjv = pj
        cdef double[::1] ovv = ov
        cdef int st
        with nogil:
            st = pk_contact_list(&self.p, &self.box, self.nl, &piv[0], &pjv[0],
                                 &ovv[0], cap, &count)
        self.raise_for(st, "the contact list")
        return pi[:count], pj[:count], ov[:count]

    def run(self, int flow_kind, double amplitude, double q, double rate, double dt,
            long steps, double max_step, long step0=0, long every=0, sampler=None):
        """Advance `steps` steps; returns (steps_done, status, worst_step) (the
        rebuilds: the change of `builds`), status 0 or one of STEP_STATUSES (a
        step too large, a blow-up), which the caller reports with what it
        knows of the run; any other failure raises here."""
        cdef pk_flow flow
        flow.kind = <pk_flow_kind>flow_kind
        flow.amplitude = amplitude
        flow.q = q
        flow.rate = rate
        cdef pk_run_io io
        cdef double[::1] xb = self.xbuf, yb = self.ybuf, vx = self._vx, vy = self._vy
        cdef int st
        self.use_run(flow_kind, amplitude, q, dt)
        self.bind()
        io.dt = dt
        io.steps = steps
        io.max_step = max_step
        io.step0 = step0
        io.every = every
        io.sample = NULL
        io.sample_ctx = NULL
        io.force_x = NULL
        if sampler is not None:
            (<BinSampler?>sampler).attach(&io, self.n, self.box.L)
        if self.p.n:
            io.xbuf = &xb[0]
            io.ybuf = &yb[0]
            io.vx = &vx[0]
            io.vy = &vy[0]
        with nogil:
            st = pk_overdamped_run(&self.p, &self.box, self.nl, &flow, &io)
        if st not in STEP_STATUSES:
            self.raise_for(st, "the run", arg_detail=(
                f"dt={dt!r}, steps={steps!r}, max_step={max_step!r}, every={every!r}, "
                f"flow kind {flow_kind}, shear rate {rate!r}"))
        return io.steps_done, st, io.worst_step

    def fire(self, dict params):
        """Relax in place with FIRE; returns the report as a dict."""
        cdef pk_fire_params prm = fire_params_from(params)
        cdef pk_fire_report rep
        work = np.zeros(4 * max(self.n, 1))
        cdef double[::1] w = work
        cdef int st
        self.bind()
        with nogil:
            st = pk_fire_minimize(&self.p, &self.box, self.nl, &prm, &w[0], &rep)
        self.raise_for(st, "FIRE", arg_detail=f"parameters {params}")
        return dict(converged=bool(rep.converged), steps=rep.steps,
                    max_force=rep.max_force, energy=rep.energy, rebuilds=rep.rebuilds)

    def reference(self):
        """(xref, yref, offset_ref, time) of the last list build (storage
        order) and the run time since."""
        n = self.n
        xr = np.zeros(max(n, 1))
        yr = np.zeros(max(n, 1))
        cdef double[::1] xv = xr, yv = yr
        cdef double off = 0.0, t = 0.0
        cdef int st = pk_nlist_reference(self.nl, &xv[0], &yv[0], &off, &t)
        self.raise_for(st, "the checkpoint", arg_detail="the list was never built")
        return xr[:n], yr[:n], off, t

    def restore(self, x, y, radius, tag, xref, yref, double offset_ref, double time,
                double skin):
        """Reinstate a saved storage order and rebuild the list from xref, yref
        with `skin`, `time` after its build."""
        n = self.n
        for name, a in (("x", x), ("y", y), ("radius", radius), ("tag", tag), ("xref", xref),
                        ("yref", yref)):
            if np.shape(a) != (n,):
                raise ValueError(f"restart data are inconsistent: {name} has shape "
                                 f"{np.shape(a)}, expected ({n},), one entry per disk")
        t = np.asarray(tag)
        if not (np.issubdtype(t.dtype, np.integer) and np.array_equal(np.sort(t), np.arange(n))):
            raise ValueError(f"restart data are inconsistent: tag is not a permutation of 0..{n - 1}")
        self._x[:] = _disk_array("x", x, n)
        self._y[:] = _disk_array("y", y, n)
        self._radius[:] = _disk_array("radius", radius, n)
        self._tag[:] = _disk_array("tag", t, n, np.int32)
        cdef double[::1] xr = np.append(np.asarray(xref, dtype=np.float64), 0.0)
        cdef double[::1] yr = np.append(np.asarray(yref, dtype=np.float64), 0.0)
        self.bind()
        cdef int st
        with nogil:
            st = pk_nlist_restore(self.nl, &self.p, &self.box, &xr[0], &yr[0], offset_ref,
                                  time, skin)
        self.raise_for(st, "the restart", arg_detail=f"time={time!r}, skin={skin!r}")


cdef class BinSampler:
    """Accumulators per bin along y (csrc/sampling.h), filled by Engine.run."""
    cdef pk_sampler *s
    cdef readonly size_t n_bins
    cdef readonly double L
    cdef readonly size_t series_cap
    cdef object force_x  # each disk's contact force F_x of a sampled step

    def __cinit__(self, size_t n_bins, double L, size_t series_cap):
        raise_on_status(
            pk_sampler_create(n_bins, L, series_cap, &self.s), "the sampler",
            arg_detail=f"n_bins={n_bins}, L={L!r}: expected 1 <= n_bins <= {PK_SAMPLER_MAX_BINS}, "
                       "L a finite number > 0",
            nbytes=8 * (int(n_bins) * int(PK_BIN_NQ) + int(series_cap) * int(PK_SERIES_NQ)))
        self.n_bins = n_bins
        self.L = L
        self.series_cap = series_cap

    def __dealloc__(self):
        pk_sampler_destroy(self.s)

    cdef double *force_buffer(self, size_t n):
        if self.force_x is None or len(self.force_x) < n + 1:
            self.force_x = np.zeros(n + 1)
        cdef double[::1] f = self.force_x
        return &f[0]

    cdef int require_box(self, double L) except -1:
        if self.L != L:
            raise ValueError(f"sampler.L={self.L!r} is not accepted: the sampler must be made "
                             f"for this box, L={L!r}")
        return 0

    cdef int attach(self, pk_run_io *io, size_t n, double L) except -1:
        self.require_box(L)
        io.sample = pk_sampler_accumulate
        io.sample_ctx = self.s
        io.force_x = self.force_buffer(n)

    def reset(self):
        pk_sampler_reset(self.s)

    def read(self):
        """(bins (n_bins, 8) sums, n_samples, series (rows, 6), overflow)."""
        bins = np.zeros((self.n_bins, PK_BIN_NQ))
        series = np.zeros((max(self.series_cap, 1), PK_SERIES_NQ))
        cdef double[:, ::1] bv = bins, sv = series
        cdef long n_samples = 0
        cdef size_t rows = 0, overflow = 0
        pk_sampler_read(self.s, &bv[0, 0], &n_samples, &sv[0, 0], &rows, &overflow)
        return bins, n_samples, series[:rows].copy(), overflow

    def sample(self, Engine engine, long step=0):
        """Add one sample of the engine's current configuration, with the
        velocities of its last step (engine.vx); `step` labels its series
        row."""
        self.require_box(engine.box.L)
        engine.update_list()
        cdef double[::1] vx = engine._vx
        cdef int st
        if engine.p.n == 0:
            return
        fy = np.zeros(engine.n)
        cdef double *fx = self.force_buffer(engine.n)
        cdef double[::1] fyv = fy
        with nogil:
            st = pk_sampler_sample(self.s, step, &engine.p, &engine.box, engine.nl, &vx[0], fx,
                                   &fyv[0])
        engine.raise_for(st, "the sampler")


BIN_COLUMNS = ("count", "vx", "fx", "area", "sxx", "sxy", "syy", "mop")
SERIES_COLUMNS = ("step", "sigma_xx", "sigma_xy", "sigma_yy", "energy", "n_contacts")

