"""FIRE relaxation (pykolm.fire_minimize): convergence below and above
jamming checked with the brute-force reference, input untouched,
non-convergence reported, and parameter validation."""
import re

import numpy as np
import pytest

import pykolm
from reference import all_pairs


def brute_max_force(state):
    f, u, nc, s = all_pairs(state.positions, state.radii, state.L, state.shear_offset)
    return np.max(np.hypot(f[:, 0], f[:, 1])), u, nc, s


def test_below_jamming_reaches_zero_energy():
    st = pykolm.random_packing(1024, 0.80, seed=1)
    res = pykolm.fire_minimize(st, ftol=1e-12)
    assert isinstance(res, pykolm.FireResult)
    assert res.converged and res.steps > 0
    assert res.max_force < 1e-12
    fmax, u, nc, _ = brute_max_force(res.state)
    assert fmax < 1e-12 * (1 + 1e-6)
    # zero overlap energy: overlaps below ftol, U ~ n_contacts ftol^2 at most
    assert res.energy < 1e-20 * st.N
    assert u < 1e-20 * st.N
    assert pykolm.contact_forces(res.state).pressure < 1e-10


def test_above_jamming_force_balance_to_ftol():
    st = pykolm.random_packing(1024, 0.86, seed=0)
    res = pykolm.fire_minimize(st, ftol=1e-12)
    assert res.converged
    assert res.max_force < 1e-12
    fmax, u, nc, s = brute_max_force(res.state)
    assert fmax < 1e-12 * (1 + 1e-6)
    assert res.max_force == pytest.approx(fmax, rel=1e-6)
    assert res.energy == pytest.approx(u, rel=1e-12)
    # jammed: finite energy and pressure, about isostatic or more contacts
    assert u / st.N > 1e-6
    assert s[0, 0] > 0 and s[1, 1] > 0
    assert nc >= st.N
    assert res.state.N == st.N and res.state.L == st.L
    assert np.array_equal(np.sort(res.state.radii), np.sort(st.radii))
    # user order preserved: radii of each disk unchanged
    assert np.array_equal(res.state.radii, st.radii)


def test_relaxed_state_under_lees_edwards_offset():
    base = pykolm.random_packing(256, 0.88, seed=3)
    st = pykolm.State(base.positions, base.radii, base.L, 0.3 * base.L)
    res = pykolm.fire_minimize(st, ftol=1e-10)
    assert res.converged
    assert res.state.shear_offset == st.shear_offset
    fmax, u, _, _ = brute_max_force(res.state)
    assert fmax < 1e-10 * (1 + 1e-6)
    assert res.energy == pytest.approx(u, rel=1e-10)


def test_input_state_not_modified():
    st = pykolm.random_packing(300, 0.86, seed=2)
    pos, rad, L, off = st.positions.copy(), st.radii.copy(), st.L, st.shear_offset
    res = pykolm.fire_minimize(st, ftol=1e-8)
    assert res.state is not st
    assert np.array_equal(st.positions, pos) and np.array_equal(st.radii, rad)
    assert st.L == L and st.shear_offset == off
    assert not np.array_equal(res.state.positions, pos)


def test_non_convergence_reported():
    st = pykolm.random_packing(300, 0.86, seed=2)
    u0 = all_pairs(st.positions, st.radii, st.L)[1]
    res = pykolm.fire_minimize(st, ftol=1e-12, max_steps=3)
    assert res.converged is False
    assert res.steps == 3
    fmax, u, _, _ = brute_max_force(res.state)
    assert res.max_force == pytest.approx(fmax, rel=1e-12)
    assert res.max_force > 1e-12
    assert res.energy == pytest.approx(u, rel=1e-12)
    assert u < u0  # a few steps downhill


def test_zero_steps_returns_input():
    st = pykolm.random_packing(100, 0.86, seed=2)
    res = pykolm.fire_minimize(st, max_steps=0)
    assert res.converged is False and res.steps == 0
    np.testing.assert_array_equal(res.state.positions, st.positions)
    fmax, u, _, _ = brute_max_force(st)
    assert res.max_force == pytest.approx(fmax, rel=1e-12)
    assert res.energy == pytest.approx(u, rel=1e-12)


def test_already_relaxed_converges_at_once():
    st = pykolm.State([[1.0, 1.0], [4.0, 4.0]], [0.5, 0.5], 8.0)
    res = pykolm.fire_minimize(st)
    assert res.converged and res.steps == 0 and res.energy == 0.0
    np.testing.assert_array_equal(res.state.positions, st.positions)


def test_deterministic():
    st = pykolm.random_packing(300, 0.86, seed=5)
    a = pykolm.fire_minimize(st, ftol=1e-10)
    b = pykolm.fire_minimize(st, ftol=1e-10)
    assert a.steps == b.steps
    assert np.array_equal(a.state.positions, b.state.positions)


def test_not_a_state():
    with pytest.raises(TypeError, match=r"(?s)state=.* is invalid: expected a pykolm.State"):
        pykolm.fire_minimize(np.zeros((3, 2)))


BAD = [
    ("ftol", 0.0, ValueError), ("ftol", -1e-12, ValueError), ("ftol", np.nan, ValueError),
    ("ftol", "1e-12", TypeError),
    ("max_steps", -1, ValueError), ("max_steps", 10.5, TypeError),
    ("dt_init", 0.0, ValueError), ("dt_init", -0.1, ValueError), ("dt_init", np.inf, ValueError),
    ("dt_max", 0.05, ValueError),            # below dt_init = 0.1
    ("dt_min", 0.0, ValueError), ("dt_min", 0.2, ValueError),   # above dt_init
    ("n_min", -1, ValueError), ("n_min", 2.5, TypeError),
    ("f_inc", 1.0, ValueError), ("f_inc", 0.9, ValueError),
    ("f_dec", 0.0, ValueError), ("f_dec", 1.0, ValueError),
    ("alpha0", 0.0, ValueError), ("alpha0", 1.0, ValueError),
    ("f_alpha", 0.0, ValueError), ("f_alpha", 1.01, ValueError),
    ("n_negative_max", 0, ValueError), ("n_negative_max", 1.5, TypeError),
]


@pytest.mark.parametrize("name,value,exc", BAD)
def test_bad_parameters(name, value, exc):
    st = pykolm.random_packing(20, 0.5, seed=0)
    with pytest.raises(exc, match=rf"{name}={re.escape(repr(value))} is invalid"):
        pykolm.fire_minimize(st, **{name: value})


def test_python_defaults_are_the_cores():
    """fire_minimize spells its defaults out for help(); they must be the C core's."""
    import inspect
    from pykolm import _core
    sig = inspect.signature(pykolm.fire_minimize).parameters
    core = _core.fire_default_params()
    assert {k: sig[k].default for k in core} == core


def test_initial_delay_must_be_a_bool():
    # bool("no") is True: a string or a number is refused, not taken as true
    for bad in ("no", 0, None):
        with pytest.raises(TypeError, match=re.escape(f"initial_delay={bad!r} is invalid: expected True or False")):
            pykolm.fire_minimize(pykolm.random_packing(64, 0.8), initial_delay=bad)


def test_coincident_centres_are_refused_by_name():
    """Disks at exactly one centre have energy but no contact direction (zero
    force at r_ij = 0): no minimum, so FIRE must not start from them."""
    L = pykolm.box_length(64, 0.82)
    centre = np.full((64, 2), 0.3 * L)
    st = pykolm.State(centre, pykolm.random_packing(64, 0.82).radii, L)
    message = re.escape(f"disks 0 and 1 have the same centre ({float(st.positions[0, 0])!r}, "
                        f"{float(st.positions[0, 1])!r})")
    with pytest.raises(ValueError, match=message + r".*64 disks share a centre"):
        pykolm.fire_minimize(st)
    with pytest.raises(ValueError, match=message):
        pykolm.contact_forces(st)
    with pytest.raises(ValueError, match=message):
        pykolm.Simulation(st, dt=0.1)


def test_coincident_after_wrapping_is_refused_and_near_coincident_relaxes():
    """Centres one box apart are one centre; centres 1e-9 d0 apart have a
    direction and relax."""
    L = 6.0
    pos = [[1.0, 2.0], [4.0, 4.0], [1.0 + L, 2.0 - L]]
    with pytest.raises(ValueError, match=r"disks 0 and 2 have the same centre \(1\.0, 2\.0\)"):
        pykolm.fire_minimize(pykolm.State(pos, [0.5] * 3, L))
    pos[2] = [1.0 + 1e-9, 2.0]
    res = pykolm.fire_minimize(pykolm.State(pos, [0.5] * 3, L))
    assert res.converged and res.energy == 0.0
    gap = np.hypot(*(res.state.positions[0] - res.state.positions[2]))
    assert gap >= 1.0 - 1e-9
