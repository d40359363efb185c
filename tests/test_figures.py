"""pykolm.analysis.figures: snapshot (Fig. 1a) and profiles (Fig. 2) on small synthetic inputs."""
import os
from types import SimpleNamespace

from pathlib import Path

import numpy as np
import pytest

import pykolm
from pykolm.analysis import figures

PNG = b"\x89PNG\r\n\x1a\n"


def _pairs(state):
    """Overlapping pairs (i, j, overlap) by brute force, minimum image."""
    pos, R, L = state.positions, state.radii, state.L
    d = pos[:, None, :] - pos[None, :, :]
    d -= L * np.round(d / L)
    r = np.hypot(d[..., 0], d[..., 1])
    overlap = R[:, None] + R[None, :] - r
    i, j = np.nonzero(np.triu(overlap > 0, k=1))
    return i, j, overlap[i, j]


@pytest.fixture(scope="module")
def snapshot_input():
    state = pykolm.random_packing(200, 0.8, seed=3)
    A = 0.05
    q = 2 * np.pi / state.L
    rng = np.random.default_rng(0)
    v = np.zeros((state.N, 2))
    # deliberately beyond +-A so the clipping is exercised
    v[:, 0] = 1.5 * A * np.sin(q * state.positions[:, 1]) + 0.1 * A * rng.standard_normal(state.N)
    return state, v, _pairs(state), A


def _is_png(path):
    with open(path, "rb") as fh:
        head = fh.read(8)
    return head == PNG and os.path.getsize(path) > 1000


def test_snapshot_png_and_colour_normalisation(tmp_path, snapshot_input):
    state, v, contacts, A = snapshot_input
    assert len(contacts[0]) > 0
    path = tmp_path / "snapshot.png"
    fig = figures.plot_snapshot(state, v, contacts, A, path)
    assert _is_png(path)
    assert not [p for p in os.listdir(tmp_path) if p != "snapshot.png"]  # no temp files left
    ax = fig.axes[0]
    disks = ax.collections[0]
    arr = np.asarray(disks.get_array())
    assert disks.norm.vmin == -1.0 and disks.norm.vmax == 1.0
    assert arr.min() >= -1.0 and arr.max() <= 1.0
    # the first N entries are the disks themselves (images follow): v_x / A clipped
    np.testing.assert_allclose(arr[:state.N], np.clip(v[:, 0] / A, -1, 1))
    assert np.any(np.abs(v[:, 0] / A) > 1)  # clipping really happened
    # true radii in data units
    assert ax.get_xlim() == (0.0, state.L) and ax.get_ylim() == (0.0, state.L)
    # force lines: widths proportional to the overlap
    lines = ax.collections[1]
    widths = np.asarray(lines.get_linewidths())
    segs = lines.get_segments()
    assert len(segs) >= len(contacts[0])
    first = widths[:len(contacts[0])]
    np.testing.assert_allclose(first / first.max(), contacts[2] / contacts[2].max())


def test_contact_segments_minimum_image():
    L = 10.0
    pos = np.array([[0.2, 5.0], [9.9, 5.0], [5.0, 5.0], [5.5, 5.2]])
    seg, which = figures.contact_segments(pos, L, [0, 2], [1, 3])
    # the boundary-crossing contact gives two halves, each of length 0.3
    assert sorted(which.tolist()) == [0, 0, 1]
    lengths = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    np.testing.assert_allclose(lengths[which == 0], 0.3)
    np.testing.assert_allclose(lengths[which == 1], np.hypot(0.5, 0.2))


def test_snapshot_without_contacts_and_bad_amplitude(tmp_path, snapshot_input):
    state, v, _, A = snapshot_input
    path = tmp_path / "s.png"
    figures.plot_snapshot(state, v, None, A, path)
    assert _is_png(path)
    with pytest.raises(ValueError, match="amplitude"):
        figures.plot_snapshot(state, v, None, 0.0, tmp_path / "t.png")


def _synthetic_result(n=2, A=0.01, L=20.0, nbins=16):
    edges = np.linspace(0, L, nbins + 1)
    y = 0.5 * (edges[1:] + edges[:-1])
    q = 2 * np.pi * n / L
    prof = {
        "y": y, "y_edges": edges, "u": A * np.sin(q * y), "v_x": 0.8 * A * np.sin(q * y),
        "shear_rate": 0.8 * A * q * np.cos(q * y), "sigma_xy": 0.3 * A * np.cos(q * y),
        "sigma_yy": np.full(nbins, 0.01), "sigma_xx": np.full(nbins, 0.01),
        "phi": 0.82 + 0.01 * np.cos(2 * q * y), "number_density": np.full(nbins, 1.0),
        "drag": np.zeros(nbins), "sigma_xy_mop": 0.3 * A * np.cos(q * edges[:-1]),
    }
    errors = {k: 0.05 * np.abs(v) + 1e-6 for k, v in prof.items()}
    cfg = SimpleNamespace(N=256, phi=0.82, amplitude=A, mode=n)
    return SimpleNamespace(config=cfg, profiles=prof, errors=errors, metadata={"L": L})


def test_profiles_png(tmp_path):
    path = tmp_path / "profiles.png"
    fig = figures.plot_profiles(_synthetic_result(), path)
    assert _is_png(path)
    assert len(fig.axes) == 4
    # (a) has the dashed imposed flow u/A, peak 1
    dashed = [ln for ln in fig.axes[0].get_lines() if ln.get_linestyle() == "--"]
    assert dashed and np.max(np.abs(dashed[0].get_ydata())) == pytest.approx(
        np.max(np.abs(np.sin(2 * np.pi * 2 * _synthetic_result().profiles["y"] / 20))))


def test_profiles_overlay_and_svg(tmp_path):
    path = tmp_path / "profiles.svg"
    figures.plot_profiles([_synthetic_result(n=1), _synthetic_result(n=2)], path)
    assert path.read_text().lstrip().startswith("<?xml")


def test_no_pyplot_figures_leak(tmp_path, snapshot_input):
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    state, v, contacts, A = snapshot_input
    figures.plot_snapshot(state, v, contacts, A, tmp_path / "a.png")
    figures.plot_profiles(_synthetic_result(), tmp_path / "b.png")
    assert plt.get_fignums() == before


def test_save_is_atomic_on_failure(tmp_path):
    # an existing file survives a failed save and no temporary file is left
    target = tmp_path / "keep.png"
    target.write_bytes(b"old")

    class Broken:
        def savefig(self, target, **kwargs):
            Path(target).write_bytes(b"partial")
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        figures.save_figure(Broken(), target)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.png"]


def test_fit_figure_draws_each_model_over_the_period(tmp_path):
    """plot_fit: the measured points and one curve per fitted model, each
    curve the model's profile on the fine grid (a profile with both lengths
    known: sigma_L = cos(q y) gives cos(q y) / (1 + xi^2 q^2 + (xi^4 - zeta^4) q^4))."""
    from pykolm.fem import compare_models

    L, xi, zeta = 20.0, 1.0, 0.8
    y = (np.arange(40) + 0.5) * L / 40
    q = 2 * np.pi / L
    local = np.cos(q * y) + 0.5 * np.cos(3 * q * y)
    sigma = (np.cos(q * y) / (1 + (xi * q) ** 2 + (xi**4 - zeta**4) * q**4)
             + 0.5 * np.cos(3 * q * y) / (1 + (3 * xi * q) ** 2 + (xi**4 - zeta**4) * (3 * q) ** 4))
    cmp = compare_models(y, sigma, local, L)
    path = tmp_path / "fit.png"
    fig = figures.plot_fit(y, sigma, cmp, L, path, sigma_xy_err=np.full(y.size, 1e-3), title="t")
    assert _is_png(path)
    ax = fig.axes[0]
    curves = {ln.get_label(): ln for ln in ax.get_lines() if len(ln.get_xdata()) == 8 * y.size}
    assert len(curves) == 3 and r"local $\sigma^L$" in curves
    fourth = next(ln for label, ln in curves.items() if label.startswith("4th"))
    fine = np.asarray(fourth.get_xdata())
    exact = (np.cos(q * fine) / (1 + (xi * q) ** 2 + (xi**4 - zeta**4) * q**4)
             + 0.5 * np.cos(3 * q * fine) / (1 + (3 * xi * q) ** 2 + (xi**4 - zeta**4) * (3 * q) ** 4))
    np.testing.assert_allclose(fourth.get_ydata(), exact, atol=1e-4)
    assert "$d_0$" in ax.get_xlabel() and "$k$" in ax.get_ylabel()


def test_new_figure_is_a_sized_figure_on_its_own_canvas(tmp_path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = figures.new_figure((4.0, 3.0))
    assert tuple(fig.get_size_inches()) == (4.0, 3.0)
    assert isinstance(fig.canvas, FigureCanvasAgg)
    fig.add_subplot().plot([0, 1], [1, 0])
    assert figures.save_figure(fig, tmp_path / "f.png").read_bytes().startswith(PNG)


def test_the_analysis_modules_import_no_private_name_of_another():
    """A name with a leading underscore stays inside its module: what one
    module of pykolm.analysis imports from another (`from .X import name`)
    is public."""
    import ast

    folder = Path(figures.__file__).parent
    private = []
    for source in sorted(folder.glob("*.py")):
        for node in ast.walk(ast.parse(source.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
                private += [f"{source.name}: {node.module}.{a.name}" for a in node.names
                            if a.name.startswith("_")]
    assert private == []
