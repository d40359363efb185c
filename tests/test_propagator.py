"""The propagator alpha(q_n) from block profiles, and the Eq. (6) fit."""
import re

import numpy as np
import pytest

import pykolm
from pykolm.runs import profiles
from pykolm.fem import LocalLaw
from pykolm.analysis.propagator import fit_propagator, propagator_from_blocks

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
    assert pykolm.measure_propagator(tmp_path / "result.h5", LAW) == point   # read by path
    assert pykolm.measure_propagator(str(tmp_path / "result.h5"), LAW) == point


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
    with pytest.raises(ValueError, match="alpha contains non-finite values"):
        fit_propagator([0.1, 0.2, 0.3], [1.0, np.nan, 0.8])
    with pytest.raises(ValueError, match=r"q\[2\]=1e\+200 is not accepted: expected a wave number"):
        fit_propagator([0.1, 0.2, 1e200], [1.0, 0.9, 0.8])
    with pytest.raises(TypeError, match="linear_term='no' is invalid: expected True or False"):
        fit_propagator([0.1, 0.2, 0.3], [1.0, 0.9, 0.8], linear_term="no")
    blocks = {"sigma_xy": np.ones((3, 8)), "phi": np.full((3, 8), 0.8), "shear_rate": np.ones((3, 8))}
    with pytest.raises(ValueError, match=r"mode=4 is not resolved by 8 bins: the q_n coefficient "
                                         r"needs mode < n_bins / 2"):
        propagator_from_blocks(blocks, 10.0, 4, LAW)
    with pytest.raises(TypeError, match=r"blocks\['phi'\]=\[\['a', .*\]\] is invalid: expected a numeric"):
        propagator_from_blocks({**blocks, "phi": [["a"] * 8] * 3}, 10.0, 1, LAW)


class NonFiniteAt:
    """LAW, except at the bins where phi > 0.805: there it gives `value`."""

    def __init__(self, value):
        self.value = value

    def stress(self, phi, gdot):
        return np.where(np.asarray(phi) > 0.805, self.value, LAW.stress(phi, gdot))


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_a_law_giving_non_finite_stress_is_refused_by_bin(value):
    """A law that gives NaN or inf at finite phi and shear rate is named with
    the bins and the phi and shear rate there; alpha is never silently NaN."""
    blocks, L = synthetic_blocks(0.8, np.random.default_rng(1), noise=0.0)
    blocks["phi"] = np.tile(0.8 + 0.01 * np.cos(2 * 2 * np.pi / L * profiles.bin_centres(L, 40)), (10, 1))
    bad = np.flatnonzero(blocks["phi"][0] > 0.805)
    with pytest.raises(ValueError, match=rf"law.stress gave {value} at {bad.size} of 40 bins") as info:
        propagator_from_blocks(blocks, L, 1, NonFiniteAt(value))
    message = str(info.value)
    assert f"bin {bad[0]} (phi={blocks['phi'][0, bad[0]]:.6g}, shear_rate=" in message
    assert "expected a finite stress" in message
    with pytest.raises(ValueError, match=rf"at {bad.size} of 40 bins"):
        pykolm.local_stress({"phi": blocks["phi"][0], "shear_rate": blocks["shear_rate"][0]},
                            NonFiniteAt(value))


def test_a_law_giving_a_stress_of_another_shape_is_refused():
    class Scalar:
        def stress(self, phi, gdot):
            return 1.0

    class Ragged:
        def stress(self, phi, gdot):
            return np.ones(np.shape(phi)[-1] - 1)

    blocks, L = synthetic_blocks(0.8, np.random.default_rng(1))
    for law, shape in ((Scalar(), r"\(\)"), (Ragged(), r"\(39,\)")):
        with pytest.raises(ValueError, match=rf"law.stress gave a stress of shape {shape}: "
                                             r"expected one value per bin, shape \(40,\)"):
            propagator_from_blocks(blocks, L, 1, law)


def test_a_bin_without_disks_gives_nan_not_an_error():
    """A bin that held no disk in some block has no shear rate: its local
    stress is NaN by the input, not by the law, and alpha is NaN."""
    blocks, L = synthetic_blocks(0.8, np.random.default_rng(1))
    blocks["shear_rate"][3, 7] = np.nan
    point = propagator_from_blocks(blocks, L, 1, LAW)
    assert np.isnan(point.alpha)


def test_a_local_stress_without_the_imposed_mode_is_refused():
    """sigma_hat_L(q_n) = 0 (a law that gives no stress) leaves alpha undefined."""
    class Zero:
        def stress(self, phi, gdot):
            return np.zeros(np.shape(phi))

    blocks, L = synthetic_blocks(0.8, np.random.default_rng(1))
    with pytest.raises(ValueError, match=r"the local stress has no Fourier component at q_n "
                                         r"\(mode 1\): alpha is undefined"):
        propagator_from_blocks(blocks, L, 1, Zero())


def test_measure_propagator_accepts_a_result_file_and_refuses_other_types(tmp_path):
    with pytest.raises(FileNotFoundError, match="result file 'x' does not exist"):
        pykolm.measure_propagator("x", LAW)   # a str is the path of a result file
    for wrong in (3, {"blocks": {}}, None):
        with pytest.raises(TypeError, match=re.escape(f"result={wrong!r} is invalid: expected a "
                                                      "KolmogorovResult or the path of a result.h5")):
            pykolm.measure_propagator(wrong, LAW)
    (tmp_path / "foreign.h5").write_bytes(b"not hdf5")
    with pytest.raises(ValueError, match="foreign.h5"):
        pykolm.measure_propagator(tmp_path / "foreign.h5", LAW)
