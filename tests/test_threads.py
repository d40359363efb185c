"""Thread-count independence: 1 vs 2 OpenMP threads (pykolm.set_num_threads).
Each disk's force is summed in a fixed (tag) order and reductions go by fixed
chunks, so single evaluations agree to 1e-12 and whole runs bit for bit.
Systems are above the core's serial threshold (PK_PARALLEL_MIN = 4096 disks)
so the parallel code paths really run."""
import numpy as np
import pytest

import pykolm
from reference import all_pairs, last_step_velocities


@pytest.fixture(autouse=True)
def need_openmp():
    if not pykolm.have_openmp():
        pytest.skip("pykolm was built without OpenMP: one thread only")


def with_threads(n, fn):
    pykolm.set_num_threads(n)
    assert pykolm.get_num_threads() == n
    return fn()


def test_set_and_restore(restore_threads):
    pykolm.set_num_threads(1)
    assert pykolm.get_num_threads() == 1
    pykolm.set_num_threads(2)
    assert pykolm.get_num_threads() == 2


@pytest.mark.parametrize("bad", [0, -2])
def test_bad_thread_count(bad, restore_threads):
    before = pykolm.get_num_threads()
    with pytest.raises(ValueError, match=rf"n_threads={bad} is invalid"):
        pykolm.set_num_threads(bad)
    assert pykolm.get_num_threads() == before


@pytest.mark.parametrize("offset_frac", [0.0, 0.3])
def test_single_evaluation_agrees(offset_frac, restore_threads):
    base = pykolm.random_packing(5000, 0.9, seed=1)
    st = pykolm.State(base.positions, base.radii, base.L, offset_frac * base.L)
    c1 = with_threads(1, lambda: pykolm.contact_forces(st))
    c2 = with_threads(2, lambda: pykolm.contact_forces(st))
    scale = np.abs(c1.forces).max()
    assert np.max(np.abs(c1.forces - c2.forces)) <= 1e-12 * scale
    assert c2.energy == pytest.approx(c1.energy, rel=1e-12)
    assert c1.n_contacts == c2.n_contacts
    assert np.max(np.abs(c1.stress - c2.stress)) <= 1e-12 * np.abs(c1.stress).max()
    if offset_frac == 0.0:
        return
    # and both are right (brute force on every 25th disk)
    rows = np.arange(0, len(st.radii), 25)
    f = all_pairs(st.positions, st.radii, st.L, st.shear_offset, rows=rows)[0][rows]
    assert np.abs(f).max() > 0
    assert np.max(np.abs(c2.forces[rows] - f)) <= 1e-12 * np.abs(f).max()


@pytest.mark.parametrize("flow", [pykolm.KolmogorovFlow(0.05, 1), pykolm.SimpleShear(0.01)],
                         ids=["kolmogorov", "shear"])
def test_whole_run_bit_identical(flow, restore_threads):
    st = pykolm.random_packing(5000, 0.84, seed=2)

    def run():
        sim = pykolm.Simulation(st, flow, dt=0.1)
        sampler = pykolm._core.BinSampler(37, sim.L, 60)   # 2 chunks of disks
        sim.run(500, sampler=sampler, every=10)
        return sim, sampler

    a, sampler_a = with_threads(1, run)
    b, sampler_b = with_threads(2, run)
    assert a.n_rebuilds == b.n_rebuilds and a.n_rebuilds > 1
    bins_a, n_a, series_a, _ = sampler_a.read()
    bins_b, n_b, series_b, _ = sampler_b.read()
    assert n_a == n_b == 50
    assert np.array_equal(bins_a, bins_b) and np.array_equal(series_a, series_b)
    assert np.array_equal(a.state.positions, b.state.positions)
    assert np.array_equal(last_step_velocities(a), last_step_velocities(b))
    assert a.state.shear_offset == b.state.shear_offset
    ca, cb = a.contacts(), b.contacts()
    assert np.array_equal(ca.forces, cb.forces)
    assert ca.energy == cb.energy and np.array_equal(ca.stress, cb.stress)


def test_fire_bit_identical_across_threads(restore_threads):
    """FIRE's reductions (F.v, |F|^2, |v|^2) also go by fixed chunks."""
    st = pykolm.random_packing(5000, 0.86, seed=3)
    a = with_threads(1, lambda: pykolm.fire_minimize(st, max_steps=300))
    b = with_threads(2, lambda: pykolm.fire_minimize(st, max_steps=300))
    assert a.steps == b.steps
    assert np.array_equal(a.state.positions, b.state.positions)
    assert a.energy == b.energy and a.max_force == b.max_force


def test_more_threads_than_cores_warns(restore_threads):
    """Threads beyond the cores share them: every step waits for the slowest
    (290x slower at 1000 threads on 2 cores)."""
    import os
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    with pytest.warns(RuntimeWarning, match=rf"n_threads={cores + 1} exceeds the {cores} cores"):
        pykolm.set_num_threads(cores + 1)
    assert pykolm.get_num_threads() == cores + 1
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pykolm.set_num_threads(cores)
