"""checkpoint.npz: everything a run needs to continue bit-identically (the
Simulation's state, entries "sim_*", and the run's accumulated sums), in one
versioned format, sealed by checksums. The entries listed here are a
Kolmogorov run's (KOLMOGOROV_KEYS); a simple-shear run's are its own
(pykolm.runs.shear.CHECKPOINT_KEYS) in the same format. Both runs close
each chunk of steps with close_chunk, which checkpoints on their cadence.

Entries of format 2 (FORMAT_VERSION):
  format_version   int, this format's number (separate from the package version)
  pykolm_version   str, the package version that wrote it
  checksums        str, JSON {entry: sha256 of its dtype, shape and bytes} of every other entry
  config_json      str, the run's config (KolmogorovConfig.to_dict, without output)
  fire_json        str, FIRE's outcome on the packing
  sources_json     str, JSON list of the source revisions of each part of the run
  block_bins       (n_done_blocks, n_bins, 8) bin sums of the finished blocks
  block_samples    (n_done_blocks,) samples in each
  current, current_samples   the block being filled
  series           (n_samples, 6) the sampled time series so far
  wall, resumed    seconds spent so far, times resumed so far
  sim_*            Simulation.checkpoint() (pykolm.engine.simulate.CHECKPOINT_KEYS)
Format 1 had neither format_version nor checksums nor pykolm_version: its
package version was "version", and it may lack sources_json and sim_
list_time, list_skin, time0, step0: upgrade() fills them in, the one place
that knows older layouts. A file without format_version that is not such a
file (no "version", or one of format 2's entries) is refused, as is any
other format_version, by name.

The checksums detect damage (a truncated write, a flipped bit, an entry
changed or added by a tool), not deliberate edits: whoever edits a
checkpoint can recompute them, or rewrite it as format 1.
"""
import hashlib
import json
import time
import zipfile

import numpy as np

from .atomic import atomic_path
from ..engine.simulate import CHECKPOINT_KEYS as SIMULATION_KEYS, require_keys

FORMAT_VERSION = 2
READABLE = (1, 2)
NAME = "checkpoint.npz"
# what a run's checkpoint holds besides the Simulation's ("sim_" keys)
RUN_KEYS = ("pykolm_version", "config_json", "fire_json", "sources_json", "block_bins",
            "block_samples", "current", "current_samples", "series", "wall", "resumed")
SIMULATION_ENTRIES = tuple("sim_" + k for k in SIMULATION_KEYS)
# every entry of a Kolmogorov run's checkpoint
KOLMOGOROV_KEYS = RUN_KEYS + SIMULATION_ENTRIES
_UNSEALED = ("checksums",)
# what a format-1 file holds (FORMAT_1_MARK) and none of (FORMAT_2_ONLY)
FORMAT_1_MARK = "version"
FORMAT_2_ONLY = ("format_version", "pykolm_version") + _UNSEALED


def checksum(value):
    """sha256 (hex) of an entry's dtype, shape and bytes."""
    a = np.ascontiguousarray(value)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def write_checkpoint(path, data):
    """Write `data` (entry -> array or scalar: the run's entries and the
    Simulation's as "sim_*") atomically as a format FORMAT_VERSION checkpoint,
    sealed with the checksums of its entries."""
    from .._version import __version__
    arrays = {k: np.asarray(v) for k, v in data.items() if k not in ("format_version", *_UNSEALED)}
    arrays.setdefault("pykolm_version", np.asarray(__version__))
    arrays["format_version"] = np.asarray(FORMAT_VERSION, dtype=np.int64)
    arrays["checksums"] = np.asarray(json.dumps({k: checksum(v) for k, v in sorted(arrays.items())}))
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)


def read_checkpoint(path, what=None, keys=None):
    """The entries of the checkpoint at `path`, upgraded to FORMAT_VERSION,
    once it is readable, of a format this pykolm reads, intact (each entry
    matches its checksum), complete (it holds `keys`, default KOLMOGOROV_KEYS,
    a Kolmogorov run's) and finite. Anything else raises one ValueError line
    that starts with `what` (default: the path) and names the entry."""
    what = repr(str(path)) if what is None else what
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{what} is not a readable checkpoint ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split())})") from None
    version = _format_version(data, what)
    if version >= 2:
        _verify(data, what)
    data = upgrade(data, version)
    require_keys(data, KOLMOGOROV_KEYS if keys is None else keys, what)
    for k, v in data.items():
        if v.dtype.kind == "f" and not np.all(np.isfinite(v)):
            index = tuple(int(i) for i in np.argwhere(~np.isfinite(v))[0])
            raise ValueError(f"{what}: array '{k}' holds {float(v[index])!r}"
                             f"{f' at {index}' if index else ''}: expected finite numbers "
                             "(a damaged checkpoint)")
    return data


def upgrade(data, version=None):
    """`data` (a checkpoint's entries) in format FORMAT_VERSION, from format
    `version` (default: its format_version, 1 where it has none: telling a
    format-1 file from a damaged one is read_checkpoint's). Entries it holds
    are kept: a format-1 "version" becomes pykolm_version only where that is
    missing."""
    data = dict(data)
    if version is None:
        version = _format_version(data, "the checkpoint") if "format_version" in data else 1
    if version == 1:
        written_by = data.pop(FORMAT_1_MARK, np.asarray("unknown"))
        data.setdefault("pykolm_version", written_by)
        # the source of the parts run before sources were recorded is unknown
        data.setdefault("sources_json", np.asarray('["unknown"]'))
        if "sim_skin" in data:
            from ..engine.core import AUTO_SKIN_START
            skin = data["sim_skin"].item()
            # the list then ages from the restart, with the skin a new one gets:
            # that moves rebuilds, never the trajectory
            data.setdefault("sim_list_time", np.asarray(0.0))
            data.setdefault("sim_list_skin", np.asarray(AUTO_SKIN_START if skin == "auto" else float(skin)))
        # dt never changed in such runs: time = step dt
        data.setdefault("sim_time0", np.asarray(0.0))
        data.setdefault("sim_step0", np.asarray(0, dtype=np.int64))
        version = 2
    data["format_version"] = np.asarray(version, dtype=np.int64)
    return data


def close_chunk(run, started, steps, end, bar, postfix):
    """End a chunk of `steps` steps of `run` (a run loop: its sim, cfg, wall
    and checkpoint()) begun at time.perf_counter() `started`: its seconds
    added to run.wall, a checkpoint where the step is a multiple of
    cfg.checkpoint_interval or the run's `end`, and the progress bar `bar`
    advanced, showing `postfix`."""
    run.wall += time.perf_counter() - started
    if run.sim.step % run.cfg.checkpoint_interval == 0 or run.sim.step == end:
        run.checkpoint()
    bar.set_postfix_str(postfix, refresh=False)
    bar.update(steps)


def simulation_part(data):
    """The Simulation's entries of a checkpoint, without their "sim_" prefix
    (what Simulation.from_checkpoint takes)."""
    return {k[4:]: v for k, v in data.items() if k.startswith("sim_")}


def run_config(data, what):
    """The config a run checkpoint was written for, as saved (a dict) and as a
    KolmogorovConfig, once its parts are seen to fit together and the run
    (N, L, dt, bins, window) it claims: an inconsistent file is refused by
    name instead of failing deep inside the run."""
    from .. import _core
    from .config import ConfigError, KolmogorovConfig
    try:
        saved, fire = json.loads(str(data["config_json"])), json.loads(str(data["fire_json"]))
    except ValueError as exc:
        raise ValueError(f"{what} is damaged: its config or FIRE record is not JSON ({exc})") from None
    if not isinstance(saved, dict) or not isinstance(fire, dict):
        raise ValueError(f"{what} is damaged: its config or FIRE record is not a table")
    try:
        sources = json.loads(str(data["sources_json"]))
    except ValueError:
        sources = None
    if not (isinstance(sources, list) and all(isinstance(x, str) for x in sources)):
        raise ValueError(f"{what} is damaged: sources_json is not a JSON list of strings")
    try:
        own = KolmogorovConfig.from_dict(saved)
    except ConfigError as exc:
        raise ValueError(f"{what} holds a config that is not valid: {exc}") from None
    n_q, n_s = len(_core.BIN_COLUMNS), len(_core.SERIES_COLUMNS)
    shape = {k: np.shape(data[k]) for k in data}
    checks = [
        ("sim_x", shape["sim_x"] == (own.N,), f"{own.N} positions"),
        ("sim_L", shape["sim_L"] == () and abs(float(data["sim_L"]) - own.box_length)
         <= 1e-12 * own.box_length, f"L = {own.box_length!r}"),
        ("sim_dt", shape["sim_dt"] == () and float(data["sim_dt"]) == own.dt, f"dt = {own.dt!r}"),
        ("sim_step", shape["sim_step"] == () and 0 <= int(data["sim_step"]) <= own.window_steps[1],
         f"a step in 0 .. {own.window_steps[1]}"),
        ("block_bins", len(shape["block_bins"]) == 3 and shape["block_bins"][1:] == (own.n_bins, n_q)
         and shape["block_samples"] == shape["block_bins"][:1], f"blocks of {own.n_bins} bins"),
        ("current", shape["current"] == (own.n_bins, n_q), f"{own.n_bins} bins"),
        ("series", len(shape["series"]) == 2 and shape["series"][1] == n_s, f"{n_s} columns"),
    ]
    for key, ok, expected in checks:
        if not ok:
            raise ValueError(f"{what} is damaged or not its config's run: {key} does not hold {expected}")
    return saved, own


def _format_version(data, what):
    if "format_version" not in data:
        if FORMAT_1_MARK in data and not any(k in data for k in FORMAT_2_ONLY):
            return 1   # written before checkpoints carried a format version
        found = [k for k in (FORMAT_1_MARK,) + FORMAT_2_ONLY if k in data]
        raise ValueError(f"{what} lacks format_version and is not a format-1 checkpoint (which "
                         f"holds '{FORMAT_1_MARK}' and none of {', '.join(FORMAT_2_ONLY)}; it "
                         f"holds {', '.join(found) if found else 'none of them'}): a damaged "
                         "checkpoint")
    v = data["format_version"]
    version = int(v) if v.shape == () and v.dtype.kind in "iu" else None
    if version not in READABLE:
        raise ValueError(f"{what} has format_version {v.tolist()!r}, which this pykolm does not "
                         f"read (it reads {', '.join(map(str, READABLE))}): written by another "
                         "pykolm version?")
    return version


def _verify(data, what):
    require_keys(data, _UNSEALED, what)
    try:
        sums = json.loads(str(data["checksums"]))
    except ValueError:
        sums = None
    if not (isinstance(sums, dict) and all(isinstance(v, str) for v in sums.values())):
        raise ValueError(f"{what}: array 'checksums' is not a JSON table of checksums (a damaged checkpoint)")
    require_keys(data, list(sums), what)
    for k in data:
        if k in _UNSEALED:
            continue
        if k not in sums:
            raise ValueError(f"{what}: array {k!r} has no checksum (added after the checkpoint was written)")
        if checksum(data[k]) != sums[k]:
            raise ValueError(f"{what}: array {k!r} fails its checksum (changed or damaged since "
                             "the checkpoint was written)")
