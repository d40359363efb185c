"""Bridge between user-ordered States and the core's storage order."""
import numpy as np

from .. import _core, _validate
from .state import State

DEFAULT_SKIN = "auto"
# where an adaptive skin starts: its first list then lives a few hundred steps
# under the flows we measured, and the rule takes over from there
AUTO_SKIN_START = 0.1


def make_engine(state, skin=DEFAULT_SKIN, auto_start=AUTO_SKIN_START):
    """A core Engine holding a copy of `state` (storage order = user order);
    skin "auto" starts at auto_start and is adapted by each run.

    The one check of `state`'s type and of `skin` (_validate.skin) for the
    entry points that take them (Simulation, contact_forces, fire_minimize);
    a State holds its own invariants, and the core refuses a box too small
    for the disks (BoxTooSmallError) at the first list build. Disks at
    exactly one centre are refused here (check_distinct_centres)."""
    if not isinstance(state, State):
        raise TypeError(f"state={state!r} is invalid: expected a pykolm.State")
    check_distinct_centres(state.positions)
    skin = _validate.skin(skin)
    adaptive = skin == "auto"
    return _core.Engine(state.positions, state.radii, state.L, state.shear_offset,
                        auto_start if adaptive else skin, adaptive)


def check_distinct_centres(positions):
    """ValueError naming the first disk (by index) whose wrapped centre is
    exactly another's, that other disk and the centre. Such a pair has energy
    but no contact direction (the force at r_ij = 0 is 0), so neither FIRE nor
    a step separates them, and FIRE would report a converged state that is no
    minimum. Refused rather than split: a split would be a choice of the
    engine's that the caller did not make; any distance > 0 has a direction."""
    if len(positions) < 2:
        return
    order = np.lexsort((positions[:, 1], positions[:, 0]))   # stable: ties by index
    ordered = positions[order]
    same = np.all(ordered[1:] == ordered[:-1], axis=1)
    if not same.any():
        return
    shared = np.zeros(len(positions), dtype=bool)
    shared[order[1:][same]] = shared[order[:-1][same]] = True
    i = int(np.argmax(shared))
    j = int(np.flatnonzero(np.all(positions == positions[i], axis=1))[1])
    x, y = (float(v) for v in positions[i])
    raise ValueError(f"disks {i} and {j} have the same centre ({x!r}, {y!r}) "
                     f"({int(shared.sum())} disks share a centre with another): exactly coincident "
                     "disks have no contact direction (zero force at r = 0) and cannot be "
                     "relaxed or moved apart; place them at distinct centres (any distance > 0)")


def to_user_order(engine, *arrays):
    """Arrays in storage order -> user (tag) order."""
    out = []
    for a in arrays:
        b = np.empty_like(a)
        b[engine.tag] = a
        out.append(b)
    return out[0] if len(out) == 1 else out


def engine_state(engine):
    """The engine's configuration as a State in user order."""
    x, y, r = to_user_order(engine, engine.x, engine.y, engine.radius)
    return State.of_checked(np.column_stack([x, y]), r, engine.L, engine.offset)
