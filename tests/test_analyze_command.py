"""``pykolm analyze`` end to end on a tiny real study (two modes, N = 256,
a short window): the local stresses in each result.h5, analysis.h5 and the
CSVs identical when run twice, the figures, ``pykolm fit`` on a result
afterwards and with --law before, an interrupted analysis, bad input."""
import argparse
import errno
import hashlib
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

import pykolm
from pykolm.analysis.law import CalibratedLaw, StressFit, write_law
from pykolm.analysis import study_analysis as sa
from pykolm.cli import analyze_command, fit_command
from pykolm.study import runner
from pykolm.study.sweep import Sweep, resolve

TINY = dict(kind="kolmogorov", N=256, phi=0.8, amplitude=0.05, window=[0.5, 1.0], n_blocks=4,
            sample_every=5)


def stress_fit(etabar, a, b, c):
    names = ("etabar", "a", "b", "c", "sigma0", "beta")
    return StressFit(parameters=dict(etabar=etabar, a=a, b=b, c=c, sigma0=0.5, beta=1.0),
                     errors={k: 0.01 for k in names}, covariance=[], covariance_order=[],
                     chi2=10.0, dof=10, p_value=0.4, rejected=False, n_points=16)


def law_file(path, rejected=False, etabar=2.0):
    fits = {"sigma_xy": stress_fit(etabar, 0.3, 2.0, 10.0), "sigma_yy": stress_fit(1.0, 0.3, 2.0, 10.0)}
    if rejected:
        fits["sigma_xy"] = StressFit(**{**fits["sigma_xy"].__dict__, "p_value": 1e-6, "rejected": True})
    law = CalibratedLaw(phi_J=0.842, phi_J_interval=(0.84, 0.845), phi_J_interval_2sigma=(0.838, 0.848),
                        phi_J_error=None, phi_J_fixed=False, phi_J_range=(0.83, 0.86), fits=fits,
                        joint={}, profile={}, box={"phi": [0.5, 0.95], "rate": [1e-8, 10.0]})
    return write_law(path, law)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    directory = tmp_path_factory.mktemp("study")
    points = resolve({"part": [{"base": TINY, "grid": {"mode": [1, 2]}}]})
    runner.prepare(Sweep(points=points), directory, dict(workers=1, threads_per_worker=1))
    threads = pykolm.get_num_threads()
    try:
        for point in points:
            assert runner.run_point(directory, point, threads=1)["outcome"] == "done"
    finally:
        pykolm.set_num_threads(threads)
    return directory, law_file(directory / "law.json")


def analyze(argv):
    parser = argparse.ArgumentParser()
    analyze_command.add_command(parser.add_subparsers())
    args = parser.parse_args(["analyze", *map(str, argv)])
    return args.handler(args)


def test_analyze_writes_results_tables_and_figures_identically_twice(study, tmp_path, capsys):
    directory, law = study
    outputs = []
    for out in (tmp_path / "a", tmp_path / "b"):
        assert analyze([directory, "--law", law, "-o", out]) == 0
        outputs.append({p.relative_to(out): p.read_bytes() for p in out.rglob("*")
                        if p.is_file() and p.name != analyze_command.LOG})
    assert outputs[0] == outputs[1]
    out = tmp_path / "a"
    assert {p.name for p in out.glob("*.csv")} == {f"{t}.csv" for t in sa.TABLES}
    frames = sa.read_analysis(out / "analysis.h5")
    assert sorted(frames["alpha"]["mode"]) == [1, 2]
    assert np.all(np.isfinite(frames["alpha"]["alpha_xy"]))
    assert np.all(frames["alpha"]["alpha_xy_err"] > 0)
    eq6 = frames["eq6"]   # two modes: too few q for either Eq. (6) model
    assert list(eq6["status"]) == ["not fitted: 2 distinct q_n, the model needs 3", "fitted"]
    with h5py.File(out / "analysis.h5", "r") as f:
        assert f.attrs["law_file"] == str(law) and f.attrs["law_phi_J"] == 0.842
        assert f.attrs["pykolm_version"] == pykolm.__version__
    figures = {p.name for p in (out / "figures").iterdir()}
    for name in ("fig1b_phi0.8_A0.05_N256", "fig3a_phi0.8_A0.05_N256", "fig4a_phi0.8_N256", "fig4bc"):
        assert {name + ".png", name + ".pdf"} <= figures
    assert not [p for p in out.rglob(".*")]   # no temporary file left
    log = (out / analyze_command.LOG).read_text()
    assert "run " in log and "figures:" in log
    text = capsys.readouterr().out
    assert "pykolm analyze: 2 runs" in text and "without_abs_q" in text
    # each result now holds the local stresses, and pykolm fit takes it as it is
    result = directory / "runs" / frames["runs"]["key"][0] / "result.h5"
    with h5py.File(result, "r") as f:
        assert f["profiles/sigma_local"].attrs["units"] == "k"
        np.testing.assert_allclose(f["profiles/sigma_local"][()],
                                   pykolm.local_stress(pykolm.load_result(result).profiles,
                                                       CalibratedLawOf(law).sigma_xy))
    assert fit_command.main([str(result), "--out", str(tmp_path / "fits")]) == 0
    sha = hashlib.sha256(Path(law).read_bytes()).hexdigest()
    report = json.loads(next((tmp_path / "fits").glob("*_fit.json")).read_text())
    assert report["local_law"]["law_sha256"] == sha   # which law made the fitted sigma_local


def CalibratedLawOf(path):
    from pykolm.analysis.law import load_law
    return load_law(path)


def test_fit_with_law_computes_sigma_local_of_a_bare_result(study, tmp_path):
    directory, law = study
    bare = tmp_path / "bare.h5"
    with h5py.File(next((directory / "runs").glob("*/result.h5")), "r") as src, h5py.File(bare, "w") as dst:
        for key in src:
            if key != "profiles":
                src.copy(src[key], dst, key)
        dst.attrs.update(src.attrs)
        g = dst.create_group("profiles")
        for key in src["profiles"]:
            if "local" not in key:
                src.copy(src["profiles"][key], g, key)
    assert fit_command.main([str(bare), "--out", str(tmp_path / "no-law")]) == 2
    assert fit_command.main([str(bare), "--law", str(law), "--out", str(tmp_path / "fits")]) == 0
    report = json.loads((tmp_path / "fits" / "bare_fit.json").read_text())
    assert report["local_law"]["law_sha256"] == hashlib.sha256(Path(law).read_bytes()).hexdigest()


def test_an_interrupted_analysis_leaves_whole_files(study, tmp_path, monkeypatch, capsys):
    directory, law = study
    out = tmp_path / "out"

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    from pykolm.analysis import paper_figures
    monkeypatch.setattr(paper_figures, "plot_propagator", interrupt)
    assert analyze([directory, "--law", law, "-o", out]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert not [p for p in out.rglob(".*")]
    sa.read_analysis(out / "analysis.h5")   # whole


def test_bad_input_is_one_line_and_status_2(study, tmp_path, capsys):
    directory, law = study
    assert analyze([tmp_path, "--law", law]) == 2
    assert "is not a sweep directory" in capsys.readouterr().err
    assert analyze([directory, "--law", tmp_path / "none.json"]) == 2
    assert "no such law file" in capsys.readouterr().err
    rejected = law_file(tmp_path / "rejected.json", rejected=True)
    assert analyze([directory, "--law", rejected, "-o", tmp_path / "r"]) == 2
    assert "--accept-rejected-law" in capsys.readouterr().err
    assert analyze([directory, "--law", rejected, "-o", tmp_path / "r", "--accept-rejected-law",
                    "--no-figures"]) == 0
    assert "law rejected" in (tmp_path / "r" / analyze_command.LOG).read_text()


def test_a_run_that_cannot_be_analysed_changes_no_result(study, tmp_path, monkeypatch, capsys):
    """The study's runs and a damaged result after them (in key order): status 2,
    and the runs before it keep their result files byte for byte."""
    directory, _ = study
    law = law_file(tmp_path / "other.json", etabar=3.0)   # a law that would change their files
    runs = analyze_command.done_kolmogorov_runs(directory)
    damaged = tmp_path / "damaged" / "result.h5"
    damaged.parent.mkdir()
    damaged.write_bytes(b"a damaged result")
    monkeypatch.setattr(analyze_command, "done_kolmogorov_runs",
                        lambda study: runs + [("zz-damaged", damaged)])
    before = [path.read_bytes() for _, path in runs]
    assert analyze([directory, "--law", law, "-o", tmp_path / "out", "--no-figures"]) == 2
    assert "run zz-damaged:" in capsys.readouterr().err
    assert [path.read_bytes() for _, path in runs] == before
    assert not (tmp_path / "out").exists()


def test_the_local_profiles_record_their_law_and_a_new_law_is_logged(study, tmp_path):
    import hashlib

    directory, law = study
    other = law_file(tmp_path / "other.json", etabar=3.0)
    runs = analyze_command.done_kolmogorov_runs(directory)
    for path, out in ((law, tmp_path / "a"), (other, tmp_path / "b"), (law, tmp_path / "c")):
        assert analyze([directory, "--law", path, "-o", out, "--no-figures"]) == 0
        sha = hashlib.sha256(path.read_bytes()).hexdigest()
        for _, result in runs:
            with h5py.File(result, "r") as f:
                for name in sa.LOCAL_PROFILES:
                    attrs = f[f"profiles/{name}"].attrs
                    assert (attrs["law_sha256"], attrs["law_phi_J"], attrs["law_file"]) == (
                        sha, 0.842, str(path))
        with h5py.File(out / "analysis.h5", "r") as f:
            assert f.attrs["law_sha256"] == sha
    log = (tmp_path / "b" / analyze_command.LOG).read_text()
    old = hashlib.sha256(law.read_bytes()).hexdigest()
    for key, _ in runs:
        assert f"run {key}: local profiles replaced: they were of law {law} (sha256 {old}" in log
    assert "replaced" in (tmp_path / "c" / analyze_command.LOG).read_text()


@pytest.mark.parametrize("code, status", [(errno.ENOSPC, 1), (errno.EIO, 1), (errno.EROFS, 2)])
def test_a_write_that_fails_exits_by_its_cause(study, tmp_path, capsys, monkeypatch, code, status):
    """As every command: the file system failing is 1, a place the user named
    that cannot be written 2, in one line naming the file."""
    import os
    directory, law = study

    def fail(fd):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(os, "fsync", fail)
    assert analyze([directory, "--law", law, "-o", tmp_path / "out", "--no-figures"]) == status
    line = capsys.readouterr().err.strip().splitlines()[-1]
    assert line.startswith("pykolm analyze: error: cannot write ") and errno.errorcode[code] in line
