"""The propagator alpha(q_n) from measured profiles, and the paper's Eq. (6).

Saitoh & Tighe (PRL 122, 188001) measure the non-locality of the flow by

    alpha(q_n) = sigma_hat_xy(q_n) / sigma_hat_L(q_n),

the ratio of the Fourier coefficients, at the imposed wave number, of the
measured shear stress and of the local stress sigma_L(y) = sigma(phi(y),
gdot(y)) that the local law gives at the measured area fraction and shear
rate (their Fig. 3a diamonds; DESIGN.md section 3, step 4). alpha -> 1 for a
local material. Over several runs (n, or L) they fit Eq. (6),

    alpha(q) = alpha0 + psi |q| - (xi q)^2,

whose lengths psi and xi they report against phi and A (Fig. 4b, c).

The normal stress has its own ratio (beyond the paper): sigma_yy is even in
the flow, so its leading harmonic is 2 q_n, and

    alpha_yy(2 q_n) = Re sigma_hat_yy(2 q_n) / sigma_hat_yy,L(2 q_n)

with sigma_yy,L = eta_c(phi, |gdot|) |gdot| of the normal-stress law. The
y momentum balance makes the measured sigma_yy uniform in a steady state
(Eq. 4), so alpha_yy ~ 0 says that the local normal-stress law, at the
measured phi(y) and gdot(y), modulates a stress the disks keep uniform
(docs/analysis.md).

The local law is any object with ``stress(phi, gdot)`` (odd in gdot), such as
:class:`pykolm.fem.LocalLaw` with parameters from simple shear. Errors are
jackknife estimates over the run's blocks: sigma_L is non-linear in the
profiles, so it is recomputed from the profiles of all blocks but one.
"""
import os
import reprlib
from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..fem._checks import numeric
from ..fem._stats import standard_errors
from ..runs.profiles import fourier_coefficients
from ..runs.results import KolmogorovResult, load_result


# component -> (measured profile, harmonic of q_n it responds at)
COMPONENTS = {"xy": ("sigma_xy", 1), "yy": ("sigma_yy", 2)}


@dataclass(frozen=True)
class PropagatorPoint:
    """alpha at q = harmonic * q_n of one run. alpha is the real part of the
    ratio (the transform of a symmetric propagator is real); phase is the
    ratio's argument (radians), ~0 when the measured stress follows the local
    one in phase. harmonic is 1 for the shear stress and 2 for the normal
    stress (even in the flow, its leading harmonic is 2 q_n). NaN where a bin
    held no disk in some block (no shear rate there)."""

    q: float
    alpha: float
    alpha_err: float
    phase: float
    mode: int
    L: float
    harmonic: int = 1


def _component(component):
    if component not in COMPONENTS:
        raise ValueError(f"component={component!r} is invalid: expected 'xy' (shear stress) or "
                         "'yy' (normal stress)")
    return COMPONENTS[component]


def local_stress(profiles, law, component="xy"):
    """sigma_L(y) = law.stress(phi(y), shear_rate(y)) of measured profiles (a
    dict with 'phi' and 'shear_rate', e.g. result.profiles); component='yy'
    gives the normal stress |law.stress(phi, shear_rate)| (even in the shear
    rate) of the normal-stress law `law`. NaN where phi or the shear rate is
    (a bin that held no disk); a law that gives a stress of another shape, or
    NaN or inf at finite phi and shear rate, is refused with the bins and the
    values there."""
    _component(component)
    if not callable(getattr(law, "stress", None)):
        raise TypeError(f"law={law!r} is invalid: expected an object with stress(phi, gdot), "
                        "such as pykolm.fem.LocalLaw")
    if not hasattr(profiles, "__getitem__"):
        raise TypeError(f"profiles={type(profiles).__name__} is invalid: expected a dict of "
                        "profiles such as result.profiles")
    phi, gdot = (numeric(f"profiles[{k!r}]", profiles[k], "a numeric profile")
                 for k in ("phi", "shear_rate"))
    if phi.shape != gdot.shape:
        raise ValueError(f"profiles phi {phi.shape} and shear_rate {gdot.shape} differ in shape: "
                         "expected one value of each per bin")
    sigma = np.asarray(law.stress(phi, gdot), dtype=float)
    if sigma.shape != phi.shape:
        raise ValueError(f"law.stress gave a stress of shape {sigma.shape}: expected one value "
                         f"per bin, shape {phi.shape}")
    bad = ~np.isfinite(sigma) & np.isfinite(phi) & np.isfinite(gdot)
    if bad.any():
        values = {repr(float(v)) for v in sigma[bad]}
        where = [(i[0] if len(i) == 1 else i) for i in map(tuple, np.argwhere(bad)[:3])]
        shown = ", ".join(f"bin {i} (phi={phi[i]:.6g}, shear_rate={gdot[i]:.6g})" for i in where)
        raise ValueError(
            f"law.stress gave {values.pop() if len(values) == 1 else 'non-finite values'} at "
            f"{bad.sum()} of {bad.size} bins: {shown}{', ...' if bad.sum() > 3 else ''}; "
            "expected a finite stress at every measured phi and shear rate")
    return np.abs(sigma) if component == "yy" else sigma


def _block_stack(blocks, names):
    """The (n_blocks, n_bins) arrays `names` of `blocks`, checked."""
    missing = [k for k in names if k not in blocks]
    if missing:
        raise ValueError(f"blocks lack {', '.join(missing)}: expected per-block profiles of "
                         f"{', '.join(names)}")
    stack = {k: numeric(f"blocks[{k!r}]", blocks[k], "a numeric (n_blocks, n_bins) array")
             for k in names}
    shapes = {k: v.shape for k, v in stack.items()}
    n = len(stack["phi"])
    if n < 2 or any(v.ndim != 2 or v.shape != stack["phi"].shape for v in stack.values()):
        raise ValueError(f"blocks have shapes {shapes}: expected (n_blocks, n_bins) arrays of one "
                         "shape with n_blocks >= 2")
    return stack


def _jackknife(estimate, n):
    """estimate(keep) of all n blocks, and its jackknife standard error (of
    the real part; estimate may return arrays)."""
    full = estimate(np.ones(n, dtype=bool))
    leave_one_out = np.array([estimate(np.arange(n) != i) for i in range(n)]).real
    err = np.sqrt((n - 1) / n * np.sum((leave_one_out - leave_one_out.mean(axis=0)) ** 2, axis=0))
    return full, err


def local_stress_blocks(blocks, law, component="xy"):
    """(sigma_L, sigma_L_err): the local stress (:func:`local_stress`) of the
    mean profiles of `blocks` (name -> (n_blocks, n_bins) with 'phi' and
    'shear_rate') and its jackknife standard error per bin."""
    _component(component)
    stack = _block_stack(blocks, ("phi", "shear_rate"))
    return _jackknife(lambda keep: local_stress({k: v[keep].mean(axis=0) for k, v in stack.items()},
                                                law, component), len(stack["phi"]))


def propagator_from_blocks(blocks, L, mode, law, component="xy"):
    """:class:`PropagatorPoint` from per-block profiles (name -> (n_blocks,
    n_bins) arrays with 'phi', 'shear_rate' and the measured stress:
    'sigma_xy' for component='xy', 'sigma_yy' for 'yy') of a run with box
    length L and flow mode n. 'xy': alpha(q_n) = Re sigma_hat_xy(q_n) /
    sigma_hat_L(q_n) with the shear law; 'yy': alpha_yy(2 q_n) = Re
    sigma_hat_yy(2 q_n) / sigma_hat_yy,L(2 q_n) with the normal-stress law."""
    measured, harmonic = _component(component)
    L = _validate.real("L", L, low=0.0, low_open=True)
    mode = _validate.positive_int("mode", mode)
    stack = _block_stack(blocks, (measured, "phi", "shear_rate"))
    n = len(stack["phi"])
    n_bins = stack["phi"].shape[1]
    wave = f"{harmonic} q_n" if harmonic > 1 else "q_n"
    if 2 * harmonic * mode >= n_bins:
        need = f"{harmonic} mode" if harmonic > 1 else "mode"
        raise ValueError(f"mode={mode} is not resolved by {n_bins} bins: the {wave} coefficient "
                         f"needs {need} < n_bins / 2")

    def ratio(keep):
        mean = {k: v[keep].mean(axis=0) for k, v in stack.items()}
        local = local_stress(mean, law, component)
        c_sigma, c_local = fourier_coefficients(np.array([mean[measured], local]), L, mode,
                                                harmonics=harmonic)[:, harmonic - 1]
        if not np.isfinite(c_local):   # a bin that held no disk: no shear rate there
            return complex("nan")
        if abs(c_local) <= 1e-12 * np.abs(local).max():
            raise ValueError(f"the local stress has no Fourier component at {wave} (mode "
                             f"{mode}): alpha is undefined (does the law give a stress that "
                             "varies with the shear rate?)")
        return c_sigma / c_local

    full, err = _jackknife(ratio, n)
    return PropagatorPoint(q=2 * np.pi * harmonic * mode / L, alpha=float(full.real),
                           alpha_err=float(err), phase=float(np.angle(full)), mode=mode, L=L,
                           harmonic=harmonic)


def measure_propagator(result, law, component="xy"):
    """:class:`PropagatorPoint` of a Kolmogorov run with the local law `law`
    (the normal-stress law for component='yy', see
    :func:`propagator_from_blocks`); `result` is a KolmogorovResult or the
    path of its result.h5 (read with pykolm.load_result)."""
    if isinstance(result, (str, os.PathLike)):
        result = load_result(result)
    elif not isinstance(result, KolmogorovResult):
        raise TypeError(f"result={reprlib.repr(result)} is invalid: expected a KolmogorovResult "
                        "or the path of a result.h5")
    if getattr(result, "blocks", None) is None:
        raise ValueError("the result holds no per-block profiles (its writer did not record "
                         "them): rerun or resume it to measure the propagator")
    return propagator_from_blocks(result.blocks, result.metadata["L"], result.config.mode, law,
                                  component)


@dataclass(frozen=True)
class PropagatorFit:
    """Eq. (6) fitted to alpha(q): alpha0, psi (d0) and xi2 = xi^2 (d0^2)
    with standard errors; xi = sqrt(xi2) (NaN where xi2 < 0) and its error
    xi2_err / (2 xi). psi is 0 (err None) when fitted without the linear term.
    chi2 is weighted by 1/alpha_err^2 when errors were given; without them
    the errors are scaled by the reduced chi2, and are NaN for an
    interpolation (dof = 0)."""

    alpha0: float
    alpha0_err: float
    psi: float
    psi_err: float | None
    xi2: float
    xi2_err: float
    xi: float
    xi_err: float
    chi2: float
    dof: int


def fit_propagator(q, alpha, alpha_err=None, *, linear_term=True):
    """Least squares of alpha(q) = alpha0 + psi |q| - xi^2 q^2 (linear in
    alpha0, psi, xi^2); linear_term=False fits alpha0 - xi^2 q^2 (psi = 0,
    the paper's large-A case). Points: PropagatorPoint.q, .alpha, .alpha_err
    of several runs."""
    q = np.abs(_validate.array("q", q, (None,)))
    with np.errstate(over="ignore"):
        _validate.elements("q", q, np.isfinite(q ** 2), "a wave number whose square is finite (1/d0)")
    alpha = _validate.array("alpha", alpha, (len(q),))
    linear_term = _validate.flag("linear_term", linear_term)
    k = 3 if linear_term else 2
    if len(q) < k:
        raise ValueError(f"q has {len(q)} points: the fit needs at least {k}")
    if alpha_err is None:
        w = np.ones_like(q)
    else:
        err = _validate.array("alpha_err", alpha_err, (len(q),))
        _validate.elements("alpha_err", err, err > 0, "> 0 (an error)")
        w = 1.0 / err
    if len(np.unique(q)) < k:
        raise ValueError(f"q has {len(np.unique(q))} distinct |q|: the fit needs at least {k}")
    X = np.column_stack([np.ones_like(q), q, -q ** 2] if linear_term else [np.ones_like(q), -q ** 2])
    coef, *_ = np.linalg.lstsq(w[:, None] * X, w * alpha, rcond=None)
    chi2 = float(np.sum((w * (X @ coef - alpha)) ** 2))
    dof = len(q) - k
    errs = standard_errors(w[:, None] * X, chi2, dof, alpha_err is not None)
    xi2, xi2_err = float(coef[-1]), errs[-1]
    xi = float(np.sqrt(xi2)) if xi2 >= 0 else float("nan")
    return PropagatorFit(alpha0=float(coef[0]), alpha0_err=errs[0],
                         psi=float(coef[1]) if linear_term else 0.0,
                         psi_err=errs[1] if linear_term else None,
                         xi2=xi2, xi2_err=xi2_err, xi=xi,
                         xi_err=xi2_err / (2 * xi) if xi > 0 else float("nan"), chi2=chi2, dof=dof)
