"""The Kolmogorov-flow protocol end to end: identities, files, resume."""
import json
import re
import signal
import subprocess
import sys

import h5py
import numpy as np
import pytest

import pykolm
from pykolm.runs.atomic import OutputExistsError
from pykolm.runs.kolmogorov import CHECKPOINT

TINY = dict(N=256, phi=0.80, amplitude=0.02, mode=1, window=[1.0, 3.0], n_blocks=4, threads=1)


@pytest.fixture(scope="module")
def tiny_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    return pykolm.run_kolmogorov(TINY, output=out, progress=False), out


def test_snapshot_velocities_are_those_of_its_positions(tiny_result):
    """v = u + F of the stored final configuration (brute-force forces), not
    the velocities of the step before it."""
    from reference import all_pairs
    result, _ = tiny_result
    st = result.final_state
    v = all_pairs(st.positions, st.radii, st.L, st.shear_offset)[0]
    q = 2 * np.pi * TINY["mode"] / st.L
    v[:, 0] += TINY["amplitude"] * np.sin(q * st.positions[:, 1])
    assert np.abs(result.final_velocities - v).max() <= 1e-12 * np.abs(v).max()


def test_result_file_holds_the_blocks_and_describes_its_datasets(tiny_result):
    """The per-block profiles are stored: their mean and standard error are the
    profiles and errors (block_statistics), their |c_1| spread the Fourier
    error; every profile and series names its units."""
    import h5py
    result, out = tiny_result
    loaded = pykolm.load_result(out / "result.h5")
    n = TINY["n_blocks"]
    for name in ("sigma_xy", "v_x", "phi", "drag"):
        b = loaded.blocks[name]
        assert b.shape == (n, len(result.profiles["y"]))
        assert np.allclose(b.mean(axis=0), result.profiles[name], rtol=1e-14, atol=0)
        assert np.allclose(b.std(axis=0, ddof=1) / np.sqrt(n), result.errors[name], rtol=1e-12, atol=0)
    c1 = np.abs(pykolm.runs.profiles.fourier_coefficients(loaded.blocks["sigma_xy"], result.metadata["L"],
                                                     TINY["mode"])[:, 0])
    assert np.isclose(c1.std(ddof=1) / np.sqrt(n), result.fourier_err["sigma_xy"][0], rtol=1e-12)
    with h5py.File(out / "result.h5") as f:
        assert f["profiles/sigma_xy"].attrs["units"] == "k"
        assert f["profiles/drag"].attrs["units"] == "k/d0"
        assert f["profiles/v_x_err"].attrs["description"].startswith("block standard error of: ")
        assert f["series/energy"].attrs["units"] == "k d0^2"
        assert all("units" in f["profiles"][k].attrs for k in f["profiles"])


def test_momentum_balance_and_area_fraction(tiny_result):
    result, _ = tiny_result
    assert result.momentum_residual < 0.05
    assert result.momentum_residual_mop < 1e-10
    assert np.sqrt(np.mean(result.profiles["drag"] ** 2)) > 0  # not 0 = 0
    phi = result.profiles["phi"]
    assert phi.mean() == pytest.approx(0.80, rel=1e-12)  # phi(y) integrates to the global phi
    n = result.profiles["number_density"]
    assert n.mean() * result.metadata["L"] ** 2 == pytest.approx(256, rel=1e-12)


def test_result_file_contents(tiny_result):
    result, out = tiny_result
    with h5py.File(out / "result.h5", "r") as f:
        for name in ("y", "v_x", "shear_rate", "sigma_xy", "sigma_yy", "phi", "number_density"):
            assert f[f"profiles/{name}"].shape == (result.metadata["n_bins"],)
            assert f[f"profiles/{name}_err"].shape == (result.metadata["n_bins"],)
        for name in ("sigma_xy", "sigma_yy", "energy", "n_contacts"):
            assert len(f[f"series/{name}"]) == len(f["series/step"]) > 0
        assert f.attrs["seed"] == 0 and f.attrs["pykolm_version"] == pykolm.__version__
        assert f.attrs["pykolm_source"] == pykolm._version.source_revision()
        assert "d0" in f.attrs["units"]
        # every parameter that is set; one left at its default None has no attribute
        for name in pykolm.KolmogorovConfig.__dataclass_fields__:
            assert (name in f.attrs) == (getattr(result.config, name) is not None), name
        assert "bin_width" not in f.attrs and "checkpoint_every" not in f.attrs
        assert f["series/step"].dtype.kind == "i"
        assert np.array_equal(f["series/step"][()] * result.config.dt, f["series/time"][()])
        for group, name, units in (("fourier", "sigma_xy", "k"), ("fourier", "v_x_err", "d0/t0"),
                                   ("snapshot", "positions", "d0"), ("snapshot", "velocities", "d0/t0"),
                                   ("snapshot", "contact_overlap", "d0")):
            assert f[group][name].attrs["units"] == units, name
        for group in ("profiles", "fourier", "series", "snapshot", "blocks"):
            assert all("units" in d.attrs for d in f[group].values()), group
        assert f.attrs["checkpoint_interval"] == result.config.checkpoint_interval
    loaded = pykolm.load_result(out / "result.h5")
    assert np.array_equal(loaded.profiles["sigma_xy"], result.profiles["sigma_xy"])
    assert loaded.config == result.config
    # every metadata entry survives the file (none is shadowed by a config key)
    for k, v in result.metadata.items():
        assert loaded.metadata[k] == (list(v) if isinstance(v, tuple) else v), k


def test_gsd_snapshot_reads_back(tiny_result):
    import gsd.hoomd
    result, out = tiny_result
    L = result.metadata["L"]
    with gsd.hoomd.open(str(out / "snapshot.gsd"), "r") as traj:
        frame = traj[-1]
    assert frame.particles.N == 256
    assert np.allclose(frame.configuration.box, [L, L, 0, 0, 0, 0])
    pos = frame.particles.position
    assert np.all(pos[:, 2] == 0) and np.all(pos[:, :2] >= -L / 2) and np.all(pos[:, :2] < L / 2)
    assert np.allclose(frame.particles.diameter, 2 * result.final_state.radii)


def test_gsd_snapshot_of_a_sheared_state_lies_in_its_tilted_box(tmp_path):
    """With a Lees-Edwards offset the GSD box is tilted (xy = offset / L) and
    every disk lies inside it, as HOOMD, OVITO and freud require (centring
    alone leaves some outside); a disk whose float32 y rounds onto the top
    edge takes the image step together with its x shift by the offset. The
    contacts by brute force over the file's box equal pykolm's."""
    import gsd.hoomd
    from pykolm.runs.snapshots import write_snapshot
    from reference import all_pairs
    sim = pykolm.Simulation(pykolm.random_packing(512, 0.84, seed=3), pykolm.SimpleShear(0.01))
    sim.run(1234)
    st = sim.state
    assert abs(st.shear_offset) > 1.0
    L, off = st.L, st.shear_offset
    pos = st.positions.copy()
    pos[:2] = [[3.0, L - 1e-7], [3.0, L - 0.9]]      # 0.9 apart across nothing but rounding
    st = pykolm.State(pos, st.radii, L, off)
    write_snapshot(tmp_path / "s.gsd", st, np.zeros((st.N, 2)), step=sim.step)
    with gsd.hoomd.open(str(tmp_path / "s.gsd"), "r") as traj:
        frame = traj[0]
    Lx, Ly, _, xy, _, _ = frame.configuration.box
    assert xy == pytest.approx(off / L, rel=1e-6)
    p = frame.particles.position[:, :2].astype(float)
    frac = (p[:, 0] - xy * p[:, 1]) / Lx
    assert np.all((p[:, 1] >= -Ly / 2) & (p[:, 1] < Ly / 2) & (frac >= -0.5) & (frac < 0.5))
    d = p[0] - p[1]
    d[0] -= off * np.round(d[1] / L)
    d[1] -= L * np.round(d[1] / L)
    d[0] -= L * np.round(d[0] / L)
    assert np.hypot(*d) == pytest.approx(0.9, abs=1e-5)
    _, energy, n_contacts, _ = all_pairs(p, st.radii, L, xy * Ly)
    c = pykolm.contact_forces(st)
    assert n_contacts == c.n_contacts and energy == pytest.approx(c.energy, rel=1e-4)


def test_dilute_profile_equals_the_imposed_flow(tmp_path):
    cfg = dict(N=64, phi=0.02, amplitude=0.05, mode=1, window=[0.5, 1.0], n_blocks=4, sample_every=5,
               bin_width=2.0, threads=1)
    result = pykolm.run_kolmogorov(cfg, output=tmp_path, progress=False)
    # no contacts: heights never change, so each bin's mean velocity is the mean of
    # A sin(q y_i) over its disks, computed here from the final positions
    assert np.all(result.series["n_contacts"] == 0)
    y = result.final_state.positions[:, 1]
    L, n_bins = result.metadata["L"], result.metadata["n_bins"]
    b = np.floor(y / (L / n_bins)).astype(int)
    count = np.bincount(b, minlength=n_bins)
    expected = np.bincount(b, weights=0.05 * np.sin(2 * np.pi * y / L), minlength=n_bins)
    ok = count > 0
    assert np.count_nonzero(ok) > n_bins // 2
    v = result.profiles["v_x"]
    assert np.allclose(v[ok], expected[ok] / count[ok], rtol=0, atol=1e-15)
    assert np.all(np.isnan(v[~ok]))
    # a bin without disks has no mean velocity: NaN, which the result file accepts
    assert np.array_equal(pykolm.load_result(tmp_path / "result.h5").profiles["v_x"], v, equal_nan=True)


def test_existing_output_is_refused(tiny_result):
    _, out = tiny_result
    with pytest.raises(OutputExistsError, match="exists"):
        pykolm.run_kolmogorov(TINY, output=out, progress=False)
    with pytest.raises(ValueError, match=r"differs from the checkpoint's \(seed: checkpoint 0, config 3\)$"):
        pykolm.run_kolmogorov(dict(TINY, seed=3), output=out, resume=True, progress=False)


def test_sigkill_then_resume_is_bit_identical(mid_copy):
    """A run SIGKILLed after a checkpoint at M steps, resumed to 2M, equals the
    uninterrupted 2M-step run bit for bit (positions, profiles, series)."""
    cfg, whole, mid = mid_copy
    assert int(np.load(mid / CHECKPOINT)["sim_step"]) < whole.metadata["steps"]
    assert not (mid / "result.h5").exists()  # killed before the end: no partial result
    resumed = pykolm.run_kolmogorov(cfg, output=mid, resume=True, progress=False)
    assert resumed.metadata["resumed"] == 1
    assert np.array_equal(resumed.final_state.positions, whole.final_state.positions)
    assert np.array_equal(resumed.profiles["sigma_xy"], whole.profiles["sigma_xy"])
    assert np.array_equal(resumed.series["sigma_xy"], whole.series["sigma_xy"])


def test_a_run_resumes_whatever_skin_the_config_now_gives(tmp_path):
    """The skin only sets the speed: a run started with skin 0.3 resumes under a
    config with the default "auto" (it goes on with the checkpoint's list and
    skin) and equals the uninterrupted run bit for bit."""
    cfg = dict(TINY, checkpoint_every=200, skin=0.3)
    whole = pykolm.run_kolmogorov(cfg, output=tmp_path / "a", progress=False)
    mid = _run_until_checkpoint(cfg, tmp_path / "c", step=int(whole.metadata["steps"]) // 2)
    resumed = pykolm.run_kolmogorov(dict(TINY, checkpoint_every=200), output=mid, resume=True,
                                    progress=False)
    assert np.array_equal(resumed.final_state.positions, whole.final_state.positions)
    assert np.array_equal(resumed.profiles["sigma_xy"], whole.profiles["sigma_xy"])
    assert resumed.config.skin == 0.3     # what the run used, not what the config now says
    assert pykolm.load_result(mid / "result.h5").config.skin == 0.3


def _run_until_checkpoint(cfg, out, step):
    """Run in a child process that SIGKILLs itself right after writing the first
    checkpoint at or past `step` (deterministic: a kill from outside can come too
    late on a fast machine, after the run has finished)."""
    code = ("import json, os, signal, sys\n"
            "import pykolm, pykolm.runs.kolmogorov as k\n"
            "write = k.write_checkpoint\n"
            "def write_then_die(path, data):\n"
            "    write(path, data)\n"
            "    if int(data['sim_step']) >= int(sys.argv[3]):\n"
            "        os.kill(os.getpid(), signal.SIGKILL)\n"
            "k.write_checkpoint = write_then_die\n"
            "pykolm.run_kolmogorov(json.loads(sys.argv[1]), output=sys.argv[2], progress=False)\n")
    import json
    proc = subprocess.run([sys.executable, "-c", code, json.dumps(cfg), str(out), str(step)],
                          timeout=300)
    assert proc.returncode == -signal.SIGKILL
    return out


def test_central_derivative_option(tmp_path):
    cfg = dict(N=64, phi=0.5, amplitude=0.05, mode=1, window=[0.5, 1.0], n_blocks=4, sample_every=5, threads=1,
               derivative="central")
    result = pykolm.run_kolmogorov(cfg, output=tmp_path, progress=False)
    v, L = result.profiles["v_x"], result.metadata["L"]
    expected = (np.roll(v, -1) - np.roll(v, 1)) / (2 * L / len(v))
    assert np.allclose(result.profiles["shear_rate"], expected, rtol=0, atol=1e-15)
    with pytest.raises(pykolm.ConfigError, match="derivative='fft'"):
        pykolm.KolmogorovConfig(derivative="fft")


@pytest.mark.parametrize("phi, ratio", [(0.82, 1.4), (0.5, 1.4), (0.9, 2.0), (0.3, 1.0)])
def test_config_refuses_too_few_disks_by_N(phi, ratio):
    """The smallest N a config accepts is the engine's: its packing builds a
    neighbour list, one disk fewer (two at least) is refused by the core's own
    box check, and the config names N and that bound."""
    n = pykolm.KolmogorovConfig(N=64, phi=phi, ratio=ratio).smallest_N()
    pykolm.Simulation(pykolm.random_packing(n, phi, ratio=ratio), pykolm.NoFlow(), dt=0.1)
    pykolm.KolmogorovConfig(N=n, phi=phi, ratio=ratio)
    if n > 2:
        with pytest.raises(pykolm.BoxTooSmallError):
            pykolm.Simulation(pykolm.random_packing(n - 1, phi, ratio=ratio), pykolm.NoFlow(), dt=0.1)
    for few in {1, n - 1} - {n}:
        with pytest.raises(pykolm.ConfigError, match=rf"N={few}: too few disks at phi={phi} .* "
                                                     rf"expected N >= {n}$"):
            pykolm.KolmogorovConfig(N=few, phi=phi, ratio=ratio)


def test_new_runs_that_cannot_be_profiles_or_do_not_fit_are_refused_before_anything_is_written(tmp_path):
    """A wavelength below two disk diameters, more bins than disks, more disks
    or a longer time series than the machine's memory holds: refused by name
    before the output directory (and its config.toml) exists."""
    import os
    out = tmp_path / "run"
    L256 = pykolm.KolmogorovConfig(N=256).box_length
    cases = [(dict(N=256, n_blocks=2), r"n_blocks=2: expected at least 4 \(the steady-state check fits a trend"),
             (dict(N=256, mode=1000), rf"mode=1000 is invalid for L=.*: the wavelength L/mode = .* expected mode <= {int(L256 // 2)}"),
             (dict(N=4096, bin_width=1e-9), r"bin_width=1e-09: \d+ bins for 4096 disks: expected at most one"),
             (dict(N=10 ** 14), r"N=100000000000000: a run needs about .* GiB, more than this machine's"),
             (dict(N=256, window=[0, 1e12]), r"window=\[0.0, 1000000000000.0\]: the run's time-series "
              r"buffer \(1e\+15 samples of 6 numbers, one every sample_every=10 steps over 1e\+16 "
              r"steps\) needs .* GiB with the disks, more than this machine's")]
    for cfg, match in cases:
        with pytest.raises(pykolm.ConfigError, match=match):
            pykolm.run_kolmogorov(cfg, output=out, progress=False)
        assert not out.exists()
    memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert pykolm.runs.config.RUN_BYTES_PER_DISK * 10 ** 14 > memory


def test_config_output_expands_the_home_directory_and_refuses_nul(monkeypatch, tmp_path):
    monkeypatch.setenv("HOME", str(tmp_path))
    assert pykolm.KolmogorovConfig(output="~/runs/a").output == str(tmp_path / "runs" / "a")
    with pytest.raises(pykolm.ConfigError, match="without NUL characters"):
        pykolm.KolmogorovConfig(output="a\0b")


def test_config_skin_is_auto_or_a_number(tmp_path):
    assert pykolm.KolmogorovConfig().skin == "auto"
    cfg = pykolm.KolmogorovConfig(N=128, skin=0.2)
    path = tmp_path / "c.toml"
    path.write_text(cfg.to_toml())
    assert pykolm.KolmogorovConfig.from_toml(path).skin == 0.2
    with pytest.raises(pykolm.ConfigError, match="skin='fast' is invalid: expected 'auto'"):
        pykolm.KolmogorovConfig(skin="fast")
    with pytest.raises(pykolm.ConfigError, match="skin=0 is invalid: expected 'auto' or a finite number > 0"):
        pykolm.KolmogorovConfig(skin=0)


def test_a_checkpoint_write_that_fails_keeps_the_previous_one(tiny_result, tmp_path, monkeypatch):
    """A write that dies half-way (here: np.savez raising after part of the
    file) leaves the last complete checkpoint in place and no temporary file."""
    from pykolm.runs import checkpoint
    _, out = tiny_result
    path = tmp_path / CHECKPOINT
    data = checkpoint.read_checkpoint(out / CHECKPOINT)
    checkpoint.write_checkpoint(path, data)

    def savez_then_die(fh, **arrays):
        fh.write(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt

    monkeypatch.setattr(checkpoint.np, "savez", savez_then_die)
    with pytest.raises(KeyboardInterrupt):
        checkpoint.write_checkpoint(path, dict(data, sim_step=np.int64(7)))
    monkeypatch.undo()
    kept = checkpoint.read_checkpoint(path)
    assert kept.keys() == data.keys() and all(np.array_equal(kept[k], data[k]) for k in data)
    assert [f.name for f in tmp_path.iterdir()] == [CHECKPOINT]


@pytest.fixture(scope="module")
def mid_run(tmp_path_factory):
    """(config, the whole run's result, a folder killed half-way with its checkpoint)."""
    root = tmp_path_factory.mktemp("mid")
    cfg = dict(TINY, checkpoint_every=200)
    whole = pykolm.run_kolmogorov(cfg, output=root / "whole", progress=False)
    mid = _run_until_checkpoint(cfg, root / "mid", step=int(whole.metadata["steps"]) // 2)
    return cfg, whole, mid


@pytest.fixture
def mid_copy(mid_run, tmp_path):
    import shutil
    cfg, whole, mid = mid_run
    shutil.copytree(mid, tmp_path / "run")
    return cfg, whole, tmp_path / "run"


def _entries(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def test_a_checkpoint_carries_its_format_version_and_checksums(mid_run):
    from pykolm.runs import checkpoint
    _, _, mid = mid_run
    raw = _entries(mid / CHECKPOINT)
    assert int(raw["format_version"]) == checkpoint.FORMAT_VERSION == 2
    assert str(raw["pykolm_version"]) == pykolm.__version__
    sums = json.loads(str(raw["checksums"]))
    assert sums.keys() == raw.keys() - {"checksums"}
    import hashlib
    b = np.ascontiguousarray(raw["block_bins"])
    expected = hashlib.sha256(f"{b.dtype.str}{b.shape}".encode() + b.tobytes()).hexdigest()
    assert sums["block_bins"] == expected


@pytest.mark.parametrize("damage", ["a sum changed", "a NaN sum, resealed", "an infinite velocity, resealed",
                                    "an unknown format", "an entry added"])
def test_a_damaged_checkpoint_is_refused_by_name(mid_copy, damage):
    """Changed values fail their checksum; a non-finite sum (even under a
    matching checksum) is refused; so is a format this pykolm does not read.
    Each resumed with a NaN surfacing as 'a bin held no disk', or a changed
    profile, without them."""
    from pykolm.runs import checkpoint
    cfg, _, out = mid_copy
    path = out / CHECKPOINT
    data = _entries(path)
    assert len(data["block_bins"]) >= 1
    if damage == "a sum changed":
        data["block_bins"][0, 3, 1] *= 1.0000001
        np.savez(path, **data)
        message = f"its {CHECKPOINT}: array 'block_bins' fails its checksum"
    elif damage == "a NaN sum, resealed":
        data["current"][2, 5] = np.nan
        checkpoint.write_checkpoint(path, data)
        message = "array 'current' holds nan at (2, 5): expected finite numbers"
    elif damage == "an infinite velocity, resealed":
        data["sim_vx"][4] = np.inf
        checkpoint.write_checkpoint(path, data)
        message = "array 'sim_vx' holds inf at (4,)"
    elif damage == "an unknown format":
        data["format_version"] = np.int64(99)
        np.savez(path, **data)
        message = "has format_version 99, which this pykolm does not read (it reads 1, 2)"
    else:
        data["extra"] = np.zeros(3)
        np.savez(path, **data)
        message = "array 'extra' has no checksum"
    with pytest.raises(ValueError, match=re.escape(message)):
        pykolm.run_kolmogorov(cfg, output=out, resume=True, progress=False)
    assert not (out / "result.h5").exists()


def test_a_checkpoint_of_format_1_resumes_bit_identically(mid_copy):
    """Format 1 (no format_version, no checksums, its version as 'version',
    without sources_json nor the list's age, skin and the time origin) is
    upgraded on reading: the run resumes, the parts before record 'unknown'
    as their source, and the trajectory is the uninterrupted run's."""
    cfg, whole, out = mid_copy
    path = out / CHECKPOINT
    data = _entries(path)
    for k in ("format_version", "checksums", "sources_json", "sim_list_time", "sim_list_skin",
              "sim_time0", "sim_step0"):
        del data[k]
    data["version"] = data.pop("pykolm_version")
    np.savez(path, **data)
    resumed = pykolm.run_kolmogorov(cfg, output=out, resume=True, progress=False)
    assert np.array_equal(resumed.final_state.positions, whole.final_state.positions)
    assert np.array_equal(resumed.profiles["sigma_xy"], whole.profiles["sigma_xy"])
    assert resumed.metadata["pykolm_source"].startswith("unknown then ")


def test_a_window_the_blocks_cannot_tile_is_refused():
    """Blocks tile the window in units of n_blocks * sample_every steps. Window
    [1, 3] at A dt = 0.005 is steps 200 .. 600; units of 500 steps made it 0 .. 500,
    averaging from the FIRE configuration on (the transient) without a word."""
    cfg = pykolm.KolmogorovConfig(**dict(TINY, amplitude=0.05, window=[1.0, 3.0],
                                         n_blocks=10, sample_every=50))
    with pytest.raises(pykolm.ConfigError, match=r"window=\[1\.0, 3\.0\]: steps 200 \.\. 600, "
                       r"which blocks of n_blocks \* sample_every = 500 steps cover only as 0 \.\. 500"):
        cfg.check_new_run()
    # edges within 5% of the window: accepted (TINY: steps 500 .. 1500 as 480 .. 1520)
    pykolm.KolmogorovConfig(**TINY).check_new_run()
    assert pykolm.KolmogorovConfig(**TINY).window_steps == (480, 1520)


def test_config_toml_round_trips_any_output_path():
    """JSON's escapes wrote characters beyond the BMP as surrogate pairs, which
    TOML refuses, and left DEL unescaped, which TOML forbids."""
    import tomllib
    for output in ("emo\U0001F600/run", "del\x7fname", 'q"uo\\te\ttab', "caf\u00e9"):
        cfg = pykolm.KolmogorovConfig(output=output)
        assert pykolm.KolmogorovConfig.from_dict(tomllib.loads(cfg.to_toml())) == cfg


def test_an_interrupt_in_the_first_chunk_resumes_from_the_relaxed_packing(tmp_path, monkeypatch):
    """A checkpoint is written right after FIRE: an interrupt before the first
    interval's checkpoint (FIRE can outlast it) resumes, and equals the whole run."""
    from pykolm.engine.simulate import Simulation
    whole = pykolm.run_kolmogorov(TINY, output=tmp_path / "a", progress=False)
    real_advance = Simulation._advance

    def interrupted(self, steps, *args):
        real_advance(self, steps // 2, *args)
        raise KeyboardInterrupt

    monkeypatch.setattr(Simulation, "_advance", interrupted)
    with pytest.raises(KeyboardInterrupt):
        pykolm.run_kolmogorov(TINY, output=tmp_path / "b", progress=False)
    monkeypatch.undo()
    assert int(np.load(tmp_path / "b" / CHECKPOINT)["sim_step"]) == 0
    resumed = pykolm.run_kolmogorov(TINY, output=tmp_path / "b", resume=True, progress=False)
    assert np.array_equal(resumed.final_state.positions, whole.final_state.positions)
    assert np.array_equal(resumed.profiles["sigma_xy"], whole.profiles["sigma_xy"])
    assert resumed.metadata["fire_steps"] == whole.metadata["fire_steps"]


def test_the_summary_prints_the_window_as_run(tiny_result):
    """TINY asks for 1 <= A t/d0 <= 3; whole blocks make it steps 480 .. 1520."""
    from pykolm.cli.main import format_summary
    result, _ = tiny_result
    assert list(result.metadata["window_steps"]) == [480, 1520]
    assert "window       0.96 <= A t/d0 <= 3.04 in 4 blocks" in format_summary(result)


@pytest.mark.parametrize("damage", ["profile deleted", "NaN in a profile", "NaN in a velocity",
                                    "series shortened", "foreign HDF5", "not HDF5"])
def test_a_damaged_or_foreign_result_is_one_line_naming_it(tiny_result, tmp_path, damage):
    """Each loaded with a full summary (a missing profile as a KeyError deep
    in the analysis, a NaN as a number) without the checks on load."""
    import shutil
    _, out = tiny_result
    path = tmp_path / "result.h5"
    shutil.copy(out / "result.h5", path)
    with h5py.File(path, "a") as f:
        if damage == "profile deleted":
            del f["profiles/sigma_yy"]
            message = "dataset 'profiles/sigma_yy' is missing"
        elif damage == "NaN in a profile":
            f["profiles/phi"][3] = np.nan
            message = "dataset 'profiles/phi' holds nan at 3"
        elif damage == "NaN in a velocity":   # every bin of the dense run held disks
            f["profiles/v_x"][0] = np.nan
            message = "dataset 'profiles/v_x' holds nan at 0"
        elif damage == "series shortened":
            data = f["series/energy"][:-1]
            del f["series/energy"]
            f["series/energy"] = data
            message = "dataset 'series/energy' has shape"
    if damage == "foreign HDF5":
        with h5py.File(path, "w") as f:
            f["data"] = np.arange(3)
        message = "it has no 'profiles' group"
    elif damage == "not HDF5":
        path.write_bytes(b"not hdf5 at all")
        message = "it is not an HDF5 file"
    with pytest.raises(ValueError) as info:
        pykolm.load_result(path)
    text = str(info.value)
    assert text.startswith(f"cannot read {str(path)!r} as a pykolm result: ") and message in text, text
    assert "\n" not in text


def test_results_with_none_attributes_and_float_steps_load(tiny_result, tmp_path):
    """Files whose unset parameters are the string "none" and whose series/step
    is float load as ever, the steps as integers."""
    import shutil
    result, out = tiny_result
    path = tmp_path / "result.h5"
    shutil.copy(out / "result.h5", path)
    with h5py.File(path, "a") as f:
        f.attrs["bin_width"] = "none"
        f.attrs["checkpoint_every"] = "none"
        steps = f["series/step"][()].astype(float)
        del f["series/step"]
        f["series/step"] = steps
    loaded = pykolm.load_result(path)
    assert loaded.config == result.config and loaded.config.bin_width is None
    assert loaded.series["step"].dtype == np.int64
    assert np.array_equal(loaded.series["step"], result.series["step"])
