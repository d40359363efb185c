"""Overdamped dynamics under an imposed flow: the time-stepping driver.

v_i = u(r_i) + F_i / eta (eta = 1), explicit Euler r_i += dt v_i, all steps
inside the C core.
"""
import numpy as np

from .. import _core, _validate
from .contacts import contacts_from_engine
from .core import DEFAULT_SKIN, engine_state, make_engine, to_user_order
from .flows import KolmogorovFlow, NoFlow, SimpleShear

FLOWS = (NoFlow, KolmogorovFlow, SimpleShear)
# what checkpoint() writes and from_checkpoint needs (pykolm.runs.checkpoint
# upgrades the files of older formats, which lack some of them)
CHECKPOINT_KEYS = ("x", "y", "radius", "tag", "vx", "vy", "xref", "yref", "offset_ref", "list_time",
                   "L", "offset", "step", "n_rebuilds", "dt", "skin", "list_skin", "max_step",
                   "time0", "step0")


def require_keys(data, keys, what):
    """ValueError naming the keys of `keys` that the checkpoint dict lacks."""
    missing = [k for k in keys if k not in data]
    if missing:
        raise ValueError(f"{what} lacks {', '.join(missing)} (not a pykolm checkpoint, or a "
                         "damaged one)")


class Simulation:
    """Overdamped disks driven by `flow` (NoFlow, KolmogorovFlow, SimpleShear).

    dt: time step in t0 (> 0; 0.1 is the usual choice below jamming).
    skin: Verlet skin in d0, or "auto" (the default): adapted at each
    rebuild to the flow (csrc/neighbors.h), which never changes the
    trajectory (sums over disks, to rounding), only speed. max_step:
    largest non-affine displacement dt |F_i|/eta of a disk in one step
    before the run stops as unstable
    (default: the smallest radius, a step that could carry a disk through a
    contact; advection by u is exact and never limited).

    Attributes: state (a State in user order), time (t0), step, strain
    (gdot t under shear, A t / d0 under Kolmogorov flow, 0 otherwise),
    velocities ((N, 2), v = u + F/eta of the current configuration, as
    state's positions: the velocities the next step moves by; a force
    evaluation), n_rebuilds (list builds so far,
    whatever asked for them: steps, contacts(), velocities, a sampler).
    """

    def __init__(self, state, flow=None, *, dt=0.1, skin=DEFAULT_SKIN, max_step=None):
        flow = NoFlow() if flow is None else flow
        if not isinstance(flow, FLOWS):
            raise TypeError(f"flow={flow!r} is invalid: expected NoFlow, KolmogorovFlow or SimpleShear")
        self.flow = flow
        self._engine = make_engine(state, skin)   # which checks the skin
        self.skin = skin if isinstance(skin, str) else float(skin)
        self.step = 0
        # time = time0 + (step - step0) dt: exact products while dt stays the same
        self._time0, self._step0 = 0.0, 0
        self.dt = dt
        default_step = float(np.min(state.radii)) if state.N else 1.0
        self.max_step = (default_step if max_step is None
                         else _validate.real("max_step", max_step, low=0.0, low_open=True))
        self.n_rebuilds = 0
        # the list (and the storage order) a first step would build, so that
        # checkpoint() has one to save
        self._engine.update_list()

    @property
    def n_rebuilds(self):
        # counted by the engine, so that no caller that checks the list
        # (contacts, velocities, a sampler given the engine) is left out
        return self._rebuilds0 + self._engine.builds - self._builds0

    @n_rebuilds.setter
    def n_rebuilds(self, value):
        self._rebuilds0, self._builds0 = int(value), self._engine.builds

    @property
    def dt(self):
        """The time step; a new one (e.g. smaller after StepTooLargeError) applies
        to the steps that follow, and time and strain go on from where they are."""
        return self._dt

    @dt.setter
    def dt(self, value):
        dt = _validate.real("dt", value, low=0.0, low_open=True)
        L = self._engine.L
        carried = self.flow.carried_fraction(L, dt)
        if carried > 0.25:
            raise ValueError(f"dt={dt!r} is invalid for this flow: the flow carries a disk "
                             f"{carried * L:.3g} d0 per step, more than L/4 = {L / 4:.3g}")
        if hasattr(self, "_dt"):
            self._time0, self._step0 = self.time, self.step
        self._dt = dt
        self._engine.set_run(*self.flow.core_args(L)[:3], dt)

    @property
    def time(self):
        return self._time0 + (self.step - self._step0) * self.dt

    @property
    def strain(self):
        return self.flow.strain_rate * self.time

    @property
    def state(self):
        return engine_state(self._engine)

    @property
    def L(self):
        return self._engine.L

    @property
    def velocities(self):
        # of the positions as they are, not the last step's (those of the
        # positions before it), so that a snapshot pairs each position with
        # its own velocity
        e = self._engine
        c = contacts_from_engine(e)
        u = self.flow.velocity(to_user_order(e, e.y), e.L)
        return np.column_stack([u, np.zeros_like(u)]) + c.forces

    def contacts(self):
        """Contacts (forces, energy, stress ...) of the current configuration.
        A list rebuild this needs is the one the next step would make (and is
        counted in n_rebuilds)."""
        return contacts_from_engine(self._engine)

    def contact_pairs(self):
        """The contacts of the current configuration as (i, j, overlap): the
        disks' indices in the user's order (i < j) and
        Ri + Rj - r_ij > 0 (d0), one row per touching pair."""
        e = self._engine
        ci, cj, overlap = e.contacts()
        return e.tag[ci], e.tag[cj], overlap

    def run(self, steps, *, sampler=None, every=10):
        """Advance `steps` steps inside C; `sampler` (optional) accumulates every
        `every` steps (on steps whose global index is a multiple of `every`)."""
        steps = _validate.positive_int("steps", steps, minimum=0)
        every = _validate.positive_int("every", every)
        if sampler is not None and not isinstance(sampler, _core.BinSampler):
            raise TypeError(f"sampler={sampler!r} is not accepted: a pykolm BinSampler or None")
        return self._advance(steps, sampler, every)

    def _advance(self, steps, sampler, every):
        """run() with arguments already checked (the run loops of pykolm call
        it chunk after chunk)."""
        kind, amplitude, q, rate = self.flow.core_args(self._engine.L)
        done, status, worst = self._engine.run(
            kind, amplitude, q, rate, self.dt, steps, self.max_step, self.step,
            every if sampler is not None else 0, sampler)
        self.step += done
        _core.raise_on_status(
            status, f"Simulation.run at step {self.step}", step_detail=(
                f"contact forces moved a disk {worst:.3g} d0 in one step (limit max_step="
                f"{self.max_step:.3g}); dt={self.dt!r} is too large for this configuration: "
                "reduce dt (or relax with fire_minimize first)"))
        return self

    def checkpoint(self):
        """Everything needed to continue bit-identically, as a dict of arrays
        and numbers (storage order, neighbour-list reference positions)."""
        e = self._engine
        xref, yref, offset_ref, list_time = e.reference()
        return dict(x=e.x.copy(), y=e.y.copy(), radius=e.radius.copy(), tag=e.tag.copy(),
                    vx=e.vx.copy(), vy=e.vy.copy(), xref=xref, yref=yref,
                    offset_ref=offset_ref, list_time=list_time, L=e.L, offset=e.offset, step=self.step,
                    n_rebuilds=self.n_rebuilds, dt=self.dt,
                    skin=self.skin, list_skin=e.list_skin, max_step=self.max_step,
                    time0=self._time0, step0=self._step0)

    @classmethod
    def from_checkpoint(cls, data, flow):
        """A Simulation continuing exactly from `checkpoint()` output (for the
        files of older formats: pykolm.runs.checkpoint.read_checkpoint, then
        pykolm.runs.checkpoint.simulation_part)."""
        from .state import State
        require_keys(data, CHECKPOINT_KEYS, "the Simulation checkpoint")
        n = len(data["x"])
        pos = np.column_stack([data["x"], data["y"]])
        sim = cls(State(pos, data["radius"], float(data["L"]), float(data["offset"])), flow,
                  dt=float(data["dt"]), skin=np.asarray(data["skin"]).item(),  # npz: 0-d
                  max_step=float(data["max_step"]))
        e = sim._engine
        e.offset = float(data["offset"])
        e.restore(data["x"], data["y"], data["radius"], data["tag"], data["xref"],
                  data["yref"], float(data["offset_ref"]), float(data["list_time"]),
                  float(data["list_skin"]))
        e.vx = np.array(data["vx"], dtype=float).reshape(n)
        e.vy = np.array(data["vy"], dtype=float).reshape(n)
        sim.step = int(data["step"])
        sim._time0, sim._step0 = float(data["time0"]), int(data["step0"])
        sim.n_rebuilds = int(data["n_rebuilds"])
        return sim
