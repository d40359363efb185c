"""Fits of the non-local lengths (pykolm.fem.fit_nonlocal, compare_models)."""

import numpy as np
import pytest

from pykolm.fem import compare_models, fit_nonlocal

L = 20.0
Q = 2 * np.pi / L
Y = (np.arange(80) + 0.5) * L / 80  # bin centres
HARMONICS = [(1, 1.0), (3, 0.5), (5, 0.3)]  # source sum_m a_m cos(m q y)
XI, ZETA = 1.0, 0.8
NOISE = 0.01


def exact_profiles(xi, zeta):
    """Local stress and its exact non-local response, harmonic by harmonic (Fourier)."""
    c = 0.0 if zeta is None else xi**4 - zeta**4
    local = sum(a * np.cos(m * Q * Y) for m, a in HARMONICS)
    sigma = sum(a * np.cos(m * Q * Y) / (1 + (xi * m * Q) ** 2 + c * (m * Q) ** 4)
                for m, a in HARMONICS)
    return local, sigma


def test_noise_free_fit_recovers_lengths():
    local, sigma = exact_profiles(XI, ZETA)
    fit = fit_nonlocal(Y, sigma, local, L, order=4)
    assert fit.xi == pytest.approx(XI, rel=1e-4)
    assert fit.zeta == pytest.approx(ZETA, rel=1e-4)
    np.testing.assert_allclose(fit.sigma_fit, sigma, rtol=0, atol=1e-6 * np.abs(sigma).max())
    fit2 = fit_nonlocal(Y, *exact_profiles(1.3, None)[::-1], L, order=2)
    assert fit2.xi == pytest.approx(1.3, rel=1e-4) and fit2.zeta is None and fit2.zeta_err is None


@pytest.mark.parametrize("unit", [1e-9, 1e-6, 1e3])
def test_a_fit_does_not_depend_on_the_stress_unit(unit):
    """The same profiles in other units give the same lengths, unweighted too (the
    optimiser's absolute gradient test stopped fits of stresses ~1e-6 at their
    starting point, with small error bars)."""
    local, sigma = exact_profiles(XI, ZETA)
    ref = fit_nonlocal(Y, sigma, local, L, order=4)
    fit = fit_nonlocal(Y, unit * sigma, unit * local, L, order=4)
    assert fit.xi == pytest.approx(ref.xi, rel=1e-6)
    assert fit.zeta == pytest.approx(ref.zeta, rel=1e-6)
    assert fit.xi_err == pytest.approx(ref.xi_err, rel=1e-3, abs=1e-9)


@pytest.mark.parametrize("weighted", [True, False])
def test_error_bars_cover_true_values(weighted):
    """Over 40 noise draws the true (xi, zeta) lie within 2 reported sigma in >= 85% of fits."""
    local, clean = exact_profiles(XI, ZETA)
    rng = np.random.default_rng(12345 + weighted)
    xi, zeta, xi_err, zeta_err = [], [], [], []
    for _ in range(40):
        noisy = clean + NOISE * rng.standard_normal(Y.size)
        fit = fit_nonlocal(Y, noisy, local, L, order=4,
                           sigma_err=np.full(Y.size, NOISE) if weighted else None)
        assert not fit.at_bound
        xi.append(fit.xi), zeta.append(fit.zeta), xi_err.append(fit.xi_err), zeta_err.append(fit.zeta_err)
    xi, zeta, xi_err, zeta_err = map(np.array, (xi, zeta, xi_err, zeta_err))
    assert np.mean(np.abs(xi - XI) < 2 * xi_err) >= 0.85
    assert np.mean(np.abs(zeta - ZETA) < 2 * zeta_err) >= 0.85
    # the errors are honest, not inflated: they match the scatter of the estimates
    assert 0.67 < np.std(xi) / np.mean(xi_err) < 1.5
    assert 0.67 < np.std(zeta) / np.mean(zeta_err) < 1.5
    assert np.mean(xi_err) < 0.05 * XI


def test_model_comparison_picks_the_generating_model():
    rng = np.random.default_rng(7)
    err = np.full(Y.size, NOISE)
    local4, sigma4 = exact_profiles(XI, ZETA)
    cmp4 = compare_models(Y, sigma4 + NOISE * rng.standard_normal(Y.size), local4, L, sigma_err=err)
    assert cmp4.best == "4th" and cmp4.delta_aic["2nd"] > 10
    local2, sigma2 = exact_profiles(1.3, None)
    cmp2 = compare_models(Y, sigma2 + NOISE * rng.standard_normal(Y.size), local2, L, sigma_err=err)
    assert cmp2.best == "2nd" and cmp2.delta_aic["local"] > 10
    assert cmp2.fits["2nd"].xi == pytest.approx(1.3, abs=4 * cmp2.fits["2nd"].xi_err)
    cmp0 = compare_models(Y, local2 + NOISE * rng.standard_normal(Y.size), local2, L, sigma_err=err)
    assert cmp0.best == "local"
    assert sum(cmp0.akaike_weights.values()) == pytest.approx(1.0)
    f0 = cmp0.fits["local"]
    assert f0.xi is None and f0.n_params == 0 and f0.dof == Y.size
    assert f0.aic == pytest.approx(np.sum(((f0.sigma - local2) / NOISE) ** 2))
    assert "best" in cmp4.table()


def test_unweighted_aic_definition():
    local, sigma = exact_profiles(XI, ZETA)
    noisy = sigma + NOISE * np.random.default_rng(3).standard_normal(Y.size)
    fit = fit_nonlocal(Y, noisy, local, L, order=2)
    rss = np.sum((noisy - fit.sigma_fit) ** 2)
    assert fit.chi2 == pytest.approx(rss)
    assert fit.aic == pytest.approx(Y.size * np.log(rss / Y.size) + 2)
    assert fit.dof == Y.size - 1
    assert fit.aic_definition == "n ln(chi2 / n) + 2 k" == fit.summary()["aic_definition"]
    weighted = fit_nonlocal(Y, noisy, local, L, order=2, sigma_err=np.full(Y.size, NOISE))
    assert weighted.aic == pytest.approx(weighted.chi2 + 2)
    assert weighted.aic_definition == "chi2 + 2 k" == weighted.summary()["aic_definition"]


def test_rounded_grids_of_the_right_period_accepted():
    """Bins stored as float32 or as 6-digit text, or a box length stored as
    float32 (a GSD box), still close their period: only an L a fraction of a
    bin off is refused."""
    from pykolm.fem._checks import covering_grid

    L_box = float(np.sqrt(4096 * np.pi * (0.25 + 0.49) / 2 / 0.8))  # a packing's L, ~56
    for n in (100, 256, 400):
        y = (np.arange(n) + 0.5) * L_box / n
        for grid, length in ((y.astype(np.float32).astype(float), L_box),
                             (np.array([float(f"{v:.6g}") for v in y]), L_box),
                             (y, float(np.float32(L_box)))):
            assert covering_grid("y", grid, length).size == n
        with pytest.raises(ValueError, match="a period of"):
            covering_grid("y", y, L_box * (1 - 0.25 / n))


def test_bad_input_refused():
    local, sigma = exact_profiles(XI, ZETA)
    with pytest.raises(ValueError, match="xi0=0.0"):
        fit_nonlocal(Y, sigma, local, L, xi0=0.0)
    with pytest.raises(ValueError, match="xi0=-1.0"):
        fit_nonlocal(Y, sigma, local, L, xi0=-1.0)
    with pytest.raises(ValueError, match="zeta0=2.0"):
        fit_nonlocal(Y, sigma, local, L, xi0=1.0, zeta0=2.0)
    with pytest.raises(ValueError, match="same length"):
        fit_nonlocal(Y, sigma[:-1], local, L)
    with pytest.raises(ValueError, match="same length"):
        fit_nonlocal(Y, sigma, local, L, sigma_err=np.ones(5))
    bad = sigma.copy()
    bad[10] = np.nan
    with pytest.raises(ValueError, match=r"sigma\[10\]"):
        fit_nonlocal(Y, bad, local, L)
    with pytest.raises(ValueError, match="sigma_local"):
        fit_nonlocal(Y, sigma, bad, L)
    with pytest.raises(ValueError, match="does not cover"):
        fit_nonlocal(Y[:40], sigma[:40], local[:40], L)
    h = L / Y.size
    for wrong in (L + h, L - h / 4):  # a bin too long (it biased xi 1.20 -> 1.25), or short
        with pytest.raises(ValueError, match=f"does not cover .0, L. = .0, {wrong!r}"):
            fit_nonlocal(Y, sigma, local, wrong)
    with pytest.raises(ValueError, match="sigma_err"):
        fit_nonlocal(Y, sigma, local, L, sigma_err=np.zeros(Y.size))
    with pytest.raises(ValueError, match="order=3"):
        fit_nonlocal(Y, sigma, local, L, order=3)
    with pytest.raises(ValueError, match="orders"):
        compare_models(Y, sigma, local, L, orders=(1,))


@pytest.mark.parametrize("order", [2, 4])
def test_length_jacobian_equals_central_differences(order):
    """The fit's Jacobian d sigma / d(xi[, zeta]), from the solver's sensitivities to
    xi^2 and xi^4 - zeta^4, against central differences of the model profile (few
    elements: the differences divide the solver's round-off by h)."""
    from pykolm.fem.fitting import _Model, _length_jacobian
    zeta = ZETA if order == 4 else None
    local, _ = exact_profiles(XI, zeta)
    model = _Model(Y, local, L, 100)
    _, d_xi2, d_c = model.profile_and_sensitivities(XI, zeta)
    J = _length_jacobian(order, XI, zeta, d_xi2, d_c)
    h = 1e-4
    ref = [(model.profile(XI + h, zeta) - model.profile(XI - h, zeta)) / (2 * h)]
    if order == 4:
        ref.append((model.profile(XI, ZETA + h) - model.profile(XI, ZETA - h)) / (2 * h))
    ref = np.column_stack(ref)
    assert J.shape == ref.shape
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-6 * np.abs(ref).max())


@pytest.mark.parametrize("true_zeta, seed", [(0.0, 1), (1.0, 2)])
def test_zeta_range_is_the_profile_likelihood_interval(true_zeta, seed):
    """zeta^4 +- zeta4_err, taken back to zeta, against an independent
    profile-likelihood interval (chi^2 minimised over xi at each zeta, by
    scipy on solve_nonlocal, crossing min + 1): within 0.04 d0. The
    linearised zeta +- zeta_err misses its lower end by more than 0.1."""
    from scipy.optimize import brentq, minimize_scalar

    from pykolm.fem import solve_nonlocal
    L, nb = 40.0, 80
    y = (np.arange(nb) + 0.5) * L / nb
    c = np.cos(2 * np.pi * 2 * y / L)
    src = np.sign(c) * np.abs(c) ** 0.5
    err = np.full(nb, 0.01)
    data = solve_nonlocal(y, src, L, xi=1.5, zeta=true_zeta) + err * np.random.default_rng(seed).standard_normal(nb)
    fit = fit_nonlocal(y, data, src, L, order=4, sigma_err=err)

    def profile(zeta):
        chi2 = lambda xi: np.sum(((solve_nonlocal(y, src, L, xi=xi, zeta=zeta, n_elements=fit.n_elements)
                                   - data) / err) ** 2)
        return minimize_scalar(chi2, bounds=(max(zeta, 1e-3), 3.0), method="bounded",
                               options=dict(xatol=1e-7)).fun - fit.chi2 - 1.0

    low = brentq(profile, 0.0, fit.zeta) if profile(0.0) > 0 else 0.0
    high = brentq(profile, fit.zeta, fit.xi) if profile(fit.xi) > 0 else fit.xi
    assert fit.zeta_range[0] == pytest.approx(low, abs=0.04)
    assert fit.zeta_range[1] == pytest.approx(high, abs=0.04)
    assert fit.zeta_range[0] < fit.zeta < fit.zeta_range[1]
    if true_zeta == 0.0:
        assert fit.zeta - fit.zeta_err > low + 0.1


def test_n_elements_between_the_data_and_the_memory():
    """Fewer elements than data points bias the lengths; more than 2^20 would
    take GBs before failing: both refused by name."""
    from pykolm.fem.periodic import PeriodicLine
    L, nb = 40.0, 160
    y = (np.arange(nb) + 0.5) * L / nb
    with pytest.raises(ValueError, match=r"n_elements=16 is not accepted: .* \(>= 160\)"):
        fit_nonlocal(y, np.cos(y), np.cos(y), L, n_elements=16)
    with pytest.raises(ValueError, match=r"n_elements=100000000 is invalid: expected an integer in \[2, 1048576\]"):
        PeriodicLine(L, 10 ** 8)
