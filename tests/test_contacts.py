"""Contact forces, energy, contact number and stress (pykolm.contact_forces)
against the brute-force all-pairs/all-images reference (tests/reference.py),
finite-difference identities (F = -grad U, sigma_xy = (1/L^2) dU/dgamma,
p = -(1/2L^2) dU/d(eps)) and exact two-disk values."""
import numpy as np
import pytest

import pykolm
from reference import all_pairs, assert_close_rel

RTOL = 1e-12
DL, DS = 2.8 / 2.4, 2.0 / 2.4


def compare_to_brute_force(state):
    c = pykolm.contact_forces(state)
    f, u, nc, s = all_pairs(state.positions, state.radii, state.L, state.shear_offset)
    assert c.n_contacts == nc
    assert_close_rel(c.forces, f, what="forces")
    assert c.energy == pytest.approx(u, rel=RTOL, abs=0.0)
    assert c.stress.shape == (2, 2)
    assert_close_rel(c.stress, s, what="stress")
    assert c.pressure == pytest.approx(0.5 * (s[0, 0] + s[1, 1]), rel=RTOL, abs=0.0)
    fmax = np.max(np.hypot(f[:, 0], f[:, 1])) if len(f) else 0.0
    assert c.max_force == pytest.approx(fmax, rel=RTOL, abs=0.0)
    return c, (f, u, nc, s)


# ---------------------------------------------------------------- brute force

@pytest.mark.parametrize("phi", [0.85, 0.90, 0.95])
@pytest.mark.parametrize("offset_frac", [0.0, 0.37, -0.5, 0.123456789])
def test_dense_random_matches_brute_force(phi, offset_frac):
    base = pykolm.random_packing(300, phi, seed=int(1000 * phi))
    state = pykolm.State(base.positions, base.radii, base.L, offset_frac * base.L)
    c, (f, u, nc, s) = compare_to_brute_force(state)
    # many overlaps: more contacts than disks, and pressure-like diagonal stress
    assert nc > state.N
    assert s[0, 0] > 0 and s[1, 1] > 0 and c.stress[1, 1] > 0 and c.stress[0, 0] > 0


@pytest.mark.parametrize("offset_frac", [0.0, 0.25, -0.41])
def test_partly_relaxed_matches_brute_force(offset_frac):
    """Realistic small overlaps (a few FIRE steps from random) under an offset."""
    base = pykolm.random_packing(400, 0.88, seed=5)
    state = pykolm.State(base.positions, base.radii, base.L, offset_frac * base.L)
    relaxed = pykolm.fire_minimize(state, max_steps=200).state
    assert relaxed.shear_offset == state.shear_offset
    compare_to_brute_force(relaxed)


def test_offsets_outside_half_box_are_equivalent():
    """An offset and the same offset shifted by whole boxes give the same
    images: the State wraps it into [-L/2, L/2) and the physics is unchanged."""
    base = pykolm.random_packing(200, 0.9, seed=3)
    L = base.L
    ref = pykolm.contact_forces(pykolm.State(base.positions, base.radii, L, 0.2 * L))
    for off in (1.2 * L, -0.8 * L, 3.2 * L):
        st = pykolm.State(base.positions, base.radii, L, off)
        assert -L / 2 <= st.shear_offset < L / 2
        assert st.shear_offset == pytest.approx(0.2 * L, abs=1e-12 * L)
        c = pykolm.contact_forces(st)
        assert c.n_contacts == ref.n_contacts
        assert_close_rel(c.forces, ref.forces, rtol=1e-11, what="forces")
        compare_to_brute_force(st)


def test_disks_on_box_edges_match_brute_force():
    """Disks exactly on x = 0, y = 0, or one ulp below L (cell-index edge
    cases), on a lattice of spacing 1 (large-large pairs overlap)."""
    L = 12.0
    top = np.nextafter(L, 0.0)
    for g in (np.arange(12.0), top - np.arange(12.0)):
        xx, yy = np.meshgrid(g, g)
        pos = np.column_stack([xx.ravel(), yy.ravel()])
        radii = np.where(np.arange(len(pos)) % 3 == 0, DL / 2, DS / 2)
        for off in (0.0, 0.5, -3.3, 5.99):
            st = pykolm.State(pos, radii, L, off)
            assert np.all(st.positions >= 0) and np.all(st.positions < L)
            c, _ = compare_to_brute_force(st)
            assert c.n_contacts > 0


@pytest.mark.parametrize("n", [2, 3])
def test_tiny_systems_match_brute_force(n):
    """2 or 3 disks in boxes from just above 4 R_max (all-pairs path) up to a
    few cells wide (cell-list path), with and without Lees-Edwards offsets."""
    rng = np.random.default_rng(100 + n)
    radii = np.array([DL / 2, DS / 2, DL / 2][:n])
    lmin = 4 * radii.max()
    touched = 0
    for L in (lmin * (1 + 1e-9), lmin * 1.01, 3.0, 4.5, 5.0, 7.5):
        for _ in range(15):
            pos = rng.uniform(0, L, size=(n, 2))
            off = rng.uniform(-L, L)
            c, (_, _, nc, _) = compare_to_brute_force(pykolm.State(pos, radii, L, off))
            touched += nc
    assert touched > 10  # the random draws did overlap, often


@pytest.mark.parametrize("N", [8, 10, 12, 16, 20, 30, 50, 80])
def test_small_boxes_around_cell_list_threshold(N):
    """Box sizes spanning the switch from the all-pairs build to the cell list."""
    for seed in range(3):
        base = pykolm.random_packing(N, 0.9, seed=seed)
        for off in (0.0, 0.31 * base.L):
            compare_to_brute_force(pykolm.State(base.positions, base.radii, base.L, off))


def test_empty_and_single_disk():
    c = pykolm.contact_forces(pykolm.State(np.zeros((0, 2)), np.zeros(0), 5.0))
    assert c.forces.shape == (0, 2) and c.energy == 0 and c.n_contacts == 0
    assert np.all(c.stress == 0)
    c = pykolm.contact_forces(pykolm.State([[1.0, 2.0]], [0.5], 5.0))
    assert np.all(c.forces == 0) and c.energy == 0 and c.n_contacts == 0


# ------------------------------------------------------------- box too small

def test_box_too_small_raises():
    R = DL / 2
    pos = [[0.3, 0.3], [1.2, 1.1]]
    for L in (4 * R, 4 * R * (1 - 1e-12), 3.0 * R, 1.0):
        st = pykolm.State(pos, [R, R], L)
        with pytest.raises(pykolm.BoxTooSmallError, match=r"box too small.*L must exceed 2 \* \(largest Ri \+ Rj\)"):
            pykolm.contact_forces(st)
    assert issubclass(pykolm.BoxTooSmallError, ValueError)
    # just above the limit works and is right
    compare_to_brute_force(pykolm.State(pos, [R, R], 4 * R * (1 + 1e-12)))


def test_box_too_small_for_a_single_disk_raises():
    """One disk in a box smaller than its diameter overlaps its own images: the
    minimum-image convention cannot represent that, so it must raise rather
    than report zero energy (the brute-force sum over images is not zero)."""
    R = 0.6
    st = pykolm.State([[0.5, 0.5]], [R], 1.0)
    assert all_pairs(st.positions, st.radii, st.L)[1] > 0
    with pytest.raises(pykolm.BoxTooSmallError):
        pykolm.contact_forces(st)


def test_box_too_small_in_simulation_and_fire():
    R = DL / 2
    st = pykolm.State([[0.3, 0.3], [1.2, 1.1]], [R, R], 4 * R)
    with pytest.raises(pykolm.BoxTooSmallError):
        pykolm.fire_minimize(st)
    with pytest.raises(pykolm.BoxTooSmallError):
        pykolm.Simulation(st, pykolm.NoFlow()).run(1)


# ------------------------------------------------------------- exact values

def test_two_disk_exact_force_energy_stress():
    """Two disks in contact with r_ij = (dx, dy), dx dy < 0 (the pair a
    positive shear compresses): exact f, U, sigma_xy > 0, sigma_yy > 0."""
    L = 10.0
    ri, rj = DL / 2, DS / 2
    dx, dy = 0.6, -0.5
    pj = np.array([5.0, 5.0])
    pi_ = pj + [dx, dy]
    for off in (0.0, 2.7):
        for shift in ([0, 0], [4.0, 4.8]):  # second: pair straddles the top edge
            a = (pi_ + shift)
            b = (pj + shift)
            st = pykolm.State([a, b], [ri, rj], L, off)
            c = pykolm.contact_forces(st)
            r = np.hypot(dx, dy)
            ov = ri + rj - r
            f = ov * np.array([dx, dy]) / r
            np.testing.assert_allclose(c.forces, [f, -f], rtol=1e-14, atol=1e-15)
            assert c.energy == pytest.approx(0.5 * ov ** 2, rel=1e-14)
            assert c.n_contacts == 1
            sxy = -f[0] * dy / L ** 2
            syy = f[1] * dy / L ** 2
            sxx = f[0] * dx / L ** 2
            assert sxy > 0 and syy > 0
            np.testing.assert_allclose(c.stress, [[sxx, sxy], [sxy, syy]], rtol=1e-13)
            assert c.pressure == pytest.approx(0.5 * (sxx + syy), rel=1e-13)


def test_lees_edwards_pair_across_the_top_edge():
    """Disk a near the top, disk b near the bottom: they touch only through
    the image of b one box up, shifted by +offset."""
    L, off = 8.0, 1.7
    ra = rb = DS / 2
    a = np.array([3.0, L - 0.2])
    b_image = a + [0.3, 0.45]           # where b's upper image must sit
    b = b_image - [off, L]              # b itself, in the box
    st = pykolm.State([a, b], [ra, rb], L, off)
    c = pykolm.contact_forces(st)
    d = a - b_image
    r = np.hypot(*d)
    f = (ra + rb - r) * d / r
    np.testing.assert_allclose(c.forces, [f, -f], rtol=1e-13, atol=1e-15)
    # without the offset they do not touch at all
    assert pykolm.contact_forces(pykolm.State([a, b], [ra, rb], L, 0.0)).n_contacts == 0


# --------------------------------------------------------------- identities

def test_zero_net_force():
    for phi, off in ((0.85, 0.0), (0.95, 0.3), (0.9, -0.45)):
        base = pykolm.random_packing(500, phi, seed=11)
        st = pykolm.State(base.positions, base.radii, base.L, off * base.L)
        c = pykolm.contact_forces(st)
        total = np.abs(c.forces).sum()
        assert total > 0
        assert np.all(np.abs(c.forces.sum(axis=0)) <= 1e-12 * total)


def energy(positions, radii, L, offset=0.0):
    return pykolm.contact_forces(pykolm.State(positions, radii, L, offset)).energy


def test_forces_are_minus_energy_gradient():
    """Central differences of U on a few disks and both components."""
    base = pykolm.random_packing(120, 0.9, seed=21)
    st = pykolm.fire_minimize(pykolm.State(base.positions, base.radii, base.L, 0.3 * base.L),
                              max_steps=30).state
    c = pykolm.contact_forces(st)
    rng = np.random.default_rng(0)
    h = 1e-6
    checked = 0
    for i in rng.choice(st.N, 8, replace=False):
        for k in (0, 1):
            p, m = st.positions.copy(), st.positions.copy()
            p[i, k] += h
            m[i, k] -= h
            fd = -(energy(p, st.radii, st.L, st.shear_offset)
                   - energy(m, st.radii, st.L, st.shear_offset)) / (2 * h)
            assert fd == pytest.approx(c.forces[i, k], rel=1e-6, abs=1e-8)
            checked += abs(c.forces[i, k]) > 1e-3
    assert checked >= 8


def sheared(state, dgamma):
    """Affine shear x += dgamma * y with offset += dgamma * L."""
    pos = state.positions.copy()
    pos[:, 0] += dgamma * pos[:, 1]
    return pykolm.State(pos, state.radii, state.L, state.shear_offset + dgamma * state.L)


def dilated(state, eps):
    s = 1.0 + eps
    return pykolm.State(state.positions * s, state.radii, state.L * s, state.shear_offset * s)


@pytest.mark.parametrize("offset_frac", [0.0, 0.4])
def test_shear_stress_is_energy_derivative(offset_frac):
    """sigma_xy = (1/L^2) dU/dgamma (sign and value)."""
    base = pykolm.random_packing(200, 0.9, seed=31)
    st = pykolm.fire_minimize(pykolm.State(base.positions, base.radii, base.L,
                                           offset_frac * base.L), max_steps=50).state
    c = pykolm.contact_forces(st)
    h = 1e-6
    fd = (pykolm.contact_forces(sheared(st, h)).energy
          - pykolm.contact_forces(sheared(st, -h)).energy) / (2 * h)
    L2 = st.L ** 2
    assert abs(fd - L2 * c.stress[0, 1]) <= 1e-6 * L2 * c.pressure
    assert abs(c.stress[0, 1]) > 1e-4 * c.pressure  # not a trivially zero check


def test_positive_shear_gives_positive_shear_stress():
    """A relaxed jammed packing sheared affinely by +gamma: sigma_xy rises."""
    st = pykolm.fire_minimize(pykolm.random_packing(256, 0.88, seed=2), ftol=1e-9).state
    s0 = pykolm.contact_forces(st).stress[0, 1]
    sp = pykolm.contact_forces(sheared(st, 0.01)).stress[0, 1]
    sm = pykolm.contact_forces(sheared(st, -0.01)).stress[0, 1]
    assert sp > s0 > sm
    assert sp > 0


@pytest.mark.parametrize("offset_frac", [0.0, -0.3])
def test_pressure_is_energy_derivative_under_dilation(offset_frac):
    """U(L(1+e)) with positions (and offset) scaled: dU/de = -2 L^2 p, p > 0."""
    base = pykolm.random_packing(200, 0.9, seed=41)
    st = pykolm.fire_minimize(pykolm.State(base.positions, base.radii, base.L,
                                           offset_frac * base.L), max_steps=50).state
    c = pykolm.contact_forces(st)
    assert c.pressure > 0
    h = 1e-6
    fd = (pykolm.contact_forces(dilated(st, h)).energy
          - pykolm.contact_forces(dilated(st, -h)).energy) / (2 * h)
    assert fd < 0
    assert fd == pytest.approx(-2 * st.L ** 2 * c.pressure, rel=1e-6)


def test_input_state_not_modified():
    base = pykolm.random_packing(300, 0.9, seed=1)
    pos, rad = base.positions.copy(), base.radii.copy()
    pykolm.contact_forces(base)
    assert np.array_equal(base.positions, pos) and np.array_equal(base.radii, rad)


def test_tiny_box_is_refused_by_name_not_nan():
    """At L = 1e-150 the stress's area L^2 underflows: the State refuses the box."""
    with pytest.raises(ValueError, match=r"L=1e-150 is invalid: expected a box length in \[1e-06, 1e\+09\]"):
        pykolm.contact_forces(pykolm.State([[0.0, 0.0], [3e-151, 0.0]], [1e-151, 1e-151], 1e-150))
