"""The calibrated local law: Eq. (1) fitted to steady simple shear, and its file law.json.

For each stress o (sigma_xy: o = s, sigma_yy: o = c), with Dphi = phi_J - phi,

    sigma_o = etabar_o gdot / (gdot^a_o + c_o Dphi^b_o)              phi <= phi_J
    sigma_o = sigma0_o (phi - phi_J)^beta_o + etabar_o gdot^(1 - a_o)   phi >  phi_J

(pykolm.fem.LocalLaw; the yield stress sigma_o(phi) = sigma0_o (phi - phi_J)^beta_o).
Both branches give etabar_o gdot^(1 - a_o) at phi = phi_J, so each point's
model stress is continuous in phi_J as it crosses the point's phi: a point
is on the branch that the sign of phi - phi_J at the current phi_J gives
(phi = phi_J below), and a least-squares step that moves phi_J past it
changes its branch without a jump. The derivative in phi_J is not
continuous there (it is b c Dphi^(b-1) / (...) on one side and
beta sigma0 (phi - phi_J)^(beta-1) / (...) on the other); it is taken as 0
at a point exactly at phi_J.

The fit is least squares in log stress with the block errors as relative
weights, residual (log model - log sigma) / (sigma_err / sigma). One phi_J
is shared by both branches and both stresses. At fixed phi_J the two
stresses separate into two independent fits (6 parameters each, the
branches that have points); the profile chi2(phi_J) = chi2_xy + chi2_yy,
each refitted, is scanned over a phi_J grid and refined at its minimum (the
joint fit: every parameter and phi_J), and the phi_J interval is where the
profile lies within Delta chi2 = 1 of its minimum. Errors of the other
parameters come from the Jacobian of the joint fit (covariance (J^T J)^-1).
A branch without points at the fitted phi_J is left out of the model (its
parameters None). Each stress's chi2 has dof = n - (its parameters) - 1 when
phi_J is fitted; a p-value below REJECT_P marks the fit "rejected".

The points come from a sweep's catalogue (pykolm.study.catalog.load_sweep):
:func:`shear_points` picks the done shear runs with a steady verdict and
lists the others with their reason. :func:`write_law` / :func:`load_law`
write and read law.json (format FORMAT, version FORMAT_VERSION; docs/calibration.md).
"""
import hashlib
import json
import math
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import _validate
from ..fem import LocalLaw

FORMAT, FORMAT_VERSION = "pykolm-law", 1
STRESSES = ("sigma_xy", "sigma_yy")
#: the parameters of one stress, in covariance order (phi_J follows when fitted)
NAMES = ("etabar", "a", "b", "c", "sigma0", "beta")
YIELD_FORM = "sigma0 (phi - phi_J)^beta for phi > phi_J"
#: p-values below this mark a fit the data reject
REJECT_P = 1e-3
#: grid points of the phi_J profile scan
GRID = 41

# internal parameter vector: log etabar, a, log c, b, log sigma0, beta (the
# logarithms keep etabar, c, sigma0 positive); FREE_* index it per branch
_COMMON, _BELOW, _ABOVE = (0, 1), (2, 3), (4, 5)
# bounds of the internal parameters: a >= 0, 0 < b, beta <= 10, c, sigma0 in e^-40..e^40,
# so that a degenerate fit (b -> infinity, c -> 0) stays a valid law
_LOWER = np.array([-np.inf, 0.0, -40.0, 1e-9, -40.0, 1e-9])
_UPPER = np.array([np.inf, np.inf, 40.0, 10.0, 40.0, 10.0])


# --------------------------------------------------------------------------- the model

def _log_model(q, phi_J, phi, rate):
    """log sigma of the internal parameters q at each (phi, rate), and its
    derivatives (n, 7) in q's order then phi_J."""
    le, a, lc, b, ls, beta = q
    lg = np.log(rate)
    below = phi <= phi_J
    D = np.where(below, phi_J - phi, 0.0)
    E = np.where(below, 0.0, phi - phi_J)
    J = np.zeros((len(phi), 7))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ga = np.exp(a * lg)
        cDb = np.exp(lc) * np.where(D > 0, D ** b, 0.0)
        den = ga + cDb
        t = np.exp(le + (1.0 - a) * lg)   # etabar gdot^(1 - a)
        y = np.exp(ls) * np.where(E > 0, E ** beta, 0.0)
        s = t + y
        f = np.where(below, le + lg - np.log(den), np.log(s))
        logD = np.log(np.where(D > 0, D, 1.0))
        logE = np.log(np.where(E > 0, E, 1.0))
        Jb = [np.ones_like(lg), -ga * lg / den, -cDb / den, -cDb * logD / den, 0 * lg, 0 * lg,
              -np.where(D > 0, b * cDb / np.where(D > 0, D, 1.0), 0.0) / den]
        Ja = [t / s, -t * lg / s, 0 * lg, 0 * lg, y / s, y * logE / s,
              -np.where(E > 0, beta * y / np.where(E > 0, E, 1.0), 0.0) / s]
    for k in range(7):
        J[:, k] = np.where(below, Jb[k], Ja[k])
    return f, J


@dataclass
class _Data:
    """One stress's points: the weights of the log fit."""
    phi: np.ndarray
    rate: np.ndarray
    log_sigma: np.ndarray
    rel: np.ndarray     # relative errors sigma_err / sigma (ones without errors)

    def free(self, phi_J):
        """The internal parameters the points determine at phi_J (the branches that have points)."""
        below = self.phi <= phi_J
        return list(_COMMON) + (list(_BELOW) if below.any() else []) + (list(_ABOVE) if (~below).any() else [])

    def start(self, phi_J):
        """A staged starting point: the plateau viscosity and a = 0.5, b = 2, c = 1 below
        jamming; the yield stress from the excess over etabar gdot^(1/2) above."""
        below = self.phi <= phi_J
        lg = np.log(self.rate)
        le = float(np.median((self.log_sigma - lg)[below])) if below.any() else float(
            np.median(self.log_sigma - 0.5 * lg))
        q = np.array([le, 0.5, 0.0, 2.0, 0.0, 1.0])
        if (~below).any():
            E = self.phi[~below] - phi_J
            excess = np.exp(self.log_sigma[~below]) - np.exp(le + 0.5 * lg[~below])
            ok = excess > 0
            if ok.any() and len(np.unique(E[ok])) >= 2:
                q[5], q[4] = np.clip(np.polyfit(np.log(E[ok]), np.log(excess[ok]), 1), [0.05, -50], [10, 50])
            else:
                q[4] = float(np.log(np.median(np.exp(self.log_sigma[~below])) / np.median(E)))
        return q


def _fit_fixed(data, phi_J, starts):
    """Least squares at fixed phi_J from each start; the best: (q, chi2, free)."""
    from scipy.optimize import least_squares

    free = data.free(phi_J)
    best = None
    for q0 in starts:
        q = np.array(q0, dtype=float)

        def residual(x):
            q[free] = x
            return (_log_model(q, phi_J, data.phi, data.rate)[0] - data.log_sigma) / data.rel

        def jacobian(x):
            q[free] = x
            return _log_model(q, phi_J, data.phi, data.rate)[1][:, free] / data.rel[:, None]

        x0 = np.clip(q[free], _LOWER[free] + 1e-6, _UPPER[free] - 1e-6)
        sol = least_squares(residual, x0, jac=jacobian, bounds=(_LOWER[free], _UPPER[free]),
                            xtol=1e-12, ftol=1e-12, gtol=1e-12)
        chi2 = float(np.sum(sol.fun ** 2))
        if best is None or chi2 < best[1]:
            out = q.copy()
            out[free] = sol.x
            best = (out, chi2, free)
    return best


# --------------------------------------------------------------------------- results

@dataclass(frozen=True)
class StressFit:
    """Eq. (1) fitted to one stress: parameters and errors (NAMES -> value, None
    for a branch without points), the covariance of the fitted ones in
    covariance_order (phi_J last when it was fitted), chi2, dof, p_value,
    rejected (p_value < REJECT_P), n_points."""

    parameters: dict
    errors: dict
    covariance: list
    covariance_order: list
    chi2: float
    dof: int
    p_value: float
    rejected: bool
    n_points: int

    def to_dict(self):
        return dict(parameters=self.parameters, errors=self.errors, covariance=self.covariance,
                    covariance_order=self.covariance_order, chi2=self.chi2, dof=self.dof,
                    p_value=self.p_value, rejected=self.rejected, n_points=self.n_points)

    def law(self, phi_J, box=None):
        """The fem.LocalLaw of these parameters (with the calibrated box, if given)."""
        p = self.parameters
        box = box or {}
        if p["b"] is None or p["c"] is None:
            raise ValueError(f"no point lies below phi_J={phi_J!r}: b and c are not determined")
        return LocalLaw(etabar=p["etabar"], a=p["a"], b=p["b"], c=p["c"], phi_J=phi_J,
                        sigma0=p["sigma0"], beta=p["beta"], phi_range=box.get("phi"),
                        rate_range=box.get("rate"))


def _covariance(J, scale=1.0):
    """(J^T J)^-1 scale for the Jacobian J of weighted residuals; inf where singular."""
    try:
        return np.linalg.inv(J.T @ J) * scale
    except np.linalg.LinAlgError:
        return np.full((J.shape[1],) * 2, np.inf)


def _stress_fit(q, free, cov, chi2, n, phi_J_fitted, weighted):
    """The StressFit of internal parameters q (fitted: free) with the covariance
    `cov` of q[free] (+ phi_J last when fitted)."""
    from scipy.stats import chi2 as chi2_dist

    dof = n - len(free) - phi_J_fitted
    var = np.diag(cov)
    errors_int = [float("nan") if np.isnan(v) else float(np.sqrt(v)) if v >= 0 else float("inf") for v in var]
    names = ["etabar", "a", "c", "b", "sigma0", "beta"]   # internal order
    logs = {0: q[0], 2: q[2], 4: q[4]}                      # log etabar, log c, log sigma0
    params = {name: None for name in NAMES}
    errors = {name: None for name in NAMES}
    jac = []
    for j, i in enumerate(free):
        value = float(np.exp(q[i])) if i in logs else float(q[i])
        params[names[i]] = value
        errors[names[i]] = value * errors_int[j] if i in logs else errors_int[j]
        jac.append(value if i in logs else 1.0)
    order = [names[i] for i in free] + (["phi_J"] if phi_J_fitted else [])
    jac = np.array(jac + [1.0] * phi_J_fitted)
    with np.errstate(invalid="ignore"):   # inf * 0: an undetermined direction
        cov = cov * np.outer(jac, jac)
    perm = [order.index(name) for name in [*NAMES, "phi_J"] if name in order]
    order = [order[i] for i in perm]
    cov = cov[np.ix_(perm, perm)]
    p = float(chi2_dist.sf(chi2, dof)) if dof > 0 and weighted else float("nan")
    return StressFit(parameters=params, errors={k2: _num(v) for k2, v in errors.items()},
                     covariance=[[_num(v) for v in row] for row in cov], covariance_order=order,
                     chi2=chi2, dof=int(dof), p_value=p, rejected=bool(p < REJECT_P), n_points=int(n))


def _num(v):
    return None if v is None else float(v)


def fit_stress(phi, rate, sigma, sigma_err=None, *, phi_J, start=None):
    """Eq. (1) (both branches, those with points) fitted to one stress at a fixed
    phi_J: least squares in log sigma with weights sigma / sigma_err (unit
    weights without errors; the errors are then scaled by the reduced chi2).
    start: the internal start (log etabar, a, log c, b, log sigma0, beta).
    Returns a :class:`StressFit`."""
    data = _data("sigma", phi, rate, sigma, sigma_err)
    phi_J = _validate.real("phi_J", phi_J, low=0.0, high=1.0, low_open=True, high_open=True)
    q, chi2, free = _fit_fixed(data, phi_J, [data.start(phi_J) if start is None else start])
    J = _log_model(q, phi_J, data.phi, data.rate)[1][:, free] / data.rel[:, None]
    n, weighted = len(data.phi), sigma_err is not None
    scale = 1.0 if weighted else (chi2 / (n - len(free)) if n > len(free) else float("nan"))
    return _stress_fit(q, free, _covariance(J, scale), chi2, n, False, weighted)


def _data(name, phi, rate, sigma, sigma_err):
    phi = _validate.array("phi", phi, (None,))
    n = len(phi)
    rate = _validate.array("rate", rate, (n,))
    sigma = _validate.array(name, sigma, (n,))
    _validate.elements("phi", phi, (phi > 0) & (phi < 1), "in (0, 1)")
    _validate.elements("rate", rate, rate > 0, "> 0")
    _validate.elements(name, sigma, sigma > 0, "> 0")
    if sigma_err is None:
        rel = np.ones(n)
    else:
        err = _validate.array(name + "_err", sigma_err, (n,))
        _validate.elements(name + "_err", err, err > 0, "> 0 (an error)")
        rel = err / sigma
    return _Data(phi, rate, np.log(sigma), rel)


@dataclass(frozen=True)
class CalibratedLaw:
    """Eq. (1) for both stresses with one phi_J: the law.json contents.

    phi_J, phi_J_interval (the profile likelihood's Delta chi2 = 1 interval;
    [phi_J, phi_J] when fixed), phi_J_interval_2sigma (Delta chi2 = 4), phi_J_error (the Jacobian's; None when fixed),
    phi_J_fixed, phi_J_range (the scanned range), sigma_xy / sigma_yy
    (fem.LocalLaw with the box), fits (stress name -> StressFit), joint
    (chi2, dof, p_value of both stresses together), profile ({"phi_J": [...],
    "chi2": [...]}, the scan), box ({"phi": [lo, hi], "rate": [lo, hi]}),
    points ({"used": [...], "left_out": [...]}), source (sweep, versions),
    origin ({"path": ..., "sha256": ...} of the file load_law read it from,
    {} otherwise; not written into law.json). ``stress(phi, gdot)`` is
    sigma_xy's."""

    phi_J: float
    phi_J_interval: tuple
    phi_J_interval_2sigma: tuple
    phi_J_error: object
    phi_J_fixed: bool
    phi_J_range: tuple
    fits: dict
    joint: dict
    profile: dict
    box: dict
    points: dict = field(default_factory=lambda: {"used": [], "left_out": []})
    source: dict = field(default_factory=dict)
    origin: dict = field(default_factory=dict, compare=False)

    @property
    def sigma_xy(self):
        return self.fits["sigma_xy"].law(self.phi_J, self.box)

    @property
    def sigma_yy(self):
        return self.fits["sigma_yy"].law(self.phi_J, self.box)

    def stress(self, phi, gdot):
        """sigma_xy of the law (k): odd in gdot."""
        return self.sigma_xy.stress(phi, gdot)

    @property
    def rejected(self):
        """The stresses whose fit the data reject (p < REJECT_P)."""
        return [name for name in STRESSES if self.fits[name].rejected]

    @property
    def interval_at_scan_edge(self):
        """Whether the phi_J interval reaches the scanned range's end (then it is a bound, not an interval)."""
        return not self.phi_J_fixed and (self.phi_J_interval[0] <= self.phi_J_range[0]
                                         or self.phi_J_interval[1] >= self.phi_J_range[1])

    def to_dict(self):
        d = dict(format=FORMAT, format_version=FORMAT_VERSION, phi_J=self.phi_J,
                 phi_J_interval=list(self.phi_J_interval),
                 phi_J_interval_2sigma=list(self.phi_J_interval_2sigma), phi_J_error=self.phi_J_error,
                 phi_J_fixed=self.phi_J_fixed, phi_J_range=list(self.phi_J_range))
        d.update({name: self.fits[name].to_dict() for name in STRESSES})
        d.update(joint=self.joint, yield_stress_form=YIELD_FORM, reject_below_p=REJECT_P,
                 box=self.box, profile=self.profile, points=self.points, source=self.source)
        return d


# --------------------------------------------------------------------------- the joint fit

def calibrate(phi, rate, sigma_xy, sigma_xy_err, sigma_yy, sigma_yy_err, *, phi_J=None,
              phi_J_range=None, grid=GRID, points=None, source=None):
    """Fit Eq. (1) to both stresses of steady shear points (arrays over the
    points; stresses and errors in k, rates in 1/t0) with one phi_J: fixed
    when phi_J is given, else fitted, its interval from the profile
    likelihood scanned on `grid` points of phi_J_range (default: from the
    lowest phi to the highest + 0.03). points, source: recorded as given.
    Returns a :class:`CalibratedLaw`."""
    from scipy.optimize import minimize_scalar
    from scipy.stats import chi2 as chi2_dist

    datas = {"sigma_xy": _data("sigma_xy", phi, rate, sigma_xy, sigma_xy_err),
             "sigma_yy": _data("sigma_yy", phi, rate, sigma_yy, sigma_yy_err)}
    phi = datas["sigma_xy"].phi
    n = len(phi)
    for name, v, what in (("phi", phi, "b, c and the yield stress"), ("rate", datas["sigma_xy"].rate, "a")):
        if len(np.unique(v)) < 2:
            raise ValueError(f"{name} has one value ({float(v[0])!r}): {what} cannot be determined; "
                             "expected at least two")
    fixed = phi_J is not None
    if fixed:
        phi_J = _validate.real("phi_J", phi_J, low=0.0, high=1.0, low_open=True, high_open=True)
        scan = (phi_J, phi_J)
    else:
        scan = (float(phi.min()), min(float(phi.max()) + 0.03, 0.999)) if phi_J_range is None else phi_J_range
        scan = tuple(_validate.array("phi_J_range", scan, (2,)))
        if not 0 < scan[0] < scan[1] < 1:
            raise ValueError(f"phi_J_range={list(scan)!r} is not accepted: expected 0 < low < high < 1")
        grid = _validate.positive_int("grid", grid, minimum=3)
    needed = 6 + 1 - fixed
    if n <= needed:
        raise ValueError(f"phi has {n} points: the {needed} parameters of each stress need more")

    cache = {}   # phi_J -> {stress: (q, chi2, free)}

    def profile(pj, warm=()):
        """chi2_xy + chi2_yy refitted at phi_J = pj from the fits in `warm` (the
        staged start without any, or where the branches differ from theirs)."""
        if pj not in cache:
            fits = {}
            for name, data in datas.items():
                starts = [w[name][0] for w in warm if w[name][2] == data.free(pj)] or [data.start(pj)]
                fits[name] = _fit_fixed(data, pj, starts)
            cache[pj] = fits
        return sum(f[1] for f in cache[pj].values())

    if fixed:
        best = phi_J
        profile(best)
        table = {"phi_J": [], "chi2": []}
        intervals = {1.0: (phi_J, phi_J), 4.0: (phi_J, phi_J)}
    else:
        values = np.linspace(scan[0], scan[1], grid)
        chi = np.empty(grid)
        for i, pj in enumerate(values):   # upwards, each from the last grid point's solution
            chi[i] = profile(float(pj), [cache[float(values[i - 1])]] if i else ())
        for i in range(grid - 2, -1, -1):  # downwards: keep the next point's solution where it does better
            pj, nxt = float(values[i]), cache[float(values[i + 1])]
            for name, data in datas.items():
                if nxt[name][2] == data.free(pj):
                    again = _fit_fixed(data, pj, [nxt[name][0]])
                    if again[1] < cache[pj][name][1]:
                        cache[pj][name] = again
            chi[i] = sum(f[1] for f in cache[pj].values())
        k = int(np.argmin(chi))
        near = [cache[float(values[k])]]
        res = minimize_scalar(lambda pj: profile(float(pj), near), method="bounded", options={"xatol": 1e-7},
                              bounds=(values[max(k - 1, 0)], values[min(k + 1, grid - 1)]))
        best = float(res.x) if res.fun <= chi[k] else float(values[k])
        chi_min = profile(best, near)
        intervals = {level: _interval(values, chi, best, chi_min, level, profile, cache) for level in (1.0, 4.0)}
        table = {"phi_J": [float(v) for v in values], "chi2": [float(c) for c in chi]}
    for name, data in datas.items():
        if not (data.phi <= best).any():
            raise ValueError(f"phi_J={best:.6g} lies below every point: the below-jamming branch of {name} "
                             "(b, c) is not determined; fix phi_J (--phi-J) or scan higher")

    # the joint Jacobian: each stress's parameters, then the shared phi_J when fitted
    blocks = [(name, *cache[best][name]) for name in datas]
    width = sum(len(free) for *_, free in blocks) + (not fixed)
    J = np.zeros((2 * n, width))
    columns, col, total, dof_total = {}, 0, 0.0, -1 + fixed
    for r, (name, q, chi2, free) in enumerate(blocks):
        data = datas[name]
        Jq = _log_model(q, best, data.phi, data.rate)[1] / data.rel[:, None]
        J[r * n:(r + 1) * n, col:col + len(free)] = Jq[:, free]
        if not fixed:
            J[r * n:(r + 1) * n, -1] = Jq[:, 6]
        columns[name] = list(range(col, col + len(free))) + ([width - 1] if not fixed else [])
        col += len(free)
        total += chi2
        dof_total += n - len(free)
    cov = _covariance(J)
    fits = {name: _stress_fit(q, free, cov[np.ix_(columns[name], columns[name])], chi2, n, not fixed, True)
            for name, q, chi2, free in blocks}
    phi_J_error = None if fixed else float(np.sqrt(cov[-1, -1])) if cov[-1, -1] >= 0 else float("inf")
    box = {"phi": [float(phi.min()), float(phi.max())],
           "rate": [float(datas["sigma_xy"].rate.min()), float(datas["sigma_xy"].rate.max())]}
    joint = dict(chi2=float(total), dof=int(dof_total),
                 p_value=float(chi2_dist.sf(total, dof_total)) if dof_total > 0 else float("nan"))
    return CalibratedLaw(phi_J=float(best), phi_J_interval=tuple(float(v) for v in intervals[1.0]),
                         phi_J_interval_2sigma=tuple(float(v) for v in intervals[4.0]),
                         phi_J_error=phi_J_error, phi_J_fixed=fixed, phi_J_range=tuple(float(v) for v in scan),
                         fits=fits, joint=joint, profile=table, box=box,
                         points=points or {"used": [], "left_out": []}, source=source or {})


def _interval(values, chi, best, chi_min, level, profile, cache):
    """The outermost phi_J where the profile crosses chi_min + level, refined between
    the grid points (and the minimum) that bracket it; the scan's end where the
    profile stays below."""
    from scipy.optimize import brentq

    j = int(np.searchsorted(values, best))
    xs = np.insert(values, j, best)
    inside = np.flatnonzero(np.insert(chi, j, chi_min) <= chi_min + level)
    i0, i1 = inside[0], inside[-1]

    def crossing(a, b):
        warm = [cache[float(a)], cache[float(b)]]
        return brentq(lambda pj: profile(float(pj), warm) - chi_min - level, a, b, xtol=1e-7)

    lo = xs[0] if i0 == 0 else crossing(xs[i0 - 1], xs[i0])
    hi = xs[-1] if i1 == len(xs) - 1 else crossing(xs[i1], xs[i1 + 1])
    return lo, hi


# --------------------------------------------------------------------------- points from a catalogue

def shear_points(frame):
    """The calibration points of a sweep's catalogue (pykolm.study.catalog.load_sweep's
    DataFrame): the shear runs that are done with a steady verdict and positive
    stresses with errors. Returns (used, left_out): used a dict of arrays (key,
    phi, rate, sigma_xy, sigma_xy_err, sigma_yy, sigma_yy_err), left_out a list
    of {key, phi, rate, reason}."""
    columns = ("phi", "rate", "sigma_xy", "sigma_xy_err", "sigma_yy", "sigma_yy_err")
    used = {k: [] for k in ("key",) + columns}
    left_out = []
    if "kind" not in frame:
        return {k: np.array(v) for k, v in used.items()}, left_out
    for row in frame[frame["kind"] == "shear"].to_dict("records"):
        reason = _reason(row)
        if reason:
            left_out.append(dict(key=str(row["key"]), phi=_num_or_none(row.get("phi")),
                                 rate=_num_or_none(row.get("rate")), reason=reason))
            continue
        used["key"].append(str(row["key"]))
        used["phi"].append(float(row["phi"]))
        used["rate"].append(float(row["rate"]))
        for name in STRESSES:
            used[name].append(float(row[f"steady_{name}"]))
            used[name + "_err"].append(float(row[f"steady_{name}_err"]))
    return {k: np.array(v, dtype=object if k == "key" else float) for k, v in used.items()}, left_out


def _reason(row):
    if row.get("status") != "done":
        error = row.get("error")
        return f"status {row.get('status')}" + (f": {error}" if isinstance(error, str) and error else "")
    if isinstance(row.get("summary_error"), str):
        return row["summary_error"]
    steady = row.get("steady")
    if steady is not True and steady is not np.True_:
        details = row.get("steady_details")
        return "not steady" + (f": {' '.join(str(details).split())}" if isinstance(details, str) else "")
    for name in STRESSES:
        value, err = row.get(f"steady_{name}"), row.get(f"steady_{name}_err")
        if not (_finite(value) and value > 0):
            return f"{name} = {value!r}: the log fit needs a positive stress"
        if not (_finite(err) and err > 0):
            return f"{name}_err = {err!r}: no block error to weight the point"
    return None


def _finite(v):
    return isinstance(v, (int, float, np.number)) and math.isfinite(v)


def _num_or_none(v):
    return float(v) if _finite(v) else None


def calibrate_points(used, left_out=(), *, source=None, **options):
    """:func:`calibrate` on shear_points' `used` arrays, recording every point used and left out."""
    if len(used["phi"]) == 0:
        raise ValueError("no shear run is usable: none is done with a steady verdict"
                         + (f" ({len(left_out)} left out)" if left_out else ""))
    records = [dict(key=str(k), phi=float(p), rate=float(r), sigma_xy=float(sx), sigma_xy_err=float(ex),
                    sigma_yy=float(sy), sigma_yy_err=float(ey))
               for k, p, r, sx, ex, sy, ey in zip(used["key"], used["phi"], used["rate"], used["sigma_xy"],
                                                  used["sigma_xy_err"], used["sigma_yy"], used["sigma_yy_err"])]
    return calibrate(used["phi"], used["rate"], used["sigma_xy"], used["sigma_xy_err"], used["sigma_yy"],
                     used["sigma_yy_err"], points={"used": records, "left_out": list(left_out)},
                     source=source, **options)


# --------------------------------------------------------------------------- law.json

def write_law(path, law):
    """law.json of a CalibratedLaw, written atomically; returns the path."""
    from ..runs.atomic import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(_plain(law.to_dict()), indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return path


def _plain(value):
    """JSON values: numpy scalars as Python numbers, non-finite numbers (an
    undetermined error, a p-value without dof) as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return _plain(value.item())
    return value


def load_law(path):
    """The CalibratedLaw of a law.json written by write_law (``pykolm calibrate``).
    A missing file raises FileNotFoundError, a damaged or foreign one
    ValueError, each naming the file; a law whose fit was rejected loads
    with a RuntimeWarning. The law's origin is the path and the SHA-256 of
    the bytes read."""
    path = Path(path)
    refusal = f"{str(path)!r} is not a readable pykolm law file"
    try:
        data = path.read_bytes()
        text = data.decode("utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"{str(path)!r}: no such law file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{refusal}: {exc}") from None
    try:
        d = json.loads(text)
    except ValueError as exc:
        raise ValueError(f"{refusal}: not JSON ({exc})") from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        got = d.get("format") if isinstance(d, dict) else type(d).__name__
        raise ValueError(f"{str(path)!r} is not a pykolm law file (format {got!r}, expected {FORMAT!r})")
    if d.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{refusal}: format_version {d.get('format_version')!r}, this pykolm reads "
                         f"{FORMAT_VERSION}")
    try:
        fits = {name: StressFit(**{k: d[name][k] for k in StressFit.__dataclass_fields__}) for name in STRESSES}
        fits = {name: replace(f, p_value=float("nan") if f.p_value is None else float(f.p_value))
                for name, f in fits.items()}
        law = CalibratedLaw(phi_J=float(d["phi_J"]), phi_J_interval=tuple(float(v) for v in d["phi_J_interval"]),
                            phi_J_interval_2sigma=tuple(float(v) for v in d["phi_J_interval_2sigma"]),
                            phi_J_error=d["phi_J_error"], phi_J_fixed=bool(d["phi_J_fixed"]),
                            phi_J_range=tuple(float(v) for v in d["phi_J_range"]), fits=fits,
                            joint=dict(d["joint"]), profile=dict(d["profile"]), box=dict(d["box"]),
                            points=dict(d["points"]), source=dict(d["source"]),
                            origin={"path": str(path), "sha256": hashlib.sha256(data).hexdigest()})
        if len(law.phi_J_interval) != 2 or not law.phi_J_interval[0] <= law.phi_J <= law.phi_J_interval[1]:
            raise ValueError(f"phi_J={law.phi_J!r} outside its interval {list(law.phi_J_interval)!r}")
        law.sigma_xy, law.sigma_yy   # the parameters make valid laws
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        what = f"missing entry {exc}" if isinstance(exc, KeyError) else str(exc)
        raise ValueError(f"{refusal}: {what}") from None
    if law.rejected:
        warnings.warn(f"{str(path)!r}: the data reject the fit of " + ", ".join(
            f"{name} (chi2/dof = {law.fits[name].chi2:.4g}/{law.fits[name].dof}, p = "
            f"{law.fits[name].p_value:.2g})" for name in law.rejected), RuntimeWarning, stacklevel=2)
    return law
