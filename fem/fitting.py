"""Fitting the non-local lengths xi, zeta to measured stress profiles (paper Fig. 3).

The model for a measured shear stress profile sigma(y) with local stress
sigma_L(y) (both on the same bin grid y covering [0, L)) is the solution of
    local   (order 0):  sigma = sigma_L                                   (no parameter)
    order 2:            (1 - xi^2 d^2) sigma = sigma_L                    (xi)
    order 4:            (1 - xi^2 d^2 + (xi^4 - zeta^4) d^4) sigma = sigma_L   (xi, zeta)
solved by :mod:`.nonlocal_stress` (sigma_L interpolated by a periodic cubic
spline). Lengths in d0, stresses in any common unit.

Least squares (``scipy.optimize.least_squares``, trust-region reflective) in
the parameters (xi, t = zeta / xi) with box bounds xi in [xi_min, L] and
t in [0, 1], i.e. 0 <= zeta <= xi: the symbol 1 + xi^2 q^2 + (xi^4 - zeta^4) q^4
stays positive for every q. The Jacobian is exact (derivatives of the discrete
solution from the same factorisation). Standard errors of (xi, zeta) come from
the Jacobian in (xi, zeta) at the optimum, cov = (J^T J)^-1, scaled by the
reduced chi^2 when no ``sigma_err`` is given. zeta enters only as zeta^4, so
its error is unreliable (infinite at zeta = 0) when zeta is small.

AIC: with ``sigma_err``, AIC = chi^2 + 2 k (Gaussian errors of known size);
without, AIC = N ln(RSS / N) + 2 k (chi2 is then the RSS); k = 0, 1, 2 for
local, 2nd, 4th order. The two are on different scales: compare AICs of one
definition only (``NonlocalFit.aic_definition`` names a fit's, AIC_DEFINITIONS
both).
"""

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ._stats import standard_errors
from . import _checks
from .nonlocal_stress import nonlocal_operator, periodic_spline

ORDER_NAMES = {0: "local", 2: "2nd", 4: "4th"}
#: the AIC of a fit weighted by sigma_err (True) and of an unweighted one (False)
AIC_DEFINITIONS = {True: "chi2 + 2 k", False: "n ln(chi2 / n) + 2 k"}
_N_PARAMS = {0: 0, 2: 1, 4: 2}


@dataclass(frozen=True)
class NonlocalFit:
    """Result of :func:`fit_nonlocal`.

    ``order`` is 0 (local model), 2 or 4. ``xi``, ``zeta`` (d0) and their
    standard errors ``xi_err``, ``zeta_err`` are ``None`` where the model has
    no such parameter. The model depends on zeta only through zeta^4 (in
    c = xi^4 - zeta^4), nearly linearly: ``zeta4_err`` is the standard
    error of zeta^4, and ``zeta_range`` the interval zeta^4 +- zeta4_err
    (within [0, xi^4]) as zeta, asymmetric; quote that. ``zeta_err`` is
    its linearisation in zeta, dzeta = dzeta^4 / (4 zeta^3), which
    overstates the precision unless zeta_range is nearly symmetric (it is
    infinite at zeta = 0, where zeta_range is still meaningful). ``chi2`` is the sum of squared (weighted) residuals,
    ``dof`` = N - k, ``aic`` as described in the module docstring and
    named by ``aic_definition`` (of ``weighted``).
    ``sigma_fit`` is the model profile at ``y``, ``residuals`` = sigma -
    sigma_fit (unweighted). ``at_bound`` is True when the optimum sits on a
    bound (zeta = 0, zeta = xi or xi at its limits), where the errors are
    not meaningful.
    """

    order: int
    xi: float | None
    zeta: float | None
    xi_err: float | None
    zeta_err: float | None
    chi2: float
    dof: int
    aic: float
    n_params: int
    weighted: bool
    at_bound: bool
    L: float
    n_elements: int
    y: np.ndarray = field(repr=False)
    sigma: np.ndarray = field(repr=False)
    sigma_local: np.ndarray = field(repr=False)
    sigma_fit: np.ndarray = field(repr=False)
    residuals: np.ndarray = field(repr=False)
    zeta4_err: float | None = None

    @property
    def zeta_range(self):
        """(low, high) of zeta from zeta^4 +- zeta4_err within [0, xi^4]; None
        below order 4."""
        if self.zeta is None:
            return None
        w, e = self.zeta ** 4, self.zeta4_err
        return (float(max(w - e, 0.0) ** 0.25), float(min(w + e, self.xi ** 4) ** 0.25))

    @property
    def name(self):
        """'local', '2nd' or '4th'."""
        return ORDER_NAMES[self.order]

    @property
    def aic_definition(self):
        """The AIC's formula: AIC_DEFINITIONS[weighted]."""
        return AIC_DEFINITIONS[self.weighted]

    @property
    def reduced_chi2(self):
        """chi2 / dof (nan if dof = 0)."""
        return self.chi2 / self.dof if self.dof > 0 else float("nan")

    def summary(self):
        """Scalars as a JSON-ready dict (no profiles)."""
        d = {k: v for k, v in asdict(self).items() if not isinstance(v, np.ndarray)}
        d["name"], d["reduced_chi2"], d["zeta_range"] = self.name, self.reduced_chi2, self.zeta_range
        d["aic_definition"] = self.aic_definition
        return d


@dataclass(frozen=True)
class ModelComparison:
    """Result of :func:`compare_models`: fits keyed 'local', '2nd', '4th'.

    ``best`` is the name with the lowest AIC, ``delta_aic`` the AIC
    differences to it and ``akaike_weights`` exp(-delta/2) normalised.
    """

    fits: dict
    best: str
    delta_aic: dict
    akaike_weights: dict

    def table(self):
        """Plain-text table of the fits, one line per model."""
        lines = [f"{'model':<6} {'xi':>18} {'zeta [1 s.e. range]':>24} {'chi2':>12} {'dof':>5} "
                 f"{'AIC':>12} {'dAIC':>9} {'weight':>7}"]
        for name, f in self.fits.items():
            zeta = "-" if f.zeta is None else f"{f.zeta:.4g} [{f.zeta_range[0]:.3g}, {f.zeta_range[1]:.3g}]"
            lines.append(
                f"{name:<6} {_pm(f.xi, f.xi_err):>18} {zeta:>24} "
                f"{f.chi2:12.5g} {f.dof:5d} {f.aic:12.5g} {self.delta_aic[name]:9.3g} "
                f"{self.akaike_weights[name]:7.3f}" + ("  <- best" if name == self.best else ""))
        return "\n".join(lines)


def fit_nonlocal(y, sigma, sigma_local, L, *, order=4, sigma_err=None, xi0=None, zeta0=None,
                 n_elements=None):
    """Fit the non-local model of the given order to a measured profile.

    Parameters
    ----------
    y : array_like
        Bin positions in [0, L) (d0), strictly increasing, covering the period.
    sigma : array_like
        Measured shear stress at ``y``.
    sigma_local : array_like
        Local stress sigma_L at ``y`` (the source), same unit as ``sigma``.
    L : float
        Period (d0).
    order : {4, 2, 0}
        Model order; 0 is the local model sigma = sigma_L (nothing fitted).
    sigma_err : array_like, optional
        Standard errors of ``sigma`` (> 0); weights 1/sigma_err^2. Without
        them the fit is unweighted and the errors are scaled by the reduced
        chi^2.
    xi0, zeta0 : float, optional
        Initial guesses (xi0 > 0, 0 <= zeta0 <= xi0); by default the best
        point of a coarse grid.
    n_elements : int, optional
        FEM elements; default ``max(256, 2 * len(y))``.

    Returns
    -------
    NonlocalFit
    """
    L = _checks.positive_float("L", L)
    y = _checks.covering_grid("y", y, L)
    sigma = _checks.finite_array("sigma", sigma, size=y.size)
    sigma_local = _checks.finite_array("sigma_local", sigma_local, size=y.size)
    if order not in _N_PARAMS:
        raise ValueError(f"order={order!r} is not accepted: use 0 (local), 2 or 4")
    if sigma_err is None:
        weights = np.ones_like(sigma)
    else:
        err = _checks.finite_array("sigma_err", sigma_err, size=y.size)
        _checks.elements("sigma_err", err, err > 0, "> 0 (an error)")
        weights = 1.0 / err
    if xi0 is not None:
        xi0 = _checks.positive_float("xi0", xi0)
    if zeta0 is not None:
        zeta0 = _checks.nonnegative_float("zeta0", zeta0)
        if order != 4:
            raise ValueError(f"zeta0={zeta0!r} is not accepted for order={order}: only order 4 has zeta")
        if xi0 is None or zeta0 > xi0:
            raise ValueError(f"zeta0={zeta0!r} is not accepted: it needs xi0 and 0 <= zeta0 <= xi0 "
                             f"(xi0={xi0!r})")
    if n_elements is None:
        n_elements = max(256, 2 * y.size)
    n_elements = _checks.positive_int("n_elements", n_elements, minimum=2)
    if n_elements < y.size:
        # coarser elements than bins bias the lengths (zeta by 9% at 16 for 160 bins)
        raise ValueError(f"n_elements={n_elements} is not accepted: expected at least one element "
                         f"per data point (>= {y.size})")
    k = _N_PARAMS[order]
    if y.size <= k:
        raise ValueError(f"y has {y.size} points: order {order} needs more than {k}")

    kw = dict(order=order, weighted=sigma_err is not None, L=L, n_elements=n_elements, y=y,
              sigma=sigma, sigma_local=sigma_local)
    if order == 0:
        return _result(sigma_local, weights, None, None, None, None, False, **kw)
    model = _Model(y, sigma_local, L, n_elements)

    xi_min, xi_max = 1e-3 * float(np.min(np.diff(y))), L
    if xi0 is not None and not xi_min <= xi0 <= xi_max:
        raise ValueError(f"xi0={xi0!r} is not accepted: it must lie in [{xi_min:.3g}, L={L!r}]")

    # the optimiser sees residuals of order 1: its gradient tolerance is
    # absolute, and J^T r scales as the stress squared (an unweighted fit of
    # stresses ~1e-6 stopped at its starting point)
    unit = float(np.max(np.abs(weights * sigma)))
    unit = unit if unit > 0.0 else 1.0

    def residual(p):
        return weights * (model.profile(*_lengths(order, p)) - sigma) / unit

    def jacobian(p):
        xi, zeta = _lengths(order, p)
        J = _length_jacobian(order, xi, zeta, *model.profile_and_sensitivities(xi, zeta)[1:])
        if order == 4:  # the optimiser's (xi, t): zeta = t xi
            J = J @ np.array([[1.0, 0.0], [float(p[1]), xi]])
        return (weights / unit)[:, None] * J

    lower = [xi_min] + ([0.0] if order == 4 else [])
    upper = [xi_max] + ([1.0] if order == 4 else [])
    if xi0 is None:
        p0 = _grid_start(residual, order, xi_min, xi_max)
    else:
        p0 = [xi0] + ([0.5 if zeta0 is None else zeta0 / xi0] if order == 4 else [])
    sol = least_squares(residual, p0, jac=jacobian, bounds=(lower, upper), x_scale="jac",
                        xtol=1e-12, ftol=1e-12, gtol=1e-12)
    xi, zeta = _lengths(order, sol.x)
    prof, d_xi2, d_c = model.profile_and_sensitivities(xi, zeta)
    J = _length_jacobian(order, xi, zeta, d_xi2, d_c)
    if order == 4:
        # errors in (xi, zeta^4), where the model is nearly linear (and regular
        # at zeta = 0); zeta's is their linearisation dzeta = dzeta^4 / (4 zeta^3)
        J = np.column_stack([J[:, 0], -d_c])
    chi2 = float(np.sum((weights * (prof - sigma)) ** 2))
    errs = standard_errors(weights[:, None] * J, chi2, y.size - k, sigma_err is not None)
    zeta4_err = zeta_err = None
    if order == 4:
        zeta4_err = errs[1]
        zeta_err = zeta4_err / (4 * zeta ** 3) if zeta > 0 else float("inf")
    span = np.array(upper) - np.array(lower)
    at_bound = bool(np.any(np.abs(sol.x - lower) <= 1e-6 * span)
                    or np.any(np.abs(sol.x - upper) <= 1e-6 * span))
    return _result(prof, weights, xi, zeta if order == 4 else None, errs[0], zeta_err, at_bound,
                   zeta4_err=zeta4_err, **kw)


def compare_models(y, sigma, sigma_local, L, *, orders=(0, 2, 4), sigma_err=None, n_elements=None):
    """Fit the local (0), 2nd and 4th order models and rank them by AIC.

    Parameters as in :func:`fit_nonlocal`; ``orders`` picks the models (the
    local one is always useful as the baseline). Returns a
    :class:`ModelComparison` whose ``best`` is the model the data support
    (lowest AIC; a difference below ~2 is not a meaningful preference).
    """
    orders = tuple(orders)
    if not orders or any(o not in _N_PARAMS for o in orders):
        raise ValueError(f"orders={orders!r} is not accepted: choose from 0, 2, 4")
    fits = {ORDER_NAMES[o]: fit_nonlocal(y, sigma, sigma_local, L, order=o, sigma_err=sigma_err,
                                         n_elements=n_elements) for o in sorted(set(orders))}
    aic = {name: f.aic for name, f in fits.items()}
    best = min(aic, key=aic.get)
    delta = {name: a - aic[best] for name, a in aic.items()}
    w = {name: np.exp(-0.5 * d) for name, d in delta.items()}
    total = sum(w.values())
    return ModelComparison(fits=fits, best=best, delta_aic=delta,
                           akaike_weights={n: float(v / total) for n, v in w.items()})


def model_profile(fit, y):
    """The fitted model of a :class:`NonlocalFit` at any points ``y`` in [0, L) (d0).

    Order 0 returns the periodic cubic spline of sigma_L; orders 2 and 4
    solve the non-local problem with the fitted lengths on the fit's mesh.
    """
    y = _checks.points_in_period("y", y, fit.L)
    if fit.order == 0:
        return periodic_spline(fit.y, fit.sigma_local, fit.L)(y)
    op = nonlocal_operator(fit.L, fit.n_elements)
    return op.evaluate(op.solve(op.load(fit.sigma_local, fit.y), fit.xi, fit.zeta), y)


class _Model:
    """Model profiles at the data points for one data set (load and probes cached)."""

    def __init__(self, y, sigma_local, L, n_elements):
        self.op = nonlocal_operator(L, n_elements)
        self.load = self.op.load(sigma_local, y)
        self.probe = self.op.line.probes(y)

    def profile(self, xi, zeta):
        return self.probe @ self.op.solve(self.load, xi, zeta)

    def profile_and_sensitivities(self, xi, zeta):
        z, d_xi2, d_c = self.op.solve_with_sensitivities(self.load, xi, zeta)
        return self.probe @ z, self.probe @ d_xi2, self.probe @ d_c


def _lengths(order, p):
    """(xi, zeta) from the fit parameters (xi[, t = zeta / xi])."""
    xi = float(p[0])
    return (xi, None) if order == 2 else (xi, float(p[1]) * xi)


def _length_jacobian(order, xi, zeta, d_xi2, d_c):
    """d profile / d(xi[, zeta]) from the sensitivities to xi^2 and to
    c = xi^4 - zeta^4 (the coefficients of the operator)."""
    if order == 2:
        return (2 * xi * d_xi2)[:, None]
    return np.column_stack([2 * xi * d_xi2 + 4 * xi**3 * d_c, -4 * zeta**3 * d_c])


def _grid_start(residual, order, xi_min, xi_max):
    """Best point of a coarse log grid in xi (and a grid in t = zeta / xi)."""
    xis = np.geomspace(max(xi_min, 1e-3 * xi_max), 0.5 * xi_max, 16)
    ts = [None] if order == 2 else [0.3, 0.6, 0.8, 0.95]
    best, start = np.inf, None
    for xi in xis:
        for t in ts:
            p = [xi] if t is None else [xi, t]
            cost = float(np.sum(residual(p) ** 2))
            if cost < best:
                best, start = cost, p
    return start


def _result(prof, weights, xi, zeta, xi_err, zeta_err, at_bound, *, order, weighted, L,
            n_elements, y, sigma, sigma_local, zeta4_err=None):
    k = _N_PARAMS[order]
    chi2 = float(np.sum((weights * (prof - sigma)) ** 2))
    n = sigma.size
    if weighted:   # AIC_DEFINITIONS[True]
        aic = chi2 + 2 * k
    else:          # AIC_DEFINITIONS[False]
        aic = n * np.log(max(chi2, np.finfo(float).tiny) / n) + 2 * k
    return NonlocalFit(order=order, xi=xi, zeta=zeta, xi_err=xi_err, zeta_err=zeta_err, chi2=chi2,
                       dof=n - k, aic=float(aic), n_params=k, weighted=weighted, at_bound=at_bound,
                       L=L, n_elements=n_elements, y=y, sigma=sigma, sigma_local=sigma_local,
                       sigma_fit=prof, residuals=sigma - prof, zeta4_err=zeta4_err)


def _pm(value, err):
    if value is None:
        return "-"
    return f"{value:.4g} +- {err:.2g}" if err is not None else f"{value:.4g}"
