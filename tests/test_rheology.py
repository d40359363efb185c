"""Simple-shear measurements and the Eq. (1) fit of the local law."""
import numpy as np
import pytest

from pykolm.fem import LocalLaw
from pykolm.analysis.rheology import fit_local_law, run_shear

TRUE = LocalLaw(etabar=0.8, a=0.45, b=2.2, c=30.0, phi_J=0.842)


def synthetic(rel_noise=0.02, seed=0):
    P, G = np.meshgrid([0.78, 0.80, 0.82, 0.83], [1e-5, 1e-4, 1e-3, 1e-2])
    phi, rate = P.ravel(), G.ravel()
    sigma = TRUE.stress(phi, rate) * (1 + rel_noise * np.random.default_rng(seed).standard_normal(phi.size))
    return phi, rate, sigma, rel_noise * TRUE.stress(phi, rate)


def test_fit_local_law_against_scipy_curve_fit_and_the_truth():
    """Parameters and errors as scipy.optimize.curve_fit gives them for the same
    model in log sigma, and within 4 standard errors of the law that made the data."""
    from scipy.optimize import curve_fit
    phi, rate, sigma, err = synthetic()
    fit = fit_local_law(phi, rate, sigma, err)

    def model(x, log_etabar, a, log_c, b):
        return log_etabar + np.log(x[1]) - np.log(x[1] ** a + np.exp(log_c) * (0.842 - x[0]) ** b)
    p, cov = curve_fit(model, (phi, rate), np.log(sigma), p0=[0, 0.5, 0, 2], sigma=err / sigma,
                       absolute_sigma=True)
    e = np.sqrt(np.diag(cov))
    assert [fit.etabar, fit.a, fit.c, fit.b] == pytest.approx([np.exp(p[0]), p[1], np.exp(p[2]), p[3]], rel=1e-6)
    assert [fit.etabar_err, fit.a_err, fit.c_err, fit.b_err] == pytest.approx(
        [np.exp(p[0]) * e[0], e[1], np.exp(p[2]) * e[2], e[3]], rel=1e-4)
    for name in ("etabar", "a", "b", "c"):
        assert abs(getattr(fit, name) - getattr(TRUE, name)) < 4 * getattr(fit, name + "_err"), name
    assert fit.dof == 12 and isinstance(fit.law, LocalLaw)
    assert fit.law.stress(0.8, 1e-3) == pytest.approx(TRUE.stress(0.8, 1e-3), rel=0.05)


def test_run_shear_is_a_steady_positive_stress_that_balances_the_dissipation():
    """Cauchy sign (sigma_xy > 0 under positive shear), pressure-like sigma_yy >
    0, the power balance sigma_xy gdot L^2 = <sum F^2> + dU/dt (residual
    3e-5..3e-4 measured for three seeds; without the dU/dt term the residual
    is the energy drift, up to 4%), stresses growing with the rate, the window as run
    (samples up to its end), and the same numbers for the same seed."""
    slow = run_shear(1024, 0.8, 2e-3, window=(0.3, 2.3))
    fast = run_shear(1024, 0.8, 3e-2, window=(0.5, 2.0))
    for p in (slow, fast):
        assert p.sigma_xy > 5 * p.sigma_xy_err > 0 and p.sigma_yy > 5 * p.sigma_yy_err > 0
        assert p.power_residual < 2e-3 and abs(p.energy_drift) < 0.1
    assert fast.sigma_xy > slow.sigma_xy and fast.sigma_yy > slow.sigma_yy
    assert run_shear(1024, 0.8, 3e-2, window=(0.5, 2.0)) == fast
    assert fast.window == pytest.approx((167 * 3e-3, 667 * 3e-3)) and fast.n_samples == 200


def test_shear_and_fit_inputs_refused_by_name():
    with pytest.raises(ValueError, match=r"window=\[1.0, 0.5\] is invalid"):
        run_shear(64, 0.8, 1e-2, window=(1.0, 0.5))
    with pytest.raises(ValueError, match="samples=100000 is not accepted: the window has"):
        run_shear(64, 0.8, 1e-2, window=(0.0, 0.5), samples=100000)
    with pytest.raises(ValueError, match="samples=105 is not accepted: expected a multiple of n_blocks=10"):
        run_shear(64, 0.8, 1e-2, samples=105)
    with pytest.raises(ValueError, match=r"dt=0 is invalid: expected a finite number in \(0.0, inf\)"):
        run_shear(64, 0.8, 1e-2, dt=0)
    phi, rate, sigma, err = synthetic()
    bad = phi.copy()
    bad[3] = 0.85
    with pytest.raises(ValueError, match=r"phi\[3\]=0.85 is not accepted: expected below phi_J=0.842"):
        fit_local_law(bad, rate, sigma, err)
    with pytest.raises(ValueError, match="phi has 4 points: the four parameters need more"):
        fit_local_law(phi[:4], rate[:4], sigma[:4])
    one = rate == 1e-3   # a single rate: a is not determined
    with pytest.raises(ValueError, match=r"rate has one value \(0.001\): a cannot be determined"):
        fit_local_law(phi[one].repeat(2), rate[one].repeat(2), sigma[one].repeat(2))
