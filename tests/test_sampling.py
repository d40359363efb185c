"""The C bin sampler against exact identities of a single configuration."""
import numpy as np
import pytest

import pykolm
from pykolm import _core
from pykolm.runs.profiles import COL

from reference import all_pairs


def exact_bin_areas(y, r, L, n_bins):
    """Per bin, the sum of exact segment areas R^2 (asin t + t sqrt(1 - t^2) + pi/2)
    between the bin's edges (numpy's arcsin, periodic images)."""
    def below(edge):  # area of every disk below height `edge` (images within L)
        total = 0.0
        for shift in (-L, 0.0, L):
            t = np.clip((edge - (y + shift)) / r, -1.0, 1.0)
            total = total + r ** 2 * (np.arcsin(t) + t * np.sqrt(1 - t * t) + np.pi / 2)
        return total

    per_disk = np.array([below(b) for b in np.arange(n_bins + 1) * (L / n_bins)])
    # area in [0, L) of the images: differences of the cumulative area
    return (per_disk[1:] - per_disk[:-1]).sum(axis=1)


def sampled(state, flow, n_bins):
    """Bin sums of one sample of `state` with the velocities v = u + F."""
    sim = pykolm.Simulation(state, flow)
    e = sim._engine
    fx, fy, obs = e.forces()
    e.vx = flow.velocity(e.y, e.L) + fx
    e.vy = fy
    sampler = _core.BinSampler(n_bins, e.L, 4)
    sampler.sample(e)
    bins, n_samples, series, overflow = sampler.read()
    return bins, series, obs, e


@pytest.fixture(scope="module")
def dense():
    state = pykolm.random_packing(800, 0.86, seed=4)
    return pykolm.State(state.positions, state.radii, state.L, shear_offset=1.3)


@pytest.fixture(scope="module")
def several_chunks():
    """9000 disks: three chunks of the sampler, each with its own ghost bins,
    folded onto their images and summed."""
    return pykolm.random_packing(9000, 0.86, seed=5)


PACKINGS = ["dense", "several_chunks"]


@pytest.mark.parametrize("n_bins", [1, 2, 7, 31, 64])
def test_bin_stresses_sum_to_the_global_virial(dense, n_bins):
    flow = pykolm.KolmogorovFlow(0.1, 2)
    bins, series, obs, e = sampled(dense, flow, n_bins)
    area = e.L ** 2
    for col, key in (("sxy", "sigma_xy"), ("syy", "sigma_yy"), ("sxx", "sigma_xx")):
        assert bins[:, COL[col]].sum() / area == pytest.approx(obs[key], rel=1e-12)
    assert series[0, 2] == pytest.approx(obs["sigma_xy"], rel=1e-12)
    assert series[0, 4] == pytest.approx(obs["energy"], rel=1e-12)
    assert series[0, 5] == obs["n_contacts"]


@pytest.mark.parametrize("n_bins", [2, 5, 40])
def test_method_of_planes_momentum_balance_is_exact(dense, n_bins):
    """L (sigma_mop(top) - sigma_mop(bottom)) = sum over the slab of F_x = v_x - u."""
    flow = pykolm.KolmogorovFlow(0.1, 3)
    bins, _, _, _ = sampled(dense, flow, n_bins)
    drag = bins[:, COL["fx"]]
    jump = np.roll(bins[:, COL["mop"]], -1) - bins[:, COL["mop"]]
    assert np.abs(jump - drag).max() < 1e-12 * np.abs(drag).max()
    assert np.abs(drag).max() > 1e-3  # the identity is not trivially 0 = 0


def test_drag_column_is_the_net_contact_force_of_the_bins_disks(dense):
    """FX (each disk's net contact force, binned by its centre) equals the binned
    net contact force F_x = eta (v_x - u) of an all-pairs numpy reference."""
    flow = pykolm.KolmogorovFlow(0.1, 2)
    n_bins = 17
    bins, _, _, e = sampled(dense, flow, n_bins)
    forces = all_pairs(np.column_stack([e.x, e.y]), e.radius, e.L, dense.shear_offset)[0]
    b = np.floor(e.y / (e.L / n_bins)).astype(int)
    expected = np.bincount(b, weights=forces[:, 0], minlength=n_bins)
    assert np.abs(expected).max() > 1e-3  # not 0 = 0
    assert np.allclose(bins[:, COL["fx"]], expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_disks_larger_than_the_list_knows_are_refused(dense):
    """The ghost bins are sized by the list's largest Ri + Rj: radii grown behind
    the list's back (through a view of the engine's radii made writable on
    purpose: the engine's own are read-only) must not make the sampler write
    beyond them."""
    sim = pykolm.Simulation(dense, pykolm.NoFlow())
    e = sim._engine
    radius = e.radius
    radius.flags.writeable = True
    radius *= 8                  # beyond the 4 ghost bins of these 40
    sampler = _core.BinSampler(40, e.L, 4)
    with pytest.raises(ValueError, match="in the sampler: an argument is out of range"):
        sampler.sample(e)
    assert sampler.read()[1] == 0


@pytest.mark.parametrize("packing", PACKINGS)
def test_counts_and_total_area(request, packing):
    state = request.getfixturevalue(packing)
    n_bins = 23
    bins, _, _, e = sampled(state, pykolm.NoFlow(), n_bins)
    h = e.L / n_bins
    y, r = state.positions[:, 1], state.radii
    assert bins[:, COL["area"]].sum() == pytest.approx(np.pi * np.sum(r ** 2), rel=1e-12)
    counts = np.bincount(np.floor(y / h).astype(int), minlength=n_bins)
    assert np.array_equal(bins[:, COL["count"]], counts)


def test_sample_inside_a_run_equals_a_direct_sample(dense):
    """In a run the sampler takes the pair forces the step computed; a direct
    sample computes them afresh. Same configuration, same numbers."""
    flow = pykolm.KolmogorovFlow(0.1, 2)
    n_bins = 31
    direct, direct_series, _, e = sampled(dense, flow, n_bins)
    sim = pykolm.Simulation(dense, flow)
    in_run = _core.BinSampler(n_bins, e.L, 4)
    sim.run(1, sampler=in_run, every=1)
    bins, n_samples, series, _ = in_run.read()
    assert n_samples == 1
    scale = np.abs(direct).max(axis=0)
    assert np.all(np.abs(bins - direct) <= 1e-12 * scale)
    assert np.allclose(series[0, 1:], direct_series[0, 1:], rtol=1e-12, atol=0)


@pytest.mark.parametrize("packing", PACKINGS)
@pytest.mark.parametrize("n_bins", [1, 2, 3, 23, 80])
def test_bin_areas_equal_exact_circular_segments(request, packing, n_bins):
    """Per bin, the exact segment areas (exact_bin_areas), to 1e-12. 80 bins are
    narrower than a radius: disks cut by more than two edges; with 1 and 2 bins a
    disk's parts beyond y = 0, L fold back onto the bins it is in."""
    state = request.getfixturevalue(packing)
    bins, _, _, e = sampled(state, pykolm.NoFlow(), n_bins)
    exact = exact_bin_areas(state.positions[:, 1], state.radii, e.L, n_bins)
    assert np.allclose(bins[:, COL["area"]], exact, rtol=1e-12, atol=1e-12 * exact.max())


def stable_area_below(t, r):
    """Area of a disk of radius r below height t above its centre, in long double.
    The cap beyond |tau| = a is acos(a) - a sqrt((1 - a)(1 + a)) with 1 - a exact,
    so it keeps its digits at tangency, where sqrt(1 - tau^2) does not."""
    tau = np.clip(np.asarray(t, np.longdouble) / np.longdouble(r), -1, 1)
    a = np.abs(tau)
    cap = np.arccos(a) - a * np.sqrt((1 - a) * (1 + a))
    pi = np.arccos(np.longdouble(-1))
    return np.longdouble(r) ** 2 * np.where(tau > 0, pi - cap, cap)


@pytest.mark.parametrize("radius", [0.5, 0.7])
def test_bin_areas_to_rounding_also_at_tangency(radius):
    """Single disks, each alone in three unit bins, their bottom or top within
    w R of an edge (w down to 1e-15) or anywhere: every piece within 1e-15 of
    the exact area. sqrt(1 - tau^2) near |tau| = 1 lost up to ~1e-11 there."""
    w = np.logspace(-15, -0.5, 60)
    rng = np.random.default_rng(7)
    offsets = np.concatenate([radius * (1 - w), radius * (1 + w),      # bottom near y = 1
                              1 - radius * (1 - w), 1 - radius * (1 + w),  # top near y = 2
                              rng.uniform(0, 1, 60)])
    offsets = offsets[(offsets >= 0) & (offsets < 1)]
    n = len(offsets)
    y = 3.0 * np.arange(n) + 1.0 + offsets      # centre in bin 3k + 1
    L = 3.0 * n
    positions = np.column_stack([np.linspace(0, L, n, endpoint=False), y])
    state = pykolm.State(positions, np.full(n, radius), L)
    bins, _, _, e = sampled(state, pykolm.NoFlow(), 3 * n)  # unit bins
    assert e.L == L
    edges = np.arange(3 * n + 1, dtype=float)
    below = stable_area_below(edges[None, :] - y[:, None], radius)  # disk x edge
    exact = np.zeros(3 * n, np.longdouble)
    for k in range(n):
        exact[3 * k:3 * k + 3] += np.diff(below[k, 3 * k:3 * k + 4])
    error = np.abs(bins[:, COL["area"]] - exact.astype(float))
    assert error.max() <= 1e-15, f"worst bin {error.argmax()}: {error.max():.2e}"


@pytest.mark.parametrize("below", [5.0 - np.nextafter(5.0, 0.0), 1e-12, 1e-9, 1e-7])
def test_positions_just_below_an_edge_are_binned_below_it(below):
    """A centre, and a contact segment's lower end, `below` under the edge y = 5
    of unit bins belong to the bin under it: the centre is counted there, and
    the segment crosses the plane y = 5, so the method of planes has the pair's
    force there and nowhere else, down to one ulp below. (A bin index rounded
    through 2^30 put values within 2.4e-7 of an edge into the bin above; a
    small shift still moved those one ulp below.)"""
    L = 10.0
    y0 = 5.0 - below
    positions = np.array([[2.0, y0], [2.6, y0 + 0.3], [7.0, 8.5]])
    state = pykolm.State(positions, np.array([0.5, 0.5, 0.5]), L)
    bins, _, _, e = sampled(state, pykolm.NoFlow(), 10)
    assert e.y[np.argmin(np.abs(e.y - y0))] == y0 < 5.0
    assert np.array_equal(bins[:, COL["count"]], [0, 0, 0, 0, 1, 1, 0, 0, 1, 0])
    fx = e.forces()[0]
    f = np.abs(fx).max()
    assert f > 0.1
    mop = bins[:, COL["mop"]]
    assert np.abs(mop[5]) == pytest.approx(f, rel=1e-12)
    assert np.all(mop[np.arange(10) != 5] == 0.0)


def test_chunks_stretched_across_the_box_edges(several_chunks):
    """Each chunk's accumulators cover the band of bins its disks reach. Disks
    moved across y = L since the list was built (here by hand, less than the
    skin allows) put disks near y = 0 into the last chunk, whose band is then the
    whole box: counts and exact areas per bin still equal the reference's."""
    sim = pykolm.Simulation(several_chunks, pykolm.NoFlow(), skin=0.5)
    e = sim._engine
    builds = e.builds
    top = np.argsort(e.y)[-40:]          # the highest disks: in the last chunk
    assert top.min() >= 2 * 4096
    y = e.y.copy()
    y[top] = (y[top] + 0.2) % e.L         # 0.2 up, some across y = L
    e.set_positions(e.x, y)
    assert np.any(e.y[top] < 0.2)
    n_bins = 23
    sampler = _core.BinSampler(n_bins, e.L, 4)
    sampler.sample(e)
    assert e.builds == builds            # the list was kept: the stretched chunk was sampled
    bins = sampler.read()[0]
    h = e.L / n_bins
    assert np.array_equal(bins[:, COL["count"]],
                          np.bincount(np.floor(e.y / h).astype(int), minlength=n_bins))
    exact = exact_bin_areas(e.y, e.radius, e.L, n_bins)
    assert np.allclose(bins[:, COL["area"]], exact, rtol=1e-12, atol=1e-12 * exact.max())


def test_series_rows_are_labelled_with_their_global_step(dense):
    """Samples fall on global steps that are multiples of `every`, across runs
    that do not start on a multiple, and each series row carries that step."""
    sim = pykolm.Simulation(dense, pykolm.KolmogorovFlow(0.1, 2))
    sampler = _core.BinSampler(8, sim.L, 16)
    sim.run(25, sampler=sampler, every=10)
    sim.run(20, sampler=sampler, every=10)
    _, n_samples, series, _ = sampler.read()
    assert n_samples == 5
    assert series[:, 0].tolist() == [0.0, 10.0, 20.0, 30.0, 40.0]


@pytest.mark.parametrize("rows", [2 ** 62, 2 ** 44])
def test_a_sampler_beyond_memory_is_out_of_memory_not_a_bad_argument(rows):
    """Series rows whose bytes overflow size_t (2^62 x 48 B) or exceed any
    address space (2^44 x 48 B = 768 TiB) are refused as out of memory with
    the bytes they need; bins out of range are a bad argument, by name."""
    need = 8 * (8 * 8 + 6 * rows)
    with pytest.raises(MemoryError, match=rf"out of memory in the sampler \(needs {need} bytes"):
        _core.BinSampler(8, 10.0, rows)
    with pytest.raises(ValueError, match=r"in the sampler: an argument is out of range \(n_bins=0,"):
        _core.BinSampler(0, 10.0, 4)
