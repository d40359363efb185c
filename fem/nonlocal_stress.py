"""Non-local constitutive relations for the shear stress (paper Eqs. 7-8 and
the unnumbered fourth-order relation after them).

Second order (Helmholtz, Eq. 7):
    (1 - xi^2 d^2/dy^2) sigma = s
Fourth order:
    (1 - xi^2 d^2/dy^2 + (xi^4 - zeta^4) d^4/dy^4) sigma = s
on the periodic domain [0, L), with s the local stress sigma_L (the "source").
Lengths (y, L, xi, zeta) are in units of d0; sigma and s carry the same stress
unit (k in 2D, i.e. force per length) and only have to agree with each other.

In Fourier space the operator is the symbol
    S(q) = 1 + xi^2 q^2 + (xi^4 - zeta^4) q^4,
so a source cos(q y) gives sigma = cos(q y) / S(q), and the propagator of the
paper is alpha(q) = 1 / S(q). The problem is well posed only while S(q) > 0
for every q, i.e. zeta <= xi; larger zeta is refused.

Discretisation: C1 cubic Hermite elements (``skfem.ElementLineHermite``) for
both orders, weak form
    int sigma v + xi^2 sigma' v' + (xi^4 - zeta^4) sigma'' v'' dy = int s v dy
(no boundary terms on the periodic domain). The three matrices K0, K1, K2 are
assembled once per mesh and cached; a solve only forms
K0 + xi^2 K1 + (xi^4 - zeta^4) K2 and factorises it.
"""

import functools

import numpy as np
import scipy.sparse.linalg as spla
from scipy.interpolate import CubicSpline
from skfem import BilinearForm, LinearForm, asm
from skfem.helpers import dd, ddot, dot, grad

from . import _checks
from .periodic import periodic_line


@BilinearForm
def _mass(u, v, w):
    return u * v


@BilinearForm
def _stiffness(u, v, w):
    return dot(grad(u), grad(v))


@BilinearForm
def _bending(u, v, w):
    return ddot(dd(u), dd(v))


@LinearForm
def _load(v, w):
    return w["s"] * v


def nonlocal_symbol(q, xi, zeta=None):
    """Fourier symbol S(q) = 1 + xi^2 q^2 + (xi^4 - zeta^4) q^4 of the operator.

    ``q`` is a wave number in 1/d0 (array or scalar), ``xi`` and ``zeta`` are
    lengths in d0; ``zeta=None`` is the second-order model (no q^4 term).
    The propagator of the paper is ``1 / S(q)``.
    """
    xi2, c = _coefficients(xi, zeta)
    q2 = np.square(np.asarray(q, dtype=float))
    return 1.0 + xi2 * q2 + c * q2 * q2


class NonlocalOperator:
    """Cached FEM discretisation of the non-local operators on one periodic mesh.

    Use :func:`nonlocal_operator` to get a cached instance. Attributes
    ``K0``, ``K1``, ``K2`` are the periodic (reduced) mass, stiffness and
    bending matrices, ``line`` the :class:`~.periodic.PeriodicLine`.
    """

    def __init__(self, L, n_elements):
        self.line = periodic_line(L, n_elements)
        basis = self.line.basis
        self.K0 = self.line.reduce(asm(_mass, basis))
        self.K1 = self.line.reduce(asm(_stiffness, basis))
        self.K2 = self.line.reduce(asm(_bending, basis))

    def matrix(self, xi, zeta=None):
        """Periodic system matrix K0 + xi^2 K1 + (xi^4 - zeta^4) K2 (CSC)."""
        xi2, c = _coefficients(xi, zeta)
        return (self.K0 + xi2 * self.K1 + c * self.K2).tocsc()

    def load(self, source, y=None):
        """Periodic load vector int s v dy for a source.

        ``source`` is a vectorised callable s(y) (y in d0, any real y; it is
        called at quadrature points in [0, L]) or, with ``y`` given, sample
        values s(y_i) on a grid covering [0, L), interpolated by a periodic
        cubic spline (error O(h^4) for smooth profiles, h the sample spacing).
        """
        basis = self.line.basis
        x = basis.mapping.F(basis.X)[0]
        if callable(source):
            s = np.asarray(source(x), dtype=float)
            if s.shape != x.shape or not np.isfinite(s).all():
                raise ValueError(
                    "source is not accepted: the callable must return finite values of the "
                    "same shape as its argument")
        else:
            s = periodic_spline(y, source, self.line.L)(x)
        return self.line.P.T @ asm(_load, basis, s=s)

    def point_load(self, y0):
        """Periodic load vector of a unit point source delta(y - y0), y0 in [0, L)."""
        return np.asarray(self.line.probes([y0]).todense()).ravel()

    def solve(self, load, xi, zeta=None):
        """Periodic DOFs of sigma for a load vector (see :meth:`load`)."""
        return spla.spsolve(self.matrix(xi, zeta), load)

    def solve_with_sensitivities(self, load, xi, zeta=None):
        """DOFs of sigma and of its derivatives with respect to xi^2 and xi^4 - zeta^4.

        With A = K0 + xi^2 K1 + c K2 and A z = b: dz/d(xi^2) = -A^-1 K1 z and
        dz/dc = -A^-1 K2 z (one factorisation, three triangular solves).
        Returns ``(z, dz_dxi2, dz_dc)``.
        """
        lu = spla.splu(self.matrix(xi, zeta))
        z = lu.solve(np.asarray(load, dtype=float))
        return z, -lu.solve(self.K1 @ z), -lu.solve(self.K2 @ z)

    def evaluate(self, z, y):
        """Values at points ``y`` in [0, L) of the field with periodic DOFs ``z``."""
        return self.line.probes(y) @ z


@functools.lru_cache(maxsize=16)
def nonlocal_operator(L, n_elements):
    """Cached :class:`NonlocalOperator` for the period ``L`` (d0) and ``n_elements``."""
    return NonlocalOperator(float(L), int(n_elements))


def periodic_spline(y, values, L):
    """Periodic cubic spline through samples ``values`` at ``y`` (a grid covering [0, L)).

    Returns a callable of any real y (it wraps y into the period).
    """
    L = _checks.positive_float("L", L)
    y = _checks.covering_grid("y", y, L)
    v = _checks.finite_array("source", values, size=y.size)
    spline = CubicSpline(np.append(y, y[0] + L), np.append(v, v[0]), bc_type="periodic")
    y0 = y[0]

    def s(x):
        return spline(y0 + np.mod(np.asarray(x, dtype=float) - y0, L))

    return s


def solve_nonlocal(y, source, L, *, xi, zeta=None, n_elements=None):
    """Non-local shear stress sigma(y) for a local stress (source) on [0, L).

    Solves, on the periodic domain [0, L),
      ``zeta=None``:  (1 - xi^2 d^2/dy^2) sigma = source                (Eq. 7)
      otherwise:      (1 - xi^2 d^2/dy^2 + (xi^4 - zeta^4) d^4/dy^4) sigma = source
    with C1 cubic Hermite elements and returns sigma at the points ``y``.

    Parameters
    ----------
    y : array_like
        Points in [0, L) (units d0) where sigma is returned. When ``source``
        is an array, ``y`` is also its sample grid and must be strictly
        increasing and cover the period.
    source : array_like or callable
        The local stress sigma_L: values at ``y`` (a measured profile,
        interpolated by a periodic cubic spline) or a vectorised callable
        s(y). sigma comes out in the unit of ``source``.
    L : float
        Period in d0.
    xi : float
        Non-local length xi > 0 (d0).
    zeta : float or None
        Fourth-moment length 0 <= zeta <= xi (d0); ``None`` for the second
        order model. zeta > xi makes the symbol
        1 + xi^2 q^2 + (xi^4 - zeta^4) q^4 negative at large q and is refused.
    n_elements : int, optional
        Number of elements; default ``max(256, 2 * len(y))``.

    Returns
    -------
    ndarray
        sigma at ``y``. A source cos(q y) gives cos(q y) / S(q), see
        :func:`nonlocal_symbol`.
    """
    L = _checks.positive_float("L", L)
    _coefficients(xi, zeta)
    if callable(source):
        y = _checks.points_in_period("y", y, L)
        grid = None
    else:
        y = _checks.covering_grid("y", y, L)
        _checks.finite_array("source", source, size=y.size)
        grid = y
    if n_elements is None:
        n_elements = max(256, 2 * y.size)
    n_elements = _checks.positive_int("n_elements", n_elements, minimum=2)
    op = nonlocal_operator(L, n_elements)
    return op.evaluate(op.solve(op.load(source, grid), xi, zeta), y)


def green_function(y, L, *, xi, zeta=None, y0=0.0, n_elements=None):
    """FEM Green function G(y - y0) of the non-local operator on [0, L).

    The solution for a unit point source delta(y - y0), evaluated at the
    points ``y`` in [0, L). It is the propagator alpha(y - y0) of the paper
    (units 1/d0) and integrates to 1 over the period. Parameters as in
    :func:`solve_nonlocal`; default ``n_elements = max(512, 2 * len(y))``.
    At second order (or zeta = xi) the exact G has a kink at y0, which the C1
    elements cannot follow: there the error at y0 falls only as O(h) (-9e-3
    of a 0.5 peak at 256 elements for L = 40, xi = 1; -6e-4 at 4096) and is
    small a few elements away; :func:`green_function_exact` has no such error.
    """
    L = _checks.positive_float("L", L)
    _coefficients(xi, zeta)
    y = _checks.points_in_period("y", y, L)
    y0 = _checks.points_in_period("y0", [y0], L)[0]
    if n_elements is None:
        n_elements = max(512, 2 * y.size)
    n_elements = _checks.positive_int("n_elements", n_elements, minimum=2)
    op = nonlocal_operator(L, n_elements)
    return op.evaluate(op.solve(op.point_load(y0), xi, zeta), y)


def green_function_exact(y, L, *, xi, zeta=None, y0=0.0):
    """Closed-form periodic Green function G(y - y0) of the non-local operator.

    Second order: the periodic Green function of 1 - l^2 d^2/dy^2 is the
    image sum
        G_l(r) = [exp(-r/l) + exp(-(L - r)/l)] / (2 l (1 - exp(-L/l))),
    r = (y - y0) mod L; this equals cosh((|r| - L/2)/l) / (2 l sinh(L/(2 l)))
    and tends to exp(-|r|/xi)/(2 xi) (Eq. 8) for L >> xi.

    Fourth order: S(q) = (1 + a q^2)(1 + b q^2) with a + b = xi^2 and
    a b = xi^4 - zeta^4, so 1/S = [a/(1 + a q^2) - b/(1 + b q^2)] / (a - b) and
        G = [a G_sqrt(a) - b G_sqrt(b)] / (a - b).
    The roots are real and positive for zeta^4 >= 3 xi^4 / 4 and complex
    conjugate otherwise (then G is still real: the formula is evaluated in
    complex arithmetic); a = b uses the limit d(a G_sqrt(a))/da, and zeta = xi
    (b = 0) reduces to the second order G_xi. Units 1/d0; y, y0 in [0, L).
    """
    L = _checks.positive_float("L", L)
    xi2, c = _coefficients(xi, zeta)
    y = _checks.points_in_period("y", y, L)
    y0 = _checks.points_in_period("y0", [y0], L)[0]
    r = np.mod(y - y0, L)
    if c == 0.0:
        return _image_sum(r, L, np.sqrt(xi2)).real
    disc = xi2 * xi2 - 4.0 * c
    root = np.sqrt(complex(disc))
    a, b = (xi2 + root) / 2.0, (xi2 - root) / 2.0
    if abs(a - b) > 1e-5 * xi2:
        g = (a * _image_sum(r, L, np.sqrt(a)) - b * _image_sum(r, L, np.sqrt(b))) / (a - b)
    else:
        g = _image_sum_derivative(r, L, np.sqrt((a + b) / 2.0))
    return g.real


def _image_sum(r, L, ell):
    """G_l(r) for 1 - l^2 d^2 on the period L, r in [0, L); l may be complex (Re l > 0)."""
    return (np.exp(-r / ell) + np.exp(-(L - r) / ell)) / (2.0 * ell * -np.expm1(-L / ell))


def _image_sum_derivative(r, L, ell):
    """d(a G_sqrt(a))/da at a = ell^2, with a G = ell (E1 + E2) / (2 D)."""
    e1, e2, eL = np.exp(-r / ell), np.exp(-(L - r) / ell), np.exp(-L / ell)
    d = -np.expm1(-L / ell)
    f_ell = (e1 + e2) / (2.0 * d) + ell / 2.0 * (
        (r * e1 + (L - r) * e2) / (ell * ell * d) + (e1 + e2) * L * eL / (ell * ell * d * d))
    return f_ell / (2.0 * ell)


def _coefficients(xi, zeta):
    """Validated (xi^2, xi^4 - zeta^4) for the operator."""
    xi = _checks.positive_float("xi", xi)
    if zeta is None:
        return xi * xi, 0.0
    zeta = _checks.nonnegative_float("zeta", zeta)
    if zeta > xi:
        raise ValueError(
            f"zeta={zeta!r} > xi={xi!r} is not accepted: the symbol "
            "1 + xi^2 q^2 + (xi^4 - zeta^4) q^4 then becomes negative for "
            f"q > {_crossing(xi, zeta):.6g}/d0, which every fine enough mesh resolves "
            "(an ill-posed problem); 0 <= zeta <= xi is required")
    return xi * xi, xi ** 4 - zeta ** 4


def _crossing(xi, zeta):
    """Smallest q > 0 where the symbol vanishes (zeta > xi)."""
    c = zeta ** 4 - xi ** 4
    q2 = (xi * xi + np.sqrt(xi ** 4 + 4.0 * c)) / (2.0 * c)
    return np.sqrt(q2)
