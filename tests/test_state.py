"""pykolm.State: wrapping with Lees-Edwards shifts, copies, phi, validation."""
import re

import numpy as np
import pytest

import pykolm
from reference import all_pairs


def test_wraps_into_box_with_lees_edwards_shift():
    L, off = 10.0, 2.5
    pos = np.array([[1.0, 11.0],     # one box up -> x - off, y - L
                    [1.0, -1.0],     # one box down -> x + off, y + L
                    [12.0, 3.0],     # x only
                    [-0.5, 25.0],    # two boxes up
                    [3.0, 4.0]])     # inside
    st = pykolm.State(pos, [0.5] * 5, L, off)
    want = np.array([[1.0 - off + L, 1.0],
                     [1.0 + off, 9.0],
                     [2.0, 3.0],
                     [(-0.5 - 2 * off) % L, 5.0],
                     [3.0, 4.0]])
    np.testing.assert_allclose(st.positions, want, rtol=0, atol=1e-12)
    assert np.all(st.positions >= 0) and np.all(st.positions < L)


def test_wrapping_keeps_the_physics():
    """Unwrapped positions (images of the wrapped ones) give the same forces."""
    base = pykolm.random_packing(150, 0.9, seed=4)
    L, off = base.L, 0.3 * base.L
    rng = np.random.default_rng(1)
    shift = rng.integers(-2, 3, size=(base.N, 2))
    pos = base.positions.copy()
    pos[:, 0] += shift[:, 0] * L + shift[:, 1] * off
    pos[:, 1] += shift[:, 1] * L
    a = pykolm.State(base.positions, base.radii, L, off)
    b = pykolm.State(pos, base.radii, L, off)
    np.testing.assert_allclose(b.positions, a.positions, rtol=0, atol=1e-11 * L)
    fa = pykolm.contact_forces(a).forces
    fb = pykolm.contact_forces(b).forces
    np.testing.assert_allclose(fb, fa, rtol=0, atol=1e-9 * np.abs(fa).max())
    ref = all_pairs(a.positions, a.radii, L, a.shear_offset)[0]
    np.testing.assert_allclose(fb, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_edge_values_wrap_to_zero():
    L = 7.0
    st = pykolm.State([[-1e-300, 0.0], [-1e-17, -1e-17], [L, L]], [0.4] * 3, L)
    assert np.all(st.positions >= 0) and np.all(st.positions < L)


def test_edge_values_under_an_offset_keep_their_image():
    """A point just below y = 0 rounds to y = L one box up and lands on y = 0:
    the image one box down, so x goes back by the offset (as the C core's wrap).
    Two disks 2e-17 apart stay together."""
    L, off = 10.0, 3.0
    st = pykolm.State([[1.0, -1e-17], [1.0, 1e-17], [1.0, 30.0], [10.0, -1e-300],
                       [1.0, -5e-324]], [0.5] * 5, L, shear_offset=off)
    np.testing.assert_array_equal(st.positions, [[1.0, 0.0], [1.0, 1e-17], [2.0, 0.0],
                                                 [0.0, 0.0], [1.0, 0.0]])
    rng = np.random.default_rng(3)
    pos = rng.uniform(-3 * L, 3 * L, (2000, 2))
    pos[:500, 1] = rng.choice([-1e-17, -1e-300, L, 2 * L, -L, -1e-15], 500)
    w = pykolm.State(pos, np.full(2000, 0.5), L, off).positions
    assert np.all(w >= 0) and np.all(w < L)
    ky = np.round((pos[:, 1] - w[:, 1]) / L)       # each is an image of the input
    assert np.allclose(pos[:, 1] - ky * L, w[:, 1], rtol=0, atol=1e-12 * L)
    dx = pos[:, 0] - ky * off - w[:, 0]
    assert np.allclose(dx - L * np.round(dx / L), 0.0, rtol=0, atol=1e-12 * L)


def test_offsets_at_half_box_multiples_stay_in_range_and_simulate():
    """offset - L floor(offset / L + 1/2) can round to just below -L/2: such a
    State (and an engine offset set near L/2) must still be in range, which
    the core's list build requires."""
    rng = np.random.default_rng(0)
    for L in (7.3, 12.345678, 1000.1, 3.0):
        for off in np.concatenate([(np.arange(-9, 10) + 0.5) * L, rng.uniform(-50, 50, 200) * L,
                                   [0.5 * L * (1 - 1e-16), -0.5 * L * (1 + 1e-16)]]):
            st = pykolm.State([[1.0, 1.0]], [0.4], L, shear_offset=off)
            assert -L / 2 <= st.shear_offset < L / 2, (L, off, st.shear_offset)
    st = pykolm.State(pykolm.random_packing(50, 0.5, seed=1).positions, np.full(50, 0.4), 7.3,
                      shear_offset=-4.5 * 7.3)
    assert pykolm.contact_forces(st).n_contacts >= 0
    e = pykolm.Simulation(pykolm.random_packing(50, 0.5, seed=1))._engine
    for off in (0.5 * e.L * (1 - 1e-16), -0.5 * e.L * (1 + 1e-16), 4.5 * e.L, -4.5 * e.L):
        e.offset = off
        assert -e.L / 2 <= e.offset < e.L / 2
        e.forces()


def test_offset_wrapped_into_half_open_interval():
    L = 8.0
    for off, want in ((0.0, 0.0), (3.0, 3.0), (4.0, -4.0), (-4.0, -4.0), (9.0, 1.0),
                      (-13.0, 3.0), (12.0, -4.0)):
        st = pykolm.State([[1.0, 1.0]], [0.5], L, off)
        assert st.shear_offset == pytest.approx(want, abs=1e-12)
        assert -L / 2 <= st.shear_offset < L / 2


def test_copies_and_phi():
    pos = np.array([[1.0, 2.0], [3.0, 4.0]])
    rad = np.array([0.5, 0.7])
    st = pykolm.State(pos, rad, 6.0)
    pos[0, 0] = 5.0
    rad[0] = 0.1
    assert st.positions[0, 0] == 1.0 and st.radii[0] == 0.5
    assert st.N == 2
    assert st.phi == pytest.approx(np.pi * (0.25 + 0.49) / 36.0, rel=1e-15)
    c = st.copy()
    c.positions[0, 0] = 2.0
    assert st.positions[0, 0] == 1.0
    assert c.L == st.L and c.shear_offset == st.shear_offset
    assert "N=2" in repr(st)


def test_accepts_lists_and_integer_arrays():
    st = pykolm.State([[1, 2], [3, 4]], [1, 1], 10)
    assert st.positions.dtype == np.float64 and st.radii.dtype == np.float64


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_positions_rejected(bad):
    pos = np.array([[1.0, 2.0], [3.0, bad]])
    with pytest.raises(ValueError, match=r"positions.*non-finite"):
        pykolm.State(pos, [0.5, 0.5], 10.0)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_radii_rejected(bad):
    with pytest.raises(ValueError, match=r"radii.*non-finite"):
        pykolm.State([[1.0, 2.0], [3.0, 4.0]], [0.5, bad], 10.0)


@pytest.mark.parametrize("shape", [(5, 3), (5,), (5, 2, 1), (2, 5)])
def test_wrong_position_shape_rejected(shape):
    with pytest.raises(ValueError, match=re.escape(f"positions has shape {shape}")):
        pykolm.State(np.ones(shape), np.full(shape[0], 0.5), 10.0)


@pytest.mark.parametrize("n_radii", [4, 6])
def test_wrong_radii_length_rejected(n_radii):
    with pytest.raises(ValueError, match=re.escape(f"radii has shape ({n_radii},): expected (5)")):
        pykolm.State(np.ones((5, 2)), np.full(n_radii, 0.5), 10.0)


def test_radii_2d_rejected():
    with pytest.raises(ValueError, match=r"radii has shape \(5, 1\)"):
        pykolm.State(np.ones((5, 2)), np.full((5, 1), 0.5), 10.0)


@pytest.mark.parametrize("bad", [0.0, -0.5])
def test_non_positive_radii_rejected(bad):
    with pytest.raises(ValueError, match=rf"radii.*{re.escape(repr(bad))}.*> 0"):
        pykolm.State([[1.0, 2.0], [3.0, 4.0]], [0.5, bad], 10.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_bad_box_length_rejected(bad):
    with pytest.raises(ValueError, match=rf"L={re.escape(repr(bad))} is invalid"):
        pykolm.State([[1.0, 2.0]], [0.5], bad)


def test_box_length_wrong_type_rejected():
    with pytest.raises(TypeError, match=r"L='10' is invalid"):
        pykolm.State([[1.0, 2.0]], [0.5], "10")


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_bad_offset_rejected(bad):
    with pytest.raises(ValueError, match=rf"shear_offset={re.escape(repr(bad))} is invalid"):
        pykolm.State([[1.0, 2.0]], [0.5], 10.0, bad)


def test_non_numeric_positions_rejected():
    with pytest.raises(TypeError, match=r"positions is invalid"):
        pykolm.State([["a", "b"]], [0.5], 10.0)


def test_complex_and_unbounded_inputs_are_refused_by_name():
    """Complex positions are refused (float64 would drop their imaginary parts
    with a warning only); an infinite offset's message names an interval that
    does not contain it."""
    with pytest.raises(TypeError, match=r"positions is invalid: expected a real numeric array .* not complex"):
        pykolm.State(np.full((2, 2), 1.0 + 1j), [0.5, 0.5], 10.0)
    with pytest.raises(ValueError, match=re.escape("shear_offset=inf is invalid: expected a finite number in (-inf, inf)")):
        pykolm.State([[0.0, 0.0], [1.0, 1.0]], [0.5, 0.5], 10.0, np.inf)


def test_positions_beyond_the_wrapping_bound_are_refused_by_name():
    """x + 1e17 at L = 7.9 would wrap every x to 0: refused, naming the disk."""
    pos = np.array([[1.0, 2.0], [3.0, 4.0], [5.0 + 1e17, 6.0]])
    with pytest.raises(ValueError, match=re.escape("positions[2, 0]=1e+17 is invalid: expected "
                                                   "|position| <= 2^20 L = 8283750.4")):
        pykolm.State(pos, [0.5] * 3, 7.9)
    with pytest.raises(ValueError, match=re.escape("positions[0, 1]=-8283750.5 is invalid")):
        pykolm.State([[0.0, -8283750.5]], [0.5], 7.9)


def test_positions_at_the_wrapping_bound_keep_their_place():
    """At |x| = 2^20 L the wrapped value is exact to 2^-32 L (here L = 8,
    where every value below is exact)."""
    L = 8.0
    far = 2.0 ** 20 * L
    st = pykolm.State([[far - 0.75 * L, -far + 0.25 * L], [-far, far]], [0.5, 0.5], L)
    assert np.array_equal(st.positions, [[0.25 * L, 0.25 * L], [0.0, 0.0]])
    st = pykolm.State([[1.0, 2.0]], [0.5], 7.9, shear_offset=0.0)
    moved = pykolm.State([[1.0 + 12345 * 7.9, 2.0 - 678 * 7.9]], [0.5], 7.9)
    assert np.allclose(moved.positions, st.positions, rtol=0, atol=2.0 ** -32 * 7.9)


@pytest.mark.parametrize("bad", [9.99e-7, 1.001e9, 1e-150, 1e200])
def test_box_lengths_outside_the_range_are_refused(bad):
    with pytest.raises(ValueError, match=rf"L={re.escape(repr(bad))} is invalid: expected a box "
                                         r"length in \[1e-06, 1e\+09\]"):
        pykolm.State([[0.0, 0.0]], [1e-7], bad)


@pytest.mark.parametrize("L", [1e-6, 3.3e-6, 1e9, 7.77e8, 10.0])
@pytest.mark.parametrize("offset_frac", [0.0, 0.3, -0.5, 0.4999999999])
def test_every_position_lands_in_the_box_at_extreme_lengths(L, offset_frac):
    """Edge values (one ulp inside or outside an edge, far images) and random
    ones all land in [0, L), whatever L in the range."""
    eps = np.finfo(float).eps
    edges = np.array([0.0, -0.0, -1e-300, -eps * L, -0.5 * eps * L, L, L * (1 - eps / 2),
                      L * (1 + eps), 2 * L, -L, -2.0 ** 20 * L, 2.0 ** 20 * L,
                      (2.0 ** 20 - 1e-12) * L])
    xs, ys = np.meshgrid(edges, edges)
    rng = np.random.default_rng(5)
    pos = np.concatenate([np.column_stack([xs.ravel(), ys.ravel()]),
                          rng.uniform(-2.0 ** 20 * L, 2.0 ** 20 * L, size=(2000, 2)),
                          rng.uniform(-3 * L, 4 * L, size=(2000, 2))])
    st = pykolm.State(pos, np.full(len(pos), 1e-8 * L), L, offset_frac * L)
    assert np.all(st.positions >= 0.0) and np.all(st.positions < L)
    assert -L / 2 <= st.shear_offset < L / 2


@pytest.mark.parametrize("field", ["radii", "positions"])
def test_boolean_arrays_are_refused(field):
    """True would be taken as 1.0 (radii of 1: phi 3.19 for a box of the
    disks' count): refused by name."""
    args = {"positions": [[1.0, 2.0], [3.0, 4.0]], "radii": [0.5, 0.5]}
    args[field] = np.ones(np.shape(args[field]), dtype=bool)
    with pytest.raises(TypeError, match=rf"{field} is invalid: expected a real numeric array .* not bool"):
        pykolm.State(args["positions"], args["radii"], 10.0)


def test_offsets_beyond_the_wrapping_bound_are_refused():
    """1e20 would wrap to 0 and hide the caller's error: |offset| <= 2^20 L,
    the positions' bound."""
    with pytest.raises(ValueError, match=re.escape("shear_offset=1e+20 is invalid: expected "
                                                   "|shear_offset| <= 2^20 L = 10485760.0")):
        pykolm.State([[1.0, 2.0]], [0.5], 10.0, 1e20)
    with pytest.raises(ValueError, match=r"shear_offset=-10485760\.000002 is invalid"):
        pykolm.State([[1.0, 2.0]], [0.5], 10.0, -10485760.000002)
    assert pykolm.State([[1.0, 2.0]], [0.5], 10.0, 10485760.0).shear_offset == 0.0
    assert pykolm.State([[1.0, 2.0]], [0.5], 10.0, -10485757.5).shear_offset == 2.5
