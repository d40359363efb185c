"""The reproduction driver (examples/reproduce_paper/run.py) end to end on a miniature of
the study: a 3 x 4 shear calibration grid and Kolmogorov runs of two modes, tiny N and
short windows; sweep -> calibrate -> analyze -> report into a temporary directory."""
import importlib.util
import json
import re
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "reproduce_paper"

MINIATURE = """\
[[part]]
[part.base]
kind = "shear"
N = 64
window = [0.5, 2.0]
samples = 40
n_blocks = 8
[part.grid]
phi = [0.78, 0.80, 0.82]
rate = [1e-3, 3e-3, 1e-2, 3e-2]

[[part]]
[part.base]
kind = "kolmogorov"
N = 256
phi = 0.80
amplitude = 0.05
window = [0.5, 1.0]
n_blocks = 4
sample_every = 5
[part.grid]
mode = [1, 2]
"""


def _module(name):
    spec = importlib.util.spec_from_file_location(f"reproduce_paper_{name}", EXAMPLE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The miniature study run twice through the driver's steps; (directory, page, outputs)."""
    run = _module("run")
    root = tmp_path_factory.mktemp("reproduction")
    sweep_file = root / "mini.toml"
    sweep_file.write_text(MINIATURE)
    directory, page = root / "study", root / "page" / "REPRODUCTION.md"
    plan = run.steps(sweep_file, directory, workers=1, progress=False)
    first = run.run_steps(plan, report_args=["-o", str(page)])
    first_page = page.read_text()
    second = run.run_steps(plan, report_args=["-o", str(page)])
    return directory, page, (first, second, first_page)


def test_every_step_ran_and_left_its_files(study):
    directory, page, (first, second, _) = study
    assert (first, second) == (0, 0)
    assert (directory / "law.json").exists()
    for name in ("analysis.h5", "alpha.csv", "eq6.csv", "nonlocal_fits.csv", "lengths.csv"):
        assert (directory / "analysis" / name).exists(), name
    figures = page.parent / "reproduction"
    assert (figures / "fig1a_snapshot.png").exists() and (figures / "fig2_profiles.png").exists()
    assert list(figures.glob("fig1b_*.png")) and list(figures.glob("law_*.png"))


def test_running_again_runs_nothing_twice(study):
    import pykolm

    directory, _, (_, _, first_page) = study
    runs = pykolm.load_sweep(directory)
    assert len(runs) == 14 and (runs["status"] == "done").all()
    assert (runs["attempts"] == 1).all(), runs[["key", "attempts"]]
    for log in directory.glob("runs/*/run.log"):
        assert len([l for l in log.read_text().splitlines() if " start " in l]) == 1, log


def test_the_page_carries_the_files_numbers(study):
    import pandas as pd

    directory, page, (_, _, first_page) = study
    text = page.read_text()
    law = json.loads((directory / "law.json").read_text())
    assert f"phi_J = **{law['phi_J']:.5f}**" in text
    lo, hi = law["phi_J_interval"]
    assert f"[{lo:.5f}, {hi:.5f}]" in text
    assert f"{law['sigma_xy']['chi2']:.4g}/{law['sigma_xy']['dof']}" in text
    assert "**It was made from the study `study`** (14 points, 14\ndone; Kolmogorov runs at N = 256)" in text
    alpha = pd.read_csv(directory / "analysis" / "alpha.csv").sort_values("mode")
    report = _module("report")
    for _, row in alpha.iterrows():   # one seed: the table's value is the run's
        assert f"| {int(row['mode'])} | {row['q_n']:.3f} | {report.pm(row['alpha_xy'], row['alpha_xy_err'])} |" in text
    for heading in ("## Fig. 1a", "## Fig. 1b", "## Fig. 2a-d", "## Fig. 3a", "## Fig. 3b", "## Fig. 4a",
                    "## Fig. 4b-c", "## Where we differ", "### The normal-stress propagator",
                    "### phi above phi_J", "### Is the |q| term real?", "### Finite size"):
        assert heading in text, heading
    assert text.count("Not run yet: beyond.toml.") == 3
    # every image the page shows is beside it
    for target in re.findall(r"!\[[^]]*\]\(([^)]+)\)", text):
        assert (page.parent / target).exists(), target
    # the same files give the same page (the commands line names the same paths)
    assert text == first_page


def test_the_sweep_files_parse():
    from pykolm.study.sweep import load_sweep_file

    sizes = {name: load_sweep_file(EXAMPLE / f"{name}.toml").points for name in ("laptop", "paper", "beyond")}
    paper = [p for p in sizes["paper"] if p.kind == "kolmogorov"]
    assert {p.config["N"] for p in paper} == {131072}
    assert sorted({p.config["mode"] for p in paper}) == list(range(1, 21))
    assert len(sizes["laptop"]) == 95


def test_a_failing_step_stops_the_driver(tmp_path, capsys):
    run = _module("run")
    plan = run.steps(tmp_path / "missing.toml", tmp_path / "study", workers=1, progress=False)
    assert run.run_steps(plan) == 2
    assert not (tmp_path / "study" / "law.json").exists()
    assert "sweep exited with status 2; stopped" in capsys.readouterr().err
