"""The catalogue of a sweep directory (pykolm.study.catalog) and the ``pykolm
sweep`` / ``pykolm status`` commands: statuses, parameters and summary
numbers read back from the run directories, checked against the results'
own loaders; the commands' output and exit codes."""
import importlib
import json
import math
import os
import socket
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

import pykolm
from pykolm.study import catalog, runner
from pykolm.runs.shear import load_shear_result
from pykolm.study.sweep import Sweep, load_sweep_file, resolve
from pykolm.cli.sweep_commands import add_commands

TINY = dict(kind="kolmogorov", N=64, phi=0.8, mode=1, amplitude=0.05, window=[0.5, 1.0], n_blocks=4,
            sample_every=5)
SHEAR = dict(kind="shear", N=64, phi=0.8, rate=0.01, window=[0.05, 0.1], samples=20, n_blocks=4)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A sweep directory with two done Kolmogorov runs, a done shear run, a
    failed run, a pending one and one a live process holds."""
    directory = tmp_path_factory.mktemp("sweep")
    points = resolve({"part": [{"base": TINY, "grid": {"seed": [0, 1, 2, 3, 4]}},
                               {"base": SHEAR}]})
    sweep = Sweep(points=points)
    runner.prepare(sweep, directory, dict(workers=1, threads_per_worker=1))
    done, failed, pending, running, shear = points[0], points[1], points[2], points[3], points[5]
    threads = pykolm.get_num_threads()
    try:
        for point in (done, points[4], shear):
            assert runner.run_point(directory, point, threads=1)["outcome"] == "done"
        (directory / catalog.RUNS / failed.key / "checkpoint.npz").write_bytes(b"damaged")
        assert runner.run_point(directory, failed, threads=1)["outcome"] == "failed"
    finally:
        pykolm.set_num_threads(threads)
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    (directory / catalog.RUNS / running.key / catalog.LOCK).write_text(json.dumps(dict(
        host=socket.gethostname(), pid=holder.pid, start=catalog.process_start(holder.pid), token="t")))
    yield directory, dict(done=done, failed=failed, pending=pending, running=running, shear=shear)
    holder.kill()
    holder.wait()


def test_one_row_per_run_with_its_status_and_parameters(swept):
    directory, points = swept
    frame = pykolm.study.catalog.load_sweep(directory).set_index("key")
    assert len(frame) == 6
    for status in ("done", "failed", "pending", "running"):
        assert frame.loc[points[status].key, "status"] == status
    assert frame.loc[points["shear"].key, "status"] == "done"
    assert sorted(frame["seed"].astype(int)) == [0, 0, 1, 2, 3, 4]
    row = frame.loc[points["done"].key]
    for name, value in points["done"].config.items():
        assert row[name] == value or (isinstance(value, list) and json.loads(json.dumps(row[name])) == value)
    assert row["particle_steps"] == 64 * 200
    assert "not a readable checkpoint" in frame.loc[points["failed"].key, "error"]


def test_summary_numbers_are_those_of_the_result_files(swept):
    directory, points = swept
    frame = catalog.load_sweep(directory).set_index("key")
    key = points["done"].key
    row, result = frame.loc[key], pykolm.load_result(directory / catalog.RUNS / key / "result.h5")
    for name in ("v_x", "sigma_xy", "phi"):
        for m in (1, 2, 3):
            assert row[f"{name}_c{m}"] == pytest.approx(abs(result.fourier[name][m - 1]), rel=1e-15)
            assert row[f"{name}_c{m}_err"] == result.fourier_err[name][m - 1]
    assert row["mean_sigma_yy"] == pytest.approx(np.mean(result.profiles["sigma_yy"]), rel=1e-15)
    assert row["momentum_residual"] == result.momentum_residual
    assert bool(row["steady"]) == result.steady["steady"]
    for name in ("wall_time", "threads_used", "pykolm_version", "pykolm_source"):
        assert row[name] == result.metadata[name]
    assert row["threads_used"] == 1
    key = points["shear"].key
    row, shear = frame.loc[key], load_shear_result(directory / catalog.RUNS / key / "result.h5")
    for name in ("sigma_xy", "sigma_yy", "pressure", "contact_number"):
        assert row[f"steady_{name}"] == shear.mean[name]
        assert row[f"steady_{name}_err"] == shear.err[name]
    assert row["power_residual"] == shear.power_residual and row["kind"] == "shear"
    assert math.isnan(frame.loc[points["pending"].key, "v_x_c1"])


def test_the_catalogue_files_hold_the_frame(swept):
    directory, _ = swept
    written = catalog.write_catalog(directory)
    assert written[0] == directory / catalog.CATALOG_CSV
    csv = pd.read_csv(written[0])
    frame = catalog.load_sweep(directory)
    assert list(csv["key"]) == list(frame["key"]) and list(csv["status"]) == list(frame["status"])
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        assert not (directory / catalog.CATALOG_PARQUET).exists()
    else:
        assert pd.read_parquet(written[1])["key"].tolist() == frame["key"].tolist()


STUDY = textwrap.dedent("""
    [base]
    kind = "kolmogorov"
    N = 64
    phi = 0.8
    mode = 1
    window = [0.5, 1.0]
    n_blocks = 4
    sample_every = 5
    [grid]
    amplitude = [0.05, 0.025]
    """)


def pykolm_main(argv):
    """pykolm.cli.main with the sweep and status commands (added as cli/main.py adds them)."""
    cli = importlib.import_module("pykolm.cli.main")  # the module: pykolm.cli.main is its main()
    parser = cli.build_parser(with_fit=False)
    sub = parser._subparsers._group_actions[0]   # the sub-commands
    if "sweep" not in sub.choices:
        add_commands(sub)
    original = cli.build_parser
    cli.build_parser = lambda with_fit=True: parser
    try:
        return cli.main(argv)
    finally:
        cli.build_parser = original


def test_status_prints_counts_failures_and_time_left(swept, capsys):
    directory, points = swept
    assert pykolm_main(["status", str(directory)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"sweep {directory}: 6 runs: 3 done, 1 failed, 1 running, 1 pending"
    assert out[1].startswith(f"  failed {points['failed'].key}: ValueError: ")
    assert "not a readable checkpoint" in out[1]
    # three runs of 64 x 200 steps are left, at the done runs' particle-steps per second
    frame = catalog.load_sweep(directory)
    done = frame[frame["status"] == "done"]
    left = frame[frame["status"] != "done"]["particle_steps"].sum()
    seconds = left / (done["particle_steps"].sum() / done["wall_time"].sum())
    assert out[2] == (f"  time left: about {catalog.format_seconds(seconds)} ({left:.3g} particle-steps "
                      f"at {done['particle_steps'].sum() / done['wall_time'].sum():.3g} per second per "
                      "run, 1 worker)")
    assert out[3] == "  1 sweep file in this directory; the latest ran with 1 worker"
    assert pykolm_main(["status", str(directory / "nowhere")]) == 2
    assert "is not a sweep directory" in capsys.readouterr().err


def test_sweep_command_refuses_bad_files_before_running_and_dry_runs(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[base]\nkind = "kolmogorov"\n[grid]\nmode = []\n')
    assert pykolm_main(["sweep", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "mode is an empty axis" in err
    assert not (tmp_path / "bad").exists()
    good = tmp_path / "study.toml"
    good.write_text(STUDY)
    assert pykolm_main(["sweep", str(good), "--dry-run", "--workers", "2"]) == 0
    out = capsys.readouterr().out.splitlines()
    keys = [p.key for p in load_sweep_file(good).points]
    assert out[0] == f"2 points -> {tmp_path / 'study'}/runs/KEY"
    assert [line.split()[0] for line in out[2:4]] == keys
    assert "pending" in out[2] and "1.28e+04" in out[2] and "2.56e+04" in out[3]
    assert out[4].startswith("total 3.84e+04 particle-steps, estimated CPU time ")
    assert out[4].endswith("on 2 workers x 1 thread")
    assert not (tmp_path / "study").exists()
    assert pykolm_main(["sweep", str(good), "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"]) == 2
    assert "--workers is the local cluster's" in capsys.readouterr().err


def prepared(directory, text, workers):
    """A sweep file `text` prepared in `directory` (as `pykolm sweep` does before running)."""
    path = directory.parent / f"{directory.name}-{workers}.toml"
    path.write_text(text)
    sweep = load_sweep_file(path)
    runner.prepare(sweep, directory, dict(workers=workers, threads_per_worker=1))
    return sweep


def test_status_names_each_damaged_run_folder_and_counts_it(tmp_path, capsys):
    directory = tmp_path / "sweep"
    sweep = prepared(directory, STUDY, 1)
    broken, fine = sweep.points
    (directory / catalog.RUNS / broken.key / catalog.POINT).write_text('{"kind": "kolmogorov", ')
    (directory / catalog.RUNS / "stray").mkdir()
    assert pykolm_main(["status", str(directory)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"sweep {directory}: 3 runs: 0 done, 0 failed, 0 running, 1 pending, 2 damaged"
    assert out[1].startswith(f"  damaged {broken.key}: its point.json is not JSON (")
    assert out[2] == "  damaged stray: it has no point.json"
    assert out[3] == "  time left: unknown (no finished run to take a rate from; 2 damaged runs not counted)"
    (directory / catalog.RUNS / fine.key / catalog.POINT).write_text('{"kind": "sphere", "config": {}}')
    assert pykolm_main(["status", str(directory)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"sweep {directory}: 3 runs: 0 done, 0 failed, 0 running, 0 pending, 3 damaged"
    assert f"  damaged {fine.key}: its point.json has kind 'sphere', not one of kolmogorov, shear" in out
    assert "  time left: unknown (3 damaged runs)" in out
    assert list(catalog.load_sweep(directory)["key"]) == []


def test_status_of_a_directory_without_runs_says_so(tmp_path, capsys):
    (tmp_path / catalog.RUNS).mkdir()
    assert pykolm_main(["status", str(tmp_path)]) == 0
    assert capsys.readouterr().out == f"sweep {tmp_path}: no runs (0 sweep files)\n"


def test_every_sweep_file_run_into_a_directory_is_kept(tmp_path, capsys):
    """Two sweeps sharing a directory: each file and how it ran stay under
    sweeps/ by the sha256 of its text; sweep.toml and sweep.json are the
    latest's, whose workers the time left is shared by."""
    import hashlib
    directory = tmp_path / "sweep"
    other = STUDY.replace("[0.05, 0.025]", "[0.05, 0.0125]")
    first, second = prepared(directory, STUDY, 3), prepared(directory, other, 2)
    digest = {text: hashlib.sha256(text.encode()).hexdigest()[:16] for text in (STUDY, other)}
    kept = directory / catalog.SWEEPS
    assert sorted(p.name for p in kept.iterdir()) == sorted(f"{d}.{e}" for d in digest.values()
                                                            for e in ("toml", "json"))
    for text, sweep, workers in ((STUDY, first, 3), (other, second, 2)):
        assert (kept / f"{digest[text]}.toml").read_text() == text
        record = json.loads((kept / f"{digest[text]}.json").read_text())
        assert record["workers"] == workers and record["points"] == [p.key for p in sweep.points]
        assert record["sweep_hash"] == digest[text]
    assert (directory / catalog.SWEEP_FILE).read_text() == other
    assert json.loads((directory / catalog.SWEEP_INFO).read_text())["workers"] == 2
    assert pykolm_main(["status", str(directory)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"sweep {directory}: 3 runs: 0 done, 0 failed, 0 running, 3 pending"
    assert out[-1] == "  2 sweep files in this directory; the latest ran with 2 workers"
    prepared(directory, STUDY, 1)   # the first again: no new file, it is the latest
    assert len(list(kept.glob("*.toml"))) == 2
    assert (directory / catalog.SWEEP_FILE).read_text() == STUDY
