"""Imposed flow fields u(r) for the overdamped dynamics (units d0/t0)."""
import math
from dataclasses import dataclass

import numpy as np

from .. import _core, _validate

# the shortest Kolmogorov wavelength L/n, in d0 (two disk diameters): below
# it the forcing varies within a disk and the binned profiles cannot resolve it
MIN_WAVELENGTH = 2.0


def check_wavelength(mode, L):
    """ValueError unless the wavelength L/mode of a Kolmogorov flow in a box of
    length L is at least MIN_WAVELENGTH (two disk diameters): the one rule of
    Simulation (through KolmogorovFlow.core_args) and of the run config."""
    if not L / mode >= MIN_WAVELENGTH:
        raise ValueError(f"mode={mode} is invalid for L={L:.6g}: the wavelength L/mode = "
                         f"{L / mode:.3g} d0 is shorter than two disk diameters "
                         f"({MIN_WAVELENGTH:g} d0): expected mode <= {math.floor(L / MIN_WAVELENGTH)}")


@dataclass(frozen=True)
class NoFlow:
    """u = 0: relaxation under the drag alone."""

    kind = _core.FLOW_NONE
    strain_rate = 0.0  # the rate at which Simulation.strain grows

    def velocity(self, y, L):
        return np.zeros_like(np.asarray(y, dtype=float))

    def carried_fraction(self, L, dt):
        """The largest distance the flow carries a disk in a step of dt, over L
        (Simulation refuses more than 1/4)."""
        return 0.0

    def core_args(self, L):
        return (self.kind, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class KolmogorovFlow:
    """u = (A sin(q_n y), 0) with q_n = 2 pi n / L (paper Eq. 2).

    amplitude: A >= 0 in d0/t0; mode: n, a positive integer. The wavelength
    L/n needs the box: a Simulation refuses one shorter than two disk
    diameters (check_wavelength).
    """

    amplitude: float
    mode: int = 1
    kind = _core.FLOW_KOLMOGOROV

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _validate.real("amplitude", self.amplitude, low=0.0))
        object.__setattr__(self, "mode", _validate.positive_int("mode", self.mode))

    def wavenumber(self, L):
        return 2.0 * np.pi * self.mode / L

    @property
    def strain_rate(self):
        return self.amplitude  # strain A t (the paper's A t / d0)

    def velocity(self, y, L):
        return self.amplitude * np.sin(self.wavenumber(L) * np.asarray(y, dtype=float))

    def carried_fraction(self, L, dt):
        return self.amplitude * dt / L

    def core_args(self, L):
        check_wavelength(self.mode, L)
        return (self.kind, self.amplitude, self.wavenumber(L), 0.0)


@dataclass(frozen=True)
class SimpleShear:
    """u = (rate * y, 0) with Lees-Edwards images: the image above is shifted
    by offset(t) = rate * L * t (wrapped into [-L/2, L/2)). rate >= 0 in 1/t0."""

    rate: float
    kind = _core.FLOW_SHEAR

    def __post_init__(self):
        object.__setattr__(self, "rate", _validate.real("rate", self.rate, low=0.0))

    @property
    def strain_rate(self):
        return self.rate

    def velocity(self, y, L):
        return self.rate * np.asarray(y, dtype=float)

    def carried_fraction(self, L, dt):
        # as the core tests it (rate dt <= 1/4), so that both refuse the same dt
        return self.rate * dt

    def core_args(self, L):
        return (self.kind, 0.0, 0.0, self.rate)
