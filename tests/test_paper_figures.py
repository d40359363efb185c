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


@pytest.fixture(scope="module")
def two_seeds(tmp_path_factory):
    """The runs of modes 1 and 2 (phi = 0.80, A = 1e-2) twice, with independent noise."""
    analyses = []
    for seed in (0, 1):
        directory = tmp_path_factory.mktemp(f"seed{seed}")
        analyses += sa.analyze_runs(synthetic_study(directory, modes=(1, 2), seed=seed), LAW)
    return analyses


def seeds_of_mode(analyses, n):
    runs = sorted((a for a in analyses if a.config.mode == n), key=lambda a: a.key)
    assert len(runs) == 2
    return runs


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


def test_flow_curves_draw_the_seeds_of_a_mode_as_their_mean(two_seeds, tmp_path):
    fig = pf.plot_flow_curves(two_seeds, LAW, tmp_path / "fig1b")
    ax = fig.axes[0]
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[:2] == ["$n=1$", "$n=2$"] and len(texts) == 3   # each n once, and the law
    x, y = ax.get_lines()[0].get_data()
    first, second = seeds_of_mode(two_seeds, 1)
    mean = (first.result.profiles["sigma_xy"] + second.result.profiles["sigma_xy"]) / 2
    np.testing.assert_allclose(y[:-1], mean / 1e-2)
    assert "mean of 2 seeds" in ax.get_title()


def panel_labels(ax):
    return [line.get_label() for line in ax.get_lines()]


def test_stress_profiles_one_panel_per_mode_with_data_diamonds_fits_and_the_local_balance(
        analysed, tmp_path):
    analyses, _, _ = analysed
    fig, note = pf.plot_stress_profiles(group(analyses), LAW, tmp_path / "fig3a")
    check_files(tmp_path / "fig3a")
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == len(MODES)
    assert labels(panels[-1]) == (r"$y/\lambda_n$", "")
    assert labels(panels[0])[1] == r"$\sigma_{xy}/A$ ($k\,t_0/d_0$)"
    balances = 0
    for n, ax in zip(MODES, panels):
        assert ax.get_title(loc="left").startswith(f"$n={n}$, $\\lambda_n={60 / n:.1f}\\,d_0$")
        assert "2nd: $\\xi$ = " in ax.get_title(loc="left") and "$\\zeta$ = " in ax.get_title(loc="left")
        assert len(ax.containers) == 1                                # measured, with error bars
        names = panel_labels(ax)
        for label in (pf.SIGMA_L[0], pf.FITS["2nd"][0], pf.FITS["4th"][0]):
            assert names.count(label) == 1, (n, label, names)
        balances += names.count(pf.BALANCE[0])
        assert ax.get_xlim() == (0.0, 1.0)
    assert (balances, note) == (len(MODES), "") or note.startswith("local FEM balance failed")
    legend = [t.get_text() for t in fig.legends[0].get_texts()]   # one legend, each kind once
    assert legend[:2] == [pf.MEASURED[0], pf.SIGMA_L[0]]
    assert sorted(legend) == sorted(set(legend))
    assert {pf.FITS["2nd"][0], pf.FITS["4th"][0]} <= set(legend)


def test_stress_profiles_draw_the_mean_of_the_seeds_with_the_error_of_the_mean(two_seeds, tmp_path):
    fig, _ = pf.plot_stress_profiles(two_seeds, LAW, tmp_path / "fig3a", with_local_balance=False)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 2
    first, second = seeds_of_mode(two_seeds, 2)
    measured = panels[1].containers[0]
    _, y = measured.lines[0].get_data()
    mean = (first.result.profiles["sigma_xy"] + second.result.profiles["sigma_xy"]) / 2
    np.testing.assert_allclose(y, mean / 1e-2)
    err = np.hypot(first.result.errors["sigma_xy"], second.result.errors["sigma_xy"]) / 2
    segments = measured.lines[2][0].get_segments()
    np.testing.assert_allclose([s[1, 1] - s[0, 1] for s in segments], 2 * err / 1e-2)
    assert "mean of 2 seeds" in panels[1].get_title(loc="left")
    xi = [a.nonlocal_fits.fits["2nd"].xi for a in (first, second)]
    assert f"2nd: $\\xi$ = {np.mean(xi):.2f}" in panels[1].get_title(loc="left")


def test_a_failing_local_balance_is_said_in_the_figure(analysed, tmp_path, monkeypatch):
    analyses, _, _ = analysed
    monkeypatch.setattr(pf, "local_balance", lambda a, law: (None, "Newton did not converge"))
    fig, note = pf.plot_stress_profiles(group(analyses), LAW, tmp_path / "fig3a")
    assert note == "local FEM balance failed for n=1, 2, 3, 4: Newton did not converge"
    assert note in [t.get_text() for t in fig.texts]
    assert not any(pf.BALANCE[0] in panel_labels(ax) for ax in fig.axes)


def test_the_local_balance_is_of_the_runs_diameter_ratio(analysed, monkeypatch):
    """The migration balance converts phi to the number density with the run's
    dL/dS, so a run of another ratio than the paper's gets its own."""
    import dataclasses

    import pykolm.fem

    analyses, _, _ = analysed
    run = group(analyses)[0]
    seen = {}
    monkeypatch.setattr(pykolm.fem, "solve_local_balance", lambda *a, **kw: seen.update(kw))
    for ratio in (1.4, 2.0):
        other = dataclasses.replace(run, result=dataclasses.replace(
            run.result, config=run.config.replace(ratio=ratio)))
        pf.local_balance(other, LAW)
        assert seen["ratio"] == ratio and seen["phi_mean"] == run.mean_phi


def test_stress_profiles_by_phi_one_series_per_phi(analysed, tmp_path):
    analyses, _, _ = analysed
    runs = [a for a in analyses if a.config.mode == 2 and a.config.amplitude == 1e-2]
    fig = pf.plot_stress_profiles_by_phi(runs, tmp_path / "fig3b")
    check_files(tmp_path / "fig3b")
    ax = fig.axes[0]
    assert len(ax.containers) == 2                                # measured, per phi
    fits = [label for label in panel_labels(ax) if label.lstrip("_").startswith("4th-order")]
    assert len(fits) == 2 and sum(not label.startswith("_") for label in fits) == 1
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
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert {"0.1", "0.2", "0.3", "0.4"} <= set(ticks)                # plain numbers, not 10^k
    assert all(float(t) == pytest.approx(v) for t, v in zip(ticks, ax.get_xticks()))
    assert len(ax.containers) == 2                                  # one A each
    eq6_lines = [line for line in ax.get_lines() if line.get_label().startswith("Eq. (6)")]
    assert len(eq6_lines) == 2
    row = eq6[(eq6["phi"] == 0.80) & (eq6["amplitude"] == 1e-2) & (eq6["model"] == "with_abs_q")].iloc[0]
    q, a = eq6_lines[1].get_data()                                  # amplitudes in order: 1e-3, 1e-2
    np.testing.assert_allclose(a, row["alpha0"] + row["psi"] * q - row["xi_squared"] * q ** 2)
    assert inset.get_xscale() == "log" and inset.get_yscale() == "log"
    assert labels(inset) == (r"$q_n$ ($1/d_0$)", r"$\hat\alpha/\hat\alpha(0)-1$")
    assert len(inset.get_lines()) == 3                              # two A and the slope-1 line
    q, slope = inset.get_lines()[-1].get_data()
    np.testing.assert_allclose(np.diff(np.log(slope)) / np.diff(np.log(q)), 1.0)
    top = max(line.get_data()[1].max() for line in eq6_lines)       # the inset's room is free
    assert ax.get_ylim()[1] > top + 0.8 * (top - ax.get_ylim()[0])


def test_propagator_combines_the_seeds_at_one_q(two_seeds, tmp_path):
    frames = sa.tables(two_seeds)
    fig = pf.plot_propagator(frames["alpha"], frames["eq6"], tmp_path / "fig4a")
    measured, = fig.axes[0].containers
    q, a = (np.asarray(v, dtype=float) for v in measured.lines[0].get_data())
    alpha = frames["alpha"].sort_values("q_n")
    assert len(q) == 2 and len(alpha) == 4
    expected = alpha.groupby("q_n")["alpha_xy"].mean()
    np.testing.assert_allclose(q, expected.index.to_numpy(dtype=float))
    np.testing.assert_allclose(a, expected.to_numpy())
    assert "mean of 2 seeds" in measured.get_label()


def test_lengths_against_phi_and_amplitude(analysed, tmp_path):
    _, frames, _ = analysed
    fig = pf.plot_lengths(frames["lengths"], tmp_path / "fig4bc")
    check_files(tmp_path / "fig4bc")
    ax_phi, ax_a = fig.axes
    assert labels(ax_phi) == (r"$\phi$", r"length ($d_0$)")
    assert labels(ax_a) == (r"$A$ ($d_0/t_0$)", r"length ($d_0$)")
    assert ax_a.get_xscale() == "log"
    lengths = frames["lengths"]
    for ax, series in ((ax_phi, "amplitude"), (ax_a, "phi")):   # one per series value and length
        drawn = sum(np.isfinite(lengths[lengths[series] == v][col]).any()
                    for v in lengths[series].unique() for col, *_ in pf.LENGTHS)
        assert len(ax.containers) == drawn >= 6
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        shown = [label for col, _, label, *_ in pf.LENGTHS if np.isfinite(lengths[col]).any()]
        assert legend[:len(shown)] == shown                     # each length's symbol once
        assert len(legend) == len(shown) + 2                    # and the colour of each series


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
