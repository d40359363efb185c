"""Random bidisperse packings (the paper's initial condition).

The mixture's geometry (diameters, mean disk area, the default diameter
ratio RATIO) is pykolm.fem.mixture's; this module places the disks."""
import os

import numpy as np

from .. import _validate
from ..fem.mixture import RATIO, diameters, mean_disk_area
from .state import L_MAX, L_MIN, State

# RNG streams are keyed by (seed, purpose) so each use has its own sequence.
PURPOSE_PACKING = 1
# the peak memory of random_packing per disk: the random positions, the
# State's wrapped copy and its temporaries, the radii and their selector
PACKING_BYTES_PER_DISK = 80


def box_length(N, phi, ratio=RATIO):
    """L at which N//2 large and N - N//2 small disks (random_packing's) fill
    area fraction phi: L^2 = N mean_disk_area(ratio) / phi for even N (the
    50:50 mixture), pi (N//2 dL^2 + (N - N//2) dS^2) / (4 phi) for odd N."""
    N = _validate.positive_int("N", N)
    phi = _validate.real("phi", phi, low=0.0, high=1.0, low_open=True, high_open=True)
    return _box_length(N, phi, ratio)


def _box_length(N, phi, ratio):
    """box_length of a checked N and phi."""
    if N % 2 == 0:
        return float(np.sqrt(mean_disk_area(ratio) * N / phi))
    dl, ds = diameters(ratio)
    return float(np.sqrt(np.pi * (N // 2 * dl ** 2 + (N - N // 2) * ds ** 2) / (4.0 * phi)))


def physical_memory():
    """Bytes of memory of this machine (None where the system does not say)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def random_packing(N, phi, *, ratio=RATIO, seed=0):
    """A 50:50 mixture of N disks (diameter ratio `ratio`, mean diameter 1) at
    area fraction phi, uniformly random positions in an L x L periodic box.

    The first N//2 disks are large, the other N - N//2 small (for odd N the
    extra disk is small), and L is box_length(N, phi, ratio): the State's phi
    is phi to rounding for every N. Deterministic for a seed (numpy Philox
    keyed by (seed, purpose)). Refused: an N whose packing needs more than
    this machine's memory (MemoryError naming the bytes, before allocating),
    an N and phi whose L is outside the State's range [1e-6, 1e9].
    """
    N = _validate.positive_int("N", N)
    phi = _validate.real("phi", phi, low=0.0, high=1.0, low_open=True, high_open=True)
    seed = _validate.positive_int("seed", seed, minimum=0)
    dl, ds = diameters(ratio)
    memory, needed = physical_memory(), PACKING_BYTES_PER_DISK * N
    if memory and needed > memory:
        raise MemoryError(f"N={N} is too large for this machine: a packing of it needs about "
                          f"{needed / 2 ** 30:.3g} GiB ({PACKING_BYTES_PER_DISK} bytes a disk), "
                          f"more than its {memory / 2 ** 30:.3g} GiB")
    L = _box_length(N, phi, ratio)
    if not L_MIN <= L <= L_MAX:
        raise ValueError(f"N={N} and phi={phi!r} are invalid together: they give L={L:.6g}, "
                         f"outside the box lengths [{L_MIN:g}, {L_MAX:g}] d0 a State accepts")
    rng = np.random.Generator(np.random.Philox(key=[seed, PURPOSE_PACKING]))
    positions = rng.uniform(0.0, L, size=(N, 2))
    radii = np.where(np.arange(N) < N // 2, dl / 2, ds / 2)
    return State.of_checked(positions, radii, L)
