"""Profile reduction: derivatives, Fourier coefficients, block statistics."""
import numpy as np
import pytest

import pykolm
from pykolm.runs import profiles


def test_spectral_and_central_derivatives_of_a_sine():
    L, n = 30.0, 64
    y = profiles.bin_centres(L, n)
    q = 2 * np.pi * 3 / L
    f = np.sin(q * y)
    assert np.allclose(profiles.derivative(f, L), q * np.cos(q * y), atol=1e-12)
    central = profiles.derivative(f, L, "central")
    assert np.allclose(central, q * np.cos(q * y) * np.sinc(q * L / n / np.pi), atol=1e-12)
    with pytest.raises(ValueError, match="method='x'"):
        profiles.derivative(f, L, "x")


def test_fourier_coefficients_convention():
    L, n = 20.0, 40
    y = profiles.bin_centres(L, n)
    q = 2 * np.pi * 2 / L
    c = profiles.fourier_coefficients(0.3 * np.sin(q * y) + 0.1 * np.cos(2 * q * y), L, 2)
    assert c[0] == pytest.approx(-0.3j, abs=1e-14)
    assert c[1] == pytest.approx(0.1, abs=1e-14)
    assert abs(c[2]) < 1e-14


@pytest.mark.parametrize("per_wavelength,resolved", [(4, 1), (6, 2), (7, 3), (16, 3)])
def test_fourier_harmonics_beyond_nyquist_are_nan(per_wavelength, resolved):
    """Bins of a quarter wavelength and wider alias the higher harmonics: a pure
    sine gave |c_3| = |c_1| at 4 bins per wavelength. Those are NaN; the
    resolved ones are exact."""
    L, mode = 20.0, 2
    n = per_wavelength * mode
    y = profiles.bin_centres(L, n)
    q = 2 * np.pi * mode / L
    c = profiles.fourier_coefficients(np.sin(q * y), L, mode)
    assert c[0] == pytest.approx(-1j, abs=1e-14)
    assert np.all(np.abs(c[1:resolved]) < 1e-14)
    assert np.all(np.isnan(c[resolved:]))
    blocks = np.stack([a * np.sin(q * y) for a in (1.0, 2.0, -0.5, 3.0)])  # 4 blocks
    per_block = profiles.fourier_coefficients(blocks, L, mode)
    assert per_block.shape == (4, 3)
    np.testing.assert_allclose(per_block, [a * c for a in (1.0, 2.0, -0.5, 3.0)], atol=1e-14)


def test_block_statistics_is_the_standard_error():
    rng = np.random.default_rng(0)
    blocks = [dict(a=rng.normal(size=5)) for _ in range(8)]
    mean, err = profiles.block_statistics(blocks)
    stack = np.array([b["a"] for b in blocks])
    assert np.allclose(mean["a"], stack.mean(axis=0))
    assert np.allclose(err["a"], stack.std(axis=0, ddof=1) / np.sqrt(8))


def test_steady_state_check_flags_a_drift():
    L, n = 10.0, 16
    y = profiles.bin_centres(L, n)
    q = 2 * np.pi / L
    make = lambda a: dict(sigma_xy=a * np.cos(q * y), v_x=a * np.sin(q * y),
                          phi=0.8 + 0.01 * np.cos(2 * q * y))
    assert profiles.steady_state_check([make(1.0 + 0.001 * (k % 2)) for k in range(6)], L, 1)["steady"]
    drifting = profiles.steady_state_check([make(1.0 + 0.5 * k) for k in range(6)], L, 1)
    assert not drifting["steady"] and "DRIFTING" in drifting["details"]
    # a block with an empty bin (v_x = 0/0 there) leaves the verdict undetermined, not drifting
    blocks = [make(1.0) for _ in range(6)]
    blocks[2]["v_x"] = blocks[2]["v_x"].copy()
    blocks[2]["v_x"][5] = np.nan
    empty = profiles.steady_state_check(blocks, L, 1)
    assert not empty["steady"] and "DRIFTING" not in empty["details"]
    assert "|v_x(q_n)|: undetermined (a bin held no disk in some block)" in empty["details"]
    assert "|sigma_xy(q_n)|" in empty["details"] and "consistent" in empty["details"]


def test_steady_state_check_flags_significant_drifts_of_stress_and_migration():
    """A 20% rise of sigma_xy's amplitude over the window at 1e-4 noise is a
    drift (a 10% tolerance would accept it); so is phi's 2 q_n amplitude
    still growing (migration) while the flow is steady; a drift below 2% of
    the amplitude passes however small the errors; phi's 2 q_n is left out
    where 4 bins per wavelength cannot resolve it; a linear ramp is a drift
    however large it is (halves compared by their spread would call a 250%
    ramp consistent). The verdict says what was tested and what steady means."""
    L, n = 40.0, 40
    q = 2 * np.pi / L
    rng = np.random.default_rng(0)

    def blocks(stress_rise=0.0, phi_rise=0.0, bins=n, noise=1e-4):
        yb = profiles.bin_centres(L, bins)
        return [dict(sigma_xy=(1 + stress_rise * k) * np.cos(q * yb) + noise * rng.standard_normal(bins),
                     v_x=np.sin(q * yb) + noise * rng.standard_normal(bins),
                     phi=0.8 + 0.01 * (1 + phi_rise * k) * np.cos(2 * q * yb)
                     + noise * rng.standard_normal(bins)) for k in range(10)]

    check = profiles.steady_state_check(blocks(stress_rise=0.02), L, 1)
    assert not check["steady"] and "|sigma_xy(q_n)|: 1.09, change over the window +0.18" in check["details"]
    assert "DRIFTING; |v_x(q_n)|" in check["details"]
    check = profiles.steady_state_check(blocks(phi_rise=0.03), L, 1)
    assert not check["steady"] and check["details"].endswith("-> DRIFTING")
    assert "|phi(2 q_n)|: 0.01135, change over the window +0.0027" in check["details"]
    assert profiles.steady_state_check(blocks(stress_rise=0.001, noise=1e-9), L, 1)["steady"]
    coarse = profiles.steady_state_check(blocks(phi_rise=0.03, bins=4), L, 1)
    assert coarse["steady"] and coarse["details"].endswith("|phi(2 q_n)|: not resolved by the bins")
    assert coarse["details"].startswith(
        "Each amplitude is tested for a drift by a straight line through its 10 block values; "
        "steady means that no change over the window exceeds both 3 sigma (Student's t) and 2% "
        "of the amplitude, and an undetermined amplitude (no value in some block) counts as not "
        "steady. |sigma_xy(q_n)|: ")
    assert not profiles.steady_state_check(blocks(stress_rise=0.25, noise=0.0), L, 1)["steady"]


def test_shear_rate_of_a_simple_shear_profile():
    """Under Lees-Edwards shear v_x jumps by gdot L across the box edge: with
    shear_rate=gdot the derivative is gdot + that of the periodic rest
    (exact for a sampled sine), and a sheared packing's mean shear rate is
    gdot to rounding (the periodic rest has none)."""
    from pykolm import _core
    L, n, gdot, B = 12.0, 24, 0.01, 0.002
    y = profiles.bin_centres(L, n)
    q = 2 * np.pi / L
    bins = np.zeros((n, len(profiles.COL)))
    bins[:, profiles.COL["count"]] = 7.0
    bins[:, profiles.COL["vx"]] = 7.0 * (gdot * y + B * np.sin(q * y))
    for method in ("spectral", "central"):
        got = profiles.profiles_from_sums(bins, 1, L, method=method, shear_rate=gdot)["shear_rate"]
        exact = gdot + B * q * np.cos(q * y) * (1.0 if method == "spectral" else np.sin(q * L / n) / (q * L / n))
        assert np.allclose(got, exact, rtol=0, atol=1e-15)
    sim = pykolm.Simulation(pykolm.random_packing(512, 0.82, seed=3), pykolm.SimpleShear(gdot), dt=0.1)
    sim.run(200)
    sampler = _core.BinSampler(8, sim.L, 40)
    sim.run(400, sampler=sampler, every=10)
    sums, n_samples, _, _ = sampler.read()
    rate = profiles.profiles_from_sums(sums, n_samples, sim.L, shear_rate=gdot)["shear_rate"]
    assert rate.mean() == pytest.approx(gdot, rel=1e-12)
    assert np.all(np.abs(rate - gdot) < 0.5 * gdot)


@pytest.mark.parametrize("n_blocks", [4, 10])
def test_steady_state_check_rarely_calls_a_steady_run_drifting(n_blocks):
    """Stationary blocks (6.7% amplitude noise per block): each of the three
    trend tests is a t test at the 3-sigma level (0.27%), so a false
    'drifting' comes in 1 - (1 - 0.0027)^3 = 0.8% of runs (0.77% of 10000 at
    4 and 10 blocks); comparing halves with a normal threshold on their
    few-block errors calls 26% (4 blocks) and 4.8% (10) drifting. Two blocks
    give no trend error: undetermined."""
    L, n = 40.0, 40
    y = profiles.bin_centres(L, n)
    q = 2 * np.pi / L
    rng = np.random.default_rng(1)
    noisy = lambda f: f * (1 + 0.067 * rng.standard_normal())
    false = sum(not profiles.steady_state_check(
        [dict(sigma_xy=noisy(np.cos(q * y)), v_x=noisy(np.sin(q * y)), phi=0.8 + noisy(0.01 * np.cos(2 * q * y)))
         for _ in range(n_blocks)], L, 1)["steady"] for _ in range(1000))
    assert false < 25
    two = profiles.steady_state_check([dict(sigma_xy=np.cos(q * y), v_x=np.sin(q * y), phi=0.8 + 0 * y)] * 2, L, 1)
    assert not two["steady"] and two["details"].startswith("undetermined: 2 blocks give no error of a trend")
