"""Bad input to the flows and the Simulation: each raises ValueError or
TypeError whose message names the parameter and the value. (random_packing,
State and fire_minimize inputs: test_packing.py, test_state.py, test_fire.py.)"""
import re

import numpy as np
import pytest

import pykolm
from pykolm import _core


def named(name, value):
    return rf"{re.escape(name)}={re.escape(repr(value))} is invalid"


@pytest.fixture(scope="module")
def state():
    return pykolm.random_packing(20, 0.5, seed=0)


# ------------------------------------------------------------------ flows

@pytest.mark.parametrize("mode,exc", [(0, ValueError), (-1, ValueError), (1.5, TypeError),
                                      (True, TypeError), ("2", TypeError), (None, TypeError)])
def test_kolmogorov_bad_mode(mode, exc):
    with pytest.raises(exc, match=named("mode", mode)):
        pykolm.KolmogorovFlow(0.01, mode)


@pytest.mark.parametrize("amp,exc", [(-0.01, ValueError), (-1, ValueError), (np.nan, ValueError),
                                     (np.inf, ValueError), (True, TypeError), ("0.1", TypeError)])
def test_kolmogorov_bad_amplitude(amp, exc):
    with pytest.raises(exc, match=named("amplitude", amp)):
        pykolm.KolmogorovFlow(amp, 1)


@pytest.mark.parametrize("rate,exc", [(-1e-3, ValueError), (-1, ValueError), (np.nan, ValueError),
                                      (np.inf, ValueError), (False, TypeError), ("1e-3", TypeError)])
def test_shear_bad_rate(rate, exc):
    with pytest.raises(exc, match=named("rate", rate)):
        pykolm.SimpleShear(rate)


def test_good_flows_and_fields():
    L = 12.0
    y = np.linspace(0, L, 7, endpoint=False)
    k = pykolm.KolmogorovFlow(0.2, np.int64(3))
    assert k.mode == 3 and isinstance(k.mode, int)
    np.testing.assert_allclose(k.velocity(y, L), 0.2 * np.sin(2 * np.pi * 3 * y / L),
                               rtol=0, atol=1e-14)
    assert k.wavenumber(L) == pytest.approx(2 * np.pi * 3 / L, rel=1e-15)
    assert pykolm.KolmogorovFlow(0, 1).amplitude == 0.0
    s = pykolm.SimpleShear(0.01)
    np.testing.assert_allclose(s.velocity(y, L), 0.01 * y, rtol=1e-15)
    assert pykolm.SimpleShear(0).rate == 0.0
    np.testing.assert_array_equal(pykolm.NoFlow().velocity(y, L), 0 * y)


# ------------------------------------------------------------- Simulation

@pytest.mark.parametrize("dt,exc", [(0.0, ValueError), (-0.1, ValueError), (0, ValueError),
                                    (np.nan, ValueError), (np.inf, ValueError),
                                    ("0.1", TypeError), (None, TypeError)])
def test_simulation_bad_dt(state, dt, exc):
    with pytest.raises(exc, match=named("dt", dt)):
        pykolm.Simulation(state, pykolm.NoFlow(), dt=dt)


@pytest.mark.parametrize("flow", ["shear", 0.01, pykolm.KolmogorovFlow, object(),
                                  lambda y: y])
def test_simulation_bad_flow(state, flow):
    with pytest.raises(TypeError, match=r"(?s)flow=.* is invalid: expected NoFlow, KolmogorovFlow or SimpleShear"):
        pykolm.Simulation(state, flow)


def test_simulation_bad_state():
    with pytest.raises(TypeError, match=r"(?s)state=.* is invalid: expected a pykolm.State"):
        pykolm.Simulation(np.zeros((4, 2)), pykolm.NoFlow())


@pytest.mark.parametrize("name,value,exc", [("skin", np.nan, ValueError),
                                            ("skin", [0.3], TypeError),
                                            ("max_step", 0.0, ValueError),
                                            ("max_step", -1.0, ValueError),
                                            ("max_step", "1", TypeError)])
def test_simulation_bad_options(state, name, value, exc):
    with pytest.raises(exc, match=named(name, value)):
        pykolm.Simulation(state, pykolm.NoFlow(), **{name: value})


@pytest.mark.parametrize("skin", ["fast", 0.0, -0.3, np.nan])
def test_bad_skin_names_what_is_accepted(state, skin):
    with pytest.raises(ValueError, match=named("skin", skin) + r": expected 'auto' or a finite number > 0"):
        pykolm.Simulation(state, skin=skin)


@pytest.mark.parametrize("steps,exc", [(-1, ValueError), (1.5, TypeError), ("10", TypeError),
                                       (True, TypeError)])
def test_run_bad_steps(state, steps, exc):
    sim = pykolm.Simulation(state, pykolm.NoFlow())
    with pytest.raises(exc, match=named("steps", steps)):
        sim.run(steps)
    assert sim.step == 0


@pytest.mark.parametrize("every,exc", [(0, ValueError), (-5, ValueError), (2.0, TypeError)])
def test_run_bad_every(state, every, exc):
    sim = pykolm.Simulation(state, pykolm.NoFlow())
    with pytest.raises(exc, match=named("every", every)):
        sim.run(10, every=every)


def test_run_zero_steps_is_a_no_op(state):
    sim = pykolm.Simulation(state, pykolm.KolmogorovFlow(0.1))
    sim.run(0)
    assert sim.step == 0 and sim.time == 0.0
    np.testing.assert_array_equal(sim.state.positions, state.positions)


def test_contact_forces_bad_state():
    with pytest.raises(TypeError, match=r"(?s)state=.* is invalid"):
        pykolm.contact_forces([[0.0, 0.0]])


@pytest.mark.parametrize("skin", [0.0, -1.0, np.nan])
def test_contact_forces_bad_skin(state, skin):
    with pytest.raises(ValueError, match=r"skin=.* is invalid"):
        pykolm.contact_forces(state, skin=skin)


def test_dt_whose_advection_exceeds_a_quarter_box_is_refused():
    state = pykolm.random_packing(100, 0.5, seed=0)
    with pytest.raises(ValueError, match=r"dt=100\.0 is invalid for this flow"):
        pykolm.Simulation(state, pykolm.SimpleShear(0.1), dt=100.0)
    with pytest.raises(ValueError, match=r"dt=1000\.0 is invalid for this flow"):
        pykolm.Simulation(state, pykolm.KolmogorovFlow(0.01 * state.L, 1), dt=1000.0)


def test_shear_dt_at_a_quarter_strain_is_refused_where_the_core_refuses_it():
    """rate dt just above 1/4 while rate L dt rounds to L/4: the dt setter tested the
    latter and accepted a dt that the core refused at the first step."""
    L, rate, dt = 669.1215357097013, 0.8333333333333335, 0.3
    assert rate * dt > 0.25 and not rate * L * dt > L / 4
    pos = np.column_stack([np.linspace(0, L, 50, endpoint=False)] * 2)
    state = pykolm.State(pos, np.full(50, 0.5), L)
    with pytest.raises(ValueError, match=r"dt=0\.3 is invalid for this flow"):
        pykolm.Simulation(state, pykolm.SimpleShear(rate), dt=dt)
    sim = pykolm.Simulation(state, pykolm.SimpleShear(rate), dt=np.nextafter(dt, 0))
    sim.run(1)  # the largest dt the setter accepts is one the core runs


@pytest.mark.parametrize("status", range(-7, 0))
def test_only_step_statuses_advise_a_smaller_dt(status):
    """Simulation.run's advice (reduce dt) follows a step too large or a blow-up
    only, not a sampler's refused argument."""
    with pytest.raises(Exception) as info:
        _core.raise_on_status(status, "a run", step_detail="reduce dt")
    message = str(info.value)
    assert "in a run" in message
    assert ("reduce dt" in message) == (status in _core.STEP_STATUSES)


def test_run_refuses_a_sampler_of_another_box(state):
    sim = pykolm.Simulation(state, pykolm.KolmogorovFlow(0.1))
    other = _core.BinSampler(8, 1.5 * sim.L, 4)
    with pytest.raises(ValueError, match=r"sampler\.L=.* is not accepted: .* L="):
        sim.run(5, sampler=other, every=1)
    assert sim.step == 0
    with pytest.raises(ValueError, match=r"sampler\.L=.* is not accepted: .* L="):
        other.sample(sim._engine)  # a direct sample: the same check
    with pytest.raises(TypeError, match=r"sampler='bins' is not accepted"):
        sim.run(5, sampler="bins")


@pytest.mark.parametrize("name,args", [("dt", (0.01, 0.1, -1.0)), ("dt", (0.01, 0.1, np.inf)),
                                       ("amplitude", (np.nan, 0.1, 0.1)),
                                       ("q", (0.01, np.inf, 0.1))])
def test_engine_set_run_bad_input(state, name, args):
    engine = pykolm.Simulation(state)._engine
    value = dict(zip(("amplitude", "q", "dt"), args))[name]
    with pytest.raises(ValueError, match=named(name, value)):
        engine.set_run(pykolm._core.FLOW_KOLMOGOROV, *args)
