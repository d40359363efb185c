"""The example scripts run as shipped and give what their docstrings promise."""
import runpy
from pathlib import Path

import numpy as np

import pykolm

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
PNG = b"\x89PNG\r\n\x1a\n"


def test_fit_nonlocal_example_recovers_its_lengths(tmp_path, capsys):
    """Synthetic data made with xi = 1.2, zeta = 1.0: the fourth-order model
    wins and its fitted lengths are within 4 standard errors of those."""
    cmp = runpy.run_path(str(EXAMPLES / "fit_nonlocal.py"))["main"](["--out", str(tmp_path)])
    assert cmp.best == "4th"
    fit = cmp.fits["4th"]
    assert abs(fit.xi - 1.2) < 4 * fit.xi_err
    assert abs(fit.zeta - 1.0) < 4 * fit.zeta_err
    assert (tmp_path / "fit_nonlocal.png").read_bytes().startswith(PNG)
    assert "<- best" in capsys.readouterr().out


def test_kolmogorov_profiles_example_writes_a_consistent_run(tmp_path, monkeypatch, capsys):
    """The example's run (its own parameters, output relative to the working
    directory): the slab momentum balance holds by the method of planes, the
    result file reloads to the same profiles, and both figures exist."""
    monkeypatch.chdir(tmp_path)
    result = runpy.run_path(str(EXAMPLES / "kolmogorov_profiles.py"))["main"]()
    out = tmp_path / "kolmogorov-profiles-example"
    assert result.momentum_residual_mop < 1e-10
    loaded = pykolm.load_result(out / "result.h5")
    assert np.array_equal(loaded.profiles["sigma_xy"], result.profiles["sigma_xy"])
    for name in ("snapshot.png", "profiles.png"):
        assert (out / name).read_bytes().startswith(PNG)
    assert "momentum balance residual" in capsys.readouterr().out


def test_local_law_and_propagator_example_runs_the_chain(tmp_path, capsys):
    """Shear -> Eq. (1) -> three Kolmogorov runs -> alpha(q_n) -> Eq. (6): a
    local law that fits its shear data, alpha near 1 and in phase, and
    alpha0 = 1 within its error (the paper: 1 +- 0.1)."""
    fit, alphas, eq6 = runpy.run_path(str(EXAMPLES / "local_law_and_propagator.py"))["main"](
        ["--out", str(tmp_path)])
    assert fit.chi2 / fit.dof < 5
    for a in alphas:
        assert 0.5 < a.alpha < 1.5 and abs(a.phase) < 0.2 and 0 < a.alpha_err < 0.2
    assert abs(eq6.alpha0 - 1.0) < 3 * eq6.alpha0_err
    assert (tmp_path / "n2" / "result.h5").is_file()
    assert "Eq. (6): alpha0 = " in capsys.readouterr().out
