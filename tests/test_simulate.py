"""Overdamped dynamics (pykolm.Simulation) against the numpy Euler step of
tests/reference.py, exact trajectories without contacts (periodic and
Lees-Edwards boundaries), blow-up detection, no missed contacts over 10^4
steps, reproducibility and checkpoint identity."""
import io

import numpy as np
import pytest

import pykolm
from pykolm import _core
from reference import (all_pairs, assert_close_rel, euler_step, last_step_velocities, le_wrap,
                       rebuild_steps, ux_of)

DL, DS = 2.8 / 2.4, 2.0 / 2.4


# ------------------------------------------------------ independent helpers

def le_min_image(d, L, off):
    d = np.array(d, dtype=float)
    iy = np.round(d[..., 1] / L)
    d[..., 1] -= iy * L
    d[..., 0] -= iy * off
    d[..., 0] -= L * np.round(d[..., 0] / L)
    return d


def wrap_offset(off, L):
    return off - L * np.floor(off / L + 0.5)


def reference_step(state, flow, dt):
    """(wrapped new positions, v, new offset) from tests/reference.euler_step."""
    L, off = state.L, state.shear_offset
    new, v = euler_step(state.positions, state.radii, L, ux_of(flow, L), dt, off)
    rate = flow.rate if isinstance(flow, pykolm.SimpleShear) else 0.0
    off_new = wrap_offset(off + rate * L * dt, L)
    return le_wrap(new, L, off_new), v, off_new


def current_velocities(state, flow):
    """v = u + F of a configuration, forces by brute force over all pairs."""
    v = all_pairs(state.positions, state.radii, state.L, state.shear_offset)[0]
    v[:, 0] += ux_of(flow, state.L)(state.positions[:, 1])
    return v


def assert_same_offset(got, want, L, tol):
    """Offsets equal modulo L (x = L/2 - tiny and -L/2 + tiny are neighbours)."""
    d = wrap_offset(got - want, L)
    assert abs(d) <= tol, f"offset {got!r} != {want!r} (mod L={L})"


def assert_positions_close(got, want, L, off, tol):
    d = le_min_image(np.asarray(got) - np.asarray(want), L, off)
    err = np.max(np.abs(d))
    assert err <= tol, f"position error {err:.3e} > {tol:.3e}"


FLOWS = [pykolm.NoFlow(), pykolm.KolmogorovFlow(0.05, 1), pykolm.KolmogorovFlow(0.2, 3),
         pykolm.SimpleShear(0.01), pykolm.SimpleShear(0.1)]
FLOW_IDS = ["none", "kolmogorov-n1", "kolmogorov-n3", "shear", "shear-fast"]


# -------------------------------------------------- one step == numpy Euler

@pytest.mark.parametrize("flow", FLOWS, ids=FLOW_IDS)
@pytest.mark.parametrize("offset_frac", [0.0, 0.35])
def test_one_step_equals_reference_euler(flow, offset_frac):
    base = pykolm.random_packing(300, 0.85, seed=9)
    st = pykolm.State(base.positions, base.radii, base.L, offset_frac * base.L)
    dt = 0.1
    sim = pykolm.Simulation(st, flow, dt=dt)
    # velocities of the current configuration, before and after the step
    assert_close_rel(sim.velocities, current_velocities(st, flow), 1e-12, "initial velocities")
    sim.run(1)
    want, v, off = reference_step(st, flow, dt)
    assert sim.step == 1 and sim.time == pytest.approx(dt, rel=1e-15)
    assert_same_offset(sim.state.shear_offset, off, st.L, 1e-13 * st.L)
    assert -st.L / 2 <= sim.state.shear_offset < st.L / 2
    assert_close_rel(last_step_velocities(sim), v, 1e-12, "the step's velocities")
    assert_close_rel(sim.velocities, current_velocities(sim.state, flow), 1e-12, "velocities")
    assert np.abs(sim.velocities - v).max() > 1e-6 * np.abs(v).max()  # not the step's
    tol = 1e-12 * dt * np.max(np.abs(v)) + 4 * np.spacing(st.L)
    assert_positions_close(sim.state.positions, want, st.L, off, tol)
    assert np.array_equal(sim.state.radii, st.radii)


@pytest.mark.parametrize("flow", FLOWS[1:4], ids=FLOW_IDS[1:4])
def test_twenty_steps_follow_reference(flow):
    base = pykolm.random_packing(200, 0.86, seed=12)
    st = pykolm.State(base.positions, base.radii, base.L, -0.2 * base.L)
    sim = pykolm.Simulation(st, flow, dt=0.1)
    sim.run(20)
    ref = st
    for _ in range(20):
        pos, v, off = reference_step(ref, flow, 0.1)
        ref = pykolm.State(pos, ref.radii, ref.L, off)
    assert_same_offset(sim.state.shear_offset, ref.shear_offset, st.L, 1e-12 * st.L)
    assert_positions_close(sim.state.positions, ref.positions, st.L, ref.shear_offset, 1e-11)
    assert_close_rel(last_step_velocities(sim), v, 1e-10, "the last step's velocities")
    assert_close_rel(sim.velocities, current_velocities(sim.state, flow), 1e-12, "velocities")
    assert sim.time == pytest.approx(2.0, rel=1e-14)


def test_strain_and_time():
    st = pykolm.random_packing(50, 0.5, seed=1)
    for flow, rate in ((pykolm.KolmogorovFlow(0.05, 2), 0.05), (pykolm.SimpleShear(0.02), 0.02),
                       (pykolm.NoFlow(), 0.0)):
        sim = pykolm.Simulation(st, flow, dt=0.05)
        sim.run(40)
        assert sim.step == 40
        assert sim.time == pytest.approx(2.0, rel=1e-14)
        assert sim.strain == pytest.approx(rate * 2.0, rel=1e-14, abs=0)


def test_time_goes_on_across_a_change_of_dt():
    """Following the StepTooLargeError advice on the same object: time (and the
    strain) count each step with the dt it was taken with, also through a
    checkpoint (time = step * dt would rewind it at a smaller dt)."""
    flow = pykolm.SimpleShear(0.01)
    sim = pykolm.Simulation(pykolm.random_packing(100, 0.5, seed=1), flow, dt=0.1).run(5)
    sim.dt = 0.025
    sim.run(8)
    assert sim.time == pytest.approx(0.5 + 0.2, rel=1e-15)
    assert sim.strain == pytest.approx(0.01 * 0.7, rel=1e-15)
    # the offset the core advanced step by step agrees with the strain
    assert sim.state.shear_offset == pytest.approx(sim.strain * sim.L, rel=1e-12)
    resumed = pykolm.Simulation.from_checkpoint(sim.checkpoint(), flow)
    assert resumed.dt == 0.025 and resumed.time == sim.time
    resumed.run(4)
    assert resumed.time == pytest.approx(0.8, rel=1e-15)
    with pytest.raises(ValueError, match=r"dt=-1 is invalid"):
        sim.dt = -1


def test_simulation_does_not_modify_input_and_flow_default():
    st = pykolm.random_packing(100, 0.85, seed=2)
    pos = st.positions.copy()
    sim = pykolm.Simulation(st)          # NoFlow by default
    sim.run(10)
    assert np.array_equal(st.positions, pos)
    assert isinstance(sim.flow, pykolm.NoFlow) and sim.strain == 0.0


# ------------------------------------------- no contacts: exact trajectories

def rows(N, L, seed=0):
    """Disks on N horizontal rows spaced L/N > d_L apart: never in contact
    when nothing moves them vertically."""
    rng = np.random.default_rng(seed)
    y = (np.arange(N) + 0.5) * L / N
    x = rng.uniform(0, L, N)
    x[0] = L - 1e-3   # starts at the right edge: crosses x = L at once
    return np.column_stack([x, y])


@pytest.mark.parametrize("mode", [1, 3])
def test_dilute_kolmogorov_follows_flow(mode):
    N = 10
    L = pykolm.box_length(N, 0.01)
    assert L / N > DL
    pos = rows(N, L)
    radii = np.where(np.arange(N) < N // 2, DL / 2, DS / 2)
    A, dt, steps = 0.5, 0.1, 2000
    flow = pykolm.KolmogorovFlow(A, mode)
    sim = pykolm.Simulation(pykolm.State(pos, radii, L), flow, dt=dt)
    sim.run(steps)
    t = steps * dt
    q = 2 * np.pi * mode / L
    exact = np.column_stack([np.mod(pos[:, 0] + A * np.sin(q * pos[:, 1]) * t, L), pos[:, 1]])
    assert_positions_close(sim.state.positions, exact, L, 0.0, 1e-10)
    assert np.array_equal(sim.state.positions[:, 1], pos[:, 1])
    u = A * np.sin(q * pos[:, 1])
    np.testing.assert_allclose(sim.velocities, np.column_stack([u, 0 * u]), rtol=0, atol=1e-15)
    assert sim.contacts().n_contacts == 0
    assert sim.strain == pytest.approx(A * t, rel=1e-14)
    assert np.max(np.abs(u)) * t > 2 * L   # the disks did cross the box, several times


def test_dilute_shear_follows_flow_with_offset():
    N = 10
    L = pykolm.box_length(N, 0.01)
    pos = rows(N, L, seed=1)
    radii = np.full(N, DL / 2)
    rate, dt, steps, off0 = 0.01, 0.1, 3000, 0.2 * L
    sim = pykolm.Simulation(pykolm.State(pos, radii, L, off0), pykolm.SimpleShear(rate), dt=dt)
    sim.run(steps)
    t = steps * dt
    exact_off = wrap_offset(off0 + rate * L * t, L)
    assert rate * L * t > 2 * L                   # the offset wrapped at least twice
    assert -L / 2 <= sim.state.shear_offset < L / 2
    assert_same_offset(sim.state.shear_offset, exact_off, L, 1e-10)
    exact = np.column_stack([np.mod(pos[:, 0] + rate * pos[:, 1] * t, L), pos[:, 1]])
    assert_positions_close(sim.state.positions, exact, L, exact_off, 1e-10)
    np.testing.assert_allclose(sim.velocities[:, 0], rate * pos[:, 1], rtol=1e-15, atol=0)
    assert np.all(sim.velocities[:, 1] == 0)
    assert sim.strain == pytest.approx(rate * t, rel=1e-14)


def test_lees_edwards_crossing_is_consistent():
    """Pairs pushed apart across the top and the bottom edge under shear.

    Reference: unwrapped positions integrated with u = rate * y (valid for
    every y under Lees-Edwards), forces from the brute-force reference on the
    wrapped copy, offset(t) = off0 + rate L t. At every step the engine's
    wrapped positions equal the wrapped reference, and the Lees-Edwards
    minimum-image separation of each pair equals the (continuous) unwrapped
    separation, including the steps where a disk re-enters at the other edge."""
    L, off0, rate, dt, steps = 10.0, 0.3, 0.05, 0.1, 300
    pos = np.array([[5.0, 9.85], [5.2, 9.15],    # a pushed up through y = L
                    [2.0, 0.15], [2.2, 0.85]])   # c pushed down through y = 0
    radii = np.full(4, DL / 2)
    sim = pykolm.Simulation(pykolm.State(pos, radii, L, off0), pykolm.SimpleShear(rate), dt=dt)
    pu = pos.copy()
    off = off0
    crossed_top = crossed_bottom = False
    prev = sim.state.positions
    for k in range(steps):
        f = all_pairs(le_wrap(pu, L, off), radii, L, wrap_offset(off, L))[0]
        v = f.copy()
        v[:, 0] += rate * pu[:, 1]
        pu = pu + dt * v
        off = off + rate * L * dt
        sim.run(1)
        cur = sim.state.positions
        offw = wrap_offset(off, L)
        assert_same_offset(sim.state.shear_offset, offw, L, 1e-12)
        assert_positions_close(cur, le_wrap(pu, L, offw), L, offw, 1e-11)
        for i, j in ((0, 1), (2, 3)):
            sep = le_min_image(cur[i] - cur[j], L, sim.state.shear_offset)
            np.testing.assert_allclose(sep, pu[i] - pu[j], rtol=0, atol=1e-11)
        crossed_top |= bool(prev[0, 1] > L / 2 and cur[0, 1] < L / 2)
        crossed_bottom |= bool(prev[2, 1] < L / 2 and cur[2, 1] > L / 2)
        prev = cur
    assert crossed_top and crossed_bottom
    assert pu[0, 1] > L and pu[2, 1] < 0


def test_fast_shear_is_not_mistaken_for_blow_up():
    """No contacts, shear rate with rate * L * dt (the affine displacement of
    the top row per step) larger than the smallest radius: the motion is the
    exact affine flow and is stable, so the run must go on. Only the
    non-affine part of a step (v - u) can carry a disk through a contact."""
    N = 10
    L = pykolm.box_length(N, 0.01)
    pos = rows(N, L, seed=2)
    radii = np.full(N, DS / 2)
    rate, dt, steps = 0.5, 0.1, 200
    assert rate * (L - L / N) * dt > 2 * DS / 2
    sim = pykolm.Simulation(pykolm.State(pos, radii, L), pykolm.SimpleShear(rate), dt=dt)
    sim.run(steps)
    t = steps * dt
    exact = np.column_stack([np.mod(pos[:, 0] + rate * pos[:, 1] * t, L), pos[:, 1]])
    off = wrap_offset(rate * L * t, L)
    assert_same_offset(sim.state.shear_offset, off, L, 1e-10)
    assert_positions_close(sim.state.positions, exact, L, off, 1e-10)


# ---------------------------------------------------------------- blow-up

def test_huge_dt_raises_step_too_large():
    st = pykolm.random_packing(256, 0.95, seed=0)
    sim = pykolm.Simulation(st, pykolm.KolmogorovFlow(0.01), dt=50.0)
    with pytest.raises(pykolm.StepTooLargeError, match=r"dt=50\.0"):
        sim.run(10)
    assert issubclass(pykolm.StepTooLargeError, RuntimeError)
    # the last good state is kept
    assert sim.step == 0
    assert np.all(np.isfinite(sim.state.positions))
    np.testing.assert_array_equal(sim.state.positions, st.positions)


def test_max_step_limit_named_in_message():
    st = pykolm.random_packing(256, 0.9, seed=0)
    sim = pykolm.Simulation(st, dt=0.1, max_step=1e-6)
    with pytest.raises(pykolm.StepTooLargeError, match=r"max_step=1e-06.*dt=0\.1"):
        sim.run(5)


def test_unrelaxed_random_packing_runs_at_dt_01():
    st = pykolm.random_packing(1000, 0.82, seed=4)
    u0 = pykolm.contact_forces(st).energy
    for flow in (pykolm.NoFlow(), pykolm.KolmogorovFlow(0.05, 1), pykolm.SimpleShear(0.01)):
        sim = pykolm.Simulation(st, flow, dt=0.1)
        sim.run(500)
        assert sim.step == 500
        assert sim.n_rebuilds > 1
        assert np.all(np.isfinite(sim.state.positions))
        c = sim.contacts()
        assert c.energy < 1e-2 * u0
        f, u, nc, _ = all_pairs(sim.state.positions, st.radii, st.L, sim.state.shear_offset)
        assert c.n_contacts == nc
        assert_close_rel(c.forces, f, 1e-12, "forces")


# ------------------------------------------- no missed contacts over 10^4 steps

@pytest.mark.parametrize("flow", [pykolm.KolmogorovFlow(0.05, 1), pykolm.SimpleShear(0.005)],
                         ids=["kolmogorov", "shear"])
def test_no_missed_contacts_over_ten_thousand_steps(flow):
    """Every 2500 steps: contacts equal brute force, and the last step of the
    chunk (taken by the fused dynamics kernel on its neighbour list) equals
    the reference Euler step from the configuration before it."""
    st = pykolm.random_packing(500, 0.84, seed=6)
    sim = pykolm.Simulation(st, flow, dt=0.1)
    rebuilds = []
    for chunk in range(4):
        sim.run(2499)
        before = sim.state
        sim.run(1)
        want, v, off = reference_step(before, flow, 0.1)
        assert_close_rel(last_step_velocities(sim), v, 1e-12, f"velocities, chunk {chunk}")
        assert_positions_close(sim.state.positions, want, st.L, off,
                               1e-12 * 0.1 * np.max(np.abs(v)) + 4 * np.spacing(st.L))
        now = sim.state
        c = sim.contacts()
        f, u, nc, s = all_pairs(now.positions, now.radii, now.L, now.shear_offset)
        assert c.n_contacts == nc, f"chunk {chunk}"
        assert_close_rel(c.forces, f, 1e-12, f"forces, chunk {chunk}")
        assert c.energy == pytest.approx(u, rel=1e-12)
        assert_close_rel(c.stress, s, 1e-12, f"stress, chunk {chunk}")
        rebuilds.append(sim.n_rebuilds)
    assert sim.step == 10_000
    assert rebuilds[-1] > rebuilds[0] + 10       # the list was rebuilt during the run
    if isinstance(flow, pykolm.SimpleShear):
        assert flow.rate * st.L * sim.time > st.L  # the offset went once round the box


# ----------------------------------------------------- reproducibility

@pytest.mark.parametrize("flow", [pykolm.KolmogorovFlow(0.05, 2), pykolm.SimpleShear(0.01)],
                         ids=["kolmogorov", "shear"])
def test_identical_runs_bit_identical(flow):
    st = pykolm.random_packing(500, 0.84, seed=3)
    a = pykolm.Simulation(st, flow, dt=0.1).run(1000)
    b = pykolm.Simulation(pykolm.random_packing(500, 0.84, seed=3), flow, dt=0.1).run(1000)
    assert np.array_equal(a.state.positions, b.state.positions)
    assert np.array_equal(a.velocities, b.velocities)
    assert a.state.shear_offset == b.state.shear_offset
    # chunking does not matter either
    c = pykolm.Simulation(st, flow, dt=0.1)
    for n in (1, 9, 90, 400, 500):
        c.run(n)
    assert np.array_equal(a.state.positions, c.state.positions)
    assert np.array_equal(a.velocities, c.velocities)


@pytest.mark.parametrize("flow", [pykolm.KolmogorovFlow(0.05, 1), pykolm.SimpleShear(0.01)],
                         ids=["kolmogorov", "shear"])
def test_contacts_between_runs_rebuild_nothing_a_run_would_keep(flow):
    """contacts() judges the list as the next step of a run would (the flow's
    advection since the build taken off the displacements): a run
    interrupted by it rebuilds at the same steps with the same skins, so its
    samples are the same bits (sums follow the storage order that rebuilds
    set), and the contacts it returns are brute force's."""
    st = pykolm.random_packing(400, 0.84, seed=8)
    whole = pykolm.Simulation(st, flow, dt=0.1)
    whole_bins = _core.BinSampler(20, st.L, 200)
    whole.run(1000, sampler=whole_bins, every=10)
    looked = pykolm.Simulation(st, flow, dt=0.1)
    looked_bins = _core.BinSampler(20, st.L, 200)
    for k in range(20):
        looked.run(50, sampler=looked_bins, every=10)
        c = looked.contacts()
        if k % 5 == 4:
            now = looked.state
            f, u, nc, s = all_pairs(now.positions, now.radii, now.L, now.shear_offset)
            assert c.n_contacts == nc, f"after run {k}"
            assert_close_rel(c.forces, f, 1e-12, f"forces after run {k}")
    assert looked.n_rebuilds == whole.n_rebuilds > 3
    assert looked._engine.list_skin == whole._engine.list_skin
    for got, want in zip(looked_bins.read(), whole_bins.read()):
        assert np.array_equal(got, want)


def test_a_rebuild_made_by_a_direct_sample_is_counted():
    """A sampler given the engine between runs makes the rebuild the next
    step would have made; n_rebuilds counts it there, as an uninterrupted run
    counts it at that step."""
    st = pykolm.random_packing(400, 0.84, seed=8)
    flow = pykolm.KolmogorovFlow(0.05, 1)
    steps = [s for s, _ in rebuild_steps(pykolm.Simulation(st, flow, dt=0.1), 300)]
    assert steps, "no rebuild in 300 steps: nothing to test"
    whole = pykolm.Simulation(st, flow, dt=0.1).run(steps[0] + 20)
    looked = pykolm.Simulation(st, flow, dt=0.1).run(steps[0])
    before = looked._engine.builds
    _core.BinSampler(20, st.L, 1).sample(looked._engine)
    assert looked._engine.builds == before + 1     # the sample did rebuild
    looked.run(20)
    assert looked.n_rebuilds == whole.n_rebuilds
    assert np.array_equal(looked.state.positions, whole.state.positions)


def roundtrip_npz(data):
    buf = io.BytesIO()
    np.savez(buf, **data)
    buf.seek(0)
    with np.load(buf) as z:
        return {k: z[k] for k in z.files}


@pytest.mark.parametrize("flow", [pykolm.KolmogorovFlow(0.05, 1), pykolm.SimpleShear(0.01)],
                         ids=["kolmogorov", "shear"])
@pytest.mark.parametrize("through_file", [False, True])
@pytest.mark.parametrize("skin", ["auto", 0.3])
def test_checkpoint_restart_bit_identical(flow, through_file, skin):
    """Also the adaptive skin: the resumed list has the skin the run had
    reached, and later rebuilds pick the same skins at the same steps."""
    M = 700
    st = pykolm.random_packing(400, 0.84, seed=8)
    full = pykolm.Simulation(st, flow, dt=0.1, skin=skin).run(2 * M)

    first = pykolm.Simulation(st, flow, dt=0.1, skin=skin).run(M)
    data = first.checkpoint()
    if through_file:
        data = roundtrip_npz(data)
    rebuilds_at_checkpoint = first.n_rebuilds
    if skin == "auto":
        assert data["list_skin"] != pykolm.engine.core.AUTO_SKIN_START  # it had adapted
    resumed = pykolm.Simulation.from_checkpoint(data, flow)
    assert resumed.step == M and resumed.time == pytest.approx(first.time, rel=0)
    np.testing.assert_array_equal(resumed.velocities, first.velocities)
    resumed.run(M)
    first.run(M)  # the original, continued after taking the checkpoint
    for other in (resumed, first):
        assert other.step == 2 * M
        assert np.array_equal(other.state.positions, full.state.positions)
        assert np.array_equal(other.state.radii, full.state.radii)
        assert np.array_equal(other.velocities, full.velocities)
        assert other.state.shear_offset == full.state.shear_offset
        assert other.time == full.time and other.strain == full.strain
    assert resumed.n_rebuilds == full.n_rebuilds
    assert full.n_rebuilds > rebuilds_at_checkpoint   # rebuilds happened after the restart
    assert resumed._engine.list_skin == full._engine.list_skin


@pytest.mark.parametrize("skin", [0.3, "auto"])
def test_checkpoints_of_format_1_without_the_lists_age_and_skin_resume(skin):
    """Format 1 checkpoints may lack list_time, list_skin, time0 and step0:
    pykolm.runs.checkpoint.upgrade gives the list the skin a new list gets and its
    age from the restart, which moves the rebuilds but never the trajectory;
    Simulation.from_checkpoint itself takes complete checkpoints only."""
    from pykolm.runs import checkpoint
    st = pykolm.random_packing(400, 0.84, seed=8)
    flow = pykolm.KolmogorovFlow(0.05, 1)
    full = pykolm.Simulation(st, flow, dt=0.1, skin=skin).run(600)
    data = pykolm.Simulation(st, flow, dt=0.1, skin=skin).run(300).checkpoint()
    assert data["list_time"] > 0
    old = {"sim_" + k: v for k, v in data.items() if k not in ("list_time", "list_skin", "time0", "step0")}
    with pytest.raises(ValueError, match="the Simulation checkpoint lacks list_time, list_skin, time0, step0"):
        pykolm.Simulation.from_checkpoint(checkpoint.simulation_part(old), flow)
    upgraded = checkpoint.simulation_part(checkpoint.upgrade(roundtrip_npz(old)))
    resumed = pykolm.Simulation.from_checkpoint(upgraded, flow)
    assert resumed.time == pytest.approx(300 * 0.1, rel=1e-15)
    new_list_skin = 0.3 if skin == 0.3 else pykolm.engine.core.AUTO_SKIN_START
    assert resumed._engine.list_skin == new_list_skin and resumed._engine.reference()[3] == 0.0
    resumed.run(300)
    assert np.array_equal(resumed.state.positions, full.state.positions)
    assert np.array_equal(resumed.velocities, full.velocities)


@pytest.mark.parametrize("damage,message", [
    (lambda d: d.update(xref=d["xref"][:100]), r"xref has shape \(100,\), expected \(3000,\)"),
    (lambda d: d["tag"].__setitem__(5, 10 ** 8), "tag is not a permutation"),
    (lambda d: d["tag"].__setitem__(5, d["tag"][6]), "tag is not a permutation"),
    (lambda d: d.pop("yref"), "lacks yref")])
def test_inconsistent_checkpoints_are_refused(damage, message):
    """Checked before the core reads them (an out-of-range tag or a short xref
    would make it read outside its arrays)."""
    sim = pykolm.Simulation(pykolm.random_packing(3000, 0.8, seed=2), pykolm.KolmogorovFlow(0.01, 1))
    sim.run(5)
    data = sim.checkpoint()
    damage(data)
    with pytest.raises(ValueError, match=message):
        pykolm.Simulation.from_checkpoint(data, pykolm.KolmogorovFlow(0.01, 1))


def test_checkpoint_before_the_first_step():
    st = pykolm.random_packing(300, 0.84, seed=9)
    flow = pykolm.KolmogorovFlow(0.05, 1)
    full = pykolm.Simulation(st, flow, dt=0.1).run(300)
    resumed = pykolm.Simulation.from_checkpoint(pykolm.Simulation(st, flow, dt=0.1).checkpoint(),
                                                flow).run(300)
    assert np.array_equal(resumed.state.positions, full.state.positions)
    assert np.array_equal(resumed.velocities, full.velocities)
    assert resumed.n_rebuilds == full.n_rebuilds


# ------------------------------------------------ energy balance identity

@pytest.mark.parametrize("flow", [pykolm.SimpleShear(0.05), pykolm.KolmogorovFlow(0.1, 2),
                                  pykolm.NoFlow()], ids=["shear", "kolmogorov", "none"])
def test_energy_change_of_one_step(flow):
    """Along an Euler step r(s) = r0 + s dt v0, offset(s) = off0 + s dt gdot L:
    dU/ds / dt = -F(s).v0 + gdot (L^2 sigma_xy(s) + sum_i F_ix(s) y_i(s))
    (the Lees-Edwards term from dU/dgamma = L^2 sigma_xy). At s = 0 that is
    -|F|^2 + gdot L^2 sigma_xy: the power balance of simple shear. The engine's
    U after one short step must match the trapezoid rule of this rate, O(dt^2):
    ties the forces, the stress sign and the dynamics together."""
    base = pykolm.random_packing(300, 0.9, seed=13)
    st = pykolm.fire_minimize(pykolm.State(base.positions, base.radii, base.L, 0.2 * base.L),
                              max_steps=40).state
    L = st.L
    rate = flow.rate if isinstance(flow, pykolm.SimpleShear) else 0.0
    dt = 1e-4   # short enough that no contact opens or closes within the step
    f0, u0, _, s0 = all_pairs(st.positions, st.radii, L, st.shear_offset)
    v0 = f0.copy()
    v0[:, 0] += ux_of(flow, L)(st.positions[:, 1])
    p1 = st.positions + dt * v0                       # unwrapped end of the step
    off1 = st.shear_offset + dt * rate * L
    f1, _, _, s1 = all_pairs(p1, st.radii, L, off1)
    g0 = -np.sum(f0 * v0) + rate * (L ** 2 * s0[0, 1] + np.sum(f0[:, 0] * st.positions[:, 1]))
    g1 = -np.sum(f1 * v0) + rate * (L ** 2 * s1[0, 1] + np.sum(f1[:, 0] * p1[:, 1]))
    if rate:
        assert g0 == pytest.approx(-np.sum(f0 ** 2) + rate * L ** 2 * s0[0, 1], rel=1e-12)
    sim = pykolm.Simulation(st, flow, dt=dt).run(1)
    u1 = sim.contacts().energy
    assert (u1 - u0) / dt == pytest.approx(0.5 * (g0 + g1), rel=1e-8)
    # a wrong sign of the shear term would be far outside that tolerance
    if rate:
        assert abs(rate * L ** 2 * s0[0, 1]) > 1e-3 * abs(g0)


@pytest.mark.slow
@pytest.mark.parametrize("flow", [pykolm.KolmogorovFlow(0.05, 2), pykolm.SimpleShear(0.01)],
                         ids=["kolmogorov", "shear"])
def test_no_missed_contacts_long_run(flow):
    """As the 10^4-step check, 10^5 steps of N = 1000 near jamming."""
    st = pykolm.random_packing(1000, 0.85, seed=16)
    sim = pykolm.Simulation(st, flow, dt=0.1)
    for chunk in range(10):
        sim.run(10_000)
        now = sim.state
        c = sim.contacts()
        f, u, nc, s = all_pairs(now.positions, now.radii, now.L, now.shear_offset)
        assert c.n_contacts == nc, f"chunk {chunk}"
        assert_close_rel(c.forces, f, 1e-12, f"forces, chunk {chunk}")
        assert_close_rel(c.stress, s, 1e-12, f"stress, chunk {chunk}")


@pytest.mark.parametrize("mode", [1, 3, 17, 101, 2000])
def test_forcing_sine_matches_numpy(mode):
    """The core's vectorised sine against numpy's, over a whole box of free disks
    (arguments up to 2 pi * 2000), to 1.5 ulp at amplitude 1."""
    rng = np.random.default_rng(mode)
    N, L = 4000, 4000.0
    pos = np.column_stack([rng.uniform(0, L, N), rng.uniform(0, L, N)])
    sim = pykolm.Simulation(pykolm.State(pos, np.full(N, 0.01), L),
                            pykolm.KolmogorovFlow(1.0, mode), dt=1e-9)
    sim.run(1)
    assert sim.contacts().n_contacts == 0
    q = 2 * np.pi * mode / L
    np.testing.assert_allclose(sim.velocities[:, 0], np.sin(q * pos[:, 1]), rtol=0, atol=3.4e-16)


def test_contact_pairs_are_the_touching_pairs_by_user_index():
    """Simulation.contact_pairs against brute force over all pairs of the
    current configuration (minimum image), in the user's disk order."""
    state = pykolm.random_packing(200, 0.85, seed=3)
    sim = pykolm.Simulation(state, pykolm.KolmogorovFlow(1e-3, 1), dt=0.05)
    sim.run(50)
    i, j, overlap = sim.contact_pairs()
    pos, R, L = sim.state.positions, sim.state.radii, sim.state.L
    d = pos[:, None, :] - pos[None, :, :]
    d -= L * np.round(d / L)
    gap = R[:, None] + R[None, :] - np.hypot(d[..., 0], d[..., 1])
    a, b = np.nonzero(np.triu(gap > 0, 1))
    assert (i < j).all() and set(zip(i.tolist(), j.tolist())) == set(zip(a.tolist(), b.tolist()))
    np.testing.assert_allclose(overlap, gap[i, j], rtol=0, atol=1e-12)
