"""Non-local stress solver (pykolm.fem.solve_nonlocal) against exact references."""

import numpy as np
import pytest
from skfem import Functional, LinearForm, asm

from pykolm.fem import (
    green_function,
    green_function_exact,
    nonlocal_operator,
    nonlocal_symbol,
    solve_nonlocal,
)

L = 20.0
XI = 1.5
# zeta values: None (2nd order), 0 and 1.0 (complex-conjugate roots of the
# symbol), 1.45 (real roots), (3/4)^(1/4) xi (double root), xi (no q^4 term).
ZETAS = [None, 0.0, 1.0, 1.45, 0.75 ** 0.25 * XI, XI]


def fourier_kernel(r, xi, zeta, n_max=20000):
    """Periodic Green function as its Fourier series (1/L) sum_n cos(q_n r) / S(q_n)."""
    q = 2 * np.pi * np.arange(1, n_max + 1) / L
    s = 1.0 + xi**2 * q**2 + (0.0 if zeta is None else xi**4 - zeta**4) * q**4
    return 1.0 / L + 2.0 / L * (np.cos(np.outer(r, q)) / s).sum(axis=1)


@pytest.mark.parametrize("zeta", ZETAS)
@pytest.mark.parametrize("mode", [1, 4])
def test_cosine_source_exact(zeta, mode):
    q = 2 * np.pi * mode / L
    y = np.linspace(0.0, L, 137, endpoint=False) + 0.01
    c = 0.0 if zeta is None else XI**4 - zeta**4
    symbol = 1 + XI**2 * q**2 + c * q**4  # written out, independent of nonlocal_symbol
    s = solve_nonlocal(y, lambda x: np.cos(q * x), L, xi=XI, zeta=zeta, n_elements=1000)
    np.testing.assert_allclose(s, np.cos(q * y) / symbol, rtol=0, atol=1e-8)
    np.testing.assert_allclose(nonlocal_symbol(q, XI, zeta), symbol, rtol=1e-15)


def test_sampled_source_exact():
    """A profile given as samples (periodic cubic spline) reproduces the Fourier solution."""
    q = 2 * np.pi * 2 / L
    y = (np.arange(400) + 0.5) * L / 400  # bin centres
    exact = np.cos(q * y) / (1 + XI**2 * q**2 + (XI**4 - 1.2**4) * q**4)
    s = solve_nonlocal(y, np.cos(q * y), L, xi=XI, zeta=1.2, n_elements=800)
    np.testing.assert_allclose(s, exact, rtol=0, atol=1e-8)


def l2_error(n_elements, zeta, q):
    op = nonlocal_operator(L, n_elements)
    z = op.solve(op.load(lambda x: np.cos(q * x)), XI, zeta)
    amp = 1.0 / nonlocal_symbol(q, XI, zeta)

    @Functional
    def err2(w):
        return (w["u"] - amp * np.cos(q * w.x[0])) ** 2

    basis = op.line.basis
    return np.sqrt(err2.assemble(basis, u=basis.interpolate(op.line.expand(z))))


@pytest.mark.parametrize("zeta", [None, 1.0])
def test_convergence_order_four(zeta):
    """Cubic Hermite elements converge with order 4 in L2 (slope fitted over 4 meshes)."""
    q = 2 * np.pi * 3 / L
    ns = np.array([20, 40, 80, 160])
    errors = np.array([l2_error(n, zeta, q) for n in ns])
    slope = np.polyfit(np.log(L / ns), np.log(errors), 1)[0]
    assert errors[-1] < errors[0]
    assert 3.8 < slope < 4.3, (slope, errors)


@pytest.mark.parametrize("zeta", ZETAS)
def test_green_function_integrates_to_one(zeta):
    op = nonlocal_operator(L, 400)
    z = op.solve(op.point_load(7.3), XI, zeta)

    @LinearForm
    def one(v, w):
        return v

    integral = asm(one, op.line.basis) @ op.line.expand(z)
    assert integral == pytest.approx(1.0, abs=1e-9)
    # independent quadrature of the closed form on a fine periodic grid
    r = np.linspace(0.0, L, 20000, endpoint=False)
    assert green_function_exact(r, L, xi=XI, zeta=zeta).mean() * L == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("zeta", ZETAS)
def test_closed_form_kernel_matches_fourier_series(zeta):
    r = np.linspace(0.0, L, 97, endpoint=False)
    exact = green_function_exact(r, L, xi=XI, zeta=zeta)
    series = fourier_kernel(r, XI, zeta)
    tol = 2e-4 if zeta in (None, XI) else 1e-9  # 2nd order series converges like 1/n
    np.testing.assert_allclose(exact, series, rtol=0, atol=tol * exact.max())


def test_second_order_kernel_is_cosh_form():
    r = np.linspace(0.0, L, 51, endpoint=False)
    y = np.minimum(r, L - r)
    cosh_form = np.cosh((y - L / 2) / XI) / (2 * XI * np.sinh(L / (2 * XI)))
    np.testing.assert_allclose(green_function_exact(r, L, xi=XI), cosh_form, rtol=1e-12)


@pytest.mark.parametrize("zeta", [0.0, 1.0, 1.45, 0.75 ** 0.25 * XI])
def test_fem_green_function_matches_closed_form(zeta):
    y = np.linspace(0.0, L, 160, endpoint=False)
    g = green_function(y, L, xi=XI, zeta=zeta, y0=5.0, n_elements=1600)
    exact = green_function_exact(y, L, xi=XI, zeta=zeta, y0=5.0)
    np.testing.assert_allclose(g, exact, rtol=0, atol=1e-7 * exact.max())


@pytest.mark.parametrize("zeta", [None, 1.0, 1.45])
def test_spike_source_reproduces_kernel(zeta):
    """A narrow normalised Gaussian source gives the closed-form kernel."""
    w, y0 = 0.01 * XI, 9.0

    def spike(x):
        d = np.mod(x - y0 + L / 2, L) - L / 2
        return np.exp(-0.5 * (d / w) ** 2) / (np.sqrt(2 * np.pi) * w)

    y = np.linspace(0.0, L, 200, endpoint=False)
    s = solve_nonlocal(y, spike, L, xi=XI, zeta=zeta, n_elements=4000)
    exact = green_function_exact(y, L, xi=XI, zeta=zeta, y0=y0)
    far = np.abs(np.mod(y - y0 + L / 2, L) - L / 2) > 10 * w
    np.testing.assert_allclose(s[far], exact[far], rtol=0, atol=1e-3 * exact.max())
    np.testing.assert_allclose(s, exact, rtol=0, atol=2e-2 * exact.max())


def test_zeta_larger_than_xi_refused():
    y = np.linspace(0.0, L, 40, endpoint=False)
    with pytest.raises(ValueError, match="symbol"):
        solve_nonlocal(y, np.cos(y), L, xi=1.0, zeta=1.01)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(xi=0.0), "xi=0.0"),
        (dict(xi=-1.0), "xi=-1.0"),
        (dict(xi=np.nan), "xi=nan"),
        (dict(xi=1.0, zeta=-0.1), "zeta=-0.1"),
        (dict(xi=1.0, zeta=np.inf), "zeta=inf"),
        (dict(xi=1.0, n_elements=1), "n_elements=1"),
    ],
)
def test_bad_parameters_refused(kwargs, match):
    y = np.linspace(0.0, L, 40, endpoint=False)
    with pytest.raises(ValueError, match=match):
        solve_nonlocal(y, np.cos(y), L, **kwargs)


def test_non_integer_element_count_is_a_type_error():
    y = np.linspace(0.0, L, 40, endpoint=False)
    with pytest.raises(TypeError, match="n_elements=10.5"):
        solve_nonlocal(y, np.cos(y), L, xi=1.0, n_elements=10.5)


def test_bad_profiles_refused():
    y = np.linspace(0.0, L, 40, endpoint=False)
    s = np.cos(y)
    with pytest.raises(ValueError, match="same length"):
        solve_nonlocal(y, s[:-1], L, xi=1.0)
    bad = s.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match=r"source\[3\]"):
        solve_nonlocal(y, bad, L, xi=1.0)
    with pytest.raises(ValueError, match="does not cover"):
        solve_nonlocal(y / 2, s, L, xi=1.0)
    with pytest.raises(ValueError, match=r"\[0, L\)"):
        solve_nonlocal(y + 1.0, s, L, xi=1.0)
    with pytest.raises(ValueError, match="increasing"):
        solve_nonlocal(y[::-1], s, L, xi=1.0)
    with pytest.raises(ValueError, match="L=-2"):
        solve_nonlocal(y, s, -2.0, xi=1.0)
    with pytest.raises(ValueError, match="finite values"):
        solve_nonlocal(y, lambda x: np.full_like(x, np.inf), L, xi=1.0)
