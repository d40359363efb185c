"""pykolm.random_packing / diameters / box_length: composition, phi, seeds, bad input."""
import re

import numpy as np
import pytest

import pykolm


def test_diameters_and_mean():
    dl, ds = pykolm.diameters()
    assert dl == pytest.approx(2.8 / 2.4, rel=1e-15)
    assert ds == pytest.approx(2.0 / 2.4, rel=1e-15)
    assert dl / ds == pytest.approx(1.4, rel=1e-15)
    for ratio in (1.0, 1.2, 2.0):
        dl, ds = pykolm.diameters(ratio)
        assert (dl + ds) / 2 == pytest.approx(1.0, rel=1e-15)
        assert dl / ds == pytest.approx(ratio, rel=1e-15)


@pytest.mark.parametrize("N,phi", [(2, 0.5), (100, 0.84), (1024, 0.86), (1000, 0.01)])
def test_box_length_gives_phi(N, phi):
    dl, ds = 2.8 / 2.4, 2.0 / 2.4
    L = pykolm.box_length(N, phi)
    assert np.pi * (dl ** 2 + ds ** 2) * N / (8 * L ** 2) == pytest.approx(phi, rel=1e-14)


@pytest.mark.parametrize("N", [1, 2, 7, 100, 1001])
def test_composition_and_phi(N):
    phi = 0.84
    st = pykolm.random_packing(N, phi, seed=3)
    dl, ds = pykolm.diameters()
    assert st.N == N and st.positions.shape == (N, 2) and st.radii.shape == (N,)
    assert np.all(st.radii[: N // 2] == dl / 2)
    assert np.all(st.radii[N // 2:] == ds / 2)   # odd N: the extra disk is small
    assert st.L == pytest.approx(pykolm.box_length(N, phi), rel=1e-15)
    assert st.phi == pytest.approx(phi, rel=1e-13)
    assert np.all(st.positions >= 0) and np.all(st.positions < st.L)
    assert st.shear_offset == 0.0


def test_ratio_changes_sizes():
    st = pykolm.random_packing(10, 0.5, ratio=2.0, seed=0)
    assert st.radii.max() / st.radii.min() == pytest.approx(2.0, rel=1e-15)
    assert st.phi == pytest.approx(0.5, rel=1e-13)


def test_same_seed_same_packing_different_seed_different():
    a = pykolm.random_packing(500, 0.85, seed=7)
    b = pykolm.random_packing(500, 0.85, seed=7)
    c = pykolm.random_packing(500, 0.85, seed=8)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.radii, b.radii)
    assert a.L == b.L
    assert not np.any(np.all(a.positions == c.positions, axis=1))
    # the largest seeds stay distinct; beyond 2^63 - 1 (which float64 would merge in
    # pairs) they are refused
    big = [pykolm.random_packing(20, 0.5, seed=2 ** 63 - k).positions for k in (1, 2)]
    assert not np.array_equal(*big)
    with pytest.raises(ValueError, match=r"seed=9223372036854775808 is invalid"):
        pykolm.random_packing(20, 0.5, seed=2 ** 63)


def test_positions_uniform():
    """Mean and variance of uniform positions in [0, L) within 5 sigma."""
    N = 20000
    st = pykolm.random_packing(N, 0.5, seed=1)
    L = st.L
    u = st.positions / L
    assert np.all(np.abs(u.mean(axis=0) - 0.5) < 5 * np.sqrt(1 / 12 / N))
    assert np.all(np.abs(u.var(axis=0) - 1 / 12) < 5 * np.sqrt(1 / 180 / N))
    # large and small disks are not segregated
    h = N // 2
    assert abs(u[:h, 1].mean() - u[h:, 1].mean()) < 5 * np.sqrt(2 / 12 / h)


@pytest.mark.parametrize("N,exc", [(0, ValueError), (-3, ValueError), (2.5, TypeError),
                                   (10.0, TypeError), ("10", TypeError), (True, TypeError)])
def test_bad_N(N, exc):
    with pytest.raises(exc, match=rf"^N={re.escape(repr(N))} is invalid"):
        pykolm.random_packing(N, 0.5)


@pytest.mark.parametrize("phi,exc", [(0.0, ValueError), (1.0, ValueError), (-0.1, ValueError),
                                     (1.5, ValueError), (np.nan, ValueError),
                                     (np.inf, ValueError), ("0.5", TypeError), (None, TypeError)])
def test_bad_phi(phi, exc):
    with pytest.raises(exc, match=rf"^phi={re.escape(repr(phi))} is invalid"):
        pykolm.random_packing(10, phi)


@pytest.mark.parametrize("ratio,exc", [(0.99, ValueError), (0.5, ValueError), (-1.4, ValueError),
                                       (np.nan, ValueError), ("1.4", TypeError)])
def test_bad_ratio(ratio, exc):
    with pytest.raises(exc, match=rf"^ratio={re.escape(repr(ratio))} is invalid"):
        pykolm.random_packing(10, 0.5, ratio=ratio)
    with pytest.raises(exc, match=rf"^ratio={re.escape(repr(ratio))} is invalid"):
        pykolm.diameters(ratio)


@pytest.mark.parametrize("seed,exc", [(-1, ValueError), (1.5, TypeError)])
def test_bad_seed(seed, exc):
    with pytest.raises(exc, match=rf"^seed={re.escape(repr(seed))} is invalid"):
        pykolm.random_packing(10, 0.5, seed=seed)


def test_numpy_integer_N_accepted():
    st = pykolm.random_packing(np.int64(10), 0.5)
    assert st.N == 10


@pytest.mark.parametrize("N,phi,name", [(0, 0.5, "N"), (-5, 0.5, "N"), (10, 0.0, "phi"),
                                        (10, -0.5, "phi"), (10, 1.2, "phi")])
def test_box_length_rejects_bad_input(N, phi, name):
    """box_length is public: it must not return 0, inf or nan for bad input."""
    value = N if name == "N" else phi
    with pytest.raises(ValueError, match=rf"{name}={re.escape(repr(value))} is invalid"):
        pykolm.box_length(N, phi)


@pytest.mark.parametrize("N", [1, 3, 5, 101])
@pytest.mark.parametrize("phi", [0.82, 0.3])
def test_odd_N_gives_the_requested_phi(N, phi):
    """Odd N: N//2 large and N - N//2 small disks, and L such that those disks
    fill phi exactly (box_length says the same L)."""
    st = pykolm.random_packing(N, phi, seed=2)
    dl, ds = pykolm.diameters()
    assert np.count_nonzero(st.radii == dl / 2) == N // 2
    assert np.count_nonzero(st.radii == ds / 2) == N - N // 2
    assert st.phi == pytest.approx(phi, rel=1e-14)
    area = np.pi * (N // 2 * dl ** 2 + (N - N // 2) * ds ** 2) / 4
    assert st.L == pytest.approx(np.sqrt(area / phi), rel=1e-15)
    assert st.L == pykolm.box_length(N, phi)


def test_even_N_box_length_is_the_mixture_formula_bit_for_bit():
    dl, ds = pykolm.diameters()
    for N in (2, 100, 16384):
        assert pykolm.box_length(N, 0.82) == float(np.sqrt(np.pi * (dl ** 2 + ds ** 2) * N / (8.0 * 0.82)))


def test_packing_beyond_memory_is_refused_before_allocating():
    """10^11 disks would need terabytes: refused by name with the bytes it
    would need, not a numpy allocation error."""
    with pytest.raises(MemoryError, match=r"N=100000000000 is too large for this machine: a packing "
                                          r"of it needs about [0-9.e+]+ GiB \(80 bytes a disk\), more than"):
        pykolm.random_packing(10 ** 11, 0.8)


def test_packing_outside_the_box_range_is_refused():
    with pytest.raises(ValueError, match=r"N=1 and phi=1e-20 are invalid together: they give L=7\.[0-9]+e\+09"):
        pykolm.random_packing(1, 1e-20)


def test_the_mixture_geometry_is_the_fem_layers_one():
    """packing places the disks of pykolm.fem.mixture's mixture: its diameters
    and default diameter ratio are that module's, not copies of them."""
    import inspect

    from pykolm.engine import packing
    from pykolm.fem import mixture

    assert packing.diameters is mixture.diameters and pykolm.diameters is mixture.diameters
    for function in (packing.box_length, packing.random_packing):
        assert inspect.signature(function).parameters["ratio"].default is mixture.RATIO


@pytest.mark.parametrize("ratio", [1.0, 1.4, 2.0])
def test_box_length_of_odd_n_holds_one_small_disk_more(ratio):
    """Odd N: N//2 large and N//2 + 1 small disks fill phi exactly (to the bit
    of the formula), and the box lies between those of N - 1 and N + 1."""
    dl, ds = pykolm.diameters(ratio)
    for N in (1, 3, 7, 1001):
        L = pykolm.box_length(N, 0.84, ratio)
        assert L == np.sqrt(np.pi * (N // 2 * dl ** 2 + (N // 2 + 1) * ds ** 2) / (4 * 0.84))
        if N > 1:
            assert pykolm.box_length(N - 1, 0.84, ratio) < L < pykolm.box_length(N + 1, 0.84, ratio)
