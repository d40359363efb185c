"""The imposed flows' rules where flow and box meet: a Kolmogorov wavelength
L / n of at least two disk diameters (pykolm.engine.flows.check_wavelength, the rule
of the API and of the run config)."""
import re

import pytest

import pykolm
from pykolm.engine.flows import MIN_WAVELENGTH, check_wavelength


def test_short_wavelength_is_refused_where_flow_meets_box():
    st = pykolm.random_packing(64, 0.82, seed=1)      # L = 7.94
    flow = pykolm.KolmogorovFlow(1e-3, 10 ** 6)          # a flow alone has no wavelength
    with pytest.raises(ValueError, match=re.escape(
            f"mode=1000000 is invalid for L={st.L:.6g}: the wavelength L/mode = {st.L / 10 ** 6:.3g} d0 "
            "is shorter than two disk diameters (2 d0): expected mode <= 3")):
        pykolm.Simulation(st, flow, dt=0.1)


def test_wavelength_of_two_diameters_is_accepted():
    st = pykolm.random_packing(64, 0.82, seed=1)
    mode = int(st.L // MIN_WAVELENGTH)
    assert MIN_WAVELENGTH == 2.0 and mode == 3
    sim = pykolm.Simulation(st, pykolm.KolmogorovFlow(1e-3, mode), dt=0.1)
    sim.run(2)
    with pytest.raises(ValueError, match=r"mode=4 is invalid"):
        pykolm.Simulation(st, pykolm.KolmogorovFlow(1e-3, mode + 1), dt=0.1)


@pytest.mark.parametrize("L,mode,ok", [(4.0, 2, True), (4.0, 3, False), (3.999999, 2, False),
                                       (1e9, 5 * 10 ** 8, True), (1e9, 5 * 10 ** 8 + 1, False)])
def test_check_wavelength(L, mode, ok):
    if ok:
        assert check_wavelength(mode, L) is None
    else:
        with pytest.raises(ValueError, match=rf"mode={mode} is invalid for L="):
            check_wavelength(mode, L)
