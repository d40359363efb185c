"""pykolm.fem.LocalLaw: both branches of Eq. (1) with the parametric yield
stress, continuity at phi_J, the calibrated box's warning, to_dict/from_dict."""
import warnings

import numpy as np
import pytest

from pykolm.fem import LocalLaw

PHI_J = 0.842
LAW = LocalLaw(etabar=0.8, a=0.45, b=2.2, c=30.0, phi_J=PHI_J, sigma0=0.9, beta=1.1)


def test_both_branches_against_eq1_written_out():
    g = np.array([1e-4, -1e-3, 1e-2])
    below, above = 0.80, 0.86
    assert LAW.stress(below, g) == pytest.approx(np.sign(g) * 0.8 * np.abs(g) / (np.abs(g) ** 0.45 + 30.0 * 0.042 ** 2.2))
    assert LAW.stress(above, g) == pytest.approx(np.sign(g) * (0.9 * 0.018 ** 1.1 + 0.8 * np.abs(g) ** 0.55))
    assert LAW.viscosity(above, 1e-3) == pytest.approx((0.9 * 0.018 ** 1.1) / 1e-3 + 0.8 * 1e-3 ** -0.45)
    assert LAW.stress(above, 0.0) == 0.0 and LAW.viscosity(above, 0.0) == np.inf


def test_continuous_at_phi_J_and_the_same_as_a_callable_yield_stress():
    g = np.geomspace(1e-5, 1e-2, 4)
    at = 0.8 * g ** 0.55
    for eps in (1e-9, 1e-12):
        assert LAW.stress(PHI_J - eps, g) == pytest.approx(at, rel=1e-6)
        assert LAW.stress(PHI_J + eps, g) == pytest.approx(at, rel=1e-6)
    callable_form = LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J, yield_stress=lambda p: 0.9 * (p - PHI_J) ** 1.1)
    phi = np.linspace(0.78, 0.9, 7)
    assert LAW.stress(phi, 1e-3) == pytest.approx(callable_form.stress(phi, 1e-3), rel=1e-12)


def test_outside_the_box_warns_once_per_call_with_how_far():
    """The issue's case: phi = 0.74-0.77 at the high-shear nodes, box 0.80-0.84."""
    law = LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J, phi_range=(0.80, 0.84), rate_range=(1e-4, 1e-2))
    phi = np.array([0.74, 0.77, 0.80, 0.83])
    with pytest.warns(RuntimeWarning) as record:
        law.stress(phi, np.array([1e-3, 1e-3, 0.0, 2e-2]))
    assert len(record) == 1
    text = str(record[0].message)
    assert "phi = 0.74-0.77 at 2 of 4 points (up to 0.06 below the box 0.8-0.84)" in text
    assert "rate = 0.02-0.02 at 1 of 4 points (up to 2x above the box 0.0001-0.01)" in text
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # inside, and gdot = 0: no warning
        law.stress(np.array([0.80, 0.84]), np.array([0.0, 1e-3]))
        law.viscosity(0.82, 1e-4)


def test_to_dict_from_dict_round_trip_and_refusals():
    boxed = LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J, sigma0=0.9, beta=1.1, phi_range=(0.78, 0.86),
                     rate_range=[1e-4, 1e-2])
    d = boxed.to_dict()
    assert d == {"etabar": 0.8, "a": 0.45, "b": 2.2, "c": 30.0, "phi_J": PHI_J, "sigma0": 0.9, "beta": 1.1,
                 "box": {"phi": [0.78, 0.86], "rate": [1e-4, 1e-2]}}
    assert LocalLaw.from_dict(d) == boxed and LocalLaw.from_dict(LAW.to_dict()) == LAW
    plain = LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J)
    assert LocalLaw.from_dict(plain.to_dict()) == plain and plain.to_dict()["sigma0"] is None
    with pytest.raises(ValueError, match="cannot be written as numbers"):
        LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J, yield_stress=lambda p: p).to_dict()
    with pytest.raises(ValueError, match=r"unknown keys \['eta'\], missing keys \['etabar'\]"):
        LocalLaw.from_dict({**{k: v for k, v in d.items() if k != "etabar"}, "eta": 1.0})
    with pytest.raises(ValueError, match="needs both, or neither"):
        LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J, sigma0=0.9)
    with pytest.raises(ValueError, match="not accepted together"):
        LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J, sigma0=0.9, beta=1.0, yield_stress=lambda p: p)
    with pytest.raises(ValueError, match=r"beta=0"):
        LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J, sigma0=0.9, beta=0)
    with pytest.raises(ValueError, match=r"phi_range=\(0.9, 0.8\) is not accepted"):
        LocalLaw(0.8, 0.45, 2.2, 30.0, PHI_J, phi_range=(0.9, 0.8))


def test_stress_is_odd_for_either_component_and_the_normal_stress_is_its_absolute_value():
    """stress() is eta(phi, |gdot|) gdot whichever component the law is of; the
    normal stress eta_c |gdot| (even) is its absolute value, as the docstring
    says and the analysis's local normal stress takes it."""
    import pykolm

    phi = np.array([0.80, 0.80, 0.86, 0.86])
    g = np.array([2e-3, -2e-3, 2e-3, -2e-3])
    s = LAW.stress(phi, g)
    assert s[1] == -s[0] and s[3] == -s[2] and s[0] > 0 and s[2] > 0
    normal = LAW.viscosity(phi, np.abs(g)) * np.abs(g)
    np.testing.assert_allclose(np.abs(s), normal, rtol=1e-14)
    profiles = {"phi": phi, "shear_rate": g}
    np.testing.assert_allclose(pykolm.local_stress(profiles, LAW, "yy"), normal, rtol=1e-14)
    np.testing.assert_allclose(pykolm.local_stress(profiles, LAW, "xy"), s, rtol=1e-14)
    assert "odd in gdot for either" in LocalLaw.stress.__doc__
    assert "abs(normal_law.stress(phi, gdot))" in LocalLaw.stress.__doc__
