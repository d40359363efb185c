"""The pykolm command line: version, help, a tiny run end to end, show, error paths.

One tiny run (N = 64, phi = 0.5, A = 0.05, n = 1, 0.5 <= A t/d0 <= 1, one
thread) is shared by the module; exit statuses are checked in a subprocess
(``python -m pykolm``), the rest in-process through ``cli.main``.
"""
import dataclasses
import errno
import os
import subprocess
import sys

import numpy as np
import pytest

import pykolm
from pykolm import cli
from pykolm.runs.checkpoint import write_checkpoint
from pykolm.runs.config import KolmogorovConfig

PNG = b"\x89PNG\r\n\x1a\n"
TINY = """\
N = 64
phi = 0.5
amplitude = 0.05
window = [0.5, 1.0]
dt = 0.1
mode = 1
threads = 1
"""


def pykolm_cmd(*args, cwd=None):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", "pykolm", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def write_config(path, text):
    path.write_text(text)
    return path


@pytest.fixture
def copied_run(tiny_run, tmp_path):
    """(config, a copy of tiny_run's output) to damage or overwrite."""
    import shutil
    config, out = tiny_run
    shutil.copytree(out, tmp_path / "run")
    return config, tmp_path / "run"


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli")
    config = write_config(root / "tiny.toml", TINY)
    out = root / "run"
    status = cli.main(["run", str(config), "--output", str(out), "--no-progress"])
    assert status == 0
    return config, out


# --------------------------------------------------------------------------- basics

def test_version():
    r = pykolm_cmd("--version")
    assert r.returncode == 0
    assert r.stdout.strip() == f"pykolm {pykolm.__version__}"


def test_run_help_lists_every_config_key(capsys):
    assert cli.main(["run", "--help"]) == 0
    text = capsys.readouterr().out
    for f in dataclasses.fields(KolmogorovConfig):
        assert f"  {f.name} " in text, f.name
        assert f"[{f.metadata['unit']}] " + f.metadata["meaning"].split()[0] in text, f.name
    assert "[d0/t0] forcing amplitude A > 0" in text and "[t0] Euler time step" in text
    # defaults shown
    assert "4096" in text and "[20.0, 50.0]" in text and '"kolmogorov-run"' in text
    for option in ("--output", "--force", "--resume", "--threads", "--no-progress"):
        assert option in text


def test_docs_config_md_is_the_table_of_the_config_class():
    """docs/config.md is generated (pykolm.runs.config.config_reference): every key
    with its default, unit and meaning, so the page cannot drift."""
    from pathlib import Path
    from pykolm.runs.config import config_reference
    page = Path(__file__).resolve().parent.parent / "docs" / "config.md"
    assert page.read_text(encoding="utf-8") == config_reference()
    for f in dataclasses.fields(KolmogorovConfig):
        assert f"| `{f.name}` |" in page.read_text(encoding="utf-8")
        assert f.metadata["unit"] and f.metadata["meaning"], f.name
    assert "| `derivative` | `\"spectral\"` | - | how shear_rate = dv_x/dy is taken" in config_reference()


def test_no_command_and_unknown_command():
    assert cli.main([]) == 2
    r = pykolm_cmd("frobnicate")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("pykolm: error:")


# --------------------------------------------------------------------------- tiny run

def test_run_writes_result_h5(tiny_run):
    import h5py

    _, out = tiny_run
    with h5py.File(out / "result.h5", "r") as f:
        g = f["profiles"]
        n_bins = g["y"].shape[0]
        assert n_bins >= 2
        for key in ("y", "v_x", "shear_rate", "sigma_xy", "sigma_yy", "phi", "number_density"):
            assert g[key].shape == (n_bins,), key
            assert np.all(np.isfinite(g[key][()])), key
            if key != "y":
                assert g[key + "_err"].shape == (n_bins,), key
        L = KolmogorovConfig(N=64, phi=0.5).box_length
        y = g["y"][()]
        assert np.all(np.diff(y) > 0) and 0 < y[0] and y[-1] < L
        # area fraction profile averages to the global phi (exact bin areas)
        assert np.mean(g["phi"][()]) == pytest.approx(0.5, rel=1e-6)


def test_the_saved_config_records_no_output_and_resumes_its_folder(tiny_run, tmp_path):
    """config.toml holds no output (the folder it is in is the run's), so
    `run DIR/config.toml --resume` continues DIR from anywhere; result.h5
    records where it was written."""
    import h5py
    import tomllib

    config, out = tiny_run
    text = (out / "config.toml").read_text()
    saved = tomllib.loads(text)
    assert "output" not in saved and text.startswith("# the config of the run in this folder")
    assert KolmogorovConfig.from_dict(saved) == KolmogorovConfig.from_toml(config)
    with h5py.File(out / "result.h5", "r") as f:
        assert f.attrs["output"] == str(out)
    r = pykolm_cmd("run", out / "config.toml", "--resume", "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert not (tmp_path / "kolmogorov-run").exists()


def test_run_writes_snapshot_gsd(tiny_run):
    import gsd.hoomd

    _, out = tiny_run
    L = KolmogorovConfig(N=64, phi=0.5).box_length
    with gsd.hoomd.open(str(out / "snapshot.gsd"), "r") as traj:
        assert len(traj) == 1
        frame = traj[0]
    box = np.asarray(frame.configuration.box, dtype=float)
    np.testing.assert_allclose(box[[0, 1]], L, rtol=1e-6)
    assert box[2] == 0 and box[4] == 0 and box[5] == 0
    assert box[3] == pytest.approx(0.0, abs=1e-12)  # Kolmogorov flow: no Lees-Edwards tilt
    assert frame.configuration.dimensions == 2
    assert frame.particles.N == 64
    pos = frame.particles.position
    assert pos.shape == (64, 3)
    assert np.all(pos[:, 2] == 0)
    assert np.all(pos[:, :2] >= -L / 2) and np.all(pos[:, :2] < L / 2)
    dl, ds = pykolm.diameters(1.4)
    d = np.asarray(frame.particles.diameter, dtype=float)
    np.testing.assert_allclose(np.sort(np.unique(np.round(d, 5))), np.round([ds, dl], 5))
    assert np.sum(np.isclose(d, dl, rtol=1e-5)) == 32


def test_run_writes_figures(tiny_run):
    _, out = tiny_run
    for name in ("snapshot.png", "profiles.png"):
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 1000, name
    # no temporary files left behind
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]


def test_show_prints_verdict_and_residual(tiny_run, capsys):
    _, out = tiny_run
    assert cli.main(["show", str(out / "result.h5")]) == 0
    text = capsys.readouterr().out
    steady = pykolm.load_result(out / "result.h5").steady["steady"]
    assert f"steady state {'yes' if steady else 'NO'}" in text
    assert "momentum balance residual" in text and "method of planes" in text
    assert "|v_x(q_n)|/A" in text and "wall time" in text
    meta = pykolm.load_result(out / "result.h5").metadata
    assert (f"  FIRE         converged in {meta['fire_steps']} steps, max force "
            f"{meta['fire_max_force']:.3g} (fire_ftol 1e-12)") in text
    assert f"pykolm {pykolm.__version__}" in text
    ratio = float(text.split("|v_x(q_n)|/A")[1].split()[0])
    assert 0.5 < ratio <= 1.05  # soft disks at phi = 0.5 follow the flow closely


# --------------------------------------------------------------------------- errors

def _one_error_line(r, *needles):
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("pykolm: error: ")
    assert "Traceback" not in r.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def test_existing_output_without_force(tiny_run):
    config, out = tiny_run
    before = (out / "result.h5").stat().st_mtime_ns
    r = pykolm_cmd("run", config, "--output", out, "--no-progress")
    _one_error_line(r, "--force")
    assert (out / "result.h5").stat().st_mtime_ns == before


def test_config_toml_round_trip_escapes_strings(tmp_path):
    """to_toml writes what from_toml reads back, also for an output path with
    backslashes and quotes (as on Windows)."""
    cfg = pykolm.KolmogorovConfig(N=128, window=[1.0, 2.5], output='C:\\runs\\new "x"')
    path = tmp_path / "c.toml"
    path.write_text(cfg.to_toml())
    assert pykolm.KolmogorovConfig.from_toml(path) == cfg


def test_unknown_config_key(tmp_path):
    cfg = write_config(tmp_path / "c.toml", TINY + "temperature = 1.0\n")
    _one_error_line(pykolm_cmd("run", cfg, "--output", tmp_path / "o"), "temperature")
    assert not (tmp_path / "o").exists()


def test_wrong_type(tmp_path):
    cfg = write_config(tmp_path / "c.toml", TINY.replace("N = 64", 'N = "many"'))
    line = _one_error_line(pykolm_cmd("run", cfg, "--output", tmp_path / "o"), "N=", "many")
    assert "integer" in line


def test_out_of_range(tmp_path):
    cfg = write_config(tmp_path / "c.toml", TINY.replace("phi = 0.5", "phi = 1.5"))
    _one_error_line(pykolm_cmd("run", cfg, "--output", tmp_path / "o"), "phi", "1.5")


@pytest.mark.parametrize("line,needles", [
    ("bin_width = 5.0", ("bin_width", "4 bins per wavelength")),   # 2 bins per wavelength
    ("threads = 10000000000", ("threads", "[1, 65536]")),
    ("sample_every = 10000000000000000000", ("sample_every", "2^63")),
    ("seed = 18446744073709551616", ("seed", "2^63")),
    ("amplitude = 1e-30", ("the run would take", "2^62")),
    ("dt = 1e-200", ("the run would take", "2^62"))])
def test_values_the_run_cannot_take_are_one_line(tmp_path, capsys, line, needles):
    """Values that would overflow the core's integers, or bins too coarse for
    the profiles' Fourier amplitudes, are one line before anything is written."""
    key = line.split()[0]
    text = "\n".join(l for l in TINY.splitlines() if not l.startswith(key + " ")) + "\n" + line + "\n"
    cfg = write_config(tmp_path / "c.toml", text)
    assert cli.main(["run", str(cfg), "--output", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("pykolm: error: "), err
    for needle in needles:
        assert needle in err, (needle, err)
    assert not (tmp_path / "o").exists()


def test_older_configs_beyond_the_new_limits_still_load():
    """The bins-per-wavelength and step limits apply to new runs: results and
    checkpoints of runs with coarser bins still load and resume."""
    cfg = KolmogorovConfig(N=64, phi=0.5, mode=1, bin_width=3.3)
    assert KolmogorovConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(pykolm.runs.config.ConfigError, match="4 bins per wavelength"):
        cfg.check_new_run()


def test_a_non_utf8_config_names_its_file(tmp_path):
    cfg = tmp_path / "latin1.toml"
    cfg.write_bytes(TINY.encode() + b'output = "caf\xe9"\n')
    _one_error_line(pykolm_cmd("run", cfg, "--output", tmp_path / "o"), "latin1.toml", "not UTF-8")
    assert not (tmp_path / "o").exists()


def test_a_window_the_series_buffer_cannot_hold_is_refused_before_anything_is_written(tmp_path):
    """window = [0, 1e12] would need a time series of 1e15 samples: refused
    naming that buffer, with no output directory (no config.toml) made."""
    text = TINY.replace("window = [0.5, 1.0]", "window = [0, 1e12]")
    cfg = write_config(tmp_path / "c.toml", text)
    _one_error_line(pykolm_cmd("run", cfg, "--output", tmp_path / "o"),
                    "window=[0.0, 1000000000000.0]: the run's time-series buffer", "GiB")
    assert not (tmp_path / "o").exists()


def test_resume_from_a_foreign_checkpoint_is_one_line(copied_run):
    config, copy = copied_run
    np.savez(copy / "checkpoint.npz", a=np.zeros(3))
    _one_error_line(pykolm_cmd("run", config, "--output", copy, "--resume", "--no-progress"),
                    "checkpoint.npz lacks format_version and is not a format-1 checkpoint")
    np.savez(copy / "checkpoint.npz", version=np.array("0.1.0"), a=np.zeros(3))   # format 1's mark
    _one_error_line(pykolm_cmd("run", config, "--output", copy, "--resume", "--no-progress"),
                    "lacks config_json")


def test_a_moved_run_folder_resumes_in_place(tiny_run, tmp_path):
    """A run interrupted in one folder, moved, resumes where it now is, with
    `run --resume -o MOVED` or `run MOVED/config.toml --resume`, and gives
    the uninterrupted run's result."""
    import h5py
    import shutil
    config, whole = tiny_run
    (tmp_path / "here").mkdir()
    r = pykolm_cmd("run", config, "--output", "rel", "--no-progress", cwd=tmp_path / "here")
    assert r.returncode == 0, r.stderr
    (tmp_path / "here" / "rel" / "result.h5").unlink()
    shutil.move(tmp_path / "here" / "rel", tmp_path / "moved")
    shutil.rmtree(tmp_path / "here")
    for args in (["--resume", "-o", "moved"], ["moved/config.toml", "--resume"]):
        r = pykolm_cmd("run", *args, "--no-progress", cwd=tmp_path)
        assert r.returncode == 0, (args, r.stderr)
        with h5py.File(whole / "result.h5") as a, h5py.File(tmp_path / "moved" / "result.h5") as b:
            assert np.array_equal(a["profiles/sigma_xy"][()], b["profiles/sigma_xy"][()])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["moved"]


def test_threads_option_out_of_range_is_one_line():
    _one_error_line(pykolm_cmd("run", "--threads", "99999999999"), "threads")


def test_invalid_toml(tmp_path):
    cfg = write_config(tmp_path / "c.toml", "N = = 3\n")
    _one_error_line(pykolm_cmd("run", cfg, "--output", tmp_path / "o"), "c.toml")


def test_missing_config_file(tmp_path):
    _one_error_line(pykolm_cmd("run", tmp_path / "nope.toml"), "nope.toml")


def test_config_is_a_directory(tmp_path):
    _one_error_line(pykolm_cmd("run", tmp_path), str(tmp_path))


def test_show_missing_and_unreadable_files(tmp_path):
    _one_error_line(pykolm_cmd("show", tmp_path / "nope.h5"), "nope.h5")
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    _one_error_line(pykolm_cmd("show", junk), "junk.h5")


def test_bad_option_values():
    _one_error_line(pykolm_cmd("run", "--threads", "0"), "--threads")
    _one_error_line(pykolm_cmd("run", "--force", "--resume"), "--resume")


def test_resume_without_checkpoint(tmp_path, capsys):
    cfg = write_config(tmp_path / "c.toml", TINY)
    status = cli.main(["run", str(cfg), "--output", str(tmp_path / "o"), "--resume", "--no-progress"])
    assert status == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "checkpoint" in err


EDITS = {  # a checkpoint entry changed, and what the refusal must say
    "dt edited": ("sim_dt", lambda v: v / 2, "sim_dt does not hold dt = 0.1"),
    "L edited": ("sim_L", lambda v: v * 1e3, "sim_L does not hold L = "),
    "step negative": ("sim_step", lambda v: -5 + 0 * v, "sim_step does not hold a step in 0 .. "),
    "FIRE record a list": ("fire_json", lambda v: np.array("[1]"), "FIRE record is not a table"),
    "config not JSON": ("config_json", lambda v: np.array("{N: 5"), "is not JSON"),
    "bins of another grid": ("current", lambda v: v[:-1], "current does not hold "),
    "sources not a list": ("sources_json", lambda v: np.array('"abc"'), "sources_json is not a JSON list"),
}


@pytest.mark.parametrize("damage", ["truncated", "a key missing", "tags repeated", *EDITS])
def test_resume_from_a_damaged_checkpoint_is_one_line(copied_run, damage):
    """A truncated checkpoint, or one whose entries do not fit together or
    its config (here sealed with fresh checksums), is refused with one line
    naming the problem, before anything of the run is computed."""
    config, copy = copied_run
    ck = copy / "checkpoint.npz"
    if damage == "truncated":
        ck.write_bytes(ck.read_bytes()[:3000])
        needle = "not a readable checkpoint"
    else:
        with np.load(ck) as z:
            data = {k: z[k] for k in z.files}
        if damage == "a key missing":
            del data["sim_vx"]
            needle = "lacks sim_vx"
        elif damage in EDITS:
            key, edit, needle = EDITS[damage]
            data[key] = edit(data[key])
        else:
            data["sim_tag"][5] = data["sim_tag"][6]
            needle = "tag is not a permutation"
        if damage == "a key missing":
            np.savez(ck, **data)     # its checksum table still lists it
        else:
            # sealed again, so that the checks behind the checksums are reached
            write_checkpoint(ck, data)
    _one_error_line(pykolm_cmd("run", config, "--output", copy, "--resume", "--no-progress"),
                    needle)


def test_output_files_get_the_umask_permissions(tiny_run):
    """Files are written under a temporary name (mkstemp: 0600) and renamed:
    they must end with the permissions a new file gets, readable by others
    under the usual umask."""
    umask = os.umask(0)
    os.umask(umask)
    _, out = tiny_run
    for f in out.iterdir():
        if f.is_file():
            assert f.stat().st_mode & 0o777 == 0o666 & ~umask, f


def test_keyboard_interrupt_and_failed_run(tmp_path, capsys, monkeypatch):
    import pykolm.runs.kolmogorov

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pykolm.runs.kolmogorov, "run_kolmogorov", interrupted)
    cfg = write_config(tmp_path / "c.toml", TINY)
    # before the first checkpoint (during FIRE) there is nothing to resume
    assert cli.main(["run", str(cfg), "--output", str(tmp_path / "o")]) == 130
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "--force" in err and "--resume" not in err
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "checkpoint.npz").write_bytes(b"")
    assert cli.main(["run", str(cfg), "--output", str(tmp_path / "o")]) == 130
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and f"--resume -o {tmp_path / 'o'}`" in err

    def unstable(*args, **kwargs):
        raise pykolm.StepTooLargeError("unstable integration at step 7: reduce dt")

    monkeypatch.setattr(pykolm.runs.kolmogorov, "run_kolmogorov", unstable)
    assert cli.main(["run", str(cfg), "--output", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err == "pykolm: error: unstable integration at step 7: reduce dt\n"


def test_a_forced_run_that_fails_leaves_no_old_figures(copied_run, tmp_path):
    """--force clears the previous run's files, its figures included, so that
    none is left next to the new config.toml looking like its results."""
    _, copy = copied_run
    cfg = write_config(tmp_path / "c.toml", TINY.replace("dt = 0.1", "dt = 5.0")  # unstable
                       .replace("window = [0.5, 1.0]", "window = [25.0, 50.0]"))  # same steps
    r = pykolm_cmd("run", cfg, "--output", copy, "--force", "--no-progress")
    assert r.returncode == 1, r.stderr
    assert not (copy / "snapshot.png").exists() and not (copy / "profiles.png").exists()
    assert not (copy / "result.h5").exists() and (copy / "config.toml").exists()


def test_threads_option_reaches_the_config(tmp_path, monkeypatch):
    import pykolm.runs.kolmogorov

    seen = {}

    def fake(config, **kwargs):
        seen.update(config=config, **kwargs)
        raise ValueError("stop here")

    monkeypatch.setattr(pykolm.runs.kolmogorov, "run_kolmogorov", fake)
    assert cli.main(["run", "--threads", "3", "--output", str(tmp_path / "x"), "--no-progress"]) == 2
    assert seen["config"].threads == 3
    assert seen["config"] == dataclasses.replace(KolmogorovConfig(), threads=3)  # embedded default
    assert str(seen["output"]) == str(tmp_path / "x")
    assert seen["progress"] is False and seen["force"] is False and seen["resume"] is False


def test_fit_subcommand_is_wired(tmp_path):
    r = pykolm_cmd("fit", "--help")
    assert r.returncode == 0 and "--order" in r.stdout
    r = pykolm_cmd("fit", tmp_path / "missing.csv", "--out", tmp_path)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1


def test_fit_of_a_runs_result_says_what_it_lacks(tiny_run):
    """A run's result.h5 has no local-law prediction: one line saying how to add it."""
    _, out = tiny_run
    r = pykolm_cmd("fit", out / "result.h5", "--out", out / "fits")
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    assert r.stderr.startswith("pykolm fit: error: ")
    assert "profiles/sigma_local" in r.stderr and "simple-shear calibration" in r.stderr


def test_an_output_that_is_a_file_is_refused_by_name(tmp_path, capsys):
    cfg = write_config(tmp_path / "c.toml", TINY)
    (tmp_path / "taken").write_text("not a directory")
    assert cli.main(["run", str(cfg), "--output", str(tmp_path / "taken")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pykolm: error: output=") and "is a file" in err
    assert len(err.splitlines()) == 1


def test_sigterm_while_writing_a_checkpoint_resumes_bit_identically(tiny_run, tmp_path):
    """SIGTERM (a batch system's stop) in the middle of writing the second
    checkpoint: exit 130 with the resume hint, no temporary file left, and
    --resume gives the uninterrupted run's result. A stale temporary file (what
    a SIGKILL leaves) is removed by the resumed run."""
    import h5py
    config, whole = tiny_run
    out = tmp_path / "run"
    code = ("import os, signal, sys\n"
            "import numpy as np\n"
            "from pykolm import cli\n"
            "savez, calls = np.savez, []\n"
            "def savez_then_term(*args, **kwargs):\n"
            "    savez(*args, **kwargs)\n"
            "    calls.append(1)\n"
            "    if len(calls) == 2:\n"
            "        os.kill(os.getpid(), signal.SIGTERM)\n"
            "np.savez = savez_then_term\n"
            "sys.exit(cli.main(['run', sys.argv[1], '--output', sys.argv[2], '--no-progress']))\n")
    proc = subprocess.run([sys.executable, "-c", code, str(config), str(out)], capture_output=True,
                          text=True, timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        f"pykolm: error: interrupted: continue from the last checkpoint with "
        f"`pykolm run --resume -o {out}`"]
    assert not list(out.glob(".*.tmp")) and (out / "checkpoint.npz").is_file()
    (out / ".checkpoint.npz.stale.tmp").write_bytes(b"left by a killed writer")
    r = pykolm_cmd("run", "--resume", "-o", out, "--no-progress")   # the hint's command
    assert r.returncode == 0, r.stderr
    assert not list(out.glob(".*.tmp"))
    with h5py.File(whole / "result.h5") as a, h5py.File(out / "result.h5") as b:
        for name in ("sigma_xy", "v_x", "phi"):
            assert np.array_equal(a["profiles"][name][()], b["profiles"][name][()])


def test_show_takes_a_run_directory_and_refuses_damaged_results_in_one_line(copied_run, tmp_path):
    import h5py
    config, out = copied_run
    r = pykolm_cmd("show", out)
    assert r.returncode == 0 and f"pykolm result: {out / 'result.h5'}" in r.stdout
    with h5py.File(out / "result.h5", "a") as f:
        f.attrs["config_json"] = 5                 # a number where JSON text goes
    _one_error_line(pykolm_cmd("show", out / "result.h5"), "as a pykolm result", "JSON object must be str")
    with h5py.File(out / "result.h5", "a") as f:
        del f["profiles/y"]
        f.create_group("profiles/y")               # a group where the bin centres go
    _one_error_line(pykolm_cmd("show", out), "as a pykolm result")
    r = pykolm_cmd("fit", out / "result.h5", "--out", tmp_path / "fit")
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1 and "Traceback" not in r.stderr
    assert "profiles/y" in r.stderr


def test_a_resumed_run_records_the_source_of_each_part(copied_run):
    """pykolm_source is taken as each part of a run starts (a tree edited
    during a long run is not what ran) and kept across resumes."""
    import h5py
    from pykolm._version import source_revision
    config, out = copied_run
    ck = out / "checkpoint.npz"
    with np.load(ck) as z:
        data = {k: z[k] for k in z.files}
    assert str(data["sources_json"]) == f'["{source_revision()}"]'
    for sources, recorded in (('["an-earlier-commit"]', "an-earlier-commit"), (None, "unknown")):
        if sources is None:   # format 1, which may not record the sources, marked by its 'version'
            for k in ("sources_json", "format_version", "checksums"):
                del data[k]
            data["version"] = data.pop("pykolm_version")
            np.savez(ck, **data)
        else:
            data["sources_json"] = np.array(sources)
            write_checkpoint(ck, data)
        r = pykolm_cmd("run", config, "--output", out, "--resume", "--no-progress")
        assert r.returncode == 0, r.stderr
        with h5py.File(out / "result.h5") as f:
            assert f.attrs["pykolm_source"] == f"{recorded} then {source_revision()}"


def test_resume_without_a_config_takes_the_runs_own(copied_run, tmp_path):
    """`run --resume -o DIR` reads DIR/config.toml, not the embedded
    defaults; `fit --out FILE` names --out."""
    _, out = copied_run
    r = pykolm_cmd("run", "--output", out, "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert (out / "result.h5").is_file()
    (tmp_path / "file").write_text("")
    r = pykolm_cmd("fit", out / "result.h5", "--out", tmp_path / "file")
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        f"pykolm fit: error: --out {str(tmp_path / 'file')!r} is a file: expected a directory for the fits"]


def test_each_config_value_is_checked_once_from_the_command_line_to_the_run(tmp_path, monkeypatch):
    """The CLI's config is checked when it is read; --threads and the output
    the run records are new values, checked once each; the run reuses the
    checked config (KolmogorovConfig.replace checks only what it changes)."""
    import collections
    from pykolm.runs import config as config_module
    counts = collections.Counter()
    check = config_module.check_value

    def counted(key, value):
        counts[key] += 1
        return check(key, value)

    monkeypatch.setattr(config_module, "check_value", counted)
    cfg = write_config(tmp_path / "c.toml", TINY)
    assert cli.main(["run", str(cfg), "-o", str(tmp_path / "o"), "--threads", "1", "--no-progress"]) == 0
    expected = {f.name: 1 for f in dataclasses.fields(KolmogorovConfig)}
    expected.update(output=2, threads=2)
    assert counts == expected


def test_a_run_says_its_work_before_it_starts(tmp_path, capsys, monkeypatch):
    """The first line of a run is its disks, steps and particle-steps: steps =
    window end / (A dt) = 1.0 / (0.05 * 0.1) = 200 for TINY; a run above
    ESTIMATE_FROM particle-steps also gets a time from a rate measured now."""
    from pykolm.cli import common
    config = write_config(tmp_path / "tiny.toml", TINY)
    assert cli.main(["run", str(config), "-o", str(tmp_path / "a"), "--no-progress"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == "pykolm: 64 disks x 200 steps = 1.28e+04 particle-steps"
    monkeypatch.setattr(common, "ESTIMATE_FROM", 1.0)
    assert cli.main(["run", str(config), "-o", str(tmp_path / "b"), "--no-progress"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("pykolm: 64 disks x 200 steps = 1.28e+04 particle-steps; about ")
    assert "on 1 thread (" in first and "ns per particle-step" in first


def test_a_refused_run_says_one_line_and_measures_nothing(tmp_path, monkeypatch):
    """Limits are checked before the announcement: a window whose series
    would not fit in memory is one error line, with no calibration run."""
    from pykolm.cli import common
    from pykolm.study import runner
    monkeypatch.setattr(common, "ESTIMATE_FROM", 1.0)
    monkeypatch.setattr(runner, "calibrate", lambda *a: pytest.fail("calibrated a refused run"))
    config = write_config(tmp_path / "c.toml", TINY.replace("window = [0.5, 1.0]", "window = [0, 1e12]"))
    assert cli.main(["run", str(config), "-o", str(tmp_path / "r"), "--no-progress"]) == 2
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("code, status", [(errno.ENOSPC, 1), (errno.EIO, 1), (errno.EROFS, 2)])
def test_a_run_that_cannot_write_exits_by_the_cause(tmp_path, capsys, monkeypatch, code, status):
    """The file system failing (a full disk, an I/O error) is a failed run,
    exit 1; a read-only place the user named is bad input, exit 2; the one
    line names the file."""
    config = write_config(tmp_path / "tiny.toml", TINY)

    def fail(fd):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(os, "fsync", fail)
    assert cli.main(["run", str(config), "-o", str(tmp_path / "r"), "--no-progress"]) == status
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"pykolm: error: cannot write '{tmp_path / 'r'}") and errno.errorcode[code] in line


def test_an_interrupted_sweep_says_how_to_continue(tmp_path, capsys, monkeypatch):
    from pykolm.study import runner

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_sweep", interrupt)
    sweep = tmp_path / "s.toml"
    sweep.write_text('[base]\nkind = "kolmogorov"\nN = 64\nphi = 0.5\nwindow = [0.5, 1.0]\n'
                     "amplitude = 0.05\nmode = 1\n[grid]\nseed = [0, 1]\n", encoding="utf-8")
    assert cli.main(["sweep", str(sweep), "-o", str(tmp_path / "d"), "--no-progress"]) == 130
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("pykolm: error: interrupted: the runs' checkpoints are kept")
