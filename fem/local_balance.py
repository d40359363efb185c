"""Local model of Kolmogorov flow with particle migration (paper Eqs. 3-4).

Unknowns on the periodic domain y in [0, L): the velocity v_x(y), the area
fraction phi(y) and the uniform normal stress P = sigma_yy. Units d0 = 1,
t0 = eta/k = 1, eta = k = 1 (stresses in k, velocities in d0/t0).

    d sigma_xy / dy = eta n(phi(y)) (v_x - A sin q y)                  (Eq. 3)
    sigma_xy = eta_s(phi, |gdot|) gdot,   gdot = d v_x / dy
    sigma_yy = eta_c(phi, |gdot|) |gdot| = P, uniform                   (Eq. 4)
    (1/L) int phi dy = phi_mean

so phi(y) follows locally from inverting eta_c(phi, |gdot|) |gdot| = P for
phi at the local shear rate, and P is fixed by the mean of phi. Without
migration phi = phi_mean everywhere and P is not an unknown (sigma_yy is then
the non-uniform local normal stress profile). The number density n(phi) is
that of the 50:50 mixture, :func:`~.mixture.number_density` (the paper writes
Eq. (3) with 4 phi / (pi d0^2), the density of equal disks of diameter d0).

Regularisation: every |gdot| entering the laws is replaced by
G = sqrt(gdot^2 + eps^2), and sigma_xy = eta_s(phi, G) gdot. Where phi
exceeds phi_J a yield stress makes sigma_xy jump where gdot changes sign;
the regularised law is smooth (a Bercovier-Engelman regularised Bingham law)
and the unregularised limit is approached by continuation: eps is lowered
geometrically from A q to the requested value, each level started from the
previous solution. :class:`LocalSolution` records the path and the relative
change of sigma_xy between the last two levels, a measure of how much the
final eps still matters.

Discretisation: C1 cubic Hermite elements for v_x on the periodic mesh
(:class:`~.periodic.PeriodicLine` with ``local_basis=True``), weak form
    int sigma_xy w' + n(phi) (v_x - u) w dy = 0   for all periodic w,
Newton iterations with a Jacobian assembled by scikit-fem (pointwise
derivatives of the user's laws by central differences), bordered by the
mean-phi constraint, with a backtracking line search.
"""

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import BilinearForm, Functional, LinearForm, asm

from . import _checks
from .mixture import RATIO, number_density
from .periodic import periodic_line


@dataclass(frozen=True)
class LocalSolution:
    """Solution of the local model (:func:`solve_local_balance`).

    Arrays are at the mesh nodes ``y`` in [0, L) (units d0): ``v_x`` (d0/t0),
    ``shear_rate`` = d v_x/dy (1/t0, exact Hermite nodal derivative), ``phi``,
    ``sigma_xy`` = eta_s(phi, G) gdot and ``sigma_yy`` (stresses in k;
    ``sigma_yy`` is uniform with migration). ``eps_path`` lists the
    regularisation levels used (1/t0), ``eps_change`` the relative max-norm
    change of sigma_xy between the last two levels (0.0 if only one level),
    ``newton_iterations`` the total Newton steps; ``ratio`` the diameter ratio
    whose number density entered the drag.
    """

    y: np.ndarray
    v_x: np.ndarray
    shear_rate: np.ndarray
    phi: np.ndarray
    sigma_xy: np.ndarray
    sigma_yy: np.ndarray
    amplitude: float
    mode: int
    L: float
    phi_mean: float
    migration: bool
    ratio: float
    eps: float
    n_elements: int
    eps_path: tuple
    eps_change: float
    newton_iterations: int


@LinearForm
def _residual(w_, w):
    return w["sig"] * w_.grad[0] + w["fric"] * w_


@BilinearForm
def _jacobian(u, v, w):
    return w["k_gg"] * u.grad[0] * v.grad[0] + w["n"] * u * v + w["k_gv"] * u.grad[0] * v


@LinearForm
def _jacobian_p(v, w):
    return w["s_p"] * v.grad[0] + w["f_p"] * v


@LinearForm
def _constraint_row(v, w):
    return w["phi_g"] * v.grad[0]


@Functional
def _integral(w):
    return w["f"]


def solve_local_balance(eta_s, eta_c, *, amplitude, mode, L, phi_mean, migration=True,
                        n_elements=None, eps=None, phi_bounds=(0.0, 1.0), tol=1e-10,
                        max_newton=50, ratio=RATIO):
    """Solve the local force balance of Kolmogorov flow, optionally with migration.

    Parameters
    ----------
    eta_s, eta_c : callable or LocalLaw
        Shear and normal viscosities ``(phi, shear_rate) -> eta`` (vectorised,
        shear_rate >= 0 in 1/t0, result in eta = k t0), e.g.
        :class:`~.local_law.LocalLaw` objects (Eq. 1). ``eta_c`` must make
        eta_c(phi, G) G increasing in phi on ``phi_bounds`` (it is inverted
        for phi); with migration and small eps it needs a yield stress above
        phi_J, since where gdot = 0 only a yield stress can carry P.
    amplitude : float
        A > 0 of the imposed flow u = A sin(q y) (d0/t0).
    mode : int
        n >= 1, q = 2 pi n / L.
    L : float
        Period (d0).
    phi_mean : float
        Mean area fraction in (0, 1).
    migration : bool
        Solve for phi(y) and the uniform sigma_yy (Eq. 4); if False,
        phi = phi_mean.
    n_elements : int, optional
        Hermite elements; default ``max(200, 100 * mode)``.
    eps : float, optional
        Final regularisation of |gdot| (1/t0); default 1e-3 A q.
    phi_bounds : (float, float)
        Bracket for the inversion of sigma_yy for phi.
    tol : float
        Newton tolerance on the residual scaled by that of the imposed
        forcing (a line search stalled below 100 tol, or a Newton step below
        1e-11 A, also counts as converged: the round-off floor).
    max_newton : int
        Newton steps allowed per regularisation level.
    ratio : float
        Diameter ratio dL / dS of the mixture, for its number density
        n = :func:`~.mixture.number_density` (phi, ratio).

    Returns
    -------
    LocalSolution

    Raises
    ------
    ValueError
        Bad parameters.
    RuntimeError
        Newton does not converge even with smaller continuation steps, or
        phi(y) is pinned at a bound of ``phi_bounds`` (no phi reaches
        sigma_yy there).
    """
    for name, f in (("eta_s", eta_s), ("eta_c", eta_c)):
        if not callable(f):
            raise ValueError(f"{name}={f!r} is not accepted: give a callable (phi, shear_rate) -> eta "
                             "or a LocalLaw")
    A = _checks.positive_float("amplitude", amplitude)
    mode = _checks.positive_int("mode", mode)
    L = _checks.positive_float("L", L)
    phi_mean = _checks.fraction("phi_mean", phi_mean)
    if isinstance(phi_bounds, (str, bytes)) or not hasattr(phi_bounds, "__len__") or len(phi_bounds) != 2:
        raise ValueError(f"phi_bounds={phi_bounds!r} is not accepted: expected a pair (lo, hi)")
    lo, hi = (_checks.finite_float("phi_bounds", b) for b in phi_bounds)
    if not lo < phi_mean < hi:
        raise ValueError(f"phi_bounds={tuple(phi_bounds)!r} is not accepted: it must bracket "
                         f"phi_mean={phi_mean!r} (lo < phi_mean < hi)")
    q = 2.0 * np.pi * mode / L
    eps = 1e-3 * A * q if eps is None else _checks.positive_float("eps", eps)
    if n_elements is None:
        n_elements = max(200, 100 * mode)
    n_elements = _checks.positive_int("n_elements", n_elements, minimum=4)
    tol = _checks.positive_float("tol", tol)
    max_newton = _checks.positive_int("max_newton", max_newton)
    n_per_phi = number_density(1.0, ratio)

    prob = _Problem(eta_s, eta_c, A, q, L, phi_mean, bool(migration), n_elements, (lo, hi), n_per_phi)
    # the bracketing and the Newton steps evaluate the laws far outside any
    # calibrated box (phi = 0 at the bracket's end): only the solution is
    # checked against the boxes, once, below
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="LocalLaw evaluated outside its calibrated box")
        fields, path, change, iters = _solve(prob, A, q, eps, tol, max_newton, lo, hi)
    solution = LocalSolution(
        y=prob.line.nodes.copy(), v_x=fields["v_x"], shear_rate=fields["shear_rate"],
        phi=fields["phi"], sigma_xy=fields["sigma_xy"], sigma_yy=fields["sigma_yy"],
        amplitude=A, mode=mode, L=L, phi_mean=phi_mean, migration=bool(migration),
        ratio=float(ratio), eps=eps,
        n_elements=n_elements, eps_path=tuple(path), eps_change=change, newton_iterations=iters)
    for law in (eta_s, eta_c):
        if hasattr(law, "warn_outside"):
            law.warn_outside(solution.phi, solution.shear_rate, stacklevel=2)
    return solution


def _solve(prob, A, q, eps, tol, max_newton, lo, hi):
    """The continuation in eps from A q down to eps, Newton at each level:
    the final nodal fields, the eps path, the last step's relative change of
    sigma_xy and the Newton iterations."""
    eps_start = max(eps, A * q)
    z, P = prob.initial_guess(eps_start)
    path, iters, change = [], 0, 0.0
    level, step = eps_start, 0.3
    sigma_prev = None
    while True:
        try:
            z_new, P_new, k = prob.newton(z, P, level, tol, max_newton)
        except _NoConvergence as fail:
            if fail.args[0]:
                raise RuntimeError(_pinned_message(fail.args[0], (lo, hi), P, level)) from None
            if not path or step > 0.95:
                raise RuntimeError(
                    f"Newton did not converge at eps={level:.3g} (continuation from "
                    f"{eps_start:.3g} to {eps:.3g}); try a larger eps or more elements") from None
            step = step ** 0.5
            level = max(eps, path[-1] * step)
            continue
        z, P, iters = z_new, P_new, iters + k
        path.append(level)
        fields = prob.nodal_fields(z, P, level)
        sigma = fields["sigma_xy"]
        if sigma_prev is not None:
            change = float(np.abs(sigma - sigma_prev).max() / max(np.abs(sigma).max(), 1e-300))
        sigma_prev = sigma
        if level <= eps:
            break
        level = max(eps, level * step)

    # the loop ends at level == eps: fields are the final ones
    if fields["clipped"]:
        raise RuntimeError(_pinned_message(fields["clipped"], (lo, hi), P, eps))
    return fields, path, change, iters


class _NoConvergence(Exception):
    """Newton failed; args[0] is the number of nodes with phi pinned at a bound."""


def _pinned_message(count, bounds, P, eps):
    return (f"phi(y) is pinned at phi_bounds={bounds!r} at {count} node(s) (eps={eps:.3g}): no "
            f"area fraction gives sigma_yy={P:.6g} at the local shear rate; give eta_c a yield "
            "stress above phi_J, widen phi_bounds or increase eps")


class _Problem:
    """Discrete residual and Jacobian of the local model on one mesh."""

    def __init__(self, eta_s, eta_c, A, q, L, phi_mean, migration, n_elements, bounds, n_per_phi):
        self.eta_s, self.eta_c = eta_s, eta_c
        self.n_per_phi = n_per_phi  # n = n_per_phi * phi, the mixture's number density
        self.A, self.q, self.L, self.phi_mean = A, q, L, phi_mean
        self.migration, self.bounds = migration, bounds
        # exact shape functions: where sigma_xy saturates (flowing regions of a law
        # with sigma_xy / sigma_yy constant below phi_J) v_x and phi are set by
        # 1e-9 relative variations of sigma_xy, below the error of scikit-fem's
        # global-monomial Hermite basis on fine meshes (phi spikes of 0.07 at 1600
        # elements, see periodic.py)
        self.line = periodic_line(L, n_elements, local_basis=True)
        self.basis = self.line.basis
        self.u = A * np.sin(q * self.basis.mapping.F(self.basis.X)[0])
        self._cache = None

    # -- pointwise material functions -------------------------------------
    def _eta(self, f, phi, G):
        return np.broadcast_to(np.asarray(f(phi, G), dtype=float), np.shape(G))

    def phi_of(self, P, G):
        """Invert eta_c(phi, G) G = P for phi; returns phi and the mask of points pinned at a bound.

        Vectorised bisection, then Illinois (modified regula falsi) steps on
        the bracket ``phi_bounds``; needs only continuity and monotonicity in phi.
        """
        lo, hi = self.bounds

        def f(phi):
            return self._eta(self.eta_c, phi, G) * G - P

        a, b = np.full_like(G, lo), np.full_like(G, hi)
        fa, fb = f(a), f(b)
        below, above = fa >= 0.0, fb <= 0.0
        clipped = below | above
        fa, fb = np.where(clipped, -1.0, fa), np.where(clipped, 1.0, fb)
        for _ in range(10):  # bisection first: the law can be very nonlinear near phi_J
            c = 0.5 * (a + b)
            fc = np.where(clipped, 0.0, f(c))
            pos = fc > 0.0
            b, fb = np.where(pos, c, b), np.where(pos, fc, fb)
            a, fa = np.where(pos, a, c), np.where(pos, fa, fc)
        side = np.zeros(G.shape, dtype=np.int8)
        for _ in range(200):
            c = np.clip(b - fb * (b - a) / (fb - fa), a, b)
            fc = np.where(clipped, 0.0, f(c))
            pos = fc > 0.0
            fa = np.where(pos & (side == 1), 0.5 * fa, fa)
            fb = np.where(~pos & (side == -1), 0.5 * fb, fb)
            b, fb = np.where(pos, c, b), np.where(pos, fc, fb)
            a, fa = np.where(pos, a, c), np.where(pos, fa, fc)
            side = np.where(pos, 1, -1).astype(np.int8)
            if (np.abs(fc) <= 1e-12 * abs(P)).all() or ((b - a) <= 1e-14).all():
                break
        return np.where(below, lo, np.where(above, hi, c)), clipped

    def local(self, z, P, eps):
        """Fields and pointwise derivatives at the quadrature points (last call cached)."""
        key = (z.tobytes(), float(P), eps)
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        out = self._local(z, P, eps)
        self._cache = (key, out)
        return out

    def _local(self, z, P, eps):
        field = self.basis.interpolate(self.line.expand(z))
        v, g = np.asarray(field), np.asarray(field.grad[0])
        G = np.sqrt(g * g + eps * eps)
        if self.migration:
            phi, clipped = self.phi_of(P, G)
        else:
            phi, clipped = np.full_like(G, self.phi_mean), np.zeros(G.shape, bool)
        es = self._eta(self.eta_s, phi, G)
        out = {"v": v, "g": g, "G": G, "phi": phi, "sig": es * g,
               "fric": self.n_per_phi * phi * (v - self.u), "n": self.n_per_phi * phi}
        hG, hp = 1e-6, 1e-7
        des_dG = (self._eta(self.eta_s, phi, G * (1 + hG)) - self._eta(self.eta_s, phi, G * (1 - hG))) / (2 * hG * G)
        des_dp = (self._eta(self.eta_s, phi + hp, G) - self._eta(self.eta_s, phi - hp, G)) / (2 * hp)
        sig_g = es + g * des_dG * g / G
        sig_p = des_dp * g
        if self.migration:
            ec = self._eta(self.eta_c, phi, G)
            dec_dG = (self._eta(self.eta_c, phi, G * (1 + hG)) - self._eta(self.eta_c, phi, G * (1 - hG))) / (2 * hG * G)
            dec_dp = (self._eta(self.eta_c, phi + hp, G) - self._eta(self.eta_c, phi - hp, G)) / (2 * hp)
            Sc_p = np.maximum(dec_dp * G, 1e-300)
            Sc_g = (ec + G * dec_dG) * g / G
            phi_P = np.where(clipped, 0.0, 1.0 / Sc_p)
            phi_g = np.where(clipped, 0.0, -Sc_g / Sc_p)
        else:
            phi_P = phi_g = np.zeros_like(G)
        out.update(
            k_gg=sig_g + sig_p * phi_g, k_gv=self.n_per_phi * phi_g * (v - self.u),
            s_p=sig_p * phi_P, f_p=self.n_per_phi * phi_P * (v - self.u),
            phi_g=phi_g / self.L, phi_P=phi_P / self.L)
        return out

    # -- discrete equations ------------------------------------------------
    def residual(self, z, P, eps):
        w = self.local(z, P, eps)
        r = self.line.P.T @ asm(_residual, self.basis, sig=w["sig"], fric=w["fric"])
        if not self.migration:
            return r
        mean = _integral.assemble(self.basis, f=w["phi"]) / self.L
        return np.append(r, mean - self.phi_mean)

    def jacobian(self, z, P, eps):
        w = self.local(z, P, eps)
        J = self.line.reduce(asm(_jacobian, self.basis, k_gg=w["k_gg"], n=w["n"], k_gv=w["k_gv"]))
        if not self.migration:
            return J
        col = self.line.P.T @ asm(_jacobian_p, self.basis, s_p=w["s_p"], f_p=w["f_p"])
        row = self.line.P.T @ asm(_constraint_row, self.basis, phi_g=w["phi_g"])
        corner = _integral.assemble(self.basis, f=w["phi_P"])
        return sp.bmat([[J, col[:, None]], [row[None, :], np.array([[corner]])]], format="csc")

    def newton(self, z, P, eps, tol, max_newton):
        """Newton with backtracking; returns (z, P, iterations) or raises _NoConvergence."""
        x = z if not self.migration else np.append(z, P)
        n = self.line.n_dofs
        r_ref = np.linalg.norm(self.line.P.T @ asm(
            _residual, self.basis, sig=0.0 * self.u, fric=self.n_per_phi * self.phi_mean * self.u))

        def split(x):
            return (x[:n], x[n]) if self.migration else (x, P)

        def norm(r):
            rz = np.linalg.norm(r[:n]) / r_ref
            return np.hypot(rz, r[n]) if self.migration else rz

        # Newton steps are measured in units of A (velocity DOFs) and of P itself
        x_scale = np.full_like(x, self.A)
        if self.migration:
            x_scale[n] = abs(P)
        r = self.residual(*split(x), eps)
        res = norm(r)
        for k in range(1, max_newton + 1):
            with warnings.catch_warnings():
                warnings.simplefilter("error", spla.MatrixRankWarning)
                try:
                    dx = spla.spsolve(self.jacobian(*split(x), eps), -r)
                except spla.MatrixRankWarning:
                    raise _NoConvergence(self.clipped(*split(x), eps)) from None
            if not np.isfinite(dx).all():
                raise _NoConvergence(self.clipped(*split(x), eps))
            if np.abs(dx / x_scale).max() <= 1e-11:
                # converged to round-off (the residual cannot drop below tol)
                z, P = split(x)
                return z, float(P), k
            t = 1.0
            while True:
                x_try = x + t * dx
                if self.migration and x_try[n] <= 0.0:
                    t *= 0.5
                    continue
                r_try = self.residual(*split(x_try), eps)
                res_try = norm(r_try)
                if np.isfinite(res_try) and res_try <= (1.0 - 1e-4 * t) * res:
                    break
                t *= 0.5
                if t < 1e-4:
                    if res < 1e2 * tol:  # stalled on the round-off floor just above tol
                        z, P = split(x)
                        return z, float(P), k
                    raise _NoConvergence(self.clipped(*split(x), eps))
            x, r, res = x_try, r_try, res_try
            if res < tol:
                z, P = split(x)
                return z, float(P), k
        raise _NoConvergence(self.clipped(*split(x), eps))

    def clipped(self, z, P, eps):
        """Number of nodes where phi is pinned at a bound of phi_bounds."""
        return self.nodal_fields(z, P, eps)["clipped"]

    def initial_guess(self, eps):
        """Linear solution A B sin(q y) with eta_s at (phi_mean, A q); P from the mean of phi."""
        nodes = self.line.nodes
        g0 = max(self.A * self.q, eps)
        eta0 = float(self._eta(self.eta_s, np.array([self.phi_mean]), np.array([g0]))[0])
        if not np.isfinite(eta0):
            raise ValueError(f"eta_s gives a non-finite viscosity {eta0!r} at phi = {self.phi_mean!r}, "
                             f"shear rate {g0!r}: expected a finite value")
        n0 = self.n_per_phi * self.phi_mean
        B = n0 / (n0 + eta0 * self.q ** 2)
        z = self.line.from_nodes(self.A * B * np.sin(self.q * nodes),
                                 self.A * B * self.q * np.cos(self.q * nodes))
        if not self.migration:
            return z, np.nan
        G = np.sqrt(np.asarray(self.basis.interpolate(self.line.expand(z)).grad[0]) ** 2 + eps ** 2)
        lo, hi = self.bounds
        # bracket P between the normal stresses at the phi bounds, bisect on log P
        p_lo = float((self._eta(self.eta_c, np.full_like(G, lo), G) * G).min())
        p_hi = float((self._eta(self.eta_c, np.full_like(G, hi), G) * G).max())
        for bound, p in ((lo, p_lo), (hi, p_hi)):
            if not np.isfinite(p):
                raise ValueError(f"eta_c gives a non-finite normal stress at phi = {bound!r}: "
                                 "expected finite values on the phi bounds")
        a, b = np.log(max(p_lo, 1e-300)), np.log(p_hi)
        while b - a > 1e-6:  # P to 1e-6 relative: a start for Newton, not the answer
            m = 0.5 * (a + b)
            phi, _ = self.phi_of(np.exp(m), G)
            if _integral.assemble(self.basis, f=phi) / self.L > self.phi_mean:
                b = m
            else:
                a = m
        return z, float(np.exp(0.5 * (a + b)))

    def nodal_fields(self, z, P, eps):
        """Output fields at the mesh nodes."""
        v = self.line.node_values(z)
        g = self.line.node_slopes(z)
        G = np.sqrt(g * g + eps * eps)
        if self.migration:
            phi, clipped = self.phi_of(P, G)
            syy = np.full_like(G, P)
        else:
            phi, clipped = np.full_like(G, self.phi_mean), np.zeros(G.shape, bool)
            syy = self._eta(self.eta_c, phi, G) * G
        return {"v_x": v, "shear_rate": g, "phi": phi, "sigma_xy": self._eta(self.eta_s, phi, G) * g,
                "sigma_yy": syy, "clipped": int(clipped.sum())}
