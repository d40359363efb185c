"""Random bidisperse packings (the paper's initial condition)."""
import numpy as np

from . import _validate
from .state import State

# RNG streams are keyed by (seed, purpose) so each use has its own sequence.
PURPOSE_PACKING = 1


def diameters(ratio=1.4):
    """(d_large, d_small) with mean diameter d0 = (dL + dS)/2 = 1."""
    ratio = _validate.real("ratio", ratio, low=1.0)
    small = 2.0 / (1.0 + ratio)
    return ratio * small, small


def box_length(N, phi, ratio=1.4):
    """L from phi = pi (dL^2 + dS^2) N / (8 L^2) for a 50:50 mixture."""
    N = _validate.positive_int("N", N)
    phi = _validate.real("phi", phi, low=0.0, high=1.0, low_open=True, high_open=True)
    return _box_length(N, phi, *diameters(ratio))


def _box_length(N, phi, dl, ds):
    """box_length of checked values and the diameters."""
    return float(np.sqrt(np.pi * (dl ** 2 + ds ** 2) * N / (8.0 * phi)))


def random_packing(N, phi, *, ratio=1.4, seed=0):
    """A 50:50 mixture of N disks (diameter ratio `ratio`, mean diameter 1) at
    area fraction phi, uniformly random positions in an L x L periodic box.

    The first N//2 disks are large (for odd N the extra disk is small). phi is
    exact for even N: pi (dL^2 + dS^2) N / (8 L^2). Deterministic for a seed
    (numpy Philox keyed by (seed, purpose)).
    """
    N = _validate.positive_int("N", N)
    phi = _validate.real("phi", phi, low=0.0, high=1.0, low_open=True, high_open=True)
    seed = _validate.positive_int("seed", seed, minimum=0)
    dl, ds = diameters(ratio)
    L = _box_length(N, phi, dl, ds)
    rng = np.random.Generator(np.random.Philox(key=[seed, PURPOSE_PACKING]))
    positions = rng.uniform(0.0, L, size=(N, 2))
    radii = np.where(np.arange(N) < N // 2, dl / 2, ds / 2)
    return State.of_checked(positions, radii, L)
