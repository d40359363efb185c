"""The paper's figures of an analysis (pykolm.analysis.paper_figures) on a
synthetic study: each file exists and reads back as an image, the axes are
labelled with units, and each figure holds the curves it should."""
import matplotlib.image
import numpy as np
import pytest

from pykolm.analysis import paper_figures as pf
from pykolm.analysis import study_analysis as sa
from test_study_analysis import LAW, synthetic_study

MODES = (1, 2, 3, 4)


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    directory = tmp_path_factory.mktemp("study")
    runs = synthetic_study(directory, modes=MODES, amplitudes=(1e-2, 1e-3), phis=(0.80, 0.82))
    analyses = sa.analyze_runs(runs, LAW)
    return analyses, sa.tables(analyses), directory


def group(analyses, phi=0.80, A=1e-2):
    return [a for a in analyses if a.config.phi == phi and a.config.amplitude == A]


def check_files(stem):
    for fmt in pf.FORMATS:
        path = stem.with_name(stem.name + "." + fmt)
        assert path.is_file() and path.stat().st_size > 1000, path
    image = matplotlib.image.imread(stem.with_name(stem.name + ".png"))
    assert image.ndim == 3 and min(image.shape[:2]) > 200


def labels(ax):
    return ax.get_xlabel(), ax.get_ylabel()


def test_flow_curves_one_closed_curve_per_mode_and_the_law(analysed, tmp_path):
    analyses, _, _ = analysed
    fig = pf.plot_flow_curves(group(analyses), LAW, tmp_path / "fig1b")
    check_files(tmp_path / "fig1b")
    ax = fig.axes[0]
    assert labels(ax) == (r"$\dot\gamma/A$ ($1/d_0$)", r"$\sigma_{xy}/A$ ($k\,t_0/d_0$)")
    lines = ax.get_lines()
    assert len(lines) == len(MODES) + 1
    for line in lines[:-1]:   # parametric over the period: closed
        x, y = line.get_data()
        assert x[0] == x[-1] and y[0] == y[-1]
    law_x, law_y = lines[-1].get_data()
    phi = np.mean([a.mean_phi for a in group(analyses)])
    np.testing.assert_allclose(law_y, LAW.sigma_xy.stress(phi, law_x * 1e-2) / 1e-2)
    assert [t.get_text() for t in ax.get_legend().get_texts()][:2] == ["$n=1$", "$n=2$"]


def test_stress_profiles_hold_data_diamonds_fits_and_the_local_balance(analysed, tmp_path):
    analyses, _, _ = analysed
    fig, note = pf.plot_stress_profiles(group(analyses), LAW, tmp_path / "fig3a")
    check_files(tmp_path / "fig3a")
    ax = fig.axes[0]
    assert labels(ax) == (r"$y/\lambda_n$", r"$\sigma_{xy}/A$ ($k\,t_0/d_0$)")
    assert len(ax.containers) == len(MODES)               # measured, with error bars
    names = [line.get_label() for line in ax.get_lines()]
    assert sum(n.startswith(r"$\sigma^L$") for n in names) == len(MODES)
    assert sum(n.startswith("2nd order") for n in names) == len(MODES)
    assert sum(n.startswith("4th order") for n in names) == len(MODES)
    balance = [n for n in names if n.startswith("local FEM balance")]
    assert (len(balance), note) in ((1, ""),) or (not balance and note.startswith("local FEM balance failed"))


def test_a_failing_local_balance_is_said_in_the_figure(analysed, tmp_path, monkeypatch):
    analyses, _, _ = analysed
    monkeypatch.setattr(pf, "local_balance", lambda a, law: (None, "Newton did not converge"))
    fig, note = pf.plot_stress_profiles(group(analyses), LAW, tmp_path / "fig3a")
    assert note == "local FEM balance failed for n=4: Newton did not converge"
    assert note in [t.get_text() for t in fig.axes[0].texts]
    assert not any(line.get_label().startswith("local FEM") for line in fig.axes[0].get_lines())


def test_stress_profiles_by_phi_one_series_per_phi(analysed, tmp_path):
    analyses, _, _ = analysed
    runs = [a for a in analyses if a.config.mode == 2 and a.config.amplitude == 1e-2]
    fig = pf.plot_stress_profiles_by_phi(runs, tmp_path / "fig3b")
    check_files(tmp_path / "fig3b")
    ax = fig.axes[0]
    assert len(ax.containers) == 2                                # measured, per phi
    assert sum(line.get_label().startswith("4th order") for line in ax.get_lines()) == 2
    assert labels(ax)[0] == r"$y/\lambda_n$"


def test_propagator_per_amplitude_with_eq6_and_the_inset(analysed, tmp_path):
    _, frames, _ = analysed
    alpha, eq6 = frames["alpha"], frames["eq6"]
    fig = pf.plot_propagator(alpha[alpha["phi"] == 0.80], eq6[eq6["phi"] == 0.80], tmp_path / "fig4a")
    check_files(tmp_path / "fig4a")
    ax = fig.axes[0]
    inset, = ax.child_axes
    assert labels(ax) == (r"$q_n$ ($1/d_0$)", r"$\hat\alpha(q_n)$")
    assert ax.get_xscale() == "log"
    assert len(ax.containers) == 2                                  # one A each
    eq6_lines = [line for line in ax.get_lines() if line.get_label().startswith("Eq. (6)")]
    assert len(eq6_lines) == 2
    row = eq6[(eq6["phi"] == 0.80) & (eq6["amplitude"] == 1e-2) & (eq6["model"] == "with_abs_q")].iloc[0]
    q, a = eq6_lines[1].get_data()                                  # amplitudes in order: 1e-3, 1e-2
    np.testing.assert_allclose(a, row["alpha0"] + row["psi"] * q - row["xi2"] * q ** 2)
    assert inset.get_xscale() == "log" and inset.get_yscale() == "log"
    assert labels(inset) == (r"$q_n$ ($1/d_0$)", r"$\hat\alpha/\hat\alpha(0)-1$")
    assert len(inset.get_lines()) == 3                              # two A and the slope-1 line
    q, slope = inset.get_lines()[-1].get_data()
    np.testing.assert_allclose(np.diff(np.log(slope)) / np.diff(np.log(q)), 1.0)


def test_lengths_against_phi_and_amplitude(analysed, tmp_path):
    _, frames, _ = analysed
    fig = pf.plot_lengths(frames["lengths"], tmp_path / "fig4bc")
    check_files(tmp_path / "fig4bc")
    ax_phi, ax_a = fig.axes
    assert labels(ax_phi) == (r"$\phi$", r"length ($d_0$)")
    assert labels(ax_a) == (r"$A$ ($d_0/t_0$)", r"length ($d_0$)")
    assert ax_a.get_xscale() == "log"
    n_lengths = sum(np.isfinite(frames["lengths"][col]).any() for col, *_ in pf.LENGTHS)
    assert len(ax_phi.containers) == 2 * n_lengths   # per A and length
    assert len(ax_a.containers) == 2 * n_lengths     # per phi and length
    assert n_lengths >= 3


def test_write_figures_writes_every_figure_of_the_study(analysed, tmp_path):
    analyses, frames, _ = analysed
    stems, notes = pf.write_figures(analyses, frames, LAW, tmp_path, with_local_balance=False)
    names = sorted(s.name for s in stems)
    assert names == sorted(
        [f"fig1b_phi{p:g}_A{a:g}_N4096" for p in (0.80, 0.82) for a in (1e-2, 1e-3)]
        + [f"fig3a_phi{p:g}_A{a:g}_N4096" for p in (0.80, 0.82) for a in (1e-2, 1e-3)]
        + [f"fig3b_A{a:g}_N4096_n{n}" for a in (1e-2, 1e-3) for n in MODES]
        + ["fig4a_phi0.8_N4096", "fig4a_phi0.82_N4096", "fig4bc"])
    for stem in stems:
        check_files(stem)
    assert len(notes) == 4 and all("--no-local-balance" in n for n in notes)
    pdf = (tmp_path / "fig4bc.pdf").read_bytes()
    pf.plot_lengths(frames["lengths"], tmp_path / "fig4bc")
    assert (tmp_path / "fig4bc.pdf").read_bytes() == pdf
