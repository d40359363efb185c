"""Local constitutive law of the paper, Eq. (1).

For o = s (shear) and o = c (normal stress),
    eta_o(phi, gdot) = etabar_o / (gdot^a_o + c_o (phi_J - phi)^b_o)      phi <= phi_J
    eta_o(phi, gdot) = sigma_o(phi) / gdot + etabar_o gdot^(-a_o)           phi >  phi_J
with the local stresses sigma_xy^L = eta_s gdot (odd in gdot) and
sigma_yy^L = eta_c |gdot| (even in gdot). :meth:`LocalLaw.stress` is
eta_o(phi, |gdot|) gdot for either component, odd in gdot: sigma_yy^L is the
absolute value of the normal law's stress.
The yield stress is sigma_o(phi) = sigma0_o (phi - phi_J)^beta_o (parameters
sigma0, beta), or any callable sigma_o(phi), or none. With the power form the
stress is continuous across phi_J: both branches give etabar_o |gdot|^(1 - a_o)
there. Units: gdot in 1/t0, viscosities in eta (the drag coefficient, = k t0),
so stresses come out in k (2D stress). One :class:`LocalLaw` holds one
component o.

A law may carry the (phi, rate) box it was calibrated on; evaluating it
outside warns (RuntimeWarning, once per call) with how far outside.
"""

import warnings
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from . import _checks

#: the parameter names of to_dict / from_dict, in order
PARAMETERS = ("etabar", "a", "b", "c", "phi_J", "sigma0", "beta")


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
    sigma0, beta : float or None
        The yield stress sigma_o(phi) = sigma0 (phi - phi_J)^beta for phi > phi_J
        (sigma0 >= 0 in k, beta > 0); both or neither.
    yield_stress : callable or None
        sigma_o(phi) for phi > phi_J, vectorised, >= 0 and increasing (units k),
        instead of sigma0 and beta. It should vanish at phi_J for a law
        continuous across jamming. Without either form there is no yield
        stress (sigma_o = 0 above phi_J).
    phi_range, rate_range : (low, high) or None
        The calibrated box: area fractions and rates |gdot| (1/t0) the law was
        fitted on. Evaluating it at a phi or a non-zero |gdot| outside warns
        (gdot = 0 gives stress 0 in every law, so it is never outside).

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
    sigma0: Optional[float] = None
    beta: Optional[float] = None
    phi_range: Optional[tuple] = None
    rate_range: Optional[tuple] = None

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
        if (self.sigma0 is None) != (self.beta is None):
            raise ValueError(f"sigma0={self.sigma0!r}, beta={self.beta!r} are not accepted: the yield "
                             "stress sigma0 (phi - phi_J)^beta needs both, or neither for none")
        if self.sigma0 is not None:
            if self.yield_stress is not None:
                raise ValueError("yield_stress and sigma0, beta are not accepted together: "
                                 "give one form of the yield stress")
            _checks.nonnegative_float("sigma0", self.sigma0)
            _checks.positive_float("beta", self.beta)
        for name, low in (("phi_range", 0.0), ("rate_range", 0.0)):
            box = getattr(self, name)
            if box is None:
                continue
            try:
                lo, hi = (float(v) for v in box)
            except (TypeError, ValueError):
                lo = hi = float("nan")
            if not (low <= lo <= hi < np.inf):
                raise ValueError(f"{name}={box!r} is not accepted: expected (low, high) with "
                                 f"{low:g} <= low <= high, finite")
            object.__setattr__(self, name, (lo, hi))

    def viscosity(self, phi, gdot):
        """eta_o(phi, |gdot|) of Eq. (1); broadcasts; +inf above phi_J at gdot = 0 with a yield stress."""
        phi, g = np.broadcast_arrays(_checks.numeric("phi", phi), np.abs(_checks.numeric("gdot", gdot)))
        self.warn_outside(phi, g)
        return self._viscosity(phi, g)

    __call__ = viscosity

    def stress(self, phi, gdot):
        """Local stress eta_o(phi, |gdot|) gdot (k), odd in gdot for either
        component (0 at gdot = 0, also in the yield branch): sigma_xy^L of the
        shear law; the normal stress sigma_yy^L = eta_c |gdot|, even in gdot,
        is ``abs(normal_law.stress(phi, gdot))``."""
        phi, g = np.broadcast_arrays(_checks.numeric("phi", phi), _checks.numeric("gdot", gdot))
        m = np.abs(g)
        self.warn_outside(phi, m)
        with np.errstate(invalid="ignore"):  # inf * 0 at m = 0, replaced by 0
            return np.sign(g) * np.where(m > 0, self._viscosity(phi, m) * m, 0.0)

    @property
    def has_yield_stress(self):
        return self.sigma0 is not None or self.yield_stress is not None

    def to_dict(self):
        """The parameters and the box as plain numbers (a callable yield stress has none)."""
        if self.yield_stress is not None:
            raise ValueError(f"yield_stress={self.yield_stress!r} cannot be written as numbers: "
                             "give the yield stress as sigma0, beta")
        d = {k: (None if getattr(self, k) is None else float(getattr(self, k))) for k in PARAMETERS}
        d["box"] = None if self.phi_range is None and self.rate_range is None else {
            "phi": None if self.phi_range is None else list(self.phi_range),
            "rate": None if self.rate_range is None else list(self.rate_range)}
        return d

    @classmethod
    def from_dict(cls, d):
        """The law of :meth:`to_dict`'s dict; unknown or missing keys are refused by name."""
        if not isinstance(d, dict):
            raise ValueError(f"a LocalLaw dict is expected, got {type(d).__name__}")
        unknown = set(d) - set(PARAMETERS) - {"box"}
        missing = {"etabar", "a", "b", "c", "phi_J"} - set(d)
        if unknown or missing:
            raise ValueError(f"not a LocalLaw dict: unknown keys {sorted(unknown)}, missing keys {sorted(missing)}")
        box = d.get("box") or {}
        if not isinstance(box, dict) or set(box) - {"phi", "rate"}:
            raise ValueError(f"box={box!r} is not accepted: expected {{'phi': [low, high], 'rate': [low, high]}}")
        return cls(**{k: d[k] for k in PARAMETERS if d.get(k) is not None},
                   phi_range=_pair(box.get("phi")), rate_range=_pair(box.get("rate")))

    def _viscosity(self, phi, g):
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            below = self.etabar / (g ** self.a + self.c * np.clip(self.phi_J - phi, 0.0, None) ** self.b)
            above = self.etabar * g ** (-self.a)
            if self.has_yield_stress:
                above = above + self._sigma_y(phi) / g
        return np.where(phi <= self.phi_J, below, above)

    def _sigma_y(self, phi):
        at = np.maximum(phi, self.phi_J)
        used = np.asarray(phi) > self.phi_J
        if self.sigma0 is not None:
            return np.where(used, self.sigma0 * (at - self.phi_J) ** self.beta, 0.0)
        try:
            s = np.broadcast_to(np.asarray(self.yield_stress(at), dtype=float), np.shape(phi))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"yield_stress={self.yield_stress!r} is not accepted: it must return "
                             f"numbers of phi's shape {np.shape(phi)} ({exc})") from None
        bad = used & ~(s >= 0.0)  # negative or NaN (inf is a rigid plug, allowed)
        if np.any(bad):
            k = np.flatnonzero(bad.ravel())[0]
            raise ValueError(
                f"yield_stress={self.yield_stress!r} is not accepted: sigma_o(phi={at.ravel()[k]:.6g}) "
                f"= {s.ravel()[k]:.6g}, expected >= 0 (a negative one would oppose the shear rate)")
        return np.where(used, s, 0.0)

    def warn_outside(self, phi, rate, stacklevel=3):
        """One RuntimeWarning for the points (phi, |rate|) outside the calibrated
        box, saying how far; nothing without a box or inside it."""
        phi, rate = np.broadcast_arrays(np.asarray(phi, dtype=float), np.abs(np.asarray(rate, dtype=float)))
        parts = []
        n = phi.size
        for name, values, box, spec in (("phi", phi, self.phi_range, ".3g"),
                                        ("rate", rate, self.rate_range, ".2g")):
            if box is None:
                continue
            v = values[np.isfinite(values) & ((values != 0) if name == "rate" else True)]
            out = v[(v < box[0]) | (v > box[1])]
            if out.size:
                far = [f"{box[0] - out.min():.3g} below" if name == "phi" else f"{box[0] / out.min():.3g}x below"
                       ] if out.min() < box[0] else []
                if out.max() > box[1]:
                    far.append(f"{out.max() - box[1]:.3g} above" if name == "phi"
                               else f"{out.max() / box[1]:.3g}x above")
                parts.append(f"{name} = {out.min():{spec}}-{out.max():{spec}} at {out.size} of {n} points "
                             f"(up to {' and '.join(far)} the box {box[0]:{spec}}-{box[1]:{spec}})")
        if parts:
            warnings.warn("LocalLaw evaluated outside its calibrated box: " + "; ".join(parts),
                          RuntimeWarning, stacklevel=stacklevel)


def _pair(value):
    return None if value is None else tuple(value)
