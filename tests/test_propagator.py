"""The propagator alpha(q_n) from block profiles, and the Eq. (6) fit."""
import numpy as np
import pytest

import pykolm
from pykolm import profiles
from pykolm.fem import LocalLaw
from pykolm.propagator import fit_propagator, propagator_from_blocks

LAW = LocalLaw(etabar=2.0, a=0.3, b=2.0, c=10.0, phi_J=0.842)   # shear thinning: sigma_L is non-linear


def synthetic_blocks(alpha, rng, n_blocks=10, L=40.0, n_bins=40, noise=0.02):
    """Blocks whose sigma_xy is alpha times the local stress of the noise-free
    profiles, each quantity with independent noise (relative to its scale)."""
    y = profiles.bin_centres(L, n_bins)
    q = 2 * np.pi / L
    phi, gdot = 0.8 + 0.01 * np.cos(2 * q * y), 1e-3 * np.cos(q * y)
    sigma = alpha * LAW.stress(phi, gdot)
    scale = np.abs(sigma).max()
    return dict(phi=phi + 1e-4 * rng.standard_normal((n_blocks, n_bins)),
                shear_rate=gdot + noise * 1e-3 * rng.standard_normal((n_blocks, n_bins)),
                sigma_xy=sigma + noise * scale * rng.standard_normal((n_blocks, n_bins))), L


def test_alpha_and_its_jackknife_error_against_repeated_runs():
    """alpha recovers the true ratio; the jackknife error is the spread of
    alpha over independent realisations (to the precision of 200 of them)."""
    rng = np.random.default_rng(7)
    points = [propagator_from_blocks(*synthetic_blocks(0.8, rng), 1, LAW) for _ in range(200)]
    alphas = np.array([p.alpha for p in points])
    errs = np.array([p.alpha_err for p in points])
    assert abs(alphas.mean() - 0.8) < 4 * alphas.std() / np.sqrt(len(alphas))
    assert np.median(errs) == pytest.approx(alphas.std(ddof=1), rel=0.25)
    assert np.all(np.abs([p.phase for p in points]) < 0.05)
    assert points[0].q == pytest.approx(2 * np.pi / 40.0) and points[0].mode == 1


def test_fit_propagator_against_numpy_polyfit():
    """Eq. (6) is a quadratic in |q|: alpha0, psi, -xi^2 and their errors are
    numpy.polyfit's (weighted: unscaled covariance; unweighted: scaled)."""
    rng = np.random.default_rng(3)
    q = np.linspace(0.05, 1.2, 9)
    err = np.full(q.size, 0.01)
    alpha = 1.0 + 0.4 * q - (1.5 * q) ** 2 + err * rng.standard_normal(q.size)
    fit = fit_propagator(-q, alpha, err)                  # |q|: the sign of q does not matter
    c, cov = np.polyfit(q, alpha, 2, w=1 / err, cov="unscaled")
    assert [fit.xi2, fit.psi, fit.alpha0] == pytest.approx([-c[0], c[1], c[2]], rel=1e-10)
    assert [fit.xi2_err, fit.psi_err, fit.alpha0_err] == pytest.approx(np.sqrt(np.diag(cov)), rel=1e-10)
    assert fit.xi == pytest.approx(np.sqrt(-c[0])) and fit.dof == 6
    assert fit.xi_err == pytest.approx(fit.xi2_err / (2 * fit.xi))
    free = fit_propagator(q, alpha, linear_term=False)
    c, cov = np.polyfit(q ** 2, alpha, 1, cov=True)
    assert [free.xi2, free.alpha0] == pytest.approx([-c[0], c[1]], rel=1e-10)
    assert [free.xi2_err, free.alpha0_err] == pytest.approx(np.sqrt(np.diag(cov)), rel=1e-8)
    assert free.psi == 0.0 and free.psi_err is None


def test_measure_propagator_of_a_run_is_that_of_its_profiles(tmp_path):
    """From a run's result: the ratio of the q_n coefficients of its mean
    sigma_xy and of the law at its mean phi and shear rate."""
    cfg = dict(N=256, phi=0.80, amplitude=0.02, mode=1, window=[1.0, 3.0], n_blocks=4, threads=1)
    pykolm.run_kolmogorov(cfg, output=tmp_path, progress=False)
    result = pykolm.load_result(tmp_path / "result.h5")
    point = pykolm.measure_propagator(result, LAW)
    L = result.metadata["L"]
    c_s = profiles.fourier_coefficients(result.profiles["sigma_xy"], L, 1)[0]
    c_l = profiles.fourier_coefficients(pykolm.local_stress(result.profiles, LAW), L, 1)[0]
    assert point.alpha == pytest.approx((c_s / c_l).real, rel=1e-10)
    assert point.phase == pytest.approx(np.angle(c_s / c_l), abs=1e-10)
    assert 0 < point.alpha_err < np.inf


def test_propagator_inputs_refused_by_name():
    with pytest.raises(TypeError, match="law=1 is invalid: expected an object with stress"):
        pykolm.local_stress({"phi": [0.8], "shear_rate": [1e-3]}, 1)
    result = pykolm.KolmogorovResult(*[None] * 10)
    with pytest.raises(ValueError, match="holds no per-block profiles"):
        pykolm.measure_propagator(result, LAW)
    with pytest.raises(TypeError, match="profiles=KolmogorovResult is invalid: expected a dict"):
        pykolm.local_stress(result, LAW)
    with pytest.raises(ValueError, match="blocks lack shear_rate: expected per-block profiles"):
        propagator_from_blocks({"sigma_xy": np.ones((2, 4)), "phi": np.ones((2, 4))}, 10.0, 1, LAW)
    interpolation = fit_propagator([0.1, 0.2, 0.3], [1.0, 1.05, 0.9])   # 3 points, 3 parameters
    assert interpolation.dof == 0 and np.isnan([interpolation.alpha0_err, interpolation.xi2_err]).all()
    with pytest.raises(ValueError, match=r"q has 2 distinct \|q\|: the fit needs at least 3"):
        fit_propagator([0.1, -0.1, 0.2], [1.0, 1.0, 0.9])
    with pytest.raises(ValueError, match="q has 2 points: the fit needs at least 3"):
        fit_propagator([0.1, 0.2], [1.0, 0.9])
    with pytest.raises(ValueError, match=r"alpha_err\[1\]=0.0 is not accepted"):
        fit_propagator([0.1, 0.2, 0.3], [1.0, 0.9, 0.8], [0.1, 0.0, 0.1])
