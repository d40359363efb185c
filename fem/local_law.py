"""Local constitutive law of the paper, Eq. (1).

For o = s (shear) and o = c (normal stress),
    eta_o(phi, gdot) = etabar_o / (gdot^a_o + c_o (phi_J - phi)^b_o)      phi <= phi_J
    eta_o(phi, gdot) = sigma_o(phi) / gdot + etabar_o gdot^(-a_o)           phi >  phi_J
with the local stresses sigma_xy^L = eta_s gdot and sigma_yy^L = eta_c |gdot|.
Units: gdot in 1/t0, viscosities in eta (the drag coefficient, = k t0), so
stresses come out in k (2D stress). One :class:`LocalLaw` holds one component o.
"""

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from . import _checks


@dataclass(frozen=True)
class LocalLaw:
    """Eq. (1) viscosity for one stress component (shear or normal).

    Parameters
    ----------
    etabar : float
        Prefactor etabar_o > 0 (units k t0^(1 - a_o), so that eta_o is in k t0 = eta).
    a, b, c : float
        Exponents a_o (shear thinning, >= 0), b_o (> 0) and coefficient c_o (> 0).
    phi_J : float
        Jamming area fraction (e.g. 0.842), in (0, 1).
    yield_stress : callable or None
        sigma_o(phi) for phi > phi_J, vectorised, >= 0 and increasing (units k);
        ``None`` means no yield stress (sigma_o = 0 above phi_J). It should
        vanish at phi_J for a law continuous across jamming.

    The object is callable: ``law(phi, gdot)`` is :meth:`viscosity`, so it can
    be passed wherever a viscosity callable ``(phi, shear_rate) -> eta`` is
    expected (e.g. :func:`~.local_balance.solve_local_balance`).
    """

    etabar: float
    a: float
    b: float
    c: float
    phi_J: float
    yield_stress: Optional[Callable] = None

    def __post_init__(self):
        _checks.positive_float("etabar", self.etabar)
        _checks.nonnegative_float("a", self.a)
        _checks.positive_float("b", self.b)
        _checks.positive_float("c", self.c)
        _checks.fraction("phi_J", self.phi_J)
        if self.yield_stress is not None and not callable(self.yield_stress):
            raise ValueError(
                f"yield_stress={self.yield_stress!r} is not accepted: give a callable "
                "sigma_o(phi) or None")

    def viscosity(self, phi, gdot):
        """eta_o(phi, |gdot|) of Eq. (1); broadcasts; +inf above phi_J at gdot = 0 with a yield stress."""
        phi, g = np.broadcast_arrays(_checks.numeric("phi", phi), np.abs(_checks.numeric("gdot", gdot)))
        with np.errstate(divide="ignore", invalid="ignore"):
            below = self.etabar / (g ** self.a + self.c * np.clip(self.phi_J - phi, 0.0, None) ** self.b)
            above = self.etabar * g ** (-self.a)
            if self.yield_stress is not None:
                above = above + self._sigma_y(phi) / g
        return np.where(phi <= self.phi_J, below, above)

    __call__ = viscosity

    def stress(self, phi, gdot):
        """Local stress eta_o(phi, |gdot|) gdot (odd in gdot; 0 at gdot = 0, also in the yield branch)."""
        phi, g = np.broadcast_arrays(_checks.numeric("phi", phi), _checks.numeric("gdot", gdot))
        m = np.abs(g)
        with np.errstate(invalid="ignore"):  # inf * 0 at m = 0, replaced by 0
            return np.sign(g) * np.where(m > 0, self.viscosity(phi, m) * m, 0.0)

    def _sigma_y(self, phi):
        at = np.maximum(phi, self.phi_J)
        try:
            s = np.broadcast_to(np.asarray(self.yield_stress(at), dtype=float), np.shape(phi))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"yield_stress={self.yield_stress!r} is not accepted: it must return "
                             f"numbers of phi's shape {np.shape(phi)} ({exc})") from None
        used = np.asarray(phi) > self.phi_J
        bad = used & ~(s >= 0.0)  # negative or NaN (inf is a rigid plug, allowed)
        if np.any(bad):
            k = np.flatnonzero(bad.ravel())[0]
            raise ValueError(
                f"yield_stress={self.yield_stress!r} is not accepted: sigma_o(phi={at.ravel()[k]:.6g}) "
                f"= {s.ravel()[k]:.6g}, expected >= 0 (a negative one would oppose the shear rate)")
        return np.where(used, s, 0.0)
