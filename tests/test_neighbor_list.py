"""The neighbour list's validity criterion (csrc/neighbors.h): each disk's
displacement is taken less what the flow accounts for (the frame sheared with
the box under simple shear, T u(y) under Kolmogorov flow) and the relative
motion the flow can add is bounded instead. These tests check that no contact
is missed, against brute force (at every step for the worst-case pairs, at the
last step before each rebuild for dense packings), and that affine motion
alone does not make the list be rebuilt."""
import numpy as np
import pytest

import pykolm

from reference import (all_pairs, assert_close_rel, check_before_rebuilds, le_wrap_point,
                       rebuild_steps, step_and_check)


@pytest.mark.parametrize("where", ["middle", "across_edge"])
def test_worst_case_pair_under_shear_is_caught(where):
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
        touching += step_and_check(sim, f"step {step + 1}") > 0
    assert touching > 50                  # they did meet, for many steps
    assert 2 <= sim.n_rebuilds <= 6       # the approach was caught by the strain term


@pytest.fixture(scope="module")
def relaxed300():
    return pykolm.fire_minimize(pykolm.random_packing(300, 0.84, seed=11)).state


@pytest.mark.parametrize("flow,skin,checked", [
    (pykolm.SimpleShear(0.04), 0.2, 10),         # strain 1.2: the offset once round the box
    (pykolm.KolmogorovFlow(0.1, 2), 0.15, 20),
    (pykolm.SimpleShear(0.04), "auto", 5),
    (pykolm.KolmogorovFlow(0.05, 1), "auto", 5),
], ids=["shear", "kolmogorov", "shear_auto", "kolmogorov_auto"])
def test_dense_contacts_match_brute_force(relaxed300, flow, skin, checked):
    """A relaxed packing under a strong flow for 300 steps, with a thin fixed
    skin (a rebuild every ~8-17 steps) or the adaptive one (the rule's skin):
    the last step on each list, the list at its oldest, equals brute force."""
    sim = pykolm.Simulation(relaxed300, flow, dt=0.1, skin=skin)
    assert check_before_rebuilds(sim, 300) >= checked
    if skin == "auto":
        assert sim._engine.list_skin != pykolm.engine.core.AUTO_SKIN_START


def test_affine_motion_does_not_age_the_list():
    """At strain 0.2 (below the 1/4 bound) only the non-affine motion of the
    disks rebuilds the list: a handful of rebuilds, where counting the affine
    displacement would rebuild every ~35-70 steps (skin 0.3, L = 44, |u| up
    to 1e-3 L)."""
    st = pykolm.fire_minimize(pykolm.random_packing(2000, 0.82, seed=12)).state
    sim = pykolm.Simulation(st, pykolm.SimpleShear(1e-3), dt=0.1, skin=0.3)
    sim.run(1999)
    assert sim.strain == pytest.approx(0.1999, rel=1e-12)
    assert sim.n_rebuilds <= 12
    step_and_check(sim, "last step")


@pytest.mark.parametrize("skin", [0.01, 0.3, 2.5, "auto"])
def test_any_skin_lists_every_contact(skin):
    """A thin skin, a middle one, a thick one (~30 candidates per disk, so the
    build's row buffers overflow and grow) and the adaptive one: the forces of a
    step on an unrelaxed packing equal brute force, and so does a later step."""
    st = pykolm.random_packing(600, 0.86, seed=13)
    sim = pykolm.Simulation(st, dt=0.05, skin=skin)
    if skin == 2.5:
        assert sim._engine.list_size / st.N > 30
    step_and_check(sim, "first step")
    sim.run(40)
    step_and_check(sim, "step 42")


@pytest.mark.parametrize("where", ["node", "across_edge"])
def test_worst_case_pair_in_kolmogorov_flow_is_caught(where):
    """Two free disks just outside the list where the Kolmogorov flow shears
    most (|u'| = A q at y = L/2 and at the periodic edge y = 0), on the
    compressive diagonal: they touch at a local strain of ~0.1, which the bound
    sigma_max T A q must see coming. Checked against brute force every step."""
    R, skin, L, A = 0.5, 0.05, 20.0, 0.05
    flow = pykolm.KolmogorovFlow(A, 1)
    a = (2 * R + skin + 1e-6) / np.sqrt(2)
    y_mid = L / 2 if where == "node" else 0.0
    sign = np.cos(2 * np.pi * y_mid / L)        # sign of the local shear rate u'
    xi, yi = le_wrap_point(8.0, y_mid - a / 2, L, 0.0)
    xj, yj = le_wrap_point(8.0 - sign * a, y_mid + a / 2, L, 0.0)
    sim = pykolm.Simulation(pykolm.State([[xi, yi], [xj, yj]], [R, R], L), flow,
                            dt=0.02, skin=skin)
    touching = 0
    for step in range(700):           # local strain A q t = 0.22
        touching += step_and_check(sim, f"step {step + 1}") > 0
    assert touching > 50
    assert 2 <= sim.n_rebuilds <= 8


def expected_rebuild_steps(steps, skin, sigma_max, aging):
    """The steps of a run of free disks (no non-affine motion) that rebuild the
    list: those at which sigma_max * aging(steps since the build) reaches the
    skin."""
    out, since = [], 0
    for step in range(steps):
        if sigma_max * aging(since) >= skin:
            out.append(step)
            since = 0
        since += 1
    return out


@pytest.mark.parametrize("flow", [pykolm.KolmogorovFlow(0.05, 1), pykolm.SimpleShear(0.0041)],
                         ids=["kolmogorov", "shear"])
def test_affine_motion_alone_does_not_age_the_list(flow):
    """Free disks on rows 2 apart carried by the flow only: the list is
    rebuilt at exactly the steps where the flow's bound reaches the skin
    (sigma_max T A q for Kolmogorov flow, sigma_max (1/s_min(g) - 1) or
    g = 1/4 under shear), not every skin / (2 |u| dt) steps as counting the
    advection would (30 for this Kolmogorov flow, 9 for this shear). The
    shear rate keeps g = 1/4 off a step, where rounding of the offsets could
    decide."""
    N, L, R, dt, skin, steps = 20, 40.0, 0.5, 0.1, 0.3, 2000
    rng = np.random.default_rng(16)
    pos = np.column_stack([rng.uniform(0, L, N), (np.arange(N) + 0.5) * L / N])
    sim = pykolm.Simulation(pykolm.State(pos, np.full(N, R), L), flow, dt=dt, skin=skin)
    got = [step for step, _ in rebuild_steps(sim, steps)]
    if isinstance(flow, pykolm.KolmogorovFlow):
        gradient = flow.amplitude * 2 * np.pi * flow.mode / L
        aging = lambda k: k * dt * gradient
    else:
        def aging(k):
            g = k * dt * flow.rate
            return np.inf if g >= 0.25 else np.sqrt(1 + g * g / 4) + g / 2 - 1
    want = expected_rebuild_steps(steps, skin, 2 * R, aging)
    assert 3 <= len(want) <= 12
    assert got == want
    assert sim.contacts().n_contacts == 0


def test_dense_kolmogorov_rebuilds_less_than_advection_would():
    """A = 0.05 on a relaxed packing: the flow's bound and the non-affine
    motion leave ~25 rebuilds in 2000 steps (counting the advection as
    displacement would rebuild about 68 times)."""
    st = pykolm.fire_minimize(pykolm.random_packing(2000, 0.82, seed=15)).state
    sim = pykolm.Simulation(st, pykolm.KolmogorovFlow(0.05, 1), dt=0.1, skin=0.3)
    sim.run(1999)
    assert sim.n_rebuilds <= 40
    step_and_check(sim, "last step")


def test_moved_offset_still_counts_after_the_shear_stops():
    """A pair across the periodic edge is carried towards contact by a
    Kolmogorov flow, one shear step then moves one disk back by g y while the
    offset moves by g L (the pair's true approach stays), and a flow without
    shear follows on the same list. The criterion must keep the sheared frame
    (a_i = g y_i) whatever the flow that follows; two overlapping neighbours
    then push the pair together."""
    L, R, skin, dt = 20.0, 0.5, 0.3, 0.001
    yi, sy, xi = L - 0.49, 0.5, 10.0
    xj, yj = le_wrap_point(xi - np.sqrt((2 * R + skin + 1e-4) ** 2 - sy ** 2), yi + sy, L, 0.0)
    push = 0.27
    pos = [[xi, yi], [xj, yj], [xi + 1 - push, yi], [xj - (1 - push), yj]]
    amplitude = 0.14 / (10 * dt * np.sin(2 * np.pi * 0.49 / L))
    sim = pykolm.Simulation(pykolm.State(pos, [R] * 4, L), pykolm.KolmogorovFlow(amplitude, 1),
                            dt=dt, skin=skin)
    for step in range(10):
        step_and_check(sim, f"Kolmogorov step {step + 1}")
    sim = pykolm.Simulation.from_checkpoint(sim.checkpoint(), pykolm.SimpleShear(0.14 / yi / dt))
    step_and_check(sim, "the shear step")
    for flow in (pykolm.NoFlow(), pykolm.KolmogorovFlow(0.0, 1)):
        after = pykolm.Simulation.from_checkpoint(sim.checkpoint(), flow)
        touching = 0
        for step in range(1000):
            touching += step_and_check(after, f"{flow}, step {step + 1}") > 0
        assert touching > 100


def test_small_box_lists_the_image_within_reach():
    """L = 2.1 (all-pairs build: the cutoff exceeds L/2) at offset -L/2: the
    image in reach is in the row the minimum image does not pick; a small disk
    pushes the pair into contact through it."""
    L = 2.1
    st = pykolm.State([[0.5, 0.6], [0.5, 1.7], [0.5, 0.15]], [0.5, 0.5, 0.2], L, -L / 2)
    sim = pykolm.Simulation(st, pykolm.NoFlow(), dt=0.01, skin=0.3)
    touching = 0
    for step in range(600):
        touching += step_and_check(sim, f"step {step + 1}") > 1
    assert touching > 100


@pytest.fixture(scope="module")
def relaxed500():
    return pykolm.fire_minimize(pykolm.random_packing(500, 0.82, seed=24)).state


@pytest.fixture(scope="module")
def unrelaxed_offset():
    """Large non-affine moves, and a Lees-Edwards offset of 0.37 L from the start
    (g up to the 1/4 bound under shear, a constant g without flow)."""
    base = pykolm.random_packing(300, 0.8, seed=25)
    return pykolm.State(base.positions, base.radii, base.L, 0.37 * base.L)


@pytest.mark.parametrize("packing,flow,dt,skin", [
    ("relaxed500", pykolm.KolmogorovFlow(0.05, 1), 0.1, 0.1),
    ("relaxed500", pykolm.KolmogorovFlow(0.05, 1), 0.1, "auto"),
    ("relaxed500", pykolm.SimpleShear(0.01), 0.1, 0.1),
    ("relaxed500", pykolm.SimpleShear(0.01), 0.1, "auto"),
    ("unrelaxed_offset", pykolm.SimpleShear(0.05), 0.1, 0.02),
    ("unrelaxed_offset", pykolm.KolmogorovFlow(0.5, 2), 0.05, 0.02),
    ("unrelaxed_offset", pykolm.NoFlow(), 0.1, 0.02),
], ids=["kolmogorov", "kolmogorov_auto", "shear", "shear_auto", "unrelaxed_fast_shear",
        "unrelaxed_strong_kolmogorov", "unrelaxed_offset_only"])
def test_the_displacement_bound_moves_no_rebuild(request, packing, flow, dt, skin):
    """A step computes the disks' displacements only when the run's bound on
    them (grown by each step's largest non-affine move times 1 + |g| + rate dt
    + (T + dt) A q) cannot show the list fresh. A run starts without a bound,
    so single-step runs compute them at every step: runs of 37 steps must
    rebuild exactly as often within each of them, and end in the same bits.
    A bound 10x too small fails this; without the flow factors it still
    passes (the largest displacement grows slower than the fastest disk's
    moves add up), so those rest on the derivation in dynamics.c."""
    st = request.getfixturevalue(packing)
    every_step = pykolm.Simulation(st, flow, dt=dt, skin=skin)
    bounded = pykolm.Simulation(st, flow, dt=dt, skin=skin)
    counts_one, counts_bounded = [], []
    for _ in range(8):
        for _ in range(37):
            every_step.run(1)
        bounded.run(37)
        counts_one.append(every_step.n_rebuilds)
        counts_bounded.append(bounded.n_rebuilds)
    assert counts_bounded == counts_one
    assert counts_one[-1] >= 5
    assert np.array_equal(bounded.state.positions, every_step.state.positions)


def test_a_negative_shear_rate_keeps_the_offset_wrapped():
    """The core takes either sign of the shear rate (SimpleShear only positive):
    the offset is wrapped into [-L/2, L/2) both ways, and the forces after it
    went round the box several times downwards equal brute force's."""
    from pykolm import _core
    from reference import all_pairs
    st = pykolm.random_packing(200, 0.8, seed=3)
    e = pykolm.Simulation(st)._engine
    done, status, _ = e.run(_core.FLOW_SHEAR, 0.0, 0.0, -0.2, 0.1, 300, 1.0)
    assert status == 0 and done == 300
    assert -e.L / 2 <= e.offset < e.L / 2
    fx, fy, _ = e.forces()
    ref = all_pairs(np.column_stack([e.x, e.y]), e.radius, e.L, e.offset)[0]
    assert np.abs(np.column_stack([fx, fy]) - ref).max() <= 1e-12 * np.abs(ref).max()


def test_engine_offset_is_wrapped_and_checked():
    e = pykolm.Simulation(pykolm.random_packing(50, 0.5, seed=1))._engine
    L = e.L
    e.offset = -2.3 * L
    assert e.offset == pytest.approx(-0.3 * L, abs=1e-12 * L)
    e.offset = 0.5 * L
    assert e.offset == -0.5 * L
    with pytest.raises(ValueError, match=r"offset=nan is invalid"):
        e.offset = float("nan")


FAILED_BUILD = r"""
import re, resource, sys
import numpy as np
import pykolm
from pykolm import _core
sys.path.insert(0, {tests!r})
from reference import all_pairs
pykolm.set_num_threads(1)
rng = np.random.default_rng(0)
n, L = 60000, 230.0
e = _core.Engine(rng.uniform(0, L, (n, 2)), np.where(rng.random(n) < 0.5, 0.42, 0.58), L, 0.0, 0.3)
e.forces()
e.set_positions(rng.uniform(0, L, n), rng.uniform(0, L, n))   # stale: a rebuild is due
builds = e.builds
def vm():
    for line in open("/proc/self/status"):
        if line.startswith("VmSize"): return int(line.split()[1]) * 1024
soft, hard = resource.getrlimit(resource.RLIMIT_AS)
failed = 0
for extra in range(1, 200):
    resource.setrlimit(resource.RLIMIT_AS, (vm() + extra * 2 ** 18, hard))
    try:
        e.update_list()
        ok = True
    except MemoryError as exc:  # the build's, or (at the tightest limits) Python's own
        failed += re.search(r"out of memory in the neighbour-list build \(N = 60000, "
                            r"needs [1-9][0-9]* bytes", str(exc)) is not None
        ok = False
    resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    if ok:
        break
fx, fy, _ = e.forces()
rows = np.arange(0, n, 600)
ref = all_pairs(np.column_stack([e.x, e.y]), e.radius, L, 0.0, rows=rows)[0][rows]
err = np.abs(np.column_stack([fx, fy])[rows] - ref).max()
print(failed, e.builds - builds, err / np.abs(ref).max())
"""


def test_a_list_build_that_fails_halfway_is_not_used():
    """A build that runs out of memory after reordering the disks and
    overwriting the references leaves a list that must be rebuilt, not one that
    looks fresh for the new references: the forces afterwards equal brute
    force's. (Out of memory by an address-space limit, in a child process.)"""
    import os
    import subprocess
    import sys
    code = FAILED_BUILD.format(tests=os.path.dirname(__file__))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert out.returncode == 0, out.stderr
    failed, rebuilt, rel_err = out.stdout.split()
    assert int(failed) >= 1          # at least one build ran out of memory, said so with N and bytes
    assert int(rebuilt) >= 1
    assert float(rel_err) < 1e-12


def test_engine_arrays_are_not_rebound_without_the_shape_checks():
    """The core holds n entries of each array: x, y, radius and tag cannot be
    rebound or written through, vx, vy and set_positions take arrays of n
    entries only (and positions inside the box), restore data of this n."""
    e = pykolm.Simulation(pykolm.random_packing(50, 0.5, seed=1))._engine
    for name in ("x", "y", "radius", "tag"):
        with pytest.raises(AttributeError):
            setattr(e, name, np.zeros(3))
        with pytest.raises(ValueError, match="read-only"):
            getattr(e, name)[0] = 0
    with pytest.raises(ValueError, match=r"vx has shape \(3,\): expected \(50,\)"):
        e.vx = np.zeros(3)
    e.vy = np.arange(50.0)
    assert np.array_equal(e.vy, np.arange(50.0))
    with pytest.raises(ValueError, match=r"y has shape \(51,\): expected \(50,\)"):
        e.set_positions(e.x, np.zeros(51))
    with pytest.raises(ValueError, match=r"x\[0\]=-1\.0 is not accepted: expected a finite number in \[0, L="):
        e.set_positions(np.full(50, -1.0), e.y)
    xref, yref, offset_ref, time = e.reference()
    short = [a[:3] for a in (e.x, e.y, e.radius, e.tag, xref, yref)]
    with pytest.raises(ValueError, match=r"restart data are inconsistent: x has shape \(3,\), expected \(50,\)"):
        e.restore(*short, offset_ref, time, 0.3)
    assert e.n == 50 and e.x.shape == (50,)


def peak_rss_bytes():
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024   # KiB on Linux


@pytest.mark.parametrize("L", [3e3, 3e4])
def test_dilute_box_costs_order_N(L):
    """8 disks at L = 3e4 would need (L / cutoff)^2 = 4e8 cells of the
    cutoff's size: the grid has at most max(4 N, 1024) cells (larger than the
    cutoff), so the build takes milliseconds and the list holds kilobytes.
    The one contact is found."""
    import time
    rng = np.random.default_rng(4)
    pos = rng.uniform(0, L, (8, 2))
    pos[1] = pos[0] + [0.6, 0.7]
    st = pykolm.State(pos, [0.5] * 8, L)
    peak = peak_rss_bytes()
    start = time.perf_counter()
    sim = pykolm.Simulation(st, pykolm.SimpleShear(1e-3), dt=0.1)
    sim.run(20)
    c = sim.contacts()
    assert time.perf_counter() - start < 0.5
    assert peak_rss_bytes() - peak < 64 * 2 ** 20
    e = sim._engine
    assert 9 <= e.cells <= 1024 and e.list_bytes < 2 ** 16
    assert c.n_contacts == 1
    f, u, nc, _ = all_pairs(sim.state.positions, sim.state.radii, L, sim.state.shear_offset)
    assert_close_rel(c.forces, f, rtol=1e-12, what="forces")


@pytest.mark.parametrize("offset_frac", [0.0, 0.3])
def test_coarse_grid_of_a_dilute_box_lists_every_contact(offset_frac):
    """At phi = 0.01 the cutoff's grid would have about 40 N cells: the
    capped one (4 N) has cells larger than the cutoff, and the forces of
    touching pairs (some across the Lees-Edwards edge) match brute force."""
    base = pykolm.random_packing(400, 0.01, seed=6)
    pos = base.positions.copy()
    rng = np.random.default_rng(6)
    pos[1::2] = pos[::2] + rng.uniform(-0.7, 0.7, (200, 2))
    pos[::40, 1] = base.L - 0.2
    pos[1::40] = pos[::40] + [0.3, 0.5]
    st = pykolm.State(pos, base.radii, base.L, offset_frac * base.L)
    e = pykolm.engine.core.make_engine(st, 0.3)
    e.update_list()
    assert e.cells == 40 ** 2 < (np.floor(base.L / (2 * base.radii.max() + 0.3))) ** 2
    c = pykolm.contact_forces(st, skin=0.3)
    f, u, nc, _ = all_pairs(st.positions, st.radii, st.L, st.shear_offset)
    assert nc == c.n_contacts > 100
    assert_close_rel(c.forces, f, rtol=1e-12, what="forces")


def test_dense_grid_has_cells_of_the_cutoff():
    """A dense packing's grid is the cutoff's: floor(L / (2 Rmax + skin)) a side."""
    st = pykolm.random_packing(2000, 0.82, seed=1)
    for skin in (0.1, 0.3, 1.0):
        e = pykolm.engine.core.make_engine(st, skin)
        e.update_list()
        assert e.cells == int(st.L // (2 * st.radii.max() + skin)) ** 2
