"""The configuration of disks in a periodic (Lees-Edwards) box.

Units: lengths in d0 = (dL + dS)/2. Positions live in [0, L) x [0, L); the
image of a point one box up is shifted in x by `shear_offset`.
"""
import numpy as np

from . import _validate


class State:
    """Disk positions (N, 2), radii (N,), box length L and Lees-Edwards offset.

    Positions are validated (finite) and wrapped into [0, L); crossing the
    top or bottom edge shifts x by the offset, as for the Lees-Edwards images.
    The arrays are copies owned by the State.
    """

    def __init__(self, positions, radii, L, shear_offset=0.0):
        L = _validate.real("L", L, low=0.0, low_open=True)
        pos = _validate.array("positions", positions, (None, 2))
        radii = _validate.array("radii", radii, (pos.shape[0],))
        if np.any(radii <= 0):
            raise ValueError(f"radii contain {radii[radii <= 0][0]!r}: expected values > 0")
        offset = wrap_offset(_validate.real("shear_offset", shear_offset), L)
        self._assign(pos, radii, L, offset)

    @classmethod
    def of_checked(cls, positions, radii, L, shear_offset=0.0):
        """A State of values that already hold a State's invariants (finite
        float64 arrays of matching shapes, radii > 0, L > 0: the engine's, a
        packing's), wrapped as the constructor wraps them, without checking
        them again."""
        state = cls.__new__(cls)
        L = float(L)
        state._assign(np.asarray(positions, dtype=np.float64), np.asarray(radii, dtype=np.float64),
                      L, wrap_offset(float(shear_offset), L))
        return state

    def _assign(self, positions, radii, L, offset):
        self.positions = wrap_positions(positions, L, offset)
        self.radii = radii.copy()
        self.L = L
        self.shear_offset = float(offset)

    @property
    def N(self):
        return self.positions.shape[0]

    @property
    def phi(self):
        """Area fraction sum(pi R^2) / L^2."""
        return float(np.pi * np.sum(self.radii ** 2) / self.L ** 2)

    def copy(self):
        return State.of_checked(self.positions, self.radii, self.L, self.shear_offset)

    def __repr__(self):
        return f"State(N={self.N}, L={self.L:.6g}, phi={self.phi:.6g}, shear_offset={self.shear_offset:.6g})"


def wrap_offset(offset, L):
    """A Lees-Edwards offset in [-L/2, L/2) (offsets L apart give the same
    images); the last two tests catch the rounding of the first line."""
    offset -= L * np.floor(offset / L + 0.5)
    if offset < -0.5 * L:
        offset += L
    if offset >= 0.5 * L:
        offset -= L
    return float(offset)


def wrap_positions(positions, L, offset=0.0):
    """Positions wrapped into [0, L)^2 with Lees-Edwards shifts (a new array)."""
    pos = np.array(positions, dtype=np.float64)
    ky = np.floor(pos[:, 1] / L)
    pos[:, 1] -= ky * L
    pos[:, 0] -= ky * offset
    # rounding can leave y at -tiny or at L (-tiny + L): one more image step,
    # which moves x by the offset too
    for k in (-1.0, 1.0):   # in turn: -tiny + L can round onto L
        outside = pos[:, 1] < 0.0 if k < 0 else pos[:, 1] >= L
        pos[outside, 1] -= k * L
        pos[outside, 0] -= k * offset
    pos[:, 0] -= L * np.floor(pos[:, 0] / L)
    pos[pos[:, 0] < 0.0, 0] += L
    pos[pos[:, 0] >= L, 0] -= L
    return pos
