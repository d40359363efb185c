"""pykolm.runs.shear and `pykolm shear`: the simple-shear run, its files, resume, the CLI.

One tiny run (N = 64, phi = 0.8, gdot = 0.05, strain window [0.5, 1.5], 40
samples in 4 blocks, one thread) is shared by the module; the checks compare
it with independent references: contact_forces of the final state, the
instantaneous power balance of one short Euler step, rheology.run_shear.
"""
import json
import os
import signal

import h5py
import numpy as np
import pytest

from pykolm import SimpleShear, Simulation, cli, contact_forces
from pykolm.cli import shear_command
from pykolm.runs import shear
from pykolm.runs.config import ConfigError
from pykolm.runs.atomic import OutputExistsError
from pykolm.analysis.rheology import run_shear
from pykolm.runs.shear import RESULT, ShearConfig, load_shear_result, run_shear_job

TINY = dict(N=64, phi=0.8, rate=0.05, window=[0.5, 1.5], samples=40, n_blocks=4, threads=1,
            checkpoint_every=25)
TINY_TOML = "".join(f"{k} = {json.dumps(v)}\n" for k, v in TINY.items())


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("shear") / "run"
    return run_shear_job(TINY, output=out, progress=False), out


def interrupt_after(monkeypatch, saves, interrupt):
    """Make the run stop with interrupt() after its `saves`-th checkpoint."""
    original, count = shear._Run.checkpoint, [0]

    def checkpoint(self):
        original(self)
        count[0] += 1
        if count[0] == saves:
            interrupt()
    monkeypatch.setattr(shear._Run, "checkpoint", checkpoint)


def raise_interrupt():
    raise KeyboardInterrupt


@pytest.fixture
def main():
    """cli.main, whose parser has the `shear` sub-command."""
    return cli.main


def test_samples_reach_the_window_end_evenly_from_its_start():
    steps = shear.sample_steps(167, 667, 200)
    window = steps[steps > 167]
    assert len(window) == 200 and window[-1] == 667 and 167 in steps and steps[0] >= 0
    assert np.all(np.diff(steps) >= 2) and np.all(np.diff(steps) <= 3)   # spacing 2.5, rounded
    # the transient at the same spacing, counted back from the start
    assert np.array_equal(steps[steps <= 167], 167 - np.rint(np.arange(66, -1, -1) * 2.5).astype(int))


def test_the_protocol_is_run_shears():
    """The window means, errors and power balance of rheology.run_shear."""
    point = run_shear(64, 0.8, 3e-2, window=(0.5, 2.0), samples=100)
    result = shear.measure_shear(ShearConfig(N=64, phi=0.8, rate=3e-2, window=(0.5, 2.0), samples=100,
                                             checkpoint_every=7))
    assert (point.sigma_xy, point.sigma_xy_err, point.sigma_yy, point.sigma_yy_err) == (
        result.mean["sigma_xy"], result.err["sigma_xy"], result.mean["sigma_yy"], result.err["sigma_yy"])
    assert (point.energy_drift, point.power_residual, point.window) == (
        result.energy_drift, result.power_residual, result.window)


def test_positive_steady_stresses_that_are_the_final_states_virial(tiny):
    result, _ = tiny
    for name in ("sigma_xy", "sigma_yy", "pressure"):
        assert result.mean[name] > 3 * result.err[name] > 0, name
    assert 2.5 < result.mean["contact_number"] < 4.5   # soft disks above isostatic-ish contact numbers
    c = contact_forces(result.final_state)
    s = {k: v[-1] for k, v in result.series.items()}
    assert s["step"] == result.metadata["steps"] == result.metadata["window_steps"][1]
    assert s["sigma_xy"] == pytest.approx(c.stress[0, 1], rel=1e-12)
    assert s["sigma_yy"] == pytest.approx(c.stress[1, 1], rel=1e-12)
    assert s["pressure"] == pytest.approx(c.pressure, rel=1e-12)
    assert s["energy"] == pytest.approx(c.energy, rel=1e-12)
    assert s["power"] == pytest.approx(np.sum(c.forces ** 2), rel=1e-12)
    assert s["n_contacts"] == c.n_contacts
    assert s["strain"] == pytest.approx(result.window[1], rel=1e-12)


def test_power_balance(tiny):
    """sigma_xy gdot L^2 = sum F^2 / eta + dU/dt, instantaneously: dU/dt from
    one Euler step of 1e-6 t0 from the final state; and over the window to
    the sampling noise of 40 samples."""
    result, _ = tiny
    state, rate = result.final_state, TINY["rate"]
    c0 = contact_forces(state)
    sim = Simulation(state, SimpleShear(rate), dt=1e-6).run(1)
    work = c0.stress[0, 1] * rate * state.L ** 2
    dissipation = np.sum(c0.forces ** 2)
    dU_dt = (sim.contacts().energy - c0.energy) / 1e-6
    assert abs(dU_dt - (work - dissipation)) < 1e-5 * work   # O(dt): 3e-8 measured
    assert result.power_residual < 1e-2 and abs(result.energy_drift) < 0.2


def test_steady_check_finds_a_trend_and_passes_noise():
    rng = np.random.default_rng(1)
    noise = 1 + 0.01 * rng.standard_normal(10)
    assert shear.steady_state_check({"sigma_xy": noise})["steady"]
    ramp = shear.steady_state_check({"sigma_xy": noise + np.linspace(0.1, 0, 10)})
    assert not ramp["steady"] and "sigma_xy" in ramp["details"] and "DRIFTING" in ramp["details"]
    assert "undetermined" in shear.steady_state_check({"sigma_xy": noise[:3]})["details"]


def test_result_file_round_trip_with_units_and_parameters(tiny):
    result, out = tiny
    loaded = load_shear_result(out / RESULT)
    assert loaded.config == result.config and loaded.steady == result.steady
    assert loaded.mean == result.mean and loaded.err == result.err
    assert (loaded.energy_drift, loaded.power_residual) == (result.energy_drift, result.power_residual)
    for k, v in result.series.items():
        assert np.array_equal(loaded.series[k], v) and loaded.series[k].dtype == v.dtype, k
    for k, v in result.blocks.items():
        assert np.array_equal(loaded.blocks[k], v), k
    assert np.array_equal(loaded.final_state.positions, result.final_state.positions)
    assert loaded.metadata == result.metadata
    with h5py.File(out / RESULT) as f:
        for key in ShearConfig.__dataclass_fields__:
            assert key in f.attrs, key
        assert f.attrs["threads"] == "none" or f.attrs["threads"] == 1
        for group in ("steady", "series", "blocks"):
            for name, d in f[group].items():
                assert d.attrs["units"] is not None and d.attrs["description"], (group, name)
        assert f["series/step"].dtype == np.int64
    assert ShearConfig.from_toml(out / "config.toml") == ShearConfig(**TINY)


def test_damaged_and_foreign_results_refused_by_name(tiny, tmp_path):
    _, out = tiny
    text = tmp_path / "text.h5"
    text.write_text("not HDF5")
    with pytest.raises(ValueError, match="text.h5.* is not a readable pykolm simple-shear result"):
        load_shear_result(text)
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f.attrs["config_json"] = "{}"
    with pytest.raises(ValueError, match="foreign.h5.* is not a pykolm simple-shear result"):
        load_shear_result(foreign)
    damaged = tmp_path / "damaged.h5"
    damaged.write_bytes((out / RESULT).read_bytes())
    with h5py.File(damaged, "a") as f:
        del f["series/power"]
    with pytest.raises(ValueError, match="damaged.h5.* not a readable .*power"):
        load_shear_result(damaged)
    with pytest.raises(FileNotFoundError, match="missing.h5"):
        load_shear_result(tmp_path / "missing.h5")


def test_resume_is_bit_identical(tiny, tmp_path, monkeypatch):
    result, _ = tiny
    out = tmp_path / "run"
    with monkeypatch.context() as patch, pytest.raises(KeyboardInterrupt):
        interrupt_after(patch, 4, raise_interrupt)
        run_shear_job(TINY, output=out, progress=False)
    assert not (out / RESULT).exists()
    resumed = run_shear_job(TINY, output=out, resume=True, progress=False)
    assert resumed.metadata["resumed"] == 1
    for k, v in result.series.items():
        assert np.array_equal(resumed.series[k], v), k
    assert resumed.mean == result.mean and resumed.err == result.err
    assert np.array_equal(resumed.final_state.positions, result.final_state.positions)


def test_bad_input_refused_before_anything_is_written(tiny, tmp_path):
    out = tmp_path / "new"
    for bad, message in [(dict(rate=0.0), r"rate=0.0 is invalid: expected a finite number in \(0.0, inf\)"),
                         (dict(window=[1.0, 0.5]), r"window=\[1.0, 0.5\] is invalid"),
                         (dict(samples=42), "samples=42 is not accepted: expected a multiple of n_blocks=4"),
                         (dict(samples=400), "samples=400 is not accepted: the window has 200 steps"),
                         (dict(N=4), "N=4: too few disks"),
                         (dict(n_blocks=2, samples=40), "n_blocks=2: expected at least 4"),
                         (dict(speed=1), "unknown config key 'speed'")]:
        with pytest.raises(ConfigError, match=message):
            run_shear_job({**TINY, **bad}, output=out, progress=False)
        assert not out.exists()
    _, existing = tiny
    with pytest.raises(OutputExistsError, match="exists: use --force"):
        run_shear_job(TINY, output=existing, progress=False)
    with pytest.raises(ValueError, match="the config differs from the checkpoint's .*rate: checkpoint 0.05, config 0.04"):
        run_shear_job({**TINY, "rate": 0.04}, output=existing, resume=True, progress=False)


def test_damaged_checkpoint_refused_by_name(tiny, tmp_path):
    import shutil
    _, out = tiny
    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    data = dict(np.load(copy / "checkpoint.npz"))
    data["series"] = data["series"] * 2
    np.savez(copy / "checkpoint.npz", **data)
    with pytest.raises(ValueError, match="checkpoint.npz: array 'series' fails its checksum"):
        run_shear_job(TINY, output=copy, resume=True, progress=False)
    (copy / "checkpoint.npz").write_bytes(b"truncated")
    with pytest.raises(ValueError, match="checkpoint.npz is not a readable checkpoint"):
        run_shear_job(TINY, output=copy, resume=True, progress=False)


def test_command_runs_refuses_and_resumes_after_sigterm(main, tiny, tmp_path, monkeypatch, capsys):
    result, _ = tiny
    config = tmp_path / "tiny.toml"
    config.write_text(TINY_TOML)
    out = tmp_path / "run"
    assert main(["shear", str(config), "-o", str(out), "--speed"]) == 2
    assert main(["shear", str(tmp_path / "none.toml"), "-o", str(out)]) == 2
    (tmp_path / "bad.toml").write_text("rate = -1\n")
    assert main(["shear", str(tmp_path / "bad.toml"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "none.toml' does not exist" in err and "rate=-1 is invalid" in err
    assert all(line.startswith("pykolm: error: ") for line in err.splitlines()) and not out.exists()

    with monkeypatch.context() as patch:
        interrupt_after(patch, 3, lambda: os.kill(os.getpid(), signal.SIGTERM))
        assert main(["shear", str(config), "-o", str(out), "--no-progress"]) == 130
    assert f"pykolm shear --resume -o {out}" in capsys.readouterr().err
    assert main(["shear", str(out / "config.toml"), "--resume", "--no-progress"]) == 0
    summary = capsys.readouterr().out
    assert "pykolm simple-shear result" in summary and "power balance residual" in summary
    assert np.array_equal(load_shear_result(out / RESULT).series["sigma_xy"], result.series["sigma_xy"])
    assert main(["shear", str(config), "-o", str(out), "--no-progress"]) == 2
    assert "exists: use --force" in capsys.readouterr().err


def test_show_prints_a_shear_results_summary(main, tiny, capsys):
    """`pykolm show` of a shear run's folder or result.h5 is the summary the run printed."""
    result, out = tiny
    assert main(["show", str(out)]) == 0
    shown = capsys.readouterr().out
    assert shown == shear_command.format_shear_summary(load_shear_result(out / RESULT), str(out / RESULT)) + "\n"
    assert f"sigma_xy     {result.mean['sigma_xy']:.5g} +- " in shown
    assert main(["show", str(out / RESULT)]) == 0 and capsys.readouterr().out == shown


def test_help_lists_every_key(main, capsys):
    assert main(["shear", "--help"]) == 0
    text = capsys.readouterr().out
    for key in ShearConfig.__dataclass_fields__:
        assert f"  {key} " in text, key


def test_docs_table_is_every_key_with_its_default_unit_and_meaning():
    from pathlib import Path

    from pykolm.runs.config import config_keys
    page = (Path(__file__).parent.parent / "docs" / "shear.md").read_text()
    for key, default, unit, meaning in config_keys(ShearConfig):
        assert f"| `{key}` | `{default}` | {unit} | {meaning} |" in page, key
