"""The configuration of disks in a periodic (Lees-Edwards) box.

Units: lengths in d0 = (dL + dS)/2. Positions live in [0, L) x [0, L); the
image of a point one box up is shifted in x by `shear_offset`.
"""
import numpy as np

from .. import _validate

# Box lengths the engine honours, in d0. Below L_MIN no disk of pykolm's
# sizes fits (the engine needs L > 2 (Ri + Rj)), and far below it the
# stresses' area L^2 and the squared overlaps underflow (NaN stresses at
# L ~ 1e-150); above L_MAX a position in [0, L) resolves no better than
# L 2^-53 = 1.1e-7 d0, the scale of the overlaps the dynamics and FIRE work
# with.
L_MIN, L_MAX = 1e-6, 1e9
# |position| and |shear_offset| at most WRAP_LIMIT L: wrapping one of them
# into the box then errs by at most 2^-32 L (the rounding of x - k L with
# |k| <= 2^20); beyond it the wrapped value loses its meaning (x + 1e17 at
# L = 7.9 wraps to 0 whatever x).
WRAP_LIMIT = 2.0 ** 20


class State:
    """Disk positions (N, 2), radii (N,), box length L and Lees-Edwards offset.

    L in [L_MIN, L_MAX] = [1e-6, 1e9] d0. Positions (finite, real, not
    bool, |x|, |y| <= 2^20 L) are wrapped into [0, L), for any L in the range;
    crossing the top or bottom edge shifts x by the offset, as for the
    Lees-Edwards images. shear_offset (|offset| <= 2^20 L) is wrapped into
    [-L/2, L/2). Radii: finite, > 0, not bool. The arrays are copies owned by
    the State.
    """

    def __init__(self, positions, radii, L, shear_offset=0.0):
        L = box_length(L)
        pos = wrappable("positions", real_array("positions", positions, (None, 2)), L)
        radii = real_array("radii", radii, (pos.shape[0],))
        if np.any(radii <= 0):
            raise ValueError(f"radii contain {float(radii[radii <= 0][0])!r}: expected values > 0")
        offset = _validate.real("shear_offset", shear_offset)
        if not abs(offset) <= WRAP_LIMIT * L:
            raise ValueError(f"shear_offset={shear_offset!r} is invalid: expected |shear_offset| <= "
                             f"2^20 L = {WRAP_LIMIT * L!r} (wrapping a larger one loses its digits)")
        self._assign(pos, radii, L, wrap_offset(offset, L))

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


def box_length(L):
    """A box length in [L_MIN, L_MAX] (see there why)."""
    L = _validate.real("L", L, low=0.0, low_open=True)
    if not L_MIN <= L <= L_MAX:
        raise ValueError(f"L={L!r} is invalid: expected a box length in [{L_MIN:g}, {L_MAX:g}] d0 "
                         "(the range whose positions and stresses float64 resolves)")
    return L


def real_array(name, value, shape):
    """_validate.array, refusing bool arrays (True would be taken as 1.0)."""
    if np.asarray(value).dtype == np.bool_:
        raise TypeError(f"{name} is invalid: expected a real numeric array of floats, not bool")
    return _validate.array(name, value, shape)


def wrappable(name, positions, L):
    """positions, refused by the first entry beyond WRAP_LIMIT L (named by its
    index and value)."""
    far = np.abs(positions) > WRAP_LIMIT * L
    if far.any():
        i, k = np.argwhere(far)[0]
        raise ValueError(f"{name}[{i}, {k}]={float(positions[i, k])!r} is invalid: expected |position| <= "
                         f"2^20 L = {WRAP_LIMIT * L!r} (wrapping a larger one into the box loses "
                         "its digits)")
    return positions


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
