"""The adaptive Verlet skin (skin="auto", csrc/neighbors.h): before rebuilding
a stale list the run loop sets skin' = sqrt(SKIN_COST_RATIO * skin / steps)
(steps: how long the stale list lived), at most 2 skin, within [SKIN_MIN,
SKIN_MAX]. Results never depend on the skin; the skins and rebuild steps
depend on the trajectory alone."""
import math

import numpy as np
import pytest

import pykolm
from pykolm import _core
from pykolm.engine.core import AUTO_SKIN_START
from reference import last_step_velocities, rebuild_steps


def next_skin(skin, lived):
    """The rule, written out (lived: the stale list's steps, as the core
    counts them: its age T accumulated step by step, over dt)."""
    s = math.sqrt(_core.SKIN_COST_RATIO * skin / lived) if lived >= 1.0 else 2.0 * skin
    return min(max(min(s, 2.0 * skin), _core.SKIN_MIN), _core.SKIN_MAX)


def free_disks(amplitude, L=40.0, N=20, R=0.5, dt=0.1):
    """Free disks on rows 2 apart, carried by a Kolmogorov flow only: the list
    criterion grows by exactly sigma_max A q dt per step (no non-affine
    motion), so when each list goes stale and which skin comes next follow
    from the rule alone."""
    rng = np.random.default_rng(21)
    pos = np.column_stack([rng.uniform(0, L, N), (np.arange(N) + 0.5) * L / N])
    flow = pykolm.KolmogorovFlow(amplitude, 1)
    sim = pykolm.Simulation(pykolm.State(pos, np.full(N, R), L), flow, dt=dt, skin="auto")
    return sim, 2 * R, abs(amplitude * flow.wavenumber(L))


def expected_schedule(steps, dt, sigma_max, gradient):
    """(step, skin after the rebuild) of every rebuild: the list built with
    skin s goes stale at the first step whose age T (accumulated by dt)
    has sigma_max A q T >= s (in the core's order of operations)."""
    out, skin, age = [], AUTO_SKIN_START, 0.0
    for step in range(steps):
        if sigma_max * (age * gradient) >= skin:
            skin = next_skin(skin, age / dt)
            out.append((step, skin))
            age = 0.0
        age += dt
    return out


@pytest.mark.parametrize("amplitude,steps", [(0.05, 1500), (3.0, 60)],
                         ids=["settles", "grows_to_the_cap"])
def test_rebuilds_and_skins_follow_the_rule(amplitude, steps):
    """A = 0.05: the list lives ~130 steps at the start skin, and the rule
    settles at sqrt(ratio sigma_max A q dt) ~ 0.13 (ballistic growth: the
    lifetime scales with the skin). A = 3: the rule asks for more than
    double at each rebuild and is held to 2 skin, then to SKIN_MAX."""
    sim, sigma_max, gradient = free_disks(amplitude)
    got = rebuild_steps(sim, steps)
    want = expected_schedule(steps, sim.dt, sigma_max, gradient)
    assert [s for s, _ in got] == [s for s, _ in want]
    assert np.allclose([k for _, k in got], [k for _, k in want], rtol=1e-13, atol=0)
    assert len(got) >= 5
    if amplitude > 1:
        assert got[0][1] == 2 * AUTO_SKIN_START
        assert _core.SKIN_MAX in [k for _, k in got]
    else:
        per_step = sigma_max * gradient * sim.dt
        assert got[-1][1] == pytest.approx(math.sqrt(_core.SKIN_COST_RATIO * per_step), rel=0.02)
    assert sim.contacts().n_contacts == 0


def test_a_slow_flow_takes_the_smallest_skin():
    """A list that lives ~64000 steps asks for a skin of ~0.006: SKIN_MIN."""
    sim, sigma_max, gradient = free_disks(1e-4)
    first = math.ceil(AUTO_SKIN_START / (sigma_max * gradient * sim.dt))
    sim.run(first + 10)
    assert sim.n_rebuilds == 2   # the build at creation and the one the flow forced
    assert sim._engine.list_skin == _core.SKIN_MIN


@pytest.fixture(scope="module")
def relaxed():
    return pykolm.fire_minimize(pykolm.random_packing(500, 0.82, seed=22)).state


@pytest.mark.parametrize("flow", [pykolm.KolmogorovFlow(0.05, 1), pykolm.SimpleShear(0.01)],
                         ids=["kolmogorov", "shear"])
def test_the_skin_changes_the_speed_never_the_trajectory(relaxed, flow):
    """A relaxed packing under a strong flow (tens of rebuilds): the adaptive
    skin moves away from its start, so the lists differ from those of a fixed
    skin, and every position and velocity is the same bit for bit. (Sums over
    disks, such as the sampler's bins, go in the storage order the rebuilds
    set, and agree to rounding.)"""
    st = relaxed
    auto = pykolm.Simulation(st, flow, dt=0.1, skin="auto").run(600)
    fixed = pykolm.Simulation(st, flow, dt=0.1, skin=0.3).run(600)
    assert auto._engine.list_skin not in (AUTO_SKIN_START, 0.3)
    assert auto._engine.list_size != fixed._engine.list_size
    assert np.array_equal(auto.state.positions, fixed.state.positions)
    assert np.array_equal(last_step_velocities(auto), last_step_velocities(fixed))


def test_fire_takes_its_own_fixed_skin_for_auto(monkeypatch):
    """FIRE's lists have FIRE_SKIN when asked for "auto" (its results do not
    depend on the skin, so the engine it used is looked at)."""
    from pykolm.engine import minimize
    engines = []

    def recording(*args, **kwargs):
        engines.append(pykolm.engine.core.make_engine(*args, **kwargs))
        return engines[-1]

    monkeypatch.setattr(minimize, "make_engine", recording)
    pykolm.fire_minimize(pykolm.random_packing(300, 0.84, seed=23), skin="auto")
    assert [e.list_skin for e in engines] == [minimize.FIRE_SKIN]
    assert engines[0].builds > 1   # FIRE rebuilt its list, with that skin
