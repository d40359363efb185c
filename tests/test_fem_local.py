"""Local model with migration (pykolm.fem.solve_local_balance) and the Eq. (1) law."""

import numpy as np
import pytest
from scipy.integrate import solve_bvp

from pykolm.fem import LocalLaw, solve_local_balance

PHI_J = 0.842
SHEAR = dict(etabar=1.0, a=0.5, b=2.0, c=10.0)
NORMAL = dict(etabar=0.5, a=0.5, b=2.0, c=10.0)
# number density per unit area fraction of the 50:50 mixture at dL/dS = 1.4
# (DESIGN.md section 1): n = 8 phi / (pi (dL^2 + dS^2)), dL = 2.8/2.4, dS = 2/2.4
N_PER_PHI = 8 / (np.pi * ((2.8 / 2.4) ** 2 + (2 / 2.4) ** 2))


def test_local_law_matches_eq1():
    law = LocalLaw(phi_J=PHI_J, yield_stress=lambda p: 0.3 * (p - PHI_J) ** 0.7, **SHEAR)
    phi = np.array([0.80, 0.80, PHI_J, 0.85])
    g = np.array([1e-3, 2e-2, 1e-3, 1e-3])
    expected = np.array([
        1.0 / (1e-3**0.5 + 10.0 * 0.042**2),
        1.0 / (2e-2**0.5 + 10.0 * 0.042**2),
        1.0 / 1e-3**0.5,
        0.3 * 0.008**0.7 / 1e-3 + 1e-3**-0.5,
    ])
    np.testing.assert_allclose(law.viscosity(phi, g), expected, rtol=1e-13)
    np.testing.assert_allclose(law(phi, -g), expected, rtol=1e-13)
    np.testing.assert_allclose(law.stress(phi, -g), -expected * g, rtol=1e-13)
    assert law.stress(0.85, 0.0) == 0.0 and law.viscosity(0.85, 0.0) == np.inf
    # continuous across phi_J when the yield stress vanishes there
    eps = 1e-12
    assert law.viscosity(PHI_J - eps, 1e-3) == pytest.approx(law.viscosity(PHI_J + eps, 1e-3), rel=1e-6)


def test_local_stress_at_rest_is_zero_also_at_jamming():
    """sigma(phi, 0) = 0 on both sides of phi_J and at phi_J itself (where the
    viscosity below jamming is 0/0)."""
    law = LocalLaw(**SHEAR, phi_J=PHI_J, yield_stress=lambda phi: 0.1 * (phi - PHI_J))
    phi = np.array([0.8, PHI_J, 0.86])
    assert np.array_equal(law.stress(phi, 0.0), np.zeros(3))


@pytest.mark.parametrize("bad, match", [
    (dict(etabar=0.0), "etabar=0.0"), (dict(b=-1.0), "b=-1.0"), (dict(phi_J=1.2), "phi_J=1.2"),
    (dict(yield_stress=0.5), "yield_stress=0.5")])
def test_local_law_refuses_bad_parameters(bad, match):
    with pytest.raises(ValueError, match=match):
        LocalLaw(**{**SHEAR, "phi_J": PHI_J, **bad})


def test_local_law_refuses_non_numeric_phi_and_shear_rate_by_name():
    law = LocalLaw(**SHEAR, phi_J=PHI_J)
    with pytest.raises(TypeError, match=r"phi='a' is invalid: expected a number or an array"):
        law.stress("a", 1e-3)
    with pytest.raises(TypeError, match=r"gdot=\['fast'\] is invalid: expected a number"):
        law([0.8], ["fast"])


def test_local_law_refuses_a_negative_or_non_numeric_yield_stress():
    """Checked where it is used (phi > phi_J): a negative sigma_o would give
    a stress opposite to the shear rate; below phi_J it is never asked for."""
    negative = LocalLaw(**SHEAR, phi_J=PHI_J, yield_stress=lambda phi: -5.0 * (phi - PHI_J))
    assert negative.stress(0.8, 1e-4) > 0
    with pytest.raises(ValueError, match=r"sigma_o\(phi=0\.9\) = -0\.29, expected >= 0"):
        negative.stress(np.array([0.8, 0.9]), 1e-4)
    with pytest.raises(ValueError, match=r"must return numbers of phi's shape \(2,\)"):
        LocalLaw(**SHEAR, phi_J=PHI_J, yield_stress=lambda phi: "x").viscosity(np.array([0.9, 0.8]), 1e-4)


@pytest.mark.parametrize("mode, ratio, n_per_phi", [
    (1, 1.4, N_PER_PHI), (3, 1.4, N_PER_PHI), (1, 1.0, 4 / np.pi)])  # ratio 1: equal disks of d0
def test_no_migration_constant_viscosity_is_exact(mode, ratio, n_per_phi):
    A, L, phi_mean, eta = 1e-3, 20.0, 0.8, 2.5
    sol = solve_local_balance(lambda p, g: np.full_like(g, eta), lambda p, g: 1.0 + 0 * g,
                              amplitude=A, mode=mode, L=L, phi_mean=phi_mean, migration=False,
                              ratio=ratio)
    assert sol.ratio == ratio
    q = 2 * np.pi * mode / L
    n = n_per_phi * phi_mean
    B = n * 1.0 / (n * 1.0 + eta * q**2)
    np.testing.assert_allclose(sol.v_x, A * B * np.sin(q * sol.y), rtol=0, atol=1e-7 * A)
    np.testing.assert_allclose(sol.shear_rate, A * B * q * np.cos(q * sol.y), rtol=0, atol=1e-7 * A * q)
    np.testing.assert_allclose(sol.sigma_xy, eta * sol.shear_rate, rtol=1e-14)
    assert (sol.phi == phi_mean).all()


def regularised_law_functions(eps):
    """Eq. (1) below phi_J written out by hand, with |gdot| -> sqrt(gdot^2 + eps^2)."""
    def delta(g, P):  # phi_J - phi from sigma_yy = eta_c G = P
        G = np.sqrt(g * g + eps * eps)
        return ((NORMAL["etabar"] * G / P - G ** NORMAL["a"]) / NORMAL["c"]) ** (1 / NORMAL["b"])

    def sigma(g, P):
        G = np.sqrt(g * g + eps * eps)
        return SHEAR["etabar"] * g / (G ** SHEAR["a"] + SHEAR["c"] * delta(g, P) ** SHEAR["b"])

    return delta, sigma


def test_migration_matches_solve_bvp():
    """Shear-thinning Eq. (1) law below phi_J: FEM/Newton vs scipy's collocation solver."""
    A, L, phi_mean, mode = 1e-3, 20.0, 0.80, 1
    q = 2 * np.pi * mode / L
    eps = 0.3 * A * q
    delta, sigma = regularised_law_functions(eps)

    def fun(y, Y, p):
        v, g, _ = Y
        phi = PHI_J - delta(g, p[0])
        h = 1e-30  # complex-step derivative d sigma / d gdot at fixed sigma_yy
        sigma_g = sigma(g + 1j * h, p[0]).imag / h
        return np.vstack([g, N_PER_PHI * phi * (v - A * np.sin(q * y)) / sigma_g, phi])

    def bc(ya, yb, p):
        return np.array([ya[0] - yb[0], ya[1] - yb[1], ya[2], yb[2] - phi_mean * L])

    x = np.linspace(0, L, 201)
    n0 = N_PER_PHI * phi_mean
    eta0 = SHEAR["etabar"] / ((A * q) ** 0.5 + SHEAR["c"] * (PHI_J - phi_mean) ** 2)
    B = n0 / (n0 + eta0 * q * q)
    G0 = np.sqrt((A * B * q * np.cos(q * x)) ** 2 + eps**2)
    P0 = np.mean(NORMAL["etabar"] * G0 / (G0 ** 0.5 + NORMAL["c"] * (PHI_J - phi_mean) ** 2))
    guess = np.vstack([A * B * np.sin(q * x), A * B * q * np.cos(q * x), phi_mean * x])
    ref = solve_bvp(fun, bc, x, guess, p=[P0], tol=1e-9, max_nodes=100000)
    assert ref.status == 0

    sol = solve_local_balance(LocalLaw(phi_J=PHI_J, **SHEAR), LocalLaw(phi_J=PHI_J, **NORMAL),
                              amplitude=A, mode=mode, L=L, phi_mean=phi_mean, eps=eps)
    v, g, _ = ref.sol(sol.y)
    P = ref.p[0]
    np.testing.assert_allclose(sol.sigma_yy, P, rtol=1e-7)
    np.testing.assert_allclose(sol.v_x, v, rtol=0, atol=1e-7 * A)
    np.testing.assert_allclose(sol.shear_rate, g, rtol=0, atol=1e-6 * A * q)
    np.testing.assert_allclose(sol.phi, PHI_J - delta(g, P), rtol=0, atol=1e-7)
    np.testing.assert_allclose(sol.sigma_xy, sigma(g, P), rtol=0, atol=1e-6 * np.abs(sol.sigma_xy).max())
    assert sol.phi.max() < PHI_J and np.ptp(sol.phi) > 1e-3  # migration present, unjammed
    assert np.mean(sol.phi) == pytest.approx(phi_mean, abs=1e-8)


def yield_laws():
    return (LocalLaw(phi_J=PHI_J, yield_stress=lambda p: 0.5 * (p - PHI_J), **SHEAR),
            LocalLaw(phi_J=PHI_J, yield_stress=lambda p: 1.0 * (p - PHI_J), **NORMAL))


def test_jammed_regions_and_regularisation_effect():
    """Above phi_J (yield stress) the solution converges as eps -> 0 (measured here)."""
    A, L, phi_mean, mode = 1e-3, 20.0, 0.83, 1
    q = 2 * np.pi * mode / L
    sols = [solve_local_balance(*yield_laws(), amplitude=A, mode=mode, L=L, phi_mean=phi_mean,
                                eps=f * A * q) for f in (1e-2, 1e-3, 1e-4)]
    fine = sols[-1]
    assert fine.phi.max() > PHI_J  # jammed plugs where gdot changes sign
    # the normal-stress law at every node: phi(y) is the solution of
    # eta_c(phi, G) G = sigma_yy with the regularised G = sqrt(gdot^2 + eps^2)
    G = np.hypot(fine.shear_rate, fine.eps)
    np.testing.assert_allclose(yield_laws()[1].stress(fine.phi, G), fine.sigma_yy, rtol=1e-10)
    # the constraint holds for the quadrature integral; the nodal mean sees the
    # under-resolved plug edges (error O(h), 1.4e-3 at 200 elements, 4e-4 at 800)
    assert np.mean(fine.phi) == pytest.approx(phi_mean, abs=2e-3)
    # momentum balance integrates to zero over the period (sigma_xy periodic)
    force = N_PER_PHI * fine.phi * (fine.v_x - A * np.sin(q * fine.y))
    assert abs(force.mean()) < 1e-3 * np.abs(force).max()
    # |sigma_xy| stays below the yield stress inside the plugs (|gdot| ~ eps there)
    plug = np.abs(fine.shear_rate) < 10 * fine.eps
    assert plug.any()
    assert (np.abs(fine.sigma_xy[plug]) <= 0.5 * (fine.phi[plug] - PHI_J).clip(0) + 1.0 * (11 * fine.eps) ** 0.5).all()
    d1 = np.abs(sols[1].sigma_xy - sols[0].sigma_xy).max()
    d2 = np.abs(sols[2].sigma_xy - sols[1].sigma_xy).max()
    assert d2 < 0.5 * d1, (d1, d2)
    assert fine.eps_path[-1] == fine.eps and fine.eps_path[0] == pytest.approx(A * q)


def test_no_yield_stress_with_migration_reports_pinned_phi():
    with pytest.raises(RuntimeError, match="pinned"):
        solve_local_balance(LocalLaw(phi_J=PHI_J, **SHEAR), LocalLaw(phi_J=PHI_J, **NORMAL),
                            amplitude=1e-3, mode=1, L=20.0, phi_mean=0.83, eps=1e-9)


@pytest.mark.parametrize("kwargs, match", [
    (dict(amplitude=0.0), "amplitude=0.0"), (dict(mode=0), "mode=0"),
    (dict(phi_mean=1.2), "phi_mean=1.2"), (dict(eps=-1.0), "eps=-1.0"),
    (dict(phi_bounds=(0.85, 1.0)), "phi_bounds"), (dict(n_elements=2), "n_elements=2"),
    (dict(phi_bounds=(0.1,)), r"phi_bounds=\(0\.1,\) is not accepted: expected a pair"),
    (dict(phi_bounds=0.5), r"phi_bounds=0\.5 is not accepted: expected a pair"),
    (dict(phi_bounds=(0.1, 0.5, 0.9)), "expected a pair")])
def test_bad_parameters_refused(kwargs, match):
    args = {**dict(amplitude=1e-3, mode=1, L=20.0, phi_mean=0.8), **kwargs}
    with pytest.raises(ValueError, match=match):
        solve_local_balance(LocalLaw(phi_J=PHI_J, **SHEAR), LocalLaw(phi_J=PHI_J, **NORMAL), **args)
    with pytest.raises(ValueError, match="eta_s"):
        solve_local_balance(2.0, LocalLaw(phi_J=PHI_J, **NORMAL), amplitude=1e-3, mode=1, L=20.0,
                            phi_mean=0.8)


@pytest.mark.parametrize("bound,bad", [(1.0, np.inf), (0.0, np.nan)], ids=["upper_inf", "lower_nan"])
def test_non_finite_normal_stress_at_a_phi_bound_is_refused(bound, bad):
    """The pressure bisection needs a finite bracket: an eta_c that diverges at
    the upper phi bound, or is NaN at the lower one, must give an error, not a
    bisection that never ends or ends at once on a NaN."""
    law = LocalLaw(phi_J=PHI_J, **NORMAL)

    def eta_c(phi, G):
        return np.where(phi == bound, bad, law.viscosity(phi, G))

    with pytest.raises(ValueError, match=f"non-finite normal stress at phi = {bound}"):
        solve_local_balance(LocalLaw(phi_J=PHI_J, **SHEAR), eta_c, amplitude=1e-3, mode=1,
                            L=20.0, phi_mean=0.83, eps=1e-3)


def test_a_nan_shear_viscosity_is_named_as_such():
    """A NaN from eta_s is reported as eta_s's, not as a non-finite normal stress of eta_c."""
    law = LocalLaw(phi_J=PHI_J, **NORMAL)
    with pytest.raises(ValueError, match="eta_s gives a non-finite viscosity"):
        solve_local_balance(lambda phi, G: np.full_like(phi, np.nan), law, amplitude=1e-3,
                            mode=1, L=20.0, phi_mean=0.83, eps=1e-3)


def test_migration_on_a_fine_mesh_keeps_the_symmetries_of_the_flow():
    """u = A sin(q y) on a uniform mesh is odd about y = 0 and changes sign under
    y -> y + L/2, so phi(y) = phi(-y) = phi(y + L/2) node by node. With the
    global-monomial Hermite basis of scikit-fem (element matrices off by 1e-7 at
    y ~ L, 800 elements) the saturated sigma_xy = 2 sigma_yy of the flowing
    regions turned that error into node-to-node wiggles: phi spikes of 0.07 at
    1600 elements, symmetry broken by 0.02 already at 800."""
    A, L, n = 1e-3, 20.0, 800
    sol = solve_local_balance(*yield_laws(), amplitude=A, mode=1, L=L, phi_mean=0.83, n_elements=n)
    i = np.arange(n)
    np.testing.assert_allclose(sol.phi[(i + n // 2) % n], sol.phi, rtol=0, atol=1e-6)
    np.testing.assert_allclose(sol.phi[(-i) % n], sol.phi, rtol=0, atol=1e-6)
    assert sol.phi.max() > PHI_J > sol.phi.min()  # plugs and flowing regions both present


def test_only_the_solution_is_checked_against_the_laws_boxes():
    """The solver evaluates the laws far outside any box (phi = 0 at its
    bracket's end); what warns is the solution alone, once per law: nothing
    when the solution lies inside both boxes, one warning each when it does not."""
    import warnings
    args = dict(amplitude=1e-3, mode=1, L=20.0, phi_mean=0.83)

    def solve(phi_range):
        laws = [LocalLaw(phi_J=PHI_J, yield_stress=lambda p, k=k: k * (p - PHI_J), phi_range=phi_range,
                         rate_range=(1e-300, 1.0), **law) for k, law in ((0.5, SHEAR), (1.0, NORMAL))]
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            sol = solve_local_balance(*laws, **args)
        return sol, [str(w.message) for w in seen if "calibrated box" in str(w.message)]

    sol, seen = solve((0.5, 0.95))
    assert 0.5 < sol.phi.min() and sol.phi.max() < 0.95 and seen == []
    sol, seen = solve((0.5, 0.84))   # the plugs jam above 0.84
    assert sol.phi.max() > 0.84 and len(seen) == 2
    assert all(f"of {sol.phi.size} points" in s for s in seen)
