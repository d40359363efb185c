"""Geometry of the 50:50 mixture (pykolm.fem.number_density, diameters) against packings."""
import numpy as np
import pytest

import pykolm
from pykolm.fem import diameters, mean_disk_area, number_density


@pytest.mark.parametrize("N, phi, ratio", [(400, 0.8, 1.4), (1000, 0.5, 1.4), (64, 0.84, 2.0), (50, 0.3, 1.0)])
def test_number_density_is_a_packings_count_per_area(N, phi, ratio):
    """N / L^2 of a packing built at phi, and at the area fraction its disks cover."""
    state = pykolm.random_packing(N, phi, ratio=ratio, seed=1)
    count = N / state.L ** 2
    assert number_density(phi, ratio) == pytest.approx(count, rel=1e-12)
    covered = np.pi * np.sum(state.radii ** 2) / state.L ** 2  # the disks' own area fraction
    assert number_density(covered, ratio) == pytest.approx(count, rel=1e-12)


def test_box_of_n_disks_from_the_mean_disk_area_is_bit_identical():
    """L = sqrt(N mean_disk_area / phi) is pykolm.box_length to the last bit (the
    trajectory fingerprint depends on L's bits) for the 50:50 mixture of even
    N (an odd N holds one small disk more than large ones)."""
    rng = np.random.default_rng(0)
    for N, phi, ratio in zip(2 * rng.integers(1, 5 * 10 ** 5, 500), rng.uniform(0.05, 0.95, 500),
                             rng.uniform(1.0, 3.0, 500)):
        assert pykolm.box_length(int(N), phi, ratio) == np.sqrt(mean_disk_area(ratio) * int(N) / phi)


def test_paper_mixture_values():
    """dL/dS = 1.4 and (dL + dS)/2 = 1 give dL = 2.8/2.4, dS = 2/2.4 and n = 3.892 phi / pi,
    2.7% below the 4 phi / pi of equal disks of diameter d0."""
    large, small = diameters()
    assert (large, small) == pytest.approx((2.8 / 2.4, 2 / 2.4), rel=1e-15)
    assert number_density(1.0) * np.pi == pytest.approx(3.892, abs=5e-4)
    assert number_density(1.0, ratio=1.0) == pytest.approx(4 / np.pi, rel=1e-15)
    np.testing.assert_allclose(number_density(np.array([0.2, 0.8])), [number_density(0.2), number_density(0.8)])


def test_bad_ratio_is_refused_by_name():
    with pytest.raises(ValueError, match=r"ratio=0\.5 is invalid"):
        number_density(0.8, ratio=0.5)


def test_number_density_refuses_what_is_not_a_number():
    with pytest.raises(TypeError, match="phi='x' is invalid: expected a number or an array"):
        number_density("x")
