"""``pykolm calibrate`` on a tiny real shear sweep (N = 64, pykolm.study's
runner): law.json written and loaded back, the runs left out listed with
their reasons, the law warning outside its box, --strict, and a damaged
law.json refused by name."""
import argparse
import json
import warnings

import numpy as np
import pytest

from pykolm.analysis.law import load_law
from pykolm.cli import calibrate_command
from pykolm.runs.shear import load_shear_result
from pykolm.study import catalog, runner
from pykolm.study.sweep import Sweep, resolve

SHEAR = dict(kind="shear", N=64, window=[0.3, 1.0], samples=40, n_blocks=8)
PHIS, RATES = [0.78, 0.80, 0.82, 0.86, 0.88], [1e-3, 3e-3, 1e-2]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """15 done shear runs on both sides of jamming and one pending."""
    directory = tmp_path_factory.mktemp("shear-sweep")
    points = resolve({"part": [{"base": SHEAR, "grid": {"phi": PHIS, "rate": RATES}},
                               {"base": {**SHEAR, "phi": 0.84, "rate": 1e-2}}]})
    runner.prepare(Sweep(points=points), directory, dict(workers=1, threads_per_worker=1))
    for point in points[:-1]:
        assert runner.run_point(directory, point, threads=1)["outcome"] == "done"
    return directory, points


def calibrate(argv):
    parser = argparse.ArgumentParser(prog="pykolm")
    calibrate_command.add_command(parser.add_subparsers())
    args = parser.parse_args(["calibrate", *argv])
    return args.handler(args)


def test_calibrate_writes_law_json_that_loads_back(sweep, tmp_path, capsys):
    directory, points = sweep
    out = tmp_path / "law.json"
    code = calibrate([str(directory), "-o", str(out), "--phi-J", "0.842"])
    text = capsys.readouterr().out
    frame = catalog.load_sweep(directory)
    steady = frame[(frame["status"] == "done") & (frame["steady"] == True)]   # noqa: E712
    d = json.loads(out.read_text())
    assert d["phi_J"] == 0.842 and d["phi_J_fixed"] and d["phi_J_interval"] == [0.842, 0.842]
    assert len(d["points"]["used"]) == len(steady) >= 10
    left = {p["key"]: p for p in d["points"]["left_out"]}
    assert left[points[-1].key] == dict(key=points[-1].key, phi=0.84, rate=1e-2, reason="status pending")
    assert f"left out     {points[-1].key} phi=0.84 rate=0.01: status pending" in text
    # the numbers are those of the runs' own result files
    p = d["points"]["used"][0]
    shear = load_shear_result(directory / catalog.RUNS / p["key"] / "result.h5")
    assert (p["sigma_xy"], p["sigma_xy_err"], p["phi"]) == (shear.mean["sigma_xy"], shear.err["sigma_xy"],
                                                            shear.config.phi)
    assert d["box"] == {"phi": [min(PHIS), max(PHIS)], "rate": [min(RATES), max(RATES)]}
    assert d["source"]["sweep"] == str(directory.resolve()) and d["source"]["pykolm_version"]
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        law = load_law(out)
    rejected = law.rejected
    assert rejected == [name for name in ("sigma_xy", "sigma_yy") if d[name]["rejected"]]
    assert [str(w.message) for w in record if "reject" in str(w.message)] == (
        [f"{str(out)!r}: the data reject the fit of " + ", ".join(
            f"{n} (chi2/dof = {d[n]['chi2']:.4g}/{d[n]['dof']}, p = {d[n]['p_value']:.2g})" for n in rejected)]
        if rejected else [])
    assert code == 0 and (("REJECTED" in text) == bool(rejected))
    assert calibrate([str(directory), "-o", str(out), "--phi-J", "0.842", "--strict", "--no-figures"]) == (
        1 if rejected else 0)
    for stem in ("law_flow_curves", "law_collapse", "law_residuals", "law_profile"):
        assert (tmp_path / f"{stem}.png").stat().st_size > 0 and (tmp_path / f"{stem}.pdf").stat().st_size > 0
    # evaluated where a Kolmogorov run's high-shear nodes are: outside the box, said how far
    phi = np.array([0.74, 0.77, 0.80])
    with pytest.warns(RuntimeWarning, match=r"phi = 0.74-0.77 at 2 of 3 points \(up to 0.04 below the box 0.78-0.88\)"):
        law.stress(phi, 1e-3)
    assert law.sigma_yy.stress(0.80, 3e-3) == pytest.approx(
        np.mean([q["sigma_yy"] for q in d["points"]["used"] if q["phi"] == 0.80 and q["rate"] == 3e-3]), rel=0.5)


def test_a_damaged_law_json_is_refused_by_name(sweep, tmp_path):
    directory, _ = sweep
    out = tmp_path / "law.json"
    assert calibrate([str(directory), "-o", str(out), "--phi-J", "0.842", "--no-figures"]) in (0, 1)
    out.write_text(out.read_text()[:200])
    with pytest.raises(ValueError, match=f"'{out}' is not a readable pykolm law file: not JSON"):
        load_law(out)


def test_refusals(tmp_path):
    from pykolm.cli.common import CLIError
    with pytest.raises(CLIError, match="is not a directory"):
        calibrate([str(tmp_path / "none")])
    with pytest.raises(FileNotFoundError, match="is not a sweep directory"):
        calibrate([str(tmp_path)])
    (tmp_path / "runs").mkdir()
    with pytest.raises(ValueError, match="no shear run is usable"):
        calibrate([str(tmp_path)])
