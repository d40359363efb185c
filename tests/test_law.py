"""The calibration of Eq. (1) (pykolm.analysis.law): a synthetic law with both
branches and a known phi_J is recovered within its errors, the profile
likelihood's phi_J intervals cover the truth as often as their levels say,
law.json round-trips and damaged files are refused by name, the catalogue's
points are picked with their reasons, and the figures hold what they show."""
import json
import warnings

import numpy as np
import pandas as pd
import pytest

from pykolm.analysis import law_figures
from pykolm.analysis.law import (NAMES, calibrate, calibrate_points, fit_stress, load_law, shear_points,
                                 write_law)
from pykolm.analysis.rheology import fit_local_law
from pykolm.fem import LocalLaw

PHI_J = 0.842
TRUE = {"sigma_xy": LocalLaw(etabar=0.8, a=0.45, b=2.2, c=30.0, phi_J=PHI_J, sigma0=0.9, beta=1.1),
        "sigma_yy": LocalLaw(etabar=1.2, a=0.5, b=2.0, c=20.0, phi_J=PHI_J, sigma0=2.0, beta=1.0)}
P, G = np.meshgrid([0.78, 0.80, 0.82, 0.83, 0.85, 0.86, 0.87], [1e-5, 1e-4, 1e-3, 1e-2])
PHI, RATE = P.ravel(), G.ravel()
REL = 0.02


def synthetic(seed):
    rng = np.random.default_rng(seed)
    out = {}
    for name, law in TRUE.items():
        s = law.stress(PHI, RATE) * (1 + REL * rng.standard_normal(PHI.size))
        out[name], out[name + "_err"] = s, REL * s
    return out


def fit(seed, **options):
    d = synthetic(seed)
    return calibrate(PHI, RATE, d["sigma_xy"], d["sigma_xy_err"], d["sigma_yy"], d["sigma_yy_err"], **options)


def test_every_parameter_recovered_within_its_errors():
    law = fit(0, phi_J_range=(0.80, 0.86))
    assert abs(law.phi_J - PHI_J) < 3 * law.phi_J_error
    assert law.phi_J_interval[0] < law.phi_J < law.phi_J_interval[1]
    assert law.phi_J_interval_2sigma[0] < law.phi_J_interval[0] and law.phi_J_interval[1] < law.phi_J_interval_2sigma[1]
    # the Delta chi2 = 1 interval's half width and the Jacobian's error agree on this grid
    assert np.diff(law.phi_J_interval)[0] / 2 == pytest.approx(law.phi_J_error, rel=0.3)
    for name, truth in TRUE.items():
        f = law.fits[name]
        for p in NAMES:
            assert abs(f.parameters[p] - getattr(truth, p)) < 4 * f.errors[p], (name, p)
        assert f.covariance_order == [*NAMES, "phi_J"] and f.dof == PHI.size - 7 and not f.rejected
        assert np.sqrt(np.diag(f.covariance)) == pytest.approx([f.errors[p] for p in NAMES] + [law.phi_J_error],
                                                               rel=1e-6)
        assert 1e-3 < f.p_value < 1
    assert law.joint["dof"] == 2 * PHI.size - 13
    assert law.box == {"phi": [0.78, 0.87], "rate": [1e-5, 1e-2]}
    assert law.stress(0.86, 1e-3) == pytest.approx(TRUE["sigma_xy"].stress(0.86, 1e-3), rel=0.03)


def test_the_profile_intervals_cover_the_truth_as_often_as_their_levels():
    """50 noisy realisations: Delta chi2 = 4 (95%) covers phi_J in >= 90% of them,
    Delta chi2 = 1 (68%) in a number a binomial(50, 0.68) gives with 99.9% probability."""
    one = two = 0
    for seed in range(100, 150):
        law = fit(seed, phi_J_range=(0.835, 0.85), grid=9)
        one += law.phi_J_interval[0] <= PHI_J <= law.phi_J_interval[1]
        two += law.phi_J_interval_2sigma[0] <= PHI_J <= law.phi_J_interval_2sigma[1]
    assert two >= 45 and 23 <= one <= 44, (one, two)


def test_fixed_phi_J_and_the_below_jamming_case_is_fit_local_law():
    d = synthetic(1)
    law = calibrate(PHI, RATE, d["sigma_xy"], d["sigma_xy_err"], d["sigma_yy"], d["sigma_yy_err"], phi_J=PHI_J)
    assert law.phi_J == PHI_J and law.phi_J_fixed and law.phi_J_interval == (PHI_J, PHI_J)
    assert law.phi_J_error is None and law.fits["sigma_xy"].dof == PHI.size - 6
    assert law.fits["sigma_xy"].covariance_order == list(NAMES)
    below = PHI < PHI_J
    old = fit_local_law(PHI[below], RATE[below], d["sigma_xy"][below], d["sigma_xy_err"][below], phi_J=PHI_J)
    new = fit_stress(PHI[below], RATE[below], d["sigma_xy"][below], d["sigma_xy_err"][below], phi_J=PHI_J)
    assert new.parameters["sigma0"] is None and new.parameters["beta"] is None
    assert [old.etabar, old.a, old.b, old.c] == [new.parameters[k] for k in ("etabar", "a", "b", "c")]
    assert old.law == new.law(PHI_J) and not old.law.has_yield_stress


def test_law_json_round_trip_and_refusals(tmp_path):
    law = fit(2, phi_J_range=(0.83, 0.855), grid=11)
    path = write_law(tmp_path / "law.json", law)
    d = json.loads(path.read_text())
    assert d["format"] == "pykolm-law" and d["format_version"] == 1
    assert {"phi_J", "phi_J_interval", "sigma_xy", "sigma_yy", "box", "points", "source"} <= set(d)
    assert set(d["sigma_xy"]) == {"parameters", "errors", "covariance", "covariance_order", "chi2", "dof",
                                  "p_value", "rejected", "n_points"}
    back = load_law(path)
    assert back.to_dict() == json.loads(json.dumps(law.to_dict()))
    assert back.sigma_yy == law.sigma_yy and back.sigma_xy.phi_range == (0.78, 0.87)
    phi = np.array([0.8, 0.86])
    assert back.stress(phi, -1e-3) == pytest.approx(-TRUE["sigma_xy"].stress(phi, 1e-3), rel=0.05)
    for text, match in (("{", "not JSON"), ('{"format": "other"}', "format 'other', expected 'pykolm-law'"),
                        (json.dumps({**d, "format_version": 9}), "format_version 9"),
                        (json.dumps({k: v for k, v in d.items() if k != "box"}), "missing entry 'box'"),
                        (json.dumps({**d, "phi_J": 0.9}), "outside its interval")):
        bad = tmp_path / "bad.json"
        bad.write_text(text)
        with pytest.raises(ValueError, match=f"'{bad}' is not a .*pykolm law file.*{match}"):
            load_law(bad)
    d["sigma_xy"]["parameters"]["b"] = -1.0
    bad.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="b=-1.0"):
        load_law(bad)
    with pytest.raises(FileNotFoundError, match="no such law file"):
        load_law(tmp_path / "none.json")


def test_a_rejected_fit_is_marked_and_warns_on_load(tmp_path):
    d = synthetic(3)
    d["sigma_yy"] = d["sigma_yy"] * (1 + 0.3 * np.sin(7 * PHI / 0.01))   # structure the law cannot follow
    law = calibrate(PHI, RATE, d["sigma_xy"], d["sigma_xy_err"], d["sigma_yy"], d["sigma_yy_err"], phi_J=PHI_J)
    assert law.rejected == ["sigma_yy"] and law.fits["sigma_yy"].p_value < 1e-3
    with pytest.warns(RuntimeWarning, match="the data reject the fit of sigma_yy"):
        load_law(write_law(tmp_path / "law.json", law))


def test_shear_points_of_a_catalogue_with_reasons():
    rows = [dict(key="a", kind="shear", status="done", phi=0.8, rate=1e-3, steady=True, steady_sigma_xy=1e-3,
                 steady_sigma_xy_err=1e-5, steady_sigma_yy=2e-3, steady_sigma_yy_err=2e-5),
            dict(key="b", kind="shear", status="done", phi=0.82, rate=1e-3, steady=False,
                 steady_details="sigma_xy: drifts", steady_sigma_xy=1e-3, steady_sigma_xy_err=1e-5,
                 steady_sigma_yy=2e-3, steady_sigma_yy_err=2e-5),
            dict(key="c", kind="shear", status="failed", phi=0.84, rate=1e-2, error="blew up"),
            dict(key="d", kind="shear", status="done", phi=0.86, rate=1e-2, steady=True, steady_sigma_xy=-1e-3,
                 steady_sigma_xy_err=1e-5, steady_sigma_yy=2e-3, steady_sigma_yy_err=2e-5),
            dict(key="e", kind="kolmogorov", status="done", phi=0.8)]
    used, left = shear_points(pd.DataFrame(rows))
    assert list(used["key"]) == ["a"] and used["sigma_yy_err"].tolist() == [2e-5]
    assert [(p["key"], p["phi"], p["rate"]) for p in left] == [("b", 0.82, 1e-3), ("c", 0.84, 1e-2),
                                                                ("d", 0.86, 1e-2)]
    assert [p["reason"] for p in left] == ["not steady: sigma_xy: drifts", "status failed: blew up",
                                           "sigma_xy = -0.001: the log fit needs a positive stress"]
    with pytest.raises(ValueError, match=r"no shear run is usable: .* \(3 left out\)"):
        calibrate_points(shear_points(pd.DataFrame(rows[1:]))[0], left)


def test_figures_hold_their_curves_and_labels(tmp_path):
    from matplotlib.image import imread
    law = calibrate_points({"key": np.array([str(i) for i in range(PHI.size)], dtype=object), "phi": PHI,
                            "rate": RATE, **{k: v for k, v in synthetic(4).items()}},
                           phi_J_range=(0.83, 0.855), grid=11)
    written = law_figures.write_law_figures(law, tmp_path)
    assert sorted(p.name for p in written) == sorted(f"{s}.{e}" for s in law_figures.STEMS for e in ("png", "pdf"))
    for p in written:
        assert p.stat().st_size > 1000
        if p.suffix == ".png":
            assert imread(p).ndim == 3
        else:
            assert p.read_bytes().startswith(b"%PDF")
    n_phi = len(set(PHI))
    flow = law_figures.plot_flow_curves(law, [tmp_path / "f.png"])
    for ax in flow.axes:
        assert "gamma" in ax.get_xlabel() and "t_0" in ax.get_xlabel() and "k\\,t_0" in ax.get_ylabel()
        assert len(ax.lines) == n_phi + n_phi and len(ax.containers) == n_phi   # law lines + errorbar lines
        assert len(ax.get_legend().get_texts()) == n_phi
    collapse = law_figures.plot_collapse(law, [tmp_path / "c.png"])
    for ax, name in zip(collapse.axes, ("sigma_xy", "sigma_yy")):
        assert len(ax.containers) == n_phi and ax.get_xlabel() and ax.get_ylabel()
        x, y, above = law_figures.collapse_coordinates(law, name, PHI, RATE, TRUE[name].stress(PHI, RATE))
        # the truth collapses onto the master curves (to the fit's accuracy)
        assert np.where(above, y / (1 + 1 / x), y / (x / (1 + x))) == pytest.approx(1.0, rel=0.1)
    residuals = law_figures.plot_residuals(law, [tmp_path / "r.png"])
    for ax in residuals.axes:
        assert len(ax.containers) == n_phi and "chi^2" in ax.get_title() and "- 1" in ax.get_ylabel()
    profile = law_figures.plot_profile(law, [tmp_path / "p.png"])
    assert profile.axes[0].get_xlabel() == r"$\phi_J$ (1)" and len(profile.axes[0].get_legend().get_texts()) == 4
