"""Simple shear: the local constitutive law from homogeneous flows.

The paper calibrates its local law, Eq. (1), by simple shear over a grid of
(phi, gdot) (DESIGN.md section 3, step 1). :func:`run_shear` measures the
steady stresses of one such flow (a FIRE-relaxed random packing, Lees-Edwards
boundaries: the protocol of pykolm.runs.shear, in memory); :func:`fit_local_law`
fits Eq. (1) below jamming at a fixed phi_J (the special case of
:mod:`pykolm.analysis.law`, which fits both branches and phi_J),

    sigma = etabar gdot / (gdot^a + c (phi_J - phi)^b),

to the measurements and returns a :class:`pykolm.fem.LocalLaw`, which gives
the local stress of the Kolmogorov profiles (:mod:`pykolm.analysis.propagator`).
"""
from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..fem import LocalLaw
from ..runs.shear import ShearConfig, measure_shear
from .law import fit_stress


@dataclass(frozen=True)
class ShearPoint:
    """Steady simple shear at (phi, rate): the window means of sigma_xy and
    sigma_yy (k) with block standard errors. The power balance of
    overdamped disks, sigma_xy gdot L^2 = <sum_i F_i^2> / eta + dU/dt
    (DESIGN.md section 2): energy_drift = (Delta U / T) / (sigma_xy gdot L^2)
    over the window, ~0 in a steady state, and power_residual = |work -
    dissipation - Delta U / T| / work, which the samples resolve to their
    sampling noise. window: the strain window as run (its edges on steps)."""

    phi: float
    rate: float
    sigma_xy: float
    sigma_xy_err: float
    sigma_yy: float
    sigma_yy_err: float
    energy_drift: float
    power_residual: float
    N: int
    seed: int
    window: tuple
    n_samples: int
    pykolm_version: str
    pykolm_source: str


def run_shear(N, phi, rate, *, window=None, dt=0.1, seed=0, ratio=1.4, samples=200,
              n_blocks=10, fire_ftol=1e-12):
    """Shear a relaxed packing of N disks at area fraction phi with rate
    gdot (1/t0); average over the strain window gdot t in [window[0],
    window[1]] (the transient before it discarded; default ShearConfig's,
    [3, 6], past the transient measured at phi = 0.80-0.84, docs/shear.md) from `samples` samples
    spread evenly over it, in n_blocks blocks of equal size. Returns a
    :class:`ShearPoint`."""
    window = {} if window is None else dict(window=tuple(window))   # default: past the transient
    r = measure_shear(ShearConfig(N=N, phi=phi, rate=rate, dt=dt, seed=seed, ratio=ratio, samples=samples,
                                  n_blocks=n_blocks, fire_ftol=fire_ftol, **window))
    return ShearPoint(phi=r.config.phi, rate=r.config.rate, sigma_xy=r.mean["sigma_xy"],
                      sigma_xy_err=r.err["sigma_xy"], sigma_yy=r.mean["sigma_yy"], sigma_yy_err=r.err["sigma_yy"],
                      energy_drift=r.energy_drift, power_residual=r.power_residual, N=r.config.N,
                      seed=r.config.seed, window=r.window, n_samples=r.config.samples,
                      pykolm_version=r.metadata["pykolm_version"], pykolm_source=r.metadata["pykolm_source"])


@dataclass(frozen=True)
class LocalLawFit:
    """Eq. (1) below jamming fitted to simple-shear stresses: ``law`` (a
    LocalLaw), the parameters with standard errors (from the Jacobian in
    log stress; scaled by the reduced chi2 without errors), chi2, dof."""

    law: LocalLaw
    etabar: float
    etabar_err: float
    a: float
    a_err: float
    b: float
    b_err: float
    c: float
    c_err: float
    phi_J: float
    chi2: float
    dof: int


def fit_local_law(phi, rate, sigma, sigma_err=None, *, phi_J=0.842):
    """Fit sigma = etabar gdot / (gdot^a + c (phi_J - phi)^b) to measured
    stresses (> 0) at area fractions below phi_J (fixed) and rates > 0, by
    least squares in log sigma (weights sigma / sigma_err: relative
    errors). Use it for the shear stress (sigma_xy) or the normal one
    (sigma_yy). Returns a :class:`LocalLawFit`. It is the below-jamming case
    of :func:`pykolm.analysis.law.fit_stress` (both branches, phi_J fitted
    with both stresses: :func:`pykolm.analysis.law.calibrate`)."""
    phi = _validate.array("phi", phi, (None,))
    n = len(phi)
    rate = _validate.array("rate", rate, (n,))
    sigma = _validate.array("sigma", sigma, (n,))
    phi_J = _validate.real("phi_J", phi_J, low=0.0, high=1.0, low_open=True, high_open=True)
    _validate.elements("phi", phi, phi < phi_J, f"below phi_J={phi_J}")
    _validate.elements("rate", rate, rate > 0, "> 0")
    _validate.elements("sigma", sigma, sigma > 0, "> 0")
    if n <= 4:
        raise ValueError(f"phi has {n} points: the four parameters need more")
    for name, v, what in (("phi", phi, "b and c"), ("rate", rate, "a")):
        if len(np.unique(v)) < 2:
            raise ValueError(f"{name} has one value ({float(v[0])!r}): {what} cannot be determined; "
                             "expected at least two")
    fit = fit_stress(phi, rate, sigma, sigma_err, phi_J=phi_J)
    p, e = fit.parameters, fit.errors
    return LocalLawFit(law=fit.law(phi_J), etabar=p["etabar"], etabar_err=e["etabar"], a=p["a"], a_err=e["a"],
                       b=p["b"], b_err=e["b"], c=p["c"], c_err=e["c"], phi_J=phi_J, chi2=fit.chi2, dof=fit.dof)
