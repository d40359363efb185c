"""Bridge between user-ordered States and the core's storage order."""
import numpy as np

from . import _core, _validate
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
    for the disks (BoxTooSmallError) at the first list build."""
    if not isinstance(state, State):
        raise TypeError(f"state={state!r} is invalid: expected a pykolm.State")
    skin = _validate.skin(skin)
    adaptive = skin == "auto"
    return _core.Engine(state.positions, state.radii, state.L, state.shear_offset,
                        auto_start if adaptive else skin, adaptive)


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
