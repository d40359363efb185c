"""The neighbour list's validity criterion under simple shear (csrc/neighbors.h):
displacements are measured in the frame sheared with the box, so affine motion
does not age the list, and the strain since the build is bounded instead. These
tests check that no contact is ever missed, against brute force at every step,
and that the list is no longer rebuilt for affine motion alone."""
import numpy as np
import pytest

import pykolm

from reference import all_pairs


def le_wrap_point(x, y, L, offset):
    """Wrap one point into [0, L)^2 under Lees-Edwards (the image one box up
    is (x + offset, y + L))."""
    k = np.floor(y / L)
    return np.mod(x - k * offset, L), y - k * L


def step_and_check(sim, rate, what):
    """One step; its velocities must be those of brute-force contact forces at
    the configuration before it (v = u + F with eta = 1): a pair missing from
    the neighbour list would leave its force out. Returns the contact count."""
    before = sim.state
    sim.run(1)
    f, _, nc, _ = all_pairs(before.positions, before.radii, before.L, before.shear_offset)
    want = f + np.column_stack([rate * before.positions[:, 1], np.zeros(len(f))])
    # rounding of u + F and of the positions: ~1e-15 of the force scale; a
    # missed contact's force is its overlap, orders of magnitude above
    scale = max(np.max(np.abs(f)), 1e-3)
    np.testing.assert_allclose(sim.velocities, want, rtol=0, atol=1e-9 * scale,
                               err_msg=what)
    return nc


@pytest.mark.parametrize("where", ["middle", "across_edge"])
def test_worst_case_pair_is_caught(where):
    """Two free disks just outside the list, on the compressive diagonal of the
    shear: their distance shrinks as fast as the list criterion allows
    (|r| = s_min(strain) |r~|), and they touch at a strain of ~0.1 (the strain
    bound 1/4 alone would rebuild too late). The list must hold the pair in
    time; the contact is checked against brute force at every step."""
    R, skin, L, rate = 0.5, 0.05, 20.0, 0.01
    a = (2 * R + skin + 1e-6) / np.sqrt(2)
    xi, yi = (8.0, 9.0) if where == "middle" else (8.0, L - 0.3)
    offset0 = 0.0 if where == "middle" else 3.7
    # j above and behind i: the flow carries i towards it
    xj, yj = le_wrap_point(xi - a, yi + a, L, offset0)
    st = pykolm.State([[xi, yi], [xj, yj]], [R, R], L, offset0)
    sim = pykolm.Simulation(st, pykolm.SimpleShear(rate), dt=0.02, skin=skin)
    touching = 0
    for step in range(700):           # strain 0.14
        touching += step_and_check(sim, rate, f"step {step + 1}") > 0
    assert touching > 50                  # they did meet, for many steps
    assert 2 <= sim.n_rebuilds <= 6       # the approach was caught by the strain term


def test_dense_shear_contacts_match_brute_force():
    """A relaxed packing sheared to strain 1.2 with a thin skin (many rebuilds,
    the offset once round the box): every third step's forces equal brute
    force."""
    st = pykolm.fire_minimize(pykolm.random_packing(300, 0.84, seed=11)).state
    sim = pykolm.Simulation(st, pykolm.SimpleShear(0.04), dt=0.1, skin=0.06)
    for k in range(100):
        sim.run(2)
        step_and_check(sim, 0.04, f"step {sim.step + 1}")
    assert sim.strain == pytest.approx(1.2, rel=1e-12)
    assert sim.n_rebuilds > 20


def test_affine_motion_does_not_age_the_list():
    """At strain 0.2 (below the 1/4 bound) only the non-affine motion of the
    disks rebuilds the list: a handful of rebuilds, where counting the affine
    displacement would rebuild about every 10 steps (skin 0.3, |u| up to
    1e-3 L / 2 per unit time)."""
    st = pykolm.fire_minimize(pykolm.random_packing(2000, 0.82, seed=12)).state
    sim = pykolm.Simulation(st, pykolm.SimpleShear(1e-3), dt=0.1)
    sim.run(1999)
    assert sim.strain == pytest.approx(0.1999, rel=1e-12)
    assert sim.n_rebuilds <= 12
    step_and_check(sim, 1e-3, "last step")


@pytest.mark.parametrize("skin", [0.01, 0.3, 2.5])
def test_any_skin_lists_every_contact(skin):
    """A thin skin, the default and a thick one (~30 candidates per disk, so the
    build's row buffers overflow and grow): the forces of a step on an
    unrelaxed packing equal brute force, and so does a later step."""
    st = pykolm.random_packing(600, 0.86, seed=13)
    sim = pykolm.Simulation(st, dt=0.05, skin=skin)
    step_and_check(sim, 0.0, "first step")
    sim.run(40)
    step_and_check(sim, 0.0, "step 42")
