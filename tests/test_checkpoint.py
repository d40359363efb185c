"""The checkpoint format (pykolm.runs.checkpoint) on small synthetic files:
what reads as format 1, what is refused, and what upgrade() keeps."""
import re

import numpy as np
import pytest

from pykolm.runs import checkpoint


def entries(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture
def sealed(tmp_path):
    path = tmp_path / checkpoint.NAME
    checkpoint.write_checkpoint(path, dict(block_bins=np.arange(6.0), wall=np.float64(2.5),
                                           pykolm_version="9.9"))
    return path


def test_a_sealed_checkpoint_reads_back(sealed):
    data = checkpoint.read_checkpoint(sealed, keys=("block_bins", "wall"))
    assert np.array_equal(data["block_bins"], np.arange(6.0))
    assert str(data["pykolm_version"]) == "9.9" and int(data["format_version"]) == 2


@pytest.mark.parametrize("removed", [("format_version", "checksums"),
                                     ("format_version", "checksums", "pykolm_version"),
                                     ("format_version",)])
def test_a_format_2_file_stripped_of_its_seal_is_refused(sealed, removed):
    """Without format_version and checksums a changed entry would pass as
    format 1 (which had no checksums); format 1 had a 'version' entry and
    none of format 2's."""
    data = entries(sealed)
    data["block_bins"][2] = 1e3
    for key in removed:
        del data[key]
    np.savez(sealed, **data)
    found = ", ".join(k for k in ("pykolm_version", "checksums") if k in data) or "none of them"
    message = (f"'x' lacks format_version and is not a format-1 checkpoint (which holds 'version' and "
               f"none of format_version, pykolm_version, checksums; it holds {found})")
    with pytest.raises(ValueError, match=re.escape(message)):
        checkpoint.read_checkpoint(sealed, what="'x'", keys=("block_bins",))


def unseal(path, version):
    """The file at `path` without format_version and checksums, its entry
    'version' set to `version` (a format-1 file, if it had no pykolm_version)."""
    data = entries(path)
    for key in ("format_version", "checksums"):
        del data[key]
    data["version"] = version
    np.savez(path, **data)
    return data


def test_a_format_1_file_reads_with_its_version(sealed):
    data = unseal(sealed, np.asarray("9.9"))
    del data["pykolm_version"]
    np.savez(sealed, **data)
    read = checkpoint.read_checkpoint(sealed, keys=("block_bins",))
    assert str(read["pykolm_version"]) == "9.9" and "version" not in read
    assert str(read["sources_json"]) == '["unknown"]' and int(read["format_version"]) == 2


def test_a_file_with_both_versions_is_not_format_1(sealed):
    unseal(sealed, np.asarray("1.0"))
    with pytest.raises(ValueError, match="it holds version, pykolm_version"):
        checkpoint.read_checkpoint(sealed, keys=("block_bins",))


def test_upgrade_keeps_a_pykolm_version_it_finds():
    up = checkpoint.upgrade({"pykolm_version": np.asarray("0.7"), "x": np.zeros(2)}, 1)
    assert str(up["pykolm_version"]) == "0.7"
    up = checkpoint.upgrade({"version": np.asarray("0.5"), "x": np.zeros(2)})
    assert str(up["pykolm_version"]) == "0.5" and "version" not in up
    assert str(checkpoint.upgrade({"x": np.zeros(2)})["pykolm_version"]) == "unknown"


class FakeRun:
    """What close_chunk uses of a run loop: sim.step, cfg.checkpoint_interval, wall, checkpoint()."""

    def __init__(self, interval):
        self.sim = type("Sim", (), {"step": 0})()
        self.cfg = type("Cfg", (), {"checkpoint_interval": interval})()
        self.wall, self.saved = 1.0, []

    def checkpoint(self):
        self.saved.append((self.sim.step, self.wall))


class FakeBar:
    def __init__(self):
        self.n, self.postfix = 0, None

    def set_postfix_str(self, text, refresh):
        self.postfix = text

    def update(self, steps):
        self.n += steps


def test_close_chunk_checkpoints_on_the_cadence_and_at_the_end():
    import time
    run, bar = FakeRun(interval=40), FakeBar()
    for target in (15, 40, 55, 80, 97):
        started = time.perf_counter() - 0.5   # each chunk took 0.5 s
        steps, run.sim.step = target - run.sim.step, target
        checkpoint.close_chunk(run, started, steps, 97, bar, f"at {target}")
    assert [step for step, _ in run.saved] == [40, 80, 97]
    # each checkpoint holds the wall time of the chunks up to it
    assert [wall for _, wall in run.saved] == pytest.approx([2.0, 3.0, 3.5], abs=0.05)
    assert run.wall == pytest.approx(3.5, abs=0.05)
    assert bar.n == 97 and bar.postfix == "at 97"
